//! Development probe of the sphere merge: timing, size and end quality of a merge.
//!
//! `cargo run --release -p inbetween-shape --example merge_probe -- A.obj B.obj [OUT [FRAMES]]`
//!
//! Environment: `ROTATE_B=1` rotates B by a fixed rotation first; `LANDMARKS=i:j,i:j,...`
//! aligns B and fixes landmark pairs; `TUTTE=1` skips central projection. Prints the
//! triangles' smallest angle and area (relative to the diagonal squared) at both ends, and how
//! many triangles have an angle below 1° or an area below 1e-14 · diagonal².

use std::time::Instant;

use geom::{DVec3, Mesh};
use shape::{SphereMap, SphereMapOptions};

#[path = "common/obj.rs"]
mod obj;
use obj::{read_obj, write_obj};

/// (smallest angle in degrees, smallest area / diag², triangles below 1°, below 1e-14 diag²).
fn quality(p: &[DVec3], tris: &[[u32; 3]]) -> (f64, f64, usize, usize) {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for q in p {
        lo = lo.min(*q);
        hi = hi.max(*q);
    }
    let d2 = (hi - lo).length_squared();
    let (mut amin, mut smin, mut below, mut degen) = (f64::INFINITY, f64::INFINITY, 0, 0);
    for t in tris {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let area = 0.5 * (b - a).cross(c - a).length() / d2;
        let ang = |x: DVec3, y: DVec3, z: DVec3| (y - x).angle_between(z - x).to_degrees();
        let m = ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b));
        amin = amin.min(m);
        smin = smin.min(area);
        below += usize::from(m < 1.0);
        degen += usize::from(area <= 1e-14);
    }
    (amin, smin, below, degen)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (a, mut b) = (read_obj(&args[0]), read_obj(&args[1]));
    if std::env::var_os("ROTATE_B").is_some() {
        let q = geom::DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.9);
        b = Mesh::from_triangles(b.positions.iter().map(|p| q * *p).collect(), &b.triangles())
            .unwrap();
    }
    let landmarks: Vec<(u32, u32)> = std::env::var("LANDMARKS")
        .ok()
        .map(|s| {
            s.split(',')
                .map(|p| {
                    let (i, j) = p.split_once(':').expect("i:j");
                    (i.parse().unwrap(), j.parse().unwrap())
                })
                .collect()
        })
        .unwrap_or_default();
    let options = SphereMapOptions::DEFAULT.with_central(std::env::var_os("TUTTE").is_none());
    let t = Instant::now();
    let sa = SphereMap::new(&a, options).unwrap();
    let sb = if landmarks.is_empty() {
        SphereMap::new(&b, options).unwrap()
    } else {
        let fit = shape::affine_alignment(&a, &b, &landmarks);
        let b_aligned = fit.mesh(&b);
        let sb = SphereMap::new(&b_aligned, options).unwrap();
        match shape::align_sphere_map(&sa, &a, &sb, &b_aligned.positions, &landmarks) {
            Ok(s) => s,
            Err(e) => {
                println!("landmarks FAILED after {:.3}s: {e}", t.elapsed().as_secs_f64());
                std::process::exit(1);
            }
        }
    };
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
    for (name, p) in [("A", &m.positions_a), ("B", &m.positions_b)] {
        let (amin, smin, below, degen) = quality(p, &m.triangles);
        println!(
            "end {name}: min angle {amin:.3e}°, min area {smin:.3e}·diag², {below} below 1°, {degen} below 1e-14"
        );
    }
    if std::env::var_os("WORST").is_some() {
        for (name, p) in [("A", &m.positions_a), ("B", &m.positions_b)] {
            let ang = |t: &[u32; 3], p: &[DVec3]| {
                let [a, b, c] = t.map(|i| p[i as usize]);
                let f = |x: DVec3, y: DVec3, z: DVec3| (y - x).angle_between(z - x).to_degrees();
                f(a, b, c).min(f(b, c, a)).min(f(c, a, b))
            };
            let mut idx: Vec<usize> = (0..m.triangles.len()).collect();
            idx.sort_by(|&x, &y| ang(&m.triangles[x], p).total_cmp(&ang(&m.triangles[y], p)));
            for &f in idx.iter().take(6) {
                let t = m.triangles[f];
                println!(
                    "worst on {name}: {:.2e}° (other end {:.2e}°) {:?}",
                    ang(&t, p),
                    ang(&t, if name == "A" { &m.positions_b } else { &m.positions_a }),
                    t.map(|i| m.provenance[i as usize])
                );
            }
        }
    }
    for &(i, j) in &landmarks {
        let n = m.provenance.iter().filter(|p| **p == shape::Provenance::Both(i, j)).count();
        println!("landmark ({i}, {j}): {n} shared vertex");
    }
    if let Some(dir) = args.get(2) {
        let frames: usize = args.get(3).map_or(3, |s| s.parse().unwrap());
        std::fs::create_dir_all(dir).unwrap();
        for i in 0..frames {
            let t = i as f64 / (frames - 1) as f64;
            write_obj(&format!("{dir}/frame_{:04}.obj", i + 1), &m.lerp(t), &m.triangles);
        }
    }
}
