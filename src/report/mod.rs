//! Checking a capture without Blender: overlays of contours, skeleton and angles on the source frames, and a
//! self-contained HTML report (angle curves against normative bands, gait parameters, reprojection accuracy).

pub mod charts;
pub mod draw;
pub mod html;
pub mod metrics;
pub mod overlay;
