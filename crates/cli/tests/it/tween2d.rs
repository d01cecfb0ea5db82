//! `inbetween tween2d`: the built-in example, a keys file, SVG keys, bad input.

use crate::{assert_bad_input, run_in, scratch};

#[test]
fn tween2d_example_writes_every_output() {
    let d = scratch("tween2d-example");
    let out = run_in(&d, &["tween2d", "--example", "egg-splat", "--frames", "6", "-o", "out"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let o = d.join("out");
    for i in 1..=6 {
        let svg = std::fs::read_to_string(o.join(format!("frame_{i:04}.svg"))).expect("svg frame");
        assert!(svg.starts_with("<svg") && svg.contains("<path d=\"M"), "{svg}");
        let png = std::fs::read(o.join(format!("frame_{i:04}.png"))).expect("png frame");
        assert_eq!(&png[1..4], b"PNG");
    }
    assert!(!o.join("frame_0007.svg").exists());
    for name in ["onion_skin.png", "animation.apng.png"] {
        assert_eq!(&std::fs::read(o.join(name)).expect(name)[1..4], b"PNG", "{name}");
    }
    assert_eq!(&std::fs::read(o.join("animation.gif")).expect("gif")[..3], b"GIF");
    // No .part files left behind.
    assert!(
        std::fs::read_dir(&o).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".part"))
    );
}

#[test]
fn tween2d_keys_file_and_svg_keys() {
    let d = scratch("tween2d-files");
    std::fs::write(
        d.join("keys.json"),
        r#"{"keys": [{"frame": 1, "curves": [{"points": [[0, 0], [10, 0]]}]},
                     {"frame": 5, "svg": "k2.svg"}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("k2.svg"),
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 320 240"><path d="M0 230 H10"/></svg>"#,
    )
    .unwrap();
    let out = run_in(&d, &["tween2d", "keys.json", "--format", "svg", "-o", "out"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    // Frames 1–5 (every whole frame of the keys); frame 3 is halfway: y = 5 → SVG y = 235.
    let mid = std::fs::read_to_string(d.join("out/frame_0003.svg")).unwrap();
    assert!(mid.contains("d=\"M0 235 L10 235\""), "{mid}");
    assert!(!d.join("out/frame_0003.png").exists());
    let out = run_in(
        &d,
        &["tween2d", "k2.svg", "k2.svg", "--format", "svg", "--frames", "1-13x6", "-o", "o2"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(d.join("o2/frame_0007.svg").exists() && d.join("o2/frame_0013.svg").exists());
}

#[test]
fn tween2d_bad_input_exits_2_without_output() {
    let d = scratch("tween2d-bad");
    std::fs::write(
        d.join("bad.json"),
        r#"{"keys": [{"frame": 1, "curves": [{"points": [[0, 0], [1, 0], [1, 1]], "closed": true}]},
                     {"frame": 9, "curves": [{"points": [[0, 0], [1, 0], [1, 1]]}]}]}"#,
    )
    .unwrap();
    let out = run_in(&d, &["tween2d", "bad.json", "-o", "out"]);
    assert_bad_input(&out, "bad.json", "curve 0 is closed in key 0 but open in key 1");
    assert!(!d.join("out").exists(), "no output folder on bad input");
    std::fs::write(
        d.join("pin.json"),
        r#"{"keys": [{"frame": 1, "curves": [{"points": [[0, 0], [1, 0]]}]},
                     {"frame": 9, "curves": [{"points": [[0, 1], [1, 1]]}]}],
            "correspondence": [{"curve": 0, "pins": [[0, 9]]}]}"#,
    )
    .unwrap();
    let out = run_in(&d, &["tween2d", "pin.json", "-o", "out"]);
    assert_bad_input(&out, "pin.json", "pin 0: index 9 at key 1 is out of range");
    std::fs::write(
        d.join("path.json"),
        r#"{"keys": [{"frame": 1, "curves": [{"points": [[0, 0], [1, 0], [2, 0]]}]},
                     {"frame": 9, "curves": [{"points": [[0, 1], [1, 1], [2, 1]]}]}],
            "correspondence": [{"curve": 0, "pins": [[1, 1]]}],
            "constraints": [{"curve": 0, "pin": 0, "keys": [0, 1], "path": [[5, 5], [1, 1]]}]}"#,
    )
    .unwrap();
    let out = run_in(&d, &["tween2d", "path.json", "-o", "out"]);
    assert_bad_input(&out, "path.json", "constraint 0: the path does not start on the curve");
    std::fs::write(d.join("syntax.json"), "{\"keys\": [}").unwrap();
    let out = run_in(&d, &["tween2d", "syntax.json", "-o", "out"]);
    assert_bad_input(&out, "syntax.json", "line 1");
    let out = run_in(&d, &["tween2d", "--example", "nope", "-o", "out"]);
    assert_bad_input(&out, "nope", "no such example");
    assert!(!d.join("out").exists());
}

#[test]
fn tween2d_shipped_layered_svg_example() {
    let d = scratch("tween2d-hop");
    let ex = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/tween2d");
    for input in ["hop.json", "hop_layers.svg"] {
        let p = ex.join(input);
        let out =
            run_in(&d, &["tween2d", p.to_str().unwrap(), "--format", "svg,sheet", "-o", input]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        // Layers "frame 1", "frame 12", "frame 24": frames 1 to 24.
        assert!(d.join(input).join("frame_0024.svg").exists());
        assert!(!d.join(input).join("frame_0025.svg").exists());
        assert!(d.join(input).join("onion_skin.png").exists());
    }
}
