//! [`Key`]: one key of a channel, with Blender's per-key fields (interpolation of the segment
//! that starts here, easing, back/amplitude/period, two 2D handles and their types) plus the
//! fields Blender lacks (a left value for dual-valued keys, TCB parameters).

use geom::DVec2;

use crate::easing::{EaseMode, PennerFamily, PennerParams};

/// How the segment that **starts** at a key is interpolated (Blender: the key's
/// `interpolation`; Maya: the out-tangent's step types; USD: `nextInterp`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Hold this key's value until the next key (Blender `CONSTANT`, Maya step, USD held).
    Constant,
    /// Jump to the next key's value right after this key (Maya step-next).
    ConstantNext,
    /// Straight line to the next key.
    Linear,
    /// Cubic Bezier with 2D (time, value) handles; with handles at ⅓ of the interval this is
    /// a Hermite segment (Maya non-weighted, glTF CUBICSPLINE).
    #[default]
    Bezier,
    /// A Penner easing from this key's value to the next, with the key's [`EaseMode`] and
    /// [`PennerParams`].
    Ease(PennerFamily),
}

impl Interpolation {
    /// The Blender name (`"CONSTANT"`, `"LINEAR"`, `"BEZIER"`, `"SINE"`, …); step-next, which
    /// Blender lacks, is `"CONSTANT_NEXT"`.
    pub fn blender_name(self) -> &'static str {
        match self {
            Interpolation::Constant => "CONSTANT",
            Interpolation::ConstantNext => "CONSTANT_NEXT",
            Interpolation::Linear => "LINEAR",
            Interpolation::Bezier => "BEZIER",
            Interpolation::Ease(f) => f.blender_name(),
        }
    }

    /// Parses a Blender name (case-sensitive, as in Blender's RNA).
    pub fn from_blender_name(name: &str) -> Option<Interpolation> {
        Some(match name {
            "CONSTANT" => Interpolation::Constant,
            "CONSTANT_NEXT" => Interpolation::ConstantNext,
            "LINEAR" => Interpolation::Linear,
            "BEZIER" => Interpolation::Bezier,
            _ => Interpolation::Ease(*PennerFamily::ALL.iter().find(|f| f.blender_name() == name)?),
        })
    }
}

/// How a handle (tangent) of a key is determined.
///
/// Blender's five types come first; the Maya tangent types follow (Maya "linear" is
/// [`HandleType::Vector`], "fixed" is [`HandleType::Free`], "step"/"step next" are the
/// segment interpolations [`Interpolation::Constant`]/[`Interpolation::ConstantNext`]); then
/// Kochanek–Bartels and Fritsch–Carlson. All non-Blender types are computed per key before
/// Blender's passes and then behave like `Free` handles in them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HandleType {
    /// Stored as given.
    Free,
    /// Kept collinear with the other handle, pointing away from it (Blender `ALIGNED`).
    Aligned,
    /// Points a third of the way to the neighbouring key (Blender `VECTOR`, Maya linear).
    Vector,
    /// Blender `AUTO`: smooth, from the neighbours (classic rule or the
    /// continuous-acceleration solve, see [`crate::AutoSmoothing`]).
    Auto,
    /// Blender `AUTO_CLAMPED`: like `Auto` but never overshooting the neighbours' values; flat
    /// at extrema (Blender's new-key default).
    #[default]
    AutoClamped,
    /// Maya spline: slope `(y_{i+1} − y_{i−1})/(t_{i+1} − t_{i−1})`, toward the neighbour at
    /// end keys (this is non-uniform Catmull-Rom on times).
    Spline,
    /// Maya clamped: spline, but flat on a side whose neighbour's value differs by ≤ 0.05.
    Clamped,
    /// Maya plateau: flat at extrema and end keys, spline elsewhere unless its ⅓ control
    /// point would pass a neighbour's value.
    Plateau,
    /// Maya flat: slope 0.
    Flat,
    /// Maya auto (`AnimX` `autoTangent`, "Auto Span (Legacy)"): flat at ends and extrema,
    /// otherwise the chord slope clamped by three times each adjacent secant.
    MayaAuto,
    /// Kochanek–Bartels with the key's [`Tcb`] parameters (all zero: Catmull-Rom; tension
    /// only: cardinal), time-adjusted for uneven spacing (Kochanek & Bartels 1984, Eq. 12).
    Tcb,
    /// Fritsch–Carlson monotone cubic slope (over the run of keys that use it).
    Monotone,
}

impl HandleType {
    /// The name used in curve JSON: Blender's for its five types (`"FREE"`, `"ALIGNED"`,
    /// `"VECTOR"`, `"AUTO"`, `"AUTO_CLAMPED"`), then `"SPLINE"`, `"CLAMPED"`, `"PLATEAU"`,
    /// `"FLAT"`, `"MAYA_AUTO"`, `"TCB"`, `"MONOTONE"`.
    pub fn name(self) -> &'static str {
        match self {
            HandleType::Free => "FREE",
            HandleType::Aligned => "ALIGNED",
            HandleType::Vector => "VECTOR",
            HandleType::Auto => "AUTO",
            HandleType::AutoClamped => "AUTO_CLAMPED",
            HandleType::Spline => "SPLINE",
            HandleType::Clamped => "CLAMPED",
            HandleType::Plateau => "PLATEAU",
            HandleType::Flat => "FLAT",
            HandleType::MayaAuto => "MAYA_AUTO",
            HandleType::Tcb => "TCB",
            HandleType::Monotone => "MONOTONE",
        }
    }

    /// Every handle type.
    pub const ALL: [HandleType; 12] = [
        HandleType::Free,
        HandleType::Aligned,
        HandleType::Vector,
        HandleType::Auto,
        HandleType::AutoClamped,
        HandleType::Spline,
        HandleType::Clamped,
        HandleType::Plateau,
        HandleType::Flat,
        HandleType::MayaAuto,
        HandleType::Tcb,
        HandleType::Monotone,
    ];

    /// Parses [`HandleType::name`]; also accepts the Maya names `"LINEAR"` (= `VECTOR`) and
    /// `"FIXED"` (= `FREE`).
    pub fn from_name(name: &str) -> Option<HandleType> {
        match name {
            "LINEAR" => Some(HandleType::Vector),
            "FIXED" => Some(HandleType::Free),
            _ => HandleType::ALL.iter().copied().find(|h| h.name() == name),
        }
    }

    /// Blender's `AUTO` or `AUTO_CLAMPED`.
    pub fn is_auto(self) -> bool {
        matches!(self, HandleType::Auto | HandleType::AutoClamped)
    }

    /// A non-Blender rule computed by the per-key tangent pass.
    pub(crate) fn is_rule(self) -> bool {
        matches!(
            self,
            HandleType::Spline
                | HandleType::Clamped
                | HandleType::Plateau
                | HandleType::Flat
                | HandleType::MayaAuto
                | HandleType::Tcb
                | HandleType::Monotone
        )
    }
}

/// Kochanek–Bartels parameters of a key, each in `[−1, 1]` (0 = Catmull-Rom).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tcb {
    /// Tension: +1 tight (zero tangents), −1 slack.
    pub tension: f64,
    /// Continuity: 0 smooth, ±1 corners.
    pub continuity: f64,
    /// Bias: +1 favours the incoming chord, −1 the outgoing one.
    pub bias: f64,
}

/// One key of a [`crate::Channel`]: a value at a time, and how the curve leaves and enters it.
///
/// Time is in frames, values in the channel's units. Handles are **absolute** `(time, value)`
/// points, as in Blender: the left handle shapes the segment ending at this key, the right one
/// the segment starting here. Handles of computed types (auto, vector, Maya, TCB, monotone)
/// are overwritten when the channel is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// Frame.
    pub time: f64,
    /// Value at and after `time`.
    pub value: f64,
    /// Value approached from the left, for a dual-valued key (USD): the curve jumps from
    /// `pre_value` to `value` exactly at `time`. The left handle is then relative to
    /// `(time, pre_value)`: it is stored as computed for `value` and shifted by
    /// `pre_value − value`.
    pub pre_value: Option<f64>,
    /// Interpolation of the segment starting here.
    pub interpolation: Interpolation,
    /// Easing of a Penner segment starting here.
    pub easing: EaseMode,
    /// Back/elastic parameters of a Penner segment starting here.
    pub params: PennerParams,
    /// Left handle, absolute `(frame, value)`.
    pub handle_left: DVec2,
    /// Right handle, absolute `(frame, value)`.
    pub handle_right: DVec2,
    /// How the left handle is determined.
    pub handle_left_type: HandleType,
    /// How the right handle is determined.
    pub handle_right_type: HandleType,
    /// Kochanek–Bartels parameters (used by [`HandleType::Tcb`]).
    pub tcb: Tcb,
}

impl Key {
    /// A key with Blender's new-key defaults: Bezier, auto-clamped handles (1 frame to each
    /// side until computed), back 1.70158, amplitude 0.8, period 4.1.
    pub fn new(time: f64, value: f64) -> Key {
        Key {
            time,
            value,
            pre_value: None,
            interpolation: Interpolation::Bezier,
            easing: EaseMode::Auto,
            params: PennerParams::DEFAULT,
            handle_left: DVec2::new(time - 1.0, value),
            handle_right: DVec2::new(time + 1.0, value),
            handle_left_type: HandleType::AutoClamped,
            handle_right_type: HandleType::AutoClamped,
            tcb: Tcb::default(),
        }
    }

    /// A key starting a linear segment.
    pub fn linear(time: f64, value: f64) -> Key {
        Key::new(time, value).with_interpolation(Interpolation::Linear)
    }

    /// A key starting a constant (held) segment.
    pub fn constant(time: f64, value: f64) -> Key {
        Key::new(time, value).with_interpolation(Interpolation::Constant)
    }

    /// This key with another interpolation.
    pub fn with_interpolation(mut self, interpolation: Interpolation) -> Key {
        self.interpolation = interpolation;
        self
    }

    /// This key with a Penner easing segment.
    pub fn with_ease(mut self, family: PennerFamily, mode: EaseMode) -> Key {
        self.interpolation = Interpolation::Ease(family);
        self.easing = mode;
        self
    }

    /// This key with other back/amplitude/period parameters.
    pub fn with_params(mut self, params: PennerParams) -> Key {
        self.params = params;
        self
    }

    /// This key with both handle types set.
    pub fn with_handle_types(mut self, left: HandleType, right: HandleType) -> Key {
        self.handle_left_type = left;
        self.handle_right_type = right;
        self
    }

    /// This key with both handles set to `FREE` at the given absolute positions.
    pub fn with_free_handles(mut self, left: DVec2, right: DVec2) -> Key {
        self.handle_left = left;
        self.handle_right = right;
        self.handle_left_type = HandleType::Free;
        self.handle_right_type = HandleType::Free;
        self
    }

    /// This key with the given absolute handle positions (types unchanged).
    pub fn with_handles(mut self, left: DVec2, right: DVec2) -> Key {
        self.handle_left = left;
        self.handle_right = right;
        self
    }

    /// This key with free handles of the given slopes (value per frame), each reaching `width`
    /// frames to its side (Maya "weighted" tangents; `width = Δt/3` gives Hermite).
    pub fn with_slopes(
        mut self,
        left_slope: f64,
        left_width: f64,
        right_slope: f64,
        right_width: f64,
    ) -> Key {
        self.handle_left = DVec2::new(self.time - left_width, self.value - left_slope * left_width);
        self.handle_right =
            DVec2::new(self.time + right_width, self.value + right_slope * right_width);
        self.handle_left_type = HandleType::Free;
        self.handle_right_type = HandleType::Free;
        self
    }

    /// This key made dual-valued: the curve arrives at `pre_value` and leaves from `value`.
    pub fn with_pre_value(mut self, pre_value: f64) -> Key {
        self.pre_value = Some(pre_value);
        self
    }

    /// This key with Kochanek–Bartels handles of the given parameters.
    pub fn with_tcb(mut self, tension: f64, continuity: f64, bias: f64) -> Key {
        self.tcb = Tcb { tension, continuity, bias };
        self.handle_left_type = HandleType::Tcb;
        self.handle_right_type = HandleType::Tcb;
        self
    }

    /// This key moved to another value together with its handles (Blender's
    /// `BKE_fcurve_keyframe_move_value_with_handles`): handle times are kept, handle values
    /// shift by the same amount.
    pub fn moved_to_value(mut self, value: f64) -> Key {
        let d = value - self.value;
        self.value = value;
        self.handle_left.y += d;
        self.handle_right.y += d;
        self.pre_value = self.pre_value.map(|p| p + d);
        self
    }

    /// The point `(time, value)`.
    pub fn point(&self) -> DVec2 {
        DVec2::new(self.time, self.value)
    }

    /// Slope of the left handle (value per frame), 0 for a zero-width handle.
    pub fn left_slope(&self) -> f64 {
        let w = self.time - self.handle_left.x;
        if w > 0.0 { (self.value - self.handle_left.y) / w } else { 0.0 }
    }

    /// Slope of the right handle (value per frame), 0 for a zero-width handle.
    pub fn right_slope(&self) -> f64 {
        let w = self.handle_right.x - self.time;
        if w > 0.0 { (self.handle_right.y - self.value) / w } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for h in HandleType::ALL {
            assert_eq!(HandleType::from_name(h.name()), Some(h));
        }
        for f in PennerFamily::ALL {
            let i = Interpolation::Ease(f);
            assert_eq!(Interpolation::from_blender_name(i.blender_name()), Some(i));
        }
        assert_eq!(Interpolation::from_blender_name("BEZIERR"), None);
        assert_eq!(HandleType::from_name("LINEAR"), Some(HandleType::Vector));
    }

    #[test]
    fn key_slopes() {
        let k = Key::new(10.0, 1.0).with_slopes(2.0, 3.0, -1.0, 1.5);
        assert_eq!(k.handle_left, DVec2::new(7.0, -5.0));
        assert!((k.left_slope() - 2.0).abs() < 1e-15);
        assert!((k.right_slope() + 1.0).abs() < 1e-15);
    }
}
