//! The command language's track: an absolute base layer plus additive relative layers.
//!
//! ```text
//! value(f) = base(f) + Σ_i relative_i(f)
//! ```
//!
//! - **Base (absolute) layer**: `set … to v at a` is a step that holds until the next absolute
//!   statement; `change … to v from a to b` moves from `base(a)` (whatever the earlier absolute
//!   statements give at `a`) to `v` with an easing law, then holds; a key list is an
//!   interpolated curve over `[first key, last key]`, held at its ends. Before the first
//!   absolute statement the base is the rest value.
//! - **Relative layers**: `change … by d from a to b` adds `d · E((f − a)/(b − a))`, 0 before
//!   `a` and `d` after `b`; `set … by d at a` adds a step of `d` at `a`.
//!
//! The statements are sorted into a canonical order when the track is built, so any
//! permutation of the same statements gives a bit-identical track: this is ANIMA II's "the
//! instructions operated in parallel" (Parent §4.2.1).
//!
//! Two absolute statements on one channel whose frame intervals overlap in more than one
//! frame, a `set` strictly inside a `change … to` span, or two `set`s at the same frame are a
//! [`TrackError::Conflict`]. Spans that only touch are legal; the later one starts from the
//! value the earlier one reached. When an instantaneous statement and a span start on the same
//! frame, the instantaneous one comes first and the span starts from it.

use std::fmt;
use std::sync::Arc;

use crate::{Ease, Span};

/// A curve over frames (a key list or digitized samples), evaluated with its ends held.
pub trait KeyCurve: Send + Sync + fmt::Debug {
    /// The value at `frame`.
    fn eval(&self, frame: f64) -> f64;
    /// The first and last frame at which the curve has a key.
    fn domain(&self) -> (f64, f64);
    /// True when the curve gives its own values before its first key (an extrapolation other
    /// than holding the first value). A track whose first statement is such a curve follows
    /// it before that statement too; otherwise the channel has its rest value there.
    fn extends_before(&self) -> bool {
        false
    }
}

impl KeyCurve for curves::Channel {
    fn eval(&self, frame: f64) -> f64 {
        curves::Channel::eval(self, frame)
    }
    fn domain(&self) -> (f64, f64) {
        self.range().unwrap_or((f64::NAN, f64::NAN))
    }
    fn extends_before(&self) -> bool {
        // A Cycles modifier that repeats before the first key extends it too (counted
        // cycles of `.inb` key lists).
        self.options().pre != curves::Extrapolation::Constant
            || self.options().modifiers.iter().any(|m| {
                matches!(m, curves::Modifier::Cycles { before, .. } if *before != curves::CycleMode::None)
            })
    }
}

/// Linearly interpolated samples `(frame, value)`, held constant before the first and after
/// the last: the binding of digitized data (a CSV column) to an avar.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    frames: Vec<f64>,
    values: Vec<f64>,
}

/// Why a sample list was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum SamplesError {
    /// No samples at all.
    Empty,
    /// Sample `index` has a frame that is not finite or not greater than the previous one.
    NotIncreasing {
        /// Index of the offending sample.
        index: usize,
    },
}

impl fmt::Display for SamplesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SamplesError::Empty => write!(f, "no samples"),
            SamplesError::NotIncreasing { index } => {
                write!(
                    f,
                    "sample {index}: its frame is not finite or not after the previous sample's"
                )
            }
        }
    }
}

impl std::error::Error for SamplesError {}

impl Samples {
    /// Samples from `(frame, value)` pairs; frames must be finite and strictly increasing.
    pub fn new(points: &[(f64, f64)]) -> Result<Self, SamplesError> {
        if points.is_empty() {
            return Err(SamplesError::Empty);
        }
        for i in 0..points.len() {
            if !points[i].0.is_finite() || (i > 0 && points[i].0 <= points[i - 1].0) {
                return Err(SamplesError::NotIncreasing { index: i });
            }
        }
        Ok(Self {
            frames: points.iter().map(|p| p.0).collect(),
            values: points.iter().map(|p| p.1).collect(),
        })
    }
}

impl KeyCurve for Samples {
    fn eval(&self, frame: f64) -> f64 {
        let n = self.frames.len();
        if frame <= self.frames[0] || frame.is_nan() {
            return self.values[0];
        }
        if frame >= self.frames[n - 1] {
            return self.values[n - 1];
        }
        let i = self.frames.partition_point(|&t| t <= frame);
        let (t0, t1) = (self.frames[i - 1], self.frames[i]);
        let (v0, v1) = (self.values[i - 1], self.values[i]);
        v0 + (v1 - v0) * ((frame - t0) / (t1 - t0))
    }

    fn domain(&self) -> (f64, f64) {
        (self.frames[0], self.frames[self.frames.len() - 1])
    }
}

/// One absolute statement of the base layer.
#[derive(Clone, Debug)]
pub enum Absolute {
    /// `set … to value at frame`.
    Set {
        /// The frame.
        frame: f64,
        /// The value from that frame on.
        value: f64,
    },
    /// `change … to target from a to b`.
    Change {
        /// First frame of the span.
        from: f64,
        /// Last frame of the span.
        to: f64,
        /// The value reached at `to`.
        target: f64,
        /// The easing law.
        ease: Ease,
    },
    /// A key list, interpolated over its domain.
    Keys(Arc<dyn KeyCurve>),
}

impl Absolute {
    fn interval(&self) -> (f64, f64) {
        match self {
            Absolute::Set { frame, .. } => (*frame, *frame),
            Absolute::Change { from, to, .. } => (*from, *to),
            Absolute::Keys(c) => c.domain(),
        }
    }

    fn key(&self) -> (f64, u8, f64, u64) {
        let (a, b) = self.interval();
        let v = match self {
            Absolute::Set { value, .. } => value.to_bits(),
            Absolute::Change { target, .. } => target.to_bits(),
            Absolute::Keys(c) => c.eval(a).to_bits(),
        };
        (a, u8::from(b > a), b, v)
    }
}

/// One relative statement: adds `delta · E(u)` over `from..to`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relative {
    /// First frame of the span.
    pub from: f64,
    /// Last frame of the span (equal to `from` for a step).
    pub to: f64,
    /// The total change.
    pub delta: f64,
    /// The easing law.
    pub ease: Ease,
}

impl Relative {
    /// The contribution at `frame`.
    pub fn eval(&self, frame: f64) -> f64 {
        if frame >= self.to {
            if frame >= self.from { self.delta } else { 0.0 }
        } else if frame <= self.from {
            0.0
        } else {
            self.delta * self.ease.eval((frame - self.from) / (self.to - self.from))
        }
    }
}

/// A load-time error of a track.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackError {
    /// Two absolute statements claim the same frames.
    Conflict {
        /// The statement that comes first in frame order.
        first: Span,
        /// The other statement.
        second: Span,
        /// First frame of the overlap.
        from: f64,
        /// Last frame of the overlap.
        to: f64,
    },
    /// A span whose end is before its start, or a frame that is not finite.
    BadSpan {
        /// The statement.
        span: Span,
        /// First frame given.
        from: f64,
        /// Last frame given.
        to: f64,
    },
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackError::Conflict { from, to, .. } => {
                if from == to {
                    write!(f, "conflicting absolute changes at frame {from}")
                } else {
                    write!(f, "conflicting absolute changes over frames {from}–{to}")
                }
            }
            TrackError::BadSpan { from, to, .. } => {
                write!(f, "the span from frame {from} to frame {to} is empty or not finite")
            }
        }
    }
}

impl std::error::Error for TrackError {}

/// Collects the statements of one channel; [`TrackBuilder::build`] checks and sorts them.
#[derive(Clone, Debug, Default)]
pub struct TrackBuilder {
    abs: Vec<(Absolute, Span)>,
    rel: Vec<(Relative, Span)>,
}

impl TrackBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds an absolute statement.
    pub fn absolute(&mut self, stmt: Absolute, span: Span) {
        self.abs.push((stmt, span));
    }

    /// Adds a relative statement.
    pub fn relative(&mut self, stmt: Relative, span: Span) {
        self.rel.push((stmt, span));
    }

    /// True when no statement was added.
    pub fn is_empty(&self) -> bool {
        self.abs.is_empty() && self.rel.is_empty()
    }

    /// Checks for conflicts and builds the track over the rest value `rest`.
    pub fn build(mut self, rest: f64) -> Result<Track, TrackError> {
        for (s, span) in &self.abs {
            let (a, b) = s.interval();
            if !a.is_finite() || !b.is_finite() || b < a {
                return Err(TrackError::BadSpan { span: *span, from: a, to: b });
            }
        }
        for (r, span) in &self.rel {
            if !r.from.is_finite() || !r.to.is_finite() || r.to < r.from {
                return Err(TrackError::BadSpan { span: *span, from: r.from, to: r.to });
            }
        }
        self.abs.sort_by(|x, y| {
            let (kx, ky) = (x.0.key(), y.0.key());
            kx.0.total_cmp(&ky.0)
                .then(kx.1.cmp(&ky.1))
                .then(kx.2.total_cmp(&ky.2))
                .then(kx.3.cmp(&ky.3))
                .then_with(|| (x.1.file, x.1.start).cmp(&(y.1.file, y.1.start)))
        });
        // Conflicts: sorted by start, so it suffices to compare each statement with every later
        // one that starts before it ends (intervals are short lists per channel).
        for i in 0..self.abs.len() {
            let (a1, b1) = self.abs[i].0.interval();
            for j in i + 1..self.abs.len() {
                let (a2, b2) = self.abs[j].0.interval();
                if a2 > b1 {
                    break;
                }
                let lo = a1.max(a2);
                let hi = b1.min(b2);
                let inst1 = a1 == b1;
                let inst2 = a2 == b2;
                let conflict = lo < hi
                    || (inst1 && inst2 && a1 == a2)
                    || (inst2 && a1 < a2 && a2 < b1)
                    || (inst1 && a2 < a1 && a1 < b2);
                if conflict {
                    return Err(TrackError::Conflict {
                        first: self.abs[i].1,
                        second: self.abs[j].1,
                        from: lo,
                        to: hi,
                    });
                }
            }
        }
        self.rel.sort_by(|x, y| {
            x.0.from
                .total_cmp(&y.0.from)
                .then(x.0.to.total_cmp(&y.0.to))
                .then(x.0.delta.total_cmp(&y.0.delta))
                .then_with(|| format!("{:?}", x.0.ease).cmp(&format!("{:?}", y.0.ease)))
        });
        let mut segments = Vec::with_capacity(self.abs.len());
        let mut prev_end = rest;
        for (s, _) in self.abs {
            let (a, _) = s.interval();
            let (start_value, end_value) = match &s {
                Absolute::Set { value, .. } => (*value, *value),
                Absolute::Change { target, .. } => (prev_end, *target),
                Absolute::Keys(c) => (c.eval(a), c.eval(c.domain().1)),
            };
            segments.push(Segment { start: a, start_value, stmt: s });
            prev_end = end_value;
        }
        Ok(Track { rest, segments, relative: self.rel.into_iter().map(|r| r.0).collect() })
    }
}

#[derive(Clone, Debug)]
struct Segment {
    start: f64,
    start_value: f64,
    stmt: Absolute,
}

/// A checked channel track (see the module docs).
#[derive(Clone, Debug)]
pub struct Track {
    rest: f64,
    segments: Vec<Segment>,
    relative: Vec<Relative>,
}

impl Track {
    /// A track that is the rest value everywhere.
    pub fn constant(rest: f64) -> Self {
        Self { rest, segments: Vec::new(), relative: Vec::new() }
    }

    /// The absolute base layer at `frame`.
    pub fn base(&self, frame: f64) -> f64 {
        let i = self.segments.partition_point(|s| s.start <= frame);
        if i == 0 {
            return match self.segments.first().map(|s| &s.stmt) {
                // A first key list that extrapolates before its first key (`extrapolate pre
                // cycle`, …) reaches back to the start of time.
                Some(Absolute::Keys(c)) if c.extends_before() => c.eval(frame),
                _ => self.rest,
            };
        }
        let s = &self.segments[i - 1];
        match &s.stmt {
            Absolute::Set { value, .. } => *value,
            Absolute::Change { from, to, target, ease } => {
                if frame >= *to {
                    *target
                } else {
                    s.start_value
                        + (target - s.start_value) * ease.eval((frame - from) / (to - from))
                }
            }
            Absolute::Keys(c) => c.eval(frame),
        }
    }

    /// The full value at `frame`: base plus every relative layer, summed in canonical order.
    pub fn eval(&self, frame: f64) -> f64 {
        let mut v = self.base(frame);
        for r in &self.relative {
            v += r.eval(frame);
        }
        v
    }

    /// True when the track has the same value at every frame.
    pub fn is_constant(&self) -> bool {
        self.relative.iter().all(|r| r.delta == 0.0)
            && self.segments.iter().all(|s| match &s.stmt {
                Absolute::Set { value, .. } => *value == self.rest,
                _ => false,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn sp(line: u32) -> Span {
        Span::new(0, line, line + 1)
    }

    #[test]
    fn track_change_starts_from_earlier_set() {
        let mut b = TrackBuilder::new();
        b.absolute(
            Absolute::Change { from: 1.0, to: 11.0, target: 10.0, ease: Ease::Linear },
            sp(2),
        );
        b.absolute(Absolute::Set { frame: 1.0, value: 2.0 }, sp(1));
        let t = b.build(0.0).unwrap();
        assert_eq!(t.eval(0.0), 0.0);
        assert_eq!(t.eval(1.0), 2.0);
        assert_close!(t.eval(6.0), 6.0, 1e-15);
        assert_eq!(t.eval(11.0), 10.0);
        assert_eq!(t.eval(50.0), 10.0);
    }

    #[test]
    fn track_relative_layers_add() {
        let mut b = TrackBuilder::new();
        b.absolute(
            Absolute::Change { from: 1.0, to: 11.0, target: 10.0, ease: Ease::Linear },
            sp(1),
        );
        b.relative(Relative { from: 1.0, to: 5.0, delta: 4.0, ease: Ease::Linear }, sp(2));
        b.relative(Relative { from: 3.0, to: 3.0, delta: -1.0, ease: Ease::Linear }, sp(3));
        let t = b.build(0.0).unwrap();
        // frame 3: base 2, first relative 2, step -1.
        assert_close!(t.eval(3.0), 3.0, 1e-15);
        assert_close!(t.eval(20.0), 13.0, 1e-15);
    }

    #[test]
    fn track_overlap_is_conflict_touching_is_not() {
        let mut b = TrackBuilder::new();
        b.absolute(
            Absolute::Change { from: 1.0, to: 10.0, target: 10.0, ease: Ease::Linear },
            sp(3),
        );
        b.absolute(
            Absolute::Change { from: 5.0, to: 15.0, target: 20.0, ease: Ease::Linear },
            sp(7),
        );
        let e = b.build(0.0).unwrap_err();
        assert_eq!(e, TrackError::Conflict { first: sp(3), second: sp(7), from: 5.0, to: 10.0 });

        let mut b = TrackBuilder::new();
        b.absolute(
            Absolute::Change { from: 1.0, to: 10.0, target: 10.0, ease: Ease::Linear },
            sp(3),
        );
        b.absolute(
            Absolute::Change { from: 10.0, to: 20.0, target: 0.0, ease: Ease::Linear },
            sp(7),
        );
        let t = b.build(0.0).unwrap();
        assert_eq!(t.eval(10.0), 10.0);
        assert_close!(t.eval(15.0), 5.0, 1e-15);

        let mut b = TrackBuilder::new();
        b.absolute(
            Absolute::Change { from: 1.0, to: 10.0, target: 10.0, ease: Ease::Linear },
            sp(3),
        );
        b.absolute(Absolute::Set { frame: 4.0, value: 1.0 }, sp(5));
        assert!(matches!(b.build(0.0), Err(TrackError::Conflict { .. })));

        let mut b = TrackBuilder::new();
        b.absolute(Absolute::Set { frame: 4.0, value: 1.0 }, sp(3));
        b.absolute(Absolute::Set { frame: 4.0, value: 2.0 }, sp(5));
        assert!(matches!(b.build(0.0), Err(TrackError::Conflict { .. })));
    }

    #[test]
    fn samples_interpolate_and_hold() {
        let s = Samples::new(&[(1.0, 0.0), (3.0, 4.0), (4.0, 2.0)]).unwrap();
        assert_eq!(s.eval(0.0), 0.0);
        assert_eq!(s.eval(2.0), 2.0);
        assert_eq!(s.eval(3.5), 3.0);
        assert_eq!(s.eval(9.0), 2.0);
        assert_eq!(
            Samples::new(&[(1.0, 0.0), (1.0, 1.0)]),
            Err(SamplesError::NotIncreasing { index: 1 })
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn track_is_permutation_invariant(
            deltas in proptest::collection::vec((0u8..30, 0u8..10, -50.0f64..50.0), 1..6),
            seed in 0u64..1000,
        ) {
            let stmts: Vec<Relative> = deltas.iter()
                .map(|&(a, l, d)| Relative { from: f64::from(a), to: f64::from(a + l), delta: d, ease: Ease::Sine })
                .collect();
            let mut shuffled = stmts.clone();
            // A deterministic shuffle.
            let n = shuffled.len();
            for i in 0..n {
                let j = ((seed as usize).wrapping_mul(31).wrapping_add(i * 17)) % n;
                shuffled.swap(i, j);
            }
            let build = |v: &[Relative]| {
                let mut b = TrackBuilder::new();
                b.absolute(Absolute::Change { from: 2.0, to: 12.0, target: 5.0, ease: Ease::Smooth }, sp(0));
                for (k, r) in v.iter().enumerate() { b.relative(*r, sp(k as u32 + 1)); }
                b.build(1.0).unwrap()
            };
            let (t1, t2) = (build(&stmts), build(&shuffled));
            for f in 0..45 {
                proptest::prop_assert_eq!(t1.eval(f64::from(f)).to_bits(), t2.eval(f64::from(f)).to_bits());
            }
        }
    }
}
