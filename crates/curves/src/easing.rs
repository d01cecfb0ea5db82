//! Easing: Robert Penner's families exactly as Blender 4.2 evaluates them (per-segment, with
//! Blender's `back`, `amplitude` and `period` parameters and its normalised expo and faded
//! elastic), plus normalised easing functions `[0, 1] → [0, 1]`: Parent's sine and
//! constant-acceleration (parabolic) ease-in/ease-out, smoothstep, CSS `cubic-bezier()` and
//! CSS `steps()`.
//!
//! Penner's functions use his parameter names: `t` time since the segment's first key (frames),
//! `b` begin value, `c` change of value, `d` duration (frames). Sources: Penner, *Robert
//! Penner's Easing Equations* (2001); Blender `BLI_easing.cc` (4.2); Parent §4.1 and
//! Appendix B.5 (sine and parabolic ease); CSS Easing Functions Level 1 (`cubic-bezier`,
//! `steps`).

use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;

use crate::dual::{Dual, Real};
use crate::kernels;

/// A Penner easing family (Blender's interpolation modes other than constant/linear/Bezier).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PennerFamily {
    /// Sinusoidal.
    Sine,
    /// Quadratic, `u²`.
    Quad,
    /// Cubic, `u³`.
    Cubic,
    /// Quartic, `u⁴`.
    Quart,
    /// Quintic, `u⁵`.
    Quint,
    /// Exponential (Blender's variant, normalised to hit both ends exactly).
    Expo,
    /// Circular.
    Circ,
    /// Overshoot by `back` ("anticipation").
    Back,
    /// Bouncing ball (Penner's constants 7.5625 and 2.75).
    Bounce,
    /// Damped oscillation with `amplitude` and `period` (Blender's variant).
    Elastic,
}

impl PennerFamily {
    /// Every family, in Blender's menu order.
    pub const ALL: [PennerFamily; 10] = [
        PennerFamily::Sine,
        PennerFamily::Quad,
        PennerFamily::Cubic,
        PennerFamily::Quart,
        PennerFamily::Quint,
        PennerFamily::Expo,
        PennerFamily::Circ,
        PennerFamily::Back,
        PennerFamily::Bounce,
        PennerFamily::Elastic,
    ];

    /// The Blender name (`"SINE"`, …, `"ELASTIC"`).
    pub fn blender_name(self) -> &'static str {
        match self {
            PennerFamily::Sine => "SINE",
            PennerFamily::Quad => "QUAD",
            PennerFamily::Cubic => "CUBIC",
            PennerFamily::Quart => "QUART",
            PennerFamily::Quint => "QUINT",
            PennerFamily::Expo => "EXPO",
            PennerFamily::Circ => "CIRC",
            PennerFamily::Back => "BACK",
            PennerFamily::Bounce => "BOUNCE",
            PennerFamily::Elastic => "ELASTIC",
        }
    }

    /// What Blender's `AUTO` easing means for this family: ease-in for the "slow start"
    /// families, ease-out for back, bounce and elastic.
    pub fn auto_mode(self) -> EaseMode {
        match self {
            PennerFamily::Back | PennerFamily::Bounce | PennerFamily::Elastic => EaseMode::Out,
            _ => EaseMode::In,
        }
    }
}

/// Which end of a segment the easing acts on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EaseMode {
    /// Blender's `AUTO`: [`PennerFamily::auto_mode`].
    #[default]
    Auto,
    /// Slow start (`EASE_IN`).
    In,
    /// Slow end (`EASE_OUT`).
    Out,
    /// Both (`EASE_IN_OUT`).
    InOut,
}

impl EaseMode {
    /// The Blender name (`"AUTO"`, `"EASE_IN"`, `"EASE_OUT"`, `"EASE_IN_OUT"`).
    pub fn blender_name(self) -> &'static str {
        match self {
            EaseMode::Auto => "AUTO",
            EaseMode::In => "EASE_IN",
            EaseMode::Out => "EASE_OUT",
            EaseMode::InOut => "EASE_IN_OUT",
        }
    }
}

/// The per-key shape parameters of the back and elastic families (Blender's key fields).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PennerParams {
    /// Overshoot of [`PennerFamily::Back`] (Penner's `s`; Blender's new-key default 1.70158).
    pub back: f64,
    /// Amplitude of [`PennerFamily::Elastic`] (value units; Blender's default 0.8). Below
    /// `|c|` Blender fades the oscillation in, see [`penner`].
    pub amplitude: f64,
    /// Period of [`PennerFamily::Elastic`] in frames (Blender's default 4.1; 0 means
    /// `0.3·d`, or `0.45·d` for in-out).
    pub period: f64,
}

impl PennerParams {
    /// Blender's new-key defaults: back 1.70158, amplitude 0.8, period 4.1.
    pub const DEFAULT: PennerParams = PennerParams { back: 1.70158, amplitude: 0.8, period: 4.1 };
}

impl Default for PennerParams {
    fn default() -> Self {
        PennerParams::DEFAULT
    }
}

/// Penner's easing as Blender 4.2 evaluates it: the value at time `t` frames into a segment
/// that starts at value `b`, changes by `c` and lasts `d` frames.
///
/// ```text
/// back in:      c·u²((s+1)u − s) + b                     u = t/d
/// back out:     c·(w²((s+1)w + s) + 1) + b               w = u − 1
/// back in-out:  the above halves with s·1.525
/// expo in:      c·(2^{10(u−1)} − m)/(1 − m) + b          m = 2^−10  (Blender: exact ends)
/// expo out:     c·(1 − (2^{−10u} − m)/(1 − m)) + b
/// elastic:      Penner's, with p = 0 → 0.3·d (0.45·d in-out); when amplitude < |c| the
///               oscillation is scaled by f = amplitude/|c| and f fades to 1 within |s| frames
///               of the large swing (Blender's `elastic_blend`), so the curve stays continuous.
/// ```
///
/// Erratum to Penner's elastic (kept, as Blender keeps it): the oscillation term is
/// `amplitude·2^{−10}·sin(…)` at the far end, not 0, so the curve reaches `b + c` only exactly
/// at the end (a jump of up to ~1e-3·max(amplitude, |c|)).
///
/// Bounce uses 7.5625 and the breakpoints 1/2.75, 2/2.75, 2.5/2.75; bounce-in is
/// `c − out(d − t) + b`. Everything else is Penner's original. `d` must be positive (the
/// channel never calls this for an empty segment).
pub fn penner(
    family: PennerFamily,
    mode: EaseMode,
    t: f64,
    b: f64,
    c: f64,
    d: f64,
    p: &PennerParams,
) -> f64 {
    penner_generic(family, mode, t, b, c, d, p)
}

/// [`penner`] and its derivative with respect to `t` (value per frame), exact (forward-mode
/// automatic differentiation of the same formula).
pub fn penner_with_deriv(
    family: PennerFamily,
    mode: EaseMode,
    t: f64,
    b: f64,
    c: f64,
    d: f64,
    p: &PennerParams,
) -> (f64, f64) {
    let r = penner_generic(family, mode, Dual::var(t), b, c, d, p);
    (r.re, r.du)
}

fn penner_generic<R: Real>(
    family: PennerFamily,
    mode: EaseMode,
    t: R,
    b: f64,
    c: f64,
    d: f64,
    p: &PennerParams,
) -> R {
    use EaseMode::*;
    use PennerFamily::*;
    let mode = if mode == Auto { family.auto_mode() } else { mode };
    match (family, mode) {
        (Sine, In) => -(R::cst(c) * (t / d * FRAC_PI_2).cos()) + c + b,
        (Sine, Out) => (t / d * FRAC_PI_2).sin() * c + b,
        (Sine, _) => ((t * PI / d).cos() - 1.0) * (-c / 2.0) + b,
        (Quad, m) => poly(2, m, t, b, c, d),
        (Cubic, m) => poly(3, m, t, b, c, d),
        (Quart, m) => poly(4, m, t, b, c, d),
        (Quint, m) => poly(5, m, t, b, c, d),
        (Expo, In) => expo_in(t, b, c, d),
        (Expo, Out) => expo_out(t, b, c, d),
        (Expo, _) => {
            let h = d * 0.5;
            if t.re() == 0.0 {
                R::cst(b)
            } else if t.re() < h {
                expo_in(t, b, c * 0.5, h)
            } else {
                expo_out(t - h, b + c * 0.5, c * 0.5, h)
            }
        }
        (Circ, In) => {
            let u = t / d;
            -(R::cst(c) * (sqrt0(-(u * u) + 1.0) - 1.0)) + b
        }
        (Circ, Out) => {
            let u = t / d - 1.0;
            sqrt0(-(u * u) + 1.0) * c + b
        }
        (Circ, _) => {
            let u = t / (d / 2.0);
            if u.re() < 1.0 {
                (sqrt0(-(u * u) + 1.0) - 1.0) * (-c / 2.0) + b
            } else {
                let u = u - 2.0;
                (sqrt0(-(u * u) + 1.0) + 1.0) * (c / 2.0) + b
            }
        }
        (Back, In) => {
            let s = p.back;
            let u = t / d;
            u * u * (u * (s + 1.0) - s) * c + b
        }
        (Back, Out) => {
            let s = p.back;
            let w = t / d - 1.0;
            (w * w * (w * (s + 1.0) + s) + 1.0) * c + b
        }
        (Back, _) => {
            let s = p.back * 1.525;
            let u = t / (d / 2.0);
            if u.re() < 1.0 {
                u * u * (u * (s + 1.0) - s) * (c / 2.0) + b
            } else {
                let u = u - 2.0;
                (u * u * (u * (s + 1.0) + s) + 2.0) * (c / 2.0) + b
            }
        }
        (Bounce, In) => bounce_in(t, b, c, d),
        (Bounce, Out) => bounce_out(t, b, c, d),
        (Bounce, _) => {
            if t.re() < d / 2.0 {
                bounce_in(t * 2.0, 0.0, c, d) * 0.5 + b
            } else {
                bounce_out(t * 2.0 - d, 0.0, c, d) * 0.5 + c * 0.5 + b
            }
        }
        (Elastic, In) => elastic_in(t, b, c, d, p.amplitude, p.period),
        (Elastic, Out) => elastic_out(t, b, c, d, p.amplitude, p.period),
        (Elastic, _) => elastic_in_out(t, b, c, d, p.amplitude, p.period),
    }
}

fn sqrt0<R: Real>(x: R) -> R {
    if x.re() <= 0.0 { R::cst(0.0) } else { x.sqrt() }
}

fn poly<R: Real>(n: i32, mode: EaseMode, t: R, b: f64, c: f64, d: f64) -> R {
    match mode {
        EaseMode::In => (t / d).powi(n) * c + b,
        EaseMode::Out => {
            let u = t / d - 1.0;
            if n % 2 == 1 { (u.powi(n) + 1.0) * c + b } else { -((u.powi(n) - 1.0) * c) + b }
        }
        _ => {
            let u = t / (d / 2.0);
            if u.re() < 1.0 {
                u.powi(n) * (c / 2.0) + b
            } else {
                let u = u - 2.0;
                if n % 2 == 1 {
                    (u.powi(n) + 2.0) * (c / 2.0) + b
                } else {
                    -((u.powi(n) - 2.0) * (c / 2.0)) + b
                }
            }
        }
    }
}

const POW_MIN: f64 = 0.0009765625; // 2^-10
const POW_SCALE: f64 = 1.0 / (1.0 - POW_MIN);

fn expo_in<R: Real>(t: R, b: f64, c: f64, d: f64) -> R {
    if t.re() == 0.0 {
        return R::cst(b);
    }
    (((t / d - 1.0) * 10.0).exp2() - POW_MIN) * (c * POW_SCALE) + b
}

fn expo_out<R: Real>(t: R, b: f64, c: f64, d: f64) -> R {
    if t.re() == 0.0 {
        return R::cst(b);
    }
    -(((t * -10.0 / d).exp2() - POW_MIN) * POW_SCALE - 1.0) * c + b
}

fn bounce_out<R: Real>(t: R, b: f64, c: f64, d: f64) -> R {
    let u = t / d;
    let (shift, add) = if u.re() < 1.0 / 2.75 {
        (0.0, 0.0)
    } else if u.re() < 2.0 / 2.75 {
        (1.5 / 2.75, 0.75)
    } else if u.re() < 2.5 / 2.75 {
        (2.25 / 2.75, 0.9375)
    } else {
        (2.625 / 2.75, 0.984375)
    };
    let u = u - shift;
    (u * u * 7.5625 + add) * c + b
}

fn bounce_in<R: Real>(t: R, b: f64, c: f64, d: f64) -> R {
    -bounce_out(-t + d, 0.0, c, d) + c + b
}

/// Blender's `elastic_blend`: fades the oscillation in when the amplitude is below `|c|`.
fn elastic_blend<R: Real>(t: R, c: f64, d: f64, amp: f64, s: f64, f: f64) -> R {
    if c == 0.0 {
        return R::cst(f);
    }
    let ts = s.abs();
    let f = if amp != 0.0 { f * amp / c.abs() } else { 0.0 };
    let td = (t * d).abs();
    if td.re() < ts {
        let l = td / ts;
        l * f - l + 1.0
    } else {
        R::cst(f)
    }
}

/// Returns `(fade, amplitude, period, phase)`.
fn elastic_setup<R: Real>(
    t: R,
    c: f64,
    d: f64,
    amp: f64,
    per: f64,
    per_default: f64,
) -> (R, f64, f64, f64) {
    let per = if per == 0.0 { d * per_default } else { per };
    if amp == 0.0 || amp < c.abs() {
        let s = per / 4.0;
        let f = elastic_blend(t, c, d, amp, s, 1.0);
        (f, c, per, s)
    } else {
        let s = per / (2.0 * PI) * (c / amp).asin();
        (R::cst(1.0), amp, per, s)
    }
}

fn elastic_in<R: Real>(t: R, b: f64, c: f64, d: f64, amp: f64, per: f64) -> R {
    if t.re() == 0.0 {
        return R::cst(b);
    }
    let u = t / d;
    if u.re() == 1.0 {
        return R::cst(b + c);
    }
    let u = u - 1.0;
    let (f, amp, per, s) = elastic_setup(u, c, d, amp, per, 0.3);
    -(f * (u * 10.0).exp2() * ((u * d - s) * (2.0 * PI / per)).sin() * amp) + b
}

fn elastic_out<R: Real>(t: R, b: f64, c: f64, d: f64, amp: f64, per: f64) -> R {
    if t.re() == 0.0 {
        return R::cst(b);
    }
    let u = t / d;
    if u.re() == 1.0 {
        return R::cst(b + c);
    }
    let u = -u;
    let (f, amp, per, s) = elastic_setup(u, c, d, amp, per, 0.3);
    f * (u * 10.0).exp2() * ((u * d - s) * (2.0 * PI / per)).sin() * amp + c + b
}

fn elastic_in_out<R: Real>(t: R, b: f64, c: f64, d: f64, amp: f64, per: f64) -> R {
    if t.re() == 0.0 {
        return R::cst(b);
    }
    let u = t / (d / 2.0);
    if u.re() == 2.0 {
        return R::cst(b + c);
    }
    let u = u - 1.0;
    let (f, amp, per, s) = elastic_setup(u, c, d, amp, per, 0.45);
    if u.re() < 0.0 {
        f * (u * 10.0).exp2() * ((u * d - s) * (2.0 * PI / per)).sin() * (amp * -0.5) + b
    } else {
        let u = -u;
        f * (u * 10.0).exp2() * ((u * d - s) * (2.0 * PI / per)).sin() * (amp * 0.5) + c + b
    }
}

/// Where the jumps of a CSS `steps()` easing are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum JumpTerm {
    /// `jump-start` (`start`): the first jump is at `u = 0`.
    Start,
    /// `jump-end` (`end`, the CSS default): the last jump is at `u = 1`.
    #[default]
    End,
    /// `jump-none`: no jump at either end, `n − 1` jumps inside (needs `n ≥ 2`).
    None,
    /// `jump-both`: jumps at both ends, `n + 1` levels.
    Both,
}

/// Why an [`Ease`] is invalid.
#[derive(Clone, Debug, PartialEq)]
pub enum EaseError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// The parameter's name.
        field: &'static str,
    },
    /// A parameter is outside its range.
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        range: &'static str,
    },
}

impl fmt::Display for EaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EaseError::NonFinite { field } => {
                write!(f, "easing parameter `{field}` is NaN or infinite")
            }
            EaseError::OutOfRange { field, value, range } => {
                write!(f, "easing parameter `{field}` = {value} is outside {range}")
            }
        }
    }
}

impl std::error::Error for EaseError {}

/// A normalised easing function `e: [0, 1] → ℝ` with `e(0) = 0` and `e(1) = 1` (back and
/// elastic overshoot in between). Use it to remap the parameter of any interpolation
/// (distance-time curves, Parent §4.1 "ease-in/ease-out").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ease {
    /// `e(u) = u`.
    Linear,
    /// A Penner family with `b = 0`, `c = 1`, `d = 1` (so `period`, in units of the whole
    /// ease, should be given as a fraction, e.g. 0.3).
    Penner(PennerFamily, EaseMode, PennerParams),
    /// Parent's sinusoidal ease-in/ease-out (Appendix B.5): sine arcs on `[0, k1]` and
    /// `[k2, 1]`, constant speed in between; `0 ≤ k1 ≤ k2 ≤ 1`.
    SineInOut {
        /// End of the acceleration arc.
        k1: f64,
        /// Start of the deceleration arc.
        k2: f64,
    },
    /// Parent's constant-acceleration (parabolic) ease-in/ease-out: constant acceleration on
    /// `[0, t1]`, constant speed, constant deceleration on `[t2, 1]`; `0 ≤ t1 ≤ t2 ≤ 1`.
    Parabolic {
        /// End of the acceleration phase.
        t1: f64,
        /// Start of the deceleration phase.
        t2: f64,
    },
    /// `3u² − 2u³`.
    Smoothstep,
    /// `6u⁵ − 15u⁴ + 10u³`.
    Smootherstep,
    /// CSS `cubic-bezier(x1, y1, x2, y2)`: the Bezier from (0, 0) to (1, 1) with inner control
    /// points (x1, y1) and (x2, y2), `x1, x2 ∈ [0, 1]`, solved for `x(s) = u`.
    CubicBezier {
        /// First control point's x (time), in [0, 1].
        x1: f64,
        /// First control point's y (progress).
        y1: f64,
        /// Second control point's x, in [0, 1].
        x2: f64,
        /// Second control point's y.
        y2: f64,
    },
    /// CSS `steps(n, jump)`.
    Steps {
        /// Number of intervals (≥ 1; ≥ 2 for [`JumpTerm::None`]).
        n: u32,
        /// Where the jumps are.
        jump: JumpTerm,
    },
}

impl Ease {
    /// CSS `ease`: `cubic-bezier(0.25, 0.1, 0.25, 1)`.
    pub const CSS_EASE: Ease = Ease::CubicBezier { x1: 0.25, y1: 0.1, x2: 0.25, y2: 1.0 };
    /// CSS `ease-in`: `cubic-bezier(0.42, 0, 1, 1)`.
    pub const CSS_EASE_IN: Ease = Ease::CubicBezier { x1: 0.42, y1: 0.0, x2: 1.0, y2: 1.0 };
    /// CSS `ease-out`: `cubic-bezier(0, 0, 0.58, 1)`.
    pub const CSS_EASE_OUT: Ease = Ease::CubicBezier { x1: 0.0, y1: 0.0, x2: 0.58, y2: 1.0 };
    /// CSS `ease-in-out`: `cubic-bezier(0.42, 0, 0.58, 1)`.
    pub const CSS_EASE_IN_OUT: Ease = Ease::CubicBezier { x1: 0.42, y1: 0.0, x2: 0.58, y2: 1.0 };

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), EaseError> {
        fn fin(field: &'static str, v: f64) -> Result<(), EaseError> {
            if v.is_finite() { Ok(()) } else { Err(EaseError::NonFinite { field }) }
        }
        fn unit(field: &'static str, v: f64) -> Result<(), EaseError> {
            fin(field, v)?;
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(EaseError::OutOfRange { field, value: v, range: "[0, 1]" })
            }
        }
        match *self {
            Ease::Linear | Ease::Smoothstep | Ease::Smootherstep => Ok(()),
            Ease::Penner(_, _, p) => {
                fin("back", p.back)?;
                fin("amplitude", p.amplitude)?;
                fin("period", p.period)
            }
            Ease::SineInOut { k1, k2 } => {
                unit("k1", k1)?;
                unit("k2", k2)?;
                if k2 < k1 {
                    return Err(EaseError::OutOfRange { field: "k2", value: k2, range: "[k1, 1]" });
                }
                Ok(())
            }
            Ease::Parabolic { t1, t2 } => {
                unit("t1", t1)?;
                unit("t2", t2)?;
                if t2 < t1 {
                    return Err(EaseError::OutOfRange { field: "t2", value: t2, range: "[t1, 1]" });
                }
                Ok(())
            }
            Ease::CubicBezier { x1, y1, x2, y2 } => {
                unit("x1", x1)?;
                unit("x2", x2)?;
                fin("y1", y1)?;
                fin("y2", y2)
            }
            Ease::Steps { n, jump } => {
                let min = if jump == JumpTerm::None { 2 } else { 1 };
                if n < min {
                    return Err(EaseError::OutOfRange {
                        field: "n",
                        value: f64::from(n),
                        range: if min == 2 { "[2, ∞) for jump-none" } else { "[1, ∞)" },
                    });
                }
                Ok(())
            }
        }
    }

    /// `e(u)`. `u` is clamped to `[0, 1]`. Invalid parameters (see [`Ease::validate`]) give
    /// unspecified but finite-or-NaN results, never a panic.
    pub fn apply(&self, u: f64) -> f64 {
        self.apply_generic(u.clamp(0.0, 1.0))
    }

    /// `e(u)` and `e′(u)` (exact derivative; piecewise functions use the right derivative at
    /// their breakpoints, and [`Ease::Steps`] has derivative 0).
    pub fn apply_with_deriv(&self, u: f64) -> (f64, f64) {
        let u = u.clamp(0.0, 1.0);
        if let Ease::CubicBezier { x1, y1, x2, y2 } = *self {
            let s = kernels::bezier_solve_x([0.0, x1, x2, 1.0], u);
            let dy = kernels::bezier_deriv(0.0, y1, y2, 1.0, s);
            let dx = kernels::bezier_deriv(0.0, x1, x2, 1.0, s);
            let y = kernels::bezier(0.0, y1, y2, 1.0, s);
            return (y, if dx > 0.0 { dy / dx } else { 0.0 });
        }
        let r = self.apply_generic(Dual::var(u));
        (r.re, r.du)
    }

    fn apply_generic<R: Real>(&self, u: R) -> R {
        match *self {
            Ease::Linear => u,
            Ease::Penner(fam, mode, p) => penner_generic(fam, mode, u, 0.0, 1.0, 1.0, &p),
            Ease::Smoothstep => u * u * (u * -2.0 + 3.0),
            Ease::Smootherstep => u * u * u * (u * (u * 6.0 - 15.0) + 10.0),
            Ease::SineInOut { k1, k2 } => {
                let two_pi = 2.0 / PI;
                let f = k1 * two_pi + k2 - k1 + (1.0 - k2) * two_pi;
                let ur = u.re();
                let s = if ur < k1 {
                    (((u / k1) * FRAC_PI_2 - FRAC_PI_2).sin() + 1.0) * (k1 * two_pi)
                } else if ur < k2 || k2 >= 1.0 {
                    u + (k1 * two_pi - k1)
                } else {
                    (((u - k2) / (1.0 - k2)) * FRAC_PI_2).sin() * ((1.0 - k2) * two_pi)
                        + (k1 * two_pi + k2 - k1)
                };
                if f > 0.0 { s / f } else { u }
            }
            Ease::Parabolic { t1, t2 } => {
                let v0 = 2.0 / (1.0 + t2 - t1);
                let ur = u.re();
                if ur < t1 {
                    u * u * (v0 / (2.0 * t1))
                } else if ur < t2 || t2 >= 1.0 {
                    (u - t1) * v0 + v0 * t1 / 2.0
                } else {
                    let w = u - t2;
                    (-(w * (v0 / (1.0 - t2))) * 0.5 + v0) * w + (v0 * t1 / 2.0 + v0 * (t2 - t1))
                }
            }
            Ease::CubicBezier { x1, y1, x2, y2 } => {
                let s = kernels::bezier_solve_x([0.0, x1, x2, 1.0], u.re());
                R::cst(kernels::bezier(0.0, y1, y2, 1.0, s))
            }
            Ease::Steps { n, jump } => R::cst(steps(u.re(), n, jump)),
        }
    }
}

/// CSS Easing Level 1 §2.3 "step easing", without the before flag.
fn steps(u: f64, n: u32, jump: JumpTerm) -> f64 {
    let n = f64::from(n.max(1));
    let mut step = (u * n).floor();
    if matches!(jump, JumpTerm::Start | JumpTerm::Both) {
        step += 1.0;
    }
    if u >= 0.0 && step < 0.0 {
        step = 0.0;
    }
    let jumps = match jump {
        JumpTerm::Start | JumpTerm::End => n,
        JumpTerm::None => (n - 1.0).max(1.0),
        JumpTerm::Both => n + 1.0,
    };
    step.min(jumps) / jumps
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    const P: PennerParams = PennerParams::DEFAULT;

    #[test]
    fn penner_hits_both_ends() {
        for fam in PennerFamily::ALL {
            for mode in [EaseMode::In, EaseMode::Out, EaseMode::InOut] {
                let v0 = penner(fam, mode, 0.0, 2.0, 3.0, 10.0, &P);
                let v1 = penner(fam, mode, 10.0, 2.0, 3.0, 10.0, &P);
                assert_close!(v0, 2.0, 1e-12, "{fam:?} {mode:?} start");
                assert_close!(v1, 5.0, 1e-12, "{fam:?} {mode:?} end");
            }
        }
    }

    #[test]
    fn penner_closed_forms() {
        assert_close!(
            penner(PennerFamily::Quad, EaseMode::In, 5.0, 0.0, 1.0, 10.0, &P),
            0.25,
            1e-15
        );
        assert_close!(
            penner(PennerFamily::Cubic, EaseMode::Out, 5.0, 0.0, 1.0, 10.0, &P),
            0.875,
            1e-15
        );
        assert_close!(
            penner(PennerFamily::Sine, EaseMode::InOut, 5.0, 0.0, 1.0, 10.0, &P),
            0.5,
            1e-15
        );
        // Blender's normalised expo: (2^{-5} − 2^{-10}) / (1 − 2^{-10}) at u = 1/2.
        let e = (2f64.powi(-5) - 2f64.powi(-10)) / (1.0 - 2f64.powi(-10));
        assert_close!(penner(PennerFamily::Expo, EaseMode::In, 5.0, 0.0, 1.0, 10.0, &P), e, 1e-15);
    }

    #[test]
    fn penner_derivative_matches_finite_difference() {
        let p = PennerParams { back: 2.0, amplitude: 0.3, period: 2.0 };
        for fam in PennerFamily::ALL {
            for mode in [EaseMode::In, EaseMode::Out, EaseMode::InOut] {
                for &t in &[1.3, 3.7, 6.1, 8.9] {
                    let (v, dv) = penner_with_deriv(fam, mode, t, 1.0, 4.0, 10.0, &p);
                    let h = 1e-6;
                    let fd = (penner(fam, mode, t + h, 1.0, 4.0, 10.0, &p)
                        - penner(fam, mode, t - h, 1.0, 4.0, 10.0, &p))
                        / (2.0 * h);
                    assert_close!(v, penner(fam, mode, t, 1.0, 4.0, 10.0, &p), 1e-14);
                    assert_close!(dv, fd, 1e-5 * (1.0 + fd.abs()), "{fam:?} {mode:?} t={t}");
                }
            }
        }
    }

    #[test]
    fn bounce_breakpoints_are_continuous() {
        for u in [1.0 / 2.75, 2.0 / 2.75, 2.5 / 2.75] {
            let a = penner(PennerFamily::Bounce, EaseMode::Out, u - 1e-12, 0.0, 1.0, 1.0, &P);
            let b = penner(PennerFamily::Bounce, EaseMode::Out, u + 1e-12, 0.0, 1.0, 1.0, &P);
            assert_close!(a, b, 1e-9);
        }
    }

    #[test]
    fn sine_and_parabolic_ease_are_monotone_and_exact_at_ends() {
        for e in [Ease::SineInOut { k1: 0.2, k2: 0.7 }, Ease::Parabolic { t1: 0.3, t2: 0.6 }] {
            e.validate().unwrap();
            assert_close!(e.apply(0.0), 0.0, 1e-15);
            assert_close!(e.apply(1.0), 1.0, 1e-12);
            let mut prev = 0.0;
            for i in 1..=1000 {
                let v = e.apply(f64::from(i) / 1000.0);
                assert!(v >= prev - 1e-15, "{e:?} not monotone at {i}");
                prev = v;
            }
            // Continuity at the phase changes.
            for u in [0.2, 0.3, 0.6, 0.7] {
                assert_close!(e.apply(u - 1e-10), e.apply(u + 1e-10), 1e-8);
            }
        }
        // Parabolic: constant acceleration a = v0/t1 in the first phase.
        let (t1, t2) = (0.25, 0.75);
        let v0 = 2.0 / (1.0 + t2 - t1);
        let e = Ease::Parabolic { t1, t2 };
        assert_close!(e.apply(0.1), v0 * 0.01 / (2.0 * t1), 1e-15);
        assert_close!(e.apply_with_deriv(0.5).1, v0, 1e-12);
    }

    #[test]
    fn css_cubic_bezier_and_steps() {
        // ease-in-out is symmetric: e(1 − u) = 1 − e(u).
        let e = Ease::CSS_EASE_IN_OUT;
        for u in [0.1, 0.3, 0.45] {
            assert_close!(e.apply(1.0 - u), 1.0 - e.apply(u), 1e-12);
        }
        assert_close!(e.apply(0.5), 0.5, 1e-12);
        let (v, dv) =
            Ease::CubicBezier { x1: 1.0 / 3.0, y1: 1.0 / 3.0, x2: 2.0 / 3.0, y2: 2.0 / 3.0 }
                .apply_with_deriv(0.37);
        assert_close!(v, 0.37, 1e-12);
        assert_close!(dv, 1.0, 1e-9);
        let s = |n, jump, u| Ease::Steps { n, jump }.apply(u);
        assert_eq!(s(4, JumpTerm::End, 0.3), 0.25);
        assert_eq!(s(4, JumpTerm::Start, 0.3), 0.5);
        assert_eq!(s(4, JumpTerm::Both, 0.3), 0.4);
        assert_eq!(s(4, JumpTerm::None, 0.3), 1.0 / 3.0);
        assert_eq!(s(4, JumpTerm::End, 1.0), 1.0);
        assert!(Ease::Steps { n: 1, jump: JumpTerm::None }.validate().is_err());
    }
}
