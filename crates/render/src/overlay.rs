//! 2D strokes and fills drawn with tiny-skia over a raster (curves, paths, overlays), plus
//! bitmap-font text.

use crate::RenderError;
use crate::font::draw_text;
use geom::{DVec2, Raster};
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// One command of a [`Path2`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathCmd {
    /// Starts a new contour.
    MoveTo(DVec2),
    /// Straight segment.
    LineTo(DVec2),
    /// Quadratic Bézier: control point, end point.
    QuadTo(DVec2, DVec2),
    /// Cubic Bézier: two control points, end point.
    CubicTo(DVec2, DVec2, DVec2),
    /// Closes the contour.
    Close,
}

/// A 2D path in output pixel coordinates (y down, pixel centres at `x + ½`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Path2 {
    /// The commands, in order.
    pub cmds: Vec<PathCmd>,
}

impl Path2 {
    /// An empty path.
    pub fn new() -> Path2 {
        Path2::default()
    }

    /// Appends a move.
    pub fn move_to(mut self, p: DVec2) -> Path2 {
        self.cmds.push(PathCmd::MoveTo(p));
        self
    }

    /// Appends a line.
    pub fn line_to(mut self, p: DVec2) -> Path2 {
        self.cmds.push(PathCmd::LineTo(p));
        self
    }

    /// Appends a quadratic Bézier.
    pub fn quad_to(mut self, c: DVec2, p: DVec2) -> Path2 {
        self.cmds.push(PathCmd::QuadTo(c, p));
        self
    }

    /// Appends a cubic Bézier.
    pub fn cubic_to(mut self, c1: DVec2, c2: DVec2, p: DVec2) -> Path2 {
        self.cmds.push(PathCmd::CubicTo(c1, c2, p));
        self
    }

    /// Closes the current contour.
    pub fn close(mut self) -> Path2 {
        self.cmds.push(PathCmd::Close);
        self
    }

    /// A polyline through `points`, closed when `closed`.
    pub fn polyline(points: &[DVec2], closed: bool) -> Path2 {
        let mut p = Path2::new();
        for (i, &q) in points.iter().enumerate() {
            p = if i == 0 { p.move_to(q) } else { p.line_to(q) };
        }
        if closed { p.close() } else { p }
    }

    /// An axis-aligned rectangle from its corner `min` and size.
    pub fn rect(min: DVec2, size: DVec2) -> Path2 {
        Path2::polyline(
            &[min, min + DVec2::new(size.x, 0.0), min + size, min + DVec2::new(0.0, size.y)],
            true,
        )
    }

    /// A circle (four cubic arcs, radial error below 0.03 % of the radius).
    pub fn circle(c: DVec2, r: f64) -> Path2 {
        const K: f64 = 0.552_284_749_830_793_4; // 4/3·(√2 − 1)
        let p = |x: f64, y: f64| c + DVec2::new(x, y) * r;
        Path2::new()
            .move_to(p(1.0, 0.0))
            .cubic_to(p(1.0, K), p(K, 1.0), p(0.0, 1.0))
            .cubic_to(p(-K, 1.0), p(-1.0, K), p(-1.0, 0.0))
            .cubic_to(p(-1.0, -K), p(-K, -1.0), p(0.0, -1.0))
            .cubic_to(p(K, -1.0), p(1.0, -K), p(1.0, 0.0))
            .close()
    }

    fn to_skia(&self, index: usize) -> Result<tiny_skia::Path, RenderError> {
        let mut b = PathBuilder::new();
        let f = |p: DVec2| (p.x as f32, p.y as f32);
        for cmd in &self.cmds {
            let finite = match *cmd {
                PathCmd::MoveTo(p) | PathCmd::LineTo(p) => p.is_finite(),
                PathCmd::QuadTo(a, p) => a.is_finite() && p.is_finite(),
                PathCmd::CubicTo(a, c, p) => a.is_finite() && c.is_finite() && p.is_finite(),
                PathCmd::Close => true,
            };
            if !finite {
                return Err(RenderError::NonFinite { what: "overlay path point", index });
            }
            match *cmd {
                PathCmd::MoveTo(p) => {
                    let (x, y) = f(p);
                    b.move_to(x, y)
                }
                PathCmd::LineTo(p) => {
                    let (x, y) = f(p);
                    b.line_to(x, y)
                }
                PathCmd::QuadTo(c, p) => {
                    let ((cx, cy), (x, y)) = (f(c), f(p));
                    b.quad_to(cx, cy, x, y)
                }
                PathCmd::CubicTo(c1, c2, p) => {
                    let ((ax, ay), (bx, by), (x, y)) = (f(c1), f(c2), f(p));
                    b.cubic_to(ax, ay, bx, by, x, y)
                }
                PathCmd::Close => b.close(),
            }
        }
        b.finish().ok_or(RenderError::EmptyPath { index })
    }
}

/// Line end style.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cap {
    /// Ends exactly at the end points.
    Butt,
    /// Half-disc caps.
    Round,
    /// Half-square caps.
    Square,
}

/// Corner style.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Join {
    /// Sharp corners (limit 4).
    Miter,
    /// Rounded corners.
    Round,
    /// Cut corners.
    Bevel,
}

/// A 2D shape of an overlay.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape2 {
    /// A stroked path.
    Stroke {
        /// The path.
        path: Path2,
        /// sRGB RGBA (straight alpha).
        color: [f32; 4],
        /// Width in pixels.
        width: f64,
        /// End caps.
        cap: Cap,
        /// Corners.
        join: Join,
        /// Anti-aliased edges (tiny-skia's analytic coverage) or hard pixel-centre sampling.
        anti_alias: bool,
    },
    /// A filled path (non-zero winding).
    Fill {
        /// The path.
        path: Path2,
        /// sRGB RGBA (straight alpha).
        color: [f32; 4],
        /// Even-odd instead of non-zero winding.
        even_odd: bool,
        /// Anti-aliased edges.
        anti_alias: bool,
    },
    /// Text in the built-in 5 × 7 bitmap font (see [`crate::text_width`]).
    Text {
        /// Top-left corner of the first glyph cell, in pixels.
        at: (i32, i32),
        /// The text (unknown characters draw as a box).
        text: String,
        /// sRGB RGBA.
        color: [f32; 4],
        /// Integer pixel scale (1: 6 px per character including spacing, 8 px line height).
        scale: u32,
    },
}

impl Shape2 {
    /// An anti-aliased round-capped, round-joined stroke.
    pub fn stroke(path: Path2, color: [f32; 4], width: f64) -> Shape2 {
        Shape2::Stroke { path, color, width, cap: Cap::Round, join: Join::Round, anti_alias: true }
    }

    /// An anti-aliased non-zero fill.
    pub fn fill(path: Path2, color: [f32; 4]) -> Shape2 {
        Shape2::Fill { path, color, even_odd: false, anti_alias: true }
    }

    /// Text at `at` (top-left), scale 1.
    pub fn text(at: (i32, i32), text: impl Into<String>, color: [f32; 4]) -> Shape2 {
        Shape2::Text { at, text: text.into(), color, scale: 1 }
    }
}

fn paint(color: [f32; 4], anti_alias: bool) -> Paint<'static> {
    let mut p = Paint::default();
    let c = color.map(|v| v.clamp(0.0, 1.0));
    p.set_color_rgba8(to8(c[0]), to8(c[1]), to8(c[2]), to8(c[3]));
    p.anti_alias = anti_alias;
    p
}

fn to8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// Draws `shapes` in order over `raster` (sRGB), compositing in sRGB space with source-over.
///
/// Strokes and fills go through tiny-skia, which works on 8-bit premultiplied pixels, so the
/// raster's colours are quantised to 8 bits when it holds any stroke or fill.
pub fn draw_shapes(raster: &mut Raster, shapes: &[Shape2]) -> Result<(), RenderError> {
    let (w, h) = (raster.width(), raster.height());
    let needs_skia = shapes.iter().any(|s| !matches!(s, Shape2::Text { .. }));
    let mut pixmap = if needs_skia { Some(to_pixmap(raster)?) } else { None };
    for (i, shape) in shapes.iter().enumerate() {
        match shape {
            Shape2::Stroke { path, color, width, cap, join, anti_alias } => {
                if !(width.is_finite() && *width >= 0.0) {
                    return Err(RenderError::NonFinite { what: "stroke width", index: i });
                }
                let path = path.to_skia(i)?;
                let stroke = Stroke {
                    width: *width as f32,
                    miter_limit: 4.0,
                    line_cap: match cap {
                        Cap::Butt => LineCap::Butt,
                        Cap::Round => LineCap::Round,
                        Cap::Square => LineCap::Square,
                    },
                    line_join: match join {
                        Join::Miter => LineJoin::Miter,
                        Join::Round => LineJoin::Round,
                        Join::Bevel => LineJoin::Bevel,
                    },
                    dash: None,
                };
                if let Some(pm) = pixmap.as_mut() {
                    pm.stroke_path(
                        &path,
                        &paint(*color, *anti_alias),
                        &stroke,
                        Transform::identity(),
                        None,
                    );
                }
            }
            Shape2::Fill { path, color, even_odd, anti_alias } => {
                let path = path.to_skia(i)?;
                let rule = if *even_odd { FillRule::EvenOdd } else { FillRule::Winding };
                if let Some(pm) = pixmap.as_mut() {
                    pm.fill_path(
                        &path,
                        &paint(*color, *anti_alias),
                        rule,
                        Transform::identity(),
                        None,
                    );
                }
            }
            Shape2::Text { at, text, color, scale } => {
                if let Some(pm) = pixmap.take() {
                    *raster = from_pixmap(&pm, w, h)?;
                }
                draw_text(raster, *at, text, *color, *scale);
                if needs_skia && i + 1 < shapes.len() {
                    pixmap = Some(to_pixmap(raster)?);
                }
            }
        }
    }
    if let Some(pm) = pixmap {
        *raster = from_pixmap(&pm, w, h)?;
    }
    Ok(())
}

fn to_pixmap(r: &Raster) -> Result<Pixmap, RenderError> {
    let mut pm = Pixmap::new(r.width(), r.height())
        .ok_or(RenderError::BadImageSize { width: r.width(), height: r.height() })?;
    for (dst, src) in pm.data_mut().chunks_exact_mut(4).zip(r.pixels()) {
        let a = to8(src[3]);
        for c in 0..3 {
            let v = to8(src[c]) as u32;
            dst[c] = ((v * a as u32 + 127) / 255) as u8;
        }
        dst[3] = a;
    }
    Ok(pm)
}

fn from_pixmap(pm: &Pixmap, w: u32, h: u32) -> Result<Raster, RenderError> {
    let mut bytes = Vec::with_capacity(pm.data().len());
    for px in pm.data().chunks_exact(4) {
        let a = px[3] as u32;
        for &c in &px[..3] {
            bytes.push((c as u32 * 255 + a / 2).checked_div(a).map_or(0, |v| v.min(255) as u8));
        }
        bytes.push(px[3]);
    }
    Raster::from_rgba8(w, h, &bytes).map_err(|_| RenderError::BadImageSize { width: w, height: h })
}
