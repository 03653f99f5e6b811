//! Velocity search, coarse to fine.
//!
//! 1. **Coarse spectrum.** Each `E_t` is summed into `bands` horizontal bands and `factor`-pixel columns
//!    (a projection, cost `O(W·H)` a frame). The cross-correlation of frame `t` with frame `t + lag`, summed
//!    over `t` and bands, peaks at a shift of `u·lag` for every object moving at `u` px/frame. All shifts come
//!    out of one FFT per band and frame, so the cost does not depend on the velocity range at all. This is the
//!    two-frame case of Eq. 1; the peaks are the velocity candidates.
//! 2. **Refinement.** Around each candidate the sharpness `Σ A_u²` of the full Eq. 1 accumulation on the
//!    `factor`-downsampled edge maps is maximised by golden-section search (a fixed number of accumulations).
//! 3. Per-frame tracking at full resolution (in `mod.rs`) then fixes the velocity to sub-pixel precision.

use rayon::prelude::*;
use rustfft::num_complex::Complex32;
use rustfft::FftPlanner;

use super::accumulate::{accumulate, energy, Shifted, Span};
use crate::io::plane::Plane;

/// Band x column projections of every frame.
pub struct Projections {
    /// Bands (rows of the projection).
    pub bands: usize,
    /// Columns (image width / factor).
    pub cols: usize,
    /// Column width, px.
    pub factor: usize,
    /// `bands * cols` sums per frame.
    pub data: Vec<Vec<f32>>,
}

impl Projections {
    /// Projects every frame.
    pub fn new(frames: &[Plane<u8>], bands: usize, factor: usize) -> Self {
        let (w, h) = (frames[0].width(), frames[0].height());
        let cols = (w / factor).max(1);
        let bands = bands.clamp(1, h);
        let data = frames
            .par_iter()
            .map(|f| {
                let mut out = vec![0f32; bands * cols];
                // Each band's rows are added into one integer row first (vectorised), then cut into
                // blocks. Sums of at most 8192 * 255 * factor fit a u32 and are exact in f32 below 2^24.
                let mut acc = vec![0u32; w];
                for (b, dst) in out.chunks_exact_mut(cols).enumerate() {
                    let (y0, y1) = ((b * h).div_ceil(bands), ((b + 1) * h).div_ceil(bands));
                    acc.fill(0);
                    for row in (y0..y1.min(h)).map(|y| f.row(y)) {
                        for (a, &v) in acc.iter_mut().zip(row) {
                            *a += u32::from(v);
                        }
                    }
                    for (d, block) in dst.iter_mut().zip(acc.chunks_exact(factor)) {
                        *d = block.iter().sum::<u32>() as f32;
                    }
                }
                out
            })
            .collect();
        Self {
            bands,
            cols,
            factor,
            data,
        }
    }

    /// Column profile (all bands summed) of frame `t`.
    pub fn column_profile(&self, t: usize) -> Vec<f32> {
        let mut out = vec![0f32; self.cols];
        for band in self.data[t].chunks_exact(self.cols) {
            for (o, &v) in out.iter_mut().zip(band) {
                *o += v;
            }
        }
        out
    }
}

/// Exponent of the spectral weighting `S / |S|^β` of the summed cross-power spectrum. β = 1 is phase
/// correlation (every motion a sharp peak whatever its brightness, but noisy), β = 0 plain correlation (a
/// large bright object becomes a broad hill that hides a fainter walker's peak); 0.5 keeps peaks sharp
/// and still ranks them by strength.
const WHITENING: f32 = 0.5;

/// Cross-correlation at lag `lag` frames, summed over frames and bands: entry `d + cols − 1` holds the shift
/// `d` in columns (`d` in `−(cols−1)..=cols−1`). Each band row is differentiated along x first (removing
/// the broad component of large objects) and the summed cross-power spectrum is partly whitened
/// (`WHITENING`), so every coherent motion gives a sharp peak.
pub fn lag_spectrum(p: &Projections, lag: usize) -> Vec<f64> {
    let n = p.data.len();
    let len = (2 * p.cols).next_power_of_two();
    let mut planner = FftPlanner::<f32>::new();
    let fwd = planner.plan_fft_forward(len);
    let inv = planner.plan_fft_inverse(len);
    let spectra: Vec<Vec<Complex32>> = p
        .data
        .par_iter()
        .map(|frame| {
            let mut all = Vec::with_capacity(p.bands * len);
            for band in frame.chunks_exact(p.cols) {
                let start = all.len();
                all.push(Complex32::new(0.0, 0.0));
                all.extend(band.windows(2).map(|d| Complex32::new(d[1] - d[0], 0.0)));
                all.resize(start + len, Complex32::new(0.0, 0.0));
            }
            for chunk in all.chunks_exact_mut(len) {
                fwd.process(chunk);
            }
            all
        })
        .collect();
    let mut sum = vec![Complex32::new(0.0, 0.0); len];
    for t in 0..n.saturating_sub(lag) {
        for (a, b) in spectra[t]
            .chunks_exact(len)
            .zip(spectra[t + lag].chunks_exact(len))
        {
            for ((s, x), y) in sum.iter_mut().zip(a).zip(b) {
                *s += x.conj() * y;
            }
        }
    }
    let peak = sum.iter().map(|c| c.norm()).fold(0.0f32, f32::max);
    // Bins below 1e-6 of the strongest carry no signal; leave them unamplified.
    let floor = peak * 1e-6;
    for s in &mut sum {
        let m = s.norm();
        if m > floor {
            *s /= m.powf(WHITENING);
        } else {
            *s = Complex32::new(0.0, 0.0);
        }
    }
    inv.process(&mut sum);
    let cols = p.cols as isize;
    (-(cols - 1)..cols)
        .map(|d| f64::from(sum[d.rem_euclid(len as isize) as usize].re) / len as f64)
        .collect()
}

/// The spectrum of [`lag_spectrum`] at `lag`, kept only where the spectrum at the shorter `short_lag` agrees:
/// each is scaled to its strongest bin, the short one is resampled at the long one's velocities (shift
/// `d · short_lag / lag` columns, linear interpolation), and the smaller of the two is kept (at least 0).
///
/// A striped or otherwise periodic object (a cart's slats, a fence carried past) correlates with itself at
/// every shift that moves it by a whole number of periods, so one lag gives a comb of false velocities
/// `u + k·P/lag` (period `P` px) that can fill every candidate slot and push a real walker out. The comb's
/// teeth sit elsewhere at another lag, while a real motion peaks at its velocity in both; the minimum keeps
/// only that. With `short_lag` not below `lag` the plain spectrum is returned.
pub fn alias_free_spectrum(p: &Projections, lag: usize, short_lag: usize) -> Vec<f64> {
    let long = lag_spectrum(p, lag);
    if short_lag == 0 || short_lag >= lag {
        return long;
    }
    let short = lag_spectrum(p, short_lag);
    let peak = |s: &[f64]| s.iter().copied().fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let (m_long, m_short) = (peak(&long), peak(&short));
    let centre = (long.len() / 2) as f64;
    let ratio = short_lag as f64 / lag as f64;
    long.iter()
        .enumerate()
        .map(|(i, &v)| {
            let j = centre + (i as f64 - centre) * ratio;
            let (j0, f) = (j.floor() as usize, j.fract());
            let at = |k: usize| short[k.min(short.len() - 1)];
            let s = at(j0) * (1.0 - f) + at(j0 + 1) * f;
            (v / m_long).min(s / m_short).max(0.0)
        })
        .collect()
}

/// A velocity candidate from the coarse spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coarse {
    /// Velocity, px/frame (signed).
    pub velocity: f64,
    /// Correlation at the peak.
    pub strength: f64,
}

/// Maxima of the spectrum over ±`radius` bins with `min_px ≤ |u| ≤ max_px` and at least `min_ratio` of the
/// strongest, best first (ties: smaller |u| first), at most `max` of them, with parabolic sub-bin
/// interpolation.
pub fn coarse_candidates(
    spectrum: &[f64],
    factor: usize,
    lag: usize,
    (min_px, max_px): (f64, f64),
    min_ratio: f64,
    max: usize,
    radius: usize,
) -> Vec<Coarse> {
    let cols = spectrum.len().div_ceil(2) as isize;
    let to_u = |d: f64| d * factor as f64 / lag as f64;
    let mut peaks: Vec<Coarse> = Vec::new();
    for i in 1..spectrum.len().saturating_sub(1) {
        let d = i as isize - (cols - 1);
        let u = to_u(d as f64).abs();
        if u < min_px || u > max_px {
            continue;
        }
        let (a, b, c) = (spectrum[i - 1], spectrum[i], spectrum[i + 1]);
        let lo = i.saturating_sub(radius.max(1));
        let hi = (i + radius.max(1)).min(spectrum.len() - 1);
        let dominant = (lo..=hi).all(|j| j == i || spectrum[j] < b || (j > i && spectrum[j] <= b));
        if b > 0.0 && dominant {
            let denom = a - 2.0 * b + c;
            let off = if denom < 0.0 {
                (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            peaks.push(Coarse {
                velocity: to_u(d as f64 + off),
                strength: b,
            });
        }
    }
    let best = peaks.iter().map(|p| p.strength).fold(0.0, f64::max);
    peaks.retain(|p| p.strength >= min_ratio * best);
    peaks.sort_by(|a, b| {
        b.strength
            .total_cmp(&a.strength)
            .then(a.velocity.abs().total_cmp(&b.velocity.abs()))
    });
    peaks.truncate(max);
    peaks
}

/// Position (px, full resolution) at frame 0 of the strongest object moving at `u`, from the column
/// profiles accumulated on a canvas wide enough for the whole track.
pub fn locate_1d(p: &Projections, u: f64) -> f64 {
    let n = p.data.len();
    let f = p.factor as f64;
    let du = u / f;
    let span = (du.abs() * n as f64).ceil() as usize + 2;
    let width = p.cols + span;
    // Canvas column c corresponds to frame-0 column c - offset.
    let offset = if du > 0.0 { span as f64 } else { 0.0 };
    let mut acc = vec![0f64; width];
    for t in 0..n {
        let prof = p.column_profile(t);
        let shift = offset - du * t as f64;
        let k = shift.floor();
        let fr = shift - k;
        let k = k as isize;
        for (c, &v) in prof.iter().enumerate() {
            let i = c as isize + k;
            if i >= 0 && (i as usize) + 1 < width {
                acc[i as usize] += f64::from(v) * (1.0 - fr);
                acc[i as usize + 1] += f64::from(v) * fr;
            }
        }
    }
    let smooth: Vec<f64> = (0..width)
        .map(|i| acc[i.saturating_sub(1)..(i + 2).min(width)].iter().sum())
        .collect();
    let best = (0..width)
        .max_by(|&a, &b| smooth[a].total_cmp(&smooth[b]))
        .unwrap_or(0);
    (best as f64 - offset + 0.5) * f
}

/// A refined velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// Velocity, px/frame.
    pub velocity: f64,
    /// `Σ A_u²` there.
    pub energy: f64,
    /// The best grid point was at an end of the bracket: no interior maximum, so not an object's velocity
    /// (a sidelobe of one nearby, or the slope of a stronger one).
    pub at_edge: bool,
}

/// Maximises `Σ A_u²` over `u` in `[lo, hi]` on downsampled `frames` (scale `factor`), using every
/// `stride`-th frame: a grid of `grid` points (robust to several local maxima), then `iterations`
/// golden-section steps between the best point's neighbours (the estimator runs the [`Search`] in two
/// parts; this is the one-go form the tests use).
#[cfg(test)]
pub fn refine(
    frames: &[Plane<f32>],
    factor: usize,
    stride: usize,
    t_ref: f64,
    range: (f64, f64),
    grid: usize,
    iterations: usize,
) -> Refined {
    let mut s = Search::start(frames, &[], factor, stride, t_ref, range, grid, 0);
    s.step(iterations);
    s.result()
}

/// A [`refine`] in progress, which can be continued: the golden-section bracket and its two inner points.
/// Running `a` steps, then `b` more, ends exactly where `a + b` steps in one go would.
#[derive(Clone, Debug)]
pub struct Search<'a> {
    frames: &'a [Plane<f32>],
    /// The frames' row spans (empty: not known, every pixel is added).
    spans: &'a [Vec<Span>],
    factor: usize,
    stride: usize,
    t_ref: f64,
    /// Best grid point and its energy.
    centre: (f64, f64),
    at_edge: bool,
    bracket: (f64, f64),
    inner: [(f64, f64); 2],
}

impl<'a> Search<'a> {
    /// The grid stage of [`refine`] and the first two golden-section points. `spans` are the frames'
    /// [`row_spans`](super::accumulate::row_spans), or empty. Where the grid's best point is at an end of
    /// `(lo, hi)`, the grid is moved half its width that way, up to `extensions` times, before the search
    /// gives up on an interior maximum ([`Refined::at_edge`]).
    #[allow(clippy::too_many_arguments)]
    pub fn start(
        frames: &'a [Plane<f32>],
        spans: &'a [Vec<Span>],
        factor: usize,
        stride: usize,
        t_ref: f64,
        (lo, hi): (f64, f64),
        grid: usize,
        extensions: usize,
    ) -> Self {
        let mut s = Self {
            frames,
            spans,
            factor,
            stride,
            t_ref,
            centre: (0.0, 0.0),
            at_edge: false,
            bracket: (0.0, 0.0),
            inner: [(0.0, 0.0); 2],
        };
        let grid = grid.max(3);
        let step = (hi - lo) / (grid - 1) as f64;
        let at = |i: i64| lo + step * i as f64;
        // Grid points by index from `lo` (negative below it), the window `first..first + grid`.
        let mut values: Vec<(i64, f64)> = (0..grid as i64)
            .into_par_iter()
            .map(|i| (i, s.score(at(i))))
            .collect();
        let mut first = 0i64;
        let last = |first: i64| first + grid as i64 - 1;
        let best_in = |values: &[(i64, f64)], first: i64| {
            values
                .iter()
                .filter(|(i, _)| (first..=last(first)).contains(i))
                .copied()
                .max_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .unwrap_or((first, 0.0))
        };
        let mut best = best_in(&values, first);
        for _ in 0..extensions {
            let shift = (grid as i64 - 1) / 2;
            first += match best.0 {
                i if i == first => -shift,
                i if i == last(first) => shift,
                _ => break,
            };
            let known: Vec<i64> = values.iter().map(|v| v.0).collect();
            let fresh: Vec<(i64, f64)> = (first..=last(first))
                .filter(|i| !known.contains(i))
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|i| (i, s.score(at(i))))
                .collect();
            values.extend(fresh);
            best = best_in(&values, first);
        }
        s.at_edge = best.0 == first || best.0 == last(first);
        let centre = at(best.0);
        s.centre = (centre, best.1);
        let (a, b) = (centre - step, centre + step);
        let (c, d) = (b - GOLDEN * (b - a), a + GOLDEN * (b - a));
        s.bracket = (a, b);
        s.inner = [(c, s.score(c)), (d, s.score(d))];
        s
    }

    /// `Σ A_u²` at velocity `u`.
    fn score(&self, u: f64) -> f64 {
        let (w, h) = (self.frames[0].width(), self.frames[0].height());
        let items: Vec<Shifted<'_, f32>> = self
            .frames
            .iter()
            .enumerate()
            .step_by(self.stride.max(1))
            .map(|(t, plane)| Shifted {
                plane,
                dx: (u * (t as f64 - self.t_ref) / self.factor as f64) as f32,
                dy: 0.0,
                spans: self.spans.get(t).map(Vec::as_slice),
            })
            .collect();
        energy(&accumulate(&items, w, h))
    }

    /// `iterations` more golden-section steps.
    pub fn step(&mut self, iterations: usize) {
        let (mut a, mut b) = self.bracket;
        let [(mut c, mut fc), (mut d, mut fd)] = self.inner;
        for _ in 0..iterations {
            if fc > fd {
                b = d;
                d = c;
                fd = fc;
                c = b - GOLDEN * (b - a);
                fc = self.score(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + GOLDEN * (b - a);
                fd = self.score(d);
            }
        }
        self.bracket = (a, b);
        self.inner = [(c, fc), (d, fd)];
    }

    /// The best velocity so far.
    pub fn result(&self) -> Refined {
        let [(c, fc), (d, fd)] = self.inner;
        let (velocity, energy) = if fc > fd { (c, fc) } else { (d, fd) };
        let (velocity, energy) = if self.centre.1 > energy {
            self.centre
        } else {
            (velocity, energy)
        };
        Refined {
            velocity,
            energy,
            at_edge: self.at_edge,
        }
    }
}

/// The golden-section ratio `(sqrt 5 - 1) / 2`.
const GOLDEN: f64 = 0.618_033_988_749_894_8;

#[cfg(test)]
mod tests {
    use super::*;

    fn moving_bars(n: usize, u: f64, w: usize) -> Vec<Plane<u8>> {
        (0..n)
            .map(|t| {
                let mut p = Plane::<u8>::new(w, 32);
                let x0 = 20.0 + u * t as f64;
                for y in 8..24 {
                    for x in 0..w {
                        let d = x as f64 - x0;
                        if (0.0..12.0).contains(&d) && (d as usize % 4) < 2 {
                            p.row_mut(y)[x] = 200;
                        }
                    }
                }
                p
            })
            .collect()
    }

    /// Frames of a plain bar moving at `u` and a striped bar (slats `period` px apart) moving at `u_slats`.
    fn bar_and_slats(n: usize, u: f64, u_slats: f64, period: usize, w: usize) -> Vec<Plane<u8>> {
        (0..n)
            .map(|t| {
                let mut p = Plane::<u8>::new(w, 32);
                let (xb, xs) = (40.0 + u * t as f64, 300.0 + u_slats * t as f64);
                for (y, row) in p.rows_mut().enumerate() {
                    for (x, v) in row.iter_mut().enumerate() {
                        let (db, ds) = (x as f64 - xb, x as f64 - xs);
                        if y < 16 && (0.0..10.0).contains(&db) {
                            *v = 120;
                        }
                        if y >= 16 && (0.0..120.0).contains(&ds) && (ds as usize % period) < 2 {
                            *v = 250;
                        }
                    }
                }
                p
            })
            .collect()
    }

    #[test]
    fn slats_give_false_velocities_at_one_lag_but_not_at_two() {
        // Slats 10 px apart at -3 px/frame: at lag 5 they also correlate at shifts of -15 + 10k px, i.e.
        // -3 + 2k px/frame, a comb of peaks stronger than the faint bar at +2 px/frame.
        let (u, u_slats) = (2.0, -3.0);
        let frames = bar_and_slats(40, u, u_slats, 10, 480);
        let p = Projections::new(&frames, 4, 1);
        let near = |c: &[Coarse], v: f64| c.iter().any(|k| (k.velocity - v).abs() < 0.3);
        let one = coarse_candidates(&lag_spectrum(&p, 5), 1, 5, (0.5, 8.0), 0.02, 3, 1);
        assert!(
            !near(&one, u),
            "the bar was a candidate at one lag: {one:?}"
        );
        let two = coarse_candidates(&alias_free_spectrum(&p, 5, 3), 1, 5, (0.5, 8.0), 0.02, 3, 1);
        assert!(near(&two, u) && near(&two, u_slats), "{two:?}");
    }

    #[test]
    fn coarse_spectrum_and_refinement_find_the_velocity() {
        let frames = moving_bars(40, 2.3, 160);
        let p = Projections::new(&frames, 4, 2);
        let spec = lag_spectrum(&p, 4);
        let c = coarse_candidates(&spec, 2, 4, (0.5, 10.0), 0.1, 3, 2);
        assert!(!c.is_empty());
        assert!((c[0].velocity - 2.3).abs() < 0.5, "{c:?}");
        let x0 = locate_1d(&p, c[0].velocity);
        assert!((x0 - 26.0).abs() < 6.0, "{x0}");
        let down: Vec<Plane<f32>> = frames
            .iter()
            .map(|f| super::super::accumulate::downsample(f, 2))
            .collect();
        let r = refine(
            &down,
            2,
            1,
            20.0,
            (c[0].velocity - 1.0, c[0].velocity + 1.0),
            9,
            10,
        );
        assert!((r.velocity - 2.3).abs() < 0.05, "{r:?}");
        assert!(!r.at_edge);
    }
}
