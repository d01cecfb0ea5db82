//! The scene language: lexer, parser, compiler, then a few frames of evaluation.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(loaded) = script::load("fuzz.inb", text, &scene::NoAssets) {
        let mut ev = scene::Evaluator::new(loaded.scene);
        for f in [1.0, 2.0, 0.5, 40.0] {
            let _ = ev.evaluate(f);
        }
    }
});
