//! Analysis of a capture: gait events (heel strikes and toe-offs) from its joint trajectories ([`events`]), and
//! its score against ground truth ([`eval`]).

pub mod eval;
pub mod events;
