//! Blender 4.2's "connected" proportional-editing distance, reproduced with Blender's element
//! order and `f32` arithmetic ([`connected_distances`]).
//!
//! The propagation (`transform_convert_mesh_connectivity_distance`) reaches different fixed
//! points depending on the order in which it visits edges, so the result depends on three
//! orders that Blender derives from the face list, each verified against `bpy` 4.2 on random
//! grids, UV spheres and cylinders, with random vertex numberings:
//!
//! 1. **The edge table** (`mesh_calc_edges`, run by `Mesh.update()` when a mesh has faces and no
//!    edges). Each face's edges are visited from the corner pair `(last, first)` on; an edge is
//!    numbered at its first appearance. From 1000 faces on, the edges are first split into
//!    `m = 2^⌊log₂ min(8, threads)⌋` tables by `v_low mod m` (the lower end's index), and the
//!    tables are concatenated in that order, each in first-appearance order; below 1000 faces
//!    `m = 1`. `threads` is Blender's `BLI_system_thread_count()`, the machine's online CPU count
//!    (verified with a faked CPU count of 2, 4, 6, 8 and 16).
//! 2. **A vertex's edges** (its `BMesh` disk cycle): edges are created in table order and each is
//!    appended at the end of both ends' cycles, so ascending edge index.
//! 3. **An edge's faces** (its `BMesh` radial cycle): loops are appended in face order and the edge
//!    points at the newest one, so for faces `f₁ < … < f_k` the cycle is `f_k, f₁, …, f_{k−1}`
//!    (for a manifold edge: the later face first).
//!
//! Corners whose vertex equals the next corner's get no edge here (Blender gives them edge 0,
//! an artefact of invalid input that is not reproduced).

use geom::Mesh;

/// The thread count Blender 4.2 uses on this machine, `BLI_system_thread_count()`: the number of
/// online CPUs (`sysconf(_SC_NPROCESSORS_ONLN)`, which glibc reads from
/// `/sys/devices/system/cpu/online`; elsewhere the standard library's available parallelism).
/// [`connected_distances`] assumes it, so that a pull agrees with the Blender running on the
/// same machine. It is not this process's thread count: CPU affinity (`taskset`) and
/// `RAYON_NUM_THREADS` do not change it. It only matters from 1000 faces on (2–3, 4–7 and 8 or
/// more CPUs give different edge orders); to get the same result on every machine, pass a
/// count to [`connected_distances_for_threads`] (the deform spec's `blender_threads`).
pub fn blender_thread_count() -> usize {
    static COUNT: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *COUNT.get_or_init(|| {
        std::fs::read_to_string("/sys/devices/system/cpu/online")
            .ok()
            .and_then(|s| online_cpu_count(&s))
            .or_else(|| std::thread::available_parallelism().ok().map(|n| n.get()))
            .unwrap_or(1)
            .clamp(1, 1024)
    })
}

/// Number of CPUs in a Linux CPU list such as `"0-3,8,10-11\n"` (`None` if malformed).
fn online_cpu_count(list: &str) -> Option<usize> {
    let mut n = 0usize;
    for part in list.trim().split(',') {
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (a.parse::<usize>().ok()?, b.parse::<usize>().ok()?),
            None => {
                let a = part.parse::<usize>().ok()?;
                (a, a)
            }
        };
        if hi < lo {
            return None;
        }
        n += hi - lo + 1;
    }
    (n > 0).then_some(n)
}

/// Blender's edge table and the `BMesh` cycles built on it (see the module docs).
struct Topology {
    /// `(v_low, v_high)` per edge, in Blender's edge order.
    ends: Vec<[u32; 2]>,
    /// Edges of each vertex (CSR), ascending.
    vert_start: Vec<u32>,
    vert_edges: Vec<u32>,
    /// Loops of each edge (CSR), as global corner indices in radial-cycle order.
    edge_start: Vec<u32>,
    edge_loops: Vec<u32>,
}

/// Number of edge tables Blender 4.2 uses for `faces` faces on `threads` threads.
fn table_count(faces: usize, threads: usize) -> usize {
    if faces < 1000 {
        return 1;
    }
    let t = threads.clamp(1, 8);
    1 << (usize::BITS - 1 - t.leading_zeros())
}

/// Counting sort of `items` (`(key, value)`, `key < len`) into CSR form, stable in `items`'
/// order.
fn csr(len: usize, items: impl Iterator<Item = (u32, u32)> + Clone) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; len + 1];
    for (k, _) in items.clone() {
        start[k as usize + 1] += 1;
    }
    for i in 0..len {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut out = vec![0u32; start[len] as usize];
    for (k, v) in items {
        out[fill[k as usize] as usize] = v;
        fill[k as usize] += 1;
    }
    (start, out)
}

impl Topology {
    fn new(mesh: &Mesh, threads: usize) -> Topology {
        let n = mesh.vertex_count();
        let faces: Vec<&[u32]> = mesh.faces().collect();
        let mut first = Vec::with_capacity(faces.len() + 1);
        first.push(0u32);
        for f in &faces {
            first.push(first.last().copied().unwrap_or(0) + f.len() as u32);
        }
        let corners = first.last().copied().unwrap_or(0) as usize;
        // Per corner g (face f, position k): its loop's edge (v_k, v_{k+1}), which Blender's
        // edge pass meets at the corner k + 1 (the pass pairs each corner with the one before).
        let mut lo = vec![u32::MAX; corners];
        let mut hi = vec![0u32; corners];
        let mut seen_at = vec![0u32; corners];
        for (f, face) in faces.iter().enumerate() {
            let base = first[f];
            for k in 0..face.len() {
                let next = (k + 1) % face.len();
                let (a, b) = (face[k], face[next]);
                if a != b {
                    let g = (base as usize) + k;
                    lo[g] = a.min(b);
                    hi[g] = a.max(b);
                    seen_at[g] = base + next as u32;
                }
            }
        }
        // Loops grouped by lower end, in corner order; within a group, by upper end.
        let valid = |g: &usize| lo[*g] != u32::MAX;
        let (lo_start, mut by_lo) = csr(
            n,
            (0..corners).filter(valid).map(|g| (lo[g], g as u32)).collect::<Vec<_>>().into_iter(),
        );
        // edge_of_loop: a provisional id per distinct (lo, hi), its first appearance, its loops.
        let mut edge_of_loop = vec![u32::MAX; corners];
        let mut first_seen: Vec<u32> = Vec::new();
        let mut prov_ends: Vec<[u32; 2]> = Vec::new();
        for v in 0..n {
            let group = &mut by_lo[lo_start[v] as usize..lo_start[v + 1] as usize];
            // Stable: loops of one edge stay in corner order.
            group.sort_by_key(|&g| hi[g as usize]);
            let mut i = 0;
            while i < group.len() {
                let h = hi[group[i] as usize];
                let id = prov_ends.len() as u32;
                let mut seen = u32::MAX;
                while i < group.len() && hi[group[i] as usize] == h {
                    let g = group[i] as usize;
                    edge_of_loop[g] = id;
                    seen = seen.min(seen_at[g]);
                    i += 1;
                }
                prov_ends.push([v as u32, h]);
                first_seen.push(seen);
            }
        }
        // Blender's order: table (v_low mod m), then first appearance. Every corner position
        // is the first appearance of at most one edge.
        let tables = table_count(faces.len(), threads) as u32;
        let mut at = vec![u32::MAX; corners];
        for (id, &p) in first_seen.iter().enumerate() {
            at[p as usize] = id as u32;
        }
        let mut index = vec![0u32; prov_ends.len()];
        let mut ends = Vec::with_capacity(prov_ends.len());
        for t in 0..tables {
            for &id in at.iter().filter(|&&id| id != u32::MAX) {
                if prov_ends[id as usize][0] % tables == t {
                    index[id as usize] = ends.len() as u32;
                    ends.push(prov_ends[id as usize]);
                }
            }
        }
        // Disk cycles: edges in index order appended to both ends.
        let (vert_start, vert_edges) = csr(
            n,
            ends.iter()
                .enumerate()
                .flat_map(|(e, &[a, b])| [(a, e as u32), (b, e as u32)].into_iter()),
        );
        // Radial cycles: loops in corner order, then the newest moved to the front.
        let (edge_start, mut edge_loops) = csr(
            ends.len(),
            (0..corners)
                .filter(valid)
                .map(|g| (index[edge_of_loop[g] as usize], g as u32))
                .collect::<Vec<_>>()
                .into_iter(),
        );
        for e in 0..ends.len() {
            edge_loops[edge_start[e] as usize..edge_start[e + 1] as usize].rotate_right(1);
        }
        Topology { ends, vert_start, vert_edges, edge_start, edge_loops }
    }

    fn edges_of(&self, v: usize) -> &[u32] {
        &self.vert_edges[self.vert_start[v] as usize..self.vert_start[v + 1] as usize]
    }

    fn loops_of(&self, e: usize) -> &[u32] {
        &self.edge_loops[self.edge_start[e] as usize..self.edge_start[e + 1] as usize]
    }
}

type V3 = [f32; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn len(a: V3) -> f32 {
    dot(a, a).sqrt()
}

/// `a / |a|` and `|a|` as Blender's `normalize_v3_v3` (zero below a squared length of 1e-35).
fn normalize(a: V3) -> (V3, f32) {
    let d = dot(a, a);
    if d > 1.0e-35 {
        let d = d.sqrt();
        let s = 1.0 / d;
        ([a[0] * s, a[1] * s, a[2] * s], d)
    } else {
        ([0.0; 3], 0.0)
    }
}

/// The distance of `v0` across the edge `(v1, v2)` whose ends are at `d1`, `d2`: from the
/// virtual source `S` in the face's plane with `|S v1| = d1`, `|S v2| = d2`, on the far side of
/// the edge, when the line `S v0` crosses the edge and neither end is a seed; else
/// `min(d1 + |v1 v0|, d2 + |v2 v0|)`. Blender's
/// `geodesic_distance_propagate_across_triangle` ("Dart Throwing on Surfaces", EGSR 2009, §7),
/// operation for operation in `f32`.
fn across_triangle(v0: V3, v1: V3, v2: V3, d1: f32, d2: f32) -> f32 {
    let v10 = sub(v0, v1);
    let v12 = sub(v2, v1);
    if d1 != 0.0 && d2 != 0.0 {
        let (u, d12) = normalize(v12);
        if d12 * d12 > 0.0 {
            let (n, _) = normalize(cross(v12, v10));
            let v = cross(n, u);
            let (x0, y0) = (dot(v10, u), dot(v10, v).abs());
            let a = 0.5 * (1.0 + (d1 * d1 - d2 * d2) / (d12 * d12));
            let hh = d1 * d1 - a * a * d12 * d12;
            if hh > 0.0 {
                let h = hh.sqrt();
                let (sx, sy) = (a * d12, -h);
                let x_intercept = sx + h * (x0 - sx) / (y0 + h);
                if x_intercept >= 0.0 && x_intercept <= d12 {
                    let (dx, dy) = (sx - x0, sy - y0);
                    return (dx * dx + dy * dy).sqrt();
                }
            }
        }
    }
    let a = d1 + len(v10);
    let b = d2 + len(sub(v0, v2));
    if a < b { a } else { b }
}

/// Blender 4.2's "connected" proportional-editing distance from the seeds (`∞` where no path
/// leads), the distance of [`Metric::Geodesic`](crate::Metric::Geodesic), as the Blender on
/// this machine computes it ([`blender_thread_count`] threads).
///
/// Blender's `transform_convert_mesh_connectivity_distance`, in its element order (module docs)
/// and its `f32` arithmetic:
///
/// - Seeds are at 0, every other vertex at `f32::MAX`. Every edge with a known end is stacked
///   in edge order; stacks are worked last in, first out, in rounds (the edges queued during a
///   round form the next one, each at most once).
/// - An edge with an unknown end moves the distance along itself, from the nearer end to the
///   other (`d₁ + |v₁v₂|`), and queues nothing (Blender 4.2 queues the far end's edges only
///   for loose edges, and every edge here has a face; later Blender versions also queue them
///   when the edge touches a seed, which gives other results).
/// - Every edge moves the distance across each of its faces (radial order) to every other
///   corner `v₀` whose distance exceeds both ends': the straight line from a virtual source
///   `S` in the face's plane with `|S v₁| = d₁`, `|S v₂| = d₂`, on the far side of the edge,
///   when that line crosses the edge and neither end is a seed, else
///   `min(d₁ + |v₁v₀|, d₂ + |v₂v₀|)` (Blender's `geodesic_distance_propagate_across_triangle`).
///   A lowered corner queues its other edges whose far end is known. Seeds are never lowered.
///
/// The result depends on the visiting order, hence on Blender's edge table: on meshes of 1000
/// faces or more, on its thread count ([`connected_distances_for_threads`]).
///
/// Every vertex is computed, also beyond any radius: a step across a face can give `v₀` less
/// than both ends (by up to half the edge length: a long edge with the source in front of its
/// middle), so vertices beyond the radius can lower vertices within it and a cutoff at the
/// radius would change results.
pub fn connected_distances(mesh: &Mesh, seeds: &[usize]) -> Vec<f64> {
    connected_distances_for_threads(mesh, seeds, blender_thread_count())
}

/// [`connected_distances`] as a Blender on `threads` threads computes it (the count only
/// matters from 1000 faces on: 1 thread, 2–3, 4–7 and 8 or more give four different edge
/// orders). The result does not depend on this process's thread count.
pub fn connected_distances_for_threads(mesh: &Mesh, seeds: &[usize], threads: usize) -> Vec<f64> {
    let topo = Topology::new(mesh, threads);
    let pos: Vec<V3> =
        mesh.positions.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
    let corner_verts: Vec<u32> = mesh.faces().flatten().copied().collect();
    // Face of each corner, and the face's first corner.
    let mut face_first = Vec::with_capacity(corner_verts.len());
    let mut face_len = Vec::with_capacity(corner_verts.len());
    let mut c = 0u32;
    for f in mesh.faces() {
        for _ in 0..f.len() {
            face_first.push(c);
            face_len.push(f.len() as u32);
        }
        c += f.len() as u32;
    }
    let n = pos.len();
    let mut dist = vec![f32::MAX; n];
    let mut selected = vec![false; n];
    for &s in seeds {
        dist[s] = 0.0;
        selected[s] = true;
    }
    // Blender's `bmesh_test_dist_add`: lowers v0 from v1 (along the edge) or from the edge
    // (v1, v2) (across a face); true when it did.
    let test_add = |dist: &mut [f32], v0: usize, v1: usize, v2: Option<usize>| -> bool {
        if selected[v0] || dist[v0] <= dist[v1] {
            return false;
        }
        let d0 = match v2 {
            Some(v2) => {
                if dist[v0] <= dist[v2] {
                    return false;
                }
                across_triangle(pos[v0], pos[v1], pos[v2], dist[v1], dist[v2])
            }
            None => dist[v1] + len(sub(pos[v1], pos[v0])),
        };
        if d0 < dist[v0] {
            dist[v0] = d0;
            true
        } else {
            false
        }
    };
    let ne = topo.ends.len();
    let mut queue: Vec<u32> = (0..ne as u32)
        .filter(|&e| topo.ends[e as usize].iter().any(|&v| dist[v as usize] != f32::MAX))
        .collect();
    let mut next: Vec<u32> = Vec::new();
    let mut queued = vec![false; ne];
    while !queue.is_empty() {
        while let Some(e) = queue.pop() {
            let [mut v1, mut v2] = topo.ends[e as usize].map(|v| v as usize);
            if dist[v1] == f32::MAX || dist[v2] == f32::MAX {
                if dist[v1] > dist[v2] {
                    std::mem::swap(&mut v1, &mut v2);
                }
                // Blender 4.2 queues the far end's edges here only for loose edges, which a
                // mesh of faces has none of (later versions also queue them next to a seed).
                test_add(&mut dist, v2, v1, None);
            }
            for &l in topo.loops_of(e as usize) {
                let (start, count) = (face_first[l as usize], face_len[l as usize]);
                let k = l - start;
                for j in 2..count {
                    let v0 = corner_verts[(start + (k + j) % count) as usize] as usize;
                    if !test_add(&mut dist, v0, v1, Some(v2)) {
                        continue;
                    }
                    for &o in topo.edges_of(v0) {
                        let [a, b] = topo.ends[o as usize];
                        let far = if a as usize == v0 { b } else { a } as usize;
                        if o != e && !queued[o as usize] && dist[far] != f32::MAX {
                            queued[o as usize] = true;
                            next.push(o);
                        }
                    }
                }
            }
        }
        for &o in &next {
            queued[o as usize] = false;
        }
        std::mem::swap(&mut queue, &mut next);
    }
    dist.iter().map(|&d| if d == f32::MAX { f64::INFINITY } else { d as f64 }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::DVec3;

    #[test]
    fn online_cpu_lists() {
        assert_eq!(online_cpu_count("0-1\n"), Some(2));
        assert_eq!(online_cpu_count("0"), Some(1));
        assert_eq!(online_cpu_count("0-3,8,10-11\n"), Some(7));
        assert_eq!(online_cpu_count(""), None);
        assert_eq!(online_cpu_count("3-1"), None);
        assert_eq!(online_cpu_count("0-x"), None);
        assert!(blender_thread_count() >= 1);
    }

    /// Blender's edge order by the brute-force rule of the module docs.
    fn edge_order_reference(mesh: &Mesh, threads: usize) -> Vec<[u32; 2]> {
        let mut seen = std::collections::BTreeSet::new();
        let mut order = Vec::new();
        for f in mesh.faces() {
            for k in 0..f.len() {
                let (a, b) = (f[(k + f.len() - 1) % f.len()], f[k]);
                if a != b && seen.insert((a.min(b), a.max(b))) {
                    order.push([a.min(b), a.max(b)]);
                }
            }
        }
        let m = table_count(mesh.face_count(), threads) as u32;
        (0..m).flat_map(|t| order.iter().copied().filter(move |e| e[0] % m == t)).collect()
    }

    fn strip(quads: usize) -> Mesh {
        let pos =
            (0..2 * (quads + 1)).map(|i| DVec3::new((i / 2) as f64, (i % 2) as f64, 0.0)).collect();
        let faces: Vec<[u32; 4]> =
            (0..quads as u32).map(|q| [2 * q, 2 * q + 2, 2 * q + 3, 2 * q + 1]).collect();
        Mesh::from_polygons(pos, &faces).unwrap()
    }

    #[test]
    fn table_count_follows_blender() {
        assert_eq!(table_count(999, 16), 1);
        assert_eq!(table_count(1000, 1), 1);
        assert_eq!(table_count(1000, 2), 2);
        assert_eq!(table_count(1000, 3), 2);
        assert_eq!(table_count(1000, 7), 4);
        assert_eq!(table_count(5000, 64), 8);
    }

    #[test]
    fn edge_order_and_cycles() {
        // A strip of quads: first appearance, split by v_low parity from 1000 faces on.
        for (quads, threads) in [(5, 2), (1200, 2), (1200, 4), (1200, 8)] {
            let m = strip(quads);
            let t = Topology::new(&m, threads);
            assert_eq!(t.ends, edge_order_reference(&m, threads), "{quads} quads, {threads}");
            // Disk cycles ascending; radial cycles: the later face first.
            for v in 0..m.vertex_count() {
                assert!(t.edges_of(v).windows(2).all(|w| w[0] < w[1]));
            }
            for e in 0..t.ends.len() {
                let l = t.loops_of(e);
                assert!(l.len() == 1 || (l.len() == 2 && l[0] > l[1]), "{l:?}");
            }
        }
        // Face 0 = (0, 2, 3, 1): edges (0,1) [corner pair (1, 0)], (0,2), (2,3), (1,3).
        assert_eq!(&Topology::new(&strip(1), 2).ends, &[[0, 1], [0, 2], [2, 3], [1, 3]]);
    }

    #[test]
    fn across_triangle_unfolds_a_planar_source() {
        // Source at the origin; edge from (1, -1) to (1, 1), v0 = (2, 0.5): the straight
        // distance crosses the edge.
        let (v1, v2, v0) = ([1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.5, 0.0]);
        let d = across_triangle(v0, v1, v2, 2f32.sqrt(), 2f32.sqrt());
        assert!((d - 4.25f32.sqrt()).abs() < 1e-6, "{d}");
        // A seed end falls back to the edge paths.
        let d = across_triangle(v0, v1, v2, 0.0, 2.0);
        assert_eq!(d, len(sub(v0, v1)));
        // Not monotone: across a long edge with the source in front of its middle, v0 gets 2
        // from ends at √26 (why the propagation cannot stop at the radius).
        let (v1, v2, v0) = ([-5.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let d = across_triangle(v0, v1, v2, 26f32.sqrt(), 26f32.sqrt());
        assert!((d - 2.0).abs() < 1e-6, "{d}");
    }
}
