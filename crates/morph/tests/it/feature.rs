//! Beier–Neely morphs against `beier_neely_ref.py`.

use geom::{DVec2, Raster};
use morph::project::{Correspondence, Project};
use morph::{Antialias, Border, Curve, Dissolve, DissolveMap, FeatureMorph, LineInterpolation};

use crate::common::{assert_matches, data, load, read};

fn morph_of(p: &Project) -> FeatureMorph {
    let Correspondence::Lines(pairs) = &p.correspondence else { panic!("line pairs expected") };
    FeatureMorph {
        pairs: pairs.clone(),
        field: p.field,
        interpolation: p.interpolation,
        warp_curve: p.warp_curve.clone(),
        dissolve: Dissolve { curve: p.dissolve.clone(), map: None, space: p.blend },
    }
}

fn check_frame(m: &FeatureMorph, a: &Raster, b: &Raster, t: f64, prefix: &str) {
    let (wa, wb) = m.warps_at(t).unwrap();
    assert_matches(&wa.warp(a), &format!("{prefix}_warpA_0000.png"));
    assert_matches(&wb.warp(b), &format!("{prefix}_warpB_0000.png"));
    let f = m.frame(a, b, t).unwrap();
    assert_matches(&f.image, &format!("{prefix}_morph_0000.png"));
}

#[test]
fn face20_matches_reference() {
    let p = Project::from_json(&read("lines_face20_96x96.json")).unwrap();
    let (a, b) = (load("A_96x96.png"), load("B_96x96.png"));
    check_frame(&morph_of(&p), &a, &b, p.t, "ref_face20");
}

#[test]
fn rgba_inputs_match_the_references_rgb() {
    // An alpha ramp across both images: the reference reads RGB only, so the dissolve lerps
    // colour on its own (premultiplying was 25 dB off here).
    let p = Project::from_json(&read("lines_alpha_28x163.json")).unwrap();
    let (a, b) = (load("alpha_A_28x163.png"), load("alpha_B_28x163.png"));
    assert!(a.pixels().iter().any(|px| px[3] < 0.5));
    check_frame(&morph_of(&p), &a, &b, p.t, "ref_alpha");
}

#[test]
fn face20_map_matches_reference_map() {
    let p = Project::from_json(&read("lines_face20_96x96.json")).unwrap();
    let m = morph_of(&p);
    let (wa, _) = m.warps_at(0.5).unwrap();
    let ours = wa.map(96, 96);
    let bytes = std::fs::read(data("ref_face20_mapA_0000.f32")).unwrap();
    let reference: Vec<f32> =
        bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let mut errs: Vec<f64> = ours
        .iter()
        .zip(reference.chunks_exact(2))
        .map(|(o, r)| {
            // The reference map is in centre coordinates.
            let dx = o[0] as f64 - 0.5 - r[0] as f64;
            let dy = o[1] as f64 - 0.5 - r[1] as f64;
            dx.hypot(dy)
        })
        .collect();
    errs.sort_by(f64::total_cmp);
    let p999 = errs[(errs.len() as f64 * 0.999) as usize];
    assert!(p999 <= 0.01, "p99.9 map error {p999} px");
    // The f64 map reproduces the reference to rounding.
    for (i, r) in reference.chunks_exact(2).enumerate().step_by(97) {
        let x = DVec2::new((i % 96) as f64 + 0.5, (i / 96) as f64 + 0.5);
        let e = wa.source_position(x) - DVec2::splat(0.5);
        assert!(
            (e.x - r[0] as f64).abs() < 1e-3 && (e.y - r[1] as f64).abs() < 1e-3,
            "{i}: {e:?} vs {r:?}"
        );
    }
}

#[test]
fn grid100_center_interpolation_smoothstep_matches_reference() {
    let mut p = Project::from_json(&read("lines_grid100_128x96.json")).unwrap();
    p.interpolation = LineInterpolation::CenterAngleLength;
    p.dissolve = Curve::Smoothstep;
    let (a, b) = (load("A_128x96.png"), load("B_128x96.png"));
    check_frame(&morph_of(&p), &a, &b, 0.3, "ref_grid100");
}

#[test]
fn custom_lines_per_line_weights_supersample_constant_border_match_reference() {
    let mut p = Project::from_json(&read("lines_custom_96x96.json")).unwrap();
    p.field.antialias = Antialias::Supersample(2);
    p.field.border = Border::Constant([30.0 / 255.0, 60.0 / 255.0, 90.0 / 255.0, 1.0]);
    p.dissolve = Curve::Sigmoid(6.0);
    let (a, b) = (load("C_96x96.png"), load("D_96x96.png"));
    check_frame(&morph_of(&p), &a, &b, 0.6, "ref_custom");
}

#[test]
fn perp_scale_variant_power_dissolve_matches_reference() {
    let mut p = Project::from_json(&read("lines_face20_96x96.json")).unwrap();
    p.field.perp_scale = true;
    p.dissolve = Curve::Power(2.0);
    let (a, b) = (load("A_96x96.png"), load("B_96x96.png"));
    check_frame(&morph_of(&p), &a, &b, 0.7, "ref_perp");
}

#[test]
fn dissolve_map_matches_reference() {
    let p = Project::from_json(&read("lines_face20_96x96.json")).unwrap();
    let mut m = morph_of(&p);
    m.dissolve.map = Some(DissolveMap::from_grey(&load("delay_96x96.png"), 0.5).unwrap());
    let (a, b) = (load("A_96x96.png"), load("B_96x96.png"));
    assert_matches(&m.frame(&a, &b, 0.5).unwrap().image, "ref_dmap_morph_0000.png");
}

#[test]
fn ends_are_bit_exact() {
    let p = Project::from_json(&read("lines_face20_96x96.json")).unwrap();
    let (a, b) = (load("A_96x96.png"), load("B_96x96.png"));
    let mut m = morph_of(&p);
    for mode in [LineInterpolation::Endpoints, LineInterpolation::CenterAngleLength] {
        m.interpolation = mode;
        for aa in [Antialias::None, Antialias::Supersample(3), Antialias::Footprint] {
            m.field.antialias = aa;
            assert_eq!(m.frame(&a, &b, 0.0).unwrap().image, a);
            assert_eq!(m.frame(&a, &b, 1.0).unwrap().image, b);
        }
    }
}

#[test]
fn output_is_identical_at_one_and_two_threads() {
    let p = Project::from_json(&read("lines_custom_96x96.json")).unwrap();
    let (a, b) = (load("C_96x96.png"), load("D_96x96.png"));
    let mut m = morph_of(&p);
    m.field.antialias = Antialias::Footprint;
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| m.frame(&a, &b, 0.4).unwrap().image)
    };
    assert_eq!(run(1), run(2));
}
