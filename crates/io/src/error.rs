use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A line of a text file, counted from 1.
    Line(usize),
    /// A byte offset into a binary file, counted from 0.
    Byte(u64),
}

/// A file that could not be read or written, with where and why.
///
/// Displays as `FILE:LINE: problem`, `FILE: byte N: problem` or `FILE: problem`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The file concerned.
    pub path: PathBuf,
    /// Where in the file, when known.
    pub location: Option<Location>,
    /// What is wrong, in words.
    pub message: String,
}

impl Error {
    /// A problem with the file as a whole.
    pub fn new(path: &Path, message: impl Into<String>) -> Error {
        Error { path: path.to_path_buf(), location: None, message: message.into() }
    }

    /// A problem at a line of a text file.
    pub fn at_line(path: &Path, line: usize, message: impl Into<String>) -> Error {
        Error {
            path: path.to_path_buf(),
            location: Some(Location::Line(line)),
            message: message.into(),
        }
    }

    /// A problem at a byte offset of a binary file.
    pub fn at_byte(path: &Path, byte: u64, message: impl Into<String>) -> Error {
        Error {
            path: path.to_path_buf(),
            location: Some(Location::Byte(byte)),
            message: message.into(),
        }
    }

    /// An operating-system error while opening, reading or writing `path`.
    pub fn from_io(path: &Path, e: &std::io::Error) -> Error {
        let msg = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file or directory".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            std::io::ErrorKind::IsADirectory => "is a directory, not a file".to_string(),
            std::io::ErrorKind::UnexpectedEof => "unexpected end of file (truncated?)".to_string(),
            _ => e.to_string(),
        };
        Error::new(path, msg)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match self.location {
            Some(Location::Line(l)) => write!(f, "{p}:{l}: {}", self.message),
            Some(Location::Byte(b)) => write!(f, "{p}: byte {b}: {}", self.message),
            None => write!(f, "{p}: {}", self.message),
        }
    }
}

impl std::error::Error for Error {}

/// Reads a whole file, refusing directories and files above `max_bytes`.
pub(crate) fn read_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::from_io(path, &e))?;
    if meta.is_dir() {
        return Err(Error::new(path, "is a directory, not a file"));
    }
    if meta.len() > max_bytes {
        return Err(Error::new(
            path,
            format!("file is {} bytes, more than the limit of {max_bytes}", meta.len()),
        ));
    }
    std::fs::read(path).map_err(|e| Error::from_io(path, &e))
}
