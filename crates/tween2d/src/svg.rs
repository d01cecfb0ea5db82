//! SVG import: key drawings from SVG files (Inkscape or any editor).
//!
//! Each `<path>` subpath, `<polyline>`, `<polygon>`, `<line>`, `<rect>`, `<circle>` and
//! `<ellipse>` becomes one curve, in document order (curve `i` of one key corresponds to curve
//! `i` of the next). Path data is read with `svgtypes` (relative commands, `H`/`V`, smooth
//! curves and arcs are converted to absolute lines and cubics); `transform` attributes of the
//! element and its groups are applied. A subpath made only of lines is a polyline, any other a
//! cubic Bezier path (quadratics are raised to cubics, lines get handles at ⅓ and ⅔); `Z`
//! closes it. Coordinates are taken in the `viewBox` (or `width` × `height`) and flipped to the
//! y-up canvas: `y = (viewBox.y + viewBox.h) − y_svg`, `x = x_svg − viewBox.x`.
//!
//! A layered file holds one key per Inkscape layer (`<g inkscape:groupmode="layer">`, in
//! document order). A layer labelled `frame N`, `key N` or just `N` is the key at frame `N`;
//! when any layer has no such label the keys are placed at frames 1, 1 + spacing, ….

use std::fmt;

use geom::DVec2;
use roxmltree::{Document, Node};
use svgtypes::{SimplePathSegment, SimplifyingPathParser, Transform};

use crate::keys::{KeyCurve, KeyFrame, Shape};

/// Frames between keys read from unlabelled layers.
pub const DEFAULT_KEY_SPACING: f64 = 12.0;

const INKSCAPE_NS: &str = "http://www.inkscape.org/namespaces/inkscape";
const SVG_NS: &str = "http://www.w3.org/2000/svg";
/// Bezier handle length of a quarter circle.
const KAPPA: f64 = 0.552_284_749_830_793_4;

/// Why an SVG file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgError {
    /// 1-based line of the problem (0 when unknown).
    pub line: u32,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SvgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {}", self.line, self.message)
        } else {
            write!(f, "{}", self.message)
        }
    }
}

impl std::error::Error for SvgError {}

/// One SVG drawing: the canvas size and its curves.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgDrawing {
    /// Canvas width (viewBox width).
    pub width: f64,
    /// Canvas height (viewBox height).
    pub height: f64,
    /// The curves in document order.
    pub curves: Vec<KeyCurve>,
}

/// A layered SVG: one key per layer.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgLayers {
    /// Canvas width.
    pub width: f64,
    /// Canvas height.
    pub height: f64,
    /// The keys, one per layer.
    pub keys: Vec<KeyFrame>,
}

struct Ctx<'a> {
    doc: &'a Document<'a>,
    vb: (f64, f64, f64, f64),
}

impl Ctx<'_> {
    fn err(&self, node: Node, message: impl Into<String>) -> SvgError {
        let line = self.doc.text_pos_at(node.range().start).row;
        let mut m = format!("<{}>", node.tag_name().name());
        if let Some(id) = node.attribute("id") {
            m.push_str(&format!(" id {id:?}"));
        }
        SvgError { line, message: format!("{m}: {}", message.into()) }
    }

    fn map(&self, t: &Transform, x: f64, y: f64) -> DVec2 {
        let (px, py) = (t.a * x + t.c * y + t.e, t.b * x + t.d * y + t.f);
        DVec2::new(px - self.vb.0, self.vb.1 + self.vb.3 - py)
    }
}

fn parse_doc(text: &str) -> Result<Document<'_>, SvgError> {
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    Document::parse_with_options(text, opts)
        .map_err(|e| SvgError { line: e.pos().row, message: format!("not well-formed XML: {e}") })
}

fn view_box(doc: &Document) -> Result<(f64, f64, f64, f64), SvgError> {
    let root = doc.root_element();
    if root.tag_name().name() != "svg" {
        return Err(SvgError { line: 1, message: "the root element is not <svg>".into() });
    }
    let err = |m: String| SvgError { line: doc.text_pos_at(root.range().start).row, message: m };
    if let Some(vb) = root.attribute("viewBox") {
        let v: svgtypes::ViewBox = vb.parse().map_err(|e| err(format!("viewBox {vb:?}: {e}")))?;
        if v.w > 0.0 && v.h > 0.0 {
            return Ok((v.x, v.y, v.w, v.h));
        }
        return Err(err(format!("viewBox {vb:?} has no area")));
    }
    let len = |name: &str| -> Result<f64, SvgError> {
        match root.attribute(name) {
            Some(s) => {
                let l: svgtypes::Length =
                    s.parse().map_err(|e| err(format!("{name} {s:?}: {e}")))?;
                if l.number > 0.0 {
                    Ok(l.number)
                } else {
                    Err(err(format!("{name} {s:?} must be positive")))
                }
            }
            None => Err(err(format!("the <svg> has neither viewBox nor {name}"))),
        }
    };
    Ok((0.0, 0.0, len("width")?, len("height")?))
}

fn transform_of(cx: &Ctx, node: Node) -> Result<Transform, SvgError> {
    match node.attribute("transform") {
        Some(s) => {
            s.parse::<Transform>().map_err(|e| cx.err(node, format!("transform {s:?}: {e}")))
        }
        None => Ok(Transform::default()),
    }
}

fn compose(p: &Transform, c: &Transform) -> Transform {
    Transform::new(
        p.a * c.a + p.c * c.b,
        p.b * c.a + p.d * c.b,
        p.a * c.c + p.c * c.d,
        p.b * c.c + p.d * c.d,
        p.a * c.e + p.c * c.f + p.e,
        p.b * c.e + p.d * c.f + p.f,
    )
}

fn is_layer(node: Node) -> bool {
    node.tag_name().name() == "g" && node.attribute((INKSCAPE_NS, "groupmode")) == Some("layer")
}

fn skipped(node: Node) -> bool {
    matches!(
        node.tag_name().name(),
        "defs"
            | "clipPath"
            | "mask"
            | "symbol"
            | "metadata"
            | "pattern"
            | "marker"
            | "style"
            | "title"
            | "desc"
            | "namedview"
    ) || node.tag_name().namespace().is_some_and(|ns| ns != SVG_NS)
}

fn num_attr(cx: &Ctx, node: Node, name: &str, default: Option<f64>) -> Result<f64, SvgError> {
    match node.attribute(name) {
        Some(s) => {
            let l: svgtypes::Length =
                s.parse().map_err(|e| cx.err(node, format!("{name} {s:?}: {e}")))?;
            Ok(l.number)
        }
        None => default.ok_or_else(|| cx.err(node, format!("missing {name}"))),
    }
}

fn ellipse(cx: &Ctx, t: &Transform, c: (f64, f64), r: (f64, f64)) -> KeyCurve {
    let (x, y) = c;
    let (rx, ry) = r;
    let (kx, ky) = (KAPPA * rx, KAPPA * ry);
    let raw = [
        (x + rx, y),
        (x + rx, y + ky),
        (x + kx, y + ry),
        (x, y + ry),
        (x - kx, y + ry),
        (x - rx, y + ky),
        (x - rx, y),
        (x - rx, y - ky),
        (x - kx, y - ry),
        (x, y - ry),
        (x + kx, y - ry),
        (x + rx, y - ky),
    ];
    KeyCurve {
        shape: Shape::Bezier(raw.iter().map(|&(a, b)| cx.map(t, a, b)).collect()),
        closed: true,
    }
}

/// Subpaths of path data, each as (control points in cubic layout, all-lines flag, closed).
fn path_curves(cx: &Ctx, node: Node, t: &Transform, d: &str) -> Result<Vec<KeyCurve>, SvgError> {
    let mut out = Vec::new();
    let mut ctrl: Vec<DVec2> = Vec::new();
    let mut lines_only = true;
    let mut closed = false;
    let mut cur = DVec2::ZERO;
    let flush = |ctrl: &mut Vec<DVec2>, lines_only: bool, closed: bool, out: &mut Vec<KeyCurve>| {
        if ctrl.len() >= 4 {
            let mut c = std::mem::take(ctrl);
            if closed {
                let first = c[0];
                let last = c[c.len() - 1];
                if last != first {
                    c.push(last + (first - last) / 3.0);
                    c.push(last + (first - last) * (2.0 / 3.0));
                    c.push(first);
                }
                c.pop();
            }
            let shape = if lines_only {
                Shape::Points(c.iter().step_by(3).copied().collect())
            } else {
                Shape::Bezier(c)
            };
            let enough = match &shape {
                Shape::Points(p) => p.len() >= if closed { 3 } else { 2 },
                Shape::Bezier(_) => true,
            };
            if enough {
                out.push(KeyCurve { shape, closed });
            }
        }
        ctrl.clear();
    };
    for seg in SimplifyingPathParser::from(d) {
        let seg = seg.map_err(|e| cx.err(node, format!("path data: {e}")))?;
        match seg {
            SimplePathSegment::MoveTo { x, y } => {
                flush(&mut ctrl, lines_only, closed, &mut out);
                lines_only = true;
                closed = false;
                cur = DVec2::new(x, y);
                ctrl.push(cx.map(t, x, y));
            }
            SimplePathSegment::LineTo { x, y } => {
                let a = cx.map(t, cur.x, cur.y);
                let b = cx.map(t, x, y);
                ctrl.push(a + (b - a) / 3.0);
                ctrl.push(a + (b - a) * (2.0 / 3.0));
                ctrl.push(b);
                cur = DVec2::new(x, y);
            }
            SimplePathSegment::CurveTo { x1, y1, x2, y2, x, y } => {
                lines_only = false;
                ctrl.push(cx.map(t, x1, y1));
                ctrl.push(cx.map(t, x2, y2));
                ctrl.push(cx.map(t, x, y));
                cur = DVec2::new(x, y);
            }
            SimplePathSegment::Quadratic { x1, y1, x, y } => {
                lines_only = false;
                let p0 = cx.map(t, cur.x, cur.y);
                let q = cx.map(t, x1, y1);
                let p = cx.map(t, x, y);
                ctrl.push(p0 + (q - p0) * (2.0 / 3.0));
                ctrl.push(p + (q - p) * (2.0 / 3.0));
                ctrl.push(p);
                cur = DVec2::new(x, y);
            }
            SimplePathSegment::ClosePath => {
                closed = true;
            }
        }
    }
    flush(&mut ctrl, lines_only, closed, &mut out);
    Ok(out)
}

fn shape_curves(cx: &Ctx, node: Node, t: &Transform) -> Result<Vec<KeyCurve>, SvgError> {
    let name = node.tag_name().name();
    Ok(match name {
        "path" => match node.attribute("d") {
            Some(d) => path_curves(cx, node, t, d)?,
            None => Vec::new(),
        },
        "polyline" | "polygon" => {
            let pts: Vec<DVec2> =
                svgtypes::PointsParser::from(node.attribute("points").unwrap_or(""))
                    .map(|(x, y)| cx.map(t, x, y))
                    .collect();
            let closed = name == "polygon";
            if pts.len() < if closed { 3 } else { 2 } {
                return Err(cx.err(node, format!("points: only {} points", pts.len())));
            }
            vec![KeyCurve { shape: Shape::Points(pts), closed }]
        }
        "line" => {
            let g = |n| num_attr(cx, node, n, Some(0.0));
            vec![KeyCurve {
                shape: Shape::Points(vec![
                    cx.map(t, g("x1")?, g("y1")?),
                    cx.map(t, g("x2")?, g("y2")?),
                ]),
                closed: false,
            }]
        }
        "rect" => {
            let x = num_attr(cx, node, "x", Some(0.0))?;
            let y = num_attr(cx, node, "y", Some(0.0))?;
            let w = num_attr(cx, node, "width", None)?;
            let h = num_attr(cx, node, "height", None)?;
            vec![KeyCurve {
                shape: Shape::Points(vec![
                    cx.map(t, x, y),
                    cx.map(t, x + w, y),
                    cx.map(t, x + w, y + h),
                    cx.map(t, x, y + h),
                ]),
                closed: true,
            }]
        }
        "circle" => {
            let c = (num_attr(cx, node, "cx", Some(0.0))?, num_attr(cx, node, "cy", Some(0.0))?);
            let r = num_attr(cx, node, "r", None)?;
            vec![ellipse(cx, t, c, (r, r))]
        }
        "ellipse" => {
            let c = (num_attr(cx, node, "cx", Some(0.0))?, num_attr(cx, node, "cy", Some(0.0))?);
            let r = (num_attr(cx, node, "rx", None)?, num_attr(cx, node, "ry", None)?);
            vec![ellipse(cx, t, c, r)]
        }
        _ => Vec::new(),
    })
}

fn collect(
    cx: &Ctx,
    node: Node,
    parent: &Transform,
    out: &mut Vec<KeyCurve>,
) -> Result<(), SvgError> {
    for child in node.children().filter(Node::is_element) {
        if skipped(child) {
            continue;
        }
        let t = compose(parent, &transform_of(cx, child)?);
        if child.tag_name().name() == "g" || child.tag_name().name() == "a" {
            collect(cx, child, &t, out)?;
        } else {
            out.extend(shape_curves(cx, child, &t)?);
        }
    }
    Ok(())
}

/// Reads one key drawing: every curve of the file.
pub fn parse_single(text: &str) -> Result<SvgDrawing, SvgError> {
    let doc = parse_doc(text)?;
    let vb = view_box(&doc)?;
    let cx = Ctx { doc: &doc, vb };
    let mut curves = Vec::new();
    let root = doc.root_element();
    collect(&cx, root, &transform_of(&cx, root)?, &mut curves)?;
    if curves.is_empty() {
        return Err(SvgError { line: 0, message: "the file has no paths or shapes".into() });
    }
    Ok(SvgDrawing { width: vb.2, height: vb.3, curves })
}

fn label_frame(label: &str) -> Option<f64> {
    let l = label.trim();
    let l = l
        .strip_prefix("frame")
        .or_else(|| l.strip_prefix("Frame"))
        .or_else(|| l.strip_prefix("key"))
        .or_else(|| l.strip_prefix("Key"))
        .unwrap_or(l);
    let x: f64 = l.trim().parse().ok()?;
    x.is_finite().then_some(x)
}

/// Reads a layered file: one key per Inkscape layer (see the module docs).
pub fn parse_layers(text: &str, spacing: f64) -> Result<SvgLayers, SvgError> {
    let doc = parse_doc(text)?;
    let vb = view_box(&doc)?;
    let cx = Ctx { doc: &doc, vb };
    let root = doc.root_element();
    let rt = transform_of(&cx, root)?;
    let mut layers = Vec::new();
    // Top-level layers (directly under the root, or under plain groups).
    fn find<'a, 'i>(n: Node<'a, 'i>, out: &mut Vec<Node<'a, 'i>>) {
        for c in n.children().filter(Node::is_element) {
            if is_layer(c) {
                out.push(c);
            } else if c.tag_name().name() == "g" {
                find(c, out);
            }
        }
    }
    find(root, &mut layers);
    if layers.len() < 2 {
        return Err(SvgError {
            line: 0,
            message: format!(
                "found {} Inkscape layers (<g inkscape:groupmode=\"layer\">); a layered keys \
                 file needs one layer per key, at least 2",
                layers.len()
            ),
        });
    }
    let labels: Vec<Option<f64>> =
        layers.iter().map(|l| l.attribute((INKSCAPE_NS, "label")).and_then(label_frame)).collect();
    let labelled = labels.iter().all(Option::is_some);
    let mut keys = Vec::new();
    for (i, layer) in layers.iter().enumerate() {
        let mut t = rt;
        // Transforms of the groups between the root and the layer.
        let mut chain: Vec<Node> =
            layer.ancestors().filter(|a| a.is_element() && *a != root).collect();
        chain.reverse();
        for g in chain {
            t = compose(&t, &transform_of(&cx, g)?);
        }
        let mut curves = Vec::new();
        collect(&cx, *layer, &t, &mut curves)?;
        if curves.is_empty() {
            return Err(cx.err(*layer, format!("layer {i} has no paths or shapes")));
        }
        let frame = if labelled { labels[i].unwrap_or(0.0) } else { 1.0 + spacing * i as f64 };
        keys.push(KeyFrame { frame, curves });
    }
    Ok(SvgLayers { width: vb.2, height: vb.3, keys })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_paths_flip_y_and_apply_transforms() {
        let s = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 50">
          <g transform="translate(10,0)"><path d="M0 0 L10 0 l0 10 z"/></g>
          <circle cx="50" cy="25" r="5"/></svg>"#;
        let d = parse_single(s).unwrap();
        assert_eq!(d.curves.len(), 2);
        assert_eq!(
            d.curves[0].shape,
            Shape::Points(vec![
                DVec2::new(10.0, 50.0),
                DVec2::new(20.0, 50.0),
                DVec2::new(20.0, 40.0)
            ])
        );
        assert!(d.curves[0].closed);
        let Shape::Bezier(c) = &d.curves[1].shape else { panic!("circle is a Bezier") };
        assert_eq!(c.len(), 12);
        assert_eq!(c[0], DVec2::new(55.0, 25.0));
    }

    #[test]
    fn layers_become_keys() {
        let s = r#"<svg xmlns="http://www.w3.org/2000/svg"
            xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" width="10" height="10">
          <g inkscape:groupmode="layer" inkscape:label="frame 1"><path d="M0 0 H5"/></g>
          <g inkscape:groupmode="layer" inkscape:label="frame 9"><path d="M0 5 H5"/></g></svg>"#;
        let l = parse_layers(s, 12.0).unwrap();
        assert_eq!(l.keys.len(), 2);
        assert_eq!(l.keys[1].frame, 9.0);
        assert_eq!(
            l.keys[1].curves[0].shape,
            Shape::Points(vec![DVec2::new(0.0, 5.0), DVec2::new(5.0, 5.0)])
        );
        assert!(
            parse_layers("<svg xmlns='http://www.w3.org/2000/svg' width='1' height='1'/>", 12.0)
                .is_err()
        );
        assert!(parse_single("<svg").unwrap_err().to_string().contains("line 1"));
    }
}
