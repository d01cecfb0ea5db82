//! Polar decomposition of a 3×3 matrix and rotation logarithm/exponential.

use geom::{DMat3, DQuat, DVec3};

/// Polar decomposition `A = R S` of a 3×3 matrix with `det A > 0`: `R` a rotation, `S`
/// symmetric positive definite. Higham's scaled Newton iteration
/// `X ← ½(γX + γ⁻¹X⁻ᵀ)`, `γ = (‖X⁻¹‖_F / ‖X‖_F)^½`, which converges quadratically.
///
/// Returns `None` when `det A ≤ 0` (a reflection or a degenerate map has no rotation factor)
/// or the input is not finite.
pub fn polar_decomposition(a: DMat3) -> Option<(DMat3, DMat3)> {
    if !a.is_finite() || a.determinant() <= 0.0 {
        return None;
    }
    let mut x = a;
    for _ in 0..100 {
        let xi = x.inverse();
        let fx = frob(x);
        let fi = frob(xi);
        let g = (fi / fx).sqrt();
        let next = (x * g + xi.transpose() * (1.0 / g)) * 0.5;
        let diff = frob(next - x);
        x = next;
        if diff <= 1e-15 * frob(x) {
            break;
        }
    }
    let s = x.transpose() * a;
    let s = (s + s.transpose()) * 0.5;
    Some((x, s))
}

fn frob(m: DMat3) -> f64 {
    (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt()
}

/// Rotation vector (axis × angle, angle in `[0, π]`) of a rotation matrix.
pub(crate) fn log_rotation(r: DMat3) -> DVec3 {
    let q = DQuat::from_mat3(&r).normalize();
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-300 {
        return DVec3::ZERO;
    }
    let angle = 2.0 * s.atan2(q.w);
    v * (angle / s)
}

/// Rotation matrix of a rotation vector.
pub(crate) fn exp_rotation(w: DVec3) -> DMat3 {
    let a = w.length();
    if a < 1e-300 {
        return DMat3::IDENTITY;
    }
    DMat3::from_quat(DQuat::from_axis_angle(w / a, a))
}

/// Of the rotation vectors equivalent to `w` (`w + 2πk·ŵ`), the one nearest `reference`.
pub(crate) fn nearest_branch(w: DVec3, reference: DVec3) -> DVec3 {
    let a = w.length();
    if a < 1e-12 {
        // Near identity: only the k = 0 branch is relevant unless the reference is far away.
        let axis = reference.normalize_or_zero();
        if axis == DVec3::ZERO {
            return w;
        }
        let k = (reference.length() / std::f64::consts::TAU).round();
        return w + axis * (k * std::f64::consts::TAU);
    }
    let axis = w / a;
    // Angle along the axis; reference projected on the axis decides k.
    let proj = reference.dot(axis);
    let k = ((proj - a) / std::f64::consts::TAU).round();
    let cand = axis * (a + k * std::f64::consts::TAU);
    // Also consider the opposite-axis representation family (same family, covered by k).
    cand
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_recovers_rotation_and_stretch() {
        let r =
            DMat3::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 2.5));
        let s = DMat3::from_cols(
            DVec3::new(2.0, 0.3, 0.1),
            DVec3::new(0.3, 1.5, -0.2),
            DVec3::new(0.1, -0.2, 0.7),
        );
        let (r2, s2) = polar_decomposition(r * s).unwrap();
        assert!(frob(r2 - r) < 1e-12);
        assert!(frob(s2 - s) < 1e-12);
    }

    #[test]
    fn polar_refuses_reflection() {
        assert!(polar_decomposition(DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0))).is_none());
    }

    #[test]
    fn log_exp_round_trip_near_pi() {
        for &ang in &[0.0, 1e-9, 0.5, 3.0, std::f64::consts::PI - 1e-9] {
            let w = DVec3::new(0.3, -0.4, 0.5).normalize() * ang;
            let w2 = log_rotation(exp_rotation(w));
            let w2 = nearest_branch(w2, w);
            assert!((w2 - w).length() < 1e-7, "{ang}: {w2:?} vs {w:?}");
        }
    }
}
