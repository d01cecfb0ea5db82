//! Property tests: invariants on random curves (about 64 cases each).

use geom::DVec2;
use proptest::prelude::*;
use tween2d::{CurveMatch, KeyCurve, KeyFrame, Keys, PathInterp, Shape, Tween};

fn curve(closed: bool) -> impl Strategy<Value = Vec<DVec2>> {
    // Small counts, coincident and collinear points included.
    let n = if closed { 3..12usize } else { 2..12usize };
    n.prop_flat_map(|n| {
        proptest::collection::vec(
            prop_oneof![
                3 => (-50i32..50, -50i32..50).prop_map(|(x, y)| DVec2::new(f64::from(x), f64::from(y))),
                1 => Just(DVec2::new(1.0, 1.0)),
            ],
            n,
        )
    })
}

fn keys_strategy() -> impl Strategy<Value = Keys> {
    (any::<bool>(), 2..4usize, 0..4u8).prop_flat_map(|(closed, nk, interp)| {
        (proptest::collection::vec(curve(closed), nk), Just(closed), Just(interp)).prop_map(
            |(curves, closed, interp)| {
                let keys = curves
                    .into_iter()
                    .enumerate()
                    .map(|(k, p)| KeyFrame {
                        frame: 1.0 + 5.0 * k as f64,
                        curves: vec![KeyCurve { shape: Shape::Points(p), closed }],
                    })
                    .collect();
                let mut k = Keys::new(keys);
                k.interpolation.path = match interp {
                    0 => PathInterp::Linear,
                    1 => PathInterp::Hermite { tension: 0.0 },
                    2 => PathInterp::Rigid,
                    _ => PathInterp::CatmullRom { kind: curves::CatmullRomKind::Centripetal },
                };
                k.matches = vec![CurveMatch { samples: Some(5), ..CurveMatch::default() }];
                k
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn counts_closedness_and_keys_are_kept(keys in keys_strategy(), s in 0.0..1.0f64) {
        let t = Tween::new(&keys).unwrap();
        let n = t.tracks()[0].len();
        let (a, b) = t.frame_range();
        for f in [a + (b - a) * s, a + 0.3, b - 0.3] {
            let fr = t.eval(f);
            prop_assert_eq!(fr.curves[0].points.len(), n);
            prop_assert_eq!(fr.curves[0].closed, keys.keys[0].curves[0].closed);
            prop_assert!(fr.curves[0].points.iter().all(|p| p.is_finite()));
        }
        for (k, key) in keys.keys.iter().enumerate() {
            let fr = t.eval(key.frame);
            // Exactly the matched key, which keeps every input vertex (as a cyclic subsequence
            // for closed curves, whose start and direction may change).
            prop_assert_eq!(&fr.curves[0].points, &t.tracks()[0].keys[k]);
            let input = key.curves[0].shape.points();
            for p in input {
                prop_assert!(fr.curves[0].points.contains(p), "vertex {} of key {} lost", p, k);
            }
        }
    }

    #[test]
    fn identical_keys_never_move(p in curve(false), closed in any::<bool>(), f in 1.0..11.0f64) {
        let p = if closed && p.len() < 3 { vec![DVec2::ZERO, DVec2::X, DVec2::Y] } else { p };
        let key = |frame| KeyFrame { frame, curves: vec![KeyCurve { shape: Shape::Points(p.clone()), closed }] };
        let mut keys = Keys::new(vec![key(1.0), key(6.0), key(11.0)]);
        keys.interpolation.path = PathInterp::Hermite { tension: 0.3 };
        keys.matches = vec![CurveMatch { samples: Some(7), ..CurveMatch::default() }];
        let t = Tween::new(&keys).unwrap();
        let fr = t.eval(f);
        for (q, r) in fr.curves[0].points.iter().zip(&t.tracks()[0].keys[0]) {
            prop_assert!((*q - *r).length() <= 1e-12 * (1.0 + r.length()), "{} vs {}", q, r);
        }
    }

    #[test]
    fn rigid_motion_stays_rigid(p in curve(false), angle in -3.1..3.1f64, dx in -50.0..50.0f64,
                                s in 0.01..0.99f64) {
        let shift = DVec2::new(dx, 7.0);
        let r = DVec2::from_angle(angle);
        let q: Vec<DVec2> = p.iter().map(|&x| r.rotate(x) + shift).collect();
        let key = |frame, pts: Vec<DVec2>| KeyFrame { frame, curves: vec![KeyCurve { shape: Shape::Points(pts), closed: false }] };
        let mut keys = Keys::new(vec![key(0.0, p.clone()), key(1.0, q)]);
        keys.interpolation.path = PathInterp::Rigid;
        let t = Tween::new(&keys).unwrap();
        let f = t.eval(s);
        let m = &f.curves[0].points;
        for i in 0..p.len() {
            for j in 0..i {
                let (d0, d1) = ((p[i] - p[j]).length(), (m[i] - m[j]).length());
                prop_assert!((d0 - d1).abs() <= 1e-9 * (1.0 + d0), "{} vs {}", d0, d1);
            }
        }
    }
}
