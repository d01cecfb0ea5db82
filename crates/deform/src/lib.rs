//! Deformers of chapter 4.3: bind once (precompute), apply per frame.
//!
//! - [`FfdBinding`]: free-form deformation over a [`Lattice`] in a general
//!   [`Parallelepiped`] (Eqs. 4.3–4.8), Bernstein (`PyGeM`-compatible) or Blender's local cubic
//!   bases per axis ([`Basis`]), with an explicit [`OutsidePolicy`].
//!
//! # Conventions
//! `f64` throughout, angles in radians (degrees only in the JSON spec), right-handed. The
//! deformers take their axis as a parameter, so Blender's Z-up anchors are reproduced by naming
//! the axis. Output vertex order always equals input order.

#![allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the subscripts of the formulas (i, j, k over lattice axes)"
)]

mod barr;
mod basis;
mod compose;
mod curvilinear;
mod ffd;
mod grid2d;
mod inverse;
mod jacobian;
mod lattice;
mod layered;
mod linalg;
mod polyline;
mod pull;
mod simple_deform;
mod spec;

pub use barr::{BarrError, ChapterBend, Flare, Global, GlobalDeform, Profile, Sine, Squash, Wave};
pub use basis::{
    Basis, CARDINAL_TENSION, CATMULL_ROM_TENSION, bernstein_derivs, bernstein_into, binomials,
    cubic_weight_derivs, cubic_weights,
};
pub use compose::{
    ComposeError, CurvilinearFfd, DeformationTool, Deformer, Ffd, HierarchicalBinding,
    KeyInterpolation, LatticeKeys, Masked, Stack, region_weights,
};
pub use curvilinear::{CurvilinearError, CurvilinearKind, CurvilinearLattice};
pub use ffd::{
    FfdBinding, FfdError, FfdOptions, MEMBERSHIP_EPS, OutsidePolicy, ffd_jacobian, ffd_point,
};
pub use grid2d::{Grid2, Grid2Binding, GridError, bilinear_weights};
pub use inverse::{InverseError, inverse_ffd};
pub use jacobian::{
    Bernstein3, FoldReport, JacobianError, VolumeBound, fold_check, jacobian_determinant,
    volume_bound,
};
pub use lattice::{Lattice, LatticeError, Parallelepiped, rotation_xyz};
pub use layered::{Integrator, KinematicLattice, LayeredError, SpringLattice};
pub use polyline::{PolylineBinding, PolylineCoord, PolylineDeformError};
pub use pull::{
    Falloff, Metric, PullBinding, PullError, edge_hops, edge_path_distances, euclidean_distances,
    geodesic_distances, nearest_vertex,
};
pub use simple_deform::{Axis, SimpleDeform, SimpleDeformError, SimpleDeformMode};
pub use spec::{
    CurvilinearStage, Displacement, Displacement2, Fit, GlobalStage, Grid2dStage, LatticeStage,
    NodeDisplacement, OneOrThree, Placement, PolylineStage, PullStage, RandomField,
    SimpleDeformStage, Spec, SpecError, Stage, build_lattice,
};
