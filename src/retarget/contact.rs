//! Retargeting, step 6: foot contact (see the [module docs](super)). The rig's foot contact points, and
//! the post-pass that holds planted feet where the root could not: stance goals with a rolling pivot,
//! the pelvis lowered where a goal is out of reach, and the legs brought to their goals by a swing about the
//! hip (root placed from the feet) or two-bone IK.
//!
//! **In:** the [`Transfer`], the planted phases ([`Stance`]) and how firmly each foot is held, the driven
//! rotations and root positions of every frame. **Out:** the same, with the legs and root adjusted, and the
//! [`Report`]'s contact numbers.

use glam::{Quat, Vec3};

use super::transfer::{compose, is_ancestor, need, positions, world_of, Transfer};
use super::{joint_suffix, Report, ResolvedMap, RetargetError, RigLeg, Stance};
use crate::body::{Leg, PerLeg};
use crate::exporters::Skeleton;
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

/// Each leg of the rig with its foot's contact points in the foot's frame, and the ground height: the
/// lowest rest contact point of either foot, on which both heel points are then put.
///
/// # Errors
/// [`RetargetError::Legs`] when a leg joint is not mapped.
pub(super) fn contact_legs(
    t: &Transfer,
    source: &Rig,
    map: &ResolvedMap,
) -> Result<(PerLeg<RigLeg>, f32), RetargetError> {
    let mut ground_y = f32::MAX;
    // The feet as the transfer poses them (the first frame; the toe keeps that pose relative to the foot).
    let first_pose: Vec<(Quat, Vec3)> = {
        let sw = world_of(&source.skeleton, &source.motion, 0);
        let world = compose(&t.tgt, t.tgt_rest_world[0], &t.driven(&sw));
        let pos = positions(&t.tgt, &world, t.tgt.joints()[0].offset_m);
        world.into_iter().zip(pos).collect()
    };
    let mut rig_leg = |leg: Leg| -> Result<RigLeg, RetargetError> {
        let s = joint_suffix(leg);
        let foot = need(map, &format!("foot_{s}"))?;
        let (contacts, ground) =
            contact_locals(&t.tgt, &t.tgt_rest, &t.tgt_rest_world, &first_pose, foot);
        ground_y = ground_y.min(ground);
        Ok(RigLeg {
            thigh: need(map, &format!("thigh_{s}"))?,
            shin: need(map, &format!("shin_{s}"))?,
            foot,
            contacts,
        })
    };
    let left = rig_leg(Leg::Left)?;
    let right = rig_leg(Leg::Right)?;
    // The heel point sits on the common ground.
    let legs = PerLeg::new(left, right).map(|mut leg| {
        let foot_rest = t.tgt_rest[leg.foot];
        let heel = Vec3::new(foot_rest.x, ground_y, foot_rest.z);
        leg.contacts[0] = t.tgt_rest_world[leg.foot].inverse() * (heel - foot_rest);
        leg
    });
    Ok((legs, ground_y))
}

/// The foot's contact points in its own frame and the rest sole height (the lowest of them at rest): the
/// heel point on the sole under the ankle (from the rest pose), then the head of every joint below the foot
/// and the end of every leaf below it that the file gives (BVH End Site), or the foot's own tip when it has
/// no children, taken at `pose` (world
/// rotations and positions of a transferred frame: the toe's rotation relative to the foot there is the
/// one the transfer keeps in every frame).
pub(super) fn contact_locals(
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
pub(super) fn lowest(points: &[Vec3]) -> usize {
    (0..points.len())
        .min_by(|&a, &b| points[a].y.total_cmp(&points[b].y))
        .expect("at least one point")
}

/// Two-bone IK: the knee for a hip at `hip`, an ankle goal `goal`, bone lengths `a` (thigh) and `b` (shin),
/// bending towards `pole` (a direction from the hip). Returns (knee, ankle reached).
pub(super) fn two_bone(hip: Vec3, goal: Vec3, a: f32, b: f32, pole: Vec3) -> (Vec3, Vec3) {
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

/// The rig posed by the transfer, as the foot pass needs it.
struct Posed<'a> {
    tgt: &'a Skeleton,
    legs: &'a PerLeg<RigLeg>,
    /// World rotations per frame.
    worlds: Vec<Vec<Quat>>,
    /// Joint positions per frame, with the roots as transferred.
    fk_pos: Vec<Vec<Vec3>>,
    /// Rest joint positions.
    rest: Vec<Vec3>,
}

impl Posed<'_> {
    fn lengths(&self, leg: &RigLeg) -> (f32, f32) {
        (
            (self.rest[leg.shin] - self.rest[leg.thigh]).length(),
            (self.rest[leg.foot] - self.rest[leg.shin]).length(),
        )
    }

    /// The foot's contact points relative to the foot joint, in the world, at frame `f`.
    fn offsets(&self, leg: &RigLeg, f: usize) -> Vec<Vec3> {
        leg.contacts
            .iter()
            .map(|c| self.worlds[f][leg.foot] * *c)
            .collect()
    }
}

/// Per leg and frame: the stance goal of the ankle, and the blend offset from the transferred ankle.
type Goals = (PerLeg<Vec<Option<Vec3>>>, PerLeg<Vec<Option<Vec3>>>);

/// The foot-contact pass (see the [module docs](super)): rolling contact over the planted phases `stances`,
/// held by `hold` (per leg and frame, 1 = fully; the rest follows the transferred foot, within
/// [`SLIP_BUDGET`]); with `root_placed`, horizontal goals reached by a swing of the leg about the hip,
/// otherwise goals pulled onto the ground, pelvis drop where a goal is out of reach, ground clamp and
/// two-bone IK.
#[allow(clippy::too_many_arguments)]
pub(super) fn foot_pass(
    tgt: &Skeleton,
    root_rest: Quat,
    legs: &PerLeg<RigLeg>,
    stances: &[Stance],
    (ground_y, root_placed): (f32, bool),
    hold: &PerLeg<Vec<f32>>,
    root_positions: &mut [Vec3],
    driven: &mut [Vec<Option<Quat>>],
    report: &mut Report,
) {
    let worlds: Vec<Vec<Quat>> = driven.iter().map(|d| compose(tgt, root_rest, d)).collect();
    let fk_pos: Vec<Vec<Vec3>> = worlds
        .iter()
        .zip(root_positions.iter())
        .map(|(w, r)| positions(tgt, w, *r))
        .collect();
    let posed = Posed {
        tgt,
        legs,
        worlds,
        fk_pos,
        rest: tgt.rest_positions(),
    };
    let goals = stance_goals(&posed, stances, (ground_y, root_placed), hold);
    pelvis_drop(&posed, &goals, root_positions, report);
    reach_goals(
        &posed,
        &goals,
        (ground_y, root_placed),
        root_positions,
        driven,
        report,
    );
}

/// 1. Stance goals (world ankle positions), blended in and out as offsets from the transferred ankle.
fn stance_goals(
    p: &Posed<'_>,
    stances: &[Stance],
    (ground_y, root_placed): (f32, bool),
    hold: &PerLeg<Vec<f32>>,
) -> Goals {
    let frames = p.worlds.len();
    let fk_pos = &p.fk_pos;
    let mut stance_goal: PerLeg<Vec<Option<Vec3>>> = PerLeg::from_fn(|_| vec![None; frames]);
    let mut blend: PerLeg<Vec<Option<Vec3>>> = PerLeg::from_fn(|_| vec![None; frames]);
    for (side, leg) in p.legs.iter() {
        let offsets = |f: usize| p.offsets(leg, f);
        let goals = &mut stance_goal[side];
        let mut weight = vec![0.0f32; frames];
        for s in stances.iter().filter(|s| Leg::from(s.side) == side) {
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
                    let free = 1.0 - hold[side][f];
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
            blend_edges(
                s,
                goals,
                &fk_pos_foot(fk_pos, leg),
                &mut weight,
                &mut blend[side],
            );
        }
    }
    (stance_goal, blend)
}

fn fk_pos_foot(fk_pos: &[Vec<Vec3>], leg: &RigLeg) -> Vec<Vec3> {
    fk_pos.iter().map(|p| p[leg.foot]).collect()
}

/// The goal offset of stance `s` blended in over [`BLEND_IN`] frames before it and out over [`BLEND_OUT`]
/// after, where no stronger weight is there already.
fn blend_edges(
    s: &Stance,
    goals: &[Option<Vec3>],
    fk_foot: &[Vec3],
    weight: &mut [f32],
    blend: &mut [Option<Vec3>],
) {
    let frames = goals.len();
    let offset_at = |f: usize| goals[f].map(|g| g - fk_foot[f]);
    for k in 1..=BLEND_IN {
        let Some(f) = s.first.checked_sub(k) else {
            break;
        };
        let w = 1.0 - k as f32 / (BLEND_IN + 1) as f32;
        if w > weight[f] {
            weight[f] = w;
            blend[f] = offset_at(s.first).map(|d| d * w);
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
            blend[f] = offset_at(s.last).map(|d| d * w);
        }
    }
}

/// 2. Pelvis drop: lower the root where a stance (or blend) goal is beyond the leg's reach, smoothed.
fn pelvis_drop(p: &Posed<'_>, goals: &Goals, root_positions: &mut [Vec3], report: &mut Report) {
    let (stance_goal, blend) = goals;
    let (frames, fk_pos) = (p.worlds.len(), &p.fk_pos);
    let mut drop = vec![0.0f32; frames];
    for (side, leg) in p.legs.iter() {
        let (a, b) = p.lengths(leg);
        let reach = 0.999 * (a + b);
        for f in 0..frames {
            let goal =
                stance_goal[side][f].or_else(|| blend[side][f].map(|d| fk_pos[f][leg.foot] + d));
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
}

/// 3. Goals everywhere (stance and blend goals stay where they are in the world; free feet move with the
///    hip), ground clamp, and the legs brought to them.
fn reach_goals(
    p: &Posed<'_>,
    (stance_goal, blend): &Goals,
    (ground_y, root_placed): (f32, bool),
    root_positions: &[Vec3],
    driven: &mut [Vec<Option<Quat>>],
    report: &mut Report,
) {
    let (frames, fk_pos, worlds) = (p.worlds.len(), &p.fk_pos, &p.worlds);
    let pos: Vec<Vec<Vec3>> = worlds
        .iter()
        .zip(root_positions.iter())
        .map(|(w, r)| positions(p.tgt, w, *r))
        .collect();
    for (side, leg) in p.legs.iter() {
        let (thigh_len, shin_len) = p.lengths(leg);
        for f in 0..frames {
            let c = p.offsets(leg, f);
            let mut goal = stance_goal[side][f]
                .or_else(|| blend[side][f].map(|d| fk_pos[f][leg.foot] + d))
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
                swing_to(hip, knee_fk, pos[f][leg.foot], goal)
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

/// Horizontal goals only: the whole leg swung about the hip, which keeps the knee angle (a near-straight
/// leg would need a large knee change for a small change of length). Returns (knee, ankle, horizontal miss).
fn swing_to(hip: Vec3, knee_fk: Vec3, ankle: Vec3, goal: Vec3) -> (Vec3, Vec3, f32) {
    let length = (ankle - hip).length();
    let flat = Vec3::new(goal.x - hip.x, 0.0, goal.z - hip.z);
    let r = flat.length().min(length);
    let to = Vec3::new(goal.x, hip.y - (length * length - r * r).sqrt(), goal.z);
    let swing = Quat::from_rotation_arc((ankle - hip).normalize(), (to - hip).normalize());
    let knee = hip + swing * (knee_fk - hip);
    let miss = Vec3::new(to.x - goal.x, 0.0, to.z - goal.z).length();
    (knee, to, miss)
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
}
