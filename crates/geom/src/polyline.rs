use std::fmt;

use glam::DVec2;

/// Why a [`Polyline2`] operation failed.
#[derive(Clone, Debug, PartialEq)]
pub enum PolylineError {
    /// A point is NaN or infinite.
    NonFinitePoint {
        /// The point, counted from 0.
        index: usize,
    },
    /// The polyline has fewer points than the operation needs.
    TooFewPoints {
        /// Points needed.
        needed: usize,
        /// Points given.
        got: usize,
    },
}

impl fmt::Display for PolylineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolylineError::NonFinitePoint { index } => {
                write!(f, "point {index} has a NaN or infinite coordinate")
            }
            PolylineError::TooFewPoints { needed, got } => {
                write!(f, "the polyline needs at least {needed} points, it has {got}")
            }
        }
    }
}

impl std::error::Error for PolylineError {}

/// A 2D polyline, open or closed.
///
/// A closed polyline has an implicit segment from the last point back to the first; the first
/// point is not repeated.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyline2 {
    /// The vertices in order.
    pub points: Vec<DVec2>,
    /// Whether the last point connects back to the first.
    pub closed: bool,
}

impl Polyline2 {
    /// An open polyline through `points`.
    pub fn open(points: Vec<DVec2>) -> Polyline2 {
        Polyline2 { points, closed: false }
    }

    /// A closed polyline through `points`.
    pub fn closed(points: Vec<DVec2>) -> Polyline2 {
        Polyline2 { points, closed: true }
    }

    /// Checks that every point is finite.
    pub fn validate(&self) -> Result<(), PolylineError> {
        match self.points.iter().position(|p| !p.is_finite()) {
            Some(index) => Err(PolylineError::NonFinitePoint { index }),
            None => Ok(()),
        }
    }

    /// Number of segments: `n − 1` open, `n` closed (0 for fewer than two points).
    pub fn segment_count(&self) -> usize {
        match self.points.len() {
            0 | 1 => 0,
            n if self.closed => n,
            n => n - 1,
        }
    }

    /// Segment `i` as its two endpoints.
    ///
    /// # Panics
    /// If `i >= self.segment_count()`.
    pub fn segment(&self, i: usize) -> (DVec2, DVec2) {
        assert!(i < self.segment_count(), "segment {i} of {}", self.segment_count());
        (self.points[i], self.points[(i + 1) % self.points.len()])
    }

    /// Total length.
    pub fn length(&self) -> f64 {
        (0..self.segment_count())
            .map(|i| {
                let (a, b) = self.segment(i);
                a.distance(b)
            })
            .sum()
    }

    /// Cumulative arc length at each vertex: `s[0] = 0`, one entry per point, plus (closed)
    /// a last entry for the return to the first point.
    pub fn cumulative_lengths(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(self.segment_count() + 1);
        let mut acc = 0.0;
        s.push(0.0);
        for i in 0..self.segment_count() {
            let (a, b) = self.segment(i);
            acc += a.distance(b);
            s.push(acc);
        }
        s
    }

    /// The point at normalized arc length `u ∈ [0, 1]` (clamped). A zero-length polyline
    /// returns its first point.
    pub fn point_at(&self, u: f64) -> Option<DVec2> {
        let first = *self.points.first()?;
        let s = self.cumulative_lengths();
        let total = *s.last().unwrap_or(&0.0);
        if total <= 0.0 {
            return Some(first);
        }
        let target = u.clamp(0.0, 1.0) * total;
        let i = s.partition_point(|&x| x <= target).clamp(1, s.len() - 1) - 1;
        let (a, b) = self.segment(i);
        let len = s[i + 1] - s[i];
        let t = if len > 0.0 { (target - s[i]) / len } else { 0.0 };
        Some(a.lerp(b, t.clamp(0.0, 1.0)))
    }

    /// `n` points spaced evenly by arc length. Open: the first and last points are the ends.
    /// Closed: starts at the first point, spacing `length / n`, the start not repeated.
    pub fn resample(&self, n: usize) -> Result<Polyline2, PolylineError> {
        self.validate()?;
        if self.points.is_empty() {
            return Err(PolylineError::TooFewPoints { needed: 1, got: 0 });
        }
        let denom = if self.closed { n as f64 } else { (n.max(2) - 1) as f64 };
        let points = (0..n).map(|i| self.point_at(i as f64 / denom).unwrap_or_default()).collect();
        Ok(Polyline2 { points, closed: self.closed })
    }

    /// Signed area by the shoelace formula (closed polylines; positive counter-clockwise
    /// with y up).
    pub fn signed_area(&self) -> f64 {
        let n = self.points.len();
        (0..n).map(|i| self.points[i].perp_dot(self.points[(i + 1) % n])).sum::<f64>() * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyline_lengths_and_resampling() {
        let sq = Polyline2::closed(vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y]);
        assert_eq!(sq.segment_count(), 4);
        assert_eq!(sq.length(), 4.0);
        assert_eq!(sq.signed_area(), 1.0);
        let r = sq.resample(8).unwrap();
        assert_eq!(r.points.len(), 8);
        assert_eq!(r.points[1], DVec2::new(0.5, 0.0));
        assert_eq!(r.points[4], DVec2::ONE);
        let open = Polyline2::open(vec![DVec2::ZERO, DVec2::new(3.0, 0.0)]);
        let r = open.resample(4).unwrap();
        assert_eq!(
            r.points,
            vec![DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0), DVec2::new(3.0, 0.0)]
        );
        assert_eq!(open.point_at(0.5), Some(DVec2::new(1.5, 0.0)));
    }

    #[test]
    fn polyline_rejects_nan() {
        let p = Polyline2::open(vec![DVec2::ZERO, DVec2::NAN]);
        assert_eq!(p.validate(), Err(PolylineError::NonFinitePoint { index: 1 }));
    }
}
