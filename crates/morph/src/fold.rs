//! Fold detection for any sampling map (Jacobian sign) and a warning overlay — beyond the
//! chapter.
//!
//! A warp is used backwards: output pixel `x` samples the source at `m(x)`. Where the
//! Jacobian determinant `det ∂m/∂x` is not positive, neighbouring output pixels sample the
//! source in reversed order: the image folds over itself there (Beier–Neely "ghosts" near
//! crossing lines, folded meshes). The Jacobian is taken from central differences of the map
//! at pixel centres (one-sided at the border).

use geom::Raster;

/// Pixels whose map Jacobian determinant is `≤ 0` (`map`: one `[x, y]` source position per
/// pixel, row-major, as [`crate::FieldWarp::map`]). Returns one flag per pixel.
pub fn fold_mask(map: &[[f32; 2]], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    if map.len() != w * h || w < 2 || h < 2 {
        return vec![false; map.len()];
    }
    let at = |x: usize, y: usize| map[y * w + x];
    let mut out = vec![false; w * h];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let (a, b) = (at(x1, y), at(x0, y));
            let (c, d) = (at(x, y1), at(x, y0));
            let (dxx, dyx) = ((a[0] - b[0]) as f64, (a[1] - b[1]) as f64);
            let (dxy, dyy) = ((c[0] - d[0]) as f64, (c[1] - d[1]) as f64);
            out[y * w + x] = dxx * dyy - dxy * dyx <= 0.0;
        }
    }
    out
}

/// `img` with the flagged pixels tinted (half-way to `color`).
pub fn fold_overlay(img: &Raster, mask: &[bool], color: [f32; 4]) -> Raster {
    let mut out = img.clone();
    for (p, &m) in out.pixels_mut().iter_mut().zip(mask) {
        if m {
            for c in 0..3 {
                p[c] = 0.5 * (p[c] + color[c]);
            }
            p[3] = p[3].max(color[3]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FeatureLine, FieldOptions, FieldWarp};
    use geom::DVec2;

    #[test]
    fn identity_has_no_folds_and_a_mirror_folds() {
        let l = FeatureLine::new(DVec2::new(2.0, 8.0), DVec2::new(14.0, 8.0));
        let fw = FieldWarp::new(&[l], &[l], &[], &FieldOptions::DEFAULT).unwrap();
        assert!(!fold_mask(&fw.map(16, 16), 16, 16).iter().any(|&f| f));
        // Two lines whose partners swap places: between them the map runs backwards in y.
        let here = [
            FeatureLine::new(DVec2::new(2.0, 6.0), DVec2::new(14.0, 6.0)),
            FeatureLine::new(DVec2::new(2.0, 10.0), DVec2::new(14.0, 10.0)),
        ];
        let there = [here[1], here[0]];
        let opts =
            FieldOptions::DEFAULT.with_weights(crate::LineWeights { a: 0.1, b: 2.0, p: 0.5 });
        let fw = FieldWarp::new(&here, &there, &[], &opts).unwrap();
        let mask = fold_mask(&fw.map(16, 16), 16, 16);
        assert!(mask[8 * 16 + 8], "the middle folds");
        assert!(!mask[15 * 16 + 8] || !mask[0], "not everything folds");
        let img = Raster::new(16, 16, [1.0, 1.0, 1.0, 1.0]).unwrap();
        let o = fold_overlay(&img, &mask, [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(o.get(8, 8).unwrap(), [1.0, 0.5, 0.5, 1.0]);
    }
}
