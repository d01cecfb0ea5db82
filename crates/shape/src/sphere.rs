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
            let plane = tutte_with_pole(mesh, &tris, &adj, pole);
            // Stereographic lifts first (the pole's faces cover a small cap), the gnomonic one
            // (valid by construction in exact arithmetic) last.
            let lifts = STEREOGRAPHIC_SCALES
                .iter()
                .map(|&k| stereographic(&plane, pole, k))
                .chain(std::iter::once(gnomonic(&plane, pole)));
            let mut outcome = Err(SphereMapError::NotCertified { attempts: 0, best_flipped: 0 });
            let mut pts = Vec::new();
            for lift in lifts {
                outcome = certify_embedding(&lift, &tris);
                pts = lift;
                if outcome.is_ok() {
                    break;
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
