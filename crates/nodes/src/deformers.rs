//! Deformer nodes (§4.3, `deform` crate): lattice FFD, Blender's `SimpleDeform`, Barr's
//! global deformations and picking-and-pulling. Each takes a mesh and gives the deformed mesh
//! (same faces, vertex order kept), so they chain.

use std::sync::Arc;

use deform::{
    Axis, Basis, ChapterBend, Falloff, FfdBinding, FfdOptions, Flare, Global, GlobalDeform,
    Lattice, Metric, OutsidePolicy, Parallelepiped, Profile, PullBinding, SimpleDeform,
    SimpleDeformMode, Sine, Squash, Wave, nearest_vertex,
};
use geom::{DAffine3, DMat3, DVec3, Mesh};
use scene::node::StaticArg;
use scene::{Lines, Node, Port, PortType, Value};

use crate::cache::{BindCache, Key};
use crate::ports::{
    Inputs, mesh_out, mesh_port, parse_resolution, strings, vec3_port, with_positions,
};

/// Parses an axis name.
fn axis_of(s: &str) -> Option<Axis> {
    Axis::from_name(&s.to_ascii_uppercase())
}

/// Inputs before the control-point offsets of a lattice.
const LATTICE_FIXED: usize = 5;
/// The largest number of control points of a lattice node (one input each).
const MAX_LATTICE_POINTS: usize = 4096;

/// `lattice(mesh, "bspline", "3x3x3", …)`: a free-form deformation lattice.
///
/// String arguments, in any order: a basis (`bernstein`, `linear`, `cardinal`, `catmull_rom`,
/// `bspline`; default `bspline`, Blender's), a resolution `"LxMxN"` (control points per axis,
/// or one number for all; default `3x3x3`) and an outside policy (`untouched`, `extend`,
/// `extrapolate`; default `untouched` for Bernstein as `PyGeM`, `extend` otherwise as
/// Blender).
///
/// Inputs: `mesh`; `min`, `max` the rest box (equal, the default: the input's bounding box);
/// `tool` a translation of the whole lattice relative to the object — animate it to move the
/// deformation tool through the object (Coquillart, Figs. 4.26–4.28); `strength` (1); and
/// `p_I_J_K`, the offset of control point `(I, J, K)` from its rest position (0-based, I along
/// x), one vector input per point, so keys and expressions move the control points.
///
/// The binding (the rest positions in the lattice's frame) is made once per input mesh, box and
/// tool position.
#[derive(Debug)]
pub struct LatticeNode {
    resolution: [usize; 3],
    options: FfdOptions,
    bound: BindCache<FfdBinding>,
}

impl LatticeNode {
    /// The registry doc.
    pub const DOC: &'static str = "lattice(mesh, \"bspline\"|\"bernstein\"|…, \"3x3x3\", min, max, tool, strength, p_I_J_K): FFD lattice whose control-point offsets p_I_J_K are inputs; tool moves the lattice through the object";

    /// Parses the string arguments.
    pub fn from_args(args: &[StaticArg]) -> Result<LatticeNode, String> {
        let mut basis = None;
        let mut resolution = None;
        let mut outside = None;
        for s in strings(args) {
            if let Some(b) = Basis::from_name(s) {
                basis = Some(b);
            } else if let Some(r) = parse_resolution(s) {
                resolution = Some(r);
            } else {
                outside = Some(match s {
                    "untouched" => OutsidePolicy::Untouched,
                    "extend" => OutsidePolicy::Extend,
                    "extrapolate" => OutsidePolicy::Extrapolate,
                    other => {
                        return Err(format!(
                            "lattice: unknown argument \"{other}\" (a basis: bernstein, linear, cardinal, catmull_rom, bspline; a resolution like \"3x3x3\"; or untouched, extend, extrapolate)"
                        ));
                    }
                });
            }
        }
        let basis = basis.unwrap_or(Basis::BSpline);
        let resolution = resolution.unwrap_or([3, 3, 3]);
        if resolution.contains(&0) {
            return Err(format!("lattice: resolution {resolution:?} has an axis with 0 points"));
        }
        let count = resolution.iter().product::<usize>();
        if count > MAX_LATTICE_POINTS {
            return Err(format!(
                "lattice: resolution {resolution:?} has {count} control points; at most {MAX_LATTICE_POINTS}"
            ));
        }
        let outside = outside.unwrap_or(if basis == Basis::Bernstein {
            OutsidePolicy::Untouched
        } else {
            OutsidePolicy::Extend
        });
        let options = FfdOptions::DEFAULT.with_basis(basis).with_outside(outside);
        Ok(LatticeNode { resolution, options, bound: BindCache::default() })
    }

    /// Control points per axis.
    pub fn resolution(&self) -> [usize; 3] {
        self.resolution
    }
}

impl Node for LatticeNode {
    fn inputs(&self) -> Vec<Port> {
        let mut v = vec![
            mesh_port("mesh"),
            vec3_port("min", DVec3::ZERO),
            vec3_port("max", DVec3::ZERO),
            vec3_port("tool", DVec3::ZERO),
            Port::scalar("strength", 1.0),
        ];
        let [nu, nv, nw] = self.resolution;
        for k in 0..nw {
            for j in 0..nv {
                for i in 0..nu {
                    v.push(vec3_port(&format!("p_{i}_{j}_{k}"), DVec3::ZERO));
                }
            }
        }
        v
    }

    /// `mesh`, the deformed mesh, and `cage`, the posed control points joined along the
    /// lattice axes (in the mesh's space), for editors to draw.
    fn outputs(&self) -> Vec<Port> {
        let mut v = mesh_out();
        v.push(Port::new("cage", PortType::Lines));
        v
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let mesh = inp.mesh(0)?;
        let (mut min, mut max) = (inp.vec3(1)?, inp.vec3(2)?);
        let tool = inp.vec3(3)?;
        let strength = inp.scalar(4)?;
        if min == max {
            let b = mesh.aabb();
            (min, max) = (b.min, b.max);
        }
        let frame = Parallelepiped::axis_aligned(min + tool, max + tool)
            .map_err(|e| format!("lattice box: {e}"))?;
        let rest = Lattice::new(frame, self.resolution).map_err(|e| e.to_string())?;
        let options = self.options.with_strength(strength);
        let key = Key::new(
            &[mesh],
            &[min.x, min.y, min.z, max.x, max.y, max.z, tool.x, tool.y, tool.z, strength],
        );
        let binding = self.bound.get_or_try(key, || {
            FfdBinding::with_options(&mesh.positions, &rest, options).map_err(|e| e.to_string())
        })?;
        let mut points = rest.points().to_vec();
        for (n, p) in points.iter_mut().enumerate() {
            *p += inp.vec3(LATTICE_FIXED + n)?;
        }
        let posed = Lattice::with_points(*rest.frame(), self.resolution, points)
            .map_err(|e| e.to_string())?;
        let out = binding.deformed(&posed).map_err(|e| e.to_string())?;
        let mut values = with_positions(mesh, out)?;
        values.push(Value::Lines(Arc::new(cage(&posed))));
        Ok(values)
    }
}

/// The cage of a lattice: its control points, each joined to its successor along every axis
/// with more than one point (`(L−1)·M·N + L·(M−1)·N + L·M·(N−1)` segments).
fn cage(lattice: &Lattice) -> Lines {
    let [nu, nv, nw] = lattice.resolution();
    let mut edges = Vec::with_capacity(3 * nu * nv * nw);
    for k in 0..nw {
        for j in 0..nv {
            for i in 0..nu {
                let a = lattice.index(i, j, k) as u32;
                if i + 1 < nu {
                    edges.push([a, lattice.index(i + 1, j, k) as u32]);
                }
                if j + 1 < nv {
                    edges.push([a, lattice.index(i, j + 1, k) as u32]);
                }
                if k + 1 < nw {
                    edges.push([a, lattice.index(i, j, k + 1) as u32]);
                }
            }
        }
    }
    Lines { points: lattice.points().to_vec(), edges }
}

/// `simple_deform(mesh, "twist", angle: …)`: Blender's `SimpleDeform` modifier.
///
/// String arguments: the mode (`twist`, `bend`, `taper`, `stretch`; required), the deform
/// axis (`x`, `y`, `z`; default **`y`**, the scene's up axis — Blender's default is X) and
/// `"lock X"` / `"lock XZ"` (axes kept, not for bend). Inputs: `mesh`, `angle` (degrees, twist
/// and bend), `factor` (taper and stretch), `lower`, `upper` (limits as fractions of the
/// extent along the limit axis, 0 and 1) and `origin` (the origin frame's location).
/// Semantics are Blender's, as documented on [`SimpleDeform`].
#[derive(Debug)]
pub struct SimpleDeformNode {
    mode: SimpleDeformMode,
    axis: Axis,
    lock: [bool; 3],
}

impl SimpleDeformNode {
    /// The registry doc.
    pub const DOC: &'static str = "simple_deform(mesh, \"twist\"|\"bend\"|\"taper\"|\"stretch\", \"y\", angle, factor, lower, upper, origin): Blender's SimpleDeform; angle in degrees";

    /// Parses the string arguments.
    pub fn from_args(args: &[StaticArg]) -> Result<SimpleDeformNode, String> {
        let mut mode = None;
        let mut axis = Axis::Y;
        let mut lock = [false; 3];
        for s in strings(args) {
            match s {
                "twist" => mode = Some(SimpleDeformMode::Twist),
                "bend" => mode = Some(SimpleDeformMode::Bend),
                "taper" => mode = Some(SimpleDeformMode::Taper),
                "stretch" => mode = Some(SimpleDeformMode::Stretch),
                _ => {
                    if let Some(a) = axis_of(s) {
                        axis = a;
                    } else if let Some(axes) = s.strip_prefix("lock ") {
                        for c in axes.trim().chars() {
                            let a = axis_of(&c.to_string()).ok_or_else(|| {
                                format!("simple_deform: \"{s}\": {c} is not an axis")
                            })?;
                            lock[a.index()] = true;
                        }
                    } else {
                        return Err(format!(
                            "simple_deform: unknown argument \"{s}\" (a mode: twist, bend, taper, stretch; an axis x, y, z; or \"lock XZ\")"
                        ));
                    }
                }
            }
        }
        let mode = mode
            .ok_or("simple_deform: give the mode: \"twist\", \"bend\", \"taper\" or \"stretch\"")?;
        Ok(SimpleDeformNode { mode, axis, lock })
    }
}

impl Node for SimpleDeformNode {
    fn inputs(&self) -> Vec<Port> {
        vec![
            mesh_port("mesh"),
            Port::scalar("angle", 0.0),
            Port::scalar("factor", 0.0),
            Port::scalar("lower", 0.0),
            Port::scalar("upper", 1.0),
            vec3_port("origin", DVec3::ZERO),
        ]
    }

    fn outputs(&self) -> Vec<Port> {
        mesh_out()
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let mesh = inp.mesh(0)?;
        let amount = match self.mode {
            SimpleDeformMode::Twist | SimpleDeformMode::Bend => inp.scalar(1)?.to_radians(),
            SimpleDeformMode::Taper | SimpleDeformMode::Stretch => inp.scalar(2)?,
        };
        let mut d = SimpleDeform::new(self.mode, amount)
            .with_axis(self.axis)
            .with_limits(inp.scalar(3)?, inp.scalar(4)?)
            .with_lock(self.lock);
        let origin = inp.vec3(5)?;
        if origin != DVec3::ZERO {
            d = d.with_origin(DAffine3::from_translation(origin));
        }
        let mut p = mesh.positions.clone();
        d.apply(&mut p).map_err(|e| e.to_string())?;
        with_positions(mesh, p)
    }
}

/// Which of Barr's (and Maya's) global deformations a [`BarrNode`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BarrMode {
    Taper,
    Twist,
    Bend,
    Flare,
    Squash,
    Sine,
    Wave,
}

impl BarrMode {
    /// The mode's inputs after `mesh` and before `origin`: `(name, default)`.
    fn params(self) -> &'static [(&'static str, f64)] {
        match self {
            BarrMode::Taper => &[("a", 1.0), ("b", 0.0)],
            BarrMode::Twist => &[("a", 0.0), ("b", 0.0)],
            BarrMode::Bend => &[("rate", 0.0), ("z_min", 0.0), ("z_max", 1.0)],
            BarrMode::Flare => {
                &[("start", 1.0), ("end", 1.0), ("curve", 0.0), ("low", -1.0), ("high", 1.0)]
            }
            BarrMode::Squash => &[
                ("factor", 0.0),
                ("expand", 1.0),
                ("max_expand_pos", 0.5),
                ("low", -1.0),
                ("high", 1.0),
            ],
            BarrMode::Sine => &[
                ("amplitude", 0.0),
                ("wavelength", 1.0),
                ("offset", 0.0),
                ("dropoff", 0.0),
                ("low", -1.0),
                ("high", 1.0),
            ],
            BarrMode::Wave => &[
                ("amplitude", 0.0),
                ("wavelength", 1.0),
                ("offset", 0.0),
                ("dropoff", 0.0),
                ("min_radius", 0.0),
                ("max_radius", 1.0),
            ],
        }
    }
}

/// `barr(mesh, "twist", b: 30)`: Barr's global deformations (Figs. 4.16–4.19) and Maya-style
/// nonlinear deformers, along an axis.
///
/// String arguments: the mode and the deform axis (`x`, `y`, `z`; default `y`). Inputs after
/// `mesh` (angles in degrees, lengths along the deform axis measured from `origin`):
/// - `taper`: `a` (1), `b` (0): the cross-section scale `r(z) = a + b·z`;
/// - `twist`: `a` (0), `b` (0): the angle `θ(z) = a + b·z` degrees;
/// - `bend`: `rate` (degrees per unit of length), `z_min`, `z_max`: the chapter's bend with
///   its errata fixed ([`ChapterBend`]) about the centre `y0 = 1/rate` (radians), Barr's
///   choice, so the axis keeps its length; `rate = 0` is the identity (the limit);
/// - `flare`: `start`, `end`, `curve`, `low`, `high`; `squash`: `factor`, `expand`,
///   `max_expand_pos`, `low`, `high`; `sine`: `amplitude`, `wavelength`, `offset` (degrees),
///   `dropoff`, `low`, `high`; `wave`: the same with `min_radius`, `max_radius`;
/// - then `origin` (vector): where the deformer's frame sits.
///
/// The handle frame maps the local z (the chapter's deform axis) to the chosen axis and the
/// local x, y to the next two axes in cyclic order (for `y`: local x is world z and local y
/// world x, so a bend about local x bends towards world +x), an exact permutation, so
/// parameters that give the identity give it bit for bit.
#[derive(Debug)]
pub struct BarrNode {
    mode: BarrMode,
    axis: Axis,
}

impl BarrNode {
    /// The registry doc.
    pub const DOC: &'static str = "barr(mesh, \"taper\"|\"twist\"|\"bend\"|\"flare\"|\"squash\"|\"sine\"|\"wave\", \"y\", …, origin): Barr's global deformations; twist θ(z) = a + b·z degrees, taper r(z) = a + b·z";

    /// Parses the string arguments.
    pub fn from_args(args: &[StaticArg]) -> Result<BarrNode, String> {
        let mut mode = None;
        let mut axis = Axis::Y;
        for s in strings(args) {
            mode = Some(match s {
                "taper" => BarrMode::Taper,
                "twist" => BarrMode::Twist,
                "bend" => BarrMode::Bend,
                "flare" => BarrMode::Flare,
                "squash" => BarrMode::Squash,
                "sine" => BarrMode::Sine,
                "wave" => BarrMode::Wave,
                _ => {
                    axis = axis_of(s).ok_or_else(|| {
                        format!(
                            "barr: unknown argument \"{s}\" (a mode: taper, twist, bend, flare, squash, sine, wave; or an axis x, y, z)"
                        )
                    })?;
                    continue;
                }
            });
        }
        let mode = mode.ok_or("barr: give the mode, e.g. \"twist\"")?;
        Ok(BarrNode { mode, axis })
    }

    /// Local → world linear part: local z goes to the deform axis, local x and y to the two
    /// axes after it in cyclic order (`y`: local x → z, local y → x), a permutation.
    fn axes(&self) -> DMat3 {
        match self.axis {
            Axis::Z => DMat3::IDENTITY,
            Axis::Y => DMat3::from_cols(DVec3::Z, DVec3::X, DVec3::Y),
            Axis::X => DMat3::from_cols(DVec3::Y, DVec3::Z, DVec3::X),
        }
    }
}

impl Node for BarrNode {
    fn inputs(&self) -> Vec<Port> {
        let mut v = vec![mesh_port("mesh")];
        v.extend(self.mode.params().iter().map(|(n, d)| Port::scalar(n, *d)));
        v.push(vec3_port("origin", DVec3::ZERO));
        v
    }

    fn outputs(&self) -> Vec<Port> {
        mesh_out()
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let mesh = inp.mesh(0)?;
        let n = self.mode.params().len();
        let mut p = Vec::with_capacity(n);
        for i in 0..n {
            p.push(inp.scalar(1 + i)?);
        }
        let origin = inp.vec3(1 + n)?;
        let deform = match self.mode {
            BarrMode::Taper => GlobalDeform::Taper(Profile::Linear { a: p[0], b: p[1] }),
            BarrMode::Twist => {
                GlobalDeform::Twist(Profile::Linear { a: p[0].to_radians(), b: p[1].to_radians() })
            }
            BarrMode::Bend => {
                let rate = p[0].to_radians();
                if rate == 0.0 {
                    // The limit of the bend as the rate goes to 0 (the centre to infinity).
                    return Ok(vec![Value::Mesh(Arc::clone(mesh))]);
                }
                GlobalDeform::Bend(ChapterBend { rate, y0: 1.0 / rate, z_min: p[1], z_max: p[2] })
            }
            BarrMode::Flare => GlobalDeform::Flare(Flare {
                start: [p[0]; 2],
                end: [p[1]; 2],
                curve: p[2],
                low: p[3],
                high: p[4],
            }),
            BarrMode::Squash => GlobalDeform::Squash(Squash {
                factor: p[0],
                expand: p[1],
                max_expand_pos: p[2],
                low: p[3],
                high: p[4],
            }),
            BarrMode::Sine => GlobalDeform::Sine(Sine {
                amplitude: p[0],
                wavelength: p[1],
                offset: p[2].to_radians(),
                dropoff: p[3],
                low: p[4],
                high: p[5],
            }),
            BarrMode::Wave => GlobalDeform::Wave(Wave {
                amplitude: p[0],
                wavelength: p[1],
                offset: p[2].to_radians(),
                dropoff: p[3],
                min_radius: p[4],
                max_radius: p[5],
            }),
        };
        let frame = DAffine3 { matrix3: self.axes(), translation: origin };
        let mut out = mesh.positions.clone();
        Global::new(deform).with_frame(frame).apply(&mut out).map_err(|e| e.to_string())?;
        with_positions(mesh, out)
    }
}

/// `pull(mesh, "smooth", "geodesic", seed: …, radius: …, move: …)`: pick the vertex nearest
/// `seed` and move it by `move`, its neighbourhood attenuated by a falloff over a metric
/// (§4.3.1, Eq. 4.1).
///
/// String arguments: a falloff (`smooth`, `sphere`, `root`, `inverse_square`, `sharp`,
/// `linear`, `constant`, or `"power K"`, Eq. 4.1 with integer `K`; default `smooth`) and a
/// metric (`euclidean`, `edge_hops`, `edge_path`, `geodesic`; default `euclidean`). Inputs:
/// `mesh`, `seed` (a point; the nearest vertex is picked), `radius` (world units, or the hop
/// count for `edge_hops`; 1), `move` (the displacement of the seed). The weights are computed
/// once per mesh, seed and radius; animating `move` costs one multiply-add per vertex.
#[derive(Debug)]
pub struct PullNode {
    falloff: Falloff,
    metric: Metric,
    bound: BindCache<PullBinding>,
}

impl PullNode {
    /// The registry doc.
    pub const DOC: &'static str = "pull(mesh, \"smooth\"|…|\"power K\", \"euclidean\"|\"edge_hops\"|\"edge_path\"|\"geodesic\", seed, radius, move): move the vertex nearest seed, attenuated over radius";

    /// Parses the string arguments.
    pub fn from_args(args: &[StaticArg]) -> Result<PullNode, String> {
        let mut falloff = Falloff::Smooth;
        let mut metric = Metric::Euclidean;
        for s in strings(args) {
            if let Some(m) = Metric::from_name(s) {
                metric = m;
            } else if let Some(k) = s.strip_prefix("power") {
                let k: i32 = k
                    .trim()
                    .parse()
                    .map_err(|_| format!("pull: \"{s}\": write \"power K\" with an integer K"))?;
                falloff = Falloff::Power { k };
            } else if let Some(f) = Falloff::from_name(s, 0) {
                falloff = f;
            } else {
                return Err(format!(
                    "pull: unknown argument \"{s}\" (a falloff: smooth, sphere, root, inverse_square, sharp, linear, constant, \"power K\"; a metric: euclidean, edge_hops, edge_path, geodesic)"
                ));
            }
        }
        Ok(PullNode { falloff, metric, bound: BindCache::default() })
    }
}

impl Node for PullNode {
    fn inputs(&self) -> Vec<Port> {
        vec![
            mesh_port("mesh"),
            vec3_port("seed", DVec3::ZERO),
            Port::scalar("radius", 1.0),
            vec3_port("move", DVec3::ZERO),
        ]
    }

    fn outputs(&self) -> Vec<Port> {
        mesh_out()
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let mesh: &Arc<Mesh> = inp.mesh(0)?;
        let (seed, radius, mv) = (inp.vec3(1)?, inp.scalar(2)?, inp.vec3(3)?);
        if mv == DVec3::ZERO {
            // No displacement: the input itself (a zero move is the identity, bit for bit).
            return Ok(vec![Value::Mesh(Arc::clone(mesh))]);
        }
        let key = Key::new(&[mesh], &[seed.x, seed.y, seed.z, radius]);
        let binding = self.bound.get_or_try(key, || {
            let v = nearest_vertex(&mesh.positions, seed).ok_or("pull: the mesh has no vertex")?;
            PullBinding::new(mesh, &[v], self.metric, radius, self.falloff)
                .map_err(|e| e.to_string())
        })?;
        let mut p = mesh.positions.clone();
        binding.apply(mv, &mut p).map_err(|e| e.to_string())?;
        with_positions(mesh, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn s(v: &[&str]) -> Vec<StaticArg> {
        v.iter().map(|x| StaticArg::Str((*x).into())).collect()
    }

    /// Inputs for `node`: the mesh, then every other input at its default, with overrides.
    fn inputs(node: &dyn Node, mesh: &Arc<Mesh>, set: &[(&str, Value)]) -> Vec<Value> {
        node.inputs()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if let Some((_, v)) = set.iter().find(|(n, _)| *n == p.name) {
                    v.clone()
                } else if i == 0 {
                    Value::Mesh(Arc::clone(mesh))
                } else {
                    p.default.clone().expect("default")
                }
            })
            .collect()
    }

    fn out_mesh(v: Vec<Value>) -> Arc<Mesh> {
        v[0].as_mesh().expect("mesh").clone()
    }

    fn column() -> Arc<Mesh> {
        // A unit cube stretched along y: [-0.5, 0.5] × [0, 2] × [-0.5, 0.5].
        let mut m = Mesh::unit_cube();
        for p in &mut m.positions {
            p.y = (p.y + 0.5) * 2.0;
        }
        Arc::new(m)
    }

    #[test]
    fn lattice_at_rest_is_the_identity_and_a_moved_corner_is_reproduced() {
        let mesh = Arc::new(Mesh::icosphere(1.0, 2));
        for basis in ["bernstein", "bspline", "linear", "catmull_rom"] {
            let node = LatticeNode::from_args(&s(&[basis, "3x3x3"])).unwrap();
            let rest = out_mesh(node.eval(&inputs(&node, &mesh, &[])).unwrap());
            for (a, b) in rest.positions.iter().zip(&mesh.positions) {
                assert_close!((*a - *b).length(), 0.0, 1e-14);
            }
        }
        // Bernstein with linear precision: moving every control point by d translates by d.
        let node = LatticeNode::from_args(&s(&["bernstein", "2"])).unwrap();
        let d = DVec3::new(0.25, -0.5, 1.0);
        let set: Vec<(String, Value)> = (0..8)
            .map(|n| (format!("p_{}_{}_{}", n % 2, (n / 2) % 2, n / 4), Value::Vec3(d)))
            .collect();
        let set: Vec<(&str, Value)> = set.iter().map(|(n, v)| (n.as_str(), v.clone())).collect();
        let out = out_mesh(node.eval(&inputs(&node, &mesh, &set)).unwrap());
        for (a, b) in out.positions.iter().zip(&mesh.positions) {
            assert_close!((*a - (*b + d)).length(), 0.0, 1e-14);
        }
        // Trilinear (2³ Bernstein): moving corner (1,1,1) of the box [−1,1]³ by d moves the
        // vertex (1, 0, 0) (s,t,u) = (1, ½, ½) by d/4.
        let set = [("p_1_1_1", Value::Vec3(d))];
        let out = out_mesh(node.eval(&inputs(&node, &mesh, &set)).unwrap());
        let v = mesh.positions.iter().position(|p| (*p - DVec3::X).length() < 1e-12).unwrap();
        assert_close!((out.positions[v] - (DVec3::X + d / 4.0)).length(), 0.0, 1e-14);
    }

    /// The cage output: the rest grid of the box plus each control point's offset, joined
    /// along the axes: 3·(2·3·3) = 54 segments for 3³ points, 2 for 3×1×1.
    #[test]
    fn lattice_cage_is_the_posed_grid() {
        let mesh = Arc::new(Mesh::icosphere(1.0, 1));
        let node = LatticeNode::from_args(&s(&["bspline", "3x3x3"])).unwrap();
        assert_eq!(node.outputs()[1].ty, PortType::Lines);
        let d = DVec3::new(0.0, 0.75, 0.0);
        let set = [
            ("min", Value::Vec3(DVec3::splat(-1.0))),
            ("max", Value::Vec3(DVec3::splat(1.0))),
            ("tool", Value::Vec3(DVec3::new(0.5, 0.0, 0.0))),
            ("p_2_1_0", Value::Vec3(d)),
        ];
        let out = node.eval(&inputs(&node, &mesh, &set)).unwrap();
        let Value::Lines(cage) = &out[1] else { panic!("no cage") };
        assert_eq!(cage.points.len(), 27);
        assert_eq!(cage.edges.len(), 54);
        for (n, p) in cage.points.iter().enumerate() {
            let (i, j, k) = (n % 3, (n / 3) % 3, n / 9);
            // Rest: the box [−1, 1]³ moved by the tool, points at −1, 0, 1 on each axis.
            let rest = DVec3::new(i as f64 - 1.0 + 0.5, j as f64 - 1.0, k as f64 - 1.0);
            let want = if (i, j, k) == (2, 1, 0) { rest + d } else { rest };
            assert_close!((*p - want).length(), 0.0, 1e-14);
        }
        // Every segment joins neighbours one grid step apart along one axis.
        for [a, b] in &cage.edges {
            let (a, b) = (*a as usize, *b as usize);
            let da = [
                (b % 3) as i64 - (a % 3) as i64,
                (b / 3 % 3) as i64 - (a / 3 % 3) as i64,
                (b / 9) as i64 - (a / 9) as i64,
            ];
            assert_eq!(da.iter().map(|x| x.abs()).sum::<i64>(), 1, "{a} {b}");
        }
        let line = LatticeNode::from_args(&s(&["bernstein", "3x1x1"])).unwrap();
        let out = line.eval(&inputs(&line, &mesh, &[])).unwrap();
        let Value::Lines(cage) = &out[1] else { panic!("no cage") };
        assert_eq!(cage.edges, [[0, 1], [1, 2]]);
    }

    #[test]
    fn lattice_binds_once_per_mesh_and_rejects_bad_arguments() {
        let mesh = Arc::new(Mesh::icosphere(1.0, 1));
        let node = LatticeNode::from_args(&s(&["bspline"])).unwrap();
        assert_eq!(node.resolution(), [3, 3, 3]);
        assert!(!node.bound.is_bound());
        node.eval(&inputs(&node, &mesh, &[])).unwrap();
        let first = node.bound.get_or_try(Key::new(&[&mesh], &[0.0]), || Err("x".into()));
        assert!(first.is_err(), "the key includes the box");
        assert!(node.bound.is_bound());
        for bad in [&["0x2x2"][..], &["2x2x2x"], &["spline"], &["100"]] {
            assert!(LatticeNode::from_args(&s(bad)).is_err(), "{bad:?}");
        }
        // A flat box (zero volume) is an evaluation error naming the box.
        let flat =
            [("min", Value::Vec3(DVec3::ZERO)), ("max", Value::Vec3(DVec3::new(1.0, 1.0, 0.0)))];
        let e = node.eval(&inputs(&node, &mesh, &flat)).unwrap_err();
        assert!(e.contains("lattice box"), "{e}");
        let nan = [("tool", Value::Vec3(DVec3::NAN))];
        assert!(node.eval(&inputs(&node, &mesh, &nan)).unwrap_err().contains("tool"));
    }

    #[test]
    fn lattice_tool_moves_the_deformation_through_the_object() {
        // A 3-point Bernstein lattice along x with its middle layer pushed up: a bump that
        // follows the tool.
        let mesh = Arc::new(Mesh::icosphere(1.0, 3));
        let node = LatticeNode::from_args(&s(&["bernstein", "3x1x1", "untouched"])).unwrap();
        let up = Value::Vec3(DVec3::new(0.0, 0.5, 0.0));
        let boxed = |tool: f64| {
            vec![
                ("min", Value::Vec3(DVec3::new(-1.0, -1.0, -1.0))),
                ("max", Value::Vec3(DVec3::new(1.0, 1.0, 1.0))),
                ("tool", Value::Vec3(DVec3::new(tool, 0.0, 0.0))),
                ("p_1_0_0", up.clone()),
            ]
        };
        let at = |tool: f64| out_mesh(node.eval(&inputs(&node, &mesh, &boxed(tool))).unwrap());
        let top = mesh.positions.iter().position(|p| (*p - DVec3::Y).length() < 1e-12).unwrap();
        // Tool centred: the top vertex (s = ½) rises by 2·½·½·0.5 = 0.25.
        assert_close!(at(0.0).positions[top].y, 1.25, 1e-14);
        // Tool moved by 1: the top vertex sits at s = 0, where B₁ = 0: unmoved.
        assert_close!(at(1.0).positions[top].y, 1.0, 1e-14);
        // Tool moved far away: outside points are untouched.
        assert_eq!(at(5.0).positions, mesh.positions);
    }

    #[test]
    fn simple_deform_twist_zero_is_the_identity_and_twist_matches_the_closed_form() {
        let mesh = column();
        let node = SimpleDeformNode::from_args(&s(&["twist"])).unwrap();
        let id = out_mesh(node.eval(&inputs(&node, &mesh, &[])).unwrap());
        assert_eq!(id.positions, mesh.positions, "twist 0 is the identity bit for bit");
        // 90° over the height 2 along y: θ = 45°·y; the top face (y = 2) turns by 90°.
        let out =
            out_mesh(node.eval(&inputs(&node, &mesh, &[("angle", Value::Scalar(90.0))])).unwrap());
        for (p, q) in mesh.positions.iter().zip(&out.positions) {
            let th = (45.0 * p.y).to_radians();
            // Blender's Y mapping (z, x, y): rotation of (z, x) by θ.
            let z = p.z * th.cos() - p.x * th.sin();
            let x = p.z * th.sin() + p.x * th.cos();
            assert_close!((*q - DVec3::new(x, p.y, z)).length(), 0.0, 1e-14);
        }
        // Taper reads `factor`, not `angle`.
        let taper = SimpleDeformNode::from_args(&s(&["taper", "y"])).unwrap();
        let t = out_mesh(
            taper.eval(&inputs(&taper, &mesh, &[("factor", Value::Scalar(1.0))])).unwrap(),
        );
        // k = 1/2 per unit: the top (y = 2) scales by 1 + 2k = 2.
        let top = mesh.positions.iter().position(|p| p.y == 2.0).unwrap();
        assert_close!(t.positions[top].x, mesh.positions[top].x * 2.0, 1e-14);
        assert!(SimpleDeformNode::from_args(&s(&["y"])).is_err());
        assert!(SimpleDeformNode::from_args(&s(&["twist", "lock Q"])).is_err());
        assert!(SimpleDeformNode::from_args(&s(&["twist", "lock XZ"])).is_ok());
        let e = node.eval(&inputs(&node, &mesh, &[("angle", Value::Scalar(f64::NAN))]));
        assert!(e.unwrap_err().contains("angle"));
    }

    #[test]
    fn barr_identity_parameters_give_the_input_bitwise_and_twist_matches_fig_4_17() {
        let mesh = column();
        for mode in ["taper", "twist", "bend", "flare", "squash", "sine", "wave"] {
            for axis in ["x", "y", "z"] {
                let node = BarrNode::from_args(&s(&[mode, axis])).unwrap();
                let out = out_mesh(node.eval(&inputs(&node, &mesh, &[])).unwrap());
                if mode == "squash" {
                    // low + (z − low)·1 rounds: the identity within an ulp.
                    for (a, b) in out.positions.iter().zip(&mesh.positions) {
                        assert_close!((*a - *b).length(), 0.0, 1e-15);
                    }
                } else {
                    assert_eq!(out.positions, mesh.positions, "{mode} along {axis}");
                }
            }
        }
        // Twist along y by θ(y) = 30°·y: about the y axis, right-handed from local z.
        let node = BarrNode::from_args(&s(&["twist"])).unwrap();
        let out =
            out_mesh(node.eval(&inputs(&node, &mesh, &[("b", Value::Scalar(30.0))])).unwrap());
        for (p, q) in mesh.positions.iter().zip(&out.positions) {
            let th = (30.0 * p.y).to_radians();
            // Local (x, y, z) = (z, x, y) of the world; rotate local (x, y) by θ; back.
            let (lx, ly) = (p.z, p.x);
            let (rx, ry) = (lx * th.cos() - ly * th.sin(), lx * th.sin() + ly * th.cos());
            assert_close!((*q - DVec3::new(ry, p.y, rx)).length(), 0.0, 1e-14);
            // A twist keeps the distance to the axis.
            assert_close!(q.x.hypot(q.z), p.x.hypot(p.z), 1e-14);
        }
        // Bend about the centre y0 = 1/rate: points on the axis (local y = 0) keep their arc
        // length, z − z_min = y0·θ, on the circle of radius y0 around (y0, z_min).
        let line: Vec<DVec3> = (0..=10).map(|i| DVec3::new(0.0, 0.0, 0.2 * i as f64)).collect();
        let line = Arc::new(Mesh::from_triangles(line, &[[0, 1, 2]]).unwrap());
        let bend = BarrNode::from_args(&s(&["bend", "z"])).unwrap();
        let set = [
            ("rate", Value::Scalar(45.0)),
            ("z_min", Value::Scalar(0.4)),
            ("z_max", Value::Scalar(1.6)),
        ];
        let out = out_mesh(bend.eval(&inputs(&bend, &line, &set)).unwrap());
        let y0 = 1.0 / 45f64.to_radians();
        for (p, q) in line.positions.iter().zip(&out.positions) {
            if p.z < 0.4 {
                assert_eq!(p, q, "below z_min: unmoved");
            } else if p.z <= 1.6 {
                let th = (p.z - 0.4) / y0;
                assert_close!(q.y, y0 - y0 * th.cos(), 1e-14);
                assert_close!(q.z, 0.4 + y0 * th.sin(), 1e-14);
            }
        }
        assert!(BarrNode::from_args(&s(&["w"])).is_err());
        assert!(BarrNode::from_args(&s(&["y"])).is_err());
    }

    #[test]
    fn pull_moves_the_seed_fully_and_far_vertices_not_at_all() {
        let mesh = Arc::new(Mesh::icosphere(1.0, 2));
        let node = PullNode::from_args(&s(&["smooth", "euclidean"])).unwrap();
        let same = node.eval(&inputs(&node, &mesh, &[])).unwrap();
        assert!(Arc::ptr_eq(&out_mesh(same), &mesh), "no move: the input itself");
        let mv = DVec3::new(0.0, 0.3, 0.0);
        let set = [
            ("seed", Value::Vec3(DVec3::new(0.0, 1.1, 0.0))),
            ("radius", Value::Scalar(0.8)),
            ("move", Value::Vec3(mv)),
        ];
        let out = out_mesh(node.eval(&inputs(&node, &mesh, &set)).unwrap());
        let top = nearest_vertex(&mesh.positions, DVec3::Y).unwrap();
        for (i, (p, q)) in mesh.positions.iter().zip(&out.positions).enumerate() {
            let d = (*p - mesh.positions[top]).length();
            let x = d / 0.8;
            let w = if x >= 1.0 { 0.0 } else { 3.0 * (1.0 - x).powi(2) - 2.0 * (1.0 - x).powi(3) };
            // The falloff factor is computed in Blender's f32 arithmetic (deform::Falloff), so
            // it is within a few f32 ulp of the f64 formula here.
            assert_close!((*q - (*p + mv * w)).length(), 0.0, 1e-7 * mv.length());
            if i == top {
                assert_eq!(*q, *p + mv);
            }
        }
        assert!(node.bound.is_bound());
        assert!(PullNode::from_args(&s(&["power x"])).is_err());
        assert!(PullNode::from_args(&s(&["power 2", "geodesic"])).is_ok());
        let bad = [("radius", Value::Scalar(-1.0)), ("move", Value::Vec3(mv))];
        assert!(node.eval(&inputs(&node, &mesh, &bad)).is_err());
    }
}
