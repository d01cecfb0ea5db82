//! Blender's `SimpleDeform` modifier (twist, bend, taper, stretch), exactly as
//! `MOD_simpledeform.cc` in Blender 4.2 computes it (in `f64`).

use std::fmt;

use geom::{DAffine3, DMat3, DVec3};
use rayon::prelude::*;

use crate::fastmath::{SINCOS_FAST_LIMIT, dispatch, sin_cos_reduced};

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Axis {
    /// x.
    #[default]
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
    /// The axis of an index (`i % 3`).
    pub fn from_index(i: usize) -> Axis {
        [Axis::X, Axis::Y, Axis::Z][i % 3]
    }
    /// Parses `"X"`, `"Y"`, `"Z"` (either case).
    pub fn from_name(s: &str) -> Option<Axis> {
        match s {
            "X" | "x" => Some(Axis::X),
            "Y" | "y" => Some(Axis::Y),
            "Z" | "z" => Some(Axis::Z),
            _ => None,
        }
    }
}

/// The `SimpleDeform` method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimpleDeformMode {
    /// Rotation about the deform axis by an angle proportional to the coordinate.
    Twist,
    /// Bend around an axis perpendicular to the deform axis.
    Bend,
    /// Linear scaling of the cross-section along the deform axis.
    Taper,
    /// Stretch along the deform axis with a non-volume-exact cross-section squash.
    Stretch,
}

/// Errors of [`SimpleDeform`].
#[derive(Clone, Debug, PartialEq)]
pub enum SimpleDeformError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// `"amount"`, `"limits"` or `"origin"`.
        field: &'static str,
    },
    /// [`SimpleDeform::apply_to`]'s output buffer has the wrong length.
    OutputLength {
        /// Input length.
        expected: usize,
        /// Output length.
        got: usize,
    },
}

impl fmt::Display for SimpleDeformError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimpleDeformError::NonFinite { field } => {
                write!(f, "simple_deform {field} is not finite")
            }
            SimpleDeformError::OutputLength { expected, got } => {
                write!(f, "simple_deform output has {got} positions, the input {expected}")
            }
        }
    }
}

impl std::error::Error for SimpleDeformError {}

/// Blender's single-precision epsilon, used by `SimpleDeform`'s rate.
const FLT_EPSILON: f64 = 1.192_092_9e-7;

/// Blender's `SimpleDeform` modifier.
///
/// Semantics (verified against Blender 4.2 by `blender_simpledeform.py`):
/// - Coordinates are taken in the `origin` frame (`origin⁻¹ · p`, an empty's world matrix in
///   Blender) and mapped back afterwards.
/// - The limit axis is the deform axis, except for bend: z when the deform axis is x or y, x
///   when it is z. With `lower, upper` the extent of the input along it,
///   `lim = lower + (upper − lower) · limits` (the lower limit clamped to `[0, min(1, hi)]`)
///   and the rate is `k = amount / max(FLT_EPSILON, lim₁ − lim₀)`: `amount` is the total angle
///   (or factor) across the limited range. Bend does nothing when `|k| < 1e-6`.
/// - Locked axes (not for bend; never the deform axis) are set to 0 during the computation and
///   added back. The limit-axis coordinate is clamped to `[lim₀, lim₁]` and the excess `dcut`
///   is added back, so the geometry continues rigidly (tangentially for bend) beyond the limits.
/// - Twist/taper/stretch remap the deform axis to "z" (`X → (y, z, x)`, `Y → (z, x, y)`):
///   twist `θ = kz`, `(x cosθ − y sinθ, x sinθ + y cosθ, z)`; taper `(x(1+kz), y(1+kz), z)`;
///   stretch `s = kz² − k + 1`, `(sx, sy, z(1+k))`. The coordinate is measured **from the
///   origin, not from the lower limit**.
/// - Bend (deform axis z): `θ = kx`, `x' = −(y − 1/k) sinθ + cosθ·dcut_x`,
///   `y' = y cosθ + (1 − cosθ)/k + sinθ·dcut_x`; the centre of the bend is at `(0, 1/k)`.
///
/// For Barr's bend with an arbitrary centre see [`crate::ChapterBend`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimpleDeform {
    /// The method.
    pub mode: SimpleDeformMode,
    /// Angle in radians (twist, bend) or factor (taper, stretch).
    pub amount: f64,
    /// The deform axis (Blender's default is X).
    pub axis: Axis,
    /// Lower and upper limit as fractions of the extent along the limit axis.
    pub limits: [f64; 2],
    /// Locked axes (x, y, z), ignored for bend and for the deform axis.
    pub lock: [bool; 3],
    /// The origin frame's world matrix (`None`: the object's own frame).
    pub origin: Option<DAffine3>,
}

impl SimpleDeform {
    /// Blender's defaults for a mode: axis X, limits (0, 1), no lock, no origin.
    pub fn new(mode: SimpleDeformMode, amount: f64) -> Self {
        SimpleDeform {
            mode,
            amount,
            axis: Axis::X,
            limits: [0.0, 1.0],
            lock: [false; 3],
            origin: None,
        }
    }
    /// With a deform axis.
    pub fn with_axis(mut self, axis: Axis) -> Self {
        self.axis = axis;
        self
    }
    /// With limits.
    pub fn with_limits(mut self, lo: f64, hi: f64) -> Self {
        self.limits = [lo, hi];
        self
    }
    /// With locked axes.
    pub fn with_lock(mut self, lock: [bool; 3]) -> Self {
        self.lock = lock;
        self
    }
    /// With an origin frame.
    pub fn with_origin(mut self, origin: DAffine3) -> Self {
        self.origin = Some(origin);
        self
    }

    /// Deforms `positions` in place (the limits are measured on these positions, as Blender
    /// measures them on the modifier's input).
    pub fn apply(&self, positions: &mut [DVec3]) -> Result<(), SimpleDeformError> {
        let Some(prm) = self.prepare(positions)? else { return Ok(()) };
        positions.par_chunks_mut(CHUNK).for_each(|chunk| {
            for b in (0..chunk.len()).step_by(BLOCK) {
                let end = (b + BLOCK).min(chunk.len());
                let mut block = [DVec3::ZERO; BLOCK];
                block[..end - b].copy_from_slice(&chunk[b..end]);
                let input = block;
                prm.run(&input[..end - b], &mut chunk[b..end]);
            }
        });
        Ok(())
    }

    /// Writes the deformed `input` into `out` (same length), leaving `input` unchanged: the
    /// same values as [`apply`](SimpleDeform::apply) without the copy.
    pub fn apply_to(&self, input: &[DVec3], out: &mut [DVec3]) -> Result<(), SimpleDeformError> {
        if out.len() != input.len() {
            return Err(SimpleDeformError::OutputLength { expected: input.len(), got: out.len() });
        }
        let Some(prm) = self.prepare(input)? else {
            out.copy_from_slice(input);
            return Ok(());
        };
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
            prm.run(&input[c * CHUNK..c * CHUNK + chunk.len()], chunk);
        });
        Ok(())
    }

    /// Binds to rest positions: their extent along the limit axis is measured once, so each
    /// [`SimpleDeformBinding::apply`] is a single pass over the vertices (the same values as
    /// [`apply_to`](SimpleDeform::apply_to) on the rest positions).
    pub fn bind(&self, rest: &[DVec3]) -> Result<SimpleDeformBinding, SimpleDeformError> {
        self.validate()?;
        let f = self.frames();
        let extent = extent_of(rest, f.row, f.tr);
        Ok(SimpleDeformBinding { deform: *self, rest: rest.to_vec(), extent })
    }

    fn validate(&self) -> Result<(), SimpleDeformError> {
        if !self.amount.is_finite() {
            return Err(SimpleDeformError::NonFinite { field: "amount" });
        }
        if !self.limits.iter().all(|l| l.is_finite()) {
            return Err(SimpleDeformError::NonFinite { field: "limits" });
        }
        if let Some(o) = &self.origin
            && (!o.is_finite() || o.matrix3.determinant() == 0.0)
        {
            return Err(SimpleDeformError::NonFinite { field: "origin" });
        }
        Ok(())
    }

    /// The mapped frame: into and out of the computation's coordinates, and the limit axis.
    fn frames(&self) -> Frames {
        let (to_local, to_world) = match self.origin {
            Some(o) => (o.inverse(), o),
            None => (DAffine3::IDENTITY, DAffine3::IDENTITY),
        };
        let axis = self.axis.index();
        let bend = self.mode == SimpleDeformMode::Bend;
        // Twist/taper/stretch work with the deform axis mapped to "z"; bend in the origin frame.
        let map = if bend { [0, 1, 2] } else { [[1, 2, 0], [2, 0, 1], [0, 1, 2]][axis] };
        // The permutation as a matrix (rows e_map[i]): exact, so composing it is free.
        let e = |i: usize| {
            DVec3::new(
                (map[0] == i) as u8 as f64,
                (map[1] == i) as u8 as f64,
                (map[2] == i) as u8 as f64,
            )
        };
        let perm = DMat3::from_cols(e(0), e(1), e(2));
        let to_m = DAffine3::from_mat3(perm) * to_local;
        let from_m = to_world * DAffine3::from_mat3(perm.transpose());
        // limit axis in mapped coordinates
        let lm = if !bend || axis < 2 { 2 } else { 0 };
        let row = [to_m.matrix3.x_axis[lm], to_m.matrix3.y_axis[lm], to_m.matrix3.z_axis[lm]];
        let tr = to_m.translation[lm];
        Frames { to_m, from_m, map, lm, row, tr }
    }

    /// Validates and computes the per-apply constants (`None`: the identity).
    fn prepare(&self, positions: &[DVec3]) -> Result<Option<Prepared>, SimpleDeformError> {
        self.validate()?;
        if positions.is_empty() {
            return Ok(None);
        }
        let f = self.frames();
        let extent = extent_of(positions, f.row, f.tr);
        Ok(self.prepare_with(f, extent))
    }

    /// The per-apply constants for a measured extent `(lower, upper)` along the limit axis.
    fn prepare_with(&self, f: Frames, (lo, hi): (f64, f64)) -> Option<Prepared> {
        let Frames { to_m, from_m, map, lm, .. } = f;
        let axis = self.axis.index();
        let bend = self.mode == SimpleDeformMode::Bend;
        let l0 = self.limits[0].clamp(0.0, 1.0).min(self.limits[1]);
        let lim = [lo + (hi - lo) * l0, lo + (hi - lo) * self.limits[1]];
        let k = self.amount / FLT_EPSILON.max(lim[1] - lim[0]);
        if bend && k.abs() < 1e-6 {
            return None;
        }
        let mut lock = self.lock;
        if bend {
            lock = [false; 3];
        }
        lock[axis] = false;
        let lock_m = [lock[map[0]], lock[map[1]], lock[map[2]]];
        // θ = k·(clamped coordinate) never leaves the polynomial sin/cos range?
        let fast_trig = (k.abs() * lim[0].abs().max(lim[1].abs())) <= SINCOS_FAST_LIMIT;
        Some(Prepared {
            to_m,
            from_m,
            lock: lock_m,
            lim,
            k,
            mode: self.mode,
            axis,
            limit_is_z: lm == 2,
            fast_trig,
            perm: match (self.origin, bend, axis) {
                (Some(_), _, _) => PERM_AFFINE,
                (None, false, 0) => PERM_X,
                (None, false, 1) => PERM_Y,
                _ => PERM_ID,
            },
        })
    }
}

/// Vertices per parallel task (fixed, so results do not depend on the thread count).
const CHUNK: usize = 8192;
/// Vertices per block of the in-place path.
const BLOCK: usize = 64;

/// A [`SimpleDeform`] bound to rest positions (see [`SimpleDeform::bind`]): the extent of the
/// rest positions along the limit axis is measured once, so an apply is a single pass.
#[derive(Clone, Debug)]
pub struct SimpleDeformBinding {
    deform: SimpleDeform,
    rest: Vec<DVec3>,
    extent: (f64, f64),
}

impl SimpleDeformBinding {
    /// The bound deformer.
    pub fn deform(&self) -> &SimpleDeform {
        &self.deform
    }

    /// The bound rest positions.
    pub fn rest(&self) -> &[DVec3] {
        &self.rest
    }

    /// Changes the angle (radians) or factor for the next applies (an animated amount); the
    /// extent does not depend on it.
    pub fn set_amount(&mut self, amount: f64) -> Result<(), SimpleDeformError> {
        if !amount.is_finite() {
            return Err(SimpleDeformError::NonFinite { field: "amount" });
        }
        self.deform.amount = amount;
        Ok(())
    }

    /// Writes the deformed rest positions into `out` (same length): bit for bit what
    /// [`SimpleDeform::apply_to`] gives on the rest positions, without measuring them again.
    pub fn apply(&self, out: &mut [DVec3]) -> Result<(), SimpleDeformError> {
        let input = &self.rest[..];
        if out.len() != input.len() {
            return Err(SimpleDeformError::OutputLength { expected: input.len(), got: out.len() });
        }
        let prm = if input.is_empty() {
            None
        } else {
            self.deform.prepare_with(self.deform.frames(), self.extent)
        };
        let Some(prm) = prm else {
            out.copy_from_slice(input);
            return Ok(());
        };
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
            prm.run(&input[c * CHUNK..c * CHUNK + chunk.len()], chunk);
        });
        Ok(())
    }
}

/// The computation's frame of a [`SimpleDeform`].
#[derive(Clone, Copy)]
struct Frames {
    to_m: DAffine3,
    from_m: DAffine3,
    map: [usize; 3],
    /// The limit axis in mapped coordinates.
    lm: usize,
    /// Row `lm` of `to_m` and its translation.
    row: [f64; 3],
    tr: f64,
}

/// `(min, max)` of `row · p + t` over `positions`, in parallel chunks (order-independent).
fn extent_of(positions: &[DVec3], row: [f64; 3], tr: f64) -> (f64, f64) {
    positions
        .par_chunks(CHUNK)
        .map(|c| extent(c, row, tr))
        .reduce(|| (f64::INFINITY, f64::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// `(min, max)` of `row · p + t` over `c`, in 8 independent lanes (vectorised).
fn extent(c: &[DVec3], row: [f64; 3], t: f64) -> (f64, f64) {
    dispatch(
        #[inline(always)]
        || {
            let mut lo = [f64::INFINITY; 8];
            let mut hi = [f64::NEG_INFINITY; 8];
            let blocks = c.chunks_exact(8);
            let tail = blocks.remainder();
            for b in blocks {
                for l in 0..8 {
                    let p = b[l];
                    let v = ((row[0] * p.x + row[1] * p.y) + row[2] * p.z) + t;
                    lo[l] = if v < lo[l] { v } else { lo[l] };
                    hi[l] = if v > hi[l] { v } else { hi[l] };
                }
            }
            for p in tail {
                let v = ((row[0] * p.x + row[1] * p.y) + row[2] * p.z) + t;
                lo[0] = lo[0].min(v);
                hi[0] = hi[0].max(v);
            }
            (
                lo.iter().fold(f64::INFINITY, |a, b| a.min(*b)),
                hi.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)),
            )
        },
    )
}

/// The per-apply constants of a [`SimpleDeform`].
struct Prepared {
    to_m: DAffine3,
    from_m: DAffine3,
    lock: [bool; 3],
    lim: [f64; 2],
    k: f64,
    mode: SimpleDeformMode,
    axis: usize,
    limit_is_z: bool,
    fast_trig: bool,
    /// Without an origin the frames are coordinate permutations: [`PERM_ID`], [`PERM_X`] or
    /// [`PERM_Y`] (else [`PERM_AFFINE`]).
    perm: u8,
}

/// `Prepared::perm`: the identity map (bend, or deform axis z).
const PERM_ID: u8 = 0;
/// Deform axis x: `(y, z, x)`.
const PERM_X: u8 = 1;
/// Deform axis y: `(z, x, y)`.
const PERM_Y: u8 = 2;
/// An origin frame: full affine maps.
const PERM_AFFINE: u8 = 3;

/// Into the computation's coordinates, for a [`Prepared::perm`] other than [`PERM_AFFINE`].
#[inline(always)]
fn permute<const PERM: u8>(p: DVec3) -> DVec3 {
    match PERM {
        PERM_X => DVec3::new(p.y, p.z, p.x),
        PERM_Y => DVec3::new(p.z, p.x, p.y),
        _ => p,
    }
}

/// The inverse of [`permute`].
#[inline(always)]
fn unpermute<const PERM: u8>(r: DVec3) -> DVec3 {
    match PERM {
        PERM_X => DVec3::new(r.z, r.x, r.y),
        PERM_Y => DVec3::new(r.y, r.z, r.x),
        _ => r,
    }
}

#[inline(always)]
fn affine(m: &DAffine3, p: DVec3) -> DVec3 {
    // glam's order: ((x_axis·x + y_axis·y) + z_axis·z) + translation
    let (a, t) = (&m.matrix3, m.translation);
    DVec3::new(
        ((a.x_axis.x * p.x + a.y_axis.x * p.y) + a.z_axis.x * p.z) + t.x,
        ((a.x_axis.y * p.x + a.y_axis.y * p.y) + a.z_axis.y * p.z) + t.y,
        ((a.x_axis.z * p.x + a.y_axis.z * p.y) + a.z_axis.z * p.z) + t.z,
    )
}

impl Prepared {
    /// Deforms `input` into `out` (same length), vectorised over vertices.
    fn run(&self, input: &[DVec3], out: &mut [DVec3]) {
        match self.perm {
            PERM_ID => self.run_perm::<PERM_ID>(input, out),
            PERM_X => self.run_perm::<PERM_X>(input, out),
            PERM_Y => self.run_perm::<PERM_Y>(input, out),
            _ => self.run_perm::<PERM_AFFINE>(input, out),
        }
    }

    #[inline(always)]
    fn run_perm<const PERM: u8>(&self, input: &[DVec3], out: &mut [DVec3]) {
        use SimpleDeformMode::*;
        match (self.mode, self.fast_trig) {
            (Twist, true) => dispatch(
                #[inline(always)]
                || self.run_mode::<0, true, PERM>(input, out),
            ),
            (Twist, false) => self.run_mode::<0, false, PERM>(input, out),
            (Taper, _) => dispatch(
                #[inline(always)]
                || self.run_mode::<1, true, PERM>(input, out),
            ),
            (Stretch, _) => dispatch(
                #[inline(always)]
                || self.run_mode::<2, true, PERM>(input, out),
            ),
            (Bend, true) => dispatch(
                #[inline(always)]
                || self.run_mode::<3, true, PERM>(input, out),
            ),
            (Bend, false) => self.run_mode::<3, false, PERM>(input, out),
        }
    }

    #[inline(always)]
    fn run_mode<const MODE: u8, const FAST: bool, const PERM: u8>(
        &self,
        input: &[DVec3],
        out: &mut [DVec3],
    ) {
        let trig = |th: f64| if FAST { sin_cos_reduced(th) } else { th.sin_cos() };
        let [l0, l1] = self.lim;
        let k = self.k;
        let inv_k = 1.0 / k;
        let lock = self.lock;
        for (p, o) in input.iter().zip(out.iter_mut()) {
            // (no origin: the permutation itself, which keeps signed zeros as Blender does)
            let c = if PERM == PERM_AFFINE { affine(&self.to_m, *p) } else { permute::<PERM>(*p) };
            let (mut x, mut y, mut z) = (c.x, c.y, c.z);
            let dx0 = if lock[0] { x } else { 0.0 };
            let dy = if lock[1] { y } else { 0.0 };
            let dz0 = if lock[2] { z } else { 0.0 };
            x = if lock[0] { 0.0 } else { x };
            y = if lock[1] { 0.0 } else { y };
            z = if lock[2] { 0.0 } else { z };
            let (dx, dz) = if self.limit_is_z {
                let cz = z.max(l0).min(l1);
                let d = z - cz;
                z = cz;
                (dx0, d)
            } else {
                let cx = x.max(l0).min(l1);
                let d = x - cx;
                x = cx;
                (d, dz0)
            };
            let r = match MODE {
                0 => {
                    let (s, c) = trig(z * k);
                    DVec3::new((x * c - y * s) + dx, (x * s + y * c) + dy, z + dz)
                }
                1 => {
                    let s = z * k;
                    DVec3::new((x + x * s) + dx, (y + y * s) + dy, z + dz)
                }
                2 => {
                    let s = z * z * k - k + 1.0;
                    DVec3::new(x * s + dx, y * s + dy, z * (1.0 + k) + dz)
                }
                _ => {
                    let th = if self.axis < 2 { z } else { x } * k;
                    let (s, c) = trig(th);
                    match self.axis {
                        0 => DVec3::new(
                            x + dx,
                            (y * c + (1.0 - c) * inv_k) + s * dz,
                            -(y - inv_k) * s + c * dz,
                        ),
                        1 => DVec3::new(
                            (x * c + (1.0 - c) * inv_k) + s * dz,
                            y + dy,
                            -(x - inv_k) * s + c * dz,
                        ),
                        _ => DVec3::new(
                            -(y - inv_k) * s + c * dx,
                            (y * c + (1.0 - c) * inv_k) + s * dx,
                            z + dz,
                        ),
                    }
                }
            };
            *o = if PERM == PERM_AFFINE { affine(&self.from_m, r) } else { unpermute::<PERM>(r) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn column() -> Vec<DVec3> {
        (0..200)
            .map(|i| {
                let a = i as f64 * 0.7;
                DVec3::new(0.3 * a.cos(), 0.3 * a.sin(), i as f64 / 199.0 * 2.0 - 1.0)
            })
            .collect()
    }

    #[test]
    fn twist_of_zero_is_identity() {
        for mode in [
            SimpleDeformMode::Twist,
            SimpleDeformMode::Bend,
            SimpleDeformMode::Taper,
            SimpleDeformMode::Stretch,
        ] {
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                let mut p = column();
                SimpleDeform::new(mode, 0.0)
                    .with_axis(axis)
                    .with_limits(0.2, 0.7)
                    .apply(&mut p)
                    .unwrap();
                for (a, b) in p.iter().zip(column()) {
                    assert_close!(a.to_array(), b.to_array(), 1e-15);
                }
            }
        }
    }

    #[test]
    fn twist_rotates_by_k_times_z() {
        let mut p = column();
        SimpleDeform::new(SimpleDeformMode::Twist, 1.0).with_axis(Axis::Z).apply(&mut p).unwrap();
        // k = 1 rad over the extent 2, so θ = z/2
        for (a, b) in p.iter().zip(column()) {
            let th = b.z * 0.5;
            let e =
                DVec3::new(b.x * th.cos() - b.y * th.sin(), b.x * th.sin() + b.y * th.cos(), b.z);
            assert_close!(a.to_array(), e.to_array(), 1e-14);
        }
    }

    #[test]
    fn bend_full_turn_keeps_length() {
        // A straight segment along x bent by 2π around z closes into a circle of radius L/2π.
        let mut p: Vec<DVec3> = (0..=100).map(|i| DVec3::new(i as f64 / 100.0, 0.0, 0.0)).collect();
        SimpleDeform::new(SimpleDeformMode::Bend, std::f64::consts::TAU)
            .with_axis(Axis::Z)
            .apply(&mut p)
            .unwrap();
        let r = 1.0 / std::f64::consts::TAU;
        for q in &p {
            assert_close!((*q - DVec3::new(0.0, r, 0.0)).length(), r, 1e-12);
        }
        assert_close!(p[0].to_array(), p[100].to_array(), 1e-12);
    }

    #[test]
    fn binding_matches_apply_to_bit_for_bit() {
        // The cached extent gives exactly the numbers of measuring the input each time.
        let rest: Vec<DVec3> = (0..1000)
            .map(|i| {
                let a = i as f64 * 0.37;
                DVec3::new(0.4 * a.cos() + 0.1, 0.3 * a.sin() - 0.2, (i as f64 * 0.61).sin())
            })
            .collect();
        let origin = DAffine3::from_rotation_translation(
            geom::DQuat::from_euler(geom::EulerRot::XYZ, 0.3, -0.2, 0.5),
            DVec3::new(0.1, -0.3, 0.2),
        );
        for mode in [
            SimpleDeformMode::Twist,
            SimpleDeformMode::Bend,
            SimpleDeformMode::Taper,
            SimpleDeformMode::Stretch,
        ] {
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                for d in [
                    SimpleDeform::new(mode, 0.8).with_axis(axis),
                    SimpleDeform::new(mode, -1.3)
                        .with_axis(axis)
                        .with_limits(0.2, 0.7)
                        .with_lock([true, false, true])
                        .with_origin(origin),
                ] {
                    let mut b = d.bind(&rest).unwrap();
                    let (mut e, mut o) =
                        (vec![DVec3::ZERO; rest.len()], vec![DVec3::ZERO; rest.len()]);
                    d.apply_to(&rest, &mut e).unwrap();
                    b.apply(&mut o).unwrap();
                    for (a, x) in o.iter().zip(&e) {
                        assert_eq!(a.to_array().map(f64::to_bits), x.to_array().map(f64::to_bits));
                    }
                    b.set_amount(0.25).unwrap();
                    let mut d2 = d;
                    d2.amount = 0.25;
                    d2.apply_to(&rest, &mut e).unwrap();
                    b.apply(&mut o).unwrap();
                    assert_eq!(o, e, "{mode:?} {axis:?} after set_amount");
                }
            }
        }
        let mut b = SimpleDeform::new(SimpleDeformMode::Taper, 0.5).bind(&rest).unwrap();
        assert!(matches!(
            b.apply(&mut [DVec3::ZERO; 3]),
            Err(SimpleDeformError::OutputLength { expected: 1000, got: 3 })
        ));
        assert_eq!(
            b.set_amount(f64::INFINITY),
            Err(SimpleDeformError::NonFinite { field: "amount" })
        );
        assert!(SimpleDeform::new(SimpleDeformMode::Twist, f64::NAN).bind(&rest).is_err());
        let empty = SimpleDeform::new(SimpleDeformMode::Twist, 1.0).bind(&[]).unwrap();
        empty.apply(&mut []).unwrap();
    }

    #[test]
    fn non_finite_amount_is_an_error() {
        let mut p = column();
        let e = SimpleDeform::new(SimpleDeformMode::Twist, f64::NAN).apply(&mut p).unwrap_err();
        assert_eq!(e.to_string(), "simple_deform amount is not finite");
    }
}
