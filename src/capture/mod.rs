//! The capture: its file format, `capture.json` ([`format`], whose items are re-exported here), and its
//! assembly from the stages' results ([`assemble`]), its zero-lag low-pass ([`filter`]), and mapped back to source
//! pixels when it was made at a working resolution ([`source`]).

pub mod assemble;
mod extras;
pub mod filter;
mod format;
pub mod source;

pub use extras::{Extras, GaitSummary};
pub use format::*;
