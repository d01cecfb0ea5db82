//! Blender's connected proportional editing on a Blender of another CPU count: the goldens in
//! `tests/data/golden_threads` come from Blender 4.2 with its CPU count faked to 4 and 8
//! (`gen_sweep_goldens.py`), on meshes of more than 1000 faces, where Blender splits its edge
//! table by that count.

use deform::{Falloff, connected_distances, connected_distances_for_threads};
use geom::DVec3;
use serde_json::Value;

use crate::{data_dir, read_obj};

/// Blender's falloffs, `f32` output.
const TOL: f64 = 1e-6;

/// Our pull of the golden's parameters with Blender's connected distance for `threads`, and the
/// golden's positions.
fn pull(golden: &Value, threads: usize) -> (Vec<DVec3>, Vec<DVec3>) {
    let p = &golden["params"];
    let mesh = read_obj(golden["mesh"].as_str().expect("mesh"));
    let seeds: Vec<usize> = p["seeds"]
        .as_array()
        .expect("seeds")
        .iter()
        .map(|s| s.as_u64().expect("seed") as usize)
        .collect();
    let f = |v: &Value| v.as_f64().expect("number");
    let m = p["move"].as_array().expect("move");
    let mv = DVec3::new(f(&m[0]), f(&m[1]), f(&m[2]));
    let radius = f(&p["radius"]) as f32;
    let falloff = Falloff::from_name(p["falloff"].as_str().expect("falloff"), 0).expect("falloff");
    let d = connected_distances_for_threads(&mesh, &seeds, threads);
    let ours = mesh
        .positions
        .iter()
        .zip(&d)
        .map(|(x, &d)| *x + mv * falloff.blender_factor(d as f32, radius))
        .collect();
    let e: Vec<f64> = golden["expected"].as_array().expect("expected").iter().map(f).collect();
    (ours, e.chunks(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect())
}

fn max_err(a: &[DVec3], b: &[DVec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (*x - *y).abs().max_element()).fold(0.0, f64::max)
}

#[test]
fn connected_pulls_match_blender_on_4_and_8_threads() {
    let dir = data_dir().join("golden_threads");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .expect("golden_threads")
        .map(|e| e.expect("entry").path())
        .collect();
    names.sort();
    assert_eq!(names.len(), 2);
    for path in names {
        let g: Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("json");
        let threads = g["blender_threads"].as_u64().expect("blender_threads") as usize;
        let (ours, expected) = pull(&g, threads);
        let err = max_err(&ours, &expected);
        assert!(err <= TOL, "{}: {err:e} on {threads} threads", path.display());
        // The edge order matters on these: 2 threads (the machine the other goldens come from) miss them.
        let (two, _) = pull(&g, 2);
        let err2 = max_err(&two, &expected);
        assert!(err2 > 100.0 * TOL, "{}: 2 threads also within {err2:e}", path.display());
        eprintln!("{}: {err:.2e} on {threads} threads, {err2:.2e} on 2", path.display());
    }
}

#[test]
fn thread_count_matters_only_from_1000_faces() {
    // 326 vertices, fewer than 1000 faces: one edge table whatever the count.
    let m = read_obj("rand_cyl");
    assert!(m.face_count() < 1000);
    let d = connected_distances(&m, &[10, 313]);
    for t in [1, 3, 4, 8, 64] {
        assert_eq!(connected_distances_for_threads(&m, &[10, 313], t), d, "{t} threads");
    }
    // 1056 faces: 2 and 3 threads give one order, 4-7 another, 8 and more a third.
    let m = read_obj("rand_cyl_1k");
    let d = |t| connected_distances_for_threads(&m, &[649], t);
    assert_eq!(d(2), d(3));
    assert_eq!(d(4), d(7));
    assert_eq!(d(8), d(100));
    assert_ne!(d(2), d(8));
}
