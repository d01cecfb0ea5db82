//! The dataflow network (Parent §4.2.4, Houdini-style): nodes with typed inputs and outputs,
//! parameters driven by channels, pull evaluation with caching.
//!
//! - A node type implements [`Node`] and is registered by name in a [`NodeRegistry`]; the
//!   deformer, shape and morph crates add theirs with [`NodeRegistry::register`].
//! - A [`NodeInstance`] wires each input to another node's output, to expressions over
//!   channels (evaluated per frame), or to a constant.
//! - Building the scene ([`crate::SceneBuilder::build`]) checks port types, refuses cycles
//!   with the whole cycle and its source spans, and computes the wavefront levels and each
//!   node's time dependence: a node is time-dependent when an input expression reads the
//!   frame, the time or a channel that is animated, when an upstream node is, or when the node
//!   says so ([`Node::time_dependent`]). Time-independent nodes are computed once.
//! - The evaluator computes only the nodes that the requested outputs need, level by level,
//!   the nodes of one level in parallel (rayon). A node reads only its inputs, so results are
//!   bit-identical at any thread count.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use geom::{DVec3, Mesh, Raster};

use crate::Span;
use crate::expr::{Expr, visit_expr};
use crate::loader::AssetLoader;
use crate::model::Channel;

/// A value flowing along an edge of the graph.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number.
    Scalar(f64),
    /// A 3-vector.
    Vec3(DVec3),
    /// A mesh.
    Mesh(Arc<Mesh>),
    /// An image.
    Image(Arc<Raster>),
    /// Line segments, for drawing (a lattice's cage).
    Lines(Arc<Lines>),
}

/// Points joined by line segments, in the space of the mesh a node works on: what an editor
/// draws of a deformation tool (the control points and edges of a lattice).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lines {
    /// The points.
    pub points: Vec<DVec3>,
    /// The segments, as pairs of indices into `points`.
    pub edges: Vec<[u32; 2]>,
}

impl Value {
    /// The type of the value.
    pub fn ty(&self) -> PortType {
        match self {
            Value::Scalar(_) => PortType::Scalar,
            Value::Vec3(_) => PortType::Vec3,
            Value::Mesh(_) => PortType::Mesh,
            Value::Image(_) => PortType::Image,
            Value::Lines(_) => PortType::Lines,
        }
    }

    /// The number, if a scalar.
    pub fn as_scalar(&self) -> Option<f64> {
        if let Value::Scalar(v) = self { Some(*v) } else { None }
    }

    /// The mesh, if a mesh.
    pub fn as_mesh(&self) -> Option<&Arc<Mesh>> {
        if let Value::Mesh(m) = self { Some(m) } else { None }
    }
}

/// The type of a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortType {
    /// `f64`
    Scalar,
    /// [`DVec3`]
    Vec3,
    /// [`Mesh`]
    Mesh,
    /// [`Raster`]
    Image,
    /// [`Lines`]
    Lines,
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PortType::Scalar => "number",
            PortType::Vec3 => "vector",
            PortType::Mesh => "mesh",
            PortType::Image => "image",
            PortType::Lines => "lines",
        })
    }
}

/// A named, typed port, with the value an unconnected input takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Port {
    /// The name, used for named arguments in scripts.
    pub name: String,
    /// The type.
    pub ty: PortType,
    /// The default of an input (`None`: the input must be connected).
    pub default: Option<Value>,
}

impl Port {
    /// A port without default.
    pub fn new(name: &str, ty: PortType) -> Self {
        Self { name: name.into(), ty, default: None }
    }

    /// A scalar input with a default.
    pub fn scalar(name: &str, default: f64) -> Self {
        Self { name: name.into(), ty: PortType::Scalar, default: Some(Value::Scalar(default)) }
    }
}

/// One operation of the network.
pub trait Node: Send + Sync + fmt::Debug {
    /// The input ports, in positional order.
    fn inputs(&self) -> Vec<Port>;
    /// The output ports.
    fn outputs(&self) -> Vec<Port>;
    /// Computes the outputs from the inputs (one value per input port, of its type).
    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String>;
    /// True when the node varies with time even for constant inputs (a simulation).
    fn time_dependent(&self) -> bool {
        false
    }
}

/// A load-time argument of a node type (a file name, a mode).
#[derive(Clone, Debug, PartialEq)]
pub enum StaticArg {
    /// A string.
    Str(String),
}

/// Makes a node from its static arguments, loading assets through the loader.
pub type NodeFactory =
    Arc<dyn Fn(&[StaticArg], &dyn AssetLoader) -> Result<Box<dyn Node>, String> + Send + Sync>;

/// The node types known by name.
#[derive(Clone, Default)]
pub struct NodeRegistry {
    types: BTreeMap<String, (NodeFactory, String)>,
}

impl fmt::Debug for NodeRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.types.keys()).finish()
    }
}

impl NodeRegistry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The built-in node types: `cube`, `icosphere`, `torus`, `mesh`, `image`, `transform`,
    /// `merge`.
    pub fn with_builtins() -> Self {
        let mut r = Self::new();
        r.register("cube", "cube(size = 1): an axis-aligned cube centred at the origin", |_, _| {
            Ok(Box::new(Primitive::Cube))
        });
        r.register(
            "icosphere",
            "icosphere(radius = 1, detail = 2): a subdivided icosahedron",
            |_, _| Ok(Box::new(Primitive::Icosphere)),
        );
        r.register(
            "torus",
            "torus(major = 1, minor = 0.25, segments = 24, sides = 12): a torus around y",
            |_, _| Ok(Box::new(Primitive::Torus)),
        );
        r.register(
            "mesh",
            "mesh(\"file\"): a mesh loaded once through the asset loader",
            |args, loader| {
                let path = static_path(args)?;
                let mesh = loader.load_mesh(&path).map_err(|e| e.to_string())?;
                Ok(Box::new(Source::Mesh(Arc::new(mesh))))
            },
        );
        r.register(
            "image",
            "image(\"file\"): an image loaded once through the asset loader",
            |args, loader| {
                let path = static_path(args)?;
                let img = loader.load_image(&path).map_err(|e| e.to_string())?;
                Ok(Box::new(Source::Image(Arc::new(img))))
            },
        );
        r.register(
            "transform",
            "transform(mesh, tx, ty, tz, rx, ry, rz, sx, sy, sz): scale, rotate (degrees, x then y then z) and translate a mesh",
            |_, _| Ok(Box::new(TransformNode)),
        );
        r.register("merge", "merge(a, b): the union of two meshes", |_, _| Ok(Box::new(Merge)));
        r
    }

    /// Registers (or replaces) a node type.
    pub fn register(
        &mut self,
        name: &str,
        doc: &str,
        factory: impl Fn(&[StaticArg], &dyn AssetLoader) -> Result<Box<dyn Node>, String>
        + Send
        + Sync
        + 'static,
    ) {
        self.types.insert(name.into(), (Arc::new(factory), doc.into()));
    }

    /// Makes a node of type `name`.
    pub fn create(
        &self,
        name: &str,
        args: &[StaticArg],
        loader: &dyn AssetLoader,
    ) -> Option<Result<Box<dyn Node>, String>> {
        self.types.get(name).map(|(f, _)| f(args, loader))
    }

    /// The registered type names with their one-line docs.
    pub fn types(&self) -> impl Iterator<Item = (&str, &str)> {
        self.types.iter().map(|(k, v)| (k.as_str(), v.1.as_str()))
    }
}

fn static_path(args: &[StaticArg]) -> Result<String, String> {
    match args {
        [StaticArg::Str(s)] => Ok(s.clone()),
        _ => Err("expects one file name in quotes".into()),
    }
}

#[derive(Debug)]
enum Primitive {
    Cube,
    Icosphere,
    Torus,
}

impl Node for Primitive {
    fn inputs(&self) -> Vec<Port> {
        match self {
            Primitive::Cube => vec![Port::scalar("size", 1.0)],
            Primitive::Icosphere => vec![Port::scalar("radius", 1.0), Port::scalar("detail", 2.0)],
            Primitive::Torus => vec![
                Port::scalar("major", 1.0),
                Port::scalar("minor", 0.25),
                Port::scalar("segments", 24.0),
                Port::scalar("sides", 12.0),
            ],
        }
    }
    fn outputs(&self) -> Vec<Port> {
        vec![Port::new("mesh", PortType::Mesh)]
    }
    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let s = |i: usize| inputs.get(i).and_then(Value::as_scalar).unwrap_or(f64::NAN);
        let count = |i: usize, lo: f64, hi: f64| -> Result<u32, String> {
            let v = s(i).round();
            if (lo..=hi).contains(&v) {
                Ok(v as u32)
            } else {
                Err(format!("input {i} must be between {lo} and {hi}, got {}", s(i)))
            }
        };
        let mesh = match self {
            Primitive::Cube => {
                let size = s(0);
                let mut m = Mesh::unit_cube();
                for p in &mut m.positions {
                    *p *= size;
                }
                m
            }
            Primitive::Icosphere => Mesh::icosphere(s(0), count(1, 0.0, 7.0)?),
            Primitive::Torus => {
                Mesh::torus(s(0), s(1), count(2, 3.0, 4096.0)?, count(3, 3.0, 4096.0)?)
            }
        };
        if mesh.positions.iter().any(|p| !p.is_finite()) {
            return Err("the parameters give non-finite positions".into());
        }
        Ok(vec![Value::Mesh(Arc::new(mesh))])
    }
}

#[derive(Debug)]
enum Source {
    Mesh(Arc<Mesh>),
    Image(Arc<Raster>),
}

impl Node for Source {
    fn inputs(&self) -> Vec<Port> {
        Vec::new()
    }
    fn outputs(&self) -> Vec<Port> {
        match self {
            Source::Mesh(_) => vec![Port::new("mesh", PortType::Mesh)],
            Source::Image(_) => vec![Port::new("image", PortType::Image)],
        }
    }
    fn eval(&self, _inputs: &[Value]) -> Result<Vec<Value>, String> {
        Ok(vec![match self {
            Source::Mesh(m) => Value::Mesh(Arc::clone(m)),
            Source::Image(i) => Value::Image(Arc::clone(i)),
        }])
    }
}

/// The local matrix `T · R · S` of translation, Euler rotation (degrees, applied in the given
/// axis order) and scale.
pub fn trs_matrix(t: DVec3, r_deg: DVec3, s: DVec3, order: crate::RotateOrder) -> geom::DMat4 {
    let mut q = geom::DQuat::IDENTITY;
    for axis in order.axes() {
        let a = r_deg[axis].to_radians();
        let qa = match axis {
            0 => geom::DQuat::from_rotation_x(a),
            1 => geom::DQuat::from_rotation_y(a),
            _ => geom::DQuat::from_rotation_z(a),
        };
        // Later rotations apply after earlier ones: multiply on the left.
        q = qa * q;
    }
    geom::DMat4::from_scale_rotation_translation(s, q, t)
}

#[derive(Debug)]
struct TransformNode;

impl Node for TransformNode {
    fn inputs(&self) -> Vec<Port> {
        let mut v = vec![Port::new("mesh", PortType::Mesh)];
        for (n, d) in crate::model::TRANSFORM_CHANNELS {
            v.push(Port::scalar(n, d));
        }
        v
    }
    fn outputs(&self) -> Vec<Port> {
        vec![Port::new("mesh", PortType::Mesh)]
    }
    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let mesh = inputs.first().and_then(Value::as_mesh).ok_or("input 0 must be a mesh")?;
        let s = |i: usize| inputs.get(i).and_then(Value::as_scalar).unwrap_or(0.0);
        let m = trs_matrix(
            DVec3::new(s(1), s(2), s(3)),
            DVec3::new(s(4), s(5), s(6)),
            DVec3::new(s(7), s(8), s(9)),
            crate::RotateOrder::Xyz,
        );
        let mut out = (**mesh).clone();
        for p in &mut out.positions {
            *p = m.transform_point3(*p);
        }
        if out.positions.iter().any(|p| !p.is_finite()) {
            return Err("the transform gives non-finite positions".into());
        }
        Ok(vec![Value::Mesh(Arc::new(out))])
    }
}

#[derive(Debug)]
struct Merge;

impl Node for Merge {
    fn inputs(&self) -> Vec<Port> {
        vec![Port::new("a", PortType::Mesh), Port::new("b", PortType::Mesh)]
    }
    fn outputs(&self) -> Vec<Port> {
        vec![Port::new("mesh", PortType::Mesh)]
    }
    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let a = inputs.first().and_then(Value::as_mesh).ok_or("input a must be a mesh")?;
        let b = inputs.get(1).and_then(Value::as_mesh).ok_or("input b must be a mesh")?;
        let mut positions = a.positions.clone();
        positions.extend_from_slice(&b.positions);
        let off = a.positions.len() as u32;
        let mut faces: Vec<Vec<u32>> = a.faces().map(<[u32]>::to_vec).collect();
        faces.extend(b.faces().map(|f| f.iter().map(|&i| i + off).collect::<Vec<u32>>()));
        let m = Mesh::from_polygons(positions, &faces).map_err(|e| e.to_string())?;
        Ok(vec![Value::Mesh(Arc::new(m))])
    }
}

/// Where an input of a node instance gets its value.
#[derive(Clone, Debug)]
pub enum Input {
    /// An output of another node.
    Node {
        /// The node's index in the graph.
        node: usize,
        /// The output index.
        output: usize,
    },
    /// Expressions over channels: one for a scalar, three for a vector.
    Expr(Vec<Expr>),
    /// A constant.
    Const(Value),
}

/// A node in a graph.
#[derive(Debug)]
pub struct NodeInstance {
    /// The instance name.
    pub name: String,
    /// The node type's name.
    pub type_name: String,
    /// The operation.
    pub node: Box<dyn Node>,
    /// One input per input port.
    pub inputs: Vec<Input>,
    /// Where it was declared.
    pub span: Span,
    /// Where each input was given (the declaration span for defaults).
    pub input_spans: Vec<Span>,
}

/// A problem of the node graph found when the scene is built.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeError {
    /// Nodes feed each other in a cycle: `(node name, span of the input that closes it)`.
    Cycle {
        /// The cycle, in data-flow order.
        nodes: Vec<(String, Span)>,
    },
    /// An input is connected to an output of another type.
    TypeMismatch {
        /// The node.
        node: String,
        /// The input port.
        input: String,
        /// The type the port needs.
        expected: PortType,
        /// The type it was given.
        found: PortType,
        /// The input's span.
        span: Span,
    },
    /// An input refers to a missing node or output.
    BadInput {
        /// The node.
        node: String,
        /// The input port.
        input: String,
        /// The input's span.
        span: Span,
    },
    /// A node could not be evaluated.
    Eval {
        /// The node.
        node: String,
        /// The frame.
        frame: f64,
        /// What the node said.
        message: String,
        /// The node's declaration.
        span: Span,
    },
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NodeError::Cycle { nodes } => {
                write!(f, "the node graph has a cycle: ")?;
                let names: Vec<&str> = nodes.iter().map(|n| n.0.as_str()).collect();
                write!(f, "{}", names.join(" → "))?;
                if let Some(n) = nodes.first() {
                    write!(f, " → {}", n.0)?;
                }
                Ok(())
            }
            NodeError::TypeMismatch { node, input, expected, found, .. } => {
                write!(
                    f,
                    "input `{input}` of node `{node}` needs a {expected}, but is given a {found}"
                )
            }
            NodeError::BadInput { node, input, .. } => {
                write!(f, "input `{input}` of node `{node}` refers to nothing")
            }
            NodeError::Eval { node, frame, message, .. } => {
                write!(f, "node `{node}` failed at frame {frame}: {message}")
            }
        }
    }
}

impl std::error::Error for NodeError {}

/// The network of node instances.
#[derive(Debug, Default)]
pub struct NodeGraph {
    /// The instances, in declaration order.
    pub instances: Vec<NodeInstance>,
    pub(crate) levels: Vec<Vec<usize>>,
    pub(crate) time_dependent: Vec<bool>,
    pub(crate) downstream: Vec<Vec<usize>>,
}

impl NodeGraph {
    /// Adds a node instance and returns its index.
    pub fn add(&mut self, instance: NodeInstance) -> usize {
        self.instances.push(instance);
        self.instances.len() - 1
    }

    /// The index of the instance called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.instances.iter().position(|n| n.name == name)
    }

    /// True when node `i` varies with time (valid once the scene is built).
    pub fn is_time_dependent(&self, i: usize) -> bool {
        self.time_dependent.get(i).copied().unwrap_or(true)
    }

    /// The wavefront levels: every node's inputs are in earlier levels.
    pub fn levels(&self) -> &[Vec<usize>] {
        &self.levels
    }

    pub(crate) fn reads_prev(&self) -> bool {
        let mut any = false;
        for n in &self.instances {
            for i in &n.inputs {
                if let Input::Expr(es) = i {
                    for e in es {
                        visit_expr(e, &mut |x| any |= matches!(x, Expr::Prev(_)));
                    }
                }
            }
        }
        any
    }

    /// Checks types and cycles, computes levels and time dependence.
    pub(crate) fn finish(&mut self, channels: &[Channel]) -> Result<(), NodeError> {
        let n = self.instances.len();
        let mut preds: Vec<Vec<(usize, Span)>> = vec![Vec::new(); n];
        for (i, inst) in self.instances.iter().enumerate() {
            let ports = inst.node.inputs();
            for (k, input) in inst.inputs.iter().enumerate() {
                let span = inst.input_spans.get(k).copied().unwrap_or(inst.span);
                let port = ports.get(k).ok_or_else(|| NodeError::BadInput {
                    node: inst.name.clone(),
                    input: format!("#{k}"),
                    span,
                })?;
                let found = match input {
                    Input::Node { node, output } => {
                        let src = self.instances.get(*node).ok_or_else(|| NodeError::BadInput {
                            node: inst.name.clone(),
                            input: port.name.clone(),
                            span,
                        })?;
                        let outs = src.node.outputs();
                        let o = outs.get(*output).ok_or_else(|| NodeError::BadInput {
                            node: inst.name.clone(),
                            input: port.name.clone(),
                            span,
                        })?;
                        preds[i].push((*node, span));
                        o.ty
                    }
                    Input::Expr(es) if es.len() == 3 => PortType::Vec3,
                    Input::Expr(_) => PortType::Scalar,
                    Input::Const(v) => v.ty(),
                };
                if found != port.ty {
                    return Err(NodeError::TypeMismatch {
                        node: inst.name.clone(),
                        input: port.name.clone(),
                        expected: port.ty,
                        found,
                        span,
                    });
                }
            }
            if inst.inputs.len() != ports.len() {
                return Err(NodeError::BadInput {
                    node: inst.name.clone(),
                    input: format!("#{}", inst.inputs.len()),
                    span: inst.span,
                });
            }
        }
        // Levels by Kahn's algorithm.
        let mut level = vec![usize::MAX; n];
        let mut indeg: Vec<usize> = preds.iter().map(Vec::len).collect();
        let mut succ = vec![Vec::new(); n];
        for (i, p) in preds.iter().enumerate() {
            for &(j, _) in p {
                succ[j].push(i);
            }
        }
        let mut frontier: Vec<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
        let mut levels = Vec::new();
        let mut done = 0;
        while !frontier.is_empty() {
            let mut next = Vec::new();
            for &i in &frontier {
                level[i] = levels.len();
                done += 1;
                for &s in &succ[i] {
                    indeg[s] -= 1;
                    if indeg[s] == 0 {
                        next.push(s);
                    }
                }
            }
            next.sort_unstable();
            levels.push(std::mem::replace(&mut frontier, next));
        }
        if done < n {
            // Walk back along unfinished predecessors to a repeat.
            let start = (0..n).find(|&i| level[i] == usize::MAX).unwrap_or(0);
            let mut path: Vec<(usize, Span)> = Vec::new();
            let mut v = start;
            loop {
                if let Some(pos) = path.iter().position(|p| p.0 == v) {
                    let mut cyc: Vec<(String, Span)> = path[pos..]
                        .iter()
                        .map(|&(k, s)| (self.instances[k].name.clone(), s))
                        .collect();
                    // The walk ran against the data flow.
                    cyc.reverse();
                    return Err(NodeError::Cycle { nodes: cyc });
                }
                let Some(&(u, span)) = preds[v].iter().find(|(u, _)| level[*u] == usize::MAX)
                else {
                    return Err(NodeError::Cycle {
                        nodes: vec![(self.instances[v].name.clone(), self.instances[v].span)],
                    });
                };
                path.push((v, span));
                v = u;
            }
        }
        // Time dependence, in level order.
        let chan_animated = |c: usize| {
            channels.get(c).is_none_or(|ch| {
                ch.writer.is_some() || ch.track.as_ref().is_some_and(|t| !t.is_constant())
            })
        };
        let mut td = vec![false; n];
        for lv in &levels {
            for &i in lv {
                let inst = &self.instances[i];
                let mut t = inst.node.time_dependent();
                for input in &inst.inputs {
                    match input {
                        Input::Node { node, .. } => t |= td[*node],
                        Input::Expr(es) => {
                            for e in es {
                                visit_expr(e, &mut |x| {
                                    t |= match x {
                                        Expr::Frame
                                        | Expr::Time
                                        | Expr::Prev(_)
                                        | Expr::At(..)
                                        | Expr::Track(_) => true,
                                        Expr::Chan(c) => chan_animated(c.index()),
                                        _ => false,
                                    }
                                });
                            }
                        }
                        Input::Const(_) => {}
                    }
                }
                td[i] = t;
            }
        }
        self.levels = levels;
        self.time_dependent = td;
        self.downstream = succ;
        Ok(())
    }
}
