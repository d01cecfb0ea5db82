//! MP4 (H.264) and `WebM` (VP9) through an `ffmpeg` program found on `PATH`.
//!
//! Frames are piped to ffmpeg as raw RGBA; the output is written to `NAME.part` and renamed.
//! ffmpeg runs with `-fflags +bitexact -flags:v +bitexact -map_metadata -1` and a single
//! encoder thread, so the same frames give the same bytes. Odd sizes are padded to even
//! (yuv420p needs even width and height).

use crate::ExportError;
use crate::atomic::part_path;
use geom::Raster;
use std::ffi::OsStr;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Video container and codec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// MP4 with H.264 (libx264, CRF 18, yuv420p, faststart).
    Mp4,
    /// `WebM` with VP9 (libvpx-vp9, CRF 32, constant quality).
    WebM,
}

impl VideoFormat {
    fn args(self) -> &'static [&'static str] {
        match self {
            VideoFormat::Mp4 => &[
                "-c:v",
                "libx264",
                "-preset",
                "medium",
                "-crf",
                "18",
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
                "-x264-params",
                "threads=1",
                "-f",
                "mp4",
            ],
            VideoFormat::WebM => &[
                "-c:v",
                "libvpx-vp9",
                "-crf",
                "32",
                "-b:v",
                "0",
                "-pix_fmt",
                "yuv420p",
                "-threads",
                "1",
                "-row-mt",
                "0",
                "-f",
                "webm",
            ],
        }
    }
}

/// The install hint shown when ffmpeg is missing.
pub const FFMPEG_HINT: &str = "install ffmpeg (Debian/Ubuntu: `apt-get install ffmpeg`, \
     Fedora: `dnf install ffmpeg`, macOS: `brew install ffmpeg`) or choose png, gif or apng";

/// The first executable file called `name` in the `PATH`-style list `path_var`.
pub fn find_in_path(name: &str, path_var: &OsStr) -> Option<PathBuf> {
    std::env::split_paths(path_var).map(|d| d.join(name)).find(|p| is_executable(p))
}

fn is_executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}

/// `ffmpeg` on this process's `PATH`, if any.
pub fn find_ffmpeg() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    find_in_path(if cfg!(windows) { "ffmpeg.exe" } else { "ffmpeg" }, &path)
}

/// Encodes `frames` at `fps` into `path` with the ffmpeg at `ffmpeg` (see [`find_ffmpeg`]).
/// A missing program gives [`ExportError::FfmpegNotFound`] with [`FFMPEG_HINT`]; a failing
/// one [`ExportError::FfmpegFailed`] with its message.
pub fn encode_video_with(
    ffmpeg: &Path,
    path: &Path,
    frames: &[Raster],
    fps: f64,
    format: VideoFormat,
) -> Result<(), ExportError> {
    let first = frames.first().ok_or(ExportError::NoFrames)?;
    let (w, h) = (first.width(), first.height());
    if let Some(i) = frames.iter().position(|f| f.width() != w || f.height() != h) {
        return Err(ExportError::FrameSizeMismatch {
            index: i,
            expected: (w, h),
            got: (frames[i].width(), frames[i].height()),
        });
    }
    if !(fps > 0.0 && fps.is_finite()) {
        return Err(ExportError::BadFps { fps });
    }
    let part = part_path(path);
    let mut cmd = Command::new(ffmpeg);
    cmd.args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-f", "rawvideo"])
        .args(["-pix_fmt", "rgba", "-s", &format!("{w}x{h}")])
        .args(["-framerate", &crate::num::fmt_f64(fps), "-i", "-"])
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .args(format.args())
        .args(["-fflags", "+bitexact", "-flags:v", "+bitexact", "-map_metadata", "-1"])
        .arg(&part)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut child = cmd.spawn().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            ExportError::FfmpegNotFound
        } else {
            ExportError::io(ffmpeg, e)
        }
    })?;
    let write_result = (|| -> std::io::Result<()> {
        let mut stdin = child.stdin.take().ok_or_else(|| std::io::Error::other("no stdin"))?;
        for f in frames {
            stdin.write_all(&f.to_rgba8())?;
        }
        Ok(())
    })();
    let output = child.wait_with_output().map_err(|e| ExportError::io(ffmpeg, e))?;
    if !output.status.success() || write_result.is_err() {
        let _ = std::fs::remove_file(&part);
        let mut message = String::from_utf8_lossy(&output.stderr).trim().to_string();
        if let Err(e) = write_result {
            message = format!("{message} (writing frames: {e})");
        }
        return Err(ExportError::FfmpegFailed { status: output.status.code(), message });
    }
    std::fs::rename(&part, path).map_err(|e| {
        let _ = std::fs::remove_file(&part);
        ExportError::io(path, e)
    })
}

/// [`encode_video_with`] the `ffmpeg` found on `PATH`.
pub fn encode_video(
    path: &Path,
    frames: &[Raster],
    fps: f64,
    format: VideoFormat,
) -> Result<(), ExportError> {
    let ffmpeg = find_ffmpeg().ok_or(ExportError::FfmpegNotFound)?;
    encode_video_with(&ffmpeg, path, frames, fps, format)
}
