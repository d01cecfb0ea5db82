//! 3D paths (space curves) for motion along a path: Catmull-Rom (uniform, centripetal,
//! chordal), Kochanek–Bartels (TCB), piecewise cubic Bezier, and uniform cubic B-splines (approximating the control
//! polygon or interpolating given points).
//!
//! Every construction is converted exactly to a chain of cubic Bezier segments, stored in a
//! [`Path3`]. The path parameter is `u ∈ [0, N]` for `N` segments: segment `i` covers
//! `[i, i + 1]` with local parameter `u − i`. This parameter is **not** arc length; see
//! [`ArcLengthTable`](crate::ArcLengthTable) for distance and constant-speed
//! reparameterization.
//!
//! # Interpolation
//! Catmull-Rom and interpolating B-splines pass through every given point (at `u = i`);
//! Bezier paths pass through every third control point; approximating B-splines pass through
//! none in general.
//!
//! # Tangency
//! Catmull-Rom: the Barry–Goldman tangent with knot intervals `|p_{i+1} − p_i|^α`
//! (α = 0, ½, 1), per unit of the local parameter:
//!
//! ```text
//! m_1 = d_1 · ((p1 − p0)/d_0 − (p2 − p0)/(d_0 + d_1) + (p2 − p1)/d_1)
//! ```
//! Open Catmull-Rom ends use the reflected phantom points `2p_0 − p_1` and
//! `2p_{n−1} − p_{n−2}`. Interpolating B-splines use natural ends (zero second derivative).
//!
//! # Continuity
//! Catmull-Rom: C¹ in the knot parameter; in the path parameter `u` uniform Catmull-Rom is
//! C¹ and the others are G¹ (the tangent direction is continuous, its length per unit `u`
//! jumps by the ratio of the knot intervals). B-splines (both kinds): C². Bezier: as the control
//! points make it (C⁰ in general).
//!
//! # Parametrization
//! Uniform per segment. Parent Appendix B.5; Barry & Goldman 1988; Yuksel et al. 2011.

use crate::kernels::{CatmullRomKind, tcb_tangents};
use crate::key::Tcb;
use geom::DVec3;
use std::fmt;

/// Invalid input to a [`Path3`] constructor.
#[derive(Debug, Clone, PartialEq)]
pub enum PathError {
    /// Too few points for this kind of path.
    TooFewPoints {
        /// Points needed.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A piecewise Bezier path needs `3n + 1` control points.
    BezierCount {
        /// Points given.
        got: usize,
    },
    /// `got` per-point parameters were given for `points` points (1 or `points` expected).
    ParameterCount {
        /// Number of points.
        points: usize,
        /// Number of parameters given.
        got: usize,
    },
    /// Point (or parameter) `index` has a NaN or infinite coordinate.
    NonFinite {
        /// Point index.
        index: usize,
    },
    /// Point `index` coincides with point `index − 1` (or, for a closed path, point 0 with the
    /// last point), which leaves a Catmull-Rom knot interval of zero length.
    CoincidentPoints {
        /// Point index.
        index: usize,
    },
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints { needed, got } => {
                write!(f, "path needs at least {needed} points, got {got}")
            }
            Self::BezierCount { got } => {
                write!(f, "piecewise Bezier path needs 3n+1 control points (n ≥ 1), got {got}")
            }
            Self::ParameterCount { points, got } => {
                write!(f, "{got} parameters given for {points} points (expected 1 or {points})")
            }
            Self::NonFinite { index } => write!(f, "point {index}: coordinate is NaN or infinite"),
            Self::CoincidentPoints { index } => {
                write!(f, "point {index}: coincides with the previous point")
            }
        }
    }
}

impl std::error::Error for PathError {}

fn check_finite(points: &[DVec3]) -> Result<(), PathError> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(PathError::NonFinite { index }),
        None => Ok(()),
    }
}

/// A 3D path made of cubic Bezier segments, parameter `u ∈ [0, segment_count()]`.
///
/// ```
/// use inbetween_curves::{CatmullRomKind, Path3};
/// use geom::DVec3;
/// let pts = [DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0), DVec3::new(2.0, 1.0, 0.0)];
/// let path = Path3::catmull_rom(&pts, CatmullRomKind::Centripetal, false)?;
/// assert_eq!(path.segment_count(), 2);
/// assert!((path.eval(1.0) - pts[1]).length() < 1e-15);
/// # Ok::<(), inbetween_curves::PathError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Path3 {
    segments: Vec<[DVec3; 4]>,
    closed: bool,
}

impl Path3 {
    /// A piecewise cubic Bezier path from `3n + 1` control points: segment `i` is
    /// `control[3i ..= 3i + 3]`. It is closed if the last point equals the first.
    pub fn bezier(control: &[DVec3]) -> Result<Self, PathError> {
        check_finite(control)?;
        if control.len() < 4 || !(control.len() - 1).is_multiple_of(3) {
            return Err(PathError::BezierCount { got: control.len() });
        }
        let segments: Vec<[DVec3; 4]> =
            control.windows(4).step_by(3).map(|w| [w[0], w[1], w[2], w[3]]).collect();
        let closed = control[0] == control[control.len() - 1];
        Ok(Self { segments, closed })
    }

    /// The path made of the given Bezier segments (each `[p0, p1, p2, p3]`), without checking
    /// that they join. `closed` only records intent (used by [`is_closed`](Self::is_closed)).
    pub fn from_segments(segments: Vec<[DVec3; 4]>, closed: bool) -> Result<Self, PathError> {
        if segments.is_empty() {
            return Err(PathError::TooFewPoints { needed: 4, got: 0 });
        }
        for (i, s) in segments.iter().enumerate() {
            if let Some(j) = s.iter().position(|p| !p.is_finite()) {
                return Err(PathError::NonFinite { index: 4 * i + j });
            }
        }
        Ok(Self { segments, closed })
    }

    /// A Catmull-Rom path through `points` (at least 2; at least 3 when `closed`), with knot
    /// intervals `|Δp|^α` of `kind`. A closed path adds the segment from the last point back
    /// to the first. Consecutive equal points are rejected.
    pub fn catmull_rom(
        points: &[DVec3],
        kind: CatmullRomKind,
        closed: bool,
    ) -> Result<Self, PathError> {
        check_finite(points)?;
        let n = points.len();
        let needed = if closed { 3 } else { 2 };
        if n < needed {
            return Err(PathError::TooFewPoints { needed, got: n });
        }
        for i in 1..n {
            if points[i] == points[i - 1] {
                return Err(PathError::CoincidentPoints { index: i });
            }
        }
        if closed && points[0] == points[n - 1] {
            return Err(PathError::CoincidentPoints { index: 0 });
        }
        let alpha = kind.alpha();
        let get = |i: isize| -> DVec3 {
            if closed {
                points[i.rem_euclid(n as isize) as usize]
            } else if i < 0 {
                2.0 * points[0] - points[1]
            } else if i as usize >= n {
                2.0 * points[n - 1] - points[n - 2]
            } else {
                points[i as usize]
            }
        };
        let seg_count = if closed { n } else { n - 1 };
        let segments = (0..seg_count as isize)
            .map(|i| {
                let (p0, p1, p2, p3) = (get(i - 1), get(i), get(i + 1), get(i + 2));
                let d = |a: DVec3, b: DVec3| (b - a).length().powf(alpha);
                let (d0, d1, d2) = (d(p0, p1), d(p1, p2), d(p2, p3));
                let m1 = ((p1 - p0) / d0 - (p2 - p0) / (d0 + d1) + (p2 - p1) / d1) * d1;
                let m2 = ((p2 - p1) / d1 - (p3 - p1) / (d1 + d2) + (p3 - p2) / d2) * d1;
                [p1, p1 + m1 / 3.0, p2 - m2 / 3.0, p2]
            })
            .collect();
        Ok(Self { segments, closed })
    }

    /// A Kochanek–Bartels (TCB) path through `points` on uniform knots, with per-point
    /// parameters `tcb` (one per point, or a single entry for all). Tangents are
    /// [`tcb_tangents`](crate::kernels::tcb_tangents) (Kochanek & Bartels 1984, Eq. 8–9); open
    /// ends use the reflected phantom points of [`catmull_rom`](Self::catmull_rom). All
    /// parameters 0 give the uniform Catmull-Rom path.
    pub fn kochanek_bartels(
        points: &[DVec3],
        tcb: &[Tcb],
        closed: bool,
    ) -> Result<Self, PathError> {
        check_finite(points)?;
        let n = points.len();
        let needed = if closed { 3 } else { 2 };
        if n < needed {
            return Err(PathError::TooFewPoints { needed, got: n });
        }
        if tcb.len() != 1 && tcb.len() != n {
            return Err(PathError::ParameterCount { points: n, got: tcb.len() });
        }
        if let Some(index) = tcb
            .iter()
            .position(|p| ![p.tension, p.continuity, p.bias].iter().all(|v| v.is_finite()))
        {
            return Err(PathError::NonFinite { index });
        }
        let get = |i: isize| -> DVec3 {
            if closed {
                points[i.rem_euclid(n as isize) as usize]
            } else if i < 0 {
                2.0 * points[0] - points[1]
            } else if i as usize >= n {
                2.0 * points[n - 1] - points[n - 2]
            } else {
                points[i as usize]
            }
        };
        let param = |i: usize| tcb[if tcb.len() == 1 { 0 } else { i % n }];
        let tangents = |i: usize| {
            let p = param(i);
            let i = i as isize;
            tcb_tangents(get(i - 1), get(i), get(i + 1), p.tension, p.continuity, p.bias)
        };
        let seg_count = if closed { n } else { n - 1 };
        let segments = (0..seg_count)
            .map(|i| {
                let (_, out) = tangents(i);
                let (inc, _) = tangents(if i + 1 == n { 0 } else { i + 1 });
                let (p1, p2) = (get(i as isize), get(i as isize + 1));
                [p1, p1 + out / 3.0, p2 - inc / 3.0, p2]
            })
            .collect();
        Ok(Self { segments, closed })
    }

    /// A uniform cubic B-spline with the given control points (approximating: it does not pass
    /// through them). Open: `n − 3` segments, needs ≥ 4 points; closed (periodic): `n`
    /// segments, needs ≥ 3.
    pub fn bspline(control: &[DVec3], closed: bool) -> Result<Self, PathError> {
        check_finite(control)?;
        let n = control.len();
        let needed = if closed { 3 } else { 4 };
        if n < needed {
            return Err(PathError::TooFewPoints { needed, got: n });
        }
        let seg_count = if closed { n } else { n - 3 };
        let segments = (0..seg_count)
            .map(|i| {
                let p = |j: usize| control[(i + j) % n];
                bspline_to_bezier(p(0), p(1), p(2), p(3))
            })
            .collect();
        Ok(Self { segments, closed })
    }

    /// A C² uniform cubic B-spline through `points` (at `u = i`): the control points are
    /// solved from `(d_{i−1} + 4d_i + d_{i+1})/6 = p_i`, with natural ends (zero second
    /// derivative) when open and periodic when `closed`. Needs ≥ 2 points (≥ 3 closed).
    pub fn bspline_through(points: &[DVec3], closed: bool) -> Result<Self, PathError> {
        check_finite(points)?;
        let n = points.len();
        let needed = if closed { 3 } else { 2 };
        if n < needed {
            return Err(PathError::TooFewPoints { needed, got: n });
        }
        if closed {
            // Periodic: d_{i−1} + 4 d_i + d_{i+1} = 6 p_i (indices mod n).
            let rhs: Vec<DVec3> = points.iter().map(|p| *p * 6.0).collect();
            let d = solve_cyclic_141(&rhs);
            // Segment i of a closed B-spline uses d_i … d_{i+3} and starts at
            // (d_i + 4d_{i+1} + d_{i+2})/6 = p_{i+1}; rotate so that u = i gives p_i.
            let mut rotated = Vec::with_capacity(n);
            rotated.push(d[n - 1]);
            rotated.extend_from_slice(&d[..n - 1]);
            return Self::bspline(&rotated, true);
        }
        // Open, natural: second derivatives M_i of the C² interpolant on unit intervals,
        // M_{i−1} + 4 M_i + M_{i+1} = 6 (p_{i+1} − 2 p_i + p_{i−1}), M_0 = M_{n−1} = 0.
        let mut m = vec![DVec3::ZERO; n];
        if n > 2 {
            let rhs: Vec<DVec3> = (1..n - 1)
                .map(|i| (points[i + 1] - 2.0 * points[i] + points[i - 1]) * 6.0)
                .collect();
            let inner = solve_tridiagonal_141(&rhs);
            m[1..n - 1].copy_from_slice(&inner);
        }
        let segments = (0..n - 1)
            .map(|i| {
                let (p0, p1) = (points[i], points[i + 1]);
                let chord = p1 - p0;
                let m0 = chord - (2.0 * m[i] + m[i + 1]) / 6.0;
                let m1 = chord + (m[i] + 2.0 * m[i + 1]) / 6.0;
                [p0, p0 + m0 / 3.0, p1 - m1 / 3.0, p1]
            })
            .collect();
        Ok(Self { segments, closed })
    }

    /// Number of cubic segments `N` (the parameter runs over `[0, N]`).
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// Bezier control points of segment `i`, or `None` past the end.
    pub fn segment(&self, i: usize) -> Option<&[DVec3; 4]> {
        self.segments.get(i)
    }

    /// All segments.
    pub fn segments(&self) -> &[[DVec3; 4]] {
        &self.segments
    }

    /// Whether the path was built closed.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Segment index and local parameter of `u` (clamped to `[0, N]`; `N` maps to the end of
    /// the last segment; NaN to the start).
    pub fn locate(&self, u: f64) -> (usize, f64) {
        let n = self.segments.len();
        if u.is_nan() || u <= 0.0 {
            return (0, 0.0);
        }
        if u >= n as f64 {
            return (n - 1, 1.0);
        }
        let i = (u.floor() as usize).min(n - 1);
        (i, u - i as f64)
    }

    /// The point at path parameter `u`.
    pub fn eval(&self, u: f64) -> DVec3 {
        let (i, t) = self.locate(u);
        bezier_point(&self.segments[i], t)
    }

    /// The first derivative `dP/du`.
    pub fn deriv(&self, u: f64) -> DVec3 {
        let (i, t) = self.locate(u);
        bezier_deriv(&self.segments[i], t)
    }

    /// The second derivative `d²P/du²`.
    pub fn deriv2(&self, u: f64) -> DVec3 {
        let (i, t) = self.locate(u);
        bezier_deriv2(&self.segments[i], t)
    }

    /// Curvature `κ = |P′ × P″| / |P′|³` at `u` (1/length units); 0 where the speed is 0.
    pub fn curvature(&self, u: f64) -> f64 {
        let (d1, d2) = (self.deriv(u), self.deriv2(u));
        let s = d1.length();
        if s == 0.0 { 0.0 } else { d1.cross(d2).length() / (s * s * s) }
    }
}

/// Bezier control points of the uniform cubic B-spline segment with control points
/// `p0 … p3` (Parent Appendix B.5).
fn bspline_to_bezier(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3) -> [DVec3; 4] {
    [
        (p0 + 4.0 * p1 + p2) / 6.0,
        (2.0 * p1 + p2) / 3.0,
        (p1 + 2.0 * p2) / 3.0,
        (p1 + 4.0 * p2 + p3) / 6.0,
    ]
}

/// Point of a cubic Bezier segment at `t`.
pub(crate) fn bezier_point(p: &[DVec3; 4], t: f64) -> DVec3 {
    let s = 1.0 - t;
    p[0] * (s * s * s) + p[1] * (3.0 * s * s * t) + p[2] * (3.0 * s * t * t) + p[3] * (t * t * t)
}

/// `dP/dt` of a cubic Bezier segment.
pub(crate) fn bezier_deriv(p: &[DVec3; 4], t: f64) -> DVec3 {
    let s = 1.0 - t;
    ((p[1] - p[0]) * (s * s) + (p[2] - p[1]) * (2.0 * s * t) + (p[3] - p[2]) * (t * t)) * 3.0
}

/// `d²P/dt²` of a cubic Bezier segment.
pub(crate) fn bezier_deriv2(p: &[DVec3; 4], t: f64) -> DVec3 {
    ((p[2] - 2.0 * p[1] + p[0]) * (1.0 - t) + (p[3] - 2.0 * p[2] + p[1]) * t) * 6.0
}

/// Solves `x_{i−1} + 4 x_i + x_{i+1} = r_i` with `x_{−1} = x_n = 0` (Thomas algorithm; the
/// matrix is strictly diagonally dominant, so no pivoting is needed).
fn solve_tridiagonal_141(r: &[DVec3]) -> Vec<DVec3> {
    let n = r.len();
    let mut c = vec![0.0; n];
    let mut d = vec![DVec3::ZERO; n];
    for i in 0..n {
        let (cp, dp) = if i == 0 { (0.0, DVec3::ZERO) } else { (c[i - 1], d[i - 1]) };
        let denom = 4.0 - cp;
        c[i] = 1.0 / denom;
        d[i] = (r[i] - dp) / denom;
    }
    for i in (0..n.saturating_sub(1)).rev() {
        let next = d[i + 1];
        d[i] -= c[i] * next;
    }
    d
}

/// Solves the periodic system `x_{i−1} + 4 x_i + x_{i+1} = r_i` (indices mod n, n ≥ 3) by
/// Sherman–Morrison on the tridiagonal part.
fn solve_cyclic_141(r: &[DVec3]) -> Vec<DVec3> {
    let n = r.len();
    // A = T + u vᵀ with u = (γ, 0, …, 0, 1), v = (1, 0, …, 0, 1/γ), γ = −4; T has diagonal
    // 4 − γ at 0 and 4 − 1/γ at n−1.
    let gamma = -4.0;
    let mut diag = vec![4.0; n];
    diag[0] -= gamma;
    diag[n - 1] -= 1.0 / gamma;
    let solve = |rhs: &[f64]| -> Vec<f64> {
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        for i in 0..n {
            let (cp, dp) = if i == 0 { (0.0, 0.0) } else { (c[i - 1], d[i - 1]) };
            let denom = diag[i] - cp;
            c[i] = 1.0 / denom;
            d[i] = (rhs[i] - dp) / denom;
        }
        for i in (0..n - 1).rev() {
            d[i] -= c[i] * d[i + 1];
        }
        d
    };
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = 1.0;
    let z = solve(&u);
    let vz = z[0] + z[n - 1] / gamma;
    let mut out = vec![DVec3::ZERO; n];
    for axis in 0..3 {
        let rhs: Vec<f64> = r.iter().map(|p| p[axis]).collect();
        let y = solve(&rhs);
        let vy = y[0] + y[n - 1] / gamma;
        let f = vy / (1.0 + vz);
        for i in 0..n {
            out[i][axis] = y[i] - f * z[i];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::catmull_rom;
    use proptest::prelude::*;
    use test_support::assert_close;

    fn pts() -> Vec<DVec3> {
        vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 2.0, 0.5),
            DVec3::new(1.5, 2.2, 0.4),
            DVec3::new(4.0, -1.0, 2.0),
            DVec3::new(5.0, 0.0, 0.0),
        ]
    }

    #[test]
    fn catmull_rom_matches_barry_goldman_kernel() {
        // The kernel evaluates the Barry–Goldman pyramid directly; the path is its exact
        // Bezier conversion.
        let p = pts();
        let n = p.len();
        for kind in [CatmullRomKind::Uniform, CatmullRomKind::Centripetal, CatmullRomKind::Chordal]
        {
            for closed in [false, true] {
                let path = Path3::catmull_rom(&p, kind, closed).unwrap();
                let get = |i: isize| -> DVec3 {
                    if closed {
                        p[i.rem_euclid(n as isize) as usize]
                    } else if i < 0 {
                        2.0 * p[0] - p[1]
                    } else if i as usize >= n {
                        2.0 * p[n - 1] - p[n - 2]
                    } else {
                        p[i as usize]
                    }
                };
                for s in 0..path.segment_count() as isize {
                    for k in 0..=10 {
                        let u = f64::from(k) / 10.0;
                        let want = catmull_rom(get(s - 1), get(s), get(s + 1), get(s + 2), kind, u);
                        let got = path.eval(s as f64 + u);
                        assert!(
                            (got - want).length() < 1e-12,
                            "{kind:?} closed={closed} seg {s} u {u}"
                        );
                    }
                }
                for (i, q) in p.iter().enumerate() {
                    assert!((path.eval(i as f64) - *q).length() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn catmull_rom_is_g1_closed_wraps_and_uniform_is_c1() {
        for kind in [CatmullRomKind::Uniform, CatmullRomKind::Centripetal, CatmullRomKind::Chordal]
        {
            let path = Path3::catmull_rom(&pts(), kind, true).unwrap();
            assert_eq!(path.segment_count(), 5);
            for i in 0..5 {
                let a = bezier_deriv(path.segment(i).unwrap(), 1.0);
                let b = bezier_deriv(path.segment((i + 1) % 5).unwrap(), 0.0);
                // Same direction always; same magnitude per unit u only for uniform knots
                // (otherwise each segment's u is scaled by its own knot interval).
                assert_close!(a.normalize().to_array(), b.normalize().to_array(), 1e-12);
                if kind == CatmullRomKind::Uniform {
                    assert_close!(a.to_array(), b.to_array(), 1e-12);
                }
            }
            assert_close!(path.eval(5.0).to_array(), pts()[0].to_array(), 1e-14);
        }
    }

    #[test]
    fn bspline_through_interpolates_and_is_c2() {
        for closed in [false, true] {
            let p = pts();
            let path = Path3::bspline_through(&p, closed).unwrap();
            for (i, q) in p.iter().enumerate() {
                assert!((path.eval(i as f64) - *q).length() < 1e-12, "closed={closed} {i}");
            }
            let segs = path.segments();
            let count = segs.len();
            let joints = if closed { count } else { count - 1 };
            for j in 0..joints {
                let (a, b) = (&segs[j], &segs[(j + 1) % count]);
                assert!((bezier_deriv(a, 1.0) - bezier_deriv(b, 0.0)).length() < 1e-12);
                assert!((bezier_deriv2(a, 1.0) - bezier_deriv2(b, 0.0)).length() < 1e-11);
            }
            if !closed {
                assert!(bezier_deriv2(&segs[0], 0.0).length() < 1e-12);
                assert!(bezier_deriv2(&segs[count - 1], 1.0).length() < 1e-12);
            }
        }
    }

    #[test]
    fn bspline_reproduces_a_line_and_its_formula() {
        // Control points on a line at equal spacing: the B-spline is that line, uniformly.
        let c: Vec<DVec3> = (0..6).map(|i| DVec3::new(f64::from(i), 0.0, 0.0)).collect();
        let path = Path3::bspline(&c, false).unwrap();
        assert_eq!(path.segment_count(), 3);
        for k in 0..=30 {
            let u = f64::from(k) / 10.0;
            assert_close!(path.eval(u).to_array(), [1.0 + u, 0.0, 0.0], 1e-14);
        }
    }

    #[test]
    fn curvature_of_circle_like_path() {
        // Closed centripetal Catmull-Rom through 64 points of a circle of radius 2 has
        // curvature ≈ 1/2.
        let p: Vec<DVec3> = (0..64)
            .map(|i| {
                let a = f64::from(i) / 64.0 * std::f64::consts::TAU;
                DVec3::new(2.0 * a.cos(), 0.0, 2.0 * a.sin())
            })
            .collect();
        let path = Path3::catmull_rom(&p, CatmullRomKind::Centripetal, true).unwrap();
        for k in 0..50 {
            let u = f64::from(k) * 1.27;
            assert_close!(path.curvature(u), 0.5, 1e-2); // O(h²) of the chord spacing
        }
    }

    #[test]
    fn kochanek_bartels_zero_is_uniform_catmull_rom_and_tension_one_is_flat() {
        let p = pts();
        for closed in [false, true] {
            let kb = Path3::kochanek_bartels(&p, &[Tcb::default()], closed).unwrap();
            let cr = Path3::catmull_rom(&p, CatmullRomKind::Uniform, closed).unwrap();
            assert_eq!(kb.segment_count(), cr.segment_count());
            for (a, b) in kb.segments().iter().zip(cr.segments()) {
                for (x, y) in a.iter().zip(b) {
                    assert!((*x - *y).length() < 1e-14, "closed={closed}");
                }
            }
        }
        // Tension 1 at every point: zero tangents, each segment a straight line with
        // ease-in/ease-out (handles on the keys).
        let tight = Tcb { tension: 1.0, ..Tcb::default() };
        let kb = Path3::kochanek_bartels(&p, &[tight], false).unwrap();
        for s in kb.segments() {
            assert_eq!(s[1], s[0]);
            assert_eq!(s[2], s[3]);
        }
        // Per-point parameters: continuity −1 at point 2 makes a corner there.
        let mut per = vec![Tcb::default(); p.len()];
        per[2].continuity = -1.0;
        let kb = Path3::kochanek_bartels(&p, &per, false).unwrap();
        let a = bezier_deriv(kb.segment(1).unwrap(), 1.0);
        let b = bezier_deriv(kb.segment(2).unwrap(), 0.0);
        assert_close!(a.to_array(), (p[2] - p[1]).to_array(), 1e-14);
        assert_close!(b.to_array(), (p[3] - p[2]).to_array(), 1e-14);
        assert_eq!(
            Path3::kochanek_bartels(&p, &per[..2], false).unwrap_err(),
            PathError::ParameterCount { points: 5, got: 2 }
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let p = pts();
        assert_eq!(Path3::bezier(&p).unwrap_err(), PathError::BezierCount { got: 5 });
        assert_eq!(
            Path3::catmull_rom(&p[..1], CatmullRomKind::Uniform, false).unwrap_err(),
            PathError::TooFewPoints { needed: 2, got: 1 }
        );
        let dup = [p[0], p[1], p[1], p[2]];
        assert_eq!(
            Path3::catmull_rom(&dup, CatmullRomKind::Centripetal, false).unwrap_err(),
            PathError::CoincidentPoints { index: 2 }
        );
        let loop_dup = [p[0], p[1], p[2], p[0]];
        assert_eq!(
            Path3::catmull_rom(&loop_dup, CatmullRomKind::Chordal, true).unwrap_err(),
            PathError::CoincidentPoints { index: 0 }
        );
        let nan = [p[0], DVec3::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(
            Path3::bspline_through(&nan, false).unwrap_err(),
            PathError::NonFinite { index: 1 }
        );
        assert_eq!(
            Path3::bspline(&p[..3], false).unwrap_err(),
            PathError::TooFewPoints { needed: 4, got: 3 }
        );
        assert!(Path3::from_segments(vec![], false).is_err());
        assert!(PathError::CoincidentPoints { index: 2 }.to_string().contains("point 2"));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn cyclic_solver_solves(r in prop::collection::vec(prop::array::uniform3(-10.0f64..10.0), 3..12)) {
            let r: Vec<DVec3> = r.into_iter().map(DVec3::from_array).collect();
            let x = solve_cyclic_141(&r);
            let n = r.len();
            for i in 0..n {
                let lhs = x[(i + n - 1) % n] + 4.0 * x[i] + x[(i + 1) % n];
                prop_assert!((lhs - r[i]).length() < 1e-11);
            }
        }
    }
}
