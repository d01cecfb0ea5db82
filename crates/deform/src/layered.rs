//! Chadwick, Haumann & Parent's layered model (1989; §4.3.2, Fig. 4.30): FFD lattices as the
//! "muscle" layer between a skeleton and the skin.
//!
//! - [`KinematicLattice`]: lattice points placed relative to a hinge joint: each point follows
//!   the child link by a weight (0 = parent link, 1 = child link, between for the joint FFD)
//!   and bulges by a per-point offset scaled by the flexion, so the link FFDs swell and the
//!   joint FFD squeezes as the joint bends.
//! - [`SpringLattice`]: the lattice as mass points joined by springs and dampers along the
//!   lattice edges (and optionally face diagonals), its centre point anchored to the skeleton;
//!   the rest react to the anchor's motion and to gravity. Integrated by semi-implicit
//!   (symplectic) Euler with automatic sub-stepping, or by linearised implicit (backward)
//!   Euler, which is unconditionally stable (Baraff & Witkin 1998).

use std::fmt;

use geom::{DQuat, DVec3};

use crate::lattice::Lattice;
use crate::linalg::solve_spd;

/// Errors of the layered model.
#[derive(Clone, Debug, PartialEq)]
pub enum LayeredError {
    /// A per-point array has the wrong length.
    Length {
        /// `"weights"`, `"bulge"` or `"pinned"`.
        field: &'static str,
        /// Expected.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// A parameter is not finite or out of range (mass ≤ 0, stiffness < 0, ...).
    Parameter {
        /// The parameter.
        field: &'static str,
    },
    /// The implicit solve failed (singular system).
    Singular,
}

impl fmt::Display for LayeredError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LayeredError::Length { field, expected, got } => {
                write!(f, "{field}: need {expected} entries, got {got}")
            }
            LayeredError::Parameter { field } => write!(f, "{field} is out of range or not finite"),
            LayeredError::Singular => write!(f, "implicit spring solve: singular system"),
        }
    }
}

impl std::error::Error for LayeredError {}

/// Lattice points driven kinematically by a hinge joint angle.
#[derive(Clone, Debug)]
pub struct KinematicLattice {
    /// Rest lattice (joint angle 0).
    pub rest: Lattice,
    /// The joint centre.
    pub joint: DVec3,
    /// The hinge axis (unit length not required).
    pub axis: DVec3,
    /// Per control point: 0 follows the parent link, 1 the child link; between, the rotation
    /// angle is scaled (the joint FFD's panels rotate partially).
    pub weights: Vec<f64>,
    /// Per control point: displacement at a flexion of `max_angle` (muscle bulge), scaled by
    /// `|angle| / max_angle` and rotated with the point.
    pub bulge: Vec<DVec3>,
    /// The flexion at which the bulge is complete (radians, > 0).
    pub max_angle: f64,
}

impl KinematicLattice {
    /// The posed lattice at a joint angle (radians).
    pub fn pose(&self, angle: f64) -> Result<Lattice, LayeredError> {
        let n = self.rest.len();
        if self.weights.len() != n {
            return Err(LayeredError::Length {
                field: "weights",
                expected: n,
                got: self.weights.len(),
            });
        }
        if self.bulge.len() != n {
            return Err(LayeredError::Length {
                field: "bulge",
                expected: n,
                got: self.bulge.len(),
            });
        }
        if !(self.max_angle > 0.0 && self.max_angle.is_finite() && angle.is_finite()) {
            return Err(LayeredError::Parameter { field: "angle" });
        }
        let axis = self.axis.try_normalize().ok_or(LayeredError::Parameter { field: "axis" })?;
        let flex = (angle.abs() / self.max_angle).min(1.0);
        let mut out = self.rest.clone();
        for (i, p) in out.points_mut().iter_mut().enumerate() {
            let q = DQuat::from_axis_angle(axis, angle * self.weights[i]);
            *p = self.joint + q * (*p - self.joint + self.bulge[i] * flex);
        }
        Ok(out)
    }
}

/// The integrator of a [`SpringLattice`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Semi-implicit Euler, sub-stepped so that each sub-step is below `safety · 2/ω_max`
    /// (`ω_max²` = 4·`k_max`·(springs per point)/m bounds the stiffest mode).
    SemiImplicitEuler {
        /// Fraction of the stability limit per sub-step (e.g. 0.5).
        safety: f64,
    },
    /// Linearised backward Euler: one Newton step, `(M − h²K − hC) Δv = h(f + hK v)`.
    ImplicitEuler,
}

/// A spring–mass–damper lattice (Chadwick's dynamic layer).
#[derive(Clone, Debug)]
pub struct SpringLattice {
    rest: Lattice,
    springs: Vec<(usize, usize, f64)>,
    /// Current positions of the control points.
    pub positions: Vec<DVec3>,
    /// Current velocities.
    pub velocities: Vec<DVec3>,
    /// Points driven by the skeleton (the anchored centre); the rest are free.
    pub pinned: Vec<bool>,
    /// Mass of each point (> 0).
    pub mass: f64,
    /// Spring stiffness (≥ 0).
    pub stiffness: f64,
    /// Damping coefficient along the springs (≥ 0).
    pub damping: f64,
    /// Gravity acceleration.
    pub gravity: DVec3,
    /// The integrator.
    pub integrator: Integrator,
}

impl SpringLattice {
    /// Springs along every lattice edge, plus the face diagonals when `shear` is set; the centre
    /// point (or the point nearest the centre) is pinned.
    pub fn new(rest: &Lattice, shear: bool) -> Self {
        let [nu, nv, nw] = rest.resolution();
        let mut springs = Vec::new();
        let p = rest.points();
        let mut add = |a: usize, b: usize| springs.push((a, b, p[a].distance(p[b])));
        for k in 0..nw {
            for j in 0..nv {
                for i in 0..nu {
                    let a = rest.index(i, j, k);
                    if i + 1 < nu {
                        add(a, rest.index(i + 1, j, k));
                    }
                    if j + 1 < nv {
                        add(a, rest.index(i, j + 1, k));
                    }
                    if k + 1 < nw {
                        add(a, rest.index(i, j, k + 1));
                    }
                    if shear {
                        if i + 1 < nu && j + 1 < nv {
                            add(a, rest.index(i + 1, j + 1, k));
                            add(rest.index(i + 1, j, k), rest.index(i, j + 1, k));
                        }
                        if i + 1 < nu && k + 1 < nw {
                            add(a, rest.index(i + 1, j, k + 1));
                            add(rest.index(i + 1, j, k), rest.index(i, j, k + 1));
                        }
                        if j + 1 < nv && k + 1 < nw {
                            add(a, rest.index(i, j + 1, k + 1));
                            add(rest.index(i, j + 1, k), rest.index(i, j, k + 1));
                        }
                    }
                }
            }
        }
        let mut pinned = vec![false; rest.len()];
        pinned[rest.index(nu / 2, nv / 2, nw / 2)] = true;
        SpringLattice {
            rest: rest.clone(),
            springs,
            positions: rest.points().to_vec(),
            velocities: vec![DVec3::ZERO; rest.len()],
            pinned,
            mass: 1.0,
            stiffness: 100.0,
            damping: 1.0,
            gravity: DVec3::new(0.0, -9.81, 0.0),
            integrator: Integrator::ImplicitEuler,
        }
    }

    /// The index of the anchored centre point.
    pub fn centre(&self) -> usize {
        let [nu, nv, nw] = self.rest.resolution();
        self.rest.index(nu / 2, nv / 2, nw / 2)
    }

    /// The springs `(a, b, rest length)`.
    pub fn springs(&self) -> &[(usize, usize, f64)] {
        &self.springs
    }

    /// The current lattice (for an FFD).
    pub fn lattice(&self) -> Lattice {
        let mut l = self.rest.clone();
        l.points_mut().copy_from_slice(&self.positions);
        l
    }

    /// Total energy: kinetic + spring + gravitational (relative to y = 0 along −gravity).
    pub fn energy(&self) -> f64 {
        let k: f64 = self
            .velocities
            .iter()
            .zip(&self.pinned)
            .filter(|(_, p)| !**p)
            .map(|(v, _)| 0.5 * self.mass * v.length_squared())
            .sum();
        let s: f64 = self
            .springs
            .iter()
            .map(|&(a, b, l)| {
                let e = self.positions[a].distance(self.positions[b]) - l;
                0.5 * self.stiffness * e * e
            })
            .sum();
        let g: f64 = self
            .positions
            .iter()
            .zip(&self.pinned)
            .filter(|(_, p)| !**p)
            .map(|(x, _)| -self.mass * self.gravity.dot(*x))
            .sum();
        k + s + g
    }

    fn check(&self) -> Result<(), LayeredError> {
        let n = self.rest.len();
        if self.pinned.len() != n {
            return Err(LayeredError::Length {
                field: "pinned",
                expected: n,
                got: self.pinned.len(),
            });
        }
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return Err(LayeredError::Parameter { field: "mass" });
        }
        if !(self.stiffness >= 0.0 && self.stiffness.is_finite()) {
            return Err(LayeredError::Parameter { field: "stiffness" });
        }
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return Err(LayeredError::Parameter { field: "damping" });
        }
        if !self.gravity.is_finite() {
            return Err(LayeredError::Parameter { field: "gravity" });
        }
        Ok(())
    }

    fn forces(&self, x: &[DVec3], v: &[DVec3]) -> Vec<DVec3> {
        let mut f: Vec<DVec3> = vec![self.gravity * self.mass; x.len()];
        for &(a, b, l) in &self.springs {
            let d = x[b] - x[a];
            let len = d.length();
            if len == 0.0 {
                continue;
            }
            let u = d / len;
            let fs = u * (self.stiffness * (len - l) + self.damping * (v[b] - v[a]).dot(u));
            f[a] += fs;
            f[b] -= fs;
        }
        f
    }

    /// Advances by `dt` (frames are `1/fps` seconds) with the pinned points moved rigidly by
    /// `anchor_motion` (the skeleton's motion of the centre over this step).
    pub fn step(&mut self, dt: f64, anchor_motion: DVec3) -> Result<(), LayeredError> {
        self.check()?;
        if !(dt > 0.0 && dt.is_finite() && anchor_motion.is_finite()) {
            return Err(LayeredError::Parameter { field: "dt" });
        }
        match self.integrator {
            Integrator::SemiImplicitEuler { safety } => {
                if !(safety > 0.0 && safety <= 1.0) {
                    return Err(LayeredError::Parameter { field: "safety" });
                }
                let per_point =
                    6.0 + if self.springs.len() > 3 * self.rest.len() { 12.0 } else { 0.0 };
                let omega = (4.0 * self.stiffness * per_point / self.mass).sqrt()
                    + 2.0 * self.damping * per_point / self.mass;
                let hmax = safety * 2.0 / omega.max(1e-12);
                let n = (dt / hmax).ceil().clamp(1.0, 1e6) as usize;
                let h = dt / n as f64;
                for _ in 0..n {
                    let f = self.forces(&self.positions, &self.velocities);
                    for i in 0..self.positions.len() {
                        if self.pinned[i] {
                            self.velocities[i] = anchor_motion / dt;
                            self.positions[i] += anchor_motion / n as f64;
                        } else {
                            self.velocities[i] += f[i] / self.mass * h;
                            self.positions[i] += self.velocities[i] * h;
                        }
                    }
                }
            }
            Integrator::ImplicitEuler => self.implicit_step(dt, anchor_motion)?,
        }
        Ok(())
    }

    fn implicit_step(&mut self, h: f64, anchor_motion: DVec3) -> Result<(), LayeredError> {
        let n = self.positions.len();
        // move the anchors first (kinematic)
        for i in 0..n {
            if self.pinned[i] {
                self.positions[i] += anchor_motion;
                self.velocities[i] = anchor_motion / h;
            }
        }
        let free: Vec<usize> = (0..n).filter(|&i| !self.pinned[i]).collect();
        let mut slot = vec![usize::MAX; n];
        for (s, &i) in free.iter().enumerate() {
            slot[i] = s;
        }
        let m = 3 * free.len();
        if m == 0 {
            return Ok(());
        }
        let x = &self.positions;
        let v = &self.velocities;
        let f = self.forces(x, v);
        // A = M − h² K − h C (SPD for these spring Jacobians), b = h (f + h K v)
        let mut a = vec![0.0; m * m];
        let mut b = vec![0.0; m];
        for (s, &i) in free.iter().enumerate() {
            for c in 0..3 {
                a[(3 * s + c) * m + 3 * s + c] = self.mass;
                b[3 * s + c] = h * f[i][c];
            }
        }
        for &(p, q, l) in &self.springs {
            let d = x[q] - x[p];
            let len = d.length();
            if len == 0.0 {
                continue;
            }
            let u = d / len;
            // −∂f_p/∂x_p = K_e: stiffness k(uuᵀ + (1 − l/len)(I − uuᵀ)), clamped to stay PSD
            let t = (1.0 - l / len).max(0.0);
            let mut ke = [[0.0; 3]; 3];
            let mut ce = [[0.0; 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    let uu = u[r] * u[c];
                    let id = if r == c { 1.0 } else { 0.0 };
                    ke[r][c] = self.stiffness * (uu + t * (id - uu));
                    ce[r][c] = self.damping * uu;
                }
            }
            let dv = v[q] - v[p];
            for (me, other) in [(p, q), (q, p)] {
                if slot[me] == usize::MAX {
                    continue;
                }
                let sm = slot[me];
                let sgn = if me == p { 1.0 } else { -1.0 };
                for r in 0..3 {
                    // b += h² (∂f/∂x) v: for row p that is K_e (v_q − v_p)
                    let kv: f64 = (0..3).map(|c| ke[r][c] * dv[c]).sum();
                    b[3 * sm + r] += h * h * sgn * kv;
                    for c in 0..3 {
                        let w = h * h * ke[r][c] + h * ce[r][c];
                        a[(3 * sm + r) * m + 3 * sm + c] += w;
                        // a pinned end has a known velocity: no unknown, no column
                        if slot[other] != usize::MAX {
                            a[(3 * sm + r) * m + 3 * slot[other] + c] -= w;
                        }
                    }
                }
            }
        }
        let dv = solve_spd(&a, &b, m).ok_or(LayeredError::Singular)?;
        for (s, &i) in free.iter().enumerate() {
            let d = DVec3::new(dv[3 * s], dv[3 * s + 1], dv[3 * s + 2]);
            self.velocities[i] += d;
            self.positions[i] += self.velocities[i] * h;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Parallelepiped;
    use test_support::assert_close;

    fn lattice() -> Lattice {
        Lattice::new(
            Parallelepiped::axis_aligned(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap(),
            [3, 3, 3],
        )
        .unwrap()
    }

    #[test]
    fn kinematic_lattice_follows_the_joint() {
        let rest = Lattice::new(
            Parallelepiped::axis_aligned(DVec3::new(-2.0, -0.5, -0.5), DVec3::new(2.0, 0.5, 0.5))
                .unwrap(),
            [5, 4, 2],
        )
        .unwrap();
        let n = rest.len();
        let weights: Vec<f64> =
            (0..n).map(|i| (rest.ijk(i)[0] as f64 / 4.0 - 0.25).clamp(0.0, 0.5) * 2.0).collect();
        let bulge: Vec<DVec3> = (0..n)
            .map(|i| if rest.ijk(i)[1] == 3 { DVec3::Y * 0.2 } else { DVec3::ZERO })
            .collect();
        let k = KinematicLattice {
            rest: rest.clone(),
            joint: DVec3::ZERO,
            axis: DVec3::Z,
            weights,
            bulge,
            max_angle: 1.5,
        };
        assert_eq!(k.pose(0.0).unwrap(), rest);
        let p = k.pose(1.5).unwrap();
        // the far end of the child link rotated rigidly by the full angle (plus its bulge)
        let q = rest.point(4, 0, 0);
        assert_close!(
            p.point(4, 0, 0).to_array(),
            (DQuat::from_rotation_z(1.5) * q).to_array(),
            1e-14
        );
        // parent link fixed
        assert_eq!(p.point(0, 0, 0), rest.point(0, 0, 0));
        assert_close!(p.point(0, 3, 1).y - rest.point(0, 3, 1).y, 0.2, 1e-14);
    }

    #[test]
    fn spring_lattice_stiff_springs_stable_at_24_fps() {
        for integ in [Integrator::ImplicitEuler, Integrator::SemiImplicitEuler { safety: 0.5 }] {
            let mut s = SpringLattice::new(&lattice(), true);
            s.stiffness = 1e4;
            s.damping = 2.0;
            s.integrator = integ;
            let dt = 1.0 / 24.0;
            // the skeleton swings the centre (1 along x over 1 s), then holds it still
            let mut x = 0.0;
            for f in 1..=24 {
                let nx = 0.5 * (1.0 - (std::f64::consts::PI * f as f64 / 24.0).cos());
                s.step(dt, DVec3::new(nx - x, 0.0, 0.0)).unwrap();
                x = nx;
            }
            let e0 = s.energy();
            for _ in 0..96 {
                s.step(dt, DVec3::ZERO).unwrap();
            }
            assert!(s.positions.iter().all(|p| p.is_finite()), "{integ:?}");
            assert!(s.energy() <= e0 + 1e-9, "{integ:?}: energy grew {} -> {}", e0, s.energy());
            let c = s.centre();
            assert_close!(s.positions[c].to_array(), [1.0, 0.0, 0.0], 1e-12);
            // stiff springs stay near their rest lengths (no blow-up)
            let strain = s
                .springs()
                .iter()
                .map(|&(a, b, l)| (s.positions[a].distance(s.positions[b]) - l).abs() / l)
                .fold(0.0, f64::max);
            assert!(strain < 0.05, "{integ:?}: strain {strain}");
            if integ == Integrator::ImplicitEuler {
                // backward Euler damps every mode: the lattice has settled around the centre
                let spread = s
                    .positions
                    .iter()
                    .zip(lattice().points())
                    .map(|(p, r)| (*p - *r - DVec3::X).length())
                    .fold(0.0, f64::max);
                assert!(spread < 0.1, "{integ:?}: {spread}");
            }
        }
    }

    #[test]
    fn spring_lattice_rejects_bad_parameters() {
        let mut s = SpringLattice::new(&lattice(), false);
        s.mass = 0.0;
        assert_eq!(s.step(0.1, DVec3::ZERO), Err(LayeredError::Parameter { field: "mass" }));
    }
}
