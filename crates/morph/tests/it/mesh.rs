//! Two-pass mesh morphs against `mesh_warp_ref.py`.

use morph::project::Project;
use morph::{Curve, GridMorph, GridWarp};

use crate::common::{assert_matches, load, read};

fn check(json: &str, a: &str, b: &str, t: f64, prefix: &str, edit: impl Fn(&mut GridMorph)) {
    let p = Project::from_json(&read(json)).unwrap();
    let mut m = p.grid_morph(0.0).unwrap();
    edit(&mut m);
    let (ia, ib) = (load(a), load(b));
    let s = m.warp_curve.eval(t);
    let mid = morph::Grid::lerp(&m.a, &m.b, s).unwrap();
    let (wa, issues) = GridWarp::new(&m.a, &mid, &m.options).unwrap().warp(&ia);
    assert!(issues.is_empty(), "{issues:?}");
    assert_matches(&wa, &format!("{prefix}_warpA_0000.png"));
    let (wb, _) = GridWarp::new(&m.b, &mid, &m.options).unwrap().warp(&ib);
    assert_matches(&wb, &format!("{prefix}_warpB_0000.png"));
    let f = m.frame(&ia, &ib, t).unwrap();
    assert_matches(&f.image, &format!("{prefix}_morph_0000.png"));
    assert_eq!(m.frame(&ia, &ib, 0.0).unwrap().image, ia);
    assert_eq!(m.frame(&ia, &ib, 1.0).unwrap().image, ib);
}

#[test]
fn grid8_matches_reference() {
    check("mesh_grid8_96x96.json", "A_96x96.png", "B_96x96.png", 0.5, "ref_mgrid8", |_| {});
}

#[test]
fn face_mesh_box_filter_matches_reference() {
    check("mesh_face_128x96.json", "A_128x96.png", "B_128x96.png", 0.4, "ref_mface", |m| {
        m.options.filter = morph::CoverageFilter::Box;
    });
}

#[test]
fn custom_mesh_smoothstep_matches_reference() {
    check("mesh_custom_96x96.json", "C_96x96.png", "D_96x96.png", 0.65, "ref_mcustom", |m| {
        m.dissolve.curve = Curve::Smoothstep;
    });
}

#[test]
fn mesh_output_is_identical_at_one_and_two_threads() {
    let p = Project::from_json(&read("mesh_custom_96x96.json")).unwrap();
    let m = p.grid_morph(0.0).unwrap();
    let (a, b) = (load("C_96x96.png"), load("D_96x96.png"));
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| m.frame(&a, &b, 0.3).unwrap().image)
    };
    assert_eq!(run(1), run(2));
}
