//! Fitting images of different sizes onto one canvas (stretch, crop, letterbox).
//!
//! Resampling is separable with the mesh warp's coverage filter ([`CoverageFilter::Linear`]):
//! an exact area average when shrinking, a tent interpolation when enlarging.
//!
//! [`CoverageFilter::Linear`]: crate::CoverageFilter::Linear

use std::fmt;

use geom::Raster;
use rayon::prelude::*;

use crate::grid::{Strided, resample_px};

/// How an image of another size is put onto the canvas.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Fit {
    /// Different sizes are an error.
    #[default]
    Error,
    /// Scale each axis to the canvas (the aspect ratio changes).
    Stretch,
    /// Scale uniformly to cover the canvas, centred; the overflow is cut off.
    Crop,
    /// Scale uniformly to fit inside the canvas, centred; the bars get this colour (RGBA).
    Letterbox([f32; 4]),
}

/// Why an image could not be fitted.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// The sizes differ and the fit is [`Fit::Error`].
    SizeMismatch {
        /// Canvas size.
        canvas: (u32, u32),
        /// Image size.
        image: (u32, u32),
    },
    /// The canvas has no pixels.
    EmptyCanvas,
    /// The name is not `error`, `stretch`, `crop` or `letterbox`.
    Unknown {
        /// The text given.
        text: String,
    },
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitError::SizeMismatch { canvas, image } => write!(
                f,
                "image is {}×{} but the canvas is {}×{} (choose a fit: stretch, crop or letterbox)",
                image.0, image.1, canvas.0, canvas.1
            ),
            FitError::EmptyCanvas => write!(f, "the canvas has no pixels"),
            FitError::Unknown { text } => {
                write!(f, "unknown fit {text:?} (expected error, stretch, crop or letterbox)")
            }
        }
    }
}

impl std::error::Error for FitError {}

impl Fit {
    /// Parses `error`, `stretch`, `crop` or `letterbox` (black bars).
    pub fn parse(text: &str) -> Result<Fit, FitError> {
        match text.trim() {
            "error" => Ok(Fit::Error),
            "stretch" => Ok(Fit::Stretch),
            "crop" => Ok(Fit::Crop),
            "letterbox" => Ok(Fit::Letterbox([0.0, 0.0, 0.0, 1.0])),
            t => Err(FitError::Unknown { text: t.to_string() }),
        }
    }
}

/// `img` fitted onto a `width × height` canvas. An image of the canvas size is returned
/// unchanged (whatever the fit).
pub fn fit_to(img: &Raster, width: u32, height: u32, fit: Fit) -> Result<Raster, FitError> {
    if width == 0 || height == 0 {
        return Err(FitError::EmptyCanvas);
    }
    let (iw, ih) = (img.width() as f64, img.height() as f64);
    if (img.width(), img.height()) == (width, height) {
        return Ok(img.clone());
    }
    let (cw, ch) = (width as f64, height as f64);
    // Canvas x = ox + image x · scale.
    let (sx, sy) = match fit {
        Fit::Error => {
            return Err(FitError::SizeMismatch {
                canvas: (width, height),
                image: (img.width(), img.height()),
            });
        }
        Fit::Stretch => (cw / iw, ch / ih),
        Fit::Crop => {
            let s = (cw / iw).max(ch / ih);
            (s, s)
        }
        Fit::Letterbox(_) => {
            let s = (cw / iw).min(ch / ih);
            (s, s)
        }
    };
    let (ox, oy) = (0.5 * (cw - iw * sx), 0.5 * (ch - ih * sy));
    let out = resample_affine(img, width as usize, height as usize, sx, ox, sy, oy);
    let mut out = Raster::from_pixels(width, height, out).map_err(|_| FitError::EmptyCanvas)?;
    if let Fit::Letterbox(bg) = fit {
        let w = width as usize;
        for (i, px) in out.pixels_mut().iter_mut().enumerate() {
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            if x < ox || x > ox + iw * sx || y < oy || y > oy + ih * sy {
                *px = bg;
            }
        }
    }
    Ok(out)
}

/// Separable resampling: canvas `x = ox + image_x · sx` (image coordinates), rows then
/// columns.
fn resample_affine(
    img: &Raster,
    w: usize,
    h: usize,
    sx: f64,
    ox: f64,
    sy: f64,
    oy: f64,
) -> Vec<[f32; 4]> {
    let (iw, ih) = (img.width() as usize, img.height() as usize);
    // Source centre coordinate of canvas pixel edge k (image coordinate k).
    let bx: Vec<f64> = (0..=w).map(|k| (k as f64 - ox) / sx - 0.5).collect();
    let by: Vec<f64> = (0..=h).map(|k| (k as f64 - oy) / sy - 0.5).collect();
    let mut tmp = vec![[0.0f32; 4]; w * ih];
    tmp.par_chunks_mut(w).zip(img.pixels().par_chunks(iw)).for_each(|(out, src)| {
        let line = Strided { px: src, base: 0, stride: 1, n: iw, mask: usize::MAX };
        for (k, o) in out.iter_mut().enumerate() {
            *o = resample_px(line, bx[k], bx[k + 1], 1.0);
        }
    });
    let mut out = vec![[0.0f32; 4]; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(k, orow)| {
        for (x, o) in orow.iter_mut().enumerate() {
            let col = Strided { px: &tmp, base: x, stride: w, n: ih, mask: usize::MAX };
            *o = resample_px(col, by[k], by[k + 1], 1.0);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn checker(w: u32, h: u32) -> Raster {
        Raster::from_pixels(
            w,
            h,
            (0..w * h)
                .map(|i| {
                    if ((i % w) + (i / w)).is_multiple_of(2) {
                        [1.0; 4]
                    } else {
                        [0.0, 0.0, 0.0, 1.0]
                    }
                })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn same_size_is_unchanged_and_error_fit_refuses() {
        let img = checker(8, 6);
        assert_eq!(fit_to(&img, 8, 6, Fit::Error).unwrap(), img);
        let e = fit_to(&img, 8, 8, Fit::Error).unwrap_err();
        assert_eq!(e, FitError::SizeMismatch { canvas: (8, 8), image: (8, 6) });
        assert!(e.to_string().contains("letterbox"));
    }

    #[test]
    fn halving_a_checkerboard_averages_to_grey() {
        let out = fit_to(&checker(16, 16), 8, 8, Fit::Stretch).unwrap();
        for p in out.pixels() {
            assert_close!(p[0], 0.5, 1e-6);
        }
    }

    #[test]
    fn letterbox_and_crop_keep_the_aspect() {
        let img = Raster::new(20, 10, [1.0, 0.0, 0.0, 1.0]).unwrap();
        let bg = [0.0, 0.0, 1.0, 1.0];
        let lb = fit_to(&img, 20, 20, Fit::Letterbox(bg)).unwrap();
        assert_eq!(lb.get(10, 1).unwrap(), bg); // top bar
        assert_close!(lb.get(10, 10).unwrap()[0], 1.0, 1e-6);
        let cr = fit_to(&img, 20, 20, Fit::Crop).unwrap();
        assert!(cr.pixels().iter().all(|p| (p[0] - 1.0).abs() < 1e-6));
        assert!(matches!(Fit::parse("zoom"), Err(FitError::Unknown { .. })));
    }
}
