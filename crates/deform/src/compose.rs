//! Composite and animated FFDs (§4.3.2): sequential stacks, region/weight restriction,
//! hierarchical FFDs (Fig. 4.25), object-independent deformation tools moved relative to the
//! object or the object moved through them (Coquillart; Figs. 4.26–4.28), and keyed lattices.

use std::fmt;

use geom::{DAffine3, DVec3};

use crate::barr::{BarrError, Global};
use crate::basis::Basis;
use crate::curvilinear::{CurvilinearError, CurvilinearLattice};
use crate::ffd::{FfdBinding, FfdError, FfdOptions};
use crate::lattice::Lattice;
use crate::simple_deform::{SimpleDeform, SimpleDeformError};

/// Errors of composed deformers.
#[derive(Clone, Debug, PartialEq)]
pub enum ComposeError {
    /// An FFD stage failed.
    Ffd(FfdError),
    /// A `SimpleDeform` stage failed.
    SimpleDeform(SimpleDeformError),
    /// A global deformer failed.
    Global(BarrError),
    /// A curvilinear lattice failed.
    Curvilinear(CurvilinearError),
    /// Per-vertex weights of the wrong length.
    Weights {
        /// Vertices.
        expected: usize,
        /// Weights.
        got: usize,
    },
    /// Keyed lattices: no keys, decreasing key frames or keys of different resolutions.
    Keys {
        /// The offending key.
        index: usize,
    },
    /// A placement matrix is singular or not finite.
    Placement,
}

impl fmt::Display for ComposeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ComposeError::Ffd(e) => e.fmt(f),
            ComposeError::SimpleDeform(e) => e.fmt(f),
            ComposeError::Global(e) => e.fmt(f),
            ComposeError::Curvilinear(e) => e.fmt(f),
            ComposeError::Weights { expected, got } => {
                write!(f, "weights: need {expected}, got {got}")
            }
            ComposeError::Keys { index } => write!(
                f,
                "lattice key {index}: keys need increasing frames and one resolution (and at least one key)"
            ),
            ComposeError::Placement => write!(f, "placement matrix is singular or not finite"),
        }
    }
}

impl std::error::Error for ComposeError {}

impl From<FfdError> for ComposeError {
    fn from(e: FfdError) -> Self {
        ComposeError::Ffd(e)
    }
}

/// Anything that deforms positions in place.
pub trait Deformer: Send + Sync {
    /// Deforms `positions` (their order is kept).
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError>;
}

impl Deformer for SimpleDeform {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        self.apply(positions).map_err(ComposeError::SimpleDeform)
    }
}

impl Deformer for Global {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        self.apply(positions).map_err(ComposeError::Global)
    }
}

/// A curvilinear lattice with its bases.
#[derive(Clone, Debug)]
pub struct CurvilinearFfd {
    /// The lattice (its control points are the posed ones).
    pub lattice: CurvilinearLattice,
    /// Basis of the r, θ and z/φ axes.
    pub basis: [Basis; 3],
}

impl Deformer for CurvilinearFfd {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        self.lattice.deform(self.basis, positions).map_err(ComposeError::Curvilinear)
    }
}

/// A rest and a posed lattice: an FFD that binds whatever positions it is given.
#[derive(Clone, Debug)]
pub struct Ffd {
    /// The rest lattice.
    pub rest: Lattice,
    /// The posed lattice (same resolution).
    pub posed: Lattice,
    /// Bases, outside policy, strength.
    pub options: FfdOptions,
}

impl Deformer for Ffd {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        let b = FfdBinding::with_options(positions, &self.rest, self.options)?;
        b.apply(&self.posed, positions)?;
        Ok(())
    }
}

/// Sequential composition (Fig. 4.24): each deformer works on the previous one's output.
#[derive(Default)]
pub struct Stack {
    /// The deformers, applied first to last.
    pub stages: Vec<Box<dyn Deformer>>,
}

impl fmt::Debug for Stack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Stack({} stages)", self.stages.len())
    }
}

impl Stack {
    /// An empty stack (the identity).
    pub fn new() -> Self {
        Stack::default()
    }
    /// Appends a stage.
    pub fn then(mut self, d: impl Deformer + 'static) -> Self {
        self.stages.push(Box::new(d));
        self
    }
}

impl Deformer for Stack {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        for s in &self.stages {
            s.deform(positions)?;
        }
        Ok(())
    }
}

/// A deformer restricted by per-vertex weights: `p' = p + w·(D(p) − p)` (a vertex group, or a
/// region from [`region_weights`]).
pub struct Masked<D> {
    /// The deformer.
    pub inner: D,
    /// One weight per vertex (usually in `[0, 1]`).
    pub weights: Vec<f64>,
}

impl<D: Deformer> Deformer for Masked<D> {
    fn deform(&self, positions: &mut [DVec3]) -> Result<(), ComposeError> {
        if self.weights.len() != positions.len() {
            return Err(ComposeError::Weights {
                expected: positions.len(),
                got: self.weights.len(),
            });
        }
        let mut d = positions.to_vec();
        self.inner.deform(&mut d)?;
        for ((p, q), w) in positions.iter_mut().zip(d).zip(&self.weights) {
            *p += (q - *p) * *w;
        }
        Ok(())
    }
}

/// Weights of a box region `[min, max]`: 1 inside, falling smoothly (`3x² − 2x³`) to 0 at
/// distance `blend` outside (0 blend: a hard region).
pub fn region_weights(positions: &[DVec3], min: DVec3, max: DVec3, blend: f64) -> Vec<f64> {
    positions
        .iter()
        .map(|p| {
            let d = (p.clamp(min, max) - *p).length();
            if d == 0.0 {
                1.0
            } else if blend <= 0.0 || d >= blend {
                0.0
            } else {
                let x = 1.0 - d / blend;
                x * x * (3.0 - 2.0 * x)
            }
        })
        .collect()
}

/// Hierarchical FFD (Fig. 4.25; the chapter's ref. 18): a coarse parent lattice deforms the object and the
/// control points of its children, so fine edits made in a child persist under coarse edits.
///
/// With `F` the parent FFD and `W_c` the child's weights at the rest vertex:
/// ```text
/// P' = F(P) + Σ_c Σ_ijk W_c,ijk(P) · (F(C_ijk) − F(C⁰_ijk))
/// ```
/// where `C` is the child's edited lattice and `C⁰` its rest: the child's edit is carried into
/// the parent-deformed space. With no child edits this is exactly the parent FFD; with an
/// undeformed parent it is the parent-free sum of the child edits.
#[derive(Clone, Debug)]
pub struct HierarchicalBinding {
    parent: FfdBinding,
    children: Vec<(FfdBinding, FfdBinding)>,
}

impl HierarchicalBinding {
    /// Binds vertices to a parent rest lattice and children `(rest lattice, options)`.
    pub fn new(
        vertices: &[DVec3],
        parent: &Lattice,
        parent_options: FfdOptions,
        children: &[(Lattice, FfdOptions)],
    ) -> Result<Self, ComposeError> {
        let p = FfdBinding::with_options(vertices, parent, parent_options)?;
        let mut c = Vec::new();
        for (rest, o) in children {
            let vb = FfdBinding::with_options(vertices, rest, *o)?;
            let cb = FfdBinding::with_options(&rest.rest_points(), parent, parent_options)?;
            c.push((vb, cb));
        }
        Ok(HierarchicalBinding { parent: p, children: c })
    }

    /// Deforms: `parent` posed, `children` the edited child lattices (in their rest space).
    pub fn apply(
        &self,
        parent: &Lattice,
        children: &[Lattice],
        out: &mut [DVec3],
    ) -> Result<(), ComposeError> {
        if children.len() != self.children.len() {
            return Err(ComposeError::Keys { index: children.len() });
        }
        self.parent.apply(parent, out)?;
        let n = out.len();
        for ((vb, cb), edited) in self.children.iter().zip(children) {
            let rest = vb.lattice();
            // F(C) and F(C⁰)
            let fc = FfdBinding::with_options(
                edited.points(),
                self.parent.lattice(),
                *self.parent.options(),
            )?
            .deformed(parent)?;
            let fc0 = cb.deformed(parent)?;
            let moved: Vec<DVec3> = rest
                .rest_points()
                .iter()
                .zip(fc.iter().zip(&fc0))
                .map(|(r, (a, b))| *r + (*a - *b))
                .collect();
            let lat = Lattice::with_points(*rest.frame(), rest.resolution(), moved)
                .map_err(FfdError::from)?;
            let child = vb.deformed(&lat)?;
            for i in 0..n {
                out[i] += child[i] - vb.rest()[i];
            }
        }
        Ok(())
    }
}

/// A deformation tool (Coquillart): a rest lattice and its deformed copy, defined in the tool's
/// own space and applied to any object.
///
/// Placing the tool at `tool` (tool → world) and the object at `object` (object → world), an
/// object-space vertex `p` goes to the tool space `tool⁻¹·object·p`, is deformed, and comes
/// back. *Moving the tool* animates `tool` (a bulge travelling along the object, Fig. 4.27);
/// *moving the object* animates `object` through a fixed tool (Fig. 4.28).
#[derive(Clone, Debug)]
pub struct DeformationTool {
    /// Initial lattice (tool space).
    pub rest: Lattice,
    /// Final lattice (tool space).
    pub deformed: Lattice,
    /// Bases and policy (usually `Untouched` outside so the object is only changed inside).
    pub options: FfdOptions,
}

impl DeformationTool {
    /// Deforms object-space positions in place for the given placements.
    pub fn apply(
        &self,
        object: DAffine3,
        tool: DAffine3,
        positions: &mut [DVec3],
    ) -> Result<(), ComposeError> {
        if !object.is_finite()
            || !tool.is_finite()
            || tool.matrix3.determinant() == 0.0
            || object.matrix3.determinant() == 0.0
        {
            return Err(ComposeError::Placement);
        }
        let to_tool = tool.inverse() * object;
        let back = object.inverse() * tool;
        for p in positions.iter_mut() {
            *p = to_tool.transform_point3(*p);
        }
        let b = FfdBinding::with_options(positions, &self.rest, self.options)?;
        b.apply(&self.deformed, positions)?;
        for p in positions.iter_mut() {
            *p = back.transform_point3(*p);
        }
        Ok(())
    }
}

/// How keyed lattices are interpolated between keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyInterpolation {
    /// Linear per control point.
    Linear,
    /// Uniform Catmull-Rom per control point (ends duplicated).
    CatmullRom,
}

/// Animated control points: lattices keyed at frames.
#[derive(Clone, Debug)]
pub struct LatticeKeys {
    keys: Vec<(f64, Lattice)>,
    interpolation: KeyInterpolation,
}

impl LatticeKeys {
    /// Keys sorted by frame, all of one resolution.
    pub fn new(
        keys: Vec<(f64, Lattice)>,
        interpolation: KeyInterpolation,
    ) -> Result<Self, ComposeError> {
        if keys.is_empty() {
            return Err(ComposeError::Keys { index: 0 });
        }
        for i in 1..keys.len() {
            if keys[i].0 <= keys[i - 1].0
                || keys[i].0.is_nan()
                || keys[i].1.resolution() != keys[0].1.resolution()
            {
                return Err(ComposeError::Keys { index: i });
            }
        }
        Ok(LatticeKeys { keys, interpolation })
    }

    /// The lattice at a frame (held before the first and after the last key).
    pub fn at(&self, frame: f64) -> Lattice {
        let k = &self.keys;
        let i = k.partition_point(|e| e.0 <= frame);
        if i == 0 {
            return k[0].1.clone();
        }
        if i == k.len() {
            return k[k.len() - 1].1.clone();
        }
        let (a, b) = (i - 1, i);
        let t = (frame - k[a].0) / (k[b].0 - k[a].0);
        let mut out = k[a].1.clone();
        match self.interpolation {
            KeyInterpolation::Linear => {
                for (n, p) in out.points_mut().iter_mut().enumerate() {
                    *p = k[a].1.points()[n].lerp(k[b].1.points()[n], t);
                }
            }
            KeyInterpolation::CatmullRom => {
                let p0 = &k[a.saturating_sub(1)].1;
                let p3 = &k[(b + 1).min(k.len() - 1)].1;
                let (t2, t3) = (t * t, t * t * t);
                for (n, p) in out.points_mut().iter_mut().enumerate() {
                    let (q0, q1, q2, q3) =
                        (p0.points()[n], k[a].1.points()[n], k[b].1.points()[n], p3.points()[n]);
                    *p = 0.5
                        * (2.0 * q1
                            + (q2 - q0) * t
                            + (2.0 * q0 - 5.0 * q1 + 4.0 * q2 - q3) * t2
                            + (3.0 * q1 - q0 - 3.0 * q2 + q3) * t3);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Parallelepiped;
    use crate::simple_deform::{Axis, SimpleDeformMode};
    use test_support::assert_close;

    fn cube_lattice(min: f64, max: f64, n: usize) -> Lattice {
        Lattice::new(
            Parallelepiped::axis_aligned(DVec3::splat(min), DVec3::splat(max)).unwrap(),
            [n; 3],
        )
        .unwrap()
    }

    fn pts() -> Vec<DVec3> {
        (0..200)
            .map(|k| {
                DVec3::new(
                    (k as f64 * 0.31) % 2.0 - 1.0,
                    (k as f64 * 0.17) % 2.0 - 1.0,
                    (k as f64 * 0.07) % 2.0 - 1.0,
                )
            })
            .collect()
    }

    #[test]
    fn stack_applies_in_order_and_mask_blends() {
        let twist = SimpleDeform::new(SimpleDeformMode::Twist, 1.0).with_axis(Axis::Z);
        let taper = SimpleDeform::new(SimpleDeformMode::Taper, 0.3).with_axis(Axis::Z);
        let s = Stack::new().then(twist).then(taper);
        let mut a = pts();
        s.deform(&mut a).unwrap();
        let mut b = pts();
        twist.apply(&mut b).unwrap();
        taper.apply(&mut b).unwrap();
        assert_eq!(a, b);
        let w = region_weights(&pts(), DVec3::splat(-0.2), DVec3::splat(0.2), 0.0);
        let m = Masked { inner: twist, weights: w.clone() };
        let mut c = pts();
        m.deform(&mut c).unwrap();
        let mut full = pts();
        twist.apply(&mut full).unwrap();
        for i in 0..c.len() {
            let e = if w[i] == 1.0 { full[i] } else { pts()[i] };
            assert_close!(c[i].to_array(), e.to_array(), 1e-15);
        }
    }

    #[test]
    fn hierarchical_child_edits_persist_under_parent_edits() {
        let parent = cube_lattice(-1.5, 1.5, 3);
        let child = cube_lattice(-0.5, 0.5, 4);
        let o = FfdOptions::BERNSTEIN;
        let v = pts();
        let h = HierarchicalBinding::new(
            &v,
            &parent,
            FfdOptions::DEFAULT.with_basis(Basis::Bernstein),
            &[(child.clone(), o)],
        )
        .unwrap();
        let mut out = vec![DVec3::ZERO; v.len()];
        // no edits: identity
        h.apply(&parent, std::slice::from_ref(&child), &mut out).unwrap();
        for (a, b) in out.iter().zip(&v) {
            assert_close!(a.to_array(), b.to_array(), 1e-13);
        }
        // a child edit alone is the child FFD
        let mut edited = child.clone();
        edited.set_point(1, 2, 1, edited.point(1, 2, 1) + DVec3::new(0.0, 0.2, 0.1));
        h.apply(&parent, std::slice::from_ref(&edited), &mut out).unwrap();
        let only_child =
            FfdBinding::with_options(&v, &child, o).unwrap().deformed(&edited).unwrap();
        for (a, b) in out.iter().zip(&only_child) {
            assert_close!(a.to_array(), b.to_array(), 1e-13);
        }
        // a parent translation carries the child edit along
        let t = DVec3::new(0.3, 0.0, -0.2);
        let moved = parent.map_points(|p| p + t);
        h.apply(&moved, std::slice::from_ref(&edited), &mut out).unwrap();
        for (a, b) in out.iter().zip(&only_child) {
            assert_close!(a.to_array(), (*b + t).to_array(), 1e-13);
        }
    }

    #[test]
    fn deformation_tool_moving_tool_equals_moving_object_opposite() {
        let rest = cube_lattice(-0.5, 0.5, 3);
        let mut def = rest.clone();
        def.set_point(1, 1, 1, DVec3::new(0.0, 0.0, 0.3));
        let tool = DeformationTool { rest, deformed: def, options: FfdOptions::BERNSTEIN };
        let v = pts();
        let shift = DVec3::new(0.4, 0.0, 0.0);
        let mut a = v.clone();
        tool.apply(DAffine3::IDENTITY, DAffine3::from_translation(shift), &mut a).unwrap();
        let mut b = v.clone();
        tool.apply(DAffine3::from_translation(-shift), DAffine3::IDENTITY, &mut b).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert_close!(x.to_array(), y.to_array(), 1e-13);
        }
        // only points inside the moved tool change
        for (x, p) in a.iter().zip(&v) {
            let q = *p - shift;
            if q.abs().max_element() > 0.5 + 1e-9 {
                assert_close!(x.to_array(), p.to_array(), 1e-15);
            }
        }
    }

    #[test]
    fn keyed_lattices_interpolate() {
        let a = cube_lattice(0.0, 1.0, 2);
        let b = a.map_points(|p| p + DVec3::X);
        let keys =
            LatticeKeys::new(vec![(1.0, a.clone()), (11.0, b.clone())], KeyInterpolation::Linear)
                .unwrap();
        assert_close!(keys.at(6.0).point(0, 0, 0).to_array(), [0.5, 0.0, 0.0], 1e-15);
        assert_eq!(keys.at(-5.0), a);
        let cr = LatticeKeys::new(vec![(1.0, a.clone()), (11.0, b)], KeyInterpolation::CatmullRom)
            .unwrap();
        assert_close!(cr.at(1.0).point(1, 1, 1).to_array(), [1.0, 1.0, 1.0], 1e-15);
        assert!(
            LatticeKeys::new(vec![(1.0, a.clone()), (1.0, a)], KeyInterpolation::Linear).is_err()
        );
    }
}
