//! Barr's global deformations (Barr 1984; §4.3.2 "Global deformation", Figs. 4.16–4.19) and
//! Maya-style nonlinear deformers (flare, squash, sine, wave).
//!
//! Every deformer works in a local *handle* frame (`frame`: local → world; identity by default)
//! whose local **z axis is the deform axis**, as the chapter's figures use it. Orient the frame
//! to deform along another axis.

use std::fmt;
use std::sync::Arc;

use geom::{DAffine3, DVec3};
use rayon::prelude::*;

/// A scalar function of the deform-axis coordinate: a taper profile `r(z)` or twist angle
/// `θ(z)`.
#[derive(Clone)]
pub enum Profile {
    /// `f(z) = c`.
    Constant(f64),
    /// `f(z) = a + b·z`.
    Linear {
        /// Value at z = 0.
        a: f64,
        /// Slope.
        b: f64,
    },
    /// Piecewise linear through `(z, f)` points sorted by z; constant beyond the ends.
    Table(Vec<(f64, f64)>),
    /// Any function.
    Custom(Arc<dyn Fn(f64) -> f64 + Send + Sync>),
}

impl fmt::Debug for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Profile::Constant(c) => write!(f, "Constant({c})"),
            Profile::Linear { a, b } => write!(f, "Linear {{ a: {a}, b: {b} }}"),
            Profile::Table(t) => write!(f, "Table({t:?})"),
            Profile::Custom(_) => write!(f, "Custom(..)"),
        }
    }
}

impl Profile {
    /// Evaluates the profile.
    #[inline]
    pub fn eval(&self, z: f64) -> f64 {
        match self {
            Profile::Constant(c) => *c,
            Profile::Linear { a, b } => a + b * z,
            Profile::Table(t) => table(t, z),
            Profile::Custom(f) => f(z),
        }
    }

    fn check(&self) -> Result<(), BarrError> {
        match self {
            Profile::Constant(c) if !c.is_finite() => {
                Err(BarrError::NonFinite { field: "profile" })
            }
            Profile::Linear { a, b } if !(a.is_finite() && b.is_finite()) => {
                Err(BarrError::NonFinite { field: "profile" })
            }
            Profile::Table(t) => {
                if t.is_empty() {
                    return Err(BarrError::EmptyProfile);
                }
                if t.iter().any(|(z, f)| !z.is_finite() || !f.is_finite()) {
                    return Err(BarrError::NonFinite { field: "profile" });
                }
                if let Some(i) = t.windows(2).position(|w| w[1].0 < w[0].0) {
                    return Err(BarrError::ProfileNotSorted { index: i + 1 });
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

fn table(t: &[(f64, f64)], z: f64) -> f64 {
    let i = t.partition_point(|p| p.0 <= z);
    if i == 0 {
        return t[0].1;
    }
    if i == t.len() {
        return t[t.len() - 1].1;
    }
    let (a, b) = (t[i - 1], t[i]);
    if b.0 == a.0 {
        return b.1;
    }
    a.1 + (b.1 - a.1) * (z - a.0) / (b.0 - a.0)
}

/// Errors of the global deformers.
#[derive(Clone, Debug, PartialEq)]
pub enum BarrError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// The parameter.
        field: &'static str,
    },
    /// A profile table has no points.
    EmptyProfile,
    /// A profile table's z values decrease at `index`.
    ProfileNotSorted {
        /// The offending entry.
        index: usize,
    },
    /// A range with `low ≥ high` (bounds, bend region, radii) or a non-positive wavelength.
    BadRange {
        /// The parameter.
        field: &'static str,
    },
}

impl fmt::Display for BarrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BarrError::NonFinite { field } => write!(f, "{field} is not finite"),
            BarrError::EmptyProfile => write!(f, "profile table is empty"),
            BarrError::ProfileNotSorted { index } => {
                write!(f, "profile table z values must not decrease (entry {index})")
            }
            BarrError::BadRange { field } => {
                write!(f, "{field}: need low < high (and a positive length)")
            }
        }
    }
}

impl std::error::Error for BarrError {}

/// A global deformation of the handle frame's local coordinates.
#[derive(Clone, Debug)]
pub enum GlobalDeform {
    /// Taper (Fig. 4.16): `x' = r(z)x, y' = r(z)y, z' = z` with any profile `r`.
    Taper(Profile),
    /// Twist (Fig. 4.17): rotation about z by `θ(z)`.
    Twist(Profile),
    /// The chapter's bend (Fig. 4.18) about an axis parallel to x through `(y0, z_min)`.
    Bend(ChapterBend),
    /// Maya-style flare.
    Flare(Flare),
    /// Maya-style squash.
    Squash(Squash),
    /// Maya-style sine.
    Sine(Sine),
    /// Maya-style wave.
    Wave(Wave),
}

/// Barr's bend as printed in Fig. 4.18, with the chapter's errata fixed.
///
/// ```text
/// θ = rate·(clamp(z, z_min, z_max) − z_min),  R = y0 − y
/// z < z_min:          y' = y,                                   z' = z
/// z_min ≤ z ≤ z_max:  y' = y0 − R cosθ,                         z' = z_min + R sinθ
/// z > z_max:          y' = y0 − R cosθ + (z − z_max) sinθ,      z' = z_min + R sinθ + (z − z_max) cosθ
/// ```
/// **Errata**: the figure's first branch reads `z < z_max` (must be `z < z_min`) and the
/// middle branch prints `z' = z_min − R sinθ`, which does not reduce to the identity as
/// θ → 0; it must be `+`. The figure's `θ = z − z_min` is a rate of 1 radian per unit, here
/// generalised to `rate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChapterBend {
    /// y of the bend centre.
    pub y0: f64,
    /// Start of the bend region.
    pub z_min: f64,
    /// End of the bend region.
    pub z_max: f64,
    /// Radians per unit of z.
    pub rate: f64,
}

/// Maya-style flare: scale x and y by a profile that goes from `start` at `low` to `end` at
/// `high` plus a bulge `curve · sin(πτ)`, `τ = (clamp(z) − low)/(high − low)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flare {
    /// x and y scale at `low`.
    pub start: [f64; 2],
    /// x and y scale at `high`.
    pub end: [f64; 2],
    /// Bulge amount in the middle.
    pub curve: f64,
    /// Lower bound along z.
    pub low: f64,
    /// Upper bound along z.
    pub high: f64,
}

/// Maya-style squash: stretch by `1 + factor` along z between `low` and `high` (points above
/// move rigidly), expanding the cross-section by `1 − expand·factor·bump(τ)`, where the bump is
/// a half sine peaking at `τ = max_expand_pos`. `factor < 0` squashes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Squash {
    /// Relative length change (−1 < factor).
    pub factor: f64,
    /// Cross-section expansion per unit of squash.
    pub expand: f64,
    /// Where the bulge peaks, in `(0, 1)` of the range.
    pub max_expand_pos: f64,
    /// Lower bound along z (fixed).
    pub low: f64,
    /// Upper bound along z.
    pub high: f64,
}

/// Maya-style sine: `x' = x + A·a(z)·sin(2π z/λ + offset)` with `z` clamped to the bounds and
/// the dropoff `a(z) = 1 − dropoff·|z|/B` for `dropoff ≥ 0`, `1 + dropoff·(1 − |z|/B)` for
/// `dropoff < 0`, `B = max(|low|, |high|)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sine {
    /// Amplitude.
    pub amplitude: f64,
    /// Wavelength (> 0).
    pub wavelength: f64,
    /// Phase offset (radians).
    pub offset: f64,
    /// Dropoff in `[−1, 1]`.
    pub dropoff: f64,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// Maya-style wave: radial ripple `z' = z + A·a(r)·sin(2π r/λ + offset)` with
/// `r = clamp(√(x² + y²), min_radius, max_radius)` and the dropoff of [`Sine`] over
/// `B = max_radius`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wave {
    /// Amplitude.
    pub amplitude: f64,
    /// Wavelength (> 0).
    pub wavelength: f64,
    /// Phase offset (radians).
    pub offset: f64,
    /// Dropoff in `[−1, 1]`.
    pub dropoff: f64,
    /// Inner radius.
    pub min_radius: f64,
    /// Outer radius.
    pub max_radius: f64,
}

#[inline]
fn dropoff(d: f64, x: f64, bound: f64) -> f64 {
    let r = if bound > 0.0 { (x.abs() / bound).min(1.0) } else { 0.0 };
    if d >= 0.0 { 1.0 - d * r } else { 1.0 + d * (1.0 - r) }
}

impl GlobalDeform {
    fn check(&self) -> Result<(), BarrError> {
        let fin = |v: &[f64], field: &'static str| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(BarrError::NonFinite { field })
            }
        };
        match self {
            GlobalDeform::Taper(p) | GlobalDeform::Twist(p) => p.check(),
            GlobalDeform::Bend(b) => {
                fin(&[b.y0, b.z_min, b.z_max, b.rate], "bend")?;
                if b.z_min > b.z_max {
                    Err(BarrError::BadRange { field: "bend z_min/z_max" })
                } else {
                    Ok(())
                }
            }
            GlobalDeform::Flare(f) => {
                fin(
                    &[f.start[0], f.start[1], f.end[0], f.end[1], f.curve, f.low, f.high],
                    "flare",
                )?;
                if f.low >= f.high {
                    Err(BarrError::BadRange { field: "flare bounds" })
                } else {
                    Ok(())
                }
            }
            GlobalDeform::Squash(s) => {
                fin(&[s.factor, s.expand, s.max_expand_pos, s.low, s.high], "squash")?;
                if s.low >= s.high || !(0.0..=1.0).contains(&s.max_expand_pos) {
                    Err(BarrError::BadRange { field: "squash bounds" })
                } else {
                    Ok(())
                }
            }
            GlobalDeform::Sine(s) => {
                fin(&[s.amplitude, s.wavelength, s.offset, s.dropoff, s.low, s.high], "sine")?;
                if s.low > s.high || s.wavelength <= 0.0 {
                    Err(BarrError::BadRange { field: "sine bounds/wavelength" })
                } else {
                    Ok(())
                }
            }
            GlobalDeform::Wave(w) => {
                fin(
                    &[w.amplitude, w.wavelength, w.offset, w.dropoff, w.min_radius, w.max_radius],
                    "wave",
                )?;
                if w.min_radius > w.max_radius || w.wavelength <= 0.0 {
                    Err(BarrError::BadRange { field: "wave radii/wavelength" })
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Deforms one point given in local (handle) coordinates.
    #[inline]
    pub fn eval_local(&self, p: DVec3) -> DVec3 {
        let DVec3 { x, y, z } = p;
        match self {
            GlobalDeform::Taper(r) => {
                let s = r.eval(z);
                DVec3::new(s * x, s * y, z)
            }
            GlobalDeform::Twist(th) => {
                let (s, c) = crate::fastmath::sin_cos(th.eval(z));
                DVec3::new(x * c - y * s, x * s + y * c, z)
            }
            GlobalDeform::Bend(b) => {
                if z < b.z_min {
                    return p;
                }
                let zc = z.min(b.z_max);
                let (s, c) = crate::fastmath::sin_cos(b.rate * (zc - b.z_min));
                let r = b.y0 - y;
                let e = z - zc;
                DVec3::new(x, b.y0 - r * c + e * s, b.z_min + r * s + e * c)
            }
            GlobalDeform::Flare(f) => {
                let t = ((z - f.low) / (f.high - f.low)).clamp(0.0, 1.0);
                let bulge = f.curve * (std::f64::consts::PI * t).sin();
                let sx = f.start[0] + (f.end[0] - f.start[0]) * t + bulge;
                let sy = f.start[1] + (f.end[1] - f.start[1]) * t + bulge;
                DVec3::new(x * sx, y * sy, z)
            }
            GlobalDeform::Squash(q) => {
                if z <= q.low {
                    return p;
                }
                let zc = z.min(q.high);
                let t = (zc - q.low) / (q.high - q.low);
                let m = q.max_expand_pos.clamp(1e-6, 1.0 - 1e-6);
                let tau = if t <= m { 0.5 * t / m } else { 0.5 + 0.5 * (t - m) / (1.0 - m) };
                let s = 1.0 - q.expand * q.factor * (std::f64::consts::PI * tau).sin();
                let zn = q.low + (zc - q.low) * (1.0 + q.factor) + (z - zc);
                DVec3::new(x * s, y * s, zn)
            }
            GlobalDeform::Sine(s) => {
                let zc = z.clamp(s.low, s.high);
                let b = s.low.abs().max(s.high.abs());
                let a = s.amplitude * dropoff(s.dropoff, zc, b);
                DVec3::new(
                    x + a * (std::f64::consts::TAU * zc / s.wavelength + s.offset).sin(),
                    y,
                    z,
                )
            }
            GlobalDeform::Wave(w) => {
                let r = (x * x + y * y).sqrt().clamp(w.min_radius, w.max_radius);
                let a = w.amplitude * dropoff(w.dropoff, r, w.max_radius);
                DVec3::new(
                    x,
                    y,
                    z + a * (std::f64::consts::TAU * r / w.wavelength + w.offset).sin(),
                )
            }
        }
    }
}

/// A [`GlobalDeform`] placed in the world by a handle frame (local → world).
#[derive(Clone, Debug)]
pub struct Global {
    /// The deformation.
    pub deform: GlobalDeform,
    /// Handle frame, local → world (the deform axis is the local z).
    pub frame: DAffine3,
}

impl Global {
    /// A deformer in the world frame.
    pub fn new(deform: GlobalDeform) -> Self {
        Global { deform, frame: DAffine3::IDENTITY }
    }
    /// With a handle frame.
    pub fn with_frame(mut self, frame: DAffine3) -> Self {
        self.frame = frame;
        self
    }

    /// Deforms in place.
    pub fn apply(&self, positions: &mut [DVec3]) -> Result<(), BarrError> {
        self.deform.check()?;
        if !self.frame.is_finite() || self.frame.matrix3.determinant() == 0.0 {
            return Err(BarrError::NonFinite { field: "frame" });
        }
        let inv = self.frame.inverse();
        let identity = self.frame == DAffine3::IDENTITY;
        positions.par_chunks_mut(4096).for_each(|c| {
            for p in c {
                *p = if identity {
                    self.deform.eval_local(*p)
                } else {
                    self.frame.transform_point3(self.deform.eval_local(inv.transform_point3(*p)))
                };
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
            .map(|i| {
                let a = i as f64;
                DVec3::new((a * 0.37).sin(), (a * 0.71).cos() * 0.8, (a / 299.0) * 4.0 - 2.0)
            })
            .collect()
    }

    #[test]
    fn zero_amounts_are_identity() {
        let cases = [
            GlobalDeform::Taper(Profile::Constant(1.0)),
            GlobalDeform::Twist(Profile::Linear { a: 0.0, b: 0.0 }),
            GlobalDeform::Flare(Flare {
                start: [1.0; 2],
                end: [1.0; 2],
                curve: 0.0,
                low: -1.0,
                high: 1.0,
            }),
            GlobalDeform::Squash(Squash {
                factor: 0.0,
                expand: 1.0,
                max_expand_pos: 0.5,
                low: -1.0,
                high: 1.0,
            }),
            GlobalDeform::Sine(Sine {
                amplitude: 0.0,
                wavelength: 1.0,
                offset: 0.3,
                dropoff: 0.5,
                low: -1.0,
                high: 1.0,
            }),
            GlobalDeform::Wave(Wave {
                amplitude: 0.0,
                wavelength: 1.0,
                offset: 0.0,
                dropoff: 0.0,
                min_radius: 0.0,
                max_radius: 1.0,
            }),
        ];
        for d in cases {
            let mut p = pts();
            Global::new(d.clone())
                .with_frame(DAffine3::from_rotation_x(0.3))
                .apply(&mut p)
                .unwrap();
            for (a, b) in p.iter().zip(pts()) {
                assert_close!(a.to_array(), b.to_array(), 1e-14, "{d:?}");
            }
        }
    }

    #[test]
    fn chapter_bend_tends_to_identity_when_radius_grows() {
        // The bend keeps the line y = y0 − 1/rate at its length; with y0 = 1/rate and
        // rate → 0 it tends to the identity.
        let rate = 1e-7;
        let b = GlobalDeform::Bend(ChapterBend { y0: 1.0 / rate, z_min: -2.0, z_max: 2.0, rate });
        for p in pts() {
            assert_close!(b.eval_local(p).to_array(), p.to_array(), 1e-5);
        }
    }

    #[test]
    fn chapter_bend_is_continuous_and_preserves_spine_length() {
        let b = GlobalDeform::Bend(ChapterBend { y0: 1.0, z_min: 0.0, z_max: 1.0, rate: 1.5 });
        // Points on the spine y = 0 move on the circle of radius 1 about (y0, z_min).
        for i in 0..=10 {
            let z = i as f64 / 10.0;
            let q = b.eval_local(DVec3::new(0.0, 0.0, z));
            assert_close!((q - DVec3::new(0.0, 1.0, 0.0)).length(), 1.0, 1e-14);
        }
        for z in [0.0, 1.0] {
            let (l, r) = (
                b.eval_local(DVec3::new(0.2, 0.3, z - 1e-9)),
                b.eval_local(DVec3::new(0.2, 0.3, z + 1e-9)),
            );
            assert_close!(l.to_array(), r.to_array(), 1e-8);
        }
        // Above the region the geometry continues along the tangent: unit speed.
        let (a, c) =
            (b.eval_local(DVec3::new(0.0, 0.0, 2.0)), b.eval_local(DVec3::new(0.0, 0.0, 3.0)));
        assert_close!((a - c).length(), 1.0, 1e-14);
    }

    #[test]
    fn taper_with_table_profile() {
        let d = GlobalDeform::Taper(Profile::Table(vec![(-1.0, 1.0), (1.0, 3.0)]));
        assert_close!(d.eval_local(DVec3::new(1.0, 2.0, 0.0)).to_array(), [2.0, 4.0, 0.0], 1e-15);
        assert_close!(d.eval_local(DVec3::new(1.0, 0.0, 5.0)).to_array(), [3.0, 0.0, 5.0], 1e-15);
        let bad = Global::new(GlobalDeform::Taper(Profile::Table(vec![(1.0, 1.0), (0.0, 2.0)])));
        assert_eq!(bad.apply(&mut pts()).unwrap_err(), BarrError::ProfileNotSorted { index: 1 });
    }

    #[test]
    fn squash_is_continuous_at_bounds() {
        let d = GlobalDeform::Squash(Squash {
            factor: -0.4,
            expand: 1.0,
            max_expand_pos: 0.3,
            low: -1.0,
            high: 1.0,
        });
        for z in [-1.0, 1.0] {
            let (l, r) = (
                d.eval_local(DVec3::new(0.5, 0.2, z - 1e-9)),
                d.eval_local(DVec3::new(0.5, 0.2, z + 1e-9)),
            );
            assert_close!(l.to_array(), r.to_array(), 1e-8);
        }
        // length of the range shrinks by the factor
        assert_close!(d.eval_local(DVec3::new(0.0, 0.0, 1.0)).z, -1.0 + 2.0 * 0.6, 1e-14);
    }
}
