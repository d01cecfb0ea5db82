//! Output file patterns with frame numbers: `#` runs (Blender, Houdini, Nuke) and `%0Nd`
//! (ffmpeg, Nuke).

/// Expands the frame number into `pattern`.
///
/// - A run of `#` becomes the frame zero-padded to the run's length (`frame_####.png`, 7 →
///   `frame_0007.png`); only the last run is replaced.
/// - Otherwise `%d` or `%0Nd` is replaced (`frame_%04d.png`).
/// - A pattern with neither gets `_####` inserted before the extension, as Blender appends
///   `####` to a path without `#`.
///
/// Negative frames keep their sign in front of the padding (`-0007`).
pub fn frame_path(pattern: &str, frame: i64) -> String {
    let pad = |width: usize| {
        if frame < 0 {
            format!("-{:0width$}", frame.unsigned_abs(), width = width.saturating_sub(1).max(1))
        } else {
            format!("{frame:0width$}")
        }
    };
    if let Some(end) = pattern.rfind('#') {
        let start = pattern[..=end].trim_end_matches('#').len();
        return format!("{}{}{}", &pattern[..start], pad(end + 1 - start), &pattern[end + 1..]);
    }
    if let Some(pos) = pattern.find('%') {
        let rest = &pattern[pos + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if rest[digits.len()..].starts_with('d') {
            let width = digits.parse::<usize>().unwrap_or(0);
            return format!("{}{}{}", &pattern[..pos], pad(width), &rest[digits.len() + 1..]);
        }
    }
    let (stem, ext) = match pattern.rfind('.') {
        Some(dot) if dot > pattern.rfind('/').map_or(0, |s| s + 1) => pattern.split_at(dot),
        _ => (pattern, ""),
    };
    format!("{stem}_{}{ext}", pad(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_expand_like_blender_and_ffmpeg() {
        assert_eq!(frame_path("frame_####.png", 7), "frame_0007.png");
        assert_eq!(frame_path("out/f#.png", 123), "out/f123.png");
        assert_eq!(frame_path("a##_b###.obj", 5), "a##_b005.obj");
        assert_eq!(frame_path("frame_%04d.png", 42), "frame_0042.png");
        assert_eq!(frame_path("frame_%d.png", 42), "frame_42.png");
        assert_eq!(frame_path("mesh.obj", 3), "mesh_0003.obj");
        assert_eq!(frame_path("dir.v2/mesh", 3), "dir.v2/mesh_0003");
        assert_eq!(frame_path("f_####.png", -7), "f_-007.png");
        assert_eq!(frame_path("f_####.png", 123456), "f_123456.png");
    }
}
