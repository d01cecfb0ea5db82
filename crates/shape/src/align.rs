//! Correspondence control (§4.4.4: "user control over which parts map to each other"): an
//! affine alignment of B onto A before mapping, a rotation of B's sphere map towards A's, and
//! landmark pairs fixed on the sphere so that each becomes one shared vertex of the merge.
//!
//! * [`affine_alignment`]: least squares from 4 or more landmark pairs, otherwise the map of
//!   B's bounding box onto A's (per-axis scale and translation).
//! * [`align_sphere_map`]: B's sphere points are rotated by the rotation that best matches
//!   corresponding sphere points (landmarks, or every sampled B vertex with its nearest A vertex
//!   after the affine alignment): Kabsch's problem, solved by the polar factor of
//!   `Σ a bᵀ`. With landmarks, B's map is then carried by homeomorphisms of the sphere that
//!   take each B landmark onto its A landmark, each kept only if B's map stays certified:
//!   1. a **Möbius transformation** (conformal, so it keeps the shape of small faces), the
//!      three-point one of the triple of landmarks that brings all of them closest. It undoes
//!      the uneven scale of Tutte maps, which squeeze a protrusion (a dumbbell's bulb with its
//!      landmarks) into a tiny region of the sphere. Steps 2–3 start from it, else from half
//!      or a quarter of it (its powers), else from no Möbius map at all;
//!   2. a consistency check on the *surfaces* (`mirrored`): a mirrored set (most landmark
//!      triangles turn the other way on B than on A) is refused, naming a landmark pair; a set
//!      whose landmarks come in another cyclic order around each other on the two spheres is
//!      refused only if it cannot be placed;
//!   3. a **piecewise-linear warp** through a landmark triangulation positive at both ends,
//!      else the **flow** of a smooth field that moves each landmark along its great arc
//!      (`warp_landmarks`, `landmark_flow`); with [`align_with_landmarks`], before the flow,
//!      a **constrained embedding** of B: its mesh cut into landmark patches along edge paths
//!      that realise A's landmark triangulation, each patch Tutte-embedded onto its spherical
//!      triangle (`patches.rs`), which does not depend on B's own map at all;
//!   4. every B landmark copied bitwise onto its A point. The result passes the full
//!      certificate of [`certify_embedding`] or an error is returned.
//!
//! Research note shape.md §4.7.5 proposed the Möbius map for 3 landmarks with re-certification
//! and constraints in an optimisation for more; here the Möbius map only pre-aligns, and the
//! warp, the constrained embedding or the flow places all of them (up to [`MAX_LANDMARKS`]).
//!
//! With coincident landmark points the merge resolves the coincidence by symbolic perturbation
//! and then joins the landmark's A vertex and B vertex into one vertex that keeps both original
//! positions ([`Provenance::Both`](crate::Provenance::Both)).

use std::fmt;

use geom::{DMat2, DMat3, DQuat, DVec2, DVec3, Mesh};

use crate::patches::{Embedded, Target, embed_patches};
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
    /// (landmarks run into each other on the way, or the map is too distorted near it).
    Unreachable {
        /// The pair.
        pair: usize,
    },
    /// The landmarks come in another cyclic order on B's sphere than on A's around this pair:
    /// mirrored (A's landmark triangulation drawn through B's landmarks covers the sphere −1
    /// times), or reordered and impossible to place.
    Inconsistent {
        /// The first pair whose neighbouring landmarks are in another order around it.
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
                "landmark pair {pair}: its B vertex cannot be moved onto its A vertex on the sphere without folding the map (landmarks run into each other, or the map is too distorted there)"
            ),
            LandmarkError::Inconsistent { pair } => write!(
                f,
                "landmark pair {pair}: the landmarks around it come in another cyclic order on B than on A (mirrored or crossed pairs), so no orientation-preserving correspondence fits them"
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
/// module docs, keeping B's mesh. `b_aligned` are B's positions after [`affine_alignment`]
/// (used to pair B vertices with their nearest A vertices when there are no landmarks).
/// [`align_with_landmarks`] also cuts B's mesh into landmark patches when that is needed.
pub fn align_sphere_map(
    map_a: &SphereMap,
    a: &Mesh,
    map_b: &SphereMap,
    b_aligned: &[DVec3],
    landmarks: &[(u32, u32)],
) -> Result<SphereMap, LandmarkError> {
    align(map_a, a, None, map_b, b_aligned, landmarks).map(|(_, map)| map)
}

/// B prepared for the merge with A by [`align_with_landmarks`].
#[derive(Clone, Debug)]
pub struct AlignedB {
    /// B's mesh, or B's mesh with some edges split at their midpoints to make room for the
    /// landmark paths (the same surface: B's vertices first, with their indices and positions
    /// bitwise, then the midpoints).
    pub mesh: Mesh,
    /// Its certified sphere map, with every B landmark exactly at its A landmark's point.
    pub map: SphereMap,
    /// Whether `mesh` was subdivided.
    pub subdivided: bool,
}

/// [`align_sphere_map`] for mesh `b` (in its own coordinates; `b_aligned` are its positions
/// after [`affine_alignment`], of which `map_b` is the sphere map), which, when no warp of
/// B's own map places the landmarks, builds a *constrained embedding* of B instead: B's mesh
/// cut into landmark patches along edge paths that realise A's landmark triangulation, each
/// patch Tutte-embedded onto its spherical triangle (`patches.rs`; a few edges may be split
/// at their midpoints to make room for the paths). It does not depend on B's own map, so it
/// succeeds on the Tutte maps of protruding shapes (dumbbells, hands), whose faces are too
/// large or too thin for the warp and the flow. Merge A with the returned mesh and map.
pub fn align_with_landmarks(
    map_a: &SphereMap,
    a: &Mesh,
    b: &Mesh,
    map_b: &SphereMap,
    b_aligned: &[DVec3],
    landmarks: &[(u32, u32)],
) -> Result<AlignedB, LandmarkError> {
    let (mesh, map) = align(map_a, a, Some(b), map_b, b_aligned, landmarks)?;
    let subdivided = mesh.is_some();
    Ok(AlignedB { mesh: mesh.unwrap_or_else(|| b.clone()), map, subdivided })
}

/// [`align_sphere_map`] and, with `b`, [`align_with_landmarks`] (the subdivided mesh, if any).
fn align(
    map_a: &SphereMap,
    a: &Mesh,
    b: Option<&Mesh>,
    map_b: &SphereMap,
    b_aligned: &[DVec3],
    landmarks: &[(u32, u32)],
) -> Result<(Option<Mesh>, SphereMap), LandmarkError> {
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
    let mut mesh = None;
    let mut triangles = map_b.triangles.clone();
    // 2. Landmarks carried onto A's by warps of the whole sphere (module docs).
    if !landmarks.is_empty() {
        // Pre-alignments, in order: the fitted Möbius map, fractions of it (it bends great
        // arcs, which can flip the largest faces), none. Each certified one is tried until the
        // landmarks are placed; the first error is reported.
        let dst: Vec<DVec3> =
            landmarks.iter().map(|&(i, _)| unit(map_a.points[i as usize])).collect();
        let src: Vec<DVec3> = landmarks.iter().map(|&(_, j)| unit(points[j as usize])).collect();
        let mobius = Mobius::fit(&src, &dst);
        let starts: Vec<Vec<DVec3>> = [1.0, 0.5, 0.25]
            .into_iter()
            .filter_map(|s| mobius.and_then(|m| m.power(s)))
            .map(|m| points.iter().map(|&p| m.apply(p)).collect::<Vec<DVec3>>())
            .filter(|moved| certify_embedding(moved, &map_b.triangles).is_ok())
            .chain(std::iter::once(points.clone()))
            .collect();
        if let Some(pair) = mirrored(a, b_aligned, &map_b.triangles, landmarks, &dst) {
            return Err(LandmarkError::Inconsistent { pair });
        }
        let exact_dst: Vec<DVec3> =
            landmarks.iter().map(|&(i, _)| map_a.points[i as usize]).collect();
        let patches = b.map(|b| Patches { b, landmarks, dst: &exact_dst });
        let (m, p) = place_from_starts(&starts, &map_b.triangles, landmarks, &dst, patches)?;
        points = p;
        if let Some(m) = m {
            triangles = m.triangles();
            mesh = Some(m);
        }
        // Exactly onto the A points (the merge then sees one coincident vertex each).
        for &(ia, jb) in landmarks {
            points[jb as usize] = map_a.points[ia as usize];
        }
        if let Some(f) = first_flipped(&points, &triangles) {
            let t = triangles[f];
            let pair = landmarks.iter().position(|l| t.contains(&l.1)).unwrap_or(0);
            return Err(LandmarkError::Unreachable { pair });
        }
    }
    certify_embedding(&points, &triangles).map_err(LandmarkError::Certificate)?;
    Ok((mesh, SphereMap { points, triangles, method: map_b.method }))
}

/// The consistency check of [`align`]: the landmark pairs are *mirrored* when at least two
/// and more than two thirds of the voting triangles of A's landmark triangulation (at A's
/// unit landmark points `dst`; those with three landmark corners) turn the other way on B's
/// surface than on A's. A triangle's turn on a
/// surface is the sign of `(p₁ − p₀) × (p₂ − p₀) · n`, `n` the sum of the surface's vertex
/// normals at its corners (B at its aligned positions `b_pos`, faces `b_tris`). Sphere maps
/// are not used: a Tutte map can turn a landmark triangle over while the correspondence is
/// consistent, and any two sets of distinct points are related by an orientation-preserving
/// homeomorphism of the sphere, so only the surfaces tell a mirror image. Returns a pair of
/// the first flipped triangle.
fn mirrored(
    a: &Mesh,
    b_pos: &[DVec3],
    b_tris: &[[u32; 3]],
    landmarks: &[(u32, u32)],
    dst: &[DVec3],
) -> Option<usize> {
    let l = LandmarkTri::new(dst)?;
    let b = Mesh::from_triangles(b_pos.to_vec(), b_tris).ok()?;
    let (na, nb) = (a.vertex_normals(), b.vertex_normals());
    let turn = |pos: &[DVec3], nor: &[DVec3], v: [usize; 3]| {
        let [p, q, r] = v.map(|i| pos[i]);
        let n = nor[v[0]] + nor[v[1]] + nor[v[2]];
        (q - p).cross(r - p).normalize_or_zero().dot(n.normalize_or_zero())
    };
    let (mut flipped, mut kept, mut first) = (0usize, 0usize, None);
    for f in l.faces.iter().filter(|f| f.iter().all(|&k| (k as usize) < landmarks.len())) {
        let ka = f.map(|k| landmarks[k as usize].0 as usize);
        let kb = f.map(|k| landmarks[k as usize].1 as usize);
        let (sa, sb) = (turn(&a.positions, &na, ka), turn(b_pos, &nb, kb));
        // Triangles standing on edge on either surface do not vote.
        if sa.abs() < 0.1 || sb.abs() < 0.1 {
            continue;
        }
        if (sa > 0.0) == (sb > 0.0) {
            kept += 1;
        } else {
            flipped += 1;
            first.get_or_insert(f[0] as usize);
        }
    }
    (flipped >= 2 && flipped > 2 * kept).then_some(first).flatten()
}

/// What [`place_from_starts`] needs to cut B into landmark patches: B's mesh, the landmark
/// pairs and A's landmark points (bitwise).
#[derive(Clone, Copy)]
struct Patches<'a> {
    b: &'a Mesh,
    landmarks: &'a [(u32, u32)],
    dst: &'a [DVec3],
}

/// Step 2 of [`align`]: the landmarks placed from the first start (B's sphere points after a
/// pre-alignment) that allows it, by the first method that succeeds, in this order:
///
/// 1. the piecewise-linear warp of [`warp_landmarks`] from each start (B's mesh kept);
/// 2. with `patches`, the constrained embedding of `patches.rs`: B cut along edge paths
///    realising A's landmark triangulation, each patch Tutte-embedded onto its spherical
///    triangle (a few edges of B split where paths need room);
/// 3. the flow of [`landmark_flow`] from each start in turn (sharing [`FLOW_BUDGET`]).
///
/// Returns the subdivided mesh, if any, and the sphere points. When nothing works the error
/// names the first pair whose neighbours come in another cyclic order on the two spheres
/// ([`reordered`]) as inconsistent, else the pair where the flow got stuck.
fn place_from_starts(
    starts: &[Vec<DVec3>],
    tris: &[[u32; 3]],
    landmarks: &[(u32, u32)],
    dst: &[DVec3],
    patches: Option<Patches<'_>>,
) -> Result<(Option<Mesh>, Vec<DVec3>), LandmarkError> {
    let unit = |p: DVec3| p.normalize_or_zero();
    let srcs: Vec<Vec<DVec3>> = starts
        .iter()
        .map(|start| landmarks.iter().map(|&(_, j)| unit(start[j as usize])).collect())
        .collect();
    for (start, src) in starts.iter().zip(&srcs) {
        if let Some(p) = warp_landmarks(start, tris, src, dst) {
            return Ok((None, p));
        }
    }
    if let Some(pt) = patches {
        let last = starts.len() - 1;
        if let Some(r) = constrained_patches(&starts[last], &srcs[last], dst, pt) {
            return Ok(r);
        }
    }
    let mut first_error = None;
    let mut budget = FLOW_BUDGET;
    for (start, src) in starts.iter().zip(&srcs) {
        let (order, _) = reordered(src, dst);
        match landmark_flow(start, tris, src, dst, &mut budget) {
            Ok(p) => return Ok((None, p)),
            Err(e) => {
                let e = match (e, order) {
                    (LandmarkError::Unreachable { .. }, Some(pair)) => {
                        LandmarkError::Inconsistent { pair }
                    }
                    (e, _) => e,
                };
                first_error.get_or_insert(e);
            }
        }
    }
    Err(first_error.unwrap_or(LandmarkError::Unreachable { pair: 0 }))
}

/// Step 2 of [`place_from_starts`]: A's landmark triangulation (at A's unit points `dst`)
/// realised on B by the constrained embedding of `patches.rs`. Its auxiliary vertices are
/// the B vertices nearest to the auxiliary points turned onto B's sphere points `points`
/// (unit landmark points `src`). The mesh is `None` when no edge was split.
fn constrained_patches(
    points: &[DVec3],
    src: &[DVec3],
    dst: &[DVec3],
    pt: Patches<'_>,
) -> Option<(Option<Mesh>, Vec<DVec3>)> {
    let l = LandmarkTri::new(dst)?;
    let mut verts: Vec<u32> = pt.landmarks.iter().map(|&(_, j)| j).collect();
    for q in rotated(fit_rotation(dst, src), &l.aux) {
        let v = (0..points.len() as u32).filter(|v| !verts.contains(v)).max_by(|&x, &y| {
            let (px, py) = (points[x as usize].normalize(), points[y as usize].normalize());
            px.dot(q).total_cmp(&py.dot(q)).then(y.cmp(&x))
        })?;
        verts.push(v);
    }
    let corners = l.at(pt.dst, &l.aux);
    let target = Target { faces: &l.faces, verts: &verts, points: &corners };
    let r = embed_patches(&pt.b.positions, &pt.b.triangles(), &target);
    let Embedded { pos, tris, points: sp } = r.ok()?;
    if pos.len() == pt.b.vertex_count() {
        return Some((None, sp));
    }
    let mesh = Mesh::from_triangles(pos, &tris).ok()?;
    Some((Some(mesh), sp))
}

/// Most steps of [`landmark_flow`].
const MAX_STEPS: usize = 400;

/// Most trial steps of [`landmark_flow`] (each moves every point of B) over all the starts of
/// [`align_sphere_map`], so a set that cannot be placed fails in bounded time (about a second
/// for a map of 100k faces).
const FLOW_BUDGET: usize = 120;

/// Halvings of a step of [`landmark_flow`] that would fold a face of B.
const HALVINGS: usize = 16;

/// Step 2 of [`align`] from one start: B's sphere points `points` (faces `tris`) carried by
/// a homeomorphism of the sphere that takes B's landmark points `src` onto A's `dst` (unit
/// vectors, pair by pair, after the rotation and a pre-alignment), keeping every face of B
/// positively oriented (exact signs).
///
/// **One piecewise-linear warp** on a *landmark triangulation* ([`LandmarkTri`]) of either
///    end, when it is also a valid embedding at the other end. On a triangle with corners `s`
///    and images `d` the map is `p ↦ [d][s]⁻¹ p`: it sends the corners to the images and
///    great arcs to great arcs, and with both triangles positive it keeps every orientation
///    sign (`det[Mp, Mq, Mr] = det M · det[p, q, r]`), so B's faces inside one landmark
///    triangle stay positive; neighbouring pieces agree on their common arc, so the warp is a
///    homeomorphism. It moves whole regions at once (a map squeezed by 10⁻⁶ is unsqueezed in
///    one go); B's faces across a landmark arc are checked exactly.
///
/// `None` when the warp does not apply or folds a face of B across an arc (its gradient
/// jumps there); then [`place_from_starts`] cuts B into landmark patches or runs the smooth
/// flow of [`landmark_flow`].
fn warp_landmarks(
    points: &[DVec3],
    tris: &[[u32; 3]],
    src: &[DVec3],
    dst: &[DVec3],
) -> Option<Vec<DVec3>> {
    // One warp when the triangulation of either end fits the other.
    for on_a in [true, false] {
        let (base, other) = if on_a { (dst, src) } else { (src, dst) };
        let Some(l) = LandmarkTri::new(base) else { continue };
        let r = fit_rotation(base, other);
        let (b, o) = (l.at(base, &l.aux), l.at(other, &rotated(r, &l.aux)));
        if !l.fits(&o) {
            continue;
        }
        let (from, to) = if on_a { (o, b) } else { (b, o) };
        if let Some(w) = l.warp(points, &from, &to)
            && first_flipped(&w, tris).is_none()
        {
            return Some(w);
        }
    }
    None
}

/// The last resort of [`place_from_starts`]: the flow of a smooth tangent field that moves every
/// landmark along its great arc at constant speed, arriving at time 1.
///
/// At a time with landmark points `x_k`, landmark `k` moves with the velocity `u_k` along its
/// arc (remaining angle over remaining time). The field is the *modified Shepard*
/// interpolation of Franke and Nielson: each landmark carries a nodal linear field
/// `Q_k(x) = u_k + G_k (x − x_k)` whose gradient `G_k` (in the tangent plane) is fitted by
/// weighted least squares to the velocities of its nearest landmarks, and
/// `v(x) = Σ w_k Q_k(x) + w_0 Q_0(x) / (Σ w_k + w_0)` with the compactly supported weights
/// `w_k = ((R_k − d) / (R_k d))²` (`d = |x − x_k|`, `R_k` reaching past the landmark's third
/// nearest neighbour) and a rigid turn `Q_0` with a unit weight where no landmark reaches.
/// It is continuously differentiable, equals `u_k` at `x_k` and follows the *local* linear
/// motion of the landmarks, so a cluster squeezed into a tiny region of a Tutte map spreads
/// out like a zoom (its faces scaled, not sheared) while the rest of the sphere moves
/// rigidly. A step of length `h` moves every point along its great circle by `h |v(x)|`;
/// `h` keeps every pair of landmarks from closing more than a quarter of its distance and is
/// halved while a face of B would not stay positively oriented (exact signs); at most
/// `budget` trial steps are taken. A small face is
/// deformed by a nearly affine map with positive determinant, so it does not flip, unlike
/// under a piecewise-linear warp, whose gradient jumps across the landmark arcs.
fn landmark_flow(
    points: &[DVec3],
    tris: &[[u32; 3]],
    src: &[DVec3],
    dst: &[DVec3],
    budget: &mut usize,
) -> Result<Vec<DVec3>, LandmarkError> {
    let n = src.len();
    let mut pts = points.to_vec();
    let mut lm = src.to_vec();
    let mut t = 0.0f64;
    let mut worst = 0usize;
    for _ in 0..MAX_STEPS {
        let remaining = 1.0 - t;
        let omega: Vec<DVec3> = (0..n)
            .map(|k| {
                let theta = lm[k].angle_between(dst[k]);
                if theta == 0.0 {
                    return DVec3::ZERO;
                }
                let axis = lm[k].cross(dst[k]);
                let axis = if axis.length_squared() > 1e-24 {
                    axis.normalize()
                } else {
                    lm[k].any_orthonormal_vector()
                };
                axis * (theta / remaining)
            })
            .collect();
        let vel: Vec<DVec3> = (0..n).map(|k| omega[k].cross(lm[k])).collect();
        let spin = omega.iter().sum::<DVec3>() / n as f64;
        // No pair of landmarks closes by more than a quarter of its distance in one step.
        let mut h = remaining;
        for j in 0..n {
            for k in j + 1..n {
                let rel = (vel[j] - vel[k]).length();
                let d = (lm[j] - lm[k]).length();
                if rel * h > 0.25 * d {
                    h = 0.25 * d / rel;
                    worst = j;
                }
            }
        }
        let nodes: Vec<Node> = (0..n).map(|k| Node::fit(k, &lm, &vel)).collect();
        let field = |x: DVec3| {
            let x = x.normalize();
            let (mut sum, mut wsum) = (spin.cross(x), 1.0);
            for (k, node) in nodes.iter().enumerate() {
                let r = x - lm[k];
                let d = r.length();
                if d == 0.0 {
                    return vel[k];
                }
                if d < node.radius {
                    let w = ((node.radius - d) / (node.radius * d)).powi(2);
                    sum += (vel[k] + node.gradient(r)) * w;
                    wsum += w;
                }
            }
            let v = sum / wsum;
            v - x * x.dot(v)
        };
        let mut accepted = None;
        for _ in 0..HALVINGS {
            if *budget == 0 {
                return Err(LandmarkError::Unreachable { pair: worst });
            }
            *budget -= 1;
            let moved: Vec<DVec3> = pts
                .iter()
                .map(|&p| {
                    let v = field(p);
                    let axis = p.cross(v);
                    if axis == DVec3::ZERO {
                        return p;
                    }
                    DQuat::from_axis_angle(axis.normalize(), h * v.length()) * p
                })
                .collect();
            match first_flipped(&moved, tris) {
                None => {
                    accepted = Some(moved);
                    break;
                }
                Some(f) => {
                    let c = moved[tris[f][0] as usize].normalize();
                    worst = (0..n)
                        .min_by(|&x, &y| c.angle_between(lm[x]).total_cmp(&c.angle_between(lm[y])))
                        .unwrap_or(0);
                }
            }
            h *= 0.5;
        }
        let Some(moved) = accepted else {
            return Err(LandmarkError::Unreachable { pair: worst });
        };
        pts = moved;
        if h >= remaining {
            return Ok(pts);
        }
        for k in 0..n {
            let axis = lm[k].cross(vel[k]);
            if axis != DVec3::ZERO {
                lm[k] = (DQuat::from_axis_angle(axis.normalize(), h * vel[k].length()) * lm[k])
                    .normalize();
            }
        }
        t += h;
    }
    Err(LandmarkError::Unreachable { pair: worst })
}

/// The nodal linear field of one landmark in [`landmark_flow`].
struct Node {
    /// Tangent frame at the landmark.
    e: [DVec3; 2],
    /// Velocity gradient in that frame.
    g: DMat2,
    /// Support radius (chord length).
    radius: f64,
}

impl Node {
    /// Landmark `k` of points `lm` moving with velocities `vel`: the gradient fitted to the
    /// relative velocities of the other landmarks (weights `1/d⁴`, so the nearest dominate),
    /// the support reaching 1.5 times as far as the third nearest one.
    fn fit(k: usize, lm: &[DVec3], vel: &[DVec3]) -> Node {
        let x = lm[k];
        let e1 = x.any_orthonormal_vector();
        let e = [e1, x.cross(e1)];
        let mut dist: Vec<f64> =
            (0..lm.len()).filter(|&j| j != k).map(|j| (lm[j] - x).length()).collect();
        dist.sort_by(f64::total_cmp);
        let radius = dist.get(2).or(dist.last()).map_or(2.0, |d| (1.5 * d).min(2.0));
        let (mut a, mut b) = (DMat2::ZERO, DMat2::ZERO);
        for j in (0..lm.len()).filter(|&j| j != k) {
            let r = lm[j] - x;
            let d2 = r.length_squared();
            if d2 == 0.0 {
                continue;
            }
            let w = 1.0 / (d2 * d2);
            let r2 = DVec2::new(e[0].dot(r), e[1].dot(r));
            let du = vel[j] - vel[k];
            let u2 = DVec2::new(e[0].dot(du), e[1].dot(du));
            a += outer2(r2, r2) * w;
            b += outer2(u2, r2) * w;
        }
        let det = a.determinant();
        let scale = a.x_axis.x + a.y_axis.y;
        let g = if det > 1e-6 * scale * scale {
            b * a.inverse()
        } else if scale > 0.0 {
            // The similarity (zoom and turn) fitting best: `Δu ≈ (s I + q J) r`.
            let s = (b.x_axis.x + b.y_axis.y) / scale;
            let q = (b.x_axis.y - b.y_axis.x) / scale;
            DMat2::from_cols(DVec2::new(s, q), DVec2::new(-q, s))
        } else {
            DMat2::ZERO
        };
        Node { e, g: if g.is_finite() { g } else { DMat2::ZERO }, radius }
    }

    /// `G (x − x_k)` for `r = x − x_k`, as a 3D vector.
    fn gradient(&self, r: DVec3) -> DVec3 {
        let q = self.g * DVec2::new(self.e[0].dot(r), self.e[1].dot(r));
        self.e[0] * q.x + self.e[1] * q.y
    }
}

fn outer2(x: DVec2, y: DVec2) -> DMat2 {
    DMat2::from_cols(x * y.x, x * y.y)
}

/// Step 1 of [`warp_landmarks`]: the landmarks are *reordered* when neither the landmark
/// triangulation of A's sphere nor that of B's has, at every landmark, its neighbours in the
/// same cyclic order around it on the other sphere; the first such landmark of A's
/// triangulation is returned. They are *mirrored* when moreover A's triangulation, drawn
/// through B's landmarks, covers the sphere −1 times (signed areas summing to −4π).
fn reordered(src: &[DVec3], dst: &[DVec3]) -> (Option<usize>, bool) {
    let Some(on_a) = LandmarkTri::new(dst) else { return (None, false) };
    let Some(pair) = on_a.first_reordered(src) else { return (None, false) };
    if LandmarkTri::new(src).is_some_and(|l| l.first_reordered(dst).is_none()) {
        return (None, false);
    }
    let other = on_a.at(src, &rotated(fit_rotation(dst, src), &on_a.aux));
    (Some(pair), on_a.degree(&other) == -1)
}

/// A triangulation of the sphere whose vertices are landmark points (indices `0..n`) and a few
/// auxiliary points (indices `n..`) added when the landmarks alone do not surround the
/// centre: the convex hull of the points, whose faces project onto a tiling of the sphere.
struct LandmarkTri {
    /// The auxiliary points.
    aux: Vec<DVec3>,
    /// Faces, positively oriented at the points it was made from.
    faces: Vec<[u32; 3]>,
    /// `across[f][k]`: the face on the other side of edge `k → k + 1` of face `f`.
    across: Vec<[u32; 3]>,
    /// Landmarks.
    n: usize,
}

impl LandmarkTri {
    /// The triangulation of unit landmark points `p`, with as few auxiliary points as needed
    /// (none; the point opposite the landmarks' mean; also the two poles of the great circle
    /// they span; also a full octahedral frame). `None` for degenerate sets (two coincident
    /// points).
    fn new(p: &[DVec3]) -> Option<LandmarkTri> {
        let m = (-p.iter().sum::<DVec3>()).normalize_or_zero();
        // A normal of the great circle through the landmarks (the widest pair).
        let mut normal = DVec3::ZERO;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let c = p[i].cross(p[j]);
                if c.length_squared() > normal.length_squared() {
                    normal = c;
                }
            }
        }
        let normal = if normal.length_squared() > 1e-12 {
            normal.normalize()
        } else {
            let a = p[0].abs();
            let e = if a.x <= a.y && a.x <= a.z {
                DVec3::X
            } else if a.y <= a.z {
                DVec3::Y
            } else {
                DVec3::Z
            };
            p[0].cross(e).normalize()
        };
        let opposite: Vec<DVec3> = if m == DVec3::ZERO { Vec::new() } else { vec![m] };
        let band = [opposite.clone(), vec![normal, -normal]].concat();
        let frame = vec![-p[0], normal, -normal, p[0].cross(normal), -p[0].cross(normal)];
        for aux in [Vec::new(), opposite, band, frame] {
            let all = [p, &aux[..]].concat();
            if let Some(faces) = hull_faces(&all)
                && certify_embedding(&all, &faces).is_ok()
            {
                let across = across(&faces);
                return Some(LandmarkTri { aux, faces, across, n: p.len() });
            }
        }
        None
    }

    /// Landmark points `p` followed by auxiliary points `aux`.
    fn at(&self, p: &[DVec3], aux: &[DVec3]) -> Vec<DVec3> {
        [p, aux].concat()
    }

    /// Whether the triangulation is a certified embedding with vertices `p`.
    fn fits(&self, p: &[DVec3]) -> bool {
        certify_embedding(p, &self.faces).is_ok()
    }

    /// How many times the faces drawn through `p` cover the sphere (signed areas over 4π).
    fn degree(&self, p: &[DVec3]) -> i64 {
        let area: f64 = self
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| p[i as usize].normalize());
                2.0 * a.dot(b.cross(c)).atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
            })
            .sum();
        (area / (4.0 * std::f64::consts::PI)).round() as i64
    }

    /// The first landmark whose landmark neighbours (in the order around it at `at`, where
    /// the triangulation was made) come in another cyclic order around it at `other`.
    fn first_reordered(&self, other: &[DVec3]) -> Option<usize> {
        (0..self.n).find(|&v| {
            // Neighbours in counter-clockwise order (wedge a → b of face (v, a, b)).
            let wedges: Vec<(u32, u32)> = self
                .faces
                .iter()
                .filter_map(|f| {
                    let k = f.iter().position(|&x| x as usize == v)?;
                    Some((f[(k + 1) % 3], f[(k + 2) % 3]))
                })
                .collect();
            let mut ring = vec![wedges[0].0];
            while ring.len() < wedges.len() {
                let last = ring[ring.len() - 1];
                match wedges.iter().find(|w| w.0 == last) {
                    Some(w) => ring.push(w.1),
                    None => break,
                }
            }
            ring.retain(|&x| (x as usize) < self.n);
            if ring.len() < 3 {
                return false;
            }
            let c = other[v];
            let dir = |x: u32| {
                let q = other[x as usize];
                q - c * c.dot(q)
            };
            let e1 = dir(ring[0]).normalize_or_zero();
            let e2 = c.cross(e1);
            // Angles from the first neighbour (itself at 0, not at a rounded 2π).
            let ang: Vec<f64> = ring[1..]
                .iter()
                .map(|&x| {
                    let d = dir(x);
                    d.dot(e2).atan2(d.dot(e1)).rem_euclid(std::f64::consts::TAU)
                })
                .collect();
            ang.windows(2).any(|w| w[1] <= w[0])
        })
    }

    /// `points` carried by the piecewise-linear map taking the faces at `from` onto the faces
    /// at `to` (both certified embeddings of the triangulation). `None` if a matrix is
    /// singular or a point maps to zero.
    fn warp(&self, points: &[DVec3], from: &[DVec3], to: &[DVec3]) -> Option<Vec<DVec3>> {
        let from: Vec<DVec3> = from.iter().map(|p| p.normalize()).collect();
        let to: Vec<DVec3> = to.iter().map(|p| p.normalize()).collect();
        let maps: Vec<DMat3> = self
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| from[i as usize]);
                let [x, y, z] = f.map(|i| to[i as usize]);
                DMat3::from_cols(x, y, z) * DMat3::from_cols(a, b, c).inverse()
            })
            .collect();
        if maps.iter().any(|m| !m.is_finite()) {
            return None;
        }
        let mut f = 0usize;
        let mut out = Vec::with_capacity(points.len());
        for &p in points {
            f = self.locate(&from, f, p)?;
            let q = maps[f] * p;
            let s = q.abs().max_element();
            if !q.is_finite() || s == 0.0 {
                return None;
            }
            // Kept near unit length by powers of two (exact), so the lengths cannot drift
            // over many warps.
            let e = s.log2().round();
            out.push(if e == 0.0 { q } else { q * (-e).exp2() });
        }
        Some(out)
    }

    /// The face containing `p` at vertex points `v` (exact signs), walking from `start`.
    fn locate(&self, v: &[DVec3], start: usize, p: DVec3) -> Option<usize> {
        let mut f = start;
        'walk: for _ in 0..4 * self.faces.len() {
            let t = self.faces[f];
            for k in 0..3 {
                if det3_sign(v[t[k] as usize], v[t[(k + 1) % 3] as usize], p) < 0 {
                    f = self.across[f][k] as usize;
                    continue 'walk;
                }
            }
            return Some(f);
        }
        self.faces.iter().position(|t| {
            (0..3).all(|k| det3_sign(v[t[k] as usize], v[t[(k + 1) % 3] as usize], p) >= 0)
        })
    }
}

/// `across[f][k]`: the face sharing edge `k → k + 1` of face `f` (reversed) in a closed
/// triangulation.
fn across(faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
    faces
        .iter()
        .map(|t| {
            [0, 1, 2].map(|k| {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                faces
                    .iter()
                    .position(|g| (0..3).any(|m| g[m] == v && g[(m + 1) % 3] == u))
                    .unwrap_or(0) as u32
            })
        })
        .collect()
}

/// The faces of the convex hull of points `d` (incremental construction with exact
/// `orient3d` signs), when every point is a hull vertex and the hull contains the origin
/// strictly (every face positive seen from it): then they project onto a triangulation of
/// the sphere with `2n − 4` faces. `None` otherwise.
pub(crate) fn hull_faces(d: &[DVec3]) -> Option<Vec<[u32; 3]>> {
    use geom::predicates::orient3d;
    let n = d.len();
    if n < 4 {
        return None;
    }
    let seed = (2..n).find_map(|k| {
        (k + 1..n).find(|&m| orient3d(d[0], d[1], d[k], d[m]) != 0.0).map(|m| (k, m))
    })?;
    let tet = [0, 1, seed.0, seed.1];
    let mut faces: Vec<[u32; 3]> = (0..4)
        .map(|skip| {
            let f: Vec<usize> = (0..4).filter(|&i| i != skip).map(|i| tet[i]).collect();
            let f = if orient3d(d[f[0]], d[f[1]], d[f[2]], d[tet[skip]]) > 0.0 {
                [f[0], f[1], f[2]]
            } else {
                [f[0], f[2], f[1]]
            };
            f.map(|x| x as u32)
        })
        .collect();
    for p in (0..n).filter(|p| !tet.contains(p)) {
        let seen: Vec<bool> = faces
            .iter()
            .map(|f| orient3d(d[f[0] as usize], d[f[1] as usize], d[f[2] as usize], d[p]) < 0.0)
            .collect();
        if !seen.contains(&true) {
            return None;
        }
        let mut new = Vec::new();
        for (f, t) in faces.iter().enumerate() {
            if !seen[f] {
                continue;
            }
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                let twin =
                    faces.iter().position(|g| (0..3).any(|m| g[m] == v && g[(m + 1) % 3] == u));
                if twin.is_some_and(|g| !seen[g]) {
                    new.push([u, v, p as u32]);
                }
            }
        }
        faces = faces.into_iter().zip(&seen).filter(|(_, s)| !**s).map(|(f, _)| f).collect();
        faces.extend(new);
    }
    let positive =
        faces.iter().all(|f| det3_sign(d[f[0] as usize], d[f[1] as usize], d[f[2] as usize]) > 0);
    (faces.len() == 2 * n - 4 && positive).then_some(faces)
}

/// The rotation taking unit points `s` best onto `d`: the arc from the mean direction of `s`
/// to that of `d`, then the turn about the latter that best matches the rest.
fn fit_rotation(s: &[DVec3], d: &[DVec3]) -> DQuat {
    let (ms, md) = (s.iter().sum::<DVec3>(), d.iter().sum::<DVec3>());
    let (ms, md) = if ms.length_squared() > 1e-20 && md.length_squared() > 1e-20 {
        (ms.normalize(), md.normalize())
    } else {
        (s[0], d[0])
    };
    let arc = DQuat::from_rotation_arc(ms, md);
    let (mut sin, mut cos) = (0.0, 0.0);
    for (p, q) in s.iter().zip(d) {
        let a = arc * *p;
        let a = a - md * md.dot(a);
        let b = *q - md * md.dot(*q);
        sin += md.dot(a.cross(b));
        cos += a.dot(b);
    }
    let turn = if sin == 0.0 && cos == 0.0 { 0.0 } else { sin.atan2(cos) };
    (DQuat::from_axis_angle(md, turn) * arc).normalize()
}

fn rotated(r: DQuat, p: &[DVec3]) -> Vec<DVec3> {
    p.iter().map(|x| r * *x).collect()
}

/// The first face of `tris` not positively oriented at `points` (exact signs).
fn first_flipped(points: &[DVec3], tris: &[[u32; 3]]) -> Option<usize> {
    tris.iter().position(|t| {
        det3_sign(points[t[0] as usize], points[t[1] as usize], points[t[2] as usize]) <= 0
    })
}

/// A complex number (for [`Mobius`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const ZERO: Complex = Complex { re: 0.0, im: 0.0 };

    fn new(re: f64, im: f64) -> Complex {
        Complex { re, im }
    }

    fn conj(self) -> Complex {
        Complex::new(self.re, -self.im)
    }

    fn norm2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }

    /// Principal square root.
    fn sqrt(self) -> Complex {
        let r = self.norm2().sqrt();
        let re = (0.5 * (r + self.re)).max(0.0).sqrt();
        let im = (0.5 * (r - self.re)).max(0.0).sqrt();
        Complex::new(re, if self.im < 0.0 { -im } else { im })
    }

    /// `self^s` on the principal branch (`0^s = 0`).
    fn powf(self, s: f64) -> Complex {
        let r = self.norm2().sqrt();
        if r == 0.0 {
            return Complex::ZERO;
        }
        let (mag, arg) = (r.powf(s), self.im.atan2(self.re) * s);
        Complex::new(mag * arg.cos(), mag * arg.sin())
    }
}

impl std::ops::Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}

impl std::ops::Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}

impl std::ops::Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
}

impl std::ops::Neg for Complex {
    type Output = Complex;
    fn neg(self) -> Complex {
        Complex::new(-self.re, -self.im)
    }
}

/// A Möbius transformation of the sphere: `[u : v] ↦ [a u + b v : c u + d v]` on the
/// homogeneous coordinates of the stereographic plane, `[x + iy : 1 − z] = [1 + z : x − iy]`
/// for a unit point `(x, y, z)` (whichever avoids cancellation). It is conformal and
/// orientation preserving, and takes any three distinct points to any three.
#[derive(Clone, Copy, Debug)]
struct Mobius {
    m: [[Complex; 2]; 2],
}

impl Mobius {
    /// Homogeneous coordinates of the direction of `p`.
    fn spinor(p: DVec3) -> [Complex; 2] {
        let p = p.normalize();
        if p.z > 0.0 {
            [Complex::new(1.0 + p.z, 0.0), Complex::new(p.x, -p.y)]
        } else {
            [Complex::new(p.x, p.y), Complex::new(1.0 - p.z, 0.0)]
        }
    }

    /// The unit point of homogeneous coordinates `[u : v]`.
    fn point([u, v]: [Complex; 2]) -> DVec3 {
        let (nu, nv) = (u.norm2(), v.norm2());
        let w = u * v.conj();
        DVec3::new(2.0 * w.re, 2.0 * w.im, nu - nv) / (nu + nv)
    }

    /// `det[p, q]` of two homogeneous coordinate pairs.
    fn det(p: [Complex; 2], q: [Complex; 2]) -> Complex {
        p[0] * q[1] - p[1] * q[0]
    }

    /// The transformation taking `p[0], p[1], p[2]` to `0, 1, ∞`.
    fn to_standard(p: [[Complex; 2]; 3]) -> [[Complex; 2]; 2] {
        let al = Mobius::det(p[1], p[2]);
        let be = Mobius::det(p[1], p[0]);
        [[al * p[0][1], -(al * p[0][0])], [be * p[2][1], -(be * p[2][0])]]
    }

    /// The transformation taking unit points `s[k]` exactly to `d[k]` (`k < 3`).
    fn three(s: [DVec3; 3], d: [DVec3; 3]) -> Option<Mobius> {
        let ts = Mobius::to_standard(s.map(Mobius::spinor));
        let td = Mobius::to_standard(d.map(Mobius::spinor));
        // td⁻¹ (up to a factor) · ts.
        let inv = [[td[1][1], -td[0][1]], [-td[1][0], td[0][0]]];
        let mut m = [[Complex::ZERO; 2]; 2];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = inv[i][0] * ts[0][j] + inv[i][1] * ts[1][j];
            }
        }
        let scale = m.iter().flatten().map(|e| e.norm2()).fold(0.0, f64::max).sqrt();
        if !(scale.is_finite() && scale > 0.0) {
            return None;
        }
        let k = Complex::new(1.0 / scale, 0.0);
        let m = m.map(|r| r.map(|e| e * k));
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        (det.norm2() > 1e-24).then_some(Mobius { m })
    }

    /// `self` raised to the power `s` (a fraction of the way from the identity: the same fixed
    /// points, each multiplier `λ` replaced by `λ^s` on the principal branch). `None` for a
    /// parabolic transformation (one fixed point) other than the identity.
    fn power(&self, s: f64) -> Option<Mobius> {
        if s == 1.0 {
            return Some(*self);
        }
        let [[a, b], [c, d]] = self.m;
        let det = a * d - b * c;
        let tr = a + d;
        let root = (tr * tr - det * Complex::new(4.0, 0.0)).sqrt();
        let half = Complex::new(0.5, 0.0);
        let (l1, l2) = ((tr + root) * half, (tr - root) * half);
        // An eigenvector of each multiplier: (b, λ − a) or (λ − d, c), the larger.
        let vec = |l: Complex| {
            let (p, q) = ([b, l - a], [l - d, c]);
            if p[0].norm2() + p[1].norm2() >= q[0].norm2() + q[1].norm2() { p } else { q }
        };
        let (v1, v2) = (vec(l1), vec(l2));
        let dv = Mobius::det(v1, v2);
        let size = (v1[0].norm2() + v1[1].norm2()) * (v2[0].norm2() + v2[1].norm2());
        if dv.norm2().is_nan() || dv.norm2() <= 1e-20 * size {
            return None;
        }
        let (p1, p2) = (l1.powf(s), l2.powf(s));
        // V diag(p1, p2) V⁻¹ with V = [v1 v2] (columns), up to the factor 1/det V.
        let m = [
            [v1[0] * p1 * v2[1] - v2[0] * p2 * v1[1], -(v1[0] * p1 * v2[0]) + v2[0] * p2 * v1[0]],
            [v1[1] * p1 * v2[1] - v2[1] * p2 * v1[1], -(v1[1] * p1 * v2[0]) + v2[1] * p2 * v1[0]],
        ];
        let scale = m.iter().flatten().map(|e| e.norm2()).fold(0.0, f64::max).sqrt();
        if !(scale.is_finite() && scale > 0.0) {
            return None;
        }
        let k = Complex::new(1.0 / scale, 0.0);
        Some(Mobius { m: m.map(|r| r.map(|e| e * k)) })
    }

    /// The image of the direction of `p` (a unit vector).
    fn apply(&self, p: DVec3) -> DVec3 {
        let [u, v] = Mobius::spinor(p);
        let m = &self.m;
        Mobius::point([m[0][0] * u + m[0][1] * v, m[1][0] * u + m[1][1] * v])
    }

    /// The three-point transformation (over all triples of landmarks) that brings unit points
    /// `s` closest to `d` (least sum of squared angles), when it is closer than leaving them
    /// where they are. `None` for fewer than three landmarks.
    fn fit(s: &[DVec3], d: &[DVec3]) -> Option<Mobius> {
        let cost = |f: &dyn Fn(DVec3) -> DVec3| -> f64 {
            s.iter().zip(d).map(|(p, q)| f(*p).angle_between(*q).powi(2)).sum()
        };
        let mut best = (cost(&|p| p), None);
        let n = s.len();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let Some(m) = Mobius::three([s[i], s[j], s[k]], [d[i], d[j], d[k]]) else {
                        continue;
                    };
                    let c = cost(&|p| m.apply(p));
                    if c < best.0 {
                        best = (c, Some(m));
                    }
                }
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z).normalize()
    }

    /// The three-point Möbius map hits its targets, and its square root applied twice is the
    /// map itself; both keep the cross ratio of a fourth point (an invariant of Möbius maps).
    #[test]
    fn mobius_three_points_and_power() {
        let s = [unit(1.0, 0.2, 0.1), unit(-0.3, 1.0, 0.4), unit(0.1, -0.5, 1.0)];
        let d = [unit(0.2, 0.9, -0.4), unit(-1.0, 0.1, 0.3), unit(0.4, 0.4, -1.0)];
        let m = Mobius::three(s, d).unwrap();
        for k in 0..3 {
            assert!(m.apply(s[k]).distance(d[k]) < 1e-14, "{k}");
        }
        let h = m.power(0.5).unwrap();
        for p in [unit(0.3, -0.8, 0.2), unit(-0.6, -0.6, -0.5), unit(0.0, 0.0, 1.0)] {
            assert!(h.apply(h.apply(p)).distance(m.apply(p)) < 1e-13);
        }
        // Chordal cross ratio |ac||bd| / (|ad||bc|) is not Möbius invariant on the sphere,
        // but the complex cross ratio of the stereographic coordinates is.
        let z = |p: DVec3| {
            let [u, v] = Mobius::spinor(p);
            let n = v.norm2();
            let w = u * v.conj();
            Complex::new(w.re / n, w.im / n)
        };
        let ratio = |a: DVec3, b: DVec3, c: DVec3, e: DVec3| {
            let (a, b, c, e) = (z(a), z(b), z(c), z(e));
            let num = (a - c) * (b - e);
            let den = (a - e) * (b - c);
            let k = 1.0 / den.norm2();
            let r = num * den.conj();
            Complex::new(r.re * k, r.im * k)
        };
        let e = unit(-0.2, 0.7, 0.7);
        let before = ratio(s[0], s[1], s[2], e);
        let after = ratio(d[0], d[1], d[2], m.apply(e));
        assert!((before - after).norm2().sqrt() < 1e-12 * before.norm2().sqrt());
    }

    /// The hull of points spread over the sphere triangulates it: `2n − 4` positive faces
    /// forming a certified embedding; points all in one hemisphere get an auxiliary point.
    #[test]
    fn landmark_triangulations_tile_the_sphere() {
        let pts: Vec<DVec3> = Mesh::icosphere(1.0, 1)
            .positions
            .iter()
            .map(|p| (*p + DVec3::new(0.01, -0.02, 0.015) * p.x * p.y).normalize())
            .collect();
        let f = hull_faces(&pts).unwrap();
        assert_eq!(f.len(), 2 * pts.len() - 4);
        certify_embedding(&pts, &f).unwrap();
        let cap: Vec<DVec3> = pts.iter().copied().filter(|p| p.z > 0.3).collect();
        assert!(hull_faces(&cap).is_none());
        let l = LandmarkTri::new(&cap).unwrap();
        assert_eq!(l.aux.len(), 1);
        assert!(l.fits(&l.at(&cap, &l.aux)));
        // A reflected set covers the sphere −1 times.
        let mirror: Vec<DVec3> =
            l.at(&cap, &l.aux).iter().map(|p| p * DVec3::new(-1.0, 1.0, 1.0)).collect();
        assert_eq!(l.degree(&mirror), -1);
        assert_eq!(l.degree(&l.at(&cap, &l.aux)), 1);
    }

    /// The flow places landmarks that a twist turns against each other (the cap near the north
    /// pole turned by 1.2 rad, the rest less, the south pole not at all): every landmark lands
    /// within rounding of its target and the map stays certified.
    #[test]
    fn flow_follows_a_twist() {
        let mesh = Mesh::icosphere(1.0, 3);
        let tris = mesh.triangles();
        let twist = |p: DVec3| DQuat::from_rotation_z(0.6 * (1.0 + p.z)) * p;
        let idx: Vec<usize> = (0..mesh.vertex_count()).step_by(23).collect();
        let src: Vec<DVec3> = idx.iter().map(|&i| mesh.positions[i]).collect();
        let dst: Vec<DVec3> = src.iter().map(|&p| twist(p)).collect();
        let mut budget = FLOW_BUDGET;
        let out = landmark_flow(&mesh.positions, &tris, &src, &dst, &mut budget).unwrap();
        assert!(budget > 0);
        certify_embedding(&out, &tris).unwrap();
        for (k, &i) in idx.iter().enumerate() {
            assert!(out[i].normalize().distance(dst[k]) < 1e-9, "{k}");
        }
    }
}
