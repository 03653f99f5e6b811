//! Fixtures shared by the integration tests.
#![allow(dead_code)]

use std::f32::consts::PI;

use gaitcap_exporters::{
    Camera, GaitEvent, GaitEventKind, Joint, Motion, Pose, Projection, Side, Skeleton,
};
use glam::{EulerRot, Quat, Vec3};

/// Joint positions must agree to this (metres): 0.1 mm.
pub const TOLERANCE_M: f32 = 1e-4;

/// A 15-joint walker (Y up, facing +X), listed parents first but *not* depth first, with
/// Mixamo-like rest rotations (legs turned 180° about Z so their +Y runs down the bone).
pub fn walker_skeleton() -> Skeleton {
    let down = Quat::from_rotation_z(PI);
    let joints = vec![
        Joint::new("Hips", None, Vec3::new(0.0, 0.95, 0.0))
            .with_rest_rotation(Quat::from_rotation_y(0.2)),
        Joint::new("LeftUpLeg", Some(0), Vec3::new(0.0, -0.05, -0.09)).with_rest_rotation(down),
        Joint::new("RightUpLeg", Some(0), Vec3::new(0.0, -0.05, 0.09)).with_rest_rotation(down),
        Joint::new("Spine", Some(0), Vec3::new(0.0, 0.1, 0.0))
            .with_rest_rotation(Quat::from_rotation_x(-0.1)),
        Joint::new("LeftLeg", Some(1), Vec3::new(0.0, 0.44, 0.0))
            .with_rest_rotation(Quat::from_rotation_x(0.08)),
        Joint::new("RightLeg", Some(2), Vec3::new(0.0, 0.44, 0.0)),
        Joint::new("Chest", Some(3), Vec3::new(0.0, 0.25, 0.01)),
        Joint::new("LeftFoot", Some(4), Vec3::new(0.0, 0.42, 0.0))
            .with_rest_rotation(Quat::from_rotation_x(-1.0)),
        Joint::new("RightFoot", Some(5), Vec3::new(0.0, 0.42, 0.0))
            .with_rest_rotation(Quat::from_rotation_x(-1.0)),
        Joint::new("Neck", Some(6), Vec3::new(0.0, 0.25, 0.0)),
        Joint::new("LeftArm", Some(6), Vec3::new(0.0, 0.2, -0.18))
            .with_rest_rotation(Quat::from_rotation_x(PI * 0.9)),
        Joint::new("LeftToe", Some(7), Vec3::new(0.0, 0.15, 0.0))
            .with_tip(Vec3::new(0.0, 0.05, 0.0)),
        Joint::new("RightToe", Some(8), Vec3::new(0.0, 0.15, 0.0)),
        Joint::new("Head", Some(9), Vec3::new(0.0, 0.1, 0.0))
            .with_rest_rotation(Quat::from_rotation_z(0.17)),
        Joint::new("LeftForeArm", Some(10), Vec3::new(0.0, 0.3, 0.0)),
    ];
    Skeleton::new(joints).unwrap()
}

/// A motion on `frame_indices`: every joint swings on its own phase, the head spins through
/// ±180° (to exercise Euler continuity), the root walks along +X and bobs.
pub fn walker_motion(skeleton: &Skeleton, frame_indices: Vec<u32>) -> Motion {
    let n = skeleton.len();
    let mut rotations = Vec::new();
    let mut root = Vec::new();
    let mut confidence = Vec::new();
    for &index in &frame_indices {
        let f = index as f32;
        root.push(Vec3::new(
            0.05 * f,
            0.02 * (0.7 * f).sin(),
            0.01 * (0.3 * f).cos(),
        ));
        for (i, joint) in skeleton.joints().iter().enumerate() {
            let k = i as f32;
            let swing = if joint.name == "Head" {
                Quat::from_rotation_y(0.9 * f)
            } else {
                Quat::from_euler(
                    EulerRot::XYZ,
                    0.8 * (0.3 * f + k).sin(),
                    0.5 * (0.2 * f + 2.0 * k).cos(),
                    0.4 * (0.5 * f - k).sin(),
                )
            };
            rotations.push((joint.rest_rotation * swing).normalize());
            confidence.push(((f + k) * 0.37).fract());
        }
    }
    Motion {
        fps: 30.0,
        frame_indices,
        root_translation_m: root,
        rotations,
        confidence: Some(confidence),
        events: vec![
            GaitEvent {
                kind: GaitEventKind::HeelStrike,
                side: Side::Left,
                frame_index: 4,
            },
            GaitEvent {
                kind: GaitEventKind::ToeOff,
                side: Side::Right,
                frame_index: 11,
            },
        ],
        extras: serde_json::json!({"arms": "synthesised", "subject": {"height_m": 1.75}}),
    }
    .tap_validate(n)
}

trait TapValidate {
    fn tap_validate(self, joints: usize) -> Self;
}

impl TapValidate for Motion {
    fn tap_validate(self, joints: usize) -> Self {
        self.validate(joints).unwrap();
        self
    }
}

/// Source frames with gaps (for glTF and USD).
pub fn gappy_indices() -> Vec<u32> {
    vec![3, 4, 5, 7, 8, 11, 12, 13, 17]
}

/// A side camera on +Z looking down −Z at the walk.
pub fn side_camera(projection: Projection) -> Camera {
    Camera {
        image_width: 640,
        image_height: 360,
        projection,
        world_from_camera: Pose {
            position: Vec3::new(0.4, 0.9, 6.0),
            rotation: Quat::IDENTITY,
        },
        znear: 0.1,
        zfar: 50.0,
    }
}

/// World position of every joint, by name, at motion frame `frame`; plus each leaf's tip.
pub fn named_positions(skeleton: &Skeleton, motion: &Motion, frame: usize) -> Vec<(String, Vec3)> {
    let world = skeleton.world_transforms(motion, frame);
    let mut out = Vec::new();
    for (i, joint) in skeleton.joints().iter().enumerate() {
        out.push((joint.name.clone(), Vec3::from(world[i].translation)));
    }
    out
}

/// Asserts that two skeletons put every joint of `a` at the same world place as the joint of
/// the same name in `b`, at frames `fa` and `fb`.
pub fn assert_same_pose(
    a: (&Skeleton, &Motion, usize),
    b: (&Skeleton, &Motion, usize),
    what: &str,
) {
    let pa = named_positions(a.0, a.1, a.2);
    let pb = named_positions(b.0, b.1, b.2);
    assert_eq!(pa.len(), pb.len(), "{what}: joint count");
    for (name, p) in &pa {
        let q = pb
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{what}: joint {name} missing"))
            .1;
        assert!(
            (*p - q).length() < TOLERANCE_M,
            "{what}: joint {name} at {p:?} vs {q:?} (|d| = {} m)",
            (*p - q).length()
        );
    }
}

/// A small reader of the `.usda` text our USD writer emits: enough to read a skeleton's animation back.
pub mod usda {
    use gaitcap_exporters::Skeleton;
    use glam::{DMat4, DQuat, DVec3, Vec3};

    /// Every number in `text` (brackets, parentheses and commas are separators).
    pub fn numbers(text: &str) -> Vec<f64> {
        text.split(|c: char| "[](), ".contains(c))
            .filter(|t| !t.is_empty())
            .map(|t| t.parse().unwrap_or_else(|_| panic!("not a number: {t}")))
            .collect()
    }

    /// `name = <value>` on one line.
    pub fn attribute<'a>(usda: &'a str, name: &str) -> &'a str {
        let line = usda
            .lines()
            .find(|l| l.trim_start().contains(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("no {name}"));
        line.split_once(" = ").unwrap().1
    }

    /// The `time: values` entries of `name.timeSamples`.
    pub fn samples(usda: &str, name: &str) -> Vec<(u32, Vec<f64>)> {
        let header = format!("{name}.timeSamples = {{");
        let mut lines = usda
            .lines()
            .skip_while(|l| !l.trim_end().ends_with(&header))
            .skip(1);
        let mut out = Vec::new();
        for line in lines.by_ref() {
            let line = line.trim();
            if line == "}" {
                break;
            }
            let (time, values) = line.split_once(": ").unwrap();
            out.push((time.parse().unwrap(), numbers(values.trim_end_matches(','))));
        }
        assert!(!out.is_empty(), "no samples for {name}");
        out
    }

    pub fn row_major(m: &[f64]) -> DMat4 {
        // USD's row-vector rows are glam's columns.
        DMat4::from_cols_slice(m)
    }

    /// World joint positions per time sample, composed from the `translations` and `rotations` samples
    /// of the SkelAnimation down the skeleton's hierarchy (joints in the skeleton's order).
    pub fn world_positions(usda: &str, skeleton: &Skeleton) -> Vec<(u32, Vec<Vec3>)> {
        let translations = samples(usda, "float3[] translations");
        let rotations = samples(usda, "quatf[] rotations");
        assert_eq!(translations.len(), rotations.len());
        translations
            .iter()
            .zip(&rotations)
            .map(|((time, t), (_, q))| {
                let mut world: Vec<DMat4> = Vec::new();
                for (i, joint) in skeleton.joints().iter().enumerate() {
                    // USD quaternions are written real part first.
                    let rotation =
                        DQuat::from_xyzw(q[4 * i + 1], q[4 * i + 2], q[4 * i + 3], q[4 * i]);
                    let local = DMat4::from_rotation_translation(
                        rotation.normalize(),
                        DVec3::from_slice(&t[3 * i..3 * i + 3]),
                    );
                    world.push(joint.parent.map_or(local, |p| world[p] * local));
                }
                let positions = world
                    .iter()
                    .map(|w| w.w_axis.truncate().as_vec3())
                    .collect();
                (*time, positions)
            })
            .collect()
    }
}
