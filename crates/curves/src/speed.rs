//! Speed control and path following: a distance–time curve (an ordinary [`Channel`], or any
//! [`TimeCurve`]) drives a point along a [`Path3`] at the requested distance, and an
//! orientation rule turns the path's geometry into a moving frame.
//!
//! ```text
//! s(t)          distance travelled at time t (frames) — the ease curve
//! u(s)          inverse arc length (ArcLengthTable::param_at)
//! position(t) = P(u(s(t))),   speed = ds/dt
//! ```
//!
//! # Orientation
//! Every frame is right-handed and orthonormal: `tangent` T (direction of travel), `up` U and
//! `right` R = T × U. The [`PathFrame::rotation`] maps the local axes like a glTF camera or a
//! Y-up object looking down −Z: local −Z → T, +Y → U, +X → R.
//! - [`Orientation::Tangent`]: U is the given world up, made perpendicular to T
//!   (Gram–Schmidt). Where T is (nearly) parallel to up, the world axis least aligned with T is
//!   used instead.
//! - [`Orientation::Frenet`]: U is the principal normal N (towards the centre of curvature)
//!   and R the binormal B = T × N, from `P′` and `P″`:
//!   `T = P′/|P′|`, `B = (P′ × P″)/|P′ × P″|`, `N = B × T`. Undefined where the curvature
//!   vanishes (straight pieces, inflections), where it falls back to the `Tangent` rule with
//!   +Y up; it flips across inflection points, as the Frenet frame does.
//! - [`Orientation::Banked`]: the `Tangent` frame rolled about T by the bank angle
//!   `φ = clamp(atan(gain · κ_up), ±max_roll)`, where `κ_up = (T × dT/ds)·up` is the signed
//!   curvature of the turn about the up axis (positive for a left turn seen from above). The
//!   frame leans into the turn: U tilts toward the centre of curvature. With
//!   `gain = v²/g` this is the bank angle of a coordinated turn at speed `v`;
//!   [`Orientation::CoordinatedTurn`] takes `v` from the distance–time curve at each time.
//! - [`Orientation::ParallelTransport`]: the rotation-minimizing frame, by the double
//!   reflection method (Wang, Jüttler, Zheng, Liu 2008) on a table of
//!   [`PARALLEL_TRANSPORT_STEPS_PER_SEGMENT`] steps per segment, starting from the `Tangent`
//!   frame at the start of the path. No flips and no twist about T beyond what the path's
//!   torsion forces.
//!
//! Parent §4.1 points to the interpolation appendix for motion along a path; the arc-length,
//! ease and frame constructions follow Parent ch. 3.2 ("Controlling the motion of a point
//! along a curve", "Path following").

use crate::arclen::{ArcLengthError, ArcLengthTable};
use crate::channel::Channel;
use crate::space_curve::Path3;
use geom::{DMat3, DQuat, DVec3};
use std::fmt;

/// A scalar function of time (frames): the distance–time curve of a path follower.
///
/// Implemented for [`Channel`] (an ease curve keyed like any avar) and for closures
/// `Fn(f64) -> f64`.
pub trait TimeCurve {
    /// The value at time `t`.
    fn value(&self, t: f64) -> f64;
    /// The time derivative at `t`; the default is a central difference with step 1e-4 frames.
    fn deriv(&self, t: f64) -> f64 {
        let h = 1e-4;
        (self.value(t + h) - self.value(t - h)) / (2.0 * h)
    }
}

impl TimeCurve for Channel {
    fn value(&self, t: f64) -> f64 {
        self.eval(t)
    }
    fn deriv(&self, t: f64) -> f64 {
        self.eval_deriv(t)
    }
}

impl<F: Fn(f64) -> f64> TimeCurve for F {
    fn value(&self, t: f64) -> f64 {
        self(t)
    }
}

/// How the value of a [`TimeCurve`] is read as a distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DistanceUnit {
    /// The curve gives the distance in the path's length units.
    #[default]
    Length,
    /// The curve gives the fraction of the path's total length (0 = start, 1 = end).
    Fraction,
}

/// Steps per path segment of the rotation-minimizing frame table.
pub const PARALLEL_TRANSPORT_STEPS_PER_SEGMENT: usize = 64;

/// Orientation rule of a [`PathFollower`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Tangent forward, the world `up` made perpendicular.
    Tangent {
        /// World up direction (need not be unit).
        up: DVec3,
    },
    /// Frenet frame: up = principal normal, right = binormal.
    Frenet,
    /// Tangent frame rolled into the turn by `atan(gain·κ_up)`, limited to `±max_roll`
    /// (radians).
    Banked {
        /// World up direction.
        up: DVec3,
        /// Bank gain (length units); `v²/g` for a coordinated turn.
        gain: f64,
        /// Largest roll (radians, ≥ 0).
        max_roll: f64,
    },
    /// [`Banked`](Self::Banked) with the gain of a coordinated turn at the follower's speed:
    /// `φ = atan(v²·κ_up/g)`, `v = ds/dt` from the distance–time curve.
    CoordinatedTurn {
        /// World up direction.
        up: DVec3,
        /// Gravitational acceleration `g` in length units per frame² (9.81 m/s² at 24 fps is
        /// 9.81/576 m per frame²), > 0.
        gravity: f64,
        /// Largest roll (radians, ≥ 0).
        max_roll: f64,
    },
    /// Rotation-minimizing (parallel-transport) frame starting from the tangent frame with
    /// this world `up`.
    ParallelTransport {
        /// World up direction at the start of the path.
        up: DVec3,
    },
}

/// Invalid path-following setup.
#[derive(Debug, Clone, PartialEq)]
pub enum PathFollowError {
    /// The arc-length table could not be built.
    ArcLength(ArcLengthError),
    /// The up vector is zero or not finite.
    BadUp,
    /// `gain`, `gravity` or `max_roll` of [`Orientation::Banked`] or
    /// [`Orientation::CoordinatedTurn`] is NaN or infinite, `max_roll` < 0 or `gravity` ≤ 0.
    BadBanking,
}

impl fmt::Display for PathFollowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ArcLength(e) => write!(f, "path: {e}"),
            Self::BadUp => write!(f, "up vector must be finite and non-zero"),
            Self::BadBanking => write!(
                f,
                "banking gain must be finite, gravity finite and > 0, max_roll finite and ≥ 0"
            ),
        }
    }
}

impl std::error::Error for PathFollowError {}

impl From<ArcLengthError> for PathFollowError {
    fn from(e: ArcLengthError) -> Self {
        Self::ArcLength(e)
    }
}

/// A moving frame on a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathFrame {
    /// Position.
    pub position: DVec3,
    /// Unit direction of travel T.
    pub tangent: DVec3,
    /// Unit up U (⊥ T).
    pub up: DVec3,
    /// Unit right R = T × U.
    pub right: DVec3,
    /// Rotation taking local −Z to T, +Y to U, +X to R.
    pub rotation: DQuat,
    /// Curvature κ at this point (1/length units).
    pub curvature: f64,
}

impl PathFrame {
    fn from_axes(position: DVec3, tangent: DVec3, up: DVec3, curvature: f64) -> Self {
        let right = tangent.cross(up);
        let rotation = DQuat::from_mat3(&DMat3::from_cols(right, up, -tangent)).normalize();
        Self { position, tangent, up, right, rotation, curvature }
    }
}

/// A deterministic unit vector perpendicular to unit `t`, close to `up` (unit).
fn perpendicular_up(t: DVec3, up: DVec3) -> DVec3 {
    let u = up - t * up.dot(t);
    if u.length_squared() > 1e-12 {
        return u.normalize();
    }
    // up ∥ t: the world axis least aligned with t.
    let a = t.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    (axis - t * axis.dot(t)).normalize()
}

/// Unit tangent at `u`; where the speed vanishes, the direction of `P″` (the limit of the
/// tangent at a cusp) or of the chord over a small step.
fn unit_tangent(path: &Path3, u: f64) -> DVec3 {
    let d = path.deriv(u);
    if d.length_squared() > 1e-24 {
        return d.normalize();
    }
    let d2 = path.deriv2(u);
    if d2.length_squared() > 1e-24 {
        return d2.normalize();
    }
    let n = path.segment_count() as f64;
    let (a, b) = ((u - 1e-6).max(0.0), (u + 1e-6).min(n));
    (path.eval(b) - path.eval(a)).normalize_or(DVec3::NEG_Z)
}

/// The Frenet frame (T, N, B) at path parameter `u`, or `None` where the speed or the
/// curvature vanishes (there N is undefined).
///
/// ```text
/// T = P′/|P′|,   B = (P′ × P″)/|P′ × P″|,   N = B × T,   κ = |P′ × P″| / |P′|³
/// ```
pub fn frenet_frame(path: &Path3, u: f64) -> Option<(DVec3, DVec3, DVec3)> {
    let (d1, d2) = (path.deriv(u), path.deriv2(u));
    let s = d1.length();
    let c = d1.cross(d2);
    if s < 1e-12 || c.length() <= 1e-12 * s * s * s.max(1.0) {
        return None;
    }
    let t = d1 / s;
    let b = c.normalize();
    Some((t, b.cross(t), b))
}

/// Moves a point along a path by a distance–time curve and orients it.
///
/// ```
/// use inbetween_curves::{
///     CatmullRomKind, DEFAULT_ACCURACY, DistanceUnit, Orientation, Path3, PathFollower,
/// };
/// use geom::DVec3;
/// let pts = [DVec3::ZERO, DVec3::new(10.0, 0.0, 0.0), DVec3::new(10.0, 0.0, -10.0)];
/// let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false)?;
/// // Constant speed: the whole path from frame 0 to frame 48.
/// let follow = PathFollower::new(&path, DEFAULT_ACCURACY, |t: f64| t / 48.0,
///     DistanceUnit::Fraction, Orientation::Tangent { up: DVec3::Y })?;
/// let f = follow.eval(48.0);
/// assert!((f.position - pts[2]).length() < 1e-9);
/// assert!(f.up.dot(DVec3::Y) > 0.99);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct PathFollower<C> {
    table: ArcLengthTable,
    distance: C,
    unit: DistanceUnit,
    orientation: Orientation,
    /// Parallel transport: (parameter, up vector) samples.
    transport: Vec<(f64, DVec3, DVec3)>,
}

impl<C: TimeCurve> PathFollower<C> {
    /// A follower of `path` (arc length to `accuracy`, see [`ArcLengthTable`]), at the
    /// distance given by `distance` (read per `unit`), oriented by `orientation`.
    pub fn new(
        path: &Path3,
        accuracy: f64,
        distance: C,
        unit: DistanceUnit,
        orientation: Orientation,
    ) -> Result<Self, PathFollowError> {
        let up_ok = |up: DVec3| up.is_finite() && up.length_squared() > 0.0;
        match orientation {
            Orientation::Tangent { up } | Orientation::ParallelTransport { up } if !up_ok(up) => {
                return Err(PathFollowError::BadUp);
            }
            Orientation::Banked { up, gain, max_roll } => {
                if !up_ok(up) {
                    return Err(PathFollowError::BadUp);
                }
                if !gain.is_finite() || !max_roll.is_finite() || max_roll < 0.0 {
                    return Err(PathFollowError::BadBanking);
                }
            }
            Orientation::CoordinatedTurn { up, gravity, max_roll } => {
                if !up_ok(up) {
                    return Err(PathFollowError::BadUp);
                }
                let gravity_ok = gravity > 0.0 && gravity.is_finite();
                if !gravity_ok || !max_roll.is_finite() || max_roll < 0.0 {
                    return Err(PathFollowError::BadBanking);
                }
            }
            _ => {}
        }
        let table = ArcLengthTable::new(path, accuracy)?;
        let mut follower = Self { table, distance, unit, orientation, transport: Vec::new() };
        if let Orientation::ParallelTransport { up } = orientation {
            follower.transport = follower.transport_table(up.normalize());
        }
        Ok(follower)
    }

    /// Rotation-minimizing frames (double reflection) at uniform parameter steps.
    fn transport_table(&self, up: DVec3) -> Vec<(f64, DVec3, DVec3)> {
        let path = self.table.path();
        let steps = path.segment_count() * PARALLEL_TRANSPORT_STEPS_PER_SEGMENT;
        let t0 = unit_tangent(path, 0.0);
        let mut r = perpendicular_up(t0, up);
        let mut out = vec![(0.0, t0, r)];
        let (mut x, mut t) = (path.eval(0.0), t0);
        for k in 1..=steps {
            let u = k as f64 / PARALLEL_TRANSPORT_STEPS_PER_SEGMENT as f64;
            let (x1, t1) = (path.eval(u), unit_tangent(path, u));
            r = double_reflection(x, t, r, x1, t1);
            out.push((u, t1, r));
            (x, t) = (x1, t1);
        }
        out
    }

    /// The arc-length table.
    pub fn table(&self) -> &ArcLengthTable {
        &self.table
    }

    /// The distance–time curve.
    pub fn distance_curve(&self) -> &C {
        &self.distance
    }

    /// Distance along the path at time `t` (clamped to `[0, length]`).
    pub fn distance_at(&self, t: f64) -> f64 {
        let v = self.distance.value(t);
        let s = match self.unit {
            DistanceUnit::Length => v,
            DistanceUnit::Fraction => v * self.table.length(),
        };
        s.clamp(0.0, self.table.length())
    }

    /// Speed `ds/dt` (length units per frame) of the distance curve at `t`.
    pub fn speed_at(&self, t: f64) -> f64 {
        let d = self.distance.deriv(t);
        match self.unit {
            DistanceUnit::Length => d,
            DistanceUnit::Fraction => d * self.table.length(),
        }
    }

    /// The frame at time `t`.
    pub fn eval(&self, t: f64) -> PathFrame {
        self.frame(self.distance_at(t), self.speed_at(t))
    }

    /// The frame at distance `s` along the path. Without a time there is no speed, so an
    /// [`Orientation::CoordinatedTurn`] frame is level here (use [`eval`](Self::eval)).
    pub fn frame_at_distance(&self, s: f64) -> PathFrame {
        self.frame(s, 0.0)
    }

    fn frame(&self, s: f64, speed: f64) -> PathFrame {
        let path = self.table.path();
        let u = self.table.param_at(s);
        let position = path.eval(u);
        let tangent = unit_tangent(path, u);
        let curvature = path.curvature(u);
        match self.orientation {
            Orientation::Tangent { up } => PathFrame::from_axes(
                position,
                tangent,
                perpendicular_up(tangent, up.normalize()),
                curvature,
            ),
            Orientation::Frenet => match frenet_frame(path, u) {
                Some((t, n, _)) => PathFrame::from_axes(position, t, n, curvature),
                None => PathFrame::from_axes(
                    position,
                    tangent,
                    perpendicular_up(tangent, DVec3::Y),
                    curvature,
                ),
            },
            Orientation::Banked { up, .. } | Orientation::CoordinatedTurn { up, .. } => {
                let (gain, max_roll) = match self.orientation {
                    Orientation::Banked { gain, max_roll, .. } => (gain, max_roll),
                    Orientation::CoordinatedTurn { gravity, max_roll, .. } => {
                        (speed * speed / gravity, max_roll)
                    }
                    _ => (0.0, 0.0),
                };
                let up = up.normalize();
                let base = perpendicular_up(tangent, up);
                // κ_up = (T × dT/ds)·up = ((P′ × P″)·up)/|P′|³
                let (d1, d2) = (path.deriv(u), path.deriv2(u));
                let sp = d1.length();
                let k_up = if sp > 0.0 { d1.cross(d2).dot(up) / (sp * sp * sp) } else { 0.0 };
                let roll = (gain * k_up).atan().clamp(-max_roll, max_roll);
                // Rotating about T by −roll turns U toward −R, the inside of a left turn
                // (κ_up > 0), i.e. toward the centre of curvature.
                let q = DQuat::from_axis_angle(tangent, -roll);
                PathFrame::from_axes(position, tangent, (q * base).normalize(), curvature)
            }
            Orientation::ParallelTransport { .. } => {
                let per = PARALLEL_TRANSPORT_STEPS_PER_SEGMENT as f64;
                let k = ((u * per).floor() as usize).min(self.transport.len() - 2);
                let (u0, t0, r0) = self.transport[k];
                let r = double_reflection(path.eval(u0), t0, r0, position, tangent);
                PathFrame::from_axes(position, tangent, perpendicular_up(tangent, r), curvature)
            }
        }
    }
}

/// One step of the double reflection method (Wang et al. 2008, Algorithm 1): transports the
/// reference vector `r0` at point `x0` with unit tangent `t0` to `x1` with unit tangent `t1`.
fn double_reflection(x0: DVec3, t0: DVec3, r0: DVec3, x1: DVec3, t1: DVec3) -> DVec3 {
    let v1 = x1 - x0;
    let c1 = v1.dot(v1);
    if c1 < 1e-300 {
        return perpendicular_up(t1, r0);
    }
    let rl = r0 - v1 * (2.0 / c1 * v1.dot(r0));
    let tl = t0 - v1 * (2.0 / c1 * v1.dot(t0));
    let v2 = t1 - tl;
    let c2 = v2.dot(v2);
    let r1 = if c2 < 1e-300 { rl } else { rl - v2 * (2.0 / c2 * v2.dot(rl)) };
    perpendicular_up(t1, r1.normalize_or(r0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arclen::DEFAULT_ACCURACY;
    use crate::channel::ChannelOptions;
    use crate::kernels::CatmullRomKind;
    use crate::key::Key;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_4, TAU};
    use test_support::assert_close;

    fn helix_points() -> Vec<DVec3> {
        (0..25)
            .map(|i| {
                let a = f64::from(i) * 0.5;
                DVec3::new(3.0 * a.cos(), 0.4 * a, -3.0 * a.sin())
            })
            .collect()
    }

    fn circle(radius: f64, n: usize) -> Path3 {
        // Counter-clockwise seen from +Y (above): x = r cos a, z = −r sin a.
        let p: Vec<DVec3> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * TAU;
                DVec3::new(radius * a.cos(), 0.0, -radius * a.sin())
            })
            .collect();
        Path3::catmull_rom(&p, CatmullRomKind::Centripetal, true).unwrap()
    }

    fn assert_orthonormal(f: &PathFrame) {
        assert_close!(f.tangent.length(), 1.0, 1e-12);
        assert_close!(f.up.length(), 1.0, 1e-12);
        assert_close!(f.right.length(), 1.0, 1e-12);
        assert_close!(f.tangent.dot(f.up), 0.0, 1e-12);
        assert_close!(f.tangent.dot(f.right), 0.0, 1e-12);
        assert_close!(f.up.dot(f.right), 0.0, 1e-12);
        assert_close!(f.tangent.cross(f.up).dot(f.right), 1.0, 1e-12);
        // The rotation maps the local axes onto the frame.
        assert_close!((f.rotation * DVec3::NEG_Z).to_array(), f.tangent.to_array(), 1e-12);
        assert_close!((f.rotation * DVec3::Y).to_array(), f.up.to_array(), 1e-12);
        assert_close!((f.rotation * DVec3::X).to_array(), f.right.to_array(), 1e-12);
    }

    #[test]
    fn frenet_frames_are_orthonormal_and_match_the_helix() {
        let path = Path3::catmull_rom(&helix_points(), CatmullRomKind::Centripetal, false).unwrap();
        // Interior segments only: the reflected phantom end points bend the end segments.
        for k in 0..200 {
            let u = 1.0 + f64::from(k) * 0.11;
            let (t, n, b) = frenet_frame(&path, u).unwrap();
            for (x, y) in [(t, n), (t, b), (n, b)] {
                assert_close!(x.dot(y), 0.0, 1e-12);
            }
            for x in [t, n, b] {
                assert_close!(x.length(), 1.0, 1e-12);
            }
            assert_close!(t.cross(n).dot(b), 1.0, 1e-12);
            // A helix about Y: the principal normal points at the axis (horizontal, inward).
            let p = path.eval(u);
            let inward = DVec3::new(-p.x, 0.0, -p.z).normalize();
            assert!(n.dot(inward) > 0.95, "u {u}: {n} vs {inward}");
        }
        // Straight path: no Frenet frame.
        let line = Path3::bezier(&[DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::X * 3.0]).unwrap();
        assert!(frenet_frame(&line, 0.5).is_none());
    }

    #[test]
    fn every_orientation_gives_orthonormal_frames() {
        let path = Path3::catmull_rom(&helix_points(), CatmullRomKind::Chordal, false).unwrap();
        let modes = [
            Orientation::Tangent { up: DVec3::Y },
            Orientation::Frenet,
            Orientation::Banked { up: DVec3::Y, gain: 5.0, max_roll: 1.0 },
            Orientation::ParallelTransport { up: DVec3::Y },
        ];
        for mode in modes {
            let f = PathFollower::new(
                &path,
                DEFAULT_ACCURACY,
                |t: f64| t / 100.0,
                DistanceUnit::Fraction,
                mode,
            )
            .unwrap();
            for k in 0..=100 {
                let fr = f.eval(f64::from(k));
                assert_orthonormal(&fr);
                assert!(
                    fr.tangent.dot(path.deriv(f.table().param_at(f.distance_at(f64::from(k)))))
                        > 0.0
                );
            }
        }
    }

    #[test]
    fn tangent_mode_handles_vertical_travel() {
        let path = Path3::bezier(&[DVec3::ZERO, DVec3::Y, DVec3::Y * 2.0, DVec3::Y * 3.0]).unwrap();
        let f = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::Tangent { up: DVec3::Y },
        )
        .unwrap();
        let fr = f.eval(1.0);
        assert_orthonormal(&fr);
        assert_close!(fr.tangent.to_array(), [0.0, 1.0, 0.0], 1e-12);
        assert_close!(fr.position.to_array(), [0.0, 1.0, 0.0], 1e-9);
    }

    #[test]
    fn banking_leans_into_the_turn_by_the_closed_form_angle() {
        // Left turn (counter-clockwise from above) on a circle of radius 4: κ_up = 1/4.
        let path = circle(4.0, 96);
        let gain = 2.0;
        let f = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::Banked { up: DVec3::Y, gain, max_roll: 1.2 },
        )
        .unwrap();
        for k in 0..20 {
            let fr = f.eval(f64::from(k) * 1.1);
            assert_orthonormal(&fr);
            let roll = fr.up.dot(DVec3::Y).clamp(-1.0, 1.0).acos();
            assert_close!(roll, (gain * 0.25f64).atan(), 2e-3); // κ of the spline ≈ 1/4
            // Leans toward the centre (the origin).
            let inward = DVec3::new(-fr.position.x, 0.0, -fr.position.z).normalize();
            assert!(fr.up.dot(inward) > 0.0);
        }
        // The limit applies.
        let g = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::Banked { up: DVec3::Y, gain: 100.0, max_roll: FRAC_PI_4 },
        )
        .unwrap();
        let fr = g.eval(3.0);
        assert_close!(fr.up.dot(DVec3::Y).acos(), FRAC_PI_4, 1e-12);
    }

    #[test]
    fn coordinated_turn_uses_the_speed() {
        // v = 0.5 per frame on a left circle of radius 4, g = 0.1: tan φ = v²/(g r) = 0.625.
        let path = circle(4.0, 96);
        let f = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| 0.5 * t,
            DistanceUnit::Length,
            Orientation::CoordinatedTurn { up: DVec3::Y, gravity: 0.1, max_roll: 1.5 },
        )
        .unwrap();
        for k in 1..20 {
            let fr = f.eval(f64::from(k) * 2.0);
            assert_orthonormal(&fr);
            assert_close!(fr.up.dot(DVec3::Y).acos(), 0.625f64.atan(), 2e-3);
        }
        // No speed, no bank.
        assert_close!(f.frame_at_distance(3.0).up.dot(DVec3::Y), 1.0, 1e-12);
        let bad = PathFollower::new(
            &path,
            1e-9,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::CoordinatedTurn { up: DVec3::Y, gravity: 0.0, max_roll: 1.0 },
        );
        assert!(matches!(bad, Err(PathFollowError::BadBanking)));
    }

    #[test]
    fn parallel_transport_has_no_twist_on_a_planar_curve() {
        // On a planar curve the rotation-minimizing frame keeps the plane's normal as up.
        let path = circle(3.0, 48);
        let f = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::ParallelTransport { up: DVec3::Y },
        )
        .unwrap();
        for k in 0..40 {
            let fr = f.eval(f64::from(k) * 0.45);
            assert_close!(fr.up.to_array(), [0.0, 1.0, 0.0], 1e-9);
        }
    }

    #[test]
    fn parallel_transport_does_not_spin_about_the_tangent_on_a_helix() {
        // Rotation-minimizing: dU/ds has no component along R (no twist about T). The Frenet
        // normal of a helix does twist: dN/ds · B = τ ≠ 0 (torsion).
        let path = Path3::catmull_rom(&helix_points(), CatmullRomKind::Centripetal, false).unwrap();
        let pt = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::ParallelTransport { up: DVec3::Y },
        )
        .unwrap();
        let fr = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            |t: f64| t,
            DistanceUnit::Length,
            Orientation::Frenet,
        )
        .unwrap();
        let h = 1e-3;
        let len = pt.table().length();
        let mut frenet_twist: f64 = 0.0;
        for k in 1..40 {
            let s = len * f64::from(k) / 40.0;
            let (a, b, c) =
                (pt.frame_at_distance(s - h), pt.frame_at_distance(s), pt.frame_at_distance(s + h));
            let twist = (c.up - a.up).dot(b.right) / (2.0 * h);
            assert!(twist.abs() < 1e-4, "s {s}: twist {twist}");
            let (a, b, c) =
                (fr.frame_at_distance(s - h), fr.frame_at_distance(s), fr.frame_at_distance(s + h));
            frenet_twist = frenet_twist.max(((c.up - a.up).dot(b.right) / (2.0 * h)).abs());
        }
        // Helix of radius r = 3 rising c = 0.4 per radian: τ = c/(r² + c²) ≈ 0.044.
        assert!(frenet_twist > 0.02, "{frenet_twist}");
    }

    #[test]
    fn ease_channel_drives_the_distance() {
        // An ordinary channel as the distance–time curve: Blender-default auto-clamped keys
        // give ease-in/ease-out (zero speed at both keys).
        let pts = [DVec3::ZERO, DVec3::new(5.0, 1.0, 0.0), DVec3::new(9.0, 0.0, 3.0)];
        let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false).unwrap();
        let ch =
            Channel::new(vec![Key::new(1.0, 0.0), Key::new(25.0, 1.0)], ChannelOptions::DEFAULT)
                .unwrap();
        let f = PathFollower::new(
            &path,
            DEFAULT_ACCURACY,
            ch,
            DistanceUnit::Fraction,
            Orientation::Tangent { up: DVec3::Y },
        )
        .unwrap();
        assert_close!(f.eval(1.0).position.to_array(), pts[0].to_array(), 1e-12);
        assert_close!(f.eval(25.0).position.to_array(), pts[2].to_array(), 1e-9);
        assert_close!(f.speed_at(1.0), 0.0, 1e-9);
        assert_close!(f.speed_at(25.0), 0.0, 1e-9);
        let mut prev = -1.0;
        for k in 0..=48 {
            let t = 1.0 + f64::from(k) * 0.5;
            let s = f.distance_at(t);
            assert!(s >= prev);
            // The point is at the requested distance along the path.
            assert_close!(f.table().distance_at(f.table().param_at(s)), s, DEFAULT_ACCURACY);
            prev = s;
        }
        // Symmetric S-curve: halfway in time is halfway along.
        assert_close!(f.distance_at(13.0), 0.5 * f.table().length(), 1e-9);
    }

    #[test]
    fn bad_setup_is_an_error() {
        let path = circle(1.0, 8);
        let d = |t: f64| t;
        let e = PathFollower::new(
            &path,
            1e-9,
            d,
            DistanceUnit::Length,
            Orientation::Tangent { up: DVec3::ZERO },
        );
        assert!(matches!(e, Err(PathFollowError::BadUp)));
        let e = PathFollower::new(
            &path,
            1e-9,
            d,
            DistanceUnit::Length,
            Orientation::Banked { up: DVec3::Y, gain: f64::NAN, max_roll: 1.0 },
        );
        assert!(matches!(e, Err(PathFollowError::BadBanking)));
        let zero = Path3::bezier(&[DVec3::ONE; 4]).unwrap();
        let e = PathFollower::new(&zero, 1e-9, d, DistanceUnit::Length, Orientation::Frenet);
        assert!(matches!(e, Err(PathFollowError::ArcLength(ArcLengthError::ZeroLength))));
        assert!(e_to_string_mentions_zero());
    }

    fn e_to_string_mentions_zero() -> bool {
        PathFollowError::ArcLength(ArcLengthError::ZeroLength).to_string().contains("zero length")
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn frames_orthonormal_on_random_paths(
            pts in prop::collection::vec(prop::array::uniform3(-5.0f64..5.0), 3..7),
            s in 0.0f64..1.0,
        ) {
            let pts: Vec<DVec3> = pts.into_iter().map(DVec3::from_array).collect();
            prop_assume!(pts.windows(2).all(|w| (w[0] - w[1]).length() > 1e-2));
            let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false).unwrap();
            for mode in [Orientation::Tangent { up: DVec3::Y }, Orientation::Frenet,
                         Orientation::Banked { up: DVec3::Y, gain: 1.0, max_roll: 0.7 },
                         Orientation::ParallelTransport { up: DVec3::Z }] {
                let f = PathFollower::new(&path, 1e-8, |t: f64| t, DistanceUnit::Fraction, mode).unwrap();
                let fr = f.eval(s);
                let tol = 1e-9;
                prop_assert!((fr.tangent.length() - 1.0).abs() < tol);
                prop_assert!((fr.up.length() - 1.0).abs() < tol);
                prop_assert!(fr.tangent.dot(fr.up).abs() < tol);
                prop_assert!((fr.rotation * DVec3::NEG_Z - fr.tangent).length() < tol);
                prop_assert!((fr.rotation * DVec3::Y - fr.up).length() < tol);
            }
        }
    }
}
