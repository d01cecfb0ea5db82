//! From the syntax tree to a [`scene::Scene`]: name resolution, constant folding, tracks
//! from the command statements, programs from expressions and actors, the node graph.
#![expect(
    clippy::result_large_err,
    reason = "a diagnostic is built once per mistake; boxing it buys nothing"
)]

use std::collections::{BTreeSet, HashMap};
use std::sync::Arc;

use scene::expr::{BinOp, Builtin, Expr as IrExpr, Stmt as IrStmt, fold};
use scene::node::{Input, NodeInstance, StaticArg};
use scene::{
    Absolute, AssetLoader, BuildError, CameraSpec, ChannelId, Ease, LookAt, NodeRegistry, ObjectId,
    Program, ProgramKind, Read, Relative, RotateOrder, SceneBuilder, Span, TrackBuilder,
    TrackError, Value,
};

use crate::ast::*;
use crate::diag::{Diagnostic, Sources, closest};

/// A constant value of the command language: a number or a vector.
#[derive(Clone, Debug, PartialEq)]
enum Const {
    Num(f64),
    Vec(Vec<f64>),
}

/// The interpolation, easing mode and Penner parameters of the segment that starts at a key.
type Segment = (curves::Interpolation, curves::EaseMode, curves::PennerParams);

/// A key of a key list: frame, value, segment, statement, handles.
type KeyEntry = (f64, f64, Segment, Span, KeyShape);

/// The handles of a key as its `handles` clause gives them (left and right type, offsets from
/// the key); without a clause, auto-clamped at the default offsets.
#[derive(Clone, Copy, Debug, PartialEq)]
struct KeyShape {
    left: curves::HandleType,
    right: curves::HandleType,
    offsets: Option<[geom::DVec2; 2]>,
}

impl KeyShape {
    const DEFAULT: KeyShape = KeyShape {
        left: curves::HandleType::AutoClamped,
        right: curves::HandleType::AutoClamped,
        offsets: None,
    };

    fn key(&self, frame: f64, value: f64, (ip, mode, params): Segment) -> curves::Key {
        let mut k = curves::Key::new(frame, value)
            .with_interpolation(ip)
            .with_handle_types(self.left, self.right)
            .with_params(params);
        k.easing = mode;
        match self.offsets {
            Some([l, r]) => {
                let p = geom::DVec2::new(frame, value);
                k.with_handles(p + l, p + r)
            }
            None => k,
        }
    }
}

/// The handle types of the language's `handles` clause, as written (Blender's five, then the
/// Maya rules and Fritsch–Carlson).
pub const HANDLE_TYPES: [&str; 11] = [
    "free",
    "aligned",
    "vector",
    "auto",
    "auto_clamped",
    "spline",
    "clamped",
    "plateau",
    "flat",
    "maya_auto",
    "monotone",
];

/// The handle type of a name of [`HANDLE_TYPES`].
pub fn handle_type(name: &str) -> Option<curves::HandleType> {
    if !HANDLE_TYPES.contains(&name) {
        return None;
    }
    curves::HandleType::from_name(&name.to_ascii_uppercase())
}

/// The Penner families of a key's `ease` clause (and of `change … ease`), in Blender's menu
/// order.
pub const EASE_FAMILIES: [&str; 10] =
    ["sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "bounce", "elastic"];

/// The Penner family of a name of [`EASE_FAMILIES`].
pub fn ease_family(name: &str) -> Option<curves::PennerFamily> {
    let i = EASE_FAMILIES.iter().position(|f| *f == name)?;
    curves::PennerFamily::ALL.get(i).copied()
}

/// The easing mode of a key's `ease` clause: `in`, `out`, `inout` (also `in_out`); without a
/// mode word, in-out (as `change … ease`).
pub fn ease_mode(word: Option<&str>) -> Option<curves::EaseMode> {
    Some(match word {
        Some("in") => curves::EaseMode::In,
        Some("out") => curves::EaseMode::Out,
        None | Some("inout" | "in_out") => curves::EaseMode::InOut,
        Some(_) => return None,
    })
}

/// The modes of a key list's `extrapolate` clause.
pub const EXTRAPOLATIONS: [&str; 6] =
    ["constant", "linear", "sloped", "cycle", "cycle_offset", "oscillate"];

/// The extrapolation of a mode of [`EXTRAPOLATIONS`] with the number written after it: the
/// count of repetitions of `cycle`, `cycle_offset` and `oscillate` (a whole number, 0 or none
/// for forever), the slope of `sloped` (value per frame, required); `constant` and `linear`
/// take none. The error says what is wrong with the number.
pub fn extrapolation_with(name: &str, arg: Option<f64>) -> Result<curves::Extrapolation, String> {
    use curves::Extrapolation as E;
    let count = |a: Option<f64>| -> Result<u32, String> {
        match a {
            None => Ok(0),
            Some(n) if n >= 0.0 && n.fract() == 0.0 && n <= 1_000_000.0 => Ok(n as u32),
            Some(n) => Err(format!(
                "the count of `{name}` repetitions must be a whole number from 0 (forever) to 1000000, not {n}"
            )),
        }
    };
    let none = |e: E| match arg {
        None => Ok(e),
        Some(n) => Err(format!("`{name}` takes no number (found {n})")),
    };
    match name {
        "constant" => none(E::Constant),
        "linear" => none(E::Linear),
        "sloped" => match arg {
            Some(s) if s.is_finite() => Ok(E::Sloped(s)),
            Some(s) => Err(format!("the slope of `sloped` must be finite, not {s}")),
            None => Err("`sloped` needs its slope (value per frame), e.g. `sloped 0.5`".into()),
        },
        "cycle" => Ok(E::Cycle { count: count(arg)? }),
        "cycle_offset" => Ok(E::CycleOffset { count: count(arg)? }),
        "oscillate" => Ok(E::Oscillate { count: count(arg)? }),
        _ => Err(format!("unknown extrapolation `{name}`")),
    }
}

/// The options of a key list's curve with these extrapolations before and after its keys.
///
/// A cyclic mode with a count becomes Blender's Cycles modifier with that side's count
/// (`count_before`, `count_after`; the other side repeats forever when it is also cyclic, and
/// keeps its own extrapolation otherwise) over constant extrapolation. Beyond the last
/// repetition the curve therefore holds its end key's value, as in Blender: `cycle` continues
/// where the last repetition ends, `cycle_offset` and an odd count of `oscillate` jump back
/// to the end key's value. Without counts, the modes are the curve's own extrapolations.
pub fn channel_options(
    pre: curves::Extrapolation,
    post: curves::Extrapolation,
) -> curves::ChannelOptions {
    use curves::{CycleMode as M, Extrapolation as E};
    let cyc = |e: E| match e {
        E::Cycle { count } => Some((M::Repeat, count)),
        E::CycleOffset { count } => Some((M::RepeatOffset, count)),
        E::Oscillate { count } => Some((M::Mirror, count)),
        _ => None,
    };
    let options = curves::ChannelOptions::DEFAULT;
    let (cp, cq) = (cyc(pre), cyc(post));
    if cp.is_some_and(|c| c.1 > 0) || cq.is_some_and(|c| c.1 > 0) {
        let (before, count_before) = cp.unwrap_or((M::None, 0));
        let (after, count_after) = cq.unwrap_or((M::None, 0));
        let side = |e: E, c: Option<(M, u32)>| if c.is_some() { E::Constant } else { e };
        options
            .with_pre(side(pre, cp))
            .with_post(side(post, cq))
            .with_modifier(curves::Modifier::Cycles { before, after, count_before, count_after })
    } else {
        options.with_pre(pre).with_post(post)
    }
}

/// The Penner parameters of a key's `ease FAMILY(…)` (and of `change … ease FAMILY(…)`):
/// `back(overshoot)`, `elastic(amplitude)` or `elastic(amplitude, period)` (period in frames;
/// 0 is Penner's 0.3 of the segment, 0.45 in-out), as Blender's Back and Amplitude/Period
/// key properties; Blender's defaults (1.70158, 0.8, 4.1) where not given. Other families take
/// none. The error says what is wrong.
pub fn ease_params(family: &str, args: &[f64]) -> Result<curves::PennerParams, String> {
    let mut p = curves::PennerParams::DEFAULT;
    let check = |what: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(format!("the {what} of `{family}` must be a finite number ≥ 0, not {v}"))
        }
    };
    match (family, args) {
        (_, []) => {}
        ("back", [s]) => p.back = check("overshoot", *s)?,
        ("elastic", [a]) => p.amplitude = check("amplitude", *a)?,
        ("elastic", [a, t]) => {
            p.amplitude = check("amplitude", *a)?;
            p.period = check("period", *t)?;
        }
        ("back", _) => {
            return Err(format!("`back` takes one parameter (the overshoot), not {}", args.len()));
        }
        ("elastic", _) => {
            return Err(format!(
                "`elastic` takes at most two parameters (amplitude, period), not {}",
                args.len()
            ));
        }
        _ => return Err(format!("`{family}` takes no parameters (only back and elastic do)")),
    }
    Ok(p)
}

/// The extrapolation of a name of [`EXTRAPOLATIONS`] written without a number (cycles repeat
/// forever); `None` for `sloped`, which needs its slope (see [`extrapolation_with`]).
pub fn extrapolation(name: &str) -> Option<curves::Extrapolation> {
    extrapolation_with(name, None).ok()
}

/// Built-in names usable in expressions (besides locals and constants).
const TIME_NAMES: [&str; 6] = ["frame", "time", "fps", "start", "end", "value"];

/// A map keyed by channel id. The ids are small distinct integers, so one multiply (Fx) hashes
/// them well; the maps are only iterated after sorting their keys.
type IdMap<V> = HashMap<ChannelId, V, std::hash::BuildHasherDefault<IdHasher>>;

/// The Fx hash (one rotate, xor and multiply per word) for [`IdMap`].
#[derive(Default, Clone, Copy)]
struct IdHasher(u64);

impl std::hash::Hasher for IdHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
    fn write_u64(&mut self, v: u64) {
        const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(K);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

pub(crate) struct Compiler<'a> {
    pub(crate) sources: &'a Sources,
    pub(crate) loader: &'a dyn AssetLoader,
    pub(crate) registry: &'a NodeRegistry,
    pub(crate) b: SceneBuilder,
    pub(crate) diags: Vec<Diagnostic>,
    lets: HashMap<String, Const>,
    tracks: IdMap<TrackBuilder>,
    keys: IdMap<Vec<KeyEntry>>,
    /// The `extrapolate` clause of each keyed channel that has one: before, after, where.
    extrap: IdMap<(curves::Extrapolation, curves::Extrapolation, Span)>,
    actors: HashMap<String, (ObjectId, u32)>,
    /// Message name → (receiver program, arity).
    handlers: HashMap<(u32, String), u32>,
    node_index: HashMap<String, usize>,
}

fn err(
    code: &'static str,
    msg: impl Into<String>,
    span: Span,
    label: impl Into<String>,
) -> Diagnostic {
    Diagnostic::error(code, msg, span, label)
}

impl<'a> Compiler<'a> {
    pub(crate) fn new(
        sources: &'a Sources,
        loader: &'a dyn AssetLoader,
        registry: &'a NodeRegistry,
    ) -> Self {
        Self {
            sources,
            loader,
            registry,
            b: SceneBuilder::new(),
            diags: Vec::new(),
            lets: HashMap::new(),
            tracks: IdMap::default(),
            keys: IdMap::default(),
            extrap: IdMap::default(),
            actors: HashMap::new(),
            handlers: HashMap::new(),
            node_index: HashMap::new(),
        }
    }

    /// Compiles every item. Setup scripts must already have been expanded.
    pub(crate) fn compile(&mut self, items: &[Item]) {
        // Pass 1: settings, constants, objects and their avars, node names.
        self.b.reserve_objects(items.iter().filter(|it| matches!(it, Item::Object { .. })).count());
        for it in items {
            match it {
                Item::Setting(name, args, span) => self.setting(name, args, *span),
                Item::Let(name, e, _) => match self.const_eval(e) {
                    Ok(v) => {
                        self.lets.insert(name.name.to_string(), v);
                    }
                    Err(d) => self.diags.push(d),
                },
                Item::Object { kind, name, span, .. } => {
                    if let Some(id) = self.b.object(&name.name) {
                        let first = self.b.object_ref(id).map_or(*span, |o| o.span);
                        self.diags.push(
                            err(
                                "E0103",
                                format!("object `{}` is declared twice", name.name),
                                name.span,
                                "declared again here",
                            )
                            .with_label(first, "first declared here"),
                        );
                        continue;
                    }
                    match self.b.add_object(&name.name, name.span) {
                        Some(id) => {
                            if *kind == ObjKind::Camera {
                                self.make_camera(id, name.span);
                            }
                        }
                        None => {
                            self.diags.push(err("E0103", "duplicate object", name.span, "here"))
                        }
                    }
                }
                Item::Node(name, _, _, span) => {
                    if self.node_index.contains_key(name.name.as_str()) {
                        self.diags.push(err(
                            "E0501",
                            format!("node `{}` is declared twice", name.name),
                            *span,
                            "declared again here",
                        ));
                    } else {
                        let k = self.node_index.len();
                        self.node_index.insert(name.name.to_string(), k);
                    }
                }
                _ => {}
            }
        }
        // Avars and object bodies (rest values, parents, cameras); actors get their programs.
        for it in items {
            match it {
                Item::Object { kind, name, parent, body, span } => {
                    self.object_body(*kind, name, parent.as_ref(), body, *span)
                }
                Item::Avar(c, item) => match self.object_id(&c.object) {
                    Ok(id) => self.avar(id, item),
                    Err(d) => self.diags.push(d),
                },
                _ => {}
            }
        }
        // Actor handlers are known before any `send` is compiled.
        for it in items {
            if let Item::Object { kind: ObjKind::Actor, name, body, .. } = it {
                self.declare_actor(name, body);
            }
        }
        // Pass 2: command statements become tracks.
        for it in items {
            if let Item::Set { .. } | Item::Change { .. } | Item::Key { .. } | Item::Repeat { .. } =
                it
            {
                self.statement(it, 0.0, false);
            }
        }
        self.finish_tracks();
        // Pass 3: actors first (their program indices were given out in pass 1), then
        // expressions, scripts and nodes.
        for it in items {
            if let Item::Object { kind: ObjKind::Actor, name, body, span, .. } = it {
                self.actor(name, body, *span);
            }
        }
        for it in items {
            match it {
                Item::Binding(c, e, span) => self.binding(c, e, *span),
                Item::Block(name, body, span) => self.block(name.as_ref(), body, *span),
                Item::Rhai { name, inputs, outputs, code, span } => {
                    self.rhai_block(name.as_ref(), inputs, outputs, *code, *span)
                }
                Item::Setup(_, span) => self.diags.push(err(
                    "E0403",
                    "setup scripts cannot emit further setup scripts",
                    *span,
                    "inside generated text",
                )),
                Item::Node(name, ty, args, span) => self.node(name, ty, args, *span),
                Item::Output(n, label, span) => self.output(n, label.as_ref(), *span),
                _ => {}
            }
        }
    }

    fn make_camera(&mut self, id: ObjectId, span: Span) {
        let fov = self.b.add_avar(id, "fov", 45.0, span);
        let near = self.b.add_avar(id, "near", 0.1, span);
        let far = self.b.add_avar(id, "far", 1000.0, span);
        if let (Some(fov), Some(near), Some(far)) = (fov, near, far)
            && let Some(o) = self.b.object_mut(id)
        {
            o.camera = Some(CameraSpec { fov, near, far, look_at: LookAt::None });
        }
    }

    fn setting(&mut self, name: &Ident, args: &[Expr], span: Span) {
        if name.name == "use" {
            if let Some(Expr { kind: ExprKind::Name(cam), span: cs }) = args.first() {
                match self.b.object(cam) {
                    Some(id) if self.b.object_ref(id).is_some_and(|o| o.camera.is_some()) => {
                        self.b.settings.camera = Some(id)
                    }
                    Some(_) => self.diags.push(err(
                        "E0601",
                        format!("`{cam}` is not a camera"),
                        *cs,
                        "declared with `object`, not `camera`",
                    )),
                    None => self.diags.push(self.unknown_object(cam, *cs)),
                }
            }
            return;
        }
        let mut nums = Vec::new();
        for a in args {
            match self.const_eval(a) {
                Ok(Const::Num(v)) => nums.push(v),
                Ok(Const::Vec(v)) => nums.extend(v),
                Err(d) => {
                    self.diags.push(d);
                    return;
                }
            }
        }
        let bad = |s: &mut Self, what: &str| {
            s.diags.push(err("E0601", format!("`{}` {what}", name.name), span, "here"))
        };
        let s = &mut self.b.settings;
        match (name.name.as_str(), nums.as_slice()) {
            ("fps", [v]) if *v > 0.0 && v.is_finite() => s.fps = *v,
            ("frames", [a, b])
                if a <= b
                    && a.is_finite()
                    && b.is_finite()
                    && a.fract() == 0.0
                    && b.fract() == 0.0 =>
            {
                s.start = *a;
                s.end = *b;
            }
            ("start", [a]) if a.fract() == 0.0 => s.start = *a,
            ("end", [a]) if a.fract() == 0.0 => s.end = *a,
            ("seed", [a]) if *a >= 0.0 && a.fract() == 0.0 => s.seed = *a as u64,
            ("image", [w, h]) if *w >= 1.0 && *h >= 1.0 && *w <= 65536.0 && *h <= 65536.0 => {
                s.image_size = (*w as u32, *h as u32)
            }
            ("background", [r, g, b]) => s.background = [*r, *g, *b, 1.0],
            ("background", [r, g, b, a]) => s.background = [*r, *g, *b, *a],
            ("fps", _) => bad(self, "needs one positive number"),
            ("frames", _) => bad(self, "needs a range of whole frames `A..B` with A ≤ B"),
            ("image", _) => bad(self, "needs a width and a height in pixels"),
            ("background", _) => bad(self, "needs three or four numbers (linear RGB[A] in 0..1)"),
            _ => bad(self, "has a wrong value"),
        }
    }

    // ------------------------------------------------------------------ constants

    fn const_eval(&self, e: &Expr) -> Result<Const, Diagnostic> {
        let num = |c: Const, span: Span| match c {
            Const::Num(v) => Ok(v),
            Const::Vec(_) => Err(err("E0106", "a vector is not a number here", span, "a vector")),
        };
        Ok(match &e.kind {
            ExprKind::Num(v) => Const::Num(*v),
            ExprKind::Name(n) => match self.lets.get(n.as_str()) {
                Some(v) => v.clone(),
                None => match n.as_str() {
                    "fps" => Const::Num(self.b.settings.fps),
                    "start" => Const::Num(self.b.settings.start),
                    "end" => Const::Num(self.b.settings.end),
                    "pi" | "PI" => Const::Num(std::f64::consts::PI),
                    "frame" | "time" => {
                        return Err(err(
                            "E0106",
                            format!("`{n}` changes every frame; it cannot be used in a constant"),
                            e.span,
                            "not constant",
                        )
                        .with_help("drive the channel with an expression instead: `obj.tx = …`"));
                    }
                    _ => {
                        let names: Vec<&str> = self.lets.keys().map(String::as_str).collect();
                        let d = err("E0104", format!("unknown name `{n}`"), e.span, "not defined")
                            .with_closest(n, &names);
                        return Err(d);
                    }
                },
            },
            ExprKind::Chan(c) => {
                return Err(err(
                    "E0106",
                    format!("`{}.{}` is a channel; statements take constant values", c.object.name, c.attr.name),
                    e.span,
                    "reads a channel",
                )
                .with_help("to make a value follow a channel, write an expression: `obj.tx = other.tx + 1`"));
            }
            ExprKind::Str(_) => {
                return Err(err("E0106", "a string is not a number", e.span, "a string"));
            }
            ExprKind::Vector(items) => {
                let mut v = Vec::new();
                for i in items {
                    v.push(num(self.const_eval(i)?, i.span)?);
                }
                Const::Vec(v)
            }
            ExprKind::Neg(a) => match self.const_eval(a)? {
                Const::Num(v) => Const::Num(-v),
                Const::Vec(v) => Const::Vec(v.into_iter().map(|x| -x).collect()),
            },
            ExprKind::Not(a) => {
                Const::Num(if num(self.const_eval(a)?, a.span)? == 0.0 { 1.0 } else { 0.0 })
            }
            ExprKind::Bin(op, a, b) => {
                let (x, y) = (self.const_eval(a)?, self.const_eval(b)?);
                match (x, y) {
                    (Const::Num(x), Const::Num(y)) => Const::Num(op.apply(x, y)),
                    (Const::Vec(x), Const::Num(y)) if matches!(op, BinOp::Mul | BinOp::Div) => {
                        Const::Vec(x.into_iter().map(|v| op.apply(v, y)).collect())
                    }
                    (Const::Num(x), Const::Vec(y)) if matches!(op, BinOp::Mul) => {
                        Const::Vec(y.into_iter().map(|v| x * v).collect())
                    }
                    (Const::Vec(x), Const::Vec(y))
                        if x.len() == y.len() && matches!(op, BinOp::Add | BinOp::Sub) =>
                    {
                        Const::Vec(x.into_iter().zip(y).map(|(a, b)| op.apply(a, b)).collect())
                    }
                    _ => {
                        return Err(err(
                            "E0106",
                            "these operands do not combine",
                            e.span,
                            "vector and number mixed",
                        ));
                    }
                }
            }
            ExprKind::Cond(c, a, b) => {
                if num(self.const_eval(c)?, c.span)? != 0.0 {
                    self.const_eval(a)?
                } else {
                    self.const_eval(b)?
                }
            }
            ExprKind::Call(f, args) => {
                let Some((bi, lo, hi)) = Builtin::lookup(&f.name) else {
                    return Err(self.unknown_function(f));
                };
                if args.len() < lo || args.len() > hi {
                    return Err(arity_error(f, lo, hi, args.len(), e.span));
                }
                let mut v = Vec::new();
                for a in args {
                    v.push(num(self.const_eval(a)?, a.span)?);
                }
                Const::Num(bi.apply(&v, self.b.settings.seed))
            }
            ExprKind::At(..) | ExprKind::Named(..) => {
                return Err(err("E0106", "not a constant", e.span, "here"));
            }
        })
    }

    fn const_num(&self, e: &Expr) -> Result<f64, Diagnostic> {
        match self.const_eval(e)? {
            Const::Num(v) => Ok(v),
            Const::Vec(_) => {
                Err(err("E0106", "expected a number, found a vector", e.span, "a vector"))
            }
        }
    }

    fn unknown_function(&self, f: &Ident) -> Diagnostic {
        let mut names: Vec<&str> = Builtin::ALL.iter().map(|b| b.1).collect();
        names.extend(["prev", "dist"]);
        err("E0105", format!("unknown function `{}`", f.name), f.span, "not a built-in function")
            .with_closest(&f.name, &names)
    }

    // ------------------------------------------------------------------ objects

    fn object_id(&self, name: &Ident) -> Result<ObjectId, Diagnostic> {
        self.b.object(&name.name).ok_or_else(|| self.unknown_object(&name.name, name.span))
    }

    fn unknown_object(&self, name: &str, span: Span) -> Diagnostic {
        let names = self.object_names();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut d =
            err("E0101", format!("unknown object `{name}`"), span, "no object of this name");
        d = match closest(name, &refs) {
            Some(c) => d.with_help(format!("did you mean `{c}`?")),
            None => d.with_help(format!("declare it first: `object {name}`")),
        };
        d
    }

    fn object_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        let mut i = 0;
        while let Some(o) = self.b.object_ref(ObjectId::from_index(i)) {
            v.push(o.name.clone());
            i += 1;
        }
        v
    }

    fn channel(&self, object: ObjectId, attr: &Ident) -> Result<ChannelId, Diagnostic> {
        if let Some(c) = self.b.channel(object, &attr.name) {
            return Ok(c);
        }
        let o = self.b.object_ref(object);
        let oname = o.map_or("?", |o| o.name.as_str());
        let mut names: Vec<String> =
            scene::TRANSFORM_CHANNELS.iter().map(|c| c.0.to_string()).collect();
        names.extend(scene::CHANNEL_ALIASES.iter().map(|a| a.0.to_string()));
        if let Some(o) = o {
            names.extend(o.avars.iter().map(|a| a.0.clone()));
        }
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut d = err(
            "E0102",
            format!("object `{oname}` has no channel `{}`", attr.name),
            attr.span,
            "unknown channel",
        );
        d = match closest(&attr.name, &refs) {
            Some(c) => d.with_help(format!("did you mean `{c}`?")),
            None => d.with_help(format!(
                "the channels are tx ty tz rx ry rz sx sy sz (or translateX …), plus avars declared with `avar {oname}.{} = 0`",
                attr.name
            )),
        };
        Err(d)
    }

    fn chan(&self, c: &ChanRef) -> Result<ChannelId, Diagnostic> {
        let id = self.object_id(&c.object)?;
        self.channel(id, &c.attr)
    }

    fn object_body(
        &mut self,
        kind: ObjKind,
        name: &Ident,
        parent: Option<&Ident>,
        body: &[ObjItem],
        span: Span,
    ) {
        let Some(id) = self.b.object(&name.name) else { return };
        if self.b.object_ref(id).is_some_and(|o| o.span != name.span) {
            return; // a duplicate, already reported
        }
        if let Some(p) = parent {
            match self.object_id(p) {
                Ok(pid) if pid == id => self.diags.push(err(
                    "E0311",
                    format!("`{}` cannot be its own parent", name.name),
                    p.span,
                    "here",
                )),
                Ok(pid) => {
                    if let Some(o) = self.b.object_mut(id) {
                        o.parent = Some(pid);
                    }
                }
                Err(d) => self.diags.push(d),
            }
        }
        for it in body {
            match it {
                ObjItem::Avar { .. } => self.avar(id, it),
                ObjItem::Rest(attr, e, _) => match (self.channel(id, attr), self.const_num(e)) {
                    (Ok(c), Ok(v)) => self.b.set_rest(c, v),
                    (Err(d), _) | (_, Err(d)) => self.diags.push(d),
                },
                ObjItem::RotateOrder(o) => match RotateOrder::parse(&o.name) {
                    Some(r) => {
                        if let Some(ob) = self.b.object_mut(id) {
                            ob.rotate_order = r;
                        }
                    }
                    None => self.diags.push(err(
                        "E0106",
                        format!("`{}` is not a rotation order", o.name),
                        o.span,
                        "expected xyz, xzy, yxz, yzx, zxy or zyx",
                    )),
                },
                ObjItem::Geometry(n) => match self.node_index.get(n.name.as_str()) {
                    Some(&k) => {
                        if let Some(ob) = self.b.object_mut(id) {
                            ob.geometry = Some(k);
                        }
                    }
                    None => self.diags.push(err(
                        "E0501",
                        format!("unknown node `{}`", n.name),
                        n.span,
                        "declare it with `node NAME = type(…)`",
                    )),
                },
                ObjItem::CameraParam(p, e) => {
                    if kind != ObjKind::Camera {
                        self.diags.push(err(
                            "E0106",
                            format!(
                                "`{}` is a camera parameter; `{}` is not a camera",
                                p.name, name.name
                            ),
                            p.span,
                            "here",
                        ));
                        continue;
                    }
                    match (self.channel(id, p), self.const_num(e)) {
                        (Ok(c), Ok(v)) => self.b.set_rest(c, v),
                        (Err(d), _) | (_, Err(d)) => self.diags.push(d),
                    }
                }
                ObjItem::LookAt(vals, sp) => {
                    if kind != ObjKind::Camera {
                        self.diags.push(err(
                            "E0106",
                            format!("`look at` needs a camera; `{}` is not one", name.name),
                            *sp,
                            "here",
                        ));
                        continue;
                    }
                    let look = if let [Expr { kind: ExprKind::Name(n), span: ns }] = vals.as_slice()
                    {
                        match self.b.object(n) {
                            Some(t) => Some(LookAt::Object(t)),
                            None => {
                                self.diags.push(self.unknown_object(n, *ns));
                                None
                            }
                        }
                    } else {
                        let mut nums = Vec::new();
                        for v in vals {
                            match self.const_eval(v) {
                                Ok(Const::Num(x)) => nums.push(x),
                                Ok(Const::Vec(x)) => nums.extend(x),
                                Err(d) => self.diags.push(d),
                            }
                        }
                        if nums.len() == 3 {
                            let l: Vec<Option<ChannelId>> = ["lx", "ly", "lz"]
                                .iter()
                                .zip(&nums)
                                .map(|(n, v)| self.b.add_avar(id, n, *v, *sp))
                                .collect();
                            match (l[0], l[1], l[2]) {
                                (Some(a), Some(b), Some(c)) => Some(LookAt::Point([a, b, c])),
                                _ => None,
                            }
                        } else {
                            self.diags.push(err(
                                "E0106",
                                "`look at` needs an object name or three numbers",
                                *sp,
                                "here",
                            ));
                            None
                        }
                    };
                    if let (Some(l), Some(ob)) = (look, self.b.object_mut(id))
                        && let Some(c) = &mut ob.camera
                    {
                        c.look_at = l;
                    }
                }
                ObjItem::Active(..) | ObjItem::On(..) | ObjItem::Every(..) | ObjItem::Stmt(..) => {
                    if kind != ObjKind::Actor {
                        let sp = match it {
                            ObjItem::On(_, _, _, s) | ObjItem::Every(_, s) => *s,
                            _ => span,
                        };
                        self.diags.push(err(
                            "E0701",
                            format!("`{}` is not an actor; only actors have handlers, state and behaviour", name.name),
                            sp,
                            "here",
                        )
                        .with_help(format!("declare it with `actor {}`", name.name)));
                    }
                }
            }
        }
    }

    fn avar(&mut self, id: ObjectId, item: &ObjItem) {
        let ObjItem::Avar { name, value, data, span } = item else { return };
        let rest = match value {
            // Not a constant: an expression, bound below.
            Some(e) => self.const_num(e).ok(),
            None => Some(0.0),
        };
        let Some(ch) = self.b.add_avar(id, &name.name, rest.unwrap_or(0.0), name.span) else {
            let oname = self.b.object_ref(id).map_or("?".into(), |o| o.name.clone());
            self.diags.push(err(
                "E0103",
                format!("`{oname}` already has a channel `{}`", name.name),
                name.span,
                "declared again here",
            ));
            return;
        };
        if let (Some(e), None) = (value, rest) {
            let oname = self.b.object_ref(id).map_or(String::new(), |o| o.name.clone());
            let c = ChanRef {
                object: Ident { name: oname.into(), span: name.span },
                attr: name.clone(),
            };
            self.binding(&c, e, *span);
        }
        if let Some((file, col, tcol)) = data {
            let path = match &file.kind {
                ExprKind::Str(s) => s.clone(),
                _ => {
                    self.diags.push(err(
                        "E0106",
                        "expected a file name in quotes",
                        file.span,
                        "here",
                    ));
                    return;
                }
            };
            let col = match self.const_num(col) {
                Ok(c) if c >= 1.0 && c.fract() == 0.0 => c as usize,
                Ok(_) => {
                    self.diags.push(err(
                        "E0503",
                        "column numbers start at 1",
                        col.span,
                        "not a column",
                    ));
                    return;
                }
                Err(d) => {
                    self.diags.push(d);
                    return;
                }
            };
            let tcol = match tcol.as_ref().map(|t| self.const_num(t)) {
                None => 1,
                Some(Ok(c)) if c >= 1.0 && c.fract() == 0.0 => c as usize,
                Some(Ok(_)) => {
                    self.diags.push(err("E0503", "column numbers start at 1", file.span, "here"));
                    return;
                }
                Some(Err(d)) => {
                    self.diags.push(d);
                    return;
                }
            };
            let text = match self.loader.load_text(&path) {
                Ok(t) => t,
                Err(e) => {
                    self.diags.push(err("E0502", e.to_string(), file.span, "cannot be loaded"));
                    return;
                }
            };
            match parse_csv(&text, tcol, col) {
                Ok(points) => match scene::Samples::new(&points) {
                    Ok(s) => self
                        .tracks
                        .entry(ch)
                        .or_default()
                        .absolute(Absolute::Keys(Arc::new(s)), *span),
                    Err(e) => self.diags.push(err(
                        "E0503",
                        format!("`{path}`: {e}"),
                        *span,
                        "bad samples",
                    )),
                },
                Err(msg) => {
                    self.diags.push(err("E0503", format!("`{path}`: {msg}"), file.span, "bad data"))
                }
            }
        }
    }

    // ------------------------------------------------------------------ statements

    fn target_channels(&self, t: &Target) -> Result<Vec<ChannelId>, Diagnostic> {
        let id = self.object_id(&t.object)?;
        let o = self
            .b
            .object_ref(id)
            .ok_or_else(|| err("E0101", "unknown object", t.object.span, "here"))?;
        Ok(match &t.what {
            What::Position => o.transform[0..3].to_vec(),
            What::Scale => o.transform[6..9].to_vec(),
            What::Rotation(axes) if axes.is_empty() => o.transform[3..6].to_vec(),
            What::Rotation(axes) => axes.iter().map(|&a| o.transform[3 + a]).collect(),
            What::Channel(attr) => vec![self.channel(id, attr)?],
        })
    }

    fn values(&self, values: &[Expr], n: usize, span: Span) -> Result<Vec<f64>, Diagnostic> {
        let mut v = Vec::new();
        for e in values {
            match self.const_eval(e)? {
                Const::Num(x) => v.push(x),
                Const::Vec(x) => v.extend(x),
            }
        }
        if v.len() == n {
            Ok(v)
        } else if v.len() == 1 {
            Ok(vec![v[0]; n])
        } else {
            Err(err(
                "E0106",
                format!("expected {n} value{}, found {}", if n == 1 { "" } else { "s" }, v.len()),
                span,
                "wrong number of values",
            ))
        }
    }

    fn statement(&mut self, it: &Item, shift: f64, in_repeat: bool) {
        if let Err(d) = self.statement_inner(it, shift, in_repeat) {
            self.diags.push(d);
        }
    }

    fn statement_inner(
        &mut self,
        it: &Item,
        shift: f64,
        in_repeat: bool,
    ) -> Result<(), Diagnostic> {
        match it {
            Item::Set { target, relative, values, at, span } => {
                let chans = self.target_channels(target)?;
                let vals = self.values(values, chans.len(), *span)?;
                let f = self.const_num(at)? + shift;
                for (c, v) in chans.into_iter().zip(vals) {
                    let tb = self.tracks.entry(c).or_default();
                    if *relative {
                        tb.relative(
                            Relative { from: f, to: f, delta: v, ease: Ease::Linear },
                            *span,
                        );
                    } else {
                        tb.absolute(Absolute::Set { frame: f, value: v }, *span);
                    }
                }
            }
            Item::Change { target, relative, values, frames, ease, span } => {
                let chans = self.target_channels(target)?;
                let vals = self.values(values, chans.len(), *span)?;
                let (a, b) = match frames {
                    FrameSpan::Range(a, b) => {
                        (self.const_num(a)? + shift, self.const_num(b)? + shift)
                    }
                    FrameSpan::Over(n) => {
                        if !in_repeat {
                            return Err(err("E0202", "`over N` needs the anchor of a `repeat`", *span, "no anchor here")
                                .with_help("write `from frame A to frame B`, or put the statement inside `repeat … from A { … }`"));
                        }
                        (shift, shift + self.const_num(n)?)
                    }
                };
                let ease = match ease {
                    Some(e) => self.ease(e)?,
                    None => Ease::Linear,
                };
                for (c, v) in chans.into_iter().zip(vals) {
                    let tb = self.tracks.entry(c).or_default();
                    if *relative {
                        tb.relative(Relative { from: a, to: b, delta: v, ease }, *span);
                    } else {
                        tb.absolute(Absolute::Change { from: a, to: b, target: v, ease }, *span);
                    }
                }
            }
            Item::Key { target, keys, handles, eases, interp, extrapolate, span } => {
                let chans = self.target_channels(target)?;
                let ip = match interp {
                    None => curves::Interpolation::Linear,
                    Some(i) => interpolation(i)?,
                };
                if let Some(x) = extrapolate {
                    let (pre, post) = self.key_extrapolation(x)?;
                    for c in &chans {
                        match self.extrap.get(c) {
                            Some(&(p0, q0, first)) if (p0, q0) != (pre, post) => {
                                let name = self
                                    .b
                                    .channel_ref(*c)
                                    .map_or(String::new(), |c| c.name.clone());
                                return Err(err(
                                    "E0201",
                                    format!("two different extrapolations of `{name}`"),
                                    x.span,
                                    "this one",
                                )
                                .with_label(first, "conflicts with this one")
                                .with_help("the key lists of one channel form one curve: give its extrapolation once"));
                            }
                            Some(_) => {}
                            None => {
                                self.extrap.insert(*c, (pre, post, x.span));
                            }
                        }
                    }
                }
                for (i, (vals, f)) in keys.iter().enumerate() {
                    let vs = self.values(vals, chans.len(), *span)?;
                    let f = self.const_num(f)? + shift;
                    let shapes = match handles.get(i) {
                        Some(Some(h)) => self.key_shapes(h, target, chans.len())?,
                        _ => vec![KeyShape::DEFAULT; chans.len()],
                    };
                    let seg = match eases.get(i) {
                        Some(Some(e)) => self.key_ease(e)?,
                        _ => (ip, curves::EaseMode::Auto, curves::PennerParams::DEFAULT),
                    };
                    for ((c, v), shape) in chans.iter().zip(vs).zip(shapes) {
                        self.keys.entry(*c).or_default().push((f, v, seg, *span, shape));
                    }
                }
            }
            Item::Repeat { count, every, from, body, span } => {
                let n = self.const_num(count)?;
                let k = self.const_num(every)?;
                if !(n >= 0.0 && n.fract() == 0.0 && n <= 100_000.0) {
                    return Err(err(
                        "E0106",
                        "`repeat` needs a whole number of copies (at most 100000)",
                        count.span,
                        "here",
                    ));
                }
                if !k.is_finite() {
                    return Err(err(
                        "E0106",
                        "`every` needs a number of frames",
                        every.span,
                        "here",
                    ));
                }
                let base = match from {
                    Some(f) => self.const_num(f)?,
                    None => 0.0,
                };
                let _ = span;
                for i in 0..n as usize {
                    for b in body {
                        match b {
                            Item::Set { .. }
                            | Item::Change { .. }
                            | Item::Key { .. }
                            | Item::Repeat { .. } => {
                                self.statement(b, shift + base + k * i as f64, true)
                            }
                            other => {
                                if i == 0 {
                                    self.diags.push(err(
                                        "E0106",
                                        "only `set`, `change`, `key` and `repeat` can be repeated",
                                        item_span(other),
                                        "here",
                                    ));
                                }
                            }
                        }
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The handles of each of the `n` channels of a key from its `handles` clause: the shared
    /// part (auto-clamped when there is none), replaced for a channel by the part that names
    /// its axis.
    fn key_shapes(
        &self,
        h: &KeyHandles,
        target: &Target,
        n: usize,
    ) -> Result<Vec<KeyShape>, Diagnostic> {
        let shared = if h.has_shared() {
            self.key_shape(&h.types, h.offsets.as_deref(), h.span)?
        } else {
            KeyShape::DEFAULT
        };
        let mut out = vec![shared; n];
        let axes = target.what.axis_names();
        let mut seen: Vec<(usize, Span)> = Vec::new();
        for g in &h.channels {
            let Some(i) = axes.iter().position(|a| *a == g.axis.name.as_str()).filter(|&i| i < n)
            else {
                let what = self.sources.slice(target.span);
                let d = if axes.is_empty() {
                    err(
                        "E0106",
                        format!("`{what}` is one channel: its handles need no axis"),
                        g.axis.span,
                        "no channel to name",
                    )
                    .with_help("write the handles without the axis, e.g. `handles aligned (-2, 1) (2, -1)`")
                } else {
                    err(
                        "E0106",
                        format!("`{what}` has no channel `{}`", g.axis.name),
                        g.axis.span,
                        "not an axis of this key",
                    )
                    .with_help(format!("its channels: {}", axes.join(", ")))
                    .with_closest(&g.axis.name, &axes)
                };
                return Err(d);
            };
            if let Some((_, first)) = seen.iter().find(|(j, _)| *j == i) {
                return Err(err(
                    "E0106",
                    format!("two handle parts for channel `{}`", g.axis.name),
                    g.span,
                    "this one",
                )
                .with_label(*first, "and this one")
                .with_help("give each channel its handles once"));
            }
            seen.push((i, g.span));
            out[i] = self.key_shape(&g.types, g.offsets.as_deref(), g.span)?;
        }
        Ok(out)
    }

    /// The handles of one part of a `handles` clause, checked: known types, offsets where a
    /// type needs them, finite offsets on the right side of the key.
    fn key_shape(
        &self,
        type_names: &[Ident],
        offsets: Option<&[HandleOffset; 2]>,
        span: Span,
    ) -> Result<KeyShape, Diagnostic> {
        let mut types = Vec::with_capacity(2);
        for t in type_names {
            match handle_type(&t.name) {
                Some(ht) => types.push(ht),
                None => {
                    let d = err(
                        "E0106",
                        format!("unknown handle type `{}`", t.name),
                        t.span,
                        "not a handle type",
                    )
                    .with_help(format!("handle types: {}", HANDLE_TYPES.join(", ")))
                    .with_closest(&t.name, &HANDLE_TYPES);
                    return Err(d);
                }
            }
        }
        let (left, right) = match types.as_slice() {
            [] => (curves::HandleType::Free, curves::HandleType::Free),
            [t] => (*t, *t),
            [l, r, ..] => (*l, *r),
        };
        let offsets = match offsets {
            Some(o) => {
                let mut out = [geom::DVec2::ZERO; 2];
                for (side, (off, slot)) in o.iter().zip(&mut out).enumerate() {
                    let p = geom::DVec2::new(self.const_num(&off.dt)?, self.const_num(&off.dv)?);
                    if !p.is_finite() {
                        return Err(err(
                            "E0106",
                            "a handle offset must be finite",
                            off.span,
                            "here",
                        ));
                    }
                    if (side == 0 && p.x > 0.0) || (side == 1 && p.x < 0.0) {
                        let (which, sign) =
                            if side == 0 { ("left", "≤ 0") } else { ("right", "≥ 0") };
                        return Err(err(
                            "E0106",
                            format!("the {which} handle must have a frame offset {sign}, not {}", p.x),
                            off.dt.span,
                            "this frame offset",
                        )
                        .with_help("offsets are `(dframes, dvalue)` from the key: the left handle points back in time, the right one forward"));
                    }
                    *slot = p;
                }
                Some(out)
            }
            None => {
                for t in [left, right] {
                    if matches!(t, curves::HandleType::Free | curves::HandleType::Aligned) {
                        let name = t.name().to_ascii_lowercase();
                        return Err(err(
                            "E0106",
                            format!("`{name}` handles need their offsets"),
                            span,
                            "no offsets given",
                        )
                        .with_help(format!("write `handles {name} (-2, 0) (2, 0)`: left, then right, as (dframes, dvalue) from the key")));
                    }
                }
                None
            }
        };
        Ok(KeyShape { left, right, offsets })
    }

    fn ease(&self, e: &EaseSpec) -> Result<Ease, Diagnostic> {
        use curves::{EaseMode, PennerFamily, PennerParams};
        let nums: Result<Vec<f64>, Diagnostic> = e.args.iter().map(|a| self.const_num(a)).collect();
        let nums = nums?;
        let mode = match e.mode.as_ref().map(|m| m.name.as_str()) {
            Some("in") => EaseMode::In,
            Some("out") => EaseMode::Out,
            Some("inout") => EaseMode::InOut,
            _ => EaseMode::InOut,
        };
        let penner =
            |f: PennerFamily| Ok(Ease::Curve(curves::Ease::Penner(f, mode, PennerParams::DEFAULT)));
        let with_params = |f: PennerFamily| match ease_params(&e.name.name, &nums) {
            Ok(p) => Ok(Ease::Curve(curves::Ease::Penner(f, mode, p))),
            Err(m) => Err(err("E0106", m, e.name.span, "here")),
        };
        match (e.name.name.as_str(), nums.as_slice()) {
            ("linear", []) => Ok(Ease::Linear),
            ("sine", []) if e.mode.is_none() => Ok(Ease::Sine),
            ("smooth" | "smoothstep", []) => Ok(Ease::Smooth),
            ("smootherstep", []) => Ok(Ease::Curve(curves::Ease::Smootherstep)),
            ("in", []) => Ok(Ease::In),
            ("out", []) => Ok(Ease::Out),
            ("inout", []) => Ok(Ease::InOut),
            ("bezier", [a, b, c, d]) => Ok(Ease::Bezier(*a, *b, *c, *d)),
            ("spring", []) => Ok(Ease::Spring { damping: 10.0, stiffness: 100.0 }),
            ("spring", [d, k]) if *d >= 0.0 && *k > 0.0 => {
                Ok(Ease::Spring { damping: *d, stiffness: *k })
            }
            ("sine", []) => penner(PennerFamily::Sine),
            ("quad", []) => penner(PennerFamily::Quad),
            ("cubic", []) => penner(PennerFamily::Cubic),
            ("quart", []) => penner(PennerFamily::Quart),
            ("quint", []) => penner(PennerFamily::Quint),
            ("expo", []) => penner(PennerFamily::Expo),
            ("circ", []) => penner(PennerFamily::Circ),
            ("back", []) => penner(PennerFamily::Back),
            ("back", [_, ..]) => with_params(PennerFamily::Back),
            ("elastic", [_, ..]) => with_params(PennerFamily::Elastic),
            ("bounce", []) => penner(PennerFamily::Bounce),
            ("elastic", []) => penner(PennerFamily::Elastic),
            (n, _) => {
                const NAMES: [&str; 18] = [
                    "linear",
                    "sine",
                    "smooth",
                    "smootherstep",
                    "in",
                    "out",
                    "inout",
                    "bezier",
                    "spring",
                    "quad",
                    "cubic",
                    "quart",
                    "quint",
                    "expo",
                    "circ",
                    "back",
                    "bounce",
                    "elastic",
                ];
                let d = err("E0106", format!("unknown easing `{n}` or wrong arguments"), e.name.span, "here").with_help(
                    "easings: linear, sine, smooth, in, out, inout, bezier(x1, y1, x2, y2), spring(damping, stiffness), or a Penner family (quad … elastic) with in/out/inout",
                )
                .with_closest(n, &NAMES);
                Err(d)
            }
        }
    }

    /// The interpolation, mode and parameters of a key's `ease` clause.
    fn key_ease(&self, e: &KeyEase) -> Result<Segment, Diagnostic> {
        let Some(family) = ease_family(&e.family.name) else {
            let d = err(
                "E0106",
                format!("unknown easing `{}` for a key", e.family.name),
                e.family.span,
                "not a Penner family",
            )
            .with_help(format!(
                "a key's easing is a Penner family with an optional mode: {} (then in, out or inout)",
                EASE_FAMILIES.join(", ")
            ))
            .with_closest(&e.family.name, &EASE_FAMILIES);
            return Err(d);
        };
        let args: Vec<f64> = e.args.iter().map(|a| self.const_num(a)).collect::<Result<_, _>>()?;
        let params = ease_params(&e.family.name, &args).map_err(|m| {
            err("E0106", m, e.args_span.unwrap_or(e.family.span), "these parameters").with_help(
                "parameters: `back(overshoot)`, `elastic(amplitude)` or `elastic(amplitude, period)`",
            )
        })?;
        // The parser only takes the mode words `ease_mode` knows.
        let mode = ease_mode(e.mode.as_ref().map(|m| m.name.as_str())).unwrap_or_default();
        Ok((curves::Interpolation::Ease(family), mode, params))
    }

    /// The before and after extrapolations of an `extrapolate` clause (constant where not
    /// given).
    fn key_extrapolation(
        &self,
        x: &KeyExtrapolate,
    ) -> Result<(curves::Extrapolation, curves::Extrapolation), Diagnostic> {
        let one = |i: &Option<Ident>,
                   a: &Option<Expr>|
         -> Result<Option<curves::Extrapolation>, Diagnostic> {
            let Some(i) = i else { return Ok(None) };
            if !EXTRAPOLATIONS.contains(&i.name.as_str()) {
                let d = err(
                    "E0106",
                    format!("unknown extrapolation `{}`", i.name),
                    i.span,
                    "not an extrapolation",
                )
                .with_help(format!("extrapolations: {}", EXTRAPOLATIONS.join(", ")))
                .with_closest(&i.name, &EXTRAPOLATIONS);
                return Err(d);
            }
            let n = match a {
                Some(a) => Some(self.const_num(a)?),
                None => None,
            };
            extrapolation_with(&i.name, n).map(Some).map_err(|m| {
                err("E0106", m, a.as_ref().map_or(i.span, |a| a.span), "here").with_help(
                    "write e.g. `extrapolate cycle 3`, `extrapolate post sloped 0.5` or `extrapolate pre constant post oscillate 2`",
                )
            })
        };
        let both = one(&x.both, &x.both_arg)?;
        let pre = one(&x.pre, &x.pre_arg)?.or(both).unwrap_or_default();
        let post = one(&x.post, &x.post_arg)?.or(both).unwrap_or_default();
        Ok((pre, post))
    }

    fn finish_tracks(&mut self) {
        // Key lists become one curve per channel.
        let mut keyed: Vec<(ChannelId, Vec<KeyEntry>)> = self.keys.drain().collect();
        keyed.sort_unstable_by_key(|k| k.0);
        for (c, mut ks) in keyed {
            ks.sort_by(|a, b| a.0.total_cmp(&b.0));
            if let Some(w) = ks.windows(2).find(|w| w[0].0 == w[1].0) {
                let name = self.b.channel_ref(c).map_or(String::new(), |c| c.name.clone());
                self.diags.push(
                    err(
                        "E0201",
                        format!("two keys of `{name}` at frame {}", w[0].0),
                        w[1].3,
                        "second key",
                    )
                    .with_label(w[0].3, "first key"),
                );
                continue;
            }
            let span = ks[0].3.to(ks[ks.len() - 1].3);
            let keys: Vec<curves::Key> = ks.iter().map(|k| k.4.key(k.0, k.1, k.2)).collect();
            let options = match self.extrap.get(&c) {
                Some(&(pre, post, _)) => channel_options(pre, post),
                None => curves::ChannelOptions::DEFAULT,
            };
            match curves::Channel::new(keys, options) {
                Ok(ch) => {
                    self.tracks.entry(c).or_default().absolute(Absolute::Keys(Arc::new(ch)), span)
                }
                Err(e) => self.diags.push(err("E0201", format!("bad key list: {e}"), span, "here")),
            }
        }
        // Sorting the channel ids rather than the (large) track builders: the ids are distinct
        // (map keys), so the unstable sort is deterministic.
        let mut ids: Vec<ChannelId> = self.tracks.keys().copied().collect();
        ids.sort_unstable();
        for c in ids {
            let Some(tb) = self.tracks.remove(&c) else { continue };
            let Some(ch) = self.b.channel_ref(c) else { continue };
            let rest = ch.rest;
            let result = tb.build(rest);
            let name = match &result {
                Ok(_) => String::new(),
                Err(_) => self.b.channel_ref(c).map_or(String::new(), |c| c.name.clone()),
            };
            match result {
                Ok(t) => self.b.set_track(c, t),
                Err(TrackError::Conflict { first, second, from, to }) => {
                    let over = if from == to {
                        format!("at frame {from}")
                    } else {
                        format!("over frames {from}–{to}")
                    };
                    self.diags.push(
                        err("E0201", format!("conflicting absolute changes to `{name}` {over}"), second, "this statement")
                            .with_label(first, "conflicts with this one")
                            .with_help("make one of them relative (`by`) or move the spans so that they only touch"),
                    );
                }
                Err(TrackError::BadSpan { span, from, to }) => {
                    self.diags.push(err(
                        "E0202",
                        format!("the frame span {from}–{to} of `{name}` is empty or not finite"),
                        span,
                        "here",
                    ));
                }
            }
        }
    }

    // ------------------------------------------------------------------ expressions

    fn binding(&mut self, c: &ChanRef, e: &Expr, span: Span) {
        let ch = match self.chan(c) {
            Ok(ch) => ch,
            Err(d) => {
                self.diags.push(d);
                return;
            }
        };
        let name = self.b.channel_ref(ch).map_or(String::new(), |c| c.name.clone());
        let mut l = Lower::new(self, ProgramKind::Expression, None);
        l.add_outputs(vec![(ch, span)]);
        let body = if c.object.name == "self" {
            // `self` outside an actor: the general statement path reports it.
            let stmt = Stmt::Assign(LValue::Chan(c.clone()), None, e.clone(), span);
            l.stmts(std::slice::from_ref(&stmt))
        } else {
            // What `Lower::stmt` does for `c = e` outside an actor, without building the
            // statement (no clone of the expression): `ch` is already an output.
            let saved_target = l.target.replace(ch);
            let rhs = l.expr(e);
            l.target = saved_target;
            l.assigned.insert(ch);
            vec![IrStmt::Chan(ch, rhs)]
        };
        l.finish(name, span, body, Vec::new());
    }

    fn block(&mut self, name: Option<&Ident>, body: &[Stmt], span: Span) {
        let pname = name.map_or_else(
            || format!("expression at line {}", self.sources.line_col(span).0),
            |n| n.name.to_string(),
        );
        let mut l = Lower::new(self, ProgramKind::Expression, None);
        let mut outs = Vec::new();
        collect_outputs(l.c, body, None, &mut outs);
        l.add_outputs(outs);
        let stmts = l.stmts(body);
        l.finish(pname, span, stmts, Vec::new());
    }

    fn declare_actor(&mut self, name: &Ident, body: &[ObjItem]) {
        let Some(id) = self.b.object(&name.name) else { return };
        if self.actors.contains_key(name.name.as_str()) {
            return;
        }
        // Actors are the first programs, in declaration order.
        let index = self.actors.len() as u32;
        self.actors.insert(name.name.to_string(), (id, index));
        for it in body {
            if let ObjItem::On(msg, params, _, _) = it {
                self.handlers
                    .insert((u32::MAX, format!("{}:{}", name.name, msg.name)), params.len() as u32);
            }
        }
    }

    fn actor(&mut self, name: &Ident, body: &[ObjItem], span: Span) {
        let Some(&(id, index)) = self.actors.get(name.name.as_str()) else { return };
        if index as usize != self.b.program_count() {
            self.diags.push(err(
                "E0999",
                "internal error, please report: actor numbering",
                span,
                "here",
            ));
            return;
        }
        let mut l = Lower::new(self, ProgramKind::Actor(id), Some(id));
        // Outputs: every own channel assigned anywhere in the actor.
        let mut outs = Vec::new();
        for it in body {
            match it {
                ObjItem::On(_, _, b, _) | ObjItem::Every(b, _) => {
                    collect_outputs(l.c, b, Some(id), &mut outs)
                }
                ObjItem::Stmt(Stmt::Init(b, _)) => collect_outputs(l.c, b, Some(id), &mut outs),
                _ => {}
            }
        }
        l.add_outputs(outs);
        let mut every = Vec::new();
        let mut handlers = Vec::new();
        let mut active = None;
        let mut init_stmts: Option<Vec<IrStmt>> = None;
        for it in body {
            match it {
                ObjItem::Stmt(Stmt::State(n, e)) => l.state(n, e),
                ObjItem::Stmt(Stmt::Init(b, sp)) => {
                    if init_stmts.is_some() {
                        l.c.diags.push(err(
                            "E0106",
                            "an actor has at most one `init` block",
                            *sp,
                            "second `init`",
                        ));
                    }
                    init_stmts = Some(l.stmts(b));
                }
                ObjItem::Stmt(s) => {
                    let sp = stmt_span(s);
                    l.c.diags.push(
                        err(
                            "E0701",
                            "statements of an actor go inside `every frame { }` or `on msg { }`",
                            sp,
                            "outside a handler",
                        )
                        .with_help("declare variables with `state name = value`"),
                    );
                }
                ObjItem::Active(a, b) => match (l.c.const_num(a), l.c.const_num(b)) {
                    (Ok(a), Ok(b)) => active = Some((a, b)),
                    (Err(d), _) | (_, Err(d)) => l.c.diags.push(d),
                },
                ObjItem::Every(b, _) => every.extend(l.stmts(b)),
                ObjItem::On(msg, params, b, _) => {
                    let m = l.c.b.message(&msg.name);
                    let first = l.slots.len() as u32;
                    l.scopes.push(HashMap::new());
                    for p in params {
                        let s = l.slot(0.0);
                        if let Some(sc) = l.scopes.last_mut() {
                            sc.insert(p.name.to_string(), s);
                        }
                    }
                    let stmts = l.stmts(b);
                    l.scopes.pop();
                    handlers.push(scene::Handler {
                        msg: m,
                        first_arg: first,
                        arity: params.len() as u32,
                        body: stmts,
                    });
                }
                _ => {}
            }
        }
        l.init = init_stmts;
        l.active = active;
        l.sticky = true;
        l.finish(name.name.to_string(), span, every, handlers);
    }

    fn rhai_block(
        &mut self,
        name: Option<&Ident>,
        inputs: &[ChanRef],
        outputs: &[ChanRef],
        code: Span,
        span: Span,
    ) {
        let pname = name.map_or_else(
            || format!("rhai block at line {}", self.sources.line_col(span).0),
            |n| n.name.to_string(),
        );
        let mut ins = Vec::new();
        let mut outs = Vec::new();
        for c in inputs {
            match self.chan(c) {
                Ok(id) => ins.push((id, c.clone())),
                Err(d) => self.diags.push(d),
            }
        }
        for c in outputs {
            match self.chan(c) {
                Ok(id) => outs.push((id, c.clone())),
                Err(d) => self.diags.push(d),
            }
        }
        if outs.is_empty() {
            self.diags.push(err(
                "E0401",
                "a Rhai block needs declared outputs: `rhai (in: a.tx; out: b.ty)`",
                span,
                "no outputs",
            ));
            return;
        }
        match crate::rhai_tier::compile_block(self.sources, code, &pname, &ins, &outs) {
            Ok(ext) => {
                let mut p = Program::new(&pname, ProgramKind::External, span);
                p.outputs = outs.iter().map(|(id, c)| (*id, c.span())).collect();
                p.reads = ins
                    .iter()
                    .map(|(id, c)| Read { channel: *id, span: c.span(), target: None })
                    .collect();
                p.external = Some(ext);
                self.b.add_program(p);
            }
            Err(d) => self.diags.push(d),
        }
    }

    fn node(&mut self, name: &Ident, ty: &Ident, args: &[Expr], span: Span) {
        let statics: Vec<StaticArg> = args
            .iter()
            .filter_map(|a| {
                if let ExprKind::Str(s) = &a.kind { Some(StaticArg::Str(s.clone())) } else { None }
            })
            .collect();
        let node = match self.registry.create(&ty.name, &statics, self.loader) {
            None => {
                let names: Vec<&str> = self.registry.types().map(|t| t.0).collect();
                let mut d = err(
                    "E0501",
                    format!("unknown node type `{}`", ty.name),
                    ty.span,
                    "not a node type",
                );
                d = match closest(&ty.name, &names) {
                    Some(c) => d.with_help(format!("did you mean `{c}`?")),
                    None => d.with_help(format!("node types: {}", names.join(", "))),
                };
                self.diags.push(d);
                return;
            }
            Some(Err(msg)) => {
                self.diags.push(err(
                    "E0502",
                    format!("node `{}`: {msg}", name.name),
                    span,
                    "cannot be created",
                ));
                return;
            }
            Some(Ok(n)) => n,
        };
        let ports = node.inputs();
        let mut inputs: Vec<Option<(Input, Span)>> = vec![None; ports.len()];
        let mut positional = 0usize;
        for a in args {
            if matches!(a.kind, ExprKind::Str(_)) {
                continue;
            }
            let (k, e) = match &a.kind {
                ExprKind::Named(n, e) => match ports.iter().position(|p| n.name == p.name) {
                    Some(k) => (k, &**e),
                    None => {
                        let names: Vec<&str> = ports.iter().map(|p| p.name.as_str()).collect();
                        self.diags.push(
                            err(
                                "E0501",
                                format!("node type `{}` has no input `{}`", ty.name, n.name),
                                n.span,
                                "unknown input",
                            )
                            .with_help(format!("its inputs: {}", names.join(", "))),
                        );
                        continue;
                    }
                },
                _ => {
                    let k = positional;
                    positional += 1;
                    if k >= ports.len() {
                        self.diags.push(err(
                            "E0501",
                            format!("node type `{}` takes {} inputs", ty.name, ports.len()),
                            a.span,
                            "one too many",
                        ));
                        continue;
                    }
                    (k, a)
                }
            };
            let input = match &e.kind {
                ExprKind::Name(n) if self.node_index.contains_key(n.as_str()) => {
                    Input::Node { node: self.node_index[n.as_str()], output: 0 }
                }
                _ => {
                    let mut l = Lower::new(self, ProgramKind::Expression, None);
                    l.node_param = true;
                    let comps: Vec<IrExpr> = match &e.kind {
                        ExprKind::Vector(items) => items.iter().map(|i| l.expr(i)).collect(),
                        _ => vec![l.expr(e)],
                    };
                    let (fps, start, end, seed) = (
                        l.c.b.settings.fps,
                        l.c.b.settings.start,
                        l.c.b.settings.end,
                        l.c.b.settings.seed,
                    );
                    let comps: Vec<IrExpr> =
                        comps.into_iter().map(|x| fold(x, fps, start, end, seed)).collect();
                    if comps.iter().all(|x| matches!(x, IrExpr::Const(_))) {
                        let v: Vec<f64> = comps
                            .iter()
                            .map(|x| if let IrExpr::Const(v) = x { *v } else { 0.0 })
                            .collect();
                        if v.len() == 3 {
                            Input::Const(Value::Vec3(geom::DVec3::new(v[0], v[1], v[2])))
                        } else {
                            Input::Const(Value::Scalar(v.first().copied().unwrap_or(0.0)))
                        }
                    } else {
                        Input::Expr(comps)
                    }
                }
            };
            inputs[k] = Some((input, e.span));
        }
        let mut wired = Vec::new();
        let mut spans = Vec::new();
        for (k, i) in inputs.into_iter().enumerate() {
            match i {
                Some((inp, sp)) => {
                    wired.push(inp);
                    spans.push(sp);
                }
                None => match &ports[k].default {
                    Some(v) => {
                        wired.push(Input::Const(v.clone()));
                        spans.push(span);
                    }
                    None => {
                        self.diags.push(err(
                            "E0501",
                            format!(
                                "node `{}` needs its input `{}` ({})",
                                name.name, ports[k].name, ports[k].ty
                            ),
                            span,
                            "input missing",
                        ));
                        return;
                    }
                },
            }
        }
        self.b.nodes.add(NodeInstance {
            name: name.name.to_string(),
            type_name: ty.name.to_string(),
            node,
            inputs: wired,
            span,
            input_spans: spans,
        });
    }

    fn output(&mut self, n: &Ident, label: Option<&Expr>, span: Span) {
        let Some(&k) = self.node_index.get(n.name.as_str()) else {
            self.diags.push(err(
                "E0501",
                format!("unknown node `{}`", n.name),
                n.span,
                "no node of this name",
            ));
            return;
        };
        let name = match label.map(|l| &l.kind) {
            Some(ExprKind::Str(s)) => s.clone(),
            Some(_) => {
                self.diags.push(err("E0106", "an output name is written in quotes", span, "here"));
                return;
            }
            None => n.name.to_string(),
        };
        self.b.add_output(&name, k, 0);
    }
}

pub(crate) fn build_diag(e: &BuildError, sources: &Sources) -> Diagnostic {
    match e {
        BuildError::TwoWriters { channel, first, second } => err("E0301", format!("`{channel}` is driven twice"), *second, "second writer")
            .with_label(*first, "first writer")
            .with_help("a channel has exactly one driver: merge the two expressions, or drive one of them through an avar"),
        BuildError::Cycle { steps } => {
            let mut path: Vec<String> = steps.iter().map(|s| s.reader.clone()).collect();
            if let Some(f) = steps.first() {
                path.push(f.reader.clone());
            }
            let first = steps.first().map_or(Span::default(), |s| s.span);
            let mut d = err(
                "E0310",
                format!("dependency cycle between channels: {}", path.join(" → ")),
                first,
                steps.first().map_or(String::new(), |s| format!("{} reads {}", s.reader, s.channel)),
            );
            for (k, s) in steps.iter().enumerate().skip(1) {
                let (line, _) = sources.line_col(s.span);
                let closes = if k + 1 == steps.len() { ", which closes the cycle" } else { "" };
                d = d.with_label(s.span, format!("{} reads {} (line {line}){closes}", s.reader, s.channel));
            }
            if let Some(last) = steps.last() {
                d = d.with_help(format!("to use last frame's value instead, write prev({})", last.channel));
            }
            d
        }
        BuildError::ParentCycle { objects, span } => {
            err("E0311", format!("objects are their own ancestors: {}", objects.join(" → ")), *span, "in this cycle")
        }
        BuildError::StatefulTimeRead { channel, span } => err("E0312", e.to_string(), *span, format!("reads {channel} at another frame")),
        BuildError::BadReference { what } => err("E0999", format!("internal error, please report: bad reference to {what}"), Span::default(), "here"),
        BuildError::Node(n) => {
            use scene::node::NodeError;
            match n {
                NodeError::Cycle { nodes } => {
                    let names: Vec<&str> = nodes.iter().map(|x| x.0.as_str()).collect();
                    let mut d = err(
                        "E0510",
                        format!("the node graph has a cycle: {} → {}", names.join(" → "), names.first().copied().unwrap_or("")),
                        nodes.first().map_or(Span::default(), |x| x.1),
                        "this input",
                    );
                    for x in nodes.iter().skip(1) {
                        d = d.with_label(x.1, format!("feeds `{}`", x.0));
                    }
                    d
                }
                NodeError::TypeMismatch { span, .. } | NodeError::BadInput { span, .. } | NodeError::Eval { span, .. } => {
                    err("E0501", n.to_string(), *span, "here")
                }
            }
        }
    }
}

fn item_span(it: &Item) -> Span {
    match it {
        Item::Setting(_, _, s)
        | Item::Let(_, _, s)
        | Item::Binding(_, _, s)
        | Item::Block(_, _, s)
        | Item::Setup(_, s)
        | Item::Node(_, _, _, s)
        | Item::Output(_, _, s) => *s,
        Item::Object { span, .. }
        | Item::Set { span, .. }
        | Item::Change { span, .. }
        | Item::Key { span, .. }
        | Item::Repeat { span, .. }
        | Item::Rhai { span, .. } => *span,
        Item::Avar(c, _) => c.span(),
    }
}

fn stmt_span(s: &Stmt) -> Span {
    match s {
        Stmt::Let(n, e) | Stmt::State(n, e) => n.span.to(e.span),
        Stmt::Assign(_, _, _, s) | Stmt::Init(_, s) | Stmt::Send { span: s, .. } => *s,
        Stmt::If(c, _, _) => c.span,
    }
}

fn interpolation(i: &Ident) -> Result<curves::Interpolation, Diagnostic> {
    use curves::Interpolation as I;
    Ok(match i.name.as_str() {
        "linear" => I::Linear,
        "step" | "constant" | "hold" => I::Constant,
        "bezier" | "smooth" | "auto" => I::Bezier,
        other => match I::from_blender_name(&other.to_ascii_uppercase()) {
            Some(x) => x,
            None => {
                return Err(err("E0106", format!("unknown interpolation `{other}`"), i.span, "here")
                    .with_help("interpolations: linear, step, smooth (Bézier with auto-clamped handles), or a Penner family such as sine, cubic, back, bounce"));
            }
        },
    })
}

fn arity_error(f: &Ident, lo: usize, hi: usize, got: usize, span: Span) -> Diagnostic {
    let want = if lo == hi { format!("{lo}") } else { format!("{lo} to {hi}") };
    err(
        "E0105",
        format!(
            "`{}` takes {want} argument{}, but {got} {} given",
            f.name,
            if hi == 1 { "" } else { "s" },
            if got == 1 { "was" } else { "were" }
        ),
        span,
        "wrong number of arguments",
    )
}

/// Parses CSV text: rows of numbers separated by commas, semicolons or whitespace; rows whose
/// fields are not numbers (a header) are skipped. Columns are 1-based.
pub(crate) fn parse_csv(
    text: &str,
    time_col: usize,
    value_col: usize,
) -> Result<Vec<(f64, f64)>, String> {
    let mut pts = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> =
            line.split([',', ';', '\t', ' ']).filter(|f| !f.is_empty()).collect();
        let get = |c: usize| fields.get(c - 1).map(|f| f.trim().trim_matches('"').parse::<f64>());
        match (get(time_col), get(value_col)) {
            (Some(Ok(t)), Some(Ok(v))) => pts.push((t, v)),
            (Some(Err(_)), _) | (_, Some(Err(_))) if pts.is_empty() => continue, // header
            (None, _) | (_, None) => {
                return Err(format!("line {} has no column {}", ln + 1, time_col.max(value_col)));
            }
            _ => return Err(format!("line {}: not a number", ln + 1)),
        }
    }
    if pts.is_empty() {
        return Err("no numeric rows".into());
    }
    Ok(pts)
}

/// Collects the channels assigned in statements (the block's outputs), in order.
fn collect_outputs(
    c: &Compiler<'_>,
    stmts: &[Stmt],
    actor: Option<ObjectId>,
    out: &mut Vec<(ChannelId, Span)>,
) {
    for s in stmts {
        match s {
            Stmt::Assign(LValue::Chan(cr), _, _, sp) => {
                let id = if cr.object.name == "self" {
                    actor.and_then(|a| c.b.channel(a, &cr.attr.name))
                } else {
                    c.chan(cr).ok()
                };
                if let Some(id) = id
                    && !out.iter().any(|o| o.0 == id)
                {
                    out.push((id, *sp));
                }
            }
            Stmt::Assign(LValue::Local(n), _, _, sp) => {
                // In actors, a bare own-channel name is the channel.
                if let Some(a) = actor
                    && let Some(id) = c.b.channel(a, &n.name)
                    && !out.iter().any(|o| o.0 == id)
                {
                    out.push((id, *sp));
                }
            }
            Stmt::If(_, a, b) => {
                collect_outputs(c, a, actor, out);
                collect_outputs(c, b, actor, out);
            }
            Stmt::Init(b, _) => collect_outputs(c, b, actor, out),
            _ => {}
        }
    }
}

/// Lowers statements and expressions of one program.
struct Lower<'c, 'a> {
    c: &'c mut Compiler<'a>,
    kind: ProgramKind,
    actor: Option<ObjectId>,
    outputs: Vec<(ChannelId, Span)>,
    out_set: BTreeSet<ChannelId>,
    reads: Vec<Read>,
    slots: Vec<f64>,
    scopes: Vec<HashMap<String, u32>>,
    state_names: HashMap<String, u32>,
    assigned: BTreeSet<ChannelId>,
    target: Option<ChannelId>,
    sticky: bool,
    init: Option<Vec<IrStmt>>,
    active: Option<(f64, f64)>,
    node_param: bool,
    in_init: bool,
}

impl<'c, 'a> Lower<'c, 'a> {
    fn new(c: &'c mut Compiler<'a>, kind: ProgramKind, actor: Option<ObjectId>) -> Self {
        Self {
            c,
            kind,
            actor,
            outputs: Vec::new(),
            out_set: BTreeSet::new(),
            reads: Vec::new(),
            slots: Vec::new(),
            scopes: vec![HashMap::new()],
            state_names: HashMap::new(),
            assigned: BTreeSet::new(),
            target: None,
            sticky: false,
            init: None,
            active: None,
            node_param: false,
            in_init: false,
        }
    }

    fn add_outputs(&mut self, outs: Vec<(ChannelId, Span)>) {
        for o in outs {
            if self.out_set.insert(o.0) {
                self.outputs.push(o);
            }
        }
    }

    fn slot(&mut self, init: f64) -> u32 {
        self.slots.push(init);
        (self.slots.len() - 1) as u32
    }

    fn state(&mut self, n: &Ident, e: &Expr) {
        match self.c.const_num(e) {
            Ok(v) => {
                let s = self.slot(v);
                self.state_names.insert(n.name.to_string(), s);
                self.sticky = true;
            }
            Err(d) => self.c.diags.push(
                d.with_help("`state` variables start from a constant; change them in the block"),
            ),
        }
    }

    fn lookup_local(&self, name: &str) -> Option<u32> {
        for s in self.scopes.iter().rev() {
            if let Some(v) = s.get(name) {
                return Some(*v);
            }
        }
        self.state_names.get(name).copied()
    }

    fn finish(
        mut self,
        name: String,
        span: Span,
        body: Vec<IrStmt>,
        handlers: Vec<scene::Handler>,
    ) {
        // Outputs not assigned on every path keep their value from the previous frame.
        if self.outputs.iter().any(|o| !self.assigned.contains(&o.0)) {
            self.sticky = true;
        }
        let (fps, start, end, seed) = (
            self.c.b.settings.fps,
            self.c.b.settings.start,
            self.c.b.settings.end,
            self.c.b.settings.seed,
        );
        let fold_all = |v: Vec<IrStmt>| {
            v.into_iter().map(|s| fold_stmt(s, fps, start, end, seed)).collect::<Vec<_>>()
        };
        // The name is moved in, not copied (`Program::new` of an empty name allocates nothing).
        let mut p = Program::new("", self.kind, span);
        p.name = name;
        p.outputs = self.outputs;
        p.reads = self.reads;
        p.slots = self.slots;
        p.body = fold_all(body);
        p.init = self.init.take().map(fold_all);
        p.handlers = handlers
            .into_iter()
            .map(|mut h| {
                h.body = fold_all(std::mem::take(&mut h.body));
                h
            })
            .collect();
        p.sticky = self.sticky;
        p.active = self.active;
        self.c.b.add_program(p);
    }

    fn stmts(&mut self, stmts: &[Stmt]) -> Vec<IrStmt> {
        let mut out = Vec::new();
        for s in stmts {
            if let Some(x) = self.stmt(s) {
                out.push(x);
            }
        }
        out
    }

    fn own_channel(&self, cr: &ChanRef) -> Result<ChannelId, Diagnostic> {
        if cr.object.name == "self" {
            let Some(a) = self.actor else {
                return Err(err(
                    "E0101",
                    "`self` is only defined inside an actor",
                    cr.object.span,
                    "not in an actor",
                ));
            };
            return self.c.channel(a, &cr.attr);
        }
        self.c.chan(cr)
    }

    fn stmt(&mut self, s: &Stmt) -> Option<IrStmt> {
        match s {
            Stmt::Let(n, e) => {
                let v = self.expr(e);
                let slot = self.slot(0.0);
                if let Some(sc) = self.scopes.last_mut() {
                    sc.insert(n.name.to_string(), slot);
                }
                Some(IrStmt::Local(slot, v))
            }
            Stmt::State(n, e) => {
                if self.state_names.contains_key(n.name.as_str()) {
                    self.c.diags.push(err(
                        "E0106",
                        format!("`state {}` is declared twice", n.name),
                        n.span,
                        "again here",
                    ));
                    return None;
                }
                self.state(n, e);
                None
            }
            Stmt::Init(b, sp) => {
                if self.in_init
                    || self.init.is_some()
                    || !matches!(self.kind, ProgramKind::Expression)
                    || self.scopes.len() > 1
                {
                    self.c.diags.push(err(
                        "E0106",
                        "`init { }` belongs at the top of an expression block, once",
                        *sp,
                        "here",
                    ));
                    return None;
                }
                let saved = std::mem::take(&mut self.assigned);
                self.in_init = true;
                let stmts = self.stmts(b);
                self.in_init = false;
                self.assigned = saved;
                self.init = Some(stmts);
                self.sticky = true;
                None
            }
            Stmt::Assign(lv, op, e, sp) => {
                let (ch, local) = match lv {
                    LValue::Chan(cr) => match self.own_channel(cr) {
                        Ok(id) => (Some(id), None),
                        Err(d) => {
                            self.c.diags.push(d);
                            return None;
                        }
                    },
                    LValue::Local(n) => match self.lookup_local(&n.name) {
                        Some(slot) => (None, Some(slot)),
                        None => match self.actor.and_then(|a| self.c.b.channel(a, &n.name)) {
                            Some(id) => (Some(id), None),
                            None => {
                                let mut d = err("E0104", format!("unknown variable `{}`", n.name), n.span, "not declared")
                                    .with_help(format!("declare it first: `let {} = …` (or `state {} = …` to keep it between frames)", n.name, n.name));
                                if n.name.contains("translate") || n.name.contains("rotate") {
                                    d = d.with_help("channels are written `object.channel`");
                                }
                                self.c.diags.push(d);
                                return None;
                            }
                        },
                    },
                };
                if let Some(id) = ch {
                    if let Some(a) = self.actor {
                        let owner = self.c.b.channel_ref(id).map(|c| c.object);
                        if owner != Some(a) {
                            let name =
                                self.c.b.channel_ref(id).map_or(String::new(), |c| c.name.clone());
                            self.c.diags.push(
                                err("E0701", format!("an actor writes only its own channels; `{name}` belongs to another object"), *sp, "here")
                                    .with_help("send the other actor a message instead"),
                            );
                            return None;
                        }
                    }
                    if !self.out_set.contains(&id) {
                        self.out_set.insert(id);
                        self.outputs.push((id, *sp));
                    }
                }
                let saved_target = self.target;
                if ch.is_some() {
                    self.target = ch;
                }
                let rhs = self.expr(e);
                let rhs = match op {
                    None => rhs,
                    Some(op) => {
                        let cur = match (ch, local) {
                            (Some(id), _) => self.read_own(id),
                            (_, Some(s)) => IrExpr::Local(s),
                            _ => IrExpr::Const(f64::NAN),
                        };
                        IrExpr::Bin(*op, Box::new(cur), Box::new(rhs))
                    }
                };
                self.target = saved_target;
                match (ch, local) {
                    (Some(id), _) => {
                        self.assigned.insert(id);
                        Some(IrStmt::Chan(id, rhs))
                    }
                    (_, Some(s)) => Some(IrStmt::Local(s, rhs)),
                    _ => None,
                }
            }
            Stmt::If(c, a, b) => {
                let cond = self.expr(c);
                let before = self.assigned.clone();
                self.scopes.push(HashMap::new());
                let ta = self.stmts(a);
                self.scopes.pop();
                let after_a = std::mem::replace(&mut self.assigned, before);
                self.scopes.push(HashMap::new());
                let tb = self.stmts(b);
                self.scopes.pop();
                let after_b = std::mem::take(&mut self.assigned);
                self.assigned = after_a.intersection(&after_b).copied().collect();
                Some(IrStmt::If(cond, ta, tb))
            }
            Stmt::Send { msg, args, to, span } => {
                let Some(&(_, index)) = self.c.actors.get(to.name.as_str()) else {
                    let names: Vec<String> = self.c.actors.keys().cloned().collect();
                    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                    let d = err(
                        "E0701",
                        format!("`{}` is not an actor", to.name),
                        to.span,
                        "messages go to actors",
                    )
                    .with_closest(&to.name, &refs);
                    self.c.diags.push(d);
                    return None;
                };
                let Some(&arity) =
                    self.c.handlers.get(&(u32::MAX, format!("{}:{}", to.name, msg.name)))
                else {
                    self.c.diags.push(
                        err(
                            "E0701",
                            format!("actor `{}` has no handler for `{}`", to.name, msg.name),
                            msg.span,
                            "unhandled message",
                        )
                        .with_help(format!("add `on {} {{ … }}` to actor `{}`", msg.name, to.name)),
                    );
                    return None;
                };
                if arity as usize != args.len() {
                    self.c.diags.push(err(
                        "E0701",
                        format!(
                            "`on {}` of `{}` takes {arity} argument(s), but {} were sent",
                            msg.name,
                            to.name,
                            args.len()
                        ),
                        *span,
                        "wrong number of arguments",
                    ));
                    return None;
                }
                let to_index = index;
                self.sticky = true;
                let args = args.iter().map(|a| self.expr(a)).collect();
                let m = self.c.b.message(&msg.name);
                Some(IrStmt::Send { to: to_index, msg: m, args })
            }
        }
    }

    fn read_own(&mut self, id: ChannelId) -> IrExpr {
        if !self.assigned.contains(&id) {
            // Read before it is assigned on this frame: the previous frame's value.
            self.sticky = true;
        }
        IrExpr::Chan(id)
    }

    fn expr(&mut self, e: &Expr) -> IrExpr {
        match self.expr_inner(e) {
            Ok(x) => x,
            Err(d) => {
                self.c.diags.push(d);
                IrExpr::Const(f64::NAN)
            }
        }
    }

    fn read(&mut self, id: ChannelId, span: Span) -> IrExpr {
        if self.out_set.contains(&id) {
            return self.read_own(id);
        }
        // Actors see other actors as they were at the end of the previous frame.
        if self.actor.is_some() {
            let owner = self.c.b.channel_ref(id).map(|c| c.object);
            if owner.is_some_and(|o| self.c.actors.values().any(|a| a.0 == o)) {
                return IrExpr::Prev(id);
            }
        }
        if !self.node_param {
            self.reads.push(Read { channel: id, span, target: self.target });
        }
        IrExpr::Chan(id)
    }

    fn expr_inner(&mut self, e: &Expr) -> Result<IrExpr, Diagnostic> {
        Ok(match &e.kind {
            ExprKind::Num(v) => IrExpr::Const(*v),
            ExprKind::Str(_) => {
                return Err(err("E0106", "a string is not a number", e.span, "a string"));
            }
            ExprKind::Vector(_) => {
                return Err(err(
                    "E0106",
                    "a vector where a number is expected",
                    e.span,
                    "a vector",
                )
                .with_help("assign each channel separately: `a.tx = …`"));
            }
            ExprKind::Named(..) => {
                return Err(err("E0106", "a named argument outside a node", e.span, "here"));
            }
            ExprKind::Name(n) => {
                if let Some(s) = self.lookup_local(n) {
                    return Ok(IrExpr::Local(s));
                }
                if let Some(c) = self.c.lets.get(n.as_str()) {
                    return match c {
                        Const::Num(v) => Ok(IrExpr::Const(*v)),
                        Const::Vec(_) => Err(err(
                            "E0106",
                            format!("`{n}` is a vector; use one component"),
                            e.span,
                            "a vector",
                        )),
                    };
                }
                match n.as_str() {
                    "frame" => IrExpr::Frame,
                    "time" => IrExpr::Time,
                    "fps" => IrExpr::Fps,
                    "start" => IrExpr::Start,
                    "end" => IrExpr::End,
                    "pi" | "PI" => IrExpr::Const(std::f64::consts::PI),
                    "value" => match self.target.and_then(|t| self.c.b.channel_ref(t)) {
                        Some(ch) => match &ch.track {
                            Some(t) => IrExpr::Track(Arc::clone(t)),
                            None => IrExpr::Const(ch.rest),
                        },
                        None => {
                            return Err(err(
                                "E0104",
                                "`value` is the assigned channel's own track; it needs an assignment to a channel",
                                e.span,
                                "no channel assigned here",
                            ));
                        }
                    },
                    _ => {
                        if let Some(a) = self.actor
                            && let Some(id) = self.c.b.channel(a, n)
                        {
                            return Ok(self.read(id, e.span));
                        }
                        if self.c.b.object(n).is_some() {
                            return Err(err(
                                "E0106",
                                format!("`{n}` is an object, not a number"),
                                e.span,
                                "an object",
                            )
                            .with_help(format!("read one of its channels, such as `{n}.tx`")));
                        }
                        let mut names: Vec<String> =
                            TIME_NAMES.iter().map(|s| s.to_string()).collect();
                        names.extend(self.c.lets.keys().cloned());
                        for s in &self.scopes {
                            names.extend(s.keys().cloned());
                        }
                        names.extend(self.state_names.keys().cloned());
                        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                        let d = err("E0104", format!("unknown name `{n}`"), e.span, "not defined")
                            .with_closest(n, &refs);
                        return Err(d);
                    }
                }
            }
            ExprKind::Chan(cr) => {
                let id = self.own_channel(cr)?;
                self.read(id, e.span)
            }
            ExprKind::At(cr, t) => {
                let id = self.own_channel(cr)?;
                let t = self.expr_inner(t)?;
                if let IrExpr::Bin(BinOp::Sub, a, b) = &t
                    && matches!(**a, IrExpr::Frame)
                    && matches!(**b, IrExpr::Const(k) if k == 1.0)
                {
                    return Ok(IrExpr::Prev(id));
                }
                IrExpr::At(id, Box::new(t))
            }
            ExprKind::Neg(a) => IrExpr::Neg(Box::new(self.expr_inner(a)?)),
            ExprKind::Not(a) => IrExpr::Not(Box::new(self.expr_inner(a)?)),
            ExprKind::Bin(op, a, b) => {
                IrExpr::Bin(*op, Box::new(self.expr_inner(a)?), Box::new(self.expr_inner(b)?))
            }
            ExprKind::Cond(c, a, b) => IrExpr::Cond(
                Box::new(self.expr_inner(c)?),
                Box::new(self.expr_inner(a)?),
                Box::new(self.expr_inner(b)?),
            ),
            ExprKind::Call(f, args) => {
                match f.name.as_str() {
                    "prev" => {
                        let [Expr { kind: ExprKind::Chan(cr), .. }] = args.as_slice() else {
                            return Err(err(
                                "E0105",
                                "`prev` takes one channel, such as prev(ball.tx)",
                                e.span,
                                "here",
                            ));
                        };
                        let id = self.own_channel(cr)?;
                        self.sticky = true;
                        IrExpr::Prev(id)
                    }
                    "dist" => {
                        let objs: Vec<ObjectId> = args
                            .iter()
                            .map(|a| match &a.kind {
                                ExprKind::Name(n) if n == "self" => self.actor.ok_or_else(|| {
                                    err("E0101", "`self` outside an actor", a.span, "here")
                                }),
                                ExprKind::Name(n) => self
                                    .c
                                    .b
                                    .object(n)
                                    .ok_or_else(|| self.c.unknown_object(n, a.span)),
                                _ => Err(err(
                                    "E0105",
                                    "`dist` takes two object names",
                                    a.span,
                                    "not an object",
                                )),
                            })
                            .collect::<Result<_, _>>()?;
                        if objs.len() != 2 {
                            return Err(arity_error(f, 2, 2, objs.len(), e.span));
                        }
                        let mut comps = Vec::new();
                        for k in 0..3 {
                            let ta =
                                self.c.b.object_ref(objs[0]).map(|o| o.transform[k]).ok_or_else(
                                    || err("E0101", "unknown object", e.span, "here"),
                                )?;
                            let tb =
                                self.c.b.object_ref(objs[1]).map(|o| o.transform[k]).ok_or_else(
                                    || err("E0101", "unknown object", e.span, "here"),
                                )?;
                            let (ra, rb) = (self.read(ta, e.span), self.read(tb, e.span));
                            comps.push(IrExpr::Bin(BinOp::Sub, Box::new(ra), Box::new(rb)));
                        }
                        IrExpr::Call(Builtin::Hypot, comps)
                    }
                    name => {
                        let Some((bi, lo, hi)) = Builtin::lookup(name) else {
                            return Err(self.c.unknown_function(f));
                        };
                        if args.len() < lo || args.len() > hi {
                            return Err(arity_error(f, lo, hi, args.len(), e.span));
                        }
                        let mut v = Vec::new();
                        for a in args {
                            v.push(self.expr_inner(a)?);
                        }
                        IrExpr::Call(bi, v)
                    }
                }
            }
        })
    }
}

fn fold_stmt(s: IrStmt, fps: f64, start: f64, end: f64, seed: u64) -> IrStmt {
    let f = |e: IrExpr| fold(e, fps, start, end, seed);
    let fs = |v: Vec<IrStmt>| v.into_iter().map(|s| fold_stmt(s, fps, start, end, seed)).collect();
    match s {
        IrStmt::Local(k, e) => IrStmt::Local(k, f(e)),
        IrStmt::Chan(c, e) => IrStmt::Chan(c, f(e)),
        IrStmt::If(c, a, b) => match f(c) {
            IrExpr::Const(v) if scene::expr::truthy(v) => {
                IrStmt::If(IrExpr::Const(1.0), fs(a), Vec::new())
            }
            IrExpr::Const(_) => IrStmt::If(IrExpr::Const(0.0), Vec::new(), fs(b)),
            c => IrStmt::If(c, fs(a), fs(b)),
        },
        IrStmt::Send { to, msg, args } => {
            IrStmt::Send { to, msg, args: args.into_iter().map(f).collect() }
        }
    }
}
