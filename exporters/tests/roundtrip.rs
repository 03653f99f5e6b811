//! Write → read round trips for every format: world joint positions must agree within 0.1 mm
//! at every frame.

mod common;

use common::*;
use gaitcap_exporters::bvh::{self, BvhOptions, BvhUnits};
use glam::{DQuat, Vec3};

fn bvh_roundtrip(units: BvhUnits) {
    let skeleton = walker_skeleton();
    let motion = walker_motion(&skeleton, (20..45).collect());
    let options = BvhOptions { units };
    let mut file = Vec::new();
    bvh::write(&mut file, &skeleton, &motion, &options).unwrap();
    let (read_skeleton, read_motion) = bvh::read_with(&file[..], &options).unwrap();

    assert_eq!(read_motion.frame_count(), motion.frame_count());
    assert!((read_motion.fps - 30.0).abs() < 1e-6);
    for f in 0..motion.frame_count() {
        assert_same_pose(
            (&skeleton, &motion, f),
            (&read_skeleton, &read_motion, f),
            &format!("{units:?} frame {f}"),
        );
        // Leaf tips (End Sites) land where the skeleton's tips do.
        let world = skeleton.world_transforms(&motion, f);
        let read_world = read_skeleton.world_transforms(&read_motion, f);
        for leaf in ["LeftToe", "RightToe", "Head", "LeftForeArm"] {
            let (i, j) = (
                skeleton.find(leaf).unwrap(),
                read_skeleton.find(leaf).unwrap(),
            );
            let expected = world[i].transform_point3(skeleton.tip(i));
            let got = read_world[j].transform_point3(read_skeleton.joints()[j].tip_m.unwrap());
            assert!(
                (expected - got).length() < TOLERANCE_M,
                "{leaf} tip at frame {f}"
            );
        }
    }
    // The reader's skeleton is depth first, so it differs in order from ours: check one case.
    assert_eq!(read_skeleton.joints()[1].name, "LeftUpLeg");
    assert_eq!(read_skeleton.joints()[2].name, "LeftLeg");

    cross_check_with_bvh_anim(&file, &read_skeleton, &read_motion, units.per_metre());
}

/// `bvh_anim` (a test-only dependency) parses our file the same way our reader does.
fn cross_check_with_bvh_anim(
    file: &[u8],
    skeleton: &gaitcap_exporters::Skeleton,
    motion: &gaitcap_exporters::Motion,
    per_metre: f64,
) {
    let parsed = bvh_anim::from_bytes(file).expect("bvh_anim parses our BVH");
    let joints: Vec<_> = parsed.joints().collect();
    assert_eq!(joints.len(), skeleton.len());
    assert!((parsed.frame_time().as_secs_f64() - 1.0 / motion.fps).abs() < 1e-6);
    for (j, ours) in joints.iter().zip(skeleton.joints()) {
        let d = j.data();
        assert_eq!(d.name().to_string(), ours.name);
        let parent_name = d
            .parent_index()
            .map(|p| joints[p].data().name().to_string());
        assert_eq!(
            parent_name,
            ours.parent.map(|p| skeleton.joints()[p].name.clone())
        );
        let o = d.offset();
        let offset = Vec3::new(o.x, o.y, o.z) / per_metre as f32;
        if ours.parent.is_some() {
            assert!((offset - ours.offset_m).length() < 1e-6, "{}", ours.name);
        }
    }
    for (f, frame) in parsed.frames().enumerate() {
        for (i, j) in joints.iter().enumerate() {
            let mut q = DQuat::IDENTITY;
            for ch in j.data().channels() {
                let v = f64::from(*frame.get(ch).unwrap()).to_radians();
                use bvh_anim::ChannelType::*;
                q *= match ch.channel_type() {
                    RotationX => DQuat::from_rotation_x(v),
                    RotationY => DQuat::from_rotation_y(v),
                    RotationZ => DQuat::from_rotation_z(v),
                    _ => DQuat::IDENTITY,
                };
            }
            let ours = motion.frame_rotations(f)[i];
            let dot = q.x * f64::from(ours.x)
                + q.y * f64::from(ours.y)
                + q.z * f64::from(ours.z)
                + q.w * f64::from(ours.w);
            assert!(
                dot.abs() > 1.0 - 1e-6,
                "frame {f} joint {i}: {q:?} vs {ours:?}"
            );
        }
    }
}

#[test]
fn bvh_roundtrip_centimetres() {
    bvh_roundtrip(BvhUnits::Centimetres);
}

#[test]
fn bvh_roundtrip_metres() {
    bvh_roundtrip(BvhUnits::Metres);
}

#[test]
fn bvh_of_a_gappy_motion_after_to_contiguous() {
    let skeleton = walker_skeleton();
    let motion = walker_motion(&skeleton, gappy_indices());
    let mut file = Vec::new();
    assert!(bvh::write(&mut file, &skeleton, &motion, &BvhOptions::default()).is_err());
    let contiguous = motion.to_contiguous();
    bvh::write(&mut file, &skeleton, &contiguous, &BvhOptions::default()).unwrap();
    let (s, m) = bvh::read(&file[..]).unwrap();
    assert_eq!(m.frame_count(), 15);
    // Captured frames come back exactly; motion frame k of the BVH is source frame 3 + k.
    for (f, &index) in motion.frame_indices.iter().enumerate() {
        assert_same_pose(
            (&skeleton, &motion, f),
            (&s, &m, (index - 3) as usize),
            &format!("source frame {index}"),
        );
    }
}
