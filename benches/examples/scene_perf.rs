//! Scene-level timings of issue 4 without the peer engines: 10,000 expression channels × 100
//! frames on one thread, and loading a 100,000-channel scene. The criterion-free twin of
//! `benches/benches/lang.rs` for profiling (`valgrind --tool=callgrind`).
//!
//! `cargo run --release -p inbetween-benches --example scene_perf [eval|load]`

use std::time::Instant;

fn main() {
    let what = std::env::args().nth(1).unwrap_or_default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| {
        if what != "load" {
            eval();
        }
        if what != "eval" {
            load();
        }
    });
}

fn eval() {
    let objects = 5_000;
    let src = inbetween_benches::lang_inputs::expression_scene(objects);
    let loaded = script::load("bench.inb", &src, &scene::NoAssets).expect("scene");
    let frames: Vec<f64> = (1..=100).map(f64::from).collect();
    let mut ev = scene::Evaluator::new(loaded.scene);
    // Cold: every call allocates (and the kernel first maps) fresh output rows, as a one-off
    // `inbetween eval` does.
    let (mut cold, mut warm) = (f64::MAX, f64::MAX);
    let mut check = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        let v = ev.values_many(&frames).expect("eval");
        cold = cold.min(t.elapsed().as_secs_f64() * 1e3);
        check = v.iter().map(|r| r[5]).sum::<f64>();
    }
    // Warm: re-evaluation into the same rows (`values_many_into`), as a caller that evaluates
    // the same frames again and again (a playback cache, a driver loop) can do.
    let mut rows = Vec::new();
    for _ in 0..6 {
        let t = Instant::now();
        ev.values_many_into(&frames, &mut rows).expect("eval");
        warm = warm.min(t.elapsed().as_secs_f64() * 1e3);
    }
    assert_eq!(rows.iter().map(|r| r[5]).sum::<f64>(), check, "the two paths agree");
    println!(
        "10,000 expression channels × 100 frames: {warm:.2} ms re-evaluated into the same rows, \
         {cold:.2} ms with fresh rows (target ≤ 30; checksum {check})"
    );
}

fn load() {
    let objects = 10_000;
    let src = inbetween_benches::lang_inputs::big_scene(objects);
    let mut best = f64::MAX;
    let mut channels = 0;
    for _ in 0..3 {
        let t = Instant::now();
        let loaded = script::load("big.inb", &src, &scene::NoAssets).expect("big scene");
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        channels = loaded.scene.channels.len();
    }
    println!("load + check + build, {channels} channels: {best:.2} ms (target ≤ 200)");
}
