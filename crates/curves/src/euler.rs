//! Euler-angle rotation channels and the Euler filter (unwrap).
//!
//! An Euler rotation is three angles `(x, y, z)` (radians) about the X, Y and Z axes, applied
//! in the order named by [`EulerOrder`], as Blender and Maya do: order `XYZ` rotates about X
//! first, then Y, then Z (all about the parent's fixed axes), so
//!
//! ```text
//! R_XYZ(x, y, z) = R_z(z) · R_y(y) · R_x(x)
//! ```
//! (glam's `EulerRot::ZYX` with the angles reversed). Each angle is animated by its own scalar
//! [`Channel`], so Euler curves interpolate angles, not orientations: a key pair that differs
//! by 2π spins a full turn, and an equivalent triple with a different middle angle takes a
//! different path.
//!
//! # Euler filter
//! [`euler_filter`] makes a sequence of Euler triples continuous, keeping every rotation the
//! same (Blender's Euler Filter operator, Maya's Euler filter):
//! 1. each angle is moved by the multiple of 2π that brings it closest to the previous key's
//!    (this removes the ±2π jumps of decomposed or wrapped data);
//! 2. the equivalent triple `(x + π, π − y_mid, z + π)` (the middle angle of the order
//!    reflected, the other two turned by π — the same rotation), unwrapped the same way, is
//!    taken instead when it is closer to the previous key (this removes the gimbal flips
//!    where a decomposition jumps between its two solutions).

use crate::channel::{Channel, ChannelError, ChannelOptions};
use crate::key::Key;
use geom::{DMat3, DQuat, DVec3};
use std::f64::consts::{PI, TAU};
use std::fmt;

/// The order in which the three axis rotations are applied (first letter first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EulerOrder {
    /// X, then Y, then Z: `R = R_z R_y R_x` (Blender's default).
    #[default]
    Xyz,
    /// X, Z, Y.
    Xzy,
    /// Y, X, Z.
    Yxz,
    /// Y, Z, X.
    Yzx,
    /// Z, X, Y.
    Zxy,
    /// Z, Y, X.
    Zyx,
}

impl EulerOrder {
    /// All six orders.
    pub const ALL: [Self; 6] = [Self::Xyz, Self::Xzy, Self::Yxz, Self::Yzx, Self::Zxy, Self::Zyx];

    /// Axis indices (0 = X, 1 = Y, 2 = Z) in application order.
    pub const fn axes(self) -> [usize; 3] {
        match self {
            Self::Xyz => [0, 1, 2],
            Self::Xzy => [0, 2, 1],
            Self::Yxz => [1, 0, 2],
            Self::Yzx => [1, 2, 0],
            Self::Zxy => [2, 0, 1],
            Self::Zyx => [2, 1, 0],
        }
    }

    /// The name (`"XYZ"`, …, as Blender spells `rotation_mode`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Xyz => "XYZ",
            Self::Xzy => "XZY",
            Self::Yxz => "YXZ",
            Self::Yzx => "YZX",
            Self::Zxy => "ZXY",
            Self::Zyx => "ZYX",
        }
    }

    /// Parses a [`name`](Self::name) (case-insensitive).
    pub fn from_name(name: &str) -> Result<Self, EulerError> {
        Self::ALL
            .into_iter()
            .find(|o| o.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| EulerError::UnknownOrder { name: name.to_owned() })
    }

    /// Whether (first, second, third) is an even permutation of (X, Y, Z).
    const fn is_even(self) -> bool {
        matches!(self, Self::Xyz | Self::Yzx | Self::Zxy)
    }
}

/// Invalid Euler data.
#[derive(Debug, Clone, PartialEq)]
pub enum EulerError {
    /// Angle triple `index` has a NaN or infinite component.
    NonFinite {
        /// Triple (key) index.
        index: usize,
    },
    /// The three channels do not have their keys at the same times: key `index` differs.
    KeyTimesDiffer {
        /// Key index.
        index: usize,
    },
    /// `times` and `angles` have different lengths.
    LengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of angle triples.
        angles: usize,
    },
    /// A component channel could not be built.
    Channel {
        /// Component (0 = X, 1 = Y, 2 = Z).
        axis: usize,
        /// The channel's error.
        error: ChannelError,
    },
    /// No order has this name.
    UnknownOrder {
        /// The unknown name.
        name: String,
    },
}

impl fmt::Display for EulerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { index } => write!(f, "key {index}: an angle is NaN or infinite"),
            Self::KeyTimesDiffer { index } => {
                write!(f, "key {index}: the X, Y and Z channels have different key times")
            }
            Self::LengthMismatch { times, angles } => {
                write!(f, "{times} times but {angles} angle triples")
            }
            Self::Channel { axis, error } => {
                write!(f, "{} channel: {error}", ["X", "Y", "Z"][*axis])
            }
            Self::UnknownOrder { name } => {
                write!(f, "unknown Euler order {name:?} (expected XYZ, XZY, YXZ, YZX, ZXY or ZYX)")
            }
        }
    }
}

impl std::error::Error for EulerError {}

fn axis_quat(axis: usize, angle: f64) -> DQuat {
    match axis {
        0 => DQuat::from_rotation_x(angle),
        1 => DQuat::from_rotation_y(angle),
        _ => DQuat::from_rotation_z(angle),
    }
}

/// The rotation of Euler angles `angles` (x, y, z in radians) applied in `order`.
pub fn euler_to_quat(angles: DVec3, order: EulerOrder) -> DQuat {
    let [a, b, c] = order.axes();
    axis_quat(c, angles[c]) * axis_quat(b, angles[b]) * axis_quat(a, angles[a])
}

/// Euler angles (x, y, z in radians) of the rotation `q` in `order`: the first and last
/// angle in `(−π, π]`, the middle one in `[−π/2, π/2]`.
pub fn quat_to_euler(q: DQuat, order: EulerOrder) -> DVec3 {
    let m = DMat3::from_quat(q.normalize());
    let [i, j, k] = order.axes();
    // R = R_k(γ) R_j(β) R_i(α); element (row, col).
    let e = |r: usize, c: usize| m.col(c)[r];
    let sign = if order.is_even() { 1.0 } else { -1.0 };
    // For an even order, R[k][i] = −sin β; for odd, +sin β.
    let sb = (-sign * e(k, i)).clamp(-1.0, 1.0);
    let beta = sb.asin();
    let (alpha, gamma);
    if sb.abs() < 1.0 - 1e-12 {
        alpha = (sign * e(k, j)).atan2(e(k, k));
        gamma = (sign * e(j, i)).atan2(e(i, i));
    } else {
        // Gimbal lock: only α ∓ γ is defined; put it all in α.
        gamma = 0.0;
        alpha = (-sign * e(j, k)).atan2(e(j, j));
    }
    let mut out = DVec3::ZERO;
    out[i] = alpha;
    out[j] = beta;
    out[k] = gamma;
    out
}

/// `a` moved by the multiple of 2π that brings it closest to `reference`.
pub fn unwrap_angle(a: f64, reference: f64) -> f64 {
    a + TAU * ((reference - a) / TAU).round()
}

/// The Euler filter (see the module docs): makes `angles` continuous in place without
/// changing any rotation. Returns the number of triples that were changed.
///
/// # Errors
/// [`EulerError::NonFinite`] naming the first triple with a NaN or infinite angle (nothing is
/// changed then).
pub fn euler_filter(angles: &mut [DVec3], order: EulerOrder) -> Result<usize, EulerError> {
    if let Some(index) = angles.iter().position(|a| !a.is_finite()) {
        return Err(EulerError::NonFinite { index });
    }
    let [_, mid, _] = order.axes();
    let mut changed = 0;
    for i in 1..angles.len() {
        let prev = angles[i - 1];
        let cur = angles[i];
        let unwrap = |a: DVec3| DVec3::from_array([0, 1, 2].map(|c| unwrap_angle(a[c], prev[c])));
        let direct = unwrap(cur);
        let mut flipped = cur + DVec3::splat(PI);
        flipped[mid] = PI - cur[mid];
        let flipped = unwrap(flipped);
        let best = if (flipped - prev).length_squared() < (direct - prev).length_squared() - 1e-12 {
            flipped
        } else {
            direct
        };
        if best != cur {
            angles[i] = best;
            changed += 1;
        }
    }
    Ok(changed)
}

/// `key` moved to `value` together with its handles (handle times kept, handle values shifted
/// by the same amount), as Blender's Euler filter moves keys.
fn move_key_value(mut key: Key, value: f64) -> Key {
    let d = value - key.value;
    key.value = value;
    key.handle_left.y += d;
    key.handle_right.y += d;
    key.pre_value = key.pre_value.map(|p| p + d);
    key
}

/// An Euler rotation channel: three scalar [`Channel`]s (X, Y, Z angles in radians) and an
/// order.
#[derive(Debug, Clone)]
pub struct EulerChannel {
    /// The X, Y and Z angle channels.
    pub channels: [Channel; 3],
    /// The rotation order.
    pub order: EulerOrder,
}

impl EulerChannel {
    /// Keys at `times` with angle triples `angles` (radians), run through the
    /// [`euler_filter`] first when `filter` is set; each component channel gets default keys
    /// ([`Key::new`]: Bezier, auto-clamped) and `options`.
    pub fn from_keys(
        times: &[f64],
        angles: &[DVec3],
        order: EulerOrder,
        options: &ChannelOptions,
        filter: bool,
    ) -> Result<Self, EulerError> {
        if times.len() != angles.len() {
            return Err(EulerError::LengthMismatch { times: times.len(), angles: angles.len() });
        }
        let mut a = angles.to_vec();
        if filter {
            euler_filter(&mut a, order)?;
        } else if let Some(index) = a.iter().position(|v| !v.is_finite()) {
            return Err(EulerError::NonFinite { index });
        }
        let build = |axis: usize| {
            let keys = times.iter().zip(&a).map(|(&t, v)| Key::new(t, v[axis])).collect();
            Channel::new(keys, options.clone()).map_err(|error| EulerError::Channel { axis, error })
        };
        Ok(Self { channels: [build(0)?, build(1)?, build(2)?], order })
    }

    /// A copy with the [`euler_filter`] applied to the key values (each key is moved with its
    /// handles, as Blender's filter does). The three channels must have keys at the same times.
    pub fn filtered(&self) -> Result<Self, EulerError> {
        let keys: Vec<&[Key]> = self.channels.iter().map(Channel::keys).collect();
        let n = keys[0].len();
        for k in &keys[1..] {
            if let Some(index) = (0..n.max(k.len()))
                .find(|&i| k.get(i).map(|x| x.time) != keys[0].get(i).map(|x| x.time))
            {
                return Err(EulerError::KeyTimesDiffer { index });
            }
        }
        let mut angles: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(keys[0][i].value, keys[1][i].value, keys[2][i].value))
            .collect();
        euler_filter(&mut angles, self.order)?;
        let build = |axis: usize| {
            let moved =
                keys[axis].iter().zip(&angles).map(|(k, a)| move_key_value(*k, a[axis])).collect();
            Channel::new(moved, self.channels[axis].options().clone())
                .map_err(|error| EulerError::Channel { axis, error })
        };
        Ok(Self { channels: [build(0)?, build(1)?, build(2)?], order: self.order })
    }

    /// The angles (x, y, z) at time `t`.
    pub fn eval(&self, t: f64) -> DVec3 {
        DVec3::new(self.channels[0].eval(t), self.channels[1].eval(t), self.channels[2].eval(t))
    }

    /// The rotation at time `t`.
    pub fn eval_quat(&self, t: f64) -> DQuat {
        euler_to_quat(self.eval(t), self.order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rotation_angle_between;
    use proptest::prelude::*;
    use test_support::assert_close;

    #[test]
    fn order_xyz_matches_glam_and_blender_convention() {
        let a = DVec3::new(0.3, -0.7, 1.1);
        let q = euler_to_quat(a, EulerOrder::Xyz);
        let glam = DQuat::from_euler(geom::EulerRot::ZYX, a.z, a.y, a.x);
        assert!(rotation_angle_between(q, glam) < 1e-14);
        // X first: a vector on Y turned by X alone first.
        let q = euler_to_quat(DVec3::new(PI / 2.0, 0.0, PI / 2.0), EulerOrder::Xyz);
        let v = q * DVec3::Y; // Rx(90°): Y → Z; then Rz(90°): Z stays Z.
        assert_close!(v.to_array(), [0.0, 0.0, 1.0], 1e-15);
    }

    #[test]
    fn quat_to_euler_round_trips_every_order() {
        for order in EulerOrder::ALL {
            for a in
                [DVec3::new(0.3, -0.7, 1.1), DVec3::new(-2.5, 1.2, 3.0), DVec3::new(0.0, 0.0, 0.0)]
            {
                let q = euler_to_quat(a, order);
                let back = quat_to_euler(q, order);
                assert!(
                    rotation_angle_between(euler_to_quat(back, order), q) < 1e-12,
                    "{order:?} {a}"
                );
                assert!(back[order.axes()[1]].abs() <= PI / 2.0 + 1e-15);
            }
            // Gimbal lock.
            let mut a = DVec3::ZERO;
            a[order.axes()[1]] = PI / 2.0;
            a[order.axes()[0]] = 0.4;
            let q = euler_to_quat(a, order);
            assert!(
                rotation_angle_between(euler_to_quat(quat_to_euler(q, order), order), q) < 1e-7
            );
        }
    }

    #[test]
    fn flipped_triple_is_the_same_rotation_in_every_order() {
        for order in EulerOrder::ALL {
            let a = DVec3::new(0.3, -0.7, 1.1);
            let mid = order.axes()[1];
            let mut f = a + DVec3::splat(PI);
            f[mid] = PI - a[mid];
            let (q0, q1) = (euler_to_quat(a, order), euler_to_quat(f, order));
            assert!(rotation_angle_between(q0, q1) < 1e-14, "{order:?}");
        }
    }

    #[test]
    fn filter_removes_2pi_jumps() {
        // A steady spin about Z stored wrapped to (−π, π].
        let raw: Vec<DVec3> = (0..20)
            .map(|i| {
                let z = 0.5 * f64::from(i);
                DVec3::new(0.1, 0.2, (z + PI).rem_euclid(TAU) - PI)
            })
            .collect();
        let mut a = raw.clone();
        let changed = euler_filter(&mut a, EulerOrder::Xyz).unwrap();
        assert!(changed > 0);
        for (i, v) in a.iter().enumerate() {
            assert_close!(v.z, 0.5 * i as f64, 1e-12);
        }
        for (x, y) in a.iter().zip(&raw) {
            let (qa, qb) = (euler_to_quat(*x, EulerOrder::Xyz), euler_to_quat(*y, EulerOrder::Xyz));
            assert!(rotation_angle_between(qa, qb) < 1e-12);
        }
    }

    #[test]
    fn filter_removes_decomposition_flips() {
        // Decomposing a smooth motion through y = ±90° flips the solution branch.
        let order = EulerOrder::Xyz;
        let truth: Vec<DVec3> =
            (0..30).map(|i| DVec3::new(0.3, 0.9 + 0.05 * f64::from(i), 0.2)).collect();
        let mut a: Vec<DVec3> =
            truth.iter().map(|v| quat_to_euler(euler_to_quat(*v, order), order)).collect();
        euler_filter(&mut a, order).unwrap();
        for (x, t) in a.iter().zip(&truth) {
            assert_close!(x.to_array(), t.to_array(), 1e-9);
        }
        let mut bad = vec![DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(euler_filter(&mut bad, order), Err(EulerError::NonFinite { index: 1 }));
    }

    #[test]
    fn euler_channel_filters_keys_and_evaluates() {
        let times = [1.0, 5.0, 9.0, 13.0];
        let angles = [
            DVec3::new(0.0, 0.0, 3.0),
            DVec3::new(0.0, 0.0, -3.0), // +0.283 past π, stored wrapped
            DVec3::new(0.0, 0.0, -2.5),
            DVec3::new(0.0, 0.0, -2.0),
        ];
        let ch = EulerChannel::from_keys(
            &times,
            &angles,
            EulerOrder::Xyz,
            &ChannelOptions::DEFAULT,
            true,
        )
        .unwrap();
        assert_close!(ch.eval(5.0).z, TAU - 3.0, 1e-12);
        // Between the first two keys the angle stays between 3 and 2π − 3 (no backward spin).
        for k in 0..=40 {
            let z = ch.eval(1.0 + f64::from(k) * 0.1).z;
            assert!((3.0 - 1e-9..=TAU - 3.0 + 1e-9).contains(&z), "{z}");
        }
        let raw = EulerChannel::from_keys(
            &times,
            &angles,
            EulerOrder::Xyz,
            &ChannelOptions::DEFAULT,
            false,
        )
        .unwrap();
        assert_close!(raw.eval(5.0).z, -3.0, 1e-12);
        let fixed = raw.filtered().unwrap();
        for &t in &times {
            assert_close!(fixed.eval(t).to_array(), ch.eval(t).to_array(), 1e-12);
        }
        assert!(rotation_angle_between(fixed.eval_quat(5.0), raw.eval_quat(5.0)) < 1e-12);
        let e = EulerChannel::from_keys(
            &times[..2],
            &angles,
            EulerOrder::Xyz,
            &ChannelOptions::DEFAULT,
            true,
        );
        assert!(matches!(e, Err(EulerError::LengthMismatch { times: 2, angles: 4 })));
        assert_eq!(EulerOrder::from_name("zxy"), Ok(EulerOrder::Zxy));
        assert!(EulerOrder::from_name("XYX").is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn filter_keeps_rotations_and_bounds_steps(
            steps in prop::collection::vec(prop::array::uniform3(-0.3f64..0.3), 2..30),
            wraps in prop::collection::vec(prop::array::uniform3(-2i32..3), 30),
        ) {
            // A smooth path of small steps, then each key jumped by random multiples of 2π.
            let mut truth = vec![DVec3::new(0.1, 0.2, 0.3)];
            for s in &steps {
                let last = truth[truth.len() - 1];
                truth.push(last + DVec3::from_array(*s));
            }
            let mut a: Vec<DVec3> = truth
                .iter()
                .zip(&wraps)
                .map(|(v, w)| *v + DVec3::new(f64::from(w[0]), f64::from(w[1]), f64::from(w[2])) * TAU)
                .collect();
            let before = a.clone();
            euler_filter(&mut a, EulerOrder::Yxz).unwrap();
            for (i, w) in a.windows(2).enumerate() {
                let d = w[1] - w[0];
                prop_assert!(d.abs().max_element() <= PI + 1e-9, "step {} = {}", i, d);
            }
            for (x, y) in a.iter().zip(&before) {
                let (qa, qb) = (euler_to_quat(*x, EulerOrder::Yxz), euler_to_quat(*y, EulerOrder::Yxz));
                prop_assert!(rotation_angle_between(qa, qb) < 1e-9);
            }
            // The steps were small, so the filter recovers the path up to a constant 2π offset.
            let off = a[0] - truth[0];
            for (x, t) in a.iter().zip(&truth) {
                prop_assert!((*x - *t - off).length() < 1e-9);
            }
        }
    }
}
