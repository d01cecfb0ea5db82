//! The tier-1 expression language's resolved form and its compiler to a closure tree.
//!
//! The script crate parses and type-checks source text and produces [`Expr`] and [`Stmt`]
//! trees in which every name is already resolved: channels to [`ChannelId`]s, locals and
//! state to slots. [`compile_expr`] and [`compile_block`] turn them into trees of boxed
//! closures, with constant folding and fused closures for the common leaf shapes
//! (`c·x + d`, `f(x / c)`), so that `25*sin(frame/100)` costs two indirect calls.
//!
//! All values are `f64`. Comparisons and logic give `1.0` (true) or `0.0` (false); a condition
//! is true when it is not `0.0` (and not NaN).

use std::fmt;
use std::sync::Arc;

use crate::noise::{noise3, random};
use crate::{ChannelId, Track};

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/` (always float division: `frame/100` never truncates).
    Div,
    /// `%`: the remainder with the sign of the dividend (C's `fmod`, as in MEL).
    Rem,
    /// `^`: power.
    Pow,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `&&` / `and` (short-circuit).
    And,
    /// `||` / `or` (short-circuit).
    Or,
}

impl BinOp {
    /// Applies the operator to two values (`And`/`Or` without short-circuit).
    #[inline(always)]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Rem => a % b,
            BinOp::Pow => a.powf(b),
            BinOp::Eq => b2f(a == b),
            BinOp::Ne => b2f(a != b),
            BinOp::Lt => b2f(a < b),
            BinOp::Le => b2f(a <= b),
            BinOp::Gt => b2f(a > b),
            BinOp::Ge => b2f(a >= b),
            BinOp::And => b2f(truthy(a) && truthy(b)),
            BinOp::Or => b2f(truthy(a) || truthy(b)),
        }
    }
}

#[inline(always)]
fn b2f(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// The truth of a value: anything but `0.0` and NaN.
#[inline(always)]
pub fn truthy(v: f64) -> bool {
    v != 0.0 && !v.is_nan()
}

/// A built-in function. Trigonometry is in radians, as in MEL (`deg`/`rad` convert).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `asin(x)`
    Asin,
    /// `acos(x)`
    Acos,
    /// `atan(x)`
    Atan,
    /// `atan2(y, x)`
    Atan2,
    /// `sqrt(x)`
    Sqrt,
    /// `abs(x)`
    Abs,
    /// `min(a, b, …)`
    Min,
    /// `max(a, b, …)`
    Max,
    /// `clamp(x, lo, hi)`
    Clamp,
    /// `lerp(a, b, t) = a + (b − a)·t`
    Lerp,
    /// `smoothstep(e0, e1, x)`: Hermite `3t² − 2t³` of `t = clamp((x − e0)/(e1 − e0), 0, 1)`.
    Smoothstep,
    /// `floor(x)`
    Floor,
    /// `ceil(x)`
    Ceil,
    /// `round(x)` (halves away from zero).
    Round,
    /// `exp(x)`
    Exp,
    /// `log(x)`: natural logarithm.
    Log,
    /// `pow(x, y)`
    Pow,
    /// `sign(x)`: −1, 0 or 1.
    Sign,
    /// `fract(x) = x − floor(x)`
    Fract,
    /// `step(edge, x)`: 0 if `x < edge`, else 1.
    Step,
    /// `noise(x[, y[, z]])`: gradient noise in `[−1, 1]`.
    Noise,
    /// `random(a, …)`: a seeded number in `[0, 1)` determined by its arguments.
    Random,
    /// `deg(radians)`
    Deg,
    /// `rad(degrees)`
    Rad,
    /// `hypot(x, y[, z])`: Euclidean length.
    Hypot,
}

impl Builtin {
    /// Every built-in with its name and accepted argument counts `(min, max)`.
    pub const ALL: [(Builtin, &'static str, usize, usize); 28] = [
        (Builtin::Sin, "sin", 1, 1),
        (Builtin::Cos, "cos", 1, 1),
        (Builtin::Tan, "tan", 1, 1),
        (Builtin::Asin, "asin", 1, 1),
        (Builtin::Acos, "acos", 1, 1),
        (Builtin::Atan, "atan", 1, 1),
        (Builtin::Atan2, "atan2", 2, 2),
        (Builtin::Sqrt, "sqrt", 1, 1),
        (Builtin::Abs, "abs", 1, 1),
        (Builtin::Min, "min", 2, 16),
        (Builtin::Max, "max", 2, 16),
        (Builtin::Clamp, "clamp", 3, 3),
        (Builtin::Lerp, "lerp", 3, 3),
        (Builtin::Smoothstep, "smoothstep", 3, 3),
        (Builtin::Floor, "floor", 1, 1),
        (Builtin::Ceil, "ceil", 1, 1),
        (Builtin::Round, "round", 1, 1),
        (Builtin::Exp, "exp", 1, 1),
        (Builtin::Log, "log", 1, 1),
        (Builtin::Pow, "pow", 2, 2),
        (Builtin::Sign, "sign", 1, 1),
        (Builtin::Fract, "fract", 1, 1),
        (Builtin::Step, "step", 2, 2),
        (Builtin::Noise, "noise", 1, 3),
        (Builtin::Random, "random", 1, 16),
        (Builtin::Deg, "deg", 1, 1),
        (Builtin::Rad, "rad", 1, 1),
        (Builtin::Hypot, "hypot", 2, 3),
    ];

    /// The built-in called `name`, with its argument-count range.
    pub fn lookup(name: &str) -> Option<(Builtin, usize, usize)> {
        Self::ALL.iter().find(|b| b.1 == name).map(|b| (b.0, b.2, b.3))
    }

    /// The name of the built-in.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|b| b.0 == self).map_or("?", |b| b.1)
    }

    /// Applies a one-argument built-in.
    #[inline(always)]
    fn apply1(self, x: f64) -> f64 {
        match self {
            Builtin::Sin => x.sin(),
            Builtin::Cos => x.cos(),
            Builtin::Tan => x.tan(),
            Builtin::Asin => x.asin(),
            Builtin::Acos => x.acos(),
            Builtin::Atan => x.atan(),
            Builtin::Sqrt => x.sqrt(),
            Builtin::Abs => x.abs(),
            Builtin::Floor => x.floor(),
            Builtin::Ceil => x.ceil(),
            Builtin::Round => x.round(),
            Builtin::Exp => x.exp(),
            Builtin::Log => x.ln(),
            Builtin::Sign => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    x
                }
            }
            Builtin::Fract => x - x.floor(),
            Builtin::Noise => noise3(x, 0.0, 0.0),
            Builtin::Deg => x.to_degrees(),
            Builtin::Rad => x.to_radians(),
            _ => f64::NAN,
        }
    }

    /// Applies the built-in to its arguments; `seed` is the scene seed for `random`.
    pub fn apply(self, args: &[f64], seed: u64) -> f64 {
        let a = |i: usize| args.get(i).copied().unwrap_or(0.0);
        match self {
            Builtin::Atan2 => a(0).atan2(a(1)),
            Builtin::Min => args.iter().copied().fold(f64::INFINITY, f64::min),
            Builtin::Max => args.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Builtin::Clamp => a(0).max(a(1)).min(a(2)),
            Builtin::Lerp => a(0) + (a(1) - a(0)) * a(2),
            Builtin::Smoothstep => {
                let t = ((a(2) - a(0)) / (a(1) - a(0))).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            }
            Builtin::Pow => a(0).powf(a(1)),
            Builtin::Step => b2f(a(1) >= a(0)),
            Builtin::Noise => noise3(a(0), a(1), a(2)),
            Builtin::Random => random(seed, args),
            Builtin::Hypot => (a(0) * a(0) + a(1) * a(1) + a(2) * a(2)).sqrt(),
            _ => self.apply1(a(0)),
        }
    }

    /// True for built-ins whose value depends on the scene seed.
    pub fn uses_seed(self) -> bool {
        self == Builtin::Random
    }
}

/// A resolved expression.
#[derive(Clone, Debug)]
pub enum Expr {
    /// A number.
    Const(f64),
    /// The frame being evaluated.
    Frame,
    /// `frame / fps`.
    Time,
    /// Frames per second.
    Fps,
    /// The scene's first frame.
    Start,
    /// The scene's last frame.
    End,
    /// A channel's value at the current frame.
    Chan(ChannelId),
    /// A channel's value at the previous frame (`prev(a.x)`, and reads of other actors).
    Prev(ChannelId),
    /// A channel's value at another frame (`a.x@(frame - 5)`).
    At(ChannelId, Box<Expr>),
    /// A local, state variable or message argument slot of the running program.
    Local(u32),
    /// The channel's own key/command track (`value`).
    Track(Arc<Track>),
    /// `-x`
    Neg(Box<Expr>),
    /// `!x` / `not x`
    Not(Box<Expr>),
    /// `a op b`
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// `f(args…)`
    Call(Builtin, Vec<Expr>),
    /// `c ? a : b`
    Cond(Box<Expr>, Box<Expr>, Box<Expr>),
}

/// A resolved statement of a program (expression block or actor).
#[derive(Clone, Debug)]
pub enum Stmt {
    /// Assign a local or state slot.
    Local(u32, Expr),
    /// Assign a channel owned by the program.
    Chan(ChannelId, Expr),
    /// `if c { … } else { … }`
    If(Expr, Vec<Stmt>, Vec<Stmt>),
    /// `send msg(args) to actor`: delivered at the next frame.
    Send {
        /// Index of the receiving program.
        to: u32,
        /// The message number (an index into the scene's message names).
        msg: u32,
        /// The arguments.
        args: Vec<Expr>,
    },
}

/// A message sent during a frame, delivered at the next frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// Sending program.
    pub from: u32,
    /// Send sequence number within the sender's frame.
    pub seq: u32,
    /// Receiving program.
    pub to: u32,
    /// The message number.
    pub msg: u32,
    /// The arguments.
    pub args: Vec<f64>,
}

/// Evaluation of channels at another frame, for `a.x@(t)`.
pub trait TimeReader {
    /// The value of `channel` at frame `t`; NaN when it cannot be computed (the evaluator
    /// records why).
    fn value_at(&self, channel: ChannelId, t: f64) -> f64;
}

/// A [`TimeReader`] for contexts without time-shifted reads: always NaN.
#[derive(Debug, Clone, Copy)]
pub struct NoTimeReader;

impl TimeReader for NoTimeReader {
    fn value_at(&self, _channel: ChannelId, _t: f64) -> f64 {
        f64::NAN
    }
}

/// What a running program sees.
pub struct Ctx<'a> {
    /// The current frame's channel values, indexed by [`ChannelId`].
    pub values: &'a mut [f64],
    /// The previous frame's channel values.
    pub prev: &'a [f64],
    /// The program's slots (locals, state and message arguments).
    pub locals: &'a mut [f64],
    /// Messages sent so far in this frame by this program.
    pub outbox: &'a mut Vec<Message>,
    /// Evaluation at other frames.
    pub reader: &'a dyn TimeReader,
    /// The frame.
    pub frame: f64,
    /// `frame / fps`.
    pub time: f64,
    /// Frames per second.
    pub fps: f64,
    /// First frame of the scene.
    pub start: f64,
    /// Last frame of the scene.
    pub end: f64,
    /// Scene seed for `random`.
    pub seed: u64,
    /// Index of the running program (the sender of messages).
    pub program: u32,
}

impl fmt::Debug for Ctx<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Ctx")
            .field("frame", &self.frame)
            .field("program", &self.program)
            .finish_non_exhaustive()
    }
}

/// A compiled expression.
pub type ExprFn = Box<dyn Fn(&Ctx<'_>) -> f64 + Send + Sync>;
/// A compiled statement.
pub type StmtFn = Box<dyn Fn(&mut Ctx<'_>) + Send + Sync>;

/// A value read without evaluation: the operands of the fused closures.
#[derive(Clone, Copy, Debug)]
enum Leaf {
    Const(f64),
    Frame,
    Time,
    Chan(usize),
    Prev(usize),
    Local(usize),
}

impl Leaf {
    #[inline(always)]
    fn get(self, c: &Ctx<'_>) -> f64 {
        match self {
            Leaf::Const(v) => v,
            Leaf::Frame => c.frame,
            Leaf::Time => c.time,
            // Indices are checked when the program is built (`Program::validate`); `get`
            // falls back to NaN rather than panicking if that was skipped.
            Leaf::Chan(i) => c.values.get(i).copied().unwrap_or(f64::NAN),
            Leaf::Prev(i) => c.prev.get(i).copied().unwrap_or(f64::NAN),
            Leaf::Local(i) => c.locals.get(i).copied().unwrap_or(f64::NAN),
        }
    }
}

fn leaf(e: &Expr) -> Option<Leaf> {
    Some(match e {
        Expr::Const(v) => Leaf::Const(*v),
        Expr::Frame => Leaf::Frame,
        Expr::Time => Leaf::Time,
        Expr::Chan(c) => Leaf::Chan(c.index()),
        Expr::Prev(c) => Leaf::Prev(c.index()),
        Expr::Local(s) => Leaf::Local(*s as usize),
        _ => return None,
    })
}

/// Folds constant subexpressions. `fps`, `start`, `end` and `seed` are given so that they fold
/// too.
pub fn fold(mut e: Expr, fps: f64, start: f64, end: f64, seed: u64) -> Expr {
    fold_in_place(&mut e, fps, start, end, seed);
    e
}

/// [`fold`] on the tree in place: the boxes of the nodes that stay are reused, not reallocated.
fn fold_in_place(e: &mut Expr, fps: f64, start: f64, end: f64, seed: u64) {
    let mut f = |x: &mut Expr| fold_in_place(x, fps, start, end, seed);
    let value = match e {
        Expr::Fps => Some(fps),
        Expr::Start => Some(start),
        Expr::End => Some(end),
        Expr::Neg(a) => {
            f(a);
            if let Expr::Const(v) = **a { Some(-v) } else { None }
        }
        Expr::Not(a) => {
            f(a);
            if let Expr::Const(v) = **a { Some(b2f(!truthy(v))) } else { None }
        }
        Expr::Bin(op, a, b) => {
            f(a);
            f(b);
            if let (Expr::Const(x), Expr::Const(y)) = (&**a, &**b) {
                Some(op.apply(*x, *y))
            } else {
                None
            }
        }
        Expr::Call(bi, args) => {
            args.iter_mut().for_each(&mut f);
            if args.iter().all(|a| matches!(a, Expr::Const(_))) {
                let v: Vec<f64> =
                    args.iter().map(|a| if let Expr::Const(x) = a { *x } else { 0.0 }).collect();
                Some(bi.apply(&v, seed))
            } else {
                None
            }
        }
        Expr::Cond(c, a, b) => {
            f(c);
            if let Expr::Const(v) = **c {
                // Only the branch taken is folded, and it replaces the whole node.
                let taken = if truthy(v) { &mut **a } else { &mut **b };
                let mut taken = std::mem::replace(taken, Expr::Const(0.0));
                f(&mut taken);
                *e = taken;
                return;
            }
            f(a);
            f(b);
            None
        }
        Expr::At(_, t) => {
            f(t);
            None
        }
        _ => None,
    };
    if let Some(v) = value {
        *e = Expr::Const(v);
    }
}

macro_rules! bin_closure {
    ($op:expr, $a:expr, $b:expr) => {{
        let (a, b) = ($a, $b);
        match $op {
            BinOp::Add => Box::new(move |c: &Ctx<'_>| a(c) + b(c)) as ExprFn,
            BinOp::Sub => Box::new(move |c: &Ctx<'_>| a(c) - b(c)),
            BinOp::Mul => Box::new(move |c: &Ctx<'_>| a(c) * b(c)),
            BinOp::Div => Box::new(move |c: &Ctx<'_>| a(c) / b(c)),
            BinOp::And => Box::new(move |c: &Ctx<'_>| b2f(truthy(a(c)) && truthy(b(c)))),
            BinOp::Or => Box::new(move |c: &Ctx<'_>| b2f(truthy(a(c)) || truthy(b(c)))),
            op => Box::new(move |c: &Ctx<'_>| op.apply(a(c), b(c))),
        }
    }};
}

/// Compiles a resolved expression to a closure. Constants must already be folded (see
/// [`fold`]); `fps`/`start`/`end` left in the tree are read from the context.
pub fn compile_expr(e: &Expr) -> ExprFn {
    if let Some(l) = leaf(e) {
        return match l {
            Leaf::Const(v) => Box::new(move |_| v),
            Leaf::Frame => Box::new(|c| c.frame),
            Leaf::Time => Box::new(|c| c.time),
            l => Box::new(move |c| l.get(c)),
        };
    }
    match e {
        Expr::Fps => Box::new(|c| c.fps),
        Expr::Start => Box::new(|c| c.start),
        Expr::End => Box::new(|c| c.end),
        Expr::At(ch, t) => {
            let ch = *ch;
            let t = compile_expr(t);
            Box::new(move |c| c.reader.value_at(ch, t(c)))
        }
        Expr::Track(track) => {
            let track = Arc::clone(track);
            Box::new(move |c| track.eval(c.frame))
        }
        Expr::Neg(a) => {
            let a = compile_expr(a);
            Box::new(move |c| -a(c))
        }
        Expr::Not(a) => {
            let a = compile_expr(a);
            Box::new(move |c| b2f(!truthy(a(c))))
        }
        Expr::Bin(op, a, b) => compile_bin(*op, a, b),
        Expr::Call(bi, args) => compile_call(*bi, args),
        Expr::Cond(cnd, a, b) => {
            let (cnd, a, b) = (compile_expr(cnd), compile_expr(a), compile_expr(b));
            Box::new(move |c| if truthy(cnd(c)) { a(c) } else { b(c) })
        }
        // Leaves are handled above.
        _ => Box::new(|_| f64::NAN),
    }
}

fn compile_bin(op: BinOp, a: &Expr, b: &Expr) -> ExprFn {
    match (leaf(a), leaf(b)) {
        (Some(x), Some(y)) => match op {
            BinOp::Add => Box::new(move |c| x.get(c) + y.get(c)),
            BinOp::Sub => Box::new(move |c| x.get(c) - y.get(c)),
            BinOp::Mul => Box::new(move |c| x.get(c) * y.get(c)),
            BinOp::Div => Box::new(move |c| x.get(c) / y.get(c)),
            op => Box::new(move |c| op.apply(x.get(c), y.get(c))),
        },
        (None, Some(y)) => {
            // (x op1 z) op y with leaves x, z: one closure for c·x + d and friends.
            if let Expr::Bin(op1, p, q) = a
                && let (Some(x), Some(z), false, false) =
                    (leaf(p), leaf(q), is_logic(*op1), is_logic(op))
            {
                let op1 = *op1;
                return match (op1, op) {
                    (BinOp::Mul, BinOp::Add) => Box::new(move |c| x.get(c) * z.get(c) + y.get(c)),
                    (BinOp::Mul, BinOp::Sub) => Box::new(move |c| x.get(c) * z.get(c) - y.get(c)),
                    (BinOp::Div, BinOp::Add) => Box::new(move |c| x.get(c) / z.get(c) + y.get(c)),
                    _ => Box::new(move |c| op.apply(op1.apply(x.get(c), z.get(c)), y.get(c))),
                };
            }
            let a = compile_expr(a);
            match op {
                BinOp::Add => Box::new(move |c| a(c) + y.get(c)),
                BinOp::Sub => Box::new(move |c| a(c) - y.get(c)),
                BinOp::Mul => Box::new(move |c| a(c) * y.get(c)),
                BinOp::Div => Box::new(move |c| a(c) / y.get(c)),
                BinOp::And => Box::new(move |c| b2f(truthy(a(c)) && truthy(y.get(c)))),
                BinOp::Or => Box::new(move |c| b2f(truthy(a(c)) || truthy(y.get(c)))),
                op => Box::new(move |c| op.apply(a(c), y.get(c))),
            }
        }
        (Some(x), None) => {
            let b = compile_expr(b);
            match op {
                BinOp::Add => Box::new(move |c| x.get(c) + b(c)),
                BinOp::Sub => Box::new(move |c| x.get(c) - b(c)),
                BinOp::Mul => Box::new(move |c| x.get(c) * b(c)),
                BinOp::Div => Box::new(move |c| x.get(c) / b(c)),
                BinOp::And => Box::new(move |c| b2f(truthy(x.get(c)) && truthy(b(c)))),
                BinOp::Or => Box::new(move |c| b2f(truthy(x.get(c)) || truthy(b(c)))),
                op => Box::new(move |c| op.apply(x.get(c), b(c))),
            }
        }
        (None, None) => bin_closure!(op, compile_expr(a), compile_expr(b)),
    }
}

fn is_logic(op: BinOp) -> bool {
    matches!(op, BinOp::And | BinOp::Or)
}

fn compile_call(bi: Builtin, args: &[Expr]) -> ExprFn {
    if args.len() == 1 && !matches!(bi, Builtin::Random) {
        // f(x op z) with leaves x, z: fused.
        if let Expr::Bin(op, p, q) = &args[0]
            && let (Some(x), Some(z), false) = (leaf(p), leaf(q), is_logic(*op))
        {
            let op = *op;
            return match (bi, op) {
                (Builtin::Sin, BinOp::Div) => Box::new(move |c| (x.get(c) / z.get(c)).sin()),
                (Builtin::Cos, BinOp::Div) => Box::new(move |c| (x.get(c) / z.get(c)).cos()),
                (Builtin::Sin, BinOp::Mul) => Box::new(move |c| (x.get(c) * z.get(c)).sin()),
                (Builtin::Cos, BinOp::Mul) => Box::new(move |c| (x.get(c) * z.get(c)).cos()),
                _ => Box::new(move |c| bi.apply1(op.apply(x.get(c), z.get(c)))),
            };
        }
        if let Some(x) = leaf(&args[0]) {
            return match bi {
                Builtin::Sin => Box::new(move |c| x.get(c).sin()),
                Builtin::Cos => Box::new(move |c| x.get(c).cos()),
                _ => Box::new(move |c| bi.apply1(x.get(c))),
            };
        }
        let a = compile_expr(&args[0]);
        return match bi {
            Builtin::Sin => Box::new(move |c| a(c).sin()),
            Builtin::Cos => Box::new(move |c| a(c).cos()),
            _ => Box::new(move |c| bi.apply1(a(c))),
        };
    }
    let fs: Vec<ExprFn> = args.iter().map(compile_expr).collect();
    match fs.len() {
        2 => {
            let [a, b]: [ExprFn; 2] = match fs.try_into() {
                Ok(x) => x,
                Err(_) => return Box::new(|_| f64::NAN),
            };
            Box::new(move |c| bi.apply(&[a(c), b(c)], c.seed))
        }
        3 => {
            let [a, b, d]: [ExprFn; 3] = match fs.try_into() {
                Ok(x) => x,
                Err(_) => return Box::new(|_| f64::NAN),
            };
            Box::new(move |c| bi.apply(&[a(c), b(c), d(c)], c.seed))
        }
        _ => Box::new(move |c| {
            let v: Vec<f64> = fs.iter().map(|f| f(c)).collect();
            bi.apply(&v, c.seed)
        }),
    }
}

/// Compiles one statement.
pub fn compile_stmt(s: &Stmt) -> StmtFn {
    match s {
        Stmt::Local(slot, e) => {
            let slot = *slot as usize;
            let e = compile_expr(e);
            Box::new(move |c| {
                let v = e(c);
                if let Some(x) = c.locals.get_mut(slot) {
                    *x = v;
                }
            })
        }
        Stmt::Chan(ch, e) => {
            let i = ch.index();
            let e = compile_expr(e);
            Box::new(move |c| {
                let v = e(c);
                if let Some(x) = c.values.get_mut(i) {
                    *x = v;
                }
            })
        }
        Stmt::If(cnd, a, b) => {
            let cnd = compile_expr(cnd);
            let a = compile_block(a);
            let b = compile_block(b);
            Box::new(move |c| if truthy(cnd(c)) { run_block(&a, c) } else { run_block(&b, c) })
        }
        Stmt::Send { to, msg, args } => {
            let (to, msg) = (*to, *msg);
            let args: Vec<ExprFn> = args.iter().map(compile_expr).collect();
            Box::new(move |c| {
                let vals: Vec<f64> = args.iter().map(|a| a(c)).collect();
                let seq = c.outbox.len() as u32;
                let from = c.program;
                c.outbox.push(Message { from, seq, to, msg, args: vals });
            })
        }
    }
}

/// Compiles a statement list.
pub fn compile_block(stmts: &[Stmt]) -> Vec<StmtFn> {
    stmts.iter().map(compile_stmt).collect()
}

/// Runs a compiled statement list.
#[inline]
pub fn run_block(block: &[StmtFn], c: &mut Ctx<'_>) {
    for s in block {
        s(c);
    }
}

/// Visits every expression of a statement list (for dependency analysis).
pub fn visit_stmts(stmts: &[Stmt], f: &mut dyn FnMut(&Expr)) {
    for s in stmts {
        match s {
            Stmt::Local(_, e) | Stmt::Chan(_, e) => visit_expr(e, f),
            Stmt::If(c, a, b) => {
                visit_expr(c, f);
                visit_stmts(a, f);
                visit_stmts(b, f);
            }
            Stmt::Send { args, .. } => args.iter().for_each(|a| visit_expr(a, f)),
        }
    }
}

/// Visits an expression and all its subexpressions, parents first.
pub fn visit_expr(e: &Expr, f: &mut dyn FnMut(&Expr)) {
    f(e);
    match e {
        Expr::At(_, t) => visit_expr(t, f),
        Expr::Neg(a) | Expr::Not(a) => visit_expr(a, f),
        Expr::Bin(_, a, b) => {
            visit_expr(a, f);
            visit_expr(b, f);
        }
        Expr::Call(_, args) => args.iter().for_each(|a| visit_expr(a, f)),
        Expr::Cond(c, a, b) => {
            visit_expr(c, f);
            visit_expr(a, f);
            visit_expr(b, f);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn eval(e: Expr, frame: f64, values: &mut [f64]) -> f64 {
        let e = fold(e, 24.0, 1.0, 100.0, 0);
        let f = compile_expr(&e);
        let prev = vec![0.0; values.len()];
        let mut locals = [0.0; 4];
        let mut outbox = Vec::new();
        let c = Ctx {
            values,
            prev: &prev,
            locals: &mut locals,
            outbox: &mut outbox,
            reader: &NoTimeReader,
            frame,
            time: frame / 24.0,
            fps: 24.0,
            start: 1.0,
            end: 100.0,
            seed: 0,
            program: 0,
        };
        f(&c)
    }

    fn b(op: BinOp, a: Expr, c: Expr) -> Expr {
        Expr::Bin(op, Box::new(a), Box::new(c))
    }

    #[test]
    fn expr_fold_shapes() {
        // fps/start/end become constants; -(fps) folds to -24.
        assert!(
            matches!(fold(Expr::Neg(Box::new(Expr::Fps)), 24.0, 1.0, 100.0, 0), Expr::Const(v) if v == -24.0)
        );
        // A node with one varying side keeps its shape, with the constant side folded.
        let e = fold(
            b(BinOp::Add, Expr::Frame, b(BinOp::Mul, Expr::End, Expr::Const(2.0))),
            24.0,
            1.0,
            100.0,
            0,
        );
        match e {
            Expr::Bin(BinOp::Add, a, c) => {
                assert!(matches!(*a, Expr::Frame));
                assert!(matches!(*c, Expr::Const(v) if v == 200.0));
            }
            other => panic!("not folded as expected: {other:?}"),
        }
        // A constant condition is replaced by the folded branch taken; the other is dropped.
        let cond = Expr::Cond(
            Box::new(b(BinOp::Sub, Expr::Start, Expr::Const(1.0))),
            Box::new(Expr::Frame),
            Box::new(Expr::Call(Builtin::Sin, vec![Expr::Const(0.5)])),
        );
        assert!(matches!(fold(cond, 24.0, 1.0, 100.0, 0), Expr::Const(v) if v == 0.5f64.sin()));
        // A varying condition keeps both branches, each folded.
        let cond = Expr::Cond(
            Box::new(Expr::Frame),
            Box::new(Expr::Fps),
            Box::new(Expr::Not(Box::new(Expr::End))),
        );
        match fold(cond, 24.0, 1.0, 100.0, 0) {
            Expr::Cond(c, a, z) => {
                assert!(matches!(*c, Expr::Frame));
                assert!(matches!(*a, Expr::Const(v) if v == 24.0));
                assert!(matches!(*z, Expr::Const(v) if v == 0.0));
            }
            other => panic!("not folded as expected: {other:?}"),
        }
        // The time argument of `at` folds; the node stays.
        let at = fold(
            Expr::At(
                ChannelId::from_index(3),
                Box::new(b(BinOp::Add, Expr::Start, Expr::Const(1.0))),
            ),
            24.0,
            1.0,
            100.0,
            0,
        );
        assert!(
            matches!(at, Expr::At(c, t) if c.index() == 3 && matches!(*t, Expr::Const(v) if v == 2.0))
        );
    }

    #[test]
    fn expr_chapter_sin_is_float_division() {
        // 25*sin(frame/100) at frame 50: float division, 25·sin(0.5).
        let e = b(
            BinOp::Mul,
            Expr::Const(25.0),
            Expr::Call(Builtin::Sin, vec![b(BinOp::Div, Expr::Frame, Expr::Const(100.0))]),
        );
        assert_close!(eval(e, 50.0, &mut []), 25.0 * 0.5f64.sin(), 1e-15);
    }

    #[test]
    fn expr_fused_affine_reads_channel() {
        let ch = ChannelId::from_index(1);
        let e = b(BinOp::Add, b(BinOp::Mul, Expr::Const(10.0), Expr::Chan(ch)), Expr::Const(90.0));
        assert_eq!(eval(e, 1.0, &mut [0.0, -2.5]), 65.0);
    }

    #[test]
    fn expr_every_operator_matches_rust() {
        let ops = [
            (BinOp::Add, 7.5 + 2.0),
            (BinOp::Sub, 5.5),
            (BinOp::Mul, 15.0),
            (BinOp::Div, 3.75),
            (BinOp::Rem, 1.5),
            (BinOp::Pow, 56.25),
            (BinOp::Eq, 0.0),
            (BinOp::Ne, 1.0),
            (BinOp::Lt, 0.0),
            (BinOp::Le, 0.0),
            (BinOp::Gt, 1.0),
            (BinOp::Ge, 1.0),
            (BinOp::And, 1.0),
            (BinOp::Or, 1.0),
        ];
        for (op, want) in ops {
            // Leaf/leaf, expression/leaf, leaf/expression and expression/expression shapes.
            let x = || Expr::Frame;
            let y = || Expr::Const(2.0);
            let xe = || b(BinOp::Add, Expr::Frame, Expr::Const(0.0));
            let ye = || {
                Expr::Call(
                    Builtin::Abs,
                    vec![Expr::Neg(Box::new(Expr::Chan(ChannelId::from_index(0))))],
                )
            };
            for e in [b(op, x(), y()), b(op, xe(), y()), b(op, x(), ye()), b(op, xe(), ye())] {
                assert_eq!(eval(e, 7.5, &mut [2.0]), want, "{op:?}");
            }
        }
    }

    #[test]
    fn expr_builtins_closed_forms() {
        let call = |bi, args: Vec<f64>| {
            eval(Expr::Call(bi, args.into_iter().map(Expr::Const).collect()), 1.0, &mut [])
        };
        assert_eq!(call(Builtin::Clamp, vec![5.0, 0.0, 2.0]), 2.0);
        assert_eq!(call(Builtin::Lerp, vec![2.0, 4.0, 0.25]), 2.5);
        assert_eq!(call(Builtin::Smoothstep, vec![0.0, 2.0, 0.5]), 0.15625);
        assert_eq!(call(Builtin::Min, vec![3.0, -1.0, 2.0]), -1.0);
        assert_eq!(call(Builtin::Max, vec![3.0, -1.0, 2.0]), 3.0);
        assert_eq!(call(Builtin::Step, vec![1.0, 1.0]), 1.0);
        assert_eq!(call(Builtin::Fract, vec![-0.25]), 0.75);
        assert_eq!(call(Builtin::Sign, vec![-3.0]), -1.0);
        assert_eq!(call(Builtin::Hypot, vec![3.0, 4.0]), 5.0);
        assert_close!(call(Builtin::Deg, vec![std::f64::consts::PI]), 180.0, 1e-12);
        assert_eq!(call(Builtin::Atan2, vec![1.0, 1.0]), std::f64::consts::FRAC_PI_4);
    }

    #[test]
    fn expr_cond_and_short_circuit_forms() {
        let e = Expr::Cond(
            Box::new(b(BinOp::Eq, Expr::Frame, Expr::Const(1.0))),
            Box::new(Expr::Const(-25.0)),
            Box::new(Expr::Frame),
        );
        assert_eq!(eval(e.clone(), 1.0, &mut []), -25.0);
        assert_eq!(eval(e, 3.0, &mut []), 3.0);
    }
}
