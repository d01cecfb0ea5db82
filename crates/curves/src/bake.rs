//! Baking and simplification of scalar channels, and conversion to and from glTF
//! `CUBICSPLINE` samplers.
//!
//! - [`bake`]: sample any channel at regular frames into keys.
//! - [`simplify`]: fit a short Hermite channel (Bezier keys with handles at ⅓, broken tangents
//!   and dual values where the source jumps) that stays within `max_error` of the source on
//!   `[start, end]`, checked on a dense grid that includes every source key.
//! - [`to_gltf_cubic`]: glTF 2.0 `CUBICSPLINE` data. **Lossless** when every segment already is
//!   a Hermite cubic (Bezier handles at ⅓ of the interval, or linear) with no modifiers,
//!   cycles or jumps (research/curves.md §C.4: `b_k = 3(hr.y − v_k)/Δt`, `a_{k+1} =
//!   3(v_{k+1} − hl.y)/Δt`); otherwise the channel is simplified within `max_error` first
//!   (glTF issue #1778: other handle widths have no CUBICSPLINE form).

use std::fmt;

use geom::DVec2;

use crate::channel::{Channel, ChannelError, ChannelOptions, Extrapolation};
use crate::key::{HandleType, Interpolation, Key};

/// Why baking or simplification failed.
#[derive(Clone, Debug, PartialEq)]
pub enum BakeError {
    /// `start`/`end` are not finite or `end < start`.
    BadRange {
        /// Start frame.
        start: f64,
        /// End frame.
        end: f64,
    },
    /// A step, tolerance or frame rate is not positive and finite.
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// More than [`MAX_SAMPLES`] samples were asked for.
    TooManySamples {
        /// Samples needed.
        needed: f64,
    },
    /// The source channel has no keys.
    EmptyChannel,
    /// The result is not a valid channel (an internal invariant broke: please report).
    Channel(ChannelError),
}

impl fmt::Display for BakeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BakeError::BadRange { start, end } => write!(f, "bad frame range {start}…{end}"),
            BakeError::BadParameter { name, value } => {
                write!(f, "`{name}` = {value} must be positive and finite")
            }
            BakeError::TooManySamples { needed } => {
                write!(f, "{needed} samples is more than the limit of {MAX_SAMPLES}")
            }
            BakeError::EmptyChannel => write!(f, "the channel has no keys"),
            BakeError::Channel(e) => write!(f, "internal error (please report): {e}"),
        }
    }
}

impl std::error::Error for BakeError {}

/// The most samples [`bake`] produces and [`simplify`] checks.
pub const MAX_SAMPLES: usize = 50_000_000;

fn check_range(start: f64, end: f64) -> Result<(), BakeError> {
    if start.is_finite() && end.is_finite() && end >= start {
        Ok(())
    } else {
        Err(BakeError::BadRange { start, end })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), BakeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BakeError::BadParameter { name, value })
    }
}

/// Samples `ch` at `start, start + step, …` (up to `end`, which is always included) into keys
/// of the given interpolation (free handles at ⅓ with the channel's slopes for
/// [`Interpolation::Bezier`], so the baked curve is the Hermite interpolant of the samples).
pub fn bake(
    ch: &Channel,
    start: f64,
    end: f64,
    step: f64,
    interpolation: Interpolation,
) -> Result<Vec<Key>, BakeError> {
    check_range(start, end)?;
    positive("step", step)?;
    let n = ((end - start) / step).floor();
    if n + 2.0 > MAX_SAMPLES as f64 {
        return Err(BakeError::TooManySamples { needed: n + 2.0 });
    }
    let mut times: Vec<f64> = (0..=n as usize).map(|i| start + step * i as f64).collect();
    if times.last().is_some_and(|&t| end - t > 1e-9 * step) {
        times.push(end);
    }
    let mut keys = Vec::with_capacity(times.len());
    for (i, &t) in times.iter().enumerate() {
        let (v, d) = ch.eval_with_deriv(t);
        let mut k = Key::new(t, v).with_interpolation(interpolation);
        let wl = if i > 0 { (t - times[i - 1]) / 3.0 } else { step / 3.0 };
        let wr = if i + 1 < times.len() { (times[i + 1] - t) / 3.0 } else { step / 3.0 };
        let dl = if i > 0 { left_deriv(ch, t, t - times[i - 1]) } else { d };
        k = k.with_slopes(dl, wl, d, wr);
        keys.push(k);
    }
    Ok(keys)
}

/// The derivative just left of `t` (a segment ending at `t`), from a one-sided difference of
/// the channel's own derivative very close to `t`.
fn left_deriv(ch: &Channel, t: f64, scale: f64) -> f64 {
    ch.eval_deriv(t - 1e-9 * scale.max(1e-300))
}

fn left_value(ch: &Channel, t: f64) -> f64 {
    // The limit from the left: the value a hair before t, corrected by the slope.
    let h = 1e-9 * (1.0 + t.abs());
    let (v, d) = ch.eval_with_deriv(t - h);
    v + d * h
}

/// Options of [`simplify`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimplifyOptions {
    /// Largest allowed |fit − source| (value units).
    pub max_error: f64,
    /// Verification samples per fitted segment (besides the source's keys inside it).
    pub samples_per_segment: usize,
    /// Segments are not split below this many frames; a jump is then kept as a dual-valued
    /// key.
    pub min_segment: f64,
}

impl SimplifyOptions {
    /// `max_error` 1e-4, 64 checks per segment, `min_segment` 1e-6 frames.
    pub const DEFAULT: SimplifyOptions =
        SimplifyOptions { max_error: 1e-4, samples_per_segment: 64, min_segment: 1e-6 };

    /// These options with another error bound.
    pub fn with_max_error(mut self, max_error: f64) -> Self {
        self.max_error = max_error;
        self
    }
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        SimplifyOptions::DEFAULT
    }
}

struct Node {
    t: f64,
    /// Value from the left and the right.
    vl: f64,
    vr: f64,
    /// Slope from the left and the right.
    dl: f64,
    dr: f64,
}

fn node(ch: &Channel, t: f64, scale: f64) -> Node {
    let (vr, dr) = ch.eval_with_deriv(t);
    Node { t, vl: left_value(ch, t), vr, dl: left_deriv(ch, t, scale), dr }
}

fn hermite_at(a: &Node, b: &Node, t: f64) -> f64 {
    let dt = b.t - a.t;
    let u = (t - a.t) / dt;
    crate::kernels::hermite(a.vr, a.dr * dt, b.vl, b.dl * dt, u)
}

/// Fits a Hermite channel to `ch` on `[start, end]` within `opts.max_error` (greedy
/// subdivision at the worst sample, so the key count is near-minimal, not optimal).
///
/// Guarantee: at every checked frame (`samples_per_segment` per fitted segment plus every
/// source key inside it) |fit − source| ≤ `max_error`, except inside segments shorter than
/// `min_segment` (source discontinuities). Outside `[start, end]` the result extrapolates
/// with constant values.
pub fn simplify(
    ch: &Channel,
    start: f64,
    end: f64,
    opts: &SimplifyOptions,
) -> Result<Channel, BakeError> {
    check_range(start, end)?;
    positive("max_error", opts.max_error)?;
    positive("min_segment", opts.min_segment)?;
    if ch.keys().is_empty() {
        return Err(BakeError::EmptyChannel);
    }
    let m = opts.samples_per_segment.clamp(4, 10_000);
    let scale = (end - start).max(1.0);
    let src_keys: Vec<f64> =
        ch.keys().iter().map(|k| k.time).filter(|&t| t > start && t < end).collect();
    let mut nodes = vec![node(ch, start, scale)];
    if end > start {
        // Work stack of right ends; the left end is the last accepted node.
        let mut stack = vec![node(ch, end, scale)];
        let mut checks = 0usize;
        while let Some(b) = stack.pop() {
            let a = nodes.last().expect("nodes start non-empty");
            let (ta, tb) = (a.t, b.t);
            let mut worst = 0.0;
            let mut worst_t = 0.5 * (ta + tb);
            let lo = src_keys.partition_point(|&k| k <= ta);
            let hi = src_keys.partition_point(|&k| k < tb);
            let grid = (1..m).map(|i| ta + (tb - ta) * i as f64 / m as f64);
            for t in grid.chain(src_keys[lo..hi].iter().copied()) {
                let e = (hermite_at(a, &b, t) - ch.eval(t)).abs();
                checks += 1;
                if e > worst {
                    worst = e;
                    worst_t = t;
                }
            }
            if checks > MAX_SAMPLES {
                return Err(BakeError::TooManySamples { needed: checks as f64 });
            }
            if worst <= opts.max_error || tb - ta <= opts.min_segment {
                nodes.push(b);
                continue;
            }
            // Split at the worst frame, kept away from the ends.
            let guard = 0.05 * (tb - ta);
            let split = worst_t.clamp(ta + guard, tb - guard);
            stack.push(b);
            stack.push(node(ch, split, scale));
        }
    }
    let n = nodes.len();
    let keys: Vec<Key> = nodes
        .iter()
        .enumerate()
        .map(|(i, nd)| {
            let wl = if i > 0 { (nd.t - nodes[i - 1].t) / 3.0 } else { 1.0 };
            let wr = if i + 1 < n { (nodes[i + 1].t - nd.t) / 3.0 } else { 1.0 };
            let mut k = Key::new(nd.t, nd.vr);
            if i > 0 && (nd.vl - nd.vr).abs() > 0.5 * opts.max_error {
                k.pre_value = Some(nd.vl);
            }
            let dl = if i > 0 { nd.dl } else { 0.0 };
            let dr = if i + 1 < n { nd.dr } else { 0.0 };
            k.handle_left = DVec2::new(nd.t - wl, nd.vr - dl * wl);
            k.handle_right = DVec2::new(nd.t + wr, nd.vr + dr * wr);
            k.handle_left_type = HandleType::Free;
            k.handle_right_type = HandleType::Free;
            k
        })
        .collect();
    Channel::new(keys, ChannelOptions::DEFAULT).map_err(BakeError::Channel)
}

/// Fits a Hermite channel through sampled data (`times` strictly increasing) within
/// `max_error` of the piecewise-linear interpolation of the samples.
pub fn simplify_samples(
    times: &[f64],
    values: &[f64],
    opts: &SimplifyOptions,
) -> Result<Channel, BakeError> {
    let keys: Vec<Key> = times.iter().zip(values).map(|(&t, &v)| Key::linear(t, v)).collect();
    let src = Channel::new(keys, ChannelOptions::DEFAULT).map_err(BakeError::Channel)?;
    let Some((a, b)) = src.range() else { return Err(BakeError::EmptyChannel) };
    simplify(&src, a, b, opts)
}

/// A glTF 2.0 `CUBICSPLINE` sampler for one scalar channel: per key an in-tangent, a value and
/// an out-tangent (the accessor stores them interleaved in that order). Times are seconds,
/// tangents value per second (glTF scales them by the interval, Appendix C).
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCubic {
    /// Key times in seconds.
    pub input: Vec<f64>,
    /// In-tangents `a_k` (value per second; `a_0` is unused by glTF and written as 0).
    pub in_tangents: Vec<f64>,
    /// Values `v_k`.
    pub values: Vec<f64>,
    /// Out-tangents `b_k` (value per second; the last is unused and 0).
    pub out_tangents: Vec<f64>,
    /// Whether the conversion is exact (no resampling was needed).
    pub lossless: bool,
}

impl GltfCubic {
    /// The value at time `t` seconds by the spec's formula (clamped outside the keys), for
    /// checking a conversion.
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.input.len();
        if n == 0 {
            return 0.0;
        }
        if t <= self.input[0] {
            return self.values[0];
        }
        if t >= self.input[n - 1] {
            return self.values[n - 1];
        }
        let k = self.input.partition_point(|&x| x <= t) - 1;
        let td = self.input[k + 1] - self.input[k];
        let u = (t - self.input[k]) / td;
        crate::kernels::hermite(
            self.values[k],
            self.out_tangents[k] * td,
            self.values[k + 1],
            self.in_tangents[k + 1] * td,
            u,
        )
    }

    /// The equivalent channel (frames = seconds·fps; Bezier keys with handles at ⅓).
    pub fn to_channel(&self, fps: f64) -> Result<Channel, BakeError> {
        positive("fps", fps)?;
        let n = self.input.len();
        let keys: Vec<Key> = (0..n)
            .map(|i| {
                let t = self.input[i] * fps;
                let wl = if i > 0 { (t - self.input[i - 1] * fps) / 3.0 } else { 1.0 };
                let wr = if i + 1 < n { (self.input[i + 1] * fps - t) / 3.0 } else { 1.0 };
                let a = if i > 0 { self.in_tangents[i] / fps } else { 0.0 };
                let b = if i + 1 < n { self.out_tangents[i] / fps } else { 0.0 };
                Key::new(t, self.values[i]).with_slopes(a, wl, b, wr)
            })
            .collect();
        Channel::new(keys, ChannelOptions::DEFAULT).map_err(BakeError::Channel)
    }
}

/// Whether every segment of `ch` is a Hermite cubic with constant extrapolation and nothing
/// glTF cannot express (modifiers, cycles, dual values, held or eased segments).
fn hermite_exact(ch: &Channel) -> bool {
    let o = ch.options();
    if !o.modifiers.is_empty()
        || o.pre != Extrapolation::Constant
        || o.post != Extrapolation::Constant
    {
        return false;
    }
    let keys = ch.keys();
    keys.iter().all(|k| k.pre_value.is_none())
        && keys.windows(2).all(|w| match w[0].interpolation {
            Interpolation::Linear => true,
            Interpolation::Bezier => {
                let dt = w[1].time - w[0].time;
                let a = (w[0].handle_right.x - w[0].time) / dt;
                let b = (w[1].time - w[1].handle_left.x) / dt;
                (a - 1.0 / 3.0).abs() <= 1e-12 && (b - 1.0 / 3.0).abs() <= 1e-12
            }
            _ => false,
        })
}

/// Converts a channel (time in frames) to a glTF `CUBICSPLINE` sampler at `fps` frames per
/// second: exactly when [every segment is Hermite](self), otherwise by [`simplify`] over the
/// keys' range within `max_error`.
pub fn to_gltf_cubic(ch: &Channel, fps: f64, max_error: f64) -> Result<GltfCubic, BakeError> {
    positive("fps", fps)?;
    positive("max_error", max_error)?;
    if ch.keys().is_empty() {
        return Err(BakeError::EmptyChannel);
    }
    let mut simplified;
    let (src, lossless) = if hermite_exact(ch) {
        (ch, true)
    } else {
        let (a, b) = ch.range().ok_or(BakeError::EmptyChannel)?;
        simplified = simplify(ch, a, b, &SimplifyOptions::DEFAULT.with_max_error(max_error))?;
        if simplified.keys().iter().any(|k| k.pre_value.is_some()) {
            // A jump: glTF has no dual values; keep both sides 1e-6 s apart instead.
            let mut keys = Vec::new();
            for k in simplified.keys() {
                if let Some(p) = k.pre_value {
                    let eps = 1e-6 * fps;
                    let mut before = Key::new(k.time - eps, p);
                    before.handle_left = DVec2::new(
                        k.time - eps - (k.time - k.handle_left.x),
                        p - (k.value - k.handle_left.y),
                    );
                    before.handle_right = DVec2::new(k.time - eps + eps / 3.0, p);
                    before.handle_left_type = HandleType::Free;
                    before.handle_right_type = HandleType::Free;
                    keys.push(before);
                    let mut after = *k;
                    after.pre_value = None;
                    after.handle_left = DVec2::new(k.time - eps / 3.0, k.value);
                    keys.push(after);
                } else {
                    keys.push(*k);
                }
            }
            simplified = Channel::new(keys, ChannelOptions::DEFAULT).map_err(BakeError::Channel)?;
        }
        (&simplified, false)
    };
    let keys = src.keys();
    let n = keys.len();
    let mut out = GltfCubic {
        input: keys.iter().map(|k| k.time / fps).collect(),
        in_tangents: vec![0.0; n],
        values: keys.iter().map(|k| k.value).collect(),
        out_tangents: vec![0.0; n],
        lossless,
    };
    for i in 0..n.saturating_sub(1) {
        let (k0, k1) = (&keys[i], &keys[i + 1]);
        let (b, a) = if k0.interpolation == Interpolation::Linear {
            let s = (k1.value - k0.value) / (k1.time - k0.time);
            (s, s)
        } else {
            (k0.right_slope(), k1.left_slope())
        };
        out.out_tangents[i] = b * fps;
        out.in_tangents[i + 1] = a * fps;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AutoSmoothing, EaseMode, PennerFamily};
    use test_support::assert_close;

    fn source() -> Channel {
        Channel::new(
            vec![
                Key::new(0.0, 0.0),
                Key::new(10.0, 4.0).with_ease(PennerFamily::Elastic, EaseMode::Out),
                Key::new(25.0, -2.0)
                    .with_free_handles(DVec2::new(20.0, 1.0), DVec2::new(33.0, -5.0)),
                Key::constant(40.0, 1.0),
                Key::linear(50.0, 3.0),
                Key::new(60.0, 0.0),
            ],
            ChannelOptions::DEFAULT,
        )
        .unwrap()
    }

    #[test]
    fn simplify_stays_within_its_bound() {
        let src = source();
        for tol in [1e-2, 1e-4] {
            let fit =
                simplify(&src, 0.0, 60.0, &SimplifyOptions::DEFAULT.with_max_error(tol)).unwrap();
            let mut worst = 0.0f64;
            for i in 0..=60_000 {
                let t = f64::from(i) * 0.001;
                if (t - 40.0).abs() < 1e-5 {
                    continue; // the jump itself
                }
                worst = worst.max((fit.eval(t) - src.eval(t)).abs());
            }
            // Checked on a 64-per-segment grid; between checks the error of a smooth fit can
            // exceed the bound only slightly.
            assert!(worst <= 1.5 * tol, "tol {tol}: worst {worst} with {} keys", fit.keys().len());
            assert!(fit.keys().len() < 400, "{} keys", fit.keys().len());
        }
    }

    #[test]
    fn hermite_channel_converts_to_gltf_losslessly() {
        let ch = Channel::new(
            vec![
                Key::new(0.0, 0.0),
                Key::new(12.0, 3.0),
                Key::linear(20.0, -1.0),
                Key::new(30.0, 2.0),
            ],
            ChannelOptions::DEFAULT.with_auto_smoothing(AutoSmoothing::ContAccel),
        )
        .unwrap();
        let g = to_gltf_cubic(&ch, 24.0, 1e-6).unwrap();
        assert!(g.lossless);
        for i in 0..=300 {
            let t = f64::from(i) * 0.1;
            assert_close!(g.eval(t / 24.0), ch.eval(t), 1e-12);
        }
        let back = g.to_channel(24.0).unwrap();
        for i in 0..=300 {
            let t = f64::from(i) * 0.1;
            assert_close!(back.eval(t), ch.eval(t), 1e-12);
        }
    }

    #[test]
    fn other_channels_convert_within_the_bound() {
        let src = source();
        let g = to_gltf_cubic(&src, 30.0, 1e-3).unwrap();
        assert!(!g.lossless);
        for i in 0..=6000 {
            let t = f64::from(i) * 0.01;
            if (t - 40.0).abs() < 0.01 {
                continue;
            }
            let e = (g.eval(t / 30.0) - src.eval(t)).abs();
            assert!(e <= 1.5e-3, "t={t}: {e}");
        }
    }

    #[test]
    fn bake_samples_and_errors() {
        let src = source();
        let keys = bake(&src, 0.0, 10.0, 0.3, Interpolation::Linear).unwrap();
        assert_eq!(keys.len(), 35);
        assert_eq!(keys.last().unwrap().time, 10.0);
        for k in &keys {
            assert_eq!(k.value, src.eval(k.time));
        }
        assert!(matches!(
            bake(&src, 0.0, 10.0, 0.0, Interpolation::Linear),
            Err(BakeError::BadParameter { name: "step", .. })
        ));
        assert!(matches!(
            bake(&src, 5.0, 1.0, 1.0, Interpolation::Linear),
            Err(BakeError::BadRange { .. })
        ));
    }
}
