//! The whole extraction, frames to capture: pre-processing, global motion, the gait model, contours (two
//! passes with the skeletal re-estimation between them) and the capture assembly.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::angles::leg_angles;
use crate::capture::{
    Capture, Contours, FrameRecord, LegContour, LegRecord, Legs, Source, Subject, CAPTURE_FORMAT,
    CAPTURE_VERSION,
};
use crate::contour::reestimate::{combine, refit, FinalLeg};
use crate::contour::track::{hidden_evidence, track, TrackConfig, TrackInput};
use crate::contour::{self, ContourConfig, ContourFrame, ContourInput};
use crate::global::{self, GlobalConfig, GlobalError, GlobalMotion};
use crate::io::Sequence;
use crate::model::body2d::{hip_positions, leg_joints, LegGeometry};
use crate::model::fit::{Model, RigidFit, RigidFrame};
use crate::model::normative::NormativeCurves;
use crate::model::{self, GaitFit, Labelling, ModelConfig, ModelError};
use crate::preprocess::{self, MotionEdges, PreprocessConfig, PreprocessError};

/// Smoothing of the evidence the snakes see (Eq. 7's "smoothed edge intensity"), fraction of height:
/// 0.004 H, about 1 px for a 300 px walker.
pub const SNAKE_BLUR: f64 = 0.004;

/// Every stage's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PipelineConfig {
    /// The walker's height in metres (sets the pixel-to-metre scale).
    pub height_m: f64,
    /// Pre-processing.
    pub preprocess: PreprocessConfig,
    /// Global motion.
    pub global: GlobalConfig,
    /// Gait model.
    pub model: ModelConfig,
    /// Contours.
    pub contour: ContourConfig,
    /// Per-frame pose tracking between the model and the contours.
    pub track: TrackConfig,
}

/// Default walker height when none is given (`docs/conventions.md`).
pub const DEFAULT_HEIGHT_M: f64 = 1.75;

impl Default for PipelineConfig {
    fn default() -> Self {
        Self {
            height_m: DEFAULT_HEIGHT_M,
            preprocess: PreprocessConfig::default(),
            global: GlobalConfig::default(),
            model: ModelConfig::default(),
            contour: ContourConfig::default(),
            track: TrackConfig::default(),
        }
    }
}

/// A failed extraction.
#[derive(Debug, Error)]
pub enum PipelineError {
    /// Pre-processing failed.
    #[error(transparent)]
    Preprocess(#[from] PreprocessError),
    /// No walker could be found.
    #[error(transparent)]
    Global(#[from] GlobalError),
    /// The gait model could not be fitted.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A setting is out of range.
    #[error("invalid setting: {0}")]
    Config(String),
}

/// A pipeline stage, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Moving edges.
    Preprocess,
    /// Global motion.
    Global,
    /// Rigid gait model.
    Model,
    /// First contour pass.
    Contours1,
    /// Second contour pass.
    Contours2,
    /// Writing the capture.
    Assemble,
}

impl Stage {
    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Preprocess => "moving edges",
            Stage::Global => "global motion",
            Stage::Model => "gait model",
            Stage::Contours1 => "contours, pass 1",
            Stage::Contours2 => "contours, pass 2",
            Stage::Assemble => "capture",
        }
    }
}

/// Every intermediate result, for tests, benchmarks and diagnostics.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Moving edges.
    pub edges: MotionEdges,
    /// Global motion.
    pub global: GlobalMotion,
    /// Rigid model fit.
    pub gait: GaitFit,
    /// The tracked poses after the re-estimation from the first contour pass (the second pass's start).
    pub refit_frames: Vec<RigidFrame>,
    /// Second-pass contours.
    pub contours: Vec<ContourFrame>,
    /// The capture.
    pub capture: Capture,
}

/// Runs the whole extraction on a sequence, calling `progress` as each stage starts.
///
/// # Errors
/// A stage's error: no walker, too few frames, invalid settings.
pub fn run(
    seq: &Sequence,
    cfg: &PipelineConfig,
    progress: &mut dyn FnMut(Stage),
) -> Result<Outputs, PipelineError> {
    if !(cfg.height_m.is_finite() && cfg.height_m > 0.3 && cfg.height_m < 3.0) {
        return Err(PipelineError::Config(format!(
            "walker height {} m is not a human height (0.3-3 m)",
            cfg.height_m
        )));
    }
    progress(Stage::Preprocess);
    let edges = preprocess::moving_edges(seq, &cfg.preprocess)?;
    progress(Stage::Global);
    let global = global::estimate(&edges, &cfg.global)?;
    progress(Stage::Model);
    let (gait, fit_evidence) = model::estimate_with_evidence(&edges, &global, &cfg.model)?;

    let curves = NormativeCurves::embedded();
    let mut m = Model::new(
        &curves,
        &cfg.model.proportions,
        &gait.occlusion,
        &gait.track,
    );
    m.widths = gait.leg_widths_px;
    let evidence = model::track_evidence(&edges, &gait.track, SNAKE_BLUR);
    fn input<'a>(
        evidence: &'a [crate::model::evidence::FrameEvidence],
        frames: &'a [RigidFrame],
        gait: &'a GaitFit,
        cfg: &PipelineConfig,
    ) -> ContourInput<'a> {
        ContourInput {
            evidence,
            frames,
            widths: gait.leg_widths_px,
            occlusion: &gait.occlusion,
            near: gait.near_leg,
            direction: gait.track.direction,
            height_px: gait.track.height_px,
            proportions: cfg.model.proportions,
        }
    }
    let tracking = |frames: &[RigidFrame]| {
        track(
            &TrackInput {
                evidence: &fit_evidence,
                frames,
                widths: gait.leg_widths_px,
                geometry: LegGeometry::new(&cfg.model.proportions, gait.track.height_px),
                occlusion: &gait.occlusion,
                near: gait.near_leg,
                direction: gait.track.direction,
            },
            &cfg.track,
        )
    };
    progress(Stage::Contours1);
    // Which leg is near, by occlusion order on the tracked poses: track both labellings (the model's and
    // the same lines half a cycle on, legs swapped) and keep the one whose far leg is hidden where the legs
    // overlap.
    let mut swapped_params = gait.rigid.params;
    swapped_params.right_heel_strike += 0.5 * swapped_params.period_frames;
    let swapped_frames: Vec<RigidFrame> = (0..gait.track.frames.len())
        .map(|k| m.pose(&swapped_params, k))
        .collect();
    // The two hypotheses are independent: tracked side by side.
    let (mut tracked, tracked_swapped) =
        rayon::join(|| tracking(&gait.frames), || tracking(&swapped_frames));
    let margin = 0.01 * gait.track.height_px;
    let label = |frames: &[RigidFrame]| {
        hidden_evidence(
            frames,
            &evidence,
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
    let (mut chosen_params, mut chosen_frames) = (gait.rigid.params, None);
    if h_swapped < h_model {
        chosen_params = swapped_params;
        chosen_frames = Some(swapped_frames);
        tracked = tracked_swapped;
    }
    let first = contour::adapt(&input(&evidence, &tracked, &gait, cfg), &cfg.contour);
    // The paper's second pass: re-estimate the skeletal model from the contours, then adapt again.
    let params = refit(&m, chosen_params, &first);
    let model_frames: Vec<RigidFrame> = (0..gait.track.frames.len())
        .map(|k| m.pose(&params, k))
        .collect();
    progress(Stage::Contours2);
    let refit_frames = tracking(&model_frames);
    let contours = contour::adapt(&input(&evidence, &refit_frames, &gait, cfg), &cfg.contour);
    progress(Stage::Assemble);
    let gait = GaitFit {
        rigid: RigidFit {
            params: chosen_params,
            ..gait.rigid
        },
        frames: chosen_frames.unwrap_or(gait.frames),
        labelling,
        ..gait
    };
    let finals = combine(&refit_frames, &contours);
    let capture = assemble(
        seq,
        &global,
        &gait,
        &refit_frames,
        &contours,
        &finals,
        cfg,
        params.period_frames,
    );
    Ok(Outputs {
        edges,
        global,
        gait,
        refit_frames,
        contours,
        capture,
    })
}

impl Outputs {
    /// The rigid model's frames as a capture (each leg with confidence 1), to score a stage against truth.
    pub fn capture_of(
        &self,
        seq: &Sequence,
        frames: &[RigidFrame],
        cfg: &PipelineConfig,
    ) -> Capture {
        let finals: Vec<[FinalLeg; 2]> = frames
            .iter()
            .map(|f| {
                [&f.left, &f.right].map(|l| FinalLeg {
                    hip_deg: l.hip_deg,
                    knee_deg: l.knee_deg,
                    ankle_deg: l.ankle_deg,
                    confidence: 1.0,
                })
            })
            .collect();
        let period = frames
            .first()
            .map_or(self.gait.rigid.params.period_frames, |_| {
                self.gait.rigid.params.period_frames
            });
        assemble(
            seq,
            &self.global,
            &self.gait,
            frames,
            &self.contours,
            &finals,
            cfg,
            period,
        )
    }
}

fn px(v: DVec2) -> [f64; 2] {
    [v.x, v.y]
}

/// Warnings for walker-shaped motions that passed the same test as the captured walker but were not
/// captured (a second person in view): the capture follows one walker, and the user should know which.
fn other_walkers(global: &GlobalMotion, cfg: &GlobalConfig) -> Vec<String> {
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
        .map(|c| {
            format!(
                "a second walker-shaped motion at {:.2} px/frame (shape-template correlation {:.2}) was not captured; \
                 the capture follows the one at {:.2} px/frame (correlation {:.2})",
                c.velocity_px_per_frame,
                c.template_ncc,
                chosen.map_or(global.velocity_px_per_frame, |w| w.velocity_px_per_frame),
                chosen.map_or(f64::NAN, |w| w.template_ncc),
            )
        })
        .collect()
}

/// Builds the capture file: final angles, joints by forward kinematics of those angles (so an export of
/// them reprojects exactly onto these joints), contours, confidence, subject and gait parameters.
#[allow(clippy::too_many_arguments)]
fn assemble(
    seq: &Sequence,
    global: &GlobalMotion,
    gait: &GaitFit,
    frames: &[RigidFrame],
    contours: &[ContourFrame],
    finals: &[[FinalLeg; 2]],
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
        .map(|((f, c), [left, right])| {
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
            }
        })
        .collect();
    let fps = seq.info.fps;
    let mpp = cfg.height_m / h;
    let speed = global.velocity_px_per_frame.abs() * fps * mpp;
    let period_s = period_frames / fps;
    let mut warnings: Vec<String> = global.warnings.iter().map(ToString::to_string).collect();
    warnings.extend(other_walkers(global, &cfg.global));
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
        extras: serde_json::json!({
            "input": seq.info.source.display().to_string(),
            "gait": {
                "period_s": period_s,
                "cadence_steps_per_min": 120.0 / period_s,
                "stride_m": speed * period_s,
                "step_m": 0.5 * speed * period_s,
                "speed_m_per_s": speed,
                "direction": if dir > 0 { "left to right" } else { "right to left" },
            },
            "leg_widths_px": gait.leg_widths_px,
            "near_leg": gait.near_leg,
            "model": {
                "params": frames.first().map(|_| gait.rigid.params),
                "score": gait.rigid.score,
                "alternative_score": gait.rigid.alternative_score,
                "prior_score": gait.rigid.prior_score,
            },
            "warnings": warnings,
            "generator": format!("gaitcap {}", env!("CARGO_PKG_VERSION")),
        }),
    }
}
