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
