//! Retargeting, step 5: the root from the feet (see the [module docs](super)). The stance phases from the
//! gait events, our own root with its foot slip removed, and the rig's root placed so that its planted
//! feet stay still with the bones as transferred, its stride scaled to ours times the leg-length scale.
//!
//! **In:** our rig and its world transforms, the [`Transfer`], the rig's [`Leg`]s and ground height, the
//! driven rotations and transferred root positions. **Out:** [`SourceRoot`] (our root and planted phases)
//! and the rig's root positions, planted phases and per-frame hold weights, with the [`Report`]'s numbers.

use glam::{Quat, Vec3};

use super::contact::{contact_locals, lowest};
use super::transfer::{compose, positions, world_of, Transfer};
use super::{side_index, Leg, Report, RetargetOptions, Stance};
use crate::exporters::{GaitEventKind, Motion, Side, Skeleton};
use crate::rig::Rig;

/// A stance foot whose lowest contact point is within this height of the ground (metres) is planted when
/// the root is placed from the feet (the same height under which the slide is measured).
const CONTACT_HOLD: f32 = 0.002;

/// Our rig's root as the retarget follows it.
pub(super) struct SourceRoot {
    /// World transforms of our rig per frame.
    pub worlds: Vec<Vec<(Quat, Vec3)>>,
    /// Our pelvis joint.
    pub pelvis: usize,
    /// The root per frame: the captured pelvis, or with `root_from_feet` the one that keeps our own planted
    /// feet still.
    pub root: Vec<Vec3>,
    /// Our planted phases (the stance phases, trimmed with `root_from_feet`).
    pub contacts: Vec<Stance>,
}

/// Our own contact points and the slip-corrected root; records our foot slip and the root's progression
/// against the captured one in `report`.
pub(super) fn source_root(
    source: &Rig,
    t: &Transfer,
    stances: &[Stance],
    options: &RetargetOptions,
    report: &mut Report,
) -> SourceRoot {
    let src = &source.skeleton;
    let frames = source.motion.frame_count();
    let src_pelvis = crate::rig::joints::PELVIS.index();
    let src_worlds: Vec<Vec<(Quat, Vec3)>> = (0..frames)
        .map(|f| world_of(src, &source.motion, f))
        .collect();
    let mut src_contacts = Vec::new();
    for side in ["l", "r"] {
        let foot = src.find(&format!("foot_{side}")).expect("our rig has feet");
        src_contacts.push((
            foot,
            contact_locals(src, &t.src_rest, &t.src_rest_world, &src_worlds[0], foot),
        ));
    }
    let captured_root: Vec<Vec3> = src_worlds.iter().map(|w| w[src_pelvis].1).collect();
    report.source_slip_m = source_slip(&src_worlds, &src_contacts, stances);
    let mut source_root = captured_root.clone();
    let mut source_contacts = stances.to_vec();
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
        let (placed, planted, _) = place_root(&rel, stances, src_ground, &captured_root);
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
    SourceRoot {
        worlds: src_worlds,
        pelvis: src_pelvis,
        root: source_root,
        contacts: source_contacts,
    }
}

/// The largest slip of our own planted foot's pivot (the lowest contact point) over the stance phases.
fn source_slip(
    src_worlds: &[Vec<(Quat, Vec3)>],
    src_contacts: &[(usize, (Vec<Vec3>, f32))],
    stances: &[Stance],
) -> f32 {
    let mut slip_max = 0.0f32;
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
                slip_max = slip_max.max(slip);
            }
        }
    }
    slip_max
}

/// The rig's root placed from its planted feet (with the bones as transferred), its progression scaled to
/// `scale` times our root's: the root positions, planted phases and per-frame hold weights.
pub(super) fn target_root(
    t: &Transfer,
    (legs, ground_y): (&[Leg; 2], f32),
    (driven_frames, root_positions): (&[Vec<Option<Quat>>], &[Vec3]),
    (stances, source_root, scale): (&[Stance], &[Vec3], f32),
    report: &mut Report,
) -> (Vec<Vec3>, Vec<Stance>, [Vec<f32>; 2]) {
    let frames = driven_frames.len();
    let root_rest = t.tgt_rest_world[0];
    // The root that keeps the rig's planted feet where they are, with the bones as transferred.
    let rel: Vec<[Vec<Vec3>; 2]> = driven_frames
        .iter()
        .map(|driven| foot_points(&t.tgt, root_rest, legs, driven))
        .collect();
    let (mut placed, planted, weights) = place_root(&rel, stances, ground_y, root_positions);
    // The rig's feet roll with their own shape (a heel behind the ankle, longer toes), so its
    // progression need not be the source's times the leg-length scale: scale it to that, and let the
    // stance legs swing by the little it takes (see `contact::foot_pass`).
    let net = |r: &[Vec3]| {
        let d = r[frames - 1] - r[0];
        Vec3::new(d.x, 0.0, d.z).length()
    };
    let (want, got) = (scale * net(source_root), net(&placed));
    if got > 1e-3 && want > 1e-3 {
        let k = want / got;
        report.stride_correction = k;
        let start = placed[0];
        for p in &mut placed {
            p.x = start.x + k * (p.x - start.x);
            p.z = start.z + k * (p.z - start.z);
        }
    }
    (placed, planted, weights)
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
pub(super) fn foot_points(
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
pub(super) fn lift(rel: &[Vec<Vec3>; 2], ground_y: f32) -> f32 {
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
pub(super) fn place_root(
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
