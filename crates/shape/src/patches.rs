//! Landmark patches cut along edge paths of B (a constrained embedding, used by
//! [`align_with_landmarks`](crate::align_with_landmarks)).
//!
//! Given a *landmark triangulation* `T` of A's sphere (its vertices the landmarks and a few
//! auxiliary points, its faces positive at A's points), B's mesh is cut into one disk per face
//! of `T` along vertex-disjoint edge paths between the corresponding B vertices, and each disk
//! is embedded by Tutte's theorem onto the flat triangle spanned by its three A points: a
//! *constrained embedding*, independent of B's own sphere map, so the large and thin faces of a
//! Tutte map (which stop every warp of it) do not matter. This is the construction of Praun,
//! Sweldens and Schröder ("Consistent mesh parameterizations", 2001) with the patches mapped
//! onto spherical triangles:
//!
//! 1. **Paths.** The edges of `T` are traced in the order of a spanning tree of `T` (Prim, by
//!    B's 3D distances), then the other edges shortest first, each by Dijkstra's algorithm on
//!    B's edge graph (3D lengths) from one corner to the other, avoiding the vertices of earlier
//!    paths and the other corners, and leaving and entering each corner between the paths
//!    already there in the cyclic order of `T` (*sectors*). While the paths form a tree its
//!    complement is one disk; after that every new edge of `T` lies in one face of the traced
//!    graph, whose embedding is determined by its rotation system, which is `T`'s. So a path
//!    exists whenever there is room; where there is none (a corner of low valence, two paths
//!    side by side) edges are split at their midpoints (the surface is unchanged) and the path
//!    is traced again.
//! 2. **Chords.** An edge that is not on a path but joins two vertices of the same side of a
//!    patch would be a degenerate triangle side after step 3; it is split at its midpoint.
//! 3. **Tutte embedding per patch** (Tutte 1963: a triangulated disk whose boundary is a
//!    strictly convex polygon, every interior vertex the average of its neighbours, is a
//!    planar straight-line embedding). The corners of a face `(a, b, c)` of `T` go to A's
//!    points `d_a, d_b, d_c`, its path vertices onto the chords between them (by arc length
//!    along the path), and the interior vertices solve the averaging equations; all lie in the
//!    plane of `d_a d_b d_c`, whose central projection onto the sphere keeps every orientation
//!    (`det[p, q, r]` of three points of the plane is their planar orientation times the
//!    plane's distance from the centre), and neighbouring patches share their path points. So
//!    the result is a sphere embedding with every corner exactly on A's point; it is certified
//!    with exact signs like every map.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, HashSet};

use geom::DVec3;

use crate::merge::ring_of_wedges;
use crate::sphere::certify_embedding;

/// Rounds of edge splits tried for one path before it is given up.
const MAX_REFINEMENTS: usize = 40;

/// Rounds of edge splits over all paths (each costs a pass over the mesh), so that a set that
/// cannot be placed fails in bounded time.
const REFINEMENT_BUDGET: usize = 400;

/// A triangle mesh whose edges can be split.
struct Work {
    pos: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    /// Face of each directed edge.
    face_of: HashMap<(u32, u32), u32>,
}

/// Triangle `t` rotated to start at vertex `x` (which it contains).
fn starting_at(t: [u32; 3], x: u32) -> [u32; 3] {
    let k = t.iter().position(|&v| v == x).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

impl Work {
    fn new(pos: &[DVec3], tris: &[[u32; 3]]) -> Work {
        let mut face_of = HashMap::with_capacity(3 * tris.len());
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                face_of.insert((t[k], t[(k + 1) % 3]), f as u32);
            }
        }
        Work { pos: pos.to_vec(), tris: tris.to_vec(), face_of }
    }

    /// Splits edge `x y` at its midpoint: faces `(x, y, z)` and `(y, x, w)` become four.
    fn split(&mut self, x: u32, y: u32) -> bool {
        let (Some(&f1), Some(&f2)) = (self.face_of.get(&(x, y)), self.face_of.get(&(y, x))) else {
            return false;
        };
        let t1 = starting_at(self.tris[f1 as usize], x);
        let t2 = starting_at(self.tris[f2 as usize], y);
        let (z, w) = (t1[2], t2[2]);
        let m = self.pos.len() as u32;
        self.pos.push((self.pos[x as usize] + self.pos[y as usize]) * 0.5);
        for t in [t1, t2] {
            for k in 0..3 {
                self.face_of.remove(&(t[k], t[(k + 1) % 3]));
            }
        }
        let (f3, f4) = (self.tris.len() as u32, self.tris.len() as u32 + 1);
        let new = [(f1, [x, m, z]), (f3, [m, y, z]), (f2, [y, m, w]), (f4, [m, x, w])];
        self.tris.push([0; 3]);
        self.tris.push([0; 3]);
        for (f, t) in new {
            self.tris[f as usize] = t;
            for k in 0..3 {
                self.face_of.insert((t[k], t[(k + 1) % 3]), f);
            }
        }
        true
    }

    /// Counter-clockwise rings of every vertex (CSR offsets and neighbours).
    fn rings(&self) -> (Vec<usize>, Vec<u32>) {
        let n = self.pos.len();
        let mut off = vec![0usize; n + 1];
        for t in &self.tris {
            for &v in t {
                off[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            off[i + 1] += off[i];
        }
        let mut wedges = vec![(0u32, 0u32); off[n]];
        let mut fill = off.clone();
        for t in &self.tris {
            for k in 0..3 {
                let v = t[k] as usize;
                wedges[fill[v]] = (t[(k + 1) % 3], t[(k + 2) % 3]);
                fill[v] += 1;
            }
        }
        let mut ring = vec![0u32; off[n]];
        for v in 0..n {
            let w = &wedges[off[v]..off[v + 1]];
            for (slot, x) in ring[off[v]..off[v + 1]].iter_mut().zip(ring_of_wedges(w)) {
                *slot = x;
            }
        }
        (off, ring)
    }
}

/// `f64` ordered for the heap (smallest first), ties by vertex.
#[derive(Clone, Copy, PartialEq)]
struct Key(f64, u32);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Key) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Key {
    fn cmp(&self, o: &Key) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// The landmark triangulation `T` with its B vertices and A points.
pub(crate) struct Target<'a> {
    /// Faces of `T` over its vertices `0..verts.len()`, positive at `points`.
    pub(crate) faces: &'a [[u32; 3]],
    /// B vertex of each vertex of `T` (distinct).
    pub(crate) verts: &'a [u32],
    /// A sphere point of each vertex of `T` (landmarks bitwise A's points).
    pub(crate) points: &'a [DVec3],
}

/// The result of [`embed_patches`].
pub(crate) struct Embedded {
    /// Positions: B's first, then midpoints of split edges.
    pub(crate) pos: Vec<DVec3>,
    /// Faces.
    pub(crate) tris: Vec<[u32; 3]>,
    /// Sphere points (certified).
    pub(crate) points: Vec<DVec3>,
}

/// B (positions `pos`, faces `tris`) cut into patches along `T` and embedded onto A's
/// triangles (module docs). The error is the vertex of `T` at which a path could not be
/// traced (0 when the map could not be certified).
pub(crate) fn embed_patches(
    pos: &[DVec3],
    tris: &[[u32; 3]],
    t: &Target<'_>,
) -> Result<Embedded, usize> {
    let nt = t.verts.len();
    let mut w = Work::new(pos, tris);
    // Edges of T and the rotation (counter-clockwise neighbours) at each vertex.
    let mut wedge: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nt];
    let mut edges: Vec<[u32; 2]> = Vec::new();
    for f in t.faces {
        for k in 0..3 {
            wedge[f[k] as usize].push((f[(k + 1) % 3], f[(k + 2) % 3]));
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if u < v {
                edges.push([u, v]);
            }
        }
    }
    edges.sort_unstable();
    let rot: Vec<Vec<u32>> = wedge.iter().map(|ws| ring_of_wedges(ws).collect()).collect();
    let edge_id = |u: u32, v: u32| edges.binary_search(&[u.min(v), u.max(v)]).ok();
    // Room at the corners: valence at least the degree in T plus two.
    let mut tv = vec![u32::MAX; pos.len()];
    for (k, &v) in t.verts.iter().enumerate() {
        tv[v as usize] = k as u32;
    }
    for (k, &v) in t.verts.iter().enumerate() {
        for _ in 0..4 {
            let (off, ring) = w.rings();
            let r = &ring[off[v as usize]..off[v as usize + 1]];
            if r.len() >= rot[k].len() + 2 {
                break;
            }
            let r = r.to_vec();
            for i in 0..r.len() {
                w.split(r[i], r[(i + 1) % r.len()]);
            }
        }
    }
    // Order: a spanning tree (Prim, 3D distances), then the other edges shortest first.
    let len3 = |e: [u32; 2]| {
        w.pos[t.verts[e[0] as usize] as usize].distance(w.pos[t.verts[e[1] as usize] as usize])
    };
    let mut order: Vec<usize> = Vec::with_capacity(edges.len());
    let mut in_tree = vec![false; nt];
    in_tree[0] = true;
    for _ in 1..nt {
        let next = (0..edges.len())
            .filter(|&e| in_tree[edges[e][0] as usize] != in_tree[edges[e][1] as usize])
            .min_by(|&x, &y| len3(edges[x]).total_cmp(&len3(edges[y])).then(x.cmp(&y)));
        let Some(e) = next else { return Err(0) };
        in_tree[edges[e][0] as usize] = true;
        in_tree[edges[e][1] as usize] = true;
        order.push(e);
    }
    let mut rest: Vec<usize> = (0..edges.len()).filter(|e| !order.contains(e)).collect();
    rest.sort_by(|&x, &y| len3(edges[x]).total_cmp(&len3(edges[y])).then(x.cmp(&y)));
    order.extend(rest);
    // Paths (from edges[e][0] to edges[e][1]) and the first step from each corner.
    let mut paths: Vec<Vec<u32>> = vec![Vec::new(); edges.len()];
    let mut on_path = vec![u32::MAX; pos.len()];
    let mut step: HashMap<(u32, u32), u32> = HashMap::new();
    let mut path_edges: HashSet<(u32, u32)> = HashSet::new();
    let mut budget = REFINEMENT_BUDGET;
    let mut rings = w.rings();
    for &e in &order {
        let [u, v] = edges[e];
        let mut found = None;
        for round in 0..=MAX_REFINEMENTS {
            if round > 0 {
                if budget == 0 {
                    break;
                }
                budget -= 1;
                rings = w.rings();
            }
            let (off, ring) = (&rings.0, &rings.1);
            tv.resize(w.pos.len(), u32::MAX);
            on_path.resize(w.pos.len(), u32::MAX);
            let sector = |a: u32, b: u32| -> Vec<u32> {
                let av = t.verts[a as usize] as usize;
                let r = &ring[off[av]..off[av + 1]];
                let ra = &rot[a as usize];
                let ib = ra.iter().position(|&x| x == b).unwrap_or(0);
                let d = ra.len();
                let placed = |x: u32| step.get(&(a, x)).copied();
                let prev = (1..d).find_map(|k| placed(ra[(ib + d - k) % d]));
                let next = (1..d).find_map(|k| placed(ra[(ib + k) % d]));
                match (prev, next) {
                    (Some(p), Some(s)) => {
                        let ip = r.iter().position(|&x| x == p).unwrap_or(0);
                        let is = r.iter().position(|&x| x == s).unwrap_or(0);
                        let m = r.len();
                        let span = if is > ip { is - ip } else { is + m - ip };
                        let span = if p == s { m } else { span };
                        (1..span).map(|k| r[(ip + k) % m]).collect()
                    }
                    _ => r.to_vec(),
                }
            };
            let (su, sv) = (sector(u, v), sector(v, u));
            let (ub, vb) = (t.verts[u as usize], t.verts[v as usize]);
            let free = |x: u32| tv[x as usize] == u32::MAX && on_path[x as usize] == u32::MAX;
            let ends = Ends { ub, vb, su: &su, sv: &sv };
            found = shortest_path(&w.pos, off, ring, &ends, free);
            if found.is_some() {
                break;
            }
            // Room: the free vertices of the face of the traced graph that holds u's sector
            // are pinched apart by edges between blocked vertices (paths side by side,
            // corners): split every such edge of that face, and the rings of the corners
            // whose sector has no free vertex.
            let mut seen = vec![false; w.tris.len()];
            let mut stack: Vec<usize> = [(ub, &su), (vb, &sv)]
                .iter()
                .flat_map(|&(b, sec)| {
                    let r = &ring[off[b as usize]..off[b as usize + 1]];
                    let m = r.len();
                    (0..m)
                        .filter(|&i| sec.contains(&r[i]) || sec.contains(&r[(i + 1) % m]))
                        .filter_map(|i| w.face_of.get(&(b, r[i])).map(|&f| f as usize))
                        .collect::<Vec<usize>>()
                })
                .collect();
            for &f in &stack {
                seen[f] = true;
            }
            while let Some(f) = stack.pop() {
                let tri = w.tris[f];
                for k in 0..3 {
                    let (x, y) = (tri[k], tri[(k + 1) % 3]);
                    if path_edges.contains(&(x.min(y), x.max(y))) {
                        continue;
                    }
                    if let Some(&g) = w.face_of.get(&(y, x))
                        && !seen[g as usize]
                    {
                        seen[g as usize] = true;
                        stack.push(g as usize);
                    }
                }
            }
            let mut cut: Vec<(u32, u32)> = Vec::new();
            for (f, tri) in w.tris.iter().enumerate() {
                if !seen[f] {
                    continue;
                }
                for k in 0..3 {
                    let (x, y) = (tri[k], tri[(k + 1) % 3]);
                    if !free(x) && !free(y) {
                        cut.push((x.min(y), x.max(y)));
                    }
                }
            }
            for (b, sector) in [(ub, &su), (vb, &sv)] {
                if sector.iter().any(|&x| free(x)) {
                    continue;
                }
                let r = &ring[off[b as usize]..off[b as usize + 1]];
                for i in 0..r.len() {
                    let (x, y) = (r[i], r[(i + 1) % r.len()]);
                    if sector.contains(&x) || sector.contains(&y) || (!free(x) && !free(y)) {
                        cut.push((x.min(y), x.max(y)));
                    }
                }
            }
            cut.retain(|e| !path_edges.contains(e));
            cut.sort_unstable();
            cut.dedup();
            for (x, y) in cut {
                w.split(x, y);
            }
        }
        let Some(p) = found else { return Err(u as usize) };
        step.insert((u, v), p[1]);
        step.insert((v, u), p[p.len() - 2]);
        for &x in &p[1..p.len() - 1] {
            on_path[x as usize] = e as u32;
        }
        for s in p.windows(2) {
            path_edges.insert((s[0].min(s[1]), s[0].max(s[1])));
        }
        paths[e] = p;
    }
    tv.resize(w.pos.len(), u32::MAX);
    on_path.resize(w.pos.len(), u32::MAX);
    // Chords: a non-path edge joining two vertices of one side.
    loop {
        let mut cut: Vec<(u32, u32)> = Vec::new();
        let sides = |x: u32| -> Vec<u32> {
            if on_path[x as usize] != u32::MAX {
                vec![on_path[x as usize]]
            } else if tv[x as usize] != u32::MAX {
                let k = tv[x as usize];
                rot[k as usize].iter().filter_map(|&m| edge_id(k, m)).map(|e| e as u32).collect()
            } else {
                Vec::new()
            }
        };
        for tri in &w.tris {
            for k in 0..3 {
                let (x, y) = (tri[k], tri[(k + 1) % 3]);
                if x > y || path_edges.contains(&(x, y)) {
                    continue;
                }
                let (sx, sy) = (sides(x), sides(y));
                if sx.iter().any(|s| sy.contains(s)) {
                    cut.push((x, y));
                }
            }
        }
        if cut.is_empty() {
            break;
        }
        cut.sort_unstable();
        cut.dedup();
        for (x, y) in cut {
            w.split(x, y);
        }
        tv.resize(w.pos.len(), u32::MAX);
        on_path.resize(w.pos.len(), u32::MAX);
    }
    // Sphere points: corners, path vertices on the chords, interior vertices by Tutte.
    let n = w.pos.len();
    let mut sp = vec![DVec3::ZERO; n];
    let mut fixed = vec![false; n];
    for (k, &v) in t.verts.iter().enumerate() {
        sp[v as usize] = t.points[k];
        fixed[v as usize] = true;
    }
    for (e, p) in paths.iter().enumerate() {
        let [u, v] = edges[e];
        let (du, dv) = (t.points[u as usize], t.points[v as usize]);
        let total: f64 =
            p.windows(2).map(|s| w.pos[s[0] as usize].distance(w.pos[s[1] as usize])).sum();
        let mut acc = 0.0;
        for k in 1..p.len() - 1 {
            acc += w.pos[p[k - 1] as usize].distance(w.pos[p[k] as usize]);
            let s = if total > 0.0 { acc / total } else { k as f64 / (p.len() - 1) as f64 };
            sp[p[k] as usize] = du + (dv - du) * s;
            fixed[p[k] as usize] = true;
        }
    }
    let (off, ring) = w.rings();
    tutte(&mut sp, &fixed, &off, &ring);
    if certify_embedding(&sp, &w.tris).is_err() {
        return Err(0);
    }
    Ok(Embedded { pos: w.pos, tris: w.tris, points: sp })
}

/// The corners of a path and their sectors (the ring vertices it may leave or enter by).
struct Ends<'a> {
    ub: u32,
    vb: u32,
    su: &'a [u32],
    sv: &'a [u32],
}

/// Dijkstra's shortest path (3D lengths) from `ub` to `vb`, leaving `ub` through a vertex of
/// `su` and entering `vb` from a vertex of `sv`, through `free` vertices; the direct edge
/// `ub vb` counts when each lies in the other's sector.
fn shortest_path(
    pos: &[DVec3],
    off: &[usize],
    ring: &[u32],
    ends: &Ends<'_>,
    free: impl Fn(u32) -> bool,
) -> Option<Vec<u32>> {
    let Ends { ub, vb, su, sv } = *ends;
    let d = |x: u32, y: u32| pos[x as usize].distance(pos[y as usize]);
    let mut best: Option<(f64, u32)> = None;
    if su.contains(&vb) && sv.contains(&ub) {
        best = Some((d(ub, vb), u32::MAX));
    }
    let n = pos.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![u32::MAX; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    for &x in su {
        let dx = d(ub, x);
        if free(x) && dx < dist[x as usize] {
            dist[x as usize] = dx;
            prev[x as usize] = ub;
            heap.push(Key(dx, x));
        }
    }
    while let Some(Key(dx, x)) = heap.pop() {
        if best.is_some_and(|b| dx >= b.0) {
            break;
        }
        if done[x as usize] {
            continue;
        }
        done[x as usize] = true;
        if sv.contains(&x) {
            let total = dx + d(x, vb);
            if best.is_none_or(|b| total < b.0) {
                best = Some((total, x));
            }
        }
        for &y in &ring[off[x as usize]..off[x as usize + 1]] {
            let dy = dx + d(x, y);
            if free(y) && dy < dist[y as usize] {
                dist[y as usize] = dy;
                prev[y as usize] = x;
                heap.push(Key(dy, y));
            }
        }
    }
    let (_, last) = best?;
    let mut p = vec![vb];
    let mut cur = last;
    while cur != u32::MAX && cur != ub {
        p.push(cur);
        cur = prev[cur as usize];
    }
    p.push(ub);
    p.reverse();
    Some(p)
}

/// Every vertex not `fixed` becomes the average of its neighbours
/// ([`tutte_average`](crate::sparse::tutte_average), as for the pole Tutte map of `sphere.rs`).
fn tutte(sp: &mut [DVec3], fixed: &[bool], off: &[usize], ring: &[u32]) {
    crate::sparse::tutte_average(sp, fixed, |v| &ring[off[v]..off[v + 1]]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::hull_faces;
    use geom::Mesh;

    /// Random landmark sets on an icosphere against its own points (the identity
    /// correspondence): the paths realise the hull triangulation, every corner lands bitwise
    /// on its point, the map is certified, and only midpoints of edges are added.
    #[test]
    fn patches_embed_an_icosphere_onto_its_landmark_triangulation() {
        let m = Mesh::icosphere(1.0, 3);
        let tris = m.triangles();
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for n in [4, 6, 10, 14, 22, 32] {
            let mut verts: Vec<u32> = Vec::new();
            while verts.len() < n {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let v = (state % m.vertex_count() as u64) as u32;
                if !verts.contains(&v) {
                    verts.push(v);
                }
            }
            let pts: Vec<DVec3> = verts.iter().map(|&v| m.positions[v as usize]).collect();
            let Some(faces) = hull_faces(&pts) else { continue };
            let t = Target { faces: &faces, verts: &verts, points: &pts };
            let Embedded { pos, tris: out, points: sp } =
                embed_patches(&m.positions, &tris, &t).unwrap();
            certify_embedding(&sp, &out).unwrap();
            assert_eq!(pos[..m.vertex_count()], m.positions[..]);
            for (k, &v) in verts.iter().enumerate() {
                assert_eq!(sp[v as usize], pts[k]);
            }
            // Every added vertex is the midpoint of two earlier ones (on the surface).
            let g = Mesh::from_triangles(pos.clone(), &out).unwrap();
            assert_eq!(g.topology().euler_characteristic, 2);
            assert!((g.area() - m.area()).abs() < 1e-12 * m.area(), "{n}");
        }
    }
}
