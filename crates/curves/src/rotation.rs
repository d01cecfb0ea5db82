//! Unit-quaternion primitives for rotation channels: log and exp, slerp (shortest, long and
//! as-authored arcs), squad, Bezier on S³ (De Casteljau of slerps) and sign-continuity fixing.
//!
//! Quaternions are glam's [`DQuat`] (`x, y, z, w`, the rotation `q v q⁻¹`). `q` and `−q` are
//! the same rotation ("double cover"); the *path* between two keys depends on which of the two
//! is stored, which is why the slerp variants say which arc they take (parent §4.1 defers
//! orientation interpolation to Appendix B; Shoemake 1985, "Animating rotation with quaternion
//! curves").
//!
//! # Conventions
//! - The quaternion logarithm `log(q)` of a unit `q = (sin θ · n, cos θ)` is the *half-angle*
//!   vector `θ · n` with `θ ∈ [0, π]`; `exp` is its inverse. The rotation vector (axis times
//!   rotation angle) is `2 · log(q)`.
//! - Every function here expects unit quaternions; [`check_unit`] is the validating entry
//!   point used by the channels.

use geom::{DQuat, DVec3};
use std::f64::consts::PI;
use std::fmt;

/// Largest accepted deviation `| |q| − 1 |` for a quaternion that must be unit.
///
/// Keys typed by hand or read from `f32` files are normalised within about 1e-7; a larger
/// deviation means the data is not a rotation (or was scaled by mistake).
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// Below this arc (radians on S³), slerp falls back to normalised lerp: `sin θ` has lost its
/// relative precision there and both formulas agree to `O(θ²)`.
const SLERP_LERP_ARC: f64 = 1e-8;

/// Invalid quaternion data.
#[derive(Debug, Clone, PartialEq)]
pub enum RotationError {
    /// A component of the quaternion at `index` is NaN or infinite.
    NonFinite {
        /// Index of the offending quaternion.
        index: usize,
    },
    /// The quaternion at `index` has norm `norm`, farther than [`UNIT_TOLERANCE`] from 1.
    NotUnit {
        /// Index of the offending quaternion.
        index: usize,
        /// Its Euclidean norm.
        norm: f64,
    },
    /// The quaternion at `index` is (nearly) zero and cannot be normalised.
    Zero {
        /// Index of the offending quaternion.
        index: usize,
    },
}

impl fmt::Display for RotationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { index } => {
                write!(f, "quaternion {index}: a component is NaN or infinite")
            }
            Self::NotUnit { index, norm } => write!(
                f,
                "quaternion {index}: norm {norm} is not 1 (tolerance {UNIT_TOLERANCE}); \
                 normalise it first"
            ),
            Self::Zero { index } => write!(f, "quaternion {index}: zero quaternion is no rotation"),
        }
    }
}

impl std::error::Error for RotationError {}

/// Checks that `q` is finite and unit within [`UNIT_TOLERANCE`]; `index` names it in the error.
pub fn check_unit(q: DQuat, index: usize) -> Result<(), RotationError> {
    if !q.is_finite() {
        return Err(RotationError::NonFinite { index });
    }
    let norm = q.length();
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(RotationError::NotUnit { index, norm });
    }
    Ok(())
}

/// Normalises `q`, or explains why it cannot be (`index` names it in the error).
pub fn try_normalize(q: DQuat, index: usize) -> Result<DQuat, RotationError> {
    if !q.is_finite() {
        return Err(RotationError::NonFinite { index });
    }
    let norm = q.length();
    if norm < 1e-12 {
        return Err(RotationError::Zero { index });
    }
    Ok(q / norm)
}

/// Quaternion logarithm of a unit quaternion: the half-angle vector `θ · n`, `θ ∈ [0, π]`.
///
/// ```text
/// q = (sin θ · n, cos θ)  ↦  log q = θ · n,   θ = atan2(|v|, w)
/// ```
/// `log(−1)` has no unique axis; this returns `(π, 0, 0)`.
pub fn quat_log(q: DQuat) -> DVec3 {
    let v = DVec3::new(q.x, q.y, q.z);
    let s = v.length();
    let theta = s.atan2(q.w);
    if s < 1e-300 {
        if q.w >= 0.0 {
            return DVec3::ZERO;
        }
        return DVec3::new(PI, 0.0, 0.0);
    }
    if theta < 1e-4 {
        // θ/sin θ = 1 + θ²/6 + ..., |v| = sin θ; avoids atan2/len cancellation.
        return v * (1.0 + theta * theta / 6.0);
    }
    v * (theta / s)
}

/// Quaternion exponential of a pure quaternion `v` (the inverse of [`quat_log`]):
/// `exp(θ·n) = (sin θ · n, cos θ)`; always unit.
pub fn quat_exp(v: DVec3) -> DQuat {
    let theta = v.length();
    let k = if theta < 1e-4 {
        // sin θ / θ = 1 − θ²/6 + θ⁴/120
        let t2 = theta * theta;
        1.0 - t2 / 6.0 + t2 * t2 / 120.0
    } else {
        theta.sin() / theta
    };
    let w = theta.cos();
    DQuat::from_xyzw(v.x * k, v.y * k, v.z * k, w)
}

/// Angle (radians) of the great arc on S³ from `a` to `b` as stored, `∈ [0, π]`:
/// `2·atan2(|a − b|, |a + b|)`, accurate for tiny and near-antipodal arcs alike.
pub fn arc_angle(a: DQuat, b: DQuat) -> f64 {
    2.0 * (a - b).length().atan2((a + b).length())
}

/// Rotation angle (radians, `∈ [0, π]`) between the rotations `a` and `b` (sign-independent):
/// twice the shortest S³ arc.
pub fn rotation_angle_between(a: DQuat, b: DQuat) -> f64 {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    2.0 * arc_angle(a, b)
}

/// Slerp along the great arc from `a` to `b` *as stored* (no sign flip):
///
/// ```text
/// slerp(a, b; t) = sin((1−t)θ)/sin θ · a + sin(tθ)/sin θ · b,   θ = arc(a, b)
/// ```
/// This rotates by up to 360° when `a·b < 0`. Unit for unit inputs; `t ∈ [0, 1]` interpolates,
/// other `t` extrapolate along the same great circle.
pub fn slerp_as_authored(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let theta = arc_angle(a, b);
    if theta < SLERP_LERP_ARC {
        return (a * (1.0 - t) + b * t).normalize();
    }
    if PI - theta < SLERP_LERP_ARC {
        // Antipodal: the great circle is not unique. Rotate a about an axis orthogonal to it.
        let perp = antipodal_perpendicular(a);
        let phi = t * PI;
        return a * phi.cos() + perp * phi.sin();
    }
    let s = theta.sin();
    a * (((1.0 - t) * theta).sin() / s) + b * ((t * theta).sin() / s)
}

/// A unit quaternion orthogonal to `a` (4D), used to pick a deterministic great circle
/// through antipodal points.
fn antipodal_perpendicular(a: DQuat) -> DQuat {
    // (−y, x, −w, z)·a = 0 for every a.
    DQuat::from_xyzw(-a.y, a.x, -a.w, a.z)
}

/// Shortest-path slerp: flips `b` when `a·b < 0` so the rotation between the keys is at most
/// 180° (glTF's LINEAR rotation, three.js `slerpFlat`). Unit for unit inputs.
pub fn slerp(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    slerp_as_authored(a, b, t)
}

/// Long-path slerp: the complementary arc of [`slerp`], rotating by `360° − angle` the other
/// way round (explicit "long way" as Maya's and glTF sample asset discussions ask for).
pub fn slerp_long(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let b = if a.dot(b) >= 0.0 { -b } else { b };
    slerp_as_authored(a, b, t)
}

/// Flips signs in place so that neighbouring quaternions have `q[i−1]·q[i] ≥ 0`
/// (sign-continuity fixing on import; the rotations are unchanged). Returns how many were
/// flipped.
pub fn fix_signs(quats: &mut [DQuat]) -> usize {
    let mut flips = 0;
    for i in 1..quats.len() {
        if quats[i - 1].dot(quats[i]) < 0.0 {
            quats[i] = -quats[i];
            flips += 1;
        }
    }
    flips
}

/// Shoemake's squad between keys `q0`, `q1` with inner control points `s0`, `s1`:
///
/// ```text
/// squad(q0, q1, s0, s1; t) = slerp(slerp(q0, q1; t), slerp(s0, s1; t); 2t(1−t))
/// ```
/// All slerps are as authored (the caller fixes signs first). With the inner points of
/// [`squad_inner`] the spline through the keys is C¹ for uniformly spaced keys.
pub fn squad(q0: DQuat, q1: DQuat, s0: DQuat, s1: DQuat, t: f64) -> DQuat {
    slerp_as_authored(
        slerp_as_authored(q0, q1, t),
        slerp_as_authored(s0, s1, t),
        2.0 * t * (1.0 - t),
    )
}

/// Shoemake's inner quadrangle point of key `q` between `prev` and `next` (uniform timing):
///
/// ```text
/// s = q · exp(−(log(q⁻¹·next) + log(q⁻¹·prev)) / 4)
/// ```
pub fn squad_inner(prev: DQuat, q: DQuat, next: DQuat) -> DQuat {
    let qi = q.conjugate();
    q * quat_exp(-(quat_log(qi * next) + quat_log(qi * prev)) * 0.25)
}

/// Cubic Bezier on S³ by De Casteljau's construction with slerps (as authored):
/// three levels of slerp of the control points `q0, c1, c2, q3` at `t`.
///
/// Passes through `q0` at `t = 0` and `q3` at `t = 1`; the angular velocity there is
/// `3 · 2·log(q0⁻¹ c1)` and `3 · 2·log(c2⁻¹ q3)` (rotation vector per unit `t`), as for a
/// Euclidean Bezier.
pub fn bezier_s3(q0: DQuat, c1: DQuat, c2: DQuat, q3: DQuat, t: f64) -> DQuat {
    let a = slerp_as_authored(q0, c1, t);
    let b = slerp_as_authored(c1, c2, t);
    let c = slerp_as_authored(c2, q3, t);
    let d = slerp_as_authored(a, b, t);
    let e = slerp_as_authored(b, c, t);
    slerp_as_authored(d, e, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use test_support::assert_close;

    fn unit(v: [f64; 4]) -> DQuat {
        DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
    }

    fn arb_quat() -> impl Strategy<Value = DQuat> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("not tiny", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-3)
            .prop_map(unit)
    }

    #[test]
    fn log_exp_round_trip_and_closed_form() {
        let q = DQuat::from_axis_angle(DVec3::new(0.0, 0.6, 0.8), 2.0);
        let l = quat_log(q);
        assert_close!(l.to_array(), [0.0, 0.6, 0.8], 1e-15);
        let back = quat_exp(l);
        assert_close!(back.to_array(), q.to_array(), 1e-15);
        assert_eq!(quat_log(DQuat::IDENTITY), DVec3::ZERO);
        assert_close!(quat_log(-DQuat::IDENTITY).length(), PI, 0.0);
        let tiny = quat_exp(DVec3::new(1e-9, 0.0, 0.0));
        assert_close!(quat_log(tiny).x, 1e-9, 1e-24);
    }

    #[test]
    fn slerp_quarter_turn_closed_form() {
        let a = DQuat::IDENTITY;
        let b = DQuat::from_rotation_z(PI / 2.0);
        let m = slerp(a, b, 0.5);
        assert_close!(m.to_array(), DQuat::from_rotation_z(PI / 4.0).to_array(), 1e-15);
        // The same rotation stored with the other sign: slerp still takes the short arc,
        // slerp_as_authored goes the long way (360° − 90° = 270° the other way round).
        let m2 = slerp(a, -b, 0.5);
        assert!(m2.dot(m) > 1.0 - 1e-15);
        let long = slerp_as_authored(a, -b, 0.5);
        assert_close!(rotation_angle_between(long, a), 3.0 * PI / 4.0, 1e-14);
        let long2 = slerp_long(a, b, 0.5);
        assert_close!(rotation_angle_between(long2, a), 3.0 * PI / 4.0, 1e-14);
        assert!(long2.dot(DQuat::from_rotation_z(-3.0 * PI / 4.0)).abs() > 1.0 - 1e-14);
    }

    #[test]
    fn slerp_antipodal_is_deterministic_and_unit() {
        let a = DQuat::IDENTITY;
        for t in [0.0, 0.25, 0.5, 1.0] {
            let q = slerp_as_authored(a, -a, t);
            assert_close!(q.length(), 1.0, 1e-15);
            assert_close!(arc_angle(a, q), t * PI, 1e-12);
        }
    }

    #[test]
    fn squad_inner_is_identity_on_geodesic() {
        // Keys on one great circle at equal spacing: the inner points are the keys, so squad
        // reduces to slerp.
        let qs: Vec<DQuat> = (0..3).map(|i| DQuat::from_rotation_y(0.4 * i as f64)).collect();
        let s = squad_inner(qs[0], qs[1], qs[2]);
        assert_close!(s.to_array(), qs[1].to_array(), 1e-15);
    }

    #[test]
    fn fix_signs_counts_flips() {
        let mut qs =
            vec![DQuat::IDENTITY, -DQuat::from_rotation_x(0.1), DQuat::from_rotation_x(0.2)];
        // Only key 1 is flipped: key 2 then already agrees with it.
        assert_eq!(fix_signs(&mut qs), 1);
        assert!(qs[1].w > 0.0 && qs[2].w > 0.0);
        assert!(qs.windows(2).all(|w| w[0].dot(w[1]) >= 0.0));
    }

    #[test]
    fn check_unit_names_the_index() {
        let e = check_unit(DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0), 7).unwrap_err();
        assert_eq!(e, RotationError::NotUnit { index: 7, norm: 2.0 });
        assert!(e.to_string().contains("quaternion 7"));
        let e = check_unit(DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0), 3).unwrap_err();
        assert_eq!(e, RotationError::NonFinite { index: 3 });
        assert_eq!(
            try_normalize(DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0), 1),
            Err(RotationError::Zero { index: 1 })
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn slerp_endpoints_unit_norm_and_constant_speed(a in arb_quat(), b in arb_quat(), t in 0.0f64..1.0) {
            let q0 = slerp(a, b, 0.0);
            let q1 = slerp(a, b, 1.0);
            prop_assert!(q0.dot(a) > 1.0 - 1e-12);
            prop_assert!(q1.dot(b).abs() > 1.0 - 1e-12);
            let q = slerp(a, b, t);
            prop_assert!((q.length() - 1.0).abs() < 1e-12);
            // Constant angular speed: the angle travelled is proportional to t.
            let total = rotation_angle_between(a, b);
            prop_assert!((rotation_angle_between(a, q) - t * total).abs() < 1e-9);
            prop_assert!((rotation_angle_between(q, b) - (1.0 - t) * total).abs() < 1e-9);
            // Never more than 180° of rotation per segment.
            prop_assert!(total <= PI + 1e-12);
        }

        #[test]
        fn slerp_long_is_complement(a in arb_quat(), b in arb_quat(), t in 0.0f64..1.0) {
            let total = rotation_angle_between(a, b);
            let q = slerp_long(a, b, t);
            prop_assert!((q.length() - 1.0).abs() < 1e-12);
            // Travelled angle along the long arc is t·(2π − total) (measured on S³).
            let b_long = if a.dot(b) >= 0.0 { -b } else { b };
            prop_assert!((2.0 * arc_angle(a, q) - t * (2.0 * PI - total)).abs() < 1e-9);
            prop_assert!(slerp_long(a, b, 1.0).dot(b_long) > 1.0 - 1e-12);
        }

        #[test]
        fn log_exp_inverse(a in arb_quat()) {
            let back = quat_exp(quat_log(a));
            prop_assert!((back - a).length() < 1e-13);
        }

        #[test]
        fn fix_signs_makes_neighbours_agree(v in prop::collection::vec(arb_quat(), 1..20)) {
            let mut q = v.clone();
            fix_signs(&mut q);
            for (i, w) in q.windows(2).enumerate() {
                prop_assert!(w[0].dot(w[1]) >= 0.0, "pair {i}");
            }
            for (a, b) in q.iter().zip(&v) {
                prop_assert!((a.dot(*b).abs() - 1.0).abs() < 1e-12);
            }
        }

        #[test]
        fn bezier_s3_endpoints(a in arb_quat(), b in arb_quat(), c in arb_quat(), d in arb_quat()) {
            prop_assert!((bezier_s3(a, b, c, d, 0.0) - a).length() < 1e-12);
            prop_assert!((bezier_s3(a, b, c, d, 1.0) - d).length() < 1e-12);
            prop_assert!((bezier_s3(a, b, c, d, 0.37).length() - 1.0).abs() < 1e-12);
        }
    }
}
