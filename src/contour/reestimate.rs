//! Re-estimating the skeletal model from the contours (the paper's second pass) and combining measurement
//! and model into the final per-frame angles.
//!
//! The global model's parameters (phase, period, per-joint offset and amplitude, the knee's swing hump) are
//! re-fitted to the angles measured from the contours by weighted least squares, each frame weighted by how
//! well its legs are seen, "relying on the averaging process to eliminate poor contour extractions". The
//! final angle of a leg in a frame is the measured one where the leg is visible and well supported by edges,
//! and leans on the re-fitted model where the occlusion model says it is hidden.

use serde::{Deserialize, Serialize};

use super::{ContourFrame, MeasuredLeg};
use crate::body::angles::wrap_deg;
use crate::body::Leg;
use crate::body::PerLeg;
use crate::model::fit::{
    clamp_period_and_swing, clamp_scales, coordinate_descent, FitConfig, FitSteps, GaitParams,
    Model, Param, RigidFrame,
};

/// Edge support (mean normalised evidence under the contour) at which a measurement is fully trusted; below
/// it, trust falls linearly to zero at [`SUPPORT_NONE`]. Measured on the synthetic walker: converged
/// contours on clean edges sit at 0.35-0.6, contours lost in clutter or occlusion below 0.15.
pub const SUPPORT_FULL: f64 = 0.35;
/// Edge support below which a measurement is not trusted at all.
pub const SUPPORT_NONE: f64 = 0.1;

/// Trust in a measured leg, in [0, 1]: visibility times edge support.
pub fn confidence(m: &MeasuredLeg) -> f64 {
    let s = ((m.support - SUPPORT_NONE) / (SUPPORT_FULL - SUPPORT_NONE)).clamp(0.0, 1.0);
    (m.visibility * s).clamp(0.0, 1.0)
}

/// Final angles of one leg in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FinalLeg {
    /// Thigh angle.
    pub hip_deg: f64,
    /// Knee flexion.
    pub knee_deg: f64,
    /// Ankle dorsiflexion (image-plane).
    pub ankle_deg: f64,
    /// Confidence in [0, 1].
    pub confidence: f64,
}

fn sq(v: f64) -> f64 {
    v * v
}

/// Weighted squared angle error of the model posed with `p` against the measurements, the ankle's error
/// weighted by `ankle_weight`.
fn misfit(model: &Model<'_>, p: &GaitParams, contours: &[ContourFrame], ankle_weight: f64) -> f64 {
    contours
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let f = model.pose(p, k);
            [
                (&f.legs.left, &c.left_measured),
                (&f.legs.right, &c.right_measured),
            ]
            .iter()
            .map(|(m, meas)| {
                let w = confidence(meas);
                w * (sq(wrap_deg(m.hip_deg - meas.hip_deg))
                    + sq(wrap_deg(m.knee_deg - meas.knee_deg))
                    + ankle_weight * sq(wrap_deg(m.ankle_deg - meas.ankle_deg)))
            })
            .sum::<f64>()
        })
        .sum()
}

/// Settings of the re-estimation of the model from the contours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefitConfig {
    /// Rounds of coordinate descent (default 12).
    pub rounds: usize,
    /// Bounds on the joint amplitude scales (default 0.4-1.8: wider than the rigid fit's, the contours
    /// measure the angles directly).
    pub scale_bounds: [f64; 2],
    /// First step of the heel-strike time, fraction of the gait period (default 0.02, half the rigid fit's:
    /// the re-estimation starts from it).
    pub heel_strike_step: f64,
    /// First step of the gait period, fraction of itself (default 0.005).
    pub period_step: f64,
    /// First step of the joint offsets, degrees (default 2).
    pub offset_step_deg: f64,
    /// First step of the joint amplitude scales and the knee's swing scale (default 0.05).
    pub scale_step: f64,
    /// Weight of the ankle's squared angle error against the hip's and knee's (default 0.5: the ankle is
    /// measured from a short foot segment and is the least certain angle; sensible 0-1).
    pub ankle_weight: f64,
}

impl RefitConfig {
    /// The first steps as the rigid fit's step table (the parameters the re-estimation leaves alone, the
    /// pelvis offset and the knee's timing, get no step).
    pub fn steps(&self) -> FitSteps {
        FitSteps {
            heel_strike: self.heel_strike_step,
            period: self.period_step,
            pelvis: 0.0,
            offset_deg: self.offset_step_deg,
            scale: self.scale_step,
            knee_shift: 0.0,
            knee_swing: self.scale_step,
        }
    }
}

impl Default for RefitConfig {
    fn default() -> Self {
        Self {
            rounds: 12,
            scale_bounds: [0.4, 1.8],
            heel_strike_step: 0.02,
            period_step: 0.005,
            offset_step_deg: 2.0,
            scale_step: 0.05,
            ankle_weight: 0.5,
        }
    }
}

/// Re-fits the model's parameters to the measured angles (coordinate descent from `start`, minimising the
/// confidence-weighted squared angle error). The gait period and the knee's swing scale keep within the
/// rigid fit's bounds (`fit`).
pub fn refit(
    model: &Model<'_>,
    start: GaitParams,
    contours: &[ContourFrame],
    (fit, cfg): (&FitConfig, &RefitConfig),
) -> GaitParams {
    let period = model.track.period_frames;
    let mut params = vec![Param::HeelStrike, Param::Period];
    params.extend(Param::JOINTS);
    params.push(Param::KneeSwing);
    let mut steps = cfg.steps().list(&params, period, model.track.height_px);
    let clamp = |q: &mut GaitParams| {
        clamp_period_and_swing(q, fit, period);
        clamp_scales(q, cfg.scale_bounds);
    };
    coordinate_descent(start, &mut steps, cfg.rounds, clamp, |q| {
        -misfit(model, q, contours, cfg.ankle_weight)
    })
    .1
}

/// Final per-frame angles: measurement where trusted, the (re-fitted) model elsewhere, blended by
/// confidence, then lightly smoothed over time within runs of consecutive frames (a 3-tap binomial filter,
/// about the smoothing of the 6 Hz low-pass gait labs apply to marker data at 25 fps).
pub fn combine(model_frames: &[RigidFrame], contours: &[ContourFrame]) -> Vec<PerLeg<FinalLeg>> {
    let raw: Vec<PerLeg<FinalLeg>> = model_frames
        .iter()
        .zip(contours)
        .map(|(f, c)| {
            PerLeg::new(
                (&f.legs.left, &c.left_measured),
                (&f.legs.right, &c.right_measured),
            )
            .map(|(m, meas)| {
                let w = confidence(meas);
                FinalLeg {
                    hip_deg: m.hip_deg + w * wrap_deg(meas.hip_deg - m.hip_deg),
                    knee_deg: (m.knee_deg + w * wrap_deg(meas.knee_deg - m.knee_deg)).max(0.0),
                    ankle_deg: m.ankle_deg + w * wrap_deg(meas.ankle_deg - m.ankle_deg),
                    confidence: w,
                }
            })
        })
        .collect();
    let n = raw.len();
    (0..n)
        .map(|k| {
            let prev = (k > 0 && model_frames[k].index == model_frames[k - 1].index + 1)
                .then(|| raw[k - 1]);
            let next = (k + 1 < n && model_frames[k + 1].index == model_frames[k].index + 1)
                .then(|| raw[k + 1]);
            let mut out = raw[k];
            for leg in Leg::BOTH {
                let (a, b) = (prev.unwrap_or(raw[k])[leg], next.unwrap_or(raw[k])[leg]);
                let c = raw[k][leg];
                out[leg].hip_deg = 0.25 * a.hip_deg + 0.5 * c.hip_deg + 0.25 * b.hip_deg;
                out[leg].knee_deg = 0.25 * a.knee_deg + 0.5 * c.knee_deg + 0.25 * b.knee_deg;
                out[leg].ankle_deg = 0.25 * a.ankle_deg + 0.5 * c.ankle_deg + 0.25 * b.ankle_deg;
            }
            out
        })
        .collect()
}
