//! The Blender-compatible evaluation path ([`crate::Compat::Blender`], issue 12): Blender
//! 4.2's `fcurve_eval_keyframes` with its float32 steps — key snapping within 1e-4 frames,
//! the Bezier power-basis coefficients of `x(s) − t` formed in float32 and solved in closed
//! form (Cardano, first root in `[−1e−10, 1.000001]`), as research/curves.md §C.1 describes
//! and `blender_model.py` verifies.

use crate::channel::Channel;
use crate::easing::penner;
use crate::key::Interpolation;

fn f32r(v: f64) -> f64 {
    v as f32 as f64
}

/// Keys only (modifiers are applied by the caller), Blender's way. Returns the value and the
/// exact derivative of the segment (Blender has no derivative).
pub(crate) fn eval_keys_blender(ch: &Channel, x: f64) -> (f64, f64) {
    let keys = ch.keys();
    let n = keys.len();
    let exact = ch.eval_keys_deriv_exact(x);
    if n < 2 || x <= keys[0].time || x >= keys[n - 1].time {
        return exact;
    }
    if let Some(k) = keys.iter().find(|k| (k.time - x).abs() < 1e-4) {
        return (k.value, exact.1);
    }
    let i = keys.partition_point(|k| k.time <= x).clamp(1, n - 1) - 1;
    let (k0, k1) = (&keys[i], &keys[i + 1]);
    let v = match k0.interpolation {
        Interpolation::Bezier => bezier_segment(ch.segs_bezier()[i], x),
        Interpolation::Constant => k0.value,
        Interpolation::ConstantNext => k1.pre_value.unwrap_or(k1.value),
        Interpolation::Linear => {
            let y1 = k1.pre_value.unwrap_or(k1.value);
            (y1 - k0.value) * (x - k0.time) / (k1.time - k0.time) + k0.value
        }
        Interpolation::Ease(family) => {
            let y1 = k1.pre_value.unwrap_or(k1.value);
            penner(
                family,
                k0.easing,
                x - k0.time,
                k0.value,
                y1 - k0.value,
                k1.time - k0.time,
                &k0.params,
            )
        }
    };
    (v, exact.1)
}

const FLT_EPSILON: f64 = f32::EPSILON as f64;

fn bezier_segment(p: [geom::DVec2; 4], x: f64) -> f64 {
    let [v1, v2, v3, v4] = p;
    if (v1.y - v4.y).abs() < FLT_EPSILON
        && (v2.y - v3.y).abs() < FLT_EPSILON
        && (v3.y - v4.y).abs() < FLT_EPSILON
    {
        return v1.y;
    }
    let (q0, q1, q2, q3, xf) = (f32r(v1.x), f32r(v2.x), f32r(v3.x), f32r(v4.x), f32r(x));
    let c0 = f32r(q0 - xf);
    let c1 = f32r(3.0 * f32r(q1 - q0));
    let c2 = f32r(3.0 * f32r(f32r(q0 - f32r(2.0 * q1)) + q2));
    let c3 = f32r(f32r(q3 - q0) + f32r(3.0 * f32r(q1 - q2)));
    let Some(s) = first_root(c0, c1, c2, c3) else {
        return 0.0;
    };
    let s = f32r(s);
    let (f1, f2, f3, f4) = (v1.y, v2.y, v3.y, v4.y);
    f1 + s * 3.0 * (f2 - f1)
        + s * s * 3.0 * (f1 - 2.0 * f2 + f3)
        + s * s * s * (f4 - f1 + 3.0 * (f2 - f3))
}

/// The first real root of `c0 + c1 s + c2 s² + c3 s³` in `[−1e−10, 1.000001]`, in the order
/// Blender's `solve_cubic` reports them.
fn first_root(c0: f64, c1: f64, c2: f64, c3: f64) -> Option<f64> {
    let ok = |r: f64| (-1e-10..=1.000001).contains(&r);
    let cbrt = |v: f64| v.abs().powf(1.0 / 3.0).copysign(v);
    if c3 != 0.0 {
        let a = c2 / c3 / 3.0;
        let b = c1 / c3;
        let c = c0 / c3;
        let p = b / 3.0 - a * a;
        let q = (2.0 * a * a * a - a * b + c) / 2.0;
        let disc = q * q + p * p * p;
        if disc > 0.0 {
            let t = disc.sqrt();
            let r = cbrt(-q + t) + cbrt(-q - t) - a;
            return ok(r).then_some(r);
        } else if disc == 0.0 {
            let t = cbrt(-q);
            return [2.0 * t - a, -t - a].into_iter().find(|&r| ok(r));
        }
        let phi = (-q / (-p * p * p).sqrt()).clamp(-1.0, 1.0).acos();
        let t = (-p).sqrt();
        let cp = (phi / 3.0).cos();
        let sq = (3.0 - 3.0 * cp * cp).sqrt();
        return [2.0 * t * cp - a, -t * (cp + sq) - a, -t * (cp - sq) - a]
            .into_iter()
            .find(|&r| ok(r));
    }
    if c2 != 0.0 {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc > 0.0 {
            let r = disc.sqrt();
            return [(-c1 - r) / (2.0 * c2), (-c1 + r) / (2.0 * c2)].into_iter().find(|&r| ok(r));
        } else if disc == 0.0 {
            let r = -c1 / (2.0 * c2);
            return ok(r).then_some(r);
        }
        return None;
    }
    if c1 != 0.0 {
        let r = -c0 / c1;
        return ok(r).then_some(r);
    }
    (c0 == 0.0).then_some(0.0)
}
