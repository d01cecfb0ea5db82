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

mod barr;
mod basis;
mod ffd;
mod lattice;
mod pull;
mod simple_deform;
mod spec;

pub use barr::{BarrError, ChapterBend, Flare, Global, GlobalDeform, Profile, Sine, Squash, Wave};
pub use basis::{
    Basis, CARDINAL_TENSION, CATMULL_ROM_TENSION, bernstein_derivs, bernstein_into, binomials,
    cubic_weight_derivs, cubic_weights,
};
pub use ffd::{
    FfdBinding, FfdError, FfdOptions, MEMBERSHIP_EPS, OutsidePolicy, ffd_jacobian, ffd_point,
};
pub use lattice::{Lattice, LatticeError, Parallelepiped, rotation_xyz};
pub use pull::{
    Falloff, Metric, PullBinding, PullError, edge_hops, edge_path_distances, euclidean_distances,
    geodesic_distances, nearest_vertex,
};
pub use simple_deform::{Axis, SimpleDeform, SimpleDeformError, SimpleDeformMode};
pub use spec::{
    Displacement, Fit, GlobalStage, LatticeStage, OneOrThree, Placement, PullStage, RandomField,
    SimpleDeformStage, Spec, SpecError, Stage, build_lattice,
};
