//! Blender's `SimpleDeform` modifier (twist, bend, taper, stretch), exactly as
//! `MOD_simpledeform.cc` in Blender 4.2 computes it (in `f64`).

use std::fmt;

use geom::{DAffine3, DMat3, DVec3};
use rayon::prelude::*;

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
}

impl fmt::Display for SimpleDeformError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimpleDeformError::NonFinite { field } => {
                write!(f, "simple_deform {field} is not finite")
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
        if positions.is_empty() {
            return Ok(());
        }
        let (to_local, to_world) = match self.origin {
            Some(o) => (o.inverse(), o),
            None => (DAffine3::IDENTITY, DAffine3::IDENTITY),
        };
        let axis = self.axis.index();
        let bend = self.mode == SimpleDeformMode::Bend;
        // Twist/taper/stretch work with the deform axis mapped to "z"; bend in the origin frame.
        let map = if bend { [0, 1, 2] } else { [[1, 2, 0], [2, 0, 1], [0, 1, 2]][axis] };
        // The permutation as a matrix (rows e_map[i]): exact, so composing it is free.
        let perm = DMat3::from_cols(
            DVec3::new(
                (map[0] == 0) as u8 as f64,
                (map[1] == 0) as u8 as f64,
                (map[2] == 0) as u8 as f64,
            ),
            DVec3::new(
                (map[0] == 1) as u8 as f64,
                (map[1] == 1) as u8 as f64,
                (map[2] == 1) as u8 as f64,
            ),
            DVec3::new(
                (map[0] == 2) as u8 as f64,
                (map[1] == 2) as u8 as f64,
                (map[2] == 2) as u8 as f64,
            ),
        );
        let to_m = DAffine3::from_mat3(perm) * to_local;
        let from_m = to_world * DAffine3::from_mat3(perm.transpose());
        // limit axis in mapped coordinates
        let lm = if !bend || axis < 2 { 2 } else { 0 };
        let (lo, hi) = positions
            .par_iter()
            .map(|p| {
                let c = to_m.transform_point3(*p)[lm];
                (c, c)
            })
            .reduce(|| (f64::INFINITY, f64::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        let l0 = self.limits[0].clamp(0.0, 1.0).min(self.limits[1]);
        let lim = [lo + (hi - lo) * l0, lo + (hi - lo) * self.limits[1]];
        let k = self.amount / FLT_EPSILON.max(lim[1] - lim[0]);
        if bend && k.abs() < 1e-6 {
            return Ok(());
        }
        let mut lock = self.lock;
        if bend {
            lock = [false; 3];
        }
        lock[axis] = false;
        let lock_m = [lock[map[0]], lock[map[1]], lock[map[2]]];
        let mode = self.mode;
        positions.par_chunks_mut(4096).for_each(|chunk| {
            for p in chunk {
                let c = to_m.transform_point3(*p);
                let (mut x, mut y, mut z) = (c.x, c.y, c.z);
                let mut d = DVec3::ZERO;
                if lock_m[0] {
                    d.x = x;
                    x = 0.0;
                }
                if lock_m[1] {
                    d.y = y;
                    y = 0.0;
                }
                if lock_m[2] {
                    d.z = z;
                    z = 0.0;
                }
                if lm == 2 {
                    let cz = z.clamp(lim[0], lim[1]);
                    d.z = z - cz;
                    z = cz;
                } else {
                    let cx = x.clamp(lim[0], lim[1]);
                    d.x = x - cx;
                    x = cx;
                }
                let r = match mode {
                    SimpleDeformMode::Twist => {
                        let (s, c) = (z * k).sin_cos();
                        DVec3::new(x * c - y * s, x * s + y * c, z) + d
                    }
                    SimpleDeformMode::Taper => {
                        let s = z * k;
                        DVec3::new(x + x * s, y + y * s, z) + d
                    }
                    SimpleDeformMode::Stretch => {
                        let s = z * z * k - k + 1.0;
                        DVec3::new(x * s, y * s, z * (1.0 + k)) + d
                    }
                    SimpleDeformMode::Bend => {
                        let th = if axis < 2 { z } else { x } * k;
                        let (s, c) = th.sin_cos();
                        match axis {
                            0 => DVec3::new(
                                x + d.x,
                                y * c + (1.0 - c) / k + s * d.z,
                                -(y - 1.0 / k) * s + c * d.z,
                            ),
                            1 => DVec3::new(
                                x * c + (1.0 - c) / k + s * d.z,
                                y + d.y,
                                -(x - 1.0 / k) * s + c * d.z,
                            ),
                            _ => DVec3::new(
                                -(y - 1.0 / k) * s + c * d.x,
                                y * c + (1.0 - c) / k + s * d.x,
                                z + d.z,
                            ),
                        }
                    }
                };
                *p = from_m.transform_point3(r);
            }
        });
        Ok(())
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
    fn non_finite_amount_is_an_error() {
        let mut p = column();
        let e = SimpleDeform::new(SimpleDeformMode::Twist, f64::NAN).apply(&mut p).unwrap_err();
        assert_eq!(e.to_string(), "simple_deform amount is not finite");
    }
}
