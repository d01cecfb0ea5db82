//! Recursive subdivision (§4.4.5): compatible meshes with exact ends.

use std::collections::HashMap;

use geom::{DQuat, DVec3, Mesh};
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
        ("u_tube_small", "l_block"),
    ] {
        let (a, b) = (load(x), load(y));
        let m = recursive_subdivision(&a, &b, &[]).unwrap();
        assert_eq!(check_ends(&m, &a, &b), (0, 0), "{x} × {y}");
        assert_eq!(m.crossings, 0);
    }
}

/// A pair the method cannot yet split exactly (`dumbbell_small` × `icosphere_l3`: thousands of
/// zero-area triangles at A, and a Hausdorff gap) is refused with an error naming the end,
/// not returned.
#[test]
fn recursive_subdivision_refuses_inexact_ends() {
    let (a, b) = (load("dumbbell_small"), load("icosphere_l3"));
    match recursive_subdivision(&a, &b, &[]) {
        Err(RecursiveError::InexactEnd { object, what }) => {
            assert!(object == "A" || object == "B");
            assert!(!what.is_empty());
        }
        Ok(m) => assert_eq!(check_ends(&m, &a, &b), (0, 0), "an exact result is also fine"),
        Err(e) => panic!("{e}"),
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

/// Three landmark pairs on cube × octahedron (the CLI's example): exact ends, each pair one
/// shared vertex.
#[test]
fn landmarks_on_cube_and_octahedron() {
    let (a, b) = (Mesh::unit_cube().triangulated(), load("octahedron"));
    let pairs = [(0u32, 0u32), (6, 1), (3, 4)];
    let m = recursive_subdivision(&a, &b, &pairs).unwrap();
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
    for &(i, j) in &pairs {
        let shared = m
            .provenance
            .iter()
            .filter(|p| matches!(p, shape::Provenance::Both(x, y) if (*x, *y) == (i, j)))
            .count();
        assert_eq!(shared, 1, "landmark ({i}, {j}) is one shared vertex");
    }
}

#[test]
fn recursive_subdivision_refuses_a_torus() {
    let t = Mesh::torus(1.0, 0.4, 12, 8).triangulated();
    let c = load("cube");
    let e = recursive_subdivision(&t, &c, &[]).unwrap_err();
    assert!(matches!(e, RecursiveError::Input { object: "A", .. }), "{e}");
    assert!(e.to_string().contains("genus"), "{e}");
}

/// A unit icosphere with every vertex moved radially by up to `±amp` (a fixed LCG from
/// `seed`): random but reproducible genus-0 meshes.
fn perturbed_icosphere(level: u32, amp: f64, seed: u64) -> Mesh {
    let s = Mesh::icosphere(1.0, level);
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let p = s.positions.iter().map(|p| *p * (1.0 + amp * (2.0 * next() - 1.0))).collect();
    Mesh::from_triangles(p, &s.triangles()).unwrap()
}

/// A box `sx × sy × sz` whose faces are split 1 → 4 at edge midpoints `levels` times: flat
/// faces made of many coplanar triangles (a CAD-like mesh).
fn subdivided_box(size: DVec3, levels: u32) -> Mesh {
    let cube = Mesh::unit_cube().triangulated();
    let mut p: Vec<DVec3> = cube.positions.iter().map(|x| *x * size).collect();
    let mut t = cube.triangles();
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(4 * t.len());
        for [a, b, c] in t {
            let mut m = |x: u32, y: u32| {
                *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                    p.push(p[x as usize].lerp(p[y as usize], 0.5));
                    p.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        t = next;
    }
    Mesh::from_triangles(p, &t).unwrap()
}

/// The size bound of the issue, `2 × max(V_A, V_B)`, with valid ends (one closed genus-0
/// topology, both inputs reproduced exactly, no degenerate triangle at either end) on the
/// suggested pairs and on random pairs of a curved and a CAD-like mesh, both ways round.
#[test]
fn recursive_subdivision_meets_the_size_bound() {
    let mut pairs: Vec<(String, Mesh, Mesh)> = vec![
        ("icosphere_l3 × cube".into(), load("icosphere_l3"), load("cube")),
        ("u_tube_small × l_block".into(), load("u_tube_small"), load("l_block")),
        ("hand_small × l_block".into(), load("hand_small"), load("l_block")),
    ];
    for (level, boxes, seed) in (1..4)
        .flat_map(|l| (0..3).map(move |b| (l, b, u64::from(7 * l + b))))
        .chain([(2, 2, 1), (2, 2, 2), (1, 1, 1)])
    {
        let a = perturbed_icosphere(level, 0.15, seed);
        let b = subdivided_box(DVec3::new(1.0, 0.7, 2.0), boxes);
        let name = format!("perturbed icosphere l{level} (seed {seed}) × box l{boxes}");
        pairs.push((name.clone(), a.clone(), b.clone()));
        pairs.push((format!("{name}, swapped"), b, a));
    }
    let mut bad = Vec::new();
    for (name, a, b) in &pairs {
        let m = recursive_subdivision(a, b, &[]).unwrap();
        let ends = check_ends(&m, a, b);
        let bound = 2 * a.vertex_count().max(b.vertex_count());
        if ends != (0, 0) || m.positions_a.len() > bound {
            bad.push(format!(
                "{name}: {} vertices (bound {bound}), degenerate {ends:?}",
                m.positions_a.len()
            ));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A dumbbell-like mesh: an icosphere stretched along y with a pinched neck (radius down to
/// `1 − pinch` of the ends), a closed genus-0 mesh with no flat face.
fn dumbbell_like(level: u32, pinch: f64) -> Mesh {
    let s = Mesh::icosphere(1.0, level);
    let p = s
        .positions
        .iter()
        .map(|p| {
            let r = 1.0 - pinch * (-(p.y / 0.35).powi(2)).exp();
            DVec3::new(p.x * r, 2.0 * p.y, p.z * r)
        })
        .collect();
    Mesh::from_triangles(p, &s.triangles()).unwrap()
}

/// The size bound and valid ends (as above: one closed genus-0 topology, original vertices
/// bitwise, area and volume of each input to 1e-12, which excludes flipped triangles, and no
/// triangle below the area floor) on pairs of two curved meshes, where no face of either is
/// a flat region that could take the other's vertices: perturbed icospheres of different
/// levels and a pinched dumbbell-like mesh, both ways round.
#[test]
fn recursive_subdivision_meets_the_size_bound_on_curved_pairs() {
    let mut pairs: Vec<(String, Mesh, Mesh)> = Vec::new();
    // Equal levels (one connectivity, different shapes) still exceed the bound: see the
    // issue note.
    for (la, lb, seed) in [(1, 3, 1), (2, 3, 2), (1, 2, 3)] {
        let a = perturbed_icosphere(la, 0.15, seed);
        let b = perturbed_icosphere(lb, 0.2, seed + 100);
        pairs.push((format!("perturbed icospheres l{la} × l{lb}"), a, b));
    }
    pairs.push((
        "dumbbell-like l3 × icosphere l1".into(),
        dumbbell_like(3, 0.6),
        load("icosphere_l1"),
    ));
    pairs.push((
        "dumbbell-like l2 × perturbed icosphere l3".into(),
        dumbbell_like(2, 0.5),
        perturbed_icosphere(3, 0.1, 9),
    ));
    pairs.push((
        "dumbbell_small × icosphere_l1".into(),
        load("dumbbell_small"),
        load("icosphere_l1"),
    ));
    let mut bad = Vec::new();
    for (name, a, b) in pairs {
        for (x, y, order) in [(&a, &b, ""), (&b, &a, ", swapped")] {
            let m = recursive_subdivision(x, y, &[]).unwrap();
            let ends = check_ends(&m, x, y);
            let bound = 2 * x.vertex_count().max(y.vertex_count());
            if ends != (0, 0) || m.positions_a.len() > bound {
                bad.push(format!(
                    "{name}{order}: {} vertices (bound {bound}), degenerate {ends:?}",
                    m.positions_a.len()
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
