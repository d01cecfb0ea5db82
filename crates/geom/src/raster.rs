use std::fmt;

/// Why a [`Raster`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum RasterError {
    /// The pixel buffer does not hold `width × height` pixels.
    SizeMismatch {
        /// `width × height × channels` expected.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// Width or height is zero, or their product overflows.
    BadDimensions {
        /// The width asked for.
        width: u32,
        /// The height asked for.
        height: u32,
    },
}

impl fmt::Display for RasterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RasterError::SizeMismatch { expected, got } => {
                write!(f, "pixel buffer has {got} values, {expected} expected")
            }
            RasterError::BadDimensions { width, height } => {
                write!(f, "image size {width}×{height} is not allowed (zero or too large)")
            }
        }
    }
}

impl std::error::Error for RasterError {}

/// Decodes one sRGB-encoded value in `[0, 1]` to linear light (IEC 61966-2-1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Encodes one linear-light value in `[0, 1]` to sRGB (IEC 61966-2-1).
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// An RGBA image of `f32` values, row-major from the top-left, y down.
///
/// Values are nominally in `[0, 1]`, sRGB-encoded unless a function says it works in linear
/// light; alpha is straight (not premultiplied). Pixel `(x, y)` has its centre at
/// `(x + ½, y + ½)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    width: u32,
    height: u32,
    data: Vec<[f32; 4]>,
}

impl Raster {
    /// A `width × height` image filled with `color`.
    pub fn new(width: u32, height: u32, color: [f32; 4]) -> Result<Raster, RasterError> {
        let n = Self::pixel_count(width, height)?;
        Ok(Raster { width, height, data: vec![color; n] })
    }

    fn pixel_count(width: u32, height: u32) -> Result<usize, RasterError> {
        let n = (width as usize).checked_mul(height as usize);
        match n {
            Some(n) if n > 0 && n <= (1 << 32) => Ok(n),
            _ => Err(RasterError::BadDimensions { width, height }),
        }
    }

    /// An image from RGBA `f32` pixels, row-major.
    pub fn from_pixels(
        width: u32,
        height: u32,
        data: Vec<[f32; 4]>,
    ) -> Result<Raster, RasterError> {
        let n = Self::pixel_count(width, height)?;
        if data.len() != n {
            return Err(RasterError::SizeMismatch { expected: n, got: data.len() });
        }
        Ok(Raster { width, height, data })
    }

    /// An image from 8-bit RGBA bytes (`4 × width × height`), mapped to `v / 255`.
    pub fn from_rgba8(width: u32, height: u32, bytes: &[u8]) -> Result<Raster, RasterError> {
        let n = Self::pixel_count(width, height)?;
        if bytes.len() != 4 * n {
            return Err(RasterError::SizeMismatch { expected: 4 * n, got: bytes.len() });
        }
        let data =
            bytes.chunks_exact(4).map(|c| [0, 1, 2, 3].map(|i| c[i] as f32 / 255.0)).collect();
        Ok(Raster { width, height, data })
    }

    /// 8-bit RGBA bytes: each value clamped to `[0, 1]`, times 255, rounded half up.
    /// `from_rgba8` then `to_rgba8` returns the same bytes.
    pub fn to_rgba8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.data.len() * 4);
        for px in &self.data {
            out.extend(px.iter().map(|&v| to_u8(v)));
        }
        out
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[[f32; 4]] {
        &self.data
    }

    /// The pixels, row-major, mutable.
    pub fn pixels_mut(&mut self) -> &mut [[f32; 4]] {
        &mut self.data
    }

    /// Row `y` of pixels.
    ///
    /// # Panics
    /// If `y >= height`.
    pub fn row(&self, y: u32) -> &[[f32; 4]] {
        let w = self.width as usize;
        &self.data[y as usize * w..(y as usize + 1) * w]
    }

    /// Pixel `(x, y)`, or `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<[f32; 4]> {
        (x < self.width && y < self.height)
            .then(|| self.data[y as usize * self.width as usize + x as usize])
    }

    /// Sets pixel `(x, y)`; ignored outside the image.
    pub fn set(&mut self, x: u32, y: u32, px: [f32; 4]) {
        if x < self.width && y < self.height {
            self.data[y as usize * self.width as usize + x as usize] = px;
        }
    }

    /// A copy with the colour channels (not alpha) decoded from sRGB to linear light.
    pub fn to_linear(&self) -> Raster {
        self.map_rgb(srgb_to_linear)
    }

    /// A copy with the colour channels (not alpha) encoded from linear light to sRGB.
    pub fn to_srgb(&self) -> Raster {
        self.map_rgb(linear_to_srgb)
    }

    fn map_rgb(&self, f: impl Fn(f32) -> f32) -> Raster {
        let data = self.data.iter().map(|p| [f(p[0]), f(p[1]), f(p[2]), p[3]]).collect();
        Raster { width: self.width, height: self.height, data }
    }
}

fn to_u8(v: f32) -> u8 {
    // NaN maps to 0.
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raster_rgba8_round_trip_is_exact() {
        let bytes: Vec<u8> = (0..=255u8).cycle().take(4 * 8 * 8).collect();
        let r = Raster::from_rgba8(8, 8, &bytes).unwrap();
        assert_eq!(r.to_rgba8(), bytes);
        assert_eq!(r.get(1, 0), Some([4.0 / 255.0, 5.0 / 255.0, 6.0 / 255.0, 7.0 / 255.0]));
        assert_eq!(r.get(8, 0), None);
    }

    #[test]
    fn srgb_round_trip_and_known_values() {
        for i in 0..=255 {
            let c = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
        // 50% sRGB grey is about 21.4% linear light.
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn raster_rejects_bad_sizes() {
        assert!(Raster::new(0, 5, [0.0; 4]).is_err());
        assert_eq!(
            Raster::from_rgba8(2, 2, &[0; 15]),
            Err(RasterError::SizeMismatch { expected: 16, got: 15 })
        );
    }
}
