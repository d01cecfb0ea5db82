//! Rotation-aware, as-rigid-as-possible interpolation of matching-topology key shapes
//! (Alexa, Cohen-Or & Levin 2000), an extension of §4.4.1.
//!
//! ```text
//! per triangle f, key k:   A_fk = M_fk · M_f0⁻¹,   M = [e₁  e₂  (e₁×e₂)/√|e₁×e₂|]
//! polar decomposition:     A_fk = R_fk S_fk         (R rotation, S symmetric)
//! log rotation:            ω_fk = log R_fk           (branch chosen continuously, below)
//! at time t:               A_f(t) = exp(Σ cₖ(t) ω_fk) · Σ cₖ(t) S_fk
//! positions:               argmin_x Σ_f area_f Σ_{(i,j)∈f} |x_j − x_i − A_f(t)(p_j − p_i)|²
//! ```
//!
//! `cₖ(t)` are the coefficients of the chosen [`Interpolation`] kernel, so linear or
//! Catmull–Rom timing applies to the rotation angles and stretches rather than to the
//! vertices. The normal equations (a weighted graph Laplacian, the same for every frame) are
//! solved by Jacobi-preconditioned conjugate gradients with vertex 0 fixed; the result is
//! then translated so that the vertex centroid follows the interpolated centroid. Triangle
//! weights are the rest areas, floored at 10⁻³ of the mean area so that the slivers of merged
//! topologies do not ruin the conditioning.
//!
//! Rotation branches: a triangle rotated by ≈ π has two nearly equally short rotation vectors
//! ±π·axis. Rounding would split a mesh turned by a half-turn into triangles turning both
//! ways, and the solve would collapse it. The branch of each triangle is therefore chosen
//! nearest to its neighbour's (breadth-first over face adjacency) for the first key, and
//! nearest to the same triangle's previous key for later keys.
//!
//! Deterministic (sequential, fixed order). Keys are reproduced bitwise at key times.

use std::collections::VecDeque;
use std::fmt;

use geom::{DMat3, DVec3, Mesh};

use crate::matching::{Interpolation, KeyShapes};
use crate::polar::{exp_rotation, log_rotation, nearest_branch, polar_decomposition};
use crate::sparse::SymCsr;

/// Why an [`ArapInterpolator`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ArapError {
    /// The rest (first) key has a triangle of zero area.
    DegenerateRestTriangle {
        /// The triangle, counted from 0.
        face: usize,
    },
    /// The triangles form more than one connected piece (the solve needs one).
    Disconnected {
        /// Number of connected components.
        components: usize,
    },
}

impl fmt::Display for ArapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArapError::DegenerateRestTriangle { face } => {
                write!(
                    f,
                    "triangle {face} has zero area in the first key; ARAP needs a rest shape without degenerate triangles"
                )
            }
            ArapError::Disconnected { components } => write!(
                f,
                "the mesh has {components} connected components; ARAP interpolation needs one"
            ),
        }
    }
}

impl std::error::Error for ArapError {}

/// Precomputed ARAP interpolation of [`KeyShapes`] (bind once, evaluate every frame).
#[derive(Clone, Debug)]
pub struct ArapInterpolator {
    keys: KeyShapes,
    /// Per face, per key: rotation vector.
    omega: Vec<Vec<DVec3>>,
    /// Per face, per key: stretch.
    stretch: Vec<Vec<DMat3>>,
    weights: Vec<f64>,
    matrix: SymCsr,
    centroids: Vec<DVec3>,
    /// Triangles whose key map was a reflection (blended without a rotation factor).
    reflected: usize,
}

impl ArapInterpolator {
    /// Precomputes rotations, stretches and the system matrix.
    pub fn new(keys: KeyShapes) -> Result<Self, ArapError> {
        let tris = keys.triangles().to_vec();
        let n = keys.key(0).len();
        let rest = keys.key(0);
        let mesh = Mesh::from_triangles(rest.clone(), &tris)
            .map_err(|_| ArapError::DegenerateRestTriangle { face: 0 })?;
        let topo = mesh.topology();
        if topo.components > 1 {
            return Err(ArapError::Disconnected { components: topo.components });
        }
        let frame = |p: &[DVec3], t: [u32; 3]| -> DMat3 {
            let e1 = p[t[1] as usize] - p[t[0] as usize];
            let e2 = p[t[2] as usize] - p[t[0] as usize];
            let c = e1.cross(e2);
            let l = c.length();
            let nrm = if l > 0.0 { c / l.sqrt() } else { DVec3::ZERO };
            DMat3::from_cols(e1, e2, nrm)
        };
        let mut rest_inv = Vec::with_capacity(tris.len());
        let mut weights = Vec::with_capacity(tris.len());
        for (f, &t) in tris.iter().enumerate() {
            let m = frame(&rest, t);
            let det = m.determinant();
            if det == 0.0 || !det.is_finite() {
                return Err(ArapError::DegenerateRestTriangle { face: f });
            }
            rest_inv.push(m.inverse());
            weights.push(0.5 * m.z_axis.length_squared());
        }
        // Area weights, floored at 1e-3 × the mean area: slivers (frequent in merged
        // topologies) would otherwise make the normal equations badly conditioned.
        let mean = weights.iter().sum::<f64>() / weights.len().max(1) as f64;
        for w in &mut weights {
            *w = w.max(1e-3 * mean);
        }
        let kc = keys.key_count();
        let mut omega = vec![vec![DVec3::ZERO; kc]; tris.len()];
        let mut stretch = vec![vec![DMat3::IDENTITY; kc]; tris.len()];
        let mut reflected = 0;
        let adj = mesh.face_adjacency();
        for k in 1..kc {
            let pk = keys.key(k);
            let mut raw = vec![DVec3::ZERO; tris.len()];
            for (f, &t) in tris.iter().enumerate() {
                let a = frame(&pk, t) * rest_inv[f];
                match polar_decomposition(a) {
                    Some((r, s)) => {
                        raw[f] = log_rotation(r);
                        stretch[f][k] = s;
                    }
                    None => {
                        reflected += 1;
                        raw[f] = DVec3::ZERO;
                        stretch[f][k] = a;
                    }
                }
            }
            if k == 1 {
                // Breadth-first branch propagation over face adjacency.
                let mut seen = vec![false; tris.len()];
                for seed in 0..tris.len() {
                    if seen[seed] {
                        continue;
                    }
                    seen[seed] = true;
                    omega[seed][k] = raw[seed];
                    let mut q = VecDeque::from([seed]);
                    while let Some(f) = q.pop_front() {
                        for &g in adj.neighbors(f) {
                            let g = g as usize;
                            if !seen[g] {
                                seen[g] = true;
                                omega[g][k] = nearest_branch(raw[g], omega[f][k]);
                                q.push_back(g);
                            }
                        }
                    }
                }
            } else {
                for f in 0..tris.len() {
                    omega[f][k] = nearest_branch(raw[f], omega[f][k - 1]);
                }
            }
        }
        // System matrix: weighted graph Laplacian, vertex 0 pinned.
        let mut trip = Vec::with_capacity(tris.len() * 12);
        for (f, &t) in tris.iter().enumerate() {
            let w = weights[f];
            for e in 0..3 {
                let (i, j) = (t[e], t[(e + 1) % 3]);
                if i == 0 || j == 0 {
                    if i != 0 {
                        trip.push((i, i, w));
                    }
                    if j != 0 {
                        trip.push((j, j, w));
                    }
                    continue;
                }
                trip.push((i, i, w));
                trip.push((j, j, w));
                trip.push((i, j, -w));
                trip.push((j, i, -w));
            }
        }
        trip.push((0, 0, 1.0));
        let matrix = SymCsr::from_triplets(n, trip);
        let centroids = (0..kc)
            .map(|k| keys.key(k).iter().fold(DVec3::ZERO, |s, p| s + *p) / n as f64)
            .collect();
        Ok(ArapInterpolator { keys, omega, stretch, weights, matrix, centroids, reflected })
    }

    /// Number of triangles whose map to some key is a reflection or degenerate; those are
    /// blended affinely (no rotation factor).
    pub fn reflected_triangles(&self) -> usize {
        self.reflected
    }

    /// The key shapes.
    pub fn keys(&self) -> &KeyShapes {
        &self.keys
    }

    /// Positions at each of `times` in order; each solve starts from the previous result, so
    /// a sequence of nearby times costs far fewer iterations than separate [`Self::eval`]
    /// calls. The result depends only on `times` (sequential and deterministic).
    pub fn eval_many(&self, times: &[f64], interp: Interpolation) -> Vec<Vec<DVec3>> {
        let mut out: Vec<Vec<DVec3>> = Vec::with_capacity(times.len());
        let mut prev: Option<Vec<DVec3>> = None;
        for &t in times {
            let x = self.eval_from(t, interp, prev.as_deref());
            prev = Some(x.clone());
            out.push(x);
        }
        out
    }

    /// Positions at time `t` (frames, clamped to the key range); the keys bitwise at key
    /// times.
    pub fn eval(&self, t: f64, interp: Interpolation) -> Vec<DVec3> {
        self.eval_from(t, interp, None)
    }

    fn eval_from(&self, t: f64, interp: Interpolation, start: Option<&[DVec3]>) -> Vec<DVec3> {
        let times = self.keys.times();
        if let Some(k) = times.iter().position(|&x| x == t) {
            return self.keys.key(k);
        }
        if t <= times[0] {
            return self.keys.key(0);
        }
        if t >= times[times.len() - 1] {
            return self.keys.key(times.len() - 1);
        }
        let c = interp.coefficients(times, t);
        let rest = self.keys.key(0);
        let tris = self.keys.triangles();
        let n = rest.len();
        let mut b = vec![DVec3::ZERO; n];
        for (f, &tri) in tris.iter().enumerate() {
            let w_ = c.iter().fold(DVec3::ZERO, |s, &(k, w)| s + w * self.omega[f][k]);
            let s_ = c.iter().fold(DMat3::ZERO, |s, &(k, w)| s + self.stretch[f][k] * w);
            let a = exp_rotation(w_) * s_;
            let wt = self.weights[f];
            for e in 0..3 {
                let (i, j) = (tri[e] as usize, tri[(e + 1) % 3] as usize);
                let d = a * (rest[j] - rest[i]) * wt;
                b[j] += d;
                b[i] -= d;
            }
        }
        b[0] = DVec3::ZERO;
        // Warm start: the previous solution or the vertex blend, shifted so that vertex 0
        // sits at the origin.
        let lin = match start {
            Some(p) => p.to_vec(),
            None => self.keys.eval(t, interp),
        };
        let mut x: Vec<DVec3> = lin.iter().map(|p| *p - lin[0]).collect();
        x[0] = DVec3::ZERO;
        self.matrix.solve_cg(&b, &mut x, 1e-11, (4 * n).clamp(500, 20_000));
        let target = c.iter().fold(DVec3::ZERO, |s, &(k, w)| s + w * self.centroids[k]);
        let cur = x.iter().fold(DVec3::ZERO, |s, p| s + *p) / n as f64;
        let shift = target - cur;
        x.iter_mut().for_each(|p| *p += shift);
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::DQuat;

    fn volume(tris: &[[u32; 3]], p: &[DVec3]) -> f64 {
        tris.iter()
            .map(|t| p[t[0] as usize].dot(p[t[1] as usize].cross(p[t[2] as usize])) / 6.0)
            .sum()
    }

    #[test]
    fn arap_half_turn_keeps_volume_where_linear_collapses() {
        let m = Mesh::icosphere(1.0, 2);
        let rot = DQuat::from_rotation_z(std::f64::consts::PI);
        let b: Vec<DVec3> = m.positions.iter().map(|p| rot * *p).collect();
        let keys = KeyShapes::new(&m, vec![m.positions.clone(), b], vec![0.0, 1.0]).unwrap();
        let tris = keys.triangles().to_vec();
        let v0 = volume(&tris, &m.positions);
        let lin = keys.eval(0.5, Interpolation::Linear);
        assert!(volume(&tris, &lin).abs() < 1e-9 * v0);
        let arap = ArapInterpolator::new(keys).unwrap();
        for i in 1..10 {
            let x = arap.eval(i as f64 / 10.0, Interpolation::Linear);
            let r = volume(&tris, &x) / v0;
            assert!(r > 0.999, "t = {}: ratio {r}", i as f64 / 10.0);
        }
    }

    #[test]
    fn arap_rigid_rotation_is_exact_rotation() {
        // A 90° turn: every in-between is the rest rotated by t·90° (up to the solve).
        let m = Mesh::icosphere(1.0, 1);
        let q = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let b: Vec<DVec3> = m.positions.iter().map(|p| q * *p).collect();
        let keys = KeyShapes::new(&m, vec![m.positions.clone(), b], vec![0.0, 1.0]).unwrap();
        let arap = ArapInterpolator::new(keys).unwrap();
        let x = arap.eval(0.5, Interpolation::Linear);
        let qh = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4);
        for (v, p) in m.positions.iter().enumerate() {
            assert!((x[v] - qh * *p).length() < 1e-8, "vertex {v}");
        }
    }
}
