//! The glTF writer.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use glam::{DMat4, DQuat, Quat};
use gltf_json as json;
use json::validation::{Checked, USize64};
use json::Index;
use serde_json::{json as value, Value};

use super::{GltfError, GltfOptions};
use crate::math::{bone_alignment, dquat, dvec3};
use crate::stick::StickMesh;
use crate::{Camera, Motion, Projection, Skeleton};

/// The samplers and channels of one animation sharing a time input: each `add` makes a LINEAR sampler for
/// `output` and the channel that drives `node`'s `path` with it.
pub(super) struct Channels {
    input: Index<json::Accessor>,
    pub(super) samplers: Vec<json::animation::Sampler>,
    pub(super) channels: Vec<json::animation::Channel>,
}

impl Channels {
    pub(super) fn new(input: Index<json::Accessor>) -> Self {
        Self {
            input,
            samplers: Vec::new(),
            channels: Vec::new(),
        }
    }

    pub(super) fn add(
        &mut self,
        output: Index<json::Accessor>,
        node: usize,
        path: json::animation::Property,
    ) {
        self.samplers.push(json::animation::Sampler {
            input: self.input,
            interpolation: Checked::Valid(json::animation::Interpolation::Linear),
            output,
            extensions: None,
            extras: Default::default(),
        });
        self.channels.push(json::animation::Channel {
            sampler: Index::new(self.samplers.len() as u32 - 1),
            target: json::animation::Target {
                node: Index::new(node as u32),
                path: Checked::Valid(path),
                extensions: None,
                extras: Default::default(),
            },
            extensions: None,
            extras: Default::default(),
        });
    }
}

/// Writes `motion` on `skeleton` (and the camera, if any) to `path` as glTF 2.0.
///
/// With `options.binary` the file is a `.glb`; otherwise it is `.gltf` JSON and the buffer
/// goes to a sibling file with the same stem and extension `.bin`, referenced by a relative
/// URI. See the [module docs](super) for the content.
///
/// # Errors
/// An invalid or empty motion, an invalid camera, a path extension that contradicts
/// `options.binary`, more than 65 535 joints, or an I/O error.
pub fn write(
    path: impl AsRef<Path>,
    skeleton: &Skeleton,
    motion: &Motion,
    camera: Option<&Camera>,
    options: &GltfOptions,
) -> Result<(), GltfError> {
    let path = path.as_ref();
    let bin_name = bin_name_for(path, options.binary)?;
    let (root, bin) = build(skeleton, motion, camera, options, bin_name.as_deref())?;
    save(path, &root, bin, bin_name.as_deref())
}

/// The `.bin` file name beside `path` (`None` for binary output), after checking that the extension agrees
/// with `binary`.
pub(super) fn bin_name_for(path: &Path, binary: bool) -> Result<Option<String>, GltfError> {
    let extension = path.extension().map(|e| e.to_ascii_lowercase());
    let mismatch = match extension.as_ref().and_then(|e| e.to_str()) {
        Some("glb") => !binary,
        Some("gltf") => binary,
        _ => false,
    };
    if mismatch {
        return Err(GltfError::Extension {
            path: path.to_path_buf(),
            binary,
        });
    }
    Ok((!binary).then(|| {
        let stem = path
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        format!("{stem}.bin")
    }))
}

/// Writes `root` and its single buffer `bin`: a `.glb` when `bin_name` is `None`, else `.gltf` JSON at
/// `path` and the buffer in `bin_name` beside it.
pub(super) fn save(
    path: &Path,
    root: &json::Root,
    bin: Vec<u8>,
    bin_name: Option<&str>,
) -> Result<(), GltfError> {
    let io = |source| GltfError::Io {
        path: path.to_path_buf(),
        source,
    };
    let document = |e: serde_json::Error| GltfError::Document(e.to_string());
    match bin_name {
        None => {
            let glb = gltf::binary::Glb {
                header: gltf::binary::Header {
                    magic: *b"glTF",
                    version: 2,
                    length: 0,
                },
                json: Cow::Owned(json::serialize::to_vec(root).map_err(document)?),
                bin: Some(Cow::Owned(bin)),
            };
            let bytes = glb
                .to_vec()
                .map_err(|e| GltfError::Document(e.to_string()))?;
            std::fs::write(path, bytes).map_err(io)?;
        }
        Some(name) => {
            let mut text = json::serialize::to_vec_pretty(root).map_err(document)?;
            text.push(b'\n');
            std::fs::write(path, text).map_err(io)?;
            let bin_path = path.with_file_name(name);
            std::fs::write(&bin_path, bin).map_err(|source| GltfError::Io {
                path: bin_path.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Collects buffer data and the objects that describe it.
pub(super) struct Builder {
    pub(super) root: json::Root,
    pub(super) bin: Vec<u8>,
}

/// One accessor's description.
struct Layout {
    component: json::accessor::ComponentType,
    kind: json::accessor::Type,
    target: Option<json::buffer::Target>,
    bounds: Option<(Value, Value)>,
}

impl Builder {
    fn accessor(&mut self, bytes: &[u8], count: usize, layout: Layout) -> Index<json::Accessor> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let view = self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: layout.target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        });
        let (min, max) = layout.bounds.unzip();
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Checked::Valid(json::accessor::GenericComponentType(layout.component)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(layout.kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    pub(super) fn floats(
        &mut self,
        values: &[f32],
        kind: json::accessor::Type,
        bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> Index<json::Accessor> {
        let width = match kind {
            json::accessor::Type::Scalar => 1,
            json::accessor::Type::Vec3 => 3,
            json::accessor::Type::Vec4 => 4,
            json::accessor::Type::Mat4 => 16,
            _ => unreachable!("only the types this writer uses"),
        };
        let bounds = bounds.then(|| {
            let mut lo = vec![f32::INFINITY; width];
            let mut hi = vec![f32::NEG_INFINITY; width];
            for chunk in values.chunks_exact(width) {
                for (k, &v) in chunk.iter().enumerate() {
                    lo[k] = lo[k].min(v);
                    hi[k] = hi[k].max(v);
                }
            }
            (value!(lo), value!(hi))
        });
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            values.len() / width,
            Layout {
                component: json::accessor::ComponentType::F32,
                kind,
                target,
                bounds,
            },
        )
    }
}

/// A JSON number that prints as the `f32`'s shortest form (0.37, not 0.3700000047683716).
fn f32_value(v: f32) -> Value {
    format!("{v}")
        .parse::<f64>()
        .map_or(Value::Null, |x| value!(x))
}

pub(super) fn quat_array(q: Quat) -> [f32; 4] {
    let q = q.normalize();
    [q.x, q.y, q.z, q.w]
}

pub(super) fn to_quat(q: DQuat) -> Quat {
    Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

pub(super) fn to_extras(v: &Value) -> Result<json::Extras, GltfError> {
    serde_json::value::to_raw_value(v)
        .map(Some)
        .map_err(|e| GltfError::Document(e.to_string()))
}

pub(super) fn build(
    skeleton: &Skeleton,
    motion: &Motion,
    camera: Option<&Camera>,
    options: &GltfOptions,
    bin_uri: Option<&str>,
) -> Result<(json::Root, Vec<u8>), GltfError> {
    motion.validate(skeleton.len())?;
    if motion.frame_count() == 0 {
        return Err(GltfError::NoFrames);
    }
    if skeleton.len() > usize::from(u16::MAX) {
        return Err(GltfError::TooManyJoints(skeleton.len()));
    }
    if let Some(c) = camera {
        c.validate()?;
    }
    let align = Alignment::new(skeleton, options);
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("gaitcap-exporters {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".to_string(),
                ..Default::default()
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };
    joint_nodes(&mut b, &align);
    let skin = skin(&mut b, &align);
    let mut scene_nodes = vec![Index::new(0)];
    if options.stick_figure {
        scene_nodes.extend(stick_figure(&mut b, skeleton, options, skin));
    }
    if let Some(camera) = camera {
        scene_nodes.push(camera_node(&mut b, camera)?);
    }
    animation(&mut b, &align, motion, options)?;
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: bin_uri.map(str::to_string),
        extensions: None,
        extras: Default::default(),
    });
    let scene = b.root.push(json::Scene {
        name: Some("gaitcap".to_string()),
        nodes: scene_nodes,
        extensions: None,
        extras: Default::default(),
    });
    b.root.scene = Some(scene);
    Ok((b.root, b.bin))
}

/// The joints' frames as written: with `align_bones`, each turned so that its bone runs along +Y.
struct Alignment<'a> {
    skeleton: &'a Skeleton,
    align: Vec<DQuat>,
}

impl<'a> Alignment<'a> {
    fn new(skeleton: &'a Skeleton, options: &GltfOptions) -> Self {
        let align: Vec<DQuat> = if options.align_bones {
            bone_alignment(skeleton).into_iter().map(dquat).collect()
        } else {
            vec![DQuat::IDENTITY; skeleton.len()]
        };
        Self { skeleton, align }
    }

    fn parent_align(&self, i: usize) -> DQuat {
        self.skeleton.joints()[i]
            .parent
            .map_or(DQuat::IDENTITY, |p| self.align[p])
    }

    /// Node-local rotation of joint i for a full local rotation q.
    fn node_rotation(&self, i: usize, q: Quat) -> DQuat {
        self.parent_align(i).inverse() * dquat(q).normalize() * self.align[i]
    }
}

/// Joint nodes: node i is joint i.
fn joint_nodes(b: &mut Builder, align: &Alignment<'_>) {
    let skeleton = align.skeleton;
    let joints = skeleton.joints();
    for (i, joint) in joints.iter().enumerate() {
        let children: Vec<Index<json::Node>> = skeleton
            .children(i)
            .into_iter()
            .map(|c| Index::new(c as u32))
            .collect();
        let translation = align.parent_align(i).inverse() * dvec3(joint.offset_m);
        b.root.push(json::Node {
            name: Some(joint.name.clone()),
            children: (!children.is_empty()).then_some(children),
            translation: Some([
                translation.x as f32,
                translation.y as f32,
                translation.z as f32,
            ]),
            rotation: Some(json::scene::UnitQuaternion(quat_array(to_quat(
                align.node_rotation(i, joint.rest_rotation),
            )))),
            ..Default::default()
        });
    }
}

/// The skin: inverse bind matrices of the (aligned) rest frames.
fn skin(b: &mut Builder, align: &Alignment<'_>) -> Index<json::Skin> {
    let joints = align.skeleton.joints();
    let mut world: Vec<DMat4> = Vec::with_capacity(joints.len());
    for joint in joints {
        let local =
            DMat4::from_rotation_translation(dquat(joint.rest_rotation), dvec3(joint.offset_m));
        let w = joint.parent.map_or(local, |p| world[p] * local);
        world.push(w);
    }
    let ibm: Vec<f32> = world
        .iter()
        .zip(&align.align)
        .flat_map(|(w, a)| {
            (*w * DMat4::from_quat(*a))
                .inverse()
                .to_cols_array()
                .map(|v| v as f32)
        })
        .collect();
    let ibm = b.floats(&ibm, json::accessor::Type::Mat4, false, None);
    b.root.push(json::Skin {
        inverse_bind_matrices: Some(ibm),
        joints: (0..joints.len() as u32).map(Index::new).collect(),
        name: Some("skeleton".to_string()),
        skeleton: Some(Index::new(0)),
        extensions: None,
        extras: Default::default(),
    })
}

/// The stick-figure mesh bound to the skin, as a scene node (none for a skeleton without bones).
fn stick_figure(
    b: &mut Builder,
    skeleton: &Skeleton,
    options: &GltfOptions,
    skin: Index<json::Skin>,
) -> Option<Index<json::Node>> {
    let mesh = StickMesh::build(skeleton, options.bone_radius_m);
    if mesh.positions.is_empty() {
        return None;
    }
    {
        let positions: Vec<f32> = mesh.positions.iter().flat_map(|p| p.to_array()).collect();
        let position = b.floats(
            &positions,
            json::accessor::Type::Vec3,
            true,
            Some(json::buffer::Target::ArrayBuffer),
        );
        let joint_bytes: Vec<u8> = mesh
            .joints
            .iter()
            .flat_map(|&j| [j, 0, 0, 0])
            .flat_map(u16::to_le_bytes)
            .collect();
        let joints_0 = b.accessor(
            &joint_bytes,
            mesh.joints.len(),
            Layout {
                component: json::accessor::ComponentType::U16,
                kind: json::accessor::Type::Vec4,
                target: Some(json::buffer::Target::ArrayBuffer),
                bounds: None,
            },
        );
        let weights: Vec<f32> = mesh
            .joints
            .iter()
            .flat_map(|_| [1.0, 0.0, 0.0, 0.0])
            .collect();
        let weights_0 = b.floats(
            &weights,
            json::accessor::Type::Vec4,
            false,
            Some(json::buffer::Target::ArrayBuffer),
        );
        let triangles = mesh.triangles();
        let index_bytes: Vec<u8> = triangles.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = b.accessor(
            &index_bytes,
            triangles.len(),
            Layout {
                component: json::accessor::ComponentType::U32,
                kind: json::accessor::Type::Scalar,
                target: Some(json::buffer::Target::ElementArrayBuffer),
                bounds: None,
            },
        );
        let attributes = BTreeMap::from([
            (Checked::Valid(json::mesh::Semantic::Positions), position),
            (Checked::Valid(json::mesh::Semantic::Joints(0)), joints_0),
            (Checked::Valid(json::mesh::Semantic::Weights(0)), weights_0),
        ]);
        let mesh = b.root.push(json::Mesh {
            name: Some("stick_figure".to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: None,
                mode: Checked::Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
            extensions: None,
            extras: Default::default(),
        });
        Some(b.root.push(json::Node {
            name: Some("stick_figure".to_string()),
            mesh: Some(mesh),
            skin: Some(skin),
            ..Default::default()
        }))
    }
}

/// The source camera as a scene node.
fn camera_node(b: &mut Builder, camera: &Camera) -> Result<Index<json::Node>, GltfError> {
    let (type_, orthographic, perspective) = match camera.projection {
        Projection::Orthographic { .. } => {
            let (xmag, ymag) = camera.ortho_half_extent_m().unwrap_or((1.0, 1.0));
            (
                json::camera::Type::Orthographic,
                Some(json::camera::Orthographic {
                    xmag: xmag as f32,
                    ymag: ymag as f32,
                    zfar: camera.zfar as f32,
                    znear: camera.znear as f32,
                    extensions: None,
                    extras: Default::default(),
                }),
                None,
            )
        }
        Projection::Pinhole { .. } => (
            json::camera::Type::Perspective,
            None,
            Some(json::camera::Perspective {
                aspect_ratio: Some(camera.image_width as f32 / camera.image_height as f32),
                yfov: camera.yfov_rad().unwrap_or(1.0) as f32,
                zfar: Some(camera.zfar as f32),
                znear: camera.znear as f32,
                extensions: None,
                extras: Default::default(),
            }),
        ),
    };
    let camera_json =
        serde_json::to_value(camera).map_err(|e| GltfError::Document(e.to_string()))?;
    let index = b.root.push(json::Camera {
        name: Some("source_camera".to_string()),
        orthographic,
        perspective,
        type_: Checked::Valid(type_),
        extensions: None,
        extras: to_extras(&value!({ "gaitcap": camera_json }))?,
    });
    let pose = camera.world_from_camera;
    Ok(b.root.push(json::Node {
        name: Some("source_camera".to_string()),
        camera: Some(index),
        translation: Some(pose.position.to_array()),
        rotation: Some(json::scene::UnitQuaternion(quat_array(pose.rotation))),
        ..Default::default()
    }))
}

/// The animation: one shared time input, the root's translation and every joint's rotation.
fn animation(
    b: &mut Builder,
    align: &Alignment<'_>,
    motion: &Motion,
    options: &GltfOptions,
) -> Result<(), GltfError> {
    let (skeleton, joints) = (align.skeleton, align.skeleton.joints());
    let frames = motion.frame_count();
    let times: Vec<f32> = (0..frames).map(|f| motion.time_s(f) as f32).collect();
    let input = b.floats(&times, json::accessor::Type::Scalar, true, None);
    let mut anim = Channels::new(input);
    let root_translation: Vec<f32> = motion
        .root_translation_m
        .iter()
        .flat_map(|t| (joints[0].offset_m + *t).to_array())
        .collect();
    let output = b.floats(&root_translation, json::accessor::Type::Vec3, false, None);
    anim.add(output, 0, json::animation::Property::Translation);
    for i in 0..joints.len() {
        let mut previous: Option<Quat> = None;
        let mut values = Vec::with_capacity(frames * 4);
        for f in 0..frames {
            let mut q = to_quat(align.node_rotation(i, motion.frame_rotations(f)[i]));
            // Keep consecutive keys in one hemisphere so that interpolation takes the short way.
            if previous.is_some_and(|p| p.dot(q) < 0.0) {
                q = -q;
            }
            previous = Some(q);
            values.extend(quat_array(q));
        }
        let output = b.floats(&values, json::accessor::Type::Vec4, false, None);
        anim.add(output, i, json::animation::Property::Rotation);
    }
    let metadata = animation_extras(skeleton, motion);
    b.root.push(json::Animation {
        name: Some(options.animation_name.clone()),
        channels: anim.channels,
        samplers: anim.samplers,
        extensions: None,
        extras: to_extras(&metadata)?,
    });

    Ok(())
}

/// The animation's `extras` (see the module docs).
pub(super) fn animation_extras(skeleton: &Skeleton, motion: &Motion) -> Value {
    let joints = skeleton.len();
    let confidence = motion.confidence.as_ref().map(|c| {
        c.chunks_exact(joints)
            .map(|frame| Value::Array(frame.iter().map(|&v| f32_value(v)).collect()))
            .collect::<Vec<_>>()
    });
    value!({
        "gaitcap": {
            "version": 1,
            "fps": motion.fps,
            "frame_indices": motion.frame_indices,
            "joints": skeleton.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
            "confidence": confidence,
            "events": motion.events,
            "extras": motion.extras,
        }
    })
}
