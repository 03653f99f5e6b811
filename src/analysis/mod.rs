//! Analysis of a capture: gait events (heel strikes and toe-offs) from its joint trajectories ([`events`]), its
//! cycles normalised to 0..100 % ([`cycles`]), its score against ground truth ([`eval`]), and the capture and
//! score of a whole rendered set ([`eval_set`]).

pub mod cycles;
pub mod eval;
pub mod eval_set;
pub mod events;
