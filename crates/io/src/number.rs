/// The shortest decimal text that parses back to exactly `x` (ryu), without a trailing `.0`
/// for integers: `1`, `0.1`, `-2.5e-8`. NaN and infinities are written `nan`, `inf`, `-inf`.
///
/// ```
/// assert_eq!(inbetween_io::fmt_f64(0.1), "0.1");
/// assert_eq!(inbetween_io::fmt_f64(3.0), "3");
/// let x = 1.0 / 3.0;
/// assert_eq!(inbetween_io::fmt_f64(x).parse::<f64>().unwrap(), x);
/// ```
pub fn fmt_f64(x: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, x);
    s
}

/// Appends [`fmt_f64`]`(x)` to `out`.
pub fn push_f64(out: &mut String, x: f64) {
    if x.is_nan() {
        out.push_str("nan");
    } else if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
    } else if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
    } else {
        let mut buf = ryu::Buffer::new();
        let s = buf.format_finite(x);
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmt_f64_round_trips_bitwise() {
        let mut x = 0.123_456_789_f64;
        for i in 0..2000 {
            x = (x * 1.618_033_988_749_895 + i as f64 * 1e-7).fract() * 10f64.powi(i % 40 - 20);
            let s = fmt_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(fmt_f64(-0.0), "-0");
        assert_eq!(fmt_f64(1e300), "1e300");
        assert_eq!(fmt_f64(f64::MIN_POSITIVE).parse::<f64>().unwrap(), f64::MIN_POSITIVE);
    }
}
