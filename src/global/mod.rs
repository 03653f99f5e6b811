//! Global motion: velocity, direction, size, position, body ellipses, gait period and phase, and the vertical
//! oscillation of the walker (Wagg & Nixon 2004, "Global Motion and Shape Extraction" and the gait-period part of
//! "Global Articulated Motion Extraction"; Eqs. 1 and 3, Figs. 2 and 3).
//!
//! **In:** [`MotionEdges`] (moving-edge images `E_t`) and a [`GlobalConfig`]. **Out:** [`GlobalMotion`].
//!
//! **Steps.**
//! 1. *Velocity candidates* (`screen.rs`, `velocity.rs`): a coarse velocity spectrum from band projections of `E_t`
//!    (cross-correlation of frames `lag` apart, all shifts by FFT), over both directions and every speed from
//!    [`GlobalConfig::min_speed_heights_per_s`] of the smallest walker to
//!    [`GlobalConfig::max_speed_heights_per_s`] of one as tall as the frame.
//! 2. *Eq. 1 per candidate* (`screen.rs`), `dy_t = 0`: golden-section refinement of `u` on the sharpness `Σ A_u²` of the
//!    accumulation of downsampled edge maps; then the walker's box and height in `A_u`, and the correlation of
//!    `A_u` with a shape template built from Winter's proportions scaled to that height (`shape.rs`). The
//!    walker is the tallest candidate whose template correlation is close to the best (and whose speed is
//!    plausible for its size), so neither a brighter object of another shape nor a smaller, more distant
//!    figure at another speed is picked.
//! 3. *Tracking* (`track.rs`): the head-and-torso part of the full-resolution `A_u` is matched in every frame (sub-pixel x
//!    and y); a robust line through the x positions gives the final velocity, and the walker's box gives the
//!    frames where it is fully in view.
//! 4. *Period and phase* (`phase.rs`, `period.rs`, Fig. 3): the outer-leg-region edge fraction over the in-view frames has
//!    the step period; stride = 2 steps. Its maxima mark heel strike + 5 % of the stride (`docs/method.md` §1.3).
//! 5. *Eq. 3* (`oscillation.rs`): `dy_t = A_y sin(2(ωt + φ_h) + ψ)` (y down), amplitude and offset fitted to the tracked torso
//!    heights when that fit is plausible, else the paper's `ψ = π/4` (i.e. `+π/8` inside the `sin 2(·)`) and
//!    `A_y = 0.013 H`; then a second accumulation with `dy_t`, from which the height and the head and torso
//!    ellipses (Fig. 2e) are taken.
//!
//! **Conventions.** Velocities are image velocities `u = dx/dt` (px/frame, + towards +x); the paper's `v` in
//! Eq. 1 is `−u`. `dy` is the downward displacement of the torso from its mean, px. The heel strike found is
//! of one leg or the other: the left/right (half-cycle) ambiguity is left to the gait model.
//!
//! **Deviations.** The coarse velocity search uses two-frame accumulations (the lag spectrum) instead of a
//! dense scan of Eq. 1, so its cost is independent of the velocity range; the full Eq. 1 is then evaluated
//! only near the candidates. The paper gives no search range, thresholds or template details; those here are
//! `docs/method.md` proposals, documented on each field.

mod accumulate;
mod oscillation;
mod period;
mod phase;
mod screen;
mod shape;
mod track;
mod velocity;

use std::f64::consts::TAU;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use accumulate::{accumulate, downsample, energy, row_spans, Shifted, Span};
pub use period::{step_period, step_period_masked, PeriodIssue, StepPeriod};
pub use shape::{
    fit_ellipse, measure_body, remove_row_background, shape_template, template_score, BodyBox,
    BodyBoxConfig, Ellipse, EllipseFitConfig, EllipsePrior, ShapeConfig, TemplateConfig,
};
pub use velocity::{
    alias_free_spectrum, coarse_candidates, lag_spectrum, locate_1d, Coarse, Projections,
};

use crate::body::Direction;
use crate::body::{Proportions, WINTER};
use crate::capture::Px;
use crate::io::plane::Plane;
use crate::preprocess::{MotionEdges, Throughput};

/// Where the outer-leg-region signal is measured, in units of the walker's height H.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LegRegion {
    /// Top of the region above the floor (default 0.09 H: the feet and ankles, Winter's ankle height
    /// 0.039 H plus the shoe). The feet spread most between steps, and they lie on the walker's own ground
    /// line, which other people further from the camera do not reach (their ground line is higher in the
    /// image), so a second walker behind at a similar speed does not pull the period (docs/method.md 0.1).
    pub top: f64,
    /// Inner half-width about the body axis (default 0.08 H, a little more than the shank depth 0.068 H).
    pub inner: f64,
    /// Outer half-width (default 0.45 H: half a stride of about 0.8 H plus a foot of 0.15 H).
    pub outer: f64,
}

impl Default for LegRegion {
    fn default() -> Self {
        Self {
            top: 0.09,
            inner: 0.08,
            outer: 0.45,
        }
    }
}

/// Settings of the global-motion stage. Sizes are in walker heights, times in seconds only where the gait
/// period is not known yet, so the defaults hold at any resolution and frame rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalConfig {
    /// Slowest walking speed searched, statures per second (default 0.25; walking is 0.8-1.9 m/s at 1.5-1.95
    /// m stature, 0.41-1.27 H/s, `docs/method.md` §1.2/§3.3, widened for slow gait).
    pub min_speed_heights_per_s: f64,
    /// Fastest speed, statures per second (default 2.0, fast walking and jogging).
    pub max_speed_heights_per_s: f64,
    /// Smallest walker searched, as a fraction of the frame height (default 0.1); with the slowest speed it
    /// sets the slowest image speed looked for.
    pub min_height_fraction: f64,
    /// Frame height, px, of the coarse edge maps (default 144: 4x downsampling at 576 lines, 2x at 240, 8x at
    /// 1080). The coarse factor is the frame height over this, rounded, at least 1.
    pub coarse_height_px: usize,
    /// Horizontal bands of the coarse velocity spectrum (default 32: a walker of 0.1 frame heights still
    /// spans 3 bands).
    pub coarse_bands: usize,
    /// Frame lag of the coarse velocity spectrum, seconds (default 0.2 s: long enough for a slow walker to
    /// move a few coarse columns, short enough that the torso looks the same).
    pub lag_s: f64,
    /// The coarse spectrum is also taken at this fraction of [`Self::lag_s`] (default 0.6: 3 frames to 5
    /// at 25 fps); when the candidates of the one lag hold no walker, those that peak at both lags are
    /// screened instead: a striped object (the slats of a hand-cart) correlates with itself at every whole
    /// number of stripe periods, a comb of false velocities that can take every candidate slot and sits
    /// elsewhere at another lag, while a real motion peaks at its velocity at both. (Not always: two lags'
    /// minimum can merge two walkers a couple of bins apart, so it is the fallback.) At 1 (or a lag of 1
    /// frame) only the one lag is used.
    #[serde(default = "default_alias_lag_fraction")]
    pub alias_lag_fraction: f64,
    /// Largest number of velocity candidates examined with Eq. 1 (default 6).
    pub max_candidates: usize,
    /// Candidates weaker than this fraction of the strongest spectrum peak are ignored (default 0.02: a
    /// distractor with 50 times the walker's edge energy still leaves the walker a candidate).
    pub candidate_min_ratio: f64,
    /// A coarse spectrum peak is a candidate when no bin within this many of it is higher (default 1: every
    /// local maximum: a wider radius hides a slower walker beside a brighter one moving the same way,
    /// `docs/method.md` 0.1); weaker spurious maxima are kept out by `candidate_min_ratio` and
    /// `max_candidates`.
    #[serde(default = "default_peak_radius_bins")]
    pub peak_radius_bins: usize,
    /// Grid points refining each candidate over ±2 coarse velocity bins (default 9, half a bin apart: the
    /// true peak of a candidate up to 2 bins off is bracketed; a best point at either end of the grid means no
    /// interior maximum, and the candidate is dropped).
    pub refine_grid: usize,
    /// How many times a candidate's grid may move half its width towards a best point at its end before
    /// the candidate is dropped for want of an interior maximum (default 2, so up to 4 bins from the
    /// coarse peak: in clutter a walker's coarse peak can lie almost 2 bins from its velocity, so the grid's
    /// best point falls on its end, `docs/method.md` 0.1).
    #[serde(default = "default_refine_extensions")]
    pub refine_extensions: usize,
    /// Golden-section steps after the grid, between the best grid point's neighbours (default 10: the
    /// bracket of one bin shrinks by 0.618^10 ≈ 1/120).
    pub refine_iterations: usize,
    /// Smallest template correlation (NCC) for a candidate to be taken as a walker (default 0.25; a walker's
    /// accumulation scores 0.4-0.8, a box or smear under 0.2).
    pub min_template_ncc: f64,
    /// Candidates whose template correlation is at least this fraction of the best one's count as
    /// walker-shaped (default 0.75); of those the tallest is the subject, the nearest person, so a smaller (more
    /// distant) or brighter figure at another speed is not picked.
    pub walker_like_fraction: f64,
    /// Tracking search reach either side of the predicted position, walker heights (default 0.03).
    pub track_reach: f64,
    /// Plausible step (half-stride) period range, seconds (default 0.35-0.8 s: cadence 75-170 steps/min,
    /// `docs/method.md` §1.3's 0.4-0.75 s widened).
    pub step_period_s: (f64, f64),
    /// Lowest periodicity (normalised autocorrelation at the step lag) accepted as a gait (default 0.1);
    /// below 0.3 a warning is given.
    pub min_periodicity: f64,
    /// Delay of the outer-leg-signal maximum after heel strike, fraction of the stride (default 0.05,
    /// `docs/method.md` §1.3: the legs are furthest apart just after heel strike).
    pub peak_after_heel_strike: f64,
    /// Outer-leg region of Fig. 3.
    pub leg_region: LegRegion,
    /// Eq. 3 amplitude when it is not fitted, walker heights (default 0.013 H, 2.2 cm at 1.7 m; `docs/method.md`
    /// §1.4 from Winter's Table A.1).
    pub dy_amplitude: f64,
    /// Fit Eq. 3's amplitude and phase offset to the tracked torso (default true); when false, or when the
    /// fit is implausible, the paper's offset and [`Self::dy_amplitude`] are used.
    pub fit_dy: bool,
    /// Body proportions for the templates (default Winter's).
    pub proportions: Proportions,
    /// The walker's shape in an accumulation: box, ellipses and template.
    pub shape: ShapeConfig,
}

fn default_refine_extensions() -> usize {
    2
}

fn default_alias_lag_fraction() -> f64 {
    0.6
}

fn default_peak_radius_bins() -> usize {
    1
}

impl Default for GlobalConfig {
    fn default() -> Self {
        Self {
            min_speed_heights_per_s: 0.25,
            max_speed_heights_per_s: 2.0,
            min_height_fraction: 0.1,
            coarse_height_px: 144,
            coarse_bands: 32,
            lag_s: 0.2,
            alias_lag_fraction: default_alias_lag_fraction(),
            max_candidates: 6,
            candidate_min_ratio: 0.02,
            peak_radius_bins: default_peak_radius_bins(),
            refine_grid: 9,
            refine_extensions: default_refine_extensions(),
            refine_iterations: 10,
            min_template_ncc: 0.25,
            walker_like_fraction: 0.75,
            track_reach: 0.03,
            step_period_s: (0.35, 0.8),
            min_periodicity: 0.1,
            peak_after_heel_strike: 0.05,
            leg_region: LegRegion::default(),
            dy_amplitude: 0.013,
            fit_dy: true,
            proportions: WINTER,
            shape: ShapeConfig::default(),
        }
    }
}

/// What became of a velocity candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateStatus {
    /// Measured and scored.
    Scored,
    /// The accumulation sharpness had no maximum inside its bracket (a sidelobe or slope of another peak).
    NoInteriorPeak,
    /// It refined to the velocity of a stronger candidate.
    Duplicate,
}

/// One examined velocity candidate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocityCandidate {
    /// Outcome.
    pub status: CandidateStatus,
    /// Refined velocity, px/frame.
    pub velocity_px_per_frame: f64,
    /// Coarse spectrum peak, relative to the strongest (1 = strongest).
    pub relative_strength: f64,
    /// Shape-template correlation (NCC) of its accumulation.
    pub template_ncc: f64,
    /// Height of its box in the accumulation, px.
    pub height_px: f64,
    /// Its speed in statures per second lies in the configured range.
    pub plausible_speed: bool,
    /// This candidate was taken as the walker.
    pub chosen: bool,
}

/// Vertical oscillation, Eq. 3: `dy_t = amplitude_px · sin(2(ωt + φ_h) + offset_rad)` (y down).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerticalOscillation {
    /// `A_y`, px.
    pub amplitude_px: f64,
    /// `ψ`, rad (the paper's value is `π/4`, from `+π/8` inside `sin 2(·)`).
    pub offset_rad: f64,
    /// Fitted to the tracked torso (true) or the default model (false).
    pub fitted: bool,
}

/// Gait period and phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitPhase {
    /// Stride (gait cycle) period, frames: twice the step period.
    pub period_frames: f64,
    /// Step period (half a stride), frames: the period of the outer-leg signal.
    pub step_period_frames: f64,
    /// Time (frames) of the first heel strike at or after the first in-view frame. Which leg strikes there is
    /// not known (half-cycle ambiguity, settled by the gait model); the next one, a step later, is the other
    /// leg's.
    pub heel_strike_frame: f64,
    /// All heel strikes inside the sequence, frames, alternating legs (which leg first is unknown).
    pub heel_strikes_frames: Vec<f64>,
    /// Starting phase `φ_h` of Eqs. 2-3, rad, with `ωt + φ_h = 0` at `heel_strike_frame`; the other leg's is
    /// `φ_h + π`.
    pub phase_rad: f64,
    /// Normalised autocorrelation of the outer-leg signal at the step lag (1 = perfectly periodic).
    pub periodicity: f64,
}

/// Head and torso ellipses in the second (oscillation-corrected) accumulation, i.e. at `reference_frame`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyEllipses {
    /// Head.
    pub head: Ellipse,
    /// Torso (shoulders to hips).
    pub torso: Ellipse,
}

/// The walker in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GlobalFrame {
    /// Frame index.
    pub index: usize,
    /// Pelvis (hip centre) estimate: body axis x, Winter's hip height 0.53 H above the floor plus `dy`.
    pub pelvis_px: Px,
    /// Bounding box `[x0, y0, x1, y1]` of the averaged body (legs at full spread) in this frame.
    pub bbox_px: [f64; 4],
    /// Vertical oscillation (Eq. 3), px, down positive.
    pub dy_px: f64,
    /// The bounding box lies inside the frame.
    pub in_view: bool,
    /// Tracked head-and-torso x offset from the constant-velocity line, px, when the frame was tracked.
    pub track_residual_px: Option<f64>,
}

/// Diagnostics of the estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GlobalQuality {
    /// Every velocity candidate examined, strongest spectrum peak first.
    pub candidates: Vec<VelocityCandidate>,
    /// Template NCC of the chosen walker.
    pub template_ncc: f64,
    /// Frames used in the velocity line fit.
    pub tracked_frames: usize,
    /// RMS residual of the velocity line fit, px.
    pub track_rms_px: f64,
    /// Downsampling factor of the coarse search.
    pub coarse_factor: usize,
}

/// Something to know about the result that did not stop it.
#[derive(Clone, Debug, PartialEq, Error, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GlobalWarning {
    /// The walker is fully in view in only part of the sequence.
    #[error("the walker is fully in view only in frames {first}..={last} of 0..{frames}; the other frames are partial or empty")]
    PartlyInView {
        /// First in-view frame.
        first: usize,
        /// Last in-view frame.
        last: usize,
        /// Frames in the sequence.
        frames: usize,
    },
    /// A stronger motion at another velocity did not look like a walker.
    #[error("a stronger motion at {velocity_px_per_frame:.2} px/frame ({relative_strength:.1}x the walker's) was rejected: template correlation {template_ncc:.2}")]
    DistractorRejected {
        /// Its velocity.
        velocity_px_per_frame: f64,
        /// Its spectrum strength over the walker's.
        relative_strength: f64,
        /// Its template correlation.
        template_ncc: f64,
    },
    /// The gait signal is only weakly periodic.
    #[error("weak gait periodicity {periodicity:.2} (below 0.3): the period may be off")]
    WeakPeriodicity {
        /// Autocorrelation at the step lag.
        periodicity: f64,
    },
    /// Eq. 3 was not fitted; the default model was used.
    #[error("vertical oscillation not fitted ({reason}); using A_y = {amplitude_px:.2} px and the paper's phase")]
    DefaultOscillation {
        /// Why.
        reason: String,
        /// Amplitude used, px.
        amplitude_px: f64,
    },
    /// Few frames could be tracked, so the velocity rests on the accumulation alone.
    #[error("only {tracked} of {frames} frames could be tracked; velocity from the accumulation sharpness")]
    FewTrackedFrames {
        /// Frames tracked.
        tracked: usize,
        /// Frames in the sequence.
        frames: usize,
    },
}

/// The walker's global motion (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GlobalMotion {
    /// Frames in the sequence.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// +1 when walking towards +x (left to right), -1 otherwise.
    pub direction: Direction,
    /// Image velocity, px/frame, signed (+ towards +x).
    pub velocity_px_per_frame: f64,
    /// Stature in the image, px (top of head to floor).
    pub height_px: f64,
    /// Floor (bottom of the feet) y, px.
    pub floor_y_px: f64,
    /// Frame the accumulations are aligned to (the middle of the walker's time in view).
    pub reference_frame: f64,
    /// Pelvis at frame 0 (extrapolated if the walker is not yet in view).
    pub start_px: Px,
    /// Pelvis at `reference_frame`.
    pub mid_px: Px,
    /// Gait period and heel-strike timing.
    pub gait: GaitPhase,
    /// Vertical oscillation model (Eq. 3).
    pub oscillation: VerticalOscillation,
    /// Head and torso ellipses at `reference_frame`.
    pub body: BodyEllipses,
    /// First and last frame of the longest run in which the walker is fully in view.
    pub in_view: (usize, usize),
    /// Per-frame position, box and oscillation, every frame, ascending.
    pub per_frame: Vec<GlobalFrame>,
    /// Diagnostics.
    pub quality: GlobalQuality,
    /// Warnings.
    pub warnings: Vec<GlobalWarning>,
}

impl GlobalMotion {
    /// Frames in which the walker is fully in view.
    pub fn frames_in_view(&self) -> impl Iterator<Item = usize> + '_ {
        self.per_frame.iter().filter(|f| f.in_view).map(|f| f.index)
    }
}

/// Why no global motion could be estimated.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum GlobalError {
    /// No frames.
    #[error("no frames")]
    Empty,
    /// A frame rate that is not positive.
    #[error("invalid frame rate {0}: it must be a positive number of frames per second")]
    BadFps(f64),
    /// A setting out of range.
    #[error("invalid global-motion setting `{name}` = {value}: {reason}")]
    BadConfig {
        /// Field.
        name: &'static str,
        /// Value.
        value: f64,
        /// What is allowed.
        reason: &'static str,
    },
    /// Too few frames for any motion estimate.
    #[error("{frames} frames is too short: the velocity search needs at least {needed} (the lag of {lag} frames plus 2)")]
    TooFewFrames {
        /// Frames given.
        frames: usize,
        /// Frames needed.
        needed: usize,
        /// Lag used.
        lag: usize,
    },
    /// (Almost) no moving edges.
    #[error("no moving walker: the strongest frame has {max_frame_energy} units of moving-edge strength, below {min_energy} (a 2-grey-level edge one frame height long)")]
    NoMotion {
        /// Largest per-frame sum of `E_t`.
        max_frame_energy: u64,
        /// Threshold.
        min_energy: u64,
    },
    /// Motion, but nothing that looks like a walker.
    #[error("no moving walker: {candidates} moving objects examined, best shape-template correlation {best_ncc:.2} (at {best_velocity:.2} px/frame, {best_height_px:.0} px tall), {}\n\nhint: gaitcap captures a person walking across a side-on view; a person walking towards or away from the camera, or a moving object that is not a person, is not captured", rejection(*.best_ncc, *.min_ncc, *.best_plausible))]
    NoWalker {
        /// Candidates examined.
        candidates: usize,
        /// Best template NCC.
        best_ncc: f64,
        /// Its velocity.
        best_velocity: f64,
        /// Its height in the accumulation, px.
        best_height_px: f64,
        /// Its speed is plausible for its height.
        best_plausible: bool,
        /// Threshold.
        min_ncc: f64,
    },
    /// The walker is never fully in view.
    #[error("the walker (at {velocity:.2} px/frame, {height_px:.0} px tall) is never fully in view in the {frames} frames")]
    NeverInView {
        /// Velocity.
        velocity: f64,
        /// Height.
        height_px: f64,
        /// Frames.
        frames: usize,
    },
    /// Too few in-view frames to measure the gait period.
    #[error("the walker is fully in view for only {in_view} frames ({first}..={last}); measuring the gait period needs at least {needed} (two of the shortest steps, {min_step_s} s each, at {fps} fps)")]
    TooFewInView {
        /// In-view frames.
        in_view: usize,
        /// First.
        first: usize,
        /// Last.
        last: usize,
        /// Needed.
        needed: usize,
        /// Shortest step, s.
        min_step_s: f64,
        /// Frame rate.
        fps: f64,
    },
    /// No gait periodicity.
    #[error("no gait period: the outer-leg signal over frames {first}..={last} has periodicity {periodicity:.2} (need {min:.2}) for steps of {min_step:.1}-{max_step:.1} frames")]
    NoPeriod {
        /// First frame.
        first: usize,
        /// Last frame.
        last: usize,
        /// Best autocorrelation.
        periodicity: f64,
        /// Threshold.
        min: f64,
        /// Step range, frames.
        min_step: f64,
        /// Step range, frames.
        max_step: f64,
    },
    /// In view for less than one gait cycle.
    #[error("the walker is fully in view for {in_view} frames, less than one gait cycle of {period:.1} frames")]
    ShorterThanCycle {
        /// In-view frames.
        in_view: usize,
        /// Gait period, frames.
        period: f64,
    },
}

/// The first of `settings` (name, value) that is not a positive finite number, as an error.
pub(crate) fn check_positive(settings: &[(&'static str, f64)]) -> Result<(), GlobalError> {
    for &(name, value) in settings {
        if !(value.is_finite() && value > 0.0) {
            return Err(GlobalError::BadConfig {
                name,
                value,
                reason: "it must be a positive number",
            });
        }
    }
    Ok(())
}

/// Why the best-shaped candidate of a [`GlobalError::NoWalker`] was not taken, stated once and true.
fn rejection(ncc: f64, min_ncc: f64, plausible: bool) -> String {
    match (ncc < min_ncc, plausible) {
        (true, true) => format!("below the {min_ncc:.2} a walker needs"),
        (true, false) => format!(
            "below the {min_ncc:.2} a walker needs, and at a speed no walker of its height walks"
        ),
        (false, _) => format!(
            "enough for a walker ({min_ncc:.2}), but at a speed no walker of its height walks"
        ),
    }
}

pub(crate) fn check_config(c: &GlobalConfig) -> Result<(), GlobalError> {
    let positive = [
        ("min_speed_heights_per_s", c.min_speed_heights_per_s),
        ("max_speed_heights_per_s", c.max_speed_heights_per_s),
        ("min_height_fraction", c.min_height_fraction),
        ("lag_s", c.lag_s),
        ("alias_lag_fraction", c.alias_lag_fraction),
        ("track_reach", c.track_reach),
        ("step_period_s.0", c.step_period_s.0),
        ("step_period_s.1", c.step_period_s.1),
        ("leg_region.outer", c.leg_region.outer),
    ];
    check_positive(&positive)?;
    if c.max_speed_heights_per_s <= c.min_speed_heights_per_s {
        return Err(GlobalError::BadConfig {
            name: "max_speed_heights_per_s",
            value: c.max_speed_heights_per_s,
            reason: "it must exceed min_speed_heights_per_s",
        });
    }
    if c.step_period_s.1 <= c.step_period_s.0 {
        return Err(GlobalError::BadConfig {
            name: "step_period_s.1",
            value: c.step_period_s.1,
            reason: "it must exceed step_period_s.0",
        });
    }
    if c.coarse_height_px == 0 || c.coarse_bands == 0 || c.max_candidates == 0 {
        return Err(GlobalError::BadConfig {
            name: "coarse_height_px/coarse_bands/max_candidates",
            value: 0.0,
            reason: "they must be at least 1",
        });
    }
    c.shape.check()
}

/// Per-frame x shifts `a + u (t − t_ref)` and y shifts, as accumulation items, with the frames' row spans
/// (`spans[t]`, see [`accumulate::row_spans`]).
fn shifted<'a, T>(
    frames: &'a [Plane<T>],
    spans: &'a [Vec<Span>],
    u: f64,
    a: f64,
    t_ref: f64,
    scale: f64,
    dy: Option<&[f64]>,
) -> Vec<Shifted<'a, T>> {
    frames
        .iter()
        .enumerate()
        .map(|(t, plane)| Shifted {
            plane,
            dx: ((a + u * (t as f64 - t_ref)) / scale) as f32,
            dy: dy.map_or(0.0, |d| (d[t] / scale) as f32),
            spans: spans.get(t).map(Vec::as_slice),
        })
        .collect()
}

fn scaled(mut p: Plane<f32>, by: f32) -> Plane<f32> {
    p.as_mut_slice().iter_mut().for_each(|v| *v *= by);
    p
}

/// Estimates the walker's global motion from the moving edges (see the module docs).
///
/// # Errors
/// [`GlobalError`]: empty or too short input, no moving walker, a walker never (or too briefly) fully in view,
/// no gait periodicity, or fewer in-view frames than one gait cycle. Every message carries the numbers.
pub fn estimate(edges: &MotionEdges, config: &GlobalConfig) -> Result<GlobalMotion, GlobalError> {
    check_config(config)?;
    let frames = &edges.strength;
    let n = frames.len();
    let first = frames.first().ok_or(GlobalError::Empty)?;
    let fps = edges.info.fps;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(GlobalError::BadFps(fps));
    }
    let lag = ((config.lag_s * fps).round() as usize).max(1);
    if n < lag + 2 {
        return Err(GlobalError::TooFewFrames {
            frames: n,
            needed: lag + 2,
            lag,
        });
    }
    check_motion(frames, first.height())?;
    let mut warnings = Vec::new();
    // 1-2. Velocity candidates, screened by Eq. 1 and the shape template.
    let screened = screen::screen(frames, fps, lag, config, &mut warnings)?;
    let t_ref = screened.walker().t_ref;
    // 3. Full-resolution accumulation, head-and-torso template, tracking, velocity line.
    let tracked = track::track_walker(frames, &screened, config, &mut warnings)?;
    // 4. Frames in view, from the averaged body's box moved along the line.
    let view = phase::in_view(frames, &tracked, t_ref, &mut warnings)?;
    // 5. Period and phase from the outer-leg signal (Fig. 3).
    let gait = phase::gait_phase(
        frames,
        fps,
        config,
        (&screened, &tracked, &view),
        &mut warnings,
    )?;
    // 6. Vertical oscillation (Eq. 3), fitted to the tracked torso heights when plausible.
    let (oscillation, dy) =
        oscillation::vertical(config, (&tracked, &view, &gait), t_ref, n, &mut warnings);
    Ok(finish(
        frames,
        fps,
        config,
        Steps {
            screened,
            tracked,
            view,
            gait,
            oscillation,
            dy,
        },
        warnings,
    ))
}

/// Fails when no frame holds enough moving edges for a walker (at least two grey levels per image row).
fn check_motion(frames: &[Plane<u8>], h: usize) -> Result<(), GlobalError> {
    let max_frame_energy = frames
        .par_iter()
        .map(|f| {
            // Rows summed in u32 (at most 8192 * 255, no overflow), which vectorises; frames in u64.
            f.rows()
                .map(|r| u64::from(r.iter().map(|&v| u32::from(v)).sum::<u32>()))
                .sum::<u64>()
        })
        .max()
        .unwrap_or(0);
    let min_energy = 2 * h as u64;
    if max_frame_energy < min_energy {
        return Err(GlobalError::NoMotion {
            max_frame_energy,
            min_energy,
        });
    }
    Ok(())
}

/// The results of steps 1-6, for the last.
struct Steps {
    screened: screen::Screened,
    tracked: track::Tracked,
    view: phase::InView,
    gait: phase::Phase,
    oscillation: VerticalOscillation,
    dy: Vec<f64>,
}

/// Step 7: a second accumulation with `dy`; the head top and ellipses from it, the floor from the first (the
/// feet do not oscillate with the torso); then the per-frame records.
fn finish(
    frames: &[Plane<u8>],
    fps: f64,
    config: &GlobalConfig,
    s: Steps,
    warnings: Vec<GlobalWarning>,
) -> GlobalMotion {
    let (n, w, h) = (frames.len(), frames[0].width(), frames[0].height());
    let p = &config.proportions;
    let Steps {
        screened,
        tracked,
        view,
        gait,
        oscillation,
        dy,
    } = s;
    let walker = screened.walker();
    let t_ref = walker.t_ref;
    let (a, u, b1) = (tracked.a, tracked.u, tracked.body);
    let x_at = |t: f64| tracked.x_at(t, t_ref);
    let sc = &config.shape;
    let acc2 = remove_row_background(
        &scaled(
            accumulate(
                &shifted(frames, &tracked.spans, u, a, t_ref, 1.0, Some(&dy)),
                w,
                h,
            ),
            1.0 / n as f32,
        ),
        sc.row_background_quantile,
    );
    let b2 = measure_body(&acc2, b1.centre_x, &sc.body).unwrap_or(b1);
    let body_box = BodyBox {
        top: b2.top,
        centre_x: b2.centre_x,
        ..b1
    };
    let height_px = body_box.height();
    let head = fit_ellipse(
        &acc2,
        &shape::head_search(&body_box, p, &sc.head),
        &sc.ellipse,
    );
    let torso = fit_ellipse(
        &acc2,
        &shape::torso_search(&body_box, p, &sc.torso),
        &sc.ellipse,
    );

    let hip_y = body_box.bottom - p.hip_height * height_px;
    let pelvis = |t: f64, dyt: f64| [body_box.centre_x + x_at(t), hip_y + dyt];
    let track_res: std::collections::HashMap<usize, f64> = tracked
        .used
        .iter()
        .map(|tr| (tr.t, tr.x - x_at(tr.t as f64)))
        .collect();
    let per_frame = (0..n)
        .map(|t| {
            let dx = x_at(t as f64);
            GlobalFrame {
                index: t,
                pelvis_px: pelvis(t as f64, dy[t]),
                bbox_px: [
                    b1.left + dx,
                    body_box.top + dy[t],
                    b1.right + dx,
                    body_box.bottom,
                ],
                dy_px: dy[t],
                in_view: view.flags[t],
                track_residual_px: track_res.get(&t).copied(),
            }
        })
        .collect();
    let mid_dy = oscillation.at(TAU / gait.period, gait.phase_rad, t_ref);
    let template_ncc = walker.cand.template_ncc;
    GlobalMotion {
        frames: n,
        fps,
        direction: Direction::of_velocity(u),
        velocity_px_per_frame: u,
        height_px,
        floor_y_px: body_box.bottom,
        reference_frame: t_ref,
        start_px: pelvis(0.0, dy[0]),
        mid_px: pelvis(t_ref, mid_dy),
        gait: GaitPhase {
            period_frames: gait.period,
            step_period_frames: gait.step.frames,
            heel_strike_frame: gait.heel_strike,
            heel_strikes_frames: gait.heel_strikes,
            phase_rad: gait.phase_rad,
            periodicity: gait.step.periodicity,
        },
        oscillation,
        body: BodyEllipses { head, torso },
        in_view: (view.first, view.last),
        per_frame,
        quality: GlobalQuality {
            template_ncc,
            candidates: screened.evals.into_iter().map(|e| e.cand).collect(),
            tracked_frames: tracked.used.len(),
            track_rms_px: tracked.rms,
            coarse_factor: screened.factor,
        },
        warnings,
    }
}

/// Middle of the frames in which an object at `x0 + u t` is inside `0..width`, clamped to the sequence.
fn reference_frame(x0: f64, u: f64, width: usize, n: usize) -> f64 {
    let last = (n - 1) as f64;
    if u.abs() < 1e-9 {
        return (last / 2.0).round();
    }
    let ta = (0.0 - x0) / u;
    let tb = (width as f64 - x0) / u;
    let (lo, hi) = (ta.min(tb).max(0.0), ta.max(tb).min(last));
    if hi < lo {
        return (last / 2.0).round();
    }
    (0.5 * (lo + hi)).round()
}

/// Golden-section steps each velocity candidate gets before the walker is chosen (the bracket shrinks to
/// 0.15 of its width, a few hundredths of a coarse bin: plenty to tell candidates apart and to score their
/// shape); the chosen candidate then runs the rest of [`GlobalConfig::refine_iterations`].
const SCREENING_ITERATIONS: usize = 4;

/// Benchmark entry point: best of `runs` timings of [`estimate`] on `edges`.
///
/// # Errors
/// As [`estimate`].
pub fn benchmark(
    edges: &MotionEdges,
    config: &GlobalConfig,
    runs: usize,
) -> Result<Throughput, GlobalError> {
    Throughput::measure(edges.len(), runs, || estimate(edges, config).map(drop))
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod rejection_tests {
    use super::GlobalError;

    fn no_walker(best_ncc: f64, best_plausible: bool) -> String {
        GlobalError::NoWalker {
            candidates: 6,
            best_ncc,
            best_velocity: -10.3,
            best_height_px: 120.0,
            best_plausible,
            min_ncc: 0.25,
        }
        .to_string()
    }

    #[test]
    fn the_no_walker_message_gives_the_true_reason() {
        let m = no_walker(0.28, false);
        assert!(!m.contains("below"), "{m}");
        assert!(m.contains("0.28 (at -10.30 px/frame, 120 px tall), enough for a walker (0.25), but at a speed no walker of its height walks"), "{m}");
        let m = no_walker(0.11, true);
        assert!(
            m.contains("0.11 (at -10.30 px/frame, 120 px tall), below the 0.25 a walker needs\n"),
            "{m}"
        );
        assert!(no_walker(0.11, false).contains("below the 0.25 a walker needs, and at a speed"));
    }
}
