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
//!
//! # Implementation
//! Pass 2's column maps are computed first, in tiles of 32 columns, with the range of
//! intermediate rows each output row reads. Then the output rows are produced in order
//! (in one band of rows per thread): each needs the intermediate rows up to its range's
//! end, which pass 1 produces on demand, in order, into a ring of rows sized for the
//! largest range alive at once. So the intermediate image never goes through memory; only
//! a few dozen of its rows, in the cache, exist at a time. Pass 1 per scanline: its map (the
//! inverted curves at the pixel edges, found by counting samples per edge instead of
//! searching), then the taps and weights of all its pixels at once (`scan`), then the
//! three-tap sums. In a morph, both warps run row by row and each row of B is blended
//! straight into A's. Every value is the one of the per-pixel formulas (`resample_px`,
//! `interp_sorted`, `blend_px`): the unit tests compare bits with the two passes by their
//! definition, for every instruction set of the CPU and several thread counts.

use std::fmt;

use geom::{DVec2, Raster};
use rayon::prelude::*;

use crate::dissolve::{Curve, Dissolve, blend_row_body};
use crate::morph::{MorphError, blend_images, check_sizes};
use crate::scan::{self, Isa, Taps, isa_dispatch};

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
    let mut m = Vec::with_capacity(k.len());
    tangents_into(k, spline, &mut m);
    m
}

/// [`tangents`] into `m` (cleared).
#[inline(always)]
fn tangents_into(k: &[f64], spline: GridSpline, m: &mut Vec<f64>) {
    let n = k.len();
    m.clear();
    m.extend((0..n).map(|i| {
        // Phantom knots 2P₀ − P₁ and 2Pₙ₋₁ − Pₙ₋₂.
        let prev = if i == 0 { 2.0 * k[0] - k[1] } else { k[i - 1] };
        let next = if i == n - 1 { 2.0 * k[n - 1] - k[n - 2] } else { k[i + 1] };
        0.5 * (next - prev)
    }));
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
/// which also expresses the straight continuation outside `[0, n − 1]`. The samples are
/// grouped in runs of one segment, so that evaluation is a vector loop per run.
struct Basis {
    /// `(segment, first sample, end sample)`.
    runs: Vec<(usize, usize, usize)>,
    w: [Vec<f64>; 4],
}

impl Basis {
    fn new(n: usize, s: &[f64]) -> Basis {
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        let mut w: [Vec<f64>; 4] = Default::default();
        let last = (n - 1) as f64;
        for (i, &sv) in s.iter().enumerate() {
            let (sg, wi) = if sv < 0.0 {
                (0, [1.0, sv, 0.0, 0.0])
            } else if sv > last {
                (n - 2, [0.0, 0.0, 1.0, sv - last])
            } else {
                let sg = (sv as usize).min(n - 2); // sv ≥ 0: truncation is the floor
                let t = sv - sg as f64;
                let (t2, t3) = (t * t, t * t * t);
                (sg, [2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2])
            };
            match runs.last_mut() {
                Some(r) if r.0 == sg => r.2 = i + 1,
                _ => runs.push((sg, i, i + 1)),
            }
            for c in 0..4 {
                w[c].push(wi[c]);
            }
        }
        Basis { runs, w }
    }

    /// Samples the cubic through knots `k` with tangents `m` into `out`.
    #[inline(always)]
    fn eval(&self, k: &[f64], m: &[f64], out: &mut Vec<f64>) {
        // The runs tile `0..len`, so every sample is written below: a buffer of the right
        // length (the scratch of the previous line) is not filled first.
        let len = self.w[0].len();
        if out.len() != len {
            out.clear();
            out.resize(len, 0.0);
        }
        for &(sg, start, end) in &self.runs {
            let (k0, m0, k1, m1) = (k[sg], m[sg], k[sg + 1], m[sg + 1]);
            let (w0, w1, w2, w3) = (
                &self.w[0][start..end],
                &self.w[1][start..end],
                &self.w[2][start..end],
                &self.w[3][start..end],
            );
            for (i, o) in out[start..end].iter_mut().enumerate() {
                *o = w0[i] * k0 + w1[i] * m0 + w2[i] * k1 + w3[i] * m1;
            }
        }
    }
}

/// Samples the cubic through knots `k` (tangents `m`) at the parameters `s`; straight
/// continuation outside `[0, n − 1]`.
#[cfg(test)]
fn eval_curve(k: &[f64], m: &[f64], s: &[f64], out: &mut Vec<f64>) {
    Basis::new(k.len(), s).eval(k, m, out);
}

/// Running maximum; returns how many samples went backwards.
#[inline(always)]
fn force_monotone(v: &mut [f64]) -> usize {
    // The usual case, already monotone, with a vectorisable test instead of the loop's serial
    // dependency (if no sample is below its predecessor the loop changes nothing).
    if !v.windows(2).fold(false, |any, p| any | (p[1] < p[0])) {
        return 0;
    }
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

/// Scratch buffers of one line map and its resampling.
#[derive(Default)]
struct LineScratch {
    xd: Vec<f64>,
    md: Vec<f64>,
    qs: Vec<u32>,
    taps: Taps,
    /// What is a warp's own when the maps of two warps with the same destination are made
    /// at once (one warp uses the first).
    warp: [WarpScratch; 2],
}

/// The part of [`LineScratch`] that is one warp's own: its source samples and tangents, the
/// slopes, the edges, and a tile of column maps.
#[derive(Default)]
struct WarpScratch {
    xs: Vec<f64>,
    ms: Vec<f64>,
    slopes: Vec<f64>,
    bounds: Vec<f64>,
    cols: Vec<f64>,
}

/// One output line's map: the source positions of its pixel edges `k − ½`, `k = 0..=npix`
/// (centre coordinates) into `sc.warp[0].bounds`, from knots `ks → kd` (a cubic in the curve
/// index). Returns how many samples of the destination curve had to be forced monotone.
#[inline(always)]
fn line_map(
    ks: &[f64],
    kd: &[f64],
    npix: usize,
    basis: &Basis,
    spline: GridSpline,
    sc: &mut LineScratch,
) -> usize {
    line_maps([ks], kd, npix, basis, spline, sc)
}

/// [`line_map`] of `N ≤ 2` warps onto the same destination knots `kd` (into
/// `sc.warp[i].bounds`): the destination curve, its repair and the segment of every edge are
/// found once; each value is the one of [`line_map`] of its warp alone.
#[inline(always)]
fn line_maps<const N: usize>(
    ks: [&[f64]; N],
    kd: &[f64],
    npix: usize,
    basis: &Basis,
    spline: GridSpline,
    sc: &mut LineScratch,
) -> usize {
    tangents_into(kd, spline, &mut sc.md);
    basis.eval(kd, &sc.md, &mut sc.xd);
    let bad = force_monotone(&mut sc.xd);
    let mut it = sc.warp.iter_mut();
    let ws: [&mut WarpScratch; N] = std::array::from_fn(|_| it.next().expect("N ≤ 2 warps"));
    let parts = ws.map(|w| {
        let WarpScratch { xs, ms, slopes, bounds, .. } = w;
        (xs, ms, slopes, bounds)
    });
    let parts = {
        let mut i = 0;
        parts.map(|(xs, ms, slopes, bounds)| {
            tangents_into(ks[i], spline, ms);
            basis.eval(ks[i], ms, xs);
            i += 1;
            (&xs[..], slopes, bounds)
        })
    };
    interp_edges_n(npix, &sc.xd, parts, &mut sc.qs);
    bad
}

/// Pass 1 on one scanline: its map, then its resampling; returns the forced samples.
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one call per scanline")]
fn pass1_row_body(
    kernels: Isa,
    ks: &[f64],
    kd: &[f64],
    basis: &Basis,
    spline: GridSpline,
    wmin: f64,
    src: &[[f32; 4]],
    next: &[[f32; 4]],
    out: &mut [[f32; 4]],
    sc: &mut LineScratch,
) -> usize {
    let bad = line_map(ks, kd, out.len(), basis, spline, sc);
    scan::resample_line(kernels, src, next, &sc.warp[0].bounds, wmin, &mut sc.taps, out);
    bad
}

isa_dispatch! {
    /// [`pass1_row_body`] compiled for `isa` (`kernels` is `isa` again, for the hand-written
    /// kernels).
    fn pass1_row(
        kernels: Isa,
        ks: &[f64],
        kd: &[f64],
        basis: &Basis,
        spline: GridSpline,
        wmin: f64,
        src: &[[f32; 4]],
        next: &[[f32; 4]],
        out: &mut [[f32; 4]],
        sc: &mut LineScratch
    ) -> usize = pass1_row_body
}

/// Columns per tile of pass 2's maps.
const TILE: usize = 32;

/// Pass 2's column maps of one warp on a `w × h` image: edge `k − ½` (`k = 0..=h`) of every
/// column, row by row (`w` values per row, in groups of [`EDGE_ROWS`] rows: allocations small
/// enough to be reused from one frame to the next instead of fresh pages). Output row `k`
/// reads at most the intermediate rows `need[k][0] ..= need[k][1]`. The rows of group `g`
/// start at `offs[g]`, on a cache line, so that the tiles' non-temporal stores write whole
/// lines.
struct ColumnMaps {
    groups: Vec<Vec<f64>>,
    offs: Vec<usize>,
    w: usize,
    need: Vec<[u32; 2]>,
    /// The most intermediate rows alive at once when they are produced in order for output
    /// rows taken in order: `max_k (max_{k' ≤ k} need[k'][1] − need[k][0] + 1)`.
    live: usize,
    /// Samples of the destination curves forced monotone.
    bad: usize,
}

/// Rows of [`ColumnMaps`] per allocation.
const EDGE_ROWS: usize = 16;

impl ColumnMaps {
    /// The edges `k − ½` of every column.
    #[inline(always)]
    fn row(&self, k: usize) -> &[f64] {
        let g = k / EDGE_ROWS;
        &self.groups[g][self.offs[g] + (k % EDGE_ROWS) * self.w..][..self.w]
    }
}

/// The rows of [`ColumnMaps`] being written, by several threads (each its own columns).
struct EdgeWriter {
    ptrs: Vec<*mut f64>,
    w: usize,
    rows: usize,
}

// SAFETY: the threads write disjoint columns (see `EdgeWriter::put`).
unsafe impl Sync for EdgeWriter {}

impl EdgeWriter {
    /// Writes `v` at the columns `x0 .. x0 + v.len()` of edge row `k`, with non-temporal
    /// stores where aligned (the maps are read back only after the whole pass: this saves
    /// reading every line before writing it). The writer calls [`scan::store_fence`] before
    /// its task ends.
    ///
    /// # Safety
    /// No other thread writes these columns.
    #[inline(always)]
    unsafe fn put(&self, k: usize, x0: usize, v: &[f64]) {
        assert!(k < self.rows && x0 + v.len() <= self.w, "edge inside the maps");
        // SAFETY: group k / EDGE_ROWS has capacity for its rows of w values (see `prepare`),
        // and the piece is in bounds (asserted); exclusive by the caller's contract.
        let dst = unsafe { self.ptrs[k / EDGE_ROWS].add((k % EDGE_ROWS) * self.w + x0) };
        // SAFETY: as above.
        unsafe { scan::stream_store(dst, v) };
    }

    /// Writes the tile of the `tw = TILE` columns `x0 ..` whose edge `k` of column `dx` is
    /// `cols[dx · hp + k]`, for the edges `0 .. 8 · ⌊hp / 8⌋`: blocks of 8 columns × 8 edges
    /// transposed in registers, each row piece of 8 values one store (non-temporal where it
    /// starts a cache line). Returns the first edge not written.
    ///
    /// # Safety
    /// The CPU has AVX-512 F; no other thread writes these columns.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
    unsafe fn put_tile_avx512(&self, cols: &[f64], hp: usize, x0: usize) -> usize {
        use std::arch::x86_64::{
            __m512d, _mm512_loadu_pd, _mm512_permutex2var_pd, _mm512_setr_epi64, _mm512_storeu_pd,
            _mm512_stream_pd, _mm512_unpackhi_pd, _mm512_unpacklo_pd,
        };
        assert!(cols.len() >= TILE * hp && x0 + TILE <= self.w, "a whole tile");
        let blocks = hp / 8;
        let (lo2, hi2) = (
            _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13),
            _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15),
        );
        let (lo4, hi4) = (
            _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11),
            _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15),
        );
        for b in 0..blocks {
            for dx0 in (0..TILE).step_by(8) {
                // v[c] = edges 8b .. 8b + 8 of column dx0 + c.
                let v: [__m512d; 8] = std::array::from_fn(|c| {
                    let piece = &cols[(dx0 + c) * hp + 8 * b..][..8];
                    // SAFETY: 8 readable f64.
                    unsafe { _mm512_loadu_pd(piece.as_ptr()) }
                });
                let t: [__m512d; 8] = std::array::from_fn(|i| {
                    let (a, c) = (v[2 * (i / 2)], v[2 * (i / 2) + 1]);
                    if i % 2 == 0 { _mm512_unpacklo_pd(a, c) } else { _mm512_unpackhi_pd(a, c) }
                });
                // t[2p] = (v[2p][e], v[2p+1][e]) for even e, t[2p+1] for odd e.
                let q = |a: __m512d, c: __m512d, idx| _mm512_permutex2var_pd(a, idx, c);
                let s = [
                    q(t[0], t[2], lo2), // edges 0, 4 of columns 0..4
                    q(t[0], t[2], hi2), // 2, 6
                    q(t[1], t[3], lo2), // 1, 5
                    q(t[1], t[3], hi2), // 3, 7
                    q(t[4], t[6], lo2), // the same of columns 4..8
                    q(t[4], t[6], hi2),
                    q(t[5], t[7], lo2),
                    q(t[5], t[7], hi2),
                ];
                let r = [
                    q(s[0], s[4], lo4), // edge 0 of the 8 columns
                    q(s[2], s[6], lo4), // 1
                    q(s[1], s[5], lo4), // 2
                    q(s[3], s[7], lo4), // 3
                    q(s[0], s[4], hi4), // 4
                    q(s[2], s[6], hi4), // 5
                    q(s[1], s[5], hi4), // 6
                    q(s[3], s[7], hi4), // 7
                ];
                for (e, row) in r.into_iter().enumerate() {
                    let k = 8 * b + e;
                    assert!(k < self.rows, "edge inside the maps");
                    // SAFETY: group k / EDGE_ROWS has capacity for its rows of w values, and
                    // x0 + dx0 + 8 ≤ x0 + TILE ≤ w (asserted); exclusive by the caller's
                    // contract.
                    let dst = unsafe {
                        self.ptrs[k / EDGE_ROWS].add((k % EDGE_ROWS) * self.w + x0 + dx0)
                    };
                    if (dst as usize).is_multiple_of(64) {
                        // SAFETY: as above; 64-byte aligned.
                        unsafe { _mm512_stream_pd(dst, row) };
                    } else {
                        // SAFETY: as above.
                        unsafe { _mm512_storeu_pd(dst, row) };
                    }
                }
            }
        }
        8 * blocks
    }
}

/// A superset of the rows that output pixel `[lo, hi]` of a column of `n` rows reads, both in
/// [`resample_px`] and in the three-tap kernel (whose taps `j, j + 1, j + 2` may have zero
/// weight but are read): the window lies in `[min − ½, max + ½]` (`wmin ≤ 1`), so its first
/// tap is at least `⌊min⌋` and its last at most `⌊max⌋ + 3`; one row of slack on each side
/// absorbs the rounding of the window's ends (an overflow to infinity clamps both ends to the
/// same side, or spans the column). A NaN or an infinite edge gives the whole column.
#[inline(always)]
fn rows_read(lo: f64, hi: f64, n: usize) -> [u32; 2] {
    let top = (n - 1) as f64;
    if !(lo.is_finite() && hi.is_finite()) {
        return [0, top as u32];
    }
    let first = (lo.min(hi).floor() - 1.0).max(0.0).min(top);
    let last = (lo.max(hi).floor() + 4.0).max(0.0).min(top);
    [first as u32, last as u32]
}

/// Pass 2's maps of the columns `x0 .. x0 + tw` (`tw ≤ TILE`) of a `w × h` image, of `N ≤ 2`
/// warps onto the same destination (knots `ya[i]` → `yd`), into `out[i]`. Returns, per warp,
/// the forced samples and the rows each output row of these columns reads.
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one call per tile")]
fn column_tile_body<const N: usize>(
    kernels: Isa,
    ya: [&[Vec<f64>]; N],
    yd: &[Vec<f64>],
    x0: usize,
    w: usize,
    basis: &Basis,
    h: usize,
    spline: GridSpline,
    out: [&EdgeWriter; N],
    sc: &mut LineScratch,
) -> [(usize, Vec<[u32; 2]>); N] {
    let tw = TILE.min(w - x0);
    let mut bad = 0;
    let hp = h + 1;
    // Per warp and edge: the smallest and largest value over the columns, and a sum of
    // `v · 0` that is NaN if some value is not finite (element-wise over the edges, so that it
    // vectorises; an output row's range is `rows_read` of its two edges' extremes, as
    // `rows_read` is monotone).
    let mut mn = [(); N].map(|_| vec![f64::INFINITY; hp]);
    let mut mx = [(); N].map(|_| vec![f64::NEG_INFINITY; hp]);
    let mut fin = [(); N].map(|_| vec![0.0f64; hp]);
    // The columns' maps one after the other, then transposed into the tile (a scatter of
    // every value to its row costs far more).
    let mut cols: [Vec<f64>; N] = std::array::from_fn(|i| std::mem::take(&mut sc.warp[i].cols));
    for c in &mut cols {
        c.resize(tw * hp, 0.0);
    }
    for dx in 0..tw {
        let ks: [&[f64]; N] = std::array::from_fn(|i| &ya[i][x0 + dx][..]);
        bad += line_maps(ks, &yd[x0 + dx], h, basis, spline, sc);
        for i in 0..N {
            let col = &mut cols[i][dx * hp..][..hp];
            col.copy_from_slice(&sc.warp[i].bounds[..hp]);
            let (mn, mx, fin) = (&mut mn[i][..hp], &mut mx[i][..hp], &mut fin[i][..hp]);
            for k in 0..hp {
                let v = col[k];
                // A NaN leaves the extremes as they are and makes `fin` NaN.
                mn[k] = if v < mn[k] { v } else { mn[k] };
                mx[k] = if v > mx[k] { v } else { mx[k] };
                fin[k] += v * 0.0;
            }
        }
    }
    let mut row = [0.0f64; TILE];
    for i in 0..N {
        let mut first = 0;
        #[cfg(target_arch = "x86_64")]
        if kernels == Isa::Avx512 && tw == TILE {
            // SAFETY: `Isa::Avx512` only comes from `Isa::detect` and `Isa::available`, which
            // checked the features; this tile is the only one with these columns.
            first = unsafe { out[i].put_tile_avx512(&cols[i], hp, x0) };
        }
        let _ = kernels;
        for k in first..hp {
            for (dx, v) in row[..tw].iter_mut().enumerate() {
                *v = cols[i][dx * hp + k];
            }
            // SAFETY: this tile is the only one with the columns x0 .. x0 + tw.
            unsafe { out[i].put(k, x0, &row[..tw]) };
        }
    }
    scan::store_fence();
    for (i, c) in cols.into_iter().enumerate() {
        sc.warp[i].cols = c;
    }
    std::array::from_fn(|i| {
        let (mn, mx, fin) = (&mn[i], &mx[i], &fin[i]);
        let need = (0..h)
            .map(|k| {
                if (fin[k] + fin[k + 1]).is_nan() {
                    rows_read(f64::NAN, 0.0, h)
                } else {
                    rows_read(mn[k].min(mn[k + 1]), mx[k].max(mx[k + 1]), h)
                }
            })
            .collect();
        (bad, need)
    })
}

isa_dispatch! {
    /// [`column_tile_body`] compiled for `isa` (`kernels` is `isa` again, for the
    /// hand-written kernels).
    fn column_tile<const N: usize>(
        kernels: Isa,
        ya: [&[Vec<f64>]; N],
        yd: &[Vec<f64>],
        x0: usize,
        w: usize,
        basis: &Basis,
        h: usize,
        spline: GridSpline,
        out: [&EdgeWriter; N],
        sc: &mut LineScratch
    ) -> [(usize, Vec<[u32; 2]>); N] = column_tile_body
}

/// Pass 2 for output row `k` of a `w × h` image: every pixel averages its column of the
/// intermediate image (row `j` at ring row `j & mask`) over its mapped rows `[lo, hi]`.
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one call per row")]
fn pass2_row_body(
    kernels: Isa,
    lo: &[f64],
    hi: &[f64],
    w: usize,
    h: usize,
    ring: &[[f32; 4]],
    mask: usize,
    wmin: f64,
    taps: &mut Taps,
    out: &mut [[f32; 4]],
) {
    // In pieces whose taps stay in L1.
    const PIECE: usize = 512;
    for (c, o) in out[..w].chunks_mut(PIECE).enumerate() {
        let (x0, len) = (c * PIECE, o.len());
        let (lo, hi) = (&lo[x0..x0 + len], &hi[x0..x0 + len]);
        scan::resample_columns(kernels, ring, w, h, x0, mask, lo, hi, wmin, taps, o);
    }
}

isa_dispatch! {
    /// [`pass2_row_body`] compiled for `isa` (`kernels` is `isa` again, for the hand-written
    /// kernels).
    fn pass2_row(
        kernels: Isa,
        lo: &[f64],
        hi: &[f64],
        w: usize,
        h: usize,
        ring: &[[f32; 4]],
        mask: usize,
        wmin: f64,
        taps: &mut Taps,
        out: &mut [[f32; 4]]
    ) -> () = pass2_row_body
}

isa_dispatch! {
    /// [`blend_row_body`] compiled for `isa`.
    fn blend_row_isa(
        o: &mut [[f32; 4]],
        b: &[[f32; 4]],
        alpha: &[f32],
        space: crate::dissolve::BlendSpace
    ) -> () = blend_row_body
}

/// One warp ready to run on a `w × h` image: its curve intercepts and pass 2's maps.
struct Prepared {
    plan: Plan,
    maps: ColumnMaps,
    w: usize,
    h: usize,
    wmin: f64,
    spline: GridSpline,
}

impl Prepared {
    /// The repairs made, with `bad1` samples of the scanline maps forced monotone.
    fn issues(&self, bad1: usize) -> Vec<GridIssue> {
        let mut issues = self.plan.issues1.clone();
        if bad1 > 0 {
            issues.push(GridIssue { what: "pass-1 scanline map", samples: bad1 });
        }
        issues.extend(self.plan.issues2.iter().cloned());
        if self.maps.bad > 0 {
            issues.push(GridIssue { what: "pass-2 column map", samples: self.maps.bad });
        }
        issues
    }
}

/// The output rows `rows` of one warp, in order. The intermediate rows they read are
/// produced (pass 1) on demand, in order, into a ring that holds the last `mask + 1` of
/// them, at least [`ColumnMaps::live`]: pass 2 finds every row it reads there, and the ring
/// stays in the cache instead of a whole intermediate image going through memory.
struct RowStream<'a> {
    p: &'a Prepared,
    src: &'a [[f32; 4]],
    ring: Vec<[f32; 4]>,
    mask: usize,
    /// The first and the next intermediate row produced.
    first: usize,
    next: usize,
    /// The rows whose forced samples this stream counts (once per row whatever the split).
    owned: std::ops::Range<usize>,
    bad: usize,
    sc: LineScratch,
}

impl<'a> RowStream<'a> {
    fn new(p: &'a Prepared, src: &'a [[f32; 4]], rows: std::ops::Range<usize>) -> RowStream<'a> {
        let first = p.maps.need[rows.clone()].iter().map(|r| r[0] as usize).min().unwrap_or(0);
        let slots = p.maps.live.next_power_of_two();
        let (n, mask) = if slots >= p.h { (p.h, usize::MAX) } else { (slots, slots - 1) };
        RowStream {
            p,
            src,
            ring: vec![[0.0; 4]; n * p.w],
            mask,
            first,
            next: first,
            owned: rows,
            bad: 0,
            sc: LineScratch::default(),
        }
    }

    /// Output row `k` (the rows after the previous call's) into `out`.
    #[inline(always)]
    fn row(&mut self, isa: Isa, k: usize, out: &mut [[f32; 4]]) {
        let (p, w) = (self.p, self.p.w);
        let last = p.maps.need[k][1] as usize;
        while self.next <= last {
            let y = self.next;
            let slot = &mut self.ring[(y & self.mask) * w..][..w];
            let (ks, kd) = (&p.plan.xs_src[y], &p.plan.xs_aux[y]);
            let (src, next) = self.src[y * w..].split_at(w);
            let next = &next[..next.len().min(w)];
            let (basis, sc) = (&p.plan.basis_row, &mut self.sc);
            let bad = pass1_row(isa, isa, ks, kd, basis, p.spline, p.wmin, src, next, slot, sc);
            if self.owned.contains(&y) {
                self.bad += bad;
            }
            self.next += 1;
        }
        let taps = &mut self.sc.taps;
        let (lo, hi) = (p.maps.row(k), p.maps.row(k + 1));
        pass2_row(isa, isa, lo, hi, w, p.h, &self.ring, self.mask, p.wmin, taps, out);
    }

    /// The forced samples of the owned rows' scanline maps (those not produced here are
    /// counted now).
    fn finish(mut self) -> usize {
        let p = self.p;
        for y in self.owned.clone() {
            if y < self.first || y >= self.next {
                let kd = &p.plan.xs_aux[y];
                tangents_into(kd, p.spline, &mut self.sc.md);
                p.plan.basis_row.eval(kd, &self.sc.md, &mut self.sc.xd);
                self.bad += force_monotone(&mut self.sc.xd);
            }
        }
        self.bad
    }
}

/// The rows of an output image being written, by several threads (each its own rows).
struct RowWriter {
    ptr: *mut [f32; 4],
    w: usize,
    h: usize,
}

// SAFETY: the threads write disjoint rows (see `RowWriter::put`).
unsafe impl Sync for RowWriter {}

impl RowWriter {
    /// Writes row `k` (`w` pixels), with non-temporal stores where aligned; the writer calls
    /// [`scan::store_fence`] before its task ends.
    ///
    /// # Safety
    /// No other thread writes row `k`.
    #[inline(always)]
    unsafe fn put(&self, isa: Isa, k: usize, row: &[[f32; 4]]) {
        assert!(k < self.h && row.len() == self.w, "row inside the image");
        // SAFETY: the allocation holds w · h pixels (see `stream`) and the row is in bounds
        // (asserted); exclusive by the caller's contract.
        let dst = unsafe { self.ptr.add(k * self.w) };
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx512 {
            // SAFETY: as above; `Isa::Avx512` only comes from `Isa::detect` and
            // `Isa::available`, which checked the features.
            unsafe { scan::stream_store_px_avx512(dst, row) };
            return;
        }
        let _ = isa;
        // SAFETY: as above.
        unsafe { scan::stream_store_px(dst, row) };
    }
}

/// Runs the prepared warps `parts` (one, or two blended by `blend`: the cross-dissolve at
/// `t` with the second warp as B), in bands of rows (one per thread, so that few
/// intermediate rows are produced twice); every value is independent of the split. Returns
/// the `w × h` output and every part's forced scanline samples.
///
/// Each output row is made in a row buffer that stays in the cache and then written once
/// into the output, which is neither zero-filled first nor read: the output is the only
/// write of the frame that goes to memory, and it goes there once.
fn stream(
    isa: Isa,
    parts: &[(&Prepared, &[[f32; 4]])],
    blend: Option<(&Dissolve, f64)>,
) -> (Vec<[f32; 4]>, Vec<usize>) {
    let (w, h) = (parts[0].0.w, parts[0].0.h);
    let live = parts.iter().map(|p| p.0.maps.live).max().unwrap_or(1);
    let bands = rayon::current_num_threads().min(h / (4 * live).max(1)).max(1);
    let rows = h.div_ceil(bands);
    let mut out: Vec<[f32; 4]> = Vec::with_capacity(w * h);
    let writer = RowWriter { ptr: out.as_mut_ptr(), w, h };
    let per_band: Vec<Vec<usize>> = (0..h.div_ceil(rows))
        .into_par_iter()
        .map(|c| {
            let k0 = c * rows;
            let k1 = (k0 + rows).min(h);
            let mut st: Vec<RowStream<'_>> =
                parts.iter().map(|&(p, src)| RowStream::new(p, src, k0..k1)).collect();
            let (mut orow, mut buf) = (vec![[0.0f32; 4]; w], vec![[0.0f32; 4]; w]);
            let mut alpha = vec![0.0f32; w];
            for k in k0..k1 {
                st[0].row(isa, k, &mut orow);
                if let (Some(sb), Some((d, t))) = (st.get_mut(1), blend) {
                    sb.row(isa, k, &mut buf);
                    d.alpha_span(t, k, 0, w, &mut alpha);
                    blend_row_isa(isa, &mut orow, &buf, &alpha, d.space);
                }
                // SAFETY: the bands are disjoint, so row k is this task's alone.
                unsafe { writer.put(isa, k, &orow) };
            }
            scan::store_fence();
            st.into_iter().map(RowStream::finish).collect()
        })
        .collect();
    // SAFETY: the capacity is w · h; the bands cover the rows 0..h and each wrote every
    // pixel of its rows (and fenced its non-temporal stores before its task ended, which
    // `collect` waited for): all w · h pixels are initialised ([f32; 4], nothing to drop).
    unsafe { out.set_len(w * h) };
    let bad = (0..parts.len()).map(|i| per_band.iter().map(|v| v[i]).sum()).collect();
    (out, bad)
}

/// The curve intercepts of one warp on a `w × h` image.
struct Plan {
    xs_src: Vec<Vec<f64>>,
    xs_aux: Vec<Vec<f64>>,
    ya: Vec<Vec<f64>>,
    yd: Vec<Vec<f64>>,
    basis_row: Basis,
    basis_col: Basis,
    /// Repairs of the pass-1 and of the pass-2 curve families.
    issues1: Vec<GridIssue>,
    issues2: Vec<GridIssue>,
}

/// Values past the `npix + 1` edges that [`interp_edges`] may write in its output (scratch).
const EDGE_PAD: usize = EDGE_CHUNK;

/// Edges written at once by a segment of [`interp_edges`].
const EDGE_CHUNK: usize = 4;

/// [`interp_sorted`] at the pixel edges `k − ½`, `k = 0..=npix`, into `out[..=npix]` (`out` is
/// scratch of `npix + 1 + EDGE_PAD` values): [`interp_edges_n`] of one line.
#[cfg(test)]
fn interp_edges(
    npix: usize,
    xp: &[f64],
    fp: &[f64],
    slopes: &mut Vec<f64>,
    qs: &mut Vec<u32>,
    out: &mut Vec<f64>,
) {
    interp_edges_n(npix, xp, [(fp, slopes, out)], qs);
}

/// [`interp_sorted`] at the pixel edges `k − ½`, `k = 0..=npix`, of `N` lines with the same
/// `xp` (non-decreasing: forced monotone) and values `fp`: for each line `(fp, slopes, out)`,
/// into `out[..=npix]` (`out` is scratch of `npix + 1 + EDGE_PAD` values), with the slope of
/// every segment computed once (the same quotient, so the same values).
///
/// Without a search: sample `j` belongs to the first edge at or after it, `K_j` (computed in a
/// vector loop), so the edges `K_j ≤ k < K_{j+1}` are those whose largest sample `xp[j] ≤ x` is
/// `j` (the segment the search of `interp_sorted` finds); edges before `K₀` and from
/// `K_{n−1}` on are the clamped ends. Each segment writes its edges [`EDGE_CHUNK`] at a time
/// (a vector store), from `K_j` on; the next segment overwrites what lies past `K_{j+1}`, so
/// the segments are written in order. The segments depend on `xp` alone: they are found once
/// for all the lines. A `K` that is not monotone (a NaN sample) or a line longer than 2³⁰ px
/// takes [`interp_sorted`] itself.
#[inline(always)]
fn interp_edges_n<const N: usize>(
    npix: usize,
    xp: &[f64],
    lines: [(&[f64], &mut Vec<f64>, &mut Vec<f64>); N],
    qs: &mut Vec<u32>,
) {
    let n = xp.len();
    let len = npix + 1;
    let mut lines = lines;
    for (fp, slopes, out) in &mut lines {
        // A buffer of the right length (the previous line's) is overwritten, not filled first.
        if out.len() != len + EDGE_PAD {
            out.clear();
            out.resize(len + EDGE_PAD, 0.0);
        }
        // Flat segments (0/0) are never used: a segment j is used only when
        // xp[j] ≤ x < xp[j+1].
        if slopes.len() != n - 1 {
            slopes.clear();
            slopes.resize(n - 1, 0.0);
        }
        let (x0, x1, f0, f1) = (&xp[..n - 1], &xp[1..], &fp[..n - 1], &fp[1..n]);
        for (j, sj) in slopes.iter_mut().enumerate() {
            *sj = (f1[j] - f0[j]) / (x1[j] - x0[j]);
        }
    }
    let by_search = |lines: &mut [(&[f64], &mut Vec<f64>, &mut Vec<f64>); N]| {
        for (fp, _, out) in lines {
            out.clear();
            interp_sorted((0..len).map(|k| k as f64 - 0.5), xp, fp, out);
            out.resize(len + EDGE_PAD, 0.0);
        }
    };
    if npix > 1 << 30 {
        by_search(&mut lines);
        return;
    }
    // K = the smallest integer k with k − ½ ≥ x. With x clamped to [−1, npix + 1] (a NaN to
    // −1), q = ⌊fl(x + 2½)⌋ − 2 is K or K − 1 (the sum rounds by less than 1, never past the
    // integer K + 2 ≥ x + 2½); one comparison fixes it. K ∈ [0, npix + 2], in i32
    // (1.5 ≤ xc + 2.5 ≤ npix + 3.5 < 2³¹), which vectorises.
    if qs.len() != n {
        qs.clear();
        qs.resize(n, 0);
    }
    let top = npix as f64 + 1.0;
    let hi = npix as i32 + 2;
    for (q, &x) in qs.iter_mut().zip(xp) {
        let xc = x.max(-1.0).min(top);
        // SAFETY: 1.5 ≤ xc + 2.5 ≤ npix + 3.5 < 2³¹.
        let q0 = unsafe { (xc + 2.5).to_int_unchecked::<i32>() } - 2;
        *q = (q0 + i32::from((q0 as f64 - 0.5) < xc)).max(0).min(hi) as u32;
    }
    let qs = &qs[..n];
    if qs.windows(2).fold(false, |any, q| any | (q[1] < q[0])) {
        by_search(&mut lines);
        return;
    }
    let k_first = (qs[0] as usize).min(len);
    let k_last = (qs[n - 1] as usize).min(len);
    for (fp, _, out) in &mut lines {
        out[..k_first].fill(fp[0]);
    }
    let x0 = &xp[..n - 1];
    for j in 0..n - 1 {
        let start = qs[j] as usize;
        if start >= len {
            break;
        }
        let end = (qs[j + 1] as usize).min(len);
        let xj = x0[j];
        let mut k = start;
        loop {
            let base = k as f64 - 0.5;
            for (fp, slopes, out) in &mut lines {
                let (fj, sj) = (fp[j], slopes[j]);
                // k < len: inside the padded buffer.
                let o: &mut [f64; EDGE_CHUNK] =
                    (&mut out[k..k + EDGE_CHUNK]).try_into().expect("chunk of EDGE_CHUNK");
                for (l, ol) in o.iter_mut().enumerate() {
                    let x = base + l as f64;
                    *ol = if xj == x { fj } else { sj * (x - xj) + fj };
                }
            }
            k += EDGE_CHUNK;
            if k >= end {
                break;
            }
        }
    }
    for (fp, _, out) in &mut lines {
        out[k_last..len].fill(fp[n - 1]);
    }
}

/// Pixel `j` (of `n`) of a line stored with a stride, at `px[base + (j & mask) · stride]`
/// (`mask` is `usize::MAX`, or one less than the rows of a ring buffer).
#[derive(Clone, Copy)]
pub(crate) struct Strided<'a> {
    pub(crate) px: &'a [[f32; 4]],
    pub(crate) base: usize,
    pub(crate) stride: usize,
    pub(crate) n: usize,
    pub(crate) mask: usize,
}

impl Strided<'_> {
    #[inline(always)]
    fn get(&self, j: usize) -> &[f32; 4] {
        &self.px[self.base + (j & self.mask) * self.stride]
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

/// How far outside the line a window may reach (beyond that it is clamped).
pub(crate) const BIG: f64 = 4096.0;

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
        self.warp_with(img, Isa::detect())
    }

    /// [`GridWarp::warp`] with the kernels compiled for `isa` (every `isa` gives the same
    /// bits).
    pub(crate) fn warp_with(&self, img: &Raster, isa: Isa) -> (Raster, Vec<GridIssue>) {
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
            let (out, issues) = w.warp_with(&t, isa);
            return (transpose(&out), issues);
        }
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w == 0 || h == 0 {
            return (img.clone(), Vec::new());
        }
        let p = self.prepare(w, h, isa);
        let (out_px, bad) = stream(isa, &[(&p, img.pixels())], None);
        let issues = p.issues(bad[0]);
        let out = Raster::from_pixels(w as u32, h as u32, out_px).expect("same size as the input");
        (out, issues)
    }

    /// The curve families of both passes and their intercepts on a `w × h` image.
    fn plan(&self, w: usize, h: usize) -> Plan {
        let (nx, ny) = (self.src.nx, self.src.ny);
        let half = 0.5;
        let sp = |g: &Grid, i: usize, j: usize| g.at(i, j) - DVec2::splat(half);
        let (mut issues1, mut issues2) = (Vec::new(), Vec::new());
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
            &mut issues1,
        );
        let fa = family(
            nx,
            ny,
            |c, k| (sp(&self.dst, k, c).x, sp(&self.src, k, c).y),
            &s_col,
            o,
            "auxiliary columns",
            &mut issues1,
        );
        let s_row = dense_params(nx, o.density);
        // Pass 2: the horizontal curves (rows) of Aux and D crossed by every column.
        let fa2 = family(
            ny,
            nx,
            |c, k| (sp(&self.src, c, k).y, sp(&self.dst, c, k).x),
            &s_row,
            o,
            "auxiliary rows",
            &mut issues2,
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
            &mut issues2,
        );
        Plan {
            xs_src: fs.intercepts(h),
            xs_aux: fa.intercepts(h),
            ya: fa2.intercepts(w),
            yd: fd.intercepts(w),
            basis_row: Basis::new(nx, &s_row),
            basis_col: Basis::new(ny, &s_col),
            issues1,
            issues2,
        }
    }

    /// The intercepts and pass 2's maps of this warp on a `w × h` image (rows first, the
    /// grids differ).
    fn prepare(&self, w: usize, h: usize, isa: Isa) -> Prepared {
        let [p] = GridWarp::prepare_all([self], w, h, isa);
        p
    }

    /// [`GridWarp::prepare`] of `N` (1 or 2) warps with the same destination grid and options
    /// (a morph's two warps onto the in-between grid): the destination curves of pass 2's
    /// maps are sampled once for both. Every value is the one of each warp prepared alone.
    fn prepare_all<const N: usize>(
        warps: [&GridWarp; N],
        w: usize,
        h: usize,
        isa: Isa,
    ) -> [Prepared; N] {
        assert!(
            (1..=2).contains(&N)
                && warps.iter().all(|g| g.dst == warps[0].dst && g.options == warps[0].options),
            "one or two warps onto the same grid"
        );
        let plans = warps.map(|g| g.plan(w, h));
        let o = &warps[0].options;
        let wmin = if o.filter == CoverageFilter::Linear { 1.0 } else { 0.0 };
        let hp = h + 1;
        let lens: Vec<usize> =
            (0..hp.div_ceil(EDGE_ROWS)).map(|g| EDGE_ROWS.min(hp - g * EDGE_ROWS) * w).collect();
        // Each group starts its rows on a cache line (a few values of padding first).
        let mut groups: [Vec<Vec<f64>>; N] = [(); N].map(|_| {
            lens.iter()
                .map(|&n| {
                    let mut g: Vec<f64> = Vec::with_capacity(n + 8);
                    let off = g.as_ptr().align_offset(64);
                    g.resize(if off < 8 { off } else { 0 }, 0.0);
                    g
                })
                .collect()
        });
        let offs: [Vec<usize>; N] =
            std::array::from_fn(|i| groups[i].iter().map(Vec::len).collect());
        let writers: Vec<EdgeWriter> = groups
            .iter_mut()
            .map(|gs| EdgeWriter {
                // SAFETY: the padding (≤ 7 values) is inside the allocation of n + 8 values.
                ptrs: gs.iter_mut().map(|g| unsafe { g.as_mut_ptr().add(g.len()) }).collect(),
                w,
                rows: hp,
            })
            .collect();
        let tiles: Vec<[(usize, Vec<[u32; 2]>); N]> = (0..w.div_ceil(TILE))
            .into_par_iter()
            .map_init(LineScratch::default, |sc, t| {
                let (yd, basis) = (&plans[0].yd, &plans[0].basis_col);
                let ya: [&[Vec<f64>]; N] = std::array::from_fn(|i| &plans[i].ya[..]);
                let out: [&EdgeWriter; N] = std::array::from_fn(|i| &writers[i]);
                column_tile(isa, isa, ya, yd, t * TILE, w, basis, h, o.spline, out, sc)
            })
            .collect();
        drop(writers);
        for gs in &mut groups {
            for (g, &n) in gs.iter_mut().zip(&lens) {
                // SAFETY: the capacity is at least off + n (off ≤ 7 the padding, initialised);
                // the tiles cover the columns 0..w, and each wrote every edge row of its
                // columns: the n values after the padding are initialised (f64, nothing to
                // drop).
                unsafe { g.set_len(g.len() + n) };
            }
        }
        let mut groups = groups.into_iter();
        let mut offs = offs.into_iter();
        let mut plans = plans.into_iter();
        std::array::from_fn(|i| {
            let mut need = vec![[u32::MAX, 0]; h];
            let mut bad = 0;
            for tile in &tiles {
                let (b, rows) = &tile[i];
                bad += b;
                for (n, r) in need.iter_mut().zip(rows) {
                    *n = [n[0].min(r[0]), n[1].max(r[1])];
                }
            }
            let (mut top, mut live) = (0usize, 1usize);
            for r in &need {
                top = top.max(r[1] as usize);
                live = live.max(top + 1 - r[0] as usize);
            }
            let groups = groups.next().expect("N groups");
            let offs = offs.next().expect("N offsets");
            let maps = ColumnMaps { groups, offs, w, need, live, bad };
            let plan = plans.next().expect("N plans");
            Prepared { plan, maps, w, h, wmin, spline: o.spline }
        })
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
        if let Some(m) = &self.dissolve.map
            && (m.width(), m.height()) != (a.width(), a.height())
        {
            return Err(MorphError::Dissolve(crate::DissolveError::MapSize {
                map: (m.width(), m.height()),
                image: (a.width(), a.height()),
            }));
        }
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
        let (w, h) = (a.width() as usize, a.height() as usize);
        let plain = |g: &GridWarp| g.src == g.dst || g.options.transposed;
        if plain(&wa) || plain(&wb) || w == 0 || h == 0 {
            let ((ia, mut issues), (ib, ib_issues)) = rayon::join(|| wa.warp(a), || wb.warp(b));
            issues.extend(ib_issues);
            return Ok(GridFrame { image: blend_images(ia, &ib, &self.dissolve, t), issues });
        }
        // Both warps row by row, each output row of B blended straight into A's: the same
        // pixels as `blend_images(warp A, warp B)` without either warped image in memory.
        let isa = Isa::detect();
        let [pa, pb] = GridWarp::prepare_all([&wa, &wb], w, h, isa);
        let parts = [(&pa, a.pixels()), (&pb, b.pixels())];
        let (out, bad) = stream(isa, &parts, Some((&self.dissolve, t)));
        let mut issues = pa.issues(bad[0]);
        issues.extend(pb.issues(bad[1]));
        let image = Raster::from_pixels(w as u32, h as u32, out).expect("same size as the input");
        Ok(GridFrame { image, issues })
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
    fn edge_interpolation_gives_the_bits_of_the_sorted_search() {
        // Monotone samples with ties, flat runs, knots exactly on edges (k − ½), and ranges
        // starting before and ending after the line.
        let mut st = 5u64;
        let mut r = move || {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (st >> 11) as f64 / (1u64 << 53) as f64
        };
        // Dense samples, sparse ones (gaps of many edges between samples, more than a chunk
        // of writes), and one line with a NaN sample (taken by the search itself).
        let cases: [(usize, f64, f64, bool); 7] = [
            (40, -3.0, 50.0, false),
            (40, 5.5, 20.0, false),
            (17, -80.0, 30.0, false),
            (9, 2.0, 1e-9, false),
            (600, -10.0, 700.0, false),
            (300, 40.0, 5000.0, false),
            (40, -3.0, 50.0, true),
        ];
        // One scratch for all the cases, as a warp reuses it line after line.
        let (mut slopes, mut qs, mut got) = (Vec::new(), Vec::new(), Vec::new());
        for (npix, start, span, nan) in cases {
            let n = 61;
            let mut xp: Vec<f64> = Vec::with_capacity(n);
            let mut x = start;
            for i in 0..n {
                match i % 9 {
                    0 => {}                           // tie with the previous sample
                    4 => x = (x + 0.5).floor() + 0.5, // on an edge
                    _ => x += span / n as f64 * 2.0 * r(),
                }
                xp.push(x);
            }
            if nan {
                xp[n / 2] = f64::NAN;
            }
            let fp: Vec<f64> = (0..n).map(|i| i as f64 * 0.7 - 3.0 + r()).collect();
            let mut want = Vec::new();
            interp_sorted((0..=npix).map(|k| k as f64 - 0.5), &xp, &fp, &mut want);
            interp_edges(npix, &xp, &fp, &mut slopes, &mut qs, &mut got);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got[..=npix]), bits(&want), "npix {npix} start {start}");
            // Two lines on the same samples at once (the maps of a morph's two warps).
            let fp2: Vec<f64> = fp.iter().map(|v| 2.5 - 1.3 * v + r()).collect();
            let mut want2 = Vec::new();
            interp_sorted((0..=npix).map(|k| k as f64 - 0.5), &xp, &fp2, &mut want2);
            let (mut s1, mut s2, mut g1, mut g2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            interp_edges_n(npix, &xp, [(&fp, &mut s1, &mut g1), (&fp2, &mut s2, &mut g2)], &mut qs);
            assert_eq!(bits(&g1[..=npix]), bits(&want), "pair, npix {npix} start {start}");
            assert_eq!(bits(&g2[..=npix]), bits(&want2), "pair, npix {npix} start {start}");
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        // Folds, minification (windows over 2 px), magnification, box and linear filters, both
        // pass orders, an odd width (a partial tile).
        let (w, h) = (71u32, 45u32);
        let img = ramp(w, h);
        let g = Grid::regular(5, 4, w, h).unwrap();
        let mut rows: Vec<Vec<DVec2>> =
            (0..4).map(|i| (0..5).map(|j| g.at(i, j)).collect()).collect();
        rows[1][1] += DVec2::new(9.0, 6.0);
        rows[1][2].x = rows[1][3].x + 3.0;
        rows[2][3] += DVec2::new(-12.0, -7.0);
        let d = Grid::new(&rows).unwrap();
        for filter in [CoverageFilter::Linear, CoverageFilter::Box] {
            for transposed in [false, true] {
                let opts = GridOptions { filter, transposed, ..GridOptions::DEFAULT };
                let warp = GridWarp::new(&g, &d, &opts).unwrap();
                let (want, want_issues) = warp.warp_with(&img, Isa::Portable);
                assert!(!want_issues.is_empty());
                for isa in Isa::available() {
                    let (got, issues) = warp.warp_with(&img, isa);
                    let bits = |r: &Raster| {
                        r.pixels().iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&got), bits(&want), "{isa:?} {filter:?} {transposed}");
                    assert_eq!(issues, want_issues);
                }
            }
        }
    }

    /// The two passes by their definition: every pixel of a whole intermediate image by
    /// `resample_px`, then every pixel of the output.
    fn two_pass_by_definition(warp: &GridWarp, img: &Raster) -> Vec<[f32; 4]> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let plan = warp.plan(w, h);
        let o = &warp.options;
        let wmin = if o.filter == CoverageFilter::Linear { 1.0 } else { 0.0 };
        let mut sc = LineScratch::default();
        let mut mid = vec![[0.0f32; 4]; w * h];
        for y in 0..h {
            line_map(&plan.xs_src[y], &plan.xs_aux[y], w, &plan.basis_row, o.spline, &mut sc);
            let b = &sc.warp[0].bounds;
            let px = &img.pixels()[y * w..(y + 1) * w];
            let line = Strided { px, base: 0, stride: 1, n: w, mask: usize::MAX };
            for k in 0..w {
                mid[y * w + k] = resample_px(line, b[k], b[k + 1], wmin);
            }
        }
        let mut out = vec![[0.0f32; 4]; w * h];
        for x in 0..w {
            line_map(&plan.ya[x], &plan.yd[x], h, &plan.basis_col, o.spline, &mut sc);
            let b = &sc.warp[0].bounds;
            let col = Strided { px: &mid, base: x, stride: w, n: h, mask: usize::MAX };
            for k in 0..h {
                out[k * w + x] = resample_px(col, b[k], b[k + 1], wmin);
            }
        }
        out
    }

    #[test]
    fn streamed_passes_give_the_bits_of_the_two_passes_by_definition() {
        // A tall image: large vertical moves (a ring far smaller than the image, wrapping many
        // times), a fold, strong minification (windows over 2 px) and magnification; several
        // bands of rows at 2 and 3 threads.
        let (w, h) = (37u32, 420u32);
        let img = Raster::from_pixels(
            w,
            h,
            (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32, (i / w) as f32);
                    [(0.37 * x).sin(), (0.11 * y).cos(), 0.002 * y, 1.0 - 0.001 * x]
                })
                .collect(),
        )
        .unwrap();
        let g = Grid::regular(4, 8, w, h).unwrap();
        let mut rows: Vec<Vec<DVec2>> =
            (0..8).map(|i| (0..4).map(|j| g.at(i, j)).collect()).collect();
        rows[2][1] += DVec2::new(3.0, 41.0);
        rows[3][2] += DVec2::new(-4.0, -35.0);
        rows[5][1].y = rows[6][1].y + 8.0; // a fold
        rows[6][2] += DVec2::new(2.0, 20.0);
        let d = Grid::new(&rows).unwrap();
        let mut shrunk: Vec<Vec<DVec2>> =
            (0..8).map(|i| (0..4).map(|j| g.at(i, j)).collect()).collect();
        for (i, r) in shrunk.iter_mut().enumerate() {
            for p in r.iter_mut() {
                p.y = 0.25 * p.y + 0.1 * (i * i) as f64; // minified 4×, then magnified
            }
        }
        let s = Grid::new(&shrunk).unwrap();
        for (src, dst) in [(&g, &d), (&d, &g), (&g, &s), (&s, &g)] {
            for filter in [CoverageFilter::Linear, CoverageFilter::Box] {
                let warp = GridWarp::new(src, dst, &GridOptions { filter, ..GridOptions::DEFAULT })
                    .unwrap();
                let p = warp.prepare(w as usize, h as usize, Isa::detect());
                assert!(p.maps.live < h as usize / 4, "ring of {} rows", p.maps.live);
                let want = two_pass_by_definition(&warp, &img);
                let (one, issues) = warp.warp(&img);
                let bits =
                    |v: &[[f32; 4]]| v.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>();
                assert_eq!(bits(one.pixels()), bits(&want), "{filter:?}");
                for n in [2, 3] {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
                    let (got, got_issues) = pool.install(|| warp.warp(&img));
                    assert_eq!(bits(got.pixels()), bits(&want), "{filter:?} {n} threads");
                    assert_eq!(got_issues, issues);
                }
            }
        }
    }

    #[test]
    fn rows_read_covers_every_row_a_pixel_reads() {
        // A column whose rows outside `rows_read` are NaN gives the bits of the clean column
        // (a NaN read, even with a zero weight, would show), in the kernel and in
        // `resample_px`.
        let n = 40usize;
        let clean: Vec<[f32; 4]> = (0..n).map(|j| [j as f32, 1.0, 0.5 * j as f32, 1.0]).collect();
        let mut st = 11u64;
        let mut r = move || {
            st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (st >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pairs: Vec<(f64, f64)> = vec![
            (-1e7, -1e7 + 0.5),
            (1e7, 1e7 + 3.0),
            (-0.5, -0.5),
            (39.5, 39.5),
            (5.0, 5.0),
            (7.5, 7.5),
            (3.0, 2.0),
            (-3.0, 60.0),
            (f64::NEG_INFINITY, 2.0),
            (2.0, f64::INFINITY),
            (f64::NAN, 3.0),
        ];
        for _ in 0..400 {
            let a = -4.0 + 48.0 * r();
            let len = match (r() * 4.0) as u32 {
                0 => 0.0,
                1 => 0.3 * r(),
                2 => 2.5 * r(),
                _ => 12.0 * r(),
            };
            pairs.push(if r() < 0.2 { (a + len, a) } else { (a, a + len) });
            pairs.push(((a * 2.0).round() / 2.0, (a * 2.0).round() / 2.0 + len.round()));
        }
        for wmin in [1.0, 0.0] {
            for &(lo, hi) in &pairs {
                let [first, last] = rows_read(lo, hi, n);
                let poisoned: Vec<[f32; 4]> = (0..n)
                    .map(|j| {
                        if (first as usize..=last as usize).contains(&j) {
                            clean[j]
                        } else {
                            [f32::NAN; 4]
                        }
                    })
                    .collect();
                let at = |px: &[[f32; 4]]| {
                    let col = Strided { px, base: 0, stride: 1, n, mask: usize::MAX };
                    resample_px(col, lo, hi, wmin)
                };
                let want = at(&clean).map(f32::to_bits);
                assert_eq!(at(&poisoned).map(f32::to_bits), want, "[{lo}, {hi}] {wmin}");
                let mut out = [[0.0f32; 4]];
                let t = &mut Taps::default();
                scan::resample_columns(
                    Isa::detect(),
                    &poisoned,
                    1,
                    n,
                    0,
                    usize::MAX,
                    &[lo],
                    &[hi],
                    wmin,
                    t,
                    &mut out,
                );
                assert_eq!(out[0].map(f32::to_bits), want, "kernel [{lo}, {hi}] {wmin}");
            }
        }
    }

    #[test]
    fn fused_frame_gives_the_bits_of_two_warps_and_a_blend() {
        let (w, h) = (67u32, 41u32);
        let a = ramp(w, h);
        let b = Raster::from_pixels(
            w,
            h,
            a.pixels().iter().map(|p| [1.0 - p[1], p[0], 0.25, 0.5 + 0.5 * p[0]]).collect(),
        )
        .unwrap();
        let ga = Grid::regular(4, 5, w, h).unwrap();
        let mut rows: Vec<Vec<DVec2>> =
            (0..5).map(|i| (0..4).map(|j| ga.at(i, j)).collect()).collect();
        rows[2][1] += DVec2::new(4.0, -3.0);
        rows[1][2] += DVec2::new(-2.0, 5.0);
        let gb = Grid::new(&rows).unwrap();
        let delay = Raster::from_pixels(
            w,
            h,
            (0..w * h).map(|i| [(i % w) as f32 / w as f32, 0.0, 0.0, 1.0]).collect(),
        )
        .unwrap();
        let mut m = GridMorph::new(ga, gb);
        for with_map in [false, true] {
            if with_map {
                m.dissolve.map = Some(crate::DissolveMap::from_grey(&delay, 0.4).unwrap());
            }
            for t in [0.3, 0.7] {
                let f = m.frame(&a, &b, t).unwrap();
                let mid = Grid::lerp(&m.a, &m.b, m.warp_curve.eval(t)).unwrap();
                let (wa, mut issues) = GridWarp::new(&m.a, &mid, &m.options).unwrap().warp(&a);
                let (wb, ib) = GridWarp::new(&m.b, &mid, &m.options).unwrap().warp(&b);
                issues.extend(ib);
                let want = blend_images(wa, &wb, &m.dissolve, t);
                let bits = |r: &Raster| {
                    r.pixels().iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>()
                };
                assert_eq!(bits(&f.image), bits(&want), "t {t} map {with_map}");
                assert_eq!(f.issues, issues);
            }
        }
        // A map of another size is refused, not a panic.
        let small = Raster::from_pixels(3, 2, vec![[0.5, 0.0, 0.0, 1.0]; 6]).unwrap();
        m.dissolve.map = Some(crate::DissolveMap::from_grey(&small, 0.4).unwrap());
        let e = m.frame(&a, &b, 0.5).unwrap_err();
        assert!(e.to_string().contains("3×2"), "{e}");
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
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2, mask: usize::MAX }, -0.5, 1.5)
                [0],
            4.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2, mask: usize::MAX }, -2.5, -0.5)
                [0],
            2.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2, mask: usize::MAX }, 0.0, 1.0)
                [0],
            2.0,
            1e-6
        );
        assert_close!(
            integrate(Strided { px: &src, base: 0, stride: 1, n: 2, mask: usize::MAX }, 1.0, 3.0)
                [0],
            6.0,
            1e-6
        );
    }
}
