//! Unit and property tests of [`crate::Channel`]: closed forms, invariants and the Maya/USD
//! features (tangent rules, anti-regression, extrapolation, dual values).

use geom::DVec2;
use proptest::prelude::*;

use crate::channel::correct_handles;
use crate::{
    AntiRegression, AutoSmoothing, Channel, ChannelError, ChannelOptions, CycleMode, EaseMode,
    Extrapolation, HandleType, Interpolation, Key, Modifier, PennerFamily,
};
use test_support::assert_close;

fn ch(keys: Vec<Key>, opts: ChannelOptions) -> Channel {
    Channel::new(keys, opts).unwrap()
}

fn all(keys: &[(f64, f64)], ty: HandleType) -> Vec<Key> {
    keys.iter().map(|&(t, v)| Key::new(t, v).with_handle_types(ty, ty)).collect()
}

#[test]
fn hermite_with_chord_parallel_tangents_is_exactly_linear() {
    // Maya: both tangents parallel to the chord give a straight segment.
    let k0 = Key::new(0.0, 1.0).with_slopes(0.5, 1.0, 0.5, 4.0);
    let k1 = Key::new(12.0, 7.0).with_slopes(0.5, 4.0, 0.5, 1.0);
    let c = ch(vec![k0, k1], ChannelOptions::DEFAULT);
    for i in 0..=120 {
        let t = f64::from(i) * 0.1;
        assert_close!(c.eval(t), 1.0 + 0.5 * t, 1e-13);
        if t < 12.0 {
            // At the last key the derivative is the (constant) extrapolation's: closed-open.
            assert_close!(c.eval_deriv(t), 0.5, 1e-12);
        }
    }
}

#[test]
fn maya_tangent_rules_closed_forms() {
    let pts = [(0.0, 0.0), (2.0, 1.0), (6.0, 5.0), (9.0, 2.0)];
    let spline = ch(all(&pts, HandleType::Spline), ChannelOptions::DEFAULT);
    // Interior: (y+ − y−)/(t+ − t−); handles at ⅓ of each interval.
    let k = spline.keys()[1];
    assert_close!(k.right_slope(), 5.0 / 6.0, 1e-14);
    assert_close!(k.left_slope(), 5.0 / 6.0, 1e-14);
    assert_close!(k.handle_right.x, 2.0 + 4.0 / 3.0, 1e-14);
    // Ends point toward the neighbour.
    assert_close!(spline.keys()[0].right_slope(), 0.5, 1e-14);
    let flat = ch(all(&pts, HandleType::Flat), ChannelOptions::DEFAULT);
    assert!(flat.keys().iter().all(|k| k.left_slope() == 0.0 && k.right_slope() == 0.0));
    // Plateau: flat at the extremum (key 2) and the ends.
    let plateau = ch(all(&pts, HandleType::Plateau), ChannelOptions::DEFAULT);
    assert_eq!(plateau.keys()[2].right_slope(), 0.0);
    assert_eq!(plateau.keys()[0].right_slope(), 0.0);
    // Maya auto: chord slope 5/6 clamped by 3·secants (1.5 and 3): stays 5/6; at the extremum 0.
    let auto = ch(all(&pts, HandleType::MayaAuto), ChannelOptions::DEFAULT);
    assert_close!(auto.keys()[1].right_slope(), 5.0 / 6.0, 1e-14);
    assert_eq!(auto.keys()[2].right_slope(), 0.0);
    // Clamped: neighbour within 0.05 → flat.
    let near = ch(
        all(&[(0.0, 0.0), (1.0, 0.04), (2.0, 1.0)], HandleType::Clamped),
        ChannelOptions::DEFAULT,
    );
    assert_eq!(near.keys()[1].right_slope(), 0.0);
    // TCB with zero parameters equals the spline rule on any spacing.
    let tcb = ch(all(&pts, HandleType::Tcb), ChannelOptions::DEFAULT);
    for i in 1..3 {
        assert_close!(tcb.keys()[i].right_slope(), spline.keys()[i].right_slope(), 1e-14);
        assert_close!(tcb.keys()[i].left_slope(), spline.keys()[i].left_slope(), 1e-14);
    }
    // Monotone keys give a monotone curve between monotone data.
    let mono = ch(
        all(&[(0.0, 0.0), (1.0, 0.1), (2.0, 3.0), (3.0, 3.05), (4.0, 5.0)], HandleType::Monotone),
        ChannelOptions::DEFAULT,
    );
    let mut prev = f64::NEG_INFINITY;
    for i in 0..=400 {
        let v = mono.eval(f64::from(i) * 0.01);
        assert!(v >= prev - 1e-12);
        prev = v;
    }
}

#[test]
fn non_weighted_channel_is_hermite_with_the_same_slopes() {
    let keys = vec![
        Key::new(0.0, 0.0).with_free_handles(DVec2::new(-1.0, 0.0), DVec2::new(5.0, 4.0)),
        Key::new(10.0, 2.0).with_free_handles(DVec2::new(9.0, 1.0), DVec2::new(12.0, 5.0)),
    ];
    let w = ch(keys.clone(), ChannelOptions::DEFAULT.with_auto_smoothing(AutoSmoothing::None));
    let h = ch(keys, ChannelOptions::DEFAULT.with_weighted(false));
    let (k0, k1) = (h.keys()[0], h.keys()[1]);
    assert_close!(k0.handle_right.x, 10.0 / 3.0, 1e-14);
    assert_close!(k0.right_slope(), w.keys()[0].right_slope(), 1e-14);
    assert_close!(k1.left_slope(), 1.0, 1e-14);
    for i in 0..=10 {
        let t = f64::from(i);
        let u = t / 10.0;
        let expect = crate::kernels::hermite(0.0, 0.8 * 10.0, 2.0, 1.0 * 10.0, u);
        assert_close!(h.eval(t), expect, 1e-12);
    }
}

#[test]
fn anti_regression_limits() {
    let (p0, p1) = (DVec2::ZERO, DVec2::new(1.0, 1.0));
    // Keep Start saturates at (4/3, 1/3).
    let (h0, h1) = correct_handles(
        p0,
        DVec2::new(2.0, 1.0),
        DVec2::new(-1.0, 0.0),
        p1,
        AntiRegression::KeepStart,
    );
    assert_close!(h0.x, 4.0 / 3.0, 1e-14);
    assert_close!(1.0 - h1.x, 1.0 / 3.0, 1e-14);
    // Keep Start with a = 1 allows b = 1 (vertical at mid-segment); a = 1.2 shortens b.
    let (_, h1) = correct_handles(
        p0,
        DVec2::new(1.2, 0.0),
        DVec2::new(-0.5, 1.0),
        p1,
        AntiRegression::KeepStart,
    );
    let b = 1.0 - h1.x;
    assert_close!(1.2 + b - (1.2 * b).sqrt(), 1.0, 1e-12);
    // Keep Ratio lands on the ellipse with the ratio kept.
    let (h0, h1) = correct_handles(
        p0,
        DVec2::new(1.5, 0.0),
        DVec2::new(-2.0, 1.0),
        p1,
        AntiRegression::KeepRatio,
    );
    let (a, b) = (h0.x, 1.0 - h1.x);
    assert_close!(a + b - (a * b).sqrt(), 1.0, 1e-12);
    assert_close!(a / b, 1.5 / 3.0, 1e-12);
    // Contain (Blender): each handle clamped to the span on its own, scaled as a vector.
    let (h0, h1) = correct_handles(
        p0,
        DVec2::new(2.0, 4.0),
        DVec2::new(0.5, 0.5),
        p1,
        AntiRegression::Contain,
    );
    assert_close!(h0.to_array(), [1.0, 2.0], 1e-15);
    assert_close!(h1.to_array(), [0.5, 0.5], 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn x_of_s_is_monotone_after_every_anti_regression_mode(a in 0.0f64..4.0, b in 0.0f64..4.0, ya in -3.0f64..3.0, yb in -3.0f64..3.0) {
        let (p0, p1) = (DVec2::new(2.0, 0.0), DVec2::new(5.0, 1.0));
        let span = p1.x - p0.x;
        for mode in [AntiRegression::Contain, AntiRegression::KeepStart, AntiRegression::KeepRatio] {
            let (h0, h1) = correct_handles(p0, p0 + DVec2::new(a * span, ya), p1 - DVec2::new(b * span, yb), p1, mode);
            for i in 0..=1000 {
                let s = f64::from(i) / 1000.0;
                let dx = crate::kernels::bezier_deriv(p0.x, h0.x, h1.x, p1.x, s);
                prop_assert!(dx >= -1e-9, "{mode:?} a={a} b={b} s={s} dx={dx}");
            }
        }
    }

    #[test]
    fn channel_is_continuous_at_keys(
        vals in proptest::collection::vec(-5.0f64..5.0, 2..7),
        gaps in proptest::collection::vec(0.3f64..6.0, 6),
        types in proptest::collection::vec(0usize..12, 7),
        interp in proptest::collection::vec(0usize..8, 7),
        smoothing in any::<bool>(),
    ) {
        let interps = [Interpolation::Bezier, Interpolation::Linear, Interpolation::Bezier,
            Interpolation::Ease(PennerFamily::Sine), Interpolation::Ease(PennerFamily::Back),
            Interpolation::Ease(PennerFamily::Elastic), Interpolation::Ease(PennerFamily::Bounce),
            Interpolation::Ease(PennerFamily::Expo)];
        let mut t = 0.0;
        let keys: Vec<Key> = vals.iter().enumerate().map(|(i, &v)| {
            t += gaps[i % gaps.len()];
            let ty = HandleType::ALL[types[i]];
            Key::new(t, v).with_handle_types(ty, ty).with_interpolation(interps[interp[i]])
                .with_handles(DVec2::new(t - 0.7, v + 0.3), DVec2::new(t + 0.9, v - 0.2))
        }).collect();
        let opts = ChannelOptions::DEFAULT.with_auto_smoothing(if smoothing { AutoSmoothing::ContAccel } else { AutoSmoothing::None });
        let c = Channel::new(keys, opts).unwrap();
        for (i, k) in c.keys().iter().enumerate() {
            let eps = 1e-9;
            let (l, r) = (c.eval(k.time - eps), c.eval(k.time));
            prop_assert!((r - k.value).abs() <= 1e-12 * (1.0 + k.value.abs()));
            // Blender's (and Penner's) elastic leaves amplitude·2⁻¹⁰ at the segment's far end
            // and returns b + c only exactly there.
            let residual = if i > 0 && c.keys()[i - 1].interpolation == Interpolation::Ease(PennerFamily::Elastic) {
                2f64.powi(-10) * (1.0 + 0.8 + (k.value - c.keys()[i - 1].value).abs())
            } else {
                0.0
            };
            prop_assert!((l - r).abs() <= 1e-5 * (1.0 + r.abs()) + residual, "t={} left {l} right {r}", k.time);
            // Cursor and eval agree bit for bit.
            let mut cur = c.cursor();
            prop_assert_eq!(cur.eval(k.time - 0.25).to_bits(), c.eval(k.time - 0.25).to_bits());
        }
    }

    #[test]
    fn cycle_extrapolation_is_periodic(
        vals in proptest::collection::vec(-5.0f64..5.0, 2..6),
        t in -50.0f64..50.0,
        mode in 0usize..3,
    ) {
        let keys: Vec<Key> = vals.iter().enumerate().map(|(i, &v)| Key::new(1.0 + 2.5 * i as f64, v)).collect();
        let period = 2.5 * (vals.len() - 1) as f64;
        let dy = vals[vals.len() - 1] - vals[0];
        let ex = [Extrapolation::Cycle { count: 0 }, Extrapolation::CycleOffset { count: 0 }, Extrapolation::Oscillate { count: 0 }][mode];
        let c = Channel::new(keys, ChannelOptions::DEFAULT.with_extrapolation(ex)).unwrap();
        let (a, b) = (c.eval(t), c.eval(t + if mode == 2 { 2.0 * period } else { period }));
        let expect = if mode == 1 { a + dy } else { a };
        prop_assert!((b - expect).abs() <= 1e-9 * (1.0 + expect.abs()), "t={t} {a} {b}");
    }

    #[test]
    fn bad_numbers_are_errors_not_panics(which in 0usize..6, idx in 0usize..4) {
        let mut keys: Vec<Key> = (0..4).map(|i| Key::new(f64::from(i as u8), 1.0)).collect();
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][which % 3];
        match which {
            0 | 3 => keys[idx].time = bad,
            1 | 4 => keys[idx].value = bad,
            _ => keys[idx].handle_right.y = bad,
        }
        match Channel::new(keys, ChannelOptions::DEFAULT) {
            Err(ChannelError::NonFinite { index, .. }) => prop_assert_eq!(index, idx),
            Err(ChannelError::KeysNotSorted { .. }) => prop_assert!(which % 3 == 0),
            other => prop_assert!(false, "{other:?}"),
        }
    }

    #[test]
    fn derivative_matches_finite_difference(t in 0.2f64..29.8) {
        let c = Channel::new(vec![
            Key::new(0.0, 0.0),
            Key::new(7.0, 3.0).with_ease(PennerFamily::Circ, EaseMode::InOut),
            Key::new(14.0, -1.0).with_free_handles(DVec2::new(12.0, 0.0), DVec2::new(17.0, -4.0)),
            Key::linear(21.0, 2.0),
            Key::new(30.0, 1.0),
        ], ChannelOptions::DEFAULT).unwrap();
        prop_assume!(c.keys().iter().all(|k| (k.time - t).abs() > 1e-3));
        let h = 1e-6;
        let fd = (c.eval(t + h) - c.eval(t - h)) / (2.0 * h);
        let d = c.eval_deriv(t);
        prop_assert!((d - fd).abs() <= 1e-5 * (1.0 + fd.abs()), "t={t}: {d} vs {fd}");
    }
}

#[test]
fn extrapolation_modes_closed_forms() {
    let keys = vec![Key::new(0.0, 1.0), Key::new(4.0, 3.0)];
    let c = ch(
        keys.clone(),
        ChannelOptions::DEFAULT
            .with_pre(Extrapolation::Sloped(2.0))
            .with_post(Extrapolation::Sloped(-1.0)),
    );
    assert_close!(c.eval(-1.5), 1.0 - 3.0, 1e-15);
    assert_close!(c.eval(6.0), 3.0 - 2.0, 1e-15);
    assert_close!(c.eval_deriv(6.0), -1.0, 1e-15);
    // Cycle-with-offset: Maya's numCycles·(last − first).
    let c = ch(
        keys.clone(),
        ChannelOptions::DEFAULT.with_extrapolation(Extrapolation::CycleOffset { count: 0 }),
    );
    for k in 1..5 {
        let kf = f64::from(k);
        assert_close!(c.eval(1.0 + 4.0 * kf), c.eval(1.0) + 2.0 * kf, 1e-12);
        assert_close!(c.eval(1.0 - 4.0 * kf), c.eval(1.0) - 2.0 * kf, 1e-12);
    }
    // Oscillate mirrors: value at 4 + x equals value at 4 − x.
    let c = ch(
        keys.clone(),
        ChannelOptions::DEFAULT.with_extrapolation(Extrapolation::Oscillate { count: 0 }),
    );
    for x in [0.3, 1.1, 2.9] {
        assert_close!(c.eval(4.0 + x), c.eval(4.0 - x), 1e-12);
        assert_close!(c.eval(-x), c.eval(x), 1e-12);
    }
    // Finite counts hold where the last repetition ends.
    let c = ch(
        keys.clone(),
        ChannelOptions::DEFAULT.with_post(Extrapolation::CycleOffset { count: 2 }),
    );
    assert_close!(c.eval(11.0), c.eval(3.0) + 4.0, 1e-12);
    assert_close!(c.eval(100.0), 3.0 + 4.0, 1e-12);
    let c = ch(keys, ChannelOptions::DEFAULT.with_post(Extrapolation::Oscillate { count: 1 }));
    assert_close!(c.eval(100.0), 1.0, 1e-12);
}

#[test]
fn blender_cycles_modifier_counts_fall_back_to_extrapolation() {
    let keys = vec![Key::linear(0.0, 0.0), Key::linear(2.0, 2.0)];
    let m = Modifier::Cycles {
        before: CycleMode::None,
        after: CycleMode::Repeat,
        count_before: 0,
        count_after: 1,
    };
    let c = ch(
        keys,
        ChannelOptions::DEFAULT.with_extrapolation(Extrapolation::Linear).with_modifier(m),
    );
    assert_close!(c.eval(3.0), 1.0, 1e-15); // first repetition
    assert_close!(c.eval(4.5), 4.5, 1e-15); // beyond it: linear extrapolation (not a hold)
    assert_close!(c.eval(-1.0), -1.0, 1e-15); // NONE before
}

#[test]
fn dual_valued_key_jumps_exactly_at_its_time() {
    let c = ch(
        vec![
            Key::linear(0.0, 0.0),
            Key::linear(10.0, 5.0).with_pre_value(2.0),
            Key::linear(20.0, 5.0),
        ],
        ChannelOptions::DEFAULT,
    );
    assert_close!(c.eval(5.0), 1.0, 1e-15);
    assert_close!(c.eval(10.0 - 1e-9), 2.0, 1e-9);
    assert_eq!(c.eval(10.0), 5.0);
    assert_eq!(c.eval(15.0), 5.0);
}

#[test]
fn step_and_step_next() {
    let c = ch(
        vec![
            Key::constant(0.0, 1.0),
            Key::new(2.0, 3.0).with_interpolation(Interpolation::ConstantNext),
            Key::linear(4.0, 5.0),
        ],
        ChannelOptions::DEFAULT,
    );
    assert_eq!(c.eval(1.999), 1.0);
    assert_eq!(c.eval(2.0), 3.0);
    assert_eq!(c.eval(2.001), 5.0);
    assert_eq!(c.eval_deriv(1.0), 0.0);
}

#[test]
fn batch_and_cursor_equal_eval() {
    let c = ch(
        all(
            &[(0.0, 0.0), (3.0, 2.0), (4.0, -1.0), (9.0, 0.5), (12.0, 3.0)],
            HandleType::AutoClamped,
        ),
        ChannelOptions::DEFAULT,
    );
    let times: Vec<f64> = (0..500).map(|i| -2.0 + f64::from(i) * 0.033).collect();
    let mut out = vec![0.0; times.len()];
    c.eval_many(&times, &mut out);
    for (t, o) in times.iter().zip(&out) {
        assert_eq!(o.to_bits(), c.eval(*t).to_bits());
    }
    let mut rev = times.clone();
    rev.reverse();
    c.eval_many(&rev, &mut out);
    for (t, o) in rev.iter().zip(&out) {
        assert_eq!(o.to_bits(), c.eval(*t).to_bits());
    }
    let mut u = vec![0.0; 100];
    c.sample_uniform(0.0, 0.12, &mut u);
    assert_eq!(u[50].to_bits(), c.eval(6.0).to_bits());
}

#[test]
fn ten_thousand_keys_recalculate_quickly_and_stay_clamped() {
    let keys: Vec<Key> =
        (0..10_000).map(|i| Key::new(f64::from(i), (f64::from(i) * 0.37).sin())).collect();
    let c = ch(keys, ChannelOptions::DEFAULT);
    // Auto-clamped: no handle passes its neighbours' values.
    for w in c.keys().windows(2) {
        let (lo, hi) = (w[0].value.min(w[1].value), w[0].value.max(w[1].value));
        assert!(w[0].handle_right.y >= lo - 1e-9 && w[0].handle_right.y <= hi + 1e-9);
    }
}

/// Regression (session 1, found by proptest in CI-style run): keep-start with a long start
/// handle (a = 1.2998…) and a zero-width end handle left x(s) non-monotone.
#[test]
fn keep_start_with_zero_end_handle_stays_monotone() {
    let (p0, p1) = (DVec2::new(2.0, 0.0), DVec2::new(5.0, 1.0));
    let a = 1.299_811_159_767_816_6;
    let (h0, h1) =
        correct_handles(p0, p0 + DVec2::new(a * 3.0, 0.0), p1, p1, AntiRegression::KeepStart);
    for i in 0..=1000 {
        let s = f64::from(i) / 1000.0;
        let dx = crate::kernels::bezier_deriv(p0.x, h0.x, h1.x, p1.x, s);
        assert!(dx >= -1e-9, "s={s} dx={dx}");
    }
}
