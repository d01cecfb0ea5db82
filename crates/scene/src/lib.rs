//! The evaluation model of inbetween (Parent §4.2): what a scene *is*, independent of the
//! language that describes it.
//!
//! - Every animatable value is a **channel** (an avar, §4.2.3): `object.attr`, a scalar
//!   `f64`. Objects have `tx ty tz rx ry rz sx sy sz` (Maya's `translateX` … `scaleZ` are
//!   aliases) plus any custom avars. Rotation channels hold degrees, as scripts write them.
//! - A channel has at most one writer: its [`Track`] (command statements, keys, digitized
//!   samples) or a [`Program`] — an expression block, an actor (ASAS, §4.2.5) or an external
//!   program (the Rhai tier). A program may read its channel's track as `value`.
//! - Programs read channels; the same-frame reads form a dependency graph that is checked for
//!   cycles and sorted when the scene is built ([`SceneBuilder::build`]); reads of the previous
//!   frame (`prev`, other actors' channels) are not edges.
//! - Geometry and images flow through a dataflow network of [`Node`]s (§4.2.4) whose
//!   parameters are expressions over channels.
//! - [`Evaluator`] gives any [`Frame`]: channel values, object poses in the hierarchy, the
//!   camera and node outputs, with checkpointed replay for stateful scenes.
//!
//! The crate never touches the file system: assets come through an [`AssetLoader`].

mod ease;
mod eval;
pub mod expr;
mod loader;
mod model;
pub mod node;
mod noise;
mod span;
mod track;

pub use ease::Ease;
pub use eval::{
    CHECKPOINT_INTERVAL, CameraView, EvalError, Evaluator, Frame, MAX_TIME_READ_DEPTH, ObjectPose,
    Stats,
};
pub use loader::{AssetLoader, LoadError, MemoryAssets, NoAssets};
pub use model::{
    BuildError, CHANNEL_ALIASES, CameraSpec, Channel, ChannelId, CycleStep, ExternalProgram,
    Handler, LookAt, Object, ObjectId, Program, ProgramKind, Read, RotateOrder, Scene,
    SceneBuilder, Settings, TRANSFORM_CHANNELS, canonical_attr,
};
pub use node::{Lines, Node, NodeRegistry, Port, PortType, Value};
pub use noise::{noise3, random};
pub use span::Span;
pub use track::{
    Absolute, KeyCurve, Relative, Samples, SamplesError, Track, TrackBuilder, TrackError,
};
