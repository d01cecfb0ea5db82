//! PNG and JPEG images (through the `image` crate).

use std::io::Cursor;
use std::path::Path;

use ::image::{ImageFormat, ImageReader};
use geom::Raster;

use crate::{Error, Limits, write_atomic_bytes};

/// Reads a PNG or JPEG file (detected from its content) into an RGBA raster with values in
/// `[0, 1]`. 8-bit images map to `v / 255` exactly; 16-bit PNGs keep their precision.
pub fn read(path: &Path, limits: &Limits) -> Result<Raster, Error> {
    let bytes = crate::error::read_file(path, limits.max_file_bytes)?;
    decode(path, &bytes, limits)
}

/// Decodes PNG or JPEG bytes; `path` only names the source in errors.
pub fn decode(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Raster, Error> {
    let format =
        ::image::guess_format(bytes).map_err(|_| Error::new(path, "not a PNG or JPEG image"))?;
    if !matches!(format, ImageFormat::Png | ImageFormat::Jpeg) {
        return Err(Error::new(
            path,
            format!("{format:?} images are not supported; use PNG or JPEG"),
        ));
    }
    let mut reader = ImageReader::with_format(Cursor::new(bytes), format);
    let mut lim = ::image::Limits::default();
    lim.max_alloc = Some(limits.max_pixels.saturating_mul(16));
    reader.limits(lim.clone());
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| Error::new(path, format!("cannot read the image header: {e}")))?;
    if w == 0 || h == 0 {
        return Err(Error::new(path, format!("the image is {w}×{h}: it has no pixels")));
    }
    if w as u64 * h as u64 > limits.max_pixels {
        return Err(Error::new(
            path,
            format!("the image is {w}×{h}, more pixels than the limit of {}", limits.max_pixels),
        ));
    }
    let mut reader = ImageReader::with_format(Cursor::new(bytes), format);
    reader.limits(lim);
    let img =
        reader.decode().map_err(|e| Error::new(path, format!("cannot decode the image: {e}")))?;
    let raster = if img.color().bytes_per_pixel() / img.color().channel_count() > 1 {
        let data = img.to_rgba32f().pixels().map(|p| p.0).collect();
        Raster::from_pixels(w, h, data)
    } else {
        Raster::from_rgba8(w, h, img.to_rgba8().as_raw())
    };
    raster.map_err(|e| Error::new(path, e.to_string()))
}

/// Encodes a raster as 8-bit RGBA PNG bytes.
pub fn encode_png(raster: &Raster) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    ::image::codecs::png::PngEncoder::new(&mut out)
        .write_image_rgba(raster)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

trait WriteRgba {
    fn write_image_rgba(self, r: &Raster) -> ::image::ImageResult<()>;
}

impl<W: std::io::Write> WriteRgba for ::image::codecs::png::PngEncoder<W> {
    fn write_image_rgba(self, r: &Raster) -> ::image::ImageResult<()> {
        use ::image::ImageEncoder;
        self.write_image(&r.to_rgba8(), r.width(), r.height(), ::image::ExtendedColorType::Rgba8)
    }
}

/// Writes a raster as PNG (`.png`) or JPEG (`.jpg`/`.jpeg`, quality 92, alpha dropped), chosen
/// by extension, atomically.
pub fn write(path: &Path, raster: &Raster) -> Result<(), Error> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let bytes = match ext.as_str() {
        "png" => encode_png(raster).map_err(|e| Error::new(path, e))?,
        "jpg" | "jpeg" => {
            use ::image::ImageEncoder;
            let rgba = raster.to_rgba8();
            let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            let mut out = Vec::new();
            ::image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 92)
                .write_image(
                    &rgb,
                    raster.width(),
                    raster.height(),
                    ::image::ExtendedColorType::Rgb8,
                )
                .map_err(|e| Error::new(path, e.to_string()))?;
            out
        }
        _ => {
            return Err(Error::new(
                path,
                format!("unknown image extension '.{ext}'; use .png, .jpg or .jpeg"),
            ));
        }
    };
    write_atomic_bytes(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_is_exact() {
        let bytes: Vec<u8> = (0..4 * 5 * 3).map(|i| (i * 37 % 256) as u8).collect();
        let r = Raster::from_rgba8(5, 3, &bytes).unwrap();
        let png = encode_png(&r).unwrap();
        let back = decode(Path::new("a.png"), &png, &Limits::DEFAULT).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn image_errors() {
        let e = |b: &[u8]| decode(Path::new("x.png"), b, &Limits::DEFAULT).unwrap_err().to_string();
        assert!(e(b"garbage").contains("not a PNG or JPEG"));
        let r = Raster::new(64, 64, [0.5; 4]).unwrap();
        let png = encode_png(&r).unwrap();
        assert!(
            e(&png[..png.len() / 2]).starts_with("x.png: cannot"),
            "{}",
            e(&png[..png.len() / 2])
        );
        let lim = Limits::DEFAULT.with_max_pixels(100);
        let big = decode(Path::new("x.png"), &png, &lim).unwrap_err().to_string();
        assert!(big.contains("limit"), "{big}");
    }
}
