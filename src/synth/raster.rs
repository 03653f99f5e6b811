//! Anti-aliased polygon filling on a float RGB canvas, limited to each polygon's bounding box.
//!
//! Coverage is exact along x (the area of each pixel covered by the span between two edge crossings) and
//! supersampled along y ([`SUBROWS`] scanlines per pixel row). Polygons are filled with the non-zero winding
//! rule, so they may be concave and overlap themselves. A paint gives the colour at each pixel centre, so
//! textures follow the body segments.

use glam::DVec2;

/// Scanlines per pixel row: 8 gives 1/8-pixel vertical coverage steps, smooth enough that sub-pixel motion of
/// nearly horizontal edges (the sole, the top of the head) shows no visible stepping.
pub(crate) const SUBROWS: usize = 8;

/// Linear RGB-ish working colour, 0-255 per channel.
pub(crate) type Rgb = [f32; 3];

/// A float RGB image with an optional coverage mask (for the walker's silhouette).
pub(crate) struct Canvas {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) rgb: Vec<Rgb>,
    /// Accumulated silhouette coverage in [0, 1] of shapes drawn with `to_mask`.
    pub(crate) mask: Vec<f32>,
    scratch: Vec<f32>,
    crossings: Vec<(f64, i32)>,
}

impl Canvas {
    /// A canvas initialised from a background image of `width` x `height`.
    pub(crate) fn from_background(width: usize, height: usize, background: &[Rgb]) -> Self {
        debug_assert_eq!(background.len(), width * height);
        Self {
            width,
            height,
            rgb: background.to_vec(),
            mask: vec![0.0; width * height],
            scratch: Vec::new(),
            crossings: Vec::new(),
        }
    }

    /// A canvas filled with one colour.
    pub(crate) fn filled(width: usize, height: usize, colour: Rgb) -> Self {
        Self::from_background(width, height, &vec![colour; width * height])
    }

    /// Fills `poly` (closed implicitly) with `paint`, blending by coverage times `opacity`; when `to_mask`, the
    /// coverage is also added to the silhouette mask.
    pub(crate) fn fill(
        &mut self,
        poly: &[DVec2],
        paint: &dyn Fn(DVec2) -> Rgb,
        opacity: f32,
        to_mask: bool,
    ) {
        if poly.len() < 3 {
            return;
        }
        let (mut lo, mut hi) = (poly[0], poly[0]);
        for p in poly {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let x0 = (lo.x.floor().max(0.0)) as usize;
        let y0 = (lo.y.floor().max(0.0)) as usize;
        let x1 = (hi.x.ceil().min(self.width as f64)).max(0.0) as usize;
        let y1 = (hi.y.ceil().min(self.height as f64)).max(0.0) as usize;
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let bw = x1 - x0;
        self.scratch.clear();
        self.scratch.resize(bw, 0.0);
        let weight = 1.0 / SUBROWS as f32;
        for py in y0..y1 {
            self.scratch.iter_mut().for_each(|c| *c = 0.0);
            let mut any = false;
            for k in 0..SUBROWS {
                let sy = py as f64 + (k as f64 + 0.5) / SUBROWS as f64;
                self.crossings.clear();
                for i in 0..poly.len() {
                    let a = poly[i];
                    let b = poly[(i + 1) % poly.len()];
                    if a.y == b.y {
                        continue;
                    }
                    let (top, bottom, wind) = if a.y < b.y { (a, b, 1) } else { (b, a, -1) };
                    if sy < top.y || sy >= bottom.y {
                        continue;
                    }
                    let x = top.x + (sy - top.y) * (bottom.x - top.x) / (bottom.y - top.y);
                    self.crossings.push((x, wind));
                }
                if self.crossings.len() < 2 {
                    continue;
                }
                self.crossings.sort_by(|p, q| p.0.total_cmp(&q.0));
                let mut winding = 0;
                let mut start = 0.0;
                for &(x, w) in &self.crossings {
                    let before = winding;
                    winding += w;
                    if before == 0 && winding != 0 {
                        start = x;
                    } else if before != 0 && winding == 0 {
                        add_span(&mut self.scratch, start - x0 as f64, x - x0 as f64, weight);
                        any = true;
                    }
                }
            }
            if !any {
                continue;
            }
            let row = py * self.width;
            for (i, &c) in self.scratch.iter().enumerate() {
                if c <= 0.0 {
                    continue;
                }
                let a = c.min(1.0) * opacity;
                let idx = row + x0 + i;
                let colour = paint(DVec2::new((x0 + i) as f64 + 0.5, py as f64 + 0.5));
                let dst = &mut self.rgb[idx];
                for ch in 0..3 {
                    dst[ch] += (colour[ch] - dst[ch]) * a;
                }
                if to_mask {
                    let m = &mut self.mask[idx];
                    *m += a * (1.0 - *m);
                }
            }
        }
    }
}

/// Adds `weight` times the covered length of each pixel of `row` by the span [a, b) (pixel i covers [i, i+1)).
fn add_span(row: &mut [f32], a: f64, b: f64, weight: f32) {
    let n = row.len() as f64;
    let (a, b) = (a.clamp(0.0, n), b.clamp(0.0, n));
    if b <= a {
        return;
    }
    let (ia, ib) = (a.floor() as usize, b.floor() as usize);
    if ia == ib {
        row[ia] += (b - a) as f32 * weight;
        return;
    }
    row[ia] += (ia as f64 + 1.0 - a) as f32 * weight;
    for c in &mut row[ia + 1..ib] {
        *c += weight;
    }
    if ib < row.len() {
        row[ib] += (b - ib as f64) as f32 * weight;
    }
}

/// A closed polygon approximating an ellipse (`n` vertices), axes rotated by `angle` radians.
pub(crate) fn ellipse(centre: DVec2, radii: DVec2, angle: f64, n: usize) -> Vec<DVec2> {
    let (s, c) = angle.sin_cos();
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let p = DVec2::new(radii.x * t.cos(), radii.y * t.sin());
            centre + DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
        })
        .collect()
}

/// A tapered capsule from `a` (radius `ra`) to `b` (radius `rb`): two side lines and round ends.
pub(crate) fn capsule(a: DVec2, b: DVec2, ra: f64, rb: f64) -> Vec<DVec2> {
    let d = (b - a).normalize_or(DVec2::Y);
    let n = DVec2::new(-d.y, d.x);
    // Steps per half circle: 8 keeps the round ends smooth at the radii drawn here (under 20 px).
    const ARC: usize = 8;
    let mut out = Vec::with_capacity(2 * ARC + 4);
    for i in 0..=ARC {
        let t = std::f64::consts::PI * i as f64 / ARC as f64;
        out.push(b + rb * (n * t.cos() + d * t.sin()));
    }
    for i in 0..=ARC {
        let t = std::f64::consts::PI * i as f64 / ARC as f64;
        out.push(a + ra * (-n * t.cos() - d * t.sin()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_has_exact_area_and_soft_edges() {
        let mut c = Canvas::filled(20, 20, [0.0; 3]);
        let sq = [
            DVec2::new(2.5, 3.0),
            DVec2::new(12.5, 3.0),
            DVec2::new(12.5, 13.0),
            DVec2::new(2.5, 13.0),
        ];
        c.fill(&sq, &|_| [255.0; 3], 1.0, true);
        let area: f32 = c.mask.iter().sum();
        assert!((area - 100.0).abs() < 1e-3, "{area}");
        // Half-covered column at x = 2 (the edge at 2.5).
        assert!((c.mask[5 * 20 + 2] - 0.5).abs() < 1e-4);
        assert!((c.rgb[5 * 20 + 5][0] - 255.0).abs() < 1e-3);
        // Clipped polygons do not panic and cover only the canvas.
        let big = [
            DVec2::new(-10.0, -10.0),
            DVec2::new(40.0, -10.0),
            DVec2::new(40.0, 40.0),
        ];
        c.fill(&big, &|_| [1.0; 3], 1.0, false);
    }

    #[test]
    fn ellipse_area_is_close_to_pi_ab() {
        let mut c = Canvas::filled(64, 64, [0.0; 3]);
        c.fill(
            &ellipse(DVec2::new(32.3, 30.7), DVec2::new(20.0, 10.0), 0.4, 64),
            &|_| [0.0; 3],
            1.0,
            true,
        );
        let area: f32 = c.mask.iter().sum();
        let exact = std::f32::consts::PI * 200.0;
        assert!((area / exact - 1.0).abs() < 0.01, "{area} vs {exact}");
    }
}
