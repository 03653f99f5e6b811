//! Tests of `fit.rs`.

use super::*;
use crate::body::WINTER;
use crate::io::plane::Plane;
use crate::model::evidence::{box_blur, Rect};
use crate::model::occlusion::OcclusionConfig;

/// A walker 200 px tall crossing a 420 x 300 image left to right over 30 frames, period 25 frames.
fn track() -> Track {
    let frames: Vec<usize> = (0..30).collect();
    Track {
        direction: Direction::LeftToRight,
        height_px: 200.0,
        pelvis_px: frames
            .iter()
            .map(|&k| [120.0 + 4.0 * k as f64, 120.0])
            .collect(),
        frames,
        period_frames: 25.0,
        heel_strike_frame: 3.0,
    }
}

/// Edge evidence drawn from the model itself posed with `params`: both legs' outlines and soles, blurred
/// as the fit's evidence is.
fn evidence(model: &Model<'_>, params: &GaitParams) -> Vec<FrameEvidence> {
    let (w, h) = (420, 300);
    (0..model.track.frames.len())
        .map(|k| {
            let f = model.pose(params, k);
            let mut plane = Plane::new(w, h);
            for pose in [&f.legs.left, &f.legs.right] {
                let (front, back) =
                    leg_outline(&pose.joints, &model.widths, 60, Direction::LeftToRight);
                let (heel, toe) = (
                    DVec2::from_array(pose.joints.heel),
                    DVec2::from_array(pose.joints.toe),
                );
                let sole = (0..20).map(|i| heel + (toe - heel) * (f64::from(i) / 19.0));
                for p in front.into_iter().chain(back).chain(sole) {
                    let (x, y) = (p.x.round() as usize, p.y.round() as usize);
                    if x < w && y < h {
                        plane.row_mut(y)[x] = 1.0;
                    }
                }
            }
            let plane = box_blur(&plane, 2);
            let max = plane.as_slice().iter().copied().fold(0.0, f32::max);
            FrameEvidence {
                rect: Rect {
                    x0: 0,
                    y0: 0,
                    x1: w,
                    y1: h,
                },
                plane,
                max,
            }
        })
        .collect()
}

fn params(knee_shift: f64) -> GaitParams {
    GaitParams {
        right_heel_strike: 3.0,
        period_frames: 25.0,
        pelvis_offset_px: [0.0, 0.0],
        hip: JointAdjust::default(),
        knee: JointAdjust {
            shift: knee_shift,
            ..JointAdjust::default()
        },
        ankle: JointAdjust::default(),
    }
}

/// Runs `test` on the model of [`track`] with Winter's proportions and the prior widths.
fn with_model(test: impl FnOnce(&Model<'_>)) {
    let curves = NormativeCurves::embedded();
    let occlusion = Occlusion::build(&curves, &WINTER, &OcclusionConfig::default());
    let track = track();
    test(&Model::new(
        &curves,
        &WINTER,
        &BodyMotion::default(),
        &occlusion,
        &track,
    ));
}

#[test]
fn knee_shift_delays_the_knee_curve_only() {
    with_model(|model| {
        // 0.08 cycles = 2 frames of the 25-frame period: the shifted knee at frame k is the plain one at k - 2.
        let (plain, late) = (params(0.0), params(0.08));
        for k in 2..model.track.frames.len() {
            let (a, b) = (model.pose(&late, k), model.pose(&plain, k - 2));
            assert!(
                (a.legs.right.knee_deg - b.legs.right.knee_deg).abs() < 1e-9,
                "frame {k}"
            );
            assert!(
                (a.legs.left.knee_deg - b.legs.left.knee_deg).abs() < 1e-9,
                "frame {k}"
            );
            let same = model.pose(&plain, k);
            assert!((a.legs.right.hip_deg - same.legs.right.hip_deg).abs() < 1e-12);
            assert!((a.legs.right.ankle_deg - same.legs.right.ankle_deg).abs() < 1e-12);
        }
    });
}

#[test]
fn refine_recovers_a_knee_timing_shift_only_when_asked() {
    with_model(|model| {
        let truth = params(0.03);
        let ev = evidence(model, &truth);
        let cfg = FitConfig::default();
        let (s, p) = refine(model, &ev, &cfg, params(0.0));
        assert!((p.knee.shift - 0.03).abs() < 0.01, "{p:?}");
        let fixed = FitConfig {
            knee_timing: false,
            ..FitConfig::default()
        };
        let (s_fixed, p_fixed) = refine(model, &ev, &fixed, params(0.0));
        assert_eq!(p_fixed.knee.shift, 0.0);
        assert!(s > s_fixed, "{s} vs {s_fixed}");
    });
}

fn with_swing(swing_scale: f64) -> GaitParams {
    let mut p = params(0.0);
    p.knee.swing_scale = swing_scale;
    p
}

/// The swing scale leaves loading response and mid stance alone and raises the swing peak by its share
/// of the hump above the curve's minimum.
#[test]
fn swing_scale_changes_the_knee_in_swing_only() {
    with_model(|model| {
        let curve = &model.curves.knee.mean;
        let (plain, big) = (with_swing(1.0), with_swing(1.3));
        let mut peak_gain: f64 = 0.0;
        for k in 0..model.track.frames.len() {
            let (a, b) = (model.pose(&plain, k), model.pose(&big, k));
            for (pa, pb) in [(&a.legs.right, &b.legs.right), (&a.legs.left, &b.legs.left)] {
                let d = pb.knee_deg - pa.knee_deg;
                if pa.phase < 0.4 {
                    assert_eq!(d, 0.0, "stance at phase {}", pa.phase);
                }
                let expected = 0.3
                    * SwingWindow::default().weight(pa.phase)
                    * (curve.sample(pa.phase) - curve.min());
                assert!((d - expected).abs() < 1e-9, "phase {}", pa.phase);
                assert!(d >= -1e-9);
                peak_gain = peak_gain.max(d);
                assert_eq!(pb.hip_deg, pa.hip_deg);
                assert_eq!(pb.ankle_deg, pa.ankle_deg);
            }
        }
        // The Schwartz swing peak is about 60 deg over a minimum near 5: 0.3 of that is about 16 deg.
        assert!(peak_gain > 14.0 && peak_gain < 19.0, "{peak_gain}");
    });
}

/// A knee that flexes 16 deg further in swing than the curve: fitted with the swing scale, the knee
/// follows it (scale, offset and swing scale trade off a little, so the angles are compared, not the
/// parameters); without it, the fit cannot.
#[test]
fn refine_recovers_the_knee_swing_hump_only_when_asked() {
    with_model(|model| {
        let truth = with_swing(1.3);
        let ev = evidence(model, &truth);
        let knee_rms = |p: &GaitParams| {
            let n = model.track.frames.len();
            let sq: f64 = (0..n)
                .map(|k| {
                    let (a, b) = (model.pose(p, k), model.pose(&truth, k));
                    (a.legs.right.knee_deg - b.legs.right.knee_deg).powi(2)
                        + (a.legs.left.knee_deg - b.legs.left.knee_deg).powi(2)
                })
                .sum();
            (sq / (2 * n) as f64).sqrt()
        };
        let (s, p) = refine(model, &ev, &FitConfig::default(), with_swing(1.0));
        assert!(p.knee.swing_scale > 1.1, "{p:?}");
        let fixed = FitConfig {
            knee_swing: false,
            ..FitConfig::default()
        };
        let (s_fixed, p_fixed) = refine(model, &ev, &fixed, with_swing(1.0));
        assert_eq!(p_fixed.knee.swing_scale, 1.0);
        assert!(s > s_fixed, "{s} vs {s_fixed}");
        let (rms, rms_fixed) = (knee_rms(&p), knee_rms(&p_fixed));
        assert!(rms < 1.0 && rms < 0.3 * rms_fixed, "{rms} vs {rms_fixed}");
    });
}

#[test]
fn swing_weight_is_zero_in_stance_one_in_swing_and_smooth() {
    assert_eq!(SwingWindow::default().weight(0.0), 0.0);
    assert_eq!(SwingWindow::default().weight(0.2), 0.0);
    assert_eq!(SwingWindow::default().weight(0.4), 0.0);
    assert_eq!(SwingWindow::default().weight(0.5), 1.0);
    assert_eq!(SwingWindow::default().weight(0.75), 1.0);
    assert_eq!(SwingWindow::default().weight(0.9), 1.0);
    assert_eq!(SwingWindow::default().weight(1.0), 0.0);
    assert_eq!(SwingWindow::default().weight(1.75), 1.0);
    for i in 0..1000 {
        let q = f64::from(i) / 1000.0;
        assert!(
            (SwingWindow::default().weight(q + 0.001) - SwingWindow::default().weight(q)).abs()
                < 0.016,
            "{q}"
        );
    }
}
