//! The animation language against the engines measured in `anchors/lang/bench` (Lua 5.4
//! through mlua, Rhai), in one run, with the same scene and the same expressions:
//!
//! - E1: `tx = 25*sin(frame/100)`;
//! - E2 (bound input): `rz = 10*other_tx + 90`, the host passes the other object's `tx`.
//!
//! N objects × F frames (default 10,000 × 100), best of 5. Then the scene-level targets:
//! 10,000 expression channels × 100 frames through `scene::Evaluator` on one thread
//! (scheduling included), and loading, checking and building a 100,000-channel scene.
//!
//! `cargo bench -p inbetween-benches --bench lang` (set `LANG_BENCH_N`, `LANG_BENCH_FRAMES`).

use std::hint::black_box;
use std::time::Instant;

fn env(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// Runs E1 and E2 over the scene; returns (ns per E1, ns per E2, checksum).
fn run_scene(
    n: usize,
    frames: usize,
    mut e1: impl FnMut(f64) -> f64,
    mut e2: impl FnMut(f64) -> f64,
) -> (f64, f64, f64) {
    let mut tx = vec![0.0f64; n];
    let mut rz = vec![0.0f64; n];
    let (mut t1, mut t2) = (0.0, 0.0);
    for f in 1..=frames {
        let frame = f as f64;
        let s = Instant::now();
        for v in tx.iter_mut() {
            *v = e1(black_box(frame));
        }
        t1 += s.elapsed().as_secs_f64();
        let s = Instant::now();
        for (i, r) in rz.iter_mut().enumerate() {
            *r = e2(black_box(tx[(i + 1) % n]));
        }
        t2 += s.elapsed().as_secs_f64();
    }
    let evals = (n * frames) as f64;
    (t1 * 1e9 / evals, t2 * 1e9 / evals, rz.iter().sum::<f64>() + tx.iter().sum::<f64>())
}

fn best(reps: usize, mut f: impl FnMut() -> (f64, f64, f64)) -> (f64, f64, f64) {
    let mut b = (f64::MAX, f64::MAX, 0.0);
    for _ in 0..reps {
        let r = f();
        b.0 = b.0.min(r.0);
        b.1 = b.1.min(r.1);
        b.2 = r.2;
    }
    b
}

fn main() {
    let n = env("LANG_BENCH_N", 10_000);
    let frames = env("LANG_BENCH_FRAMES", 100);
    let reps = env("LANG_BENCH_REPS", 5);
    // One thread for every measurement.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| run(n, frames, reps));
}

fn run(n: usize, frames: usize, reps: usize) {
    println!("# {n} objects × {frames} frames, best of {reps}, one thread\n");
    let mut rows: Vec<(&str, f64, f64, f64)> = Vec::new();

    // Plain Rust closures: the harness floor.
    let r = best(reps, || run_scene(n, frames, |f| 25.0 * (f / 100.0).sin(), |o| 10.0 * o + 90.0));
    rows.push(("Rust closure (harness floor)", r.0, r.1, r.2));

    // Tier 1.
    let e1 = script::compile_expression("25*sin(frame/100)", &[]).expect("E1");
    let e2 = script::compile_expression("10*other_tx + 90", &["other_tx"]).expect("E2");
    let r =
        best(reps, || run_scene(n, frames, |f| e1.eval(f, &mut []), |o| e2.eval(0.0, &mut [o])));
    rows.push(("inbetween tier 1", r.0, r.1, r.2));

    // Lua 5.4 (mlua, vendored), as in the anchor bench: only math/string/table.
    {
        use mlua::{Function, Lua, LuaOptions, StdLib};
        let lua =
            Lua::new_with(StdLib::MATH | StdLib::STRING | StdLib::TABLE, LuaOptions::default())
                .expect("lua");
        let sin: Function =
            lua.globals().get::<mlua::Table>("math").and_then(|m| m.get("sin")).expect("sin");
        lua.globals().set("sin", sin).expect("set");
        let wrap = |params: &str, body: &str| {
            lua.load(format!("local sin = sin\nreturn function({params}) return {body} end"))
                .eval::<Function>()
                .expect("lua compile")
        };
        let l1 = wrap("frame", "25*sin(frame/100)");
        let l2 = wrap("other_tx", "10*other_tx + 90");
        let r = best(reps, || {
            run_scene(
                n,
                frames,
                |f| l1.call::<f64>(f).unwrap_or(f64::NAN),
                |o| l2.call::<f64>(o).unwrap_or(f64::NAN),
            )
        });
        rows.push(("Lua 5.4 (mlua 0.12, vendored)", r.0, r.1, r.2));
    }

    // Rhai, as in the anchor bench: compiled expression ASTs with a reused scope.
    {
        use rhai::{Engine, Scope};
        let mut engine = Engine::new();
        engine.set_max_operations(1_000_000);
        let a1 = engine.compile_expression("25*sin(frame/100)").expect("rhai E1");
        let a2 = engine.compile_expression("10*other_tx + 90").expect("rhai E2");
        let r = best(reps, || {
            let mut s1 = Scope::new();
            s1.push("frame", 0.0f64);
            let mut s2 = Scope::new();
            s2.push("other_tx", 0.0f64);
            run_scene(
                n,
                frames,
                |f| {
                    s1.set_value("frame", f);
                    engine.eval_ast_with_scope::<f64>(&mut s1, &a1).unwrap_or(f64::NAN)
                },
                |o| {
                    s2.set_value("other_tx", o);
                    engine.eval_ast_with_scope::<f64>(&mut s2, &a2).unwrap_or(f64::NAN)
                },
            )
        });
        rows.push(("Rhai 1.x", r.0, r.1, r.2));
    }

    let ours = rows[1];
    println!(
        "| engine | E1 `25*sin(frame/100)` ns/eval | E2 `10*other_tx + 90` ns/eval | E1 ratio to tier 1 | E2 ratio to tier 1 | checksum |"
    );
    println!("|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:.2} | {:.2} | {:.1}× | {:.1}× | {:.6} |",
            r.0,
            r.1,
            r.2,
            r.1 / ours.1,
            r.2 / ours.2,
            r.3
        );
    }
    println!();

    // Scene level: 10,000 expression channels × 100 frames, scheduling and cache writes included.
    let objects = 5_000;
    let src = inbetween_benches::lang_inputs::expression_scene(objects);
    let loaded = script::load("bench.inb", &src, &scene::NoAssets).expect("scene");
    let frame_list: Vec<f64> = (1..=100).map(f64::from).collect();
    let mut ev = scene::Evaluator::new(loaded.scene);
    let mut best_ms = f64::MAX;
    let mut check = 0.0;
    for _ in 0..reps {
        let t = Instant::now();
        let v = ev.values_many(&frame_list).expect("eval");
        best_ms = best_ms.min(t.elapsed().as_secs_f64() * 1e3);
        check = v.iter().map(|r| r[5]).sum::<f64>();
    }
    // Re-evaluation into the same rows (the editor's case): no fresh memory per row.
    let mut rows = Vec::new();
    let mut warm_ms = f64::MAX;
    for _ in 0..reps + 1 {
        let t = Instant::now();
        ev.values_many_into(&frame_list, &mut rows).expect("eval");
        warm_ms = warm_ms.min(t.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "scene: {} expression channels × 100 frames on one thread: {best_ms:.2} ms with fresh rows, {warm_ms:.2} ms into the same rows (target ≤ 30 ms; checksum {check:.6})",
        2 * objects
    );

    // Load, check and build a 100,000-channel scene.
    let objects = 10_000;
    let src = inbetween_benches::lang_inputs::big_scene(objects);
    let mut best_ms = f64::MAX;
    let mut channels = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let loaded = script::load("big.inb", &src, &scene::NoAssets).expect("big scene");
        best_ms = best_ms.min(t.elapsed().as_secs_f64() * 1e3);
        channels = loaded.scene.channels.len();
        black_box(loaded);
    }
    println!(
        "load + check + build: {channels} channels, {} statements: {best_ms:.1} ms (target ≤ 200 ms)",
        3 * objects
    );
}
