//! Two-dimensional grid deformation (Burtnyk, Foldes & Wein, *Hunger*, 1974; §4.3.2,
//! Figs. 4.10–4.12): bilinear interpolation in the cell of a distorted grid.

use std::fmt;

use geom::DVec2;

/// Errors of the 2D grid.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// Fewer than 2 points along an axis.
    Resolution {
        /// 0 for x, 1 for y.
        axis: usize,
        /// The count given.
        got: usize,
    },
    /// A spacing that is not positive and finite.
    Spacing {
        /// 0 for x, 1 for y.
        axis: usize,
    },
    /// The number of grid points does not match the resolution.
    PointCount {
        /// `nx · ny`.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// A grid point or vertex is NaN or infinite.
    NonFinite {
        /// `"grid point"` or `"vertex"`.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// Output length differs from the bound vertices.
    Length {
        /// Bound vertices.
        expected: usize,
        /// Given.
        got: usize,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::Resolution { axis, got } => {
                write!(f, "grid resolution[{axis}] is {got}: need at least 2 points per axis")
            }
            GridError::Spacing { axis } => {
                write!(f, "grid spacing[{axis}] must be positive and finite")
            }
            GridError::PointCount { expected, got } => {
                write!(f, "grid has {got} points, the resolution needs {expected}")
            }
            GridError::NonFinite { what, index } => write!(f, "{what} {index} is not finite"),
            GridError::Length { expected, got } => {
                write!(f, "output has {got} entries, the binding has {expected} vertices")
            }
        }
    }
}

impl std::error::Error for GridError {}

/// A grid of `nx × ny` points (x fastest), initially at `origin + (i·sx, j·sy)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid2 {
    origin: DVec2,
    spacing: DVec2,
    res: [usize; 2],
    /// Current (possibly distorted) positions, x fastest.
    pub points: Vec<DVec2>,
}

impl Grid2 {
    /// The undistorted grid.
    pub fn new(origin: DVec2, spacing: DVec2, resolution: [usize; 2]) -> Result<Self, GridError> {
        for a in 0..2 {
            if resolution[a] < 2 {
                return Err(GridError::Resolution { axis: a, got: resolution[a] });
            }
            if !(spacing[a] > 0.0 && spacing[a].is_finite()) {
                return Err(GridError::Spacing { axis: a });
            }
        }
        if !origin.is_finite() {
            return Err(GridError::NonFinite { what: "grid origin", index: 0 });
        }
        let points = (0..resolution[0] * resolution[1])
            .map(|n| {
                origin
                    + DVec2::new((n % resolution[0]) as f64, (n / resolution[0]) as f64) * spacing
            })
            .collect();
        Ok(Grid2 { origin, spacing, res: resolution, points })
    }

    /// Points per axis.
    pub fn resolution(&self) -> [usize; 2] {
        self.res
    }

    /// Point `(i, j)`.
    pub fn point(&self, i: usize, j: usize) -> DVec2 {
        self.points[i + self.res[0] * j]
    }

    /// Sets point `(i, j)`.
    pub fn set_point(&mut self, i: usize, j: usize, p: DVec2) {
        let n = i + self.res[0] * j;
        self.points[n] = p;
    }

    /// Local grid coordinates `((x − x₀)/sx, (y − y₀)/sy)` of a point of the undistorted grid:
    /// vertex A (25.6, 14.7) of Fig. 4.10 has local coordinates (5.6, 2.7).
    pub fn local(&self, p: DVec2) -> DVec2 {
        (p - self.origin) / self.spacing
    }
}

/// The cell and bilinear interpolants of each bound vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid2Binding {
    res: [usize; 2],
    cells: Vec<(u32, u32, f64, f64)>,
}

/// The bilinear weights of Eq. 4.2 for cell interpolants `(u, v)`, in the order
/// `P00, P01, P10, P11` (first index along x):
/// ```text
/// P = (1−u)(1−v) P00 + (1−u) v P01 + u (1−v) P10 + u v P11
/// ```
/// **Erratum**: the printed Eq. 4.2 swaps the weights; for vertex A (u = 0.6, v = 0.7) they are
/// 0.12, 0.28, 0.18, 0.42, not 0.42, 0.18, 0.28, 0.12 (the chapter's own derivation below it,
/// and a Blender 9×4×1 linear lattice, give the corrected form).
///
/// ```
/// let w = deform::bilinear_weights(0.6, 0.7);
/// let expect = [0.12, 0.28, 0.18, 0.42];
/// for k in 0..4 { assert!((w[k] - expect[k]).abs() < 1e-15); }
/// ```
pub fn bilinear_weights(u: f64, v: f64) -> [f64; 4] {
    [(1.0 - u) * (1.0 - v), (1.0 - u) * v, u * (1.0 - v), u * v]
}

impl Grid2Binding {
    /// Registers each vertex in the undistorted grid: cell `(⌊x⌋, ⌊y⌋)` of its local
    /// coordinates and the interpolants `u, v`. Vertices outside use the border cell (their
    /// interpolants leave `[0, 1]`, so the border cells' bilinear maps are extrapolated).
    pub fn new(vertices: &[DVec2], grid: &Grid2) -> Result<Self, GridError> {
        let [nx, ny] = grid.res;
        let mut cells = Vec::with_capacity(vertices.len());
        for (index, p) in vertices.iter().enumerate() {
            if !p.is_finite() {
                return Err(GridError::NonFinite { what: "vertex", index });
            }
            let l = grid.local(*p);
            let ci = l.x.floor().clamp(0.0, (nx - 2) as f64);
            let cj = l.y.floor().clamp(0.0, (ny - 2) as f64);
            cells.push((ci as u32, cj as u32, l.x - ci, l.y - cj));
        }
        Ok(Grid2Binding { res: grid.res, cells })
    }

    /// The cell `(i, j)` and interpolants `(u, v)` of vertex `n`.
    pub fn cell(&self, n: usize) -> (usize, usize, f64, f64) {
        let (i, j, u, v) = self.cells[n];
        (i as usize, j as usize, u, v)
    }

    /// Relocates every vertex in the distorted grid by Eq. 4.2 (corrected).
    pub fn apply(&self, grid: &Grid2, out: &mut [DVec2]) -> Result<(), GridError> {
        if grid.res != self.res {
            return Err(GridError::PointCount {
                expected: self.res[0] * self.res[1],
                got: grid.points.len(),
            });
        }
        if out.len() != self.cells.len() {
            return Err(GridError::Length { expected: self.cells.len(), got: out.len() });
        }
        if let Some(index) = grid.points.iter().position(|p| !p.is_finite()) {
            return Err(GridError::NonFinite { what: "grid point", index });
        }
        for (o, &(i, j, u, v)) in out.iter_mut().zip(&self.cells) {
            let (i, j) = (i as usize, j as usize);
            let w = bilinear_weights(u, v);
            *o = grid.point(i, j) * w[0]
                + grid.point(i, j + 1) * w[1]
                + grid.point(i + 1, j) * w[2]
                + grid.point(i + 1, j + 1) * w[3];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn fig_4_10() -> Grid2 {
        Grid2::new(DVec2::new(20.0, 12.0), DVec2::ONE, [9, 4]).unwrap()
    }

    #[test]
    fn grid_chapter_example_vertex_a() {
        let g = fig_4_10();
        let a = DVec2::new(25.6, 14.7);
        assert_close!(g.local(a).to_array(), [5.6, 2.7], 1e-12);
        let b = Grid2Binding::new(&[a], &g).unwrap();
        let (i, j, u, v) = b.cell(0);
        assert_eq!((i, j), (5, 2));
        assert_close!([u, v], [0.6, 0.7], 1e-12);
        // Distort the cell and check the corrected Eq. 4.2 by hand.
        let mut d = g.clone();
        d.set_point(5, 2, DVec2::new(25.0, 12.5));
        d.set_point(6, 3, DVec2::new(26.5, 15.5));
        let mut out = [DVec2::ZERO];
        b.apply(&d, &mut out).unwrap();
        let e = DVec2::new(25.0, 12.5) * 0.12
            + DVec2::new(25.0, 15.0) * 0.28
            + DVec2::new(26.0, 14.0) * 0.18
            + DVec2::new(26.5, 15.5) * 0.42;
        assert_close!(out[0].to_array(), e.to_array(), 1e-12);
    }

    #[test]
    fn grid_identity_and_affine_reproduction() {
        let g = fig_4_10();
        let pts: Vec<DVec2> = (0..100)
            .map(|k| DVec2::new(19.0 + (k as f64 * 0.37) % 11.0, 11.0 + (k as f64 * 0.53) % 5.0))
            .collect();
        let b = Grid2Binding::new(&pts, &g).unwrap();
        let mut out = vec![DVec2::ZERO; pts.len()];
        b.apply(&g, &mut out).unwrap();
        for (o, p) in out.iter().zip(&pts) {
            assert_close!(o.to_array(), p.to_array(), 1e-12);
        }
        let m = geom::DAffine2::from_cols_array(&[1.1, 0.2, -0.3, 0.9, 4.0, -2.0]);
        let mut d = g.clone();
        d.points.iter_mut().for_each(|p| *p = m.transform_point2(*p));
        b.apply(&d, &mut out).unwrap();
        for (o, p) in out.iter().zip(&pts) {
            assert_close!(o.to_array(), m.transform_point2(*p).to_array(), 1e-11);
        }
    }

    #[test]
    fn grid_errors() {
        assert_eq!(
            Grid2::new(DVec2::ZERO, DVec2::ONE, [1, 3]).unwrap_err().to_string(),
            "grid resolution[0] is 1: need at least 2 points per axis"
        );
        assert!(Grid2::new(DVec2::ZERO, DVec2::new(1.0, 0.0), [2, 3]).is_err());
    }
}
