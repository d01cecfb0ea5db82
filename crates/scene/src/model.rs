//! The scene description: objects, channels and their drivers, programs (expression blocks,
//! actors, external scripts), cameras, settings and the node graph; [`SceneBuilder`] checks
//! it and schedules the programs.

use std::cmp::Reverse;
use std::collections::{BTreeSet, BinaryHeap, HashMap};

/// Name → id maps of the scene builder: short keys, hundreds of thousands of them in a big
/// scene, never attacker-chosen in a way that matters (a slow hash would only slow the one
/// load), so a multiply–rotate hash (`FxHash`) instead of `SipHash`: loading a 100,000-channel
/// scene spent a third of its time hashing names.
type NameMap<V> = HashMap<String, V, std::hash::BuildHasherDefault<FxHasher>>;

/// Looks up `obj.attr` in `map` without formatting: the key is joined in a stack buffer (a heap
/// string only for names longer than 128 bytes).
fn get_joined<V: Copy>(map: &NameMap<V>, obj: &str, attr: &str) -> Option<V> {
    let n = obj.len() + 1 + attr.len();
    let mut buf = [0u8; 128];
    if n <= buf.len() {
        buf[..obj.len()].copy_from_slice(obj.as_bytes());
        buf[obj.len()] = b'.';
        buf[obj.len() + 1..n].copy_from_slice(attr.as_bytes());
        // Joining two strings and an ASCII `.` keeps UTF-8 valid.
        let key = std::str::from_utf8(&buf[..n]).ok()?;
        map.get(key).copied()
    } else {
        let mut key = String::with_capacity(n);
        key.push_str(obj);
        key.push('.');
        key.push_str(attr);
        map.get(key.as_str()).copied()
    }
}

/// The Fx hash of rustc (Firefox's): one multiply and rotate per word.
#[derive(Default, Clone, Copy)]
struct FxHasher(u64);

impl std::hash::Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let w = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
            self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(K);
        }
        for &b in chunks.remainder() {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(K);
        }
    }
    fn write_u8(&mut self, b: u8) {
        self.write(&[b]);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
use std::fmt;
use std::sync::Arc;

use crate::expr::{Expr, Stmt, visit_stmts};
use crate::node::NodeGraph;
use crate::{Span, Track};

/// Index of a channel in its scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChannelId(u32);

impl ChannelId {
    /// The index into [`Scene::channels`] and into a frame's values.
    pub fn index(self) -> usize {
        self.0 as usize
    }
    /// The id of index `i`.
    pub fn from_index(i: usize) -> Self {
        Self(i as u32)
    }
}

/// Index of an object in its scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(u32);

impl ObjectId {
    /// The index into [`Scene::objects`].
    pub fn index(self) -> usize {
        self.0 as usize
    }
    /// The id of index `i`.
    pub fn from_index(i: usize) -> Self {
        Self(i as u32)
    }
}

/// The nine transform channels every object has, in this order, with their rest values.
pub const TRANSFORM_CHANNELS: [(&str, f64); 9] = [
    ("tx", 0.0),
    ("ty", 0.0),
    ("tz", 0.0),
    ("rx", 0.0),
    ("ry", 0.0),
    ("rz", 0.0),
    ("sx", 1.0),
    ("sy", 1.0),
    ("sz", 1.0),
];

/// Maya's attribute names (and a few spelled-out forms) as aliases of the transform channels.
pub const CHANNEL_ALIASES: [(&str, &str); 21] = [
    ("translateX", "tx"),
    ("translateY", "ty"),
    ("translateZ", "tz"),
    ("rotateX", "rx"),
    ("rotateY", "ry"),
    ("rotateZ", "rz"),
    ("scaleX", "sx"),
    ("scaleY", "sy"),
    ("scaleZ", "sz"),
    ("x", "tx"),
    ("y", "ty"),
    ("z", "tz"),
    ("positionX", "tx"),
    ("positionY", "ty"),
    ("positionZ", "tz"),
    ("rotationX", "rx"),
    ("rotationY", "ry"),
    ("rotationZ", "rz"),
    ("translationX", "tx"),
    ("translationY", "ty"),
    ("translationZ", "tz"),
];

/// The canonical name of an attribute: aliases map to `tx`…`sz`, other names are themselves.
pub fn canonical_attr(attr: &str) -> &str {
    CHANNEL_ALIASES.iter().find(|a| a.0 == attr).map_or(attr, |a| a.1)
}

/// The order in which the three Euler rotations are applied to an object (first letter
/// first). The default `Xyz` applies x, then y, then z: `R = Rz · Ry · Rx`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RotateOrder {
    /// `R = Rz·Ry·Rx` (Maya's and Blender's default `XYZ`).
    #[default]
    Xyz,
    /// `R = Ry·Rz·Rx`
    Xzy,
    /// `R = Rz·Rx·Ry`
    Yxz,
    /// `R = Rx·Rz·Ry`
    Yzx,
    /// `R = Ry·Rx·Rz`
    Zxy,
    /// `R = Rx·Ry·Rz`
    Zyx,
}

impl RotateOrder {
    /// The order named by three letters such as `xyz` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s.to_ascii_lowercase().as_str() {
            "xyz" => Self::Xyz,
            "xzy" => Self::Xzy,
            "yxz" => Self::Yxz,
            "yzx" => Self::Yzx,
            "zxy" => Self::Zxy,
            "zyx" => Self::Zyx,
            _ => return None,
        })
    }

    /// The axes in application order (0 = x, 1 = y, 2 = z).
    pub fn axes(self) -> [usize; 3] {
        match self {
            Self::Xyz => [0, 1, 2],
            Self::Xzy => [0, 2, 1],
            Self::Yxz => [1, 0, 2],
            Self::Yzx => [1, 2, 0],
            Self::Zxy => [2, 0, 1],
            Self::Zyx => [2, 1, 0],
        }
    }
}

/// What a camera looks at.
#[derive(Clone, Debug, PartialEq)]
pub enum LookAt {
    /// The camera's orientation comes from its rotation channels.
    None,
    /// The world position of an object.
    Object(ObjectId),
    /// A point given by three channels of the camera (`lx`, `ly`, `lz`).
    Point([ChannelId; 3]),
}

/// Camera data of an object declared with `camera`.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    /// Vertical field of view in degrees (a channel, so it can be animated).
    pub fov: ChannelId,
    /// Near clipping distance.
    pub near: ChannelId,
    /// Far clipping distance.
    pub far: ChannelId,
    /// The aim.
    pub look_at: LookAt,
}

/// A scene object: a transform with channels, optional geometry and camera data.
#[derive(Clone, Debug)]
pub struct Object {
    /// The name.
    pub name: String,
    /// The parent in the transform hierarchy.
    pub parent: Option<ObjectId>,
    /// `tx ty tz rx ry rz sx sy sz`. Rotations are in degrees, as in scripts.
    pub transform: [ChannelId; 9],
    /// Custom articulation variables: `(name, channel)`.
    pub avars: Vec<(String, ChannelId)>,
    /// The Euler rotation order.
    pub rotate_order: RotateOrder,
    /// The node whose mesh output is this object's geometry.
    pub geometry: Option<usize>,
    /// Camera data, for cameras.
    pub camera: Option<CameraSpec>,
    /// Where the object was declared.
    pub span: Span,
}

/// A channel: one scalar animatable value.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The full name, `object.attr`.
    pub name: String,
    /// The owning object.
    pub object: ObjectId,
    /// The value when nothing drives it.
    pub rest: f64,
    /// Keys and command statements, if any.
    pub track: Option<Arc<Track>>,
    /// The program that writes the channel, if any, and the statement that does.
    pub writer: Option<(u32, Span)>,
    /// Where the channel was declared (its object's or avar's declaration).
    pub span: Span,
}

/// A same-frame read by a program: a dependency edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Read {
    /// The channel read.
    pub channel: ChannelId,
    /// Where.
    pub span: Span,
    /// The channel assigned by the statement containing the read, if any.
    pub target: Option<ChannelId>,
}

/// A message handler of an actor.
#[derive(Clone, Debug)]
pub struct Handler {
    /// The message number.
    pub msg: u32,
    /// First slot of the arguments.
    pub first_arg: u32,
    /// Number of arguments.
    pub arity: u32,
    /// The body.
    pub body: Vec<Stmt>,
}

/// The kind of a program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgramKind {
    /// An expression block or one-line binding.
    Expression,
    /// An actor (ASAS): reads of other actors see the previous frame.
    Actor(ObjectId),
    /// A program run by an [`ExternalProgram`] (the Rhai tier).
    External,
}

/// A program run by another engine, with declared inputs and outputs.
pub trait ExternalProgram: Send + Sync + fmt::Debug {
    /// Runs one frame: `inputs[i]` is the value of the program's `i`-th read, and the
    /// program writes `outputs[i]` for its `i`-th output (they hold the rest values on entry).
    fn run(&self, frame: f64, time: f64, inputs: &[f64], outputs: &mut [f64])
    -> Result<(), String>;
}

/// A unit of evaluation that writes channels: an expression block, an actor or an external
/// program.
#[derive(Clone, Debug)]
pub struct Program {
    /// A name for messages (the block's name, the actor's name, or the assigned channel).
    pub name: String,
    /// The kind.
    pub kind: ProgramKind,
    /// Where it was declared.
    pub span: Span,
    /// Channels it writes, with the first statement that does.
    pub outputs: Vec<(ChannelId, Span)>,
    /// Same-frame reads (edges of the dependency graph), filled by the compiler.
    pub reads: Vec<Read>,
    /// Initial values of its slots (locals, state, message arguments).
    pub slots: Vec<f64>,
    /// Runs instead of `body` at the start frame.
    pub init: Option<Vec<Stmt>>,
    /// Runs every frame.
    pub body: Vec<Stmt>,
    /// Message handlers, run before `body`.
    pub handlers: Vec<Handler>,
    /// Outputs keep the previous frame's value unless assigned (the program is stateful).
    pub sticky: bool,
    /// Frames during which an actor runs (inclusive); `None` for always.
    pub active: Option<(f64, f64)>,
    /// The engine of an external program.
    pub external: Option<Arc<dyn ExternalProgram>>,
}

impl Program {
    /// An empty expression program.
    pub fn new(name: &str, kind: ProgramKind, span: Span) -> Self {
        Self {
            name: name.into(),
            kind,
            span,
            outputs: Vec::new(),
            reads: Vec::new(),
            slots: Vec::new(),
            init: None,
            body: Vec::new(),
            handlers: Vec::new(),
            sticky: false,
            active: None,
            external: None,
        }
    }

    /// True when the program reads something of the previous frame or keeps state.
    pub fn is_stateful(&self) -> bool {
        if self.sticky
            || self.init.is_some()
            || !self.handlers.is_empty()
            || matches!(self.kind, ProgramKind::Actor(_))
        {
            return true;
        }
        let mut prev = false;
        let mut f = |e: &Expr| prev |= matches!(e, Expr::Prev(_));
        visit_stmts(&self.body, &mut f);
        prev
    }

    /// Every statement list of the program.
    pub fn all_stmts(&self) -> impl Iterator<Item = &[Stmt]> {
        std::iter::once(self.body.as_slice())
            .chain(self.init.as_deref())
            .chain(self.handlers.iter().map(|h| h.body.as_slice()))
    }
}

/// Scene-wide settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Frames per second (default 24).
    pub fps: f64,
    /// First frame (default 1).
    pub start: f64,
    /// Last frame (default 100).
    pub end: f64,
    /// Seed of `random` and of actors' random numbers.
    pub seed: u64,
    /// Output image size in pixels (default 640 × 480).
    pub image_size: (u32, u32),
    /// Background colour, linear RGBA in `[0, 1]` (default opaque black).
    pub background: [f64; 4],
    /// The active camera (default: the first camera declared).
    pub camera: Option<ObjectId>,
}

impl Settings {
    /// The defaults.
    pub const DEFAULT: Settings = Settings {
        fps: 24.0,
        start: 1.0,
        end: 100.0,
        seed: 0,
        image_size: (640, 480),
        background: [0.0, 0.0, 0.0, 1.0],
        camera: None,
    };
}

impl Default for Settings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One step of a dependency cycle: `reader` reads `channel` at `span`.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleStep {
    /// What reads: the assigned channel's name, or the program's name.
    pub reader: String,
    /// The channel read.
    pub channel: String,
    /// Where.
    pub span: Span,
}

/// A load-time error of the scene model.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildError {
    /// Two programs write one channel.
    TwoWriters {
        /// The channel.
        channel: String,
        /// The first writer.
        first: Span,
        /// The second writer.
        second: Span,
    },
    /// Same-frame reads form a cycle; the steps are in reading order and the last one reads a
    /// channel written by the first.
    Cycle {
        /// The cycle.
        steps: Vec<CycleStep>,
    },
    /// Objects are their own ancestors.
    ParentCycle {
        /// The objects, child first.
        objects: Vec<String>,
        /// The declaration of the first.
        span: Span,
    },
    /// A time-shifted read of a channel whose value depends on earlier frames.
    StatefulTimeRead {
        /// The channel.
        channel: String,
        /// The read.
        span: Span,
    },
    /// An index in the description is out of range (a bug of the producer).
    BadReference {
        /// What was referenced.
        what: String,
    },
    /// A problem of the node graph.
    Node(crate::node::NodeError),
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuildError::TwoWriters { channel, .. } => {
                write!(
                    f,
                    "channel `{channel}` is written by two programs; a channel has exactly one driver"
                )
            }
            BuildError::Cycle { steps } => {
                write!(f, "dependency cycle between channels: ")?;
                for s in steps {
                    write!(f, "{} reads {} → ", s.reader, s.channel)?;
                }
                if let Some(s) = steps.first() {
                    write!(f, "{}", s.reader)?;
                }
                Ok(())
            }
            BuildError::ParentCycle { objects, .. } => {
                write!(f, "objects are their own parents: {}", objects.join(" → "))
            }
            BuildError::StatefulTimeRead { channel, .. } => write!(
                f,
                "`{channel}` depends on earlier frames (state, prev, sticky outputs or actors) and cannot be read at another frame; use prev({channel})"
            ),
            BuildError::BadReference { what } => {
                write!(f, "internal error: bad reference to {what}")
            }
            BuildError::Node(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for BuildError {}

/// A checked, scheduled scene, ready for [`crate::Evaluator`].
#[derive(Debug)]
pub struct Scene {
    /// Settings.
    pub settings: Settings,
    /// Objects.
    pub objects: Vec<Object>,
    /// Channels.
    pub channels: Vec<Channel>,
    /// Programs, in declaration order.
    pub programs: Vec<Program>,
    /// Message names.
    pub messages: Vec<String>,
    /// The dataflow graph.
    pub nodes: NodeGraph,
    /// Named outputs of the node graph: `(name, node, output index)`.
    pub outputs: Vec<(String, usize, usize)>,
    pub(crate) order: Vec<u32>,
    pub(crate) object_order: Vec<usize>,
    pub(crate) stateful: bool,
    pub(crate) tracked: Vec<u32>,
    pub(crate) rest: Vec<f64>,
    pub(crate) init_outputs: Vec<u32>,
    avar_lookup: NameMap<ChannelId>,
    objects_by_name: NameMap<ObjectId>,
}

/// The index in [`TRANSFORM_CHANNELS`] of the canonical attribute name `attr`, if it is one.
fn transform_index(attr: &str) -> Option<usize> {
    TRANSFORM_CHANNELS.iter().position(|(a, _)| *a == attr)
}

/// The transform channel `attr` (canonical name) of the object `obj`, if `attr` names one.
fn transform_channel(
    objects: &[Object],
    by_name: &NameMap<ObjectId>,
    obj: &str,
    attr: &str,
) -> Option<ChannelId> {
    let k = transform_index(attr)?;
    let id = by_name.get(obj)?;
    objects.get(id.index()).map(|o| o.transform[k])
}

impl Scene {
    /// The channel called `name` (`object.attr`, aliases such as `ball.translateX` included).
    pub fn channel(&self, name: &str) -> Option<ChannelId> {
        if let Some(c) = self.avar_lookup.get(name) {
            return Some(*c);
        }
        let (obj, attr) = name.rsplit_once('.')?;
        transform_channel(&self.objects, &self.objects_by_name, obj, canonical_attr(attr))
    }

    /// The object called `name`.
    pub fn object(&self, name: &str) -> Option<ObjectId> {
        self.objects_by_name.get(name).copied()
    }

    /// True when some value depends on earlier frames, so that frames are computed by replay.
    pub fn is_stateful(&self) -> bool {
        self.stateful
    }

    /// Program indices in evaluation order.
    pub fn schedule(&self) -> &[u32] {
        &self.order
    }
}

/// Builds a [`Scene`]: add objects, channels and programs, then [`SceneBuilder::build`].
#[derive(Debug, Default)]
pub struct SceneBuilder {
    /// Settings.
    pub settings: Settings,
    objects: Vec<Object>,
    channels: Vec<Channel>,
    programs: Vec<Program>,
    messages: Vec<String>,
    /// The dataflow graph.
    pub nodes: NodeGraph,
    outputs: Vec<(String, usize, usize)>,
    /// Avars by full name (`object.attr`); transform channels are found through their object.
    avar_lookup: NameMap<ChannelId>,
    objects_by_name: NameMap<ObjectId>,
    errors: Vec<BuildError>,
}

impl SceneBuilder {
    /// An empty scene with default settings.
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes room for `objects` more objects and their transform channels (a hint for large
    /// scenes: the tables then do not grow and rehash while the objects are added).
    pub fn reserve_objects(&mut self, objects: usize) {
        let channels = objects.saturating_mul(TRANSFORM_CHANNELS.len());
        self.objects.reserve(objects);
        self.objects_by_name.reserve(objects);
        self.channels.reserve(channels);
    }

    /// Adds an object with its nine transform channels; `None` if the name is taken.
    pub fn add_object(&mut self, name: &str, span: Span) -> Option<ObjectId> {
        if self.objects_by_name.contains_key(name) {
            return None;
        }
        let id = ObjectId(self.objects.len() as u32);
        let mut transform = [ChannelId(0); 9];
        for (k, (attr, rest)) in TRANSFORM_CHANNELS.iter().enumerate() {
            transform[k] = self.push_channel(id, name, attr, *rest, span);
        }
        self.objects.push(Object {
            name: name.into(),
            parent: None,
            transform,
            avars: Vec::new(),
            rotate_order: RotateOrder::Xyz,
            geometry: None,
            camera: None,
            span,
        });
        self.objects_by_name.insert(name.into(), id);
        Some(id)
    }

    fn push_channel(
        &mut self,
        object: ObjectId,
        obj_name: &str,
        attr: &str,
        rest: f64,
        span: Span,
    ) -> ChannelId {
        let id = ChannelId(self.channels.len() as u32);
        let mut name = String::with_capacity(obj_name.len() + 1 + attr.len());
        name.push_str(obj_name);
        name.push('.');
        name.push_str(attr);
        self.channels.push(Channel { name, object, rest, track: None, writer: None, span });
        id
    }

    /// Adds an avar to an object; `None` if the object has a channel of that name already.
    pub fn add_avar(
        &mut self,
        object: ObjectId,
        attr: &str,
        rest: f64,
        span: Span,
    ) -> Option<ChannelId> {
        let obj_name = self.objects.get(object.index())?.name.clone();
        let canon = canonical_attr(attr);
        if transform_index(canon).is_some()
            || get_joined(&self.avar_lookup, &obj_name, canon).is_some()
        {
            return None;
        }
        let id = self.push_channel(object, &obj_name, attr, rest, span);
        self.avar_lookup.insert(self.channels[id.index()].name.clone(), id);
        self.objects[object.index()].avars.push((attr.into(), id));
        Some(id)
    }

    /// The object called `name`.
    pub fn object(&self, name: &str) -> Option<ObjectId> {
        self.objects_by_name.get(name).copied()
    }

    /// An object, for changing its parent, rotation order, geometry or camera data.
    pub fn object_mut(&mut self, id: ObjectId) -> Option<&mut Object> {
        self.objects.get_mut(id.index())
    }

    /// An object.
    pub fn object_ref(&self, id: ObjectId) -> Option<&Object> {
        self.objects.get(id.index())
    }

    /// The channel `attr` of `object` (aliases included).
    pub fn channel(&self, object: ObjectId, attr: &str) -> Option<ChannelId> {
        let obj = self.objects.get(object.index())?;
        let canon = canonical_attr(attr);
        if let Some(k) = transform_index(canon) {
            return Some(obj.transform[k]);
        }
        get_joined(&self.avar_lookup, &obj.name, canon)
    }

    /// A channel.
    pub fn channel_ref(&self, id: ChannelId) -> Option<&Channel> {
        self.channels.get(id.index())
    }

    /// Changes a channel's rest value.
    pub fn set_rest(&mut self, id: ChannelId, rest: f64) {
        if let Some(c) = self.channels.get_mut(id.index()) {
            c.rest = rest;
        }
    }

    /// Gives a channel its track.
    pub fn set_track(&mut self, id: ChannelId, track: Track) {
        if let Some(c) = self.channels.get_mut(id.index()) {
            c.track = Some(Arc::new(track));
        }
    }

    /// The number of a message name (created on first use).
    pub fn message(&mut self, name: &str) -> u32 {
        if let Some(i) = self.messages.iter().position(|m| m == name) {
            return i as u32;
        }
        self.messages.push(name.into());
        (self.messages.len() - 1) as u32
    }

    /// The number of programs added so far (the index the next one gets).
    pub fn program_count(&self) -> usize {
        self.programs.len()
    }

    /// A program added earlier.
    pub fn program_mut(&mut self, index: usize) -> Option<&mut Program> {
        self.programs.get_mut(index)
    }

    /// Adds a program and claims its outputs; returns its index. A channel that already has
    /// a writer records a [`BuildError::TwoWriters`], reported by [`SceneBuilder::build`].
    pub fn add_program(&mut self, program: Program) -> u32 {
        let index = self.programs.len() as u32;
        for &(ch, span) in &program.outputs {
            match self.channels.get_mut(ch.index()) {
                Some(c) => match c.writer {
                    Some((_, first)) => self.errors.push(BuildError::TwoWriters {
                        channel: c.name.clone(),
                        first,
                        second: span,
                    }),
                    None => c.writer = Some((index, span)),
                },
                None => self
                    .errors
                    .push(BuildError::BadReference { what: format!("channel {}", ch.index()) }),
            }
        }
        self.programs.push(program);
        index
    }

    /// Names a node output as a scene output.
    pub fn add_output(&mut self, name: &str, node: usize, output: usize) {
        self.outputs.push((name.into(), node, output));
    }

    /// Checks the scene and schedules it. Every error found is returned.
    pub fn build(self) -> Result<Scene, Vec<BuildError>> {
        let mut errors = self.errors;
        let n_ch = self.channels.len();
        // Programs: reads must be in range; collect writer edges.
        for p in &self.programs {
            for r in &p.reads {
                if r.channel.index() >= n_ch {
                    errors.push(BuildError::BadReference {
                        what: format!("channel {}", r.channel.index()),
                    });
                }
            }
            let mut bad = None;
            for stmts in p.all_stmts() {
                visit_stmts(stmts, &mut |e| match e {
                    Expr::Chan(c) | Expr::Prev(c) | Expr::At(c, _) if c.index() >= n_ch => {
                        bad = Some(c.index())
                    }
                    Expr::Local(s) if *s as usize >= p.slots.len() => bad = Some(usize::MAX),
                    _ => {}
                });
            }
            if let Some(b) = bad {
                errors.push(BuildError::BadReference {
                    what: format!("slot or channel {b} in `{}`", p.name),
                });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let writer_of = |c: ChannelId| self.channels[c.index()].writer.map(|w| w.0);

        // Kahn's algorithm over programs, ties broken by declaration order.
        let np = self.programs.len();
        let mut indeg = vec![0u32; np];
        let mut succ: Vec<Vec<u32>> = vec![Vec::new(); np];
        for (i, p) in self.programs.iter().enumerate() {
            let mut preds = BTreeSet::new();
            for r in &p.reads {
                if let Some(w) = writer_of(r.channel)
                    && w as usize != i
                {
                    preds.insert(w);
                }
            }
            for w in preds {
                indeg[i] += 1;
                succ[w as usize].push(i as u32);
            }
        }
        let mut heap: BinaryHeap<Reverse<u32>> =
            (0..np as u32).filter(|&i| indeg[i as usize] == 0).map(Reverse).collect();
        let mut order = Vec::with_capacity(np);
        while let Some(Reverse(i)) = heap.pop() {
            order.push(i);
            for &s in &succ[i as usize] {
                indeg[s as usize] -= 1;
                if indeg[s as usize] == 0 {
                    heap.push(Reverse(s));
                }
            }
        }
        if order.len() < np {
            errors.extend(find_cycles(&self.programs, &self.channels, &indeg));
        }

        // Time-shifted reads need stateless upstream closures.
        let stateful_prog: Vec<bool> = self.programs.iter().map(Program::is_stateful).collect();
        if errors.is_empty() {
            let mut closure_stateful = vec![false; np];
            for &i in &order {
                let p = &self.programs[i as usize];
                let mut s = stateful_prog[i as usize];
                for r in &p.reads {
                    if let Some(w) = writer_of(r.channel)
                        && w != i
                    {
                        s |= closure_stateful[w as usize];
                    }
                }
                closure_stateful[i as usize] = s;
            }
            for p in &self.programs {
                for stmts in p.all_stmts() {
                    visit_stmts(stmts, &mut |e| {
                        if let Expr::At(c, _) = e
                            && let Some(w) = writer_of(*c)
                            && closure_stateful[w as usize]
                        {
                            errors.push(BuildError::StatefulTimeRead {
                                channel: self.channels[c.index()].name.clone(),
                                span: p.span,
                            });
                        }
                    });
                }
            }
        }

        // Object hierarchy order (parents first) and parent cycles.
        let no = self.objects.len();
        let mut object_order = Vec::with_capacity(no);
        let mut state = vec![0u8; no];
        for start in 0..no {
            if state[start] != 0 {
                continue;
            }
            let mut chain = Vec::new();
            let mut cur = Some(start);
            while let Some(c) = cur {
                if state[c] == 2 {
                    break;
                }
                if state[c] == 1 {
                    let pos = chain.iter().position(|&x| x == c).unwrap_or(0);
                    let objects = chain[pos..]
                        .iter()
                        .map(|&k: &usize| self.objects[k].name.clone())
                        .collect();
                    errors.push(BuildError::ParentCycle { objects, span: self.objects[c].span });
                    break;
                }
                state[c] = 1;
                chain.push(c);
                cur = self.objects[c].parent.map(|p| p.index()).filter(|&p| p < no);
            }
            for &c in chain.iter().rev() {
                state[c] = 2;
                object_order.push(c);
            }
        }

        let mut nodes = self.nodes;
        if let Err(e) = nodes.finish(&self.channels) {
            errors.push(BuildError::Node(e));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut stateful = stateful_prog.iter().any(|&s| s);
        // Any prev() in node parameters also needs the previous frame.
        stateful |= nodes.reads_prev();
        let tracked =
            (0..n_ch as u32).filter(|&c| self.channels[c as usize].track.is_some()).collect();
        let rest = self.channels.iter().map(|c| c.rest).collect();
        let mut init_outputs = Vec::new();
        for p in &self.programs {
            if let Some(init) = &p.init {
                collect_assigned(init, &mut init_outputs);
            }
        }
        init_outputs.sort_unstable();
        init_outputs.dedup();
        Ok(Scene {
            settings: self.settings,
            objects: self.objects,
            channels: self.channels,
            programs: self.programs,
            messages: self.messages,
            nodes,
            outputs: self.outputs,
            order,
            object_order,
            stateful,
            tracked,
            rest,
            init_outputs,
            avar_lookup: self.avar_lookup,
            objects_by_name: self.objects_by_name,
        })
    }
}

fn collect_assigned(stmts: &[Stmt], out: &mut Vec<u32>) {
    for s in stmts {
        match s {
            Stmt::Chan(c, _) => out.push(c.0),
            Stmt::If(_, a, b) => {
                collect_assigned(a, out);
                collect_assigned(b, out);
            }
            _ => {}
        }
    }
}

/// Finds concrete cycles among the programs left with a positive in-degree by Kahn's
/// algorithm: walks backwards along unfinished predecessors until a program repeats.
fn find_cycles(programs: &[Program], channels: &[Channel], indeg: &[u32]) -> Vec<BuildError> {
    let np = programs.len();
    let mut done = vec![false; np];
    let mut errors = Vec::new();
    let mut seen_sets: Vec<Vec<u32>> = Vec::new();
    for start in 0..np {
        if indeg[start] == 0 || done[start] {
            continue;
        }
        // Walk: from program v, step to a program u that v reads and that is unfinished.
        let mut path: Vec<(u32, Read)> = Vec::new();
        let mut pos_of: HashMap<u32, usize> = HashMap::new();
        let mut v = start as u32;
        let cycle_start = loop {
            if let Some(&p) = pos_of.get(&v) {
                break Some(p);
            }
            if done[v as usize] {
                break None;
            }
            pos_of.insert(v, path.len());
            let p = &programs[v as usize];
            let next = p.reads.iter().find_map(|r| {
                let w = channels[r.channel.index()].writer?.0;
                let own = w == v && p.outputs.iter().any(|o| o.0 == r.channel);
                (indeg[w as usize] > 0 && !own).then_some((w, *r))
            });
            match next {
                Some((w, r)) => {
                    path.push((v, r));
                    v = w;
                }
                None => break None,
            }
        };
        for (u, _) in &path {
            done[*u as usize] = true;
        }
        let Some(cs) = cycle_start else { continue };
        let cyc = &path[cs..];
        let mut set: Vec<u32> = cyc.iter().map(|c| c.0).collect();
        set.sort_unstable();
        if seen_sets.contains(&set) {
            continue;
        }
        seen_sets.push(set);
        // The walk went from readers to writers; report in reading order.
        let steps = cyc
            .iter()
            .map(|(prog, r)| CycleStep {
                reader: match r.target {
                    Some(t) => channels[t.index()].name.clone(),
                    None => programs[*prog as usize].name.clone(),
                },
                channel: channels[r.channel.index()].name.clone(),
                span: r.span,
            })
            .collect();
        errors.push(BuildError::Cycle { steps });
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{BinOp, Expr, Stmt};

    fn binding(b: &mut SceneBuilder, out: ChannelId, read: ChannelId, line: u32) {
        let span = Span::new(0, line * 10, line * 10 + 5);
        let mut p = Program::new(
            &b.channel_ref(out).map_or(String::new(), |c| c.name.clone()),
            ProgramKind::Expression,
            span,
        );
        p.outputs = vec![(out, span)];
        p.reads = vec![Read { channel: read, span, target: Some(out) }];
        p.body = vec![Stmt::Chan(
            out,
            Expr::Bin(BinOp::Add, Box::new(Expr::Chan(read)), Box::new(Expr::Const(1.0))),
        )];
        b.add_program(p);
    }

    #[test]
    fn build_reports_the_whole_cycle_in_reading_order() {
        let mut b = SceneBuilder::new();
        let objs: Vec<ObjectId> =
            ["a", "b", "c"].iter().map(|n| b.add_object(n, Span::default()).unwrap()).collect();
        let tx: Vec<ChannelId> =
            objs.iter().map(|&o| b.channel(o, "translateX").unwrap()).collect();
        binding(&mut b, tx[0], tx[1], 1);
        binding(&mut b, tx[1], tx[2], 2);
        binding(&mut b, tx[2], tx[0], 3);
        let errs = b.build().unwrap_err();
        let BuildError::Cycle { steps } = &errs[0] else { panic!("{errs:?}") };
        let names: Vec<(&str, &str)> =
            steps.iter().map(|s| (s.reader.as_str(), s.channel.as_str())).collect();
        assert_eq!(names, [("a.tx", "b.tx"), ("b.tx", "c.tx"), ("c.tx", "a.tx")]);
    }

    #[test]
    fn build_schedules_by_dependency_not_declaration() {
        let mut b = SceneBuilder::new();
        let objs: Vec<ObjectId> =
            ["a", "b", "c"].iter().map(|n| b.add_object(n, Span::default()).unwrap()).collect();
        let tx: Vec<ChannelId> = objs.iter().map(|&o| b.channel(o, "tx").unwrap()).collect();
        binding(&mut b, tx[2], tx[1], 1); // c = b + 1
        binding(&mut b, tx[1], tx[0], 2); // b = a + 1
        let scene = b.build().unwrap();
        assert_eq!(scene.schedule(), &[1, 0]);
        let mut ev = crate::Evaluator::new(scene);
        let v = ev.values(1.0).unwrap();
        assert_eq!((v[tx[1].index()], v[tx[2].index()]), (1.0, 2.0));
    }

    #[test]
    fn channels_are_found_by_object_and_by_full_name() {
        let mut b = SceneBuilder::new();
        let a = b.add_object("a", Span::default()).unwrap();
        let dotted = b.add_object("rig.arm", Span::default()).unwrap();
        let open = b.add_avar(a, "open", 0.5, Span::default()).unwrap();
        // An avar may not shadow a transform channel, under its own name or an alias.
        assert_eq!(b.add_avar(a, "ty", 0.0, Span::default()), None);
        assert_eq!(b.add_avar(a, "translateZ", 0.0, Span::default()), None);
        assert_eq!(b.add_avar(a, "open", 0.0, Span::default()), None);
        let ry = b.channel(a, "rotateY").unwrap();
        assert_eq!(b.channel(a, "ry"), Some(ry));
        assert_eq!(b.channel(a, "open"), Some(open));
        assert_eq!(b.channel(a, "shut"), None);
        let arm_sz = b.channel(dotted, "sz").unwrap();
        let scene = b.build().unwrap();
        assert_eq!(scene.channel("a.open"), Some(open));
        assert_eq!(scene.channel("a.ry"), Some(ry));
        assert_eq!(scene.channel("a.rotateY"), Some(ry));
        assert_eq!(scene.channel("rig.arm.sz"), Some(arm_sz));
        assert_eq!(scene.channel("rig.arm.scaleZ"), Some(arm_sz));
        assert_eq!(scene.channels[arm_sz.index()].name, "rig.arm.sz");
        assert_eq!(scene.channels[arm_sz.index()].rest, 1.0);
        for missing in ["a.shut", "b.tx", "a", "", "a.", ".tx", "rig.tx"] {
            assert_eq!(scene.channel(missing), None, "{missing}");
        }
    }

    #[test]
    fn two_writers_are_refused() {
        let mut b = SceneBuilder::new();
        let o = b.add_object("a", Span::default()).unwrap();
        let (x, y) = (b.channel(o, "tx").unwrap(), b.channel(o, "ty").unwrap());
        binding(&mut b, x, y, 1);
        binding(&mut b, x, y, 2);
        assert!(matches!(b.build().unwrap_err()[0], BuildError::TwoWriters { .. }));
    }
}
