//! Standard output that ends quietly when closed, and the verbosity context.

use std::io::Write;

use crate::Failure;

/// What every command gets besides its arguments.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ctx {
    /// `-q`: print nothing but results and errors.
    pub(crate) quiet: bool,
    /// `-v` count.
    pub(crate) verbose: u8,
}

impl Ctx {
    /// Prints a progress or information line on stderr unless `-q`.
    pub(crate) fn info(&self, msg: impl AsRef<str>) {
        if !self.quiet {
            eprintln!("{}", msg.as_ref());
        }
    }

    /// Prints a line on stderr with `-v`.
    pub(crate) fn debug(&self, msg: impl AsRef<str>) {
        if self.verbose > 0 && !self.quiet {
            eprintln!("{}", msg.as_ref());
        }
    }
}

/// Writes `text` to stdout; a closed pipe becomes [`Failure::ClosedOutput`].
pub(crate) fn print(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|()| out.flush()).map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            Failure::ClosedOutput
        } else {
            Failure::input(format!("cannot write to standard output: {e}"))
        }
    })
}
