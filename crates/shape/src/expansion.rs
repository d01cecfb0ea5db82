//! Accurate values of `det[a, b, c]` for the merge's constructions.
//!
//! The merge decides everything with exact signs ([`det3_sign`](crate::det3_sign)) but
//! *constructs* crossing parameters and barycentric coordinates from determinant values. On
//! squeezed sphere maps (a Tutte map packs a long protrusion into a region of size `δ ≪ 1`)
//! those values are tiny: `det[q₀, q₁, p]` of a long arc `q₀q₁` and a point `p` at distance
//! `δ` from its great circle is about `δ`, and a spherical triangle of size `δ` has
//! determinants of about `δ²`, while the terms of the expansion are of order 1. Plain `f64`
//! then has an absolute error of about `1e-16`, i.e. a relative error of `1e-16/δ`, and a
//! crossing parameter `t = d₀/(d₀ − d₁)` along an arc of length `δ` is off by `1e-16/δ` of
//! its edge (`1e-9` for `δ = 1e-7`). Translating to one of the points first (`det[a, b − a,
//! c − a]`) only helps when the differences are exact, which they are not for a short arc
//! against a long one.
//!
//! [`det3`] therefore evaluates the six triple products of the *unrounded* coordinates in
//! double-double arithmetic (error-free products by fused multiply–add, error-free sums) and
//! bounds the error of that evaluation: `|error| ≤ 2⁻⁹⁸ · Σ|xyz|` (module tests check the
//! constant); whenever the bound is not below a quarter of an ulp of the value, it falls back
//! to the exact value, the sum of the 24 exact partial products accumulated as a
//! non-overlapping expansion (Shewchuk 1997, `Grow-Expansion` with zero elimination) and
//! rounded by summing its components from the smallest. The result is the determinant to
//! within a few ulps of its own size, whatever the cancellation, exactly `0.0` when the
//! determinant is zero, and always of the exact sign.

use geom::DVec3;

/// `(s, e)` with `s = fl(a + b)` and `s + e = a + b` exactly (Knuth's `Two-Sum`).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bv = s - a;
    let av = s - bv;
    (s, (a - av) + (b - bv))
}

/// `(p, e)` with `p = fl(a · b)` and `p + e = a · b` exactly (no underflow assumed).
#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// The six signed triple products of `det[a, b, c]` (rows `a`, `b`, `c`).
#[inline]
fn terms(a: DVec3, b: DVec3, c: DVec3) -> [(f64, f64, f64); 6] {
    [
        (a.x, b.y, c.z),
        (a.y, b.z, c.x),
        (a.z, b.x, c.y),
        (-a.x, b.z, c.y),
        (-a.y, b.x, c.z),
        (-a.z, b.y, c.x),
    ]
}

/// Relative bound of the double-double evaluation: `|dd − det| ≤ DD_BOUND · Σ|xyz|`.
///
/// Per term, `x·y = p + pₑ` and `p·z = q + qₑ` are exact and only `pₑ·z` is rounded
/// (`≤ u²|xyz|`, `u = 2⁻⁵³`); the leading parts are summed with `Two-Sum`, exactly; the
/// low parts (`qₑ`, `pₑ·z` and the `Two-Sum` errors of the leading sum, each below `u` times
/// `Σ|xyz|`; their running sum stays below `8u·Σ|xyz|`) are added in `f64` with 18 roundings
/// (three per term). To first order the error is at most `60u²·Σ|xyz|`; the bound
/// `2⁻⁹⁸ = 128u²` leaves a factor two (the final rounding of `hi + lo` is accounted for by
/// the acceptance test of [`det3`], not by this bound).
const DD_BOUND: f64 = 3.155_443_620_884_047_2e-30; // 2⁻⁹⁸

/// `det[a, b, c]` in double-double with its error bound: `(value, bound)`.
#[inline]
fn det3_dd(a: DVec3, b: DVec3, c: DVec3) -> (f64, f64) {
    let (mut hi, mut lo, mut mag) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y, z) in terms(a, b, c) {
        let (p, pe) = two_prod(x, y);
        let (q, qe) = two_prod(p, z);
        let (s, se) = two_sum(hi, q);
        hi = s;
        lo += se + (qe + pe * z);
        mag += (p * z).abs();
    }
    (hi + lo, DD_BOUND * mag)
}

/// Adds `b` to the non-overlapping expansion `e` (increasing magnitude), dropping zeros
/// (Shewchuk's `Grow-Expansion` with zero elimination).
fn grow(e: &mut Vec<f64>, b: f64) {
    let mut q = b;
    let mut out = 0;
    for i in 0..e.len() {
        let (s, h) = two_sum(q, e[i]);
        q = s;
        if h != 0.0 {
            e[out] = h;
            out += 1;
        }
    }
    e.truncate(out);
    if q != 0.0 {
        e.push(q);
    }
}

/// `det[a, b, c]` exactly as an expansion (components non-overlapping, increasing magnitude;
/// empty when the determinant is zero).
fn det3_expansion(a: DVec3, b: DVec3, c: DVec3) -> Vec<f64> {
    let mut e = Vec::with_capacity(24);
    for (x, y, z) in terms(a, b, c) {
        let (p, pe) = two_prod(x, y);
        let (q, qe) = two_prod(p, z);
        let (r, re) = two_prod(pe, z);
        for v in [re, qe, r, q] {
            if v != 0.0 {
                grow(&mut e, v);
            }
        }
    }
    e
}

/// `det[a, b, c]` of `f64` vectors, to within a few ulps of its value (see the module docs):
/// exact sign, exactly `0.0` for a zero determinant, no cancellation error. Used for
/// constructions (crossing parameters, barycentric coordinates), never for decisions.
///
/// Assumes no product underflows (coordinates above `1e-90` in size or zero), which holds
/// for sphere points of the merge (stored with unit-size coordinates).
pub(crate) fn det3(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (v, bound) = det3_dd(a, b, c);
    // Accept when the bound is below a quarter ulp of the value (then |error| is within
    // a quarter ulp of the double-double result, and the rounding of hi + lo adds half an ulp).
    if bound <= 0.25 * f64::EPSILON * 0.5 * v.abs() {
        return v;
    }
    det3_expansion(a, b, c).iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (splitmix64).
    fn next(s: &mut u64) -> u64 {
        *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Squeezed unit-sphere configurations with exact determinants from Python's rational
    /// arithmetic (`tests/data/det3_squeezed.txt`, made by `tests/data/gen_det_golden.py`, see its
    /// header): triangles of size `10⁻ᵏ` and long arcs against points within `10⁻ᵏ` of their
    /// great circles, `k = 2..15`. `det3` must be within 2 ulps of the exact value; the
    /// translated evaluation of earlier versions is off by far more (so the test can fail).
    #[test]
    fn det3_matches_exact_rational_determinants() {
        let data = include_str!("../tests/data/det3_squeezed.txt");
        let translated = |a: DVec3, b: DVec3, c: DVec3| det3_dd(a, b - a, c - a).0;
        let (mut worst, mut worst_translated, mut n) = (0.0f64, 0.0f64, 0);
        for line in data.lines().filter(|l| !l.starts_with('#')) {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex bits")))
                .collect();
            let p = |i: usize| DVec3::new(v[i], v[i + 1], v[i + 2]);
            let (a, b, c, exact) = (p(0), p(3), p(6), v[9]);
            let got = det3(a, b, c);
            let rel = ((got - exact) / exact).abs();
            assert!(rel <= 2.0 * f64::EPSILON, "line {n}: {got:e} vs {exact:e} ({rel:e})");
            worst = worst.max(rel);
            worst_translated = worst_translated.max(((translated(a, b, c) - exact) / exact).abs());
            n += 1;
        }
        assert_eq!(n, 420);
        assert!(worst_translated > 1e-6, "{worst_translated:e}");
    }

    /// The double-double bound holds on random well-spread and clustered inputs (checked
    /// against the exact expansion), and the fallback is taken for cancelling ones.
    #[test]
    fn dd_bound_holds() {
        let mut s = 11u64;
        let u = |s: &mut u64| (next(s) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        for k in 0..4000 {
            let eps = 10f64.powi(-(k % 12));
            let a = DVec3::new(u(&mut s), u(&mut s), u(&mut s));
            let b = a + eps * DVec3::new(u(&mut s), u(&mut s), u(&mut s));
            let c = a + eps * DVec3::new(u(&mut s), u(&mut s), u(&mut s));
            let (v, bound) = det3_dd(a, b, c);
            let e = det3_expansion(a, b, c);
            // v − det exactly, as an expansion (the negated expansion is one too).
            let mut d: Vec<f64> = e.iter().map(|x| -x).collect();
            grow(&mut d, v);
            let err: f64 = d.iter().sum::<f64>().abs();
            let det: f64 = e.iter().sum();
            // v itself is rounded once (half an ulp of v) on top of the bound.
            assert!(
                err <= bound + 0.5 * f64::EPSILON * v.abs(),
                "{err:e} > {bound:e} (det {det:e})"
            );
        }
    }

    #[test]
    fn zero_and_sign() {
        let a = DVec3::new(0.3, 0.1, 0.7);
        assert_eq!(det3(a, a * 2.0, DVec3::new(1.0, 2.0, 3.0)), 0.0);
        assert_eq!(det3(DVec3::X, DVec3::Y, DVec3::Z), 1.0);
        assert_eq!(det3(DVec3::Y, DVec3::X, DVec3::Z), -1.0);
        // det = δ exactly for a tiny δ: the f64 terms cancel completely.
        let d = 2f64.powi(-60);
        let got =
            det3(DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(1.0, 1.0, d));
        assert_eq!(got, d);
    }
}
