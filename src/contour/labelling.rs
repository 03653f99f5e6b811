//! Which leg is near the camera, decided on the tracked poses by occlusion order.
//!
//! **In:** the rigid [`GaitFit`], the posed [`Model`], the snakes' smoothed evidence ([`FrameEvidence`]) and a
//! tracker (a function from the model's per-frame poses to tracked poses, [`super::track::track`]).
//! **Out:** a [`NearLegChoice`]: the model parameters and tracked frames of the labelling whose far leg is
//! hidden where the legs overlap, and the [`Labelling`] evidence that decided it.
//!
//! The rigid model's labelling is tracked side by side with the same lines half a cycle on (legs swapped);
//! the one with less edge evidence at its far leg's hidden points wins (Fig. 6: the far leg is the one that is
//! hidden where the legs cross).

use super::track::hidden_evidence;
use crate::model::evidence::FrameEvidence;
use crate::model::fit::{GaitParams, Model, RigidFrame};
use crate::model::{GaitFit, Labelling};

/// The margin around the near leg's outline within which a far-leg point counts as hidden, fraction of the
/// walker's height.
pub const HIDDEN_MARGIN: f64 = 0.01;

/// The labelling chosen, with what the rest of the pipeline needs from it.
#[derive(Clone, Debug)]
pub struct NearLegChoice {
    /// The rigid model's parameters under the chosen labelling.
    pub params: GaitParams,
    /// The rigid model's frames under the chosen labelling when it is the swapped one (`None`: the model's own).
    pub frames: Option<Vec<RigidFrame>>,
    /// The tracked poses under the chosen labelling.
    pub tracked: Vec<RigidFrame>,
    /// The evidence that decided.
    pub labelling: Labelling,
}

/// Tracks both labellings and keeps the one whose far leg is hidden where the legs overlap.
pub fn choose_near_leg<F>(
    gait: &GaitFit,
    model: &Model<'_>,
    evidence: &[FrameEvidence],
    tracking: F,
) -> NearLegChoice
where
    F: Fn(&[RigidFrame]) -> Vec<RigidFrame> + Sync,
{
    let mut swapped_params = gait.rigid.params;
    swapped_params.right_heel_strike += 0.5 * swapped_params.period_frames;
    let swapped_frames: Vec<RigidFrame> = (0..gait.track.frames.len())
        .map(|k| model.pose(&swapped_params, k))
        .collect();
    // The two hypotheses are independent: tracked side by side.
    let (tracked, tracked_swapped) =
        rayon::join(|| tracking(&gait.frames), || tracking(&swapped_frames));
    let margin = HIDDEN_MARGIN * gait.track.height_px;
    let label = |frames: &[RigidFrame]| {
        hidden_evidence(
            frames,
            evidence,
            &gait.leg_widths_px,
            gait.near_leg,
            gait.track.direction,
            margin,
        )
        .0
    };
    let (h_model, h_swapped) = (label(&tracked), label(&tracked_swapped));
    let labelling = Labelling {
        hidden_evidence: h_model.min(h_swapped),
        swapped_hidden_evidence: h_model.max(h_swapped),
        swapped_from_model: h_swapped < h_model,
    };
    if h_swapped < h_model {
        NearLegChoice {
            params: swapped_params,
            frames: Some(swapped_frames),
            tracked: tracked_swapped,
            labelling,
        }
    } else {
        NearLegChoice {
            params: gait.rigid.params,
            frames: None,
            tracked,
            labelling,
        }
    }
}
