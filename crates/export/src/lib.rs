//! File exporters of inbetween.
//!
//! - [`GltfDocument`]: glTF 2.0 scenes as `.glb` — meshes (with normals), morph targets with
//!   `mesh.extras.targetNames` and weight animation, node TRS animation (STEP / LINEAR where
//!   exact, lossless CUBICSPLINE from Bézier handles at ⅓, otherwise resampled within a
//!   stated error: [`Sampler`]), perspective cameras. Time 0 is the scene's first frame (see
//!   the [`gltf`](crate::GltfDocument) docs).
//! - [`scene_document`]: a glTF document of evaluated scene frames (hierarchy, sampled TRS,
//!   deforming meshes as morph targets, the active camera).
//! - [`save_obj`] / [`save_obj_sequence`]: OBJ meshes and per-frame OBJ sequences.
//! - [`PointCache`]: USD text (`.usda`) point caches with time-sampled points.
//! - [`encode_gif`] (global palette, changed-rectangle frames) and [`encode_apng`].
//! - [`encode_video`]: MP4 (H.264) / `WebM` (VP9) through an `ffmpeg` on `PATH`.
//! - [`write_atomic`]: every file is written as `NAME.part` and renamed.
//! - [`frame_path`]: `frame_####.png` / `frame_%04d.png` patterns.
//!
//! Text numbers (OBJ, USDA) are the shortest decimals that read back to the same float
//! ([`fmt_f64`], via `ryu`).

mod anim;
mod atomic;
mod gltf;
mod num;
mod obj;
mod pattern;
mod scene_gltf;
mod usda;
mod video;

pub use anim::{apng_delay, encode_apng, encode_gif, gif_delays, save_apng, save_gif};
pub use atomic::{part_path, write_atomic, write_bytes_atomic};
pub use gltf::{
    BezierKey, GltfCamera, GltfDocument, GltfMesh, GltfNode, Interp, MorphTarget, Sampler, Track,
    TrackTarget, baked_morph_document, write_glb,
};
pub use num::{fmt_f32, fmt_f64};
pub use obj::{save_obj, save_obj_sequence, write_obj};
pub use pattern::frame_path;
pub use scene_gltf::scene_document;
pub use usda::{PointCache, save_point_cache, validate_point_cache, write_point_cache};
pub use video::{
    FFMPEG_HINT, VideoFormat, encode_video, encode_video_with, find_ffmpeg, find_in_path,
};

use std::fmt;
use std::path::Path;

/// Why an export failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ExportError {
    /// Reading or writing a file failed.
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Which kind of value.
        what: &'static str,
        /// Its index.
        index: usize,
        /// The frame, mesh or track it belongs to.
        frame: usize,
    },
    /// Two lists that must match in length do not.
    LengthMismatch {
        /// Which lists.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// Nothing to export (no samples or keys).
    NoSamples,
    /// No frames given to an image or video encoder.
    NoFrames,
    /// Frames differ in size.
    FrameSizeMismatch {
        /// First frame that differs.
        index: usize,
        /// Size of frame 0.
        expected: (u32, u32),
        /// Its size.
        got: (u32, u32),
    },
    /// Frames per second not positive and finite.
    BadFps {
        /// The value given.
        fps: f64,
    },
    /// Key or sample times are not strictly increasing (after conversion to glTF's `f32`
    /// seconds, for glTF).
    TimesNotIncreasing {
        /// Index of the first key that is not after its predecessor.
        index: usize,
    },
    /// A glTF track has keys before the document's start frame.
    BeforeStart {
        /// Track index.
        track: usize,
    },
    /// Bézier handles not at ⅓ of their segments: CUBICSPLINE would not be exact.
    HandlesNotAtThirds {
        /// Key index.
        key: usize,
    },
    /// A name that the format does not allow.
    BadName {
        /// The name.
        name: String,
    },
    /// An index out of range.
    BadIndex {
        /// What it indexes.
        what: &'static str,
        /// The index.
        index: usize,
        /// The list's length.
        len: usize,
    },
    /// A node has two parents, is its own ancestor, or is a root and a child.
    BadHierarchy {
        /// The node.
        node: usize,
    },
    /// A weight track on a node whose mesh has no morph targets.
    NoMorphTargets {
        /// Track index.
        track: usize,
    },
    /// A mesh without faces.
    EmptyMesh {
        /// Mesh index.
        mesh: usize,
    },
    /// Camera with a field of view outside (0, π), `znear ≤ 0`, `zfar ≤ znear` or a bad aspect.
    BadCamera {
        /// Camera name.
        name: String,
    },
    /// An encoder failed.
    Encode {
        /// The format.
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// No `ffmpeg` on `PATH` (see [`FFMPEG_HINT`]).
    FfmpegNotFound,
    /// A scene object's mesh changes topology between frames (glTF morph targets need one).
    TopologyChanges {
        /// The object's name.
        object: String,
    },
    /// ffmpeg ran and failed.
    FfmpegFailed {
        /// Its exit code.
        status: Option<i32>,
        /// Its error output.
        message: String,
    },
}

impl ExportError {
    pub(crate) fn io(path: &Path, e: std::io::Error) -> ExportError {
        ExportError::Io { path: path.display().to_string(), message: e.to_string() }
    }
}

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ExportError::*;
        match self {
            Io { path, message } => write!(f, "{path}: {message}"),
            NonFinite { what, index, frame } => {
                write!(f, "{what} {index} (of frame/mesh/track {frame}) is not finite")
            }
            LengthMismatch { what, expected, got } => {
                write!(f, "{what}: {got} given, {expected} expected")
            }
            NoSamples => write!(f, "nothing to export: no keys or samples"),
            NoFrames => write!(f, "no frames to encode"),
            FrameSizeMismatch { index, expected, got } => write!(
                f,
                "frame {index} is {}×{}, but frame 0 is {}×{}",
                got.0, got.1, expected.0, expected.1
            ),
            BadFps { fps } => write!(f, "frames per second must be positive and finite, not {fps}"),
            TimesNotIncreasing { index } => {
                write!(f, "key {index} is not after the key before it")
            }
            BeforeStart { track } => {
                write!(f, "track {track} has keys before the start frame (glTF time 0)")
            }
            HandlesNotAtThirds { key } => write!(
                f,
                "key {key}: Bézier handles are not at 1/3 of the segment, so CUBICSPLINE \
                 would not be exact (resample instead)"
            ),
            BadName { name } => write!(f, "{name:?} is not a valid name here"),
            BadIndex { what, index, len } => {
                write!(f, "{what} index {index} is out of range (there are {len})")
            }
            BadHierarchy { node } => {
                write!(f, "node {node} has two parents or is its own ancestor")
            }
            NoMorphTargets { track } => {
                write!(f, "track {track} animates weights of a node without morph targets")
            }
            EmptyMesh { mesh } => write!(f, "mesh {mesh} has no faces"),
            BadCamera { name } => {
                write!(f, "camera {name:?} has an unusable field of view or range")
            }
            Encode { format, message } => write!(f, "{format} encoding failed: {message}"),
            TopologyChanges { object } => write!(
                f,
                "object {object:?}: its mesh changes topology between frames, which glTF \
                 morph targets cannot express (export an OBJ sequence instead)"
            ),
            FfmpegNotFound => write!(f, "ffmpeg was not found on PATH: {FFMPEG_HINT}"),
            FfmpegFailed { status, message } => match status {
                Some(code) => write!(f, "ffmpeg failed (exit code {code}): {message}"),
                None => write!(f, "ffmpeg was killed: {message}"),
            },
        }
    }
}

impl std::error::Error for ExportError {}
