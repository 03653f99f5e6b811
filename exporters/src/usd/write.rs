//! The `.usda` writer.

use std::fmt::Write as _;
use std::io::Write;

use glam::{DMat4, DQuat, DVec3, Quat, Vec3};

use super::{UsdError, UsdOptions};
use crate::math::{bone_alignment, dquat, dvec3, short_f32, short_f64};
use crate::names::{sanitise_unique, usd_identifier};
use crate::stick::StickMesh;
use crate::{Camera, GaitEventKind, Motion, Projection, Side, Skeleton};

/// Width of the perspective filmback in tenths of a metre (36 mm).
const FILMBACK_WIDTH: f64 = 0.36;

/// Writes `motion` on `skeleton` (and the camera, if any) as a `.usda` layer (see the
/// [module docs](super)).
///
/// # Errors
/// An invalid or empty motion, an invalid camera, or an I/O error.
pub fn write(
    w: &mut impl Write,
    skeleton: &Skeleton,
    motion: &Motion,
    camera: Option<&Camera>,
    options: &UsdOptions,
) -> Result<(), UsdError> {
    motion.validate(skeleton.len())?;
    if motion.frame_count() == 0 {
        return Err(UsdError::NoFrames);
    }
    if let Some(c) = camera {
        c.validate()?;
    }
    let root = usd_identifier(&options.root_name);
    let local = Locals::new(skeleton, options);
    let mut s = String::new();
    layer_metadata(&mut s, motion, &root);
    skeleton_prim(&mut s, skeleton, &local, &root);
    time_samples(&mut s, motion, &local);
    s.push_str("        }\n    }\n");
    if options.stick_figure {
        stick_figure(&mut s, skeleton, options, &root);
    }
    if let Some(camera) = camera {
        camera_prim(&mut s, camera);
    }
    s.push_str("}\n");
    w.write_all(s.as_bytes())?;
    Ok(())
}

/// Joint-local transforms as written: with `align_bones`, each joint's frame turned so that its bone runs
/// along +Y.
struct Locals<'a> {
    skeleton: &'a Skeleton,
    align: Vec<DQuat>,
}

impl<'a> Locals<'a> {
    fn new(skeleton: &'a Skeleton, options: &UsdOptions) -> Self {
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

    fn translation(&self, i: usize) -> DVec3 {
        self.parent_align(i).inverse() * dvec3(self.skeleton.joints()[i].offset_m)
    }

    fn rotation(&self, i: usize, q: Quat) -> DQuat {
        self.parent_align(i).inverse() * dquat(q).normalize() * self.align[i]
    }
}

/// The layer's metadata (gait events, extras, frame indices, time codes) and the opening of the SkelRoot.
fn layer_metadata(s: &mut String, motion: &Motion, root: &str) {
    let first = motion.frame_indices[0];
    let last = motion.frame_indices[motion.frame_count() - 1];
    let fps = short_f64(motion.fps);
    let events = |kind: GaitEventKind, side: Side| {
        let mut frames: Vec<u32> = motion
            .events
            .iter()
            .filter(|e| e.kind == kind && e.side == side)
            .map(|e| e.frame_index)
            .collect();
        frames.sort_unstable();
        list(frames.iter().map(u32::to_string))
    };
    let extras = serde_json::to_string(&motion.extras).unwrap_or_else(|_| "null".into());
    let _ = write!(
        s,
        r#"#usda 1.0
(
    customLayerData = {{
        dictionary gaitcap = {{
            dictionary events = {{
                int[] heelStrikeLeft = {}
                int[] heelStrikeRight = {}
                int[] toeOffLeft = {}
                int[] toeOffRight = {}
            }}
            string extras = {}
            int[] frameIndices = {}
            int version = 1
        }}
    }}
    defaultPrim = "{root}"
    doc = "Written by gaitcap-exporters {}"
    endTimeCode = {last}
    framesPerSecond = {fps}
    metersPerUnit = 1
    startTimeCode = {first}
    timeCodesPerSecond = {fps}
    upAxis = "Y"
)

def SkelRoot "{root}"
{{
"#,
        events(GaitEventKind::HeelStrike, Side::Left),
        events(GaitEventKind::HeelStrike, Side::Right),
        events(GaitEventKind::ToeOff, Side::Left),
        events(GaitEventKind::ToeOff, Side::Right),
        quoted(&extras),
        list(motion.frame_indices.iter().map(u32::to_string)),
        env!("CARGO_PKG_VERSION"),
    );
}

/// The Skeleton prim (joint paths, bind and rest transforms) and the opening of its SkelAnimation.
fn skeleton_prim(s: &mut String, skeleton: &Skeleton, local: &Locals<'_>, root: &str) {
    let joints = skeleton.joints();
    let ids = sanitise_unique(joints.iter().map(|j| j.name.as_str()), usd_identifier);
    let mut paths: Vec<String> = Vec::with_capacity(joints.len());
    for (i, joint) in joints.iter().enumerate() {
        let path = match joint.parent {
            Some(p) => format!("{}/{}", paths[p], ids[i]),
            None => ids[i].clone(),
        };
        paths.push(path);
    }
    let joint_tokens = list(paths.iter().map(|p| quoted(p)));
    let mut rest_world: Vec<DMat4> = Vec::with_capacity(joints.len());
    let mut rest_local: Vec<DMat4> = Vec::with_capacity(joints.len());
    for (i, joint) in joints.iter().enumerate() {
        let local = DMat4::from_rotation_translation(
            local.rotation(i, joint.rest_rotation),
            local.translation(i),
        );
        let world = joint.parent.map_or(local, |p| rest_world[p] * local);
        rest_local.push(local);
        rest_world.push(world);
    }
    let _ = write!(
        s,
        r#"    def Skeleton "Skel" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        uniform matrix4d[] bindTransforms = {}
        uniform token[] jointNames = {}
        uniform token[] joints = {joint_tokens}
        uniform matrix4d[] restTransforms = {}
        rel skel:animationSource = </{root}/Skel/Anim>

        def SkelAnimation "Anim"
        {{
            uniform token[] joints = {joint_tokens}
"#,
        list(rest_world.iter().map(matrix)),
        list(joints.iter().map(|j| quoted(&j.name))),
        list(rest_local.iter().map(matrix)),
    );
}

/// The animation's time samples: translations, rotations, scales and per-joint confidence.
fn time_samples(s: &mut String, motion: &Motion, local: &Locals<'_>) {
    let n = local.skeleton.len();
    let mut translations = String::new();
    let mut rotations = String::new();
    let mut scales = String::new();
    let mut confidence = String::new();
    let mut previous: Vec<Option<Quat>> = vec![None; n];
    let unit_scales = list(std::iter::repeat_n("(1, 1, 1)".to_string(), n));
    for f in 0..motion.frame_count() {
        let index = motion.frame_indices[f];
        let t = (0..n).map(|i| {
            let mut v = local.translation(i);
            if i == 0 {
                v += dvec3(motion.root_translation_m[f]);
            }
            vec3(Vec3::new(v.x as f32, v.y as f32, v.z as f32))
        });
        let _ = writeln!(translations, "                {index}: {},", list(t));
        let frame = motion.frame_rotations(f);
        let q = (0..n).map(|i| {
            let r = local.rotation(i, frame[i]);
            let mut q = Quat::from_xyzw(r.x as f32, r.y as f32, r.z as f32, r.w as f32).normalize();
            if previous[i].is_some_and(|p| p.dot(q) < 0.0) {
                q = -q;
            }
            previous[i] = Some(q);
            format!(
                "({}, {}, {}, {})",
                short_f32(q.w),
                short_f32(q.x),
                short_f32(q.y),
                short_f32(q.z)
            )
        });
        let _ = writeln!(rotations, "                {index}: {},", list(q));
        let _ = writeln!(scales, "                {index}: {unit_scales},");
        if let Some(c) = motion.frame_confidence(f) {
            let _ = writeln!(
                confidence,
                "                {index}: {},",
                list(c.iter().map(|&v| short_f32(v)))
            );
        }
    }
    let _ = write!(
        s,
        "            float3[] translations.timeSamples = {{\n{translations}            }}\n            quatf[] rotations.timeSamples = {{\n{rotations}            }}\n            half3[] scales.timeSamples = {{\n{scales}            }}\n"
    );
    if motion.confidence.is_some() {
        let _ = write!(
            s,
            "            custom float[] gaitcap:confidence (\n                doc = \"Per-joint confidence in [0, 1], in the order of joints\"\n            )\n            custom float[] gaitcap:confidence.timeSamples = {{\n{confidence}            }}\n"
        );
    }
}

/// The stick-figure mesh bound to the skeleton.
fn stick_figure(s: &mut String, skeleton: &Skeleton, options: &UsdOptions, root: &str) {
    let mesh = StickMesh::build(skeleton, options.bone_radius_m);
    if !mesh.positions.is_empty() {
        let (lo, hi) = mesh.bounds();
        let _ = write!(
            s,
            r#"
    def Mesh "StickFigure" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        float3[] extent = [{}, {}]
        int[] faceVertexCounts = {}
        int[] faceVertexIndices = {}
        uniform token orientation = "rightHanded"
        point3f[] points = {}
        int[] primvars:skel:jointIndices = {} (
            elementSize = 1
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = {} (
            elementSize = 1
            interpolation = "vertex"
        )
        matrix4d primvars:skel:geomBindTransform = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
        rel skel:skeleton = </{root}/Skel>
        uniform token subdivisionScheme = "none"
    }}
"#,
            vec3(lo),
            vec3(hi),
            list(mesh.quads.iter().map(|_| "4".to_string())),
            list(mesh.quads.iter().flatten().map(u32::to_string)),
            list(mesh.positions.iter().map(|p| vec3(*p))),
            list(mesh.joints.iter().map(u16::to_string)),
            list(mesh.joints.iter().map(|_| "1".to_string())),
        );
    }
}

/// The source camera.
fn camera_prim(s: &mut String, camera: &Camera) {
    let (projection, h, v, focal) = match camera.projection {
        Projection::Orthographic { .. } => {
            let (hw, hh) = camera.ortho_half_extent_m().unwrap_or((1.0, 1.0));
            ("orthographic", 20.0 * hw, 20.0 * hh, None)
        }
        Projection::Pinhole { focal_px } => {
            let w = f64::from(camera.image_width);
            let aspect = f64::from(camera.image_height) / w;
            (
                "perspective",
                FILMBACK_WIDTH,
                FILMBACK_WIDTH * aspect,
                Some(focal_px * FILMBACK_WIDTH / w),
            )
        }
    };
    let pose = camera.world_from_camera;
    let q = pose.rotation.normalize();
    let json = serde_json::to_string(camera).unwrap_or_else(|_| "null".into());
    let _ = write!(
        s,
        r#"
    def Camera "SourceCamera" (
        customData = {{
            string gaitcap = {}
        }}
    )
    {{
        float2 clippingRange = ({}, {})
{}        float horizontalAperture = {}
        token projection = "{projection}"
        float verticalAperture = {}
        double3 xformOp:translate = {}
        quatf xformOp:orient = ({}, {}, {}, {})
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:orient"]
    }}
"#,
        quoted(&json),
        short_f32(camera.znear as f32),
        short_f32(camera.zfar as f32),
        focal.map_or(String::new(), |f| format!(
            "        float focalLength = {}\n",
            short_f32(f as f32)
        )),
        short_f32(h as f32),
        short_f32(v as f32),
        vec3(pose.position),
        short_f32(q.w),
        short_f32(q.x),
        short_f32(q.y),
        short_f32(q.z),
    );
}

fn list(items: impl Iterator<Item = String>) -> String {
    let items: Vec<String> = items.collect();
    format!("[{}]", items.join(", "))
}

fn vec3(v: Vec3) -> String {
    format!(
        "({}, {}, {})",
        short_f32(v.x),
        short_f32(v.y),
        short_f32(v.z)
    )
}

/// Row-major rows of a column-vector matrix's transpose, i.e. USD's row-vector layout: the 16
/// numbers in glam's column order.
fn matrix(m: &DMat4) -> String {
    let c = m.to_cols_array();
    let row = |r: usize| {
        format!(
            "({}, {}, {}, {})",
            short_f64(c[4 * r]),
            short_f64(c[4 * r + 1]),
            short_f64(c[4 * r + 2]),
            short_f64(c[4 * r + 3])
        )
    };
    format!("({}, {}, {}, {})", row(0), row(1), row(2), row(3))
}

/// A USD string literal.
fn quoted(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals() {
        assert_eq!(quoted(r#"{"a":"b\n"}"#), r#""{\"a\":\"b\\n\"}""#);
        let m = DMat4::from_translation(glam::DVec3::new(1.0, 2.5, -3.0));
        assert_eq!(
            matrix(&m),
            "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (1, 2.5, -3, 1))"
        );
        assert_eq!(vec3(Vec3::new(0.1, -0.0, 2.0)), "(0.1, 0, 2)");
    }
}
