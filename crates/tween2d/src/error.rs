//! Why a set of keys cannot be in-betweened.

use std::fmt;

/// A problem with the keys, their correspondence or their constraints. Every variant names the
/// key, curve, point, pin or constraint (all counted from 0) and the problem.
#[derive(Clone, Debug, PartialEq)]
pub enum TweenError {
    /// There are no keys.
    NoKeys,
    /// Key `index` is not later than key `index − 1`.
    KeysNotSorted {
        /// The key.
        index: usize,
        /// Its frame.
        frame: f64,
        /// The previous key's frame.
        previous: f64,
    },
    /// The canvas or fps is not usable.
    BadSetting {
        /// The field (`canvas.width`, `fps`, …).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A key has a different number of curves than key 0.
    CurveCount {
        /// The key.
        key: usize,
        /// Curves in key 0.
        expected: usize,
        /// Curves in this key.
        got: usize,
    },
    /// A curve is closed in one key and open in another.
    ClosedMismatch {
        /// The curve.
        curve: usize,
        /// The key that differs from key 0.
        key: usize,
        /// Whether the curve is closed in key 0.
        closed_in_first: bool,
    },
    /// A point is NaN or infinite.
    NonFinite {
        /// The curve.
        curve: usize,
        /// The key.
        key: usize,
        /// The point.
        point: usize,
    },
    /// A curve has too few points.
    TooFewPoints {
        /// The curve.
        curve: usize,
        /// The key.
        key: usize,
        /// Points needed.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A Bezier curve's control-point count is not `3n + 1` (open) or `3n` (closed).
    BezierCount {
        /// The curve.
        curve: usize,
        /// The key.
        key: usize,
        /// Control points given.
        got: usize,
        /// Whether the curve is closed.
        closed: bool,
    },
    /// Point-by-point or Bezier matching was asked for but the counts differ.
    CountMismatch {
        /// The curve.
        curve: usize,
        /// The key that differs from key 0.
        key: usize,
        /// Points (or Bezier segments) in key 0.
        expected: usize,
        /// In this key.
        got: usize,
        /// `"points"` or `"Bezier segments"`.
        what: &'static str,
    },
    /// Bezier matching was asked for a curve that some key gives as a polyline.
    NotBezier {
        /// The curve.
        curve: usize,
        /// The key.
        key: usize,
    },
    /// A correspondence entry names a curve that does not exist.
    UnknownCurve {
        /// The JSON field, e.g. `correspondence[2].curve`.
        field: String,
        /// The curve index given.
        curve: usize,
        /// Curves there are.
        count: usize,
    },
    /// A per-key list (pin, `start`, `reverse`) has the wrong length.
    PerKeyLength {
        /// The curve.
        curve: usize,
        /// What the list is, e.g. `pin 1` or `start`.
        what: String,
        /// Keys there are.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A correspondence index (pin or start) is out of range.
    IndexOutOfRange {
        /// The curve.
        curve: usize,
        /// What the index is, e.g. `pin 1` or `start`.
        what: String,
        /// The key.
        key: usize,
        /// The index given.
        index: usize,
        /// Points the curve has in that key.
        len: usize,
    },
    /// A pin of a Bezier curve is not an anchor (its control-point index is not a multiple
    /// of 3), or a pin of a point-matched curve differs between keys.
    BadPin {
        /// The curve.
        curve: usize,
        /// The pin.
        pin: usize,
        /// The key.
        key: usize,
        /// What is wrong.
        message: String,
    },
    /// The pins of a curve are not in order along the curve in a key.
    PinsOutOfOrder {
        /// The curve.
        curve: usize,
        /// The key.
        key: usize,
        /// The pin that comes before the previous one.
        pin: usize,
    },
    /// A constraint refers to something that does not exist or is set up wrongly.
    BadConstraint {
        /// The constraint.
        constraint: usize,
        /// What is wrong.
        message: String,
    },
    /// A constraint path misses the constrained point at a key of its span.
    OffPath {
        /// The constraint.
        constraint: usize,
        /// The key.
        key: usize,
        /// The key's frame.
        frame: f64,
        /// Whether this is the first key of the span (the path does not start on the curve).
        at_start: bool,
        /// Distance between the path (at the speed channel's distance) and the point.
        distance: f64,
        /// The tolerance.
        tolerance: f64,
        /// The constrained point's index in the key's input.
        point: usize,
    },
}

impl fmt::Display for TweenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TweenError::NoKeys => write!(f, "there are no key frames"),
            TweenError::KeysNotSorted { index, frame, previous } => write!(
                f,
                "key {index} (frame {frame}) is not later than key {} (frame {previous}); keys \
                 must be in increasing time",
                index - 1
            ),
            TweenError::BadSetting { field, message } => write!(f, "`{field}`: {message}"),
            TweenError::CurveCount { key, expected, got } => write!(
                f,
                "key {key} has {got} curves but key 0 has {expected}; every key must draw the \
                 same curves"
            ),
            TweenError::ClosedMismatch { curve, key, closed_in_first } => {
                let (a, b) = if *closed_in_first { ("closed", "open") } else { ("open", "closed") };
                write!(
                    f,
                    "curve {curve} is {a} in key 0 but {b} in key {key}; a curve must be open in \
                     every key or closed in every key"
                )
            }
            TweenError::NonFinite { curve, key, point } => {
                write!(f, "key {key}, curve {curve}, point {point}: NaN or infinite coordinate")
            }
            TweenError::TooFewPoints { curve, key, needed, got } => {
                write!(f, "key {key}, curve {curve}: has {got} points, needs at least {needed}")
            }
            TweenError::BezierCount { curve, key, got, closed } => {
                let rule = if *closed { "3n (closed)" } else { "3n + 1 (open)" };
                write!(
                    f,
                    "key {key}, curve {curve}: {got} Bezier control points; expected {rule}: \
                     anchor, handle, handle, anchor, …"
                )
            }
            TweenError::CountMismatch { curve, key, expected, got, what } => write!(
                f,
                "curve {curve}: key {key} has {got} {what} but key 0 has {expected}; use \
                 \"match\": \"resample\" (or \"auto\") to match by arc length"
            ),
            TweenError::NotBezier { curve, key } => write!(
                f,
                "curve {curve}: \"match\": \"bezier\" needs Bezier paths, key {key} gives points"
            ),
            TweenError::UnknownCurve { field, curve, count } => {
                write!(f, "`{field}`: curve {curve} does not exist (the keys have {count} curves)")
            }
            TweenError::PerKeyLength { curve, what, expected, got } => write!(
                f,
                "curve {curve}, {what}: gives {got} entries, expected one per key ({expected})"
            ),
            TweenError::IndexOutOfRange { curve, what, key, index, len } => write!(
                f,
                "curve {curve}, {what}: index {index} at key {key} is out of range (that curve \
                 has {len} points there)"
            ),
            TweenError::BadPin { curve, pin, key, message } => {
                write!(f, "curve {curve}, pin {pin}, key {key}: {message}")
            }
            TweenError::PinsOutOfOrder { curve, key, pin } => write!(
                f,
                "curve {curve}: at key {key}, pin {pin} does not come after pin {} along the \
                 curve; pins must be in order",
                pin.saturating_sub(1)
            ),
            TweenError::BadConstraint { constraint, message } => {
                write!(f, "constraint {constraint}: {message}")
            }
            TweenError::OffPath {
                constraint,
                key,
                frame,
                at_start,
                distance,
                tolerance,
                point,
            } => {
                if *at_start {
                    write!(
                        f,
                        "constraint {constraint}: the path does not start on the curve: at key \
                         {key} (frame {frame}) it is {distance} away from point {point} \
                         (tolerance {tolerance})"
                    )
                } else {
                    write!(
                        f,
                        "constraint {constraint}: at key {key} (frame {frame}) the path point \
                         given by the speed is {distance} away from point {point} (tolerance \
                         {tolerance}); the path must pass through the point at that time"
                    )
                }
            }
        }
    }
}

impl std::error::Error for TweenError {}
