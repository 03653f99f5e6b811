//! Biovision Hierarchy (BVH): our own writer and a tolerant reader.
//!
//! Written files are Y up, with 6 channels on the root (`Xposition Yposition Zposition
//! Zrotation Xrotation Yrotation`) and `Zrotation Xrotation Yrotation` on every other joint,
//! meaning `R = Rz · Rx · Ry` (channels multiply left to right, column vectors). Angles are in
//! degrees with 6 decimals and kept continuous from frame to frame; `Frame Time` is `1 / fps`.
//!
//! BVH has no rest rotations: the offsets define the zero pose, with every joint frame aligned
//! to the world. The writer therefore re-expresses the skeleton with world-aligned rest frames
//! (offsets rotated by the parent's world rest rotation) and bakes the rest rotations into the
//! written rotations, `R_bvh = Rrest_world(parent) · q · rest⁻¹ · Rrest_world(parent)⁻¹`, which
//! keeps every world joint position identical. All-zero channels therefore mean "rest pose".
//! [`write_with_channels`] writes another file's layout instead (e.g. a CMU rig's `Zrotation
//! Yrotation Xrotation`, as [`read_layout`] reads it): its channels per joint, in its order.
//!
//! The reader is ours too. `bvh_anim` 0.4 (the only BVH parser on crates.io) panics on
//! malformed hierarchies (`panic!("Unexpected root")`, unbalanced braces underflow a counter),
//! silently drops a last leaf joint that has no `End Site`, does not check `CHANNELS` counts
//! and parses in `f32`; guarding all of that from outside would need a parser of its own
//! anyway. The tests cross-check this reader against `bvh_anim` on well-formed files.

mod read;
mod write;

use thiserror::Error;

pub use read::{read, read_layout, read_with, Channel};
pub use write::{write, write_with_channels};

use crate::{MotionError, SkeletonError};

/// Length unit of a BVH file (BVH does not declare it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BvhUnits {
    /// Metres.
    Metres,
    /// Centimetres (Mixamo, MotionBuilder and most tools).
    #[default]
    Centimetres,
}

impl BvhUnits {
    /// File units per metre (1 or 100).
    pub fn per_metre(self) -> f64 {
        match self {
            BvhUnits::Metres => 1.0,
            BvhUnits::Centimetres => 100.0,
        }
    }
}

/// Options for [`write()`] and [`read_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BvhOptions {
    /// Unit of lengths in the file.
    pub units: BvhUnits,
}

/// Errors of the BVH writer and reader.
#[derive(Debug, Error)]
pub enum BvhError {
    /// The motion does not fit the skeleton, or is invalid.
    #[error("invalid motion")]
    Motion(#[from] MotionError),
    /// The motion has no frames.
    #[error("the motion has no frames; BVH needs at least one")]
    NoFrames,
    /// BVH frames must follow each other.
    #[error("BVH needs contiguous frames, but source frame {index} (motion frame {position}) is followed by {next}, leaving {missing} frames out; call `Motion::to_contiguous()` first")]
    NotContiguous {
        /// Motion frame before the gap.
        position: usize,
        /// Its source index.
        index: u32,
        /// The next source index.
        next: u32,
        /// Number of missing frames.
        missing: u32,
    },
    /// The file is malformed.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// The file is well formed but uses something this crate cannot represent.
    #[error("unsupported BVH: {0}")]
    Unsupported(String),
    /// The hierarchy is not a valid skeleton (e.g. duplicate joint names).
    #[error("invalid hierarchy")]
    Skeleton(#[from] SkeletonError),
    /// Reading or writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}
