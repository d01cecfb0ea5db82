//! Matching topology (§4.4.1): vertex-by-vertex interpolation of key shapes that share one
//! vertex–edge structure.
//!
//! The in-between at time `t` is a combination `Σ cᵢ(t) Pᵢ` of the key position arrays, with
//! coefficients from the chosen [`Interpolation`] kernel. At a key time the key is returned
//! bitwise.
//!
//! The key-frame kernels are small local ones (linear and Catmull–Rom/cardinal Hermite, §4.1):
//! the `curves` crate did not exist when this was written.

use std::fmt;

use geom::{DVec3, Mesh};

/// Why key shapes were refused.
#[derive(Clone, Debug, PartialEq)]
pub enum MatchingError {
    /// Fewer than two keys.
    TooFewKeys {
        /// Keys given.
        got: usize,
    },
    /// Key times must be finite and strictly increasing.
    KeysNotSorted {
        /// The first key whose time is not greater than its predecessor's.
        index: usize,
    },
    /// A key has a different vertex count than the topology.
    VertexCountMismatch {
        /// The key, counted from 0.
        key: usize,
        /// Vertices in the key.
        got: usize,
        /// Vertices of the topology.
        expected: usize,
    },
    /// A key position is NaN or infinite.
    NonFinite {
        /// The key, counted from 0.
        key: usize,
        /// The vertex.
        vertex: usize,
    },
}

impl fmt::Display for MatchingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MatchingError::TooFewKeys { got } => {
                write!(f, "shape interpolation needs at least 2 keys, got {got}")
            }
            MatchingError::KeysNotSorted { index } => {
                write!(f, "key {index}: key times must be finite and strictly increasing")
            }
            MatchingError::VertexCountMismatch { key, got, expected } => {
                write!(f, "key {key} has {got} vertices but the shared topology has {expected}")
            }
            MatchingError::NonFinite { key, vertex } => {
                write!(f, "key {key}, vertex {vertex}: position is NaN or infinite")
            }
        }
    }
}

impl std::error::Error for MatchingError {}

/// How values are interpolated between key times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Piecewise linear: `(1 − u) Pₖ + u Pₖ₊₁`.
    #[default]
    Linear,
    /// Catmull–Rom through the keys (cubic Hermite, tangent at key k
    /// `(Pₖ₊₁ − Pₖ₋₁)/(tₖ₊₁ − tₖ₋₁)` scaled to the segment, one-sided at the ends). C¹ in time;
    /// with two keys it is linear in value but eased-in-out free (the end tangents are the chord).
    CatmullRom,
}

impl Interpolation {
    /// Coefficients `(key, cᵢ)` with `value(t) = Σ cᵢ Pᵢ` for key times `times` (sorted,
    /// at least two). `t` is clamped to the key range. At most four entries.
    pub(crate) fn coefficients(self, times: &[f64], t: f64) -> Vec<(usize, f64)> {
        let n = times.len();
        let t = t.clamp(times[0], times[n - 1]);
        let k = match times.iter().position(|&x| x > t) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => n - 2,
        }
        .min(n - 2);
        let (t0, t1) = (times[k], times[k + 1]);
        let h = t1 - t0;
        let u = (t - t0) / h;
        match self {
            Interpolation::Linear => vec![(k, 1.0 - u), (k + 1, u)],
            Interpolation::CatmullRom => {
                let u2 = u * u;
                let u3 = u2 * u;
                let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
                let h10 = u3 - 2.0 * u2 + u;
                let h01 = -2.0 * u3 + 3.0 * u2;
                let h11 = u3 - u2;
                let mut c = vec![(k, h00), (k + 1, h01)];
                // Tangent (per unit time) at key j as a combination of key values.
                let tangent = |j: usize| -> Vec<(usize, f64)> {
                    if j == 0 {
                        vec![(1, 1.0 / (times[1] - times[0])), (0, -1.0 / (times[1] - times[0]))]
                    } else if j == n - 1 {
                        let d = times[n - 1] - times[n - 2];
                        vec![(n - 1, 1.0 / d), (n - 2, -1.0 / d)]
                    } else {
                        let d = times[j + 1] - times[j - 1];
                        vec![(j + 1, 1.0 / d), (j - 1, -1.0 / d)]
                    }
                };
                for (i, w) in tangent(k) {
                    c.push((i, w * h10 * h));
                }
                for (i, w) in tangent(k + 1) {
                    c.push((i, w * h11 * h));
                }
                c.sort_by_key(|e| e.0);
                let mut merged: Vec<(usize, f64)> = Vec::with_capacity(4);
                for (i, w) in c {
                    match merged.last_mut() {
                        Some(last) if last.0 == i => last.1 += w,
                        _ => merged.push((i, w)),
                    }
                }
                merged
            }
        }
    }
}

/// Key shapes with one shared topology: `keys[k][v]` is vertex `v` of key `k`, shown at time
/// `times[k]` (frames).
///
/// # Example
/// ```
/// use geom::{DVec3, Mesh};
/// use shape::{Interpolation, KeyShapes};
/// let a = Mesh::icosphere(1.0, 1);
/// let b: Vec<DVec3> = a.positions.iter().map(|p| *p * 2.0).collect();
/// let keys = KeyShapes::new(&a, vec![a.positions.clone(), b], vec![0.0, 10.0]).unwrap();
/// let mid = keys.eval(5.0, Interpolation::Linear);
/// assert!((mid[0].length() - 1.5).abs() < 1e-12);
/// assert_eq!(keys.eval(10.0, Interpolation::Linear), keys.key(1));
/// ```
#[derive(Clone, Debug)]
pub struct KeyShapes {
    triangles: Vec<[u32; 3]>,
    keys: Vec<Vec<DVec3>>,
    times: Vec<f64>,
}

impl KeyShapes {
    /// Key shapes for the topology of `mesh` (triangulated); `keys` replace its positions.
    pub fn new(mesh: &Mesh, keys: Vec<Vec<DVec3>>, times: Vec<f64>) -> Result<Self, MatchingError> {
        Self::from_triangles(mesh.triangles(), mesh.vertex_count(), keys, times)
    }

    /// Key shapes from a triangle list over `vertex_count` vertices.
    pub fn from_triangles(
        triangles: Vec<[u32; 3]>,
        vertex_count: usize,
        keys: Vec<Vec<DVec3>>,
        times: Vec<f64>,
    ) -> Result<Self, MatchingError> {
        if keys.len() < 2 || times.len() != keys.len() {
            return Err(MatchingError::TooFewKeys { got: keys.len().min(times.len()) });
        }
        for i in 0..times.len() {
            if !times[i].is_finite() || (i > 0 && times[i] <= times[i - 1]) {
                return Err(MatchingError::KeysNotSorted { index: i });
            }
        }
        for (k, key) in keys.iter().enumerate() {
            if key.len() != vertex_count {
                return Err(MatchingError::VertexCountMismatch {
                    key: k,
                    got: key.len(),
                    expected: vertex_count,
                });
            }
            if let Some(v) = key.iter().position(|p| !p.is_finite()) {
                return Err(MatchingError::NonFinite { key: k, vertex: v });
            }
        }
        Ok(KeyShapes { triangles, keys, times })
    }

    /// The shared triangles.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Key `k`'s positions.
    ///
    /// # Panics
    /// If `k` is not a key index.
    pub fn key(&self, k: usize) -> Vec<DVec3> {
        self.keys[k].clone()
    }

    /// Number of keys.
    pub fn key_count(&self) -> usize {
        self.keys.len()
    }

    /// Key times (frames).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Positions at time `t` (clamped to the key range). Exactly the key at key times.
    pub fn eval(&self, t: f64, interp: Interpolation) -> Vec<DVec3> {
        if let Some(k) = self.times.iter().position(|&x| x == t) {
            return self.keys[k].clone();
        }
        if t <= self.times[0] {
            return self.keys[0].clone();
        }
        if t >= self.times[self.times.len() - 1] {
            return self.keys[self.keys.len() - 1].clone();
        }
        let c = interp.coefficients(&self.times, t);
        let n = self.keys[0].len();
        (0..n).map(|v| c.iter().fold(DVec3::ZERO, |s, &(k, w)| s + w * self.keys[k][v])).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catmull_rom_coefficients_sum_to_one_and_pass_keys() {
        let times = [0.0, 1.0, 3.0, 4.0];
        for i in 0..=40 {
            let t = i as f64 * 0.1;
            let c = Interpolation::CatmullRom.coefficients(&times, t);
            let s: f64 = c.iter().map(|e| e.1).sum();
            assert!((s - 1.0).abs() < 1e-12, "t = {t}: {s}");
        }
        let c = Interpolation::CatmullRom.coefficients(&times, 1.0);
        assert!(c.iter().all(|&(k, w)| if k == 1 {
            (w - 1.0).abs() < 1e-15
        } else {
            w.abs() < 1e-15
        }));
    }

    #[test]
    fn catmull_rom_reproduces_linear_motion() {
        // Keys on a straight line at uniform speed: the spline must be exactly that line.
        let times = [0.0, 2.0, 3.0, 7.0];
        let vals: Vec<f64> = times.iter().map(|t| 5.0 * t + 1.0).collect();
        for i in 0..=70 {
            let t = i as f64 * 0.1;
            let c = Interpolation::CatmullRom.coefficients(&times, t);
            let v: f64 = c.iter().map(|&(k, w)| w * vals[k]).sum();
            assert!((v - (5.0 * t + 1.0)).abs() < 1e-10, "t = {t}");
        }
    }

    #[test]
    fn key_shapes_refuse_bad_input() {
        let m = Mesh::icosphere(1.0, 0);
        let p = m.positions.clone();
        assert_eq!(
            KeyShapes::new(&m, vec![p.clone()], vec![0.0]).unwrap_err(),
            MatchingError::TooFewKeys { got: 1 }
        );
        assert_eq!(
            KeyShapes::new(&m, vec![p.clone(), p.clone()], vec![1.0, 1.0]).unwrap_err(),
            MatchingError::KeysNotSorted { index: 1 }
        );
        assert!(matches!(
            KeyShapes::new(&m, vec![p.clone(), p[1..].to_vec()], vec![0.0, 1.0]),
            Err(MatchingError::VertexCountMismatch { key: 1, .. })
        ));
    }
}
