//! Retargeting onto the sample rigs of `samples/rigs/` (Mixamo, Rigify, UE5 mannequin, SMPL, CMU), and the
//! generator of those rigs: `REGENERATE=1 cargo test --test retarget` rewrites them; otherwise the test checks
//! that the committed files are exactly what the generator makes.
//!
//! Measured on the normative fixture capture (90 frames, left to right): for every rig, every mapped bone's
//! world direction against ours before the foot pass (and feet, toes, trunk and arms after it), the slip of
//! the foot contact points while on the ground in stance, the stride against the source's times the root
//! scale, the lowest foot point, and what the written files read back as.

use std::path::{Path, PathBuf};

use gaitcap::body::Direction;
use gaitcap::exporters::bvh::{self, BvhOptions, BvhUnits};
use gaitcap::exporters::gltf::{self, GltfOptions};
use gaitcap::exporters::{Joint, Motion, Side, Skeleton};
use gaitcap::output::Overwrite;
use gaitcap::retarget::bone_map::{self, BoneMapError, MapFile, Preset};
use gaitcap::retarget::{self, RetargetError, RetargetOptions, RigSource, RigUnits};
use gaitcap::rig::{self, fixture::normative_capture, Rig, RigConfig};
use glam::{Mat3, Quat, Vec3};

fn samples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/rigs")
}

// ------------------------------------------------------------------------------------------------------
// The generator.

/// Local axes of the generated joints.
#[derive(Clone, Copy, PartialEq)]
enum Axes {
    /// Identity rest rotations (BVH, SMPL).
    World,
    /// Local +Y along the bone, local +Z towards the front (Blender, Mixamo glTF).
    YAlong,
    /// Local +X along the bone, local +Z towards the character's left (Unreal).
    XAlong,
}

/// Template rows: name, parent, world rest position, tip (see [`rows`]).
type Template = [(
    &'static str,
    Option<&'static str>,
    [f32; 3],
    Option<[f32; 3]>,
)];

/// One joint: name, parent, world rest position (metres, Y up, facing +Z, left side at +X).
struct Row {
    name: String,
    parent: Option<String>,
    position: Vec3,
    tip: Option<Vec3>,
}

/// Rows from templates: names and parents with `%` (Left/Right), `#` (L/R) or `$` (l/r) are emitted for
/// the left side as given and mirrored (x negated) for the right; others once. Centre rows first.
fn rows(template: &Template) -> Vec<Row> {
    let sided = |s: &str| s.contains(['%', '#', '$']);
    let fill = |s: &str, left: bool| {
        let (a, b, c) = if left {
            ("Left", "L", "l")
        } else {
            ("Right", "R", "r")
        };
        s.replace('%', a).replace('#', b).replace('$', c)
    };
    let mut out = Vec::new();
    for pass in 0..3 {
        for (name, parent, p, tip) in template {
            let is_sided = sided(name);
            if (pass == 0) == is_sided {
                continue;
            }
            let left = pass == 1;
            let m = |v: [f32; 3]| {
                if is_sided && !left {
                    Vec3::new(-v[0], v[1], v[2])
                } else {
                    Vec3::from(v)
                }
            };
            out.push(Row {
                name: fill(name, left),
                parent: parent.map(|q| fill(q, left)),
                position: m(*p),
                tip: tip.map(m),
            });
        }
    }
    out
}

fn frame(aim: Vec3, axes: Axes) -> Quat {
    if axes == Axes::World {
        return Quat::IDENTITY;
    }
    let aim = aim.normalize();
    let reference = |r: Vec3| {
        let r = r - aim * r.dot(aim);
        if r.length() > 0.2 {
            Some(r.normalize())
        } else {
            None
        }
    };
    match axes {
        Axes::World => Quat::IDENTITY,
        Axes::YAlong => {
            let z = reference(Vec3::Z).or_else(|| reference(Vec3::Y)).unwrap();
            let x = aim.cross(z);
            Quat::from_mat3(&Mat3::from_cols(x, aim, z)).normalize()
        }
        Axes::XAlong => {
            let z = reference(Vec3::X).or_else(|| reference(Vec3::Y)).unwrap();
            let y = z.cross(aim);
            Quat::from_mat3(&Mat3::from_cols(aim, y, z)).normalize()
        }
    }
}

/// A skeleton from world rest positions, with rest rotations for `axes` (each joint aimed at its first
/// child, a leaf at its tip).
fn skeleton(rows: &[Row], axes: Axes) -> Skeleton {
    let index = |n: &str| rows.iter().position(|r| r.name == n).unwrap();
    let world: Vec<Quat> = rows
        .iter()
        .map(|r| {
            let child = rows
                .iter()
                .find(|c| c.parent.as_deref() == Some(r.name.as_str()));
            let aim = match (child, r.tip) {
                (Some(c), _) => c.position - r.position,
                (None, Some(t)) => t - r.position,
                (None, None) => r.position - rows[index(r.parent.as_deref().unwrap())].position,
            };
            frame(aim, axes)
        })
        .collect();
    let joints = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let (offset, rest) = match &r.parent {
                None => (r.position, world[i]),
                Some(p) => {
                    let p = index(p);
                    (
                        world[p].inverse() * (r.position - rows[p].position),
                        (world[p].inverse() * world[i]).normalize(),
                    )
                }
            };
            let mut j = Joint::new(r.name.clone(), r.parent.as_deref().map(index), offset)
                .with_rest_rotation(rest);
            if let Some(t) = r.tip {
                j = j.with_tip(world[i].inverse() * (t - r.position));
            }
            j
        })
        .collect();
    Skeleton::new(joints).unwrap()
}

/// Mixamo: T-pose, 1.80 m, long legs (thigh 0.48, shin 0.44), `mixamorig:` names.
const MIXAMO: &Template = &[
    ("mixamorig:Hips", None, [0.0, 1.05, 0.0], None),
    (
        "mixamorig:Spine",
        Some("mixamorig:Hips"),
        [0.0, 1.15, 0.01],
        None,
    ),
    (
        "mixamorig:Spine1",
        Some("mixamorig:Spine"),
        [0.0, 1.27, 0.01],
        None,
    ),
    (
        "mixamorig:Spine2",
        Some("mixamorig:Spine1"),
        [0.0, 1.40, 0.0],
        None,
    ),
    (
        "mixamorig:Neck",
        Some("mixamorig:Spine2"),
        [0.0, 1.55, 0.0],
        None,
    ),
    (
        "mixamorig:Head",
        Some("mixamorig:Neck"),
        [0.0, 1.64, 0.02],
        None,
    ),
    (
        "mixamorig:HeadTop_End",
        Some("mixamorig:Head"),
        [0.0, 1.80, 0.02],
        Some([0.0, 1.85, 0.02]),
    ),
    (
        "mixamorig:%Shoulder",
        Some("mixamorig:Spine2"),
        [0.06, 1.49, 0.0],
        None,
    ),
    (
        "mixamorig:%Arm",
        Some("mixamorig:%Shoulder"),
        [0.18, 1.49, 0.0],
        None,
    ),
    (
        "mixamorig:%ForeArm",
        Some("mixamorig:%Arm"),
        [0.46, 1.49, 0.0],
        None,
    ),
    (
        "mixamorig:%Hand",
        Some("mixamorig:%ForeArm"),
        [0.72, 1.49, 0.0],
        Some([0.80, 1.49, 0.0]),
    ),
    (
        "mixamorig:%UpLeg",
        Some("mixamorig:Hips"),
        [0.09, 1.00, 0.0],
        None,
    ),
    (
        "mixamorig:%Leg",
        Some("mixamorig:%UpLeg"),
        [0.09, 0.52, 0.01],
        None,
    ),
    (
        "mixamorig:%Foot",
        Some("mixamorig:%Leg"),
        [0.09, 0.08, -0.01],
        None,
    ),
    (
        "mixamorig:%ToeBase",
        Some("mixamorig:%Foot"),
        [0.09, 0.02, 0.13],
        None,
    ),
    (
        "mixamorig:%Toe_End",
        Some("mixamorig:%ToeBase"),
        [0.09, 0.0, 0.21],
        Some([0.09, 0.0, 0.23]),
    ),
];

/// Blender Rigify human metarig: A-pose arms, 1.65 m, short thighs (0.40, shin 0.42), `heel.02` bones.
const RIGIFY: &Template = &[
    ("spine", None, [0.0, 0.93, 0.02], None),
    ("spine.001", Some("spine"), [0.0, 1.03, 0.0], None),
    ("spine.002", Some("spine.001"), [0.0, 1.13, -0.01], None),
    ("spine.003", Some("spine.002"), [0.0, 1.25, -0.01], None),
    ("spine.004", Some("spine.003"), [0.0, 1.42, 0.0], None),
    ("spine.005", Some("spine.004"), [0.0, 1.47, 0.01], None),
    (
        "spine.006",
        Some("spine.005"),
        [0.0, 1.53, 0.02],
        Some([0.0, 1.65, 0.02]),
    ),
    ("shoulder.#", Some("spine.003"), [0.02, 1.38, 0.02], None),
    ("upper_arm.#", Some("shoulder.#"), [0.17, 1.37, -0.01], None),
    ("forearm.#", Some("upper_arm.#"), [0.33, 1.17, -0.03], None),
    (
        "hand.#",
        Some("forearm.#"),
        [0.48, 0.98, 0.0],
        Some([0.53, 0.91, 0.01]),
    ),
    ("thigh.#", Some("spine"), [0.09, 0.90, 0.02], None),
    ("shin.#", Some("thigh.#"), [0.09, 0.50, 0.0], None),
    ("foot.#", Some("shin.#"), [0.09, 0.08, -0.03], None),
    (
        "toe.#",
        Some("foot.#"),
        [0.09, 0.0, 0.09],
        Some([0.09, 0.0, 0.15]),
    ),
    (
        "heel.02.#",
        Some("foot.#"),
        [0.06, 0.0, -0.06],
        Some([0.12, 0.0, -0.06]),
    ),
];

/// UE5 mannequin: A-pose arms, root at the floor, twist bones, 1.85 m, long legs (0.46, 0.43), X along bones.
const UE5: &Template = &[
    ("root", None, [0.0, 0.0, 0.0], None),
    ("pelvis", Some("root"), [0.0, 1.02, 0.0], None),
    ("spine_01", Some("pelvis"), [0.0, 1.07, 0.0], None),
    ("spine_02", Some("spine_01"), [0.0, 1.15, 0.0], None),
    ("spine_03", Some("spine_02"), [0.0, 1.25, 0.0], None),
    ("spine_04", Some("spine_03"), [0.0, 1.35, 0.0], None),
    ("spine_05", Some("spine_04"), [0.0, 1.47, 0.0], None),
    ("neck_01", Some("spine_05"), [0.0, 1.57, 0.0], None),
    ("neck_02", Some("neck_01"), [0.0, 1.62, 0.01], None),
    (
        "head",
        Some("neck_02"),
        [0.0, 1.68, 0.02],
        Some([0.0, 1.85, 0.02]),
    ),
    ("clavicle_$", Some("spine_05"), [0.03, 1.50, 0.02], None),
    ("upperarm_$", Some("clavicle_$"), [0.18, 1.48, 0.0], None),
    ("lowerarm_$", Some("upperarm_$"), [0.38, 1.28, 0.0], None),
    (
        "hand_$",
        Some("lowerarm_$"),
        [0.56, 1.10, 0.02],
        Some([0.62, 1.04, 0.02]),
    ),
    ("thigh_$", Some("pelvis"), [0.10, 0.98, 0.0], None),
    ("calf_$", Some("thigh_$"), [0.11, 0.52, 0.01], None),
    ("foot_$", Some("calf_$"), [0.12, 0.09, -0.02], None),
    (
        "ball_$",
        Some("foot_$"),
        [0.12, 0.02, 0.12],
        Some([0.12, 0.0, 0.19]),
    ),
    (
        "thigh_twist_01_$",
        Some("thigh_$"),
        [0.105, 0.75, 0.005],
        Some([0.11, 0.6, 0.01]),
    ),
    (
        "calf_twist_01_$",
        Some("calf_$"),
        [0.115, 0.30, -0.005],
        Some([0.12, 0.2, -0.01]),
    ),
];

/// CMU (cgspeed) BVH: T-pose, splayed legs through `LHipJoint`, 1.62 m.
const CMU: &Template = &[
    ("Hips", None, [0.0, 0.90, 0.0], None),
    ("LowerBack", Some("Hips"), [0.0, 0.90, 0.0], None),
    ("Spine", Some("LowerBack"), [0.0, 1.02, -0.01], None),
    ("Spine1", Some("Spine"), [0.0, 1.14, -0.01], None),
    ("Neck", Some("Spine1"), [0.0, 1.36, 0.0], None),
    ("Neck1", Some("Neck"), [0.0, 1.42, 0.01], None),
    (
        "Head",
        Some("Neck1"),
        [0.0, 1.48, 0.02],
        Some([0.0, 1.62, 0.02]),
    ),
    ("%Shoulder", Some("Spine1"), [0.0, 1.32, 0.0], None),
    ("%Arm", Some("%Shoulder"), [0.17, 1.34, 0.0], None),
    ("%ForeArm", Some("%Arm"), [0.45, 1.34, 0.0], None),
    (
        "%Hand",
        Some("%ForeArm"),
        [0.68, 1.34, 0.0],
        Some([0.76, 1.34, 0.0]),
    ),
    ("#HipJoint", Some("Hips"), [0.0, 0.90, 0.0], None),
    ("%UpLeg", Some("#HipJoint"), [0.08, 0.80, 0.03], None),
    ("%Leg", Some("%UpLeg"), [0.21, 0.40, 0.03], None),
    ("%Foot", Some("%Leg"), [0.33, 0.02, 0.03], None),
    (
        "%ToeBase",
        Some("%Foot"),
        [0.34, -0.01, 0.15],
        Some([0.34, -0.01, 0.21]),
    ),
];

/// SMPL's 24 joints in SMPL order (parents `[-1,0,0,0,1,2,3,4,5,6,7,8,9,9,9,12,13,14,16,17,18,19,20,21]`),
/// T-pose, 1.70 m, short splayed legs (0.38, 0.40).
fn smpl_rows() -> Vec<Row> {
    let names = [
        "Pelvis",
        "L_Hip",
        "R_Hip",
        "Spine1",
        "L_Knee",
        "R_Knee",
        "Spine2",
        "L_Ankle",
        "R_Ankle",
        "Spine3",
        "L_Foot",
        "R_Foot",
        "Neck",
        "L_Collar",
        "R_Collar",
        "Head",
        "L_Shoulder",
        "R_Shoulder",
        "L_Elbow",
        "R_Elbow",
        "L_Wrist",
        "R_Wrist",
        "L_Hand",
        "R_Hand",
    ];
    let parents: [i32; 24] = [
        -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21,
    ];
    // Left-side (and centre) positions; right = mirrored.
    let left: [[f32; 3]; 24] = [
        [0.0, 0.93, 0.0],
        [0.06, 0.84, 0.0],
        [0.06, 0.84, 0.0],
        [0.0, 1.04, -0.01],
        [0.10, 0.46, 0.0],
        [0.10, 0.46, 0.0],
        [0.0, 1.17, 0.0],
        [0.09, 0.06, -0.04],
        [0.09, 0.06, -0.04],
        [0.0, 1.22, 0.01],
        [0.11, 0.0, 0.08],
        [0.11, 0.0, 0.08],
        [0.0, 1.44, -0.01],
        [0.08, 1.36, -0.01],
        [0.08, 1.36, -0.01],
        [0.0, 1.52, 0.04],
        [0.18, 1.39, -0.02],
        [0.18, 1.39, -0.02],
        [0.44, 1.39, -0.03],
        [0.44, 1.39, -0.03],
        [0.69, 1.39, -0.02],
        [0.69, 1.39, -0.02],
        [0.77, 1.39, -0.02],
        [0.77, 1.39, -0.02],
    ];
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mut p = Vec3::from(left[i]);
            if n.starts_with("R_") {
                p.x = -p.x;
            }
            let tip = match *n {
                "Head" => Some(Vec3::new(0.0, 1.70, 0.02)),
                "L_Foot" | "R_Foot" => Some(p + Vec3::new(0.0, 0.0, 0.06)),
                "L_Hand" | "R_Hand" => Some(p + Vec3::new(p.x.signum() * 0.08, 0.0, 0.0)),
                _ => None,
            };
            Row {
                name: (*n).to_string(),
                parent: (parents[i] >= 0).then(|| names[parents[i] as usize].to_string()),
                position: p,
                tip,
            }
        })
        .collect()
}

/// Metres per CMU ASF unit (1/0.45 inch).
const CMU_UNIT_M: f32 = 0.0254 / 0.45;

/// The CMU rig as BVH text in ASF units with cgspeed's `Zrotation Yrotation Xrotation` channel order, one
/// rest frame.
fn cmu_bvh(s: &Skeleton) -> String {
    use std::fmt::Write as _;
    let u = |v: Vec3| {
        let v = v / CMU_UNIT_M;
        format!("{:.5} {:.5} {:.5}", v.x, v.y, v.z)
    };
    let mut text = String::from("HIERARCHY\n");
    fn joint(s: &Skeleton, i: usize, depth: usize, text: &mut String, u: &dyn Fn(Vec3) -> String) {
        let pad = "  ".repeat(depth);
        let j = &s.joints()[i];
        if j.parent.is_none() {
            let _ = writeln!(text, "ROOT {}\n{{\n  OFFSET {}\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation", j.name, u(j.offset_m));
        } else {
            let _ = writeln!(text, "{pad}JOINT {}\n{pad}{{\n{pad}  OFFSET {}\n{pad}  CHANNELS 3 Zrotation Yrotation Xrotation", j.name, u(j.offset_m));
        }
        let children = s.children(i);
        if children.is_empty() {
            let _ = writeln!(
                text,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {}\n{pad}  }}",
                u(s.tip(i))
            );
        }
        for c in children {
            joint(s, c, depth + 1, text, u);
        }
        let _ = writeln!(text, "{pad}}}");
    }
    joint(s, 0, 0, &mut text, &u);
    let channels: usize = 6 + 3 * (s.len() - 1);
    let mut values = vec!["0.00000".to_string(); channels];
    let root = u(s.joints()[0].offset_m);
    for (k, v) in root.split(' ').enumerate() {
        values[k] = v.to_string();
    }
    let _ = write!(
        text,
        "MOTION\nFrames: 1\nFrame Time: 0.0333333\n{}\n",
        values.join(" ")
    );
    text
}

fn glb_rig(path: &Path, s: &Skeleton, mesh: bool) {
    let rest = Motion::rest(s, 30.0, 0);
    let options = GltfOptions {
        binary: path.extension().is_some_and(|e| e == "glb"),
        stick_figure: mesh,
        bone_radius_m: 0.02,
        align_bones: false,
        animation_name: "rest".into(),
    };
    gltf::write(path, s, &rest, None, &options).unwrap();
}

/// Writes every sample rig into `dir`; returns the files.
fn generate(dir: &Path) -> Vec<PathBuf> {
    std::fs::create_dir_all(dir).unwrap();
    let mixamo_world = skeleton(&rows(MIXAMO), Axes::World);
    let mut bvh_text = Vec::new();
    bvh::write(
        &mut bvh_text,
        &mixamo_world,
        &Motion::rest(&mixamo_world, 30.0, 0),
        &BvhOptions {
            units: BvhUnits::Centimetres,
        },
    )
    .unwrap();
    std::fs::write(dir.join("mixamo.bvh"), bvh_text).unwrap();
    glb_rig(
        &dir.join("mixamo.glb"),
        &skeleton(&rows(MIXAMO), Axes::YAlong),
        true,
    );
    glb_rig(
        &dir.join("rigify.gltf"),
        &skeleton(&rows(RIGIFY), Axes::YAlong),
        false,
    );
    glb_rig(
        &dir.join("ue5_mannequin.glb"),
        &skeleton(&rows(UE5), Axes::XAlong),
        true,
    );
    glb_rig(
        &dir.join("smpl.glb"),
        &skeleton(&smpl_rows(), Axes::World),
        false,
    );
    std::fs::write(
        dir.join("cmu.bvh"),
        cmu_bvh(&skeleton(&rows(CMU), Axes::World)),
    )
    .unwrap();
    [
        "mixamo.bvh",
        "mixamo.glb",
        "rigify.gltf",
        "rigify.bin",
        "ue5_mannequin.glb",
        "smpl.glb",
        "cmu.bvh",
    ]
    .iter()
    .map(|n| dir.join(n))
    .collect()
}

#[test]
fn sample_rigs_are_what_the_generator_makes() {
    if std::env::var_os("REGENERATE").is_some_and(|v| v == "1") {
        generate(&samples());
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    for made in generate(tmp.path()) {
        let name = made.file_name().unwrap();
        let committed = samples().join(name);
        let a = std::fs::read(&made).unwrap();
        let b = std::fs::read(&committed).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; run `REGENERATE=1 cargo test --test retarget`",
                committed.display()
            )
        });
        assert!(
            a == b,
            "{} differs from what the generator makes; run `REGENERATE=1 cargo test --test retarget`",
            committed.display()
        );
    }
}

// ------------------------------------------------------------------------------------------------------
// Retargeting.

fn source() -> Rig {
    rig::build(
        &normative_capture(Direction::LeftToRight, 90, &[]),
        &RigConfig::default(),
    )
    .unwrap()
}

/// (file, preset auto-detection must pick, has a mesh)
const RIGS: [(&str, Preset, bool); 6] = [
    ("mixamo.bvh", Preset::Mixamo, false),
    ("mixamo.glb", Preset::Mixamo, true),
    ("rigify.gltf", Preset::Rigify, false),
    ("ue5_mannequin.glb", Preset::Ue5, true),
    ("smpl.glb", Preset::Smpl, false),
    ("cmu.bvh", Preset::Cmu, false),
];

struct Numbers {
    fk_dir: f32,
    ik_dir_legs: f32,
    other_dir: f32,
    slide_cm: f32,
    stride_err_pct: f32,
    root_speed_mps: f32,
    root_accel_ratio: f32,
    min_foot_mm: f32,
}

/// Largest relative difference, in percent, between the rig's stride and the source's times the root
/// scale: per foot, the ankle's travel from one footfall to the next (the first frame of each planted phase:
/// a capture's heel-strike event can come before the heel is down), on the rig and on our rig with the
/// root placed from its feet.
fn stride_error(src: &Rig, r: &retarget::Retargeted) -> f32 {
    let mut worst = 0.0f32;
    for (li, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        // Footfalls of the stances (by gait event) where both rigs plant the foot.
        let planted = |phases: &[retarget::Stance], s: &retarget::Stance| {
            phases
                .iter()
                .find(|p| p.side == side && s.first <= p.first && p.first <= s.last)
                .map(|p| p.first)
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for s in r.stances.iter().filter(|s| s.side == side && s.first > 0) {
            if let (Some(x), Some(y)) = (planted(&r.source_contacts, s), planted(&r.contacts, s)) {
                a.push(x);
                b.push(y);
            }
        }
        let name = ["foot_l", "foot_r"][li];
        let ankle_src = |f: usize| {
            let p = src.skeleton.world_positions(&src.motion, f);
            p[src.skeleton.find(name).unwrap()] - p[0] + r.source_root_m[f]
        };
        let ankle_tgt = |f: usize| r.aligned_world(&r.motion, f)[r.legs[li].foot].1;
        assert!(a.len() >= 2, "{side:?}: footfalls {a:?} {b:?}");
        for (wa, wb) in a.windows(2).zip(b.windows(2)) {
            let s = (ankle_src(wa[1]) - ankle_src(wa[0])).x;
            let t = (ankle_tgt(wb[1]) - ankle_tgt(wb[0])).x;
            worst = worst.max((t / (r.scale * s) - 1.0).abs());
        }
    }
    100.0 * worst
}

/// How the rig's pelvis moves against the source's (its root placed from its feet) times the root scale:
/// the largest difference of velocity (m/s) and the ratio of the peak accelerations (no root jumps).
fn root_jumps(r: &retarget::Retargeted) -> (f32, f32) {
    let pelvis = r.bones.iter().find(|b| b.name == "pelvis").unwrap().target;
    let fps = r.motion.fps as f32;
    let tgt: Vec<Vec3> = (0..r.motion.frame_count())
        .map(|f| r.aligned_world(&r.motion, f)[pelvis].1)
        .collect();
    let src: Vec<Vec3> = r.source_root_m.iter().map(|p| *p * r.scale).collect();
    let velocity =
        |p: &[Vec3]| -> Vec<Vec3> { p.windows(2).map(|w| (w[1] - w[0]) * fps).collect() };
    let (vt, vs) = (velocity(&tgt), velocity(&src));
    let speed = vt
        .iter()
        .zip(&vs)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f32::max);
    let peak = |v: &[Vec3]| {
        v.windows(2)
            .map(|w| ((w[1] - w[0]) * fps).length())
            .fold(0.0, f32::max)
    };
    (speed, peak(&vt) / peak(&vs))
}

fn check_rig(src: &Rig, file: &str, preset: Preset, mesh: bool) -> Numbers {
    let path = samples().join(file);
    let rig = retarget::load_rig(&path, RigUnits::Auto).unwrap();
    if let RigSource::Gltf { mesh: m } = &rig.source {
        assert_eq!(m.is_some(), mesh, "{file}: mesh");
    }
    if file == "cmu.bvh" {
        assert!(
            matches!(rig.source, RigSource::Bvh { metres_per_unit, .. } if (metres_per_unit - f64::from(CMU_UNIT_M)).abs() < 1e-6),
            "CMU units detected"
        );
    }
    let map = bone_map::resolve(&rig.skeleton, None, None).unwrap();
    assert_eq!(map.origin, format!("auto: {preset}"), "{file}");
    assert_eq!(map.pairs.len(), 21, "{file}: every joint of ours mapped");
    let r = retarget::retarget(src, &rig.skeleton, &map, &RetargetOptions::default()).unwrap();
    let ik_bones = ["thigh_l", "shin_l", "thigh_r", "shin_r"];
    let fk = r.direction_errors(src, &r.fk_motion);
    let last = r.direction_errors(src, &r.motion);
    let fk_dir = fk.iter().map(|e| e.1).fold(0.0, f32::max);
    let other_dir = last
        .iter()
        .filter(|e| !ik_bones.contains(&e.0))
        .map(|e| e.1)
        .fold(0.0, f32::max);
    let ik_dir_legs = last
        .iter()
        .filter(|e| ik_bones.contains(&e.0))
        .map(|e| e.1)
        .fold(0.0, f32::max);
    let slides = r.stance_slides(&r.motion, 0.002);
    assert!(slides.len() >= 4, "{file}: stances {slides:?}");
    let slide = slides.iter().map(|s| s.1).fold(0.0, f32::max);
    let min_foot = r.min_foot_height(&r.motion);
    let root_speed = root_jumps(&r);
    let n = Numbers {
        fk_dir,
        ik_dir_legs,
        other_dir,
        slide_cm: 100.0 * slide,
        stride_err_pct: stride_error(src, &r),
        root_speed_mps: root_speed.0,
        root_accel_ratio: root_speed.1,
        min_foot_mm: 1000.0 * min_foot,
    };
    eprintln!(
        "{file:>18}: scale {:.3}, direction error before IK {:.3} deg, after IK thigh/shin {:.2} deg, feet/toes/trunk/arms {:.3} deg; stance slide {:.3} cm; stride error {:.2} %; lowest foot point {:+.2} mm; unreachable goals {}",
        r.scale, n.fk_dir, n.ik_dir_legs, n.other_dir, n.slide_cm, n.stride_err_pct, n.min_foot_mm, r.report.unreachable
    );
    eprintln!(
        "{:>18}  pelvis velocity vs the source's x scale: max difference {:.3} m/s, peak acceleration x{:.2}; stride correction x{:.4}, root lift after IK {:.1} mm",
        "", n.root_speed_mps, n.root_accel_ratio, r.report.stride_correction, 1000.0 * r.report.ik_lift_m
    );
    eprintln!(
        "{:>18}  capture's own stance slip {:.1} cm, root progression x{:.3}, pelvis drop {:.1} mm, IK residual {:.2} mm",
        "",
        100.0 * r.report.source_slip_m,
        r.report.root_progression_ratio,
        1000.0 * r.report.pelvis_drop_m,
        1000.0 * r.report.ik_residual_m
    );
    assert!(n.fk_dir < 2.0, "{file}: FK directions {fk:?}");
    assert!(n.other_dir < 2.0, "{file}: after IK {last:?}");
    assert!(n.slide_cm <= 1.0, "{file}: slides {slides:?}");
    assert!(n.stride_err_pct < 2.0, "{file}: stride");
    assert!(n.min_foot_mm >= -1.0, "{file}: foot below ground");
    assert!(
        r.report.ik_residual_m < 1e-3,
        "{file}: IK misses by {} m",
        r.report.ik_residual_m
    );
    assert!(
        n.ik_dir_legs < 2.0,
        "{file}: IK changes thigh/shin by {:?}",
        last
    );
    assert!(
        n.root_speed_mps < 1.25 && n.root_accel_ratio < 1.25,
        "{file}: root velocity off the source's by {} m/s, acceleration x{}",
        n.root_speed_mps,
        n.root_accel_ratio
    );

    // Written files read back with the rig's names and the same joint positions.
    let tmp = tempfile::tempdir().unwrap();
    for ext in ["bvh", "glb", "gltf", "usda"] {
        let out = tmp.path().join(format!("out.{ext}"));
        retarget::write_output(&out, &rig, &r, Overwrite::Refuse).unwrap();
        let (skeleton, motion) = match ext {
            "bvh" => {
                let (s, m) = bvh::read_with(
                    std::fs::File::open(&out).unwrap(),
                    &BvhOptions {
                        units: BvhUnits::Metres,
                    },
                )
                .unwrap();
                let k = match &rig.source {
                    RigSource::Bvh {
                        metres_per_unit,
                        channels,
                    } => {
                        // The rig's own channels, joint by joint, in its order.
                        let text = std::fs::read_to_string(&out).unwrap();
                        let layout = bvh::read_layout(text.as_bytes()).unwrap();
                        assert_eq!(&layout, channels, "{file}: BVH channel layout");
                        if file == "cmu.bvh" {
                            assert_eq!(
                                text.matches("CHANNELS 3 Zrotation Yrotation Xrotation")
                                    .count(),
                                s.len() - 1
                            );
                            assert!(text.contains("CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"));
                        }
                        *metres_per_unit as f32
                    }
                    RigSource::Gltf { .. } => 0.01,
                };
                let joints = s
                    .joints()
                    .iter()
                    .map(|j| Joint {
                        offset_m: j.offset_m * k,
                        ..j.clone()
                    })
                    .collect();
                let mut m = m;
                for t in &mut m.root_translation_m {
                    *t *= k;
                }
                (Skeleton::new(joints).unwrap(), m)
            }
            "glb" | "gltf" => {
                let import = gltf::read(&out).unwrap();
                if mesh {
                    assert_eq!(
                        import.mesh,
                        match &rig.source {
                            RigSource::Gltf { mesh } => mesh.clone(),
                            RigSource::Bvh { .. } => None,
                        },
                        "{file}: the rig's mesh is kept"
                    );
                }
                (import.skeleton, import.motion)
            }
            _ => {
                let text = std::fs::read_to_string(&out).unwrap();
                for j in rig.skeleton.joints() {
                    let id: String = j
                        .name
                        .chars()
                        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                        .collect();
                    assert!(text.contains(&id), "{file}: {id} in the USD");
                }
                continue;
            }
        };
        // Same bones (BVH writes them depth first, so compare by name), same positions.
        let mut names: Vec<&str> = skeleton.joints().iter().map(|j| j.name.as_str()).collect();
        let mut want: Vec<&str> = rig
            .skeleton
            .joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        names.sort_unstable();
        want.sort_unstable();
        assert_eq!(names, want, "{file} -> {ext}: names");
        assert_eq!(
            motion.frame_count(),
            r.motion.frame_count(),
            "{file} -> {ext}"
        );
        for f in (0..motion.frame_count()).step_by(7) {
            let a = skeleton.world_positions(&motion, f);
            let b = r.skeleton.world_positions(&r.motion, f);
            for (k, j) in r.skeleton.joints().iter().enumerate() {
                let p = a[skeleton.find(&j.name).unwrap()];
                assert!(
                    (p - b[k]).length() < 1e-3,
                    "{file} -> {ext}: frame {f} joint {} {p} vs {}",
                    j.name,
                    b[k]
                );
            }
        }
    }
    n
}

#[test]
fn every_sample_rig_follows_the_capture() {
    let src = source();
    for (file, preset, mesh) in RIGS {
        check_rig(&src, file, preset, mesh);
    }
}

#[test]
fn hierarchy_finds_legs_without_known_names() {
    let rows: Vec<Row> = rows(MIXAMO)
        .into_iter()
        .enumerate()
        .map(|(i, r)| Row {
            name: format!("bone{i:02}"),
            parent: r.parent.map(|p| {
                let k = crate::rows(MIXAMO)
                    .iter()
                    .position(|q| q.name == p)
                    .unwrap();
                format!("bone{k:02}")
            }),
            ..r
        })
        .collect();
    let s = skeleton(&rows, Axes::YAlong);
    let named = skeleton(&crate::rows(MIXAMO), Axes::YAlong);
    let map = bone_map::resolve(&s, None, None).unwrap();
    assert!(map.origin.ends_with("+ hierarchy"), "{}", map.origin);
    let by_name = bone_map::resolve(&named, Some(Preset::Mixamo), None).unwrap();
    for j in [
        "pelvis", "thigh_l", "shin_l", "foot_l", "toe_l", "thigh_r", "shin_r", "foot_r",
    ] {
        assert_eq!(map.target_of(j), by_name.target_of(j), "{j}");
    }
    let r = retarget::retarget(&source(), &s, &map, &RetargetOptions::default()).unwrap();
    assert!(r.report.stance_slide_m <= 0.01);
}

#[test]
fn map_file_overrides_and_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = retarget::load_rig(&samples().join("ue5_mannequin.glb"), RigUnits::Auto).unwrap();
    // A map that only names the root: the legs are missing, the error lists them and the rig's bones.
    let only_root = tmp.path().join("root_only.toml");
    std::fs::write(&only_root, "[bones]\npelvis = \"pelvis\"\n").unwrap();
    let file = MapFile::read(&only_root).unwrap();
    let e = bone_map::resolve(&rig.skeleton, None, Some(&file)).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, BoneMapError::MissingRequired { .. }), "{text}");
    assert!(
        text.contains("thigh_l, shin_l, foot_l, thigh_r, shin_r, foot_r")
            && text.contains("pelvis = pelvis")
            && text.contains("calf_l"),
        "{text}"
    );
    // A preset that does not fit the rig.
    let e = bone_map::resolve(&rig.skeleton, Some(Preset::Mixamo), None).unwrap_err();
    assert!(
        e.to_string().contains("required joint(s) pelvis, thigh_l"),
        "{e}"
    );
    // A bone the rig does not have.
    let typo = tmp.path().join("typo.toml");
    std::fs::write(&typo, "preset = \"ue5\"\n[bones]\nshin_l = \"Calf_L\"\n").unwrap();
    let e =
        bone_map::resolve(&rig.skeleton, None, Some(&MapFile::read(&typo).unwrap())).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("typo.toml:3") && text.contains("did you mean `calf_l`"),
        "{text}"
    );
    // Bad TOML: the file and line.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[bones]\nthigh_l = \"thigh_l\"\nshin_l = calf_l\n").unwrap();
    let e = MapFile::read(&bad).unwrap_err();
    let text = e.to_string();
    assert!(text.starts_with(&format!("{}:3:", bad.display())), "{text}");
    let unknown = tmp.path().join("unknown.toml");
    std::fs::write(
        &unknown,
        "[bones]\nthigh_l = \"thigh_l\"\n\nknee_l = \"calf_l\"\n",
    )
    .unwrap();
    let text = MapFile::read(&unknown).unwrap_err().to_string();
    assert!(
        text.starts_with(&format!("{}:4: `knee_l`", unknown.display())),
        "{text}"
    );
    // A full override on top of a preset: swap the arms' sides, still valid.
    let swap = tmp.path().join("swap.toml");
    std::fs::write(
        &swap,
        "preset = \"ue5\"\n[bones]\nhand_l = \"hand_r\"\nhand_r = \"hand_l\"\n",
    )
    .unwrap();
    let map = bone_map::resolve(&rig.skeleton, None, Some(&MapFile::read(&swap).unwrap())).unwrap();
    assert_eq!(
        map.target_of("hand_l"),
        rig.skeleton.find("hand_r"),
        "{map:?}"
    );
}

#[test]
fn command_line_writes_and_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let capture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative/capture.json");
    let out = tmp.path().join("walk.glb");
    let args = |extra: &[&str]| {
        let mut a: Vec<String> = vec![
            "gaitcap".into(),
            "retarget".into(),
            capture.display().to_string(),
            "--rig".into(),
            samples().join("ue5_mannequin.glb").display().to_string(),
            "-o".into(),
            out.display().to_string(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let ok = |code: std::process::ExitCode| {
        format!("{code:?}") == format!("{:?}", std::process::ExitCode::SUCCESS)
    };
    assert!(ok(gaitcap::cli::main(args(&[]))));
    assert!(out.exists());
    assert!(
        !ok(gaitcap::cli::main(args(&[]))),
        "refuses without --force"
    );
    assert!(ok(gaitcap::cli::main(args(&[
        "--force", "--preset", "ue5"
    ]))));
    let import = gltf::read(&out).unwrap();
    assert!(import.mesh.is_some());
    assert_eq!(import.skeleton.joints()[0].name, "root");
}

#[test]
fn errors_are_clear() {
    let src = source();
    let e = retarget::load_rig(Path::new("rig.fbx"), RigUnits::Auto).unwrap_err();
    assert!(
        matches!(e, RetargetError::Extension { .. })
            && e.to_string().contains(".bvh, .gltf or .glb")
    );
    let e = retarget::load_rig(Path::new("/nonexistent/rig.glb"), RigUnits::Auto).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/rig.glb"), "{e}");
    let rig = retarget::load_rig(&samples().join("smpl.glb"), RigUnits::Auto).unwrap();
    let map = bone_map::resolve(&rig.skeleton, Some(Preset::Smpl), None).unwrap();
    let r = retarget::retarget(&src, &rig.skeleton, &map, &RetargetOptions::default()).unwrap();
    let e = retarget::write_output(Path::new("out.txt"), &rig, &r, Overwrite::Refuse).unwrap_err();
    assert!(
        e.to_string().contains(".bvh, .gltf, .glb, .usda or .fbx"),
        "{e}"
    );
}

#[test]
fn bvh_output_of_a_capture_with_a_gap_keeps_feet_above_ground() {
    // The golden capture leaves frame 20 out; BVH needs it, so the command line retargets the filled motion.
    let capture = gaitcap::capture::Capture::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative/capture.json"),
    )
    .unwrap();
    let mut src = rig::build(&capture, &RigConfig::default()).unwrap();
    src.motion = src.motion.to_contiguous();
    for file in ["smpl.glb", "ue5_mannequin.glb"] {
        let rig = retarget::load_rig(&samples().join(file), RigUnits::Auto).unwrap();
        let map = bone_map::resolve(&rig.skeleton, None, None).unwrap();
        let r = retarget::retarget(&src, &rig.skeleton, &map, &RetargetOptions::default()).unwrap();
        let low = r.min_foot_height(&r.motion);
        assert!(low >= -0.001, "{file}: {low}");
    }
}
