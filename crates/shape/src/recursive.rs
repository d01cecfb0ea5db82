//! Recursive subdivision (§4.4.5; Parent 1992): compatible meshes by splitting both objects
//! along corresponding paths until every piece is a single triangle on both.
//!
//! Algorithm, as in the chapter:
//!
//! 1. **Front and back meshes.** Shortest paths (Dijkstra on edge lengths) join the topmost,
//!    rightmost, bottommost and leftmost vertices (or the user's landmarks, in their order),
//!    each avoiding the vertices already used, into one closed path that splits the object
//!    into two discs. When the extreme vertices are not distinct or the paths would touch,
//!    the closed path is the boundary of the face holding the topmost vertex (that face is
//!    one disc, the rest the other).
//! 2. **Boundary association** by normalized distance (Fig. 4.41): each section of a path is
//!    measured along its own object; every vertex of the path with fewer vertices is matched,
//!    in order, to one of the other path at the closest normalized distance (dynamic
//!    programming), and each unmatched vertex gets a new partner on the edge between its
//!    matched neighbours, at its fraction of normalized distance: new vertices are spread
//!    along the whole path, not stacked onto one edge. New vertices split an edge of the
//!    object ("these vertices must be added to the original object definition"). Interior
//!    paths are made chordless (no edge of the piece joins two of their non-consecutive
//!    vertices), since on the other object they may become one straight line.
//! 3. **Recursive splitting.** A pair of associated discs is split along a path between two
//!    boundary vertices, with existing edges on both objects where possible: pairs halfway
//!    around are tried first (the chapter's order), and of these the split that divides both
//!    discs in the same proportion (of interior vertices, or of input faces for a disc
//!    without any) is taken, so that neither object runs out of interior vertices while the
//!    other still has faces to split, which would force crossings. Paths run along edges of
//!    the *input* where they can ("clean": they cut no input face), always on the coarser
//!    object: its pieces then stay unions of whole input faces and end as single flat
//!    faces (step 4), and the edges that splits add inside an input face never need a
//!    partner. A disc without interior vertices is split along its input edges, creases
//!    (edges between faces in different planes) first, so that its pieces become flat.
//!    Where one object has no path between the two ends (an end whose faces have only
//!    boundary vertices), an *escape* path crosses interior edges at their midpoints, as few
//!    as possible (the chapter's "trickiest part"); the last resort splits every edge
//!    crossed by a shortest walk of faces, or a single triangle at its centroid. The two
//!    paths are then associated as in step 2 and both discs are divided along them. The
//!    recursion ends when both discs are single triangles, or at a **flat piece**:
//! 4. **Flat pieces.** When one disc is a flat, convex polygon without interior vertices (a
//!    face of the coarser object, or coplanar faces of a CAD mesh), the other disc is mapped
//!    into it by Tutte's barycentric embedding with the boundary fixed, and its own triangles
//!    are the output: its vertices need no partners on the coarser object, which keeps the
//!    result near `V_A + V_B` instead of growing with the overlay of fans. Where Tutte's map
//!    would crowd triangles (long discs), the disc is first cut along a shortest interior
//!    path placed on the straight chord between its ends, the chord chosen so both sides keep
//!    the same density of vertices. Two discs without interior vertices and no flat one are
//!    overlaid combinatorially, with the input edges only where that keeps every cell inside
//!    one input face of each object (checked: the cells must cover both discs by area, with
//!    no triangle below the size floor), else with every edge.
//!
//!    Where a flat piece cannot take its partner, Steiner points fix it first: the partner's
//!    edges joining two points of one straight side (a *flap* would be degenerate) and, when
//!    it has no interior vertex, the diagonals of its triangles that come out too small are
//!    split at their midpoints, and Tutte's embedding places the new vertices inside. A flat
//!    piece that is not convex (a face cut by paths that turn inside it) is first cut at its
//!    reflex corners. Two discs without interior vertices, one of them spanning several flat
//!    regions, are cut along that one's creases (the partner gets a new path, one vertex per
//!    crossing) when that crosses less than their overlay: the overlay would also cross the
//!    diagonals inside flat regions. These cuts stop once the work meshes hold four times the
//!    input vertices, and an overlay above a cap on its crossings is refused
//!    ([`RecursiveError::TooLarge`]); then (or on an internal failure) the recursion is run
//!    again with overlays only.
//!
//! Every new vertex lies on an edge or inside a face of the object (or inside a flat piece of
//! it), and every new face inside an old one, so frame 0 is exactly A (original vertices
//! bitwise, the surface unchanged up to the rounding of the split points) and the last frame
//! exactly B, with no flipped triangle. No sphere map is needed: the correspondence is
//! combinatorial, and exact `orient2d` only certifies the triangles mapped into flat pieces.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

use geom::{DVec2, DVec3, Mesh};

use crate::input::{InputError, check_closed_genus0};
use crate::merge::{MergedMesh, Provenance};

/// Maps and sets keyed by vertex and face numbers, with [`FastHasher`].
type HashMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<FastHasher>>;
type HashSet<K> = std::collections::HashSet<K, BuildHasherDefault<FastHasher>>;

/// A multiplicative hash for small integer keys (the Fx hash): the edge and vertex lookups
/// dominate the run time, and `SipHash`'s resistance to chosen keys is not needed here. Fixed,
/// so any iteration order is also the same every run.
#[derive(Default)]
struct FastHasher(u64);

impl Hasher for FastHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Why recursive subdivision failed.
#[derive(Clone, Debug, PartialEq)]
pub enum RecursiveError {
    /// An input is not a closed genus-0 triangle mesh.
    Input {
        /// `"A"` or `"B"`.
        object: &'static str,
        /// The problem.
        error: InputError,
    },
    /// A landmark index is out of range, repeated, or there are fewer than 3 of them.
    Landmark {
        /// Index of the landmark pair.
        pair: usize,
        /// The problem.
        what: String,
    },
    /// The landmark paths of the first split cannot be made disjoint on one object.
    LandmarkPaths {
        /// `"A"` or `"B"`.
        object: &'static str,
        /// The landmark pair at the start of the failing path.
        from: usize,
    },
    /// The objects split so differently that the overlay of two pieces would cross more than
    /// `limit` times (64 × (`V_A` + `V_B`)), more than the memory of a common mesh of that size
    /// allows; the sphere method handles such pairs.
    TooLarge {
        /// The crossings the overlay would need.
        crossings: usize,
        /// The limit.
        limit: usize,
    },
    /// The result does not reproduce one object exactly (a triangle of zero area at that end,
    /// or a surface area or volume that differs from the object's: a fold or a gap). It is
    /// refused rather than returned; the sphere method handles such pairs.
    InexactEnd {
        /// `"A"` or `"B"`.
        object: &'static str,
        /// What differs.
        what: String,
    },
    /// An internal invariant failed (a bug: please report the meshes).
    Internal {
        /// What failed.
        what: String,
    },
}

impl fmt::Display for RecursiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecursiveError::Input { object, error } => write!(f, "object {object}: {error}"),
            RecursiveError::Landmark { pair, what } => write!(f, "landmark pair {pair}: {what}"),
            RecursiveError::LandmarkPaths { object, from } => write!(
                f,
                "object {object}: no path from landmark pair {from} to the next one that avoids the other landmark paths"
            ),
            RecursiveError::TooLarge { crossings, limit } => write!(
                f,
                "recursive subdivision would overlay two pieces with {crossings} crossings (more than {limit}); use the sphere method for this pair"
            ),
            RecursiveError::InexactEnd { object, what } => write!(
                f,
                "recursive subdivision did not reproduce object {object} exactly ({what}); use the sphere method for this pair"
            ),
            RecursiveError::Internal { what } => {
                write!(
                    f,
                    "internal error in recursive subdivision ({what}); please report the meshes"
                )
            }
        }
    }
}

impl std::error::Error for RecursiveError {}

fn internal(what: impl Into<String>) -> RecursiveError {
    RecursiveError::Internal { what: what.into() }
}

/// One object being refined: positions and faces, with a directed-edge → face map.
struct Work {
    pos: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    he: HashMap<(u32, u32), u32>,
    originals: usize,
    /// The input face each face lies in, and how many faces each input face is split into.
    orig: Vec<u32>,
    parts: Vec<u32>,
}

impl Work {
    fn new(mesh: &Mesh) -> Work {
        let tris = mesh.triangles();
        let mut he = HashMap::with_capacity_and_hasher(tris.len() * 3, Default::default());
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                he.insert((t[k], t[(k + 1) % 3]), f as u32);
            }
        }
        let faces = tris.len();
        Work {
            pos: mesh.positions.clone(),
            tris,
            he,
            originals: mesh.vertex_count(),
            orig: (0..faces as u32).collect(),
            parts: vec![1; faces],
        }
    }

    fn set_face(&mut self, f: u32, t: [u32; 3]) {
        for k in 0..3 {
            self.he.insert((t[k], t[(k + 1) % 3]), f);
        }
        if (f as usize) < self.tris.len() {
            self.tris[f as usize] = t;
        } else {
            self.tris.push(t);
        }
    }

    /// Splits edge `u v` at `at` (a point of the segment); both faces are split in two.
    fn split_edge_at(&mut self, u: u32, v: u32, at: DVec3) -> Result<u32, RecursiveError> {
        let (Some(&f), Some(&g)) = (self.he.get(&(u, v)), self.he.get(&(v, u))) else {
            return Err(internal(format!("edge ({u}, {v}) to split does not exist")));
        };
        let p = self.pos.len() as u32;
        self.pos.push(at);
        let w = third(self.tris[f as usize], u, v);
        let x = third(self.tris[g as usize], v, u);
        self.he.remove(&(u, v));
        self.he.remove(&(v, u));
        let n = self.tris.len() as u32;
        self.set_face(f, [u, p, w]);
        self.set_face(n, [p, v, w]);
        self.set_face(g, [v, p, x]);
        self.set_face(n + 1, [p, u, x]);
        for h in [f, g] {
            let o = self.orig[h as usize];
            self.orig.push(o);
            self.parts[o as usize] += 1;
        }
        Ok(p)
    }

    /// Splits face `f` at its centroid into three.
    fn split_face(&mut self, f: u32) -> u32 {
        let [a, b, c] = self.tris[f as usize];
        let p = self.pos.len() as u32;
        let centroid = (self.pos[a as usize] + self.pos[b as usize] + self.pos[c as usize]) / 3.0;
        self.pos.push(centroid);
        let n = self.tris.len() as u32;
        self.set_face(f, [a, b, p]);
        self.set_face(n, [b, c, p]);
        self.set_face(n + 1, [c, a, p]);
        let o = self.orig[f as usize];
        self.orig.extend([o, o]);
        self.parts[o as usize] += 2;
        p
    }

    /// The number of input faces covered by `faces` (each split face counts its share).
    fn mass(&self, faces: &[u32]) -> f64 {
        faces.iter().map(|&f| 1.0 / f64::from(self.parts[self.orig[f as usize] as usize])).sum()
    }

    /// Whether edge `u v` lies on an edge of the input (its two faces lie in different input
    /// faces), rather than inside an input face (the edges made by splits).
    fn original_edge(&self, u: u32, v: u32) -> bool {
        match (self.he.get(&(u, v)), self.he.get(&(v, u))) {
            (Some(&f), Some(&g)) => self.orig[f as usize] != self.orig[g as usize],
            _ => false,
        }
    }

    fn length(&self, u: u32, v: u32) -> f64 {
        self.pos[u as usize].distance(self.pos[v as usize])
    }

    /// Faces of the disc on the left of the closed `cycle`.
    fn disc(&self, cycle: &[u32]) -> Result<Vec<u32>, RecursiveError> {
        let n = cycle.len();
        let wall: HashSet<(u32, u32)> = (0..n)
            .map(|k| {
                let (a, b) = (cycle[k], cycle[(k + 1) % n]);
                (a.min(b), a.max(b))
            })
            .collect();
        let &start = self
            .he
            .get(&(cycle[0], cycle[1 % n]))
            .ok_or_else(|| internal("a boundary edge of a piece does not exist"))?;
        let mut seen = [start].into_iter().collect::<HashSet<_>>();
        let mut queue = VecDeque::from([start]);
        let mut out = Vec::new();
        while let Some(f) = queue.pop_front() {
            out.push(f);
            let t = self.tris[f as usize];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if wall.contains(&(a.min(b), a.max(b))) {
                    continue;
                }
                if let Some(&g) = self.he.get(&(b, a))
                    && seen.insert(g)
                {
                    queue.push_back(g);
                }
            }
        }
        out.sort_unstable();
        Ok(out)
    }
}

fn third(t: [u32; 3], u: u32, v: u32) -> u32 {
    t.into_iter().find(|&w| w != u && w != v).unwrap_or(u)
}

/// Shortest path from `from` to `to` by Dijkstra on edge lengths, through vertices allowed by
/// `ok` (the ends are always allowed), over the edges listed in `adj`.
fn dijkstra(
    w: &Work,
    adj: &HashMap<u32, Vec<u32>>,
    from: u32,
    to: u32,
    forbid_direct: bool,
    ok: impl Fn(u32) -> bool,
    edge_ok: impl Fn(u32, u32) -> bool,
) -> Option<Vec<u32>> {
    shortest_path(from, to, |v, d, next| {
        for &u in adj.get(&v).map_or(&[][..], |x| x.as_slice()) {
            if (u != to && !ok(u)) || (forbid_direct && v == from && u == to) || !edge_ok(v, u) {
                continue;
            }
            // Edges inside flat regions cost double: paths keep to creases where they can,
            // so that flat faces stay whole and convex (flat pieces, see the module docs).
            next.push((u, d + w.length(v, u) * if crease(w, v, u) { 1.0 } else { 2.0 }));
        }
    })
}

/// Dijkstra from `start` to `goal`: `next(x, d, out)` pushes each neighbour of `x` with its
/// distance through `x` (`x` at distance `d`). Ties go to the smaller node, so the path is the
/// same every run.
fn shortest_path<N: Copy + Ord + std::hash::Hash>(
    start: N,
    goal: N,
    mut next: impl FnMut(N, f64, &mut Vec<(N, f64)>),
) -> Option<Vec<N>> {
    #[derive(PartialEq)]
    struct Item<N>(f64, N);
    impl<N: Ord> Eq for Item<N> {}
    impl<N: Ord> PartialOrd for Item<N> {
        fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
            Some(self.cmp(o))
        }
    }
    impl<N: Ord> Ord for Item<N> {
        fn cmp(&self, o: &Self) -> Ordering {
            o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
        }
    }
    let mut dist: HashMap<N, (f64, N)> = [(start, (0.0, start))].into_iter().collect();
    let mut heap = BinaryHeap::from([Item(0.0, start)]);
    let mut out = Vec::new();
    while let Some(Item(d, x)) = heap.pop() {
        if x == goal {
            let mut path = vec![goal];
            let mut cur = goal;
            while cur != start {
                cur = dist[&cur].1;
                path.push(cur);
            }
            path.reverse();
            return Some(path);
        }
        if dist.get(&x).is_some_and(|e| e.0 < d) {
            continue;
        }
        out.clear();
        next(x, d, &mut out);
        for &(y, nd) in &out {
            if dist.get(&y).is_none_or(|e| nd < e.0) {
                dist.insert(y, (nd, x));
                heap.push(Item(nd, y));
            }
        }
    }
    None
}

fn adjacency_of(w: &Work, faces: &[u32]) -> HashMap<u32, Vec<u32>> {
    let mut adj: HashMap<u32, Vec<u32>> = HashMap::default();
    for &f in faces {
        let t = w.tris[f as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            adj.entry(a).or_default().push(b);
            adj.entry(b).or_default().push(a);
        }
    }
    for l in adj.values_mut() {
        l.sort_unstable();
        l.dedup();
    }
    adj
}

/// Normalized distances along a path.
fn normalized(w: &Work, path: &[u32]) -> Vec<f64> {
    let mut s = vec![0.0];
    for k in 1..path.len() {
        s.push(s[k - 1] + w.length(path[k - 1], path[k]));
    }
    let total = *s.last().unwrap_or(&0.0);
    if total > 0.0 {
        for x in &mut s {
            *x /= total;
        }
    } else {
        let n = (path.len().max(2) - 1) as f64;
        for (k, x) in s.iter_mut().enumerate() {
            *x = k as f64 / n;
        }
    }
    s
}

/// Fig. 4.41: associates two paths with the same ends by normalized distance. Every interior
/// vertex of the shorter path is matched to one of the longer path, in order, minimising the
/// total difference of normalized distances (dynamic programming); each unmatched vertex of
/// the longer path gets a new partner on the shorter path, on the edge between the two
/// matched neighbours, at the same fraction of normalized distance between them (averaged
/// with even spacing on that edge, so that crowded vertices do not make slivers). The new
/// vertices are thus spread along the whole path in proportion to arc length, and every
/// common vertex of the path keeps at least one vertex of an object.
fn equalize(
    wa: &mut Work,
    pa: &mut Vec<u32>,
    wb: &mut Work,
    pb: &mut Vec<u32>,
) -> Result<(), RecursiveError> {
    let (w, short, long) = match pa.len().cmp(&pb.len()) {
        Ordering::Equal => return Ok(()),
        Ordering::Less => (wa, pa, normalized(wb, pb)),
        Ordering::Greater => (wb, pb, normalized(wa, pa)),
    };
    let s_short = normalized(w, short);
    let (x, y) = (&long[1..long.len() - 1], &s_short[1..s_short.len() - 1]);
    let (p, q) = (x.len(), y.len());
    // match_of[j] = index in `long` of the partner of short[j].
    let mut match_of = vec![0usize; s_short.len()];
    match_of[s_short.len() - 1] = long.len() - 1;
    if (p + 1) * (q + 1) <= 1 << 22 {
        // cost[i][j]: best matching of the first j of y into the first i of x (q ≤ p).
        let width = q + 1;
        let mut cost = vec![f64::INFINITY; (p + 1) * width];
        let mut take = vec![false; (p + 1) * width];
        for i in 0..=p {
            cost[i * width] = 0.0;
        }
        for i in 1..=p {
            for j in 1..=q.min(i) {
                let skip = cost[(i - 1) * width + j];
                let matched = cost[(i - 1) * width + j - 1] + (x[i - 1] - y[j - 1]).abs();
                if matched <= skip {
                    cost[i * width + j] = matched;
                    take[i * width + j] = true;
                } else {
                    cost[i * width + j] = skip;
                }
            }
        }
        let (mut i, mut j) = (p, q);
        while j > 0 {
            if take[i * width + j] {
                match_of[j] = i;
                j -= 1;
            }
            i -= 1;
        }
    } else {
        // Long paths (the table would not fit in memory): each vertex of the shorter path
        // takes the nearest vertex of the longer one by normalized distance, pushed on where
        // the order or the room for the vertices still to come requires it.
        let mut last = 0usize;
        for j in 1..=q {
            let near = x.partition_point(|&v| v < y[j - 1]);
            let mut i = if near == 0 {
                1
            } else if near == p || y[j - 1] - x[near - 1] <= x[near] - y[j - 1] {
                near
            } else {
                near + 1
            };
            i = i.max(last + 1).min(p - (q - j));
            match_of[j] = i;
            last = i;
        }
    }
    let old = std::mem::take(short);
    let mut out = Vec::with_capacity(long.len());
    out.push(old[0]);
    for k in 0..old.len() - 1 {
        let (u, v) = (old[k], old[k + 1]);
        let (xa, xb) = (long[match_of[k]], long[match_of[k + 1]]);
        let (pu, pv) = (w.pos[u as usize], w.pos[v as usize]);
        let mut prev = u;
        let between = &long[match_of[k] + 1..match_of[k + 1]];
        let m = between.len() as f64;
        for (s, &xm) in between.iter().enumerate() {
            // Half the normalized fraction, half even spacing: the order is kept and no two
            // new vertices come closer than half the even spacing (the long path's vertices
            // may be crowded, and the fan of slivers from the opposite corner would be
            // degenerate).
            let t = if xb > xa { ((xm - xa) / (xb - xa)).clamp(0.0, 1.0) } else { 0.5 };
            let t = 0.5 * t + 0.5 * (s as f64 + 1.0) / (m + 1.0);
            let at = pu.lerp(pv, t);
            prev = w.split_edge_at(prev, v, at)?;
            out.push(prev);
        }
        out.push(v);
    }
    *short = out;
    Ok(())
}

/// Removes shortcuts from a path inside a piece: from each vertex, jumps to the furthest
/// later vertex of the path it has an edge to (never the direct edge between the two ends),
/// so no edge of the piece joins two non-consecutive vertices of the result. On the other
/// object the path becomes one straight line, where such an edge would be degenerate.
fn chordless(
    adj: &HashMap<u32, Vec<u32>>,
    path: Vec<u32>,
    edge_ok: impl Fn(u32, u32) -> bool,
) -> Vec<u32> {
    let m = path.len();
    if m <= 2 {
        return path;
    }
    let mut out = vec![path[0]];
    let mut cur = 0;
    while cur + 1 < m {
        let nb = adj.get(&path[cur]).map_or(&[][..], |x| x.as_slice());
        let mut next = cur + 1;
        for k in (cur + 2..m).rev() {
            if cur == 0 && k == m - 1 {
                continue;
            }
            if nb.binary_search(&path[k]).is_ok() && edge_ok(path[cur], path[k]) {
                next = k;
                break;
            }
        }
        out.push(path[next]);
        cur = next;
    }
    out
}

/// Associates vertices of A and B into common vertices.
struct Assoc {
    of_a: Vec<u32>,
    of_b: Vec<u32>,
    /// Vertex of A and of B of each common vertex (`u32::MAX` for vertices of the polygon
    /// overlays, which exist on neither work mesh).
    pairs: Vec<(u32, u32)>,
    /// Positions of the overlay vertices (common id → positions on A and B).
    free: HashMap<u32, (DVec3, DVec3)>,
    /// Positions on B of vertices of A placed inside a flat piece of B (and the converse).
    placed_b: HashMap<u32, DVec3>,
    placed_a: HashMap<u32, DVec3>,
}

/// One of the two objects.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    A,
    B,
}

impl Side {
    fn name(self) -> &'static str {
        match self {
            Side::A => "A",
            Side::B => "B",
        }
    }
}

impl Assoc {
    /// A common vertex made of vertex `v` of the `fine` object, placed at `at` on the other.
    fn add_placed(&mut self, fine: Side, v: u32, at: DVec3) -> Result<u32, RecursiveError> {
        let c = self.pairs.len() as u32;
        let list = match fine {
            Side::A => &mut self.of_a,
            Side::B => &mut self.of_b,
        };
        if list.len() <= v as usize {
            list.resize(v as usize + 1, u32::MAX);
        }
        if list[v as usize] != u32::MAX {
            return Err(internal(format!("vertex {v} of {} placed twice", fine.name())));
        }
        list[v as usize] = c;
        match fine {
            Side::A => {
                self.pairs.push((v, u32::MAX));
                self.placed_b.insert(c, at);
            }
            Side::B => {
                self.pairs.push((u32::MAX, v));
                self.placed_a.insert(c, at);
            }
        }
        Ok(c)
    }

    /// The common id of vertex `v` of object `side`.
    fn of(&self, side: Side, v: u32) -> u32 {
        let list = match side {
            Side::A => &self.of_a,
            Side::B => &self.of_b,
        };
        list.get(v as usize).copied().unwrap_or(u32::MAX)
    }

    /// Position of common vertex `c` on object `side`.
    fn position(&self, c: u32, side: Side, wa: &Work, wb: &Work) -> DVec3 {
        let (va, vb) = self.pairs[c as usize];
        if let Some(&(pa, pb)) = self.free.get(&c) {
            return if side == Side::A { pa } else { pb };
        }
        match side {
            Side::A if va != u32::MAX => wa.pos[va as usize],
            Side::B if vb != u32::MAX => wb.pos[vb as usize],
            Side::A => self.placed_a.get(&c).copied().unwrap_or(DVec3::NAN),
            Side::B => self.placed_b.get(&c).copied().unwrap_or(DVec3::NAN),
        }
    }

    /// Forgets the common vertices from `len` on (overlay vertices only).
    fn truncate(&mut self, len: usize) {
        for c in len..self.pairs.len() {
            self.free.remove(&(c as u32));
        }
        self.pairs.truncate(len);
    }

    fn add_free(&mut self, pa: DVec3, pb: DVec3) -> u32 {
        let c = self.pairs.len() as u32;
        self.pairs.push((u32::MAX, u32::MAX));
        self.free.insert(c, (pa, pb));
        c
    }

    fn link(&mut self, a: u32, b: u32) -> Result<(), RecursiveError> {
        for (list, v) in [(&mut self.of_a, a), (&mut self.of_b, b)] {
            if list.len() <= v as usize {
                list.resize(v as usize + 1, u32::MAX);
            }
        }
        let (ca, cb) = (self.of_a[a as usize], self.of_b[b as usize]);
        match (ca, cb) {
            (u32::MAX, u32::MAX) => {
                let c = self.pairs.len() as u32;
                self.pairs.push((a, b));
                self.of_a[a as usize] = c;
                self.of_b[b as usize] = c;
                Ok(())
            }
            (x, y) if x == y => Ok(()),
            _ => Err(internal(format!("vertex {a} of A and {b} of B associated twice"))),
        }
    }

    fn link_paths(&mut self, pa: &[u32], pb: &[u32]) -> Result<(), RecursiveError> {
        if pa.len() != pb.len() {
            return Err(internal("associated paths differ in length"));
        }
        pa.iter().zip(pb).try_for_each(|(&a, &b)| self.link(a, b))
    }
}

/// The interior graph of one disc: which pairs of boundary vertices are joined by interior
/// edges.
struct Piece {
    faces: Vec<u32>,
    adj: HashMap<u32, Vec<u32>>,
    on_boundary: HashSet<u32>,
    /// Connected component of every interior vertex (interior edges only).
    comp: HashMap<u32, u32>,
}

impl Piece {
    fn new(w: &Work, cycle: &[u32]) -> Result<Piece, RecursiveError> {
        let faces = w.disc(cycle)?;
        let adj = adjacency_of(w, &faces);
        let on_boundary: HashSet<u32> = cycle.iter().copied().collect();
        let mut comp = HashMap::default();
        let mut keys: Vec<u32> = adj.keys().copied().filter(|v| !on_boundary.contains(v)).collect();
        keys.sort_unstable();
        let mut next = 0u32;
        for &s in &keys {
            if comp.contains_key(&s) {
                continue;
            }
            comp.insert(s, next);
            let mut stack = vec![s];
            while let Some(v) = stack.pop() {
                for &u in &adj[&v] {
                    if !on_boundary.contains(&u) && !comp.contains_key(&u) {
                        comp.insert(u, next);
                        stack.push(u);
                    }
                }
            }
            next += 1;
        }
        Ok(Piece { faces, adj, on_boundary, comp })
    }

    /// How boundary vertices `u`, `v` are joined: through interior vertices, and by a
    /// diagonal (an interior edge `u v`).
    fn joined(&self, u: u32, v: u32, consecutive: bool) -> (bool, bool) {
        let nu = &self.adj[&u];
        let diagonal = !consecutive && nu.binary_search(&v).is_ok();
        let cu: HashSet<u32> = nu.iter().filter_map(|x| self.comp.get(x).copied()).collect();
        let interior = self.adj[&v].iter().filter_map(|x| self.comp.get(x)).any(|c| cu.contains(c));
        (interior, diagonal)
    }

    /// Shortest path through interior vertices (`through_interior`) or any interior path.
    fn path(&self, w: &Work, u: u32, v: u32, through_interior: bool) -> Option<Vec<u32>> {
        dijkstra(
            w,
            &self.adj,
            u,
            v,
            through_interior,
            |x| !self.on_boundary.contains(&x),
            |_, _| true,
        )
        .map(|p| if through_interior { chordless(&self.adj, p, |_, _| true) } else { p })
    }

    /// Shortest path through interior vertices along edges of the input only (it cuts no
    /// input face), made chordless with such edges.
    fn clean_path(&self, w: &Work, u: u32, v: u32) -> Option<Vec<u32>> {
        let clean = |x: u32, y: u32| w.original_edge(x, y);
        dijkstra(w, &self.adj, u, v, true, |x| !self.on_boundary.contains(&x), clean)
            .map(|p| chordless(&self.adj, p, clean))
    }

    /// Whether boundary vertex `u` has an input edge into the interior.
    fn clean_end(&self, w: &Work, u: u32) -> bool {
        self.adj[&u].iter().any(|&x| !self.on_boundary.contains(&x) && w.original_edge(u, x))
    }
}

/// Makes a path of new edges across the disc from `u` to `v` (see the module docs).
fn make_path(w: &mut Work, piece: &Piece, u: u32, v: u32) -> Result<Vec<u32>, RecursiveError> {
    let inside: HashSet<u32> = piece.faces.iter().copied().collect();
    let crossable = |a: u32, b: u32| {
        a != u
            && a != v
            && b != u
            && b != v
            && !(piece.on_boundary.contains(&a)
                && piece.on_boundary.contains(&b)
                && w.he.get(&(b, a)).is_none_or(|g| !inside.contains(g)))
    };
    // Breadth-first walk over faces from those at u, crossing interior edges not at u or v.
    let mut prev: HashMap<u32, (u32, u32, u32)> = HashMap::default();
    let mut queue = VecDeque::new();
    for &f in &piece.faces {
        if w.tris[f as usize].contains(&u) {
            prev.insert(f, (u32::MAX, 0, 0));
            queue.push_back(f);
        }
    }
    let mut found = None;
    'bfs: while let Some(f) = queue.pop_front() {
        let t = w.tris[f as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !crossable(a, b) {
                continue;
            }
            let Some(&g) = w.he.get(&(b, a)) else { continue };
            if !inside.contains(&g) || prev.contains_key(&g) {
                continue;
            }
            prev.insert(g, (f, a, b));
            if w.tris[g as usize].contains(&v) {
                found = Some(g);
                break 'bfs;
            }
            queue.push_back(g);
        }
    }
    if let Some(g) = found {
        let mut crossed = Vec::new();
        let mut cur = g;
        while let Some(&(f, a, b)) = prev.get(&cur) {
            if f == u32::MAX {
                break;
            }
            crossed.push((a, b));
            cur = f;
        }
        crossed.reverse();
        let at = straight_crossings(w, u, v, &crossed);
        let mut path = vec![u];
        for ((a, b), x) in crossed.into_iter().zip(at) {
            path.push(w.split_edge_at(a, b, x)?);
        }
        path.push(v);
        return Ok(path);
    }
    // A face with both ends (u v is a boundary edge): split it at its centroid.
    let Some(&f) = piece.faces.iter().find(|&&f| {
        let t = w.tris[f as usize];
        t.contains(&u) && t.contains(&v)
    }) else {
        return Err(internal(format!("no path can be made from {u} to {v}")));
    };
    let c = w.split_face(f);
    Ok(vec![u, c, v])
}

/// A cut of a pair of discs: the two boundary indices and the path on A and on B.
type Cut = (usize, usize, Vec<u32>, Vec<u32>);

/// A split of a pair of discs: the two boundary indices and the route on A and on B.
type Split = (usize, usize, Route, Route);

/// How the path of a split is found on one object.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Route {
    /// Shortest path through interior vertices (they become boundary: the recursion
    /// progresses).
    Interior,
    /// The diagonal joining the two ends.
    Diagonal,
    /// A new path of split edges ([`make_path`]).
    Make,
}

/// Picks the split of a pair of discs with boundary length `n`, at least one of which has
/// interior vertices: `(i, j, route on A, route on B)`, with at least one [`Route::Interior`].
fn choose_split(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
) -> Result<Split, RecursiveError> {
    let route = |(interior, diagonal): (bool, bool)| {
        if interior {
            Route::Interior
        } else if diagonal {
            Route::Diagonal
        } else {
            Route::Make
        }
    };
    // One disc without interior vertices: split along one of its diagonals, creases (between
    // faces in different planes) first so that its pieces become flat, then the most balanced.
    for (poly, pother, cpoly, cother, wpoly, on_a) in
        [(pb, pa, cb, ca, wb, false), (pa, pb, ca, cb, wa, true)]
    {
        if !poly.comp.is_empty() || pother.comp.is_empty() {
            continue;
        }
        let index: HashMap<u32, usize> = cpoly.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        let mut best: Option<((bool, usize, usize), Split)> = None;
        for &f in &poly.faces {
            let t = wpoly.tris[f as usize];
            for e in 0..3 {
                let (x, y) = (t[e], t[(e + 1) % 3]);
                let (Some(&i), Some(&j)) = (index.get(&x), index.get(&y)) else { continue };
                let d = (j + n - i) % n;
                if i > j || d == 1 || d == n - 1 {
                    continue;
                }
                let ro = route(pother.joined(cother[i], cother[j], false));
                if ro == Route::Make {
                    continue;
                }
                let key = (!crease(wpoly, x, y), (2 * d).abs_diff(n), i);
                if best.as_ref().is_none_or(|b| key < b.0) {
                    let r = if on_a {
                        (i, j, Route::Diagonal, ro)
                    } else {
                        (i, j, ro, Route::Diagonal)
                    };
                    best = Some((key, r));
                }
            }
        }
        if let Some((_, r)) = best {
            return Ok(r);
        }
    }
    let mut offsets: Vec<usize> = (1..n).collect();
    let half = n as f64 / 2.0;
    offsets.sort_by(|x, y| {
        (*x as f64 - half).abs().total_cmp(&(*y as f64 - half).abs()).then(x.cmp(y))
    });
    let budget = 4 * n + 64;
    let mut tried = 0;
    let mut fallback = None;
    'scan: for &d in &offsets {
        let consecutive = d == 1 || d == n - 1;
        for i in 0..n {
            let j = (i + d) % n;
            let ra = route(pa.joined(ca[i], ca[j], consecutive));
            let rb = route(pb.joined(cb[i], cb[j], consecutive));
            if ra == Route::Interior || rb == Route::Interior {
                if ra != Route::Make && rb != Route::Make {
                    return Ok((i, j, ra, rb));
                }
                fallback.get_or_insert((i, j, ra, rb));
            }
            tried += 1;
            if tried > budget && fallback.is_some() {
                break 'scan;
            }
        }
    }
    fallback.ok_or_else(|| internal("no boundary pair is joined through interior vertices"))
}

/// Whether edge `x y` joins faces in different planes.
fn crease(w: &Work, x: u32, y: u32) -> bool {
    let normal = |f: Option<&u32>| {
        f.map(|&f| {
            let [p, q, r] = w.tris[f as usize].map(|k| w.pos[k as usize]);
            (q - p).cross(r - p).normalize_or_zero()
        })
    };
    match (normal(w.he.get(&(x, y))), normal(w.he.get(&(y, x)))) {
        (Some(m), Some(n)) => m.dot(n) < 1.0 - 1e-12,
        _ => true,
    }
}

/// The extreme vertices used for the first split: top (max y), right (max x), bottom (min y),
/// left (min x); lowest index on ties.
fn extremes(m: &Mesh) -> [u32; 4] {
    let pick = |key: &dyn Fn(DVec3) -> f64| -> u32 {
        let mut best = (f64::NEG_INFINITY, 0u32);
        for (i, p) in m.positions.iter().enumerate() {
            let k = key(*p);
            if k > best.0 {
                best = (k, i as u32);
            }
        }
        best.1
    };
    [pick(&|p| p.y), pick(&|p| p.x), pick(&|p| -p.y), pick(&|p| -p.x)]
}

/// Closed path through `corners` (in order) by shortest paths that avoid each other.
fn corner_loop(
    w: &Work,
    adj: &HashMap<u32, Vec<u32>>,
    corners: &[u32],
) -> Result<Vec<Vec<u32>>, usize> {
    let mut used: HashSet<u32> = corners.iter().copied().collect();
    let mut sections = Vec::new();
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        let p = dijkstra(w, adj, a, b, false, |x| !used.contains(&x), |_, _| true).ok_or(k)?;
        if p.len() == 2 && corners.len() == 2 {
            return Err(k);
        }
        used.extend(p.iter().copied());
        sections.push(p);
    }
    // The same edge twice (a loop of two sections along one edge) is not a simple cycle.
    let mut edges = HashSet::default();
    for s in &sections {
        for e in s.windows(2) {
            if !edges.insert((e[0].min(e[1]), e[0].max(e[1]))) {
                return Err(0);
            }
        }
    }
    Ok(sections)
}

/// Compatible meshes of `a` and `b` by recursive subdivision (see the module docs).
///
/// `landmarks` (vertex of A, vertex of B) pairs, if given (at least 3), replace the extreme
/// vertices as the corners of the first split: each becomes one common vertex. The result has
/// one connectivity with `positions_a` reproducing A and `positions_b` reproducing B;
/// [`MergedMesh::crossings`] is 0.
pub fn recursive_subdivision(
    a: &Mesh,
    b: &Mesh,
    landmarks: &[(u32, u32)],
) -> Result<MergedMesh, RecursiveError> {
    check_closed_genus0(a).map_err(|error| RecursiveError::Input { object: "A", error })?;
    check_closed_genus0(b).map_err(|error| RecursiveError::Input { object: "B", error })?;
    // The cuts across polygons ([`reflex_cut`], [`cut_polygons`]) save most crossings where
    // one object has flat regions of many faces; where they do not end within their budget
    // (or leave a flat piece too small to take its partner), the recursion is run again with
    // overlays only (and a larger cap on the crossings of one overlay).
    // Every result is checked at both ends before it is returned ([`check_exact_ends`]).
    let checked = |r: Result<MergedMesh, RecursiveError>| {
        r.and_then(|m| check_exact_ends(&m, a, b).map(|()| m))
    };
    match checked(subdivide(a, b, landmarks, true)) {
        Err(
            RecursiveError::TooLarge { .. }
            | RecursiveError::Internal { .. }
            | RecursiveError::InexactEnd { .. },
        ) => checked(subdivide(a, b, landmarks, false)),
        r => r,
    }
}

/// Refuses a result whose ends are not the objects: at each end, a triangle of area at most
/// `1e-14 × diagonal²` (the degeneracy threshold of the anchors' checker), or a total area or
/// signed volume that differs from the object's by more than `1e-10` of its area (times the
/// diagonal for the volume). An exact result is a subdivision of each object's faces, so its
/// area and volume equal the object's up to rounding (about `1e-15` relative); a fold or a
/// gap changes them.
fn check_exact_ends(m: &MergedMesh, a: &Mesh, b: &Mesh) -> Result<(), RecursiveError> {
    // Not `Mesh::area` / `Mesh::signed_volume`: their cross products are taken about the
    // origin, which loses the digits this check needs on small triangles of a mesh far from
    // it. Here edges are differences and the volume is taken about the object's box centre.
    fn area_volume(pos: &[DVec3], tris: &[[u32; 3]], o: DVec3, floor: f64) -> (f64, f64, usize) {
        let (mut area, mut volume, mut degenerate) = (0.0, 0.0, 0);
        for t in tris {
            let [p, q, r] = t.map(|i| pos[i as usize] - o);
            let ar = 0.5 * (q - p).cross(r - p).length();
            degenerate += usize::from(ar <= floor);
            area += ar;
            volume += p.dot(q.cross(r)) / 6.0;
        }
        (area, volume, degenerate)
    }
    for (object, pos, input) in [("A", &m.positions_a, a), ("B", &m.positions_b, b)] {
        let bx = input.aabb();
        let (o, diag) = (bx.center(), bx.diagonal());
        let (area_in, volume_in, _) = area_volume(&input.positions, &input.triangles(), o, 0.0);
        let (area, volume, degenerate) = area_volume(pos, &m.triangles, o, 1e-14 * diag * diag);
        let inexact = |what: String| Err(RecursiveError::InexactEnd { object, what });
        if degenerate > 0 {
            return inexact(format!(
                "{degenerate} triangles of area at most 1e-14 × diagonal² at that end"
            ));
        }
        let tol = 1e-10 * area_in;
        if (area - area_in).abs() > tol {
            return inexact(format!(
                "surface area {area:.12e} instead of {area_in:.12e}: a fold or a gap"
            ));
        }
        if (volume - volume_in).abs() > tol * diag {
            return inexact(format!("volume {volume:.12e} instead of {volume_in:.12e}"));
        }
    }
    Ok(())
}

/// [`recursive_subdivision`] of checked inputs, with the cuts across polygons (`cuts`) or
/// with overlays only.
fn subdivide(
    a: &Mesh,
    b: &Mesh,
    landmarks: &[(u32, u32)],
    cuts: bool,
) -> Result<MergedMesh, RecursiveError> {
    let (mut wa, mut wb) = (Work::new(a), Work::new(b));
    let (ca, cb): (Vec<u32>, Vec<u32>) = if landmarks.is_empty() {
        (extremes(a).to_vec(), extremes(b).to_vec())
    } else {
        check_landmarks(landmarks, a.vertex_count(), b.vertex_count())?;
        landmarks.iter().copied().unzip()
    };
    let adj_a = adjacency_of(&wa, &(0..wa.tris.len() as u32).collect::<Vec<_>>());
    let adj_b = adjacency_of(&wb, &(0..wb.tris.len() as u32).collect::<Vec<_>>());
    let distinct = |c: &[u32]| c.iter().collect::<HashSet<_>>().len() == c.len();
    let loops = if distinct(&ca) && distinct(&cb) {
        match (corner_loop(&wa, &adj_a, &ca), corner_loop(&wb, &adj_b, &cb)) {
            (Ok(x), Ok(y)) => Some((x, y)),
            (Err(k), _) if !landmarks.is_empty() => {
                return Err(RecursiveError::LandmarkPaths { object: "A", from: k });
            }
            (_, Err(k)) if !landmarks.is_empty() => {
                return Err(RecursiveError::LandmarkPaths { object: "B", from: k });
            }
            _ => None,
        }
    } else if !landmarks.is_empty() {
        return Err(internal("landmarks not distinct"));
    } else {
        None
    };
    let mut assoc = Assoc {
        of_a: Vec::new(),
        of_b: Vec::new(),
        pairs: Vec::new(),
        free: HashMap::default(),
        placed_b: HashMap::default(),
        placed_a: HashMap::default(),
    };
    let (cycle_a, cycle_b) = match loops {
        Some((sa, sb)) => {
            let (mut la, mut lb) = (Vec::new(), Vec::new());
            for (mut pa, mut pb) in sa.into_iter().zip(sb) {
                equalize(&mut wa, &mut pa, &mut wb, &mut pb)?;
                assoc.link_paths(&pa, &pb)?;
                la.extend_from_slice(&pa[..pa.len() - 1]);
                lb.extend_from_slice(&pb[..pb.len() - 1]);
            }
            (la, lb)
        }
        None => {
            // The face at the topmost vertex of each object, rotated to start there.
            let face_at = |w: &Work, v: u32| -> Vec<u32> {
                let t = w.tris.iter().find(|t| t.contains(&v)).copied().unwrap_or([0, 1, 2]);
                let k = t.iter().position(|&x| x == v).unwrap_or(0);
                (0..3).map(|s| t[(k + s) % 3]).collect()
            };
            let (la, lb) = (face_at(&wa, extremes(a)[0]), face_at(&wb, extremes(b)[0]));
            assoc.link_paths(&la, &lb)?;
            (la, lb)
        }
    };
    let mut stack: Vec<(Vec<u32>, Vec<u32>)> = vec![
        (cycle_a.iter().rev().copied().collect(), cycle_b.iter().rev().copied().collect()),
        (cycle_a, cycle_b),
    ];
    let mut out_tris: Vec<[u32; 3]> = Vec::new();
    // Twice the smallest area of a triangle placed in a flat piece: 1e-13 of the object's
    // squared diagonal (ten times the degeneracy threshold of `check_interp.py`).
    let (floor_a, floor_b) =
        (2e-13 * a.aabb().diagonal().powi(2), 2e-13 * b.aabb().diagonal().powi(2));
    let limit = 64 * (a.face_count() + b.face_count()) + 1024;
    // The cuts that make new paths across polygons ([`reflex_cut`], [`cut_polygons`]) stop
    // once the work meshes hold 4 times the input vertices, so that they cannot run away
    // (each of their paths lengthens the boundaries it runs along); the overlays, which end
    // the recursion, take over.
    let budget = if cuts { 4 * (a.vertex_count() + b.vertex_count()) } else { 0 };
    let max_crossings = (if cuts { 16 } else { 64 }) * (a.vertex_count() + b.vertex_count());
    let mut steps = 0usize;
    while let Some((ca, cb)) = stack.pop() {
        steps += 1;
        if steps > limit {
            return Err(internal("the recursion does not end"));
        }
        let n = ca.len();
        let (pa, pb) = (Piece::new(&wa, &ca)?, Piece::new(&wb, &cb)?);
        if pa.faces.len() == 1 && pb.faces.len() == 1 {
            if n != 3 {
                return Err(internal("a single face with a boundary of more than 3 vertices"));
            }
            out_tris.push([0, 1, 2].map(|k| assoc.of_a[ca[k] as usize]));
            continue;
        }
        if split_side_chords(&ca, &cb, &pa, &pb, &mut wa, &mut wb, (floor_a, floor_b))? {
            stack.push((ca, cb));
            continue;
        }
        if flat_with_inner(
            &ca,
            &cb,
            &pa,
            &pb,
            &wa,
            &wb,
            (floor_a, floor_b),
            &mut assoc,
            &mut out_tris,
        )? {
            continue;
        }
        if let Some(task) = flat_task(&ca, &cb, &pa, &pb, &wa, &wb, (floor_a, floor_b)) {
            let floor = if task.fine == Side::A { floor_b } else { floor_a };
            let w = if task.fine == Side::A { &mut wa } else { &mut wb };
            run_flat(task, w, &mut assoc, &mut out_tris, floor)?;
            continue;
        }
        let grown = wa.pos.len() + wb.pos.len();
        let cut = if let Some(cut) = (grown < budget)
            .then(|| reflex_cut(n, &ca, &cb, &pa, &pb, &mut wa, &mut wb))
            .transpose()?
            .flatten()
        {
            cut
        } else if pa.comp.is_empty() && pb.comp.is_empty() {
            // Two polygons: cut along creases, or overlay along input edges, whichever
            // crosses less; when that overlay fails, cut or overlay along every edge.
            let overlay = |wa: &Work, wb: &Work, assoc: &mut Assoc, out: &mut Vec<[u32; 3]>| {
                overlay_polygons(
                    &ca,
                    &cb,
                    &pa,
                    &pb,
                    wa,
                    wb,
                    assoc,
                    out,
                    (floor_a, floor_b),
                    max_crossings,
                )
            };
            let cut_polygons = |wa: &mut Work, wb: &mut Work, cost| {
                if grown < budget {
                    cut_polygons(n, &ca, &cb, &pa, &pb, wa, wb, cost)
                } else {
                    Ok(None)
                }
            };
            if let Some(cut) = cut_polygons(&mut wa, &mut wb, None)? {
                cut
            } else {
                // The overlay falls back to every edge where the input edges do not make
                // cells inside both discs: then the cuts may be cheaper after all.
                let (pairs, tris) = (assoc.pairs.len(), out_tris.len());
                let (added, too_large) = match overlay(&wa, &wb, &mut assoc, &mut out_tris) {
                    Ok(()) => (assoc.pairs.len() - pairs, None),
                    Err(e @ RecursiveError::TooLarge { crossings, .. }) => (crossings, Some(e)),
                    Err(e) => return Err(e),
                };
                match cut_polygons(&mut wa, &mut wb, Some(added))? {
                    Some(cut) if added > 0 => {
                        assoc.truncate(pairs);
                        out_tris.truncate(tris);
                        cut
                    }
                    _ => match too_large {
                        Some(e) => return Err(e),
                        None => continue,
                    },
                }
            }
        } else {
            split(n, &ca, &cb, &pa, &pb, &mut wa, &mut wb)?
        };
        let (i, j, path_a, path_b) = cut;
        let (mut path_a, mut path_b) = (path_a, path_b);
        equalize(&mut wa, &mut path_a, &mut wb, &mut path_b)?;
        assoc.link_paths(&path_a, &path_b)?;
        let (a1, a2) = halves(&ca, i, j, &path_a);
        let (b1, b2) = halves(&cb, i, j, &path_b);
        stack.push((a2, b2));
        stack.push((a1, b1));
    }
    finish(a, b, &wa, &wb, &assoc, out_tris)
}

/// A cut of a disc that is one flat region ([`flat_regions`]) without interior vertices but
/// not convex (a flat face cut by paths that turn inside it), so that it cannot take the
/// other disc's triangles ([`run_flat`]): along the diagonal at its first reflex corner that
/// divides the corner's angle most evenly (both parts then turn by less than π there), with
/// the other disc's path through interior vertices, its diagonal, or a new path
/// ([`make_path`]) as partner. `None` when neither disc is such a polygon.
fn reflex_cut(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &mut Work,
    wb: &mut Work,
) -> Result<Option<Cut>, RecursiveError> {
    for flat_a in [false, true] {
        let (cp, pp, wp, co, po) =
            if flat_a { (ca, pa, &*wa, cb, pb) } else { (cb, pb, &*wb, ca, pa) };
        if !pp.comp.is_empty() || flat_regions(wp, &pp.faces) != 1 {
            continue;
        }
        let pos: Vec<DVec3> = cp.iter().map(|&v| wp.pos[v as usize]).collect();
        if FlatPolygon::new(&pos).is_some() {
            continue;
        }
        let mut normal = DVec3::ZERO;
        for &f in &pp.faces {
            let [x, y, z] = wp.tris[f as usize].map(|k| wp.pos[k as usize]);
            normal += (y - x).cross(z - x);
        }
        let Some(normal) = normal.try_normalize() else { continue };
        let index: HashMap<u32, usize> = cp.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        // The signed turning angle from direction `d1` to `d2` about the normal.
        let angle = |d1: DVec3, d2: DVec3| d1.cross(d2).dot(normal).atan2(d1.dot(d2));
        let mut best: Option<(f64, usize, usize)> = None;
        for k in 0..n {
            let (prev, here, next) = (pos[(k + n - 1) % n], pos[k], pos[(k + 1) % n]);
            // Interior angle at k: from the outgoing edge round to the incoming one.
            let inner = {
                let a = angle(next - here, prev - here);
                if a < 0.0 { a + std::f64::consts::TAU } else { a }
            };
            if inner <= std::f64::consts::PI * (1.0 + 1e-9) {
                continue;
            }
            for &y in &pp.adj[&cp[k]] {
                let Some(&j) = index.get(&y) else { continue };
                let gap = (j + n - k) % n;
                if gap == 1 || gap == n - 1 {
                    continue;
                }
                let mut first = angle(next - here, wp.pos[y as usize] - here);
                if first < 0.0 {
                    first += std::f64::consts::TAU;
                }
                let worst = first.max(inner - first);
                if best.is_none_or(|b| worst < b.0) {
                    best = Some((worst, k, j));
                }
            }
            if best.is_some() {
                break;
            }
        }
        let Some((_, k, j)) = best else { continue };
        let (i, j) = (k.min(j), k.max(j));
        let (u, v) = (co[i], co[j]);
        let wo: &mut Work = if flat_a { wb } else { wa };
        let path_o = if po.adj[&u].binary_search(&v).is_ok() {
            vec![u, v]
        } else if !po.comp.is_empty()
            && po.joined(u, v, false).0
            && let Some(p) = po.path(wo, u, v, true)
        {
            p
        } else {
            make_path(wo, po, u, v)?
        };
        let path_p = vec![cp[i], cp[j]];
        return Ok(Some(if flat_a { (i, j, path_p, path_o) } else { (i, j, path_o, path_p) }));
    }
    Ok(None)
}

/// A cut of two discs without interior vertices where one of them (the one with fewer flat
/// regions, [`flat_regions`]) still spans several flat regions: along one of its creases that
/// is a diagonal (an input edge joining two boundary vertices), the one that best halves its
/// regions, with the other disc's diagonal or a new path ([`make_path`]) as partner. Each new
/// vertex of that path is a crossing of the crease with a diagonal of the other disc: the
/// crossings of the overlay restricted to creases, so every piece ends as one flat region
/// (which takes the other disc's triangles, [`run_flat`]); the full overlay would also cross
/// the diagonals inside flat regions (split fans, quad diagonals). `None` when both discs
/// are single flat regions or no crease is a diagonal.
#[allow(
    clippy::too_many_arguments,
    reason = "the two objects' pieces and work meshes, and the overlay's cost"
)]
fn cut_polygons(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &mut Work,
    wb: &mut Work,
    overlay_cost: Option<usize>,
) -> Result<Option<Cut>, RecursiveError> {
    let (ra, rb) = (flat_regions(wa, &pa.faces), flat_regions(wb, &pb.faces));
    if ra.min(rb) < 2 && ra.max(rb) < 2 {
        return Ok(None);
    }
    // The side cut along its creases: fewer regions, but at least two.
    let lead_a = if ra < 2 {
        false
    } else if rb < 2 {
        true
    } else {
        ra <= rb
    };
    let (cl, pl, wl, cf, pf) = if lead_a { (ca, pa, &*wa, cb, pb) } else { (cb, pb, &*wb, ca, pa) };
    let wf: &Work = if lead_a { wb } else { wa };
    let index_l: HashMap<u32, usize> = cl.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let index_f: HashMap<u32, usize> = cf.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let chords = |piece: &Piece, w: &Work, index: &HashMap<u32, usize>, creases: bool| {
        let mut d = Vec::new();
        for &f in &piece.faces {
            let t = w.tris[f as usize];
            for e in 0..3 {
                let (x, y) = (t[e], t[(e + 1) % 3]);
                let (Some(&i), Some(&j)) = (index.get(&x), index.get(&y)) else { continue };
                let gap = (j + n - i) % n;
                if i < j
                    && gap != 1
                    && gap != n - 1
                    && (!creases || (w.original_edge(x, y) && crease(w, x, y)))
                {
                    d.push((i, j));
                }
            }
        }
        d.sort_unstable();
        d.dedup();
        d
    };
    let cands = chords(pl, wl, &index_l, true);
    if cands.is_empty() {
        return Ok(None);
    }
    let other = chords(pf, wf, &index_f, false);
    let inside = |p: usize, q: usize, r: usize| p < r && r < q;
    let crossing = |(i, j): (usize, usize), (p, q): (usize, usize)| {
        ![p, q].contains(&i) && ![p, q].contains(&j) && inside(i, j, p) != inside(i, j, q)
    };
    let count = |x: &[(usize, usize)], y: &[(usize, usize)]| {
        x.iter().map(|&d| y.iter().filter(|&&e| crossing(d, e)).count()).sum::<usize>()
    };
    // The crossings of the cuts (every crease against every diagonal of the other disc)
    // against those of the overlay along input edges: cut only when that is cheaper.
    let overlay_l: Vec<_> = chords(pl, wl, &index_l, false)
        .into_iter()
        .filter(|&(i, j)| wl.original_edge(cl[i], cl[j]))
        .collect();
    let overlay_f: Vec<_> =
        other.iter().copied().filter(|&(i, j)| wf.original_edge(cf[i], cf[j])).collect();
    let overlay_cost = overlay_cost.unwrap_or_else(|| count(&overlay_l, &overlay_f));
    if count(&cands, &other) >= overlay_cost {
        return Ok(None);
    }
    let stride = cands.len().div_ceil(16);
    let mut best: Option<(f64, usize, usize)> = None;
    for &(i, j) in cands.iter().step_by(stride) {
        let (one, _) = halves(cl, i, j, &[cl[i], cl[j]]);
        let faces = wl.disc(&one)?;
        let first: HashSet<u32> = faces.iter().copied().collect();
        let rest: Vec<u32> = pl.faces.iter().copied().filter(|f| !first.contains(f)).collect();
        let (r1, r2) = (flat_regions(wl, &faces) as f64, flat_regions(wl, &rest) as f64);
        let crossings = other.iter().filter(|&&e| crossing((i, j), e)).count() as f64;
        let score = crossings + (r1 - r2).abs();
        if best.is_none_or(|b| score < b.0) {
            best = Some((score, i, j));
        }
    }
    let Some((_, i, j)) = best else { return Ok(None) };
    let (u, v) = (cf[i], cf[j]);
    let direct = pf.adj[&u].binary_search(&v).is_ok();
    let (wl, wf) = if lead_a { (wa, wb) } else { (wb, wa) };
    let _ = wl;
    let path_f = if direct { vec![u, v] } else { make_path(wf, pf, u, v)? };
    let path_l = vec![cl[i], cl[j]];
    Ok(Some(if lead_a { (i, j, path_l, path_f) } else { (i, j, path_f, path_l) }))
}

/// The split of a pair of discs, in order of preference: a balanced split along existing
/// edges with clean paths on the coarser object ([`balanced_split`]), then also with escape
/// plans on the finer one ([`escape_plan`]), then with any existing edges; the chapter's scan
/// ([`choose_split`]) when both its paths are clean; a balanced split with escape plans
/// anywhere; the chapter's scan with any existing edges; any split with new paths
/// ([`make_path`]).
fn split(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &mut Work,
    wb: &mut Work,
) -> Result<(usize, usize, Vec<u32>, Vec<u32>), RecursiveError> {
    for (escape, strict) in [(false, true), (true, true), (false, false)] {
        if let Some((i, j, qa, qb)) = balanced_split(n, ca, cb, pa, pb, wa, wb, escape, strict)? {
            return Ok((i, j, qa.realize(wa)?, qb.realize(wb)?));
        }
    }
    // The chapter's scan, kept when both its paths run along input edges.
    let mut unclean = None;
    if let Ok((i, j, ra, rb)) = choose_split(n, ca, cb, pa, pb, wa, wb)
        && ra != Route::Make
        && rb != Route::Make
    {
        let path = |piece: &Piece, w: &Work, c: &[u32], r: Route| match r {
            Route::Interior => piece.path(w, c[i], c[j], true),
            _ => Some(vec![c[i], c[j]]),
        };
        if let (Some(qa), Some(qb)) = (path(pa, wa, ca, ra), path(pb, wb, cb, rb)) {
            let clean = |w: &Work, p: &[u32]| p.windows(2).all(|e| w.original_edge(e[0], e[1]));
            if clean(wa, &qa) && clean(wb, &qb) {
                return Ok((i, j, qa, qb));
            }
            unclean = Some((i, j, qa, qb));
        }
    }
    if let Some((i, j, qa, qb)) = balanced_split(n, ca, cb, pa, pb, wa, wb, true, false)? {
        return Ok((i, j, qa.realize(wa)?, qb.realize(wb)?));
    }
    if let Some(s) = unclean {
        return Ok(s);
    }
    any_split(n, ca, cb, pa, pb, wa, wb)
}

/// The two halves of the disc bounded by `c` cut along `p` from `c[i]` to `c[j]`: from `i`
/// forward to `j` and back along the path, then from `j` forward to `i` and along the path.
fn halves(c: &[u32], i: usize, j: usize, p: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let (n, m) = (c.len(), p.len());
    let mut one: Vec<u32> = (0..=((j + n - i) % n)).map(|s| c[(i + s) % n]).collect();
    one.extend(p[1..m - 1].iter().rev());
    let mut two: Vec<u32> = (0..=((i + n - j) % n)).map(|s| c[(j + s) % n]).collect();
    two.extend(p[1..m - 1].iter());
    (one, two)
}

/// A split along existing edges on both objects (interior paths or diagonals, at least one
/// through interior vertices) that divides both discs in the same proportion of input faces,
/// so that neither object runs out of interior vertices while the other still has faces to
/// split (which would force crossings). Paths along input edges ("clean": they cut no input
/// face, so every piece stays a union of whole input faces and ends as one flat face) are
/// preferred on both objects. Among pairs of boundary vertices about halfway around (the
/// chapter's order), or the diagonals of a disc without interior vertices (its creases
/// first), the one with the best balance; `None` when no pair is joined on both.
#[allow(
    clippy::too_many_arguments,
    reason = "the two objects' pieces and work meshes, and whether to plan escapes"
)]
fn balanced_split(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
    escape: bool,
    strict: bool,
) -> Result<Option<(usize, usize, Plan, Plan)>, RecursiveError> {
    let polygon = if pa.comp.is_empty() {
        Some((pa, ca, wa))
    } else if pb.comp.is_empty() {
        Some((pb, cb, wb))
    } else {
        None
    };
    // Candidate pairs with a preference key (lower first).
    let mut cands: Vec<(u32, usize, usize)> = Vec::new();
    if let Some((poly, cpoly, wpoly)) = polygon {
        let index: HashMap<u32, usize> = cpoly.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        for &f in &poly.faces {
            let t = wpoly.tris[f as usize];
            for e in 0..3 {
                let (x, y) = (t[e], t[(e + 1) % 3]);
                let (Some(&i), Some(&j)) = (index.get(&x), index.get(&y)) else { continue };
                let d = (j + n - i) % n;
                if i > j || d == 1 || d == n - 1 {
                    continue;
                }
                let key =
                    u32::from(!wpoly.original_edge(x, y)) * 2 + u32::from(!crease(wpoly, x, y));
                cands.push((key, i, j));
            }
        }
    } else {
        let half = n / 2;
        let spread = (n / 6).max(1);
        let stride = n.div_ceil(40).max(1);
        let mut seen = HashSet::default();
        for dd in 0..=spread {
            for d in [half + dd, half.wrapping_sub(dd)] {
                if d < 2 || d + 2 > n {
                    continue;
                }
                for i in (0..n).step_by(stride) {
                    let j = (i + d) % n;
                    if !seen.insert((i.min(j), i.max(j))) {
                        continue;
                    }
                    let clean = u32::from(pa.clean_end(wa, ca[i]) && pa.clean_end(wa, ca[j]))
                        + u32::from(pb.clean_end(wb, cb[i]) && pb.clean_end(wb, cb[j]));
                    cands.push((2 - clean, i, j));
                }
            }
        }
    }
    if cands.is_empty() {
        return Ok(None);
    }
    cands.sort_by_key(|c| c.0);
    let (mass_a, mass_b) = (wa.mass(&pa.faces), wb.mass(&pb.faces));
    let mut best: Option<(f64, (usize, usize, Plan, Plan))> = None;
    let mut tried = 0;
    // A path on one object: clean interior path, clean diagonal, any interior path, any
    // diagonal; with its penalty.
    // With `strict`, the coarser object (fewer input faces) only takes clean paths: its
    // pieces stay whole input faces, which end as flat convex pieces.
    let coarse_a = mass_a <= mass_b;
    let side = |piece: &Piece, w: &Work, u: u32, v: u32| -> Option<(Plan, f64, bool)> {
        let direct = piece.adj[&u].binary_search(&v).is_ok();
        let coarse = std::ptr::eq(piece, pa) == coarse_a;
        if !piece.comp.is_empty()
            && let Some(p) = piece.clean_path(w, u, v)
        {
            return Some((Plan::Path(p), 0.0, true));
        }
        if direct && w.original_edge(u, v) {
            return Some((Plan::Path(vec![u, v]), 0.0, false));
        }
        if strict && coarse {
            return None;
        }
        if !piece.comp.is_empty()
            && piece.joined(u, v, false).0
            && let Some(p) = piece.path(w, u, v, true)
        {
            return Some((Plan::Path(p), 4.0, true));
        }
        if direct {
            return Some((Plan::Path(vec![u, v]), 4.0, false));
        }
        if !escape {
            return None;
        }
        let plan = escape_plan(w, piece, u, v)?;
        let new = plan.iter().filter(|x| matches!(x, Node::E(..))).count();
        Some((Plan::Escape(plan), 8.0 + new as f64, true))
    };
    for tier in 0..3 {
        let group: Vec<(usize, usize)> =
            cands.iter().filter(|c| c.0 == tier).map(|c| (c.1, c.2)).collect();
        let keep = 20usize;
        let picked: Vec<(usize, usize)> = if group.len() > keep {
            (0..keep).map(|k| group[k * group.len() / keep]).collect()
        } else {
            group
        };
        for (i, j) in picked {
            let Some((qa, pen_a, in_a)) = side(pa, wa, ca[i], ca[j]) else { continue };
            let Some((qb, pen_b, in_b)) = side(pb, wb, cb[i], cb[j]) else { continue };
            if !in_a && !in_b {
                continue;
            }
            tried += 1;
            let ra1 = match &qa {
                Plan::Path(q) => share(wa, pa, ca, i, j, q, mass_a)?,
                Plan::Escape(_) => 0.5,
            };
            let rb1 = match &qb {
                Plan::Path(q) => share(wb, pb, cb, i, j, q, mass_b)?,
                Plan::Escape(_) => 0.5,
            };
            // Cuts keep to creases (flat regions stay whole and become flat pieces).
            let flat = |w: &Work, q: &Plan| match q {
                Plan::Path(q) if q.len() > 1 => {
                    q.windows(2).filter(|e| !crease(w, e[0], e[1])).count() as f64
                        / (q.len() - 1) as f64
                }
                _ => 0.0,
            };
            let score = (ra1 / rb1).ln().abs()
                + flat(wa, &qa)
                + flat(wb, &qb)
                + ((1.0 - ra1) / (1.0 - rb1)).ln().abs()
                + 0.5 * ((ra1 - 0.5).abs() + (rb1 - 0.5).abs())
                + pen_a
                + pen_b;
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, (i, j, qa, qb)));
            }
        }
        if best.as_ref().is_some_and(|b| b.0 < 4.0) || tried >= 20 {
            break;
        }
    }
    Ok(best.map(|b| b.1))
}

/// A path across a disc: along existing edges, or an escape plan ([`escape_plan`]).
enum Plan {
    Path(Vec<u32>),
    Escape(Vec<Node>),
}

impl Plan {
    /// The path's vertices, splitting the edges an escape plan crosses.
    fn realize(self, w: &mut Work) -> Result<Vec<u32>, RecursiveError> {
        match self {
            Plan::Path(p) => Ok(p),
            Plan::Escape(plan) => {
                // Each run of crossed edges between two vertices of the plan is placed on
                // one straight line where the faces are flat (see [`straight_crossings`]).
                let mut at = vec![DVec3::ZERO; plan.len()];
                let (mut last, mut from) = (0, None);
                for (k, node) in plan.iter().enumerate() {
                    let Node::V(y) = *node else { continue };
                    if let Some(x) = from {
                        let run: Vec<(u32, u32)> = plan[last + 1..k]
                            .iter()
                            .filter_map(|n| match *n {
                                Node::E(a, b) => Some((a, b)),
                                Node::V(_) => None,
                            })
                            .collect();
                        for (o, p) in straight_crossings(w, x, y, &run).into_iter().enumerate() {
                            at[last + 1 + o] = p;
                        }
                    }
                    (last, from) = (k, Some(y));
                }
                plan.into_iter()
                    .zip(at)
                    .map(|(x, p)| match x {
                        Node::V(v) => Ok(v),
                        Node::E(a, b) => w.split_edge_at(a, b, p),
                    })
                    .collect()
            }
        }
    }
}

/// The points where a path from `u` to `v` crosses the edges `crossed` (in order): where
/// the plane through `u` and `v` along the faces' mean normal meets each edge, so that a path
/// inside one flat region is one straight segment (the pieces it bounds stay convex and can
/// take the other object's triangles, see [`run_flat`]); the midpoint where that plane meets
/// an edge too near an end or not at all.
fn straight_crossings(w: &Work, u: u32, v: u32, crossed: &[(u32, u32)]) -> Vec<DVec3> {
    let (pu, pv) = (w.pos[u as usize], w.pos[v as usize]);
    let mut normal = DVec3::ZERO;
    for &(a, b) in crossed {
        for f in [w.he.get(&(a, b)), w.he.get(&(b, a))].into_iter().flatten() {
            let [x, y, z] = w.tris[*f as usize].map(|k| w.pos[k as usize]);
            normal += (y - x).cross(z - x);
        }
    }
    let plane = (pv - pu).cross(normal);
    // Across faces in different planes a straight line means nothing: midpoints keep the new
    // vertices as far from the corners as possible (a line grazing a corner of high valence
    // would make a fan of slivers there).
    crossed
        .iter()
        .map(|&(a, b)| {
            let (pa, pb) = (w.pos[a as usize], w.pos[b as usize]);
            let den = plane.dot(pb - pa);
            let t = plane.dot(pu - pa) / den;
            if t.is_finite() && (0.05..=0.95).contains(&t) {
                pa.lerp(pb, t)
            } else {
                pa.lerp(pb, 0.5)
            }
        })
        .collect()
}

/// A step of an escape plan: a vertex, or the midpoint of an edge to split.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
enum Node {
    V(u32),
    E(u32, u32),
}

/// A path across the disc from boundary vertex `u` to `v` through interior vertices and,
/// where they do not join the two (an end whose faces have only boundary vertices, interior
/// vertices in separate groups), across interior edges at their midpoints (each a new
/// vertex, so they cost several edge lengths): the chapter's "trickiest part" with as few
/// new vertices as possible. `None` when the disc has no such path (a single face).
fn escape_plan(w: &Work, piece: &Piece, u: u32, v: u32) -> Option<Vec<Node>> {
    let inside: HashSet<u32> = piece.faces.iter().copied().collect();
    let mut faces_at: HashMap<u32, Vec<u32>> = HashMap::default();
    for &f in &piece.faces {
        for x in w.tris[f as usize] {
            faces_at.entry(x).or_default().push(f);
        }
    }
    // The mean edge length of the piece (in face order: the same bits every run).
    let mut total = 0.0;
    for &f in &piece.faces {
        let t = w.tris[f as usize];
        total += (0..3).map(|k| w.length(t[k], t[(k + 1) % 3])).sum::<f64>();
    }
    let mean = total / (3 * piece.faces.len().max(1)) as f64;
    let penalty = 4.0 * mean;
    // An interior edge of the piece (both faces inside) that may be crossed.
    let crossable = |a: u32, b: u32| {
        a != u
            && a != v
            && b != u
            && b != v
            && w.he.get(&(a, b)).is_some_and(|f| inside.contains(f))
            && w.he.get(&(b, a)).is_some_and(|f| inside.contains(f))
    };
    let open = |x: u32| x == v || !piece.on_boundary.contains(&x);
    let at = |x: Node| match x {
        Node::V(a) => w.pos[a as usize],
        Node::E(a, b) => w.pos[a as usize].lerp(w.pos[b as usize], 0.5),
    };
    let edge = |a: u32, b: u32| Node::E(a.min(b), a.max(b));
    shortest_path(Node::V(u), Node::V(v), |x, d, out| {
        let mut next: Vec<Node> = Vec::new();
        match x {
            Node::V(a) => {
                for &f in faces_at.get(&a).map_or(&[][..], |l| l.as_slice()) {
                    let t = w.tris[f as usize];
                    let k = t.iter().position(|&y| y == a).unwrap_or(0);
                    let (b, c) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                    for y in [b, c] {
                        if open(y) && !(a == u && y == v) {
                            next.push(Node::V(y));
                        }
                    }
                    if crossable(b, c) {
                        next.push(edge(b, c));
                    }
                }
            }
            Node::E(a, b) => {
                for (p, q) in [(a, b), (b, a)] {
                    let Some(&f) = w.he.get(&(p, q)) else { continue };
                    let c = third(w.tris[f as usize], p, q);
                    if open(c) {
                        next.push(Node::V(c));
                    }
                    for (r, s) in [(p, c), (c, q)] {
                        if crossable(r, s) {
                            next.push(edge(r, s));
                        }
                    }
                }
            }
        }
        for y in next {
            let extra = if matches!(y, Node::E(..)) { penalty } else { 0.0 };
            out.push((y, d + at(x).distance(at(y)) + extra));
        }
    })
}

/// The share of the first half of a cut disc: of its interior vertices (what later paths
/// consume; smoothed by one on each side) when the disc has some, else of its input faces.
fn share(
    w: &Work,
    piece: &Piece,
    c: &[u32],
    i: usize,
    j: usize,
    path: &[u32],
    mass: f64,
) -> Result<f64, RecursiveError> {
    let (one, two) = halves(c, i, j, path);
    let faces = w.disc(&one)?;
    if piece.comp.is_empty() {
        return Ok((w.mass(&faces) / mass).clamp(1e-9, 1.0 - 1e-9));
    }
    // A triangulated disc with F faces and n boundary vertices has (F − n + 2) / 2 inside.
    let inner = |f: usize, n: usize| (f as f64 - n as f64 + 2.0) / 2.0;
    let i1 = inner(faces.len(), one.len());
    let i2 = inner(piece.faces.len() - faces.len(), two.len());
    Ok((i1 + 1.0) / (i1 + i2 + 2.0))
}

/// The number of flat regions of a set of faces: classes of faces joined across edges that
/// are not creases ([`crease`]). Each ends as (at least) one piece of the recursion, so it
/// counts the cuts a disc still needs: a face of a curved mesh is one region, a flat CAD
/// face or a fan cap of many coplanar triangles is one too.
fn flat_regions(w: &Work, faces: &[u32]) -> usize {
    let index: HashMap<u32, u32> = faces.iter().enumerate().map(|(k, &f)| (f, k as u32)).collect();
    let mut parent: Vec<u32> = (0..faces.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    let mut regions = faces.len();
    for (k, &f) in faces.iter().enumerate() {
        let t = w.tris[f as usize];
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let Some(&g) = w.he.get(&(b, a)) else { continue };
            let Some(&l) = index.get(&g) else { continue };
            if (l as usize) < k || crease(w, a, b) {
                continue;
            }
            let (x, y) = (root(&mut parent, k as u32), root(&mut parent, l));
            if x != y {
                parent[x as usize] = y;
                regions -= 1;
            }
        }
    }
    regions
}

/// Any split (the chapter's rule, with new paths where an object has none): see
/// [`choose_split`] and [`make_path`].
fn any_split(
    n: usize,
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &mut Work,
    wb: &mut Work,
) -> Result<(usize, usize, Vec<u32>, Vec<u32>), RecursiveError> {
    let (i, j, ra, rb) = choose_split(n, ca, cb, pa, pb, wa, wb)?;
    let mut path_a = match ra {
        Route::Make => None,
        r => pa.path(wa, ca[i], ca[j], r == Route::Interior),
    };
    if path_a.is_none() {
        path_a = Some(make_path(wa, pa, ca[i], ca[j])?);
    }
    let mut path_b = match rb {
        Route::Make => None,
        r => pb.path(wb, cb[i], cb[j], r == Route::Interior),
    };
    if path_b.is_none() {
        path_b = Some(make_path(wb, pb, cb[i], cb[j])?);
    }
    Ok((i, j, path_a.unwrap_or_default(), path_b.unwrap_or_default()))
}

/// The merged mesh from the association and the output triangles.
fn finish(
    a: &Mesh,
    b: &Mesh,
    wa: &Work,
    wb: &Work,
    assoc: &Assoc,
    out_tris: Vec<[u32; 3]>,
) -> Result<MergedMesh, RecursiveError> {
    let na = a.vertex_count() as u32;
    let nb = b.vertex_count() as u32;
    let mut positions_a = Vec::with_capacity(assoc.pairs.len());
    let mut positions_b = Vec::with_capacity(assoc.pairs.len());
    let mut provenance = Vec::with_capacity(assoc.pairs.len());
    for (c, &(va, vb)) in assoc.pairs.iter().enumerate() {
        if let Some(&(pa, pb)) = assoc.free.get(&(c as u32)) {
            positions_a.push(pa);
            positions_b.push(pb);
            provenance.push(Provenance::Inserted);
            continue;
        }
        positions_a.push(assoc.position(c as u32, Side::A, wa, wb));
        positions_b.push(assoc.position(c as u32, Side::B, wa, wb));
        provenance.push(match (va != u32::MAX && va < na, vb != u32::MAX && vb < nb) {
            (true, true) => Provenance::Both(va, vb),
            (true, false) => Provenance::A(va),
            (false, true) => Provenance::B(vb),
            (false, false) => Provenance::Inserted,
        });
    }
    if out_tris.iter().flatten().any(|&c| c == u32::MAX) {
        return Err(internal("a vertex of an output triangle was never associated"));
    }
    if let Some(v) = (0..wa.originals).find(|&v| assoc.of_a.get(v).is_none_or(|&c| c == u32::MAX)) {
        return Err(internal(format!("vertex {v} of A is in no output triangle")));
    }
    if let Some(v) = (0..wb.originals).find(|&v| assoc.of_b.get(v).is_none_or(|&c| c == u32::MAX)) {
        return Err(internal(format!("vertex {v} of B is in no output triangle")));
    }
    Ok(MergedMesh { triangles: out_tris, positions_a, positions_b, provenance, crossings: 0 })
}

fn check_landmarks(l: &[(u32, u32)], na: usize, nb: usize) -> Result<(), RecursiveError> {
    if l.len() < 3 {
        return Err(RecursiveError::Landmark {
            pair: l.len(),
            what: format!("recursive subdivision needs at least 3 landmark pairs, got {}", l.len()),
        });
    }
    let (mut sa, mut sb) = (HashSet::default(), HashSet::default());
    for (k, &(x, y)) in l.iter().enumerate() {
        if x as usize >= na || y as usize >= nb {
            return Err(RecursiveError::Landmark {
                pair: k,
                what: format!("vertex ({x}, {y}) out of range (A has {na}, B has {nb} vertices)"),
            });
        }
        if !sa.insert(x) || !sb.insert(y) {
            return Err(RecursiveError::Landmark { pair: k, what: "vertex used twice".into() });
        }
    }
    Ok(())
}

/// The last step for a pair of discs without interior vertices (two triangulations of one
/// polygon): their common refinement. The polygon is in convex position combinatorially, so
/// a diagonal of A crosses one of B exactly when their ends interleave around the boundary,
/// and the crossings along a diagonal are ordered by their ends; no geometry decides
/// anything. A crossing lies on its diagonal on each object (evenly spaced in that order, the
/// only constraint being the order), every cell lies inside one face of each object and is
/// fanned from the corner that maximises its smallest triangle on both (or from a new centre
/// vertex when a fan would be degenerate).
#[allow(
    clippy::too_many_arguments,
    reason = "the two objects' pieces, work meshes and the outputs"
)]
fn overlay_polygons(
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
    assoc: &mut Assoc,
    out: &mut Vec<[u32; 3]>,
    floors: (f64, f64),
    max_crossings: usize,
) -> Result<(), RecursiveError> {
    // With the input edges only, each cell lies in one input face of each object. Where the
    // piece's boundary bends inside an input face (a made path) that face's part need not be
    // convex: then the cells are checked (the triangles must cover both pieces exactly, by
    // area) and the overlay is redone with every edge.
    let (pairs, start) = (assoc.pairs.len(), out.len());
    let area = |q: DVec3, r: DVec3, s: DVec3| (r - q).cross(s - q).length();
    let covers = |w: &Work, piece: &Piece, side: Side, assoc: &Assoc, out: &[[u32; 3]]| {
        let floor = if side == Side::A { floors.0 } else { floors.1 };
        let want: f64 = piece
            .faces
            .iter()
            .map(|&f| {
                let [x, y, z] = w.tris[f as usize].map(|v| w.pos[v as usize]);
                area(x, y, z)
            })
            .sum();
        let mut got = 0.0;
        for t in out {
            let [x, y, z] = t.map(|c| assoc.position(c, side, wa, wb));
            let a = area(x, y, z);
            // Three points on one side of an input face (a diagonal of the other object
            // joining two of them) make a flat cell.
            if a <= floor {
                return false;
            }
            got += a;
        }
        (got - want).abs() <= 1e-9 * want
    };
    let mut only = (true, true);
    loop {
        overlay_with(ca, cb, pa, pb, wa, wb, assoc, out, only, floors, max_crossings)?;
        let ok_a = covers(wa, pa, Side::A, assoc, &out[start..]);
        let ok_b = covers(wb, pb, Side::B, assoc, &out[start..]);
        if (ok_a && ok_b) || only == (false, false) {
            return Ok(());
        }
        out.truncate(start);
        assoc.truncate(pairs);
        let next = (only.0 && ok_a, only.1 && ok_b);
        // A side that fails with every edge too: the other side keeps every edge as well.
        only = if next == only { (false, false) } else { next };
    }
}

/// [`overlay_polygons`] with the input edges only (`input_only`) or every edge.
#[allow(
    clippy::too_many_arguments,
    reason = "the two objects' pieces, work meshes and the outputs"
)]
fn overlay_with(
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
    assoc: &mut Assoc,
    out: &mut Vec<[u32; 3]>,
    input_only: (bool, bool),
    floors: (f64, f64),
    max_crossings: usize,
) -> Result<(), RecursiveError> {
    let n = ca.len();
    let diagonals = |c: &[u32],
                     piece: &Piece,
                     w: &Work,
                     input_only: bool|
     -> Result<Vec<(usize, usize)>, RecursiveError> {
        let index: HashMap<u32, usize> = c.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        let mut d = Vec::new();
        for &f in &piece.faces {
            for e in 0..3 {
                let t = w.tris[f as usize];
                let (Some(&x), Some(&y)) = (index.get(&t[e]), index.get(&t[(e + 1) % 3])) else {
                    return Err(internal("a polygon piece has an interior vertex"));
                };
                let (p, q) = (x.min(y), x.max(y));
                // Only edges of the input: the others lie inside an input face, whose
                // parts are one flat convex region (the cells there need no crossing).
                if q - p != 1
                    && !(p == 0 && q == n - 1)
                    && (!input_only || w.original_edge(t[e], t[(e + 1) % 3]))
                {
                    d.push((p, q));
                }
            }
        }
        d.sort_unstable();
        d.dedup();
        Ok(d)
    };
    // A flat piece (all faces in one plane: pieces inside one original face, coplanar CAD
    // faces) may take the other object's triangulation unchanged, when that stays positively
    // oriented in its plane: no crossing is needed, and the surface is the same.
    let index_a: HashMap<u32, usize> = ca.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let index_b: HashMap<u32, usize> = cb.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let triples =
        |piece: &Piece, w: &Work, index: &HashMap<u32, usize>| -> Option<Vec<[usize; 3]>> {
            piece
                .faces
                .iter()
                .map(|&f| {
                    let t = w.tris[f as usize];
                    Some([index.get(&t[0])?, index.get(&t[1])?, index.get(&t[2])?].map(|x| *x))
                })
                .collect()
        };
    if let (Some(ta), Some(tb)) = (triples(pa, wa, &index_a), triples(pb, wb, &index_b)) {
        let qa: Vec<DVec3> = ca.iter().map(|&v| wa.pos[v as usize]).collect();
        let qb: Vec<DVec3> = cb.iter().map(|&v| wb.pos[v as usize]).collect();
        for (own, other, q_other, floor) in [(&tb, &ta, &qb, floors.1), (&ta, &tb, &qa, floors.0)] {
            if let Some(normal) = flat_normal(own, q_other)
                && other.iter().all(|t| {
                    let n = (q_other[t[1]] - q_other[t[0]]).cross(q_other[t[2]] - q_other[t[0]]);
                    n.dot(normal) > 1e-6 * n.length_squared().max(0.0).sqrt() * normal.length()
                        && n.length() > floor
                })
            {
                for t in other {
                    out.push(t.map(|k| assoc.of_a[ca[k] as usize]));
                }
                return Ok(());
            }
        }
    }
    let da = diagonals(ca, pa, wa, input_only.0)?;
    let db = diagonals(cb, pb, wb, input_only.1)?;
    let strictly_inside = |p: usize, q: usize, r: usize| p < r && r < q;
    // Crossings: (index in da, index in db).
    let mut xs: Vec<(usize, usize)> = Vec::new();
    for (ia, &(p, q)) in da.iter().enumerate() {
        for (ib, &(r, s)) in db.iter().enumerate() {
            if [r, s].iter().any(|&x| x == p || x == q) {
                continue;
            }
            if strictly_inside(p, q, r) != strictly_inside(p, q, s) {
                xs.push((ia, ib));
            }
        }
        if xs.len() > max_crossings {
            return Err(RecursiveError::TooLarge { crossings: xs.len(), limit: max_crossings });
        }
    }
    // Order along a diagonal p→q of the chords (r, s) crossing it: by the end inside (p, q),
    // nearest p first, then by the other end, nearest p (going backwards) first.
    let key = |p: usize, q: usize, r: usize, s: usize| {
        let (inner, outer) = if strictly_inside(p, q, r) { (r, s) } else { (s, r) };
        ((inner + n - p) % n, n - (outer + n - q) % n)
    };
    let mut along_a: Vec<Vec<usize>> = vec![Vec::new(); da.len()];
    let mut along_b: Vec<Vec<usize>> = vec![Vec::new(); db.len()];
    for (x, &(ia, ib)) in xs.iter().enumerate() {
        along_a[ia].push(x);
        along_b[ib].push(x);
    }
    for (ia, list) in along_a.iter_mut().enumerate() {
        let (p, q) = da[ia];
        list.sort_by_key(|&x| {
            let (r, s) = db[xs[x].1];
            key(p, q, r, s)
        });
    }
    for (ib, list) in along_b.iter_mut().enumerate() {
        let (r, s) = db[ib];
        list.sort_by_key(|&x| {
            let (p, q) = da[xs[x].0];
            key(r, s, p, q)
        });
    }
    let mut rank_a = vec![0usize; xs.len()];
    let mut rank_b = vec![0usize; xs.len()];
    for list in &along_a {
        for (k, &x) in list.iter().enumerate() {
            rank_a[x] = k;
        }
    }
    for list in &along_b {
        for (k, &x) in list.iter().enumerate() {
            rank_b[x] = k;
        }
    }
    // Planar graph: polygon vertices 0..n, crossings n.. .
    let xv = |x: usize| n + x;
    let first_from = |k: usize, j: usize| -> usize {
        let (p, q) = (k.min(j), k.max(j));
        let in_a = da.binary_search(&(p, q)).ok();
        let in_b = db.binary_search(&(p, q)).ok();
        let list = match (in_a, in_b) {
            (Some(ia), None) => &along_a[ia],
            (None, Some(ib)) => &along_b[ib],
            _ => return j,
        };
        match (list.first(), list.last()) {
            (Some(&f), Some(&l)) => xv(if k == p { f } else { l }),
            _ => j,
        }
    };
    let mut rot: Vec<Vec<usize>> = Vec::with_capacity(n + xs.len());
    for k in 0..n {
        let mut targets: Vec<usize> = vec![(k + 1) % n, (k + n - 1) % n];
        for &(p, q) in da.iter().chain(&db) {
            if p == k {
                targets.push(q);
            } else if q == k {
                targets.push(p);
            }
        }
        targets.sort_by_key(|&j| (j + n - k) % n);
        targets.dedup();
        rot.push(targets.into_iter().map(|j| first_from(k, j)).collect());
    }
    for (x, &(ia, ib)) in xs.iter().enumerate() {
        let ((p, q), (r, s)) = (da[ia], db[ib]);
        let (la, lb) = (&along_a[ia], &along_b[ib]);
        let (ka, kb) = (rank_a[x], rank_b[x]);
        let prev_a = if ka == 0 { p } else { xv(la[ka - 1]) };
        let next_a = if ka + 1 == la.len() { q } else { xv(la[ka + 1]) };
        let prev_b = if kb == 0 { r } else { xv(lb[kb - 1]) };
        let next_b = if kb + 1 == lb.len() { s } else { xv(lb[kb + 1]) };
        // r on the right of p→q (the polygon is counter-clockwise).
        rot.push(if strictly_inside(p, q, r) {
            vec![next_a, next_b, prev_a, prev_b]
        } else {
            vec![next_a, prev_b, prev_a, next_b]
        });
    }
    // Faces: orbits of next(u→v) = v→(neighbour of v after u), counter-clockwise.
    let nv = rot.len();
    let mut seen: HashSet<(usize, usize)> = HashSet::default();
    let mut cells: Vec<Vec<usize>> = Vec::new();
    for v in 0..nv {
        for &w0 in &rot[v] {
            if seen.contains(&(v, w0)) {
                continue;
            }
            let mut cell = Vec::new();
            let (mut u, mut w) = (v, w0);
            while seen.insert((u, w)) {
                cell.push(u);
                let Some(iu) = rot[w].iter().position(|&z| z == u) else {
                    return Err(internal("polygon overlay rotation is not symmetric"));
                };
                let d = rot[w].len();
                let nxt = rot[w][(iu + d - 1) % d];
                u = w;
                w = nxt;
                if cell.len() > 4 * nv + 8 {
                    return Err(internal("polygon overlay face does not close"));
                }
            }
            cells.push(cell);
        }
    }
    // The outer face runs around the boundary backwards.
    let outer = |c: &[usize]| c.len() == n && (0..n).all(|k| c[(k + 1) % n] == (c[k] + n - 1) % n);
    let outer_count = cells.iter().filter(|c| outer(c)).count();
    if outer_count != 1 {
        return Err(internal(format!("polygon overlay has {outer_count} outer faces")));
    }
    let edges: usize = rot.iter().map(Vec::len).sum::<usize>() / 2;
    if nv as i64 - edges as i64 + cells.len() as i64 != 2 {
        return Err(internal("polygon overlay Euler characteristic"));
    }
    // Common ids and positions.
    let mut id = Vec::with_capacity(nv);
    let mut qa = Vec::with_capacity(nv);
    let mut qb = Vec::with_capacity(nv);
    for k in 0..n {
        id.push(assoc.of_a[ca[k] as usize]);
        qa.push(wa.pos[ca[k] as usize]);
        qb.push(wb.pos[cb[k] as usize]);
    }
    for (x, &(ia, ib)) in xs.iter().enumerate() {
        let ((p, q), (r, s)) = (da[ia], db[ib]);
        let ta = (rank_a[x] + 1) as f64 / (along_a[ia].len() + 1) as f64;
        let tb = (rank_b[x] + 1) as f64 / (along_b[ib].len() + 1) as f64;
        let pa = wa.pos[ca[p] as usize].lerp(wa.pos[ca[q] as usize], ta);
        let pb = wb.pos[cb[r] as usize].lerp(wb.pos[cb[s] as usize], tb);
        id.push(assoc.add_free(pa, pb));
        qa.push(pa);
        qb.push(pb);
    }
    let area =
        |q: &[DVec3], i: usize, j: usize, k: usize| (q[j] - q[i]).cross(q[k] - q[i]).length();
    for cell in cells.iter().filter(|c| !outer(c)) {
        let m = cell.len();
        if m < 3 {
            return Err(internal("polygon overlay cell with fewer than 3 corners"));
        }
        let mut best = (f64::NEG_INFINITY, 0usize);
        for apex in 0..m {
            let mut worst = f64::INFINITY;
            for s in 1..m - 1 {
                let (i, j, k) = (cell[apex], cell[(apex + s) % m], cell[(apex + s + 1) % m]);
                worst = worst.min(area(&qa, i, j, k)).min(area(&qb, i, j, k));
            }
            if worst > best.0 {
                best = (worst, apex);
            }
        }
        // A cell lies in one face (or input face) of each object, so it is planar at both
        // ends, but not always convex (a piece of a flat face bounded by bent paths): where
        // the fan folds at an end, ears positive at both ends.
        let folds = |q: &[DVec3]| {
            let normal = fan_normal(cell, q);
            (1..m - 1).any(|s| {
                let (i, j, k) = (cell[best.1], cell[(best.1 + s) % m], cell[(best.1 + s + 1) % m]);
                (q[j] - q[i]).cross(q[k] - q[i]).dot(normal) <= 0.0
            })
        };
        if (folds(&qa) || folds(&qb))
            && let Some(tris) = ears_both(cell, &qa, &qb)
        {
            out.extend(tris.into_iter().map(|t| t.map(|k| id[k])));
            continue;
        }
        let scale =
            |q: &[DVec3]| cell.iter().map(|&i| q[i].distance(q[cell[0]])).fold(0.0f64, f64::max);
        let tiny = 1e-9 * scale(&qa).powi(2).min(scale(&qb).powi(2));
        if m > 3 && best.0 <= tiny {
            let ca_ = cell.iter().map(|&i| qa[i]).sum::<DVec3>() / m as f64;
            let cb_ = cell.iter().map(|&i| qb[i]).sum::<DVec3>() / m as f64;
            let c = assoc.add_free(ca_, cb_);
            for s in 0..m {
                out.push([id[cell[s]], id[cell[(s + 1) % m]], c]);
            }
        } else {
            let apex = best.1;
            for s in 1..m - 1 {
                out.push([id[cell[apex]], id[cell[(apex + s) % m]], id[cell[(apex + s + 1) % m]]]);
            }
        }
    }
    Ok(())
}

/// Twice the vector area of the polygon `cell` (indices into `q`): the sum of the cross
/// products of its fan from the first corner (Newell's normal, unnormalised).
fn fan_normal(cell: &[usize], q: &[DVec3]) -> DVec3 {
    let o = q[cell[0]];
    (1..cell.len() - 1).fold(DVec3::ZERO, |acc, s| acc + (q[cell[s]] - o).cross(q[cell[s + 1]] - o))
}

/// A triangulation of the planar polygon `cell` (indices into both position lists) that is
/// positively oriented at both ends, by ear clipping: an ear is a corner whose triangle is
/// positive at both ends (against each end's polygon normal) and holds no other corner at
/// either end. `None` when no ear is left before the end.
fn ears_both(cell: &[usize], qa: &[DVec3], qb: &[DVec3]) -> Option<Vec<[usize; 3]>> {
    let (na, nb) = (fan_normal(cell, qa).try_normalize()?, fan_normal(cell, qb).try_normalize()?);
    let size = |q: &[DVec3]| cell.iter().map(|&i| q[i].distance(q[cell[0]])).fold(0.0, f64::max);
    let (ta, tb) = (1e-9 * size(qa).powi(2), 1e-9 * size(qb).powi(2));
    let orient = |q: &[DVec3], n: DVec3, i: usize, j: usize, k: usize| {
        (q[j] - q[i]).cross(q[k] - q[i]).dot(n)
    };
    let mut left: Vec<usize> = cell.to_vec();
    let mut out = Vec::with_capacity(cell.len() - 2);
    while left.len() > 3 {
        let m = left.len();
        let ear = (0..m).find(|&s| {
            let (i, j, k) = (left[(s + m - 1) % m], left[s], left[(s + 1) % m]);
            [(qa, na, ta), (qb, nb, tb)].iter().all(|&(q, n, t)| {
                orient(q, n, i, j, k) > t
                    && left.iter().all(|&p| {
                        p == i
                            || p == j
                            || p == k
                            || orient(q, n, i, j, p) < 0.0
                            || orient(q, n, j, k, p) < 0.0
                            || orient(q, n, k, i, p) < 0.0
                    })
            })
        })?;
        out.push([left[(ear + m - 1) % m], left[ear], left[(ear + 1) % m]]);
        left.remove(ear);
    }
    let (i, j, k) = (left[0], left[1], left[2]);
    (orient(qa, na, i, j, k) > ta && orient(qb, nb, i, j, k) > tb).then_some(())?;
    out.push([i, j, k]);
    Some(out)
}

/// The common normal of triangles (index triples into `q`) that all lie in one plane (to
/// `1e-13` of their size), or `None`.
fn flat_normal(tris: &[[usize; 3]], q: &[DVec3]) -> Option<DVec3> {
    let normal =
        tris.iter().fold(DVec3::ZERO, |acc, t| acc + (q[t[1]] - q[t[0]]).cross(q[t[2]] - q[t[0]]));
    let unit = normal.try_normalize()?;
    let origin = q[tris.first()?[0]];
    let size = tris.iter().flatten().map(|&k| q[k].distance(origin)).fold(0.0f64, f64::max);
    tris.iter().flatten().all(|&k| unit.dot(q[k] - origin).abs() <= 1e-13 * size).then_some(unit)
}

/// A pair of associated discs where the `coarse` object's disc is a flat convex polygon with
/// no interior vertex: the other object's disc is mapped into it (§4.4.5's "these vertices
/// must be added": here inside the flat polygon rather than on its edges).
struct FlatTask {
    /// The object whose disc is kept (its faces are the output triangles).
    fine: Side,
    /// The boundary of the disc, as vertices of the fine object's work mesh.
    cycle: Vec<u32>,
    /// The boundary on the coarse object.
    poly: FlatPolygon,
}

/// A flat, weakly convex, counter-clockwise polygon in its plane.
struct FlatPolygon {
    origin: DVec3,
    u: DVec3,
    v: DVec3,
    /// The corners in 3D (on the coarse object) and in the plane.
    p: Vec<DVec3>,
    q: Vec<DVec2>,
    /// The straight sides each vertex lies on (two at a corner, more after cuts).
    sides: Vec<Vec<usize>>,
    /// A number for the next side made by a cut.
    next_side: usize,
}

impl FlatPolygon {
    /// The polygon through `p` (counter-clockwise seen from outside), or `None` when the
    /// points are not in one plane (to `1e-14` of their size), not weakly convex or winding
    /// more than once.
    fn new(p: &[DVec3]) -> Option<FlatPolygon> {
        let n = p.len();
        if n < 3 {
            return None;
        }
        let origin = p[0];
        let normal =
            (0..n).fold(DVec3::ZERO, |acc, k| acc + (p[k] - origin).cross(p[(k + 1) % n] - origin));
        let w = normal.try_normalize()?;
        let size = p.iter().map(|x| x.distance(origin)).fold(0.0f64, f64::max);
        if p.iter().any(|x| w.dot(*x - origin).abs() > 1e-13 * size) {
            return None;
        }
        let u = (p[1] - origin).reject_from(w).try_normalize()?;
        let v = w.cross(u);
        let q: Vec<DVec2> =
            p.iter().map(|x| DVec2::new((*x - origin).dot(u), (*x - origin).dot(v))).collect();
        let mut corner = vec![false; n];
        let mut winding = 0.0;
        for k in 0..n {
            let e1 = q[k] - q[(k + n - 1) % n];
            let e2 = q[(k + 1) % n] - q[k];
            let (l1, l2) = (e1.length(), e2.length());
            if l1 == 0.0 || l2 == 0.0 {
                return None;
            }
            let cross = e1.perp_dot(e2);
            // Points on one straight side are collinear up to the rounding of their
            // coordinates (about 1e-16 of the polygon's size).
            let tol = 1e-13 * size * (l1 + l2) + 1e-12 * l1 * l2;
            if cross < -tol {
                return None;
            }
            corner[k] = cross > tol;
            if !corner[k] && e1.dot(e2) < 0.0 {
                return None;
            }
            winding += cross.atan2(e1.dot(e2));
        }
        let area2 = (0..n).map(|k| q[k].perp_dot(q[(k + 1) % n])).sum::<f64>();
        let corners = corner.iter().filter(|&&c| c).count();
        if (winding - std::f64::consts::TAU).abs() > 1e-6
            || corners < 3
            || area2 <= 1e-9 * size * size
        {
            return None;
        }
        let first = corner.iter().position(|&c| c)?;
        let mut sides = vec![Vec::new(); n];
        let mut side = 0usize;
        let count = corner.iter().filter(|&&c| c).count();
        for s in 0..n {
            let k = (first + s) % n;
            if corner[k] {
                sides[k] = vec![(side + count - 1) % count, side];
                side += 1;
            } else {
                sides[k] = vec![side - 1];
            }
        }
        Some(FlatPolygon { origin, u, v, p: p.to_vec(), q, sides, next_side: count })
    }

    /// The chords between corners `i < j` on different sides (one corner in `step` as `i`,
    /// at most 160 of them), each with the share of the polygon's area on the side of corners
    /// `i..=j`, strictly between 0 and 1: `(|share − ½|, i, j, share)`, most even first.
    fn chords(&self) -> Vec<(f64, usize, usize, f64)> {
        let n = self.q.len();
        // Areas from coordinates relative to the polygon's first corner (absolute ones cancel
        // catastrophically on small pieces far from the plane's origin, as pieces cut from a
        // large flat face are).
        let q0 = self.q[0];
        let cross: Vec<f64> =
            (0..n).map(|k| (self.q[k] - q0).perp_dot(self.q[(k + 1) % n] - q0)).collect();
        let total: f64 = cross.iter().sum();
        let step = n.div_ceil(160).max(1);
        let mut candidates = Vec::new();
        for i in (0..n).step_by(step) {
            let mut acc = 0.0;
            for d in 1..n - 1 {
                acc += cross[(i + d - 1) % n];
                let j = (i + d) % n;
                if d < 2 || j < i || self.share_side(i, j) {
                    continue;
                }
                // Twice the area of corners i..=j: the fan from q0 over i..j, closed by the
                // triangle (q0, q[j], q[i]).
                let part = acc + (self.q[j] - q0).perp_dot(self.q[i] - q0);
                let ratio = part / total;
                if ratio <= 0.0 || ratio >= 1.0 {
                    continue;
                }
                candidates.push(((ratio - 0.5).abs(), i, j, ratio));
            }
        }
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        candidates
    }

    fn share_side(&self, i: usize, j: usize) -> bool {
        self.sides[i].iter().any(|s| self.sides[j].contains(s))
    }

    fn project(&self, x: DVec3) -> DVec2 {
        DVec2::new((x - self.origin).dot(self.u), (x - self.origin).dot(self.v))
    }
}

/// Whether a disc can be mapped into `poly` with straight edges: no edge between two
/// non-consecutive boundary vertices on one straight side.
fn no_side_chords(piece: &Piece, cycle: &[u32], poly: &FlatPolygon) -> bool {
    side_chords(piece, cycle, poly).is_empty()
}

/// The edges of a disc between two non-consecutive boundary vertices on one straight side of
/// `poly` (sorted, each once). Mapped into the polygon such an edge would lie on the side, and
/// a triangle with all its corners on one side (a *flap*, for instance between a path along
/// the side and a chord of it) would be degenerate.
fn side_chords(piece: &Piece, cycle: &[u32], poly: &FlatPolygon) -> Vec<(u32, u32)> {
    let n = cycle.len();
    let index: HashMap<u32, usize> = cycle.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let mut out = Vec::new();
    for (&x, list) in &piece.adj {
        let Some(&i) = index.get(&x) else { continue };
        for &y in list {
            let Some(&j) = index.get(&y) else { continue };
            let consecutive = (i + 1) % n == j || (j + 1) % n == i;
            if x < y && !consecutive && poly.share_side(i, j) {
                out.push((x, y));
            }
        }
    }
    out.sort_unstable();
    out
}

/// The edges of a disc to split before it can be mapped into the flat polygon `poly`: its side
/// chords ([`side_chords`]), and, when it has no interior vertex (so nothing can move), the
/// diagonals of its triangles that come out too small in the polygon. Split at their
/// midpoints (Steiner points inside the fine object's surface), they become interior vertices,
/// which Tutte's embedding places inside the polygon.
fn steiner_edges(
    pf: &Piece,
    cf: &[u32],
    poly: &FlatPolygon,
    wf: &Work,
    floor: f64,
) -> Vec<(u32, u32)> {
    let mut chords = side_chords(pf, cf, poly);
    if chords.is_empty() && pf.comp.is_empty() && tutte(pf, cf, poly, wf, false, floor).is_none() {
        let index: HashMap<u32, usize> = cf.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        let m = cf.len();
        let size = poly.q.iter().map(|p| p.distance(poly.q[0])).fold(0.0f64, f64::max);
        let tiny = (1e-12 * size * size).max(floor);
        for &f in &pf.faces {
            let t = wf.tris[f as usize];
            let [x, y, z] = t.map(|v| poly.q[index.get(&v).copied().unwrap_or(0)]);
            if geom::predicates::orient2d(x, y, z) > tiny {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (Some(&i), Some(&j)) = (index.get(&a), index.get(&b)) else { continue };
                if (i + 1) % m != j && (j + 1) % m != i {
                    chords.push((a.min(b), a.max(b)));
                }
            }
        }
        chords.sort_unstable();
        chords.dedup();
    }
    chords
}

/// Splits the side chords ([`side_chords`]) of the fine disc of a pair whose other disc is a
/// flat convex polygon without interior vertices, at their midpoints (a Steiner point on the
/// fine object, inside its surface): each becomes an interior vertex, which Tutte's embedding
/// then places inside the polygon, so no flap is left. Returns whether an edge was split (the
/// pair must then be looked at again).
fn split_side_chords(
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &mut Work,
    wb: &mut Work,
    floors: (f64, f64),
) -> Result<bool, RecursiveError> {
    for coarse in [Side::B, Side::A] {
        let (cf, pf, cc, pc, wc, wf) = match coarse {
            Side::B => (ca, pa, cb, pb, &*wb, &*wa),
            Side::A => (cb, pb, ca, pa, &*wa, &*wb),
        };
        let floor = if coarse == Side::A { floors.0 } else { floors.1 };
        let Some(poly) = facing_flat_polygon(cc, pc, wc) else { continue };
        let chords = steiner_edges(pf, cf, &poly, wf, floor);
        if chords.is_empty() {
            continue;
        }
        let wf = if coarse == Side::B { wa } else { wb };
        for (x, y) in chords {
            let mid = wf.pos[x as usize].lerp(wf.pos[y as usize], 0.5);
            wf.split_edge_at(x, y, mid)?;
        }
        return Ok(true);
    }
    Ok(false)
}

/// The flat convex polygon of a disc without interior vertices (`cycle`, `piece` of `w`), when
/// it is one and all its faces face the polygon's normal.
fn facing_flat_polygon(cycle: &[u32], piece: &Piece, w: &Work) -> Option<FlatPolygon> {
    if !piece.comp.is_empty() {
        return None;
    }
    let pos: Vec<DVec3> = cycle.iter().map(|&v| w.pos[v as usize]).collect();
    let poly = FlatPolygon::new(&pos)?;
    let normal = poly.u.cross(poly.v);
    let facing = piece.faces.iter().all(|&f| {
        let [x, y, z] = w.tris[f as usize].map(|k| w.pos[k as usize]);
        (y - x).cross(z - x).dot(normal) > 0.0
    });
    facing.then_some(poly)
}

/// The flat task for a pair of discs, when one of them is a flat convex polygon without
/// interior vertices (the other, if it has none either, must not be flat convex itself too;
/// B is tried as the polygon first).
fn flat_task(
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
    floors: (f64, f64),
) -> Option<FlatTask> {
    for coarse in [Side::B, Side::A] {
        let (fine, cf, pf, wf, cc, pc, wc) = match coarse {
            Side::B => (Side::A, ca, pa, wa, cb, pb, wb),
            Side::A => (Side::B, cb, pb, wb, ca, pa, wa),
        };
        let Some(poly) = facing_flat_polygon(cc, pc, wc) else { continue };
        // A disc without interior vertices keeps its triangles: only when none is too thin
        // in the polygon (the overlay does better then).
        let floor = if coarse == Side::A { floors.0 } else { floors.1 };
        if no_side_chords(pf, cf, &poly)
            && (!pf.comp.is_empty() || tutte(pf, cf, &poly, wf, false, floor).is_some())
        {
            return Some(FlatTask { fine, cycle: cf.to_vec(), poly });
        }
    }
    None
}

/// Maps the fine disc of `task` into its flat polygon by Tutte's barycentric embedding
/// (uniform weights: every triangle positive in a convex polygon when no edge joins two points
/// of one straight side). Where that crowds triangles below the size floor (long or branched
/// discs), the disc is first cut along a shortest interior path whose vertices go onto the
/// straight chord between its ends at their normalized distance (Fig. 4.41), the chord chosen
/// so that both sides keep the same density of vertices. Output triangles are the fine
/// object's faces.
fn run_flat(
    task: FlatTask,
    w: &mut Work,
    assoc: &mut Assoc,
    out: &mut Vec<[u32; 3]>,
    floor: f64,
) -> Result<(), RecursiveError> {
    let mut stack = vec![task];
    while let Some(FlatTask { fine, cycle, poly }) = stack.pop() {
        let piece = Piece::new(w, &cycle)?;
        // Where the embedding cannot work (a flap, or triangles without interior vertices that
        // come out too small), Steiner points on the offending diagonals first.
        if tutte(&piece, &cycle, &poly, w, false, floor).is_none() {
            let steiner = steiner_edges(&piece, &cycle, &poly, w, floor);
            if !steiner.is_empty() {
                for (x, y) in steiner {
                    let mid = w.pos[x as usize].lerp(w.pos[y as usize], 0.5);
                    w.split_edge_at(x, y, mid)?;
                }
                stack.push(FlatTask { fine, cycle, poly });
                continue;
            }
        }
        if let Some(placed) = tutte(&piece, &cycle, &poly, w, false, floor) {
            for (v, at) in placed {
                assoc.add_placed(fine, v, at)?;
            }
            out.extend(piece.faces.iter().map(|&f| w.tris[f as usize].map(|v| assoc.of(fine, v))));
            continue;
        }
        if piece.comp.is_empty() {
            // Without interior vertices nothing can move: the triangles stay if they are
            // positive at all.
            if tutte(&piece, &cycle, &poly, w, true, floor)
                .or_else(|| tutte(&piece, &cycle, &poly, w, true, 0.0))
                .is_some()
            {
                out.extend(
                    piece.faces.iter().map(|&f| w.tris[f as usize].map(|v| assoc.of(fine, v))),
                );
                continue;
            }
            return Err(internal("a polygon does not fit its flat partner"));
        }
        // A chord between two boundary vertices on different sides, joined inside, cutting
        // the polygon's area most evenly.
        let candidates = poly.chords();
        // Of the most balanced chords with a path, the one whose path divides the faces in
        // the same ratio as the chord divides the area (so the density of the fine vertices
        // stays even and no part gets crowded), then the most balanced.
        let mut cut: Option<(f64, Vec<u32>, Halves)> = None;
        let mut found = 0;
        for &(_, i, j, ratio) in &candidates {
            let (u, v) = (cycle[i], cycle[j]);
            let path = if piece.adj[&u].binary_search(&v).is_ok() {
                vec![u, v]
            } else if piece.joined(u, v, false).0
                && let Some(p) = piece.path(w, u, v, true)
            {
                p
            } else {
                continue;
            };
            let halves = cut_flat(&poly, &cycle, i, j, &path, w);
            let mut faces = [0usize; 2];
            // A side without interior vertices keeps its triangles as they are: it must fit
            // its polygon (else last resort); a direct diagonal makes one (avoided).
            let mut penalty = if path.len() == 2 { 10.0 } else { 0.0 };
            for (k, (c, q)) in halves.iter().enumerate() {
                faces[k] = w.disc(c)?.len();
                if faces[k] + 2 == c.len() {
                    let sub = Piece::new(w, c)?;
                    if tutte(&sub, c, q, w, false, floor).is_none() {
                        penalty += 100.0;
                    }
                }
            }
            let f1 = faces[0] as f64 / (faces[0] + faces[1]) as f64;
            let mismatch = (f1 / ratio).ln().abs() + ((1.0 - f1) / (1.0 - ratio)).ln().abs();
            let score = mismatch + 0.25 * (f1 - 0.5).abs() + penalty;
            if cut.as_ref().is_none_or(|c| score < c.0) {
                cut = Some((score, path, halves));
            }
            found += 1;
            if found >= 24 && cut.as_ref().is_some_and(|c| c.0 < 10.0) || found >= 64 {
                break;
            }
        }
        // No chord has a path along edges: the most even one gets a new path across the
        // disc ([`make_path`]), its vertices placed on the chord.
        let cut = match (cut, candidates.first()) {
            (None, Some(&(_, i, j, _))) if !piece.comp.is_empty() => {
                let path = make_path(w, &piece, cycle[i], cycle[j])?;
                let halves = cut_flat(&poly, &cycle, i, j, &path, w);
                Some((0.0, path, halves))
            }
            (cut, _) => cut,
        };
        let Some((_, path, halves)) = cut else {
            // Last resort: every triangle strictly positive (Tutte's theorem holds; only the
            // size floor is given up) rather than no result.
            if let Some(placed) = tutte(&piece, &cycle, &poly, w, true, floor)
                .or_else(|| tutte(&piece, &cycle, &poly, w, true, 0.0))
            {
                for (v, at) in placed {
                    assoc.add_placed(fine, v, at)?;
                }
                for &f in &piece.faces {
                    out.push(w.tris[f as usize].map(|v| assoc.of(fine, v)));
                }
                continue;
            }
            return Err(internal("a flat piece has no chord and no valid map"));
        };
        // The path's inner vertices are the last ones of the second half.
        let [(c1, q1), (c2, q2)] = halves;
        let inner = path.len() - 2;
        for k in 0..inner {
            let at = q2.p[q2.p.len() - inner + k];
            assoc.add_placed(fine, c2[c2.len() - inner + k], at)?;
        }
        stack.push(FlatTask { fine, cycle: c2, poly: q2 });
        stack.push(FlatTask { fine, cycle: c1, poly: q1 });
    }
    Ok(())
}

/// The two halves of a flat piece cut along a chord: boundary and polygon of each.
type Halves = [(Vec<u32>, FlatPolygon); 2];

/// The two halves of a flat piece cut along `path` (of the fine disc) from boundary vertex
/// `i` to `j`, whose inner vertices go onto the straight chord at their normalized distance
/// (Fig. 4.41): the half from `i` forward to `j` and back along the path, then the half from
/// `j` forward to `i` and along the path (its inner vertices last, in path order).
fn cut_flat(
    poly: &FlatPolygon,
    cycle: &[u32],
    i: usize,
    j: usize,
    path: &[u32],
    w: &Work,
) -> Halves {
    let n = cycle.len();
    let m = path.len();
    let s = normalized(w, path);
    let on_chord: Vec<DVec3> = (0..m)
        .map(|k| match k {
            0 => poly.p[i],
            k if k == m - 1 => poly.p[j],
            k => poly.p[i].lerp(poly.p[j], s[k]),
        })
        .collect();
    let span = |from: usize, to: usize| (0..=((to + n - from) % n)).map(move |t| (from + t) % n);
    let chord = poly.next_side;
    let half = |from: usize, to: usize, forward: bool| -> (Vec<u32>, FlatPolygon) {
        let mut c: Vec<u32> = span(from, to).map(|k| cycle[k]).collect();
        let mut p: Vec<DVec3> = span(from, to).map(|k| poly.p[k]).collect();
        let mut sides: Vec<Vec<usize>> = span(from, to).map(|k| poly.sides[k].clone()).collect();
        sides[0].push(chord);
        if let Some(last) = sides.last_mut() {
            last.push(chord);
        }
        let inner = 1..m - 1;
        if forward {
            c.extend(&path[inner.clone()]);
            p.extend(&on_chord[inner.clone()]);
        } else {
            c.extend(path[inner.clone()].iter().rev());
            p.extend(on_chord[inner.clone()].iter().rev());
        }
        sides.extend(inner.map(|_| vec![chord]));
        let q = p.iter().map(|x| poly.project(*x)).collect();
        let next_side = chord + 1;
        (c, FlatPolygon { origin: poly.origin, u: poly.u, v: poly.v, p, q, sides, next_side })
    };
    [half(i, j, false), half(j, i, true)]
}

/// Tutte's embedding of `piece` with its boundary fixed at `coarse`: the positions of the
/// interior vertices, when every face comes out positively oriented in the polygon's plane
/// (twice its area above `1e-12` of the polygon's squared size and above `floor`, or only
/// above a tenth of `floor` when `lenient`), else `None`.
fn tutte(
    piece: &Piece,
    cycle: &[u32],
    poly: &FlatPolygon,
    w: &Work,
    lenient: bool,
    floor: f64,
) -> Option<Vec<(u32, DVec3)>> {
    let mut inner: Vec<u32> = piece.comp.keys().copied().collect();
    inner.sort_unstable();
    let index: HashMap<u32, usize> = inner.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    let coarse = &poly.p;
    let fixed: HashMap<u32, DVec3> = cycle.iter().copied().zip(coarse.iter().copied()).collect();
    let mut pos: HashMap<u32, DVec3> = fixed.clone();
    if !inner.is_empty() {
        let mut trip = Vec::new();
        let mut rhs = vec![DVec3::ZERO; inner.len()];
        for (k, v) in inner.iter().enumerate() {
            let nb = &piece.adj[v];
            trip.push((k as u32, k as u32, nb.len() as f64));
            for u in nb {
                if let Some(&l) = index.get(u) {
                    trip.push((k as u32, l as u32, -1.0));
                } else {
                    rhs[k] += *fixed.get(u)?;
                }
            }
        }
        let m = crate::sparse::SymCsr::from_triplets(inner.len(), trip);
        let centre = coarse.iter().sum::<DVec3>() / coarse.len() as f64;
        let mut x = vec![centre; inner.len()];
        m.solve_cg(&rhs, &mut x, 1e-15, 20 * inner.len() + 200);
        for (v, p) in inner.iter().zip(&x) {
            pos.insert(*v, *p);
        }
    }
    let size = poly.q.iter().map(|p| p.distance(poly.q[0])).fold(0.0f64, f64::max);
    // Lenient: down to the degeneracy threshold of `check_interp.py` (a tenth of the floor),
    // never below: a piece that does not fit is an error, not degenerate output.
    let tiny = if lenient { 0.1 * floor } else { (1e-12 * size * size).max(floor) };
    for &f in &piece.faces {
        let [x, y, z] = w.tris[f as usize].map(|v| poly.project(pos[&v]));
        let o = geom::predicates::orient2d(x, y, z);
        if o <= tiny {
            return None;
        }
    }
    Some(inner.iter().map(|v| (*v, pos[v])).collect())
}

/// A flat task whose coarse disc has interior vertices (a face of a CAD mesh with vertices
/// inside it): the fine disc is mapped into the polygon by Tutte's embedding as in
/// [`run_flat`], then each interior vertex of the coarse disc splits the mapped triangle it
/// falls in (on the fine object at the same barycentric coordinates). Emits and returns
/// `true` when everything comes out positive above the size floors; `false` (nothing
/// emitted) otherwise.
#[allow(
    clippy::too_many_arguments,
    reason = "the two objects' pieces, work meshes and the outputs"
)]
fn flat_with_inner(
    ca: &[u32],
    cb: &[u32],
    pa: &Piece,
    pb: &Piece,
    wa: &Work,
    wb: &Work,
    floors: (f64, f64),
    assoc: &mut Assoc,
    out: &mut Vec<[u32; 3]>,
) -> Result<bool, RecursiveError> {
    for coarse in [Side::B, Side::A] {
        let (fine, cf, pf, wf, cc, pc, wc) = match coarse {
            Side::B => (Side::A, ca, pa, wa, cb, pb, wb),
            Side::A => (Side::B, cb, pb, wb, ca, pa, wa),
        };
        if pc.comp.is_empty() {
            continue;
        }
        let pos: Vec<DVec3> = cc.iter().map(|&v| wc.pos[v as usize]).collect();
        let Some(poly) = FlatPolygon::new(&pos) else { continue };
        let normal = poly.u.cross(poly.v);
        let size = poly.q.iter().map(|p| p.distance(poly.q[0])).fold(0.0f64, f64::max);
        let mut inner: Vec<u32> = pc.comp.keys().copied().collect();
        inner.sort_unstable();
        let planar = inner
            .iter()
            .all(|&x| normal.dot(wc.pos[x as usize] - poly.origin).abs() <= 1e-13 * size);
        let facing = pc.faces.iter().all(|&f| {
            let [x, y, z] = wc.tris[f as usize].map(|k| wc.pos[k as usize]);
            (y - x).cross(z - x).dot(normal) > 0.0
        });
        if !planar || !facing || !no_side_chords(pf, cf, &poly) {
            continue;
        }
        let (floor_coarse, floor_fine) =
            if coarse == Side::A { floors } else { (floors.1, floors.0) };
        let Some(placed) = tutte(pf, cf, &poly, wf, false, floor_coarse) else { continue };
        // Local vertices: fine vertices of the disc (boundary and interior), then the coarse
        // interior vertices; positions on the fine object (`pf_`) and in the polygon (`q`).
        let mut local: HashMap<u32, usize> = HashMap::default();
        let mut on_fine: Vec<DVec3> = Vec::new();
        let mut on_coarse: Vec<DVec3> = Vec::new();
        for (k, &v) in cf.iter().enumerate() {
            local.insert(v, on_fine.len());
            on_fine.push(wf.pos[v as usize]);
            on_coarse.push(pos[k]);
        }
        for &(v, at) in &placed {
            local.insert(v, on_fine.len());
            on_fine.push(wf.pos[v as usize]);
            on_coarse.push(at);
        }
        let mut tris: Vec<[usize; 3]> =
            pf.faces.iter().map(|&f| wf.tris[f as usize].map(|v| local[&v])).collect();
        let first_inner = on_fine.len();
        let mut ok = true;
        for &x in &inner {
            let px = poly.project(wc.pos[x as usize]);
            let hit = tris.iter().position(|t| {
                let [a, b, c] = t.map(|k| poly.project(on_coarse[k]));
                let area = geom::predicates::orient2d(a, b, c);
                let l = [
                    geom::predicates::orient2d(b, c, px) / area,
                    geom::predicates::orient2d(c, a, px) / area,
                    geom::predicates::orient2d(a, b, px) / area,
                ];
                l.iter().all(|&s| s > 1e-6)
            });
            let Some(h) = hit else {
                ok = false;
                break;
            };
            let t = tris[h];
            let [a, b, c] = t.map(|k| poly.project(on_coarse[k]));
            let area = geom::predicates::orient2d(a, b, c);
            let l0 = geom::predicates::orient2d(b, c, px) / area;
            let l1 = geom::predicates::orient2d(c, a, px) / area;
            let l2 = 1.0 - l0 - l1;
            let k = on_fine.len();
            on_fine.push(on_fine[t[0]] * l0 + on_fine[t[1]] * l1 + on_fine[t[2]] * l2);
            on_coarse.push(wc.pos[x as usize]);
            tris[h] = [t[0], t[1], k];
            tris.push([t[1], t[2], k]);
            tris.push([t[2], t[0], k]);
        }
        if !ok {
            continue;
        }
        let positive = |q: &[DVec3], t: &[usize; 3], floor: f64| {
            let (a, b, c) = (q[t[0]], q[t[1]], q[t[2]]);
            (b - a).cross(c - a).length() > floor
        };
        if !tris.iter().all(|t| {
            let [a, b, c] = t.map(|k| poly.project(on_coarse[k]));
            geom::predicates::orient2d(a, b, c) > floor_coarse
                && positive(&on_fine, t, floor_fine)
                && positive(&on_coarse, t, floor_coarse)
        }) {
            continue;
        }
        let mut ids: Vec<u32> = cf.iter().map(|&v| assoc.of(fine, v)).collect();
        for &(v, at) in &placed {
            ids.push(assoc.add_placed(fine, v, at)?);
        }
        for (k, &x) in inner.iter().enumerate() {
            ids.push(assoc.add_placed(coarse, x, on_fine[first_inner + k])?);
        }
        out.extend(tris.iter().map(|t| t.map(|k| ids[k])));
        return Ok(true);
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact result passes; a moved vertex (a fold or a gap: the area changes) and a
    /// collapsed triangle are refused, naming the end.
    #[test]
    fn results_with_inexact_ends_are_refused() {
        let a = Mesh::icosphere(1.0, 1);
        let m = MergedMesh {
            triangles: a.triangles(),
            positions_a: a.positions.clone(),
            positions_b: a.positions.clone(),
            provenance: (0..a.vertex_count() as u32).map(|i| Provenance::Both(i, i)).collect(),
            crossings: 0,
        };
        assert_eq!(check_exact_ends(&m, &a, &a), Ok(()));
        // Also far from the origin (a small object at 1e4).
        let far = Mesh::from_triangles(
            a.positions.iter().map(|p| *p * 1e-2 + DVec3::new(1e4, -2e4, 3e4)).collect(),
            &a.triangles(),
        )
        .unwrap();
        let mf = MergedMesh {
            positions_a: far.positions.clone(),
            positions_b: far.positions.clone(),
            ..m.clone()
        };
        assert_eq!(check_exact_ends(&mf, &far, &far), Ok(()));
        let mut moved = m.clone();
        moved.positions_b[3] *= 1.0 + 1e-6;
        match check_exact_ends(&moved, &a, &a) {
            Err(RecursiveError::InexactEnd { object: "B", what }) => {
                assert!(what.contains("surface area"), "{what}");
            }
            r => panic!("{r:?}"),
        }
        let mut collapsed = m.clone();
        let [i, j, _] = a.triangles()[0];
        collapsed.positions_a[i as usize] = collapsed.positions_a[j as usize];
        match check_exact_ends(&collapsed, &a, &a) {
            Err(RecursiveError::InexactEnd { object: "A", what }) => {
                assert!(what.contains("1e-14"), "{what}");
            }
            r => panic!("{r:?}"),
        }
    }

    /// A C-shaped planar cell (a piece of a flat face bounded by bent paths) is visible from
    /// none of its corners, so no fan triangulates it; the ears do, positively at both ends
    /// (B an affine image of A), covering both by area (7 at A, 7 · det at B).
    #[test]
    fn ears_triangulate_a_cell_no_fan_can() {
        let c = [
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (3.0, 2.0),
            (3.0, 3.0),
            (0.0, 3.0),
        ];
        let qa: Vec<DVec3> = c.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect();
        let m = geom::DMat3::from_cols(
            DVec3::new(1.2, 0.1, 0.3),
            DVec3::new(-0.2, 0.9, 0.1),
            DVec3::new(0.0, 0.0, 1.0),
        );
        let qb: Vec<DVec3> = qa.iter().map(|&p| m * p + DVec3::new(5.0, -1.0, 2.0)).collect();
        let cell: Vec<usize> = (0..c.len()).collect();
        let signed = |q: &[DVec3], t: [usize; 3], n: DVec3| {
            (q[t[1]] - q[t[0]]).cross(q[t[2]] - q[t[0]]).dot(n) / 2.0
        };
        let (na, nb) = (DVec3::Z, m.col(0).cross(m.col(1)).normalize());
        let fan_ok = (0..8).any(|apex| {
            (1..7).all(|s| signed(&qa, [apex, (apex + s) % 8, (apex + s + 1) % 8], na) > 0.0)
        });
        assert!(!fan_ok, "some corner sees the whole C");
        let tris = ears_both(&cell, &qa, &qb).expect("ears");
        assert_eq!(tris.len(), 6);
        let (mut area_a, mut area_b) = (0.0, 0.0);
        for &t in &tris {
            let (sa, sb) = (signed(&qa, t, na), signed(&qb, t, nb));
            assert!(sa > 0.0 && sb > 0.0, "{t:?}: {sa} {sb}");
            area_a += sa;
            area_b += sb;
        }
        let det = m.col(0).cross(m.col(1)).length();
        assert!((area_a - 7.0).abs() < 1e-12, "{area_a}");
        assert!((area_b - 7.0 * det).abs() < 1e-12, "{area_b}");
    }

    /// A flap: a fine disc whose triangle (0, 1, 2) has all three corners on one straight side
    /// of its flat partner (the triangle 0, 3, 4 with 1 and 2 on side 0 → 3). Mapped into the
    /// polygon it is degenerate, so no embedding exists (the error "a polygon does not fit its
    /// flat partner"); the Steiner points on the side chords (0, 2) and (0, 3) become interior
    /// vertices, and Tutte's embedding is then positive on every face, inside the polygon.
    #[test]
    fn steiner_points_on_side_chords_let_a_flap_fit_its_flat_partner() {
        let fine = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, -0.3, 0.0),
            DVec3::new(2.0, -0.4, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(1.5, 2.0, 0.0),
        ];
        let mesh = Mesh::from_triangles(fine.to_vec(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]).unwrap();
        let mut w = Work::new(&mesh);
        let cycle = [0u32, 1, 2, 3, 4];
        let coarse: Vec<DVec3> = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.5, 2.0)]
            .iter()
            .map(|&(x, y)| DVec3::new(x, y, 0.0))
            .collect();
        let poly = FlatPolygon::new(&coarse).unwrap();
        let piece = Piece::new(&w, &cycle).unwrap();
        assert!(tutte(&piece, &cycle, &poly, &w, true, 0.0).is_none(), "the flap fits");
        let steiner = steiner_edges(&piece, &cycle, &poly, &w, 1e-12);
        assert_eq!(steiner, vec![(0, 2), (0, 3)]);
        for (x, y) in steiner {
            let mid = w.pos[x as usize].lerp(w.pos[y as usize], 0.5);
            w.split_edge_at(x, y, mid).unwrap();
        }
        let piece = Piece::new(&w, &cycle).unwrap();
        assert_eq!(piece.comp.len(), 2, "two interior vertices");
        assert!(steiner_edges(&piece, &cycle, &poly, &w, 1e-12).is_empty());
        let placed = tutte(&piece, &cycle, &poly, &w, false, 1e-12).expect("embedding");
        for (_, at) in placed {
            let q = poly.project(at);
            assert!(q.y > 0.0 && q.y < 2.0 * (1.0 - (q.x - 1.5).abs() / 1.5), "{q} outside");
        }
    }

    /// A made path across a flat strip of triangles, tilted out of the coordinate planes: its
    /// crossings lie where the straight segment between its ends meets each edge (the 2D
    /// line intersection, closed form), so the pieces it bounds stay convex; midpoints (the
    /// old placement) bend it at every edge.
    #[test]
    fn made_paths_cross_a_flat_region_on_one_straight_line() {
        // Bottom b_k = (2k, 0), top t_k = (2k + 1, 1), k = 0..4; vertices b_k = k, t_k = 4 + k.
        let flat: Vec<DVec2> = (0..4)
            .map(|k| DVec2::new(2.0 * k as f64, 0.0))
            .chain((0..4).map(|k| DVec2::new(2.0 * k as f64 + 1.0, 1.0)))
            .collect();
        let rot = geom::DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.7);
        let lift = |p: DVec2| rot * DVec3::new(p.x, p.y, 0.0) + DVec3::new(0.4, -2.0, 1.5);
        let mut tris = Vec::new();
        for k in 0..3u32 {
            tris.push([k, k + 1, 4 + k]);
            tris.push([4 + k, k + 1, 5 + k]);
        }
        let mesh = Mesh::from_triangles(flat.iter().map(|&p| lift(p)).collect(), &tris).unwrap();
        let w = Work::new(&mesh);
        // From b_0 to t_3: the line y = x / 7 crosses these edges, in order.
        let crossed = [(1, 4), (1, 5), (2, 5), (2, 6), (3, 6)];
        let got = straight_crossings(&w, 0, 7, &crossed);
        let (u, v) = (flat[0], flat[7]);
        for (&(a, b), at) in crossed.iter().zip(&got) {
            let (p, q) = (flat[a as usize], flat[b as usize]);
            let s = (v - u).perp_dot(u - p) / (v - u).perp_dot(q - p);
            assert!(s > 0.0 && s < 1.0, "edge ({a}, {b}): {s}");
            let want = lift(p.lerp(q, s));
            assert!(at.distance(want) < 1e-12, "edge ({a}, {b}): {at} vs {want}");
        }
    }

    /// A sliver triangle 1e-8 across, far (0.45) from the origin of its plane coordinates, as
    /// the pieces cut from a large flat face are, with points on two sides at known
    /// fractions: the chord from the point at `s` on corner 0 → 1 to the point at `t` on
    /// 0 → 2 cuts off a triangle of `s t` of the area (closed form). Absolute coordinates
    /// lost every ratio to cancellation here (no chord at all: the error of `hand × l_block`).
    #[test]
    fn chord_shares_of_a_small_polygon_far_from_its_origin() {
        let o = DVec3::ZERO;
        let (a, b, c) = (o, o + DVec3::new(1e-8, 0.0, 0.0), o + DVec3::new(0.3e-8, 0.9e-8, 0.0));
        let k = 8;
        // 0 (corner a), k − 1 points on a → b, corner b, corner c, k − 1 points on c → a.
        let mut p = vec![a];
        p.extend((1..k).map(|m| a.lerp(b, m as f64 / k as f64)));
        p.push(b);
        p.push(c);
        p.extend((1..k).map(|m| c.lerp(a, m as f64 / k as f64)));
        let mut poly = FlatPolygon::new(&p).unwrap();
        // Plane coordinates from a far origin, as after cuts of a large polygon.
        let far = DVec3::new(-0.43, -0.13, 0.0);
        poly.origin = far;
        poly.q = p.iter().map(|x| poly.project(*x)).collect();
        let chords = poly.chords();
        let n = p.len();
        for m in 1..k {
            for l in 1..k {
                // Corner index of the point at s = m/k on a → b and of t = l/k on a → c.
                let (i, j) = (m, n - l);
                let (s, t) = (m as f64 / k as f64, l as f64 / k as f64);
                let got = chords.iter().find(|x| (x.1, x.2) == (i, j)).map(|x| x.3);
                // Corners i..=j run from the point on a → b round through b and c: the rest
                // of the triangle.
                let want = 1.0 - s * t;
                let got = got.unwrap_or_else(|| panic!("chord ({i}, {j}) missing"));
                assert!((got - want).abs() < 1e-6, "chord ({i}, {j}): {got} vs {want}");
            }
        }
    }
}
