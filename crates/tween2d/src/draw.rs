//! Output: SVG text of a frame, anti-aliased rasters (tiny-skia), and the onion-skin sheet.

use std::fmt;
use std::fmt::Write as _;

use geom::{DVec2, Raster};
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::keys::{Color, Style};
use crate::tween::{Frame, FrameCurve, Tween};

/// Why a frame could not be drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawError {
    /// The image size is zero or too large.
    BadSize {
        /// Width in pixels.
        width: u64,
        /// Height in pixels.
        height: u64,
    },
    /// The scale is not positive and finite.
    BadScale {
        /// The scale given.
        scale: f64,
    },
    /// No frames were given to the onion-skin sheet.
    NoFrames,
}

impl fmt::Display for DrawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DrawError::BadSize { width, height } => write!(
                f,
                "an image of {width} × {height} pixels cannot be drawn (1 to 16384 per side)"
            ),
            DrawError::BadScale { scale } => write!(f, "scale {scale} must be positive"),
            DrawError::NoFrames => write!(f, "the onion-skin sheet needs at least one frame"),
        }
    }
}

impl std::error::Error for DrawError {}

/// How frames are rasterized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawOptions {
    /// Pixels per canvas unit.
    pub scale: f64,
    /// Anti-aliased edges.
    pub anti_alias: bool,
}

impl DrawOptions {
    /// Scale 1, anti-aliased.
    pub const DEFAULT: DrawOptions = DrawOptions { scale: 1.0, anti_alias: true };

    /// These options with another scale.
    pub fn with_scale(mut self, scale: f64) -> DrawOptions {
        self.scale = scale;
        self
    }
}

impl Default for DrawOptions {
    fn default() -> Self {
        DrawOptions::DEFAULT
    }
}

fn push_num(out: &mut String, x: f64) {
    if x == 0.0 {
        out.push('0');
    } else if x.is_finite() {
        let mut b = ryu::Buffer::new();
        let s = b.format_finite(x);
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    } else {
        out.push('0');
    }
}

fn hex(c: Color) -> String {
    let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    format!("#{:02x}{:02x}{:02x}", b(c[0]), b(c[1]), b(c[2]))
}

/// SVG path data of a curve (canvas y up → SVG y down: `y_svg = height − y`).
pub fn path_data(curve: &FrameCurve, height: f64) -> String {
    let mut d = String::new();
    let pt = |d: &mut String, p: DVec2| {
        push_num(d, p.x);
        d.push(' ');
        push_num(d, height - p.y);
    };
    let p = &curve.points;
    if p.is_empty() {
        return d;
    }
    d.push('M');
    pt(&mut d, p[0]);
    if curve.bezier {
        let n = p.len();
        let segs = if curve.closed { n / 3 } else { (n - 1) / 3 };
        for s in 0..segs {
            d.push_str(" C");
            pt(&mut d, p[3 * s + 1]);
            d.push(' ');
            pt(&mut d, p[3 * s + 2]);
            d.push(' ');
            pt(&mut d, p[(3 * s + 3) % n]);
        }
    } else {
        for &q in &p[1..] {
            d.push_str(" L");
            pt(&mut d, q);
        }
    }
    if curve.closed {
        d.push_str(" Z");
    }
    d
}

/// The SVG document of a frame: the canvas size, its background, one `<path>` per curve.
pub fn frame_svg(tween: &Tween, frame: &Frame) -> String {
    let c = tween.canvas();
    let mut s = String::new();
    let mut w = String::new();
    push_num(&mut w, c.width);
    let mut h = String::new();
    push_num(&mut h, c.height);
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
    );
    let mut fr = String::new();
    push_num(&mut fr, frame.frame);
    let _ = writeln!(s, "<title>frame {fr}</title>");
    let _ = writeln!(
        s,
        "<rect width=\"{w}\" height=\"{h}\" fill=\"{}\" fill-opacity=\"{}\"/>",
        hex(c.background),
        c.background[3]
    );
    for (i, curve) in frame.curves.iter().enumerate() {
        let st = &tween.styles()[i];
        let fill = match st.fill {
            Some(f) if curve.closed => format!("fill=\"{}\" fill-opacity=\"{}\"", hex(f), f[3]),
            _ => "fill=\"none\"".to_string(),
        };
        let mut sw = String::new();
        push_num(&mut sw, st.width);
        let _ = writeln!(
            s,
            "<path d=\"{}\" {fill} stroke=\"{}\" stroke-opacity=\"{}\" stroke-width=\"{sw}\" \
             stroke-linecap=\"round\" stroke-linejoin=\"round\"/>",
            path_data(curve, c.height),
            hex(st.stroke),
            st.stroke[3]
        );
    }
    s.push_str("</svg>\n");
    s
}

fn pixmap(tween: &Tween, opts: &DrawOptions) -> Result<(Pixmap, u32, u32), DrawError> {
    if !(opts.scale > 0.0 && opts.scale.is_finite()) {
        return Err(DrawError::BadScale { scale: opts.scale });
    }
    let c = tween.canvas();
    let (w, h) = ((c.width * opts.scale).round(), (c.height * opts.scale).round());
    if !(1.0..=16384.0).contains(&w) || !(1.0..=16384.0).contains(&h) {
        return Err(DrawError::BadSize { width: w.max(0.0) as u64, height: h.max(0.0) as u64 });
    }
    let (w, h) = (w as u32, h as u32);
    let pm = Pixmap::new(w, h).ok_or(DrawError::BadSize { width: w.into(), height: h.into() })?;
    Ok((pm, w, h))
}

fn paint(c: Color, alpha: f32, anti_alias: bool) -> Paint<'static> {
    let mut p = Paint::default();
    let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    p.set_color_rgba8(b(c[0]), b(c[1]), b(c[2]), b(c[3] * alpha));
    p.anti_alias = anti_alias;
    p
}

fn skia_path(curve: &FrameCurve, height: f64, scale: f64) -> Option<tiny_skia::Path> {
    let p = &curve.points;
    if p.is_empty() {
        return None;
    }
    let tr = |q: DVec2| (((q.x) * scale) as f32, ((height - q.y) * scale) as f32);
    let mut b = PathBuilder::new();
    let (x, y) = tr(p[0]);
    b.move_to(x, y);
    if curve.bezier {
        let n = p.len();
        let segs = if curve.closed { n / 3 } else { (n - 1) / 3 };
        for s in 0..segs {
            let (x1, y1) = tr(p[3 * s + 1]);
            let (x2, y2) = tr(p[3 * s + 2]);
            let (x3, y3) = tr(p[(3 * s + 3) % n]);
            b.cubic_to(x1, y1, x2, y2, x3, y3);
        }
    } else if p.len() == 1 {
        b.line_to(x, y);
    } else {
        for &q in &p[1..] {
            let (x, y) = tr(q);
            b.line_to(x, y);
        }
    }
    if curve.closed {
        b.close();
    }
    b.finish()
}

fn draw_curves(pm: &mut Pixmap, tween: &Tween, frame: &Frame, alpha: f32, opts: &DrawOptions) {
    let h = tween.canvas().height;
    for (i, curve) in frame.curves.iter().enumerate() {
        let st: &Style = &tween.styles()[i];
        let Some(path) = skia_path(curve, h, opts.scale) else { continue };
        if let Some(f) = st.fill
            && curve.closed
        {
            pm.fill_path(
                &path,
                &paint(f, alpha, opts.anti_alias),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
        if st.width > 0.0 {
            let stroke = Stroke {
                width: (st.width * opts.scale) as f32,
                line_cap: LineCap::Round,
                line_join: LineJoin::Round,
                ..Stroke::default()
            };
            pm.stroke_path(
                &path,
                &paint(st.stroke, alpha, opts.anti_alias),
                &stroke,
                Transform::identity(),
                None,
            );
        }
    }
}

fn to_raster(pm: &Pixmap, w: u32, h: u32) -> Raster {
    // Premultiplied → straight alpha.
    let mut bytes = pm.data().to_vec();
    for px in bytes.chunks_exact_mut(4) {
        let a = px[3];
        if a != 0 && a != 255 {
            for c in &mut px[..3] {
                *c = ((u32::from(*c) * 255 + u32::from(a) / 2) / u32::from(a)).min(255) as u8;
            }
        }
    }
    Raster::from_rgba8(w, h, &bytes).expect("pixmap size matches")
}

fn background(pm: &mut Pixmap, c: Color) {
    let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    pm.fill(tiny_skia::Color::from_rgba8(b(c[0]), b(c[1]), b(c[2]), b(c[3])));
}

/// Rasterizes a frame: background, then each curve's fill and stroke (anti-aliased by
/// tiny-skia, compositing in sRGB), at `opts.scale` pixels per canvas unit.
pub fn draw_frame(tween: &Tween, frame: &Frame, opts: &DrawOptions) -> Result<Raster, DrawError> {
    let (mut pm, w, h) = pixmap(tween, opts)?;
    background(&mut pm, tween.canvas().background);
    draw_curves(&mut pm, tween, frame, 1.0, opts);
    Ok(to_raster(&pm, w, h))
}

/// Opacity of the in-betweens on the onion-skin sheet.
pub const ONION_INBETWEEN_ALPHA: f32 = 0.25;

/// The onion-skin sheet: every in-between of `frames` drawn faint (opacity
/// [`ONION_INBETWEEN_ALPHA`]) over one canvas, then every key of the tween in full colour on
/// top.
pub fn onion_skin(
    tween: &Tween,
    frames: &[Frame],
    opts: &DrawOptions,
) -> Result<Raster, DrawError> {
    if frames.is_empty() {
        return Err(DrawError::NoFrames);
    }
    let (mut pm, w, h) = pixmap(tween, opts)?;
    background(&mut pm, tween.canvas().background);
    for f in frames.iter().filter(|f| f.key.is_none()) {
        draw_curves(&mut pm, tween, f, ONION_INBETWEEN_ALPHA, opts);
    }
    for k in 0..tween.key_times().len() {
        if let Some(f) = tween.key_frame(k) {
            draw_curves(&mut pm, tween, &f, 1.0, opts);
        }
    }
    Ok(to_raster(&pm, w, h))
}

/// Evaluates and rasterizes `frames` (output frame numbers) in parallel.
pub fn render_frames(
    tween: &Tween,
    frames: &[f64],
    opts: &DrawOptions,
) -> Result<Vec<Raster>, DrawError> {
    use rayon::prelude::*;
    frames.par_iter().map(|&f| draw_frame(tween, &tween.eval(f), opts)).collect()
}
