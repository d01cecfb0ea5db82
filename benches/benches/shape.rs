//! Shape interpolation (issue 8) on generated meshes, 2 threads.
//!
//! Targets: certified sphere map of a 100k-triangle mesh ≤ 10 s; merge of 82k × 82k
//! triangles ≤ 5 s in ≤ 2 GB; ARAP frames of a matching-topology pair.
#![expect(missing_docs, reason = "criterion_group! generates an undocumented function")]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use geom::{DQuat, DVec3, Mesh};
use shape::{
    ArapInterpolator, Interpolation, KeyShapes, SphereMap, SphereMapOptions, StarOptions,
    StarSampling, merge,
};

fn rotated(m: &Mesh, q: DQuat) -> Mesh {
    Mesh::from_triangles(m.positions.iter().map(|p| q * *p).collect(), &m.triangles())
        .expect("valid")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("shape");
    g.sample_size(10);
    // 81 920 triangles; the Tutte construction (central projection disabled).
    let ico6 = Mesh::icosphere(1.0, 6);
    g.bench_function("sphere_map_tutte_82k", |b| {
        b.iter(|| {
            black_box(SphereMap::new(&ico6, SphereMapOptions::DEFAULT.with_central(false)).unwrap())
        })
    });
    g.bench_function("sphere_map_central_82k", |b| {
        b.iter(|| black_box(SphereMap::new(&ico6, SphereMapOptions::DEFAULT).unwrap()))
    });
    // Merge 82k × 82k with a generic relative rotation (the research note's setup).
    let other = rotated(&ico6, DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.9));
    let sa = SphereMap::new(&ico6, SphereMapOptions::DEFAULT).unwrap();
    let sb = SphereMap::new(&other, SphereMapOptions::DEFAULT).unwrap();
    g.bench_function("merge_82k_x_82k", |b| {
        b.iter(|| black_box(merge(&ico6, &sa, &other, &sb).unwrap()))
    });
    // Star rays: 10 242 rays on 82k triangles.
    let rays = StarSampling::new(StarOptions::DEFAULT);
    g.bench_function("star_10k_rays_82k", |b| b.iter(|| black_box(rays.sample(&ico6).unwrap())));
    // ARAP half-turn on 5 120 triangles: precomputation and one frame.
    let ico4 = Mesh::icosphere(1.0, 4);
    let half = rotated(&ico4, DQuat::from_rotation_z(std::f64::consts::PI));
    let keys = KeyShapes::new(&ico4, vec![ico4.positions.clone(), half.positions], vec![0.0, 1.0])
        .unwrap();
    g.bench_function("arap_bind_5k", |b| {
        b.iter(|| black_box(ArapInterpolator::new(keys.clone()).unwrap()))
    });
    let arap = ArapInterpolator::new(keys).unwrap();
    g.bench_function("arap_frame_5k", |b| {
        b.iter(|| black_box(arap.eval(0.37, Interpolation::Linear)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
