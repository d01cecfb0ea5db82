//! 2D image morphing (Parent, *Computer Animation*, §4.5).
//!
//! - [`FieldWarp`]: the Beier–Neely feature-line warp (Eq. 4.10), with per-line weights, a
//!   cut-off distance, bilinear or bicubic sampling, supersampling and the pixel-corner
//!   footprint filter; f32 structure-of-arrays kernel (AVX-512 / AVX2 / portable), parallel
//!   over rows, bit-identical for any thread count. The chapter's code errors are listed in
//!   the `field` module doc, each with a regression test.
//! - [`FeatureMorph`]: line interpolation (endpoints or centre/angle/length), two warps and a
//!   cross-dissolve; `t = 0` is A and `t = 1` is B bit for bit.
//! - [`GridWarp`], [`GridMorph`]: the Smythe/Wolberg two-pass mesh warp on Catmull-Rom
//!   (or monotone) curvilinear grids with fractional-coverage resampling; per-scanline taps
//!   and weights (f64, AVX-512 / AVX2 / portable builds of one code, bit-identical) and f32
//!   three-tap sums; pass 2 by 32-column tiles, a morph's blend fused into B's pass 2;
//!   [`GridKeys`] for grids keyed over frames.
//! - [`Curve`], [`Dissolve`], [`DissolveMap`]: separate warp and dissolve curves, per-pixel
//!   and per-feature dissolve delays, sRGB or linear-light, premultiplied alpha.
//! - [`LineKeys`], [`Keys`]: animated sequences (Catmull-Rom through keys in time);
//!   [`chain_frame`]: chains A → B → C.
//! - Beyond the chapter: [`MlsWarp`] (moving least squares, affine/similarity/rigid, point
//!   and line handles), [`TriangleMorph`] (Delaunay piecewise-affine with a crack-free
//!   rasterization rule), [`fold_mask`] / [`fold_overlay`] (Jacobian-sign fold warnings).
//! - [`project`]: the JSON project format (a superset of the reference scripts' JSON);
//!   [`import`]: xmorph `.mesh` and pixmorph line files; [`fit_to`]: stretch, crop or
//!   letterbox images of other sizes.
//!
//! References: `shared/anchors/morph/beier_neely_ref.py` and `mesh_warp_ref.py`; the
//! integration tests compare with their outputs (`tests/data/ref_*.png`).
//!
//! # Coordinates
//! Image coordinates as everywhere in inbetween: x right, **y down**, pixel `(x, y)` covers
//! `[x, x + 1] × [y, y + 1]` and has its centre at `(x + ½, y + ½)`. The JSON project format
//! and the reference scripts use *centre coordinates* (pixel centre at `(x, y)`); the loaders
//! convert (see [`project`]).

#![allow(clippy::needless_range_loop, reason = "per-channel loops index several arrays at once")]

mod canvas;
mod chain;
mod dissolve;
mod field;
mod fold;
mod grid;
pub mod import;
mod line;
mod mls;
mod morph;
pub mod project;
mod sample;
mod scan;
mod sequence;
mod tri;

pub use canvas::{Fit, FitError, fit_to};
pub use chain::{ChainError, MorphStep, chain_frame};
pub use dissolve::{BlendSpace, Curve, CurveError, Dissolve, DissolveError, DissolveMap};
pub use morph::{FeatureMorph, MorphError, MorphFrame};

pub use field::{Antialias, FieldError, FieldOptions, FieldWarp};
pub use fold::{fold_mask, fold_overlay};
pub use grid::{
    CoverageFilter, Grid, GridError, GridFrame, GridIssue, GridKeys, GridMorph, GridOptions,
    GridSpline, GridWarp,
};
pub use line::{
    FeatureLine, LineError, LineInterpolation, LineIssue, LinePair, LineWeights, check_pairs,
    interpolate_line, interpolate_pairs, segments_cross,
};
pub use mls::{MlsError, MlsKind, MlsMap, MlsWarp};
pub use sample::{Border, Sampling};
pub use sequence::{KeyError, Keys, LineKeys};
pub use tri::{TriError, TriFrame, TriangleMorph, delaunay};
