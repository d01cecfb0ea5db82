//! The z-buffer pipeline: transform, clip, bin into bands, rasterize, shade, lines and points,
//! downsample.
//!
//! # Determinism
//! The sample grid is cut into horizontal bands of [`BAND_ROWS`] rows. Every band is rendered
//! on its own from the primitives that touch it, in their list order, so a sample's value does
//! not depend on how bands are spread over threads: the same bytes come out at any thread
//! count.
//!
//! # Rasterization rules
//! Vertices are snapped to 1/256 pixel and edge functions are evaluated exactly in integers;
//! a sample (at its centre) is covered when it is strictly inside a triangle, or on an edge that
//! the triangle owns (a top-left style rule: edges with `dy < 0`, or `dy = 0` and `dx > 0`, in
//! the orientation where the interior is on the positive side). Two triangles that share an
//! edge therefore never both cover a sample on it and never leave a gap. Depth is `1/d`,
//! interpolated linearly in screen space (exact under perspective); the nearest surface wins,
//! the earlier primitive on exact ties.

use crate::camera::Projection;
use crate::overlay::draw_shapes;
use crate::scene::{DrawList, LightSpace, Line3, Shading};
use crate::{Camera, RenderError, RenderSettings};
use geom::{DVec2, DVec3, Raster, linear_to_srgb, srgb_to_linear};
use rayon::prelude::*;

/// Rows of samples per band (the unit of parallel work).
pub const BAND_ROWS: usize = 16;
/// Sub-pixel precision of snapped vertices (1/256 px).
const SUB: i64 = 256;
/// Guard band: geometry is clipped to `GUARD` times the view frustum's width and height.
const GUARD: f64 = 2.0;

/// Renders `list` seen by `camera` into an sRGB [`Raster`] of `settings.width × height`.
///
/// Errors name what was wrong: camera fields, image size, supersampling factor, a non-finite
/// vertex (mesh and vertex index) or transform. For sequences, [`Renderer::render`] keeps its
/// buffers from frame to frame and is faster; the result is the same.
pub fn render(
    list: &DrawList<'_>,
    camera: &Camera,
    settings: &RenderSettings,
) -> Result<Raster, RenderError> {
    Renderer::new().render(list, camera, settings)
}

/// A renderer that keeps its sample buffers between frames (same output as [`render`]).
#[derive(Default)]
pub struct Renderer {
    gbuf: Vec<GSample>,
    color: Vec<[f32; 4]>,
    geo: Geometry,
    stris: Vec<ScreenTri>,
    clip_bary: Vec<[DVec3; 3]>,
    snapped: Vec<Option<(i64, i64, f32)>>,
    bins: Vec<Vec<u32>>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("samples", &self.color.len()).finish()
    }
}

impl Renderer {
    /// A renderer with empty buffers.
    pub fn new() -> Renderer {
        Renderer::default()
    }

    /// Renders one image; see [`render`].
    pub fn render(
        &mut self,
        list: &DrawList<'_>,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<Raster, RenderError> {
        render_with(self, list, camera, settings)
    }
}

fn render_with(
    buffers: &mut Renderer,
    list: &DrawList<'_>,
    camera: &Camera,
    settings: &RenderSettings,
) -> Result<Raster, RenderError> {
    camera.validate()?;
    let ss = settings.supersample;
    if !(1..=8).contains(&ss) {
        return Err(RenderError::BadSupersample { factor: ss });
    }
    let (w, h) = (settings.width, settings.height);
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(RenderError::BadImageSize { width: w, height: h });
    }
    if !settings.background.iter().all(|v| v.is_finite()) {
        return Err(RenderError::NonFinite { what: "background", index: 0 });
    }
    if !(settings.line_depth_bias >= 0.0 && settings.line_depth_bias.is_finite()) {
        return Err(RenderError::NonFinite { what: "line_depth_bias", index: 0 });
    }
    let sw = (w * ss) as usize;
    let sh = (h * ss) as usize;
    let proj = Projection::new(camera, sw as u32, sh as u32);
    let (r, u, f) = camera.basis();
    let to_view = |p: DVec3| {
        let q = p - camera.position;
        DVec3::new(r.dot(q), u.dot(q), -f.dot(q))
    };
    let dir_to_view = |v: DVec3| DVec3::new(r.dot(v), u.dot(v), -f.dot(v));

    // --- geometry to view space ------------------------------------------------------------
    let Renderer { gbuf, color, geo, stris, clip_bary, snapped, bins } = buffers;
    geo.pos.clear();
    geo.nrm.clear();
    geo.tris.clear();
    geo.view_lines.clear();
    for (mi, item) in list.meshes.iter().enumerate() {
        if !item.transform.is_finite() {
            return Err(RenderError::NonFinite { what: "mesh transform", index: mi });
        }
        if let Some(vi) = item.mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(RenderError::NonFiniteVertex { mesh: mi, vertex: vi });
        }
        let base = geo.pos.len() as u32;
        let t = item.transform;
        let normal_mat = t.matrix3.inverse().transpose();
        geo.pos.extend(item.mesh.positions.iter().map(|&p| to_view(t.transform_point3(p))));
        let smooth = item.material.shading == Shading::Smooth;
        // One pass over the faces gives both the face normals and the vertex normals.
        if smooth || item.material.surface {
            item.mesh.face_area_vectors_into(&mut geo.area);
        }
        if smooth {
            item.mesh.vertex_normals_from_areas(&geo.area, &mut geo.vn);
            geo.nrm.extend(geo.vn.iter().map(|&n| dir_to_view(normal_mat * n).normalize_or_zero()));
        } else {
            geo.nrm.extend(std::iter::repeat_n(DVec3::ZERO, item.mesh.positions.len()));
        }
        if item.material.surface {
            geo.tris.reserve(item.mesh.face_count());
            for (fi, face) in item.mesh.faces().enumerate() {
                let face_n = geo.area[fi].normalize_or_zero();
                let n = dir_to_view(normal_mat * face_n).normalize_or_zero();
                for k in 1..face.len().saturating_sub(1) {
                    geo.tris.push(Tri {
                        v: [base + face[0], base + face[k], base + face[k + 1]],
                        mesh: mi as u32,
                        flat_normal: n,
                        smooth,
                    });
                }
            }
        }
        if let Some(wire) = item.material.wireframe {
            for (a, b) in item.mesh.edges() {
                geo.view_lines.push(ViewLine {
                    a: geo.pos[(base + a) as usize],
                    b: geo.pos[(base + b) as usize],
                    color: wire.color,
                    width: wire.width,
                });
            }
        }
    }
    for (li, l) in list.lines.iter().enumerate() {
        check_line(l, li)?;
        geo.view_lines.push(ViewLine {
            a: to_view(l.a),
            b: to_view(l.b),
            color: l.color,
            width: l.width,
        });
    }
    let mut view_points = Vec::with_capacity(list.points.len());
    for (pi, p) in list.points.iter().enumerate() {
        if !(p.p.is_finite() && p.radius.is_finite() && p.radius >= 0.0) {
            return Err(RenderError::NonFinite { what: "point", index: pi });
        }
        view_points.push((to_view(p.p), p.color, p.radius));
    }

    // --- clip, project and set up triangles ------------------------------------------------
    let clip = ClipPlanes { near: camera.near, ta: proj.ta * GUARD, t: proj.t * GUARD };
    let inv_far = (1.0 / camera.far) as f32;
    stris.clear();
    clip_bary.clear();
    // Vertices inside every clip plane are projected and snapped once.
    snapped.clear();
    geo.pos
        .par_iter()
        .map(|&q| {
            clip.inside_all(q).then(|| {
                let s = proj.screen(q);
                (
                    (s.x * SUB as f64).round() as i64,
                    (s.y * SUB as f64).round() as i64,
                    (1.0 / -q.z) as f32,
                )
            })
        })
        .collect_into_vec(snapped);
    for (ti, tri) in geo.tris.iter().enumerate() {
        let p = tri.v.map(|i| geo.pos[i as usize]);
        let facing = (p[1] - p[0]).cross(p[2] - p[0]).dot(-p[0]) >= 0.0;
        if !facing && list.meshes[tri.mesh as usize].material.cull_back_faces {
            continue;
        }
        if p.iter().all(|q| -q.z > camera.far) {
            continue;
        }
        if let [Some(a), Some(b), Some(c)] = tri.v.map(|i| snapped[i as usize]) {
            let x = [a.0, b.0, c.0];
            let y = [a.1, b.1, c.1];
            let iw = [a.2, b.2, c.2];
            setup_snapped(stris, clip_bary, x, y, iw, None, ti as u32, facing, sw, sh);
        } else {
            let bary = [DVec3::X, DVec3::Y, DVec3::Z];
            let poly = clip.clip_polygon(&p, &bary);
            for k in 1..poly.len().saturating_sub(1) {
                setup_triangle(
                    stris,
                    clip_bary,
                    &proj,
                    [poly[0].0, poly[k].0, poly[k + 1].0],
                    [poly[0].1, poly[k].1, poly[k + 1].1],
                    ti as u32,
                    facing,
                    sw,
                    sh,
                );
            }
        }
    }

    // --- bin into bands --------------------------------------------------------------------
    let nbands = sh.div_ceil(BAND_ROWS);
    bins.resize_with(nbands.max(bins.len()), Vec::new);
    bins.iter_mut().for_each(Vec::clear);
    for (i, t) in stris.iter().enumerate() {
        for bin in &mut bins[t.y0 as usize / BAND_ROWS..=t.y1 as usize / BAND_ROWS] {
            bin.push(i as u32);
        }
    }

    // Lines and points in screen space, binned the same way.
    let mut prims: Vec<Prim> = Vec::new();
    for l in &geo.view_lines {
        if let Some((a, b)) = clip.clip_segment(l.a, l.b) {
            let sa = proj.screen(a);
            let sb = proj.screen(b);
            let half = 0.5 * l.width * ss as f64;
            prims.push(Prim {
                a: sa,
                b: sb,
                iw: [1.0 / -a.z, 1.0 / -b.z],
                half,
                color: lin3(l.color),
            });
        }
    }
    for &(p, color, radius) in &view_points {
        let d = -p.z;
        if d < camera.near || d > camera.far || !clip.inside_all(p) {
            continue;
        }
        let s = proj.screen(p);
        prims.push(Prim {
            a: s,
            b: s,
            iw: [1.0 / d; 2],
            half: radius * ss as f64,
            color: lin3(color),
        });
    }
    let mut pbins: Vec<Vec<u32>> = vec![Vec::new(); nbands];
    for (i, p) in prims.iter().enumerate() {
        let y0 = (p.a.y.min(p.b.y) - p.half - 1.0).floor().max(0.0);
        let y1 = (p.a.y.max(p.b.y) + p.half + 1.0).ceil().min(sh as f64 - 1.0);
        if y1 < 0.0 || y0 > sh as f64 - 1.0 || y1 < y0 {
            continue;
        }
        for bin in &mut pbins[y0 as usize / BAND_ROWS..=y1 as usize / BAND_ROWS] {
            bin.push(i as u32);
        }
    }

    // --- lights in view space --------------------------------------------------------------
    let lights = &settings.lights;
    let ldir = |d: DVec3| {
        let d = match lights.space {
            LightSpace::View => d,
            LightSpace::World => dir_to_view(d),
        };
        d.normalize_or_zero()
    };
    let shade = Shade {
        key: ldir(lights.key.direction),
        key_i: lights.key.intensity,
        fill: ldir(lights.fill.direction),
        fill_i: lights.fill.intensity,
        ambient: lights.ambient,
        albedo: list.meshes.iter().map(|m| lin3(m.material.color)).collect(),
    };
    let bg = settings.background;
    let bg_lin = [srgb_to_linear(bg[0]), srgb_to_linear(bg[1]), srgb_to_linear(bg[2])];
    let bg_premul = [bg_lin[0] * bg[3], bg_lin[1] * bg[3], bg_lin[2] * bg[3], bg[3]];
    let bias = 1.0 + settings.line_depth_bias;

    // --- per band: rasterize, shade, lines/points -----------------------------------------
    color.resize(sw * sh, [0.0; 4]);
    gbuf.resize(sw * sh, GSample::EMPTY);
    let color = &mut color[..sw * sh];
    let gbuf = &mut gbuf[..sw * sh];
    let chunk = BAND_ROWS * sw;
    color.par_chunks_mut(chunk).zip(gbuf.par_chunks_mut(chunk)).enumerate().for_each(
        |(band, (out, g))| {
            let y_start = band * BAND_ROWS;
            let rows = out.len() / sw;
            g.fill(GSample::EMPTY);
            for &ti in &bins[band] {
                raster_triangle(&stris[ti as usize], ti, g, sw, y_start, rows, inv_far);
            }
            for (o, s) in out.iter_mut().zip(g.iter()) {
                *o = if s.id == u32::MAX {
                    bg_premul
                } else {
                    let st = &stris[s.id as usize];
                    let c = shade.color(st, s, geo, clip_bary);
                    [c[0], c[1], c[2], 1.0]
                };
            }
            for &pi in &pbins[band] {
                raster_prim(&prims[pi as usize], out, g, sw, y_start, rows, bias, inv_far);
            }
        },
    );

    // --- downsample, encode ----------------------------------------------------------------
    let (w, h) = (w as usize, h as usize);
    let ssu = ss as usize;
    let norm = 1.0 / (ssu * ssu) as f32;
    let lut = srgb_lut();
    let mut pixels = Vec::with_capacity(w * h);
    let encode = |acc: [f32; 4]| {
        let a = acc[3] * norm;
        if a > 0.0 {
            let k = norm / a;
            [lut.encode(acc[0] * k), lut.encode(acc[1] * k), lut.encode(acc[2] * k), a]
        } else {
            [bg[0], bg[1], bg[2], 0.0]
        }
    };
    if ssu == 1 {
        // One sample per pixel: the loop below without the accumulation (the same values:
        // adding a sample to zero is exact).
        pixels.par_extend(color.par_iter().map(|s| if *s == bg_premul { bg } else { encode(*s) }));
    } else {
        pixels.resize(w * h, [0f32; 4]);
        pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                let mut acc = [0f32; 4];
                let mut all_bg = true;
                for sy in 0..ssu {
                    let base = (y * ssu + sy) * sw + x * ssu;
                    for s in &color[base..base + ssu] {
                        all_bg &= *s == bg_premul;
                        for c in 0..4 {
                            acc[c] += s[c];
                        }
                    }
                }
                // Untouched pixels are exactly the background as given.
                *px = if all_bg { bg } else { encode(acc) };
            }
        });
    }
    let mut raster = Raster::from_pixels(w as u32, h as u32, pixels)
        .map_err(|_| RenderError::BadImageSize { width: w as u32, height: h as u32 })?;
    if !list.overlay.is_empty() {
        draw_shapes(&mut raster, &list.overlay)?;
    }
    Ok(raster)
}

fn check_line(l: &Line3, index: usize) -> Result<(), RenderError> {
    if l.a.is_finite() && l.b.is_finite() && l.width.is_finite() && l.width >= 0.0 {
        Ok(())
    } else {
        Err(RenderError::NonFinite { what: "line", index })
    }
}

fn lin3(c: [f32; 3]) -> [f32; 3] {
    c.map(|v| srgb_to_linear(v.clamp(0.0, 1.0)))
}

#[derive(Default)]
struct Geometry {
    pos: Vec<DVec3>,
    nrm: Vec<DVec3>,
    /// Face area vectors and object-space vertex normals of the current mesh (scratch).
    area: Vec<DVec3>,
    vn: Vec<DVec3>,
    tris: Vec<Tri>,
    view_lines: Vec<ViewLine>,
}

struct Tri {
    v: [u32; 3],
    mesh: u32,
    flat_normal: DVec3,
    smooth: bool,
}

struct ViewLine {
    a: DVec3,
    b: DVec3,
    color: [f32; 3],
    width: f64,
}

/// A snapped screen triangle, counter-clockwise in the integer edge-function sense.
struct ScreenTri {
    x: [i32; 3],
    y: [i32; 3],
    /// `1/d` at the three vertices.
    iw: [f32; 3],
    inv_area: f32,
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    tri: u32,
    /// Index into the clipped triangles' barycentric table (`u32::MAX`: not clipped, the
    /// vertices are the original triangle's, in order or with 1 and 2 swapped).
    bary: u32,
    facing: bool,
    swapped: bool,
}

#[derive(Clone, Copy)]
struct GSample {
    iw: f32,
    id: u32,
    l1: f32,
    l2: f32,
}

impl GSample {
    const EMPTY: GSample = GSample { iw: 0.0, id: u32::MAX, l1: 0.0, l2: 0.0 };
}

struct Prim {
    a: DVec2,
    b: DVec2,
    iw: [f64; 2],
    half: f64,
    color: [f32; 3],
}

struct ClipPlanes {
    near: f64,
    ta: f64,
    t: f64,
}

impl ClipPlanes {
    fn dist(&self, p: DVec3) -> [f64; 5] {
        let d = -p.z;
        [d - self.near, self.ta * d - p.x, self.ta * d + p.x, self.t * d - p.y, self.t * d + p.y]
    }

    fn inside_all(&self, p: DVec3) -> bool {
        self.dist(p).iter().all(|&v| v >= 0.0)
    }

    /// Sutherland–Hodgman against the near plane and the guard-band side planes.
    fn clip_polygon(&self, p: &[DVec3; 3], bary: &[DVec3; 3]) -> Vec<(DVec3, DVec3)> {
        let mut poly: Vec<(DVec3, DVec3)> = (0..3).map(|i| (p[i], bary[i])).collect();
        for plane in 0..5 {
            if poly.is_empty() {
                break;
            }
            let mut out = Vec::with_capacity(poly.len() + 2);
            for i in 0..poly.len() {
                let a = poly[i];
                let b = poly[(i + 1) % poly.len()];
                let da = self.dist(a.0)[plane];
                let db = self.dist(b.0)[plane];
                if da >= 0.0 {
                    out.push(a);
                }
                if (da >= 0.0) != (db >= 0.0) {
                    let t = da / (da - db);
                    out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
                }
            }
            poly = out;
        }
        poly
    }

    /// Clips a segment to the same planes (parametric).
    fn clip_segment(&self, a: DVec3, b: DVec3) -> Option<(DVec3, DVec3)> {
        let (da, db) = (self.dist(a), self.dist(b));
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..5 {
            if da[k] < 0.0 && db[k] < 0.0 {
                return None;
            }
            if da[k] < 0.0 {
                t0 = t0.max(da[k] / (da[k] - db[k]));
            } else if db[k] < 0.0 {
                t1 = t1.min(da[k] / (da[k] - db[k]));
            }
        }
        (t0 <= t1).then(|| (a + (b - a) * t0, a + (b - a) * t1))
    }
}

#[expect(clippy::too_many_arguments, reason = "internal setup step with plain inputs")]
fn setup_triangle(
    out: &mut Vec<ScreenTri>,
    clip_bary: &mut Vec<[DVec3; 3]>,
    proj: &Projection,
    p: [DVec3; 3],
    bary: [DVec3; 3],
    tri: u32,
    facing: bool,
    sw: usize,
    sh: usize,
) {
    let s = p.map(|q| proj.screen(q));
    let x = s.map(|v| (v.x * SUB as f64).round() as i64);
    let y = s.map(|v| (v.y * SUB as f64).round() as i64);
    let iw = p.map(|q| (1.0 / -q.z) as f32);
    setup_snapped(out, clip_bary, x, y, iw, Some(bary), tri, facing, sw, sh);
}

#[expect(clippy::too_many_arguments, reason = "internal setup step with plain inputs")]
fn setup_snapped(
    out: &mut Vec<ScreenTri>,
    clip_bary: &mut Vec<[DVec3; 3]>,
    mut x: [i64; 3],
    mut y: [i64; 3],
    mut iw: [f32; 3],
    mut bary: Option<[DVec3; 3]>,
    tri: u32,
    facing: bool,
    sw: usize,
    sh: usize,
) {
    let area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
    if area == 0 {
        return;
    }
    let swapped = area < 0;
    if swapped {
        x.swap(1, 2);
        y.swap(1, 2);
        iw.swap(1, 2);
        if let Some(b) = bary.as_mut() {
            b.swap(1, 2);
        }
    }
    // Sample (i, j) has its centre at ((i + ½)·SUB, (j + ½)·SUB): the first centre at or after
    // `lo` and the last at or before `hi`.
    let first = |lo: i64| (lo - SUB / 2 + SUB - 1).div_euclid(SUB).max(0);
    let last = |hi: i64| (hi - SUB / 2).div_euclid(SUB);
    let x0 = first(x[0].min(x[1]).min(x[2]));
    let x1 = last(x[0].max(x[1]).max(x[2])).min(sw as i64 - 1);
    let y0 = first(y[0].min(y[1]).min(y[2]));
    let y1 = last(y[0].max(y[1]).max(y[2])).min(sh as i64 - 1);
    if x1 < x0 || y1 < y0 {
        return;
    }
    let bary = match bary {
        Some(b) => {
            clip_bary.push(b);
            clip_bary.len() as u32 - 1
        }
        None => u32::MAX,
    };
    out.push(ScreenTri {
        x: x.map(|v| v as i32),
        y: y.map(|v| v as i32),
        iw,
        inv_area: (1.0 / area.abs() as f64) as f32,
        x0: x0 as u32,
        x1: x1 as u32,
        y0: y0 as u32,
        y1: y1 as u32,
        tri,
        bary,
        facing,
        swapped,
    });
}

/// Whether an edge with direction `(dx, dy)` owns the samples exactly on it.
fn owns(dx: i64, dy: i64) -> bool {
    dy < 0 || (dy == 0 && dx > 0)
}

fn raster_triangle(
    t: &ScreenTri,
    id: u32,
    g: &mut [GSample],
    sw: usize,
    y_start: usize,
    rows: usize,
    inv_far: f32,
) {
    let ya = (t.y0 as usize).max(y_start);
    let yb = (t.y1 as usize).min(y_start + rows - 1);
    if yb < ya {
        return;
    }
    // Edge k is opposite vertex k: e0 = (v1 → v2), e1 = (v2 → v0), e2 = (v0 → v1).
    let (x, y) = (t.x.map(i64::from), t.y.map(i64::from));
    let e = [(1, 2), (2, 0), (0, 1)];
    let px0 = t.x0 as i64 * SUB + SUB / 2;
    let py0 = ya as i64 * SUB + SUB / 2;
    let mut row = [0i64; 3];
    let mut step_x = [0i64; 3];
    let mut step_y = [0i64; 3];
    for (k, &(a, b)) in e.iter().enumerate() {
        let dx = x[b] - x[a];
        let dy = y[b] - y[a];
        let bias = if owns(dx, dy) { 0 } else { -1 };
        row[k] = dx * (py0 - y[a]) - dy * (px0 - x[a]) + bias;
        step_x[k] = -dy * SUB;
        step_y[k] = dx * SUB;
    }
    let inv_area = t.inv_area;
    let (iw0, diw1, diw2) = (t.iw[0], t.iw[1] - t.iw[0], t.iw[2] - t.iw[0]);
    let (x0, x1) = (t.x0 as usize, t.x1 as usize + 1);
    for yy in ya..yb + 1 {
        let mut w = row;
        let base = (yy - y_start) * sw;
        for s in &mut g[base + x0..base + x1] {
            if (w[0] | w[1] | w[2]) >= 0 {
                // The bias of −1 on non-owned edges is far below the float resolution here.
                let l1 = w[1] as f32 * inv_area;
                let l2 = w[2] as f32 * inv_area;
                let iw = iw0 + l1 * diw1 + l2 * diw2;
                if iw > s.iw && iw >= inv_far {
                    *s = GSample { iw, id, l1, l2 };
                }
            }
            w[0] += step_x[0];
            w[1] += step_x[1];
            w[2] += step_x[2];
        }
        row[0] += step_y[0];
        row[1] += step_y[1];
        row[2] += step_y[2];
    }
}

struct Shade {
    key: DVec3,
    key_i: f64,
    fill: DVec3,
    fill_i: f64,
    ambient: f64,
    albedo: Vec<[f32; 3]>,
}

impl Shade {
    fn color(
        &self,
        st: &ScreenTri,
        s: &GSample,
        geo: &Geometry,
        clip_bary: &[[DVec3; 3]],
    ) -> [f32; 3] {
        let tri = &geo.tris[st.tri as usize];
        let mut n = if tri.smooth {
            // Perspective-correct barycentrics in the clipped triangle, then in the original.
            let l = [1.0 - s.l1 as f64 - s.l2 as f64, s.l1 as f64, s.l2 as f64];
            let q = [0, 1, 2].map(|i| l[i] * st.iw[i] as f64);
            let sum = q[0] + q[1] + q[2];
            let b = if st.bary == u32::MAX {
                if st.swapped {
                    DVec3::new(q[0], q[2], q[1]) / sum
                } else {
                    DVec3::new(q[0], q[1], q[2]) / sum
                }
            } else {
                let cb = &clip_bary[st.bary as usize];
                (cb[0] * q[0] + cb[1] * q[1] + cb[2] * q[2]) / sum
            };
            let nv = tri.v.map(|i| geo.nrm[i as usize]);
            (nv[0] * b.x + nv[1] * b.y + nv[2] * b.z).normalize_or(tri.flat_normal)
        } else {
            tri.flat_normal
        };
        if !st.facing {
            n = -n;
        }
        let k = self.ambient
            + self.key_i * n.dot(self.key).max(0.0)
            + self.fill_i * n.dot(self.fill).max(0.0);
        let c = &self.albedo[tri.mesh as usize];
        [0, 1, 2].map(|i| (c[i] as f64 * k).clamp(0.0, 1.0) as f32)
    }
}

#[expect(clippy::too_many_arguments, reason = "internal raster step with plain inputs")]
fn raster_prim(
    p: &Prim,
    out: &mut [[f32; 4]],
    g: &[GSample],
    sw: usize,
    y_start: usize,
    rows: usize,
    bias: f64,
    inv_far: f32,
) {
    let lo = p.a.min(p.b) - DVec2::splat(p.half);
    let hi = p.a.max(p.b) + DVec2::splat(p.half);
    let x0 = (lo.x - 0.5).ceil().max(0.0);
    let x1 = (hi.x - 0.5).floor().min(sw as f64 - 1.0);
    let y0 = (lo.y - 0.5).ceil().max(y_start as f64);
    let y1 = (hi.y - 0.5).floor().min((y_start + rows - 1) as f64);
    if x1 < x0 || y1 < y0 {
        return;
    }
    let ab = p.b - p.a;
    let len2 = ab.length_squared();
    let r2 = p.half * p.half;
    for yy in y0 as usize..=y1 as usize {
        for xx in x0 as usize..=x1 as usize {
            let c = DVec2::new(xx as f64 + 0.5, yy as f64 + 0.5);
            let s = if len2 > 0.0 { ((c - p.a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let q = p.a + ab * s;
            if (c - q).length_squared() > r2 {
                continue;
            }
            let iw = p.iw[0] + (p.iw[1] - p.iw[0]) * s;
            let i = (yy - y_start) * sw + xx;
            let surf = g[i].iw as f64;
            if (iw as f32) < inv_far || (g[i].id != u32::MAX && surf > iw * bias) {
                continue;
            }
            out[i] = [p.color[0], p.color[1], p.color[2], 1.0];
        }
    }
}

/// Linear → sRGB by table lookup with linear interpolation (4097 knots; error below 2·10⁻⁵,
/// i.e. under 0.005 of an 8-bit step).
pub(crate) struct SrgbLut {
    table: Box<[f32; LUT_N + 1]>,
}

const LUT_N: usize = 4096;

impl SrgbLut {
    pub(crate) fn encode(&self, v: f32) -> f32 {
        // NaN and negatives give 0, values above 1 give 1.
        let v = if v > 0.0 { v.min(1.0) } else { 0.0 };
        let x = v * LUT_N as f32;
        // `x` is in [0, LUT_N]: the i32 conversion is exact and cheaper than the saturating
        // f32 → usize one, and the fixed-size table needs no bounds checks.
        let i = (x as i32).min(LUT_N as i32 - 1) as usize;
        let f = x - i as f32;
        self.table[i] + (self.table[i + 1] - self.table[i]) * f
    }
}

pub(crate) fn srgb_lut() -> &'static SrgbLut {
    static LUT: std::sync::OnceLock<SrgbLut> = std::sync::OnceLock::new();
    LUT.get_or_init(|| {
        let mut table = Box::new([0f32; LUT_N + 1]);
        for (i, t) in table.iter_mut().enumerate() {
            *t = linear_to_srgb(i as f32 / LUT_N as f32);
        }
        SrgbLut { table }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rasterizes snapped triangles one by one and counts how often each sample is covered.
    fn hits(tris: &[[(i64, i64); 3]], w: usize, h: usize) -> Vec<u32> {
        let mut count = vec![0u32; w * h];
        for t in tris {
            let mut st = Vec::new();
            let x = t.map(|p| p.0);
            let y = t.map(|p| p.1);
            let bary = [DVec3::X, DVec3::Y, DVec3::Z];
            let mut cb = Vec::new();
            setup_snapped(&mut st, &mut cb, x, y, [1.0; 3], Some(bary), 0, true, w, h);
            for s in &st {
                let mut g = vec![GSample::EMPTY; w * h];
                raster_triangle(s, 0, &mut g, w, 0, h, 0.0);
                for (c, s) in count.iter_mut().zip(&g) {
                    *c += u32::from(s.id == 0);
                }
            }
        }
        count
    }

    #[test]
    fn shared_edges_cover_each_sample_exactly_once() {
        // A fan around a centre that sits exactly on sample centres, plus edges through
        // sample centres (the tie cases of the fill rule); the fan covers the square
        // [2, 14]² of samples, every sample once.
        let c = |x: f64, y: f64| ((x * SUB as f64) as i64, (y * SUB as f64) as i64);
        let ring = [
            c(2.0, 2.0),
            c(8.5, 2.0),
            c(14.0, 2.0),
            c(14.0, 8.5),
            c(14.0, 14.0),
            c(8.5, 14.0),
            c(2.0, 14.0),
            c(2.0, 8.5),
        ];
        let centre = c(8.5, 8.5);
        let tris: Vec<[(i64, i64); 3]> =
            (0..ring.len()).map(|i| [centre, ring[i], ring[(i + 1) % ring.len()]]).collect();
        let count = hits(&tris, 16, 16);
        for y in 0..16 {
            for x in 0..16 {
                let expected = u32::from((2..14).contains(&x) && (2..14).contains(&y));
                assert_eq!(count[y * 16 + x], expected, "sample ({x}, {y})");
            }
        }
        // Reversed winding gives the same coverage.
        let rev: Vec<[(i64, i64); 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert_eq!(hits(&rev, 16, 16), count);
    }

    #[test]
    fn srgb_table_matches_the_formula() {
        let lut = srgb_lut();
        for i in 0..=10_000 {
            let v = i as f32 / 10_000.0;
            assert!((lut.encode(v) - linear_to_srgb(v)).abs() < 2e-5, "{v}");
        }
    }
}
