//! Curve JSON (the Blender-compatible schema): parse, then evaluate the channel.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(c) = curves::format::parse_curve(text) {
        for t in c.times.iter().take(64) {
            let _ = c.channel.eval(*t);
        }
        for t in [-1e9, -1.0, 0.0, 0.5, 1.0, 3.7, 1e9, f64::NAN] {
            let _ = c.channel.eval(t);
        }
    }
});
