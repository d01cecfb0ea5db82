//! Image morphing (issue 7): Beier–Neely feature-line morphs and the two-pass mesh morph, one
//! frame (two warps + dissolve), on procedural images and lines shaped like the reference
//! inputs (`make_inputs.py`: a jittered 10×10 grid of short segments pushed through a smooth
//! displacement; an 8×8 grid with the same displacement, border fixed).
//!
//! Targets: BN 1920×1080 × 100 lines, bilinear ≤ 0.30 s on 1 thread, ≤ 0.16 s on 2;
//! BN 512² × 20 lines ≤ 15 ms on 1 thread; mesh 1080p 8×8 ≤ 70 ms on 1 thread.
//! The side-by-side run with the reference scripts is `benches/peers/morph_peers.sh`.

#![allow(missing_docs, reason = "criterion_group! generates an undocumented pub fn")]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use inbetween_benches::morph_inputs::{feature, image, mesh};

fn bench(c: &mut Criterion) {
    let pools: Vec<_> = [1usize, 2]
        .iter()
        .map(|&n| (n, rayon::ThreadPoolBuilder::new().num_threads(n).build().expect("pool")))
        .collect();
    let mut g = c.benchmark_group("morph");
    g.sample_size(10);
    let (a, b) = (image(1920, 1080, 0.0), image(1920, 1080, 1.0));
    let m = feature(1920, 1080, 10);
    assert_eq!(m.pairs.len(), 100);
    for (n, pool) in &pools {
        g.bench_function(format!("bn_1080p_100lines_{n}t"), |bch| {
            bch.iter(|| pool.install(|| black_box(m.frame(&a, &b, 0.5).expect("frame"))))
        });
    }
    let mm = mesh(1920, 1080);
    for (n, pool) in &pools {
        g.bench_function(format!("mesh_1080p_8x8_{n}t"), |bch| {
            bch.iter(|| pool.install(|| black_box(mm.frame(&a, &b, 0.5).expect("frame"))))
        });
    }
    let (a5, b5) = (image(512, 512, 0.0), image(512, 512, 1.0));
    let m20 = {
        let mut m = feature(512, 512, 5);
        m.pairs.truncate(20);
        m
    };
    g.bench_function("bn_512_20lines_1t", |bch| {
        bch.iter(|| pools[0].1.install(|| black_box(m20.frame(&a5, &b5, 0.5).expect("frame"))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
