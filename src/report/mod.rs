//! Checking a capture without Blender: overlays of contours, skeleton and angles on the source frames, and a
//! self-contained HTML report (angle curves against normative bands, gait parameters, reprojection accuracy).

#[cfg(feature = "cli")]
pub mod charts;
pub mod draw;
#[cfg(feature = "cli")]
pub mod html;
#[cfg(feature = "cli")]
pub mod metrics;
pub mod overlay;
#[cfg(feature = "cli")]
pub mod tables;
