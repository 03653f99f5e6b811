//! The gait model: normative joint curves as periodic Hermite splines (and, as it grows, the anthropometric
//! body, leg widths by Hough and the occlusion model of the paper's "Global Articulated Motion Extraction" and
//! "Global Leg Shape Extraction").

pub mod body2d;
pub mod evidence;
pub mod fit;
pub mod hermite;
pub mod hough;
pub mod normative;
pub mod occlusion;
