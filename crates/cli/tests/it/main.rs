//! End-to-end tests of the `inbetween` binary: exit codes, messages, outputs.

mod blend;
mod corpus;
mod deform;
mod demo;
mod eval;
mod interrupt;
mod mesh;
mod morph;
mod shape;
mod shape_sweep_cases;
mod tween2d;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the binary with `args` in `dir`.
pub(crate) fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// A fresh empty directory for one test.
pub(crate) fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("inbetween-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Asserts a bad-input failure: exit 2, one line on stderr that names `file` and contains
/// `needle`, no panic.
pub(crate) fn assert_bad_input(out: &Output, file: &str, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line expected: {err}");
    assert!(err.contains(file), "message should name {file}: {err}");
    assert!(err.contains(needle), "message should say '{needle}': {err}");
}

#[test]
fn help_and_version() {
    let d = scratch("help");
    let out = run_in(&d, &["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("Examples:"), "{s}");
    let out = run_in(&d, &["--version"]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("inbetween "));
    let out = run_in(&d, &["no-such-command"]);
    assert_eq!(out.status.code(), Some(2));
    let out = run_in(&d, &["--threads", "0", "mesh", "info", "x.obj"]);
    assert_eq!(out.status.code(), Some(2));
}
