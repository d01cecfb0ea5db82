//! Property tests: identity, exact similarity maps, thread-count independence.

use geom::{DVec2, Raster};
use morph::{FeatureLine, FieldOptions, FieldWarp, LineWeights};
use proptest::prelude::*;

/// f32 kernel vs exact positions (coordinates up to ~100 px).
const KERNEL_TOL: f64 = 2e-3;

fn pt() -> impl Strategy<Value = DVec2> {
    (-20.0f64..120.0, -20.0f64..120.0).prop_map(|(x, y)| DVec2::new(x, y))
}

fn line() -> impl Strategy<Value = FeatureLine> {
    (pt(), 0.0f64..std::f64::consts::TAU, 2.0f64..60.0)
        .prop_map(|(p, a, l)| FeatureLine::new(p, p + l * DVec2::new(a.cos(), a.sin())))
}

fn weights() -> impl Strategy<Value = LineWeights> {
    (0.01f64..3.0, prop_oneof![Just(2.0), Just(1.0), 0.5f64..2.0], 0.0f64..1.0)
        .prop_map(|(a, b, p)| LineWeights { a, b, p })
}

fn probe_points() -> Vec<DVec2> {
    (0..7)
        .flat_map(|i| (0..7).map(move |j| DVec2::new(3.5 + 15.0 * j as f64, 2.5 + 16.0 * i as f64)))
        .collect()
}

/// The kernel map (f32) at the probe points, through a 1-row-per-point map of a 100×100 image.
fn kernel_at(fw: &FieldWarp, pts: &[DVec2]) -> Vec<DVec2> {
    let m = fw.map(100, 100);
    pts.iter()
        .map(|p| {
            let (x, y) = ((p.x - 0.5) as usize, (p.y - 0.5) as usize);
            let v = m[y * 100 + x];
            DVec2::new(v[0] as f64, v[1] as f64)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn identity_lines_give_the_identity_map(lines in prop::collection::vec(line(), 1..8), w in weights()) {
        let opts = FieldOptions::DEFAULT.with_weights(w);
        let fw = FieldWarp::new(&lines, &lines, &[], &opts).unwrap();
        for (p, k) in probe_points().iter().zip(kernel_at(&fw, &probe_points())) {
            prop_assert!((fw.source_position(*p) - *p).length() < 1e-9);
            prop_assert!((k - *p).length() < KERNEL_TOL, "{k:?} vs {p:?}");
        }
    }

    #[test]
    fn a_similarity_applied_to_all_lines_maps_exactly(
        lines in prop::collection::vec(line(), 1..6),
        w in weights(),
        angle in -3.1f64..3.1,
        shift in pt(),
    ) {
        // Every partner is the rigid motion of its line: every line's own map is that motion,
        // so their weighted mean is too (rotation + translation, perpendicular kept in pixels).
        let (c, s) = (angle.cos(), angle.sin());
        let m = |p: DVec2| DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y) + shift;
        let there: Vec<FeatureLine> = lines.iter().map(|l| FeatureLine::new(m(l.p), m(l.q))).collect();
        let fw = FieldWarp::new(&lines, &there, &[], &FieldOptions::DEFAULT.with_weights(w)).unwrap();
        let pts = probe_points();
        for (p, k) in pts.iter().zip(kernel_at(&fw, &pts)) {
            prop_assert!((fw.source_position(*p) - m(*p)).length() < 1e-8);
            prop_assert!((k - m(*p)).length() < KERNEL_TOL * 4.0, "{k:?} vs {:?}", m(*p));
        }
    }

    #[test]
    fn a_uniform_scale_maps_exactly_with_the_perpendicular_scaled(
        lines in prop::collection::vec(line(), 1..6),
        scale in 0.3f64..3.0,
    ) {
        // With Fig. 4.48's perpendicular scaling a scaled line set is a uniform scale.
        let opts = FieldOptions { perp_scale: true, ..FieldOptions::DEFAULT };
        let there: Vec<FeatureLine> = lines.iter().map(|l| FeatureLine::new(l.p * scale, l.q * scale)).collect();
        let fw = FieldWarp::new(&lines, &there, &[], &opts).unwrap();
        for p in probe_points() {
            prop_assert!((fw.source_position(p) - p * scale).length() < 1e-8);
        }
        // Without it a single line scales along itself only.
        let l = lines[0];
        let fw = FieldWarp::new(&[l], &[FeatureLine::new(l.p * scale, l.q * scale)], &[], &FieldOptions::DEFAULT).unwrap();
        let d = (l.q - l.p).normalize();
        let n = DVec2::new(-d.y, d.x);
        let x = l.p + 0.3 * (l.q - l.p) + 4.0 * n;
        let expected = l.p * scale + 0.3 * (l.q - l.p) * scale + 4.0 * n;
        prop_assert!((fw.source_position(x) - expected).length() < 1e-8);
    }

    #[test]
    fn output_is_bit_identical_at_one_and_two_threads(
        here in prop::collection::vec(line(), 1..6),
        jitter in prop::collection::vec((-5.0f64..5.0, -5.0f64..5.0), 6),
    ) {
        let there: Vec<FeatureLine> = here
            .iter()
            .zip(&jitter)
            .map(|(l, &(dx, dy))| l.translated(DVec2::new(dx, dy)))
            .collect();
        let img = Raster::from_pixels(
            40,
            30,
            (0..1200).map(|i| [((i * 37) % 255) as f32 / 255.0, ((i * 11) % 255) as f32 / 255.0, 0.5, 1.0]).collect(),
        )
        .unwrap();
        let fw = FieldWarp::new(&here, &there, &[], &FieldOptions::DEFAULT.with_cutoff(Some(25.0))).unwrap();
        let run = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(|| fw.warp(&img));
        prop_assert_eq!(run(1), run(2));
    }
}
