//! `inbetween demo`: a reduced run (two shots, --quick, no ffmpeg on PATH) writes every
//! output, decodable, linked from index.html, and the same bytes twice.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use crate::scratch;

/// Runs the demo into `dir/out` with `extra` arguments and an empty PATH (so the no-ffmpeg
/// path is taken), in quick mode.
fn demo_in(dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args(["-q", "demo", "-o", "out", "--quick"])
        .args(extra)
        .env("PATH", "")
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// The reduced demo (two shots) at a thread count.
fn demo(dir: &Path, threads: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args(["--threads", threads, "demo", "-o", "out", "--quick", "--shots", "ball,morph"])
        .env("PATH", "")
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Decodes a PNG file.
fn decode(path: &Path) -> geom::Raster {
    inbetween_io::image::read(path, &inbetween_io::Limits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file under `dir`, by relative path, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().replace('\\', "/");
                out.insert(rel, std::fs::read(&p).expect("readable"));
            }
        }
    }
    out
}

#[test]
fn quick_demo_writes_linked_decodable_outputs_deterministically() {
    let d1 = scratch("demo1");
    let out = demo(&d1, "1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr: {err}");
    assert!(err.contains("ffmpeg was not found") && err.contains("install"), "{err}");
    let got = files(&d1.join("out"));
    let page = String::from_utf8(got["index.html"].clone()).expect("utf-8");
    for shot in ["ball", "morph"] {
        for f in ["animation.gif", "sheet.png", &format!("{shot}.inb")] {
            let key = format!("{shot}/{f}");
            assert!(got.contains_key(&key), "{key} missing: {:?}", got.keys());
            assert!(page.contains(&key), "index.html does not link {key}");
        }
        // --quick renders every fourth frame: 1, 5, 9, ...
        let pngs: Vec<&String> =
            got.keys().filter(|k| k.starts_with(&format!("{shot}/frame_"))).collect();
        assert_eq!(pngs.len(), 12, "{shot}: {pngs:?}");
        assert!(page.contains(&format!("{shot}/frame_0001.png")));
        for k in pngs.iter().copied().chain([&format!("{shot}/sheet.png")]) {
            let img = decode(&d1.join("out").join(k));
            assert!(img.width() > 0 && img.height() > 0);
        }
        assert!(got[&format!("{shot}/animation.gif")].starts_with(b"GIF89a"));
        assert!(!got.contains_key(&format!("{shot}/animation.mp4")), "no ffmpeg, no MP4");
    }
    // 3D shots get a binary glTF; the 2D morph shot is drawn from its image output.
    assert!(got["ball/scene.glb"].starts_with(b"glTF"));
    assert!(page.contains("ball/scene.glb") && !got.contains_key("morph/scene.glb"));
    // Half size for the 3D shot; the morph frames are the image node's own size.
    let ball = decode(&d1.join("out/ball/frame_0001.png"));
    assert_eq!((ball.width(), ball.height()), (240, 134));
    let morph = decode(&d1.join("out/morph/frame_0001.png"));
    assert_eq!((morph.width(), morph.height()), (320, 240));
    // Same bytes in a second run, with another thread count.
    let d2 = scratch("demo2");
    let out = demo(&d2, "2");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let again = files(&d2.join("out"));
    assert_eq!(got.keys().collect::<Vec<_>>(), again.keys().collect::<Vec<_>>());
    for (k, v) in &got {
        assert!(again[k] == *v, "{k} differs between runs");
    }
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d2);
}

#[test]
fn unknown_shot_is_a_clear_error_and_list_names_them() {
    let d = scratch("demo-bad");
    let out = crate::run_in(&d, &["demo", "--shots", "ball,nope", "-o", "x"]);
    crate::assert_bad_input(&out, "--shots", "nope");
    assert!(!d.join("x").exists(), "nothing written before the error");
    let out = crate::run_in(&d, &["demo", "--list"]);
    let s = String::from_utf8_lossy(&out.stdout);
    for shot in ["ball", "maya", "anima", "deform", "shape", "morph", "face", "egg"] {
        assert!(s.contains(shot), "{s}");
    }
}

/// The repository's `examples/demo` folder.
fn examples() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/demo")
}

#[test]
fn demo_scenes_check_eval_and_render_from_files_like_the_demo() {
    // check and eval load the full node registry (the scenes use pull, blend, lattice, …).
    let d = scratch("demo-files");
    for shot in ["ball", "maya", "anima", "deform", "shape", "morph", "face"] {
        let scene = examples().join(format!("{shot}.inb"));
        let out = crate::run_in(&d, &["check", scene.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(0), "{shot}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let face = examples().join("face.inb");
    let out = crate::run_in(&d, &["eval", face.to_str().unwrap(), "--frames", "30"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("face.smile"));
    // `inbetween render` on the file gives the demo's frame bit for bit (one code path).
    let morph = examples().join("morph.inb");
    let out = crate::run_in(&d, &["render", morph.to_str().unwrap(), "--frames", "5", "-o", "r"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let out = demo_in(&d, &["--shots", "morph"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let a = std::fs::read(d.join("r/frame_0005.png")).unwrap();
    let b = std::fs::read(d.join("out/morph/frame_0005.png")).unwrap();
    assert!(a == b, "render and demo differ");
    let _ = std::fs::remove_dir_all(&d);
}
