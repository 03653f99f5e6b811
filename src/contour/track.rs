//! Per-frame leg poses by dynamic programming over the whole sequence: the local rigid adaptation that
//! hands the snakes a start close enough to the walker.
//!
//! The paper warns that the snakes "will get stuck in local minima" when "the initial model is not accurate
//! enough for the observed motion". The global model shares one curve shape between both legs and every
//! cycle, so a walker whose knee swings 20 deg further than the norm starts the snakes 20 deg off. Here each
//! leg's thigh and knee angles are offset from the model in every frame, on a grid, to the offsets that best
//! lay the leg's outline on the edges (the far leg's hidden points weighted down by the occlusion model),
//! subject to smooth change between frames; the best sequence of offsets is found exactly by Viterbi
//! dynamic programming. The foot's angle is then tracked the same way from the sole's edges.

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::body::angles::segment_direction;
use crate::body::body2d::{
    leg_joints, leg_outline, outline_level, LegGeometry, LegWidths, SegmentOutline,
};
use crate::body::Direction;
use crate::model::evidence::FrameEvidence;
use crate::model::fit::{Leg, RigidFrame};
use crate::model::occlusion::Occlusion;

/// Settings of the pose tracking.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackConfig {
    /// Thigh-angle offsets searched: +- this many degrees about the model.
    pub hip_range_deg: f64,
    /// Thigh-angle grid step, degrees.
    pub hip_step_deg: f64,
    /// Knee-angle offsets searched: +- this many degrees (the knee departs from the norm the most).
    pub knee_range_deg: f64,
    /// Knee grid step, degrees.
    pub knee_step_deg: f64,
    /// Foot-angle offsets searched: +- this many degrees.
    pub ankle_range_deg: f64,
    /// Foot grid step, degrees.
    pub ankle_step_deg: f64,
    /// Cost of a change of offset between consecutive frames, per squared degree, in units of mean edge
    /// evidence (0..1): a 4 deg jump costs as much as 0.02 of evidence.
    pub smoothness: f64,
    /// Pull towards the model, per squared degree of offset, to break ties where the image says nothing
    /// (the knee's offsets count a quarter).
    pub prior: f64,
    /// Pull of the thigh towards the model, per squared degree of offset: the rigid model's thigh angle is
    /// good to 2.6 deg RMS on the synthetic walker (issue 4), and a thigh free to follow the edges of each
    /// frame was drawn to clutter, worse than the model it started from. At 16 times [`Self::prior`] a 5 deg
    /// offset must gain 0.04 of mean edge evidence (docs/method.md 0.1).
    #[serde(default = "default_hip_prior")]
    pub hip_prior: f64,
    /// Outline points per side.
    pub points: usize,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            hip_range_deg: 12.0,
            hip_step_deg: 1.5,
            knee_range_deg: 30.0,
            knee_step_deg: 2.0,
            ankle_range_deg: 24.0,
            ankle_step_deg: 2.0,
            smoothness: 0.02 / 16.0,
            prior: 0.0001,
            hip_prior: default_hip_prior(),
            points: 12,
        }
    }
}

fn default_hip_prior() -> f64 {
    0.0016
}

fn grid(range: f64, step: f64) -> Vec<f64> {
    let n = (range / step).round() as i32;
    (-n..=n).map(|i| f64::from(i) * step).collect()
}

/// A grid of offset states: every pair `(a[i], b[j])`, state index `i * b.len() + j`.
#[derive(Clone, Debug)]
struct StateGrid {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl StateGrid {
    fn len(&self) -> usize {
        self.a.len() * self.b.len()
    }

    fn state(&self, s: usize) -> [f64; 2] {
        [self.a[s / self.b.len()], self.b[s % self.b.len()]]
    }
}

/// One max-plus step along one axis of the grid: `out[i] = max_p (src[p] - c (v[i] - v[p])^2)` with its
/// arg-max, for the values `v` of that axis.
fn max_plus(src: &[f64], v: &[f64], c: f64, out: &mut [f64], arg: &mut [usize]) {
    for (i, (o, a)) in out.iter_mut().zip(arg.iter_mut()).enumerate() {
        let mut best = (f64::MIN, 0);
        for (p, &sv) in src.iter().enumerate() {
            let val = sv - c * (v[i] - v[p]).powi(2);
            if val > best.0 {
                best = (val, p);
            }
        }
        (*o, *a) = best;
    }
}

/// Viterbi over frames: `data[k][s]` is the score of state `s` at frame `k` (higher is better) on the
/// state grid; transitions cost `smoothness * (wa |da|^2 + wb |db|^2)`. Runs restart where frames are not
/// consecutive (`breaks[k]` true when frame k does not follow frame k-1).
///
/// The transition cost is a sum of one term per axis, so the best predecessor is found one axis at a time
/// (a separable max-plus transform): `na·nb·(na + nb)` operations per frame instead of `(na·nb)^2`, with
/// the same optimum.
fn viterbi(
    data: &[Vec<f64>],
    grid: &StateGrid,
    weights: [f64; 2],
    smoothness: f64,
    breaks: &[bool],
) -> Vec<usize> {
    let (na, nb) = (grid.a.len(), grid.b.len());
    let n = grid.len();
    let (ca, cb) = (smoothness * weights[0], smoothness * weights[1]);
    let mut acc: Vec<Vec<f64>> = Vec::with_capacity(data.len());
    let mut back: Vec<Vec<usize>> = Vec::with_capacity(data.len());
    // Scratch: best over the b axis for each (predecessor a, current b), and along one a column.
    let (mut inner, mut inner_arg) = (vec![0.0; n], vec![0usize; n]);
    let (mut col, mut col_out, mut col_arg) = (vec![0.0; na], vec![0.0; na], vec![0usize; na]);
    for (k, d) in data.iter().enumerate() {
        if k == 0 || breaks[k] {
            acc.push(d.clone());
            back.push((0..n).collect());
            continue;
        }
        let prev = &acc[k - 1];
        for i in 0..na {
            let r = i * nb..(i + 1) * nb;
            max_plus(
                &prev[r.clone()],
                &grid.b,
                cb,
                &mut inner[r.clone()],
                &mut inner_arg[r],
            );
        }
        let mut row = vec![0.0; n];
        let mut from = vec![0usize; n];
        for j in 0..nb {
            for (i, c) in col.iter_mut().enumerate() {
                *c = inner[i * nb + j];
            }
            max_plus(&col, &grid.a, ca, &mut col_out, &mut col_arg);
            for i in 0..na {
                let p = col_arg[i];
                row[i * nb + j] = col_out[i] + d[i * nb + j];
                from[i * nb + j] = p * nb + inner_arg[p * nb + j];
            }
        }
        acc.push(row);
        back.push(from);
    }
    let mut path = vec![0; data.len()];
    let mut k = data.len();
    while k > 0 {
        k -= 1;
        // End of a run: take its best state; inside a run: follow the back pointer.
        let end = k + 1 == data.len() || breaks[k + 1];
        path[k] = if end {
            acc[k]
                .iter()
                .enumerate()
                .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b })
                .0
        } else {
            back[k + 1][path[k + 1]]
        };
    }
    path
}

/// What the tracker needs.
pub struct TrackInput<'a> {
    /// Smoothed evidence per frame.
    pub evidence: &'a [FrameEvidence],
    /// The model's pose per frame.
    pub frames: &'a [RigidFrame],
    /// Leg widths.
    pub widths: LegWidths,
    /// Segment lengths.
    pub geometry: LegGeometry,
    /// Occlusion model.
    pub occlusion: &'a Occlusion,
    /// The near leg.
    pub near: Leg,
    /// Walking direction.
    pub direction: Direction,
}

/// Tracks both legs through the sequence; returns the frames with the tracked angles and joints.
pub fn track(input: &TrackInput<'_>, cfg: &TrackConfig) -> Vec<RigidFrame> {
    let n = cfg.points;
    let dir = input.direction;
    let breaks: Vec<bool> = (0..input.frames.len())
        .map(|k| k == 0 || input.frames[k].index != input.frames[k - 1].index + 1)
        .collect();
    // The legs are tracked independently: side by side.
    let track_leg = |leg: Leg| {
        let mut out = input.frames.to_vec();
        let far = leg != input.near;
        // Thigh and knee.
        let states = StateGrid {
            a: grid(cfg.hip_range_deg, cfg.hip_step_deg),
            b: grid(cfg.knee_range_deg, cfg.knee_step_deg),
        };
        let levels: Vec<(bool, f64)> = (0..n).map(|k| outline_level(k, n.max(4))).collect();
        let data: Vec<Vec<f64>> = input
            .frames
            .par_iter()
            .zip(input.evidence.par_iter())
            .map(|(f, ev)| {
                let p = &f.legs[leg];
                let hip = DVec2::from_array(p.joints.hip);
                let vis: Vec<(f64, f64)> = (0..n)
                    .map(|i| {
                        let s = i as f64 / (n - 1) as f64;
                        if far {
                            (
                                input.occlusion.far_visibility(p.phase, s, true),
                                input.occlusion.far_visibility(p.phase, s, false),
                            )
                        } else {
                            (1.0, 1.0)
                        }
                    })
                    .collect();
                let wsum: f64 = vis.iter().map(|v| v.0 + v.1).sum::<f64>().max(1e-9);
                let norm = f64::from(ev.max.max(1e-6));
                // The outline as `leg_outline` draws it, with the thigh's points summed once per thigh
                // offset and only the shank's redone per knee offset.
                let g = &input.geometry;
                let term = |i: usize, segment: &SegmentOutline| {
                    let (upper, u) = levels[i];
                    let (f, bk) = segment.point(u, input.widths.along(upper, u));
                    vis[i].0 * f64::from(ev.sample(f)) + vis[i].1 * f64::from(ev.sample(bk))
                };
                let mut row = Vec::with_capacity(states.len());
                for &dh in &states.a {
                    let hip_deg = p.hip_deg + dh;
                    let knee = hip + g.thigh * segment_direction(hip_deg, dir);
                    let split = levels.iter().take_while(|l| l.0).count();
                    let thigh_outline = SegmentOutline::new(hip, knee, dir);
                    let thigh: f64 = (0..split).map(|i| term(i, &thigh_outline)).sum();
                    for &dk in &states.b {
                        let knee_deg = (p.knee_deg + dk).max(0.0);
                        let ankle = knee + g.shank * segment_direction(hip_deg - knee_deg, dir);
                        let shank = SegmentOutline::new(knee, ankle, dir);
                        let e = (split..levels.len()).fold(thigh, |e, i| e + term(i, &shank));
                        row.push(
                            e / wsum / norm - cfg.hip_prior * dh * dh - cfg.prior * 0.25 * dk * dk,
                        );
                    }
                }
                row
            })
            .collect();
        let path = viterbi(&data, &states, [1.0, 0.25], cfg.smoothness, &breaks);
        for (k, f) in out.iter_mut().enumerate() {
            let [dh, dk] = states.state(path[k]);
            let p = &mut f.legs[leg];
            p.hip_deg += dh;
            p.knee_deg = (p.knee_deg + dk).max(0.0);
        }
        // Foot, given the tracked leg.
        let ankles = StateGrid {
            a: grid(cfg.ankle_range_deg, cfg.ankle_step_deg),
            b: vec![0.0],
        };
        let data: Vec<Vec<f64>> = out
            .par_iter()
            .zip(input.evidence.par_iter())
            .map(|(f, ev)| {
                let p = &f.legs[leg];
                let hip = DVec2::from_array(p.joints.hip);
                let norm = f64::from(ev.max.max(1e-6));
                let w = if far { 0.5 } else { 1.0 };
                ankles
                    .a
                    .iter()
                    .map(|da| {
                        let j = leg_joints(
                            hip,
                            p.hip_deg,
                            p.knee_deg,
                            p.ankle_deg + da,
                            &input.geometry,
                            dir,
                        );
                        let (heel, toe, ankle) = (
                            DVec2::from_array(j.heel),
                            DVec2::from_array(j.toe),
                            DVec2::from_array(j.ankle),
                        );
                        let mut s = 0.0;
                        for i in 0..7 {
                            let u = f64::from(i) / 6.0;
                            s += f64::from(ev.sample(heel + (toe - heel) * u));
                            s += 0.5 * f64::from(ev.sample(ankle + (toe - ankle) * u));
                        }
                        w * s / 10.5 / norm - cfg.prior * da * da
                    })
                    .collect()
            })
            .collect();
        let path = viterbi(&data, &ankles, [1.0, 0.0], cfg.smoothness, &breaks);
        for (k, f) in out.iter_mut().enumerate() {
            let da = ankles.state(path[k])[0];
            let p = &mut f.legs[leg];
            p.ankle_deg += da;
            let hip = DVec2::from_array(p.joints.hip);
            p.joints = leg_joints(
                hip,
                p.hip_deg,
                p.knee_deg,
                p.ankle_deg,
                &input.geometry,
                dir,
            );
        }
        out
    };
    let (mut out, right) = rayon::join(|| track_leg(Leg::Left), || track_leg(Leg::Right));
    for (o, r) in out.iter_mut().zip(right) {
        o.legs.right = r.legs.right;
    }
    out
}

fn inside(p: DVec2, poly: &[DVec2]) -> bool {
    let mut c = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            c = !c;
        }
        j = i;
    }
    c
}

fn distance_to_polygon(p: DVec2, poly: &[DVec2]) -> f64 {
    let mut d = f64::MAX;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[j], poly[i]);
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
        d = d.min((p - (a + ab * t)).length());
        j = i;
    }
    d
}

/// Occlusion-order evidence for a leg labelling: the mean edge strength at the far leg's outline points
/// that lie inside the near leg's outline (at least `margin_px` from its boundary), over all frames. Where
/// the legs overlap only the near leg is seen, so under the right labelling these points carry no edges of
/// their own; under the wrong one they are the near leg's own visible edges. Returns (mean, count).
pub fn hidden_evidence(
    frames: &[RigidFrame],
    evidence: &[FrameEvidence],
    widths: &LegWidths,
    near: Leg,
    direction: Direction,
    margin_px: f64,
) -> (f64, usize) {
    let n = 24;
    let (mut s, mut count) = (0.0, 0usize);
    for (f, ev) in frames.iter().zip(evidence) {
        let (near_pose, far_pose) = match near {
            Leg::Right => (&f.legs.right, &f.legs.left),
            Leg::Left => (&f.legs.left, &f.legs.right),
        };
        let (nf, nb) = leg_outline(&near_pose.joints, widths, n, direction);
        let poly: Vec<DVec2> = nf.iter().copied().chain(nb.iter().rev().copied()).collect();
        let (ff, fb) = leg_outline(&far_pose.joints, widths, n, direction);
        let norm = f64::from(ev.max.max(1e-6));
        // Skip the top of the thigh, where both legs meet at the hips whatever the labelling.
        for p in ff
            .iter()
            .chain(&fb)
            .enumerate()
            .filter(|(i, _)| i % n > n / 6)
            .map(|(_, p)| p)
        {
            if inside(*p, &poly) && distance_to_polygon(*p, &poly) >= margin_px {
                s += f64::from(ev.sample(*p)) / norm;
                count += 1;
            }
        }
    }
    (if count > 0 { s / count as f64 } else { 0.0 }, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viterbi_follows_the_data_but_not_an_outlier() {
        let states = StateGrid {
            a: (0..5).map(f64::from).collect(),
            b: vec![0.0],
        };
        // True path 0,1,2,3,4 with an outlier frame that prefers state 0 weakly.
        let mut data: Vec<Vec<f64>> = (0..5)
            .map(|k| (0..5).map(|s| if s == k { 1.0 } else { 0.0 }).collect())
            .collect();
        data[2] = vec![0.3, 0.0, 0.2, 0.0, 0.0];
        let path = viterbi(
            &data,
            &states,
            [1.0, 0.0],
            0.2,
            &[true, false, false, false, false],
        );
        assert_eq!(path, vec![0, 1, 2, 3, 4]);
        // Without smoothness the outlier wins.
        let path = viterbi(
            &data,
            &states,
            [1.0, 0.0],
            0.0,
            &[true, false, false, false, false],
        );
        assert_eq!(path[2], 0);
        // A break restarts: no smoothness across it, so a run may start far from where the last one ended.
        let jump: Vec<Vec<f64>> = (0..5)
            .map(|k| {
                (0..5)
                    .map(|s| {
                        if (k < 2 && s == 0) || (k >= 2 && s == 4) {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let broken = [true, false, true, false, false];
        assert_eq!(
            viterbi(&jump, &states, [1.0, 0.0], 0.2, &broken),
            vec![0, 0, 4, 4, 4]
        );
        let whole = [true, false, false, false, false];
        assert_ne!(
            viterbi(&jump, &states, [1.0, 0.0], 0.2, &whole),
            vec![0, 0, 4, 4, 4]
        );
    }
}
