//! Checking a capture without Blender: overlays of contours, skeleton and angles on the source frames.

pub mod draw;
pub mod overlay;
