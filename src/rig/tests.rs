//! Rig tests: the exported skeleton, seen through the exported camera, lands on the capture's 2-D joints.

use super::*;
use crate::body::Direction;

use super::fixture::normative_capture as fk_capture;

fn px(v: glam::Vec2) -> [f64; 2] {
    [f64::from(v.x), f64::from(v.y)]
}

#[test]
fn joints_reproject_onto_the_capture_in_both_directions() {
    for dir in [Direction::LeftToRight, Direction::RightToLeft] {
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
                let base = base.index();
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
            let pelvis = px(rig.camera.project(w[joints::PELVIS.index()]));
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
    for dir in [Direction::LeftToRight, Direction::RightToLeft] {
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
        assert!(first[joints::LEG_R.index()].z > 0.0 && first[joints::LEG_L.index()].z < 0.0);
        // Feet near the ground plane, head near the top.
        let lowest = first.iter().map(|p| p.y).fold(f32::MAX, f32::min);
        assert!(lowest.abs() < 0.08, "{lowest}");
        let head_top = rig.skeleton.world_transforms(&rig.motion, 0)[joints::HEAD.index()]
            .transform_point3(rig.skeleton.tip(joints::HEAD.index()));
        assert!((head_top.y - 1.75).abs() < 0.1, "{}", head_top.y);
    }
}

#[test]
fn in_place_keeps_the_root_curve_and_arms_swing_is_marked() {
    let cap = fk_capture(Direction::LeftToRight, 30, &[]);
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
    let arm = |k: usize| rig.motion.frame_rotations(k)[joints::ARM_L.down(1).index()];
    assert!(arm(0).angle_between(arm(13)) > 0.1);
    let l = full.motion.frame_rotations(0)[joints::ARM_L.down(1).index()];
    assert_eq!(l, Quat::IDENTITY, "arms at rest by default");
}

#[test]
fn events_and_confidence_are_carried() {
    let cap = fk_capture(Direction::LeftToRight, 80, &[]);
    let rig = build(&cap, &RigConfig::default()).unwrap();
    let hs = rig
        .motion
        .events
        .iter()
        .filter(|e| e.kind == EventKind::HeelStrike)
        .count();
    assert!(hs >= 4, "{:?}", rig.motion.events);
    let c = rig.motion.frame_confidence(3).unwrap();
    assert!((c[joints::LEG_L.index()] - 0.8).abs() < 1e-6 && c[joints::ARM_L.index()] == 0.0);
}

#[test]
fn loop_is_one_seamless_cycle() {
    let cap = fk_capture(Direction::LeftToRight, 90, &[]);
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
            &fk_capture(Direction::LeftToRight, 20, &[]),
            &RigConfig {
                loop_cycle: true,
                ..RigConfig::default()
            }
        )
        .is_err(),
        "too short for a cycle"
    );
}
