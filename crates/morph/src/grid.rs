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
//! Pass 1 runs per scanline: its map (the inverted curves at the pixel edges, found by
//! counting samples per edge instead of searching), then the taps and weights of all its
//! pixels at once (`scan`), then the three-tap sums; it writes the intermediate image in
//! tiles of 32 columns (non-temporal stores). Pass 2 runs per tile: the maps of its 32
//! columns into an L2-sized buffer, then its rows in order, reading the tile contiguously.
//! In a morph, B's pass 2 blends its rows straight into the warped A. Every value is the
//! one of the per-pixel formulas (`resample_px`, `interp_sorted`, `blend_px`): the unit
//! tests compare bits, for every instruction set of the CPU.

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
    xs: Vec<f64>,
    xd: Vec<f64>,
    ms: Vec<f64>,
    md: Vec<f64>,
    bounds: Vec<f64>,
    slopes: Vec<f64>,
    qs: Vec<u32>,
    tile: Vec<f64>,
    chunk: Vec<[f32; 4]>,
    alpha: Vec<f32>,
    taps: Taps,
}

/// One output line's map: the source positions of its pixel edges `k − ½`, `k = 0..=npix`
/// (centre coordinates) into `sc.bounds`, from knots `ks → kd` (a cubic in the curve index).
/// Returns how many samples of the destination curve had to be forced monotone.
#[inline(always)]
fn line_map(
    ks: &[f64],
    kd: &[f64],
    npix: usize,
    basis: &Basis,
    spline: GridSpline,
    sc: &mut LineScratch,
) -> usize {
    tangents_into(ks, spline, &mut sc.ms);
    tangents_into(kd, spline, &mut sc.md);
    basis.eval(ks, &sc.ms, &mut sc.xs);
    basis.eval(kd, &sc.md, &mut sc.xd);
    let bad = force_monotone(&mut sc.xd);
    interp_edges(npix, &sc.xd, &sc.xs, &mut sc.slopes, &mut sc.qs, &mut sc.bounds);
    bad
}

/// Pass 1 on one scanline: its map, then its resampling; returns the forced samples.
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one call per scanline")]
fn pass1_row_body(
    ks: &[f64],
    kd: &[f64],
    basis: &Basis,
    spline: GridSpline,
    wmin: f64,
    src: &[[f32; 4]],
    out: &mut [[f32; 4]],
    sc: &mut LineScratch,
) -> usize {
    let bad = line_map(ks, kd, out.len(), basis, spline, sc);
    scan::resample_line(src, &sc.bounds, wmin, &mut sc.taps, out);
    bad
}

isa_dispatch! {
    /// [`pass1_row_body`] compiled for `isa`.
    fn pass1_row(
        ks: &[f64],
        kd: &[f64],
        basis: &Basis,
        spline: GridSpline,
        wmin: f64,
        src: &[[f32; 4]],
        out: &mut [[f32; 4]],
        sc: &mut LineScratch
    ) -> usize = pass1_row_body
}

/// Columns per tile of pass 2 (and of the tiled intermediate image).
const TILE: usize = 32;

/// A buffer written in disjoint pieces by several threads.
struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _buf: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: the threads take disjoint pieces (see `Shared::piece`).
unsafe impl<T: Send> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    fn new(buf: &'a mut [T]) -> Shared<'a, T> {
        Shared { ptr: buf.as_mut_ptr(), len: buf.len(), _buf: std::marker::PhantomData }
    }

    /// Elements `start .. start + len`.
    ///
    /// # Safety
    /// No other reference to these elements may be alive: pass 1 writes one row of every
    /// tile per scanline, pass 2 one row of its own tile's columns at a time.
    #[inline(always)]
    #[allow(clippy::mut_from_ref, reason = "disjoint pieces of one buffer")]
    unsafe fn piece(&self, start: usize, len: usize) -> &mut [T] {
        assert!(start <= self.len && len <= self.len - start, "piece inside the buffer");
        // SAFETY: in bounds (asserted); exclusive by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
    }
}

/// Where pass 2 puts its output rows.
enum Sink<'a> {
    /// Into the row-major `w`-wide image.
    Store(&'a Shared<'a, [f32; 4]>),
    /// Blended into the row-major image (which holds the warped A): the cross-dissolve at
    /// `t` with this warp's pixels as B.
    Blend {
        /// Warped A, then the frame.
        out: &'a Shared<'a, [f32; 4]>,
        /// The dissolve.
        dissolve: &'a Dissolve,
        /// The time.
        t: f64,
    },
}

impl Sink<'_> {
    /// Asks the cache for the pixels `x0 .. x0 + len` of row `k` that a blend will read (the
    /// warped A, written long before: pass 2 walks it down a column tile, a page per row,
    /// which the hardware prefetchers do not follow).
    #[inline(always)]
    fn prefetch(&self, k: usize, x0: usize, w: usize, len: usize) {
        #[cfg(target_arch = "x86_64")]
        if let Sink::Blend { out, .. } = self {
            let start = k * w + x0;
            if start + len <= out.len {
                for i in (0..len).step_by(4) {
                    // SAFETY: the address is inside the buffer; a prefetch reads nothing.
                    unsafe {
                        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                            out.ptr.add(start + i).cast::<i8>(),
                        );
                    }
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (k, x0, w, len);
    }

    /// Takes the pixels `x0 .. x0 + px.len()` of output row `k` (`w` wide).
    ///
    /// # Safety
    /// As [`Shared::piece`]: no other thread touches these pixels meanwhile.
    #[inline(always)]
    unsafe fn put(&self, k: usize, x0: usize, w: usize, px: &[[f32; 4]], alpha: &mut [f32]) {
        match self {
            Sink::Store(out) => {
                // SAFETY: forwarded from the caller.
                scan::stream_copy(unsafe { out.piece(k * w + x0, px.len()) }, px);
            }
            Sink::Blend { out, dissolve, t } => {
                let alpha = &mut alpha[..px.len()];
                dissolve.alpha_span(*t, k, x0, w, alpha);
                // SAFETY: forwarded from the caller.
                let o = unsafe { out.piece(k * w + x0, px.len()) };
                blend_row_body(o, px, alpha, dissolve.space);
            }
        }
    }
}

/// Pass 2 on the columns `x0 .. x0 + tw` (`tw ≤ TILE`) of a `w × h` image: their maps into
/// a tile `e[k · TILE + x − x0]`, `k = 0..=h`, then the output rows of the block, each
/// averaging `block` (this tile of the intermediate image, `h` rows of `TILE` pixels) over
/// its mapped rows, to `sink`. Returns the forced samples.
#[inline(always)]
#[allow(clippy::too_many_arguments, reason = "one call per tile")]
fn pass2_tile_body(
    ya: &[Vec<f64>],
    yd: &[Vec<f64>],
    x0: usize,
    w: usize,
    block: &[[f32; 4]],
    basis: &Basis,
    spline: GridSpline,
    wmin: f64,
    sink: &Sink<'_>,
    sc: &mut LineScratch,
) -> usize {
    let h = block.len() / TILE;
    let tw = TILE.min(w - x0);
    let mut bad = 0;
    // Every value read below is written first (rows 0..=h of columns 0..tw).
    if sc.tile.len() < (h + 1) * TILE {
        sc.tile.resize((h + 1) * TILE, 0.0);
    }
    for dx in 0..tw {
        bad += line_map(&ya[x0 + dx], &yd[x0 + dx], h, basis, spline, sc);
        for (row, v) in sc.tile.chunks_exact_mut(TILE).zip(&sc.bounds[..=h]) {
            row[dx] = *v;
        }
    }
    sc.chunk.resize(TILE, [0.0; 4]);
    sc.alpha.resize(TILE, 0.0);
    for k in 0..h {
        let e = &sc.tile[k * TILE..(k + 2) * TILE];
        let (lo, hi) = (&e[..tw], &e[TILE..TILE + tw]);
        let chunk = &mut sc.chunk[..tw];
        scan::resample_columns(block, TILE, h, 0, lo, hi, wmin, &mut sc.taps, chunk);
        sink.prefetch(k + 6, x0, w, tw);
        // SAFETY: this tile is the only one with columns x0 .. x0 + tw.
        unsafe { sink.put(k, x0, w, chunk, &mut sc.alpha) };
    }
    scan::store_fence();
    bad
}

isa_dispatch! {
    /// [`pass2_tile_body`] compiled for `isa`.
    fn pass2_tile(
        ya: &[Vec<f64>],
        yd: &[Vec<f64>],
        x0: usize,
        w: usize,
        block: &[[f32; 4]],
        basis: &Basis,
        spline: GridSpline,
        wmin: f64,
        sink: &Sink<'_>,
        sc: &mut LineScratch
    ) -> usize = pass2_tile_body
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
const EDGE_CHUNK: usize = 8;

/// [`interp_sorted`] at the pixel edges `k − ½`, `k = 0..=npix`, into `out[..=npix]` (`out` is
/// scratch of `npix + 1 + EDGE_PAD` values), with the slope of every segment computed once
/// (the same quotient, so the same values): `xp` is non-decreasing (forced monotone), the
/// queries increase.
///
/// Without a search: sample `j` belongs to the first edge at or after it, `K_j` (computed in a
/// vector loop), so the edges `K_j ≤ k < K_{j+1}` are those whose largest sample `xp[j] ≤ x` is
/// `j` (the segment the search of `interp_sorted` finds); edges before `K₀` and from
/// `K_{n−1}` on are the clamped ends. Each segment writes its edges [`EDGE_CHUNK`] at a time
/// (a vector store), from `K_j` on; the next segment overwrites what lies past `K_{j+1}`, so
/// the segments are written in order. A `K` that is not monotone (a NaN sample) or a line
/// longer than 2³⁰ px takes [`interp_sorted`] itself.
#[inline(always)]
fn interp_edges(
    npix: usize,
    xp: &[f64],
    fp: &[f64],
    slopes: &mut Vec<f64>,
    qs: &mut Vec<u32>,
    out: &mut Vec<f64>,
) {
    let n = xp.len();
    let len = npix + 1;
    // A buffer of the right length (the previous line's) is overwritten, not filled first.
    if out.len() != len + EDGE_PAD {
        out.clear();
        out.resize(len + EDGE_PAD, 0.0);
    }
    // Flat segments (0/0) are never used: a segment j is used only when xp[j] ≤ x < xp[j+1].
    if slopes.len() != n - 1 {
        slopes.clear();
        slopes.resize(n - 1, 0.0);
    }
    let (x0, x1, f0, f1) = (&xp[..n - 1], &xp[1..], &fp[..n - 1], &fp[1..n]);
    for (j, sj) in slopes.iter_mut().enumerate() {
        *sj = (f1[j] - f0[j]) / (x1[j] - x0[j]);
    }
    let slopes = &slopes[..n - 1];
    if npix > 1 << 30 {
        out.clear();
        interp_sorted((0..len).map(|k| k as f64 - 0.5), xp, fp, out);
        out.resize(len + EDGE_PAD, 0.0);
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
        out.clear();
        interp_sorted((0..len).map(|k| k as f64 - 0.5), xp, fp, out);
        out.resize(len + EDGE_PAD, 0.0);
        return;
    }
    let k_first = (qs[0] as usize).min(len);
    out[..k_first].fill(fp[0]);
    for j in 0..n - 1 {
        let start = qs[j] as usize;
        if start >= len {
            break;
        }
        let end = (qs[j + 1] as usize).min(len);
        let (xj, fj, sj) = (x0[j], f0[j], slopes[j]);
        let mut k = start;
        loop {
            // k < len: inside the padded buffer.
            let o: &mut [f64; EDGE_CHUNK] =
                (&mut out[k..k + EDGE_CHUNK]).try_into().expect("chunk of EDGE_CHUNK");
            let base = k as f64 - 0.5;
            for (l, ol) in o.iter_mut().enumerate() {
                let x = base + l as f64;
                *ol = if xj == x { fj } else { sj * (x - xj) + fj };
            }
            k += EDGE_CHUNK;
            if k >= end {
                break;
            }
        }
    }
    let k_last = (qs[n - 1] as usize).min(len);
    out[k_last..len].fill(fp[n - 1]);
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
        let mut out_px = vec![[0.0f32; 4]; w * h];
        let issues = self.run(img, isa, &mut Vec::new(), &Sink::Store(&Shared::new(&mut out_px)));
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

    /// Both passes on `img` (rows first, the grids differ), pass 2's output rows to `sink`;
    /// `tmp` holds the intermediate image, in tiles of `TILE` columns (`h` rows of `TILE`
    /// pixels each, so that pass 2 reads it in order). Returns the repairs made.
    fn run(
        &self,
        img: &Raster,
        isa: Isa,
        tmp: &mut Vec<[f32; 4]>,
        sink: &Sink<'_>,
    ) -> Vec<GridIssue> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let plan = self.plan(w, h);
        let o = &self.options;
        let wmin = if o.filter == CoverageFilter::Linear { 1.0 } else { 0.0 };
        let ntiles = w.div_ceil(TILE);
        // Every pixel pass 2 reads is written by pass 1 (the columns past `w` of the last
        // tile are neither written nor read): no need to clear a reused buffer.
        // (A new buffer is zeroed fresh pages, not a fill on one thread: `vec!` of zeros.)
        if tmp.len() != ntiles * h * TILE {
            *tmp = vec![[0.0; 4]; ntiles * h * TILE];
        }
        // Pass 1, fused with its maps: one scanline at a time, then into the tiles.
        let bad1: usize = {
            let tiles = Shared::new(tmp);
            img.pixels()
                .par_chunks(w)
                .enumerate()
                .map_init(
                    || (LineScratch::default(), vec![[0.0f32; 4]; w]),
                    |(sc, row), (y, src)| {
                        let (ks, kd) = (&plan.xs_src[y], &plan.xs_aux[y]);
                        let bad =
                            pass1_row(isa, ks, kd, &plan.basis_row, o.spline, wmin, src, row, sc);
                        for (t, px) in row.chunks(TILE).enumerate() {
                            // SAFETY: row y of tile t is written by this scanline only.
                            let piece = unsafe { tiles.piece((t * h + y) * TILE, px.len()) };
                            scan::stream_copy(piece, px);
                        }
                        scan::store_fence();
                        bad
                    },
                )
                .sum()
        };
        // Pass 2, tile by tile: the column maps, then the tile's rows.
        let bad2: usize = tmp
            .par_chunks(h * TILE)
            .enumerate()
            .map_init(LineScratch::default, |sc, (t, block)| {
                let (ya, yd) = (&plan.ya, &plan.yd);
                pass2_tile(
                    isa,
                    ya,
                    yd,
                    t * TILE,
                    w,
                    block,
                    &plan.basis_col,
                    o.spline,
                    wmin,
                    sink,
                    sc,
                )
            })
            .sum();
        let mut issues = plan.issues1;
        if bad1 > 0 {
            issues.push(GridIssue { what: "pass-1 scanline map", samples: bad1 });
        }
        issues.extend(plan.issues2);
        if bad2 > 0 {
            issues.push(GridIssue { what: "pass-2 column map", samples: bad2 });
        }
        issues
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
        // Warp A into the frame, then warp B with its output rows blended straight into it:
        // the same pixels as `blend_images(warp A, warp B)` without B's image in memory, and
        // one intermediate buffer for both.
        let isa = Isa::detect();
        let mut tmp = Vec::new();
        let mut out = vec![[0.0f32; 4]; w * h];
        let mut issues = wa.run(a, isa, &mut tmp, &Sink::Store(&Shared::new(&mut out)));
        let (shared, dissolve) = (Shared::new(&mut out), &self.dissolve);
        issues.extend(wb.run(b, isa, &mut tmp, &Sink::Blend { out: &shared, dissolve, t }));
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
