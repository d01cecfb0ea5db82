//! The glTF/GLB reader (no external buffers: the folder does not exist).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = inbetween_io::Limits::DEFAULT.with_max_elements(1 << 16).with_max_file_bytes(1 << 20);
    let path = std::path::Path::new("/nonexistent-inbetween-fuzz/fuzz.glb");
    let _ = inbetween_io::gltf::parse(path, data, &limits);
});
