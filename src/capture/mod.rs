//! The capture: its file format, `capture.json` ([`format`], whose items are re-exported here), and its
//! assembly from the stages' results ([`assemble`]).

pub mod assemble;
mod extras;
mod format;

pub use extras::{Extras, GaitSummary};
pub use format::*;
