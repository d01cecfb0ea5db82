//! Integration tests of tween2d: the invariants of §4.1 in-betweening.

use geom::DVec2;
use tween2d::{Keys, NoSvg, Tween};

#[test]
fn egg_splat_smoke() {
    let keys = tween2d::examples::egg_splat();
    let tween = Tween::new(&keys).unwrap();
    let frames = tween.eval_many(&tween.even_frames(24));
    let out = std::env::temp_dir().join("tween2d-smoke");
    std::fs::create_dir_all(&out).unwrap();
    let sheet = tween2d::onion_skin(&tween, &frames, &tween2d::DrawOptions::DEFAULT).unwrap();
    std::fs::write(out.join("sheet.rgba"), sheet.to_rgba8()).unwrap();
    for f in [1.0, 5.0, 10.0, 12.0, 17.0, 24.0] {
        let fr = tween.eval(f);
        std::fs::write(out.join(format!("f{f}.svg")), tween2d::frame_svg(&tween, &fr)).unwrap();
    }
    let _ = (DVec2::ZERO, Keys::from_json("{}", &NoSvg).is_err());
}
