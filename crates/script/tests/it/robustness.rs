//! Determinism, random access, permutation invariance, nodes, cameras, and no panics on bad
//! input (including the fuzz regressions in `tests/fuzz_regressions/`).

use proptest::prelude::*;

use crate::{load_ok, script, value};

const STATEFUL: &str = "object a\nobject b\nobject c\n\
    expression { init { a.tx = 1 } a.tx = prev(a.tx) * 1.01 + sin(frame) }\n\
    expression { state s = 0\n s = s + random(frame) - 0.5\n b.tx = s + noise(frame * 0.1) }\n\
    c.tx = a.tx + b.tx * 2\n";

#[test]
fn random_access_equals_sequential_run() {
    let l = load_ok(STATEFUL);
    let ids: Vec<_> =
        ["a.tx", "b.tx", "c.tx"].iter().map(|n| l.scene.channel(n).unwrap()).collect();
    let mut seq = scene::Evaluator::new(l.scene);
    let forward: Vec<Vec<u64>> = (1..=200)
        .map(|f| {
            let fr = seq.evaluate(f64::from(f)).unwrap();
            ids.iter().map(|&i| fr.value(i).to_bits()).collect()
        })
        .collect();
    let l = load_ok(STATEFUL);
    let mut rnd = scene::Evaluator::new(l.scene);
    for f in [200, 7, 150, 33, 32, 1, 199, 64, 65, 100] {
        let fr = rnd.evaluate(f64::from(f)).unwrap();
        let got: Vec<u64> = ids.iter().map(|&i| fr.value(i).to_bits()).collect();
        assert_eq!(got, forward[f as usize - 1], "frame {f}");
    }
    // A jump costs at most one checkpoint interval of replay.
    let before = rnd.stats.steps.load(std::sync::atomic::Ordering::Relaxed);
    rnd.evaluate(90.0).unwrap();
    let after = rnd.stats.steps.load(std::sync::atomic::Ordering::Relaxed);
    assert!(after - before <= scene::CHECKPOINT_INTERVAL as usize, "{}", after - before);
}

#[test]
fn results_are_bit_identical_at_any_thread_count() {
    let src = "object a\nobject b\nkey a.tx 0 at 1, 5 at 50 interp smooth\nb.ty = noise(a.tx, frame * 0.3) + random(frame, 2) * a.tx\n";
    let frames: Vec<f64> = (1..=120).map(f64::from).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut ev = scene::Evaluator::new(load_ok(src).scene);
            let v = ev.values_many(&frames).unwrap();
            v.into_iter().flatten().map(f64::to_bits).collect::<Vec<u64>>()
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(4));
}

#[test]
fn values_many_into_reuses_rows_and_equals_values() {
    let stateless =
        "object a\nobject b\nkey a.tx 0 at 1, 5 at 50 interp smooth\nb.ty = sin(frame) * a.tx\n";
    for src in [stateless, STATEFUL] {
        let frames: Vec<f64> = [9, 1, 40, 3, 3, 120].map(f64::from).to_vec();
        let mut ev = scene::Evaluator::new(load_ok(src).scene);
        let want: Vec<Vec<u64>> = frames
            .iter()
            .map(|&f| ev.values(f).unwrap().into_iter().map(f64::to_bits).collect())
            .collect();
        // Rows left from earlier calls, too many and too long or too short, are reused.
        let mut rows = vec![vec![7.0; 3]; 9];
        rows[1] = vec![1.0; 500];
        for frames_now in [&frames[..], &frames[..2], &frames[..]] {
            ev.values_many_into(frames_now, &mut rows).unwrap();
            let got: Vec<Vec<u64>> =
                rows.iter().map(|r| r.iter().map(|v| v.to_bits()).collect()).collect();
            assert_eq!(got, want[..frames_now.len()], "{src}");
        }
        assert_eq!(ev.values_many(&frames).unwrap(), rows);
    }
}

#[test]
fn statement_order_never_matters() {
    let lines = [
        "change a.tx by 4 from frame 5 to frame 9 ease sine",
        "change a.tx to 10 from frame 1 to frame 11",
        "set a.tx to 2 at frame 1",
        "change a.tx by -1 from 3 to 7 ease smooth",
        "change a.tx to 0 from 11 to 20 ease out",
        "change rotation a Y by 90 from frame 1 to frame 30",
        "set rotation a Y to 45 at frame 2",
    ];
    let eval = |order: &[usize]| {
        let mut src = String::from("object a\n");
        for &i in order {
            src.push_str(lines[i]);
            src.push('\n');
        }
        let mut ev = scene::Evaluator::new(load_ok(&src).scene);
        (0..=32)
            .flat_map(|f| {
                let fr = ev.evaluate(f64::from(f)).unwrap();
                [fr.values[0].to_bits(), fr.values[4].to_bits()]
            })
            .collect::<Vec<u64>>()
    };
    let base = eval(&[0, 1, 2, 3, 4, 5, 6]);
    for perm in [[6, 5, 4, 3, 2, 1, 0], [2, 0, 4, 6, 1, 3, 5], [3, 6, 0, 2, 5, 1, 4]] {
        assert_eq!(base, eval(&perm));
    }
}

#[test]
fn time_shifted_reads_and_functions_of_time() {
    let src = "object a\nobject b\na.tx = frame * 2\nb.tx = a.tx@(frame - 5) + a.tx@10\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    // a(f) = 2f: b(20) = a(15) + a(10) = 30 + 20.
    assert_eq!(value(&mut ev, "b.tx", 20.0), 50.0);
    // Stateless scenes take fractional frames.
    assert_eq!(value(&mut ev, "a.tx", 2.5), 5.0);
}

#[test]
fn nodes_pull_cache_and_dirty_propagation() {
    let src = "object ball { geometry moved }\n\
               node base = icosphere(radius: 2, detail: 1)\n\
               node moved = transform(base, tx: frame, sy: 2)\n\
               node still = transform(base, tz: 5)\n\
               output still as \"fixed\"\n";
    let l = load_ok(src);
    let mut ev = scene::Evaluator::new(l.scene);
    let f1 = ev.evaluate(1.0).unwrap();
    let g = f1.objects[0].geometry.clone().unwrap();
    // The icosphere has radius 2; translated by frame in x and scaled 2 in y.
    let bb = g.aabb();
    assert!((bb.min.x - (1.0 - 2.0)).abs() < 1e-12 && (bb.max.y - 4.0).abs() < 1e-12, "{bb:?}");
    let evals =
        |ev: &scene::Evaluator| ev.stats.node_evals.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(evals(&ev), 3);
    ev.evaluate(2.0).unwrap();
    // Only the time-dependent node is recomputed; the sphere and `still` are cached.
    assert_eq!(evals(&ev), 4);
    ev.evaluate(2.0).unwrap();
    assert_eq!(evals(&ev), 4);
    // Editing the sphere dirties its downstream closure: base, moved, still.
    let base = ev.scene().nodes.find("base").unwrap();
    ev.set_node_input(base, 0, scene::Value::Scalar(3.0));
    let f3 = ev.evaluate(2.0).unwrap();
    assert_eq!(evals(&ev), 7);
    let fixed = f3.outputs.iter().find(|o| o.0 == "fixed").unwrap();
    let m = fixed.1.as_mesh().unwrap();
    assert!((m.aabb().max.z - 8.0).abs() < 1e-12);
}

#[test]
fn camera_and_scene_parameters_reach_the_frame() {
    let src = "fps 30\nimage 320 200\nbackground 0.1 0.2 0.3\nobject target { tx = 4 }\n\
               camera cam { position 0 0 10; look at target; fov 50 }\n\
               change cam.fov to 20 from 1 to 11\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    let f = ev.evaluate(6.0).unwrap();
    assert_eq!(f.fps, 30.0);
    assert_eq!(f.image_size, (320, 200));
    assert_eq!(f.background, [0.1, 0.2, 0.3, 1.0]);
    let cam = f.camera.unwrap();
    assert_eq!(cam.eye, geom::DVec3::new(0.0, 0.0, 10.0));
    assert_eq!(cam.target, Some(geom::DVec3::new(4.0, 0.0, 0.0)));
    assert!((cam.fov_y - 35f64.to_radians()).abs() < 1e-12);
    // The view matrix maps the target onto the −Z axis.
    let t = cam.view.transform_point3(geom::DVec3::new(4.0, 0.0, 0.0));
    assert!(t.x.abs() < 1e-12 && t.y.abs() < 1e-12 && t.z < 0.0, "{t}");
}

#[test]
fn fuzz_regressions_do_not_panic() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut n = 0;
    for e in std::fs::read_dir(dir).expect("regressions") {
        let bytes = std::fs::read(e.expect("entry").path()).expect("read");
        let text = String::from_utf8_lossy(&bytes);
        let _ = script::load("fuzz.inb", &text, &scene::NoAssets);
        n += 1;
    }
    assert!(n >= 1);
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let src = format!("object a\na.tx = {}1{}\n", "(".repeat(5000), ")".repeat(5000));
    let f = script::load("deep.inb", &src, &scene::NoAssets).unwrap_err();
    assert!(f.render().contains("nesting too deep"));
    let src = format!("object a\na.tx = {}1\n", "-".repeat(100_000));
    assert!(script::load("deep.inb", &src, &scene::NoAssets).is_err());
}

const WORDS: &[&str] = &[
    "object",
    "a",
    "b",
    "set",
    "change",
    "position",
    "rotation",
    "X",
    "[",
    "]",
    "to",
    "by",
    "at",
    "frame",
    "from",
    "1",
    "2.5",
    "-",
    "(",
    ")",
    "{",
    "}",
    "\n",
    "=",
    "a.tx",
    "b.ty",
    "prev",
    "@",
    "expression",
    "if",
    "else",
    "init",
    "state",
    "actor",
    "on",
    "every",
    "send",
    "key",
    ",",
    "repeat",
    "every",
    "node",
    "rhai",
    "setup",
    "\"x\"",
    "^",
    "*",
    "/",
    "%",
    "let",
    "d",
    "ease",
    "sine",
    ";",
    "..",
    "fps",
    "0",
    "1e400",
    "?",
    ":",
    "#",
    "//",
    "avar",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn token_soup_never_panics(picks in proptest::collection::vec(0usize..WORDS.len(), 0..60)) {
        let src: Vec<&str> = picks.iter().map(|&i| WORDS[i]).collect();
        let text = src.join(" ");
        if let Ok(l) = script::load("soup.inb", &text, &scene::NoAssets) {
            let mut ev = scene::Evaluator::new(l.scene);
            let _ = ev.evaluate(3.0);
        }
    }

    #[test]
    fn bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = script::load("bytes.inb", &text, &scene::NoAssets);
    }
}
