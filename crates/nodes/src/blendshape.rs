//! The blend-shape node (§4.3, `blend` crate): a base mesh, targets with one weight input
//! each, in-betweens and correctives.

use std::sync::Arc;

use blend::{BlendShapes, Combination, Inbetween, SparseDelta, Target};
use geom::{DVec3, Mesh};
use scene::node::StaticArg;
use scene::{AssetLoader, Node, Port, Value};

use crate::cache::{BindCache, Key};
use crate::ports::{Inputs, is_ident, mesh_out, mesh_port, number_tag, strings, with_positions};

/// Where a shape comes from.
#[derive(Clone, Debug)]
enum Source {
    /// A mesh input (index into the node's inputs).
    Input(usize),
    /// A file, loaded when the scene loads.
    File(Arc<Mesh>),
}

/// One declared shape: a target's shape at weight 1, an in-between, or a corrective's shape.
#[derive(Clone, Debug)]
struct ShapeDecl {
    /// The target it belongs to.
    target: String,
    /// The weight at which it is reached (1 for a plain target and a corrective).
    weight: f64,
    source: Source,
}

/// A corrective: `name = a * b * …` (product) or `name = min(a, b, …)`.
#[derive(Clone, Debug)]
struct Corrective {
    name: String,
    kind: Combination,
    of: Vec<String>,
}

/// `blend(base, "smile", "blink", …, smile_shape: m, smile: w, …)`: blend shapes.
///
/// Each string argument declares a shape:
/// - `"NAME"`: a target `NAME`, its shape the mesh input `NAME_shape`, its weight the input
///   `NAME` (default 0) — connect a channel, an expression, keys through an avar, or an actor;
/// - `"NAME from FILE"`: the target's shape loaded from a mesh file (through the scene's
///   asset loader) when the scene loads; the weight input `NAME`;
/// - `"NAME@W"` / `"NAME@W from FILE"`: an in-between of `NAME` reached at weight `W`
///   (Maya's in-betweens; input `NAME_shape_W` with `.` written `_` and `-` written `m`,
///   e.g. `smile_shape_0_5`);
/// - `"FIX = A * B"` / `"FIX = min(A, B)"` (each optionally `from FILE`): a corrective shape
///   (input `FIX_shape`) that activates on the product or the minimum of other targets'
///   weights; it has no weight input;
/// - `"catmull_rom"`: Catmull-Rom instead of linear interpolation through in-betweens;
/// - `"mask NAME x0 y0 z0 x1 y1 z1 [BLEND]"`: a per-vertex mask on target `NAME`: 1 for base
///   vertices inside the box, falling smoothly to 0 at distance `BLEND` outside it (0: a hard
///   edge) — e.g. a smile on the left half of the face only.
///
/// The result is `base + Σ Dᵢ(wᵢ)` over the targets (see the `blend` crate); every shape must
/// have the base's connectivity (a clear error names the first face that differs). The
/// sparse deltas are computed once per set of input meshes: with shapes from
/// time-independent nodes or files, once for the whole animation. Put the node before a
/// deformer (blend, then deform) or after deformers (give it deformed base and shapes).
#[derive(Debug)]
pub struct BlendNode {
    shapes: Vec<ShapeDecl>,
    /// Plain targets in declaration order: they own the weight inputs.
    targets: Vec<String>,
    correctives: Vec<Corrective>,
    interpolation: Inbetween,
    /// Masks: target, box corners, blend distance.
    masks: Vec<(String, DVec3, DVec3, f64)>,
    /// Input ports (built once).
    ports: Vec<Port>,
    rig: BindCache<BlendShapes>,
}

impl BlendNode {
    /// The registry doc.
    pub const DOC: &'static str = "blend(base, \"smile\", \"blink from blink.obj\", \"smile@0.5\", \"fix = smile * blink\", smile_shape, smile, …): blend shapes with one weight input per target, in-betweens and correctives";

    /// Parses the shape declarations, loading shape files through `loader`.
    pub fn from_args(args: &[StaticArg], loader: &dyn AssetLoader) -> Result<BlendNode, String> {
        let mut shapes = Vec::new();
        let mut targets: Vec<String> = Vec::new();
        let mut correctives: Vec<Corrective> = Vec::new();
        let mut interpolation = Inbetween::Linear;
        let mut masks = Vec::new();
        let mut ports = vec![mesh_port("base")];
        let name_ok = |n: &str, what: &str| -> Result<(), String> {
            if is_ident(n) {
                Ok(())
            } else {
                Err(format!("blend: {what} \"{n}\" is not a name (letters, digits, _)"))
            }
        };
        for s in strings(args) {
            if s.trim() == "catmull_rom" {
                interpolation = Inbetween::CatmullRom;
                continue;
            }
            if let Some(rest) = s.trim().strip_prefix("mask ") {
                let mut words = rest.split_whitespace();
                let name = words.next().unwrap_or_default().to_string();
                let nums: Option<Vec<f64>> = words.map(|w| w.parse().ok()).collect();
                let nums = nums
                    .filter(|v| (v.len() == 6 || v.len() == 7) && v.iter().all(|x| x.is_finite()))
                    .ok_or_else(|| {
                        format!("blend: \"{s}\": write \"mask NAME x0 y0 z0 x1 y1 z1 [blend]\"")
                    })?;
                if !targets.contains(&name) && !correctives.iter().any(|c| c.name == name) {
                    return Err(format!(
                        "blend: mask of \"{name}\", which is not a target declared before it"
                    ));
                }
                let (a, b) =
                    (DVec3::new(nums[0], nums[1], nums[2]), DVec3::new(nums[3], nums[4], nums[5]));
                masks.push((name, a.min(b), a.max(b), nums.get(6).copied().unwrap_or(0.0)));
                continue;
            }
            let (decl, file) = match s.split_once(" from ") {
                Some((d, f)) => (d.trim(), Some(f.trim())),
                None => (s.trim(), None),
            };
            let mut shape_port = |port: String, target: &str, weight: f64| -> Result<(), String> {
                let source = match file {
                    Some(f) => Source::File(Arc::new(
                        loader.load_mesh(f).map_err(|e| format!("blend: {e}"))?,
                    )),
                    None => {
                        ports.push(mesh_port(&port));
                        Source::Input(ports.len() - 1)
                    }
                };
                shapes.push(ShapeDecl { target: target.into(), weight, source });
                Ok(())
            };
            if let Some((name, rule)) = decl.split_once('=') {
                let (name, rule) = (name.trim(), rule.trim());
                name_ok(name, "corrective")?;
                let (kind, of): (Combination, Vec<String>) = if let Some(inner) =
                    rule.strip_prefix("min(").and_then(|r| r.strip_suffix(')'))
                {
                    (Combination::Min, inner.split(',').map(|x| x.trim().to_string()).collect())
                } else {
                    (Combination::Product, rule.split('*').map(|x| x.trim().to_string()).collect())
                };
                for d in &of {
                    if !targets.contains(d) {
                        return Err(format!(
                            "blend: corrective \"{name}\" names \"{d}\", which is not a target declared before it"
                        ));
                    }
                }
                correctives.push(Corrective { name: name.into(), kind, of });
                shape_port(format!("{name}_shape"), name, 1.0)?;
            } else if let Some((name, w)) = decl.split_once('@') {
                let name = name.trim();
                let w: f64 = w
                    .trim()
                    .parse()
                    .ok()
                    .filter(|w: &f64| w.is_finite() && *w != 0.0)
                    .ok_or_else(|| {
                        format!("blend: \"{s}\": the in-between weight must be a non-zero number")
                    })?;
                if !targets.iter().any(|t| t == name) {
                    return Err(format!(
                        "blend: in-between \"{s}\" of \"{name}\", which is not a target declared before it"
                    ));
                }
                shape_port(format!("{name}_shape_{}", number_tag(w)), name, w)?;
            } else {
                name_ok(decl, "target")?;
                if targets.iter().any(|t| t == decl) || decl == "base" {
                    return Err(format!("blend: target \"{decl}\" is declared twice"));
                }
                targets.push(decl.into());
                shape_port(format!("{decl}_shape"), decl, 1.0)?;
            }
        }
        if targets.is_empty() {
            return Err("blend: declare at least one target, e.g. \"smile\"".into());
        }
        for t in &targets {
            ports.push(Port::scalar(t, 0.0));
        }
        let mut seen = std::collections::HashSet::new();
        for p in &ports {
            if !seen.insert(p.name.as_str()) {
                return Err(format!("blend: two inputs are called `{}`", p.name));
            }
        }
        Ok(BlendNode {
            shapes,
            targets,
            correctives,
            interpolation,
            masks,
            ports,
            rig: BindCache::default(),
        })
    }

    /// Builds the rig on `base` from the shapes.
    fn build(&self, base: &Mesh, inp: &Inputs<'_>) -> Result<BlendShapes, String> {
        let mut rig = BlendShapes::new(base.positions.clone()).map_err(|e| e.to_string())?;
        let delta = |d: &ShapeDecl| -> Result<SparseDelta, String> {
            let m: &Mesh = match &d.source {
                Source::Input(i) => inp.mesh(*i)?,
                Source::File(m) => m,
            };
            SparseDelta::from_meshes(base, m).map_err(|e| {
                format!("blend: shape of \"{}\" at weight {}: {e}", d.target, d.weight)
            })
        };
        let mut add = |name: &str, corrective: Option<&Corrective>| -> Result<(), String> {
            let mut main = None;
            let mut between = Vec::new();
            for d in self.shapes.iter().filter(|d| d.target == name) {
                if d.weight == 1.0 && main.is_none() {
                    main = Some(delta(d)?);
                } else {
                    between.push((d.weight, delta(d)?));
                }
            }
            let main = main.ok_or_else(|| format!("blend: target \"{name}\" has no shape"))?;
            let mut t = Target::new(name, main);
            if !between.is_empty() {
                t = t.with_inbetweens(between, self.interpolation);
            }
            if let Some(c) = corrective {
                t = t.with_combination(c.kind, c.of.clone());
            }
            if let Some((_, min, max, blend)) = self.masks.iter().find(|m| m.0 == name) {
                t = t.with_mask(deform::region_weights(&base.positions, *min, *max, *blend));
            }
            rig.add_target(t).map_err(|e| format!("blend: {e}"))
        };
        for t in &self.targets {
            add(t, None)?;
        }
        for c in &self.correctives {
            add(&c.name, Some(c))?;
        }
        Ok(rig)
    }
}

impl Node for BlendNode {
    fn inputs(&self) -> Vec<Port> {
        self.ports.clone()
    }

    fn outputs(&self) -> Vec<Port> {
        mesh_out()
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let inp = Inputs { ports: &self.ports, values: inputs };
        let base = inp.mesh(0)?;
        let mut meshes = vec![base];
        for d in &self.shapes {
            if let Source::Input(i) = d.source {
                meshes.push(inp.mesh(i)?);
            }
        }
        let rig = self.rig.get_or_try(Key::new(&meshes, &[]), || self.build(base, &inp))?;
        // One weight per rig target, in the order added: plain targets, then correctives
        // (whose values are ignored: they follow their drivers).
        let first_weight = self.ports.len() - self.targets.len();
        let mut w = Vec::with_capacity(self.targets.len() + self.correctives.len());
        for k in 0..self.targets.len() {
            w.push(inp.scalar(first_weight + k)?);
        }
        w.resize(self.targets.len() + self.correctives.len(), 0.0);
        let p = rig.evaluate(&w).map_err(|e| format!("blend: {e}"))?;
        with_positions(base, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::DVec3;
    use scene::{MemoryAssets, NoAssets};
    use test_support::assert_close;

    fn s(v: &[&str]) -> Vec<StaticArg> {
        v.iter().map(|x| StaticArg::Str((*x).into())).collect()
    }

    fn moved(base: &Mesh, f: impl Fn(DVec3) -> DVec3) -> Arc<Mesh> {
        let mut m = base.clone();
        for p in &mut m.positions {
            *p = f(*p);
        }
        Arc::new(m)
    }

    /// Evaluates with the named inputs (meshes or weights); other weights 0.
    fn run(node: &BlendNode, base: &Arc<Mesh>, set: &[(&str, Value)]) -> Result<Arc<Mesh>, String> {
        let vals: Vec<Value> = node
            .inputs()
            .iter()
            .map(|p| {
                if p.name == "base" {
                    Value::Mesh(Arc::clone(base))
                } else if let Some((_, v)) = set.iter().find(|(n, _)| *n == p.name) {
                    v.clone()
                } else {
                    p.default.clone().expect("weights have defaults")
                }
            })
            .collect();
        node.eval(&vals).map(|v| v[0].as_mesh().unwrap().clone())
    }

    #[test]
    fn weights_zero_give_the_base_bitwise_and_one_gives_the_target() {
        let base = Arc::new(Mesh::icosphere(1.0, 2));
        let smile = moved(&base, |p| if p.y < 0.0 { p + DVec3::new(0.0, 0.1, 0.05) } else { p });
        let blink = moved(&base, |p| p * 0.9);
        let node = BlendNode::from_args(&s(&["smile", "blink"]), &NoAssets).unwrap();
        let names: Vec<String> = node.inputs().iter().map(|p| p.name.clone()).collect();
        assert_eq!(names, ["base", "smile_shape", "blink_shape", "smile", "blink"]);
        let shapes = [
            ("smile_shape", Value::Mesh(smile.clone())),
            ("blink_shape", Value::Mesh(blink.clone())),
        ];
        let out = run(&node, &base, &shapes).unwrap();
        assert_eq!(out.positions, base.positions, "weights 0 give the base bit for bit");
        let mut set = shapes.to_vec();
        set.push(("smile", Value::Scalar(1.0)));
        let out = run(&node, &base, &set).unwrap();
        for (a, b) in out.positions.iter().zip(&smile.positions) {
            assert_close!((*a - *b).length(), 0.0, 1e-12);
        }
        // Linear in each weight, negative and above 1 allowed.
        set.push(("blink", Value::Scalar(-0.5)));
        let out = run(&node, &base, &set).unwrap();
        for i in 0..base.vertex_count() {
            let e = smile.positions[i] + (blink.positions[i] - base.positions[i]) * -0.5;
            assert_close!((out.positions[i] - e).length(), 0.0, 1e-12);
        }
    }

    #[test]
    fn inbetweens_pass_through_their_shapes_and_correctives_follow_the_product() {
        let base = Arc::new(Mesh::icosphere(1.0, 1));
        let full = moved(&base, |p| p + DVec3::new(0.0, 1.0, 0.0));
        let half = moved(&base, |p| p + DVec3::new(0.3, 0.5, 0.0));
        let jaw = moved(&base, |p| p + DVec3::new(0.0, 0.0, 1.0));
        let fix = moved(&base, |p| p + DVec3::new(1.0, 0.0, 0.0));
        let node = BlendNode::from_args(
            &s(&["smile", "smile@0.5", "jaw", "fix = smile * jaw"]),
            &NoAssets,
        )
        .unwrap();
        let names: Vec<String> = node.inputs().iter().map(|p| p.name.clone()).collect();
        assert_eq!(
            names,
            ["base", "smile_shape", "smile_shape_0_5", "jaw_shape", "fix_shape", "smile", "jaw"]
        );
        let mut set = vec![
            ("smile_shape", Value::Mesh(full.clone())),
            ("smile_shape_0_5", Value::Mesh(half.clone())),
            ("jaw_shape", Value::Mesh(jaw)),
            ("fix_shape", Value::Mesh(fix)),
            ("smile", Value::Scalar(0.5)),
        ];
        let out = run(&node, &base, &set).unwrap();
        // The in-between's delta exactly at its weight (positions within rounding).
        for (a, b) in out.positions.iter().zip(&half.positions) {
            assert_close!((*a - *b).length(), 0.0, 1e-15);
        }
        // smile 0.5, jaw 0.5: smile's half shape + jaw/2 + fix·0.25.
        set.push(("jaw", Value::Scalar(0.5)));
        let out = run(&node, &base, &set).unwrap();
        for i in 0..base.vertex_count() {
            let e = half.positions[i] + DVec3::new(0.25, 0.0, 0.5);
            assert_close!((out.positions[i] - e).length(), 0.0, 1e-12);
        }
        // The rig was bound once for these meshes.
        assert!(node.rig.is_bound());
    }

    #[test]
    fn a_mask_limits_a_target_to_its_box() {
        let base = Arc::new(Mesh::icosphere(1.0, 2));
        let up = moved(&base, |p| p + DVec3::Y);
        let node = BlendNode::from_args(&s(&["up", "mask up 0 -2 -2 2 2 2"]), &NoAssets).unwrap();
        let out =
            run(&node, &base, &[("up_shape", Value::Mesh(up.clone())), ("up", Value::Scalar(1.0))])
                .unwrap();
        for ((p, q), b) in out.positions.iter().zip(&up.positions).zip(&base.positions) {
            // Hard mask: x ≥ 0 moves fully, x < 0 not at all.
            assert_eq!(*p, if b.x >= 0.0 { *q } else { *b });
        }
        for bad in
            [&["up", "mask up 0 0 0"][..], &["mask up 0 0 0 1 1 1"], &["up", "mask up 0 0 0 1 1 x"]]
        {
            assert!(BlendNode::from_args(&s(bad), &NoAssets).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn target_order_does_not_change_the_result() {
        let base = Arc::new(Mesh::icosphere(1.0, 1));
        let a = moved(&base, |p| p * 1.1 + DVec3::new(0.1, 0.0, 0.0));
        let b = moved(&base, |p| p * 0.7);
        let run_with = |order: &[&str]| {
            let node = BlendNode::from_args(&s(order), &NoAssets).unwrap();
            run(
                &node,
                &base,
                &[
                    ("a_shape", Value::Mesh(a.clone())),
                    ("b_shape", Value::Mesh(b.clone())),
                    ("a", Value::Scalar(0.3)),
                    ("b", Value::Scalar(0.9)),
                ],
            )
            .unwrap()
        };
        assert_eq!(run_with(&["a", "b"]).positions, run_with(&["b", "a"]).positions);
    }

    #[test]
    fn shapes_from_files_and_clear_errors() {
        let base = Mesh::icosphere(1.0, 1);
        let mut assets = MemoryAssets::new();
        assets.meshes.insert("up.obj".into(), (*moved(&base, |p| p + DVec3::Y)).clone());
        assets.meshes.insert("cube.obj".into(), Mesh::unit_cube());
        let node = BlendNode::from_args(&s(&["up from up.obj"]), &assets).unwrap();
        let base = Arc::new(base);
        let out = run(&node, &base, &[("up", Value::Scalar(2.0))]).unwrap();
        assert_close!(out.positions[0].y, base.positions[0].y + 2.0, 1e-12);
        // Another connectivity: the error names the shape.
        let node = BlendNode::from_args(&s(&["box from cube.obj"]), &assets).unwrap();
        let e = run(&node, &base, &[]).unwrap_err();
        assert!(e.contains("\"box\"") && e.contains("vertices"), "{e}");
        for bad in [
            &["missing from nope.obj"][..],
            &[],
            &["a", "a"],
            &["a@0"],
            &["b@0.5"],
            &["fix = a * b", "a"],
            &["my-target"],
        ] {
            assert!(BlendNode::from_args(&s(bad), &assets).is_err(), "{bad:?}");
        }
        let node = BlendNode::from_args(&s(&["up from up.obj"]), &assets).unwrap();
        let e = run(&node, &base, &[("up", Value::Scalar(f64::NAN))]).unwrap_err();
        assert!(e.contains("`up`"), "{e}");
    }
}
