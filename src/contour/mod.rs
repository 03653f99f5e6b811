//! Deformable contours (the paper's "Local Model Deformation", Eqs. 5-9) and the re-estimation of the
//! skeletal motion from them.
//!
//! In: the rigid model fit of every frame ([`RigidFrame`], from [`crate::model`]), the leg widths (Eq. 4),
//! the occlusion model (Fig. 6) and each frame's smoothed moving-edge evidence. Out: [`ContourFrame`]s with
//! the front and back contour of each leg (hip to ankle), the upper-body outline, and the leg angles measured
//! from the contours.
//!
//! Contours are initialised from the rigid model (Fig. 5b) and adapted by the greedy snake of
//! [`greedy`] with the temporal term across frames, in the paper's order: one iteration for every frame,
//! then the next iteration, until fewer than a fraction of the points move or an iteration cap is reached.
//! Within an iteration the frames are swept even ones first, then odd ones (a red-black ordering of the
//! paper's in-order sweep: a frame's temporal term reads only its two neighbours, so the frames of one
//! parity are independent and run in parallel, and the result does not depend on the thread count).
//! The leg angles are then measured from each leg's contour midline (a line fitted to the thigh part and one
//! to the shank part). The contours end at the ankle (the paper does not model the foot): the foot keeps
//! the image direction the pose tracker found on the sole's edges ([`track`]), its ankle angle taken
//! against the measured shank.

pub mod greedy;
pub mod labelling;
pub mod reestimate;
pub mod track;

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use self::greedy::{iterate, PointContext, SnakeWeights, Topology};
use self::labelling::LabellingConfig;
use self::reestimate::RefitConfig;
use crate::body::angles::{segment_angle_deg, wrap_deg};
use crate::body::body2d::{leg_outline, LegWidths};
use crate::body::Direction;
use crate::body::Proportions;
use crate::model::evidence::FrameEvidence;
use crate::model::fit::{Leg, LegPose, RigidFrame};
use crate::model::occlusion::Occlusion;

/// Settings of the contour stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContourConfig {
    /// Snake weights for the legs (Eqs. 6, 8).
    pub leg_weights: SnakeWeights,
    /// Snake weights for the upper body (Eqs. 6, 7; no leg-width term).
    pub body_weights: SnakeWeights,
    /// Contour points per leg side, hip to ankle (docs/method.md 1.6 proposes 10-15 per segment side; 16 spans
    /// both segments at about 10 px spacing for a 300 px walker).
    pub points_per_side: usize,
    /// Points on the upper-body outline.
    pub body_points: usize,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when fewer than this fraction of all points moved in an iteration (docs/method.md 4: about 2 %).
    pub converged_fraction: f64,
    /// The re-estimation of the model from the first pass's contours.
    pub refit: RefitConfig,
    /// Which leg is near: the floor order's settings.
    pub labelling: LabellingConfig,
}

impl Default for ContourConfig {
    fn default() -> Self {
        Self {
            leg_weights: SnakeWeights::default(),
            body_weights: SnakeWeights {
                rho: 0.0,
                ..SnakeWeights::default()
            },
            points_per_side: 16,
            body_points: 24,
            max_iterations: 40,
            converged_fraction: 0.02,
            refit: RefitConfig::default(),
            labelling: LabellingConfig::default(),
        }
    }
}

/// Front and back contour of one leg.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegContour {
    /// Front (walking-direction side), hip to ankle.
    pub front: Vec<DVec2>,
    /// Back, hip to ankle.
    pub back: Vec<DVec2>,
}

/// Leg angles measured from the contours of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeasuredLeg {
    /// Thigh angle, degrees.
    pub hip_deg: f64,
    /// Knee flexion, degrees.
    pub knee_deg: f64,
    /// Ankle dorsiflexion (image-plane convention), degrees.
    pub ankle_deg: f64,
    /// How much of the leg the image shows, from the occlusion model (1 near leg; the far leg less where
    /// the legs cross).
    pub visibility: f64,
    /// Mean edge evidence under the converged contour, relative to the frame's strongest evidence.
    pub support: f64,
}

/// The contours and measurements of one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContourFrame {
    /// Frame index.
    pub index: usize,
    /// Left leg contour.
    pub left: LegContour,
    /// Right leg contour.
    pub right: LegContour,
    /// Upper-body outline (closed).
    pub body: Vec<DVec2>,
    /// Left leg measured from the contours.
    pub left_measured: MeasuredLeg,
    /// Right leg measured from the contours.
    pub right_measured: MeasuredLeg,
    /// Snake iterations run.
    pub iterations: usize,
}

/// What the contour stage works from.
pub struct ContourInput<'a> {
    /// Smoothed edge evidence per frame (same order as `frames`).
    pub evidence: &'a [FrameEvidence],
    /// Rigid model pose per frame.
    pub frames: &'a [RigidFrame],
    /// Leg widths (Eq. 4).
    pub widths: LegWidths,
    /// Occlusion model.
    pub occlusion: &'a Occlusion,
    /// The near leg.
    pub near: Leg,
    /// Walking direction.
    pub direction: Direction,
    /// Height in pixels.
    pub height_px: f64,
    /// Body proportions.
    pub proportions: Proportions,
}

/// An upper-body outline around the torso and head, from Winter's proportions at the pelvis position.
fn body_outline(pelvis: DVec2, h: f64, p: &Proportions, n: usize) -> Vec<DVec2> {
    // Torso: a rounded box from hip height to shoulder height, chest depth wide; head: an ellipse of head
    // height above the chin. Points are spread over the outline by angle about the torso centre.
    let top = pelvis.y - (p.shoulder_height - p.hip_height) * h;
    let head_c = DVec2::new(
        pelvis.x,
        pelvis.y - (p.chin_height - p.hip_height + 0.5 * p.head_height) * h,
    );
    let (hw, hh) = (0.5 * p.chest_width * h, 0.5 * (pelvis.y - top));
    let torso_c = DVec2::new(pelvis.x, 0.5 * (pelvis.y + top));
    let head_r = DVec2::new(0.36 * p.head_height * h, 0.5 * p.head_height * h);
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let (s, c) = a.sin_cos();
            // Upper half (s < 0 is up in the image) near the top centre belongs to the head.
            if s < -0.92 {
                head_c + DVec2::new(head_r.x * c / 0.39, head_r.y * s)
            } else {
                torso_c + DVec2::new(hw * c, hh * s)
            }
        })
        .collect()
}

/// Direction of the line best fitting `pts` (principal axis), oriented downwards in the image.
fn principal_direction(pts: &[DVec2]) -> Option<DVec2> {
    if pts.len() < 2 {
        return None;
    }
    let c = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let d = *p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let mut d = DVec2::new(angle.cos(), angle.sin());
    if d.y < 0.0 {
        d = -d;
    }
    Some(d)
}

/// Runs the snakes over the whole sequence from the rigid model and measures the legs.
pub fn adapt(input: &ContourInput<'_>, cfg: &ContourConfig) -> Vec<ContourFrame> {
    let n = cfg.points_per_side;
    let dir = input.direction;
    // Contours per frame: [left front, left back, right front, right back], plus the body.
    let mut contours: Vec<[Vec<DVec2>; 4]> = input
        .frames
        .iter()
        .map(|f| {
            let (lf, lb) = leg_outline(&f.legs.left.joints, &input.widths, n, dir);
            let (rf, rb) = leg_outline(&f.legs.right.joints, &input.widths, n, dir);
            [lf, lb, rf, rb]
        })
        .collect();
    let mut bodies: Vec<Vec<DVec2>> = input
        .frames
        .iter()
        .map(|f| {
            body_outline(
                DVec2::from_array(f.pelvis_px),
                input.height_px,
                &input.proportions,
                cfg.body_points,
            )
        })
        .collect();
    let frames = input.frames.len();
    let total_points = frames * (4 * n + cfg.body_points);
    // Which contours need updating (see `Versions`): at first all of them.
    let mut versions = vec![Versions::default(); frames];
    let mut iterations = 0;
    for _ in 0..cfg.max_iterations {
        iterations += 1;
        let mut moved = 0;
        // One iteration for every frame: the even frames, then the odd ones. A frame's temporal term looks
        // only at its neighbours k-1 and k+1, which have the other parity, so the frames of one parity are
        // independent and run in parallel; the odd frames see the even ones already updated, as in the
        // paper's in-order sweep (a red-black ordering of the same Gauss-Seidel iteration).
        for parity in 0..2 {
            let updated: Vec<(usize, FrameContours)> = (parity..frames)
                .into_par_iter()
                .step_by(2)
                .map(|k| (k, adapt_frame(input, cfg, &contours, &bodies, &versions, k)))
                .collect();
            for (k, f) in updated {
                for (c, leg) in f.legs.into_iter().enumerate() {
                    if let Some(leg) = leg {
                        contours[k][c] = leg;
                    }
                }
                if let Some(body) = f.body {
                    bodies[k] = body;
                }
                versions[k] = f.versions;
                moved += f.moved;
            }
        }
        if (moved as f64) < cfg.converged_fraction * total_points as f64 {
            break;
        }
    }
    (0..input.frames.len())
        .into_par_iter()
        .map(|k| {
            let f = &input.frames[k];
            let ev = &input.evidence[k];
            let measure = |leg: Leg, front: &[DVec2], back: &[DVec2]| {
                measure_leg(input, ev, &f.legs[leg], leg != input.near, front, back)
            };
            let c = &contours[k];
            ContourFrame {
                index: f.index,
                left_measured: measure(Leg::Left, &c[0], &c[1]),
                right_measured: measure(Leg::Right, &c[2], &c[3]),
                left: LegContour {
                    front: c[0].clone(),
                    back: c[1].clone(),
                },
                right: LegContour {
                    front: c[2].clone(),
                    back: c[3].clone(),
                },
                body: bodies[k].clone(),
                iterations,
            }
        })
        .collect()
}

/// One frame's contours after a snake iteration: those that moved (`None`: unchanged).
struct FrameContours {
    /// Left front, left back, right front, right back.
    legs: [Option<Vec<DVec2>>; 4],
    /// Upper-body outline.
    body: Option<Vec<DVec2>>,
    /// The frame's contour versions after the iteration.
    versions: Versions,
    /// Points that moved.
    moved: usize,
}

/// What one frame's contours were last updated from, so that an update that would change nothing is
/// skipped (the same result, without the work).
///
/// A contour's update is deterministic and reads only its own points, its partner on the other side of the
/// same leg (legs only) and the same contour in frames k-1 and k+1. When none of these changed since its
/// last update and that update moved nothing, it would move nothing again. Contours are numbered as
/// [`FrameContours::legs`], the body last.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Versions {
    /// Updates of each contour that moved a point.
    moved: [u64; 5],
    /// For each contour, the versions of what its last update read (`[k-1, k, k+1, partner]`) if that
    /// update moved nothing; `None` after it moved (its own points changed, so it runs again).
    still: [Option<[u64; 4]>; 5],
}

impl Versions {
    /// The versions contour `c` of a frame (`self`) reads, its neighbours' being `prev` and `next`.
    fn inputs(&self, c: usize, prev: Option<&Self>, next: Option<&Self>) -> [u64; 4] {
        let partner = if c < 4 { self.moved[c ^ 1] } else { 0 };
        [
            prev.map_or(0, |v| v.moved[c]),
            self.moved[c],
            next.map_or(0, |v| v.moved[c]),
            partner,
        ]
    }
}

/// One snake iteration on frame `k`'s leg contours and body outline, with the neighbouring frames'
/// contours as the temporal term.
fn adapt_frame(
    input: &ContourInput<'_>,
    cfg: &ContourConfig,
    contours: &[[Vec<DVec2>; 4]],
    bodies: &[Vec<DVec2>],
    versions: &[Versions],
    k: usize,
) -> FrameContours {
    let n = cfg.points_per_side;
    let consecutive =
        |k: usize, j: usize| input.frames[k].index.abs_diff(input.frames[j].index) == 1;
    let has_prev = k > 0 && consecutive(k, k - 1);
    let has_next = k + 1 < input.frames.len() && consecutive(k, k + 1);
    let ev = &input.evidence[k];
    let f = &input.frames[k];
    let o = offset(ev);
    let mut moved = 0;
    let mut v = versions[k];
    let (v_prev, v_next) = (
        has_prev.then(|| &versions[k - 1]),
        has_next.then(|| &versions[k + 1]),
    );
    // Runs contour `c`'s update unless what it reads is unchanged since an update that moved nothing;
    // returns the moved contour.
    let mut update = |c: usize, v: &mut Versions, run: &mut dyn FnMut() -> (usize, Vec<DVec2>)| {
        let inputs = v.inputs(c, v_prev, v_next);
        if v.still[c] == Some(inputs) {
            return None;
        }
        let (m, pts) = run();
        if m == 0 {
            v.still[c] = Some(inputs);
            return None;
        }
        moved += m;
        v.moved[c] += 1;
        v.still[c] = None;
        Some(pts.iter().map(|p| *p + o).collect())
    };
    let mut legs: [Option<Vec<DVec2>>; 4] = Default::default();
    for (li, leg) in [Leg::Left, Leg::Right].iter().enumerate() {
        let far = *leg != input.near;
        let phase = f.legs[*leg].phase;
        for side in 0..2 {
            let ci = 2 * li + side;
            let pi = 2 * li + (1 - side);
            // The partner as it is now: the front's update comes first and the back sees it.
            let partner: &[DVec2] = legs[pi].as_deref().unwrap_or(&contours[k][pi]);
            let prev = has_prev.then(|| &contours[k - 1][ci]);
            let next = has_next.then(|| &contours[k + 1][ci]);
            let updated = update(ci, &mut v, &mut || {
                let mut pts: Vec<DVec2> = contours[k][ci].iter().map(|p| *p - o).collect();
                let m = iterate(&mut pts, Topology::Open, &cfg.leg_weights, |i, _| {
                    let s = i as f64 / (n - 1) as f64;
                    PointContext {
                        image: &ev.plane,
                        image_max: ev.max,
                        temporal: [prev.map(|p| p[i] - o), next.map(|p| p[i] - o)],
                        occlusion: if far {
                            input.occlusion.far_visibility(phase, s, side == 0)
                        } else {
                            1.0
                        },
                        side: Some((partner[i] - o, input.widths.at(s))),
                    }
                });
                (m, pts)
            });
            legs[ci] = updated;
        }
    }
    let prev = has_prev.then(|| &bodies[k - 1]);
    let next = has_next.then(|| &bodies[k + 1]);
    let body = update(4, &mut v, &mut || {
        let mut pts: Vec<DVec2> = bodies[k].iter().map(|p| *p - o).collect();
        let m = iterate(&mut pts, Topology::Closed, &cfg.body_weights, |i, _| {
            PointContext {
                image: &ev.plane,
                image_max: ev.max,
                temporal: [prev.map(|p| p[i] - o), next.map(|p| p[i] - o)],
                occlusion: 1.0,
                side: None,
            }
        });
        (m, pts)
    });
    FrameContours {
        legs,
        body,
        versions: v,
        moved,
    }
}

fn offset(ev: &FrameEvidence) -> DVec2 {
    DVec2::new(ev.rect.x0 as f64, ev.rect.y0 as f64)
}

/// The ankle angle that keeps `pose`'s foot pointing the same way in the image under a shank at
/// `shank_deg` (the foot's image elevation is shank plus ankle angle, `angles::foot_direction`).
fn ankle_keeping_foot(pose: &LegPose, shank_deg: f64) -> f64 {
    pose.ankle_deg + wrap_deg((pose.hip_deg - pose.knee_deg) - shank_deg)
}

/// Measures one leg's angles from its converged contours (midline lines of the thigh and the shank); the
/// foot keeps the tracked pose's image orientation.
fn measure_leg(
    input: &ContourInput<'_>,
    ev: &FrameEvidence,
    model: &LegPose,
    far: bool,
    front: &[DVec2],
    back: &[DVec2],
) -> MeasuredLeg {
    let n = front.len();
    let dir = input.direction;
    let mid: Vec<DVec2> = front
        .iter()
        .zip(back)
        .map(|(a, b)| 0.5 * (*a + *b))
        .collect();
    let part = |lo: f64, hi: f64| -> Vec<DVec2> {
        mid.iter()
            .enumerate()
            .filter(|(i, _)| {
                let s = *i as f64 / (n - 1) as f64;
                s >= lo && s <= hi
            })
            .map(|(_, p)| *p)
            .collect()
    };
    // Leave out the ends of each segment, where the joints bulge and the other segment's edges meet.
    let thigh = principal_direction(&part(0.08, 0.42));
    let shank = principal_direction(&part(0.58, 0.92));
    let angle = |d: Option<DVec2>, fallback: f64| {
        d.map_or(fallback, |d| segment_angle_deg(DVec2::ZERO, d, dir))
    };
    let hip_deg = angle(thigh, model.hip_deg);
    let shank_deg = angle(shank, model.hip_deg - model.knee_deg);
    let knee_deg = wrap_deg(hip_deg - shank_deg);
    // The foot: its image orientation is the one the tracker found on the sole's edges over the whole
    // sequence (`track`: dynamic programming, smooth between frames), kept as the contour turns the shank.
    // A per-frame search about it on the same edges has no temporal term and measures the ankle worse than
    // the tracker it would start from (docs/method.md 0.1).
    let ankle_deg = ankle_keeping_foot(model, shank_deg);
    let visibility = if far {
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                0.5 * (input.occlusion.far_visibility(model.phase, s, true)
                    + input.occlusion.far_visibility(model.phase, s, false))
            })
            .sum::<f64>()
            / n as f64
    } else {
        1.0
    };
    let support = front
        .iter()
        .chain(back)
        .map(|p| f64::from(ev.sample(*p)))
        .sum::<f64>()
        / (2 * n) as f64
        / f64::from(ev.max.max(1e-6));
    MeasuredLeg {
        hip_deg,
        knee_deg,
        ankle_deg,
        visibility,
        support,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::angles::foot_direction;
    use crate::capture::LegJoints;

    /// The measured foot keeps the tracked foot's image direction whichever way the contour turns the shank.
    #[test]
    fn ankle_keeps_the_tracked_foot_direction() {
        let pose = LegPose {
            hip_deg: 20.0,
            knee_deg: 45.0,
            ankle_deg: -18.0,
            phase: 0.7,
            joints: LegJoints::default(),
        };
        for dir in [Direction::LeftToRight, Direction::RightToLeft] {
            let tracked = foot_direction(pose.hip_deg - pose.knee_deg, pose.ankle_deg, dir);
            for shank in [-40.0, -25.0, -10.0, 0.0, 15.0, 170.0] {
                let ankle = ankle_keeping_foot(&pose, shank);
                assert!((foot_direction(shank, ankle, dir) - tracked).length() < 1e-9);
                assert!(ankle.abs() <= 180.0);
            }
        }
        assert_eq!(ankle_keeping_foot(&pose, -25.0), pose.ankle_deg);
    }
}
