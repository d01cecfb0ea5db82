#![expect(missing_docs, reason = "criterion_group! generates undocumented functions")]
//! Key-frame channels (issue 3): random-time and sequential evaluation of linear, Hermite and
//! 2D-Bezier channels, batch sampling, handle recalculation of 10,000 keys, and the same modes
//! in the `splines` crate side by side.
//!
//! Run: `cargo bench -p inbetween-benches --bench curves`. Throughput is in evaluations/s.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use curves::{AutoSmoothing, Channel, ChannelOptions, HandleType, Interpolation, Key};
use geom::DVec2;

/// Deterministic pseudo-random numbers in [0, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

const BATCH: usize = 4096;

fn key_data(n: usize, rng: &mut Rng) -> Vec<(f64, f64)> {
    let mut t = 0.0;
    (0..n)
        .map(|_| {
            t += 0.5 + 2.0 * rng.next();
            (t, 10.0 * rng.next() - 5.0)
        })
        .collect()
}

fn linear(data: &[(f64, f64)]) -> Channel {
    Channel::new(data.iter().map(|&(t, v)| Key::linear(t, v)).collect(), ChannelOptions::DEFAULT)
        .unwrap()
}

/// Auto handles with the continuous-acceleration solve: every handle at ⅓, i.e. Hermite.
fn hermite(data: &[(f64, f64)]) -> Channel {
    let keys = data
        .iter()
        .map(|&(t, v)| Key::new(t, v).with_handle_types(HandleType::Auto, HandleType::Auto))
        .collect();
    Channel::new(keys, ChannelOptions::DEFAULT).unwrap()
}

/// Free 2D handles of random widths (a root solve per evaluation).
fn bezier(data: &[(f64, f64)], rng: &mut Rng) -> Channel {
    let keys = data
        .iter()
        .map(|&(t, v)| {
            let (wl, wr) = (0.1 + 0.8 * rng.next(), 0.1 + 0.8 * rng.next());
            Key::new(t, v).with_free_handles(
                DVec2::new(t - wl, v - rng.next()),
                DVec2::new(t + wr, v + rng.next()),
            )
        })
        .collect();
    Channel::new(keys, ChannelOptions::DEFAULT).unwrap()
}

fn splines_of(
    data: &[(f64, f64)],
    interp: splines::Interpolation<f64, f64>,
) -> splines::Spline<f64, f64> {
    splines::Spline::from_vec(data.iter().map(|&(t, v)| splines::Key::new(t, v, interp)).collect())
}

fn random_times(data: &[(f64, f64)], rng: &mut Rng) -> Vec<f64> {
    let (t0, t1) = (data[0].0, data[data.len() - 1].0);
    (0..BATCH).map(|_| t0 + (t1 - t0) * rng.next()).collect()
}

fn sorted_times(data: &[(f64, f64)]) -> Vec<f64> {
    let (t0, t1) = (data[0].0, data[data.len() - 1].0);
    (0..BATCH).map(|i| t0 + (t1 - t0) * i as f64 / BATCH as f64).collect()
}

fn eval_random(c: &mut Criterion) {
    let mut g = c.benchmark_group("curve_eval_random");
    g.throughput(Throughput::Elements(BATCH as u64));
    for n in [8usize, 1000] {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ n as u64);
        let data = key_data(n, &mut rng);
        let times = random_times(&data, &mut rng);
        let lin = linear(&data);
        let her = hermite(&data);
        let bez = bezier(&data, &mut rng);
        for (name, ch) in [("linear", &lin), ("hermite", &her), ("bezier2d", &bez)] {
            g.bench_with_input(BenchmarkId::new(name, n), &times, |b, ts| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for &t in ts {
                        acc += ch.eval(black_box(t));
                    }
                    acc
                })
            });
        }
        let s_lin = splines_of(&data, splines::Interpolation::Linear);
        let s_cr = splines_of(&data, splines::Interpolation::CatmullRom);
        let s_bez = splines_of(&data, splines::Interpolation::Bezier(0.5));
        for (name, s) in [
            ("splines_linear", &s_lin),
            ("splines_catmull_rom", &s_cr),
            ("splines_bezier1d", &s_bez),
        ] {
            g.bench_with_input(BenchmarkId::new(name, n), &times, |b, ts| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for &t in ts {
                        acc += s.clamped_sample(black_box(t)).unwrap_or(0.0);
                    }
                    acc
                })
            });
        }
        // Our Catmull-Rom (Maya spline tangents, non-weighted = Hermite) for the side-by-side.
        let cr = Channel::new(
            data.iter()
                .map(|&(t, v)| {
                    Key::new(t, v).with_handle_types(HandleType::Spline, HandleType::Spline)
                })
                .collect(),
            ChannelOptions::DEFAULT.with_weighted(false),
        )
        .unwrap();
        g.bench_with_input(BenchmarkId::new("catmull_rom", n), &times, |b, ts| {
            b.iter(|| {
                let mut acc = 0.0;
                for &t in ts {
                    acc += cr.eval(black_box(t));
                }
                acc
            })
        });
    }
    g.finish();
}

fn eval_sequential(c: &mut Criterion) {
    let mut g = c.benchmark_group("curve_eval_sequential");
    g.throughput(Throughput::Elements(BATCH as u64));
    let mut rng = Rng(7);
    let data = key_data(8, &mut rng);
    let times = sorted_times(&data);
    let her = hermite(&data);
    let bez = bezier(&data, &mut rng);
    let mut out = vec![0.0; BATCH];
    g.bench_function("hermite_cursor_8", |b| {
        b.iter(|| {
            let mut cur = her.cursor();
            let mut acc = 0.0;
            for &t in &times {
                acc += cur.eval(black_box(t));
            }
            acc
        })
    });
    g.bench_function("hermite_eval_many_8", |b| {
        b.iter(|| her.eval_many(black_box(&times), &mut out))
    });
    g.bench_function("bezier2d_cursor_8", |b| {
        b.iter(|| {
            let mut cur = bez.cursor();
            let mut acc = 0.0;
            for &t in &times {
                acc += cur.eval(black_box(t));
            }
            acc
        })
    });
    g.finish();
}

fn recalc(c: &mut Criterion) {
    let mut g = c.benchmark_group("curve_handles");
    let mut rng = Rng(11);
    let data = key_data(10_000, &mut rng);
    for (name, ty) in [("auto_clamped", HandleType::AutoClamped), ("auto", HandleType::Auto)] {
        let keys: Vec<Key> =
            data.iter().map(|&(t, v)| Key::new(t, v).with_handle_types(ty, ty)).collect();
        let opts = ChannelOptions::DEFAULT.with_auto_smoothing(AutoSmoothing::ContAccel);
        g.bench_function(BenchmarkId::new(format!("cont_accel_{name}"), 10_000), |b| {
            b.iter(|| Channel::new(black_box(keys.clone()), opts.clone()).unwrap())
        });
    }
    let _ = Interpolation::Bezier;
    g.finish();
}

criterion_group!(benches, eval_random, eval_sequential, recalc);
criterion_main!(benches);
