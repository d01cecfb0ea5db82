//! End-to-end properties of the spec pipeline and of the FFD on random lattices.

use deform::{Basis, FfdBinding, FfdOptions, Lattice, OutsidePolicy, Parallelepiped, Spec};
use geom::DVec3;
use proptest::prelude::*;
use serde_json::json;

use crate::read_obj;

fn run(stage: serde_json::Value, mesh: &str) -> (Vec<DVec3>, Vec<DVec3>) {
    let m = read_obj(mesh);
    let out =
        Spec::from_value(&json!({ "stages": [stage] })).expect("spec").apply(&m).expect("apply");
    (out, m.positions)
}

fn assert_same(a: &[DVec3], b: &[DVec3], tol: f64) {
    for (x, y) in a.iter().zip(b) {
        assert!((*x - *y).abs().max_element() <= tol, "{x} vs {y}");
    }
}

#[test]
fn identity_stages_are_identity() {
    for basis in ["bernstein", "linear", "cardinal", "catmull_rom", "bspline"] {
        for policy in ["untouched", "extend", "extrapolate"] {
            let (o, p) = run(
                json!({"type": "lattice", "origin": [-0.5, -0.6, -0.4], "size": [1.1, 1.3, 0.9],
                       "rotation_deg": [10, 20, 30], "resolution": [4, 3, 5], "basis": basis,
                       "outside_policy": policy}),
                "sphere",
            );
            assert_same(&o, &p, 1e-14);
        }
    }
    for mode in ["twist", "bend"] {
        let (o, p) =
            run(json!({"type": "simple_deform", "mode": mode, "angle": 0, "axis": "Y"}), "cyl");
        assert_same(&o, &p, 0.0);
    }
    let (o, p) = run(
        json!({"type": "simple_deform", "mode": "taper", "factor": 0, "axis": "Z", "limits": [0.2, 0.6]}),
        "cyl",
    );
    assert_same(&o, &p, 1e-15);
    let line = json!([[-1.2, -0.3], [0.0, 0.2], [1.1, -0.1]]);
    let (o, p) = run(json!({"type": "polyline", "points": line, "deformed": line}), "grid");
    assert_same(&o, &p, 1e-12);
    let (o, p) = run(
        json!({"type": "grid2d", "origin": [-1.2, -1.2], "spacing": [0.3, 0.4], "resolution": [9, 7]}),
        "grid",
    );
    assert_same(&o, &p, 1e-14);
    let (o, p) = run(
        json!({"type": "cylindrical", "radius": 0.7, "height": 2.2,
                            "frame": {"location": [0, 0, -1.1]}, "resolution": [3, 8, 4]}),
        "cyl",
    );
    assert_same(&o, &p, 1e-14);
    let (o, p) =
        run(json!({"type": "pull", "seeds": [3], "move": [0, 0, 0], "radius": 1}), "sphere");
    assert_same(&o, &p, 0.0);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let m = read_obj("sphere");
    let spec = Spec::from_value(&json!({"stages": [
        {"type": "lattice", "resolution": [5, 4, 3], "basis": "bspline",
         "random": {"seed": 3, "amplitude": 0.1}},
        {"type": "lattice", "resolution": [3, 3, 3], "basis": "bernstein",
         "random": {"seed": 4, "amplitude": 0.1}},
        {"type": "simple_deform", "mode": "bend", "angle": 70, "axis": "Z"},
        {"type": "pull", "seeds": [10], "move": [0, 0.2, 0], "radius": 1.2, "metric": "geodesic"}
    ]}))
    .expect("spec");
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let two = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
    let a = one.install(|| spec.apply(&m)).expect("apply");
    let b = two.install(|| spec.apply(&m)).expect("apply");
    assert_eq!(a, b);
}

#[test]
fn animated_spec_interpolates_between_frames() {
    let m = read_obj("cyl");
    let spec = Spec::from_value(&json!({"stages": [
        {"type": "simple_deform", "mode": "twist", "angle": 0, "axis": "Z",
         "animate": {"angle": [[1, 0], [21, 180]]}}
    ]}))
    .expect("spec");
    let half = spec.at_frame(11.0).expect("frame").apply(&m).expect("apply");
    let direct = Spec::from_value(&json!({"stages": [
        {"type": "simple_deform", "mode": "twist", "angle": 90, "axis": "Z"}]}))
    .expect("spec")
    .apply(&m)
    .expect("apply");
    assert_eq!(half, direct);
}

fn frame_strategy() -> impl Strategy<Value = Parallelepiped> {
    // includes thin (nearly flat) and strongly sheared boxes
    (
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(0.01..2.0f64),
        prop::array::uniform3(-0.6..0.6f64),
    )
        .prop_filter_map("non-degenerate", |(o, s, sh)| {
            Parallelepiped::new(
                DVec3::from_array(o),
                DVec3::new(s[0], sh[0] * s[0], 0.0),
                DVec3::new(sh[1] * s[1], s[1], 0.0),
                DVec3::new(sh[2] * s[2], 0.0, s[2]),
            )
            .ok()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ffd_rest_lattice_is_identity_and_translation_translates(
        frame in frame_strategy(),
        res in prop::array::uniform3(1usize..6),
        basis in prop::sample::select(Basis::ALL.to_vec()),
        pts in prop::collection::vec(prop::array::uniform3(-0.3..1.3f64), 1..40),
        t in prop::array::uniform3(-1.0..1.0f64),
    ) {
        let rest = Lattice::new(frame, res).unwrap();
        let world: Vec<DVec3> = pts.iter().map(|p| frame.to_world(DVec3::from_array(*p))).collect();
        for outside in [OutsidePolicy::Extend, OutsidePolicy::Extrapolate] {
            let o = FfdOptions::DEFAULT.with_basis(basis).with_outside(outside);
            let b = FfdBinding::with_options(&world, &rest, o).unwrap();
            let id = b.deformed(&rest).unwrap();
            let scale = frame.max_extent().max(1.0);
            for (a, e) in id.iter().zip(&world) {
                prop_assert!((*a - *e).abs().max_element() <= 1e-12 * scale);
            }
            // partition of unity: moving every control point by t moves every point by t
            let t = DVec3::from_array(t);
            let moved = b.deformed(&rest.map_points(|p| p + t)).unwrap();
            for (a, e) in moved.iter().zip(&world) {
                prop_assert!((*a - (*e + t)).abs().max_element() <= 1e-12 * scale);
            }
        }
    }
}
