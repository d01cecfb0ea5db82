//! The two-pass coordinate-grid (mesh) warp of Smythe (1990) and Wolberg (1990)
//! (Parent §4.5.1).
//!
//! # Algorithm
//! A grid is `ny` rows of `nx` vertices. Its rows are *horizontal curves*, its columns
//! *vertical curves*; each curve is a cubic through its vertices in the vertex index (uniform
//! Catmull-Rom, phantom end knots `2P₀ − P₁`, i.e. straight continuation; or a monotone
//! Fritsch–Carlson variant). To warp an image whose features lie on grid `S` onto grid `D`:
//!
//! ```text
//! auxiliary grid  Aux[i][j] = (D[i][j].x, S[i][j].y)
//! pass 1 (rows)    every scanline crosses the vertical curves of S and Aux: knots xs_j → xa_j;
//!                  a cubic in j through them is the scanline's 1D map; resample the row.
//! pass 2 (columns) every column crosses the horizontal curves of Aux and D: the same in y.
//! ```
//!
//! The 1D resampling maps each output pixel's edges `k ± ½` back to a source interval
//! (centre `m`, length `L`) and averages the piecewise-constant source over a window of width
//! `w` around `m`: `w = L` ([`CoverageFilter::Box`], the textbook's fractional coverage) or
//! `w = max(L, 1)` ([`CoverageFilter::Linear`], Fant-like: an area average when minifying, a
//! tent interpolation when magnifying, exact for the identity). Edge pixels repeat outside.
//!
//! Curve intercepts are found, as in the reference `mesh_warp_ref.py`, by sampling each curve
//! at 64 points per cell (one extra cell beyond each end) and inverting the sampled curve
//! piecewise linearly. A curve that is not monotone in the scan direction (a folded grid, or
//! Catmull-Rom overshoot on uneven spacing) is forced monotone (running maximum) and reported
//! as a [`GridIssue`].
//!
//! A pass collapses under about 90° of local rotation (Catmull & Smith's bottleneck);
//! [`GridOptions::transposed`] runs the column pass first.

use std::fmt;

use geom::{DVec2, Raster};
use rayon::prelude::*;

use crate::dissolve::{Curve, Dissolve};
use crate::morph::{MorphError, blend_images, check_sizes};

/// A curvilinear grid: `ny` rows (top to bottom) of `nx` vertices (left to right), image
/// coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    nx: usize,
    ny: usize,
    pts: Vec<DVec2>,
}

/// Why a grid or grid warp was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// Fewer than 2 rows or columns.
    TooSmall {
        /// Columns.
        nx: usize,
        /// Rows.
        ny: usize,
    },
    /// Row `row` has a different number of vertices than row 0.
    RaggedRow {
        /// The row.
        row: usize,
        /// Vertices in row 0.
        expected: usize,
        /// Vertices in this row.
        got: usize,
    },
    /// Vertex `(row, col)` is not finite.
    NonFinite {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// The two grids have different shapes.
    ShapeMismatch {
        /// `(nx, ny)` of the first.
        a: (usize, usize),
        /// `(nx, ny)` of the second.
        b: (usize, usize),
    },
    /// Grid keys are empty or their frames not increasing.
    BadKeys,
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::TooSmall { nx, ny } => {
                write!(f, "grid is {nx}×{ny}; at least 2×2 vertices needed")
            }
            GridError::RaggedRow { row, expected, got } => {
                write!(f, "grid row {row} has {got} vertices, row 0 has {expected}")
            }
            GridError::NonFinite { row, col } => {
                write!(f, "grid vertex (row {row}, column {col}) is not finite")
            }
            GridError::ShapeMismatch { a, b } => {
                write!(f, "grids differ in shape: {}×{} vs {}×{}", a.0, a.1, b.0, b.1)
            }
            GridError::BadKeys => write!(f, "grid keys must be non-empty with increasing frames"),
        }
    }
}

impl std::error::Error for GridError {}

impl Grid {
    /// A grid from rows of vertices (top to bottom, each left to right).
    pub fn new(rows: &[Vec<DVec2>]) -> Result<Grid, GridError> {
        let ny = rows.len();
        let nx = rows.first().map_or(0, Vec::len);
        if nx < 2 || ny < 2 {
            return Err(GridError::TooSmall { nx, ny });
        }
        let mut pts = Vec::with_capacity(nx * ny);
        for (i, r) in rows.iter().enumerate() {
            if r.len() != nx {
                return Err(GridError::RaggedRow { row: i, expected: nx, got: r.len() });
            }
            for (j, p) in r.iter().enumerate() {
                if !p.is_finite() {
                    return Err(GridError::NonFinite { row: i, col: j });
                }
            }
            pts.extend_from_slice(r);
        }
        Ok(Grid { nx, ny, pts })
    }

    /// A regular `nx × ny` grid whose border vertices lie on the outermost pixel centres of a
    /// `width × height` image (as the references expect).
    pub fn regular(nx: usize, ny: usize, width: u32, height: u32) -> Result<Grid, GridError> {
        if nx < 2 || ny < 2 {
            return Err(GridError::TooSmall { nx, ny });
        }
        let rows: Vec<Vec<DVec2>> = (0..ny)
            .map(|i| {
                (0..nx)
                    .map(|j| {
                        DVec2::new(
                            0.5 + j as f64 * (width as f64 - 1.0) / (nx - 1) as f64,
                            0.5 + i as f64 * (height as f64 - 1.0) / (ny - 1) as f64,
                        )
                    })
                    .collect()
            })
            .collect();
        Grid::new(&rows)
    }

    /// Columns.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Rows.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Vertex `(row, col)`.
    pub fn at(&self, row: usize, col: usize) -> DVec2 {
        self.pts[row * self.nx + col]
    }

    /// The vertices, row-major.
    pub fn points(&self) -> &[DVec2] {
        &self.pts
    }

    /// `(1 − s) a + s b` vertex by vertex; `s = 0` gives `a` and `s = 1` gives `b` exactly.
    pub fn lerp(a: &Grid, b: &Grid, s: f64) -> Result<Grid, GridError> {
        if (a.nx, a.ny) != (b.nx, b.ny) {
            return Err(GridError::ShapeMismatch { a: (a.nx, a.ny), b: (b.nx, b.ny) });
        }
        if s == 0.0 {
            return Ok(a.clone());
        }
        if s == 1.0 {
            return Ok(b.clone());
        }
        let pts = a.pts.iter().zip(&b.pts).map(|(p, q)| (1.0 - s) * *p + s * *q).collect();
        Ok(Grid { nx: a.nx, ny: a.ny, pts })
    }

    fn transposed(&self) -> Grid {
        let mut pts = Vec::with_capacity(self.pts.len());
        for j in 0..self.nx {
            for i in 0..self.ny {
                let p = self.at(i, j);
                pts.push(DVec2::new(p.y, p.x));
            }
        }
        Grid { nx: self.ny, ny: self.nx, pts }
    }

    /// Signed areas of the grid cells (quadrilaterals `(i, j), (i, j+1), (i+1, j+1), (i+1, j)`),
    /// row-major; a non-positive area (y down: clockwise on screen is positive) marks a fold.
    pub fn cell_areas(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity((self.nx - 1) * (self.ny - 1));
        for i in 0..self.ny - 1 {
            for j in 0..self.nx - 1 {
                let q =
                    [self.at(i, j), self.at(i, j + 1), self.at(i + 1, j + 1), self.at(i + 1, j)];
                let mut a = 0.0;
                for k in 0..4 {
                    let (p, r) = (q[k], q[(k + 1) % 4]);
                    a += p.x * r.y - r.x * p.y;
                }
                out.push(0.5 * a);
            }
        }
        out
    }

    /// Cells `(row, col)` that fold: some corner of the quadrilateral
    /// `(i, j), (i, j+1), (i+1, j+1), (i+1, j)` turns the wrong way or is degenerate (exact
    /// orientation predicates), i.e. the cell is inverted, self-intersecting or not convex.
    pub fn folded_cells(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for i in 0..self.ny - 1 {
            for j in 0..self.nx - 1 {
                let q =
                    [self.at(i, j), self.at(i, j + 1), self.at(i + 1, j + 1), self.at(i + 1, j)];
                let bad = (0..4).any(|k| {
                    geom::predicates::orient2d(q[k], q[(k + 1) % 4], q[(k + 2) % 4]) <= 0.0
                });
                if bad {
                    out.push((i, j));
                }
            }
        }
        out
    }
}

/// The 1D resampling filter of both passes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CoverageFilter {
    /// Window `max(L, 1)`: area average when minifying, tent when magnifying.
    #[default]
    Linear,
    /// Window `L`: fractional coverage (replicates pixels when magnifying).
    Box,
}

/// The cubic through a curve's vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GridSpline {
    /// Uniform Catmull-Rom (the references).
    #[default]
    CatmullRom,
    /// Catmull-Rom tangents limited by Fritsch–Carlson where the knots are monotone, so that a
    /// monotone row of knots gives a monotone curve (no overshoot folds).
    Monotone,
}

/// Options of the two-pass warp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridOptions {
    /// 1D filter.
    pub filter: CoverageFilter,
    /// Curve type.
    pub spline: GridSpline,
    /// Samples per cell when inverting curves (the references use 64).
    pub density: usize,
    /// Run the column pass first (against the bottleneck of near-90° rotations).
    pub transposed: bool,
}

impl GridOptions {
    /// Linear filter, Catmull-Rom, density 64, rows first.
    pub const DEFAULT: GridOptions = GridOptions {
        filter: CoverageFilter::Linear,
        spline: GridSpline::CatmullRom,
        density: 64,
        transposed: false,
    };
}

impl Default for GridOptions {
    fn default() -> Self {
        GridOptions::DEFAULT
    }
}

/// Something the warp had to repair.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridIssue {
    /// Which curves: `"source columns"`, `"auxiliary columns"`, `"pass-1 scanline map"`,
    /// `"auxiliary rows"`, `"destination rows"`, `"pass-2 column map"`.
    pub what: &'static str,
    /// How many curve samples went backwards and were forced monotone.
    pub samples: usize,
}

impl fmt::Display for GridIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} non-monotone samples forced monotone (the grid folds)",
            self.what, self.samples
        )
    }
}

/// Hermite tangents of a curve through `k` (uniform parameter).
fn tangents(k: &[f64], spline: GridSpline) -> Vec<f64> {
    let n = k.len();
    let mut m: Vec<f64> = (0..n)
        .map(|i| {
            // Phantom knots 2P₀ − P₁ and 2Pₙ₋₁ − Pₙ₋₂.
            let prev = if i == 0 { 2.0 * k[0] - k[1] } else { k[i - 1] };
            let next = if i == n - 1 { 2.0 * k[n - 1] - k[n - 2] } else { k[i + 1] };
            0.5 * (next - prev)
        })
        .collect();
    if spline == GridSpline::Monotone {
        for i in 0..n - 1 {
            let d = k[i + 1] - k[i];
            if d == 0.0 {
                m[i] = 0.0;
                m[i + 1] = 0.0;
                continue;
            }
            let (a, b) = (m[i] / d, m[i + 1] / d);
            if a < 0.0 {
                m[i] = 0.0;
            }
            if b < 0.0 {
                m[i + 1] = 0.0;
            }
            let (a, b) = (m[i] / d, m[i + 1] / d);
            let r = a * a + b * b;
            if r > 9.0 {
                let tau = 3.0 / r.sqrt();
                m[i] = tau * a * d;
                m[i + 1] = tau * b * d;
            }
        }
    }
    m
}

/// The fractional indices where curves are sampled: `linspace(−1, n, (n + 1)·density + 1)`
/// exactly as numpy computes it.
fn dense_params(n: usize, density: usize) -> Vec<f64> {
    let num = (n + 1) * density + 1;
    let step = (n as f64 + 1.0) / (num - 1) as f64;
    let mut v: Vec<f64> = (0..num).map(|k| k as f64 * step - 1.0).collect();
    v[num - 1] = n as f64;
    v
}

/// Hermite basis weights of a fixed set of curve parameters, shared by all curves with the
/// same number of knots: sample `i` is `w₀ k[seg] + w₁ m[seg] + w₂ k[seg+1] + w₃ m[seg+1]`,
/// which also expresses the straight continuation outside `[0, n − 1]`.
struct Basis {
    seg: Vec<usize>,
    w: Vec<[f64; 4]>,
}

impl Basis {
    fn new(n: usize, s: &[f64]) -> Basis {
        let (mut seg, mut w) = (Vec::with_capacity(s.len()), Vec::with_capacity(s.len()));
        let last = (n - 1) as f64;
        for &sv in s {
            if sv < 0.0 {
                seg.push(0);
                w.push([1.0, sv, 0.0, 0.0]);
            } else if sv > last {
                seg.push(n - 2);
                w.push([0.0, 0.0, 1.0, sv - last]);
            } else {
                let sg = (sv as usize).min(n - 2); // sv ≥ 0: truncation is the floor
                let t = sv - sg as f64;
                let (t2, t3) = (t * t, t * t * t);
                seg.push(sg);
                w.push([
                    2.0 * t3 - 3.0 * t2 + 1.0,
                    t3 - 2.0 * t2 + t,
                    -2.0 * t3 + 3.0 * t2,
                    t3 - t2,
                ]);
            }
        }
        Basis { seg, w }
    }

    /// Samples the cubic through knots `k` with tangents `m` into `out`.
    #[inline]
    fn eval(&self, k: &[f64], m: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.seg
                .iter()
                .zip(&self.w)
                .map(|(&sg, w)| w[0] * k[sg] + w[1] * m[sg] + w[2] * k[sg + 1] + w[3] * m[sg + 1]),
        );
    }
}

/// Samples the cubic through knots `k` (tangents `m`) at the parameters `s`; straight
/// continuation outside `[0, n − 1]`.
#[cfg(test)]
fn eval_curve(k: &[f64], m: &[f64], s: &[f64], out: &mut Vec<f64>) {
    Basis::new(k.len(), s).eval(k, m, out);
}

/// Running maximum; returns how many samples went backwards.
fn force_monotone(v: &mut [f64]) -> usize {
    let mut bad = 0;
    for i in 1..v.len() {
        if v[i] < v[i - 1] {
            bad += 1;
            v[i] = v[i - 1];
        }
    }
    bad
}

/// `numpy.interp` for sorted queries `xq` into non-decreasing `xp`, values `fp` (clamped at
/// the ends), appended to `out`.
fn interp_sorted(xq: impl Iterator<Item = f64>, xp: &[f64], fp: &[f64], out: &mut Vec<f64>) {
    let n = xp.len();
    let mut j = 0usize;
    for x in xq {
        if x.is_nan() {
            out.push(x);
            continue;
        }
        if x < xp[0] {
            out.push(fp[0]);
            continue;
        }
        if x >= xp[n - 1] {
            out.push(fp[n - 1]);
            continue;
        }
        // Largest j with xp[j] ≤ x (queries increase, but restart if they do not).
        if xp[j] > x {
            j = 0;
        }
        while j + 1 < n && xp[j + 1] <= x {
            j += 1;
        }
        if xp[j] == x {
            out.push(fp[j]);
        } else {
            let slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
            out.push(slope * (x - xp[j]) + fp[j]);
        }
    }
}

/// One family of curves (grid columns or rows) prepared for intercepts.
struct CurveFamily {
    /// Per curve: dense samples of the scan coordinate (monotone) and of the other one.
    scan: Vec<Vec<f64>>,
    other: Vec<Vec<f64>>,
}

/// Samples `count` curves; `coord(c, k)` gives `(other, scan)` of vertex `k` of curve `c`.
fn family(
    count: usize,
    len: usize,
    coord: impl Fn(usize, usize) -> (f64, f64),
    s: &[f64],
    opts: &GridOptions,
    what: &'static str,
    issues: &mut Vec<GridIssue>,
) -> CurveFamily {
    let mut scan = Vec::with_capacity(count);
    let mut other = Vec::with_capacity(count);
    let mut bad = 0;
    let mut buf = Vec::new();
    let basis = Basis::new(len, s);
    for c in 0..count {
        let ko: Vec<f64> = (0..len).map(|k| coord(c, k).0).collect();
        let ks: Vec<f64> = (0..len).map(|k| coord(c, k).1).collect();
        basis.eval(&ko, &tangents(&ko, opts.spline), &mut buf);
        other.push(buf.clone());
        basis.eval(&ks, &tangents(&ks, opts.spline), &mut buf);
        bad += force_monotone(&mut buf);
        scan.push(buf.clone());
    }
    if bad > 0 {
        issues.push(GridIssue { what, samples: bad });
    }
    CurveFamily { scan, other }
}

impl CurveFamily {
    /// Intercepts of every curve with the levels `0, 1, …, count − 1`: `out[level][curve]`.
    fn intercepts(&self, levels: usize) -> Vec<Vec<f64>> {
        let mut by_curve = Vec::with_capacity(self.scan.len());
        for (sc, ot) in self.scan.iter().zip(&self.other) {
            let mut v = Vec::with_capacity(levels);
            interp_sorted((0..levels).map(|l| l as f64), sc, ot, &mut v);
            by_curve.push(v);
        }
        (0..levels).map(|l| by_curve.iter().map(|v| v[l]).collect()).collect()
    }
}

/// Scratch buffers of one line map.
#[derive(Default)]
struct LineScratch {
    xs: Vec<f64>,
    xd: Vec<f64>,
    bounds: Vec<f64>,
    slopes: Vec<f64>,
}

/// One output line's map: the source positions of its pixel edges `k − ½`, `k = 0..=npix`
/// (centre coordinates) into `sc.bounds`, from knots `ks → kd` (a cubic in the curve index).
/// Returns how many samples of the destination curve had to be forced monotone.
fn line_map(
    ks: &[f64],
    kd: &[f64],
    npix: usize,
    basis: &Basis,
    spline: GridSpline,
    sc: &mut LineScratch,
) -> usize {
    basis.eval(ks, &tangents(ks, spline), &mut sc.xs);
    basis.eval(kd, &tangents(kd, spline), &mut sc.xd);
    let bad = force_monotone(&mut sc.xd);
    interp_edges(npix, &sc.xd, &sc.xs, &mut sc.slopes, &mut sc.bounds);
    bad
}

/// [`interp_sorted`] at the pixel edges `k − ½`, `k = 0..=npix`, into `out` (cleared), with the
/// slope of every segment computed once (the same quotient, so the same values) and a
/// forward-only search: `xp` is non-decreasing and finite (forced monotone), the queries
/// increase.
fn interp_edges(npix: usize, xp: &[f64], fp: &[f64], slopes: &mut Vec<f64>, out: &mut Vec<f64>) {
    let n = xp.len();
    slopes.clear();
    // Flat segments (0/0) are never used: the search skips past equal abscissas.
    slopes.extend((0..n - 1).map(|j| (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])));
    out.clear();
    out.reserve(npix + 1);
    let (first, last) = (xp[0], xp[n - 1]);
    let mut j = 0usize;
    for k in 0..=npix {
        let x = k as f64 - 0.5;
        let v = if x < first {
            fp[0]
        } else if x >= last {
            fp[n - 1]
        } else {
            // x < xp[n − 1], so the search stops at some j + 1 ≤ n − 1.
            while xp[j + 1] <= x {
                j += 1;
            }
            if xp[j] == x { fp[j] } else { slopes[j] * (x - xp[j]) + fp[j] }
        };
        out.push(v);
    }
}

/// Pixel `j` of a line stored with a stride.
#[derive(Clone, Copy)]
pub(crate) struct Strided<'a> {
    pub(crate) px: &'a [[f32; 4]],
    pub(crate) base: usize,
    pub(crate) stride: usize,
    pub(crate) n: usize,
}

impl Strided<'_> {
    #[inline(always)]
    fn get(&self, j: usize) -> &[f32; 4] {
        &self.px[self.base + j * self.stride]
    }
}

#[inline(always)]
fn add_w(acc: &mut [f32; 4], px: &[f32; 4], w: f32) {
    for c in 0..4 {
        acc[c] += px[c] * w;
    }
}

/// Integral of the piecewise-constant line (pixel j covers `[j − ½, j + ½]`, edge pixels
/// repeat) over `[a, b]`, `a ≤ b`.
#[inline(always)]
fn integrate(src: Strided<'_>, a: f64, b: f64) -> [f32; 4] {
    let n = src.n;
    let hi_edge = n as f64 - 0.5;
    let mut acc = [0.0f32; 4];
    // Parts outside the image.
    if a < -0.5 {
        add_w(&mut acc, src.get(0), (b.min(-0.5) - a) as f32);
    }
    if b > hi_edge {
        add_w(&mut acc, src.get(n - 1), (b - a.max(hi_edge)) as f32);
    }
    let (ia, ib) = (a.max(-0.5), b.min(hi_edge));
    if ib > ia {
        // ia + ½ ≥ 0: truncation is the floor.
        let ja = ((ia + 0.5) as usize).min(n - 1);
        let jb = ((ib + 0.5) as usize).min(n - 1);
        if ja == jb {
            add_w(&mut acc, src.get(ja), (ib - ia) as f32);
        } else {
            add_w(&mut acc, src.get(ja), (ja as f64 + 0.5 - ia) as f32);
            for j in ja + 1..jb {
                let px = src.get(j);
                for c in 0..4 {
                    acc[c] += px[c];
                }
            }
            add_w(&mut acc, src.get(jb), (ib - (jb as f64 - 0.5)) as f32);
        }
    }
    acc
}

const BIG: f64 = 4096.0;

/// Output pixel of the mapped interval `[lo, hi]`: the average of the source over a window of
/// width `max(|hi − lo|, wmin)` centred on it.
#[inline(always)]
pub(crate) fn resample_px(src: Strided<'_>, lo: f64, hi: f64, wmin: f64) -> [f32; 4] {
    let n = src.n as f64;
    let m = 0.5 * (lo + hi);
    let w0 = (hi - lo).abs().max(wmin);
    let (lim_lo, lim_hi) = (-0.5 - BIG, n - 0.5 + BIG);
    let a = (m - 0.5 * w0).max(lim_lo).min(lim_hi);
    let b = (m + 0.5 * w0).max(lim_lo).min(lim_hi);
    let w = if b - a > 0.0 { b - a } else { w0 };
    if w.is_nan() || w < 1e-9 {
        // Zero-width window: the nearest source pixel.
        let j = if m.is_nan() { 0.0 } else { m.round_ties_even().max(0.0).min(n - 1.0) };
        return *src.get(j as usize);
    }
    let inv = 1.0 / w;
    if w <= 2.0 {
        return three_taps(src, a, b, inv);
    }
    let s = integrate(src, a, b);
    let inv = inv as f32;
    s.map(|v| v * inv)
}

/// The window `[a, b]`, at most 2 px wide, covers at most three (virtual, edge-clamped)
/// pixels starting at the one containing `a`: a branch-free weighted sum.
#[inline(always)]
fn three_taps(src: Strided<'_>, a: f64, b: f64, inv: f64) -> [f32; 4] {
    const OFF: f64 = 8192.0; // a ≥ −½ − BIG: a + ½ + OFF > 0, so truncation is the floor
    let ja = (a + 0.5 + OFF) as i64 - OFF as i64;
    let last = src.n as i64 - 1;
    let mut acc = [0.0f32; 4];
    for k in 0..3 {
        let j = ja + k;
        let lo = j as f64 - 0.5;
        let wk = ((b.min(lo + 1.0) - a.max(lo)).max(0.0) * inv) as f32;
        let px = src.get(j.clamp(0, last) as usize);
        for c in 0..4 {
            acc[c] += px[c] * wk;
        }
    }
    acc
}

/// Resamples one contiguous line: output pixel `k` averages `src` over its mapped interval.
fn resample_line(src: &[[f32; 4]], bounds: &[f64], wmin: f64, out: &mut [[f32; 4]]) {
    let line = Strided { px: src, base: 0, stride: 1, n: src.len() };
    for (k, o) in out.iter_mut().enumerate() {
        *o = resample_px(line, bounds[k], bounds[k + 1], wmin);
    }
}

/// A prepared two-pass warp from grid `src` (where the image's features are) to grid `dst`.
#[derive(Clone, Debug)]
pub struct GridWarp {
    src: Grid,
    dst: Grid,
    options: GridOptions,
}

impl GridWarp {
    /// Prepares the warp; the grids must have the same shape.
    pub fn new(src: &Grid, dst: &Grid, options: &GridOptions) -> Result<GridWarp, GridError> {
        if (src.nx, src.ny) != (dst.nx, dst.ny) {
            return Err(GridError::ShapeMismatch { a: (src.nx, src.ny), b: (dst.nx, dst.ny) });
        }
        let mut options = *options;
        options.density = options.density.clamp(4, 1024);
        Ok(GridWarp { src: src.clone(), dst: dst.clone(), options })
    }

    /// Warps `img`; returns the warped image and the repairs made (folds). Identical grids
    /// copy the image.
    pub fn warp(&self, img: &Raster) -> (Raster, Vec<GridIssue>) {
        if self.src == self.dst {
            return (img.clone(), Vec::new());
        }
        if self.options.transposed {
            let t = transpose(img);
            let w = GridWarp {
                src: self.src.transposed(),
                dst: self.dst.transposed(),
                options: GridOptions { transposed: false, ..self.options },
            };
            let (out, issues) = w.warp(&t);
            return (transpose(&out), issues);
        }
        let (w, h) = (img.width() as usize, img.height() as usize);
        let (nx, ny) = (self.src.nx, self.src.ny);
        let half = 0.5;
        let sp = |g: &Grid, i: usize, j: usize| g.at(i, j) - DVec2::splat(half);
        let mut issues = Vec::new();
        let wmin = if self.options.filter == CoverageFilter::Linear { 1.0 } else { 0.0 };
        let o = &self.options;
        // Pass 1: the vertical curves (columns) of S and Aux crossed by every scanline.
        let s_col = dense_params(ny, o.density);
        let fs = family(
            nx,
            ny,
            |c, k| {
                let p = sp(&self.src, k, c);
                (p.x, p.y)
            },
            &s_col,
            o,
            "source columns",
            &mut issues,
        );
        let fa = family(
            nx,
            ny,
            |c, k| (sp(&self.dst, k, c).x, sp(&self.src, k, c).y),
            &s_col,
            o,
            "auxiliary columns",
            &mut issues,
        );
        let xs_src = fs.intercepts(h);
        let xs_aux = fa.intercepts(h);
        let s_row = dense_params(nx, o.density);
        let basis_row = Basis::new(nx, &s_row);
        // Pass 1, fused with its maps: one scanline at a time.
        let mut tmp_px = vec![[0.0f32; 4]; w * h];
        let bad: usize = tmp_px
            .par_chunks_mut(w)
            .zip(img.pixels().par_chunks(w))
            .enumerate()
            .map_init(LineScratch::default, |sc, (y, (out, src))| {
                let bad = line_map(&xs_src[y], &xs_aux[y], w, &basis_row, o.spline, sc);
                resample_line(src, &sc.bounds, wmin, out);
                bad
            })
            .sum();
        if bad > 0 {
            issues.push(GridIssue { what: "pass-1 scanline map", samples: bad });
        }
        // Pass 2: the horizontal curves (rows) of Aux and D crossed by every column.
        let fa2 = family(
            ny,
            nx,
            |c, k| (sp(&self.src, c, k).y, sp(&self.dst, c, k).x),
            &s_row,
            o,
            "auxiliary rows",
            &mut issues,
        );
        let fd = family(
            ny,
            nx,
            |c, k| {
                let p = sp(&self.dst, c, k);
                (p.y, p.x)
            },
            &s_row,
            o,
            "destination rows",
            &mut issues,
        );
        let ya = fa2.intercepts(w);
        let yd = fd.intercepts(w);
        let basis_col = Basis::new(ny, &s_col);
        // Column maps in tiles of TILE columns: edges[tile][k][x mod TILE].
        const TILE: usize = 16;
        let ntiles = w.div_ceil(TILE);
        let mut edges = vec![0.0f64; ntiles * (h + 1) * TILE];
        let bad: usize = edges
            .par_chunks_mut((h + 1) * TILE)
            .enumerate()
            .map_init(LineScratch::default, |sc, (tile, e)| {
                let mut bad = 0;
                for x in tile * TILE..((tile + 1) * TILE).min(w) {
                    bad += line_map(&ya[x], &yd[x], h, &basis_col, o.spline, sc);
                    let dx = x - tile * TILE;
                    for (k, v) in sc.bounds.iter().enumerate() {
                        e[k * TILE + dx] = *v;
                    }
                }
                bad
            })
            .sum();
        if bad > 0 {
            issues.push(GridIssue { what: "pass-2 column map", samples: bad });
        }
        // Resample the columns row by row of the output (no transposes): output row k reads
        // column x of the intermediate image around the source rows of its window.
        let mut out_px = vec![[0.0f32; 4]; w * h];
        out_px.par_chunks_mut(w).enumerate().for_each(|(k, orow)| {
            for (x, o) in orow.iter_mut().enumerate() {
                let e = &edges[(x / TILE) * (h + 1) * TILE..];
                let (lo, hi) = (e[k * TILE + x % TILE], e[(k + 1) * TILE + x % TILE]);
                let col = Strided { px: &tmp_px, base: x, stride: w, n: h };
                *o = resample_px(col, lo, hi, wmin);
            }
        });
        let out = Raster::from_pixels(w as u32, h as u32, out_px).expect("same size as the input");
        (out, issues)
    }
}

fn transpose(img: &Raster) -> Raster {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let p = img.pixels();
    let mut data = Vec::with_capacity(w * h);
    for x in 0..w {
        for y in 0..h {
            data.push(p[y * w + x]);
        }
    }
    Raster::from_pixels(h as u32, w as u32, data).expect("transpose keeps the pixel count")
}

/// Grids keyed over frames for animated sequences (Catmull-Rom in time, see
/// [`crate::Keys`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GridKeys {
    keys: crate::sequence::Keys,
    nx: usize,
    ny: usize,
}

impl GridKeys {
    /// Keys `(frame, grid)`; every grid must have the same shape.
    pub fn new(keys: &[(f64, Grid)]) -> Result<GridKeys, GridError> {
        let first = keys.first().ok_or(GridError::BadKeys)?;
        let (nx, ny) = (first.1.nx, first.1.ny);
        for (_, g) in keys {
            if (g.nx, g.ny) != (nx, ny) {
                return Err(GridError::ShapeMismatch { a: (nx, ny), b: (g.nx, g.ny) });
            }
        }
        let flat = keys
            .iter()
            .map(|(f, g)| (*f, g.pts.iter().flat_map(|p| [p.x, p.y]).collect()))
            .collect();
        let keys = crate::sequence::Keys::new(flat).map_err(|_| GridError::BadKeys)?;
        Ok(GridKeys { keys, nx, ny })
    }

    /// The grid at frame `f`.
    pub fn at(&self, f: f64) -> Grid {
        let v = self.keys.eval(f);
        let pts = v.chunks_exact(2).map(|c| DVec2::new(c[0], c[1])).collect();
        Grid { nx: self.nx, ny: self.ny, pts }
    }
}

/// A mesh morph: grids interpolated linearly, both images warped onto the in-between grid,
/// cross-dissolved. `t = 0` gives A and `t = 1` gives B bit for bit.
#[derive(Clone, Debug)]
pub struct GridMorph {
    /// Grid on image A.
    pub a: Grid,
    /// Grid on image B.
    pub b: Grid,
    /// Warp options.
    pub options: GridOptions,
    /// `s(t)`.
    pub warp_curve: Curve,
    /// `α(t)` and the blend.
    pub dissolve: Dissolve,
}

/// A mesh-morph frame and the repairs made.
#[derive(Clone, Debug)]
pub struct GridFrame {
    /// The frame.
    pub image: Raster,
    /// Folds that were forced monotone.
    pub issues: Vec<GridIssue>,
}

impl GridMorph {
    /// A morph with default options.
    pub fn new(a: Grid, b: Grid) -> GridMorph {
        GridMorph {
            a,
            b,
            options: GridOptions::DEFAULT,
            warp_curve: Curve::Linear,
            dissolve: Dissolve::default(),
        }
    }

    /// The frame at `t`.
    pub fn frame(&self, a: &Raster, b: &Raster, t: f64) -> Result<GridFrame, MorphError> {
        check_sizes(a, b)?;
        if !t.is_finite() {
            return Err(MorphError::BadTime { t });
        }
        let s = self.warp_curve.eval(t);
        let mid = Grid::lerp(&self.a, &self.b, s).map_err(MorphError::Grid)?;
        let wa = GridWarp::new(&self.a, &mid, &self.options).map_err(MorphError::Grid)?;
        let wb = GridWarp::new(&self.b, &mid, &self.options).map_err(MorphError::Grid)?;
        let alpha = self.dissolve.alpha(t);
        let global = self.dissolve.map.is_none();
        if global && alpha <= 0.0 {
            let (image, issues) = wa.warp(a);
            return Ok(GridFrame { image, issues });
        }
        if global && alpha >= 1.0 {
            let (image, issues) = wb.warp(b);
            return Ok(GridFrame { image, issues });
        }
        let ((ia, mut issues), (ib, ib_issues)) = rayon::join(|| wa.warp(a), || wb.warp(b));
        issues.extend(ib_issues);
        Ok(GridFrame { image: blend_images(ia, &ib, &self.dissolve, t), issues })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn ramp(w: u32, h: u32) -> Raster {
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                [0.01 * x, 0.01 * y, 0.5, 1.0]
            })
            .collect();
        Raster::from_pixels(w, h, px).unwrap()
    }

    #[test]
    fn catmull_rom_interpolates_knots_and_reproduces_lines() {
        let k = [0.0, 1.0, 2.0, 3.0];
        let m = tangents(&k, GridSpline::CatmullRom);
        let mut out = Vec::new();
        eval_curve(&k, &m, &[-1.0, 0.0, 0.5, 1.0, 2.75, 3.0, 4.0], &mut out);
        assert_close!(out, vec![-1.0, 0.0, 0.5, 1.0, 2.75, 3.0, 4.0], 1e-12);
        let k = [0.0, 5.0, 1.0, 7.0];
        let m = tangents(&k, GridSpline::CatmullRom);
        eval_curve(&k, &m, &[0.0, 1.0, 2.0, 3.0], &mut out);
        assert_close!(out, k.to_vec(), 1e-12);
    }

    #[test]
    fn monotone_spline_does_not_overshoot() {
        let k = [0.0, 0.1, 10.0, 10.1];
        let s = dense_params(4, 64);
        let mut cr = Vec::new();
        eval_curve(&k, &tangents(&k, GridSpline::CatmullRom), &s, &mut cr);
        let mut mono = Vec::new();
        eval_curve(&k, &tangents(&k, GridSpline::Monotone), &s, &mut mono);
        assert!(force_monotone(&mut cr.clone()) > 0, "Catmull-Rom overshoots here");
        assert_eq!(force_monotone(&mut mono.clone()), 0);
    }

    #[test]
    fn dense_params_match_numpy_linspace() {
        let s = dense_params(8, 64);
        assert_eq!(s.len(), 577);
        assert_eq!(s[0], -1.0);
        assert_eq!(s[576], 8.0);
        assert_close!(s[64], 0.0, 1e-15);
    }

    #[test]
    fn identity_grid_copies_and_translation_is_exact_on_ramps() {
        let img = ramp(40, 30);
        let g = Grid::regular(5, 4, 40, 30).unwrap();
        let (out, issues) = GridWarp::new(&g, &g, &GridOptions::DEFAULT).unwrap().warp(&img);
        assert_eq!(out, img);
        assert!(issues.is_empty());
        // Interior shift of the whole grid by (2, 1) px (border included): content moves by
        // (2, 1), i.e. output (x, y) shows source (x − 2, y − 1).
        let shifted: Vec<Vec<DVec2>> =
            (0..4).map(|i| (0..5).map(|j| g.at(i, j) + DVec2::new(2.0, 1.0)).collect()).collect();
        let d = Grid::new(&shifted).unwrap();
        for filter in [CoverageFilter::Linear, CoverageFilter::Box] {
            let opts = GridOptions { filter, ..GridOptions::DEFAULT };
            let (out, _) = GridWarp::new(&g, &d, &opts).unwrap().warp(&img);
            for (x, y) in [(5u32, 5u32), (20, 12), (35, 25)] {
                let p = out.get(x, y).unwrap();
                assert_close!(p[0], 0.01 * (x as f32 - 2.0), 1e-5);
                assert_close!(p[1], 0.01 * (y as f32 - 1.0), 1e-5);
            }
        }
    }

    #[test]
    fn transposed_pass_order_agrees_on_a_gentle_warp() {
        let img = ramp(32, 32);
        let g = Grid::regular(4, 4, 32, 32).unwrap();
        let mut rows: Vec<Vec<DVec2>> =
            (0..4).map(|i| (0..4).map(|j| g.at(i, j)).collect()).collect();
        rows[1][1] += DVec2::new(1.5, -1.0);
        rows[2][2] += DVec2::new(-1.0, 1.2);
        let d = Grid::new(&rows).unwrap();
        let (a, _) = GridWarp::new(&g, &d, &GridOptions::DEFAULT).unwrap().warp(&img);
        let opts = GridOptions { transposed: true, ..GridOptions::DEFAULT };
        let (b, _) = GridWarp::new(&g, &d, &opts).unwrap().warp(&img);
        let diff = a
            .pixels()
            .iter()
            .zip(b.pixels())
            .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
            .fold(0.0f32, f32::max);
        assert!(diff < 0.01, "{diff}");
    }

    #[test]
    fn folds_are_detected_and_reported() {
        let img = ramp(32, 32);
        let g = Grid::regular(4, 4, 32, 32).unwrap();
        let mut rows: Vec<Vec<DVec2>> =
            (0..4).map(|i| (0..4).map(|j| g.at(i, j)).collect()).collect();
        rows[1][1].x = rows[1][2].x + 5.0; // vertex (1,1) jumps past (1,2): a fold
        let d = Grid::new(&rows).unwrap();
        assert!(!d.folded_cells().is_empty());
        assert!(g.folded_cells().is_empty());
        let (_, issues) = GridWarp::new(&g, &d, &GridOptions::DEFAULT).unwrap().warp(&img);
        assert!(!issues.is_empty());
        assert!(issues[0].to_string().contains("non-monotone"));
    }

    #[test]
    fn bad_grids_are_refused() {
        assert_eq!(Grid::new(&[vec![DVec2::ZERO; 3]]), Err(GridError::TooSmall { nx: 3, ny: 1 }));
        let r = Grid::new(&[vec![DVec2::ZERO; 3], vec![DVec2::ZERO; 2]]);
        assert_eq!(r, Err(GridError::RaggedRow { row: 1, expected: 3, got: 2 }));
        let a = Grid::regular(3, 3, 10, 10).unwrap();
        let b = Grid::regular(4, 3, 10, 10).unwrap();
        assert!(matches!(
            GridWarp::new(&a, &b, &GridOptions::DEFAULT),
            Err(GridError::ShapeMismatch { .. })
        ));
    }

    #[test]
    fn integrate_handles_edges() {
        let src = [[1.0f32; 4], [3.0; 4]];
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2 }, -0.5, 1.5)[0],
            4.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2 }, -2.5, -0.5)[0],
            2.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2 }, 0.0, 1.0)[0],
            2.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2 }, 1.0, 3.0)[0],
            6.0,
            1e-6
        );
    }
}
