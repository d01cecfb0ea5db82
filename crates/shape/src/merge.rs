//! Merged topology of two sphere maps (§4.4.4, second half; Kent, Carlson & Parent 1992).
//!
//! Given certified sphere maps of A and B, the overlay of their edge sets is built and
//! triangulated, and every vertex is mapped back onto both objects, giving one connectivity
//! with two vertex arrays: `positions_a` reproduces A and `positions_b` reproduces B.
//!
//! Algorithm (hardened Kent merge, research note shape.md §4.4):
//!
//! 0. **General position.** Both maps are first put in general position at a relative scale
//!    (B against A, then A against B): a vertex nearly coinciding with a vertex of the other
//!    map is moved onto it (one shared vertex), and a vertex very close to an arc of the other
//!    map is pushed off it, always to the same side of the arc; every move is checked with exact
//!    signs, so both maps stay certified (see `separate`). Nearly coincident vertices and nearly
//!    overlapping arcs (two UV spheres' meridians, valence-256 poles) otherwise give crossings
//!    within a tiny band and slivers whose `f64` geometry is unreliable.
//! 1. **Point location.** Every A vertex is located in a B face, and every B vertex in an A
//!    face, by walks with exact signs.
//! 2. **Edge tracing.** Every A edge is traced through B, face by face from the face holding
//!    its first end: in the current face the arc leaves through the one edge it crosses (the
//!    chapter's intersection-candidate list, reduced to the current face's edges); the walk
//!    stops in the face holding its other end. Crossings come out ordered along the A edge.
//!    Every B edge is traced through A the same way, which orders the crossings along B
//!    edges (the chapter's face chaining) — and both passes must find the very same set of
//!    crossings, which is asserted (an exhaustive self-check).
//! 3. **Decisions are exact.** Every decision is the sign of `det[·,·,·]` of stored sphere
//!    points, evaluated exactly, with ties (a vertex on an arc, coincident vertices,
//!    overlapping arcs — e.g. cube × octahedron, A × A) broken by symbolic perturbation
//!    ([`side_of_arc_sos`]). Constructed values (crossing parameters, barycentrics) are
//!    `f64` and never used for a decision.
//! 4. **Faces.** The overlay's rotation system is known combinatorially: around an A vertex
//!    its A ring, around a B vertex its B ring, around a crossing the four directions in the
//!    order given by one sign. Faces are the orbits of `next(u→v) = v→(neighbour before u)`,
//!    and V − E + F = 2 is checked. Each face is a cell `A face ∩ B face`, convex in both
//!    objects' chord planes (central projection maps arcs to segments), so any triangulation
//!    of its corners is valid on both; the one maximising the worst triangle's shape on both
//!    objects is taken.
//! 5. **Map back** (gnomonic barycentrics `λ_a = det[p,b,c]/(det[p,b,c]+det[a,p,c]+det[a,b,p])`,
//!    the chapter's barycentric coordinates, Appendix B.2.9): an A vertex keeps its A position
//!    bitwise and gets its B position from the B face containing it (and vice versa); a
//!    crossing gets chord parameters `t = s₃/(s₃−s₄)` and `u = s₁/(s₁−s₂)` from determinant
//!    values, kept strictly monotone along each edge in the combinatorial order.
//! 6. **Symbolic leftovers.** Ties resolved symbolically create vertices at zero distance
//!    from each other on both objects (a crossing at an A vertex lying on a B edge; a B
//!    vertex coinciding with an A vertex). Vertices joined by an overlay edge shorter than
//!    `1e-13 × diagonal` on both objects are merged (an A vertex and a B vertex then become
//!    one shared vertex that keeps both original positions bitwise), and faces that repeat a
//!    vertex are dropped. A crossing of an A edge with a B edge whose ends became the same two
//!    vertices (identical arcs: A × A, edges two CAD blocks share) exists only symbolically; it
//!    lies on the straight side between those ends in both its cells and is dropped, so A × A
//!    gives A's connectivity.
//! 7. **Accurate constructions.** Determinant values come from `det3_value` (double-double
//!    with an error bound, exact expansion arithmetic when it fails): on squeezed maps the
//!    determinants of a short arc against a long one are far below the size of their terms.
//! 8. **Output order.** Each triangle starts at the corner where the worse of its two ends has
//!    its largest angle, so that computations based at the first corner are well conditioned
//!    (see `best_first_corner`).
//!
//! Erratum/clarification of the chapter: it says the intersections along a B edge are
//! ordered "using the faces associated with intersection points"; tracing the B edges
//! through A gives the same order and also checks the A pass, so that is done instead.

use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

use geom::{DVec3, Mesh};
use rayon::prelude::*;

use crate::sos::{SphereSide, det3_sign, det3_value, side_of_arc_sos};
use crate::sphere::SphereMap;

/// Why two sphere maps could not be merged.
#[derive(Clone, Debug, PartialEq)]
pub enum MergeError {
    /// A sphere map does not belong to its mesh (different vertex or face counts).
    MapMismatch {
        /// `"A"` or `"B"`.
        object: &'static str,
    },
    /// An internal invariant failed (a bug: please report the meshes).
    Internal {
        /// What failed.
        what: String,
    },
}

impl fmt::Display for MergeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MergeError::MapMismatch { object } => {
                write!(f, "the sphere map of object {object} does not match its mesh")
            }
            MergeError::Internal { what } => {
                write!(f, "internal error in the topology merge ({what}); please report the meshes")
            }
        }
    }
}

impl std::error::Error for MergeError {}

/// Where a merged vertex comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Provenance {
    /// Vertex of A.
    A(u32),
    /// Vertex of B.
    B(u32),
    /// A vertex of A and a vertex of B at the same sphere point.
    Both(u32, u32),
    /// A vertex added on both objects (by [`recursive_subdivision`](crate::recursive_subdivision)'s
    /// edge and face splits): on an edge or inside a face of each.
    Inserted,
    /// Crossing of edge `(a0, a1)` of A with edge `(b0, b1)` of B.
    Crossing {
        /// The A edge (lower index first).
        edge_a: [u32; 2],
        /// The B edge (lower index first).
        edge_b: [u32; 2],
    },
}

/// One connectivity with a position array for each object.
#[derive(Clone, Debug)]
pub struct MergedMesh {
    /// Triangles (outward, counter-clockwise).
    pub triangles: Vec<[u32; 3]>,
    /// Positions on A (frame 0).
    pub positions_a: Vec<DVec3>,
    /// Positions on B (last frame).
    pub positions_b: Vec<DVec3>,
    /// Origin of each vertex.
    pub provenance: Vec<Provenance>,
    /// Edge crossings found.
    pub crossings: usize,
}

impl MergedMesh {
    /// The merged mesh placed on A.
    pub fn mesh_a(&self) -> Mesh {
        Mesh::from_triangles(self.positions_a.clone(), &self.triangles).expect("valid indices")
    }

    /// The merged mesh placed on B.
    pub fn mesh_b(&self) -> Mesh {
        Mesh::from_triangles(self.positions_b.clone(), &self.triangles).expect("valid indices")
    }

    /// Linear blend `(1 − t)·A + t·B`; `t = 0` and `t = 1` return the ends bitwise.
    pub fn lerp(&self, t: f64) -> Vec<DVec3> {
        if t == 0.0 {
            return self.positions_a.clone();
        }
        if t == 1.0 {
            return self.positions_b.clone();
        }
        self.positions_a.iter().zip(&self.positions_b).map(|(a, b)| a.lerp(*b, t)).collect()
    }
}

/// A fast deterministic hasher for integer keys (multiply–xorshift); the merge's maps hold
/// millions of vertex-pair keys and `SipHash` dominated the run time.
#[derive(Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn finish(&self) -> u64 {
        let x = self.0.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        x ^ (x >> 29)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x100_0000_01B3);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.0 = (self.0.rotate_left(32) ^ u64::from(i)).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    }
}

type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<PairHasher>>;

/// Half-edge-free triangle mesh on the sphere with the lookups the merge needs.
struct Side<'a> {
    pts: &'a [DVec3],
    tris: &'a [[u32; 3]],
    /// Neighbour face across edge `e` of each face (edge e = corners e, e+1).
    nbr: Vec<[u32; 3]>,
    /// Sorted undirected edges and their ids.
    edge_id: FastMap<(u32, u32), u32>,
    edges: Vec<[u32; 2]>,
    /// Counter-clockwise ring of each vertex.
    rings: Vec<Vec<u32>>,
    side: SphereSide,
}

impl<'a> Side<'a> {
    fn new(pts: &'a [DVec3], tris: &'a [[u32; 3]], side: SphereSide) -> Side<'a> {
        let mut by_dir: FastMap<(u32, u32), u32> =
            FastMap::with_capacity_and_hasher(tris.len() * 3, Default::default());
        for (f, t) in tris.iter().enumerate() {
            for e in 0..3 {
                by_dir.insert((t[e], t[(e + 1) % 3]), f as u32);
            }
        }
        let nbr = tris
            .iter()
            .map(|t| {
                let mut n = [u32::MAX; 3];
                for e in 0..3 {
                    n[e] = *by_dir.get(&(t[(e + 1) % 3], t[e])).unwrap_or(&u32::MAX);
                }
                n
            })
            .collect();
        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(tris.len() * 3 / 2);
        for t in tris {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                if a < b {
                    edges.push([a, b]);
                }
            }
        }
        edges.sort_unstable();
        let edge_id = edges.iter().enumerate().map(|(i, e)| ((e[0], e[1]), i as u32)).collect();
        // Rings: wedge x → y for face (v, x, y).
        let mut wedges: Vec<Vec<(u32, u32)>> = vec![Vec::new(); pts.len()];
        for t in tris {
            for k in 0..3 {
                wedges[t[k] as usize].push((t[(k + 1) % 3], t[(k + 2) % 3]));
            }
        }
        let rings = wedges.iter().map(|w| ring_of_wedges(w).collect()).collect();
        Side { pts, tris, nbr, edge_id, edges, rings, side }
    }

    /// Sign of point `p` (of the other object) relative to arc `u → v` of this object.
    fn side_of(&self, u: u32, v: u32, p: DVec3) -> i8 {
        side_of_arc_sos(self.side, self.pts[u as usize], self.pts[v as usize], p)
    }

    /// Whether other-object point `p` lies in face `f` (exact with perturbation); if not,
    /// an edge with `p` on its right.
    fn outside_edge(&self, f: usize, p: DVec3, rot: usize) -> Option<usize> {
        let t = self.tris[f];
        (0..3).map(|k| (k + rot) % 3).find(|&e| self.side_of(t[e], t[(e + 1) % 3], p) < 0)
    }

    fn locate(&self, start: usize, p: DVec3) -> Option<usize> {
        let mut f = start;
        let limit = 8 * (self.tris.len() as f64).sqrt() as usize + 64;
        for step in 0..limit {
            match self.outside_edge(f, p, step) {
                None => return Some(f),
                Some(e) => {
                    let g = self.nbr[f][e];
                    if g == u32::MAX {
                        break;
                    }
                    f = g as usize;
                }
            }
        }
        (0..self.tris.len()).find(|&f| self.outside_edge(f, p, 0).is_none())
    }

    fn edge(&self, u: u32, v: u32) -> u32 {
        self.edge_id[&(u.min(v), u.max(v))]
    }
}

/// Exact crossing of arc `a0→a1` (object A) with arc `b0→b1` (object B), with perturbation.
/// Returns `(s1, s2, s3, s4)` = sides of b0, b1 w.r.t. the A arc and of a0, a1 w.r.t. the B
/// arc when they cross.
fn crossing(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> Option<[i8; 4]> {
    let s1 = side_of_arc_sos(SphereSide::A, a0, a1, b0);
    let s2 = side_of_arc_sos(SphereSide::A, a0, a1, b1);
    if s1 == s2 {
        return None;
    }
    let s3 = side_of_arc_sos(SphereSide::B, b0, b1, a0);
    let s4 = side_of_arc_sos(SphereSide::B, b0, b1, a1);
    (s3 != s4 && s1 == s4).then_some([s1, s2, s3, s4])
}

/// Traces every edge of `walk_on`'s other object (`traced`) through `walk_on`. Returns, per
/// traced edge (lower→higher vertex), the crossed edges of `walk_on` in order.
fn trace_all(
    traced: &Side<'_>,
    walk_on: &Side<'_>,
    loc: &[u32],
) -> Result<Vec<Vec<u32>>, MergeError> {
    let limit = walk_on.tris.len() + 8;
    traced
        .edges
        .par_iter()
        .map(|&[u, v]| -> Result<Vec<u32>, MergeError> {
            let (pu, pv) = (traced.pts[u as usize], traced.pts[v as usize]);
            let mut f = loc[u as usize] as usize;
            let mut entry = usize::MAX;
            let mut list = Vec::new();
            let mut steps = 0;
            loop {
                if walk_on.outside_edge(f, pv, 0).is_none() {
                    break;
                }
                let t = walk_on.tris[f];
                let mut exit = None;
                for e in 0..3 {
                    if e == entry {
                        continue;
                    }
                    let (w0, w1) =
                        (walk_on.pts[t[e] as usize], walk_on.pts[t[(e + 1) % 3] as usize]);
                    let hit = match traced.side {
                        SphereSide::A => crossing(pu, pv, w0, w1),
                        SphereSide::B => crossing(w0, w1, pu, pv),
                    };
                    if hit.is_some() {
                        exit = Some(e);
                        break;
                    }
                }
                let Some(e) = exit else {
                    return Err(MergeError::Internal {
                        what: format!("edge ({u}, {v}) has no exit from face {f}"),
                    });
                };
                list.push(walk_on.edge(t[e], t[(e + 1) % 3]));
                let g = walk_on.nbr[f][e] as usize;
                let tg = walk_on.tris[g];
                entry = (0..3).find(|&k| tg[k] == t[(e + 1) % 3]).unwrap_or(0);
                f = g;
                steps += 1;
                if steps > limit {
                    return Err(MergeError::Internal {
                        what: format!("edge ({u}, {v}) trace does not end"),
                    });
                }
            }
            Ok(list)
        })
        .collect()
}

fn bary(pts: &[DVec3], t: [u32; 3], p: DVec3, pos: &[DVec3]) -> DVec3 {
    let [a, b, c] = t.map(|i| pts[i as usize]);
    let la = det3_value(p, b, c).max(0.0);
    let lb = det3_value(a, p, c).max(0.0);
    let lc = det3_value(a, b, p).max(0.0);
    let s = la + lb + lc;
    let (la, lb, lc) =
        if s > 0.0 { (la / s, lb / s, lc / s) } else { (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0) };
    pos[t[0] as usize] * la + pos[t[1] as usize] * lb + pos[t[2] as usize] * lc
}

/// Chord parameter of the crossing point along `p0→p1`, from determinant values with the
/// other arc `(q0, q1)`: `d(p0)/(d(p0) − d(p1))`, `d(x) = det[q0, q1, x]`. `NaN` when both
/// values vanish (overlapping arcs: the crossing exists only symbolically).
fn chord_param(q0: DVec3, q1: DVec3, p0: DVec3, p1: DVec3) -> f64 {
    let d0 = det3_value(q0, q1, p0);
    let d1 = det3_value(q0, q1, p1);
    if d0 == d1 {
        return if d0 == 0.0 { f64::NAN } else { 0.5 };
    }
    (d0 / (d0 - d1)).clamp(0.0, 1.0)
}

/// Makes `ts` non-decreasing in `[0, 1]` in the combinatorial order: undefined parameters
/// (`NaN`, overlapping arcs) are placed halfway between their defined neighbours, and values
/// that rounding put out of order are raised to their predecessor.
fn monotone(ts: &mut [f64]) {
    let n = ts.len();
    let mut i = 0;
    while i < n {
        if ts[i].is_nan() {
            let j = (i..n).find(|&j| !ts[j].is_nan()).unwrap_or(n);
            let lo = if i == 0 { 0.0 } else { ts[i - 1] };
            let hi = if j == n { 1.0 } else { ts[j].max(lo) };
            for t in &mut ts[i..j] {
                *t = 0.5 * (lo + hi);
            }
            i = j;
        } else {
            i += 1;
        }
    }
    for i in 1..n {
        if ts[i] < ts[i - 1] {
            ts[i] = ts[i - 1];
        }
    }
}

/// Shape quality of triangle `(i, j, k)` on one object: `4√3 · area / Σ edge²`, 1 for an
/// equilateral triangle and 0 for a degenerate one.
fn shape_quality(p: &[DVec3], i: u32, j: u32, k: u32) -> f64 {
    let (a, b, c) = (p[i as usize], p[j as usize], p[k as usize]);
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s == 0.0 {
        return 0.0;
    }
    4.0 * 3f64.sqrt() * 0.5 * (b - a).cross(c - a).length() / s
}

/// Step 7 of [`merge`]: triangulates the convex cell `c` (its corners in order) so that the
/// worst triangle's [`shape_quality`] on the two objects is as large as possible (the max–min
/// triangulation of a convex polygon, by dynamic programming over its sub-polygons; ties go
/// to the first split). A fan from one corner, as before, made a needle for every corner of a
/// long cell whose corners gather at one end (a thin input triangle cut by many arcs).
fn triangulate_cell(c: &[u32], pa: &[DVec3], pb: &[DVec3], tris: &mut Vec<[u32; 3]>) {
    let m = c.len();
    if m == 3 {
        tris.push([c[0], c[1], c[2]]);
        return;
    }
    let q = |i: usize, j: usize, k: usize| {
        shape_quality(pa, c[i], c[j], c[k]).min(shape_quality(pb, c[i], c[j], c[k]))
    };
    // best[i·m + j]: the best worst quality of polygon i..=j (j ≥ i + 2), split[i·m + j] its apex.
    let mut best = vec![f64::INFINITY; m * m];
    let mut split = vec![0usize; m * m];
    for len in 2..m {
        for i in 0..m - len {
            let j = i + len;
            let mut bv = f64::NEG_INFINITY;
            let mut bk = i + 1;
            for k in i + 1..j {
                let v = q(i, k, j).min(best[i * m + k]).min(best[k * m + j]);
                if v > bv {
                    bv = v;
                    bk = k;
                }
            }
            best[i * m + j] = bv;
            split[i * m + j] = bk;
        }
    }
    let mut stack = vec![(0usize, m - 1)];
    while let Some((i, j)) = stack.pop() {
        if j < i + 2 {
            continue;
        }
        let k = split[i * m + j];
        tris.push([c[i], c[k], c[j]]);
        stack.push((i, k));
        stack.push((k, j));
    }
}

fn plane_normal(t: [u32; 3], pos: &[DVec3]) -> DVec3 {
    let [a, b, c] = t.map(|i| pos[i as usize]);
    (b - a).cross(c - a).normalize_or_zero()
}

/// How a merged vertex may move on one object (step 8 of [`merge`]).
#[derive(Clone, Copy)]
enum Constraint {
    Fixed,
    /// Within the plane with this unit normal.
    Plane(DVec3),
    /// Along the line with this unit direction.
    Line(DVec3),
}

/// Step 8 of [`merge`] on one position array.
fn relax(tris: &[[u32; 3]], pos: &mut [DVec3], constraint: impl Fn(usize) -> Constraint) {
    let nv = pos.len();
    let mut off = vec![0u32; nv + 1];
    for t in tris {
        for &v in t {
            off[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        off[i + 1] += off[i];
    }
    let mut fill = off.clone();
    let mut inc = vec![0u32; off[nv] as usize];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            inc[fill[v as usize] as usize] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let movable: Vec<(usize, Constraint)> = (0..nv)
        .filter_map(|v| match constraint(v) {
            Constraint::Fixed => None,
            c => Some((v, c)),
        })
        .collect();
    let area_vec = |pos: &[DVec3], t: [u32; 3], v: usize, p: DVec3| {
        let q = |i: u32| if i as usize == v { p } else { pos[i as usize] };
        (q(t[1]) - q(t[0])).cross(q(t[2]) - q(t[0]))
    };
    for _sweep in 0..4 {
        for &(v, c) in &movable {
            let fs = &inc[off[v] as usize..off[v + 1] as usize];
            let here = pos[v];
            let mut avg = DVec3::ZERO;
            let mut cnt = 0.0;
            let mut scale = 0.0f64;
            for &f in fs {
                for &w in &tris[f as usize] {
                    if w as usize != v {
                        avg += pos[w as usize];
                        cnt += 1.0;
                        scale = scale.max((pos[w as usize] - here).length());
                    }
                }
            }
            if cnt == 0.0 || scale == 0.0 {
                continue;
            }
            let avg = avg / cnt;
            let cand = match c {
                Constraint::Fixed => continue,
                Constraint::Plane(n) => {
                    if n == DVec3::ZERO {
                        continue;
                    }
                    // Only vertices whose whole star lies in the face plane may move.
                    let flat = fs
                        .iter()
                        .flat_map(|&f| tris[f as usize])
                        .all(|w| n.dot(pos[w as usize] - here).abs() <= 1e-12 * scale);
                    if !flat {
                        continue;
                    }
                    avg - n * n.dot(avg - here)
                }
                Constraint::Line(d) => {
                    if d == DVec3::ZERO {
                        continue;
                    }
                    here + d * d.dot(avg - here)
                }
            };
            let mut old_min = f64::INFINITY;
            let mut new_min = f64::INFINITY;
            let mut ok = true;
            for &f in fs {
                let t = tris[f as usize];
                let o = area_vec(pos, t, v, here);
                let n = area_vec(pos, t, v, cand);
                if n.dot(o) <= 0.0 {
                    ok = false;
                    break;
                }
                old_min = old_min.min(o.length());
                new_min = new_min.min(n.length());
            }
            if ok && new_min > old_min {
                pos[v] = cand;
            }
        }
    }
}

/// Relative clearance of step 0 of [`merge`]: a vertex closer than this fraction of its local
/// scale to a vertex or an arc of the other map is snapped onto the vertex or pushed away.
pub(crate) const CLEARANCE: f64 = 0.05;

/// Unit-sphere angle between two sphere points (any lengths).
fn angle(p: DVec3, q: DVec3) -> f64 {
    p.cross(q).length().atan2(p.dot(q))
}

/// Step 0 of [`merge`]: puts the moving map (`pts`, `tris`) in general position at scale
/// [`CLEARANCE`] against the fixed map `fixed`, keeping it certified.
///
/// Each moving vertex `p` is located (exactly) in a face `g` of the fixed map. Its *local
/// scale* `L` is the smaller of `g`'s least altitude and the distance from `p` to the great
/// circles of the edges opposite it in its own star (how far it may move and stay in its
/// star's kernel). Then, in this order:
///
/// * `p` coincides with a corner of `g`: nothing to do (landmarks, A × A);
/// * `p` is within `CLEARANCE · L` of a corner not yet coincident with another vertex: it is
///   moved onto that corner bitwise (one shared vertex of the merge);
/// * `p` is within `CLEARANCE · L` of corners or of edges' great circles of `g` (but not
///   exactly on one: exact degeneracies are left to the symbolic perturbation, which resolves
///   them without slivers): it is pushed into `g` until it has that clearance.
///
/// Every move is kept only if every face of `p`'s star stays positively oriented (exact
/// sign; the displacement is halved up to 8 times otherwise). Moves stay inside the star's
/// kernel, so the map stays a certified embedding; the merge of the moved maps reproduces both
/// objects exactly like any other pair of certified maps.
///
/// Without this step, nearly coincident vertices (the poles of two fans) and nearly overlapping
/// arcs (the meridians of two UV spheres) make thousands of crossings within a tiny band, and
/// crossings just beside a vertex make slivers whose `f64` geometry is unreliable.
/// `taken[i]` tells whether fixed vertex `i` already coincides with a vertex of the moving
/// map; it is updated.
fn separate(fixed: &Side<'_>, pts: &[DVec3], tris: &[[u32; 3]], taken: &mut [bool]) -> Vec<DVec3> {
    let mut out = pts.to_vec();
    let mut off = vec![0u32; pts.len() + 1];
    for t in tris {
        for &v in t {
            off[v as usize + 1] += 1;
        }
    }
    for i in 0..pts.len() {
        off[i + 1] += off[i];
    }
    let mut fill = off.clone();
    let mut star = vec![0u32; off[pts.len()] as usize];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            star[fill[v as usize] as usize] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let star_ok = |out: &[DVec3], j: usize, cand: DVec3| {
        star[off[j] as usize..off[j + 1] as usize].iter().all(|&f| {
            let t = tris[f as usize].map(|k| if k as usize == j { cand } else { out[k as usize] });
            det3_sign(t[0], t[1], t[2]) > 0
        })
    };
    let mut f = 0usize;
    for j in 0..pts.len() {
        let p = out[j];
        let Some(g) = fixed.locate(f, p) else { continue };
        f = g;
        let pu = p.normalize();
        let tg = fixed.tris[g];
        let c = tg.map(|i| fixed.pts[i as usize].normalize());
        // Inward unit normals of g's edges (k → k+1).
        let n = [0, 1, 2].map(|k| c[k].cross(c[(k + 1) % 3]).normalize_or_zero());
        let alt = (0..3).map(|k| n[k].dot(c[(k + 2) % 3])).fold(f64::INFINITY, f64::min);
        // Room of p in its own star: distance to the opposite edges' great circles.
        let mut room = f64::INFINITY;
        for &fs in &star[off[j] as usize..off[j + 1] as usize] {
            let t = tris[fs as usize];
            let k = t.iter().position(|&x| x as usize == j).unwrap_or(0);
            let (u, w) = (out[t[(k + 1) % 3] as usize], out[t[(k + 2) % 3] as usize]);
            let m = u.cross(w).normalize_or_zero();
            room = room.min(m.dot(pu));
        }
        let scale = alt.min(room);
        if scale.is_nan() || scale <= 0.0 {
            continue;
        }
        let r = CLEARANCE * scale;
        let d_v = c.map(|q| angle(pu, q));
        let (k_near, d_near) =
            (0..3).map(|k| (k, d_v[k])).min_by(|x, y| x.1.total_cmp(&y.1)).unwrap_or((0, 1.0));
        let i_near = tg[k_near] as usize;
        if out[j] == fixed.pts[i_near] || d_near == 0.0 {
            taken[i_near] = true;
            continue;
        }
        if d_near < r && !taken[i_near] {
            let cand = fixed.pts[i_near];
            if star_ok(&out, j, cand) {
                out[j] = cand;
                taken[i_near] = true;
                continue;
            }
        }
        let mut delta = DVec3::ZERO;
        for k in 0..3 {
            let (e0, e1) = (fixed.pts[tg[k] as usize], fixed.pts[tg[(k + 1) % 3] as usize]);
            let d = n[k].dot(pu);
            if d < r && det3_sign(e0, e1, p) != 0 {
                // Always to the left of the arc from its lower to its higher vertex, so that
                // a run of vertices along one arc ends up on one side of it (no zigzag).
                if tg[k] < tg[(k + 1) % 3] {
                    delta += n[k] * (r - d.max(0.0));
                } else {
                    delta -= n[k] * (r + d.max(0.0));
                }
            }
            if d_v[k] < r {
                let away = (pu - c[k] * c[k].dot(pu)).normalize_or_zero();
                delta += away * (r - d_v[k]);
            }
        }
        if delta == DVec3::ZERO {
            continue;
        }
        for _ in 0..8 {
            let cand = pu + delta;
            if star_ok(&out, j, cand) {
                out[j] = cand;
                break;
            }
            delta *= 0.5;
        }
    }
    out
}

/// Compatible remeshing through the sphere maps, in its simplest form: the common mesh is A
/// itself, and every A vertex is carried to B through the maps (located exactly in B's map,
/// then placed by gnomonic barycentrics on B's face). Returns one B position per A vertex, so
/// `(A's triangles, A's positions)` and `(A's triangles, result)` are matching-topology keys.
///
/// Frame 0 is A bitwise; the last frame only *approximates* B (B's vertices and edges are
/// not in the common mesh, and straight A edges cut B's faces), far more compactly than
/// [`merge`].
pub fn resample(
    a: &Mesh,
    map_a: &SphereMap,
    b: &Mesh,
    map_b: &SphereMap,
) -> Result<Vec<DVec3>, MergeError> {
    if map_a.points.len() != a.vertex_count() {
        return Err(MergeError::MapMismatch { object: "A" });
    }
    if map_b.points.len() != b.vertex_count() || map_b.triangles.len() != b.face_count() {
        return Err(MergeError::MapMismatch { object: "B" });
    }
    let sb = Side::new(&map_b.points, &map_b.triangles, SphereSide::B);
    let mut f = 0usize;
    let mut out = Vec::with_capacity(map_a.points.len());
    for (i, &p) in map_a.points.iter().enumerate() {
        f = sb
            .locate(f, p)
            .ok_or_else(|| MergeError::Internal { what: format!("vertex {i} not located") })?;
        out.push(bary(sb.pts, sb.tris[f], p, &b.positions));
    }
    Ok(out)
}

/// Self-check of the output: every directed edge once, with its twin; χ = 2.
fn check_closed_surface(tris: &[[u32; 3]], nv: usize) -> Result<(), MergeError> {
    // Key (min, max, direction): a closed oriented surface has each undirected edge exactly
    // twice, once per direction.
    let mut d: Vec<(u32, u32, bool)> = Vec::with_capacity(tris.len() * 3);
    let mut used = vec![false; nv];
    for t in tris {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            d.push((a.min(b), a.max(b), a < b));
            used[a as usize] = true;
        }
    }
    d.sort_unstable();
    let ok = d.len().is_multiple_of(2)
        && d.chunks(2).all(|c| c[0].0 == c[1].0 && c[0].1 == c[1].1 && !c[0].2 && c[1].2)
        && d.chunks(2).zip(d.chunks(2).skip(1)).all(|(x, y)| (x[0].0, x[0].1) != (y[0].0, y[0].1));
    if !ok {
        return Err(MergeError::Internal {
            what: "merged mesh is not a closed oriented manifold".into(),
        });
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(MergeError::Internal { what: format!("merged vertex {v} is unused") });
    }
    let euler = nv as i64 - (d.len() / 2) as i64 + tris.len() as i64;
    if euler != 2 {
        return Err(MergeError::Internal {
            what: format!("merged mesh has Euler characteristic {euler}"),
        });
    }
    Ok(())
}

/// Merges the topologies of `a` and `b` through their sphere maps (see the module docs).
pub fn merge(
    a: &Mesh,
    map_a: &SphereMap,
    b: &Mesh,
    map_b: &SphereMap,
) -> Result<MergedMesh, MergeError> {
    if map_a.points.len() != a.vertex_count() || map_a.triangles.len() != a.face_count() {
        return Err(MergeError::MapMismatch { object: "A" });
    }
    if map_b.points.len() != b.vertex_count() || map_b.triangles.len() != b.face_count() {
        return Err(MergeError::MapMismatch { object: "B" });
    }
    // 0. General position: B against A, then A against B.
    let mut taken_a = vec![false; map_a.points.len()];
    let pts_b = {
        let sa = Side::new(&map_a.points, &map_a.triangles, SphereSide::A);
        separate(&sa, &map_b.points, &map_b.triangles, &mut taken_a)
    };
    let pts_a = {
        let mut taken_b = vec![false; pts_b.len()];
        let sb = Side::new(&pts_b, &map_b.triangles, SphereSide::B);
        separate(&sb, &map_a.points, &map_a.triangles, &mut taken_b)
    };
    let sa = Side::new(&pts_a, &map_a.triangles, SphereSide::A);
    let sb = Side::new(&pts_b, &map_b.triangles, SphereSide::B);
    let (na, nb) = (sa.pts.len(), sb.pts.len());
    // 1. Point location (walk from the previous vertex's face).
    let locate_all = |pts: &[DVec3], on: &Side<'_>| -> Result<Vec<u32>, MergeError> {
        let mut loc = Vec::with_capacity(pts.len());
        let mut f = 0usize;
        for (i, &p) in pts.iter().enumerate() {
            f = on
                .locate(f, p)
                .ok_or_else(|| MergeError::Internal { what: format!("vertex {i} not located") })?;
            loc.push(f as u32);
        }
        Ok(loc)
    };
    let loc_a = locate_all(sa.pts, &sb)?;
    let loc_b = locate_all(sb.pts, &sa)?;
    // 2. Tracing both ways.
    let cross_a = trace_all(&sa, &sb, &loc_a)?;
    let cross_b = trace_all(&sb, &sa, &loc_b)?;
    let mut xid: FastMap<(u32, u32), u32> = FastMap::default();
    let mut xs: Vec<(u32, u32)> = Vec::new();
    for (ea, list) in cross_a.iter().enumerate() {
        for &eb in list {
            xid.insert((ea as u32, eb), xs.len() as u32);
            xs.push((ea as u32, eb));
        }
    }
    let count_b: usize = cross_b.iter().map(Vec::len).sum();
    if count_b != xs.len() {
        return Err(MergeError::Internal {
            what: format!("A tracing found {} crossings, B tracing {count_b}", xs.len()),
        });
    }
    let mut order_b: Vec<Vec<u32>> = Vec::with_capacity(cross_b.len());
    for (eb, list) in cross_b.iter().enumerate() {
        let mut ids = Vec::with_capacity(list.len());
        for &ea in list {
            match xid.get(&(ea, eb as u32)) {
                Some(&x) => ids.push(x),
                None => {
                    return Err(MergeError::Internal {
                        what: format!(
                            "crossing of A edge {ea} and B edge {eb} found by one pass only"
                        ),
                    });
                }
            }
        }
        order_b.push(ids);
    }
    let order_a: Vec<Vec<u32>> = {
        let mut o = Vec::with_capacity(cross_a.len());
        let mut k = 0u32;
        for list in &cross_a {
            o.push((k..k + list.len() as u32).collect());
            k += list.len() as u32;
        }
        o
    };
    let nx = xs.len();
    let nv = na + nb + nx;
    let xv = |x: u32| (na + nb) as u32 + x;
    // Position of each crossing within its A and B edge lists.
    let mut pos_in_a = vec![0u32; nx];
    let mut pos_in_b = vec![0u32; nx];
    let mut eb_of = vec![0u32; nx];
    for list in &order_a {
        for (k, &x) in list.iter().enumerate() {
            pos_in_a[x as usize] = k as u32;
        }
    }
    for (eb, list) in order_b.iter().enumerate() {
        for (k, &x) in list.iter().enumerate() {
            pos_in_b[x as usize] = k as u32;
            eb_of[x as usize] = eb as u32;
        }
    }
    // 3. Rotation system.
    let first_along =
        |order: &[Vec<u32>], edges: &[[u32; 2]], e: u32, from: u32, offset: u32| -> u32 {
            let [lo, hi] = edges[e as usize];
            let list = &order[e as usize];
            if list.is_empty() {
                return offset + if from == lo { hi } else { lo };
            }
            if from == lo { xv(list[0]) } else { xv(*list.last().expect("non-empty")) }
        };
    let mut rot: Vec<Vec<u32>> = Vec::with_capacity(nv);
    for v in 0..na as u32 {
        rot.push(
            sa.rings[v as usize]
                .iter()
                .map(|&w| first_along(&order_a, &sa.edges, sa.edge(v, w), v, 0))
                .collect(),
        );
    }
    for v in 0..nb as u32 {
        rot.push(
            sb.rings[v as usize]
                .iter()
                .map(|&w| first_along(&order_b, &sb.edges, sb.edge(v, w), v, na as u32))
                .collect(),
        );
    }
    for x in 0..nx {
        let (ea, _) = xs[x];
        let eb = eb_of[x];
        let [a0, a1] = sa.edges[ea as usize];
        let [b0, b1] = sb.edges[eb as usize];
        let la = &order_a[ea as usize];
        let lb = &order_b[eb as usize];
        let (ka, kb) = (pos_in_a[x] as usize, pos_in_b[x] as usize);
        let prev_a = if ka == 0 { a0 } else { xv(la[ka - 1]) };
        let next_a = if ka + 1 == la.len() { a1 } else { xv(la[ka + 1]) };
        let prev_b = if kb == 0 { na as u32 + b0 } else { xv(lb[kb - 1]) };
        let next_b = if kb + 1 == lb.len() { na as u32 + b1 } else { xv(lb[kb + 1]) };
        let s = side_of_arc_sos(
            SphereSide::A,
            sa.pts[a0 as usize],
            sa.pts[a1 as usize],
            sb.pts[b0 as usize],
        );
        rot.push(if s < 0 {
            vec![next_a, next_b, prev_a, prev_b]
        } else {
            vec![next_a, prev_b, prev_a, next_b]
        });
    }
    // 4. Faces as orbits of next(u→v) = v→(neighbour of v before u).
    let mut he_off = vec![0usize; nv + 1];
    for v in 0..nv {
        he_off[v + 1] = he_off[v] + rot[v].len();
    }
    let nhe = he_off[nv];
    let mut visited = vec![false; nhe];
    let mut cells: Vec<Vec<u32>> = Vec::new();
    for v in 0..nv {
        for k in 0..rot[v].len() {
            let h0 = he_off[v] + k;
            if visited[h0] {
                continue;
            }
            let mut cell = Vec::new();
            let (mut u, mut kk) = (v, k);
            loop {
                let h = he_off[u] + kk;
                if visited[h] {
                    break;
                }
                visited[h] = true;
                cell.push(u as u32);
                let w = rot[u][kk] as usize;
                let Some(iu) = rot[w].iter().position(|&z| z as usize == u) else {
                    return Err(MergeError::Internal {
                        what: format!("rotation system not symmetric at {w}"),
                    });
                };
                let d = rot[w].len();
                kk = (iu + d - 1) % d;
                u = w;
                if cell.len() > nhe {
                    return Err(MergeError::Internal { what: "face orbit does not close".into() });
                }
            }
            cells.push(cell);
        }
    }
    let euler = nv as i64 - (nhe / 2) as i64 + cells.len() as i64;
    if euler != 2 {
        return Err(MergeError::Internal { what: format!("overlay Euler characteristic {euler}") });
    }
    // 5. Map back.
    let mut pa = vec![DVec3::ZERO; nv];
    let mut pb = vec![DVec3::ZERO; nv];
    let mut prov = Vec::with_capacity(nv);
    for v in 0..na {
        pa[v] = a.positions[v];
        pb[v] = bary(sb.pts, sb.tris[loc_a[v] as usize], sa.pts[v], &b.positions);
        prov.push(Provenance::A(v as u32));
    }
    for v in 0..nb {
        pb[na + v] = b.positions[v];
        pa[na + v] = bary(sa.pts, sa.tris[loc_b[v] as usize], sb.pts[v], &a.positions);
        prov.push(Provenance::B(v as u32));
    }
    let mut t_of = vec![0.0f64; nx];
    let mut u_of = vec![0.0f64; nx];
    for (ea, list) in order_a.iter().enumerate() {
        let [a0, a1] = sa.edges[ea];
        let mut ts: Vec<f64> = list
            .iter()
            .map(|&x| {
                let [b0, b1] = sb.edges[eb_of[x as usize] as usize];
                chord_param(
                    sb.pts[b0 as usize],
                    sb.pts[b1 as usize],
                    sa.pts[a0 as usize],
                    sa.pts[a1 as usize],
                )
            })
            .collect();
        monotone(&mut ts);
        for (k, &x) in list.iter().enumerate() {
            t_of[x as usize] = ts[k];
        }
    }
    for (eb, list) in order_b.iter().enumerate() {
        let [b0, b1] = sb.edges[eb];
        let mut us: Vec<f64> = list
            .iter()
            .map(|&x| {
                let [a0, a1] = sa.edges[xs[x as usize].0 as usize];
                chord_param(
                    sa.pts[a0 as usize],
                    sa.pts[a1 as usize],
                    sb.pts[b0 as usize],
                    sb.pts[b1 as usize],
                )
            })
            .collect();
        monotone(&mut us);
        for (k, &x) in list.iter().enumerate() {
            u_of[x as usize] = us[k];
        }
    }
    for x in 0..nx {
        let [a0, a1] = sa.edges[xs[x].0 as usize];
        let [b0, b1] = sb.edges[eb_of[x] as usize];
        let i = na + nb + x;
        pa[i] = a.positions[a0 as usize].lerp(a.positions[a1 as usize], t_of[x]);
        pb[i] = b.positions[b0 as usize].lerp(b.positions[b1 as usize], u_of[x]);
        prov.push(Provenance::Crossing { edge_a: [a0, a1], edge_b: [b0, b1] });
    }
    // 6. Merge vertices at zero distance on both objects.
    let diag = a.aabb().diagonal().max(b.aabb().diagonal());
    let tol = 1e-13 * diag;
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    // Group members: whether it holds an A / B original vertex.
    let mut has_a: Vec<Option<u32>> = (0..nv).map(|v| (v < na).then_some(v as u32)).collect();
    let mut has_b: Vec<Option<u32>> =
        (0..nv).map(|v| (v >= na && v < na + nb).then(|| (v - na) as u32)).collect();
    for v in 0..nv {
        for &w in &rot[v] {
            let w = w as usize;
            if w <= v || pa[v].distance(pa[w]) > tol || pb[v].distance(pb[w]) > tol {
                continue;
            }
            let (rv, rw) = (find(&mut parent, v as u32), find(&mut parent, w as u32));
            if rv == rw {
                continue;
            }
            let (ra, rb) = (rv as usize, rw as usize);
            if (has_a[ra].is_some() && has_a[rb].is_some())
                || (has_b[ra].is_some() && has_b[rb].is_some())
            {
                continue;
            }
            parent[rb] = rv;
            has_a[ra] = has_a[ra].or(has_a[rb]);
            has_b[ra] = has_b[ra].or(has_b[rb]);
        }
    }
    // Representative positions: A's original A position and B's original B position.
    let mut nx_dropped = 0usize;
    let mut new_id = vec![u32::MAX; nv];
    let mut out_pa = Vec::new();
    let mut out_pb = Vec::new();
    let mut out_prov = Vec::new();
    for v in 0..nv {
        let r = find(&mut parent, v as u32) as usize;
        if r != v {
            continue;
        }
        new_id[v] = out_pa.len() as u32;
        let (qa, qb, pr) = match (has_a[r], has_b[r]) {
            (Some(ia), Some(ib)) => {
                (a.positions[ia as usize], b.positions[ib as usize], Provenance::Both(ia, ib))
            }
            (Some(ia), None) => (a.positions[ia as usize], pb[ia as usize], Provenance::A(ia)),
            (None, Some(ib)) => (pa[na + ib as usize], b.positions[ib as usize], Provenance::B(ib)),
            (None, None) => (pa[v], pb[v], prov[v]),
        };
        out_pa.push(qa);
        out_pb.push(qb);
        out_prov.push(pr);
    }
    for v in 0..nv {
        let r = find(&mut parent, v as u32) as usize;
        new_id[v] = new_id[r];
    }
    // 6b. Crossings of identical arcs (an A edge whose two ends became the two ends of a B
    // edge: A × A, shared edges of CAD blocks) exist only symbolically: such a crossing lies on
    // the straight side between its two merged ends in both of its cells, so it is dropped
    // from the cells (they stay convex) and from the output, when every cell holding it has
    // those two ends as its neighbours.
    let mut cells: Vec<Vec<u32>> = cells
        .iter()
        .map(|cell| {
            let mut c: Vec<u32> = cell.iter().map(|&v| new_id[v as usize]).collect();
            c.dedup();
            while c.len() > 1 && c.first() == c.last() {
                c.pop();
            }
            c
        })
        .collect();
    let n_out = out_pa.len();
    // For each output vertex that is such a crossing: its two merged ends; `None` otherwise.
    let mut fake_ends: Vec<Option<[u32; 2]>> = vec![None; n_out];
    for x in 0..nx {
        let [a0, a1] = sa.edges[xs[x].0 as usize];
        let [b0, b1] = sb.edges[eb_of[x] as usize];
        let (s0, s1) = (new_id[a0 as usize], new_id[a1 as usize]);
        let (t0, t1) = (new_id[na + b0 as usize], new_id[na + b1 as usize]);
        let me = new_id[na + nb + x];
        if s0 != s1 && me != s0 && me != s1 && ((s0, s1) == (t0, t1) || (s0, s1) == (t1, t0)) {
            fake_ends[me as usize] = Some([s0, s1]);
        }
    }
    if fake_ends.iter().any(Option::is_some) {
        let mut removable: Vec<bool> = fake_ends.iter().map(Option::is_some).collect();
        for c in &cells {
            let m = c.len();
            if m < 3 {
                continue; // a digon between the two copies of the arc: dropped below
            }
            for (i, &v) in c.iter().enumerate() {
                if let Some([s0, s1]) = fake_ends[v as usize] {
                    let (p, q) = (c[(i + m - 1) % m], c[(i + 1) % m]);
                    if m < 4 || !((p, q) == (s0, s1) || (p, q) == (s1, s0)) {
                        removable[v as usize] = false;
                    }
                }
            }
        }
        if removable.iter().any(|&r| r) {
            for c in &mut cells {
                c.retain(|&v| !removable[v as usize]);
            }
            let mut renum = vec![u32::MAX; n_out];
            let mut k = 0u32;
            for v in 0..n_out {
                if !removable[v] {
                    renum[v] = k;
                    out_pa[k as usize] = out_pa[v];
                    out_pb[k as usize] = out_pb[v];
                    out_prov[k as usize] = out_prov[v];
                    k += 1;
                }
            }
            out_pa.truncate(k as usize);
            out_pb.truncate(k as usize);
            out_prov.truncate(k as usize);
            for c in &mut cells {
                for v in c.iter_mut() {
                    *v = renum[*v as usize];
                }
            }
            nx_dropped = removable.iter().filter(|&&r| r).count();
        }
    }
    // 7. Triangulate the cells (after merging), the worst triangle as good as possible.
    let mut tris = Vec::with_capacity(2 * nv);
    for c in &mut cells {
        if c.len() < 3 {
            continue;
        }
        // Drop spikes (…, x, y, x, …) left by merged vertices.
        let mut changed = true;
        while changed && c.len() >= 3 {
            changed = false;
            let m = c.len();
            for i in 0..m {
                if c[i] == c[(i + 2) % m] {
                    let j = (i + 1) % m;
                    let k = (i + 2) % m;
                    let (hi, lo) = (j.max(k), j.min(k));
                    c.remove(hi);
                    c.remove(lo);
                    changed = true;
                    break;
                }
            }
        }
        if c.len() < 3 {
            continue;
        }
        triangulate_cell(c, &out_pa, &out_pb, &mut tris);
    }
    // 8. Relax the free positions: an A vertex's position on B may move within the plane of
    // the B face holding it, a B vertex's position on A likewise, and a crossing may slide
    // along its A edge (on A) and its B edge (on B). A move towards the neighbours' average
    // is kept only if no incident triangle flips and the smallest incident area grows.
    // Original positions never move, so both ends keep their exact surfaces.
    let constraint = |v: usize, on_a: bool| -> Constraint {
        match (out_prov[v], on_a) {
            (Provenance::A(i), false) => {
                Constraint::Plane(plane_normal(sb.tris[loc_a[i as usize] as usize], &b.positions))
            }
            (Provenance::B(j), true) => {
                Constraint::Plane(plane_normal(sa.tris[loc_b[j as usize] as usize], &a.positions))
            }
            (Provenance::Crossing { edge_a, .. }, true) => Constraint::Line(
                (a.positions[edge_a[1] as usize] - a.positions[edge_a[0] as usize])
                    .normalize_or_zero(),
            ),
            (Provenance::Crossing { edge_b, .. }, false) => Constraint::Line(
                (b.positions[edge_b[1] as usize] - b.positions[edge_b[0] as usize])
                    .normalize_or_zero(),
            ),
            _ => Constraint::Fixed,
        }
    };
    relax(&tris, &mut out_pa, |v| constraint(v, true));
    relax(&tris, &mut out_pb, |v| constraint(v, false));
    // Output order (module docs, item 8): each triangle starts at its best-conditioned corner.
    for t in &mut tris {
        *t = best_first_corner(*t, &out_pa, &out_pb);
    }
    let merged = MergedMesh {
        triangles: tris,
        positions_a: out_pa,
        positions_b: out_pb,
        provenance: out_prov,
        crossings: nx - nx_dropped,
    };
    check_closed_surface(&merged.triangles, merged.positions_a.len())?;
    Ok(merged)
}

/// `sin²` of the angle of triangle `t` at its first corner on positions `p` (`0` when an edge
/// there has zero length).
fn first_corner_sin2(t: [u32; 3], p: &[DVec3]) -> f64 {
    let [a, b, c] = t.map(|i| p[i as usize]);
    let (u, w) = (b - a, c - a);
    let d = u.length_squared() * w.length_squared();
    if d > 0.0 { u.cross(w).length_squared() / d } else { 0.0 }
}

/// Output order of [`merge`] (module docs, item 8): the rotation of `t` (same orientation)
/// whose first corner has the largest `sin²` of its angle, taken as the smaller over both
/// objects (ties: the earliest rotation). Computations based at the first corner — face normals `(b − a) × (c − a)`,
/// barycentric coordinates and closest points from the Gram determinant `|u|²|w|² − (u·w)²`
/// of the two edges there (libigl's point–triangle distance, used by the checker) — have a
/// relative error of about `1e-16 / sin²θ` of that corner. A needle of the overlay (two long
/// edges, one short) started at its sharp tip made libigl place the closest point of a sample
/// `2.3e-10 × diagonal` away from the sample inside it (dumbbell × `icosphere_l3` with
/// landmarks; the merged surface itself was within `1e-14 × diagonal` of A, checked with
/// rational arithmetic); started at a short-edge corner, `2e-16`.
fn best_first_corner(t: [u32; 3], pa: &[DVec3], pb: &[DVec3]) -> [u32; 3] {
    let rots = [t, [t[1], t[2], t[0]], [t[2], t[0], t[1]]];
    let score = |r: [u32; 3]| first_corner_sin2(r, pa).min(first_corner_sin2(r, pb));
    let mut best = rots[0];
    let mut best_s = score(best);
    for &r in &rots[1..] {
        let s = score(r);
        if s > best_s {
            best = r;
            best_s = s;
        }
    }
    best
}

/// A vertex's ring of neighbours from its wedges `(x, y)` (one per face `(v, x, y)`), in
/// order: from the first wedge's `x`, each next neighbour is the `y` of the wedge starting at
/// the current one (back to the first where none does). Yields one neighbour per wedge.
pub(crate) fn ring_of_wedges(w: &[(u32, u32)]) -> impl Iterator<Item = u32> + '_ {
    let first = w.first().map_or(0, |x| x.0);
    let mut cur = first;
    (0..w.len()).map(move |_| {
        let v = cur;
        cur = w.iter().find(|x| x.0 == cur).map_or(first, |x| x.1);
        v
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closest point of `q` on the plane of triangle `t` by the Gram-determinant barycentrics
    /// of its first corner (Ericson's formula, as in libigl's point–triangle distance).
    fn gram_projection(t: [u32; 3], p: &[DVec3], q: DVec3) -> DVec3 {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let (u, w, r) = (b - a, c - a, q - a);
        let (uu, uw, ww, ur, wr) = (u.dot(u), u.dot(w), w.dot(w), u.dot(r), w.dot(r));
        let den = uu * ww - uw * uw;
        let s = (ww * ur - uw * wr) / den;
        let v = (uu * wr - uw * ur) / den;
        a + u * s + w * v
    }

    /// A needle (length 1, width 1e-6) in a tilted plane: the chosen first corner is an end of
    /// its short edge on both objects, the orientation is kept, and a first-corner projection
    /// of a point inside it is then exact to 1e-15 — from the sharp tip it is off by far more.
    #[test]
    fn best_first_corner_starts_needles_at_a_short_edge() {
        let frame = geom::DQuat::from_axis_angle(DVec3::new(0.3, 0.9, -0.2).normalize(), 0.7);
        let pts = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, -0.5e-6, 0.0),
            DVec3::new(1.0, 0.5e-6, 0.0),
        ]
        .map(|v| frame * (v + DVec3::new(0.37, 0.21, 0.0)));
        let pb = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let t = best_first_corner([0, 1, 2], &pts, &pb);
        assert!(t == [1, 2, 0] || t == [2, 0, 1], "{t:?}");
        let q = frame * (DVec3::new(0.75, 0.1e-6, 0.0) + DVec3::new(0.37, 0.21, 0.0));
        let good = gram_projection(t, &pts, q).distance(q);
        let tip = gram_projection([0, 1, 2], &pts, q).distance(q);
        assert!(good < 1e-15, "{good:e}");
        assert!(tip > 1e-12, "{tip:e}");
        // A right triangle starts at its right angle.
        assert_eq!(best_first_corner([0, 1, 2], &pb, &pb), [0, 1, 2]);
    }
}
