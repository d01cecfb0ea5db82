//! Animated images: GIF (global palette, changed-rectangle frames) and APNG.

use crate::ExportError;
use crate::atomic::write_bytes_atomic;
use geom::Raster;
use std::collections::{BTreeSet, HashMap};
use std::path::Path;

fn check_frames(frames: &[Raster], fps: f64) -> Result<(u32, u32), ExportError> {
    let first = frames.first().ok_or(ExportError::NoFrames)?;
    let (w, h) = (first.width(), first.height());
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(ExportError::Encode {
            format: "GIF/APNG",
            message: format!("{w}×{h} is too large"),
        });
    }
    if let Some(i) = frames.iter().position(|f| f.width() != w || f.height() != h) {
        return Err(ExportError::FrameSizeMismatch {
            index: i,
            expected: (w, h),
            got: (frames[i].width(), frames[i].height()),
        });
    }
    if !(fps > 0.0 && fps.is_finite()) {
        return Err(ExportError::BadFps { fps });
    }
    Ok((w, h))
}

/// GIF delays in hundredths of a second: frame `i` lasts `round(100(i+1)/fps) − round(100i/fps)`
/// so the total duration stays exact (at 24 fps: 4, 4, 5, 4, 4, 4, …).
pub fn gif_delays(n: usize, fps: f64) -> Vec<u16> {
    let at = |i: usize| (100.0 * i as f64 / fps).round() as i64;
    (0..n).map(|i| (at(i + 1) - at(i)).clamp(1, u16::MAX as i64) as u16).collect()
}

/// Encodes an animated GIF that loops forever.
///
/// One global palette for all frames: the exact colours when the whole sequence has at most
/// 256 (sorted, so the file is deterministic), otherwise `NeuQuant` (`color_quant`, sample
/// factor 10) trained on every frame in order. Frame 0 is written whole; each later frame only
/// as the rectangle where its palette indices differ from the previous frame (disposal
/// "keep"), which is what makes preview GIFs small. Alpha is dropped (GIF has 1-bit alpha).
pub fn encode_gif(frames: &[Raster], fps: f64) -> Result<Vec<u8>, ExportError> {
    let (w, h) = check_frames(frames, fps)?;
    let rgba: Vec<Vec<u8>> = frames.iter().map(Raster::to_rgba8).collect();
    let mut colours = BTreeSet::new();
    'scan: for f in &rgba {
        for p in f.chunks_exact(4) {
            colours.insert([p[0], p[1], p[2]]);
            if colours.len() > 256 {
                break 'scan;
            }
        }
    }
    let (palette, indices): (Vec<u8>, Vec<Vec<u8>>) = if colours.len() <= 256 {
        let list: Vec<[u8; 3]> = colours.into_iter().collect();
        let lookup: HashMap<[u8; 3], u8> =
            list.iter().enumerate().map(|(i, c)| (*c, i as u8)).collect();
        let idx = rgba
            .iter()
            .map(|f| f.chunks_exact(4).map(|p| lookup[&[p[0], p[1], p[2]]]).collect())
            .collect();
        (list.concat(), idx)
    } else {
        let all: Vec<u8> = rgba
            .iter()
            .flat_map(|f| f.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2], 255]))
            .collect();
        let nq = color_quant::NeuQuant::new(10, 256, &all);
        let mut cache: HashMap<[u8; 3], u8> = HashMap::new();
        let idx = rgba
            .iter()
            .map(|f| {
                f.chunks_exact(4)
                    .map(|p| {
                        let c = [p[0], p[1], p[2]];
                        *cache
                            .entry(c)
                            .or_insert_with(|| nq.index_of(&[c[0], c[1], c[2], 255]) as u8)
                    })
                    .collect()
            })
            .collect();
        (nq.color_map_rgb(), idx)
    };
    let mut out = Vec::new();
    {
        let err =
            |e: gif::EncodingError| ExportError::Encode { format: "GIF", message: e.to_string() };
        let mut enc = gif::Encoder::new(&mut out, w as u16, h as u16, &palette).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        let delays = gif_delays(frames.len(), fps);
        let (wu, hu) = (w as usize, h as usize);
        for (i, idx) in indices.iter().enumerate() {
            // The changed rectangle against the previous frame (the whole frame for frame 0;
            // a 1 × 1 rectangle for an unchanged frame, which GIF needs to carry the delay).
            let (x0, y0, x1, y1) = if i == 0 {
                (0, 0, wu - 1, hu - 1)
            } else {
                let prev = &indices[i - 1];
                let mut r: Option<(usize, usize, usize, usize)> = None;
                for y in 0..hu {
                    for x in 0..wu {
                        if idx[y * wu + x] != prev[y * wu + x] {
                            r = Some(match r {
                                None => (x, y, x, y),
                                Some((a, b, c, d)) => (a.min(x), b.min(y), c.max(x), d.max(y)),
                            });
                        }
                    }
                }
                r.unwrap_or((0, 0, 0, 0))
            };
            let (rw, rh) = (x1 - x0 + 1, y1 - y0 + 1);
            let mut buf = Vec::with_capacity(rw * rh);
            for y in y0..=y1 {
                buf.extend_from_slice(&idx[y * wu + x0..y * wu + x1 + 1]);
            }
            let frame = gif::Frame {
                delay: delays[i],
                dispose: gif::DisposalMethod::Keep,
                left: x0 as u16,
                top: y0 as u16,
                width: rw as u16,
                height: rh as u16,
                buffer: std::borrow::Cow::Owned(buf),
                ..gif::Frame::default()
            };
            enc.write_frame(&frame).map_err(err)?;
        }
    }
    Ok(out)
}

/// The APNG frame delay `num/den` seconds closest to `1/fps` with `u16` terms (continued
/// fractions): 24 fps → 1/24, 29.97 → 100/2997, 23.976 → 125/2997.
pub fn apng_delay(fps: f64) -> (u16, u16) {
    let x = 1.0 / fps;
    let (mut h0, mut h1, mut k0, mut k1) = (0u64, 1u64, 1u64, 0u64);
    let mut v = x;
    let mut best = (1u16, (fps.round().clamp(1.0, 65535.0)) as u16);
    for _ in 0..40 {
        let a = v.floor();
        let (h2, k2) = (a as u64 * h1 + h0, a as u64 * k1 + k0);
        if h2 > u16::MAX as u64 || k2 > u16::MAX as u64 {
            break;
        }
        if h2 > 0 && k2 > 0 {
            best = (h2 as u16, k2 as u16);
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = v - a;
        if frac < 1e-12 {
            break;
        }
        v = 1.0 / frac;
    }
    best
}

/// Encodes an animated PNG (RGBA, 8 bits, loops forever, every frame whole, delay from
/// [`apng_delay`]).
pub fn encode_apng(frames: &[Raster], fps: f64) -> Result<Vec<u8>, ExportError> {
    let (w, h) = check_frames(frames, fps)?;
    let err =
        |e: png::EncodingError| ExportError::Encode { format: "APNG", message: e.to_string() };
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0).map_err(err)?;
        let (num, den) = apng_delay(fps);
        enc.set_frame_delay(num, den).map_err(err)?;
        let mut writer = enc.write_header().map_err(err)?;
        for f in frames {
            writer.write_image_data(&f.to_rgba8()).map_err(err)?;
        }
        writer.finish().map_err(err)?;
    }
    Ok(out)
}

/// [`encode_gif`] to a file, atomically.
pub fn save_gif(path: &Path, frames: &[Raster], fps: f64) -> Result<(), ExportError> {
    let bytes = encode_gif(frames, fps)?;
    write_bytes_atomic(path, &bytes).map_err(|e| ExportError::io(path, e))
}

/// [`encode_apng`] to a file, atomically.
pub fn save_apng(path: &Path, frames: &[Raster], fps: f64) -> Result<(), ExportError> {
    let bytes = encode_apng(frames, fps)?;
    write_bytes_atomic(path, &bytes).map_err(|e| ExportError::io(path, e))
}
