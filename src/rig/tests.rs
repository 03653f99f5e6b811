//! Rig tests: the exported skeleton, seen through the exported camera, lands on the capture's 2-D joints.

use glam::DVec2;

use super::*;
use crate::angles::leg_angles;
use crate::body::WINTER;
use crate::capture::{Source, Subject, CAPTURE_FORMAT};
use crate::model::body2d::{hip_positions, leg_joints};
use crate::model::normative::NormativeCurves;

/// A capture whose 2-D joints are the forward kinematics of normative angles, as the capture stage makes
/// them: a walker `height_px` tall moving at `v` px/frame.
pub(crate) fn fk_capture(direction: i8, frames: usize, skip: &[usize]) -> Capture {
    let curves = NormativeCurves::embedded();
    let (height_px, period, v) = (300.0, 27.0, 6.0 * f64::from(direction));
    let g = LegGeometry::new(&WINTER, height_px);
    let sep = WINTER.hip_joint_separation() * height_px;
    let per_frame = (0..frames)
        .filter(|i| !skip.contains(i))
        .map(|i| {
            let t = i as f64;
            let phase = t / period + 0.1;
            let pelvis = DVec2::new(
                200.0 + v * t,
                250.0 + 3.0 * (2.0 * std::f64::consts::TAU * phase).sin(),
            );
            let rot = 5.0 * (std::f64::consts::TAU * phase).cos();
            let (hl, hr) = hip_positions(pelvis, rot, sep, direction);
            let mut f = FrameRecord {
                index: i,
                pelvis_px: [pelvis.x, pelvis.y],
                pelvis_rotation_deg: rot,
                ..Default::default()
            };
            for (leg, hip, ph) in [
                (&mut f.legs.right, hr, phase),
                (&mut f.legs.left, hl, phase + 0.5),
            ] {
                let j = leg_joints(
                    hip,
                    curves.hip.mean.sample(ph),
                    curves.knee.mean.sample(ph),
                    curves.ankle.mean.sample(ph) + g.ankle_offset_deg,
                    &g,
                    direction,
                );
                let d = |p: [f64; 2]| DVec2::new(p[0], p[1]);
                let a = leg_angles(d(j.hip), d(j.knee), d(j.ankle), d(j.toe), direction);
                *leg = LegRecord {
                    hip_deg: a.hip_deg,
                    knee_deg: a.knee_deg,
                    ankle_deg: a.ankle_deg,
                    confidence: 0.8,
                    joints_px: j,
                };
            }
            f
        })
        .collect();
    Capture {
        format: CAPTURE_FORMAT.into(),
        version: 1,
        source: Source {
            frames,
            fps: 25.0,
            width: 720,
            height: 576,
        },
        subject: Subject {
            direction,
            height_px,
            height_m: 1.75,
            velocity_px_per_frame: v,
            gait_period_frames: period,
        },
        per_frame,
        heel_strikes: None,
        extras: serde_json::Value::Null,
    }
}

fn px(v: glam::Vec2) -> [f64; 2] {
    [f64::from(v.x), f64::from(v.y)]
}

#[test]
fn joints_reproject_onto_the_capture_in_both_directions() {
    for dir in [1i8, -1] {
        let cap = fk_capture(dir, 40, &[7, 8]);
        let rig = build(&cap, &RigConfig::default()).unwrap();
        assert_eq!(rig.motion.frame_indices.len(), 38);
        assert!(!rig.motion.is_contiguous());
        let mut worst = 0.0f64;
        for (k, f) in cap.per_frame.iter().enumerate() {
            let w = rig.skeleton.world_positions(&rig.motion, k);
            let tips = |j: usize| {
                let t = rig.skeleton.world_transforms(&rig.motion, k)[j];
                t.transform_point3(rig.skeleton.tip(j))
            };
            for (base, leg) in [
                (joints::LEG_L, &f.legs.left),
                (joints::LEG_R, &f.legs.right),
            ] {
                let j = &leg.joints_px;
                for (world, want) in [
                    (w[base], j.hip),
                    (w[base + 1], j.knee),
                    (w[base + 2], j.ankle),
                    (tips(base + 3), j.toe),
                ] {
                    let got = px(rig.camera.project(world));
                    worst = worst.max((got[0] - want[0]).hypot(got[1] - want[1]));
                }
            }
            let pelvis = px(rig.camera.project(w[joints::PELVIS]));
            worst = worst.max((pelvis[0] - f.pelvis_px[0]).hypot(pelvis[1] - f.pelvis_px[1]));
        }
        // f32 world coordinates: a few thousandths of a pixel.
        assert!(
            worst < 0.02,
            "direction {dir}: worst reprojection {worst} px"
        );
    }
}

#[test]
fn walker_moves_along_plus_x_with_the_right_leg_on_plus_z() {
    for dir in [1i8, -1] {
        let cap = fk_capture(dir, 30, &[]);
        let rig = build(&cap, &RigConfig::default()).unwrap();
        let first = rig.skeleton.world_positions(&rig.motion, 0);
        let last = rig.skeleton.world_positions(&rig.motion, 29);
        assert!(
            last[0].x - first[0].x > 1.0,
            "moves +X: {} -> {}",
            first[0].x,
            last[0].x
        );
        assert!(first[joints::LEG_R].z > 0.0 && first[joints::LEG_L].z < 0.0);
        // Feet near the ground plane, head near the top.
        let lowest = first.iter().map(|p| p.y).fold(f32::MAX, f32::min);
        assert!(lowest.abs() < 0.08, "{lowest}");
        let head_top = rig.skeleton.world_transforms(&rig.motion, 0)[joints::HEAD]
            .transform_point3(rig.skeleton.tip(joints::HEAD));
        assert!((head_top.y - 1.75).abs() < 0.1, "{}", head_top.y);
    }
}

#[test]
fn in_place_keeps_the_root_curve_and_arms_swing_is_marked() {
    let cap = fk_capture(1, 30, &[]);
    let full = build(&cap, &RigConfig::default()).unwrap();
    let cfg = RigConfig {
        in_place: true,
        arms: Arms::Swing,
        ..RigConfig::default()
    };
    let rig = build(&cap, &cfg).unwrap();
    assert!(rig.motion.root_translation_m.iter().all(|t| t.x == 0.0));
    assert_eq!(rig.root_curve_m, full.root_curve_m);
    assert!(rig.motion.extras["arms"]
        .as_str()
        .unwrap()
        .contains("synthesised"));
    // The arms really move, opposite to the thigh of their side.
    let arm = |k: usize| rig.motion.frame_rotations(k)[joints::ARM_L + 1];
    assert!(arm(0).angle_between(arm(13)) > 0.1);
    let l = full.motion.frame_rotations(0)[joints::ARM_L + 1];
    assert_eq!(l, Quat::IDENTITY, "arms at rest by default");
}

#[test]
fn events_and_confidence_are_carried() {
    let cap = fk_capture(1, 80, &[]);
    let rig = build(&cap, &RigConfig::default()).unwrap();
    let hs = rig
        .motion
        .events
        .iter()
        .filter(|e| e.kind == GaitEventKind::HeelStrike)
        .count();
    assert!(hs >= 4, "{:?}", rig.motion.events);
    let c = rig.motion.frame_confidence(3).unwrap();
    assert!((c[joints::LEG_L] - 0.8).abs() < 1e-6 && c[joints::ARM_L] == 0.0);
}

#[test]
fn loop_is_one_seamless_cycle() {
    let cap = fk_capture(1, 90, &[]);
    let rig = build(
        &cap,
        &RigConfig {
            loop_cycle: true,
            ..RigConfig::default()
        },
    )
    .unwrap();
    let n = rig.motion.frame_indices.len();
    assert_eq!(n, 27);
    // The step from the last frame back to the first is like any other step between frames.
    let pose = |k: usize| rig.skeleton.world_positions(&rig.motion, k);
    let step = |a: &[Vec3], b: &[Vec3], travel: f32| {
        a.iter()
            .zip(b)
            .map(|(p, q)| ((*q - *p) - Vec3::new(travel, 0.0, 0.0)).length())
            .fold(0.0f32, f32::max)
    };
    let stride = rig.root_curve_m[n - 1].x - rig.root_curve_m[0].x;
    let per_frame_travel = stride / (n - 1) as f32;
    // Frame 0 sits a stride behind frame n - 1; apart from that the pose must match.
    let wrap = step(&pose(n - 1), &pose(0), -stride);
    let typical = step(&pose(10), &pose(11), per_frame_travel);
    assert!(
        wrap < 2.0 * typical + 0.005,
        "wrap {wrap} typical {typical}"
    );
    assert!(
        build(
            &fk_capture(1, 20, &[]),
            &RigConfig {
                loop_cycle: true,
                ..RigConfig::default()
            }
        )
        .is_err(),
        "too short for a cycle"
    );
}
