//! PNG/JPEG decoding with a pixel limit.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = inbetween_io::Limits::DEFAULT.with_max_pixels(1 << 20);
    let _ = inbetween_io::image::decode(std::path::Path::new("fuzz.png"), data, &limits);
});
