//! SVG key drawings: one drawing, and a file with one layer per key.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = tween2d::svg::parse_single(text);
    let _ = tween2d::svg::parse_layers(text, 12.0);
});
