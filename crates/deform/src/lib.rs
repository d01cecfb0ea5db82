//! Deformers of chapter 4.3: bind once (precompute), apply per frame.
//!
//! - Picking and pulling (§4.3.1): [`PullBinding`] with Eq. 4.1's power attenuation and
//!   Blender's falloffs ([`Falloff`]) over a [`Metric`]: Euclidean, edge hops (BFS), edge paths
//!   (Dijkstra) or surface distance (Blender 4.2's connected propagation in its element order,
//!   [`connected_distances`]; fast marching, [`geodesic_distances`]).
//! - 2D grid deformation ([`Grid2Binding`], Eq. 4.2 corrected) and polyline deformation
//!   ([`PolylineBinding`], Figs. 4.13–4.15).
//! - Global deformations: Barr's taper, twist and (corrected) bend plus Maya-style flare,
//!   squash, sine and wave ([`Global`], [`GlobalDeform`]); Blender's `SimpleDeform` modifier
//!   ([`SimpleDeform`]).
//! - FFD: [`FfdBinding`] over a [`Lattice`] in a general [`Parallelepiped`] (Eqs. 4.3–4.8),
//!   Bernstein (`PyGeM`-compatible) or Blender's local cubic bases per axis ([`Basis`]), with an
//!   explicit [`OutsidePolicy`]; Sederberg & Parry's [`volume_bound`] and a [`fold_check`].
//! - Extended FFD: cylindrical and spherical lattices ([`CurvilinearLattice`]).
//! - Composition and animation: [`Stack`], [`Masked`], [`HierarchicalBinding`],
//!   [`DeformationTool`], [`LatticeKeys`]; Chadwick's layered model ([`KinematicLattice`],
//!   [`SpringLattice`]); direct manipulation by [`inverse_ffd`].
//! - The JSON spec `{"stages": [...]}` of the `inbetween deform` command ([`Spec`]).
//!
//! # Errata of the chapter (documented where implemented)
//! - Eq. 4.2 prints the bilinear weights swapped ([`bilinear_weights`]).
//! - Eq. 4.8 omits the factor `P_ijk` (see the `ffd` module docs on [`FfdBinding`]).
//! - Fig. 4.18's bend: first branch `z < z_min`, and `z' = z_min + R sinθ` ([`ChapterBend`]).
//!
//! # Conventions
//! `f64` throughout, angles in radians (degrees only in the JSON spec), right-handed. The
//! deformers take their axis as a parameter, so Blender's Z-up anchors are reproduced by naming
//! the axis. Output vertex order always equals input order. Every parallel loop works per
//! vertex (reductions are min/max), so results are identical for any thread count.

#![allow(
    clippy::needless_range_loop,
    reason = "index loops mirror the subscripts of the formulas (i, j, k over lattice axes)"
)]

mod barr;
mod basis;
mod compose;
mod connected;
mod curvilinear;
mod fastmath;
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
    FACE_MARGIN, FfdBinding, FfdError, FfdOptions, MEMBERSHIP_EPS, OutsidePolicy, ffd_jacobian,
    ffd_point,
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
    Falloff, Metric, PullBinding, PullError, blender_thread_count, connected_distances,
    connected_distances_for_threads, edge_hops, edge_path_distances, euclidean_distances,
    euclidean_distances_f32, geodesic_distances, nearest_vertex,
};
pub use simple_deform::{
    Axis, SimpleDeform, SimpleDeformBinding, SimpleDeformError, SimpleDeformMode,
};
pub use spec::{
    CurvilinearStage, Displacement, Displacement2, Fit, GlobalStage, Grid2dStage, LatticeStage,
    NodeDisplacement, OneOrThree, Placement, PolylineStage, PullStage, RandomField,
    SimpleDeformStage, Spec, SpecError, Stage, build_lattice,
};
