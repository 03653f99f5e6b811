//! Working resolution: the crop and the integer reduction at which the extraction sees a large video, and the
//! exact transform back to source pixels.
//!
//! **In:** the source frame size, a [`WorkingConfig`], and (for the working reduction) where the walker was
//! found in a first, coarse pass. **Out:** a [`Reduction`]: a crop rectangle in source pixels and an integer
//! factor `k`; each working pixel is the mean of a `k` x `k` block of source pixels (ffmpeg's `area` scaler
//! inside the decoder for a video, [`Reduction::apply`] for a frame folder).
//!
//! **Why integer factors.** The working pixel `(i, j)` is centred on the source point
//! `(x0 + (i + 1/2) k - 1/2, y0 + (j + 1/2) k - 1/2)`, the same in x and y, so every point, length and
//! velocity measured at the working resolution maps back exactly ([`Reduction::to_source`]) and angles are
//! unchanged by the transform. The walker is reduced by the largest `k` that keeps it at least
//! [`WorkingConfig::target_height_px`] tall, so the extraction always sees a walker of
//! `target_height_px`-`2 target_height_px` pixels, the size its pixel settings are made for.

use serde::{Deserialize, Serialize};

use crate::io::plane::Plane;

/// Working-resolution settings (`[working]` in a settings file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorkingConfig {
    /// Smallest walker height the reduction keeps, pixels (default 250: the realistic set's walkers are about
    /// 300 px, the size every stage is tuned at). The walker is reduced by the largest integer factor that
    /// keeps it this tall, so it is 250-500 px at the working resolution.
    pub target_height_px: f64,
    /// Frame height of the coarse walker search, pixels (default 360). Frames at least twice this tall are
    /// searched reduced to about this height first; smaller frames are captured as they are, uncropped.
    pub search_height_px: usize,
    /// Margin kept around the walker's path in the crop, fraction of the walker's height (default 0.3: the
    /// stride's reach beyond the averaged body box and the coarse search's uncertainty).
    pub margin: f64,
}

impl Default for WorkingConfig {
    fn default() -> Self {
        Self {
            target_height_px: 250.0,
            search_height_px: 360,
            margin: 0.3,
        }
    }
}

/// A crop of the source frame and an integer reduction of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reduction {
    /// Left edge of the crop, source pixels.
    pub x0: usize,
    /// Top edge of the crop, source pixels.
    pub y0: usize,
    /// Crop width, source pixels (a multiple of `factor`).
    pub width: usize,
    /// Crop height, source pixels (a multiple of `factor`).
    pub height: usize,
    /// Source pixels per working pixel along each axis.
    pub factor: usize,
}

impl Reduction {
    /// The whole `width` x `height` frame reduced by `factor` (the frame trimmed to a multiple of it).
    pub fn whole(width: usize, height: usize, factor: usize) -> Self {
        let k = factor.max(1);
        Self {
            x0: 0,
            y0: 0,
            width: width / k * k,
            height: height / k * k,
            factor: k,
        }
    }

    /// Whether this is the whole `width` x `height` frame at full resolution.
    pub fn is_identity(&self, width: usize, height: usize) -> bool {
        *self == Self::whole(width, height, 1)
    }

    /// Working frame size, pixels.
    pub fn output_size(&self) -> (usize, usize) {
        (self.width / self.factor, self.height / self.factor)
    }

    /// A working-resolution point in source pixels (exact: block centres map to block centres).
    pub fn to_source(&self, p: [f64; 2]) -> [f64; 2] {
        let k = self.factor as f64;
        [
            self.x0 as f64 + (p[0] + 0.5) * k - 0.5,
            self.y0 as f64 + (p[1] + 0.5) * k - 0.5,
        ]
    }

    /// A source point in working pixels (the inverse of [`Self::to_source`]).
    pub fn from_source(&self, p: [f64; 2]) -> [f64; 2] {
        let k = self.factor as f64;
        [
            (p[0] - self.x0 as f64 + 0.5) / k - 0.5,
            (p[1] - self.y0 as f64 + 0.5) / k - 0.5,
        ]
    }

    /// A working-resolution length (or velocity) in source pixels.
    pub fn length_to_source(&self, l: f64) -> f64 {
        l * self.factor as f64
    }

    /// The ffmpeg filter chain that crops and reduces a decoded frame to gray at this reduction.
    pub fn ffmpeg_filter(&self) -> String {
        let (w, h) = self.output_size();
        let crop = format!(
            "crop={}:{}:{}:{}",
            self.width, self.height, self.x0, self.y0
        );
        if self.factor == 1 {
            crop
        } else {
            format!("{crop},scale={w}:{h}:flags=area")
        }
    }

    /// Crops and reduces a source frame: each output pixel the rounded mean of its `k` x `k` block.
    ///
    /// # Panics
    /// If the crop does not lie inside `frame`.
    pub fn apply(&self, frame: &Plane<u8>) -> Plane<u8> {
        assert!(
            self.x0 + self.width <= frame.width() && self.y0 + self.height <= frame.height(),
            "crop outside the frame"
        );
        let k = self.factor;
        let (w, h) = self.output_size();
        let mut sums = vec![0u32; w];
        let mut out = Vec::with_capacity(w * h);
        let half = (k * k / 2) as u32;
        for j in 0..h {
            sums.iter_mut().for_each(|s| *s = 0);
            for y in self.y0 + j * k..self.y0 + (j + 1) * k {
                let row = &frame.row(y)[self.x0..self.x0 + self.width];
                for (s, block) in sums.iter_mut().zip(row.chunks_exact(k)) {
                    *s += block.iter().map(|&v| u32::from(v)).sum::<u32>();
                }
            }
            out.extend(sums.iter().map(|&s| ((s + half) / (k * k) as u32) as u8));
        }
        Plane::from_vec(w, h, out)
    }
}

/// The reduction of the coarse walker search, or `None` when the frame is small enough to be captured as it is
/// (less than twice [`WorkingConfig::search_height_px`] tall).
pub fn search_reduction(width: usize, height: usize, cfg: &WorkingConfig) -> Option<Reduction> {
    let k = height / cfg.search_height_px.max(1);
    (k >= 2).then(|| Reduction::whole(width, height, k))
}

/// Where the coarse search found the walker, in the search's own pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchResult {
    /// Walker height, pixels.
    pub height_px: f64,
    /// Union `[x0, y0, x1, y1]` of the walker's boxes over the sequence, pixels.
    pub extent_px: [f64; 4],
}

/// The working reduction for a walker found by the coarse search `search` at reduction `coarse`, in a
/// `width` x `height` source frame: the walker's path plus [`WorkingConfig::margin`], reduced by the largest
/// integer factor that keeps the walker [`WorkingConfig::target_height_px`] tall.
pub fn working_reduction(
    width: usize,
    height: usize,
    coarse: &Reduction,
    search: &SearchResult,
    cfg: &WorkingConfig,
) -> Reduction {
    let walker_px = coarse.length_to_source(search.height_px);
    let k = ((walker_px / cfg.target_height_px).floor() as usize).max(1);
    let margin = cfg.margin * walker_px;
    let [x0, y0, x1, y1] = search.extent_px;
    let lo = coarse.to_source([x0, y0]);
    let hi = coarse.to_source([x1, y1]);
    // An axis of the crop: aligned to the factor, inside the frame, a whole number of blocks.
    let axis = |lo: f64, hi: f64, size: usize| {
        let start = ((lo - margin).max(0.0) as usize) / k * k;
        let end = ((hi + margin).ceil().max(0.0) as usize).min(size);
        let len = end.saturating_sub(start).div_ceil(k) * k;
        let start = start.min((size / k * k).saturating_sub(len));
        (start, len.min(size / k * k))
    };
    let (cx, cw) = axis(lo[0], hi[0], width);
    let (cy, ch) = axis(lo[1], hi[1], height);
    Reduction {
        x0: cx,
        y0: cy,
        width: cw,
        height: ch,
        factor: k,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_centres_map_back_exactly() {
        let r = Reduction {
            x0: 12,
            y0: 6,
            width: 30,
            height: 18,
            factor: 3,
        };
        assert_eq!(r.to_source([0.0, 0.0]), [13.0, 7.0]);
        assert_eq!(r.to_source([-0.5, -0.5]), [11.5, 5.5]);
        for p in [[0.0, 0.0], [3.25, 7.5], [-2.0, 11.0]] {
            let q = r.from_source(r.to_source(p));
            assert!((q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12);
        }
        assert_eq!(r.output_size(), (10, 6));
        assert_eq!(r.length_to_source(2.5), 7.5);
    }

    #[test]
    fn a_block_mean_is_rounded() {
        let frame = Plane::from_vec(4, 2, vec![0u8, 1, 10, 20, 2, 2, 30, 41]);
        let r = Reduction::whole(4, 2, 2);
        assert_eq!(r.apply(&frame).as_slice(), &[1, 25]);
        let crop = Reduction {
            x0: 2,
            y0: 0,
            width: 2,
            height: 2,
            factor: 1,
        };
        assert_eq!(crop.apply(&frame).as_slice(), &[10, 20, 30, 41]);
        assert_eq!(crop.ffmpeg_filter(), "crop=2:2:2:0");
        assert_eq!(r.ffmpeg_filter(), "crop=4:2:0:0,scale=2:1:flags=area");
    }

    #[test]
    fn small_frames_are_not_searched() {
        let cfg = WorkingConfig::default();
        assert_eq!(search_reduction(720, 576, &cfg), None);
        assert_eq!(
            search_reduction(3840, 2160, &cfg),
            Some(Reduction::whole(3840, 2160, 6))
        );
    }

    #[test]
    fn the_crop_holds_the_path_and_keeps_the_walker_tall_enough() {
        let cfg = WorkingConfig::default();
        let coarse = Reduction::whole(3840, 2160, 6);
        // A 150 px walker at the search resolution is 900 px in the source: reduced 3x to 300 px.
        let search = SearchResult {
            height_px: 150.0,
            extent_px: [100.0, 100.0, 500.0, 330.0],
        };
        let r = working_reduction(3840, 2160, &coarse, &search, &cfg);
        assert_eq!(r.factor, 3);
        assert_eq!(
            (r.x0 % 3, r.y0 % 3, r.width % 3, r.height % 3),
            (0, 0, 0, 0)
        );
        let lo = coarse.to_source([100.0, 100.0]);
        let hi = coarse.to_source([500.0, 330.0]);
        assert!(r.x0 as f64 <= lo[0] - 200.0 && r.y0 as f64 <= lo[1] - 200.0);
        assert!(((r.x0 + r.width) as f64) >= hi[0] + 200.0);
        assert_eq!(r.y0 + r.height, 2160 / 3 * 3, "clipped at the frame's foot");
        // A walker already small is cropped but not reduced.
        let small = SearchResult {
            height_px: 30.0,
            ..search
        };
        assert_eq!(
            working_reduction(3840, 2160, &coarse, &small, &cfg).factor,
            1
        );
    }
}
