//! Runs every `tests/scenes/*.inb` file and checks its `#!` expectations:
//!
//! - `#! frame F: object.channel = V` — the value at frame `F` (relative tolerance 1e-12);
//! - `#! frame F: world object = X Y Z` — the object's world position;
//! - `#! error CODE line L [also M]` — loading fails with that code at line `L` (and a label
//!   at line `M`).

use crate::{scene_assets, script};

/// Values computed by hand in f64 differ from ours only by rounding.
const HAND_TOL: f64 = 1e-12;

#[derive(Debug)]
enum Expect {
    Value { frame: f64, channel: String, value: f64 },
    World { frame: f64, object: String, pos: [f64; 3] },
    Error { code: String, line: usize, also: Option<usize> },
}

fn expectations(text: &str) -> Vec<Expect> {
    let mut out = Vec::new();
    for line in text.lines() {
        let Some(rest) = line.trim().strip_prefix("#!") else { continue };
        let rest = rest.trim();
        if let Some(e) = rest.strip_prefix("error ") {
            let w: Vec<&str> = e.split_whitespace().collect();
            let line = w.get(2).and_then(|x| x.parse().ok()).expect("error line");
            let also = w.get(4).and_then(|x| x.parse().ok());
            out.push(Expect::Error { code: w[0].into(), line, also });
        } else if let Some(e) = rest.strip_prefix("frame ") {
            let (f, rhs) = e.split_once(':').expect("frame F: …");
            let frame: f64 = f.trim().parse().expect("frame number");
            let (lhs, v) = rhs.split_once('=').expect("=");
            let lhs = lhs.trim();
            if let Some(obj) = lhs.strip_prefix("world ") {
                let p: Vec<f64> =
                    v.split_whitespace().map(|x| x.parse().expect("number")).collect();
                out.push(Expect::World {
                    frame,
                    object: obj.trim().into(),
                    pos: [p[0], p[1], p[2]],
                });
            } else {
                out.push(Expect::Value {
                    frame,
                    channel: lhs.into(),
                    value: v.trim().parse().expect("value"),
                });
            }
        }
    }
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= HAND_TOL * b.abs().max(1.0)
}

#[test]
fn scenarios_match_hand_computed_values() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "inb"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "scenario files missing");
    let assets = scene_assets();
    let mut failures = Vec::new();
    let mut checked = 0;
    for path in &files {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
        let text = std::fs::read_to_string(path).expect("read");
        let exp = expectations(&text);
        assert!(!exp.is_empty(), "{name} has no expectations");
        let loaded = script::load(&name, &text, &assets);
        if let Some(Expect::Error { code, line, also }) = exp.first() {
            match loaded {
                Ok(_) => failures.push(format!("{name}: loaded, but {code} was expected")),
                Err(f) => {
                    let d = f.diagnostics.iter().find(|d| d.code == code);
                    match d {
                        None => {
                            failures.push(format!("{name}: expected {code}, got:\n{}", f.render()))
                        }
                        Some(d) => {
                            let l = f.sources.line_col(d.primary.0).0;
                            if l != *line {
                                failures
                                    .push(format!("{name}: {code} at line {l}, expected {line}"));
                            }
                            if let Some(m) = also
                                && !d.labels.iter().any(|x| f.sources.line_col(x.0).0 == *m)
                            {
                                failures.push(format!(
                                    "{name}: {code} has no label at line {m}:\n{}",
                                    f.render()
                                ));
                            }
                            // Every diagnostic renders with file:line:column and a caret.
                            let r = f.render();
                            if !r.contains(&format!("{name}:{line}:")) || !r.contains('^') {
                                failures.push(format!(
                                    "{name}: rendering lacks the location or caret:\n{r}"
                                ));
                            }
                        }
                    }
                    checked += 1;
                }
            }
            continue;
        }
        let loaded = match loaded {
            Ok(l) => l,
            Err(e) => {
                failures.push(format!("{name}: did not load:\n{}", e.render()));
                continue;
            }
        };
        let scene = loaded.scene;
        let mut ev = scene::Evaluator::new(scene);
        // Ask for the frames in reverse order: random access must equal a sequential run.
        let mut exp_sorted: Vec<&Expect> = exp.iter().collect();
        exp_sorted.sort_by(|a, b| frame_of(b).total_cmp(&frame_of(a)));
        for e in exp_sorted {
            match e {
                Expect::Value { frame, channel, value } => {
                    let Some(id) = ev.scene().channel(channel) else {
                        failures.push(format!("{name}: no channel {channel}"));
                        continue;
                    };
                    match ev.evaluate(*frame) {
                        Ok(fr) => {
                            let got = fr.value(id);
                            if !close(got, *value) {
                                failures.push(format!(
                                    "{name}: frame {frame}: {channel} = {got}, expected {value}"
                                ));
                            }
                        }
                        Err(err) => failures.push(format!("{name}: frame {frame}: {err}")),
                    }
                }
                Expect::World { frame, object, pos } => {
                    let id = ev.scene().object(object).expect("object");
                    let fr = ev.evaluate(*frame).expect("frame");
                    let p = fr.objects[id.index()].world.transform_point3(geom::DVec3::ZERO);
                    if !(close(p.x, pos[0]) && close(p.y, pos[1]) && close(p.z, pos[2])) {
                        failures.push(format!(
                            "{name}: frame {frame}: world {object} = {p}, expected {pos:?}"
                        ));
                    }
                }
                Expect::Error { .. } => {}
            }
            checked += 1;
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {checked} checks failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn frame_of(e: &Expect) -> f64 {
    match e {
        Expect::Value { frame, .. } | Expect::World { frame, .. } => *frame,
        Expect::Error { .. } => 0.0,
    }
}
