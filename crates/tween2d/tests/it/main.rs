//! Integration tests of tween2d: the invariants of §4.1 in-betweening, against closed forms.

mod props;

use geom::DVec2;
use test_support::assert_close;
use tween2d::{Keys, NoSvg, Shape, Tween, TweenError};

/// Sums of a few products of f64: a few ulps of the coordinates (≤ 300 here).
const TOL: f64 = 1e-10;

fn keys(json: &str) -> Keys {
    Keys::from_json(json, &NoSvg).unwrap_or_else(|e| panic!("{e}"))
}

fn tween(json: &str) -> Tween {
    Tween::new(&keys(json)).unwrap_or_else(|e| panic!("{e}"))
}

fn err(json: &str) -> String {
    match Keys::from_json(json, &NoSvg) {
        Err(e) => e.to_string(),
        Ok(k) => Tween::new(&k).expect_err("must fail").to_string(),
    }
}

fn pts(v: &[[f64; 2]]) -> Vec<DVec2> {
    v.iter().map(|&[x, y]| DVec2::new(x, y)).collect()
}

fn json_points(p: &[DVec2]) -> String {
    let items: Vec<String> = p.iter().map(|q| format!("[{:?}, {:?}]", q.x, q.y)).collect();
    format!("[{}]", items.join(", "))
}

#[test]
fn egg_splat_keys_are_reproduced_exactly() {
    let keys = tween2d::examples::egg_splat();
    let t = Tween::new(&keys).unwrap();
    for (k, key) in keys.keys.iter().enumerate() {
        let f = t.eval(key.frame);
        assert_eq!(f.key, Some(k));
        for (c, curve) in key.curves.iter().enumerate() {
            let got = &f.curves[c].points;
            // Every input vertex is in the frame, in order (the shape is the input's).
            let input = curve.shape.points();
            let mut j = 0;
            for p in got {
                if j < input.len() && *p == input[j] {
                    j += 1;
                }
            }
            assert_eq!(j, input.len(), "key {k} curve {c}: input vertices kept in order");
            assert_eq!(f.curves[c].closed, curve.closed);
        }
    }
}

#[test]
fn point_by_point_keys_are_exact_and_counts_preserved() {
    let t = tween(
        r#"{"interpolation": "hermite", "keys": [
        {"frame": 0, "curves": [{"points": [[0.1, 0.2], [1.3, 0.7], [2.9, -1.1]], "closed": true}]},
        {"frame": 7, "curves": [{"points": [[5.5, 1.25], [6.0, 3.5], [4.0, 2.0]], "closed": true}]},
        {"frame": 9.5, "curves": [{"points": [[1, 1], [2, 2], [3, 1]], "closed": true}]}]}"#,
    );
    assert_eq!(t.eval(7.0).curves[0].points, pts(&[[5.5, 1.25], [6.0, 3.5], [4.0, 2.0]]));
    assert_eq!(t.eval(9.5).curves[0].points, pts(&[[1.0, 1.0], [2.0, 2.0], [3.0, 1.0]]));
    for f in [0.5, 3.0, 8.0, 9.0] {
        let fr = t.eval(f);
        assert_eq!(fr.curves[0].points.len(), 3);
        assert!(fr.curves[0].closed);
        assert_eq!(fr.key, None);
    }
}

#[test]
fn identical_keys_stay_still() {
    let c = r#"{"points": [[3, 4], [10, -2], [7.5, 8.25], [0.125, 1]]}"#;
    for interp in [
        "linear",
        "hermite",
        "centripetal",
        r#"{"type": "hermite", "tension": 0.4, "ease": "sine"}"#,
    ] {
        let t = tween(&format!(
            r#"{{"interpolation": {}, "keys": [{{"frame": 1, "curves": [{c}]}},
            {{"frame": 5, "curves": [{c}]}}, {{"frame": 20, "curves": [{c}]}}]}}"#,
            if interp.starts_with('{') { interp.to_string() } else { format!("\"{interp}\"") }
        ));
        let still = pts(&[[3.0, 4.0], [10.0, -2.0], [7.5, 8.25], [0.125, 1.0]]);
        for f in [1.5, 3.0, 7.0, 12.25, 19.9] {
            assert_close!(flat(&t.eval(f).curves[0].points), flat(&still), TOL);
        }
    }
}

fn flat(p: &[DVec2]) -> Vec<f64> {
    p.iter().flat_map(|q| [q.x, q.y]).collect()
}

fn rigid(p: &[DVec2], angle: f64, shift: DVec2) -> Vec<DVec2> {
    let r = DVec2::from_angle(angle);
    p.iter().map(|&q| r.rotate(q) + shift).collect()
}

#[test]
fn translation_gives_rigid_inbetweens_and_rotation_a_similarity() {
    let a = pts(&[[0.0, 0.0], [4.0, 0.5], [5.0, 3.0], [1.0, 4.0], [-1.0, 2.0]]);
    for (angle, shift) in [(0.0, DVec2::new(30.0, -7.0)), (1.1, DVec2::new(3.0, 2.0))] {
        let b = rigid(&a, angle, shift);
        let t = tween(&format!(
            r#"{{"keys": [{{"frame": 0, "curves": [{{"points": {}, "closed": true}}]}},
               {{"frame": 10, "curves": [{{"points": {}, "closed": true}}]}}]}}"#,
            json_points(&a),
            json_points(&b)
        ));
        for s in [0.1, 0.35, 0.5, 0.9] {
            let p = &t.eval(10.0 * s).curves[0].points;
            // Closed form: (1 − s)·I + s·R is a rotation scaled by |1 − s + s·e^{iθ}|.
            let scale = DVec2::new(1.0 - s + s * angle.cos(), s * angle.sin()).length();
            for i in 0..a.len() {
                for j in 0..i {
                    assert_close!((p[i] - p[j]).length(), scale * (a[i] - a[j]).length(), 1e-9);
                }
            }
            if angle == 0.0 {
                let moved: Vec<DVec2> = a.iter().map(|&q| q + shift * s).collect();
                assert_close!(flat(p), flat(&moved), TOL);
            }
        }
    }
}

#[test]
fn rigid_interpolation_keeps_rigid_motion_rigid() {
    let a = pts(&[[0.0, 0.0], [4.0, 0.5], [5.0, 3.0], [1.0, 4.0], [-1.0, 2.0]]);
    let c = a.iter().copied().sum::<DVec2>() / a.len() as f64;
    let (angle, shift) = (2.0, DVec2::new(20.0, -5.0));
    let b = rigid(&a, angle, shift);
    let t = tween(&format!(
        r#"{{"interpolation": "rigid",
            "keys": [{{"frame": 0, "curves": [{{"points": {}}}]}},
                     {{"frame": 10, "curves": [{{"points": {}}}]}}]}}"#,
        json_points(&a),
        json_points(&b)
    ));
    for s in [0.2, 0.5, 0.75] {
        let p = &t.eval(10.0 * s).curves[0].points;
        // Closed form: the centroid moves straight, the curve turns by s·θ about it.
        let cb = DVec2::from_angle(angle).rotate(c) + shift;
        let want: Vec<DVec2> =
            a.iter().map(|&q| c.lerp(cb, s) + DVec2::from_angle(s * angle).rotate(q - c)).collect();
        assert_close!(flat(p), flat(&want), 1e-9);
    }
}

#[test]
fn hermite_is_catmull_rom_through_the_keys() {
    // One point through three evenly spaced keys: the Catmull-Rom closed form, tangent at the
    // middle key (P2 − P0)/2 per key interval, one-sided chords at the ends.
    let t = tween(
        r#"{"interpolation": "catmull_rom", "keys": [
        {"frame": 0, "curves": [{"points": [[0, 0], [1, 0]]}]},
        {"frame": 10, "curves": [{"points": [[10, 5], [11, 5]]}]},
        {"frame": 20, "curves": [{"points": [[20, 0], [21, 0]]}]}]}"#,
    );
    let (p0, p1, p2) = (DVec2::ZERO, DVec2::new(10.0, 5.0), DVec2::new(20.0, 0.0));
    let (m0, m1, m2) = (p1 - p0, (p2 - p0) * 0.5, p2 - p1);
    let h = |a: DVec2, ma: DVec2, b: DVec2, mb: DVec2, u: f64| {
        a * (2.0 * u.powi(3) - 3.0 * u * u + 1.0)
            + ma * (u.powi(3) - 2.0 * u * u + u)
            + b * (-2.0 * u.powi(3) + 3.0 * u * u)
            + mb * (u.powi(3) - u * u)
    };
    for f in [2.5, 5.0, 13.0, 17.5] {
        let want =
            if f < 10.0 { h(p0, m0, p1, m1, f / 10.0) } else { h(p1, m1, p2, m2, f / 10.0 - 1.0) };
        let got = t.eval(f).curves[0].points[0];
        assert_close!([got.x, got.y], [want.x, want.y], TOL);
    }
}

#[test]
fn ease_and_timing_reshape_the_parameter() {
    let base = r#""keys": [{"frame": 0, "curves": [{"points": [[0, 0], [0, 1]]}]},
                  {"frame": 10, "curves": [{"points": [[10, 0], [10, 1]]}]}]"#;
    let t = tween(&format!(
        r#"{{"interpolation": {{"type": "linear", "ease": "smoothstep"}}, {base}}}"#
    ));
    for u in [0.1, 0.3, 0.5, 0.8] {
        let x = t.eval(10.0 * u).curves[0].points[0].x;
        assert_close!(x, 10.0 * (3.0 * u * u - 2.0 * u * u * u), TOL);
    }
    // Retiming: output frame f shows key time 10 − f (a linear channel from 10 down to 0).
    let t = tween(&format!(
        r#"{{"interpolation": {{"timing": {{"keys": [{{"t": 0, "v": 10, "interpolation": "LINEAR"}},
           {{"t": 10, "v": 0}}]}}}}, {base}}}"#
    ));
    assert_close!(t.eval(3.0).curves[0].points[0].x, 7.0, TOL);
    assert_eq!(t.eval(10.0).key, Some(0));
}

#[test]
fn constrained_point_follows_path_at_the_speed_channels_distance() {
    // A straight path and a cubic ease-out speed: the closed form is S + (1 − (1 − u)³)(E − S).
    let json = r#"{"keys": [
        {"frame": 0, "curves": [{"points": [[0, 0], [0, 10], [0, 20], [0, 30], [0, 40]]}]},
        {"frame": 12, "curves": [{"points": [[30, 0], [30, 10], [36, 20], [30, 30], [30, 40]]}]}],
      "correspondence": [{"curve": 0, "match": "points", "pins": [[2, 2]]}],
      "constraints": [{"curve": 0, "pin": 0, "keys": [0, 1], "path": [[0, 20], [36, 20]],
        "speed": {"keys": [{"t": 0, "v": 0, "interpolation": "CUBIC", "easing": "EASE_OUT"},
                           {"t": 12, "v": 1}]}}]}"#;
    let t = tween(json);
    for f in [1.0, 3.0, 6.0, 9.5, 11.0] {
        let u: f64 = f / 12.0;
        let want = DVec2::new(36.0 * (1.0 - (1.0 - u).powi(3)), 20.0);
        let fr = t.eval(f);
        let got = fr.curves[0].points[2];
        assert_close!([got.x, got.y], [want.x, want.y], 1e-9);
        // Ends are unconstrained: they move linearly.
        assert_close!(fr.curves[0].points[0].x, 30.0 * u, TOL);
        assert_close!(fr.curves[0].points[4].x, 30.0 * u, TOL);
        // The Hermite blend: point 1, at normalized arc length λ of the segment [0, 2] of
        // B_τ, moves by h01(λ)·Δ, Δ the constrained point's displacement from B_τ.
        let delta = want.x - 36.0 * u;
        let lam = 10.0 / (10.0 + (36.0 * (6.0 * u).powi(2) / 36.0 + 100.0).sqrt());
        let w = -2.0 * lam.powi(3) + 3.0 * lam * lam;
        assert_close!(fr.curves[0].points[1].x, 30.0 * u + w * delta, 1e-9);
    }
}

#[test]
fn egg_splat_constraints_hit_their_paths() {
    let keys = tween2d::examples::egg_splat();
    let t = Tween::new(&keys).unwrap();
    let track = &t.tracks()[0];
    let con = &keys.constraints[1];
    let pin = track.pins[con.pin];
    // Independent evaluation of the path and speed: Path3 + arc-length table, Penner cubic
    // ease-out of the key interval.
    let p3: Vec<geom::DVec3> = con.path.iter().map(|p| p.extend(0.0)).collect();
    let path = curves::Path3::catmull_rom(&p3, curves::CatmullRomKind::Centripetal, false).unwrap();
    let table = curves::ArcLengthTable::new(&path, 1e-9).unwrap();
    for f in [11.0, 14.0, 18.0, 23.0] {
        let u: f64 = (f - 10.0) / 14.0;
        let s = (1.0 - (1.0 - u).powi(3)) * table.length();
        let want = table.point_at(s).truncate();
        let got = t.eval(f).curves[0].points[pin];
        assert_close!([got.x, got.y], [want.x, want.y], 1e-7);
    }
}

#[test]
fn bezier_keys_interpolate_control_points() {
    let a = [[0.0, 0.0], [1.0, 2.0], [3.0, 2.0], [4.0, 0.0], [5.0, -1.0], [6.0, 1.0], [7.0, 0.0]];
    let b =
        [[0.0, 10.0], [2.0, 14.0], [4.0, 12.0], [6.0, 10.0], [7.0, 9.0], [8.0, 11.0], [9.0, 12.0]];
    let t = tween(&format!(
        r#"{{"keys": [{{"frame": 1, "curves": [{{"bezier": {}}}]}},
                     {{"frame": 3, "curves": [{{"bezier": {}}}]}}]}}"#,
        json_points(&pts(&a)),
        json_points(&pts(&b))
    ));
    let f = t.eval(2.0);
    assert!(f.curves[0].bezier);
    let mid: Vec<DVec2> = pts(&a).iter().zip(pts(&b)).map(|(p, q)| (*p + q) * 0.5).collect();
    assert_close!(flat(&f.curves[0].points), flat(&mid), TOL);
    let svg = tween2d::frame_svg(&t, &f);
    assert!(svg.contains(" C"), "{svg}");
    // The SVG reads back (svgtypes) to the same control points.
    let back = tween2d::svg::parse_single(&svg).unwrap();
    let Shape::Bezier(c) = &back.curves[1].shape else { panic!("a Bezier path") };
    assert_close!(flat(c), flat(&f.curves[0].points), TOL);
}

#[test]
fn svg_arcs_and_closed_beziers_import_as_bezier_paths() {
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
      <path d="M 10 50 A 40 40 0 0 1 90 50 Q 50 90 10 50 Z"/></svg>"#;
    let d = tween2d::svg::parse_single(svg).unwrap();
    let Shape::Bezier(c) = &d.curves[0].shape else { panic!("a Bezier path") };
    assert!(d.curves[0].closed);
    assert_eq!(c.len() % 3, 0);
    // The arc's top (SVG y = 10) is y = 90 on the y-up canvas; the first anchor is (10, 50).
    assert_eq!(c[0], DVec2::new(10.0, 50.0));
    let top = c.iter().step_by(3).map(|p| p.y).fold(f64::MIN, f64::max);
    assert_close!(top, 90.0, 1e-9);
}

#[test]
fn closed_curve_start_and_direction_overrides() {
    let sq = pts(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
    let moved: Vec<DVec2> = sq.iter().map(|&p| p + DVec2::new(10.0, 0.0)).collect();
    let json = |extra: &str| {
        format!(
            r#"{{"keys": [{{"frame": 0, "curves": [{{"points": {}, "closed": true}}]}},
                {{"frame": 2, "curves": [{{"points": {}, "closed": true}}]}}],
               "correspondence": [{{"curve": 0, "match": "resample" {extra}}}]}}"#,
            json_points(&sq),
            json_points(&moved)
        )
    };
    // Automatic: least travel is the pure translation.
    let t = tween(&json(""));
    let p = &t.eval(1.0).curves[0].points;
    assert_close!(
        flat(&p[..4]),
        flat(&sq.iter().map(|&q| q + DVec2::new(5.0, 0.0)).collect::<Vec<_>>()),
        TOL
    );
    // Override: key 1 starts at its point 2 and runs backwards.
    let t = tween(&json(r#", "start": [0, 2], "reverse": [false, true]"#));
    let k1 = &t.tracks()[0].keys[1];
    assert_eq!(k1[0], moved[2]);
    assert_eq!(k1[1], moved[1]);
}

#[test]
fn pins_split_the_curves_into_matched_segments() {
    let t = tween(
        r#"{"keys": [
        {"frame": 0, "curves": [{"points": [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]}]},
        {"frame": 4, "curves": [{"points": [[0, 5], [8, 5]]}]}],
      "correspondence": [{"curve": 0, "pins": [[1, 0]]}]}"#,
    );
    let tr = &t.tracks()[0];
    // Pin: key 0's point 1 meets key 1's point 0; the span [0, pin] of key 1 is a point.
    assert_eq!(tr.keys[0][tr.pins[0]], DVec2::new(1.0, 0.0));
    assert_eq!(tr.keys[1][tr.pins[0]], DVec2::new(0.0, 5.0));
    // After the pin, key 0's points 2, 3 are at λ = ⅓, ⅔ of [1, 4]; on key 1 that is 8/3, 16/3.
    let after: Vec<DVec2> = tr.keys[1][tr.pins[0]..].to_vec();
    assert_close!(
        flat(&after),
        flat(&pts(&[[0.0, 5.0], [8.0 / 3.0, 5.0], [16.0 / 3.0, 5.0], [8.0, 5.0]])),
        TOL
    );
}

#[test]
fn bad_input_errors_name_the_problem() {
    let two = |a: &str, b: &str, extra: &str| {
        format!(
            r#"{{"keys": [{{"frame": 1, "curves": [{a}]}}, {{"frame": 5, "curves": [{b}]}}] {extra}}}"#
        )
    };
    let open = r#"{"points": [[0, 0], [1, 0], [1, 1]]}"#;
    let closed = r#"{"points": [[0, 0], [1, 0], [1, 1]], "closed": true}"#;
    let e = err(&two(closed, open, ""));
    assert!(e.contains("curve 0 is closed in key 0 but open in key 1"), "{e}");
    let e = err(&two(open, open, r#", "correspondence": [{"curve": 0, "pins": [[1, 7]]}]"#));
    assert!(e.contains("curve 0, pin 0: index 7 at key 1 is out of range"), "{e}");
    let e = err(&two(
        open,
        open,
        r#", "correspondence": [{"curve": 0, "pins": [[1, 1]]}],
           "constraints": [{"curve": 0, "pin": 0, "keys": [0, 1], "path": [[5, 5], [1, 0]]}]"#,
    ));
    assert!(e.starts_with("constraint 0: the path does not start on the curve: at key 0"), "{e}");
    assert!(e.contains("away from point 1"), "{e}");
    let e = err(&two(
        open,
        open,
        r#", "constraints": [{"curve": 0, "pin": 3, "keys": [0, 1], "path": [[0, 0], [1, 0]]}]"#,
    ));
    assert!(e.contains("pin 3 does not exist"), "{e}");
    let e = err(&two(open, r#"{"points": [[0, 0], [1, "x"]]}"#, ""));
    assert!(e.contains("`keys[1].curves[0].points[1][1]`: expected a number"), "{e}");
    let e = err(r#"{"keys": [{"frame": 5, "curves": []}, {"frame": 1, "curves": []}]}"#);
    assert!(e.contains("key 1 (frame 1) is not later than key 0"), "{e}");
    let e = err(&two(open, r#"{"bezier": [[0, 0], [1, 0], [1, 1]]}"#, ""));
    assert!(e.contains("3 Bezier control points"), "{e}");
    let e = err(&two(open, open, r#", "bogus": 1"#));
    assert!(e.contains("`bogus`: unknown field"), "{e}");
    assert!(matches!(Tween::new(&Keys::new(Vec::new())), Err(TweenError::NoKeys)));
}

#[test]
fn layered_svg_becomes_keys() {
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg"
        xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" viewBox="0 0 100 80">
      <g inkscape:groupmode="layer" inkscape:label="Layer 1"><path d="M10 10 L 50 10 L 50 40 Z"/></g>
      <g inkscape:groupmode="layer" inkscape:label="Layer 2" transform="translate(20 0)">
        <path d="m10 10 h40 v30 z"/></g></svg>"#;
    struct One<'a>(&'a str);
    impl tween2d::SvgSource for One<'_> {
        fn read_svg(&self, _: &str) -> Result<String, String> {
            Ok(self.0.to_string())
        }
    }
    let k = Keys::from_json(r#"{"svg": "k.svg", "key_spacing": 4}"#, &One(svg)).unwrap();
    assert_eq!((k.canvas.width, k.canvas.height), (100.0, 80.0));
    assert_eq!(k.keys[1].frame, 5.0);
    assert_eq!(
        k.keys[0].curves[0].shape,
        Shape::Points(pts(&[[10.0, 70.0], [50.0, 70.0], [50.0, 40.0]]))
    );
    let t = Tween::new(&k).unwrap();
    let mid = t.eval(3.0);
    assert_close!(
        flat(&mid.curves[0].points),
        flat(&pts(&[[20.0, 70.0], [60.0, 70.0], [60.0, 40.0]])),
        TOL
    );
    // The SVG output reads back to the same points (y flipped twice).
    let back = tween2d::svg::parse_single(&tween2d::frame_svg(&t, &mid)).unwrap();
    let Shape::Points(p) = &back.curves[1].shape else { panic!("a polyline") };
    assert_close!(flat(p), flat(&mid.curves[0].points), TOL);
}

#[test]
fn frames_rasterize_keys_dark_and_inbetweens_faint() {
    let t = tween(
        r##"{"canvas": {"width": 40, "height": 20},
        "keys": [{"frame": 0, "curves": [{"points": [[5, 2], [5, 18]]}]},
                 {"frame": 2, "curves": [{"points": [[35, 2], [35, 18]]}]}],
        "styles": [{"stroke": "#000000", "width": 2}]}"##,
    );
    let frames = t.eval_many(&[0.0, 1.0, 2.0]);
    let img = tween2d::draw_frame(&t, &frames[1], &tween2d::DrawOptions::DEFAULT).unwrap();
    assert_eq!((img.width(), img.height()), (40, 20));
    // The in-between is the line x = 20: pixel columns 19 and 20 share its 2-unit width.
    assert!(img.get(19, 10).unwrap()[0] < 0.05 && img.get(20, 10).unwrap()[0] < 0.05);
    assert!(img.get(10, 10).unwrap()[0] > 0.99);
    let sheet = tween2d::onion_skin(&t, &frames, &tween2d::DrawOptions::DEFAULT).unwrap();
    let key_px = sheet.get(4, 10).unwrap()[0];
    let faint = sheet.get(19, 10).unwrap()[0];
    assert!(key_px < 0.05, "{key_px}");
    assert!(faint > 0.6 && faint < 0.9, "{faint}");
    let big = tween2d::draw_frame(&t, &frames[0], &tween2d::DrawOptions::DEFAULT.with_scale(2.0))
        .unwrap();
    assert_eq!((big.width(), big.height()), (80, 40));
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let keys = tween2d::examples::egg_splat();
    let t = Tween::new(&keys).unwrap();
    let times = t.even_frames(30);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| t.eval_many(&times));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| t.eval_many(&times));
    assert_eq!(one, two);
}

/// The `tween2d_keys` fuzz target's finding: a point at 1e216 hung the in-betweening (arc
/// lengths and resampling counts exploded); such coordinates are refused up front.
#[test]
fn fuzz_regression_huge_coordinates_are_refused() {
    let json = r#"{"keys": [
        {"frame": 1, "curves": [{"points": [[0, 0], [10, 0], [10, 1.77e216]]}]},
        {"frame": 9, "curves": [{"points": [[0, 5], [10, 5], [10, 10]]}]}]}"#;
    let e = Tween::new(&keys(json)).unwrap_err().to_string();
    assert!(e.contains("key 0 curve 0 point 2") && e.contains("must lie within"), "{e}");
    // At the limit itself the keys are accepted.
    let ok = json.replace("1.77e216", &format!("{}", tween2d::MAX_COORD));
    assert!(Tween::new(&keys(&ok)).is_ok());
}
