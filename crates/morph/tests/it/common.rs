//! Image loading and comparison helpers.

use std::path::PathBuf;

use geom::Raster;

/// Minimum PSNR (dB) against a reference (issue 7 quality bar).
pub(crate) const MIN_PSNR: f64 = 50.0;
/// Minimum fraction of 8-bit values within ±1 of the reference.
pub(crate) const MIN_WITHIN_ONE: f64 = 0.999;

pub(crate) fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

pub(crate) fn load(name: &str) -> Raster {
    let img = image::open(data(name)).unwrap_or_else(|e| panic!("{name}: {e}")).to_rgba8();
    Raster::from_rgba8(img.width(), img.height(), img.as_raw()).unwrap()
}

pub(crate) fn read(name: &str) -> String {
    std::fs::read_to_string(data(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// (PSNR over RGB in dB, fraction of RGB values within ±1, max |Δ|).
pub(crate) fn compare(actual: &Raster, reference: &Raster) -> (f64, f64, u8) {
    assert_eq!((actual.width(), actual.height()), (reference.width(), reference.height()));
    let (a, r) = (actual.to_rgba8(), reference.to_rgba8());
    let (mut se, mut within, mut n, mut max) = (0.0f64, 0usize, 0usize, 0u8);
    for (pa, pr) in a.chunks_exact(4).zip(r.chunks_exact(4)) {
        for c in 0..3 {
            let d = pa[c].abs_diff(pr[c]);
            se += (d as f64).powi(2);
            within += usize::from(d <= 1);
            max = max.max(d);
            n += 1;
        }
    }
    let mse = se / n as f64;
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    (psnr, within as f64 / n as f64, max)
}

/// Asserts the quality bar and returns the PSNR.
pub(crate) fn assert_matches(actual: &Raster, reference_name: &str) -> f64 {
    let reference = load(reference_name);
    let (psnr, within, max) = compare(actual, &reference);
    eprintln!(
        "{reference_name}: PSNR {psnr:.2} dB, {:.4}% within ±1, max |Δ| {max}",
        within * 100.0
    );
    if psnr < MIN_PSNR || within < MIN_WITHIN_ONE {
        let out = data(&reference_name.replace(".png", ".actual.png"));
        let bytes = actual.to_rgba8();
        let _ = image::save_buffer(
            &out,
            &bytes,
            actual.width(),
            actual.height(),
            image::ColorType::Rgba8,
        );
        panic!(
            "{reference_name}: PSNR {psnr:.2} dB, {:.4}% within ±1, max |Δ| {max}; actual written to {}",
            within * 100.0,
            out.display()
        );
    }
    psnr
}
