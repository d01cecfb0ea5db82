//! The local-basis FFD kernel with vertices across SIMD lanes (AVX-512: 8, AVX2: 4).
//!
//! The per-vertex setup (local coordinates, cells, tap weights) runs in lanes. The 4×4×4 tap
//! contraction broadcasts each tap of one cell to every lane, so a block of lanes that share a
//! cell costs 16 × (1 mul + 12 FMA) instead of 64 gathered taps per vertex. A block whose lanes
//! fall in several cells runs the contraction once per distinct cell and keeps each lane's own
//! result, so the result never depends on how vertices are grouped: the binding sorts vertices
//! by cell at bind time ([`CellOrder`]) only to make such blocks rare.
//!
//! Every lane does the scalar kernel's operations in the scalar kernel's order
//! (`local_rows`, then `Σ_a ax[a]·wu[a]`, then `finish`), so all paths give the same bits.

use geom::DVec3;

use super::{Kernel, MEMBERSHIP_EPS, OutsidePolicy, local_axis};
use crate::basis::Basis;
use crate::lattice::Lattice;

/// One SIMD register of `f64` lanes. Every method executes the target's vector instructions:
/// callers must have checked the CPU features.
#[cfg(target_arch = "x86_64")]
pub(super) trait Lanes: Copy {
    /// Lanes per register.
    const N: usize;
    unsafe fn splat(x: f64) -> Self;
    /// `N` values from `p`.
    unsafe fn load(p: *const f64) -> Self;
    /// `N` values to `p`.
    unsafe fn store(self, p: *mut f64);
    unsafe fn add(self, o: Self) -> Self;
    unsafe fn sub(self, o: Self) -> Self;
    unsafe fn mul(self, o: Self) -> Self;
    /// `self · b + c` with one rounding.
    unsafe fn fma(self, b: Self, c: Self) -> Self;
    unsafe fn min(self, o: Self) -> Self;
    unsafe fn max(self, o: Self) -> Self;
    unsafe fn floor(self) -> Self;
    /// Bit `l` set where lane `l` of `self` equals that of `o`.
    unsafe fn eq_mask(self, o: Self) -> u32;
    /// x, y, z of `N` consecutive `DVec3` (`3N` f64) at `p`.
    unsafe fn load_xyz(p: *const f64) -> [Self; 3];
    /// Stores x, y, z as `N` consecutive `DVec3` at `p`.
    unsafe fn store_xyz(v: [Self; 3], p: *mut f64);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::Lanes;

    /// 8 lanes (AVX-512F).
    #[derive(Clone, Copy)]
    pub(in crate::ffd) struct V8(__m512d);
    /// 4 lanes (AVX2 + FMA).
    #[derive(Clone, Copy)]
    pub(in crate::ffd) struct V4(__m256d);

    // SAFETY (every method): the caller guarantees the CPU features (trait contract) and, for
    // loads and stores, `N` readable/writable f64 at the pointer.
    impl Lanes for V8 {
        const N: usize = 8;
        #[inline(always)]
        unsafe fn splat(x: f64) -> Self {
            unsafe { V8(_mm512_set1_pd(x)) }
        }
        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            unsafe { V8(_mm512_loadu_pd(p)) }
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { _mm512_storeu_pd(p, self.0) }
        }
        #[inline(always)]
        unsafe fn add(self, o: Self) -> Self {
            unsafe { V8(_mm512_add_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn sub(self, o: Self) -> Self {
            unsafe { V8(_mm512_sub_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn mul(self, o: Self) -> Self {
            unsafe { V8(_mm512_mul_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn fma(self, b: Self, c: Self) -> Self {
            unsafe { V8(_mm512_fmadd_pd(self.0, b.0, c.0)) }
        }
        #[inline(always)]
        unsafe fn min(self, o: Self) -> Self {
            unsafe { V8(_mm512_min_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn max(self, o: Self) -> Self {
            unsafe { V8(_mm512_max_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn floor(self) -> Self {
            unsafe {
                V8(_mm512_roundscale_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0))
            }
        }
        #[inline(always)]
        unsafe fn eq_mask(self, o: Self) -> u32 {
            unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) as u32 }
        }
        #[inline(always)]
        unsafe fn load_xyz(p: *const f64) -> [Self; 3] {
            let (x, y, z) = unsafe { crate::ffd::load_xyz8(p) };
            [V8(x), V8(y), V8(z)]
        }
        #[inline(always)]
        unsafe fn store_xyz(v: [Self; 3], p: *mut f64) {
            unsafe { crate::ffd::store_xyz8(p, v[0].0, v[1].0, v[2].0, false) }
        }
    }

    impl Lanes for V4 {
        const N: usize = 4;
        #[inline(always)]
        unsafe fn splat(x: f64) -> Self {
            unsafe { V4(_mm256_set1_pd(x)) }
        }
        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            unsafe { V4(_mm256_loadu_pd(p)) }
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { _mm256_storeu_pd(p, self.0) }
        }
        #[inline(always)]
        unsafe fn add(self, o: Self) -> Self {
            unsafe { V4(_mm256_add_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn sub(self, o: Self) -> Self {
            unsafe { V4(_mm256_sub_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn mul(self, o: Self) -> Self {
            unsafe { V4(_mm256_mul_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn fma(self, b: Self, c: Self) -> Self {
            unsafe { V4(_mm256_fmadd_pd(self.0, b.0, c.0)) }
        }
        #[inline(always)]
        unsafe fn min(self, o: Self) -> Self {
            unsafe { V4(_mm256_min_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn max(self, o: Self) -> Self {
            unsafe { V4(_mm256_max_pd(self.0, o.0)) }
        }
        #[inline(always)]
        unsafe fn floor(self) -> Self {
            unsafe { V4(_mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0)) }
        }
        #[inline(always)]
        unsafe fn eq_mask(self, o: Self) -> u32 {
            unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0)) as u32 }
        }
        #[inline(always)]
        unsafe fn load_xyz(p: *const f64) -> [Self; 3] {
            unsafe {
                let g = |o: usize| {
                    V4(_mm256_set_pd(*p.add(9 + o), *p.add(6 + o), *p.add(3 + o), *p.add(o)))
                };
                [g(0), g(1), g(2)]
            }
        }
        #[inline(always)]
        unsafe fn store_xyz(v: [Self; 3], p: *mut f64) {
            unsafe {
                let mut a = [[0.0f64; 4]; 3];
                for c in 0..3 {
                    _mm256_storeu_pd(a[c].as_mut_ptr(), v[c].0);
                }
                for l in 0..4 {
                    for c in 0..3 {
                        *p.add(3 * l + c) = a[c][l];
                    }
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use x86::{V4, V8};

/// Most lanes of any [`Lanes`] type (scratch arrays are this long).
pub(super) const MAX_LANES: usize = 8;

/// [`crate::basis::cubic_weights`] in lanes: the same operations in the same order.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn cubic_weights_v<V: Lanes>(basis: Basis, t: V) -> [V; 4] {
    // SAFETY: the caller guarantees the CPU features (trait contract).
    unsafe {
        let s = V::splat;
        let t2 = t.mul(t);
        let t3 = t2.mul(t);
        match basis {
            Basis::Linear | Basis::Bernstein => [s(0.0), s(1.0).sub(t), t, s(0.0)],
            Basis::BSpline => {
                let k = s(1.0 / 6.0);
                // `-t3` is exact as `t3 · (−1)`, signed zeros included.
                let nt3 = t3.mul(s(-1.0));
                [
                    nt3.add(s(3.0).mul(t2)).sub(s(3.0).mul(t)).add(s(1.0)).mul(k),
                    s(3.0).mul(t3).sub(s(6.0).mul(t2)).add(s(4.0)).mul(k),
                    s(-3.0).mul(t3).add(s(3.0).mul(t2)).add(s(3.0).mul(t)).add(s(1.0)).mul(k),
                    t3.mul(k),
                ]
            }
            Basis::Cardinal | Basis::CatmullRom => {
                let fc = if basis == Basis::Cardinal {
                    crate::basis::CARDINAL_TENSION
                } else {
                    crate::basis::CATMULL_ROM_TENSION
                };
                [
                    s(-fc).mul(t3).add(s(2.0 * fc).mul(t2)).sub(s(fc).mul(t)),
                    s(2.0 - fc).mul(t3).add(s(fc - 3.0).mul(t2)).add(s(1.0)),
                    s(fc - 2.0).mul(t3).add(s(3.0 - 2.0 * fc).mul(t2)).add(s(fc).mul(t)),
                    s(fc).mul(t3).sub(s(fc).mul(t2)),
                ]
            }
        }
    }
}

/// [`local_axis`] in lanes: the tap weights and the padded base index (as `f64`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn local_axis_v<V: Lanes>(basis: Basis, n: usize, x: V, extrapolate: bool) -> ([V; 4], V) {
    // SAFETY: the caller guarantees the CPU features (trait contract).
    unsafe {
        let s = V::splat;
        if n == 1 {
            return ([s(0.0), s(1.0), s(0.0), s(0.0)], s(2.0));
        }
        let u = x.mul(s((n - 1) as f64));
        let f = u.floor();
        let (c, t) = if extrapolate {
            let c = f.max(s(0.0)).min(s((n - 2) as f64));
            (c, u.sub(c))
        } else {
            let c = f.max(s(-2.0)).min(s(n as f64));
            (c, u.sub(f))
        };
        (cubic_weights_v(basis, t), c.add(s(2.0)))
    }
}

/// `(Σ_a ax[a]·wu[a], …)` for x, y, z, where `ax[a] = Σ_{c,b} ΔP[base + b·su + c·sw + a]·wv_b·ww_c`
/// with the taps of one cell broadcast to every lane (`local_rows`' order).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn contract<V: Lanes>(
    d: [&[f64]; 3],
    base: usize,
    su: usize,
    sw: usize,
    w: &[[V; 4]; 3],
) -> [V; 3] {
    let last = base + 3 * su + 3 * sw + 4;
    assert!(d.iter().all(|d| last <= d.len()), "padded lattice too small");
    // SAFETY: every tap `o + a` with `o ≤ base + 3·su + 3·sw`, `a < 4` is in bounds (asserted);
    // CPU features by the caller.
    unsafe {
        let z = V::splat(0.0);
        let (mut ax, mut ay, mut az) = ([z; 4], [z; 4], [z; 4]);
        let [wu, wv, ww] = w;
        let (px, py, pz) = (d[0].as_ptr(), d[1].as_ptr(), d[2].as_ptr());
        for c in 0..4 {
            for bb in 0..4 {
                let wbc = wv[bb].mul(ww[c]);
                let o = base + bb * su + c * sw;
                for a in 0..4 {
                    ax[a] = V::splat(*px.add(o + a)).fma(wbc, ax[a]);
                    ay[a] = V::splat(*py.add(o + a)).fma(wbc, ay[a]);
                    az[a] = V::splat(*pz.add(o + a)).fma(wbc, az[a]);
                }
            }
        }
        let (mut x, mut y, mut zz) = (z, z, z);
        for a in 0..4 {
            x = ax[a].fma(wu[a], x);
            y = ay[a].fma(wu[a], y);
            zz = az[a].fma(wu[a], zz);
        }
        [x, y, zz]
    }
}

/// The per-apply constants of the lane kernel.
pub(super) struct LaneSetup<'a> {
    d: [&'a [f64]; 3],
    su: usize,
    sw: usize,
    res: [usize; 3],
    basis: [Basis; 3],
    inv: [[f64; 3]; 3],
    origin: [f64; 3],
    extrapolate: bool,
    untouched: bool,
}

impl<'a> LaneSetup<'a> {
    /// The constants of `k` with padded displacements `d` (policies other than `Falloff`).
    pub(super) fn new(k: &Kernel<'_>, padded: [usize; 3], d: &'a [Vec<f64>; 3]) -> Self {
        let frame = *k.lattice.frame();
        let (inv, origin) = (frame.inverse_axes(), frame.origin());
        LaneSetup {
            d: [&d[0][..], &d[1][..], &d[2][..]],
            su: padded[0],
            sw: padded[0] * padded[1],
            res: k.lattice.resolution(),
            basis: k.opts.basis,
            inv: [0, 1, 2].map(|a| [inv.x_axis[a], inv.y_axis[a], inv.z_axis[a]]),
            origin: origin.to_array(),
            extrapolate: matches!(k.opts.outside, OutsidePolicy::Extrapolate),
            untouched: matches!(k.opts.outside, OutsidePolicy::Untouched),
        }
    }
}

/// Deforms `src` (any length) through the lanes of `V`, calling `emit(i, block, len)` with
/// `block[..len] = P'[i..i + len]` once per block (the blocks cover `src` in order); `w` are the
/// vertex weights aligned with `src`.
///
/// # Safety
/// The CPU must have the features of `V` (AVX-512F for [`V8`], AVX2 + FMA for [`V4`]).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn local_lanes<V: Lanes>(
    ls: &LaneSetup<'_>,
    src: &[DVec3],
    w: Option<&[f64]>,
    mut emit: impl FnMut(usize, &[DVec3; MAX_LANES], usize),
) {
    let n = V::N;
    assert!(n <= MAX_LANES && w.is_none_or(|w| w.len() == src.len()), "lanes");
    // SAFETY (whole body): loads and stores of `n ≤ MAX_LANES` f64 on local arrays of
    // MAX_LANES; `contract` checks its own bounds; CPU features by the caller.
    unsafe {
        let s = V::splat;
        let inv = ls.inv.map(|r| r.map(|x| s(x)));
        let org = ls.origin.map(|x| s(x));
        let (lo, hi) = (-MEMBERSHIP_EPS, 1.0 + MEMBERSHIP_EPS);
        let mut tail;
        let mut res = [DVec3::ZERO; MAX_LANES];
        let mut b0 = 0;
        while b0 < src.len() {
            let len = n.min(src.len() - b0);
            let pts: *const f64 = if len == n {
                src.as_ptr().add(b0).cast()
            } else {
                tail = [src[src.len() - 1]; MAX_LANES];
                tail[..len].copy_from_slice(&src[b0..]);
                tail.as_ptr().cast()
            };
            let xyz = V::load_xyz(pts);
            let dv: [V; 3] = std::array::from_fn(|a| xyz[a].sub(org[a]));
            // glam's `inv * d`: ((x_axis·x + y_axis·y) + z_axis·z)
            let mut q: [V; 3] = std::array::from_fn(|a| {
                inv[a][0].mul(dv[0]).add(inv[a][1].mul(dv[1])).add(inv[a][2].mul(dv[2]))
            });
            let full: u32 = (1 << n) - 1;
            let mut live: u32 = (1 << len) - 1;
            if ls.untouched {
                let mut qa = [[0.0f64; MAX_LANES]; 3];
                for a in 0..3 {
                    q[a].store(qa[a].as_mut_ptr());
                }
                for l in 0..n {
                    let inside = (0..3).all(|a| qa[a][l] >= lo && qa[a][l] <= hi);
                    if !inside {
                        live &= !(1 << l);
                        for c in &mut qa {
                            c[l] = 0.5;
                        }
                    }
                }
                q = std::array::from_fn(|a| V::load(qa[a].as_ptr()));
            }
            let mut wts = [[s(0.0); 4]; 3];
            let mut cell = [s(0.0); 3];
            for a in 0..3 {
                (wts[a], cell[a]) = local_axis_v(ls.basis[a], ls.res[a], q[a], ls.extrapolate);
            }
            // small integers: exact in f64
            let base = cell[0].add(s(ls.su as f64).mul(cell[1])).add(s(ls.sw as f64).mul(cell[2]));
            let mut bases = [0.0f64; MAX_LANES];
            base.store(bases.as_mut_ptr());
            let b = bases[0];
            let same = base.eq_mask(s(b));
            let acc: [V; 3] = if same == full && live == full {
                contract(ls.d, b as usize, ls.su, ls.sw, &wts)
            } else {
                // several cells (or dead lanes): one contraction per distinct cell
                let mut acc = [[0.0f64; MAX_LANES]; 3];
                let mut todo = live;
                while todo != 0 {
                    let b = bases[todo.trailing_zeros() as usize];
                    let r = contract(ls.d, b as usize, ls.su, ls.sw, &wts);
                    let mut ra = [[0.0f64; MAX_LANES]; 3];
                    for a in 0..3 {
                        r[a].store(ra[a].as_mut_ptr());
                    }
                    for l in 0..n {
                        if (todo >> l) & 1 == 1 && bases[l] == b {
                            for a in 0..3 {
                                acc[a][l] = ra[a][l];
                            }
                            todo &= !(1 << l);
                        }
                    }
                }
                std::array::from_fn(|a| V::load(acc[a].as_ptr()))
            };
            // `finish`: P + disp · w (and disp · 1 = disp exactly)
            let o: [V; 3] = match w {
                None => std::array::from_fn(|a| xyz[a].add(acc[a])),
                Some(w) => {
                    let mut wl = [1.0f64; MAX_LANES];
                    wl[..len].copy_from_slice(&w[b0..b0 + len]);
                    let wv = V::load(wl.as_ptr());
                    std::array::from_fn(|a| xyz[a].add(acc[a].mul(wv)))
                }
            };
            V::store_xyz(o, res.as_mut_ptr().cast());
            if live != full {
                for l in 0..len {
                    if (live >> l) & 1 == 0 {
                        res[l] = src[b0 + l];
                    }
                }
            }
            emit(b0, &res, len);
            b0 += len;
        }
    }
}

/// [`local_lanes`] with 8 lanes.
///
/// # Safety
/// The CPU must have AVX-512F, AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) unsafe fn local_lanes_avx512(
    ls: &LaneSetup<'_>,
    src: &[DVec3],
    w: Option<&[f64]>,
    emit: impl FnMut(usize, &[DVec3; MAX_LANES], usize),
) {
    // SAFETY: the features of `V8` are enabled here.
    unsafe { local_lanes::<V8>(ls, src, w, emit) }
}

/// [`local_lanes`] with 4 lanes.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn local_lanes_avx2(
    ls: &LaneSetup<'_>,
    src: &[DVec3],
    w: Option<&[f64]>,
    emit: impl FnMut(usize, &[DVec3; MAX_LANES], usize),
) {
    // SAFETY: the features of `V4` are enabled here.
    unsafe { local_lanes::<V4>(ls, src, w, emit) }
}

/// The vertices regrouped by [`CellOrder`] stay within aligned windows of this many, so the
/// scattered writes of a window land in 768 KiB of the output (cache-resident) rather than all
/// over it; a mesh's neighbouring vertices mostly share a window, so the passes saved are
/// nearly those of a global sort (UV sphere, 1M vertices, 64×8×8: 127,916 passes against
/// 125,000 sorted globally and 174,503 as is; 2 threads 6.1 ms against 6.9 ms).
pub(super) const ORDER_WINDOW: usize = 32768;

/// A bind-time permutation that groups the vertices by lattice cell, so the lanes of a block
/// share their taps ([`local_lanes`]); with a copy of the rest positions (and weights) in that
/// order. It only changes the speed: every vertex gets the same bits in any order.
#[derive(Clone, Debug)]
pub(super) struct CellOrder {
    /// `order[slot]` = the vertex index at that slot.
    pub(super) order: Vec<u32>,
    /// `rest[order[slot]]`.
    pub(super) rest: Vec<DVec3>,
    /// `weights[order[slot]]`.
    pub(super) weights: Option<Vec<f64>>,
}

impl CellOrder {
    /// The cell order of `rest` in `lattice` with the local bases of `opts`, if it saves enough
    /// contraction passes over the input order (`None` otherwise, or when not applicable).
    pub(super) fn new(rest: &[DVec3], lattice: &Lattice, opts: &super::FfdOptions) -> Option<Self> {
        if !opts.basis.iter().all(|b| b.is_local())
            || matches!(opts.outside, OutsidePolicy::Falloff { .. })
            || rest.len() > u32::MAX as usize
        {
            return None;
        }
        let res = lattice.resolution();
        let padded = res.map(|n| n as u64 + 6);
        if padded[0] * padded[1] * padded[2] > u32::MAX as u64 {
            return None;
        }
        let (su, sw) = (res[0] + 6, (res[0] + 6) * (res[1] + 6));
        let frame = *lattice.frame();
        let (inv, origin) = (frame.inverse_axes(), frame.origin());
        let extrapolate = matches!(opts.outside, OutsidePolicy::Extrapolate);
        let untouched = matches!(opts.outside, OutsidePolicy::Untouched);
        let (lo, hi) = (-MEMBERSHIP_EPS, 1.0 + MEMBERSHIP_EPS);
        // The cell key of every vertex, as the kernel computes it (dead vertices: none).
        let keys: Vec<u64> = rest
            .iter()
            .map(|p| {
                let d = *p - origin;
                let q = [0, 1, 2]
                    .map(|a| (inv.x_axis[a] * d.x + inv.y_axis[a] * d.y) + inv.z_axis[a] * d.z);
                if untouched && !q.iter().all(|c| *c >= lo && *c <= hi) {
                    return u64::MAX;
                }
                let b = [0, 1, 2].map(|a| local_axis(opts.basis[a], res[a], q[a], extrapolate).1);
                (b[0] + su * b[1] + sw * b[2]) as u64
            })
            .collect();
        let passes = |key: &dyn Fn(usize) -> u64| {
            let mut total = 0usize;
            for b0 in (0..rest.len()).step_by(MAX_LANES) {
                let mut seen = [u64::MAX; MAX_LANES];
                let mut k = 0;
                for i in b0..(b0 + MAX_LANES).min(rest.len()) {
                    let c = key(i);
                    if c != u64::MAX && !seen[..k].contains(&c) {
                        seen[k] = c;
                        k += 1;
                    }
                }
                total += k;
            }
            total
        };
        let mut packed: Vec<u64> = keys
            .iter()
            .enumerate()
            .map(|(i, k)| ((*k).min(u32::MAX as u64) << 32) | i as u64)
            .collect();
        // Sorted within windows of `ORDER_WINDOW` vertices only: a window's results are then
        // written within its own input range instead of all over the output.
        for window in packed.chunks_mut(ORDER_WINDOW) {
            window.sort_unstable();
        }
        let order: Vec<u32> = packed.iter().map(|p| *p as u32).collect();
        drop(packed);
        let as_is = passes(&|i| keys[i]);
        let sorted = passes(&|i| keys[order[i] as usize]);
        // The scattered stores cost about a fifth of a pass.
        if sorted as f64 * 1.2 >= as_is as f64 {
            return None;
        }
        let rest = order.iter().map(|&i| rest[i as usize]).collect();
        Some(CellOrder { order, rest, weights: None })
    }

    /// Sets the vertex weights (in vertex order).
    pub(super) fn set_weights(&mut self, w: &[f64]) {
        self.weights = Some(self.order.iter().map(|&i| w[i as usize]).collect());
    }
}
