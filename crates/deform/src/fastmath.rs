//! Branch-free `sin`/`cos` that the compiler vectorises (fdlibm's kernels), and the CPU
//! feature dispatch of the vertex loops.
//!
//! [`sin_cos`] reduces by π/2 with a three-part Cody–Waite constant and evaluates fdlibm's
//! `__kernel_sin` / `__kernel_cos` minimax polynomials on `[−π/4, π/4]`, then picks the
//! quadrant with bit operations. It uses only `+`, `−`, `×` (no fused multiply-add), so the
//! scalar, SSE2, AVX2 and AVX-512 builds of a loop give the same bits. Accuracy: within 1 ulp
//! of the exact values for `|x| ≤` [`SINCOS_FAST_LIMIT`] (checked against `std` to 1e-15
//! relative in the tests); larger or non-finite inputs fall back to `std`.

/// Largest `|x|` handled by the polynomial path (`2^20 · π/2`): the reduction's first constant
/// has 33 significant bits, so `j · PIO2_1` is exact for `|j| ≤ 2^20`.
pub(crate) const SINCOS_FAST_LIMIT: f64 = 1_647_099.337_123_898_8;

const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
// fdlibm's pio2_1, pio2_2, pio2_3 (33 + 33 + 53 bits of π/2).
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_5e-21;
/// `1.5 · 2^52`: adding and subtracting it rounds to the nearest integer (|y| < 2^51).
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_007e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;

const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `(sin x, cos x)` for `|x| ≤` [`SINCOS_FAST_LIMIT`] (no branches, vectorisable); other
/// inputs give unspecified finite or NaN values: call [`sin_cos`] for those.
#[inline(always)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * TWO_OVER_PI + ROUNDER;
    let j = shifted - ROUNDER;
    let q = shifted.to_bits() & 3;
    let r = ((x - j * PIO2_1) - j * PIO2_2) - j * PIO2_3;
    let z = r * r;
    // __kernel_sin(r, 0, 0)
    let v = z * r;
    let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s = r + v * (S1 + z * ps);
    // __kernel_cos(r, 0)
    let pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * pc);
    // quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s)
    let odd = q & 1 == 1;
    let (a, b) = if odd { (c, s) } else { (s, c) };
    let sa = (q & 2) << 62;
    let sb = ((q + 1) & 2) << 62;
    (f64::from_bits(a.to_bits() ^ sa), f64::from_bits(b.to_bits() ^ sb))
}

/// `(sin x, cos x)`: the polynomial path for `|x| ≤` [`SINCOS_FAST_LIMIT`], `std` otherwise.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SINCOS_FAST_LIMIT { sin_cos_reduced(x) } else { x.sin_cos() }
}

/// Runs `f` in a function compiled for the best available x86-64 vector extension (AVX-512F,
/// else AVX2, else the baseline). `f` must be `#[inline(always)]` code without `mul_add`
/// for the bits to be the same on every path (LLVM never fuses `a * b + c` on its own).
#[inline(always)]
pub(crate) fn dispatch<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { run_avx512(f) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            return unsafe { run_avx2(f) };
        }
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, e: f64) -> f64 {
        (a - e).abs() / e.abs().max(1e-300)
    }

    #[test]
    fn sin_cos_matches_std() {
        let mut state = 7u64;
        let mut worst = 0.0f64;
        let mut worst_abs = 0.0f64;
        for i in 0..200_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            // half the samples in ±10, the rest spread over the whole fast range
            let x = if i % 2 == 0 { (u * 2.0 - 1.0) * 10.0 } else { (u * 2.0 - 1.0) * 1.6e6 };
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            worst_abs = worst_abs.max((s - es).abs()).max((c - ec).abs());
            if es.abs() > 1e-3 {
                worst = worst.max(rel(s, es));
            }
            if ec.abs() > 1e-3 {
                worst = worst.max(rel(c, ec));
            }
        }
        assert!(worst < 1e-15, "relative error {worst:e}");
        assert!(worst_abs < 4e-16, "absolute error {worst_abs:e}");
    }

    #[test]
    fn sin_cos_special_points() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        for x in [0.0, -0.0, 1e-300, 1e-9, FRAC_PI_4, FRAC_PI_2, PI, -PI, 3.0 * FRAC_PI_2, 1e5] {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            // relative to the value, even where it is tiny (x near a multiple of π/2)
            assert!((s - es).abs() <= 1e-14 * es.abs().max(1e-300), "sin {x}: {s:e} vs {es:e}");
            assert!((c - ec).abs() <= 1e-14 * ec.abs().max(1e-300), "cos {x}: {c:e} vs {ec:e}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        // tiny arguments keep full relative accuracy near multiples of π
        let (s, _) = sin_cos(PI);
        assert!(rel(s, PI.sin()) < 1e-12, "{s:e}");
        // outside the fast range: std
        assert_eq!(sin_cos(1e10), 1e10f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
