//! The a-priori leg occlusion model (Fig. 6 of the paper): for each contour point and each phase of the leg's
//! own gait cycle, the expected visibility, 1 where the point is seen and 0 where the other leg hides it,
//! smoothed in space and time so that the snake's image term (Eq. 8) fades smoothly where legs cross.
//!
//! Computed from the mean gait (the normative curves) and the mean leg shape (anthropometric widths), as the
//! paper says. In a side view the near leg is in front, so only the far leg is occluded: a far-leg contour
//! point is hidden when it falls inside the near leg's outline, the near leg being half a cycle away.
//! Smoothing follows docs/method.md 1.6 (Gaussian, sigma about 2 contour points and about 2 % of the cycle).

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::normative::NormativeCurves;
use crate::body::body2d::{leg_joints, leg_outline, LegGeometry, LegWidths};
use crate::body::Direction;
use crate::body::Proportions;

/// Settings of the occlusion model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OcclusionConfig {
    /// Phase bins over one cycle (50 = the normative data's 2 % steps).
    pub phases: usize,
    /// Contour points per leg side, hip to ankle.
    pub points: usize,
    /// Spatial smoothing, sigma in contour points (docs/method.md 1.6).
    pub sigma_points: f64,
    /// Temporal smoothing, sigma as a fraction of the cycle (docs/method.md 1.6).
    pub sigma_cycle: f64,
}

impl Default for OcclusionConfig {
    fn default() -> Self {
        Self {
            phases: 50,
            points: 16,
            sigma_points: 2.0,
            sigma_cycle: 0.02,
        }
    }
}

/// Expected visibility of the far leg's contour points over its gait cycle (the near leg is always visible).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Occlusion {
    /// Phase bins.
    pub phases: usize,
    /// Points per side.
    pub points: usize,
    /// Front contour visibility, `phases` x `points`, row-major by phase.
    pub far_front: Vec<f64>,
    /// Back contour visibility, `phases` x `points`, row-major by phase.
    pub far_back: Vec<f64>,
}

fn point_in_polygon(p: DVec2, poly: &[DVec2]) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn gaussian_kernel(sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f64 = k.iter().sum();
    k.into_iter().map(|v| v / s).collect()
}

/// Smooths a `rows` x `cols` table: periodic along rows (phase), clamped along columns (contour).
fn smooth(table: &[f64], rows: usize, cols: usize, sigma_rows: f64, sigma_cols: f64) -> Vec<f64> {
    let kr = gaussian_kernel(sigma_rows);
    let kc = gaussian_kernel(sigma_cols);
    let (hr, hc) = ((kr.len() / 2) as isize, (kc.len() / 2) as isize);
    let mut tmp = vec![0.0; table.len()];
    for r in 0..rows {
        for c in 0..cols {
            tmp[r * cols + c] = kc
                .iter()
                .enumerate()
                .map(|(i, w)| {
                    let cc = (c as isize + i as isize - hc).clamp(0, cols as isize - 1) as usize;
                    w * table[r * cols + cc]
                })
                .sum();
        }
    }
    let mut out = vec![0.0; table.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[r * cols + c] = kr
                .iter()
                .enumerate()
                .map(|(i, w)| {
                    let rr = (r as isize + i as isize - hr).rem_euclid(rows as isize) as usize;
                    w * tmp[rr * cols + c]
                })
                .sum();
        }
    }
    out
}

impl Occlusion {
    /// Builds the model from the mean gait and the mean leg shape.
    pub fn build(curves: &NormativeCurves, p: &Proportions, cfg: &OcclusionConfig) -> Self {
        // Any height works: visibility is scale-free. 1000 px keeps the geometry well resolved.
        let h = 1000.0;
        let g = LegGeometry::new(p, h);
        let widths = LegWidths::prior(p, h);
        let hip = DVec2::new(0.0, 0.0);
        let n = cfg.points;
        let pose = |phase: f64| {
            let j = leg_joints(
                hip,
                curves.hip.mean.sample(phase),
                curves.knee.mean.sample(phase),
                curves.ankle.mean.sample(phase) + g.ankle_offset_deg,
                &g,
                Direction::LeftToRight,
            );
            leg_outline(&j, &widths, n, Direction::LeftToRight)
        };
        let mut front = vec![0.0; cfg.phases * n];
        let mut back = vec![0.0; cfg.phases * n];
        for k in 0..cfg.phases {
            let phase = k as f64 / cfg.phases as f64;
            let (ff, fb) = pose(phase);
            let (nf, nb) = pose(phase + 0.5);
            let poly: Vec<DVec2> = nf.iter().copied().chain(nb.iter().rev().copied()).collect();
            for i in 0..n {
                front[k * n + i] = if point_in_polygon(ff[i], &poly) {
                    0.0
                } else {
                    1.0
                };
                back[k * n + i] = if point_in_polygon(fb[i], &poly) {
                    0.0
                } else {
                    1.0
                };
            }
        }
        let sr = cfg.sigma_cycle * cfg.phases as f64;
        Self {
            phases: cfg.phases,
            points: n,
            far_front: smooth(&front, cfg.phases, n, sr, cfg.sigma_points),
            far_back: smooth(&back, cfg.phases, n, sr, cfg.sigma_points),
        }
    }

    /// Visibility of point `s` in [0, 1] (hip to ankle) on the front (`front = true`) or back contour of the
    /// far leg at its own phase `phase` (cycles), interpolated in both directions.
    pub fn far_visibility(&self, phase: f64, s: f64, front: bool) -> f64 {
        self.far_at(phase).visibility(s, front)
    }

    /// The far leg's visibility at phase `phase` (cycles), for looking up many points of one pose
    /// ([`Self::far_visibility`] with the phase's rows found once).
    pub fn far_at(&self, phase: f64) -> FarVisibility<'_> {
        // u >= 0, so truncation is the floor (no libm call).
        let u = phase.rem_euclid(1.0) * self.phases as f64;
        let (r0, fr) = (u as usize % self.phases, u - (u as usize) as f64);
        FarVisibility {
            occlusion: self,
            r0,
            r1: (r0 + 1) % self.phases,
            fr,
        }
    }
}

/// [`Occlusion`] at one phase of the far leg: see [`Occlusion::far_at`].
#[derive(Clone, Copy, Debug)]
pub struct FarVisibility<'a> {
    occlusion: &'a Occlusion,
    r0: usize,
    r1: usize,
    fr: f64,
}

impl FarVisibility<'_> {
    /// Visibility of point `s` in [0, 1] (hip to ankle) on the front (`front = true`) or back contour,
    /// interpolated between the two phase rows and the two nearest points.
    pub fn visibility(&self, s: f64, front: bool) -> f64 {
        let o = self.occlusion;
        let table = if front { &o.far_front } else { &o.far_back };
        // v >= 0, so truncation is the floor (no libm call: this runs for every outline point scored).
        let v = s.clamp(0.0, 1.0) * (o.points - 1) as f64;
        let (c0, fc) = (v as usize, v - (v as usize) as f64);
        let c1 = (c0 + 1).min(o.points - 1);
        let at = |r: usize, c: usize| table[r * o.points + c];
        let top = at(self.r0, c0) * (1.0 - fc) + at(self.r0, c1) * fc;
        let bottom = at(self.r1, c0) * (1.0 - fc) + at(self.r1, c1) * fc;
        top * (1.0 - self.fr) + bottom * self.fr
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::WINTER;

    #[test]
    fn legs_hide_each_other_where_they_cross_and_not_at_double_support() {
        let occ = Occlusion::build(
            &NormativeCurves::embedded(),
            &WINTER,
            &OcclusionConfig::default(),
        );
        let mean_vis = |phase: f64| {
            (0..=10)
                .map(|i| {
                    let s = i as f64 / 10.0;
                    occ.far_visibility(phase, s, true) + occ.far_visibility(phase, s, false)
                })
                .sum::<f64>()
                / 22.0
        };
        // Heel strike (0 %): legs furthest apart, far leg mostly visible. Thighs cross near 20 % and 70 %
        // (docs/method.md 1.3): much of the far leg is hidden there.
        // Heel strike and opposite heel strike (0 %, 50 %): legs furthest apart, the far leg mostly visible
        // (the top of the thigh always overlaps at the shared hip). Where the legs cross (thighs at about
        // 20 % / 70 %, shanks at about 34 % / 84 %; docs/method.md 1.3) a good part of it is hidden.
        assert!(
            mean_vis(0.0) > 0.8 && mean_vis(0.5) > 0.8,
            "{} {}",
            mean_vis(0.0),
            mean_vis(0.5)
        );
        let (k_min, v_min) = (0..100)
            .map(|k| (k, mean_vis(k as f64 / 100.0)))
            .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
        assert!(v_min < 0.7, "{v_min}");
        assert!(
            (20..=36).contains(&k_min) || (70..=86).contains(&k_min),
            "{k_min}"
        );
        for v in occ.far_front.iter().chain(&occ.far_back) {
            assert!((0.0..=1.0 + 1e-12).contains(v));
        }
        // Smooth in time: neighbouring phase bins differ little.
        let jumps = (0..50)
            .map(|k| (mean_vis(k as f64 / 50.0) - mean_vis((k + 1) as f64 / 50.0)).abs())
            .fold(0.0, f64::max);
        assert!(jumps < 0.2, "{jumps}");
    }

    #[test]
    fn polygon_test_is_right() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        assert!(point_in_polygon(DVec2::new(0.5, 0.5), &sq));
        assert!(!point_in_polygon(DVec2::new(1.5, 0.5), &sq));
    }
}
