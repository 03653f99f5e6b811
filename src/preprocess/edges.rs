//! Moving edges of one frame: Sobel magnitude where the frame differs from its background.
//!
//! `E_t(x, y) = |∇I_t|(x, y) / 4` where the dilated foreground mask `M_t = dilate(|I_t − B_t| > τ)` is set,
//! else 0. The factor 1/4 makes the unit a grey level of step contrast (a vertical step of `c` grey levels
//! gives a Sobel response of `4c`), so strength fits a `u8` without a per-sequence scale; 255 is a clamp that a
//! step of full contrast just reaches. The 1-pixel frame border, where the 3x3 kernel has no support, is 0.

use crate::io::plane::{nonzero_span, Plane};

/// Sobel magnitude / 4 of row `r1` with neighbours `r0` (above) and `r2` (below), written to `out` where
/// `mask` is non-zero and 0 elsewhere.
fn sobel_row(r0: &[u8], r1: &[u8], r2: &[u8], mask: &[u8], out: &mut [u8]) {
    let w = out.len();
    out.fill(0);
    if w < 3 {
        return;
    }
    // Equal-length windows at offsets -1, 0, +1 of each row: the loop has no bounds checks and vectorises.
    let n = w - 2;
    let (l0, c0, g0) = (&r0[..n], &r0[1..=n], &r0[2..n + 2]);
    let (l1, g1) = (&r1[..n], &r1[2..n + 2]);
    let (l2, c2, g2) = (&r2[..n], &r2[1..=n], &r2[2..n + 2]);
    let (m, o) = (&mask[1..=n], &mut out[1..=n]);
    for i in 0..n {
        let v = |r: &[u8]| i32::from(r[i]);
        let gx = (v(g0) - v(l0)) + 2 * (v(g1) - v(l1)) + (v(g2) - v(l2));
        let gy = (v(l2) + 2 * v(c2) + v(g2)) - (v(l0) + 2 * v(c0) + v(g0));
        let mag = ((gx * gx + gy * gy) as f32).sqrt() * 0.25;
        // Round half up (`mag >= 0`); `as` saturates at 255. Same as `round()`, without the libm call.
        let e = (mag + 0.5) as u8;
        o[i] = if m[i] != 0 { e } else { 0 };
    }
}

/// ORs `src` shifted by `-r..=r` into `dst` (a 1-D binary dilation of radius `r`).
fn dilate_row(src: &[u8], r: usize, dst: &mut [u8]) {
    let w = src.len();
    dst.copy_from_slice(src);
    for d in 1..=r.min(w.saturating_sub(1)) {
        for (o, &s) in dst[..w - d].iter_mut().zip(&src[d..]) {
            *o |= s;
        }
        for (o, &s) in dst[d..].iter_mut().zip(&src[..w - d]) {
            *o |= s;
        }
    }
}

/// Raw foreground `|frame − background| > threshold` as 0/1, dilated by a `(2r+1)²` square.
pub fn foreground_mask(
    frame: &Plane<u8>,
    background: &Plane<u8>,
    threshold: u8,
    r: usize,
) -> Plane<u8> {
    let mut scratch = EdgeScratch::default();
    foreground_mask_into(frame, background, threshold, r, &mut scratch);
    scratch.mask
}

/// Buffers [`moving_edge_frame_with`] reuses from frame to frame (a fresh 0.4 MB plane per frame costs a
/// hundred page faults).
#[derive(Default)]
pub struct EdgeScratch {
    raw: Vec<u8>,
    horiz: Plane<u8>,
    mask: Plane<u8>,
}

/// [`foreground_mask`] into `scratch.mask`.
fn foreground_mask_into(
    frame: &Plane<u8>,
    background: &Plane<u8>,
    threshold: u8,
    r: usize,
    scratch: &mut EdgeScratch,
) {
    let (w, h) = (frame.width(), frame.height());
    let EdgeScratch { raw, horiz, mask } = scratch;
    horiz.reset(w, h, 0);
    raw.resize(w, 0);
    for ((f, b), out) in frame.rows().zip(background.rows()).zip(horiz.rows_mut()) {
        for ((m, &fv), &bv) in raw.iter_mut().zip(f).zip(b) {
            *m = u8::from(fv.abs_diff(bv) > threshold);
        }
        dilate_row(raw, r, out);
    }
    mask.reset(w, h, 0);
    for y in 0..h {
        let lo = y.saturating_sub(r);
        let hi = (y + r).min(h - 1);
        let row = mask.row_mut(y);
        for yy in lo..=hi {
            for (o, &s) in row.iter_mut().zip(horiz.row(yy)) {
                *o |= s;
            }
        }
    }
}

/// Moving-edge image `E_t` of one frame (see the module docs).
pub fn moving_edge_frame(
    frame: &Plane<u8>,
    background: &Plane<u8>,
    threshold: u8,
    dilate_px: usize,
) -> Plane<u8> {
    moving_edge_frame_with(
        frame,
        background,
        threshold,
        dilate_px,
        &mut EdgeScratch::default(),
    )
}

/// [`moving_edge_frame`] with scratch buffers kept by the caller.
pub fn moving_edge_frame_with(
    frame: &Plane<u8>,
    background: &Plane<u8>,
    threshold: u8,
    dilate_px: usize,
    scratch: &mut EdgeScratch,
) -> Plane<u8> {
    let (w, h) = (frame.width(), frame.height());
    foreground_mask_into(frame, background, threshold, dilate_px, scratch);
    let mask = &scratch.mask;
    let mut out = Plane::<u8>::new(w, h);
    if h < 3 {
        return out;
    }
    for y in 1..h - 1 {
        // Only the span of the row the mask covers (the walker is a small part of the frame); outside it
        // the output stays 0. One pixel of margin each side gives the kernel its support.
        let m = mask.row(y);
        let Some((first, end)) = nonzero_span(m) else {
            continue;
        };
        let (a, b) = (first.saturating_sub(1), (end + 1).min(w));
        sobel_row(
            &frame.row(y - 1)[a..b],
            &frame.row(y)[a..b],
            &frame.row(y + 1)[a..b],
            &m[a..b],
            &mut out.row_mut(y)[a..b],
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_edge_has_its_contrast_as_strength() {
        let mut f = Plane::filled(8, 5, 10u8);
        for y in 0..5 {
            for x in 4..8 {
                f.row_mut(y)[x] = 110;
            }
        }
        let bg = Plane::filled(8, 5, 10u8);
        let e = moving_edge_frame(&f, &bg, 20, 2);
        // Sobel of a 100-level step is 4*100 on the two columns beside it, so strength 100.
        assert_eq!(e.get(3, 2), Some(100));
        assert_eq!(e.get(4, 2), Some(100));
        assert_eq!(e.get(1, 2), Some(0));
        assert_eq!(e.get(3, 0), Some(0), "border row");
    }

    /// The vectorised, mask-span-limited loop against the formula written out pixel by pixel.
    #[test]
    fn matches_the_formula_pixel_by_pixel() {
        let (w, h) = (37, 23);
        let mut s = 99u32;
        let mut rnd = || {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (s >> 16) as u8
        };
        let frame = Plane::from_vec(w, h, (0..w * h).map(|_| rnd()).collect());
        // A background equal to the frame except in two blobs, so the mask covers parts of some rows only.
        let mut bg = frame.clone();
        for (x, y) in [(5, 5), (30, 17), (36, 0)] {
            bg.row_mut(y)[x] = frame.row(y)[x].wrapping_add(128);
        }
        let e = moving_edge_frame(&frame, &bg, 20, 2);
        let mask = foreground_mask(&frame, &bg, 20, 2);
        let px = |x: usize, y: usize| i32::from(frame.row(y)[x]);
        for y in 0..h {
            for x in 0..w {
                let want = if x == 0 || y == 0 || x == w - 1 || y == h - 1 || mask.row(y)[x] == 0 {
                    0
                } else {
                    let gx = px(x + 1, y - 1) - px(x - 1, y - 1)
                        + 2 * (px(x + 1, y) - px(x - 1, y))
                        + px(x + 1, y + 1)
                        - px(x - 1, y + 1);
                    let gy = px(x - 1, y + 1) + 2 * px(x, y + 1) + px(x + 1, y + 1)
                        - px(x - 1, y - 1)
                        - 2 * px(x, y - 1)
                        - px(x + 1, y - 1);
                    ((f64::from(gx * gx + gy * gy).sqrt() / 4.0)
                        .round()
                        .min(255.0)) as u8
                };
                assert_eq!(e.row(y)[x], want, "({x}, {y})");
            }
        }
    }

    #[test]
    fn static_edges_are_removed_and_the_mask_is_dilated() {
        let mut f = Plane::filled(9, 9, 0u8);
        f.row_mut(4)[4] = 200;
        let bg = f.clone();
        assert!(moving_edge_frame(&f, &bg, 20, 2)
            .as_slice()
            .iter()
            .all(|&v| v == 0));
        let m = foreground_mask(&f, &Plane::filled(9, 9, 0u8), 20, 2);
        let set: usize = m.as_slice().iter().map(|&v| usize::from(v)).sum();
        assert_eq!(set, 25);
        assert_eq!(m.get(2, 2), Some(1));
        assert_eq!(m.get(1, 4), Some(0));
    }
}
