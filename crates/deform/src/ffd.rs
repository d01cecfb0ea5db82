//! Free-form deformation (Sederberg & Parry 1986; §4.3.2): bind once, apply per frame.
//!
//! A vertex `P` is registered in the rest lattice by its local coordinates `(s, t, u)`
//! (Eqs. 4.3–4.5, [`Parallelepiped::to_local`]); the posed lattice then moves it to
//! ```text
//! P' = P + strength · w_P · Σ_ijk W_i(s) W_j(t) W_k(u) (P_ijk − P_ijk^rest)
//! ```
//! where `W` is the basis of each axis ([`Basis`]). This *displacement form* is what Blender's
//! lattice modifier and `PyGeM`'s FFD compute. For the Bernstein basis it equals the chapter's
//! Eq. 4.8, `P(s,t,u) = Σ_ijk C(l,i)C(m,j)C(n,k) (1−s)^(l−i) s^i (1−t)^(m−j) t^j (1−u)^(n−k) u^k P_ijk`,
//! **with the factor `P_ijk` that the printed Eq. 4.8 omits (erratum)**, because the
//! Bernstein basis has linear precision; it also stays well defined on an axis with a single
//! control point (degree 0), where the position form would collapse the box.

use std::fmt;

use geom::{DMat3, DVec3};
use rayon::prelude::*;

use crate::basis::{Basis, bernstein_into, binomials, cubic_weight_derivs, cubic_weights};
use crate::fastmath::dispatch;
use crate::lattice::{Lattice, LatticeError};

mod local_lanes;

/// Tolerance on the `[0, 1]` membership test of [`OutsidePolicy::Untouched`] in the kernels
/// and [`ffd_point`]: points within 4 ulp of a box face count as inside.
///
/// A binding ([`FfdBinding`]) on a box decides the vertices within [`FACE_MARGIN`] of a face once more
/// with the anchors' own arithmetic ([`Parallelepiped::membership_local`](crate::Parallelepiped::membership_local),
/// exactly `0 ≤ s, t, u ≤ 1`), so that a point on a face moves exactly when `PyGeM`'s
/// (`ref_formulas.bernstein_ffd`) moves it: round-off puts half of the points placed on a
/// rotated box's faces a few ulp outside (`PyGeM` #272), and there the result jumps by the
/// whole displacement of the boundary control points.
pub const MEMBERSHIP_EPS: f64 = 4.0 * f64::EPSILON;

/// Vertices whose local coordinates are within this distance of a box face get the exact
/// membership test of [`MEMBERSHIP_EPS`]'s note.
pub const FACE_MARGIN: f64 = 1e-12;

/// What happens to points outside the rest box (`(s, t, u) ∉ [0, 1]³`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum OutsidePolicy {
    /// Outside points are not moved (`PyGeM`; the chapter's default). The result jumps at the
    /// box faces when boundary control points move.
    Untouched,
    /// Blender's clamped extension: local bases clamp their tap indices to the lattice; the
    /// Bernstein basis is evaluated at the clamped coordinates. Continuous everywhere.
    #[default]
    Extend,
    /// The boundary cell's polynomial is evaluated outside the box (`MeshLib` for Bernstein).
    Extrapolate,
    /// Maya-style falloff: the displacement of the nearest box point (clamped coordinates),
    /// scaled by Blender's smooth falloff `3x² − 2x³`, `x = 1 − d/distance`, of the world
    /// distance `d` from that point. Zero beyond `distance`.
    Falloff {
        /// World distance at which the influence reaches zero (> 0).
        distance: f64,
    },
}

/// Options of an FFD: one basis per axis, the outside policy and the strength.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FfdOptions {
    /// Basis of the s, t and u axes.
    pub basis: [Basis; 3],
    /// Points outside the box.
    pub outside: OutsidePolicy,
    /// Scales every displacement (Blender's modifier strength); 1 by default.
    pub strength: f64,
}

impl FfdOptions {
    /// Blender's lattice defaults: B-spline on every axis, clamped extension, strength 1.
    pub const DEFAULT: FfdOptions =
        FfdOptions { basis: [Basis::BSpline; 3], outside: OutsidePolicy::Extend, strength: 1.0 };
    /// `PyGeM`'s FFD: Bernstein on every axis, outside points untouched.
    pub const BERNSTEIN: FfdOptions = FfdOptions {
        basis: [Basis::Bernstein; 3],
        outside: OutsidePolicy::Untouched,
        strength: 1.0,
    };

    /// The same basis on every axis.
    pub const fn with_basis(mut self, basis: Basis) -> Self {
        self.basis = [basis; 3];
        self
    }
    /// One basis per axis.
    pub const fn with_bases(mut self, basis: [Basis; 3]) -> Self {
        self.basis = basis;
        self
    }
    /// The outside policy.
    pub const fn with_outside(mut self, outside: OutsidePolicy) -> Self {
        self.outside = outside;
        self
    }
    /// The strength.
    pub const fn with_strength(mut self, strength: f64) -> Self {
        self.strength = strength;
        self
    }
}

impl Default for FfdOptions {
    fn default() -> Self {
        FfdOptions::DEFAULT
    }
}

/// Errors of FFD binding and application.
#[derive(Clone, Debug, PartialEq)]
pub enum FfdError {
    /// The lattice is invalid.
    Lattice(LatticeError),
    /// The posed lattice's resolution differs from the rest lattice's.
    ResolutionMismatch {
        /// Rest resolution.
        rest: [usize; 3],
        /// Posed resolution.
        posed: [usize; 3],
    },
    /// The output buffer length differs from the number of bound vertices.
    OutputLength {
        /// Bound vertices.
        expected: usize,
        /// Given buffer length.
        got: usize,
    },
    /// A rest vertex is NaN or infinite.
    NonFiniteVertex {
        /// Its index.
        index: usize,
    },
    /// A posed control point is NaN or infinite.
    NonFiniteControlPoint {
        /// Its `(i, j, k)`.
        index: [usize; 3],
    },
    /// The strength is NaN or infinite.
    NonFiniteStrength,
    /// `OutsidePolicy::Falloff` with a distance that is not positive and finite.
    BadFalloffDistance {
        /// The distance given.
        distance: f64,
    },
    /// The per-vertex weights have the wrong length or a non-finite entry.
    BadWeights {
        /// Bound vertices.
        expected: usize,
        /// Weights given.
        got: usize,
    },
}

impl fmt::Display for FfdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FfdError::Lattice(e) => e.fmt(f),
            FfdError::ResolutionMismatch { rest: r, posed: p } => write!(
                f,
                "posed lattice is {}×{}×{} but the binding's rest lattice is {}×{}×{}",
                p[0], p[1], p[2], r[0], r[1], r[2]
            ),
            FfdError::OutputLength { expected, got } => {
                write!(f, "output buffer has {got} positions, the binding has {expected} vertices")
            }
            FfdError::NonFiniteVertex { index } => write!(f, "vertex {index} is not finite"),
            FfdError::NonFiniteControlPoint { index: [i, j, k] } => {
                write!(f, "posed control point [{i}, {j}, {k}] is not finite (NaN displacement?)")
            }
            FfdError::NonFiniteStrength => write!(f, "strength is not finite"),
            FfdError::BadFalloffDistance { distance } => {
                write!(f, "outside falloff distance must be positive and finite, got {distance}")
            }
            FfdError::BadWeights { expected, got } => write!(
                f,
                "vertex weights: need {expected} finite values, got {got} (or a non-finite one)"
            ),
        }
    }
}

impl std::error::Error for FfdError {}

impl From<LatticeError> for FfdError {
    fn from(e: LatticeError) -> Self {
        FfdError::Lattice(e)
    }
}

/// A mesh (or point set) bound to a rest lattice: bind once, [`apply`](FfdBinding::apply)
/// every frame with a posed copy of the lattice.
///
/// ```text
/// P' = P + strength · w_P · Σ_ijk W_i(s) W_j(t) W_k(u) (P_ijk − P_ijk^rest)
/// ```
/// With the Bernstein basis this is Eq. 4.8, `Σ C(l,i)C(m,j)C(n,k) (1−s)^(l−i) s^i … P_ijk`;
/// **erratum**: the printed Eq. 4.8 omits the factor `P_ijk`. With the local bases it is
/// Blender's lattice modifier (clamped taps, displacement form, `use_outside` via
/// [`Lattice::with_outside_shell`]).
///
/// Binding does the per-vertex work that does not depend on the posed lattice: local bases
/// group the vertices by lattice cell, and Bernstein lattices of 2 to 4 points per axis keep
/// every vertex's `(s, t, u)` (25 bytes a vertex). A vertex inside the box without a vertex
/// weight then moves to one polynomial of `(s, t, u)` that includes its rest position, within
/// a few ulp of `P + Σ …`; the results do not depend on the thread count or the CPU.
///
/// ```
/// use deform::{FfdBinding, FfdOptions, Lattice, Parallelepiped};
/// use geom::DVec3;
/// let rest = Lattice::new(Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE).unwrap(), [3, 3, 3]).unwrap();
/// let verts = vec![DVec3::new(0.5, 0.5, 0.5), DVec3::new(0.1, 0.9, 0.3)];
/// let bound = FfdBinding::with_options(&verts, &rest, FfdOptions::BERNSTEIN).unwrap();
/// let mut posed = rest.clone();
/// posed.set_point(1, 1, 1, DVec3::new(0.5, 0.5, 1.0)); // pull the centre up by 0.5
/// let mut out = vec![DVec3::ZERO; 2];
/// bound.apply(&posed, &mut out).unwrap();
/// // B₁²(½)³ = ⅛ of the centre's displacement
/// assert!((out[0] - DVec3::new(0.5, 0.5, 0.5625)).length() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct FfdBinding {
    rest: Vec<DVec3>,
    lattice: Lattice,
    rest_points: Vec<DVec3>,
    options: FfdOptions,
    weights: Option<Vec<f64>>,
    /// Local bases: the vertices grouped by lattice cell, when that saves work.
    cells: Option<local_lanes::CellOrder>,
    /// Low-degree Bernstein lattices: the local coordinates of the vertices, found once.
    local: Option<BernLocal>,
    /// [`OutsidePolicy::Untouched`]: the vertices within [`FACE_MARGIN`] of a box face and
    /// whether the anchors' test puts them inside; `apply` redoes them after the kernels.
    faces: Vec<(u32, bool)>,
}

impl FfdBinding {
    /// Binds with [`FfdOptions::DEFAULT`] (Blender's lattice).
    pub fn new(rest: &[DVec3], lattice: &Lattice) -> Result<Self, FfdError> {
        FfdBinding::with_options(rest, lattice, FfdOptions::DEFAULT)
    }

    /// Binds with explicit options.
    pub fn with_options(
        rest: &[DVec3],
        lattice: &Lattice,
        options: FfdOptions,
    ) -> Result<Self, FfdError> {
        if let Some(index) = rest.iter().position(|p| !p.is_finite()) {
            return Err(FfdError::NonFiniteVertex { index });
        }
        check_options(&options)?;
        Ok(FfdBinding {
            rest: rest.to_vec(),
            lattice: lattice.clone(),
            rest_points: lattice.rest_points(),
            options,
            weights: None,
            cells: local_lanes::CellOrder::new(rest, lattice, &options),
            local: BernLocal::new(rest, lattice, &options),
            faces: face_vertices(rest, lattice, &options),
        })
    }

    /// Restricts the deformation by per-vertex weights in `[0, 1]` (a vertex group or a region
    /// mask): `P' = P + w_P · (FFD(P) − P)`.
    pub fn with_weights(mut self, weights: Vec<f64>) -> Result<Self, FfdError> {
        if weights.len() != self.rest.len() || weights.iter().any(|w| !w.is_finite()) {
            return Err(FfdError::BadWeights { expected: self.rest.len(), got: weights.len() });
        }
        if let Some(c) = &mut self.cells {
            c.set_weights(&weights);
        }
        self.weights = Some(weights);
        Ok(self)
    }

    /// The bound rest positions.
    pub fn rest(&self) -> &[DVec3] {
        &self.rest
    }

    /// The rest lattice.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The options.
    pub fn options(&self) -> &FfdOptions {
        &self.options
    }

    /// Writes the deformed positions for the posed lattice into `out` (one per bound vertex, in
    /// the bound order). Runs in parallel; the bytes do not depend on the thread count.
    pub fn apply(&self, posed: &Lattice, out: &mut [DVec3]) -> Result<(), FfdError> {
        self.apply_simd(posed, out, detect_simd())
    }

    /// [`apply`](FfdBinding::apply) with the given vector extension (tests compare them).
    fn apply_simd(&self, posed: &Lattice, out: &mut [DVec3], simd: Simd) -> Result<(), FfdError> {
        self.apply_kernels(posed, out, simd)?;
        if self.faces.is_empty() {
            return Ok(());
        }
        // The vertices on the faces: inside ones take the clamped (`Extend`) value, which is
        // the inside polynomial at most a few ulp away; outside ones stay where they are.
        let opts = FfdOptions { outside: OutsidePolicy::Extend, ..self.options };
        let kernel = Kernel::new(&self.lattice, &self.rest_points, posed, &opts)?;
        for &(v, inside) in &self.faces {
            let v = v as usize;
            if inside {
                let w = self.weights.as_deref().map(|w| &w[v..v + 1]);
                run_chunk(&kernel, &self.rest[v..v + 1], w, None, &mut out[v..v + 1]);
            } else {
                out[v] = self.rest[v];
            }
        }
        Ok(())
    }

    /// The kernels' part of [`apply_simd`](FfdBinding::apply_simd).
    fn apply_kernels(
        &self,
        posed: &Lattice,
        out: &mut [DVec3],
        simd: Simd,
    ) -> Result<(), FfdError> {
        if out.len() != self.rest.len() {
            return Err(FfdError::OutputLength { expected: self.rest.len(), got: out.len() });
        }
        let mut kernel = Kernel::new(&self.lattice, &self.rest_points, posed, &self.options)?;
        kernel.simd = simd;
        kernel.stream = size_of_val(out) >= STREAM_MIN_BYTES;
        let weights = self.weights.as_deref();
        const CHUNK: usize = 4096;
        #[cfg(target_arch = "x86_64")]
        if let (Some(cells), KernelData::Local { padded, d }) = (&self.cells, &kernel.data)
            && kernel.simd != Simd::None
        {
            // Blocks in cell order; each vertex is written at its own index.
            let ls = local_lanes::LaneSetup::new(&kernel, *padded, d);
            let dst = SharedOut(out.as_mut_ptr());
            let avx512 = kernel.simd == Simd::Avx512;
            cells.order.par_chunks(CHUNK).enumerate().for_each(|(c, order)| {
                let start = c * CHUNK;
                let src = &cells.rest[start..start + order.len()];
                let w = cells.weights.as_deref().map(|w| &w[start..start + order.len()]);
                let emit = |i: usize, p: &[DVec3; local_lanes::MAX_LANES], len: usize| {
                    for (&v, q) in order[i..i + len].iter().zip(p) {
                        // SAFETY: `order` is a permutation of `0..out.len()`, so every index
                        // is in bounds and written by exactly one task.
                        unsafe { dst.get().add(v as usize).write(*q) }
                    }
                };
                // SAFETY: the CPU has the features of the chosen kernel (`Simd` is detected).
                unsafe {
                    if avx512 {
                        local_lanes::local_lanes_avx512(&ls, src, w, emit)
                    } else {
                        local_lanes::local_lanes_avx2(&ls, src, w, emit)
                    }
                }
            });
            return Ok(());
        }
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
            let range = c * CHUNK..c * CHUNK + chunk.len();
            let rest = &self.rest[range.clone()];
            let w = weights.map(|w| &w[range.clone()]);
            let pre = self.local.as_ref().map(|l| l.slice(range));
            run_chunk(&kernel, rest, w, pre, chunk);
        });
        Ok(())
    }

    /// The deformed positions as a new vector.
    pub fn deformed(&self, posed: &Lattice) -> Result<Vec<DVec3>, FfdError> {
        let mut out = vec![DVec3::ZERO; self.rest.len()];
        self.apply(posed, &mut out)?;
        Ok(out)
    }

    /// The control-point weights of bound vertex `v`: pairs `(flat control index, weight)`
    /// with `P'_v = P_v + Σ weight · ΔP_index` (strength and vertex weight included). Empty for
    /// an untouched outside point. Used by the inverse FFD.
    pub fn control_weights(&self, v: usize) -> Vec<(usize, f64)> {
        let p = self.rest[v];
        let stu = self.lattice.frame().to_local(p);
        let Some((taps, scale)) = axis_taps(&self.lattice, &self.options, p, stu) else {
            return Vec::new();
        };
        let s = scale * self.options.strength * self.weights.as_ref().map_or(1.0, |w| w[v]);
        let mut out = Vec::new();
        let [nu, nv, _] = self.lattice.resolution();
        for &(k, wk) in &taps[2] {
            for &(j, wj) in &taps[1] {
                for &(i, wi) in &taps[0] {
                    let w = wi * wj * wk * s;
                    if w != 0.0 {
                        out.push((i + nu * (j + nv * k), w));
                    }
                }
            }
        }
        // Merge duplicate indices (clamped taps).
        out.sort_by_key(|e| e.0);
        let mut merged: Vec<(usize, f64)> = Vec::with_capacity(out.len());
        for (i, w) in out {
            match merged.last_mut() {
                Some(last) if last.0 == i => last.1 += w,
                _ => merged.push((i, w)),
            }
        }
        merged
    }
}

/// The output buffer shared by the tasks of a scattered apply (each writes distinct indices).
#[derive(Clone, Copy)]
struct SharedOut(*mut DVec3);
// SAFETY: the tasks write disjoint indices of one live buffer (see `FfdBinding::apply`).
unsafe impl Send for SharedOut {}
// SAFETY: as above.
unsafe impl Sync for SharedOut {}

impl SharedOut {
    /// The pointer (a method, so closures capture the whole `Sync` wrapper).
    fn get(self) -> *mut DVec3 {
        self.0
    }
}

/// The vertices within [`FACE_MARGIN`] of a face of the rest box, with the anchors' inside
/// test ([`MEMBERSHIP_EPS`]'s note); empty unless the policy is [`OutsidePolicy::Untouched`]
/// and the frame is a box (a sheared frame has no anchor: it keeps the 4-ulp band).
fn face_vertices(rest: &[DVec3], lattice: &Lattice, o: &FfdOptions) -> Vec<(u32, bool)> {
    let frame = lattice.frame();
    if o.outside != OutsidePolicy::Untouched || !frame.is_box() {
        return Vec::new();
    }
    let (lo, hi) = (-FACE_MARGIN, 1.0 + FACE_MARGIN);
    rest.par_iter()
        .enumerate()
        .filter_map(|(v, &p)| {
            let q = frame.membership_local(p);
            let near = q.cmpge(DVec3::splat(lo)).all()
                && q.cmple(DVec3::splat(hi)).all()
                && !(q.cmpge(DVec3::splat(FACE_MARGIN)).all()
                    && q.cmple(DVec3::splat(1.0 - FACE_MARGIN)).all());
            let inside = q.cmpge(DVec3::ZERO).all() && q.cmple(DVec3::ONE).all();
            near.then_some((v as u32, inside))
        })
        .collect()
}

fn check_options(o: &FfdOptions) -> Result<(), FfdError> {
    if !o.strength.is_finite() {
        return Err(FfdError::NonFiniteStrength);
    }
    if let OutsidePolicy::Falloff { distance } = o.outside
        && !(distance > 0.0 && distance.is_finite())
    {
        return Err(FfdError::BadFalloffDistance { distance });
    }
    Ok(())
}

/// Deforms one point (no binding): the same map as [`FfdBinding::apply`].
pub fn ffd_point(
    rest: &Lattice,
    posed: &Lattice,
    options: &FfdOptions,
    p: DVec3,
) -> Result<DVec3, FfdError> {
    check_options(options)?;
    let rp = rest.rest_points();
    let k = Kernel::new(rest, &rp, posed, options)?;
    let mut out = [DVec3::ZERO];
    run_chunk(&k, &[p], None, None, &mut out);
    Ok(out[0])
}

/// The Jacobian `∂P'/∂(s, t, u)` of the deformation at local coordinates `stu` (columns are
/// the derivatives along s, t, u), for the displacement form with clamped coordinates and
/// taps as in [`FfdBinding::apply`]. Divide its determinant by the rest frame's
/// [`volume`](crate::Parallelepiped::volume) for the local volume ratio.
pub fn ffd_jacobian(
    rest: &Lattice,
    posed: &Lattice,
    options: &FfdOptions,
    stu: DVec3,
) -> Result<DMat3, FfdError> {
    check_options(options)?;
    check_posed(rest, posed)?;
    let rp = rest.rest_points();
    let res = rest.resolution();
    let mut wts: [Vec<(usize, f64, f64)>; 3] = Default::default();
    for a in 0..3 {
        wts[a] = axis_weights_with_derivs(options.basis[a], res[a], stu[a], options.outside);
    }
    let mut j = rest.frame().axes();
    let [nu, nv, _] = res;
    let mut cols = [DVec3::ZERO; 3];
    for &(k, wk, dk) in &wts[2] {
        for &(jj, wj, dj) in &wts[1] {
            for &(i, wi, di) in &wts[0] {
                let idx = i + nu * (jj + nv * k);
                let d = (posed.points()[idx] - rp[idx]) * options.strength;
                cols[0] += d * (di * wj * wk);
                cols[1] += d * (wi * dj * wk);
                cols[2] += d * (wi * wj * dk);
            }
        }
    }
    j.x_axis += cols[0];
    j.y_axis += cols[1];
    j.z_axis += cols[2];
    Ok(j)
}

fn axis_weights_with_derivs(
    basis: Basis,
    n: usize,
    x: f64,
    outside: OutsidePolicy,
) -> Vec<(usize, f64, f64)> {
    if n == 1 {
        return vec![(0, 1.0, 0.0)];
    }
    let clamp = !matches!(outside, OutsidePolicy::Extrapolate);
    if basis == Basis::Bernstein {
        let x = if clamp { x.clamp(0.0, 1.0) } else { x };
        let c = binomials(n - 1);
        let mut b = vec![0.0; n];
        bernstein_into(&c, x, &mut b);
        let d = crate::basis::bernstein_derivs(n - 1, x);
        return (0..n).map(|i| (i, b[i], d[i])).collect();
    }
    let (base, t) = local_cell(n, x * (n - 1) as f64, !clamp);
    let w = cubic_weights(basis, t);
    let d = cubic_weight_derivs(basis, t);
    let scale = (n - 1) as f64;
    (0..4)
        .map(|a| {
            let i = (base + a as i64 - 1).clamp(0, n as i64 - 1) as usize;
            (i, w[a], d[a] * scale)
        })
        .collect()
}

/// Cell index and fraction of lattice coordinate `u` on an axis of `n ≥ 2` points. With
/// `extrapolate`, the cell is clamped to the boundary cells and `t` may leave `[0, 1)`.
#[inline(always)]
fn local_cell(n: usize, u: f64, extrapolate: bool) -> (i64, f64) {
    let f = u.floor();
    if extrapolate {
        let c = f.clamp(0.0, (n - 2) as f64);
        (c as i64, u - c)
    } else {
        // Beyond [-2, n] every tap clamps to the same index; keep the cast in range.
        let c = f.clamp(-2.0, n as f64);
        (c as i64, u - f)
    }
}

/// `(index, weight)` taps of each axis.
type AxisTaps = [Vec<(usize, f64)>; 3];

/// Per-axis `(index, weight)` taps of a point and the outside scale (None: untouched).
fn axis_taps(lattice: &Lattice, o: &FfdOptions, p: DVec3, stu: DVec3) -> Option<(AxisTaps, f64)> {
    let (stu, scale) = outside_adjust(lattice, o.outside, p, stu)?;
    let res = lattice.resolution();
    let mut taps: AxisTaps = Default::default();
    for a in 0..3 {
        taps[a] = axis_weights_with_derivs(o.basis[a], res[a], stu[a], o.outside)
            .into_iter()
            .map(|(i, w, _)| (i, w))
            .collect();
    }
    Some((taps, scale))
}

/// Applies the outside policy to local coordinates: `None` = leave the point untouched,
/// otherwise the coordinates to evaluate at and a scale for the displacement.
#[inline(always)]
fn outside_adjust(
    lattice: &Lattice,
    policy: OutsidePolicy,
    p: DVec3,
    stu: DVec3,
) -> Option<(DVec3, f64)> {
    match policy {
        OutsidePolicy::Extend | OutsidePolicy::Extrapolate => Some((stu, 1.0)),
        OutsidePolicy::Untouched => {
            let inside = stu.cmpge(DVec3::splat(-MEMBERSHIP_EPS)).all()
                && stu.cmple(DVec3::splat(1.0 + MEMBERSHIP_EPS)).all();
            inside.then_some((stu, 1.0))
        }
        OutsidePolicy::Falloff { distance } => {
            let c = stu.clamp(DVec3::ZERO, DVec3::ONE);
            if c == stu {
                return Some((stu, 1.0));
            }
            let d = (lattice.frame().to_world(c) - p).length();
            if d >= distance {
                return None;
            }
            let x = 1.0 - d / distance;
            Some((c, x * x * (3.0 - 2.0 * x)))
        }
    }
}

fn check_posed(rest: &Lattice, posed: &Lattice) -> Result<(), FfdError> {
    if rest.resolution() != posed.resolution() {
        return Err(FfdError::ResolutionMismatch {
            rest: rest.resolution(),
            posed: posed.resolution(),
        });
    }
    if let Some(i) = posed.points().iter().position(|p| !p.is_finite()) {
        return Err(FfdError::NonFiniteControlPoint { index: posed.ijk(i) });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Kernels
// ---------------------------------------------------------------------------------------------

/// The per-apply evaluation data: displacements in structure-of-arrays layout.
enum KernelData {
    /// Every axis Bernstein: displacements `i` fastest, binomials per axis.
    Bernstein { binom: [Vec<f64>; 3], d: [Vec<f64>; 3] },
    /// Every axis local: displacements padded by 3 clamped ghost layers on each side, so the
    /// 4×4×4 taps of any cell are in range without per-tap clamping.
    Local { padded: [usize; 3], d: [Vec<f64>; 3] },
    /// Mixed Bernstein/local axes: generic tap lists (slower).
    Mixed { d: Vec<DVec3> },
}

struct Kernel<'a> {
    lattice: &'a Lattice,
    opts: FfdOptions,
    data: KernelData,
    /// The vector extension of the explicit SIMD inner loops (bit-identical to the scalar ones).
    simd: Simd,
    /// Bernstein lattices of at most [`HORNER_MAX`] points per axis: the displacement field in
    /// the power basis, `C[(r·m + q)·l + p]` the coefficient of `s^p t^q u^r` (x, y, z).
    horner: Option<[Vec<f64>; 3]>,
    /// [`horner`](Kernel::horner) with the rest position added, `P = origin + S s + T t + U u`
    /// (to the coefficients of `1`, `s`, `t`, `u`; every axis has degree ≥ 1), so that a
    /// vertex that *folds*, `(s, t, u) ∈ [0, 1]³` with no vertex weight, is moved to
    /// `Σ C'_pqr s^p t^q u^r` in one sum. Its rest position is not read; the result is within
    /// a few ulp of `|P|` of `P + Σ C_pqr s^p t^q u^r`. Not with [`OutsidePolicy::Falloff`].
    folded: Option<[Vec<f64>; 3]>,
    /// Write the output with non-temporal stores where a kernel can (a large output that
    /// would only push the input out of the cache).
    stream: bool,
}

/// Largest Bernstein axis evaluated in the power basis by Horner's rule,
/// `Σ_r u^r Σ_q t^q Σ_p s^p C_pqr` with the inner sums from the highest power down (one FMA per
/// step, in this order on every path): degree 3, where the change of basis loses a few ulp
/// at most (its integer weights are ≤ 8 per axis).
const HORNER_MAX: usize = 4;

/// The power-basis coefficients of the Bernstein displacement field `d` (`i` fastest, then
/// `j`, `k`) of a lattice of `res` points: `C_pqr = Σ_ijk M_pi M_qj M_rk ΔP_ijk` with
/// `M_pi = C(N, i) C(N − i, p − i) (−1)^(p−i)` the power coefficients of `B_i^N`.
fn power_basis(d: &[f64], [l, m, n]: [usize; 3]) -> Vec<f64> {
    let mat = |pts: usize| -> Vec<f64> {
        let deg = pts - 1;
        let c = binomials(deg);
        let mut out = vec![0.0; pts * pts];
        for i in 0..pts {
            let ci = binomials(deg - i);
            for p in i..pts {
                let sign = if (p - i) % 2 == 0 { 1.0 } else { -1.0 };
                out[p * pts + i] = c[i] * ci[p - i] * sign;
            }
        }
        out
    };
    let (ml, mm, mn) = (mat(l), mat(m), mat(n));
    // along s, then t, then u (each a small exact-integer matrix product)
    let mut a = vec![0.0; l * m * n];
    for r in 0..m * n {
        for p in 0..l {
            a[r * l + p] = (0..l).map(|i| ml[p * l + i] * d[r * l + i]).sum();
        }
    }
    let mut b = vec![0.0; l * m * n];
    for k in 0..n {
        for q in 0..m {
            for p in 0..l {
                b[(k * m + q) * l + p] =
                    (0..m).map(|j| mm[q * m + j] * a[(k * m + j) * l + p]).sum();
            }
        }
    }
    let mut c = vec![0.0; l * m * n];
    for r in 0..n {
        for q in 0..m {
            for p in 0..l {
                c[(r * m + q) * l + p] =
                    (0..n).map(|k| mn[r * n + k] * b[(k * m + q) * l + p]).sum();
            }
        }
    }
    c
}

/// Which explicit SIMD inner loops the CPU can run.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Simd {
    /// AVX-512F (implies AVX2 + FMA here).
    Avx512,
    /// AVX2 + FMA.
    Avx2,
    /// Scalar code.
    None,
}

fn detect_simd() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        if avx2 && std::arch::is_x86_feature_detected!("avx512f") {
            return Simd::Avx512;
        }
        if avx2 {
            return Simd::Avx2;
        }
    }
    Simd::None
}

impl<'a> Kernel<'a> {
    fn new(
        rest: &'a Lattice,
        rest_points: &[DVec3],
        posed: &Lattice,
        opts: &FfdOptions,
    ) -> Result<Self, FfdError> {
        check_posed(rest, posed)?;
        let res = rest.resolution();
        let disp: Vec<DVec3> = posed
            .points()
            .iter()
            .zip(rest_points)
            .map(|(p, r)| (*p - *r) * opts.strength)
            .collect();
        let mut horner = None;
        let mut folded = None;
        let data = if opts.basis.iter().all(|b| *b == Basis::Bernstein) {
            if res.iter().all(|n| *n <= HORNER_MAX) {
                let soa = |c: usize| disp.iter().map(|d| d[c]).collect::<Vec<f64>>();
                let c = [0, 1, 2].map(|c| power_basis(&soa(c), res));
                if folds(&res, opts) {
                    let (origin, axes) = (rest.frame().origin(), rest.frame().axes());
                    let mut f = c.clone();
                    // the coefficients of 1, s, t, u: `C_000`, `C_100`, `C_010`, `C_001`
                    let linear = [0, 1, res[0], res[0] * res[1]];
                    for (a, f) in f.iter_mut().enumerate() {
                        f[linear[0]] += origin[a];
                        for (axis, &i) in linear[1..].iter().enumerate() {
                            f[i] += axes.col(axis)[a];
                        }
                    }
                    folded = Some(f);
                }
                horner = Some(c);
            }
            let soa = |c: usize| disp.iter().map(|d| d[c]).collect::<Vec<f64>>();
            KernelData::Bernstein {
                binom: [binomials(res[0] - 1), binomials(res[1] - 1), binomials(res[2] - 1)],
                d: [soa(0), soa(1), soa(2)],
            }
        } else if opts.basis.iter().all(|b| b.is_local()) {
            let padded = [res[0] + 6, res[1] + 6, res[2] + 6];
            let total = padded[0] * padded[1] * padded[2];
            let mut d = [vec![0.0; total], vec![0.0; total], vec![0.0; total]];
            let clampi = |p: usize, n: usize| (p as i64 - 3).clamp(0, n as i64 - 1) as usize;
            let mut o = 0;
            for pw in 0..padded[2] {
                let k = clampi(pw, res[2]);
                for pv in 0..padded[1] {
                    let j = clampi(pv, res[1]);
                    for pu in 0..padded[0] {
                        let i = clampi(pu, res[0]);
                        let v = disp[i + res[0] * (j + res[1] * k)];
                        d[0][o] = v.x;
                        d[1][o] = v.y;
                        d[2][o] = v.z;
                        o += 1;
                    }
                }
            }
            KernelData::Local { padded, d }
        } else {
            KernelData::Mixed { d: disp }
        };
        Ok(Kernel {
            lattice: rest,
            opts: *opts,
            data,
            simd: detect_simd(),
            horner,
            folded,
            stream: false,
        })
    }
}

/// Evaluates one chunk in a build for the best vector extension of the CPU (the kernels use
/// the same fused multiply-adds in the same order on every path).
/// `pre`: the binding's local coordinates of these vertices, if it has them (they change
/// nothing but the speed).
fn run_chunk(
    k: &Kernel<'_>,
    rest: &[DVec3],
    w: Option<&[f64]>,
    pre: Option<LocalRef<'_>>,
    out: &mut [DVec3],
) {
    dispatch(
        #[inline(always)]
        || run_chunk_generic(k, rest, w, pre, out),
    )
}

#[inline(always)]
fn run_chunk_generic(
    k: &Kernel<'_>,
    rest: &[DVec3],
    w: Option<&[f64]>,
    pre: Option<LocalRef<'_>>,
    out: &mut [DVec3],
) {
    match &k.data {
        KernelData::Bernstein { binom, d } => match binom[0].len() {
            1 => bern_lanes::<1>(k, binom, d, rest, w, pre, out),
            2 => bern_lanes::<2>(k, binom, d, rest, w, pre, out),
            3 => bern_lanes::<3>(k, binom, d, rest, w, pre, out),
            4 => bern_lanes::<4>(k, binom, d, rest, w, pre, out),
            5 => bern_lanes::<5>(k, binom, d, rest, w, pre, out),
            6 => bern_lanes::<6>(k, binom, d, rest, w, pre, out),
            7 => bern_lanes::<7>(k, binom, d, rest, w, pre, out),
            8 => bern_lanes::<8>(k, binom, d, rest, w, pre, out),
            _ => bern_chunk_dyn(k, binom, d, rest, w, out),
        },
        KernelData::Local { padded, d } => local_chunk(k, *padded, d, rest, w, out),
        KernelData::Mixed { d } => mixed_chunk(k, d, rest, w, out),
    }
}

#[inline(always)]
fn finish(p: DVec3, disp: DVec3, scale: f64, w: Option<&[f64]>, i: usize) -> DVec3 {
    let s = match w {
        Some(w) => scale * w[i],
        None => scale,
    };
    if s == 1.0 { p + disp } else { p + disp * s }
}

/// The 16 tap rows of a local-basis vertex: `a_c[0..4] = Σ_{b,c} w_b w_c ΔP[base + b·su + c·sw + 0..4]`.
#[inline(always)]
fn local_rows(
    d: &[Vec<f64>; 3],
    base: usize,
    su: usize,
    sw: usize,
    wv: &[f64; 4],
    ww: &[f64; 4],
) -> [[f64; 4]; 3] {
    let (dx, dy, dz) = (&d[0][..], &d[1][..], &d[2][..]);
    let mut ax = [0.0f64; 4];
    let mut ay = [0.0f64; 4];
    let mut az = [0.0f64; 4];
    for (c, &wc) in ww.iter().enumerate() {
        for (bb, &wb) in wv.iter().enumerate() {
            let wbc = wb * wc;
            let o = base + bb * su + c * sw;
            let rx: &[f64; 4] = dx[o..o + 4].try_into().expect("tap");
            let ry: &[f64; 4] = dy[o..o + 4].try_into().expect("tap");
            let rz: &[f64; 4] = dz[o..o + 4].try_into().expect("tap");
            for a in 0..4 {
                ax[a] = rx[a].mul_add(wbc, ax[a]);
                ay[a] = ry[a].mul_add(wbc, ay[a]);
                az[a] = rz[a].mul_add(wbc, az[a]);
            }
        }
    }
    [ax, ay, az]
}

/// [`local_rows`] with each 4-tap row in one AVX2 register (same FMAs, same order).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn local_rows_avx2(
    d: &[Vec<f64>; 3],
    base: usize,
    su: usize,
    sw: usize,
    wv: &[f64; 4],
    ww: &[f64; 4],
) -> [[f64; 4]; 3] {
    use std::arch::x86_64::*;
    let (dx, dy, dz) = (&d[0][..], &d[1][..], &d[2][..]);
    let last = base + 3 * su + 3 * sw + 4;
    assert!(last <= dx.len() && last <= dy.len() && last <= dz.len(), "padded lattice too small");
    // SAFETY: every row `o .. o + 4` with `o ≤ base + 3·su + 3·sw` is in bounds (asserted).
    unsafe {
        let (mut ax, mut ay, mut az) =
            (_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd());
        for (c, &wc) in ww.iter().enumerate() {
            for (bb, &wb) in wv.iter().enumerate() {
                let w = _mm256_set1_pd(wb * wc);
                let o = base + bb * su + c * sw;
                ax = _mm256_fmadd_pd(_mm256_loadu_pd(dx.as_ptr().add(o)), w, ax);
                ay = _mm256_fmadd_pd(_mm256_loadu_pd(dy.as_ptr().add(o)), w, ay);
                az = _mm256_fmadd_pd(_mm256_loadu_pd(dz.as_ptr().add(o)), w, az);
            }
        }
        let mut r = [[0.0; 4]; 3];
        _mm256_storeu_pd(r[0].as_mut_ptr(), ax);
        _mm256_storeu_pd(r[1].as_mut_ptr(), ay);
        _mm256_storeu_pd(r[2].as_mut_ptr(), az);
        r
    }
}

/// Vertices per SIMD block of the Bernstein kernel (one AVX-512 register of `f64`).
const LANES: usize = 8;
/// Vertices per sub-block of the Bernstein kernel: its structure-of-arrays scratch (local
/// coordinates, basis values, sums) stays in the L1/L2 cache.
const SUB: usize = 128;

/// `[Σ_jk B_j B_k Σ_i B_i ΔP_ijk]` (x, y, z) for the [`LANES`] vertices from `b0` of a
/// sub-block (scalar reference order). `bs[i·SUB + v]` is `B_i(s_v)`, likewise `bt`, `bu`.
#[inline(always)]
fn bern_rows<const L: usize>(
    bs: &[f64],
    bt: &[f64],
    bu: &[f64],
    b0: usize,
    d: [&[f64]; 3],
) -> [[f64; LANES]; 3] {
    let (m, n) = (bt.len() / SUB, bu.len() / SUB);
    let lanes = |a: &[f64], i: usize| -> [f64; LANES] {
        a[i * SUB + b0..i * SUB + b0 + LANES].try_into().expect("lanes")
    };
    let b: [[f64; LANES]; L] = std::array::from_fn(|i| lanes(bs, i));
    let mut acc = [[0.0; LANES]; 3];
    let mut row = 0;
    for kk in 0..n {
        let wk = lanes(bu, kk);
        for j in 0..m {
            let wj = lanes(bt, j);
            for c in 0..3 {
                let r: &[f64; L] = d[c][row..row + L].try_into().expect("row");
                let mut q = [0.0; LANES];
                for i in 0..L {
                    for l in 0..LANES {
                        q[l] = b[i][l].mul_add(r[i], q[l]);
                    }
                }
                for l in 0..LANES {
                    acc[c][l] = q[l].mul_add(wj[l] * wk[l], acc[c][l]);
                }
            }
            row += L;
        }
    }
    acc
}

/// [`bern_rows`] with one AVX-512 register per 8 lanes: the same FMAs in the same order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
unsafe fn bern_rows_avx512<const L: usize>(
    bs: &[f64],
    bt: &[f64],
    bu: &[f64],
    b0: usize,
    d: [&[f64]; 3],
) -> [[f64; LANES]; 3] {
    use std::arch::x86_64::*;
    let (m, n) = (bt.len() / SUB, bu.len() / SUB);
    let rows = m * n;
    assert!(d.iter().all(|d| rows * L <= d.len()), "displacements");
    assert!(b0 + LANES <= SUB && L * SUB <= bs.len(), "scratch");
    // SAFETY (whole body): loads of 8 f64 at `i·SUB + b0` with `b0 + 8 ≤ SUB` inside the
    // scratch arrays of `L`, `m`, `n` rows of SUB, and reads `row + i < rows · L` of the
    // displacement arrays (asserted above); the CPU features are guaranteed by the caller.
    unsafe {
        let b: [__m512d; L] =
            std::array::from_fn(|i| _mm512_loadu_pd(bs.as_ptr().add(i * SUB + b0)));
        let (mut ax, mut ay, mut az) =
            (_mm512_setzero_pd(), _mm512_setzero_pd(), _mm512_setzero_pd());
        let (px, py, pz) = (d[0].as_ptr(), d[1].as_ptr(), d[2].as_ptr());
        let mut row = 0;
        for kk in 0..n {
            let wkv = _mm512_loadu_pd(bu.as_ptr().add(kk * SUB + b0));
            for j in 0..m {
                let (mut qx, mut qy, mut qz) =
                    (_mm512_setzero_pd(), _mm512_setzero_pd(), _mm512_setzero_pd());
                for i in 0..L {
                    qx = _mm512_fmadd_pd(b[i], _mm512_set1_pd(*px.add(row + i)), qx);
                    qy = _mm512_fmadd_pd(b[i], _mm512_set1_pd(*py.add(row + i)), qy);
                    qz = _mm512_fmadd_pd(b[i], _mm512_set1_pd(*pz.add(row + i)), qz);
                }
                let wjk = _mm512_mul_pd(_mm512_loadu_pd(bt.as_ptr().add(j * SUB + b0)), wkv);
                ax = _mm512_fmadd_pd(qx, wjk, ax);
                ay = _mm512_fmadd_pd(qy, wjk, ay);
                az = _mm512_fmadd_pd(qz, wjk, az);
                row += L;
            }
        }
        let mut acc = [[0.0; LANES]; 3];
        _mm512_storeu_pd(acc[0].as_mut_ptr(), ax);
        _mm512_storeu_pd(acc[1].as_mut_ptr(), ay);
        _mm512_storeu_pd(acc[2].as_mut_ptr(), az);
        acc
    }
}

/// [`bern_rows`] with two AVX2 registers per 8 lanes: the same FMAs in the same order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn bern_rows_avx2<const L: usize>(
    bs: &[f64],
    bt: &[f64],
    bu: &[f64],
    b0: usize,
    d: [&[f64]; 3],
) -> [[f64; LANES]; 3] {
    use std::arch::x86_64::*;
    let (m, n) = (bt.len() / SUB, bu.len() / SUB);
    let rows = m * n;
    assert!(d.iter().all(|d| rows * L <= d.len()), "displacements");
    assert!(b0 + LANES <= SUB && L * SUB <= bs.len(), "scratch");
    let mut acc = [[0.0; LANES]; 3];
    // SAFETY (whole body): as in `bern_rows_avx512`, with 4-lane loads at `b0` and `b0 + 4`.
    unsafe {
        let (px, py, pz) = (d[0].as_ptr(), d[1].as_ptr(), d[2].as_ptr());
        for h in [0, 4] {
            let o = b0 + h;
            let b: [__m256d; L] =
                std::array::from_fn(|i| _mm256_loadu_pd(bs.as_ptr().add(i * SUB + o)));
            let (mut ax, mut ay, mut az) =
                (_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd());
            let mut row = 0;
            for kk in 0..n {
                let wkv = _mm256_loadu_pd(bu.as_ptr().add(kk * SUB + o));
                for j in 0..m {
                    let (mut qx, mut qy, mut qz) =
                        (_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd());
                    for i in 0..L {
                        qx = _mm256_fmadd_pd(b[i], _mm256_set1_pd(*px.add(row + i)), qx);
                        qy = _mm256_fmadd_pd(b[i], _mm256_set1_pd(*py.add(row + i)), qy);
                        qz = _mm256_fmadd_pd(b[i], _mm256_set1_pd(*pz.add(row + i)), qz);
                    }
                    let wjk = _mm256_mul_pd(_mm256_loadu_pd(bt.as_ptr().add(j * SUB + o)), wkv);
                    ax = _mm256_fmadd_pd(qx, wjk, ax);
                    ay = _mm256_fmadd_pd(qy, wjk, ay);
                    az = _mm256_fmadd_pd(qz, wjk, az);
                    row += L;
                }
            }
            _mm256_storeu_pd(acc[0].as_mut_ptr().add(h), ax);
            _mm256_storeu_pd(acc[1].as_mut_ptr().add(h), ay);
            _mm256_storeu_pd(acc[2].as_mut_ptr().add(h), az);
        }
    }
    acc
}

/// Degree-`n` Bernstein weights of the `t[..len]` of a sub-block: `out[i·SUB + v]`.
#[inline(always)]
fn bernstein_soa(binom: &[f64], t: &[f64; SUB], len: usize, out: &mut [f64]) {
    let n = binom.len() - 1;
    for v in 0..len {
        out[v] = 1.0;
    }
    for i in 1..=n {
        let (prev, cur) = out.split_at_mut(i * SUB);
        let prev = &prev[(i - 1) * SUB..];
        for v in 0..len {
            cur[v] = prev[v] * t[v];
        }
    }
    let mut q = [1.0; SUB];
    for i in (0..=n).rev() {
        let o = &mut out[i * SUB..i * SUB + len];
        for v in 0..len {
            o[v] *= q[v] * binom[i];
            q[v] *= 1.0 - t[v];
        }
    }
}

/// The scratch of the Bernstein kernel's sub-blocks.
struct BernScratch {
    q: [[f64; SUB]; 3],
    scale: [f64; SUB],
    /// 1 for a vertex to deform, 0 for one to leave untouched (f64 so the loops vectorise).
    live: [f64; SUB],
    /// Whether a vertex folds ([`Kernel::folded`]).
    fold: [bool; SUB],
    acc: [[f64; SUB]; 3],
    /// The folded sums.
    facc: [[f64; SUB]; 3],
    b: [Vec<f64>; 3],
}

/// Bernstein FFD in sub-blocks of [`SUB`] vertices, structure of arrays: local coordinates and
/// the outside policy, then the per-axis Bernstein values, then for every block of [`LANES`]
/// vertices and every `(j, k)` row the s-axis sum `Q = Σᵢ Bᵢ(s) ΔP_ijk` weighted by
/// `B_j(t) B_k(u)`, then `P + scale · Σ`. The arithmetic of a vertex does not depend on its
/// position in a chunk, so results are the same for any thread count.
#[inline(always)]
fn bern_lanes<const L: usize>(
    k: &Kernel<'_>,
    binom: &[Vec<f64>; 3],
    d: &[Vec<f64>; 3],
    rest: &[DVec3],
    w: Option<&[f64]>,
    pre: Option<LocalRef<'_>>,
    out: &mut [DVec3],
) {
    #[cfg(target_arch = "x86_64")]
    if k.simd == Simd::Avx512 && !matches!(k.opts.outside, OutsidePolicy::Falloff { .. }) {
        // SAFETY: the CPU has AVX-512F and FMA (`Simd` is detected).
        unsafe { bern_fused_avx512::<L>(k, binom, d, rest, w, pre, out) };
        return;
    }
    // Only the AVX-512 kernel reads the bind-time coordinates.
    let _ = pre;
    let res = k.lattice.resolution();
    let mut sc = Box::new(BernScratch {
        q: [[0.0; SUB]; 3],
        scale: [1.0; SUB],
        live: [1.0; SUB],
        fold: [false; SUB],
        acc: [[0.0; SUB]; 3],
        facc: [[0.0; SUB]; 3],
        b: [vec![0.0; res[0] * SUB], vec![0.0; res[1] * SUB], vec![0.0; res[2] * SUB]],
    });
    for start in (0..rest.len()).step_by(SUB) {
        let end = (start + SUB).min(rest.len());
        let w = w.map(|w| &w[start..end]);
        bern_sub::<L>(k, binom, d, &rest[start..end], w, &mut out[start..end], &mut sc);
    }
}

#[inline(always)]
fn bern_sub<const L: usize>(
    k: &Kernel<'_>,
    binom: &[Vec<f64>; 3],
    d: &[Vec<f64>; 3],
    rest: &[DVec3],
    w: Option<&[f64]>,
    out: &mut [DVec3],
    sc: &mut BernScratch,
) {
    let nv = rest.len();
    let padded = nv.div_ceil(LANES) * LANES;
    let frame = *k.lattice.frame();
    let (inv, origin) = (frame.inverse_axes(), frame.origin());
    // 1. Local coordinates (`Parallelepiped::to_local`, glam's order) and the outside policy.
    let folded = k.folded.as_ref().filter(|_| w.is_none());
    sc.fold.fill(false);
    match k.opts.outside {
        OutsidePolicy::Falloff { .. } => {
            for v in 0..nv {
                let p = rest[v];
                match outside_adjust(k.lattice, k.opts.outside, p, frame.to_local(p)) {
                    None => {
                        sc.live[v] = 0.0;
                        sc.scale[v] = 1.0;
                        for a in 0..3 {
                            sc.q[a][v] = 0.5;
                        }
                    }
                    Some((c, s)) => {
                        sc.live[v] = 1.0;
                        sc.scale[v] = s;
                        for a in 0..3 {
                            sc.q[a][v] = c[a];
                        }
                    }
                }
            }
        }
        policy => {
            for v in 0..nv {
                let d = rest[v] - origin;
                for a in 0..3 {
                    sc.q[a][v] = (inv.x_axis[a] * d.x + inv.y_axis[a] * d.y) + inv.z_axis[a] * d.z;
                }
            }
            if folded.is_some() {
                for v in 0..nv {
                    sc.fold[v] = (0..3).all(|a| (0.0..=1.0).contains(&sc.q[a][v]));
                }
            }
            sc.scale[..nv].fill(1.0);
            match policy {
                OutsidePolicy::Untouched => {
                    let (lo, hi) = (-MEMBERSHIP_EPS, 1.0 + MEMBERSHIP_EPS);
                    for v in 0..nv {
                        let (s, t, u) = (sc.q[0][v], sc.q[1][v], sc.q[2][v]);
                        let inside =
                            (s >= lo) & (s <= hi) & (t >= lo) & (t <= hi) & (u >= lo) & (u <= hi);
                        sc.live[v] = if inside { 1.0 } else { 0.0 };
                        for a in 0..3 {
                            sc.q[a][v] = if inside { sc.q[a][v] } else { 0.5 };
                        }
                    }
                }
                OutsidePolicy::Extend => {
                    sc.live[..nv].fill(1.0);
                    for a in 0..3 {
                        for v in 0..nv {
                            sc.q[a][v] = sc.q[a][v].clamp(0.0, 1.0);
                        }
                    }
                }
                _ => sc.live[..nv].fill(1.0),
            }
        }
    }
    for v in nv..padded {
        sc.live[v] = 0.0;
        for a in 0..3 {
            sc.q[a][v] = 0.5;
        }
    }
    if let Some(c) = &k.horner {
        // 2'. Low degrees: the power basis by Horner's rule; the folded coefficients for the
        // vertices that fold, the displacement's for the others (each only when some need it).
        let (s, t, u) = (&sc.q[0][..nv], &sc.q[1][..nv], &sc.q[2][..nv]);
        let fold = &sc.fold[..nv];
        if fold.iter().any(|f| !f) {
            horner_soa(c, k.lattice.resolution(), [s, t, u], &mut sc.acc);
        }
        if let Some(f) = folded
            && fold.iter().any(|f| *f)
        {
            horner_soa(f, k.lattice.resolution(), [s, t, u], &mut sc.facc);
        }
        finish_sub(rest, w, out, sc);
        return;
    }
    // 2. Per-axis Bernstein values.
    for a in 0..3 {
        bernstein_soa(&binom[a], &sc.q[a], padded, &mut sc.b[a]);
    }
    // 3. The tensor contraction, a block of LANES vertices at a time.
    let dd = [&d[0][..], &d[1][..], &d[2][..]];
    let [bs, bt, bu] = &sc.b;
    for b0 in (0..padded).step_by(LANES) {
        #[cfg(target_arch = "x86_64")]
        let acc = match k.simd {
            // SAFETY: the CPU has the features of the chosen function (`Simd` is detected).
            Simd::Avx512 => unsafe { bern_rows_avx512::<L>(bs, bt, bu, b0, dd) },
            // SAFETY: as above.
            Simd::Avx2 => unsafe { bern_rows_avx2::<L>(bs, bt, bu, b0, dd) },
            Simd::None => bern_rows::<L>(bs, bt, bu, b0, dd),
        };
        #[cfg(not(target_arch = "x86_64"))]
        let acc = bern_rows::<L>(bs, bt, bu, b0, dd);
        for a in 0..3 {
            sc.acc[a][b0..b0 + LANES].copy_from_slice(&acc[a]);
        }
    }
    finish_sub(rest, w, out, sc);
}

/// The power-basis sums `acc[a][v] = Σ_r u^r Σ_q t^q Σ_p s^p c[a]_pqr` of the vertices of a
/// sub-block (`q = [s, t, u]`), vertices innermost so the loops vectorise; per vertex the
/// order of [`HORNER_MAX`], each sum from its highest coefficient (no `0 · x + c` step).
#[inline(always)]
fn horner_soa(c: &[Vec<f64>; 3], [l, m, n]: [usize; 3], q: [&[f64]; 3], acc: &mut [[f64; SUB]; 3]) {
    let [s, t, u] = q;
    let nv = s.len();
    let (mut sp, mut tq) = ([0.0f64; SUB], [0.0f64; SUB]);
    let (sp, tq) = (&mut sp[..nv], &mut tq[..nv]);
    for a in 0..3 {
        let acc = &mut acc[a][..nv];
        for r in (0..n).rev() {
            for q in (0..m).rev() {
                let row = &c[a][(r * m + q) * l..(r * m + q + 1) * l];
                sp.fill(row[l - 1]);
                for p in (0..l - 1).rev() {
                    for (x, s) in sp.iter_mut().zip(s) {
                        *x = x.mul_add(*s, row[p]);
                    }
                }
                if q == m - 1 {
                    tq.copy_from_slice(sp);
                } else {
                    for ((y, t), x) in tq.iter_mut().zip(t).zip(sp.iter()) {
                        *y = y.mul_add(*t, *x);
                    }
                }
            }
            if r == n - 1 {
                acc.copy_from_slice(tq);
            } else {
                for ((z, u), y) in acc.iter_mut().zip(u).zip(tq.iter()) {
                    *z = z.mul_add(*u, *y);
                }
            }
        }
    }
}

/// Whether a lattice of `res` points with options `o` has [`Kernel::folded`] coefficients:
/// Bernstein on every axis, 2 to [`HORNER_MAX`] points per axis, not
/// [`OutsidePolicy::Falloff`].
fn folds(res: &[usize; 3], o: &FfdOptions) -> bool {
    o.basis.iter().all(|b| *b == Basis::Bernstein)
        && res.iter().all(|n| (2..=HORNER_MAX).contains(n))
        && !matches!(o.outside, OutsidePolicy::Falloff { .. })
}

/// The local coordinates of the vertices of a binding that folds ([`Kernel::folded`]),
/// found once at bind time with the kernels' arithmetic (the same bits), so the per-frame
/// kernel reads them instead of the rest positions.
#[derive(Clone, Debug)]
struct BernLocal {
    /// `s`, `t`, `u` of every vertex (`Parallelepiped::to_local`, glam's order).
    q: [Vec<f64>; 3],
    /// 1 where `(s, t, u) ∈ [0, 1]³`, else 0.
    fold: Vec<u8>,
}

/// A range of a [`BernLocal`].
#[derive(Clone, Copy)]
struct LocalRef<'a> {
    q: [&'a [f64]; 3],
    fold: &'a [u8],
}

impl LocalRef<'_> {
    fn len(&self) -> usize {
        self.fold.len()
    }
}

impl BernLocal {
    /// `None` unless the lattice and options fold.
    fn new(rest: &[DVec3], lattice: &Lattice, o: &FfdOptions) -> Option<Self> {
        if !folds(&lattice.resolution(), o) {
            return None;
        }
        let frame = lattice.frame();
        let (inv, origin) = (frame.inverse_axes(), frame.origin());
        let n = rest.len();
        let mut q = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut fold = vec![0u8; n];
        const CH: usize = 1 << 14;
        let [s, t, u] = &mut q;
        s.par_chunks_mut(CH)
            .zip(t.par_chunks_mut(CH))
            .zip(u.par_chunks_mut(CH))
            .zip(fold.par_chunks_mut(CH))
            .zip(rest.par_chunks(CH))
            .for_each(|((((s, t), u), f), rest)| {
                for (v, p) in rest.iter().enumerate() {
                    let d = *p - origin;
                    let c = [0, 1, 2]
                        .map(|a| (inv.x_axis[a] * d.x + inv.y_axis[a] * d.y) + inv.z_axis[a] * d.z);
                    [s[v], t[v], u[v]] = c;
                    f[v] = u8::from(c.iter().all(|c| (0.0..=1.0).contains(c)));
                }
            });
        Some(BernLocal { q, fold })
    }

    fn slice(&self, r: std::ops::Range<usize>) -> LocalRef<'_> {
        LocalRef { q: self.q.each_ref().map(|q| &q[r.clone()]), fold: &self.fold[r] }
    }
}

/// Step 4 of a sub-block: `P + scale · w · Σ` (`x · 1 = x` exactly, so no special case for
/// unit scales).
#[inline(always)]
fn finish_sub(rest: &[DVec3], w: Option<&[f64]>, out: &mut [DVec3], sc: &BernScratch) {
    let nv = rest.len();
    for v in 0..nv {
        let p = rest[v];
        let s = match w {
            Some(w) => sc.scale[v] * w[v],
            None => sc.scale[v],
        };
        let disp = DVec3::new(sc.acc[0][v], sc.acc[1][v], sc.acc[2][v]);
        out[v] = if sc.fold[v] {
            DVec3::new(sc.facc[0][v], sc.facc[1][v], sc.facc[2][v])
        } else if sc.live[v] == 0.0 {
            p
        } else {
            p + disp * s
        };
    }
}

/// Loads 8 consecutive `DVec3` (24 `f64`) as x, y, z registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn load_xyz8(
    src: *const f64,
) -> (std::arch::x86_64::__m512d, std::arch::x86_64::__m512d, std::arch::x86_64::__m512d) {
    use std::arch::x86_64::*;
    const IX: [[i64; 8]; 6] = [
        [0, 3, 6, 9, 12, 15, 0, 0],
        [0, 1, 2, 3, 4, 5, 10, 13],
        [1, 4, 7, 10, 13, 0, 0, 0],
        [0, 1, 2, 3, 4, 8, 11, 14],
        [2, 5, 8, 11, 14, 0, 0, 0],
        [0, 1, 2, 3, 4, 9, 12, 15],
    ];
    // SAFETY: the caller guarantees 24 readable f64 at `src`.
    unsafe {
        let ix = |i: usize| _mm512_loadu_si512(IX[i].as_ptr().cast());
        let (a, b, c) =
            (_mm512_loadu_pd(src), _mm512_loadu_pd(src.add(8)), _mm512_loadu_pd(src.add(16)));
        let x = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ix(0), b), ix(1), c);
        let y = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ix(2), b), ix(3), c);
        let z = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ix(4), b), ix(5), c);
        (x, y, z)
    }
}

/// Stores x, y, z registers as 8 consecutive `DVec3` (24 `f64`); with `stream`, by
/// non-temporal stores (then `dst` must be 64-byte aligned, and the caller fences).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store_xyz8(
    dst: *mut f64,
    x: std::arch::x86_64::__m512d,
    y: std::arch::x86_64::__m512d,
    z: std::arch::x86_64::__m512d,
    stream: bool,
) {
    use std::arch::x86_64::*;
    const IX: [[i64; 8]; 6] = [
        [0, 8, 0, 1, 9, 0, 2, 10],
        [0, 1, 8, 3, 4, 9, 6, 7],
        [0, 3, 11, 0, 4, 12, 0, 5],
        [10, 1, 2, 11, 4, 5, 12, 7],
        [13, 0, 6, 14, 0, 7, 15, 0],
        [0, 13, 2, 3, 14, 5, 6, 15],
    ];
    // SAFETY: the caller guarantees 24 writable f64 at `dst` (64-byte aligned with `stream`).
    unsafe {
        let ix = |i: usize| _mm512_loadu_si512(IX[i].as_ptr().cast());
        let a = _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, ix(0), y), ix(1), z);
        let b = _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, ix(2), y), ix(3), z);
        let c = _mm512_permutex2var_pd(_mm512_permutex2var_pd(x, ix(4), y), ix(5), z);
        if stream {
            _mm512_stream_pd(dst, a);
            _mm512_stream_pd(dst.add(8), b);
            _mm512_stream_pd(dst.add(16), c);
        } else {
            _mm512_storeu_pd(dst, a);
            _mm512_storeu_pd(dst.add(8), b);
            _mm512_storeu_pd(dst.add(16), c);
        }
    }
}

/// Degree-`n` Bernstein values of 8 lanes into `out[..=n]`, in [`bernstein_soa`]'s order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn bernstein8(
    binom: &[f64],
    t: std::arch::x86_64::__m512d,
    out: &mut [std::arch::x86_64::__m512d],
) {
    use std::arch::x86_64::*;
    let n = binom.len() - 1;
    let one = _mm512_set1_pd(1.0);
    let mut p = one;
    for o in out.iter_mut().take(n + 1) {
        *o = p;
        p = _mm512_mul_pd(p, t);
    }
    let u = _mm512_sub_pd(one, t);
    let mut q = one;
    for i in (0..=n).rev() {
        out[i] = _mm512_mul_pd(out[i], _mm512_mul_pd(q, _mm512_set1_pd(binom[i])));
        q = _mm512_mul_pd(q, u);
    }
}

/// The whole Bernstein FFD of a chunk in AVX-512 registers, 8 vertices at a time (policies
/// `Untouched`, `Extend`, `Extrapolate`): the same operations in the same order as
/// [`bern_lanes`], so the same bits. With the binding's local coordinates `pre` (for this
/// chunk), a block whose 8 vertices all fold ([`Kernel::folded`]) reads only them.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
unsafe fn bern_fused_avx512<const L: usize>(
    k: &Kernel<'_>,
    binom: &[Vec<f64>; 3],
    d: &[Vec<f64>; 3],
    rest: &[DVec3],
    w: Option<&[f64]>,
    pre: Option<LocalRef<'_>>,
    out: &mut [DVec3],
) {
    use std::arch::x86_64::*;
    let [_, m, n] = k.lattice.resolution();
    assert!(binom[0].len() == L && binom[1].len() == m && binom[2].len() == n, "binomials");
    assert!(d.iter().all(|d| d.len() >= L * m * n) && rest.len() == out.len(), "lengths");
    assert!(w.is_none_or(|w| w.len() == rest.len()), "weights");
    assert!(pre.is_none_or(|p| p.len() == rest.len()), "local coordinates");
    let frame = *k.lattice.frame();
    let (inv, origin) = (frame.inverse_axes(), frame.origin());
    let policy = k.opts.outside;
    let horner = k.horner.as_ref();
    // The folded coefficients apply only without vertex weights.
    let folded = k.folded.as_ref().filter(|_| w.is_none());
    for c in horner.iter().chain(folded.iter()) {
        assert!(c.iter().all(|c| c.len() >= L * m * n), "coefficients");
    }
    // SAFETY (whole body): 8-lane loads and stores of `rest`/`out`/`w`/`pre` at `b0 .. b0 + 8`
    // with `b0 + 8 ≤ len` (full blocks) or on 8-element local arrays (the tail); displacement
    // and coefficient reads at `row + i < m · n · L` (asserted); prefetches never fault; CPU
    // features guaranteed by the caller.
    unsafe {
        let s = _mm512_set1_pd;
        let inv_r: [[__m512d; 3]; 3] =
            std::array::from_fn(|a| [s(inv.x_axis[a]), s(inv.y_axis[a]), s(inv.z_axis[a])]);
        let org = [s(origin.x), s(origin.y), s(origin.z)];
        let (lo, hi) = (s(-MEMBERSHIP_EPS), s(1.0 + MEMBERSHIP_EPS));
        let (zero, one) = (s(0.0), s(1.0));
        let (px, py, pz) = (d[0].as_ptr(), d[1].as_ptr(), d[2].as_ptr());
        let mut bt = vec![zero; m];
        let mut bu = vec![zero; n];
        // The Horner sums of a block: `$m × $n` rows of `L` power-basis coefficients per
        // component (pointers `$h`), at local coordinates `$q`, into `$acc` (x, y, z).
        macro_rules! horner {
            ($h:ident, $q:ident, $acc:ident, $m:expr, $n:expr) => {
                for r in (0..$n).rev() {
                    let (mut tx, mut ty, mut tz) = (zero, zero, zero);
                    for qq in (0..$m).rev() {
                        let o = (r * $m + qq) * L;
                        let (mut sx, mut sy, mut sz) = (
                            s(*$h[0].add(o + L - 1)),
                            s(*$h[1].add(o + L - 1)),
                            s(*$h[2].add(o + L - 1)),
                        );
                        for p in (0..L - 1).rev() {
                            sx = _mm512_fmadd_pd(sx, $q[0], s(*$h[0].add(o + p)));
                            sy = _mm512_fmadd_pd(sy, $q[0], s(*$h[1].add(o + p)));
                            sz = _mm512_fmadd_pd(sz, $q[0], s(*$h[2].add(o + p)));
                        }
                        if qq == $m - 1 {
                            (tx, ty, tz) = (sx, sy, sz);
                        } else {
                            tx = _mm512_fmadd_pd(tx, $q[1], sx);
                            ty = _mm512_fmadd_pd(ty, $q[1], sy);
                            tz = _mm512_fmadd_pd(tz, $q[1], sz);
                        }
                    }
                    if r == $n - 1 {
                        $acc = [tx, ty, tz];
                    } else {
                        $acc[0] = _mm512_fmadd_pd($acc[0], $q[2], tx);
                        $acc[1] = _mm512_fmadd_pd($acc[1], $q[2], ty);
                        $acc[2] = _mm512_fmadd_pd($acc[2], $q[2], tz);
                    }
                }
            };
        }
        // The Horner sums of the coefficients `$c` (x, y, z) at `$q`, the order of
        // `HORNER_MAX`; each starts from its highest coefficient (no `0 · x + c` step). A cube
        // of `L` points per axis is unrolled whole (constant loop bounds).
        macro_rules! power_sums {
            ($c:expr, $q:ident) => {{
                let [cx, cy, cz]: &[Vec<f64>; 3] = $c;
                let h = [cx.as_ptr(), cy.as_ptr(), cz.as_ptr()];
                let mut acc = [zero; 3];
                if m == L && n == L {
                    horner!(h, $q, acc, L, L);
                } else {
                    horner!(h, $q, acc, m, n);
                }
                acc
            }};
        }
        // A block from its rest positions (macros, not closures, so the block is always
        // inlined into the vertex loop): local coordinates, the outside policy, the
        // displacement of the live lanes, and the folded sums of the lanes that fold.
        macro_rules! block {
            ($src:expr, $wts:expr, $dst:expr, $bt:expr, $bu:expr, $stream:expr) => {{
                let (src, wts, dst): (*const f64, Option<*const f64>, *mut f64) =
                    ($src, $wts, $dst);
                let (bt, bu, stream): (&mut [__m512d], &mut [__m512d], bool) = ($bt, $bu, $stream);
                let (x, y, z) = load_xyz8(src);
                let dv =
                    [_mm512_sub_pd(x, org[0]), _mm512_sub_pd(y, org[1]), _mm512_sub_pd(z, org[2])];
                let mut q: [__m512d; 3] = std::array::from_fn(|a| {
                    _mm512_add_pd(
                        _mm512_add_pd(
                            _mm512_mul_pd(inv_r[a][0], dv[0]),
                            _mm512_mul_pd(inv_r[a][1], dv[1]),
                        ),
                        _mm512_mul_pd(inv_r[a][2], dv[2]),
                    )
                });
                // `q ∈ [0, 1]³` before any clamping (the policies leave such lanes alone).
                let mut fold: __mmask8 = 0;
                if folded.is_some() {
                    fold = 0xff;
                    for c in &q {
                        fold &= _mm512_cmp_pd_mask::<_CMP_GE_OQ>(*c, zero)
                            & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(*c, one);
                    }
                }
                // Lanes outside the box keep whatever coordinates they have: their sums are
                // not used.
                let mut live: __mmask8 = 0xff;
                match policy {
                    OutsidePolicy::Untouched => {
                        for c in &q {
                            live &= _mm512_cmp_pd_mask::<_CMP_GE_OQ>(*c, lo)
                                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(*c, hi);
                        }
                    }
                    OutsidePolicy::Extend => {
                        for c in &mut q {
                            *c = _mm512_min_pd(_mm512_max_pd(*c, zero), one);
                        }
                    }
                    _ => {}
                }
                let (mut ox, mut oy, mut oz) = (x, y, z);
                if live & !fold != 0 {
                    let (mut ax, mut ay, mut az) = (zero, zero, zero);
                    if let Some(c) = horner {
                        [ax, ay, az] = power_sums!(c, q);
                    } else {
                        let mut bs = [zero; L];
                        bernstein8(&binom[0], q[0], &mut bs);
                        bernstein8(&binom[1], q[1], bt);
                        bernstein8(&binom[2], q[2], bu);
                        let mut row = 0;
                        for wk in bu.iter() {
                            for wj in bt.iter() {
                                let (mut qx, mut qy, mut qz) = (zero, zero, zero);
                                for i in 0..L {
                                    qx = _mm512_fmadd_pd(bs[i], s(*px.add(row + i)), qx);
                                    qy = _mm512_fmadd_pd(bs[i], s(*py.add(row + i)), qy);
                                    qz = _mm512_fmadd_pd(bs[i], s(*pz.add(row + i)), qz);
                                }
                                let wjk = _mm512_mul_pd(*wj, *wk);
                                ax = _mm512_fmadd_pd(qx, wjk, ax);
                                ay = _mm512_fmadd_pd(qy, wjk, ay);
                                az = _mm512_fmadd_pd(qz, wjk, az);
                                row += L;
                            }
                        }
                    }
                    if let Some(wp) = wts {
                        let wv = _mm512_loadu_pd(wp);
                        ax = _mm512_mul_pd(ax, wv);
                        ay = _mm512_mul_pd(ay, wv);
                        az = _mm512_mul_pd(az, wv);
                    }
                    ox = _mm512_mask_add_pd(x, live, x, ax);
                    oy = _mm512_mask_add_pd(y, live, y, ay);
                    oz = _mm512_mask_add_pd(z, live, z, az);
                }
                if let Some(c) = folded
                    && fold != 0
                {
                    let [fx, fy, fz] = power_sums!(c, q);
                    ox = _mm512_mask_blend_pd(fold, ox, fx);
                    oy = _mm512_mask_blend_pd(fold, oy, fy);
                    oz = _mm512_mask_blend_pd(fold, oz, fz);
                }
                store_xyz8(dst, ox, oy, oz, stream);
            }};
        }
        // Fewer than `LANES` vertices `a..b` through local arrays (a block's arithmetic does
        // not depend on its neighbours, so padding lanes change nothing).
        let partial =
            |a: usize, b: usize, bt: &mut [__m512d], bu: &mut [__m512d], out: &mut [DVec3]| {
                let len = b - a;
                if len == 0 {
                    return;
                }
                let mut r = [rest[b - 1]; LANES];
                r[..len].copy_from_slice(&rest[a..b]);
                let mut ww = [1.0; LANES];
                if let Some(w) = w {
                    ww[..len].copy_from_slice(&w[a..b]);
                }
                let mut o = [DVec3::ZERO; LANES];
                let wp = w.map(|_| ww.as_ptr());
                block!(r.as_ptr().cast(), wp, o.as_mut_ptr().cast(), bt, bu, false);
                out[a..b].copy_from_slice(&o[..len]);
            };
        // Large outputs are written with non-temporal stores (no read-for-ownership of lines
        // that are overwritten whole): 8 vertices are 192 bytes, three cache lines, so once
        // the first block starts on a line boundary every block does. The few vertices before
        // it go through `partial`. Small outputs stay in cache with plain stores.
        let base = out.as_ptr() as usize;
        let stream = k.stream;
        let head = if stream {
            (0..LANES).find(|&h| (base + h * 24).is_multiple_of(64)).unwrap_or(0).min(rest.len())
        } else {
            0
        };
        let aligned = stream && (base + head * 24).is_multiple_of(64);
        partial(0, head, &mut bt, &mut bu, out);
        let full = head + (rest.len() - head) / LANES * LANES;
        let (src, dst) = (rest.as_ptr().cast::<f64>(), out.as_mut_ptr().cast::<f64>());
        // The bind-time coordinates, used by blocks that fold whole.
        let fast = folded.zip(pre);
        for b0 in (head..full).step_by(LANES) {
            if let Some((c, pre)) = fast
                && pre.fold.as_ptr().add(b0).cast::<u64>().read_unaligned() == ALL_FOLD
            {
                let [ps, pt, pu] = pre.q.map(|q| q.as_ptr().add(b0));
                for p in [ps, pt, pu] {
                    _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(PREFETCH_VERTS).cast());
                }
                let q = [_mm512_loadu_pd(ps), _mm512_loadu_pd(pt), _mm512_loadu_pd(pu)];
                let [fx, fy, fz] = power_sums!(c, q);
                store_xyz8(dst.add(3 * b0), fx, fy, fz, aligned);
                continue;
            }
            let p = src.add(3 * b0).wrapping_add(3 * PREFETCH_VERTS).cast::<i8>();
            for line in 0..3 {
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line));
            }
            let wp = w.map(|w| w.as_ptr().add(b0));
            block!(src.add(3 * b0), wp, dst.add(3 * b0), &mut bt, &mut bu, aligned);
        }
        if aligned {
            // Order the non-temporal stores before anything that follows.
            _mm_sfence();
        }
        partial(full, rest.len(), &mut bt, &mut bu, out);
    }
}

/// Eight `1` bytes: a block of [`LocalRef::fold`] that folds whole.
const ALL_FOLD: u64 = 0x0101_0101_0101_0101;

/// How far ahead (in vertices) the AVX-512 Bernstein kernel prefetches its input.
const PREFETCH_VERTS: usize = 64;

/// Outputs of at least this many bytes are written with non-temporal stores (where the kernel
/// has them: the AVX-512 Bernstein kernel).
const STREAM_MIN_BYTES: usize = 4 << 20;

#[inline(always)]
fn bern_chunk_dyn(
    k: &Kernel<'_>,
    binom: &[Vec<f64>; 3],
    d: &[Vec<f64>; 3],
    rest: &[DVec3],
    w: Option<&[f64]>,
    out: &mut [DVec3],
) {
    let [l, m, n] = k.lattice.resolution();
    let frame = *k.lattice.frame();
    let mut bs = vec![0.0; l];
    let mut bt = vec![0.0; m];
    let mut bu = vec![0.0; n];
    let mut acc = vec![0.0; 3 * l];
    for (i, (p, o)) in rest.iter().zip(out.iter_mut()).enumerate() {
        let stu = frame.to_local(*p);
        let Some((q, scale)) = outside_adjust(k.lattice, k.opts.outside, *p, stu) else {
            *o = *p;
            continue;
        };
        let q = if matches!(k.opts.outside, OutsidePolicy::Extend) {
            q.clamp(DVec3::ZERO, DVec3::ONE)
        } else {
            q
        };
        bernstein_into(&binom[0], q.x, &mut bs);
        bernstein_into(&binom[1], q.y, &mut bt);
        bernstein_into(&binom[2], q.z, &mut bu);
        acc.iter_mut().for_each(|a| *a = 0.0);
        let (ax, rest_acc) = acc.split_at_mut(l);
        let (ay, az) = rest_acc.split_at_mut(l);
        let mut row = 0;
        for &wk in &bu {
            for &wj in &bt {
                let wjk = wj * wk;
                for a in 0..l {
                    ax[a] = d[0][row + a].mul_add(wjk, ax[a]);
                    ay[a] = d[1][row + a].mul_add(wjk, ay[a]);
                    az[a] = d[2][row + a].mul_add(wjk, az[a]);
                }
                row += l;
            }
        }
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        for a in 0..l {
            x = ax[a].mul_add(bs[a], x);
            y = ay[a].mul_add(bs[a], y);
            z = az[a].mul_add(bs[a], z);
        }
        *o = finish(*p, DVec3::new(x, y, z), scale, w, i);
    }
}

/// Per-axis 4-tap weights and padded base index of a local basis.
#[inline(always)]
fn local_axis(basis: Basis, n: usize, x: f64, extrapolate: bool) -> ([f64; 4], usize) {
    if n == 1 {
        return ([0.0, 1.0, 0.0, 0.0], 2);
    }
    let (c, t) = local_cell(n, x * (n - 1) as f64, extrapolate);
    // taps c-1..c+2 → padded c+2..c+5
    (cubic_weights(basis, t), (c + 2) as usize)
}

#[inline(always)]
fn local_chunk(
    k: &Kernel<'_>,
    padded: [usize; 3],
    d: &[Vec<f64>; 3],
    rest: &[DVec3],
    w: Option<&[f64]>,
    out: &mut [DVec3],
) {
    #[cfg(target_arch = "x86_64")]
    if k.simd != Simd::None && !matches!(k.opts.outside, OutsidePolicy::Falloff { .. }) {
        let ls = local_lanes::LaneSetup::new(k, padded, d);
        let emit = |i: usize, p: &[DVec3; local_lanes::MAX_LANES], len: usize| {
            if len == local_lanes::MAX_LANES {
                out[i..i + local_lanes::MAX_LANES].copy_from_slice(p);
            } else {
                out[i..i + len].copy_from_slice(&p[..len]);
            }
        };
        // SAFETY: the CPU has the features of the chosen kernel (`Simd` is detected).
        match k.simd {
            Simd::Avx512 => unsafe { local_lanes::local_lanes_avx512(&ls, rest, w, emit) },
            _ => unsafe { local_lanes::local_lanes_avx2(&ls, rest, w, emit) },
        }
        return;
    }
    let res = k.lattice.resolution();
    let frame = *k.lattice.frame();
    let b = k.opts.basis;
    let extrapolate = matches!(k.opts.outside, OutsidePolicy::Extrapolate);
    let (su, sw) = (padded[0], padded[0] * padded[1]);
    for (i, (p, o)) in rest.iter().zip(out.iter_mut()).enumerate() {
        let stu = frame.to_local(*p);
        let Some((q, scale)) = outside_adjust(k.lattice, k.opts.outside, *p, stu) else {
            *o = *p;
            continue;
        };
        let (wu, bu) = local_axis(b[0], res[0], q.x, extrapolate);
        let (wv, bv) = local_axis(b[1], res[1], q.y, extrapolate);
        let (ww, bw) = local_axis(b[2], res[2], q.z, extrapolate);
        let base = bu + su * bv + sw * bw;
        #[cfg(target_arch = "x86_64")]
        let [ax, ay, az] = if k.simd != Simd::None {
            // SAFETY: `simd` is set only when the CPU has AVX2 and FMA.
            unsafe { local_rows_avx2(d, base, su, sw, &wv, &ww) }
        } else {
            local_rows(d, base, su, sw, &wv, &ww)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let [ax, ay, az] = local_rows(d, base, su, sw, &wv, &ww);
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        for a in 0..4 {
            x = ax[a].mul_add(wu[a], x);
            y = ay[a].mul_add(wu[a], y);
            z = az[a].mul_add(wu[a], z);
        }
        *o = finish(*p, DVec3::new(x, y, z), scale, w, i);
    }
}

fn mixed_chunk(k: &Kernel<'_>, d: &[DVec3], rest: &[DVec3], w: Option<&[f64]>, out: &mut [DVec3]) {
    let [nu, nv, _] = k.lattice.resolution();
    for (i, (p, o)) in rest.iter().zip(out.iter_mut()).enumerate() {
        let stu = k.lattice.frame().to_local(*p);
        let Some((taps, scale)) = axis_taps(k.lattice, &k.opts, *p, stu) else {
            *o = *p;
            continue;
        };
        let mut acc = DVec3::ZERO;
        for &(kk, wk) in &taps[2] {
            for &(j, wj) in &taps[1] {
                for &(ii, wi) in &taps[0] {
                    acc += d[ii + nu * (j + nv * kk)] * (wi * wj * wk);
                }
            }
        }
        *o = finish(*p, acc, scale, w, i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Parallelepiped;
    use test_support::assert_close;

    fn sheared() -> Lattice {
        sheared_with([4, 3, 5])
    }

    fn sheared_with(res: [usize; 3]) -> Lattice {
        let f = Parallelepiped::new(
            DVec3::new(-1.0, -0.5, -0.2),
            DVec3::new(2.0, 0.2, 0.0),
            DVec3::new(0.3, 1.5, 0.1),
            DVec3::new(-0.2, 0.1, 1.2),
        )
        .unwrap();
        Lattice::new(f, res).unwrap()
    }

    fn cloud(n: usize) -> Vec<DVec3> {
        // deterministic points in and around the box
        (0..n)
            .map(|i| {
                let h = |k: u64| ((i as u64 * 2654435761 + k * 40503) % 10007) as f64 / 10007.0;
                DVec3::new(h(1) * 3.0 - 1.3, h(2) * 2.4 - 0.8, h(3) * 1.8 - 0.4)
            })
            .collect()
    }

    /// `cloud(n)`, then a run inside the box (whole blocks that fold) with one point outside
    /// in the middle of it, points on the faces, then scattered points again.
    fn mixed_cloud(rest: &Lattice, n: usize) -> Vec<DVec3> {
        let mut pts = cloud(n);
        let f = rest.frame();
        pts.extend(cloud(203).into_iter().map(|p| f.to_world(f.to_local(p).abs().fract())));
        pts[n + 97] = f.to_world(DVec3::new(0.5, 1.5, 0.5));
        pts.extend([0.0, 1.0].map(|c| f.to_world(DVec3::new(c, 0.3, 1.0))));
        pts.extend(cloud(97));
        pts
    }

    /// A slow, obviously-correct evaluation for mixed/any bases (independent reference).
    fn reference(rest: &Lattice, posed: &Lattice, o: &FfdOptions, p: DVec3) -> DVec3 {
        let stu = rest.frame().to_local(p);
        let Some((taps, scale)) = axis_taps(rest, o, p, stu) else { return p };
        let rp = rest.rest_points();
        let mut acc = DVec3::ZERO;
        for &(k, wk) in &taps[2] {
            for &(j, wj) in &taps[1] {
                for &(i, wi) in &taps[0] {
                    let idx = rest.index(i, j, k);
                    acc += (posed.points()[idx] - rp[idx]) * (wi * wj * wk);
                }
            }
        }
        p + acc * scale * o.strength
    }

    fn posed(rest: &Lattice, amp: f64) -> Lattice {
        let mut p = rest.clone();
        for (n, q) in p.points_mut().iter_mut().enumerate() {
            let h = |k: u64| (((n as u64 + 3) * 7919 * (k + 1)) % 101) as f64 / 101.0 - 0.5;
            *q += DVec3::new(h(1), h(2), h(3)) * amp;
        }
        p
    }

    #[test]
    fn ffd_identity_lattice_is_identity() {
        let rest = sheared();
        let pts = cloud(500);
        for b in Basis::ALL {
            for outside in
                [OutsidePolicy::Untouched, OutsidePolicy::Extend, OutsidePolicy::Extrapolate]
            {
                let o = FfdOptions::DEFAULT.with_basis(b).with_outside(outside);
                let out =
                    FfdBinding::with_options(&pts, &rest, o).unwrap().deformed(&rest).unwrap();
                for (a, e) in out.iter().zip(&pts) {
                    assert_close!(a.to_array(), e.to_array(), 1e-14);
                }
            }
        }
    }

    #[test]
    fn ffd_fast_kernels_match_reference() {
        // [3, 4, 2]: the Bernstein kernels evaluate it in the power basis (Horner); [3, 3, 3]
        // and [4, 4, 4] take the unrolled cube form of it.
        for res in [[4, 3, 5], [3, 4, 2], [2, 1, 4], [3, 3, 3], [4, 4, 4]] {
            fast_kernels_match_reference(res);
        }
    }

    fn fast_kernels_match_reference(res: [usize; 3]) {
        let rest = sheared_with(res);
        let pts = mixed_cloud(&rest, 800);
        let pz = posed(&rest, 0.3);
        let mixes = [
            [Basis::Bernstein; 3],
            [Basis::BSpline; 3],
            [Basis::Linear, Basis::Cardinal, Basis::CatmullRom],
            [Basis::Bernstein, Basis::BSpline, Basis::Linear],
        ];
        for bases in mixes {
            for outside in [
                OutsidePolicy::Untouched,
                OutsidePolicy::Extend,
                OutsidePolicy::Extrapolate,
                OutsidePolicy::Falloff { distance: 0.4 },
            ] {
                let o =
                    FfdOptions::DEFAULT.with_bases(bases).with_outside(outside).with_strength(0.7);
                let out = FfdBinding::with_options(&pts, &rest, o).unwrap().deformed(&pz).unwrap();
                for (a, p) in out.iter().zip(&pts) {
                    let e = reference(&rest, &pz, &o, *p);
                    assert_close!(a.to_array(), e.to_array(), 1e-13, "{bases:?} {outside:?}");
                }
            }
        }
    }

    #[test]
    fn ffd_simd_paths_are_bit_identical() {
        // [3, 4, 2]: the Bernstein power basis (Horner) on every path; [3, 3, 3]: its unrolled
        // cube form.
        for res in [[4, 3, 5], [3, 4, 2], [3, 3, 3]] {
            simd_paths_are_bit_identical(res);
        }
    }

    /// The vector extensions this CPU can run, the widest first, scalar last.
    fn available_simd() -> Vec<Simd> {
        [Simd::Avx512, Simd::Avx2, Simd::None]
            .into_iter()
            .filter(|s| match (s, detect_simd()) {
                (Simd::Avx512, d) => d == Simd::Avx512,
                (Simd::Avx2, d) => d != Simd::None,
                _ => true,
            })
            .collect()
    }

    fn simd_paths_are_bit_identical(res: [usize; 3]) {
        // The AVX-512, AVX2 and scalar kernels do the same operations in the same order.
        let rest = sheared_with(res);
        let pts = mixed_cloud(&rest, 803);
        let pz = posed(&rest, 0.3);
        let rp = rest.rest_points();
        let weights: Vec<f64> = (0..pts.len()).map(|i| (i % 7) as f64 / 6.0).collect();
        let available = available_simd();
        for bases in [
            [Basis::Bernstein; 3],
            [Basis::BSpline; 3],
            [Basis::Linear, Basis::Cardinal, Basis::CatmullRom],
        ] {
            for outside in [
                OutsidePolicy::Untouched,
                OutsidePolicy::Extend,
                OutsidePolicy::Extrapolate,
                OutsidePolicy::Falloff { distance: 0.4 },
            ] {
                for w in [None, Some(&weights[..])] {
                    let o = FfdOptions::DEFAULT.with_bases(bases).with_outside(outside);
                    let local = BernLocal::new(&pts, &rest, &o);
                    assert_eq!(local.is_some(), folds(&res, &o) && bases[0] == Basis::Bernstein);
                    if let Some(l) = &local {
                        // whole blocks fold, and some points do not
                        assert!(l.fold.windows(16).any(|f| f.iter().all(|f| *f == 1)));
                        assert!(l.fold.contains(&0));
                    }
                    let mut results = Vec::new();
                    // The AVX-512 Bernstein kernel with and without the bind-time coordinates.
                    for (simd, pre) in available
                        .iter()
                        .map(|s| (*s, None))
                        .chain(local.iter().map(|l| (Simd::Avx512, Some(l.slice(0..pts.len())))))
                        .filter(|(s, _)| available.contains(s))
                    {
                        // With and without non-temporal stores (the AVX-512 Bernstein kernel
                        // streams large outputs, after a head that reaches a cache line).
                        for stream in [false, true] {
                            let mut k = Kernel::new(&rest, &rp, &pz, &o).unwrap();
                            k.simd = simd;
                            k.stream = stream;
                            for skip in [0, 1, 3] {
                                // Outputs starting at every 8-byte offset of a line.
                                let mut out = vec![DVec3::ZERO; pts.len() + skip];
                                run_chunk(&k, &pts, w, pre, &mut out[skip..]);
                                results.push(out[skip..].to_vec());
                            }
                        }
                    }
                    for r in &results[1..] {
                        for (a, b) in r.iter().zip(&results[0]) {
                            assert_eq!(
                                a.to_array().map(f64::to_bits),
                                b.to_array().map(f64::to_bits)
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn ffd_cell_order_gives_the_same_bits() {
        // Points in a scattered order: the binding groups them by lattice cell and writes each
        // result at its own index. Every vector path and thread count gives the bits of the
        // per-vertex scalar kernel in the input order.
        let rest = sheared();
        let pts = cloud(3001);
        let pz = posed(&rest, 0.3);
        let rp = rest.rest_points();
        let weights: Vec<f64> = (0..pts.len()).map(|i| (i % 5) as f64 / 4.0).collect();
        let available = available_simd();
        let pools: Vec<rayon::ThreadPool> = [1, 2, 3]
            .map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap())
            .into();
        // Every vector path and pool gives the bits of the scalar kernel in the input order.
        let same_bits = |b: &FfdBinding, pts: &[DVec3], w: Option<&[f64]>, what: &str| {
            let mut k = Kernel::new(&rest, &rp, &pz, &b.options).unwrap();
            k.simd = Simd::None;
            let mut expected = vec![DVec3::ZERO; pts.len()];
            run_chunk(&k, pts, w, None, &mut expected);
            for &simd in &available {
                for pool in &pools {
                    let mut out = vec![DVec3::splat(f64::NAN); pts.len()];
                    pool.install(|| b.apply_simd(&pz, &mut out, simd)).unwrap();
                    let bits = |p: &DVec3| p.to_array().map(f64::to_bits);
                    assert!(
                        out.iter().zip(&expected).all(|(a, e)| bits(a) == bits(e)),
                        "{what}, {} threads",
                        pool.current_num_threads()
                    );
                }
            }
        };
        for bases in [[Basis::BSpline; 3], [Basis::Linear, Basis::Cardinal, Basis::CatmullRom]] {
            for outside in
                [OutsidePolicy::Untouched, OutsidePolicy::Extend, OutsidePolicy::Extrapolate]
            {
                for w in [None, Some(&weights)] {
                    let o = FfdOptions::DEFAULT.with_bases(bases).with_outside(outside);
                    let mut b = FfdBinding::with_options(&pts, &rest, o).unwrap();
                    if let Some(w) = w {
                        b = b.with_weights(w.clone()).unwrap();
                    }
                    assert!(b.cells.is_some(), "a scattered order is regrouped by cell");
                    same_bits(&b, &pts, w.map(|w| &w[..]), &format!("{bases:?} {outside:?}"));
                }
            }
        }
        // More than one sorting window: each window is regrouped on its own, the bits stay.
        let many = cloud(local_lanes::ORDER_WINDOW + 7001);
        let b = FfdBinding::with_options(&many, &rest, FfdOptions::DEFAULT).unwrap();
        let order = &b.cells.as_ref().expect("a scattered order is regrouped by cell").order;
        for (w, slots) in order.chunks(local_lanes::ORDER_WINDOW).enumerate() {
            let lo = (w * local_lanes::ORDER_WINDOW) as u32;
            assert!(slots.iter().all(|&v| v >= lo && v < lo + slots.len() as u32), "window {w}");
        }
        same_bits(&b, &many, None, "two windows");
        // A mesh-like order (runs of neighbouring points) is kept as is.
        let f = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE).unwrap();
        let coarse = Lattice::new(f, [3, 3, 3]).unwrap();
        let line: Vec<DVec3> = (0..4000).map(|i| DVec3::new(i as f64 / 4000.0, 0.3, 0.6)).collect();
        assert!(FfdBinding::new(&line, &coarse).unwrap().cells.is_none());
    }

    #[test]
    fn ffd_folded_bernstein_gives_the_same_bits() {
        // The bind-time coordinates over many chunks, with an output large enough to be
        // streamed: every vector path and pool gives the bits of the scalar kernel run on the
        // rest positions alone.
        let rest = sheared_with([3, 3, 3]);
        let pz = posed(&rest, 0.3);
        let rp = rest.rest_points();
        let f = rest.frame();
        let n = STREAM_MIN_BYTES / size_of::<DVec3>() + 3001;
        let mut pts: Vec<DVec3> =
            cloud(n).into_iter().map(|p| f.to_world(f.to_local(p).abs().fract())).collect();
        for p in pts.iter_mut().step_by(997) {
            *p = f.to_world(DVec3::new(0.5, -0.25, 0.5));
        }
        let pools: Vec<rayon::ThreadPool> = [1, 2, 3]
            .map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap())
            .into();
        for outside in [OutsidePolicy::Untouched, OutsidePolicy::Extend] {
            let o = FfdOptions::BERNSTEIN.with_outside(outside);
            let b = FfdBinding::with_options(&pts, &rest, o).unwrap();
            assert!(b.local.is_some());
            let mut k = Kernel::new(&rest, &rp, &pz, &o).unwrap();
            k.simd = Simd::None;
            let mut expected = vec![DVec3::ZERO; n];
            run_chunk(&k, &pts, None, None, &mut expected);
            for &simd in &available_simd() {
                for pool in &pools {
                    let mut out = vec![DVec3::splat(f64::NAN); n];
                    pool.install(|| b.apply_simd(&pz, &mut out, simd)).unwrap();
                    let bits = |p: &DVec3| p.to_array().map(f64::to_bits);
                    assert!(out.iter().zip(&expected).all(|(a, e)| bits(a) == bits(e)));
                }
            }
        }
    }

    #[test]
    fn ffd_high_degree_bernstein_uses_dynamic_kernel() {
        let f = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE).unwrap();
        let rest = Lattice::new(f, [11, 2, 3]).unwrap();
        let pz = posed(&rest, 0.1);
        let pts: Vec<DVec3> = cloud(200).iter().map(|p| p.abs().fract()).collect();
        let o = FfdOptions::BERNSTEIN;
        let out = FfdBinding::with_options(&pts, &rest, o).unwrap().deformed(&pz).unwrap();
        for (a, p) in out.iter().zip(&pts) {
            assert_close!(a.to_array(), reference(&rest, &pz, &o, *p).to_array(), 1e-13);
        }
    }

    #[test]
    fn ffd_affine_lattice_reproduces_affine_map() {
        // Moving every control point by one affine map moves every inside point by that map,
        // for every basis with linear precision (Bernstein, linear, Catmull-Rom, cardinal, and
        // B-spline away from the boundary cells).
        let rest = sheared();
        let m = geom::DAffine3::from_mat3_translation(
            DMat3::from_cols(
                DVec3::new(1.1, 0.2, 0.0),
                DVec3::new(-0.1, 0.9, 0.3),
                DVec3::new(0.0, 0.1, 1.3),
            ),
            DVec3::new(0.2, -0.3, 0.5),
        );
        let pz = rest.map_points(|p| m.transform_point3(p));
        let inside: Vec<DVec3> = cloud(400)
            .into_iter()
            .map(|p| rest.frame().to_world(rest.frame().to_local(p).abs().fract()))
            .collect();
        for b in [Basis::Bernstein, Basis::Linear] {
            let o = FfdOptions::DEFAULT.with_basis(b);
            let out = FfdBinding::with_options(&inside, &rest, o).unwrap().deformed(&pz).unwrap();
            for (a, p) in out.iter().zip(&inside) {
                assert_close!(a.to_array(), m.transform_point3(*p).to_array(), 1e-12, "{b}");
            }
        }
    }

    #[test]
    fn ffd_local_bases_are_c0_and_c1_across_cells() {
        let f = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::new(3.0, 2.0, 2.0)).unwrap();
        let rest = Lattice::new(f, [7, 5, 5]).unwrap();
        let pz = posed(&rest, 0.2);
        for b in [Basis::BSpline, Basis::CatmullRom, Basis::Cardinal, Basis::Linear] {
            let o = FfdOptions::DEFAULT.with_basis(b);
            // s = 0.5 is the knot between cells 2 and 3 along x (l = 6 → knots at i/6).
            let knot = DVec3::new(0.5 * 3.0, 1.13, 0.77);
            let h = 1e-7;
            let e = |p: DVec3| ffd_point(&rest, &pz, &o, p).unwrap();
            let (l, c, r) = (e(knot - DVec3::X * h), e(knot), e(knot + DVec3::X * h));
            assert_close!(l.to_array(), c.to_array(), 1e-6, "{b} C0");
            assert_close!(r.to_array(), c.to_array(), 1e-6, "{b} C0");
            if b != Basis::Linear {
                // one-sided derivatives agree
                let (l2, r2) = (e(knot - DVec3::X * 1e-4), e(knot + DVec3::X * 1e-4));
                let dl = (c - l2) / 1e-4;
                let dr = (r2 - c) / 1e-4;
                assert_close!(dl.to_array(), dr.to_array(), 1e-3, "{b} C1");
            }
        }
    }

    #[test]
    fn ffd_jacobian_matches_finite_differences() {
        let rest = sheared();
        let pz = posed(&rest, 0.2);
        for b in [Basis::Bernstein, Basis::BSpline, Basis::CatmullRom] {
            let o = FfdOptions::DEFAULT.with_basis(b).with_outside(OutsidePolicy::Extend);
            let stu = DVec3::new(0.37, 0.61, 0.29);
            let j = ffd_jacobian(&rest, &pz, &o, stu).unwrap();
            let h = 1e-6;
            for a in 0..3 {
                let mut e = DVec3::ZERO;
                e[a] = h;
                let f = |q: DVec3| ffd_point(&rest, &pz, &o, rest.frame().to_world(q)).unwrap();
                let fd = (f(stu + e) - f(stu - e)) / (2.0 * h);
                assert_close!(j.col(a).to_array(), fd.to_array(), 1e-6, "{b} axis {a}");
            }
        }
    }

    #[test]
    fn ffd_untouched_moves_points_on_faces() {
        let f = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE).unwrap();
        let rest = Lattice::new(f, [2, 2, 2]).unwrap();
        let pz = rest.map_points(|p| p + DVec3::Z);
        let pts = vec![DVec3::new(1.0, 0.3, 0.0), DVec3::new(1.0 + 1e-9, 0.3, 0.0)];
        let out = FfdBinding::with_options(&pts, &rest, FfdOptions::BERNSTEIN)
            .unwrap()
            .deformed(&pz)
            .unwrap();
        assert_close!(out[0].z, 1.0, 1e-15);
        assert_eq!(out[1], pts[1]);
    }

    #[test]
    fn ffd_weights_and_errors() {
        let rest = sheared();
        let pts = cloud(10);
        let b = FfdBinding::new(&pts, &rest).unwrap();
        assert!(matches!(b.clone().with_weights(vec![1.0; 3]), Err(FfdError::BadWeights { .. })));
        let half = b.clone().with_weights(vec![0.5; 10]).unwrap();
        let pz = posed(&rest, 0.3);
        let full = b.deformed(&pz).unwrap();
        let h = half.deformed(&pz).unwrap();
        for i in 0..10 {
            assert_close!(h[i].to_array(), ((full[i] + pts[i]) * 0.5).to_array(), 1e-14);
        }
        let mut nan = pz.clone();
        nan.points_mut()[5] = DVec3::NAN;
        let e = b.deformed(&nan).unwrap_err();
        assert_eq!(e, FfdError::NonFiniteControlPoint { index: rest.ijk(5) });
        let small = Lattice::new(*rest.frame(), [2, 2, 2]).unwrap();
        assert!(matches!(b.deformed(&small), Err(FfdError::ResolutionMismatch { .. })));
        let mut out = vec![DVec3::ZERO; 3];
        assert!(matches!(
            b.apply(&pz, &mut out),
            Err(FfdError::OutputLength { expected: 10, got: 3 })
        ));
        assert!(
            FfdBinding::with_options(
                &pts,
                &rest,
                FfdOptions::DEFAULT.with_outside(OutsidePolicy::Falloff { distance: 0.0 })
            )
            .is_err()
        );
    }

    #[test]
    fn ffd_control_weights_reproduce_apply() {
        let rest = sheared();
        let pts = cloud(50);
        let pz = posed(&rest, 0.2);
        let rp = rest.rest_points();
        for bases in [[Basis::Bernstein; 3], [Basis::BSpline; 3]] {
            let b = FfdBinding::with_options(&pts, &rest, FfdOptions::DEFAULT.with_bases(bases))
                .unwrap();
            let out = b.deformed(&pz).unwrap();
            for v in 0..pts.len() {
                let mut p = pts[v];
                for (i, w) in b.control_weights(v) {
                    p += (pz.points()[i] - rp[i]) * w;
                }
                assert_close!(p.to_array(), out[v].to_array(), 1e-13);
            }
        }
    }
}
