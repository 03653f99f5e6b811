//! glTF 2.0: a writer (`.gltf` with a sibling `.bin`, or single-file `.glb`), a rig reader, and
//! [`rewrite_animation`], which puts a new animation on an existing document (a user's rig and mesh).
//!
//! The written asset has one node per joint (node `i` is joint `i`), a skin over all of them with
//! inverse bind matrices, a skinned stick-figure mesh at the scene root (one thin box per bone,
//! `JOINTS_0`/`WEIGHTS_0` with a single weight of 1, so every viewer shows the walker), one
//! animation with a translation channel on the root and a rotation channel on every joint
//! (LINEAR, keys at `frame_index / fps` seconds), and optionally the camera as a camera node.
//! It is written to pass the Khronos validator without warnings: POSITION and animation inputs
//! have min/max, quaternions are normalised in `f32`, the mesh node has no transform, and no
//! buffer view has a stride.
//!
//! # Bone orientation
//!
//! With [`GltfOptions::align_bones`] (the default) each joint node is re-oriented so that its
//! local +Y points at its child (the average of its children's offsets, or the tip of a leaf),
//! which is what Blender's importer expects for bone tails. The node frame of joint `i` is
//! then `W_i · A_i` for a constant rotation `A_i`; node translations and rotations are
//! `A_parent⁻¹ · offset_i` and `A_parent⁻¹ · q_i · A_i`, so every joint *position* is exactly the
//! one given by [`Skeleton::world_positions`](crate::Skeleton::world_positions).
//!
//! # Metadata
//!
//! The animation's `extras` hold `{"gaitcap": {"version", "fps", "frame_indices", "joints",
//! "confidence" (frames × joints, or null), "events", "extras"}}`; the camera's `extras` hold
//! the full [`Camera`](crate::Camera) as `{"gaitcap": {...}}`, so [`read`] can restore both.

mod read;
mod rewrite;
mod write;

use std::path::PathBuf;

use thiserror::Error;

pub use read::{from_slice, read, GltfImport, MeshInfo};
pub use rewrite::rewrite_animation;
pub use write::write;

use crate::{CameraError, MotionError};

/// Options for [`write()`].
#[derive(Clone, Debug, PartialEq)]
pub struct GltfOptions {
    /// Write a single-file binary `.glb` (else `.gltf` JSON with a sibling `.bin`).
    pub binary: bool,
    /// Add the skinned stick-figure mesh.
    pub stick_figure: bool,
    /// Half width of each stick-figure bone, metres.
    pub bone_radius_m: f32,
    /// Re-orient joint nodes so that +Y points at the child (see the module docs).
    pub align_bones: bool,
    /// Name of the animation.
    pub animation_name: String,
}

impl Default for GltfOptions {
    fn default() -> Self {
        GltfOptions {
            binary: false,
            stick_figure: true,
            bone_radius_m: 0.015,
            align_bones: true,
            animation_name: "walk".to_string(),
        }
    }
}

impl GltfOptions {
    /// Default options, binary when `path` ends in `.glb` (any case).
    pub fn for_path(path: impl AsRef<std::path::Path>) -> Self {
        let binary = path
            .as_ref()
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
        GltfOptions {
            binary,
            ..GltfOptions::default()
        }
    }
}

/// Errors of the glTF writer and reader.
#[derive(Debug, Error)]
pub enum GltfError {
    /// The motion does not fit the skeleton, or is invalid.
    #[error("invalid motion")]
    Motion(#[from] MotionError),
    /// The motion has no frames.
    #[error("the motion has no frames; a glTF animation needs at least one key")]
    NoFrames,
    /// The camera is invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// `.glb` path with `binary: false`, or `.gltf` with `binary: true`.
    #[error("`{path}` does not match `binary: {binary}`; use a `.glb` path for binary output and `.gltf` for JSON, or `GltfOptions::for_path`")]
    Extension {
        /// The path.
        path: PathBuf,
        /// The option given.
        binary: bool,
    },
    /// More joints than `JOINTS_0` (u16) can address.
    #[error("the skeleton has {0} joints; at most 65 535 fit in JOINTS_0")]
    TooManyJoints(usize),
    /// A file could not be read or written.
    #[error("cannot read or write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The document could not be parsed or serialised.
    #[error("glTF document: {0}")]
    Document(String),
    /// The document is valid glTF but has nothing usable, or data out of range.
    #[error("cannot import: {0}")]
    Import(String),
    /// The imported hierarchy is not a valid skeleton.
    #[error("invalid skeleton in glTF")]
    Skeleton(#[from] crate::SkeletonError),
}
