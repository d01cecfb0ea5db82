//! Integration tests of the `.inb` language: the scenario files in `tests/scenes/` (each
//! carries its hand-computed expectations as `#!` comments) and the error, sandbox and
//! robustness checks.

use inbetween_script as script;

mod easing;
mod errors;
mod handles;
mod rhai;
mod robustness;
mod scenarios;

use scene::MemoryAssets;

/// The assets beside the scenario files (CSV data), loaded into memory.
pub(crate) fn scene_assets() -> MemoryAssets {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes");
    let mut assets = MemoryAssets::new();
    for entry in std::fs::read_dir(&dir).expect("scenes folder") {
        let p = entry.expect("entry").path();
        if p.extension().is_some_and(|e| e == "csv") {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
            assets.texts.insert(name, std::fs::read_to_string(&p).expect("csv"));
        }
    }
    assets
}

/// Loads a scene from text with the scenario assets, panicking with the rendered errors.
pub(crate) fn load_ok(src: &str) -> script::Loaded {
    match script::load("test.inb", src, &scene_assets()) {
        Ok(l) => l,
        Err(e) => panic!("scene did not load:\n{}", e.render()),
    }
}

/// The value of `channel` at `frame`.
pub(crate) fn value(ev: &mut scene::Evaluator, channel: &str, frame: f64) -> f64 {
    let id = ev.scene().channel(channel).unwrap_or_else(|| panic!("no channel {channel}"));
    ev.evaluate(frame).unwrap_or_else(|e| panic!("frame {frame}: {e}")).value(id)
}
