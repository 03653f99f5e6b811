//! The capture: its file format, `capture.json` ([`format`], whose items are re-exported here), and its
//! assembly from the stages' results ([`assemble`]) and its zero-lag low-pass ([`filter`]).

pub mod assemble;
mod extras;
pub mod filter;
mod format;

pub use extras::{Extras, GaitSummary};
pub use format::*;
