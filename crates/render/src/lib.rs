//! CPU preview renderer of inbetween.
//!
//! A z-buffer triangle rasterizer for previews of animated scenes, with no GPU:
//!
//! - [`Camera`]: perspective camera (position, look-at, up, vertical field of view, near/far);
//!   right-handed, Y up, looking down −Z. [`Camera::turntable`] orbits a bounding box.
//! - [`render`]: meshes ([`MeshItem`]) with [`Shading::Flat`] or [`Shading::Smooth`] shading
//!   under a key light, a fill light and ambient light ([`Lights`], formula there), optional
//!   [`Wireframe`] over the shading, depth-tested 3D [`Line3`] segments and [`Point3`] sprites
//!   (lattice cages and control points: [`DrawList::lattice`]), `s × s` supersampling
//!   antialiasing, and 2D overlays ([`Shape2`]: strokes and fills through tiny-skia, bitmap
//!   text).
//! - [`contact_sheet`]: a grid of frames with labels in a built-in 5 × 7 bitmap font;
//!   [`turntable`]: a turntable sequence.
//! - [`render_frame`]: previews of evaluated scene frames ([`scene::Frame`](::scene::Frame)) with the scene's
//!   camera, image size and background.
//!
//! # Determinism
//! Work is split into bands of rows that are each computed from the same inputs in the same
//! order, so the output bytes do not depend on the number of threads (see [`BAND_ROWS`]).
//!
//! # Colour
//! Colours in the API are sRGB in `[0, 1]`; lighting, supersampling and line colours are
//! computed in linear light, and the output [`Raster`](geom::Raster) is sRGB with straight alpha
//! (background pixels keep the background's alpha). `Raster::to_rgba8` gives 8-bit bytes.
//!
//! # Testing oracle
//! The golden images under `tests/golden/` (64 × 64: a flat-shaded cube, a wireframe UV sphere,
//! a lattice cage with control points around a cube, 2D strokes and fills) are made by
//! `tests/reference/render_ref.py`, an independent numpy renderer that casts one ray per pixel
//! centre against the analytic scene (Möller–Trumbore triangles, capsules for lines, discs for
//! points, point-in-polygon and distance-to-curve for 2D) and applies the documented shading
//! formula; it shares no code with this crate. Pixels whose reference value changes when the
//! sample point moves by 1/100 px (1/4 px for tiny-skia's flattened 2D curves) are listed in
//! `*.unstable.png` and skipped; every other pixel must match within 2/255 per channel.
//! Blender was not used as the oracle: Workbench's studio lighting and colour management cannot
//! be matched to a documented formula exactly. Analytic tests cover the rest: projected area of
//! a square, the silhouette of a sphere, smooth shading against the exact sphere normal,
//! depth order, watertight shared edges, determinism across thread counts.
//!
//! # Example
//! ```
//! use geom::{DAffine3, DVec3, Mesh};
//! use render::{Camera, DrawList, Material, RenderSettings, render};
//! let cube = Mesh::unit_cube();
//! let mut list = DrawList::new();
//! list.mesh(&cube, DAffine3::IDENTITY, Material::DEFAULT);
//! let cam = Camera::look_at(DVec3::new(2.0, 1.5, 3.0), DVec3::ZERO);
//! let img = render(&list, &cam, &RenderSettings::DEFAULT.with_size(64, 48)).unwrap();
//! assert_eq!((img.width(), img.height()), (64, 48));
//! // The centre pixel shows the cube, a corner pixel the background.
//! assert_ne!(img.get(32, 24), img.get(0, 0));
//! ```

mod camera;
mod font;
mod frame;
mod overlay;
mod pipeline;
mod scene;
mod sheet;

pub use camera::Camera;
pub use font::{CELL_H, CELL_W, draw_text, text_width};
pub use frame::{FrameStyle, PALETTE, frame_camera, frame_draw_list, render_frame};
pub use overlay::{Cap, Join, Path2, PathCmd, Shape2, draw_shapes};
pub use pipeline::{BAND_ROWS, Renderer, render};
pub use scene::{
    DrawList, Light, LightSpace, Lights, Line3, Line3Style, Material, MeshItem, Point3,
    RenderSettings, Shading, Wireframe, lattice_lines,
};
pub use sheet::{SheetOptions, contact_sheet, turntable};

use std::fmt;

/// Why an image could not be rendered.
#[derive(Clone, Debug, PartialEq)]
pub enum RenderError {
    /// A camera field is unusable.
    BadCamera {
        /// What is wrong.
        reason: &'static str,
    },
    /// Image width or height is 0 or above 16384.
    BadImageSize {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// Supersampling factor outside 1 to 8.
    BadSupersample {
        /// The factor given.
        factor: u32,
    },
    /// A mesh vertex is NaN or infinite.
    NonFiniteVertex {
        /// Index of the mesh in the draw list.
        mesh: usize,
        /// Vertex index in that mesh.
        vertex: usize,
    },
    /// Some other value is NaN, infinite or negative where it must not be.
    NonFinite {
        /// Which kind of value.
        what: &'static str,
        /// Its index in its list.
        index: usize,
    },
    /// An overlay path has no drawable segment.
    EmptyPath {
        /// Index of the shape in the overlay.
        index: usize,
    },
    /// A contact sheet was asked for with no frames.
    NoFrames,
    /// A contact sheet's frames differ in size.
    FrameSizeMismatch {
        /// Index of the first frame that differs.
        index: usize,
        /// Size of frame 0.
        expected: (u32, u32),
        /// Its size.
        got: (u32, u32),
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::BadCamera { reason } => write!(f, "bad camera: {reason}"),
            RenderError::BadImageSize { width, height } => {
                write!(f, "image size {width}×{height} is not allowed (1 to 16384 per side)")
            }
            RenderError::BadSupersample { factor } => {
                write!(f, "supersampling factor {factor} is not allowed (1 to 8)")
            }
            RenderError::NonFiniteVertex { mesh, vertex } => {
                write!(f, "mesh {mesh}: vertex {vertex} is not finite")
            }
            RenderError::NonFinite { what, index } => {
                write!(f, "{what} {index} is not finite (or negative where a size is expected)")
            }
            RenderError::EmptyPath { index } => write!(f, "overlay shape {index}: empty path"),
            RenderError::NoFrames => write!(f, "a contact sheet needs at least one frame"),
            RenderError::FrameSizeMismatch { index, expected, got } => write!(
                f,
                "frame {index} is {}×{}, but frame 0 is {}×{}",
                got.0, got.1, expected.0, expected.1
            ),
        }
    }
}

impl std::error::Error for RenderError {}
