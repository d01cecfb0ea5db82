//! Key-frame channels and the interpolation machinery under them (Parent §4.1).
//!
//! An **avar** (articulation variable) is a scalar that varies over time; a [`Channel`] holds
//! it as [`Key`]s and fills in every frame in between. Time is in frames (`f64`), values in
//! the channel's own units.
//!
//! - [`kernels`]: the formulas on any [`Vector`] — linear, step, step-next, Hermite, Bezier
//!   (with a robust monotone `x(s) = t` solve), Catmull-Rom (uniform, centripetal, chordal),
//!   cardinal, Kochanek–Bartels, uniform and non-uniform cubic B-splines, Fritsch–Carlson.
//! - [`easing`]: Penner's families exactly as Blender evaluates them, Parent's sine and
//!   parabolic ease-in/ease-out, smoothstep, CSS `cubic-bezier()` and `steps()`.
//! - [`Key`], [`Channel`]: per-segment [`Interpolation`], [`HandleType`]s (Blender's five, the
//!   Maya tangent types, TCB, monotone) recalculated as Blender's `fcurve.update()` does,
//!   [`AntiRegression`], [`Extrapolation`] (constant, linear, sloped, cycle, cycle-with-offset,
//!   oscillate, finite counts), Blender's [`Modifier`]s, dual-valued keys; value and
//!   derivative, a [`Cursor`] for sequential sampling and batch evaluation.
//! - [`Compat`]: exact f64 evaluation (default) or Blender's float32 behaviour.
//! - [`bake`]: sampling, simplification within an error bound, glTF `CUBICSPLINE` conversion.
//! - [`format`](mod@format): the Blender-compatible curve JSON (`blender_eval.py`'s schema, extended).
//! - Rotations: [`rotation`] (log/exp, slerp along the shortest, long or authored arc, squad,
//!   Bezier on S³, sign fixing), [`QuatChannel`] (step, slerp, squad, S³ Bezier, log-space
//!   Hermite; C¹ in time), [`EulerChannel`] and the [`euler_filter`].
//! - Space curves and speed control: [`Path3`] (Catmull-Rom uniform/centripetal/chordal,
//!   Kochanek–Bartels, Bezier, B-splines), [`ArcLengthTable`] (arc length, inverse arc length,
//!   constant-speed reparameterization), [`PathFollower`] (a distance–time [`Channel`] drives
//!   a point along a path, oriented by tangent + up, Frenet, banking or parallel transport).
//! - glTF: [`GltfSampler`] evaluates STEP / LINEAR / CUBICSPLINE exactly per the spec;
//!   `read_gltf_channels` (feature `gltf`, on by default) reads every channel of a
//!   `.gltf`/`.glb`, [`evaluate_channels`] samples them all.
//!
//! # Accuracy
//! In [`Compat::Exact`] every segment is evaluated in f64; the Bezier root is found to a few
//! ulps. [`Compat::Blender`] reproduces Blender 4.2 within 1e-4·max(1, |v|) (1e-5 on 99.9 % of
//! random samples, checked against committed bpy goldens).
//!
//! Arc-length functions take an `accuracy`: an absolute bound in the path's length units on
//! every returned length, and on the distance error of every inverse (see [`ArcLengthTable`]);
//! [`DEFAULT_ACCURACY`] is 1e-9.

mod arclen;
pub mod bake;
mod channel;
#[cfg(test)]
mod channel_tests;
mod compat;
mod dual;
pub mod easing;
mod euler;
#[cfg(test)]
mod fcurve_tests;
pub mod format;
mod gltf_anim;
mod handles;
pub mod kernels;
mod key;
mod modifier;
pub mod plot;
mod quat_channel;
pub mod rotation;
mod space_curve;
mod speed;

pub use channel::{
    AntiRegression, AutoSmoothing, Channel, ChannelError, ChannelOptions, Compat, Cursor,
    Extrapolation,
};
pub use easing::{Ease, EaseMode, PennerFamily, PennerParams};
pub use kernels::{CatmullRomKind, Vector, catmull_rom};
pub use key::{HandleType, Interpolation, Key, Tcb};
pub use modifier::{CycleMode, GeneratorFn, Modifier};

pub use arclen::{ArcLengthError, ArcLengthTable, DEFAULT_ACCURACY, segment_arclen};
pub use euler::{
    EulerChannel, EulerError, EulerOrder, euler_filter, euler_to_quat, quat_to_euler, unwrap_angle,
};
pub use gltf_anim::{
    GLTF_UNIT_TOLERANCE, GltfAnimError, GltfChannel, GltfChannelValues, GltfInterpolation,
    GltfPath, GltfSampler, evaluate_channels,
};
#[cfg(feature = "gltf")]
pub use gltf_anim::{read_gltf_channels, read_gltf_channels_from_slice};
pub use quat_channel::{
    QuatChannel, QuatChannelError, QuatInterpolation, QuatKey, unwrap_rotation_vectors,
};
pub use rotation::{RotationError, UNIT_TOLERANCE};
pub use space_curve::{Path3, PathError};
pub use speed::{
    DistanceUnit, Orientation, PARALLEL_TRANSPORT_STEPS_PER_SEGMENT, PathFollowError, PathFollower,
    PathFrame, TimeCurve, frenet_frame,
};
