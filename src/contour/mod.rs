//! Deformable contours (the paper's "Local Model Deformation", Eqs. 5-9): greedy snakes initialised from the
//! rigid gait model, with temporal, occlusion and leg-width terms.

pub mod greedy;
