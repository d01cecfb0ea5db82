//! Exact orientation of sphere points, with symbolic perturbation for the overlay of two
//! embeddings.
//!
//! A sphere point is any non-zero `f64` vector (the ray it spans). The only predicate is the
//! sign of `det[a, b, c]`, computed exactly by [`geom::predicates::orient3d`]`(a, b, c, 0)`;
//! it is invariant under positive scaling of each argument, so points need not be unit length.
//!
//! **Simulation of simplicity** (Edelsbrunner & Mücke 1990, in the exactly computable form of
//! research note shape.md §4.6, extended to three axes): when points of two embeddings A and
//! B are compared, B is treated as rotated by `R = R_z(ε₁) R_x(ε₂) R_y(ε₃)` with
//! `0 < ε₃ ≪ ε₂ ≪ ε₁ ≪ 1` (each infinitely smaller than any power of the previous). Then
//!
//! ```text
//! det[a₁, a₂, R b] = Σ_{i,j,k} ε₁ⁱ ε₂ʲ ε₃ᵏ /(i! j! k!) · det[a₁, a₂, zⁱ xʲ yᵏ b]
//! ```
//!
//! where `z v = e_z × v` etc. are exact in `f64` (swaps and negations only). The sign is that
//! of the first non-zero term in the order `(k, j, i)`; since `z³ = −z` (likewise `x`, `y`),
//! exponents 0..=2 suffice (27 terms). For `det[R b₁, R b₂, a] = det[b₁, b₂, Rᵀ a]` the same
//! chain runs on `a` with the operators in reverse order and the sign `(−1)^{i+j+k}`. Every
//! decision therefore describes one real configuration (B rotated by a tiny angle), so all
//! decisions are mutually consistent. The chain ends with a non-zero term whenever
//! `a₁ × a₂ ≠ 0` and `b ≠ 0`, which a certified embedding guarantees.
//!
//! The research note proposed rotations about z and x only; that chain vanishes identically
//! for `b = e_x` with `a₁, a₂` in the xy-plane (both rotations keep `b` in that plane), so the
//! third axis is needed.

use geom::DVec3;
use geom::predicates::orient3d;

/// Exact sign of `det[a, b, c]`: `1`, `-1` or `0`.
pub fn det3_sign(a: DVec3, b: DVec3, c: DVec3) -> i8 {
    let d = orient3d(a, b, c, DVec3::ZERO);
    if d > 0.0 {
        1
    } else if d < 0.0 {
        -1
    } else {
        0
    }
}

/// `det[a, b, c]` to within a few ulps of its value ([`crate::expansion::det3`]: double-double
/// with an error bound, exact expansion arithmetic when the bound fails), and exactly `0.0`
/// when the exact determinant is zero; its sign is always the exact predicate's. Used for
/// constructions (crossing parameters, barycentrics), never for decisions.
///
/// Earlier versions evaluated `det[a, b − a, c − a]` in double-double. That is accurate only
/// when the differences are exact (clustered points); for a short arc against a long one
/// (`det[q₀, q₁, p]` with `p` within `δ` of the long arc's great circle) the rounded
/// `p − q₀` left an absolute error of about `1e-16`, so a relative error of `1e-16/δ`.
pub(crate) fn det3_value(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = det3_sign(a, b, c);
    if s == 0 {
        return 0.0;
    }
    let v = crate::expansion::det3(a, b, c);
    // Equal signs by construction (both exact); the guard only covers underflowing
    // products, which sphere points of unit size never produce.
    if (v > 0.0) == (s > 0) && v != 0.0 { v } else { f64::from(s) * f64::MIN_POSITIVE }
}

/// Which mesh of an overlay a sphere point belongs to (B is the symbolically rotated one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphereSide {
    /// The unperturbed embedding.
    A,
    /// The symbolically rotated embedding.
    B,
}

fn zc(v: DVec3) -> DVec3 {
    DVec3::new(-v.y, v.x, 0.0)
}
fn xc(v: DVec3) -> DVec3 {
    DVec3::new(0.0, -v.z, v.y)
}
fn yc(v: DVec3) -> DVec3 {
    DVec3::new(v.z, 0.0, -v.x)
}

/// Sign (never 0 for valid input) of `det[p, q, r]` where `p, q` belong to mesh `arc` and `r`
/// to the other mesh, under the symbolic rotation of mesh B described in the module docs.
///
/// Returns `0` only if `p × q = 0` or `r = 0` (no valid embedding produces that).
pub fn side_of_arc_sos(arc: SphereSide, p: DVec3, q: DVec3, r: DVec3) -> i8 {
    let s = det3_sign(p, q, r);
    if s != 0 {
        return s;
    }
    match arc {
        SphereSide::A => {
            // det[p, q, R r]: r ← zⁱ xʲ yᵏ r.
            for k in 0..3 {
                let mut vk = r;
                for _ in 0..k {
                    vk = yc(vk);
                }
                for j in 0..3 {
                    let mut vj = vk;
                    for _ in 0..j {
                        vj = xc(vj);
                    }
                    for i in 0..3 {
                        if i + j + k == 0 {
                            continue;
                        }
                        let mut v = vj;
                        for _ in 0..i {
                            v = zc(v);
                        }
                        let s = det3_sign(p, q, v);
                        if s != 0 {
                            return s;
                        }
                    }
                }
            }
            0
        }
        SphereSide::B => {
            // det[R p, R q, r] = det[p, q, Rᵀ r]: r ← yᵏ xʲ zⁱ r, sign (−1)^{i+j+k}.
            for k in 0..3 {
                for j in 0..3 {
                    for i in 0..3 {
                        if i + j + k == 0 {
                            continue;
                        }
                        let mut v = r;
                        for _ in 0..i {
                            v = zc(v);
                        }
                        for _ in 0..j {
                            v = xc(v);
                        }
                        for _ in 0..k {
                            v = yc(v);
                        }
                        let s = det3_sign(p, q, v);
                        if s != 0 {
                            return if (i + j + k) % 2 == 0 { s } else { -s };
                        }
                    }
                }
            }
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn det3_value_is_accurate_under_cancellation() {
        let a = DVec3::new(1.0, 1e-9, 3.0);
        let b = DVec3::new(2.0, 2e-9 + 1e-24, 6.0);
        let c = DVec3::new(0.5, 7.0, 1.0);
        // b = 2a + δ·e_y exactly (Sterbenz), so det[a, b, c] = δ·(a_x c_z − a_z c_x).
        let delta = b.y - 2.0 * a.y;
        assert!(delta != 0.0);
        let v = det3_value(a, b, c);
        let expected = delta * (a.x * c.z - a.z * c.x);
        assert!((v - expected).abs() < 1e-9 * expected.abs(), "{v} vs {expected}");
        assert_eq!(det3_value(a, a * 2.0, c), 0.0);
    }

    #[test]
    fn det3_sign_convention() {
        assert_eq!(det3_sign(DVec3::X, DVec3::Y, DVec3::Z), 1);
        assert_eq!(det3_sign(DVec3::Y, DVec3::X, DVec3::Z), -1);
        assert_eq!(det3_sign(DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)), 0);
    }

    /// Real rotation by small angles must agree with the symbolic sign when the exact sign is
    /// zero and the angles are small enough, for generic cases.
    #[test]
    fn sos_matches_small_real_rotation() {
        let rot = |v: DVec3, e1: f64, e2: f64, e3: f64| {
            let ry = geom::DQuat::from_rotation_y(e3);
            let rx = geom::DQuat::from_rotation_x(e2);
            let rz = geom::DQuat::from_rotation_z(e1);
            rz * (rx * (ry * v))
        };
        let cases = [
            (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 1.0), DVec3::new(1.0, 1.0, 1.0)),
            (DVec3::new(1.0, 1.0, 0.0), DVec3::new(-1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)),
            (DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(2.0, 0.0, 1.0)),
            (DVec3::new(1.0, 2.0, 3.0), DVec3::new(3.0, 2.0, 1.0), DVec3::new(2.0, 2.0, 2.0)),
        ];
        for (p, q, r) in cases {
            assert_eq!(det3_sign(p, q, r), 0);
            let sym = side_of_arc_sos(SphereSide::A, p, q, r);
            assert_ne!(sym, 0);
            let real = p.cross(q).dot(rot(r, 1e-3, 1e-7, 1e-11));
            assert_eq!(sym as f64, real.signum(), "{p:?} {q:?} {r:?} {real}");
            let symb = side_of_arc_sos(SphereSide::B, p, q, r);
            let realb = rot(p, 1e-3, 1e-7, 1e-11).cross(rot(q, 1e-3, 1e-7, 1e-11)).dot(r);
            assert_eq!(symb as f64, realb.signum(), "B: {p:?} {q:?} {r:?} {realb}");
        }
    }

    #[test]
    fn sos_never_zero_on_axis_configurations() {
        let axes = [DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_X, DVec3::NEG_Y, DVec3::NEG_Z];
        for &p in &axes {
            for &q in &axes {
                if p.cross(q) == DVec3::ZERO {
                    continue;
                }
                for &r in &axes {
                    assert_ne!(side_of_arc_sos(SphereSide::A, p, q, r), 0);
                    assert_ne!(side_of_arc_sos(SphereSide::B, p, q, r), 0);
                }
            }
        }
    }
}
