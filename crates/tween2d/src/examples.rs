//! Built-in examples.

use geom::Raster;

use crate::draw::{DrawError, DrawOptions, render_frames};
use crate::keys::{Keys, NoSvg};
use crate::tween::Tween;

/// The egg splatting against a wall (Parent Fig. 4.3), as shipped in
/// `examples/tween2d/egg_splat.json`: an egg outline flies to a wall (keys at frames 1 and
/// 10) and splats into a lobed shape (frame 24). Its front point is pinned to the splat's
/// contact point; the egg's top follows a moving-point constraint (a Catmull-Rom arc with a
/// cubic ease-out speed) from the moment of contact to the splat.
pub const EGG_SPLAT_JSON: &str = include_str!("../../../examples/tween2d/egg_splat.json");

/// The names of the built-in examples (`--example NAME`).
pub const NAMES: &[&str] = &["egg-splat"];

/// The keys of the egg-splat example.
///
/// ```
/// let keys = tween2d::examples::egg_splat();
/// assert_eq!(keys.keys.len(), 3);
/// let tween = tween2d::Tween::new(&keys).unwrap();
/// assert_eq!(tween.frame_range(), (1.0, 24.0));
/// ```
pub fn egg_splat() -> Keys {
    Keys::from_json(EGG_SPLAT_JSON, &NoSvg).expect("the built-in example is valid")
}

/// The keys of a built-in example by name, if there is one.
pub fn by_name(name: &str) -> Option<Keys> {
    match name {
        "egg-splat" | "egg_splat" => Some(egg_splat()),
        _ => None,
    }
}

/// `count` frames of the egg-splat example, evenly from its first key to its last, rasterized
/// with `opts` (320 × 240 pixels at scale 1): the hook for demo reels.
///
/// ```
/// let frames = tween2d::examples::egg_splat_frames(3, &tween2d::DrawOptions::DEFAULT).unwrap();
/// assert_eq!((frames.len(), frames[0].width(), frames[0].height()), (3, 320, 240));
/// ```
pub fn egg_splat_frames(count: usize, opts: &DrawOptions) -> Result<Vec<Raster>, DrawError> {
    let tween = Tween::new(&egg_splat()).expect("the built-in example is valid");
    render_frames(&tween, &tween.even_frames(count), opts)
}
