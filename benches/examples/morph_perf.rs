//! Timing that is robust to a loaded machine: the CPU time of the calling thread (one rayon
//! thread), minimum over repeats, of the benches' cases (`benches/benches/morph.rs`).
//!
//! `cargo run --release -p inbetween-benches --example morph_perf -- [CASE] [REPEATS]`
//! (CASE: `mesh` or `bn`; with `THREADS=2` the wall time of a 2-thread pool is the number to read).

use inbetween_benches::best_of;
use inbetween_benches::morph_inputs::{feature, image, mesh};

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
        let (cpu, wall) = best_of(&pool, reps, f);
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
