//! Every golden in tests/data/golden, checked against its anchor's tolerance.

use deform::{Spec, Stage, build_lattice};
use geom::DVec3;
use serde_json::{Value, json};

use crate::{data_dir, read_obj};

/// Blender works in `f32`: lattice and `SimpleDeform` within 1e-5 × the box (or mesh) size.
const BLENDER_TOL: f64 = 1e-5;
/// `PyGeM` is `f64` (reproduced by `ref_formulas.py`, written with 17 digits).
const PYGEM_TOL: f64 = 1e-9;
/// Blender's falloffs (Euclidean metric): exact formulas, `f32` output.
const FALLOFF_TOL: f64 = 1e-6;
/// Blender's "connected" distance, reproduced in its element order and `f32` arithmetic
/// (`deform::connected_distances`): the same tolerance.
const GEODESIC_TOL: f64 = 1e-6;

struct Case {
    name: String,
    anchor: String,
    mesh: String,
    params: Value,
    expected: Vec<DVec3>,
}

fn cases() -> Vec<Case> {
    let dir = data_dir().join("golden");
    let mut names: Vec<_> =
        std::fs::read_dir(&dir).expect("golden dir").map(|e| e.expect("entry").path()).collect();
    names.sort();
    names
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            let v: Value =
                serde_json::from_str(&std::fs::read_to_string(&p).expect("read")).expect("json");
            let e: Vec<f64> = v["expected"]
                .as_array()
                .expect("expected")
                .iter()
                .map(|x| x.as_f64().expect("f64"))
                .collect();
            Case {
                name: v["name"].as_str().expect("name").into(),
                anchor: v["anchor"].as_str().expect("anchor").into(),
                mesh: v["mesh"].as_str().expect("mesh").into(),
                params: v["params"].clone(),
                expected: e.chunks(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect(),
            }
        })
        .collect()
}

fn stage(c: &Case) -> Value {
    let mut p = c.params.clone();
    let o = p.as_object_mut().expect("params object");
    match c.anchor.as_str() {
        "blender.lattice" => {
            o.insert("type".into(), json!("lattice"));
        }
        "pygem.ffd" => {
            o.insert("type".into(), json!("lattice"));
            o.insert("basis".into(), json!("bernstein"));
        }
        // The connected goldens come from a Blender on this 2-CPU machine; the default would
        // follow the machine the test runs on.
        "blender.proportional" if o.get("metric") == Some(&json!("geodesic")) => {
            o.entry("blender_threads").or_insert(json!(2));
        }
        _ => {}
    }
    p
}

fn max_err(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (*x - *y).abs().max_element()).fold(0.0, f64::max)
}

#[test]
fn goldens_match_their_anchors() {
    let cases = cases();
    assert!(cases.len() >= 40, "only {} goldens", cases.len());
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for c in &cases {
        let mesh = read_obj(&c.mesh);
        let st = stage(c);
        let spec = Spec::from_value(&json!({ "stages": [st] }))
            .unwrap_or_else(|e| panic!("{}: {e}", c.name));
        let out = spec.apply(&mesh).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        let err = max_err(&out, &c.expected);
        let tol = match c.anchor.as_str() {
            "blender.lattice" | "pygem.ffd" => {
                let Stage::Lattice(l) = &spec.stages()[0] else { unreachable!("lattice") };
                let (rest, _, _) = build_lattice(0, l, &mesh.positions).expect("lattice");
                let size = rest.frame().max_extent();
                if c.anchor == "pygem.ffd" { PYGEM_TOL } else { BLENDER_TOL * size }
            }
            "blender.simple_deform" => BLENDER_TOL * mesh.aabb().size().max_element(),
            "blender.proportional" => {
                if c.params["metric"] == "geodesic" {
                    GEODESIC_TOL
                } else {
                    FALLOFF_TOL
                }
            }
            a => panic!("unknown anchor {a}"),
        };
        report.push(format!("{:40} {:24} err {:.3e} tol {:.1e}", c.name, c.anchor, err, tol));
        if err.is_nan() || err > tol {
            failures.push(format!("{}: error {err:e} > {tol:e}", c.name));
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
