//! Feature lines, line pairs and their interpolation (Parent §4.5.2; Beier & Neely 1992).

use std::f64::consts::PI;
use std::fmt;

use geom::DVec2;
use geom::predicates::orient2d;

/// A directed feature line `P → Q` in image coordinates (pixel `(x, y)` has its centre at
/// `(x + ½, y + ½)`, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureLine {
    /// Start point `P`.
    pub p: DVec2,
    /// End point `Q`.
    pub q: DVec2,
}

impl FeatureLine {
    /// The line from `p` to `q`.
    pub const fn new(p: DVec2, q: DVec2) -> FeatureLine {
        FeatureLine { p, q }
    }

    /// `|Q − P|`.
    pub fn length(&self) -> f64 {
        (self.q - self.p).length()
    }

    /// The midpoint `(P + Q)/2`.
    pub fn center(&self) -> DVec2 {
        0.5 * (self.p + self.q)
    }

    /// The direction angle `atan2(Q_y − P_y, Q_x − P_x)` in radians.
    pub fn angle(&self) -> f64 {
        let d = self.q - self.p;
        d.y.atan2(d.x)
    }

    /// The same line moved by `offset`.
    pub fn translated(&self, offset: DVec2) -> FeatureLine {
        FeatureLine { p: self.p + offset, q: self.q + offset }
    }

    /// Distance from `x` to the finite segment `PQ`.
    pub fn distance_to(&self, x: DVec2) -> f64 {
        let d = self.q - self.p;
        let len2 = d.length_squared();
        if len2 == 0.0 {
            return (x - self.p).length();
        }
        let u = ((x - self.p).dot(d) / len2).clamp(0.0, 1.0);
        (x - (self.p + u * d)).length()
    }
}

/// The three constants of the Beier–Neely weight (Eq. 4.10):
///
/// ```text
/// weight = (length^p / (a + dist))^b
/// ```
///
/// `a` (pixels, > 0 for a finite weight on the line) controls how tightly pixels stick to a
/// line, `b` (usually in [0.5, 2]) how fast the influence falls off, `p` (usually in [0, 1])
/// how much longer lines count more.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineWeights {
    /// Additive distance constant, in pixels.
    pub a: f64,
    /// Fall-off exponent.
    pub b: f64,
    /// Length exponent.
    pub p: f64,
}

impl LineWeights {
    /// The defaults of the reference scripts: `a = 1`, `b = 2`, `p = 0.5`.
    pub const DEFAULT: LineWeights = LineWeights { a: 1.0, b: 2.0, p: 0.5 };

    /// Checks that every constant is finite and `a, b, p ≥ 0`.
    pub fn validate(&self) -> Result<(), LineError> {
        for (name, value) in [("a", self.a), ("b", self.b), ("p", self.p)] {
            if !value.is_finite() || value < 0.0 {
                return Err(LineError::BadWeight { name, value });
            }
        }
        Ok(())
    }
}

impl Default for LineWeights {
    fn default() -> Self {
        LineWeights::DEFAULT
    }
}

/// A pair of corresponding feature lines: where a feature is in image A and in image B, with
/// optional per-line weight constants (overriding the global ones).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinePair {
    /// The line in image A.
    pub a: FeatureLine,
    /// The line in image B.
    pub b: FeatureLine,
    /// Per-line `a`, `b`, `p`; `None` uses the global constants.
    pub weights: Option<LineWeights>,
}

impl LinePair {
    /// A pair with the global weights.
    pub const fn new(a: FeatureLine, b: FeatureLine) -> LinePair {
        LinePair { a, b, weights: None }
    }
}

/// How the feature lines of an in-between frame are made from the lines of A and B.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LineInterpolation {
    /// Interpolate both endpoints linearly. A rotating line shrinks at mid-morph (a 90°
    /// rotation of a line of length 10 is 7.07 long at ½) and a 180° flip passes through
    /// zero length.
    #[default]
    Endpoints,
    /// Interpolate the centre and the length linearly and the direction angle along the
    /// shorter way round (Δθ wrapped to [−π, π)), so that lengths are kept.
    CenterAngleLength,
}

/// The line at fraction `s` between `a` (at `s = 0`) and `b` (at `s = 1`).
///
/// `s = 0` returns `a` and `s = 1` returns `b` exactly, whatever the mode.
pub fn interpolate_line(
    a: &FeatureLine,
    b: &FeatureLine,
    s: f64,
    mode: LineInterpolation,
) -> FeatureLine {
    if s == 0.0 {
        return *a;
    }
    if s == 1.0 {
        return *b;
    }
    match mode {
        LineInterpolation::Endpoints => {
            FeatureLine { p: (1.0 - s) * a.p + s * b.p, q: (1.0 - s) * a.q + s * b.q }
        }
        LineInterpolation::CenterAngleLength => {
            let c = (1.0 - s) * a.center() + s * b.center();
            let len = (1.0 - s) * a.length() + s * b.length();
            let (tha, thb) = (a.angle(), b.angle());
            let dth = (thb - tha + PI).rem_euclid(2.0 * PI) - PI;
            let th = tha + s * dth;
            let half = 0.5 * len * DVec2::new(th.cos(), th.sin());
            FeatureLine { p: c - half, q: c + half }
        }
    }
}

/// The lines at fraction `s` of a set of pairs: `(L(s), the A-side lines, the B-side lines)`.
pub fn interpolate_pairs(
    pairs: &[LinePair],
    s: f64,
    mode: LineInterpolation,
) -> (Vec<FeatureLine>, Vec<FeatureLine>, Vec<FeatureLine>) {
    let mid = pairs.iter().map(|pr| interpolate_line(&pr.a, &pr.b, s, mode)).collect();
    let la = pairs.iter().map(|pr| pr.a).collect();
    let lb = pairs.iter().map(|pr| pr.b).collect();
    (mid, la, lb)
}

/// A problem found in a set of feature lines. None of them stops a warp: zero-length lines
/// are skipped, crossing lines are warped as Beier–Neely defines (with the usual "ghosts").
#[derive(Clone, Debug, PartialEq)]
pub enum LineIssue {
    /// Line `index` has zero length (or below 1e-12 px) in the image named by `side`; it is
    /// ignored.
    ZeroLength {
        /// Index of the pair.
        index: usize,
        /// `"A"`, `"B"` or `"intermediate"`.
        side: &'static str,
    },
    /// Lines `first` and `second` cross each other in the image named by `side` (exact
    /// orientation predicates).
    Crossing {
        /// Index of the first pair.
        first: usize,
        /// Index of the second pair.
        second: usize,
        /// `"A"` or `"B"`.
        side: &'static str,
    },
}

impl fmt::Display for LineIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineIssue::ZeroLength { index, side } => {
                write!(f, "line pair {index}: zero-length line in image {side}, ignored")
            }
            LineIssue::Crossing { first, second, side } => write!(
                f,
                "line pairs {first} and {second} cross in image {side} (the warp may fold there)"
            ),
        }
    }
}

/// Why a set of lines or weights was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum LineError {
    /// A weight constant is negative or not finite.
    BadWeight {
        /// `"a"`, `"b"` or `"p"`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A line endpoint is not finite.
    NonFinite {
        /// Index of the pair.
        index: usize,
    },
    /// The two line sets have different lengths.
    CountMismatch {
        /// Lines in the frame being built.
        here: usize,
        /// Lines in the sampled image.
        there: usize,
    },
}

impl fmt::Display for LineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineError::BadWeight { name, value } => {
                write!(f, "weight constant {name} = {value} must be finite and ≥ 0")
            }
            LineError::NonFinite { index } => {
                write!(f, "line pair {index}: endpoint is not finite")
            }
            LineError::CountMismatch { here, there } => {
                write!(f, "line sets differ in length: {here} vs {there}")
            }
        }
    }
}

impl std::error::Error for LineError {}

/// Zero-length and crossing lines of a set of pairs, checked in image A and in image B.
pub fn check_pairs(pairs: &[LinePair]) -> Vec<LineIssue> {
    let mut out = Vec::new();
    for (side, pick) in [("A", 0usize), ("B", 1)] {
        let lines: Vec<FeatureLine> =
            pairs.iter().map(|pr| if pick == 0 { pr.a } else { pr.b }).collect();
        for (i, l) in lines.iter().enumerate() {
            if l.length() < 1e-12 {
                out.push(LineIssue::ZeroLength { index: i, side });
            }
        }
        for i in 0..lines.len() {
            for j in i + 1..lines.len() {
                if segments_cross(&lines[i], &lines[j]) {
                    out.push(LineIssue::Crossing { first: i, second: j, side });
                }
            }
        }
    }
    out
}

/// Whether two segments intersect at a point interior to both (proper crossing), decided with
/// exact orientation predicates. Touching at an endpoint does not count.
pub fn segments_cross(l: &FeatureLine, m: &FeatureLine) -> bool {
    let o1 = orient2d(l.p, l.q, m.p);
    let o2 = orient2d(l.p, l.q, m.q);
    let o3 = orient2d(m.p, m.q, l.p);
    let o4 = orient2d(m.p, m.q, l.q);
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn l(px: f64, py: f64, qx: f64, qy: f64) -> FeatureLine {
        FeatureLine::new(DVec2::new(px, py), DVec2::new(qx, qy))
    }

    #[test]
    fn interpolation_endpoints_shrink_center_keeps_length() {
        // Research note (c): a 90°-rotating line of length 10 is 7.07 long at ½ with
        // endpoint interpolation and 10 with centre interpolation.
        let a = l(-5.0, 0.0, 5.0, 0.0);
        let b = l(0.0, -5.0, 0.0, 5.0);
        let e = interpolate_line(&a, &b, 0.5, LineInterpolation::Endpoints);
        assert_close!(e.length(), 50f64.sqrt(), 1e-12);
        let c = interpolate_line(&a, &b, 0.5, LineInterpolation::CenterAngleLength);
        assert_close!(c.length(), 10.0, 1e-12);
        assert_close!(c.angle(), PI / 4.0, 1e-12);
    }

    #[test]
    fn interpolation_is_exact_at_ends() {
        let a = l(1.1, 2.3, 7.9, -3.3);
        let b = l(-4.0, 0.7, 3.3, 3.3);
        for mode in [LineInterpolation::Endpoints, LineInterpolation::CenterAngleLength] {
            assert_eq!(interpolate_line(&a, &b, 0.0, mode), a);
            assert_eq!(interpolate_line(&a, &b, 1.0, mode), b);
        }
    }

    #[test]
    fn center_mode_takes_shorter_rotation() {
        let a = l(0.0, 0.0, 1.0, 0.01);
        let b = l(0.0, 0.0, 1.0, -0.01);
        let m = interpolate_line(&a, &b, 0.5, LineInterpolation::CenterAngleLength);
        assert_close!(m.angle(), 0.0, 1e-12);
    }

    #[test]
    fn check_pairs_reports_zero_length_and_crossings() {
        let pairs = [
            LinePair::new(l(0.0, 0.0, 10.0, 10.0), l(0.0, 0.0, 10.0, 0.0)),
            LinePair::new(l(0.0, 10.0, 10.0, 0.0), l(0.0, 5.0, 10.0, 5.0)),
            LinePair::new(l(3.0, 3.0, 3.0, 3.0), l(1.0, 1.0, 2.0, 2.0)),
        ];
        let issues = check_pairs(&pairs);
        assert!(issues.contains(&LineIssue::ZeroLength { index: 2, side: "A" }));
        assert!(issues.contains(&LineIssue::Crossing { first: 0, second: 1, side: "A" }));
        assert!(!issues.iter().any(|i| matches!(i, LineIssue::Crossing { side: "B", .. })));
        // Touching at an endpoint is not a crossing.
        assert!(!segments_cross(&l(0.0, 0.0, 1.0, 0.0), &l(1.0, 0.0, 2.0, 1.0)));
    }

    #[test]
    fn weights_validate() {
        assert!(LineWeights::DEFAULT.validate().is_ok());
        let bad = LineWeights { a: -1.0, ..LineWeights::DEFAULT };
        assert_eq!(bad.validate(), Err(LineError::BadWeight { name: "a", value: -1.0 }));
    }
}
