//! Analysis of a capture: gait events (heel strikes and toe-offs) from its joint trajectories ([`events`]), its
//! gait cycles normalised to 0..100 % and spatio-temporal tables ([`cycles`]), its score against ground truth
//! ([`eval`]; its events' against the truth's, [`event_truth`]), and the capture and score of a whole rendered
//! set ([`eval_set`]).

pub mod cycles;
pub mod eval;
pub mod eval_set;
pub mod event_truth;
pub mod events;
