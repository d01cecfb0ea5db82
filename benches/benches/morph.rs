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
use geom::{DVec2, Raster};
use morph::{FeatureLine, FeatureMorph, Grid, GridMorph, LinePair, LineWeights};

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
