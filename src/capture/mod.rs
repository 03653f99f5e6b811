//! The capture: its file format, `capture.json` ([`format`], whose items are re-exported here), and its
//! assembly from the stages' results ([`assemble`]), mapped back to source pixels when it was made at a working
//! resolution ([`source`]).

pub mod assemble;
mod extras;
mod format;
pub mod source;

pub use extras::{Extras, GaitSummary};
pub use format::*;
