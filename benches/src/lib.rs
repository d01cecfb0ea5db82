//! Shared fixtures for the criterion benches and the thread-CPU-time examples
//! (`benches/examples/*_perf.rs`): deterministic inputs, temp files, a per-thread CPU clock.

use std::path::PathBuf;

use geom::Mesh;

/// An icosphere with at least `min_triangles` triangles (20·4ⁿ).
pub fn icosphere_with(min_triangles: usize) -> Mesh {
    let mut n = 0;
    while 20 * 4usize.pow(n) < min_triangles {
        n += 1;
    }
    Mesh::icosphere(1.0, n)
}

/// A path in the temp directory, unique to this process.
pub fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("inbetween-bench-{}-{name}", std::process::id()))
}

/// CPU seconds of the calling thread (`CLOCK_THREAD_CPUTIME_ID`; wall time off Linux): a
/// timing that other processes on a loaded machine barely disturb.
#[cfg(target_os = "linux")]
pub fn thread_cpu() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; clock 3 is CLOCK_THREAD_CPUTIME_ID on Linux.
    unsafe { clock_gettime(3, &mut ts) };
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

/// Wall seconds since the first call (no thread CPU clock here).
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
}

/// Runs `f` `reps` times on `pool`; the minimum (CPU seconds of the calling thread, wall
/// seconds).
pub fn best_of(pool: &rayon::ThreadPool, reps: usize, f: &mut (dyn FnMut() + Send)) -> (f64, f64) {
    pool.install(|| {
        (0..reps)
            .map(|_| {
                let (t0, w0) = (thread_cpu(), std::time::Instant::now());
                f();
                (thread_cpu() - t0, w0.elapsed().as_secs_f64())
            })
            .fold((f64::INFINITY, f64::INFINITY), |a, b| (a.0.min(b.0), a.1.min(b.1)))
    })
}

/// Inputs of the morph benches, shaped like the reference inputs (`make_inputs.py`).
pub mod morph_inputs {
    use geom::{DVec2, Raster};
    use morph::{FeatureLine, FeatureMorph, Grid, GridMorph, LinePair, LineWeights};

    /// A smooth RGBA test image; `phase` makes A and B differ.
    pub fn image(w: u32, h: u32, phase: f32) -> Raster {
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
                let v = |f: f32, p: f32| 0.5 + 0.5 * (f * x + 1.3 * f * y + p + phase).sin();
                [v(17.0, 0.0), v(23.0, 1.0), v(11.0, 2.0), 1.0]
            })
            .collect();
        Raster::from_pixels(w, h, px).expect("size")
    }

    /// The smooth displacement that maps A's features to B's (zero on the border).
    pub fn displacement(p: DVec2, w: f64, h: f64) -> DVec2 {
        let (u, v) = (p.x / w, p.y / h);
        let amp = 0.04 * w.min(h);
        DVec2::new(
            amp * (std::f64::consts::TAU * v).sin() * (std::f64::consts::PI * u).sin(),
            amp * (std::f64::consts::TAU * u).sin() * (std::f64::consts::PI * v).sin(),
        )
    }

    /// A jittered `n_side × n_side` grid of short line pairs, B = A displaced.
    pub fn grid_lines(n_side: usize, w: u32, h: u32) -> Vec<LinePair> {
        let (wf, hf) = (w as f64, h as f64);
        let mut state = 7u64;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Vec::new();
        for i in 0..n_side {
            for j in 0..n_side {
                let c = DVec2::new(
                    (j as f64 + 0.5 + 0.3 * rnd()) * wf / n_side as f64,
                    (i as f64 + 0.5 + 0.3 * rnd()) * hf / n_side as f64,
                );
                let ang = std::f64::consts::PI * rnd();
                let half = 0.25 * wf.min(hf) / n_side as f64 * DVec2::new(ang.cos(), ang.sin());
                let a = FeatureLine::new(c - half, c + half);
                let b = FeatureLine::new(
                    a.p + displacement(a.p, wf, hf),
                    a.q + displacement(a.q, wf, hf),
                );
                out.push(LinePair::new(a, b));
            }
        }
        out
    }

    /// The Beier–Neely morph of [`grid_lines`] with the references' weights.
    pub fn feature(w: u32, h: u32, n_side: usize) -> FeatureMorph {
        let mut m = FeatureMorph::new(grid_lines(n_side, w, h));
        m.field.weights = LineWeights { a: w.min(h) as f64 / 512.0, b: 2.0, p: 0.5 };
        m
    }

    /// The 8×8 mesh morph with the same displacement, border fixed.
    pub fn mesh(w: u32, h: u32) -> GridMorph {
        let a = Grid::regular(8, 8, w, h).expect("grid");
        let rows: Vec<Vec<DVec2>> = (0..8)
            .map(|i| {
                (0..8)
                    .map(|j| {
                        let p = a.at(i, j);
                        if i == 0 || j == 0 || i == 7 || j == 7 {
                            p
                        } else {
                            p + displacement(p, w as f64, h as f64)
                        }
                    })
                    .collect()
            })
            .collect();
        GridMorph::new(a, Grid::new(&rows).expect("grid"))
    }
}

/// Inputs of the deform benches: the 1M-vertex UV sphere and a posed lattice.
pub mod deform_inputs {
    use deform::Lattice;
    use geom::{DVec3, Mesh};

    /// `make_mesh.py --type uvsphere --verts 1000000`: 707 rings, 1414 segments, radius 1.
    pub fn uv_sphere(target: usize) -> Mesh {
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

    /// `rest` with every control point moved by up to `amp` of the box (seeded).
    pub fn posed(rest: &Lattice, amp: f64) -> Lattice {
        let size = DVec3::splat(2.2);
        let mut state = 42u64;
        let mut next = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        rest.map_points(|p| p + DVec3::new(next(), next(), next()) * amp * size)
    }
}

/// Scene sources of the issue-4 scene-level targets (bench `lang`, example `scene_perf`).
pub mod lang_inputs {
    /// `2·objects` expression channels: `oN.tx = 25*sin(frame/100 + N)` and
    /// `oN.rz = 10*o(N+1).tx + 90`.
    pub fn expression_scene(objects: usize) -> String {
        let mut src = String::with_capacity(objects * 80);
        for i in 0..objects {
            src.push_str(&format!("object o{i}\n"));
        }
        for i in 0..objects {
            src.push_str(&format!("o{i}.tx = 25*sin(frame/100 + {i})\n"));
            src.push_str(&format!("o{i}.rz = 10*o{}.tx + 90\n", (i + 1) % objects));
        }
        src
    }

    /// `objects` objects with an avar each (10 channels per object), each set, changed and
    /// driven by an expression: 100,000 channels for 10,000 objects.
    pub fn big_scene(objects: usize) -> String {
        let mut src = String::with_capacity(objects * 120);
        for i in 0..objects {
            src.push_str(&format!("object o{i} {{ avar open = 0 }}\n"));
        }
        for i in 0..objects {
            src.push_str(&format!("set position o{i} {i} 0 0 at frame 1\n"));
            src.push_str(&format!("change rotation o{i} Y by 90 from frame 1 to frame 20\n"));
            src.push_str(&format!("o{i}.ty = o{i}.open * 2 + sin(frame / 10)\n"));
        }
        src
    }
}
