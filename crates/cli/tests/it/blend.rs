//! `inbetween blend`: weights 0 give the base, weight 1 the target, errors name the file.

use geom::{DVec3, Mesh};

use crate::{assert_bad_input, run_in, scratch};

#[test]
fn blend_frames_follow_the_weights() {
    let d = scratch("blend");
    let base = Mesh::icosphere(1.0, 2);
    let mut smile = base.clone();
    for p in &mut smile.positions {
        if p.y > 0.0 {
            p.x *= 1.25;
        }
    }
    let mut fix = base.clone();
    fix.positions.iter_mut().for_each(|p| *p += DVec3::Z * 0.1);
    inbetween_io::obj::write(&d.join("base.obj"), &base).unwrap();
    inbetween_io::obj::write(&d.join("smile.obj"), &smile).unwrap();
    inbetween_io::obj::write(&d.join("fix.obj"), &fix).unwrap();
    std::fs::write(
        d.join("w.json"),
        r#"{"frames": "1-3", "weights": {"smile": [[1, 0], [3, 1]]}}"#,
    )
    .unwrap();
    let out = run_in(
        &d,
        &[
            "-q",
            "blend",
            "base.obj",
            "--target",
            "smile=smile.obj",
            "--corrective",
            "fix=fix.obj:smile*smile",
            "--weights",
            "w.json",
            "-o",
            "out",
            "--format",
            "obj,glb",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let f1 = inbetween_io::read_mesh(&d.join("out/frame_0001.obj")).unwrap();
    assert_eq!(f1, base, "weight 0 gives the base exactly");
    let f3 = inbetween_io::read_mesh(&d.join("out/frame_0003.obj")).unwrap();
    for (a, s) in f3.positions.iter().zip(&smile.positions) {
        // smile at 1, and the corrective at 1·1.
        let e = *s + DVec3::Z * 0.1;
        assert!((*a - e).length() < 1e-12, "{a} vs {e}");
    }
    let f2 = inbetween_io::read_mesh(&d.join("out/frame_0002.obj")).unwrap();
    let i = base.positions.iter().position(|p| p.y > 0.5).unwrap();
    let e =
        base.positions[i] + 0.5 * (smile.positions[i] - base.positions[i]) + 0.25 * DVec3::Z * 0.1;
    assert!((f2.positions[i] - e).length() < 1e-12);
    assert!(d.join("out/blend.glb").exists());
}

#[test]
fn blend_bad_inputs() {
    let d = scratch("blend-bad");
    let base = Mesh::icosphere(1.0, 1);
    inbetween_io::obj::write(&d.join("base.obj"), &base).unwrap();
    let other = Mesh::icosphere(1.0, 2);
    inbetween_io::obj::write(&d.join("other.obj"), &other).unwrap();
    std::fs::write(d.join("w.json"), r#"{"weights": {"a": 1}}"#).unwrap();
    let o = run_in(
        &d,
        &["blend", "base.obj", "--target", "a=other.obj", "--weights", "w.json", "-o", "out"],
    );
    assert_bad_input(&o, "other.obj", "vertices");
    std::fs::write(d.join("w2.json"), r#"{"weights": {"nose": 1}}"#).unwrap();
    inbetween_io::obj::write(&d.join("a.obj"), &base).unwrap();
    let o = run_in(
        &d,
        &["blend", "base.obj", "--target", "a=a.obj", "--weights", "w2.json", "-o", "out"],
    );
    assert_bad_input(&o, "w2.json", "nose");
    std::fs::write(d.join("w3.json"), r#"{"weights": {"a": [[1, 0], [1, 1]]}}"#).unwrap();
    let o = run_in(
        &d,
        &["blend", "base.obj", "--target", "a=a.obj", "--weights", "w3.json", "-o", "out"],
    );
    assert_bad_input(&o, "w3.json", "weights.a");
    std::fs::write(d.join("w4.json"), "{\"weights\": ").unwrap();
    let o = run_in(
        &d,
        &["blend", "base.obj", "--target", "a=a.obj", "--weights", "w4.json", "-o", "out"],
    );
    assert_bad_input(&o, "w4.json", "invalid JSON");
}
