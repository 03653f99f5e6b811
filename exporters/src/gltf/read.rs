//! The glTF rig reader: a skin's joint hierarchy, rest transforms and names, and the samples
//! of an animation, from `.gltf` (external, data-URI or GLB-embedded buffers) or `.glb`.

use std::collections::HashMap;
use std::path::Path;

use glam::{DMat4, DQuat, DVec3, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::{Interpolation, Property};
use serde_json::Value;

use super::GltfError;
use crate::{Camera, GaitEvent, Joint, Motion, Skeleton};

/// What [`read`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfImport {
    /// The first skin's joints, parents first (skin order otherwise kept), in metres, with the
    /// node rest transforms (scale removed, world rest positions kept).
    pub skeleton: Skeleton,
    /// The first animation sampled at the union of its key times (no frames without an
    /// animation). Frame indices and fps come from gaitcap's `extras` when present, otherwise
    /// `fps = 1 / (smallest key interval)` and `index = round(time · fps)`.
    pub motion: Motion,
    /// The mesh bound to the skin, if any.
    pub mesh: Option<MeshInfo>,
    /// The camera, when the file carries gaitcap's camera `extras`.
    pub camera: Option<Camera>,
}

/// Summary of a skinned mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshInfo {
    /// Mesh name.
    pub name: Option<String>,
    /// Vertices over all primitives.
    pub vertex_count: usize,
    /// Triangles over all triangle primitives.
    pub triangle_count: usize,
}

/// Frames per second assumed for a single-key animation from a foreign file.
const FALLBACK_FPS: f64 = 30.0;

/// Reads the first skin (and the first animation, if any) of a `.gltf` or `.glb` file.
///
/// Only the root joint's translation is taken from the animation; the other joints keep
/// their rest offsets (a [`Motion`] has fixed bone lengths). Scale channels are ignored.
/// Non-joint ancestors of the root (e.g. an armature node scaled by 0.01) are folded into the
/// root's rest transform, so positions come out in the file's world metres.
///
/// # Errors
/// [`GltfError::Io`] when a file cannot be read, [`GltfError::Document`] for invalid glTF,
/// [`GltfError::Import`] for a file without a skin, with several root joints, or with
/// out-of-range buffer data.
pub fn read(path: impl AsRef<Path>) -> Result<GltfImport, GltfError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| GltfError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    from_slice(&bytes, path)
}

/// Reads the bytes of a `.gltf` or `.glb` file as [`read`] does; `path` is where the file lives, for
/// external buffers (resolved beside it). Never panics on malformed input.
///
/// # Errors
/// As [`read`].
pub fn from_slice(bytes: &[u8], path: &Path) -> Result<GltfImport, GltfError> {
    let gltf::Gltf { document, blob } = parse_document(bytes)?;
    let buffers = load_buffers(&document, blob, path)?;
    let skin = document.skins().next().ok_or_else(|| {
        GltfError::Import("the file has no skin; export the armature with its skin".into())
    })?;

    let nodes: Vec<gltf::Node> = document.nodes().collect();
    let parent_of = node_parents(&document)?;
    let skin_nodes: Vec<usize> = skin.joints().map(|n| n.index()).collect();
    let is_joint: HashMap<usize, usize> = skin_nodes
        .iter()
        .enumerate()
        .map(|(k, &n)| (n, k))
        .collect();
    // Nearest ancestor that is also a joint.
    let joint_parent = |node: usize| -> Option<usize> {
        let mut current = parent_of[node];
        while let Some(p) = current {
            if is_joint.contains_key(&p) {
                return Some(p);
            }
            current = parent_of[p];
        }
        None
    };
    let roots: Vec<usize> = skin_nodes
        .iter()
        .copied()
        .filter(|&n| joint_parent(n).is_none())
        .collect();
    if roots.len() != 1 {
        let names: Vec<String> = roots.iter().map(|&n| node_name(&nodes[n])).collect();
        return Err(GltfError::Import(format!(
            "the skin has {} root joints ({}); a skeleton needs exactly one",
            roots.len(),
            names.join(", ")
        )));
    }
    // Parents first, otherwise in skin order.
    let mut order: Vec<usize> = Vec::with_capacity(skin_nodes.len());
    let mut placed: HashMap<usize, usize> = HashMap::new();
    while order.len() < skin_nodes.len() {
        let before = order.len();
        for &n in &skin_nodes {
            if placed.contains_key(&n) {
                continue;
            }
            if joint_parent(n).is_none_or(|p| placed.contains_key(&p)) {
                placed.insert(n, order.len());
                order.push(n);
            }
        }
        if order.len() == before {
            return Err(GltfError::Import("the skin's joints repeat a node".into()));
        }
    }

    let rest_local: Vec<DMat4> = nodes
        .iter()
        .map(|n| node_matrix(n.transform().decomposed()))
        .collect();
    let rest_world: Vec<(DQuat, DVec3)> = order
        .iter()
        .map(|&n| rigid(world_matrix(&parent_of, |k| rest_local[k], n)))
        .collect();
    let parent_index: Vec<Option<usize>> = order
        .iter()
        .map(|&n| joint_parent(n).map(|p| placed[&p]))
        .collect();
    let mut joints = Vec::with_capacity(order.len());
    for (k, &n) in order.iter().enumerate() {
        let (rotation, position) = rest_world[k];
        let (offset, rest) = match parent_index[k] {
            None => (position, rotation),
            Some(p) => {
                let (pr, pp) = rest_world[p];
                (pr.inverse() * (position - pp), pr.inverse() * rotation)
            }
        };
        joints.push(
            Joint::new(node_name(&nodes[n]), parent_index[k], vec3(offset))
                .with_rest_rotation(quat(rest)),
        );
    }
    let skeleton = Skeleton::new(joints)?;

    let motion = match document.animations().next() {
        None => Motion {
            fps: FALLBACK_FPS,
            ..Motion::default()
        },
        Some(animation) => read_motion(
            &animation,
            &buffers,
            &skeleton,
            &order,
            &rest_local,
            &parent_of,
        )?,
    };

    let mesh = nodes
        .iter()
        .find(|n| n.skin().is_some_and(|s| s.index() == skin.index()) && n.mesh().is_some())
        .and_then(|n| n.mesh())
        .map(|m| MeshInfo {
            name: m.name().map(str::to_string),
            vertex_count: m
                .primitives()
                .filter_map(|p| p.get(&gltf::Semantic::Positions))
                .map(|a| a.count())
                .sum(),
            triangle_count: m
                .primitives()
                .filter(|p| p.mode() == gltf::mesh::Mode::Triangles)
                .map(|p| {
                    p.indices().map_or_else(
                        || p.get(&gltf::Semantic::Positions).map_or(0, |a| a.count()),
                        |a| a.count(),
                    ) / 3
                })
                .sum(),
        });

    let camera = document.cameras().find_map(|c| {
        let extras = c.extras().as_ref()?;
        let v: Value = serde_json::from_str(extras.get()).ok()?;
        serde_json::from_value::<Camera>(v.get("gaitcap")?.clone()).ok()
    });

    Ok(GltfImport {
        skeleton,
        motion,
        mesh,
        camera,
    })
}

fn read_motion(
    animation: &gltf::Animation,
    buffers: &[Vec<u8>],
    skeleton: &Skeleton,
    order: &[usize],
    rest_local: &[DMat4],
    parent_of: &[Option<usize>],
) -> Result<Motion, GltfError> {
    struct Track {
        node: usize,
        property: Property,
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<f32>,
        width: usize,
    }
    let mut tracks = Vec::new();
    for channel in animation.channels() {
        let property = channel.target().property();
        let width = match property {
            Property::Translation | Property::Scale => 3,
            Property::Rotation => 4,
            Property::MorphTargetWeights => continue,
        };
        if property == Property::Scale {
            continue;
        }
        let sampler = channel.sampler();
        let times = read_floats(&sampler.input(), buffers, 1)?;
        let values = read_floats(&sampler.output(), buffers, width)?;
        let per_key = if sampler.interpolation() == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if values.len() != times.len() * width * per_key || times.is_empty() {
            return Err(GltfError::Import(format!(
                "animation channel on node {} has {} keys but {} output values",
                channel.target().node().index(),
                times.len(),
                values.len() / width
            )));
        }
        if times.windows(2).any(|w| w[1] <= w[0])
            || times[0] < 0.0
            || times.iter().any(|t| !t.is_finite())
        {
            return Err(GltfError::Import(
                "animation key times must be finite, non-negative and strictly increasing".into(),
            ));
        }
        tracks.push(Track {
            node: channel.target().node().index(),
            property,
            interpolation: sampler.interpolation(),
            times,
            values,
            width,
        });
    }
    let mut times: Vec<f32> = tracks
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-6);

    // Frame numbering: gaitcap's extras, or inferred from the key times.
    let extras: Option<Value> = animation
        .extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<Value>(raw.get()).ok())
        .and_then(|v| v.get("gaitcap").cloned());
    let ours = extras.as_ref().and_then(|g| {
        let fps = g.get("fps")?.as_f64()?;
        let indices: Vec<u32> = serde_json::from_value(g.get("frame_indices")?.clone()).ok()?;
        (indices.len() == times.len() && fps > 0.0).then_some((fps, indices))
    });
    let (fps, frame_indices) = match ours {
        Some(found) => found,
        None => {
            let min_dt = times
                .windows(2)
                .map(|w| f64::from(w[1] - w[0]))
                .fold(f64::INFINITY, f64::min);
            let fps = if min_dt.is_finite() {
                1.0 / min_dt
            } else {
                FALLBACK_FPS
            };
            let indices = times
                .iter()
                .map(|&t| (f64::from(t) * fps).round() as u32)
                .collect();
            (fps, indices)
        }
    };

    let mut motion = Motion {
        fps,
        frame_indices,
        ..Motion::default()
    };
    let root_offset = skeleton.joints()[0].offset_m;
    for &t in &times {
        let mut local: HashMap<usize, DMat4> = HashMap::new();
        for &n in order {
            let (mut translation, mut rotation, scale) = decompose(rest_local[n]);
            for track in tracks.iter().filter(|tr| tr.node == n) {
                let v = sample(
                    track.interpolation,
                    &track.times,
                    &track.values,
                    track.width,
                    t,
                );
                match track.property {
                    Property::Translation if n == order[0] => {
                        translation = DVec3::new(v[0], v[1], v[2])
                    }
                    Property::Rotation => {
                        rotation = DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
                    }
                    _ => {}
                }
            }
            local.insert(
                n,
                DMat4::from_scale_rotation_translation(scale, rotation, translation),
            );
        }
        let locals = |k: usize| local.get(&k).copied().unwrap_or(rest_local[k]);
        let world: Vec<(DQuat, DVec3)> = order
            .iter()
            .map(|&n| rigid(world_matrix(parent_of, locals, n)))
            .collect();
        for (k, joint) in skeleton.joints().iter().enumerate() {
            let rotation = match joint.parent {
                None => world[k].0,
                Some(p) => world[p].0.inverse() * world[k].0,
            };
            motion.rotations.push(quat(rotation));
        }
        motion
            .root_translation_m
            .push(vec3(world[0].1) - root_offset);
    }

    if let Some(g) = extras {
        let names: Option<Vec<String>> = g
            .get("joints")
            .and_then(|j| serde_json::from_value(j.clone()).ok());
        let confidence: Option<Vec<Vec<f32>>> = g
            .get("confidence")
            .and_then(|c| serde_json::from_value(c.clone()).ok());
        if let (Some(names), Some(confidence)) = (names, confidence) {
            let column: Option<Vec<usize>> = skeleton
                .joints()
                .iter()
                .map(|j| names.iter().position(|n| *n == j.name))
                .collect();
            if let Some(column) = column.filter(|_| confidence.len() == motion.frame_count()) {
                let flat: Option<Vec<f32>> = confidence
                    .iter()
                    .flat_map(|frame| column.iter().map(move |&c| frame.get(c).copied()))
                    .collect();
                motion.confidence = flat;
            }
        }
        motion.events = g
            .get("events")
            .and_then(|e| serde_json::from_value::<Vec<GaitEvent>>(e.clone()).ok())
            .unwrap_or_default();
        motion.extras = g.get("extras").cloned().unwrap_or(Value::Null);
    }
    motion.validate(skeleton.len())?;
    Ok(motion)
}

/// World matrix of `node` from the local matrices `locals` of it and its ancestors.
fn world_matrix(
    parent_of: &[Option<usize>],
    locals: impl Fn(usize) -> DMat4,
    node: usize,
) -> DMat4 {
    let mut m = locals(node);
    let mut current = parent_of[node];
    while let Some(p) = current {
        m = locals(p) * m;
        current = parent_of[p];
    }
    m
}

/// Value of a track at time `t` (clamped to the first/last key).
fn sample(
    interpolation: Interpolation,
    times: &[f32],
    values: &[f32],
    width: usize,
    t: f32,
) -> Vec<f64> {
    let cubic = interpolation == Interpolation::CubicSpline;
    // Key k's value (for cubic splines, the middle of the in-tangent, value, out-tangent triplet).
    let key = |k: usize, part: usize| -> Vec<f64> {
        let start = if cubic {
            (3 * k + part) * width
        } else {
            k * width
        };
        values[start..start + width]
            .iter()
            .map(|&v| f64::from(v))
            .collect()
    };
    let next = times.partition_point(|&k| k <= t);
    if next == 0 {
        return key(0, 1);
    }
    if next == times.len() {
        return key(times.len() - 1, 1);
    }
    let (k0, k1) = (next - 1, next);
    let dt = f64::from(times[k1] - times[k0]);
    let s = f64::from(t - times[k0]) / dt;
    if (t - times[k0]).abs() < 1e-7 || interpolation == Interpolation::Step {
        return key(k0, 1);
    }
    let (a, b) = (key(k0, 1), key(k1, 1));
    let mut out: Vec<f64> = match interpolation {
        Interpolation::CubicSpline => {
            let (out_tangent, in_tangent) = (key(k0, 2), key(k1, 0));
            let (s2, s3) = (s * s, s * s * s);
            (0..width)
                .map(|c| {
                    (2.0 * s3 - 3.0 * s2 + 1.0) * a[c]
                        + (s3 - 2.0 * s2 + s) * dt * out_tangent[c]
                        + (-2.0 * s3 + 3.0 * s2) * b[c]
                        + (s3 - s2) * dt * in_tangent[c]
                })
                .collect()
        }
        _ if width == 4 => {
            let qa = DQuat::from_xyzw(a[0], a[1], a[2], a[3]).normalize();
            let qb = DQuat::from_xyzw(b[0], b[1], b[2], b[3]).normalize();
            let q = qa.slerp(qb, s);
            vec![q.x, q.y, q.z, q.w]
        }
        _ => (0..width).map(|c| a[c] + (b[c] - a[c]) * s).collect(),
    };
    if width == 4 {
        let n = out.iter().map(|v| v * v).sum::<f64>().sqrt();
        if n > 0.0 {
            out.iter_mut().for_each(|v| *v /= n);
        }
    }
    out
}

/// Reads a float accessor (f32, or normalised integers) with `width` components per element,
/// checking every offset against the buffer first.
fn read_floats(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    width: usize,
) -> Result<Vec<f32>, GltfError> {
    let bad = |what: String| GltfError::Import(format!("accessor {}: {what}", accessor.index()));
    let expected = match width {
        1 => Dimensions::Scalar,
        3 => Dimensions::Vec3,
        4 => Dimensions::Vec4,
        _ => Dimensions::Mat4,
    };
    if accessor.dimensions() != expected {
        return Err(bad(format!(
            "expected {expected:?}, found {:?}",
            accessor.dimensions()
        )));
    }
    if accessor.sparse().is_some() {
        return Err(bad("sparse accessors are not supported here".into()));
    }
    let view = accessor
        .view()
        .ok_or_else(|| bad("has no buffer view".into()))?;
    let component = accessor.data_type().size();
    let element = component * width;
    let stride = view.stride().unwrap_or(element);
    let count = accessor.count();
    let data = buffers
        .get(view.buffer().index())
        .ok_or_else(|| bad("refers to a missing buffer".into()))?;
    let view_end = view
        .offset()
        .checked_add(view.length())
        .filter(|&e| e <= data.len());
    let needed = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|v| v.checked_add(element))
        .and_then(|v| v.checked_add(accessor.offset()));
    let (Some(view_end), Some(needed)) = (view_end, needed) else {
        return Err(bad("is empty or lies outside its buffer".into()));
    };
    if stride < element || needed > view.length() {
        return Err(bad("lies outside its buffer view".into()));
    }
    let bytes = &data[view.offset()..view_end];
    let normalized = accessor.normalized();
    let mut out = Vec::with_capacity(count * width);
    for e in 0..count {
        let start = accessor.offset() + e * stride;
        for c in 0..width {
            let at = start + c * component;
            let raw = &bytes[at..at + component];
            let v = match accessor.data_type() {
                DataType::F32 => f32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]),
                DataType::U8 if normalized => f32::from(raw[0]) / 255.0,
                DataType::I8 if normalized => (f32::from(raw[0] as i8) / 127.0).max(-1.0),
                DataType::U16 if normalized => {
                    f32::from(u16::from_le_bytes([raw[0], raw[1]])) / 65535.0
                }
                DataType::I16 if normalized => {
                    (f32::from(i16::from_le_bytes([raw[0], raw[1]])) / 32767.0).max(-1.0)
                }
                other => return Err(bad(format!("component type {other:?} is not a float"))),
            };
            out.push(v);
        }
    }
    Ok(out)
}

/// Buffer data: the GLB blob, data: URIs, or files next to `path`.
pub(super) fn load_buffers(
    document: &gltf::Document,
    blob: Option<Vec<u8>>,
    path: &Path,
) -> Result<Vec<Vec<u8>>, GltfError> {
    let mut blob = blob;
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob
                .take()
                .ok_or_else(|| GltfError::Import("the GLB has no BIN chunk for buffer 0".into()))?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, payload) = rest.split_once(";base64,").ok_or_else(|| {
                        GltfError::Import(format!(
                            "buffer {}: only base64 data URIs are supported",
                            buffer.index()
                        ))
                    })?;
                    base64_decode(payload).ok_or_else(|| {
                        GltfError::Import(format!("buffer {}: invalid base64 data", buffer.index()))
                    })?
                } else {
                    let file = path
                        .parent()
                        .unwrap_or(Path::new("."))
                        .join(percent_decode(uri));
                    std::fs::read(&file).map_err(|source| GltfError::Io { path: file, source })?
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(GltfError::Import(format!(
                "buffer {} has {} bytes, but byteLength is {}",
                buffer.index(),
                data.len(),
                buffer.length()
            )));
        }
        out.push(data);
    }
    Ok(out)
}

/// Parses and validates a glTF or GLB document without panicking on malformed input.
///
/// The `gltf` crate (1.4.1) panics on some invalid files: its validator indexes `accessors` with a mesh's
/// `POSITION` index unchecked, and it never looks at animation channel targets, so `Target::node` and
/// `Target::property` panic later. Those are checked here first; the crate's own validation follows.
/// Found by `tests/fuzz_readers.rs`; the inputs are kept in `tests/fuzz_regressions/gltf/`.
///
/// # Errors
/// [`GltfError::Document`] naming the first problem.
pub(super) fn parse_document(bytes: &[u8]) -> Result<gltf::Gltf, GltfError> {
    let bad = |e: String| GltfError::Document(e);
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| bad(e.to_string()))?;
    let json = document.into_json();
    let accessors = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &primitive.attributes {
                if index.value() >= accessors {
                    return Err(bad(format!(
                        "meshes[{m}].primitives[{p}].attributes.{semantic:?}: accessor {} does not exist ({accessors} accessors)",
                        index.value()
                    )));
                }
            }
        }
    }
    let nodes = json.nodes.len();
    for (a, animation) in json.animations.iter().enumerate() {
        for (c, channel) in animation.channels.iter().enumerate() {
            let at = format!("animations[{a}].channels[{c}].target");
            let node = channel.target.node.value();
            if node >= nodes {
                return Err(bad(format!(
                    "{at}.node: node {node} does not exist ({nodes} nodes)"
                )));
            }
            if matches!(
                channel.target.path,
                gltf::json::validation::Checked::Invalid
            ) {
                return Err(bad(format!(
                    "{at}.path: not one of translation, rotation, scale, weights"
                )));
            }
        }
    }
    let document = gltf::Document::from_json(json).map_err(|e| bad(e.to_string()))?;
    Ok(gltf::Gltf { document, blob })
}

/// The parent of every node; errors on a node with two parents or a cycle.
pub(super) fn node_parents(document: &gltf::Document) -> Result<Vec<Option<usize>>, GltfError> {
    let count = document.nodes().count();
    let mut parent = vec![None; count];
    for node in document.nodes() {
        for child in node.children() {
            if parent[child.index()].replace(node.index()).is_some()
                || child.index() == node.index()
            {
                return Err(GltfError::Import(format!(
                    "node {} has more than one parent",
                    child.index()
                )));
            }
        }
    }
    for start in 0..count {
        let mut current = parent[start];
        let mut steps = 0;
        while let Some(p) = current {
            steps += 1;
            if steps > count {
                return Err(GltfError::Import(format!(
                    "node {start} is part of a cycle"
                )));
            }
            current = parent[p];
        }
    }
    Ok(parent)
}

pub(super) fn node_name(node: &gltf::Node) -> String {
    node.name()
        .map_or_else(|| format!("joint_{}", node.index()), str::to_string)
}

pub(super) fn node_matrix((t, r, s): ([f32; 3], [f32; 4], [f32; 3])) -> DMat4 {
    let d = |v: [f32; 3]| DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
    let q = DQuat::from_xyzw(
        f64::from(r[0]),
        f64::from(r[1]),
        f64::from(r[2]),
        f64::from(r[3]),
    )
    .normalize();
    DMat4::from_scale_rotation_translation(d(s), q, d(t))
}

fn decompose(m: DMat4) -> (DVec3, DQuat, DVec3) {
    let (s, r, t) = m.to_scale_rotation_translation();
    (t, r, s)
}

/// Rotation (scale removed) and translation of a world matrix.
pub(super) fn rigid(m: DMat4) -> (DQuat, DVec3) {
    let (_, r, t) = m.to_scale_rotation_translation();
    (r.normalize(), t)
}

fn vec3(v: DVec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

fn quat(q: DQuat) -> Quat {
    Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (with or without padding); `None` on any other character.
fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let digits = text.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        if chunk.len() == 1 {
            return None;
        }
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k);
        }
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_percent_decoding() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64_decode("AAECAw==").unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(base64_decode("").unwrap(), Vec::<u8>::new());
        assert!(base64_decode("a").is_none());
        assert!(base64_decode("a*bc").is_none());
        assert_eq!(percent_decode("my%20walk.bin"), "my walk.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%zz"), "a%zz");
    }

    #[test]
    fn sampling() {
        let times = [0.0, 1.0, 3.0];
        let values = [0.0, 10.0, 30.0];
        let at = |i, t| sample(i, &times, &values, 1, t)[0];
        assert_eq!(at(Interpolation::Linear, -1.0), 0.0);
        assert!((at(Interpolation::Linear, 2.0) - 20.0).abs() < 1e-9);
        assert_eq!(at(Interpolation::Step, 2.9), 10.0);
        assert_eq!(at(Interpolation::Linear, 5.0), 30.0);
        // Cubic spline with zero tangents: eases between keys, hits the keys exactly.
        let cubic = [0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 30.0, 0.0];
        let c = |t| sample(Interpolation::CubicSpline, &times, &cubic, 1, t)[0];
        assert_eq!(c(1.0), 10.0);
        assert!((c(2.0) - 20.0).abs() < 1e-9);
        assert!((c(1.5) - 15.0).abs() > 0.1);
    }
}
