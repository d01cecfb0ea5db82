//! Drawing a channel the way a curve editor shows it (Parent Fig. 4.1): the curve, its keys
//! and their handles, as SVG text or an RGBA [`Raster`].

use std::fmt::Write as _;

use geom::{DVec2, Raster};

use crate::channel::Channel;
use crate::key::Interpolation;

/// Size and frame range of a plot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotOptions {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Frames to show; `None`: the keys' range plus 10 % on each side.
    pub range: Option<(f64, f64)>,
    /// Draw the handles of Bezier segments.
    pub handles: bool,
}

impl PlotOptions {
    /// 800 × 400 pixels, automatic range, handles shown.
    pub const DEFAULT: PlotOptions =
        PlotOptions { width: 800, height: 400, range: None, handles: true };

    /// These options with another size.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// These options with a fixed frame range.
    pub fn with_range(mut self, start: f64, end: f64) -> Self {
        self.range = Some((start, end));
        self
    }
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions::DEFAULT
    }
}

/// What is drawn, in pixel coordinates (y down, pixel centres at `x + ½`).
struct Scene {
    curve: Vec<DVec2>,
    keys: Vec<DVec2>,
    handles: Vec<(DVec2, DVec2)>,
    axis: Option<f64>,
}

fn layout(ch: &Channel, o: &PlotOptions) -> Scene {
    let (w, h) = (f64::from(o.width.max(16)), f64::from(o.height.max(16)));
    let (t0, t1) = o.range.unwrap_or_else(|| match ch.range() {
        Some((a, b)) if b > a => {
            let pad = 0.1 * (b - a);
            (a - pad, b + pad)
        }
        Some((a, _)) => (a - 1.0, a + 1.0),
        None => (0.0, 1.0),
    });
    let (t0, t1) = if t1 > t0 { (t0, t1) } else { (t0 - 0.5, t0 + 0.5) };
    let n = (2 * o.width.max(16)) as usize;
    let mut cur = ch.cursor();
    let samples: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = t0 + (t1 - t0) * i as f64 / n as f64;
            (t, cur.eval(t))
        })
        .collect();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut grow = |v: f64| {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    };
    samples.iter().for_each(|s| grow(s.1));
    let keys = ch.keys();
    let in_range = |t: f64| t >= t0 && t <= t1;
    for (i, k) in keys.iter().enumerate() {
        if in_range(k.time) {
            grow(k.value);
            if o.handles && shows_handles(ch, i) {
                grow(k.handle_left.y);
                grow(k.handle_right.y);
            }
        }
    }
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        let c = if lo.is_finite() { lo } else { 0.0 };
        lo = c - 1.0;
        hi = c + 1.0;
    }
    let pad = 0.06 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let margin = 8.0;
    let map = |t: f64, v: f64| {
        DVec2::new(
            margin + (t - t0) / (t1 - t0) * (w - 2.0 * margin),
            margin + (hi - v) / (hi - lo) * (h - 2.0 * margin),
        )
    };
    let curve = samples.iter().filter(|s| s.1.is_finite()).map(|&(t, v)| map(t, v)).collect();
    let mut handles = Vec::new();
    let mut kp = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        if !in_range(k.time) {
            continue;
        }
        let p = map(k.time, k.value);
        kp.push(p);
        if o.handles && shows_handles(ch, i) {
            handles.push((p, map(k.handle_left.x, k.handle_left.y)));
            handles.push((p, map(k.handle_right.x, k.handle_right.y)));
        }
    }
    let axis = (lo < 0.0 && hi > 0.0).then(|| map(t0, 0.0).y);
    Scene { curve, keys: kp, handles, axis }
}

/// Handles matter for a key if a Bezier segment starts or ends there.
fn shows_handles(ch: &Channel, i: usize) -> bool {
    let keys = ch.keys();
    (i + 1 < keys.len() && keys[i].interpolation == Interpolation::Bezier)
        || (i > 0 && keys[i - 1].interpolation == Interpolation::Bezier)
}

/// The plot as an SVG document.
pub fn plot_svg(ch: &Channel, o: &PlotOptions) -> String {
    let s = layout(ch, o);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = o.width,
        h = o.height
    );
    let _ = writeln!(out, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    if let Some(y) = s.axis {
        let _ = writeln!(
            out,
            r##"<line x1="0" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#c8c8c8" stroke-width="1"/>"##,
            o.width
        );
    }
    let mut d = String::new();
    for (i, p) in s.curve.iter().enumerate() {
        let _ = write!(d, "{}{:.2},{:.2} ", if i == 0 { "M" } else { "L" }, p.x, p.y);
    }
    let _ = writeln!(
        out,
        r##"<path d="{}" fill="none" stroke="#1f5fbf" stroke-width="2"/>"##,
        d.trim_end()
    );
    for (a, b) in &s.handles {
        let _ = writeln!(
            out,
            r##"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#d08000" stroke-width="1"/><circle cx="{:.2}" cy="{:.2}" r="3" fill="#d08000"/>"##,
            a.x, a.y, b.x, b.y, b.x, b.y
        );
    }
    for p in &s.keys {
        let _ = writeln!(
            out,
            r##"<rect x="{:.2}" y="{:.2}" width="8" height="8" fill="#202020"/>"##,
            p.x - 4.0,
            p.y - 4.0
        );
    }
    out.push_str("</svg>\n");
    out
}

/// The plot as an RGBA raster (sRGB values in `[0, 1]`), anti-aliased.
pub fn plot_raster(ch: &Channel, o: &PlotOptions) -> Raster {
    let (w, h) = (o.width.max(16), o.height.max(16));
    let o = PlotOptions { width: w, height: h, ..*o };
    let s = layout(ch, &o);
    let mut r = Raster::new(w, h, [1.0, 1.0, 1.0, 1.0])
        .unwrap_or_else(|_| Raster::new(16, 16, [1.0; 4]).expect("16×16"));
    if let Some(y) = s.axis {
        line(&mut r, DVec2::new(0.0, y), DVec2::new(f64::from(w), y), 0.5, [0.78, 0.78, 0.78]);
    }
    for (a, b) in &s.handles {
        line(&mut r, *a, *b, 0.5, [0.82, 0.5, 0.0]);
        disc(&mut r, *b, 3.0, [0.82, 0.5, 0.0]);
    }
    for p in s.curve.windows(2) {
        line(&mut r, p[0], p[1], 1.0, [0.12, 0.37, 0.75]);
    }
    for p in &s.keys {
        square(&mut r, *p, 4.0, [0.12, 0.12, 0.12]);
    }
    r
}

fn blend(r: &mut Raster, x: i64, y: i64, cov: f64, c: [f32; 3]) {
    if x < 0 || y < 0 || x >= i64::from(r.width()) || y >= i64::from(r.height()) || cov <= 0.0 {
        return;
    }
    let (x, y) = (x as u32, y as u32);
    let a = cov.min(1.0) as f32;
    if let Some(p) = r.get(x, y) {
        r.set(
            x,
            y,
            [p[0] + (c[0] - p[0]) * a, p[1] + (c[1] - p[1]) * a, p[2] + (c[2] - p[2]) * a, 1.0],
        );
    }
}

/// A segment of half-width `hw` pixels, coverage from the distance to the pixel centre.
fn line(r: &mut Raster, a: DVec2, b: DVec2, hw: f64, c: [f32; 3]) {
    let lo = a.min(b) - DVec2::splat(hw + 1.0);
    let hi = a.max(b) + DVec2::splat(hw + 1.0);
    let (x0, x1) =
        (lo.x.floor().max(-1.0) as i64, hi.x.ceil().min(f64::from(r.width()) + 1.0) as i64);
    let (y0, y1) =
        (lo.y.floor().max(-1.0) as i64, hi.y.ceil().min(f64::from(r.height()) + 1.0) as i64);
    let ab = b - a;
    let len2 = ab.length_squared();
    for y in y0..=y1 {
        for x in x0..=x1 {
            let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let s = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let d = (p - (a + ab * s)).length();
            blend(r, x, y, hw + 0.5 - d, c);
        }
    }
}

fn disc(r: &mut Raster, p: DVec2, rad: f64, c: [f32; 3]) {
    line(r, p, p, rad, c);
}

fn square(r: &mut Raster, p: DVec2, half: f64, c: [f32; 3]) {
    let (x0, x1) = ((p.x - half).floor() as i64, (p.x + half).ceil() as i64);
    let (y0, y1) = ((p.y - half).floor() as i64, (p.y + half).ceil() as i64);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5) - p;
            let cov =
                (half + 0.5 - q.x.abs()).clamp(0.0, 1.0) * (half + 0.5 - q.y.abs()).clamp(0.0, 1.0);
            blend(r, x, y, cov, c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ChannelOptions, Key};

    fn ch() -> Channel {
        Channel::new(
            vec![
                Key::new(0.0, 0.0),
                Key::new(10.0, 5.0),
                Key::linear(20.0, -2.0),
                Key::new(30.0, 1.0),
            ],
            ChannelOptions::DEFAULT,
        )
        .unwrap()
    }

    #[test]
    fn svg_has_curve_keys_and_handles() {
        let svg = plot_svg(&ch(), &PlotOptions::DEFAULT);
        assert!(svg.starts_with("<svg"));
        assert_eq!(svg.matches("<rect x=").count(), 4, "one marker per key");
        // Keys 0, 1 (Bezier) and 2 (end of a Bezier segment) show handles; key 3 follows a
        // linear segment and shows none.
        assert_eq!(svg.matches("<circle").count(), 6);
    }

    #[test]
    fn raster_marks_the_keys() {
        let o = PlotOptions::DEFAULT.with_size(64, 32).with_range(-1.0, 31.0);
        let r = plot_raster(&ch(), &o);
        assert_eq!((r.width(), r.height()), (64, 32));
        let dark = r.pixels().iter().filter(|p| p[0] < 0.3 && p[1] < 0.3 && p[2] < 0.3).count();
        assert!(dark >= 4 * 20, "key markers drawn ({dark} dark pixels)");
        let blue = r.pixels().iter().filter(|p| p[2] > 0.5 && p[0] < 0.5).count();
        assert!(blue > 40, "curve drawn ({blue} blue pixels)");
    }
}
