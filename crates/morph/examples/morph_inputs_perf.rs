//! The cases of `benches/examples/morph_perf.rs` (same inputs as `benches/src/lib.rs`'s
//! `morph_inputs`), built from this crate alone so that timing does not need the whole
//! workspace: thread CPU time of the calling thread, minimum over repeats.
//!
//! `cargo run --release -p inbetween-morph --example morph_inputs_perf -- [CASE] [REPEATS]`
//! (CASE filters `mesh_1080p_8x8`, `bn_1080p_100lines`, `bn_512_20lines`; `THREADS=2` for a
//! 2-thread pool, whose wall time is the number to read).

use geom::{DVec2, Raster};
use inbetween_morph::{FeatureLine, FeatureMorph, Grid, GridMorph, LinePair, LineWeights};

/// CPU seconds of the calling thread on Linux (`CLOCK_THREAD_CPUTIME_ID`), wall time elsewhere.
#[cfg(target_os = "linux")]
fn thread_cpu() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; clock 3 is CLOCK_THREAD_CPUTIME_ID on Linux.
    unsafe { clock_gettime(3, &mut ts) };
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
}

fn image(w: u32, h: u32, phase: f32) -> Raster {
    let px = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            let v = |f: f32, p: f32| 0.5 + 0.5 * (f * x + 1.3 * f * y + p + phase).sin();
            [v(17.0, 0.0), v(23.0, 1.0), v(11.0, 2.0), 1.0]
        })
        .collect();
    Raster::from_pixels(w, h, px).expect("size")
}

fn displacement(p: DVec2, w: f64, h: f64) -> DVec2 {
    let (u, v) = (p.x / w, p.y / h);
    let amp = 0.04 * w.min(h);
    DVec2::new(
        amp * (std::f64::consts::TAU * v).sin() * (std::f64::consts::PI * u).sin(),
        amp * (std::f64::consts::TAU * u).sin() * (std::f64::consts::PI * v).sin(),
    )
}

fn grid_lines(n_side: usize, w: u32, h: u32) -> Vec<LinePair> {
    let (wf, hf) = (w as f64, h as f64);
    let mut state = 7u64;
    let mut rnd = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut out = Vec::new();
    for i in 0..n_side {
        for j in 0..n_side {
            let c = DVec2::new(
                (j as f64 + 0.5 + 0.3 * rnd()) * wf / n_side as f64,
                (i as f64 + 0.5 + 0.3 * rnd()) * hf / n_side as f64,
            );
            let ang = std::f64::consts::PI * rnd();
            let half = 0.25 * wf.min(hf) / n_side as f64 * DVec2::new(ang.cos(), ang.sin());
            let a = FeatureLine::new(c - half, c + half);
            let b =
                FeatureLine::new(a.p + displacement(a.p, wf, hf), a.q + displacement(a.q, wf, hf));
            out.push(LinePair::new(a, b));
        }
    }
    out
}

fn feature(w: u32, h: u32, n_side: usize) -> FeatureMorph {
    let mut m = FeatureMorph::new(grid_lines(n_side, w, h));
    m.field.weights = LineWeights { a: w.min(h) as f64 / 512.0, b: 2.0, p: 0.5 };
    m
}

fn mesh(w: u32, h: u32) -> GridMorph {
    let a = Grid::regular(8, 8, w, h).expect("grid");
    let rows: Vec<Vec<DVec2>> = (0..8)
        .map(|i| {
            (0..8)
                .map(|j| {
                    let p = a.at(i, j);
                    if i == 0 || j == 0 || i == 7 || j == 7 {
                        p
                    } else {
                        p + displacement(p, w as f64, h as f64)
                    }
                })
                .collect()
        })
        .collect();
    GridMorph::new(a, Grid::new(&rows).expect("grid"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let filter = args.get(1).cloned().unwrap_or_default();
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let threads: usize = std::env::var("THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let (a, b) = (image(1920, 1080, 0.0), image(1920, 1080, 1.0));
    let time = |name: &str, f: &mut (dyn FnMut() + Send)| {
        if !name.contains(&filter) {
            return;
        }
        let (cpu, wall) = pool.install(|| {
            (0..reps)
                .map(|_| {
                    let (t0, w0) = (thread_cpu(), std::time::Instant::now());
                    f();
                    (thread_cpu() - t0, w0.elapsed().as_secs_f64())
                })
                .fold((f64::INFINITY, f64::INFINITY), |a, b| (a.0.min(b.0), a.1.min(b.1)))
        });
        println!(
            "{name:<22} {:8.2} ms CPU of the calling thread, {:8.2} ms wall (min of {reps}, {threads} threads)",
            cpu * 1e3,
            wall * 1e3
        );
    };
    let mm = mesh(1920, 1080);
    time("mesh_1080p_8x8", &mut || {
        std::hint::black_box(mm.frame(&a, &b, 0.5).expect("frame"));
    });
    let m = feature(1920, 1080, 10);
    time("bn_1080p_100lines", &mut || {
        std::hint::black_box(m.frame(&a, &b, 0.5).expect("frame"));
    });
    let (a5, b5) = (image(512, 512, 0.0), image(512, 512, 1.0));
    let mut m20 = feature(512, 512, 5);
    m20.pairs.truncate(20);
    time("bn_512_20lines", &mut || {
        std::hint::black_box(m20.frame(&a5, &b5, 0.5).expect("frame"));
    });
}
