//! Deterministic noise and seeded random numbers for expressions.
//!
//! - `random(args…)` hashes the scene seed and the bit patterns of its arguments with
//!   `SplitMix64` and maps the result to `[0, 1)`: the same arguments always give the same
//!   number, whatever the frame order or thread count (compare remotion-dev/remotion#1952).
//! - `noise(x[, y[, z]])` is Perlin's gradient noise (Perlin 2002, "Improving Noise": quintic
//!   fade `6t⁵ − 15t⁴ + 10t³`, twelve edge gradients in 3D), with the permutation replaced by a
//!   hash of the lattice point. It is 0 at every lattice point and lies in `[−1, 1]`.

/// `SplitMix64`'s finaliser (Steele, Lea & Flood 2014).
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A number in `[0, 1)` determined by `seed` and the arguments.
pub fn random(seed: u64, args: &[f64]) -> f64 {
    let mut h = mix64(seed ^ 0x5EED);
    for a in args {
        // +0.0 and −0.0 hash alike.
        let bits = if *a == 0.0 { 0 } else { a.to_bits() };
        h = mix64(h ^ bits);
    }
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

fn lattice_hash(x: i64, y: i64, z: i64) -> u64 {
    mix64(mix64(mix64(x as u64) ^ (y as u64)) ^ (z as u64))
}

fn grad(h: u64, x: f64, y: f64, z: f64) -> f64 {
    // Perlin's twelve edge directions (plus four repeats, as in the reference code).
    match h & 15 {
        0 | 12 => x + y,
        1 | 14 => -x + y,
        2 => x - y,
        3 => -x - y,
        4 => x + z,
        5 => -x + z,
        6 => x - z,
        7 => -x - z,
        8 => y + z,
        9 | 13 => -y + z,
        10 => y - z,
        _ => -y - z,
    }
}

fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// 3D gradient noise; `noise(x)` and `noise(x, y)` are the slices `y = z = 0` and `z = 0`.
pub fn noise3(x: f64, y: f64, z: f64) -> f64 {
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return 0.0;
    }
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    let (ix, iy, iz) = (fx as i64, fy as i64, fz as i64);
    let (x, y, z) = (x - fx, y - fy, z - fz);
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let g = |dx: i64, dy: i64, dz: i64| {
        grad(lattice_hash(ix + dx, iy + dy, iz + dz), x - dx as f64, y - dy as f64, z - dz as f64)
    };
    let r = lerp(
        w,
        lerp(v, lerp(u, g(0, 0, 0), g(1, 0, 0)), lerp(u, g(0, 1, 0), g(1, 1, 0))),
        lerp(v, lerp(u, g(0, 0, 1), g(1, 0, 1)), lerp(u, g(0, 1, 1), g(1, 1, 1))),
    );
    // The edge gradients bound |r| by 1 only up to rounding: clamp.
    r.clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_zero_on_lattice_and_bounded() {
        for i in -5..5 {
            for j in -3..3 {
                assert_eq!(noise3(f64::from(i), f64::from(j), 2.0), 0.0);
            }
        }
        let mut any_nonzero = false;
        for k in 0..2000 {
            let t = f64::from(k) * 0.0371;
            let n = noise3(t, t * 0.7, -t * 1.3);
            assert!((-1.0..=1.0).contains(&n));
            any_nonzero |= n.abs() > 0.05;
        }
        assert!(any_nonzero);
    }

    #[test]
    fn noise_is_continuous() {
        // Gradient noise is C¹: nearby inputs give nearby outputs.
        for k in 0..500 {
            let t = f64::from(k) * 0.113 + 0.01;
            assert!((noise3(t, 0.3, 0.0) - noise3(t + 1e-7, 0.3, 0.0)).abs() < 1e-5);
        }
    }

    #[test]
    fn random_is_deterministic_and_uniform_enough() {
        assert_eq!(random(1, &[3.0, 4.0]), random(1, &[3.0, 4.0]));
        assert_ne!(random(1, &[3.0]), random(2, &[3.0]));
        assert_eq!(random(9, &[0.0]), random(9, &[-0.0]));
        let n = 10_000;
        let mean: f64 = (0..n).map(|i| random(7, &[f64::from(i)])).sum::<f64>() / f64::from(n);
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
        assert!((0..n).all(|i| (0.0..1.0).contains(&random(7, &[f64::from(i)]))));
    }
}
