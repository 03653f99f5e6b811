//! The BVH writer.

use std::fmt::Write as _;
use std::io::Write;

use glam::DQuat;

use super::{BvhError, BvhOptions};
use crate::math::{dquat, dvec3, fixed, rest_world_rotations, EulerZxy};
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
    motion.validate(skeleton.len())?;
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
                    "ROOT {}\n{{\n\tOFFSET {}\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
                    names[i],
                    vec(dvec3(joints[i].offset_m))
                );
            }
            Some(p) => {
                let offset = rest_world[p] * dvec3(joints[i].offset_m);
                let _ = write!(
                    text,
                    "{pad}JOINT {}\n{pad}{{\n{pad}\tOFFSET {}\n{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation\n",
                    names[i],
                    vec(offset)
                );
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
    let mut previous: Vec<Option<EulerZxy>> = vec![None; joints.len()];
    let mut line = String::new();
    for f in 0..motion.frame_count() {
        line.clear();
        let root = dvec3(joints[0].offset_m + motion.root_translation_m[f]);
        line.push_str(&vec(root));
        let rotations = motion.frame_rotations(f);
        for &i in &order {
            let parent_world = joints[i].parent.map_or(DQuat::IDENTITY, |p| rest_world[p]);
            let local = dquat(rotations[i]).normalize();
            let rest = dquat(joints[i].rest_rotation);
            let bvh = parent_world * local * rest.inverse() * parent_world.inverse();
            let mut e = EulerZxy::from_quat(bvh);
            if let Some(prev) = previous[i] {
                e = e.nearest_to(prev);
            }
            previous[i] = Some(e);
            for angle in [e.z, e.x, e.y] {
                line.push(' ');
                line.push_str(&fixed(angle.to_degrees(), DECIMALS));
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
