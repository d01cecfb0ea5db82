//! Per-kernel timing that is robust to a loaded machine: the CPU time of the calling thread
//! (one rayon thread), minimum over repeats, on the benches' 1M-vertex UV sphere.
//!
//! `cargo run --release -p inbetween-deform --example deform_perf -- [CASE] [VERTS] [REPEATS]`
//! (CASE is a substring of a case name; for `valgrind --tool=callgrind` use REPEATS = 1).

use deform::{
    Axis, Basis, FfdBinding, FfdOptions, Lattice, Parallelepiped, SimpleDeform, SimpleDeformMode,
};
use geom::DVec3;

#[cfg(target_os = "linux")]
#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

#[cfg(target_os = "linux")]
unsafe extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// CPU seconds of the calling thread (`CLOCK_THREAD_CPUTIME_ID`; wall time off Linux).
#[cfg(target_os = "linux")]
fn thread_cpu() -> f64 {
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; clock 3 is CLOCK_THREAD_CPUTIME_ID on Linux.
    unsafe { clock_gettime(3, &mut ts) };
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

/// Wall seconds since the first call (no thread CPU clock here).
#[cfg(not(target_os = "linux"))]
fn thread_cpu() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
}

fn sphere_points(target: usize) -> Vec<DVec3> {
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
    pos
}

fn posed(rest: &Lattice, amp: f64) -> Lattice {
    let mut state = 42u64;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    rest.map_points(|p| p + DVec3::new(next(), next(), next()) * amp * 2.2)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let filter = args.get(1).cloned().unwrap_or_default();
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(7);
    let threads: usize = std::env::var("THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let verts = sphere_points(n);
    let frame = Parallelepiped::axis_aligned(DVec3::splat(-1.1), DVec3::splat(1.1)).expect("box");
    let mut out = vec![DVec3::ZERO; verts.len()];
    let time = |name: &str, f: &mut (dyn FnMut() + Send)| {
        if !name.contains(&filter) {
            return;
        }
        let (best, wall) = pool.install(|| {
            (0..reps)
                .map(|_| {
                    let (t0, w0) = (thread_cpu(), std::time::Instant::now());
                    f();
                    (thread_cpu() - t0, w0.elapsed().as_secs_f64())
                })
                .fold((f64::INFINITY, f64::INFINITY), |a, b| (a.0.min(b.0), a.1.min(b.1)))
        });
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
    let cases: [(&str, [usize; 3], FfdOptions); 7] = [
        ("ffd_bernstein_3", [3; 3], FfdOptions::BERNSTEIN),
        ("ffd_bernstein_8", [8; 3], FfdOptions::BERNSTEIN),
        ("ffd_bspline_3", [3; 3], FfdOptions::DEFAULT),
        ("ffd_bspline_8", [8; 3], FfdOptions::DEFAULT),
        ("ffd_bspline_64", [64; 3], FfdOptions::DEFAULT),
        ("ffd_linear_8", [8; 3], FfdOptions::DEFAULT.with_basis(Basis::Linear)),
        ("ffd_cardinal_3", [3; 3], FfdOptions::DEFAULT.with_basis(Basis::Cardinal)),
    ];
    for (name, res, opts) in cases {
        if !name.contains(&filter) {
            continue;
        }
        let rest = Lattice::new(frame, res).expect("lattice");
        let p = posed(&rest, 0.05);
        let bound = FfdBinding::with_options(&verts, &rest, opts).expect("bind");
        time(name, &mut || bound.apply(&p, &mut out).expect("apply"));
    }
    for (name, mode, amount) in [
        ("simple_deform_twist", SimpleDeformMode::Twist, std::f64::consts::PI),
        ("simple_deform_bend", SimpleDeformMode::Bend, 1.5),
        ("simple_deform_taper", SimpleDeformMode::Taper, 0.5),
    ] {
        let d = SimpleDeform::new(mode, amount).with_axis(Axis::Z);
        time(name, &mut || d.apply_to(&verts, &mut out).expect("apply"));
    }
}
