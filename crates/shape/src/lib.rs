//! 3D shape interpolation between polyhedra (Parent, *Computer Animation*, §4.4).
//!
//! The crate solves the two sub-problems of §4.4 — *correspondence* (give both objects one
//! vertex–edge topology) and *interpolation* (make the in-between shapes):
//!
//! | § | Technique | Module item |
//! |---|---|---|
//! | 4.4.1 | matching topology: vertex-by-vertex interpolation over two or more keys | [`KeyShapes`] |
//! | 4.4.1 | rotation-aware, as-rigid-as-possible interpolation (Alexa et al. 2000) | [`ArapInterpolator`] |
//! | 4.4.2 | star-shaped polyhedra: kernel point by LP, rays, hits | [`kernel_point`], [`StarSampling`] |
//! | 4.4.3 | axial slices (Chen 1989), single or segmented axis | [`axial_sample`] |
//! | 4.4.4 | map to sphere (certified) and merged topology (Kent et al. 1992) | [`SphereMap`], [`merge`] |
//! | 4.4.5 | recursive subdivision (Parent 1992): split both objects along corresponding paths | [`recursive_subdivision`] |
//! | 4.4.4 | correspondence control: affine alignment, rotated sphere maps, landmark pairs | [`affine_alignment`], [`align_sphere_map`], [`align_with_landmarks`] |
//! | — | compatible remeshing through the sphere maps (A's mesh carried onto B) | [`resample`] |
//!
//! Terms used throughout: the *kernel* of a polyhedron is the set of points from which the whole
//! boundary is visible; a *kernel point* is one of them. A *sphere point* is a non-zero `f64`
//! vector standing for the ray (direction) it spans; every exact decision on the sphere is the
//! sign of `det[a, b, c]` of three sphere points, computed exactly with
//! [`geom::predicates::orient3d`] against the origin.
//!
//! Conventions: `f64` positions, outward counter-clockwise triangles, interpolation parameter
//! `t ∈ [0, 1]` between two keys or a key time in frames for multi-key shapes. Every method
//! reproduces its input keys bitwise at the key times.

mod align;
mod arap;
mod axial;
mod expansion;
mod input;
mod kernel;
mod matching;
mod merge;
mod patches;
mod polar;
mod recursive;
mod sos;
mod sparse;
mod sphere;
mod star;

pub use align::{
    Affine, AlignedB, LandmarkError, MAX_LANDMARKS, affine_alignment, align_sphere_map,
    align_with_landmarks, check_landmarks,
};
pub use arap::{ArapError, ArapInterpolator};
pub use axial::{AxialError, Axis, axial_sample, axial_triangles};
pub use input::{InputError, check_closed_genus0};
pub use kernel::{Kernel, KernelError, kernel_point};
pub use matching::{Interpolation, KeyShapes, MatchingError};
pub use merge::{MergeError, MergedMesh, Provenance, merge, resample};
pub use polar::polar_decomposition;
pub use recursive::{RecursiveError, recursive_subdivision};
pub use sos::{SphereSide, det3_sign, side_of_arc_sos};
pub use sphere::{SphereMap, SphereMapError, SphereMapOptions, certify_embedding};
pub use star::{StarError, StarOptions, StarSampling};
