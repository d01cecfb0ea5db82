//! Recursive subdivision (§4.4.5): compatible meshes with exact ends.

use geom::{DQuat, Mesh};
use shape::{RecursiveError, recursive_subdivision};

use crate::data::load;
use crate::merging::check_ends;

/// One closed genus-0 topology, every original vertex bitwise on its own side, each end a
/// subdivision of its input (same area and volume): on every pair, convex or not.
#[test]
fn recursive_subdivision_reproduces_both_ends_exactly() {
    for (x, y) in [
        ("cube", "octahedron"),
        ("icosphere_l3", "cube"),
        ("tetrahedron", "icosphere_l1"),
        ("dumbbell_small", "icosphere_l3"),
        ("u_tube_small", "l_block"),
    ] {
        let (a, b) = (load(x), load(y));
        let m = recursive_subdivision(&a, &b, &[]).unwrap();
        check_ends(&m, &a, &b);
        assert_eq!(m.crossings, 0);
    }
}

/// Where the two objects split alike (cube × octahedron, a mesh with itself) the result is
/// compact and free of degenerate triangles: the §4.4.5 bound of `2 × max(V_A, V_B)`.
#[test]
fn recursive_subdivision_is_compact_on_similar_pairs() {
    let (a, b) = (load("cube"), load("octahedron"));
    let m = recursive_subdivision(&a, &b, &[]).unwrap();
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
    assert!(m.positions_a.len() <= 2 * 8, "{}", m.positions_a.len());
    let a = load("icosphere_l3");
    let m = recursive_subdivision(&a, &a, &[]).unwrap();
    assert_eq!(check_ends(&m, &a, &a), (0, 0));
    assert_eq!(m.positions_a.len(), a.vertex_count());
    assert_eq!(m.positions_a, m.positions_b);
}

#[test]
fn landmarks_are_corners_of_the_first_split_and_shared_vertices() {
    let a = load("icosphere_l3");
    let rot = DQuat::from_rotation_z(1.0);
    let c = load("u_tube_small");
    let b = Mesh::from_triangles(c.positions.iter().map(|p| rot * *p).collect(), &c.triangles())
        .unwrap();
    let pairs = [(0u32, 0u32), (5, 3), (17, 6), (100, 7)];
    let m = recursive_subdivision(&a, &b, &pairs).unwrap();
    check_ends(&m, &a, &b);
    for &(i, j) in &pairs {
        let shared = m
            .positions_a
            .iter()
            .zip(&m.positions_b)
            .filter(|(pa, pb)| **pa == a.positions[i as usize] && **pb == b.positions[j as usize])
            .count();
        assert_eq!(shared, 1, "landmark ({i}, {j}) is one shared vertex");
    }
    let bad = recursive_subdivision(&a, &b, &[(0, 0), (1, 1)]).unwrap_err();
    assert!(matches!(bad, RecursiveError::Landmark { .. }), "{bad}");
    let bad = recursive_subdivision(&a, &b, &[(0, 0), (1, 1), (9999, 2)]).unwrap_err();
    assert!(bad.to_string().contains("out of range"), "{bad}");
}

#[test]
fn recursive_subdivision_refuses_a_torus() {
    let t = Mesh::torus(1.0, 0.4, 12, 8).triangulated();
    let c = load("cube");
    let e = recursive_subdivision(&t, &c, &[]).unwrap_err();
    assert!(matches!(e, RecursiveError::Input { object: "A", .. }), "{e}");
    assert!(e.to_string().contains("genus"), "{e}");
}
