//! Per-key Penner easing (`ease FAMILY [in|out|inout]`) and the `extrapolate` clause of key
//! lists: values against closed forms, equality with a `curves::Channel` built directly, and
//! the positions of the errors.

use crate::{load_ok, script, value};

fn eval_at(src: &str, ch: &str, frames: &[f64]) -> Vec<f64> {
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    frames.iter().map(|&f| value(&mut ev, ch, f)).collect()
}

/// Penner's quadratic: `u²` in, `1 − (1 − u)²` out, `2u²` / `1 − 2(1 − u)²` in-out, over a
/// span of 10 from frame 0 to 10.
#[test]
fn quad_easing_matches_the_closed_form() {
    let src = "object a\n\
               key a.tx 0 at 0 ease quad in, 10 at 10\n\
               key a.ty 0 at 0 ease quad out, 10 at 10\n\
               key a.tz 0 at 0 ease quad inout, 10 at 10\n\
               key a.sx 0 at 0 ease quad, 10 at 10\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for u in [0.1, 0.25, 0.5, 0.8] {
        let f = 10.0 * u;
        let inout = if u < 0.5 { 2.0 * u * u } else { 1.0 - 2.0 * (1.0 - u) * (1.0 - u) };
        test_support::assert_close!(value(&mut ev, "a.tx", f), 10.0 * u * u, 1e-12);
        test_support::assert_close!(
            value(&mut ev, "a.ty", f),
            10.0 * (1.0 - (1.0 - u) * (1.0 - u)),
            1e-12
        );
        test_support::assert_close!(value(&mut ev, "a.tz", f), 10.0 * inout, 1e-12);
        // Without a mode word: in-out, as `change … ease quad`.
        test_support::assert_close!(value(&mut ev, "a.sx", f), 10.0 * inout, 1e-12);
    }
    // The middle of a quad-in segment is a quarter of the span.
    test_support::assert_close!(value(&mut ev, "a.tx", 5.0), 2.5, 1e-12);
}

/// The ease of one key shapes only the segment that starts at it; the others follow `interp`.
#[test]
fn ease_is_per_key_and_combines_with_handles() {
    let src = "object a\n\
               key a.tx 0 at 0, 4 at 4 ease sine in, 8 at 8 handles vector ease cubic out, 12 at 12 interp linear\n";
    let v = eval_at(src, "a.tx", &[2.0, 5.0, 10.0]);
    test_support::assert_close!(v[0], 2.0, 1e-12);
    let u: f64 = 0.25;
    test_support::assert_close!(
        v[1],
        4.0 + 4.0 * (1.0 - (u * std::f64::consts::FRAC_PI_2).cos()),
        1e-12
    );
    test_support::assert_close!(v[2], 8.0 + 4.0 * (1.0 - (1.0f64 - 0.5).powi(3)), 1e-12);
}

/// Cycle repeats the keyed range, cycle with offset adds the range's change per period,
/// oscillate mirrors it, linear continues with the end slope, constant holds.
#[test]
fn extrapolation_modes_match_closed_forms() {
    let src = "object a\n\
               key a.tx 0 at 0, 10 at 10 extrapolate cycle\n\
               key a.ty 0 at 0, 10 at 10 extrapolate post cycle_offset\n\
               key a.tz 0 at 0, 10 at 10 extrapolate post oscillate\n\
               key a.sx 0 at 0, 10 at 10 interp linear extrapolate post linear\n\
               key a.sy 0 at 0, 10 at 10 extrapolate pre linear post constant\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for f in [10.5, 13.0, 17.25, 25.0, 99.0] {
        let r = f % 10.0;
        test_support::assert_close!(value(&mut ev, "a.tx", f), r, 1e-9);
        test_support::assert_close!(value(&mut ev, "a.ty", f), f, 1e-9);
        let period = (f / 10.0).floor() as i64;
        let osc = if period % 2 == 1 { 10.0 - r } else { r };
        test_support::assert_close!(value(&mut ev, "a.tz", f), osc, 1e-9);
        test_support::assert_close!(value(&mut ev, "a.sx", f), f, 1e-9);
        test_support::assert_close!(value(&mut ev, "a.sy", f), 10.0, 1e-12);
    }
    // A first key list that extrapolates reaches back before its first key (frame 5 is
    // frame 15 of the cycle); one that holds leaves the rest value there; a later key list's
    // pre-extrapolation stops at the statement before it.
    let v =
        eval_at("object a\nkey a.tx 5 at 10, 10 at 20 extrapolate cycle\n", "a.tx", &[5.0, 25.0]);
    assert_eq!(v, [7.5, 7.5]);
    let v = eval_at("object a\nkey a.tx 5 at 10, 10 at 20\n", "a.tx", &[5.0, 25.0]);
    assert_eq!(v, [0.0, 10.0]);
    let v = eval_at(
        "object a\nset a.tx to 3 at frame 2\nkey a.tx 5 at 10, 10 at 20 extrapolate pre linear\n",
        "a.tx",
        &[1.0, 5.0],
    );
    assert_eq!(v, [0.0, 3.0]);
    // Periodic with the keyed range's length, also for a smooth curve (inside the range; at
    // the period boundaries the cycle jumps from the last key's value to the first's).
    let src = "object a\nkey a.tx 0 at 2, 3 at 5, -1 at 9 interp smooth extrapolate cycle\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for i in 0..40 {
        let f = 2.05 + i as f64 * 0.17;
        let a = value(&mut ev, "a.tx", f);
        test_support::assert_close!(value(&mut ev, "a.tx", f + 7.0), a, 1e-9);
        test_support::assert_close!(value(&mut ev, "a.tx", f + 21.0), a, 1e-9);
    }
}

/// The script path builds exactly the channel the curves crate builds from the same keys and
/// options.
#[test]
fn eased_extrapolated_keys_equal_the_curves_crate() {
    use curves::{EaseMode, Extrapolation, HandleType as H, Key, PennerFamily as P};
    let src = "object a\n\
               key a.tx 0 at 1 ease back in, 5 at 11 handles auto ease elastic out, \
               2 at 20 handles flat, -3 at 26 interp smooth extrapolate pre oscillate post cycle_offset\n";
    let options = curves::ChannelOptions::DEFAULT
        .with_pre(Extrapolation::Oscillate { count: 0 })
        .with_post(Extrapolation::CycleOffset { count: 0 });
    let ch = curves::Channel::new(
        vec![
            Key::new(1.0, 0.0).with_ease(P::Back, EaseMode::In),
            Key::new(11.0, 5.0)
                .with_handle_types(H::Auto, H::Auto)
                .with_ease(P::Elastic, EaseMode::Out),
            Key::new(20.0, 2.0).with_handle_types(H::Flat, H::Flat),
            Key::new(26.0, -3.0),
        ],
        options,
    )
    .expect("channel");
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for i in 0..=240 {
        let f = 1.0 + i as f64 * 0.25;
        assert_eq!(value(&mut ev, "a.tx", f), ch.eval(f), "frame {f}");
    }
    // Two key lists of one channel may repeat the same extrapolation.
    let src =
        "object a\nkey a.tx 0 at 0, 1 at 4 extrapolate cycle\nkey a.tx 3 at 8 extrapolate cycle\n";
    let v = eval_at(src, "a.tx", &[10.0]);
    test_support::assert_close!(v[0], 0.5, 1e-12);
}

fn fail(src: &str) -> String {
    match script::load("e.inb", src, &scene::NoAssets) {
        Ok(_) => panic!("loaded, but errors were expected:\n{src}"),
        Err(f) => f.render(),
    }
}

#[test]
fn easing_and_extrapolation_errors_name_the_place() {
    let r = fail("object a\nkey a.tx 0 at 1 ease quadd in, 1 at 9\n");
    assert!(r.contains("e.inb:2:22") && r.contains("unknown easing `quadd`"), "{r}");
    assert!(r.contains("did you mean `quad`?"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1 ease linear, 1 at 9\n");
    assert!(r.contains("e.inb:2:22") && r.contains("Penner family"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1 ease, 1 at 9\n");
    assert!(r.contains("e.inb:2:21") && r.contains("Penner family"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate cycles\n");
    assert!(r.contains("e.inb:2:37") && r.contains("unknown extrapolation `cycles`"), "{r}");
    assert!(r.contains("did you mean `cycle`?"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate pre linear post oscilate\n");
    assert!(r.contains("e.inb:2:53") && r.contains("did you mean `oscillate`?"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate\n");
    assert!(r.contains("e.inb:2:36") && r.contains("expected an extrapolation mode"), "{r}");
    let r =
        fail("object a\nkey a.tx 0 at 1 extrapolate cycle\nkey a.tx 1 at 9 extrapolate linear\n");
    assert!(
        r.contains("e.inb:3:17") && r.contains("two different extrapolations of `a.tx`"),
        "{r}"
    );
    assert!(r.contains("e.inb:2:17") || r.contains("2 │"), "{r}");
}

/// The examples of `docs/language.md` load.
#[test]
fn easing_doc_examples_load() {
    let src = "object a\n\
               key a.tx 0 at 1 ease quad in, 10 at 11 ease bounce out, 0 at 21\n\
               key a.ty 0 at 0, 90 at 12 interp smooth extrapolate cycle\n\
               key a.tz 0 at 0, 1 at 10 interp linear extrapolate pre constant post linear\n";
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md"),
    )
    .expect("language.md");
    for line in src.lines().skip(1) {
        assert!(doc.contains(line), "{line}");
    }
    let v = eval_at(src, "a.tz", &[30.0]);
    test_support::assert_close!(v[0], 3.0, 1e-12);
}

/// `back(s)` and `elastic(a, p)` parameters against Blender 4.2's formulas
/// (`BLI_easing_back_ease_in/out`, `BLI_easing_elastic_ease_out`), written out here, over a
/// segment from 0 at frame 0 to 10 at frame 10 (`u = f/10`).
#[test]
fn back_and_elastic_parameters_match_the_closed_forms() {
    use std::f64::consts::PI;
    let src = "object a\n\
               key a.tx 0 at 0 ease back(3) in, 10 at 10\n\
               key a.ty 0 at 0 ease back(2.5) out, 10 at 10\n\
               key a.tz 0 at 0 ease elastic(12, 2.5) out, 10 at 10\n\
               change a.sx by 10 from 0 to 10 ease back(0.5) in\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for u in [0.05, 0.25, 0.5, 0.73, 0.9] {
        let f = 10.0 * u;
        // back in: c·u²((s+1)u − s); back out: c·(w²((s+1)w + s) + 1), w = u − 1.
        let back_in = |s: f64| 10.0 * u * u * ((s + 1.0) * u - s);
        let w = u - 1.0;
        test_support::assert_close!(value(&mut ev, "a.tx", f), back_in(3.0), 1e-12);
        test_support::assert_close!(
            value(&mut ev, "a.ty", f),
            10.0 * (w * w * (3.5 * w + 2.5) + 1.0),
            1e-12
        );
        // elastic out with amplitude a ≥ |c|: b + c − a·2^(−10u)·sin((u·d + s)·2π/p),
        // s = p/(2π)·asin(c/a).
        let (a, p) = (12.0, 2.5);
        let s = p / (2.0 * PI) * (10.0f64 / a).asin();
        let el = 10.0 - a * (-10.0 * u).exp2() * ((u * 10.0 + s) * 2.0 * PI / p).sin();
        test_support::assert_close!(value(&mut ev, "a.tz", f), el, 1e-12);
        // On top of the rest scale 1.
        test_support::assert_close!(value(&mut ev, "a.sx", f), 1.0 + back_in(0.5), 1e-12);
    }
    // The doc's example: back(3) in at the middle is 10·¼·(2 − 3) = −2.5.
    test_support::assert_close!(value(&mut ev, "a.tx", 5.0), -2.5, 1e-12);
    // The default overshoot differs: the parameter is used.
    let plain = eval_at("object a\nkey a.tx 0 at 0 ease back in, 10 at 10\n", "a.tx", &[5.0]);
    test_support::assert_close!(plain[0], 10.0 * 0.25 * (2.70158 * 0.5 - 1.70158), 1e-12);
}

/// An elastic with an amplitude below the change (Blender fades the oscillation in) and a
/// default period, equal to the curves crate's channel with those parameters.
#[test]
fn elastic_parameters_equal_the_curves_crate() {
    use curves::{EaseMode, Key, PennerFamily, PennerParams};
    let src = "object a\nkey a.tx 0 at 0 ease elastic(4) in, 10 at 10 ease elastic(20, 0) inout, 0 at 30\n";
    let ch = curves::Channel::from_keys(vec![
        Key::new(0.0, 0.0)
            .with_ease(PennerFamily::Elastic, EaseMode::In)
            .with_params(PennerParams { amplitude: 4.0, ..PennerParams::DEFAULT }),
        Key::new(10.0, 10.0)
            .with_ease(PennerFamily::Elastic, EaseMode::InOut)
            .with_params(PennerParams { amplitude: 20.0, period: 0.0, ..PennerParams::DEFAULT }),
        Key::new(30.0, 0.0),
    ])
    .expect("channel");
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for i in 0..=120 {
        let f = i as f64 * 0.25;
        assert_eq!(value(&mut ev, "a.tx", f), ch.eval(f), "frame {f}");
    }
}

/// Counted cycles (Blender's Cycles modifier counts) and `sloped`, against closed forms on a
/// linear key list from 0 at frame 0 to 1 at frame 10.
#[test]
fn counted_cycles_and_sloped_match_closed_forms() {
    let src = "object a\n\
               key a.tx 0 at 0, 1 at 10 extrapolate post cycle 2\n\
               key a.ty 0 at 0, 1 at 10 extrapolate pre cycle_offset 1 post oscillate 1\n\
               key a.tz 0 at 0, 1 at 10 extrapolate pre sloped -0.5 post sloped (1/4)\n\
               key a.sx 0 at 0, 1 at 10 interp linear extrapolate pre sloped -0.5 post cycle_offset 2\n\
               key a.sy 0 at 0, 1 at 10 extrapolate oscillate 0\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    let mut at = |ch: &str, f: f64| value(&mut ev, ch, f);
    // Two repetitions after frame 10 (u = (f mod 10)/10), then the last key's value.
    for (f, v) in [(13.0, 0.3), (25.0, 0.5), (30.0, 1.0), (31.0, 1.0), (60.0, 1.0)] {
        test_support::assert_close!(at("a.tx", f), v, 1e-12);
    }
    // Before: one repetition shifted down by the range's change, then the first key's value;
    // after: one backward pass, then the last key's value (Blender: plain extrapolation).
    for (f, v) in [(-3.0, -0.3), (-10.0, -1.0), (-11.0, 0.0), (-40.0, 0.0)] {
        test_support::assert_close!(at("a.ty", f), v, 1e-12);
    }
    for (f, v) in [(12.0, 0.8), (19.0, 0.1), (21.0, 1.0), (50.0, 1.0)] {
        test_support::assert_close!(at("a.ty", f), v, 1e-12);
    }
    // Lines through the end keys: v = −0.5·f before 0, 1 + (f − 10)/4 after 10.
    for f in [-7.0, -0.5] {
        test_support::assert_close!(at("a.tz", f), -0.5 * f, 1e-12);
    }
    for f in [10.5, 14.0, 100.0] {
        test_support::assert_close!(at("a.tz", f), 1.0 + (f - 10.0) / 4.0, 1e-12);
    }
    // The doc's example.
    for (f, v) in [(-5.0, 2.5), (15.0, 1.5), (25.0, 2.5), (30.0, 3.0), (30.5, 1.0)] {
        test_support::assert_close!(at("a.sx", f), v, 1e-12);
    }
    // A count of 0 is forever.
    test_support::assert_close!(at("a.sy", 1013.0), 0.7, 1e-9);
}

/// Counted cycles equal the curves crate's channel with Blender's Cycles modifier, smooth
/// keys included (auto handles at the end keys are flat, as with constant extrapolation).
#[test]
fn counted_cycles_equal_the_curves_crate() {
    use curves::{ChannelOptions, CycleMode, Extrapolation, Interpolation, Key, Modifier};
    let src = "object a\nkey a.tx 0 at 0, 4 at 6, 1 at 10 interp smooth extrapolate pre oscillate 3 post linear\n";
    let keys = vec![
        Key::new(0.0, 0.0).with_interpolation(Interpolation::Bezier),
        Key::new(6.0, 4.0).with_interpolation(Interpolation::Bezier),
        Key::new(10.0, 1.0).with_interpolation(Interpolation::Bezier),
    ];
    let options =
        ChannelOptions::DEFAULT.with_post(Extrapolation::Linear).with_modifier(Modifier::Cycles {
            before: CycleMode::Mirror,
            after: CycleMode::None,
            count_before: 3,
            count_after: 0,
        });
    let ch = curves::Channel::new(keys, options).expect("channel");
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for i in 0..=200 {
        let f = -40.0 + i as f64 * 0.3;
        assert_eq!(value(&mut ev, "a.tx", f), ch.eval(f), "frame {f}");
    }
}

#[test]
fn parameter_and_count_errors_name_the_place() {
    let r = fail("object a\nkey a.tx 0 at 1 ease quad(2) in, 1 at 9\n");
    assert!(r.contains("e.inb:2:26") && r.contains("`quad` takes no parameters"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1 ease back(-1), 1 at 9\n");
    assert!(r.contains("e.inb:2:26") && r.contains("overshoot of `back` must be"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1 ease elastic(1, 2, 3), 1 at 9\n");
    assert!(r.contains("e.inb:2:29") && r.contains("at most two parameters"), "{r}");
    let r = fail("object a\nchange a.tx by 1 from 1 to 9 ease back(1, 2) in\n");
    assert!(r.contains("e.inb:2:35") && r.contains("`back` takes one parameter"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate cycle 2.5\n");
    assert!(r.contains("e.inb:2:43") && r.contains("whole number"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate post sloped\n");
    assert!(r.contains("e.inb:2:42") && r.contains("`sloped` needs its slope"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 extrapolate pre linear 2 post cycle\n");
    assert!(r.contains("e.inb:2:48") && r.contains("`linear` takes no number"), "{r}");
}

/// The parameter and count examples of `docs/language.md` load and give the stated values.
#[test]
fn parameter_doc_examples_load() {
    let lines = [
        "key a.ty 0 at 1 ease back(3) in, 10 at 11 ease elastic(12, 2.5) out, 0 at 21",
        "key a.sx 0 at 0, 1 at 10 interp linear extrapolate pre sloped -0.5 post cycle_offset 2",
    ];
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md"),
    )
    .expect("language.md");
    for l in lines {
        assert!(doc.contains(l), "{l}");
    }
    let src = format!("object a\n{}\n{}\n", lines[0], lines[1]);
    test_support::assert_close!(eval_at(&src, "a.ty", &[6.0])[0], -2.5, 1e-12);
}
