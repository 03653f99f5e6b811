//! Gait period and phase (paper Fig. 3): the edge strength in the outer region of the legs over time.
//!
//! When the legs are apart (double support, just after each heel strike) much of the lower-leg edge strength
//! lies far from the body axis; when they pass each other it lies near it. The fraction
//! `s(t) = outer / (inner + outer)` therefore repeats every **step** (half a stride). The step period is found
//! by autocorrelation (integer-lag peak, parabolic interpolation, a check for the half-lag sub-harmonic) and then
//! refined to sub-frame precision by maximising the Hann-windowed periodogram around it; the phase of the
//! fundamental gives the time of the maxima of `s`.

use std::f64::consts::TAU;

/// Outcome of the period search on one signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepPeriod {
    /// Step period, frames (sub-frame).
    pub frames: f64,
    /// Normalised autocorrelation at the chosen lag (1 = perfectly periodic).
    pub periodicity: f64,
    /// Time (frames, absolute index) of a maximum of the fundamental of `s(t)`.
    pub peak_time: f64,
}

/// Why no period came out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PeriodIssue {
    /// Fewer samples than two shortest steps.
    TooShort {
        /// Samples available.
        samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// No autocorrelation peak inside the lag range.
    NoPeak {
        /// Best autocorrelation value seen (may be negative).
        best: f64,
    },
}

/// Removes the mean and linear trend of the valid samples; invalid samples become 0.
fn detrend(s: &[f64], valid: &[bool]) -> Vec<f64> {
    let idx: Vec<usize> = (0..s.len()).filter(|&i| valid[i]).collect();
    let n = idx.len().max(1) as f64;
    let tm = idx.iter().map(|&i| i as f64).sum::<f64>() / n;
    let mean = idx.iter().map(|&i| s[i]).sum::<f64>() / n;
    let (mut num, mut den) = (0.0, 0.0);
    for &i in &idx {
        let d = i as f64 - tm;
        num += d * (s[i] - mean);
        den += d * d;
    }
    let slope = if den > 0.0 { num / den } else { 0.0 };
    s.iter()
        .enumerate()
        .map(|(i, &v)| {
            if valid[i] {
                v - mean - slope * (i as f64 - tm)
            } else {
                0.0
            }
        })
        .collect()
}

/// Normalised autocorrelation at `lag` over the pairs of samples that are both valid.
fn autocorr(s: &[f64], valid: &[bool], lag: usize) -> f64 {
    let n = s.len();
    let count = valid.iter().filter(|&&v| v).count();
    let var = s.iter().map(|v| v * v).sum::<f64>() / count.max(1) as f64;
    if lag >= n || var <= 0.0 {
        return 0.0;
    }
    let (mut c, mut pairs) = (0.0, 0usize);
    for i in 0..n - lag {
        if valid[i] && valid[i + lag] {
            c += s[i] * s[i + lag];
            pairs += 1;
        }
    }
    if pairs == 0 {
        return 0.0;
    }
    c / (pairs as f64 * var)
}

/// Hann-windowed DFT of `s` (sample `i` at time `t0 + i`; invalid samples are already 0) at angular
/// frequency `omega` (rad/frame).
fn dft(s: &[f64], t0: f64, omega: f64) -> (f64, f64) {
    let n = s.len();
    let (mut re, mut im) = (0.0, 0.0);
    for (i, &v) in s.iter().enumerate() {
        let w = 0.5 - 0.5 * (TAU * (i as f64 + 0.5) / n as f64).cos();
        let a = omega * (t0 + i as f64);
        re += w * v * a.cos();
        im -= w * v * a.sin();
    }
    (re, im)
}

/// Step period of `signal` (sample `i` taken at frame `t0 + i`), searched between `min_lag` and `max_lag`
/// frames.
///
/// # Errors
/// [`PeriodIssue`] when the signal is too short or has no autocorrelation peak in the range.
pub fn step_period(
    signal: &[f64],
    t0: usize,
    range: (f64, f64),
) -> Result<StepPeriod, PeriodIssue> {
    step_period_masked(signal, &vec![true; signal.len()], t0, range)
}

/// [`step_period`] over the samples flagged `valid` only: frames where another moving object crosses the
/// measurement region are left out of the autocorrelation and the periodogram instead of corrupting them.
///
/// # Errors
/// [`PeriodIssue`] when the signal is too short or has no autocorrelation peak in the range.
pub fn step_period_masked(
    signal: &[f64],
    valid: &[bool],
    t0: usize,
    (min_lag, max_lag): (f64, f64),
) -> Result<StepPeriod, PeriodIssue> {
    let n = signal.len();
    let lo = (min_lag.floor() as usize).max(2);
    // Autocorrelation at a lag of more than 2/3 of the signal rests on too few products to trust.
    let hi = (max_lag.ceil() as usize).min(2 * n / 3);
    if hi <= lo + 1 {
        return Err(PeriodIssue::TooShort {
            samples: n,
            needed: (1.5 * min_lag.max(2.0)).ceil() as usize + 2,
        });
    }
    let s = detrend(signal, valid);
    let r: Vec<f64> = (0..=hi + 1).map(|l| autocorr(&s, valid, l)).collect();
    let is_peak = |l: usize| r[l] > r[l - 1] && r[l] >= r[l + 1];
    let mut best: Option<usize> = None;
    for l in lo..=hi {
        if is_peak(l) && best.is_none_or(|b| r[l] > r[b]) {
            best = Some(l);
        }
    }
    let Some(mut l) = best else {
        let best = r[lo..=hi].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        return Err(PeriodIssue::NoPeak { best });
    };
    // A peak at twice the step (left and right steps that differ) beside a nearly as strong one at the step.
    let half = l / 2;
    for m in half.saturating_sub(1)..=half + 1 {
        if m >= lo.max(2) && m < l && is_peak(m) && r[m] >= 0.6 * r[l] {
            l = m;
            break;
        }
    }
    let (a, b, c) = (r[l - 1], r[l], r[l + 1]);
    let denom = a - 2.0 * b + c;
    let coarse = l as f64
        + if denom < 0.0 {
            (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
    // Refine on the periodogram: golden-section search within ±1 frame of the autocorrelation estimate,
    // inside the Hann main lobe for any signal of two or more steps.
    let power = |period: f64| {
        let (re, im) = dft(&s, t0 as f64, TAU / period);
        re * re + im * im
    };
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = ((coarse - 1.0).max(min_lag.min(coarse)), coarse + 1.0);
    let mut c1 = b - g * (b - a);
    let mut d1 = a + g * (b - a);
    let (mut fc, mut fd) = (power(c1), power(d1));
    for _ in 0..40 {
        if fc > fd {
            b = d1;
            d1 = c1;
            fd = fc;
            c1 = b - g * (b - a);
            fc = power(c1);
        } else {
            a = c1;
            c1 = d1;
            fc = fd;
            d1 = a + g * (b - a);
            fd = power(d1);
        }
    }
    let period = 0.5 * (a + b);
    let omega = TAU / period;
    let (re, im) = dft(&s, t0 as f64, omega);
    // s ≈ A cos(ω t − φ) gives a DFT of (n/4) e^{−iφ} under the Hann window, so a maximum at t = φ/ω.
    let phi = -im.atan2(re);
    let first = t0 as f64;
    let peak = (phi / omega - first).rem_euclid(period) + first;
    Ok(StepPeriod {
        frames: period,
        periodicity: r[l],
        peak_time: peak,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_period_to_sub_frame_precision() {
        for (period, phase, n) in [(13.37, 0.3, 90), (11.1, 2.0, 60), (18.6, -1.0, 120)] {
            let t0 = 7;
            let s: Vec<f64> = (0..n)
                .map(|i| {
                    let t = (t0 + i) as f64;
                    let x = TAU * t / period - phase;
                    // Non-sinusoidal shape with a trend, as the real signal has.
                    x.cos() + 0.3 * (2.0 * x).cos() + 0.002 * t
                })
                .collect();
            let p = step_period(&s, t0, (8.0, 20.0)).unwrap();
            assert!((p.frames - period).abs() < 0.05, "{p:?} vs {period}");
            let expected = (phase / (TAU / period)).rem_euclid(period);
            let got = p.peak_time.rem_euclid(period);
            let err = (got - expected + period / 2.0).rem_euclid(period) - period / 2.0;
            assert!(err.abs() < 0.3, "peak {got} vs {expected}");
        }
    }

    #[test]
    fn masked_samples_do_not_corrupt_the_period() {
        let period = 13.37;
        let mut s: Vec<f64> = (0..90).map(|i| (TAU * i as f64 / period).cos()).collect();
        // A transient (another walker crossing) over frames 30-45.
        for v in &mut s[30..46] {
            *v += 3.0;
        }
        let mut valid = vec![true; 90];
        for v in &mut valid[30..46] {
            *v = false;
        }
        let p = step_period_masked(&s, &valid, 0, (8.0, 20.0)).unwrap();
        assert!((p.frames - period).abs() < 0.1, "{}", p.frames);
    }

    #[test]
    fn too_short_and_flat_signals_are_refused() {
        assert!(matches!(
            step_period(&[1.0; 10], 0, (8.0, 20.0)),
            Err(PeriodIssue::TooShort { .. })
        ));
        let noise: Vec<f64> = (0..80).map(|i| f64::from((i * 7919) % 13) * 0.0).collect();
        assert!(step_period(&noise, 0, (8.0, 20.0)).is_err());
    }
}
