//! Quaternion channels: orientation keys over time with step, slerp (shortest, long or as
//! authored), squad, Bezier on S³ and log-space Hermite interpolation.
//!
//! A [`QuatChannel`] holds keys `(time, q)` with strictly increasing times (frames) and unit
//! quaternions. Outside the key range the channel holds the end keys (constant
//! extrapolation); a time equal to a key time returns that key exactly.
//!
//! # Interpolation
//! - [`QuatInterpolation::Step`]: the key at or before `t`.
//! - [`QuatInterpolation::Slerp`]: shortest arc per segment (≤ 180°), as glTF LINEAR.
//! - [`QuatInterpolation::SlerpLong`]: the complementary arc (≥ 180°) per segment.
//! - [`QuatInterpolation::SlerpAsAuthored`]: the S³ great arc between the stored signs.
//! - [`QuatInterpolation::Squad`], [`QuatInterpolation::Bezier`]: C¹ splines through the
//!   keys on S³ (Shoemake 1985), with tangents from the neighbours.
//! - [`QuatInterpolation::LogHermite`]: cubic Hermite of rotation vectors (exp map), which can
//!   turn by more than 180° per segment when built with
//!   [`QuatChannel::from_rotation_vectors`].
//!
//! # Tangency
//! The automatic tangent (body-frame angular velocity) at an interior key `i` is the
//! three-point, time-weighted finite difference of the relative rotations to the neighbours
//! (the non-uniform Catmull-Rom rule on the tangent space of `q_i`):
//!
//! ```text
//! L⁻ = log(q_i⁻¹ q_{i−1}),  L⁺ = log(q_i⁻¹ q_{i+1}),  Δ⁻ = t_i − t_{i−1},  Δ⁺ = t_{i+1} − t_i
//! v_i = (Δ⁺·(−L⁻)/Δ⁻ + Δ⁻·L⁺/Δ⁺) / (Δ⁻ + Δ⁺)           (half-angle vector per frame)
//! ```
//! and the one-sided secant `L⁺/Δ⁺` (`−L⁻/Δ⁻`) at the first (last) key. With uniformly
//! spaced keys the squad inner points reduce exactly to Shoemake's
//! `s_i = q_i·exp(−(L⁺ + L⁻)/4)`. For non-uniform spacing Shoemake's single inner point is
//! only C¹ in the segment parameter, not in time; this channel therefore keeps two inner
//! points per key (incoming and outgoing), which makes squad and Bezier C¹ in time:
//!
//! ```text
//! squad, segment i:  a_i     = q_i     · exp((v_i·Δ_i − L⁺_i) / 2)
//!                    b_{i+1} = q_{i+1} · exp((−v_{i+1}·Δ_i − L⁻_{i+1}) / 2)
//! Bezier, segment i: c1 = q_i · exp(v_i·Δ_i / 3),   c2 = q_{i+1} · exp(−v_{i+1}·Δ_i / 3)
//! ```
//!
//! # Continuity
//! Step: C⁻¹. Slerp variants: C⁰ (constant angular speed inside a segment). Squad, Bezier,
//! log-Hermite: C¹ at the keys (angular velocity continuous).
//!
//! Where strongly non-uniform spacing would push an inner or control point more than a
//! 180° rotation away from its key (which S³ cannot represent), that key's tangent is
//! shortened, equally on both sides, so C¹ continuity is kept (see `limit_s3_tangents`).
//!
//! Squad and Bezier work on sign-fixed copies of the keys ([`fix_signs`]: neighbours with
//! `q_{i−1}·q_i ≥ 0`), so each segment turns by at most 180°.

use crate::rotation::{
    RotationError, bezier_s3, check_unit, fix_signs, quat_exp, quat_log, slerp, slerp_as_authored,
    slerp_long, squad,
};
use geom::{DQuat, DVec3};
use std::f64::consts::TAU;
use std::fmt;

/// One orientation key: a time in frames and a unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuatKey {
    /// Key time (frames).
    pub time: f64,
    /// Orientation (unit quaternion).
    pub value: DQuat,
}

impl QuatKey {
    /// A key at `time` with orientation `value`.
    pub const fn new(time: f64, value: DQuat) -> Self {
        Self { time, value }
    }
}

/// How a [`QuatChannel`] interpolates between keys (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QuatInterpolation {
    /// Hold the key at or before `t`.
    Step,
    /// Shortest-arc slerp (glTF LINEAR).
    Slerp,
    /// Long-arc slerp (the complement of the shortest arc).
    SlerpLong,
    /// Slerp along the S³ arc between the stored quaternions.
    SlerpAsAuthored,
    /// Shoemake's squad with time-weighted inner points (C¹).
    Squad,
    /// Cubic Bezier on S³ (De Casteljau of slerps) with control points at ⅓ of the tangents.
    Bezier,
    /// Cubic Hermite of rotation vectors, mapped through `exp` (C¹; > 180° per segment
    /// possible).
    LogHermite,
}

impl QuatInterpolation {
    /// All variants, for tests and menus.
    pub const ALL: [Self; 7] = [
        Self::Step,
        Self::Slerp,
        Self::SlerpLong,
        Self::SlerpAsAuthored,
        Self::Squad,
        Self::Bezier,
        Self::LogHermite,
    ];

    /// Lower-case name (`"step"`, `"slerp"`, `"slerp_long"`, `"slerp_as_authored"`, `"squad"`,
    /// `"bezier"`, `"log_hermite"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Step => "step",
            Self::Slerp => "slerp",
            Self::SlerpLong => "slerp_long",
            Self::SlerpAsAuthored => "slerp_as_authored",
            Self::Squad => "squad",
            Self::Bezier => "bezier",
            Self::LogHermite => "log_hermite",
        }
    }

    /// Parses a [`name`](Self::name).
    pub fn from_name(name: &str) -> Result<Self, QuatChannelError> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| QuatChannelError::UnknownInterpolation { name: name.to_owned() })
    }

    fn is_cubic(self) -> bool {
        matches!(self, Self::Squad | Self::Bezier | Self::LogHermite)
    }
}

/// Invalid input to a [`QuatChannel`].
#[derive(Debug, Clone, PartialEq)]
pub enum QuatChannelError {
    /// No keys were given.
    NoKeys,
    /// The time of key `index` is NaN or infinite.
    NonFiniteTime {
        /// Key index.
        index: usize,
    },
    /// Key `index` is not later than key `index − 1`.
    TimesNotIncreasing {
        /// Key index.
        index: usize,
    },
    /// The quaternion of key `index` is invalid.
    Value {
        /// Key index.
        index: usize,
        /// What is wrong with it.
        error: RotationError,
    },
    /// A rotation vector or tangent of key `index` is NaN or infinite.
    NonFiniteVector {
        /// Key index.
        index: usize,
    },
    /// `got` tangents (or rotation vectors) were given for `expected` keys.
    LengthMismatch {
        /// Number of keys.
        expected: usize,
        /// Number of tangents or vectors given.
        got: usize,
    },
    /// Explicit tangents only apply to squad, Bezier and log-Hermite interpolation.
    TangentsNotUsed {
        /// The interpolation that was asked for.
        interpolation: QuatInterpolation,
    },
    /// No interpolation has this name.
    UnknownInterpolation {
        /// The unknown name.
        name: String,
    },
}

impl fmt::Display for QuatChannelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoKeys => write!(f, "quaternion channel: no keys"),
            Self::NonFiniteTime { index } => write!(f, "key {index}: time is NaN or infinite"),
            Self::TimesNotIncreasing { index } => write!(
                f,
                "key {index}: time is not later than key {} (times must be strictly increasing)",
                index.saturating_sub(1)
            ),
            Self::Value { index, error } => write!(f, "key {index}: value: {error}"),
            Self::NonFiniteVector { index } => {
                write!(f, "key {index}: rotation vector or tangent is NaN or infinite")
            }
            Self::LengthMismatch { expected, got } => {
                write!(f, "{got} tangents or vectors given for {expected} keys")
            }
            Self::TangentsNotUsed { interpolation } => write!(
                f,
                "explicit tangents need squad, bezier or log_hermite interpolation, not {}",
                interpolation.name()
            ),
            Self::UnknownInterpolation { name } => write!(
                f,
                "unknown quaternion interpolation {name:?} (expected one of step, slerp, \
                 slerp_long, slerp_as_authored, squad, bezier, log_hermite)"
            ),
        }
    }
}

impl std::error::Error for QuatChannelError {}

/// Per-segment data of the cubic modes.
#[derive(Debug, Clone)]
enum Cubic {
    None,
    /// Outgoing and incoming control quaternion of each segment.
    Controls(Vec<(DQuat, DQuat)>),
    /// Rotation vectors (axis × angle, radians) and their time derivatives per key.
    Log {
        r: Vec<DVec3>,
        m: Vec<DVec3>,
    },
}

/// An orientation channel (see the module docs for the interpolation modes).
///
/// ```
/// use inbetween_curves::{QuatChannel, QuatInterpolation, QuatKey};
/// use geom::DQuat;
/// let keys = [
///     QuatKey::new(0.0, DQuat::IDENTITY),
///     QuatKey::new(10.0, DQuat::from_rotation_z(1.0)),
/// ];
/// let ch = QuatChannel::new(&keys, QuatInterpolation::Slerp)?;
/// let q = ch.eval(5.0);
/// assert!((q.dot(DQuat::from_rotation_z(0.5)) - 1.0).abs() < 1e-12);
/// # Ok::<(), inbetween_curves::QuatChannelError>(())
/// ```
#[derive(Debug, Clone)]
pub struct QuatChannel {
    interpolation: QuatInterpolation,
    times: Vec<f64>,
    values: Vec<DQuat>,
    cubic: Cubic,
}

fn check_times(times: impl Iterator<Item = f64>) -> Result<Vec<f64>, QuatChannelError> {
    let mut out: Vec<f64> = Vec::new();
    for (index, t) in times.enumerate() {
        if !t.is_finite() {
            return Err(QuatChannelError::NonFiniteTime { index });
        }
        if let Some(&prev) = out.last()
            && t <= prev
        {
            return Err(QuatChannelError::TimesNotIncreasing { index });
        }
        out.push(t);
    }
    if out.is_empty() {
        return Err(QuatChannelError::NoKeys);
    }
    Ok(out)
}

/// Three-point time-weighted difference: the derivative at the middle point of the parabola
/// through (−Δ⁻, −a), (0, 0), (Δ⁺, b) where `a`, `b` are the offsets to the neighbours.
fn weighted_tangent(back: DVec3, fwd: DVec3, dm: f64, dp: f64) -> DVec3 {
    (back * (dp / dm) + fwd * (dm / dp)) / (dm + dp)
}

impl QuatChannel {
    /// A channel through `keys` (strictly increasing times, unit quaternions within
    /// [`UNIT_TOLERANCE`](crate::UNIT_TOLERANCE)) with automatic tangents.
    pub fn new(
        keys: &[QuatKey],
        interpolation: QuatInterpolation,
    ) -> Result<Self, QuatChannelError> {
        Self::build(keys, interpolation, None)
    }

    /// A channel with explicit tangents for squad, Bezier or log-Hermite interpolation:
    /// `tangents[i]` is the angular velocity at key `i` as a rotation vector per frame
    /// (radians per frame), in the body frame of the key (`q' = ½·q·ω`) for squad and Bezier,
    /// and the time derivative of the rotation vector for log-Hermite.
    pub fn with_tangents(
        keys: &[QuatKey],
        interpolation: QuatInterpolation,
        tangents: &[DVec3],
    ) -> Result<Self, QuatChannelError> {
        if !interpolation.is_cubic() {
            return Err(QuatChannelError::TangentsNotUsed { interpolation });
        }
        if tangents.len() != keys.len() {
            return Err(QuatChannelError::LengthMismatch {
                expected: keys.len(),
                got: tangents.len(),
            });
        }
        if let Some(index) = tangents.iter().position(|v| !v.is_finite()) {
            return Err(QuatChannelError::NonFiniteVector { index });
        }
        Self::build(keys, interpolation, Some(tangents))
    }

    /// A log-Hermite channel from rotation vectors (axis × angle in radians, any magnitude),
    /// so that one segment may turn by several full revolutions. `times` and `vectors` are
    /// parallel arrays.
    pub fn from_rotation_vectors(
        times: &[f64],
        vectors: &[DVec3],
    ) -> Result<Self, QuatChannelError> {
        if times.len() != vectors.len() {
            return Err(QuatChannelError::LengthMismatch {
                expected: times.len(),
                got: vectors.len(),
            });
        }
        let times = check_times(times.iter().copied())?;
        if let Some(index) = vectors.iter().position(|v| !v.is_finite()) {
            return Err(QuatChannelError::NonFiniteVector { index });
        }
        let values = vectors.iter().map(|&r| quat_exp(r * 0.5)).collect();
        let m = Self::hermite_tangents(&times, vectors);
        Ok(Self {
            interpolation: QuatInterpolation::LogHermite,
            times,
            values,
            cubic: Cubic::Log { r: vectors.to_vec(), m },
        })
    }

    fn build(
        keys: &[QuatKey],
        interpolation: QuatInterpolation,
        tangents: Option<&[DVec3]>,
    ) -> Result<Self, QuatChannelError> {
        let times = check_times(keys.iter().map(|k| k.time))?;
        let mut values = Vec::with_capacity(keys.len());
        for (index, k) in keys.iter().enumerate() {
            check_unit(k.value, index).map_err(|error| QuatChannelError::Value { index, error })?;
            values.push(k.value.normalize());
        }
        let cubic = match interpolation {
            QuatInterpolation::Squad | QuatInterpolation::Bezier => {
                fix_signs(&mut values);
                let v: Vec<DVec3> = match tangents {
                    Some(t) => t.iter().map(|w| *w * 0.5).collect(),
                    None => Self::s3_tangents(&times, &values),
                };
                let v = limit_s3_tangents(&times, &values, v, interpolation);
                let mut ctrl = Vec::with_capacity(values.len().saturating_sub(1));
                for i in 0..values.len().saturating_sub(1) {
                    let d = times[i + 1] - times[i];
                    let (q0, q1) = (values[i], values[i + 1]);
                    ctrl.push(if interpolation == QuatInterpolation::Squad {
                        let lp = quat_log(q0.conjugate() * q1);
                        let lm = quat_log(q1.conjugate() * q0);
                        (
                            q0 * quat_exp((v[i] * d - lp) * 0.5),
                            q1 * quat_exp((-v[i + 1] * d - lm) * 0.5),
                        )
                    } else {
                        (q0 * quat_exp(v[i] * (d / 3.0)), q1 * quat_exp(-v[i + 1] * (d / 3.0)))
                    });
                }
                Cubic::Controls(ctrl)
            }
            QuatInterpolation::LogHermite => {
                let r = unwrap_rotation_vectors(&values);
                let m = match tangents {
                    Some(t) => t.to_vec(),
                    None => Self::hermite_tangents(&times, &r),
                };
                Cubic::Log { r, m }
            }
            _ => Cubic::None,
        };
        Ok(Self { interpolation, times, values, cubic })
    }

    /// Automatic S³ tangents (half-angle vector per frame, body frame of each key).
    fn s3_tangents(times: &[f64], q: &[DQuat]) -> Vec<DVec3> {
        let n = q.len();
        (0..n)
            .map(|i| {
                if n < 2 {
                    return DVec3::ZERO;
                }
                let qi = q[i].conjugate();
                if i == 0 {
                    return quat_log(qi * q[1]) / (times[1] - times[0]);
                }
                let back = -quat_log(qi * q[i - 1]);
                let dm = times[i] - times[i - 1];
                if i == n - 1 {
                    return back / dm;
                }
                let fwd = quat_log(qi * q[i + 1]);
                weighted_tangent(back, fwd, dm, times[i + 1] - times[i])
            })
            .collect()
    }

    fn hermite_tangents(times: &[f64], r: &[DVec3]) -> Vec<DVec3> {
        let n = r.len();
        (0..n)
            .map(|i| {
                if n < 2 {
                    DVec3::ZERO
                } else if i == 0 {
                    (r[1] - r[0]) / (times[1] - times[0])
                } else if i == n - 1 {
                    (r[i] - r[i - 1]) / (times[i] - times[i - 1])
                } else {
                    weighted_tangent(
                        r[i] - r[i - 1],
                        r[i + 1] - r[i],
                        times[i] - times[i - 1],
                        times[i + 1] - times[i],
                    )
                }
            })
            .collect()
    }

    /// The interpolation mode.
    pub fn interpolation(&self) -> QuatInterpolation {
        self.interpolation
    }

    /// Key times (frames).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Key values as used for interpolation (sign-fixed for squad and Bezier, normalised).
    pub fn values(&self) -> &[DQuat] {
        &self.values
    }

    /// The orientation at time `t` (frames); constant outside the key range, exact at keys.
    /// Always a unit quaternion.
    pub fn eval(&self, t: f64) -> DQuat {
        let n = self.times.len();
        if t <= self.times[0] || t.is_nan() {
            return self.values[0];
        }
        if t >= self.times[n - 1] {
            return self.values[n - 1];
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        if self.times[k] == t {
            return self.values[k];
        }
        let (q0, q1) = (self.values[k], self.values[k + 1]);
        let d = self.times[k + 1] - self.times[k];
        let u = (t - self.times[k]) / d;
        match (&self.cubic, self.interpolation) {
            (_, QuatInterpolation::Step) => q0,
            (_, QuatInterpolation::Slerp) => slerp(q0, q1, u),
            (_, QuatInterpolation::SlerpLong) => slerp_long(q0, q1, u),
            (_, QuatInterpolation::SlerpAsAuthored) => slerp_as_authored(q0, q1, u),
            (Cubic::Controls(c), QuatInterpolation::Squad) => squad(q0, q1, c[k].0, c[k].1, u),
            (Cubic::Controls(c), _) => bezier_s3(q0, c[k].0, c[k].1, q1, u),
            (Cubic::Log { r, m }, _) => {
                let (u2, u3) = (u * u, u * u * u);
                let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                let h10 = u3 - 2.0 * u2 + u;
                let h01 = -2.0 * u3 + 3.0 * u2;
                let h11 = u3 - u2;
                let rv = r[k] * h00 + m[k] * (h10 * d) + r[k + 1] * h01 + m[k + 1] * (h11 * d);
                quat_exp(rv * 0.5)
            }
            (Cubic::None, _) => slerp(q0, q1, u),
        }
    }

    /// Body-frame angular velocity at time `t`: the rotation vector per frame `ω` with
    /// `q′ = ½·q·ω` (radians per frame, in the rotating frame; `q·ω·q⁻¹` is the world-frame
    /// one). Zero outside the key range and for step interpolation; at a key, the velocity of
    /// the segment starting there.
    ///
    /// Exact for the slerp modes (`ω = 2·log(q_k⁻¹·q_{k+1})/Δ`, constant per segment); for
    /// squad, Bezier and log-Hermite a second-order difference inside the segment with step
    /// `10⁻⁵·Δ` (central, one-sided near the segment's ends; relative error about 1e-9).
    pub fn angular_velocity(&self, t: f64) -> DVec3 {
        let n = self.times.len();
        if n < 2 || t.is_nan() || t < self.times[0] || t >= self.times[n - 1] {
            return DVec3::ZERO;
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let d = t1 - t0;
        let (q0, q1) = (self.values[k], self.values[k + 1]);
        let slerp_target = |b: DQuat| quat_log(q0.conjugate() * b) * (2.0 / d);
        match self.interpolation {
            QuatInterpolation::Step => DVec3::ZERO,
            QuatInterpolation::Slerp => slerp_target(if q0.dot(q1) < 0.0 { -q1 } else { q1 }),
            QuatInterpolation::SlerpLong => slerp_target(if q0.dot(q1) >= 0.0 { -q1 } else { q1 }),
            QuatInterpolation::SlerpAsAuthored => {
                if crate::rotation::arc_angle(q0, q1) > std::f64::consts::PI - 1e-8 {
                    self.numeric_angular_velocity(t, t0, t1)
                } else {
                    slerp_target(q1)
                }
            }
            _ => self.numeric_angular_velocity(t, t0, t1),
        }
    }

    /// Second-order difference inside `[t0, t1]`: central where both neighbours fit, else
    /// one-sided `(4·r(h) − r(2h)) / 2h` with `r(x) = 2·log(q(t)⁻¹·q(t + x))`.
    fn numeric_angular_velocity(&self, t: f64, t0: f64, t1: f64) -> DVec3 {
        let h = 1e-5 * (t1 - t0);
        let q = self.eval(t);
        let rel = |x: f64| {
            let b = self.eval(x);
            let b = if q.dot(b) < 0.0 { -b } else { b };
            quat_log(q.conjugate() * b) * 2.0
        };
        if t - h >= t0 && t + h <= t1 {
            (rel(t + h) - rel(t - h)) / (2.0 * h)
        } else if t + 2.0 * h <= t1 {
            (rel(t + h) * 4.0 - rel(t + 2.0 * h)) / (2.0 * h)
        } else {
            (rel(t - 2.0 * h) - rel(t - h) * 4.0) / (2.0 * h)
        }
    }

    /// Evaluates at every time of `times` into `out` (cleared first).
    pub fn eval_many(&self, times: &[f64], out: &mut Vec<DQuat>) {
        out.clear();
        out.extend(times.iter().map(|&t| self.eval(t)));
    }
}

/// Largest exponent (half-angle) allowed for an inner or control point relative to its key:
/// the control quaternion then stays within a 180° rotation of the key, and `log` recovers
/// the exponent exactly (which the C¹ construction needs).
const MAX_CONTROL_EXPONENT: f64 = std::f64::consts::FRAC_PI_2;

/// Scales each key's tangent down (by the largest factor `λ ∈ [0, 1]`, found by bisection)
/// until its squad inner points or Bezier control points obey [`MAX_CONTROL_EXPONENT`].
///
/// With strongly non-uniform key spacing the C¹-in-time tangent can ask the long segment to
/// spin by more than a half turn inside its inner points, which S³ cannot represent. The
/// tangent is shortened at that key only, the same on both sides, so C¹ continuity is kept.
/// `λ = 0` is always feasible because sign-fixed neighbours are at most 180° apart.
fn limit_s3_tangents(
    times: &[f64],
    q: &[DQuat],
    mut v: Vec<DVec3>,
    interpolation: QuatInterpolation,
) -> Vec<DVec3> {
    let n = q.len();
    for i in 0..n {
        let qi = q[i].conjugate();
        let out = (i + 1 < n).then(|| (times[i + 1] - times[i], quat_log(qi * q[i + 1])));
        let inc = (i > 0).then(|| (times[i] - times[i - 1], quat_log(qi * q[i - 1])));
        let vi = v[i];
        let ok = |lambda: f64| {
            let w = vi * lambda;
            let fits = |e: DVec3| e.length() <= MAX_CONTROL_EXPONENT;
            if interpolation == QuatInterpolation::Squad {
                out.is_none_or(|(d, lp)| fits((w * d - lp) * 0.5))
                    && inc.is_none_or(|(d, lm)| fits((-w * d - lm) * 0.5))
            } else {
                out.is_none_or(|(d, _)| fits(w * (d / 3.0)))
                    && inc.is_none_or(|(d, _)| fits(w * (d / 3.0)))
            }
        };
        if ok(1.0) {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if ok(mid) { lo = mid } else { hi = mid }
        }
        v[i] = vi * lo;
    }
    v
}

/// Rotation vectors (axis × angle, radians) of `quats`, each chosen among its equivalents
/// `(ψ + 2πk)·n` closest to the previous one, so that a sequence turning steadily keeps
/// accumulating angle past 180° (the unwrap used by log-space interpolation).
pub fn unwrap_rotation_vectors(quats: &[DQuat]) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(quats.len());
    for &q in quats {
        let r0 = quat_log(q) * 2.0; // angle ψ ∈ [0, 2π]
        let Some(&prev) = out.last() else {
            // First key: the representative with angle ≤ π.
            let q = if q.w < 0.0 { -q } else { q };
            out.push(quat_log(q) * 2.0);
            continue;
        };
        let psi = r0.length();
        let (axis, psi) = if psi > 1e-12 {
            (r0 / psi, psi)
        } else if prev.length() > 1e-12 {
            (prev.normalize(), 0.0)
        } else {
            out.push(DVec3::ZERO);
            continue;
        };
        let c = prev.dot(axis);
        let k0 = ((c - psi) / TAU).round();
        let best = [k0 - 1.0, k0, k0 + 1.0]
            .into_iter()
            .map(|k| axis * (psi + TAU * k))
            .min_by(|a, b| (*a - prev).length_squared().total_cmp(&(*b - prev).length_squared()))
            .unwrap_or(r0);
        out.push(best);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rotation_angle_between;
    use proptest::prelude::*;
    use std::f64::consts::PI;
    use test_support::assert_close;

    fn same_rotation(a: DQuat, b: DQuat) -> f64 {
        rotation_angle_between(a, b)
    }

    fn keys_from(times: &[f64], qs: &[DQuat]) -> Vec<QuatKey> {
        times.iter().zip(qs).map(|(&t, &q)| QuatKey::new(t, q)).collect()
    }

    fn sample_keys() -> Vec<QuatKey> {
        let qs = [
            DQuat::IDENTITY,
            DQuat::from_euler(geom::EulerRot::YXZ, 0.8, 0.3, -0.2),
            -DQuat::from_euler(geom::EulerRot::YXZ, 1.9, -0.4, 0.5), // stored with flipped sign
            DQuat::from_euler(geom::EulerRot::YXZ, 2.2, 0.9, 1.1),
            DQuat::from_euler(geom::EulerRot::YXZ, 0.1, 0.2, 2.9),
        ];
        keys_from(&[0.0, 4.0, 5.5, 12.0, 13.0], &qs)
    }

    /// Body-frame angular velocity (rotation vector per frame) by a one-sided difference.
    fn omega(ch: &QuatChannel, t: f64, h: f64) -> DVec3 {
        let a = ch.eval(t);
        let b = ch.eval(t + h);
        let b = if a.dot(b) < 0.0 { -b } else { b };
        quat_log(a.conjugate() * b) * (2.0 / h)
    }

    #[test]
    fn all_modes_pass_through_keys_and_clamp() {
        let keys = sample_keys();
        for mode in QuatInterpolation::ALL {
            let ch = QuatChannel::new(&keys, mode).unwrap();
            for k in &keys {
                assert!(same_rotation(ch.eval(k.time), k.value) < 1e-12, "{mode:?} at {}", k.time);
                // Just inside each side of the key as well (continuity), except Step.
                if mode != QuatInterpolation::Step {
                    let e = same_rotation(ch.eval(k.time + 1e-7), k.value);
                    assert!(e < 1e-5, "{mode:?} right of {}: {e}", k.time);
                }
            }
            assert_eq!(ch.eval(-3.0), ch.values()[0]);
            assert_eq!(ch.eval(99.0), ch.values()[4]);
            for i in 0..=130 {
                let q = ch.eval(i as f64 * 0.1);
                assert_close!(q.length(), 1.0, 1e-12);
            }
        }
    }

    #[test]
    fn squad_and_bezier_are_c1_at_keys_nonuniform() {
        let keys = sample_keys();
        for mode in
            [QuatInterpolation::Squad, QuatInterpolation::Bezier, QuatInterpolation::LogHermite]
        {
            let ch = QuatChannel::new(&keys, mode).unwrap();
            for k in &keys[1..4] {
                let h = 1e-6;
                let left = omega(&ch, k.time - h, h);
                let right = omega(&ch, k.time, h);
                // The one-sided differences each carry O(h·|ω'|) error.
                assert!(
                    (left - right).length() < 1e-4,
                    "{mode:?} at {}: {left} vs {right}",
                    k.time
                );
                assert!(left.length() > 1e-3);
            }
        }
    }

    #[test]
    fn squad_uniform_matches_shoemake_inner_points() {
        let qs: Vec<DQuat> = sample_keys().iter().map(|k| k.value).collect();
        let mut fixed = qs.clone();
        fix_signs(&mut fixed);
        let times = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ch = QuatChannel::new(&keys_from(&times, &qs), QuatInterpolation::Squad).unwrap();
        let s = |i: usize| crate::rotation::squad_inner(fixed[i - 1], fixed[i], fixed[i + 1]);
        for u in [0.1, 0.5, 0.77] {
            let want = squad(fixed[1], fixed[2], s(1), s(2), u);
            assert!(same_rotation(ch.eval(1.0 + u), want) < 1e-12);
        }
    }

    #[test]
    fn geodesic_keys_give_constant_speed_for_cubic_modes() {
        // Keys on one great circle at uniform angular rate: squad and Bezier reduce to slerp.
        let times = [0.0, 2.0, 3.0, 7.0];
        let qs: Vec<DQuat> = times.iter().map(|&t| DQuat::from_rotation_x(0.3 * t)).collect();
        for mode in
            [QuatInterpolation::Squad, QuatInterpolation::Bezier, QuatInterpolation::LogHermite]
        {
            let ch = QuatChannel::new(&keys_from(&times, &qs), mode).unwrap();
            for i in 0..70 {
                let t = i as f64 * 0.1;
                assert!(
                    same_rotation(ch.eval(t), DQuat::from_rotation_x(0.3 * t)) < 1e-12,
                    "{mode:?} {t}"
                );
            }
        }
    }

    #[test]
    fn log_hermite_turns_past_180_degrees() {
        // Two full turns about z in one segment.
        let ch = QuatChannel::from_rotation_vectors(
            &[0.0, 1.0],
            &[DVec3::ZERO, DVec3::new(0.0, 0.0, 4.0 * PI)],
        )
        .unwrap();
        for i in 0..=16 {
            let t = i as f64 / 16.0;
            // Hermite with secant end tangents is linear in the rotation vector.
            let want = DQuat::from_rotation_z(4.0 * PI * t);
            assert!(same_rotation(ch.eval(t), want) < 1e-12, "{t}");
        }
        // Unwrapping recovers accumulated angle from keys 120° apart.
        let qs: Vec<DQuat> =
            (0..6).map(|i| DQuat::from_rotation_y(2.0 * PI / 3.0 * i as f64)).collect();
        let r = unwrap_rotation_vectors(&qs);
        for (i, v) in r.iter().enumerate() {
            assert_close!(v.to_array(), [0.0, 2.0 * PI / 3.0 * i as f64, 0.0], 1e-12);
        }
    }

    #[test]
    fn angular_velocity_closed_form_and_finite_differences() {
        // Slerp: constant ω = angle/Δ about the axis.
        let keys = keys_from(&[0.0, 4.0], &[DQuat::IDENTITY, DQuat::from_rotation_y(2.0)]);
        let ch = QuatChannel::new(&keys, QuatInterpolation::Slerp).unwrap();
        for t in [0.0, 1.3, 3.99] {
            assert_close!(ch.angular_velocity(t).to_array(), [0.0, 0.5, 0.0], 1e-15);
        }
        let long = QuatChannel::new(&keys, QuatInterpolation::SlerpLong).unwrap();
        assert_close!(long.angular_velocity(2.0).y, -(2.0 * PI - 2.0) / 4.0, 1e-14);
        assert_eq!(ch.angular_velocity(-1.0), DVec3::ZERO);
        assert_eq!(ch.angular_velocity(4.0), DVec3::ZERO);
        // Cubic modes: against a wide independent difference of eval().
        let keys = sample_keys();
        for mode in
            [QuatInterpolation::Squad, QuatInterpolation::Bezier, QuatInterpolation::LogHermite]
        {
            let ch = QuatChannel::new(&keys, mode).unwrap();
            // Keys (one-sided differences) and interior times (central).
            for t in [0.7, 4.0, 5.0, 8.8, 12.0, 12.5] {
                let w = ch.angular_velocity(t);
                let h = 1e-4;
                let reference = omega(&ch, t + 1e-9, h);
                assert!(
                    (w - reference).length() < 1e-3 * (1.0 + w.length()),
                    "{mode:?} {t}: {w} vs {reference}"
                );
                // C¹: the velocity just before a key equals the one at the key.
                if keys.iter().any(|k| k.time == t) {
                    let before = ch.angular_velocity(t - 1e-9);
                    let e = (before - w).length();
                    assert!(e < 1e-6 * (1.0 + w.length()), "{mode:?} {t}: {before} vs {w}");
                }
            }
        }
    }

    #[test]
    fn slerp_long_goes_the_other_way() {
        let keys = keys_from(&[0.0, 1.0], &[DQuat::IDENTITY, DQuat::from_rotation_z(PI / 2.0)]);
        let ch = QuatChannel::new(&keys, QuatInterpolation::SlerpLong).unwrap();
        assert!(same_rotation(ch.eval(0.5), DQuat::from_rotation_z(-3.0 * PI / 4.0)) < 1e-12);
    }

    #[test]
    fn explicit_tangents_set_angular_velocity() {
        let keys = keys_from(&[0.0, 10.0], &[DQuat::IDENTITY, DQuat::from_rotation_y(1.0)]);
        let w = [DVec3::new(0.0, 0.5, 0.0), DVec3::new(0.2, 0.0, 0.0)];
        for mode in [QuatInterpolation::Squad, QuatInterpolation::Bezier] {
            let ch = QuatChannel::with_tangents(&keys, mode, &w).unwrap();
            let w0 = omega(&ch, 0.0, 1e-6);
            assert!((w0 - w[0]).length() < 1e-5, "{mode:?} {w0}");
            let w1 = omega(&ch, 10.0 - 1e-6, 1e-6);
            assert!((w1 - w[1]).length() < 1e-5, "{mode:?} {w1}");
        }
    }

    #[test]
    fn bad_input_names_the_key() {
        let q = DQuat::IDENTITY;
        assert_eq!(
            QuatChannel::new(&[], QuatInterpolation::Slerp).unwrap_err(),
            QuatChannelError::NoKeys
        );
        let e =
            QuatChannel::new(&keys_from(&[0.0, 1.0, 1.0], &[q, q, q]), QuatInterpolation::Squad)
                .unwrap_err();
        assert_eq!(e, QuatChannelError::TimesNotIncreasing { index: 2 });
        let e = QuatChannel::new(&keys_from(&[0.0, f64::NAN], &[q, q]), QuatInterpolation::Squad)
            .unwrap_err();
        assert_eq!(e, QuatChannelError::NonFiniteTime { index: 1 });
        let bad = DQuat::from_xyzw(0.0, 0.0, 0.5, 0.5);
        let e = QuatChannel::new(&keys_from(&[0.0, 1.0], &[q, bad]), QuatInterpolation::Slerp)
            .unwrap_err();
        assert!(matches!(
            e,
            QuatChannelError::Value { index: 1, error: RotationError::NotUnit { .. } }
        ));
        assert!(e.to_string().starts_with("key 1"));
        let nan = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
        let e = QuatChannel::new(&keys_from(&[0.0, 1.0], &[nan, q]), QuatInterpolation::Bezier)
            .unwrap_err();
        assert!(matches!(
            e,
            QuatChannelError::Value { index: 0, error: RotationError::NonFinite { .. } }
        ));
        let e = QuatChannel::with_tangents(
            &keys_from(&[0.0], &[q]),
            QuatInterpolation::Slerp,
            &[DVec3::ZERO],
        )
        .unwrap_err();
        assert!(matches!(e, QuatChannelError::TangentsNotUsed { .. }));
        assert!(QuatInterpolation::from_name("nope").is_err());
        assert_eq!(QuatInterpolation::from_name("squad"), Ok(QuatInterpolation::Squad));
        // One key is a valid constant channel.
        let ch = QuatChannel::new(&keys_from(&[3.0], &[q]), QuatInterpolation::Squad).unwrap();
        assert_eq!(ch.eval(10.0), q);
    }

    fn arb_channel() -> impl Strategy<Value = (Vec<f64>, Vec<DQuat>)> {
        (2usize..7).prop_flat_map(|n| {
            (
                prop::collection::vec(0.2f64..5.0, n),
                prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), n),
            )
                .prop_map(|(dts, angles)| {
                    let mut t = 0.0;
                    let times = dts.iter().map(|d| {
                        t += d;
                        t
                    });
                    let times: Vec<f64> = times.collect();
                    let qs = angles
                        .iter()
                        .map(|a| DQuat::from_euler(geom::EulerRot::ZYX, a[0], a[1], a[2]))
                        .collect();
                    (times, qs)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn squad_c1_random((times, qs) in arb_channel()) {
            let keys = keys_from(&times, &qs);
            for mode in [QuatInterpolation::Squad, QuatInterpolation::Bezier] {
                let ch = QuatChannel::new(&keys, mode).unwrap();
                for k in &keys {
                    prop_assert!(same_rotation(ch.eval(k.time), k.value) < 1e-12);
                }
                for k in &keys[1..keys.len() - 1] {
                    let h = 1e-6;
                    let l = omega(&ch, k.time - h, h);
                    let r = omega(&ch, k.time, h);
                    prop_assert!((l - r).length() < 1e-3 * (1.0 + l.length()), "{:?} {} {} {}", mode, k.time, l, r);
                }
            }
        }
    }
}
