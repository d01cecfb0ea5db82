//! Sederberg & Parry's volume-change bound for the Bernstein FFD and a fold detector.
//!
//! `X(s, t, u)` of a Bernstein FFD of degree `(l, m, n)` is itself a trivariate Bernstein
//! polynomial; its partial derivatives have the Bernstein coefficients
//! ```text
//! ∂X/∂s: l (P_{i+1,j,k} − P_ijk)   degree (l−1, m, n)
//! ∂X/∂t: m (P_{i,j+1,k} − P_ijk)   degree (l, m−1, n)
//! ∂X/∂u: n (P_{i,j,k+1} − P_ijk)   degree (l, m, n−1)
//! ```
//! and `det J = ∂X/∂s · (∂X/∂t × ∂X/∂u)` is a Bernstein polynomial of degree
//! `(3l−1, 3m−1, 3n−1)`, computed exactly (products of Bernstein polynomials: scale by the
//! binomials, convolve, divide by the binomials of the sum degree). By the convex-hull
//! property `min coef ≤ det J / vol ≤ max coef`, which bounds the local (and so the total)
//! volume ratio, and certifies "no fold" when the minimum is positive.

use std::fmt;

use geom::DVec3;

use crate::basis::{Basis, binomials};
use crate::ffd::{FfdBinding, FfdError, FfdOptions, MEMBERSHIP_EPS, ffd_jacobian};
use crate::lattice::Lattice;

/// A trivariate polynomial in Bernstein form: `coef[i + (l+1)(j + (m+1)k)]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bernstein3 {
    /// Degrees `(l, m, n)`.
    pub degree: [usize; 3],
    /// Coefficients, `i` fastest.
    pub coef: Vec<f64>,
}

impl Bernstein3 {
    fn dims(&self) -> [usize; 3] {
        [self.degree[0] + 1, self.degree[1] + 1, self.degree[2] + 1]
    }

    /// Evaluates at `(s, t, u)`.
    pub fn eval(&self, stu: DVec3) -> f64 {
        let [a, b, c] = self.dims();
        let w = |n: usize, x: f64| {
            let mut v = vec![0.0; n];
            crate::basis::bernstein_into(&binomials(n - 1), x, &mut v);
            v
        };
        let (ws, wt, wu) = (w(a, stu.x), w(b, stu.y), w(c, stu.z));
        let mut acc = 0.0;
        for k in 0..c {
            for j in 0..b {
                for i in 0..a {
                    acc += self.coef[i + a * (j + b * k)] * ws[i] * wt[j] * wu[k];
                }
            }
        }
        acc
    }

    /// The exact product (degree = sum of degrees).
    pub fn mul(&self, o: &Bernstein3) -> Bernstein3 {
        let [a, b, c] = self.dims();
        let [p, q, r] = o.dims();
        let deg = [
            self.degree[0] + o.degree[0],
            self.degree[1] + o.degree[1],
            self.degree[2] + o.degree[2],
        ];
        let [x, y, z] = [deg[0] + 1, deg[1] + 1, deg[2] + 1];
        let scale = |f: &Bernstein3| {
            let [a, b, c] = f.dims();
            let (ba, bb, bc) = (binomials(a - 1), binomials(b - 1), binomials(c - 1));
            let mut g = f.coef.clone();
            for k in 0..c {
                for j in 0..b {
                    for i in 0..a {
                        g[i + a * (j + b * k)] *= ba[i] * bb[j] * bc[k];
                    }
                }
            }
            g
        };
        let (f, g) = (scale(self), scale(o));
        let mut h = vec![0.0; x * y * z];
        for k in 0..c {
            for j in 0..b {
                for i in 0..a {
                    let fv = f[i + a * (j + b * k)];
                    if fv == 0.0 {
                        continue;
                    }
                    for kk in 0..r {
                        for jj in 0..q {
                            for ii in 0..p {
                                h[(i + ii) + x * ((j + jj) + y * (k + kk))] +=
                                    fv * g[ii + p * (jj + q * kk)];
                            }
                        }
                    }
                }
            }
        }
        let (bx, by, bz) = (binomials(deg[0]), binomials(deg[1]), binomials(deg[2]));
        for k in 0..z {
            for j in 0..y {
                for i in 0..x {
                    h[i + x * (j + y * k)] /= bx[i] * by[j] * bz[k];
                }
            }
        }
        Bernstein3 { degree: deg, coef: h }
    }

    fn zip(&self, o: &Bernstein3, f: impl Fn(f64, f64) -> f64) -> Bernstein3 {
        debug_assert_eq!(self.degree, o.degree);
        Bernstein3 {
            degree: self.degree,
            coef: self.coef.iter().zip(&o.coef).map(|(a, b)| f(*a, *b)).collect(),
        }
    }
}

/// Errors of the Jacobian analysis.
#[derive(Clone, Debug, PartialEq)]
pub enum JacobianError {
    /// The bound needs Bernstein on every axis.
    NotBernstein,
    /// The bound needs at least 2 control points per axis.
    TooFewPoints {
        /// The axis with one point.
        axis: usize,
    },
    /// The FFD itself failed.
    Ffd(FfdError),
}

impl fmt::Display for JacobianError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JacobianError::NotBernstein => {
                write!(f, "the volume bound needs the Bernstein basis on every axis")
            }
            JacobianError::TooFewPoints { axis } => {
                write!(f, "the volume bound needs at least 2 control points on axis {axis}")
            }
            JacobianError::Ffd(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for JacobianError {}

/// Bounds on the local volume ratio `det J / det J_rest` over the whole box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeBound {
    /// Lower bound (smallest Bernstein coefficient).
    pub min: f64,
    /// Upper bound (largest coefficient).
    pub max: f64,
}

impl VolumeBound {
    /// `min > 0`: the deformation provably does not fold anywhere in the box.
    pub fn certifies_no_fold(&self) -> bool {
        self.min > 0.0
    }
}

/// `det J / volume` of a Bernstein FFD as a Bernstein polynomial over the unit cube.
pub fn jacobian_determinant(
    rest: &Lattice,
    posed: &Lattice,
    strength: f64,
) -> Result<Bernstein3, JacobianError> {
    let res = rest.resolution();
    if let Some(axis) = res.iter().position(|&n| n < 2) {
        return Err(JacobianError::TooFewPoints { axis });
    }
    if posed.resolution() != res {
        return Err(JacobianError::Ffd(FfdError::ResolutionMismatch {
            rest: res,
            posed: posed.resolution(),
        }));
    }
    let rp = rest.rest_points();
    let pts: Vec<DVec3> =
        posed.points().iter().zip(&rp).map(|(p, r)| *r + (*p - *r) * strength).collect();
    let [nu, nv, nw] = res;
    let at = |i: usize, j: usize, k: usize| pts[i + nu * (j + nv * k)];
    let diff = |axis: usize| -> [Bernstein3; 3] {
        let mut d = [nu, nv, nw];
        d[axis] -= 1;
        let degree = [d[0] - 1, d[1] - 1, d[2] - 1];
        let scale = (res[axis] - 1) as f64;
        let mut c = [
            vec![0.0; d[0] * d[1] * d[2]],
            vec![0.0; d[0] * d[1] * d[2]],
            vec![0.0; d[0] * d[1] * d[2]],
        ];
        for k in 0..d[2] {
            for j in 0..d[1] {
                for i in 0..d[0] {
                    let (ii, jj, kk) = match axis {
                        0 => (i + 1, j, k),
                        1 => (i, j + 1, k),
                        _ => (i, j, k + 1),
                    };
                    let v = (at(ii, jj, kk) - at(i, j, k)) * scale;
                    let n = i + d[0] * (j + d[1] * k);
                    c[0][n] = v.x;
                    c[1][n] = v.y;
                    c[2][n] = v.z;
                }
            }
        }
        c.map(|coef| Bernstein3 { degree, coef })
    };
    let (a, b, c) = (diff(0), diff(1), diff(2));
    let cross = |p: usize, q: usize| b[p].mul(&c[q]).zip(&b[q].mul(&c[p]), |x, y| x - y);
    let t0 = a[0].mul(&cross(1, 2));
    let t1 = a[1].mul(&cross(2, 0));
    let t2 = a[2].mul(&cross(0, 1));
    let vol = rest.frame().volume();
    let det = t0.zip(&t1, |x, y| x + y).zip(&t2, |x, y| (x + y) / vol);
    Ok(det)
}

/// Sederberg & Parry's bound on the volume ratio of a Bernstein FFD.
pub fn volume_bound(
    rest: &Lattice,
    posed: &Lattice,
    options: &FfdOptions,
) -> Result<VolumeBound, JacobianError> {
    if options.basis.iter().any(|b| *b != Basis::Bernstein) {
        return Err(JacobianError::NotBernstein);
    }
    let det = jacobian_determinant(rest, posed, options.strength)?;
    let (min, max) = det
        .coef
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(*c), hi.max(*c)));
    Ok(VolumeBound { min, max })
}

/// The result of [`fold_check`].
#[derive(Clone, Debug, PartialEq)]
pub struct FoldReport {
    /// Smallest sampled volume ratio.
    pub min_ratio: f64,
    /// Largest sampled volume ratio.
    pub max_ratio: f64,
    /// Bound vertices (inside the box) where `det J ≤ 0`: the deformation folds there.
    pub folded: Vec<usize>,
}

/// Samples the volume ratio `det J / det J_rest` at every bound vertex inside the box (any
/// basis) and lists the vertices where the map folds (`det J ≤ 0`).
pub fn fold_check(binding: &FfdBinding, posed: &Lattice) -> Result<FoldReport, FfdError> {
    let rest = binding.lattice();
    let vol = rest.frame().volume();
    let mut r =
        FoldReport { min_ratio: f64::INFINITY, max_ratio: f64::NEG_INFINITY, folded: Vec::new() };
    for (i, p) in binding.rest().iter().enumerate() {
        let stu = rest.frame().to_local(*p);
        let inside = stu.cmpge(DVec3::splat(-MEMBERSHIP_EPS)).all()
            && stu.cmple(DVec3::splat(1.0 + MEMBERSHIP_EPS)).all();
        if !inside {
            continue;
        }
        let ratio = ffd_jacobian(rest, posed, binding.options(), stu)?.determinant() / vol;
        r.min_ratio = r.min_ratio.min(ratio);
        r.max_ratio = r.max_ratio.max(ratio);
        if ratio <= 0.0 {
            r.folded.push(i);
        }
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Parallelepiped;
    use test_support::assert_close;

    fn setup(amp: f64) -> (Lattice, Lattice) {
        let f = Parallelepiped::from_box(
            DVec3::new(-1.0, -0.5, 0.0),
            DVec3::new(2.0, 1.0, 1.5),
            DVec3::new(0.2, 0.1, -0.3),
        )
        .unwrap();
        let rest = Lattice::new(f, [3, 4, 3]).unwrap();
        let mut posed = rest.clone();
        for (n, p) in posed.points_mut().iter_mut().enumerate() {
            let h = |k: u64| (((n as u64 + 5) * 2654435761 * (k + 3)) % 997) as f64 / 997.0 - 0.5;
            *p += DVec3::new(h(1), h(2), h(3)) * amp;
        }
        (rest, posed)
    }

    #[test]
    fn jacobian_polynomial_matches_sampled_determinant_and_bound_contains_it() {
        let (rest, posed) = setup(0.4);
        let det = jacobian_determinant(&rest, &posed, 1.0).unwrap();
        assert_eq!(det.degree, [5, 8, 5]);
        let bound = volume_bound(&rest, &posed, &FfdOptions::BERNSTEIN).unwrap();
        for k in 0..50 {
            let stu = DVec3::new(
                (k as f64 * 0.137) % 1.0,
                (k as f64 * 0.311) % 1.0,
                (k as f64 * 0.577) % 1.0,
            );
            let j = ffd_jacobian(&rest, &posed, &FfdOptions::BERNSTEIN, stu).unwrap();
            let sampled = j.determinant() / rest.frame().volume();
            assert_close!(det.eval(stu), sampled, 1e-11);
            assert!(bound.min <= sampled + 1e-12 && sampled <= bound.max + 1e-12);
        }
    }

    #[test]
    fn jacobian_of_rest_lattice_is_one() {
        let (rest, _) = setup(0.0);
        let b = volume_bound(&rest, &rest, &FfdOptions::BERNSTEIN).unwrap();
        assert_close!([b.min, b.max], [1.0, 1.0], 1e-12);
        assert!(b.certifies_no_fold());
    }

    #[test]
    fn fold_detector_finds_an_inverted_lattice() {
        let (rest, _) = setup(0.0);
        // mirror the lattice through its centre plane along s: det J < 0 everywhere
        let c = rest.frame().to_world(DVec3::splat(0.5));
        let s = rest.frame().axes().x_axis.normalize();
        let posed = rest.map_points(|p| p - s * 2.0 * s.dot(p - c));
        let pts: Vec<DVec3> =
            (0..20).map(|k| rest.frame().to_world(DVec3::splat(0.05 * k as f64))).collect();
        for basis in [Basis::Bernstein, Basis::BSpline] {
            let b = FfdBinding::with_options(&pts, &rest, FfdOptions::DEFAULT.with_basis(basis))
                .unwrap();
            let r = fold_check(&b, &posed).unwrap();
            assert_eq!(r.folded.len(), 20, "{basis}");
            assert_close!(r.min_ratio, -1.0, 1e-9);
        }
        let v = volume_bound(&rest, &posed, &FfdOptions::BERNSTEIN).unwrap();
        assert!(!v.certifies_no_fold());
        assert!(matches!(
            volume_bound(&rest, &posed, &FfdOptions::DEFAULT),
            Err(JacobianError::NotBernstein)
        ));
    }
}
