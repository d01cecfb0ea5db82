//! Saving without loss: version tags of files on disk, atomic writes that refuse to overwrite
//! a file another program changed, and autosave side files.
//!
//! A document's version tag (its "etag") is a 64-bit FNV-1a hash of its bytes with their
//! length: the editor receives it with the text, and sends it back with a save. The save
//! re-reads the file; when the tag on disk differs (another program wrote the file since the
//! editor read it), the save is refused with [`StoreError::Conflict`], carrying the disk text
//! so the user can compare and choose — the file is never overwritten silently. A save with
//! `force` replaces the file after the user has seen the conflict.
//!
//! Writes are atomic: the text goes to a new temporary file in the same folder (created
//! exclusively, so an existing file or symlink of that name is never followed), is synced,
//! and is renamed over the target; the folder is synced after the rename. A crash leaves
//! either the old or the new file, never a mixture.
//!
//! Unsaved work goes to a side file `.NAME.autosave` beside the document (same atomic
//! write) while the user edits; it is offered back when the document is opened again and
//! removed by a successful save.

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a document could not be read or written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StoreError {
    /// The file changed on disk since the editor read it.
    Conflict {
        /// The tag of the file now on disk.
        disk_etag: String,
        /// The text now on disk.
        disk_text: String,
    },
    /// A file-system error.
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
    /// The file is not UTF-8 text.
    NotText {
        /// The file.
        path: String,
    },
}

impl fmt::Display for StoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StoreError::Conflict { disk_etag, .. } => write!(
                f,
                "the file was changed on disk by another program (now version {disk_etag}); \
                 reload it or save with force after comparing"
            ),
            StoreError::Io { path, message } => write!(f, "{path}: {message}"),
            StoreError::NotText { path } => write!(f, "{path}: not UTF-8 text"),
        }
    }
}

impl std::error::Error for StoreError {}

fn io_err(path: &Path, e: &std::io::Error) -> StoreError {
    StoreError::Io { path: path.display().to_string(), message: e.to_string() }
}

/// The version tag of some bytes: FNV-1a 64 of the bytes, then the length, in hex.
pub fn etag(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}-{:x}", bytes.len())
}

/// A document read from disk with its tag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loaded {
    /// The text.
    pub text: String,
    /// Its tag.
    pub etag: String,
    /// The autosaved text, when a side file exists and differs from the file.
    pub autosave: Option<String>,
}

/// Reads a text document and its autosave side file.
pub fn read(path: &Path) -> Result<Loaded, StoreError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, &e))?;
    let tag = etag(&bytes);
    let text = String::from_utf8(bytes)
        .map_err(|_| StoreError::NotText { path: path.display().to_string() })?;
    let autosave = std::fs::read_to_string(autosave_path(path)).ok().filter(|a| *a != text);
    Ok(Loaded { text, etag: tag, autosave })
}

/// The side file of `path`: `.NAME.autosave` in the same folder.
pub fn autosave_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.autosave"))
}

/// Writes `bytes` to `path` atomically (see the module docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut attempt = 0u32;
    let (tmp, mut file) = loop {
        let tmp = dir.join(format!(
            ".{name}.{}.{}.tmp",
            std::process::id(),
            &crate::security::new_token()[..8]
        ));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 8 => attempt += 1,
            Err(e) => return Err(io_err(&tmp, &e)),
        }
    };
    let result = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = result.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path, &e));
    }
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Saves `text` to `path` when the file on disk still has the tag `base` (or does not exist
/// and `base` is empty), or unconditionally with `force`. Returns the new tag and removes the
/// autosave side file.
pub fn save(path: &Path, text: &str, base: &str, force: bool) -> Result<String, StoreError> {
    match std::fs::read(path) {
        Ok(disk) => {
            let disk_etag = etag(&disk);
            if disk_etag != base && !force {
                return Err(StoreError::Conflict {
                    disk_etag,
                    disk_text: String::from_utf8_lossy(&disk).into_owned(),
                });
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if !base.is_empty() && !force {
                return Err(StoreError::Conflict {
                    disk_etag: String::new(),
                    disk_text: String::new(),
                });
            }
        }
        Err(e) => return Err(io_err(path, &e)),
    }
    write_atomic(path, text.as_bytes())?;
    let _ = std::fs::remove_file(autosave_path(path));
    Ok(etag(text.as_bytes()))
}

/// Writes the autosave side file of `path`.
pub fn autosave(path: &Path, text: &str) -> Result<(), StoreError> {
    write_atomic(&autosave_path(path), text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("inb-store-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn etags_differ_for_different_bytes() {
        assert_eq!(etag(b"abc"), etag(b"abc"));
        assert_ne!(etag(b"abc"), etag(b"abd"));
        assert_ne!(etag(b""), etag(b"\0"));
        // FNV-1a 64 of "a" is af63dc4c8601ec8c (published test vector).
        assert!(etag(b"a").starts_with("af63dc4c8601ec8c"));
    }

    #[test]
    fn save_refuses_a_file_changed_on_disk() {
        let d = tmp("conflict");
        let p = d.join("s.inb");
        std::fs::write(&p, "one\n").unwrap();
        let l = read(&p).unwrap();
        std::fs::write(&p, "changed by another program\n").unwrap();
        match save(&p, "mine\n", &l.etag, false) {
            Err(StoreError::Conflict { disk_text, .. }) => {
                assert_eq!(disk_text, "changed by another program\n")
            }
            other => panic!("expected a conflict, got {other:?}"),
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "changed by another program\n");
        let t = save(&p, "mine\n", &l.etag, true).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "mine\n");
        assert_eq!(t, etag(b"mine\n"));
        // A second save from the new base succeeds; a stale base does not.
        assert!(save(&p, "again\n", &t, false).is_ok());
        assert!(save(&p, "stale\n", &t, false).is_err());
    }

    #[test]
    fn autosave_is_offered_and_removed_by_save() {
        let d = tmp("autosave");
        let p = d.join("s.inb");
        std::fs::write(&p, "saved\n").unwrap();
        autosave(&p, "unsaved\n").unwrap();
        let l = read(&p).unwrap();
        assert_eq!(l.autosave.as_deref(), Some("unsaved\n"));
        save(&p, "unsaved\n", &l.etag, false).unwrap();
        assert!(!autosave_path(&p).exists());
        assert_eq!(read(&p).unwrap().autosave, None);
        // No temporary files are left behind.
        let names: Vec<_> =
            std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}
