#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! Deformers on a 1M-vertex UV sphere (the research report's setup: 999,698 vertices, box
//! [-1.1, 1.1]³, random control-point displacements of amplitude 0.05), on 2 threads.
//!
//! Targets (issue 6): Bernstein 3³ ≤ 5 ms, 8³ ≤ 40 ms; local cubic ≤ 20 ms at any resolution;
//! twist/bend/taper ≤ 5 ms; edge-hop falloff ≤ 50 ms.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use deform::{
    Axis, Basis, Falloff, FfdBinding, FfdOptions, Lattice, Parallelepiped, PullBinding,
    SimpleDeform, SimpleDeformMode,
};
use geom::{DVec3, Mesh};

/// `make_mesh.py --type uvsphere --verts 1000000`: 707 rings, 1414 segments, radius 1.
fn uv_sphere(target: usize) -> Mesh {
    let r = ((((target - 2).max(8)) as f64 / 2.0).sqrt().round() as usize).max(3);
    let s = (((target - 2) as f64 / (r - 1) as f64).round() as usize).max(3);
    let mut pos = vec![DVec3::Z];
    for i in 1..r {
        let th = std::f64::consts::PI * i as f64 / r as f64;
        for j in 0..s {
            let ph = std::f64::consts::TAU * j as f64 / s as f64;
            pos.push(DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
        }
    }
    pos.push(-DVec3::Z);
    let vid = |i: usize, j: usize| (1 + i * s + j % s) as u32;
    let south = (1 + (r - 1) * s) as u32;
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for j in 0..s {
        faces.push(vec![0, vid(0, j), vid(0, j + 1)]);
    }
    for i in 0..r - 2 {
        for j in 0..s {
            faces.push(vec![vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]);
        }
    }
    for j in 0..s {
        faces.push(vec![vid(r - 2, j), south, vid(r - 2, j + 1)]);
    }
    Mesh::from_polygons(pos, &faces).expect("valid sphere")
}

fn posed(rest: &Lattice, amp: f64) -> Lattice {
    let size = DVec3::splat(2.2);
    let mut state = 42u64;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    rest.map_points(|p| p + DVec3::new(next(), next(), next()) * amp * size)
}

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
        let d = SimpleDeform::new(mode, amount).with_axis(Axis::Z);
        g.bench_function(format!("simple_deform_{name}"), |b| {
            b.iter(|| pool.install(|| d.apply_to(black_box(&verts), &mut out).expect("apply")))
        });
    }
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
