//! Test helpers shared by the inbetween crates (dev-dependency only).
//!
//! - [`assert_close!`]: compares numbers (or anything that [`Close`] covers) within an absolute
//!   tolerance and prints both values and their difference on failure.
//! - [`assert_golden`] and [`check_golden_with`]: compare output with a committed golden file; `UPDATE_GOLDEN=1` rewrites the
//!   golden, a failure writes `<name>.actual.<ext>` beside it.

use std::path::{Path, PathBuf};

/// Values that [`assert_close!`] can compare: the largest absolute componentwise difference.
pub trait Close {
    /// Largest absolute difference between the components of `self` and `other`
    /// (`f64::INFINITY` when shapes differ or a NaN is involved, unless both are NaN at the
    /// same place).
    fn max_abs_diff(&self, other: &Self) -> f64;
}

fn diff(a: f64, b: f64) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        0.0
    } else {
        let d = (a - b).abs();
        if d.is_nan() { f64::INFINITY } else { d }
    }
}

impl Close for f64 {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        diff(*self, *other)
    }
}

impl Close for f32 {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        diff(*self as f64, *other as f64)
    }
}

impl<T: Close> Close for [T] {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        if self.len() != other.len() {
            return f64::INFINITY;
        }
        self.iter().zip(other).map(|(a, b)| a.max_abs_diff(b)).fold(0.0, f64::max)
    }
}

impl<T: Close> Close for Vec<T> {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        self.as_slice().max_abs_diff(other.as_slice())
    }
}

impl<T: Close, const N: usize> Close for [T; N] {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        self.as_slice().max_abs_diff(other.as_slice())
    }
}

impl<T: Close + ?Sized> Close for &T {
    fn max_abs_diff(&self, other: &Self) -> f64 {
        (**self).max_abs_diff(*other)
    }
}

/// Asserts `|actual − expected| ≤ tol` (componentwise for slices and arrays), printing both
/// values and the difference when it fails.
///
/// ```
/// use test_support::assert_close;
/// assert_close!(0.1 + 0.2, 0.3, 1e-15);
/// assert_close!([1.0, 2.0], [1.0, 2.0 + 1e-12], 1e-9);
/// ```
#[macro_export]
macro_rules! assert_close {
    ($actual:expr, $expected:expr, $tol:expr $(,)?) => {
        $crate::assert_close!($actual, $expected, $tol, "")
    };
    ($actual:expr, $expected:expr, $tol:expr, $($msg:tt)+) => {{
        let (a, e, tol) = (&$actual, &$expected, $tol as f64);
        let d = $crate::Close::max_abs_diff(a, e);
        if d.is_nan() || d > tol {
            panic!(
                "assert_close!({}, {}) failed {}\n  actual:   {:?}\n  expected: {:?}\n  |diff|:   {:e} > tol {:e}",
                stringify!($actual), stringify!($expected), format!($($msg)+), a, e, d, tol
            );
        }
    }};
}

/// Where golden files live for the calling crate: `<crate>/tests/golden/<name>`.
pub fn golden_path(manifest_dir: &str, name: &str) -> PathBuf {
    Path::new(manifest_dir).join("tests").join("golden").join(name)
}

/// Whether `UPDATE_GOLDEN=1` is set.
pub fn updating_golden() -> bool {
    std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v == "1")
}

/// The path `<stem>.actual.<ext>` written next to a golden file when a comparison fails.
pub fn actual_path(golden: &Path) -> PathBuf {
    let stem = golden.file_stem().and_then(|s| s.to_str()).unwrap_or("golden");
    let name = match golden.extension().and_then(|e| e.to_str()) {
        Some(ext) => format!("{stem}.actual.{ext}"),
        None => format!("{stem}.actual"),
    };
    golden.with_file_name(name)
}

/// Compares `actual` bytes with the golden file at `path` using `same(golden, actual)`.
///
/// With `UPDATE_GOLDEN=1` the golden is (re)written and the comparison passes. Otherwise a
/// missing golden or a mismatch writes `<stem>.actual.<ext>` beside it and returns an error
/// message that says so.
pub fn check_golden_with(
    path: &Path,
    actual: &[u8],
    same: impl FnOnce(&[u8], &[u8]) -> Result<(), String>,
) -> Result<(), String> {
    if updating_golden() {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(path, actual).map_err(|e| format!("{}: {e}", path.display()))?;
        return Ok(());
    }
    let result = match std::fs::read(path) {
        Ok(golden) => same(&golden, actual),
        Err(e) => {
            Err(format!("cannot read golden {}: {e} (run with UPDATE_GOLDEN=1)", path.display()))
        }
    };
    if let Err(msg) = result {
        let out = actual_path(path);
        let _ = std::fs::write(&out, actual);
        return Err(format!("{msg}; actual output written to {}", out.display()));
    }
    Ok(())
}

/// [`check_golden_with`] with byte equality; panics with the message on failure.
///
/// # Panics
/// When the output differs from the golden (or the golden is missing).
pub fn assert_golden(path: &Path, actual: &[u8]) {
    if let Err(e) = check_golden_with(path, actual, |g, a| {
        if g == a {
            Ok(())
        } else {
            Err(format!(
                "{} differs from the golden ({} vs {} bytes)",
                path.display(),
                a.len(),
                g.len()
            ))
        }
    }) {
        panic!("{e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_handles_nan_and_shapes() {
        assert_eq!(f64::NAN.max_abs_diff(&f64::NAN), 0.0);
        assert_eq!(1.0f64.max_abs_diff(&f64::NAN), f64::INFINITY);
        assert_eq!(vec![1.0f64].max_abs_diff(&vec![1.0, 2.0]), f64::INFINITY);
        assert_eq!([1.0f64, 2.0].max_abs_diff(&[1.5, 2.0]), 0.5);
    }

    #[test]
    #[should_panic(expected = "|diff|")]
    fn assert_close_fails_loudly() {
        assert_close!(1.0, 1.1, 1e-3);
    }

    #[test]
    fn golden_mismatch_writes_actual() {
        let dir = std::env::temp_dir().join(format!("ts-golden-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let g = dir.join("x.txt");
        std::fs::write(&g, b"hello").unwrap();
        let r =
            check_golden_with(&g, b"world", |a, b| if a == b { Ok(()) } else { Err("no".into()) });
        if !updating_golden() {
            assert!(r.is_err());
            assert_eq!(std::fs::read(dir.join("x.actual.txt")).unwrap(), b"world");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
