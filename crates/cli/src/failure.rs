//! How a command fails: bad input (exit 2) or an internal error (exit 1).

use std::process::ExitCode;

/// The failure of a command, with its exit code.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The user's input is wrong: a file, a flag or a value. Exit 2.
    Input(String),
    /// Our invariant broke. Exit 1.
    Internal(String),
    /// The work was interrupted (Ctrl-C or SIGTERM) after the message's progress. Exit 130.
    Interrupted(String),
    /// Standard output was closed (piping into `head`): stop quietly. Exit 0.
    ClosedOutput,
}

impl Failure {
    /// Bad input, with a message that names the file, line or field and the problem.
    pub(crate) fn input(msg: impl Into<String>) -> Failure {
        Failure::Input(msg.into())
    }

    /// An internal error.
    pub(crate) fn internal(msg: impl Into<String>) -> Failure {
        Failure::Internal(msg.into())
    }

    /// Prints the message on stderr and returns the exit code.
    pub(crate) fn report(self) -> ExitCode {
        match self {
            Failure::Input(m) => {
                eprintln!("inbetween: error: {m}");
                ExitCode::from(2)
            }
            Failure::Internal(m) => {
                eprintln!("inbetween: internal error: {m}");
                eprintln!("This is a bug; please report it with the command line that caused it.");
                ExitCode::from(1)
            }
            Failure::Interrupted(m) => {
                eprintln!("inbetween: interrupted: {m}");
                ExitCode::from(130)
            }
            Failure::ClosedOutput => ExitCode::SUCCESS,
        }
    }
}

impl From<inbetween_io::Error> for Failure {
    fn from(e: inbetween_io::Error) -> Failure {
        Failure::Input(e.to_string())
    }
}
