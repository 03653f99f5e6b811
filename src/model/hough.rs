//! Leg widths by line Hough transform (the paper's "Global Leg Shape Extraction", Eq. 4).
//!
//! For each frame and each leg segment (thigh: hip to knee; shank: knee to ankle) a (rho, theta) line Hough
//! transform is computed over a band around the model's segment axis (stopping short of a bent joint), with
//! theta restricted to a few degrees about the model's orientation and votes weighted by edge strength. A
//! pair of peaks on opposite sides of the axis, at (nearly) the same orientation and at a separation within
//! the expected range, gives the leg width of that frame and its strength `p_t`: the innermost strong line
//! on each side if they make a pair, else the strongest pair; [`weighted_width`] combines frames by Eq. 4,
//! `w_m = sum(p_t w_t) / sum(p_t)`. The paper publishes no Hough parameters: the defaults below follow
//! `docs/method.md` 1.5 (theta within +-12 deg of the model angle, 1 deg and 1 px bins), except that the widths
//! searched are a wide absolute range in units of height rather than 0.5-1.6 times the bare-leg prior, which
//! cannot find wide trousers (three times the bare ankle); the pair must straddle the model axis instead.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::io::plane::Plane;

/// Fraction of the segment's length trimmed at each end at least, where the joint's bulge and the next
/// segment confuse the edges.
const END_TRIM: f64 = 0.12;
/// Largest joint bend the end trim follows, degrees (a knee in swing bends up to about 65 deg).
const MAX_TRIMMED_BEND_DEG: f64 = 70.0;
/// Least fraction of the segment's length the band must keep after trimming for its lines to be read.
const MIN_BAND_FRACTION: f64 = 0.3;

/// Hough settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoughConfig {
    /// Half range of line orientations searched about the model's segment angle, degrees (docs/method.md: 10-15).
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
    /// A line at least this fraction of the strongest on its side of the axis counts as a candidate edge of
    /// the leg itself; the innermost candidate on each side is paired first. Faint texture and shading
    /// lines inside a leg reach about a tenth of a leg edge.
    pub inner_edge_ratio: f64,
    /// Lines within this distance of the innermost candidate (at the segment's middle) are taken for the
    /// same edge, pixels.
    pub edge_cluster_px: f64,
    /// Which frames' pairs the knee-above width averages (Eq. 4).
    #[serde(default)]
    pub knee_above_frames: KneeAboveFrames,
}

/// Which frames' pairs give the width above the knee (the thigh's, at the knee).
///
/// Where the other leg is in the same cloth its thigh hides this thigh's inner edge wherever the two
/// overlap, and the strong pairs come from frames where the thighs nearly cross: the pair spans both, and
/// on the synthetic walker's wide trousers the knee above reads up to 14.7 % too wide with [`Self::All`].
/// [`Self::ClearOfOtherLeg`] (docs/method.md 1.5: reject the frames where the legs overlap), the default,
/// measures it within 4.3 % on every scene. (Before the fit's outline stopped the back edges at the bent
/// knee's inner corner, `body2d::inner_knee_cut`, the rigid fit refitted with those accurate widths lost
/// the knee on two wide-trouser scenes.)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum KneeAboveFrames {
    /// Every frame's pair, like the other levels.
    All,
    /// Only frames where the other leg's thigh is clear of this one at the knee, by the model's pose; where
    /// no frame is, the knee below's width (the outline taken as continuous at the knee).
    #[default]
    ClearOfOtherLeg,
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
            inner_edge_ratio: 0.4,
            edge_cluster_px: 2.0,
            knee_above_frames: KneeAboveFrames::ClearOfOtherLeg,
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
    /// Bend of the joint at `a` and at `b` (the angle between this segment and the next, 0 for a straight
    /// joint or none), degrees: the band stops short of a bent joint (see [`measure_segment`]).
    pub bend_deg: [f64; 2],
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

#[cfg(test)]
impl LinePair {
    /// A pair of parallel lines `width` apart, centred on the axis (test fixture).
    pub(crate) fn parallel(width: f64, strength: f64) -> Self {
        Self {
            width,
            width_a: width,
            width_b: width,
            theta_offset_deg: 0.0,
            centre_offset_px: 0.0,
            strength,
        }
    }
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
    // joint bulge confuse the edges) and within `half_band` of the axis. At a joint bent by `b` the inner
    // edges of the two segments meet `w/2 tan(b/2)` before the joint, and beyond that the band would take
    // the next segment's edge, leaning away from this one's (a thigh read at a knee bent 55 deg came out
    // 10-15 % too wide): the trim covers that for the widest width searched.
    let trim_at = |bend_deg: f64| {
        let bend = bend_deg.abs().min(MAX_TRIMMED_BEND_DEG).to_radians();
        (END_TRIM * len).max(0.5 * seg.max_width * (0.5 * bend).tan() + cfg.band_margin_px)
    };
    let (trim_a, trim_b) = (trim_at(seg.bend_deg[0]), trim_at(seg.bend_deg[1]));
    if trim_a + trim_b > (1.0 - MIN_BAND_FRACTION) * len {
        return None;
    }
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
            if along < trim_a || along > len - trim_b || d.dot(n).abs() > half_band {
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
    // Where a line crosses the perpendicular to the axis at fraction s of the segment.
    let cross = |s: f64, rho: f64, nk: DVec2| {
        let c = u * ((s - 0.5) * len);
        (rho - c.dot(nk)) / n.dot(nk)
    };
    let pair = |(k1, r1, v1): (usize, f64, f64), (k2, r2, v2): (usize, f64, f64)| {
        let width_at = |s: f64| cross(s, r2, normals[k2].1) - cross(s, r1, normals[k1].1);
        let width = width_at(0.5);
        let strength = v1.min(v2);
        let centre = 0.5 * (cross(0.5, r2, normals[k2].1) + cross(0.5, r1, normals[k1].1));
        let ok = k1.abs_diff(k2) <= cfg.max_pair_theta_bins
            && width >= min_w
            && width <= max_w
            && strength > 0.0
            && centre.abs() <= cfg.max_centre_offset_ratio * width;
        ok.then(|| LinePair {
            width,
            width_a: width_at(0.0),
            width_b: width_at(1.0),
            theta_offset_deg: 0.5 * (normals[k1].0 + normals[k2].0).to_degrees(),
            centre_offset_px: centre,
            strength,
        })
    };
    // The leg's own edges first: on each side the innermost line of those nearly as strong as the side's
    // strongest. Where the other leg overlaps this one partly, its outer edge runs beside this leg's edge,
    // often stronger (against the background rather than against the other leg), and a pair with it reads
    // the two legs' union (a thigh 15-25 % too wide at the knee on the synthetic walker's wide trousers).
    let side_max = [0, 1].map(|side| side_peaks.iter().map(|p| p[side].1).fold(0.0, f64::max));
    let inner = [0, 1].map(|side| {
        let mut lines: Vec<(usize, f64, f64, f64)> = Vec::new();
        for k in 0..n_theta {
            let row = &acc[k * n_rho..(k + 1) * n_rho];
            for i in 1..n_rho - 1 {
                let (r, v) = (rho_of(i), row[i]);
                if usize::from(r > 0.0) == side
                    && v >= cfg.inner_edge_ratio * side_max[side]
                    && v >= row[i - 1]
                    && v >= row[i + 1]
                {
                    lines.push((k, r, v, cross(0.5, r, normals[k].1).abs()));
                }
            }
        }
        let nearest = lines.iter().map(|l| l.3).fold(f64::MAX, f64::min);
        // The strongest of the lines at the innermost one's place (the same edge votes in several theta bins).
        lines
            .into_iter()
            .filter(|l| l.3 <= nearest + cfg.edge_cluster_px)
            .fold(None, |b: Option<(usize, f64, f64, f64)>, l| {
                if b.is_none_or(|b| l.2 > b.2) {
                    Some(l)
                } else {
                    b
                }
            })
            .map(|(k, r, v, _)| (k, r, v))
    });
    if let [Some(a), Some(b)] = inner {
        if let Some(p) = pair(a, b) {
            return Some(p);
        }
    }
    // Otherwise the strongest compatible pair of each theta's strongest lines.
    let mut best: Option<LinePair> = None;
    for (k1, p1) in side_peaks.iter().enumerate() {
        for (k2, p2) in side_peaks.iter().enumerate() {
            let (neg, pos) = (p1[0], p2[1]);
            if let Some(p) = pair((k1, neg.0, neg.1), (k2, pos.0, pos.1)) {
                if best.is_none_or(|b| p.strength > b.strength) {
                    best = Some(p);
                }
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
            bend_deg: [0.0; 2],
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
                bend_deg: [0.0; 2],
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
    fn pairs_the_legs_own_edges_before_a_stronger_edge_beside_it() {
        let (a, b) = (DVec2::new(100.0, 20.0), DVec2::new(100.0, 170.0));
        let mut edges = bar_edges(a, b, 30.0, false);
        // The other leg's outer edge 12 px beyond this leg's back edge, twice as strong.
        for y in 20..=170 {
            edges.row_mut(y)[73] = 2.0;
        }
        let seg = Segment {
            a,
            b,
            min_width: 10.0,
            max_width: 60.0,
            bend_deg: [0.0; 2],
        };
        let pair = measure_segment(&edges, &seg, &HoughConfig::default()).unwrap();
        assert!((pair.width - 30.0).abs() < 1.5, "{pair:?}");
        // Without the leg's own back edge, the other leg's edge is all there is.
        let mut lone = Plane::new(200, 200);
        for y in 20..=170 {
            lone.row_mut(y)[115] = 1.0;
            lone.row_mut(y)[73] = 2.0;
        }
        let pair = measure_segment(&lone, &seg, &HoughConfig::default()).unwrap();
        assert!((pair.width - 42.0).abs() < 1.5, "{pair:?}");
    }

    #[test]
    fn a_bent_joint_shortens_the_band_and_a_band_too_short_reads_nothing() {
        let (a, b) = (DVec2::new(100.0, 20.0), DVec2::new(100.0, 60.0));
        let edges = bar_edges(a, b, 20.0, false);
        let seg = |bend| Segment {
            a,
            b,
            min_width: 10.0,
            max_width: 60.0,
            bend_deg: [0.0, bend],
        };
        let cfg = HoughConfig::default();
        assert!(measure_segment(&edges, &seg(0.0), &cfg).is_some());
        // A 60 deg bend trims 0.5 * 60 * tan(30 deg) + 3 = 20 px of the 40 px segment: still read.
        assert!(measure_segment(&edges, &seg(60.0), &cfg).is_some());
        // At 70 deg the trims leave less than 30 % of the length.
        assert!(measure_segment(&edges, &seg(70.0), &cfg).is_none());
    }

    #[test]
    fn no_edges_no_width_and_eq4_weights_by_strength() {
        let edges = Plane::new(50, 50);
        let seg = Segment {
            a: DVec2::new(25.0, 5.0),
            b: DVec2::new(25.0, 45.0),
            min_width: 5.0,
            max_width: 17.0,
            bend_deg: [0.0; 2],
        };
        assert!(measure_segment(&edges, &seg, &HoughConfig::default()).is_none());
        let p = LinePair::parallel;
        assert_eq!(weighted_width([p(10.0, 1.0), p(20.0, 3.0)]), Some(17.5));
        assert_eq!(weighted_width(std::iter::empty()), None);
    }
}
