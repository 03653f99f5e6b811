//! Steps 1 and 2 of global motion: the coarse velocity candidates and their screening by Eq. 1.
//!
//! **In:** the moving edges `E_t` and the [`GlobalConfig`]. **Out:** [`Screened`]: every candidate's
//! [`VelocityCandidate`] record, which one is the walker (its velocity refined to the full number of
//! golden-section steps), and the coarse downsampling factor.
//!
//! Each candidate's velocity is refined on the sharpness `Σ A_u²` of the accumulation of downsampled edge maps
//! (Eq. 1, `dy_t = 0`); then the walker's box and height are measured in `A_u`, and `A_u` is correlated with a
//! shape template of Winter's proportions scaled to that height. The walker is the tallest candidate whose
//! template correlation is close to the best and whose speed is plausible for its size.

use rayon::prelude::*;

use super::velocity::{
    self, alias_free_spectrum, coarse_candidates, lag_spectrum, Coarse, Projections,
};
use super::{
    accumulate, downsample, measure_body, remove_row_background, row_spans, scaled, shifted,
    template_score, CandidateStatus, GlobalConfig, GlobalError, GlobalWarning, Span,
    VelocityCandidate, SCREENING_ITERATIONS,
};
use crate::io::plane::Plane;

/// One screened candidate.
pub(super) struct Eval {
    /// Its record.
    pub cand: VelocityCandidate,
    /// The reference frame of its accumulation (the middle of its frames in the image).
    pub t_ref: f64,
    /// Its body axis x at the reference frame, full-resolution pixels.
    pub centre_x: f64,
}

/// The screened candidates and the walker among them.
pub(super) struct Screened {
    /// Every candidate, strongest coarse peak first.
    pub evals: Vec<Eval>,
    /// Index of the walker in [`Self::evals`].
    pub chosen: usize,
    /// Downsampling factor of the coarse search.
    pub factor: usize,
}

impl Screened {
    /// The walker's candidate.
    pub fn walker(&self) -> &Eval {
        &self.evals[self.chosen]
    }
}

/// What the screening of every candidate shares.
struct Coarsened<'a> {
    config: &'a GlobalConfig,
    coarse: Vec<Coarse>,
    /// The candidates that peak at two lags (`alias_free_spectrum`), tried when `coarse` holds no walker;
    /// empty when there is no shorter lag.
    alias_free: Vec<Coarse>,
    proj: Projections,
    down: Vec<Plane<f32>>,
    down_spans: Vec<Vec<Span>>,
    factor: usize,
    lag: usize,
    fps: f64,
    /// Full-resolution frame size and count.
    size: (usize, usize),
    n: usize,
}

/// Finds the velocity candidates and picks the walker among them; warns of stronger motions rejected.
///
/// # Errors
/// [`GlobalError::NoWalker`] when no candidate looks like a walker.
pub(super) fn screen(
    frames: &[Plane<u8>],
    fps: f64,
    lag: usize,
    config: &GlobalConfig,
    warnings: &mut Vec<GlobalWarning>,
) -> Result<Screened, GlobalError> {
    let mut c = coarsen(frames, fps, lag, config);
    // The candidates' refinements are independent: run them side by side. Telling candidates apart and
    // scoring their shape needs only a few golden-section steps; the chosen one gets the rest below.
    let screening = config.refine_iterations.min(SCREENING_ITERATIONS);
    let found = screen_all(&c, screening);
    if found.2.is_some() || c.alias_free.is_empty() {
        return pick(&c, found, screening, warnings);
    }
    // No walker among the one-lag candidates: a periodic object's comb of false velocities may have taken
    // every slot (`GlobalConfig::alias_lag_fraction`); the candidates that peak at both lags get their turn.
    drop(found);
    c.coarse = std::mem::take(&mut c.alias_free);
    let found = screen_all(&c, screening);
    pick(&c, found, screening, warnings)
}

/// Every candidate screened: each grid stays where the coarse peak put it; only when that leaves no walker
/// are the grids let move towards a best point at their end (`GlobalConfig::refine_extensions`), so a coarse
/// peak a little off the walker's velocity does not lose the walker, and nothing else changes.
fn screen_all<'a>(
    c: &'a Coarsened<'_>,
    screening: usize,
) -> (Searches<'a>, Vec<Eval>, Option<usize>) {
    let (mut searches, mut evals, mut chosen) = screen_with(c, screening, 0);
    if chosen.is_none() && c.config.refine_extensions > 0 {
        (searches, evals, chosen) = screen_with(c, screening, c.config.refine_extensions);
    }
    (searches, evals, chosen)
}

/// The walker of a screening, its search carried on to the full number of steps, with a warning for each
/// stronger motion rejected.
///
/// # Errors
/// [`GlobalError::NoWalker`] when no candidate looks like a walker.
fn pick(
    c: &Coarsened<'_>,
    (mut searches, mut evals, chosen): (Searches<'_>, Vec<Eval>, Option<usize>),
    screening: usize,
    warnings: &mut Vec<GlobalWarning>,
) -> Result<Screened, GlobalError> {
    let config = c.config;
    let Some(ci) = chosen else {
        let best = evals
            .iter()
            .max_by(|a, b| a.cand.template_ncc.total_cmp(&b.cand.template_ncc));
        return Err(GlobalError::NoWalker {
            candidates: evals.len(),
            best_ncc: best.map_or(0.0, |e| e.cand.template_ncc),
            best_velocity: best.map_or(0.0, |e| e.cand.velocity_px_per_frame),
            best_height_px: best.map_or(0.0, |e| e.cand.height_px),
            best_plausible: best.is_some_and(|e| e.cand.plausible_speed),
            min_ncc: config.min_template_ncc,
        });
    };
    evals[ci].cand.chosen = true;
    // The chosen candidate's search, carried on to the full number of steps.
    let search = &mut searches[ci].2;
    search.step(config.refine_iterations - screening);
    evals[ci].cand.velocity_px_per_frame = search.result().velocity;
    for e in &evals[..ci] {
        if e.cand.status == CandidateStatus::Scored
            && e.cand.relative_strength > evals[ci].cand.relative_strength
        {
            warnings.push(GlobalWarning::DistractorRejected {
                velocity_px_per_frame: e.cand.velocity_px_per_frame,
                relative_strength: e.cand.relative_strength / evals[ci].cand.relative_strength,
                template_ncc: e.cand.template_ncc,
            });
        }
    }
    Ok(Screened {
        evals,
        chosen: ci,
        factor: c.factor,
    })
}

/// Step 1: the coarse velocity spectrum's candidates, and the downsampled edges Eq. 1 is evaluated on.
fn coarsen<'a>(
    frames: &[Plane<u8>],
    fps: f64,
    lag: usize,
    config: &'a GlobalConfig,
) -> Coarsened<'a> {
    let (w, h) = (frames[0].width(), frames[0].height());
    let factor = ((h as f64 / config.coarse_height_px as f64).round() as usize).max(1);
    let proj = Projections::new(frames, config.coarse_bands, factor);
    let short_lag = ((config.alias_lag_fraction * lag as f64).round() as usize).max(1);
    let v_max = config.max_speed_heights_per_s * h as f64 / fps;
    let v_min = config.min_speed_heights_per_s * config.min_height_fraction * h as f64 / fps;
    let candidates = |spectrum: &[f64]| {
        coarse_candidates(
            spectrum,
            factor,
            lag,
            (v_min, v_max),
            config.candidate_min_ratio,
            config.max_candidates,
            config.peak_radius_bins,
        )
    };
    let coarse = candidates(&lag_spectrum(&proj, lag));
    let alias_free = if short_lag < lag {
        candidates(&alias_free_spectrum(&proj, lag, short_lag))
    } else {
        Vec::new()
    };
    let down: Vec<Plane<f32>> = frames.par_iter().map(|f| downsample(f, factor)).collect();
    let down_spans: Vec<Vec<Span>> = down.par_iter().map(row_spans).collect();
    Coarsened {
        config,
        coarse,
        alias_free,
        proj,
        down,
        down_spans,
        factor,
        lag,
        fps,
        size: (w, h),
        n: frames.len(),
    }
}

type Searches<'a> = Vec<(f64, f64, velocity::Search<'a>)>;

/// Step 2: every candidate refined by `screening` golden-section steps (grids allowed `extensions` bins of
/// travel), measured and scored; returns the searches, the records and the walker's index if any.
fn screen_with<'a>(
    c: &'a Coarsened<'_>,
    screening: usize,
    extensions: usize,
) -> (Searches<'a>, Vec<Eval>, Option<usize>) {
    let (w, n) = (c.size.0, c.n);
    // Refinement uses at most ~75 frames spread over the whole sequence: the time span, not the count, sets
    // the velocity resolution.
    let stride = (n / 75).max(1);
    let bin = c.factor as f64 / c.lag as f64;
    let searches: Searches<'a> = c
        .coarse
        .par_iter()
        .map(|cand| {
            let x0 = velocity::locate_1d(&c.proj, cand.velocity);
            let t_ref = super::reference_frame(x0, cand.velocity, w, n);
            let mut s = velocity::Search::start(
                &c.down,
                &c.down_spans,
                c.factor,
                stride,
                t_ref,
                (cand.velocity - 2.0 * bin, cand.velocity + 2.0 * bin),
                c.config.refine_grid,
                extensions,
            );
            s.step(screening);
            (x0, t_ref, s)
        })
        .collect();
    let best_strength = c.coarse.first().map_or(1.0, |c| c.strength);
    let mut evals: Vec<Eval> = Vec::new();
    for (cand, (x0, t_ref, search)) in c.coarse.iter().zip(&searches) {
        let u = search.result().velocity;
        let duplicate = evals.iter().any(|e| {
            e.cand.status == CandidateStatus::Scored
                && (e.cand.velocity_px_per_frame - u).abs() < 0.5 * bin
        });
        let status = if search.result().at_edge {
            CandidateStatus::NoInteriorPeak
        } else if duplicate {
            CandidateStatus::Duplicate
        } else {
            CandidateStatus::Scored
        };
        let relative_strength = cand.strength / best_strength;
        let e = if status == CandidateStatus::Scored {
            score(c, cand.velocity, u, *x0, *t_ref, relative_strength)
        } else {
            Eval {
                cand: VelocityCandidate {
                    status,
                    velocity_px_per_frame: u,
                    relative_strength,
                    template_ncc: 0.0,
                    height_px: 0.0,
                    plausible_speed: false,
                    chosen: false,
                },
                t_ref: *t_ref,
                centre_x: 0.0,
            }
        };
        evals.push(e);
    }
    let chosen = choose(&evals, c.config);
    (searches, evals, chosen)
}

/// A candidate at refined velocity `u` (coarse `coarse_u`) measured in its accumulation: height, body axis,
/// shape-template correlation and whether its speed is plausible for its size.
fn score(
    c: &Coarsened<'_>,
    coarse_u: f64,
    u: f64,
    x0: f64,
    t_ref: f64,
    relative_strength: f64,
) -> Eval {
    let (config, factor, h) = (c.config, c.factor, c.size.1);
    let shape = &config.shape;
    let acc = remove_row_background(
        &scaled(
            accumulate(
                &shifted(&c.down, &c.down_spans, u, 0.0, t_ref, factor as f64, None),
                c.down[0].width(),
                c.down[0].height(),
            ),
            1.0 / c.n as f32,
        ),
        shape.row_background_quantile,
    );
    let hint = (x0 + coarse_u * t_ref) / factor as f64;
    let (ncc, height, centre_x) = match measure_body(&acc, hint, &shape.body) {
        Some(b) => (
            template_score(&acc, &b, &config.proportions, &shape.template),
            b.height() * factor as f64,
            b.centre_x * factor as f64,
        ),
        None => (0.0, 0.0, hint * factor as f64),
    };
    let speed = if height > 0.0 {
        u.abs() * c.fps / height
    } else {
        0.0
    };
    let plausible = (config.min_speed_heights_per_s..=config.max_speed_heights_per_s)
        .contains(&speed)
        && height >= 0.5 * config.min_height_fraction * h as f64;
    Eval {
        cand: VelocityCandidate {
            status: CandidateStatus::Scored,
            velocity_px_per_frame: u,
            relative_strength,
            template_ncc: ncc,
            height_px: height,
            plausible_speed: plausible,
            chosen: false,
        },
        t_ref,
        centre_x,
    }
}

/// The walker: the tallest eligible candidate whose template correlation is close to the best.
fn choose(evals: &[Eval], config: &GlobalConfig) -> Option<usize> {
    let eligible =
        |e: &Eval| e.cand.plausible_speed && e.cand.template_ncc >= config.min_template_ncc;
    let best_ncc = evals
        .iter()
        .filter(|e| eligible(e))
        .map(|e| e.cand.template_ncc)
        .fold(f64::NEG_INFINITY, f64::max);
    evals
        .iter()
        .enumerate()
        .filter(|(_, e)| {
            eligible(e) && e.cand.template_ncc >= config.walker_like_fraction * best_ncc
        })
        .max_by(|a, b| a.1.cand.height_px.total_cmp(&b.1.cand.height_px))
        .map(|(i, _)| i)
}
