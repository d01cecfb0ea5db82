//! Deform specs (`{"stages": [...]}`): parse, then apply to a small mesh at a few frames.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(spec) = deform::Spec::from_json(text) else { return };
    let mesh = geom::Mesh::icosphere(1.0, 1);
    let _ = spec.apply(&mesh);
    if spec.is_animated() {
        for f in [0.0, 1.0, 12.5] {
            if let Ok(s) = spec.at_frame(f) {
                let _ = s.apply(&mesh);
            }
        }
    }
});
