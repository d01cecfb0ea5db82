//! Correspondence control (§4.4.4: "user control over which parts map to each other"): an
//! affine alignment of B onto A before mapping, a rotation of B's sphere map towards A's, and
//! landmark pairs fixed on the sphere so that each becomes one shared vertex of the merge.
//!
//! * [`affine_alignment`]: least squares from 4 or more landmark pairs, otherwise the map of
//!   B's bounding box onto A's (per-axis scale and translation).
//! * [`align_sphere_map`]: B's sphere points are rotated by the rotation that best matches
//!   corresponding sphere points (landmarks, or every sampled B vertex with its nearest A vertex
//!   after the affine alignment): Kabsch's problem, solved by the polar factor of
//!   `Σ a bᵀ`. With 4 or more landmarks, B's map is then warped by the map of the sphere that
//!   is linear on each triangle of the landmarks' spherical triangulation (the convex hull of
//!   either point set, when it is positive at both; an extra pair opposite the means when all
//!   lie in one hemisphere; else all landmarks but one) and carries B's landmarks onto A's; it
//!   moves whole regions at once, so it works on Tutte maps that squeeze parts of the object
//!   into tiny regions. The landmarks it does not place are each *dragged* onto their A
//!   landmark by small smooth local
//!   rotations (support radius below the distance to every other landmark, so placed ones stay;
//!   step below half the radius, so each step is injective), every step re-checked with exact
//!   orientation signs, and finally copied bitwise onto the A point. The result passes the full
//!   certificate of [`certify_embedding`] or an error is returned.
//!
//! With coincident landmark points the merge resolves the coincidence by symbolic perturbation
//! and then joins the landmark's A vertex and B vertex into one vertex that keeps both original
//! positions ([`Provenance::Both`](crate::Provenance::Both)).

use std::fmt;

use geom::{DMat3, DQuat, DVec3, Mesh};

use crate::polar::polar_decomposition;
use crate::sos::det3_sign;
use crate::sphere::{SphereMap, SphereMapError, certify_embedding};

/// Most landmark pairs accepted.
pub const MAX_LANDMARKS: usize = 32;

/// Why landmarks could not be honoured.
#[derive(Clone, Debug, PartialEq)]
pub enum LandmarkError {
    /// More than [`MAX_LANDMARKS`] pairs.
    TooMany {
        /// How many were given.
        count: usize,
    },
    /// A vertex index is out of range.
    OutOfRange {
        /// The pair.
        pair: usize,
        /// `"A"` or `"B"`.
        object: &'static str,
        /// The index.
        vertex: u32,
        /// Vertices of that object.
        vertices: usize,
    },
    /// A vertex appears in two pairs.
    Repeated {
        /// The second pair using it.
        pair: usize,
        /// `"A"` or `"B"`.
        object: &'static str,
    },
    /// The landmark could not be moved to its partner on the sphere without folding the map
    /// (it would pass too close to another landmark, or the map is too distorted there).
    Unreachable {
        /// The pair.
        pair: usize,
    },
    /// The final map failed its certificate.
    Certificate(SphereMapError),
}

impl fmt::Display for LandmarkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LandmarkError::TooMany { count } => {
                write!(f, "{count} landmark pairs; at most {MAX_LANDMARKS} are supported")
            }
            LandmarkError::OutOfRange { pair, object, vertex, vertices } => write!(
                f,
                "landmark pair {pair}: vertex {vertex} of {object} is out of range ({vertices} vertices)"
            ),
            LandmarkError::Repeated { pair, object } => {
                write!(f, "landmark pair {pair}: its vertex of {object} is used by an earlier pair")
            }
            LandmarkError::Unreachable { pair } => write!(
                f,
                "landmark pair {pair}: its B vertex cannot be moved onto its A vertex on the sphere without folding the map (another landmark is in the way)"
            ),
            LandmarkError::Certificate(e) => write!(f, "after placing the landmarks: {e}"),
        }
    }
}

impl std::error::Error for LandmarkError {}

/// An affine map `p ↦ linear · p + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// The linear part.
    pub linear: DMat3,
    /// The translation.
    pub translation: DVec3,
}

impl Affine {
    /// The identity.
    pub const IDENTITY: Affine = Affine { linear: DMat3::IDENTITY, translation: DVec3::ZERO };

    /// Image of `p`.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.linear * p + self.translation
    }

    /// `mesh` with every position mapped (same faces).
    pub fn mesh(&self, mesh: &Mesh) -> Mesh {
        let mut m = mesh.clone();
        for p in &mut m.positions {
            *p = self.apply(*p);
        }
        m
    }
}

/// Checks landmark pairs `(vertex of A, vertex of B)`.
pub fn check_landmarks(
    landmarks: &[(u32, u32)],
    vertices_a: usize,
    vertices_b: usize,
) -> Result<(), LandmarkError> {
    if landmarks.len() > MAX_LANDMARKS {
        return Err(LandmarkError::TooMany { count: landmarks.len() });
    }
    for (k, &(x, y)) in landmarks.iter().enumerate() {
        for (object, v, n) in [("A", x, vertices_a), ("B", y, vertices_b)] {
            if v as usize >= n {
                return Err(LandmarkError::OutOfRange { pair: k, object, vertex: v, vertices: n });
            }
        }
        if landmarks[..k].iter().any(|p| p.0 == x) {
            return Err(LandmarkError::Repeated { pair: k, object: "A" });
        }
        if landmarks[..k].iter().any(|p| p.1 == y) {
            return Err(LandmarkError::Repeated { pair: k, object: "B" });
        }
    }
    Ok(())
}

/// The affine map that aligns `b` with `a`: least squares on the landmark positions when
/// there are at least 4 pairs spanning space, otherwise B's bounding box onto A's (per-axis
/// scale, flat axes keep scale 1). Landmarks must be valid ([`check_landmarks`]).
pub fn affine_alignment(a: &Mesh, b: &Mesh, landmarks: &[(u32, u32)]) -> Affine {
    if landmarks.len() >= 4 {
        let pts: Vec<(DVec3, DVec3)> = landmarks
            .iter()
            .map(|&(i, j)| (a.positions[i as usize], b.positions[j as usize]))
            .collect();
        let n = pts.len() as f64;
        let ca = pts.iter().map(|p| p.0).sum::<DVec3>() / n;
        let cb = pts.iter().map(|p| p.1).sum::<DVec3>() / n;
        // Minimise Σ |L (b − cb) − (a − ca)|²: L = (Σ a' b'ᵀ)(Σ b' b'ᵀ)⁻¹.
        let mut sab = DMat3::ZERO;
        let mut sbb = DMat3::ZERO;
        for &(pa, pb) in &pts {
            let (x, y) = (pa - ca, pb - cb);
            sab += outer(x, y);
            sbb += outer(y, y);
        }
        let scale = sbb.x_axis.x + sbb.y_axis.y + sbb.z_axis.z;
        if scale > 0.0 && sbb.determinant().abs() > 1e-9 * scale.powi(3) {
            let linear = sab * sbb.inverse();
            if linear.is_finite() && linear.determinant() > 0.0 {
                return Affine { linear, translation: ca - linear * cb };
            }
        }
    }
    let (ba, bb) = (a.aabb(), b.aabb());
    let (ea, eb) = (ba.max - ba.min, bb.max - bb.min);
    let s = |x: f64, y: f64| if x > 0.0 && y > 0.0 { x / y } else { 1.0 };
    let linear = DMat3::from_diagonal(DVec3::new(s(ea.x, eb.x), s(ea.y, eb.y), s(ea.z, eb.z)));
    let (ma, mb) = ((ba.min + ba.max) * 0.5, (bb.min + bb.max) * 0.5);
    Affine { linear, translation: ma - linear * mb }
}

fn outer(x: DVec3, y: DVec3) -> DMat3 {
    DMat3::from_cols(x * y.x, x * y.y, x * y.z)
}

/// Rotates and warps `map_b` (of mesh B) towards `map_a` (of mesh `a`) as described in the
/// module docs. `b_aligned` are B's positions after [`affine_alignment`] (used to pair B
/// vertices with their nearest A vertices when there are no landmarks).
pub fn align_sphere_map(
    map_a: &SphereMap,
    a: &Mesh,
    map_b: &SphereMap,
    b_aligned: &[DVec3],
    landmarks: &[(u32, u32)],
) -> Result<SphereMap, LandmarkError> {
    check_landmarks(landmarks, map_a.points.len(), map_b.points.len())?;
    let unit = |p: DVec3| p.normalize_or_zero();
    // 1. Rotation (Kabsch).
    let pairs: Vec<(DVec3, DVec3)> = if landmarks.is_empty() {
        let n = b_aligned.len();
        let stride = n.div_ceil(512).max(1);
        (0..n)
            .step_by(stride)
            .map(|j| {
                let q = b_aligned[j];
                let i = (0..a.positions.len())
                    .min_by(|&x, &y| {
                        a.positions[x]
                            .distance_squared(q)
                            .total_cmp(&a.positions[y].distance_squared(q))
                    })
                    .unwrap_or(0);
                (unit(map_a.points[i]), unit(map_b.points[j]))
            })
            .collect()
    } else {
        landmarks
            .iter()
            .map(|&(i, j)| (unit(map_a.points[i as usize]), unit(map_b.points[j as usize])))
            .collect()
    };
    let h = pairs.iter().fold(DMat3::ZERO, |m, &(x, y)| m + outer(x, y));
    let mut points = map_b.points.clone();
    if let Some((r, _)) = polar_decomposition(h) {
        let q = DQuat::from_mat3(&r).normalize();
        let rotated: Vec<DVec3> = points.iter().map(|p| q * *p).collect();
        if certify_embedding(&rotated, &map_b.triangles).is_ok() {
            points = rotated;
        }
    }
    // 2. With 4 or more landmarks, a piecewise-linear warp of the sphere carrying B's landmarks
    // onto A's (exact on the landmarks, certified afterwards): with all of them, else with all
    // but one. Landmarks it does not place are then dragged into place one after the other.
    let mut placed = vec![false; landmarks.len()];
    if landmarks.len() >= 4 {
        let n = landmarks.len();
        let subsets = std::iter::once(None).chain((0..n).rev().map(Some));
        for skip in subsets {
            if n - usize::from(skip.is_some()) < 4 {
                continue;
            }
            let used: Vec<usize> = (0..n).filter(|&k| Some(k) != skip).collect();
            let src: Vec<DVec3> =
                used.iter().map(|&k| unit(points[landmarks[k].1 as usize])).collect();
            let dst: Vec<DVec3> =
                used.iter().map(|&k| map_a.points[landmarks[k].0 as usize]).collect();
            let Some(mut warped) = landmark_warp(&points, &src, &dst) else { continue };
            for &k in &used {
                let (ia, jb) = landmarks[k];
                warped[jb as usize] = map_a.points[ia as usize];
            }
            if certify_embedding(&warped, &map_b.triangles).is_ok() {
                points = warped;
                used.iter().for_each(|&k| placed[k] = true);
                break;
            }
        }
    }
    // Landmarks dragged into place, one after the other.
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); points.len()];
    for (f, t) in map_b.triangles.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f as u32);
        }
    }
    for (k, &(ia, jb)) in landmarks.iter().enumerate() {
        if placed[k] {
            continue;
        }
        let target = unit(map_a.points[ia as usize]);
        let others: Vec<DVec3> = landmarks
            .iter()
            .enumerate()
            .filter(|&(m, _)| m != k)
            .map(|(_, &(_, j))| unit(points[j as usize]))
            .collect();
        let mut steps = 0;
        loop {
            let c = unit(points[jb as usize]);
            let theta = c.angle_between(target);
            if theta < 1e-12 {
                break;
            }
            let clearance = others.iter().map(|o| c.angle_between(*o)).fold(1.5f64, f64::min);
            let rho = 0.9 * clearance;
            let axis = c.cross(target).normalize_or_zero();
            if axis == DVec3::ZERO || rho < 1e-9 {
                return Err(LandmarkError::Unreachable { pair: k });
            }
            let mut delta = theta.min(0.45 * rho);
            let mut placed = false;
            for _ in 0..20 {
                let mut trial = points.clone();
                let mut moved = Vec::new();
                for (v, p) in points.iter().enumerate() {
                    let d = unit(*p).angle_between(c);
                    if d < rho {
                        let x = d / rho;
                        let w = (1.0 - x * x) * (1.0 - x * x);
                        trial[v] = DQuat::from_axis_angle(axis, delta * w) * *p;
                        moved.push(v);
                    }
                }
                let ok = moved.iter().all(|&v| {
                    faces_of[v].iter().all(|&f| {
                        let t = map_b.triangles[f as usize].map(|i| trial[i as usize]);
                        det3_sign(t[0], t[1], t[2]) > 0
                    })
                });
                if ok {
                    points = trial;
                    placed = true;
                    break;
                }
                delta *= 0.5;
            }
            steps += 1;
            if !placed || steps > 4000 {
                return Err(LandmarkError::Unreachable { pair: k });
            }
        }
        // Exactly onto the A point (the merge then sees one coincident vertex).
        let mut trial = points.clone();
        trial[jb as usize] = map_a.points[ia as usize];
        let ok = faces_of[jb as usize].iter().all(|&f| {
            let t = map_b.triangles[f as usize].map(|i| trial[i as usize]);
            det3_sign(t[0], t[1], t[2]) > 0
        });
        if !ok {
            return Err(LandmarkError::Unreachable { pair: k });
        }
        points = trial;
    }
    certify_embedding(&points, &map_b.triangles).map_err(LandmarkError::Certificate)?;
    Ok(SphereMap { points, triangles: map_b.triangles.clone(), method: map_b.method })
}

/// The triangles of the convex hull of sphere points `d` (all of its faces seen positively from
/// the origin), when the hull contains the origin strictly and no four points are co-circular
/// on a hull face: then it is a triangulation of the sphere with the points as vertices
/// (`2n − 4` faces). `None` otherwise.
fn spherical_hull(d: &[DVec3]) -> Option<Vec<[u32; 3]>> {
    let n = d.len();
    let mut faces = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                for t in [[i, j, k], [i, k, j]] {
                    let [a, b, c] = t.map(|x| d[x]);
                    if det3_sign(a, b, c) <= 0 {
                        continue;
                    }
                    let hull = (0..n)
                        .filter(|m| !t.contains(m))
                        .all(|m| geom::predicates::orient3d(a, b, c, d[m]) > 0.0);
                    if hull {
                        faces.push(t.map(|x| x as u32));
                    }
                }
            }
        }
    }
    (faces.len() == 2 * n - 4).then_some(faces)
}

/// Step 2 of [`align_sphere_map`]: the map of the sphere that is linear on each triangle of the
/// spherical triangulation of the landmark points `src` (B's) and carries it onto the same
/// triangulation of `dst` (A's), applied to `points`.
///
/// On a triangle with corners `s` and images `d` the map is `p ↦ [d][s]⁻¹ p`: it sends the
/// corners to the images, great arcs to great arcs and (with both triangles positive)
/// keeps every orientation sign, so B's faces inside one landmark triangle stay positive;
/// faces across landmark arcs are checked by the certificate of the caller. Neighbouring
/// pieces agree on their common arc, so the warp is a homeomorphism. Unlike dragging
/// landmarks one by one, it moves whole regions at once, so it also works on Tutte maps that
/// squeeze parts of the object into tiny regions (where dragging has no room).
///
/// `None` if the landmarks do not triangulate the sphere (all in one hemisphere, co-circular
/// quadruples) or the triangulation of `dst` is not positively oriented at `src`.
fn landmark_warp(points: &[DVec3], src: &[DVec3], dst: &[DVec3]) -> Option<Vec<DVec3>> {
    let mut src: Vec<DVec3> = src.iter().map(|p| p.normalize()).collect();
    let mut dst: Vec<DVec3> = dst.iter().map(|p| p.normalize()).collect();
    // The hull of either point set, if it is positively oriented at the other one too.
    let compatible = |src: &[DVec3], dst: &[DVec3]| {
        let valid = |faces: &[[u32; 3]], p: &[DVec3]| {
            faces
                .iter()
                .all(|f| det3_sign(p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]) > 0)
                && certify_embedding(p, faces).is_ok()
        };
        [spherical_hull(dst), spherical_hull(src)]
            .into_iter()
            .flatten()
            .find(|f| valid(f, src) && valid(f, dst))
    };
    let mut faces = compatible(&src, &dst);
    if faces.is_none() {
        // Landmarks within one hemisphere: one more corresponding pair, opposite their means.
        let ms = -src.iter().sum::<DVec3>().normalize_or_zero();
        let md = -dst.iter().sum::<DVec3>().normalize_or_zero();
        if ms != DVec3::ZERO && md != DVec3::ZERO {
            src.push(ms);
            dst.push(md);
            faces = compatible(&src, &dst);
        }
    }
    let faces = faces?;
    let dst_unit = dst;
    let maps: Vec<DMat3> = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| src[i as usize]);
            let [x, y, z] = f.map(|i| dst_unit[i as usize]);
            DMat3::from_cols(x, y, z) * DMat3::from_cols(a, b, c).inverse()
        })
        .collect();
    let mut last = 0usize;
    let mut out = Vec::with_capacity(points.len());
    for &p in points {
        let inside = |f: &[u32; 3]| {
            let [a, b, c] = f.map(|i| src[i as usize]);
            det3_sign(a, b, p) >= 0 && det3_sign(b, c, p) >= 0 && det3_sign(c, a, p) >= 0
        };
        if !inside(&faces[last]) {
            last = faces.iter().position(inside)?;
        }
        let q = maps[last] * p;
        if !q.is_finite() || q == DVec3::ZERO {
            return None;
        }
        out.push(q);
    }
    Some(out)
}
