//! Chains of morphs A → B → C → …: one time axis over several image pairs.
//!
//! With `n` images and `n − 1` morphs, global time `t ∈ [0, 1]` falls in step
//! `k = ⌊t (n − 1)⌋` at local time `t (n − 1) − k`; `t = k/(n − 1)` gives image `k` bit for bit
//! (every morph is exact at its ends).

use std::fmt;

use geom::Raster;

use crate::grid::GridMorph;
use crate::morph::{FeatureMorph, MorphError};
use crate::tri::TriangleMorph;

/// One step of a chain: a morph between two images.
pub trait MorphStep {
    /// The frame at local time `t ∈ [0, 1]` between `a` and `b`.
    fn frame_at(&self, a: &Raster, b: &Raster, t: f64) -> Result<Raster, MorphError>;
}

impl MorphStep for FeatureMorph {
    fn frame_at(&self, a: &Raster, b: &Raster, t: f64) -> Result<Raster, MorphError> {
        Ok(self.frame(a, b, t)?.image)
    }
}

impl MorphStep for GridMorph {
    fn frame_at(&self, a: &Raster, b: &Raster, t: f64) -> Result<Raster, MorphError> {
        Ok(self.frame(a, b, t)?.image)
    }
}

impl MorphStep for TriangleMorph {
    fn frame_at(&self, a: &Raster, b: &Raster, t: f64) -> Result<Raster, MorphError> {
        Ok(self.frame(a, b, t)?.image)
    }
}

/// Why a chain frame could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainError {
    /// `steps` must be one fewer than `images` (and there must be at least two images).
    CountMismatch {
        /// Images given.
        images: usize,
        /// Morphs given.
        steps: usize,
    },
    /// A step failed.
    Step {
        /// Which step.
        index: usize,
        /// Why.
        error: MorphError,
    },
}

impl fmt::Display for ChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChainError::CountMismatch { images, steps } => {
                write!(
                    f,
                    "a chain of {images} images needs {} morphs, {steps} given",
                    images.saturating_sub(1)
                )
            }
            ChainError::Step { index, error } => write!(f, "chain step {index}: {error}"),
        }
    }
}

impl std::error::Error for ChainError {}

/// The frame at global time `t` (clamped to `[0, 1]`) of the chain `images[0] → images[1] →
/// …`, where `steps[k]` morphs `images[k]` into `images[k + 1]`.
pub fn chain_frame<M: MorphStep>(
    images: &[Raster],
    steps: &[M],
    t: f64,
) -> Result<Raster, ChainError> {
    if images.len() < 2 || steps.len() + 1 != images.len() {
        return Err(ChainError::CountMismatch { images: images.len(), steps: steps.len() });
    }
    let n = steps.len();
    let g = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * n as f64;
    let k = (g.floor() as usize).min(n - 1);
    let local = g - k as f64;
    steps[k]
        .frame_at(&images[k], &images[k + 1], local)
        .map_err(|error| ChainError::Step { index: k, error })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FeatureLine, LinePair};
    use geom::DVec2;

    #[test]
    fn chain_hits_every_image_exactly() {
        let img = |v: f32| Raster::new(8, 8, [v, v, v, 1.0]).unwrap();
        let images = [img(0.0), img(0.5), img(1.0)];
        let l = FeatureLine::new(DVec2::new(1.0, 1.0), DVec2::new(6.0, 2.0));
        let step = FeatureMorph::new(vec![LinePair::new(l, l.translated(DVec2::new(0.5, 0.0)))]);
        let steps = [step.clone(), step];
        for (t, i) in [(0.0, 0), (0.5, 1), (1.0, 2)] {
            assert_eq!(chain_frame(&images, &steps, t).unwrap(), images[i]);
        }
        let mid = chain_frame(&images, &steps, 0.75).unwrap();
        assert!((mid.get(4, 4).unwrap()[0] - 0.75).abs() < 1e-6);
        assert!(matches!(
            chain_frame(&images, &steps[..1], 0.5),
            Err(ChainError::CountMismatch { .. })
        ));
    }
}
