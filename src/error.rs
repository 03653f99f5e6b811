//! The crate's error: every stage's error in one enum, and what kind of failure each one is.
//!
//! Each variant is transparent: it prints as the stage's own error, whose causes follow it once each. The
//! [`ErrorKind`] tells a caller (and the command line's exit code, `cli::exit`) "fix your input" from "no
//! walker in it" from "fix your disk".

use thiserror::Error;

use crate::capture::CaptureFileError;
#[cfg(feature = "cli")]
use crate::cli::batch::BatchError;
use crate::config::ConfigError;
use crate::exporters::{bvh::BvhError, gltf::GltfError, usd::UsdError};
use crate::global::GlobalError;
use crate::io::IoError;
use crate::output::export::ExportError;
use crate::output::OutputError;
use crate::pipeline::PipelineError;
#[cfg(feature = "cli")]
use crate::report::html::ReportError;
use crate::retarget::{BoneMapError, RetargetError};
use crate::rig::RigError;
use crate::synth::SynthError;

/// Any gaitcap failure.
#[derive(Debug, Error)]
pub enum Error {
    /// Frames or a video that cannot be read.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A capture or truth file that cannot be read.
    #[error(transparent)]
    CaptureFile(#[from] CaptureFileError),
    /// Settings that cannot be used.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The extraction failed.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    /// A capture that cannot be rigged.
    #[error(transparent)]
    Rig(#[from] RigError),
    /// An export failed.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// A retarget failed.
    #[error(transparent)]
    Retarget(#[from] RetargetError),
    /// A bone map that cannot be read or used.
    #[error(transparent)]
    BoneMap(#[from] BoneMapError),
    /// A report that cannot be made.
    #[cfg(feature = "cli")]
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Results that cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A batch that cannot be planned or summed up.
    #[cfg(feature = "cli")]
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// A synthetic walker that cannot be made.
    #[error(transparent)]
    Synth(#[from] SynthError),
}

/// What kind of failure an [`Error`](enum@Error) is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Input that cannot be read or is not valid: a frame, video, capture, rig or bone map.
    BadInput,
    /// Readable input without a walker that can be captured (no motion, no walker-shaped motion, never fully
    /// in view, too short for a gait cycle).
    NoWalker,
    /// Results that cannot be written (exist without `--force`, not writable, disk full).
    Output,
    /// Anything else: settings out of range, a capture that cannot be rigged, an internal limit.
    Other,
}

impl From<crate::output::fbx::FbxError> for Error {
    /// A converter that is missing or failed outside an export (looked up before one) is an export's failure.
    fn from(e: crate::output::fbx::FbxError) -> Self {
        Error::Export(ExportError::Fbx(e))
    }
}

impl Error {
    /// The kind of failure.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Io(_) | Error::CaptureFile(_) | Error::BoneMap(_) => ErrorKind::BadInput,
            Error::Output(_) => ErrorKind::Output,
            Error::Pipeline(p) => pipeline_kind(p),
            Error::Export(x) => export_kind(x),
            Error::Retarget(r) => retarget_kind(r),
            #[cfg(feature = "cli")]
            Error::Report(r) => match r {
                ReportError::Io(_) | ReportError::SizeMismatch { .. } => ErrorKind::BadInput,
                ReportError::Output(_) => ErrorKind::Output,
                ReportError::Draw(_) => ErrorKind::Other,
            },
            #[cfg(feature = "cli")]
            Error::Batch(BatchError::Output(_)) => ErrorKind::Output,
            #[cfg(feature = "cli")]
            Error::Batch(_) => ErrorKind::Other,
            Error::Synth(s) => synth_kind(s),
            Error::Config(_) | Error::Rig(_) => ErrorKind::Other,
        }
    }
}

fn pipeline_kind(p: &PipelineError) -> ErrorKind {
    match p {
        PipelineError::Global(g) => match g {
            GlobalError::Empty | GlobalError::TooFewFrames { .. } => ErrorKind::BadInput,
            GlobalError::BadFps(_) | GlobalError::BadConfig { .. } => ErrorKind::Other,
            GlobalError::NoMotion { .. }
            | GlobalError::NoWalker { .. }
            | GlobalError::NeverInView { .. }
            | GlobalError::TooFewInView { .. }
            | GlobalError::NoPeriod { .. }
            | GlobalError::ShorterThanCycle { .. } => ErrorKind::NoWalker,
        },
        PipelineError::Model(_) => ErrorKind::NoWalker,
        PipelineError::Preprocess(_) => ErrorKind::BadInput,
        PipelineError::Config(_) => ErrorKind::Other,
    }
}

fn export_kind(x: &ExportError) -> ErrorKind {
    match x {
        ExportError::Output(_) | ExportError::Io { .. } => ErrorKind::Output,
        ExportError::Bvh(b) => writer_kind(matches!(b, BvhError::Io(_))),
        ExportError::Gltf(g) => writer_kind(matches!(g, GltfError::Io { .. })),
        ExportError::Usd(u) => writer_kind(matches!(u, UsdError::Io(_))),
        ExportError::Camera(_) => ErrorKind::Other,
        ExportError::Fbx(f) => writer_kind(f.is_output()),
    }
}

fn retarget_kind(r: &RetargetError) -> ErrorKind {
    match r {
        RetargetError::Rig { .. } | RetargetError::Extension { .. } | RetargetError::Map(_) => {
            ErrorKind::BadInput
        }
        RetargetError::Output(_) | RetargetError::Io { .. } => ErrorKind::Output,
        RetargetError::Bvh(b) => writer_kind(matches!(b, BvhError::Io(_))),
        RetargetError::Gltf(g) => writer_kind(matches!(g, GltfError::Io { .. })),
        RetargetError::Usd(u) => writer_kind(matches!(u, UsdError::Io(_))),
        RetargetError::Fbx(f) => writer_kind(f.is_output()),
        _ => ErrorKind::Other,
    }
}

fn synth_kind(s: &SynthError) -> ErrorKind {
    match s {
        SynthError::Output(_) => ErrorKind::Output,
        SynthError::Encode { source, .. } => {
            writer_kind(matches!(source, image::ImageError::IoError(_)))
        }
        SynthError::Take(_) => ErrorKind::BadInput,
        SynthError::Config(_) | SynthError::Json(_) | SynthError::Motion(_) => ErrorKind::Other,
    }
}

/// Writers report a failing `std::io` write as their own `Io` variant: that is an output failure.
fn writer_kind(io: bool) -> ErrorKind {
    if io {
        ErrorKind::Output
    } else {
        ErrorKind::Other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_the_stage_errors() {
        let io = IoError::NotFound { path: "x".into() };
        assert_eq!(Error::from(io).kind(), ErrorKind::BadInput);
        let out = OutputError::Exists { path: "o".into() };
        assert_eq!(Error::from(out).kind(), ErrorKind::Output);
        let nw = PipelineError::Global(GlobalError::NoMotion {
            max_frame_energy: 0,
            min_energy: 512,
        });
        assert_eq!(Error::from(nw).kind(), ErrorKind::NoWalker);
        let full = ExportError::Bvh(BvhError::Io(std::io::Error::other("disk full")));
        assert_eq!(Error::from(full).kind(), ErrorKind::Output);
        let synth = SynthError::Output(OutputError::Exists { path: "s".into() });
        assert_eq!(Error::from(synth).kind(), ErrorKind::Output);
        #[cfg(feature = "cli")]
        {
            let batch = BatchError::Output(OutputError::Exists { path: "b".into() });
            assert_eq!(Error::from(batch).kind(), ErrorKind::Output);
        }
    }
}
