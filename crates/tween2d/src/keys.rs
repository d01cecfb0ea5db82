//! The key-frame description: curves drawn at key frames, their correspondence, the moving
//! point constraints, the interpolation and the canvas; and its JSON form.

use std::fmt;

use curves::{Channel, DistanceUnit, Ease};
use geom::DVec2;
use serde_json::{Map, Value};

/// How a curve of a key is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Polyline vertices, in order.
    Points(Vec<DVec2>),
    /// Cubic Bezier control points: anchor, handle, handle, anchor, … (`3n + 1` points for an
    /// open curve of `n` segments; `3n` for a closed one, whose last segment returns to the
    /// first anchor).
    Bezier(Vec<DVec2>),
}

impl Shape {
    /// The points (vertices or control points).
    pub fn points(&self) -> &[DVec2] {
        match self {
            Shape::Points(p) | Shape::Bezier(p) => p,
        }
    }
}

/// One curve of one key frame.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyCurve {
    /// Its geometry.
    pub shape: Shape,
    /// Whether it closes back to its first point.
    pub closed: bool,
}

/// One key frame: the drawing at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyFrame {
    /// Time in frames.
    pub frame: f64,
    /// The curves; curve `i` of every key is the same curve.
    pub curves: Vec<KeyCurve>,
}

/// An sRGB colour with straight alpha, components in `[0, 1]`.
pub type Color = [f32; 4];

/// How a curve is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// Stroke colour.
    pub stroke: Color,
    /// Stroke width in canvas units.
    pub width: f64,
    /// Fill colour (closed curves), if any.
    pub fill: Option<Color>,
}

impl Style {
    /// Black, 2 units wide, no fill.
    pub const DEFAULT: Style = Style { stroke: [0.0, 0.0, 0.0, 1.0], width: 2.0, fill: None };
}

impl Default for Style {
    fn default() -> Self {
        Style::DEFAULT
    }
}

/// The drawing area: canvas units are pixels at scale 1; y points **up** (the convention of
/// every inbetween crate), so SVG input and output flip it.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width in canvas units.
    pub width: f64,
    /// Height in canvas units.
    pub height: f64,
    /// Background colour.
    pub background: Color,
}

impl Canvas {
    /// 320 × 240, white.
    pub const DEFAULT: Canvas = Canvas { width: 320.0, height: 240.0, background: [1.0; 4] };
}

/// How a curve's points are matched across keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MatchMode {
    /// [`Bezier`](Self::Bezier) when every key gives the curve as a Bezier path with the same
    /// number of segments, else [`Points`](Self::Points) when every key has the same number of
    /// vertices, else [`Resample`](Self::Resample); pins or `samples` force resampling.
    #[default]
    Auto,
    /// Point `i` of every key corresponds (the counts must agree).
    Points,
    /// Control-point interpolation of Bezier paths of the same structure.
    Bezier,
    /// Normalized arc length (piecewise between pins).
    Resample,
}

/// Where a closed curve starts and which way it runs, per key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Align {
    /// Automatic for resampled closed curves: the start and direction of each key that
    /// minimise the total travel from the previous key; none for point-matched curves.
    #[default]
    Auto,
    /// Keep the input order of every key.
    None,
    /// Force the automatic choice, also for point- and Bezier-matched closed curves (whole
    /// points or whole segments).
    Always,
}

/// The correspondence settings of one curve.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CurveMatch {
    /// Matching mode.
    pub mode: MatchMode,
    /// Extra points spaced evenly by arc length, added to the vertices of every key when
    /// resampling (`None`: only the vertices of all keys).
    pub samples: Option<usize>,
    /// Pinned correspondences: each pin lists, for every key, the index of the input point
    /// (vertex, or Bezier anchor as a control-point index) that corresponds. Pins split the
    /// curve into segments matched piecewise.
    pub pins: Vec<Vec<usize>>,
    /// Closed curves: the input point where each key starts (overrides the automatic choice).
    pub start: Option<Vec<usize>>,
    /// Closed curves: whether each key runs backwards (overrides the automatic choice).
    /// Open curves: run a key backwards (so its last point meets the others' first).
    pub reverse: Option<Vec<bool>>,
    /// Start/direction rule for closed curves.
    pub align: Align,
}

/// The kind of curve a constraint path is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PathKind {
    /// Straight segments through the points.
    #[default]
    Polyline,
    /// A centripetal Catmull-Rom spline through the points.
    CatmullRom,
    /// Cubic Bezier control points (`3n + 1`).
    Bezier,
}

/// A moving point constraint (Reeves 1981): a pinned point follows `path` between two keys, at
/// the distance `speed` gives at each frame.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// The curve.
    pub curve: usize,
    /// The pin (index into the curve's [`CurveMatch::pins`]) that is constrained.
    pub pin: usize,
    /// First key of the span.
    pub from_key: usize,
    /// Last key of the span (> `from_key`).
    pub to_key: usize,
    /// Kind of path.
    pub path_kind: PathKind,
    /// The path's points (canvas units).
    pub path: Vec<DVec2>,
    /// Distance along the path against time in frames; `None`: piecewise linear through the
    /// key points' distances (constant speed between keys).
    pub speed: Option<Channel>,
    /// How the speed channel's value is read.
    pub unit: DistanceUnit,
    /// Largest allowed distance between the path at a key's time and the key's point
    /// (`None`: 1e-6 × (1 + the curve's size)).
    pub tolerance: Option<f64>,
}

/// How each point's path through the keys is interpolated.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum PathInterp {
    /// Straight lines between keys (the chapter's Figure 4.2).
    #[default]
    Linear,
    /// Cubic Hermite between keys with cardinal tangents `(1 − tension)(Pₖ₊₁ − Pₖ₋₁)/(tₖ₊₁ − tₖ₋₁)`
    /// (one-sided at the ends); `tension = 0` is Catmull-Rom, 1 stops at every key.
    Hermite {
        /// Cardinal tension in `[0, 1]`.
        tension: f64,
    },
    /// Linear in a moving rigid frame: between two keys each curve's motion is split into the
    /// best-fitting rotation about its centroid (2D Procrustes: `θ = atan2(Σ aᵢ × bᵢ, Σ aᵢ · bᵢ)`
    /// for the centred points `aᵢ`, `bᵢ`), interpolated by angle, the centroid moving in a
    /// straight line, and the remaining deformation interpolated linearly. A rigid motion of
    /// the keys gives rigid in-betweens (plain linear interpolation shrinks a rotating curve by
    /// `|1 − u + u·e^{iθ}|`).
    Rigid,
    /// Catmull-Rom per point with knot intervals `|ΔP|^α` (centripetal α = ½, chordal α = 1):
    /// no cusps for centripetal; ignores the key spacing in time.
    CatmullRom {
        /// Knot rule.
        kind: curves::CatmullRomKind,
    },
}

/// The interpolation over many keys: a path rule for each point, an ease within each key
/// interval and an optional retiming channel.
#[derive(Clone, Debug, Default)]
pub struct Interpolation {
    /// The per-point path through the keys.
    pub path: PathInterp,
    /// Ease-in/ease-out applied to the parameter of every key interval (`None`: linear).
    pub ease: Option<Ease>,
    /// Retiming: output frame → key time (any channel interpolation). `None`: identity.
    pub timing: Option<Channel>,
}

/// Everything the in-betweener needs: the keys file.
#[derive(Clone, Debug)]
pub struct Keys {
    /// The drawing area.
    pub canvas: Canvas,
    /// Frames per second of animated outputs.
    pub fps: f64,
    /// The interpolation.
    pub interpolation: Interpolation,
    /// The key frames, in increasing time.
    pub keys: Vec<KeyFrame>,
    /// Per-curve correspondence settings (missing entries: defaults).
    pub matches: Vec<CurveMatch>,
    /// Per-curve styles (missing entries: the last given one, or [`Style::DEFAULT`]).
    pub styles: Vec<Style>,
    /// Moving point constraints.
    pub constraints: Vec<Constraint>,
}

impl Keys {
    /// Keys with the default canvas, 24 fps, linear interpolation and no settings.
    pub fn new(keys: Vec<KeyFrame>) -> Keys {
        Keys {
            canvas: Canvas::DEFAULT,
            fps: 24.0,
            interpolation: Interpolation::default(),
            keys,
            matches: Vec::new(),
            styles: Vec::new(),
            constraints: Vec::new(),
        }
    }

    /// The style of curve `i`.
    pub fn style(&self, i: usize) -> Style {
        self.styles.get(i).or(self.styles.last()).cloned().unwrap_or_default()
    }

    /// The correspondence settings of curve `i`.
    pub fn curve_match(&self, i: usize) -> CurveMatch {
        self.matches.get(i).cloned().unwrap_or_default()
    }
}

/// Why a keys file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub enum KeysError {
    /// The text is not JSON.
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A field is missing, has the wrong type or value.
    Field {
        /// The JSON path of the field, e.g. `keys[1].curves[0].points[3]`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A key refers to an SVG file that could not be read or parsed.
    Svg {
        /// The JSON path of the reference.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl fmt::Display for KeysError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeysError::Syntax { line, column, message } => {
                write!(f, "line {line}, column {column}: {message}")
            }
            KeysError::Field { path, message } => write!(f, "`{path}`: {message}"),
            KeysError::Svg { path, message } => write!(f, "`{path}`: {message}"),
        }
    }
}

impl std::error::Error for KeysError {}

fn ferr(path: impl Into<String>, message: impl Into<String>) -> KeysError {
    KeysError::Field { path: path.into(), message: message.into() }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, KeysError> {
    v.as_object().ok_or_else(|| ferr(path, format!("expected an object, found {}", kind(v))))
}

fn array<'a>(v: &'a Value, path: &str) -> Result<&'a Vec<Value>, KeysError> {
    v.as_array().ok_or_else(|| ferr(path, format!("expected an array, found {}", kind(v))))
}

fn number(v: &Value, path: &str) -> Result<f64, KeysError> {
    v.as_f64().ok_or_else(|| ferr(path, format!("expected a number, found {}", kind(v))))
}

fn finite(v: &Value, path: &str) -> Result<f64, KeysError> {
    let x = number(v, path)?;
    if x.is_finite() { Ok(x) } else { Err(ferr(path, "must be finite")) }
}

fn positive(v: &Value, path: &str) -> Result<f64, KeysError> {
    let x = finite(v, path)?;
    if x > 0.0 { Ok(x) } else { Err(ferr(path, format!("must be positive, found {x}"))) }
}

fn index(v: &Value, path: &str) -> Result<usize, KeysError> {
    let x = number(v, path)?;
    if x < 0.0 || x.fract() != 0.0 || x > 1e12 {
        return Err(ferr(path, format!("expected a non-negative whole number, found {x}")));
    }
    Ok(x as usize)
}

fn string<'a>(v: &'a Value, path: &str) -> Result<&'a str, KeysError> {
    v.as_str().ok_or_else(|| ferr(path, format!("expected a string, found {}", kind(v))))
}

fn boolean(v: &Value, path: &str) -> Result<bool, KeysError> {
    v.as_bool().ok_or_else(|| ferr(path, format!("expected true or false, found {}", kind(v))))
}

fn point(v: &Value, path: &str) -> Result<DVec2, KeysError> {
    let a = array(v, path)?;
    if a.len() != 2 {
        return Err(ferr(path, format!("expected a point [x, y], found {} numbers", a.len())));
    }
    Ok(DVec2::new(finite(&a[0], &format!("{path}[0]"))?, finite(&a[1], &format!("{path}[1]"))?))
}

fn points(v: &Value, path: &str) -> Result<Vec<DVec2>, KeysError> {
    array(v, path)?.iter().enumerate().map(|(i, p)| point(p, &format!("{path}[{i}]"))).collect()
}

fn check_fields(o: &Map<String, Value>, path: &str, allowed: &[&str]) -> Result<(), KeysError> {
    for k in o.keys() {
        if !allowed.contains(&k.as_str()) {
            let at = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            return Err(ferr(
                at,
                format!("unknown field (expected one of: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

/// Parses a colour: `#rgb`, `#rrggbb`, `#rrggbbaa`, `rgb(…)`, or an SVG colour name.
pub fn parse_color(text: &str) -> Option<Color> {
    let c: svgtypes::Color = text.trim().parse().ok()?;
    let f = |x: u8| f32::from(x) / 255.0;
    Some([f(c.red), f(c.green), f(c.blue), f(c.alpha)])
}

fn color(v: &Value, path: &str) -> Result<Color, KeysError> {
    let s = string(v, path)?;
    parse_color(s).ok_or_else(|| ferr(path, format!("{s:?} is not a colour (#rrggbb or a name)")))
}

/// Reads the SVG files that a keys file refers to (the library never touches the file system).
pub trait SvgSource {
    /// The text of the SVG file named `name` (as written in the keys file).
    fn read_svg(&self, name: &str) -> Result<String, String>;
}

/// A source that refuses every file (for keys files without SVG references).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSvg;

impl SvgSource for NoSvg {
    fn read_svg(&self, name: &str) -> Result<String, String> {
        Err(format!("cannot read {name:?}: SVG references are not available here"))
    }
}

const TOP_FIELDS: &[&str] = &[
    "canvas",
    "fps",
    "interpolation",
    "keys",
    "svg",
    "key_spacing",
    "correspondence",
    "styles",
    "constraints",
];

impl Keys {
    /// Parses a keys file (schema in the crate docs). SVG references go through `svg`.
    pub fn from_json(text: &str, svg: &dyn SvgSource) -> Result<Keys, KeysError> {
        let v: Value = serde_json::from_str(text).map_err(|e| KeysError::Syntax {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        Keys::from_value(&v, svg)
    }

    /// [`from_json`](Self::from_json) of an already parsed value.
    pub fn from_value(v: &Value, svg: &dyn SvgSource) -> Result<Keys, KeysError> {
        let o = object(v, "(top level)")?;
        check_fields(o, "", TOP_FIELDS)?;
        let mut canvas = Canvas::DEFAULT;
        let mut canvas_given = false;
        if let Some(c) = o.get("canvas") {
            canvas_given = true;
            let co = object(c, "canvas")?;
            check_fields(co, "canvas", &["width", "height", "background"])?;
            if let Some(w) = co.get("width") {
                canvas.width = positive(w, "canvas.width")?;
            }
            if let Some(h) = co.get("height") {
                canvas.height = positive(h, "canvas.height")?;
            }
            if let Some(b) = co.get("background") {
                canvas.background = color(b, "canvas.background")?;
            }
        }
        let fps = match o.get("fps") {
            Some(f) => positive(f, "fps")?,
            None => 24.0,
        };
        let interpolation = match o.get("interpolation") {
            Some(i) => parse_interpolation(i)?,
            None => Interpolation::default(),
        };
        let mut keys = Vec::new();
        match (o.get("keys"), o.get("svg")) {
            (Some(_), Some(_)) => {
                return Err(ferr("svg", "give either \"keys\" or one layered \"svg\", not both"));
            }
            (None, None) => return Err(ferr("keys", "missing (the key frames)")),
            (None, Some(s)) => {
                let name = string(s, "svg")?;
                let text = svg
                    .read_svg(name)
                    .map_err(|m| KeysError::Svg { path: "svg".into(), message: m })?;
                let spacing = match o.get("key_spacing") {
                    Some(x) => positive(x, "key_spacing")?,
                    None => crate::svg::DEFAULT_KEY_SPACING,
                };
                let doc = crate::svg::parse_layers(&text, spacing).map_err(|e| KeysError::Svg {
                    path: "svg".into(),
                    message: format!("{name}: {e}"),
                })?;
                if !canvas_given {
                    canvas.width = doc.width;
                    canvas.height = doc.height;
                }
                keys = doc.keys;
            }
            (Some(k), None) => {
                for (i, kv) in array(k, "keys")?.iter().enumerate() {
                    let p = format!("keys[{i}]");
                    let ko = object(kv, &p)?;
                    check_fields(ko, &p, &["frame", "curves", "svg"])?;
                    let frame = finite(
                        ko.get("frame").ok_or_else(|| ferr(&p, "missing \"frame\""))?,
                        &format!("{p}.frame"),
                    )?;
                    let curves = match (ko.get("curves"), ko.get("svg")) {
                        (Some(c), None) => parse_curves(c, &format!("{p}.curves"))?,
                        (None, Some(s)) => {
                            let sp = format!("{p}.svg");
                            let name = string(s, &sp)?;
                            let text = svg
                                .read_svg(name)
                                .map_err(|m| KeysError::Svg { path: sp.clone(), message: m })?;
                            let doc = crate::svg::parse_single(&text).map_err(|e| {
                                KeysError::Svg { path: sp.clone(), message: format!("{name}: {e}") }
                            })?;
                            if !canvas_given && i == 0 {
                                canvas.width = doc.width;
                                canvas.height = doc.height;
                            }
                            doc.curves
                        }
                        _ => return Err(ferr(&p, "give exactly one of \"curves\" or \"svg\"")),
                    };
                    keys.push(KeyFrame { frame, curves });
                }
            }
        }
        let mut matches = Vec::new();
        if let Some(c) = o.get("correspondence") {
            for (i, m) in array(c, "correspondence")?.iter().enumerate() {
                let p = format!("correspondence[{i}]");
                let (curve, cm) = parse_match(m, &p)?;
                if matches.len() <= curve {
                    matches.resize(curve + 1, CurveMatch::default());
                }
                matches[curve] = cm;
            }
        }
        let mut styles = Vec::new();
        if let Some(s) = o.get("styles") {
            for (i, sv) in array(s, "styles")?.iter().enumerate() {
                styles.push(parse_style(sv, &format!("styles[{i}]"))?);
            }
        }
        let mut constraints = Vec::new();
        if let Some(c) = o.get("constraints") {
            for (i, cv) in array(c, "constraints")?.iter().enumerate() {
                constraints.push(parse_constraint(cv, &format!("constraints[{i}]"))?);
            }
        }
        Ok(Keys { canvas, fps, interpolation, keys, matches, styles, constraints })
    }
}

fn parse_curves(v: &Value, path: &str) -> Result<Vec<KeyCurve>, KeysError> {
    let mut out = Vec::new();
    for (j, cv) in array(v, path)?.iter().enumerate() {
        let p = format!("{path}[{j}]");
        let co = object(cv, &p)?;
        check_fields(co, &p, &["points", "bezier", "closed"])?;
        let closed = match co.get("closed") {
            Some(c) => boolean(c, &format!("{p}.closed"))?,
            None => false,
        };
        let shape = match (co.get("points"), co.get("bezier")) {
            (Some(pts), None) => Shape::Points(points(pts, &format!("{p}.points"))?),
            (None, Some(b)) => Shape::Bezier(points(b, &format!("{p}.bezier"))?),
            _ => return Err(ferr(&p, "give exactly one of \"points\" or \"bezier\"")),
        };
        out.push(KeyCurve { shape, closed });
    }
    Ok(out)
}

fn parse_style(v: &Value, p: &str) -> Result<Style, KeysError> {
    let o = object(v, p)?;
    check_fields(o, p, &["stroke", "width", "fill"])?;
    let mut s = Style::DEFAULT;
    if let Some(c) = o.get("stroke") {
        s.stroke = color(c, &format!("{p}.stroke"))?;
    }
    if let Some(w) = o.get("width") {
        s.width = finite(w, &format!("{p}.width"))?;
        if s.width < 0.0 {
            return Err(ferr(format!("{p}.width"), "must not be negative"));
        }
    }
    if let Some(f) = o.get("fill") {
        s.fill = if f.is_null() { None } else { Some(color(f, &format!("{p}.fill"))?) };
    }
    Ok(s)
}

fn parse_match(v: &Value, p: &str) -> Result<(usize, CurveMatch), KeysError> {
    let o = object(v, p)?;
    check_fields(o, p, &["curve", "match", "samples", "pins", "start", "reverse", "align"])?;
    let curve =
        index(o.get("curve").ok_or_else(|| ferr(p, "missing \"curve\""))?, &format!("{p}.curve"))?;
    let mut m = CurveMatch::default();
    if let Some(x) = o.get("match") {
        let mp = format!("{p}.match");
        m.mode = match string(x, &mp)? {
            "auto" => MatchMode::Auto,
            "points" => MatchMode::Points,
            "bezier" => MatchMode::Bezier,
            "resample" => MatchMode::Resample,
            s => {
                return Err(ferr(mp, format!("{s:?}: expected auto, points, bezier or resample")));
            }
        };
    }
    if let Some(x) = o.get("samples") {
        m.samples = Some(index(x, &format!("{p}.samples"))?);
    }
    if let Some(x) = o.get("pins") {
        let pp = format!("{p}.pins");
        for (i, pin) in array(x, &pp)?.iter().enumerate() {
            let q = format!("{pp}[{i}]");
            let idx = array(pin, &q)?
                .iter()
                .enumerate()
                .map(|(k, n)| index(n, &format!("{q}[{k}]")))
                .collect::<Result<Vec<_>, _>>()?;
            m.pins.push(idx);
        }
    }
    if let Some(x) = o.get("start") {
        let q = format!("{p}.start");
        m.start = Some(
            array(x, &q)?
                .iter()
                .enumerate()
                .map(|(k, n)| index(n, &format!("{q}[{k}]")))
                .collect::<Result<_, _>>()?,
        );
    }
    if let Some(x) = o.get("reverse") {
        let q = format!("{p}.reverse");
        m.reverse = Some(
            array(x, &q)?
                .iter()
                .enumerate()
                .map(|(k, n)| boolean(n, &format!("{q}[{k}]")))
                .collect::<Result<_, _>>()?,
        );
    }
    if let Some(x) = o.get("align") {
        let q = format!("{p}.align");
        m.align = match string(x, &q)? {
            "auto" => Align::Auto,
            "none" => Align::None,
            "always" => Align::Always,
            s => return Err(ferr(q, format!("{s:?}: expected auto, none or always"))),
        };
    }
    Ok((curve, m))
}

fn parse_constraint(v: &Value, p: &str) -> Result<Constraint, KeysError> {
    let o = object(v, p)?;
    check_fields(
        o,
        p,
        &["curve", "pin", "keys", "path", "path_type", "speed", "unit", "tolerance"],
    )?;
    let need = |k: &str| o.get(k).ok_or_else(|| ferr(p, format!("missing \"{k}\"")));
    let curve = index(need("curve")?, &format!("{p}.curve"))?;
    let pin = index(need("pin")?, &format!("{p}.pin"))?;
    let kp = format!("{p}.keys");
    let ks = array(need("keys")?, &kp)?;
    if ks.len() != 2 {
        return Err(ferr(&kp, "expected [first key, last key]"));
    }
    let from_key = index(&ks[0], &format!("{kp}[0]"))?;
    let to_key = index(&ks[1], &format!("{kp}[1]"))?;
    if to_key <= from_key {
        return Err(ferr(
            &kp,
            "the last key must come after the first (a path spans two or more keys)",
        ));
    }
    let path = points(need("path")?, &format!("{p}.path"))?;
    let path_kind = match o.get("path_type") {
        None => PathKind::Polyline,
        Some(x) => {
            let q = format!("{p}.path_type");
            match string(x, &q)? {
                "polyline" => PathKind::Polyline,
                "catmull_rom" => PathKind::CatmullRom,
                "bezier" => PathKind::Bezier,
                s => {
                    return Err(ferr(
                        q,
                        format!("{s:?}: expected polyline, catmull_rom or bezier"),
                    ));
                }
            }
        }
    };
    let unit = match o.get("unit") {
        None => DistanceUnit::Fraction,
        Some(x) => {
            let q = format!("{p}.unit");
            match string(x, &q)? {
                "fraction" => DistanceUnit::Fraction,
                "length" => DistanceUnit::Length,
                s => return Err(ferr(q, format!("{s:?}: expected fraction or length"))),
            }
        }
    };
    let speed = match o.get("speed") {
        None => None,
        Some(s) => Some(parse_channel(s, &format!("{p}.speed"))?),
    };
    let tolerance = match o.get("tolerance") {
        None => None,
        Some(t) => Some(positive(t, &format!("{p}.tolerance"))?),
    };
    Ok(Constraint { curve, pin, from_key, to_key, path_kind, path, speed, unit, tolerance })
}

/// A channel in the curve JSON of `curves::format` (`{"keys": [{"t", "v", …}], …}`).
fn parse_channel(v: &Value, p: &str) -> Result<Channel, KeysError> {
    curves::format::parse_curve_value(v).map(|f| f.channel).map_err(|e| match e {
        curves::format::FormatError::Field { path, message } => {
            ferr(format!("{p}.{path}"), message)
        }
        other => ferr(p, other.to_string()),
    })
}

fn parse_interpolation(v: &Value) -> Result<Interpolation, KeysError> {
    let p = "interpolation";
    if let Some(s) = v.as_str() {
        return Ok(Interpolation { path: path_interp(s, 0.0, p)?, ease: None, timing: None });
    }
    let o = object(v, p)?;
    check_fields(o, p, &["type", "tension", "ease", "timing"])?;
    let tension = match o.get("tension") {
        Some(t) => {
            let t = finite(t, "interpolation.tension")?;
            if !(0.0..=1.0).contains(&t) {
                return Err(ferr("interpolation.tension", format!("must be in [0, 1], found {t}")));
            }
            t
        }
        None => 0.0,
    };
    let path = match o.get("type") {
        Some(t) => path_interp(string(t, "interpolation.type")?, tension, "interpolation.type")?,
        None => PathInterp::Linear,
    };
    let ease = match o.get("ease") {
        Some(e) => parse_ease(e, "interpolation.ease")?,
        None => None,
    };
    let timing = match o.get("timing") {
        Some(t) => Some(parse_channel(t, "interpolation.timing")?),
        None => None,
    };
    Ok(Interpolation { path, ease, timing })
}

fn path_interp(s: &str, tension: f64, p: &str) -> Result<PathInterp, KeysError> {
    use curves::CatmullRomKind as K;
    Ok(match s {
        "linear" => PathInterp::Linear,
        "rigid" => PathInterp::Rigid,
        "hermite" => PathInterp::Hermite { tension },
        "catmull_rom" => PathInterp::Hermite { tension: 0.0 },
        "centripetal" => PathInterp::CatmullRom { kind: K::Centripetal },
        "chordal" => PathInterp::CatmullRom { kind: K::Chordal },
        _ => {
            return Err(ferr(
                p,
                format!(
                    "{s:?}: expected linear, rigid, hermite, catmull_rom, centripetal or chordal"
                ),
            ));
        }
    })
}

fn parse_ease(v: &Value, p: &str) -> Result<Option<Ease>, KeysError> {
    let e = if let Some(s) = v.as_str() {
        match s {
            "linear" | "none" => return Ok(None),
            "smoothstep" => Ease::Smoothstep,
            "smootherstep" => Ease::Smootherstep,
            "sine" => Ease::SineInOut { k1: 0.3, k2: 0.7 },
            "ease" => Ease::CSS_EASE,
            "ease-in" => Ease::CSS_EASE_IN,
            "ease-out" => Ease::CSS_EASE_OUT,
            "ease-in-out" => Ease::CSS_EASE_IN_OUT,
            _ => {
                return Err(ferr(
                    p,
                    format!(
                        "{s:?}: expected linear, smoothstep, smootherstep, sine, ease, ease-in, \
                         ease-out, ease-in-out or an object"
                    ),
                ));
            }
        }
    } else {
        let o = object(v, p)?;
        check_fields(o, p, &["sine", "parabolic", "cubic_bezier"])?;
        let nums = |k: &str, n: usize| -> Result<Option<Vec<f64>>, KeysError> {
            let Some(x) = o.get(k) else { return Ok(None) };
            let q = format!("{p}.{k}");
            let a = array(x, &q)?;
            if a.len() != n {
                return Err(ferr(&q, format!("expected {n} numbers")));
            }
            a.iter()
                .enumerate()
                .map(|(i, y)| finite(y, &format!("{q}[{i}]")))
                .collect::<Result<Vec<_>, _>>()
                .map(Some)
        };
        if let Some(k) = nums("sine", 2)? {
            Ease::SineInOut { k1: k[0], k2: k[1] }
        } else if let Some(k) = nums("parabolic", 2)? {
            Ease::Parabolic { t1: k[0], t2: k[1] }
        } else if let Some(k) = nums("cubic_bezier", 4)? {
            Ease::CubicBezier { x1: k[0], y1: k[1], x2: k[2], y2: k[3] }
        } else {
            return Err(ferr(p, "expected one of \"sine\", \"parabolic\", \"cubic_bezier\""));
        }
    };
    e.validate().map_err(|err| ferr(p, err.to_string()))?;
    Ok(Some(e))
}
