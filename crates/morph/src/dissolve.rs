//! Cross-dissolve: timing curves, locally varying rates and the blend (Parent §4.5.1, Eq. 4.9).
//!
//! The textbook writes `C = α C₁ + (1 − α) C₂` with α running from 1 to 0; here
//! `out = (1 − α) W_A + α W_B` with α running from 0 to 1 (`α_here = 1 − α_textbook`).
//! The warp fraction `s(t)` and the dissolve fraction `α(t)` are separate curves (as
//! `FantaMorph`'s shape and feature curves, or xmorph's `-mt`/`-dt`).

use std::fmt;
use std::sync::Arc;

use geom::{DVec2, Raster, linear_to_srgb, srgb_to_linear};

use crate::line::FeatureLine;
use crate::scan::{Isa, isa_dispatch};

/// A timing curve `[0, 1] → [0, 1]`; inputs are clamped to `[0, 1]`.
#[derive(Clone, Default)]
pub enum Curve {
    /// `c(t) = t`.
    #[default]
    Linear,
    /// `c(t) = t²(3 − 2t)`.
    Smoothstep,
    /// A logistic curve of steepness `k`, rescaled to pass through (0, 0) and (1, 1):
    /// `c(t) = (σ(k(t − ½)) − σ(−k/2)) / (σ(k/2) − σ(−k/2))`.
    Sigmoid(f64),
    /// `c(t) = t^g`.
    Power(f64),
    /// Any function, e.g. a key-framed channel of the curves crate; it is evaluated at the
    /// clamped `t` and its result is used as is.
    Custom(Arc<dyn Fn(f64) -> f64 + Send + Sync>),
}

impl fmt::Debug for Curve {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Curve::Linear => write!(f, "Linear"),
            Curve::Smoothstep => write!(f, "Smoothstep"),
            Curve::Sigmoid(k) => write!(f, "Sigmoid({k})"),
            Curve::Power(g) => write!(f, "Power({g})"),
            Curve::Custom(_) => write!(f, "Custom(..)"),
        }
    }
}

/// Why a curve description was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveError {
    /// The name is not one of `linear`, `smoothstep`, `sigmoid[:K]`, `power:G`.
    Unknown {
        /// The text given.
        text: String,
    },
    /// The parameter is missing, not a number, or out of range (`K > 0`, `G > 0`).
    BadParameter {
        /// The text given.
        text: String,
    },
}

impl fmt::Display for CurveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CurveError::Unknown { text } => write!(
                f,
                "unknown curve {text:?} (expected linear, smoothstep, sigmoid[:K] or power:G)"
            ),
            CurveError::BadParameter { text } => {
                write!(f, "curve {text:?}: parameter must be a positive number")
            }
        }
    }
}

impl std::error::Error for CurveError {}

impl Curve {
    /// Parses the reference scripts' syntax: `linear`, `smoothstep`, `sigmoid` (K = 8),
    /// `sigmoid:K`, `power:G`.
    pub fn parse(text: &str) -> Result<Curve, CurveError> {
        let t = text.trim();
        let param = |s: &str| -> Result<f64, CurveError> {
            match s.parse::<f64>() {
                Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
                _ => Err(CurveError::BadParameter { text: text.to_string() }),
            }
        };
        match t.split_once(':') {
            None if t == "linear" => Ok(Curve::Linear),
            None if t == "smoothstep" => Ok(Curve::Smoothstep),
            None if t == "sigmoid" => Ok(Curve::Sigmoid(8.0)),
            Some(("sigmoid", k)) => Ok(Curve::Sigmoid(param(k)?)),
            Some(("power", g)) => Ok(Curve::Power(param(g)?)),
            None if t == "power" => Err(CurveError::BadParameter { text: text.to_string() }),
            _ => Err(CurveError::Unknown { text: text.to_string() }),
        }
    }

    /// `c(clamp(t, 0, 1))`. Every built-in curve gives exactly 0 at `t ≤ 0` and exactly 1 at
    /// `t ≥ 1`.
    pub fn eval(&self, t: f64) -> f64 {
        let c = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        match self {
            Curve::Linear => c,
            Curve::Smoothstep => c * c * (3.0 - 2.0 * c),
            Curve::Sigmoid(k) => {
                if c == 0.0 || c == 1.0 {
                    return c;
                }
                let lo = 1.0 / (1.0 + (k * 0.5).exp());
                let hi = 1.0 / (1.0 + (-k * 0.5).exp());
                (1.0 / (1.0 + (-k * (c - 0.5)).exp()) - lo) / (hi - lo)
            }
            Curve::Power(g) => c.powf(*g),
            Curve::Custom(f) => f(c),
        }
    }
}

/// The colour space in which the images are dissolved, and how alpha enters.
///
/// The straight spaces lerp every channel, alpha included, on its own: what the references
/// (`beier_neely_ref.py`, `mesh_warp_ref.py`) do to the colour of an image with alpha, so a
/// morph's RGB is theirs whatever the alpha. The premultiplied ones weight each colour by its
/// alpha, so that transparent pixels do not bleed their colour into the mix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BlendSpace {
    /// Blend the sRGB-encoded values (what most tools do, and the references); straight alpha.
    #[default]
    Srgb,
    /// Decode to linear light, blend, encode again (physically a mix of light); straight alpha.
    Linear,
    /// [`Srgb`](BlendSpace::Srgb) with alpha-premultiplied colour.
    SrgbPremultiplied,
    /// [`Linear`](BlendSpace::Linear) with alpha-premultiplied colour.
    LinearPremultiplied,
}

impl BlendSpace {
    /// Blends in linear light.
    pub fn is_linear(self) -> bool {
        matches!(self, BlendSpace::Linear | BlendSpace::LinearPremultiplied)
    }

    /// Weights colour by alpha.
    pub fn is_premultiplied(self) -> bool {
        matches!(self, BlendSpace::SrgbPremultiplied | BlendSpace::LinearPremultiplied)
    }

    /// The same space with premultiplied (`true`) or straight alpha.
    pub fn with_premultiplied(self, premultiplied: bool) -> BlendSpace {
        match (self.is_linear(), premultiplied) {
            (false, false) => BlendSpace::Srgb,
            (true, false) => BlendSpace::Linear,
            (false, true) => BlendSpace::SrgbPremultiplied,
            (true, true) => BlendSpace::LinearPremultiplied,
        }
    }
}

/// A per-pixel dissolve delay (the "car front turns into a tiger head first" effect): a pixel
/// with delay `m ∈ [0, 1]` dissolves over `t ∈ [m·D, m·D + 1 − D]`, `D = max_delay`:
///
/// ```text
/// α(x, y, t) = curve((t − m(x, y)·D) / (1 − D))
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct DissolveMap {
    width: u32,
    height: u32,
    delay: Vec<f32>,
    max_delay: f64,
}

/// Why a dissolve map was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum DissolveError {
    /// The delay values do not cover `width × height` pixels.
    SizeMismatch {
        /// Pixels expected.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// `max_delay` is outside `[0, 1)`.
    BadMaxDelay {
        /// The value given.
        value: f64,
    },
    /// The number of per-feature delays differs from the number of lines.
    CountMismatch {
        /// Lines.
        lines: usize,
        /// Delays.
        delays: usize,
    },
    /// The dissolve map's size differs from the images'.
    MapSize {
        /// Map size.
        map: (u32, u32),
        /// Image size.
        image: (u32, u32),
    },
}

impl fmt::Display for DissolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DissolveError::SizeMismatch { expected, got } => {
                write!(f, "dissolve map has {got} values, {expected} expected")
            }
            DissolveError::BadMaxDelay { value } => {
                write!(f, "max_delay {value} must be in [0, 1)")
            }
            DissolveError::CountMismatch { lines, delays } => {
                write!(f, "{delays} per-feature delays given for {lines} lines")
            }
            DissolveError::MapSize { map, image } => write!(
                f,
                "dissolve map is {}×{} but the images are {}×{}",
                map.0, map.1, image.0, image.1
            ),
        }
    }
}

impl std::error::Error for DissolveError {}

impl DissolveMap {
    /// A map from delay values (row-major, one per pixel, clamped to `[0, 1]`).
    pub fn new(
        width: u32,
        height: u32,
        delay: Vec<f32>,
        max_delay: f64,
    ) -> Result<DissolveMap, DissolveError> {
        let expected = width as usize * height as usize;
        if delay.len() != expected {
            return Err(DissolveError::SizeMismatch { expected, got: delay.len() });
        }
        if !(0.0..1.0).contains(&max_delay) {
            return Err(DissolveError::BadMaxDelay { value: max_delay });
        }
        let delay =
            delay.into_iter().map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }).collect();
        Ok(DissolveMap { width, height, delay, max_delay })
    }

    /// A map from a grey image: the delay is the red channel (the references read an 8-bit
    /// grey PNG and divide by 255).
    pub fn from_grey(img: &Raster, max_delay: f64) -> Result<DissolveMap, DissolveError> {
        Self::new(img.width(), img.height(), img.pixels().iter().map(|p| p[0]).collect(), max_delay)
    }

    /// Per-feature rates: every line gets its own delay, and a pixel's delay is the
    /// Beier–Neely-weighted mean of the delays of the lines (`w = 1/(a + dist)^b`, lines in
    /// image coordinates).
    pub fn from_lines(
        width: u32,
        height: u32,
        lines: &[FeatureLine],
        delays: &[f64],
        a: f64,
        b: f64,
        max_delay: f64,
    ) -> Result<DissolveMap, DissolveError> {
        if lines.len() != delays.len() {
            return Err(DissolveError::CountMismatch { lines: lines.len(), delays: delays.len() });
        }
        let mut out = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let (mut sw, mut sd) = (0.0, 0.0);
                for (l, d) in lines.iter().zip(delays) {
                    let w = (a + l.distance_to(c)).max(1e-12).powf(-b);
                    sw += w;
                    sd += w * d;
                }
                out.push(if sw > 0.0 { (sd / sw) as f32 } else { 0.0 });
            }
        }
        Self::new(width, height, out, max_delay)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The delay of pixel `(x, y)` (row-major index `i`).
    pub fn delay(&self, i: usize) -> f32 {
        self.delay[i]
    }

    /// `D`.
    pub fn max_delay(&self) -> f64 {
        self.max_delay
    }
}

/// How the two warped images are combined.
#[derive(Clone, Debug, Default)]
pub struct Dissolve {
    /// `α(t)`.
    pub curve: Curve,
    /// Optional per-pixel delays.
    pub map: Option<DissolveMap>,
    /// sRGB or linear-light blending.
    pub space: BlendSpace,
}

impl Dissolve {
    /// The global `α(t)` (without a map).
    pub fn alpha(&self, t: f64) -> f64 {
        self.curve.eval(t)
    }

    /// Per-pixel α for row `row` of a `width`-wide image at time `t`, into `out`.
    pub(crate) fn alpha_row(&self, t: f64, row: usize, out: &mut [f32]) {
        let w = out.len();
        self.alpha_span(t, row, 0, w, out);
    }

    /// Per-pixel α for the pixels `x0 .. x0 + out.len()` of row `row` of a `width`-wide image
    /// at time `t`, into `out`.
    pub(crate) fn alpha_span(&self, t: f64, row: usize, x0: usize, width: usize, out: &mut [f32]) {
        match &self.map {
            None => out.fill(self.curve.eval(t) as f32),
            Some(m) => {
                let d = m.max_delay;
                let base = row * width + x0;
                for (j, o) in out.iter_mut().enumerate() {
                    let start = m.delay[base + j] as f64 * d;
                    // t ≤ 0 and t ≥ 1 are exact whatever the delay.
                    let local = if t <= 0.0 {
                        0.0
                    } else if t >= 1.0 {
                        1.0
                    } else {
                        (t - start) / (1.0 - d)
                    };
                    *o = self.curve.eval(local) as f32;
                }
            }
        }
    }
}

/// Blends one pixel: `(1 − α) a + α b` per channel (straight alpha, as the references), or
/// with alpha-premultiplied colour (see [`BlendSpace`]); `α = 0` returns `a` and `α = 1`
/// returns `b` bit for bit.
#[inline]
pub(crate) fn blend_px(a: [f32; 4], b: [f32; 4], alpha: f32, space: BlendSpace) -> [f32; 4] {
    if alpha <= 0.0 {
        return a;
    }
    if alpha >= 1.0 {
        return b;
    }
    let (a, b) = if space.is_linear() { (decode(a), decode(b)) } else { (a, b) };
    let oa = (1.0 - alpha) * a[3] + alpha * b[3];
    let mut out = [0.0f32; 4];
    if !space.is_premultiplied() || (a[3] == 1.0 && b[3] == 1.0) {
        for k in 0..3 {
            out[k] = (1.0 - alpha) * a[k] + alpha * b[k];
        }
    } else if oa > 0.0 {
        for k in 0..3 {
            out[k] = ((1.0 - alpha) * a[k] * a[3] + alpha * b[k] * b[3]) / oa;
        }
    }
    out[3] = oa;
    if space.is_linear() { encode(out) } else { out }
}

/// [`blend_px`] over a row, `o[i] ← blend_px(o[i], b[i], alpha[i], space)`, the same values;
/// sRGB blending branch-free so that it vectorises.
#[inline(always)]
pub(crate) fn blend_row_body(o: &mut [[f32; 4]], b: &[[f32; 4]], alpha: &[f32], space: BlendSpace) {
    if space == BlendSpace::Srgb {
        // Straight alpha: every channel is the lerp.
        let len = o.len();
        let (b, alpha) = (&b[..len], &alpha[..len]);
        for i in 0..len {
            let (pa, pb, al) = (o[i], b[i], alpha[i]);
            let mut r = [0.0f32; 4];
            for k in 0..4 {
                r[k] = (1.0 - al) * pa[k] + al * pb[k];
            }
            o[i] = if al <= 0.0 {
                pa
            } else if al >= 1.0 {
                pb
            } else {
                r
            };
        }
        return;
    }
    if space != BlendSpace::SrgbPremultiplied {
        for ((oa, &pb), &x) in o.iter_mut().zip(b).zip(alpha) {
            *oa = blend_px(*oa, pb, x, space);
        }
        return;
    }
    let len = o.len();
    let (b, alpha) = (&b[..len], &alpha[..len]);
    for i in 0..len {
        let (pa, pb, al) = (o[i], b[i], alpha[i]);
        let oa = (1.0 - al) * pa[3] + al * pb[3];
        let opaque = pa[3] == 1.0 && pb[3] == 1.0;
        let mut r = [0.0f32; 4];
        for k in 0..3 {
            let lerp = (1.0 - al) * pa[k] + al * pb[k];
            let prem = ((1.0 - al) * pa[k] * pa[3] + al * pb[k] * pb[3]) / oa;
            r[k] = if opaque {
                lerp
            } else if oa > 0.0 {
                prem
            } else {
                0.0
            };
        }
        r[3] = oa;
        o[i] = if al <= 0.0 {
            pa
        } else if al >= 1.0 {
            pb
        } else {
            r
        };
    }
}

isa_dispatch! {
    /// [`blend_row_body`] compiled for `isa`.
    fn blend_row_isa(
        o: &mut [[f32; 4]],
        b: &[[f32; 4]],
        alpha: &[f32],
        space: BlendSpace
    ) -> () = blend_row_body
}

/// [`blend_px`] over a row with the widest instruction set of the CPU.
pub(crate) fn blend_row(o: &mut [[f32; 4]], b: &[[f32; 4]], alpha: &[f32], space: BlendSpace) {
    blend_row_isa(Isa::detect(), o, b, alpha, space);
}

fn decode(p: [f32; 4]) -> [f32; 4] {
    [srgb_to_linear(p[0]), srgb_to_linear(p[1]), srgb_to_linear(p[2]), p[3]]
}

fn encode(p: [f32; 4]) -> [f32; 4] {
    [linear_to_srgb(p[0]), linear_to_srgb(p[1]), linear_to_srgb(p[2]), p[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_blend_gives_the_bits_of_the_pixel_blend_on_every_isa() {
        let mut st = 11u64;
        let mut r = move || {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (st >> 40) as f32 / (1u64 << 24) as f32
        };
        let n = 203;
        let mut px = |i: usize| {
            let a = match i % 5 {
                0 => 1.0,
                1 => 0.0,
                _ => r(),
            };
            [r(), r(), r(), a]
        };
        let a: Vec<[f32; 4]> = (0..n).map(&mut px).collect();
        let b: Vec<[f32; 4]> = (0..n).map(|i| px(i / 3)).collect();
        let al: Vec<f32> = (0..n)
            .map(|i| match i % 7 {
                0 => 0.0,
                1 => 1.0,
                2 => -0.5,
                _ => i as f32 / n as f32,
            })
            .collect();
        for space in [BlendSpace::Srgb, BlendSpace::Linear] {
            let want: Vec<[f32; 4]> = (0..n).map(|i| blend_px(a[i], b[i], al[i], space)).collect();
            for isa in Isa::available() {
                let mut o = a.clone();
                blend_row_isa(isa, &mut o, &b, &al, space);
                let bits = |v: &[[f32; 4]]| -> Vec<u32> {
                    v.iter().flat_map(|p| p.map(f32::to_bits)).collect()
                };
                assert_eq!(bits(&o), bits(&want), "{isa:?} {space:?}");
            }
        }
    }
    use test_support::assert_close;

    #[test]
    fn curves_hit_endpoints_and_midpoints() {
        for c in [Curve::Linear, Curve::Smoothstep, Curve::Sigmoid(8.0), Curve::Power(2.2)] {
            assert_eq!(c.eval(0.0), 0.0, "{c:?}");
            assert_eq!(c.eval(1.0), 1.0, "{c:?}");
            assert_eq!(c.eval(-1.0), 0.0);
            assert_eq!(c.eval(3.0), 1.0);
        }
        assert_close!(Curve::Smoothstep.eval(0.5), 0.5, 1e-15);
        assert_close!(Curve::Sigmoid(8.0).eval(0.5), 0.5, 1e-15);
        assert_close!(Curve::Power(2.0).eval(0.5), 0.25, 1e-15);
        // Reference value: (1/(1+e^{-8·0.25}) − lo)/(hi − lo).
        let (lo, hi) = (1.0 / (1.0 + 4f64.exp()), 1.0 / (1.0 + (-4f64).exp()));
        assert_close!(
            Curve::Sigmoid(8.0).eval(0.75),
            (1.0 / (1.0 + (-2f64).exp()) - lo) / (hi - lo),
            1e-15
        );
    }

    #[test]
    fn curve_parse_accepts_reference_syntax() {
        assert!(matches!(Curve::parse("sigmoid:4"), Ok(Curve::Sigmoid(k)) if k == 4.0));
        assert!(matches!(Curve::parse("sigmoid"), Ok(Curve::Sigmoid(k)) if k == 8.0));
        assert!(matches!(Curve::parse(" power:2 "), Ok(Curve::Power(g)) if g == 2.0));
        assert!(matches!(Curve::parse("smoothstep"), Ok(Curve::Smoothstep)));
        assert!(matches!(Curve::parse("cubic"), Err(CurveError::Unknown { .. })));
        assert!(matches!(Curve::parse("power:-1"), Err(CurveError::BadParameter { .. })));
    }

    #[test]
    fn blend_is_exact_at_ends_and_premultiplied() {
        let a = [0.3, 0.6, 0.9, 0.7];
        let b = [0.1, 0.2, 0.3, 0.0];
        for s in [
            BlendSpace::Srgb,
            BlendSpace::Linear,
            BlendSpace::SrgbPremultiplied,
            BlendSpace::LinearPremultiplied,
        ] {
            assert_eq!(blend_px(a, b, 0.0, s), a);
            assert_eq!(blend_px(a, b, 1.0, s), b);
            // the row form gives the same values
            let mut row = [a, a, a];
            blend_row_body(&mut row, &[b, b, b], &[0.0, 0.25, 1.0], s);
            assert_eq!(row, [a, blend_px(a, b, 0.25, s), b], "{s:?}");
        }
        // Premultiplied: a fully transparent B contributes no colour.
        let m = blend_px(a, b, 0.5, BlendSpace::SrgbPremultiplied);
        assert_close!(&m[..3], &a[..3], 1e-6);
        assert_close!(m[3], 0.35, 1e-7);
        // Straight (the references' RGB, which ignore alpha): every channel is the lerp.
        let m = blend_px(a, b, 0.5, BlendSpace::Srgb);
        assert_close!(m, [0.2, 0.4, 0.6, 0.35], 1e-7);
        // Linear light: mid-grey of black and white is brighter than 0.5 in sRGB.
        let w = [1.0, 1.0, 1.0, 1.0];
        let k = [0.0, 0.0, 0.0, 1.0];
        assert_close!(blend_px(w, k, 0.5, BlendSpace::Linear)[0], linear_to_srgb(0.5), 1e-6);
    }

    #[test]
    fn dissolve_map_delays_pixels() {
        let m = DissolveMap::new(2, 1, vec![0.0, 1.0], 0.5).unwrap();
        let d = Dissolve { curve: Curve::Linear, map: Some(m), space: BlendSpace::Srgb };
        let mut row = [0.0f32; 2];
        d.alpha_row(0.25, 0, &mut row);
        assert_close!(row, [0.5, 0.0], 1e-7);
        d.alpha_row(0.75, 0, &mut row);
        assert_close!(row, [1.0, 0.5], 1e-7);
        d.alpha_row(1.0, 0, &mut row);
        assert_eq!(row, [1.0, 1.0]);
        assert!(DissolveMap::new(2, 2, vec![0.0], 0.5).is_err());
        assert!(DissolveMap::new(1, 1, vec![0.0], 1.0).is_err());
    }

    #[test]
    fn per_feature_delays_follow_the_nearest_line() {
        let lines = [
            FeatureLine::new(DVec2::new(1.0, 1.0), DVec2::new(1.0, 9.0)),
            FeatureLine::new(DVec2::new(19.0, 1.0), DVec2::new(19.0, 9.0)),
        ];
        let m = DissolveMap::from_lines(20, 10, &lines, &[0.0, 1.0], 0.5, 2.0, 0.5).unwrap();
        assert!(m.delay(5 * 20) < 0.05);
        assert!(m.delay(5 * 20 + 19) > 0.95);
    }
}
