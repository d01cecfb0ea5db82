//! The OBJ reader, with small limits so a hostile header cannot allocate much.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = inbetween_io::Limits::DEFAULT.with_max_elements(1 << 16);
    if let Ok(m) = inbetween_io::obj::parse(std::path::Path::new("fuzz.obj"), data, &limits) {
        let _ = m.topology();
    }
});
