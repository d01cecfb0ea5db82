//! The whole front end (parse, compile, build) and one frame of evaluation.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(l) = inbetween_script::load("fuzz.inb", &text, &inbetween_scene::NoAssets) {
        let mut ev = inbetween_scene::Evaluator::new(l.scene);
        let _ = ev.evaluate(1.0);
        let _ = ev.evaluate(3.0);
    }
});
