//! Retargeting: a capture's motion put on a user's rig (Mixamo, Rigify, UE5 mannequin, SMPL, CMU BVH or any
//! rig with a bone map), written on the rig's own hierarchy, names and rest pose.
//!
//! # Algorithm
//!
//! 1. **Bone map** ([`bone_map`]): our joint -> the rig's bone, from a preset, auto-detection or a TOML file.
//!    The pelvis and both thigh, shin and foot are required.
//! 2. **Facing**: the rig's up axis (the principal axis nearest to feet -> pelvis) and its right side (left
//!    thigh -> right thigh) give a rotation `F` from the rig's frame to ours (walker along +X, Y up, right
//!    side +Z). All work happens in this aligned frame; the result is turned back with `F⁻¹` on the root, so
//!    the character walks along its own forward axis in the output.
//! 3. **Rest alignment**: for every mapped bone, `O_k` is the swing that turns the rig's rest bone direction
//!    (head -> head of the bone mapped to our next joint, or its own child/tip) onto our rest direction (T vs
//!    A pose, splayed legs). Twist (bone roll) is the rig's own.
//! 4. **Rotation transfer** in world space: `W_tgt(t) = W_src(t) · W_src_rest⁻¹ · O_k · W_tgt_rest`. Locals
//!    follow from the parents' world rotations, so local axis conventions (Blender's +Y along the bone, UE's
//!    +X) do not matter. Unmapped bones keep their rest local rotation. Every mapped bone then points exactly
//!    the way ours does.
//! 5. **Root from the feet** ([`RetargetOptions::root_from_feet`]): with the bones as transferred, a root
//!    offset pins a planted foot exactly, so contact is met by moving the root rather than by bending
//!    legs. Stance runs from each heel strike to the next toe-off of that foot (the capture's gait
//!    events), trimmed to the frames where the foot is within 2 mm of the ground: a capture's heel-strike
//!    event can come frames before the heel is down (on the normative fixture, 5 frames, with the heel
//!    4 cm up and moving forward: pinning it there was what bent the legs by 8-21 deg). In stance frames the
//!    root's height puts the lowest contact point of either foot on the ground; its horizontal step is the
//!    opposite of the planted foot's rolling pivot (the lowest of its contact points: the heel point under
//!    the ankle on the sole, every joint below the foot and the BVH end sites below it) relative to the
//!    root, mixed by how low each foot is where both are down. The same is done for the capture on our
//!    rig, which removes its own foot slip ([`Report::source_slip_m`]); the rig's progression is then
//!    scaled so that its stride is the capture's times `s = leg_tgt / leg_src` (hip -> knee -> ankle
//!    length): a rig's feet roll with their own shape ([`Report::stride_correction`], within 3 % on the
//!    sample rigs).
//! 6. **Foot contact** (post-pass, [`RetargetOptions::foot_ik`]): what the root cannot absorb (both feet
//!    down in double support with different proportions, the stride scaling) is left to the legs. A
//!    planted foot's pivot is held where it was, passing to the next point when that one gets lower; where
//!    both feet are down, the foot that is less down may follow the transferred foot by up to 3 mm a
//!    stance. The legs reach the goals by a swing about the hip, which keeps the knee angle (a straight
//!    knee would need a large change for a small change of length), and the root is lifted where a swung
//!    foot would go below the ground. The goal offset is blended in over 2 frames before the planted phase
//!    and out over 3 after. Feet and toes keep their transferred world rotation.
//!
//!    Without `root_from_feet` the captured pelvis track is scaled by `s` as it is, stance goals are
//!    pulled onto the ground (within 1 cm, not beyond 3 cm), reached by two-bone IK on thigh and shin
//!    (knee in the plane of hip, goal and transferred knee), the pelvis is lowered where a goal is out of
//!    reach ([`Report::pelvis_drop_m`]) and a foot below the ground is lifted onto it by the IK.

pub mod bone_map;

use std::path::{Path, PathBuf};

use glam::{Mat3, Quat, Vec3};
use thiserror::Error;

pub use bone_map::{BoneMapError, MapFile, Preset, ResolvedMap, JOINTS, REQUIRED};

use crate::exporters::bvh::{self, BvhOptions, BvhUnits};
use crate::exporters::gltf::{self, GltfOptions, MeshInfo};
use crate::exporters::usd::{self, UsdOptions};
use crate::exporters::{GaitEventKind, Joint, Motion, Side, Skeleton};
use crate::output::{OutputError, Overwrite, StagedFiles};
use crate::rig::Rig;

/// Frames over which the contact offset is blended in before a heel strike.
const BLEND_IN: usize = 2;
/// Frames over which the contact offset is blended out after a toe-off.
const BLEND_OUT: usize = 3;
/// A stance foot whose lowest contact point is this close to the ground (metres) is put on it...
const CONTACT_NEAR: f32 = 0.01;
/// ...and one this far above it is left at its height (linear in between).
const CONTACT_FAR: f32 = 0.03;
/// How far (metres) a planted foot's pivot may follow the transferred foot where the two feet's
/// prescriptions of the root disagree (double support), before the IK holds it: half the 1 cm that the
/// foot-contact requirement allows.
const SLIP_BUDGET: f32 = 0.003;
/// A stance foot whose lowest contact point is within this height of the ground (metres) is planted when
/// the root is placed from the feet (the same height under which the slide is measured).
const CONTACT_HOLD: f32 = 0.002;

/// Length unit of a BVH rig (BVH does not declare one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RigUnits {
    /// Pick metres, centimetres or CMU units, whichever makes the rig's rest height nearest 1.7 m.
    #[default]
    Auto,
    /// Metres.
    M,
    /// Centimetres (Mixamo, MotionBuilder).
    Cm,
    /// Inches.
    Inch,
    /// CMU ASF units (1/0.45 inch = 5.644 cm).
    Cmu,
}

impl RigUnits {
    fn metres_per_unit(self) -> Option<f64> {
        match self {
            RigUnits::Auto => None,
            RigUnits::M => Some(1.0),
            RigUnits::Cm => Some(0.01),
            RigUnits::Inch => Some(0.0254),
            RigUnits::Cmu => Some(0.0254 / 0.45),
        }
    }
}

/// Where a target rig came from.
#[derive(Clone, Debug, PartialEq)]
pub enum RigSource {
    /// A BVH file, whose lengths are `metres_per_unit` metres.
    Bvh {
        /// Metres per file unit.
        metres_per_unit: f64,
        /// Its channels per joint (in skeleton order), which BVH output keeps (CMU's `Zrotation
        /// Yrotation Xrotation` ...).
        channels: Vec<Vec<bvh::Channel>>,
    },
    /// A glTF file (`.gltf` or `.glb`), with its skinned mesh if any.
    Gltf {
        /// The mesh bound to the skin.
        mesh: Option<MeshInfo>,
    },
}

/// A user's rig: hierarchy, names and rest pose, in metres in the file's own axes.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetRig {
    /// The file it was read from.
    pub path: PathBuf,
    /// Its skeleton (BVH: offsets define the rest pose; glTF: node TRS of the skin joints).
    pub skeleton: Skeleton,
    /// Its format.
    pub source: RigSource,
}

/// Why retargeting failed.
#[derive(Debug, Error)]
pub enum RetargetError {
    /// The rig file could not be read.
    #[error("cannot read the rig {path}: {message}")]
    Rig {
        /// The rig file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The rig's extension is not one we read, or the output's is not one we write.
    #[error("`{path}`: unsupported extension; {expected}")]
    Extension {
        /// The file.
        path: PathBuf,
        /// What is supported.
        expected: &'static str,
    },
    /// The bone map.
    #[error(transparent)]
    Map(#[from] BoneMapError),
    /// The rig's legs are unusable (zero length, both legs at one place).
    #[error("the rig's legs cannot be used: {0}")]
    Legs(String),
    /// The source motion has no frames.
    #[error("the capture has no frames to retarget")]
    NoFrames,
    /// The result does not fit the exporters' types.
    #[error(transparent)]
    Skeleton(#[from] crate::exporters::SkeletonError),
    /// The result does not fit the exporters' types.
    #[error(transparent)]
    Motion(#[from] crate::exporters::MotionError),
    /// Writing BVH.
    #[error("BVH output: {0}")]
    Bvh(#[from] bvh::BvhError),
    /// Writing glTF.
    #[error("glTF output: {0}")]
    Gltf(#[from] gltf::GltfError),
    /// Writing USD.
    #[error("USD output: {0}")]
    Usd(#[from] usd::UsdError),
    /// Staging or committing the output.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Creating an output file.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Rig file formats by extension.
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn scaled(skeleton: &Skeleton, k: f32) -> Result<Skeleton, RetargetError> {
    let joints: Vec<Joint> = skeleton
        .joints()
        .iter()
        .map(|j| Joint {
            offset_m: j.offset_m * k,
            tip_m: j.tip_m.map(|t| t * k),
            ..j.clone()
        })
        .collect();
    Ok(Skeleton::new(joints)?)
}

/// Reads a target rig from `.bvh`, `.gltf` or `.glb`. BVH lengths are converted with `units`.
///
/// # Errors
/// [`RetargetError::Extension`] for other files, [`RetargetError::Rig`] when the file cannot be read.
pub fn load_rig(path: &Path, units: RigUnits) -> Result<TargetRig, RetargetError> {
    let fail = |message: String| RetargetError::Rig {
        path: path.to_path_buf(),
        message,
    };
    match extension(path).as_str() {
        "bvh" => {
            let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
            let (raw, _) = bvh::read_with(
                bytes.as_slice(),
                &BvhOptions {
                    units: BvhUnits::Metres,
                },
            )
            .map_err(|e| fail(e.to_string()))?;
            let channels = bvh::read_layout(bytes.as_slice()).map_err(|e| fail(e.to_string()))?;
            let metres_per_unit = units.metres_per_unit().unwrap_or_else(|| {
                let ys: Vec<f32> = raw.rest_positions().iter().map(|p| p.y).collect();
                let (lo, hi) = ys
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(l, h), &y| (l.min(y), h.max(y)));
                let height = f64::from((hi - lo).max(1e-6));
                [1.0, 0.01, 0.0254 / 0.45]
                    .into_iter()
                    .min_by(|a, b| {
                        let d = |u: f64| (height * u / 1.7).ln().abs();
                        d(*a).total_cmp(&d(*b))
                    })
                    .expect("candidates")
            });
            Ok(TargetRig {
                path: path.to_path_buf(),
                skeleton: scaled(&raw, metres_per_unit as f32)?,
                source: RigSource::Bvh {
                    metres_per_unit,
                    channels,
                },
            })
        }
        "gltf" | "glb" => {
            let import = gltf::read(path).map_err(|e| fail(e.to_string()))?;
            Ok(TargetRig {
                path: path.to_path_buf(),
                skeleton: import.skeleton,
                source: RigSource::Gltf { mesh: import.mesh },
            })
        }
        _ => Err(RetargetError::Extension {
            path: path.to_path_buf(),
            expected: "a rig must be .bvh, .gltf or .glb",
        }),
    }
}

/// How to retarget.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetOptions {
    /// Run the foot-contact pass (stance IK and ground clamp).
    pub foot_ik: bool,
    /// Place the root from the planted feet, for the capture (its own foot slip removed) and for the rig
    /// (see the [module docs](self)); `false` scales the captured pelvis trajectory as it is and leaves all
    /// of the foot contact to the IK.
    pub root_from_feet: bool,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions {
            foot_ik: true,
            root_from_feet: true,
        }
    }
}

/// Where a bone's direction is measured to: another joint's head, or a point in the bone's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoneEnd {
    /// The head of this joint.
    Joint(usize),
    /// This point in the bone's own frame (a tip, or the mean of the children).
    Local(Vec3),
}

/// A mapped bone and how its direction is measured on both rigs.
#[derive(Clone, Debug, PartialEq)]
pub struct MappedBone {
    /// Our joint's name.
    pub name: &'static str,
    /// Our joint's index in the source skeleton.
    pub source: usize,
    /// End of our bone.
    pub source_end: BoneEnd,
    /// The rig's bone index.
    pub target: usize,
    /// End of the rig's bone.
    pub target_end: BoneEnd,
}

/// One leg of the rig.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// Which side.
    pub side: Side,
    /// Thigh, shin and foot bones of the rig.
    pub thigh: usize,
    /// Shin bone.
    pub shin: usize,
    /// Foot bone.
    pub foot: usize,
    /// The foot's contact points in the foot bone's frame: the heel point (on the sole under the ankle), then
    /// the head of every joint below the foot (ball, toe end, Rigify's heel bone ...) and the ends of the
    /// leaves below it where the file gives them (the foot's own tip when it has no children).
    pub contacts: Vec<Vec3>,
}

/// A stance phase: motion frames `first..=last` of one foot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stance {
    /// Which foot.
    pub side: Side,
    /// First motion frame (heel strike, or the start of the motion).
    pub first: usize,
    /// Last motion frame (toe-off, or the end of the motion).
    pub last: usize,
}

/// Numbers about a retargeting run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Largest angle between a mapped bone's direction and ours before the foot pass, degrees.
    pub fk_direction_error_deg: f32,
    /// Largest angle between a mapped bone's direction and ours after the foot pass, degrees (thigh and shin
    /// change by what the IK needs; the others do not change).
    pub direction_error_deg: f32,
    /// The same, over feet, toes and every non-leg bone only.
    pub non_ik_direction_error_deg: f32,
    /// Largest horizontal slip of a foot contact point while it is on the ground in stance, metres.
    pub stance_slide_m: f32,
    /// Lowest foot contact point above the ground over all frames, metres (negative: below).
    pub min_foot_height_m: f32,
    /// Frames where an ankle goal was out of the leg's reach.
    pub unreachable: usize,
    /// Largest distance between an ankle goal and where the IK got the ankle, metres.
    pub ik_residual_m: f32,
    /// Largest horizontal slip of the capture's own rolling foot contact over a stance, metres (what the
    /// root correction removes).
    pub source_slip_m: f32,
    /// Horizontal root travel after the slip correction over before it (1 = no correction).
    pub root_progression_ratio: f32,
    /// Largest lowering of the pelvis to bring a stance goal within the leg's reach, metres.
    pub pelvis_drop_m: f32,
    /// Largest raising of the root after the IK, where a swung leg would have put its foot below the
    /// ground, metres (with [`RetargetOptions::root_from_feet`]).
    pub ik_lift_m: f32,
    /// Factor on the rig's progression from its planted feet that makes its stride the source's times
    /// [`Retargeted::scale`] (1 = none).
    pub stride_correction: f32,
}

/// A retargeted motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Retargeted {
    /// The rig's skeleton (its own axes and names, metres).
    pub skeleton: Skeleton,
    /// The motion on it, foot pass included.
    pub motion: Motion,
    /// The motion before the foot pass (pure rotation transfer and scaled root).
    pub fk_motion: Motion,
    /// The bone map used.
    pub map: ResolvedMap,
    /// Every mapped bone.
    pub bones: Vec<MappedBone>,
    /// Rotation from the rig's frame to the aligned frame (walker along +X, Y up).
    pub facing: Quat,
    /// Root motion scale, `leg_tgt / leg_src`.
    pub scale: f32,
    /// Our pelvis world position per frame after the slip correction (what is scaled onto the rig).
    pub source_root_m: Vec<Vec3>,
    /// Height of the ground in the aligned frame (the rig's rest sole height).
    pub ground_y: f32,
    /// Left then right leg.
    pub legs: [Leg; 2],
    /// Stance phases from the capture's gait events.
    pub stances: Vec<Stance>,
    /// The planted phases the foot pass holds: the stance phases trimmed to where the foot is on the ground
    /// (the stance phases themselves with [`RetargetOptions::root_from_feet`] off).
    pub contacts: Vec<Stance>,
    /// The same for the capture on our rig (what [`Retargeted::source_root_m`] is placed by).
    pub source_contacts: Vec<Stance>,
    /// Numbers.
    pub report: Report,
}

impl Retargeted {
    /// World transforms (rotation, position) of the rig in the aligned frame at motion frame `f` of
    /// `motion` (the result's [`Retargeted::motion`] or [`Retargeted::fk_motion`]), by the exporters' FK.
    pub fn aligned_world(&self, motion: &Motion, f: usize) -> Vec<(Quat, Vec3)> {
        self.skeleton
            .world_transforms(motion, f)
            .iter()
            .map(|t| {
                let (_, r, p) = t.to_scale_rotation_translation();
                (self.facing * r, self.facing * p)
            })
            .collect()
    }

    /// World positions of the foot contact points (heel, ball, toe tip) of `leg` in the aligned frame.
    pub fn contact_points(&self, world: &[(Quat, Vec3)], leg: &Leg) -> Vec<Vec3> {
        let (r, p) = world[leg.foot];
        leg.contacts.iter().map(|c| p + r * *c).collect()
    }

    /// Largest angle, in degrees, between each mapped bone's direction on the rig (`motion`) and on the
    /// source, over all frames: `(our joint name, degrees)`.
    pub fn direction_errors(&self, source: &Rig, motion: &Motion) -> Vec<(&'static str, f32)> {
        let mut out: Vec<(&'static str, f32)> = self.bones.iter().map(|b| (b.name, 0.0)).collect();
        for f in 0..motion.frame_count() {
            let src = world_of(&source.skeleton, &source.motion, f);
            let tgt = self.aligned_world(motion, f);
            for (k, b) in self.bones.iter().enumerate() {
                let a = direction(&src, b.source, b.source_end);
                let t = direction(&tgt, b.target, b.target_end);
                out[k].1 = out[k].1.max(angle_deg(a, t));
            }
        }
        out
    }

    /// Largest horizontal slip of a foot contact point while it is on the ground (within `on_ground_m` of
    /// it) during a stance phase, per stance: for each point, its distance from where it was on the first
    /// on-ground frame of that stance.
    pub fn stance_slides(&self, motion: &Motion, on_ground_m: f32) -> Vec<(Stance, f32)> {
        let worlds: Vec<Vec<(Quat, Vec3)>> = (0..motion.frame_count())
            .map(|f| self.aligned_world(motion, f))
            .collect();
        self.stances
            .iter()
            .map(|s| {
                let leg = &self.legs[side_index(s.side)];
                let mut first: Vec<Option<Vec3>> = vec![None; leg.contacts.len()];
                let mut slide = 0.0f32;
                for world in &worlds[s.first..=s.last] {
                    for (k, p) in self.contact_points(world, leg).iter().enumerate() {
                        if p.y - self.ground_y > on_ground_m {
                            continue;
                        }
                        let start = *first[k].get_or_insert(*p);
                        let d = Vec3::new(p.x - start.x, 0.0, p.z - start.z).length();
                        slide = slide.max(d);
                    }
                }
                (*s, slide)
            })
            .collect()
    }

    /// Lowest height of a foot contact point above the ground over all frames of `motion`, metres.
    pub fn min_foot_height(&self, motion: &Motion) -> f32 {
        (0..motion.frame_count())
            .flat_map(|f| {
                let world = self.aligned_world(motion, f);
                self.legs
                    .iter()
                    .flat_map(|l| self.contact_points(&world, l))
                    .map(|p| p.y - self.ground_y)
                    .collect::<Vec<_>>()
            })
            .fold(f32::MAX, f32::min)
    }
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

fn world_of(skeleton: &Skeleton, motion: &Motion, f: usize) -> Vec<(Quat, Vec3)> {
    skeleton
        .world_transforms(motion, f)
        .iter()
        .map(|t| {
            let (_, r, p) = t.to_scale_rotation_translation();
            (r, p)
        })
        .collect()
}

fn direction(world: &[(Quat, Vec3)], joint: usize, end: BoneEnd) -> Vec3 {
    match end {
        BoneEnd::Joint(e) => world[e].1 - world[joint].1,
        BoneEnd::Local(v) => world[joint].0 * v,
    }
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// The joint after ours along its chain, whose head ends our bone.
fn next_in_chain(name: &str) -> Option<&'static str> {
    let (base, side) = match name.rsplit_once('_') {
        Some((b, s)) if s == "l" || s == "r" => (b, Some(s)),
        _ => (name, None),
    };
    let next = match base {
        "pelvis" => "spine",
        "spine" => "chest",
        "chest" => "neck",
        "neck" => "head",
        "shoulder" => "upper_arm",
        "upper_arm" => "forearm",
        "forearm" => "hand",
        "thigh" => "shin",
        "shin" => "foot",
        "foot" => "toe",
        _ => return None,
    };
    let full = match side {
        Some(s) => format!("{next}_{s}"),
        None => next.to_string(),
    };
    JOINTS.iter().copied().find(|j| *j == full)
}

fn is_ancestor(skeleton: &Skeleton, ancestor: usize, mut joint: usize) -> bool {
    while let Some(p) = skeleton.joints()[joint].parent {
        if p == ancestor {
            return true;
        }
        joint = p;
    }
    false
}

/// A bone's own end when the map gives none: the mean of its children's offsets, or its tip.
fn own_end(skeleton: &Skeleton, k: usize) -> BoneEnd {
    let children = skeleton.children(k);
    let sum: Vec3 = children
        .iter()
        .map(|&c| skeleton.joints()[c].offset_m)
        .sum();
    if !children.is_empty() && sum.length() > 1e-6 {
        BoneEnd::Local(sum / children.len() as f32)
    } else {
        BoneEnd::Local(skeleton.tip(k))
    }
}

/// World rotations of every joint from the driven ones (`Some`) and the rest locals of the others.
fn compose(skeleton: &Skeleton, root_rest: Quat, driven: &[Option<Quat>]) -> Vec<Quat> {
    let mut world: Vec<Quat> = Vec::with_capacity(skeleton.len());
    for (k, j) in skeleton.joints().iter().enumerate() {
        let w = match (driven[k], j.parent) {
            (Some(q), _) => q,
            (None, Some(p)) => world[p] * j.rest_rotation,
            (None, None) => root_rest,
        };
        world.push(w.normalize());
    }
    world
}

/// Joint positions from world rotations, with the root at `root_position`.
fn positions(skeleton: &Skeleton, world: &[Quat], root_position: Vec3) -> Vec<Vec3> {
    let mut p: Vec<Vec3> = Vec::with_capacity(skeleton.len());
    for j in skeleton.joints() {
        p.push(match j.parent {
            Some(q) => p[q] + world[q] * j.offset_m,
            None => root_position,
        });
    }
    p
}

/// The foot's contact points in its own frame and the rest sole height (the lowest of them at rest): the
/// heel point on the sole under the ankle (from the rest pose), then the head of every joint below the foot
/// and the end of every leaf below it that the file gives (BVH End Site), or the foot's own tip when it has
/// no children, taken at `pose` (world
/// rotations and positions of a transferred frame: the toe's rotation relative to the foot there is the
/// one the transfer keeps in every frame).
fn contact_locals(
    skeleton: &Skeleton,
    rest: &[Vec3],
    rest_world: &[Quat],
    pose: &[(Quat, Vec3)],
    foot: usize,
) -> (Vec<Vec3>, f32) {
    let below: Vec<usize> = (0..skeleton.len())
        .filter(|&k| is_ancestor(skeleton, foot, k))
        .collect();
    let points = |rot: &dyn Fn(usize) -> Quat, pos: &dyn Fn(usize) -> Vec3| -> Vec<Vec3> {
        let mut out: Vec<Vec3> = below.iter().map(|&k| pos(k)).collect();
        // Leaf ends only where the file gives them (BVH End Sites), not guessed; a foot with nothing below
        // it has its guessed tip, the only second point there is.
        for &k in &below {
            if skeleton.children(k).is_empty() {
                if let Some(tip) = skeleton.joints()[k].tip_m {
                    out.push(pos(k) + rot(k) * tip);
                }
            }
        }
        if below.is_empty() {
            out.push(pos(foot) + rot(foot) * skeleton.tip(foot));
        }
        out
    };
    let at_rest = points(&|k| rest_world[k], &|k| rest[k]);
    let ground = at_rest.iter().map(|p| p.y).fold(rest[foot].y, f32::min);
    let heel = Vec3::new(rest[foot].x, ground, rest[foot].z);
    let (foot_rot, foot_pos) = pose[foot];
    let mut out = vec![rest_world[foot].inverse() * (heel - rest[foot])];
    out.extend(
        points(&|k| pose[k].0, &|k| pose[k].1)
            .into_iter()
            .map(|p| foot_rot.inverse() * (p - foot_pos)),
    );
    (out, ground)
}

/// Index of the lowest point.
fn lowest(points: &[Vec3]) -> usize {
    (0..points.len())
        .min_by(|&a, &b| points[a].y.total_cmp(&points[b].y))
        .expect("at least one point")
}

/// Two-bone IK: the knee for a hip at `hip`, an ankle goal `goal`, bone lengths `a` (thigh) and `b` (shin),
/// bending towards `pole` (a direction from the hip). Returns (knee, ankle reached).
fn two_bone(hip: Vec3, goal: Vec3, a: f32, b: f32, pole: Vec3) -> (Vec3, Vec3) {
    let to_goal = goal - hip;
    let d_raw = to_goal.length();
    let u = if d_raw > 1e-6 {
        to_goal / d_raw
    } else {
        Vec3::NEG_Y
    };
    let d = d_raw.clamp((a - b).abs() + 1e-5, a + b - 1e-5);
    let mut v = pole - u * pole.dot(u);
    if v.length() < 1e-6 {
        v = Vec3::X - u * u.x;
    }
    let v = v.normalize_or_zero();
    let cos = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let knee = hip + a * (cos * u + sin * v);
    (knee, hip + u * d)
}

/// Retargets the source rig's motion onto `target` with the bone map `map`.
///
/// # Errors
/// [`RetargetError::NoFrames`] for an empty motion, [`RetargetError::Legs`] for degenerate legs.
pub fn retarget(
    source: &Rig,
    target: &Skeleton,
    map: &ResolvedMap,
    options: &RetargetOptions,
) -> Result<Retargeted, RetargetError> {
    let frames = source.motion.frame_count();
    if frames == 0 {
        return Err(RetargetError::NoFrames);
    }
    let src = &source.skeleton;
    let src_index = |name: &str| src.find(name);
    let tgt_of = |name: &str| map.target_of(name);
    let need = |name: &str| {
        tgt_of(name).ok_or_else(|| RetargetError::Legs(format!("`{name}` is not mapped")))
    };
    let rest_own = target.rest_positions();

    // Facing: up = principal axis nearest feet -> pelvis, right = left thigh -> right thigh.
    let pelvis_t = need("pelvis")?;
    let feet_mid = 0.5 * (rest_own[need("foot_l")?] + rest_own[need("foot_r")?]);
    let up_raw = rest_own[pelvis_t] - feet_mid;
    let up = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z]
        .into_iter()
        .max_by(|a, b| a.dot(up_raw).total_cmp(&b.dot(up_raw)))
        .expect("axes");
    let right_raw = rest_own[need("thigh_r")?] - rest_own[need("thigh_l")?];
    let right = (right_raw - up * right_raw.dot(up)).normalize_or_zero();
    if right == Vec3::ZERO {
        return Err(RetargetError::Legs(
            "the left and right thighs are at the same place across the body".into(),
        ));
    }
    let forward = up.cross(right);
    let facing = Quat::from_mat3(&Mat3::from_cols(forward, up, right).transpose()).normalize();

    // The aligned target: the root turned by F.
    let mut aligned_joints = target.joints().to_vec();
    aligned_joints[0].offset_m = facing * aligned_joints[0].offset_m;
    aligned_joints[0].rest_rotation = (facing * aligned_joints[0].rest_rotation).normalize();
    let tgt = Skeleton::new(aligned_joints)?;
    let tgt_rest_world: Vec<Quat> = tgt
        .rest_world()
        .iter()
        .map(|t| t.to_scale_rotation_translation().1)
        .collect();
    let tgt_rest = tgt.rest_positions();
    let src_rest_world: Vec<Quat> = src
        .rest_world()
        .iter()
        .map(|t| t.to_scale_rotation_translation().1)
        .collect();
    let src_rest = src.rest_positions();

    // Mapped bones and their ends.
    let mut bones = Vec::new();
    for pair in &map.pairs {
        let name = JOINTS[pair.ours];
        let Some(s) = src_index(name) else { continue };
        // End at the first joint down our chain that the rig has below this bone, away from its head (CMU's
        // LowerBack sits on Hips); else our next joint (or tip) against the rig bone's own child or tip.
        let mut ends = None;
        let mut next = next_in_chain(name);
        while let Some(nm) = next {
            if let (Some(c), Some(sc)) = (tgt_of(nm), src_index(nm)) {
                if is_ancestor(&tgt, pair.target, c)
                    && (tgt_rest[c] - tgt_rest[pair.target]).length() > 1e-3
                {
                    ends = Some((BoneEnd::Joint(sc), BoneEnd::Joint(c)));
                    break;
                }
            }
            next = next_in_chain(nm);
        }
        let (source_end, target_end) = ends.unwrap_or_else(|| {
            let source_end = next_in_chain(name)
                .and_then(src_index)
                .map_or(BoneEnd::Local(src.tip(s)), BoneEnd::Joint);
            (source_end, own_end(&tgt, pair.target))
        });
        bones.push(MappedBone {
            name,
            source: s,
            source_end,
            target: pair.target,
            target_end,
        });
    }
    // Rest alignment: W_tgt(t) = W_src(t) · W_src_rest⁻¹ · O_k · W_tgt_rest = W_src(t) · C_k.
    let src_rest_pairs: Vec<(Quat, Vec3)> = src_rest_world
        .iter()
        .copied()
        .zip(src_rest.iter().copied())
        .collect();
    let tgt_rest_pairs: Vec<(Quat, Vec3)> = tgt_rest_world
        .iter()
        .copied()
        .zip(tgt_rest.iter().copied())
        .collect();
    let carry: Vec<Quat> = bones
        .iter()
        .map(|b| {
            let ds = direction(&src_rest_pairs, b.source, b.source_end).normalize_or_zero();
            let dt = direction(&tgt_rest_pairs, b.target, b.target_end).normalize_or_zero();
            let offset = if ds == Vec3::ZERO || dt == Vec3::ZERO {
                Quat::IDENTITY
            } else {
                Quat::from_rotation_arc(dt, ds)
            };
            (src_rest_world[b.source].inverse() * offset * tgt_rest_world[b.target]).normalize()
        })
        .collect();

    // Legs.
    let leg_len = |skel_rest: &[Vec3], t: usize, s: usize, f: usize| {
        (skel_rest[s] - skel_rest[t]).length() + (skel_rest[f] - skel_rest[s]).length()
    };
    let mut tgt_leg = 0.0;
    let mut src_leg = 0.0;
    for side in ["l", "r"] {
        let j = |n: &str| format!("{n}_{side}");
        tgt_leg += leg_len(
            &tgt_rest,
            need(&j("thigh"))?,
            need(&j("shin"))?,
            need(&j("foot"))?,
        );
        let si = |n: &str| src_index(&j(n)).expect("our rig has legs");
        src_leg += leg_len(&src_rest, si("thigh"), si("shin"), si("foot"));
    }
    if tgt_leg <= 1e-6 {
        return Err(RetargetError::Legs("the legs have zero length".into()));
    }
    let scale = tgt_leg / src_leg;

    // Contact points per leg, in the foot's frame; ground = lowest rest contact point.
    let mut legs_vec = Vec::new();
    let mut ground_y = f32::MAX;
    // The feet as the transfer poses them (the first frame; the toe keeps that pose relative to the foot).
    let first_pose: Vec<(Quat, Vec3)> = {
        let sw = world_of(src, &source.motion, 0);
        let mut driven = vec![None; tgt.len()];
        for (b, c) in bones.iter().zip(&carry) {
            driven[b.target] = Some((sw[b.source].0 * *c).normalize());
        }
        let world = compose(&tgt, tgt_rest_world[0], &driven);
        let pos = positions(&tgt, &world, tgt.joints()[0].offset_m);
        world.into_iter().zip(pos).collect()
    };
    for (side, s) in [(Side::Left, "l"), (Side::Right, "r")] {
        let foot = need(&format!("foot_{s}"))?;
        let (contacts, ground) =
            contact_locals(&tgt, &tgt_rest, &tgt_rest_world, &first_pose, foot);
        ground_y = ground_y.min(ground);
        legs_vec.push(Leg {
            side,
            thigh: need(&format!("thigh_{s}"))?,
            shin: need(&format!("shin_{s}"))?,
            foot,
            contacts,
        });
    }
    // The heel point sits on the common ground.
    for leg in &mut legs_vec {
        let foot_rest = tgt_rest[leg.foot];
        let heel = Vec3::new(foot_rest.x, ground_y, foot_rest.z);
        leg.contacts[0] = tgt_rest_world[leg.foot].inverse() * (heel - foot_rest);
    }
    let legs: [Leg; 2] = [legs_vec[0].clone(), legs_vec[1].clone()];

    // Our own contact points and the slip-corrected root.
    let stances = stance_phases(&source.motion);
    let src_pelvis = src_index("pelvis").expect("our rig has a pelvis");
    let src_worlds: Vec<Vec<(Quat, Vec3)>> = (0..frames)
        .map(|f| world_of(src, &source.motion, f))
        .collect();
    let mut src_contacts = Vec::new();
    for side in ["l", "r"] {
        let foot = src_index(&format!("foot_{side}")).expect("our rig has feet");
        src_contacts.push((
            foot,
            contact_locals(src, &src_rest, &src_rest_world, &src_worlds[0], foot),
        ));
    }
    let mut report = Report::default();
    let captured_root: Vec<Vec3> = src_worlds.iter().map(|w| w[src_pelvis].1).collect();
    let mut source_root = captured_root.clone();
    for (li, (foot, (locals, _))) in src_contacts.iter().enumerate() {
        for st in stances.iter().filter(|st| side_index(st.side) == li) {
            let points = |f: usize| -> Vec<Vec3> {
                let (r, p) = src_worlds[f][*foot];
                locals.iter().map(|c| p + r * *c).collect()
            };
            let mut anchor: Option<(usize, Vec3)> = None;
            for f in st.first..=st.last {
                let pts = points(f);
                let k = lowest(&pts);
                let a = match anchor {
                    Some((pk, a)) if pk == k => a,
                    _ => pts[k],
                };
                anchor = Some((k, a));
                let slip = Vec3::new(pts[k].x - a.x, 0.0, pts[k].z - a.z).length();
                report.source_slip_m = report.source_slip_m.max(slip);
            }
        }
    }
    let mut source_contacts = stances.clone();
    if options.root_from_feet {
        let rel: Vec<[Vec<Vec3>; 2]> = (0..frames)
            .map(|f| {
                let leg = |li: usize| {
                    let (foot, (locals, _)) = &src_contacts[li];
                    let (r, p) = src_worlds[f][*foot];
                    locals
                        .iter()
                        .map(|c| p + r * *c - captured_root[f])
                        .collect()
                };
                [leg(0), leg(1)]
            })
            .collect();
        let src_ground = src_contacts
            .iter()
            .map(|(_, (_, g))| *g)
            .fold(f32::MAX, f32::min);
        let (placed, planted, _) = place_root(&rel, &stances, src_ground, &captured_root);
        source_root = placed;
        source_contacts = planted;
    }
    let travel = |r: &[Vec3]| {
        r.windows(2)
            .map(|w| Vec3::new(w[1].x - w[0].x, 0.0, w[1].z - w[0].z).length())
            .sum::<f32>()
    };
    report.root_progression_ratio = if travel(&captured_root) > 1e-6 {
        travel(&source_root) / travel(&captured_root)
    } else {
        1.0
    };

    // Transfer, frame by frame.
    let root_rest = tgt_rest_world[0];
    let n = tgt.len();
    let mut driven_frames: Vec<Vec<Option<Quat>>> = Vec::with_capacity(frames);
    let mut root_positions: Vec<Vec3> = Vec::with_capacity(frames);
    for f in 0..frames {
        let sw = &src_worlds[f];
        let mut driven = vec![None; n];
        for (b, c) in bones.iter().zip(&carry) {
            driven[b.target] = Some((sw[b.source].0 * *c).normalize());
        }
        let world = compose(&tgt, root_rest, &driven);
        let at_zero = positions(&tgt, &world, tgt.joints()[0].offset_m);
        let desired = tgt_rest[pelvis_t] + scale * (source_root[f] - src_rest[src_pelvis]);
        root_positions.push(tgt.joints()[0].offset_m + desired - at_zero[pelvis_t]);
        driven_frames.push(driven);
    }
    let mut contacts = stances.clone();
    let mut hold = [vec![0.0f32; frames], vec![0.0f32; frames]];
    for s in &stances {
        hold[side_index(s.side)][s.first..=s.last].fill(1.0);
    }
    if options.root_from_feet {
        // The root that keeps the rig's planted feet where they are, with the bones as transferred.
        let rel: Vec<[Vec<Vec3>; 2]> = driven_frames
            .iter()
            .map(|driven| foot_points(&tgt, root_rest, &legs, driven))
            .collect();
        let (mut placed, planted, weights) = place_root(&rel, &stances, ground_y, &root_positions);
        // The rig's feet roll with their own shape (a heel behind the ankle, longer toes), so its
        // progression need not be the source's times the leg-length scale: scale it to that, and let the
        // stance legs swing by the little it takes (see `foot_pass`).
        let net = |r: &[Vec3]| {
            let d = r[frames - 1] - r[0];
            Vec3::new(d.x, 0.0, d.z).length()
        };
        let (want, got) = (scale * net(&source_root), net(&placed));
        if got > 1e-3 && want > 1e-3 {
            let k = want / got;
            report.stride_correction = k;
            let start = placed[0];
            for p in &mut placed {
                p.x = start.x + k * (p.x - start.x);
                p.z = start.z + k * (p.z - start.z);
            }
        }
        root_positions = placed;
        contacts = planted;
        hold = weights;
    }
    let fk_driven = driven_frames.clone();
    let fk_roots = root_positions.clone();

    if options.foot_ik {
        foot_pass(
            &tgt,
            root_rest,
            &legs,
            &contacts,
            ground_y,
            options.root_from_feet,
            &hold,
            &mut root_positions,
            &mut driven_frames,
            &mut report,
        );
        if options.root_from_feet {
            // A leg swung by the IK may have lowered its foot below the ground: lift the root over it.
            for (driven, root) in driven_frames.iter().zip(root_positions.iter_mut()) {
                let y = lift(&foot_points(&tgt, root_rest, &legs, driven), ground_y);
                report.ik_lift_m = report.ik_lift_m.max(y - root.y);
                root.y = root.y.max(y);
            }
        }
    }

    // Back to the rig's own frame: only the root changes.
    let to_motion = |driven: &[Vec<Option<Quat>>],
                     roots: &[Vec3]|
     -> Result<Motion, RetargetError> {
        let mut rotations = Vec::with_capacity(frames * n);
        let mut root_translation = Vec::with_capacity(frames);
        let own_offset = target.joints()[0].offset_m;
        for f in 0..frames {
            let world = compose(&tgt, root_rest, &driven[f]);
            for (k, j) in tgt.joints().iter().enumerate() {
                let local = match j.parent {
                    Some(p) => world[p].inverse() * world[k],
                    None => facing.inverse() * world[k],
                };
                rotations.push(local.normalize());
            }
            root_translation.push(facing.inverse() * roots[f] - own_offset);
        }
        let motion = Motion {
            fps: source.motion.fps,
            frame_indices: source.motion.frame_indices.clone(),
            root_translation_m: root_translation,
            rotations,
            confidence: None,
            events: source.motion.events.clone(),
            extras: serde_json::json!({
                "generator": format!("gaitcap {} retarget", env!("CARGO_PKG_VERSION")),
                "map": map.origin,
                "root_scale": scale,
                "foot_contact": if options.foot_ik { "stance IK and ground clamp" } else { "off" },
                "source": source.motion.extras,
            }),
        };
        motion.validate(n)?;
        Ok(motion)
    };
    let motion = to_motion(&driven_frames, &root_positions)?;
    let fk_motion = to_motion(&fk_driven, &fk_roots)?;
    let mut result = Retargeted {
        skeleton: target.clone(),
        motion,
        fk_motion,
        map: map.clone(),
        bones,
        facing,
        scale,
        source_root_m: source_root,
        ground_y,
        legs,
        stances,
        contacts,
        source_contacts,
        report,
    };
    let errors = |m: &Motion| result.direction_errors(source, m);
    let fk = errors(&result.fk_motion);
    let last = errors(&result.motion);
    let ik_bones = ["thigh_l", "shin_l", "thigh_r", "shin_r"];
    result.report.fk_direction_error_deg = fk.iter().map(|e| e.1).fold(0.0, f32::max);
    result.report.direction_error_deg = last.iter().map(|e| e.1).fold(0.0, f32::max);
    result.report.non_ik_direction_error_deg = last
        .iter()
        .filter(|e| !ik_bones.contains(&e.0))
        .map(|e| e.1)
        .fold(0.0, f32::max);
    result.report.stance_slide_m = result
        .stance_slides(&result.motion, 0.002)
        .iter()
        .map(|s| s.1)
        .fold(0.0, f32::max);
    result.report.min_foot_height_m = result.min_foot_height(&result.motion);
    Ok(result)
}

/// Stance phases of each foot: motion frames from a heel strike to the next toe-off of the same foot
/// (inclusive). A foot whose first event is a toe-off starts in stance; one whose last is a heel strike ends
/// in stance.
pub fn stance_phases(motion: &Motion) -> Vec<Stance> {
    let mut out = Vec::new();
    for side in [Side::Left, Side::Right] {
        let mut events: Vec<(u32, GaitEventKind)> = motion
            .events
            .iter()
            .filter(|e| e.side == side)
            .map(|e| (e.frame_index, e.kind))
            .collect();
        events.sort_by_key(|e| e.0);
        let Some(first_event) = events.first() else {
            continue;
        };
        let mut start: Option<u32> = (first_event.1 == GaitEventKind::ToeOff)
            .then(|| motion.frame_indices.first().copied())
            .flatten();
        let mut spans = Vec::new();
        for (index, kind) in &events {
            match kind {
                GaitEventKind::HeelStrike => {
                    if start.is_none() {
                        start = Some(*index);
                    }
                }
                GaitEventKind::ToeOff => {
                    if let Some(s) = start.take() {
                        spans.push((s, *index));
                    }
                }
            }
        }
        if let (Some(s), Some(&last)) = (start, motion.frame_indices.last()) {
            spans.push((s, last));
        }
        for (a, b) in spans {
            let first = motion.frame_indices.iter().position(|&i| i >= a);
            let last = motion.frame_indices.iter().rposition(|&i| i <= b);
            if let (Some(first), Some(last)) = (first, last) {
                if first <= last {
                    out.push(Stance { side, first, last });
                }
            }
        }
    }
    out.sort_by_key(|s| (s.first, side_index(s.side)));
    out
}

/// Both feet's contact points relative to the root, with the rig posed by `driven` (see [`compose`]).
fn foot_points(
    tgt: &Skeleton,
    root_rest: Quat,
    legs: &[Leg; 2],
    driven: &[Option<Quat>],
) -> [Vec<Vec3>; 2] {
    let world = compose(tgt, root_rest, driven);
    let at_zero = positions(tgt, &world, Vec3::ZERO);
    let leg = |leg: &Leg| {
        leg.contacts
            .iter()
            .map(|c| at_zero[leg.foot] + world[leg.foot] * *c)
            .collect()
    };
    [leg(&legs[0]), leg(&legs[1])]
}

/// The root height at which the lowest contact point of either foot (`rel`: relative to the root) is on
/// the ground.
fn lift(rel: &[Vec<Vec3>; 2], ground_y: f32) -> f32 {
    let low = rel.iter().flatten().map(|p| p.y).fold(f32::MAX, f32::min);
    ground_y - low
}

/// The root position per frame that keeps the planted feet still with the bones as they are, and the
/// planted phases: `rel[f][leg]` are a foot's contact points relative to the root at frame `f`.
///
/// 1. Height: in every frame of a stance phase (from the gait events) the root sits so that the lowest
///    contact point of either foot is on the ground ([`lift`]); elsewhere it keeps its height offset from
///    `fallback` interpolated between the stance frames around, and never lets a foot below the ground.
/// 2. Planted phases: a stance phase trimmed to the frames from the first to the last where the foot's
///    lowest point is within [`CONTACT_HOLD`] of the ground, and extended over the frames next to it where
///    the foot is still (or already) that low. A capture's heel-strike event can come frames
///    before the heel is down (and its toe-off after the toes are up); a foot still in the air is not
///    held.
/// 3. Progression: while a foot is planted its lowest contact point (the rolling pivot) prescribes the
///    root's horizontal step, the opposite of the pivot's motion relative to the root. Where both feet are
///    planted their steps are mixed with weights falling from 1 on the ground to 0 at [`CONTACT_HOLD`]
///    above it (one foot is always on it: step 1), so the foot that bears the contact leads and the root's
///    velocity changes smoothly. With no foot planted the root steps as `fallback` does.
fn place_root(
    rel: &[[Vec<Vec3>; 2]],
    stances: &[Stance],
    ground_y: f32,
    fallback: &[Vec3],
) -> (Vec<Vec3>, Vec<Stance>, [Vec<f32>; 2]) {
    let frames = rel.len();
    let mut root = fallback.to_vec();
    // 1. Height.
    let in_stance = |f: usize| stances.iter().any(|s| s.first <= f && f <= s.last);
    let known: Vec<usize> = (0..frames).filter(|&f| in_stance(f)).collect();
    let offset = |f: usize| lift(&rel[f], ground_y) - fallback[f].y;
    if let (Some(&first), Some(&last)) = (known.first(), known.last()) {
        let mut k = 0;
        for (f, r) in root.iter_mut().enumerate() {
            while k + 1 < known.len() && known[k + 1] <= f {
                k += 1;
            }
            let dy = if f <= first {
                offset(first)
            } else if f >= last {
                offset(last)
            } else if known[k] == f {
                offset(f)
            } else {
                let (a, b) = (known[k], known[k + 1]);
                offset(a) + (offset(b) - offset(a)) * (f - a) as f32 / (b - a) as f32
            };
            r.y = (fallback[f].y + dy).max(lift(&rel[f], ground_y));
        }
    }
    // 2. Planted phases.
    let planted: Vec<Stance> = stances
        .iter()
        .filter_map(|s| {
            let li = side_index(s.side);
            let on = |f: &usize| {
                let low = rel[*f][li].iter().map(|p| p.y).fold(f32::MAX, f32::min);
                root[*f].y + low - ground_y <= CONTACT_HOLD
            };
            let first = (s.first..=s.last).find(on)?;
            let last = (s.first..=s.last).rev().find(on)?;

            Some(Stance {
                side: s.side,
                first,
                last,
            })
        })
        .collect();
    // 3. Progression.
    let mut w = [vec![0.0f32; frames], vec![0.0f32; frames]];
    for s in &planted {
        let li = side_index(s.side);
        for f in s.first..=s.last {
            let low = rel[f][li].iter().map(|p| p.y).fold(f32::MAX, f32::min);
            let height = root[f].y + low - ground_y;
            w[li][f] = (1.0 - height / CONTACT_HOLD).clamp(0.0, 1.0);
        }
    }
    for f in 1..frames {
        let weight = w[0][f] + w[1][f];
        let step = if weight > 0.0 {
            (0..2)
                .map(|li| {
                    let k = lowest(&rel[f][li]);
                    w[li][f] * (rel[f - 1][li][k] - rel[f][li][k])
                })
                .sum::<Vec3>()
                / weight
        } else {
            fallback[f] - fallback[f - 1]
        };
        root[f].x = root[f - 1].x + step.x;
        root[f].z = root[f - 1].z + step.z;
    }
    (root, planted, w)
}

/// The foot-contact pass (see the [module docs](self)): rolling contact over the planted phases `stances`,
/// held by `hold` (per leg and frame, 1 = fully; the rest follows the transferred foot, within
/// [`SLIP_BUDGET`]); with `root_placed`, horizontal goals reached by a swing of the leg about the hip,
/// otherwise goals pulled onto the ground, pelvis drop where a goal is out of reach, ground clamp and
/// two-bone IK.
#[allow(clippy::too_many_arguments)]
fn foot_pass(
    tgt: &Skeleton,
    root_rest: Quat,
    legs: &[Leg; 2],
    stances: &[Stance],
    ground_y: f32,
    root_placed: bool,
    hold: &[Vec<f32>; 2],
    root_positions: &mut [Vec3],
    driven: &mut [Vec<Option<Quat>>],
    report: &mut Report,
) {
    let frames = driven.len();
    let worlds: Vec<Vec<Quat>> = driven.iter().map(|d| compose(tgt, root_rest, d)).collect();
    let fk_pos: Vec<Vec<Vec3>> = worlds
        .iter()
        .zip(root_positions.iter())
        .map(|(w, r)| positions(tgt, w, *r))
        .collect();
    let rest = tgt.rest_positions();
    let lengths = |leg: &Leg| {
        (
            (rest[leg.shin] - rest[leg.thigh]).length(),
            (rest[leg.foot] - rest[leg.shin]).length(),
        )
    };
    // 1. Stance goals (world ankle positions), blended in and out as offsets from the transferred ankle.
    let mut stance_goal: Vec<Vec<Option<Vec3>>> = vec![vec![None; frames]; 2];
    let mut blend: Vec<Vec<Option<Vec3>>> = vec![vec![None; frames]; 2];
    for (li, leg) in legs.iter().enumerate() {
        let offsets = |f: usize| -> Vec<Vec3> {
            leg.contacts
                .iter()
                .map(|c| worlds[f][leg.foot] * *c)
                .collect()
        };
        let goals = &mut stance_goal[li];
        let mut weight = vec![0.0f32; frames];
        for s in stances.iter().filter(|s| side_index(s.side) == li) {
            let c0 = offsets(s.first);
            let mut pivot = lowest(&c0);
            let mut anchor = fk_pos[s.first][leg.foot] + c0[pivot];
            let mut start = anchor;
            for f in s.first..=s.last {
                let c = offsets(f);
                let next = lowest(&c);
                if next != pivot {
                    // The next point takes over where it is (it rolled with the foot about the old pivot).
                    let before = goals[f - 1].unwrap_or(fk_pos[f - 1][leg.foot]);
                    // The slip so far carries over: the budget is per stance, not per pivot.
                    let slip = anchor - start;
                    anchor = before + offsets(f - 1)[next];
                    start = anchor - slip;
                    pivot = next;
                }
                // Horizontally the pivot stays put; vertically it is pulled onto the ground when the
                // transferred foot is near it (fully within CONTACT_NEAR, not at all beyond CONTACT_FAR).
                let fk_point = fk_pos[f][leg.foot] + c[pivot];
                if f > s.first {
                    // A foot held only partly follows the transferred foot by the rest.
                    let moved = fk_point - (fk_pos[f - 1][leg.foot] + offsets(f - 1)[pivot]);
                    let free = 1.0 - hold[li][f];
                    anchor += Vec3::new(moved.x, 0.0, moved.z) * free;
                    // ...but by no more than the slip budget, the IK takes the rest.
                    let slip = anchor - start;
                    if slip.length() > SLIP_BUDGET {
                        anchor = start + slip * (SLIP_BUDGET / slip.length());
                    }
                }
                let height = fk_point.y - ground_y;
                let pull = if !root_placed {
                    ((CONTACT_FAR - height) / (CONTACT_FAR - CONTACT_NEAR)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let point = Vec3::new(anchor.x, fk_point.y - pull * height, anchor.z);
                goals[f] = Some(point - c[pivot]);
                weight[f] = 1.0;
            }
            let offset_at = |f: usize| goals[f].map(|g| g - fk_pos[f][leg.foot]);
            for k in 1..=BLEND_IN {
                let Some(f) = s.first.checked_sub(k) else {
                    break;
                };
                let w = 1.0 - k as f32 / (BLEND_IN + 1) as f32;
                if w > weight[f] {
                    weight[f] = w;
                    blend[li][f] = offset_at(s.first).map(|d| d * w);
                }
            }
            for k in 1..=BLEND_OUT {
                let f = s.last + k;
                if f >= frames {
                    break;
                }
                let w = 1.0 - k as f32 / (BLEND_OUT + 1) as f32;
                if w > weight[f] {
                    weight[f] = w;
                    blend[li][f] = offset_at(s.last).map(|d| d * w);
                }
            }
        }
    }
    // 2. Pelvis drop: lower the root where a stance (or blend) goal is beyond the leg's reach, smoothed.
    let mut drop = vec![0.0f32; frames];
    for (li, leg) in legs.iter().enumerate() {
        let (a, b) = lengths(leg);
        let reach = 0.999 * (a + b);
        for f in 0..frames {
            let goal = stance_goal[li][f].or_else(|| blend[li][f].map(|d| fk_pos[f][leg.foot] + d));
            let Some(goal) = goal else { continue };
            let d = goal - fk_pos[f][leg.thigh];
            // A leg as straight as the transferred one is within reach.
            let reach = reach.max((fk_pos[f][leg.foot] - fk_pos[f][leg.thigh]).length());
            let flat = Vec3::new(d.x, 0.0, d.z).length_squared();
            let vertical = (reach * reach - flat).max(0.0).sqrt();
            drop[f] = drop[f].max(-d.y - vertical);
        }
    }
    let window = 3usize;
    let widened: Vec<f32> = (0..frames)
        .map(|f| {
            let lo = f.saturating_sub(window);
            let hi = (f + window).min(frames - 1);
            drop[lo..=hi].iter().copied().fold(0.0, f32::max)
        })
        .collect();
    let smooth: Vec<f32> = (0..frames)
        .map(|f| {
            let lo = f.saturating_sub(window);
            let hi = (f + window).min(frames - 1);
            widened[lo..=hi].iter().sum::<f32>() / (hi - lo + 1) as f32
        })
        .collect();
    for (f, d) in smooth.iter().enumerate() {
        let d = d.max(drop[f]);
        root_positions[f].y -= d;
        report.pelvis_drop_m = report.pelvis_drop_m.max(d);
    }
    let pos: Vec<Vec<Vec3>> = worlds
        .iter()
        .zip(root_positions.iter())
        .map(|(w, r)| positions(tgt, w, *r))
        .collect();
    // 3. Goals everywhere (stance and blend goals stay where they are in the world; free feet move with the
    //    hip),
    //    ground clamp, two-bone IK.
    for (li, leg) in legs.iter().enumerate() {
        let (thigh_len, shin_len) = lengths(leg);
        for f in 0..frames {
            let c: Vec<Vec3> = leg
                .contacts
                .iter()
                .map(|v| worlds[f][leg.foot] * *v)
                .collect();
            let mut goal = stance_goal[li][f]
                .or_else(|| blend[li][f].map(|d| fk_pos[f][leg.foot] + d))
                .unwrap_or(pos[f][leg.foot]);
            let low = c.iter().map(|v| v.y).fold(f32::MAX, f32::min);
            if !root_placed && goal.y + low < ground_y {
                goal.y = ground_y - low;
            }
            if (goal - pos[f][leg.foot]).length() < 1e-7 {
                continue;
            }
            let hip = pos[f][leg.thigh];
            let knee_fk = pos[f][leg.shin];
            let (knee, reached, miss) = if root_placed {
                // Horizontal goals only: swing the whole leg about the hip, which keeps the knee angle
                // (a near-straight leg would need a large knee change for a small change of length).
                let ankle = pos[f][leg.foot];
                let length = (ankle - hip).length();
                let flat = Vec3::new(goal.x - hip.x, 0.0, goal.z - hip.z);
                let r = flat.length().min(length);
                let to = Vec3::new(goal.x, hip.y - (length * length - r * r).sqrt(), goal.z);
                let swing =
                    Quat::from_rotation_arc((ankle - hip).normalize(), (to - hip).normalize());
                let knee = hip + swing * (knee_fk - hip);
                let miss = Vec3::new(to.x - goal.x, 0.0, to.z - goal.z).length();
                (knee, to, miss)
            } else {
                let (knee, reached) = two_bone(hip, goal, thigh_len, shin_len, knee_fk - hip);
                (knee, reached, (reached - goal).length())
            };
            if miss > 1e-4 {
                report.unreachable += 1;
            }
            report.ik_residual_m = report.ik_residual_m.max(miss);
            let thigh_dir = knee_fk - hip;
            let shin_dir = pos[f][leg.foot] - knee_fk;
            let thigh_w = Quat::from_rotation_arc(thigh_dir.normalize(), (knee - hip).normalize())
                * worlds[f][leg.thigh];
            let shin_w =
                Quat::from_rotation_arc(shin_dir.normalize(), (reached - knee).normalize())
                    * worlds[f][leg.shin];
            driven[f][leg.thigh] = Some(thigh_w.normalize());
            driven[f][leg.shin] = Some(shin_w.normalize());
            driven[f][leg.foot] = Some(worlds[f][leg.foot]);
        }
    }
}

/// What an output file is, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// `.bvh`
    Bvh,
    /// `.gltf` (+ `.bin`)
    Gltf,
    /// `.glb`
    Glb,
    /// `.usda`
    Usda,
}

impl OutputFormat {
    /// The format of `path` by its extension.
    ///
    /// # Errors
    /// [`RetargetError::Extension`] for anything else.
    pub fn of(path: &Path) -> Result<OutputFormat, RetargetError> {
        match extension(path).as_str() {
            "bvh" => Ok(OutputFormat::Bvh),
            "gltf" => Ok(OutputFormat::Gltf),
            "glb" => Ok(OutputFormat::Glb),
            "usda" => Ok(OutputFormat::Usda),
            _ => Err(RetargetError::Extension {
                path: path.to_path_buf(),
                expected: "the output must be .bvh, .gltf, .glb or .usda",
            }),
        }
    }
}

/// Writes `result` (made for `rig`) to `output`: BVH in the rig's own units and channel layout (order
/// per joint) when the rig is a BVH (else centimetres and `Zrotation Xrotation Yrotation`), glTF as the rig's own document with the new animation when the rig is glTF (its mesh,
/// skin and materials kept) or as our skinned stick figure on the rig's hierarchy otherwise, USD with our
/// stick figure. BVH needs contiguous frames: frames missing from the motion are interpolated here, so
/// retarget a [`Motion::to_contiguous`] source for BVH (the command line does) to have the foot pass see
/// them too. Files are staged and moved into place only when complete; existing files are refused
/// unless `overwrite` is [`Overwrite::Force`]. Returns the files written.
///
/// # Errors
/// An unsupported extension, a writer's error, or an output error.
pub fn write_output(
    output: &Path,
    rig: &TargetRig,
    result: &Retargeted,
    overwrite: Overwrite,
) -> Result<Vec<PathBuf>, RetargetError> {
    let format = OutputFormat::of(output)?;
    let dir = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = output
        .file_name()
        .ok_or_else(|| RetargetError::Extension {
            path: output.to_path_buf(),
            expected: "the output must be a file name",
        })?
        .to_owned();
    let staged = StagedFiles::new(&dir, overwrite)?;
    let path = staged.path().join(&name);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RetargetError::Io {
            path: path.clone(),
            source: crate::output::explain_write_error(source),
        }
    };
    match format {
        OutputFormat::Bvh => {
            let per_metre = match &rig.source {
                RigSource::Bvh {
                    metres_per_unit, ..
                } => (1.0 / metres_per_unit) as f32,
                RigSource::Gltf { .. } => 100.0,
            };
            let skeleton = scaled(&result.skeleton, per_metre)?;
            let mut motion = result.motion.to_contiguous();
            for t in &mut motion.root_translation_m {
                *t *= per_metre;
            }
            let file = std::fs::File::create(&path).map_err(io(&path))?;
            let mut w = std::io::BufWriter::new(file);
            let options = BvhOptions {
                units: BvhUnits::Metres,
            };
            match &rig.source {
                // The rig's own channel layout (order per joint) and units.
                RigSource::Bvh { channels, .. } => {
                    bvh::write_with_channels(&mut w, &skeleton, &motion, &options, channels)?
                }
                RigSource::Gltf { .. } => bvh::write(&mut w, &skeleton, &motion, &options)?,
            }
            std::io::Write::flush(&mut w).map_err(io(&path))?;
        }
        OutputFormat::Gltf | OutputFormat::Glb => {
            let options = GltfOptions {
                binary: format == OutputFormat::Glb,
                animation_name: "retargeted".into(),
                ..GltfOptions::default()
            };
            match rig.source {
                RigSource::Gltf { .. } => gltf::rewrite_animation(
                    &rig.path,
                    &path,
                    &result.skeleton,
                    &result.motion,
                    &options,
                )?,
                RigSource::Bvh { .. } => {
                    gltf::write(&path, &result.skeleton, &result.motion, None, &options)?
                }
            }
        }
        OutputFormat::Usda => {
            let file = std::fs::File::create(&path).map_err(io(&path))?;
            let mut w = std::io::BufWriter::new(file);
            usd::write(
                &mut w,
                &result.skeleton,
                &result.motion,
                None,
                &UsdOptions::default(),
            )?;
            std::io::Write::flush(&mut w).map_err(io(&path))?;
        }
    }
    Ok(staged.commit()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_bone_reaches_and_bends_forward() {
        let hip = Vec3::new(0.0, 1.0, 0.0);
        let goal = Vec3::new(0.1, 0.2, 0.0);
        let (knee, reached) = two_bone(hip, goal, 0.45, 0.45, Vec3::X);
        assert!((reached - goal).length() < 1e-5);
        assert!(((knee - hip).length() - 0.45).abs() < 1e-5);
        assert!(((goal - knee).length() - 0.45).abs() < 1e-5);
        assert!(knee.x > 0.1, "knee forward: {knee}");
        // Out of reach: straight towards the goal.
        let (_, reached) = two_bone(hip, Vec3::new(0.0, -1.0, 0.0), 0.45, 0.45, Vec3::X);
        assert!((reached.y - 0.1).abs() < 1e-3);
    }

    #[test]
    fn chains() {
        assert_eq!(next_in_chain("thigh_l"), Some("shin_l"));
        assert_eq!(next_in_chain("foot_r"), Some("toe_r"));
        assert_eq!(next_in_chain("pelvis"), Some("spine"));
        assert_eq!(next_in_chain("toe_l"), None);
        assert_eq!(next_in_chain("head"), None);
    }
}
