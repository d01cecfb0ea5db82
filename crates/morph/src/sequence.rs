//! Key-framed correspondences for morphing animated sequences (Parent §4.5.3).
//!
//! Line endpoints (or mesh vertices) are keyed at frames `f₀ < f₁ < …` and interpolated by a
//! cubic Hermite with Catmull-Rom (finite-difference) tangents, which allows uneven key
//! spacing:
//!
//! ```text
//! mᵢ = (Pᵢ₊₁ − Pᵢ₋₁) / (fᵢ₊₁ − fᵢ₋₁)        (one-sided at the first and last key)
//! P(f) = h₀₀(s) Pₖ + h₁₀(s) h mₖ + h₀₁(s) Pₖ₊₁ + h₁₁(s) h mₖ₊₁,   s = (f − fₖ)/h
//! ```
//!
//! Before the first key and after the last the values hold. Each frame of the output is then
//! a static morph of frame `k` of sequence A with frame `k` of sequence B.

use std::fmt;

use geom::DVec2;

use crate::line::{FeatureLine, LinePair};

/// Why a set of keys was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyError {
    /// No key was given.
    Empty,
    /// Key `index` has a different number of values than key 0.
    CountMismatch {
        /// The key.
        index: usize,
        /// Values in key 0.
        expected: usize,
        /// Values in this key.
        got: usize,
    },
    /// Key frames are not strictly increasing (or not finite) at `index`.
    NotIncreasing {
        /// The key.
        index: usize,
    },
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyError::Empty => write!(f, "no keys given"),
            KeyError::CountMismatch { index, expected, got } => {
                write!(f, "key {index} has {got} values, key 0 has {expected}")
            }
            KeyError::NotIncreasing { index } => {
                write!(f, "key {index}: frames must be finite and strictly increasing")
            }
        }
    }
}

impl std::error::Error for KeyError {}

/// Keys of a flat vector of numbers, interpolated with Catmull-Rom tangents in time.
#[derive(Clone, Debug, PartialEq)]
pub struct Keys {
    frames: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl Keys {
    /// Keys from `(frame, values)`; they are sorted by frame; every key must have the same
    /// number of values and distinct frames.
    pub fn new(mut keys: Vec<(f64, Vec<f64>)>) -> Result<Keys, KeyError> {
        if keys.is_empty() {
            return Err(KeyError::Empty);
        }
        keys.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = keys[0].1.len();
        for (i, k) in keys.iter().enumerate() {
            if k.1.len() != n {
                return Err(KeyError::CountMismatch { index: i, expected: n, got: k.1.len() });
            }
            if !k.0.is_finite() || (i > 0 && k.0 <= keys[i - 1].0) {
                return Err(KeyError::NotIncreasing { index: i });
            }
        }
        let (frames, values) = keys.into_iter().unzip();
        Ok(Keys { frames, values })
    }

    /// The key frames.
    pub fn frames(&self) -> &[f64] {
        &self.frames
    }

    fn tangent(&self, i: usize, c: usize) -> f64 {
        let (f, v) = (&self.frames, &self.values);
        let k = f.len();
        if i == 0 {
            (v[1][c] - v[0][c]) / (f[1] - f[0])
        } else if i == k - 1 {
            (v[k - 1][c] - v[k - 2][c]) / (f[k - 1] - f[k - 2])
        } else {
            (v[i + 1][c] - v[i - 1][c]) / (f[i + 1] - f[i - 1])
        }
    }

    /// The values at frame `f`. At a key frame the key's values are returned exactly.
    pub fn eval(&self, f: f64) -> Vec<f64> {
        let k = self.frames.len();
        if k == 1 || f <= self.frames[0] {
            return self.values[0].clone();
        }
        if f >= self.frames[k - 1] {
            return self.values[k - 1].clone();
        }
        let i = self.frames.partition_point(|&x| x <= f) - 1;
        if f == self.frames[i] {
            return self.values[i].clone();
        }
        let (t0, t1) = (self.frames[i], self.frames[i + 1]);
        let h = t1 - t0;
        let s = (f - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        (0..self.values[0].len())
            .map(|c| {
                h00 * self.values[i][c]
                    + h10 * h * self.tangent(i, c)
                    + h01 * self.values[i + 1][c]
                    + h11 * h * self.tangent(i + 1, c)
            })
            .collect()
    }
}

/// Line pairs keyed over frames (both sequences' lines move).
#[derive(Clone, Debug, PartialEq)]
pub struct LineKeys {
    keys: Keys,
    template: Vec<LinePair>,
}

impl LineKeys {
    /// Keys from `(frame, pairs)`; every key needs the same number of pairs. Per-line weights
    /// are taken from the first key (by frame).
    pub fn new(keys: Vec<(f64, Vec<LinePair>)>) -> Result<LineKeys, KeyError> {
        let mut sorted = keys;
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let template = sorted.first().map(|k| k.1.clone()).ok_or(KeyError::Empty)?;
        let flat = sorted
            .into_iter()
            .map(|(f, pairs)| {
                let v = pairs
                    .iter()
                    .flat_map(|p| {
                        [p.a.p.x, p.a.p.y, p.a.q.x, p.a.q.y, p.b.p.x, p.b.p.y, p.b.q.x, p.b.q.y]
                    })
                    .collect();
                (f, v)
            })
            .collect();
        Ok(LineKeys { keys: Keys::new(flat)?, template })
    }

    /// The pairs at frame `f`.
    pub fn at(&self, f: f64) -> Vec<LinePair> {
        let v = self.keys.eval(f);
        self.template
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let c = &v[8 * i..8 * i + 8];
                LinePair {
                    a: FeatureLine::new(DVec2::new(c[0], c[1]), DVec2::new(c[2], c[3])),
                    b: FeatureLine::new(DVec2::new(c[4], c[5]), DVec2::new(c[6], c[7])),
                    weights: t.weights,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn keys_interpolate_and_hold() {
        let k = Keys::new(vec![(0.0, vec![0.0]), (1.0, vec![1.0]), (3.0, vec![3.0])]).unwrap();
        // Values on a line are reproduced (tangents 1 everywhere).
        assert_close!(k.eval(2.0)[0], 2.0, 1e-12);
        assert_close!(k.eval(0.5)[0], 0.5, 1e-12);
        assert_eq!(k.eval(-1.0), vec![0.0]);
        assert_eq!(k.eval(5.0), vec![3.0]);
        assert_eq!(k.eval(1.0), vec![1.0]);
    }

    #[test]
    fn keys_reject_bad_input() {
        assert_eq!(Keys::new(vec![]), Err(KeyError::Empty));
        assert!(matches!(
            Keys::new(vec![(0.0, vec![0.0]), (1.0, vec![1.0, 2.0])]),
            Err(KeyError::CountMismatch { index: 1, .. })
        ));
        assert!(matches!(
            Keys::new(vec![(0.0, vec![0.0]), (0.0, vec![1.0])]),
            Err(KeyError::NotIncreasing { .. })
        ));
    }
}
