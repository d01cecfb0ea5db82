#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! Blend shapes: 100k vertices × 50 sparse targets (10 % of the vertices each), all active.
//! Target (issue 13): ≤ 5 ms on 2 cores.

use std::hint::black_box;

use blend::{BlendShapes, SparseDelta, Target};
use criterion::{Criterion, criterion_group, criterion_main};
use geom::DVec3;

fn rig() -> (BlendShapes, Vec<f64>) {
    let n = 100_000usize;
    let base: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, (i as f64).sin(), 0.0)).collect();
    let mut rig = BlendShapes::new(base).expect("finite");
    for t in 0..50u32 {
        // A deterministic 10 % subset, different per target.
        let idx: Vec<u32> = (0..n as u32)
            .filter(|i| (i.wrapping_mul(2_654_435_761) ^ t.wrapping_mul(40_503)) % 10 == 0)
            .collect();
        let d = vec![DVec3::new(0.01 * t as f64, 0.5, -0.25); idx.len()];
        rig.add_target(Target::new(
            format!("t{t:02}"),
            SparseDelta::new(n, idx, d).expect("valid"),
        ))
        .expect("unique");
    }
    let w = (0..50).map(|i| 0.02 * i as f64 - 0.3).collect();
    (rig, w)
}

fn blend(c: &mut Criterion) {
    let (rig, w) = rig();
    let mut out = rig.base().to_vec();
    c.bench_function("blend_100k_vertices_50_targets_10pct", |b| {
        b.iter(|| rig.evaluate_into(black_box(&w), &mut out).expect("valid"))
    });
}

criterion_group!(benches, blend);
criterion_main!(benches);
