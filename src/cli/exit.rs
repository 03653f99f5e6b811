//! Exit codes: what kind of failure ended a command, found by looking at the error chain.
//!
//! In: the error a command returned. Out: the process exit code. The codes are part of gaitcap's promise
//! (README, "What gaitcap promises"), so scripts can tell "fix your input" from "fix your disk":
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | any other failure |
//! | 2 | bad usage: unknown option, missing argument (clap) |
//! | 3 | bad input: a frame, video, capture, rig or bone map that cannot be read or is not valid |
//! | 4 | no walker: the input reads, but no walker can be captured from it (no motion, no walker-shaped motion, never fully in view, too short for a gait cycle) |
//! | 5 | output: the results cannot be written (exists without `--force`, not writable, disk full) |

use std::process::ExitCode;

use crate::{Error, ErrorKind};

/// Why a command failed, as its exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Failure {
    /// Any failure not listed below.
    Other = 1,
    /// Bad usage (clap's own code).
    Usage = 2,
    /// Input that cannot be read or is not valid.
    BadInput = 3,
    /// Readable input without a walker that can be captured.
    NoWalker = 4,
    /// Results that cannot be written.
    Output = 5,
}

impl From<Failure> for ExitCode {
    fn from(f: Failure) -> Self {
        ExitCode::from(f as u8)
    }
}

impl From<ErrorKind> for Failure {
    fn from(k: ErrorKind) -> Self {
        match k {
            ErrorKind::BadInput => Failure::BadInput,
            ErrorKind::NoWalker => Failure::NoWalker,
            ErrorKind::Output => Failure::Output,
            ErrorKind::Other => Failure::Other,
        }
    }
}

/// The failure class of `e`: the kind of the outermost gaitcap [`Error`] in its chain, or
/// [`Failure::Other`] for a failure of the command line's own.
pub fn classify(e: &anyhow::Error) -> Failure {
    e.chain()
        .find_map(|c| c.downcast_ref::<Error>())
        .map_or(Failure::Other, |g| g.kind().into())
}

/// A library result as the command line takes it: the error as the crate's [`Error`], whose kind sets the
/// exit code.
pub(crate) trait Lib<T> {
    /// The result with its error converted.
    fn lib(self) -> Result<T, Error>;
}

impl<T, E: Into<Error>> Lib<T> for Result<T, E> {
    fn lib(self) -> Result<T, Error> {
        self.map_err(Into::into)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::global::GlobalError;
    use crate::io::IoError;
    use crate::pipeline::PipelineError;

    #[test]
    fn the_crate_error_decides_through_context() {
        let io = Error::from(IoError::NotFound { path: "x".into() });
        let e = anyhow::Error::new(io).context("cannot capture x");
        assert_eq!(classify(&e), Failure::BadInput);
        let nw = Error::from(PipelineError::Global(GlobalError::NoMotion {
            max_frame_energy: 0,
            min_energy: 512,
        }));
        let e = anyhow::Error::new(nw).context("cannot capture y");
        assert_eq!(classify(&e), Failure::NoWalker);
        assert_eq!(classify(&anyhow::anyhow!("something else")), Failure::Other);
        assert_eq!(Failure::NoWalker as u8, 4);
    }
}
