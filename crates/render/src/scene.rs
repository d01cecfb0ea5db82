//! What to draw: meshes with materials, 3D lines and points, 2D overlays, lights, settings.

use crate::overlay::Shape2;
use geom::{DAffine3, DVec3, Mesh};

/// How a mesh surface is shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shading {
    /// One normal per face (the polygon's area-weighted normal).
    Flat,
    /// Normals interpolated across each triangle from the mesh's vertex normals
    /// ([`Mesh::vertex_normals`]), perspective-correct (Phong-style per-pixel lighting).
    Smooth,
}

/// Edges drawn over a shaded mesh (or alone, with [`Material::surface`] off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wireframe {
    /// Line colour, sRGB in `[0, 1]`.
    pub color: [f32; 3],
    /// Line width in output pixels.
    pub width: f64,
}

impl Wireframe {
    /// Dark grey, 1 px.
    pub const DEFAULT: Wireframe = Wireframe { color: [0.08, 0.08, 0.08], width: 1.0 };
}

/// Surface appearance of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Albedo, sRGB in `[0, 1]` (decoded to linear light for lighting).
    pub color: [f32; 3],
    /// Flat or smooth normals.
    pub shading: Shading,
    /// Whether the surface is filled at all (false: wireframe only, still hidden-line removed
    /// by other surfaces but not by this one).
    pub surface: bool,
    /// Optional edges over the surface: the mesh's polygon edges, not the triangulation's
    /// diagonals.
    pub wireframe: Option<Wireframe>,
    /// Skip faces whose front side points away from the camera.
    pub cull_back_faces: bool,
}

impl Material {
    /// Light grey, flat, filled, no wireframe, two-sided.
    pub const DEFAULT: Material = Material {
        color: [0.8, 0.8, 0.8],
        shading: Shading::Flat,
        surface: true,
        wireframe: None,
        cull_back_faces: false,
    };

    /// With another albedo (sRGB).
    pub fn with_color(self, color: [f32; 3]) -> Material {
        Material { color, ..self }
    }

    /// With another shading mode.
    pub fn with_shading(self, shading: Shading) -> Material {
        Material { shading, ..self }
    }

    /// With edges drawn over the surface.
    pub fn with_wireframe(self, wireframe: Wireframe) -> Material {
        Material { wireframe: Some(wireframe), ..self }
    }

    /// With (or without) the filled surface.
    pub fn with_surface(self, surface: bool) -> Material {
        Material { surface, ..self }
    }
}

/// A mesh placed in the world.
#[derive(Clone, Debug)]
pub struct MeshItem<'a> {
    /// The geometry (polygons are fan-triangulated by [`Mesh::triangles`]).
    pub mesh: &'a Mesh,
    /// Object → world transform.
    pub transform: DAffine3,
    /// Appearance.
    pub material: Material,
}

/// A 3D line segment, depth-tested against surfaces (drawn after them, not writing depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line3 {
    /// World-space end points.
    pub a: DVec3,
    /// Second end point.
    pub b: DVec3,
    /// sRGB colour.
    pub color: [f32; 3],
    /// Width in output pixels (round caps).
    pub width: f64,
}

/// A 3D point drawn as a screen-aligned disc (point sprite), depth-tested.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point3 {
    /// World-space position.
    pub p: DVec3,
    /// sRGB colour.
    pub color: [f32; 3],
    /// Disc radius in output pixels.
    pub radius: f64,
}

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Direction *towards* the light (need not be normalized; zero turns the light off).
    pub direction: DVec3,
    /// Intensity (multiplies the colour).
    pub intensity: f64,
}

/// Where light directions are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightSpace {
    /// Relative to the camera (view space: +X right, +Y up, +Z towards the viewer), like
    /// Blender Workbench's studio lights: the lighting turns with the camera.
    View,
    /// World space.
    World,
}

/// A key light, a fill light and ambient light.
///
/// Shading formula, per pixel, in linear light (`n` the unit normal facing the camera,
/// `l` the unit directions towards the lights, `c` the albedo decoded from sRGB):
///
/// ```text
/// colour = c ⊙ (ambient + key.intensity·max(0, n·l_key) + fill.intensity·max(0, n·l_fill))
/// ```
///
/// clamped to `[0, 1]`, then encoded to sRGB. Surfaces are two-sided: a face seen from behind
/// is lit with its normal flipped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lights {
    /// The main light.
    pub key: Light,
    /// The secondary light.
    pub fill: Light,
    /// Ambient term.
    pub ambient: f64,
    /// Frame of the directions.
    pub space: LightSpace,
}

impl Lights {
    /// Key from the upper left in front (view-space direction (−1, 1, 1), intensity 0.75), fill
    /// from the right ((1, 0, 0.5), 0.25), ambient 0.15, camera-relative.
    pub const DEFAULT: Lights = Lights {
        key: Light { direction: DVec3::new(-1.0, 1.0, 1.0), intensity: 0.75 },
        fill: Light { direction: DVec3::new(1.0, 0.0, 0.5), intensity: 0.25 },
        ambient: 0.15,
        space: LightSpace::View,
    };
}

/// Image settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Background, sRGB RGBA (straight alpha).
    pub background: [f32; 4],
    /// Supersampling factor `s` (1 to 8): `s × s` samples per pixel at the sample grid's
    /// centres, averaged in linear light with a box filter.
    pub supersample: u32,
    /// Lighting.
    pub lights: Lights,
    /// Relative depth tolerance of lines and points: visible where
    /// `d_line ≤ d_surface · (1 + line_depth_bias)`.
    pub line_depth_bias: f64,
}

impl RenderSettings {
    /// 640 × 360, mid-grey background, 2 × 2 supersampling, default lights, bias 0.01.
    pub const DEFAULT: RenderSettings = RenderSettings {
        width: 640,
        height: 360,
        background: [0.23, 0.23, 0.25, 1.0],
        supersample: 2,
        lights: Lights::DEFAULT,
        line_depth_bias: 0.01,
    };

    /// With another image size.
    pub fn with_size(self, width: u32, height: u32) -> RenderSettings {
        RenderSettings { width, height, ..self }
    }

    /// With another supersampling factor.
    pub fn with_supersample(self, supersample: u32) -> RenderSettings {
        RenderSettings { supersample, ..self }
    }

    /// With another background.
    pub fn with_background(self, background: [f32; 4]) -> RenderSettings {
        RenderSettings { background, ..self }
    }

    /// With other lights.
    pub fn with_lights(self, lights: Lights) -> RenderSettings {
        RenderSettings { lights, ..self }
    }
}

/// Everything drawn in one image.
#[derive(Clone, Debug, Default)]
pub struct DrawList<'a> {
    /// Shaded meshes.
    pub meshes: Vec<MeshItem<'a>>,
    /// Depth-tested 3D lines (lattice cages, axes, paths).
    pub lines: Vec<Line3>,
    /// Depth-tested 3D points (control points).
    pub points: Vec<Point3>,
    /// 2D shapes drawn last, in output pixel coordinates, with tiny-skia.
    pub overlay: Vec<Shape2>,
}

impl<'a> DrawList<'a> {
    /// An empty list.
    pub fn new() -> DrawList<'a> {
        DrawList::default()
    }

    /// Adds a mesh.
    pub fn mesh(&mut self, mesh: &'a Mesh, transform: DAffine3, material: Material) -> &mut Self {
        self.meshes.push(MeshItem { mesh, transform, material });
        self
    }

    /// Adds a line segment.
    pub fn line(&mut self, a: DVec3, b: DVec3, color: [f32; 3], width: f64) -> &mut Self {
        self.lines.push(Line3 { a, b, color, width });
        self
    }

    /// Adds a point sprite.
    pub fn point(&mut self, p: DVec3, color: [f32; 3], radius: f64) -> &mut Self {
        self.points.push(Point3 { p, color, radius });
        self
    }

    /// Adds a lattice cage: `points` is an `l × m × n` grid with index `(i·m + j)·n + k`
    /// (i along the first lattice axis); draws the grid lines and a disc at every control point.
    pub fn lattice(
        &mut self,
        dims: [usize; 3],
        points: &[DVec3],
        line: Line3Style,
        point_radius: f64,
        point_color: [f32; 3],
    ) -> &mut Self {
        let [l, m, n] = dims;
        if l * m * n != points.len() {
            // Mismatched input draws nothing rather than panicking; `render` has no error
            // channel for the builder, and `lattice_lines` reports the mismatch.
            return self;
        }
        self.lines.extend(lattice_lines(dims, points, line).unwrap_or_default());
        for &p in points {
            self.point(p, point_color, point_radius);
        }
        self
    }

    /// Adds a 2D overlay shape.
    pub fn shape(&mut self, shape: Shape2) -> &mut Self {
        self.overlay.push(shape);
        self
    }
}

/// Colour and width of lines built by helpers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line3Style {
    /// sRGB colour.
    pub color: [f32; 3],
    /// Width in output pixels.
    pub width: f64,
}

/// The grid lines of an `l × m × n` lattice (see [`DrawList::lattice`]); `None` when
/// `points.len() != l·m·n`.
pub fn lattice_lines(dims: [usize; 3], points: &[DVec3], style: Line3Style) -> Option<Vec<Line3>> {
    let [l, m, n] = dims;
    if l.checked_mul(m)?.checked_mul(n)? != points.len() {
        return None;
    }
    let idx = |i: usize, j: usize, k: usize| (i * m + j) * n + k;
    let mut out = Vec::new();
    let mut seg = |a: usize, b: usize| {
        out.push(Line3 { a: points[a], b: points[b], color: style.color, width: style.width })
    };
    for i in 0..l {
        for j in 0..m {
            for k in 0..n {
                if i + 1 < l {
                    seg(idx(i, j, k), idx(i + 1, j, k));
                }
                if j + 1 < m {
                    seg(idx(i, j, k), idx(i, j + 1, k));
                }
                if k + 1 < n {
                    seg(idx(i, j, k), idx(i, j, k + 1));
                }
            }
        }
    }
    Some(out)
}
