//! Kent merge: exact ends, degenerate configurations, self-consistency.

use geom::{DQuat, DVec3, Mesh};
use shape::{MergedMesh, Provenance, SphereMap, SphereMapOptions, check_closed_genus0, merge};

use crate::data::load;

/// Relative area below which the checker (`check_interp.py --area-tol`) calls a triangle
/// degenerate.
const AREA_TOL: f64 = 1e-14;

fn merged(a: &Mesh, b: &Mesh, central: bool) -> MergedMesh {
    let o = SphereMapOptions::DEFAULT.with_central(central);
    let sa = SphereMap::new(a, o).unwrap();
    let sb = SphereMap::new(b, o).unwrap();
    merge(a, &sa, b, &sb).unwrap()
}

/// The invariants every merge must satisfy: one closed genus-0 topology, every original
/// vertex present bitwise on its own side, the surface of each end a subdivision of the input
/// (same area and volume), no flipped triangle against the input faces.
pub(crate) fn check_ends(m: &MergedMesh, a: &Mesh, b: &Mesh) -> (usize, usize) {
    let ma = m.mesh_a();
    let mb = m.mesh_b();
    check_closed_genus0(&ma).unwrap();
    let mut seen_a = vec![false; a.vertex_count()];
    let mut seen_b = vec![false; b.vertex_count()];
    for (v, p) in m.provenance.iter().enumerate() {
        match *p {
            Provenance::A(i) => {
                assert_eq!(m.positions_a[v], a.positions[i as usize]);
                seen_a[i as usize] = true;
            }
            Provenance::B(i) => {
                assert_eq!(m.positions_b[v], b.positions[i as usize]);
                seen_b[i as usize] = true;
            }
            Provenance::Both(i, j) => {
                assert_eq!(m.positions_a[v], a.positions[i as usize]);
                assert_eq!(m.positions_b[v], b.positions[j as usize]);
                seen_a[i as usize] = true;
                seen_b[j as usize] = true;
            }
            Provenance::Crossing { .. } | Provenance::Inserted => {}
        }
    }
    assert!(seen_a.iter().all(|&s| s), "every A vertex is in the merge");
    assert!(seen_b.iter().all(|&s| s), "every B vertex is in the merge");
    for (x, y) in [(&ma, a), (&mb, b)] {
        assert!((x.area() - y.area()).abs() < 1e-12 * y.area());
        assert!((x.signed_volume() - y.signed_volume()).abs() < 1e-12 * y.signed_volume().abs());
    }
    let degenerate = |mm: &Mesh| {
        let d = mm.aabb().diagonal();
        (0..mm.face_count()).filter(|&f| mm.face_area_vector(f).length() < AREA_TOL * d * d).count()
    };
    (degenerate(&ma), degenerate(&mb))
}

#[test]
fn cube_octahedron_exact_degeneracies_merge_cleanly() {
    // Octahedron vertices project exactly onto the cube's face diagonals.
    let (a, b) = (load("cube"), load("octahedron"));
    let m = merged(&a, &b, true);
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
    assert!(m.positions_a.len() < a.vertex_count() + b.vertex_count() + m.crossings);
}

#[test]
fn same_mesh_twice_merges_to_shared_vertices() {
    for (name, central) in [
        ("tetrahedron", true),
        ("cube", true),
        ("icosphere_l1", true),
        ("icosphere_l3", true),
        ("l_block", true),
        ("u_tube_small", false),
        ("dumbbell_small", false),
    ] {
        let a = load(name);
        let m = merged(&a, &a, central);
        assert_eq!(check_ends(&m, &a, &a), (0, 0), "{name}");
        // Total coincidence: the output is A's connectivity (the symbolic crossings of each
        // arc with its copy are dropped).
        assert_eq!(m.positions_a.len(), a.vertex_count(), "{name}");
        assert_eq!(m.triangles.len(), a.face_count(), "{name}");
        // Every vertex of A coincides with its copy in B: all become shared vertices.
        let both =
            m.provenance.iter().filter(|p| matches!(p, Provenance::Both(i, j) if i == j)).count();
        assert_eq!(both, a.vertex_count(), "{name}");
        // The in-betweens of A × A are A itself.
        let mid = m.lerp(0.5);
        for (p, q) in mid.iter().zip(&m.positions_a) {
            assert!((*p - *q).length() < 1e-15 * a.aabb().diagonal());
        }
    }
}

#[test]
fn merge_of_star_shaped_pair_has_exact_ends_and_no_slivers() {
    let a = load("icosphere_l3");
    let rot = DQuat::from_axis_angle(DVec3::new(0.3, 0.2, 0.9).normalize(), 0.7);
    let b0 = load("l_block");
    let b = Mesh::from_triangles(b0.positions.iter().map(|p| rot * *p).collect(), &b0.triangles())
        .unwrap();
    let m = merged(&a, &b, true);
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
}

#[test]
fn merge_of_non_star_meshes_through_tutte_maps_is_valid() {
    for (x, y) in [("hand_small", "dumbbell_small"), ("u_tube_small", "blender_cylinder_fan_256")] {
        let (a, b) = (load(x), load(y));
        let m = merged(&a, &b, false);
        let (da, db) = check_ends(&m, &a, &b);
        // Slivers may remain where the two Tutte maps distort differently; they are counted,
        // not hidden (see the module docs of `merge`).
        assert!(da + db < m.triangles.len() / 100, "{x} × {y}: {da} + {db} degenerate");
    }
}

#[test]
fn resample_carries_a_onto_b_surface() {
    use shape::resample;
    let a = load("icosphere_l3");
    let b = load("cube");
    let o = SphereMapOptions::DEFAULT;
    let (sa, sb) = (SphereMap::new(&a, o).unwrap(), SphereMap::new(&b, o).unwrap());
    let p = resample(&a, &sa, &b, &sb).unwrap();
    assert_eq!(p.len(), a.vertex_count());
    // Every carried vertex lies on the cube's surface (max-norm = half side about its centre).
    let c = b.aabb().center();
    let h = 0.5 * b.aabb().size().x;
    for q in &p {
        let d = *q - c;
        let linf = d.x.abs().max(d.y.abs()).max(d.z.abs());
        assert!((linf - h).abs() < 1e-12 * h, "{q:?}");
    }
}

#[test]
fn nearly_coincident_vertices_are_snapped_into_shared_vertices() {
    // B is A with every vertex moved by ~1e-10 of the radius: without snapping, each vertex
    // pair would produce a cloud of crossings within 1e-10 and as many slivers.
    let a = load("icosphere_l3");
    let b = Mesh::from_triangles(
        a.positions
            .iter()
            .enumerate()
            .map(|(i, p)| *p * (1.0 + 1e-10 * ((i % 7) as f64 - 3.0)))
            .collect(),
        &a.triangles(),
    )
    .unwrap();
    let m = merged(&a, &b, true);
    let both =
        m.provenance.iter().filter(|p| matches!(p, Provenance::Both(i, j) if i == j)).count();
    assert_eq!(both, a.vertex_count());
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
}

#[test]
fn merge_is_bitwise_identical_for_any_thread_count() {
    let (a, b) = (load("hand_small"), load("u_tube_small"));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| merged(&a, &b, false))
    };
    let (m1, m2) = (run(1), run(2));
    assert_eq!(m1.triangles, m2.triangles);
    assert_eq!(m1.positions_a, m2.positions_a);
    assert_eq!(m1.positions_b, m2.positions_b);
}

/// Landmark pairs fixed on the sphere become single shared vertices of the merge (keeping
/// both original positions), for central and Tutte maps (A's Tutte map against B's central
/// one), and the merge stays exact. The pairs
/// are what a user would pick: for some A vertices, the nearest B vertex after the affine
/// alignment of the bounding boxes.
#[test]
fn landmarks_become_shared_vertices_of_the_merge() {
    use shape::{affine_alignment, align_sphere_map};
    for (x, y, central) in
        [("icosphere_l3", "icosphere_l1", true), ("icosphere_l3", "icosphere_l1", false)]
    {
        let (a, b) = (load(x), load(y));
        let boxes = affine_alignment(&a, &b, &[]).mesh(&b);
        let corners: [u32; 4] = extremes(&a)[..4].try_into().unwrap();
        let pairs: Vec<(u32, u32)> = corners
            .iter()
            .map(|&i| {
                let p = a.positions[i as usize];
                let j = (0..b.vertex_count())
                    .min_by(|&u, &v| {
                        boxes.positions[u].distance(p).total_cmp(&boxes.positions[v].distance(p))
                    })
                    .unwrap();
                (i, j as u32)
            })
            .collect();
        let fit = affine_alignment(&a, &b, &pairs);
        let b_aligned = fit.mesh(&b);
        let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT.with_central(central)).unwrap();
        let sb = SphereMap::new(&b_aligned, SphereMapOptions::DEFAULT).unwrap();
        let sb = align_sphere_map(&sa, &a, &sb, &b_aligned.positions, &pairs)
            .unwrap_or_else(|e| panic!("{x} × {y}: {e}"));
        let m = merge(&a, &sa, &b, &sb).unwrap();
        check_ends(&m, &a, &b);
        for &(i, j) in &pairs {
            let n = m.provenance.iter().filter(|p| **p == Provenance::Both(i, j)).count();
            assert_eq!(n, 1, "{x} × {y}: landmark ({i}, {j}) is one shared vertex");
        }
    }
}

#[test]
fn bad_landmarks_are_refused_with_the_pair() {
    use shape::{LandmarkError, check_landmarks};
    assert_eq!(
        check_landmarks(&[(0, 0), (1, 9)], 4, 8),
        Err(LandmarkError::OutOfRange { pair: 1, object: "B", vertex: 9, vertices: 8 })
    );
    assert_eq!(
        check_landmarks(&[(0, 0), (0, 1)], 4, 8),
        Err(LandmarkError::Repeated { pair: 1, object: "A" })
    );
    let many: Vec<(u32, u32)> = (0..33).map(|k| (k, k)).collect();
    assert!(check_landmarks(&many, 40, 40).unwrap_err().to_string().contains("at most 32"));
}

/// A cylinder with triangle-fan caps (Blender's `primitive_cylinder_add(end_fill_type=TRIFAN)`):
/// axis Y, radius `r`, half-height `h`, `segments` rim vertices at the angles of
/// [`uv_sphere`](crate::data::uv_sphere)'s meridians, so its spokes and side edges lie along
/// the sphere's meridians.
fn fan_cylinder(segments: u32, r: f64, h: f64) -> Mesh {
    let mut p = vec![DVec3::new(0.0, h, 0.0), DVec3::new(0.0, -h, 0.0)];
    for s in 0..segments {
        let ph = std::f64::consts::TAU * s as f64 / segments as f64;
        p.push(DVec3::new(r * ph.cos(), h, -r * ph.sin()));
        p.push(DVec3::new(r * ph.cos(), -h, -r * ph.sin()));
    }
    let top = |s: u32| 2 + 2 * (s % segments);
    let bot = |s: u32| 3 + 2 * (s % segments);
    let mut t = Vec::new();
    for s in 0..segments {
        t.push([0, top(s), top(s + 1)]);
        t.push([1, bot(s + 1), bot(s)]);
        t.push([top(s), bot(s), bot(s + 1)]);
        t.push([top(s), bot(s + 1), top(s + 1)]);
    }
    Mesh::from_triangles(p, &t).unwrap()
}

/// Smallest corner angle (degrees) of the triangles of `p`.
fn min_angle(p: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            let f = |x: DVec3, y: DVec3, z: DVec3| (y - x).angle_between(z - x).to_degrees();
            f(a, b, c).min(f(b, c, a)).min(f(c, a, b))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Valence-64 poles and meridians nearly on top of each other: a UV sphere against a fan
/// cylinder whose spokes and side edges run along the sphere's meridians, the cylinder's sphere
/// map shifted by 1e-9 off the common axis (as a kernel point found by a tolerant LP is). The
/// poles nearly coincide and every meridian nearly overlaps an arc of the other map. Without
/// putting the maps in general position first, that made a cloud of crossings within 1e-9 of
/// the meridians and triangles of zero area at both ends; now the poles become shared vertices,
/// nothing is degenerate and the smallest angle stays above 0.01°.
#[test]
fn nearly_overlapping_meridians_and_poles_merge_without_slivers() {
    use crate::data::uv_sphere;
    let a = uv_sphere(64, 32);
    let b = fan_cylinder(64, 0.5, 1.5);
    let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT).unwrap();
    let mut sb = SphereMap::new(&b, SphereMapOptions::DEFAULT).unwrap();
    let shift = DVec3::new(1e-9, 0.0, 7e-10);
    sb.points.iter_mut().zip(&b.positions).for_each(|(s, p)| *s = *p - shift);
    shape::certify_embedding(&sb.points, &sb.triangles).unwrap();
    let m = merge(&a, &sa, &b, &sb).unwrap();
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
    let poles = m.provenance.iter().filter(|p| matches!(p, Provenance::Both(..))).count();
    assert!(poles >= 2, "both poles are shared vertices ({poles})");
    for p in [&m.positions_a, &m.positions_b] {
        let ang = min_angle(p, &m.triangles);
        assert!(ang > 0.01, "smallest angle {ang}°");
    }
}

/// Spherical area of the triangle of sphere points `a, b, c` (any lengths).
fn spherical_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let [a, b, c] = [a, b, c].map(DVec3::normalize);
    2.0 * a.dot(b.cross(c)).atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
}

/// The pole of a Tutte map (sent to the south pole) has few faces; lifted gnomonically they
/// covered more than half of the sphere, so a merge crowded half of the other object into
/// them. The stereographic lift leaves them a small cap, and the map is still certified.
/// (On the decimated `dumbbell_small` and `hand_small` the stereographic lift flips thin
/// triangles, and the gnomonic one is kept; the full-size dumbbell and hand take it.)
#[test]
fn tutte_pole_faces_cover_a_small_cap() {
    for name in ["u_tube_small", "icosphere_l3", "l_block", "blender_cylinder_fan_256", "cube"] {
        let m = load(name);
        let s = SphereMap::new(&m, SphereMapOptions::DEFAULT.with_central(false)).unwrap();
        shape::certify_embedding(&s.points, &s.triangles).unwrap();
        let pole = s.points.iter().position(|p| *p == DVec3::NEG_Z).unwrap();
        let cap: f64 = s
            .triangles
            .iter()
            .filter(|t| t.contains(&(pole as u32)))
            .map(|t| {
                spherical_area(
                    s.points[t[0] as usize],
                    s.points[t[1] as usize],
                    s.points[t[2] as usize],
                )
            })
            .sum();
        let share = cap / (4.0 * std::f64::consts::PI);
        assert!(share < 0.25, "{name}: the pole's faces cover {share} of the sphere");
    }
}

/// Sliver-free ends through two Tutte maps of non-star meshes (a dumbbell with a thin neck of
/// long triangles, against an icosphere): with the pole's faces crowding the other object and
/// cells fanned from one corner, the dumbbell end had triangles of 0.009°; now every triangle
/// keeps more than 0.03° at both ends and fewer than 1 % are below 1°.
#[test]
fn tutte_merges_have_no_needles_at_the_ends() {
    let (a, b) = (load("dumbbell_small"), load("icosphere_l3"));
    let m = merged(&a, &b, false);
    assert_eq!(check_ends(&m, &a, &b), (0, 0));
    for p in [&m.positions_a, &m.positions_b] {
        let ang = min_angle(p, &m.triangles);
        assert!(ang > 0.03, "smallest angle {ang}°");
        let below =
            m.triangles.iter().filter(|t| min_angle(p, std::slice::from_ref(*t)) < 1.0).count();
        assert!(below * 100 < m.triangles.len(), "{below} triangles below 1°");
    }
}

/// Landmarks on a strongly squeezed sphere map: B's map is a certified map pressed by 10⁻⁶
/// along one axis (a linear map keeps every orientation sign), so B's landmarks sit within
/// 10⁻⁶ of a great circle, like the bulbs of a dumbbell in its Tutte map. The six extreme
/// vertices of A are paired with B's nearest vertices. The piecewise-linear warp through the
/// landmarks' spherical triangulation places them all at once; the map stays certified, and
/// each pair is one shared vertex of an exact merge. (The full-size dumbbell of
/// `make_meshes.py` against `icosphere_l3` with its six extremes works the same way.)
#[test]
fn landmarks_are_placed_on_squeezed_maps() {
    use shape::{align_sphere_map, certify_embedding};
    let (a, b) = (load("icosphere_l3"), load("icosphere_l1"));
    let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT).unwrap();
    let mut sb = SphereMap::new(&b, SphereMapOptions::DEFAULT).unwrap();
    let q = DQuat::from_axis_angle(DVec3::new(0.2, 0.9, -0.3).normalize(), 0.4);
    for p in &mut sb.points {
        let r = q * *p;
        *p = DVec3::new(r.x, r.y * 1e-6, r.z);
    }
    certify_embedding(&sb.points, &sb.triangles).unwrap();
    let corners = extremes(&a);
    let pairs: Vec<(u32, u32)> = corners
        .iter()
        .map(|&i| {
            let p = a.positions[i as usize];
            let j = (0..b.vertex_count())
                .min_by(|&u, &v| b.positions[u].distance(p).total_cmp(&b.positions[v].distance(p)))
                .unwrap();
            (i, j as u32)
        })
        .collect();
    let sb = align_sphere_map(&sa, &a, &sb, &b.positions, &pairs).unwrap();
    certify_embedding(&sb.points, &sb.triangles).unwrap();
    for &(i, j) in &pairs {
        assert_eq!(sb.points[j as usize], sa.points[i as usize], "landmark ({i}, {j})");
    }
    let m = merge(&a, &sa, &b, &sb).unwrap();
    check_ends(&m, &a, &b);
    for &(i, j) in &pairs {
        let n = m.provenance.iter().filter(|p| **p == Provenance::Both(i, j)).count();
        assert_eq!(n, 1, "landmark ({i}, {j}) is one shared vertex");
    }
}

/// A dumbbell along the x axis (Chen's and Kent's hard case for sphere maps): bulbs of radius
/// 1 and 0.9 centred at x = ∓2.2, joined by a neck of radius 0.12, as a surface of revolution
/// with `segments` meridians and `rings` rings (denser towards the tips). Not star-shaped, so
/// its sphere map is a Tutte map, which squeezes each bulb into a small region of the sphere.
fn dumbbell(segments: u32, rings: u32) -> Mesh {
    let radius = |x: f64| {
        let (c, r) = if x < 0.0 { (-2.2, 1.0f64) } else { (2.2, 0.9) };
        (r * r - (x - c).powi(2)).max(0.0).sqrt().max(0.12)
    };
    // Tips at x = −3.2 and 3.1; rings denser towards them.
    let xs = |t: f64| if t < 0.0 { 3.2 * t } else { 3.1 * t };
    let mut p = vec![DVec3::new(-3.2, 0.0, 0.0)];
    for r in 1..rings {
        let x = xs(-(std::f64::consts::PI * r as f64 / rings as f64).cos());
        for s in 0..segments {
            let ph = std::f64::consts::TAU * s as f64 / segments as f64;
            p.push(DVec3::new(x, radius(x) * ph.cos(), radius(x) * ph.sin()));
        }
    }
    p.push(DVec3::new(3.1, 0.0, 0.0));
    let tip = p.len() as u32 - 1;
    let idx = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
    let mut t = Vec::new();
    for s in 0..segments {
        t.push([0, idx(1, s + 1), idx(1, s)]);
        for r in 1..rings - 1 {
            t.push([idx(r, s), idx(r, s + 1), idx(r + 1, s + 1)]);
            t.push([idx(r, s), idx(r + 1, s + 1), idx(r + 1, s)]);
        }
        t.push([idx(rings - 1, s), idx(rings - 1, s + 1), tip]);
    }
    let m = Mesh::from_triangles(p, &t).unwrap();
    assert!(m.signed_volume() > 0.0);
    m
}

/// A star-shaped blob: an icosphere with a smooth radial bump pattern (like `star_blob` of
/// `make_meshes.py`).
fn blob() -> Mesh {
    let s = Mesh::icosphere(1.0, 3);
    let p = s
        .positions
        .iter()
        .map(|q| {
            *q * (1.0 + 0.25 * (3.0 * q.x).sin() * (2.0 * q.y).cos() + 0.15 * (4.0 * q.z).cos())
        })
        .collect();
    Mesh::from_triangles(p, &s.triangles()).unwrap()
}

/// The vertices of `m` with the largest x, −x, y, −y, z and −z (the first of equals).
fn extremes(m: &Mesh) -> [u32; 6] {
    let extreme = |f: &dyn Fn(DVec3) -> f64| {
        (0..m.vertex_count() as u32)
            .max_by(|&u, &v| f(m.positions[u as usize]).total_cmp(&f(m.positions[v as usize])))
            .unwrap()
    };
    [
        extreme(&|p| p.x),
        extreme(&|p| -p.x),
        extreme(&|p| p.y),
        extreme(&|p| -p.y),
        extreme(&|p| p.z),
        extreme(&|p| -p.z),
    ]
}

/// Pairs each of A's vertices `ia` with B's vertex nearest to it after the affine alignment of
/// the bounding boxes (what a user picking corresponding points would do), each B vertex at
/// most once.
fn nearest_pairs(a: &Mesh, b: &Mesh, ia: &[u32]) -> Vec<(u32, u32)> {
    use shape::affine_alignment;
    let boxes = affine_alignment(a, b, &[]).mesh(b);
    let mut used = vec![false; b.vertex_count()];
    ia.iter()
        .map(|&i| {
            let p = a.positions[i as usize];
            let j = (0..b.vertex_count())
                .filter(|&j| !used[j])
                .min_by(|&u, &v| {
                    boxes.positions[u].distance(p).total_cmp(&boxes.positions[v].distance(p))
                })
                .unwrap();
            used[j] = true;
            (i, j as u32)
        })
        .collect()
}

/// Aligns B, places the landmarks and merges; every pair is one shared vertex of an exact
/// merge.
fn merge_with_landmarks(a: &Mesh, b: &Mesh, pairs: &[(u32, u32)], what: &str) {
    use shape::{affine_alignment, align_sphere_map, certify_embedding};
    let b_aligned = affine_alignment(a, b, pairs).mesh(b);
    let sa = SphereMap::new(a, SphereMapOptions::DEFAULT).unwrap();
    let sb = SphereMap::new(&b_aligned, SphereMapOptions::DEFAULT).unwrap();
    let sb = align_sphere_map(&sa, a, &sb, &b_aligned.positions, pairs)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    certify_embedding(&sb.points, &sb.triangles).unwrap();
    let m = merge(a, &sa, b, &sb).unwrap();
    assert_eq!(check_ends(&m, a, b), (0, 0), "{what}");
    for &(i, j) in pairs {
        let n = m.provenance.iter().filter(|p| **p == Provenance::Both(i, j)).count();
        assert_eq!(n, 1, "{what}: landmark ({i}, {j}) is one shared vertex");
    }
}

/// The six extreme vertices of an icosphere paired with the nearest vertices of a dumbbell
/// (B, a Tutte map): the dumbbell's map squeezes one bulb with five of the landmarks into a
/// small cap, so no triangulation of the landmarks is positive at both ends and the pairs
/// were refused. The Möbius fit spreads the cap out first; then one piecewise-linear warp
/// places them.
#[test]
fn extreme_landmarks_on_a_dumbbell_are_placed() {
    let (a, b) = (load("icosphere_l3"), dumbbell(24, 48));
    let corners = extremes(&a);
    merge_with_landmarks(&a, &b, &nearest_pairs(&a, &b, &corners), "icosphere × dumbbell");
}

/// Random sets of up to 32 landmark pairs (A's vertices drawn by a fixed generator, each with
/// B's nearest vertex) on star-shaped pairs.
#[test]
fn random_landmark_sets_become_shared_vertices() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut draw = |n: usize, k: usize| {
        let mut out: Vec<u32> = Vec::new();
        while out.len() < k {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let v = (state % n as u64) as u32;
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
    };
    let (sphere, cube, star) = (load("icosphere_l3"), load("cube"), blob());
    for k in [8, 16, 32] {
        let ia = draw(sphere.vertex_count(), k);
        merge_with_landmarks(&sphere, &star, &nearest_pairs(&sphere, &star, &ia), "sphere × blob");
    }
    let all: Vec<u32> = (0..8).collect();
    merge_with_landmarks(&cube, &star, &nearest_pairs(&cube, &star, &all), "cube × blob");
}

/// A mirror image cannot be matched by any orientation-preserving map of the sphere: B is A
/// reflected in the plane x = 0 (faces reversed to keep them outward), and each landmark pairs
/// a vertex with its own reflection. The pairs are refused, naming a pair.
#[test]
fn mirrored_landmarks_are_refused_with_a_pair() {
    use shape::{LandmarkError, align_sphere_map};
    let a = load("icosphere_l3");
    let flip = |p: &DVec3| DVec3::new(-p.x, p.y, p.z);
    let tris: Vec<[u32; 3]> = a.triangles().iter().map(|t| [t[0], t[2], t[1]]).collect();
    let b = Mesh::from_triangles(a.positions.iter().map(flip).collect(), &tris).unwrap();
    // Landmarks away from the mirror plane, on both sides of it.
    let pairs: Vec<(u32, u32)> = (0..a.vertex_count() as u32)
        .filter(|&i| a.positions[i as usize].x.abs() > 0.3)
        .step_by(40)
        .map(|i| (i, i))
        .collect();
    assert!(pairs.len() >= 6);
    let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT).unwrap();
    let sb = SphereMap::new(&b, SphereMapOptions::DEFAULT).unwrap();
    let e = align_sphere_map(&sa, &a, &sb, &b.positions, &pairs).unwrap_err();
    assert!(matches!(e, LandmarkError::Inconsistent { .. }), "{e}");
    assert!(e.to_string().starts_with("landmark pair "), "{e}");
}
