//! The syntax tree of `.inb` files, with a span on every node.

use scene::Span;
use scene::expr::BinOp;

/// The text of a name: up to 22 bytes are stored inline (identifiers almost always fit), so
/// the parser does not allocate per identifier. Derefs to `str`.
#[derive(Clone)]
pub struct Name(NameRepr);

#[derive(Clone)]
enum NameRepr {
    Inline { len: u8, buf: [u8; 22] },
    Heap(Box<str>),
}

impl Name {
    /// The name as a string slice.
    pub fn as_str(&self) -> &str {
        match &self.0 {
            NameRepr::Inline { len, buf } => {
                // SAFETY: `buf[..len]` is a copy of a whole `&str` (see `From<&str>`), so it
                // is valid UTF-8.
                unsafe { std::str::from_utf8_unchecked(&buf[..*len as usize]) }
            }
            NameRepr::Heap(s) => s,
        }
    }
}

impl From<&str> for Name {
    fn from(s: &str) -> Name {
        if s.len() <= 22 {
            let mut buf = [0u8; 22];
            buf[..s.len()].copy_from_slice(s.as_bytes());
            Name(NameRepr::Inline { len: s.len() as u8, buf })
        } else {
            Name(NameRepr::Heap(s.into()))
        }
    }
}

impl From<String> for Name {
    fn from(s: String) -> Name {
        if s.len() <= 22 { Name::from(s.as_str()) } else { Name(NameRepr::Heap(s.into())) }
    }
}

impl From<Name> for String {
    fn from(n: Name) -> String {
        n.as_str().to_string()
    }
}

impl std::ops::Deref for Name {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl AsRef<str> for Name {
    fn as_ref(&self) -> &str {
        self.as_str()
    }
}

impl std::borrow::Borrow<str> for Name {
    fn borrow(&self) -> &str {
        self.as_str()
    }
}

impl PartialEq for Name {
    fn eq(&self, other: &Name) -> bool {
        self.as_str() == other.as_str()
    }
}

impl Eq for Name {}

impl std::hash::Hash for Name {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.as_str().hash(state);
    }
}

impl PartialEq<str> for Name {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for Name {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<String> for Name {
    fn eq(&self, other: &String) -> bool {
        self.as_str() == other
    }
}

impl std::fmt::Debug for Name {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self.as_str(), f)
    }
}

impl std::fmt::Display for Name {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A name and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The text.
    pub name: Name,
    /// Where.
    pub span: Span,
}

/// `object.attr`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChanRef {
    /// The object (or `self`).
    pub object: Ident,
    /// The attribute (a channel, alias or avar).
    pub attr: Ident,
}

impl ChanRef {
    /// The span of the whole reference.
    pub fn span(&self) -> Span {
        self.object.span.to(self.attr.span)
    }
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What it is.
    pub kind: ExprKind,
    /// Where.
    pub span: Span,
}

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number.
    Num(f64),
    /// A name: a local, state variable, `let` constant, `frame`, `time`, …
    Name(Name),
    /// A channel read.
    Chan(ChanRef),
    /// A string (only where a file name is expected).
    Str(String),
    /// A call of a built-in (or `prev`, `dist`, `angle`).
    Call(Ident, Vec<Expr>),
    /// `-x`
    Neg(Box<Expr>),
    /// `!x`
    Not(Box<Expr>),
    /// `a op b`
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// `c ? a : b`
    Cond(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `a.x@(t)`
    At(ChanRef, Box<Expr>),
    /// `(x, y, z)`
    Vector(Vec<Expr>),
    /// `name: value` (only in node argument lists).
    Named(Ident, Box<Expr>),
}

/// The left side of an assignment.
#[derive(Clone, Debug, PartialEq)]
pub enum LValue {
    /// A local or state variable.
    Local(Ident),
    /// A channel.
    Chan(ChanRef),
}

/// A statement of an expression block, actor handler or `every frame` body.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `let x = e`
    Let(Ident, Expr),
    /// `state x = e` (declared once per block; initialised at the start).
    State(Ident, Expr),
    /// `target = e`, `target += e`, …
    Assign(LValue, Option<BinOp>, Expr, Span),
    /// `if c { … } else { … }`
    If(Expr, Vec<Stmt>, Vec<Stmt>),
    /// `init { … }`: runs at the start frame instead of the rest of the block.
    Init(Vec<Stmt>, Span),
    /// `send msg(args) to actor`
    Send {
        /// The message.
        msg: Ident,
        /// Its arguments.
        args: Vec<Expr>,
        /// The receiver.
        to: Ident,
        /// The whole statement.
        span: Span,
    },
}

/// Which transform a statement changes.
#[derive(Clone, Debug, PartialEq)]
pub enum What {
    /// `position`: `tx ty tz`.
    Position,
    /// `rotation`, with the axes named (all three if empty).
    Rotation(Vec<usize>),
    /// `scale`: `sx sy sz`.
    Scale,
    /// One channel by name.
    Channel(Ident),
}

impl What {
    /// The axis words naming the channels of a vector target in a key's `handles` clause
    /// (`x y z` for position and scale, the written axes for rotation); empty for one named
    /// channel.
    pub fn axis_names(&self) -> Vec<&'static str> {
        const XYZ: [&str; 3] = ["x", "y", "z"];
        match self {
            What::Position | What::Scale => XYZ.to_vec(),
            What::Rotation(axes) if axes.is_empty() => XYZ.to_vec(),
            What::Rotation(axes) => axes.iter().filter_map(|&a| XYZ.get(a).copied()).collect(),
            What::Channel(_) => Vec::new(),
        }
    }
}

/// The target of `set`, `change` and `key`.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The object.
    pub object: Ident,
    /// The transform or channel.
    pub what: What,
    /// Where.
    pub span: Span,
}

/// A frame span.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameSpan {
    /// `from a to b`.
    Range(Expr, Expr),
    /// `over n` (from the repeat anchor).
    Over(Expr),
}

/// An easing given with `ease`.
#[derive(Clone, Debug, PartialEq)]
pub struct EaseSpec {
    /// Its name.
    pub name: Ident,
    /// Its arguments (`bezier(…)`, `spring(…)`), or a mode word as a name (`cubic in`).
    pub args: Vec<Expr>,
    /// A mode word: `in`, `out`, `inout`.
    pub mode: Option<Ident>,
}

/// A handle offset `(dframes, dvalue)` of a key's `handles` clause, relative to the key.
#[derive(Clone, Debug, PartialEq)]
pub struct HandleOffset {
    /// Frames from the key (negative for a left handle).
    pub dt: Expr,
    /// Value from the key's value.
    pub dv: Expr,
    /// Where (the parentheses included).
    pub span: Span,
}

/// The `handles` clause of one key: a part for every channel of the key (`handles TYPE [TYPE]
/// [(dt, dv) (dt, dv)]` or `handles (dt, dv) (dt, dv)`, free handles), then parts of single
/// channels named by their axis (`handles auto y aligned (-2, 1) (2, -1) z vector`).
#[derive(Clone, Debug, PartialEq)]
pub struct KeyHandles {
    /// The handle types of the shared part as written: none (free when offsets are given; no
    /// shared part when there are no offsets either), one for both sides, or left then right.
    pub types: Vec<Ident>,
    /// The left and right offsets of the shared part, when written.
    pub offsets: Option<Box<[HandleOffset; 2]>>,
    /// The parts of single channels (`x …`, `y …`, `z …`), in text order.
    pub channels: Vec<ChannelHandles>,
    /// The whole clause, `handles` included.
    pub span: Span,
}

impl KeyHandles {
    /// Whether the clause has a part for every channel (types or offsets before any axis).
    pub fn has_shared(&self) -> bool {
        !self.types.is_empty() || self.offsets.is_some()
    }
}

/// The handles of one channel of a key: `AXIS TYPE [TYPE] [(dt, dv) (dt, dv)]` or `AXIS (dt,
/// dv) (dt, dv)` inside a `handles` clause.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelHandles {
    /// The axis word (`x`, `y` or `z`) naming the channel of the key's target.
    pub axis: Ident,
    /// The handle types as written (none: free, with offsets).
    pub types: Vec<Ident>,
    /// The left and right offsets, when written.
    pub offsets: Option<Box<[HandleOffset; 2]>>,
    /// The part, axis word included.
    pub span: Span,
}

/// The `ease` clause of one key: `ease FAMILY[(params)] [in|out|inout]`, a Penner easing of
/// the segment that starts at the key.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyEase {
    /// The Penner family (`sine`, `quad`, … `elastic`).
    pub family: Ident,
    /// The family's parameters in parentheses (`back(2.5)`: the overshoot; `elastic(1, 3)`:
    /// amplitude and period), empty when none are written.
    pub args: Vec<Expr>,
    /// Where the parameters are written (the parentheses included).
    pub args_span: Option<Span>,
    /// The mode word (`in`, `out`, `inout` or `in_out`), when written.
    pub mode: Option<Ident>,
    /// The whole clause, `ease` included.
    pub span: Span,
}

/// The `extrapolate` clause of a key list: `extrapolate MODE [N]` (both sides) or `extrapolate
/// [pre MODE [N]] [post MODE [N]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyExtrapolate {
    /// The mode for both sides, when written without `pre`/`post`.
    pub both: Option<Ident>,
    /// The mode before the first key.
    pub pre: Option<Ident>,
    /// The mode after the last key.
    pub post: Option<Ident>,
    /// The number after the mode for both sides (`cycle 3`: a count; `sloped 0.5`: a slope).
    pub both_arg: Option<Expr>,
    /// The number after the `pre` mode.
    pub pre_arg: Option<Expr>,
    /// The number after the `post` mode.
    pub post_arg: Option<Expr>,
    /// The whole clause, `extrapolate` included.
    pub span: Span,
}

/// An item inside `object`, `camera` or `actor` braces.
#[derive(Clone, Debug, PartialEq)]
#[expect(clippy::large_enum_variant, reason = "syntax trees are built once and walked once")]
pub enum ObjItem {
    /// `avar name [= v] [from "file" column c [time column t]]`
    Avar {
        /// The avar.
        name: Ident,
        /// Its rest value, or an expression binding (a function of time).
        value: Option<Expr>,
        /// Digitized data: file, value column, time column (1-based).
        data: Option<(Expr, Expr, Option<Expr>)>,
        /// Where.
        span: Span,
    },
    /// `attr = number` (rest value) inside an object.
    Rest(Ident, Expr, Span),
    /// `rotate order xyz`.
    RotateOrder(Ident),
    /// `geometry NODE`.
    Geometry(Ident),
    /// `fov`, `near`, `far` of a camera.
    CameraParam(Ident, Expr),
    /// `look at OBJECT` or `look at x y z`.
    LookAt(Vec<Expr>, Span),
    /// `active from a to b` of an actor.
    Active(Expr, Expr),
    /// A statement of an actor (`state`, `init`, …).
    Stmt(Stmt),
    /// `on msg(params) { … }`.
    On(Ident, Vec<Ident>, Vec<Stmt>, Span),
    /// `every frame { … }`.
    Every(Vec<Stmt>, Span),
}

/// The kinds of object declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjKind {
    /// `object`
    Object,
    /// `camera`
    Camera,
    /// `actor`
    Actor,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `fps 24`, `frames 1..240`, `seed 7`, `image 640 480`, `background r g b`,
    /// `use camera NAME`.
    Setting(Ident, Vec<Expr>, Span),
    /// `object NAME [parent P] [{ … }]` (also `camera`, `actor`).
    Object {
        /// Which kind.
        kind: ObjKind,
        /// The name.
        name: Ident,
        /// The parent.
        parent: Option<Ident>,
        /// Body items.
        body: Vec<ObjItem>,
        /// Where.
        span: Span,
    },
    /// `let name = value`
    Let(Ident, Expr, Span),
    /// `set … at frame n`
    Set {
        /// What.
        target: Target,
        /// `by` instead of `to`.
        relative: bool,
        /// One value per channel of the target (or one for all).
        values: Vec<Expr>,
        /// The frame.
        at: Expr,
        /// Where.
        span: Span,
    },
    /// `change … from a to b [ease e]`
    Change {
        /// What.
        target: Target,
        /// `by` instead of `to`.
        relative: bool,
        /// Values.
        values: Vec<Expr>,
        /// The span of frames.
        frames: FrameSpan,
        /// Easing.
        ease: Option<EaseSpec>,
        /// Where.
        span: Span,
    },
    /// `key target v at f [handles …] [ease …], v at f … [interp i] [extrapolate …]`
    Key {
        /// What.
        target: Target,
        /// `(values, frame)` pairs.
        keys: Vec<(Vec<Expr>, Expr)>,
        /// The `handles` clause of each key (parallel to `keys`; `None` where none is
        /// written).
        handles: Vec<Option<KeyHandles>>,
        /// The `ease` clause of each key (parallel to `keys`).
        eases: Vec<Option<KeyEase>>,
        /// Interpolation name.
        interp: Option<Ident>,
        /// The `extrapolate` clause.
        extrapolate: Option<KeyExtrapolate>,
        /// Where.
        span: Span,
    },
    /// `repeat n [times] every k [from a] { … }`
    Repeat {
        /// Copies.
        count: Expr,
        /// Frames between copies.
        every: Expr,
        /// Anchor of the first copy.
        from: Option<Expr>,
        /// Statements, with frames relative to each copy's anchor.
        body: Vec<Item>,
        /// Where.
        span: Span,
    },
    /// `a.x = expr`
    Binding(ChanRef, Expr, Span),
    /// `expression [name] { … }` / `expr [name] { … }`
    Block(Option<Ident>, Vec<Stmt>, Span),
    /// `expr name rhai (in: …; out: …) { … }`
    Rhai {
        /// The block's name.
        name: Option<Ident>,
        /// Declared inputs.
        inputs: Vec<ChanRef>,
        /// Declared outputs.
        outputs: Vec<ChanRef>,
        /// The code.
        code: Span,
        /// Where.
        span: Span,
    },
    /// `setup rhai { … }`: a scene-setup script that emits `.inb` text.
    Setup(Span, Span),
    /// `avar object.name [= v] [from "file" column c]` outside the object.
    Avar(ChanRef, ObjItem),
    /// `node name = type(args…)`
    Node(Ident, Ident, Vec<Expr>, Span),
    /// `output node [as "name"]`
    Output(Ident, Option<Expr>, Span),
}

#[cfg(test)]
mod tests {
    use super::Name;

    #[test]
    fn names_keep_their_text_inline_and_on_the_heap() {
        let texts = [
            "",
            "a",
            "o9999",
            "exactly_twenty_two_abc",
            "twenty_three_bytes_long",
            "ünïcødé_名前_längerer_name",
        ];
        for t in texts {
            let n = Name::from(t);
            assert_eq!(n.as_str(), t);
            assert_eq!(&*n, t);
            assert_eq!(Name::from(t.to_string()), n);
            assert_eq!(String::from(n.clone()), t);
            assert_eq!(format!("{n}"), t);
            assert_eq!(format!("{n:?}"), format!("{t:?}"));
        }
        assert_eq!("exactly_twenty_two_abc".len(), 22);
        assert_ne!(Name::from("a"), Name::from("b"));
    }
}
