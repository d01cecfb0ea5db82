//! Test meshes.

use geom::{DVec3, Mesh};

/// Reads an OBJ file of `tests/data` (vertices and triangle fans; order kept).
pub(crate) fn load(name: &str) -> Mesh {
    let path = format!("{}/tests/data/{name}.obj", env!("CARGO_MANIFEST_DIR"));
    let m = inbetween_io::read_mesh(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
    Mesh::from_triangles(m.positions.clone(), &m.triangles()).unwrap()
}

/// Every committed test mesh.
pub(crate) const ALL: [&str; 10] = [
    "tetrahedron",
    "octahedron",
    "cube",
    "icosphere_l1",
    "icosphere_l3",
    "l_block",
    "blender_cylinder_fan_256",
    "hand_small",
    "dumbbell_small",
    "u_tube_small",
];

/// A UV sphere with `segments` meridians and `rings` rings: poles of valence `segments`.
pub(crate) fn uv_sphere(segments: u32, rings: u32) -> Mesh {
    let mut p = vec![DVec3::Y];
    for r in 1..rings {
        let th = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let ph = std::f64::consts::TAU * s as f64 / segments as f64;
            p.push(DVec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()));
        }
    }
    p.push(DVec3::NEG_Y);
    let south = p.len() as u32 - 1;
    let idx = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
    let mut t = Vec::new();
    for s in 0..segments {
        t.push([0, idx(1, s), idx(1, s + 1)]);
        for r in 1..rings - 1 {
            t.push([idx(r, s), idx(r + 1, s), idx(r + 1, s + 1)]);
            t.push([idx(r, s), idx(r + 1, s + 1), idx(r, s + 1)]);
        }
        t.push([idx(rings - 1, s), south, idx(rings - 1, s + 1)]);
    }
    Mesh::from_triangles(p, &t).unwrap()
}
