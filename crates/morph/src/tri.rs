//! Triangulated (Delaunay) piecewise-affine morph with a crack-free rasterization rule —
//! beyond the chapter.
//!
//! Corresponding points in A and B are triangulated once (Delaunay, Bowyer–Watson with the
//! exact `incircle` predicate, on the average of the two point sets); the four image corners
//! are added so that the triangles cover the whole frame. At time `t` every triangle of the
//! in-between points maps affinely to its partners in A and in B.
//!
//! # Crack-free rasterization
//! A pixel belongs to a triangle when its centre is strictly inside, or on an edge that is a
//! *top-left* edge under a fixed tie rule (edge direction `d` of a counter-clockwise triangle
//! with `d_y < 0`, or `d_y = 0` and `d_x > 0`, in y-down image coordinates). The two triangles
//! sharing an edge traverse it in opposite directions, so exactly one owns the pixels on it;
//! the edge functions are exact ([`geom::predicates::orient2d`]), so no pixel is dropped or
//! drawn twice — the seams and black dots of common triangle morphs cannot occur.

use std::fmt;

use geom::predicates::{incircle, orient2d};
use geom::{DVec2, Raster};
use rayon::prelude::*;

use crate::dissolve::{Curve, Dissolve, blend_px};
use crate::morph::{MorphError, check_sizes};
use crate::sample::{Border, Sampling, Texture};

/// Why a triangulation failed.
#[derive(Clone, Debug, PartialEq)]
pub enum TriError {
    /// The two point lists differ in length.
    CountMismatch {
        /// Points in A.
        a: usize,
        /// Points in B.
        b: usize,
    },
    /// Point `index` is not finite.
    NonFinite {
        /// The index.
        index: usize,
    },
    /// Fewer than three distinct, non-collinear points.
    Degenerate,
}

impl fmt::Display for TriError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TriError::CountMismatch { a, b } => write!(f, "{a} points in A but {b} in B"),
            TriError::NonFinite { index } => write!(f, "point {index} is not finite"),
            TriError::Degenerate => write!(f, "need at least three distinct, non-collinear points"),
        }
    }
}

impl std::error::Error for TriError {}

/// Delaunay triangulation (Bowyer–Watson, exact predicates) of `points`; triangles are
/// counter-clockwise in the math sense (`orient2d > 0`). Duplicate points are skipped.
pub fn delaunay(points: &[DVec2]) -> Result<Vec<[usize; 3]>, TriError> {
    for (i, p) in points.iter().enumerate() {
        if !p.is_finite() {
            return Err(TriError::NonFinite { index: i });
        }
    }
    let n = points.len();
    if n < 3 {
        return Err(TriError::Degenerate);
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let c = 0.5 * (lo + hi);
    let r = (hi - lo).max_element().max(1.0) * 64.0;
    let mut pts = points.to_vec();
    pts.push(c + DVec2::new(-3.0 * r, -3.0 * r));
    pts.push(c + DVec2::new(3.0 * r, -3.0 * r));
    pts.push(c + DVec2::new(0.0, 3.0 * r));
    let mut tris: Vec<[usize; 3]> = vec![ccw(&pts, [n, n + 1, n + 2])];
    for i in 0..n {
        let p = pts[i];
        if points[..i].contains(&p) {
            continue;
        }
        let (bad, keep): (Vec<[usize; 3]>, Vec<[usize; 3]>) =
            tris.into_iter().partition(|t| incircle(pts[t[0]], pts[t[1]], pts[t[2]], p) > 0.0);
        tris = keep;
        // Boundary edges of the cavity: edges of bad triangles not shared by another one.
        let mut edges: Vec<(usize, usize)> = Vec::new();
        for t in &bad {
            for k in 0..3 {
                let e = (t[k], t[(k + 1) % 3]);
                if let Some(pos) = edges.iter().position(|&(a, b)| a == e.1 && b == e.0) {
                    edges.swap_remove(pos);
                } else {
                    edges.push(e);
                }
            }
        }
        for (a, b) in edges {
            if orient2d(pts[a], pts[b], p) != 0.0 {
                tris.push(ccw(&pts, [a, b, i]));
            }
        }
    }
    let out: Vec<[usize; 3]> = tris.into_iter().filter(|t| t.iter().all(|&v| v < n)).collect();
    if out.is_empty() { Err(TriError::Degenerate) } else { Ok(out) }
}

fn ccw(p: &[DVec2], t: [usize; 3]) -> [usize; 3] {
    if orient2d(p[t[0]], p[t[1]], p[t[2]]) < 0.0 { [t[0], t[2], t[1]] } else { t }
}

/// Whether a pixel centre `c` on the edge `a → b` of a counter-clockwise triangle belongs
/// to it (the tie rule of the module doc).
#[inline]
fn owns_edge(a: DVec2, b: DVec2) -> bool {
    let d = b - a;
    d.y < 0.0 || (d.y == 0.0 && d.x > 0.0)
}

/// Whether the triangle `t` (counter-clockwise) owns the point `c` under the rule.
#[inline]
fn covers(t: [DVec2; 3], c: DVec2) -> bool {
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let e = orient2d(a, b, c);
        if e < 0.0 || (e == 0.0 && !owns_edge(a, b)) {
            return false;
        }
    }
    true
}

/// The affine map taking triangle `from` to triangle `to` (as `(origin, ex, ey)` columns):
/// `x ↦ to₀ + M (x − from₀)`.
fn affine(from: [DVec2; 3], to: [DVec2; 3]) -> Option<(DVec2, DVec2, DVec2, DVec2)> {
    let (u, v) = (from[1] - from[0], from[2] - from[0]);
    let det = u.x * v.y - u.y * v.x;
    if det == 0.0 {
        return None;
    }
    let (u2, v2) = (to[1] - to[0], to[2] - to[0]);
    // M = [u2 v2] [u v]⁻¹
    let inv = [[v.y / det, -v.x / det], [-u.y / det, u.x / det]];
    let cx = DVec2::new(u2.x * inv[0][0] + v2.x * inv[1][0], u2.y * inv[0][0] + v2.y * inv[1][0]);
    let cy = DVec2::new(u2.x * inv[0][1] + v2.x * inv[1][1], u2.y * inv[0][1] + v2.y * inv[1][1]);
    Some((from[0], to[0], cx, cy))
}

/// A point-correspondence morph over a Delaunay triangulation.
#[derive(Clone, Debug)]
pub struct TriangleMorph {
    a: Vec<DVec2>,
    b: Vec<DVec2>,
    tris: Vec<[usize; 3]>,
    /// `s(t)`.
    pub warp_curve: Curve,
    /// `α(t)` and the blend.
    pub dissolve: Dissolve,
    /// Reconstruction filter.
    pub sampling: Sampling,
}

/// A triangle-morph frame.
#[derive(Clone, Debug)]
pub struct TriFrame {
    /// The frame.
    pub image: Raster,
    /// Triangles that are inverted (folded) in the in-between frame relative to A or B.
    pub folded: Vec<usize>,
}

impl TriangleMorph {
    /// Points `a[i]` in image A correspond to `b[i]` in B (image coordinates); the corners of
    /// a `width × height` frame are added to both.
    pub fn new(
        a: &[DVec2],
        b: &[DVec2],
        width: u32,
        height: u32,
    ) -> Result<TriangleMorph, TriError> {
        if a.len() != b.len() {
            return Err(TriError::CountMismatch { a: a.len(), b: b.len() });
        }
        let (w, h) = (width as f64, height as f64);
        let corners = [DVec2::ZERO, DVec2::new(w, 0.0), DVec2::new(w, h), DVec2::new(0.0, h)];
        let a: Vec<DVec2> = corners.iter().copied().chain(a.iter().copied()).collect();
        let b: Vec<DVec2> = corners.iter().copied().chain(b.iter().copied()).collect();
        for (i, (p, q)) in a.iter().zip(&b).enumerate() {
            if !(p.is_finite() && q.is_finite()) {
                return Err(TriError::NonFinite { index: i.saturating_sub(4) });
            }
        }
        let avg: Vec<DVec2> = a.iter().zip(&b).map(|(p, q)| 0.5 * (*p + *q)).collect();
        let tris = delaunay(&avg)?;
        Ok(TriangleMorph {
            a,
            b,
            tris,
            warp_curve: Curve::Linear,
            dissolve: Dissolve::default(),
            sampling: Sampling::Bilinear,
        })
    }

    /// The triangles (indices into the point lists, the 4 corners first).
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.tris
    }

    /// For every pixel of a `width × height` frame with the in-between points at `s`, the
    /// index of the triangle that owns it (`None` outside all triangles).
    pub fn owners(&self, width: u32, height: u32, s: f64) -> Vec<Option<usize>> {
        let mid = self.points_at(s);
        let w = width as usize;
        let mut out = vec![None; w * height as usize];
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| self.owners_row(&mid, y, row));
        out
    }

    fn points_at(&self, s: f64) -> Vec<DVec2> {
        if s == 0.0 {
            return self.a.clone();
        }
        if s == 1.0 {
            return self.b.clone();
        }
        self.a.iter().zip(&self.b).map(|(p, q)| (1.0 - s) * *p + s * *q).collect()
    }

    fn owners_row(&self, mid: &[DVec2], y: usize, row: &mut [Option<usize>]) {
        let cy = y as f64 + 0.5;
        for (ti, t) in self.tris.iter().enumerate() {
            let tri = [mid[t[0]], mid[t[1]], mid[t[2]]];
            if orient2d(tri[0], tri[1], tri[2]) <= 0.0 {
                continue; // folded or flat in this frame: owned by no pixel
            }
            let (y0, y1) = (
                tri.iter().map(|p| p.y).fold(f64::INFINITY, f64::min),
                tri.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max),
            );
            if cy < y0 || cy > y1 {
                continue;
            }
            let x0 = tri.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
            let x1 = tri.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
            let j0 = ((x0 - 0.5).ceil().max(0.0) as usize).min(row.len());
            let j1 = (((x1 - 0.5).floor() + 1.0).max(0.0) as usize).min(row.len());
            for (j, o) in row.iter_mut().enumerate().take(j1).skip(j0) {
                if covers(tri, DVec2::new(j as f64 + 0.5, cy)) {
                    *o = Some(ti);
                }
            }
        }
    }

    /// The frame at `t`.
    pub fn frame(&self, a: &Raster, b: &Raster, t: f64) -> Result<TriFrame, MorphError> {
        check_sizes(a, b)?;
        if !t.is_finite() {
            return Err(MorphError::BadTime { t });
        }
        let s = self.warp_curve.eval(t);
        let alpha = self.dissolve.alpha(t);
        if self.dissolve.map.is_none() && s == 0.0 && alpha <= 0.0 {
            return Ok(TriFrame { image: a.clone(), folded: Vec::new() });
        }
        if self.dissolve.map.is_none() && s == 1.0 && alpha >= 1.0 {
            return Ok(TriFrame { image: b.clone(), folded: Vec::new() });
        }
        let mid = self.points_at(s);
        let tri = |p: &[DVec2], t: &[usize; 3]| [p[t[0]], p[t[1]], p[t[2]]];
        let mut folded = Vec::new();
        let maps: Vec<_> = self
            .tris
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let (m, ta, tb) = (tri(&mid, t), tri(&self.a, t), tri(&self.b, t));
                let o = |x: [DVec2; 3]| orient2d(x[0], x[1], x[2]);
                if o(m) <= 0.0 || o(ta) <= 0.0 || o(tb) <= 0.0 {
                    folded.push(i);
                }
                (affine(m, ta), affine(m, tb))
            })
            .collect();
        let (ta, tb) = (Texture::new(a, Border::Clamp), Texture::new(b, Border::Clamp));
        let w = a.width() as usize;
        let mut out = a.clone();
        out.pixels_mut().par_chunks_mut(w).enumerate().for_each_init(
            || (vec![None; w], vec![0.0f32; w]),
            |(own, al), (y, row)| {
                own.fill(None);
                self.owners_row(&mid, y, own);
                self.dissolve.alpha_row(t, y, al);
                for (j, o) in row.iter_mut().enumerate() {
                    let c = DVec2::new(j as f64 + 0.5, y as f64 + 0.5);
                    let apply = |m: Option<(DVec2, DVec2, DVec2, DVec2)>| match m {
                        Some((f0, t0, cx, cy)) => {
                            let d = c - f0;
                            t0 + cx * d.x + cy * d.y
                        }
                        None => c,
                    };
                    let (pa, pb) = match own[j] {
                        Some(ti) => (apply(maps[ti].0), apply(maps[ti].1)),
                        None => (c, c),
                    };
                    let ca = ta.sample(self.sampling, (pa.x - 0.5) as f32, (pa.y - 0.5) as f32);
                    let cb = tb.sample(self.sampling, (pb.x - 0.5) as f32, (pb.y - 0.5) as f32);
                    *o = blend_px(ca, cb, al[j], self.dissolve.space);
                }
            },
        );
        Ok(TriFrame { image: out, folded })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn some_points() -> Vec<DVec2> {
        let mut s = 12345u64;
        let mut r = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..40).map(|_| DVec2::new(2.0 + 60.0 * r(), 2.0 + 44.0 * r())).collect()
    }

    #[test]
    fn delaunay_is_empty_circle_and_covers_hull_area() {
        let p = some_points();
        let t = delaunay(&p).unwrap();
        for tri in &t {
            assert!(orient2d(p[tri[0]], p[tri[1]], p[tri[2]]) > 0.0);
            for (i, q) in p.iter().enumerate() {
                if !tri.contains(&i) {
                    assert!(incircle(p[tri[0]], p[tri[1]], p[tri[2]], *q) <= 0.0);
                }
            }
        }
        // Euler: a triangulation of n points with h on the hull has 2n − 2 − h triangles.
        assert!(t.len() >= p.len() - 2);
        assert!(delaunay(&[DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0)]).is_err());
    }

    #[test]
    fn every_pixel_is_owned_by_exactly_one_triangle() {
        // Points on pixel centres and on a lattice make many centres lie exactly on edges.
        let mut p: Vec<DVec2> = (0..5)
            .flat_map(|i| {
                (0..4).map(move |j| {
                    DVec2::new(8.0 + 12.0 * i as f64 + 0.5, 6.0 + 10.0 * j as f64 + 0.5)
                })
            })
            .collect();
        p.extend(some_points().into_iter().take(10));
        let m = TriangleMorph::new(&p, &p, 64, 48).unwrap();
        let mid = m.points_at(0.5);
        for y in 0..48 {
            for x in 0..64 {
                let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let n =
                    m.tris.iter().filter(|t| covers([mid[t[0]], mid[t[1]], mid[t[2]]], c)).count();
                assert_eq!(n, 1, "pixel {x},{y} owned {n} times");
            }
        }
        assert!(m.owners(64, 48, 0.5).iter().all(Option::is_some));
    }

    #[test]
    fn triangle_morph_is_exact_at_ends_and_affine_inside() {
        let w = 32;
        let img = Raster::from_pixels(
            w,
            w,
            (0..w * w).map(|i| [(i % w) as f32 / 32.0, (i / w) as f32 / 32.0, 0.0, 1.0]).collect(),
        )
        .unwrap();
        let a = vec![DVec2::new(10.0, 10.0), DVec2::new(20.0, 12.0), DVec2::new(15.0, 22.0)];
        let b: Vec<DVec2> = a.iter().map(|p| *p + DVec2::new(2.0, 0.0)).collect();
        let m = TriangleMorph::new(&a, &b, w, w).unwrap();
        assert_eq!(m.frame(&img, &img, 0.0).unwrap().image, img);
        assert_eq!(m.frame(&img, &img, 1.0).unwrap().image, img);
        let f = m.frame(&img, &img, 0.5).unwrap();
        assert!(f.folded.is_empty());
        // The centroid of the inner triangle moved by 1 px: A sampled 1 px left, B 1 px right.
        let c = f.image.get(15, 14).unwrap();
        assert_close!(c[0], 15.0 / 32.0, 2e-3);
    }
}
