//! The bad-input corpus (`tests/bad_input/`, issue 11): every hostile or broken file, run through
//! the command that reads it, exits 2 within a time limit with a message that names the file
//! and the problem, never panics, and leaves no output behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::scratch;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input")
}

struct Run {
    code: Option<i32>,
    stderr: String,
    elapsed: Duration,
}

/// Runs the binary with a time limit (killed when over it).
fn run_limited(dir: &Path, args: &[String], limit: Duration) -> Run {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut err = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        std::io::Read::read_to_end(&mut err, &mut s).ok();
        String::from_utf8_lossy(&s).into_owned()
    });
    let code = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break st.code();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Run { code, stderr: reader.join().unwrap_or_default(), elapsed: start.elapsed() }
}

/// Checks one case; returns a description of what is wrong, if anything.
fn check(
    name: &str,
    args: &[String],
    needle: &str,
    out_dir: &Path,
    limit: Duration,
) -> Option<String> {
    let r = run_limited(out_dir, args, limit);
    let mut wrong = Vec::new();
    if r.code.is_none() {
        wrong.push(format!("did not finish within {limit:?}"));
    } else if r.code != Some(2) {
        wrong.push(format!("exit {:?}, expected 2", r.code));
    }
    if r.stderr.contains("panicked") || r.stderr.contains("internal error") {
        wrong.push("panicked".into());
    }
    if !r.stderr.contains(name) {
        wrong.push(format!("the message does not name {name}"));
    }
    if !r.stderr.contains(needle) {
        wrong.push(format!("the message does not say {needle:?}"));
    }
    let left: Vec<String> = std::fs::read_dir(out_dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()))
        .into_iter()
        .flatten()
        .filter(|f| f.starts_with("out"))
        .collect();
    if !left.is_empty() {
        wrong.push(format!("left output behind: {left:?}"));
    }
    (!wrong.is_empty()).then(|| {
        format!("{name} ({:?}): {}\n    stderr: {}", r.elapsed, wrong.join("; "), r.stderr.trim())
    })
}

#[test]
fn every_bad_file_is_refused_cleanly() {
    let root = corpus();
    let cases = std::fs::read_to_string(root.join("cases.txt")).expect("cases.txt");
    let mut failures = Vec::new();
    let mut n = 0;
    for line in cases.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#')) {
        let parts: Vec<&str> = line.split('|').map(str::trim).collect();
        let [file, command, needle] = parts[..] else { panic!("bad case line: {line}") };
        assert!(root.join("files").join(file).is_file(), "missing corpus file {file}");
        let dir = scratch(&format!("corpus-{n}"));
        let args: Vec<String> = command
            .split_whitespace()
            .map(|a| {
                a.replace("FILE", &root.join("files").join(file).to_string_lossy())
                    .replace("GOOD", &root.join("good").to_string_lossy())
                    .replace("OUT", &dir.join("out").to_string_lossy())
            })
            .collect();
        if let Some(f) = check(file, &args, needle, &dir, Duration::from_secs(20)) {
            failures.push(f);
        }
        let _ = std::fs::remove_dir_all(&dir);
        n += 1;
    }
    assert!(n >= 60, "the corpus has only {n} cases");
    let on_disk = std::fs::read_dir(root.join("files")).unwrap().count();
    assert_eq!(on_disk, n, "every file in files/ has a case in cases.txt and back");
    assert!(
        failures.is_empty(),
        "{} of {n} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn huge_and_deeply_nested_scripts_are_refused_quickly() {
    let dir = scratch("corpus-generated");
    // 10^6 lines, the last one broken: the error names line 1,000,000.
    let mut big = String::with_capacity(16 << 20);
    big.push_str("object a\n");
    for i in 1..999_999 {
        big.push_str(&format!("let v{i} = {i}\n"));
    }
    big.push_str("a.tx = 1 + * 2\n");
    assert_eq!(big.lines().count(), 1_000_000);
    std::fs::write(dir.join("million_lines.inb"), &big).unwrap();
    let args = vec!["check".to_string(), "million_lines.inb".to_string()];
    let r = check("million_lines.inb", &args, ":1000000:", &dir, Duration::from_secs(60));
    assert!(r.is_none(), "{}", r.unwrap_or_default());

    // 100,000 nested brackets: refused at the depth limit, not by a stack overflow.
    let deep = format!("object a\na.tx = {}1{}\n", "(".repeat(100_000), ")".repeat(100_000));
    std::fs::write(dir.join("deep.inb"), deep).unwrap();
    let args = vec!["check".to_string(), "deep.inb".to_string()];
    let r = check("deep.inb", &args, "levels", &dir, Duration::from_secs(20));
    assert!(r.is_none(), "{}", r.unwrap_or_default());

    // A deeply nested JSON spec.
    let json = format!("{{\"stages\": {}{}}}", "[".repeat(100_000), "]".repeat(100_000));
    std::fs::write(dir.join("deep.json"), json).unwrap();
    let cube = corpus().join("good/cube.obj");
    let args: Vec<String> =
        ["deform", &cube.to_string_lossy(), "--spec", "deep.json", "-o", "out.obj"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let r = check("deep.json", &args, "deep.json", &dir, Duration::from_secs(20));
    assert!(r.is_none(), "{}", r.unwrap_or_default());
    let _ = std::fs::remove_dir_all(&dir);
}
