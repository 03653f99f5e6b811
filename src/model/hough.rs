//! Leg widths by line Hough transform (the paper's "Global Leg Shape Extraction", Eq. 4).
//!
//! For each frame and each leg segment (thigh: hip to knee; shank: knee to ankle) a (rho, theta) line Hough
//! transform is computed over a band around the model's segment axis, with theta restricted to a few degrees
//! about the model's orientation and votes weighted by edge strength. The pair of peaks on opposite sides of
//! the axis, at (nearly) the same orientation and at a separation within the expected range, gives the leg
//! width of that frame and its strength `p_t`; [`weighted_width`] combines frames by Eq. 4,
//! `w_m = sum(p_t w_t) / sum(p_t)`. The paper publishes no Hough parameters: the defaults below follow
//! `METHOD.md` 1.5 (theta within +-12 deg of the model angle, 1 deg and 1 px bins), except that the widths
//! searched are a wide absolute range in units of height rather than 0.5-1.6 times the bare-leg prior, which
//! cannot find wide trousers (three times the bare ankle); the pair must straddle the model axis instead.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::plane::Plane;

/// Hough settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoughConfig {
    /// Half range of line orientations searched about the model's segment angle, degrees (METHOD.md: 10-15).
    pub theta_half_range_deg: f64,
    /// Orientation bin, degrees.
    pub theta_step_deg: f64,
    /// Distance bin, pixels.
    pub rho_step_px: f64,
    /// Largest offset of the pair's centre line from the model axis, as a fraction of the pair's width: the
    /// two edges of a leg straddle its axis; an edge of the other leg beside it does not.
    pub max_centre_offset_ratio: f64,
    /// Largest orientation difference between the two lines of a pair, in bins.
    pub max_pair_theta_bins: usize,
    /// Margin of the band searched beyond half the largest width, pixels.
    pub band_margin_px: f64,
}

impl Default for HoughConfig {
    fn default() -> Self {
        Self {
            theta_half_range_deg: 12.0,
            theta_step_deg: 1.0,
            rho_step_px: 1.0,
            max_centre_offset_ratio: 0.4,
            // A thigh tapering from 0.14 H to 0.08 H over its 0.245 H length has edges 14 deg apart.
            max_pair_theta_bins: 16,
            band_margin_px: 3.0,
        }
    }
}

/// A segment to measure: its axis from `a` to `b` in pixels, and the range of plausible widths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Proximal end of the axis (hip or knee).
    pub a: DVec2,
    /// Distal end of the axis (knee or ankle).
    pub b: DVec2,
    /// Smallest plausible width, pixels.
    pub min_width: f64,
    /// Largest plausible width, pixels (wide trousers and skirts reach several times the bare leg).
    pub max_width: f64,
}

/// The two edges of a segment found in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinePair {
    /// Width at the middle of the segment: distance between the two lines across the axis, pixels.
    pub width: f64,
    /// Width across the axis at the segment's proximal end `a` (the lines may converge: a leg tapers).
    pub width_a: f64,
    /// Width across the axis at the distal end `b`.
    pub width_b: f64,
    /// Orientation offset of the pair from the model axis, degrees.
    pub theta_offset_deg: f64,
    /// Signed offset of the pair's centre line from the model axis, pixels.
    pub centre_offset_px: f64,
    /// Strength: the smaller of the two peaks' votes (`p_t` of Eq. 4).
    pub strength: f64,
}

/// Finds the best pair of edge lines along `seg` in the edge-strength image `edges`, if any satisfies the
/// orientation and separation constraints.
pub fn measure_segment(edges: &Plane<f32>, seg: &Segment, cfg: &HoughConfig) -> Option<LinePair> {
    let axis = seg.b - seg.a;
    let len = axis.length();
    if len < 2.0 || seg.max_width <= seg.min_width || seg.min_width <= 0.0 {
        return None;
    }
    let u = axis / len;
    let n = DVec2::new(-u.y, u.x);
    let centre = (seg.a + seg.b) * 0.5;
    let half_band = 0.5 * seg.max_width + cfg.band_margin_px;
    let n_theta = (2.0 * cfg.theta_half_range_deg / cfg.theta_step_deg).round() as usize + 1;
    let n_rho = (2.0 * half_band / cfg.rho_step_px).ceil() as usize + 3;
    let rho0 = -half_band - cfg.rho_step_px;
    // Normals of the candidate lines, precomputed (OpenCV/imageproc habit).
    let normals: Vec<(f64, DVec2)> = (0..n_theta)
        .map(|k| {
            let t = (k as f64 * cfg.theta_step_deg - cfg.theta_half_range_deg).to_radians();
            (
                t,
                DVec2::new(n.x * t.cos() - n.y * t.sin(), n.x * t.sin() + n.y * t.cos()),
            )
        })
        .collect();
    let mut acc = vec![0.0f64; n_theta * n_rho];

    // Pixels of the band: within the segment's length (trimmed at both ends, where the other segment and the
    // joint bulge confuse the edges) and within `half_band` of the axis.
    let trim = 0.12 * len;
    let corners = [
        seg.a + n * half_band,
        seg.a - n * half_band,
        seg.b + n * half_band,
        seg.b - n * half_band,
    ];
    let (w, h) = (edges.width() as f64, edges.height() as f64);
    let x0 = corners
        .iter()
        .map(|c| c.x)
        .fold(f64::MAX, f64::min)
        .floor()
        .max(0.0) as usize;
    let x1 = corners
        .iter()
        .map(|c| c.x)
        .fold(f64::MIN, f64::max)
        .ceil()
        .min(w - 1.0);
    let y0 = corners
        .iter()
        .map(|c| c.y)
        .fold(f64::MAX, f64::min)
        .floor()
        .max(0.0) as usize;
    let y1 = corners
        .iter()
        .map(|c| c.y)
        .fold(f64::MIN, f64::max)
        .ceil()
        .min(h - 1.0);
    if x1 < 0.0 || y1 < 0.0 {
        return None;
    }
    let (x1, y1) = (x1 as usize, y1 as usize);
    for y in y0..=y1 {
        let row = edges.row(y);
        for (x, &e) in row.iter().enumerate().take(x1 + 1).skip(x0) {
            if e <= 0.0 {
                continue;
            }
            let d = DVec2::new(x as f64, y as f64) - seg.a;
            let along = d.dot(u);
            if along < trim || along > len - trim || d.dot(n).abs() > half_band {
                continue;
            }
            let p = DVec2::new(x as f64, y as f64) - centre;
            for (k, (_, nk)) in normals.iter().enumerate() {
                let r = (p.dot(*nk) - rho0) / cfg.rho_step_px;
                // For r >= 0 truncation is the floor (without a libm call in the inner loop).
                if r < 0.0 || r as usize + 1 >= n_rho {
                    continue;
                }
                let i = r as usize;
                let f = r - i as f64;
                let i = k * n_rho + i;
                acc[i] += f64::from(e) * (1.0 - f);
                acc[i + 1] += f64::from(e) * f;
            }
        }
    }

    // Best peak on each side (rho < 0 and rho > 0) for each theta, then the best compatible pair.
    let rho_of = |i: usize| rho0 + i as f64 * cfg.rho_step_px;
    let side_peaks: Vec<[(f64, f64); 2]> = (0..n_theta)
        .map(|k| {
            let row = &acc[k * n_rho..(k + 1) * n_rho];
            let mut best = [(0.0, 0.0); 2];
            for (i, &v) in row.iter().enumerate() {
                let r = rho_of(i);
                let s = usize::from(r > 0.0);
                if v > best[s].1 {
                    best[s] = (r, v);
                }
            }
            best
        })
        .collect();
    let (min_w, max_w) = (seg.min_width, seg.max_width);
    let mut best: Option<LinePair> = None;
    for (k1, p1) in side_peaks.iter().enumerate() {
        for (k2, p2) in side_peaks.iter().enumerate() {
            if k1.abs_diff(k2) > cfg.max_pair_theta_bins {
                continue;
            }
            let (neg, pos) = (p1[0], p2[1]);
            // Where each line crosses the perpendicular to the axis at fraction s of the segment.
            let cross = |s: f64, rho: f64, nk: DVec2| {
                let c = u * ((s - 0.5) * len);
                (rho - c.dot(nk)) / n.dot(nk)
            };
            let width_at = |s: f64| cross(s, pos.0, normals[k2].1) - cross(s, neg.0, normals[k1].1);
            let width = width_at(0.5);
            let strength = neg.1.min(pos.1);
            let centre =
                0.5 * (cross(0.5, pos.0, normals[k2].1) + cross(0.5, neg.0, normals[k1].1));
            if width < min_w
                || width > max_w
                || strength <= 0.0
                || centre.abs() > cfg.max_centre_offset_ratio * width
            {
                continue;
            }
            if best.is_none_or(|b| strength > b.strength) {
                best = Some(LinePair {
                    width,
                    width_a: width_at(0.0),
                    width_b: width_at(1.0),
                    theta_offset_deg: 0.5 * (normals[k1].0 + normals[k2].0).to_degrees(),
                    centre_offset_px: centre,
                    strength,
                });
            }
        }
    }
    best
}

/// Eq. 4: the strength-weighted mean width `sum(p_t w_t) / sum(p_t)` over frames, or `None` if no frame
/// gave a measurement.
pub fn weighted_width(pairs: impl IntoIterator<Item = LinePair>) -> Option<f64> {
    let (num, den) = pairs.into_iter().fold((0.0, 0.0), |(n, d), p| {
        (n + p.strength * p.width, d + p.strength)
    });
    (den > 0.0).then(|| num / den)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Draws the two edges of a `width`-wide bar along `a -> b` (plus clutter) into an edge image.
    fn bar_edges(a: DVec2, b: DVec2, width: f64, clutter: bool) -> Plane<f32> {
        let mut p = Plane::new(200, 200);
        let u = (b - a).normalize();
        let n = DVec2::new(-u.y, u.x);
        let len = (b - a).length();
        for s in 0..(len as usize * 4) {
            let c = a + u * (s as f64 * 0.25);
            for side in [-0.5, 0.5] {
                let q = c + n * (side * width);
                let (x, y) = (q.x.round() as usize, q.y.round() as usize);
                p.row_mut(y)[x] = 1.0;
            }
        }
        if clutter {
            // A horizontal line crossing the band: must not be taken for a leg edge.
            for x in 0..200 {
                p.row_mut(100)[x] = 1.0;
            }
        }
        p
    }

    #[test]
    fn measures_a_tapered_leg_at_both_ends() {
        let (a, b) = (DVec2::new(100.0, 20.0), DVec2::new(110.0, 170.0));
        let (wa, wb) = (44.0, 24.0);
        let mut p = Plane::new(200, 200);
        let u = (b - a).normalize();
        let n = DVec2::new(-u.y, u.x);
        let len = (b - a).length();
        for s in 0..(len as usize * 4) {
            let t = s as f64 * 0.25 / len;
            let c = a + (b - a) * t;
            let w = wa + (wb - wa) * t;
            for side in [-0.5, 0.5] {
                let q = c + n * (side * w);
                p.row_mut(q.y.round() as usize)[q.x.round() as usize] = 1.0;
            }
        }
        let seg = Segment {
            a,
            b,
            min_width: 10.0,
            max_width: 60.0,
        };
        let pair = measure_segment(&p, &seg, &HoughConfig::default()).unwrap();
        assert!((pair.width_a - wa).abs() < 2.5, "{pair:?}");
        assert!((pair.width_b - wb).abs() < 2.5, "{pair:?}");
    }

    #[test]
    fn finds_the_width_of_a_tilted_bar() {
        for &(tilt, width) in &[(0.0f64, 30.0), (12.0, 24.0), (-20.0, 40.0)] {
            let a = DVec2::new(100.0, 30.0);
            let t = tilt.to_radians();
            let b = a + 140.0 * DVec2::new(t.sin(), t.cos());
            let edges = bar_edges(a, b, width, true);
            // The model axis is off by 5 degrees and 3 px: the Hough must correct for both.
            let m = 5f64.to_radians();
            let bm = a + 140.0 * DVec2::new((t + m).sin(), (t + m).cos());
            let seg = Segment {
                a: a + DVec2::new(3.0, 0.0),
                b: bm + DVec2::new(3.0, 0.0),
                min_width: 15.0,
                max_width: 51.0,
            };
            let pair = measure_segment(&edges, &seg, &HoughConfig::default()).unwrap();
            assert!((pair.width - width).abs() < 1.5, "{tilt} {width}: {pair:?}");
            assert!(
                (pair.width_a - width).abs() < 2.0 && (pair.width_b - width).abs() < 2.0,
                "{pair:?}"
            );
            assert!(pair.theta_offset_deg.abs() < 8.0, "{pair:?}");
        }
    }

    #[test]
    fn no_edges_no_width_and_eq4_weights_by_strength() {
        let edges = Plane::new(50, 50);
        let seg = Segment {
            a: DVec2::new(25.0, 5.0),
            b: DVec2::new(25.0, 45.0),
            min_width: 5.0,
            max_width: 17.0,
        };
        assert!(measure_segment(&edges, &seg, &HoughConfig::default()).is_none());
        let p = |width, strength| LinePair {
            width,
            width_a: width,
            width_b: width,
            theta_offset_deg: 0.0,
            centre_offset_px: 0.0,
            strength,
        };
        assert_eq!(weighted_width([p(10.0, 1.0), p(20.0, 3.0)]), Some(17.5));
        assert_eq!(weighted_width(std::iter::empty()), None);
    }
}
