//! Replacing the animation of an existing glTF document (a user's rig with its own mesh, materials and skin),
//! keeping everything else.

use std::collections::HashMap;
use std::path::Path;

use glam::DMat4;
use gltf_json as json;
use json::validation::USize64;
use json::Index;

use super::read::{load_buffers, node_matrix, node_name, node_parents, parse_document};
use super::write::{
    animation_extras, bin_name_for, quat_array, save, to_extras, to_quat, Builder, Channels,
};
use super::{GltfError, GltfOptions};
use crate::{Motion, Skeleton};

/// Writes the glTF document `source` to `path` with its animations replaced by one animation of `motion`.
///
/// `skeleton` must be the one [`read`](super::read) returns for `source` (its joints are matched to the first
/// skin's joint nodes by name). Every node, mesh, material, skin (with its inverse bind matrices), camera and
/// extension is kept as it is; the existing animations are dropped. The new animation has a rotation channel
/// on every joint node and a translation channel on the root joint, keyed at `frame_index / fps` (LINEAR),
/// with the same `extras` as [`write`](super::write()). Node rotations are solved so that every joint's
/// *world* transform is the one [`Skeleton::world_transforms`] gives for `motion`, whatever non-joint nodes
/// or scales sit above the joints. All buffers are merged into one: the GLB chunk for `options.binary`, else
/// a `.bin` beside `path` (external images keep their URIs).
///
/// # Errors
/// An invalid or empty motion, a skeleton joint that the skin does not have, a path extension that
/// contradicts `options.binary`, an unreadable or invalid document, or an I/O error.
pub fn rewrite_animation(
    source: impl AsRef<Path>,
    path: impl AsRef<Path>,
    skeleton: &Skeleton,
    motion: &Motion,
    options: &GltfOptions,
) -> Result<(), GltfError> {
    let (source, path) = (source.as_ref(), path.as_ref());
    motion.validate(skeleton.len())?;
    if motion.frame_count() == 0 {
        return Err(GltfError::NoFrames);
    }
    let bin_name = bin_name_for(path, options.binary)?;
    let bytes = std::fs::read(source).map_err(|e| GltfError::Io {
        path: source.to_path_buf(),
        source: e,
    })?;
    let gltf::Gltf { document, blob } = parse_document(&bytes)?;
    let buffers = load_buffers(&document, blob, source)?;
    let parent_of = node_parents(&document)?;
    let skin = document.skins().next().ok_or_else(|| {
        GltfError::Import("the file has no skin; export the armature with its skin".into())
    })?;
    let mut node_of_joint = Vec::with_capacity(skeleton.len());
    for joint in skeleton.joints() {
        let node = skin
            .joints()
            .find(|n| node_name(n) == joint.name)
            .ok_or_else(|| {
                GltfError::Import(format!(
                    "the skin of {} has no joint named `{}`; the skeleton must be the one read from this file",
                    source.display(),
                    joint.name
                ))
            })?;
        node_of_joint.push(node.index());
    }
    let joint_of_node: HashMap<usize, usize> = node_of_joint
        .iter()
        .enumerate()
        .map(|(k, &n)| (n, k))
        .collect();
    let rest_local: Vec<DMat4> = document
        .nodes()
        .map(|n| node_matrix(n.transform().decomposed()))
        .collect();
    let node_count = rest_local.len();
    let depth = |mut n: usize| {
        let mut d = 0;
        while let Some(p) = parent_of[n] {
            d += 1;
            n = p;
        }
        d
    };
    let mut order: Vec<usize> = (0..node_count).collect();
    order.sort_by_key(|&n| depth(n));
    // World scale of every node at rest, kept while animating (joints are rotated, not rescaled).
    let mut rest_world = vec![DMat4::IDENTITY; node_count];
    for &n in &order {
        rest_world[n] = parent_of[n].map_or(DMat4::IDENTITY, |p| rest_world[p]) * rest_local[n];
    }
    let rest_world_scale: Vec<glam::DVec3> = rest_world
        .iter()
        .map(|m| m.to_scale_rotation_translation().0)
        .collect();

    let mut root = document.into_json();
    // One buffer for everything: the old buffers, 4-byte aligned, then the animation.
    let mut bin = Vec::new();
    let mut base = Vec::with_capacity(buffers.len());
    for (data, buffer) in buffers.iter().zip(&root.buffers) {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        base.push(bin.len() as u64);
        let length = usize::try_from(buffer.byte_length.0)
            .unwrap_or(usize::MAX)
            .min(data.len());
        bin.extend_from_slice(&data[..length]);
    }
    for view in &mut root.buffer_views {
        let b = view.buffer.value();
        let offset = view.byte_offset.map_or(0, |o| o.0) + base.get(b).copied().unwrap_or(0);
        view.byte_offset = Some(USize64(offset));
        view.buffer = Index::new(0);
    }
    root.buffers.clear();
    root.animations.clear();
    let mut b = Builder { root, bin };

    let frames = motion.frame_count();
    let joints = skeleton.len();
    let mut rotations: Vec<Vec<f32>> = vec![Vec::with_capacity(frames * 4); joints];
    let mut previous: Vec<Option<glam::Quat>> = vec![None; joints];
    let mut root_translation = Vec::with_capacity(frames * 3);
    let mut node_world = vec![DMat4::IDENTITY; node_count];
    for f in 0..frames {
        let world = skeleton.world_transforms(motion, f);
        for &n in &order {
            let parent_world = parent_of[n].map_or(DMat4::IDENTITY, |p| node_world[p]);
            let local = match joint_of_node.get(&n) {
                None => rest_local[n],
                Some(&k) => {
                    let (_, rotation, translation) = world[k].to_scale_rotation_translation();
                    let desired = DMat4::from_scale_rotation_translation(
                        rest_world_scale[n],
                        rotation.as_dquat(),
                        translation.as_dvec3(),
                    );
                    let (_, r, t) =
                        (parent_world.inverse() * desired).to_scale_rotation_translation();
                    let (rest_scale, _, rest_translation) =
                        rest_local[n].to_scale_rotation_translation();
                    let mut q = to_quat(r.normalize());
                    if previous[k].is_some_and(|p| p.dot(q) < 0.0) {
                        q = -q;
                    }
                    previous[k] = Some(q);
                    rotations[k].extend(quat_array(q));
                    let t = if k == 0 {
                        root_translation.extend([t.x as f32, t.y as f32, t.z as f32]);
                        t
                    } else {
                        rest_translation
                    };
                    DMat4::from_scale_rotation_translation(rest_scale, q.as_dquat(), t)
                }
            };
            node_world[n] = parent_world * local;
        }
    }

    let times: Vec<f32> = (0..frames).map(|f| motion.time_s(f) as f32).collect();
    let input = b.floats(&times, json::accessor::Type::Scalar, true, None);
    let mut anim = Channels::new(input);
    let output = b.floats(&root_translation, json::accessor::Type::Vec3, false, None);
    anim.add(
        output,
        node_of_joint[0],
        json::animation::Property::Translation,
    );
    for (k, values) in rotations.iter().enumerate() {
        let output = b.floats(values, json::accessor::Type::Vec4, false, None);
        anim.add(
            output,
            node_of_joint[k],
            json::animation::Property::Rotation,
        );
    }
    let extras = to_extras(&animation_extras(skeleton, motion))?;
    b.root.push(json::Animation {
        name: Some(options.animation_name.clone()),
        channels: anim.channels,
        samplers: anim.samplers,
        extensions: None,
        extras,
    });
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: bin_name.clone(),
        extensions: None,
        extras: Default::default(),
    });
    let Builder { root, bin } = b;
    save(path, &root, bin, bin_name.as_deref())
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;
    use crate::gltf::{read, write};
    use crate::Joint;

    fn leg() -> (Skeleton, Motion) {
        let skeleton = Skeleton::new(vec![
            Joint::new("hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("knee", Some(0), Vec3::new(0.1, -0.45, 0.0))
                .with_rest_rotation(Quat::from_rotation_x(0.3)),
            Joint::new("ankle", Some(1), Vec3::new(0.0, -0.45, 0.02)),
        ])
        .unwrap();
        let motion = Motion::rest(&skeleton, 25.0, 0);
        (skeleton, motion)
    }

    #[test]
    fn replaces_the_animation_and_keeps_the_mesh() {
        let dir = tempfile::tempdir().unwrap();
        let (skeleton, rest) = leg();
        for (binary, name) in [(true, "rig.glb"), (false, "rig.gltf")] {
            let rig = dir.path().join(name);
            let options = GltfOptions {
                binary,
                animation_name: "rest".into(),
                ..GltfOptions::default()
            };
            write(&rig, &skeleton, &rest, None, &options).unwrap();
            let imported = read(&rig).unwrap();
            let s = imported.skeleton;
            let n = s.len();
            let mut motion = Motion {
                fps: 30.0,
                frame_indices: vec![3, 4, 6],
                ..Motion::default()
            };
            for f in 0..3 {
                motion
                    .root_translation_m
                    .push(Vec3::new(0.1 * f as f32, 0.02, -0.01));
                for (i, j) in s.joints().iter().enumerate() {
                    let extra = Quat::from_rotation_z(0.2 * (f + i) as f32)
                        * Quat::from_rotation_y(0.1 * i as f32);
                    motion.rotations.push((j.rest_rotation * extra).normalize());
                }
            }
            motion.validate(n).unwrap();
            for out_binary in [true, false] {
                let out = dir.path().join(format!(
                    "out_{binary}_{out_binary}.{}",
                    if out_binary { "glb" } else { "gltf" }
                ));
                let opts = GltfOptions {
                    binary: out_binary,
                    ..GltfOptions::default()
                };
                rewrite_animation(&rig, &out, &s, &motion, &opts).unwrap();
                let back = read(&out).unwrap();
                assert_eq!(back.mesh, imported.mesh, "mesh kept");
                assert!(back.mesh.is_some());
                assert_eq!(back.motion.frame_indices, motion.frame_indices);
                for f in 0..3 {
                    let want = s.world_positions(&motion, f);
                    let got = back.skeleton.world_positions(&back.motion, f);
                    for (w, g) in want.iter().zip(&got) {
                        assert!((*w - *g).length() < 1e-5, "frame {f}: {w} vs {g}");
                    }
                }
            }
        }
    }

    #[test]
    fn unknown_joint_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let (skeleton, rest) = leg();
        let rig = dir.path().join("rig.glb");
        write(&rig, &skeleton, &rest, None, &GltfOptions::for_path(&rig)).unwrap();
        let other = Skeleton::new(vec![Joint::new("pelvis", None, Vec3::Y)]).unwrap();
        let motion = Motion::rest(&other, 25.0, 0);
        let out = dir.path().join("out.glb");
        let e = rewrite_animation(&rig, &out, &other, &motion, &GltfOptions::for_path(&out))
            .unwrap_err();
        assert!(e.to_string().contains("no joint named `pelvis`"), "{e}");
    }
}
