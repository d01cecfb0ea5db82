//! Landmark patches: B's mesh cut along the arcs of a landmark triangulation, so that each
//! patch lies in one spherical triangle and is carried onto its target triangle by one
//! projective map (used by [`align_with_landmarks`](crate::align_with_landmarks)).
//!
//! The piecewise-linear warp of `align.rs` moves B's *vertices*: a B face that straddles a
//! landmark arc has its corners moved by two different linear maps, and on a Tutte map, whose
//! faces range from a tenth of the sphere (around the pole) to 10⁻¹⁰ of it (in a squeezed
//! protrusion), such faces fold. Here the faces that straddle an arc are cut first: the
//! overlay of B's map with the landmark triangulation `T` (the Kent merge of `merge.rs`, with
//! `T` as the other object) subdivides B's mesh so that every arc of `T` is a path of edges
//! and every face lies inside one triangle of `T`. Each patch (the faces inside one triangle
//! `s₀s₁s₂` of `T` at B's points) is then carried onto the triangle `d₀d₁d₂` at A's points by
//! the gnomonic barycentric map `p ↦ Σ λₖ(p) dₖ` — the overlay's own map back onto its second
//! object, whose vertex positions are A's landmark points. As a map of directions it is the
//! linear map `[d][s]⁻¹`, so with both triangles positive it keeps every orientation sign
//! (`det[Mp, Mq, Mr] = det M · det[p, q, r]`), and on a shared arc both neighbours give the
//! same point (the chord parameter along the arc). So every face of the subdivided B stays
//! positive in exact arithmetic; the result is checked with exact signs like every map.
//!
//! The subdivided B has the same surface as B: the new vertices are crossings of B's edges
//! with landmark arcs (on B's edges) and the auxiliary vertices of `T` (inside B's faces), and
//! B's vertices come first, with their indices and positions bitwise.

use geom::{DVec3, Mesh};

use crate::merge::{Provenance, merge};
use crate::sphere::{SphereMap, SphereMethod, certify_embedding};

/// B's mesh subdivided along the arcs of the landmark triangulation `faces`, with its sphere
/// map carried from the triangulation's points `from` (on B's sphere; landmark points exactly
/// B's points) onto `to` (the landmark points exactly A's); `b` has sphere points `points` and
/// faces `tris`. `None` if the overlay fails or the carried map is not certified (rounding on
/// faces too small for `f64`).
pub(crate) fn warp_subdivided(
    b: &Mesh,
    points: &[DVec3],
    tris: &[[u32; 3]],
    faces: &[[u32; 3]],
    from: &[DVec3],
    to: &[DVec3],
) -> Option<(Mesh, Vec<DVec3>)> {
    let map_b = SphereMap {
        points: points.to_vec(),
        triangles: tris.to_vec(),
        method: SphereMethod::Central,
    };
    let t_mesh = Mesh::from_triangles(to.to_vec(), faces).ok()?;
    let map_t = SphereMap {
        points: from.to_vec(),
        triangles: faces.to_vec(),
        method: SphereMethod::Central,
    };
    let m = merge(b, &map_b, &t_mesh, &map_t).ok()?;
    // B's vertices first, at their own indices; the others after them in the overlay's order.
    let nb = b.vertex_count();
    let mut slot = vec![u32::MAX; m.provenance.len()];
    let mut seen = vec![false; nb];
    let mut next = nb as u32;
    for (v, p) in m.provenance.iter().enumerate() {
        match *p {
            Provenance::A(i) | Provenance::Both(i, _) if (i as usize) < nb && !seen[i as usize] => {
                seen[i as usize] = true;
                slot[v] = i;
            }
            _ => {
                slot[v] = next;
                next += 1;
            }
        }
    }
    if seen.contains(&false) || next as usize != m.provenance.len() {
        return None;
    }
    let mut positions = vec![DVec3::ZERO; m.provenance.len()];
    let mut warped = vec![DVec3::ZERO; m.provenance.len()];
    for v in 0..m.provenance.len() {
        positions[slot[v] as usize] = m.positions_a[v];
        warped[slot[v] as usize] = m.positions_b[v];
    }
    let triangles: Vec<[u32; 3]> =
        m.triangles.iter().map(|t| t.map(|v| slot[v as usize])).collect();
    if certify_embedding(&warped, &triangles).is_err() {
        return None;
    }
    let mesh = Mesh::from_triangles(positions, &triangles).ok()?;
    Some((mesh, warped))
}
