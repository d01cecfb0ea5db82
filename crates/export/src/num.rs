//! Lossless text numbers: the shortest decimal that parses back to the same float (`ryu`).

/// The shortest round-trip decimal of `v` (`1.0` → `"1"`, `0.1` → `"0.1"`, `1e-7` → `"1e-7"`):
/// [`inbetween_io::fmt_f64`], the project's one lossless formatter.
/// Non-finite values must be rejected by the caller first (they are written as `nan`/`inf`).
pub fn fmt_f64(v: f64) -> String {
    inbetween_io::fmt_f64(v)
}

/// The shortest round-trip decimal of an `f32` (for formats whose values are 32-bit floats).
pub fn fmt_f32(v: f32) -> String {
    if !v.is_finite() {
        return fmt_f64(v as f64);
    }
    let mut b = ryu::Buffer::new();
    trim(b.format_finite(v))
}

fn trim(s: &str) -> String {
    // ryu writes integral values as "1.0" and exponents as "1e-7"; drop the ".0".
    match s.strip_suffix(".0") {
        Some(t) => t.to_string(),
        None => s.replace(".0e", "e"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        assert_eq!(fmt_f64(1.0), "1");
        assert_eq!(fmt_f64(-0.5), "-0.5");
        assert_eq!(fmt_f64(0.1), "0.1");
        assert_eq!(fmt_f32(0.1), "0.1");
        for v in [std::f64::consts::PI, 1e-300, 123456.789e10, -2.5e-8, 5e-324] {
            assert_eq!(fmt_f64(v).parse::<f64>().unwrap(), v);
        }
        for v in [std::f32::consts::E, 1e-30, 3.4e38] {
            assert_eq!(fmt_f32(v).parse::<f32>().unwrap(), v);
        }
    }
}
