//! Step 3 of global motion: the walker tracked in every frame, and the velocity line through its positions.
//!
//! **In:** the moving edges, the screened walker candidate ([`Screened`]) and the [`GlobalConfig`]. **Out:**
//! [`Tracked`]: the walker's box in the full-resolution accumulation `A_u` (Eq. 1 at the coarse velocity),
//! the line `x = a + u (t − t_ref)` fitted robustly through the tracked positions, and the tracks it used.
//!
//! The head-and-torso part of `A_u` is the template: it is matched in every frame around its predicted
//! position (sub-pixel x and y by parabolic interpolation), frames whose match is under half the median
//! quality are dropped (partly hidden or empty), and a least-squares line with two rounds of rejecting
//! outliers gives the final velocity.

use rayon::prelude::*;

use super::screen::Screened;
use super::{
    accumulate, measure_body, remove_row_background, row_spans, scaled, shifted, BodyBox,
    GlobalConfig, GlobalError, GlobalWarning, Span,
};
use crate::io::plane::Plane;

/// The walker tracked through the sequence.
pub(super) struct Tracked {
    /// The walker's box in the accumulation at the coarse velocity, at the reference frame.
    pub body: BodyBox,
    /// The line's position at the reference frame, px (relative to the accumulation's).
    pub a: f64,
    /// The line's slope: the walker's velocity, px/frame.
    pub u: f64,
    /// RMS residual of the line, px.
    pub rms: f64,
    /// The tracks the line kept.
    pub used: Vec<Track>,
    /// Every frame's row spans of non-zero edges, for the accumulations that follow.
    pub spans: Vec<Vec<Span>>,
}

impl Tracked {
    /// The walker's x offset from the reference frame's position at frame `t`.
    pub fn x_at(&self, t: f64, t_ref: f64) -> f64 {
        self.a + self.u * (t - t_ref)
    }
}

/// Tracks the screened walker in every frame and fits its velocity line; warns when too few frames track.
///
/// # Errors
/// [`GlobalError::NoWalker`] when the walker's body cannot be measured in the full-resolution accumulation.
pub(super) fn track_walker(
    frames: &[Plane<u8>],
    screened: &Screened,
    config: &GlobalConfig,
    warnings: &mut Vec<GlobalWarning>,
) -> Result<Tracked, GlobalError> {
    let (n, w, h) = (frames.len(), frames[0].width(), frames[0].height());
    let walker = screened.walker();
    let (u_coarse, t_ref) = (walker.cand.velocity_px_per_frame, walker.t_ref);
    let spans: Vec<Vec<Span>> = frames.par_iter().map(row_spans).collect();
    let acc1 = remove_row_background(
        &scaled(
            accumulate(
                &shifted(frames, &spans, u_coarse, 0.0, t_ref, 1.0, None),
                w,
                h,
            ),
            1.0 / n as f32,
        ),
        config.shape.row_background_quantile,
    );
    let b1 =
        measure_body(&acc1, walker.centre_x, &config.shape.body).ok_or(GlobalError::NoWalker {
            candidates: screened.evals.len(),
            best_ncc: walker.cand.template_ncc,
            best_velocity: u_coarse,
            best_height_px: walker.cand.height_px,
            best_plausible: walker.cand.plausible_speed,
            min_ncc: config.min_template_ncc,
        })?;
    let hh = b1.height();
    let (template, origin) = template(&acc1, &b1, config);
    let reach_x = ((config.track_reach * hh).ceil() as usize).max(3);
    let reach_y = ((0.5 * config.track_reach * hh).ceil() as usize).max(2);
    let tracks = if template.width() > 2 && template.height() > 2 {
        track(
            frames,
            &template,
            origin,
            u_coarse,
            t_ref,
            (reach_x, reach_y),
        )
    } else {
        Vec::new()
    };
    // Keep frames whose match is at least half the median quality (partly hidden or empty frames score low).
    let mut q: Vec<f64> = tracks.iter().map(|t| t.ncc).collect();
    q.sort_by(f64::total_cmp);
    let q_med = q.get(q.len() / 2).copied().unwrap_or(0.0);
    let good: Vec<Track> = tracks
        .iter()
        .copied()
        .filter(|t| t.ncc >= 0.5 * q_med && t.ncc > 0.0)
        .collect();
    let (a, u, used, rms) = match robust_line(&good, t_ref) {
        Some(f) => f,
        None => {
            warnings.push(GlobalWarning::FewTrackedFrames {
                tracked: good.len(),
                frames: n,
            });
            (0.0, u_coarse, vec![false; good.len()], 0.0)
        }
    };
    let used = good
        .iter()
        .zip(&used)
        .filter(|(_, &k)| k)
        .map(|(t, _)| *t)
        .collect();
    Ok(Tracked {
        body: b1,
        a,
        u,
        rms,
        used,
        spans,
    })
}

/// The head-and-torso part of the accumulation (half a height wide, from the head to the hips), mean
/// removed, and its top-left corner.
fn template(acc: &Plane<f32>, b1: &BodyBox, config: &GlobalConfig) -> (Plane<f32>, (usize, usize)) {
    let (w, h) = (acc.width(), acc.height());
    let hh = b1.height();
    let (tx0, tx1) = (
        (b1.centre_x - 0.25 * hh).max(0.0) as usize,
        ((b1.centre_x + 0.25 * hh) as usize).min(w),
    );
    let (ty0, ty1) = (
        b1.top.max(0.0) as usize,
        ((b1.top + (1.0 - config.proportions.hip_height) * hh) as usize).min(h),
    );
    let mut template = Plane::<f32>::new(tx1.saturating_sub(tx0), ty1.saturating_sub(ty0));
    for (y, row) in template.rows_mut().enumerate() {
        row.copy_from_slice(&acc.row(ty0 + y)[tx0..tx1]);
    }
    let mean = template.as_slice().iter().sum::<f32>() / template.as_slice().len().max(1) as f32;
    template.as_mut_slice().iter_mut().for_each(|v| *v -= mean);
    (template, (tx0, ty0))
}

/// Result of tracking the head-and-torso template in one frame.
#[derive(Clone, Copy, Debug)]
pub(super) struct Track {
    /// Frame index.
    pub t: usize,
    /// The template's x offset from its place in the reference accumulation, px.
    pub x: f64,
    /// Its y offset, px.
    pub y: f64,
    /// Normalised correlation of the match.
    pub ncc: f64,
}

/// Sum of `template · E_t` with the template's top-left at `(ox, oy)` of the frame (caller keeps it inside).
fn correlate(template: &Plane<f32>, frame: &Plane<u8>, ox: usize, oy: usize) -> f64 {
    let tw = template.width();
    template
        .rows()
        .enumerate()
        .map(|(ty, trow)| f64::from(dot(trow, &frame.row(oy + ty)[ox..ox + tw])))
        .sum()
}

/// Lanes of [`dot`]'s partial sums.
const DOT_LANES: usize = 8;

/// `Σ a_i b_i` over the shorter of the two rows, in [`DOT_LANES`] partial sums (one float sum is a chain
/// of dependent additions that cannot vectorise; eight independent ones can). The order is fixed, so the
/// result is the same on every run.
pub(super) fn dot(a: &[f32], b: &[u8]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut lanes = [0.0f32; DOT_LANES];
    let (ac, bc) = (a.chunks_exact(DOT_LANES), b.chunks_exact(DOT_LANES));
    let tail: f32 = ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .map(|(&x, &y)| x * f32::from(y))
        .sum();
    for (ca, cb) in ac.zip(bc) {
        for ((l, &x), &y) in lanes.iter_mut().zip(ca).zip(cb) {
            *l += x * f32::from(y);
        }
    }
    lanes.iter().sum::<f32>() + tail
}

fn parabolic(a: f64, b: f64, c: f64) -> f64 {
    let d = a - 2.0 * b + c;
    if d < 0.0 {
        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// Tracks the template (region `x0, y0` of the reference accumulation) in every frame around the predicted
/// shift `u (t − t_ref)`.
fn track(
    frames: &[Plane<u8>],
    template: &Plane<f32>,
    (x0, y0): (usize, usize),
    u: f64,
    t_ref: f64,
    reach: (usize, usize),
) -> Vec<Track> {
    let (w, h) = (frames[0].width() as isize, frames[0].height() as isize);
    let (tw, th) = (template.width() as isize, template.height() as isize);
    let tnorm = template
        .as_slice()
        .iter()
        .map(|&v| f64::from(v) * f64::from(v))
        .sum::<f64>()
        .sqrt();
    frames
        .par_iter()
        .enumerate()
        .filter_map(|(t, frame)| {
            let p = (u * (t as f64 - t_ref)).round() as isize;
            let (rx, ry) = (reach.0 as isize, reach.1 as isize);
            let xa = x0 as isize + p - rx - 1;
            let xb = x0 as isize + p + rx + 1 + tw;
            let ya = y0 as isize - ry - 1;
            let yb = y0 as isize + ry + 1 + th;
            if xa < 0 || ya < 0 || xb > w || yb > h {
                return None;
            }
            let at = |dx: isize, dy: isize| {
                correlate(
                    template,
                    frame,
                    (x0 as isize + p + dx) as usize,
                    (y0 as isize + dy) as usize,
                )
            };
            let xs: Vec<f64> = (-rx - 1..=rx + 1).map(|d| at(d, 0)).collect();
            let bi = (1..xs.len() - 1).max_by(|&a, &b| xs[a].total_cmp(&xs[b]))?;
            let bx = bi as isize - rx - 1;
            let ys: Vec<f64> = (-ry - 1..=ry + 1).map(|d| at(bx, d)).collect();
            let bj = (1..ys.len() - 1).max_by(|&a, &b| ys[a].total_cmp(&ys[b]))?;
            let by = bj as isize - ry - 1;
            let fx = parabolic(xs[bi - 1], xs[bi], xs[bi + 1]);
            let fy = parabolic(ys[bj - 1], ys[bj], ys[bj + 1]);
            let (ox, oy) = ((x0 as isize + p + bx) as usize, (y0 as isize + by) as usize);
            let enorm = (0..template.height())
                .map(|ty| {
                    frame.row(oy + ty)[ox..ox + template.width()]
                        .iter()
                        .map(|&v| f64::from(v) * f64::from(v))
                        .sum::<f64>()
                })
                .sum::<f64>()
                .sqrt();
            let ncc = if enorm > 0.0 && tnorm > 0.0 {
                ys[bj] / (enorm * tnorm)
            } else {
                0.0
            };
            Some(Track {
                t,
                x: (p + bx) as f64 + fx,
                y: by as f64 + fy,
                ncc,
            })
        })
        .collect()
}

/// Least-squares line `x = a + u (t − t_ref)` with two rounds of rejecting residuals over 3 MADs (at least
/// 0.5 px). Returns `(a, u, used, rms)`.
fn robust_line(tracks: &[Track], t_ref: f64) -> Option<(f64, f64, Vec<bool>, f64)> {
    let mut used: Vec<bool> = vec![true; tracks.len()];
    let mut fit = None;
    for _ in 0..3 {
        let pts: Vec<(f64, f64)> = tracks
            .iter()
            .zip(&used)
            .filter(|(_, &u)| u)
            .map(|(tr, _)| (tr.t as f64 - t_ref, tr.x))
            .collect();
        if pts.len() < 5 {
            return fit;
        }
        let n = pts.len() as f64;
        let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let mx = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
        if stt <= 0.0 {
            return fit;
        }
        let u = pts.iter().map(|p| (p.0 - mt) * (p.1 - mx)).sum::<f64>() / stt;
        let a = mx - u * mt;
        let res: Vec<f64> = tracks
            .iter()
            .map(|tr| tr.x - a - u * (tr.t as f64 - t_ref))
            .collect();
        let mut abs: Vec<f64> = res
            .iter()
            .zip(&used)
            .filter(|(_, &k)| k)
            .map(|(r, _)| r.abs())
            .collect();
        abs.sort_by(f64::total_cmp);
        let mad = abs[abs.len() / 2];
        let limit = (3.0 * 1.4826 * mad).max(0.5);
        let rms = (abs.iter().map(|r| r * r).sum::<f64>() / abs.len() as f64).sqrt();
        fit = Some((a, u, used.clone(), rms));
        used = res.iter().map(|r| r.abs() <= limit).collect();
    }
    fit
}
