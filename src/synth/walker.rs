//! The synthetic person: body build, clothes, and joint motion drawn from a seed, and the pose at any time.
//!
//! Everything here is in units of the person's stature H (H = 1) and in a walker frame with the pelvis at the
//! origin; [`Person::pose`] scales to pixels and places the pose in the image.
//!
//! Motion: the base curves are Winter's adult subject (`winter_*` columns of `normative_gait.csv`, thigh to
//! vertical, knee flexion, ankle dorsiflexion), so they differ from the Schwartz children's mean that the gait
//! model uses as its prior. Each person gets, per joint, an amplitude scale and an offset, a per-leg asymmetry
//! on top, a smooth phase warp (timing of toe-off), and slow sinusoidal drifts of amplitude and offset over
//! several cycles (cycle-to-cycle variation). The left leg runs exactly half a cycle after the right.

use glam::DVec2;
use serde::Serialize;

use super::motion::DrivenBy;
use super::palette::{draw_palette, Palette};
use super::rng::Rng;
use crate::body::angles::{foot_direction, segment_direction};
use crate::body::Direction;
use crate::body::WINTER;
use crate::model::hermite::PeriodicSpline;
use crate::model::normative::NormativeCurves;

/// Stature range in metres, from the issue (covers the 5th-95th percentile of adult women and men).
pub(crate) const HEIGHT_M: (f64, f64) = (1.5, 1.95);
/// Cadence range in steps per minute, from the issue (docs/method.md 3.3: 99-124 normal pace, wider for slow/fast).
pub(crate) const CADENCE: (f64, f64) = (90.0, 125.0);
/// Amplitude scale per joint: +-20 % of the base curve's excursion (the issue).
pub(crate) const AMPLITUDE_SCALE: (f64, f64) = (0.8, 1.2);
/// Offset per joint in degrees: hip and ankle +-4 (about 10 % of their range), knee -1..+4 (it cannot drop much
/// below its straight-leg minimum).
pub(crate) const HIP_OFFSET_DEG: f64 = 4.0;
/// See [`HIP_OFFSET_DEG`].
pub(crate) const KNEE_OFFSET_DEG: (f64, f64) = (-1.0, 4.0);
/// See [`HIP_OFFSET_DEG`].
pub(crate) const ANKLE_OFFSET_DEG: f64 = 4.0;
/// Left/right asymmetry: extra per-leg amplitude scale (+-5 %) and offset (+-1.5 deg).
pub(crate) const ASYM_SCALE: f64 = 0.05;
/// See [`ASYM_SCALE`].
pub(crate) const ASYM_OFFSET_DEG: f64 = 1.5;
/// Cycle-to-cycle drift: amplitude modulation up to +-4 % and offset drift up to +-1.2 deg, varying over 1.5-5
/// cycles.
pub(crate) const DRIFT_SCALE: f64 = 0.04;
/// See [`DRIFT_SCALE`].
pub(crate) const DRIFT_OFFSET_DEG: f64 = 1.2;
/// Phase warp amplitude (fraction of a cycle): moves toe-off by up to +-4 % of the cycle.
pub(crate) const WARP: f64 = 0.04;
/// Pelvic axial rotation amplitude, degrees (Eq. 2; the paper's A_p ~ 5, Schwartz per-subject ~ 6).
pub(crate) const PELVIS_AMP_DEG: (f64, f64) = (4.0, 6.0);
/// Phase of the peak of right-hip-forward rotation after right heel strike (docs/method.md 1.4: about 8 %).
pub(crate) const PELVIS_PEAK_PHASE: (f64, f64) = (0.05, 0.11);
/// Vertical oscillation amplitude as a fraction of H (docs/method.md 1.4: A_y ~ 0.013 H).
pub(crate) const BOB_AMP: (f64, f64) = (0.011, 0.015);
/// Phase of the lowest body position after each heel strike (docs/method.md 1.4: 2-5 %).
pub(crate) const BOB_LOW_PHASE: (f64, f64) = (0.02, 0.06);
/// Minimum toe clearance of the swing foot, units of H: about 1.4 cm for a 1.75 m adult (typical 1-2 cm).
const TOE_CLEARANCE: f64 = 0.008;
/// How far (units of H) the trailing toes may dip below the clearance before the curves are changed: 0.002 H,
/// under a pixel at the sizes rendered.
const TOE_TOLERANCE: f64 = 0.002;
/// Upper limit of the toe-clearance corrections, degrees, each (see [`Person::ensure_toe_clearance`]).
const MAX_BOOST_DEG: usize = 15;
/// Forward trunk lean, degrees (typical walking posture).
pub(crate) const LEAN_DEG: (f64, f64) = (1.0, 5.0);
/// Arm swing amplitude at the shoulder, degrees (typical 10-25 deg each way at normal speed).
pub(crate) const ARM_AMP_DEG: (f64, f64) = (10.0, 20.0);

/// Foot length and ankle height (Winter Fig. 4.1).
const FOOT_LEN: f64 = WINTER.foot_length;
const ANKLE_H: f64 = WINTER.ankle_height;

/// The shoe outline in the sole frame: u forward along the sole in foot lengths (0 = ankle), v up in ankle
/// heights (0 = ankle centre, -1 = sole). The malleolus sits about 22 % of the foot length in front of the back
/// of the heel (typical adult foot). Index [`HEEL_INDEX`] is the back of the heel, [`TOE_INDEX`] the toe tip.
pub(crate) const FOOT_OUTLINE: [(f64, f64); 15] = [
    (-0.20, -0.97),
    (-0.22, -0.70),
    (-0.21, -0.30),
    (-0.15, 0.25),
    (-0.08, 0.75),
    (0.06, 0.75),
    (0.12, 0.25),
    (0.30, -0.05),
    (0.50, -0.30),
    (0.66, -0.45),
    (0.75, -0.55),
    (0.78, -0.75),
    (0.75, -0.93),
    (0.60, -1.00),
    (-0.15, -1.00),
];
/// The back of the heel in [`FOOT_OUTLINE`].
pub(crate) const HEEL_INDEX: usize = 1;
/// The toe tip in [`FOOT_OUTLINE`].
pub(crate) const TOE_INDEX: usize = 11;

/// Right and left, in this order, everywhere in the generator.
pub(crate) const RIGHT: usize = 0;
/// See [`RIGHT`].
pub(crate) const LEFT: usize = 1;

/// A slow sinusoidal drift: two sinusoids with random periods of 1.5-5 gait cycles.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Drift {
    amp: [f64; 2],
    cycles_per_frame: [f64; 2],
    phase: [f64; 2],
}

impl Drift {
    fn draw(rng: &mut Rng, amp: f64, period_frames: f64) -> Self {
        let mut d = Self {
            amp: [0.0; 2],
            cycles_per_frame: [0.0; 2],
            phase: [0.0; 2],
        };
        for i in 0..2 {
            d.amp[i] = rng.range(0.3, 0.5) * amp;
            d.cycles_per_frame[i] = 1.0 / (rng.range(1.5, 5.0) * period_frames);
            d.phase[i] = rng.unit();
        }
        d
    }

    fn at(&self, t: f64) -> f64 {
        (0..2)
            .map(|i| {
                self.amp[i]
                    * (std::f64::consts::TAU * (self.cycles_per_frame[i] * t + self.phase[i])).sin()
            })
            .sum()
    }
}

/// How one joint's curve is changed from the base curve.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct JointMod {
    /// Amplitude scale about the curve's centre.
    pub(crate) scale: f64,
    /// Offset, degrees.
    pub(crate) offset_deg: f64,
    scale_drift: Drift,
    offset_drift: Drift,
}

impl JointMod {
    fn apply(&self, base: f64, centre: f64, t: f64, drift: bool) -> f64 {
        let (ds, doff) = if drift {
            (self.scale_drift.at(t), self.offset_drift.at(t))
        } else {
            (0.0, 0.0)
        };
        centre + self.scale * (1.0 + ds) * (base - centre) + self.offset_deg + doff
    }
}

/// The three joints of one leg.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct LegMotion {
    pub(crate) hip: JointMod,
    pub(crate) knee: JointMod,
    pub(crate) ankle: JointMod,
}

/// Leg widths (sagittal depth of the trousered leg) in units of H, as drawn.
#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct LegWidths {
    pub(crate) hip: f64,
    pub(crate) knee_above: f64,
    pub(crate) knee_below: f64,
    pub(crate) ankle: f64,
}

/// The base curves (Winter's adult subject) with their centres.
#[derive(Clone, Debug)]
struct Curves {
    hip: PeriodicSpline,
    knee: PeriodicSpline,
    ankle: PeriodicSpline,
    hip_centre: f64,
    knee_min: f64,
    ankle_centre: f64,
}

/// A drawn person.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Person {
    pub(crate) height_m: f64,
    pub(crate) cadence_steps_per_min: f64,
    /// Gait period (one stride) in frames.
    pub(crate) period_frames: f64,
    /// Right-leg gait phase (cycles, 0 = right heel strike) at frame 0.
    pub(crate) phase0: f64,
    /// Phase warp amplitude (fraction of a cycle).
    pub(crate) warp: f64,
    /// Per-leg joint changes, `[right, left]`.
    pub(crate) legs: [LegMotion; 2],
    pub(crate) pelvis_amp_deg: f64,
    pub(crate) pelvis_peak_phase: f64,
    /// Vertical oscillation amplitude, units of H.
    pub(crate) bob_amp: f64,
    /// Phase (cycles after heel strike) of the lowest body position.
    pub(crate) bob_low_phase: f64,
    /// Extra knee flexion in mid-swing per leg (degrees), added only where needed for toe clearance.
    pub(crate) swing_knee_boost_deg: [f64; 2],
    /// Less plantarflexion around toe-off per leg (degrees), added only where the changed curves would push the
    /// trailing toes through the floor.
    pub(crate) push_off_ankle_boost_deg: [f64; 2],
    pub(crate) lean_deg: f64,
    pub(crate) arm_amp_deg: f64,
    pub(crate) arm_offset_deg: f64,
    pub(crate) elbow_base_deg: f64,
    pub(crate) elbow_amp_deg: f64,
    /// Torso depth factor (build).
    pub(crate) build: f64,
    pub(crate) widths: LegWidths,
    pub(crate) palette: Palette,
    #[serde(skip)]
    curves: Curves,
    /// A real take driving the legs, the pelvis and the phase instead of the curves (`synth --motion`).
    #[serde(skip)]
    pub(crate) take: Option<std::sync::Arc<DrivenBy>>,
}

/// Which clothes to draw the legs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LegStyle {
    /// Ordinary trousers, tapered.
    Normal,
    /// Wide trousers: 1.4-1.6 times wider, nearly straight.
    Wide,
}

/// The pose of one leg, in image pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LegPose {
    pub(crate) hip: DVec2,
    pub(crate) knee: DVec2,
    pub(crate) ankle: DVec2,
    /// Unit vector forward along the sole.
    pub(crate) sole: DVec2,
    /// Unit vector up from the sole.
    pub(crate) up: DVec2,
}

impl LegPose {
    /// A point of the foot in the sole frame (u in foot lengths, v in ankle heights), in pixels.
    pub(crate) fn foot_point(&self, u: f64, v: f64, scale: f64) -> DVec2 {
        self.ankle + scale * (u * FOOT_LEN * self.sole + v * ANKLE_H * self.up)
    }

    /// The shoe outline in pixels.
    pub(crate) fn foot_outline(&self, scale: f64) -> Vec<DVec2> {
        FOOT_OUTLINE
            .iter()
            .map(|&(u, v)| self.foot_point(u, v, scale))
            .collect()
    }
}

/// One arm, in pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArmPose {
    pub(crate) shoulder: DVec2,
    pub(crate) elbow: DVec2,
    pub(crate) wrist: DVec2,
}

/// The whole pose at one time, in pixels.
#[derive(Clone, Debug)]
pub(crate) struct Pose {
    pub(crate) pelvis: DVec2,
    pub(crate) pelvis_rotation_deg: f64,
    /// `[right, left]`.
    pub(crate) legs: [LegPose; 2],
    /// `[right, left]`.
    pub(crate) arms: [ArmPose; 2],
    /// Maps walker-local (u forward, v up, units of H, origin at the pelvis, trunk lean applied) to pixels.
    pub(crate) frame: LocalFrame,
}

/// A similarity from the walker's trunk frame to the image.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalFrame {
    pub(crate) origin: DVec2,
    /// Image vector of one unit of u (forward).
    pub(crate) u: DVec2,
    /// Image vector of one unit of v (up).
    pub(crate) v: DVec2,
}

impl LocalFrame {
    pub(crate) fn to_image(self, u: f64, v: f64) -> DVec2 {
        self.origin + u * self.u + v * self.v
    }

    /// Local (u, v) of an image point.
    pub(crate) fn to_local(self, p: DVec2) -> (f64, f64) {
        let d = p - self.origin;
        (
            d.dot(self.u) / self.u.length_squared(),
            d.dot(self.v) / self.v.length_squared(),
        )
    }
}

/// Shoulder joint in the trunk frame, units of H: 0.818 H (Winter) above the floor, i.e. 0.288 H above the hip
/// joint, slightly behind it.
const SHOULDER: (f64, f64) = (-0.012, 0.288);

impl Person {
    /// Draws a person for frame rate `fps`.
    pub(crate) fn draw(rng: &mut Rng, fps: f64, style: LegStyle) -> Self {
        let c = NormativeCurves::embedded();
        let knots_min = |s: &PeriodicSpline| s.knots().iter().cloned().fold(f64::MAX, f64::min);
        let curves = Curves {
            hip_centre: c.winter_hip.mean(),
            knee_min: knots_min(&c.winter_knee).max(0.0),
            ankle_centre: c.winter_ankle.mean(),
            hip: c.winter_hip,
            knee: c.winter_knee,
            ankle: c.winter_ankle,
        };
        let height_m = rng.range(HEIGHT_M.0, HEIGHT_M.1);
        let cadence = rng.range(CADENCE.0, CADENCE.1);
        // One stride is two steps.
        let period_frames = 2.0 * 60.0 / cadence * fps;
        let phase0 = rng.unit();
        let warp = rng.sym(WARP);

        let scales = [
            rng.range(AMPLITUDE_SCALE.0, AMPLITUDE_SCALE.1),
            rng.range(AMPLITUDE_SCALE.0, AMPLITUDE_SCALE.1),
            rng.range(AMPLITUDE_SCALE.0, AMPLITUDE_SCALE.1),
        ];
        let offsets = [
            rng.sym(HIP_OFFSET_DEG),
            rng.range(KNEE_OFFSET_DEG.0, KNEE_OFFSET_DEG.1),
            rng.sym(ANKLE_OFFSET_DEG),
        ];
        let joint = |rng: &mut Rng, j: usize| JointMod {
            scale: scales[j] * (1.0 + rng.sym(ASYM_SCALE)),
            offset_deg: offsets[j] + rng.sym(ASYM_OFFSET_DEG),
            scale_drift: Drift::draw(rng, DRIFT_SCALE, period_frames),
            offset_drift: Drift::draw(rng, DRIFT_OFFSET_DEG, period_frames),
        };
        let leg = |rng: &mut Rng| LegMotion {
            hip: joint(rng, 0),
            knee: joint(rng, 1),
            ankle: joint(rng, 2),
        };
        let legs = [leg(rng), leg(rng)];

        // Sagittal leg depths: body.rs (recalled adult values, 0.105/0.060/0.040 H) widened by ordinary trousers,
        // times a per-person build factor.
        let build = rng.range(0.9, 1.15);
        let jitter = |rng: &mut Rng| rng.range(0.93, 1.07);
        let mut widths = LegWidths {
            hip: WINTER.thigh_depth * build * jitter(rng),
            knee_above: (WINTER.knee_depth + 0.010) * build * jitter(rng),
            knee_below: (WINTER.knee_depth + 0.006) * build * jitter(rng),
            ankle: (WINTER.ankle_depth + 0.008) * jitter(rng),
        };
        if style == LegStyle::Wide {
            let f = rng.range(1.4, 1.6);
            // Wide trousers hang nearly straight from the seat: the knee and hem take the thigh's width.
            widths = LegWidths {
                hip: widths.hip * f,
                knee_above: widths.hip * f * 0.92,
                knee_below: widths.hip * f * 0.90,
                ankle: widths.hip * f * 0.86,
            };
        }
        let palette = draw_palette(rng);

        let mut p = Self {
            height_m,
            cadence_steps_per_min: cadence,
            period_frames,
            phase0,
            warp,
            legs,
            pelvis_amp_deg: rng.range(PELVIS_AMP_DEG.0, PELVIS_AMP_DEG.1),
            pelvis_peak_phase: rng.range(PELVIS_PEAK_PHASE.0, PELVIS_PEAK_PHASE.1),
            bob_amp: rng.range(BOB_AMP.0, BOB_AMP.1),
            bob_low_phase: rng.range(BOB_LOW_PHASE.0, BOB_LOW_PHASE.1),
            swing_knee_boost_deg: [0.0; 2],
            push_off_ankle_boost_deg: [0.0; 2],
            lean_deg: rng.range(LEAN_DEG.0, LEAN_DEG.1),
            arm_amp_deg: rng.range(ARM_AMP_DEG.0, ARM_AMP_DEG.1),
            arm_offset_deg: rng.range(-2.0, 4.0),
            elbow_base_deg: rng.range(10.0, 25.0),
            elbow_amp_deg: rng.range(8.0, 25.0),
            build,
            widths,
            palette,
            curves,
            take: None,
        };
        p.ensure_toe_clearance();
        p
    }

    /// Makes a real take drive this person from take time `start_s` at output frame 0: its sagittal angles
    /// and pelvic rotation replace the curves, its heel strikes set the phase and period, its root's second
    /// harmonic the vertical oscillation, its legs the height; the drawn body, clothes and arms stay.
    pub(crate) fn drive_with(&mut self, motion: super::motion::TakeMotion, start_s: f64, fps: f64) {
        self.period_frames = motion.period_s * fps;
        self.cadence_steps_per_min = 120.0 / motion.period_s;
        self.phase0 = motion.phase(start_s);
        self.warp = 0.0;
        self.bob_amp = motion.bob_amp;
        self.bob_low_phase = motion.bob_low_phase;
        self.height_m = motion.stature_m;
        self.swing_knee_boost_deg = [0.0; 2];
        self.push_off_ankle_boost_deg = [0.0; 2];
        self.take = Some(std::sync::Arc::new(DrivenBy {
            motion,
            start_s,
            fps,
        }));
    }

    /// Keeps the feet out of the floor when the changed curves would put them through it. Over a nominal cycle,
    /// the foot that is not the main support (its phase in 0.5-1) must stay above the ground by a clearance
    /// that rises from 0 at toe-off to [`TOE_CLEARANCE`] in mid-swing (until 85 %, when the foot starts to land). Where it
    /// does not, the ankle plantarflexes less around toe-off (before 62 % of the cycle) or the knee flexes more
    /// in swing (after), in 1-degree steps, at most [`MAX_BOOST_DEG`] each.
    fn ensure_toe_clearance(&mut self) {
        for _ in 0..MAX_BOOST_DEG {
            let samples =
                self.support_samples(-self.phase0 * self.period_frames, self.period_frames, false);
            let mut need_ankle = [false; 2];
            let mut need_knee = [false; 2];
            for s in &samples {
                for leg in [RIGHT, LEFT] {
                    let p = self.leg_phase(leg, s.t);
                    if p < 0.5 {
                        continue;
                    }
                    if p > 0.85 {
                        continue; // landing: the heel comes down to the ground
                    }
                    let ramp_up = ((p - STANCE_END) / 0.1).clamp(0.0, 1.0);
                    let clearance = TOE_CLEARANCE * ramp_up;
                    if s.support - s.lowest[leg] < clearance - TOE_TOLERANCE {
                        if p < 0.62 {
                            need_ankle[leg] = true;
                        } else {
                            need_knee[leg] = true;
                        }
                    }
                }
            }
            for leg in [RIGHT, LEFT] {
                if need_ankle[leg] {
                    self.push_off_ankle_boost_deg[leg] += 1.0;
                }
                if need_knee[leg] {
                    self.swing_knee_boost_deg[leg] += 1.0;
                }
            }
            if !need_ankle.iter().chain(&need_knee).any(|&b| b) {
                break;
            }
        }
    }

    /// Phase of `leg` in [0, 1) at frame `t` (0 = its heel strike).
    pub(crate) fn leg_phase(&self, leg: usize, t: f64) -> f64 {
        (self.phase(t) - if leg == LEFT { 0.5 } else { 0.0 }).rem_euclid(1.0)
    }

    /// Right-leg phase (cycles, unwrapped) at frame `t`.
    pub(crate) fn phase(&self, t: f64) -> f64 {
        self.phase0 + t / self.period_frames
    }

    /// Thigh, knee and clinical ankle angles (degrees) of `leg` at frame `t`.
    pub(crate) fn leg_angles(&self, leg: usize, t: f64, drift: bool) -> (f64, f64, f64) {
        if let Some(take) = &self.take {
            let f = take.at(t);
            return (f.thigh_deg[leg], f.knee_deg[leg], f.ankle_deg[leg]);
        }
        let f = self.leg_phase(leg, t);
        let w = f + self.warp * (std::f64::consts::TAU * f).sin() / std::f64::consts::TAU;
        let m = &self.legs[leg];
        let c = &self.curves;
        let hip = m.hip.apply(c.hip.sample(w), c.hip_centre, t, drift);
        // The knee is scaled about its straight-leg minimum, so a larger swing never hyperextends it; a smooth
        // clamp keeps it at or above 0 whatever the offsets (the soft maximum of k and 0 with a 1-degree knee).
        // Bumps for the toe-clearance corrections: knee over 55-100 % (peak at 77.5 %), ankle over 40-75 %
        // (peak at 57.5 %, just before toe-off).
        let swing = ((f - 0.55) / 0.45).max(0.0);
        let boost = self.swing_knee_boost_deg[leg] * (std::f64::consts::PI * swing).sin().powi(2);
        let k = m.knee.apply(c.knee.sample(w), c.knee_min, t, drift) + boost;
        let knee = 0.5 * (k + (k * k + 1.0).sqrt());
        let push = ((f - 0.4) / 0.35).clamp(0.0, 1.0);
        let ankle = m.ankle.apply(c.ankle.sample(w), c.ankle_centre, t, drift)
            + self.push_off_ankle_boost_deg[leg] * (std::f64::consts::PI * push).sin().powi(2);
        (hip, knee, ankle)
    }

    /// Pelvic axial rotation (right hip forward positive), degrees, Eq. 2: A_p cos(wt + phi).
    pub(crate) fn pelvis_rotation_deg(&self, t: f64) -> f64 {
        if let Some(take) = &self.take {
            return take.at(t).pelvis_rotation_deg;
        }
        self.pelvis_amp_deg
            * (std::f64::consts::TAU * (self.phase(t) - self.pelvis_peak_phase)).cos()
    }

    /// The pose at frame `t` with the pelvis at `pelvis` (pixels), walking towards `direction`, `scale` pixels
    /// per unit of H. `drift` switches the cycle-to-cycle variation (off for the nominal cycle).
    pub(crate) fn pose(
        &self,
        t: f64,
        pelvis: DVec2,
        direction: Direction,
        scale: f64,
        drift: bool,
    ) -> Pose {
        let dir = direction.sign();
        let rot = self.pelvis_rotation_deg(t);
        let shift = 0.5 * WINTER.hip_width * rot.to_radians().sin() * scale;
        let hips = [
            pelvis + DVec2::new(dir * shift, 0.0),
            pelvis - DVec2::new(dir * shift, 0.0),
        ];
        let legs = [RIGHT, LEFT].map(|leg| {
            let (thigh, knee, ankle_clin) = self.leg_angles(leg, t, drift);
            let shank = thigh - knee;
            let hip = hips[leg];
            let knee_p = hip + WINTER.thigh() * scale * segment_direction(thigh, direction);
            let ankle = knee_p + WINTER.shank() * scale * segment_direction(shank, direction);
            let sole = foot_direction(shank, ankle_clin, direction);
            let up = dir * DVec2::new(sole.y, -sole.x);
            LegPose {
                hip,
                knee: knee_p,
                ankle,
                sole,
                up,
            }
        });
        let lean = self.lean_deg.to_radians();
        let frame = LocalFrame {
            origin: pelvis,
            u: scale * DVec2::new(dir * lean.cos(), lean.sin()),
            v: scale * DVec2::new(dir * lean.sin(), -lean.cos()),
        };
        let shoulder = frame.to_image(SHOULDER.0, SHOULDER.1);
        let arms = [RIGHT, LEFT].map(|side| {
            // Each arm swings opposite to its own leg: forward when that leg is furthest back (about 52 %).
            let p = self.phase(t) - if side == LEFT { 0.5 } else { 0.0 };
            let c = (std::f64::consts::TAU * (p - 0.52)).cos();
            let upper = self.arm_offset_deg + self.arm_amp_deg * c;
            let elbow_flex = self.elbow_base_deg + self.elbow_amp_deg * 0.5 * (1.0 + c);
            let elbow = shoulder + WINTER.upper_arm * scale * segment_direction(upper, direction);
            let wrist =
                elbow + WINTER.forearm * scale * segment_direction(upper + elbow_flex, direction);
            ArmPose {
                shoulder,
                elbow,
                wrist,
            }
        });
        Pose {
            pelvis,
            pelvis_rotation_deg: rot,
            legs,
            arms,
            frame,
        }
    }

    /// The lowest point of each foot (largest image y) below the pelvis, pixels, and its index in [`FOOT_OUTLINE`].
    fn lowest(pose: &Pose, scale: f64) -> [(f64, usize); 2] {
        [RIGHT, LEFT].map(|leg| {
            let l = &pose.legs[leg];
            FOOT_OUTLINE
                .iter()
                .enumerate()
                .map(|(i, &(u, v))| (l.foot_point(u, v, scale).y - pose.pelvis.y, i))
                .fold((f64::MIN, 0), |a, b| if b.0 > a.0 { b } else { a })
        })
    }

    /// Samples over frames `t0..t0 + span` of the supporting foot (see [`SupportSample`]).
    fn support_samples(&self, t0: f64, span: f64, drift: bool) -> Vec<SupportSample> {
        let n = (span * TRAJECTORY_STEPS_PER_FRAME).ceil().max(2.0) as usize;
        let dt = span / n as f64;
        let poses: Vec<Pose> = (0..=n)
            .map(|i| {
                self.pose(
                    t0 + dt * i as f64,
                    DVec2::ZERO,
                    Direction::LeftToRight,
                    1.0,
                    drift,
                )
            })
            .collect();
        let mut out = Vec::with_capacity(n + 1);
        let mut pos = 0.0;
        for (i, pose) in poses.iter().enumerate() {
            let t = t0 + dt * i as f64;
            let low = Self::lowest(pose, 1.0);
            let stance: Vec<usize> = [RIGHT, LEFT]
                .into_iter()
                .filter(|&l| self.in_stance(l, t))
                .collect();
            out.push(SupportSample {
                t,
                lowest: [low[0].0, low[1].0],
                support: low[if self.leg_phase(RIGHT, t) < 0.5 {
                    RIGHT
                } else {
                    LEFT
                }]
                .0,
                x: pos,
            });
            if let Some(next) = poses.get(i + 1) {
                let dx: f64 = stance
                    .iter()
                    .map(|&l| {
                        let (u, v) = FOOT_OUTLINE[low[l].1];
                        next.legs[l].foot_point(u, v, 1.0).x - pose.legs[l].foot_point(u, v, 1.0).x
                    })
                    .sum::<f64>()
                    / stance.len() as f64;
                pos -= dx;
            }
        }
        out
    }

    /// The pelvis path over frames `t0..t1`, units of H, walking +x.
    ///
    /// Forward: the pelvis moves exactly as much as the stance foot's contact point moves back relative to it
    /// (averaged over both feet in double support), so the stance foot stays planted, the mean speed is
    /// constant and the speed within a step varies as in real walking.
    ///
    /// Height: the leg kinematics give the height at which the supporting foot touches the ground; its
    /// first harmonic at twice the stride frequency is replaced by the person's prescribed oscillation
    /// `A_y cos(2 (wt - phi))` (Eq. 3 of the paper, lowest just after each heel strike), and the rest (the
    /// kinematic detail around double support) is kept, so the feet stay close to the ground.
    pub(crate) fn trajectory(&self, t0: f64, t1: f64) -> Trajectory {
        let samples = self.support_samples(t0, t1 - t0, true);
        let dt = (t1 - t0) / (samples.len() - 1) as f64;
        let (mut sc, mut ss, mut mean) = (0.0, 0.0, 0.0);
        let n = samples.len() as f64;
        for s in &samples {
            mean += s.support / n;
        }
        for s in &samples {
            let w = 2.0 * std::f64::consts::TAU * self.phase(s.t);
            sc += 2.0 * (s.support - mean) * w.cos() / n;
            ss += 2.0 * (s.support - mean) * w.sin() / n;
        }
        let y = samples
            .iter()
            .map(|s| {
                let w = 2.0 * std::f64::consts::TAU * self.phase(s.t);
                let first = sc * w.cos() + ss * w.sin();
                // Height above ground: smallest where the body is lowest.
                let wanted = -self.bob_amp
                    * (2.0 * std::f64::consts::TAU * (self.phase(s.t) - self.bob_low_phase)).cos();
                s.support - first + wanted
            })
            .collect();
        Trajectory {
            t0,
            dt,
            x: samples.iter().map(|s| s.x).collect(),
            y,
        }
    }

    /// Whether `leg` is in stance at frame `t`: from heel strike to toe-off (Winter's subject: 59-61 %; 0.58 keeps
    /// the last instants of push-off, when the foot already rolls off the toe, out).
    pub(crate) fn in_stance(&self, leg: usize, t: f64) -> bool {
        self.leg_phase(leg, t) < STANCE_END
    }

    /// Ground and slide statistics of a placed walk over frames `t0..t1` (sampled at 0.1 frame), in pixels.
    pub(crate) fn contact_stats(&self, t0: f64, t1: f64, place: &Placement) -> ContactStats {
        // 10 samples per frame.
        const STEPS_PER_FRAME: f64 = 10.0;
        let n = ((t1 - t0) * STEPS_PER_FRAME).ceil().max(1.0) as usize;
        let mut stats = ContactStats::default();
        let mut slide = [0.0f64; 2];
        let mut prev: Option<(f64, Pose)> = None;
        for i in 0..=n {
            let t = t0 + (t1 - t0) * i as f64 / n as f64;
            let pose = place.pose(self, t);
            let low = Self::lowest(&pose, place.scale);
            let main = if self.leg_phase(RIGHT, t) < 0.5 {
                RIGHT
            } else {
                LEFT
            };
            let support = pose.pelvis.y + low[main].0;
            stats.max_support_ground_error_px = stats
                .max_support_ground_error_px
                .max((support - place.ground_y).abs());
            for leg in [RIGHT, LEFT] {
                let y = pose.pelvis.y + low[leg].0;
                stats.max_below_ground_px = stats.max_below_ground_px.max(y - place.ground_y);
                if !self.in_stance(leg, t) {
                    slide[leg] = 0.0;
                    continue;
                }
                if let Some((tp, ref pp)) = prev {
                    if self.in_stance(leg, tp) {
                        let (u, v) = FOOT_OUTLINE[Self::lowest(pp, place.scale)[leg].1];
                        let dx = pose.legs[leg].foot_point(u, v, place.scale).x
                            - pp.legs[leg].foot_point(u, v, place.scale).x;
                        slide[leg] += dx.abs();
                        stats.max_stance_slide_px = stats.max_stance_slide_px.max(slide[leg]);
                    }
                }
            }
            prev = Some((t, pose));
        }
        stats
    }
}

/// End of stance as a fraction of the cycle: Winter's subject toes off at 59-61 %; 0.58 leaves the last instants
/// of push-off, when the foot already rolls off the toe, to the swing.
const STANCE_END: f64 = 0.58;

/// One sample of the supporting-foot geometry at unit scale, pelvis at the origin.
struct SupportSample {
    t: f64,
    /// Distance from the pelvis down to the lowest point of each foot.
    lowest: [f64; 2],
    /// The same for the main supporting foot (the leg between its heel strike and mid-cycle): the pelvis height
    /// above the ground it implies.
    support: f64,
    /// Forward displacement of the pelvis that keeps the stance feet planted.
    x: f64,
}

/// Pelvis path samples per frame: 20, so linear interpolation between samples is far below a pixel.
const TRAJECTORY_STEPS_PER_FRAME: f64 = 20.0;

/// The pelvis path of a walk (see [`Person::trajectory`]), units of H.
#[derive(Clone, Debug)]
pub(crate) struct Trajectory {
    t0: f64,
    dt: f64,
    /// Forward displacement of the pelvis since `t0`.
    x: Vec<f64>,
    /// Height of the pelvis above the ground.
    y: Vec<f64>,
}

impl Trajectory {
    /// Forward displacement and height at frame `t` (linear interpolation, clamped to the sampled span).
    pub(crate) fn at(&self, t: f64) -> (f64, f64) {
        let u = ((t - self.t0) / self.dt).clamp(0.0, (self.x.len() - 1) as f64);
        let i = (u.floor() as usize).min(self.x.len() - 2);
        let f = u - i as f64;
        (
            self.x[i] + f * (self.x[i + 1] - self.x[i]),
            self.y[i] + f * (self.y[i + 1] - self.y[i]),
        )
    }

    /// Mean forward speed, units of H per frame.
    pub(crate) fn mean_speed(&self) -> f64 {
        (self.x[self.x.len() - 1] - self.x[0]) / (self.dt * (self.x.len() - 1) as f64)
    }

    /// Mean pelvis height.
    pub(crate) fn mean_height(&self) -> f64 {
        self.y.iter().sum::<f64>() / self.y.len() as f64
    }

    /// Least-squares fit of the height to `c - a cos(2 * 2 pi (phase - phi))` for a right-leg phase function:
    /// returns the amplitude `a` (units of H) and the phase `phi` (cycles, in [0, 0.5)) of the lowest point.
    pub(crate) fn vertical_fit(&self, phase: impl Fn(f64) -> f64) -> (f64, f64) {
        let (mut sc, mut ss, mut n) = (0.0, 0.0, 0.0);
        let mean = self.mean_height();
        for (i, y) in self.y.iter().enumerate() {
            let w = 2.0 * std::f64::consts::TAU * phase(self.t0 + self.dt * i as f64);
            sc += (y - mean) * w.cos();
            ss += (y - mean) * w.sin();
            n += 1.0;
        }
        // Height above ground is lowest where the body is lowest: the fit's minimum.
        let (a, b) = (2.0 * sc / n, 2.0 * ss / n);
        let amp = a.hypot(b);
        let peak = b.atan2(a) / (2.0 * std::f64::consts::TAU);
        (amp, (peak + 0.25).rem_euclid(0.5))
    }
}

/// Where a person walks in the image.
#[derive(Clone, Debug)]
pub(crate) struct Placement {
    pub(crate) trajectory: Trajectory,
    /// Pelvis x at frame 0 (pixels).
    pub(crate) x_at_0: f64,
    /// Ground line (pixels).
    pub(crate) ground_y: f64,
    pub(crate) direction: Direction,
    /// Pixels per unit of H (the person's pixel height).
    pub(crate) scale: f64,
}

impl Placement {
    /// The pelvis centre at frame `t`, pixels.
    pub(crate) fn pelvis(&self, t: f64) -> DVec2 {
        let (x, h) = self.trajectory.at(t);
        let (x0, _) = self.trajectory.at(0.0);
        DVec2::new(
            self.x_at_0 + self.direction.sign() * (x - x0) * self.scale,
            self.ground_y - h * self.scale,
        )
    }

    /// The pose at frame `t`, pixels.
    pub(crate) fn pose(&self, person: &Person, t: f64) -> Pose {
        person.pose(t, self.pelvis(t), self.direction, self.scale, true)
    }
}

/// How well the feet stay on the ground (see [`Person::contact_stats`]).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub(crate) struct ContactStats {
    pub(crate) max_stance_slide_px: f64,
    pub(crate) max_support_ground_error_px: f64,
    pub(crate) max_below_ground_px: f64,
}

#[cfg(test)]
#[path = "walker_tests.rs"]
mod tests;
