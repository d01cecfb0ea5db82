//! Interpolation kernels: the formulas under every channel and path, as free functions on any
//! [`Vector`] (`f64`, `DVec2`, `DVec3`, `DVec4`).
//!
//! Parameters: `u ∈ [0, 1]` runs over one segment; `p0 … p3` are points (or control points),
//! `m0`, `m1` tangents **per unit of `u`** (multiply a per-frame slope by the segment's duration).
//! Sources: Parent Appendix B.5 (Hermite, Catmull-Rom, Bezier, B-spline); Barry & Goldman 1988
//! and Yuksel et al. 2011 (centripetal and chordal Catmull-Rom); Kochanek & Bartels 1984 (TCB);
//! Fritsch & Carlson 1980 (monotone cubic); de Boor 1972 (non-uniform B-spline).

use std::ops::{Add, Mul, Neg, Sub};

use geom::{DVec2, DVec3, DVec4};

/// A vector space the kernels work in: `f64` (scalar channels), `DVec2`, `DVec3`, `DVec4`.
pub trait Vector:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> + Neg<Output = Self>
{
    /// The zero vector.
    const ZERO: Self;
    /// Euclidean inner product.
    fn dot(self, other: Self) -> f64;
    /// Euclidean length.
    fn length(self) -> f64 {
        self.dot(self).sqrt()
    }
}

impl Vector for f64 {
    const ZERO: f64 = 0.0;
    fn dot(self, other: f64) -> f64 {
        self * other
    }
    fn length(self) -> f64 {
        self.abs()
    }
}
impl Vector for DVec2 {
    const ZERO: DVec2 = DVec2::ZERO;
    fn dot(self, other: DVec2) -> f64 {
        DVec2::dot(self, other)
    }
}
impl Vector for DVec3 {
    const ZERO: DVec3 = DVec3::ZERO;
    fn dot(self, other: DVec3) -> f64 {
        DVec3::dot(self, other)
    }
}
impl Vector for DVec4 {
    const ZERO: DVec4 = DVec4::ZERO;
    fn dot(self, other: DVec4) -> f64 {
        DVec4::dot(self, other)
    }
}

/// Linear interpolation `(1 − u)·a + u·b`, exact at both ends.
pub fn lerp<T: Vector>(a: T, b: T, u: f64) -> T {
    a * (1.0 - u) + b * u
}

/// Step (hold): `a` for `u < 1`, `b` at `u ≥ 1`.
pub fn step<T: Vector>(a: T, b: T, u: f64) -> T {
    if u >= 1.0 { b } else { a }
}

/// Step-next: `a` at `u ≤ 0`, `b` for `u > 0` (the value jumps at the segment's start).
pub fn step_next<T: Vector>(a: T, b: T, u: f64) -> T {
    if u <= 0.0 { a } else { b }
}

/// Cubic Hermite: `h00·p0 + h10·m0 + h01·p1 + h11·m1` with
/// `h00 = 2u³ − 3u² + 1`, `h10 = u³ − 2u² + u`, `h01 = −2u³ + 3u²`, `h11 = u³ − u²`.
///
/// Interpolation: `p0` at 0, `p1` at 1. Tangency: derivative `m0` at 0 and `m1` at 1.
pub fn hermite<T: Vector>(p0: T, m0: T, p1: T, m1: T, u: f64) -> T {
    let u2 = u * u;
    let u3 = u2 * u;
    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (-2.0 * u3 + 3.0 * u2)
        + m1 * (u3 - u2)
}

/// Derivative of [`hermite`] with respect to `u`.
pub fn hermite_deriv<T: Vector>(p0: T, m0: T, p1: T, m1: T, u: f64) -> T {
    let u2 = u * u;
    p0 * (6.0 * u2 - 6.0 * u)
        + m0 * (3.0 * u2 - 4.0 * u + 1.0)
        + p1 * (-6.0 * u2 + 6.0 * u)
        + m1 * (3.0 * u2 - 2.0 * u)
}

/// Cubic Bezier by Bernstein polynomials: `(1−s)³p0 + 3s(1−s)²p1 + 3s²(1−s)p2 + s³p3`.
pub fn bezier<T: Vector>(p0: T, p1: T, p2: T, p3: T, s: f64) -> T {
    let r = 1.0 - s;
    p0 * (r * r * r) + p1 * (3.0 * s * r * r) + p2 * (3.0 * s * s * r) + p3 * (s * s * s)
}

/// Derivative of [`bezier`] with respect to `s`.
pub fn bezier_deriv<T: Vector>(p0: T, p1: T, p2: T, p3: T, s: f64) -> T {
    let r = 1.0 - s;
    (p1 - p0) * (3.0 * r * r) + (p2 - p1) * (6.0 * s * r) + (p3 - p2) * (3.0 * s * s)
}

/// Solves `x(s) = x` for `s ∈ [0, 1]` on a cubic Bezier `x(s)` with control values `xs`,
/// which must be monotone non-decreasing on `[0, 1]` (true whenever the handles do not
/// regress, see [`crate::AntiRegression`]); `x` outside `[xs[0], xs[3]]` is clamped.
///
/// Safeguarded Newton: a Newton step from the current iterate, replaced by bisection
/// whenever it leaves the bracket; converges to within a few ulps of the root (no Cardano
/// cancellation, robust at vertical tangents).
pub fn bezier_solve_x(xs: [f64; 4], x: f64) -> f64 {
    let span = xs[3] - xs[0];
    if span.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return 0.0;
    }
    let inv = 1.0 / span;
    let a = (xs[1] - xs[0]) * inv;
    let b = (xs[2] - xs[0]) * inv;
    // x(s) = c1 s + c2 s² + c3 s³ on the normalised segment.
    let c1 = 3.0 * a;
    let c2 = 3.0 * (b - 2.0 * a);
    let c3 = 1.0 + 3.0 * (a - b);
    solve_monotone_cubic(c1, c2, c3, ((x - xs[0]) * inv).clamp(0.0, 1.0))
}

/// Root in `[0, 1]` of `c1 s + c2 s² + c3 s³ = u` for a non-decreasing cubic with value 0 at 0
/// and 1 at 1, `u ∈ [0, 1]`: safeguarded Newton from `s = u`, stopping when the residual is
/// at rounding level (the result is then the exact parameter of a time within a few ulps of
/// `u`), with bisection when a step leaves the bracket and the closed form when Newton is
/// slow (a near-vertical tangent).
#[inline]
pub(crate) fn solve_monotone_cubic(c1: f64, c2: f64, c3: f64, u: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    if u >= 1.0 {
        return 1.0;
    }
    // Fast path: four Halley steps (cubic convergence) without data-dependent branches, which
    // reach rounding level on well-conditioned segments; checked, with a safeguarded fallback.
    let mut s = u;
    for _ in 0..4 {
        let f = ((c3 * s + c2) * s + c1) * s - u;
        let df = (3.0 * c3 * s + 2.0 * c2) * s + c1;
        let ddf = 6.0 * c3 * s + 2.0 * c2;
        s = (s - 2.0 * f * df / (2.0 * df * df - f * ddf)).clamp(0.0, 1.0);
    }
    let f = ((c3 * s + c2) * s + c1) * s - u;
    if f.abs() <= 4.0 * f64::EPSILON {
        return s;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut s = u;
    let tol = 2.0 * f64::EPSILON;
    for _ in 0..12 {
        let f = ((c3 * s + c2) * s + c1) * s - u;
        if f.abs() <= tol {
            return s;
        }
        if f > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        // Halley's step (cubic convergence on simple roots).
        let df = (3.0 * c3 * s + 2.0 * c2) * s + c1;
        let ddf = 6.0 * c3 * s + 2.0 * c2;
        let next = s - 2.0 * f * df / (2.0 * df * df - f * ddf);
        s = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
    }
    solve_monotone_cubic_closed(c1, c2, c3, u)
}

/// Smallest `x′(s)` on `[0, 1]` of `x(s) = c[0] s + c[1] s² + c[2] s³`.
pub(crate) fn min_slope(c: [f64; 3]) -> f64 {
    let d = |s: f64| (3.0 * c[2] * s + 2.0 * c[1]) * s + c[0];
    let mut m = d(0.0).min(d(1.0));
    if c[2] != 0.0 {
        let sv = -c[1] / (3.0 * c[2]);
        if sv > 0.0 && sv < 1.0 {
            m = m.min(d(sv));
        }
    }
    m
}

/// [`solve_monotone_cubic`] in closed form (stable Cardano / trigonometric form on the
/// depressed cubic around the inflection point), polished by safeguarded Newton steps.
pub(crate) fn solve_monotone_cubic_closed(c1: f64, c2: f64, c3: f64, u: f64) -> f64 {
    if u <= 0.0 {
        return 0.0;
    }
    if u >= 1.0 {
        return 1.0;
    }
    let f = |s: f64| ((c3 * s + c2) * s + c1) * s - u;
    let guess = if c3.abs() <= 1e-9 * (c1.abs() + c2.abs()) {
        if c2.abs() <= 1e-12 {
            u / c1
        } else {
            // c2 s² + c1 s − u = 0, the root with s ≥ 0, without cancellation.
            2.0 * u / (c1 + (c1 * c1 + 4.0 * c2 * u).max(0.0).sqrt())
        }
    } else {
        // s = w + si: w³ + P w = R.
        let si = -c2 / (3.0 * c3);
        let p = (c1 + (2.0 * c2 + 3.0 * c3 * si) * si) / c3;
        let xi = ((c3 * si + c2) * si + c1) * si;
        let r = (u - xi) / c3;
        let disc = 0.25 * r * r + p * p * p / 27.0;
        let w = if disc >= 0.0 {
            let a = (0.5 * r + disc.sqrt().copysign(r)).cbrt();
            if a != 0.0 { a - p / (3.0 * a) } else { 0.0 }
        } else {
            let m = 2.0 * (-p / 3.0).sqrt();
            let phi = ((3.0 * r / (p * m)).clamp(-1.0, 1.0)).acos() / 3.0;
            let mut best = f64::NAN;
            let mut best_err = f64::INFINITY;
            for k in 0..3 {
                let w = m * (phi - 2.0 * std::f64::consts::PI * f64::from(k) / 3.0).cos();
                let s = w + si;
                let err = if s < 0.0 {
                    -s
                } else if s > 1.0 {
                    s - 1.0
                } else {
                    0.0
                };
                if err < best_err {
                    best_err = err;
                    best = w;
                }
            }
            best
        };
        w + si
    };
    let mut s = if guess.is_finite() { guess.clamp(0.0, 1.0) } else { u };
    // Polish: the closed form loses digits when terms cancel.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let fs = f(s);
        if fs.abs() <= 2.0 * f64::EPSILON {
            return s;
        }
        if fs > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        if hi - lo <= f64::EPSILON {
            return s;
        }
        let df = (3.0 * c3 * s + 2.0 * c2) * s + c1;
        let next = s - fs / df;
        s = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
    }
    s
}

/// How Catmull-Rom knot intervals follow the points: `Δk = |p_{i+1} − p_i|^α`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CatmullRomKind {
    /// α = 0: equal intervals (the classic spline; can cusp and overshoot).
    #[default]
    Uniform,
    /// α = ½: no cusps or self-intersections within a segment (Yuksel et al. 2011).
    Centripetal,
    /// α = 1: intervals proportional to chord length.
    Chordal,
}

impl CatmullRomKind {
    /// The exponent α.
    pub fn alpha(self) -> f64 {
        match self {
            CatmullRomKind::Uniform => 0.0,
            CatmullRomKind::Centripetal => 0.5,
            CatmullRomKind::Chordal => 1.0,
        }
    }
}

/// The Catmull-Rom segment from `p1` to `p2` (neighbours `p0`, `p3`) at `u ∈ [0, 1]`, by the
/// Barry–Goldman pyramid with knot intervals `|Δp|^α`.
///
/// Interpolation: `p1` at 0, `p2` at 1. Continuity: C1 across segments. Parametrization:
/// uniform (α = 0), centripetal (½) or chordal (1). Coincident points get interval 1 (the
/// uniform rule), so the formula never divides by zero.
///
/// ```
/// use inbetween_curves::{catmull_rom, CatmullRomKind};
/// use geom::DVec2;
/// let p = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(2.0, 1.0), DVec2::new(4.0, 1.0)];
/// let a = catmull_rom(p[0], p[1], p[2], p[3], CatmullRomKind::Centripetal, 0.0);
/// assert!((a - p[1]).length() < 1e-12);
/// ```
pub fn catmull_rom<T: Vector>(p0: T, p1: T, p2: T, p3: T, kind: CatmullRomKind, u: f64) -> T {
    let alpha = kind.alpha();
    let iv = |a: T, b: T| {
        let d = (b - a).length().powf(alpha);
        if d > 0.0 && d.is_finite() { d } else { 1.0 }
    };
    let (d0, d1, d2) = (iv(p0, p1), iv(p1, p2), iv(p2, p3));
    let (t0, t1, t2, t3) = (0.0, d0, d0 + d1, d0 + d1 + d2);
    let t = t1 + u * d1;
    let a1 = p0 * ((t1 - t) / (t1 - t0)) + p1 * ((t - t0) / (t1 - t0));
    let a2 = p1 * ((t2 - t) / (t2 - t1)) + p2 * ((t - t1) / (t2 - t1));
    let a3 = p2 * ((t3 - t) / (t3 - t2)) + p3 * ((t - t2) / (t3 - t2));
    let b1 = a1 * ((t2 - t) / (t2 - t0)) + a2 * ((t - t0) / (t2 - t0));
    let b2 = a2 * ((t3 - t) / (t3 - t1)) + a3 * ((t - t1) / (t3 - t1));
    b1 * ((t2 - t) / (t2 - t1)) + b2 * ((t - t1) / (t2 - t1))
}

/// Cardinal-spline tangent at `p1` per unit of `u` on uniform knots:
/// `(1 − c)·(p2 − p0)/2`; `tension = 0` is Catmull-Rom.
pub fn cardinal_tangent<T: Vector>(p0: T, p2: T, tension: f64) -> T {
    (p2 - p0) * (0.5 * (1.0 - tension))
}

/// Kochanek–Bartels tangents at key `p1` between `p0` and `p2`, per unit of `u` of the
/// adjacent segments on uniform knots: returns `(incoming, outgoing)` =
/// `(TS_i, TD_i)` of Kochanek & Bartels 1984, Eq. 8–9:
///
/// ```text
/// TD = (1−t)(1+c)(1+b)/2·(p1 − p0) + (1−t)(1−c)(1−b)/2·(p2 − p1)     outgoing (source)
/// TS = (1−t)(1−c)(1+b)/2·(p1 − p0) + (1−t)(1+c)(1−b)/2·(p2 − p1)     incoming (dest.)
/// ```
///
/// For non-uniform key spacing multiply the outgoing tangent by `2Δ_out/(Δ_in + Δ_out)` and
/// the incoming one by `2Δ_in/(Δ_in + Δ_out)` (their Eq. 12), which [`crate::Channel`] does.
pub fn tcb_tangents<T: Vector>(
    p0: T,
    p1: T,
    p2: T,
    tension: f64,
    continuity: f64,
    bias: f64,
) -> (T, T) {
    let (t, c, b) = (tension, continuity, bias);
    let d0 = p1 - p0;
    let d1 = p2 - p1;
    let incoming = d0 * ((1.0 - t) * (1.0 - c) * (1.0 + b) * 0.5)
        + d1 * ((1.0 - t) * (1.0 + c) * (1.0 - b) * 0.5);
    let outgoing = d0 * ((1.0 - t) * (1.0 + c) * (1.0 + b) * 0.5)
        + d1 * ((1.0 - t) * (1.0 - c) * (1.0 - b) * 0.5);
    (incoming, outgoing)
}

/// Uniform cubic B-spline segment with control points `p0 … p3` at `u ∈ [0, 1]`:
/// `[(1−u)³, 3u³ − 6u² + 4, −3u³ + 3u² + 3u + 1, u³]/6`.
///
/// Approximating (does not pass through the control points); C2 across segments.
pub fn bspline_uniform<T: Vector>(p0: T, p1: T, p2: T, p3: T, u: f64) -> T {
    let u2 = u * u;
    let u3 = u2 * u;
    let r = 1.0 - u;
    (p0 * (r * r * r)
        + p1 * (3.0 * u3 - 6.0 * u2 + 4.0)
        + p2 * (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0)
        + p3 * u3)
        * (1.0 / 6.0)
}

/// A non-uniform cubic B-spline: control points and a non-decreasing knot vector with
/// `points.len() + 4` knots, evaluated by de Boor's algorithm.
///
/// The domain is `[knots[3], knots[points.len()]]`. Repeating the first and last knot four
/// times (a clamped knot vector) makes the curve start and end at the first and last point.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline<T> {
    points: Vec<T>,
    knots: Vec<f64>,
}

/// Why a [`BSpline`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum BSplineError {
    /// Fewer than 4 control points.
    TooFewPoints {
        /// Control points given.
        got: usize,
    },
    /// The knot vector does not have `points + 4` entries.
    KnotCount {
        /// Knots needed.
        needed: usize,
        /// Knots given.
        got: usize,
    },
    /// Knot `index` is NaN, infinite, or smaller than the knot before it.
    BadKnot {
        /// The knot, counted from 0.
        index: usize,
    },
    /// The domain `[knots[3], knots[n]]` is empty.
    EmptyDomain,
}

impl std::fmt::Display for BSplineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BSplineError::TooFewPoints { got } => {
                write!(f, "a cubic B-spline needs at least 4 control points, got {got}")
            }
            BSplineError::KnotCount { needed, got } => {
                write!(f, "the knot vector needs {needed} knots (points + 4), got {got}")
            }
            BSplineError::BadKnot { index } => {
                write!(f, "knot {index} is not finite or decreases")
            }
            BSplineError::EmptyDomain => write!(f, "the B-spline's domain is empty"),
        }
    }
}

impl std::error::Error for BSplineError {}

impl<T: Vector> BSpline<T> {
    /// A cubic B-spline from control points and knots (`points.len() + 4` of them).
    pub fn new(points: Vec<T>, knots: Vec<f64>) -> Result<Self, BSplineError> {
        if points.len() < 4 {
            return Err(BSplineError::TooFewPoints { got: points.len() });
        }
        if knots.len() != points.len() + 4 {
            return Err(BSplineError::KnotCount { needed: points.len() + 4, got: knots.len() });
        }
        for (i, k) in knots.iter().enumerate() {
            if !k.is_finite() || (i > 0 && *k < knots[i - 1]) {
                return Err(BSplineError::BadKnot { index: i });
            }
        }
        if knots[points.len()] <= knots[3] {
            return Err(BSplineError::EmptyDomain);
        }
        Ok(BSpline { points, knots })
    }

    /// Uniform knots `0, 1, 2, …`: the domain is `[3, n]` and each unit interval equals
    /// [`bspline_uniform`] of the 4 points it depends on.
    pub fn uniform(points: Vec<T>) -> Result<Self, BSplineError> {
        let knots = (0..points.len() + 4).map(|i| i as f64).collect();
        BSpline::new(points, knots)
    }

    /// A clamped knot vector with uniform interior knots: the curve starts at the first
    /// point and ends at the last; domain `[0, 1]`.
    pub fn clamped(points: Vec<T>) -> Result<Self, BSplineError> {
        let n = points.len();
        if n < 4 {
            return Err(BSplineError::TooFewPoints { got: n });
        }
        let inner = n - 3;
        let mut knots = vec![0.0; 4];
        for i in 1..inner {
            knots.push(i as f64 / inner as f64);
        }
        knots.extend([1.0; 4]);
        BSpline::new(points, knots)
    }

    /// The parameter domain.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[3], self.knots[self.points.len()])
    }

    /// The control points.
    pub fn points(&self) -> &[T] {
        &self.points
    }

    /// The knots.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The point at parameter `t` (clamped to the domain), by de Boor's algorithm.
    pub fn eval(&self, t: f64) -> T {
        let (lo, hi) = self.domain();
        let t = t.clamp(lo, hi);
        let n = self.points.len();
        // Span k with knots[k] ≤ t < knots[k+1], k ∈ [3, n−1].
        let k = (self.knots[..=n].partition_point(|&x| x <= t)).clamp(4, n) - 1;
        let mut d = [self.points[k - 3], self.points[k - 2], self.points[k - 1], self.points[k]];
        for r in 1..=3 {
            for j in (r..=3).rev() {
                let i = j + k - 3;
                let den = self.knots[i + 4 - r] - self.knots[i];
                let a = if den > 0.0 { (t - self.knots[i]) / den } else { 0.0 };
                d[j] = d[j - 1] * (1.0 - a) + d[j] * a;
            }
        }
        d[3]
    }
}

/// Fritsch–Carlson monotone cubic tangents (slopes per unit of `x`) for data
/// `(xs[i], ys[i])` with strictly increasing `xs`: the Hermite interpolant with these slopes
/// is monotone on every interval where the data are.
///
/// Fritsch & Carlson 1980: start from the three-point (average-secant) estimate, set both
/// slopes of a flat interval to 0 and of an extremum to 0, then wherever
/// `α² + β² > 9` (`α = m_i/δ_i`, `β = m_{i+1}/δ_i`) scale both by `3/√(α² + β²)`. End slopes are
/// the one-sided secants. Returns an empty vector for empty input.
pub fn monotone_tangents(xs: &[f64], ys: &[f64]) -> Vec<f64> {
    let n = xs.len().min(ys.len());
    if n < 2 {
        return vec![0.0; n];
    }
    let delta: Vec<f64> = (0..n - 1).map(|i| (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])).collect();
    let mut m = vec![0.0; n];
    m[0] = delta[0];
    m[n - 1] = delta[n - 2];
    for i in 1..n - 1 {
        m[i] = if delta[i - 1] * delta[i] <= 0.0 { 0.0 } else { 0.5 * (delta[i - 1] + delta[i]) };
    }
    for i in 0..n - 1 {
        if delta[i] == 0.0 {
            m[i] = 0.0;
            m[i + 1] = 0.0;
            continue;
        }
        let a = m[i] / delta[i];
        let b = m[i + 1] / delta[i];
        let s = a * a + b * b;
        if s > 9.0 {
            let tau = 3.0 / s.sqrt();
            m[i] = tau * a * delta[i];
            m[i + 1] = tau * b * delta[i];
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn hermite_interpolates_and_has_given_tangents() {
        let (p0, m0, p1, m1) = (1.0, 2.0, -3.0, 0.5);
        assert_close!(hermite(p0, m0, p1, m1, 0.0), p0, 1e-15);
        assert_close!(hermite(p0, m0, p1, m1, 1.0), p1, 1e-15);
        assert_close!(hermite_deriv(p0, m0, p1, m1, 0.0), m0, 1e-15);
        assert_close!(hermite_deriv(p0, m0, p1, m1, 1.0), m1, 1e-15);
    }

    #[test]
    fn hermite_equals_bezier_with_thirds() {
        let (p0, m0, p1, m1) = (1.0, 2.0, -3.0, 0.5);
        for i in 0..=10 {
            let u = f64::from(i) / 10.0;
            let b = bezier(p0, p0 + m0 / 3.0, p1 - m1 / 3.0, p1, u);
            assert_close!(hermite(p0, m0, p1, m1, u), b, 1e-14);
        }
    }

    #[test]
    fn bezier_solve_x_inverts_and_handles_vertical_tangents() {
        for xs in
            [[0.0, 0.0, 1.0, 1.0], [0.0, 0.5, 0.5, 1.0], [2.0, 5.0, 5.0, 5.0], [0.0, 1.0, 0.0, 1.0]]
        {
            for i in 0..=100 {
                let x = xs[0] + (xs[3] - xs[0]) * f64::from(i) / 100.0;
                let s = bezier_solve_x(xs, x);
                assert!((0.0..=1.0).contains(&s));
                assert_close!(bezier(xs[0], xs[1], xs[2], xs[3], s), x, 1e-12, "{xs:?} x={x}");
            }
        }
    }

    #[test]
    fn catmull_rom_passes_through_keys_and_uniform_matches_cardinal_hermite() {
        let p = [0.0, 1.0, 3.0, 2.0];
        for kind in [CatmullRomKind::Uniform, CatmullRomKind::Centripetal, CatmullRomKind::Chordal]
        {
            assert_close!(catmull_rom(p[0], p[1], p[2], p[3], kind, 0.0), p[1], 1e-14);
            assert_close!(catmull_rom(p[0], p[1], p[2], p[3], kind, 1.0), p[2], 1e-14);
        }
        let m1 = cardinal_tangent(p[0], p[2], 0.0);
        let m2 = cardinal_tangent(p[1], p[3], 0.0);
        for i in 0..=8 {
            let u = f64::from(i) / 8.0;
            let a = catmull_rom(p[0], p[1], p[2], p[3], CatmullRomKind::Uniform, u);
            assert_close!(a, hermite(p[1], m1, p[2], m2, u), 1e-13);
        }
    }

    #[test]
    fn tcb_with_zero_parameters_is_catmull_rom() {
        let (i, o) = tcb_tangents(0.0, 1.0, 3.0, 0.0, 0.0, 0.0);
        assert_close!(i, 1.5, 1e-15);
        assert_close!(o, 1.5, 1e-15);
        // Continuity −1 gives a corner: incoming = p1 − p0, outgoing = p2 − p1.
        let (i, o) = tcb_tangents(0.0, 1.0, 3.0, 0.0, -1.0, 0.0);
        assert_close!(i, 1.0, 1e-15);
        assert_close!(o, 2.0, 1e-15);
    }

    #[test]
    fn bspline_uniform_matches_de_boor_and_reproduces_lines() {
        let pts = vec![0.0, 1.0, 4.0, 2.0, 5.0];
        let bs = BSpline::uniform(pts.clone()).unwrap();
        for i in 0..=10 {
            let u = f64::from(i) / 10.0;
            assert_close!(
                bs.eval(3.0 + u),
                bspline_uniform(pts[0], pts[1], pts[2], pts[3], u),
                1e-13
            );
            assert_close!(
                bs.eval(4.0 + u),
                bspline_uniform(pts[1], pts[2], pts[3], pts[4], u),
                1e-13
            );
        }
        // Linear precision: control points p_i = i on knots 0, 1, 2, … give B(t) = t − 2.
        let line = BSpline::uniform(vec![0.0, 1.0, 2.0, 3.0, 4.0]).unwrap();
        for t in [3.0, 3.5, 4.25, 5.0] {
            assert_close!(line.eval(t), t - 2.0, 1e-13);
        }
        let cl = BSpline::clamped(vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y]).unwrap();
        assert_close!(cl.eval(0.0).to_array(), [0.0, 0.0], 1e-15);
        assert_close!(cl.eval(1.0).to_array(), [0.0, 1.0], 1e-15);
        assert!(matches!(
            BSpline::new(vec![0.0; 4], vec![0.0; 7]),
            Err(BSplineError::KnotCount { .. })
        ));
    }

    #[test]
    fn monotone_tangents_keep_monotone_data_monotone() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let ys = [0.0, 0.1, 0.2, 5.0, 5.0, 5.5];
        let m = monotone_tangents(&xs, &ys);
        let mut prev = f64::NEG_INFINITY;
        for i in 0..5 {
            for j in 0..=50 {
                let u = f64::from(j) / 50.0;
                let v = hermite(ys[i], m[i], ys[i + 1], m[i + 1], u);
                assert!(v >= prev - 1e-12, "segment {i} u={u}");
                prev = v;
            }
        }
        assert_eq!(m[3], 0.0);
        assert_eq!(m[4], 0.0);
    }
}
