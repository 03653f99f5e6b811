//! Capture assembly: the stages' results turned into the capture file's records.
//!
//! **In:** the [`Sequence`]'s size and rate, the [`GlobalMotion`], the [`GaitFit`], per-frame tracked poses
//! ([`RigidFrame`]), contours ([`ContourFrame`]) and the final angles ([`FinalLeg`]). **Out:** a [`Capture`].
//! The joints are the forward kinematics of the final angles (`body2d::leg_joints`), and the angles written are
//! recomputed from those joints (`angles::leg_angles`), so file, joints and exports agree exactly.

use std::collections::BTreeMap;

use glam::DVec2;
use serde_json::json;

use super::{
    Capture, Contours, Extras, FrameRecord, GaitSummary, LegContour, LegRecord, Legs, Source,
    Subject, CAPTURE_FORMAT, CAPTURE_VERSION,
};
use crate::body::angles::leg_angles;
use crate::body::body2d::{hip_positions, leg_joints, LegGeometry};
use crate::body::PerLeg;
use crate::contour::reestimate::FinalLeg;
use crate::contour::{self, ContourFrame};
use crate::global::{self, GlobalConfig, GlobalMotion, GlobalWarning};
use crate::io::Sequence;
use crate::model::fit::RigidFrame;
use crate::model::GaitFit;
use crate::pipeline::PipelineConfig;

fn px(v: DVec2) -> [f64; 2] {
    [v.x, v.y]
}

/// Something that may be wrong with a capture, written as one sentence in `extras.warnings`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CaptureWarning {
    /// A warning of the global-motion stage.
    #[error(transparent)]
    Global(#[from] GlobalWarning),
    /// A walker-shaped motion that passed the same test as the captured walker but was not captured (a
    /// second person in view): the capture follows one walker, and the user should know which.
    #[error(
        "a second walker-shaped motion at {velocity_px_per_frame:.2} px/frame (shape-template correlation {template_ncc:.2}) was not captured; \
         the capture follows the one at {chosen_velocity_px_per_frame:.2} px/frame (correlation {chosen_template_ncc:.2})"
    )]
    OtherWalker {
        /// Its image velocity.
        velocity_px_per_frame: f64,
        /// Its shape-template correlation.
        template_ncc: f64,
        /// The captured walker's image velocity.
        chosen_velocity_px_per_frame: f64,
        /// The captured walker's template correlation (NaN when unknown).
        chosen_template_ncc: f64,
    },
}

/// Every warning of a capture: the global-motion stage's, then the walkers not captured.
pub fn warnings(global: &GlobalMotion, cfg: &GlobalConfig) -> Vec<CaptureWarning> {
    let mut w: Vec<CaptureWarning> = global.warnings.iter().cloned().map(Into::into).collect();
    w.extend(other_walkers(global, cfg));
    w
}

fn other_walkers(global: &GlobalMotion, cfg: &GlobalConfig) -> Vec<CaptureWarning> {
    let chosen = global.quality.candidates.iter().find(|c| c.chosen);
    global
        .quality
        .candidates
        .iter()
        .filter(|c| {
            !c.chosen
                && c.status == global::CandidateStatus::Scored
                && c.plausible_speed
                && c.template_ncc >= cfg.min_template_ncc
        })
        .map(|c| CaptureWarning::OtherWalker {
            velocity_px_per_frame: c.velocity_px_per_frame,
            template_ncc: c.template_ncc,
            chosen_velocity_px_per_frame: chosen
                .map_or(global.velocity_px_per_frame, |w| w.velocity_px_per_frame),
            chosen_template_ncc: chosen.map_or(f64::NAN, |w| w.template_ncc),
        })
        .collect()
}

/// Builds the capture file: final angles, joints by forward kinematics of those angles (so an export of
/// them reprojects exactly onto these joints), contours, confidence, subject and gait parameters.
#[allow(clippy::too_many_arguments)]
pub fn assemble(
    seq: &Sequence,
    global: &GlobalMotion,
    gait: &GaitFit,
    frames: &[RigidFrame],
    contours: &[ContourFrame],
    finals: &[PerLeg<FinalLeg>],
    cfg: &PipelineConfig,
    period_frames: f64,
) -> Capture {
    let h = gait.track.height_px;
    let dir = gait.track.direction;
    let g = LegGeometry::new(&cfg.model.proportions, h);
    let sep = cfg.model.proportions.hip_joint_separation() * h;
    let per_frame = frames
        .iter()
        .zip(contours)
        .zip(finals)
        .map(|((f, c), PerLeg { left, right })| {
            let pelvis = DVec2::from_array(f.pelvis_px);
            let (hip_l, hip_r) = hip_positions(pelvis, f.pelvis_rotation_deg, sep, dir);
            let leg = |hip: DVec2, fl: &FinalLeg| {
                let joints = leg_joints(hip, fl.hip_deg, fl.knee_deg, fl.ankle_deg, &g, dir);
                let d = |p: [f64; 2]| DVec2::from_array(p);
                // Angles recomputed from the joints, so file and joints agree exactly.
                let a = leg_angles(
                    d(joints.hip),
                    d(joints.knee),
                    d(joints.ankle),
                    d(joints.toe),
                    dir,
                );
                LegRecord {
                    hip_deg: a.hip_deg,
                    knee_deg: a.knee_deg,
                    ankle_deg: a.ankle_deg,
                    confidence: fl.confidence,
                    joints_px: joints,
                }
            };
            let lc = |l: &contour::LegContour| LegContour {
                front: l.front.iter().map(|p| px(*p)).collect(),
                back: l.back.iter().map(|p| px(*p)).collect(),
            };
            FrameRecord {
                index: f.index,
                pelvis_px: f.pelvis_px,
                pelvis_rotation_deg: f.pelvis_rotation_deg,
                legs: Legs {
                    left: leg(hip_l, left),
                    right: leg(hip_r, right),
                },
                contours: Contours {
                    left_leg: lc(&c.left),
                    right_leg: lc(&c.right),
                    body: c.body.iter().map(|p| px(*p)).collect(),
                },
                visible: None,
                raw: None,
            }
        })
        .collect();
    let fps = seq.info.fps;
    let mpp = cfg.height_m / h;
    let speed = global.velocity_px_per_frame.abs() * fps * mpp;
    let period_s = period_frames / fps;
    let warnings: Vec<String> = warnings(global, &cfg.global)
        .iter()
        .map(ToString::to_string)
        .collect();
    Capture {
        format: CAPTURE_FORMAT.into(),
        version: CAPTURE_VERSION,
        source: Source {
            frames: seq.info.frames,
            fps,
            width: seq.info.width as u32,
            height: seq.info.height as u32,
        },
        subject: Subject {
            direction: dir,
            height_px: h,
            height_m: cfg.height_m,
            velocity_px_per_frame: global.velocity_px_per_frame,
            gait_period_frames: period_frames,
        },
        per_frame,
        heel_strikes: None,
        extras: Extras {
            input: Some(seq.info.source.display().to_string()),
            generator: Some(format!("gaitcap {}", env!("CARGO_PKG_VERSION"))),
            gait: Some(GaitSummary {
                period_s,
                cadence_steps_per_min: 120.0 / period_s,
                stride_m: speed * period_s,
                step_m: 0.5 * speed * period_s,
                speed_m_per_s: speed,
                direction: dir,
            }),
            near_leg: Some(gait.near_leg),
            warnings: Some(warnings),
            other: BTreeMap::from([
                ("leg_widths_px".to_string(), json!(gait.leg_widths_px)),
                (
                    "model".to_string(),
                    json!({
                        "params": frames.first().map(|_| gait.rigid.params),
                        "score": gait.rigid.score,
                        "alternative_score": gait.rigid.alternative_score,
                        "prior_score": gait.rigid.prior_score,
                    }),
                ),
            ]),
        },
    }
}
