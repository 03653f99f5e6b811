//! Temporal accumulation, Eq. 1 of the paper, as shifted row-slice adds.
//!
//! `A(x, y) = Σ_t E_t(x + sx_t, y + sy_t)`, sampled bilinearly. For a walker at image velocity `u` and a
//! reference frame `t_ref`, `sx_t = u·(t − t_ref)` and `sy_t = dy_t` (the downward oscillation of Eq. 3, 0 on
//! the first pass). The paper writes `v(N/2 − t)` with `v = −u` and `t_ref = N/2`: the same sum. Rows are
//! accumulated in parallel bands; each frame adds four weighted source row slices into each output row, so
//! nothing is indexed per pixel.
//!
//! Moving edges are zero away from moving things (a walker is a few tenths of the frame's width), so a frame
//! may come with its [`row_spans`]: each row then adds only the columns its non-zero source pixels reach. The
//! sum is the same (the skipped pixels would add zeros).

use rayon::prelude::*;

use crate::io::plane::{nonzero_span, Plane};

/// Rows per parallel band of the accumulator.
const BAND_ROWS: usize = 8;

/// One frame's contribution: the plane and where to sample it relative to the output pixel.
#[derive(Clone, Copy, Debug)]
pub struct Shifted<'a, T> {
    /// Source plane.
    pub plane: &'a Plane<T>,
    /// Horizontal sampling offset, px (source x = output x + `dx`).
    pub dx: f32,
    /// Vertical sampling offset, px (source y = output y + `dy`).
    pub dy: f32,
    /// The plane's [`row_spans`], if known: only those columns are added.
    pub spans: Option<&'a [Span]>,
}

/// Columns `[lo, hi)` of one row that hold all its non-zero values (`lo == hi`: none).
pub type Span = (usize, usize);

/// Per row of `p`, the columns `[lo, hi)` between its first and last non-zero value (`(0, 0)` for a row of
/// zeros).
pub fn row_spans<T: Copy + PartialEq + Default>(p: &Plane<T>) -> Vec<Span> {
    p.rows()
        .map(|row| nonzero_span(row).unwrap_or((0, 0)))
        .collect()
}

/// The smallest span holding both `a` and `b`.
fn union(a: Span, b: Span) -> Span {
    match (a.0 < a.1, b.0 < b.1) {
        (false, _) => b,
        (_, false) => a,
        _ => (a.0.min(b.0), a.1.max(b.1)),
    }
}

/// Box-downsamples a plane by the integer `factor` (mean of `factor²` pixels; partial blocks dropped).
pub fn downsample(src: &Plane<u8>, factor: usize) -> Plane<f32> {
    let f = factor.max(1);
    let (w, h) = (src.width() / f, src.height() / f);
    let mut out = Plane::<f32>::new(w, h);
    let scale = 1.0 / (f * f) as f32;
    // The block's rows are added into one integer row first (a vectorised loop), then cut into blocks.
    let mut rows = vec![0u32; w * f];
    for (y, dst) in out.rows_mut().enumerate() {
        rows.fill(0);
        for row in (y * f..y * f + f).map(|yy| src.row(yy)) {
            for (s, &v) in rows.iter_mut().zip(row) {
                *s += u32::from(v);
            }
        }
        for (d, block) in dst.iter_mut().zip(rows.chunks_exact(f)) {
            *d = block.iter().sum::<u32>() as f32 * scale;
        }
    }
    out
}

/// Accumulates `frames` into a `width` x `height` plane (see the module docs). Samples that fall outside a
/// source plane contribute 0.
pub fn accumulate<T>(frames: &[Shifted<'_, T>], width: usize, height: usize) -> Plane<f32>
where
    T: Copy + Into<f32> + Sync,
{
    let mut acc = Plane::<f32>::new(width, height);
    if width == 0 || height == 0 {
        return acc;
    }
    acc.as_mut_slice()
        .par_chunks_mut(width * BAND_ROWS)
        .enumerate()
        .for_each(|(band, chunk)| {
            for f in frames {
                add_frame(f, band * BAND_ROWS, chunk, width);
            }
        });
    acc
}

fn add_frame<T: Copy + Into<f32>>(f: &Shifted<'_, T>, y0: usize, chunk: &mut [f32], width: usize) {
    let (sw, sh) = (f.plane.width() as isize, f.plane.height() as isize);
    let kx = f.dx.floor();
    let ky = f.dy.floor();
    let (fx, fy) = (f.dx - kx, f.dy - ky);
    let (kx, ky) = (kx as isize, ky as isize);
    // Output x whose source columns x+kx and x+kx+1 are both inside the plane.
    let xa = (-kx).max(0);
    let xb = (width as isize).min(sw - 1 - kx);
    if xb <= xa {
        return;
    }
    let w = [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ];
    for (r, dst) in chunk.chunks_exact_mut(width).enumerate() {
        let ys = (y0 + r) as isize + ky;
        if ys < 0 || ys >= sh {
            continue;
        }
        let two_rows = ys + 1 < sh && fy > 0.0;
        let (xa, xb) = match f.spans {
            None => (xa, xb),
            Some(spans) => {
                let s = spans[ys as usize];
                let (lo, hi) = if two_rows {
                    union(s, spans[ys as usize + 1])
                } else {
                    s
                };
                if lo >= hi {
                    continue;
                }
                // Output x reads source columns x+kx and x+kx+1: one of them is in [lo, hi).
                (xa.max(lo as isize - 1 - kx), xb.min(hi as isize - kx))
            }
        };
        if xb <= xa {
            continue;
        }
        let (xa, xb) = (xa as usize, xb as usize);
        let sa = (xa as isize + kx) as usize;
        let n = xb - xa;
        let top = f.plane.row(ys as usize);
        let dst = &mut dst[xa..xb];
        let (t0, t1) = (&top[sa..sa + n], &top[sa + 1..sa + 1 + n]);
        if two_rows {
            let bot = f.plane.row(ys as usize + 1);
            let (b0, b1) = (&bot[sa..sa + n], &bot[sa + 1..sa + 1 + n]);
            for ((((d, &a0), &a1), &c0), &c1) in dst.iter_mut().zip(t0).zip(t1).zip(b0).zip(b1) {
                *d += w[0] * a0.into() + w[1] * a1.into() + w[2] * c0.into() + w[3] * c1.into();
            }
        } else {
            let (w0, w1) = (w[0] + w[2], w[1] + w[3]);
            for ((d, &a0), &a1) in dst.iter_mut().zip(t0).zip(t1) {
                *d += w0 * a0.into() + w1 * a1.into();
            }
        }
    }
}

/// Σ A² of a plane, the sharpness used to refine the velocity (largest when the edges line up).
pub fn energy(acc: &Plane<f32>) -> f64 {
    acc.rows()
        .map(|r| r.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn translating(n: usize, u: f32) -> Vec<Plane<f32>> {
        (0..n)
            .map(|t| {
                let mut p = Plane::<f32>::new(64, 8);
                let x = 10.0 + u * t as f32;
                for (i, v) in p.row_mut(4).iter_mut().enumerate() {
                    *v = (1.0 - (i as f32 - x).abs()).max(0.0);
                }
                p
            })
            .collect()
    }

    #[test]
    fn accumulation_of_a_translating_dot_peaks_at_its_velocity() {
        let u_true = 1.37f32;
        let frames = translating(30, u_true);
        let t_ref = 15.0f32;
        let peak = |u: f32| {
            let items: Vec<Shifted<'_, f32>> = frames
                .iter()
                .enumerate()
                .map(|(t, plane)| Shifted {
                    plane,
                    dx: u * (t as f32 - t_ref),
                    dy: 0.0,
                    spans: None,
                })
                .collect();
            let a = accumulate(&items, 64, 8);
            (
                a.as_slice().iter().copied().fold(0.0f32, f32::max),
                energy(&a),
            )
        };
        let (p_true, e_true) = peak(u_true);
        // The dot's centre falls between pixels, so bilinear sampling gives about half of 30 frames.
        assert!(p_true > 14.0, "{p_true}");
        for du in [-0.3f32, -0.1, -0.05, 0.05, 0.1, 0.3] {
            let (p, e) = peak(u_true + du);
            assert!(p < p_true && e < e_true, "du {du}: {p} {e}");
        }
    }

    #[test]
    fn vertical_shift_and_downsampling() {
        let mut p = Plane::<u8>::new(4, 4);
        p.row_mut(2).fill(8);
        let a = accumulate(
            &[Shifted {
                plane: &p,
                dx: 0.0,
                dy: 1.5,
                spans: None,
            }],
            4,
            4,
        );
        assert!((a.get(1, 0).unwrap() - 4.0).abs() < 1e-6);
        assert!((a.get(1, 1).unwrap() - 4.0).abs() < 1e-6);
        let d = downsample(&p, 2);
        assert_eq!((d.width(), d.height()), (2, 2));
        assert!((d.get(0, 1).unwrap() - 4.0).abs() < 1e-6);
    }

    #[test]
    fn row_spans_bound_the_non_zero_values() {
        let mut p = Plane::<u8>::new(100, 4);
        p.row_mut(1)[0] = 1;
        p.row_mut(2)[40] = 3;
        p.row_mut(2)[71] = 2;
        p.row_mut(3)[99] = 9;
        assert_eq!(row_spans(&p), vec![(0, 0), (0, 1), (40, 72), (99, 100)]);
    }

    /// Sparse frames (a few blobs on zeros) at random sub-pixel shifts: adding only the spans gives the same
    /// plane, bit for bit, as adding every pixel.
    #[test]
    fn spans_change_nothing() {
        let (w, h) = (57, 23);
        let mut s = 987_654_321u32;
        let mut next = || {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            s >> 8
        };
        let frames: Vec<Plane<f32>> = (0..12)
            .map(|_| {
                let mut p = Plane::<f32>::new(w, h);
                for _ in 0..6 {
                    let (x, y) = (next() as usize % w, next() as usize % h);
                    p.row_mut(y)[x] = (next() % 1000) as f32 / 7.0;
                }
                p
            })
            .collect();
        let spans: Vec<Vec<Span>> = frames.iter().map(row_spans).collect();
        let shifts: Vec<(f32, f32)> = (0..frames.len())
            .map(|_| {
                let r = |n: u32| (n % 4000) as f32 / 100.0 - 20.0;
                (r(next()), r(next()) * 0.5)
            })
            .collect();
        let items = |with: bool| -> Vec<Shifted<'_, f32>> {
            frames
                .iter()
                .zip(&spans)
                .zip(&shifts)
                .map(|((plane, sp), &(dx, dy))| Shifted {
                    plane,
                    dx,
                    dy,
                    spans: with.then_some(sp.as_slice()),
                })
                .collect()
        };
        let dense = accumulate(&items(false), w, h);
        let sparse = accumulate(&items(true), w, h);
        assert!(dense.as_slice().iter().any(|&v| v > 0.0));
        let bits = |p: &Plane<f32>| p.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dense), bits(&sparse));
    }
}
