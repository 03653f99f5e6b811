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

use std::error::Error;
use std::process::ExitCode;

use crate::capture::CaptureFileError;
use crate::exporters::{bvh::BvhError, gltf::GltfError, usd::UsdError};
use crate::global::GlobalError;
use crate::io::IoError;
use crate::output::export::ExportError;
use crate::output::OutputError;
use crate::pipeline::PipelineError;
use crate::report::html::ReportError;
use crate::retarget::{BoneMapError, RetargetError};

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

/// The failure class of `e`: the first error in its chain (outermost first) that gaitcap knows.
pub fn classify(e: &anyhow::Error) -> Failure {
    e.chain().find_map(class_of).unwrap_or(Failure::Other)
}

/// Writers report a failing `std::io` write as their own `Io` variant: that is an output failure.
fn writer_class(
    bvh: Option<&BvhError>,
    gltf: Option<&GltfError>,
    usd: Option<&UsdError>,
) -> Failure {
    let io = matches!(bvh, Some(BvhError::Io(_)))
        || matches!(gltf, Some(GltfError::Io { .. }))
        || matches!(usd, Some(UsdError::Io(_)));
    if io {
        Failure::Output
    } else {
        Failure::Other
    }
}

fn global_class(g: &GlobalError) -> Failure {
    match g {
        GlobalError::Empty | GlobalError::TooFewFrames { .. } => Failure::BadInput,
        GlobalError::BadFps(_) | GlobalError::BadConfig { .. } => Failure::Other,
        GlobalError::NoMotion { .. }
        | GlobalError::NoWalker { .. }
        | GlobalError::NeverInView { .. }
        | GlobalError::TooFewInView { .. }
        | GlobalError::NoPeriod { .. }
        | GlobalError::ShorterThanCycle { .. } => Failure::NoWalker,
    }
}

fn class_of(e: &(dyn Error + 'static)) -> Option<Failure> {
    if e.is::<IoError>() || e.is::<CaptureFileError>() || e.is::<BoneMapError>() {
        return Some(Failure::BadInput);
    }
    if e.is::<OutputError>() {
        return Some(Failure::Output);
    }
    if let Some(p) = e.downcast_ref::<PipelineError>() {
        return Some(match p {
            PipelineError::Global(g) => global_class(g),
            PipelineError::Model(_) => Failure::NoWalker,
            PipelineError::Preprocess(_) => Failure::BadInput,
            PipelineError::Config(_) => Failure::Other,
        });
    }
    if let Some(x) = e.downcast_ref::<ExportError>() {
        return Some(match x {
            ExportError::Output(_) | ExportError::Io { .. } => Failure::Output,
            ExportError::Bvh(b) => writer_class(Some(b), None, None),
            ExportError::Gltf(g) => writer_class(None, Some(g), None),
            ExportError::Usd(u) => writer_class(None, None, Some(u)),
            ExportError::Camera(_) => Failure::Other,
        });
    }
    if let Some(r) = e.downcast_ref::<RetargetError>() {
        return Some(match r {
            RetargetError::Rig { .. } | RetargetError::Extension { .. } | RetargetError::Map(_) => {
                Failure::BadInput
            }
            RetargetError::Output(_) | RetargetError::Io { .. } => Failure::Output,
            RetargetError::Bvh(b) => writer_class(Some(b), None, None),
            RetargetError::Gltf(g) => writer_class(None, Some(g), None),
            RetargetError::Usd(u) => writer_class(None, None, Some(u)),
            _ => Failure::Other,
        });
    }
    if let Some(r) = e.downcast_ref::<ReportError>() {
        return Some(match r {
            ReportError::Io(_) | ReportError::SizeMismatch { .. } => Failure::BadInput,
            ReportError::Output(_) => Failure::Output,
            ReportError::Draw(_) => Failure::Other,
        });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_innermost_known_error_decides_through_context() {
        let io = IoError::NotFound { path: "x".into() };
        let e = anyhow::Error::new(io).context("cannot capture x");
        assert_eq!(classify(&e), Failure::BadInput);
        let out = OutputError::Exists { path: "o".into() };
        assert_eq!(classify(&anyhow::Error::new(out)), Failure::Output);
        let nw = PipelineError::Global(GlobalError::NoMotion {
            max_frame_energy: 0,
            min_energy: 512,
        });
        let e = anyhow::Error::new(nw).context("cannot capture y");
        assert_eq!(classify(&e), Failure::NoWalker);
        let full = ExportError::Bvh(BvhError::Io(std::io::Error::other("disk full")));
        assert_eq!(classify(&anyhow::Error::new(full)), Failure::Output);
        assert_eq!(classify(&anyhow::anyhow!("something else")), Failure::Other);
        assert_eq!(Failure::NoWalker as u8, 4);
    }
}
