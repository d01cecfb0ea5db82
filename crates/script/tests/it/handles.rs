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
