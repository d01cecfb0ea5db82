#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! 2D in-betweening (issue 9): 100 curves × 1,000 points × 240 frames, geometry only.
//! Target: ≤ 0.5 s on 2 cores (frames in parallel, the same result for any thread count).

use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};

use criterion::{Criterion, criterion_group, criterion_main};
use geom::DVec2;
use tween2d::{
    Constraint, CurveMatch, KeyCurve, KeyFrame, Keys, MatchMode, PathInterp, PathKind, Shape, Tween,
};

const CURVES: usize = 100;
const POINTS: usize = 1000;
const FRAMES: usize = 240;

/// Three keys (frames 1, 120, 240) of 100 closed wobbly rings of 1,000 points each.
fn keys(path: PathInterp, constrained: bool) -> Keys {
    let ring = |c: usize, k: usize| -> Vec<DVec2> {
        let centre = DVec2::new((c % 10) as f64 * 40.0 + 10.0 * k as f64, (c / 10) as f64 * 40.0);
        (0..POINTS)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / POINTS as f64;
                let r = 15.0 + 3.0 * ((5 + k) as f64 * a + c as f64).sin();
                centre + DVec2::from_angle(a) * r
            })
            .collect()
    };
    let frames = [1.0, 120.0, 240.0];
    let keys: Vec<KeyFrame> = frames
        .iter()
        .enumerate()
        .map(|(k, &frame)| KeyFrame {
            frame,
            curves: (0..CURVES)
                .map(|c| KeyCurve { shape: Shape::Points(ring(c, k)), closed: true })
                .collect(),
        })
        .collect();
    let mut out = Keys::new(keys);
    out.interpolation.path = path;
    if constrained {
        // Point 0 of every curve follows a straight path through its three key positions.
        out.matches = (0..CURVES)
            .map(|_| CurveMatch {
                mode: MatchMode::Points,
                pins: vec![vec![0, 0, 0]],
                ..CurveMatch::default()
            })
            .collect();
        out.constraints = (0..CURVES)
            .map(|c| Constraint {
                curve: c,
                pin: 0,
                from_key: 0,
                to_key: 2,
                path_kind: PathKind::Polyline,
                path: (0..3).map(|k| ring(c, k)[0]).collect(),
                speed: None,
                unit: curves::DistanceUnit::Fraction,
                tolerance: None,
            })
            .collect();
    }
    out
}

fn run(t: &Tween, frames: &[f64]) -> u64 {
    let sum = AtomicU64::new(0);
    t.for_each_frame(frames, |_, f| {
        let n: usize = f.curves.iter().map(|c| c.points.len()).sum();
        sum.fetch_add(n as u64, Ordering::Relaxed);
    });
    sum.into_inner()
}

fn tween2d(c: &mut Criterion) {
    let mut g = c.benchmark_group("tween2d");
    g.sample_size(10);
    for (name, path, constrained) in [
        ("100x1000x240_linear", PathInterp::Linear, false),
        ("100x1000x240_hermite", PathInterp::Hermite { tension: 0.0 }, false),
        ("100x1000x240_linear_constrained", PathInterp::Linear, true),
    ] {
        let k = keys(path, constrained);
        let t = Tween::new(&k).expect("valid keys");
        let frames = t.even_frames(FRAMES);
        assert_eq!(run(&t, &frames), (CURVES * POINTS * FRAMES) as u64);
        g.bench_function(name, |b| b.iter(|| run(black_box(&t), black_box(&frames))));
    }
    let k = keys(PathInterp::Linear, true);
    g.bench_function("prepare_100x1000x3_constrained", |b| {
        b.iter(|| Tween::new(black_box(&k)).expect("valid keys"))
    });
    g.finish();
}

criterion_group!(benches, tween2d);
criterion_main!(benches);
