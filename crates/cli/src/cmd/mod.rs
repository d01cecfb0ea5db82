//! One module per subcommand: an argument struct (clap) and a `run` function.

pub(crate) mod blend;
pub(crate) mod curve;
pub(crate) mod deform;
pub(crate) mod demo;
pub(crate) mod eval;
pub(crate) mod mesh;
pub(crate) mod morph;
pub(crate) mod render;
pub(crate) mod serve;
pub(crate) mod shape;
pub(crate) mod tween2d;
