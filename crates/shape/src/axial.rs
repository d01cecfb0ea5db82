//! Axial slices (§4.4.3, Chen & Parent 1989).
//!
//! Each object gets an axis through its middle — a polyline (a *segmented axis*) whose
//! interior part is parameterised by arc length from 0 to 1 — and an *orientation vector*
//! perpendicular to it. At parameters `s_k = k/(n+1)`, `k = 1..=n`, the object is cut by the
//! plane through the axis point perpendicular to the axis segment there; every slice must be
//! a single contour, star-shaped with respect to the axis point (checked exactly with
//! `orient2d` on the contour's vertices), and consecutive slice planes must not cross inside
//! the object (every contour point of slice k must lie below plane k + 1). Rays at angles
//! `2πj/m` from the orientation vector (projected into the slice plane) sample each contour.
//! The samples of all slices, plus the two axis ends as caps, form one grid surface (the
//! lofted surface), the same for both objects, so the in-betweens are interpolated vertex by
//! vertex. Like the star method, the end shapes approximate the inputs.

use std::collections::HashMap;
use std::fmt;

use geom::predicates::orient2d;
use geom::{DVec2, DVec3, Mesh};

/// Why axial slicing failed.
#[derive(Clone, Debug, PartialEq)]
pub enum AxialError {
    /// The axis needs at least two distinct points.
    BadAxis,
    /// The orientation vector is parallel to the axis somewhere (or zero).
    BadOrientation,
    /// Fewer than 1 slice or 3 rays.
    TooFewSamples,
    /// A slice does not cut the object in exactly one contour.
    Contours {
        /// The slice, counted from 1.
        slice: usize,
        /// How many contours it has.
        count: usize,
    },
    /// A slice is not star-shaped from its axis point.
    NotStar {
        /// The slice, counted from 1.
        slice: usize,
    },
    /// Consecutive slice planes cross inside the object (segmented axis bends too sharply).
    SlicesCross {
        /// The lower slice of the two, counted from 1.
        slice: usize,
    },
    /// The axis does not pass through the object (for the automatic axis).
    AxisMissesObject,
}

impl fmt::Display for AxialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AxialError::BadAxis => write!(f, "the axis needs at least two distinct points"),
            AxialError::BadOrientation => {
                write!(f, "the orientation vector must not be parallel to the axis")
            }
            AxialError::TooFewSamples => {
                write!(f, "axial slicing needs at least 1 slice and 3 rays")
            }
            AxialError::Contours { slice, count } => write!(
                f,
                "slice {slice} cuts the object in {count} contours; every slice must be one contour (move the axis or use the sphere method)"
            ),
            AxialError::NotStar { slice } => write!(
                f,
                "slice {slice} is not star-shaped with respect to its axis point (move the axis or use the sphere method)"
            ),
            AxialError::SlicesCross { slice } => write!(
                f,
                "slice planes {slice} and {} cross inside the object; bend the segmented axis less",
                slice + 1
            ),
            AxialError::AxisMissesObject => {
                write!(f, "the automatic axis does not pass through the object")
            }
        }
    }
}

impl std::error::Error for AxialError {}

/// A (possibly segmented) axis with an orientation vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The polyline, from parameter 0 to parameter 1 (its ends should lie on the surface).
    pub points: Vec<DVec3>,
    /// A vector perpendicular to the axis: ray 0 of every slice points along its projection.
    pub orientation: DVec3,
}

impl Axis {
    /// The automatic axis of `mesh`: the line through the bounding-box centre along the
    /// box's longest side, clipped to the mesh (first and last crossing); the orientation is
    /// the box's second-longest side.
    pub fn automatic(mesh: &Mesh) -> Result<Axis, AxialError> {
        let bb = mesh.aabb();
        let size = bb.size();
        let mut dims = [0usize, 1, 2];
        dims.sort_by(|&a, &b| size[b].total_cmp(&size[a]).then(a.cmp(&b)));
        let mut d = DVec3::ZERO;
        d[dims[0]] = 1.0;
        let mut o = DVec3::ZERO;
        o[dims[1]] = 1.0;
        let c = bb.center();
        let mut ts = Vec::new();
        for t in mesh.triangles() {
            let [a, b, e] = t.map(|i| mesh.positions[i as usize]);
            // Möller–Trumbore on the full line.
            let e1 = b - a;
            let e2 = e - a;
            let p = d.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-300 {
                continue;
            }
            let s = c - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = d.dot(q) / det;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                ts.push(e2.dot(q) / det);
            }
        }
        let (lo, hi) =
            ts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| (l.min(t), h.max(t)));
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(AxialError::AxisMissesObject);
        }
        Ok(Axis { points: vec![c + d * lo, c + d * hi], orientation: o })
    }

    fn length(&self) -> f64 {
        self.points.windows(2).map(|w| w[0].distance(w[1])).sum()
    }

    /// Point and unit direction at arc-length parameter `s ∈ [0, 1]`.
    fn at(&self, s: f64) -> (DVec3, DVec3) {
        let total = self.length();
        let mut left = s * total;
        for w in self.points.windows(2) {
            let l = w[0].distance(w[1]);
            if left <= l || std::ptr::eq(w, self.points.windows(2).last().unwrap_or(w)) {
                let d = (w[1] - w[0]) / l;
                return (w[0] + d * left.min(l), d);
            }
            left -= l;
        }
        let n = self.points.len();
        (self.points[n - 1], (self.points[n - 1] - self.points[n - 2]).normalize())
    }
}

/// Triangles of the axial grid: `slices` rings of `rays` samples (vertex `1 + k·rays + j`),
/// cap vertex 0 at parameter 0 and cap vertex `1 + slices·rays` at parameter 1.
pub fn axial_triangles(slices: usize, rays: usize) -> Vec<[u32; 3]> {
    let v = |k: usize, j: usize| (1 + k * rays + j % rays) as u32;
    let top = (1 + slices * rays) as u32;
    let mut t = Vec::new();
    for j in 0..rays {
        t.push([0, v(0, j + 1), v(0, j)]);
        for k in 0..slices - 1 {
            t.push([v(k, j), v(k, j + 1), v(k + 1, j + 1)]);
            t.push([v(k, j), v(k + 1, j + 1), v(k + 1, j)]);
        }
        t.push([v(slices - 1, j), v(slices - 1, j + 1), top]);
    }
    t
}

/// Samples `mesh` along `axis` with `slices` slices of `rays` rays; the result is indexed as
/// in [`axial_triangles`].
pub fn axial_sample(
    mesh: &Mesh,
    axis: &Axis,
    slices: usize,
    rays: usize,
) -> Result<Vec<DVec3>, AxialError> {
    if slices < 1 || rays < 3 {
        return Err(AxialError::TooFewSamples);
    }
    if axis.points.len() < 2 || axis.points.windows(2).any(|w| w[0] == w[1]) {
        return Err(AxialError::BadAxis);
    }
    let tris = mesh.triangles();
    let n = axis.points.len();
    let mut out = Vec::with_capacity(2 + slices * rays);
    out.push(axis.points[0]);
    let planes: Vec<(DVec3, DVec3)> =
        (1..=slices).map(|k| axis.at(k as f64 / (slices + 1) as f64)).collect();
    let mut contours: Vec<Vec<DVec3>> = Vec::with_capacity(slices);
    for (k, &(c, nrm)) in planes.iter().enumerate() {
        let slice = k + 1;
        let u0 = axis.orientation - nrm * nrm.dot(axis.orientation);
        if u0.length() < 1e-9 * axis.orientation.length() || axis.orientation == DVec3::ZERO {
            return Err(AxialError::BadOrientation);
        }
        let u = u0.normalize();
        let v = nrm.cross(u);
        // Plane cut: one segment per crossed triangle, endpoints keyed by the cut edge.
        let side = |p: DVec3| nrm.dot(p - c) >= 0.0;
        let mut pt: HashMap<(u32, u32), DVec3> = HashMap::new();
        let mut next: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for t in &tris {
            let s = t.map(|i| side(mesh.positions[i as usize]));
            if s[0] == s[1] && s[1] == s[2] {
                continue;
            }
            let mut ends = Vec::with_capacity(2);
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                if s[e] != s[(e + 1) % 3] {
                    let key = (a.min(b), a.max(b));
                    let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
                    let (da, db) = (nrm.dot(pa - c), nrm.dot(pb - c));
                    pt.entry(key).or_insert_with(|| pa + (pb - pa) * (da / (da - db)));
                    // Going around the face: from the edge entering the upper side.
                    ends.push((key, s[e]));
                }
            }
            if ends.len() == 2 {
                let (from, to) =
                    if ends[0].1 { (ends[1].0, ends[0].0) } else { (ends[0].0, ends[1].0) };
                next.insert(from, to);
            }
        }
        // Chain into loops.
        let mut keys: Vec<(u32, u32)> = next.keys().copied().collect();
        keys.sort_unstable();
        let mut seen: HashMap<(u32, u32), bool> = HashMap::new();
        let mut loops: Vec<Vec<DVec3>> = Vec::new();
        for &k0 in &keys {
            if seen.contains_key(&k0) {
                continue;
            }
            let mut lp = Vec::new();
            let mut cur = k0;
            while seen.insert(cur, true).is_none() {
                lp.push(pt[&cur]);
                match next.get(&cur) {
                    Some(&nx) => cur = nx,
                    None => break,
                }
            }
            loops.push(lp);
        }
        if loops.len() != 1 {
            return Err(AxialError::Contours { slice, count: loops.len() });
        }
        let mut lp = loops.pop().unwrap_or_default();
        // A plane through a mesh vertex cuts each of its edges to the other side at that
        // vertex: the contour repeats the point. Repeats are dropped (cyclically), so the
        // exact star test below sees one segment per contour edge, not a zero-length one.
        lp.dedup();
        while lp.len() > 1 && lp.first() == lp.last() {
            lp.pop();
        }
        let to2 = |p: DVec3| DVec2::new(u.dot(p - c), v.dot(p - c));
        let q: Vec<DVec2> = lp.iter().map(|&p| to2(p)).collect();
        let m = q.len();
        let sign0 = orient2d(DVec2::ZERO, q[0], q[1 % m]);
        let star = m >= 3
            && (0..m).all(|i| {
                let s = orient2d(DVec2::ZERO, q[i], q[(i + 1) % m]);
                s != 0.0 && (s > 0.0) == (sign0 > 0.0)
            });
        if !star {
            return Err(AxialError::NotStar { slice });
        }
        for j in 0..rays {
            let th = std::f64::consts::TAU * j as f64 / rays as f64;
            let r = DVec2::new(th.cos(), th.sin());
            // The segment whose ends are on opposite sides of the ray's line, in front.
            let mut hit = None;
            for i in 0..m {
                let (a, b) = (q[i], q[(i + 1) % m]);
                let sa = orient2d(DVec2::ZERO, r, a);
                let sb = orient2d(DVec2::ZERO, r, b);
                if (sa <= 0.0 && sb > 0.0) || (sa > 0.0 && sb <= 0.0) {
                    let w = sa / (sa - sb);
                    let p = a + (b - a) * w;
                    if p.dot(r) > 0.0 {
                        hit = Some(lp[i] + (lp[(i + 1) % m] - lp[i]) * w);
                        break;
                    }
                }
            }
            match hit {
                Some(h) => out.push(h),
                None => return Err(AxialError::NotStar { slice }),
            }
        }
        contours.push(lp);
    }
    for k in 0..slices.saturating_sub(1) {
        let (c1, n1) = planes[k + 1];
        if contours[k].iter().any(|p| n1.dot(*p - c1) >= 0.0) {
            return Err(AxialError::SlicesCross { slice: k + 1 });
        }
    }
    out.push(axis.points[n - 1]);
    // Orientation: the grid must face outward; rays turn counter-clockwise about the axis.
    let m = Mesh::from_triangles(out.clone(), &axial_triangles(slices, rays))
        .map_err(|_| AxialError::BadAxis)?;
    if m.signed_volume() < 0.0 {
        // Mirror the ray order (j → −j) so that the fixed triangles face outward.
        let mut fixed = out.clone();
        for k in 0..slices {
            for j in 0..rays {
                fixed[1 + k * rays + j] = out[1 + k * rays + (rays - j) % rays];
            }
        }
        return Ok(fixed);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axial_sphere_samples_lie_on_the_sphere_facets() {
        let m = Mesh::icosphere(1.0, 4);
        let axis = Axis::automatic(&m).unwrap();
        let p = axial_sample(&m, &axis, 16, 24).unwrap();
        let g = Mesh::from_triangles(p.clone(), &axial_triangles(16, 24)).unwrap();
        assert!(g.signed_volume() > 0.0);
        for q in &p {
            let r = q.length();
            assert!(r <= 1.0 + 1e-12 && r > 0.99, "{r}");
        }
    }

    /// A slice plane through mesh vertices: the octahedron's middle slice (the plane z = 0
    /// holds four of its vertices) is the square of those vertices, each cut twice (once per
    /// edge to the lower side). The repeated points used to fail the star test.
    #[test]
    fn axial_slice_through_vertices_is_star() {
        let pos = vec![DVec3::X, DVec3::Y, DVec3::NEG_X, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z];
        let tris: Vec<[u32; 3]> =
            (0..4u32).flat_map(|i| [[i, (i + 1) % 4, 4], [(i + 1) % 4, i, 5]]).collect();
        let m = Mesh::from_triangles(pos, &tris).unwrap();
        assert!(m.signed_volume() > 0.0);
        let axis = Axis { points: vec![DVec3::NEG_Z, DVec3::Z], orientation: DVec3::X };
        let p = axial_sample(&m, &axis, 1, 8).unwrap();
        // Ray 0 along +x meets the vertex (1, 0, 0); ray 1 (45°) the midpoint of the square's
        // side from (1, 0, 0) to (0, 1, 0).
        let c = std::f64::consts::FRAC_1_SQRT_2;
        let s: f64 = p[1..9].iter().map(|q| q.z.abs()).sum();
        assert_eq!(s, 0.0);
        assert!((p[1] - DVec3::X).length() < 1e-15, "{:?}", p[1]);
        let d = p[2] / p[2].length();
        assert!((d - DVec3::new(c, c, 0.0)).length() < 1e-15 && (p[2].length() - c).abs() < 1e-15);
    }

    #[test]
    fn axial_refuses_two_contours_naming_the_slice() {
        // A torus (tube radius 0.3 around the unit circle) sliced along a diameter: planes
        // x = −1.04 and −0.78 cut the tube once; x = −0.52 (slice 3) cuts it twice.
        let t = Mesh::torus(1.0, 0.3, 32, 12).triangulated();
        let axis = Axis {
            points: vec![DVec3::new(-1.3, 0.0, 0.0), DVec3::new(1.3, 0.0, 0.0)],
            orientation: DVec3::Y,
        };
        let e = axial_sample(&t, &axis, 9, 16).unwrap_err();
        assert!(matches!(e, AxialError::Contours { slice: 3, count: 2 }), "{e:?}");
    }
}
