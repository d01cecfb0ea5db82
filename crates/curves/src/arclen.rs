//! Arc length and inverse arc length of [`Path3`]s, and the constant-speed
//! reparameterization table [`ArcLengthTable`].
//!
//! ```text
//! s(u) = ∫₀ᵘ |P′(v)| dv          (arc length, in the path's length units)
//! u(s) = s⁻¹                      (inverse arc length: the parameter at distance s)
//! ```
//!
//! # Accuracy
//! Every approximation here takes an `accuracy`: an **absolute bound in length units** (the
//! units of the path's coordinates).
//! - [`Path3::arclen`], [`segment_arclen`], [`ArcLengthTable::distance_at`]: the returned
//!   length differs from the true one by at most `accuracy`.
//! - [`ArcLengthTable::param_at`]: returns a parameter `u` whose distance from the start is
//!   within `accuracy` of the requested `s` (the error is measured along the path, not in `u`).
//!
//! [`DEFAULT_ACCURACY`] is 1e-9. The integral is computed by adaptive 8-point Gauss–Legendre
//! quadrature: starting from 8 pieces per segment, an interval is accepted when the
//! one-interval and two-half-interval results agree within its share of `accuracy` (`accuracy × width / total width`), and the more
//! accurate two-half result is kept; the speed `|P′|` of a cubic is the square root of a
//! quartic, smooth except at cusps (zero speed), where bisection down to 2⁻⁴⁰ of a segment
//! still converges because the singularity is integrable. The bound is the standard
//! a-posteriori estimate of adaptive quadrature, not a proof; the tests check it against
//! closed forms and an independent composite Simpson rule.
//!
//! Inversion solves `s(u) = s` inside the table interval that brackets `s` by Newton's method
//! on `s′(u) = |P′(u)|` with a bisection fallback (zero speed, or a step leaving the bracket).

use crate::space_curve::{Path3, bezier_deriv};
use geom::DVec3;
use std::fmt;

/// Default `accuracy` (length units) of arc-length computations; see the module docs.
pub const DEFAULT_ACCURACY: f64 = 1e-9;

/// Deepest bisection of one segment (intervals of 2⁻⁴⁰ of the segment's parameter range).
const MAX_DEPTH: u32 = 40;

/// Every segment is split at least this often (into `2^MIN_DEPTH` = 8 pieces) before the error test
/// may accept: on a single coarse interval the one- and two-interval estimates can agree by
/// accident (a speed profile with one strong peak), which the finer start rules out.
const MIN_DEPTH: u32 = 3;

const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Invalid arc-length request.
#[derive(Debug, Clone, PartialEq)]
pub enum ArcLengthError {
    /// `accuracy` must be positive and finite.
    InvalidAccuracy {
        /// The accuracy given.
        accuracy: f64,
    },
    /// The path has zero length, so distance cannot parameterize it.
    ZeroLength,
}

impl fmt::Display for ArcLengthError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidAccuracy { accuracy } => {
                write!(f, "accuracy {accuracy} must be positive and finite")
            }
            Self::ZeroLength => write!(f, "the path has zero length"),
        }
    }
}

impl std::error::Error for ArcLengthError {}

/// 8-point Gauss–Legendre estimate of `∫ₐᵇ |P′(t)| dt` on one Bezier segment.
fn gl8(seg: &[DVec3; 4], a: f64, b: f64) -> f64 {
    let (h, c) = (0.5 * (b - a), 0.5 * (a + b));
    let mut sum = 0.0;
    for (x, w) in GL_X.iter().zip(GL_W) {
        sum += w * (bezier_deriv(seg, c - h * x).length() + bezier_deriv(seg, c + h * x).length());
    }
    sum * h
}

/// Adaptive integration of `[a, b]` (of one segment); calls `emit(end, length)` for each
/// accepted sub-interval in order.
fn adapt(
    seg: &[DVec3; 4],
    a: f64,
    b: f64,
    whole: f64,
    tol: f64,
    depth: u32,
    emit: &mut impl FnMut(f64, f64),
) {
    let m = 0.5 * (a + b);
    let (l, r) = (gl8(seg, a, m), gl8(seg, m, b));
    if depth >= MIN_DEPTH && ((l + r - whole).abs() <= tol || depth >= MAX_DEPTH) {
        emit(m, l);
        emit(b, r);
    } else {
        adapt(seg, a, m, l, 0.5 * tol, depth + 1, emit);
        adapt(seg, m, b, r, 0.5 * tol, depth + 1, emit);
    }
}

fn check_accuracy(accuracy: f64) -> Result<(), ArcLengthError> {
    if accuracy > 0.0 && accuracy.is_finite() {
        Ok(())
    } else {
        Err(ArcLengthError::InvalidAccuracy { accuracy })
    }
}

/// Arc length of one cubic Bezier segment `seg` between local parameters `t0 ≤ t1` (in
/// `[0, 1]`), within `accuracy` (length units). A non-positive or NaN `accuracy` is replaced by
/// [`DEFAULT_ACCURACY`].
pub fn segment_arclen(seg: &[DVec3; 4], t0: f64, t1: f64, accuracy: f64) -> f64 {
    let accuracy = if check_accuracy(accuracy).is_ok() { accuracy } else { DEFAULT_ACCURACY };
    let (a, b) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if a == b || a.is_nan() || b.is_nan() {
        return 0.0;
    }
    let mut total = 0.0;
    adapt(seg, a, b, gl8(seg, a, b), accuracy, 0, &mut |_, l| total += l);
    if t0 <= t1 { total } else { -total }
}

impl Path3 {
    /// Total arc length within `accuracy` (length units; non-positive or NaN means
    /// [`DEFAULT_ACCURACY`]).
    pub fn arclen(&self, accuracy: f64) -> f64 {
        let n = self.segment_count() as f64;
        self.segments().iter().map(|s| segment_arclen(s, 0.0, 1.0, accuracy / n)).sum()
    }
}

/// A precomputed arc-length table of a path: distance from the start at any parameter, the
/// parameter at any distance (inverse arc length), and so the constant-speed
/// reparameterization `P(u(s))`, `s ∈ [0, length]`.
///
/// The table stores the breakpoints of the adaptive quadrature (global parameter and
/// cumulative length); queries integrate at most one table interval.
///
/// ```
/// use inbetween_curves::{ArcLengthTable, DEFAULT_ACCURACY, Path3};
/// use geom::DVec3;
/// // A straight segment with uneven control points: non-uniform speed in u.
/// let p = Path3::bezier(&[DVec3::ZERO, DVec3::X * 0.1, DVec3::X * 0.2, DVec3::X * 3.0])?;
/// let table = ArcLengthTable::new(&p, DEFAULT_ACCURACY)?;
/// assert!((table.length() - 3.0).abs() < 1e-9);
/// let halfway = table.point_at(1.5);
/// assert!((halfway - DVec3::X * 1.5).length() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct ArcLengthTable {
    path: Path3,
    accuracy: f64,
    /// Global parameter of each breakpoint, starting at 0 and ending at N.
    params: Vec<f64>,
    /// Distance from the start at each breakpoint.
    cum: Vec<f64>,
}

impl ArcLengthTable {
    /// Builds the table of `path` to `accuracy` (length units, see the module docs).
    pub fn new(path: &Path3, accuracy: f64) -> Result<Self, ArcLengthError> {
        check_accuracy(accuracy)?;
        let n = path.segment_count();
        let mut params = vec![0.0];
        let mut cum = vec![0.0];
        let mut total = 0.0;
        for (i, seg) in path.segments().iter().enumerate() {
            let base = i as f64;
            adapt(seg, 0.0, 1.0, gl8(seg, 0.0, 1.0), accuracy / n as f64, 0, &mut |end, l| {
                total += l;
                params.push(base + end);
                cum.push(total);
            });
        }
        if total.is_nan() || total <= 0.0 {
            return Err(ArcLengthError::ZeroLength);
        }
        Ok(Self { path: path.clone(), accuracy, params, cum })
    }

    /// The path.
    pub fn path(&self) -> &Path3 {
        &self.path
    }

    /// The accuracy the table was built with.
    pub fn accuracy(&self) -> f64 {
        self.accuracy
    }

    /// Total length.
    pub fn length(&self) -> f64 {
        self.cum[self.cum.len() - 1]
    }

    /// Number of table intervals (a measure of the work done).
    pub fn interval_count(&self) -> usize {
        self.params.len() - 1
    }

    /// Segment and local parameter range of table interval `j`.
    fn interval(&self, j: usize) -> (usize, f64, f64) {
        let (a, b) = (self.params[j], self.params[j + 1]);
        let seg = (a.floor() as usize).min(self.path.segment_count() - 1);
        (seg, a - seg as f64, b - seg as f64)
    }

    /// Distance from the start to parameter `u` (clamped to `[0, N]`).
    pub fn distance_at(&self, u: f64) -> f64 {
        let n = self.params[self.params.len() - 1];
        if u.is_nan() || u <= 0.0 {
            return 0.0;
        }
        if u >= n {
            return self.length();
        }
        let j = self.params.partition_point(|&p| p <= u) - 1;
        let (seg, a, _) = self.interval(j);
        let local = u - seg as f64;
        self.cum[j] + gl8(&self.path.segments()[seg], a, local)
    }

    /// Inverse arc length: the parameter `u` at distance `s` from the start (clamped to
    /// `[0, length]`), with `|distance_at(u) − s| ≤ accuracy`.
    pub fn param_at(&self, s: f64) -> f64 {
        let total = self.length();
        if s.is_nan() || s <= 0.0 {
            return 0.0;
        }
        if s >= total {
            return self.params[self.params.len() - 1];
        }
        let j = (self.cum.partition_point(|&c| c <= s) - 1).min(self.cum.len() - 2);
        let (seg_i, a, b) = self.interval(j);
        let seg = &self.path.segments()[seg_i];
        let target = s - self.cum[j];
        let len_j = self.cum[j + 1] - self.cum[j];
        let tol = self.accuracy * 1e-3;
        let (mut lo, mut hi) = (a, b);
        let mut t = if len_j > 0.0 { a + (b - a) * (target / len_j) } else { a };
        for _ in 0..100 {
            let f = gl8(seg, a, t) - target;
            if f.abs() <= tol {
                break;
            }
            if f < 0.0 {
                lo = t
            } else {
                hi = t
            }
            let speed = bezier_deriv(seg, t).length();
            let newton = t - f / speed;
            t = if speed > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
                break;
            }
        }
        seg_i as f64 + t
    }

    /// The point at distance `s` along the path (`s` clamped to `[0, length]`).
    pub fn point_at(&self, s: f64) -> DVec3 {
        self.path.eval(self.param_at(s))
    }

    /// The unit tangent `dP/ds` at distance `s` (the direction of `dP/du`; zero where the path
    /// has zero speed).
    pub fn tangent_at(&self, s: f64) -> DVec3 {
        self.path.deriv(self.param_at(s)).normalize_or_zero()
    }

    /// Constant-speed reparameterization sampled at `count` equally spaced distances
    /// `s_k = k·length/(count − 1)`: the parameters `u(s_k)` (`count ≥ 2`; fewer gives the
    /// endpoints that fit).
    pub fn uniform_params(&self, count: usize) -> Vec<f64> {
        match count {
            0 => Vec::new(),
            1 => vec![0.0],
            _ => {
                let step = self.length() / (count - 1) as f64;
                (0..count).map(|k| self.param_at(k as f64 * step)).collect()
            }
        }
    }

    /// Points at `count` equally spaced distances along the path (see
    /// [`uniform_params`](Self::uniform_params)).
    pub fn uniform_points(&self, count: usize) -> Vec<DVec3> {
        self.uniform_params(count).into_iter().map(|u| self.path.eval(u)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::CatmullRomKind;
    use proptest::prelude::*;
    use test_support::assert_close;

    /// Composite Simpson's rule with `m` (even) panels per segment on the part of each
    /// segment inside `[u0, u1]` (global parameter).
    fn simpson(path: &Path3, u0: f64, u1: f64, m: usize) -> f64 {
        let mut total = 0.0;
        for (i, seg) in path.segments().iter().enumerate() {
            let (a, b) = ((u0 - i as f64).max(0.0), (u1 - i as f64).min(1.0));
            if b <= a {
                continue;
            }
            let h = (b - a) / m as f64;
            let f = |t: f64| bezier_deriv(seg, t).length();
            let mut s = f(a) + f(b);
            for k in 1..m {
                s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(a + k as f64 * h);
            }
            total += s * h / 3.0;
        }
        total
    }

    /// Independent reference length and its own error estimate: Simpson with 4000 panels per
    /// segment, checked against 2000 panels (Richardson: error ≈ |S₄₀₀₀ − S₂₀₀₀|/15, plus a
    /// margin for rounding). Near-cusps (tiny speed) make Simpson itself inaccurate; the
    /// estimate then widens the tolerance instead of blaming the table.
    fn reference_length(path: &Path3, u0: f64, u1: f64) -> (f64, f64) {
        let fine = simpson(path, u0, u1, 4000);
        let coarse = simpson(path, u0, u1, 2000);
        (fine, (fine - coarse).abs() / 15.0 * 2.0 + 1e-12 * fine.max(1.0))
    }

    #[test]
    fn parabola_closed_form() {
        // y = x², x ∈ [0, 1], as the degree-elevated quadratic (0,0), (½,0), (1,1).
        let p = Path3::bezier(&[
            DVec3::ZERO,
            DVec3::new(1.0 / 3.0, 0.0, 0.0),
            DVec3::new(2.0 / 3.0, 1.0 / 3.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ])
        .unwrap();
        let exact = (2.0 * 5f64.sqrt() + 2f64.asinh()) / 4.0;
        for acc in [1e-3, 1e-6, 1e-9, 1e-12] {
            assert!((p.arclen(acc) - exact).abs() <= acc, "accuracy {acc}");
            let t = ArcLengthTable::new(&p, acc).unwrap();
            assert!((t.length() - exact).abs() <= acc);
        }
        // Distance to x = ½: ∫₀^½ √(1 + 4x²) dx = (√2 + asinh 1)/4.
        let t = ArcLengthTable::new(&p, 1e-12).unwrap();
        let half = (2f64.sqrt() + 1f64.asinh()) / 4.0;
        assert_close!(t.distance_at(0.5), half, 1e-12);
        assert_close!(t.param_at(half), 0.5, 1e-11);
    }

    #[test]
    fn straight_line_with_uneven_parameter() {
        let p = Path3::bezier(&[
            DVec3::ZERO,
            DVec3::X * 0.01,
            DVec3::X * 0.02,
            DVec3::new(3.0, 4.0, 0.0) * 1.0,
        ])
        .unwrap();
        let p2 = Path3::bezier(&[
            DVec3::ZERO,
            DVec3::new(0.3, 0.4, 0.0),
            DVec3::new(0.6, 0.8, 0.0),
            DVec3::new(3.0, 4.0, 0.0),
        ])
        .unwrap();
        let t2 = ArcLengthTable::new(&p2, DEFAULT_ACCURACY).unwrap();
        assert_close!(t2.length(), 5.0, 1e-9);
        for k in 0..=10 {
            let s = f64::from(k) * 0.5;
            assert_close!(t2.point_at(s).to_array(), [0.6 * s, 0.8 * s, 0.0], 1e-9);
        }
        assert!(p.arclen(DEFAULT_ACCURACY) > 5.0);
    }

    #[test]
    fn doubling_back_converges() {
        // Control points 0, 2, −1, 1 on a line: the path runs forward, back and forward again,
        // with zero speed at the two turning points (kinks of |P′|, where Gauss–Legendre alone
        // converges slowly). Length = total variation of x(t).
        let p = Path3::bezier(&[DVec3::ZERO, DVec3::X * 2.0, -DVec3::X, DVec3::X]).unwrap();
        let x = |t: f64| 6.0 * t * (1.0 - t) * (1.0 - t) - 3.0 * (1.0 - t) * t * t + t * t * t;
        // x′(t) = 3(10t² − 10t + 2)
        let (r1, r2) = ((10.0 - 20f64.sqrt()) / 20.0, (10.0 + 20f64.sqrt()) / 20.0);
        let exact = x(r1) + (x(r1) - x(r2)) + (1.0 - x(r2));
        for acc in [1e-6, 1e-10] {
            assert_close!(p.arclen(acc), exact, acc);
            let t = ArcLengthTable::new(&p, acc).unwrap();
            let u = t.param_at(x(r1));
            assert_close!(u, r1, 1e-4); // flat: distance error acc ⇒ parameter error √acc
            assert!((t.distance_at(u) - x(r1)).abs() <= acc);
        }
    }

    /// Regression: without [`MIN_DEPTH`] the one- and two-interval estimates of a segment with
    /// a sharp speed peak agreed by accident and the table was 1.9e-4 short at accuracy 1e-4.
    /// Reference: composite 8-point Gauss–Legendre on 8192 uniform pieces per segment.
    #[test]
    fn false_convergence_regression() {
        let pts = [
            DVec3::new(-0.5472164241366322, 4.45976567030084, -2.9049512842280723),
            DVec3::new(-4.606645198519377, -0.863764284494442, 3.1395652415137185),
            DVec3::new(-0.30257320483490524, 4.416426641615484, -2.8978793253158184),
            DVec3::new(4.445067788992617, -1.9060513137734256, 3.5395706734436025),
        ];
        let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false).unwrap();
        let reference = 28.684723111198416;
        for acc in [1e-3, 1e-4, 1e-6, 1e-9] {
            let t = ArcLengthTable::new(&path, acc).unwrap();
            assert!((t.length() - reference).abs() <= acc, "accuracy {acc}: {}", t.length());
        }
    }

    #[test]
    fn zero_length_and_bad_accuracy() {
        let p = Path3::bezier(&[DVec3::ONE; 4]).unwrap();
        assert_eq!(ArcLengthTable::new(&p, 1e-9).unwrap_err(), ArcLengthError::ZeroLength);
        let q = Path3::bezier(&[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]).unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                ArcLengthTable::new(&q, bad),
                Err(ArcLengthError::InvalidAccuracy { .. })
            ));
        }
        assert_eq!(p.arclen(1e-9), 0.0);
    }

    #[test]
    fn constant_speed_reparameterization() {
        let pts = [
            DVec3::ZERO,
            DVec3::new(1.0, 3.0, 0.0),
            DVec3::new(1.2, 3.1, 0.2),
            DVec3::new(6.0, -2.0, 1.0),
            DVec3::new(7.0, 0.0, 4.0),
        ];
        let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false).unwrap();
        let table = ArcLengthTable::new(&path, DEFAULT_ACCURACY).unwrap();
        let (reference, err) = reference_length(&path, 0.0, 4.0);
        assert_close!(table.length(), reference, DEFAULT_ACCURACY + err);
        let us = table.uniform_params(101);
        let h = table.length() / 100.0;
        for w in us.windows(2) {
            // Every step covers the same distance, measured by the independent rule.
            let (reference, err) = reference_length(&path, w[0], w[1]);
            assert_close!(reference, h, 2.0 * DEFAULT_ACCURACY + err);
        }
        // And the speed |d P(u(s)) / ds| is 1: finite difference of the reparameterized path.
        for k in 1..20 {
            let s = f64::from(k) * table.length() / 20.0;
            let d = 1e-3;
            let v = (table.point_at(s + d) - table.point_at(s - d)).length() / (2.0 * d);
            // Chord/arc ratio over 2d is 1 − κ²d²/6; the path's κ ≤ ~10 here.
            assert_close!(v, 1.0, 2e-5);
        }
    }

    fn arb_path() -> impl Strategy<Value = Path3> {
        prop::collection::vec(prop::array::uniform3(-5.0f64..5.0), 4..8).prop_filter_map(
            "distinct",
            |v| {
                let pts: Vec<DVec3> = v.into_iter().map(DVec3::from_array).collect();
                if pts.windows(2).any(|w| (w[0] - w[1]).length() < 1e-3) {
                    return None;
                }
                Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false).ok()
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn inverse_round_trip_within_accuracy(path in arb_path(), f in 0.0f64..1.0, acc_exp in 4i32..11) {
            let acc = 10f64.powi(-acc_exp);
            let table = ArcLengthTable::new(&path, acc).unwrap();
            let s = f * table.length();
            let u = table.param_at(s);
            prop_assert!((table.distance_at(u) - s).abs() <= acc);
            // Against the independent rule: both the partial and the total distance.
            let (reference, err) = reference_length(&path, 0.0, u);
            prop_assert!((reference - s).abs() <= 2.0 * acc + err, "{} vs {}", reference, s);
            let n = path.segment_count() as f64;
            let (total, err) = reference_length(&path, 0.0, n);
            prop_assert!((table.length() - total).abs() <= acc + err, "{} vs {}", table.length(), total);
            // Monotone.
            let u2 = table.param_at((s + 0.01).min(table.length()));
            prop_assert!(u2 >= u);
        }
    }
}
