//! Moving-least-squares image deformation (Schaefer, `McPhail` & Warren 2006), with point and
//! line handles — beyond the chapter.
//!
//! # The map
//! For a position `v`, handles `pᵢ → qᵢ` and weights `wᵢ = 1/|pᵢ − v|^{2α}`:
//!
//! ```text
//! p* = Σ wᵢ pᵢ / Σ wᵢ,  q* = Σ wᵢ qᵢ / Σ wᵢ,  p̂ᵢ = pᵢ − p*,  q̂ᵢ = qᵢ − q*
//! affine      M = (Σ wᵢ p̂ᵢᵀ p̂ᵢ)⁻¹ Σ wᵢ p̂ᵢᵀ q̂ᵢ          f(v) = (v − p*) M + q*
//! similarity  M = Σ wᵢ conj(p̂ᵢ) q̂ᵢ / Σ wᵢ |p̂ᵢ|²        (complex numbers)
//! rigid       M as similarity, divided by |M|            f(v) = (v − p*) M + q*
//! ```
//!
//! The paper's similarity and rigid formulas (its Eqs. 6–8) are these complex products in
//! 2D. At a handle (`|pᵢ − v| < 10⁻¹²`) `f(v) = qᵢ` exactly, so there are no zero-denominator
//! dots.
//!
//! Line handles are the paper's continuous formulation (its §4, integrals of the weighted
//! point terms along each segment). Here the integrals are evaluated with 8-point
//! Gauss–Legendre quadrature per segment instead of the closed forms, which is exact for the
//! `p*`/`q*` terms of far points and approximate (not interpolating) on the segment itself.
//!
//! # Images
//! An image is deformed backwards: each output pixel `x` is sent through the MLS map of the
//! *reversed* handles (`qᵢ → pᵢ`) to find where to sample the input. Optionally the map is
//! evaluated on a coarse grid (every `grid_step` pixels) and interpolated bilinearly, as the
//! paper suggests.

use std::fmt;

use geom::{DVec2, Raster};
use rayon::prelude::*;

use crate::line::FeatureLine;
use crate::sample::{Border, Sampling, Texture};

/// The transform family fitted at every point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MlsKind {
    /// Affine: may shear and scale non-uniformly.
    Affine,
    /// Similarity: rotation and uniform scale.
    Similarity,
    /// Rigid: rotation only (most "as-rigid-as-possible").
    #[default]
    Rigid,
}

/// Why an MLS deformation was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum MlsError {
    /// Source and destination handle lists differ in length.
    CountMismatch {
        /// `"points"` or `"lines"`.
        what: &'static str,
        /// Source handles.
        src: usize,
        /// Destination handles.
        dst: usize,
    },
    /// No handle at all.
    NoHandles,
    /// A handle coordinate is not finite.
    NonFinite {
        /// `"point"` or `"line"`.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// `alpha` is not positive and finite.
    BadAlpha {
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for MlsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MlsError::CountMismatch { what, src, dst } => {
                write!(f, "{src} source {what} but {dst} destination {what}")
            }
            MlsError::NoHandles => write!(f, "MLS needs at least one point or line handle"),
            MlsError::NonFinite { what, index } => write!(f, "{what} handle {index} is not finite"),
            MlsError::BadAlpha { value } => write!(f, "alpha = {value} must be finite and > 0"),
        }
    }
}

impl std::error::Error for MlsError {}

/// 8-point Gauss–Legendre nodes on [0, 1] and weights (summing to 1).
const GAUSS8: [(f64, f64); 8] = [
    (0.019_855_071_751_231_856, 0.050_614_268_145_188_13),
    (0.101_666_761_293_186_63, 0.111_190_517_226_687_24),
    (0.237_233_795_041_835_5, 0.156_853_322_938_943_64),
    (0.408_282_678_752_175, 0.181_341_891_689_181),
    (0.591_717_321_247_825, 0.181_341_891_689_181),
    (0.762_766_204_958_164_5, 0.156_853_322_938_943_64),
    (0.898_333_238_706_813_4, 0.111_190_517_226_687_24),
    (0.980_144_928_248_768_1, 0.050_614_268_145_188_13),
];

/// A prepared MLS map from handles `pᵢ` to `qᵢ`.
#[derive(Clone, Debug)]
pub struct MlsMap {
    kind: MlsKind,
    alpha: f64,
    /// Samples `(p, q, mass)`: points have mass 1, line quadrature nodes length × weight.
    samples: Vec<(DVec2, DVec2, f64)>,
    /// Point handles (exact interpolation).
    points: Vec<(DVec2, DVec2)>,
}

impl MlsMap {
    /// Handles: points `src_points[i] → dst_points[i]` and segments `src_lines[i] →
    /// dst_lines[i]`; `alpha` is the weight exponent (the paper uses 1).
    pub fn new(
        src_points: &[DVec2],
        dst_points: &[DVec2],
        src_lines: &[FeatureLine],
        dst_lines: &[FeatureLine],
        kind: MlsKind,
        alpha: f64,
    ) -> Result<MlsMap, MlsError> {
        if src_points.len() != dst_points.len() {
            return Err(MlsError::CountMismatch {
                what: "points",
                src: src_points.len(),
                dst: dst_points.len(),
            });
        }
        if src_lines.len() != dst_lines.len() {
            return Err(MlsError::CountMismatch {
                what: "lines",
                src: src_lines.len(),
                dst: dst_lines.len(),
            });
        }
        if src_points.is_empty() && src_lines.is_empty() {
            return Err(MlsError::NoHandles);
        }
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(MlsError::BadAlpha { value: alpha });
        }
        let mut samples = Vec::new();
        let mut points = Vec::new();
        for (i, (p, q)) in src_points.iter().zip(dst_points).enumerate() {
            if !(p.is_finite() && q.is_finite()) {
                return Err(MlsError::NonFinite { what: "point", index: i });
            }
            samples.push((*p, *q, 1.0));
            points.push((*p, *q));
        }
        for (i, (a, b)) in src_lines.iter().zip(dst_lines).enumerate() {
            if !(a.p.is_finite() && a.q.is_finite() && b.p.is_finite() && b.q.is_finite()) {
                return Err(MlsError::NonFinite { what: "line", index: i });
            }
            let len = a.length().max(1e-9);
            for (t, w) in GAUSS8 {
                samples.push((a.p.lerp(a.q, t), b.p.lerp(b.q, t), len * w));
            }
        }
        Ok(MlsMap { kind, alpha, samples, points })
    }

    /// `f(v)`.
    pub fn apply(&self, v: DVec2) -> DVec2 {
        for (p, q) in &self.points {
            if (*p - v).length_squared() < 1e-24 {
                return *q;
            }
        }
        let (mut sw, mut ps, mut qs) = (0.0, DVec2::ZERO, DVec2::ZERO);
        let ws: Vec<f64> = self
            .samples
            .iter()
            .map(|(p, _, m)| m / (*p - v).length_squared().max(1e-24).powf(self.alpha))
            .collect();
        for ((p, q, _), w) in self.samples.iter().zip(&ws) {
            sw += w;
            ps += *p * *w;
            qs += *q * *w;
        }
        let (ps, qs) = (ps / sw, qs / sw);
        let d = v - ps;
        match self.kind {
            MlsKind::Affine => {
                // Σ w p̂ᵀ p̂ (2×2, symmetric) and Σ w p̂ᵀ q̂.
                let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
                let (mut m00, mut m01, mut m10, mut m11) = (0.0, 0.0, 0.0, 0.0);
                for ((p, q, _), w) in self.samples.iter().zip(&ws) {
                    let (ph, qh) = (*p - ps, *q - qs);
                    a += w * ph.x * ph.x;
                    b += w * ph.x * ph.y;
                    c += w * ph.y * ph.y;
                    m00 += w * ph.x * qh.x;
                    m01 += w * ph.x * qh.y;
                    m10 += w * ph.y * qh.x;
                    m11 += w * ph.y * qh.y;
                }
                let det = a * c - b * b;
                if det.abs() < 1e-12 * (a * c).abs().max(1e-300) {
                    // Collinear handles: fall back to the similarity fit.
                    return self.similarity(d, ps, qs, &ws, false);
                }
                // (v − p*) · inv · M, row vector.
                let (i00, i01, i11) = (c / det, -b / det, a / det);
                let r = DVec2::new(d.x * i00 + d.y * i01, d.x * i01 + d.y * i11);
                DVec2::new(r.x * m00 + r.y * m10, r.x * m01 + r.y * m11) + qs
            }
            MlsKind::Similarity => self.similarity(d, ps, qs, &ws, false),
            MlsKind::Rigid => self.similarity(d, ps, qs, &ws, true),
        }
    }

    fn similarity(&self, d: DVec2, ps: DVec2, qs: DVec2, ws: &[f64], rigid: bool) -> DVec2 {
        // M = Σ w conj(p̂) q̂ / Σ w |p̂|²  (complex).
        let (mut re, mut im, mut mu) = (0.0, 0.0, 0.0);
        for ((p, q, _), w) in self.samples.iter().zip(ws) {
            let (ph, qh) = (*p - ps, *q - qs);
            re += w * (ph.x * qh.x + ph.y * qh.y);
            im += w * (ph.x * qh.y - ph.y * qh.x);
            mu += w * ph.length_squared();
        }
        let (mut mr, mut mi) = if mu > 0.0 { (re / mu, im / mu) } else { (1.0, 0.0) };
        if rigid {
            let n = mr.hypot(mi);
            if n > 0.0 {
                mr /= n;
                mi /= n;
            } else {
                (mr, mi) = (1.0, 0.0);
            }
        }
        DVec2::new(d.x * mr - d.y * mi, d.x * mi + d.y * mr) + qs
    }
}

/// Deforms an image so that the content at the handles `src` moves to `dst`.
#[derive(Clone, Debug)]
pub struct MlsWarp {
    inverse: MlsMap,
    /// Evaluate the map every `grid_step` pixels and interpolate (1 = every pixel).
    pub grid_step: usize,
    /// Reconstruction filter.
    pub sampling: Sampling,
    /// Outside the source.
    pub border: Border,
}

impl MlsWarp {
    /// Handles as in [`MlsMap::new`] (source → destination positions, image coordinates).
    pub fn new(
        src_points: &[DVec2],
        dst_points: &[DVec2],
        src_lines: &[FeatureLine],
        dst_lines: &[FeatureLine],
        kind: MlsKind,
        alpha: f64,
    ) -> Result<MlsWarp, MlsError> {
        // The backward map: from the deformed handles to the original ones.
        let inverse = MlsMap::new(dst_points, src_points, dst_lines, src_lines, kind, alpha)?;
        Ok(MlsWarp { inverse, grid_step: 1, sampling: Sampling::Bilinear, border: Border::Clamp })
    }

    /// Where output position `x` samples the input.
    pub fn source_position(&self, x: DVec2) -> DVec2 {
        self.inverse.apply(x)
    }

    /// The deformed image.
    pub fn warp(&self, img: &Raster) -> Raster {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let step = self.grid_step.max(1);
        // Map at grid nodes (pixel centres every `step` pixels, last row/column included).
        let gx: Vec<usize> = (0..w).step_by(step).chain(std::iter::once(w - 1)).collect();
        let gy: Vec<usize> = (0..h).step_by(step).chain(std::iter::once(h - 1)).collect();
        let nodes: Vec<DVec2> = gy
            .par_iter()
            .flat_map_iter(|&y| {
                gx.iter()
                    .map(move |&x| self.inverse.apply(DVec2::new(x as f64 + 0.5, y as f64 + 0.5)))
            })
            .collect();
        let tex = Texture::new(img, self.border);
        let mut out = img.clone();
        let ngx = gx.len();
        out.pixels_mut().par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            let iy = (y / step).min(gy.len() - 2);
            let (y0, y1) = (gy[iy], gy[iy + 1]);
            let fy = if y1 > y0 { (y - y0) as f64 / (y1 - y0) as f64 } else { 0.0 };
            for (x, o) in row.iter_mut().enumerate() {
                let src = if step == 1 {
                    nodes[y * ngx + x]
                } else {
                    let ix = (x / step).min(ngx - 2);
                    let (x0, x1) = (gx[ix], gx[ix + 1]);
                    let fx = if x1 > x0 { (x - x0) as f64 / (x1 - x0) as f64 } else { 0.0 };
                    let n = |i: usize, j: usize| nodes[i * ngx + j];
                    let top = n(iy, ix).lerp(n(iy, ix + 1), fx);
                    let bot = n(iy + 1, ix).lerp(n(iy + 1, ix + 1), fx);
                    top.lerp(bot, fy)
                };
                *o = tex.sample(self.sampling, (src.x - 0.5) as f32, (src.y - 0.5) as f32);
            }
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn pts() -> Vec<DVec2> {
        vec![DVec2::new(1.0, 1.0), DVec2::new(9.0, 2.0), DVec2::new(5.0, 8.0), DVec2::new(2.0, 7.0)]
    }

    #[test]
    fn mls_interpolates_handles_and_keeps_identity() {
        let p = pts();
        let q: Vec<DVec2> =
            p.iter().map(|v| *v + DVec2::new((v.y * 0.7).sin(), 0.3 * v.x)).collect();
        for kind in [MlsKind::Affine, MlsKind::Similarity, MlsKind::Rigid] {
            let m = MlsMap::new(&p, &q, &[], &[], kind, 1.0).unwrap();
            for (a, b) in p.iter().zip(&q) {
                assert_eq!(m.apply(*a), *b);
            }
            let id = MlsMap::new(&p, &p, &[], &[], kind, 1.0).unwrap();
            let v = DVec2::new(4.3, 3.9);
            assert_close!(id.apply(v).to_array(), v.to_array(), 1e-12);
        }
    }

    #[test]
    fn mls_reproduces_its_transform_family() {
        let p = pts();
        let (c, s) = (0.6f64.cos(), 0.6f64.sin());
        let rot =
            |v: DVec2| DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y) + DVec2::new(3.0, -1.0);
        let q: Vec<DVec2> = p.iter().map(|v| rot(*v)).collect();
        let v = DVec2::new(6.2, 4.4);
        for kind in [MlsKind::Affine, MlsKind::Similarity, MlsKind::Rigid] {
            let m = MlsMap::new(&p, &q, &[], &[], kind, 1.0).unwrap();
            assert_close!(m.apply(v).to_array(), rot(v).to_array(), 1e-10);
        }
        let shear = |v: DVec2| DVec2::new(v.x + 0.5 * v.y, 1.5 * v.y);
        let q: Vec<DVec2> = p.iter().map(|v| shear(*v)).collect();
        let m = MlsMap::new(&p, &q, &[], &[], MlsKind::Affine, 1.0).unwrap();
        assert_close!(m.apply(v).to_array(), shear(v).to_array(), 1e-10);
        // Scaled handles: similarity scales, rigid does not.
        let q: Vec<DVec2> = p.iter().map(|v| *v * 2.0).collect();
        let m = MlsMap::new(&p, &q, &[], &[], MlsKind::Similarity, 1.0).unwrap();
        assert_close!(m.apply(v).to_array(), (v * 2.0).to_array(), 1e-10);
    }

    #[test]
    fn line_handles_translate_and_rotate() {
        let a = [
            FeatureLine::new(DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0)),
            FeatureLine::new(DVec2::new(0.0, 5.0), DVec2::new(0.0, 15.0)),
        ];
        let t = DVec2::new(2.0, 3.0);
        let b: Vec<FeatureLine> = a.iter().map(|l| l.translated(t)).collect();
        let m = MlsMap::new(&[], &[], &a, &b, MlsKind::Rigid, 1.0).unwrap();
        let v = DVec2::new(4.0, 6.0);
        assert_close!(m.apply(v).to_array(), (v + t).to_array(), 1e-9);
        assert!(MlsMap::new(&[], &[], &[], &[], MlsKind::Rigid, 1.0).is_err());
        assert!(matches!(
            MlsMap::new(&pts(), &pts()[..2], &[], &[], MlsKind::Rigid, 1.0),
            Err(MlsError::CountMismatch { .. })
        ));
    }

    #[test]
    fn image_warp_moves_content_and_grid_mode_is_close() {
        let w = 32;
        let img = Raster::from_pixels(
            w,
            w,
            (0..w * w).map(|i| [(i % w) as f32 / 32.0, (i / w) as f32 / 32.0, 0.0, 1.0]).collect(),
        )
        .unwrap();
        let p = vec![
            DVec2::new(4.0, 4.0),
            DVec2::new(28.0, 4.0),
            DVec2::new(4.0, 28.0),
            DVec2::new(28.0, 28.0),
        ];
        let q: Vec<DVec2> = p.iter().map(|v| *v + DVec2::new(2.0, 0.0)).collect();
        let mut wp = MlsWarp::new(&p, &q, &[], &[], MlsKind::Rigid, 1.0).unwrap();
        let out = wp.warp(&img);
        // Output (16, 16) shows input (14, 16).
        assert_close!(out.get(16, 16).unwrap()[0], 14.0 / 32.0, 1e-5);
        wp.grid_step = 4;
        let coarse = wp.warp(&img);
        assert_close!(coarse.get(16, 16).unwrap()[0], 14.0 / 32.0, 1e-5);
    }
}
