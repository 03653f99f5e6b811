//! Steps 4 and 5 of global motion: the frames where the walker is fully in view, and the gait period and
//! phase from the outer-leg signal (Fig. 3).
//!
//! **In:** the moving edges, the screened candidates ([`Screened`]), the tracked walker ([`Tracked`]) and the
//! [`GlobalConfig`]. **Out:** [`InView`] (per-frame flags and the longest run) and [`Phase`]: the step period
//! and its periodicity, the stride period (two steps), the heel-strike frame and phase `φ_h`, and every heel
//! strike. The outer-leg-region edge fraction has the step period; its maxima mark heel strike +
//! [`GlobalConfig::peak_after_heel_strike`] of the stride (`docs/method.md` §1.3).

use std::f64::consts::TAU;

use rayon::prelude::*;

use super::screen::{Eval, Screened};
use super::track::Tracked;
use super::{
    step_period_masked, CandidateStatus, GlobalConfig, GlobalError, GlobalWarning, LegRegion,
    PeriodIssue, StepPeriod,
};
use crate::body::WINTER;
use crate::io::plane::Plane;

/// Below this periodicity the autocorrelation peak is barely above the noise of a 2-3 step signal.
const WEAK_PERIODICITY: f64 = 0.3;

/// Frames whose leg-region edge energy exceeds this multiple of the median are taken to hold another moving
/// object and are left out of the period search: the walker's own energy peaks at 1.07-1.29 times its median
/// on the synthetic sequences, with or without a distractor behind; a bigger burst is something else crossing
/// the feet.
const ENERGY_BURST: f64 = 1.35;

/// Where the walker is fully in view.
pub(super) struct InView {
    /// Per frame: the averaged body's box, moved along the velocity line, lies inside the frame.
    pub flags: Vec<bool>,
    /// The longest run of in-view frames, inclusive.
    pub first: usize,
    /// Its last frame.
    pub last: usize,
}

impl InView {
    /// Frames in the run.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
    }
}

/// The gait period and phase.
pub(super) struct Phase {
    /// The step period found.
    pub step: StepPeriod,
    /// Stride period (two steps), frames.
    pub period: f64,
    /// A heel strike, frames (within the first step of the run).
    pub heel_strike: f64,
    /// Phase `φ_h` of the gait cycle at frame 0, radians.
    pub phase_rad: f64,
    /// Every heel strike in the sequence, frames.
    pub heel_strikes: Vec<f64>,
}

/// Step 4: the frames in which the averaged body's box, moved along the velocity line, is inside the frame.
///
/// # Errors
/// [`GlobalError::NeverInView`] when there are none.
pub(super) fn in_view(
    frames: &[Plane<u8>],
    tracked: &Tracked,
    t_ref: f64,
    warnings: &mut Vec<GlobalWarning>,
) -> Result<InView, GlobalError> {
    let (n, w, h) = (frames.len(), frames[0].width(), frames[0].height());
    let b1 = &tracked.body;
    let flags: Vec<bool> = (0..n)
        .map(|t| {
            let dx = tracked.x_at(t as f64, t_ref);
            b1.left + dx >= 0.0
                && b1.right + dx <= (w - 1) as f64
                && b1.top >= 0.0
                && b1.bottom <= (h - 1) as f64
        })
        .collect();
    let (first, last) = longest_run(&flags).ok_or(GlobalError::NeverInView {
        velocity: tracked.u,
        height_px: b1.height(),
        frames: n,
    })?;
    if last - first + 1 < n {
        warnings.push(GlobalWarning::PartlyInView {
            first,
            last,
            frames: n,
        });
    }
    Ok(InView { flags, first, last })
}

/// Step 5: the step period of the outer-leg signal over the in-view frames, and the gait phase from it.
///
/// # Errors
/// [`GlobalError::TooFewInView`], [`GlobalError::NoPeriod`] or [`GlobalError::ShorterThanCycle`].
pub(super) fn gait_phase(
    frames: &[Plane<u8>],
    fps: f64,
    config: &GlobalConfig,
    (screened, tracked, view): (&Screened, &Tracked, &InView),
    warnings: &mut Vec<GlobalWarning>,
) -> Result<Phase, GlobalError> {
    let n = frames.len();
    let (f0, f1, run) = (view.first, view.last, view.len());
    let t_ref = screened.walker().t_ref;
    let (b1, hh) = (&tracked.body, tracked.body.height());
    let lr = &config.leg_region;
    let (signal, energy): (Vec<f64>, Vec<f64>) = (f0..=f1)
        .into_par_iter()
        .map(|t| {
            let cx = b1.centre_x + tracked.x_at(t as f64, t_ref);
            leg_fraction(&frames[t], cx, b1.bottom, hh, lr)
        })
        .unzip();
    let (min_step, max_step) = (config.step_period_s.0 * fps, config.step_period_s.1 * fps);
    let too_few = |needed: usize| GlobalError::TooFewInView {
        in_view: run,
        first: f0,
        last: f1,
        needed,
        min_step_s: config.step_period_s.0,
        fps,
    };
    let needed = (2.0 * min_step).ceil() as usize + 2;
    if run < needed {
        return Err(too_few(needed));
    }
    let no_period = |periodicity: f64| GlobalError::NoPeriod {
        first: f0,
        last: f1,
        periodicity,
        min: config.min_periodicity,
        min_step,
        max_step,
    };
    let valid = valid_frames(screened, tracked, view, &energy, lr);
    // Where the feet band is weakly periodic (grass, shadows and clutter at the feet outdoors), try the taller
    // band up to the knees as the paper does and keep whichever is more periodic.
    let feet = step_period_masked(&signal, &valid, f0, (min_step, max_step));
    let weak = feet
        .as_ref()
        .map_or(true, |s| s.periodicity < WEAK_PERIODICITY);
    let feet = if weak {
        let tall = LegRegion {
            top: WINTER.knee_height,
            ..*lr
        };
        let knee_signal: Vec<f64> = (f0..=f1)
            .into_par_iter()
            .map(|t| {
                leg_fraction(
                    &frames[t],
                    b1.centre_x + tracked.x_at(t as f64, t_ref),
                    b1.bottom,
                    hh,
                    &tall,
                )
                .0
            })
            .collect();
        match (
            feet,
            step_period_masked(&knee_signal, &valid, f0, (min_step, max_step)),
        ) {
            (Ok(a), Ok(b)) => Ok(if b.periodicity > a.periodicity { b } else { a }),
            (Err(_), Ok(b)) => Ok(b),
            (a, Err(_)) => a,
        }
    } else {
        feet
    };
    let step = match feet {
        Ok(s) => s,
        Err(PeriodIssue::NoPeak { best }) => return Err(no_period(best)),
        Err(PeriodIssue::TooShort { needed, .. }) => return Err(too_few(needed)),
    };
    if step.periodicity < config.min_periodicity {
        return Err(no_period(step.periodicity));
    }
    if step.periodicity < WEAK_PERIODICITY {
        warnings.push(GlobalWarning::WeakPeriodicity {
            periodicity: step.periodicity,
        });
    }
    phase_of(step, config, (f0, run, n))
}

/// The stride period, heel strikes and phase of a step period found on the in-view run.
fn phase_of(
    step: StepPeriod,
    config: &GlobalConfig,
    (f0, run, n): (usize, usize, usize),
) -> Result<Phase, GlobalError> {
    let period = 2.0 * step.frames;
    if (run as f64) < period {
        return Err(GlobalError::ShorterThanCycle {
            in_view: run,
            period,
        });
    }
    let mut hs = step.peak_time - config.peak_after_heel_strike * period;
    hs = f0 as f64 + (hs - f0 as f64).rem_euclid(step.frames);
    let omega = TAU / period;
    let phase_rad = (-omega * hs).rem_euclid(TAU);
    let first_hs = hs - step.frames * (hs / step.frames).floor();
    let heel_strikes: Vec<f64> = (0..)
        .map(|k| first_hs + f64::from(k) * step.frames)
        .take_while(|&t| t <= (n - 1) as f64)
        .collect();
    Ok(Phase {
        step,
        period,
        heel_strike: hs,
        phase_rad,
        heel_strikes,
    })
}

/// The in-view frames the period search may use: those where no other moving object (a rejected velocity
/// candidate, or a burst of edge energy) crosses the walker's leg region, unless that leaves too few.
fn valid_frames(
    screened: &Screened,
    tracked: &Tracked,
    view: &InView,
    energy: &[f64],
    lr: &LegRegion,
) -> Vec<bool> {
    let (f0, f1) = (view.first, view.last);
    let walker = screened.walker();
    let (b1, hh) = (&tracked.body, tracked.body.height());
    // Frames where another moving object (a rejected velocity candidate) crosses the walker's leg region
    // are left out of the period search: its edges would add a transient that is not the walker's gait.
    let others: Vec<&Eval> = screened
        .evals
        .iter()
        .enumerate()
        .filter(|(i, e)| {
            *i != screened.chosen
                && e.cand.status == CandidateStatus::Scored
                && e.cand.height_px > 0.0
        })
        .map(|(_, e)| e)
        .collect();
    // A moving object that was not separated as a candidate shows as a burst of edge energy in the region:
    // the walker's own leg edges vary by far less than this over a step.
    let mut sorted = energy.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median_energy = sorted[sorted.len() / 2];
    let valid: Vec<bool> = (f0..=f1)
        .map(|t| {
            let cx = b1.centre_x + tracked.x_at(t as f64, walker.t_ref);
            energy[t - f0] <= ENERGY_BURST * median_energy
                && others.iter().all(|e| {
                    let ox = e.centre_x + e.cand.velocity_px_per_frame * (t as f64 - e.t_ref);
                    // Half widths: the leg region, and the other object's spread legs (0.35 of its height).
                    (ox - cx).abs() > lr.outer * hh + 0.35 * e.cand.height_px
                })
        })
        .collect();
    // Keep the mask only if enough of the signal survives for two shortest steps' worth of pairs.
    if valid.iter().filter(|&&v| v).count() as f64 >= 0.6 * valid.len() as f64 {
        valid
    } else {
        vec![true; valid.len()]
    }
}

/// Longest run of `true`, as inclusive `(first, last)`.
pub(super) fn longest_run(flags: &[bool]) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for (i, &f) in flags.iter().chain(std::iter::once(&false)).enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| i - s > b - a + 1) {
                    best = Some((s, i - 1));
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// Outer / (inner + outer) edge strength of the lower legs about the body axis `cx` (Fig. 3), and the total.
fn leg_fraction(e: &Plane<u8>, cx: f64, floor: f64, h: f64, r: &LegRegion) -> (f64, f64) {
    let (w, hgt) = (e.width() as f64, e.height());
    let y0 = (floor - r.top * h).max(0.0) as usize;
    let y1 = ((floor + 0.02 * h).ceil() as usize).min(hgt);
    let col = |d: f64| (cx + d).clamp(0.0, w) as usize;
    let (o0, i0, i1, o1) = (
        col(-r.outer * h),
        col(-r.inner * h),
        col(r.inner * h),
        col(r.outer * h),
    );
    let (mut inner, mut outer) = (0u64, 0u64);
    for y in y0..y1 {
        let row = e.row(y);
        let sum = |a: usize, b: usize| row[a..b].iter().map(|&v| u64::from(v)).sum::<u64>();
        inner += sum(i0, i1);
        outer += sum(o0, i0) + sum(i1, o1);
    }
    let total = (inner + outer) as f64;
    if inner + outer == 0 {
        (0.0, 0.0)
    } else {
        (outer as f64 / total, total)
    }
}
