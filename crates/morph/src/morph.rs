//! The feature-based morph: interpolate the lines, warp both images onto them, dissolve.
//!
//! ```text
//! L(t)   = interp(L_A, L_B, s(t))                      s = warp curve
//! W_A    = warp A with (L(t) → L_A),  W_B = warp B with (L(t) → L_B)
//! out    = (1 − α) W_A + α W_B                          α = dissolve curve (per pixel with a map)
//! ```
//!
//! `t = 0` returns A and `t = 1` returns B bit for bit (the warp fraction and α are exactly 0
//! or 1 there, the line set is then its own partner and the warp is a copy).

use std::fmt;

use geom::Raster;
use rayon::prelude::*;

use crate::dissolve::{Curve, Dissolve, DissolveError, blend_row};
use crate::field::{FieldError, FieldOptions, FieldWarp, RowScratch};
use crate::grid::GridError;
use crate::line::{LineInterpolation, LineIssue, LinePair, check_pairs, interpolate_pairs};
use crate::sample::Texture;

/// Why a morph frame could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum MorphError {
    /// The two images differ in size (fit one to the other first).
    SizeMismatch {
        /// Size of image A.
        a: (u32, u32),
        /// Size of image B.
        b: (u32, u32),
    },
    /// `t` is not finite.
    BadTime {
        /// The value given.
        t: f64,
    },
    /// The warp could not be prepared.
    Field(FieldError),
    /// The dissolve map does not fit.
    Dissolve(DissolveError),
    /// A grid problem (mesh morph).
    Grid(GridError),
    /// A mesh morph was asked of a project that has line pairs.
    NoMesh,
}

impl fmt::Display for MorphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MorphError::SizeMismatch { a, b } => write!(
                f,
                "images differ in size: A is {}×{}, B is {}×{} (choose a fit: crop, letterbox or stretch)",
                a.0, a.1, b.0, b.1
            ),
            MorphError::BadTime { t } => write!(f, "time t = {t} is not finite"),
            MorphError::Field(e) => e.fmt(f),
            MorphError::Dissolve(e) => e.fmt(f),
            MorphError::Grid(e) => e.fmt(f),
            MorphError::NoMesh => write!(f, "the project has line pairs, not a mesh"),
        }
    }
}

impl std::error::Error for MorphError {}

/// A Beier–Neely morph between two images.
#[derive(Clone, Debug, Default)]
pub struct FeatureMorph {
    /// The line pairs (A side, B side, optional per-line weights).
    pub pairs: Vec<LinePair>,
    /// Weights, cut-off, sampling, anti-aliasing, border.
    pub field: FieldOptions,
    /// How the in-between lines are made.
    pub interpolation: LineInterpolation,
    /// `s(t)`, the warp fraction.
    pub warp_curve: Curve,
    /// `α(t)` and how the images are blended.
    pub dissolve: Dissolve,
}

/// One morph frame and what was noticed on the way.
#[derive(Clone, Debug)]
pub struct MorphFrame {
    /// The frame.
    pub image: Raster,
    /// Zero-length and crossing lines (the frame is made anyway).
    pub issues: Vec<LineIssue>,
}

impl FeatureMorph {
    /// A morph with default options.
    pub fn new(pairs: Vec<LinePair>) -> FeatureMorph {
        FeatureMorph { pairs, ..FeatureMorph::default() }
    }

    /// The two warps of the frame at `t`: `(L(t) → L_A, L(t) → L_B)`.
    pub fn warps_at(&self, t: f64) -> Result<(FieldWarp, FieldWarp), MorphError> {
        if !t.is_finite() {
            return Err(MorphError::BadTime { t });
        }
        let s = self.warp_curve.eval(t);
        let (mid, la, lb) = interpolate_pairs(&self.pairs, s, self.interpolation);
        let per: Vec<_> = self.pairs.iter().map(|p| p.weights).collect();
        let wa = FieldWarp::new(&mid, &la, &per, &self.field).map_err(MorphError::Field)?;
        let wb = FieldWarp::new(&mid, &lb, &per, &self.field).map_err(MorphError::Field)?;
        Ok((wa, wb))
    }

    /// The morph frame at time `t ∈ [0, 1]` between `a` and `b` (of equal size).
    pub fn frame(&self, a: &Raster, b: &Raster, t: f64) -> Result<MorphFrame, MorphError> {
        check_sizes(a, b)?;
        if let Some(m) = &self.dissolve.map
            && (m.width(), m.height()) != (a.width(), a.height())
        {
            return Err(MorphError::Dissolve(DissolveError::MapSize {
                map: (m.width(), m.height()),
                image: (a.width(), a.height()),
            }));
        }
        let (wa, wb) = self.warps_at(t)?;
        let mut issues = check_pairs(&self.pairs);
        issues.extend(wa.issues().iter().cloned());
        let image = blend_warps(a, b, &wa, &wb, &self.dissolve, t);
        Ok(MorphFrame { image, issues })
    }
}

pub(crate) fn check_sizes(a: &Raster, b: &Raster) -> Result<(), MorphError> {
    if (a.width(), a.height()) != (b.width(), b.height()) {
        return Err(MorphError::SizeMismatch {
            a: (a.width(), a.height()),
            b: (b.width(), b.height()),
        });
    }
    Ok(())
}

/// Warps both images row by row and blends them (no full-frame intermediate buffers).
fn blend_warps(
    a: &Raster,
    b: &Raster,
    wa: &FieldWarp,
    wb: &FieldWarp,
    d: &Dissolve,
    t: f64,
) -> Raster {
    let w = a.width() as usize;
    let global = d.map.is_none().then(|| d.alpha(t) as f32);
    match global {
        Some(x) if x <= 0.0 => return wa.warp(a),
        Some(x) if x >= 1.0 => return wb.warp(b),
        _ => {}
    }
    let ta = Texture::new(a, wa.options().border);
    let tb = Texture::new(b, wb.options().border);
    // A zeroed buffer (fresh pages, no copy of A on one thread), every pixel written below.
    let mut out = vec![[0.0f32; 4]; a.pixels().len()];
    out.par_chunks_mut(w).enumerate().for_each_init(
        || (RowScratch::new(w), vec![[0.0f32; 4]; w], vec![0.0f32; w]),
        |(s, rowb, al), (row, o)| {
            wa.warp_row(&ta, row, o, s);
            wb.warp_row(&tb, row, rowb, s);
            d.alpha_row(t, row, al);
            blend_row(o, rowb, al, d.space);
        },
    );
    Raster::from_pixels(a.width(), a.height(), out).expect("the size of A")
}

/// Blends two already warped images with a dissolve at time `t` (into the first).
pub(crate) fn blend_images(wa: Raster, wb: &Raster, d: &Dissolve, t: f64) -> Raster {
    let w = wa.width() as usize;
    let mut out = wa;
    out.pixels_mut().par_chunks_mut(w).zip(wb.pixels().par_chunks(w)).enumerate().for_each_init(
        || vec![0.0f32; w],
        |al, (row, (o, pb))| {
            d.alpha_row(t, row, al);
            blend_row(o, pb, al, d.space);
        },
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::line::FeatureLine;
    use geom::DVec2;

    fn img(w: u32, h: u32, seed: u32) -> Raster {
        let px = (0..w * h)
            .map(|i| {
                let v = ((i.wrapping_mul(2654435761).wrapping_add(seed)) >> 8) % 256;
                [v as f32 / 255.0, (255 - v) as f32 / 255.0, 0.5, 1.0]
            })
            .collect();
        Raster::from_pixels(w, h, px).unwrap()
    }

    fn pairs() -> Vec<LinePair> {
        let l =
            |a: f64, b: f64, c: f64, d: f64| FeatureLine::new(DVec2::new(a, b), DVec2::new(c, d));
        vec![
            LinePair::new(l(2.0, 3.0, 10.0, 5.0), l(4.0, 2.0, 13.0, 8.0)),
            LinePair::new(l(12.0, 12.0, 3.0, 14.0), l(10.0, 14.0, 2.0, 12.0)),
        ]
    }

    #[test]
    fn chapter_error_10_morph_warps_both_images_and_dissolves() {
        // At t = 0 and t = 1 the frame is exactly A and B; in between it differs from both
        // and from a plain cross-dissolve.
        let (a, b) = (img(16, 16, 1), img(16, 16, 7));
        for mode in [LineInterpolation::Endpoints, LineInterpolation::CenterAngleLength] {
            let m = FeatureMorph { interpolation: mode, ..FeatureMorph::new(pairs()) };
            assert_eq!(m.frame(&a, &b, 0.0).unwrap().image, a);
            assert_eq!(m.frame(&a, &b, 1.0).unwrap().image, b);
            let mid = m.frame(&a, &b, 0.5).unwrap().image;
            let plain = blend_images(a.clone(), &b, &Dissolve::default(), 0.5);
            assert_ne!(mid, plain);
        }
    }

    #[test]
    fn different_sizes_are_a_clear_error() {
        let m = FeatureMorph::new(pairs());
        let e = m.frame(&img(16, 16, 1), &img(16, 8, 1), 0.5).unwrap_err();
        assert_eq!(e, MorphError::SizeMismatch { a: (16, 16), b: (16, 8) });
        assert!(e.to_string().contains("16×8"));
        assert!(matches!(
            m.frame(&img(4, 4, 1), &img(4, 4, 1), f64::NAN),
            Err(MorphError::BadTime { .. })
        ));
    }
}
