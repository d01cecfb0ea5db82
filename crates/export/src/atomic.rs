//! Atomic output files: write `NAME.part`, then rename it to `NAME`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary path used while `path` is being written: the file name with `.part`
/// appended (`frame_0001.png` → `frame_0001.png.part`), in the same folder so that the final
/// rename stays on one file system and is atomic.
pub fn part_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".part");
    path.with_file_name(name)
}

/// Writes a file atomically: `write` fills `NAME.part` (buffered), which is flushed, synced and
/// renamed to `NAME`. On any error the `.part` file is removed and `NAME` is left as it was, so
/// an interrupted export never leaves a partial file under the final name.
pub fn write_atomic<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let part = part_path(path);
    let result = (|| {
        let file = File::create(&part)?;
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&part, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&part);
    }
    result
}

/// [`write_atomic`] of a byte buffer.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_renames_and_cleans_up_on_error() {
        let dir =
            std::env::temp_dir().join(format!("inbetween-export-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("a.txt");
        assert_eq!(part_path(&target), dir.join("a.txt.part"));
        write_bytes_atomic(&target, b"one").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        // A failing writer leaves the old file and no .part behind.
        let err = write_atomic(&target, |w| {
            w.write_all(b"two")?;
            Err(io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        assert!(!part_path(&target).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
