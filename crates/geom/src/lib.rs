//! Geometry types shared by every inbetween crate.
//!
//! - [`Mesh`]: indexed polygon meshes with triangulation, normals, adjacency and topology checks
//!   (boundary, manifoldness, closedness, Euler characteristic, genus), bounds and signed volume.
//! - [`Polyline2`]: open or closed 2D polylines with arc-length queries.
//! - [`Raster`]: RGBA `f32` images with `u8` views and sRGB ↔ linear conversion.
//! - [`predicates`]: exact orientation predicates (Shewchuk's adaptive arithmetic, through the
//!   `robust` crate).
//! - [`Aabb`]: axis-aligned bounding boxes.
//!
//! # Conventions
//! `f64` for geometry, right-handed, **Y up**; angles in radians. Images have pixel centres at
//! `(x + ½, y + ½)` with y pointing down. The vector types are glam's `f64` types, re-exported
//! here so that every crate uses the same ones.

mod aabb;
mod mesh;
mod polyline;
pub mod predicates;
mod raster;

pub use aabb::Aabb;
pub use glam::{DAffine2, DAffine3, DMat2, DMat3, DMat4, DQuat, DVec2, DVec3, DVec4, EulerRot};
pub use mesh::{Adjacency, Mesh, MeshError, Topology};
pub use polyline::{Polyline2, PolylineError};
pub use raster::{Raster, RasterError, linear_to_srgb, srgb_to_linear};
