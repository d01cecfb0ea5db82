#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! Deformers on a 1M-vertex UV sphere (the research report's setup: 999,698 vertices, box
//! [-1.1, 1.1]³, random control-point displacements of amplitude 0.05), on 2 threads.
//!
//! Targets (issue 6): Bernstein 3³ ≤ 5 ms, 8³ ≤ 40 ms; local cubic ≤ 20 ms at any resolution;
//! twist/bend/taper ≤ 5 ms; edge-hop falloff ≤ 50 ms.
//! `SimpleDeform` is timed bound (`SimpleDeform::bind`, one pass per apply) and, for taper,
//! unbound (`apply_to`, which measures the extent first).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use deform::{
    Axis, Basis, Falloff, FfdBinding, FfdOptions, Lattice, Parallelepiped, PullBinding,
    SimpleDeform, SimpleDeformMode,
};
use geom::DVec3;
use inbetween_benches::deform_inputs::{posed, uv_sphere};

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let mesh = uv_sphere(1_000_000);
    let verts = mesh.positions.clone();
    let frame = Parallelepiped::axis_aligned(DVec3::splat(-1.1), DVec3::splat(1.1)).expect("box");
    let mut out = vec![DVec3::ZERO; verts.len()];
    let mut g = c.benchmark_group("deform_1M_2threads");
    g.sample_size(10);
    // Blender allows at most 32,000 lattice points, hence 64×8×8 for the high resolution.
    let cases: [(&str, [usize; 3], FfdOptions); 9] = [
        ("bernstein_3", [3; 3], FfdOptions::BERNSTEIN),
        ("bernstein_8", [8; 3], FfdOptions::BERNSTEIN),
        ("bspline_3", [3; 3], FfdOptions::DEFAULT),
        ("bspline_8", [8; 3], FfdOptions::DEFAULT),
        ("bspline_64x8x8", [64, 8, 8], FfdOptions::DEFAULT),
        ("bspline_64", [64; 3], FfdOptions::DEFAULT),
        ("linear_8", [8; 3], FfdOptions::DEFAULT.with_basis(Basis::Linear)),
        ("catmull_rom_8", [8; 3], FfdOptions::DEFAULT.with_basis(Basis::CatmullRom)),
        ("cardinal_3", [3; 3], FfdOptions::DEFAULT.with_basis(Basis::Cardinal)),
    ];
    for (name, n, opts) in cases {
        let rest = Lattice::new(frame, n).expect("lattice");
        let p = posed(&rest, 0.05);
        let bound = FfdBinding::with_options(&verts, &rest, opts).expect("bind");
        g.bench_function(format!("ffd_{name}"), |b| {
            b.iter(|| pool.install(|| bound.apply(black_box(&p), &mut out).expect("apply")))
        });
    }
    for (name, mode, amount) in [
        ("twist", SimpleDeformMode::Twist, std::f64::consts::PI),
        ("bend", SimpleDeformMode::Bend, 1.5),
        ("taper", SimpleDeformMode::Taper, 0.5),
    ] {
        // Bound once (the extent of the rest mesh is measured at bind time), as `FfdBinding`.
        let d = SimpleDeform::new(mode, amount).with_axis(Axis::Z).bind(&verts).expect("bind");
        g.bench_function(format!("simple_deform_{name}"), |b| {
            b.iter(|| pool.install(|| black_box(&d).apply(&mut out).expect("apply")))
        });
    }
    // The unbound form measures the extent on every call, as Blender's modifier does.
    let taper = SimpleDeform::new(SimpleDeformMode::Taper, 0.5).with_axis(Axis::Z);
    g.bench_function("simple_deform_taper_unbound", |b| {
        b.iter(|| pool.install(|| taper.apply_to(black_box(&verts), &mut out).expect("apply")))
    });
    let adj = mesh.vertex_adjacency();
    g.bench_function("pull_edge_hops_50", |b| {
        b.iter(|| {
            pool.install(|| {
                let w = PullBinding::from_adjacency(
                    verts.len(),
                    &adj,
                    &[0],
                    50.0,
                    Falloff::Power { k: 1 },
                )
                .expect("bind");
                out.copy_from_slice(&verts);
                w.apply(DVec3::new(0.0, 0.0, 0.3), &mut out).expect("apply")
            })
        })
    });
    g.bench_function("pull_edge_hops_all", |b| {
        b.iter(|| {
            pool.install(|| {
                let w =
                    PullBinding::from_adjacency(verts.len(), &adj, &[0], 2000.0, Falloff::Smooth)
                        .expect("bind");
                out.copy_from_slice(&verts);
                w.apply(DVec3::new(0.0, 0.0, 0.3), &mut out).expect("apply")
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
