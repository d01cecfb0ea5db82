//! File formats of inbetween.
//!
//! - Meshes: [`obj`], [`ply`] (ASCII and binary), [`stl`] (ASCII and binary), [`gltf`] (read);
//!   [`read_mesh`] and [`write_mesh`] choose the format by extension.
//! - Images: [`image`] reads PNG and JPEG into a [`geom::Raster`] and writes them.
//! - Output safety: [`write_atomic`] writes `NAME.part` and renames it, so a failed or
//!   interrupted write never leaves a half-written `NAME`.
//! - Numbers: [`fmt_f64`] writes the shortest text that reads back to the same `f64`.
//!
//! Every reader turns a malformed file into an [`Error`] that names the file, the line (text
//! formats) or byte offset (binary formats), and the problem. Readers refuse element counts
//! beyond [`Limits`] before allocating for them.

mod atomic;
mod error;
pub mod gltf;
pub mod image;
mod limits;
mod mesh_file;
mod number;
pub mod obj;
pub mod ply;
pub mod stl;

pub use atomic::{part_path, write_atomic, write_atomic_bytes};
pub use error::{Error, Location};
pub use limits::Limits;
pub use mesh_file::{MeshFormat, read_mesh, read_mesh_with, write_mesh};
pub use number::{fmt_f64, push_f64};
