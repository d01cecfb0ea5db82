//! [`Channel`]: the articulation variable (avar, Parent §4.1) — a scalar function of time
//! given by keys, evaluated exactly as Blender 4.2 evaluates an F-Curve, plus the Maya/USD
//! features Blender lacks.
//!
//! Evaluation order (Blender's): time modifiers (last to first) → extrapolation or the
//! segment containing the time → value modifiers (first to last). Segments are closed-open,
//! `[t_k, t_{k+1})`: at a key's time the value is exactly the key's value.

use std::fmt;

use geom::DVec2;

use crate::compat;
use crate::easing::{EaseMode, PennerFamily, PennerParams, penner, penner_with_deriv};
use crate::handles::{self, RecalcContext};
use crate::kernels::solve_monotone_cubic;
use crate::key::{HandleType, Interpolation, Key};
use crate::modifier::{CycleMode, Modifier};

/// Which auto-handle solver Blender uses for `AUTO` / `AUTO_CLAMPED` handles (the F-Curve's
/// `auto_smoothing`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AutoSmoothing {
    /// The classic per-key rule (handles ≈ 0.39 of the interval on even spacing); what a bare
    /// `BKE_fcurve_create()` gives, and Blender's C unit tests use.
    None,
    /// The continuous-acceleration solve: handles at ⅓ of the intervals, heights from a
    /// tridiagonal C2 system with limits. Blender 4.2's factory preference (so bpy's default).
    #[default]
    ContAccel,
}

/// What the curve does before its first key or after its last one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Extrapolation {
    /// Hold the end key's value.
    #[default]
    Constant,
    /// Blender's linear extrapolation: continue along the end key's outer handle (left handle
    /// of the first key, right handle of the last); along the chord to the neighbour if the
    /// end key's interpolation is linear; constant if it is constant or the handle has zero
    /// width.
    Linear,
    /// A straight line of this slope (value per frame) through the end key (USD `Sloped`).
    Sloped(f64),
    /// Repeat the keyed range (Maya cycle, USD `LoopReset`); `count` repetitions (0 = forever),
    /// then hold the value where the last repetition ends.
    Cycle {
        /// Repetitions, 0 = infinite.
        count: u32,
    },
    /// Repeat with the value offset by the range's change so the ends meet (Maya
    /// cycle-with-offset, USD `LoopRepeat`).
    CycleOffset {
        /// Repetitions, 0 = infinite.
        count: u32,
    },
    /// Alternately forward and backward (Maya/USD oscillate).
    Oscillate {
        /// Repetitions, 0 = infinite.
        count: u32,
    },
}

impl Extrapolation {
    fn cycle(self) -> Option<(CycleMode, u32)> {
        match self {
            Extrapolation::Cycle { count } => Some((CycleMode::Repeat, count)),
            Extrapolation::CycleOffset { count } => Some((CycleMode::RepeatOffset, count)),
            Extrapolation::Oscillate { count } => Some((CycleMode::Mirror, count)),
            _ => None,
        }
    }
}

/// How handles whose time extent would make `x(s)` non-monotone (a "regressive" curve that
/// goes back in time) are corrected when a Bezier segment is built. Let `a` and `b` be the
/// start and end handles' time extents divided by the segment's duration; `x(s)` is
/// monotone iff `a + b − √(ab) ≤ 1` (research/curves.md §C.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AntiRegression {
    /// Blender 4.2 (and USD "Contain"): each handle longer than the segment is scaled, as a
    /// vector toward its key, to the segment's length; shorter ones are untouched.
    #[default]
    Contain,
    /// Maya (USD "Keep Start"): the start handle is kept (at most 4/3 of the interval, then
    /// both become (4/3, 1/3)) and the end handle is shortened to the monotonicity limit.
    KeepStart,
    /// USD's default ("Keep Ratio"): both handles are scaled by the same factor onto the
    /// limit `a + b − √(ab) = 1`.
    KeepRatio,
}

/// Numeric contract of evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Compat {
    /// f64 throughout with a robust monotone root solve: the exact evaluation of the curve
    /// the keys describe.
    #[default]
    Exact,
    /// Reproduce what a Blender user sees: key times, values and handles rounded to f32
    /// where Blender stores them, Blender's float32 Bezier coefficients and closed-form
    /// root, its float32 Cycles remap, and its rule that a time within 1e-4 frames of a key
    /// returns the key's value.
    Blender,
}

/// Everything about a channel except its keys.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelOptions {
    /// Before the first key.
    pub pre: Extrapolation,
    /// After the last key.
    pub post: Extrapolation,
    /// The auto-handle solver.
    pub auto_smoothing: AutoSmoothing,
    /// Handle correction of regressive Bezier segments.
    pub anti_regression: AntiRegression,
    /// Maya's weighted tangents (`true`, Blender's behaviour: handle lengths matter) or
    /// non-weighted (`false`: every handle is moved to ⅓ of its interval keeping its slope,
    /// so each Bezier segment is a Hermite cubic).
    pub weighted: bool,
    /// Numeric contract.
    pub compat: Compat,
    /// Blender F-Curve modifiers, in Blender's list order.
    pub modifiers: Vec<Modifier>,
}

impl ChannelOptions {
    /// Constant extrapolation, continuous-acceleration auto handles, Blender's Contain
    /// correction, weighted tangents, exact evaluation, no modifiers.
    pub const DEFAULT: ChannelOptions = ChannelOptions {
        pre: Extrapolation::Constant,
        post: Extrapolation::Constant,
        auto_smoothing: AutoSmoothing::ContAccel,
        anti_regression: AntiRegression::Contain,
        weighted: true,
        compat: Compat::Exact,
        modifiers: Vec::new(),
    };

    /// These options with the same extrapolation on both sides.
    pub fn with_extrapolation(mut self, e: Extrapolation) -> Self {
        self.pre = e;
        self.post = e;
        self
    }
    /// These options with another pre-extrapolation.
    pub fn with_pre(mut self, e: Extrapolation) -> Self {
        self.pre = e;
        self
    }
    /// These options with another post-extrapolation.
    pub fn with_post(mut self, e: Extrapolation) -> Self {
        self.post = e;
        self
    }
    /// These options with another auto-handle solver.
    pub fn with_auto_smoothing(mut self, s: AutoSmoothing) -> Self {
        self.auto_smoothing = s;
        self
    }
    /// These options with another anti-regression rule.
    pub fn with_anti_regression(mut self, a: AntiRegression) -> Self {
        self.anti_regression = a;
        self
    }
    /// These options with weighted (`true`) or non-weighted (`false`) tangents.
    pub fn with_weighted(mut self, weighted: bool) -> Self {
        self.weighted = weighted;
        self
    }
    /// These options with another numeric contract.
    pub fn with_compat(mut self, c: Compat) -> Self {
        self.compat = c;
        self
    }
    /// These options with a modifier appended.
    pub fn with_modifier(mut self, m: Modifier) -> Self {
        self.modifiers.push(m);
        self
    }
}

impl Default for ChannelOptions {
    fn default() -> Self {
        ChannelOptions::DEFAULT
    }
}

/// Why a channel could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelError {
    /// No keys, or fewer than a mode needs.
    TooFewKeys {
        /// Keys needed.
        needed: usize,
        /// Keys given.
        got: usize,
        /// What needs them.
        what: &'static str,
    },
    /// A key's field is NaN or infinite.
    NonFinite {
        /// The key, counted from 0.
        index: usize,
        /// The field.
        field: &'static str,
    },
    /// Key `index` comes before key `index − 1` in time.
    KeysNotSorted {
        /// The key, counted from 0.
        index: usize,
    },
    /// Key `index` has the same time as key `index − 1`.
    DuplicateTime {
        /// The key, counted from 0.
        index: usize,
        /// The shared time.
        time: f64,
    },
    /// A modifier's parameter is invalid.
    BadModifier {
        /// The modifier, counted from 0.
        index: usize,
        /// The field.
        field: &'static str,
        /// The problem.
        reason: &'static str,
    },
    /// An extrapolation's parameter is invalid.
    BadExtrapolation {
        /// `"pre"` or `"post"`.
        side: &'static str,
    },
}

impl fmt::Display for ChannelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChannelError::TooFewKeys { needed, got, what } => {
                write!(f, "{what} needs at least {needed} key(s), the channel has {got}")
            }
            ChannelError::NonFinite { index, field } => {
                write!(f, "key {index}: `{field}` is NaN or infinite")
            }
            ChannelError::KeysNotSorted { index } => {
                write!(
                    f,
                    "key {index}: `t` is earlier than key {}'s (keys must be sorted by time)",
                    index - 1
                )
            }
            ChannelError::DuplicateTime { index, time } => {
                write!(f, "key {index}: `t` = {time} repeats key {}'s time", index - 1)
            }
            ChannelError::BadModifier { index, field, reason } => {
                write!(f, "modifier {index}: `{field}` {reason}")
            }
            ChannelError::BadExtrapolation { side } => {
                write!(f, "{side}-extrapolation: the slope is NaN or infinite")
            }
        }
    }
}

impl std::error::Error for ChannelError {}

/// One precomputed segment `[t_k, t_{k+1})`.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Seg {
    Hold(f64),
    HoldNext {
        t0: f64,
        y0: f64,
        y1: f64,
    },
    Linear {
        t0: f64,
        y0: f64,
        slope: f64,
    },
    /// `y(u) = c0 + c1 u + c2 u² + c3 u³`, `u = (t − t0)·inv_dt`.
    Cubic {
        t0: f64,
        inv_dt: f64,
        c: [f64; 4],
    },
    /// `x(s) = x1 s + x2 s² + x3 s³` (normalised), `y(s)` power basis.
    /// `flat`: `x′(s)` comes close to 0 somewhere, so Newton would converge slowly; it is
    /// solved in closed form.
    Bezier {
        t0: f64,
        inv_dt: f64,
        x: [f64; 3],
        y: [f64; 4],
        flat: bool,
    },
    Ease {
        t0: f64,
        d: f64,
        b: f64,
        c: f64,
        family: PennerFamily,
        mode: EaseMode,
        params: PennerParams,
    },
}

/// Below this minimum of `x′(s)` (normalised, 1 = linear) a Bezier segment is solved in
/// closed form instead of by Newton's method.
const FLAT_SLOPE: f64 = 0.1;

#[inline(always)]
fn solve_x(x: [f64; 3], u: f64, flat: bool) -> f64 {
    if flat {
        crate::kernels::solve_monotone_cubic_closed(x[0], x[1], x[2], u)
    } else {
        solve_monotone_cubic(x[0], x[1], x[2], u)
    }
}

impl Seg {
    #[inline(always)]
    fn eval(&self, t: f64) -> f64 {
        match *self {
            Seg::Hold(y) => y,
            Seg::HoldNext { t0, y0, y1 } => {
                if t > t0 {
                    y1
                } else {
                    y0
                }
            }
            Seg::Linear { t0, y0, slope } => y0 + slope * (t - t0),
            Seg::Cubic { t0, inv_dt, c } => {
                let u = (t - t0) * inv_dt;
                ((c[3] * u + c[2]) * u + c[1]) * u + c[0]
            }
            Seg::Bezier { t0, inv_dt, x, y, flat } => {
                let s = solve_x(x, (t - t0) * inv_dt, flat);
                ((y[3] * s + y[2]) * s + y[1]) * s + y[0]
            }
            Seg::Ease { t0, d, b, c, family, mode, params } => {
                penner(family, mode, t - t0, b, c, d, &params)
            }
        }
    }

    fn eval_deriv(&self, t: f64) -> (f64, f64) {
        match *self {
            Seg::Hold(y) => (y, 0.0),
            Seg::HoldNext { .. } => (self.eval(t), 0.0),
            Seg::Linear { t0, y0, slope } => (y0 + slope * (t - t0), slope),
            Seg::Cubic { t0, inv_dt, c } => {
                let u = (t - t0) * inv_dt;
                (
                    ((c[3] * u + c[2]) * u + c[1]) * u + c[0],
                    ((3.0 * c[3] * u + 2.0 * c[2]) * u + c[1]) * inv_dt,
                )
            }
            Seg::Bezier { t0, inv_dt, x, y, flat } => {
                let s = solve_x(x, (t - t0) * inv_dt, flat);
                let v = ((y[3] * s + y[2]) * s + y[1]) * s + y[0];
                let dy = (3.0 * y[3] * s + 2.0 * y[2]) * s + y[1];
                let dx = (3.0 * x[2] * s + 2.0 * x[1]) * s + x[0];
                let d = if dy == 0.0 { 0.0 } else { dy / dx * inv_dt };
                (v, d)
            }
            Seg::Ease { t0, d, b, c, family, mode, params } => {
                penner_with_deriv(family, mode, t - t0, b, c, d, &params)
            }
        }
    }
}

/// Handle correction of one Bezier segment `p0, h0, h1, p1` (absolute points); returns the
/// corrected inner control points. Backward-facing handles count as zero width.
pub(crate) fn correct_handles(
    p0: DVec2,
    h0: DVec2,
    h1: DVec2,
    p1: DVec2,
    mode: AntiRegression,
) -> (DVec2, DVec2) {
    let span = p1.x - p0.x;
    let v0 = h0 - p0; // start handle, facing into the segment
    let v1 = h1 - p1; // end handle, facing back into the segment
    let w0 = v0.x.max(0.0);
    let w1 = (-v1.x).max(0.0);
    if w0 + w1 == 0.0 || span <= 0.0 {
        return (h0, h1);
    }
    match mode {
        AntiRegression::Contain => {
            // Blender's BKE_fcurve_correct_bezpart (4.2).
            let h0 = if w0 > span { p0 + v0 * (span / w0) } else { h0 };
            let h1 = if w1 > span { p1 + v1 * (span / w1) } else { h1 };
            (h0, h1)
        }
        AntiRegression::KeepStart | AntiRegression::KeepRatio => {
            let a = w0 / span;
            let b = w1 / span;
            let f = a + b - (a * b).sqrt();
            if f <= 1.0 {
                return (h0, h1);
            }
            let (na, nb) = if mode == AntiRegression::KeepRatio {
                (a / f, b / f)
            } else {
                // Keep the start handle where some end width fits: the feasible end widths for
                // a start width `a ∈ (1, 4/3]` are `b ∈ [lo², hi²]` with
                // `lo, hi = (√a ∓ √(4 − 3a)) / 2` (roots of `a + b − √(ab) = 1` in `√b`).
                // An end width below `lo²` — in particular a zero-width end handle, which has
                // no direction to grow in — cannot be fixed at the end, so the start handle is
                // shortened to the largest width that fits it: `((√b + √(4 − 3b)) / 2)²`.
                let fit_a = |b: f64| {
                    let v = 0.5 * (b.sqrt() + (4.0 - 3.0 * b).max(0.0).sqrt());
                    v * v
                };
                if a >= 4.0 / 3.0 {
                    if b > 0.0 { (4.0 / 3.0, 1.0 / 3.0) } else { (fit_a(0.0), 0.0) }
                } else {
                    let s = (4.0 - 3.0 * a).max(0.0).sqrt();
                    let (lo, hi) = (0.5 * (a.sqrt() - s), 0.5 * (a.sqrt() + s));
                    if b > hi * hi {
                        (a, hi * hi)
                    } else if b < lo * lo {
                        (fit_a(b).min(a), b)
                    } else {
                        (a, b)
                    }
                }
            };
            let h0 = if a > 0.0 { p0 + v0 * (na / a) } else { h0 };
            let h1 = if b > 0.0 { p1 + v1 * (nb / b) } else { h1 };
            (h0, h1)
        }
    }
}

/// A key-frame channel: sorted keys with their handles recalculated, plus precomputed
/// segments for fast evaluation.
///
/// ```
/// use inbetween_curves::{Channel, ChannelOptions, Key};
/// let ch = Channel::new(vec![Key::new(1.0, 0.0), Key::new(10.0, 5.0)], ChannelOptions::DEFAULT)?;
/// assert_eq!(ch.eval(1.0), 0.0);
/// assert_eq!(ch.eval(10.0), 5.0);
/// assert!((ch.eval(5.5) - 2.5).abs() < 1e-12); // flat auto-clamped ends: symmetric S-curve
/// # Ok::<(), inbetween_curves::ChannelError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Channel {
    keys: Vec<Key>,
    options: ChannelOptions,
    times: Vec<f64>,
    segs: Vec<Seg>,
    /// Corrected Bezier control points per segment (for the Blender-compatible path).
    bez: Vec<[DVec2; 4]>,
    /// Whether evaluation can skip modifiers and cycles entirely.
    plain: bool,
    /// Search grid: `grid[c]` is the segment containing the start of cell `c` (empty for
    /// few keys).
    grid: Vec<u32>,
    /// Cells per frame.
    grid_inv: f64,
}

/// Largest `i` with `times[i] ≤ t` (0 if none), branch-light.
#[inline(always)]
fn search(times: &[f64], t: f64) -> usize {
    let mut base = 0usize;
    let mut size = times.len();
    while size > 1 {
        let half = size / 2;
        let mid = base + half;
        base = if times[mid] <= t { mid } else { base };
        size -= half;
    }
    base
}

fn round32(v: f64) -> f64 {
    v as f32 as f64
}

impl Channel {
    /// Builds a channel: validates the keys (finite, strictly increasing times), recalculates
    /// computed handles (Blender's `fcurve.update()`), applies the compatibility rounding and
    /// precomputes every segment.
    pub fn new(mut keys: Vec<Key>, options: ChannelOptions) -> Result<Channel, ChannelError> {
        validate(&keys, &options)?;
        let blender = options.compat == Compat::Blender;
        if blender {
            for k in &mut keys {
                k.time = round32(k.time);
                k.value = round32(k.value);
                k.pre_value = k.pre_value.map(round32);
                k.handle_left = DVec2::new(round32(k.handle_left.x), round32(k.handle_left.y));
                k.handle_right = DVec2::new(round32(k.handle_right.x), round32(k.handle_right.y));
                k.params = PennerParams {
                    back: round32(k.params.back),
                    amplitude: round32(k.params.amplitude),
                    period: round32(k.params.period),
                };
            }
            for i in 1..keys.len() {
                if keys[i].time == keys[i - 1].time {
                    return Err(ChannelError::DuplicateTime { index: i, time: keys[i].time });
                }
            }
        }
        let cyclic = blender_cyclic(&options.modifiers)
            || (matches!(
                options.pre,
                Extrapolation::Cycle { count: 0 } | Extrapolation::CycleOffset { count: 0 }
            ) && matches!(
                options.post,
                Extrapolation::Cycle { count: 0 } | Extrapolation::CycleOffset { count: 0 }
            ));
        let ctx = RecalcContext {
            smoothing: options.auto_smoothing,
            flat_start: options.pre == Extrapolation::Constant,
            flat_end: options.post == Extrapolation::Constant,
            cyclic,
            hermite: !options.weighted,
        };
        handles::recalc(&mut keys, &ctx);
        if blender {
            for k in &mut keys {
                k.handle_left = DVec2::new(round32(k.handle_left.x), round32(k.handle_left.y));
                k.handle_right = DVec2::new(round32(k.handle_right.x), round32(k.handle_right.y));
            }
        }
        let mut ch = Channel {
            keys,
            options,
            times: Vec::new(),
            segs: Vec::new(),
            bez: Vec::new(),
            plain: false,
            grid: Vec::new(),
            grid_inv: 0.0,
        };
        ch.compile();
        Ok(ch)
    }

    /// [`Channel::new`] with [`ChannelOptions::DEFAULT`].
    pub fn from_keys(keys: Vec<Key>) -> Result<Channel, ChannelError> {
        Channel::new(keys, ChannelOptions::DEFAULT)
    }

    /// The keys, with handles as recalculated.
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// The options.
    pub fn options(&self) -> &ChannelOptions {
        &self.options
    }

    /// The keys and options, to edit and rebuild with [`Channel::new`].
    pub fn into_parts(self) -> (Vec<Key>, ChannelOptions) {
        (self.keys, self.options)
    }

    /// Time range `[first key, last key]`, `None` for a channel without keys.
    pub fn range(&self) -> Option<(f64, f64)> {
        Some((*self.times.first()?, *self.times.last()?))
    }

    /// A copy with key `index` replaced (handles of the whole channel are recalculated, as in
    /// Blender after an edit). An out-of-range index is an error naming it.
    pub fn with_key(&self, index: usize, key: Key) -> Result<Channel, ChannelError> {
        let mut keys = self.keys.clone();
        let n = keys.len();
        let slot = keys.get_mut(index).ok_or(ChannelError::TooFewKeys {
            needed: index + 1,
            got: n,
            what: "with_key",
        })?;
        *slot = key;
        Channel::new(keys, self.options.clone())
    }

    /// A copy with `key` inserted at its time (replacing a key at exactly the same time).
    pub fn with_inserted(&self, key: Key) -> Result<Channel, ChannelError> {
        let mut keys = self.keys.clone();
        match keys.binary_search_by(|k| k.time.total_cmp(&key.time)) {
            Ok(i) => keys[i] = key,
            Err(i) => keys.insert(i, key),
        }
        Channel::new(keys, self.options.clone())
    }

    /// A copy with a key inserted at frame `t` inside the keyed range **without changing the
    /// curve** (Blender's `BKE_fcurve_bezt_subdivide_handles`): a Bezier segment is split by
    /// de Casteljau at the parameter where `x(s) = t`; the new key and the two handles facing
    /// it become `FREE` so that recalculation keeps them. Other segments get a key with the
    /// curve's value and the segment's interpolation. Returns the channel and the new key's
    /// index; `None` if `t` is outside the keys or on a key.
    pub fn subdivided(&self, t: f64) -> Option<Result<(Channel, usize), ChannelError>> {
        let n = self.keys.len();
        if n < 2 || !(t > self.times[0] && t < self.times[n - 1]) {
            return None;
        }
        let i = self.find(t);
        if self.times[i] == t {
            return None;
        }
        let mut keys = self.keys.clone();
        let k0 = keys[i];
        let value = self.eval_keys_deriv(t).0;
        let mut new = Key { pre_value: None, ..k0 };
        new.time = t;
        new.value = value;
        if k0.interpolation == Interpolation::Bezier {
            let [p0, h0, h1, p1] = self.bez[i];
            let s = crate::kernels::bezier_solve_x([p0.x, h0.x, h1.x, p1.x], t);
            let a = p0.lerp(h0, s);
            let b = h0.lerp(h1, s);
            let c = h1.lerp(p1, s);
            let d = a.lerp(b, s);
            let e = b.lerp(c, s);
            let m = d.lerp(e, s);
            keys[i].handle_right = a;
            keys[i].handle_right_type = HandleType::Free;
            let next = &mut keys[i + 1];
            next.handle_left =
                c + DVec2::new(0.0, next.value - next.pre_value.unwrap_or(next.value));
            next.handle_left_type = HandleType::Free;
            new.value = m.y;
            new.handle_left = d;
            new.handle_right = e;
            new.handle_left_type = HandleType::Free;
            new.handle_right_type = HandleType::Free;
        } else {
            new.handle_left = DVec2::new(t - 1.0, value);
            new.handle_right = DVec2::new(t + 1.0, value);
        }
        keys.insert(i + 1, new);
        Some(Channel::new(keys, self.options.clone()).map(|c| (c, i + 1)))
    }

    fn compile(&mut self) {
        let n = self.keys.len();
        self.times = self.keys.iter().map(|k| k.time).collect();
        self.segs.clear();
        self.bez.clear();
        self.segs.reserve(n.saturating_sub(1));
        self.bez.reserve(n.saturating_sub(1));
        for i in 0..n.saturating_sub(1) {
            let (k0, k1) = (&self.keys[i], &self.keys[i + 1]);
            let y1 = k1.pre_value.unwrap_or(k1.value);
            let p0 = k0.point();
            let p1 = DVec2::new(k1.time, y1);
            let hl1 = k1.handle_left + DVec2::new(0.0, y1 - k1.value);
            let (h0, h1) =
                correct_handles(p0, k0.handle_right, hl1, p1, self.options.anti_regression);
            self.bez.push([p0, h0, h1, p1]);
            let (t0, dt) = (k0.time, k1.time - k0.time);
            let inv_dt = 1.0 / dt;
            let seg = match k0.interpolation {
                Interpolation::Constant => Seg::Hold(k0.value),
                Interpolation::ConstantNext => Seg::HoldNext { t0, y0: k0.value, y1 },
                Interpolation::Linear => {
                    Seg::Linear { t0, y0: k0.value, slope: (y1 - k0.value) * inv_dt }
                }
                Interpolation::Ease(family) => Seg::Ease {
                    t0,
                    d: dt,
                    b: k0.value,
                    c: y1 - k0.value,
                    family,
                    mode: k0.easing,
                    params: k0.params,
                },
                Interpolation::Bezier => {
                    let y = [
                        p0.y,
                        3.0 * (h0.y - p0.y),
                        3.0 * (p0.y - 2.0 * h0.y + h1.y),
                        p1.y - p0.y + 3.0 * (h0.y - h1.y),
                    ];
                    let a = (h0.x - t0) * inv_dt;
                    let b = (h1.x - t0) * inv_dt;
                    let x = [3.0 * a, 3.0 * (b - 2.0 * a), 1.0 + 3.0 * (a - b)];
                    if (x[0] - 1.0).abs() <= 1e-12 && x[1].abs() <= 1e-12 && x[2].abs() <= 1e-12 {
                        Seg::Cubic { t0, inv_dt, c: y }
                    } else {
                        let flat = crate::kernels::min_slope(x) < FLAT_SLOPE;
                        Seg::Bezier { t0, inv_dt, x, y, flat }
                    }
                }
            };
            self.segs.push(seg);
        }
        self.grid.clear();
        let nseg = self.segs.len();
        if nseg >= 16 && nseg < u32::MAX as usize {
            let (t0, t1) = (self.times[0], self.times[nseg]);
            let cells = nseg;
            self.grid.reserve(cells + 1);
            self.grid_inv = cells as f64 / (t1 - t0);
            if self.grid_inv.is_finite() {
                let mut k = 0usize;
                for c in 0..=cells {
                    let tc = t0 + c as f64 / self.grid_inv;
                    while k + 1 < nseg && self.times[k + 1] <= tc {
                        k += 1;
                    }
                    self.grid.push(k as u32);
                }
                // The last entry covers times up to the end.
                if let Some(last) = self.grid.last_mut() {
                    *last = (nseg - 1) as u32;
                }
            }
        }
        self.plain = self.options.modifiers.is_empty()
            && self.options.pre.cycle().is_none()
            && self.options.post.cycle().is_none()
            && self.options.compat == Compat::Exact;
    }

    /// Index of the segment containing `t` (`t_k ≤ t < t_{k+1}`, clamped to the valid range).
    ///
    /// Channels with many keys use a uniform grid over the keyed range (one cell per
    /// segment): the cell bounds the candidate segments, usually to one or two, and a short
    /// binary search finishes. Any time gives the same index as a plain binary search.
    #[inline(always)]
    fn find(&self, t: f64) -> usize {
        let n = self.segs.len();
        if n <= 16 {
            // Few keys: count the inner key times ≤ t (vectorises, no branches).
            return self.times[1..n].iter().map(|&x| usize::from(x <= t)).sum();
        }
        if !self.grid.is_empty() {
            let c = ((t - self.times[0]) * self.grid_inv) as usize;
            let c = c.min(self.grid.len() - 2);
            let (lo, hi) = (self.grid[c] as usize, self.grid[c + 1] as usize);
            let i = search(&self.times[lo..=hi], t) + lo;
            if self.times[i] <= t && (i + 1 >= n || t < self.times[i + 1]) {
                return i;
            }
        }
        search(&self.times[..n], t)
    }

    /// The value at frame `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        if self.plain { self.eval_keys(t) } else { self.eval_full(t).0 }
    }

    /// The value and its derivative (value per frame) at frame `t`. At a key the derivative is
    /// the one of the segment starting there; on held segments it is 0.
    pub fn eval_with_deriv(&self, t: f64) -> (f64, f64) {
        self.eval_full(t)
    }

    /// The derivative (value per frame) at frame `t`; see [`Channel::eval_with_deriv`].
    pub fn eval_deriv(&self, t: f64) -> f64 {
        self.eval_full(t).1
    }

    /// Evaluates at many times: `out[i] = eval(times[i])`. Sorted times are fastest (a
    /// [`Cursor`] follows them); any order works.
    ///
    /// # Panics
    /// If `out` is shorter than `times`.
    pub fn eval_many(&self, times: &[f64], out: &mut [f64]) {
        assert!(
            out.len() >= times.len(),
            "eval_many: `out` ({}) is shorter than `times` ({})",
            out.len(),
            times.len()
        );
        let mut c = self.cursor();
        for (o, &t) in out.iter_mut().zip(times) {
            *o = c.eval(t);
        }
    }

    /// Samples `out.len()` values at `start, start + step, …`.
    pub fn sample_uniform(&self, start: f64, step: f64, out: &mut [f64]) {
        let mut c = self.cursor();
        for (i, o) in out.iter_mut().enumerate() {
            *o = c.eval(start + step * i as f64);
        }
    }

    /// A cursor for fast evaluation at nearby times (playback, plotting, baking).
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor { ch: self, seg: 0 }
    }

    /// Keys only (no modifiers, no cycles), exact mode.
    #[inline(always)]
    fn eval_keys(&self, t: f64) -> f64 {
        let n = self.times.len();
        if n < 2 || t <= self.times[0] || t >= self.times[n - 1] {
            return self.extrapolate(t).0;
        }
        self.segs[self.find(t)].eval(t)
    }

    fn eval_keys_deriv(&self, t: f64) -> (f64, f64) {
        let n = self.times.len();
        if n < 2 || t < self.times[0] || t >= self.times[n - 1] {
            return self.extrapolate(t);
        }
        self.segs[self.find(t)].eval_deriv(t)
    }

    /// Blender's extrapolation (and Sloped); `t` outside the keys or exactly on an end key.
    fn extrapolate(&self, t: f64) -> (f64, f64) {
        let n = self.keys.len();
        if n == 0 {
            return (0.0, 0.0); // Blender: an F-Curve without keys evaluates to 0
        }
        let before = t <= self.times[0];
        let (end, nb, ex) = if before {
            (&self.keys[0], &self.keys[1.min(n - 1)], self.options.pre)
        } else {
            (&self.keys[n - 1], &self.keys[n.saturating_sub(2)], self.options.post)
        };
        let ey = if before { end.pre_value.unwrap_or(end.value) } else { end.value };
        let slope = match ex {
            Extrapolation::Sloped(s) => s,
            Extrapolation::Linear => match end.interpolation {
                Interpolation::Constant | Interpolation::ConstantNext => 0.0,
                Interpolation::Linear => {
                    if n == 1 || nb.time == end.time {
                        0.0
                    } else {
                        (nb.value - end.value) / (nb.time - end.time)
                    }
                }
                _ => {
                    let h = if before {
                        end.handle_left + DVec2::new(0.0, ey - end.value)
                    } else {
                        end.handle_right
                    };
                    if end.time == h.x { 0.0 } else { (ey - h.y) / (end.time - h.x) }
                }
            },
            _ => 0.0,
        };
        if slope == 0.0 {
            return (ey, 0.0);
        }
        (ey - slope * (end.time - t), slope)
    }

    /// The full pipeline: modifiers, cyclic extrapolation, compat.
    fn eval_full(&self, t: f64) -> (f64, f64) {
        let mods = &self.options.modifiers;
        let blender = self.options.compat == Compat::Blender;
        let mut x = t;
        let mut dxdt = 1.0;
        let mut yofs = 0.0;
        for (i, m) in mods.iter().enumerate().rev() {
            match *m {
                Modifier::Cycles { before, after, count_before, count_after } if i == 0 => {
                    if let Some(r) =
                        self.cycle_remap(x, before, after, count_before, count_after, blender)
                    {
                        x = r.0;
                        yofs = r.1;
                        dxdt *= r.2;
                    }
                }
                Modifier::Stepped { step, offset, start, end } => {
                    let (nx, d) = Modifier::stepped(step, offset, start, end, x);
                    x = nx;
                    dxdt *= d;
                }
                _ => {}
            }
        }
        let (mut v, mut dv) = self.eval_extrap_cycles(x, blender);
        dv *= dxdt;
        for (i, m) in mods.iter().enumerate() {
            match m {
                Modifier::Cycles { .. } if i == 0 => v += yofs,
                _ => (v, dv) = m.apply_value(x, dxdt, (v, dv)),
            }
        }
        (v, dv)
    }

    /// Keys with cyclic extrapolation modes applied.
    fn eval_extrap_cycles(&self, t: f64, blender: bool) -> (f64, f64) {
        let n = self.times.len();
        if n < 2 {
            return self.eval_base(t, blender);
        }
        let (t0, t1) = (self.times[0], self.times[n - 1]);
        let side = if t < t0 {
            self.options.pre.cycle().map(|c| (c, true))
        } else if t > t1 {
            self.options.post.cycle().map(|c| (c, false))
        } else {
            None
        };
        if let Some(((mode, count), before)) = side
            && n >= 2
        {
            let (b, a) = if before { (mode, CycleMode::None) } else { (CycleMode::None, mode) };
            if let Some((x, yofs, d)) = self.cycle_remap(t, b, a, count, count, false) {
                let (v, dv) = self.eval_base(x, blender);
                return (v + yofs, dv * d);
            }
            // Beyond the last repetition: hold where it ends.
            let dy = self.keys[n - 1].value - self.keys[0].value;
            let c = f64::from(count);
            let odd = count % 2 == 1;
            let (x, yofs) = match (mode, before) {
                (CycleMode::RepeatOffset, true) => (t0, -c * dy),
                (CycleMode::RepeatOffset, false) => (t1, c * dy),
                (CycleMode::Mirror, true) => (if odd { t1 } else { t0 }, 0.0),
                (CycleMode::Mirror, false) => (if odd { t0 } else { t1 }, 0.0),
                (_, true) => (t0, 0.0),
                (_, false) => (t1, 0.0),
            };
            let v = if x == t1
                && (mode == CycleMode::Repeat || mode == CycleMode::RepeatOffset)
                && !before
            {
                self.keys[n - 1].value
            } else {
                self.eval_base(x, blender).0
            };
            return (v + yofs, 0.0);
        }
        self.eval_base(t, blender)
    }

    fn eval_base(&self, t: f64, blender: bool) -> (f64, f64) {
        if blender { compat::eval_keys_blender(self, t) } else { self.eval_keys_deriv(t) }
    }

    /// Blender's Cycles time remap (`fcm_cycles_time`): `Some((t′, value offset, dt′/dt))`, or
    /// `None` when the time is not remapped (inside the keys, mode NONE, or beyond a finite
    /// count, where plain extrapolation applies).
    fn cycle_remap(
        &self,
        t: f64,
        before: CycleMode,
        after: CycleMode,
        count_before: u32,
        count_after: u32,
        f32mode: bool,
    ) -> Option<(f64, f64, f64)> {
        let n = self.keys.len();
        if n < 2 {
            return None;
        }
        let r = |v: f64| if f32mode { round32(v) } else { v };
        let x = r(t);
        let (p0x, p0y) = (r(self.keys[0].time), r(self.keys[0].value));
        let (p1x, p1y) = (r(self.keys[n - 1].time), r(self.keys[n - 1].value));
        let (side, mode, cycles, ofs) = if x < p0x && before != CycleMode::None {
            (-1.0, before, count_before, p0x)
        } else if x > p1x && after != CycleMode::None {
            (1.0, after, count_after, p1x)
        } else {
            return None;
        };
        let cdx = r(p1x - p0x);
        let cdy = r(p1y - p0y);
        if cdx == 0.0 {
            return None;
        }
        let cycle = side * (x - ofs) / cdx;
        let cyct = r(x - ofs) % cdx;
        if cycles != 0 && cycle > f64::from(cycles) {
            return None;
        }
        let yofs = if mode == CycleMode::RepeatOffset {
            let q = r(x - ofs) / cdx;
            (if side < 0.0 { q.floor() } else { q.ceil() }) * cdy
        } else {
            0.0
        };
        let mut d = 1.0;
        let mut nx = if cyct == 0.0 {
            let mut nx = if side > 0.0 { p1x } else { p0x };
            if mode == CycleMode::Mirror && (cycle as i64) % 2 == 1 {
                nx = if side > 0.0 { p0x } else { p1x };
            }
            nx
        } else if mode == CycleMode::Mirror && ((cycle + 1.0) as i64) % 2 == 1 {
            d = -1.0;
            if side < 0.0 { p0x - cyct } else { p1x - cyct }
        } else {
            r(p0x + cyct)
        };
        if nx < p0x {
            nx = r(nx + cdx);
        }
        Some((nx, yofs, d))
    }

    pub(crate) fn eval_keys_deriv_exact(&self, t: f64) -> (f64, f64) {
        self.eval_keys_deriv(t)
    }

    pub(crate) fn segs_bezier(&self) -> &[[DVec2; 4]] {
        &self.bez
    }
}

/// Whether Blender computes cycle-aware handles: the first modifier is Cycles, both modes
/// repeat (with or without offset), both counts infinite.
fn blender_cyclic(mods: &[Modifier]) -> bool {
    match mods.first() {
        Some(Modifier::Cycles { before, after, count_before: 0, count_after: 0 }) => {
            let ok = |m: &CycleMode| matches!(m, CycleMode::Repeat | CycleMode::RepeatOffset);
            ok(before) && ok(after)
        }
        _ => false,
    }
}

fn validate(keys: &[Key], options: &ChannelOptions) -> Result<(), ChannelError> {
    for (index, k) in keys.iter().enumerate() {
        let checks: [(&'static str, f64); 10] = [
            ("t", k.time),
            ("v", k.value),
            ("handle_left.t", k.handle_left.x),
            ("handle_left.v", k.handle_left.y),
            ("handle_right.t", k.handle_right.x),
            ("handle_right.v", k.handle_right.y),
            ("back", k.params.back),
            ("amplitude", k.params.amplitude),
            ("period", k.params.period),
            ("v_left", k.pre_value.unwrap_or(0.0)),
        ];
        for (field, v) in checks {
            if !v.is_finite() {
                return Err(ChannelError::NonFinite { index, field });
            }
        }
        for (field, v) in
            [("tension", k.tcb.tension), ("continuity", k.tcb.continuity), ("bias", k.tcb.bias)]
        {
            if !v.is_finite() {
                return Err(ChannelError::NonFinite { index, field });
            }
        }
        if index > 0 {
            let prev = keys[index - 1].time;
            if k.time < prev {
                return Err(ChannelError::KeysNotSorted { index });
            }
            if k.time == prev {
                return Err(ChannelError::DuplicateTime { index, time: k.time });
            }
        }
    }
    for (side, e) in [("pre", options.pre), ("post", options.post)] {
        if let Extrapolation::Sloped(s) = e
            && !s.is_finite()
        {
            return Err(ChannelError::BadExtrapolation { side });
        }
        if e.cycle().is_some() && keys.len() < 2 {
            return Err(ChannelError::TooFewKeys {
                needed: 2,
                got: keys.len(),
                what: "cyclic extrapolation",
            });
        }
    }
    for (index, m) in options.modifiers.iter().enumerate() {
        m.validate().map_err(|(field, reason)| ChannelError::BadModifier {
            index,
            field,
            reason,
        })?;
        if matches!(m, Modifier::Cycles { .. }) && index == 0 && keys.len() < 2 {
            return Err(ChannelError::TooFewKeys {
                needed: 2,
                got: keys.len(),
                what: "the Cycles modifier",
            });
        }
    }
    let _ = HandleType::Free;
    Ok(())
}

/// Sequential evaluation with a cached segment: `eval(t)` costs O(1) when `t` is in the same
/// or the next segment as the previous call (playback, plotting), O(log n) otherwise.
#[derive(Clone, Debug)]
pub struct Cursor<'a> {
    ch: &'a Channel,
    seg: usize,
}

impl Cursor<'_> {
    /// The value at `t` (identical to [`Channel::eval`]).
    #[inline]
    pub fn eval(&mut self, t: f64) -> f64 {
        let ch = self.ch;
        if !ch.plain {
            return ch.eval_full(t).0;
        }
        let times = &ch.times;
        let n = times.len();
        if n < 2 || t <= times[0] || t >= times[n - 1] {
            return ch.extrapolate(t).0;
        }
        let mut s = self.seg;
        // SAFETY-free fast path: s < n − 1 always holds (seg is only set below).
        if !(times[s] <= t && t < times[s + 1]) {
            if s + 2 < n && times[s + 1] <= t && t < times[s + 2] {
                s += 1;
            } else {
                s = ch.find(t);
            }
            self.seg = s;
        }
        ch.segs[s].eval(t)
    }

    /// The channel.
    pub fn channel(&self) -> &Channel {
        self.ch
    }
}
