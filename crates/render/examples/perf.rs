//! Times a 1280×720 shaded frame of a 100,000-triangle torus on the current thread pool.
//!
//! `RAYON_NUM_THREADS=1 cargo run -p inbetween-render --example perf --release`

use geom::{DAffine3, DVec3, Mesh};
use render::{Camera, DrawList, Material, RenderSettings, Renderer, Shading};

fn main() {
    let torus = Mesh::torus(1.0, 0.4, 250, 200);
    assert_eq!(torus.triangles().len(), 100_000);
    let settings = RenderSettings::DEFAULT.with_size(1280, 720).with_supersample(1);
    let cam = Camera::look_at(DVec3::new(0.0, 2.0, 3.2), DVec3::ZERO);
    for shading in [Shading::Flat, Shading::Smooth] {
        let mut list = DrawList::new();
        list.mesh(&torus, DAffine3::IDENTITY, Material::DEFAULT.with_shading(shading));
        let mut renderer = Renderer::new();
        let mut best = f64::INFINITY;
        let cpu0 = cpu_seconds();
        for _ in 0..10 {
            let t = std::time::Instant::now();
            let img = renderer.render(&list, &cam, &settings).expect("render");
            best = best.min(t.elapsed().as_secs_f64());
            std::hint::black_box(img);
        }
        let cpu = (cpu_seconds() - cpu0) / 10.0;
        println!(
            "{shading:?}: best wall of 10 = {:.1} ms, mean CPU = {:.1} ms",
            best * 1e3,
            cpu * 1e3
        );
    }
}

/// User + system CPU time of this process (Linux `/proc/self/stat`, 100 ticks per second).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let tick = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}
