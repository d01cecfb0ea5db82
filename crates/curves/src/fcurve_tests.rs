//! Every number of Blender's own F-Curve unit test (`source/blender/blenkernel/intern/
//! fcurve_test.cc`), as listed in research/curves.md §(e): a bare `BKE_fcurve_create()`
//! (auto smoothing NONE, constant extrapolation) with keys inserted by `insert_vert_fcurve`
//! (Bezier, auto-clamped handles, 1 frame wide before recalculation).

use geom::DVec2;

use crate::{
    AutoSmoothing, Channel, ChannelOptions, Compat, EaseMode, Extrapolation, HandleType,
    Interpolation, Key, PennerFamily,
};

/// The C test's `EPSILON` (1e-7, float comparisons).
const EPSILON: f64 = 1e-7;
/// `EXPECT_FLOAT_EQ`: 4 ulps of f32.
const FLOAT_EQ: f64 = 4.0 * f32::EPSILON as f64;

fn bare() -> ChannelOptions {
    ChannelOptions::DEFAULT.with_auto_smoothing(AutoSmoothing::None)
}

fn ch(keys: Vec<Key>, opts: ChannelOptions) -> Channel {
    Channel::new(keys, opts).unwrap()
}

fn near(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol * 1f64.max(b.abs()), "{a} vs {b}");
}

/// The modified handles of `InterpolationBezier` / `ExtrapolationBezierKeys`.
fn modified_handles() -> Vec<Key> {
    vec![
        Key::new(1.0, 7.0)
            .with_free_handles(DVec2::new(0.71855, 6.22482), DVec2::new(1.35148, 7.96806)),
        Key::new(2.0, 13.0)
            .with_free_handles(DVec2::new(1.66667, 10.4136), DVec2::new(2.33333, 15.5864)),
    ]
}

#[test]
fn fcurve_empty_evaluates_to_zero() {
    assert_eq!(ch(vec![], bare()).eval(47.0), 0.0);
}

#[test]
fn fcurve_on_keys() {
    let keys = vec![Key::new(1.0, 7.0), Key::new(2.0, 13.0), Key::new(3.0, 19.0)];
    for compat in [Compat::Exact, Compat::Blender] {
        let c = ch(keys.clone(), bare().with_compat(compat));
        near(c.eval(1.0), 7.0, EPSILON);
        near(c.eval(2.0), 13.0, EPSILON);
        near(c.eval(3.0), 19.0, EPSILON);
    }
    // Within 8e-5 frames of a key Blender returns the key's value (its 1e-4 snap); the exact
    // mode evaluates the curve there instead.
    let c = ch(keys, bare().with_compat(Compat::Blender));
    let time_epsilon = f64::from(0.00008f32);
    near(c.eval(f64::from(2.0f32 - 0.00008f32)), 13.0, EPSILON);
    near(c.eval(2.0 + time_epsilon), 13.0, EPSILON);
}

#[test]
fn fcurve_interpolation_constant() {
    let c = ch(vec![Key::constant(1.0, 7.0), Key::constant(2.0, 13.0)], bare());
    near(c.eval(1.25), 7.0, EPSILON);
    near(c.eval(1.50), 7.0, EPSILON);
}

#[test]
fn fcurve_interpolation_linear() {
    let c = ch(vec![Key::linear(1.0, 7.0), Key::linear(2.0, 13.0)], bare());
    near(c.eval(1.25), 8.5, EPSILON);
    near(c.eval(1.50), 10.0, EPSILON);
    near(c.eval(1.75), 11.5, EPSILON);
}

#[test]
fn fcurve_interpolation_bezier() {
    for compat in [Compat::Exact, Compat::Blender] {
        let c = ch(vec![Key::new(1.0, 7.0), Key::new(2.0, 13.0)], bare().with_compat(compat));
        assert_eq!(c.keys()[0].interpolation, Interpolation::Bezier);
        near(c.eval(1.25), 7.8297067, EPSILON);
        near(c.eval(1.50), 10.0, EPSILON);
        near(c.eval(1.75), 12.170294, EPSILON);
        let c = ch(modified_handles(), bare().with_compat(compat));
        near(c.eval(1.25), 7.945497, EPSILON);
        near(c.eval(1.50), 9.3495407, EPSILON);
        near(c.eval(1.75), 11.088551, EPSILON);
    }
}

#[test]
fn fcurve_interpolation_bounce() {
    let c = ch(
        vec![
            Key::new(1.0, 7.0).with_ease(PennerFamily::Bounce, EaseMode::In),
            Key::new(2.0, 13.0).with_ease(PennerFamily::Bounce, EaseMode::Auto),
        ],
        bare(),
    );
    near(c.eval(1.4), 8.3649998, EPSILON);
    near(c.eval(1.5), 8.4062500, EPSILON);
    near(c.eval(1.8), 11.184999, EPSILON);
}

#[test]
fn fcurve_extrapolation_linear_keys() {
    let keys = vec![Key::linear(1.0, 7.0), Key::linear(2.0, 13.0)];
    let c = ch(keys.clone(), bare().with_extrapolation(Extrapolation::Linear));
    near(c.eval(0.75), 5.5, EPSILON);
    near(c.eval(0.50), 4.0, EPSILON);
    near(c.eval(-1.50), -8.0, EPSILON);
    near(c.eval(2.75), 17.5, EPSILON);
    near(c.eval(3.50), 22.0, EPSILON);
    let c = ch(keys, bare().with_extrapolation(Extrapolation::Constant));
    near(c.eval(0.75), 7.0, EPSILON);
    near(c.eval(-1.50), 7.0, EPSILON);
    near(c.eval(2.75), 13.0, EPSILON);
    near(c.eval(3.50), 13.0, EPSILON);
}

#[test]
fn fcurve_extrapolation_bezier_keys() {
    for compat in [Compat::Exact, Compat::Blender] {
        let c = ch(
            modified_handles(),
            bare().with_extrapolation(Extrapolation::Linear).with_compat(compat),
        );
        // f32 handle storage moves these by up to ~1e-6 relative in Blender's own result.
        near(c.eval(0.75), 6.3114409, 1e-6);
        near(c.eval(-0.50), 2.8686447, 1e-6);
        near(c.eval(2.75), 18.81946, 1e-6);
        near(c.eval(3.50), 24.63892, 1e-6);
        let c = ch(modified_handles(), bare().with_compat(compat));
        near(c.eval(0.75), 7.0, EPSILON);
        near(c.eval(-1.50), 7.0, EPSILON);
        near(c.eval(2.75), 13.0, EPSILON);
        near(c.eval(3.50), 13.0, EPSILON);
    }
}

#[test]
fn fcurve_subdivide_handles() {
    let c = ch(
        vec![
            Key::new(1.0, 0.0).with_free_handles(DVec2::new(-5.0, 0.0), DVec2::new(2.0, 4.0)),
            Key::new(13.0, 2.0).with_free_handles(DVec2::new(13.0, -2.0), DVec2::new(16.0, -3.0)),
        ],
        bare(),
    );
    let (s, i) = c.subdivided(7.375).unwrap().unwrap();
    assert_eq!(i, 1);
    let k = s.keys();
    let eq = |a: DVec2, b: [f64; 2]| {
        near(a.x, b[0], FLOAT_EQ);
        near(a.y, b[1], FLOAT_EQ);
    };
    // y_delta = 0: the curve's value at 7.375 is exactly 1.
    near(k[1].value, 1.0, FLOAT_EQ);
    eq(k[0].handle_left, [-5.0, 0.0]);
    eq(k[0].point(), [1.0, 0.0]);
    eq(k[0].handle_right, [1.5, 2.0]);
    eq(k[2].handle_left, [13.0, 0.0]);
    eq(k[2].point(), [13.0, 2.0]);
    eq(k[2].handle_right, [16.0, -3.0]);
    eq(k[1].handle_left, [4.5, 1.5]);
    eq(k[1].point(), [7.375, 1.0]);
    eq(k[1].handle_right, [10.25, 0.5]);
    // The shape is unchanged.
    for j in 0..=120 {
        let t = 1.0 + 0.1 * f64::from(j);
        near(s.eval(t), c.eval(t), 1e-12);
    }
}

#[test]
fn fcurve_insertion_order_and_move_value_with_handles() {
    // ActiveKeyframe's insertions: each new key lands at index 0, 1, 2.
    let mut c = ch(vec![Key::new(1.0, 7.5)], bare());
    for (t, v, idx) in [(8.0, 15.0, 1), (14.0, 8.2, 2)] {
        c = c.with_inserted(Key::new(t, v)).unwrap();
        assert_eq!(c.keys().iter().position(|k| k.time == t), Some(idx));
    }
    let k = c.keys()[1];
    near(k.handle_left.x, 5.2671194, FLOAT_EQ);
    near(k.handle_left.y, 15.0, FLOAT_EQ);
    near(k.handle_right.x, 10.342469, FLOAT_EQ);
    near(k.handle_right.y, 15.0, FLOAT_EQ);
    let m = k.moved_to_value(47.0);
    near(m.handle_left.x, 5.2671194, FLOAT_EQ);
    near(m.handle_left.y, 47.0, FLOAT_EQ);
    near(m.value, 47.0, FLOAT_EQ);
    near(m.handle_right.x, 10.342469, FLOAT_EQ);
    near(m.handle_right.y, 47.0, FLOAT_EQ);
    assert_eq!(k.handle_left_type, HandleType::AutoClamped);
}
