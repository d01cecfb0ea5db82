//! Key-framed (animated) sequences against the references' `"keys"` mode.

use morph::project::Project;

use crate::common::{assert_matches, load, read};

#[test]
fn keyed_lines_match_reference_frames() {
    let p = Project::from_json(&read("lines_keys_96x96.json")).unwrap();
    let (a, b) = (load("C_96x96.png"), load("D_96x96.png"));
    let frames = 4;
    for k in 0..frames {
        let t = k as f64 / (frames - 1) as f64;
        let img = p.morph_frame(&a, &b, k, t).unwrap();
        assert_matches(&img, &format!("ref_keys_morph_{k:04}.png"));
    }
}

#[test]
fn keyed_meshes_match_reference_frames() {
    let p = Project::from_json(&read("mesh_keys_96x96.json")).unwrap();
    let (a, b) = (load("C_96x96.png"), load("D_96x96.png"));
    let frames = 3;
    for k in 0..frames {
        let t = k as f64 / (frames - 1) as f64;
        let img = p.morph_frame(&a, &b, k, t).unwrap();
        assert_matches(&img, &format!("ref_mkeys_morph_{k:04}.png"));
    }
}
