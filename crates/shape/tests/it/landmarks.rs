//! Landmark pairs on Tutte-mapped meshes, with sets that are consistent by construction: B is
//! A re-triangulated (random edge flips), renumbered and smoothly deformed, so the true
//! correspondence of the vertices is known and every set of pairs `(i, B's copy of i)` is
//! realised by an orientation-preserving homeomorphism. Such sets must be placed, and every
//! pair must be one shared vertex of a certified merge.

use geom::{DQuat, DVec3, Mesh};
use shape::{
    LandmarkError, Provenance, SphereMap, SphereMapOptions, affine_alignment, align_sphere_map,
    align_with_landmarks, certify_embedding, merge,
};

use crate::data::load;
use crate::merging::check_ends;

/// A small deterministic generator (xorshift64*).
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A smooth orientation-preserving deformation about centre `c` with size `s`: a twist about
/// the x axis growing along x, a parabolic bend of y along x, and an anisotropic scale.
fn deform(p: DVec3, c: DVec3, s: f64) -> DVec3 {
    let q = (p - c) / s;
    let r = DQuat::from_rotation_x(0.7 * q.x) * q;
    let bent = DVec3::new(r.x, r.y + 0.35 * r.x * r.x, r.z);
    c + DVec3::new(1.3, 0.8, 1.1) * bent * s
}

/// `a` re-triangulated by about `flips` random edge flips (each kept only if both new
/// triangles stay within 45° of the normals of the old ones and are not slivers), its
/// vertices renumbered by a random permutation and moved by [`deform`]. Returns B and
/// `to_b[i]`, the B vertex of A's vertex `i`.
pub(crate) fn remeshed(a: &Mesh, rng: &mut Rng, flips: usize) -> (Mesh, Vec<u32>) {
    use std::collections::HashMap;
    let p = &a.positions;
    let mut tris = a.triangles();
    let mut face_of: HashMap<(u32, u32), usize> = HashMap::new();
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            face_of.insert((t[k], t[(k + 1) % 3]), f);
        }
    }
    let normal = |t: [u32; 3]| {
        let [x, y, z] = t.map(|i| p[i as usize]);
        (y - x).cross(z - x)
    };
    let quality = |t: [u32; 3]| {
        let [x, y, z] = t.map(|i| p[i as usize]);
        let s = (y - x).length_squared() + (z - y).length_squared() + (x - z).length_squared();
        (y - x).cross(z - x).length() / s
    };
    let mut valence = vec![0usize; p.len()];
    for t in &tris {
        for &v in t {
            valence[v as usize] += 1;
        }
    }
    for _ in 0..flips {
        let f = rng.below(tris.len());
        let k = rng.below(3);
        let t = tris[f];
        let (u, v, w) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let Some(&g) = face_of.get(&(v, u)) else { continue };
        let tg = tris[g];
        let m = (0..3).find(|&m| tg[m] == v).unwrap();
        let x = tg[(m + 2) % 3];
        if w == x
            || face_of.contains_key(&(w, x))
            || valence[u as usize] <= 4
            || valence[v as usize] <= 4
        {
            continue;
        }
        let (n1, n2) = ([w, u, x], [x, v, w]);
        let (o1, o2) = (normal(t).normalize(), normal(tg).normalize());
        let ok = [n1, n2].iter().all(|&n| {
            let nn = normal(n).normalize();
            nn.dot(o1) > 0.7 && nn.dot(o2) > 0.7 && quality(n) > 0.05
        });
        if !ok {
            continue;
        }
        for (e, tri) in [(t, f), (tg, g)] {
            for k in 0..3 {
                face_of.remove(&(e[k], e[(k + 1) % 3]));
            }
            let _ = tri;
        }
        tris[f] = n1;
        tris[g] = n2;
        for (n, h) in [(n1, f), (n2, g)] {
            for k in 0..3 {
                face_of.insert((n[k], n[(k + 1) % 3]), h);
            }
        }
        valence[u as usize] -= 1;
        valence[v as usize] -= 1;
        valence[w as usize] += 1;
        valence[x as usize] += 1;
    }
    // Random renumbering (Fisher–Yates).
    let n = p.len();
    let mut to_b: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        to_b.swap(i, rng.below(i + 1));
    }
    let (c, s) = (a.aabb().center(), 0.5 * a.aabb().diagonal());
    let mut pos = vec![DVec3::ZERO; n];
    for i in 0..n {
        pos[to_b[i] as usize] = deform(p[i], c, s);
    }
    let tris: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| to_b[v as usize])).collect();
    (Mesh::from_triangles(pos, &tris).unwrap(), to_b)
}

/// `k` distinct random vertices of A, each paired with its B copy.
pub(crate) fn consistent_pairs(to_b: &[u32], rng: &mut Rng, k: usize) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = Vec::new();
    while out.len() < k {
        let i = rng.below(to_b.len()) as u32;
        if !out.iter().any(|p| p.0 == i) {
            out.push((i, to_b[i as usize]));
        }
    }
    out
}

/// Places the landmarks (with the landmark patches when `patches`), merges and checks the
/// result: both maps certified, an exact merge, every pair one shared vertex. Returns whether
/// B was subdivided and the merged vertex count.
pub(crate) fn place_and_merge(
    a: &Mesh,
    b: &Mesh,
    pairs: &[(u32, u32)],
    patches: bool,
) -> Result<(bool, usize), LandmarkError> {
    let b_aligned = affine_alignment(a, b, pairs).mesh(b);
    let sa = SphereMap::new(a, SphereMapOptions::DEFAULT).unwrap();
    let sb = SphereMap::new(&b_aligned, SphereMapOptions::DEFAULT).unwrap();
    let (mesh_b, map_b, subdivided) = if patches {
        let r = align_with_landmarks(&sa, a, b, &sb, &b_aligned.positions, pairs)?;
        (r.mesh, r.map, r.subdivided)
    } else {
        (b.clone(), align_sphere_map(&sa, a, &sb, &b_aligned.positions, pairs)?, false)
    };
    certify_embedding(&map_b.points, &map_b.triangles).unwrap();
    assert_eq!(mesh_b.triangles(), map_b.triangles);
    // The subdivided B is B: its first vertices bitwise, the same area and volume.
    assert_eq!(mesh_b.positions[..b.vertex_count()], b.positions[..]);
    assert!((mesh_b.area() - b.area()).abs() < 1e-12 * b.area());
    assert!((mesh_b.signed_volume() - b.signed_volume()).abs() < 1e-12 * b.signed_volume().abs());
    for &(i, j) in pairs {
        assert_eq!(map_b.points[j as usize], sa.points[i as usize], "landmark ({i}, {j})");
    }
    let m = merge(a, &sa, &mesh_b, &map_b).unwrap();
    check_ends(&m, a, &mesh_b);
    for &(i, j) in pairs {
        let n = m.provenance.iter().filter(|p| **p == Provenance::Both(i, j)).count();
        assert_eq!(n, 1, "landmark ({i}, {j}) is one shared vertex");
    }
    Ok((subdivided, m.positions_a.len()))
}

/// Success rates of consistent random sets, without and with landmark patches, on the
/// committed and (when present) the full-size meshes of `make_meshes.py`
/// (`SHAPE_MESHES`, default /tmp/shape-meshes/full). Run with
/// `cargo test --release -p inbetween-shape --test it -- --ignored --nocapture survey`.
#[test]
#[ignore = "a survey (minutes in release); prints a table"]
fn survey_consistent_landmark_sets() {
    let dir = std::env::var("SHAPE_MESHES").unwrap_or("/tmp/shape-meshes/full".into());
    let full = |name: &str| {
        let m = inbetween_io::read_mesh(std::path::Path::new(&format!("{dir}/{name}.obj"))).ok()?;
        Mesh::from_triangles(m.positions.clone(), &m.triangles()).ok()
    };
    let mut meshes: Vec<(String, Mesh)> =
        ["dumbbell_small", "hand_small", "u_tube_small", "icosphere_l3"]
            .iter()
            .filter(|n| std::env::var("SURVEY_SMALL").map_or(true, |s| s.contains(*n)))
            .map(|n| (n.to_string(), load(n)))
            .collect();
    let large = std::env::var("SURVEY_LARGE").unwrap_or("dumbbell,hand".into());
    for n in large.split(',').filter(|n| !n.is_empty()) {
        if let Some(m) = full(n) {
            meshes.push((n.to_string(), m));
        }
    }
    let seeds = 5;
    for (name, a) in &meshes {
        for k in [6, 12, 32] {
            let mut row = [0usize; 2];
            let mut errors = Vec::new();
            let mut subdivided = 0;
            for seed in 0..seeds {
                let mut rng = Rng::new(1000 * k as u64 + seed);
                let (b, to_b) = remeshed(a, &mut rng, a.face_count() / 4);
                let pairs = consistent_pairs(&to_b, &mut rng, k);
                for (col, patches) in [false, true].into_iter().enumerate() {
                    let t = std::time::Instant::now();
                    match place_and_merge(a, &b, &pairs, patches) {
                        Ok((s, _)) => {
                            row[col] += 1;
                            subdivided += usize::from(s);
                        }
                        Err(e) => errors.push(format!("{}:{:?}", col, e)),
                    }
                    let _ = t;
                }
            }
            println!(
                "{name} × remeshed, k = {k}: {}/{seeds} → {}/{seeds} (subdivided {subdivided}); {errors:?}",
                row[0], row[1]
            );
        }
    }
}

/// Consistent random sets on Tutte-mapped meshes (the decimated dumbbell and hand, each
/// against itself re-triangulated, renumbered and deformed): B's map squeezes the bulbs and
/// fingers so much that no warp of it places the landmarks (the warp and the flow alone
/// placed none of these five sets); cut into landmark patches, every set is placed, the merge
/// is exact and every pair is one shared vertex.
#[test]
fn consistent_sets_on_tutte_maps_are_placed() {
    for (name, k, seed) in [
        ("dumbbell_small", 12, 2),
        ("dumbbell_small", 32, 1),
        ("hand_small", 6, 0),
        ("hand_small", 12, 3),
        ("hand_small", 32, 1),
    ] {
        let a = load(name);
        let mut rng = Rng::new(1000 * k as u64 + seed);
        let (b, to_b) = remeshed(&a, &mut rng, a.face_count() / 4);
        let pairs = consistent_pairs(&to_b, &mut rng, k);
        place_and_merge(&a, &b, &pairs, true)
            .unwrap_or_else(|e| panic!("{name}, {k} pairs, seed {seed}: {e}"));
    }
}

/// A mirror image is refused even where both sphere maps are Tutte maps: B is the decimated
/// dumbbell reflected in the plane z = 0 (faces reversed to stay outward) and renumbered, each
/// landmark a vertex with its own reflection. The landmark triangles turn the other way on
/// B's surface, so the pairs are refused as inconsistent, naming a pair.
#[test]
fn mirrored_sets_on_tutte_maps_are_refused() {
    let a = load("dumbbell_small");
    let mut rng = Rng::new(7);
    let (b0, to_b) = remeshed(&a, &mut rng, 0);
    let flip = |p: &DVec3| DVec3::new(p.x, p.y, -p.z);
    let tris: Vec<[u32; 3]> = b0.triangles().iter().map(|t| [t[0], t[2], t[1]]).collect();
    let b = Mesh::from_triangles(b0.positions.iter().map(flip).collect(), &tris).unwrap();
    for k in [6, 12] {
        let pairs = consistent_pairs(&to_b, &mut rng, k);
        let e = place_and_merge(&a, &b, &pairs, true).unwrap_err();
        assert!(matches!(e, LandmarkError::Inconsistent { .. }), "{k}: {e}");
        assert!(e.to_string().starts_with("landmark pair "), "{e}");
    }
}

/// Writes inputs for the end-to-end check of the CLI: for each mesh `NAME` of `DUMP_MESHES`
/// (comma-separated, from `SHAPE_MESHES`) and each `k` of 6, 12, 32, B = NAME re-triangulated,
/// renumbered and deformed (`NAME_k_b.obj`) and `k` consistent pairs (`NAME_k.json`, the
/// `--landmarks` format `[[a, b], ...]`) in `DUMP_DIR`. Run with
/// `DUMP_MESHES=hand,dumbbell DUMP_DIR=/tmp/lm cargo test --release -p inbetween-shape --test it -- --ignored dump`.
#[test]
#[ignore = "writes files for the CLI check"]
fn dump_consistent_inputs() {
    let dir = std::env::var("SHAPE_MESHES").unwrap_or("/tmp/shape-meshes/full".into());
    let out = std::env::var("DUMP_DIR").unwrap_or("/tmp/landmark-inputs".into());
    std::fs::create_dir_all(&out).unwrap();
    let names = std::env::var("DUMP_MESHES").unwrap_or("dumbbell,hand".into());
    for name in names.split(',').filter(|n| !n.is_empty()) {
        let m =
            inbetween_io::read_mesh(std::path::Path::new(&format!("{dir}/{name}.obj"))).unwrap();
        let a = Mesh::from_triangles(m.positions.clone(), &m.triangles()).unwrap();
        for k in [6, 12, 32] {
            let mut rng = Rng::new(1000 * k as u64);
            let (b, to_b) = remeshed(&a, &mut rng, a.face_count() / 4);
            let pairs = consistent_pairs(&to_b, &mut rng, k);
            inbetween_io::obj::write(std::path::Path::new(&format!("{out}/{name}_{k}_b.obj")), &b)
                .unwrap();
            let json: Vec<String> = pairs.iter().map(|(i, j)| format!("[{i}, {j}]")).collect();
            std::fs::write(format!("{out}/{name}_{k}.json"), format!("[{}]\n", json.join(", ")))
                .unwrap();
        }
    }
}

/// Times the landmark placement of `TIME_A`, `TIME_B` (OBJ files) with the pairs of
/// `TIME_PAIRS` (the `--landmarks` JSON), in release:
/// `cargo test --release -p inbetween-shape --test it -- --ignored --nocapture time_placement`.
#[test]
#[ignore = "a timing probe for given files"]
fn time_placement() {
    let read = |v: &str| {
        let p = std::env::var(v).unwrap();
        let m = inbetween_io::read_mesh(std::path::Path::new(&p)).unwrap();
        Mesh::from_triangles(m.positions.clone(), &m.triangles()).unwrap()
    };
    let (a, b) = (read("TIME_A"), read("TIME_B"));
    let text = std::fs::read_to_string(std::env::var("TIME_PAIRS").unwrap()).unwrap();
    let pairs: Vec<(u32, u32)> = text
        .trim()
        .trim_start_matches("[[")
        .trim_end_matches("]]")
        .split("],")
        .map(|p| {
            let v: Vec<u32> = p
                .trim()
                .trim_start_matches('[')
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            (v[0], v[1])
        })
        .collect();
    let t = std::time::Instant::now();
    let b_aligned = affine_alignment(&a, &b, &pairs).mesh(&b);
    let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT).unwrap();
    let sb = SphereMap::new(&b_aligned, SphereMapOptions::DEFAULT).unwrap();
    let maps = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let warp = align_sphere_map(&sa, &a, &sb, &b_aligned.positions, &pairs);
    let warp_time = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let r = align_with_landmarks(&sa, &a, &b, &sb, &b_aligned.positions, &pairs).unwrap();
    println!(
        "maps {maps:.2} s; warp/flow only: {} in {warp_time:.2} s; with patches: {:.2} s, {} vertices ({} added)",
        if warp.is_ok() { "placed" } else { "failed" },
        t.elapsed().as_secs_f64(),
        r.mesh.vertex_count(),
        r.mesh.vertex_count() - b.vertex_count()
    );
}
