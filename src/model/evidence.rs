//! Edge evidence for model fitting: each frame's moving-edge strength, cropped to a region around the walker
//! and smoothed, so that a model line near an edge still gathers votes (a wider basin of attraction).
//!
//! Cropping keeps memory proportional to the walker's size rather than the frame's (a walker 300 px tall in a
//! 720 x 576 frame needs about a fifth of it).

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::io::plane::Plane;

/// An axis-aligned pixel rectangle, `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rect {
    /// Left column.
    pub x0: usize,
    /// Top row.
    pub y0: usize,
    /// One past the right column.
    pub x1: usize,
    /// One past the bottom row.
    pub y1: usize,
}

impl Rect {
    /// A rectangle around `centre` of half sizes `hw`, `hh`, clipped to a `width` x `height` image.
    pub fn around(centre: DVec2, hw: f64, hh: f64, width: usize, height: usize) -> Self {
        let clip = |v: f64, max: usize| v.clamp(0.0, max as f64) as usize;
        Self {
            x0: clip((centre.x - hw).floor(), width),
            y0: clip((centre.y - hh).floor(), height),
            x1: clip((centre.x + hw).ceil(), width),
            y1: clip((centre.y + hh).ceil(), height),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0)
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.y1.saturating_sub(self.y0)
    }
}

/// One frame's smoothed evidence over its region.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameEvidence {
    /// Where the crop sits in the frame.
    pub rect: Rect,
    /// Smoothed edge strength in [0, 1] over `rect`.
    pub plane: Plane<f32>,
    /// Largest value of `plane`.
    pub max: f32,
}

impl FrameEvidence {
    /// Smoothed strength at frame coordinates `p` (0 outside the crop).
    pub fn sample(&self, p: DVec2) -> f32 {
        self.plane.sample_bilinear(
            (p.x - self.rect.x0 as f64) as f32,
            (p.y - self.rect.y0 as f64) as f32,
        )
    }
}

/// Horizontal then vertical box blur of radius `r`, twice (close to a Gaussian of sigma about
/// `r * 0.8`), over a row-major plane, using running sums so the cost does not grow with `r`. Borders
/// replicate the edge pixel.
///
/// The vertical pass keeps one running sum per column and walks down the rows, so its inner loop runs
/// along a row slice (contiguous, vectorised) instead of transposing the plane.
pub fn box_blur(src: &Plane<f32>, r: usize) -> Plane<f32> {
    let mut scratch = BlurScratch::default();
    let mut a = src.clone();
    box_blur_in_place(&mut a, r, &mut scratch);
    a
}

/// Buffers [`box_blur_in_place`] reuses from call to call.
#[derive(Default)]
pub struct BlurScratch {
    plane: Plane<f32>,
    column_sums: Vec<f32>,
}

/// [`box_blur`] of `p` in place, with scratch buffers kept by the caller (no allocation per frame once they
/// are large enough).
pub fn box_blur_in_place(p: &mut Plane<f32>, r: usize, scratch: &mut BlurScratch) {
    if r == 0 || p.width() == 0 || p.height() == 0 {
        return;
    }
    scratch.plane.reset(p.width(), p.height(), 0.0);
    scratch.column_sums.resize(p.width(), 0.0);
    for _ in 0..2 {
        blur_rows(p, r, &mut scratch.plane);
        blur_columns(&scratch.plane, r, &mut scratch.column_sums, p);
    }
}

/// Rows filtered together by [`blur_rows`]: each row's running sum is a chain of dependent additions, so
/// several rows side by side keep the adder busy.
const ROWS_AT_ONCE: usize = 8;

/// Box filter of radius `r` along each row of `src` into `dst`.
fn blur_rows(src: &Plane<f32>, r: usize, dst: &mut Plane<f32>) {
    let w = src.width();
    let norm = 1.0 / (2 * r + 1) as f32;
    let mut src_rows = src.as_slice().chunks_exact(ROWS_AT_ONCE * w);
    let mut dst_rows = dst.as_mut_slice().chunks_exact_mut(ROWS_AT_ONCE * w);
    for (s, d) in (&mut src_rows).zip(&mut dst_rows) {
        let rows: [&[f32]; ROWS_AT_ONCE] = std::array::from_fn(|l| &s[l * w..(l + 1) * w]);
        let mut sums = [0.0f32; ROWS_AT_ONCE];
        for i in 0..=r {
            for (sum, row) in sums.iter_mut().zip(&rows) {
                *sum += row[i.min(w - 1)];
            }
        }
        for (sum, row) in sums.iter_mut().zip(&rows) {
            *sum += row[0] * r as f32;
        }
        for x in 0..w {
            let (add, sub) = ((x + r + 1).min(w - 1), x.saturating_sub(r));
            for (l, (sum, row)) in sums.iter_mut().zip(&rows).enumerate() {
                d[l * w + x] = *sum * norm;
                *sum += row[add] - row[sub];
            }
        }
    }
    for (row, out) in src_rows
        .remainder()
        .chunks_exact(w)
        .zip(dst_rows.into_remainder().chunks_exact_mut(w))
    {
        let mut sum: f32 = 0.0;
        for i in 0..=r {
            sum += row[i.min(w - 1)];
        }
        sum += row[0] * r as f32;
        for (x, d) in out.iter_mut().enumerate() {
            *d = sum * norm;
            sum += row[(x + r + 1).min(w - 1)] - row[x.saturating_sub(r)];
        }
    }
}

/// Box filter of radius `r` down each column of `src` into `dst`; `acc` is scratch of the row width.
fn blur_columns(src: &Plane<f32>, r: usize, acc: &mut [f32], dst: &mut Plane<f32>) {
    let h = src.height();
    let norm = 1.0 / (2 * r + 1) as f32;
    acc.fill(0.0);
    for i in 0..=r {
        for (s, &v) in acc.iter_mut().zip(src.row(i.min(h - 1))) {
            *s += v;
        }
    }
    for (s, &v) in acc.iter_mut().zip(src.row(0)) {
        *s += v * r as f32;
    }
    for y in 0..h {
        for (d, &s) in dst.row_mut(y).iter_mut().zip(acc.iter()) {
            *d = s * norm;
        }
        let (add, sub) = (
            src.row((y + r + 1).min(h - 1)),
            src.row(y.saturating_sub(r)),
        );
        for ((s, &a), &b) in acc.iter_mut().zip(add).zip(sub) {
            *s += a - b;
        }
    }
}

/// Crops and smooths each frame's edge strength (`u8`, as the pre-processing stores it).
pub fn build(strength: &[&Plane<u8>], rects: &[Rect], blur_radius: usize) -> Vec<FrameEvidence> {
    strength
        .par_iter()
        .zip(rects.par_iter())
        .map_init(BlurScratch::default, |scratch, (e, rect)| {
            let mut crop = Plane::new(rect.width().max(1), rect.height().max(1));
            for (y, dst) in crop.rows_mut().enumerate() {
                if rect.y0 + y >= e.height() || rect.width() == 0 {
                    break;
                }
                let row = &e.row(rect.y0 + y)[rect.x0..rect.x1];
                for (d, &s) in dst.iter_mut().zip(row) {
                    *d = f32::from(s) / 255.0;
                }
            }
            let mut plane = crop;
            box_blur_in_place(&mut plane, blur_radius, scratch);
            let max = plane.as_slice().iter().copied().fold(0.0f32, f32::max);
            FrameEvidence {
                rect: *rect,
                plane,
                max,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_preserves_mass_and_spreads_a_line() {
        let mut p = Plane::new(41, 21);
        for y in 0..21 {
            p.row_mut(y)[20] = 1.0;
        }
        let b = box_blur(&p, 3);
        let total: f32 = b.as_slice().iter().sum();
        assert!((total - 21.0).abs() < 1e-3, "{total}");
        assert!(
            b.row(10)[20] > b.row(10)[23] && b.row(10)[23] > 0.01 && b.row(10)[30].abs() < 1e-6
        );
    }

    /// The running-sum passes against a direct sum over the window, borders replicated.
    #[test]
    fn blur_matches_a_direct_window_sum() {
        let (w, h) = (23, 17);
        let mut p = Plane::new(w, h);
        let mut s = 12345u32;
        for v in p.as_mut_slice() {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            *v = (s >> 16) as f32 / 65536.0;
        }
        for r in [1usize, 3, 12, 30] {
            let direct = |src: &Plane<f32>, horizontal: bool| {
                let mut out = Plane::new(w, h);
                for y in 0..h {
                    for x in 0..w {
                        let mut sum = 0.0f32;
                        for d in -(r as i64)..=r as i64 {
                            let (xx, yy) = if horizontal {
                                ((x as i64 + d).clamp(0, w as i64 - 1) as usize, y)
                            } else {
                                (x, (y as i64 + d).clamp(0, h as i64 - 1) as usize)
                            };
                            sum += src.row(yy)[xx];
                        }
                        out.row_mut(y)[x] = sum / (2 * r + 1) as f32;
                    }
                }
                out
            };
            let mut want = p.clone();
            for _ in 0..2 {
                want = direct(&direct(&want, true), false);
            }
            let got = box_blur(&p, r);
            for (a, b) in got.as_slice().iter().zip(want.as_slice()) {
                assert!((a - b).abs() < 1e-4, "r {r}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn crops_sample_in_frame_coordinates() {
        let mut e = Plane::<u8>::new(100, 80);
        e.row_mut(40)[60] = 255;
        let rect = Rect::around(DVec2::new(60.0, 40.0), 10.0, 10.0, 100, 80);
        let ev = build(&[&e], &[rect], 0);
        assert_eq!(ev[0].sample(DVec2::new(60.0, 40.0)), 1.0);
        assert_eq!(ev[0].sample(DVec2::new(5.0, 5.0)), 0.0);
    }
}
