//! Edge evidence for model fitting: each frame's moving-edge strength, cropped to a region around the walker
//! and smoothed, so that a model line near an edge still gathers votes (a wider basin of attraction).
//!
//! Cropping keeps memory proportional to the walker's size rather than the frame's (a walker 300 px tall in a
//! 720 x 576 frame needs about a fifth of it).

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::plane::Plane;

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
/// `r * 0.8`), over a row-major plane, using running sums so the cost does not grow with `r`.
pub fn box_blur(src: &Plane<f32>, r: usize) -> Plane<f32> {
    if r == 0 {
        return src.clone();
    }
    // Borders replicate the edge pixel.
    let pass_rows = |p: &Plane<f32>| -> Plane<f32> {
        let w = p.width();
        let mut out = Plane::new(w, p.height());
        for (dst, row) in out.rows_mut().zip(p.rows()) {
            let norm = 1.0 / (2 * r + 1) as f32;
            let mut acc: f32 = row.iter().take(r + 1).sum::<f32>() + row[0] * r as f32;
            for (x, d) in dst.iter_mut().enumerate() {
                *d = acc * norm;
                let add = row[(x + r + 1).min(w - 1)];
                let sub = row[x.saturating_sub(r)];
                acc += add - sub;
            }
        }
        out
    };
    let transpose = |p: &Plane<f32>| -> Plane<f32> {
        let (pw, ph) = (p.width(), p.height());
        let mut out = Plane::new(ph, pw);
        for (y, row) in p.rows().enumerate() {
            for (x, &v) in row.iter().enumerate() {
                out.row_mut(x)[y] = v;
            }
        }
        out
    };
    let mut p = src.clone();
    for _ in 0..2 {
        p = pass_rows(&p);
        p = transpose(&pass_rows(&transpose(&p)));
    }
    p
}

/// Crops and smooths each frame's edge strength (`u8`, as the pre-processing stores it).
pub fn build(strength: &[&Plane<u8>], rects: &[Rect], blur_radius: usize) -> Vec<FrameEvidence> {
    strength
        .par_iter()
        .zip(rects.par_iter())
        .map(|(e, rect)| {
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
            let plane = box_blur(&crop, blur_radius);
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
