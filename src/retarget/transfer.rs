//! Retargeting, steps 2-4 and the way back: the rig turned to face our frame, every mapped bone's rest
//! alignment, the world-space rotation transfer `W_tgt(t) = W_src(t) · C_k`, and the rig's own motion from
//! the transferred world rotations (see the [module docs](super)).
//!
//! **In:** our rig ([`Rig`]), the target [`Skeleton`] and the [`ResolvedMap`]. **Out:** a [`Transfer`]:
//! the facing rotation `F`, the aligned target, the rest poses of both rigs, the [`MappedBone`]s and their
//! carry rotations `C_k = W_src_rest⁻¹ · O_k · W_tgt_rest`; then per frame the driven world rotations, and
//! at the end the [`Motion`] on the target.

use glam::{Mat3, Quat, Vec3};

use super::{BoneEnd, MappedBone, ResolvedMap, RetargetError, JOINTS};
use crate::exporters::{Motion, Skeleton};
use crate::rig::{joints, Rig};

/// The rigs aligned and the bones mapped.
pub(super) struct Transfer {
    /// Rotation from the rig's frame to ours.
    pub facing: Quat,
    /// The target with its root turned by [`Self::facing`].
    pub tgt: Skeleton,
    /// The aligned target's rest world rotations.
    pub tgt_rest_world: Vec<Quat>,
    /// The aligned target's rest joint positions.
    pub tgt_rest: Vec<Vec3>,
    /// Our rig's rest world rotations.
    pub src_rest_world: Vec<Quat>,
    /// Our rig's rest joint positions.
    pub src_rest: Vec<Vec3>,
    /// The mapped bones.
    pub bones: Vec<MappedBone>,
    /// Each mapped bone's carry rotation `C_k`.
    pub carry: Vec<Quat>,
    /// The target's pelvis joint.
    pub pelvis: usize,
}

/// The target joint mapped to our joint `name`, or an error naming it.
pub(super) fn need(map: &ResolvedMap, name: &str) -> Result<usize, RetargetError> {
    map.target_of(name)
        .ok_or_else(|| RetargetError::Legs(format!("`{name}` is not mapped")))
}

impl Transfer {
    /// Faces the target, aligns it and maps the bones.
    ///
    /// # Errors
    /// [`RetargetError::Legs`] when a leg joint is not mapped or the thighs coincide.
    pub fn new(source: &Rig, target: &Skeleton, map: &ResolvedMap) -> Result<Self, RetargetError> {
        let facing = facing(target, map)?;
        // The aligned target: the root turned by F.
        let mut aligned_joints = target.joints().to_vec();
        aligned_joints[0].offset_m = facing * aligned_joints[0].offset_m;
        aligned_joints[0].rest_rotation = (facing * aligned_joints[0].rest_rotation).normalize();
        let tgt = Skeleton::new(aligned_joints)?;
        let rest_rotations = |s: &Skeleton| -> Vec<Quat> {
            s.rest_world()
                .iter()
                .map(|t| t.to_scale_rotation_translation().1)
                .collect()
        };
        let src = &source.skeleton;
        let (tgt_rest_world, tgt_rest) = (rest_rotations(&tgt), tgt.rest_positions());
        let (src_rest_world, src_rest) = (rest_rotations(src), src.rest_positions());
        let bones = map_bones(src, &tgt, &tgt_rest, map);
        let carry = carry(
            &bones,
            (&src_rest_world, &src_rest),
            (&tgt_rest_world, &tgt_rest),
        );
        Ok(Self {
            facing,
            tgt,
            tgt_rest_world,
            tgt_rest,
            src_rest_world,
            src_rest,
            bones,
            carry,
            pelvis: need(map, "pelvis")?,
        })
    }

    /// `s = leg_tgt / leg_src`: the ratio of the rigs' leg lengths (hip -> knee -> ankle, both legs).
    ///
    /// # Errors
    /// [`RetargetError::Legs`] when a leg joint is not mapped or the target's legs have no length.
    pub fn leg_scale(&self, map: &ResolvedMap) -> Result<f32, RetargetError> {
        let leg_len = |skel_rest: &[Vec3], t: usize, s: usize, f: usize| {
            (skel_rest[s] - skel_rest[t]).length() + (skel_rest[f] - skel_rest[s]).length()
        };
        let mut tgt_leg = 0.0;
        let mut src_leg = 0.0;
        for side in ["l", "r"] {
            let j = |n: &str| format!("{n}_{side}");
            tgt_leg += leg_len(
                &self.tgt_rest,
                need(map, &j("thigh"))?,
                need(map, &j("shin"))?,
                need(map, &j("foot"))?,
            );
            let thigh = if side == "l" {
                joints::LEG_L
            } else {
                joints::LEG_R
            };
            src_leg += leg_len(
                &self.src_rest,
                thigh.index(),
                thigh.down(1).index(),
                thigh.down(2).index(),
            );
        }
        if tgt_leg <= 1e-6 {
            return Err(RetargetError::Legs("the legs have zero length".into()));
        }
        Ok(tgt_leg / src_leg)
    }

    /// The target's driven world rotations for our rig's world transforms `sw` of one frame.
    pub fn driven(&self, sw: &[(Quat, Vec3)]) -> Vec<Option<Quat>> {
        let mut driven = vec![None; self.tgt.len()];
        for (b, c) in self.bones.iter().zip(&self.carry) {
            driven[b.target] = Some((sw[b.source].0 * *c).normalize());
        }
        driven
    }

    /// Every frame's driven rotations, and the root position that puts the target's pelvis at our
    /// `source_root` scaled by `scale` about the rest pelvises.
    pub fn frames(
        &self,
        src_worlds: &[Vec<(Quat, Vec3)>],
        source_root: &[Vec3],
        scale: f32,
        src_pelvis: usize,
    ) -> (Vec<Vec<Option<Quat>>>, Vec<Vec3>) {
        let root_rest = self.tgt_rest_world[0];
        let frames = src_worlds.len();
        let mut driven_frames: Vec<Vec<Option<Quat>>> = Vec::with_capacity(frames);
        let mut root_positions: Vec<Vec3> = Vec::with_capacity(frames);
        for f in 0..frames {
            let driven = self.driven(&src_worlds[f]);
            let world = compose(&self.tgt, root_rest, &driven);
            let at_zero = positions(&self.tgt, &world, self.tgt.joints()[0].offset_m);
            let desired =
                self.tgt_rest[self.pelvis] + scale * (source_root[f] - self.src_rest[src_pelvis]);
            root_positions.push(self.tgt.joints()[0].offset_m + desired - at_zero[self.pelvis]);
            driven_frames.push(driven);
        }
        (driven_frames, root_positions)
    }

    /// The target's motion from the driven rotations and root positions: back to the rig's own frame, where
    /// only the root changes.
    ///
    /// # Errors
    /// When the motion does not fit the target (it always does; checked as every motion is).
    pub fn to_motion(
        &self,
        (target, source): (&Skeleton, &Motion),
        driven: &[Vec<Option<Quat>>],
        roots: &[Vec3],
        extras: serde_json::Value,
    ) -> Result<Motion, RetargetError> {
        let (frames, n) = (driven.len(), self.tgt.len());
        let root_rest = self.tgt_rest_world[0];
        let mut rotations = Vec::with_capacity(frames * n);
        let mut root_translation = Vec::with_capacity(frames);
        let own_offset = target.joints()[0].offset_m;
        for f in 0..frames {
            let world = compose(&self.tgt, root_rest, &driven[f]);
            for (k, j) in self.tgt.joints().iter().enumerate() {
                let local = match j.parent {
                    Some(p) => world[p].inverse() * world[k],
                    None => self.facing.inverse() * world[k],
                };
                rotations.push(local.normalize());
            }
            root_translation.push(self.facing.inverse() * roots[f] - own_offset);
        }
        let motion = Motion {
            fps: source.fps,
            frame_indices: source.frame_indices.clone(),
            root_translation_m: root_translation,
            rotations,
            confidence: None,
            events: source.events.clone(),
            extras,
        };
        motion.validate(n)?;
        Ok(motion)
    }
}

/// Facing: up = the principal axis nearest feet -> pelvis, right = left thigh -> right thigh; the rotation
/// from the rig's frame to ours (walker along +X, Y up, right side +Z).
fn facing(target: &Skeleton, map: &ResolvedMap) -> Result<Quat, RetargetError> {
    let rest_own = target.rest_positions();
    let pelvis_t = need(map, "pelvis")?;
    let feet_mid = 0.5 * (rest_own[need(map, "foot_l")?] + rest_own[need(map, "foot_r")?]);
    let up_raw = rest_own[pelvis_t] - feet_mid;
    let up = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z]
        .into_iter()
        .max_by(|a, b| a.dot(up_raw).total_cmp(&b.dot(up_raw)))
        .expect("axes");
    let right_raw = rest_own[need(map, "thigh_r")?] - rest_own[need(map, "thigh_l")?];
    let right = (right_raw - up * right_raw.dot(up)).normalize_or_zero();
    if right == Vec3::ZERO {
        return Err(RetargetError::Legs(
            "the left and right thighs are at the same place across the body".into(),
        ));
    }
    let forward = up.cross(right);
    Ok(Quat::from_mat3(&Mat3::from_cols(forward, up, right).transpose()).normalize())
}

/// The mapped bones and their ends on both rigs.
fn map_bones(
    src: &Skeleton,
    tgt: &Skeleton,
    tgt_rest: &[Vec3],
    map: &ResolvedMap,
) -> Vec<MappedBone> {
    let src_index = |name: &str| src.find(name);
    let tgt_of = |name: &str| map.target_of(name);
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
                if is_ancestor(tgt, pair.target, c)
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
            (source_end, own_end(tgt, pair.target))
        });
        bones.push(MappedBone {
            name,
            source: s,
            source_end,
            target: pair.target,
            target_end,
        });
    }
    bones
}

/// Rest alignment: `W_tgt(t) = W_src(t) · W_src_rest⁻¹ · O_k · W_tgt_rest = W_src(t) · C_k`, where `O_k`
/// swings the rig's rest bone direction onto ours.
fn carry(
    bones: &[MappedBone],
    (src_rest_world, src_rest): (&[Quat], &[Vec3]),
    (tgt_rest_world, tgt_rest): (&[Quat], &[Vec3]),
) -> Vec<Quat> {
    let pairs = |w: &[Quat], p: &[Vec3]| -> Vec<(Quat, Vec3)> {
        w.iter().copied().zip(p.iter().copied()).collect()
    };
    let src_rest_pairs = pairs(src_rest_world, src_rest);
    let tgt_rest_pairs = pairs(tgt_rest_world, tgt_rest);
    bones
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
        .collect()
}

pub(super) fn world_of(skeleton: &Skeleton, motion: &Motion, f: usize) -> Vec<(Quat, Vec3)> {
    skeleton
        .world_transforms(motion, f)
        .iter()
        .map(|t| {
            let (_, r, p) = t.to_scale_rotation_translation();
            (r, p)
        })
        .collect()
}

pub(super) fn direction(world: &[(Quat, Vec3)], joint: usize, end: BoneEnd) -> Vec3 {
    match end {
        BoneEnd::Joint(e) => world[e].1 - world[joint].1,
        BoneEnd::Local(v) => world[joint].0 * v,
    }
}

pub(super) fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// The joint after ours along its chain, whose head ends our bone.
pub(super) fn next_in_chain(name: &str) -> Option<&'static str> {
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

pub(super) fn is_ancestor(skeleton: &Skeleton, ancestor: usize, mut joint: usize) -> bool {
    while let Some(p) = skeleton.joints()[joint].parent {
        if p == ancestor {
            return true;
        }
        joint = p;
    }
    false
}

/// A bone's own end when the map gives none: the mean of its children's offsets, or its tip.
pub(super) fn own_end(skeleton: &Skeleton, k: usize) -> BoneEnd {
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
pub(super) fn compose(skeleton: &Skeleton, root_rest: Quat, driven: &[Option<Quat>]) -> Vec<Quat> {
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
pub(super) fn positions(skeleton: &Skeleton, world: &[Quat], root_position: Vec3) -> Vec<Vec3> {
    let mut p: Vec<Vec3> = Vec::with_capacity(skeleton.len());
    for j in skeleton.joints() {
        p.push(match j.parent {
            Some(q) => p[q] + world[q] * j.offset_m,
            None => root_position,
        });
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains() {
        assert_eq!(next_in_chain("thigh_l"), Some("shin_l"));
        assert_eq!(next_in_chain("foot_r"), Some("toe_r"));
        assert_eq!(next_in_chain("pelvis"), Some("spine"));
        assert_eq!(next_in_chain("toe_l"), None);
        assert_eq!(next_in_chain("head"), None);
    }
}
