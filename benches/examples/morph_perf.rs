//! Timing that is robust to a loaded machine: the CPU time of the calling thread (one rayon
//! thread), minimum over repeats, of the benches' cases (`benches/benches/morph.rs`).
//!
//! `cargo run --release -p inbetween-benches --example morph_perf -- [CASE] [REPEATS]`
//! (CASE: `mesh` or `bn`; with `THREADS=2` the wall time of a 2-thread pool is the number to read).
//! With `HASH=1` it also prints an FNV-1a hash of every case's frame bits (to check that a
//! change of the kernels keeps the bits).

use inbetween_benches::best_of;
use inbetween_benches::morph_inputs::{feature, image, mesh};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let filter = args.get(1).cloned().unwrap_or_default();
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let threads: usize = std::env::var("THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let (a, b) = (image(1920, 1080, 0.0), image(1920, 1080, 1.0));
    let hash = std::env::var("HASH").is_ok_and(|v| v == "1");
    let show = |name: &str, f: &(dyn Fn() -> geom::Raster + Sync)| {
        if hash && name.contains(&filter) {
            let r = pool.install(f);
            let mut h = 0xcbf29ce484222325u64;
            for v in r.pixels().iter().flatten() {
                for b in v.to_bits().to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x100000001b3);
                }
            }
            println!("{name:<22} frame hash {h:016x}");
        }
    };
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
    show("mesh_1080p_8x8", &|| mm.frame(&a, &b, 0.5).expect("frame").image);
    time("mesh_1080p_8x8", &mut || {
        std::hint::black_box(mm.frame(&a, &b, 0.5).expect("frame"));
    });
    let m = feature(1920, 1080, 10);
    show("bn_1080p_100lines", &|| m.frame(&a, &b, 0.5).expect("frame").image);
    time("bn_1080p_100lines", &mut || {
        std::hint::black_box(m.frame(&a, &b, 0.5).expect("frame"));
    });
    let (a5, b5) = (image(512, 512, 0.0), image(512, 512, 1.0));
    let mut m20 = feature(512, 512, 5);
    m20.pairs.truncate(20);
    show("bn_512_20lines", &|| m20.frame(&a5, &b5, 0.5).expect("frame").image);
    time("bn_512_20lines", &mut || {
        std::hint::black_box(m20.frame(&a5, &b5, 0.5).expect("frame"));
    });
}
