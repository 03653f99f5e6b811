//! The gait model (the paper's "Global Articulated Motion Extraction" and "Global Leg Shape Extraction"):
//! normative joint curves as periodic Hermite splines, Eq. 2 pelvic rotation and Eq. 3 vertical
//! oscillation, an anthropometric body, leg widths by line Hough (Eq. 4) and the occlusion model (Fig. 6),
//! fitted to the moving edges of the whole sequence.
//!
//! In: [`MotionEdges`] and [`GlobalMotion`]. Out: [`GaitFit`]: the rigid model's per-frame angles and 2-D
//! joints, the fitted parameters, leg widths and the occlusion model, which initialise the contours.

pub mod evidence;
pub mod fit;
pub mod hermite;
pub mod hough;
pub mod normative;
pub mod occlusion;

use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use self::evidence::{FrameEvidence, Rect};
use self::fit::{FitConfig, GaitParams, Leg, Model, RigidFit, RigidFrame, Track};
use self::hough::{
    measure_segment, weighted_width, HoughConfig, KneeAboveFrames, LinePair, Segment,
};
use self::normative::NormativeCurves;
use self::occlusion::{Occlusion, OcclusionConfig};
use crate::body::body2d::LegWidths;
use crate::body::Proportions;
use crate::global::GlobalMotion;
use crate::io::plane::Plane;
use crate::preprocess::MotionEdges;

/// Settings of the gait model.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// Body proportions (Winter's).
    pub proportions: Proportions,
    /// Fit settings.
    pub fit: FitConfig,
    /// Hough settings.
    pub hough: HoughConfig,
    /// Occlusion model settings.
    pub occlusion: OcclusionConfig,
}

/// Smoothing of the evidence for the rigid fit, as a fraction of height: 0.01 H (3 px for a 300 px walker)
/// widens the basin of attraction to about a leg half-width.
pub const FIT_BLUR: f64 = 0.01;
/// Half width of the evidence crop around the pelvis, fraction of height: the feet reach about 0.45 H in
/// front of and behind the pelvis at full stride.
pub const CROP_HALF_WIDTH: f64 = 0.55;
/// Half height of the crop, fraction of height, centred a little below the pelvis (head top at -0.47 H,
/// soles at +0.53 H from the hip joint).
pub const CROP_HALF_HEIGHT: f64 = 0.56;

/// How far the body reaches in front of or behind the pelvis, besides the legs, fraction of height: the arm
/// (0.186 + 0.146 + 0.108 H from the shoulder) swings about 15-20 deg either way, which puts the hand
/// 0.12-0.15 H from the trunk line; 0.17 H leaves a margin (on the synthetic walker the first and last
/// frames with the whole figure inside have the pelvis 0.16-0.23 H from the image edge).
pub const ARM_REACH: f64 = 0.17;

/// Narrowest leg width searched by Hough, fraction of height (a thin bare ankle is about 0.035 H).
pub const MIN_LEG_WIDTH: f64 = 0.02;
/// Widest leg width searched by Hough, fraction of height (wide trousers reach about 0.16 H at the ankle on
/// the synthetic walker; a long skirt is wider still, but then the legs are not seen at all).
pub const MAX_LEG_WIDTH: f64 = 0.2;
/// Widths within this fraction of the median width of a level are the inliers Eq. 4 averages.
pub const WIDTH_INLIER: f64 = 0.3;
/// Pairs weaker than this fraction of the strongest pair of their level are left out of Eq. 4: where one
/// edge of a leg is not seen (dark trousers against the other leg, the two legs overlapping) the best pair
/// is a faint texture line or shading boundary, a tenth as strong as a pair of real leg edges or less;
/// enough such frames would otherwise carry the median (wide dark trousers on a plain background measured
/// 50-70 % too narrow).
pub const WEAK_PAIR: f64 = 0.3;
/// A knee-above pair from a frame where the thigh is clear of the other leg is a texture or shading line,
/// not the thigh's inner edge, when weaker than this fraction of the level's strongest pair in any frame
/// ([`WEAK_PAIR`]'s "a tenth as strong as a pair of real leg edges or less"). On the synthetic walker's
/// wide trousers the clear frames' real pairs reach 0.25 of the strongest (the inner edge seen only near
/// the knee), the faint lines of a stride that never separates the knees 0.06.
pub const FAINT_LINE: f64 = 0.1;
/// Where the hip's Hough band starts along the thigh, fraction of the thigh from the hip: above it the
/// buttocks (about 0.09 H below the hip joint, 37 % of the 0.245 H thigh) and the other leg's top form the
/// back of the silhouette, and a line fitted there leans out and reads the hip too wide (+5-10 % on the
/// synthetic walker); the width at the hip is extrapolated from the thigh's edges below.
pub const HIP_BAND_START: f64 = 0.35;

/// Why the model could not be fitted.
#[derive(Debug, Error)]
pub enum ModelError {
    /// Too few frames in view for a gait cycle.
    #[error("the walker is fully in view in only {found} frames, fewer than one gait cycle ({needed:.1} frames); the gait model needs at least one whole cycle")]
    TooFewFrames {
        /// Frames in view.
        found: usize,
        /// One gait period.
        needed: f64,
    },
    /// The curves could not be loaded.
    #[error(transparent)]
    Normative(#[from] normative::NormativeError),
}

/// The rigid model fitted to a sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitFit {
    /// The walker's track the fit started from.
    pub track: Track,
    /// Fitted parameters and scores.
    pub rigid: RigidFit,
    /// The rigid model posed in every in-view frame.
    pub frames: Vec<RigidFrame>,
    /// Leg widths by Hough (Eq. 4), or the prior where no frame gave a measurement.
    pub leg_widths_px: LegWidths,
    /// Frames that gave a Hough width, per level (hip, knee upper, knee lower, ankle).
    pub hough_frames: [usize; 4],
    /// The occlusion model.
    pub occlusion: Occlusion,
    /// The leg nearer the camera.
    pub near_leg: Leg,
    /// How the left/right labelling was decided after tracking (set by the pipeline).
    pub labelling: Labelling,
}

/// The floor-order and occlusion-order evidence that decided which leg is which
/// (`contour::labelling::choose_near_leg`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Labelling {
    /// Edge evidence at the far leg's hidden points under the chosen labelling (low when right).
    pub hidden_evidence: f64,
    /// The same under the other labelling.
    pub swapped_hidden_evidence: f64,
    /// How much lower the feet labelled near stand on the floor than the far ones under the chosen
    /// labelling, fraction of the walker's height (positive when right).
    pub floor_difference: f64,
    /// Whether the floor order decided (else the occlusion order did).
    pub by_floor: bool,
    /// Whether the choice swapped the rigid model's labelling.
    pub swapped_from_model: bool,
}

impl Labelling {
    /// How clearly the occlusion evidence tells the labellings apart, in [0, 1]: the relative gap between
    /// the two hypotheses (0 when it favours the other one, which the floor order may overrule).
    pub fn margin(&self) -> f64 {
        let hi = self.swapped_hidden_evidence.max(1e-9);
        ((hi - self.hidden_evidence) / hi).clamp(0.0, 1.0)
    }
}

/// The walker's track for the model: in-view frames and the pelvis centre line without Eq. 3's oscillation
/// (the model adds its own, phased by the fitted heel strikes).
pub fn track(global: &GlobalMotion) -> Track {
    track_where(global, |f| f.in_view)
}

/// The track over the frames `keep` selects.
fn track_where(global: &GlobalMotion, keep: impl Fn(&crate::global::GlobalFrame) -> bool) -> Track {
    let frames: Vec<&crate::global::GlobalFrame> =
        global.per_frame.iter().filter(|f| keep(f)).collect();
    Track {
        direction: global.direction,
        height_px: global.height_px,
        frames: frames.iter().map(|f| f.index).collect(),
        pelvis_px: frames
            .iter()
            .map(|f| [f.pelvis_px[0], f.pelvis_px[1] - f.dy_px])
            .collect(),
        period_frames: global.gait.period_frames,
        heel_strike_frame: global.gait.heel_strike_frame,
    }
}

/// Crop rectangles around the walker, one per track frame.
pub fn crops(track: &Track, width: usize, height: usize) -> Vec<Rect> {
    let h = track.height_px;
    track
        .pelvis_px
        .iter()
        .map(|p| {
            let c = DVec2::new(p[0], p[1] + 0.03 * h);
            Rect::around(c, CROP_HALF_WIDTH * h, CROP_HALF_HEIGHT * h, width, height)
        })
        .collect()
}

/// Smoothed evidence of the track frames (`blur` as a fraction of height).
pub fn track_evidence(edges: &MotionEdges, track: &Track, blur: f64) -> Vec<FrameEvidence> {
    let rects = crops(track, edges.info.width, edges.info.height);
    let planes: Vec<&Plane<u8>> = track.frames.iter().map(|&i| &edges.strength[i]).collect();
    let radius = (blur * track.height_px).round() as usize;
    evidence::build(&planes, &rects, radius)
}

/// Measures the leg widths by Hough in every frame where a leg is seen whole, combined by Eq. 4.
fn hough_widths(
    model: &Model<'_>,
    params: &GaitParams,
    raw: &[FrameEvidence],
    cfg: &HoughConfig,
) -> (LegWidths, [usize; 4]) {
    let prior = model.widths;
    let near = model.near_leg();
    let h = model.track.height_px;
    let per_frame: Vec<([Option<LinePair>; 4], f64)> = (0..model.track.frames.len())
        .into_par_iter()
        .flat_map_iter(|k| {
            let f = model.pose(params, k);
            let ev = &raw[k];
            let o = DVec2::new(ev.rect.x0 as f64, ev.rect.y0 as f64);
            let knees = [f.legs.left.joints.knee, f.legs.right.joints.knee];
            [(Leg::Left, f.legs.left), (Leg::Right, f.legs.right)]
                .into_iter()
                .filter(move |(leg, pose)| {
                    // The far leg only where the occlusion model says it is (almost) wholly visible.
                    *leg == near
                        || (0..=10).all(|i| {
                            let s = f64::from(i) / 10.0;
                            model.occlusion.far_visibility(pose.phase, s, true) > 0.9
                                && model.occlusion.far_visibility(pose.phase, s, false) > 0.9
                        })
                })
                .map(move |(leg, pose)| {
                    let other_knee = DVec2::from_array(knees[usize::from(leg == Leg::Left)]) - o;
                    let j = &pose.joints;
                    let (hip, knee, ankle) = (
                        DVec2::from_array(j.hip) - o,
                        DVec2::from_array(j.knee) - o,
                        DVec2::from_array(j.ankle) - o,
                    );
                    let seg = |a: DVec2, b: DVec2, bend_deg: [f64; 2]| Segment {
                        a,
                        b,
                        min_width: MIN_LEG_WIDTH * h,
                        max_width: MAX_LEG_WIDTH * h,
                        bend_deg,
                    };
                    // Each level's width where the pair of edge lines crosses the joint: the hip from the
                    // thigh below the buttocks (`HIP_BAND_START`), extrapolated up to the hip joint, the
                    // knee (upper) from the lower half of the thigh, knee (lower) and ankle from the whole
                    // shank. The bands stop short of the bent knee (`Segment::bend_deg`).
                    let low_thigh = hip + (knee - hip) * HIP_BAND_START;
                    let thigh = measure_segment(
                        &ev.plane,
                        &seg(low_thigh, knee, [0.0, pose.knee_deg]),
                        cfg,
                    );
                    let mid_thigh = (hip + knee) * 0.5;
                    let lower_thigh = measure_segment(
                        &ev.plane,
                        &seg(mid_thigh, knee, [0.0, pose.knee_deg]),
                        cfg,
                    );
                    let shank =
                        measure_segment(&ev.plane, &seg(knee, ankle, [pose.knee_deg, 0.0]), cfg);
                    // The pair's width at fraction `s` of the measured segment (linear in `s`, since both
                    // edges are lines; `s` < 0 extrapolates beyond `a`).
                    let at = |p: Option<LinePair>, s: f64| {
                        p.map(|p| LinePair {
                            width: p.width_a + s * (p.width_b - p.width_a),
                            ..p
                        })
                    };
                    // How far the other leg's knee lies across this thigh's axis at the knee (the model's
                    // pose of both legs), for [`knee_above_pairs`].
                    let across = (knee - hip).normalize_or_zero().perp();
                    (
                        [
                            at(thigh, -HIP_BAND_START / (1.0 - HIP_BAND_START)),
                            at(lower_thigh, 1.0),
                            at(shank, 0.0),
                            at(shank, 1.0),
                        ],
                        (other_knee - knee).dot(across).abs(),
                    )
                })
        })
        .collect();
    let mut counts = [0usize; 4];
    let mut m = [0.0f64; 4];
    let fallback = [prior.hip, prior.knee_upper, prior.knee_lower, prior.ankle];
    // The knee above last: its frames may be chosen with the knee below's width.
    for level in [0, 2, 3, 1] {
        let (pairs, fallback) =
            if level == 1 && cfg.knee_above_frames == KneeAboveFrames::ClearOfOtherLeg {
                let frames: Vec<(Option<LinePair>, f64)> =
                    per_frame.iter().map(|(f, gap)| (f[1], *gap)).collect();
                // Where the thigh is never seen clear of the other leg at the knee, the outline is taken
                // as continuous there (the knee below's width): see `knee_above_pairs`.
                (knee_above_pairs(&frames, m[2]), m[2])
            } else {
                (
                    per_frame.iter().filter_map(|(f, _)| f[level]).collect(),
                    fallback[level],
                )
            };
        let (width, n) = eq4_inliers(pairs).unwrap_or((fallback, 0));
        counts[level] = n;
        m[level] = width;
    }
    let [hip, knee_upper, knee_lower, ankle] = m;
    let pos = |v: f64, p: f64| if v > 0.2 * p { v } else { p };
    (
        LegWidths {
            hip: pos(hip, prior.hip),
            knee_upper: pos(knee_upper, prior.knee_upper),
            knee_lower: pos(knee_lower, prior.knee_lower),
            ankle: pos(ankle, prior.ankle),
        },
        counts,
    )
}

/// Eq. 4 over the frames that agree: drop pairs weaker than [`WEAK_PAIR`] of the strongest, then widths
/// far from the median ([`WIDTH_INLIER`]: another leg's edge paired in, a frame where the legs overlap),
/// then the strength-weighted mean. The width and the number of pairs averaged, or `None` without pairs.
fn eq4_inliers(mut pairs: Vec<LinePair>) -> Option<(f64, usize)> {
    let strongest = pairs.iter().map(|p| p.strength).fold(0.0, f64::max);
    pairs.retain(|p| p.strength >= WEAK_PAIR * strongest);
    let mut ws: Vec<f64> = pairs.iter().map(|p| p.width).collect();
    ws.sort_by(f64::total_cmp);
    if let Some(&med) = ws.get(ws.len() / 2) {
        pairs.retain(|p| (p.width - med).abs() <= WIDTH_INLIER * med);
    }
    let n = pairs.len();
    weighted_width(pairs).map(|w| (w, n))
}

/// The knee-above pairs Eq. 4 may average with [`KneeAboveFrames::ClearOfOtherLeg`]: those of frames where
/// the other leg's thigh is clear of this one at the knee (docs/method.md 1.5: reject the frames where the legs
/// overlap), and not faint.
///
/// `frames` holds each frame's pair (its width read at the knee) and how far the other leg's knee lies
/// across this thigh's axis, pixels (the model's pose). The two thighs overlap at the knee while that
/// distance is less than the leg's width there, taken as the larger of the pair's own width and
/// `knee_below` (the shank's width at the same knee; a pair that spans both thighs reads wider than the
/// distance, so it never passes on its own width). Overlapped, the near thigh's inner edge is lost against
/// the other leg in the same cloth, and the strong pairs are those of the two thighs nearly crossing:
/// their union, 15-50 % too wide on the synthetic walker's wide trousers.
///
/// Of the clear frames, a pair weaker than [`FAINT_LINE`] times the strongest pair of the level in any
/// frame (overlapped ones too: there both edges of the union are seen whole) is a texture or shading line
/// where the inner edge would be. When no pair is left, the thigh is never seen apart from the other leg
/// at the knee (wide trousers on a short stride: the knees at most a width apart), and the caller takes
/// the outline as continuous at the knee: the knee below's width.
fn knee_above_pairs(frames: &[(Option<LinePair>, f64)], knee_below: f64) -> Vec<LinePair> {
    let strongest = frames
        .iter()
        .filter_map(|(p, _)| p.map(|p| p.strength))
        .fold(0.0, f64::max);
    frames
        .iter()
        .filter_map(|&(p, gap)| {
            p.filter(|p| gap >= p.width.max(knee_below) && p.strength >= FAINT_LINE * strongest)
        })
        .collect()
}

/// Fits the gait model to a sequence's moving edges.
///
/// # Errors
/// If fewer frames than one gait cycle are in view.
pub fn estimate(
    edges: &MotionEdges,
    global: &GlobalMotion,
    cfg: &ModelConfig,
) -> Result<GaitFit, ModelError> {
    estimate_with_evidence(edges, global, cfg).map(|(fit, _)| fit)
}

/// [`estimate`], also returning the evidence it fitted to over the fit's frames ([`GaitFit::track`]):
/// [`track_evidence`] at [`FIT_BLUR`], which later stages need again.
///
/// # Errors
/// If fewer frames than one gait cycle are in view.
pub fn estimate_with_evidence(
    edges: &MotionEdges,
    global: &GlobalMotion,
    cfg: &ModelConfig,
) -> Result<(GaitFit, Vec<FrameEvidence>), ModelError> {
    let curves = NormativeCurves::embedded();
    let track = track(global);
    if (track.frames.len() as f64) < track.period_frames {
        return Err(ModelError::TooFewFrames {
            found: track.frames.len(),
            needed: track.period_frames,
        });
    }
    let occlusion = Occlusion::build(&curves, &cfg.proportions, &cfg.occlusion);
    // The global box holds the legs at full spread, so it leaves the frame before the walker does: the
    // result covers every frame where the body could be in view (`wide`, chosen below once the model is
    // fitted). Its evidence is built once; the fit uses the in-view run inside it (crops depend only on the
    // frame, so they are the same), built apart only if the in-view frames are not one run of `wide`'s.
    let (w, hgt) = (edges.info.width as f64, edges.info.height as f64);
    let h = track.height_px;
    let near = |f: &crate::global::GlobalFrame| {
        f.pelvis_px[0] >= ARM_REACH * h && f.pelvis_px[0] <= w - ARM_REACH * h
    };
    let wide = track_where(global, |f| f.in_view || near(f));
    let wide_evidence = track_evidence(edges, &wide, FIT_BLUR);
    let run = wide
        .frames
        .iter()
        .position(|&f| Some(&f) == track.frames.first())
        .filter(|&start| wide.frames.get(start..start + track.frames.len()) == Some(&track.frames));
    let apart;
    let evidence: &[FrameEvidence] = match run {
        Some(start) => &wide_evidence[start..start + track.frames.len()],
        None => {
            apart = track_evidence(edges, &track, FIT_BLUR);
            &apart
        }
    };
    let mut model = Model::new(
        &curves,
        &cfg.proportions,
        &cfg.fit.motion,
        &occlusion,
        &track,
    );
    // Leg widths from the unsmoothed edges (cropped while the first fit runs), then a refinement with the
    // measured widths. The first fit only places the Hough bands (the segment axes), so it leaves the knee's
    // timing alone: fitted there with the bare-leg prior widths it moved the bands on wide trousers and made
    // their widths worse (`docs/method.md` 0.1), and it costs score calls.
    let first_cfg = FitConfig {
        knee_timing: false,
        knee_swing: false,
        ..cfg.fit.clone()
    };
    let (first, raw) = rayon::join(
        || fit::fit(&model, evidence, &first_cfg),
        || track_evidence(edges, &track, 0.0),
    );
    let (widths, hough_frames) = hough_widths(&model, &first.params, &raw, &cfg.hough);
    drop(raw);
    model.widths = widths;
    // Fit again from scratch with the measured widths: with clothes much wider than the bare-leg prior
    // (wide trousers) the first fit can lock onto the wrong edges, and a refinement from it would stay there.
    let second = fit::fit(&model, evidence, &cfg.fit);
    let rigid = if second.score >= model.score(&first.params, evidence, &cfg.fit) {
        second
    } else {
        let (score, params) = fit::refine(&model, evidence, &cfg.fit, first.params);
        RigidFit {
            params,
            score,
            ..first
        }
    };
    let params = rigid.params;
    let near_leg = model.near_leg();
    // Pose the fitted model on every frame of `wide` and keep those where the body is in view: every joint
    // of both legs, the head and the arms' reach inside the image.
    let mut wide_model = Model::new(
        &curves,
        &cfg.proportions,
        &cfg.fit.motion,
        &occlusion,
        &wide,
    );
    wide_model.widths = widths;
    let posed: Vec<RigidFrame> = (0..wide.frames.len())
        .map(|k| wide_model.pose(&params, k))
        .collect();
    let inside = |p: [f64; 2]| p[0] >= 0.0 && p[0] <= w - 1.0 && p[1] >= 0.0 && p[1] <= hgt - 1.0;
    let keep: Vec<bool> = posed
        .iter()
        .map(|f| {
            let legs_in = [&f.legs.left, &f.legs.right].iter().all(|l| {
                let j = &l.joints;
                [j.hip, j.knee, j.ankle, j.heel, j.toe]
                    .into_iter()
                    .all(inside)
            });
            let p = f.pelvis_px;
            let head_top = p[1] - (1.0 - cfg.proportions.hip_height) * h;
            legs_in
                && head_top >= 0.0
                && inside([p[0] - ARM_REACH * h, p[1]])
                && inside([p[0] + ARM_REACH * h, p[1]])
        })
        .collect();
    let track = Track {
        frames: wide
            .frames
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(f, _)| *f)
            .collect(),
        pelvis_px: wide
            .pelvis_px
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| *p)
            .collect(),
        ..wide.clone()
    };
    let frames: Vec<RigidFrame> = posed
        .into_iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(f, _)| f)
        .collect();
    if (frames.len() as f64) < track.period_frames {
        return Err(ModelError::TooFewFrames {
            found: frames.len(),
            needed: track.period_frames,
        });
    }
    let evidence = wide_evidence
        .into_iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(e, _)| e)
        .collect();
    Ok((
        GaitFit {
            rigid,
            frames,
            leg_widths_px: widths,
            hough_frames,
            occlusion,
            near_leg,
            labelling: Labelling::default(),
            track,
        },
        evidence,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(width: f64, strength: f64) -> LinePair {
        LinePair::parallel(width, strength)
    }

    /// Issue 4 (knee-above width on wide trousers): the strong pairs of frames where the thighs nearly
    /// cross span both thighs and are left out; the clear frames' pairs give the width; faint lines in
    /// clear frames are not taken for the inner edge.
    #[test]
    fn knee_above_keeps_only_pairs_clear_of_the_other_thigh() {
        let frames = [
            // Thighs crossing: the union, strong, 10-50 % too wide.
            (Some(pair(43.0, 6.3)), 18.5),
            (Some(pair(48.0, 9.3)), 1.7),
            (Some(pair(59.0, 5.8)), 9.5),
            // Knees apart by more than the width: the thigh's own edges.
            (Some(pair(41.0, 1.6)), 46.0),
            (Some(pair(39.0, 2.3)), 45.5),
            // Apart by more than this faint pair's width, but not by the knee below's: overlapped.
            (Some(pair(20.0, 2.0)), 30.0),
            // Clear, but a texture line (below a tenth of the strongest pair).
            (Some(pair(11.0, 0.2)), 46.4),
            (None, 47.0),
        ];
        let kept = knee_above_pairs(&frames, 38.4);
        let widths: Vec<f64> = kept.iter().map(|p| p.width).collect();
        assert_eq!(widths, [41.0, 39.0]);
        let (w, n) = eq4_inliers(kept).unwrap();
        assert_eq!(n, 2);
        assert!((w - (41.0 * 1.6 + 39.0 * 2.3) / 3.9).abs() < 1e-9);
    }

    /// Where the knees never separate by a width, only faint lines are clear of the other leg: no pair is
    /// kept, and `hough_widths` falls back to the knee below's width.
    #[test]
    fn knee_above_has_no_pairs_when_the_knees_never_separate() {
        let frames = [
            (Some(pair(50.0, 7.1)), 1.5),
            (Some(pair(46.0, 6.3)), 4.2),
            (Some(pair(36.0, 0.5)), 39.3),
            (Some(pair(32.0, 0.3)), 40.1),
        ];
        assert!(knee_above_pairs(&frames, 39.2).is_empty());
        assert_eq!(eq4_inliers(Vec::new()), None);
    }
}
