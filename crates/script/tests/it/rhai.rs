//! The sandboxed Rhai tier.

use crate::{load_ok, script, value};

#[test]
fn rhai_block_matches_tier_one() {
    let src = "object sphere1\nobject slab1\nobject s2\nobject l2\n\
               expr orbit rhai (in: sphere1.tz; out: sphere1.tx, slab1.rz) {\n\
                 sphere1.tx = 25.0 * sin(frame / 100.0);\n\
                 slab1.rz = 10.0 * sphere1.tz + 90.0;\n\
               }\n\
               sphere1.tz = 25*cos(frame/100) - 25\n\
               s2.tx = 25*sin(frame/100)\n\
               l2.rz = 10*sphere1.tz + 90\n";
    let l = load_ok(src);
    let mut ev = scene::Evaluator::new(l.scene);
    for f in [1.0, 17.0, 50.0] {
        assert_eq!(value(&mut ev, "sphere1.tx", f).to_bits(), value(&mut ev, "s2.tx", f).to_bits());
        assert_eq!(value(&mut ev, "slab1.rz", f).to_bits(), value(&mut ev, "l2.rz", f).to_bits());
    }
}

#[test]
fn rhai_endless_loop_stops_at_the_operation_limit() {
    let src = "object a\nexpr spin rhai (out: a.tx) { let x = 0; loop { x += 1; } }\n";
    let l = load_ok(src);
    let mut ev = scene::Evaluator::new(l.scene);
    let t = std::time::Instant::now();
    let e = ev.evaluate(1.0).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 5.0);
    let msg = e.to_string();
    assert!(msg.contains("spin") && msg.contains("operations") && msg.contains("frame 1"), "{msg}");
    let d = script::eval_diagnostic(&e);
    assert_eq!(d.code, "E0402");
    let r = script::render(&[d], &l.sources);
    assert!(r.contains("test.inb:2:1") && r.contains("operations"), "{r}");
}

#[test]
fn rhai_sandbox_refuses_imports_files_recursion_and_huge_data() {
    let run = |body: &str| {
        let src = format!("object a\nexpr e rhai (out: a.tx) {{ {body} }}\n");
        match script::load("t.inb", &src, &scene::NoAssets) {
            Err(f) => f.render(),
            Ok(l) => {
                let mut ev = scene::Evaluator::new(l.scene);
                match ev.evaluate(1.0) {
                    Err(e) => e.to_string(),
                    Ok(_) => String::from("ran"),
                }
            }
        }
    };
    assert_ne!(run("import \"os\" as os; a.tx = 1.0;"), "ran");
    assert_ne!(run("let t = open_file(\"/etc/passwd\"); a.tx = 1.0;"), "ran");
    assert_ne!(run("let s = eval(\"1\"); a.tx = 1.0;"), "ran");
    let rec = run("fn f(n) { f(n + 1) } a.tx = f(0);");
    assert!(rec.contains("nest") || rec.contains("Stack") || rec.contains("stack"), "{rec}");
    let big = run("let v = []; loop { v.push(1); } a.tx = 1.0;");
    assert!(big.contains("limit") || big.contains("operations"), "{big}");
}

#[test]
fn rhai_setup_script_builds_a_ring_of_500_objects() {
    let src = "setup rhai {\n\
                 for i in 0..500 {\n\
                   let a = i.to_float() * 2.0 * PI() / 500.0;\n\
                   emit(`object ring${i}`);\n\
                   emit(`set position ring${i} ${10.0 * a.cos()} 0 ${10.0 * a.sin()} at frame 1`);\n\
                 }\n\
               }\n\
               object centre\n";
    let l = load_ok(src);
    assert_eq!(l.scene.objects.len(), 501);
    let mut ev = scene::Evaluator::new(l.scene);
    let a = 125.0 * 2.0 * std::f64::consts::PI / 500.0;
    assert!((value(&mut ev, "ring125.tx", 1.0) - 10.0 * a.cos()).abs() < 1e-12);
    assert!((value(&mut ev, "ring125.tz", 1.0) - 10.0 * a.sin()).abs() < 1e-12);
}

#[test]
fn rhai_setup_errors_point_into_the_script() {
    let f = script::load("s.inb", "object a\nsetup rhai {\n  loop { }\n}\n", &scene::NoAssets)
        .unwrap_err();
    assert_eq!(f.diagnostics[0].code, "E0403");
    assert!(f.render().contains("operations"), "{}", f.render());
    let f = script::load("s.inb", "setup rhai {\n  let x = ;\n}\n", &scene::NoAssets).unwrap_err();
    assert_eq!(f.diagnostics[0].code, "E0401");
    assert_eq!(f.sources.line_col(f.diagnostics[0].primary.0).0, 2, "{}", f.render());
}
