//! Exact geometric predicates.
//!
//! Shewchuk's adaptive-precision predicates (through the `robust` crate): the sign of each
//! result is exact for any finite `f64` input, so decisions built on them are consistent.
//! The magnitude is only an approximation of the determinant.

use glam::{DVec2, DVec3};

fn c2(p: DVec2) -> robust::Coord<f64> {
    robust::Coord { x: p.x, y: p.y }
}

fn c3(p: DVec3) -> robust::Coord3D<f64> {
    robust::Coord3D { x: p.x, y: p.y, z: p.z }
}

/// Sign of the turn `a → b → c`: positive if counter-clockwise (with y up), negative if
/// clockwise, zero if collinear. Exact in sign.
pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    robust::orient2d(c2(a), c2(b), c2(c))
}

/// Positive if `d` lies below the plane through `a`, `b`, `c` — where "above" is the side from
/// which `a, b, c` appear counter-clockwise — negative if above, zero if coplanar. Exact in
/// sign. (Equivalently: the sign of `det[a−d, b−d, c−d]`.)
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Positive if `d` lies inside the circle through `a, b, c` (given counter-clockwise), negative
/// outside, zero on it. Exact in sign.
pub fn incircle(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    robust::incircle(c2(a), c2(b), c2(c), c2(d))
}

/// Positive if `e` lies inside the sphere through `a, b, c, d` (with `orient3d(a,b,c,d) > 0`),
/// negative outside, zero on it. Exact in sign.
pub fn insphere(a: DVec3, b: DVec3, c: DVec3, d: DVec3, e: DVec3) -> f64 {
    robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orient2d_signs() {
        let (a, b) = (DVec2::ZERO, DVec2::X);
        assert!(orient2d(a, b, DVec2::Y) > 0.0);
        assert!(orient2d(a, b, -DVec2::Y) < 0.0);
        assert_eq!(orient2d(a, b, DVec2::new(2.0, 0.0)), 0.0);
    }

    #[test]
    fn orient2d_is_exact_near_degeneracy() {
        // Points that naive floating-point arithmetic misclassifies (Kettner et al.).
        let a = DVec2::new(0.5, 0.5);
        let b = DVec2::new(12.0, 12.0);
        let c = DVec2::new(24.0, 24.0);
        for i in 0..64 {
            let p = DVec2::new(a.x + f64::EPSILON * i as f64, a.y);
            let s = orient2d(p, b, c);
            // p is on the line only for i = 0; otherwise it lies below (clockwise turn).
            if i == 0 { assert_eq!(s, 0.0) } else { assert!(s < 0.0, "i = {i}") }
        }
    }

    #[test]
    fn orient3d_and_spheres() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert!(orient3d(a, b, c, DVec3::NEG_Z) > 0.0);
        assert!(orient3d(a, b, c, DVec3::Z) < 0.0);
        assert_eq!(orient3d(a, b, c, DVec3::new(3.0, 4.0, 0.0)), 0.0);
        assert!(incircle(DVec2::X, DVec2::Y, -DVec2::X, DVec2::ZERO) > 0.0);
        assert!(incircle(DVec2::X, DVec2::Y, -DVec2::X, DVec2::splat(2.0)) < 0.0);
        let d = DVec3::NEG_Z;
        assert!(insphere(a, b, c, d, DVec3::splat(0.1) * DVec3::new(1.0, 1.0, -1.0)) > 0.0);
        assert!(insphere(a, b, c, d, DVec3::splat(5.0)) < 0.0);
    }
}
