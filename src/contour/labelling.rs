//! Which leg is near the camera, decided on the tracked poses by occlusion order.
//!
//! **In:** the rigid [`GaitFit`], the posed [`Model`], the snakes' smoothed evidence ([`FrameEvidence`]) and a
//! tracker (a function from the model's per-frame poses to tracked poses, [`super::track::track`]).
//! **Out:** a [`NearLegChoice`]: the model parameters and tracked frames of the labelling whose far leg is
//! hidden where the legs overlap, and the [`Labelling`] evidence that decided it.
//!
//! The rigid model's labelling is tracked side by side with the same lines half a cycle on (legs swapped), and
//! two pieces of image evidence over the whole sequence decide between them:
//!
//! - **floor order** ([`floor_order`]): a camera above the floor sees the nearer foot stand lower in the image
//!   (the feet are a step width apart across the walking line: 1-2 % of the walker's height at 4 m with the
//!   camera at hip height). The labelling whose near-labelled feet stand lower wins, when the difference is
//!   clear and the walker tall enough in pixels for it to be measured ([`LabellingConfig`]);
//! - otherwise **occlusion order** ([`super::track::hidden_evidence`], Fig. 6): the labelling with less edge
//!   evidence at its far leg's hidden points wins (the far leg is the one hidden where the legs cross). On low
//!   contrast (light trousers on a light wall) the near leg's own edges inside the overlap are faint and this
//!   evidence is close between the two.

use serde::{Deserialize, Serialize};

use super::track::hidden_evidence;
use crate::body::Leg;
use crate::capture::LegJoints;
use crate::model::evidence::FrameEvidence;
use crate::model::fit::{GaitParams, Model, RigidFrame};
use crate::model::{GaitFit, Labelling};

/// The margin around the near leg's outline within which a far-leg point counts as hidden, fraction of the
/// walker's height.
pub const HIDDEN_MARGIN: f64 = 0.01;

/// Settings of the near-leg choice by floor order ([`floor_order`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabellingConfig {
    /// The phases of a leg's own cycle (0 at its heel strike) in which its foot is flat on the floor and its
    /// sole's bottom edge is measured: foot flat to heel rise (default 0.12-0.4).
    pub flat_stance: [f64; 2],
    /// How far below the ankle the sole's bottom edge is looked for, fraction of the walker's height (default
    /// 0.12: the ankle is 0.04 H above the floor, the margin covers the model's error in the ankle's height).
    pub sole_search_depth: f64,
    /// Edge strength, fraction of the frame's strongest, above which a pixel belongs to the foot (default
    /// 0.25).
    pub sole_edge_level: f64,
    /// The floor order decides only when the two labellings' floor lines differ by at least this, fraction
    /// of the walker's height (default 0.005: a third of the expected 1-2 %).
    pub min_floor_difference: f64,
    /// The floor difference expected between near and far feet, fraction of the walker's height (default
    /// 0.015: the middle of the 1-2 % of a camera at hip height 4 m away); a measured difference this large
    /// counts as confidence 1 against the occlusion order's relative gap (0..1).
    pub expected_floor_difference: f64,
    /// The floor order decides only for a walker at least this tall in pixels (default 200: 1.5 % of the
    /// height must be 3 px or more, beyond the 2 px dilation of the moving-edge mask and the blur; at 320x240
    /// the walker is about 120 px and the floor order measured the wrong way round).
    pub min_height_px: f64,
}

impl Default for LabellingConfig {
    fn default() -> Self {
        Self {
            flat_stance: [0.12, 0.4],
            sole_search_depth: 0.12,
            sole_edge_level: 0.25,
            min_floor_difference: 0.005,
            expected_floor_difference: 0.015,
            min_height_px: 200.0,
        }
    }
}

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

/// Tracks both labellings and keeps the one whose near-labelled feet stand lower on the floor, or, where
/// that is not clear, the one whose far leg is hidden where the legs overlap.
pub fn choose_near_leg<F>(
    gait: &GaitFit,
    model: &Model<'_>,
    evidence: &[FrameEvidence],
    tracking: F,
    cfg: &LabellingConfig,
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
    let h = gait.track.height_px;
    let floor = |frames: &[RigidFrame]| floor_order(frames, evidence, gait.near_leg, h, cfg).0;
    // Each labelling measured on its own tracked feet; half the difference is how much lower the feet
    // labelled near stand under the model's labelling than under the swapped one.
    let floor_model = 0.5 * (floor(&tracked) - floor(&tracked_swapped));
    // Each order's confidence: the floor difference against the expected one, the occlusion evidence's
    // relative gap; the floor order decides only where it is the more confident of the two.
    let floor_confidence = floor_model.abs() / (cfg.expected_floor_difference * h);
    let occlusion_margin = (h_model - h_swapped).abs() / h_model.max(h_swapped).max(1e-9);
    let by_floor = h >= cfg.min_height_px
        && floor_model.abs() >= cfg.min_floor_difference * h
        && floor_confidence > occlusion_margin;
    let swap = if by_floor {
        floor_model < 0.0
    } else {
        h_swapped < h_model
    };
    let (h_chosen, h_other) = if swap {
        (h_swapped, h_model)
    } else {
        (h_model, h_swapped)
    };
    let labelling = Labelling {
        hidden_evidence: h_chosen,
        swapped_hidden_evidence: h_other,
        floor_difference: if swap { -floor_model } else { floor_model } / h,
        by_floor,
        swapped_from_model: swap,
    };
    if swap {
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

/// The floor line under each foot, from the image: for every frame in which a leg's foot is flat on the
/// floor ([`LabellingConfig::flat_stance`]), the bottom edge of its sole (per column between heel and toe,
/// the lowest pixel of edge strength above [`LabellingConfig::sole_edge_level`], within
/// [`LabellingConfig::sole_search_depth`] below the ankle; the median over the columns). Returns the median floor row of the `near` leg's feet minus that of the far leg's, in
/// pixels (positive: the feet labelled near stand lower in the image), and the frames measured per leg.
///
/// A camera above the floor sees the floor line of the nearer foot lower in the image (the feet stand a
/// step width apart across the walking line: at 4 m and a camera at hip height, 1-2 % of the walker's
/// height), whatever the clothing or the contrast of the legs against the background.
pub fn floor_order(
    frames: &[RigidFrame],
    evidence: &[FrameEvidence],
    near: Leg,
    height_px: f64,
    cfg: &LabellingConfig,
) -> (f64, [usize; 2]) {
    let depth = cfg.sole_search_depth * height_px;
    let [from, to] = cfg.flat_stance;
    let floors = |leg: Leg| -> Vec<f64> {
        frames
            .iter()
            .zip(evidence)
            .filter(|(f, _)| (from..to).contains(&f.legs[leg].phase))
            .filter_map(|(f, ev)| sole_bottom(&f.legs[leg].joints, ev, depth, cfg.sole_edge_level))
            .collect()
    };
    let (a, b) = (floors(near), floors(near.other()));
    let diff = match (median(&a), median(&b)) {
        (Some(x), Some(y)) => x - y,
        _ => 0.0,
    };
    (diff, [a.len(), b.len()])
}

fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[s.len() / 2])
}

/// The bottom edge of one foot's sole in one frame (see [`floor_order`]), or `None` when no column holds an
/// edge.
fn sole_bottom(j: &LegJoints, ev: &FrameEvidence, depth: f64, level: f64) -> Option<f64> {
    let level = level as f32 * ev.max;
    let (x0, x1) = (j.heel[0].min(j.toe[0]), j.heel[0].max(j.toe[0]));
    let top = j.ankle[1];
    let rows = depth.ceil() as usize;
    let bottoms: Vec<f64> = (x0.round() as i64..=x1.round() as i64)
        .filter_map(|x| {
            (0..=rows)
                .rev()
                .map(|r| top + r as f64)
                .find(|&y| ev.sample(glam::DVec2::new(x as f64, y)) >= level)
        })
        .collect();
    median(&bottoms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::PerLeg;
    use crate::io::plane::Plane;
    use crate::model::evidence::Rect;
    use crate::model::fit::LegPose;

    /// A leg whose foot spans x0..x0+20 with the ankle at row 60, at its own phase `phase`.
    fn leg(x0: f64, phase: f64) -> LegPose {
        LegPose {
            hip_deg: 0.0,
            knee_deg: 0.0,
            ankle_deg: 0.0,
            phase,
            joints: LegJoints {
                hip: [x0, 0.0],
                knee: [x0, 30.0],
                ankle: [x0, 60.0],
                heel: [x0, 66.0],
                toe: [x0 + 20.0, 66.0],
            },
        }
    }

    /// An evidence frame with a sole edge along `row` under x in `x0..x0+20`.
    fn sole(x0: usize, row: usize) -> FrameEvidence {
        let mut plane = Plane::filled(120, 100, 0.0f32);
        for x in x0..x0 + 21 {
            plane.row_mut(row)[x] = 1.0;
            plane.row_mut(row - 1)[x] = 0.6;
        }
        FrameEvidence {
            rect: Rect {
                x0: 0,
                y0: 0,
                x1: 120,
                y1: 100,
            },
            plane,
            max: 1.0,
        }
    }

    #[test]
    fn the_feet_standing_lower_are_the_near_ones() {
        // The left foot stands (flat stance) on row 72 in the first frames, the right one on row 68 later;
        // the swinging foot in each frame is outside the flat-stance phases and is not measured.
        let frames: Vec<RigidFrame> = (0..6)
            .map(|k| {
                let (l, r) = if k < 3 { (0.2, 0.7) } else { (0.7, 0.2) };
                RigidFrame {
                    index: k,
                    pelvis_px: [50.0, 0.0],
                    pelvis_rotation_deg: 0.0,
                    legs: PerLeg::new(leg(20.0, l), leg(60.0, r)),
                }
            })
            .collect();
        let evidence: Vec<FrameEvidence> = (0..6)
            .map(|k| if k < 3 { sole(20, 72) } else { sole(60, 68) })
            .collect();
        let cfg = LabellingConfig::default();
        let (d, counts) = floor_order(&frames, &evidence, Leg::Left, 100.0, &cfg);
        assert_eq!(counts, [3, 3]);
        assert!((d - 4.0).abs() < 1e-9, "{d}");
        let (d, _) = floor_order(&frames, &evidence, Leg::Right, 100.0, &cfg);
        assert!((d + 4.0).abs() < 1e-9, "{d}");
        // No sole edge at all: nothing measured, no order.
        let blank: Vec<FrameEvidence> = (0..6).map(|_| sole(90, 99)).collect();
        assert_eq!(
            floor_order(&frames, &blank, Leg::Left, 100.0, &cfg),
            (0.0, [0, 0])
        );
    }
}
