//! Frame lists and output-name patterns shared by the commands.

use std::path::{Path, PathBuf};

use crate::Failure;

/// Parses a frame list: comma-separated items, each `N`, `A-B` (inclusive) or `A-BxS`
/// (every S-th frame from A to B), as render farms write them: `1-100,120,200-240x10`.
/// Negative frames are written in brackets-free form with a leading `-` only on single frames
/// and range starts (`-5-5`). The result is sorted and without duplicates.
pub(crate) fn parse_frame_list(flag: &str, spec: &str) -> Result<Vec<i64>, Failure> {
    let bad = |item: &str, why: &str| {
        Failure::input(format!(
            "{flag} {spec:?}: item {item:?} {why} (expected N, A-B or A-BxS, comma-separated)"
        ))
    };
    let mut out = Vec::new();
    for item in spec.split(',').map(str::trim) {
        if item.is_empty() {
            return Err(bad(item, "is empty"));
        }
        let (range, step) = match item.split_once('x') {
            Some((r, s)) => {
                let s: i64 =
                    s.parse().map_err(|_| bad(item, "has a step that is not an integer"))?;
                if s < 1 {
                    return Err(bad(item, "has a step below 1"));
                }
                (r, s)
            }
            None => (item, 1),
        };
        // Split "A-B" at the first '-' that is not a leading sign.
        let cut = range.char_indices().skip(1).find(|&(_, c)| c == '-').map(|(i, _)| i);
        let (a, b) = match cut {
            Some(i) => (&range[..i], &range[i + 1..]),
            None => (range, range),
        };
        let a: i64 = a.parse().map_err(|_| bad(item, "is not a number or range"))?;
        let b: i64 = b.parse().map_err(|_| bad(item, "is not a number or range"))?;
        if a > b {
            return Err(bad(item, "runs backwards"));
        }
        if (b - a) / step > 10_000_000 {
            return Err(bad(item, "asks for more than 10 million frames"));
        }
        let mut f = a;
        while f <= b {
            out.push(f);
            f += step;
        }
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// The output path of `frame` in `dir`: `frame_####.EXT` with four-digit padding (more digits
/// when needed; a leading `-` for negative frames), as Blender and Nuke name frames.
pub(crate) fn frame_file(dir: &Path, frame: i64, ext: &str) -> PathBuf {
    let name = if frame < 0 {
        format!("frame_-{:04}.{ext}", -frame)
    } else {
        format!("frame_{frame:04}.{ext}")
    };
    dir.join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_lists_parse_like_render_farms() {
        assert_eq!(
            parse_frame_list("--frames", "1-3,7,10-20x5").unwrap(),
            vec![1, 2, 3, 7, 10, 15, 20]
        );
        assert_eq!(parse_frame_list("--frames", "5").unwrap(), vec![5]);
        assert_eq!(parse_frame_list("--frames", "-2-1").unwrap(), vec![-2, -1, 0, 1]);
        assert_eq!(parse_frame_list("--frames", "3,1-3").unwrap(), vec![1, 2, 3]);
        for bad in ["", "a", "5-2", "1-10x0", "1,,2", "1-2-3"] {
            assert!(parse_frame_list("--frames", bad).is_err(), "{bad}");
        }
        assert_eq!(frame_file(Path::new("out"), 7, "png"), Path::new("out/frame_0007.png"));
        assert_eq!(frame_file(Path::new("out"), 12345, "obj"), Path::new("out/frame_12345.obj"));
    }
}
