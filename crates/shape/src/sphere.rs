//! Certified embeddings of closed genus-0 meshes on the sphere (§4.4.4, first half).
//!
//! A *sphere map* gives every vertex a sphere point (a non-zero `f64` vector; see the crate
//! docs) so that the geodesic triangles tile the sphere once. It is **certified** exactly:
//!
//! 1. every face `(i, j, k)` has `det[s_i, s_j, s_k] > 0` (exact sign, so every face lies in
//!    an open hemisphere and every edge is a minor arc);
//! 2. the faces around each vertex wind exactly once around it (sum of angles = 2π; an
//!    integer, so `f64` suffices);
//! 3. the spherical areas add up to 4π (relative tolerance 1e-9; a cheap sanity check).
//!
//! With 1 and 2 the map is a local homeomorphism from a sphere onto the sphere, hence a
//! bijection.
//!
//! Construction, tried in this order until the certificate passes:
//!
//! * **central projection** from a kernel point found by [`kernel_point`] (star-shaped meshes;
//!   the "most obvious way" of the chapter);
//! * **Tutte embedding with a pole**: one vertex `v` (the *pole*) is sent to the south pole
//!   `(0, 0, −1)`; its ring is placed on a regular polygon in the plane `z = 1`; every other
//!   vertex is the average of its neighbours (Tutte 1963: for a triangulated disk with a
//!   strictly convex boundary this is a planar straight-line embedding). The plane is lifted
//!   onto the sphere by an inverse stereographic projection scaled so that the pole's fan
//!   covers a small cap (6 %, else 20 %, else 50 % of the sphere): circles of the plane become
//!   circles, so a thin planar triangle may flip, and the certificate decides. The last lift is
//!   central (gnomonic) projection onto the upper hemisphere, which maps straight lines to great
//!   arcs, so the disk triangles keep their orientation (exactly so in exact arithmetic), and
//!   the pole's fan covers the rest — more than half of the sphere, whose features a merge then
//!   crowds into the few faces around the pole (long slivers on that object). The
//!   linear system is solved by conjugate gradients to full precision and polished by
//!   Gauss–Seidel sweeps; several poles (the middle of a longest shortest path first, so long
//!   protrusions are split evenly and the exponential shrinking of Tutte maps along tubes is
//!   halved) are tried.
//!
//! Where the uniform Tutte plane squeezes faces (tubes, necks: areas of 10⁻¹⁵ of their fair
//! share, on which a merge crowds the other object into degenerate specks), the edge weights
//! are first reweighted by the faces' area stretch ([`reweighted_plane`]; any positive
//! symmetric weights keep Tutte's theorem), and that plane is lifted first.
//!
//! The chapter's spring–damper relaxation with fixed key vertices is not used: it gives no
//! guarantee, whereas the pole construction is a theorem in exact arithmetic and the
//! certificate checks the `f64` result.

use std::collections::VecDeque;
use std::fmt;

use geom::{DVec3, Mesh};

use crate::input::{InputError, check_closed_genus0};
use crate::kernel::kernel_point;
use crate::sos::det3_sign;

/// Why no certified sphere map was produced, or why a certificate failed.
#[derive(Clone, Debug, PartialEq)]
pub enum SphereMapError {
    /// The mesh is not a closed genus-0 surface.
    Input(InputError),
    /// A face is not positively oriented on the sphere.
    FlippedFace {
        /// The first such face.
        face: usize,
        /// How many faces fail.
        count: usize,
    },
    /// The faces around a vertex wind around it more (or less) than once.
    Winding {
        /// The vertex.
        vertex: usize,
        /// Its winding number.
        winding: i64,
    },
    /// Total spherical area differs from 4π.
    Area {
        /// The total area found.
        area: f64,
    },
    /// No construction produced a certified map (numerical limits of `f64`).
    NotCertified {
        /// Poles tried.
        attempts: usize,
        /// Flipped faces in the best attempt.
        best_flipped: usize,
    },
}

impl fmt::Display for SphereMapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SphereMapError::Input(e) => write!(f, "cannot map to the sphere: {e}"),
            SphereMapError::FlippedFace { face, count } => write!(
                f,
                "face {face} is not positively oriented on the sphere ({count} faces in all)"
            ),
            SphereMapError::Winding { vertex, winding } => write!(
                f,
                "the faces around vertex {vertex} wind {winding} times around it (must be 1)"
            ),
            SphereMapError::Area { area } => {
                write!(f, "spherical faces cover an area of {area}, not 4π")
            }
            SphereMapError::NotCertified { attempts, best_flipped } => write!(
                f,
                "no certified sphere map after {attempts} attempts (best had {best_flipped} flipped faces); the mesh is beyond f64 precision for the Tutte construction"
            ),
        }
    }
}

impl std::error::Error for SphereMapError {}

impl From<InputError> for SphereMapError {
    fn from(e: InputError) -> Self {
        SphereMapError::Input(e)
    }
}

/// Options of [`SphereMap::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereMapOptions {
    /// Try central projection from a kernel point first (star-shaped meshes).
    pub try_central: bool,
    /// Number of poles tried by the Tutte construction.
    pub max_poles: usize,
}

impl SphereMapOptions {
    /// Central projection first, then up to 6 poles.
    pub const DEFAULT: SphereMapOptions = SphereMapOptions { try_central: true, max_poles: 6 };

    /// Sets [`SphereMapOptions::try_central`].
    pub fn with_central(mut self, yes: bool) -> Self {
        self.try_central = yes;
        self
    }
}

impl Default for SphereMapOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How a [`SphereMap`] was constructed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphereMethod {
    /// Central projection from a kernel point.
    Central,
    /// Tutte embedding with the given pole vertex.
    Tutte {
        /// The pole.
        pole: usize,
    },
}

/// A certified sphere map of a closed genus-0 triangle mesh.
#[derive(Clone, Debug)]
pub struct SphereMap {
    /// One sphere point per vertex (not necessarily unit length; only directions matter).
    pub points: Vec<DVec3>,
    /// The triangles (the mesh's).
    pub triangles: Vec<[u32; 3]>,
    /// How it was made.
    pub method: SphereMethod,
}

impl SphereMap {
    /// Maps `mesh` to the sphere and certifies the result.
    pub fn new(mesh: &Mesh, options: SphereMapOptions) -> Result<SphereMap, SphereMapError> {
        check_closed_genus0(mesh)?;
        let tris = mesh.triangles();
        if options.try_central
            && let Ok(k) = kernel_point(mesh)
            && k.margin > 1e-9 * mesh.aabb().diagonal()
        {
            let pts: Vec<DVec3> = mesh.positions.iter().map(|p| *p - k.point).collect();
            if certify_embedding(&pts, &tris).is_ok() {
                return Ok(SphereMap {
                    points: pts,
                    triangles: tris,
                    method: SphereMethod::Central,
                });
            }
        }
        let adj = mesh.vertex_adjacency();
        let poles = pole_candidates(&adj, options.max_poles.max(1));
        let mut best = usize::MAX;
        for &pole in &poles {
            let uniform = tutte_with_pole(mesh, &tris, &adj, pole);
            // The stretch-reweighted plane first (if the uniform one squeezes faces), then the
            // uniform one; for each, stereographic lifts first (the pole's faces cover a small
            // cap), the gnomonic one (valid by construction in exact arithmetic) last.
            let planes: Vec<Vec<DVec3>> = match reweighted_plane(mesh, &tris, &adj, pole, &uniform)
            {
                Some(p) => vec![p, uniform],
                None => vec![uniform],
            };
            let mut outcome = Err(SphereMapError::NotCertified { attempts: 0, best_flipped: 0 });
            let mut pts = Vec::new();
            'planes: for plane in &planes {
                let lifts = STEREOGRAPHIC_SCALES
                    .iter()
                    .map(|&k| stereographic(plane, pole, k))
                    .chain(std::iter::once(gnomonic(plane, pole)));
                for lift in lifts {
                    outcome = certify_embedding(&lift, &tris);
                    pts = lift;
                    if outcome.is_ok() {
                        break 'planes;
                    }
                }
            }
            match outcome {
                Ok(()) => {
                    return Ok(SphereMap {
                        points: pts,
                        triangles: tris,
                        method: SphereMethod::Tutte { pole },
                    });
                }
                Err(SphereMapError::FlippedFace { count, .. }) => best = best.min(count),
                Err(_) => best = 0,
            }
        }
        Err(SphereMapError::NotCertified { attempts: poles.len(), best_flipped: best })
    }

    /// Index of the face containing sphere point `p` (exact; ties resolved towards the
    /// lowest face index), by brute force over the faces.
    pub fn locate_brute(&self, p: DVec3) -> Option<usize> {
        self.triangles.iter().position(|t| {
            let (a, b, c) = (
                self.points[t[0] as usize],
                self.points[t[1] as usize],
                self.points[t[2] as usize],
            );
            det3_sign(a, b, p) >= 0 && det3_sign(b, c, p) >= 0 && det3_sign(c, a, p) >= 0
        })
    }
}

/// Checks the certificate of the module docs for sphere points `points` and `triangles`.
pub fn certify_embedding(points: &[DVec3], triangles: &[[u32; 3]]) -> Result<(), SphereMapError> {
    let mut flipped = 0;
    let mut first = usize::MAX;
    for (f, t) in triangles.iter().enumerate() {
        let s = det3_sign(points[t[0] as usize], points[t[1] as usize], points[t[2] as usize]);
        if s <= 0 {
            flipped += 1;
            first = first.min(f);
        }
    }
    if flipped > 0 {
        return Err(SphereMapError::FlippedFace { face: first, count: flipped });
    }
    let unit: Vec<DVec3> = points.iter().map(|p| p.normalize()).collect();
    let mut angle = vec![0.0f64; points.len()];
    let mut area = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| unit[i as usize]);
        let det = a.dot(b.cross(c));
        let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
        area += 2.0 * det.atan2(den);
        for k in 0..3 {
            let v = unit[t[k] as usize];
            let p = unit[t[(k + 1) % 3] as usize];
            let q = unit[t[(k + 2) % 3] as usize];
            let tp = v.cross(p);
            let tq = v.cross(q);
            angle[t[k] as usize] += tp.cross(tq).dot(v).atan2(tp.dot(tq));
        }
    }
    for (v, a) in angle.iter().enumerate() {
        let w = (a / std::f64::consts::TAU).round() as i64;
        if w != 1 {
            return Err(SphereMapError::Winding { vertex: v, winding: w });
        }
    }
    if (area - 4.0 * std::f64::consts::PI).abs() > 1e-9 * 4.0 * std::f64::consts::PI {
        return Err(SphereMapError::Area { area });
    }
    Ok(())
}

fn bfs(adj: &geom::Adjacency, s: usize) -> (Vec<u32>, Vec<u32>) {
    let n = adj.len();
    let mut dist = vec![u32::MAX; n];
    let mut parent = vec![u32::MAX; n];
    dist[s] = 0;
    let mut q = VecDeque::from([s]);
    while let Some(u) = q.pop_front() {
        for &w in adj.neighbors(u) {
            if dist[w as usize] == u32::MAX {
                dist[w as usize] = dist[u] + 1;
                parent[w as usize] = u as u32;
                q.push_back(w as usize);
            }
        }
    }
    (dist, parent)
}

/// Middle of an approximate longest shortest path first, then other points along it.
fn pole_candidates(adj: &geom::Adjacency, count: usize) -> Vec<usize> {
    let far = |d: &[u32]| (0..d.len()).max_by_key(|&i| (d[i], std::cmp::Reverse(i))).unwrap_or(0);
    let (d0, _) = bfs(adj, 0);
    let u = far(&d0);
    let (du, pu) = bfs(adj, u);
    let w = far(&du);
    let mut path = vec![w];
    while *path.last().expect("non-empty") != u {
        let p = pu[*path.last().expect("non-empty")] as usize;
        path.push(p);
    }
    let fracs = [0.5, 0.375, 0.625, 0.25, 0.75, 0.125, 0.875, 0.0];
    let mut out = Vec::new();
    for f in fracs {
        let i = ((path.len() - 1) as f64 * f).round() as usize;
        if !out.contains(&path[i]) {
            out.push(path[i]);
        }
        if out.len() == count {
            break;
        }
    }
    out
}

/// Scales `k` of the stereographic lifts tried, in order: the pole's ring goes to height
/// `(1 − k²)/(1 + k²)`, so its faces cover 6 %, 20 % and 50 % of the sphere.
const STEREOGRAPHIC_SCALES: [f64; 3] = [4.0, 2.0, 1.0];

fn tutte_with_pole(
    mesh: &Mesh,
    tris: &[[u32; 3]],
    adj: &geom::Adjacency,
    pole: usize,
) -> Vec<DVec3> {
    let n = mesh.vertex_count();
    // Ring of the pole, in the order of its faces (wedge a → b for face (pole, a, b)).
    let mut wedge = Vec::new();
    for t in tris {
        if let Some(k) = t.iter().position(|&x| x as usize == pole) {
            wedge.push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    let mut ring = vec![wedge[0].0];
    while ring.len() < wedge.len() {
        let last = *ring.last().expect("non-empty");
        match wedge.iter().find(|w| w.0 == last) {
            Some(w) => ring.push(w.1),
            None => break,
        }
    }
    let m = ring.len();
    let mut pos = vec![DVec3::ZERO; n];
    let mut fixed = vec![false; n];
    fixed[pole] = true;
    for (i, &r) in ring.iter().enumerate() {
        // Clockwise: the disk lies to the left of the reversed ring.
        let th = -std::f64::consts::TAU * i as f64 / m as f64;
        pos[r as usize] = DVec3::new(th.cos(), th.sin(), 0.0);
        fixed[r as usize] = true;
    }
    crate::sparse::tutte_average(&mut pos, &fixed, |v| adj.neighbors(v));
    pos
}

/// Below this share of its fair area (planar area ÷ surface area, both relative to their
/// totals) somewhere, a uniform Tutte plane is reweighted.
const SQUEEZED: f64 = 1e-3;

/// Most reweighting rounds.
const REWEIGHT_ROUNDS: usize = 8;

/// Surface area of each triangle, `NaN` for the pole's faces (they have no plane image): the
/// surface side of [`min_area_share`].
fn surface_areas_off_pole(mesh: &Mesh, tris: &[[u32; 3]], pole: usize) -> Vec<f64> {
    tris.iter()
        .map(|t| {
            if t.contains(&(pole as u32)) {
                f64::NAN
            } else {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            }
        })
        .collect()
}

/// Smallest fair-area share of the plane's faces (those without the pole, whose `surface`
/// area is NaN), written per face to `share`; `None` when a face is flipped or degenerate in
/// the plane.
fn min_area_share(
    plane: &[DVec3],
    tris: &[[u32; 3]],
    surface: &[f64],
    share: &mut [f64],
) -> Option<f64> {
    let mut total_plane = 0.0;
    let mut total_surface = 0.0;
    for (f, t) in tris.iter().enumerate() {
        if surface[f].is_nan() {
            continue;
        }
        let [a, b, c] = t.map(|i| plane[i as usize]);
        let area = 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        share[f] = area;
        total_plane += area;
        total_surface += surface[f];
    }
    let mut least = f64::INFINITY;
    for (f, s) in share.iter_mut().enumerate() {
        if surface[f].is_nan() {
            continue;
        }
        *s = if surface[f] > 0.0 {
            (*s / total_plane) / (surface[f] / total_surface)
        } else {
            f64::INFINITY
        };
        least = least.min(*s);
    }
    Some(least)
}

/// A pole Tutte plane with less area distortion, or `None` when `uniform` squeezes no face
/// below [`SQUEEZED`] of its fair share (or no round improves on it).
///
/// Tutte maps with uniform weights shrink exponentially along tubes and behind necks (a tube
/// of 16 vertices around and 50 rings long: faces at 10⁻¹⁵ of their fair share), so a merge
/// crowds the other object into specks on them (degenerate triangles at that end). Any
/// positive symmetric edge weights keep Tutte's theorem (Floater 1997: every free vertex a
/// convex combination of its neighbours, so a valid embedding for a convex boundary), so the
/// weights are updated as in the stretch minimisation of Yoshizawa, Belyaev and Seidel (2004),
/// in a symmetric form: the area stretch of face `f` is `σ_f = (share_f)^(−1/2)`, a vertex's
/// stretch `σ_i` is the surface-area-weighted root mean square of its faces' `σ_f`, and
/// `w_ij ← w_ij · 2 / (σ_i + σ_j)`, so weak springs let squeezed regions expand. Up to
/// [`REWEIGHT_ROUNDS`] rounds (each a conjugate-gradient solve warm-started from the last
/// plane, polished by weighted Gauss–Seidel sweeps), stopping once every face has 5 ×
/// [`SQUEEZED`] of its share; a round that flips a face in `f64` is retried with the update
/// factors' exponent quartered. The plane with the largest smallest share is returned. The
/// certificate still decides, and the uniform plane stays the fallback.
fn reweighted_plane(
    mesh: &Mesh,
    tris: &[[u32; 3]],
    adj: &geom::Adjacency,
    pole: usize,
    uniform: &[DVec3],
) -> Option<Vec<DVec3>> {
    let n = uniform.len();
    // The pole and its ring are fixed (the ring on the unit circle).
    let mut fixed = vec![false; n];
    fixed[pole] = true;
    for &r in adj.neighbors(pole) {
        fixed[r as usize] = true;
    }
    let surface = surface_areas_off_pole(mesh, tris, pole);
    let mut share = vec![0.0; tris.len()];
    let mut best_min = min_area_share(uniform, tris, &surface, &mut share)?;
    if best_min >= SQUEEZED {
        return None;
    }
    let mut best: Option<Vec<DVec3>> = None;
    let mut plane = uniform.to_vec();
    // One weight per adjacency entry (symmetric: both directions get the same factors).
    let offsets: Vec<usize> = (0..=n)
        .scan(0usize, |acc, v| {
            let o = *acc;
            if v < n {
                *acc += adj.neighbors(v).len();
            }
            Some(o)
        })
        .collect();
    let mut weight = vec![1.0f64; offsets[n]];
    let mut num = vec![0.0f64; n];
    let mut den = vec![0.0f64; n];
    // Exponent of the update factor: quartered (and the round retried from the last accepted
    // weights) when a round flips a face in f64.
    let mut gamma = 1.0f64;
    for _ in 0..REWEIGHT_ROUNDS {
        num.iter_mut().for_each(|x| *x = 0.0);
        den.iter_mut().for_each(|x| *x = 0.0);
        for (f, t) in tris.iter().enumerate() {
            if surface[f].is_nan() || surface[f] <= 0.0 {
                continue;
            }
            let sigma2 = 1.0 / share[f].max(1e-300);
            for &i in t {
                num[i as usize] += surface[f] * sigma2;
                den[i as usize] += surface[f];
            }
        }
        let sigma: Vec<f64> =
            (0..n).map(|i| if den[i] > 0.0 { (num[i] / den[i]).sqrt() } else { 1.0 }).collect();
        let mut trial = weight.clone();
        for v in 0..n {
            for (k, &w) in adj.neighbors(v).iter().enumerate() {
                trial[offsets[v] + k] *= (2.0 / (sigma[v] + sigma[w as usize])).powf(gamma);
            }
        }
        let mut next = plane.clone();
        weighted_tutte(&mut next, &fixed, adj, &offsets, &trial, 1e-16, 20);
        let mut next_share = vec![0.0; tris.len()];
        match min_area_share(&next, tris, &surface, &mut next_share) {
            Some(m) if m.is_finite() => {
                weight = trial;
                plane = next;
                share = next_share;
                if m > best_min {
                    best_min = m;
                    best = Some(plane.clone());
                }
                if m >= 5.0 * SQUEEZED {
                    break;
                }
            }
            _ => gamma *= 0.25,
        }
    }
    best
}

/// Solves `pos_i = Σ_j w_ij pos_j / Σ_j w_ij` for the free vertices (conjugate gradients from
/// the current positions to relative residual `tol`, then `sweeps` weighted Gauss–Seidel
/// sweeps; [`tutte_weighted`](crate::sparse::tutte_weighted)).
fn weighted_tutte(
    pos: &mut [DVec3],
    fixed: &[bool],
    adj: &geom::Adjacency,
    offsets: &[usize],
    weight: &[f64],
    tol: f64,
    sweeps: usize,
) {
    let w = |v: usize, k: usize| weight[offsets[v] + k];
    crate::sparse::tutte_weighted(pos, fixed, |v| adj.neighbors(v), w, true, tol, sweeps);
}

/// Gnomonic lift of a pole Tutte embedding: the plane `z = 1` onto the upper hemisphere, the
/// pole at the south pole.
fn gnomonic(plane: &[DVec3], pole: usize) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> = plane.iter().map(|p| DVec3::new(p.x, p.y, 1.0)).collect();
    pts[pole] = DVec3::new(0.0, 0.0, -1.0);
    pts
}

/// Inverse stereographic lift of a pole Tutte embedding scaled by `k`: the pole's ring (the
/// unit circle) goes to height `(1 − k²)/(1 + k²)`, so the pole's faces cover the cap below.
fn stereographic(plane: &[DVec3], pole: usize, k: f64) -> Vec<DVec3> {
    let mut pts: Vec<DVec3> = plane
        .iter()
        .map(|p| {
            let (x, y) = (p.x * k, p.y * k);
            let r2 = x * x + y * y;
            DVec3::new(2.0 * x, 2.0 * y, 1.0 - r2) / (1.0 + r2)
        })
        .collect();
    pts[pole] = DVec3::new(0.0, 0.0, -1.0);
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tutte_certifies_cube_and_icosphere() {
        for mesh in [Mesh::unit_cube().triangulated(), Mesh::icosphere(1.0, 2)] {
            let s = SphereMap::new(&mesh, SphereMapOptions::DEFAULT.with_central(false)).unwrap();
            assert!(matches!(s.method, SphereMethod::Tutte { .. }));
            certify_embedding(&s.points, &s.triangles).unwrap();
            let c = SphereMap::new(&mesh, SphereMapOptions::DEFAULT).unwrap();
            assert_eq!(c.method, SphereMethod::Central);
        }
    }

    /// A capped tube, `around` vertices around and `rings` rings along x (length `len`,
    /// radius 0.3), with fan caps.
    fn tube(around: u32, rings: u32, len: f64) -> Mesh {
        let mut p = Vec::new();
        for i in 0..rings {
            let x = len * (i as f64 / (rings - 1) as f64 - 0.5);
            for j in 0..around {
                let a = std::f64::consts::TAU * j as f64 / around as f64;
                p.push(DVec3::new(x, 0.3 * a.cos(), 0.3 * a.sin()));
            }
        }
        let (c0, c1) = (p.len() as u32, p.len() as u32 + 1);
        p.push(DVec3::new(-len / 2.0, 0.0, 0.0));
        p.push(DVec3::new(len / 2.0, 0.0, 0.0));
        let v = |i: u32, j: u32| i * around + j % around;
        let mut t = Vec::new();
        for i in 0..rings - 1 {
            for j in 0..around {
                t.push([v(i, j), v(i, j + 1), v(i + 1, j + 1)]);
                t.push([v(i, j), v(i + 1, j + 1), v(i + 1, j)]);
            }
        }
        for j in 0..around {
            t.push([c0, v(0, j + 1), v(0, j)]);
            t.push([c1, v(rings - 1, j), v(rings - 1, j + 1)]);
        }
        Mesh::from_triangles(p, &t).unwrap()
    }

    /// Smallest spherical area share of a face over its surface area share.
    fn min_sphere_share(mesh: &Mesh, s: &SphereMap) -> f64 {
        let total: f64 = mesh.area();
        s.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| s.points[i as usize].normalize());
                let sphere = 2.0 * a.dot(b.cross(c)).atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a));
                let [p, q, r] = t.map(|i| mesh.positions[i as usize]);
                let surface = 0.5 * (q - p).cross(r - p).length();
                (sphere / (4.0 * std::f64::consts::PI)) / (surface / total)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A tube 12 around and 60 rings long (length 20, radius 0.3): the uniform Tutte plane
    /// shrinks it exponentially on both sides of the pole (10⁻¹⁰ of the fair share on the
    /// sphere at the
    /// caps; the merge then put degenerate triangles on it). The stretch-reweighted plane keeps
    /// every face above 10⁻⁵ of its share on the sphere, and the map is certified.
    #[test]
    fn tutte_tube_is_not_squeezed() {
        let m = tube(12, 60, 20.0);
        check_closed_genus0(&m).unwrap();
        let adj = m.vertex_adjacency();
        let tris = m.triangles();
        let pole = pole_candidates(&adj, 1)[0];
        let uniform = tutte_with_pole(&m, &tris, &adj, pole);
        let surface = surface_areas_off_pole(&m, &tris, pole);
        let mut share = vec![0.0; tris.len()];
        let squeezed = min_area_share(&uniform, &tris, &surface, &mut share).unwrap();
        assert!(squeezed < 1e-10, "uniform plane: {squeezed}");
        // The tube is convex, so central projection would map it; the Tutte map is tested.
        let s = SphereMap::new(&m, SphereMapOptions::DEFAULT.with_central(false)).unwrap();
        certify_embedding(&s.points, &s.triangles).unwrap();
        let least = min_sphere_share(&m, &s);
        assert!(least > 1e-5, "smallest share on the sphere {least}");
    }

    #[test]
    fn torus_is_refused_with_genus() {
        let t = Mesh::torus(1.0, 0.3, 16, 8).triangulated();
        let e = SphereMap::new(&t, SphereMapOptions::DEFAULT).unwrap_err();
        assert_eq!(e, SphereMapError::Input(InputError::Genus { genus: 1 }));
        assert!(e.to_string().contains("genus 1"));
    }

    #[test]
    fn certificate_detects_double_cover() {
        // An octahedron whose points are all reflected: every face negative.
        let m = Mesh::icosphere(1.0, 0);
        let mut pts = m.positions.clone();
        pts.iter_mut().for_each(|p| p.x = -p.x);
        assert!(matches!(
            certify_embedding(&pts, &m.triangles()),
            Err(SphereMapError::FlippedFace { .. })
        ));
    }
}
