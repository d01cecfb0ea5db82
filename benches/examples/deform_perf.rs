//! Per-kernel timing that is robust to a loaded machine: the CPU time of the calling thread
//! (one rayon thread), minimum over repeats, on the benches' 1M-vertex UV sphere.
//!
//! `cargo run --release -p inbetween-benches --example deform_perf -- [CASE] [VERTS] [REPEATS]`
//! (CASE is a substring of a case name; for `valgrind --tool=callgrind` use REPEATS = 1).

use deform::{
    Axis, Basis, FfdBinding, FfdOptions, Lattice, Parallelepiped, SimpleDeform, SimpleDeformMode,
};
use geom::DVec3;
use inbetween_benches::best_of;
use inbetween_benches::deform_inputs::{posed, uv_sphere};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let filter = args.get(1).cloned().unwrap_or_default();
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(7);
    let threads: usize = std::env::var("THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let verts = uv_sphere(n).positions;
    let frame = Parallelepiped::axis_aligned(DVec3::splat(-1.1), DVec3::splat(1.1)).expect("box");
    let mut out = vec![DVec3::ZERO; verts.len()];
    let time = |name: &str, f: &mut (dyn FnMut() + Send)| {
        if !name.contains(&filter) {
            return;
        }
        let (best, wall) = best_of(&pool, reps, f);
        println!(
            "{name:<22} {:8.2} ms CPU of the calling thread, {:8.2} ms wall (min of {reps}, {threads} threads, {} verts)",
            best * 1e3,
            wall * 1e3,
            verts.len()
        );
    };
    time("copy_24MB", &mut || out.copy_from_slice(&verts));
    time("sum_24MB", &mut || {
        let s: f64 = verts.iter().map(|p| p.x + p.y + p.z).sum();
        std::hint::black_box(s);
    });
    let cases: [(&str, [usize; 3], FfdOptions); 9] = [
        ("ffd_bernstein_3", [3; 3], FfdOptions::BERNSTEIN),
        ("ffd_bernstein_8", [8; 3], FfdOptions::BERNSTEIN),
        ("ffd_bspline_3", [3; 3], FfdOptions::DEFAULT),
        ("ffd_bspline_8", [8; 3], FfdOptions::DEFAULT),
        ("ffd_bspline_64", [64; 3], FfdOptions::DEFAULT),
        ("ffd_linear_8", [8; 3], FfdOptions::DEFAULT.with_basis(Basis::Linear)),
        ("ffd_cardinal_3", [3; 3], FfdOptions::DEFAULT.with_basis(Basis::Cardinal)),
        ("ffd_catmull_rom_8", [8; 3], FfdOptions::DEFAULT.with_basis(Basis::CatmullRom)),
        ("ffd_bspline_64x8x8", [64, 8, 8], FfdOptions::DEFAULT),
    ];
    for (name, res, opts) in cases {
        if !name.contains(&filter) {
            continue;
        }
        let rest = Lattice::new(frame, res).expect("lattice");
        let p = posed(&rest, 0.05);
        let bound = FfdBinding::with_options(&verts, &rest, opts).expect("bind");
        time(name, &mut || bound.apply(&p, &mut out).expect("apply"));
        // Binding (once per mesh): the rest positions copied, and the per-vertex work that does
        // not depend on the posed lattice (cell order, or Bernstein local coordinates).
        time(&format!("{name}_bind"), &mut || {
            std::hint::black_box(FfdBinding::with_options(&verts, &rest, opts).expect("bind"));
        });
    }
    for (name, mode, amount) in [
        ("simple_deform_twist", SimpleDeformMode::Twist, std::f64::consts::PI),
        ("simple_deform_bend", SimpleDeformMode::Bend, 1.5),
        ("simple_deform_taper", SimpleDeformMode::Taper, 0.5),
    ] {
        let d = SimpleDeform::new(mode, amount).with_axis(Axis::Z);
        let bound = d.bind(&verts).expect("bind");
        time(name, &mut || bound.apply(&mut out).expect("apply"));
        let unbound = format!("{name}_unbound");
        time(&unbound, &mut || d.apply_to(&verts, &mut out).expect("apply"));
    }
}
