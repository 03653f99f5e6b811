//! `Plane<T>`: a row-major, tightly packed 2-D array of pixels, the image type of the extraction core.
//!
//! `image` decodes at the `io` edge; every later stage works on planes (gray `u8` frames, `f32` edge strength,
//! accumulators). Kernels iterate rows with [`Plane::rows`] / `chunks_exact(width)` instead of indexing pixels.

use serde::{Deserialize, Serialize};

/// A `width` x `height` array stored row by row (`data[y * width + x]`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Plane<T> {
    width: usize,
    height: usize,
    data: Vec<T>,
}

impl<T: Copy + Default> Plane<T> {
    /// A plane filled with `T::default()`.
    pub fn new(width: usize, height: usize) -> Self {
        Self::filled(width, height, T::default())
    }
}

impl<T: Copy> Plane<T> {
    /// Makes this plane `width` x `height` filled with `value`, reusing its allocation when it is large
    /// enough (scratch planes reused across frames).
    pub fn reset(&mut self, width: usize, height: usize, value: T) {
        self.data.clear();
        self.data.resize(width * height, value);
        self.width = width;
        self.height = height;
    }

    /// A plane filled with `value`.
    pub fn filled(width: usize, height: usize, value: T) -> Self {
        Self {
            width,
            height,
            data: vec![value; width * height],
        }
    }

    /// Value at (`x`, `y`), or `None` outside the plane.
    pub fn get(&self, x: usize, y: usize) -> Option<T> {
        (x < self.width && y < self.height).then(|| self.data[y * self.width + x])
    }
}

impl<T> Plane<T> {
    /// Wraps row-major `data`.
    ///
    /// # Panics
    /// If `data.len() != width * height`.
    pub fn from_vec(width: usize, height: usize, data: Vec<T>) -> Self {
        assert_eq!(
            data.len(),
            width * height,
            "plane data length does not match {width}x{height}"
        );
        Self {
            width,
            height,
            data,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// All pixels, row-major.
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// All pixels, row-major, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Consumes the plane, returning its pixels.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// Row `y`.
    ///
    /// # Panics
    /// If `y >= height`.
    pub fn row(&self, y: usize) -> &[T] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// Row `y`, mutable.
    ///
    /// # Panics
    /// If `y >= height`.
    pub fn row_mut(&mut self, y: usize) -> &mut [T] {
        &mut self.data[y * self.width..(y + 1) * self.width]
    }

    /// Iterator over rows, top to bottom.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, T> {
        self.data.chunks_exact(self.width.max(1))
    }

    /// Mutable iterator over rows, top to bottom.
    pub fn rows_mut(&mut self) -> std::slice::ChunksExactMut<'_, T> {
        self.data.chunks_exact_mut(self.width.max(1))
    }
}

impl Plane<f32> {
    /// [`Self::sample_bilinear`] at `((x + dx) as f32, (y + dy) as f32)` for every integer `dx, dy` in
    /// `-r..=r`, raster order (`dy` outer), into `out` (`(2r+1)^2` values): the same values as sampling one by
    /// one, with the border checks done once for the whole neighbourhood when it lies inside the plane.
    pub fn sample_bilinear_grid(&self, x: f64, y: f64, r: usize, out: &mut [f32]) {
        let side = 2 * r + 1;
        let ri = r as i64;
        let at = |k: usize| {
            let (dx, dy) = ((k % side) as i64 - ri, (k / side) as i64 - ri);
            ((x + dx as f64) as f32, (y + dy as f64) as f32)
        };
        let (lo, hi) = (at(0), at(side * side - 1));
        let interior = lo.0 >= 0.0
            && lo.1 >= 0.0
            && (hi.0 as usize) < self.width.saturating_sub(1)
            && (hi.1 as usize) < self.height.saturating_sub(1);
        if !interior {
            for (k, o) in out.iter_mut().enumerate().take(side * side) {
                let (sx, sy) = at(k);
                *o = self.sample_bilinear(sx, sy);
            }
            return;
        }
        // The same arithmetic as `sample_bilinear`, position by position, walked row by row (no division
        // per position to find it).
        let w = self.width;
        for (dy, row_out) in out.chunks_exact_mut(side).take(side).enumerate() {
            let sy = (y + (dy as i64 - ri) as f64) as f32;
            // Inside the plane, so the cheaper conversion through i32 is exact.
            let yt = sy as i32;
            let (yi, fy) = (yt as usize, sy - yt as f32);
            let (top, bottom) = self.data[yi * w..(yi + 2) * w].split_at(w);
            for (dx, o) in row_out.iter_mut().enumerate() {
                let sx = (x + (dx as i64 - ri) as f64) as f32;
                let xt = sx as i32;
                let (xi, fx) = (xt as usize, sx - xt as f32);
                let t = top[xi] * (1.0 - fx) + top[xi + 1] * fx;
                let b = bottom[xi] * (1.0 - fx) + bottom[xi + 1] * fx;
                *o = t * (1.0 - fy) + b * fy;
            }
        }
    }

    /// Bilinear sample at real coordinates (pixel centres at integers); 0 outside the plane.
    #[inline]
    pub fn sample_bilinear(&self, x: f32, y: f32) -> f32 {
        if !(x >= 0.0 && y >= 0.0) {
            return 0.0;
        }
        // Truncation is the floor for x, y >= 0, without libm's floorf. Through i32, whose conversion is a
        // few instructions where usize's is a dozen: huge values saturate to i32::MAX, outside any plane.
        let (xt, yt) = (x as i32, y as i32);
        let (x0, y0) = (xt as f32, yt as f32);
        let (xi, yi) = (xt as usize, yt as usize);
        if xi >= self.width.saturating_sub(1) || yi >= self.height.saturating_sub(1) {
            return self.get(xi, yi).unwrap_or(0.0);
        }
        let fx = x - x0;
        let fy = y - y0;
        let i = yi * self.width + xi;
        let top = self.data[i] * (1.0 - fx) + self.data[i + 1] * fx;
        let bottom = self.data[i + self.width] * (1.0 - fx) + self.data[i + self.width + 1] * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// Elements tested together by [`nonzero_span`] (a block's test is an OR over the block, which vectorises,
/// where a search element by element runs at one element a cycle).
const SPAN_BLOCK: usize = 32;

/// The columns `[lo, hi)` between the first and the last non-zero (non-default) value of `row`, or `None`
/// if it has none.
pub fn nonzero_span<T: Copy + PartialEq + Default>(row: &[T]) -> Option<(usize, usize)> {
    let zero = T::default();
    let block_nonzero = |b: &[T]| b.iter().fold(false, |any, &v| any | (v != zero));
    let first = row.chunks(SPAN_BLOCK).position(block_nonzero)?;
    let lo = first * SPAN_BLOCK
        + row[first * SPAN_BLOCK..]
            .iter()
            .position(|&v| v != zero)
            .unwrap_or(0);
    let last = row.rchunks(SPAN_BLOCK).position(block_nonzero).unwrap_or(0);
    let end = row.len() - last * SPAN_BLOCK;
    let hi = row[..end]
        .iter()
        .rposition(|&v| v != zero)
        .map_or(lo + 1, |i| i + 1);
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_cover_the_plane_in_order() {
        let p = Plane::from_vec(3, 2, vec![1u8, 2, 3, 4, 5, 6]);
        let rows: Vec<&[u8]> = p.rows().collect();
        assert_eq!(rows, vec![&[1, 2, 3][..], &[4, 5, 6][..]]);
        assert_eq!(p.get(2, 1), Some(6));
        assert_eq!(p.get(3, 0), None);
    }

    #[test]
    fn nonzero_spans_of_rows() {
        let mut row = vec![0u8; 100];
        assert_eq!(nonzero_span(&row), None);
        row[0] = 1;
        assert_eq!(nonzero_span(&row), Some((0, 1)));
        row[71] = 2;
        assert_eq!(nonzero_span(&row), Some((0, 72)));
        row[0] = 0;
        row[40] = 3;
        assert_eq!(nonzero_span(&row), Some((40, 72)));
        row[99] = 9;
        assert_eq!(nonzero_span(&row[40..]), Some((0, 60)));
        assert_eq!(nonzero_span::<f32>(&[0.0, -0.0, 0.5]), Some((2, 3)));
    }

    #[test]
    fn bilinear_interpolates_between_pixels() {
        let p = Plane::from_vec(2, 2, vec![0.0f32, 1.0, 2.0, 3.0]);
        assert!((p.sample_bilinear(0.5, 0.5) - 1.5).abs() < 1e-6);
        assert_eq!(p.sample_bilinear(-1.0, 0.0), 0.0);
    }

    /// The neighbourhood sampler gives exactly the one-by-one samples, inside, at the borders and outside.
    #[test]
    fn grid_samples_are_the_single_samples() {
        let (w, h) = (9, 7);
        let p = Plane::from_vec(w, h, (0..w * h).map(|i| (i * 37 % 11) as f32).collect());
        let mut out = [0.0f32; 25];
        for &(x, y) in &[
            (4.3, 3.6),
            (1.0, 1.0),
            (0.2, 5.9),
            (7.7, 2.5),
            (-3.0, 2.0),
            (8.5, 6.5),
        ] {
            for r in [1usize, 2] {
                p.sample_bilinear_grid(x, y, r, &mut out);
                let side = 2 * r + 1;
                for (k, got) in out.iter().enumerate().take(side * side) {
                    let (dx, dy) = ((k % side) as f64 - r as f64, (k / side) as f64 - r as f64);
                    let want = p.sample_bilinear((x + dx) as f32, (y + dy) as f32);
                    assert_eq!(got.to_bits(), want.to_bits(), "({x}, {y}) r {r} k {k}");
                }
            }
        }
    }
}
