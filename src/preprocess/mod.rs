//! Pre-processing: moving edges `E_t` (Wagg & Nixon 2004, "Global Motion and Shape Extraction", Fig. 2a).
//!
//! **In:** a [`Sequence`] of gray frames and a [`PreprocessConfig`]. **Out:** [`MotionEdges`]: per frame, the
//! edge strength where the frame differs from a temporal-median background, so only moving edges remain.
//!
//! **Method.**
//! * Background `B_t`: per-pixel median of the frames within ±[`PreprocessConfig::background_half_window_s`]
//!   of `t` (`docs/method.md` §1.1). It is computed on a key grid every [`PreprocessConfig::background_step_s`]
//!   with a sliding 256-bin histogram per pixel and an incremental median pointer (`background.rs`): each
//!   frame is added and removed once, no sort per pixel per frame.
//! * Foreground `M_t = dilate(|I_t − B_t| > τ)` with τ = [`PreprocessConfig::foreground_threshold`].
//! * Edges: Sobel magnitude / 4 (grey levels of step contrast), kept where `M_t` is set (`edges.rs`).
//!
//! **Storage.** `E_t` is a `u8` plane (0.41 MB a frame at 720x576, 124 MB for 300 frames). The foreground
//! mask is not stored; the key backgrounds are (one plane per key, 1/5 of the frames at the defaults), so
//! [`MotionEdges::foreground`] recomputes `M_t` from the sequence for any stage that needs it.
//!
//! **Deviations.** The paper names neither the edge operator nor the window; these are the `docs/method.md`
//! proposals, with the window widened from ±10-15 frames to ±1 s so that a stance foot (stationary for about
//! 0.6 s, 60 % of a one-second stride) is still removed from the background. Interlaced video is not
//! de-interlaced here.

mod background;
mod edges;

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use background::{key_backgrounds, KeyGrid};
pub use edges::{foreground_mask, moving_edge_frame, moving_edge_frame_with, EdgeScratch};

use crate::io::plane::Plane;
use crate::io::{Sequence, SequenceInfo};

/// Pre-processing settings. Times are in seconds, so the defaults hold at any frame rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PreprocessConfig {
    /// Half-width of the temporal-median window, seconds (default 1.0: ±25 frames at 25 fps). A pixel must be
    /// covered by the walker for less than half the window to be background; a stance foot covers it ~0.6 s.
    pub background_half_window_s: f64,
    /// Spacing of the key backgrounds, seconds (default 0.2: every 5 frames at 25 fps). Frames between keys
    /// use their key's background; the background drifts little in 0.2 s.
    pub background_step_s: f64,
    /// Foreground threshold τ on `|I_t − B_t|`, grey levels (default 20, inside `docs/method.md`'s 15-25).
    pub foreground_threshold: u8,
    /// Dilation radius of the foreground mask, pixels (default 2, `docs/method.md` §1.1): the Sobel kernel's reach
    /// (1 px) plus 1 px, so the edges on both sides of the walker's outline are kept. A property of the edge
    /// operator, not of the walker's size, so it is in pixels.
    pub dilate_px: usize,
    /// The median takes every `background_sample`-th frame of its window (default 1: every frame). 2 halves
    /// the histogram work (at 25 fps a ±1 s window still holds 26 frames) but costs the rigid model accuracy
    /// in clutter (docs/method.md 0.1), so the default keeps every frame.
    pub background_sample: usize,
}

impl Default for PreprocessConfig {
    fn default() -> Self {
        Self {
            background_half_window_s: 1.0,
            background_step_s: 0.2,
            foreground_threshold: 20,
            dilate_px: 2,
            background_sample: 1,
        }
    }
}

/// Moving-edge images `E_t` of a sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionEdges {
    /// Size, rate and length of the source sequence.
    pub info: SequenceInfo,
    /// `E_t`, one plane per frame: Sobel magnitude / 4 in grey levels of contrast (0-255), 0 off the foreground.
    pub strength: Vec<Plane<u8>>,
    /// Key backgrounds (temporal medians); empty when the edges did not come from [`moving_edges`].
    pub backgrounds: Vec<Plane<u8>>,
    /// Frames per key background: frame `t` used `backgrounds[t / background_step]`.
    pub background_step: usize,
    /// Foreground threshold τ used (grey levels).
    pub foreground_threshold: u8,
    /// Foreground dilation radius used (pixels).
    pub dilate_px: usize,
}

impl MotionEdges {
    /// Wraps edge planes that come from elsewhere (no backgrounds, so [`Self::foreground`] returns `None`).
    pub fn from_strength(info: SequenceInfo, strength: Vec<Plane<u8>>) -> Self {
        Self {
            info,
            strength,
            backgrounds: Vec::new(),
            background_step: 1,
            foreground_threshold: 0,
            dilate_px: 0,
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.strength.len()
    }

    /// True when there are no frames.
    pub fn is_empty(&self) -> bool {
        self.strength.is_empty()
    }

    /// Background used for frame `t`, if backgrounds were kept.
    pub fn background(&self, t: usize) -> Option<&Plane<u8>> {
        let k = (t / self.background_step.max(1)).min(self.backgrounds.len().checked_sub(1)?);
        self.backgrounds.get(k)
    }

    /// Foreground mask `M_t` (0/1, dilated) of frame `t`, recomputed from the sequence the edges came from.
    pub fn foreground(&self, seq: &Sequence, t: usize) -> Option<Plane<u8>> {
        let frame = seq.gray.get(t)?;
        let bg = self.background(t)?;
        Some(foreground_mask(
            frame,
            bg,
            self.foreground_threshold,
            self.dilate_px,
        ))
    }
}

/// A problem with pre-processing input or settings.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PreprocessError {
    /// No frames.
    #[error("the sequence has no frames")]
    Empty,
    /// Frames of different sizes, or a frame that does not match the sequence info.
    #[error("frame {index} is {found_w}x{found_h} but the sequence is {width}x{height}")]
    SizeMismatch {
        /// The frame.
        index: usize,
        /// Its width.
        found_w: usize,
        /// Its height.
        found_h: usize,
        /// The sequence width.
        width: usize,
        /// The sequence height.
        height: usize,
    },
    /// A frame rate that is not positive.
    #[error("invalid frame rate {0}: it must be a positive number of frames per second")]
    BadFps(f64),
    /// A setting out of range.
    #[error("invalid pre-processing setting `{name}` = {value}: {reason}")]
    BadConfig {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is allowed.
        reason: &'static str,
    },
}

/// Computes the moving-edge images of `seq` (see the module docs).
///
/// # Errors
/// An empty sequence, frames of mismatched size, a non-positive frame rate or a setting out of range.
pub fn moving_edges(
    seq: &Sequence,
    config: &PreprocessConfig,
) -> Result<MotionEdges, PreprocessError> {
    let frames = &seq.gray;
    let first = frames.first().ok_or(PreprocessError::Empty)?;
    let (width, height) = (first.width(), first.height());
    for (index, f) in frames.iter().enumerate() {
        if f.width() != width || f.height() != height {
            return Err(PreprocessError::SizeMismatch {
                index,
                found_w: f.width(),
                found_h: f.height(),
                width,
                height,
            });
        }
    }
    let fps = seq.info.fps;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(PreprocessError::BadFps(fps));
    }
    for (name, value) in [
        ("background_half_window_s", config.background_half_window_s),
        ("background_step_s", config.background_step_s),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(PreprocessError::BadConfig {
                name,
                value,
                reason: "it must be a positive number of seconds",
            });
        }
    }
    let n = frames.len();
    let half = (config.background_half_window_s * fps).round().max(1.0) as usize;
    if 2 * half + 1 > usize::from(u16::MAX) {
        return Err(PreprocessError::BadConfig {
            name: "background_half_window_s",
            value: config.background_half_window_s,
            reason: "the window must hold fewer than 65535 frames",
        });
    }
    let step = ((config.background_step_s * fps).round() as usize).clamp(1, n);
    let grid = KeyGrid::sampled(n, step, half, config.background_sample.max(1));
    let backgrounds = key_backgrounds(frames, &grid);
    let strength: Vec<Plane<u8>> = frames
        .par_iter()
        .enumerate()
        .map_init(EdgeScratch::default, |scratch, (t, f)| {
            moving_edge_frame_with(
                f,
                &backgrounds[grid.key_of(t)],
                config.foreground_threshold,
                config.dilate_px,
                scratch,
            )
        })
        .collect();
    let mut info = seq.info.clone();
    info.frames = n;
    info.width = width;
    info.height = height;
    Ok(MotionEdges {
        info,
        strength,
        backgrounds,
        background_step: step,
        foreground_threshold: config.foreground_threshold,
        dilate_px: config.dilate_px,
    })
}

/// Measured throughput of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Throughput {
    /// Frames processed per run.
    pub frames: usize,
    /// Best wall time of one run, seconds.
    pub seconds: f64,
    /// `frames / seconds`.
    pub frames_per_second: f64,
}

impl Throughput {
    /// Throughput from the best of `runs` timings of `f` over `frames` frames.
    pub fn measure<E>(
        frames: usize,
        runs: usize,
        mut f: impl FnMut() -> Result<(), E>,
    ) -> Result<Self, E> {
        let mut best = f64::INFINITY;
        for _ in 0..runs.max(1) {
            let start = Instant::now();
            f()?;
            best = best.min(start.elapsed().as_secs_f64());
        }
        Ok(Self {
            frames,
            seconds: best,
            frames_per_second: frames as f64 / best.max(1e-12),
        })
    }
}

/// Benchmark entry point: best of `runs` timings of [`moving_edges`] on `seq`.
///
/// # Errors
/// As [`moving_edges`].
pub fn benchmark(
    seq: &Sequence,
    config: &PreprocessConfig,
    runs: usize,
) -> Result<Throughput, PreprocessError> {
    Throughput::measure(seq.gray.len(), runs, || moving_edges(seq, config).map(drop))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::test_walker::{TestScene, TestWalker};

    #[test]
    fn walker_edges_survive_and_static_clutter_does_not() {
        let scene = TestScene {
            clutter: true,
            ..TestScene::default()
        };
        let seq = scene.render();
        let edges = moving_edges(&seq, &PreprocessConfig::default()).unwrap();
        assert_eq!(edges.len(), seq.gray.len());
        let t = seq.gray.len() / 2;
        let e = &edges.strength[t];
        let TestWalker { x, .. } = scene.walker_at(t as f64);
        let (x0, x1) = (x - scene.height * 0.3, x + scene.height * 0.3);
        let (mut inside, mut outside) = (0u64, 0u64);
        for row in e.rows() {
            for (xi, &v) in row.iter().enumerate() {
                if (xi as f64) >= x0 && (xi as f64) <= x1 {
                    inside += u64::from(v);
                } else {
                    outside += u64::from(v);
                }
            }
        }
        assert!(
            inside > 20 * outside.max(1),
            "walker {inside} vs clutter {outside}"
        );
        let fg = edges.foreground(&seq, t).unwrap();
        assert!(fg.as_slice().contains(&1));
    }

    #[test]
    fn bad_inputs_are_named() {
        let mut seq = TestScene::default().render();
        seq.info.fps = 0.0;
        assert_eq!(
            moving_edges(&seq, &PreprocessConfig::default()),
            Err(PreprocessError::BadFps(0.0))
        );
        seq.info.fps = 25.0;
        seq.gray[3] = Plane::new(4, 4);
        let err = moving_edges(&seq, &PreprocessConfig::default()).unwrap_err();
        assert!(err.to_string().contains("frame 3 is 4x4"), "{err}");
        seq.gray.clear();
        assert_eq!(
            moving_edges(&seq, &PreprocessConfig::default()),
            Err(PreprocessError::Empty)
        );
    }
}
