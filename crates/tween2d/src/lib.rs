//! 2D key-frame in-betweening (Parent §4.1, Figures 4.2–4.6): curves drawn at key frames are
//! in-betweened as an animator would, with Reeves' (1981) moving point constraints.
//!
//! 1. [`Keys`]: the drawings (open or closed polylines or Bezier paths per key), their
//!    correspondence settings, the constraints and the interpolation — from JSON
//!    ([`Keys::from_json`]) or SVG ([`svg`]).
//! 2. [`Tween::new`] matches every curve across the keys ([`matching`]: point by point,
//!    Bezier control points, or normalized arc length split by pins; closed curves get the
//!    start and direction of least travel) and checks the constraints.
//! 3. [`Tween::eval`] gives any frame ([`tween`]: per-point paths through many keys — linear,
//!    Hermite/Catmull-Rom, centripetal — with ease-in/out and retiming; Coons–Hermite patches
//!    for the constraints).
//! 4. [`frame_svg`], [`draw_frame`], [`onion_skin`], [`render_frames`]: SVG text, rasters
//!    (tiny-skia, anti-aliased) and the onion-skin sheet.
//!
//! # Guarantees
//! - At a key frame every curve is exactly the key's curve (the same `f64` points; resampled
//!   curves keep every input vertex, Bezier keys that are resampled are flattened to
//!   [`matching::FLATTEN_TOLERANCE`]).
//! - Point count and closedness are the same in every frame.
//! - A constrained point is on its path, at the distance its speed channel gives, at every
//!   frame of its span.
//! - Identical keys give a still curve. A rigid motion of the keys gives rigid in-betweens
//!   with [`PathInterp::Rigid`]; plain linear interpolation keeps translations rigid and turns
//!   a rotation by θ into a similarity scaled by `|1 − u + u·e^{iθ}|` (Figure 4.2's straight
//!   point paths).
//! - Results do not depend on the number of threads.
//!
//! # The keys file (JSON)
//! Coordinates are canvas units with **y up** (SVG import and output flip them); times are
//! frames. Errors name the field by its JSON path (`keys[1].curves[0].points[3]`).
//!
//! ```text
//! {
//!   "canvas": {"width": 320, "height": 240, "background": "#ffffff"},      optional
//!   "fps": 24,                                                             optional
//!   "interpolation": "linear" | "rigid" | "hermite" | "catmull_rom" | "centripetal" | "chordal"
//!       or {"type": …, "tension": 0..1, "ease": EASE, "timing": CHANNEL},  optional
//!   "keys": [{"frame": 1, "curves": [{"points": [[x, y], …], "closed": false},
//!                                    {"bezier": [[x, y], …], "closed": true}]},
//!            {"frame": 12, "svg": "key2.svg"}, …],
//!   "svg": "layers.svg", "key_spacing": 12,        instead of "keys": one layer per key
//!   "correspondence": [{"curve": 0, "match": "auto" | "points" | "bezier" | "resample",
//!                       "samples": 100, "pins": [[i_key0, i_key1, …], …],
//!                       "start": [i_key0, …], "reverse": [false, true, …],
//!                       "align": "auto" | "none" | "always"}],
//!   "styles": [{"stroke": "#000000", "width": 2, "fill": "#ffcc00" | null}, …],
//!   "constraints": [{"curve": 0, "pin": 1, "keys": [first, last],
//!                    "path": [[x, y], …], "path_type": "polyline" | "catmull_rom" | "bezier",
//!                    "speed": CHANNEL, "unit": "fraction" | "length", "tolerance": 1e-6}]
//! }
//! ```
//!
//! - `bezier`: anchor, handle, handle, anchor, … (`3n + 1` points open, `3n` closed).
//! - `pins`: for each pin, the index of the corresponding input point in every key (a Bezier
//!   pin is an anchor's control-point index). Pins split the curve into segments matched
//!   piecewise by arc length.
//! - `EASE`: `"linear"`, `"smoothstep"`, `"smootherstep"`, `"sine"`, `"ease"`, `"ease-in"`,
//!   `"ease-out"`, `"ease-in-out"`, `{"sine": [k1, k2]}`, `{"parabolic": [t1, t2]}` or
//!   `{"cubic_bezier": [x1, y1, x2, y2]}`, applied within every key interval.
//! - `CHANNEL`: a key-frame channel in the curve JSON of `curves::format`
//!   (`{"keys": [{"t": 10, "v": 0, "interpolation": "BEZIER"}, …], …}`): `timing` maps the
//!   output frame to the key time; `speed` gives the distance along the path (as a fraction of
//!   its length by default). Without `speed` the point moves at constant speed between the
//!   keys of its span, through each key's point.
//! - A constraint's path must pass through the constrained point at every key of its span, at
//!   the distance the speed gives then (within `tolerance`, default 1e-6 × (1 + curve size)).
//!   A path of one point (or of zero length) holds the point still.
//!
//! # Example
//! ```
//! use tween2d::{Keys, NoSvg, Tween};
//! let json = r#"{"keys": [
//!     {"frame": 1,  "curves": [{"points": [[0, 0], [10, 0]]}]},
//!     {"frame": 11, "curves": [{"points": [[0, 10], [10, 10]]}]}]}"#;
//! let tween = Tween::new(&Keys::from_json(json, &NoSvg)?)?;
//! let f = tween.eval(6.0);
//! assert_eq!(f.curves[0].points[1], geom::DVec2::new(10.0, 5.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod draw;
mod error;
pub mod examples;
mod keys;
pub mod matching;
pub mod svg;
pub mod tween;

pub use draw::{
    DrawError, DrawOptions, ONION_INBETWEEN_ALPHA, draw_frame, frame_svg, onion_skin, path_data,
    render_frames,
};
pub use error::TweenError;
pub use keys::{
    Align, Canvas, Color, Constraint, CurveMatch, Interpolation, KeyCurve, KeyFrame, Keys,
    KeysError, MatchMode, NoSvg, PathInterp, PathKind, Shape, Style, SvgSource, parse_color,
};
pub use tween::{Frame, FrameCurve, MAX_COORD, Tween};
