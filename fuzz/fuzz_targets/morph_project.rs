//! Morph project JSON (images, lines or grids, keys): parse and build the morphs.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(p) = morph::project::Project::from_json(text) else { return };
    for f in [0.0, 0.5, 1.0, 7.0] {
        let _ = p.feature_morph(f);
        let _ = p.grid_morph(f);
    }
});
