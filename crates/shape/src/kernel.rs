//! Kernel point of a closed polyhedron by linear programming (§4.4.2).
//!
//! ```text
//! maximise m  subject to  n_f · x + m ≤ n_f · p_f   for every face f
//! ```
//!
//! with unit outward normals `n_f` and a vertex `p_f` of each face: `m` is the distance from
//! `x` to the nearest face plane, and `m > 0` means `x` sees every face from its front side,
//! i.e. `x` is in the kernel (for a polyhedron without self-intersections). The LP is solved
//! through its dual, `min Σ d_f y_f` s.t. `Σ y_f (n_f, 1) = (0, 0, 0, 1)`, `y ≥ 0`, by a
//! revised simplex method with a 4×4 basis (Big-M start, Dantzig pricing, Bland's rule after
//! degenerate pivots), which costs O(F) per pivot. The optimal simplex multipliers are
//! `(x, m)`. Coordinates are centred and scaled to unit diagonal first.

use std::fmt;

use geom::{DMat4, DVec3, DVec4, Mesh};

/// A kernel point and its margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    /// The point maximising the margin (the Chebyshev centre of the face half-spaces).
    pub point: DVec3,
    /// Distance from `point` to the nearest face plane, in mesh units; positive when the
    /// point is strictly inside every face's half-space (the mesh is star-shaped from it),
    /// negative when no such point exists.
    pub margin: f64,
}

/// Why the kernel LP failed.
#[derive(Clone, Debug, PartialEq)]
pub enum KernelError {
    /// The mesh has no faces with a non-zero area.
    NoFaces,
    /// The face normals do not surround any point (open or degenerate mesh): unbounded LP.
    Unbounded,
    /// The simplex method did not converge (an internal error; please report it).
    NoConvergence {
        /// Pivots performed.
        iterations: usize,
    },
}

impl fmt::Display for KernelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KernelError::NoFaces => write!(f, "the mesh has no faces of non-zero area"),
            KernelError::Unbounded => write!(
                f,
                "the face planes do not enclose a region (is the mesh closed and oriented outwards?)"
            ),
            KernelError::NoConvergence { iterations } => write!(
                f,
                "internal error: the kernel LP did not converge after {iterations} pivots; please report this mesh"
            ),
        }
    }
}

impl std::error::Error for KernelError {}

/// Finds the point of maximal margin inside all face half-spaces of `mesh` (see the module
/// docs). Faces of zero area are ignored.
pub fn kernel_point(mesh: &Mesh) -> Result<Kernel, KernelError> {
    let bb = mesh.aabb();
    let center = bb.center();
    let scale = if bb.diagonal() > 0.0 { 1.0 / bb.diagonal() } else { 1.0 };
    let mut cols: Vec<(DVec4, f64)> = Vec::with_capacity(mesh.face_count());
    for f in 0..mesh.face_count() {
        let n = mesh.face_area_vector(f);
        let l = n.length();
        if l.is_nan() || l <= 0.0 {
            continue;
        }
        let n = n / l;
        let p = (mesh.positions[mesh.face(f)[0] as usize] - center) * scale;
        cols.push((DVec4::new(n.x, n.y, n.z, 1.0), n.dot(p)));
    }
    if cols.is_empty() {
        return Err(KernelError::NoFaces);
    }
    let (z, _) = simplex_dual(&cols)?;
    Ok(Kernel { point: DVec3::new(z.x, z.y, z.z) / scale + center, margin: z.w / scale })
}

/// Revised simplex for `min Σ d_j y_j, Σ y_j a_j = e₄, y ≥ 0`; returns the multipliers.
fn simplex_dual(cols: &[(DVec4, f64)]) -> Result<(DVec4, usize), KernelError> {
    const BIG_M: f64 = 1e6;
    // Basis: indices into cols, or artificial usize::MAX - i for unit column e_i.
    let mut basis: [usize; 4] = [usize::MAX, usize::MAX - 1, usize::MAX - 2, usize::MAX - 3];
    let col = |j: usize| -> (DVec4, f64) {
        if j >= usize::MAX - 3 {
            let i = usize::MAX - j;
            let mut e = DVec4::ZERO;
            e[i] = 1.0;
            (e, BIG_M)
        } else {
            cols[j]
        }
    };
    let rhs = DVec4::new(0.0, 0.0, 0.0, 1.0);
    let mut degenerate_run = 0usize;
    let max_iter = 50_000;
    for it in 0..max_iter {
        let bm =
            DMat4::from_cols(col(basis[0]).0, col(basis[1]).0, col(basis[2]).0, col(basis[3]).0);
        let binv = bm.inverse();
        let cb = DVec4::new(col(basis[0]).1, col(basis[1]).1, col(basis[2]).1, col(basis[3]).1);
        // π solves Bᵀ π = c_B.
        let pi = binv.transpose() * cb;
        let xb = binv * rhs;
        // Pricing.
        let bland = degenerate_run > 50;
        let mut enter = None;
        let mut best = -1e-12;
        for (j, &(a, d)) in cols.iter().enumerate() {
            if basis.contains(&j) {
                continue;
            }
            let r = d - a.dot(pi);
            if bland {
                if r < -1e-12 {
                    enter = Some(j);
                    break;
                }
            } else if r < best {
                best = r;
                enter = Some(j);
            }
        }
        let Some(e) = enter else {
            if basis.iter().zip(xb.to_array()).any(|(&b, x)| b >= usize::MAX - 3 && x > 1e-9) {
                return Err(KernelError::Unbounded);
            }
            return Ok((pi, it));
        };
        let dir = binv * cols[e].0;
        // Ratio test.
        let mut leave = None;
        let mut best_ratio = f64::INFINITY;
        for i in 0..4 {
            if dir[i] > 1e-12 {
                let ratio = xb[i].max(0.0) / dir[i];
                let better = ratio < best_ratio - 1e-15
                    || (ratio <= best_ratio + 1e-15
                        && leave.is_some_and(|l: usize| bland && basis[i] < basis[l]));
                if better {
                    best_ratio = ratio;
                    leave = Some(i);
                }
            }
        }
        let Some(l) = leave else {
            return Err(KernelError::Unbounded);
        };
        degenerate_run = if best_ratio <= 1e-15 { degenerate_run + 1 } else { 0 };
        basis[l] = e;
    }
    Err(KernelError::NoConvergence { iterations: max_iter })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_of_cube_is_centre_with_half_side_margin() {
        let m = Mesh::unit_cube().triangulated();
        let k = kernel_point(&m).unwrap();
        assert!(k.point.length() < 1e-12, "{:?}", k.point);
        assert!((k.margin - 0.5).abs() < 1e-12, "{}", k.margin);
    }

    #[test]
    fn kernel_of_shifted_tetrahedron_is_incentre() {
        // Regular tetrahedron with circumradius 3 (inradius 1), shifted.
        let s = DVec3::new(5.0, -2.0, 1.0);
        let raw = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ];
        let p: Vec<DVec3> = raw.iter().map(|v| *v * 3f64.sqrt() + s).collect();
        let m = Mesh::from_triangles(p, &[[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]).unwrap();
        let k = kernel_point(&m).unwrap();
        assert!((k.point - s).length() < 1e-9);
        assert!((k.margin - 1.0).abs() < 1e-9, "{}", k.margin);
    }
}
