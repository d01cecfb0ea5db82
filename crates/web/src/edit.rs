//! Lossless edits of `.inb` text from the curve editor.
//!
//! The editor never regenerates a scene file: it parses the text with the script crate's
//! parser (every syntax node carries its byte span) and rewrites only the bytes of the
//! edited number, key or clause. Everything else — comments, blank lines, spacing, the order
//! of statements, `let` names used elsewhere — stays byte for byte.
//!
//! The editable keys are those of top-level `key` statements whose frame and value are
//! constant (numbers, `let` constants and arithmetic on them). Keys inside `repeat` and keys
//! whose value is an expression of other things are shown but not editable. Edits:
//!
//! - **move** a key: the frame term and the value term are replaced by numbers (the shortest
//!   text that reads back to the same `f64`). A value shared by all channels of a vector
//!   target (`key ball.position 0 at 1`) is expanded to `(x, y, z)` first, so the other
//!   channels keep their value.
//! - **delete** a key: the text `, v at f` of that key is removed (the whole statement, and its
//!   line when it is alone on it, for the last key).
//! - **add** a key: `, v at f` is appended to the channel's first key statement, or a new line
//!   `key object.attr v at f` is appended to the file.
//! - **interpolation**: `.inb` has one `interp` per statement. Setting it for a statement with
//!   one key (or for all its keys) rewrites or inserts the `interp NAME` clause; for one key of
//!   several, that key is moved out into its own statement `key TARGET v at f interp NAME`
//!   written after the original (keys of one channel from several statements form one curve,
//!   so the curve is unchanged but for that key's segment).
//! - **handle**: dragging a handle of a key writes the key's `handles` clause — the two
//!   offsets `(dframes, dvalue)` and, when they change, the types — with Blender's rules:
//!   auto and auto-clamped handles (and the Maya rules) become `aligned`, a vector handle
//!   becomes `free`, and the other handle of an aligned pair turns to stay collinear,
//!   keeping its length. A clause that is already written has only its offset and type
//!   terms rewritten; otherwise ` handles …` is inserted after the key's frame. On a key of
//!   several channels (`key ball.position …`) the drag writes the part of the dragged
//!   channel, named by its axis (`handles auto y aligned (-2, 1) (2, -1)`): its terms when
//!   that part is written, otherwise ` y …` appended to the clause (or ` handles y …`
//!   inserted after the frame), so the other channels keep their handles.
//! - **handle type**: sets both types of a key (of one channel's part, on a key of several
//!   channels); `free` and `aligned` take the current (computed) handles as their offsets.
//! - **easing**: writes the key's `ease FAMILY MODE` clause (its terms replaced when one is
//!   written, otherwise inserted after the key's other clauses), or removes it; the family's
//!   parameters (`back(3)`) stay when the family does.
//! - **extrapolation**: writes the statement's `extrapolate …` clause (replaced when written,
//!   otherwise appended to the statement), or removes it for constant on both sides; a side
//!   whose mode stays keeps its number as written (`cycle 3`, `sloped 0.5`); other
//!   statements keying the same channels that already have a clause get the same one (the
//!   key lists of a channel form one curve with one extrapolation).
//! - **lattice control point** (dragged in the 3D preview): the `lattice` node's `p_I_J_K`
//!   argument, when it is a constant vector, gets the displacement added to its numbers;
//!   otherwise `, p_I_J_K: (dx, dy, dz)` is written after the node's last argument. An
//!   animated or computed offset is refused (it belongs to the script).

use std::collections::HashMap;
use std::fmt;

use curves::HandleType;
use geom::DVec2;
use scene::Scene;
use scene::expr::BinOp;
use script::ast::{Expr, ExprKind, Item, KeyExtrapolate, KeyHandles, What};

use crate::curvedoc::Side;

/// Why an edit could not be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EditError {
    /// The text does not parse.
    Syntax,
    /// No key statement of that index.
    NoStatement(usize),
    /// The statement has no key of that index.
    NoKey {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
    },
    /// The statement has no channel of that index.
    NoComponent {
        /// The statement.
        stmt: usize,
        /// The component.
        comp: usize,
    },
    /// The scene has no channel of that name.
    NoChannel(String),
    /// A number is not finite.
    NotFinite(&'static str),
    /// The interpolation name is not one of the language's.
    BadInterpolation(String),
    /// The handle type name is not one of the language's.
    BadHandleType(String),
    /// The easing is not a Penner family with `in`, `out` or `inout`.
    BadEasing(String),
    /// The extrapolation name is not one of the language's.
    BadExtrapolation(String),
    /// No `lattice` node of that name (the part after the object in a cage name).
    NoLattice(String),
    /// The lattice has no control point of that index.
    NoControlPoint {
        /// The node.
        node: String,
        /// The index.
        point: usize,
    },
    /// The control point's offset is written as an expression of other things.
    NotConstantOffset(String),
    /// The key's handles cannot be edited (not constant, or not a Bézier key).
    NotEditable {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
    },
}

impl fmt::Display for EditError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EditError::Syntax => write!(f, "the scene has syntax errors; fix them first"),
            EditError::NoStatement(s) => write!(f, "no key statement #{s}"),
            EditError::NoKey { stmt, key } => write!(f, "key statement #{stmt} has no key #{key}"),
            EditError::NoComponent { stmt, comp } => {
                write!(f, "key statement #{stmt} has no channel #{comp}")
            }
            EditError::NoChannel(c) => write!(f, "no channel `{c}`"),
            EditError::NotFinite(w) => write!(f, "the {w} must be a finite number"),
            EditError::BadInterpolation(i) => write!(f, "unknown interpolation `{i}`"),
            EditError::BadEasing(e) => write!(
                f,
                "unknown easing `{e}` (a Penner family: {}, then in, out or inout)",
                script::EASE_FAMILIES.join(", ")
            ),
            EditError::BadExtrapolation(e) => write!(
                f,
                "unknown extrapolation `{e}` (expected {})",
                script::EXTRAPOLATIONS.join(", ")
            ),
            EditError::BadHandleType(h) => write!(f, "unknown handle type `{h}`"),
            EditError::NoLattice(n) => write!(f, "no `lattice` node `{n}` at the top level"),
            EditError::NoControlPoint { node, point } => {
                write!(f, "lattice `{node}` has no control point #{point}")
            }
            EditError::NotConstantOffset(a) => write!(
                f,
                "`{a}` is not a constant vector (it is animated or computed): edit it in the script"
            ),
            EditError::NotEditable { stmt, key } => {
                write!(f, "the handles of key #{key} of statement #{stmt} are not editable")
            }
        }
    }
}

impl std::error::Error for EditError {}

/// One key of a key statement.
#[derive(Clone, Debug, PartialEq)]
pub struct StmtKey {
    /// The frame, when constant.
    pub frame: Option<f64>,
    /// One value per channel of the statement, when constant.
    pub values: Vec<Option<f64>>,
    /// Byte range of the frame term.
    pub frame_span: (usize, usize),
    /// Byte ranges of the value terms (one, shared, or one per channel).
    pub value_spans: Vec<(usize, usize)>,
    /// Byte range of the whole value text (a parenthesised vector included).
    pub values_span: (usize, usize),
    /// The key's `handles` clause, when written.
    pub handles: Option<HandleClause>,
    /// The key's `ease` clause, when written.
    pub ease: Option<EaseClause>,
    /// Byte offset of the end of the key (after its clauses).
    pub end: usize,
}

/// The `ease` clause of a key as written.
#[derive(Clone, Debug, PartialEq)]
pub struct EaseClause {
    /// The family name.
    pub family: String,
    /// The family's parameters as written, parentheses included (`(2.5)`), or empty.
    pub args_text: String,
    /// The Penner parameters (`None` when a parameter is not constant or not accepted).
    pub params: Option<curves::PennerParams>,
    /// The mode word (`in`, `out`, `inout`), `inout` when none is written.
    pub mode: String,
    /// Byte range of the whole clause.
    pub span: (usize, usize),
}

/// The `extrapolate` clause of a statement as written: the modes before and after.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtrapolateClause {
    /// Before the first key (a name of [`script::EXTRAPOLATIONS`]).
    pub pre: String,
    /// After the last key.
    pub post: String,
    /// The mode before the first key as written, with its number (`cycle 3`).
    pub pre_text: String,
    /// The mode after the last key as written.
    pub post_text: String,
    /// The extrapolations (`None` when a number is not constant or not accepted).
    pub modes: Option<(curves::Extrapolation, curves::Extrapolation)>,
    /// Byte range of the whole clause.
    pub span: (usize, usize),
}

impl ExtrapolateClause {
    fn read(x: &KeyExtrapolate, text: &str, lets: &HashMap<String, f64>) -> ExtrapolateClause {
        type Side<'a> = (&'a Option<script::ast::Ident>, &'a Option<Expr>);
        // Name, text as written, and the extrapolation of one side.
        let side = |(i, a): Side, (bi, ba): Side| {
            let (i, a) = if i.is_some() { (i, a) } else { (bi, ba) };
            let Some(i) = i else {
                return ("constant".to_string(), "constant".to_string(), Some(Default::default()));
            };
            let end = a.as_ref().map_or(i.span.end, |a| a.span.end) as usize;
            let written = text.get(i.span.start as usize..end).unwrap_or(&i.name).to_string();
            let arg = match a {
                Some(a) => match const_eval(a, lets) {
                    Some(v) => Some(v),
                    None => return (i.name.to_string(), written, None),
                },
                None => None,
            };
            (i.name.to_string(), written, script::extrapolation_with(&i.name, arg).ok())
        };
        let (pre, pre_text, p) = side((&x.pre, &x.pre_arg), (&x.both, &x.both_arg));
        let (post, post_text, q) = side((&x.post, &x.post_arg), (&x.both, &x.both_arg));
        ExtrapolateClause {
            pre,
            post,
            pre_text,
            post_text,
            modes: p.zip(q),
            span: (x.span.start as usize, x.span.end as usize),
        }
    }
}

/// One part of a key's `handles` clause as written: the part shared by every channel, or the
/// part of one channel (`y aligned (-2, 1) (2, -1)`).
#[derive(Clone, Debug, PartialEq)]
pub struct HandlePart {
    /// The type names (none, one for both sides, or left and right).
    pub types: Vec<String>,
    /// Byte ranges of the type names.
    pub type_spans: Vec<(usize, usize)>,
    /// The left and right offsets `(dframes, dvalue)`, when written (`None` inside when an
    /// offset is not constant).
    pub offsets: Option<[Option<DVec2>; 2]>,
    /// Byte ranges of the two offsets, parentheses included.
    pub offset_spans: Option<[(usize, usize); 2]>,
    /// Byte range of the part (the axis word included for a channel's part).
    pub span: (usize, usize),
}

impl HandlePart {
    fn read(
        types: &[script::ast::Ident],
        offsets: Option<&[script::ast::HandleOffset; 2]>,
        span: (usize, usize),
        lets: &HashMap<String, f64>,
    ) -> HandlePart {
        let ss = |s: scene::Span| (s.start as usize, s.end as usize);
        HandlePart {
            types: types.iter().map(|t| t.name.to_string()).collect(),
            type_spans: types.iter().map(|t| ss(t.span)).collect(),
            offsets: offsets.map(|o| {
                o.each_ref()
                    .map(|o| Some(DVec2::new(const_eval(&o.dt, lets)?, const_eval(&o.dv, lets)?)))
            }),
            offset_spans: offsets.map(|o| o.each_ref().map(|o| ss(o.span))),
            span,
        }
    }

    /// Whether every type is known and every offset constant.
    fn constant(&self) -> bool {
        self.types.iter().all(|t| script::handle_type(t).is_some())
            && self.offsets.is_none_or(|o| o.iter().all(Option::is_some))
    }

    /// The handles this part gives (the compiler's rules: free with offsets and no types,
    /// one type for both sides).
    fn shape(&self) -> KeyShape {
        let types: Vec<HandleType> =
            self.types.iter().map(|t| script::handle_type(t).unwrap_or_default()).collect();
        let (left, right) = match types.as_slice() {
            [] => (HandleType::Free, HandleType::Free),
            [t] => (*t, *t),
            [l, r, ..] => (*l, *r),
        };
        let offsets = self.offsets.and_then(|o| Some([o[0]?, o[1]?]));
        KeyShape { left, right, offsets }
    }
}

/// The `handles` clause of a key as written.
#[derive(Clone, Debug, PartialEq)]
pub struct HandleClause {
    /// The part shared by every channel, when written.
    pub shared: Option<HandlePart>,
    /// The parts of single channels: the channel's index in the statement, its axis word and
    /// the part (`None` for the index when the axis is not one of the target's).
    pub channels: Vec<(Option<usize>, String, HandlePart)>,
    /// Byte range of the whole clause.
    pub span: (usize, usize),
}

impl HandleClause {
    fn read(h: &KeyHandles, axes: &[&str], lets: &HashMap<String, f64>) -> HandleClause {
        let ss = |s: scene::Span| (s.start as usize, s.end as usize);
        let shared = h.has_shared().then(|| {
            let first = h.types.first().map(|t| t.span).or(h.offsets.as_ref().map(|o| o[0].span));
            let last = h.offsets.as_ref().map(|o| o[1].span).or(h.types.last().map(|t| t.span));
            let span = match (first, last) {
                (Some(a), Some(b)) => (a.start as usize, b.end as usize),
                _ => ss(h.span),
            };
            HandlePart::read(&h.types, h.offsets.as_deref(), span, lets)
        });
        let channels = h
            .channels
            .iter()
            .map(|g| {
                (
                    axes.iter().position(|a| *a == g.axis.name.as_str()),
                    g.axis.name.to_string(),
                    HandlePart::read(&g.types, g.offsets.as_deref(), ss(g.span), lets),
                )
            })
            .collect();
        HandleClause { shared, channels, span: ss(h.span) }
    }

    /// Whether every part's types are known, its offsets constant and its axis the
    /// target's.
    fn constant(&self) -> bool {
        self.shared.as_ref().is_none_or(HandlePart::constant)
            && self.channels.iter().all(|(i, _, p)| i.is_some() && p.constant())
    }

    /// The part of channel `comp`, when written.
    fn part_of(&self, comp: usize) -> Option<&HandlePart> {
        self.channels.iter().find(|(i, _, _)| *i == Some(comp)).map(|(_, _, p)| p)
    }
}

/// The handles of a key: left and right types and offsets (the compiler's rules: free with
/// offsets and no types, one type for both sides; auto-clamped when no clause is written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyShape {
    /// Left handle type.
    pub left: HandleType,
    /// Right handle type.
    pub right: HandleType,
    /// Offsets of the left and right handle from the key.
    pub offsets: Option<[DVec2; 2]>,
}

impl StmtKey {
    /// The handles of channel `comp` of the key as the compiler reads them: the channel's
    /// part, else the shared part, else auto-clamped.
    pub fn shape(&self, comp: usize) -> KeyShape {
        match self.handles.as_ref().and_then(|h| h.part_of(comp).or(h.shared.as_ref())) {
            Some(p) => p.shape(),
            None => KeyShape {
                left: HandleType::AutoClamped,
                right: HandleType::AutoClamped,
                offsets: None,
            },
        }
    }

    /// The curve key of channel `comp`, as the compiler builds it.
    fn curve_key(&self, comp: usize, ip: curves::Interpolation) -> Option<curves::Key> {
        let (f, v) = (self.frame?, (*self.values.get(comp)?)?);
        let sh = self.shape(comp);
        let mut k =
            curves::Key::new(f, v).with_interpolation(ip).with_handle_types(sh.left, sh.right);
        if let Some(e) = &self.ease
            && let Some(family) = script::ease_family(&e.family)
        {
            k = k
                .with_ease(family, script::ease_mode(Some(&e.mode)).unwrap_or_default())
                .with_params(e.params.unwrap_or_default());
        }
        Some(match sh.offsets {
            Some([l, r]) => k.with_handles(DVec2::new(f, v) + l, DVec2::new(f, v) + r),
            None => k,
        })
    }
}

/// The interpolation of an `interp` name, as the compiler reads it.
pub fn interpolation(name: &str) -> curves::Interpolation {
    use curves::Interpolation as I;
    match name {
        "linear" => I::Linear,
        "step" | "constant" | "hold" => I::Constant,
        "bezier" | "smooth" | "auto" => I::Bezier,
        other => I::from_blender_name(&other.to_ascii_uppercase()).unwrap_or(I::Linear),
    }
}

/// The key curve of a channel from the constant keys of the statements (the keys of one
/// channel from several statements form one curve, as in the compiler), with its handles
/// recalculated; `None` when it has no such keys.
pub fn channel_curve(stmts: &[KeyStatement], channel: &str) -> Option<curves::Channel> {
    let mut keys: Vec<curves::Key> = Vec::new();
    let mut options = curves::ChannelOptions::DEFAULT;
    for st in stmts {
        let Some(comp) = st.channels.iter().position(|c| c == channel) else { continue };
        let ip = interpolation(&st.interp);
        keys.extend(st.keys.iter().filter_map(|k| k.curve_key(comp, ip)));
        if let Some((pre, post)) = st.extrapolate.as_ref().and_then(|x| x.modes) {
            options = script::channel_options(pre, post);
        }
    }
    if keys.is_empty() {
        return None;
    }
    keys.sort_by(|a, b| a.time.total_cmp(&b.time));
    curves::Channel::new(keys, options).ok()
}

/// A `key` statement of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyStatement {
    /// Its index among the file's key statements (top level first, in text order).
    pub index: usize,
    /// Whether its keys can be edited (top level, constant frames and values).
    pub editable: bool,
    /// The scene channels it keys, in value order.
    pub channels: Vec<String>,
    /// The axis word of each channel in a `handles` clause (`x y z`; empty for a one-channel
    /// target named by its channel).
    pub axes: Vec<String>,
    /// Its keys.
    pub keys: Vec<StmtKey>,
    /// The interpolation name (`linear` when none is written).
    pub interp: String,
    /// Byte range of the `interp NAME` name, when written.
    pub interp_span: Option<(usize, usize)>,
    /// The `extrapolate` clause, when written.
    pub extrapolate: Option<ExtrapolateClause>,
    /// Byte range of the target text.
    pub target_span: (usize, usize),
    /// Byte range of the whole statement.
    pub span: (usize, usize),
}

/// An edit of the curve editor.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyEdit {
    /// Move a key of a statement to a frame and/or a value of one channel.
    Move {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
        /// The channel within the statement (for the value).
        comp: usize,
        /// The new frame.
        frame: Option<f64>,
        /// The new value.
        value: Option<f64>,
    },
    /// Delete a key.
    Delete {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
    },
    /// Set the interpolation of one key (`Some`) or of every key of the statement.
    Interp {
        /// The statement.
        stmt: usize,
        /// The key.
        key: Option<usize>,
        /// `linear`, `step`, `smooth` or a Penner family name.
        name: String,
    },
    /// Move a handle of a key to an absolute `(frame, value)` point.
    Handle {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
        /// The channel within the statement.
        comp: usize,
        /// Which handle.
        side: Side,
        /// The frame of the handle.
        t: f64,
        /// The value of the handle.
        v: f64,
    },
    /// Set (`Some`) or remove the `ease` clause of a key.
    Ease {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
        /// A family of [`script::EASE_FAMILIES`] and a mode (`in`, `out`, `inout`), or
        /// `None` to remove the clause.
        ease: Option<(String, String)>,
    },
    /// Set the extrapolation of a statement's channels before and after its keys (names of
    /// [`script::EXTRAPOLATIONS`]).
    Extrapolate {
        /// The statement.
        stmt: usize,
        /// Before the first key.
        pre: String,
        /// After the last key.
        post: String,
    },
    /// Set both handle types of a key (of one channel of it).
    HandleType {
        /// The statement.
        stmt: usize,
        /// The key.
        key: usize,
        /// The channel within the statement.
        comp: usize,
        /// A name of [`script::HANDLE_TYPES`].
        name: String,
    },
    /// Move a control point of a lattice node by a vector (in the lattice's space, that of
    /// the object it deforms): the node's `p_I_J_K` argument is rewritten, or added.
    LatticePoint {
        /// The node's name (a cage's name `OBJECT.NODE` is accepted).
        node: String,
        /// The control point: `I + nx·(J + ny·K)`, the order of the cage's points.
        point: usize,
        /// The displacement.
        delta: [f64; 3],
    },
    /// Add a key to a channel at a frame.
    Add {
        /// The channel name (`ball.tx`).
        channel: String,
        /// The frame.
        frame: f64,
        /// The value.
        value: f64,
    },
}

/// Interpolation names the language accepts (see `crates/script/docs/language.md`).
pub const INTERPOLATIONS: &[&str] = &[
    "linear", "step", "smooth", "sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back",
    "bounce", "elastic",
];

/// A number as `.inb` text: the shortest decimal that reads back to the same `f64`.
pub fn number(v: f64) -> String {
    if v == 0.0 { "0".to_string() } else { format!("{v}") }
}

fn sp(e: &Expr) -> (usize, usize) {
    (e.span.start as usize, e.span.end as usize)
}

/// The statements of `text` (which must parse) and the values of its constant `let`s.
fn parse_with_lets(text: &str) -> Result<(Vec<Item>, HashMap<String, f64>), EditError> {
    let (items, errors) = script::parser::parse(text, 0);
    if !errors.is_empty() {
        return Err(EditError::Syntax);
    }
    let mut lets = HashMap::new();
    for it in &items {
        if let Item::Let(name, e, _) = it
            && let Some(v) = const_eval(e, &lets)
        {
            lets.insert(name.name.to_string(), v);
        }
    }
    Ok((items, lets))
}

fn const_eval(e: &Expr, lets: &HashMap<String, f64>) -> Option<f64> {
    let v = match &e.kind {
        ExprKind::Num(x) => *x,
        ExprKind::Name(n) => *lets.get(n.as_str())?,
        ExprKind::Neg(x) => -const_eval(x, lets)?,
        ExprKind::Bin(op, a, b) => {
            let (a, b) = (const_eval(a, lets)?, const_eval(b, lets)?);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Pow => a.powf(b),
                _ => return None,
            }
        }
        _ => return None,
    };
    v.is_finite().then_some(v)
}

/// The channel names of a target in the scene.
fn target_channels(scene: &Scene, object: &str, what: &What) -> Option<Vec<String>> {
    let id = scene.object(object)?;
    let o = scene.objects.get(id.index())?;
    let ids: Vec<scene::ChannelId> = match what {
        What::Position => o.transform[0..3].to_vec(),
        What::Scale => o.transform[6..9].to_vec(),
        What::Rotation(axes) if axes.is_empty() => o.transform[3..6].to_vec(),
        What::Rotation(axes) => {
            axes.iter().filter_map(|&a| o.transform.get(3 + a).copied()).collect()
        }
        What::Channel(attr) => vec![scene.channel(&format!("{object}.{}", attr.name))?],
    };
    Some(ids.iter().filter_map(|c| scene.channels.get(c.index()).map(|c| c.name.clone())).collect())
}

/// The key statements of `text` (which must parse; `scene` is the loaded scene, used to
/// name the channels). Statements inside `repeat` are listed as not editable.
pub fn key_statements(text: &str, scene: &Scene) -> Result<Vec<KeyStatement>, EditError> {
    let (items, lets) = parse_with_lets(text)?;
    let mut out = Vec::new();
    collect(text, &items, scene, &lets, true, &mut out);
    Ok(out)
}

fn collect(
    text: &str,
    items: &[Item],
    scene: &Scene,
    lets: &HashMap<String, f64>,
    top: bool,
    out: &mut Vec<KeyStatement>,
) {
    for it in items {
        match it {
            Item::Key { target, keys, handles, eases, interp, extrapolate, span } => {
                let channels =
                    target_channels(scene, &target.object.name, &target.what).unwrap_or_default();
                let n = channels.len();
                let axes = target.what.axis_names();
                let mut editable = top && n > 0;
                let mut ks = Vec::new();
                for (i, (vals, f)) in keys.iter().enumerate() {
                    let frame = const_eval(f, lets);
                    let handles = handles
                        .get(i)
                        .and_then(Option::as_ref)
                        .map(|h| HandleClause::read(h, &axes, lets));
                    if handles.as_ref().is_some_and(|h| !h.constant()) {
                        editable = false;
                    }
                    let ease = eases.get(i).and_then(Option::as_ref).map(|e| EaseClause {
                        family: e.family.name.to_string(),
                        args_text: e.args_span.map_or_else(String::new, |a| {
                            text.get(a.start as usize..a.end as usize).unwrap_or("").to_string()
                        }),
                        params: e
                            .args
                            .iter()
                            .map(|a| const_eval(a, lets))
                            .collect::<Option<Vec<f64>>>()
                            .and_then(|a| script::ease_params(&e.family.name, &a).ok()),
                        mode: e
                            .mode
                            .as_ref()
                            .map_or("inout", |m| match m.name.as_str() {
                                "in_out" => "inout",
                                m => m,
                            })
                            .to_string(),
                        span: (e.span.start as usize, e.span.end as usize),
                    });
                    let end = [handles.as_ref().map(|h| h.span.1), ease.as_ref().map(|e| e.span.1)]
                        .into_iter()
                        .flatten()
                        .fold(sp(f).1, usize::max);
                    let values_span = match (vals.first(), vals.last()) {
                        (Some(a), Some(b)) => (sp(a).0, sp(b).1),
                        _ => (sp(f).0, sp(f).0),
                    };
                    // A parenthesised vector of the statement's channels (`(0, 10)` for
                    // `rotation [z, x]`): its items are the values.
                    let vals: Vec<&Expr> = match vals.as_slice() {
                        [Expr { kind: ExprKind::Vector(items), .. }]
                            if n > 1 && items.len() == n =>
                        {
                            items.iter().collect()
                        }
                        _ => vals.iter().collect(),
                    };
                    let values: Vec<Option<f64>> = if vals.len() == n {
                        vals.iter().map(|v| const_eval(v, lets)).collect()
                    } else if vals.len() == 1 {
                        vec![const_eval(vals[0], lets); n]
                    } else {
                        vec![None; n]
                    };
                    if frame.is_none() || values.iter().any(Option::is_none) {
                        editable = false;
                    }
                    ks.push(StmtKey {
                        frame,
                        values,
                        frame_span: sp(f),
                        value_spans: vals.iter().map(|v| sp(v)).collect(),
                        values_span,
                        handles,
                        ease,
                        end,
                    });
                }
                out.push(KeyStatement {
                    index: out.len(),
                    editable,
                    channels,
                    axes: axes.iter().map(|a| a.to_string()).collect(),
                    keys: ks,
                    interp: interp
                        .as_ref()
                        .map_or_else(|| "linear".to_string(), |i| i.name.to_string()),
                    interp_span: interp
                        .as_ref()
                        .map(|i| (i.span.start as usize, i.span.end as usize)),
                    extrapolate: extrapolate
                        .as_ref()
                        .map(|x| ExtrapolateClause::read(x, text, lets)),
                    target_span: (target.span.start as usize, target.span.end as usize),
                    span: (span.start as usize, span.end as usize),
                });
            }
            Item::Repeat { body, .. } => collect(text, body, scene, lets, false, out),
            _ => {}
        }
    }
}

/// Replaces byte ranges of `text` (ranges must not overlap; insertions are empty ranges).
fn splice(text: &str, mut edits: Vec<(usize, usize, String)>) -> String {
    // Later starts first; at equal starts, insertions (empty ranges) before replacements.
    edits.sort_by(|a, b| b.0.cmp(&a.0).then((a.1 - a.0).cmp(&(b.1 - b.0))));
    let mut s = text.to_string();
    for (a, b, r) in edits {
        s.replace_range(a..b, &r);
    }
    s
}

fn finite(v: f64, what: &'static str) -> Result<f64, EditError> {
    if v.is_finite() { Ok(v) } else { Err(EditError::NotFinite(what)) }
}

/// The byte range removing key `k` of `st` from its list (`, v at f` or `v at f, `).
fn key_removal(st: &KeyStatement, k: usize) -> (usize, usize) {
    let start_of = |i: usize| st.keys[i].values_span.0;
    if k > 0 { (st.keys[k - 1].end, st.keys[k].end) } else { (start_of(0), start_of(1)) }
}

/// The range of a whole statement, with its line when nothing else is on it.
fn statement_removal(text: &str, st: &KeyStatement) -> (usize, usize) {
    let (a, b) = st.span;
    let line_start = text[..a].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[b..].find('\n').map_or(text.len(), |i| b + i + 1);
    let before_blank = text[line_start..a].trim().is_empty();
    let after_blank = text[b..line_end].trim().is_empty();
    if before_blank && after_blank { (line_start, line_end) } else { (a, b) }
}

fn values_text(values: &[f64]) -> String {
    if values.len() == 1 {
        number(values[0])
    } else {
        format!("({})", values.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", "))
    }
}

/// Applies an edit to the text; `value_at(channel, frame)` gives the current value of a
/// channel (for the other channels of a vector key that is added).
pub fn apply(
    text: &str,
    scene: &Scene,
    edit: &KeyEdit,
    value_at: &dyn Fn(&str, f64) -> f64,
) -> Result<String, EditError> {
    let stmts = key_statements(text, scene)?;
    let get = |s: usize| stmts.get(s).ok_or(EditError::NoStatement(s));
    fn key_of(st: &KeyStatement, k: usize) -> Result<&StmtKey, EditError> {
        st.keys.get(k).ok_or(EditError::NoKey { stmt: st.index, key: k })
    }
    match edit {
        KeyEdit::LatticePoint { node, point, delta } => lattice_point(text, node, *point, *delta),
        KeyEdit::Move { stmt, key, comp, frame, value } => {
            let st = get(*stmt)?;
            let k = key_of(st, *key)?;
            let mut edits = Vec::new();
            if let Some(f) = frame {
                let f = finite(*f, "frame")?;
                edits.push((k.frame_span.0, k.frame_span.1, number(f)));
            }
            if let Some(v) = value {
                let v = finite(*v, "value")?;
                let n = st.channels.len();
                if *comp >= n {
                    return Err(EditError::NoComponent { stmt: *stmt, comp: *comp });
                }
                if k.value_spans.len() == n {
                    let (a, b) = k.value_spans[*comp];
                    edits.push((a, b, number(v)));
                } else if let (Some(first), Some(last)) =
                    (k.value_spans.first(), k.value_spans.last())
                {
                    let mut vals: Vec<f64> = k.values.iter().map(|x| x.unwrap_or(0.0)).collect();
                    vals[*comp] = v;
                    edits.push((first.0, last.1, values_text(&vals)));
                }
            }
            Ok(splice(text, edits))
        }
        KeyEdit::Delete { stmt, key } => {
            let st = get(*stmt)?;
            key_of(st, *key)?;
            let (a, b) = if st.keys.len() == 1 {
                statement_removal(text, st)
            } else {
                key_removal(st, *key)
            };
            Ok(splice(text, vec![(a, b, String::new())]))
        }
        KeyEdit::Interp { stmt, key, name } => {
            if !INTERPOLATIONS.contains(&name.as_str()) {
                return Err(EditError::BadInterpolation(name.clone()));
            }
            let st = get(*stmt)?;
            let whole = match key {
                None => true,
                Some(k) => {
                    key_of(st, *k)?;
                    st.keys.len() == 1
                }
            };
            if whole {
                let e = match st.interp_span {
                    Some((a, b)) => (a, b, name.clone()),
                    None => {
                        let end = st.keys.last().map_or(st.span.1, |k| k.end);
                        (end, end, format!(" interp {name}"))
                    }
                };
                return Ok(splice(text, vec![e]));
            }
            let k = key.unwrap_or(0);
            let kk = &st.keys[k];
            let vals = match kk.values_span {
                (a, b) if a < b => &text[a..b],
                _ => "0",
            };
            let line = format!(
                "\nkey {} {} at {} interp {name}",
                &text[st.target_span.0..st.target_span.1],
                vals,
                // The frame with the key's own clauses (handles, ease).
                &text[kk.frame_span.0..kk.end]
            );
            let (a, b) = key_removal(st, k);
            Ok(splice(text, vec![(a, b, String::new()), (st.span.1, st.span.1, line)]))
        }
        KeyEdit::Handle { stmt, key, comp, side, t, v } => {
            let st = get(*stmt)?;
            let k = key_of(st, *key)?;
            let (t, v) = (finite(*t, "handle frame")?, finite(*v, "handle value")?);
            let ck = current_key(&stmts, st, *key, *comp)?;
            let sh = k.shape(*comp);
            let p = ck.point();
            let mut off = [ck.handle_left - p, ck.handle_right - p];
            let mut types = [sh.left, sh.right];
            let (moved, other) = match side {
                Side::Left => (0, 1),
                Side::Right => (1, 0),
            };
            // Blender's rules for a handle moved by hand.
            let auto_like = |h: HandleType| {
                !matches!(h, HandleType::Free | HandleType::Aligned | HandleType::Vector)
            };
            if auto_like(types[moved]) {
                types[moved] = HandleType::Aligned;
                if auto_like(types[other]) {
                    types[other] = HandleType::Aligned;
                }
            } else if types[moved] == HandleType::Vector {
                types[moved] = HandleType::Free;
            }
            let mut d = DVec2::new(t, v) - p;
            d.x = if moved == 0 { d.x.min(0.0) } else { d.x.max(0.0) };
            off[moved] = d.map(round12);
            if types == [HandleType::Aligned; 2] {
                let (lm, lo) = (d.length(), off[other].length());
                if lm > 0.0 {
                    off[other] = (-d * (lo / lm)).map(round12);
                }
            }
            Ok(splice(text, handle_edits(st, k, *comp, types, Some(off))))
        }
        KeyEdit::HandleType { stmt, key, comp, name } => {
            let Some(h) = script::handle_type(name) else {
                return Err(EditError::BadHandleType(name.clone()));
            };
            let st = get(*stmt)?;
            let k = key_of(st, *key)?;
            let ck = current_key(&stmts, st, *key, *comp)?;
            let p = ck.point();
            let off = [(ck.handle_left - p).map(round12), (ck.handle_right - p).map(round12)];
            let off = matches!(h, HandleType::Free | HandleType::Aligned).then_some(off);
            Ok(splice(text, handle_edits(st, k, *comp, [h, h], off)))
        }
        KeyEdit::Ease { stmt, key, ease } => {
            let st = get(*stmt)?;
            let k = key_of(st, *key)?;
            if !st.editable {
                return Err(EditError::NotEditable { stmt: *stmt, key: *key });
            }
            let edit = match (ease, &k.ease) {
                (Some((family, mode)), old) => {
                    if script::ease_family(family).is_none()
                        || !matches!(mode.as_str(), "in" | "out" | "inout")
                    {
                        return Err(EditError::BadEasing(format!("{family} {mode}")));
                    }
                    // The family's parameters stay when the family does.
                    let args = match old {
                        Some(c) if c.family == *family => c.args_text.as_str(),
                        _ => "",
                    };
                    let clause = format!("ease {family}{args} {mode}");
                    match old {
                        Some(c) => (c.span.0, c.span.1, clause),
                        None => (k.end, k.end, format!(" {clause}")),
                    }
                }
                (None, Some(c)) => (clause_removal(text, c.span), c.span.1, String::new()),
                (None, None) => return Ok(text.to_string()),
            };
            Ok(splice(text, vec![edit]))
        }
        KeyEdit::Extrapolate { stmt, pre, post } => {
            let st = get(*stmt)?;
            // A side whose mode stays keeps its number as written (`cycle 3`, `sloped 0.5`).
            let side = |n: &String, written: Option<(&String, &String)>| match written {
                Some((name, text)) if name == n => Ok(text.clone()),
                _ if script::extrapolation(n).is_some() => Ok(n.clone()),
                _ => Err(EditError::BadExtrapolation(n.clone())),
            };
            let x = st.extrapolate.as_ref();
            let pre = side(pre, x.map(|x| (&x.pre, &x.pre_text)))?;
            let post = side(post, x.map(|x| (&x.post, &x.post_text)))?;
            let clause = match (pre.as_str(), post.as_str()) {
                ("constant", "constant") => None,
                (a, b) if a == b => Some(format!("extrapolate {a}")),
                ("constant", b) => Some(format!("extrapolate post {b}")),
                (a, "constant") => Some(format!("extrapolate pre {a}")),
                (a, b) => Some(format!("extrapolate pre {a} post {b}")),
            };
            let edit_of = |s: &KeyStatement| match (&clause, &s.extrapolate) {
                (Some(c), Some(x)) => Some((x.span.0, x.span.1, c.clone())),
                (Some(c), None) => Some((s.span.1, s.span.1, format!(" {c}"))),
                (None, Some(x)) => Some((clause_removal(text, x.span), x.span.1, String::new())),
                (None, None) => None,
            };
            let mut edits: Vec<_> = edit_of(st).into_iter().collect();
            // The other statements of these channels that give an extrapolation.
            for o in &stmts {
                if o.index != st.index
                    && o.extrapolate.is_some()
                    && o.channels.iter().any(|c| st.channels.contains(c))
                {
                    edits.extend(edit_of(o));
                }
            }
            Ok(splice(text, edits))
        }
        KeyEdit::Add { channel, frame, value } => {
            let f = finite(*frame, "frame")?;
            let v = finite(*value, "value")?;
            let Some(cid) = scene.channel(channel) else {
                return Err(EditError::NoChannel(channel.clone()));
            };
            let cname = &scene.channels[cid.index()].name;
            let st = stmts.iter().find(|s| s.editable && s.channels.iter().any(|c| c == cname));
            match st {
                Some(st) => {
                    let vals: Vec<f64> = st
                        .channels
                        .iter()
                        .map(|c| if c == cname { v } else { value_at(c, f) })
                        .collect();
                    let end = st.keys.last().map_or(st.span.1, |k| k.end);
                    Ok(splice(
                        text,
                        vec![(end, end, format!(", {} at {}", values_text(&vals), number(f)))],
                    ))
                }
                None => {
                    let sep = if text.is_empty() || text.ends_with('\n') { "" } else { "\n" };
                    Ok(format!("{text}{sep}key {cname} {} at {}\n", number(v), number(f)))
                }
            }
        }
    }
}

/// Moves control point `point` of lattice `node` by `delta`: the node's `p_I_J_K: (x, y, z)`
/// argument gets the sum (its vector's text replaced), or `, p_I_J_K: (dx, dy, dz)` is
/// written after the last argument. `I J K` come from the point's index and the node's
/// resolution (`"3x3x3"`, its third argument, or `"2x2x2"`).
fn lattice_point(
    text: &str,
    node: &str,
    point: usize,
    delta: [f64; 3],
) -> Result<String, EditError> {
    let node = node.rsplit_once('.').map_or(node, |(_, n)| n);
    let (items, lets) = parse_with_lets(text)?;
    let Some(args) = items.iter().find_map(|it| match it {
        Item::Node(n, ty, args, _) if n.name == node && ty.name == "lattice" => Some(args),
        _ => None,
    }) else {
        return Err(EditError::NoLattice(node.to_string()));
    };
    for d in delta {
        finite(d, "control point displacement")?;
    }
    let positional: Vec<&Expr> =
        args.iter().filter(|a| !matches!(a.kind, ExprKind::Named(..))).collect();
    let res = match positional.get(2).map(|e| &e.kind) {
        Some(ExprKind::Str(r)) => r.clone(),
        _ => "2x2x2".to_string(),
    };
    let dims: Vec<usize> = res.split('x').filter_map(|d| d.trim().parse().ok()).collect();
    let no = || EditError::NoControlPoint { node: node.to_string(), point };
    let [nx, ny, nz] = dims.as_slice() else { return Err(no()) };
    if point >= nx * ny * nz {
        return Err(no());
    }
    let (i, j, k) = (point % nx, (point / nx) % ny, point / (nx * ny));
    let name = format!("p_{i}_{j}_{k}");
    let vec = |v: [f64; 3]| format!("({}, {}, {})", number(v[0]), number(v[1]), number(v[2]));
    let moved = |v: [f64; 3]| [0, 1, 2].map(|c| round12(v[c] + delta[c]));
    let written = args.iter().find_map(|a| match &a.kind {
        ExprKind::Named(n, v) if n.name == name.as_str() => Some(v),
        _ => None,
    });
    let edit = match written {
        Some(v) => {
            let old = match &v.kind {
                ExprKind::Vector(c) if c.len() == 3 => {
                    let c: Option<Vec<f64>> = c.iter().map(|x| const_eval(x, &lets)).collect();
                    c.map(|c| [c[0], c[1], c[2]])
                }
                _ => None,
            };
            let old = old.ok_or_else(|| EditError::NotConstantOffset(name.clone()))?;
            let (a, b) = sp(v);
            (a, b, vec(moved(old)))
        }
        None => {
            let end = args.last().map_or(0, |a| sp(a).1);
            (end, end, format!(", {name}: {}", vec(moved([0.0; 3]))))
        }
    };
    Ok(splice(text, vec![edit]))
}

/// The start of the range removing a clause at `span`: the clause and the blanks before it.
fn clause_removal(text: &str, span: (usize, usize)) -> usize {
    span.0 - (text[..span.0].len() - text[..span.0].trim_end_matches([' ', '\t']).len())
}

/// `x` to 12 significant digits (the offsets written for a drag stay short).
fn round12(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return 0.0;
    }
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// Channel `comp` of key `key` of `st` with its handles as the compiler computes them (for an
/// editable Bézier key).
fn current_key(
    stmts: &[KeyStatement],
    st: &KeyStatement,
    key: usize,
    comp: usize,
) -> Result<curves::Key, EditError> {
    let not = EditError::NotEditable { stmt: st.index, key };
    let Some(channel) = st.channels.get(comp) else {
        return Err(EditError::NoComponent { stmt: st.index, comp });
    };
    if !st.editable {
        return Err(not);
    }
    let frame = st.keys[key].frame.ok_or(not.clone())?;
    let ch = channel_curve(stmts, channel).ok_or(not.clone())?;
    ch.keys().iter().find(|k| k.time == frame).copied().ok_or(not)
}

/// The text edits that give channel `comp` of key `k` the handle types, with offsets when
/// `off` is given (a computed type without them).
///
/// The part edited is the channel's own part when written, else (on a one-channel key) the
/// shared part: its offset and type terms are rewritten when it has offsets, the whole part
/// otherwise. Without such a part, a new one is written: on a key of several channels a
/// channel part (` y …`) appended to the clause, or a clause (` handles …`, ` handles y …`)
/// inserted after the frame.
fn handle_edits(
    st: &KeyStatement,
    k: &StmtKey,
    comp: usize,
    types: [HandleType; 2],
    off: Option<[DVec2; 2]>,
) -> Vec<(usize, usize, String)> {
    let name = |h: HandleType| h.name().to_ascii_lowercase();
    let names: Vec<String> = if types == [HandleType::Free; 2] && off.is_some() {
        Vec::new()
    } else if types[0] == types[1] {
        vec![name(types[0])]
    } else {
        vec![name(types[0]), name(types[1])]
    };
    let offset = |d: DVec2| format!("({}, {})", number(d.x), number(d.y));
    // The text of a part: the types, then the offsets.
    let body = || {
        let mut parts = names.clone();
        if let Some(o) = off {
            parts.extend(o.map(offset));
        }
        parts.join(" ")
    };
    let several = st.channels.len() > 1;
    let axis = st.axes.get(comp).cloned().unwrap_or_default();
    let (part, prefix) = match &k.handles {
        Some(h) => match h.part_of(comp) {
            Some(p) => (Some(p), format!("{axis} ")),
            None if !several => (h.shared.as_ref(), String::new()),
            None => (None, format!("{axis} ")),
        },
        None => (None, if several { format!("{axis} ") } else { String::new() }),
    };
    let Some(p) = part else {
        return match &k.handles {
            Some(h) => vec![(h.span.1, h.span.1, format!(" {prefix}{}", body()))],
            None => vec![(k.frame_span.1, k.frame_span.1, format!(" handles {prefix}{}", body()))],
        };
    };
    let (Some(os), Some(off)) = (p.offset_spans, off) else {
        return vec![(p.span.0, p.span.1, format!("{prefix}{}", body()))];
    };
    let mut edits = vec![(os[0].0, os[0].1, offset(off[0])), (os[1].0, os[1].1, offset(off[1]))];
    // The types, only when they read differently.
    let same = match (p.types.as_slice(), names.as_slice()) {
        (a, b) if a == b => true,
        ([a, b], [c]) => a == c && b == c,
        _ => false,
    };
    if !same {
        match (p.type_spans.first(), p.type_spans.last()) {
            (Some(a), Some(b)) if !names.is_empty() => edits.push((a.0, b.1, names.join(" "))),
            (Some(a), Some(_)) => edits.push((a.0, os[0].0, String::new())),
            _ => edits.push((os[0].0, os[0].0, format!("{} ", names.join(" ")))),
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(text: &str) -> Scene {
        script::load("t.inb", text, &scene::NoAssets).unwrap().scene
    }

    fn eval(text: &str, ch: &str, f: f64) -> f64 {
        let s = scene(text);
        let id = s.channel(ch).unwrap();
        scene::Evaluator::new(s).evaluate(f).unwrap().value(id)
    }

    const SRC: &str = "# a door\nobject door   # the door\nobject lid\nlet top = 2\n\nkey door.tx 0 at 1, top at 11,   5 at 21 interp smooth  # three keys\nkey lid.position (1, 2, 3) at 1, 4 at 9\n";

    #[test]
    fn lists_keys_with_channels() {
        let s = scene(SRC);
        let st = key_statements(SRC, &s).unwrap();
        assert_eq!(st.len(), 2);
        assert_eq!(st[0].channels, ["door.tx"]);
        assert_eq!(st[0].keys[1].values, [Some(2.0)]);
        assert_eq!(st[0].interp, "smooth");
        assert_eq!(st[1].channels, ["lid.tx", "lid.ty", "lid.tz"]);
        assert_eq!(st[1].keys[1].values, [Some(4.0); 3]);
        assert!(st.iter().all(|s| s.editable));
    }

    #[test]
    fn move_rewrites_only_the_numbers() {
        let s = scene(SRC);
        let e = KeyEdit::Move { stmt: 0, key: 1, comp: 0, frame: Some(12.0), value: Some(2.5) };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("top at 11", "2.5 at 12"));
        // The shared value of a vector key expands so the other channels keep theirs.
        let e = KeyEdit::Move { stmt: 1, key: 1, comp: 1, frame: None, value: Some(-7.0) };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("4 at 9", "(4, -7, 4) at 9"));
        assert_eq!(eval(&out, "lid.ty", 9.0), -7.0);
        assert_eq!(eval(&out, "lid.tz", 9.0), 4.0);
    }

    #[test]
    fn delete_and_add_round_trip() {
        let s = scene(SRC);
        let out = apply(SRC, &s, &KeyEdit::Delete { stmt: 0, key: 0 }, &|_, _| 0.0).unwrap();
        assert_eq!(out, SRC.replace("0 at 1, top at 11", "top at 11"));
        let out2 = apply(SRC, &s, &KeyEdit::Delete { stmt: 0, key: 2 }, &|_, _| 0.0).unwrap();
        assert_eq!(out2, SRC.replace(",   5 at 21", ""));
        let s2 = scene(&out2);
        let add = KeyEdit::Add { channel: "door.translateX".into(), frame: 21.0, value: 5.0 };
        let out3 = apply(&out2, &s2, &add, &|_, _| 0.0).unwrap();
        assert_eq!(out3, SRC.replace(",   5 at 21", ", 5 at 21"));
        // Deleting the only key removes the statement's line.
        let one = "object a\nkey a.tx 3 at 1\nkey a.ty 1 at 1, 2 at 2\n";
        let out =
            apply(one, &scene(one), &KeyEdit::Delete { stmt: 0, key: 0 }, &|_, _| 0.0).unwrap();
        assert_eq!(out, "object a\nkey a.ty 1 at 1, 2 at 2\n");
    }

    #[test]
    fn interpolation_of_one_key_splits_the_statement() {
        let s = scene(SRC);
        let e = KeyEdit::Interp { stmt: 0, key: Some(1), name: "step".into() };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out.contains("key door.tx 0 at 1,   5 at 21 interp smooth\nkey door.tx top at 11 interp step  # three keys"), "{out}");
        // Frame 11 starts a held segment now: the value holds until frame 21.
        assert_eq!(eval(&out, "door.tx", 15.0), 2.0);
        let e = KeyEdit::Interp { stmt: 1, key: None, name: "smooth".into() };
        let out = apply(SRC, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out.ends_with("4 at 9 interp smooth\n"));
        let bad = KeyEdit::Interp { stmt: 1, key: None, name: "wobble".into() };
        assert!(matches!(apply(SRC, &s, &bad, &|_, _| 0.0), Err(EditError::BadInterpolation(_))));
    }

    /// Setting, changing and removing a key's easing writes only its `ease` clause; the
    /// evaluator then gives Penner's closed form.
    #[test]
    fn easing_edits_are_lossless_and_take_effect() {
        let src = "# eased\nobject a  # note\nlet w = 10\n\nkey a.tx 0 at 0 handles auto,   w at 10 ,  0 at 20   # keys\nkey a.ty 0 at 0, 1 at 4\n";
        let set = |text: &str, key, ease: Option<(&str, &str)>| {
            let e = KeyEdit::Ease {
                stmt: 0,
                key,
                ease: ease.map(|(f, m)| (f.to_string(), m.to_string())),
            };
            apply(text, &scene(text), &e, &|_, _| 0.0).unwrap()
        };
        // Inserted after the key's other clauses.
        let out = set(src, 0, Some(("quad", "in")));
        assert_eq!(out, src.replace("0 at 0 handles auto,", "0 at 0 handles auto ease quad in,"));
        assert_eq!(eval(&out, "a.tx", 5.0), 2.5);
        let out = set(&out, 1, Some(("cubic", "out")));
        assert_eq!(
            out,
            src.replace("0 at 0 handles auto,", "0 at 0 handles auto ease quad in,")
                .replace("w at 10 ,", "w at 10 ease cubic out ,")
        );
        assert!((eval(&out, "a.tx", 15.0) - 10.0 * 0.125).abs() < 1e-12);
        // Rewritten in place, then removed with its blank.
        let out = set(&out, 0, Some(("sine", "inout")));
        assert!(out.contains("0 at 0 handles auto ease sine inout,"), "{out}");
        let u: f64 = 0.3;
        let want = 10.0 * (1.0 - (std::f64::consts::PI * u).cos()) / 2.0;
        assert!((eval(&out, "a.tx", 3.0) - want).abs() < 1e-12);
        let out = set(&set(&out, 0, None), 1, None);
        assert_eq!(out, src);
        // A written mode-less clause is rewritten whole.
        let t = "object a\nkey a.tx 0 at 0 ease back, 1 at 4\n";
        assert_eq!(set(t, 0, Some(("back", "out"))), t.replace("ease back", "ease back out"));
        let bad = KeyEdit::Ease { stmt: 0, key: 0, ease: Some(("linear".into(), "in".into())) };
        assert!(matches!(apply(t, &scene(t), &bad, &|_, _| 0.0), Err(EditError::BadEasing(_))));
        // The editor's curve of the channel is the compiler's.
        let out = set(src, 0, Some(("bounce", "out")));
        let st = key_statements(&out, &scene(&out)).unwrap();
        let ch = channel_curve(&st, "a.tx").unwrap();
        for i in 0..=80 {
            let f = i as f64 * 0.25;
            assert_eq!(ch.eval(f), eval(&out, "a.tx", f), "frame {f}");
        }
    }

    /// Setting a statement's extrapolation writes only its `extrapolate` clause (and the
    /// clauses of the channel's other statements that have one).
    #[test]
    fn extrapolation_edits_are_lossless_and_take_effect() {
        let src = "object a # x\nkey a.tx 0 at 0, 10 at 10 interp linear  # ramp\nkey a.tx 20 at 30 extrapolate post linear\nkey a.ty 0 at 0, 4 at 4\n";
        let set = |text: &str, stmt, pre: &str, post: &str| {
            let e = KeyEdit::Extrapolate { stmt, pre: pre.into(), post: post.into() };
            apply(text, &scene(text), &e, &|_, _| 0.0).unwrap()
        };
        let out = set(src, 2, "constant", "cycle");
        assert_eq!(out, src.replace("4 at 4\n", "4 at 4 extrapolate post cycle\n"));
        assert_eq!(eval(&out, "a.ty", 9.0), 1.0);
        let out = set(&out, 2, "oscillate", "oscillate");
        assert_eq!(out, src.replace("4 at 4\n", "4 at 4 extrapolate oscillate\n"));
        assert_eq!(eval(&out, "a.ty", 5.0), 3.0);
        assert_eq!(set(&out, 2, "constant", "constant"), src);
        // a.tx: the clause of the other statement is rewritten too (one curve).
        let out = set(src, 0, "constant", "cycle_offset");
        assert_eq!(
            out,
            src.replace("interp linear  #", "interp linear extrapolate post cycle_offset  #")
                .replace("extrapolate post linear", "extrapolate post cycle_offset")
        );
        assert_eq!(eval(&out, "a.tx", 35.0), 25.0);
        let out = set(src, 1, "linear", "constant");
        assert_eq!(out, src.replace("extrapolate post linear", "extrapolate pre linear"));
        let bad = KeyEdit::Extrapolate { stmt: 0, pre: "cyclic".into(), post: "constant".into() };
        assert!(matches!(
            apply(src, &scene(src), &bad, &|_, _| 0.0),
            Err(EditError::BadExtrapolation(_))
        ));
    }

    /// Edits at the end of a key list go after the last key's clauses.
    /// Ease parameters and extrapolation numbers: the editor's curve is the compiler's, and
    /// panel edits keep the numbers of what they do not change.
    #[test]
    fn parameters_and_counts_survive_panel_edits() {
        let src = "object a\nkey a.tx 0 at 0 ease back(3) in, 10 at 10 ease elastic(12, 2.5) out, 4 at 20 extrapolate pre sloped -0.5 post cycle_offset 2  # note\n";
        let s = scene(src);
        let st = key_statements(src, &s).unwrap();
        let curve = channel_curve(&st, "a.tx").unwrap();
        for i in 0..=140 {
            let f = -15.0 + i as f64 * 0.5;
            assert_eq!(eval(src, "a.tx", f), curve.eval(f), "frame {f}");
        }
        let run = |e: KeyEdit| apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let ease = |key: usize, f: &str, m: &str| KeyEdit::Ease {
            stmt: 0,
            key,
            ease: Some((f.to_string(), m.to_string())),
        };
        assert_eq!(run(ease(0, "back", "out")), src.replace("back(3) in", "back(3) out"));
        assert_eq!(run(ease(1, "quad", "in")), src.replace("elastic(12, 2.5) out", "quad in"));
        let ex = |pre: &str, post: &str| KeyEdit::Extrapolate {
            stmt: 0,
            pre: pre.to_string(),
            post: post.to_string(),
        };
        assert_eq!(
            run(ex("sloped", "oscillate")),
            src.replace("post cycle_offset 2", "post oscillate")
        );
        assert_eq!(
            run(ex("constant", "cycle_offset")),
            src.replace("pre sloped -0.5 post cycle_offset 2", "post cycle_offset 2")
        );
        // `sloped` needs its slope: only a side that is already sloped can stay so.
        assert_eq!(
            apply(src, &s, &ex("cycle", "sloped"), &|_, _| 0.0),
            Err(EditError::BadExtrapolation("sloped".into()))
        );
    }

    /// A lattice's control point moved: its offset argument added or rewritten, the cage
    /// point where the rest grid plus the offset puts it, the rest of the text unchanged.
    #[test]
    fn lattice_points_move_losslessly() {
        let src = "# lattice\nnode s = icosphere(radius: 1, detail: 1)\nlet h = 0.25\n\
                   node lat = lattice(s, \"bernstein\", \"2x3x2\", min: (-1, -1, -1), max: (1, 2, 1), p_1_2_1: (0, h, 0))  # cage\n\
                   object blob { geometry lat }\n";
        let registry = nodes::registry();
        let cage_point = |text: &str, n: usize| -> [f64; 3] {
            let l = script::load_with("t.inb", text, &scene::NoAssets, &registry).unwrap();
            let mut ev = scene::Evaluator::new(l.scene);
            let f = ev.evaluate(1.0).unwrap();
            let (_, scene::Value::Lines(c)) =
                f.outputs.iter().find(|(k, _)| k == "blob.lat").unwrap()
            else {
                panic!("no cage")
            };
            let p = c.points[n];
            [p.x, p.y, p.z]
        };
        let run = |text: &str, point: usize, delta: [f64; 3]| {
            let s = script::load_with("t.inb", text, &scene::NoAssets, &registry).unwrap().scene;
            let e = KeyEdit::LatticePoint { node: "blob.lat".into(), point, delta };
            apply(text, &s, &e, &|_, _| 0.0)
        };
        // Point 0 = (0, 0, 0): added, at the rest corner plus the offset.
        let out = run(src, 0, [0.5, -0.25, 0.0]).unwrap();
        assert_eq!(out, src.replace("(0, h, 0))", "(0, h, 0), p_0_0_0: (0.5, -0.25, 0))"));
        assert_eq!(cage_point(&out, 0), [-0.5, -1.25, -1.0]);
        // Point 11 = (1, 2, 1): the written (0, h, 0) plus the displacement; rest (1, 2, 1).
        let out = run(src, 11, [0.0, 0.5, 1.0]).unwrap();
        assert_eq!(out, src.replace("(0, h, 0))", "(0, 0.75, 1))"));
        assert_eq!(cage_point(&out, 11), [1.0, 2.75, 2.0]);
        // Point 3 = (1, 1, 0): rest (1, 0.5, -1).
        let out = run(src, 3, [-1.0, 0.0, 0.0]).unwrap();
        assert_eq!(cage_point(&out, 3), [0.0, 0.5, -1.0]);
        assert_eq!(
            run(src, 12, [0.0; 3]),
            Err(EditError::NoControlPoint { node: "lat".into(), point: 12 })
        );
        assert_eq!(
            run(src, 0, [f64::NAN, 0.0, 0.0]),
            Err(EditError::NotFinite("control point displacement"))
        );
        let e = KeyEdit::LatticePoint { node: "blob.s".into(), point: 0, delta: [0.0; 3] };
        let s = script::load_with("t.inb", src, &scene::NoAssets, &registry).unwrap().scene;
        assert_eq!(apply(src, &s, &e, &|_, _| 0.0), Err(EditError::NoLattice("s".into())));
        // An animated offset is the script's.
        let anim = src.replace("(0, h, 0)", "(0, 0.1 * frame, 0)");
        assert_eq!(run(&anim, 11, [0.0; 3]), Err(EditError::NotConstantOffset("p_1_2_1".into())));
    }

    #[test]
    fn list_edits_keep_clauses_with_their_keys() {
        let src = "object a\nkey a.tx 0 at 0 ease quad in, 1 at 4 handles vector ease sine out, 3 at 9 ease cubic\n";
        let s = scene(src);
        let e = KeyEdit::Interp { stmt: 0, key: None, name: "smooth".into() };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, src.replace("ease cubic\n", "ease cubic interp smooth\n"));
        let e = KeyEdit::Add { channel: "a.tx".into(), frame: 12.0, value: 2.0 };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, src.replace("ease cubic\n", "ease cubic, 2 at 12\n"));
        let out = apply(src, &s, &KeyEdit::Delete { stmt: 0, key: 1 }, &|_, _| 0.0).unwrap();
        assert_eq!(out, src.replace(", 1 at 4 handles vector ease sine out", ""));
        let e = KeyEdit::Interp { stmt: 0, key: Some(1), name: "linear".into() };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert!(
            out.ends_with("\nkey a.tx 1 at 4 handles vector ease sine out interp linear\n"),
            "{out}"
        );
        let _ = scene(&out);
    }

    /// Every key of a scene with comments, `let`s, vector and ANIMA forms moved to a new
    /// frame and value: the evaluator then reports the value at the frame, and the text
    /// differs from the original only inside the key's two terms.
    #[test]
    fn every_move_is_lossless_and_takes_effect() {
        let src = "# header comment\nobject a  # trailing\nobject b\nlet h = 3\n\n\
                   key a.tx 0 at 1,   h*2 at 10 , -1 at 20   # spaced\n\
                   key position b 1 2 3 at frame 1, 4 5 6 at frame 30 interp smooth\n\
                   key b.rz 90 at 5\n";
        let s = scene(src);
        let stmts = key_statements(src, &s).unwrap();
        for st in &stmts {
            for (ki, k) in st.keys.iter().enumerate() {
                for comp in 0..st.channels.len() {
                    let (frame, value) = (
                        k.frame.unwrap() + 0.0 + 2.0 * (ki as f64 + 1.0) - 1.0,
                        -7.25 + comp as f64,
                    );
                    // Keep frames distinct from the statement's other keys.
                    let frame = if st.keys.iter().any(|o| o.frame == Some(frame)) {
                        frame + 0.5
                    } else {
                        frame
                    };
                    let e = KeyEdit::Move {
                        stmt: st.index,
                        key: ki,
                        comp,
                        frame: Some(frame),
                        value: Some(value),
                    };
                    let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
                    assert_eq!(eval(&out, &st.channels[comp], frame), value, "{out}");
                    // Outside the edited terms the bytes are the same.
                    let first = k.value_spans.first().unwrap().0.min(k.frame_span.0);
                    let last = k.frame_span.1.max(k.value_spans.last().unwrap().1);
                    assert_eq!(&out[..first], &src[..first]);
                    let tail = src.len() - last;
                    assert_eq!(&out[out.len() - tail..], &src[last..]);
                }
            }
        }
    }

    /// An edit of key `k` of `src` left the bytes outside the key's terms and clause (from
    /// its first value term to the end of its `handles` clause, or of its frame) unchanged.
    fn assert_same_outside_key(src: &str, out: &str, k: &StmtKey) {
        let first = k.values_span.0;
        let last = k.handles.as_ref().map_or(k.frame_span.1, |h| h.span.1);
        assert_eq!(&out[..first], &src[..first], "{out}");
        let tail = src.len() - last;
        assert_eq!(&out[out.len() - tail..], &src[last..], "{out}");
    }

    /// The computed handles of the key at `frame` of `ch` in the scene of `text`.
    fn handles_at(text: &str, ch: &str, frame: f64) -> (DVec2, DVec2, HandleType, HandleType) {
        let s = scene(text);
        let st = key_statements(text, &s).unwrap();
        let c =
            channel_curve(&st, ch).unwrap_or_else(|| panic!("no curve {ch} in\n{text}\n{st:?}"));
        let k = c.keys().iter().find(|k| k.time == frame).unwrap();
        (k.handle_left, k.handle_right, k.handle_left_type, k.handle_right_type)
    }

    /// Every handle of every one-channel key form (no clause, types only, offsets only, one
    /// type with offsets, two types with offsets, `let` names in offsets) dragged: the
    /// handle is where it was dropped once the scene is recompiled, an aligned partner stays
    /// collinear, the evaluator's values are the curves crate's on those keys, and the text
    /// differs from the original only between the key's first term and the end of its
    /// clause (or frame).
    #[test]
    fn every_handle_drag_is_lossless_and_takes_effect() {
        let src = "# handles\nobject a  # trailing\nlet w = 2\n\n\
                   key a.tx 0 at 1,   4 at 10 handles auto , 1 at 20 handles (-w, 1) (3, 0.5)   # spaced\n\
                   key a.ty 0 at 1 handles vector, 2 at 8 handles aligned (-1, -1) (2, 2), \
                   1 at 15 handles vector free (0, 0) (1, 1), -1 at 22 handles flat interp smooth\n\
                   key a.tx 3 at 30\n";
        let s = scene(src);
        let stmts = key_statements(src, &s).unwrap();
        let mut n = 0;
        for st in &stmts {
            let ch = &st.channels[0];
            for (ki, k) in st.keys.iter().enumerate() {
                let (f, v) = (k.frame.unwrap(), k.values[0].unwrap());
                for (side, dir) in [(Side::Left, -1.0), (Side::Right, 1.0)] {
                    let to = DVec2::new(f + dir * 2.5, v + 1.25 * dir);
                    let e = KeyEdit::Handle {
                        stmt: st.index,
                        key: ki,
                        comp: 0,
                        side,
                        t: to.x,
                        v: to.y,
                    };
                    let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
                    let (hl, hr, tl, tr) = handles_at(&out, ch, f);
                    let (got, other) = if dir < 0.0 { (hl, hr) } else { (hr, hl) };
                    assert!((got - to).length() < 1e-9, "{got} vs {to}\n{out}");
                    if tl == HandleType::Aligned && tr == HandleType::Aligned {
                        let p = DVec2::new(f, v);
                        assert!((got - p).perp_dot(other - p).abs() < 1e-9, "collinear\n{out}");
                    }
                    // The evaluator runs the same curve.
                    let curve =
                        channel_curve(&key_statements(&out, &scene(&out)).unwrap(), ch).unwrap();
                    for i in 0..=40 {
                        let t = i as f64 * 0.8;
                        assert_eq!(eval(&out, ch, t), curve.eval(t), "{ch} at {t}\n{out}");
                    }
                    assert_same_outside_key(src, &out, k);
                    n += 1;
                }
            }
        }
        assert_eq!(n, 16);
    }

    /// Every handle of every channel of vector keys (no clause, a shared part with channel
    /// parts, only channel parts, rotation axes, `let` names) dragged: that channel's handle
    /// is where it was dropped, every other channel's handles are what they were, the
    /// evaluator runs the curves crate's curve, and the text differs from the original only
    /// between the key's first term and the end of its clause (or frame).
    #[test]
    fn every_channel_handle_drag_is_lossless_and_takes_effect() {
        let src = "# vector keys\nobject b  # trailing\nlet w = 2\n\n\
                   key b.position (0, 0, 0) at 1,   (4, 2, 1) at 10 handles auto z vector , \
                   (1, 1, 1) at 20 handles y (-w, 1) (3, 0.5)   interp smooth # spaced\n\
                   key b.rotation [z, x] (0, 10) at 1 handles x aligned (-1, 2) (2, -3), (90, 0) at 9 interp smooth\n";
        let s = scene(src);
        let stmts = key_statements(src, &s).unwrap();
        let mut n = 0;
        for st in &stmts {
            for (ki, k) in st.keys.iter().enumerate() {
                let f = k.frame.unwrap();
                for (comp, ch) in st.channels.iter().enumerate() {
                    let v = k.values[comp].unwrap();
                    for (side, dir) in [(Side::Left, -1.0), (Side::Right, 1.0)] {
                        let to = DVec2::new(f + dir * 2.5, v + 1.25 * dir);
                        let e = KeyEdit::Handle {
                            stmt: st.index,
                            key: ki,
                            comp,
                            side,
                            t: to.x,
                            v: to.y,
                        };
                        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
                        let (hl, hr, _, _) = handles_at(&out, ch, f);
                        let got = if dir < 0.0 { hl } else { hr };
                        assert!((got - to).length() < 1e-9, "{ch}: {got} vs {to}\n{out}");
                        // The other channels of the scene keep their handles.
                        for o in &stmts {
                            for (oc, och) in o.channels.iter().enumerate() {
                                if och == ch {
                                    continue;
                                }
                                for ok in &o.keys {
                                    let of = ok.frame.unwrap();
                                    assert_eq!(
                                        handles_at(&out, och, of),
                                        handles_at(src, och, of),
                                        "{och} at {of} (comp {oc}) after dragging {ch}\n{out}"
                                    );
                                }
                            }
                        }
                        let curve = channel_curve(&key_statements(&out, &scene(&out)).unwrap(), ch)
                            .unwrap();
                        // From the first key on (before it, the rest value).
                        for i in 0..=30 {
                            let t = 1.0 + i as f64 * 0.7;
                            assert_eq!(eval(&out, ch, t), curve.eval(t), "{ch} at {t}\n{out}");
                        }
                        assert_same_outside_key(src, &out, k);
                        n += 1;
                    }
                }
            }
        }
        assert_eq!(n, 2 * 3 * 3 + 2 * 2 * 2);
    }

    #[test]
    fn channel_parts_are_written_and_rewritten_in_place() {
        let src = "object b\nkey b.position 0 at 1, (4, 2, 1) at 10 handles auto z vector, 0 at 20 interp smooth\n";
        let s = scene(src);
        // ty of the middle key: its auto handles become aligned, in a part of its own.
        let e = KeyEdit::Handle { stmt: 0, key: 1, comp: 1, side: Side::Right, t: 12.0, v: 3.0 };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let (hl, _, tl, tr) = handles_at(src, "b.ty", 10.0);
        let l = (hl - DVec2::new(10.0, 2.0)).length() / 5f64.sqrt();
        let want = format!(
            "handles auto z vector y aligned ({}, {}) (2, 1), 0 at 20",
            number(round12(-2.0 * l)),
            number(round12(-l))
        );
        assert_eq!((tl, tr), (HandleType::Auto, HandleType::Auto));
        assert!(out.contains(&want), "{want}\n{out}");
        // The same handle again: only the offsets of that part change.
        let s2 = scene(&out);
        let e = KeyEdit::Handle { stmt: 0, key: 1, comp: 1, side: Side::Right, t: 13.0, v: 3.0 };
        let out2 = apply(&out, &s2, &e, &|_, _| 0.0).unwrap();
        assert!(out2.contains("y aligned (") && out2.contains(") (3, 1), 0 at 20"), "{out2}");
        assert_eq!(out2.matches("handles").count(), 1, "{out2}");
        // tz's vector handle becomes free in its own part; the shared part stays.
        let e = KeyEdit::Handle { stmt: 0, key: 1, comp: 2, side: Side::Left, t: 8.0, v: 0.5 };
        let out3 = apply(&out2, &scene(&out2), &e, &|_, _| 0.0).unwrap();
        assert!(out3.contains("handles auto z free vector (-2, -0.5) ("), "{out3}");
        // A key without a clause gets one naming the channel.
        let e = KeyEdit::Handle { stmt: 0, key: 0, comp: 0, side: Side::Right, t: 3.0, v: 1.0 };
        let out4 = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out4.starts_with("object b\nkey b.position 0 at 1 handles x aligned ("), "{out4}");
        assert!(
            out4.ends_with(
                ") (2, 1), (4, 2, 1) at 10 handles auto z vector, 0 at 20 interp smooth\n"
            ),
            "{out4}"
        );
        // Handle types of one channel: computed types replace the part, free and aligned
        // take the computed handles.
        let e = KeyEdit::HandleType { stmt: 0, key: 1, comp: 2, name: "flat".into() };
        let out5 = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out5, src.replace("z vector", "z flat"));
        let e = KeyEdit::HandleType { stmt: 0, key: 1, comp: 0, name: "flat".into() };
        let out6 = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out6, src.replace("z vector", "z vector x flat"));
        let e = KeyEdit::HandleType { stmt: 0, key: 1, comp: 2, name: "free".into() };
        let out7 = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let (a, b, ta, tb) = handles_at(&out7, "b.tz", 10.0);
        let (a0, b0, _, _) = handles_at(src, "b.tz", 10.0);
        assert_eq!((ta, tb), (HandleType::Free, HandleType::Free), "{out7}");
        assert!((a - a0).length() < 1e-9 && (b - b0).length() < 1e-9, "{out7}");
    }

    #[test]
    fn handle_drag_follows_blenders_type_rules() {
        let src = "object a\nkey a.tx 0 at 1, 4 at 10 handles vector, 0 at 20 interp smooth\n";
        let s = scene(src);
        // An auto-clamped key (no clause): both handles become aligned, the left one turned
        // to oppose the dragged one, keeping its length (3: the first key's flat handle
        // reaches a third of the way to the next key).
        let e = KeyEdit::Handle { stmt: 0, key: 0, comp: 0, side: Side::Right, t: 3.0, v: 2.0 };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let l = 3.0 / 2f64.sqrt();
        assert!(
            out.contains(&format!(
                "0 at 1 handles aligned ({}, {}) (2, 2), 4 at 10",
                number(round12(-l)),
                number(round12(-l))
            )),
            "{out}"
        );
        // A vector handle becomes free; the other stays vector.
        let e = KeyEdit::Handle { stmt: 0, key: 1, comp: 0, side: Side::Left, t: 8.0, v: 5.0 };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let (hl, hr, tl, tr) = handles_at(&out, "a.tx", 10.0);
        assert_eq!((tl, tr), (HandleType::Free, HandleType::Vector), "{out}");
        assert_eq!(hl, DVec2::new(8.0, 5.0));
        // The vector handle is still computed (unchanged by the drag).
        assert_eq!(hr, handles_at(src, "a.tx", 10.0).1);
        assert!(out.contains("4 at 10 handles free vector (-2, 1) ("), "{out}");
        // A left handle dragged past its key stays at the key's frame.
        let e = KeyEdit::Handle { stmt: 0, key: 2, comp: 0, side: Side::Left, t: 25.0, v: 1.0 };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert!(out.contains("0 at 20 handles aligned (0, 1) (0, -"), "{out}");
        // Type edits: free/aligned take the computed handles, the others drop the offsets.
        let e = KeyEdit::HandleType { stmt: 0, key: 1, comp: 0, name: "free".into() };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        let (hl0, hr0, _, _) = handles_at(src, "a.tx", 10.0);
        let (hl1, hr1, tl, tr) = handles_at(&out, "a.tx", 10.0);
        assert_eq!((tl, tr), (HandleType::Free, HandleType::Free), "{out}");
        assert!((hl1 - hl0).length() < 1e-9 && (hr1 - hr0).length() < 1e-9, "{out}");
        let e = KeyEdit::HandleType { stmt: 0, key: 1, comp: 0, name: "auto".into() };
        let out = apply(src, &s, &e, &|_, _| 0.0).unwrap();
        assert_eq!(out, src.replace("handles vector", "handles auto"));
        let bad = KeyEdit::HandleType { stmt: 0, key: 1, comp: 0, name: "wobbly".into() };
        assert!(matches!(apply(src, &s, &bad, &|_, _| 0.0), Err(EditError::BadHandleType(_))));
        // A channel the statement does not key.
        let e = KeyEdit::Handle { stmt: 0, key: 0, comp: 1, side: Side::Right, t: 3.0, v: 2.0 };
        assert_eq!(
            apply(src, &s, &e, &|_, _| 0.0),
            Err(EditError::NoComponent { stmt: 0, comp: 1 })
        );
    }

    #[test]
    fn numbers_read_back_exactly() {
        for v in [0.1, -2.5, 1.0 / 3.0, 1e-7, 12345.678] {
            let t = number(v);
            assert_eq!(t.parse::<f64>().unwrap(), v);
            assert!(!t.contains('e'));
        }
        assert_eq!(number(-0.0), "0");
    }
}
