//! Diagnostics: codes, places, carets, help, and every independent mistake in one run.

use crate::script;

fn fail(src: &str) -> script::LoadFailure {
    match script::load("s.inb", src, &scene::NoAssets) {
        Ok(_) => panic!("loaded, but errors were expected:\n{src}"),
        Err(f) => f,
    }
}

fn codes(f: &script::LoadFailure) -> Vec<&str> {
    f.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn errors_unclosed_paren_points_at_the_end_and_the_open_paren() {
    let f = fail("object a\na.tx = 25*sin(frame/100\n");
    let r = f.render();
    assert_eq!(codes(&f), ["E0001"], "{r}");
    assert!(r.contains("s.inb:2:24"), "{r}");
    assert!(r.contains("a.tx = 25*sin(frame/100"), "{r}");
    assert!(r.contains('^'), "{r}");
    assert!(r.contains("never closed"), "{r}");
}

#[test]
fn errors_five_independent_mistakes_are_all_reported() {
    let src = "object a\nobject b\n\
               a.tx = fram + 1\n\
               b.tx = c.tx\n\
               a.ty = a.translatX\n\
               a.tz = sine(frame)\n\
               set a.sx to 1 at 1\nset a.sx to 2 at 1\n";
    let f = fail(src);
    let mut c = codes(&f);
    c.sort_unstable();
    assert_eq!(c, ["E0101", "E0102", "E0104", "E0105", "E0201"], "{}", f.render());
    let r = f.render();
    assert!(r.contains("did you mean `frame`?"), "{r}");
    assert!(r.contains("did you mean `translateX`?"), "{r}");
    assert!(r.contains("did you mean `sin`?"), "{r}");
}

#[test]
fn errors_cycle_of_three_names_every_step_and_line() {
    let src = "object a\nobject b\nobject c\na.tx = b.tx + 1\nb.tx = c.tx * 2\nc.tx = a.tx - 3\n";
    let f = fail(src);
    assert_eq!(codes(&f), ["E0310"]);
    let d = &f.diagnostics[0];
    assert!(d.message.contains("a.tx → b.tx → c.tx → a.tx"), "{}", d.message);
    let mut lines: Vec<usize> = std::iter::once(d.primary.0)
        .chain(d.labels.iter().map(|l| l.0))
        .map(|s| f.sources.line_col(s).0)
        .collect();
    lines.sort_unstable();
    assert_eq!(lines, [4, 5, 6]);
    assert!(f.render().contains("prev("), "{}", f.render());
}

#[test]
fn errors_prev_breaks_a_cycle() {
    let src = "object a\nobject b\na.tx = prev(b.tx) + 1\nb.tx = a.tx + 1\n";
    let l = crate::load_ok(src);
    let mut ev = scene::Evaluator::new(l.scene);
    // a(1) = rest b + 1 = 1, b(1) = 2; a(2) = b(1) + 1 = 3, b(2) = 4.
    assert_eq!(crate::value(&mut ev, "b.tx", 2.0), 4.0);
    assert_eq!(crate::value(&mut ev, "a.tx", 1.0), 1.0);
}

#[test]
fn errors_two_writers_and_object_misuse() {
    let f = fail("object a\nobject b\na.tx = 1 + frame\na.tx = 2 * frame\nb.ty = a * 2\n");
    let mut c = codes(&f);
    c.sort_unstable();
    // The object used as a number is found while compiling; the two writers when building.
    assert_eq!(c, ["E0106"], "{}", f.render());
    let f = fail("object a\na.tx = 1 + frame\na.tx = 2 * frame\n");
    assert_eq!(codes(&f), ["E0301"]);
    assert!(f.render().contains("first writer"));
}

#[test]
fn errors_setting_and_statement_typos() {
    let f = fail("objct a\n");
    assert!(f.render().contains("did you mean `object`?"), "{}", f.render());
    let f = fail("object a\nchange a.tx to 1 over 5\n");
    assert_eq!(codes(&f), ["E0202"]);
    let f = fail("fps 0\n");
    assert_eq!(codes(&f), ["E0601"]);
}

#[test]
fn errors_stateful_channel_cannot_be_time_shifted() {
    let f = fail("object a\nobject b\na.tx = prev(a.tx) + 1\nb.tx = a.tx@(frame - 3)\n");
    assert_eq!(codes(&f), ["E0312"], "{}", f.render());
}

#[test]
fn errors_node_cycle_is_refused_at_load() {
    let f = fail("node a = transform(b, tx: 1)\nnode b = transform(a, ty: 2)\n");
    assert_eq!(codes(&f), ["E0510"], "{}", f.render());
    assert!(
        f.diagnostics[0].message.contains("a → b → a")
            || f.diagnostics[0].message.contains("b → a → b")
    );
}

#[test]
fn errors_messages_to_unknown_handlers() {
    let f =
        fail("actor a { every frame { send ping to b } }\nactor b { on pong { self.tx = 1 } }\n");
    assert_eq!(codes(&f), ["E0701"]);
    assert!(f.render().contains("no handler for `ping`"));
}

#[test]
fn errors_render_as_json_too() {
    let f = fail("object a\na.tx = fram\n");
    let j = f.diagnostics[0].to_json(&f.sources);
    assert!(j.starts_with("{\"code\":\"E0104\""), "{j}");
    assert!(j.contains("\"line\":2,\"column\":8"), "{j}");
}
