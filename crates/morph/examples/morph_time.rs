//! Times one morph frame on the reference inputs (see `benches/peers/morph_peers.sh`).
//!
//! `cargo run --release -p inbetween-morph --example morph_time -- A.png B.png lines.json [threads] [repeats]`
//! (a `src_mesh` JSON times the two-pass mesh morph). Prints the best wall and CPU time.

use std::time::Instant;

use geom::Raster;
use inbetween_morph::project::Project;

fn load(path: &str) -> Raster {
    let img = image::open(path).unwrap_or_else(|e| panic!("{path}: {e}")).to_rgba8();
    Raster::from_rgba8(img.width(), img.height(), img.as_raw()).expect("image size")
}

fn cpu_seconds() -> f64 {
    // utime + stime of this process from /proc (Linux); 0 elsewhere.
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: morph_time A.png B.png project.json [threads] [repeats]");
        std::process::exit(2);
    }
    let threads: usize = args.get(4).and_then(|v| v.parse().ok()).unwrap_or(1);
    let repeats: usize = args.get(5).and_then(|v| v.parse().ok()).unwrap_or(5);
    let (a, b) = (load(&args[1]), load(&args[2]));
    let text = std::fs::read_to_string(&args[3]).expect("project file");
    let project = Project::from_json(&text).unwrap_or_else(|e| panic!("{e}"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let (mut best_wall, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats {
        let (c0, t0) = (cpu_seconds(), Instant::now());
        let img = pool
            .install(|| project.morph_frame(&a, &b, 0, project.t))
            .unwrap_or_else(|e| panic!("{e}"));
        let (wall, cpu) = (t0.elapsed().as_secs_f64(), cpu_seconds() - c0);
        std::hint::black_box(img);
        best_wall = best_wall.min(wall);
        best_cpu = best_cpu.min(cpu);
    }
    println!(
        "{}x{} threads={threads} best wall {:.4} s, best cpu {:.3} s",
        a.width(),
        a.height(),
        best_wall,
        best_cpu
    );
}
