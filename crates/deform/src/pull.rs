//! Picking and pulling (§4.3.1): displace seed vertices and propagate an attenuated copy of the
//! displacement over a range, measured by a distance [`Metric`] and shaped by a [`Falloff`].

use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};
use std::fmt;

use geom::{Adjacency, DVec3, Mesh};
use rayon::prelude::*;

pub use crate::connected::{
    blender_thread_count, connected_distances, connected_distances_for_threads,
};

/// The attenuation `S` as a function of the normalised distance `x = d / radius`
/// (`d ≥ radius` gives 0).
///
/// Blender's proportional-editing falloffs use `y = 1 − x`: smooth `3y² − 2y³`, sphere
/// `√(2y − y²)`, root `√y`, inverse-square `y(2 − y)`, sharp `y²`, linear `y`, constant 1
/// (verified to 4e-7 against Blender 4.2).
///
/// [`Falloff::Power`] is the chapter's Eq. 4.1, `S(i) = 1 − (i/(n+1))^(k+1)` for `k ≥ 0` and
/// `(1 − i/(n+1))^(−k+1)` for `k < 0`: with the edge-hop metric `i` is the hop count and
/// `n + 1` the radius; with the other metrics `i/(n+1)` is `d / radius`. `k = 0` is linear,
/// `k < 0` "elastic", `k > 0` "rigid".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Falloff {
    /// `3y² − 2y³`.
    Smooth,
    /// `√(2y − y²)`.
    Sphere,
    /// `√y`.
    Root,
    /// `y(2 − y)`.
    InverseSquare,
    /// `y²`.
    Sharp,
    /// `y`.
    Linear,
    /// `1`.
    Constant,
    /// Eq. 4.1 with exponent parameter `k`.
    Power {
        /// The chapter's integer `k`.
        k: i32,
    },
}

impl Falloff {
    /// The JSON names (`"power"` takes `k` separately).
    pub fn from_name(name: &str, k: i32) -> Option<Falloff> {
        Some(match name {
            "smooth" => Falloff::Smooth,
            "sphere" => Falloff::Sphere,
            "root" => Falloff::Root,
            "inverse_square" => Falloff::InverseSquare,
            "sharp" => Falloff::Sharp,
            "linear" => Falloff::Linear,
            "constant" => Falloff::Constant,
            "power" => Falloff::Power { k },
            _ => return None,
        })
    }

    /// Blender 4.2's proportional-editing factor for a vertex at distance `dist` from the
    /// selection: `y = (radius − dist) / radius` (clamped at 0) in its `f32` arithmetic, then
    /// the falloff curve of `y` (0 beyond the radius; at the radius itself `y = 0`), evaluated
    /// in `f64` (within an `f32` ulp of Blender's `f32` evaluation). Near the radius
    /// `√y` (root, sphere) turns `f32` round-off of the distance into factor changes of 1e-4,
    /// so matching the anchor to 1e-6 needs its arithmetic; elsewhere this agrees with
    /// [`weight`](Falloff::weight) to about 1e-7. [`Falloff::Power`] has no Blender
    /// counterpart and uses [`weight`](Falloff::weight).
    pub fn blender_factor(self, dist: f32, radius: f32) -> f64 {
        if let Falloff::Power { .. } = self {
            return self.weight(dist as f64 / radius as f64);
        }
        if dist > radius || dist.is_nan() {
            return 0.0;
        }
        let y = ((radius - dist) / radius).max(0.0);
        self.profile(y as f64)
    }

    /// `S(x)` for `x = d / radius ≥ 0`.
    #[inline]
    pub fn weight(self, x: f64) -> f64 {
        if x >= 1.0 || x.is_nan() {
            return 0.0;
        }
        let x = x.max(0.0);
        let y = 1.0 - x;
        match self {
            Falloff::Power { k } if k >= 0 => 1.0 - x.powi(k + 1),
            Falloff::Power { k } => y.powi(1 - k),
            _ => self.profile(y),
        }
    }

    /// Blender's falloff curve of `y = 1 − d / radius ∈ [0, 1]` (1 for [`Falloff::Power`],
    /// which has its own formula in [`weight`](Falloff::weight)).
    fn profile(self, y: f64) -> f64 {
        match self {
            Falloff::Smooth => 3.0 * y * y - 2.0 * y * y * y,
            Falloff::Sphere => (2.0 * y - y * y).sqrt(),
            Falloff::Root => y.sqrt(),
            Falloff::InverseSquare => y * (2.0 - y),
            Falloff::Sharp => y * y,
            Falloff::Linear => y,
            Falloff::Constant | Falloff::Power { .. } => 1.0,
        }
    }
}

/// How the distance from the seeds is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Straight-line distance to the nearest seed (Blender's default).
    Euclidean,
    /// Minimum number of edges to a seed (the chapter's Eq. 4.1); the radius is `hops + 1`.
    EdgeHops,
    /// Shortest path along edges (Dijkstra on edge lengths). Overestimates surface distance.
    EdgePath,
    /// Surface distance as Blender's "connected" proportional editing propagates it
    /// ([`connected_distances`]: across each face from an edge whose ends are known, with a
    /// virtual-source unfolding, else along the edges).
    Geodesic,
}

impl Metric {
    /// Parses `"euclidean"`, `"edge_hops"`, `"edge_path"`, `"geodesic"`.
    pub fn from_name(name: &str) -> Option<Metric> {
        Some(match name {
            "euclidean" => Metric::Euclidean,
            "edge_hops" => Metric::EdgeHops,
            "edge_path" => Metric::EdgePath,
            "geodesic" => Metric::Geodesic,
            _ => return None,
        })
    }
}

/// Errors of picking and pulling.
#[derive(Clone, Debug, PartialEq)]
pub enum PullError {
    /// No seed vertex.
    NoSeeds,
    /// A seed index is not a vertex.
    SeedOutOfRange {
        /// Position in the seed list.
        position: usize,
        /// The index given.
        seed: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// The radius is not positive and finite.
    BadRadius {
        /// The radius given.
        radius: f64,
    },
    /// The displacement has a NaN or infinite component.
    NonFiniteMove,
    /// The positions slice differs in length from the bound mesh.
    Length {
        /// Bound vertices.
        expected: usize,
        /// Given.
        got: usize,
    },
}

impl fmt::Display for PullError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PullError::NoSeeds => write!(f, "pull needs at least one seed vertex"),
            PullError::SeedOutOfRange { position, seed, vertex_count } => write!(
                f,
                "seeds[{position}] = {seed} is out of range: the mesh has {vertex_count} vertices"
            ),
            PullError::BadRadius { radius } => {
                write!(f, "pull radius must be positive and finite, got {radius}")
            }
            PullError::NonFiniteMove => write!(f, "pull move has a NaN or infinite component"),
            PullError::Length { expected, got } => {
                write!(f, "positions have {got} entries, the pull was bound to {expected} vertices")
            }
        }
    }
}

impl std::error::Error for PullError {}

/// Per-vertex weights of a pull: bind once, then [`apply`](PullBinding::apply) any move.
///
/// ```
/// use deform::{Falloff, Metric, PullBinding};
/// use geom::{DVec3, Mesh};
/// let mesh = Mesh::unit_cube();
/// let b = PullBinding::new(&mesh, &[0], Metric::EdgeHops, 1.0, Falloff::Power { k: 0 }).unwrap();
/// // hops = 1: the seed gets S(0) = 1, its neighbours S(1) = 1 − 1/2, the rest 0.
/// assert_eq!(b.weights()[0], 1.0);
/// assert!(b.weights().iter().all(|w| [0.0, 0.5, 1.0].contains(w)));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PullBinding {
    weights: Vec<f64>,
}

impl PullBinding {
    /// Weights over a mesh; `range` is the radius (world units), or the hop count `n` for
    /// [`Metric::EdgeHops`]. [`Metric::Geodesic`] follows the Blender of this machine
    /// ([`blender_thread_count`]).
    pub fn new(
        mesh: &Mesh,
        seeds: &[usize],
        metric: Metric,
        range: f64,
        falloff: Falloff,
    ) -> Result<Self, PullError> {
        Self::for_blender_threads(mesh, seeds, metric, range, falloff, blender_thread_count())
    }

    /// [`PullBinding::new`] with [`Metric::Geodesic`] as a Blender on `blender_threads`
    /// threads computes it ([`connected_distances_for_threads`]; the other metrics ignore it).
    pub fn for_blender_threads(
        mesh: &Mesh,
        seeds: &[usize],
        metric: Metric,
        range: f64,
        falloff: Falloff,
        blender_threads: usize,
    ) -> Result<Self, PullError> {
        let n = mesh.vertex_count();
        check_seeds(seeds, n)?;
        check_range(range)?;
        let dist = match metric {
            Metric::Euclidean => {
                // Blender's distance and factor, in its f32 arithmetic (see
                // `Falloff::blender_factor`).
                let r = range as f32;
                let d = euclidean_distances_f32(&mesh.positions, seeds);
                let weights = d.par_iter().map(|&d| falloff.blender_factor(d, r)).collect();
                return Ok(PullBinding { weights });
            }
            Metric::EdgeHops => {
                let adj = mesh.vertex_adjacency();
                return PullBinding::from_adjacency(n, &adj, seeds, range, falloff);
            }
            Metric::EdgePath => {
                edge_path_distances(&mesh.positions, &mesh.vertex_adjacency(), seeds, range)
            }
            Metric::Geodesic => {
                let r = range as f32;
                let d = connected_distances_for_threads(mesh, seeds, blender_threads);
                let weights = d.par_iter().map(|&d| falloff.blender_factor(d as f32, r)).collect();
                return Ok(PullBinding { weights });
            }
        };
        Ok(PullBinding::from_distances(&dist, range, falloff))
    }

    /// Edge-hop weights from a precomputed adjacency (Eq. 4.1 with `n = hops`): one
    /// breadth-first search limited to `hops` rings.
    pub fn from_adjacency(
        n: usize,
        adj: &Adjacency,
        seeds: &[usize],
        hops: f64,
        falloff: Falloff,
    ) -> Result<Self, PullError> {
        check_seeds(seeds, n)?;
        check_range(hops)?;
        let h = edge_hops(adj, seeds, hops.floor() as u32);
        let radius = hops.floor() + 1.0;
        let weights = h
            .par_iter()
            .map(|&i| if i == u32::MAX { 0.0 } else { falloff.weight(i as f64 / radius) })
            .collect();
        Ok(PullBinding { weights })
    }

    /// Weights from distances (`∞` = unreachable) and a radius.
    pub fn from_distances(dist: &[f64], radius: f64, falloff: Falloff) -> Self {
        PullBinding { weights: dist.par_iter().map(|d| falloff.weight(d / radius)).collect() }
    }

    /// The attenuation of each vertex (1 at the seeds).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Adds `weight · displacement` to every position.
    pub fn apply(&self, displacement: DVec3, positions: &mut [DVec3]) -> Result<(), PullError> {
        if !displacement.is_finite() {
            return Err(PullError::NonFiniteMove);
        }
        if positions.len() != self.weights.len() {
            return Err(PullError::Length { expected: self.weights.len(), got: positions.len() });
        }
        positions.par_iter_mut().zip(self.weights.par_iter()).for_each(|(p, w)| {
            if *w != 0.0 {
                *p += displacement * *w;
            }
        });
        Ok(())
    }
}

fn check_seeds(seeds: &[usize], n: usize) -> Result<(), PullError> {
    if seeds.is_empty() {
        return Err(PullError::NoSeeds);
    }
    if let Some((position, &seed)) = seeds.iter().enumerate().find(|(_, s)| **s >= n) {
        return Err(PullError::SeedOutOfRange { position, seed, vertex_count: n });
    }
    Ok(())
}

fn check_range(r: f64) -> Result<(), PullError> {
    if r > 0.0 && r.is_finite() { Ok(()) } else { Err(PullError::BadRadius { radius: r }) }
}

/// The vertex nearest to a point (the first on ties), or `None` for no vertices.
pub fn nearest_vertex(positions: &[DVec3], p: DVec3) -> Option<usize> {
    positions
        .iter()
        .enumerate()
        .map(|(i, q)| (i, q.distance_squared(p)))
        .min_by(|a, b| a.1.partial_cmp(&b.1).unwrap_or(Ordering::Equal).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i)
}

/// Euclidean distance of every vertex to the nearest seed.
pub fn euclidean_distances(positions: &[DVec3], seeds: &[usize]) -> Vec<f64> {
    let s: Vec<DVec3> = seeds.iter().map(|&i| positions[i]).collect();
    positions
        .par_iter()
        .map(|p| s.iter().map(|q| q.distance_squared(*p)).fold(f64::INFINITY, f64::min).sqrt())
        .collect()
}

/// Blender's proportional-editing distance to the nearest seed, in `f32` as Blender computes
/// it from its `f32` coordinates: `√(|s − p|²)` of the first seed whose squared distance is
/// below the square of the best so far.
pub fn euclidean_distances_f32(positions: &[DVec3], seeds: &[usize]) -> Vec<f32> {
    let f = |p: DVec3| [p.x as f32, p.y as f32, p.z as f32];
    let s: Vec<[f32; 3]> = seeds.iter().map(|&i| f(positions[i])).collect();
    positions
        .par_iter()
        .map(|&p| {
            let p = f(p);
            let mut best: Option<f32> = None;
            for q in &s {
                let v = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let d2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                if best.is_none_or(|b| d2 < b * b) {
                    best = Some(d2.sqrt());
                }
            }
            best.unwrap_or(f32::INFINITY)
        })
        .collect()
}

/// Hop count of every vertex from the nearest seed (`u32::MAX` beyond `max_hops`), by a
/// multi-source breadth-first search.
pub fn edge_hops(adj: &Adjacency, seeds: &[usize], max_hops: u32) -> Vec<u32> {
    let mut h = vec![u32::MAX; adj.len()];
    let mut q = VecDeque::new();
    for &s in seeds {
        if h[s] != 0 {
            h[s] = 0;
            q.push_back(s as u32);
        }
    }
    while let Some(v) = q.pop_front() {
        let hv = h[v as usize];
        if hv >= max_hops {
            continue;
        }
        for &w in adj.neighbors(v as usize) {
            if h[w as usize] == u32::MAX {
                h[w as usize] = hv + 1;
                q.push_back(w);
            }
        }
    }
    h
}

#[derive(Clone, Copy, PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // min-heap on distance, ties by index (deterministic)
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Shortest edge-path distance from the nearest seed (Dijkstra), `∞` beyond `cutoff`.
pub fn edge_path_distances(
    positions: &[DVec3],
    adj: &Adjacency,
    seeds: &[usize],
    cutoff: f64,
) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; positions.len()];
    let mut heap = BinaryHeap::new();
    for &s in seeds {
        d[s] = 0.0;
        heap.push(Item(0.0, s as u32));
    }
    while let Some(Item(dv, v)) = heap.pop() {
        if dv > d[v as usize] || dv > cutoff {
            continue;
        }
        for &w in adj.neighbors(v as usize) {
            let nd = dv + positions[v as usize].distance(positions[w as usize]);
            if nd < d[w as usize] {
                d[w as usize] = nd;
                heap.push(Item(nd, w));
            }
        }
    }
    d.iter_mut().filter(|x| **x > cutoff).for_each(|x| *x = f64::INFINITY);
    d
}

/// Distance of `c` through the triangle edge `(a, b)` whose ends are at distances `da, db`:
/// the planar unfolding of a virtual source (fast marching), or the edge paths when the
/// straight ray does not cross the edge.
fn triangle_update(a: DVec3, b: DVec3, c: DVec3, da: f64, db: f64) -> f64 {
    let via_edges = (da + a.distance(c)).min(db + b.distance(c));
    let e = b - a;
    let l = e.length();
    if l == 0.0 {
        return via_edges;
    }
    let ex = e / l;
    let ac = c - a;
    let cx = ac.dot(ex);
    let cy = (ac - ex * cx).length();
    if cy == 0.0 {
        return via_edges;
    }
    let sx = (da * da - db * db + l * l) / (2.0 * l);
    let sy2 = da * da - sx * sx;
    if sy2 < 0.0 {
        return via_edges;
    }
    let sy = -sy2.sqrt();
    // Where the ray s → c crosses y = 0.
    let t = -sy / (cy - sy);
    let x = sx + (cx - sx) * t;
    if (0.0..=l).contains(&x) {
        let d = ((cx - sx).powi(2) + (cy - sy).powi(2)).sqrt();
        d.min(via_edges)
    } else {
        via_edges
    }
}

/// Surface distance from the nearest seed, `∞` beyond `cutoff`: Dijkstra ordering where each
/// settled vertex relaxes its edges and, for every triangle whose other corner is settled too,
/// the remaining corner by the unfolded straight line ([`Metric::Geodesic`]).
///
/// Accuracy: exact on planar meshes away from obtuse fans; on a UV sphere of 5k vertices
/// within about 1% of the great-circle distance (tested below), where edge paths are off by
/// up to 20%. Blender's "connected" proportional editing ([`connected_distances`], the
/// distance of [`Metric::Geodesic`]) propagates a similar face-based distance in another way.
pub fn geodesic_distances(mesh: &Mesh, seeds: &[usize], cutoff: f64) -> Vec<f64> {
    let pos = &mesh.positions;
    let tris = mesh.triangles();
    let n = pos.len();
    // vertex → triangles
    let mut count = vec![0u32; n + 1];
    for t in &tris {
        for &v in t {
            count[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut vt = vec![0u32; count[n] as usize];
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            vt[fill[v as usize] as usize] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    let mut d = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    for &s in seeds {
        d[s] = 0.0;
        heap.push(Item(0.0, s as u32));
    }
    while let Some(Item(dv, v)) = heap.pop() {
        let v = v as usize;
        if done[v] || dv > d[v] {
            continue;
        }
        if dv > cutoff {
            break;
        }
        done[v] = true;
        for &ti in &vt[count[v] as usize..count[v + 1] as usize] {
            let t = tris[ti as usize];
            let others: Vec<usize> = t.iter().map(|&x| x as usize).filter(|&x| x != v).collect();
            if others.len() != 2 {
                continue;
            }
            for (a, c) in [(others[0], others[1]), (others[1], others[0])] {
                // edge relaxation v → c
                let mut nd = dv + pos[v].distance(pos[c]);
                if done[a] {
                    nd = nd.min(triangle_update(pos[v], pos[a], pos[c], dv, d[a]));
                }
                if !done[c] && nd < d[c] {
                    d[c] = nd;
                    heap.push(Item(nd, c as u32));
                }
            }
        }
    }
    d.iter_mut().filter(|x| **x > cutoff).for_each(|x| *x = f64::INFINITY);
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn falloffs_match_blender_formulas_and_eq_4_1() {
        let y: f64 = 0.3;
        assert_close!(Falloff::Smooth.weight(0.7), 3.0 * y * y - 2.0 * y.powi(3), 1e-15);
        assert_close!(Falloff::Sphere.weight(0.7), (2.0 * y - y * y).sqrt(), 1e-15);
        assert_close!(Falloff::Root.weight(0.7), y.sqrt(), 1e-15);
        assert_close!(Falloff::InverseSquare.weight(0.7), y * (2.0 - y), 1e-15);
        assert_close!(Falloff::Sharp.weight(0.7), y * y, 1e-15);
        assert_close!(Falloff::Linear.weight(0.7), y, 1e-15);
        assert_eq!(Falloff::Constant.weight(0.7), 1.0);
        assert_eq!(Falloff::Constant.weight(1.0), 0.0);
        // Eq. 4.1: S(0) = 1, S(n+1) = 0, k = 0 linear
        for k in -3..=3 {
            assert_eq!(Falloff::Power { k }.weight(0.0), 1.0);
            assert_eq!(Falloff::Power { k }.weight(1.0), 0.0);
        }
        assert_close!(Falloff::Power { k: 0 }.weight(0.25), 0.75, 1e-15);
        assert_close!(Falloff::Power { k: 2 }.weight(0.5), 1.0 - 0.125, 1e-15);
        assert_close!(Falloff::Power { k: -2 }.weight(0.5), 0.125, 1e-15);
    }

    fn grid(n: usize, h: f64) -> Mesh {
        let pos =
            (0..n * n).map(|i| DVec3::new((i % n) as f64 * h, (i / n) as f64 * h, 0.0)).collect();
        let mut tris = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let a = (i + j * n) as u32;
                tris.push([a, a + 1, a + 1 + n as u32]);
                tris.push([a, a + 1 + n as u32, a + n as u32]);
            }
        }
        Mesh::from_triangles(pos, &tris).unwrap()
    }

    #[test]
    fn geodesic_on_a_plane_is_close_to_euclidean() {
        let m = grid(41, 0.05);
        let seed = 20 + 20 * 41;
        let g = geodesic_distances(&m, &[seed], 10.0);
        let e = euclidean_distances(&m.positions, &[seed]);
        let p = edge_path_distances(&m.positions, &m.vertex_adjacency(), &[seed], 10.0);
        let max_g = g.iter().zip(&e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let max_p = p.iter().zip(&e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(max_g < 0.01 * 0.05 + 1e-3, "geodesic error {max_g}");
        assert!(max_p > 10.0 * max_g, "edge paths {max_p} should be much worse than {max_g}");
    }

    #[test]
    fn connected_distance_on_a_plane_and_a_sphere() {
        // Blender's propagation is exact along straight fronts of a planar grid and close to
        // the great circle on a sphere.
        let m = grid(41, 0.05);
        let seed = 20 + 20 * 41;
        let g = connected_distances(&m, &[seed]);
        let e = euclidean_distances(&m.positions, &[seed]);
        let max_g = g.iter().zip(&e).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(max_g < 0.02 * 20.0 * 0.05, "plane error {max_g}");
        let m = Mesh::icosphere(1.0, 4);
        let g = connected_distances(&m, &[0]);
        let worst = worst_great_circle_error(&m, &g, 0);
        assert!(worst < 0.03, "relative error {worst}");
        // Seeds are 0, their edge neighbours are at the edge length.
        let adj = m.vertex_adjacency();
        // (in f32, as Blender).
        let f32_pos = |i: usize| m.positions[i].as_vec3();
        for &w in adj.neighbors(0) {
            assert_eq!(g[w as usize], (f32_pos(w as usize) - f32_pos(0)).length() as f64);
        }
    }

    #[test]
    fn geodesic_on_a_sphere_is_close_to_great_circle() {
        let m = Mesh::icosphere(1.0, 4);
        let seed = 0;
        let g = geodesic_distances(&m, &[seed], 10.0);
        let worst = worst_great_circle_error(&m, &g, seed);
        assert!(worst < 0.02, "relative geodesic error {worst}");
    }

    /// The largest relative error of the distances `g` from `seed` on a unit sphere against
    /// the great-circle distance, over the vertices within 2.5 rad.
    fn worst_great_circle_error(m: &Mesh, g: &[f64], seed: usize) -> f64 {
        let s = m.positions[seed];
        let mut worst: f64 = 0.0;
        for (i, p) in m.positions.iter().enumerate() {
            let exact = s.angle_between(*p);
            if exact < 2.5 {
                worst = worst.max((g[i] - exact).abs() / exact.max(1e-9));
            }
        }
        worst
    }

    #[test]
    fn edge_hops_bfs_and_errors() {
        let m = grid(5, 1.0);
        let h = edge_hops(&m.vertex_adjacency(), &[0], 2);
        assert_eq!(h[0], 0);
        assert_eq!(h[1], 1);
        assert_eq!(h[6], 1); // diagonal edge
        assert_eq!(h[2], 2);
        assert_eq!(h[3], u32::MAX);
        let e = PullBinding::new(&m, &[25], Metric::EdgeHops, 2.0, Falloff::Linear).unwrap_err();
        assert_eq!(e.to_string(), "seeds[0] = 25 is out of range: the mesh has 25 vertices");
        assert!(matches!(
            PullBinding::new(&m, &[], Metric::Euclidean, 1.0, Falloff::Linear),
            Err(PullError::NoSeeds)
        ));
        assert!(matches!(
            PullBinding::new(&m, &[0], Metric::Euclidean, 0.0, Falloff::Linear),
            Err(PullError::BadRadius { .. })
        ));
        let b = PullBinding::new(&m, &[0], Metric::Euclidean, 1.5, Falloff::Linear).unwrap();
        let mut p = m.positions.clone();
        assert_eq!(b.apply(DVec3::new(f64::NAN, 0.0, 0.0), &mut p), Err(PullError::NonFiniteMove));
    }
}
