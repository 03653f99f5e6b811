//! Property tests: any valid skeleton and motion, written as BVH, glTF (`.gltf` + `.bin` and `.glb`) and
//! USD and read back, gives the same world position of every joint at every frame, within
//! `TOLERANCE_M` (0.1 mm).
//!
//! Skeletons have 1-14 joints in a random hierarchy (each joint's parent is any earlier joint), offsets up
//! to 0.5 m on each axis, random rest rotations and leaf tips; motions have 1-7 frames with any root
//! translation within 3 m and any joint rotations, at 24, 25, 30 or 60 fps. BVH and glTF are read with
//! this crate's readers; USD with the `.usda` reader of `tests/common` (there is no Rust USD library; the
//! usd-core checks of `scripts/` cover the real USD reader on the golden files).
//! `PROPTEST_CASES=2000 cargo test -p gaitcap-exporters --test proptest_roundtrip` runs more cases.

mod common;

use common::{assert_same_pose, usda, TOLERANCE_M};
use gaitcap_exporters::bvh::{self, BvhOptions, BvhUnits};
use gaitcap_exporters::gltf::{self, GltfOptions};
use gaitcap_exporters::usd::{self, UsdOptions};
use gaitcap_exporters::{Joint, Motion, Skeleton};
use glam::{Quat, Vec3};
use proptest::prelude::*;

fn unit_quat() -> impl Strategy<Value = Quat> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0).prop_filter_map(
        "too short to normalise",
        |(x, y, z, w)| {
            let q = Quat::from_xyzw(x, y, z, w);
            (q.length() > 0.2).then(|| q.normalize())
        },
    )
}

fn vec3(range: f32) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A valid skeleton of `n` joints: parents before children, unique names, one root.
fn skeleton() -> impl Strategy<Value = Skeleton> {
    (1usize..15).prop_flat_map(|n| {
        let parents: Vec<std::ops::Range<usize>> = (1..n).map(|k| 0..k).collect();
        (
            parents,
            proptest::collection::vec(vec3(0.5), n),
            proptest::collection::vec(unit_quat(), n),
            proptest::collection::vec(vec3(0.3), n),
        )
            .prop_map(move |(parents, offsets, rests, tips)| {
                let joints: Vec<Joint> = (0..n)
                    .map(|k| {
                        let parent = k.checked_sub(1).map(|p| parents[p]);
                        let name = if k == 0 {
                            "root".to_string()
                        } else {
                            format!("j{k}")
                        };
                        let is_leaf = !parents.contains(&k);
                        let joint =
                            Joint::new(name, parent, offsets[k]).with_rest_rotation(rests[k]);
                        if is_leaf {
                            joint.with_tip(tips[k])
                        } else {
                            joint
                        }
                    })
                    .collect();
                Skeleton::new(joints).expect("valid by construction")
            })
    })
}

fn skeleton_and_motion() -> impl Strategy<Value = (Skeleton, Motion)> {
    (skeleton(), 1usize..8).prop_flat_map(|(skeleton, frames)| {
        let n = skeleton.len();
        (
            Just(skeleton),
            proptest::collection::vec(vec3(3.0), frames),
            proptest::collection::vec(unit_quat(), frames * n),
            proptest::sample::select(vec![24.0, 25.0, 30.0, 60.0]),
        )
            .prop_map(move |(skeleton, root, rotations, fps)| {
                let motion = Motion {
                    fps,
                    frame_indices: (0..frames as u32).collect(),
                    root_translation_m: root,
                    rotations,
                    ..Motion::default()
                };
                motion
                    .validate(skeleton.len())
                    .expect("valid by construction");
                (skeleton, motion)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn bvh_reads_back_the_same_world_positions(
        (skeleton, motion) in skeleton_and_motion(),
        metres in any::<bool>(),
    ) {
        let units = if metres { BvhUnits::Metres } else { BvhUnits::Centimetres };
        let options = BvhOptions { units };
        let mut file = Vec::new();
        bvh::write(&mut file, &skeleton, &motion, &options).unwrap();
        let (read_skeleton, read_motion) = bvh::read_with(&file[..], &options).unwrap();
        prop_assert_eq!(read_motion.frame_count(), motion.frame_count());
        prop_assert!((read_motion.fps - motion.fps).abs() < 1e-6 * motion.fps);
        for f in 0..motion.frame_count() {
            assert_same_pose((&skeleton, &motion, f), (&read_skeleton, &read_motion, f), &format!("BVH frame {f}"));
        }
    }

    #[test]
    fn gltf_reads_back_the_same_world_positions(
        (skeleton, motion) in skeleton_and_motion(),
        binary in any::<bool>(),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(if binary { "walk.glb" } else { "walk.gltf" });
        let options = GltfOptions { binary, ..GltfOptions::default() };
        gltf::write(&path, &skeleton, &motion, None, &options).unwrap();
        let import = gltf::read(&path).unwrap();
        prop_assert_eq!(&import.motion.frame_indices, &motion.frame_indices);
        for f in 0..motion.frame_count() {
            assert_same_pose((&skeleton, &motion, f), (&import.skeleton, &import.motion, f), &format!("glTF binary={binary} frame {f}"));
        }
    }

    #[test]
    fn usd_reads_back_the_same_world_positions((skeleton, motion) in skeleton_and_motion()) {
        let mut out = Vec::new();
        usd::write(&mut out, &skeleton, &motion, None, &UsdOptions::default()).unwrap();
        let text = String::from_utf8(out).unwrap();
        let read = usda::world_positions(&text, &skeleton);
        let times: Vec<u32> = read.iter().map(|r| r.0).collect();
        prop_assert_eq!(&times, &motion.frame_indices);
        for (f, (_, positions)) in read.iter().enumerate() {
            let expected = skeleton.world_positions(&motion, f);
            for (i, (got, want)) in positions.iter().zip(&expected).enumerate() {
                prop_assert!((*got - *want).length() < TOLERANCE_M, "frame {} joint {}: {:?} vs {:?}", f, i, got, want);
            }
        }
    }
}
