//! glTF 2.0 animation channels: reading `.gltf` / `.glb` files and evaluating every sampler
//! exactly as the specification's formulas say (glTF 2.0, §3.11 and Appendix C).
//!
//! Let `k` be the key with `t_k ≤ t < t_{k+1}`, `t_d = t_{k+1} − t_k`, `s = (t − t_k)/t_d`:
//!
//! ```text
//! STEP         v = v_k
//! LINEAR       v = (1 − s)·v_k + s·v_{k+1}
//!   rotation   v = sin(a(1−s))/sin a · v_k + σ·sin(a s)/sin a · v_{k+1},
//!              a = acos|v_k·v_{k+1}|, σ = sign(v_k·v_{k+1})   (shortest arc; lerp + normalise
//!              when a < 1e-6)
//! CUBICSPLINE  v = (2s³−3s²+1)·v_k + t_d(s³−2s²+s)·b_k + (−2s³+3s²)·v_{k+1} + t_d(s³−s²)·a_{k+1}
//!              (a = in-tangent, b = out-tangent, per second, hence the factor t_d);
//!              rotation results are normalised
//! ```
//! A time at or before the first key gives the first value, at or after the last key the
//! last value (the spec's clamping: no extrapolation), and a time equal to a key time gives
//! that key's value as stored.
//!
//! [`GltfSampler::to_channels`] turns translation, scale and weight samplers into exact
//! key-frame [`Channel`]s (time in frames), [`GltfSampler::to_quat_channel`] STEP and LINEAR
//! rotations into [`QuatChannel`]s.
//!
//! Times are in **seconds** here, as glTF stores them (multiply frames by `1/fps` before
//! asking). Values are read as the file stores them (`f32`, or normalised integers for
//! rotations and weights, decoded per the spec) and evaluated in `f64`; rotations are
//! `[x, y, z, w]`.

use crate::channel::{Channel, ChannelError, ChannelOptions};
use crate::key::Key;
use crate::quat_channel::{QuatChannel, QuatChannelError, QuatInterpolation, QuatKey};
use crate::rotation::{UNIT_TOLERANCE, try_normalize};
use geom::{DQuat, DVec2};
use std::fmt;
#[cfg(feature = "gltf")]
use std::path::Path;

/// Largest accepted `| |q| − 1 |` for a rotation key in a glTF file.
///
/// Files store `f32` (or 8/16-bit normalised) quaternions, so keys are off unit by up to
/// ~1e-7 (~1e-2 for 8-bit data); glTF-Validator flags deviations above about 7.7e-3 from
/// `f32` data. Keys are evaluated as stored (the spec does not renormalise LINEAR inputs);
/// anything farther than this is rejected as not a rotation.
pub const GLTF_UNIT_TOLERANCE: f64 = 1e-2;

/// A glTF sampler's interpolation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GltfInterpolation {
    /// `STEP`: hold the key at or before `t`.
    Step,
    /// `LINEAR`: lerp, or shortest-arc slerp for rotations.
    Linear,
    /// `CUBICSPLINE`: cubic Hermite with in/out tangents per key.
    CubicSpline,
}

impl GltfInterpolation {
    /// The spec's name (`"STEP"`, `"LINEAR"`, `"CUBICSPLINE"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Step => "STEP",
            Self::Linear => "LINEAR",
            Self::CubicSpline => "CUBICSPLINE",
        }
    }

    /// Parses a spec name.
    pub fn from_name(name: &str) -> Result<Self, GltfAnimError> {
        match name {
            "STEP" => Ok(Self::Step),
            "LINEAR" => Ok(Self::Linear),
            "CUBICSPLINE" => Ok(Self::CubicSpline),
            _ => Err(GltfAnimError::UnknownName { what: "interpolation", name: name.to_owned() }),
        }
    }
}

/// The animated property of a glTF channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GltfPath {
    /// Node translation, 3 components.
    Translation,
    /// Node rotation, unit quaternion `[x, y, z, w]`.
    Rotation,
    /// Node scale, 3 components.
    Scale,
    /// Morph target weights, one component per target.
    Weights,
}

impl GltfPath {
    /// The spec's name (`"translation"`, `"rotation"`, `"scale"`, `"weights"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Translation => "translation",
            Self::Rotation => "rotation",
            Self::Scale => "scale",
            Self::Weights => "weights",
        }
    }

    /// Parses a spec name.
    pub fn from_name(name: &str) -> Result<Self, GltfAnimError> {
        match name {
            "translation" => Ok(Self::Translation),
            "rotation" => Ok(Self::Rotation),
            "scale" => Ok(Self::Scale),
            "weights" => Ok(Self::Weights),
            _ => Err(GltfAnimError::UnknownName { what: "path", name: name.to_owned() }),
        }
    }

    /// Components per element, or `None` for weights (one per morph target).
    pub const fn components(self) -> Option<usize> {
        match self {
            Self::Translation | Self::Scale => Some(3),
            Self::Rotation => Some(4),
            Self::Weights => None,
        }
    }
}

/// Invalid or unreadable glTF animation data.
#[derive(Debug, Clone, PartialEq)]
pub enum GltfAnimError {
    /// The file could not be read.
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The glTF JSON or GLB container could not be parsed, or a buffer could not be loaded.
    Parse {
        /// The parser's message.
        message: String,
    },
    /// The sampler has fewer keys than its interpolation needs.
    TooFewKeys {
        /// Keys needed.
        needed: usize,
        /// Keys present.
        got: usize,
    },
    /// Input time `index` is NaN or infinite.
    NonFiniteTime {
        /// Key index.
        index: usize,
    },
    /// Input time `index` is not later than time `index − 1`.
    TimesNotIncreasing {
        /// Key index.
        index: usize,
    },
    /// The output count does not fit the input count and path.
    OutputCount {
        /// Number of keys (input count).
        keys: usize,
        /// Output scalars per key the interpolation needs (`3×` for CUBICSPLINE), or 0 when
        /// the count is not a multiple of the key count.
        per_key: usize,
        /// Output scalars present.
        got: usize,
    },
    /// Output element `element` (in glTF order, counting in/out tangents) has a NaN or
    /// infinite component.
    NonFiniteValue {
        /// Output element index.
        element: usize,
    },
    /// The rotation value of key `key` is not a unit quaternion.
    NonUnitQuaternion {
        /// Key index.
        key: usize,
        /// Its norm.
        norm: f64,
    },
    /// A name (`what`: "interpolation" or "path") is not one of the spec's.
    UnknownName {
        /// What kind of name.
        what: &'static str,
        /// The name found.
        name: String,
    },
    /// Channel `channel` of animation `animation` is invalid.
    Channel {
        /// Animation index in the file.
        animation: usize,
        /// Channel index in the animation.
        channel: usize,
        /// What is wrong.
        error: Box<GltfAnimError>,
    },
    /// This conversion does not exist exactly (`what` says which).
    NotRepresentable {
        /// The conversion asked for.
        what: &'static str,
    },
    /// Frames per second must be positive and finite.
    BadFps {
        /// The value given.
        fps: f64,
    },
    /// Building a scalar channel failed (component `component`).
    ToChannel {
        /// Output component.
        component: usize,
        /// The channel's error.
        error: ChannelError,
    },
    /// Building a quaternion channel failed.
    ToQuatChannel(QuatChannelError),
    /// A channel's accessor has no data to read (missing buffer view, or a property this
    /// reader does not animate).
    MissingData {
        /// Animation index.
        animation: usize,
        /// Channel index.
        channel: usize,
        /// Which accessor ("input" or "output").
        what: &'static str,
    },
}

impl fmt::Display for GltfAnimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, message } => write!(f, "{path}: {message}"),
            Self::Parse { message } => write!(f, "glTF: {message}"),
            Self::TooFewKeys { needed, got } => {
                write!(f, "sampler has {got} keys, its interpolation needs at least {needed}")
            }
            Self::NonFiniteTime { index } => write!(f, "input {index}: time is NaN or infinite"),
            Self::TimesNotIncreasing { index } => write!(
                f,
                "input {index}: time is not later than input {} (times must strictly increase)",
                index.saturating_sub(1)
            ),
            Self::OutputCount { keys, per_key, got } => {
                if *per_key == 0 {
                    write!(f, "output has {got} scalars, not a multiple of the {keys} keys")
                } else {
                    write!(f, "output has {got} scalars, {keys} keys need {}", keys * per_key)
                }
            }
            Self::NonFiniteValue { element } => {
                write!(f, "output element {element}: a component is NaN or infinite")
            }
            Self::NonUnitQuaternion { key, norm } => write!(
                f,
                "rotation key {key}: norm {norm} is not 1 (tolerance {GLTF_UNIT_TOLERANCE})"
            ),
            Self::UnknownName { what, name } => write!(f, "unknown {what} {name:?}"),
            Self::Channel { animation, channel, error } => {
                write!(f, "animation {animation}, channel {channel}: {error}")
            }
            Self::NotRepresentable { what } => write!(f, "cannot convert exactly: {what}"),
            Self::BadFps { fps } => write!(f, "fps {fps} must be positive and finite"),
            Self::ToChannel { component, error } => write!(f, "component {component}: {error}"),
            Self::ToQuatChannel(e) => write!(f, "{e}"),
            Self::MissingData { animation, channel, what } => {
                write!(f, "animation {animation}, channel {channel}: no {what} data to read")
            }
        }
    }
}

impl std::error::Error for GltfAnimError {}

/// One glTF animation sampler: key times, output values and interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfSampler {
    interpolation: GltfInterpolation,
    path: GltfPath,
    inputs: Vec<f64>,
    /// Flat outputs: `stride` scalars per element; CUBICSPLINE elements are
    /// `[in-tangent, value, out-tangent]` per key.
    outputs: Vec<f64>,
    stride: usize,
}

impl GltfSampler {
    /// Builds and validates a sampler. `inputs`: key times in seconds, strictly increasing.
    /// `outputs`: all output scalars in glTF order (`stride` per element; for CUBICSPLINE three
    /// elements per key: in-tangent, value, out-tangent). The stride is 3 for translation and
    /// scale, 4 for rotation, and `outputs.len() / elements` for weights.
    pub fn new(
        interpolation: GltfInterpolation,
        path: GltfPath,
        inputs: Vec<f64>,
        outputs: Vec<f64>,
    ) -> Result<Self, GltfAnimError> {
        let n = inputs.len();
        let needed = if interpolation == GltfInterpolation::CubicSpline { 2 } else { 1 };
        if n < needed {
            return Err(GltfAnimError::TooFewKeys { needed, got: n });
        }
        for (index, &t) in inputs.iter().enumerate() {
            if !t.is_finite() {
                return Err(GltfAnimError::NonFiniteTime { index });
            }
            if index > 0 && t <= inputs[index - 1] {
                return Err(GltfAnimError::TimesNotIncreasing { index });
            }
        }
        let elements_per_key = if interpolation == GltfInterpolation::CubicSpline { 3 } else { 1 };
        let elements = n * elements_per_key;
        let stride = match path.components() {
            Some(c) => c,
            None => {
                if outputs.is_empty() || !outputs.len().is_multiple_of(elements) {
                    return Err(GltfAnimError::OutputCount {
                        keys: n,
                        per_key: 0,
                        got: outputs.len(),
                    });
                }
                outputs.len() / elements
            }
        };
        if outputs.len() != elements * stride {
            return Err(GltfAnimError::OutputCount {
                keys: n,
                per_key: elements_per_key * stride,
                got: outputs.len(),
            });
        }
        if let Some(i) = outputs.iter().position(|v| !v.is_finite()) {
            return Err(GltfAnimError::NonFiniteValue { element: i / stride });
        }
        let sampler = Self { interpolation, path, inputs, outputs, stride };
        if path == GltfPath::Rotation {
            for key in 0..n {
                let q = sampler.value(key);
                let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > GLTF_UNIT_TOLERANCE.max(UNIT_TOLERANCE) {
                    return Err(GltfAnimError::NonUnitQuaternion { key, norm });
                }
            }
        }
        Ok(sampler)
    }

    /// The interpolation.
    pub fn interpolation(&self) -> GltfInterpolation {
        self.interpolation
    }

    /// The animated property.
    pub fn path(&self) -> GltfPath {
        self.path
    }

    /// Key times (seconds).
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Scalars per output element (3, 4 or the number of morph targets).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Number of keys.
    pub fn key_count(&self) -> usize {
        self.inputs.len()
    }

    fn element(&self, e: usize) -> &[f64] {
        &self.outputs[e * self.stride..(e + 1) * self.stride]
    }

    /// The value of key `k` (for CUBICSPLINE the middle element of its triple).
    ///
    /// # Panics
    /// If `k ≥ key_count()`.
    pub fn value(&self, k: usize) -> &[f64] {
        match self.interpolation {
            GltfInterpolation::CubicSpline => self.element(3 * k + 1),
            _ => self.element(k),
        }
    }

    /// The value at time `t` (seconds), written into `out` (`stride()` scalars; extra
    /// entries are left alone). A NaN time gives the first key's value.
    ///
    /// # Panics
    /// If `out.len() < stride()`.
    pub fn eval_into(&self, t: f64, out: &mut [f64]) {
        let n = self.inputs.len();
        let out = &mut out[..self.stride];
        if t.is_nan() || t <= self.inputs[0] {
            out.copy_from_slice(self.value(0));
            return;
        }
        if t >= self.inputs[n - 1] {
            out.copy_from_slice(self.value(n - 1));
            return;
        }
        let k = self.inputs.partition_point(|&x| x <= t) - 1;
        if self.inputs[k] == t {
            out.copy_from_slice(self.value(k));
            return;
        }
        let td = self.inputs[k + 1] - self.inputs[k];
        let s = (t - self.inputs[k]) / td;
        let (v0, v1) = (self.value(k), self.value(k + 1));
        match self.interpolation {
            GltfInterpolation::Step => out.copy_from_slice(v0),
            GltfInterpolation::Linear if self.path == GltfPath::Rotation => {
                let d: f64 = v0.iter().zip(v1).map(|(a, b)| a * b).sum();
                let sign = if d >= 0.0 { 1.0 } else { -1.0 };
                let a = d.abs().min(1.0).acos();
                if a < 1e-6 {
                    for ((o, x), y) in out.iter_mut().zip(v0).zip(v1) {
                        *o = (1.0 - s) * x + s * sign * y;
                    }
                    normalize(out);
                } else {
                    let (w0, w1) =
                        ((a * (1.0 - s)).sin() / a.sin(), sign * (a * s).sin() / a.sin());
                    for ((o, x), y) in out.iter_mut().zip(v0).zip(v1) {
                        *o = w0 * x + w1 * y;
                    }
                }
            }
            GltfInterpolation::Linear => {
                for ((o, x), y) in out.iter_mut().zip(v0).zip(v1) {
                    *o = (1.0 - s) * x + s * y;
                }
            }
            GltfInterpolation::CubicSpline => {
                let b0 = self.element(3 * k + 2);
                let a1 = self.element(3 * (k + 1));
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = td * (s3 - 2.0 * s2 + s);
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = td * (s3 - s2);
                for (i, o) in out.iter_mut().enumerate() {
                    *o = h00 * v0[i] + h10 * b0[i] + h01 * v1[i] + h11 * a1[i];
                }
                if self.path == GltfPath::Rotation {
                    normalize(out);
                }
            }
        }
    }

    /// The value at time `t` (seconds) as a new vector of `stride()` scalars.
    pub fn eval(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.stride];
        self.eval_into(t, &mut out);
        out
    }
}

impl GltfSampler {
    /// The sampler as one scalar [`Channel`] per output component (translation, scale,
    /// weights), with time in frames (`frame = second · fps`). Exact: STEP becomes constant
    /// keys, LINEAR linear keys, and CUBICSPLINE Bezier keys with free handles at ⅓ of each
    /// interval, which is the same cubic Hermite (`b_k·Δ/3` and `a_{k+1}·Δ/3` handle heights,
    /// `Δ` in seconds); the channels extrapolate constantly, as glTF clamps.
    ///
    /// Rotations are not independent components: use
    /// [`to_quat_channel`](Self::to_quat_channel).
    pub fn to_channels(&self, fps: f64) -> Result<Vec<Channel>, GltfAnimError> {
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(GltfAnimError::BadFps { fps });
        }
        if self.path == GltfPath::Rotation {
            return Err(GltfAnimError::NotRepresentable {
                what: "rotation components as scalar channels (use to_quat_channel)",
            });
        }
        let n = self.inputs.len();
        let frames: Vec<f64> = self.inputs.iter().map(|t| t * fps).collect();
        (0..self.stride)
            .map(|c| {
                let keys = (0..n)
                    .map(|k| {
                        let (f, v) = (frames[k], self.value(k)[c]);
                        match self.interpolation {
                            GltfInterpolation::Step => Key::constant(f, v),
                            GltfInterpolation::Linear => Key::linear(f, v),
                            GltfInterpolation::CubicSpline => {
                                let a = self.element(3 * k)[c];
                                let b = self.element(3 * k + 2)[c];
                                // Interval before and after the key (the first and last key
                                // mirror their only neighbour; those handles are unused).
                                let before = if k > 0 { k - 1 } else { 0 };
                                let after = if k + 1 < n { k } else { n - 2 };
                                let (dl, dr) = (
                                    self.inputs[before + 1] - self.inputs[before],
                                    self.inputs[after + 1] - self.inputs[after],
                                );
                                let left = DVec2::new(f - dl * fps / 3.0, v - a * dl / 3.0);
                                let right = DVec2::new(f + dr * fps / 3.0, v + b * dr / 3.0);
                                Key::new(f, v).with_free_handles(left, right)
                            }
                        }
                    })
                    .collect();
                Channel::new(keys, ChannelOptions::DEFAULT)
                    .map_err(|error| GltfAnimError::ToChannel { component: c, error })
            })
            .collect()
    }

    /// A rotation sampler as a [`QuatChannel`] with time in frames: STEP becomes
    /// [`QuatInterpolation::Step`], LINEAR [`QuatInterpolation::Slerp`] (the spec's shortest
    /// arc). Keys are normalised first (file data is unit to `f32` precision, or to the
    /// quantisation step of integer data). CUBICSPLINE (a normalised Hermite in ℝ⁴) has no
    /// exact quaternion-channel equivalent and is an error.
    pub fn to_quat_channel(&self, fps: f64) -> Result<QuatChannel, GltfAnimError> {
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(GltfAnimError::BadFps { fps });
        }
        if self.path != GltfPath::Rotation {
            return Err(GltfAnimError::NotRepresentable {
                what: "a non-rotation sampler as rotations",
            });
        }
        let interpolation = match self.interpolation {
            GltfInterpolation::Step => QuatInterpolation::Step,
            GltfInterpolation::Linear => QuatInterpolation::Slerp,
            GltfInterpolation::CubicSpline => {
                return Err(GltfAnimError::NotRepresentable {
                    what: "CUBICSPLINE rotations as a quaternion channel",
                });
            }
        };
        let mut keys = Vec::with_capacity(self.inputs.len());
        for (k, &t) in self.inputs.iter().enumerate() {
            let q = DQuat::from_slice(self.value(k));
            let q = try_normalize(q, k).map_err(|error| {
                GltfAnimError::ToQuatChannel(QuatChannelError::Value { index: k, error })
            })?;
            keys.push(QuatKey::new(t * fps, q));
        }
        QuatChannel::new(&keys, interpolation).map_err(GltfAnimError::ToQuatChannel)
    }
}

fn normalize(v: &mut [f64]) {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
}

/// One animation channel of a glTF document: which node property its sampler drives.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfChannel {
    /// Index of the animation in the document.
    pub animation: usize,
    /// The animation's name, if it has one.
    pub animation_name: Option<String>,
    /// Index of the channel within its animation.
    pub channel: usize,
    /// Index of the target node.
    pub node: usize,
    /// The target node's name, if it has one.
    pub node_name: Option<String>,
    /// The sampler (its path is the animated property).
    pub sampler: GltfSampler,
}

impl GltfChannel {
    /// A display name: `"<node>.<path>"`, where `<node>` is the node's name or `node<i>`,
    /// prefixed by `"<animation>/"` (name or `animation<i>`) when `with_animation` is set.
    pub fn name(&self, with_animation: bool) -> String {
        let node = self.node_name.clone().unwrap_or_else(|| format!("node{}", self.node));
        let base = format!("{node}.{}", self.sampler.path().name());
        if with_animation {
            let anim = self
                .animation_name
                .clone()
                .unwrap_or_else(|| format!("animation{}", self.animation));
            format!("{anim}/{base}")
        } else {
            base
        }
    }
}

/// Values of one channel at a list of times (see [`evaluate_channels`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GltfChannelValues {
    /// Unique display name ([`GltfChannel::name`], with the animation prefix when the document
    /// has more than one animation).
    pub name: String,
    /// The animated property.
    pub path: GltfPath,
    /// `values[i]`: the channel's value at `times[i]` (`stride` scalars; rotations
    /// `[x, y, z, w]`).
    pub values: Vec<Vec<f64>>,
}

/// Evaluates every channel at every time (seconds): one [`GltfChannelValues`] per channel, in
/// document order.
///
/// ```
/// # #[cfg(feature = "gltf")] {
/// use inbetween_curves::{GltfPath, evaluate_channels, read_gltf_channels};
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gltf/06_gltf_samplers.glb");
/// let channels = read_gltf_channels(file).unwrap();
/// let values = evaluate_channels(&channels, &[0.0, 0.5, 1.0]);
/// let linear = values.iter().find(|v| v.name == "linear_translation.translation").unwrap();
/// assert_eq!(linear.path, GltfPath::Translation);
/// assert_eq!(linear.values[0], vec![0.0, 0.0, 0.0]); // first key, as stored
/// # }
/// ```
pub fn evaluate_channels(channels: &[GltfChannel], times: &[f64]) -> Vec<GltfChannelValues> {
    let multi = channels.iter().any(|c| c.animation != channels[0].animation);
    channels
        .iter()
        .map(|c| GltfChannelValues {
            name: c.name(multi),
            path: c.sampler.path(),
            values: times.iter().map(|&t| c.sampler.eval(t)).collect(),
        })
        .collect()
}

/// Reads every animation channel of a `.gltf` or `.glb` file (external buffers are resolved
/// next to the file).
#[cfg(feature = "gltf")]
pub fn read_gltf_channels(path: impl AsRef<Path>) -> Result<Vec<GltfChannel>, GltfAnimError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| GltfAnimError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    read_gltf_channels_from_slice(&bytes, path.parent())
}

/// Reads every animation channel from the bytes of a `.gltf` (JSON) or `.glb` document.
/// `base`: the folder for external buffer files (`None`: only embedded GLB and `data:` buffers
/// can be loaded).
#[cfg(feature = "gltf")]
pub fn read_gltf_channels_from_slice(
    bytes: &[u8],
    base: Option<&Path>,
) -> Result<Vec<GltfChannel>, GltfAnimError> {
    use gltf::animation::Property;
    use gltf::animation::util::ReadOutputs;

    let parse = |e: gltf::Error| GltfAnimError::Parse { message: e.to_string() };
    let doc = gltf::Gltf::from_slice(bytes).map_err(parse)?;
    let base = match base {
        Some(b) => Some(b),
        None if doc.document.buffers().any(
            |b| matches!(b.source(), gltf::buffer::Source::Uri(u) if !u.starts_with("data:")),
        ) =>
        {
            return Err(GltfAnimError::Parse {
                message: "the document refers to external buffer files; read it from a path".into(),
            });
        }
        None => None,
    };
    let gltf::Gltf { document, blob } = doc;
    let buffers = gltf::import_buffers(&document, base, blob).map_err(parse)?;
    let mut out = Vec::new();
    for anim in document.animations() {
        for (ci, ch) in anim.channels().enumerate() {
            let ai = anim.index();
            let missing = |what| GltfAnimError::MissingData { animation: ai, channel: ci, what };
            let reader = ch.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let inputs: Vec<f64> =
                reader.read_inputs().ok_or(missing("input"))?.map(f64::from).collect();
            let outputs: Vec<f64> = match reader.read_outputs().ok_or(missing("output"))? {
                ReadOutputs::Translations(it) | ReadOutputs::Scales(it) => {
                    it.flat_map(|v| v.map(f64::from)).collect()
                }
                ReadOutputs::Rotations(r) => r.into_f32().flat_map(|v| v.map(f64::from)).collect(),
                ReadOutputs::MorphTargetWeights(w) => w.into_f32().map(f64::from).collect(),
            };
            let path = match ch.target().property() {
                Property::Translation => GltfPath::Translation,
                Property::Rotation => GltfPath::Rotation,
                Property::Scale => GltfPath::Scale,
                Property::MorphTargetWeights => GltfPath::Weights,
            };
            let interpolation = match ch.sampler().interpolation() {
                gltf::animation::Interpolation::Step => GltfInterpolation::Step,
                gltf::animation::Interpolation::Linear => GltfInterpolation::Linear,
                gltf::animation::Interpolation::CubicSpline => GltfInterpolation::CubicSpline,
            };
            let sampler = GltfSampler::new(interpolation, path, inputs, outputs).map_err(|e| {
                GltfAnimError::Channel { animation: ai, channel: ci, error: Box::new(e) }
            })?;
            let node = ch.target().node();
            out.push(GltfChannel {
                animation: ai,
                animation_name: anim.name().map(str::to_owned),
                channel: ci,
                node: node.index(),
                node_name: node.name().map(str::to_owned),
                sampler,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;
    use std::collections::HashMap;
    #[cfg(not(feature = "gltf"))]
    use std::path::Path;

    /// The spec formulas in f64 on f32 data agree with `gltf_ref.py` (numpy, same formulas) to
    /// rounding; the issue's bar is 1e-6.
    const GLTF_TOL: f64 = 1e-6;
    /// What we actually expect from identical formulas in f64.
    const SAME_FORMULA_TOL: f64 = 1e-12;

    fn data(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf").join(name)
    }

    fn json(name: &str) -> Value {
        serde_json::from_str(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
    }

    fn f32r(v: &Value) -> f64 {
        f64::from(v.as_f64().unwrap() as f32)
    }

    /// The golden samples: sampler name → [(t, values)].
    fn goldens() -> HashMap<String, Vec<(f64, Vec<f64>)>> {
        let out = json("06_gltf_samplers.out.json");
        let mut m = HashMap::new();
        for (name, rows) in out["samplers"].as_object().unwrap() {
            let rows = rows
                .as_array()
                .unwrap()
                .iter()
                .map(|r| {
                    let t = r[0].as_f64().unwrap();
                    let v = r[1].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                    (t, v)
                })
                .collect();
            m.insert(name.clone(), rows);
        }
        m
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn samplers_match_gltf_ref_goldens() {
        let spec = json("06_gltf_samplers.json");
        let gold = goldens();
        let mut checked = 0;
        for s in spec["samplers"].as_array().unwrap() {
            let name = s["name"].as_str().unwrap();
            let interp =
                GltfInterpolation::from_name(s["interpolation"].as_str().unwrap()).unwrap();
            let path = GltfPath::from_name(s["path"].as_str().unwrap()).unwrap();
            let inputs = s["input"].as_array().unwrap().iter().map(f32r).collect();
            let outputs = s["output"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|row| match row {
                    Value::Array(a) => a.iter().map(f32r).collect::<Vec<_>>(),
                    x => vec![f32r(x)],
                })
                .collect();
            let sampler = GltfSampler::new(interp, path, inputs, outputs).unwrap();
            let mut worst: f64 = 0.0;
            for (t, want) in &gold[name] {
                worst = worst.max(max_diff(&sampler.eval(*t), want));
                checked += 1;
            }
            assert!(worst <= SAME_FORMULA_TOL, "{name}: max |Δ| = {worst:e}");
            assert!(worst <= GLTF_TOL);
        }
        assert_eq!(checked, 10 * 121);
    }

    #[cfg(feature = "gltf")]
    #[test]
    fn glb_file_matches_gltf_ref_goldens() {
        let channels = read_gltf_channels(data("06_gltf_samplers.glb")).unwrap();
        assert_eq!(channels.len(), 9); // weights need a mesh: they are not in the GLB
        let gold = goldens();
        let times: Vec<f64> = gold["step_translation"].iter().map(|(t, _)| *t).collect();
        let values = evaluate_channels(&channels, &times);
        for (ch, vals) in channels.iter().zip(&values) {
            let node = ch.node_name.as_deref().unwrap();
            assert_eq!(vals.name, format!("{node}.{}", ch.sampler.path().name()));
            let g = &gold[node];
            let worst =
                vals.values.iter().zip(g).map(|(v, (_, w))| max_diff(v, w)).fold(0.0, f64::max);
            assert!(worst <= SAME_FORMULA_TOL, "{node}: max |Δ| = {worst:e}");
        }
    }

    /// three.js evaluates in f32 (its interpolants and `Quaternion.slerpFlat`), so it differs
    /// from the f64 spec formulas by ~1e-7 (research: ≤ 1.2e-7 on 06).
    #[cfg(feature = "gltf")]
    const THREE_TOL: f64 = 1e-6;

    /// Largest difference from three.js's samples (`three_check.mjs` output, by node name);
    /// rotations compared up to sign.
    #[cfg(feature = "gltf")]
    fn max_diff_three(channels: &[GltfChannel], times: &[f64], three_file: &str) -> f64 {
        let three = json(three_file);
        let samples = three["samples"].as_object().unwrap();
        let mut worst: f64 = 0.0;
        let mut seen = 0;
        for ch in channels {
            let Some(rows) = samples.get(ch.node_name.as_deref().unwrap()) else { continue };
            seen += 1;
            for (row, &t) in rows.as_array().unwrap().iter().zip(times) {
                let theirs: Vec<f64> =
                    row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                let mut mine = ch.sampler.eval(t);
                if ch.sampler.path() == GltfPath::Rotation
                    && mine.iter().zip(&theirs).map(|(a, b)| a * b).sum::<f64>() < 0.0
                {
                    mine.iter_mut().for_each(|x| *x = -*x);
                }
                worst = worst.max(max_diff(&mine, &theirs));
            }
        }
        assert_eq!(seen, channels.len(), "every channel has three.js samples");
        worst
    }

    #[cfg(feature = "gltf")]
    #[test]
    fn glb_matches_three_js() {
        let channels = read_gltf_channels(data("06_gltf_samplers.glb")).unwrap();
        let times: Vec<f64> = goldens()["step_translation"].iter().map(|(t, _)| *t).collect();
        let worst = max_diff_three(&channels, &times, "06_gltf_samplers.three.json");
        assert!(worst <= THREE_TOL, "max |Δ| vs three.js = {worst:e}");
        let channels = read_gltf_channels(data("samplers2.glb")).unwrap();
        let times: Vec<f64> = json("samplers2.out.json")["times"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_f64().unwrap())
            .collect();
        let worst = max_diff_three(&channels, &times, "samplers2.three.json");
        assert!(worst <= THREE_TOL, "samplers2: max |Δ| vs three.js = {worst:e}");
    }

    /// Morph weights (3 samplers, 2 targets), normalised int16 / int8 rotations, two
    /// animations; the same document as GLB, as `.gltf` with an external `.bin`, and with a
    /// `data:` URI.
    #[cfg(feature = "gltf")]
    #[test]
    fn weights_quantized_rotations_and_buffer_kinds_match_goldens() {
        let gold = json("samplers2.out.json");
        let times: Vec<f64> =
            gold["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
        let embedded = std::fs::read(data("samplers2_embedded.gltf")).unwrap();
        let docs = [
            read_gltf_channels(data("samplers2.glb")).unwrap(),
            read_gltf_channels(data("samplers2.gltf")).unwrap(),
            read_gltf_channels_from_slice(&embedded, None).unwrap(),
        ];
        for channels in &docs {
            assert_eq!(channels.len(), 6);
            let values = evaluate_channels(channels, &times);
            for v in &values {
                let rows =
                    gold["channels"][&v.name].as_array().unwrap_or_else(|| panic!("{}", v.name));
                let mut worst: f64 = 0.0;
                for (mine, row) in v.values.iter().zip(rows) {
                    let want: Vec<f64> =
                        row[1].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
                    worst = worst.max(max_diff(mine, &want));
                }
                // Integer decoding is done in f32 by the reader and in f64-then-f32 by the
                // reference: at most one f32 ulp apart.
                assert!(worst <= GLTF_TOL, "{}: max |Δ| = {worst:e}", v.name);
            }
            assert_eq!(values[0].name, "A/morph_linear.weights");
            assert_eq!(values[3].path, GltfPath::Rotation);
            assert_eq!(channels[0].sampler.stride(), 2);
        }
        // External buffers need a base folder.
        let ext = std::fs::read(data("samplers2.gltf")).unwrap();
        assert!(matches!(
            read_gltf_channels_from_slice(&ext, None),
            Err(GltfAnimError::Parse { .. })
        ));
    }

    /// The 06 samplers as key-frame channels (frames at 24 fps): identical values.
    #[test]
    fn samplers_convert_exactly_to_channels() {
        let spec = json("06_gltf_samplers.json");
        let gold = goldens();
        let fps = 24.0;
        let mut converted = 0;
        for s in spec["samplers"].as_array().unwrap() {
            let name = s["name"].as_str().unwrap();
            let interp =
                GltfInterpolation::from_name(s["interpolation"].as_str().unwrap()).unwrap();
            let path = GltfPath::from_name(s["path"].as_str().unwrap()).unwrap();
            let inputs = s["input"].as_array().unwrap().iter().map(f32r).collect();
            let outputs = s["output"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|row| match row {
                    Value::Array(a) => a.iter().map(f32r).collect::<Vec<_>>(),
                    x => vec![f32r(x)],
                })
                .collect();
            let sampler = GltfSampler::new(interp, path, inputs, outputs).unwrap();
            if path == GltfPath::Rotation {
                match sampler.to_quat_channel(fps) {
                    Ok(ch) => {
                        for (t, want) in &gold[name] {
                            let q = ch.eval(t * fps);
                            let w = DQuat::from_slice(want);
                            // Keys normalised from f32 (the golden is not): ≤ 1e-7 apart.
                            let d = (q - w).length().min((q + w).length());
                            assert!(d < 1e-6, "{name} {t}: {d:e}");
                        }
                        converted += 1;
                    }
                    Err(e) => {
                        assert_eq!(interp, GltfInterpolation::CubicSpline, "{e}");
                        assert!(matches!(e, GltfAnimError::NotRepresentable { .. }));
                    }
                }
                assert!(sampler.to_channels(fps).is_err());
                continue;
            }
            let channels = sampler.to_channels(fps).unwrap();
            assert_eq!(channels.len(), sampler.stride());
            let mut worst: f64 = 0.0;
            for (t, want) in &gold[name] {
                let got: Vec<f64> = channels.iter().map(|c| c.eval(t * fps)).collect();
                worst = worst.max(max_diff(&got, want));
            }
            assert!(worst <= 1e-9, "{name}: {worst:e}");
            converted += 1;
        }
        assert_eq!(converted, 9);
        let s =
            GltfSampler::new(GltfInterpolation::Linear, GltfPath::Scale, vec![0.0], vec![1.0; 3])
                .unwrap();
        assert!(matches!(s.to_channels(0.0), Err(GltfAnimError::BadFps { .. })));
        assert!(matches!(s.to_quat_channel(24.0), Err(GltfAnimError::NotRepresentable { .. })));
    }

    #[test]
    fn linear_rotation_equals_quat_channel_slerp() {
        use crate::quat_channel::{QuatChannel, QuatInterpolation, QuatKey};
        use geom::DQuat;
        let qs = [DQuat::IDENTITY, DQuat::from_rotation_y(2.5), -DQuat::from_rotation_x(1.0)];
        let times = [0.0, 0.5, 2.0];
        let outputs = qs.iter().flat_map(|q| q.to_array()).collect();
        let s = GltfSampler::new(
            GltfInterpolation::Linear,
            GltfPath::Rotation,
            times.to_vec(),
            outputs,
        )
        .unwrap();
        let keys: Vec<QuatKey> = times.iter().zip(qs).map(|(&t, q)| QuatKey::new(t, q)).collect();
        let ch = QuatChannel::new(&keys, QuatInterpolation::Slerp).unwrap();
        for i in 0..=40 {
            let t = i as f64 * 0.05;
            let a = DQuat::from_slice(&s.eval(t));
            let b = ch.eval(t);
            assert!((a.dot(b).abs() - 1.0).abs() < 1e-12, "{t}");
        }
    }

    #[test]
    fn cubic_spline_closed_form_and_clamping() {
        // One segment of length 2 s from 0 to 1 with out-tangent 0.5/s and in-tangent 0:
        // v(s) = h00·0 + 2(s³−2s²+s)·0.5 + h01·1.
        let outputs = vec![9.0, 0.0, 0.5, 0.0, 1.0, 9.0];
        let s = GltfSampler::new(
            GltfInterpolation::CubicSpline,
            GltfPath::Weights,
            vec![1.0, 3.0],
            outputs,
        )
        .unwrap();
        assert_eq!(s.stride(), 1);
        for i in 0..=10 {
            let u = f64::from(i) / 10.0;
            let want = (u * u * u - 2.0 * u * u + u) + (-2.0 * u * u * u + 3.0 * u * u);
            assert!((s.eval(1.0 + 2.0 * u)[0] - want).abs() < 1e-15);
        }
        // Clamped outside; the unused a_1 / b_n (9.0) never leak.
        assert_eq!(s.eval(-5.0), vec![0.0]);
        assert_eq!(s.eval(7.0), vec![1.0]);
        assert_eq!(s.eval(f64::NAN), vec![0.0]);
    }

    #[test]
    fn bad_samplers_name_the_problem() {
        use GltfAnimError as E;
        let lin = GltfInterpolation::Linear;
        let e = GltfSampler::new(
            GltfInterpolation::CubicSpline,
            GltfPath::Translation,
            vec![0.0],
            vec![0.0; 9],
        );
        assert_eq!(e.unwrap_err(), E::TooFewKeys { needed: 2, got: 1 });
        let e = GltfSampler::new(lin, GltfPath::Translation, vec![0.0, 0.0], vec![0.0; 6]);
        assert_eq!(e.unwrap_err(), E::TimesNotIncreasing { index: 1 });
        let e =
            GltfSampler::new(lin, GltfPath::Translation, vec![0.0, f64::INFINITY], vec![0.0; 6]);
        assert_eq!(e.unwrap_err(), E::NonFiniteTime { index: 1 });
        let e = GltfSampler::new(lin, GltfPath::Translation, vec![0.0, 1.0], vec![0.0; 5]);
        assert_eq!(e.unwrap_err(), E::OutputCount { keys: 2, per_key: 3, got: 5 });
        let e = GltfSampler::new(lin, GltfPath::Weights, vec![0.0, 1.0], vec![0.0; 5]);
        assert_eq!(e.unwrap_err(), E::OutputCount { keys: 2, per_key: 0, got: 5 });
        let e = GltfSampler::new(
            lin,
            GltfPath::Scale,
            vec![0.0, 1.0],
            vec![0.0, 0.0, 0.0, 1.0, f64::NAN, 1.0],
        );
        assert_eq!(e.unwrap_err(), E::NonFiniteValue { element: 1 });
        let e = GltfSampler::new(
            lin,
            GltfPath::Rotation,
            vec![0.0, 1.0],
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5],
        );
        assert_eq!(e.unwrap_err(), E::NonUnitQuaternion { key: 1, norm: 0.5 });
        assert!(GltfInterpolation::from_name("CUBIC").is_err());
        assert!(GltfPath::from_name("position").unwrap_err().to_string().contains("position"));
        #[cfg(feature = "gltf")]
        {
            assert!(matches!(
                read_gltf_channels_from_slice(b"not gltf", None),
                Err(E::Parse { .. })
            ));
            assert!(matches!(read_gltf_channels("/nonexistent/x.glb"), Err(E::Io { .. })));
        }
    }
}
