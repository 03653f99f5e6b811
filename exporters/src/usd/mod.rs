//! USD: a `.usda` text writer for UsdSkel (SkelRoot, Skeleton, SkelAnimation), a skinned
//! stick-figure mesh and the camera.
//!
//! Layout of the written stage (`<root>` is [`UsdOptions::root_name`], `Walker` by default):
//!
//! - layer metadata: `defaultPrim`, `metersPerUnit = 1`, `upAxis = "Y"`,
//!   `timeCodesPerSecond = framesPerSecond = fps`, `startTimeCode`/`endTimeCode` = first and
//!   last frame index, and `customLayerData.gaitcap` with the frame indices, gait events
//!   (`events.heelStrikeLeft` … as frame-index arrays) and `motion.extras` as a JSON string;
//! - `/<root>` SkelRoot; `/<root>/Skel` Skeleton with `joints` (paths of identifiers; the
//!   original names in `jointNames`), `bindTransforms` (world) and `restTransforms` (local);
//! - `/<root>/Skel/Anim` SkelAnimation with `translations`, `rotations` and `scales` time
//!   samples for every joint at time code = source frame index (frames left out of the capture
//!   are not sampled), and `custom float[] gaitcap:confidence` samples (joint order);
//! - `/<root>/StickFigure` Mesh (one box per bone, `primvars:skel:jointIndices` and
//!   `jointWeights` with one influence per vertex) bound with `skel:skeleton`;
//! - `/<root>/SourceCamera` Camera. Apertures and focal length are in tenths of a scene unit as
//!   UsdGeomCamera requires: orthographic `horizontalAperture = 10 · width_m`, perspective a
//!   36 mm (0.36) wide filmback with `focalLength = focal_px · 0.36 / image_width`. The full
//!   [`Camera`](crate::Camera) is in the prim's `customData.gaitcap` as JSON.
//!
//! Joint frames are re-oriented exactly as in the glTF writer when [`UsdOptions::align_bones`]
//! is set (Blender's USD importer also points bone tails along joint +Y), leaving world joint
//! positions unchanged. Matrices are written row-major with row vectors (translation in the
//! last row), quaternions as `(w, x, y, z)`. Numbers use the shortest text that reads back
//! as the same value, so output is deterministic.

mod write;

use thiserror::Error;

pub use write::write;

use crate::{CameraError, MotionError};

/// Options for [`write()`].
#[derive(Clone, Debug, PartialEq)]
pub struct UsdOptions {
    /// Name of the SkelRoot prim (sanitised to an identifier) and `defaultPrim`.
    pub root_name: String,
    /// Add the skinned stick-figure mesh.
    pub stick_figure: bool,
    /// Half width of each stick-figure bone, metres.
    pub bone_radius_m: f32,
    /// Re-orient joint frames so that +Y points at the child.
    pub align_bones: bool,
}

impl Default for UsdOptions {
    fn default() -> Self {
        UsdOptions {
            root_name: "Walker".to_string(),
            stick_figure: true,
            bone_radius_m: 0.015,
            align_bones: true,
        }
    }
}

/// Errors of the USD writer.
#[derive(Debug, Error)]
pub enum UsdError {
    /// The motion does not fit the skeleton, or is invalid.
    #[error("invalid motion")]
    Motion(#[from] MotionError),
    /// The motion has no frames.
    #[error("the motion has no frames; a SkelAnimation needs at least one time sample")]
    NoFrames,
    /// The camera is invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}
