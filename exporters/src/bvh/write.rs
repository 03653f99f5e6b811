//! The BVH writer.

use std::fmt::Write as _;
use std::io::Write;

use glam::DQuat;

use super::{BvhError, BvhOptions, Channel};
use crate::math::{dquat, dvec3, euler_angles, fixed, nearest_angles, rest_world_rotations};
use crate::names::{bvh_name, sanitise_unique};
use crate::{Motion, Skeleton};

/// Decimals of every number in the file.
const DECIMALS: usize = 6;

/// Writes `motion` on `skeleton` as BVH text (see the [module docs](super)).
///
/// Joint names are sanitised for BVH (whitespace and braces become `_`). Joints are written
/// depth first, children in joint order.
///
/// # Errors
/// An invalid or empty motion, a motion with gaps ([`BvhError::NotContiguous`]), or an I/O
/// error.
pub fn write(
    w: &mut impl Write,
    skeleton: &Skeleton,
    motion: &Motion,
    options: &BvhOptions,
) -> Result<(), BvhError> {
    let rotation = [
        Channel::Rotation(2),
        Channel::Rotation(0),
        Channel::Rotation(1),
    ];
    let channels: Vec<Vec<Channel>> = (0..skeleton.len())
        .map(|i| {
            let mut c = Vec::with_capacity(6);
            if i == 0 {
                c.extend((0..3).map(Channel::Position));
            }
            c.extend(rotation);
            c
        })
        .collect();
    write_with_channels(w, skeleton, motion, options, &channels)
}

/// Writes `motion` on `skeleton` as BVH text with `channels[i]` on joint `i`, in that order: e.g. a
/// rig's own layout from [`super::read_layout`]. Every joint needs three rotation channels about
/// different axes, or none if it never turns from its rest; the root needs its three position
/// channels; a position channel on another joint holds its (constant) offset.
///
/// # Errors
/// As [`write()`], and [`BvhError::Unsupported`] for a layout that cannot hold the motion.
pub fn write_with_channels(
    w: &mut impl Write,
    skeleton: &Skeleton,
    motion: &Motion,
    options: &BvhOptions,
    channels: &[Vec<Channel>],
) -> Result<(), BvhError> {
    motion.validate(skeleton.len())?;
    if channels.len() != skeleton.len() {
        return Err(BvhError::Unsupported(format!(
            "the channel layout has {} joints, the skeleton {}",
            channels.len(),
            skeleton.len()
        )));
    }
    if motion.frame_count() == 0 {
        return Err(BvhError::NoFrames);
    }
    if let Some((position, index, next)) = motion.first_gap() {
        return Err(BvhError::NotContiguous {
            position,
            index,
            next,
            missing: next - index - 1,
        });
    }
    let scale = options.units.per_metre();
    let joints = skeleton.joints();
    let names = sanitise_unique(joints.iter().map(|j| j.name.as_str()), bvh_name);
    // Per joint, the rotation channels' axes (None: no rotation channels).
    let mut rotation_axes: Vec<Option<[usize; 3]>> = Vec::with_capacity(joints.len());
    for (i, c) in channels.iter().enumerate() {
        let axes: Vec<usize> = c
            .iter()
            .filter_map(|c| match c {
                Channel::Rotation(a) => Some(*a),
                Channel::Position(_) => None,
            })
            .collect();
        let positions = c.len() - axes.len();
        let unsupported = |what: String| {
            Err(BvhError::Unsupported(format!(
                "joint `{}`: {what}",
                joints[i].name
            )))
        };
        if i == 0 && positions != 3 {
            return unsupported(format!(
                "the root needs 3 position channels, the layout has {positions}"
            ));
        }
        rotation_axes.push(match axes.as_slice() {
            [] => None,
            &[a, b, c] if euler_angles(DQuat::IDENTITY, [a, b, c]).is_some() => Some([a, b, c]),
            _ => {
                return unsupported(format!(
                    "{} rotation channels; the writer needs three about different axes, or none",
                    axes.len()
                ))
            }
        });
    }
    let channel_names = |i: usize| {
        channels[i]
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let rest_world = rest_world_rotations(skeleton);
    let order = depth_first(skeleton);
    let vec = |v: glam::DVec3| {
        let v = v * scale;
        format!(
            "{} {} {}",
            fixed(v.x, DECIMALS),
            fixed(v.y, DECIMALS),
            fixed(v.z, DECIMALS)
        )
    };

    let mut text = String::from("HIERARCHY\n");
    let mut open: Vec<usize> = Vec::new();
    let close = |text: &mut String, k: usize, depth: usize| {
        let pad = "\t".repeat(depth);
        if skeleton.children(k).is_empty() {
            let tip = rest_world[k] * dvec3(skeleton.tip(k));
            let _ = write!(
                text,
                "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {}\n{pad}\t}}\n",
                vec(tip)
            );
        }
        let _ = writeln!(text, "{pad}}}");
    };
    for &i in &order {
        let parent = joints[i].parent;
        while open.last().copied() != parent {
            let k = open
                .pop()
                .expect("parents are written before their children");
            close(&mut text, k, open.len());
        }
        let pad = "\t".repeat(open.len());
        match parent {
            None => {
                let _ = write!(
                    text,
                    "ROOT {}\n{{\n\tOFFSET {}\n\tCHANNELS {} {}\n",
                    names[i],
                    vec(dvec3(joints[i].offset_m)),
                    channels[i].len(),
                    channel_names(i)
                );
            }
            Some(p) => {
                let offset = rest_world[p] * dvec3(joints[i].offset_m);
                let _ = write!(
                    text,
                    "{pad}JOINT {}\n{pad}{{\n{pad}\tOFFSET {}\n",
                    names[i],
                    vec(offset)
                );
                if !channels[i].is_empty() {
                    let _ = writeln!(
                        text,
                        "{pad}\tCHANNELS {} {}",
                        channels[i].len(),
                        channel_names(i)
                    );
                }
            }
        }
        open.push(i);
    }
    while let Some(k) = open.pop() {
        close(&mut text, k, open.len());
    }
    let _ = write!(
        text,
        "MOTION\nFrames: {}\nFrame Time: {}\n",
        motion.frame_count(),
        fixed(1.0 / motion.fps, 10)
    );
    w.write_all(text.as_bytes())?;

    // Per joint: R_bvh = Rw(parent) · q · rest⁻¹ · Rw(parent)⁻¹, continuous over frames.
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; joints.len()];
    let mut line = String::new();
    for f in 0..motion.frame_count() {
        line.clear();
        let rotations = motion.frame_rotations(f);
        for &i in &order {
            let parent_world = joints[i].parent.map_or(DQuat::IDENTITY, |p| rest_world[p]);
            let local = dquat(rotations[i]).normalize();
            let rest = dquat(joints[i].rest_rotation);
            let bvh = parent_world * local * rest.inverse() * parent_world.inverse();
            let angles = match rotation_axes[i] {
                Some(axes) => {
                    let mut e = euler_angles(bvh, axes).expect("axes checked above");
                    if let Some(prev) = previous[i] {
                        e = nearest_angles(e, prev);
                    }
                    previous[i] = Some(e);
                    e
                }
                None if bvh.dot(DQuat::IDENTITY).abs() < 1.0 - 1e-9 => {
                    return Err(BvhError::Unsupported(format!(
                        "joint `{}` turns at frame {f} but has no rotation channels",
                        joints[i].name
                    )))
                }
                None => [0.0; 3],
            };
            let position = match joints[i].parent {
                None => dvec3(joints[0].offset_m + motion.root_translation_m[f]),
                Some(p) => rest_world[p] * dvec3(joints[i].offset_m),
            } * scale;
            let mut rotation = angles.into_iter();
            for c in &channels[i] {
                let value = match c {
                    Channel::Position(a) => position[*a],
                    Channel::Rotation(_) => rotation.next().unwrap_or(0.0).to_degrees(),
                };
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(&fixed(value, DECIMALS));
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Joint indices depth first (pre-order), children in joint order.
fn depth_first(skeleton: &Skeleton) -> Vec<usize> {
    let mut order = Vec::with_capacity(skeleton.len());
    let mut stack = vec![0];
    while let Some(i) = stack.pop() {
        order.push(i);
        stack.extend(skeleton.children(i).into_iter().rev());
    }
    order
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;
    use crate::bvh::BvhUnits;
    use crate::Joint;

    fn skeleton() -> Skeleton {
        Skeleton::new(vec![
            Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("Left Thigh", Some(0), Vec3::new(0.1, 0.0, 0.0)),
            Joint::new("Spine", Some(0), Vec3::new(0.0, 0.2, 0.0)),
            Joint::new("LeftKnee", Some(1), Vec3::new(0.0, -0.45, 0.0)),
        ])
        .unwrap()
    }

    #[test]
    fn writes_depth_first_with_end_sites() {
        let s = skeleton();
        let m = Motion::rest(&s, 25.0, 0);
        let mut out = Vec::new();
        write(&mut out, &s, &m, &BvhOptions::default()).unwrap();
        let text = String::from_utf8(out).unwrap();
        let expected_start = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0.000000 100.000000 0.000000\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT Left_Thigh\n\t{\n\t\tOFFSET 10.000000 0.000000 0.000000\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tJOINT LeftKnee\n";
        assert!(text.starts_with(expected_start), "{text}");
        assert_eq!(text.matches("End Site").count(), 2);
        assert!(text.contains("Frames: 1\nFrame Time: 0.0400000000\n"));
        let last = text.lines().last().unwrap();
        assert_eq!(
            last,
            format!("0.000000 100.000000 0.000000{}", " 0.000000".repeat(12))
        );
    }

    #[test]
    fn rest_rotation_is_baked_into_offsets() {
        let half_turn = Quat::from_rotation_y(std::f32::consts::PI);
        let s = Skeleton::new(vec![
            Joint::new("Hips", None, Vec3::ZERO).with_rest_rotation(half_turn),
            Joint::new("Thigh", Some(0), Vec3::new(0.1, 0.0, 0.0)),
        ])
        .unwrap();
        let mut out = Vec::new();
        let options = BvhOptions {
            units: BvhUnits::Metres,
        };
        write(&mut out, &s, &Motion::rest(&s, 30.0, 0), &options).unwrap();
        let text = String::from_utf8(out).unwrap();
        // The thigh's offset is turned by the hips' rest rotation, and the zero pose is the rest.
        assert!(text.contains("OFFSET -0.100000 0.000000 "), "{text}");
        assert!(
            text.ends_with(&format!(
                "0.000000 0.000000 0.000000{}\n",
                " 0.000000".repeat(6)
            )),
            "{text}"
        );
    }

    #[test]
    fn writes_another_layout_with_the_same_poses() {
        let s = skeleton();
        let mut m = Motion::rest(&s, 25.0, 0);
        m.root_translation_m[0] = Vec3::new(0.3, -0.05, 0.1);
        m.rotations = vec![
            Quat::from_euler(glam::EulerRot::XYZ, 0.2, -0.4, 0.3),
            Quat::from_rotation_x(-0.6),
            Quat::from_rotation_z(0.25),
            Quat::from_euler(glam::EulerRot::YXZ, 0.5, 0.9, -0.1),
        ];
        // CMU's order on the root and joints, and a Blender-style joint with position channels.
        let zyx = [
            Channel::Rotation(2),
            Channel::Rotation(1),
            Channel::Rotation(0),
        ];
        let mut layout: Vec<Vec<Channel>> = vec![(0..3).map(Channel::Position).collect(); 4];
        layout[0].extend(zyx);
        layout[1] = zyx.to_vec();
        layout[2].extend([
            Channel::Rotation(1),
            Channel::Rotation(0),
            Channel::Rotation(2),
        ]);
        layout[3] = zyx.to_vec();
        let mut out = Vec::new();
        write_with_channels(&mut out, &s, &m, &BvhOptions::default(), &layout).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(
            text.contains("CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"),
            "{text}"
        );
        assert!(
            text.contains("CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation"),
            "{text}"
        );
        assert_eq!(
            text.matches("CHANNELS 3 Zrotation Yrotation Xrotation")
                .count(),
            2
        );
        // Read back: the layout (in file order: Hips, Left Thigh, LeftKnee, Spine) and the positions.
        let back_layout = crate::bvh::read_layout(text.as_bytes()).unwrap();
        assert_eq!(
            back_layout,
            vec![
                layout[0].clone(),
                layout[1].clone(),
                layout[3].clone(),
                layout[2].clone()
            ]
        );
        let (bs, bm) = crate::bvh::read(text.as_bytes()).unwrap();
        let (a, b) = (s.world_positions(&m, 0), bs.world_positions(&bm, 0));
        for (k, j) in s.joints().iter().enumerate() {
            let p = b[bs.find(&crate::names::bvh_name(&j.name)).unwrap()];
            assert!((p - a[k]).length() < 1e-5, "{}: {p} vs {}", j.name, a[k]);
        }
        // A layout that cannot hold a turn.
        layout[1] = vec![Channel::Rotation(0)];
        let e = write_with_channels(&mut Vec::new(), &s, &m, &BvhOptions::default(), &layout);
        assert!(matches!(e, Err(BvhError::Unsupported(t)) if t.contains("Left Thigh")));
    }

    #[test]
    fn rejects_gaps_and_empty_motions() {
        let s = skeleton();
        let mut m = Motion::rest(&s, 25.0, 3);
        let mut out = Vec::new();
        m.frame_indices.push(7);
        m.root_translation_m.push(Vec3::ZERO);
        m.rotations
            .extend(s.joints().iter().map(|j| j.rest_rotation));
        let err = write(&mut out, &s, &m, &BvhOptions::default()).unwrap_err();
        assert!(matches!(
            err,
            BvhError::NotContiguous {
                index: 3,
                next: 7,
                missing: 3,
                ..
            }
        ));
        assert!(err.to_string().contains("to_contiguous"));
        let empty = Motion::default();
        assert!(matches!(
            write(&mut out, &s, &empty, &BvhOptions::default()),
            Err(BvhError::NoFrames)
        ));
        let wrong = Motion::rest(
            &Skeleton::new(vec![Joint::new("a", None, Vec3::ZERO)]).unwrap(),
            25.0,
            0,
        );
        assert!(matches!(
            write(&mut out, &s, &wrong, &BvhOptions::default()),
            Err(BvhError::Motion(_))
        ));
    }
}
