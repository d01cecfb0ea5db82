//! Interruptions and determinism of `inbetween render` (issues 5 and 11): SIGINT/SIGTERM in the
//! middle of a render leave only complete frames and exit 130 with a summary; `--no-overwrite`
//! resumes; the result is byte-identical to an uninterrupted run, to a run on other thread
//! counts, and to the union of farm shards.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::scratch;

const SCENE: &str = "\
frames 1 to 60
image 160 120
node s = icosphere(radius: 1, detail: 4)
node t = torus()
object ball { geometry s }
object ring { geometry t }
key ball.tx -2 at 1, 2 at 60 interp smooth
key ball.ry 0 at 1, 360 at 60
ring.rx = frame * 3
ring.ty = sin(frame / 5)
";

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_inbetween"))
}

/// The frame files of a folder, sorted, with their bytes.
fn frames(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("frame_")))
        .map(|p| {
            (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

fn render(dir: &Path, out: &str, extra: &[&str]) {
    let o = bin()
        .args(["-q", "render", "scene.inb", "-o", out])
        .args(extra)
        .current_dir(dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// Starts a render, waits until `min_frames` frames exist, sends `signal`, and checks the
/// interrupted state; returns how many frames were complete.
fn interrupt(dir: &Path, out: &str, signal: &str, min_frames: usize) -> usize {
    let child = bin()
        .args(["render", "scene.inb", "-o", out, "--threads", "1"])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out_dir = dir.join(out);
    let start = Instant::now();
    loop {
        let n = std::fs::read_dir(&out_dir).map(|d| d.count()).unwrap_or(0);
        if n >= min_frames {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the render never got going");
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    let k = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{signal}: {err}");
    assert!(err.contains("frames written") && err.contains("--no-overwrite"), "summary: {err}");
    let present = frames(&out_dir);
    assert!(present.len() < 60, "the render finished before the signal; make the scene heavier");
    for (name, bytes) in &present {
        assert!(!name.ends_with(".part"), "a partial file was left: {name}");
        let img =
            inbetween_io::image::decode(Path::new(name), bytes, &inbetween_io::Limits::DEFAULT);
        assert!(img.is_ok_and(|i| i.width() == 160 && i.height() == 120), "{name} is incomplete");
    }
    let parts: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
        .collect();
    assert!(parts.is_empty(), "left .part files: {parts:?}");
    present.len()
}

#[cfg(unix)]
#[test]
fn interrupted_render_resumes_to_identical_frames() {
    let d = scratch("interrupt");
    std::fs::write(d.join("scene.inb"), SCENE).unwrap();
    render(&d, "full", &[]);
    let full = frames(&d.join("full"));
    assert_eq!(full.len(), 60);

    for (signal, out) in [("-INT", "int"), ("-TERM", "term")] {
        let had = interrupt(&d, out, signal, 3);
        assert!(had >= 1);
        // Resume: only the missing frames are rendered; the result equals the clean run.
        render(&d, out, &["--no-overwrite"]);
        assert_eq!(frames(&d.join(out)), full, "{signal}: resumed frames differ");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn frames_are_identical_for_any_thread_count_and_shard_split() {
    let d = scratch("determinism");
    std::fs::write(d.join("scene.inb"), SCENE.replace("frames 1 to 60", "frames 1 to 12")).unwrap();
    render(&d, "t1", &["--threads", "1"]);
    render(&d, "t2", &["--threads", "2"]);
    render(&d, "t3", &["--threads", "3"]);
    render(&d, "shards", &["--shard", "1/2", "--threads", "2"]);
    let half = frames(&d.join("shards")).len();
    assert_eq!(half, 6, "shard 1/2 renders the first half");
    render(&d, "shards", &["--shard", "2/2", "--threads", "1"]);
    let one = frames(&d.join("t1"));
    assert_eq!(one.len(), 12);
    assert_eq!(frames(&d.join("t2")), one, "--threads 2 differs from --threads 1");
    assert_eq!(frames(&d.join("t3")), one, "--threads 3 differs from --threads 1");
    assert_eq!(frames(&d.join("shards")), one, "shards 1/2 + 2/2 differ from one run");
    let _ = std::fs::remove_dir_all(&d);
}
