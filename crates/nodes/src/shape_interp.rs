//! The shape-interpolation node (§4.4, `shape` crate): two meshes and `t` give the in-between
//! mesh.

use std::sync::Arc;

use geom::{DVec3, Mesh};
use scene::node::StaticArg;
use scene::{Node, Port, Value};
use shape::{
    ArapInterpolator, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarOptions,
    StarSampling, merge, resample,
};

use crate::cache::{BindCache, Key};
use crate::ports::{Inputs, mesh_out, mesh_port, strings};

/// The correspondence method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Method {
    Matching,
    Arap,
    Star(u32),
    Resample,
    Sphere,
}

/// What is computed once per pair of input meshes.
#[derive(Debug)]
struct Prepared {
    /// The common topology, positioned on A.
    template: Mesh,
    a: Vec<DVec3>,
    b: Vec<DVec3>,
    arap: Option<ArapInterpolator>,
}

/// `shape_interp(a, b, t, "sphere")`: the in-between of two meshes at `t ∈ [0, 1]`.
///
/// Methods (a string argument; default `matching`):
/// - `matching`: A and B share one topology (same vertex count; A's faces); vertex by vertex;
/// - `arap`: the same keys interpolated as-rigid-as-possibly (rotations do not collapse);
/// - `star` / `"star N"`: both meshes star-shaped; rays from their kernel points on an
///   icosphere of level `N` (default 3: 642 rays), one topology from the rays;
/// - `resample`: genus-0 meshes through certified sphere maps, A's topology carried onto B
///   (frame 0 is A exactly, the end approximates B);
/// - `sphere`: sphere maps and the merged topology (Kent, Carlson, Parent): both ends exact.
///
/// Inputs `a`, `b` (meshes; quads are triangulated for the sphere and star methods) and `t`
/// (clamped to `[0, 1]`). `t = 0` gives A's positions and `t = 1` B's bit for bit (of the
/// common mesh). The correspondence — sphere maps, the merge, the ray hits, the ARAP
/// factorisation — is computed once per pair of input meshes; each frame is then a blend.
#[derive(Debug)]
pub struct ShapeInterpNode {
    method: Method,
    prepared: BindCache<Prepared>,
}

impl ShapeInterpNode {
    /// The registry doc.
    pub const DOC: &'static str = "shape_interp(a, b, t, \"matching\"|\"arap\"|\"star\"|\"resample\"|\"sphere\"): 3D shape interpolation, t = 0 gives A and t = 1 gives B";

    /// Parses the method.
    pub fn from_args(args: &[StaticArg]) -> Result<ShapeInterpNode, String> {
        let mut method = Method::Matching;
        for s in strings(args) {
            method = match s.trim() {
                "matching" => Method::Matching,
                "arap" => Method::Arap,
                "star" => Method::Star(3),
                "resample" => Method::Resample,
                "sphere" => Method::Sphere,
                other => match other.strip_prefix("star ").map(|n| n.trim().parse::<u32>()) {
                    Some(Ok(n)) if n <= 7 => Method::Star(n),
                    _ => {
                        return Err(format!(
                            "shape_interp: unknown method \"{other}\" (matching, arap, star, \"star N\" with N ≤ 7, resample, sphere)"
                        ));
                    }
                },
            };
        }
        Ok(ShapeInterpNode { method, prepared: BindCache::default() })
    }

    fn prepare(&self, a: &Mesh, b: &Mesh) -> Result<Prepared, String> {
        let tri = |m: &Mesh| if m.is_triangle_mesh() { m.clone() } else { m.triangulated() };
        let map = |m: &Mesh, which: &str| {
            SphereMap::new(m, SphereMapOptions::DEFAULT)
                .map_err(|e| format!("shape_interp: mesh {which}: {e}"))
        };
        match self.method {
            Method::Matching | Method::Arap => {
                if a.vertex_count() != b.vertex_count() {
                    return Err(format!(
                        "shape_interp: matching needs one topology, but A has {} vertices and B {} (use \"sphere\" or \"resample\")",
                        a.vertex_count(),
                        b.vertex_count()
                    ));
                }
                let arap = if self.method == Method::Arap {
                    let keys = KeyShapes::new(
                        a,
                        vec![a.positions.clone(), b.positions.clone()],
                        vec![0.0, 1.0],
                    )
                    .map_err(|e| format!("shape_interp: {e}"))?;
                    Some(ArapInterpolator::new(keys).map_err(|e| format!("shape_interp: {e}"))?)
                } else {
                    None
                };
                Ok(Prepared {
                    template: a.clone(),
                    a: a.positions.clone(),
                    b: b.positions.clone(),
                    arap,
                })
            }
            Method::Star(level) => {
                let rays = StarSampling::new(StarOptions::DEFAULT.with_level(level));
                let (pa, _) =
                    rays.sample(&tri(a)).map_err(|e| format!("shape_interp: mesh A: {e}"))?;
                let (pb, _) =
                    rays.sample(&tri(b)).map_err(|e| format!("shape_interp: mesh B: {e}"))?;
                let template = Mesh::from_triangles(pa.clone(), &rays.triangles)
                    .map_err(|e| format!("shape_interp: {e}"))?;
                Ok(Prepared { template, a: pa, b: pb, arap: None })
            }
            Method::Resample => {
                let (a, b) = (tri(a), tri(b));
                let (ma, mb) = (map(&a, "A")?, map(&b, "B")?);
                let pb = resample(&a, &ma, &b, &mb).map_err(|e| format!("shape_interp: {e}"))?;
                Ok(Prepared { a: a.positions.clone(), template: a, b: pb, arap: None })
            }
            Method::Sphere => {
                let (a, b) = (tri(a), tri(b));
                let (ma, mb) = (map(&a, "A")?, map(&b, "B")?);
                let m = merge(&a, &ma, &b, &mb).map_err(|e| format!("shape_interp: {e}"))?;
                Ok(Prepared {
                    template: m.mesh_a(),
                    a: m.positions_a,
                    b: m.positions_b,
                    arap: None,
                })
            }
        }
    }
}

impl Node for ShapeInterpNode {
    fn inputs(&self) -> Vec<Port> {
        vec![mesh_port("a"), mesh_port("b"), Port::scalar("t", 0.0)]
    }

    fn outputs(&self) -> Vec<Port> {
        mesh_out()
    }

    fn eval(&self, inputs: &[Value]) -> Result<Vec<Value>, String> {
        let ports = self.inputs();
        let inp = Inputs { ports: &ports, values: inputs };
        let (a, b): (&Arc<Mesh>, &Arc<Mesh>) = (inp.mesh(0)?, inp.mesh(1)?);
        let t = inp.scalar(2)?.clamp(0.0, 1.0);
        let prep = self.prepared.get_or_try(Key::new(&[a, b], &[]), || self.prepare(a, b))?;
        let positions = if t == 0.0 {
            prep.a.clone()
        } else if t == 1.0 {
            prep.b.clone()
        } else if let Some(arap) = &prep.arap {
            arap.eval(t, Interpolation::Linear)
        } else {
            prep.a.iter().zip(&prep.b).map(|(p, q)| p.lerp(*q, t)).collect()
        };
        let mut out = prep.template.clone();
        out.positions = positions;
        Ok(vec![Value::Mesh(Arc::new(out))])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn s(v: &[&str]) -> Vec<StaticArg> {
        v.iter().map(|x| StaticArg::Str((*x).into())).collect()
    }

    fn at(node: &ShapeInterpNode, a: &Arc<Mesh>, b: &Arc<Mesh>, t: f64) -> Arc<Mesh> {
        let v = [Value::Mesh(Arc::clone(a)), Value::Mesh(Arc::clone(b)), Value::Scalar(t)];
        node.eval(&v).unwrap()[0].as_mesh().unwrap().clone()
    }

    #[test]
    fn matching_ends_are_the_inputs_and_the_middle_is_the_average() {
        let a = Arc::new(Mesh::icosphere(1.0, 2));
        let b = Arc::new(Mesh::icosphere(2.0, 2));
        for method in ["matching", "arap"] {
            let node = ShapeInterpNode::from_args(&s(&[method])).unwrap();
            assert_eq!(at(&node, &a, &b, 0.0).positions, a.positions, "{method}");
            assert_eq!(at(&node, &a, &b, 1.0).positions, b.positions, "{method}");
            assert_eq!(at(&node, &a, &b, -3.0).positions, a.positions, "{method}: clamped");
            let mid = at(&node, &a, &b, 0.5);
            for p in &mid.positions {
                assert_close!(p.length(), 1.5, 1e-9);
            }
        }
        let cube = Arc::new(Mesh::unit_cube());
        let node = ShapeInterpNode::from_args(&s(&["matching"])).unwrap();
        let v = [Value::Mesh(a), Value::Mesh(cube), Value::Scalar(0.5)];
        assert!(node.eval(&v).unwrap_err().contains("vertices"));
    }

    #[test]
    fn sphere_method_merges_cube_and_sphere_once_with_exact_ends() {
        let a = Arc::new(Mesh::unit_cube());
        let b = Arc::new(Mesh::icosphere(0.8, 1));
        let node = ShapeInterpNode::from_args(&s(&["sphere"])).unwrap();
        let m0 = at(&node, &a, &b, 0.0);
        let m1 = at(&node, &a, &b, 1.0);
        let mid = at(&node, &a, &b, 0.5);
        assert!(node.prepared.is_bound());
        assert_eq!(m0.vertex_count(), m1.vertex_count());
        assert_eq!(m0.raw_faces(), mid.raw_faces(), "one topology in every frame");
        // Every vertex of the cube appears bitwise at t = 0, every vertex of B at t = 1.
        for p in &a.positions {
            assert!(m0.positions.contains(p), "{p}");
        }
        for p in &b.positions {
            assert!(m1.positions.contains(p), "{p}");
        }
        // The merged mesh at t = 0 has the cube's volume; at t = 1 the icosphere's.
        assert_close!(m0.signed_volume(), a.signed_volume(), 1e-12);
        assert_close!(m1.signed_volume(), b.signed_volume(), 1e-12);
        let genus1 = Arc::new(Mesh::torus(1.0, 0.3, 8, 6));
        let v = [Value::Mesh(genus1), Value::Mesh(b), Value::Scalar(0.5)];
        assert!(node.eval(&v).unwrap_err().contains("mesh A"));
    }

    #[test]
    fn star_and_resample_share_one_topology() {
        let a = Arc::new(Mesh::unit_cube());
        let b = Arc::new(Mesh::icosphere(1.0, 2));
        let node = ShapeInterpNode::from_args(&s(&["star 2"])).unwrap();
        let m = at(&node, &a, &b, 1.0);
        assert_eq!(m.vertex_count(), 162);
        // Rays hit the sphere at (about) radius 1.
        for p in &m.positions {
            assert_close!(p.length(), 1.0, 0.02);
        }
        let node = ShapeInterpNode::from_args(&s(&["resample"])).unwrap();
        let m0 = at(&node, &a, &b, 0.0);
        assert_eq!(m0.positions, a.triangulated().positions);
        assert!(ShapeInterpNode::from_args(&s(&["star 9"])).is_err());
        assert!(ShapeInterpNode::from_args(&s(&["morph"])).is_err());
    }
}
