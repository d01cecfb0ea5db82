//! Evaluation of a built [`Scene`] at any frame.
//!
//! Each frame: channels with tracks are sampled, then the programs run in dependency order
//! (never text order), then the object hierarchy, the camera and the requested node outputs
//! are computed.
//!
//! # Random access
//! A stateless scene evaluates any frame directly, fractional frames included. In a stateful
//! scene (state, `prev`, sticky outputs, actors) the value at frame `f` is *defined* as the
//! result of a replay from the start frame; the evaluator keeps checkpoints every
//! [`CHECKPOINT_INTERVAL`] frames and the last frame computed, so a request costs at most that
//! many frames of replay and a sequential run costs one step per frame. Both paths run the
//! same code on the same inputs, so they give bit-identical values.
//!
//! # The start frame
//! Before the start frame every channel has its rest value. At the start frame `init` blocks
//! run instead of their bodies, and `prev(x)` gives the value `x` takes at the start frame if
//! an `init` block assigns it (the start frame is evaluated twice to know it), otherwise the
//! rest value.
//!
//! # Actors
//! Messages sent at frame `f` are delivered at `f + 1`, to each actor in the order (sender's
//! declaration index, send sequence number); handlers run before `every frame`. An actor reads
//! other actors' channels as they were at the end of the previous frame.

use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use geom::{DMat4, DVec3, Mesh};
use rayon::prelude::*;

use crate::expr::{
    Ctx, ExprFn, Message, StmtFn, TimeReader, compile_block, compile_expr, run_block,
};
use crate::model::LookAt;
use crate::node::{Input, NodeError, Value, trs_matrix};
use crate::{ChannelId, ExternalProgram, ObjectId, Scene, Span};

/// Frames between two checkpoints of a stateful scene.
pub const CHECKPOINT_INTERVAL: i64 = 32;

/// Deepest nesting of time-shifted reads (`a.x@(t)` reading `b.y@(u)` …).
pub const MAX_TIME_READ_DEPTH: u32 = 32;

/// An error while evaluating a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum EvalError {
    /// A stateful scene was asked for a frame before its start.
    BeforeStart {
        /// The frame asked for.
        frame: f64,
        /// The scene's start frame.
        start: f64,
    },
    /// A stateful scene was asked for a fractional frame.
    FractionalFrame {
        /// The frame asked for.
        frame: f64,
    },
    /// A program failed (the external tier: an operation limit, a script error).
    Program {
        /// The program's name.
        program: String,
        /// The frame.
        frame: f64,
        /// What failed.
        message: String,
        /// The program's declaration.
        span: Span,
    },
    /// Time-shifted reads nest too deeply, usually `a.x@t` needing `a.x@t` itself.
    TimeRecursion {
        /// The channel whose read recursed.
        channel: String,
        /// The frame asked for.
        frame: f64,
    },
    /// A node failed.
    Node(NodeError),
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::BeforeStart { frame, start } => {
                write!(
                    f,
                    "frame {frame} is before the scene's start frame {start}, and the scene has state"
                )
            }
            EvalError::FractionalFrame { frame } => {
                write!(
                    f,
                    "frame {frame} is fractional, but the scene has state and is evaluated frame by frame"
                )
            }
            EvalError::Program { program, frame, message, .. } => {
                write!(f, "`{program}` failed at frame {frame}: {message}")
            }
            EvalError::TimeRecursion { channel, frame } => {
                write!(
                    f,
                    "reading `{channel}` at frame {frame} needs itself (time-shifted reads nest more than {MAX_TIME_READ_DEPTH} deep)"
                )
            }
            EvalError::Node(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for EvalError {}

/// An object's transforms at one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectPose {
    /// Local matrix `T · R · S` relative to the parent.
    pub local: DMat4,
    /// World matrix: the parent's world matrix times `local`.
    pub world: DMat4,
    /// The object's geometry node output, if it has one.
    pub geometry: Option<Arc<Mesh>>,
}

/// The active camera at one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraView {
    /// The camera object.
    pub object: ObjectId,
    /// Eye position in world space.
    pub eye: DVec3,
    /// The point looked at, for aimed cameras.
    pub target: Option<DVec3>,
    /// World-to-camera matrix (the camera looks down −Z, Y up).
    pub view: DMat4,
    /// Vertical field of view in radians.
    pub fov_y: f64,
    /// Near clipping distance.
    pub near: f64,
    /// Far clipping distance.
    pub far: f64,
}

/// Everything the scene gives at one frame.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The frame number.
    pub frame: f64,
    /// `frame / fps` in seconds.
    pub time: f64,
    /// Frames per second.
    pub fps: f64,
    /// Output image size in pixels.
    pub image_size: (u32, u32),
    /// Background colour (linear RGBA).
    pub background: [f64; 4],
    /// One value per channel, indexed by [`ChannelId::index`]. Rotations are in degrees.
    pub values: Vec<f64>,
    /// One pose per object, indexed by [`ObjectId::index`].
    pub objects: Vec<ObjectPose>,
    /// The active camera.
    pub camera: Option<CameraView>,
    /// The scene's named node outputs, then the line outputs ([`Value::Lines`]: lattice
    /// cages) of the nodes each object's geometry is computed from, named `OBJECT.NODE`, in
    /// object order, then node order, in the object's local space (the mesh's).
    pub outputs: Vec<(String, Value)>,
}

impl Frame {
    /// The value of a channel.
    pub fn value(&self, id: ChannelId) -> f64 {
        self.values.get(id.index()).copied().unwrap_or(f64::NAN)
    }
}

/// Counters of the work done, for tests and benchmarks.
#[derive(Debug, Default)]
pub struct Stats {
    /// Frames stepped (including replays).
    pub steps: AtomicUsize,
    /// Node evaluations.
    pub node_evals: AtomicUsize,
}

#[derive(Clone, Debug)]
struct State {
    frame: i64,
    values: Vec<f64>,
    slots: Vec<Vec<f64>>,
    outbox: Vec<Message>,
}

struct Compiled {
    init: Option<Vec<StmtFn>>,
    body: Vec<StmtFn>,
    handlers: Vec<(u32, u32, u32, Vec<StmtFn>)>,
    outputs: Vec<usize>,
    sticky: bool,
    active: Option<(f64, f64)>,
    external: Option<Arc<dyn ExternalProgram>>,
    inputs: Vec<usize>,
}

/// One entry of the per-frame plan, in schedule order: a stateless one-line binding runs as
/// a bare expression without the program machinery (the common case: the same driver on
/// thousands of channels), anything else as a program.
enum PlanStep {
    Simple(usize, ExprFn),
    Program(u32),
}

type NodeResult = Result<(usize, Arc<Vec<Value>>), EvalError>;
type NodeCache = HashMap<(usize, u64), (u64, Arc<Vec<Value>>)>;

/// Evaluates a scene; owns it.
pub struct Evaluator {
    scene: Scene,
    programs: Vec<Compiled>,
    plan: Vec<PlanStep>,
    node_inputs: Vec<Vec<Option<Vec<ExprFn>>>>,
    checkpoints: BTreeMap<i64, State>,
    last: Option<State>,
    closures: std::sync::Mutex<HashMap<u32, Arc<Vec<u32>>>>,
    node_cache: std::sync::Mutex<NodeCache>,
    node_version: Vec<u64>,
    /// Work counters.
    pub stats: Stats,
}

impl fmt::Debug for Evaluator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Evaluator")
            .field("channels", &self.scene.channels.len())
            .finish_non_exhaustive()
    }
}

impl Evaluator {
    /// Compiles the scene's programs and node parameters.
    pub fn new(scene: Scene) -> Self {
        let programs = scene
            .programs
            .iter()
            .map(|p| Compiled {
                init: p.init.as_deref().map(compile_block),
                body: compile_block(&p.body),
                handlers: p
                    .handlers
                    .iter()
                    .map(|h| (h.msg, h.first_arg, h.arity, compile_block(&h.body)))
                    .collect(),
                outputs: p.outputs.iter().map(|o| o.0.index()).collect(),
                sticky: p.is_stateful(),
                active: p.active,
                external: p.external.clone(),
                inputs: p.reads.iter().map(|r| r.channel.index()).collect(),
            })
            .collect();
        let node_inputs = scene
            .nodes
            .instances
            .iter()
            .map(|n| {
                n.inputs
                    .iter()
                    .map(|i| match i {
                        Input::Expr(es) => Some(es.iter().map(compile_expr).collect()),
                        _ => None,
                    })
                    .collect()
            })
            .collect();
        let plan = scene
            .order
            .iter()
            .map(|&pi| {
                let p = &scene.programs[pi as usize];
                match p.body.as_slice() {
                    [crate::expr::Stmt::Chan(c, e)]
                        if !p.is_stateful()
                            && p.external.is_none()
                            && p.slots.is_empty()
                            && p.active.is_none() =>
                    {
                        PlanStep::Simple(c.index(), compile_expr(e))
                    }
                    _ => PlanStep::Program(pi),
                }
            })
            .collect();
        let node_version = vec![0; scene.nodes.instances.len()];
        Self {
            scene,
            programs,
            plan,
            node_inputs,
            checkpoints: BTreeMap::new(),
            last: None,
            closures: std::sync::Mutex::new(HashMap::new()),
            node_cache: std::sync::Mutex::new(HashMap::new()),
            node_version,
            stats: Stats::default(),
        }
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The channel values at `frame` (no hierarchy, camera or nodes): the fast path.
    pub fn values(&mut self, frame: f64) -> Result<Vec<f64>, EvalError> {
        if !self.scene.stateful {
            let mut values = self.scene.rest.clone();
            let mut slots = self.fresh_slots();
            self.step(frame, &self.scene.rest, &mut slots, &[], false, &mut values, 0)?;
            return Ok(values);
        }
        let f = self.check_frame(frame)?;
        let state = self.state_at(f)?;
        Ok(state.values.clone())
    }

    /// Everything at `frame`.
    pub fn evaluate(&mut self, frame: f64) -> Result<Frame, EvalError> {
        let values = self.values(frame)?;
        let prev = if self.scene.stateful && self.scene.nodes.reads_prev() {
            if frame > self.scene.settings.start {
                self.values(frame - 1.0)?
            } else {
                self.scene.rest.clone()
            }
        } else {
            self.scene.rest.clone()
        };
        self.frame_from_values(frame, values, &prev)
    }

    /// Channel values for many frames: stateless scenes in parallel, stateful ones in order.
    /// The results are identical either way.
    pub fn values_many(&mut self, frames: &[f64]) -> Result<Vec<Vec<f64>>, EvalError> {
        let mut rows = Vec::new();
        self.values_many_into(frames, &mut rows)?;
        Ok(rows)
    }

    /// [`Evaluator::values_many`] into `rows`, reusing its rows' memory: `rows` ends with one
    /// row per frame, each as long as the scene has channels. For repeated evaluation of
    /// the same frames (a playback cache, a driver loop) this saves allocating and first
    /// touching every row again, which for large scenes costs as much as evaluating.
    /// On error `rows` holds unspecified values.
    pub fn values_many_into(
        &mut self,
        frames: &[f64],
        rows: &mut Vec<Vec<f64>>,
    ) -> Result<(), EvalError> {
        rows.truncate(frames.len());
        rows.resize_with(frames.len(), Vec::new);
        if self.scene.stateful || self.scene.programs.iter().any(|p| p.external.is_some()) {
            for (row, &f) in rows.iter_mut().zip(frames) {
                let v = self.values(f)?;
                row.clear();
                row.extend_from_slice(&v);
            }
            return Ok(());
        }
        let this = &*self;
        // Slots are scratch in a stateless scene: each worker keeps one set and resets only the
        // programs that have slots before each frame (most bindings have none), so a frame
        // costs no allocation.
        let with_slots: Vec<usize> = (0..this.scene.programs.len())
            .filter(|&i| !this.scene.programs[i].slots.is_empty())
            .collect();
        rows.par_iter_mut().zip(frames.par_iter()).try_for_each_init(
            || this.fresh_slots(),
            |slots, (values, &f)| {
                for &i in &with_slots {
                    slots[i].copy_from_slice(&this.scene.programs[i].slots);
                }
                values.clear();
                values.extend_from_slice(&this.scene.rest);
                this.step(f, &this.scene.rest, slots, &[], false, values, 0)?;
                Ok(())
            },
        )
    }

    /// Every program's slots at their initial values.
    fn fresh_slots(&self) -> Vec<Vec<f64>> {
        self.scene.programs.iter().map(|p| p.slots.clone()).collect()
    }

    fn check_frame(&self, frame: f64) -> Result<i64, EvalError> {
        if frame.fract() != 0.0 || !frame.is_finite() {
            return Err(EvalError::FractionalFrame { frame });
        }
        if frame < self.scene.settings.start {
            return Err(EvalError::BeforeStart { frame, start: self.scene.settings.start });
        }
        Ok(frame as i64)
    }

    fn start_state(&self) -> Result<State, EvalError> {
        let s = &self.scene;
        let start = s.settings.start;
        let fresh = || -> Vec<Vec<f64>> { s.programs.iter().map(|p| p.slots.clone()).collect() };
        let mut slots = fresh();
        let mut values = s.rest.clone();
        let mut outbox = self.step(start, &s.rest, &mut slots, &[], true, &mut values, 0)?;
        if !s.init_outputs.is_empty() {
            let mut prev = s.rest.clone();
            for &c in &s.init_outputs {
                prev[c as usize] = values[c as usize];
            }
            slots = fresh();
            values.copy_from_slice(&s.rest);
            outbox = self.step(start, &prev, &mut slots, &[], true, &mut values, 0)?;
        }
        self.stats.steps.fetch_add(1, Ordering::Relaxed);
        Ok(State { frame: start as i64, values, slots, outbox })
    }

    fn state_at(&mut self, f: i64) -> Result<&State, EvalError> {
        let mut state = match self.last.take() {
            Some(l) if l.frame <= f => l,
            other => {
                self.last = other;
                if let Some((_, cp)) = self.checkpoints.range(..=f).next_back() {
                    cp.clone()
                } else {
                    let s = self.start_state()?;
                    self.checkpoints.insert(s.frame, s.clone());
                    s
                }
            }
        };
        while state.frame < f {
            let next = state.frame + 1;
            let mut values = self.scene.rest.clone();
            let outbox = self.step(
                next as f64,
                &state.values,
                &mut state.slots,
                &state.outbox,
                false,
                &mut values,
                0,
            )?;
            self.stats.steps.fetch_add(1, Ordering::Relaxed);
            state.values = values;
            state.outbox = outbox;
            state.frame = next;
            let start = self.scene.settings.start as i64;
            if (next - start) % CHECKPOINT_INTERVAL == 0 {
                self.checkpoints.entry(next).or_insert_with(|| state.clone());
            }
        }
        Ok(self.last.insert(state))
    }

    /// Forgets checkpoints and cached frames (after an edit of the scene's tracks).
    pub fn invalidate(&mut self) {
        self.checkpoints.clear();
        self.last = None;
        if let Ok(mut c) = self.node_cache.lock() {
            c.clear();
        }
    }

    /// Replaces a channel's track (an edit, such as a moved key) and marks what depends on it
    /// dirty: checkpoints and cached frames, and the cached outputs of nodes whose parameters
    /// read channels.
    pub fn set_track(&mut self, channel: ChannelId, track: crate::Track) {
        if let Some(c) = self.scene.channels.get_mut(channel.index()) {
            c.track = Some(Arc::new(track));
        }
        if !self.scene.tracked.contains(&(channel.index() as u32)) {
            self.scene.tracked.push(channel.index() as u32);
            self.scene.tracked.sort_unstable();
        }
        self.checkpoints.clear();
        self.last = None;
        let readers: Vec<usize> = (0..self.scene.nodes.instances.len())
            .filter(|&i| {
                self.scene.nodes.instances[i].inputs.iter().any(|x| matches!(x, Input::Expr(_)))
            })
            .collect();
        for i in readers {
            self.mark_node_dirty(i);
        }
    }

    /// Replaces a constant input of a node and marks the node and everything downstream dirty.
    pub fn set_node_input(&mut self, node: usize, input: usize, value: Value) {
        if let Some(slot) =
            self.scene.nodes.instances.get_mut(node).and_then(|n| n.inputs.get_mut(input))
        {
            *slot = Input::Const(value);
            if let Some(v) = self.node_inputs.get_mut(node).and_then(|n| n.get_mut(input)) {
                *v = None;
            }
            self.mark_node_dirty(node);
        }
    }

    /// Bumps the version of `node` and of its whole downstream closure (push-dirty).
    pub fn mark_node_dirty(&mut self, node: usize) {
        let mut stack = vec![node];
        let mut seen = vec![false; self.node_version.len()];
        while let Some(n) = stack.pop() {
            if n >= seen.len() || seen[n] {
                continue;
            }
            seen[n] = true;
            self.node_version[n] += 1;
            stack.extend(self.scene.nodes.downstream[n].iter().copied());
        }
    }

    /// Runs one frame. `prev` is the previous frame's values; returns the messages sent.
    #[expect(clippy::too_many_arguments, reason = "the frame step has this many inputs")]
    fn step(
        &self,
        frame: f64,
        prev: &[f64],
        slots: &mut [Vec<f64>],
        inbox: &[Message],
        start_frame: bool,
        values: &mut [f64],
        depth: u32,
    ) -> Result<Vec<Message>, EvalError> {
        let s = &self.scene;
        for &c in &s.tracked {
            if let Some(t) = &s.channels[c as usize].track {
                values[c as usize] = t.eval(frame);
            }
        }
        let reader = AtReader { ev: self, depth: Cell::new(depth), error: RefCell::new(None) };
        let mut outbox = Vec::new();
        // Messages grouped by receiver, each group in (sender, sequence) order.
        let mut mail: Vec<&Message> = inbox.iter().collect();
        mail.sort_by_key(|m| (m.to, m.from, m.seq));
        let mut k = 0;
        while k < self.plan.len() {
            match &self.plan[k] {
                PlanStep::Program(pi) => {
                    let pi = *pi;
                    self.run_program(
                        pi,
                        frame,
                        prev,
                        &mut slots[pi as usize],
                        &mail,
                        start_frame,
                        values,
                        &reader,
                        &mut outbox,
                    )?;
                    k += 1;
                }
                PlanStep::Simple(..) => {
                    // A run of bare bindings shares one context.
                    let ctx = Ctx {
                        values: &mut *values,
                        prev,
                        locals: &mut [],
                        outbox: &mut outbox,
                        reader: &reader,
                        frame,
                        time: frame / s.settings.fps,
                        fps: s.settings.fps,
                        start: s.settings.start,
                        end: s.settings.end,
                        seed: s.settings.seed,
                        program: 0,
                    };
                    while let Some(PlanStep::Simple(out, f)) = self.plan.get(k) {
                        let v = f(&ctx);
                        if let Some(x) = ctx.values.get_mut(*out) {
                            *x = v;
                        }
                        k += 1;
                    }
                }
            }
        }
        if let Some(e) = reader.error.into_inner() {
            return Err(e);
        }
        outbox.sort_by_key(|m| (m.from, m.seq));
        Ok(outbox)
    }

    #[expect(clippy::too_many_arguments, reason = "one program's view of the frame")]
    fn run_program(
        &self,
        pi: u32,
        frame: f64,
        prev: &[f64],
        slots: &mut [f64],
        mail: &[&Message],
        start_frame: bool,
        values: &mut [f64],
        reader: &AtReader<'_>,
        outbox: &mut Vec<Message>,
    ) -> Result<(), EvalError> {
        let s = &self.scene;
        let p = &self.programs[pi as usize];
        if p.sticky {
            for &o in &p.outputs {
                values[o] = prev[o];
            }
        }
        if let Some((a, b)) = p.active
            && (frame < a || frame > b)
        {
            return Ok(());
        }
        if let Some(ext) = &p.external {
            let inputs: Vec<f64> = p.inputs.iter().map(|&c| values[c]).collect();
            let mut outs: Vec<f64> = p.outputs.iter().map(|&c| s.rest[c]).collect();
            let time = frame / s.settings.fps;
            ext.run(frame, time, &inputs, &mut outs).map_err(|message| EvalError::Program {
                program: s.programs[pi as usize].name.clone(),
                frame,
                message,
                span: s.programs[pi as usize].span,
            })?;
            for (k, &c) in p.outputs.iter().enumerate() {
                values[c] = outs[k];
            }
            return Ok(());
        }
        let mut ctx = Ctx {
            values,
            prev,
            locals: slots,
            outbox,
            reader,
            frame,
            time: frame / s.settings.fps,
            fps: s.settings.fps,
            start: s.settings.start,
            end: s.settings.end,
            seed: s.settings.seed,
            program: pi,
        };
        if !p.handlers.is_empty() {
            let lo = mail.partition_point(|m| m.to < pi);
            let hi = mail.partition_point(|m| m.to <= pi);
            for m in &mail[lo..hi] {
                if let Some((_, first, arity, body)) = p.handlers.iter().find(|h| h.0 == m.msg) {
                    for k in 0..*arity as usize {
                        if let Some(slot) = ctx.locals.get_mut(*first as usize + k) {
                            *slot = m.args.get(k).copied().unwrap_or(0.0);
                        }
                    }
                    run_block(body, &mut ctx);
                }
            }
        }
        match (&p.init, start_frame) {
            (Some(init), true) => run_block(init, &mut ctx),
            _ => run_block(&p.body, &mut ctx),
        }
        Ok(())
    }

    /// The upstream closure of program `p` in schedule order.
    fn closure_of(&self, p: u32) -> Arc<Vec<u32>> {
        if let Some(c) = self.closures.lock().ok().and_then(|m| m.get(&p).cloned()) {
            return c;
        }
        let s = &self.scene;
        let mut need = vec![false; s.programs.len()];
        let mut stack = vec![p];
        while let Some(q) = stack.pop() {
            if need[q as usize] {
                continue;
            }
            need[q as usize] = true;
            for r in &s.programs[q as usize].reads {
                if let Some((w, _)) = s.channels[r.channel.index()].writer {
                    stack.push(w);
                }
            }
        }
        let list: Arc<Vec<u32>> =
            Arc::new(s.order.iter().copied().filter(|&q| need[q as usize]).collect());
        if let Ok(mut m) = self.closures.lock() {
            m.insert(p, Arc::clone(&list));
        }
        list
    }

    fn frame_from_values(
        &self,
        frame: f64,
        values: Vec<f64>,
        prev: &[f64],
    ) -> Result<Frame, EvalError> {
        let s = &self.scene;
        let v = |c: ChannelId| values[c.index()];
        let mut poses: Vec<ObjectPose> =
            vec![
                ObjectPose { local: DMat4::IDENTITY, world: DMat4::IDENTITY, geometry: None };
                s.objects.len()
            ];
        for &i in &s.object_order {
            let o = &s.objects[i];
            let t = o.transform;
            let local = trs_matrix(
                DVec3::new(v(t[0]), v(t[1]), v(t[2])),
                DVec3::new(v(t[3]), v(t[4]), v(t[5])),
                DVec3::new(v(t[6]), v(t[7]), v(t[8])),
                o.rotate_order,
            );
            let world = match o.parent {
                Some(p) => poses[p.index()].world * local,
                None => local,
            };
            poses[i].local = local;
            poses[i].world = world;
        }
        // Node outputs needed: geometry of objects and named outputs.
        let mut wanted: Vec<usize> = s.objects.iter().filter_map(|o| o.geometry).collect();
        wanted.extend(s.outputs.iter().map(|o| o.1));
        let results = self.eval_nodes(frame, &values, prev, &wanted)?;
        for (i, o) in s.objects.iter().enumerate() {
            if let Some(g) = o.geometry {
                poses[i].geometry =
                    results.get(&g).and_then(|r| r.first()).and_then(|x| x.as_mesh().cloned());
            }
        }
        let mut outputs: Vec<(String, Value)> = s
            .outputs
            .iter()
            .filter_map(|(name, n, k)| {
                results.get(n).and_then(|r| r.get(*k)).map(|x| (name.clone(), x.clone()))
            })
            .collect();
        // The line outputs (lattice cages) of the nodes an object's geometry comes from.
        let g = &s.nodes;
        for o in &s.objects {
            let Some(root) = o.geometry else { continue };
            let mut seen = vec![false; g.instances.len()];
            let mut stack = vec![root];
            while let Some(i) = stack.pop() {
                if i >= seen.len() || seen[i] {
                    continue;
                }
                seen[i] = true;
                for inp in &g.instances[i].inputs {
                    if let Input::Node { node, .. } = inp {
                        stack.push(*node);
                    }
                }
            }
            for (i, _) in seen.iter().enumerate().filter(|(_, s)| **s) {
                for v in results.get(&i).into_iter().flat_map(|r| r.iter()) {
                    if let Value::Lines(l) = v {
                        let name = format!("{}.{}", o.name, g.instances[i].name);
                        outputs.push((name, Value::Lines(Arc::clone(l))));
                    }
                }
            }
        }
        let camera = s
            .settings
            .camera
            .or_else(|| s.objects.iter().position(|o| o.camera.is_some()).map(obj_id))
            .and_then(|id| {
                let o = s.objects.get(id.index())?;
                let cam = o.camera.as_ref()?;
                let world = poses[id.index()].world;
                let eye = world.transform_point3(DVec3::ZERO);
                let target = match &cam.look_at {
                    LookAt::None => None,
                    LookAt::Object(t) => Some(poses[t.index()].world.transform_point3(DVec3::ZERO)),
                    LookAt::Point(c) => {
                        let p = DVec3::new(v(c[0]), v(c[1]), v(c[2]));
                        Some(match o.parent {
                            Some(par) => poses[par.index()].world.transform_point3(p),
                            None => p,
                        })
                    }
                };
                let view = match target {
                    Some(t) if (t - eye).length_squared() > 0.0 => {
                        let fwd = (t - eye).normalize();
                        let up = if fwd.cross(DVec3::Y).length_squared() < 1e-12 {
                            DVec3::Z
                        } else {
                            DVec3::Y
                        };
                        DMat4::look_at_rh(eye, t, up)
                    }
                    _ => world.inverse(),
                };
                Some(CameraView {
                    object: id,
                    eye,
                    target,
                    view,
                    fov_y: v(cam.fov).to_radians(),
                    near: v(cam.near),
                    far: v(cam.far),
                })
            });
        Ok(Frame {
            frame,
            time: frame / s.settings.fps,
            fps: s.settings.fps,
            image_size: s.settings.image_size,
            background: s.settings.background,
            values,
            objects: poses,
            camera,
            outputs,
        })
    }

    /// Node outputs at `frame` for the `wanted` nodes and what they need (pull evaluation).
    fn eval_nodes(
        &self,
        frame: f64,
        values: &[f64],
        prev: &[f64],
        wanted: &[usize],
    ) -> Result<HashMap<usize, Arc<Vec<Value>>>, EvalError> {
        let g = &self.scene.nodes;
        let n = g.instances.len();
        let mut need = vec![false; n];
        let mut stack: Vec<usize> = wanted.iter().copied().filter(|&w| w < n).collect();
        while let Some(i) = stack.pop() {
            if need[i] {
                continue;
            }
            need[i] = true;
            for inp in &g.instances[i].inputs {
                if let Input::Node { node, .. } = inp {
                    stack.push(*node);
                }
            }
        }
        let mut results: HashMap<usize, Arc<Vec<Value>>> = HashMap::new();
        let s = &self.scene;
        for level in g.levels() {
            let todo: Vec<usize> = level.iter().copied().filter(|&i| need[i]).collect();
            let computed: Vec<NodeResult> = todo
                .par_iter()
                .map(|&i| {
                    let key = (i, if g.is_time_dependent(i) { frame.to_bits() } else { u64::MAX });
                    let version = self.node_version[i];
                    if let Ok(cache) = self.node_cache.lock()
                        && let Some((ver, out)) = cache.get(&key)
                        && *ver == version
                    {
                        return Ok((i, Arc::clone(out)));
                    }
                    let inst = &g.instances[i];
                    let mut inputs = Vec::with_capacity(inst.inputs.len());
                    for (k, inp) in inst.inputs.iter().enumerate() {
                        inputs.push(match inp {
                            Input::Node { node, output } => results
                                .get(node)
                                .and_then(|r| r.get(*output))
                                .cloned()
                                .unwrap_or(Value::Scalar(f64::NAN)),
                            Input::Const(v) => v.clone(),
                            Input::Expr(_) => {
                                let fs = self.node_inputs[i][k].as_ref();
                                let mut vals = values.to_vec();
                                let mut locals = [0.0f64; 0];
                                let mut outbox = Vec::new();
                                let reader = AtReader {
                                    ev: self,
                                    depth: Cell::new(0),
                                    error: RefCell::new(None),
                                };
                                let ctx = Ctx {
                                    values: &mut vals,
                                    prev,
                                    locals: &mut locals,
                                    outbox: &mut outbox,
                                    reader: &reader,
                                    frame,
                                    time: frame / s.settings.fps,
                                    fps: s.settings.fps,
                                    start: s.settings.start,
                                    end: s.settings.end,
                                    seed: s.settings.seed,
                                    program: u32::MAX,
                                };
                                let comps: Vec<f64> = fs
                                    .map(|f| f.iter().map(|e| e(&ctx)).collect())
                                    .unwrap_or_default();
                                if let Some(e) = reader.error.into_inner() {
                                    return Err(e);
                                }
                                if comps.len() == 3 {
                                    Value::Vec3(DVec3::new(comps[0], comps[1], comps[2]))
                                } else {
                                    Value::Scalar(comps.first().copied().unwrap_or(f64::NAN))
                                }
                            }
                        });
                    }
                    self.stats.node_evals.fetch_add(1, Ordering::Relaxed);
                    let out = inst.node.eval(&inputs).map_err(|message| {
                        EvalError::Node(NodeError::Eval {
                            node: inst.name.clone(),
                            frame,
                            message,
                            span: inst.span,
                        })
                    })?;
                    let out = Arc::new(out);
                    if let Ok(mut cache) = self.node_cache.lock() {
                        cache.insert(key, (version, Arc::clone(&out)));
                    }
                    Ok((i, out))
                })
                .collect();
            for r in computed {
                let (i, out) = r?;
                results.insert(i, out);
            }
        }
        Ok(results)
    }
}

fn obj_id(i: usize) -> ObjectId {
    ObjectId::from_index(i)
}

struct AtReader<'a> {
    ev: &'a Evaluator,
    depth: Cell<u32>,
    error: RefCell<Option<EvalError>>,
}

impl TimeReader for AtReader<'_> {
    fn value_at(&self, channel: ChannelId, t: f64) -> f64 {
        let s = &self.ev.scene;
        let Some(ch) = s.channels.get(channel.index()) else { return f64::NAN };
        let Some((w, _)) = ch.writer else {
            return ch.track.as_ref().map_or(ch.rest, |tr| tr.eval(t));
        };
        let depth = self.depth.get() + 1;
        if depth > MAX_TIME_READ_DEPTH {
            let mut e = self.error.borrow_mut();
            if e.is_none() {
                *e = Some(EvalError::TimeRecursion { channel: ch.name.clone(), frame: t });
            }
            return f64::NAN;
        }
        // A stateless closure (checked at build): evaluate it at `t` in scratch space.
        let closure = self.ev.closure_of(w);
        let mut values = s.rest.clone();
        for &c in &s.tracked {
            if let Some(tr) = &s.channels[c as usize].track {
                values[c as usize] = tr.eval(t);
            }
        }
        let inner = AtReader { ev: self.ev, depth: Cell::new(depth), error: RefCell::new(None) };
        let mut outbox = Vec::new();
        for &q in closure.iter() {
            let mut slots = s.programs[q as usize].slots.clone();
            if let Err(e) = self.ev.run_program(
                q,
                t,
                &s.rest,
                &mut slots,
                &[],
                false,
                &mut values,
                &inner,
                &mut outbox,
            ) {
                self.error.borrow_mut().get_or_insert(e);
                return f64::NAN;
            }
        }
        if let Some(e) = inner.error.into_inner() {
            self.error.borrow_mut().get_or_insert(e);
            return f64::NAN;
        }
        values[channel.index()]
    }
}
