//! Polyline deformation (Parent, the chapter's ref. 28; §4.3.2, Figs. 4.13–4.15).
//!
//! Each segment of the rest polyline gets two *boundary lines*: at an interior joint the
//! bisector of the angle between the two segments, at the ends the perpendicular. A vertex is
//! registered to the closest segment whose boundary lines enclose it (Fig. 4.13). Through the
//! vertex a line parallel to the segment is drawn between the two boundary lines; the binding
//! records the segment, the signed distance `d` from the segment and the ratio `r` of the
//! vertex's position along that parallel line (Fig. 4.14). After the polyline is moved, the
//! parallel line at distance `d` from the new segment is cut by the new boundary lines and the
//! vertex is placed at the same ratio `r` (Fig. 4.15).

use std::fmt;

use geom::DVec2;

/// Errors of polyline deformation.
#[derive(Clone, Debug, PartialEq)]
pub enum PolylineDeformError {
    /// Fewer than 2 points.
    TooFewPoints {
        /// Given.
        got: usize,
    },
    /// Two consecutive points coincide (a zero-length segment).
    ZeroLengthSegment {
        /// The segment index.
        segment: usize,
    },
    /// A point or vertex is NaN or infinite.
    NonFinite {
        /// `"polyline point"` or `"vertex"`.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// The deformed polyline has a different number of points.
    PointCount {
        /// Rest point count.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// Output length differs from the bound vertices.
    Length {
        /// Bound vertices.
        expected: usize,
        /// Given.
        got: usize,
    },
}

impl fmt::Display for PolylineDeformError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolylineDeformError::TooFewPoints { got } => {
                write!(f, "polyline has {got} points, need at least 2")
            }
            PolylineDeformError::ZeroLengthSegment { segment } => {
                write!(f, "polyline segment {segment} has zero length")
            }
            PolylineDeformError::NonFinite { what, index } => {
                write!(f, "{what} {index} is not finite")
            }
            PolylineDeformError::PointCount { expected, got } => {
                write!(f, "deformed polyline has {got} points, the rest polyline {expected}")
            }
            PolylineDeformError::Length { expected, got } => {
                write!(f, "output has {got} entries, the binding has {expected} vertices")
            }
        }
    }
}

impl std::error::Error for PolylineDeformError {}

/// What is recorded for each vertex (Fig. 4.14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolylineCoord {
    /// The segment (`L₂` in the figure).
    pub segment: usize,
    /// Signed distance from the segment's line (positive to the left of its direction).
    pub d: f64,
    /// Relative position `d₂ / d₁` along the parallel line between the boundary lines.
    pub r: f64,
}

/// A set of vertices bound to a rest polyline.
#[derive(Clone, Debug, PartialEq)]
pub struct PolylineBinding {
    n_points: usize,
    coords: Vec<PolylineCoord>,
}

fn perp(v: DVec2) -> DVec2 {
    DVec2::new(-v.y, v.x)
}

fn check(points: &[DVec2]) -> Result<(), PolylineDeformError> {
    if points.len() < 2 {
        return Err(PolylineDeformError::TooFewPoints { got: points.len() });
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(PolylineDeformError::NonFinite { what: "polyline point", index });
    }
    if let Some(segment) = points.windows(2).position(|w| w[0] == w[1]) {
        return Err(PolylineDeformError::ZeroLengthSegment { segment });
    }
    Ok(())
}

/// The direction of the boundary line through point `i`: the perpendicular at the ends, the
/// angle bisector (sum of the adjacent unit normals) at joints.
fn boundary_dir(points: &[DVec2], i: usize) -> DVec2 {
    let n = points.len();
    let normal = |s: usize| perp(points[s + 1] - points[s]).normalize();
    if i == 0 {
        normal(0)
    } else if i == n - 1 {
        normal(n - 2)
    } else {
        let b = normal(i - 1) + normal(i);
        if b.length_squared() < 1e-24 {
            (points[i] - points[i - 1]).normalize()
        } else {
            b.normalize()
        }
    }
}

/// Intersection of the line `a + λ·u` with the line `b + μ·w` (returns the point).
fn intersect(a: DVec2, u: DVec2, b: DVec2, w: DVec2) -> Option<DVec2> {
    let den = u.perp_dot(w);
    if den.abs() < 1e-300 {
        return None;
    }
    let lam = (b - a).perp_dot(w) / den;
    Some(a + u * lam)
}

/// Ends of the line parallel to segment `s` at signed distance `d`, cut by the boundary lines.
fn parallel_ends(points: &[DVec2], s: usize, d: f64) -> Option<(DVec2, DVec2)> {
    let (p0, p1) = (points[s], points[s + 1]);
    let t = p1 - p0;
    let base = p0 + perp(t).normalize() * d;
    let e0 = intersect(base, t, p0, boundary_dir(points, s))?;
    let e1 = intersect(base, t, p1, boundary_dir(points, s + 1))?;
    Some((e0, e1))
}

impl PolylineBinding {
    /// Registers `vertices` to the rest polyline `points`.
    pub fn new(points: &[DVec2], vertices: &[DVec2]) -> Result<Self, PolylineDeformError> {
        check(points)?;
        let nseg = points.len() - 1;
        let mut coords = Vec::with_capacity(vertices.len());
        for (index, v) in vertices.iter().enumerate() {
            if !v.is_finite() {
                return Err(PolylineDeformError::NonFinite { what: "vertex", index });
            }
            let mut best: Option<(f64, bool, PolylineCoord)> = None;
            for s in 0..nseg {
                let (p0, p1) = (points[s], points[s + 1]);
                let t = p1 - p0;
                let d = perp(t).normalize().dot(*v - p0);
                let Some((e0, e1)) = parallel_ends(points, s, d) else { continue };
                let len = e1 - e0;
                let r = if len.length_squared() > 0.0 {
                    (*v - e0).dot(len) / len.length_squared()
                } else {
                    0.0
                };
                let inside = (0.0..=1.0).contains(&r);
                // distance to the segment itself (for the fallback when no segment encloses)
                let u = ((*v - p0).dot(t) / t.length_squared()).clamp(0.0, 1.0);
                let dist = (p0 + t * u).distance(*v);
                let key = if inside { d.abs() } else { dist };
                let better = match &best {
                    None => true,
                    Some((bk, binside, _)) => {
                        (inside && !binside) || (inside == *binside && key < *bk)
                    }
                };
                if better {
                    best = Some((key, inside, PolylineCoord { segment: s, d, r }));
                }
            }
            let (_, _, c) = best.expect("a polyline with a segment");
            coords.push(c);
        }
        Ok(PolylineBinding { n_points: points.len(), coords })
    }

    /// The recorded `(segment, d, r)` of each vertex.
    pub fn coords(&self) -> &[PolylineCoord] {
        &self.coords
    }

    /// Remaps every vertex relative to the deformed polyline (Fig. 4.15).
    pub fn apply(&self, points: &[DVec2], out: &mut [DVec2]) -> Result<(), PolylineDeformError> {
        check(points)?;
        if points.len() != self.n_points {
            return Err(PolylineDeformError::PointCount {
                expected: self.n_points,
                got: points.len(),
            });
        }
        if out.len() != self.coords.len() {
            return Err(PolylineDeformError::Length {
                expected: self.coords.len(),
                got: out.len(),
            });
        }
        for (o, c) in out.iter_mut().zip(&self.coords) {
            *o = match parallel_ends(points, c.segment, c.d) {
                Some((e0, e1)) => e0 + (e1 - e0) * c.r,
                None => {
                    // parallel boundary lines: place along the segment's own length
                    let (p0, p1) = (points[c.segment], points[c.segment + 1]);
                    p0 + (p1 - p0) * c.r + perp(p1 - p0).normalize() * c.d
                }
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn snake() -> Vec<DVec2> {
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.5),
            DVec2::new(3.5, 2.0),
            DVec2::new(5.0, 2.2),
            DVec2::new(6.0, 4.0),
        ]
    }

    fn verts() -> Vec<DVec2> {
        (0..400)
            .map(|k| DVec2::new((k as f64 * 0.137) % 6.0, (k as f64 * 0.291) % 4.5 - 0.5))
            .collect()
    }

    #[test]
    fn polyline_unchanged_is_identity() {
        let b = PolylineBinding::new(&snake(), &verts()).unwrap();
        let mut out = vec![DVec2::ZERO; 400];
        b.apply(&snake(), &mut out).unwrap();
        for (o, v) in out.iter().zip(verts()) {
            assert_close!(o.to_array(), v.to_array(), 1e-11);
        }
    }

    #[test]
    fn polyline_rigid_motion_moves_vertices_rigidly() {
        let b = PolylineBinding::new(&snake(), &verts()).unwrap();
        let m = geom::DAffine2::from_angle_translation(0.7, DVec2::new(3.0, -1.0));
        let moved: Vec<DVec2> = snake().iter().map(|p| m.transform_point2(*p)).collect();
        let mut out = vec![DVec2::ZERO; 400];
        b.apply(&moved, &mut out).unwrap();
        for (o, v) in out.iter().zip(verts()) {
            assert_close!(o.to_array(), m.transform_point2(v).to_array(), 1e-10);
        }
    }

    #[test]
    fn polyline_records_d_and_r() {
        let line = vec![DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)];
        let b = PolylineBinding::new(&line, &[DVec2::new(1.0, 0.5)]).unwrap();
        let c = b.coords()[0];
        assert_eq!(c.segment, 0);
        assert_close!([c.d, c.r], [0.5, 0.25], 1e-15);
        // bend the line up: the vertex keeps its distance and ratio
        let bent = vec![DVec2::new(0.0, 0.0), DVec2::new(0.0, 4.0)];
        let mut out = [DVec2::ZERO];
        b.apply(&bent, &mut out).unwrap();
        assert_close!(out[0].to_array(), [-0.5, 1.0], 1e-14);
    }

    #[test]
    fn polyline_is_continuous_across_the_bisector() {
        let pl = snake();
        // points just either side of the bisector at joint 1
        let dir = boundary_dir(&pl, 1);
        let p = pl[1] + dir * 0.4;
        let t = perp(dir) * 1e-7;
        let b = PolylineBinding::new(&pl, &[p - t, p + t]).unwrap();
        assert_ne!(b.coords()[0].segment, b.coords()[1].segment);
        let mut moved = pl.clone();
        moved[2] += DVec2::new(0.3, -0.4);
        moved[1] += DVec2::new(-0.2, 0.3);
        let mut out = [DVec2::ZERO; 2];
        b.apply(&moved, &mut out).unwrap();
        assert_close!(out[0].to_array(), out[1].to_array(), 1e-5);
    }

    #[test]
    fn polyline_errors() {
        assert_eq!(
            PolylineBinding::new(&[DVec2::ZERO], &[]).unwrap_err(),
            PolylineDeformError::TooFewPoints { got: 1 }
        );
        assert_eq!(
            PolylineBinding::new(&[DVec2::ZERO, DVec2::ZERO], &[]).unwrap_err().to_string(),
            "polyline segment 0 has zero length"
        );
    }
}
