#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! Mesh reading: a 1M-triangle OBJ (and binary PLY) parsed from memory.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use inbetween_io::Limits;

fn mesh_read(c: &mut Criterion) {
    // 20·4⁵ = 20,480 · … : subdivide until ≥ 1M triangles (1,310,720).
    let mesh = inbetween_benches::icosphere_with(1_000_000);
    let mut obj = Vec::new();
    inbetween_io::obj::write_to(&mut obj, &mesh).expect("in memory");
    let mut ply = Vec::new();
    inbetween_io::ply::write_to(&mut ply, &mesh, true).expect("in memory");
    let mut g = c.benchmark_group("mesh_read");
    g.sample_size(10);
    g.throughput(Throughput::Elements(mesh.face_count() as u64));
    g.bench_function("obj_1.3M_triangles", |b| {
        b.iter(|| {
            inbetween_io::obj::parse(Path::new("bench.obj"), black_box(&obj), &Limits::DEFAULT)
        })
    });
    g.bench_function("ply_binary_1.3M_triangles", |b| {
        b.iter(|| {
            inbetween_io::ply::parse(Path::new("bench.ply"), black_box(&ply), &Limits::DEFAULT)
        })
    });
    g.finish();
}

criterion_group!(benches, mesh_read);
criterion_main!(benches);
