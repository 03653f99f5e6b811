//! Small anti-aliased drawing primitives on RGB planes: thick lines by exact distance to the segment
//! (coverage = half width + 0.5 - distance, clamped), filled discs, polylines and 8x8 bitmap text (the
//! public-domain `font8x8` glyphs, scaled), enough for overlays and legends without any font files.

use font8x8::{UnicodeFonts, BASIC_FONTS};
use glam::DVec2;

use crate::io::plane::Plane;

/// An RGB colour.
pub type Rgb = [u8; 3];

fn blend(dst: &mut Rgb, c: Rgb, a: f64) {
    if a <= 0.0 {
        return;
    }
    let a = a.min(1.0);
    for k in 0..3 {
        dst[k] = (f64::from(dst[k]) * (1.0 - a) + f64::from(c[k]) * a).round() as u8;
    }
}

/// Draws a line segment `width` pixels wide with anti-aliased edges.
pub fn line(img: &mut Plane<Rgb>, a: DVec2, b: DVec2, width: f64, c: Rgb) {
    let r = 0.5 * width + 1.0;
    let (w, h) = (img.width() as f64, img.height() as f64);
    let x0 = (a.x.min(b.x) - r).floor().max(0.0) as usize;
    let y0 = (a.y.min(b.y) - r).floor().max(0.0) as usize;
    let x1 = (a.x.max(b.x) + r).ceil().min(w - 1.0);
    let y1 = (a.y.max(b.y) + r).ceil().min(h - 1.0);
    if x1 < 0.0 || y1 < 0.0 || !(a.is_finite() && b.is_finite()) {
        return;
    }
    let ab = b - a;
    let len2 = ab.length_squared().max(1e-12);
    for y in y0..=y1 as usize {
        let row = img.row_mut(y);
        for (x, px) in row.iter_mut().enumerate().take(x1 as usize + 1).skip(x0) {
            let p = DVec2::new(x as f64, y as f64);
            let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
            let d = (p - (a + ab * t)).length();
            blend(px, c, 0.5 * width + 0.5 - d);
        }
    }
}

/// Draws a polyline (closed when `closed`).
pub fn polyline(img: &mut Plane<Rgb>, pts: &[DVec2], closed: bool, width: f64, c: Rgb) {
    for w in pts.windows(2) {
        line(img, w[0], w[1], width, c);
    }
    if closed && pts.len() > 2 {
        line(img, pts[pts.len() - 1], pts[0], width, c);
    }
}

/// Draws a filled disc.
pub fn disc(img: &mut Plane<Rgb>, centre: DVec2, radius: f64, c: Rgb) {
    line(img, centre, centre, 2.0 * radius, c);
}

/// Draws text with its top-left corner at `at`, each glyph 8 x `scale` pixels, on a dark backing box.
pub fn text(img: &mut Plane<Rgb>, at: DVec2, s: &str, scale: usize, c: Rgb) {
    let scale = scale.max(1);
    let (w, h) = (img.width(), img.height());
    let box_w = 8 * scale * s.chars().count() + 4;
    let box_h = 8 * scale + 4;
    let (bx, by) = (
        (at.x - 2.0).max(0.0) as usize,
        (at.y - 2.0).max(0.0) as usize,
    );
    for y in by..(by + box_h).min(h) {
        for x in bx..(bx + box_w).min(w) {
            blend(&mut img.row_mut(y)[x], [0, 0, 0], 0.55);
        }
    }
    for (i, ch) in s.chars().enumerate() {
        let glyph = BASIC_FONTS.get(ch).or_else(|| BASIC_FONTS.get('?'));
        let Some(glyph) = glyph else { continue };
        for (gy, bits) in glyph.iter().enumerate() {
            for gx in 0..8 {
                if bits & (1 << gx) == 0 {
                    continue;
                }
                for sy in 0..scale {
                    for sx in 0..scale {
                        let x = at.x as usize + (i * 8 + gx) * scale + sx;
                        let y = at.y as usize + gy * scale + sy;
                        if x < w && y < h {
                            img.row_mut(y)[x] = c;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_antialiased_and_clipped() {
        let mut img = Plane::filled(20, 10, [0u8; 3]);
        line(
            &mut img,
            DVec2::new(-5.0, 5.0),
            DVec2::new(30.0, 5.0),
            2.0,
            [255, 0, 0],
        );
        assert_eq!(img.row(5)[10], [255, 0, 0]);
        let edge = img.row(4)[10][0];
        assert!(
            edge > 0 && edge < 255,
            "partial coverage at the edge: {edge}"
        );
        assert_eq!(img.row(1)[10], [0, 0, 0]);
    }

    #[test]
    fn text_draws_glyph_pixels() {
        let mut img = Plane::filled(40, 20, [0u8; 3]);
        text(&mut img, DVec2::new(2.0, 2.0), "H", 1, [255, 255, 255]);
        let lit = img
            .as_slice()
            .iter()
            .filter(|p| **p == [255, 255, 255])
            .count();
        assert!(lit > 10, "{lit}");
    }
}
