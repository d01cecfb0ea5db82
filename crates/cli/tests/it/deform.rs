//! `inbetween deform`: real runs checked against closed forms, glTF outputs, sequences, and
//! bad input.

use std::path::Path;

use crate::{assert_bad_input, run_in, scratch};

/// A column of 3 × 21 vertices around the z axis (z from −1 to 1), as triangles.
fn column_obj() -> (String, Vec<[f64; 3]>) {
    let mut v = Vec::new();
    for i in 0..21 {
        let z = -1.0 + i as f64 * 0.1;
        for k in 0..3 {
            let a = k as f64 * 2.1 + i as f64 * 0.05;
            v.push([0.3 * a.cos() + 0.01, 0.25 * a.sin() + 0.02, z]);
        }
    }
    let mut s = String::new();
    for p in &v {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for i in 0..20 {
        for k in 0..3 {
            let (a, b) = (3 * i + k + 1, 3 * i + (k + 1) % 3 + 1);
            s += &format!("f {a} {b} {}\n", b + 3);
            s += &format!("f {a} {} {}\n", b + 3, a + 3);
        }
    }
    (s, v)
}

fn obj_vertices(path: &Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(path).expect("output OBJ");
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let n: Vec<f64> = l.split_whitespace().map(|t| t.parse().expect("number")).collect();
            [n[0], n[1], n[2]]
        })
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).expect("write input");
}

#[test]
fn twist_of_zero_writes_the_input_numbers() {
    let d = scratch("deform-identity");
    let (obj, verts) = column_obj();
    write(&d, "in.obj", &obj);
    write(
        &d,
        "s.json",
        r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":0,"axis":"Z"}]}"#,
    );
    let out = run_in(&d, &["deform", "in.obj", "--spec", "s.json", "-o", "out.obj"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let got = obj_vertices(&d.join("out.obj"));
    assert_eq!(got, verts, "twist 0 must be the identity, bit for bit");
}

#[test]
fn twist_matches_the_closed_form() {
    // Blender's twist about Z over the full extent: θ = k·z with k = angle / (z_max − z_min).
    let d = scratch("deform-twist");
    let (obj, verts) = column_obj();
    write(&d, "in.obj", &obj);
    write(
        &d,
        "s.json",
        r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":90,"axis":"Z"}]}"#,
    );
    let out = run_in(&d, &["deform", "in.obj", "--spec", "s.json", "-o", "out.obj"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let got = obj_vertices(&d.join("out.obj"));
    assert_eq!(got.len(), verts.len());
    let k = std::f64::consts::FRAC_PI_2 / 2.0;
    for (g, p) in got.iter().zip(&verts) {
        let (s, c) = (k * p[2]).sin_cos();
        let e = [p[0] * c - p[1] * s, p[0] * s + p[1] * c, p[2]];
        for a in 0..3 {
            assert!((g[a] - e[a]).abs() < 1e-14, "{g:?} vs {e:?}");
        }
    }
}

/// The POSITION values of the first primitive of a glTF JSON root and its binary buffer.
fn gltf_positions(root: &serde_json::Value, bin: &[u8]) -> Vec<[f32; 3]> {
    let acc = &root["accessors"][root["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("POSITION") as usize];
    assert_eq!(acc["componentType"], 5126, "float positions");
    let view = &root["bufferViews"][acc["bufferView"].as_u64().expect("view") as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = view["byteStride"].as_u64().unwrap_or(12) as usize;
    let f = |o: usize| f32::from_le_bytes([bin[o], bin[o + 1], bin[o + 2], bin[o + 3]]);
    (0..acc["count"].as_u64().expect("count") as usize)
        .map(|i| {
            let o = start + i * stride;
            [f(o), f(o + 4), f(o + 8)]
        })
        .collect()
}

#[test]
fn glb_and_gltf_outputs_hold_the_deformed_positions() {
    let d = scratch("deform-gltf");
    let (obj, verts) = column_obj();
    write(&d, "in.obj", &obj);
    write(
        &d,
        "s.json",
        r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":0,"axis":"Z"}]}"#,
    );
    let expected: Vec<[f32; 3]> =
        verts.iter().map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
    let out = run_in(&d, &["deform", "in.obj", "--spec", "s.json", "-o", "out.glb"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let glb = std::fs::read(d.join("out.glb")).expect("glb");
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(glb[4..8].try_into().unwrap()), 2);
    let jlen = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let root: serde_json::Value = serde_json::from_slice(&glb[20..20 + jlen]).expect("json");
    let bin = &glb[20 + jlen + 8..];
    assert_eq!(gltf_positions(&root, bin), expected);

    let out = run_in(&d, &["deform", "in.obj", "--spec", "s.json", "-o", "out.gltf"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let root: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("out.gltf")).expect("gltf")).expect("json");
    let uri = root["buffers"][0]["uri"].as_str().expect("uri");
    let b64 = uri.strip_prefix("data:application/octet-stream;base64,").expect("data uri");
    assert_eq!(gltf_positions(&root, &unbase64(b64)), expected);
    // and the GLB reads back as an input mesh
    let out = run_in(&d, &["deform", "out.glb", "--spec", "s.json", "-o", "back.obj"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let back = obj_vertices(&d.join("back.obj"));
    assert_eq!(back.len(), verts.len());
    for (b, e) in back.iter().zip(&expected) {
        assert_eq!([b[0] as f32, b[1] as f32, b[2] as f32], *e);
    }
}

fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    } as u32;
    let mut out = Vec::new();
    for ch in s.as_bytes().chunks(4) {
        let n = ch.iter().take_while(|c| **c != b'=').count();
        let mut v = 0u32;
        for (i, c) in ch.iter().enumerate() {
            v |= if i < n { val(*c) } else { 0 } << (18 - 6 * i);
        }
        out.extend_from_slice(&v.to_be_bytes()[1..n]);
    }
    out
}

#[test]
fn keyed_frames_write_a_sequence() {
    let d = scratch("deform-frames");
    let (obj, verts) = column_obj();
    write(&d, "in.obj", &obj);
    write(
        &d,
        "s.json",
        r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":0,"axis":"Z","animate":{"angle":[[1,0],[3,90]]}}]}"#,
    );
    let out = run_in(
        &d,
        &["deform", "in.obj", "--spec", "s.json", "-o", "seq/f_####.obj", "--frames", "1-3"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(obj_vertices(&d.join("seq/f_0001.obj")), verts, "frame 1: angle 0");
    // frame 2: 45°, frame 3: 90° (linear keys)
    for (f, deg) in [(2, 45.0f64), (3, 90.0)] {
        let got = obj_vertices(&d.join(format!("seq/f_{f:04}.obj")));
        let k = deg.to_radians() / 2.0;
        for (g, p) in got.iter().zip(&verts) {
            let (s, c) = (k * p[2]).sin_cos();
            assert!((g[0] - (p[0] * c - p[1] * s)).abs() < 1e-12, "frame {f}");
            assert!((g[1] - (p[0] * s + p[1] * c)).abs() < 1e-12, "frame {f}");
        }
    }
}

#[test]
fn bad_input_exits_2_names_the_field_and_writes_nothing() {
    let d = scratch("deform-bad");
    let (obj, _) = column_obj();
    write(&d, "in.obj", &obj);
    let cases = [
        (r#"{"stages":[{"type":"lattice","resolution":[3,0,2]}]}"#, "stages[0].resolution[1]"),
        (
            r#"{"stages":[{"type":"lattice","origin":[0,0,0],"size":[1,0,1],"resolution":[2,2,2]}]}"#,
            "stages[0].size[1]",
        ),
        (
            r#"{"stages":[{"type":"pull","seeds":[3,999],"move":[0,0,1],"radius":1}]}"#,
            "stages[0].seeds[1]",
        ),
        (r#"{"stages":[{"type":"simple_deform","mode":"twist"}]}"#, "stages[0].angle"),
        (r#"{"stages":[{"type":"pull","seeds":[0],"move":[0,0,NaN],"radius":1}]}"#, "invalid JSON"),
    ];
    for (spec, needle) in cases {
        write(&d, "bad.json", spec);
        let out = run_in(&d, &["deform", "in.obj", "--spec", "bad.json", "-o", "out.obj"]);
        assert_bad_input(&out, "bad.json", needle);
        assert!(!d.join("out.obj").exists(), "no output for {spec}");
    }
    write(
        &d,
        "ok.json",
        r#"{"stages":[{"type":"simple_deform","mode":"twist","angle":0,"axis":"Z"}]}"#,
    );
    let out = run_in(&d, &["deform", "missing.obj", "--spec", "ok.json", "-o", "out.obj"]);
    assert_bad_input(&out, "missing.obj", "");
    let out = run_in(&d, &["deform", "in.obj", "--spec", "ok.json", "-o", "out.xyz"]);
    assert_bad_input(&out, "out.xyz", "unknown mesh format");
    assert!(!d.join("out.obj").exists() && !d.join("out.xyz").exists());
}
