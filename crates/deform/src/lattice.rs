//! The FFD lattice: a parallelepiped frame (Eqs. 4.3–4.7) and its grid of control points.

use std::fmt;

use geom::{DMat3, DVec3};

/// Errors of [`Parallelepiped`] and [`Lattice`] construction.
#[derive(Clone, Debug, PartialEq)]
pub enum LatticeError {
    /// The frame spans no volume: `(T × U) · S` is zero (an axis has zero length or the axes
    /// are coplanar). `size` names the box edge lengths when the frame came from a box.
    ZeroVolume {
        /// `|S|, |T|, |U|`.
        axis_lengths: [f64; 3],
    },
    /// A frame value is NaN or infinite.
    NonFinite {
        /// Which value (`"origin"`, `"S"`, `"T"`, `"U"`, `"size"`, `"rotation_deg"`).
        field: &'static str,
    },
    /// A resolution of zero control points along an axis.
    ZeroResolution {
        /// 0, 1 or 2 for the s, t, u axis.
        axis: usize,
    },
    /// More control points than the lattice supports (`u32` indices).
    TooManyPoints {
        /// The requested resolution.
        resolution: [usize; 3],
    },
    /// `points` has the wrong length for the resolution.
    PointCount {
        /// `nu · nv · nw`.
        expected: usize,
        /// The given number of points.
        got: usize,
    },
    /// A control point is NaN or infinite.
    NonFinitePoint {
        /// The point's `(i, j, k)`.
        index: [usize; 3],
    },
}

impl fmt::Display for LatticeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LatticeError::ZeroVolume { axis_lengths: a } => write!(
                f,
                "lattice box has zero volume (axis lengths {}, {}, {}): every size must be non-zero and the axes independent",
                a[0], a[1], a[2]
            ),
            LatticeError::NonFinite { field } => write!(f, "lattice {field} is not finite"),
            LatticeError::ZeroResolution { axis } => write!(
                f,
                "lattice resolution[{axis}] is 0: every axis needs at least one control point"
            ),
            LatticeError::TooManyPoints { resolution: r } => {
                write!(f, "lattice resolution {}×{}×{} has too many points", r[0], r[1], r[2])
            }
            LatticeError::PointCount { expected, got } => {
                write!(f, "lattice has {got} control points, the resolution needs {expected}")
            }
            LatticeError::NonFinitePoint { index: [i, j, k] } => {
                write!(f, "lattice control point [{i}, {j}, {k}] is not finite")
            }
        }
    }
}

impl std::error::Error for LatticeError {}

/// A parallelepiped with corner `P₀` and (not necessarily orthogonal) edge vectors `S, T, U`.
///
/// Local coordinates (Eqs. 4.3–4.5, Sederberg & Parry 1986):
/// ```text
/// s = (T × U)·(P − P₀) / ((T × U)·S)
/// t = (U × S)·(P − P₀) / ((U × S)·T)
/// u = (S × T)·(P − P₀) / ((S × T)·U)
/// ```
/// and back (Eq. 4.6): `P = P₀ + sS + tT + uU`. Points inside have `(s, t, u) ∈ [0, 1]³`.
///
/// ```
/// use deform::Parallelepiped;
/// use geom::DVec3;
/// let box_ = Parallelepiped::new(DVec3::ZERO, DVec3::X * 2.0, DVec3::new(1.0, 1.0, 0.0), DVec3::Z).unwrap();
/// let p = DVec3::new(1.5, 0.5, 0.25);
/// let stu = box_.to_local(p);
/// assert!((stu - DVec3::new(0.5, 0.5, 0.25)).length() < 1e-15);
/// assert!((box_.to_world(stu) - p).length() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parallelepiped {
    origin: DVec3,
    axes: DMat3,
    /// Rows: the dual vectors `(T×U)/((T×U)·S)`, … ; `inv · (P − P₀) = (s, t, u)`.
    inv: DMat3,
    /// For [`from_box`](Parallelepiped::from_box): the rotation `R` and the edge lengths, so
    /// that [`membership_local`](Parallelepiped::membership_local) can use latspec.py's
    /// arithmetic.
    boxed: Option<(DMat3, DVec3)>,
}

impl Parallelepiped {
    /// A parallelepiped from its corner and edge vectors.
    pub fn new(origin: DVec3, s: DVec3, t: DVec3, u: DVec3) -> Result<Self, LatticeError> {
        for (v, field) in [(origin, "origin"), (s, "S"), (t, "T"), (u, "U")] {
            if !v.is_finite() {
                return Err(LatticeError::NonFinite { field });
            }
        }
        let lengths = [s.length(), t.length(), u.length()];
        let det = t.cross(u).dot(s);
        let scale = lengths[0] * lengths[1] * lengths[2];
        if det.is_nan() || det.abs() <= 1e-12 * scale || scale == 0.0 {
            return Err(LatticeError::ZeroVolume { axis_lengths: lengths });
        }
        // Eqs. 4.3–4.5.
        let ns = t.cross(u) / t.cross(u).dot(s);
        let nt = u.cross(s) / u.cross(s).dot(t);
        let nu = s.cross(t) / s.cross(t).dot(u);
        Ok(Parallelepiped {
            origin,
            axes: DMat3::from_cols(s, t, u),
            inv: DMat3::from_cols(ns, nt, nu).transpose(),
            boxed: None,
        })
    }

    /// An oriented box: corner `origin`, edge lengths `size` along the columns of
    /// `R = Rx(ax)·Ry(ay)·Rz(az)` (`PyGeM`'s and latspec.py's convention; angles in radians).
    pub fn from_box(origin: DVec3, size: DVec3, rotation: DVec3) -> Result<Self, LatticeError> {
        if !size.is_finite() {
            return Err(LatticeError::NonFinite { field: "size" });
        }
        if !rotation.is_finite() {
            return Err(LatticeError::NonFinite { field: "rotation_deg" });
        }
        let r = rotation_xyz(rotation);
        let mut p =
            Parallelepiped::new(origin, r.x_axis * size.x, r.y_axis * size.y, r.z_axis * size.z)?;
        p.boxed = Some((r, size));
        Ok(p)
    }

    /// Whether the frame was made by [`from_box`](Parallelepiped::from_box) (an oriented box).
    pub fn is_box(&self) -> bool {
        self.boxed.is_some()
    }

    /// `(s, t, u)` as the anchors compute them, for the `[0, 1]³` membership test of
    /// [`OutsidePolicy::Untouched`](crate::OutsidePolicy::Untouched): for a box,
    /// `((p − origin) @ R) / size` with numpy's `matmul` arithmetic (each column an FMA chain
    /// `fma(d_z, R_2a, fma(d_y, R_1a, d_x R_0a))`, as `OpenBLAS`'s `dgemm` kernels sum), which
    /// is `ref_formulas.bernstein_ffd`'s (`PyGeM`-exact) `to_local01` bit for bit; for a
    /// general parallelepiped, [`to_local`](Parallelepiped::to_local).
    pub fn membership_local(&self, p: DVec3) -> DVec3 {
        match self.boxed {
            Some((r, size)) => {
                let d = p - self.origin;
                let col = |c: DVec3| d.z.mul_add(c.z, d.y.mul_add(c.y, d.x * c.x));
                DVec3::new(col(r.x_axis), col(r.y_axis), col(r.z_axis)) / size
            }
            None => self.to_local(p),
        }
    }

    /// The axis-aligned box `[min, max]`.
    pub fn axis_aligned(min: DVec3, max: DVec3) -> Result<Self, LatticeError> {
        Parallelepiped::from_box(min, max - min, DVec3::ZERO)
    }

    /// The corner `P₀`.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The inverse of [`axes`](Parallelepiped::axes) (`to_local` is `inv · (p − origin)`).
    pub(crate) fn inverse_axes(&self) -> DMat3 {
        self.inv
    }

    /// The edge vectors as columns `[S T U]`.
    pub fn axes(&self) -> DMat3 {
        self.axes
    }

    /// `(s, t, u)` of a world point (Eqs. 4.3–4.5).
    #[inline(always)]
    pub fn to_local(&self, p: DVec3) -> DVec3 {
        self.inv * (p - self.origin)
    }

    /// World point of local coordinates (Eq. 4.6).
    #[inline(always)]
    pub fn to_world(&self, stu: DVec3) -> DVec3 {
        self.origin + self.axes * stu
    }

    /// The frame's volume `(T × U)·S`.
    pub fn volume(&self) -> f64 {
        self.axes.determinant()
    }

    /// The longest edge length (the "box size" of tolerances).
    pub fn max_extent(&self) -> f64 {
        self.axes.x_axis.length().max(self.axes.y_axis.length()).max(self.axes.z_axis.length())
    }

    /// This frame moved by an affine map (`map` applied to the corner, its linear part to the
    /// edges).
    pub fn transformed(&self, map: &geom::DAffine3) -> Result<Self, LatticeError> {
        let m = map.matrix3;
        Parallelepiped::new(
            map.transform_point3(self.origin),
            m * self.axes.x_axis,
            m * self.axes.y_axis,
            m * self.axes.z_axis,
        )
    }
}

/// `Rx(ax)·Ry(ay)·Rz(az)` (radians), the box rotation of `PyGeM` and latspec.py, with the
/// bits of latspec.py's `rot_xyz_deg`: `(Rx @ Ry) @ Rz` with numpy's `matmul` arithmetic (each
/// entry an FMA chain over the inner index), so that the membership test of a box agrees with
/// the anchors' even for points on its faces.
pub fn rotation_xyz(angles: DVec3) -> DMat3 {
    fn matmul(a: DMat3, b: DMat3) -> DMat3 {
        let e = |r: usize, c: usize| {
            let (a, b) = (a.row(r), b.col(c));
            a.z.mul_add(b.z, a.y.mul_add(b.y, a.x * b.x))
        };
        DMat3::from_cols(
            DVec3::new(e(0, 0), e(1, 0), e(2, 0)),
            DVec3::new(e(0, 1), e(1, 1), e(2, 1)),
            DVec3::new(e(0, 2), e(1, 2), e(2, 2)),
        )
    }
    let (sx, cx) = (angles.x.sin(), angles.x.cos());
    let (sy, cy) = (angles.y.sin(), angles.y.cos());
    let (sz, cz) = (angles.z.sin(), angles.z.cos());
    let rx = DMat3::from_cols(DVec3::X, DVec3::new(0.0, cx, sx), DVec3::new(0.0, -sx, cx));
    let ry = DMat3::from_cols(DVec3::new(cy, 0.0, -sy), DVec3::Y, DVec3::new(sy, 0.0, cy));
    let rz = DMat3::from_cols(DVec3::new(cz, sz, 0.0), DVec3::new(-sz, cz, 0.0), DVec3::Z);
    matmul(matmul(rx, ry), rz)
}

/// An FFD control lattice: a [`Parallelepiped`] frame and `nu × nv × nw` control points.
///
/// Rest layout (Eq. 4.7): `P_ijk = P₀ + (i/l)S + (j/m)T + (k/n)U` with `l = nu − 1` etc.; an
/// axis with a single point puts it in the middle of the box (as Blender and latspec.py do).
/// Points are stored with `i` fastest: index `i + nu·(j + nv·k)` (Blender's order).
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    frame: Parallelepiped,
    res: [usize; 3],
    /// Control point positions (world), `i` fastest.
    points: Vec<DVec3>,
}

impl Lattice {
    /// The undeformed lattice of a frame.
    pub fn new(frame: Parallelepiped, resolution: [usize; 3]) -> Result<Self, LatticeError> {
        check_resolution(resolution)?;
        let [nu, nv, nw] = resolution;
        let mut points = Vec::with_capacity(nu * nv * nw);
        for k in 0..nw {
            for j in 0..nv {
                for i in 0..nu {
                    points.push(frame.to_world(rest_coords(resolution, [i, j, k])));
                }
            }
        }
        Ok(Lattice { frame, res: resolution, points })
    }

    /// A lattice with given control points (`i` fastest), e.g. a posed copy of a rest lattice.
    pub fn with_points(
        frame: Parallelepiped,
        resolution: [usize; 3],
        points: Vec<DVec3>,
    ) -> Result<Self, LatticeError> {
        check_resolution(resolution)?;
        let expected = resolution[0] * resolution[1] * resolution[2];
        if points.len() != expected {
            return Err(LatticeError::PointCount { expected, got: points.len() });
        }
        let l = Lattice { frame, res: resolution, points };
        if let Some(i) = l.points.iter().position(|p| !p.is_finite()) {
            return Err(LatticeError::NonFinitePoint { index: l.ijk(i) });
        }
        Ok(l)
    }

    /// The rest frame.
    pub fn frame(&self) -> &Parallelepiped {
        &self.frame
    }

    /// Control points per axis.
    pub fn resolution(&self) -> [usize; 3] {
        self.res
    }

    /// Number of control points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false (a lattice has at least one point).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Flat index of `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.res[0] * (j + self.res[1] * k)
    }

    /// `(i, j, k)` of a flat index.
    pub fn ijk(&self, index: usize) -> [usize; 3] {
        let [nu, nv, _] = self.res;
        [index % nu, (index / nu) % nv, index / (nu * nv)]
    }

    /// The control points (`i` fastest).
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// Mutable control points (`i` fastest).
    pub fn points_mut(&mut self) -> &mut [DVec3] {
        &mut self.points
    }

    /// Control point `(i, j, k)`.
    pub fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.points[self.index(i, j, k)]
    }

    /// Sets control point `(i, j, k)`.
    pub fn set_point(&mut self, i: usize, j: usize, k: usize, p: DVec3) {
        let idx = self.index(i, j, k);
        self.points[idx] = p;
    }

    /// The rest position of control point `(i, j, k)` (Eq. 4.7).
    pub fn rest_point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.frame.to_world(rest_coords(self.res, [i, j, k]))
    }

    /// The rest positions of every control point (`i` fastest).
    pub fn rest_points(&self) -> Vec<DVec3> {
        (0..self.len())
            .map(|n| {
                let [i, j, k] = self.ijk(n);
                self.rest_point(i, j, k)
            })
            .collect()
    }

    /// Displacements `P − P_rest` of every control point.
    pub fn displacements(&self) -> Vec<DVec3> {
        self.points.iter().zip(self.rest_points()).map(|(p, r)| *p - r).collect()
    }

    /// Whether every control point is at rest (within `tol`).
    pub fn is_rest(&self, tol: f64) -> bool {
        self.displacements().iter().all(|d| d.abs().max_element() <= tol)
    }

    /// Blender's `use_outside` (`outside_lattice()` in `lattice.cc`): every interior point (on no
    /// face) becomes the mean of the three linear interpolations between the matching points on
    /// opposite faces,
    /// ```text
    /// P_uvw = [(1−fu)P_0vw + fu P_Nvw + (1−fv)P_u0w + fv P_uNw + (1−fw)P_uv0 + fw P_uvN] / 3
    /// ```
    /// with `fu = u/(nu−1)`. Interior displacements are overridden, as in Blender's UI.
    pub fn with_outside_shell(&self) -> Lattice {
        let [nu, nv, nw] = self.res;
        let mut out = self.clone();
        if nu < 3 || nv < 3 || nw < 3 {
            return out;
        }
        for w in 1..nw - 1 {
            for v in 1..nv - 1 {
                for u in 1..nu - 1 {
                    let (fu, fv, fw) = (
                        u as f64 / (nu - 1) as f64,
                        v as f64 / (nv - 1) as f64,
                        w as f64 / (nw - 1) as f64,
                    );
                    let p = ((1.0 - fu) * self.point(0, v, w)
                        + fu * self.point(nu - 1, v, w)
                        + (1.0 - fv) * self.point(u, 0, w)
                        + fv * self.point(u, nv - 1, w)
                        + (1.0 - fw) * self.point(u, v, 0)
                        + fw * self.point(u, v, nw - 1))
                        / 3.0;
                    out.set_point(u, v, w, p);
                }
            }
        }
        out
    }

    /// Whether `other` has the same frame and resolution (so it can pose this lattice).
    pub fn same_shape(&self, other: &Lattice) -> bool {
        self.res == other.res
    }

    /// A copy with every control point moved by `f`.
    pub fn map_points(&self, mut f: impl FnMut(DVec3) -> DVec3) -> Lattice {
        Lattice {
            frame: self.frame,
            res: self.res,
            points: self.points.iter().map(|p| f(*p)).collect(),
        }
    }
}

/// Normalised rest coordinates `(i/l, j/m, k/n)` of a control point (`0.5` on a 1-point axis).
pub(crate) fn rest_coords(res: [usize; 3], ijk: [usize; 3]) -> DVec3 {
    let c = |a: usize| if res[a] > 1 { ijk[a] as f64 / (res[a] - 1) as f64 } else { 0.5 };
    DVec3::new(c(0), c(1), c(2))
}

fn check_resolution(res: [usize; 3]) -> Result<(), LatticeError> {
    if let Some(axis) = res.iter().position(|&n| n == 0) {
        return Err(LatticeError::ZeroResolution { axis });
    }
    let total = res.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
    match total {
        Some(t) if t <= u32::MAX as usize => Ok(()),
        _ => Err(LatticeError::TooManyPoints { resolution: res }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    #[test]
    fn parallelepiped_local_coordinates_of_sheared_frame() {
        let s = DVec3::new(2.0, 0.0, 0.0);
        let t = DVec3::new(1.0, 1.5, 0.0);
        let u = DVec3::new(0.3, -0.4, 0.7);
        let f = Parallelepiped::new(DVec3::new(1.0, 2.0, 3.0), s, t, u).unwrap();
        let stu = DVec3::new(0.2, 0.7, 0.4);
        let p = f.to_world(stu);
        assert_close!(f.to_local(p).to_array(), stu.to_array(), 1e-14);
        // Eq. 4.3 directly.
        let sd = t.cross(u).dot(p - f.origin()) / t.cross(u).dot(s);
        assert_close!(sd, 0.2, 1e-14);
        assert_close!(f.volume(), t.cross(u).dot(s), 1e-14);
    }

    #[test]
    fn parallelepiped_rejects_degenerate_boxes() {
        assert!(matches!(
            Parallelepiped::from_box(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0), DVec3::ZERO),
            Err(LatticeError::ZeroVolume { .. })
        ));
        assert!(matches!(
            Parallelepiped::new(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)),
            Err(LatticeError::ZeroVolume { .. })
        ));
        assert!(matches!(
            Parallelepiped::from_box(DVec3::NAN, DVec3::ONE, DVec3::ZERO),
            Err(LatticeError::NonFinite { field: "origin" })
        ));
        let e = Parallelepiped::from_box(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO).unwrap_err();
        assert!(e.to_string().contains("zero volume"), "{e}");
    }

    #[test]
    fn lattice_rest_layout_and_indexing() {
        let f =
            Parallelepiped::from_box(DVec3::ZERO, DVec3::new(2.0, 4.0, 1.0), DVec3::ZERO).unwrap();
        let l = Lattice::new(f, [3, 1, 2]).unwrap();
        assert_eq!(l.len(), 6);
        assert_eq!(l.point(2, 0, 1), DVec3::new(2.0, 2.0, 1.0));
        assert_eq!(l.ijk(l.index(1, 0, 1)), [1, 0, 1]);
        assert!(l.is_rest(0.0));
        assert_eq!(
            Lattice::new(f, [3, 0, 2]).unwrap_err(),
            LatticeError::ZeroResolution { axis: 1 }
        );
        assert!(Lattice::with_points(f, [2, 2, 2], vec![DVec3::ZERO; 7]).is_err());
    }

    #[test]
    fn outside_shell_of_rest_lattice_is_rest() {
        let f =
            Parallelepiped::from_box(DVec3::ZERO, DVec3::ONE, DVec3::new(0.1, 0.2, 0.3)).unwrap();
        let l = Lattice::new(f, [4, 5, 3]).unwrap();
        let o = l.with_outside_shell();
        let d: Vec<f64> = o.displacements().iter().map(|d| d.length()).collect();
        assert_close!(d, vec![0.0; d.len()], 1e-14);
    }
}
