//! `inbetween shape`: exact ends, one topology, the glTF morph file, bad input.

use std::path::Path;

use geom::{DVec3, Mesh};

use crate::{assert_bad_input, run_in, scratch};

fn frames(dir: &Path, n: usize) -> Vec<Mesh> {
    (1..=n)
        .map(|i| inbetween_io::read_mesh(&dir.join(format!("frame_{i:04}.obj"))).expect("frame"))
        .collect()
}

/// Frame 1 holds every vertex of A bitwise and lies on A (same area and volume), the last
/// frame likewise for B, and all frames share one triangle list.
fn check_sequence(seq: &[Mesh], a: &Mesh, b: &Mesh) {
    let tris = seq[0].triangles();
    for f in seq {
        assert_eq!(f.triangles(), tris, "one topology across frames");
    }
    for (frame, input) in [(&seq[0], a), (&seq[seq.len() - 1], b)] {
        let have: std::collections::HashSet<[u64; 3]> =
            frame.positions.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
        for p in &input.positions {
            assert!(have.contains(&p.to_array().map(f64::to_bits)), "vertex {p} reproduced");
        }
        assert!((frame.area() - input.area()).abs() < 1e-12 * input.area());
        assert!((frame.signed_volume() - input.signed_volume()).abs() < 1e-12);
    }
}

fn octahedron() -> Mesh {
    let v = [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
    let t =
        [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    Mesh::from_triangles(v.to_vec(), &t).unwrap()
}

#[test]
fn shape_sphere_and_recursive_reproduce_the_ends_bitwise() {
    let d = scratch("shape");
    let a = Mesh::unit_cube().triangulated();
    let b = octahedron();
    inbetween_io::obj::write(&d.join("a.obj"), &a).unwrap();
    inbetween_io::obj::write(&d.join("b.obj"), &b).unwrap();
    let a = inbetween_io::read_mesh(&d.join("a.obj")).unwrap();
    for method in ["sphere", "recursive"] {
        let out = run_in(
            &d,
            &["shape", "a.obj", "b.obj", "--method", method, "--frames", "5", "-o", method],
        );
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        check_sequence(&frames(&d.join(method), 5), &a, &b);
    }
    // Landmarks: three corner pairs become shared vertices.
    std::fs::write(d.join("pairs.json"), "[[0, 0], [6, 1], [3, 4]]").unwrap();
    let out = run_in(
        &d,
        &[
            "shape",
            "a.obj",
            "b.obj",
            "--method",
            "recursive",
            "--landmarks",
            "pairs.json",
            "--frames",
            "3",
            "-o",
            "lm",
            "--format",
            "obj,glb",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let seq = frames(&d.join("lm"), 3);
    check_sequence(&seq, &a, &b);
    for (i, j) in [(0usize, 0usize), (6, 1), (3, 4)] {
        let shared = (0..seq[0].vertex_count())
            .filter(|&v| {
                seq[0].positions[v] == a.positions[i] && seq[2].positions[v] == b.positions[j]
            })
            .count();
        assert_eq!(shared, 1, "landmark ({i}, {j})");
    }
    let glb = std::fs::read(d.join("lm/morph.glb")).unwrap();
    assert_eq!(&glb[..4], b"glTF");
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    assert_eq!(json["meshes"][0]["extras"]["targetNames"][0], "B");
    assert_eq!(json["meshes"][0]["primitives"][0]["targets"].as_array().unwrap().len(), 1);
}

#[test]
fn shape_refuses_a_torus_and_bad_landmarks() {
    let d = scratch("shape-bad");
    inbetween_io::obj::write(&d.join("torus.obj"), &Mesh::torus(2.0, 0.5, 16, 8).triangulated())
        .unwrap();
    inbetween_io::obj::write(&d.join("cube.obj"), &Mesh::unit_cube().triangulated()).unwrap();
    for method in ["sphere", "recursive", "remesh"] {
        let out = run_in(&d, &["shape", "torus.obj", "cube.obj", "--method", method, "-o", "out"]);
        assert_bad_input(&out, "torus.obj", "genus 1");
    }
    std::fs::write(d.join("pairs.json"), "[[0, 1], [2]]").unwrap();
    let out = run_in(
        &d,
        &[
            "shape",
            "cube.obj",
            "cube.obj",
            "--method",
            "recursive",
            "--landmarks",
            "pairs.json",
            "-o",
            "out",
        ],
    );
    assert_bad_input(&out, "pairs.json", "landmark pair 1");
}
