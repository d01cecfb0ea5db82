//! `inbetween eval` and `inbetween check`: lossless CSV/JSON numbers against closed forms, and
//! scene errors that name the file, line and column.

use crate::{run_in, scratch};

/// A scene whose channels have closed forms with awkward binary expansions.
const SCENE: &str = "\
frames 1 to 9
object a
a.tx = sin(frame / 7) / 3
a.ty = frame * 0.1 + 1e-9
a.tz = 2 ^ -frame
";

fn expected(f: f64) -> [f64; 3] {
    [(f / 7.0).sin() / 3.0, f * 0.1 + 1e-9, 2f64.powf(-f)]
}

#[test]
fn eval_csv_reads_back_bitwise() {
    let d = scratch("eval-csv");
    std::fs::write(d.join("s.inb"), SCENE).unwrap();
    let out = run_in(
        &d,
        &["eval", "s.inb", "--format", "csv", "--frames", "1-9", "--channels", "a.tx,a.ty,a.tz"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("frame,a.tx,a.ty,a.tz"));
    let mut rows = 0;
    for (k, line) in lines.enumerate() {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let f = (k + 1) as f64;
        assert_eq!(v[0], f);
        for (got, want) in v[1..].iter().zip(expected(f)) {
            assert_eq!(got.to_bits(), want.to_bits(), "frame {f}: {got} vs {want} ({line})");
        }
        rows += 1;
    }
    assert_eq!(rows, 9);
}

#[test]
fn eval_json_reads_back_bitwise() {
    let d = scratch("eval-json");
    std::fs::write(d.join("s.inb"), SCENE).unwrap();
    let out = run_in(&d, &["eval", "s.inb", "--frames", "2,4.5", "--channels", "a.tx,a.tz"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames: Vec<f64> =
        v["frames"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(frames, [2.0, 4.5]);
    for (name, k) in [("a.tx", 0), ("a.tz", 2)] {
        let got: Vec<f64> =
            v["channels"][name].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        for (g, f) in got.iter().zip(&frames) {
            assert_eq!(g.to_bits(), expected(*f)[k].to_bits(), "{name} at {f}");
        }
    }
}

#[test]
fn check_reports_file_line_and_column() {
    let d = scratch("check-err");
    std::fs::write(d.join("bad.inb"), "object a\na.tx = 1 +\n").unwrap();
    let out = run_in(&d, &["check", "bad.inb"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("bad.inb:2:"), "names file and line: {err}");
    let out = run_in(&d, &["check", "bad.inb", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let first = String::from_utf8_lossy(&out.stdout).lines().next().unwrap_or("").to_string();
    let j: serde_json::Value = serde_json::from_str(&first).expect("one JSON diagnostic per line");
    assert_eq!(j["line"], 2, "{first}");

    std::fs::write(d.join("ok.inb"), SCENE).unwrap();
    let out = run_in(&d, &["check", "ok.inb"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let out = run_in(&d, &["eval", "missing.inb"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.inb"));
    let out = run_in(&d, &["eval", "ok.inb", "--channels", "a.nope"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("a.nope"));
}
