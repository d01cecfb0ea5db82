//! Star-shaped polyhedra (§4.4.2): rays from a kernel point.
//!
//! Both objects are sampled by the same rays: the vertices of a subdivided icosahedron
//! turned by a fixed generic rotation (so that rays do not run exactly along the symmetry
//! planes of symmetric inputs). Each ray starts at the object's own kernel point
//! ([`kernel_point`]); its hit is found **exactly**: the object is projected centrally onto
//! the sphere from the kernel point (a certified embedding, see [`certify_embedding`]) and the
//! face containing the ray direction is located by a walk with exact orientation signs
//! (ties broken by symbolic perturbation, [`side_of_arc_sos`]). Only the hit point itself,
//! `k + t r` with `t = n·(a − k)/(n·r)` on the hit face's plane, is computed in `f64`.
//! Triangles between adjacent rays are the icosahedron's faces, fixed in advance.
//!
//! The end shapes are therefore *approximations* of the inputs (the chapter says as much);
//! their error shrinks with the ray density.
//!
//! A mesh without a kernel is refused with the number of rays (from the LP's best point)
//! that cross the surface more than once.

use std::collections::HashMap;
use std::fmt;

use geom::{DQuat, DVec3, Mesh};

use crate::input::{InputError, check_closed_genus0};
use crate::kernel::{Kernel, KernelError, kernel_point};
use crate::sos::{SphereSide, det3_sign, side_of_arc_sos};
use crate::sphere::certify_embedding;

/// Why a mesh could not be sampled by rays.
#[derive(Clone, Debug, PartialEq)]
pub enum StarError {
    /// The mesh is not a closed genus-0 surface.
    Input(InputError),
    /// The kernel LP failed.
    Kernel(KernelError),
    /// No kernel point: the mesh is not star-shaped.
    NotStarShaped {
        /// Rays (from the LP's best point) hitting the surface more than once.
        multi_hit_rays: usize,
        /// Rays hitting it not at all.
        missed_rays: usize,
        /// Rays cast.
        rays: usize,
        /// The LP's best margin (≤ 0), in mesh units.
        margin: f64,
    },
}

impl fmt::Display for StarError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StarError::Input(e) => write!(f, "{e}"),
            StarError::Kernel(e) => write!(f, "{e}"),
            StarError::NotStarShaped { multi_hit_rays, missed_rays, rays, margin } => write!(
                f,
                "the mesh is not star-shaped (best kernel margin {margin:.3e}): {multi_hit_rays} of {rays} rays hit the surface more than once and {missed_rays} miss it; use the sphere method instead"
            ),
        }
    }
}

impl std::error::Error for StarError {}

/// Options of [`StarSampling::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StarOptions {
    /// Icosahedron subdivision level: `10·4^level + 2` rays.
    pub level: u32,
    /// Rotation applied to the ray directions.
    pub rotation: DQuat,
}

impl StarOptions {
    /// 10 242 rays (level 5), rotated by a fixed generic rotation.
    pub const DEFAULT: StarOptions = StarOptions {
        level: 5,
        rotation: DQuat::from_xyzw(0.127_341_9, -0.223_581_3, 0.091_753_1, 0.962_166_2),
    };

    /// Sets [`StarOptions::level`].
    pub fn with_level(mut self, level: u32) -> Self {
        self.level = level;
        self
    }
}

impl Default for StarOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A ray distribution and its fixed triangles.
#[derive(Clone, Debug)]
pub struct StarSampling {
    /// Unit ray directions.
    pub rays: Vec<DVec3>,
    /// Triangles between adjacent rays (outward, counter-clockwise).
    pub triangles: Vec<[u32; 3]>,
}

impl StarSampling {
    /// The rays of `options`.
    pub fn new(options: StarOptions) -> StarSampling {
        let ico = Mesh::icosphere(1.0, options.level);
        let q = options.rotation.normalize();
        StarSampling {
            rays: ico.positions.iter().map(|p| (q * *p).normalize()).collect(),
            triangles: ico.triangles(),
        }
    }

    /// Hit points of the rays on `mesh` from its kernel point (one per ray), and the kernel.
    pub fn sample(&self, mesh: &Mesh) -> Result<(Vec<DVec3>, Kernel), StarError> {
        check_closed_genus0(mesh).map_err(StarError::Input)?;
        let kernel = kernel_point(mesh).map_err(StarError::Kernel)?;
        let tris = mesh.triangles();
        let diag = mesh.aabb().diagonal();
        let pts: Vec<DVec3> = mesh.positions.iter().map(|p| *p - kernel.point).collect();
        if kernel.margin.is_nan()
            || kernel.margin <= 1e-12 * diag
            || certify_embedding(&pts, &tris).is_err()
        {
            let (multi, missed) = count_hits(&pts, &tris, &self.rays);
            return Err(StarError::NotStarShaped {
                multi_hit_rays: multi,
                missed_rays: missed,
                rays: self.rays.len(),
                margin: kernel.margin.min(0.0),
            });
        }
        let nbr = face_neighbours(&tris);
        let mut face = 0usize;
        let mut out = Vec::with_capacity(self.rays.len());
        for &r in &self.rays {
            face = locate(&pts, &tris, &nbr, face, r);
            let [a, b, c] = tris[face].map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            let t = n.dot(a - kernel.point) / n.dot(r);
            out.push(kernel.point + r * t);
        }
        Ok((out, kernel))
    }
}

fn face_neighbours(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut by_edge: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3);
    for (f, t) in tris.iter().enumerate() {
        for e in 0..3 {
            by_edge.insert((t[e], t[(e + 1) % 3]), f as u32);
        }
    }
    tris.iter()
        .map(|t| {
            let mut n = [u32::MAX; 3];
            for e in 0..3 {
                n[e] = *by_edge.get(&(t[(e + 1) % 3], t[e])).unwrap_or(&u32::MAX);
            }
            n
        })
        .collect()
}

/// Face containing direction `r` (perturbed symbolically as the "B" side), walking from
/// `start`; falls back to a scan when the walk gets long.
pub(crate) fn locate(
    pts: &[DVec3],
    tris: &[[u32; 3]],
    nbr: &[[u32; 3]],
    start: usize,
    r: DVec3,
) -> usize {
    let inside = |f: usize| -> Option<usize> {
        let t = tris[f];
        for k in 0..3 {
            let e = (k + f) % 3;
            let s =
                side_of_arc_sos(SphereSide::A, pts[t[e] as usize], pts[t[(e + 1) % 3] as usize], r);
            if s < 0 {
                return Some(e);
            }
        }
        None
    };
    let mut f = start;
    let limit = 8 * (tris.len() as f64).sqrt() as usize + 64;
    for _ in 0..limit {
        match inside(f) {
            None => return f,
            Some(e) => {
                let g = nbr[f][e];
                if g == u32::MAX {
                    break;
                }
                f = g as usize;
            }
        }
    }
    (0..tris.len()).find(|&f| inside(f).is_none()).unwrap_or(start)
}

/// Rays from the origin crossing the triangles `(pts, tris)` more than once / not at all.
fn count_hits(pts: &[DVec3], tris: &[[u32; 3]], rays: &[DVec3]) -> (usize, usize) {
    const G: usize = 16;
    let cell =
        |x: f64| (((x + 1.0) * 0.5 * G as f64).floor() as isize).clamp(0, G as isize - 1) as usize;
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); G * G * G];
    for (i, r) in rays.iter().enumerate() {
        grid[(cell(r.x) * G + cell(r.y)) * G + cell(r.z)].push(i as u32);
    }
    let mut hits = vec![0u32; rays.len()];
    let mut cand = Vec::new();
    for t in tris {
        let [u, v, w] = t.map(|i| pts[i as usize]);
        let d = det3_sign(u, v, w);
        if d == 0 {
            continue;
        }
        let (uu, vv, ww) = (u.normalize_or_zero(), v.normalize_or_zero(), w.normalize_or_zero());
        let m = (uu + vv + ww).normalize_or_zero();
        cand.clear();
        let cosmin = uu.dot(m).min(vv.dot(m)).min(ww.dot(m));
        if m == DVec3::ZERO || cosmin.is_nan() || cosmin <= 0.05 {
            cand.extend(0..rays.len() as u32);
        } else {
            let chord = (2.0 - 2.0 * cosmin).max(0.0).sqrt() * 1.000_001 + 1e-9;
            let (lo, hi) = (m - DVec3::splat(chord), m + DVec3::splat(chord));
            for x in cell(lo.x)..=cell(hi.x) {
                for y in cell(lo.y)..=cell(hi.y) {
                    for z in cell(lo.z)..=cell(hi.z) {
                        cand.extend_from_slice(&grid[(x * G + y) * G + z]);
                    }
                }
            }
        }
        for &ri in &cand {
            let r = rays[ri as usize];
            let s1 = side_of_arc_sos(SphereSide::A, u, v, r);
            if s1 != d {
                continue;
            }
            if side_of_arc_sos(SphereSide::A, v, w, r) == d
                && side_of_arc_sos(SphereSide::A, w, u, r) == d
            {
                hits[ri as usize] += 1;
            }
        }
    }
    (hits.iter().filter(|&&h| h > 1).count(), hits.iter().filter(|&&h| h == 0).count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_sampling_of_sphere_lies_on_sphere() {
        let m = Mesh::icosphere(2.0, 3);
        let s = StarSampling::new(StarOptions::DEFAULT.with_level(3));
        let (p, k) = s.sample(&m).unwrap();
        assert!(k.margin > 1.9);
        for q in &p {
            let r = q.length();
            // Hits lie on the flat faces: between the inradius and the radius.
            assert!(r <= 2.0 + 1e-12 && r > 1.98, "{r}");
        }
    }

    #[test]
    fn star_sampling_of_cube_hits_faces() {
        let m = Mesh::unit_cube().triangulated();
        let s = StarSampling::new(StarOptions::DEFAULT.with_level(2));
        let (p, _) = s.sample(&m).unwrap();
        for q in &p {
            let linf = q.x.abs().max(q.y.abs()).max(q.z.abs());
            assert!((linf - 0.5).abs() < 1e-12, "{q:?}");
        }
    }
}
