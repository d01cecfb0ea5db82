//! Extended FFD on cylindrical and spherical lattices (Coquillart 1990; §4.3.2, Fig. 4.23).
//!
//! A cylindrical lattice merges the opposite boundary planes of the θ direction (periodic taps)
//! and collapses every point on the axis into one control point per z row. A spherical lattice
//! additionally collapses the centre into one point and each ring's poles into one point per
//! radius. Each axis uses one of the four-tap local bases of [`Basis`]; taps below the axis (or
//! beyond a pole) are mirrored across it to the point half a turn away when the θ count is
//! even, otherwise clamped. The deformation is in displacement form, so an undeformed
//! lattice is exactly the identity.

use std::f64::consts::{PI, TAU};
use std::fmt;

use geom::{DAffine3, DVec3};
use rayon::prelude::*;

use crate::basis::{Basis, cubic_weights};

/// The lattice shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurvilinearKind {
    /// `(r, θ, z)`: radius `[0, R]`, full turn, height `[0, H]` along the local z axis.
    Cylindrical,
    /// `(r, θ, φ)`: radius `[0, R]`, azimuth θ, polar angle `φ ∈ [0, π]` from the local +z.
    Spherical,
}

/// Errors of curvilinear lattices.
#[derive(Clone, Debug, PartialEq)]
pub enum CurvilinearError {
    /// A resolution below the minimum (2 radial, 3 around, 1 (cylinder) or 3 (sphere) along).
    Resolution {
        /// Axis 0 (r), 1 (θ) or 2 (z or φ).
        axis: usize,
        /// Given.
        got: usize,
    },
    /// Radius or height not positive and finite.
    Size {
        /// `"radius"` or `"height"`.
        field: &'static str,
    },
    /// The Bernstein basis is not supported on curvilinear lattices.
    Basis,
    /// Posed points of the wrong count or non-finite.
    Points {
        /// Expected count.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// The frame is singular or not finite.
    Frame,
}

impl fmt::Display for CurvilinearError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CurvilinearError::Resolution { axis, got } => {
                write!(f, "curvilinear lattice resolution[{axis}] = {got} is too small")
            }
            CurvilinearError::Size { field } => {
                write!(f, "curvilinear lattice {field} must be positive and finite")
            }
            CurvilinearError::Basis => write!(
                f,
                "curvilinear lattices use the local bases (linear, cardinal, catmull_rom, bspline)"
            ),
            CurvilinearError::Points { expected, got } => {
                write!(f, "curvilinear lattice needs {expected} finite control points, got {got}")
            }
            CurvilinearError::Frame => {
                write!(f, "curvilinear lattice frame is singular or not finite")
            }
        }
    }
}

impl std::error::Error for CurvilinearError {}

/// A cylindrical or spherical control lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvilinearLattice {
    kind: CurvilinearKind,
    frame: DAffine3,
    inv: DAffine3,
    radius: f64,
    height: f64,
    res: [usize; 3],
    /// Grid node `(ir, iθ, iz)` → unique control point.
    map: Vec<u32>,
    rest: Vec<DVec3>,
    /// The control points (unique; collapsed nodes share one).
    pub points: Vec<DVec3>,
}

impl CurvilinearLattice {
    /// A rest lattice. `frame` maps local to world (the axis is the local z through the local
    /// origin; θ = 0 is the local +x); `height` is ignored for spherical lattices. Resolution:
    /// `[nr ≥ 2, nθ ≥ 3, nz ≥ 1]` (cylinder) or `[nr ≥ 2, nθ ≥ 3, nφ ≥ 3]` (sphere).
    pub fn new(
        kind: CurvilinearKind,
        frame: DAffine3,
        radius: f64,
        height: f64,
        res: [usize; 3],
    ) -> Result<Self, CurvilinearError> {
        let min = [2, 3, if kind == CurvilinearKind::Cylindrical { 1 } else { 3 }];
        for a in 0..3 {
            if res[a] < min[a] || res[a] > 4096 {
                return Err(CurvilinearError::Resolution { axis: a, got: res[a] });
            }
        }
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(CurvilinearError::Size { field: "radius" });
        }
        if kind == CurvilinearKind::Cylindrical && !(height > 0.0 && height.is_finite()) {
            return Err(CurvilinearError::Size { field: "height" });
        }
        if !frame.is_finite() || frame.matrix3.determinant().abs() < 1e-300 {
            return Err(CurvilinearError::Frame);
        }
        let [nr, nt, nz] = res;
        let mut map = vec![0u32; nr * nt * nz];
        let mut rest = Vec::new();
        let mut unique = std::collections::HashMap::new();
        for iz in 0..nz {
            for it in 0..nt {
                for ir in 0..nr {
                    let key = match kind {
                        CurvilinearKind::Cylindrical if ir == 0 => (0, 0, iz),
                        CurvilinearKind::Spherical if ir == 0 => (0, 0, 0),
                        CurvilinearKind::Spherical if iz == 0 => (ir, 0, 0),
                        CurvilinearKind::Spherical if iz == nz - 1 => (ir, 0, nz - 1),
                        _ => (ir, it, iz),
                    };
                    let next = rest.len() as u32;
                    let id = *unique.entry(key).or_insert_with(|| {
                        let (r, th) = (
                            radius * key.0 as f64 / (nr - 1) as f64,
                            TAU * key.1 as f64 / nt as f64,
                        );
                        let local = match kind {
                            CurvilinearKind::Cylindrical => {
                                let z = if nz > 1 {
                                    height * key.2 as f64 / (nz - 1) as f64
                                } else {
                                    0.5 * height
                                };
                                DVec3::new(r * th.cos(), r * th.sin(), z)
                            }
                            CurvilinearKind::Spherical => {
                                let ph = PI * key.2 as f64 / (nz - 1) as f64;
                                DVec3::new(
                                    r * ph.sin() * th.cos(),
                                    r * ph.sin() * th.sin(),
                                    r * ph.cos(),
                                )
                            }
                        };
                        rest.push(frame.transform_point3(local));
                        next
                    });
                    map[ir + nr * (it + nt * iz)] = id;
                }
            }
        }
        Ok(CurvilinearLattice {
            kind,
            frame,
            inv: frame.inverse(),
            radius,
            height,
            res,
            map,
            points: rest.clone(),
            rest,
        })
    }

    /// The kind.
    pub fn kind(&self) -> CurvilinearKind {
        self.kind
    }

    /// Grid nodes per axis.
    pub fn resolution(&self) -> [usize; 3] {
        self.res
    }

    /// The unique control point of grid node `(ir, iθ, iz)` (collapsed nodes share one).
    pub fn node(&self, ir: usize, it: usize, iz: usize) -> usize {
        self.map[ir + self.res[0] * (it + self.res[1] * iz)] as usize
    }

    /// Rest positions of the unique control points.
    pub fn rest_points(&self) -> &[DVec3] {
        &self.rest
    }

    /// Lattice coordinates `(r, θ, z)` (in node units) of a world point.
    pub fn lattice_coords(&self, p: DVec3) -> DVec3 {
        let q = self.inv.transform_point3(p);
        let [nr, nt, nz] = self.res;
        let mut th = q.y.atan2(q.x);
        if th < 0.0 {
            th += TAU;
        }
        match self.kind {
            CurvilinearKind::Cylindrical => {
                let z = if nz > 1 { q.z / self.height * (nz - 1) as f64 } else { 0.0 };
                DVec3::new(
                    q.truncate().length() / self.radius * (nr - 1) as f64,
                    th / TAU * nt as f64,
                    z,
                )
            }
            CurvilinearKind::Spherical => {
                let r = q.length();
                let ph = if r > 0.0 { (q.z / r).clamp(-1.0, 1.0).acos() } else { 0.0 };
                DVec3::new(
                    r / self.radius * (nr - 1) as f64,
                    th / TAU * nt as f64,
                    ph / PI * (nz - 1) as f64,
                )
            }
        }
    }

    /// Node of signed indices after wrapping θ, mirroring across the axis and the poles and
    /// clamping the rest.
    fn resolve(&self, mut ir: i64, mut it: i64, mut iz: i64) -> usize {
        let [nr, nt, nz] = self.res.map(|n| n as i64);
        let half = if nt % 2 == 0 { Some(nt / 2) } else { None };
        if ir < 0 {
            match half {
                Some(h) => {
                    ir = -ir;
                    it += h;
                    if self.kind == CurvilinearKind::Spherical {
                        iz = nz - 1 - iz;
                    }
                }
                None => ir = 0,
            }
        }
        if self.kind == CurvilinearKind::Spherical && (iz < 0 || iz > nz - 1) {
            match half {
                Some(h) => {
                    iz = if iz < 0 { -iz } else { 2 * (nz - 1) - iz };
                    it += h;
                }
                None => iz = iz.clamp(0, nz - 1),
            }
        }
        let ir = ir.clamp(0, nr - 1) as usize;
        let it = it.rem_euclid(nt) as usize;
        let iz = iz.clamp(0, nz - 1) as usize;
        self.node(ir, it, iz)
    }

    /// Deforms points (world) with the current control points and one basis per axis.
    pub fn deform(
        &self,
        basis: [Basis; 3],
        positions: &mut [DVec3],
    ) -> Result<(), CurvilinearError> {
        if basis.contains(&Basis::Bernstein) {
            return Err(CurvilinearError::Basis);
        }
        if self.points.len() != self.rest.len() || self.points.iter().any(|p| !p.is_finite()) {
            return Err(CurvilinearError::Points {
                expected: self.rest.len(),
                got: self.points.len(),
            });
        }
        let d: Vec<DVec3> = self.points.iter().zip(&self.rest).map(|(p, r)| *p - *r).collect();
        let nz = self.res[2];
        positions.par_chunks_mut(2048).for_each(|chunk| {
            for p in chunk {
                let c = self.lattice_coords(*p);
                let taps = |x: f64, b: Basis, single: bool| -> (i64, [f64; 4]) {
                    if single {
                        return (0, [0.0, 1.0, 0.0, 0.0]);
                    }
                    let f = x.floor();
                    (f as i64, cubic_weights(b, x - f))
                };
                let (r0, wr) = taps(c.x.min(1e9), basis[0], false);
                let (t0, wt) = taps(c.y, basis[1], false);
                let (z0, wz) = taps(c.z.clamp(-3.0, nz as f64 + 3.0), basis[2], nz == 1);
                let mut acc = DVec3::ZERO;
                for (kz, wzk) in wz.iter().enumerate() {
                    if *wzk == 0.0 {
                        continue;
                    }
                    for (kt, wtk) in wt.iter().enumerate() {
                        for (kr, wrk) in wr.iter().enumerate() {
                            let w = wrk * wtk * wzk;
                            if w != 0.0 {
                                let n = self.resolve(
                                    r0 + kr as i64 - 1,
                                    t0 + kt as i64 - 1,
                                    z0 + kz as i64 - 1,
                                );
                                acc += d[n] * w;
                            }
                        }
                    }
                }
                *p += acc;
            }
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    fn pts() -> Vec<DVec3> {
        (0..300)
            .map(|k| {
                let a = k as f64;
                DVec3::new((a * 0.37).sin() * 0.9, (a * 0.53).cos() * 0.9, (a * 0.011) % 2.0 - 0.2)
            })
            .collect()
    }

    #[test]
    fn curvilinear_identity_and_translation() {
        for kind in [CurvilinearKind::Cylindrical, CurvilinearKind::Spherical] {
            let mut l = CurvilinearLattice::new(
                kind,
                DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.1)),
                1.2,
                2.0,
                [4, 8, 5],
            )
            .unwrap();
            for b in [Basis::BSpline, Basis::CatmullRom, Basis::Linear] {
                let mut p = pts();
                l.deform([b; 3], &mut p).unwrap();
                for (a, e) in p.iter().zip(pts()) {
                    assert_close!(a.to_array(), e.to_array(), 1e-14);
                }
            }
            let t = DVec3::new(0.3, -0.2, 0.5);
            l.points.iter_mut().for_each(|q| *q += t);
            let mut p = pts();
            l.deform([Basis::BSpline; 3], &mut p).unwrap();
            for (a, e) in p.iter().zip(pts()) {
                assert_close!(a.to_array(), (e + t).to_array(), 1e-13);
            }
        }
    }

    #[test]
    fn cylindrical_collapsed_axis_and_periodic_continuity() {
        let mut l = CurvilinearLattice::new(
            CurvilinearKind::Cylindrical,
            DAffine3::IDENTITY,
            1.0,
            2.0,
            [3, 6, 4],
        )
        .unwrap();
        // all axis nodes of a row are one control point
        assert_eq!(l.node(0, 0, 2), l.node(0, 5, 2));
        assert_eq!(l.rest_points().len(), 4 + 2 * 6 * 4);
        for (n, q) in l.points.iter_mut().enumerate() {
            *q +=
                DVec3::new((n as f64 * 0.7).sin(), (n as f64 * 1.3).cos(), (n as f64 * 0.3).sin())
                    * 0.1;
        }
        // continuity across θ = 0 (periodic) with C¹ B-spline taps
        let e = |th: f64| {
            let mut p = [DVec3::new(0.6 * th.cos(), 0.6 * th.sin(), 0.7)];
            l.deform([Basis::BSpline; 3], &mut p).unwrap();
            p[0]
        };
        let h = 1e-6;
        assert_close!(e(-h).to_array(), e(h).to_array(), 1e-5);
        let (dl, dr) = ((e(0.0) - e(-1e-4)) / 1e-4, (e(1e-4) - e(0.0)) / 1e-4);
        assert_close!(dl.to_array(), dr.to_array(), 1e-3);
        // continuity through the axis
        let f = |x: f64| {
            let mut p = [DVec3::new(x, 0.0, 0.7)];
            l.deform([Basis::BSpline; 3], &mut p).unwrap();
            p[0]
        };
        assert_close!(f(-1e-7).to_array(), f(1e-7).to_array(), 1e-5);
    }

    #[test]
    fn cylindrical_rotation_of_control_points_rotates_approximately() {
        // Rotating every control point by α about the axis rotates the mesh up to the chordal
        // error of interpolating a rotation's cartesian displacement around the rings (about the
        // sagitta R(1 − cos(π/16)) ≈ 0.017 at R = 0.9).
        let mut l = CurvilinearLattice::new(
            CurvilinearKind::Cylindrical,
            DAffine3::IDENTITY,
            1.0,
            2.0,
            [3, 16, 3],
        )
        .unwrap();
        let rot = DAffine3::from_rotation_z(TAU / 16.0);
        l.points.iter_mut().for_each(|q| *q = rot.transform_point3(*q));
        // points inside the lattice (radius 1, height 2)
        let inside: Vec<DVec3> = pts()
            .into_iter()
            .map(|p| DVec3::new(p.x * 0.9, p.y * 0.9, p.z.abs()))
            .filter(|p| p.truncate().length() < 0.95)
            .collect();
        let mut p = inside.clone();
        l.deform([Basis::CatmullRom; 3], &mut p).unwrap();
        for (a, e) in p.iter().zip(inside) {
            assert_close!(a.to_array(), rot.transform_point3(e).to_array(), 0.02);
        }
    }

    #[test]
    fn curvilinear_errors() {
        assert!(matches!(
            CurvilinearLattice::new(
                CurvilinearKind::Cylindrical,
                DAffine3::IDENTITY,
                1.0,
                2.0,
                [1, 8, 3]
            ),
            Err(CurvilinearError::Resolution { axis: 0, got: 1 })
        ));
        let l = CurvilinearLattice::new(
            CurvilinearKind::Spherical,
            DAffine3::IDENTITY,
            1.0,
            0.0,
            [2, 4, 3],
        )
        .unwrap();
        assert!(matches!(l.deform([Basis::Bernstein; 3], &mut []), Err(CurvilinearError::Basis)));
    }
}
