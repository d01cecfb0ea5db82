//! The vectorised 1D resampling kernel of the two-pass mesh warp: per output pixel, the three
//! source taps and their weights of a window at most 2 px wide, computed for a whole scanline
//! (or a tile of columns) at once in f64 and shared by the four channels, then one f32
//! weighted sum per pixel.
//!
//! # Determinism
//! The same Rust code is compiled three times — portable, AVX2 and AVX-512 (`#[target_feature]`,
//! chosen at run time by [`Isa::detect`]) — with the same operations in the same order and no
//! fused multiply-adds (Rust never contracts `a * b + c`), so every path gives the same bits;
//! `tests::all_isas_give_identical_bits` checks it. The values are also those of the scalar
//! per-pixel [`resample_px`] (same formulas, same rounding), which remains the path of windows
//! wider than 2 px and of degenerate ones.

use crate::grid::{Strided, resample_px};

/// The instruction set a kernel is compiled for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Baseline target features only.
    #[default]
    Portable,
    /// AVX2 (x86-64).
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512 F/VL/DQ (x86-64).
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The widest instruction set of this CPU.
    pub(crate) fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Every instruction set this CPU can run (for the equivalence tests).
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Isa> {
        let mut v = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                v.push(Isa::Avx2);
            }
            if Isa::detect() == Isa::Avx512 {
                v.push(Isa::Avx512);
            }
        }
        v
    }
}

/// Defines `fn $name(isa: Isa, args…) -> R` that runs `$body(args…)` compiled for `isa`: the
/// body and everything it inlines (`#[inline(always)]`) are compiled once per instruction set.
macro_rules! isa_dispatch {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),* $(,)?) -> $r:ty = $body:ident) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
        fn $name(isa: Isa, $($a: $t),*) -> $r {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
            fn avx2($($a: $t),*) -> $r {
                $body($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
            #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
            fn avx512($($a: $t),*) -> $r {
                $body($($a),*)
            }
            match isa {
                Isa::Portable => $body($($a),*),
                // SAFETY: `Isa::Avx2` and `Isa::Avx512` only come from `Isa::detect` and
                // `Isa::available`, which checked that the CPU has the features.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => unsafe { avx2($($a),*) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => unsafe { avx512($($a),*) },
            }
        }
    };
    // The same, generic over one constant.
    ($(#[$m:meta])* fn $name:ident<const $n:ident: usize>($($a:ident: $t:ty),* $(,)?) -> $r:ty
        = $body:ident) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
        fn $name<const $n: usize>(isa: Isa, $($a: $t),*) -> $r {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
            fn avx2<const $n: usize>($($a: $t),*) -> $r {
                $body::<$n>($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
            #[allow(clippy::too_many_arguments, reason = "the arguments of the kernel")]
            fn avx512<const $n: usize>($($a: $t),*) -> $r {
                $body::<$n>($($a),*)
            }
            match isa {
                Isa::Portable => $body::<$n>($($a),*),
                // SAFETY: `Isa::Avx2` and `Isa::Avx512` only come from `Isa::detect` and
                // `Isa::available`, which checked that the CPU has the features.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => unsafe { avx2::<$n>($($a),*) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => unsafe { avx512::<$n>($($a),*) },
            }
        }
    };
}
pub(crate) use isa_dispatch;

/// Writes `v` at `dst` (`v.len()` writable values), with non-temporal stores when `dst` is
/// 16-byte aligned (on x86-64): for buffers far larger than the caches that are read back
/// only much later. The writer calls [`store_fence`] before another thread reads them.
///
/// # Safety
/// `dst .. dst + v.len()` is writable and not otherwise referenced.
#[inline(always)]
pub(crate) unsafe fn stream_store(dst: *mut f64, v: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if (dst as usize).is_multiple_of(16) {
        use std::arch::x86_64::{_mm_loadu_pd, _mm_stream_pd};
        let pairs = v.len() / 2;
        for i in 0..pairs {
            // SAFETY: dst + 2i is 16-byte aligned and writable (caller), v[2i..2i + 2] is
            // readable; SSE2 is baseline on x86-64.
            unsafe { _mm_stream_pd(dst.add(2 * i), _mm_loadu_pd(v.as_ptr().add(2 * i))) };
        }
        if v.len() % 2 == 1 {
            // SAFETY: as above.
            unsafe { dst.add(v.len() - 1).write(v[v.len() - 1]) };
        }
        return;
    }
    for (i, &x) in v.iter().enumerate() {
        // SAFETY: writable (caller).
        unsafe { dst.add(i).write(x) };
    }
}

/// Writes the pixels `v` at `dst` (`v.len()` writable pixels), with non-temporal stores when
/// `dst` is 16-byte aligned (on x86-64): for an output image that is written once and not
/// read back while it is made (this saves reading every line of it before writing it). The
/// writer calls [`store_fence`] before another thread reads them.
///
/// # Safety
/// `dst .. dst + v.len()` is writable and not otherwise referenced.
#[inline(always)]
pub(crate) unsafe fn stream_store_px(dst: *mut [f32; 4], v: &[[f32; 4]]) {
    #[cfg(target_arch = "x86_64")]
    if (dst as usize).is_multiple_of(16) {
        use std::arch::x86_64::{_mm_loadu_ps, _mm_stream_ps};
        for (i, p) in v.iter().enumerate() {
            // SAFETY: dst + i is 16-byte aligned (a pixel is 16 bytes) and writable (caller),
            // p is 4 readable f32; SSE is baseline on x86-64.
            unsafe { _mm_stream_ps(dst.add(i).cast::<f32>(), _mm_loadu_ps(p.as_ptr())) };
        }
        return;
    }
    for (i, p) in v.iter().enumerate() {
        // SAFETY: writable (caller).
        unsafe { dst.add(i).write(*p) };
    }
}

/// [`stream_store_px`] with 64-byte non-temporal stores (four pixels each) from the first
/// cache line of `dst` on, 16-byte ones before and after.
///
/// # Safety
/// The CPU has AVX-512 F; `dst .. dst + v.len()` is writable and not otherwise referenced.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
pub(crate) unsafe fn stream_store_px_avx512(dst: *mut [f32; 4], v: &[[f32; 4]]) {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_stream_ps};
    if !(dst as usize).is_multiple_of(16) {
        // SAFETY: the caller's contract.
        unsafe { stream_store_px(dst, v) };
        return;
    }
    // Pixels before the first cache line.
    let head = ((64 - (dst as usize) % 64) % 64 / 16).min(v.len());
    let body = (v.len() - head) / 4 * 4;
    // SAFETY: the first `head` pixels, as the caller's contract.
    unsafe { stream_store_px(dst, &v[..head]) };
    for i in (head..head + body).step_by(4) {
        // SAFETY: dst + i is 64-byte aligned, and the 4 pixels from it are writable (i + 4 ≤
        // v.len(); caller); v[i .. i + 4] is 16 readable f32.
        unsafe {
            _mm512_stream_ps(dst.add(i).cast::<f32>(), _mm512_loadu_ps(v[i..].as_ptr().cast()))
        };
    }
    // SAFETY: the rest, as the caller's contract.
    unsafe { stream_store_px(dst.add(head + body), &v[head + body..]) };
}

/// Orders the non-temporal stores of [`stream_store`] and [`stream_store_px`] before everything after (a no-op
/// elsewhere than x86-64).
#[inline(always)]
pub(crate) fn store_fence() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `sfence` has no preconditions (SSE is baseline on x86-64).
    unsafe {
        std::arch::x86_64::_mm_sfence()
    };
}

/// Asks the L2 cache for the line of `v` (a no-op elsewhere than x86-64).
#[inline(always)]
fn prefetch_l2<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(
            (v as *const T).cast::<i8>(),
        );
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// Marks a pixel whose window is wider than 2 px, degenerate or not finite: it takes the
/// scalar [`resample_px`].
const SPECIAL: i32 = i32::MIN;

/// Lines longer than this take the scalar path (the tap index is an `i32`).
const MAX_VECTOR_LINE: usize = 1 << 30;

/// Taps of a batch of output pixels: first source tap (or [`SPECIAL`]), the three taps
/// `j, j + 1, j + 2` clamped to the line, as element offsets (see [`taps_at`]; computed in
/// the vector loop, so that the sums need no branch at the line's ends and no address
/// arithmetic), and three weights.
#[derive(Default)]
pub(crate) struct Taps {
    j: Vec<i32>,
    t0: Vec<i32>,
    t1: Vec<i32>,
    t2: Vec<i32>,
    w0: Vec<f32>,
    w1: Vec<f32>,
    w2: Vec<f32>,
}

impl Taps {
    fn resize(&mut self, len: usize) {
        if self.j.len() < len {
            self.j.resize(len, 0);
            self.t0.resize(len, 0);
            self.t1.resize(len, 0);
            self.t2.resize(len, 0);
            self.w0.resize(len, 0.0);
            self.w1.resize(len, 0.0);
            self.w2.resize(len, 0.0);
        }
    }
}

/// Computes the taps of output pixels `i = 0..lo.len()` whose mapped intervals are
/// `[lo[i], hi[i]]` on a source line of `1 ≤ n ≤ MAX_VECTOR_LINE` pixels: exactly the arithmetic
/// of [`resample_px`] and its three-tap case, for a whole batch (vectorisable, no branches).
/// The clamped taps lie in `0..n` whatever the input (also for [`SPECIAL`] pixels). Returns
/// whether some pixel is [`SPECIAL`] (so that the sums of the usual case need no test per
/// pixel).
#[inline(always)]
pub(crate) fn taps(lo: &[f64], hi: &[f64], n: usize, wmin: f64, t: &mut Taps) -> bool {
    taps_at(lo, hi, n, wmin, [u32::MAX, 1, 0, 0], t)
}

/// [`taps`], with the clamped taps turned into element offsets
/// `(tap & mask) · stride + col0 + i · step`, where `at = [mask, stride, col0, step]` (the
/// caller makes sure they fit in `u32`).
#[inline(always)]
pub(crate) fn taps_at(
    lo: &[f64],
    hi: &[f64],
    n: usize,
    wmin: f64,
    at: [u32; 4],
    t: &mut Taps,
) -> bool {
    const BIG: f64 = crate::grid::BIG;
    const OFF: f64 = 8192.0; // a ≥ −½ − BIG: a + ½ + OFF > 0, so truncation is the floor
    let len = lo.len();
    assert!(n <= MAX_VECTOR_LINE, "line of {n} pixels");
    t.resize(len);
    let (hi, j, w0, w1, w2) =
        (&hi[..len], &mut t.j[..len], &mut t.w0[..len], &mut t.w1[..len], &mut t.w2[..len]);
    let (t0, t1, t2) = (&mut t.t0[..len], &mut t.t1[..len], &mut t.t2[..len]);
    let last = n as i32 - 1;
    let nf = n as f64;
    let (lim_lo, lim_hi) = (-0.5 - BIG, nf - 0.5 + BIG);
    let mut special = false;
    for i in 0..len {
        let (l, h) = (lo[i], hi[i]);
        let m = 0.5 * (l + h);
        let ww = (h - l).abs().max(wmin);
        let a = (m - 0.5 * ww).max(lim_lo).min(lim_hi);
        let b = (m + 0.5 * ww).max(lim_lo).min(lim_hi);
        let w = if b - a > 0.0 { b - a } else { ww };
        // False for NaN.
        let ok = (1e-9..=2.0).contains(&w);
        let inv = 1.0 / w;
        // SAFETY: `a` is clamped to [−½ − BIG, n − ½ + BIG] (`max` drops a NaN), so
        // a + ½ + OFF lies in [OFF − BIG, n + BIG + OFF] ⊂ (0, 2³¹) for n ≤ MAX_VECTOR_LINE.
        let ja = unsafe { (a + 0.5 + OFF).to_int_unchecked::<i32>() } - OFF as i32;
        let e0 = ja as f64 - 0.5;
        let (e1, e2) = (e0 + 1.0, e0 + 2.0);
        w0[i] = ((b.min(e0 + 1.0) - a.max(e0)).max(0.0) * inv) as f32;
        w1[i] = ((b.min(e1 + 1.0) - a.max(e1)).max(0.0) * inv) as f32;
        w2[i] = ((b.min(e2 + 1.0) - a.max(e2)).max(0.0) * inv) as f32;
        j[i] = if ok { ja } else { SPECIAL };
        special |= !ok;
        let [mask, stride, col0, step] = at;
        let col = col0.wrapping_add((i as u32).wrapping_mul(step));
        let off = |tap: i32| {
            ((tap.max(0).min(last) as u32 & mask).wrapping_mul(stride)).wrapping_add(col) as i32
        };
        t0[i] = off(ja);
        t1[i] = off(ja + 1);
        t2[i] = off(ja + 2);
    }
    special
}

/// `Σₖ wₖ · p[k]` over three pixels, in the order of [`resample_px`]'s accumulation.
///
/// On x86-64 the four channels are one SSE vector (SSE is baseline there): the same
/// operations in the same order, so the same bits, and the loops around it are not
/// re-vectorised across pixels (the compiler's channel-by-channel gathers cost twice as many
/// instructions).
#[inline(always)]
fn sum3(p0: &[f32; 4], p1: &[f32; 4], p2: &[f32; 4], w0: f32, w1: f32, w2: f32) -> [f32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_add_ps, _mm_loadu_ps, _mm_mul_ps, _mm_set1_ps, _mm_setzero_ps, _mm_storeu_ps,
        };
        let mut acc = [0.0f32; 4];
        // SAFETY: each pointer addresses 4 readable (or, for `acc`, writable) f32; SSE is
        // baseline on x86-64.
        unsafe {
            let s = _mm_add_ps(
                _mm_setzero_ps(),
                _mm_mul_ps(_mm_loadu_ps(p0.as_ptr()), _mm_set1_ps(w0)),
            );
            let s = _mm_add_ps(s, _mm_mul_ps(_mm_loadu_ps(p1.as_ptr()), _mm_set1_ps(w1)));
            let s = _mm_add_ps(s, _mm_mul_ps(_mm_loadu_ps(p2.as_ptr()), _mm_set1_ps(w2)));
            _mm_storeu_ps(acc.as_mut_ptr(), s);
        }
        acc
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut acc = [0.0f32; 4];
        for c in 0..4 {
            acc[c] = ((0.0 + p0[c] * w0) + p1[c] * w1) + p2[c] * w2;
        }
        acc
    }
}

/// The three-tap sums of `out.len()` output pixels (taps `t₀, t₁, t₂` as element offsets into
/// `px`, weights `w₀, w₁, w₂`), four pixels per AVX-512 register wherever each tap of four
/// neighbouring output pixels is four neighbouring pixels of `px` (pass 1 at a scale near 1,
/// pass 2 where four columns read the same rows) or, with two masked loads, pixels of two such
/// runs (`tₖ[i + l]` is `tₖ[i] + l` or `tₖ[i + 3] − 3 + l` for each lane `l`: pass 1 at other
/// scales, pass 2 where the rows change inside the group); otherwise pixel by pixel with
/// [`sum3`].
/// Every lane does the operations of [`sum3`] in its order (`0 + p₀w₀`, then `+ p₁w₁`, then
/// `+ p₂w₂`, no fused multiply-add), so the bits are those of [`sum3`]. `prefetch(i)` is
/// Before each group of four pixels, the cache is asked for what the next call will read:
/// the same pixels of `next` (pass 1: the next source line), or, when `below` is
/// `Some((stride, span))` (pass 2 in a ring of `span` elements), the pixel one row below
/// `t₁[i]`.
///
/// # Safety
/// The CPU has AVX-512 F/VL/DQ; `t₀, t₁, t₂, w₀, w₁, w₂` hold at least `out.len()` values and
/// every offset `tₖ[i]`, `i < out.len()`, is below `px.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
#[inline]
unsafe fn sums_avx512(
    px: &[[f32; 4]],
    t: [&[i32]; 3],
    w: [&[f32]; 3],
    out: &mut [[f32; 4]],
    next: &[[f32; 4]],
    below: Option<(usize, usize)>,
) {
    use std::arch::x86_64::{
        _mm_cmpeq_epi32_mask, _mm_loadu_ps, _mm_loadu_si128, _mm_set1_epi32, _mm_setr_epi32,
        _mm_sub_epi32, _mm512_add_ps, _mm512_castps128_ps512, _mm512_loadu_ps,
        _mm512_mask_loadu_ps, _mm512_maskz_loadu_ps, _mm512_mul_ps, _mm512_permutexvar_ps,
        _mm512_setr_epi32, _mm512_setzero_ps, _mm512_storeu_ps,
    };
    let len = out.len();
    let base = px.as_ptr().cast::<f32>();
    let iota = _mm_setr_epi32(0, 1, 2, 3);
    // Lane 4p + c of a register of four pixels takes the weight of pixel p.
    let spread = _mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3);
    let groups = len / 4;
    for g in 0..groups {
        let i = 4 * g;
        match below {
            None => {
                if let Some(p) = next.get(i) {
                    prefetch_l2(p);
                }
            }
            Some((stride, span)) => {
                // SAFETY: i < len.
                let b = unsafe { *t[1].get_unchecked(i) } as u32 as usize + stride;
                if let Some(p) = px.get(if b >= span { b - span } else { b }) {
                    prefetch_l2(p);
                }
            }
        }
        // For each k, the lanes l < 4 with tₖ[i + l] = tₖ[i] + l (run A) and those with
        // tₖ[i + l] = tₖ[i + 3] − 3 + l (run B).
        let (mut run_a, mut run_b) = ([0u8; 3], [0u8; 3]);
        for k in 0..3 {
            // SAFETY: i + 4 ≤ len, and the slices hold at least len values (caller).
            let (v, first, last) = unsafe {
                let tk = t[k].as_ptr().add(i);
                (_mm_loadu_si128(tk.cast()), *tk, *tk.add(3))
            };
            let d = _mm_sub_epi32(v, iota);
            run_a[k] = _mm_cmpeq_epi32_mask(d, _mm_set1_epi32(first));
            run_b[k] = _mm_cmpeq_epi32_mask(d, _mm_set1_epi32(last.wrapping_sub(3)));
        }
        let runs = run_a[0] & run_a[1] & run_a[2];
        let two_runs = (run_a[0] | run_b[0]) & (run_a[1] | run_b[1]) & (run_a[2] | run_b[2]);
        if runs == 0xf {
            let mut s = _mm512_setzero_ps();
            for k in 0..3 {
                // SAFETY: tₖ[i + l] = tₖ[i] + l for l < 4 (just checked), and each is below
                // px.len() (caller): the 16 f32 from pixel tₖ[i] are readable. The weights as
                // above.
                let (p, wk) = unsafe {
                    let tk = *t[k].get_unchecked(i) as usize;
                    (_mm512_loadu_ps(base.add(4 * tk)), _mm_loadu_ps(w[k].as_ptr().add(i)))
                };
                let wk = _mm512_permutexvar_ps(spread, _mm512_castps128_ps512(wk));
                s = _mm512_add_ps(s, _mm512_mul_ps(p, wk));
            }
            // SAFETY: i + 4 ≤ len: the four pixels (16 f32) of out from i are writable.
            unsafe { _mm512_storeu_ps(out.as_mut_ptr().add(i).cast(), s) };
        } else if two_runs == 0xf {
            // Each tap's four pixels come from two runs (a scale away from 1 in pass 1, a row
            // change inside the group in pass 2): two masked loads per tap, the lanes of run A
            // from pixel tₖ[i], the others from pixel tₖ[i + 3] − 3. A masked-out lane reads
            // nothing (and cannot fault), so only pixels the group uses are read.
            let mut s = _mm512_setzero_ps();
            for k in 0..3 {
                let lanes_a = LANES[run_a[k] as usize];
                // SAFETY: lane l of run A reads pixel tₖ[i] + l = tₖ[i + l], lane l of run B
                // pixel tₖ[i + 3] − 3 + l = tₖ[i + l]: below px.len() (caller). Every lane is
                // in run A or B (just checked); the pointers are only formed with wrapping
                // arithmetic and read through the lanes of their mask. The weights as above.
                let (p, wk) = unsafe {
                    let (a, b) = (*t[k].get_unchecked(i), *t[k].get_unchecked(i + 3));
                    let pa = base.wrapping_add(4 * (a as u32 as usize));
                    let pb = base.wrapping_add(4 * (b as u32 as usize)).wrapping_sub(12);
                    let p = _mm512_maskz_loadu_ps(lanes_a, pa);
                    (_mm512_mask_loadu_ps(p, !lanes_a, pb), _mm_loadu_ps(w[k].as_ptr().add(i)))
                };
                let wk = _mm512_permutexvar_ps(spread, _mm512_castps128_ps512(wk));
                s = _mm512_add_ps(s, _mm512_mul_ps(p, wk));
            }
            // SAFETY: as above.
            unsafe { _mm512_storeu_ps(out.as_mut_ptr().add(i).cast(), s) };
        } else {
            for l in i..i + 4 {
                // SAFETY: l < len; the offsets are below px.len() (caller).
                out[l] = unsafe { sum3_at(px, t, w, l) };
            }
        }
    }
    for l in 4 * groups..len {
        // SAFETY: as above.
        out[l] = unsafe { sum3_at(px, t, w, l) };
    }
}

/// The 16-lane mask of f32 lanes `4p .. 4p + 4` for each pixel `p` of a 4-bit mask.
#[cfg(target_arch = "x86_64")]
const LANES: [u16; 16] = {
    let mut m = [0u16; 16];
    let mut b = 0;
    while b < 16 {
        let mut p = 0;
        while p < 4 {
            if b >> p & 1 == 1 {
                m[b] |= 0xf << (4 * p);
            }
            p += 1;
        }
        b += 1;
    }
    m
};

/// [`sum3`] of output pixel `l`.
///
/// # Safety
/// `l` is below the lengths of `t` and `w`, and the offsets `tₖ[l]` below `px.len()`.
#[inline(always)]
unsafe fn sum3_at(px: &[[f32; 4]], t: [&[i32]; 3], w: [&[f32]; 3], l: usize) -> [f32; 4] {
    // SAFETY: by the caller's contract.
    unsafe {
        let (i0, i1, i2) = (*t[0].get_unchecked(l), *t[1].get_unchecked(l), *t[2].get_unchecked(l));
        sum3(
            px.get_unchecked(i0 as u32 as usize),
            px.get_unchecked(i1 as u32 as usize),
            px.get_unchecked(i2 as u32 as usize),
            *w[0].get_unchecked(l),
            *w[1].get_unchecked(l),
            *w[2].get_unchecked(l),
        )
    }
}

/// Resamples one contiguous line `src` (`src.len() ≤ MAX_VECTOR_LINE`): output pixel `k`
/// averages `src` over the mapped interval `[bounds[k], bounds[k + 1]]`. `next` (the line
/// read after this one, or nothing) is fetched into the cache meanwhile: the hardware
/// prefetchers stop at every page.
#[inline(always)]
pub(crate) fn resample_line(
    isa: Isa,
    src: &[[f32; 4]],
    next: &[[f32; 4]],
    bounds: &[f64],
    wmin: f64,
    t: &mut Taps,
    out: &mut [[f32; 4]],
) {
    let n = src.len();
    let len = out.len();
    if n > MAX_VECTOR_LINE {
        let line = Strided { px: src, base: 0, stride: 1, n, mask: usize::MAX };
        for (k, o) in out.iter_mut().enumerate() {
            *o = resample_px(line, bounds[k], bounds[k + 1], wmin);
        }
        return;
    }
    let special = taps(&bounds[..len], &bounds[1..=len], n, wmin, t);
    let (j, w0, w1, w2) = (&t.j[..len], &t.w0[..len], &t.w1[..len], &t.w2[..len]);
    let (t0, t1, t2) = (&t.t0[..len], &t.t1[..len], &t.t2[..len]);
    if !special {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx512 {
            // SAFETY: `Isa::Avx512` only comes from `Isa::detect` and `Isa::available`, which
            // checked the features; `taps` filled `len` values and clamped the taps to 0..n.
            unsafe { sums_avx512(src, [t0, t1, t2], [w0, w1, w2], out, next, None) };
            return;
        }
        let _ = isa;
        // The usual case: no scalar call in the loop, so its pointers stay in registers.
        // In blocks of a cache line, each after asking for the same pixels of the next line
        // (spread out, as the cache's queue of misses is short).
        for start in (0..len).step_by(4) {
            let end = (start + 4).min(len);
            if let Some(px) = next.get(start) {
                prefetch_l2(px);
            }
            for i in start..end {
                let (i0, i1, i2) = (t0[i] as usize, t1[i] as usize, t2[i] as usize);
                // SAFETY: `taps` clamped the taps to 0..n.
                let (p0, p1, p2) = unsafe {
                    (src.get_unchecked(i0), src.get_unchecked(i1), src.get_unchecked(i2))
                };
                out[i] = sum3(p0, p1, p2, w0[i], w1[i], w2[i]);
            }
        }
        return;
    }
    for i in 0..len {
        let ja = j[i];
        if ja == SPECIAL {
            let line = Strided { px: src, base: 0, stride: 1, n, mask: usize::MAX };
            out[i] = resample_px(line, bounds[i], bounds[i + 1], wmin);
            continue;
        }
        let (i0, i1, i2) = (t0[i] as usize, t1[i] as usize, t2[i] as usize);
        // SAFETY: `taps` clamped the taps to 0..n.
        let (p0, p1, p2) =
            unsafe { (src.get_unchecked(i0), src.get_unchecked(i1), src.get_unchecked(i2)) };
        out[i] = sum3(p0, p1, p2, w0[i], w1[i], w2[i]);
    }
}

/// Resamples the columns `x0 .. x0 + out.len()` of the `stride`-wide image `img` (`n` rows,
/// `n ≤ MAX_VECTOR_LINE`) for one output row: output pixel `i` averages column `x0 + i` over
/// the rows `[lo[i], hi[i]]`. Row `j` is stored at row `j & mask` of `img` (a ring of
/// `mask + 1` rows, a power of two; `usize::MAX` for a whole image).
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one kernel call per row and tile")]
pub(crate) fn resample_columns(
    isa: Isa,
    img: &[[f32; 4]],
    stride: usize,
    n: usize,
    x0: usize,
    mask: usize,
    lo: &[f64],
    hi: &[f64],
    wmin: f64,
    t: &mut Taps,
    out: &mut [[f32; 4]],
) {
    let len = out.len();
    // Rows j ≤ n − 1 are stored at j & mask ≤ min(n − 1, mask).
    let stored = n.min(mask.saturating_add(1));
    assert!(
        x0 + len <= stride && img.len() >= stride * stored && n >= 1,
        "column block inside the image"
    );
    // Element offsets in u32 (and the mask of a ring in u32).
    let small = stride * stored <= u32::MAX as usize && (mask == usize::MAX || mask < 1 << 31);
    if n > MAX_VECTOR_LINE || !small {
        for (i, o) in out.iter_mut().enumerate() {
            let col = Strided { px: img, base: x0 + i, stride, n, mask };
            *o = resample_px(col, lo[i], hi[i], wmin);
        }
        return;
    }
    let at = [mask as u32, stride as u32, x0 as u32, 1];
    let special = taps_at(&lo[..len], &hi[..len], n, wmin, at, t);
    let (j, w0, w1, w2) = (&t.j[..len], &t.w0[..len], &t.w1[..len], &t.w2[..len]);
    let (t0, t1, t2) = (&t.t0[..len], &t.t1[..len], &t.t2[..len]);
    if !special {
        // The usual case: no scalar call in the loop, so its pointers stay in registers.
        // Every 4 pixels (a cache line), the line below the middle tap is asked for: the
        // next output row's taps are usually one row further down, in a row the cache may
        // have let go since pass 1 wrote it.
        let span = stride * stored;
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx512 {
            let below = Some((stride, span));
            // SAFETY: `Isa::Avx512` only comes from `Isa::detect` and `Isa::available`, which
            // checked the features; every offset is below stride · stored ≤ img.len() (see
            // below).
            unsafe { sums_avx512(img, [t0, t1, t2], [w0, w1, w2], out, &[], below) };
            return;
        }
        let _ = isa;
        for start in (0..len).step_by(4) {
            let end = (start + 4).min(len);
            for i in start..end {
                // Offsets (row & mask) · stride + x0 + i, row clamped to 0..n by `taps_at`.
                let (i0, i1, i2) =
                    (t0[i] as u32 as usize, t1[i] as u32 as usize, t2[i] as u32 as usize);
                // SAFETY: (row & mask) < stored and x0 + i < stride, so every offset is below
                // stride · stored ≤ img.len() (asserted), and fits in u32 (checked above).
                let (p0, p1, p2) = unsafe {
                    (img.get_unchecked(i0), img.get_unchecked(i1), img.get_unchecked(i2))
                };
                out[i] = sum3(p0, p1, p2, w0[i], w1[i], w2[i]);
            }
            let below = t1[start] as u32 as usize + stride;
            prefetch_l2(&img[if below >= span { below - span } else { below }]);
        }
        return;
    }
    for i in 0..len {
        let x = x0 + i;
        let ja = j[i];
        if ja == SPECIAL {
            let col = Strided { px: img, base: x, stride, n, mask };
            out[i] = resample_px(col, lo[i], hi[i], wmin);
            continue;
        }
        let (i0, i1, i2) = (t0[i] as u32 as usize, t1[i] as u32 as usize, t2[i] as u32 as usize);
        // SAFETY: as above.
        let (p0, p1, p2) =
            unsafe { (img.get_unchecked(i0), img.get_unchecked(i1), img.get_unchecked(i2)) };
        out[i] = sum3(p0, p1, p2, w0[i], w1[i], w2[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in `[0, 1)`.
    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn image(n: usize, seed: u64) -> Vec<[f32; 4]> {
        let mut r = rng(seed);
        (0..n).map(|_| [r() as f32, r() as f32, r() as f32 - 0.5, 1.0]).collect()
    }

    /// Bounds mixing gentle maps, minification, magnification, the image edges, far outside,
    /// reversed intervals, zero width and NaN.
    fn bounds(len: usize, n: usize, seed: u64) -> Vec<f64> {
        let mut r = rng(seed);
        let mut v = Vec::with_capacity(len + 1);
        let mut x = -3.0;
        for k in 0..=len {
            let step = match k % 97 {
                13 => 2.7 + r(),
                14 => -0.8 * r(),
                15 => 0.0,
                _ => 0.3 + 1.2 * r(),
            };
            x += step * n as f64 / len as f64;
            v.push(x);
        }
        if len >= 20 {
            v[len / 3] = f64::NAN;
            v[len / 2] = -1e7;
            v[len / 2 + 5] = 1e7;
        }
        v
    }

    /// Bounds of a gentle map: scales 0.9–1.1, so that most groups of four pixels read four
    /// neighbouring source pixels and some do not (the vector and the per-pixel sums).
    fn gentle(len: usize, seed: u64) -> Vec<f64> {
        let mut r = rng(seed);
        let mut x = 1.3;
        (0..=len)
            .map(|_| {
                x += 0.9 + 0.2 * r();
                x
            })
            .collect()
    }

    #[test]
    fn kernel_matches_the_scalar_resampler() {
        for isa in Isa::available() {
            for &(n, len) in &[(1usize, 7usize), (2, 9), (37, 50), (200, 131), (300, 263)] {
                let src = image(n, n as u64);
                for wmin in [1.0, 0.0] {
                    for b in [bounds(len, n, 3 + n as u64), gentle(len, n as u64)] {
                        let mut out = vec![[0.0f32; 4]; len];
                        resample_line(isa, &src, &[], &b, wmin, &mut Taps::default(), &mut out);
                        let line = Strided { px: &src, base: 0, stride: 1, n, mask: usize::MAX };
                        for k in 0..len {
                            let want = resample_px(line, b[k], b[k + 1], wmin);
                            assert_eq!(out[k], want, "{isa:?} n {n} k {k}");
                        }
                    }
                }
            }
        }
    }

    /// Scales away from 1 (magnification 0.7–0.8 and minification 1.2–1.4), where most groups
    /// of four output pixels read each tap from two runs of neighbouring source pixels.
    #[test]
    fn kernel_matches_the_scalar_resampler_away_from_scale_one() {
        for isa in Isa::available() {
            for (n, len, s0, ds) in [(97usize, 120usize, 0.7, 0.1), (300, 230, 1.2, 0.2)] {
                let src = image(n, 11 + n as u64);
                let mut r = rng(n as u64);
                let mut x = -0.4;
                let b: Vec<f64> = (0..=len)
                    .map(|_| {
                        x += s0 + ds * r();
                        x
                    })
                    .collect();
                for wmin in [1.0, 0.0] {
                    let mut out = vec![[0.0f32; 4]; len];
                    resample_line(isa, &src, &[], &b, wmin, &mut Taps::default(), &mut out);
                    let line = Strided { px: &src, base: 0, stride: 1, n, mask: usize::MAX };
                    for k in 0..len {
                        let want = resample_px(line, b[k], b[k + 1], wmin);
                        assert_eq!(out[k], want, "{isa:?} n {n} k {k} wmin {wmin}");
                    }
                }
            }
        }
    }

    /// The AVX-512 sums on taps made to be two runs per group (every split of the lanes, runs
    /// at both ends of the pixels), one run, and neither, against [`sum3`] pixel by pixel.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_sums_of_two_runs_match_the_per_pixel_sums() {
        if Isa::detect() != Isa::Avx512 {
            return;
        }
        let n = 40usize;
        let px = image(n, 21);
        let mut r = rng(5);
        let mut pick = |m: usize| ((r() * m as f64) as usize).min(m - 1);
        let (mut t, mut w) = ([vec![], vec![], vec![]], [vec![], vec![], vec![]]);
        let groups = 600;
        for g in 0..groups {
            for k in 0..3 {
                let group: [usize; 4] = loop {
                    let (a, b, split) = (pick(n), pick(n), pick(16));
                    // One tap of a group unrelated to runs (the others two runs).
                    let free = g % 5 == 1 && k == g / 5 % 3;
                    let lane = |l: usize| match g % 5 {
                        // One run.
                        0 => Some(a.min(n - 4) + l),
                        _ if free => Some(pick_free(a, b, l, n)),
                        // Lane 0 from run A, lane 3 from run B, lanes 1 and 2 from either.
                        _ if l == 0 => Some(a),
                        _ if l == 3 => Some(b),
                        _ if split >> l & 1 == 1 => (a + l < n).then_some(a + l),
                        _ => (b + l).checked_sub(3),
                    };
                    if let [Some(l0), Some(l1), Some(l2), Some(l3)] = [0, 1, 2, 3].map(lane) {
                        break [l0, l1, l2, l3];
                    }
                };
                t[k].extend(group.map(|v| v as i32));
                w[k].extend((0..4).map(|l| 0.2 + 0.1 * (l + k) as f32 + 0.01 * g as f32));
            }
        }
        // Not a multiple of four: a tail of per-pixel sums.
        let len = 4 * groups - 3;
        let mut out = vec![[0.0f32; 4]; len];
        let (tk, wk) = ([&t[0][..], &t[1], &t[2]], [&w[0][..], &w[1], &w[2]]);
        // SAFETY: the CPU has AVX-512 (checked); the offsets are below n = px.len().
        unsafe { sums_avx512(&px, tk, wk, &mut out, &[], None) };
        for l in 0..len {
            // SAFETY: as above.
            let want = unsafe { sum3_at(&px, tk, wk, l) };
            assert_eq!(out[l], want, "pixel {l} taps {:?}", tk.map(|t| t[l]));
        }
    }

    /// A tap for lane `l` unrelated to runs.
    #[cfg(target_arch = "x86_64")]
    fn pick_free(a: usize, b: usize, l: usize, n: usize) -> usize {
        (a * 7 + b * 3 + l * 11) % n
    }

    #[test]
    fn column_kernel_matches_the_scalar_resampler() {
        let (w, h) = (23usize, 41usize);
        let img = image(w * h, 9);
        let lo = bounds(w, h, 5);
        let hi: Vec<f64> = lo.iter().enumerate().map(|(i, v)| v + 0.4 * (i % 7) as f64).collect();
        // Rows that stay the same over runs of columns (and change inside some groups of
        // four), in a ring of 16 rows holding rows 24..40.
        let (lo_g, hi_g): (Vec<f64>, Vec<f64>) =
            (0..w).map(|i| (30.2 + 0.1 * i as f64, 31.0 + 0.1 * i as f64)).unzip();
        let mut ring = vec![[f32::NAN; 4]; 16 * w];
        for j in 24..h {
            ring[(j & 15) * w..][..w].copy_from_slice(&img[j * w..][..w]);
        }
        for isa in Isa::available() {
            for x0 in [0usize, 5] {
                let len = w - x0;
                for (px, mask, lo, hi, wmin) in [
                    (&img, usize::MAX, &lo, &hi, 1.0),
                    (&img, usize::MAX, &lo_g, &hi_g, 1.0),
                    (&ring, 15, &lo_g, &hi_g, 0.0),
                ] {
                    let mut out = vec![[0.0f32; 4]; len];
                    let t = &mut Taps::default();
                    resample_columns(isa, px, w, h, x0, mask, lo, hi, wmin, t, &mut out);
                    for i in 0..len {
                        let col =
                            Strided { px: &img, base: x0 + i, stride: w, n: h, mask: usize::MAX };
                        let want = resample_px(col, lo[i], hi[i], wmin);
                        assert_eq!(out[i], want, "{isa:?} x {} mask {mask}", x0 + i);
                    }
                }
            }
        }
    }
}
