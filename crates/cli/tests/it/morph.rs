//! `inbetween morph`: real runs (t = 0 gives A and t = 1 gives B bit for bit), the animation
//! formats, and bad input.

use std::path::Path;

use geom::Raster;

use crate::{assert_bad_input, run_in, scratch};

const W: u32 = 24;
const H: u32 = 16;

/// A smooth test image (8-bit values, so the PNG round trip is exact).
fn picture(phase: u32) -> Raster {
    let mut px = Vec::new();
    for y in 0..H {
        for x in 0..W {
            px.extend_from_slice(&[
                ((x * 10 + phase * 40) % 256) as u8,
                ((y * 15 + phase * 7) % 256) as u8,
                ((x * y + phase * 90) % 256) as u8,
                255,
            ]);
        }
    }
    Raster::from_rgba8(W, H, &px).expect("size")
}

fn setup(d: &Path) {
    inbetween_io::image::write(&d.join("a.png"), &picture(0)).expect("a.png");
    inbetween_io::image::write(&d.join("b.png"), &picture(1)).expect("b.png");
    let lines = r#"{"pairs":[{"src":[[4,4],[18,5]],"dst":[[5,6],[19,4]]},{"src":[[6,12],[6,2]],"dst":[[8,13],[7,3]]}]}"#;
    std::fs::write(d.join("lines.json"), lines).expect("lines");
    let row =
        |y: f64, dy: f64| format!("[[-0.5,{y}],[7.5,{}],[15.5,{}],[23.5,{y}]]", y + dy, y - dy);
    let grid = |dy: f64| {
        format!("[{},{},{},{}]", row(-0.5, 0.0), row(5.0, dy), row(10.0, -dy), row(15.5, 0.0))
    };
    let mesh = format!(r#"{{"src_mesh":{},"dst_mesh":{}}}"#, grid(0.0), grid(1.5));
    std::fs::write(d.join("mesh.json"), mesh).expect("mesh");
}

fn rgba8(path: &Path) -> Vec<u8> {
    inbetween_io::image::read(path, &inbetween_io::Limits::DEFAULT)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn line_and_mesh_sequences_start_at_a_and_end_at_b() {
    let d = scratch("morph-seq");
    setup(&d);
    let (a, b) = (picture(0).to_rgba8(), picture(1).to_rgba8());
    for (flag, spec) in [("--lines", "lines.json"), ("--mesh", "mesh.json")] {
        let out_dir = format!("out{flag}");
        let out =
            run_in(&d, &["morph", "a.png", "b.png", flag, spec, "--frames", "5", "-o", &out_dir]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let o = d.join(&out_dir);
        assert_eq!(rgba8(&o.join("frame_0001.png")), a, "{flag}: t = 0 is A");
        assert_eq!(rgba8(&o.join("frame_0005.png")), b, "{flag}: t = 1 is B");
        let mid = rgba8(&o.join("frame_0003.png"));
        assert_ne!(mid, a);
        assert_ne!(mid, b);
        assert!(!o.join("frame_0006.png").exists());
    }
}

#[test]
fn single_frames_at_the_ends_are_a_and_b() {
    let d = scratch("morph-single");
    setup(&d);
    for (t, want) in [("0", picture(0)), ("1", picture(1))] {
        let out = run_in(
            &d,
            &["morph", "a.png", "b.png", "--mesh", "mesh.json", "--t", t, "-o", "one.png"],
        );
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(rgba8(&d.join("one.png")), want.to_rgba8(), "t = {t}");
    }
}

#[test]
fn animation_formats() {
    let d = scratch("morph-anim");
    setup(&d);
    let mut formats = "gif,apng".to_string();
    let ffmpeg = export::find_ffmpeg().is_some();
    if ffmpeg {
        formats += ",mp4";
    }
    let out = run_in(
        &d,
        &[
            "morph",
            "a.png",
            "b.png",
            "--lines",
            "lines.json",
            "--frames",
            "4",
            "--format",
            &formats,
            "--fps",
            "12",
            "-o",
            "anim",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let o = d.join("anim");
    assert!(!o.join("frame_0001.png").exists(), "png not requested");
    let gif = std::fs::read(o.join("morph.gif")).expect("gif");
    assert_eq!(&gif[..6], b"GIF89a");
    assert_eq!(u16::from_le_bytes([gif[6], gif[7]]) as u32, W);
    // 4 frames: 4 image descriptors after the graphic control extensions (delay 1/12 s ≈ 8 cs)
    assert_eq!(gif.windows(3).filter(|w| w == &[0x21, 0xF9, 0x04]).count(), 4);
    let apng = std::fs::read(o.join("morph.apng.png")).expect("apng");
    assert_eq!(&apng[..8], b"\x89PNG\r\n\x1a\n");
    let actl = apng.windows(4).position(|w| w == b"acTL").expect("animated PNG");
    assert_eq!(u32::from_be_bytes(apng[actl + 4..actl + 8].try_into().unwrap()), 4, "frames");
    // the first APNG frame is the default image: decoding it as a PNG gives A exactly
    assert_eq!(rgba8(&o.join("morph.apng.png")), picture(0).to_rgba8());
    if ffmpeg {
        let mp4 = std::fs::read(o.join("morph.mp4")).expect("mp4");
        assert_eq!(&mp4[4..8], b"ftyp");
    }
}

#[test]
fn mp4_without_ffmpeg_is_a_clear_error() {
    let d = scratch("morph-noffmpeg");
    setup(&d);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args([
            "morph",
            "a.png",
            "b.png",
            "--lines",
            "lines.json",
            "--frames",
            "3",
            "--format",
            "png,mp4",
            "-o",
            "out",
        ])
        .current_dir(&d)
        .env("PATH", "")
        .output()
        .expect("runs");
    assert_bad_input(&out, "--format mp4", "ffmpeg");
    assert!(String::from_utf8_lossy(&out.stderr).contains("apt-get install ffmpeg"));
    assert!(!d.join("out").exists(), "nothing written");
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let d = scratch("morph-bad");
    setup(&d);
    std::fs::write(d.join("bad.json"), r#"{"pairs":[{"src":[[4,4],[18,5]]}]}"#).unwrap();
    let out = run_in(
        &d,
        &["morph", "a.png", "b.png", "--lines", "bad.json", "--t", "0.5", "-o", "x.png"],
    );
    assert_bad_input(&out, "bad.json", "dst");
    assert!(!d.join("x.png").exists());
    // B of another size without --fit
    let small = Raster::from_rgba8(8, 8, &[200; 8 * 8 * 4]).unwrap();
    inbetween_io::image::write(&d.join("small.png"), &small).unwrap();
    let out = run_in(
        &d,
        &["morph", "a.png", "small.png", "--lines", "lines.json", "--t", "0.5", "-o", "x.png"],
    );
    assert_bad_input(&out, "small.png", "8×8");
    assert!(!d.join("x.png").exists());
    // a missing image
    let out = run_in(
        &d,
        &["morph", "a.png", "nope.png", "--lines", "lines.json", "--t", "0.5", "-o", "x.png"],
    );
    assert_bad_input(&out, "nope.png", "");
    // animations need a sequence
    let out = run_in(
        &d,
        &[
            "morph",
            "a.png",
            "b.png",
            "--lines",
            "lines.json",
            "--t",
            "0.5",
            "--format",
            "gif",
            "-o",
            "x.gif",
        ],
    );
    assert_bad_input(&out, "--format", "--frames");
    assert!(!d.join("x.png").exists() && !d.join("x.gif").exists());
}
