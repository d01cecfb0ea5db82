//! Development probe: sphere-map certification and timing on OBJ files.
//!
//! `cargo run --release -p inbetween-shape --example shape_probe -- a.obj [b.obj ...]`

use std::time::Instant;

use geom::{DVec3, Mesh};
use shape::{SphereMap, SphereMapOptions};

fn read_obj(path: &str) -> Mesh {
    let text = std::fs::read_to_string(path).expect("readable OBJ");
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|s| s.parse().expect("number")).collect();
                v.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| s.split('/').next().unwrap().parse::<u32>().expect("index") - 1)
                    .collect();
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Mesh::from_triangles(v, &f).expect("valid mesh")
}

fn main() {
    for path in std::env::args().skip(1) {
        let m = read_obj(&path);
        let t = Instant::now();
        let r = SphereMap::new(&m, SphereMapOptions::DEFAULT.with_central(false));
        let dt = t.elapsed().as_secs_f64();
        match r {
            Ok(s) => println!("{path}: F={} certified {:?} in {dt:.3}s", m.face_count(), s.method),
            Err(e) => println!("{path}: F={} FAILED in {dt:.3}s: {e}", m.face_count()),
        }
    }
}
