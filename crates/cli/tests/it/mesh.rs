//! `inbetween mesh info|convert`, against closed forms, and bad input.

use std::io::Read;
use std::process::{Command, Stdio};

use geom::Mesh;

use crate::{assert_bad_input, run_in, scratch};

fn info_json(dir: &std::path::Path, file: &str) -> serde_json::Value {
    let out = run_in(dir, &["mesh", "info", file, "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn mesh_info_cube_icosahedron_torus_closed_forms() {
    let d = scratch("info");
    // A cube of side 2 (volume 8, area 24), written by hand with outward faces.
    let cube = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
                f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 1 5 8 4\nf 2 3 7 6\n";
    std::fs::write(d.join("cube.obj"), cube).unwrap();
    let j = info_json(&d, "cube.obj");
    assert_eq!(j["euler_characteristic"], 2);
    assert_eq!(j["genus"], 0);
    assert_eq!(j["closed"], true);
    assert_eq!(j["volume"].as_f64(), Some(8.0));
    assert_eq!(j["area"].as_f64(), Some(24.0));
    // The regular icosahedron inscribed in the unit sphere: V = (5/12)(3+√5)a³ with edge
    // a = 4 / √(10 + 2√5).
    inbetween_io::ply::write(&d.join("ico.ply"), &Mesh::icosphere(1.0, 0), true).unwrap();
    let j = info_json(&d, "ico.ply");
    let s5 = 5f64.sqrt();
    let a = 4.0 / (10.0 + 2.0 * s5).sqrt();
    let v = 5.0 / 12.0 * (3.0 + s5) * a.powi(3);
    assert_eq!(j["euler_characteristic"], 2);
    let got = j["volume"].as_f64().unwrap();
    assert!((got - v).abs() < 1e-14, "{got} vs {v}");
    // A torus: genus 1.
    inbetween_io::stl::write(&d.join("torus.stl"), &Mesh::torus(2.0, 0.5, 32, 16), false).unwrap();
    let j = info_json(&d, "torus.stl");
    assert_eq!(j["genus"], 1);
    assert_eq!(j["euler_characteristic"], 0);
    // Text output names the genus.
    let out = run_in(&d, &["mesh", "info", "torus.stl"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("genus:       1"));
}

#[test]
fn mesh_convert_round_trips_and_writes_no_part_files() {
    let d = scratch("convert");
    inbetween_io::obj::write(&d.join("a.obj"), &Mesh::icosphere(1.5, 2)).unwrap();
    for (out, extra) in
        [("b.ply", None), ("c.ply", Some("--ascii")), ("d.stl", None), ("e.obj", None)]
    {
        let mut args = vec!["-q", "mesh", "convert", "a.obj", out];
        args.extend(extra);
        let o = run_in(&d, &args);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let a = inbetween_io::read_mesh(&d.join("a.obj")).unwrap();
    for f in ["b.ply", "c.ply", "e.obj"] {
        assert_eq!(inbetween_io::read_mesh(&d.join(f)).unwrap(), a, "{f}");
    }
    let stl = inbetween_io::read_mesh(&d.join("d.stl")).unwrap();
    assert_eq!(stl.vertex_count(), a.vertex_count());
    let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(names.iter().all(|n| !n.to_string_lossy().ends_with(".part")), "{names:?}");
}

#[test]
fn mesh_bad_inputs_exit_2_naming_the_file() {
    let d = scratch("bad");
    let good = {
        let mut v = Vec::new();
        inbetween_io::ply::write_to(&mut v, &Mesh::icosphere(1.0, 1), true).unwrap();
        v
    };
    let mut stl = Vec::new();
    inbetween_io::stl::write_to(&mut stl, &Mesh::unit_cube(), true).unwrap();
    let png_magic = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0".to_vec();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("trunc.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2".to_vec(), "at least 3"),
        ("garbage.obj", vec![0x7f, 0x45, 0x4c, 0x46, 2, 1, 1, 0, 0xff, 0xfe], "trunc.obj"),
        ("trunc.ply", good[..good.len() - 10].to_vec(), "truncated"),
        ("garbage.ply", b"\x00\x01garbage".to_vec(), "not a PLY file"),
        ("trunc.stl", stl[..stl.len() - 20].to_vec(), "truncated"),
        ("garbage.stl", b"hello".to_vec(), "not an STL file"),
        ("garbage.glb", b"glTF\x02\0\0\0garbage".to_vec(), "GLB"),
        ("png.obj", png_magic, "not text"),
        ("nan.obj", b"v 0 0 nan\n".to_vec(), "NaN"),
    ];
    for (name, bytes, needle) in cases {
        std::fs::write(d.join(name), &bytes).unwrap();
        let out = run_in(&d, &["mesh", "info", name]);
        let needle = if name == "garbage.obj" { "invalid UTF-8" } else { needle };
        assert_bad_input(&out, name, needle);
        let out = run_in(&d, &["mesh", "convert", name, "out.obj"]);
        assert_bad_input(&out, name, "");
        assert!(!d.join("out.obj").exists() && !d.join("out.obj.part").exists(), "{name}");
    }
    assert_bad_input(&run_in(&d, &["mesh", "info", "missing.obj"]), "missing.obj", "no such file");
    std::fs::create_dir_all(d.join("dir.obj")).unwrap();
    assert_bad_input(&run_in(&d, &["mesh", "info", "dir.obj"]), "dir.obj", "directory");
    assert_bad_input(&run_in(&d, &["mesh", "info", "x.xyz"]), "x.xyz", "unknown mesh format");
    std::fs::write(d.join("ok.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_bad_input(&run_in(&d, &["mesh", "convert", "ok.obj", "out.xyz"]), "out.xyz", "unknown");
    assert_bad_input(
        &run_in(&d, &["mesh", "convert", "ok.obj", "nodir/out.obj"]),
        "nodir/out.obj",
        "directory",
    );
}

#[test]
fn closed_stdout_ends_quietly() {
    let d = scratch("pipe");
    inbetween_io::obj::write(&d.join("a.obj"), &Mesh::unit_cube()).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_inbetween"))
        .args(["mesh", "info", "a.obj"])
        .current_dir(&d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before the output is written
    let status = child.wait().unwrap();
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(status.code(), Some(0), "{err}");
}
