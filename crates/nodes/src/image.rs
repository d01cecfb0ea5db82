//! Image nodes: the feature-line morph (§4.5, `morph` crate) and procedural pictures to feed
//! it.

use std::sync::Arc;

use geom::{DVec2, DVec3, Raster};
use morph::{FeatureLine, FeatureMorph, FieldOptions, LineInterpolation, LinePair, LineWeights};
use scene::node::StaticArg;
use scene::{AssetLoader, Node, Port, PortType, Value};

use crate::ports::{Inputs, image_port, strings, vec3_port};

/// `image_morph(src, dst, t, "0.3 0.2 0.7 0.2 > 0.2 0.3 0.8 0.3", …)`: Beier–Neely.
///
/// String arguments:
/// - a line pair `"x1 y1 x2 y2 > x1 y1 x2 y2"`: the feature line in `src`, then in `dst`, in
///   **fractions of the image width and height** (0, 0 the top-left corner, 1, 1 the
///   bottom-right), so a scene works at any image size;
/// - `"pairs from FILE.json"`: the line pairs of a morph project file (`morph::project`, the
///   reference scripts' JSON; pixel coordinates as that format says), loaded with the scene;
/// - `"center"`: interpolate lines by centre, angle and length instead of endpoints.
///
/// Inputs: `src`, `dst` (images of one size), `t` (0 gives `src` and 1 gives `dst` bit for
/// bit), and Eq. 4.10's constants `a` (1), `b` (2), `p` (0.5). Both images are warped to the
/// lines at `t` and cross-dissolved.
#[derive(Debug)]
pub struct ImageMorphNode {
    /// Pairs in fractions of the image size.
    relative: Vec<(DVec2, DVec2, DVec2, DVec2)>,
    /// Pairs in pixels (from a project file).
    pixels: Vec<LinePair>,
    interpolation: LineInterpolation,
}

impl ImageMorphNode {
    /// The registry doc.
    pub const DOC: &'static str = "image_morph(src, dst, t, \"x1 y1 x2 y2 > x1 y1 x2 y2\"…, \"pairs from FILE.json\", \"center\", a, b, p): Beier–Neely morph; line coordinates in fractions of the image size";

    /// Parses the line pairs and options.
    pub fn from_args(
        args: &[StaticArg],
        loader: &dyn AssetLoader,
    ) -> Result<ImageMorphNode, String> {
        let mut relative = Vec::new();
        let mut pixels = Vec::new();
        let mut interpolation = LineInterpolation::Endpoints;
        for s in strings(args) {
            let s = s.trim();
            if s == "center" {
                interpolation = LineInterpolation::CenterAngleLength;
            } else if let Some(file) = s.strip_prefix("pairs from ") {
                let text =
                    loader.load_text(file.trim()).map_err(|e| format!("image_morph: {e}"))?;
                let project = morph::project::Project::from_json(&text)
                    .map_err(|e| format!("image_morph: {}: {e}", file.trim()))?;
                let m = project.feature_morph(0.0).ok_or_else(|| {
                    format!("image_morph: {}: the project has no line pairs", file.trim())
                })?;
                pixels.extend(m.pairs);
            } else {
                let (a, b) = s.split_once('>').ok_or_else(|| {
                    format!(
                        "image_morph: \"{s}\" is not a line pair \"x1 y1 x2 y2 > x1 y1 x2 y2\", \"pairs from FILE\" or \"center\""
                    )
                })?;
                let nums = |t: &str| -> Option<[f64; 4]> {
                    let v: Vec<f64> =
                        t.split_whitespace().map(|x| x.parse().ok()).collect::<Option<_>>()?;
                    (v.len() == 4 && v.iter().all(|x| x.is_finite()))
                        .then(|| [v[0], v[1], v[2], v[3]])
                };
                let (Some(p), Some(q)) = (nums(a), nums(b)) else {
                    return Err(format!(
                        "image_morph: line pair \"{s}\": give four numbers on each side of >"
                    ));
                };
                relative.push((
                    DVec2::new(p[0], p[1]),
                    DVec2::new(p[2], p[3]),
                    DVec2::new(q[0], q[1]),
                    DVec2::new(q[2], q[3]),
                ));
            }
        }
        if relative.is_empty() && pixels.is_empty() {
            return Err("image_morph: give at least one line pair".into());
        }
        Ok(ImageMorphNode { relative, pixels, interpolation })
    }

    /// The line pairs in pixels for an image of `w × h`.
    fn pairs(&self, w: u32, h: u32) -> Vec<LinePair> {
        let s = DVec2::new(w as f64, h as f64);
        let mut v: Vec<LinePair> = self
            .relative
            .iter()
            .map(|(a, b, c, d)| {
                LinePair::new(FeatureLine::new(*a * s, *b * s), FeatureLine::new(*c * s, *d * s))
            })
            .collect();
        v.extend_from_slice(&self.pixels);
        v
    }
}

impl Node for ImageMorphNode {
    fn inputs(&self) -> Vec<Port> {
        vec![
            image_port("src"),
            image_port("dst"),
            Port::scalar("t", 0.0),
            Port::scalar("a", LineWeights::DEFAULT.a),
            Port::scalar("b", LineWeights::DEFAULT.b),
            Port::scalar("p", LineWeights::DEFAULT.p),
        ]
    }

    fn outputs(&self) -> Vec<Port> {
        vec![Port::new("image", PortType::Image)]
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let (src, dst) = (inp.image(0)?, inp.image(1)?);
        let t = inp.scalar(2)?;
        let weights = LineWeights { a: inp.scalar(3)?, b: inp.scalar(4)?, p: inp.scalar(5)? };
        let m = FeatureMorph {
            pairs: self.pairs(src.width(), src.height()),
            field: FieldOptions::DEFAULT.with_weights(weights),
            interpolation: self.interpolation,
            ..FeatureMorph::default()
        };
        let frame = m.frame(src, dst, t).map_err(|e| format!("image_morph: {e}"))?;
        Ok(vec![Value::Image(Arc::new(frame.image))])
    }
}

/// The shape a [`PictureNode`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Figure {
    Disc,
    Square,
    Star,
    Ring,
}

/// `picture("disc", width: 256, height: 256, …)`: a procedural image, antialiased.
///
/// String argument: the figure (`disc`, `square`, `star` with five points, `ring`). Inputs:
/// `width`, `height` (pixels, 1 to 4096; 128), `cx`, `cy` (the centre in fractions of the
/// width and height; ½), `radius` (a fraction of the smaller side; 0.35), `angle` (degrees, a
/// rotation of the square and the star), `color` and `background` (sRGB in `[0, 1]`).
/// Coverage is the fraction of a pixel's 4 × 4 sample points inside the figure, so edges are
/// smooth; the output is sRGB with opaque alpha.
#[derive(Debug)]
pub struct PictureNode {
    figure: Figure,
}

impl PictureNode {
    /// The registry doc.
    pub const DOC: &'static str = "picture(\"disc\"|\"square\"|\"star\"|\"ring\", width, height, cx, cy, radius, angle, color, background): a procedural antialiased image (centre and radius in fractions of the image)";

    /// Parses the figure.
    pub fn from_args(args: &[StaticArg]) -> Result<PictureNode, String> {
        let mut figure = Figure::Disc;
        for s in strings(args) {
            figure = match s.trim() {
                "disc" => Figure::Disc,
                "square" => Figure::Square,
                "star" => Figure::Star,
                "ring" => Figure::Ring,
                other => {
                    return Err(format!(
                        "picture: unknown figure \"{other}\" (disc, square, star, ring)"
                    ));
                }
            };
        }
        Ok(PictureNode { figure })
    }

    /// Whether the point `(x, y)` (relative to the centre, in units of the radius, unrotated)
    /// is inside the figure.
    fn inside(&self, x: f64, y: f64) -> bool {
        match self.figure {
            Figure::Disc => x * x + y * y <= 1.0,
            Figure::Ring => (0.6 * 0.6..=1.0).contains(&(x * x + y * y)),
            Figure::Square => x.abs() <= 1.0 && y.abs() <= 1.0,
            Figure::Star => {
                // A five-pointed star: tips at radius 1, notches at 0.45, straight edges. By
                // symmetry, test the point's angle folded into the first half-sector against
                // the edge from the tip (0, 1) to the notch at 36°.
                let r = (x * x + y * y).sqrt();
                if r == 0.0 {
                    return true;
                }
                // Tip up: angle from the −y axis (image y is down).
                let a = x.atan2(-y).rem_euclid(std::f64::consts::TAU);
                let sector = std::f64::consts::TAU / 10.0;
                let f = (a / sector).rem_euclid(2.0);
                let u = if f <= 1.0 { f } else { 2.0 - f };
                let inner = 0.45;
                // Straight edges between tip and notch: intersect the ray with the segment.
                let (t0, t1) = (0.0f64, sector);
                let tip = DVec2::new(t0.sin(), t0.cos());
                let notch = DVec2::new(t1.sin(), t1.cos()) * inner;
                let th = u * sector;
                let dir = DVec2::new(th.sin(), th.cos());
                // Ray s·dir meets tip + k·(notch − tip): solve 2×2.
                let e = notch - tip;
                let det = dir.x * (-e.y) - dir.y * (-e.x);
                let s_hit = (tip.x * (-e.y) - tip.y * (-e.x)) / det;
                r <= s_hit
            }
        }
    }
}

impl Node for PictureNode {
    fn inputs(&self) -> Vec<Port> {
        vec![
            Port::scalar("width", 128.0),
            Port::scalar("height", 128.0),
            Port::scalar("cx", 0.5),
            Port::scalar("cy", 0.5),
            Port::scalar("radius", 0.35),
            Port::scalar("angle", 0.0),
            vec3_port("color", DVec3::new(0.9, 0.55, 0.2)),
            vec3_port("background", DVec3::new(0.1, 0.1, 0.12)),
        ]
    }

    fn outputs(&self) -> Vec<Port> {
        vec![Port::new("image", PortType::Image)]
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let size = |i: usize| -> Result<u32, String> {
            let v = inp.scalar(i)?.round();
            if (1.0..=4096.0).contains(&v) {
                Ok(v as u32)
            } else {
                Err(format!("picture: {} must be 1 to 4096 pixels, got {v}", ports[i].name))
            }
        };
        let (w, h) = (size(0)?, size(1)?);
        let (cx, cy) = (inp.scalar(2)? * w as f64, inp.scalar(3)? * h as f64);
        let r = inp.scalar(4)? * w.min(h) as f64;
        if r <= 0.0 {
            return Err(format!("picture: radius must be positive, got {}", inp.scalar(4)?));
        }
        let (sin, cos) = inp.scalar(5)?.to_radians().sin_cos();
        let color = inp.vec3(6)?.clamp(DVec3::ZERO, DVec3::ONE);
        let bg = inp.vec3(7)?.clamp(DVec3::ZERO, DVec3::ONE);
        const N: u32 = 4;
        let mut px = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let mut hits = 0u32;
                for sy in 0..N {
                    for sx in 0..N {
                        let dx = (x as f64 + (sx as f64 + 0.5) / N as f64 - cx) / r;
                        let dy = (y as f64 + (sy as f64 + 0.5) / N as f64 - cy) / r;
                        // Rotate the sample back into the figure's frame.
                        let (ux, uy) = (cos * dx + sin * dy, -sin * dx + cos * dy);
                        hits += u32::from(self.inside(ux, uy));
                    }
                }
                let c = hits as f64 / (N * N) as f64;
                let v = bg + (color - bg) * c;
                px.push([v.x as f32, v.y as f32, v.z as f32, 1.0]);
            }
        }
        let img = Raster::from_pixels(w, h, px).map_err(|e| format!("picture: {e}"))?;
        Ok(vec![Value::Image(Arc::new(img))])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{MemoryAssets, NoAssets};

    fn s(v: &[&str]) -> Vec<StaticArg> {
        v.iter().map(|x| StaticArg::Str((*x).into())).collect()
    }

    fn picture(fig: &str, set: &[(&str, f64)]) -> Arc<Raster> {
        let node = PictureNode::from_args(&s(&[fig])).unwrap();
        let vals: Vec<Value> = node
            .inputs()
            .iter()
            .map(|p| match set.iter().find(|(n, _)| *n == p.name) {
                Some((_, v)) => Value::Scalar(*v),
                None => p.default.clone().unwrap(),
            })
            .collect();
        match &node.eval(&vals).unwrap()[0] {
            Value::Image(i) => Arc::clone(i),
            _ => unreachable!("an image output"),
        }
    }

    #[test]
    fn pictures_cover_the_right_area() {
        // A disc of radius 0.35·100 = 35 px covers π·35² px² within the antialiasing error.
        let img = picture("disc", &[("width", 100.0), ("height", 100.0)]);
        let bg = 0.1f32;
        let fg = 0.9f32;
        let area: f64 = img.pixels().iter().map(|p| ((p[0] - bg) / (fg - bg)) as f64).sum();
        let exact = std::f64::consts::PI * 35.0 * 35.0;
        assert!((area - exact).abs() < 0.01 * exact, "{area} vs {exact}");
        let sq = picture("square", &[("width", 100.0), ("height", 100.0)]);
        let area: f64 = sq.pixels().iter().map(|p| ((p[0] - bg) / (fg - bg)) as f64).sum();
        assert!((area - 70.0 * 70.0).abs() < 1.0, "{area}");
        // The star (tip radius 1, notch 0.45): ten triangles of area ½·1·0.45·sin 36°.
        let st = picture("star", &[("width", 200.0), ("height", 200.0)]);
        let area: f64 = st.pixels().iter().map(|p| ((p[0] - bg) / (fg - bg)) as f64).sum();
        let exact = 10.0 * 0.5 * 0.45 * 36f64.to_radians().sin() * 70.0 * 70.0;
        assert!((area - exact).abs() < 0.01 * exact, "{area} vs {exact}");
        assert!(PictureNode::from_args(&s(&["heart"])).is_err());
    }

    #[test]
    fn morph_ends_are_the_images_bitwise() {
        let a = picture("disc", &[("width", 48.0), ("height", 32.0)]);
        let b = picture("star", &[("width", 48.0), ("height", 32.0), ("cx", 0.6)]);
        let node = ImageMorphNode::from_args(
            &s(&["0.25 0.5 0.75 0.5 > 0.375 0.5 0.875 0.5", "0.5 0.2 0.5 0.8 > 0.6 0.1 0.6 0.9"]),
            &NoAssets,
        )
        .unwrap();
        let run = |t: f64| {
            let mut v = vec![Value::Image(a.clone()), Value::Image(b.clone()), Value::Scalar(t)];
            v.extend(node.inputs()[3..].iter().map(|p| p.default.clone().unwrap()));
            match &node.eval(&v).unwrap()[0] {
                Value::Image(i) => (**i).clone(),
                _ => unreachable!("an image output"),
            }
        };
        assert_eq!(run(0.0), *a);
        assert_eq!(run(1.0), *b);
        let mid = run(0.5);
        assert_ne!(mid, *a);
        assert_ne!(mid, *b);
        // Pairs are scaled to the image: (0.25, 0.5) of 48×32 is (12, 16).
        assert_eq!(node.pairs(48, 32)[0].a.p, DVec2::new(12.0, 16.0));
        for bad in [&["0.1 0.2 0.3 > 1 2 3 4"][..], &["x"], &[]] {
            assert!(ImageMorphNode::from_args(&s(bad), &NoAssets).is_err(), "{bad:?}");
        }
        let small = picture("disc", &[("width", 8.0), ("height", 8.0)]);
        let v = [Value::Image(a), Value::Image(small), Value::Scalar(0.5)];
        let mut v = v.to_vec();
        v.extend(node.inputs()[3..].iter().map(|p| p.default.clone().unwrap()));
        assert!(node.eval(&v).unwrap_err().contains("differ in size"));
    }

    #[test]
    fn pairs_from_a_project_file() {
        let json = r#"{"pairs": [{"src": [[1, 2], [10, 2]], "dst": [[2, 3], [11, 3]]}]}"#;
        let assets = MemoryAssets::new().with_text("lines.json", json);
        let node = ImageMorphNode::from_args(&s(&["pairs from lines.json"]), &assets).unwrap();
        // Centre coordinates in the file, image coordinates (+½) in the node.
        assert_eq!(node.pairs(16, 16)[0].a.p, DVec2::new(1.5, 2.5));
        assert!(ImageMorphNode::from_args(&s(&["pairs from none.json"]), &assets).is_err());
    }
}
