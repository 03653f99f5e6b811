//! Temporal-median background on a key-frame grid, by a sliding 256-bin histogram per pixel.
//!
//! For key `k` the background is the per-pixel (lower) median of the gray frames in a window of `2K+1` frames
//! around the key's centre frame. The window is shifted, not shortened, at the ends of the sequence, so every
//! median is over the same number of frames (the whole sequence when it is shorter than the window).
//!
//! Cost: every frame is added to and removed from each pixel's histogram once (two increments), and the median
//! is moved incrementally from the previous key's (Huang's running-median pointer), so the work is `O(N·W·H)`
//! plus a small amount per key, not a sort per pixel per frame. Rows are independent and run in parallel; one
//! row's histograms (`width·256` `u16` counts, 368 KB at 720 px) stay in the L2 cache.

use rayon::prelude::*;

use crate::io::plane::Plane;

/// Which frames each key background is computed from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyGrid {
    /// Frames in the sequence.
    pub frames: usize,
    /// Frames per key: frame `t` uses key `t / step`.
    pub step: usize,
    /// Inclusive frame window `[lo, hi]` of each key.
    pub windows: Vec<(usize, usize)>,
    /// The median takes the frames `t` of a window with `t % sample == 0` (1: every frame).
    pub sample: usize,
}

impl KeyGrid {
    /// Keys every `step` frames; each key's window is `2·half+1` frames centred on the middle of its step,
    /// shifted to stay inside `0..frames`.
    ///
    /// # Panics
    /// If `frames == 0` or `step == 0`.
    pub fn new(frames: usize, step: usize, half: usize) -> Self {
        Self::sampled(frames, step, half, 1)
    }

    /// As [`KeyGrid::new`], the median taking every `sample`-th frame (by frame number) of each window;
    /// `sample` is capped at the window length so every window holds at least one frame.
    ///
    /// # Panics
    /// If `frames == 0`, `step == 0` or `sample == 0`.
    pub fn sampled(frames: usize, step: usize, half: usize, sample: usize) -> Self {
        assert!(
            frames > 0 && step > 0 && sample > 0,
            "key grid needs frames, a step and a sample"
        );
        let keys = frames.div_ceil(step);
        let len = (2 * half + 1).min(frames);
        let windows = (0..keys)
            .map(|k| {
                let centre = (k * step + step / 2).min(frames - 1);
                let lo = centre.saturating_sub(len / 2).min(frames - len);
                (lo, lo + len - 1)
            })
            .collect();
        Self {
            frames,
            step,
            windows,
            sample: sample.min(len),
        }
    }

    /// Whether frame `t` enters the medians.
    fn used(&self, t: usize) -> bool {
        t.is_multiple_of(self.sample)
    }

    /// Key used by frame `t`.
    pub fn key_of(&self, t: usize) -> usize {
        (t / self.step).min(self.windows.len() - 1)
    }
}

/// Pixels whose histograms are updated together: 64 histograms of 256 `u16` counts are 32 KB, inside a
/// 48 KB L1 data cache, where a whole 720-pixel row's (368 KB) only fits L2. Measured at 720x576, 100
/// frames: the histogram updates took 12 % of the whole capture with whole rows.
const TILE: usize = 64;

/// Per-pixel running median state for one tile of a row.
struct RowMedian {
    hist: Vec<u16>,
    median: Vec<u8>,
    below: Vec<u16>,
}

impl RowMedian {
    fn new(width: usize) -> Self {
        Self {
            hist: vec![0; width * 256],
            median: vec![0; width],
            below: vec![0; width],
        }
    }

    fn reset(&mut self) {
        self.hist.fill(0);
        self.median.fill(0);
        self.below.fill(0);
    }

    fn add(&mut self, row: &[u8]) {
        self.update(row, u16::wrapping_add);
    }

    fn remove(&mut self, row: &[u8]) {
        self.update(row, u16::wrapping_sub);
    }

    /// Adds (`op` = add) or removes (`op` = sub) one frame's row: its bin, and the below-median count.
    #[inline(always)]
    fn update(&mut self, row: &[u8], op: fn(u16, u16) -> u16) {
        // Fixed-size 256-bin histograms: a `u8` index is in bounds by type, so no bounds checks.
        let (hist, _) = self.hist.as_chunks_mut::<256>();
        let pixels = hist
            .iter_mut()
            .zip(row)
            .zip(&self.median)
            .zip(&mut self.below);
        for (((h, &v), m), b) in pixels {
            h[usize::from(v)] = op(h[usize::from(v)], 1);
            *b = op(*b, u16::from(v < *m));
        }
    }

    /// Moves every pixel's pointer to the sample of rank `rank` (0-based) and writes the medians to `out`.
    fn settle(&mut self, rank: u16, out: &mut [u8]) {
        let pixels = self
            .hist
            .chunks_exact(256)
            .zip(self.median.iter_mut().zip(self.below.iter_mut()))
            .zip(out.iter_mut());
        for ((h, (med, bel)), o) in pixels {
            let mut m = *med as usize;
            let mut below = *bel;
            while below > rank {
                m -= 1;
                below -= h[m];
            }
            while below + h[m] <= rank {
                below += h[m];
                m += 1;
            }
            *med = m as u8;
            *bel = below;
            *o = m as u8;
        }
    }
}

/// Key backgrounds: `grid.windows.len()` planes, the per-pixel lower median of each key's window.
///
/// # Panics
/// If `frames` is empty or shorter than `grid.frames`, or the frames differ in size.
pub fn key_backgrounds(frames: &[Plane<u8>], grid: &KeyGrid) -> Vec<Plane<u8>> {
    let (width, height) = (frames[0].width(), frames[0].height());
    assert!(
        frames.len() >= grid.frames,
        "fewer frames than the key grid"
    );
    let keys = grid.windows.len();
    let (lo0, hi0) = grid.windows[0];
    // Lower-median rank of each key's sampled frames.
    let ranks: Vec<u16> = grid
        .windows
        .iter()
        .map(|&(lo, hi)| (((lo..=hi).filter(|&t| grid.used(t)).count() - 1) / 2) as u16)
        .collect();
    // One buffer per row: the row of every key background, key-major.
    let middle = (lo0..=hi0)
        .filter(|&t| grid.used(t))
        .nth(usize::from(ranks[0]))
        .unwrap_or(lo0);
    let rows: Vec<Vec<u8>> = (0..height)
        .into_par_iter()
        .map_init(
            || RowMedian::new(TILE.min(width)),
            |state, y| {
                let mut out = vec![0u8; keys * width];
                // The row in tiles whose histograms fit the L1 cache, each through every key.
                for x0 in (0..width).step_by(TILE) {
                    let x1 = (x0 + TILE).min(width);
                    let row = |t: usize| &frames[t].row(y)[x0..x1];
                    state.reset();
                    // Start each pixel's median pointer at its value in the first window's middle frame,
                    // not at 0: the adds below count the samples under the pointer, and the first settle
                    // then only walks from there to the median (a few bins where the pixel is background)
                    // instead of up from black (about 130 bins a pixel).
                    state.median[..x1 - x0].copy_from_slice(row(middle));
                    for t in (lo0..=hi0).filter(|&t| grid.used(t)) {
                        state.add(row(t));
                    }
                    let (mut lo, mut hi) = (lo0, hi0);
                    for (k, &(wlo, whi)) in grid.windows.iter().enumerate() {
                        while hi < whi {
                            hi += 1;
                            if grid.used(hi) {
                                state.add(row(hi));
                            }
                        }
                        while lo < wlo {
                            if grid.used(lo) {
                                state.remove(row(lo));
                            }
                            lo += 1;
                        }
                        state.settle(ranks[k], &mut out[k * width + x0..k * width + x1]);
                    }
                }
                out
            },
        )
        .collect();
    (0..keys)
        .map(|k| {
            let mut data = Vec::with_capacity(width * height);
            for row in &rows {
                data.extend_from_slice(&row[k * width..(k + 1) * width]);
            }
            Plane::from_vec(width, height, data)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_windows_keep_their_length_at_the_ends() {
        let g = KeyGrid::new(20, 4, 3);
        assert_eq!(g.windows.len(), 5);
        assert!(g.windows.iter().all(|&(lo, hi)| hi - lo == 6 && hi < 20));
        assert_eq!(g.windows[0], (0, 6));
        assert_eq!(g.key_of(19), 4);
        let short = KeyGrid::new(3, 2, 10);
        assert!(short.windows.iter().all(|&w| w == (0, 2)));
    }

    #[test]
    fn median_ignores_a_passing_object() {
        let frames: Vec<Plane<u8>> = (0..9)
            .map(|t| {
                let mut p = Plane::filled(6, 2, 50u8);
                p.row_mut(0)[t % 6] = 250;
                p
            })
            .collect();
        let bg = key_backgrounds(&frames, &KeyGrid::new(9, 3, 4));
        assert!(bg.iter().all(|b| b.as_slice().iter().all(|&v| v == 50)));
    }

    mod proptests {
        use proptest::prelude::*;

        use super::super::*;

        fn naive(frames: &[Plane<u8>], grid: &KeyGrid, k: usize, x: usize, y: usize) -> u8 {
            let (lo, hi) = grid.windows[k];
            let mut v: Vec<u8> = (lo..=hi)
                .filter(|t| t % grid.sample == 0)
                .map(|t| frames[t].get(x, y).unwrap())
                .collect();
            v.sort_unstable();
            v[(v.len() - 1) / 2]
        }

        proptest! {
            #[test]
            fn matches_a_sort_per_pixel(
                n in 1usize..24, step in 1usize..6, half in 0usize..8,
                // Widths past two tiles (`TILE`) as well as narrow ones.
                w in prop_oneof![1usize..7, 2 * TILE - 3..2 * TILE + 9], h in 1usize..4,
                seed in any::<u64>(), levels in 2u32..256,
                sample in 1usize..4,
            ) {
                let mut s = seed | 1;
                let frames: Vec<Plane<u8>> = (0..n).map(|_| {
                    let data = (0..w * h).map(|_| {
                        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
                        ((s % u64::from(levels)) * 255 / u64::from(levels - 1).max(1)) as u8
                    }).collect();
                    Plane::from_vec(w, h, data)
                }).collect();
                let grid = KeyGrid::sampled(n, step, half, sample);
                let bg = key_backgrounds(&frames, &grid);
                for (k, b) in bg.iter().enumerate() {
                    for y in 0..h {
                        for x in 0..w {
                            prop_assert_eq!(b.get(x, y).unwrap(), naive(&frames, &grid, k, x, y));
                        }
                    }
                }
            }
        }
    }
}
