//! Image reconstruction filters: bilinear and bicubic sampling with an edge rule.
//!
//! Internally the samplers take *centre coordinates*: pixel `(i, j)` (row, column) has its
//! centre at `(j, i)`, so that the API coordinate `x` is the centre coordinate `x + ½`.

use geom::Raster;

use crate::scan::{Isa, isa_dispatch};

/// What is seen outside the image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Border {
    /// The edge pixels repeat (clamp to edge).
    #[default]
    Clamp,
    /// A constant colour (RGBA, straight alpha) beyond a one-pixel ramp at the edge, as the
    /// reference's padded image: inside `[−1, W] × [−1, H]` (centre coordinates) the colour is
    /// interpolated between the edge pixels and the constant.
    Constant([f32; 4]),
}

/// The reconstruction filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampling {
    /// Bilinear interpolation of the four nearest pixel centres.
    #[default]
    Bilinear,
    /// Bicubic convolution (Keys 1981, `a = −½`, i.e. Catmull-Rom): reproduces quadratics,
    /// interpolates pixel values; may overshoot at edges (results are not clamped).
    Bicubic,
}

/// A borrowed view of an image for sampling.
#[derive(Clone, Copy)]
pub(crate) struct Texture<'a> {
    pub(crate) w: usize,
    pub(crate) h: usize,
    pub(crate) px: &'a [[f32; 4]],
    pub(crate) border: Border,
}

impl<'a> Texture<'a> {
    pub(crate) fn new(img: &'a Raster, border: Border) -> Texture<'a> {
        Texture { w: img.width() as usize, h: img.height() as usize, px: img.pixels(), border }
    }

    #[inline]
    pub(crate) fn sample(&self, sampling: Sampling, x: f32, y: f32) -> [f32; 4] {
        match sampling {
            Sampling::Bilinear => self.bilinear(x, y),
            Sampling::Bicubic => self.bicubic(x, y),
        }
    }

    /// Texel `(col, row)` of the image padded by one pixel of the border colour (for
    /// [`Border::Constant`]); `col, row` in `0..w+2`, `0..h+2`.
    #[inline]
    fn padded(&self, col: usize, row: usize, bg: &[f32; 4]) -> [f32; 4] {
        if col == 0 || row == 0 || col > self.w || row > self.h {
            *bg
        } else {
            self.px[(row - 1) * self.w + (col - 1)]
        }
    }

    /// Bilinear sample at centre coordinates `(x, y)`, exactly as the reference: clamp the
    /// coordinate into the (padded) image, then interpolate the cell.
    #[inline]
    pub(crate) fn bilinear(&self, x: f32, y: f32) -> [f32; 4] {
        match self.border {
            Border::Clamp => {
                let (x0, x1, fx) = cell(x, self.w);
                let (y0, y1, fy) = cell(y, self.h);
                let r0 = &self.px[y0 * self.w..];
                let r1 = &self.px[y1 * self.w..];
                lerp2(r0[x0], r0[x1], r1[x0], r1[x1], fx, fy)
            }
            Border::Constant(bg) => {
                let (wf, hf) = (self.w as f32, self.h as f32);
                if !(x >= -1.0 && x <= wf && y >= -1.0 && y <= hf) {
                    return bg;
                }
                let (x0, x1, fx) = cell(x + 1.0, self.w + 2);
                let (y0, y1, fy) = cell(y + 1.0, self.h + 2);
                lerp2(
                    self.padded(x0, y0, &bg),
                    self.padded(x1, y0, &bg),
                    self.padded(x0, y1, &bg),
                    self.padded(x1, y1, &bg),
                    fx,
                    fy,
                )
            }
        }
    }

    #[inline]
    fn texel_clamped(&self, col: isize, row: isize) -> [f32; 4] {
        match self.border {
            Border::Clamp => {
                let c = col.clamp(0, self.w as isize - 1) as usize;
                let r = row.clamp(0, self.h as isize - 1) as usize;
                self.px[r * self.w + c]
            }
            Border::Constant(bg) => {
                if col < 0 || row < 0 || col >= self.w as isize || row >= self.h as isize {
                    bg
                } else {
                    self.px[row as usize * self.w + col as usize]
                }
            }
        }
    }

    /// Bicubic (Catmull-Rom) sample at centre coordinates `(x, y)`.
    #[inline]
    pub(crate) fn bicubic(&self, x: f32, y: f32) -> [f32; 4] {
        if !(x.is_finite() && y.is_finite()) {
            return self.bilinear(0.0, 0.0);
        }
        // Keep far-away coordinates in a range where the integer conversion is exact.
        let lim_x = self.w as f32 + 4.0;
        let lim_y = self.h as f32 + 4.0;
        let x = x.clamp(-4.0, lim_x);
        let y = y.clamp(-4.0, lim_y);
        let xf = x.floor();
        let yf = y.floor();
        let wx = keys_weights(x - xf);
        let wy = keys_weights(y - yf);
        let (xi, yi) = (xf as isize, yf as isize);
        let mut out = [0.0f32; 4];
        for (dy, wyk) in wy.iter().enumerate() {
            let mut row = [0.0f32; 4];
            for (dx, wxk) in wx.iter().enumerate() {
                let t = self.texel_clamped(xi + dx as isize - 1, yi + dy as isize - 1);
                for c in 0..4 {
                    row[c] += wxk * t[c];
                }
            }
            for c in 0..4 {
                out[c] += wyk * row[c];
            }
        }
        out
    }
}

/// Pixels whose bilinear cells are computed at once by [`bilinear_clamp_row`].
const CELLS: usize = 64;

/// [`Texture::sample_row`] for bilinear sampling with [`Border::Clamp`] on an image of at
/// most `i32::MAX` pixels: the cells of [`CELLS`] pixels at a time in a vector loop (the
/// arithmetic of `cell`), then [`lerp2`] of their four texels. The same bits as
/// [`Texture::bilinear`] pixel by pixel.
#[inline(always)]
fn bilinear_clamp_row_body(tex: &Texture<'_>, xs: &[f32], ys: &[f32], out: &mut [[f32; 4]]) {
    let (w, h) = (tex.w, tex.h);
    let (hi_x, hi_y) = ((w - 1) as f32, (h - 1) as f32);
    let (x0max, y0max) = (w.saturating_sub(2) as i32, h.saturating_sub(2) as i32);
    let (xlast, ylast, wi) = (w as i32 - 1, h as i32 - 1, w as i32);
    let (mut base, mut dx, mut dyw) = ([0u32; CELLS], [0u32; CELLS], [0u32; CELLS]);
    let (mut fx, mut fy) = ([0f32; CELLS], [0f32; CELLS]);
    let px = &tex.px[..w * h];
    for ((xs, ys), out) in xs.chunks(CELLS).zip(ys.chunks(CELLS)).zip(out.chunks_mut(CELLS)) {
        let n = xs.len().min(ys.len()).min(out.len());
        for k in 0..n {
            let (x, y) = (xs[k], ys[k]);
            // NaN goes to 0 (the comparison is false).
            let xc = if x > 0.0 { if x < hi_x { x } else { hi_x } } else { 0.0 };
            let yc = if y > 0.0 { if y < hi_y { y } else { hi_y } } else { 0.0 };
            // SAFETY: 0 ≤ xc ≤ w − 1 and 0 ≤ yc ≤ h − 1, both below 2³¹ (w · h ≤ i32::MAX).
            let (x0, y0) = unsafe { (xc.to_int_unchecked::<i32>(), yc.to_int_unchecked::<i32>()) };
            let (x0, y0) = (x0.min(x0max), y0.min(y0max));
            let (x1, y1) = ((x0 + 1).min(xlast), (y0 + 1).min(ylast));
            fx[k] = xc - x0 as f32;
            fy[k] = yc - y0 as f32;
            // y0 · w + x0 < w · h ≤ i32::MAX.
            base[k] = (y0 * wi + x0) as u32;
            dx[k] = (x1 - x0) as u32;
            dyw[k] = ((y1 - y0) * wi) as u32;
        }
        for k in 0..n {
            let (b, dx, dyw) = (base[k] as usize, dx[k] as usize, dyw[k] as usize);
            // SAFETY: x0, x1 ∈ [0, w − 1] and y0, y1 ∈ [0, h − 1] (clamped above), so the four
            // texels y·w + x lie in 0..w · h = px.len().
            let (a, bb, c, d) = unsafe {
                (
                    *px.get_unchecked(b),
                    *px.get_unchecked(b + dx),
                    *px.get_unchecked(b + dyw),
                    *px.get_unchecked(b + dyw + dx),
                )
            };
            out[k] = lerp2(a, bb, c, d, fx[k], fy[k]);
        }
    }
}

isa_dispatch! {
    /// [`bilinear_clamp_row_body`] compiled for `isa`.
    fn bilinear_clamp_row(tex: &Texture<'_>, xs: &[f32], ys: &[f32], out: &mut [[f32; 4]]) -> () =
        bilinear_clamp_row_body
}

impl Texture<'_> {
    /// Samples `(xs[i], ys[i])` into `out[i]` for every `i < out.len()` (`xs` and `ys` at least
    /// as long): the bits of [`Texture::sample`] pixel by pixel, with bilinear sampling of a
    /// clamped border in vector loops compiled for `isa`.
    pub(crate) fn sample_row(
        &self,
        isa: Isa,
        sampling: Sampling,
        xs: &[f32],
        ys: &[f32],
        out: &mut [[f32; 4]],
    ) {
        let n = out.len();
        let (xs, ys) = (&xs[..n], &ys[..n]);
        let small = self.w >= 1
            && self.h >= 1
            && self
                .w
                .checked_mul(self.h)
                .is_some_and(|p| p <= i32::MAX as usize && p <= self.px.len());
        if sampling == Sampling::Bilinear && matches!(self.border, Border::Clamp) && small {
            bilinear_clamp_row(isa, self, xs, ys, out);
            return;
        }
        for ((o, &x), &y) in out.iter_mut().zip(xs).zip(ys) {
            *o = self.sample(sampling, x, y);
        }
    }
}

/// Keys' cubic convolution weights (a = −½) for the four taps at offsets −1, 0, 1, 2 of a
/// fractional position `f ∈ [0, 1)`.
#[inline]
pub(crate) fn keys_weights(f: f32) -> [f32; 4] {
    let f2 = f * f;
    let f3 = f2 * f;
    [
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    ]
}

/// The reference's cell rule: clamp `x` to `[0, n − 1]`, `x0 = min(⌊x⌋, n − 2)`.
#[inline]
fn cell(x: f32, n: usize) -> (usize, usize, f32) {
    let hi = (n - 1) as f32;
    // NaN goes to 0 (the comparison is false).
    let xc = if x > 0.0 { if x < hi { x } else { hi } } else { 0.0 };
    let mut x0 = xc as usize; // xc ≥ 0: truncation is floor
    if n > 1 && x0 > n - 2 {
        x0 = n - 2;
    }
    let x1 = (x0 + 1).min(n - 1);
    (x0, x1, xc - x0 as f32)
}

#[inline]
fn lerp2(a: [f32; 4], b: [f32; 4], c: [f32; 4], d: [f32; 4], fx: f32, fy: f32) -> [f32; 4] {
    let mut out = [0.0; 4];
    for k in 0..4 {
        let top = a[k] * (1.0 - fx) + b[k] * fx;
        let bot = c[k] * (1.0 - fx) + d[k] * fx;
        out[k] = top * (1.0 - fy) + bot * fy;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn ramp(w: u32, h: u32) -> Raster {
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                [0.01 * x, 0.02 * y, 0.01 * x + 0.005 * y, 1.0]
            })
            .collect();
        Raster::from_pixels(w, h, px).unwrap()
    }

    #[test]
    fn bilinear_is_exact_on_ramps() {
        let img = ramp(9, 7);
        let t = Texture::new(&img, Border::Clamp);
        for &(x, y) in &[(0.0f32, 0.0f32), (3.25, 4.5), (7.9, 5.99), (8.0, 6.0)] {
            let s = t.bilinear(x, y);
            assert_close!(s[0], 0.01 * x, 1e-6);
            assert_close!(s[1], 0.02 * y, 1e-6);
        }
        // Clamp to edge.
        assert_close!(t.bilinear(-3.0, 2.0)[0], 0.0, 1e-7);
        assert_close!(t.bilinear(20.0, 2.0)[0], 0.08, 1e-6);
    }

    #[test]
    fn bicubic_reproduces_ramps_and_interpolates_pixels() {
        let img = ramp(9, 7);
        let t = Texture::new(&img, Border::Clamp);
        for &(x, y) in &[(2.0f32, 2.0f32), (3.25, 3.5), (4.75, 2.1)] {
            let s = t.bicubic(x, y);
            assert_close!(s[0], 0.01 * x, 1e-6);
            assert_close!(s[1], 0.02 * y, 1e-6);
        }
        assert_eq!(t.bicubic(3.0, 4.0), img.get(3, 4).unwrap());
        let w = keys_weights(0.3);
        assert_close!(w.iter().sum::<f32>(), 1.0, 1e-6);
    }

    #[test]
    fn row_sampler_gives_the_bits_of_the_pixel_sampler() {
        // Inside, on the last centres, outside, NaN and infinities, for thin images too; on
        // rows longer than a chunk of cells, for every instruction set of the CPU.
        let mut st = 11u64;
        let mut r = move || {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (st >> 11) as f32 / (1u64 << 53) as f32
        };
        for (w, h) in [(1u32, 1u32), (1, 5), (6, 1), (9, 7), (33, 20)] {
            let px = (0..w * h).map(|_| [r(), r() - 0.5, r(), 1.0]).collect();
            let img = Raster::from_pixels(w, h, px).unwrap();
            let n = 150;
            let xs: Vec<f32> = (0..n)
                .map(|i| match i % 17 {
                    3 => f32::NAN,
                    5 => f32::INFINITY,
                    6 => f32::NEG_INFINITY,
                    7 => (w - 1) as f32,
                    8 => 1e9,
                    _ => (w as f32 + 4.0) * r() - 2.0,
                })
                .collect();
            let ys: Vec<f32> = (0..n)
                .map(|i| match i % 13 {
                    2 => f32::NAN,
                    4 => (h - 1) as f32,
                    9 => -1e9,
                    _ => (h as f32 + 4.0) * r() - 2.0,
                })
                .collect();
            for border in [Border::Clamp, Border::Constant([0.25, 0.5, 0.0, 1.0])] {
                let t = Texture::new(&img, border);
                for sampling in [Sampling::Bilinear, Sampling::Bicubic] {
                    let want: Vec<[f32; 4]> =
                        xs.iter().zip(&ys).map(|(&x, &y)| t.sample(sampling, x, y)).collect();
                    for isa in Isa::available() {
                        let mut got = vec![[0.0f32; 4]; n];
                        t.sample_row(isa, sampling, &xs, &ys, &mut got);
                        let bits = |v: &[[f32; 4]]| {
                            v.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>()
                        };
                        assert_eq!(bits(&got), bits(&want), "{w}×{h} {isa:?} {sampling:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn constant_border_ramps_to_background() {
        let img = Raster::new(4, 4, [1.0, 1.0, 1.0, 1.0]).unwrap();
        let t = Texture::new(&img, Border::Constant([0.0; 4]));
        assert_eq!(t.bilinear(1.5, 1.5), [1.0; 4]);
        assert_close!(t.bilinear(-0.5, 1.0)[0], 0.5, 1e-6);
        assert_eq!(t.bilinear(-1.5, 1.0), [0.0; 4]);
        assert_eq!(t.bilinear(f32::NAN, 1.0), [0.0; 4]);
    }
}
