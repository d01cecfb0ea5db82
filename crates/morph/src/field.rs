//! The Beier–Neely field warp (Parent §4.5.2, Eq. 4.10; Beier & Neely 1992).
//!
//! # The map
//! For a pixel `X` of the frame being built, a line `PQ` in that frame and its partner `P′Q′`
//! in the image being sampled (`Perp(d) = (−d_y, d_x)`, of the same length as `d`):
//!
//! ```text
//! u  = (X − P)·(Q − P) / |Q − P|²                 fraction along the line
//! v  = (X − P)·Perp(Q − P) / |Q − P|              signed distance, in pixels
//! X′ = P′ + u (Q′ − P′) + v Perp(Q′ − P′) / |Q′ − P′|
//! dist = distance from X to the finite segment PQ
//! w  = (|Q − P|^p / (a + dist))^b                 Eq. 4.10, PQ = the line dist is taken to
//! X_source = X + Σ wᵢ (X′ᵢ − X) / Σ wᵢ            (X when Σ wᵢ = 0)
//! ```
//!
//! Each line's `X′` is an affine function of `X`, so the kernel precomputes, per line, the
//! displacement `X′ − X = E X + c` and the along-line coordinate `u` as affine forms; one
//! pixel × line evaluation is then about twenty floating-point operations plus one square
//! root and one division, vectorised over a row (f32, structure of arrays) and parallel over
//! rows. Rows are independent, so the output is the same for any thread count.
//!
//! # Errata of the textbook's Fig. 4.51 / Fig. 4.48 / Eq. 4.10
//! The chapter's code has these semantic errors; each has a regression test in this module
//! (`chapter_error_N_*`):
//! 1. The local coordinates are taken from `q1` (the image-2 line) instead of `p1` (the line
//!    of the frame being generated): here `X − P` uses the line of the frame being built.
//! 2. `t = (v.x*wp.y − v.y*wp.x)/plength` crosses `v` with the *already perpendicular* `wp`,
//!    which is the along-line component again; here `v = (X − P)·Perp(d)/|d|`.
//! 3. One divisor serves both coordinates; here `u` divides by `|d|²` and `v` by `|d|`.
//! 4. The mapped point is built with image 1's perpendicular and an undefined `v1`; here it
//!    uses the direction and perpendicular of the sampled image's line `P′Q′`.
//! 5. `(int)` truncation of each displacement before accumulation (and nearest-neighbour
//!    look-up with a half-pixel bias): here everything stays in floating point and is sampled
//!    with a reconstruction filter.
//! 6. The distance handles only `s < 0` with the wrong endpoint and measures in the source;
//!    here it is the distance from `X` to the finite segment `PQ` of the frame being built.
//! 7. The weight's length is the sampled line's `qlength`; here it is `|Q − P|`, the line the
//!    distance is measured to (as in the paper).
//! 8. No guard for `Σ w = 0` or zero-length lines: zero-length lines are skipped (and
//!    reported) and `Σ w = 0` leaves the pixel in place.
//! 9. The background branch writes into a source image with an unset index: here the output
//!    is always the frame being built, with a defined [`Border`] rule outside the source.
//! 10. Only one image is warped, with no line interpolation or dissolve: the morph
//!     ([`crate::FeatureMorph`]) interpolates the lines, warps both images and dissolves.
//! 11. Fig. 4.48 takes `|…|` of the cross product (a mirror fold: both sides of a line map to
//!     the same side) and writes `S = (T_y − T_x)` for the vector `(T_y, −T_x)`: here `v` is
//!     signed and `Perp` is a vector. [`FieldOptions::perp_scale`] reproduces the figure's
//!     similarity scaling of the perpendicular offset (`v / |d|` instead of pixels).

use std::fmt;

use geom::{DVec2, Raster};
use rayon::prelude::*;

use crate::line::{FeatureLine, LineError, LineIssue, LineWeights};
use crate::sample::{Border, Sampling, Texture};
use crate::scan::Isa;

/// Anti-aliasing of the warp.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Antialias {
    /// One sample at each pixel centre.
    #[default]
    None,
    /// `S × S` samples per pixel at offsets `(k + ½)/S − ½`, box-averaged (as the reference's
    /// `--supersample S`). `S` must be in `1..=16`.
    Supersample(u32),
    /// The pixel-corner quadrilateral filter the chapter suggests: the four corners of each
    /// output pixel are mapped into the source, and the source is averaged over the mapped
    /// quadrilateral with `n × n` samples, `n = ⌈longest side⌉` (at most 16) — an area filter
    /// under minification and a plain sample under magnification.
    Footprint,
}

/// Options of a Beier–Neely warp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldOptions {
    /// Global weight constants (a pair's own weights override them).
    pub weights: LineWeights,
    /// Lines farther than this (pixels) from a pixel get weight 0; `None` for no cut-off.
    /// With a cut-off, rows far from a line skip it entirely (exact culling).
    pub cutoff: Option<f64>,
    /// Reconstruction filter.
    pub sampling: Sampling,
    /// Anti-aliasing.
    pub antialias: Antialias,
    /// What is seen outside the source image.
    pub border: Border,
    /// Scale the perpendicular offset with the line length (textbook Fig. 4.48) instead of
    /// keeping it in pixels (Beier–Neely). Not the paper's warp.
    pub perp_scale: bool,
}

impl FieldOptions {
    /// Weights [`LineWeights::DEFAULT`], no cut-off, bilinear, no anti-aliasing, clamp.
    pub const DEFAULT: FieldOptions = FieldOptions {
        weights: LineWeights::DEFAULT,
        cutoff: None,
        sampling: Sampling::Bilinear,
        antialias: Antialias::None,
        border: Border::Clamp,
        perp_scale: false,
    };

    /// With other global weights.
    pub fn with_weights(mut self, weights: LineWeights) -> Self {
        self.weights = weights;
        self
    }

    /// With a cut-off distance in pixels.
    pub fn with_cutoff(mut self, cutoff: Option<f64>) -> Self {
        self.cutoff = cutoff;
        self
    }

    /// With another reconstruction filter.
    pub fn with_sampling(mut self, sampling: Sampling) -> Self {
        self.sampling = sampling;
        self
    }

    /// With another anti-aliasing mode.
    pub fn with_antialias(mut self, antialias: Antialias) -> Self {
        self.antialias = antialias;
        self
    }

    /// With another border rule.
    pub fn with_border(mut self, border: Border) -> Self {
        self.border = border;
        self
    }

    /// Checks the options.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.weights.validate().map_err(FieldError::Line)?;
        if let Some(c) = self.cutoff
            && (c.is_nan() || c <= 0.0)
        {
            return Err(FieldError::BadCutoff { value: c });
        }
        if let Antialias::Supersample(s) = self.antialias
            && !(1..=16).contains(&s)
        {
            return Err(FieldError::BadSupersample { value: s });
        }
        Ok(())
    }
}

impl Default for FieldOptions {
    fn default() -> Self {
        FieldOptions::DEFAULT
    }
}

/// Why a field warp could not be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldError {
    /// A line or weight problem.
    Line(LineError),
    /// The cut-off distance is not positive.
    BadCutoff {
        /// The value given.
        value: f64,
    },
    /// The supersampling factor is outside `1..=16`.
    BadSupersample {
        /// The value given.
        value: u32,
    },
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FieldError::Line(e) => e.fmt(f),
            FieldError::BadCutoff { value } => write!(f, "cut-off distance {value} must be > 0"),
            FieldError::BadSupersample { value } => {
                write!(f, "supersampling factor {value} must be in 1..=16")
            }
        }
    }
}

impl std::error::Error for FieldError {}

/// How a line's weight depends on `t = a + dist`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Falloff {
    /// `b = 0`: `w = 1`.
    Zero,
    /// `b = 1`: `w = L^p / t`.
    One,
    /// `b = 2`: `w = L^{2p} / t²`.
    Two,
    /// Any other `b`: `w = L^{pb} t^{−b}`.
    General(f32),
}

/// One line in the kernel's form (centre coordinates, f32).
#[derive(Clone, Copy, Debug)]
struct KLine {
    px: f32,
    py: f32,
    dx: f32,
    dy: f32,
    ux: f32,
    uy: f32,
    u0: f32,
    e00: f32,
    e01: f32,
    e10: f32,
    e11: f32,
    cx: f32,
    cy: f32,
    a: f32,
    lpb: f32,
    cut2: f32,
    falloff: Falloff,
    // bounding box of the segment, for culling with a cut-off
    bx0: f32,
    bx1: f32,
    by0: f32,
    by1: f32,
}

/// One line in f64 (centre coordinates), for the exact map.
#[derive(Clone, Copy, Debug)]
struct DLine {
    p: DVec2,
    q: DVec2,
    pp: DVec2,
    qq: DVec2,
    w: LineWeights,
}

/// A prepared Beier–Neely warp: the lines of the frame being built (`here`) and their
/// partners in the image to sample (`there`).
///
/// Build it once per frame with [`FieldWarp::new`], then [`FieldWarp::warp`] an image or ask
/// for [`FieldWarp::source_position`].
#[derive(Clone, Debug)]
pub struct FieldWarp {
    klines: Vec<KLine>,
    dlines: Vec<DLine>,
    options: FieldOptions,
    identity: bool,
    issues: Vec<LineIssue>,
    cutoff: Option<f64>,
}

impl FieldWarp {
    /// Prepares the warp that samples the image whose features are at `there` so that they
    /// land on `here`. `per_line` may be empty or hold one optional weight override per line.
    ///
    /// Zero-length lines (in either set) are skipped and reported in
    /// [`FieldWarp::issues`].
    pub fn new(
        here: &[FeatureLine],
        there: &[FeatureLine],
        per_line: &[Option<LineWeights>],
        options: &FieldOptions,
    ) -> Result<FieldWarp, FieldError> {
        options.validate()?;
        if here.len() != there.len() {
            return Err(FieldError::Line(LineError::CountMismatch {
                here: here.len(),
                there: there.len(),
            }));
        }
        if !per_line.is_empty() && per_line.len() != here.len() {
            return Err(FieldError::Line(LineError::CountMismatch {
                here: here.len(),
                there: per_line.len(),
            }));
        }
        let half = DVec2::splat(0.5);
        let mut klines = Vec::with_capacity(here.len());
        let mut dlines = Vec::with_capacity(here.len());
        let mut issues = Vec::new();
        let mut identity = true;
        for (i, (h, t)) in here.iter().zip(there).enumerate() {
            if !(h.p.is_finite() && h.q.is_finite() && t.p.is_finite() && t.q.is_finite()) {
                return Err(FieldError::Line(LineError::NonFinite { index: i }));
            }
            let w = per_line.get(i).copied().flatten().unwrap_or(options.weights);
            w.validate().map_err(FieldError::Line)?;
            let (p, q, pp, qq) = (h.p - half, h.q - half, t.p - half, t.q - half);
            let d = q - p;
            let dd = qq - pp;
            let (len2, len2p) = (d.length_squared(), dd.length_squared());
            if len2 <= 1e-24 || len2p <= 1e-24 {
                let side = if len2 <= 1e-24 { "intermediate" } else { "sampled" };
                issues.push(LineIssue::ZeroLength { index: i, side });
                continue;
            }
            if h != t {
                identity = false;
            }
            let dl = DLine { p, q, pp, qq, w };
            dlines.push(dl);
            klines.push(kline(&dl, options.perp_scale, options.cutoff));
        }
        Ok(FieldWarp {
            klines,
            dlines,
            options: *options,
            identity,
            issues,
            cutoff: options.cutoff,
        })
    }

    /// Problems found while preparing (skipped zero-length lines).
    pub fn issues(&self) -> &[LineIssue] {
        &self.issues
    }

    /// The options the warp was made with.
    pub fn options(&self) -> &FieldOptions {
        &self.options
    }

    /// Whether the map is the identity because every line is its own partner (or no line is
    /// usable); [`FieldWarp::warp`] then copies the image.
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// Where pixel position `x` (image coordinates) of the frame being built samples the
    /// source, computed in f64 from the formulas of the module doc (the kernel computes the
    /// same in f32).
    pub fn source_position(&self, x: DVec2) -> DVec2 {
        let half = DVec2::splat(0.5);
        source_position_f64(&self.dlines, x - half, self.options.perp_scale, self.cutoff) + half
    }

    /// The f32 sampling map at the pixel centres: one `[x, y]` per pixel, row-major, in image
    /// coordinates (as [`FieldWarp::source_position`]).
    pub fn map(&self, width: u32, height: u32) -> Vec<[f32; 2]> {
        let w = width as usize;
        let mut out = vec![[0.0f32; 2]; w * height as usize];
        out.par_chunks_mut(w.max(1)).enumerate().for_each_init(
            || RowScratch::new(w),
            |s, (row, o)| {
                s.xs.clear();
                s.xs.extend((0..w).map(|j| j as f32));
                self.map_row_into(row as f32, s);
                for (j, px) in o.iter_mut().enumerate() {
                    *px = [s.mx[j] + 0.5, s.my[j] + 0.5];
                }
            },
        );
        out
    }

    /// Warps `img` (whose features are at the `there` lines) onto the `here` lines. The
    /// output has the size of `img`.
    pub fn warp(&self, img: &Raster) -> Raster {
        if self.identity {
            return img.clone();
        }
        let tex = Texture::new(img, self.options.border);
        let w = tex.w;
        // A zeroed buffer (fresh pages, no copy on one thread), every pixel written below.
        let mut out = vec![[0.0f32; 4]; img.pixels().len()];
        out.par_chunks_mut(w)
            .enumerate()
            .for_each_init(|| RowScratch::new(w), |s, (row, o)| self.warp_row(&tex, row, o, s));
        Raster::from_pixels(img.width(), img.height(), out).expect("the size of the input")
    }

    /// Warps one output row `row` of the frame into `out` (one pixel per column).
    pub(crate) fn warp_row(
        &self,
        tex: &Texture<'_>,
        row: usize,
        out: &mut [[f32; 4]],
        s: &mut RowScratch,
    ) {
        let w = out.len();
        let sampling = self.options.sampling;
        if self.identity {
            out.copy_from_slice(&tex.px[row * w..(row + 1) * w]);
            return;
        }
        match self.options.antialias {
            Antialias::None | Antialias::Supersample(1) => {
                s.xs.clear();
                s.xs.extend((0..w).map(|j| j as f32));
                self.map_row_into(row as f32, s);
                tex.sample_row(s.isa, sampling, &s.mx, &s.my, out);
            }
            Antialias::Supersample(n) => {
                let n = n as usize;
                let inv = 1.0 / (n * n) as f32;
                s.acc.clear();
                s.acc.resize(w, [0.0; 4]);
                for sy in 0..n {
                    let oy = ((sy as f64 + 0.5) / n as f64 - 0.5) as f32;
                    for sx in 0..n {
                        let ox = ((sx as f64 + 0.5) / n as f64 - 0.5) as f32;
                        s.xs.clear();
                        s.xs.extend((0..w).map(|j| j as f32 + ox));
                        self.map_row_into(row as f32 + oy, s);
                        for j in 0..w {
                            let c = tex.sample(sampling, s.mx[j], s.my[j]);
                            for k in 0..4 {
                                s.acc[j][k] += c[k];
                            }
                        }
                    }
                }
                for (o, a) in out.iter_mut().zip(&s.acc) {
                    *o = a.map(|v| v * inv);
                }
            }
            Antialias::Footprint => {
                s.xs.clear();
                s.xs.extend((0..=w).map(|j| j as f32 - 0.5));
                self.map_row_into(row as f32 - 0.5, s);
                s.top.clear();
                s.top.extend(s.mx.iter().zip(&s.my).map(|(&x, &y)| [x, y]));
                self.map_row_into(row as f32 + 0.5, s);
                for (j, o) in out.iter_mut().enumerate() {
                    let c00 = s.top[j];
                    let c10 = s.top[j + 1];
                    let c01 = [s.mx[j], s.my[j]];
                    let c11 = [s.mx[j + 1], s.my[j + 1]];
                    *o = footprint_sample(tex, sampling, c00, c10, c01, c11);
                }
            }
        }
    }

    /// Maps the centre-coordinate positions `s.xs` on row `y` into `s.mx`, `s.my`.
    pub(crate) fn map_row_into(&self, y: f32, s: &mut RowScratch) {
        let n = s.xs.len();
        s.mx.resize(n, 0.0);
        s.my.resize(n, 0.0);
        let mut start = 0;
        while start < n {
            let end = (start + CHUNK).min(n);
            let xs = &s.xs[start..end];
            let (mx, my) = (&mut s.mx[start..end], &mut s.my[start..end]);
            map_chunk(&self.klines, self.cutoff.map(|c| c as f32), y, xs, mx, my, &mut s.tmp);
            start = end;
        }
    }
}

/// Pixels per kernel chunk (the accumulators stay in L1).
const CHUNK: usize = 512;

/// Per-thread buffers of the row kernel.
#[derive(Debug, Default)]
pub(crate) struct RowScratch {
    /// The instruction set of the row sampler.
    isa: Isa,
    pub(crate) xs: Vec<f32>,
    pub(crate) mx: Vec<f32>,
    pub(crate) my: Vec<f32>,
    top: Vec<[f32; 2]>,
    acc: Vec<[f32; 4]>,
    tmp: ChunkScratch,
}

impl RowScratch {
    pub(crate) fn new(w: usize) -> RowScratch {
        RowScratch {
            isa: Isa::detect(),
            xs: Vec::with_capacity(w + 1),
            mx: Vec::with_capacity(w + 1),
            my: Vec::with_capacity(w + 1),
            ..RowScratch::default()
        }
    }
}

#[derive(Debug)]
struct ChunkScratch {
    sw: Vec<f32>,
    sx: Vec<f32>,
    sy: Vec<f32>,
    t: Vec<f32>,
}

impl Default for ChunkScratch {
    fn default() -> Self {
        ChunkScratch {
            sw: vec![0.0; CHUNK],
            sx: vec![0.0; CHUNK],
            sy: vec![0.0; CHUNK],
            t: vec![0.0; CHUNK],
        }
    }
}

fn kline(l: &DLine, perp_scale: bool, cutoff: Option<f64>) -> KLine {
    let d = l.q - l.p;
    let dd = l.qq - l.pp;
    let len2 = d.length_squared();
    let len = len2.sqrt();
    let lenp = dd.length();
    let n = DVec2::new(-d.y, d.x);
    let nn = DVec2::new(-dd.y, dd.x);
    let sp = if perp_scale { 1.0 / len2 } else { 1.0 / (len * lenp) };
    // M = d′ dᵀ / |d|² + n′ nᵀ · sp ;  X′ = M X + (P′ − M P)
    let m00 = dd.x * d.x / len2 + nn.x * n.x * sp;
    let m01 = dd.x * d.y / len2 + nn.x * n.y * sp;
    let m10 = dd.y * d.x / len2 + nn.y * n.x * sp;
    let m11 = dd.y * d.y / len2 + nn.y * n.y * sp;
    let cx = l.pp.x - (m00 * l.p.x + m01 * l.p.y);
    let cy = l.pp.y - (m10 * l.p.x + m11 * l.p.y);
    let b = l.w.b;
    let falloff = if b == 0.0 {
        Falloff::Zero
    } else if b == 1.0 {
        Falloff::One
    } else if b == 2.0 {
        Falloff::Two
    } else {
        Falloff::General(b as f32)
    };
    let cut2 = cutoff.map_or(f32::INFINITY, |c| (c * c) as f32);
    KLine {
        px: l.p.x as f32,
        py: l.p.y as f32,
        dx: d.x as f32,
        dy: d.y as f32,
        ux: (d.x / len2) as f32,
        uy: (d.y / len2) as f32,
        u0: (-(l.p.dot(d)) / len2) as f32,
        e00: (m00 - 1.0) as f32,
        e01: m01 as f32,
        e10: m10 as f32,
        e11: (m11 - 1.0) as f32,
        cx: cx as f32,
        cy: cy as f32,
        a: l.w.a as f32,
        lpb: len.powf(l.w.p * b) as f32,
        cut2,
        falloff,
        bx0: l.p.x.min(l.q.x) as f32,
        bx1: l.p.x.max(l.q.x) as f32,
        by0: l.p.y.min(l.q.y) as f32,
        by1: l.p.y.max(l.q.y) as f32,
    }
}

/// The exact (f64) map in centre coordinates.
fn source_position_f64(lines: &[DLine], x: DVec2, perp_scale: bool, cutoff: Option<f64>) -> DVec2 {
    let mut disp = DVec2::ZERO;
    let mut wsum = 0.0;
    for l in lines {
        let d = l.q - l.p;
        let dd = l.qq - l.pp;
        let len2 = d.length_squared();
        let len = len2.sqrt();
        let lenp = dd.length();
        let n = DVec2::new(-d.y, d.x);
        let nn = DVec2::new(-dd.y, dd.x);
        let r = x - l.p;
        let u = r.dot(d) / len2;
        let v = r.dot(n) / len;
        let xs =
            if perp_scale { l.pp + u * dd + (v / len) * nn } else { l.pp + u * dd + v * nn / lenp };
        let dist = if u < 0.0 {
            r.length()
        } else if u > 1.0 {
            (x - l.q).length()
        } else {
            v.abs()
        };
        if cutoff.is_some_and(|c| dist > c) {
            continue;
        }
        let w = (len.powf(l.w.p) / (l.w.a + dist).max(1e-12)).powf(l.w.b);
        disp += (xs - x) * w;
        wsum += w;
    }
    if wsum > 0.0 { x + disp / wsum } else { x }
}

/// Averages the source over the quadrilateral with corners `c00, c10` (top) and `c01, c11`
/// (bottom), in centre coordinates.
fn footprint_sample(
    tex: &Texture<'_>,
    sampling: Sampling,
    c00: [f32; 2],
    c10: [f32; 2],
    c01: [f32; 2],
    c11: [f32; 2],
) -> [f32; 4] {
    let len = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let longest = len(c00, c10).max(len(c01, c11)).max(len(c00, c01)).max(len(c10, c11));
    let n = if longest.is_finite() { (longest.ceil() as usize).clamp(1, 16) } else { 1 };
    let inv = 1.0 / n as f32;
    let mut acc = [0.0f32; 4];
    for b in 0..n {
        let fy = (b as f32 + 0.5) * inv;
        for a in 0..n {
            let fx = (a as f32 + 0.5) * inv;
            let mut p = [0.0f32; 2];
            for k in 0..2 {
                let top = c00[k] + (c10[k] - c00[k]) * fx;
                let bot = c01[k] + (c11[k] - c01[k]) * fx;
                p[k] = top + (bot - top) * fy;
            }
            let c = tex.sample(sampling, p[0], p[1]);
            for k in 0..4 {
                acc[k] += c[k];
            }
        }
    }
    let inv2 = inv * inv;
    acc.map(|v| v * inv2)
}

/// Maps one chunk of positions `xs` on row `y`; dispatches to the widest vector unit.
fn map_chunk(
    lines: &[KLine],
    cutoff: Option<f32>,
    y: f32,
    xs: &[f32],
    mx: &mut [f32],
    my: &mut [f32],
    s: &mut ChunkScratch,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { map_chunk_avx512(lines, cutoff, y, xs, mx, my, s) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            unsafe { map_chunk_avx2(lines, cutoff, y, xs, mx, my, s) };
            return;
        }
    }
    map_chunk_generic::<false, false>(lines, cutoff, y, xs, mx, my, s);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
fn map_chunk_avx512(
    lines: &[KLine],
    cutoff: Option<f32>,
    y: f32,
    xs: &[f32],
    mx: &mut [f32],
    my: &mut [f32],
    s: &mut ChunkScratch,
) {
    map_chunk_generic::<true, true>(lines, cutoff, y, xs, mx, my, s);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn map_chunk_avx2(
    lines: &[KLine],
    cutoff: Option<f32>,
    y: f32,
    xs: &[f32],
    mx: &mut [f32],
    my: &mut [f32],
    s: &mut ChunkScratch,
) {
    map_chunk_generic::<true, false>(lines, cutoff, y, xs, mx, my, s);
}

/// Per-line constants of the `b = 2` kernel.
#[cfg(target_arch = "x86_64")]
struct B2Consts {
    ux: f32,
    urow: f32,
    px: f32,
    dx: f32,
    dy: f32,
    yr: f32,
    a: f32,
    lpb: f32,
    cut2: f32,
    e00: f32,
    rowx: f32,
    e10: f32,
    rowy: f32,
}

/// The `b = 2` line loop with AVX-512 intrinsics, 16 pixels at a time; returns how many
/// pixels it did (the rest is left to the portable loop). The square root and the division
/// use the 14-bit hardware estimates refined by one Newton step (relative error ≈ 1e−7, as
/// the f32 rounding of the portable loop), which frees the divider — the bottleneck of the
/// IEEE path.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
#[allow(
    clippy::incompatible_msrv,
    reason = "AVX-512 intrinsics need Rust 1.89; the toolchain is 1.95 (workspace rust-version to be raised)"
)]
fn b2_avx512(k: &B2Consts, xs: &[f32], sw: &mut [f32], sx: &mut [f32], sy: &mut [f32]) -> usize {
    use std::arch::x86_64::*;
    let n = xs.len() / 16 * 16;
    let (ux, urow, px, dx, dy) = (
        _mm512_set1_ps(k.ux),
        _mm512_set1_ps(k.urow),
        _mm512_set1_ps(k.px),
        _mm512_set1_ps(k.dx),
        _mm512_set1_ps(k.dy),
    );
    let (yr, a, lpb, cut2) =
        (_mm512_set1_ps(k.yr), _mm512_set1_ps(k.a), _mm512_set1_ps(k.lpb), _mm512_set1_ps(k.cut2));
    let (e00, rowx, e10, rowy) = (
        _mm512_set1_ps(k.e00),
        _mm512_set1_ps(k.rowx),
        _mm512_set1_ps(k.e10),
        _mm512_set1_ps(k.rowy),
    );
    let (zero, one, half, three_half, two) = (
        _mm512_setzero_ps(),
        _mm512_set1_ps(1.0),
        _mm512_set1_ps(0.5),
        _mm512_set1_ps(1.5),
        _mm512_set1_ps(2.0),
    );
    let (tiny_d2, tiny_t) = (_mm512_set1_ps(1e-30), _mm512_set1_ps(1e-6));
    for i in (0..n).step_by(16) {
        // SAFETY: i + 16 ≤ n ≤ the length of every slice.
        unsafe {
            let x = _mm512_loadu_ps(xs.as_ptr().add(i));
            let u = _mm512_fmadd_ps(x, ux, urow);
            let uc = _mm512_min_ps(_mm512_max_ps(u, zero), one);
            let ox = _mm512_fnmadd_ps(uc, dx, _mm512_sub_ps(x, px));
            let oy = _mm512_fnmadd_ps(uc, dy, yr);
            let d2 = _mm512_fmadd_ps(ox, ox, _mm512_mul_ps(oy, oy));
            let d2c = _mm512_max_ps(d2, tiny_d2);
            // d = d2 · rsqrt(d2), one Newton step: r ← r (3/2 − ½ d2 r²).
            let r = _mm512_rsqrt14_ps(d2c);
            let r = _mm512_mul_ps(
                r,
                _mm512_fnmadd_ps(_mm512_mul_ps(half, d2c), _mm512_mul_ps(r, r), three_half),
            );
            let d = _mm512_mul_ps(d2c, r);
            let t = _mm512_max_ps(_mm512_add_ps(a, d), tiny_t);
            let t2 = _mm512_mul_ps(t, t);
            // 1/t², one Newton step: q ← q (2 − t² q).
            let q = _mm512_rcp14_ps(t2);
            let q = _mm512_mul_ps(q, _mm512_fnmadd_ps(t2, q, two));
            let w = _mm512_mul_ps(lpb, q);
            let keep = _mm512_cmp_ps_mask::<_CMP_LE_OQ>(d2, cut2);
            let w = _mm512_maskz_mov_ps(keep, w);
            let pw = sw.as_mut_ptr().add(i);
            _mm512_storeu_ps(pw, _mm512_add_ps(_mm512_loadu_ps(pw), w));
            let pxs = sx.as_mut_ptr().add(i);
            _mm512_storeu_ps(
                pxs,
                _mm512_fmadd_ps(w, _mm512_fmadd_ps(x, e00, rowx), _mm512_loadu_ps(pxs)),
            );
            let pys = sy.as_mut_ptr().add(i);
            _mm512_storeu_ps(
                pys,
                _mm512_fmadd_ps(w, _mm512_fmadd_ps(x, e10, rowy), _mm512_loadu_ps(pys)),
            );
        }
    }
    n
}

#[inline(always)]
fn fma<const F: bool>(a: f32, b: f32, c: f32) -> f32 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
fn map_chunk_generic<const F: bool, const AVX512: bool>(
    lines: &[KLine],
    cutoff: Option<f32>,
    y: f32,
    xs: &[f32],
    mx: &mut [f32],
    my: &mut [f32],
    s: &mut ChunkScratch,
) {
    let n = xs.len();
    let (sw, sx, sy, tb) = (&mut s.sw[..n], &mut s.sx[..n], &mut s.sy[..n], &mut s.t[..n]);
    sw.fill(0.0);
    sx.fill(0.0);
    sy.fill(0.0);
    let (x_lo, x_hi) = (xs[0], xs[n - 1]);
    for l in lines {
        if let Some(c) = cutoff {
            // Lower bound of the distance from the chunk to the segment (box to box).
            let gx = (l.bx0 - x_hi).max(x_lo - l.bx1).max(0.0);
            let gy = (l.by0 - y).max(y - l.by1).max(0.0);
            if gx * gx + gy * gy > c * c * (1.0 + 1e-6) {
                continue;
            }
        }
        let urow = fma::<F>(y, l.uy, l.u0);
        let yr = y - l.py;
        let rowx = fma::<F>(y, l.e01, l.cx);
        let rowy = fma::<F>(y, l.e11, l.cy);
        let (ux, px, dx, dy, a, lpb, cut2) = (l.ux, l.px, l.dx, l.dy, l.a, l.lpb, l.cut2);
        let (e00, e10) = (l.e00, l.e10);
        // t = a + dist for every pixel, then the fall-off.
        macro_rules! dist_loop {
            ($xs:expr, $sw:expr, $sx:expr, $sy:expr, $wexpr:expr) => {
                for (((&x, w), ax), ay) in
                    $xs.iter().zip($sw.iter_mut()).zip($sx.iter_mut()).zip($sy.iter_mut())
                {
                    let u = fma::<F>(x, ux, urow);
                    let uc = if u > 0.0 { if u < 1.0 { u } else { 1.0 } } else { 0.0 };
                    let ox = fma::<F>(-uc, dx, x - px);
                    let oy = fma::<F>(-uc, dy, yr);
                    let d2 = fma::<F>(ox, ox, oy * oy);
                    let t = a + d2.sqrt();
                    let t = if t > 1e-6 { t } else { 1e-6 };
                    let wv: f32 = $wexpr(t);
                    let wv = if d2 > cut2 { 0.0 } else { wv };
                    *w += wv;
                    *ax = fma::<F>(wv, fma::<F>(x, e00, rowx), *ax);
                    *ay = fma::<F>(wv, fma::<F>(x, e10, rowy), *ay);
                }
            };
        }
        match l.falloff {
            #[cfg(target_arch = "x86_64")]
            Falloff::Two if AVX512 => {
                let k = B2Consts { ux, urow, px, dx, dy, yr, a, lpb, cut2, e00, rowx, e10, rowy };
                // SAFETY: AVX512 is only true in `map_chunk_avx512`, called after the CPU
                // features were detected.
                let done = unsafe { b2_avx512(&k, xs, sw, sx, sy) };
                dist_loop!(xs[done..], sw[done..], sx[done..], sy[done..], |t: f32| lpb / (t * t))
            }
            Falloff::Two => dist_loop!(xs, sw, sx, sy, |t: f32| lpb / (t * t)),
            Falloff::One => dist_loop!(xs, sw, sx, sy, |t: f32| lpb / t),
            Falloff::Zero => dist_loop!(xs, sw, sx, sy, |_t: f32| lpb),
            Falloff::General(b) => {
                // Distances first (vectorised), then the power (scalar libm).
                for (&x, t) in xs.iter().zip(tb.iter_mut()) {
                    let u = fma::<F>(x, ux, urow);
                    let uc = if u > 0.0 { if u < 1.0 { u } else { 1.0 } } else { 0.0 };
                    let ox = fma::<F>(-uc, dx, x - px);
                    let oy = fma::<F>(-uc, dy, yr);
                    let d2 = fma::<F>(ox, ox, oy * oy);
                    let tv = a + d2.sqrt();
                    let tv = if tv > 1e-6 { tv } else { 1e-6 };
                    *t = if d2 > cut2 { f32::NAN } else { tv };
                }
                for ((((&x, w), ax), ay), t) in xs
                    .iter()
                    .zip(sw.iter_mut())
                    .zip(sx.iter_mut())
                    .zip(sy.iter_mut())
                    .zip(tb.iter())
                {
                    let wv = if t.is_nan() { 0.0 } else { lpb * t.powf(-b) };
                    *w += wv;
                    *ax = fma::<F>(wv, fma::<F>(x, e00, rowx), *ax);
                    *ay = fma::<F>(wv, fma::<F>(x, e10, rowy), *ay);
                }
            }
        }
    }
    for i in 0..n {
        let x = xs[i];
        if sw[i] > 0.0 {
            let inv = 1.0 / sw[i];
            mx[i] = fma::<F>(sx[i], inv, x);
            my[i] = fma::<F>(sy[i], inv, y);
        } else {
            mx[i] = x;
            my[i] = y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::line::FeatureLine;
    use test_support::assert_close;

    fn l(px: f64, py: f64, qx: f64, qy: f64) -> FeatureLine {
        FeatureLine::new(DVec2::new(px, py), DVec2::new(qx, qy))
    }

    fn warp1(here: FeatureLine, there: FeatureLine) -> FieldWarp {
        FieldWarp::new(&[here], &[there], &[], &FieldOptions::DEFAULT).unwrap()
    }

    /// Kernel map vs the f64 map at a few points.
    fn kernel_vs_exact(fw: &FieldWarp, w: u32, h: u32, tol: f64) {
        let m = fw.map(w, h);
        for yy in 0..h {
            for xx in 0..w {
                let e = fw.source_position(DVec2::new(xx as f64 + 0.5, yy as f64 + 0.5));
                let k = m[(yy * w + xx) as usize];
                assert_close!([k[0] as f64, k[1] as f64], [e.x, e.y], tol, "pixel {xx},{yy}");
            }
        }
    }

    #[test]
    fn kernel_matches_f64_map_with_many_lines_and_weights() {
        let here = [l(3.0, 4.0, 20.0, 6.0), l(10.0, 25.0, 12.0, 3.0), l(28.0, 28.0, 5.0, 30.0)];
        let there = [l(5.0, 2.0, 22.0, 9.0), l(8.0, 20.0, 15.0, 5.0), l(25.0, 30.0, 2.0, 27.0)];
        let per = [
            None,
            Some(LineWeights { a: 0.5, b: 1.0, p: 0.3 }),
            Some(LineWeights { a: 2.0, b: 1.3, p: 0.0 }),
        ];
        let fw = FieldWarp::new(&here, &there, &per, &FieldOptions::DEFAULT).unwrap();
        kernel_vs_exact(&fw, 33, 31, 2e-4);
        let fw = FieldWarp::new(&here, &there, &per, &FieldOptions::DEFAULT.with_cutoff(Some(6.0)))
            .unwrap();
        kernel_vs_exact(&fw, 33, 31, 2e-4);
    }

    #[test]
    fn single_line_translation_rotation_scale_are_exact() {
        // A translated line pair translates every pixel.
        let fw = warp1(l(2.0, 3.0, 10.0, 3.0), l(5.0, 1.0, 13.0, 1.0));
        let x = DVec2::new(7.25, -4.0);
        assert_close!(
            fw.source_position(x).to_array(),
            (x + DVec2::new(3.0, -2.0)).to_array(),
            1e-12
        );
        // A rotated pair (same length) rotates about the line.
        let fw = warp1(l(0.0, 0.0, 4.0, 0.0), l(0.0, 0.0, 0.0, 4.0));
        let r = fw.source_position(DVec2::new(2.0, 1.0));
        assert_close!(r.to_array(), [-1.0, 2.0], 1e-12);
        // A longer partner scales along the line only; the perpendicular stays in pixels.
        let fw = warp1(l(0.0, 0.0, 4.0, 0.0), l(0.0, 0.0, 8.0, 0.0));
        assert_close!(fw.source_position(DVec2::new(2.0, 3.0)).to_array(), [4.0, 3.0], 1e-12);
        kernel_vs_exact(&fw, 16, 9, 1e-4);
    }

    #[test]
    fn chapter_error_1_local_coordinates_use_the_line_of_the_frame_built() {
        // With identical "here" lines but different partners, moving the partner must not
        // change u, v of a pixel: the pixel on P of the built frame samples P′.
        let fw = warp1(l(10.0, 10.0, 20.0, 10.0), l(30.0, 5.0, 40.0, 5.0));
        assert_close!(fw.source_position(DVec2::new(10.0, 10.0)).to_array(), [30.0, 5.0], 1e-12);
    }

    #[test]
    fn chapter_error_2_perpendicular_coordinate_is_across_the_line() {
        // A point 3 px to the right of the line (Perp = (−d_y, d_x)) keeps that offset; the
        // chapter's cross product with the perpendicular would return the along component.
        let fw = warp1(l(0.0, 0.0, 10.0, 0.0), l(0.0, 20.0, 10.0, 20.0));
        let r = fw.source_position(DVec2::new(5.0, 3.0));
        assert_close!(r.to_array(), [5.0, 23.0], 1e-12);
    }

    #[test]
    fn chapter_error_3_along_and_across_use_different_divisors() {
        // Line of length 5: u = 0.5 needs |d|² (not |d|), v = 2 px needs |d|.
        let fw =
            warp1(l(0.0, 0.0, 5.0, 0.0), l(0.0, 0.0, 5.0, 0.0).translated(DVec2::new(1.0, 0.0)));
        assert_close!(fw.source_position(DVec2::new(2.5, 2.0)).to_array(), [3.5, 2.0], 1e-12);
        let fw = warp1(l(0.0, 0.0, 5.0, 0.0), l(0.0, 0.0, 10.0, 0.0));
        assert_close!(fw.source_position(DVec2::new(2.5, 2.0)).to_array(), [5.0, 2.0], 1e-12);
    }

    #[test]
    fn chapter_error_4_mapped_point_uses_sampled_line_frame() {
        // 90° rotation: the perpendicular offset must be re-applied with the partner's
        // perpendicular; the chapter's image-1 perpendicular would leave it unrotated.
        let fw = warp1(l(0.0, 0.0, 10.0, 0.0), l(0.0, 0.0, 0.0, 10.0));
        assert_close!(fw.source_position(DVec2::new(0.0, 2.0)).to_array(), [-2.0, 0.0], 1e-12);
    }

    #[test]
    fn chapter_error_5_no_integer_truncation() {
        // A translation by 0.3 px must move the sampled colour by 0.3 px of a ramp.
        let fw = warp1(l(0.0, 0.0, 10.0, 0.0), l(0.3, 0.0, 10.3, 0.0));
        let img =
            Raster::from_pixels(8, 1, (0..8).map(|i| [i as f32 * 0.1, 0.0, 0.0, 1.0]).collect())
                .unwrap();
        let out = fw.warp(&img);
        assert_close!(out.get(3, 0).unwrap()[0], 0.33, 1e-6);
    }

    #[test]
    fn chapter_error_6_distance_is_to_the_finite_segment_of_the_built_frame() {
        let ln = l(0.0, 0.0, 10.0, 0.0);
        assert_close!(ln.distance_to(DVec2::new(-3.0, 4.0)), 5.0, 1e-12); // before P
        assert_close!(ln.distance_to(DVec2::new(13.0, 4.0)), 5.0, 1e-12); // past Q
        assert_close!(ln.distance_to(DVec2::new(5.0, -2.0)), 2.0, 1e-12);
        // Two lines: a pixel past Q of line 0 but on line 1 follows line 1 almost fully.
        let here = [l(0.0, 0.0, 10.0, 0.0), l(30.0, -10.0, 30.0, 10.0)];
        let there = [l(0.0, 5.0, 10.0, 5.0), l(30.0, -10.0, 30.0, 10.0)];
        let opts = FieldOptions::DEFAULT.with_weights(LineWeights { a: 0.01, b: 2.0, p: 0.0 });
        let fw = FieldWarp::new(&here, &there, &[], &opts).unwrap();
        // Using |v| only (the chapter's missing s > 1 branch) would give line 0 distance 0
        // at (30, 0) and a 2.5 px shift; the segment distance gives ~0.
        let r = fw.source_position(DVec2::new(30.0, 0.0));
        assert!((r.y - 0.0).abs() < 1e-3, "{r:?}");
    }

    #[test]
    fn chapter_error_7_weight_length_is_the_built_frames_line() {
        // Same built-frame lines, partner of line 1 much longer: weights must not change,
        // so the displacement of a point equidistant from both is the plain average.
        let here = [l(0.0, -10.0, 0.0, 10.0), l(20.0, -10.0, 20.0, 10.0)];
        let there =
            [l(0.0, -10.0, 0.0, 10.0).translated(DVec2::new(2.0, 0.0)), l(20.0, -40.0, 20.0, 40.0)];
        let fw = FieldWarp::new(&here, &there, &[], &FieldOptions::DEFAULT).unwrap();
        // Line 0 moves x by +2, line 1 leaves x = 10 at x = 10; equal weights → +1.
        assert_close!(fw.source_position(DVec2::new(10.0, 0.0)).x, 11.0, 1e-12);
    }

    #[test]
    fn chapter_error_8_zero_length_lines_and_zero_weights_are_guarded() {
        let here = [l(1.0, 1.0, 1.0, 1.0)];
        let fw = FieldWarp::new(&here, &here, &[], &FieldOptions::DEFAULT).unwrap();
        assert_eq!(fw.issues().len(), 1);
        let x = DVec2::new(3.5, 2.5);
        assert_eq!(fw.source_position(x), x);
        // All weights cut off: the pixel stays.
        let fw = FieldWarp::new(
            &[l(0.0, 0.0, 1.0, 0.0)],
            &[l(5.0, 0.0, 6.0, 0.0)],
            &[],
            &FieldOptions::DEFAULT.with_cutoff(Some(2.0)),
        )
        .unwrap();
        assert_eq!(fw.source_position(DVec2::new(50.0, 50.0)), DVec2::new(50.0, 50.0));
        let m = fw.map(64, 64);
        assert_eq!(m[63 * 64 + 63], [63.5, 63.5]);
    }

    #[test]
    fn chapter_error_9_outside_source_uses_the_border_rule_of_the_output() {
        let img = Raster::new(4, 4, [1.0; 4]).unwrap();
        let bg = [0.25, 0.5, 0.75, 1.0];
        let opts = FieldOptions::DEFAULT.with_border(Border::Constant(bg));
        let fw = FieldWarp::new(&[l(0.0, 0.0, 4.0, 0.0)], &[l(100.0, 0.0, 104.0, 0.0)], &[], &opts)
            .unwrap();
        let out = fw.warp(&img);
        assert!(out.pixels().iter().all(|p| *p == bg));
    }

    #[test]
    fn chapter_error_11_perpendicular_is_signed() {
        // Pixels on both sides of a line must map to both sides (no |·| mirror fold).
        let fw =
            warp1(l(0.0, 0.0, 10.0, 0.0), l(0.0, 0.0, 10.0, 0.0).translated(DVec2::new(0.0, 1.0)));
        let up = fw.source_position(DVec2::new(5.0, -2.0));
        let down = fw.source_position(DVec2::new(5.0, 2.0));
        assert_close!(up.to_array(), [5.0, -1.0], 1e-12);
        assert_close!(down.to_array(), [5.0, 3.0], 1e-12);
        // Fig. 4.48 variant: the perpendicular offset scales with the line (similarity).
        let opts = FieldOptions { perp_scale: true, ..FieldOptions::DEFAULT };
        let fw =
            FieldWarp::new(&[l(0.0, 0.0, 4.0, 0.0)], &[l(0.0, 0.0, 8.0, 0.0)], &[], &opts).unwrap();
        assert_close!(fw.source_position(DVec2::new(2.0, 3.0)).to_array(), [4.0, 6.0], 1e-12);
    }

    #[test]
    fn identity_lines_copy_the_image_and_map_is_identity() {
        let lines = [l(3.0, 4.0, 20.0, 6.0), l(10.0, 25.0, 12.0, 3.0)];
        let fw = FieldWarp::new(&lines, &lines, &[], &FieldOptions::DEFAULT).unwrap();
        assert!(fw.is_identity());
        let m = fw.map(16, 16);
        for (i, p) in m.iter().enumerate() {
            let (x, y) = ((i % 16) as f32 + 0.5, (i / 16) as f32 + 0.5);
            assert_close!([p[0], p[1]], [x, y], 1e-4);
        }
    }

    #[test]
    fn supersample_and_footprint_average_a_minified_checkerboard() {
        // Sampling a 1-px checkerboard at 2× minification: point sampling aliases to one
        // colour, the area filters give the mean grey.
        let w = 32;
        let img = Raster::from_pixels(
            w,
            w,
            (0..w * w)
                .map(|i| if ((i % w) + (i / w)) % 2 == 0 { [1.0; 4] } else { [0.0, 0.0, 0.0, 1.0] })
                .collect(),
        )
        .unwrap();
        // With the Fig. 4.48 scaling both lines give X′ = 2X + ½: an exact 2× minification
        // whose pixel centres land on source pixel centres.
        let here = [l(0.0, 0.0, 8.0, 0.0), l(0.0, 0.0, 0.0, 8.0)];
        let o = DVec2::splat(0.5);
        let there = [l(0.0, 0.0, 16.0, 0.0).translated(o), l(0.0, 0.0, 0.0, 16.0).translated(o)];
        let base = FieldOptions { perp_scale: true, ..FieldOptions::DEFAULT };
        let point = FieldWarp::new(&here, &there, &[], &base).unwrap().warp(&img);
        let ss =
            FieldWarp::new(&here, &there, &[], &base.with_antialias(Antialias::Supersample(4)))
                .unwrap()
                .warp(&img);
        let fp = FieldWarp::new(&here, &there, &[], &base.with_antialias(Antialias::Footprint))
            .unwrap()
            .warp(&img);
        let spread = |r: &Raster| {
            let v: Vec<f32> = (2..6)
                .flat_map(|y| (2..6).map(move |x| (x, y)))
                .map(|(x, y)| r.get(x, y).unwrap()[0])
                .collect();
            v.iter().fold(0.0f32, |m, &a| m.max((a - 0.5).abs()))
        };
        assert!(spread(&point) > 0.4);
        assert!(spread(&ss) < 0.05, "{}", spread(&ss));
        assert!(spread(&fp) < 0.05, "{}", spread(&fp));
    }

    #[test]
    fn bad_options_are_refused() {
        let lines = [l(0.0, 0.0, 1.0, 0.0)];
        let e = FieldWarp::new(
            &lines,
            &lines,
            &[],
            &FieldOptions::DEFAULT.with_antialias(Antialias::Supersample(0)),
        );
        assert_eq!(e.err(), Some(FieldError::BadSupersample { value: 0 }));
        let e = FieldWarp::new(&lines, &lines, &[], &FieldOptions::DEFAULT.with_cutoff(Some(-1.0)));
        assert_eq!(e.err(), Some(FieldError::BadCutoff { value: -1.0 }));
        let bad = [l(0.0, 0.0, f64::NAN, 0.0)];
        let e = FieldWarp::new(&bad, &lines, &[], &FieldOptions::DEFAULT);
        assert_eq!(e.err(), Some(FieldError::Line(LineError::NonFinite { index: 0 })));
    }
}
