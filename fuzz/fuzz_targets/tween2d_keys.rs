//! 2D key files (JSON): parse, build the in-betweening (correspondence, constraints), and
//! evaluate a few frames.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(keys) = tween2d::Keys::from_json(text, &tween2d::NoSvg) else { return };
    if let Ok(t) = tween2d::Tween::new(&keys) {
        let frames = t.even_frames(5);
        let _ = t.eval_many(&frames);
    }
});
