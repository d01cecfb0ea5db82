//! Bézier handles of `key` lists (`handles …`): the script path against Blender 4.2's output
//! for the curves crate's anchor examples, against the curves crate on the same keys, and
//! the errors of bad clauses.

use crate::{load_ok, script, value};

/// The `.out.json` of a committed Blender anchor example of the curves crate.
fn blender_samples(name: &str) -> Vec<(f64, f64)> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../curves/tests/data/examples")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v["samples"]
        .as_array()
        .expect("samples")
        .iter()
        .map(|s| (s[0].as_f64().expect("t"), s[1].as_f64().expect("v")))
        .collect()
}

/// `|Δ| ≤ 1e-3·max(1, |v|)`: the curves crate's bound for its exact f64 mode against Blender's
/// f32 (`crates/curves/tests/it/blender.rs`, `EXACT_TOL`).
fn check_against(src: &str, golden: &str, range: (f64, f64)) {
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    let mut n = 0;
    for (t, want) in blender_samples(golden) {
        if t < range.0 || t > range.1 {
            continue;
        }
        let got = value(&mut ev, "a.tx", t);
        assert!(
            (got - want).abs() <= 1e-3 * want.abs().max(1.0),
            "{golden} at {t}: {got} vs Blender {want}"
        );
        n += 1;
    }
    assert!(n > 100, "{n} samples compared");
}

/// Example 02: auto, auto-clamped and vector handles over uneven spacing, continuous
/// acceleration smoothing and constant extrapolation (the language's defaults), sampled
/// from frame −4 to 38 by Blender.
#[test]
fn handles_auto_and_vector_match_blender() {
    let src = "object a\n\
               key a.tx 0 at 1 handles auto, 3 at 4 handles auto, 4 at 13 handles auto_clamped, \
               -2 at 15, -1 at 18 handles vector, 6 at 30 handles auto, 6.5 at 33 handles auto \
               interp smooth\n";
    check_against(src, "02_auto_cont_accel.out.json", (-4.0, 38.0));
}

/// Example 03: free and aligned handles (one pair long enough for Blender's handle-length
/// correction), a constant and a linear segment; within the keys (the example extrapolates
/// linearly, key lists hold their end values). The keys of one channel from several
/// statements form one curve, which gives each segment its own interpolation.
#[test]
fn handles_free_and_aligned_match_blender() {
    let src = "object a\n\
               # Blender: key (0, 0) with handles (-2, -1) (8, 0), …\n\
               key a.tx 0 at 0 handles (-2, -1) (8, 0), 10 at 10 handles free (-9, 2) (2, -1), \
               2 at 24 handles (-1, 3) (2, 1), 5 at 30 handles (-2, 0) (1, 1) interp bezier\n\
               key a.tx 4 at 16 handles aligned (-2, 2) (1, -3) interp step\n\
               key a.tx 7 at 20\n";
    check_against(src, "03_free_handles_modes.out.json", (0.0, 30.0));
}

/// The script path builds exactly the curve the curves crate builds from the same keys.
#[test]
fn handles_equal_the_curves_crate() {
    use curves::{HandleType as H, Key};
    use geom::DVec2;
    let src = "object a\nlet w = 3\n\
               key a.tx 0 at 1 handles vector free (0, 0) (w, 2), 5 at 11 handles aligned (-2, -1) (4, 0), \
               2 at 20 handles flat interp smooth\n";
    let ch = curves::Channel::from_keys(vec![
        Key::new(1.0, 0.0)
            .with_handle_types(H::Vector, H::Free)
            .with_handles(DVec2::new(1.0, 0.0), DVec2::new(4.0, 2.0)),
        Key::new(11.0, 5.0)
            .with_handle_types(H::Aligned, H::Aligned)
            .with_handles(DVec2::new(9.0, 4.0), DVec2::new(15.0, 5.0)),
        Key::new(20.0, 2.0).with_handle_types(H::Flat, H::Flat),
    ])
    .expect("channel");
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    for i in 0..=100 {
        let f = i as f64 * 0.25;
        assert_eq!(value(&mut ev, "a.tx", f), ch.eval(f), "frame {f}");
    }
    // Handle offsets survive `repeat`: each copy is the same curve shifted.
    let rep = "object a\nrepeat 2 every 10 from 1 { key a.ty 0 at 0 handles (0, 0) (3, 4), 1 at 5 handles (-1, 0) (0, 0) interp smooth }\n";
    let mut ev = scene::Evaluator::new(load_ok(rep).scene);
    let a = value(&mut ev, "a.ty", 3.0);
    assert_eq!(value(&mut ev, "a.ty", 13.0), a);
    assert!(a > 0.6, "{a}: the steep right handle lifts the start of the segment");
}

fn fail(src: &str) -> String {
    match script::load("h.inb", src, &scene::NoAssets) {
        Ok(_) => panic!("loaded, but errors were expected:\n{src}"),
        Err(f) => f.render(),
    }
}

#[test]
fn handles_errors_name_the_place() {
    // Wrong arity of an offset (parser).
    let r = fail("object a\nkey a.tx 0 at 1 handles (-1, 0, 2) (1, 0), 1 at 9\n");
    assert!(r.contains("h.inb:2:25") && r.contains("2 numbers, but 3 were given"), "{r}");
    let r = fail("object a\nkey a.tx 0 at 1 handles (-1) (1, 0)\n");
    assert!(r.contains("h.inb:2:25") && r.contains("but 1 was given"), "{r}");
    // Only the left handle.
    let r = fail("object a\nkey a.tx 0 at 1 handles (-1, 0), 1 at 9\n");
    assert!(r.contains("h.inb:2:32") && r.contains("right handle"), "{r}");
    // Nothing after `handles`.
    let r = fail("object a\nkey a.tx 0 at 1 handles, 1 at 9\n");
    assert!(r.contains("h.inb:2:24") && r.contains("handle type or handle offsets"), "{r}");
    // Unknown type, with a suggestion.
    let r = fail("object a\nkey a.tx 0 at 1 handles auto_clamp, 1 at 9\n");
    assert!(r.contains("h.inb:2:25") && r.contains("did you mean `auto_clamped`?"), "{r}");
    // Free handles without offsets.
    let r = fail("object a\nkey a.tx 0 at 1, 1 at 9 handles auto free\n");
    assert!(r.contains("h.inb:2:25") && r.contains("`free` handles need their offsets"), "{r}");
    // A left handle pointing forward in time.
    let r = fail("object a\nkey a.tx 0 at 1 handles (2, 0) (1, 0), 1 at 9\n");
    assert!(
        r.contains("h.inb:2:26") && r.contains("left handle must have a frame offset ≤ 0"),
        "{r}"
    );
    let r = fail("object a\nkey a.tx 0 at 1 handles (0, 0) (-1, 0), 1 at 9\n");
    assert!(r.contains("h.inb:2:33") && r.contains("right handle"), "{r}");
}

/// The examples of `docs/language.md` load.
#[test]
fn handles_doc_examples_load() {
    let src = "object a\n\
               key a.tx 0 at 1 handles auto, 3 at 4 handles vector, 2 at 9 interp smooth\n\
               key a.ty 0 at 0 handles (-2, -1) (8, 0), 10 at 10 handles aligned (-3, 1) (2, -1) interp smooth\n\
               key a.tz 0 at 1 handles vector free (0, 0) (3, 2), 5 at 11 interp smooth\n";
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md"),
    )
    .expect("language.md");
    for line in src.lines().skip(1) {
        assert!(doc.contains(line), "{line}");
    }
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    // Aligned handles of the last key: the left one turns to oppose the right (slope −1/2
    // arriving at frame 10).
    let (a, b) = (value(&mut ev, "a.ty", 9.999), value(&mut ev, "a.ty", 10.0));
    assert!(((b - a) / 0.001 + 0.5).abs() < 1e-2, "{}", (b - a) / 0.001);
}

/// The cubic Bézier `B(s)` of control values `y` (Bernstein form, written out here as the
/// independent reference).
fn bernstein(y: [f64; 4], s: f64) -> f64 {
    let u = 1.0 - s;
    y[0] * u * u * u + 3.0 * y[1] * s * u * u + 3.0 * y[2] * s * s * u + y[3] * s * s * s
}

/// Per-channel handles of a vector key: each channel gets its own part, the others the
/// shared part (or the default). The handles are chosen with frame offsets of a third of
/// the segment, so the Bézier's frame is linear in its parameter and the value has a closed
/// form: free handles give the Bernstein polynomial of the written values, vector handles a
/// straight line.
#[test]
fn per_channel_handles_match_closed_forms() {
    let src = "object b\n\
               key b.position (0, 0, 2) at 0 handles x (0, 0) (10/3, 6) z vector, \
               (10, 4, -1) at 10 handles z vector x free (-10/3, 0) (1, 0) interp smooth\n\
               key b.scale 1 at 0 handles vector y (0, 0) (10/3, 2), 3 at 10 handles vector y (-10/3, 0) (0, 0) interp smooth\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    // ty keeps the default auto-clamped handles: the curves crate on the same two keys.
    let ty = curves::Channel::from_keys(vec![
        curves::Key::new(0.0, 0.0).with_interpolation(curves::Interpolation::Bezier),
        curves::Key::new(10.0, 4.0).with_interpolation(curves::Interpolation::Bezier),
    ])
    .expect("channel");
    for i in 0..=40 {
        let f = i as f64 * 0.25;
        let s = f / 10.0;
        let tx = value(&mut ev, "b.tx", f);
        assert!((tx - bernstein([0.0, 6.0, 10.0, 10.0], s)).abs() < 1e-9, "tx at {f}: {tx}");
        assert_eq!(value(&mut ev, "b.ty", f), ty.eval(f), "ty at {f}");
        let tz = value(&mut ev, "b.tz", f);
        assert!((tz - (2.0 - 3.0 * s)).abs() < 1e-9, "tz at {f}: {tz}");
        // Scale: the shared `vector` for sx and sz (a line from 1 to 3), free for sy.
        let sx = value(&mut ev, "b.sx", f);
        assert!((sx - (1.0 + 2.0 * s)).abs() < 1e-9, "sx at {f}: {sx}");
        assert_eq!(value(&mut ev, "b.sz", f), sx, "sz at {f}");
        let sy = value(&mut ev, "b.sy", f);
        let want = bernstein([1.0, 3.0, 3.0, 3.0], s);
        assert!((sy - want).abs() < 1e-9, "sy at {f}: {sy} vs {want}");
    }
    assert!((value(&mut ev, "b.tx", 5.0) - 7.25).abs() < 1e-12);
}

/// Per-channel handles compile to exactly the curves crate's channel on the same keys, for
/// rotation axes too (the written axes name the channels).
#[test]
fn per_channel_handles_equal_the_curves_crate() {
    use curves::{HandleType as H, Interpolation as I, Key};
    use geom::DVec2;
    let src = "object b\n\
               key b.rotation [z, x] (0, 10) at 1 handles auto_clamped x aligned (-1, 2) (2, -3), \
               (90, 0) at 9 handles z flat x (-2, 0) (1, 1), (45, 5) at 20 interp smooth\n";
    let mut ev = scene::Evaluator::new(load_ok(src).scene);
    // Rotation channels hold degrees, as written.
    let rz = curves::Channel::from_keys(vec![
        Key::new(1.0, 0.0).with_interpolation(I::Bezier),
        Key::new(9.0, 90.0).with_interpolation(I::Bezier).with_handle_types(H::Flat, H::Flat),
        Key::new(20.0, 45.0).with_interpolation(I::Bezier),
    ])
    .expect("rz");
    let rx = curves::Channel::from_keys(vec![
        Key::new(1.0, 10.0)
            .with_interpolation(I::Bezier)
            .with_handle_types(H::Aligned, H::Aligned)
            .with_handles(DVec2::new(0.0, 12.0), DVec2::new(3.0, 7.0)),
        Key::new(9.0, 0.0)
            .with_interpolation(I::Bezier)
            .with_handle_types(H::Free, H::Free)
            .with_handles(DVec2::new(7.0, 0.0), DVec2::new(10.0, 1.0)),
        Key::new(20.0, 5.0).with_interpolation(I::Bezier),
    ])
    .expect("rx");
    // From the first key on (before it the channels have their rest value).
    for i in 4..=100 {
        let f = i as f64 * 0.25;
        let (gz, gx) = (value(&mut ev, "b.rz", f), value(&mut ev, "b.rx", f));
        assert!((gz - rz.eval(f)).abs() < 1e-12, "rz at {f}: {gz} vs {}", rz.eval(f));
        assert!((gx - rx.eval(f)).abs() < 1e-12, "rx at {f}: {gx} vs {}", rx.eval(f));
    }
}

#[test]
fn per_channel_handle_errors_name_the_place() {
    // A channel name where the axis is expected (parser, with a suggestion).
    let r = fail("object a\nkey a.position 0 at 1 handles ty (-1, 0) (1, 0), 1 at 9\n");
    assert!(r.contains("h.inb:2:31") && r.contains("did you mean `y`?"), "{r}");
    let r = fail("object a\nkey a.position 0 at 1 handles auto Z vector, 1 at 9\n");
    assert!(r.contains("h.inb:2:36") && r.contains("did you mean `z`?"), "{r}");
    // An axis without its handles.
    let r = fail("object a\nkey a.position 0 at 1 handles x, 1 at 9\n");
    assert!(r.contains("h.inb:2:32") && r.contains("handles of channel `x`"), "{r}");
    // An axis on a one-channel key.
    let r = fail("object a\nkey a.tx 0 at 1 handles y auto, 1 at 9\n");
    assert!(r.contains("h.inb:2:25") && r.contains("`a.tx` is one channel"), "{r}");
    // An axis the target does not key, with its channels named.
    let r = fail("object a\nkey a.rotation [x, z] 0 at 1 handles y auto, 1 at 9\n");
    assert!(
        r.contains("h.inb:2:38") && r.contains("has no channel `y`") && r.contains("x, z"),
        "{r}"
    );
    // One channel twice.
    let r = fail("object a\nkey a.scale 1 at 1 handles x auto x vector, 2 at 9\n");
    assert!(r.contains("h.inb:2:35") && r.contains("two handle parts for channel `x`"), "{r}");
    // A channel's part is checked as a whole clause is.
    let r = fail("object a\nkey a.scale 1 at 1 handles y aligned, 2 at 9\n");
    assert!(r.contains("h.inb:2:28") && r.contains("`aligned` handles need their offsets"), "{r}");
    let r = fail("object a\nkey a.scale 1 at 1 handles y auto_clamp, 2 at 9\n");
    assert!(r.contains("did you mean `auto_clamped`?"), "{r}");
}

/// The per-channel examples of `docs/language.md` load and do what the text says.
#[test]
fn per_channel_doc_examples_load() {
    let lines = [
        "key b.position (0, 0, 0) at 1 handles x aligned (-2, 1) (3, -1) z vector, (4, 2, 1) at 9 interp smooth",
        "key b.position (0, 0, 0) at 1 handles auto y (0, 0) (2, 3), (4, 2, 1) at 9 interp smooth",
    ];
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md"),
    )
    .expect("language.md");
    for l in lines {
        assert!(doc.contains(l), "{l}");
        load_ok(&format!("object b\n{l}\n"));
    }
    // The second: ty leaves its first key along its free right handle, slope 3/2.
    let mut ev = scene::Evaluator::new(load_ok(&format!("object b\n{}\n", lines[1])).scene);
    let (a, b) = (value(&mut ev, "b.ty", 1.0), value(&mut ev, "b.ty", 1.001));
    assert!(((b - a) / 0.001 - 1.5).abs() < 1e-2, "{}", (b - a) / 0.001);
}
