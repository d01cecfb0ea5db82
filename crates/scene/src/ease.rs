//! Easing functions for `change … ease E` spans of the command language.
//!
//! Each maps the normalised span parameter `u ∈ [0, 1]` to a progress value with
//! `E(0) = 0` and `E(1) = 1` (the spring may overshoot inside the span).

/// An easing law for one span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ease {
    /// `E(u) = u`.
    Linear,
    /// Sinusoidal ease in and out: `E(u) = (1 − cos πu) / 2`.
    Sine,
    /// Smoothstep: `E(u) = 3u² − 2u³`.
    Smooth,
    /// Quadratic ease in: `E(u) = u²`.
    In,
    /// Quadratic ease out: `E(u) = 1 − (1 − u)²`.
    Out,
    /// Quadratic ease in and out: `2u²` for `u < ½`, `1 − 2(1 − u)²` after.
    InOut,
    /// A CSS-style cubic Bézier timing curve through `(0,0)`, `(x1,y1)`, `(x2,y2)`, `(1,1)`:
    /// `x(s) = u` is solved for `s`, and `E(u) = y(s)`. `x1` and `x2` are clamped to `[0, 1]`
    /// so that `x(s)` is monotonic.
    Bezier(f64, f64, f64, f64),
    /// A damped spring of unit mass, released at rest from 0 towards 1, with the given
    /// `damping` and `stiffness` (Remotion's `spring()` parameters, default 10 and 100). The
    /// span is one second of spring time: `E(u) = x(u)`, and `E(1) = 1` exactly so that the
    /// value holds after the span.
    Spring {
        /// Damping coefficient `c` in `x'' = −k(x − 1) − c x'`.
        damping: f64,
        /// Stiffness `k`.
        stiffness: f64,
    },
    /// Any easing of the curves crate (Penner's families as Blender evaluates them, Parent's
    /// sine and parabolic ease-in/ease-out, smootherstep, steps).
    Curve(curves::Ease),
}

impl Ease {
    /// The progress at `u`, clamped to the span: `u ≤ 0` gives 0 and `u ≥ 1` gives 1.
    pub fn eval(&self, u: f64) -> f64 {
        if u.is_nan() || u <= 0.0 {
            return 0.0;
        }
        if u >= 1.0 {
            return 1.0;
        }
        match *self {
            Ease::Linear => u,
            Ease::Sine => 0.5 * (1.0 - (std::f64::consts::PI * u).cos()),
            Ease::Smooth => u * u * (3.0 - 2.0 * u),
            Ease::In => u * u,
            Ease::Out => 1.0 - (1.0 - u) * (1.0 - u),
            Ease::InOut => {
                if u < 0.5 {
                    2.0 * u * u
                } else {
                    1.0 - 2.0 * (1.0 - u) * (1.0 - u)
                }
            }
            Ease::Bezier(x1, y1, x2, y2) => {
                bezier(x1.clamp(0.0, 1.0), y1, x2.clamp(0.0, 1.0), y2, u)
            }
            Ease::Spring { damping, stiffness } => spring(damping, stiffness, u),
            Ease::Curve(e) => e.apply(u),
        }
    }
}

/// One coordinate of the cubic Bézier with end points 0 and 1 and inner controls `p1`, `p2`.
fn bez(p1: f64, p2: f64, s: f64) -> f64 {
    let t = 1.0 - s;
    3.0 * t * t * s * p1 + 3.0 * t * s * s * p2 + s * s * s
}

fn bezier(x1: f64, y1: f64, x2: f64, y2: f64, u: f64) -> f64 {
    // x(s) is monotonic for x1, x2 in [0, 1]: bisection is safe and exact enough.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if bez(x1, x2, mid) < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    bez(y1, y2, 0.5 * (lo + hi))
}

/// Closed-form damped oscillator `x'' + c x' + k (x − 1) = 0`, `x(0) = 0`, `x'(0) = 0`.
fn spring(c: f64, k: f64, t: f64) -> f64 {
    if k.is_nan() || k <= 0.0 || !c.is_finite() || c < 0.0 {
        return t;
    }
    let w0 = k.sqrt();
    let zeta = c / (2.0 * w0);
    let e = if zeta < 1.0 - 1e-9 {
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        (-zeta * w0 * t).exp() * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin())
    } else if zeta > 1.0 + 1e-9 {
        let s = (zeta * zeta - 1.0).sqrt();
        let r1 = -w0 * (zeta - s);
        let r2 = -w0 * (zeta + s);
        (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
    } else {
        (1.0 + w0 * t) * (-w0 * t).exp()
    };
    1.0 - e
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_support::assert_close;

    const ALL: [Ease; 8] = [
        Ease::Linear,
        Ease::Sine,
        Ease::Smooth,
        Ease::In,
        Ease::Out,
        Ease::InOut,
        Ease::Bezier(0.42, 0.0, 0.58, 1.0),
        Ease::Spring { damping: 10.0, stiffness: 100.0 },
    ];

    #[test]
    fn ease_endpoints_are_zero_and_one() {
        for e in ALL {
            assert_eq!(e.eval(0.0), 0.0, "{e:?}");
            assert_eq!(e.eval(1.0), 1.0, "{e:?}");
            assert_eq!(e.eval(-3.0), 0.0);
            assert_eq!(e.eval(7.0), 1.0);
        }
    }

    #[test]
    fn ease_closed_forms_at_midpoint() {
        assert_close!(Ease::Sine.eval(0.5), 0.5, 1e-15);
        assert_close!(
            Ease::Sine.eval(0.25),
            (1.0 - (std::f64::consts::PI / 4.0).cos()) / 2.0,
            1e-15
        );
        assert_close!(Ease::Smooth.eval(0.25), 0.15625, 1e-15);
        assert_close!(Ease::In.eval(0.5), 0.25, 1e-15);
        assert_close!(Ease::Out.eval(0.5), 0.75, 1e-15);
        assert_close!(Ease::InOut.eval(0.25), 0.125, 1e-15);
        // A symmetric Bézier passes through the centre.
        assert_close!(Ease::Bezier(0.42, 0.0, 0.58, 1.0).eval(0.5), 0.5, 1e-12);
        // The linear Bézier is the identity.
        assert_close!(
            Ease::Bezier(1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0).eval(0.3),
            0.3,
            1e-12
        );
    }

    #[test]
    fn ease_matches_curves_crate_forms() {
        use curves::{EaseMode, PennerFamily, PennerParams};
        let pairs = [
            (
                Ease::Sine,
                curves::Ease::Penner(PennerFamily::Sine, EaseMode::InOut, PennerParams::DEFAULT),
            ),
            (
                Ease::In,
                curves::Ease::Penner(PennerFamily::Quad, EaseMode::In, PennerParams::DEFAULT),
            ),
            (
                Ease::Out,
                curves::Ease::Penner(PennerFamily::Quad, EaseMode::Out, PennerParams::DEFAULT),
            ),
            (
                Ease::InOut,
                curves::Ease::Penner(PennerFamily::Quad, EaseMode::InOut, PennerParams::DEFAULT),
            ),
            (Ease::Smooth, curves::Ease::Smoothstep),
        ];
        for (ours, theirs) in pairs {
            for k in 0..=20 {
                let u = f64::from(k) / 20.0;
                assert_close!(ours.eval(u), Ease::Curve(theirs).eval(u), 1e-12);
            }
        }
    }

    #[test]
    fn spring_matches_underdamped_closed_form() {
        // k = 100, c = 10: ω0 = 10, ζ = 0.5, ωd = 10·√0.75.
        let t: f64 = 0.2;
        let wd = 10.0 * 0.75f64.sqrt();
        let expect = 1.0 - (-5.0 * t).exp() * ((wd * t).cos() + 5.0 / wd * (wd * t).sin());
        assert_close!(Ease::Spring { damping: 10.0, stiffness: 100.0 }.eval(t), expect, 1e-14);
        // Critically damped: c = 2√k.
        let crit = Ease::Spring { damping: 20.0, stiffness: 100.0 }.eval(t);
        assert_close!(crit, 1.0 - (1.0 + 2.0) * (-2.0f64).exp(), 1e-12);
    }
}
