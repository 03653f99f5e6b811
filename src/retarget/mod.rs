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
mod contact;
mod rig_file;
mod root;
mod transfer;

use std::path::PathBuf;

use glam::{Quat, Vec3};
use thiserror::Error;

pub use bone_map::{BoneMapError, MapFile, Preset, ResolvedMap, JOINTS, REQUIRED};
pub use rig_file::{
    load_rig, write_output, write_output_with, OutputFormat, RigSource, RigUnits, TargetRig,
};
pub use root::stance_phases;

use self::transfer::{angle_deg, direction, world_of, Transfer};
use crate::exporters::{bvh, gltf, usd, Motion, Side, Skeleton};
use crate::output::OutputError;
use crate::rig::Rig;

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
    #[error("cannot write the BVH output")]
    Bvh(#[from] bvh::BvhError),
    /// Writing glTF.
    #[error("cannot write the glTF output")]
    Gltf(#[from] gltf::GltfError),
    /// Writing USD.
    #[error("cannot write the USD output")]
    Usd(#[from] usd::UsdError),
    /// Writing FBX (Blender's exporter).
    #[error(transparent)]
    Fbx(#[from] crate::output::fbx::FbxError),
    /// Staging or committing the output.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Creating an output file.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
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
    let t = Transfer::new(source, target, map)?;
    let scale = t.leg_scale(map)?;
    let (legs, ground_y) = contact::contact_legs(&t, source, map)?;
    let stances = stance_phases(&source.motion);
    let mut report = Report::default();
    let src = root::source_root(source, &t, &stances, options, &mut report);

    // Transfer, frame by frame.
    let root_rest = t.tgt_rest_world[0];
    let (mut driven_frames, mut root_positions) =
        t.frames(&src.worlds, &src.root, scale, src.pelvis);
    let mut contacts = stances.clone();
    let mut hold = [vec![0.0f32; frames], vec![0.0f32; frames]];
    for s in &stances {
        hold[side_index(s.side)][s.first..=s.last].fill(1.0);
    }
    if options.root_from_feet {
        (root_positions, contacts, hold) = root::target_root(
            &t,
            (&legs, ground_y),
            (&driven_frames, &root_positions),
            (&stances, &src.root, scale),
            &mut report,
        );
    }
    let fk_driven = driven_frames.clone();
    let fk_roots = root_positions.clone();
    if options.foot_ik {
        contact::foot_pass(
            &t.tgt,
            root_rest,
            &legs,
            &contacts,
            (ground_y, options.root_from_feet),
            &hold,
            &mut root_positions,
            &mut driven_frames,
            &mut report,
        );
        if options.root_from_feet {
            // A leg swung by the IK may have lowered its foot below the ground: lift the root over it.
            for (driven, root) in driven_frames.iter().zip(root_positions.iter_mut()) {
                let y = root::lift(
                    &root::foot_points(&t.tgt, root_rest, &legs, driven),
                    ground_y,
                );
                report.ik_lift_m = report.ik_lift_m.max(y - root.y);
                root.y = root.y.max(y);
            }
        }
    }

    let extras = serde_json::json!({
        "generator": format!("gaitcap {} retarget", env!("CARGO_PKG_VERSION")),
        "map": map.origin,
        "root_scale": scale,
        "foot_contact": if options.foot_ik { "stance IK and ground clamp" } else { "off" },
        "source": source.motion.extras,
    });
    let rigs = (target, &source.motion);
    let motion = t.to_motion(rigs, &driven_frames, &root_positions, extras.clone())?;
    let fk_motion = t.to_motion(rigs, &fk_driven, &fk_roots, extras)?;
    let mut result = Retargeted {
        skeleton: target.clone(),
        motion,
        fk_motion,
        map: map.clone(),
        bones: t.bones,
        facing: t.facing,
        scale,
        source_root_m: src.root,
        ground_y,
        legs,
        stances,
        contacts,
        source_contacts: src.contacts,
        report,
    };
    result.measure(source);
    Ok(result)
}

impl Retargeted {
    /// Fills in the report's direction errors, stance slide and lowest foot height.
    fn measure(&mut self, source: &Rig) {
        let fk = self.direction_errors(source, &self.fk_motion);
        let last = self.direction_errors(source, &self.motion);
        let ik_bones = ["thigh_l", "shin_l", "thigh_r", "shin_r"];
        self.report.fk_direction_error_deg = fk.iter().map(|e| e.1).fold(0.0, f32::max);
        self.report.direction_error_deg = last.iter().map(|e| e.1).fold(0.0, f32::max);
        self.report.non_ik_direction_error_deg = last
            .iter()
            .filter(|e| !ik_bones.contains(&e.0))
            .map(|e| e.1)
            .fold(0.0, f32::max);
        self.report.stance_slide_m = self
            .stance_slides(&self.motion, 0.002)
            .iter()
            .map(|s| s.1)
            .fold(0.0, f32::max);
        self.report.min_foot_height_m = self.min_foot_height(&self.motion);
    }
}
