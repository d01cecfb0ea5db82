//! `inbetween shape`: cases found by the randomised sweep (`crates/shape/tools/shape_sweep.py
//! --bad-input`): impossible parameters are refused naming the option, before any work and
//! without output, instead of aborting on a failed allocation.

use geom::Mesh;

use crate::{assert_bad_input, run_in, scratch};

#[test]
fn shape_refuses_impossible_sample_and_frame_counts() {
    let d = scratch("shape-sweep-params");
    inbetween_io::obj::write(&d.join("s.obj"), &Mesh::icosphere(1.0, 1)).unwrap();
    let axial = |extra: &[&str]| {
        let mut args = vec!["shape", "s.obj", "s.obj", "--method", "axial", "-o", "out"];
        args.extend_from_slice(extra);
        run_in(&d, &args)
    };
    // These aborted with "memory allocation of 153600000048 bytes failed" (SIGABRT).
    assert_bad_input(&axial(&["--slices", "100000000"]), "--slices 100000000", "at most");
    assert_bad_input(&axial(&["--rays", "100000000"]), "--rays 100000000", "at most");
    // These named the mesh, not the option.
    assert_bad_input(&axial(&["--slices", "0"]), "--slices", "at least 1, got 0");
    assert_bad_input(&axial(&["--rays", "2"]), "--rays", "at least 3, got 2");
    let out = run_in(&d, &["shape", "s.obj", "s.obj", "--frames", "1000000000", "-o", "out"]);
    assert_bad_input(&out, "--frames 1000000000", "write fewer frames");
    assert!(!d.join("out").exists(), "nothing written");
}

/// A slice plane through mesh vertices (the icosphere's middle slice along its longest box
/// side holds vertices of the icosahedron): the contour repeated those points and the star
/// test refused the slice.
#[test]
fn shape_axial_slices_through_vertices() {
    let d = scratch("shape-sweep-axial");
    inbetween_io::obj::write(&d.join("s.obj"), &Mesh::icosphere(1.0, 1)).unwrap();
    let out = run_in(
        &d,
        &[
            "shape", "s.obj", "s.obj", "--method", "axial", "--slices", "1", "--rays", "8", "-o",
            "out", "--frames", "2",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let f = inbetween_io::read_mesh(&d.join("out/frame_0001.obj")).unwrap();
    assert_eq!(f.vertex_count(), 2 + 8);
    // Every sample of the middle slice lies on the sphere's facets: within the unit ball and
    // outside the icosahedron's inscribed sphere.
    for p in &f.positions[1..9] {
        let r = p.length();
        assert!(r <= 1.0 + 1e-12 && r > 0.79, "{r}");
    }
}
