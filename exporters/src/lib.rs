//! Format writers and readers for gaitcap: BVH, glTF 2.0 and USD (UsdSkel), over three neutral
//! types, [`Skeleton`], [`Motion`] and [`Camera`]. The crate knows nothing of video or
//! extraction.
//!
//! # Conventions
//!
//! - Units are **metres**, **Y up**, right-handed. The walker moves along **+X**; the camera
//!   of a side view sits on +Z looking down −Z.
//! - Forward kinematics: `world_i = world_parent · T(offset_i [+ root translation]) · R(rotation_i)`,
//!   where `rotation_i` is the full local rotation (rest rotation already folded in); see
//!   [`skeleton`] for the exact statement. All writers reproduce these world joint positions.
//! - Time: motion frame `f` shows source video frame `frame_indices[f]`, at
//!   `frame_indices[f] / fps` seconds. glTF keys sit at that time and USD at time code
//!   `frame_indices[f]` with `timeCodesPerSecond = fps`, so source frame 0 is time 0 and
//!   frames left out of the capture are not keyed. BVH needs contiguous frames
//!   ([`Motion::to_contiguous`]); its first frame's source index goes into
//!   [`CameraFile::first_frame`].
//! - Quaternions are `glam::Quat` (x, y, z, w), unit length.
//!
//! # Modules
//!
//! - [`bvh`]: Biovision hierarchy writer and reader (centimetres by default).
//! - [`c3d`]: C3D writer for gait laboratories: point tracks in mm (angles as points), gait events, the
//!   subject's height; its own neutral input, [`c3d::C3dTrial`].
//! - [`gltf`]: glTF 2.0 (`.gltf` + `.bin`, or `.glb`) with a skinned stick figure, writer and rig reader.
//! - [`usd`]: `.usda` text with SkelRoot, Skeleton, SkelAnimation, a skinned mesh and the camera.
#![deny(missing_docs)]

pub mod bvh;
pub mod c3d;
pub mod camera;
pub mod gltf;
mod math;
pub mod motion;
mod names;
pub mod skeleton;
mod stick;
pub mod usd;

pub use camera::{Camera, CameraError, CameraFile, Pose, Projection};
pub use motion::{GaitEvent, GaitEventKind, Motion, MotionError, Side};
pub use skeleton::{Joint, Skeleton, SkeletonError};
