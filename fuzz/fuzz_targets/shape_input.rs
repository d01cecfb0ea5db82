//! Shape interpolation's input checks on any OBJ: closed genus-0 test and the star kernel.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = inbetween_io::Limits::DEFAULT.with_max_elements(1 << 12);
    let Ok(m) = inbetween_io::obj::parse(std::path::Path::new("fuzz.obj"), data, &limits) else {
        return;
    };
    if shape::check_closed_genus0(&m).is_ok() {
        let _ = shape::kernel_point(&m);
    }
});
