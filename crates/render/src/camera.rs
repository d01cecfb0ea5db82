//! The perspective camera.

use crate::RenderError;
use geom::{Aabb, DVec2, DVec3};

/// A pinhole perspective camera.
///
/// Conventions (the project's): right-handed, Y up, the camera looks down its own −Z axis.
///
/// ```text
/// f = normalize(target − position)        forward
/// r = normalize(f × up)                   right
/// u = r × f                               true up
/// view space:   x = r·(p − e),  y = u·(p − e),  z = −f·(p − e)      (e = position)
/// depth         d = −z = f·(p − e)          (visible when near ≤ d ≤ far)
/// t = tan(fov_y / 2),  a = width / height
/// NDC:          xₙ = x / (d·t·a),  yₙ = y / (d·t)
/// pixels:       sx = (xₙ + 1)/2 · width,  sy = (1 − yₙ)/2 · height   (y down)
/// ```
///
/// Pixel `(i, j)` has its centre at `(i + ½, j + ½)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (world space).
    pub position: DVec3,
    /// The point looked at.
    pub target: DVec3,
    /// Up hint; need not be orthogonal to the view direction, must not be parallel to it.
    pub up: DVec3,
    /// Vertical field of view in radians, in `(0, π)`.
    pub fov_y: f64,
    /// Near clipping distance (> 0).
    pub near: f64,
    /// Far clipping distance (> near).
    pub far: f64,
}

impl Camera {
    /// A camera at `position` looking at `target`, Y up, 40° vertical field of view,
    /// near 0.01, far 1000.
    pub fn look_at(position: DVec3, target: DVec3) -> Camera {
        Camera {
            position,
            target,
            up: DVec3::Y,
            fov_y: 40f64.to_radians(),
            near: 0.01,
            far: 1000.0,
        }
    }

    /// The same camera with another vertical field of view (radians).
    pub fn with_fov_y(self, fov_y: f64) -> Camera {
        Camera { fov_y, ..self }
    }

    /// The same camera with other clipping distances.
    pub fn with_clip(self, near: f64, far: f64) -> Camera {
        Camera { near, far, ..self }
    }

    /// Checks every field (finite, fov in `(0, π)`, `0 < near < far`, a usable up vector).
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |reason: &'static str| Err(RenderError::BadCamera { reason });
        if !(self.position.is_finite() && self.target.is_finite() && self.up.is_finite()) {
            return bad("position, target and up must be finite");
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f64::consts::PI) {
            return bad("fov_y must be in (0, π) radians");
        }
        if !(self.near > 0.0 && self.far > self.near && self.far.is_finite()) {
            return bad("clipping distances must satisfy 0 < near < far < ∞");
        }
        let f = self.target - self.position;
        if f.length_squared() == 0.0 {
            return bad("position and target coincide");
        }
        if f.normalize().cross(self.up).length_squared() < 1e-20 {
            return bad("up is zero or parallel to the view direction");
        }
        Ok(())
    }

    /// The orthonormal view basis `(right, up, forward)`.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let f = (self.target - self.position).normalize();
        let r = f.cross(self.up).normalize();
        let u = r.cross(f);
        (r, u, f)
    }

    /// View-space coordinates of a world point (camera at the origin looking down −Z).
    pub fn to_view(&self, p: DVec3) -> DVec3 {
        let (r, u, f) = self.basis();
        let q = p - self.position;
        DVec3::new(r.dot(q), u.dot(q), -f.dot(q))
    }

    /// Projects a world point to pixel coordinates of a `width × height` image, with its depth
    /// `d`; `None` when it is not in front of the near plane.
    pub fn project(&self, p: DVec3, width: u32, height: u32) -> Option<(DVec2, f64)> {
        let v = self.to_view(p);
        let d = -v.z;
        if d.is_nan() || d < self.near {
            return None;
        }
        let proj = Projection::new(self, width, height);
        Some((proj.screen(v), d))
    }

    /// A turntable camera: frame `i` of `n` orbits `bounds`'s centre once around the world Y
    /// axis, starting on +Z and turning counter-clockwise seen from above, raised by
    /// `elevation` radians, at the distance where the bounding sphere fills the vertical field
    /// of view `fov_y` with a 10 % margin.
    pub fn turntable(bounds: &Aabb, i: u32, n: u32, fov_y: f64, elevation: f64) -> Camera {
        let centre = (bounds.min + bounds.max) * 0.5;
        let radius = ((bounds.max - bounds.min).length() * 0.5).max(1e-9);
        let dist = 1.1 * radius / (0.5 * fov_y).sin();
        let angle = std::f64::consts::TAU * i as f64 / n.max(1) as f64;
        let dir = DVec3::new(
            angle.sin() * elevation.cos(),
            elevation.sin(),
            angle.cos() * elevation.cos(),
        );
        Camera {
            position: centre + dir * dist,
            target: centre,
            up: DVec3::Y,
            fov_y,
            near: (dist - 2.0 * radius).max(dist * 1e-3),
            far: dist + 2.0 * radius,
        }
    }
}

/// Precomputed view → pixel mapping (see [`Camera`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projection {
    pub(crate) sx: f64,
    pub(crate) sy: f64,
    pub(crate) half_w: f64,
    pub(crate) half_h: f64,
    /// `t·a` and `t`: the side planes are |x| ≤ G·d·ta, |y| ≤ G·d·t.
    pub(crate) ta: f64,
    pub(crate) t: f64,
}

impl Projection {
    pub(crate) fn new(cam: &Camera, width: u32, height: u32) -> Projection {
        let t = (0.5 * cam.fov_y).tan();
        let a = width as f64 / height as f64;
        let half_w = 0.5 * width as f64;
        let half_h = 0.5 * height as f64;
        Projection { sx: half_w / (t * a), sy: half_h / t, half_w, half_h, ta: t * a, t }
    }

    /// Pixel coordinates of a view-space point with depth `d = −z > 0`.
    pub(crate) fn screen(&self, v: DVec3) -> DVec2 {
        let d = -v.z;
        DVec2::new(self.half_w + self.sx * v.x / d, self.half_h - self.sy * v.y / d)
    }
}
