//! Development probe: sphere-map certification and timing on OBJ files.
//!
//! `cargo run --release -p inbetween-shape --example shape_probe -- a.obj [b.obj ...]`

use std::time::Instant;

use geom::{DVec3, Mesh};
use shape::{SphereMap, SphereMapOptions};

#[path = "common/obj.rs"]
mod obj;
use obj::{read_obj, write_obj};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("merge") {
        let (a, mut b) = (read_obj(&args[1]), read_obj(&args[2]));
        if std::env::var_os("ROTATE_B").is_some() {
            let q = geom::DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.9);
            b = Mesh::from_triangles(b.positions.iter().map(|p| q * *p).collect(), &b.triangles())
                .unwrap();
        }
        let t = Instant::now();
        let sa = SphereMap::new(&a, SphereMapOptions::DEFAULT).unwrap();
        let sb = SphereMap::new(&b, SphereMapOptions::DEFAULT).unwrap();
        let t1 = t.elapsed().as_secs_f64();
        let m = shape::merge(&a, &sa, &b, &sb).unwrap();
        let t2 = t.elapsed().as_secs_f64();
        println!(
            "maps {:?} {:?} {t1:.3}s; merge {:.3}s: V={} F={} crossings={}",
            sa.method,
            sb.method,
            t2 - t1,
            m.positions_a.len(),
            m.triangles.len(),
            m.crossings
        );
        if let Some(dir) = args.get(3) {
            let frames: usize = args.get(4).map_or(11, |s| s.parse().unwrap());
            std::fs::create_dir_all(dir).unwrap();
            for i in 0..frames {
                let t = i as f64 / (frames - 1) as f64;
                write_obj(&format!("{dir}/frame_{:04}.obj", i + 1), &m.lerp(t), &m.triangles);
            }
        }
        return;
    }
    if args.first().map(String::as_str) == Some("dumbbell") {
        // `dumbbell OUT LEVEL PINCH`: the pinched, stretched icosphere of the recursive tests.
        let level: u32 = args[2].parse().unwrap();
        let pinch: f64 = args[3].parse().unwrap();
        let s = Mesh::icosphere(1.0, level);
        let p: Vec<DVec3> = s
            .positions
            .iter()
            .map(|p| {
                let r = 1.0 - pinch * (-(p.y / 0.35).powi(2)).exp();
                DVec3::new(p.x * r, 2.0 * p.y, p.z * r)
            })
            .collect();
        write_obj(&args[1], &p, &s.triangles());
        return;
    }
    if args.first().map(String::as_str) == Some("recursive") {
        let (a, b) = (read_obj(&args[1]), read_obj(&args[2]));
        let t = Instant::now();
        let m = shape::recursive_subdivision(&a, &b, &[]).unwrap();
        let count =
            |f: fn(&shape::Provenance) -> bool| m.provenance.iter().filter(|p| f(p)).count();
        println!(
            "recursive {:.3}s: V={} F={} bound={} (both {}, A {}, B {}, inserted {})",
            t.elapsed().as_secs_f64(),
            m.positions_a.len(),
            m.triangles.len(),
            2 * a.vertex_count().max(b.vertex_count()),
            count(|p| matches!(p, shape::Provenance::Both(..))),
            count(|p| matches!(p, shape::Provenance::A(..))),
            count(|p| matches!(p, shape::Provenance::B(..))),
            count(|p| matches!(p, shape::Provenance::Inserted)),
        );
        if let Some(dir) = args.get(3) {
            let frames: usize = args.get(4).map_or(3, |s| s.parse().unwrap());
            std::fs::create_dir_all(dir).unwrap();
            for i in 0..frames {
                let t = i as f64 / (frames - 1) as f64;
                write_obj(&format!("{dir}/frame_{:04}.obj", i + 1), &m.lerp(t), &m.triangles);
            }
        }
        return;
    }
    for path in args {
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
