//! Golden files: a small fixed skeleton and motion written to `.bvh`, `.gltf` (+ `.bin`),
//! `.glb` and `.usda`, compared byte for byte with `tests/golden/`.
//!
//! After an intended change of the output, regenerate them with
//! `REGENERATE=1 cargo test -p gaitcap-exporters --test golden` and review the diff.

use std::path::{Path, PathBuf};

use gaitcap_exporters::bvh::{self, BvhOptions};
use gaitcap_exporters::gltf::{self, GltfOptions};
use gaitcap_exporters::usd::{self, UsdOptions};
use gaitcap_exporters::{
    Camera, CameraFile, GaitEvent, GaitEventKind, Joint, Motion, Pose, Projection, Side, Skeleton,
};
use glam::{Quat, Vec3};

/// Quaternions from literal components (no trigonometry, so the files do not depend on libm).
fn q(x: f32, y: f32, z: f32, w: f32) -> Quat {
    Quat::from_xyzw(x, y, z, w).normalize()
}

fn fixture() -> (Skeleton, Motion, Camera) {
    let skeleton = Skeleton::new(vec![
        Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
        Joint::new("Spine", Some(0), Vec3::new(0.0, 0.3, 0.0)).with_tip(Vec3::new(0.0, 0.4, 0.0)),
        Joint::new("LeftUpLeg", Some(0), Vec3::new(0.0, -0.05, -0.1))
            .with_rest_rotation(q(0.0, 0.0, 1.0, 0.0)),
        Joint::new("LeftLeg", Some(2), Vec3::new(0.0, 0.45, 0.0)),
        Joint::new("LeftFoot", Some(3), Vec3::new(0.0, 0.45, 0.0))
            .with_rest_rotation(q(-0.5, 0.0, 0.0, 0.8660254))
            .with_tip(Vec3::new(0.0, 0.18, 0.0)),
    ])
    .unwrap();
    let frames: [(u32, Vec3, [Quat; 5]); 3] = [
        (
            10,
            Vec3::new(0.0, 0.0, 0.0),
            [
                Quat::IDENTITY,
                Quat::IDENTITY,
                q(0.0, 0.0, 1.0, 0.0),
                Quat::IDENTITY,
                q(-0.5, 0.0, 0.0, 0.8660254),
            ],
        ),
        (
            11,
            Vec3::new(0.05, 0.01, 0.0),
            [
                q(0.0, 0.0998, 0.0, 0.995),
                q(0.05, 0.0, 0.0, 0.99875),
                q(0.2588, 0.0, 0.9659, 0.0),
                q(0.3827, 0.0, 0.0, 0.9239),
                q(-0.4, 0.1, 0.0, 0.9),
            ],
        ),
        (
            13,
            Vec3::new(0.15, -0.01, 0.002),
            [
                q(0.0, -0.0998, 0.0, 0.995),
                q(-0.05, 0.0, 0.0, 0.99875),
                q(-0.2588, 0.0, 0.9659, 0.0),
                q(0.0, 0.0, 0.0, 1.0),
                q(-0.6, 0.0, 0.1, 0.8),
            ],
        ),
    ];
    let motion = Motion {
        fps: 25.0,
        frame_indices: frames.iter().map(|f| f.0).collect(),
        root_translation_m: frames.iter().map(|f| f.1).collect(),
        rotations: frames.iter().flat_map(|f| f.2).collect(),
        confidence: Some(vec![
            1.0, 0.9, 0.8, 0.7, 0.6, 1.0, 1.0, 0.5, 0.25, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0,
        ]),
        events: vec![GaitEvent {
            kind: GaitEventKind::HeelStrike,
            side: Side::Left,
            frame_index: 11,
        }],
        extras: serde_json::json!({"arms": "synthesised"}),
    };
    let camera = Camera {
        image_width: 320,
        image_height: 240,
        projection: Projection::Orthographic {
            metres_per_pixel: 0.01,
        },
        world_from_camera: Pose {
            position: Vec3::new(0.5, 1.0, 5.0),
            rotation: Quat::IDENTITY,
        },
        znear: 0.1,
        zfar: 20.0,
    };
    (skeleton, motion, camera)
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("golden")
}

/// Compares `written` with the golden file `name`, or replaces it when `REGENERATE` is set.
fn check(name: &str, written: &[u8]) {
    let path = golden_dir().join(name);
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::write(&path, written).unwrap();
        return;
    }
    let expected = std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; create it with REGENERATE=1 cargo test -p gaitcap-exporters --test golden",
            path.display()
        )
    });
    if expected != written {
        let first = expected
            .iter()
            .zip(written)
            .position(|(a, b)| a != b)
            .unwrap_or(expected.len().min(written.len()));
        panic!(
            "{name} differs from the golden file (first difference at byte {first}); if intended, run REGENERATE=1 cargo test -p gaitcap-exporters --test golden"
        );
    }
}

#[test]
fn golden_bvh() {
    let (skeleton, motion, _) = fixture();
    let mut out = Vec::new();
    bvh::write(
        &mut out,
        &skeleton,
        &motion.to_contiguous(),
        &BvhOptions::default(),
    )
    .unwrap();
    check("walk.bvh", &out);
}

#[test]
fn golden_gltf_and_glb() {
    let (skeleton, motion, camera) = fixture();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.gltf");
    gltf::write(
        &path,
        &skeleton,
        &motion,
        Some(&camera),
        &GltfOptions::default(),
    )
    .unwrap();
    check("walk.gltf", &std::fs::read(&path).unwrap());
    check(
        "walk.bin",
        &std::fs::read(dir.path().join("walk.bin")).unwrap(),
    );
    let path = dir.path().join("walk.glb");
    gltf::write(
        &path,
        &skeleton,
        &motion,
        Some(&camera),
        &GltfOptions::for_path(&path),
    )
    .unwrap();
    check("walk.glb", &std::fs::read(&path).unwrap());
}

#[test]
fn golden_usda() {
    let (skeleton, motion, camera) = fixture();
    let mut out = Vec::new();
    usd::write(
        &mut out,
        &skeleton,
        &motion,
        Some(&camera),
        &UsdOptions::default(),
    )
    .unwrap();
    check("walk.usda", &out);
}

#[test]
fn golden_camera_json() {
    let (_, motion, camera) = fixture();
    let mut out = Vec::new();
    CameraFile::new(camera, motion.frame_indices[0], motion.fps)
        .write(&mut out)
        .unwrap();
    check("camera.json", &out);
}

/// World joint positions of the golden motion at source frame 11 as computed from
/// `walk.usda` by usd-core 26.11 (`UsdSkel.SkelQuery.ComputeJointWorldTransforms`), pinned
/// here so that our forward kinematics stays tied to an independent implementation.
#[test]
fn golden_fk_matches_usd_core() {
    let (skeleton, motion, _) = fixture();
    let usd_core = [
        Vec3::new(0.05, 1.01, 0.0),
        Vec3::new(0.05, 1.31, 0.0),
        Vec3::new(0.03014, 0.96, -0.098008),
        Vec3::new(0.03014, 0.51, -0.098008),
        Vec3::new(0.240796, 0.191807, 0.140481),
    ];
    for (ours, theirs) in skeleton.world_positions(&motion, 1).iter().zip(usd_core) {
        assert!((*ours - theirs).length() < 2e-6, "{ours:?} vs {theirs:?}");
    }
}
