//! The xmorph `.mesh` and pixmorph line-file importers.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = morph::import::read_xmorph_mesh(text);
    let _ = morph::import::read_pixmorph_lines(text, 64, 48, true);
});
