//! Zero-lag low-pass filtering of a capture's angles and 2-D joints.
//!
//! **In:** a [`Capture`] as assembled and a [`FilterConfig`]. **Out:** the same capture with every angle
//! (`hip_deg`, `knee_deg`, `ankle_deg`, `pelvis_rotation_deg`) and every 2-D point (`pelvis_px`, the legs'
//! `joints_px`) low-passed, the unfiltered values kept in each frame's `raw`, and the filter written to
//! `extras.filter`. Contours and confidences are left alone.
//!
//! The filter is the one gait laboratories use (Winter, *Biomechanics and Motor Control of Human Movement*,
//! 4th ed., section 2.2.4.4): a second-order Butterworth low-pass run forwards and then backwards, so the
//! phase shifts cancel (zero lag) and the pair is fourth order in amplitude. A forward-backward pair is
//! attenuated twice, so its -3 dB point falls below the single pass's; the single pass is designed at
//! `cutoff_hz / C` with Winter's correction `C = (2^(1/2) - 1)^(1/4) = 0.802`, which puts the pair's -3 dB
//! point at `cutoff_hz`. The digital coefficients come from the bilinear transform with pre-warping.
//!
//! Edges: each run of consecutive captured frames is filtered on its own (a gap is never bridged). The run is
//! padded at each end by its odd reflection about the end sample (`2 x[0] - x[k]`, as SciPy's `filtfilt`
//! does), `pad` samples long (one period of the cutoff frequency, at least [`MIN_PAD`] samples, at most the
//! run's length less one), and each pass starts in the steady state of its first padded sample, so a run that
//! starts on a slope neither rings nor is pulled towards zero (a line comes out within 0.03 % of its rise per
//! frame). Runs shorter than [`MIN_RUN`] frames are left
//! raw.

use serde::{Deserialize, Serialize};
use serde_json::json;

use super::{Capture, FrameRecord, RawFrame};

/// The shortest run of consecutive frames that is filtered; shorter runs have too little signal to reflect.
pub const MIN_RUN: usize = 4;
/// The fewest padding samples at each end of a run (SciPy's default for a second-order section, 3 x 3).
pub const MIN_PAD: usize = 9;
/// Winter's correction of a second-order Butterworth run twice: `(2^(1/2) - 1)^(1/4)`.
pub fn winter_correction() -> f64 {
    (2f64.sqrt() - 1.0).powf(0.25)
}
/// Highest designed single-pass cutoff, as a fraction of the Nyquist frequency: above it the bilinear
/// pre-warp diverges and the filter would pass everything anyway.
pub const MAX_NYQUIST_FRACTION: f64 = 0.95;

/// The low-pass filter's settings (`[filter]` in a settings file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterConfig {
    /// Whether to filter at all (`--no-filter` turns it off).
    pub enabled: bool,
    /// The -3 dB frequency of the zero-lag pair, Hz (`--filter-hz`). 6 Hz keeps walking's joint angles
    /// (whose power lies below about 6 Hz, Winter) and removes the frame-to-frame jitter of the fit.
    pub cutoff_hz: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            cutoff_hz: 6.0,
        }
    }
}

/// A second-order IIR section, `y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    /// Feed-forward coefficients.
    pub b: [f64; 3],
    /// Feedback coefficients `a1`, `a2` (`a0` = 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// The second-order Butterworth low-pass at `cutoff_hz` for samples at `fps`, or `None` when the cutoff
    /// is not below [`MAX_NYQUIST_FRACTION`] of the Nyquist frequency (or not positive).
    pub fn butterworth(cutoff_hz: f64, fps: f64) -> Option<Self> {
        let nyquist = fps / 2.0;
        if !(cutoff_hz > 0.0 && fps > 0.0 && cutoff_hz < MAX_NYQUIST_FRACTION * nyquist) {
            return None;
        }
        // Pre-warped analogue cutoff, in units of the bilinear transform's 2 / T.
        let k = (std::f64::consts::PI * cutoff_hz / fps).tan();
        let k2 = k * k;
        let q = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + q * k + k2);
        let b0 = k2 * norm;
        Some(Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k2 - 1.0) * norm, (1.0 - q * k + k2) * norm],
        })
    }

    /// One causal pass over `x`, started in the steady state of `x[0]` (unit gain at DC).
    fn pass(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else { return };
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for v in x.iter_mut() {
            let x0 = *v;
            let y0 =
                self.b[0] * x0 + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            *v = y0;
        }
    }

    /// Forwards then backwards over `x` with odd-reflection padding of `pad` samples at each end
    /// (clipped to `x.len() - 1`); `x` is replaced by the zero-lag result.
    pub fn filtfilt(&self, x: &mut [f64], pad: usize) {
        let n = x.len();
        if n < 2 {
            return;
        }
        let pad = pad.min(n - 1);
        let mut buf = Vec::with_capacity(n + 2 * pad);
        buf.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
        buf.extend_from_slice(x);
        buf.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
        self.pass(&mut buf);
        buf.reverse();
        self.pass(&mut buf);
        buf.reverse();
        x.copy_from_slice(&buf[pad..pad + n]);
    }
}

/// Padding for a cutoff: one period of the cutoff frequency in samples, at least [`MIN_PAD`].
pub fn pad_samples(cutoff_hz: f64, fps: f64) -> usize {
    ((fps / cutoff_hz).ceil() as usize).max(MIN_PAD)
}

/// Every filtered scalar of a frame, in a fixed order: the accessor pairs read and write one value.
fn scalars(f: &mut FrameRecord) -> Vec<&mut f64> {
    let mut out: Vec<&mut f64> = vec![&mut f.pelvis_rotation_deg];
    let [px, py] = &mut f.pelvis_px;
    out.push(px);
    out.push(py);
    for leg in [&mut f.legs.left, &mut f.legs.right] {
        out.push(&mut leg.hip_deg);
        out.push(&mut leg.knee_deg);
        out.push(&mut leg.ankle_deg);
        for p in leg.joints_px.points_mut() {
            let [x, y] = p;
            out.push(x);
            out.push(y);
        }
    }
    out
}

/// Runs of consecutive frame indices, as half-open ranges of `per_frame`.
fn runs(frames: &[FrameRecord]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=frames.len() {
        if i == frames.len() || frames[i].index != frames[i - 1].index + 1 {
            out.push(start..i);
            start = i;
        }
    }
    out
}

/// Filters `capture` in place as the module describes; does nothing (and records nothing) when the filter is
/// off. When the capture's frame rate cannot carry the cutoff, the values stay raw and `extras.filter` says so.
pub fn apply(capture: &mut Capture, cfg: &FilterConfig) {
    if !cfg.enabled || capture.per_frame.is_empty() {
        return;
    }
    let fps = capture.source.fps;
    let design = cfg.cutoff_hz / winter_correction();
    let Some(section) = Biquad::butterworth(design, fps) else {
        capture.extras.other.insert(
            "filter".into(),
            json!({
                "type": "none",
                "reason": format!(
                    "a {} Hz cutoff needs more than {:.1} frames per second; the values are unfiltered",
                    cfg.cutoff_hz,
                    2.0 * design / MAX_NYQUIST_FRACTION
                ),
            }),
        );
        return;
    };
    let pad = pad_samples(cfg.cutoff_hz, fps);
    for f in &mut capture.per_frame {
        f.raw = Some(RawFrame::of(f));
    }
    for run in runs(&capture.per_frame) {
        let frames = &mut capture.per_frame[run];
        if frames.len() < MIN_RUN {
            continue;
        }
        let width = scalars(&mut frames[0]).len();
        let mut series: Vec<Vec<f64>> = vec![Vec::with_capacity(frames.len()); width];
        for f in frames.iter_mut() {
            for (s, v) in series.iter_mut().zip(scalars(f)) {
                s.push(*v);
            }
        }
        for s in &mut series {
            section.filtfilt(s, pad);
        }
        for (i, f) in frames.iter_mut().enumerate() {
            for (s, v) in series.iter().zip(scalars(f)) {
                *v = s[i];
            }
        }
    }
    capture.extras.other.insert(
        "filter".into(),
        json!({
            "type": "butterworth low-pass, forward-backward (zero lag)",
            "cutoff_hz": cfg.cutoff_hz,
            "order_per_pass": 2,
            "passes": 2,
            "single_pass_cutoff_hz": design,
            "padding": "odd reflection",
            "pad_frames": pad,
            "min_run_frames": MIN_RUN,
        }),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize, fps: f64, hz: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (std::f64::consts::TAU * hz * i as f64 / fps + phase).sin())
            .collect()
    }

    /// The zero-lag pair's gain at `hz`, measured on a long sine away from the ends.
    fn gain(cutoff: f64, fps: f64, hz: f64) -> f64 {
        let s = Biquad::butterworth(cutoff / winter_correction(), fps).unwrap();
        let mut x = sine(2000, fps, hz, 0.3);
        s.filtfilt(&mut x, pad_samples(cutoff, fps));
        x[500..1500].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn the_pair_is_minus_3_db_at_the_cutoff_and_passes_walking() {
        let g = gain(6.0, 100.0, 6.0);
        assert!((g - 0.5f64.sqrt()).abs() < 0.02, "gain at cutoff {g}");
        assert!(gain(6.0, 100.0, 1.0) > 0.99);
        // Fourth order in amplitude: about 1/50 at 20 Hz.
        assert!(gain(6.0, 100.0, 20.0) < 0.02);
    }

    #[test]
    fn has_no_lag_and_keeps_a_ramp_at_the_edges() {
        let s = Biquad::butterworth(6.0 / winter_correction(), 25.0).unwrap();
        // A slow sine keeps its phase and amplitude: no lag, so the filtered curve lies on the original.
        let x = sine(100, 25.0, 0.5, 0.0);
        let mut y = x.clone();
        s.filtfilt(&mut y, pad_samples(6.0, 25.0));
        let worst = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst < 1e-3, "{worst}");
        // A straight line passes nearly unchanged, ends included (odd reflection continues it; what is left is
        // the start-up of each pass, decayed over the padding).
        let mut ramp: Vec<f64> = (0..30).map(|i| 10.0 + 3.0 * i as f64).collect();
        let want = ramp.clone();
        s.filtfilt(&mut ramp, pad_samples(6.0, 25.0));
        for (a, b) in ramp.iter().zip(&want) {
            assert!((a - b).abs() < 1e-2, "{a} vs {b}");
        }
    }

    #[test]
    fn refuses_a_cutoff_the_frame_rate_cannot_carry() {
        assert!(Biquad::butterworth(12.0, 25.0).is_none());
        assert!(Biquad::butterworth(0.0, 25.0).is_none());
        assert!(Biquad::butterworth(6.0, 25.0).is_some());
    }
}
