//! Blend shapes (morph targets): multivariate interpolation among key shapes (Parent §4.3).
//!
//! A base mesh and any number of **targets** that share its vertex–edge connectivity. Each
//! target stores its offset from the base as a [`SparseDelta`] (only the vertices it moves).
//! With a weight `wᵢ` per target, the blended shape is
//!
//! ```text
//! p = base + Σᵢ mᵢ · Dᵢ(wᵢ)
//! ```
//!
//! where `mᵢ` is the target's optional per-vertex mask and `Dᵢ(w)` its delta at weight `w`:
//! `w · (targetᵢ − base)` for a plain target, or, for a target with **in-betweens** (Maya),
//! the piecewise-linear or Catmull-Rom interpolation of the deltas through the shapes at
//! their weights (the base at weight 0), extended linearly beyond the first and last shapes.
//! Weights may be negative or above 1.
//!
//! **Combination (corrective) targets** have no weight of their own: they activate on the
//! product or the minimum of other targets' weights (times an optional gain).
//!
//! # Guarantees
//! - All weights 0 give the base bit-exactly (inactive targets are skipped, never added as 0).
//! - An in-between reproduces its shape's delta exactly at its weight.
//! - The result does not depend on the order in which targets were added: they are summed
//!   in the order of their names (which are unique).
//! - The same bytes at any thread count: threads split the vertices, never the sums.

mod rig;
mod sparse;

pub use rig::{BlendError, BlendShapes, Combination, Driver, Inbetween, Target};
pub use sparse::SparseDelta;
