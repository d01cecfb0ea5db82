//! Interpolation bases of a lattice axis: Bernstein (global support, Sederberg–Parry) and the
//! four-tap local cubics of Blender's lattice (linear, cardinal, Catmull-Rom, uniform B-spline).

use std::fmt;

/// The interpolation basis of one lattice axis.
///
/// - [`Basis::Bernstein`]: the degree-`n − 1` Bernstein polynomials over all `n` points of the
///   axis (Eq. 4.8; Sederberg & Parry 1986; `PyGeM`'s FFD). Global support.
/// - The others are Blender's four-tap local bases (`key_curve_position_weights` in
///   Blender's `key.cc`): at lattice coordinate `x = i + t` (`t ∈ [0, 1)`), taps `i − 1 … i + 2`
///   with the weights of [`cubic_weights`]. Indices are clamped to the lattice, so outside the
///   box the boundary displacement is extended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Basis {
    /// Bernstein polynomials of degree `points − 1` (global support).
    Bernstein,
    /// Piecewise linear, `[0, 1 − t, t, 0]` (trilinear lattices; Burtnyk in 2D).
    Linear,
    /// Cardinal spline with Blender's tension `fc = 0.71`.
    Cardinal,
    /// Catmull-Rom: a cardinal spline with `fc = 0.5`; interpolates the control points.
    CatmullRom,
    /// Uniform cubic B-spline: approximating, C² (Blender's default).
    #[default]
    BSpline,
}

impl Basis {
    /// Every basis, in declaration order.
    pub const ALL: [Basis; 5] =
        [Basis::Bernstein, Basis::Linear, Basis::Cardinal, Basis::CatmullRom, Basis::BSpline];

    /// The JSON name (`"bernstein"`, `"linear"`, `"cardinal"`, `"catmull_rom"`, `"bspline"`).
    pub fn name(self) -> &'static str {
        match self {
            Basis::Bernstein => "bernstein",
            Basis::Linear => "linear",
            Basis::Cardinal => "cardinal",
            Basis::CatmullRom => "catmull_rom",
            Basis::BSpline => "bspline",
        }
    }

    /// Parses a JSON name (see [`Basis::name`]).
    pub fn from_name(name: &str) -> Option<Basis> {
        Basis::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether this is one of the four-tap local bases.
    pub fn is_local(self) -> bool {
        self != Basis::Bernstein
    }
}

impl fmt::Display for Basis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Blender's cardinal tension for [`Basis::Cardinal`].
pub const CARDINAL_TENSION: f64 = 0.71;
/// The cardinal tension that gives Catmull-Rom.
pub const CATMULL_ROM_TENSION: f64 = 0.5;

/// The four tap weights of a local basis at fractional position `t` (taps `i−1, i, i+1, i+2`).
///
/// ```text
/// linear:    [0, 1−t, t, 0]
/// B-spline:  [(1−t)³, 3t³−6t²+4, −3t³+3t²+3t+1, t³] / 6
/// cardinal:  [−fc t³+2fc t²−fc t, (2−fc)t³+(fc−3)t²+1, (fc−2)t³+(3−2fc)t²+fc t, fc t³−fc t²]
/// ```
/// with `fc` = [`CARDINAL_TENSION`] or [`CATMULL_ROM_TENSION`]. The weights sum to 1 for
/// every `t` (also outside `[0, 1)`, which [`OutsidePolicy::Extrapolate`](crate::OutsidePolicy)
/// uses). For [`Basis::Bernstein`] this returns the linear weights (it is not a four-tap basis).
#[inline(always)]
pub fn cubic_weights(basis: Basis, t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    match basis {
        Basis::Linear | Basis::Bernstein => [0.0, 1.0 - t, t, 0.0],
        Basis::BSpline => {
            let s = 1.0 / 6.0;
            [
                (-t3 + 3.0 * t2 - 3.0 * t + 1.0) * s,
                (3.0 * t3 - 6.0 * t2 + 4.0) * s,
                (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) * s,
                t3 * s,
            ]
        }
        Basis::Cardinal | Basis::CatmullRom => {
            let fc = if basis == Basis::Cardinal { CARDINAL_TENSION } else { CATMULL_ROM_TENSION };
            [
                -fc * t3 + 2.0 * fc * t2 - fc * t,
                (2.0 - fc) * t3 + (fc - 3.0) * t2 + 1.0,
                (fc - 2.0) * t3 + (3.0 - 2.0 * fc) * t2 + fc * t,
                fc * t3 - fc * t2,
            ]
        }
    }
}

/// The derivatives `d/dt` of [`cubic_weights`].
#[inline]
pub fn cubic_weight_derivs(basis: Basis, t: f64) -> [f64; 4] {
    let t2 = t * t;
    match basis {
        Basis::Linear | Basis::Bernstein => [0.0, -1.0, 1.0, 0.0],
        Basis::BSpline => [
            (-3.0 * t2 + 6.0 * t - 3.0) / 6.0,
            (9.0 * t2 - 12.0 * t) / 6.0,
            (-9.0 * t2 + 6.0 * t + 3.0) / 6.0,
            3.0 * t2 / 6.0,
        ],
        Basis::Cardinal | Basis::CatmullRom => {
            let fc = if basis == Basis::Cardinal { CARDINAL_TENSION } else { CATMULL_ROM_TENSION };
            [
                -3.0 * fc * t2 + 4.0 * fc * t - fc,
                3.0 * (2.0 - fc) * t2 + 2.0 * (fc - 3.0) * t,
                3.0 * (fc - 2.0) * t2 + 2.0 * (3.0 - 2.0 * fc) * t + fc,
                3.0 * fc * t2 - 2.0 * fc * t,
            ]
        }
    }
}

/// Binomial coefficients `C(n, i)` for `i = 0..=n`, exact up to `n = 1029` in `f64` range.
pub fn binomials(n: usize) -> Vec<f64> {
    let mut c = vec![1.0; n + 1];
    for i in 1..=n {
        c[i] = c[i - 1] * (n + 1 - i) as f64 / i as f64;
    }
    // Round to the nearest integer (exact for the degrees a lattice uses).
    for v in &mut c {
        *v = v.round();
    }
    c
}

/// The degree-`n` Bernstein polynomials at `t`, written into `out[..=n]`:
/// `Bᵢⁿ(t) = C(n, i) tⁱ (1 − t)ⁿ⁻ⁱ` (Eq. 4.8), computed as `PyGeM` does (binomial × powers).
/// `binom` must be [`binomials(n)`](binomials).
#[inline(always)]
pub fn bernstein_into(binom: &[f64], t: f64, out: &mut [f64]) {
    let n = binom.len() - 1;
    let s = 1.0 - t;
    // out[i] = t^i, then multiply by (1−t)^(n−i) from the top down.
    let mut p = 1.0;
    for o in out.iter_mut().take(n + 1) {
        *o = p;
        p *= t;
    }
    let mut q = 1.0;
    for i in (0..=n).rev() {
        out[i] *= q * binom[i];
        q *= s;
    }
}

/// The derivatives of the degree-`n` Bernstein polynomials at `t`:
/// `d/dt Bᵢⁿ = n (Bᵢ₋₁ⁿ⁻¹ − Bᵢⁿ⁻¹)`.
pub fn bernstein_derivs(n: usize, t: f64) -> Vec<f64> {
    let mut d = vec![0.0; n + 1];
    if n == 0 {
        return d;
    }
    let lower = binomials(n - 1);
    let mut b = vec![0.0; n];
    bernstein_into(&lower, t, &mut b);
    for i in 0..=n {
        let left = if i > 0 { b[i - 1] } else { 0.0 };
        let right = if i < n { b[i] } else { 0.0 };
        d[i] = n as f64 * (left - right);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn cubic_weights_partition_of_unity() {
        for b in Basis::ALL {
            for k in -20..=40 {
                let t = k as f64 / 20.0;
                let w = cubic_weights(b, t);
                assert_close!(w.iter().sum::<f64>(), 1.0, 1e-14, "{b} at {t}");
                let d = cubic_weight_derivs(b, t);
                assert_close!(d.iter().sum::<f64>(), 0.0, 1e-13, "{b} at {t}");
            }
        }
    }

    #[test]
    fn cubic_weight_derivs_match_finite_differences() {
        for b in Basis::ALL {
            for k in 1..10 {
                let t = k as f64 / 10.0;
                let h = 1e-6;
                let (wp, wm) = (cubic_weights(b, t + h), cubic_weights(b, t - h));
                let d = cubic_weight_derivs(b, t);
                for i in 0..4 {
                    assert_close!(d[i], (wp[i] - wm[i]) / (2.0 * h), 1e-8, "{b} tap {i}");
                }
            }
        }
    }

    #[test]
    fn local_bases_are_c1_across_knots() {
        // Weight of one control point as a function of x = i + t: across a knot the point's tap
        // slot drops by one, so w_a(t=1) must equal w_{a-1}(t=0) (C⁰), same for d/dt (C¹).
        for b in [Basis::BSpline, Basis::Cardinal, Basis::CatmullRom] {
            let (w1, w0) = (cubic_weights(b, 1.0), cubic_weights(b, 0.0));
            let (d1, d0) = (cubic_weight_derivs(b, 1.0), cubic_weight_derivs(b, 0.0));
            for a in 1..4 {
                assert_close!(w1[a], w0[a - 1], 1e-14, "{b} C0");
                assert_close!(d1[a], d0[a - 1], 1e-14, "{b} C1");
            }
            assert_close!(w1[0], 0.0, 1e-14);
            assert_close!(w0[3], 0.0, 1e-14);
            assert_close!(d1[0], 0.0, 1e-14);
            assert_close!(d0[3], 0.0, 1e-14);
        }
    }

    #[test]
    fn catmull_rom_interpolates() {
        assert_eq!(cubic_weights(Basis::CatmullRom, 0.0), [0.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn bernstein_partition_of_unity_and_derivs() {
        for n in 0..12 {
            let c = binomials(n);
            let mut b = vec![0.0; n + 1];
            for k in 0..=10 {
                let t = k as f64 / 10.0;
                bernstein_into(&c, t, &mut b);
                assert_close!(b.iter().sum::<f64>(), 1.0, 1e-13);
                // linear precision: Σ (i/n) Bᵢ = t
                if n > 0 {
                    let m: f64 = b.iter().enumerate().map(|(i, w)| i as f64 / n as f64 * w).sum();
                    assert_close!(m, t, 1e-13);
                }
                let d = bernstein_derivs(n, t);
                let h = 1e-6;
                let mut bp = vec![0.0; n + 1];
                let mut bm = vec![0.0; n + 1];
                bernstein_into(&c, t + h, &mut bp);
                bernstein_into(&c, t - h, &mut bm);
                for i in 0..=n {
                    assert_close!(d[i], (bp[i] - bm[i]) / (2.0 * h), 1e-6);
                }
            }
        }
        assert_eq!(binomials(7), vec![1.0, 7.0, 21.0, 35.0, 35.0, 21.0, 7.0, 1.0]);
    }

    #[test]
    fn basis_names_round_trip() {
        for b in Basis::ALL {
            assert_eq!(Basis::from_name(b.name()), Some(b));
        }
        assert_eq!(Basis::from_name("cubic"), None);
    }
}
