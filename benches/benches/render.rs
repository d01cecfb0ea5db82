#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! The preview rasterizer on a 100,000-triangle torus at 1280×720, on one thread.
//!
//! Target (issue 5): a shaded frame ≤ 50 ms on one core. `Renderer` keeps its buffers
//! between frames (the steady state of a sequence render); `render` allocates them anew.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use geom::{DAffine3, DVec3, Mesh};
use render::{Camera, DrawList, Material, RenderSettings, Renderer, Shading, Wireframe, render};

fn bench(c: &mut Criterion) {
    let torus = Mesh::torus(1.0, 0.4, 250, 200);
    assert_eq!(torus.triangles().len(), 100_000);
    let cam = Camera::look_at(DVec3::new(0.0, 2.0, 3.2), DVec3::ZERO);
    let settings = RenderSettings::DEFAULT.with_size(1280, 720).with_supersample(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let mut g = c.benchmark_group("render_1280x720_100k_tris_1_thread");
    g.sample_size(20);
    for (name, material) in [
        ("flat", Material::DEFAULT),
        ("smooth", Material::DEFAULT.with_shading(Shading::Smooth)),
        ("flat_wireframe", Material::DEFAULT.with_wireframe(Wireframe::DEFAULT)),
    ] {
        let mut list = DrawList::new();
        list.mesh(&torus, DAffine3::IDENTITY, material);
        let mut renderer = Renderer::new();
        g.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| black_box(renderer.render(&list, &cam, &settings).expect("render")))
            })
        });
    }
    let mut list = DrawList::new();
    list.mesh(&torus, DAffine3::IDENTITY, Material::DEFAULT);
    g.bench_function("flat_cold_buffers", |b| {
        b.iter(|| pool.install(|| black_box(render(&list, &cam, &settings).expect("render"))))
    });
    let ss = settings.with_supersample(2);
    let mut renderer = Renderer::new();
    g.bench_function("flat_ssaa2", |b| {
        b.iter(|| pool.install(|| black_box(renderer.render(&list, &cam, &ss).expect("render"))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
