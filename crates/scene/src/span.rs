//! Source locations carried by the evaluation model, so that load-time errors (conflicts,
//! cycles) can point at the statements that caused them.

/// A byte range in one source file.
///
/// `file` is an index chosen by whoever built the scene (the script crate numbers its files
/// from 0); `start..end` are byte offsets into that file's text. The scene never reads the
/// text: it only hands spans back in its errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// Index of the source file.
    pub file: u32,
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// A span over `start..end` of file `file`.
    pub const fn new(file: u32, start: u32, end: u32) -> Self {
        Self { file, start, end }
    }

    /// The smallest span covering both (they must be in the same file; otherwise `self`).
    pub fn to(self, other: Span) -> Span {
        if self.file != other.file {
            return self;
        }
        Span { file: self.file, start: self.start.min(other.start), end: self.end.max(other.end) }
    }
}
