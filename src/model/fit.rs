//! Fitting the rigid gait model to the moving edges (the paper's "Global Articulated Motion Extraction").
//!
//! The normative hip, knee and ankle curves ([`NormativeCurves`]) are scaled in time to the walker's gait
//! period and phase (Hermite splines, [`super::hermite`]) and then adapted to the individual: per joint an
//! amplitude scale and an offset (and for the knee a timing shift and a separate scale of its swing hump,
//! peak swing and stance flexion being separate clinical parameters), plus the phase, the period and the
//! pelvis offset, are refined so that the model's leg outlines and soles (Fig. 5a) lie on the moving edges
//! of the whole sequence. The back edges of a bent knee stop at its inner corner, where they meet
//! ([`inner_knee_cut`]): past it they would lie inside the other segment and pull the fit towards a
//! straighter knee. Both legs share the same curves half a cycle apart, as the paper assumes; the far leg's
//! points are weighted by the occlusion model (Fig. 6) so its hidden parts cast no vote, which is also what
//! tells the near leg from the far one.
//!
//! Pelvic axial rotation follows Eq. 2 (`A_p cos(w t + phi)`, A_p = 5 deg) and the vertical oscillation Eq. 3
//! (a sinusoid at twice the stride frequency, amplitude 0.013 H, body lowest just after each heel strike).
//! The search is a coarse grid over phase followed by coordinate descent with shrinking steps: every
//! evaluation averages evidence over the whole sequence, the averaging the paper relies on for robustness.

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::evidence::FrameEvidence;
use super::normative::NormativeCurves;
use super::occlusion::Occlusion;
use crate::body::body2d::{
    hip_positions, inner_knee_cut, leg_joints, leg_outline, outline_level, LegGeometry, LegWidths,
    SegmentOutline,
};
use crate::body::Direction;
use crate::body::PerLeg;
use crate::body::Proportions;
use crate::capture::LegJoints;

pub use crate::body::Leg;

/// The body's motion the rigid model imposes besides the legs' curves: the pelvic rotation (Eq. 2), the
/// vertical oscillation (Eq. 3) and where in the cycle the knee's swing hump is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BodyMotion {
    /// Amplitude of pelvic axial rotation, degrees (default 5, Eq. 2: "approximately 5 deg for normal
    /// gait"; sensible 0-10).
    pub pelvis_amplitude_deg: f64,
    /// Phase of the pelvic rotation peak (right hip most forward) after right heel strike, fraction of the
    /// cycle (default 0.08, the first harmonic of the Schwartz 2008 mean curve, docs/method.md 1.4;
    /// sensible 0-0.15).
    pub pelvis_peak_phase: f64,
    /// Amplitude of the vertical oscillation, fraction of height (default 0.013, docs/method.md 1.4: 2.2 cm
    /// at 1.7 m; sensible 0-0.03).
    pub vertical_amplitude: f64,
    /// Phase of the body's lowest point after each heel strike, fraction of the cycle (default 0.04,
    /// docs/method.md 1.4: 2-5 %; sensible 0-0.1).
    pub vertical_low_phase: f64,
    /// Where the knee's swing hump is ([`SwingWindow::weight`]).
    pub swing: SwingWindow,
}

impl Default for BodyMotion {
    fn default() -> Self {
        Self {
            pelvis_amplitude_deg: 5.0,
            pelvis_peak_phase: 0.08,
            vertical_amplitude: 0.013,
            vertical_low_phase: 0.04,
            swing: SwingWindow::default(),
        }
    }
}

/// Where in the leg's cycle the knee's swing hump is: 0 through loading response and mid stance, rising
/// over `rise_start .. rise_start + ramp`, 1 through swing, falling over `fall_start .. fall_start + ramp`
/// as the knee extends for heel strike (a smoothstep at each end, so the knee curve stays smooth). The
/// hump's rise above the curve minimum is small at both ends, so where exactly the ramps lie matters little.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwingWindow {
    /// Start of the rise, fraction of the cycle (default 0.4: the knee's late-stance minimum in the
    /// Schwartz and Winter curves is at 40-45 %, toe-off at 59-62 %; sensible 0.3-0.5).
    pub rise_start: f64,
    /// Start of the fall, fraction of the cycle (default 0.9; sensible 0.8-0.95, at most `1 - ramp`).
    pub fall_start: f64,
    /// Length of each ramp, fraction of the cycle (default 0.1; sensible 0.05-0.15).
    pub ramp: f64,
}

impl Default for SwingWindow {
    fn default() -> Self {
        Self {
            rise_start: 0.4,
            fall_start: 0.9,
            ramp: 0.1,
        }
    }
}

impl SwingWindow {
    /// The hump's weight at `phase` (any real; taken modulo 1), in [0, 1].
    pub fn weight(&self, phase: f64) -> f64 {
        let smooth = |x: f64| {
            let x = x.clamp(0.0, 1.0);
            x * x * (3.0 - 2.0 * x)
        };
        let q = phase.rem_euclid(1.0);
        smooth((q - self.rise_start) / self.ramp)
            * (1.0 - smooth((q - self.fall_start) / self.ramp))
    }
}

/// Offset, amplitude scale and timing of one joint's curve: with `c(q)` the curve at `q = phase - shift`,
/// `angle = mean + offset + scale (c(q) - mean) + scale (swing_scale - 1) w(q) (c(q) - min)`, where `w` is
/// [`SwingWindow::weight`] and `min` the curve's lowest knot (the last term only for the knee).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointAdjust {
    /// Added to the curve, degrees.
    pub offset_deg: f64,
    /// Multiplies the curve's excursion about its mean.
    pub scale: f64,
    /// Delay of the curve against the leg's gait phase, fraction of the cycle (negative: earlier).
    #[serde(default)]
    pub shift: f64,
    /// Multiplies the swing hump of the knee (its rise above the curve's minimum in swing) on top of
    /// `scale`: peak knee flexion in swing and in stance are separate clinical gait parameters that vary
    /// apart (swing flexion with toe clearance and speed). 1 leaves the curve's shape; used for the knee
    /// only.
    #[serde(default = "one")]
    pub swing_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for JointAdjust {
    fn default() -> Self {
        Self {
            offset_deg: 0.0,
            scale: 1.0,
            shift: 0.0,
            swing_scale: 1.0,
        }
    }
}

/// The parameters of the rigid model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitParams {
    /// Time of a right heel strike, frames.
    pub right_heel_strike: f64,
    /// Gait period (stride), frames.
    pub period_frames: f64,
    /// Pelvis offset from the track, pixels.
    pub pelvis_offset_px: [f64; 2],
    /// Hip (thigh) curve adjustment.
    pub hip: JointAdjust,
    /// Knee curve adjustment.
    pub knee: JointAdjust,
    /// Ankle curve adjustment (its offset absorbs foot and shoe shape).
    pub ankle: JointAdjust,
}

/// One adjustable parameter of [`GaitParams`], for the coordinate descents over them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// [`GaitParams::right_heel_strike`].
    HeelStrike,
    /// [`GaitParams::period_frames`].
    Period,
    /// [`GaitParams::pelvis_offset_px`], x.
    PelvisX,
    /// [`GaitParams::pelvis_offset_px`], y.
    PelvisY,
    /// The hip's [`JointAdjust::offset_deg`].
    HipOffset,
    /// The hip's [`JointAdjust::scale`].
    HipScale,
    /// The knee's [`JointAdjust::offset_deg`].
    KneeOffset,
    /// The knee's [`JointAdjust::scale`].
    KneeScale,
    /// The ankle's [`JointAdjust::offset_deg`].
    AnkleOffset,
    /// The ankle's [`JointAdjust::scale`].
    AnkleScale,
    /// The knee's [`JointAdjust::shift`].
    KneeShift,
    /// The knee's [`JointAdjust::swing_scale`].
    KneeSwing,
}

impl Param {
    /// The joints' offsets and amplitude scales, hip to ankle: the parameters every descent adjusts.
    pub const JOINTS: [Param; 6] = [
        Param::HipOffset,
        Param::HipScale,
        Param::KneeOffset,
        Param::KneeScale,
        Param::AnkleOffset,
        Param::AnkleScale,
    ];
}

impl GaitParams {
    /// These parameters with `param` changed by `d` (not clamped).
    pub fn nudged(mut self, param: Param, d: f64) -> Self {
        let v = match param {
            Param::HeelStrike => &mut self.right_heel_strike,
            Param::Period => &mut self.period_frames,
            Param::PelvisX => &mut self.pelvis_offset_px[0],
            Param::PelvisY => &mut self.pelvis_offset_px[1],
            Param::HipOffset => &mut self.hip.offset_deg,
            Param::HipScale => &mut self.hip.scale,
            Param::KneeOffset => &mut self.knee.offset_deg,
            Param::KneeScale => &mut self.knee.scale,
            Param::AnkleOffset => &mut self.ankle.offset_deg,
            Param::AnkleScale => &mut self.ankle.scale,
            Param::KneeShift => &mut self.knee.shift,
            Param::KneeSwing => &mut self.knee.swing_scale,
        };
        *v += d;
        self
    }
}

/// The walker's track as global motion estimates it: what the fit starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// +1 walking towards +x, -1 otherwise.
    pub direction: Direction,
    /// Standing height, pixels.
    pub height_px: f64,
    /// Frames where the walker is fully in view, ascending.
    pub frames: Vec<usize>,
    /// Pelvis (mid-hip) centre line per frame of `frames`, without the vertical oscillation.
    pub pelvis_px: Vec<[f64; 2]>,
    /// Gait period estimate, frames.
    pub period_frames: f64,
    /// Time of a heel strike of either leg, frames (which leg is not known yet).
    pub heel_strike_frame: f64,
}

/// One leg of the rigid model in one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegPose {
    /// Thigh angle, degrees.
    pub hip_deg: f64,
    /// Knee flexion, degrees.
    pub knee_deg: f64,
    /// Ankle dorsiflexion (image-plane convention), degrees.
    pub ankle_deg: f64,
    /// The leg's own gait phase in [0, 1), 0 at its heel strike.
    pub phase: f64,
    /// Joint positions.
    pub joints: LegJoints,
}

/// The rigid model in one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidFrame {
    /// Frame index.
    pub index: usize,
    /// Pelvis centre, pixels.
    pub pelvis_px: [f64; 2],
    /// Pelvic axial rotation (Eq. 2), degrees, right hip forward positive.
    pub pelvis_rotation_deg: f64,
    /// Both legs (written as `left` and `right` beside the other fields).
    #[serde(flatten)]
    pub legs: PerLeg<LegPose>,
}

/// Settings of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitConfig {
    /// Points per outline side used in the score.
    pub outline_points: usize,
    /// Points along each sole.
    pub sole_points: usize,
    /// Phase grid of the coarse search (per cycle).
    pub phase_steps: usize,
    /// Rounds of coordinate descent.
    pub rounds: usize,
    /// Bounds on the amplitude scales (the synthetic walker varies them by +-20 %; real gait more).
    pub scale_bounds: [f64; 2],
    /// Bound on the joint offsets, degrees.
    pub offset_bound_deg: f64,
    /// Whether the knee curve's timing ([`JointAdjust::shift`]) is fitted besides its offset and scale: people
    /// differ in when they flex the knee for swing (toe-off at 59 % in the Schwartz children's mean, about
    /// 60 % for Winter's adult, 65 % in Vicon's normal file, docs/method.md 3.2; its measured effect is in
    /// docs/method.md 0.1).
    pub knee_timing: bool,
    /// Bound on the knee's timing shift, fraction of the cycle: a few times the 2 % between the swing peaks
    /// of the Schwartz (72 %) and Winter (70 %) curves, and the toe-off range above.
    pub knee_shift_bound: f64,
    /// Whether the knee's swing hump is scaled apart from the rest of its curve ([`JointAdjust::swing_scale`]).
    /// Peak knee flexion in swing and in stance vary apart (a larger swing for toe clearance on the same
    /// stance flexion), so one scale cannot fit both (docs/method.md 0.1).
    pub knee_swing: bool,
    /// Bounds on [`JointAdjust::swing_scale`]: a stiff-knee gait flexes about 0.6 of the normal 60 deg in
    /// swing; 1.5 reaches 85 deg, beyond normal walking's fastest.
    pub knee_swing_bounds: [f64; 2],
    /// Bounds on the fitted gait period, fractions of the period global motion found (default 0.85-1.15;
    /// the re-estimation from the contours keeps to the same bounds).
    pub period_bounds: [f64; 2],
    /// Bound on the pelvis offset from the global track, fraction of the walker's height (default 0.1).
    pub pelvis_offset_bound: f64,
    /// First step sizes of the coordinate descent (each step shrinks as the descent converges).
    pub steps: FitSteps,
    /// Weight of the far leg's sole points in the score (default 0.5: the far foot is behind the near leg
    /// for part of the cycle, and the occlusion model covers the outlines only; sensible 0-1).
    pub far_sole_weight: f64,
    /// Points per outline side of the far leg in the hidden-evidence diagnostic (default 16; at least 2).
    pub hidden_points: usize,
    /// The pelvis and body motion the model imposes.
    pub motion: BodyMotion,
}

/// First step sizes of the rigid fit's coordinate descent over [`GaitParams`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSteps {
    /// Heel-strike time, fraction of the gait period (default 0.04).
    pub heel_strike: f64,
    /// Gait period, fraction of itself (default 0.01).
    pub period: f64,
    /// Pelvis offset (x and y), fraction of the walker's height (default 0.01).
    pub pelvis: f64,
    /// Joint offsets, degrees (default 3).
    pub offset_deg: f64,
    /// Joint amplitude scales (default 0.1).
    pub scale: f64,
    /// The knee's timing shift, fraction of the cycle (default 0.01).
    pub knee_shift: f64,
    /// The knee's swing scale (default 0.1).
    pub knee_swing: f64,
}

impl FitSteps {
    /// The first step of `param` for a track of gait period `period` frames and a walker `height_px` tall
    /// (the rigid fit's and the re-estimation's one scaling of the steps).
    pub fn first(&self, param: Param, period: f64, height_px: f64) -> f64 {
        match param {
            Param::HeelStrike => self.heel_strike * period,
            Param::Period => self.period * period,
            Param::PelvisX | Param::PelvisY => self.pelvis * height_px,
            Param::HipOffset | Param::KneeOffset | Param::AnkleOffset => self.offset_deg,
            Param::HipScale | Param::KneeScale | Param::AnkleScale => self.scale,
            Param::KneeShift => self.knee_shift,
            Param::KneeSwing => self.knee_swing,
        }
    }

    /// `params` with their first steps ([`Self::first`]), for [`coordinate_descent`].
    pub fn list(&self, params: &[Param], period: f64, height_px: f64) -> Vec<(Param, f64)> {
        params
            .iter()
            .map(|&p| (p, self.first(p, period, height_px)))
            .collect()
    }
}

impl Default for FitSteps {
    fn default() -> Self {
        Self {
            heel_strike: 0.04,
            period: 0.01,
            pelvis: 0.01,
            offset_deg: 3.0,
            scale: 0.1,
            knee_shift: 0.01,
            knee_swing: 0.1,
        }
    }
}

impl Default for FitConfig {
    fn default() -> Self {
        Self {
            outline_points: 12,
            sole_points: 5,
            phase_steps: 40,
            rounds: 8,
            scale_bounds: [0.5, 1.6],
            offset_bound_deg: 25.0,
            knee_timing: true,
            knee_shift_bound: 0.06,
            knee_swing: true,
            knee_swing_bounds: [0.6, 1.5],
            period_bounds: [0.85, 1.15],
            pelvis_offset_bound: 0.1,
            steps: FitSteps::default(),
            far_sole_weight: 0.5,
            hidden_points: 16,
            motion: BodyMotion::default(),
        }
    }
}

/// Everything the model needs to pose the walker.
pub struct Model<'a> {
    /// Normative curves.
    pub curves: &'a NormativeCurves,
    /// Leg segment lengths in pixels.
    pub geometry: LegGeometry,
    /// Leg widths in pixels.
    pub widths: LegWidths,
    /// Hip joint separation in pixels.
    pub hip_separation_px: f64,
    /// How far the hip joints sit behind the track's pelvis (the trunk's centre), pixels
    /// ([`Proportions::hip_behind_trunk`]).
    pub hip_behind_px: f64,
    /// Occlusion model.
    pub occlusion: &'a Occlusion,
    /// The track.
    pub track: &'a Track,
    /// The pelvis and body motion imposed.
    pub motion: BodyMotion,
}

impl<'a> Model<'a> {
    /// A model for `track` with the anthropometric prior widths and the body motion `motion`.
    pub fn new(
        curves: &'a NormativeCurves,
        p: &Proportions,
        motion: &BodyMotion,
        occlusion: &'a Occlusion,
        track: &'a Track,
    ) -> Self {
        Self {
            curves,
            geometry: LegGeometry::new(p, track.height_px),
            widths: LegWidths::prior(p, track.height_px),
            hip_separation_px: p.hip_joint_separation() * track.height_px,
            hip_behind_px: p.hip_behind_trunk * track.height_px,
            occlusion,
            track,
            motion: *motion,
        }
    }

    /// The near leg (`docs/conventions.md`: the right leg for a left-to-right walker).
    pub fn near_leg(&self) -> Leg {
        self.track.direction.near_leg()
    }

    fn angle(&self, adj: &JointAdjust, curve: &super::hermite::PeriodicSpline, phase: f64) -> f64 {
        let mean = curve.mean();
        let q = (phase - adj.shift).rem_euclid(1.0);
        let c = curve.sample(q);
        let swing = if adj.swing_scale == 1.0 {
            0.0
        } else {
            (adj.swing_scale - 1.0) * self.motion.swing.weight(q) * (c - curve.min())
        };
        mean + adj.offset_deg + adj.scale * (c - mean + swing)
    }

    /// Poses the model at track sample `k` (frame `track.frames[k]`).
    pub fn pose(&self, params: &GaitParams, k: usize) -> RigidFrame {
        let t = self.track.frames[k] as f64;
        let dir = self.track.direction;
        let phase_r = ((t - params.right_heel_strike) / params.period_frames).rem_euclid(1.0);
        let tau = std::f64::consts::TAU;
        let m = &self.motion;
        let rotation = m.pelvis_amplitude_deg * (tau * (phase_r - m.pelvis_peak_phase)).cos();
        let dy = m.vertical_amplitude
            * self.track.height_px
            * (2.0 * tau * (phase_r - m.vertical_low_phase)).cos();
        let base = self.track.pelvis_px[k];
        let pelvis = DVec2::new(
            base[0] + params.pelvis_offset_px[0] - dir.sign() * self.hip_behind_px,
            base[1] + params.pelvis_offset_px[1] + dy,
        );
        let (hip_l, hip_r) = hip_positions(pelvis, rotation, self.hip_separation_px, dir);
        let leg = |hip: DVec2, phase: f64| {
            let c = self.curves;
            let hip_deg = self.angle(&params.hip, &c.hip.mean, phase);
            let knee_deg = self.angle(&params.knee, &c.knee.mean, phase).max(0.0);
            let ankle_deg =
                self.angle(&params.ankle, &c.ankle.mean, phase) + self.geometry.ankle_offset_deg;
            LegPose {
                hip_deg,
                knee_deg,
                ankle_deg,
                phase,
                joints: leg_joints(hip, hip_deg, knee_deg, ankle_deg, &self.geometry, dir),
            }
        };
        RigidFrame {
            index: self.track.frames[k],
            pelvis_px: [pelvis.x, pelvis.y],
            pelvis_rotation_deg: rotation,
            legs: PerLeg {
                right: leg(hip_r, phase_r),
                left: leg(hip_l, (phase_r + 0.5).rem_euclid(1.0)),
            },
        }
    }

    /// Mean smoothed edge strength along the model's outlines and soles over all frames, the far leg's
    /// points weighted by their expected visibility. Higher is better.
    pub fn score(&self, params: &GaitParams, evidence: &[FrameEvidence], cfg: &FitConfig) -> f64 {
        self.score_many(std::slice::from_ref(params), evidence, cfg)[0]
    }

    /// [`Self::score`] of several parameter sets in one pass over the frames: each frame's evidence is read
    /// for all of them while it is in the cache (a frame's crop is larger than the L1 and L2 caches hold
    /// for a whole sequence, so scoring one set after another fetched it again for each). The scores are
    /// the same as one by one: frames are scored in parallel and summed in frame order, whatever the
    /// thread count.
    pub fn score_many(
        &self,
        params: &[GaitParams],
        evidence: &[FrameEvidence],
        cfg: &FitConfig,
    ) -> Vec<f64> {
        let per_frame: Vec<Vec<(f64, f64)>> = (0..self.track.frames.len())
            .into_par_iter()
            .map(|k| {
                params
                    .iter()
                    .map(|p| self.frame_score(p, k, &evidence[k], cfg))
                    .collect()
            })
            .collect();
        (0..params.len())
            .map(|j| {
                let (sum, weight) = per_frame
                    .iter()
                    .fold((0.0, 0.0), |a, f| (a.0 + f[j].0, a.1 + f[j].1));
                if weight > 0.0 {
                    sum / weight
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Track sample `k`'s share of [`Self::score`]: the weighted evidence sum and the weight.
    fn frame_score(
        &self,
        params: &GaitParams,
        k: usize,
        ev: &FrameEvidence,
        cfg: &FitConfig,
    ) -> (f64, f64) {
        let near = self.near_leg();
        let dir = self.track.direction;
        let n = cfg.outline_points;
        let f = self.pose(params, k);
        let mut s = 0.0;
        let mut w = 0.0;
        for (leg, pose) in [(Leg::Left, &f.legs.left), (Leg::Right, &f.legs.right)] {
            let far = leg != near;
            // The outline of `leg_outline`, point by point (no allocation per pose scored).
            let j = &pose.joints;
            let (hip, knee, ankle) = (
                DVec2::from_array(j.hip),
                DVec2::from_array(j.knee),
                DVec2::from_array(j.ankle),
            );
            let nn = n.max(4);
            let segments = [
                SegmentOutline::new(hip, knee, dir),
                SegmentOutline::new(knee, ankle, dir),
            ];
            let hidden = far.then(|| self.occlusion.far_at(pose.phase));
            // The back edges end at the bent knee's inner corner: their points are spread over the edge
            // up to it, so a bent knee puts none inside the leg (which biased the fit towards a straighter
            // knee in swing, `docs/method.md` 0.1).
            let [cut_thigh, cut_shank] =
                inner_knee_cut(&self.widths, &self.geometry, pose.knee_deg);
            for side in [true, false] {
                for i in 0..nn {
                    let (upper, u) = outline_level(i, nn);
                    let u = match (side, upper) {
                        (true, _) => u,
                        (false, true) => u * (1.0 - cut_thigh),
                        (false, false) => cut_shank + u * (1.0 - cut_shank),
                    };
                    let (f, bk) =
                        segments[usize::from(!upper)].point(u, self.widths.along(upper, u));
                    let p = if side { f } else { bk };
                    let vis = hidden.map_or(1.0, |h| h.visibility(i as f64 / (n - 1) as f64, side));
                    s += vis * f64::from(ev.sample(p));
                    w += vis;
                }
            }
            let heel = DVec2::from_array(pose.joints.heel);
            let toe = DVec2::from_array(pose.joints.toe);
            let vis = if far { cfg.far_sole_weight } else { 1.0 };
            for i in 0..cfg.sole_points {
                let u = i as f64 / (cfg.sole_points - 1) as f64;
                s += vis * f64::from(ev.sample(heel + (toe - heel) * u));
                w += vis;
            }
        }
        (s, w)
    }
}

impl Model<'_> {
    /// Mean evidence at the far leg's outline points, each weighted by how hidden the occlusion model says it
    /// is (1 - visibility).
    pub fn hidden_evidence(
        &self,
        params: &GaitParams,
        evidence: &[FrameEvidence],
        cfg: &FitConfig,
    ) -> f64 {
        let near = self.near_leg();
        let n = cfg.hidden_points;
        let (mut s, mut w) = (0.0, 0.0);
        for (k, ev) in evidence.iter().enumerate().take(self.track.frames.len()) {
            let f = self.pose(params, k);
            let pose = if near == Leg::Right {
                &f.legs.left
            } else {
                &f.legs.right
            };
            let (front, back) = leg_outline(&pose.joints, &self.widths, n, self.track.direction);
            for (side, pts) in [(true, &front), (false, &back)] {
                for (i, p) in pts.iter().enumerate() {
                    let hidden = 1.0
                        - self.occlusion.far_visibility(
                            pose.phase,
                            i as f64 / (n - 1) as f64,
                            side,
                        );
                    s += hidden * f64::from(ev.sample(*p));
                    w += hidden;
                }
            }
        }
        if w > 0.0 {
            s / w
        } else {
            0.0
        }
    }
}

/// The result of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidFit {
    /// Fitted parameters.
    pub params: GaitParams,
    /// Score of the fit (mean smoothed edge strength on the model, 0..1).
    pub score: f64,
    /// Score of the other leg labelling (the half-cycle alternative); close to `score` means ambiguous.
    pub alternative_score: f64,
    /// Score of the unadapted prior at the fitted phase and period.
    pub prior_score: f64,
    /// Mean edge evidence at the far leg's hidden points under the chosen labelling (low when right).
    pub hidden_evidence: f64,
    /// The same under the other labelling.
    pub alternative_hidden_evidence: f64,
}

/// Brings the joints' amplitude scales within `[lo, hi]`.
pub fn clamp_scales(p: &mut GaitParams, [lo, hi]: [f64; 2]) {
    for adj in [&mut p.hip, &mut p.knee, &mut p.ankle] {
        adj.scale = adj.scale.clamp(lo, hi);
    }
}

/// Brings the gait period within [`FitConfig::period_bounds`] of the track's `period` and the knee's swing
/// scale within [`FitConfig::knee_swing_bounds`]: the bounds the rigid fit and the re-estimation share.
pub fn clamp_period_and_swing(p: &mut GaitParams, cfg: &FitConfig, period: f64) {
    let [lo, hi] = cfg.knee_swing_bounds;
    p.knee.swing_scale = p.knee.swing_scale.clamp(lo, hi);
    let [lo, hi] = cfg.period_bounds;
    p.period_frames = p.period_frames.clamp(lo * period, hi * period);
}

fn clamp_params(p: &mut GaitParams, cfg: &FitConfig, track: &Track) {
    clamp_scales(p, cfg.scale_bounds);
    for adj in [&mut p.hip, &mut p.knee, &mut p.ankle] {
        adj.offset_deg = adj
            .offset_deg
            .clamp(-cfg.offset_bound_deg, cfg.offset_bound_deg);
    }
    p.knee.shift = p
        .knee
        .shift
        .clamp(-cfg.knee_shift_bound, cfg.knee_shift_bound);
    clamp_period_and_swing(p, cfg, track.period_frames);
    let bound = cfg.pelvis_offset_bound * track.height_px;
    for o in &mut p.pelvis_offset_px {
        *o = o.clamp(-bound, bound);
    }
}

/// Fits the model to the evidence (one [`FrameEvidence`] per track frame): a coarse phase search, then
/// coordinate descent (see [`refine`]).
pub fn fit(model: &Model<'_>, evidence: &[FrameEvidence], cfg: &FitConfig) -> RigidFit {
    let track = model.track;
    let t0 = track.heel_strike_frame;
    let period = track.period_frames;
    let base = GaitParams {
        right_heel_strike: t0,
        period_frames: period,
        pelvis_offset_px: [0.0, 0.0],
        hip: JointAdjust::default(),
        knee: JointAdjust::default(),
        ankle: JointAdjust::default(),
    };
    // Coarse phase search over a whole cycle (both leg labellings are in it, half a cycle apart).
    let candidates: Vec<GaitParams> = (0..cfg.phase_steps)
        .map(|i| GaitParams {
            right_heel_strike: t0 + period * i as f64 / cfg.phase_steps as f64,
            ..base
        })
        .collect();
    let scored: Vec<(f64, GaitParams)> = model
        .score_many(&candidates, evidence, cfg)
        .into_iter()
        .zip(candidates)
        .collect();
    let mut best = scored
        .iter()
        .copied()
        .fold((f64::MIN, base), |a, b| if b.0 > a.0 { b } else { a });

    // Coordinate descent from the best phase and from its half-cycle twin, so the leg labelling is decided
    // by the adapted model rather than by the prior.
    let refine = |start: GaitParams| refine(model, evidence, cfg, start);
    let twin = GaitParams {
        right_heel_strike: best.1.right_heel_strike + 0.5 * period,
        ..best.1
    };
    let (a, b) = rayon::join(|| refine(best.1), || refine(twin));
    // Keep the better fit. Both are the same lines with the legs' labels swapped when they come from the
    // twin starts; which leg is near is settled later by occlusion order on the tracked poses
    // (`contour::track::hidden_evidence`), with measured leg widths. The fit's own occlusion evidence is
    // recorded for diagnostics.
    let (ha, hb) = (
        model.hidden_evidence(&a.1, evidence, cfg),
        model.hidden_evidence(&b.1, evidence, cfg),
    );
    let a_first = a.0 >= b.0;
    let (winner, other, hidden, other_hidden) = if a_first {
        (a, b, ha, hb)
    } else {
        (b, a, hb, ha)
    };
    best = winner;
    let mut params = best.1;
    // Report the heel strike nearest the track's estimate, for readability.
    let p = params.period_frames;
    params.right_heel_strike =
        t0 + (params.right_heel_strike - t0 + 0.5 * p).rem_euclid(p) - 0.5 * p;
    let prior = GaitParams {
        hip: JointAdjust::default(),
        knee: JointAdjust::default(),
        ankle: JointAdjust::default(),
        ..params
    };
    RigidFit {
        params,
        score: best.0,
        alternative_score: other.0,
        hidden_evidence: hidden,
        alternative_hidden_evidence: other_hidden,
        prior_score: model.score(&prior, evidence, cfg),
    }
}

/// Coordinate descent with shrinking steps over the parameters `steps` lists with their first steps: in
/// each of `rounds` rounds, every parameter in turn is moved forward by its step if that raises
/// `objective`, else backward if that does, else its step is halved. `clamp` brings moved parameters back
/// within their bounds. Returns the objective and the parameters reached. Shared by the rigid fit to the
/// edges ([`refine`]) and the re-estimation from the contours (`contour::reestimate::refit`).
pub fn coordinate_descent(
    start: GaitParams,
    steps: &mut [(Param, f64)],
    rounds: usize,
    clamp: impl Fn(&mut GaitParams),
    objective: impl Fn(&GaitParams) -> f64,
) -> (f64, GaitParams) {
    let mut p = start;
    let mut s = objective(&p);
    for _ in 0..rounds {
        for (param, step) in steps.iter_mut() {
            // Forward if that improves, else backward if that does, else a shorter step.
            let better = [1.0, -1.0]
                .into_iter()
                .map(|sign| {
                    let mut q = p.nudged(*param, sign * *step);
                    clamp(&mut q);
                    (objective(&q), q)
                })
                .find(|(sq, _)| *sq > s);
            match better {
                Some(m) => (s, p) = m,
                None => *step *= 0.5,
            }
        }
    }
    (s, p)
}

/// Coordinate descent ([`coordinate_descent`]) on every parameter of the rigid model from `start`, scored
/// by [`Model::score`]; returns the score and the parameters.
pub fn refine(
    model: &Model<'_>,
    evidence: &[FrameEvidence],
    cfg: &FitConfig,
    start: GaitParams,
) -> (f64, GaitParams) {
    let track = model.track;
    let period = track.period_frames;
    let h = track.height_px;
    let mut params = vec![
        Param::HeelStrike,
        Param::Period,
        Param::PelvisX,
        Param::PelvisY,
    ];
    params.extend(Param::JOINTS);
    // The knee's timing and swing hump only where the config fits them.
    if cfg.knee_timing {
        params.push(Param::KneeShift);
    }
    if cfg.knee_swing {
        params.push(Param::KneeSwing);
    }
    let mut steps = cfg.steps.list(&params, period, h);
    coordinate_descent(
        start,
        &mut steps,
        cfg.rounds,
        |q| clamp_params(q, cfg, track),
        |q| model.score(q, evidence, cfg),
    )
}

#[cfg(test)]
#[path = "fit_tests.rs"]
mod tests;
