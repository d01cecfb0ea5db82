//! Inverse FFD / direct manipulation: drag surface points and solve for the minimal-norm
//! change of the lattice (regularised least squares with pinned control points).
//!
//! With `W` the control weights of the dragged vertices ([`FfdBinding::control_weights`]) and
//! `r` the wanted motion of each, the change `ΔP` minimises `‖W ΔP − r‖² + λ‖ΔP‖²`:
//! ```text
//! ΔP = Wᵀ (W Wᵀ + λ I)⁻¹ r
//! ```
//! the minimal-norm exact solution as `λ → 0` when the drags are independent. Pinned control
//! points are removed from `W` (they do not move). The system has one row per dragged vertex
//! and is solved densely (Cholesky), once for the three coordinates.

use std::fmt;

use geom::DVec3;

use crate::ffd::{FfdBinding, FfdError};
use crate::lattice::Lattice;
use crate::linalg::solve_spd;

/// Errors of the inverse FFD.
#[derive(Clone, Debug, PartialEq)]
pub enum InverseError {
    /// A dragged vertex index is not bound.
    VertexOutOfRange {
        /// Position in the drag list.
        position: usize,
        /// The vertex index.
        vertex: usize,
    },
    /// A target is not finite.
    NonFiniteTarget {
        /// Position in the drag list.
        position: usize,
    },
    /// `pinned` does not have one entry per control point.
    PinnedLength {
        /// Control points.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// λ negative or not finite.
    BadLambda,
    /// The drags are dependent (or a dragged vertex is influenced by no free control point)
    /// and λ = 0: use a positive λ.
    Singular,
    /// The FFD failed.
    Ffd(FfdError),
}

impl fmt::Display for InverseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InverseError::VertexOutOfRange { position, vertex } => {
                write!(f, "drag {position}: vertex {vertex} is not bound")
            }
            InverseError::NonFiniteTarget { position } => {
                write!(f, "drag {position}: target is not finite")
            }
            InverseError::PinnedLength { expected, got } => {
                write!(f, "pinned: need {expected} entries (one per control point), got {got}")
            }
            InverseError::BadLambda => write!(f, "lambda must be finite and ≥ 0"),
            InverseError::Singular => write!(
                f,
                "the drags cannot be met exactly (dependent, or no free control point influences a dragged vertex); use lambda > 0"
            ),
            InverseError::Ffd(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for InverseError {}

/// Solves for the lattice that moves each dragged vertex `(index, target)` to its target,
/// starting from the posed lattice `current`, with the smallest total control-point change.
/// `pinned[i]` keeps control point `i` fixed (empty slice: none pinned).
pub fn inverse_ffd(
    binding: &FfdBinding,
    current: &Lattice,
    drags: &[(usize, DVec3)],
    pinned: &[bool],
    lambda: f64,
) -> Result<Lattice, InverseError> {
    let n_cp = binding.lattice().len();
    if !pinned.is_empty() && pinned.len() != n_cp {
        return Err(InverseError::PinnedLength { expected: n_cp, got: pinned.len() });
    }
    if !(lambda >= 0.0 && lambda.is_finite()) {
        return Err(InverseError::BadLambda);
    }
    let nv = binding.rest().len();
    let now = binding.deformed(current).map_err(InverseError::Ffd)?;
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::with_capacity(drags.len());
    let mut r = Vec::with_capacity(drags.len());
    for (position, &(v, target)) in drags.iter().enumerate() {
        if v >= nv {
            return Err(InverseError::VertexOutOfRange { position, vertex: v });
        }
        if !target.is_finite() {
            return Err(InverseError::NonFiniteTarget { position });
        }
        let w: Vec<(usize, f64)> = binding
            .control_weights(v)
            .into_iter()
            .filter(|(i, _)| pinned.is_empty() || !pinned[*i])
            .collect();
        rows.push(w);
        r.push(target - now[v]);
    }
    let m = drags.len();
    // G = W Wᵀ + λ I
    let mut dense = vec![0.0; n_cp];
    let mut g = vec![0.0; m * m];
    for a in 0..m {
        dense.iter_mut().for_each(|x| *x = 0.0);
        for &(i, w) in &rows[a] {
            dense[i] = w;
        }
        for b in 0..m {
            g[a * m + b] = rows[b].iter().map(|&(i, w)| dense[i] * w).sum();
        }
        g[a * m + a] += lambda;
    }
    let mut out = current.clone();
    for c in 0..3 {
        let rhs: Vec<f64> = r.iter().map(|d| d[c]).collect();
        let y = solve_spd(&g, &rhs, m).ok_or(InverseError::Singular)?;
        for (a, row) in rows.iter().enumerate() {
            for &(i, w) in row {
                out.points_mut()[i][c] += w * y[a];
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;
    use crate::ffd::FfdOptions;
    use crate::lattice::Parallelepiped;
    use test_support::assert_close;

    #[test]
    fn inverse_ffd_meets_targets_with_minimal_norm() {
        let rest = Lattice::new(
            Parallelepiped::axis_aligned(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap(),
            [4, 4, 4],
        )
        .unwrap();
        let verts: Vec<DVec3> = (0..100)
            .map(|k| {
                DVec3::new(
                    (k as f64 * 0.37) % 1.8 - 0.9,
                    (k as f64 * 0.21) % 1.8 - 0.9,
                    (k as f64 * 0.13) % 1.8 - 0.9,
                )
            })
            .collect();
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let b = FfdBinding::with_options(&verts, &rest, FfdOptions::DEFAULT.with_basis(basis))
                .unwrap();
            let drags = vec![
                (3, verts[3] + DVec3::new(0.1, 0.2, 0.0)),
                (40, verts[40] + DVec3::new(0.0, -0.1, 0.15)),
            ];
            let mut pinned = vec![false; rest.len()];
            pinned[0] = true;
            let sol = inverse_ffd(&b, &rest, &drags, &pinned, 1e-12).unwrap();
            let out = b.deformed(&sol).unwrap();
            for (v, t) in &drags {
                assert_close!(out[*v].to_array(), t.to_array(), 1e-9, "{basis}");
            }
            assert_eq!(sol.points()[0], rest.points()[0]);
            // any other exact solution is larger: add a null-space move (a control point that
            // influences neither dragged vertex) and compare norms
            let norm =
                |l: &Lattice| l.displacements().iter().map(|d| d.length_squared()).sum::<f64>();
            let w3: Vec<usize> =
                b.control_weights(3).iter().chain(&b.control_weights(40)).map(|e| e.0).collect();
            if let Some(free) = (1..rest.len()).find(|i| !w3.contains(i)) {
                let mut other = sol.clone();
                other.points_mut()[free] += DVec3::X * 0.1;
                assert!(norm(&other) > norm(&sol));
            }
        }
    }

    #[test]
    fn inverse_ffd_errors() {
        let rest =
            Lattice::new(Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE).unwrap(), [2, 2, 2])
                .unwrap();
        let b = FfdBinding::new(&[DVec3::splat(0.5)], &rest).unwrap();
        assert_eq!(
            inverse_ffd(&b, &rest, &[(1, DVec3::ZERO)], &[], 0.0).unwrap_err(),
            InverseError::VertexOutOfRange { position: 0, vertex: 1 }
        );
        assert_eq!(
            inverse_ffd(&b, &rest, &[(0, DVec3::ZERO)], &[true; 8], 0.0).unwrap_err(),
            InverseError::Singular
        );
        assert!(inverse_ffd(&b, &rest, &[(0, DVec3::ZERO)], &[true; 8], 1e-3).is_ok());
    }
}
