//! The rig: a capture turned into an animated humanoid skeleton in metres, with the camera that maps it back
//! onto the source frames.
//!
//! In: a [`Capture`] (angles, 2-D joints, pelvis trajectory, subject height) and a [`RigConfig`]. Out: a
//! [`Rig`] holding `exporters::{Skeleton, Motion, Camera}`. Conventions (`docs/conventions.md`): metres, Y up,
//! right-handed, the walker moving along +X, so the walker's right side is +Z (forward x up). The side camera
//! sits on the near side: +Z (looking down -Z) for a left-to-right walker, whose near leg is the right one,
//! and -Z for a right-to-left walker. The projection is orthographic with the capture's pixel scale
//! (`height_m / height_px`), so every exported joint projects onto the capture's 2-D joint.
//!
//! The skeleton uses Winter's proportions ([`crate::body`]) scaled to the walker's height: root `pelvis`
//! (mid-hip), `spine`, `chest`, `neck`, `head`, and per side `shoulder`, `upper_arm`, `forearm`, `hand`,
//! `thigh` (at the hip joint), `shin` (knee), `foot` (ankle), `toe` (ball of the foot, tip at the toe tip).
//! Sagittal angles become rotations about Z: hip flexion +hip_deg, knee -knee_deg, ankle
//! +(ankle_deg - rest ankle angle); pelvic axial rotation is a rotation about +Y (right hip forward when
//! positive), compensated at the hips so the thighs stay in the sagittal plane the angles were measured in.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::analysis::events::{self, EventKind, Side};
use crate::body::body2d::LegGeometry;
use crate::body::PerLeg;
use crate::body::Proportions;
use crate::capture::{Capture, FrameRecord, LegRecord};
use crate::exporters::{Camera, GaitEvent, Joint, Motion, Pose, Projection, Skeleton};

/// What the arms do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Arms {
    /// Arms hang at rest (they are not measured).
    #[default]
    Rest,
    /// A normative arm swing in anti-phase with the legs, marked in the files as synthesised.
    Swing,
}

/// How to build the rig.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RigConfig {
    /// Arm motion.
    pub arms: Arms,
    /// Remove the root's horizontal motion (kept in [`Rig::root_curve_m`]) for game engines.
    pub in_place: bool,
    /// Cut one clean gait cycle (the detected period) and make it loop seamlessly.
    pub loop_cycle: bool,
    /// Body proportions (Winter's by default).
    pub proportions: Proportions,
}

/// A capture that cannot be rigged.
#[derive(Debug, Error)]
pub enum RigError {
    /// Nothing to animate.
    #[error("the capture has no frames in which the walker is in view; nothing to export")]
    NoFrames,
    /// Height or scale not usable.
    #[error(
        "the capture's subject height is {height_px} px / {height_m} m; both must be positive"
    )]
    BadScale {
        /// Height in pixels.
        height_px: f64,
        /// Height in metres.
        height_m: f64,
    },
    /// `--loop` needs a whole cycle.
    #[error("cannot cut a loop: {0}")]
    Loop(String),
    /// The exporters' types refused the data.
    #[error(transparent)]
    Skeleton(#[from] crate::exporters::SkeletonError),
    /// The exporters' types refused the motion.
    #[error(transparent)]
    Motion(#[from] crate::exporters::MotionError),
}

/// An animated skeleton with its camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// The skeleton in metres.
    pub skeleton: Skeleton,
    /// Its motion.
    pub motion: Motion,
    /// The camera that reprojects it onto the source frames (for the full root motion).
    pub camera: Camera,
    /// Root (pelvis) world position per motion frame, metres; with `in_place` the horizontal part of it is
    /// removed from the motion and kept here.
    pub root_curve_m: Vec<Vec3>,
    /// The joints whose motion is measured from the video (the pelvis and the legs down to the feet); the
    /// others are at rest or synthesised.
    pub measured_joints: Vec<JointId>,
}

/// A joint of the skeleton [`build`] makes: its place in [`Skeleton::joints`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(usize);

impl JointId {
    /// Its index in the skeleton's joints (and in each frame's rotations and confidences).
    pub const fn index(self) -> usize {
        self.0
    }

    /// The joint `k` links down the chain from this one (a chain's joints are stored in order: thigh, shin,
    /// foot, toe; shoulder, upper arm, forearm, hand).
    pub const fn down(self, k: usize) -> JointId {
        JointId(self.0 + k)
    }
}

/// Joint indices of the skeleton built by [`build`], for callers that need them.
pub mod joints {
    use super::JointId;

    /// Root: pelvis (mid-hip).
    pub const PELVIS: JointId = JointId(0);
    /// Lumbar spine.
    pub const SPINE: JointId = JointId(1);
    /// Chest.
    pub const CHEST: JointId = JointId(2);
    /// Neck base.
    pub const NECK: JointId = JointId(3);
    /// Head (skull base).
    pub const HEAD: JointId = JointId(4);
    /// First joint of the left arm chain (shoulder, upper arm, forearm, hand).
    pub const ARM_L: JointId = JointId(5);
    /// First joint of the right arm chain.
    pub const ARM_R: JointId = JointId(9);
    /// First joint of the left leg chain (thigh, shin, foot, toe).
    pub const LEG_L: JointId = JointId(13);
    /// First joint of the right leg chain.
    pub const LEG_R: JointId = JointId(17);
    /// Number of joints.
    pub const COUNT: usize = 21;
    /// The joints whose motion is measured: the pelvis, then each leg's thigh, shin and foot.
    pub const MEASURED: [JointId; 7] = [
        PELVIS,
        LEG_L,
        LEG_L.down(1),
        LEG_L.down(2),
        LEG_R,
        LEG_R.down(1),
        LEG_R.down(2),
    ];
}

/// Heights of the trunk joints above the floor, fractions of stature. Pelvis = hip joint height (Winter
/// 0.530); lumbar spine halfway to the chest; chest at nipple height (0.720); neck base halfway between
/// shoulder height (0.818) and chin (0.870); head joint at the chin's height (0.870), the skull above it.
const SPINE_H: f64 = 0.625;
const CHEST_H: f64 = 0.720;
const NECK_H: f64 = 0.844;
/// Fraction of the foot length from the ankle to the ball of the foot (metatarsal heads), of the part of the
/// foot forward of the ankle.
const BALL_FRACTION: f64 = 0.7;
/// Shoulder joints sit inside the biacromial breadth (0.259 H) by about an upper-arm radius each side.
const SHOULDER_INSET: f64 = 0.025;

fn skeleton(p: &Proportions, h: f64) -> Result<Skeleton, RigError> {
    let v = |x: f64, y: f64, z: f64| Vec3::new((x * h) as f32, (y * h) as f32, (z * h) as f32);
    let g = LegGeometry::new(p, 1.0);
    let fwd = (g.ankle_to_toe.powi(2) - p.ankle_height.powi(2)).sqrt();
    let mut j = vec![
        Joint::new("pelvis", None, v(0.0, p.hip_height, 0.0)),
        Joint::new("spine", Some(0), v(0.0, SPINE_H - p.hip_height, 0.0)),
        Joint::new("chest", Some(1), v(0.0, CHEST_H - SPINE_H, 0.0)),
        Joint::new("neck", Some(2), v(0.0, NECK_H - CHEST_H, 0.0)),
        Joint::new("head", Some(3), v(0.0, p.chin_height - NECK_H, 0.0)).with_tip(v(
            0.0,
            1.0 - p.chin_height,
            0.0,
        )),
    ];
    let half_shoulder = 0.5 * p.shoulder_width - SHOULDER_INSET;
    for (side, z) in [("l", -1.0), ("r", 1.0)] {
        let chest = 2;
        let base = j.len();
        j.push(Joint::new(
            format!("shoulder_{side}"),
            Some(chest),
            v(0.0, p.shoulder_height - CHEST_H - 0.02, z * 0.02),
        ));
        j.push(Joint::new(
            format!("upper_arm_{side}"),
            Some(base),
            v(0.0, 0.02, z * (half_shoulder - 0.02)),
        ));
        j.push(Joint::new(
            format!("forearm_{side}"),
            Some(base + 1),
            v(0.0, -p.upper_arm, 0.0),
        ));
        j.push(
            Joint::new(
                format!("hand_{side}"),
                Some(base + 2),
                v(0.0, -p.forearm, 0.0),
            )
            .with_tip(v(0.0, -p.hand, 0.0)),
        );
    }
    let half_hips = 0.5 * p.hip_joint_separation();
    for (side, z) in [("l", -1.0), ("r", 1.0)] {
        let base = j.len();
        j.push(Joint::new(
            format!("thigh_{side}"),
            Some(0),
            v(0.0, 0.0, z * half_hips),
        ));
        j.push(Joint::new(
            format!("shin_{side}"),
            Some(base),
            v(0.0, -p.thigh(), 0.0),
        ));
        j.push(Joint::new(
            format!("foot_{side}"),
            Some(base + 1),
            v(0.0, -p.shank(), 0.0),
        ));
        j.push(
            Joint::new(
                format!("toe_{side}"),
                Some(base + 2),
                v(BALL_FRACTION * fwd, -p.ankle_height, 0.0),
            )
            .with_tip(v((1.0 - BALL_FRACTION) * fwd, 0.0, 0.0)),
        );
    }
    Ok(Skeleton::new(j)?)
}

fn rot_z(deg: f64) -> Quat {
    Quat::from_rotation_z(deg.to_radians() as f32)
}

/// Normative shoulder swing: peak-to-peak about 30-35 deg at normal speed, in anti-phase with the thigh of
/// the same side (Murray et al. 1967 give about 32 deg of shoulder range at free speed); scale 0.75 of the
/// thigh's excursion gives that range for a typical 42 deg thigh range.
const ARM_SWING_PER_THIGH: f64 = 0.75;
/// Elbow flexion while walking: about 20 deg on average with about +-8 deg of swing (Murray et al. 1967).
const ELBOW_MEAN_DEG: f64 = 20.0;
const ELBOW_SWING_PER_THIGH: f64 = 0.4;

/// Builds the rig of a capture.
///
/// # Errors
/// If the capture has no frames or no usable scale, or `loop_cycle` is asked and no whole cycle is found.
pub fn build(capture: &Capture, cfg: &RigConfig) -> Result<Rig, RigError> {
    let frames = select_frames(capture, cfg)?;
    if frames.is_empty() {
        return Err(RigError::NoFrames);
    }
    let s = &capture.subject;
    if !(s.height_px > 0.0 && s.height_m > 0.0) {
        return Err(RigError::BadScale {
            height_px: s.height_px,
            height_m: s.height_m,
        });
    }
    let p = &cfg.proportions;
    let mpp = s.height_m / s.height_px;
    let dir = s.direction.sign();
    let skeleton = skeleton(p, s.height_m)?;
    let rest_ankle = LegGeometry::new(p, 1.0).ankle_offset_deg;

    // The ground line in the image: where the pelvis would be with straight, vertical legs is too high for
    // walking, so use the feet: the lowest foot point of each frame, its median over frames.
    let mut lows: Vec<f64> = capture
        .per_frame
        .iter()
        .map(|f| {
            f.legs
                .iter()
                .flat_map(|(_, l)| [l.joints_px.heel[1], l.joints_px.toe[1]])
                .fold(f64::MIN, f64::max)
        })
        .collect();
    lows.sort_by(f64::total_cmp);
    let ground_v = lows[lows.len() / 2];
    let u0 = frames[0].pelvis_px[0];
    let to_world = |px: [f64; 2]| {
        Vec3::new(
            (dir * (px[0] - u0) * mpp) as f32,
            ((ground_v - px[1]) * mpp) as f32,
            0.0,
        )
    };

    let n = skeleton.len();
    let mut rotations = Vec::with_capacity(frames.len() * n);
    let mut confidence = Vec::with_capacity(frames.len() * n);
    let mut root_curve = Vec::with_capacity(frames.len());
    let hip_mean: f64 = frames
        .iter()
        .flat_map(|f| [f.legs.left.hip_deg, f.legs.right.hip_deg])
        .sum::<f64>()
        / (2 * frames.len()) as f64;
    for f in &frames {
        let pelvis = Quat::from_rotation_y(f.pelvis_rotation_deg.to_radians() as f32);
        let mut r = vec![Quat::IDENTITY; n];
        r[joints::PELVIS.index()] = pelvis;
        let PerLeg { left, right } = f.legs.as_ref();
        let mut c = vec![0.0f32; n];
        let leg_conf = 0.5 * (left.confidence + right.confidence);
        c[joints::PELVIS.index()] = leg_conf as f32;
        for (base, leg) in [(joints::LEG_L, left), (joints::LEG_R, right)] {
            let base = base.index();
            r[base] = pelvis.inverse() * rot_z(leg.hip_deg);
            r[base + 1] = rot_z(-leg.knee_deg);
            r[base + 2] = rot_z(leg.ankle_deg - rest_ankle);
            for k in 0..3 {
                c[base + k] = leg.confidence as f32;
            }
        }
        if cfg.arms == Arms::Swing {
            // Each arm swings opposite to the thigh of its own side (the left arm forward with the right leg).
            for (base, leg) in [(joints::ARM_L, left), (joints::ARM_R, right)] {
                let base = base.index();
                let swing = -ARM_SWING_PER_THIGH * (leg.hip_deg - hip_mean);
                r[base + 1] = rot_z(swing);
                r[base + 2] = rot_z(ELBOW_MEAN_DEG + ELBOW_SWING_PER_THIGH * swing.max(0.0));
            }
        }
        rotations.extend(r);
        confidence.extend(c);
        root_curve.push(to_world(f.pelvis_px));
    }
    let rest_root = skeleton.joints()[0].offset_m;
    let root_translation: Vec<Vec3> = root_curve
        .iter()
        .map(|w| {
            let d = *w - rest_root;
            if cfg.in_place {
                Vec3::new(0.0, d.y, d.z)
            } else {
                d
            }
        })
        .collect();
    let frame_indices: Vec<u32> = frames.iter().map(|f| f.index as u32).collect();
    let events = events::detect(capture)
        .into_iter()
        .filter(|e| {
            let i = e.frame.round() as u32;
            frame_indices.first().is_some_and(|&a| i >= a)
                && frame_indices.last().is_some_and(|&b| i <= b)
        })
        .map(|e| GaitEvent {
            kind: e.kind,
            side: e.side,
            frame_index: e.frame.round() as u32,
        })
        .collect();
    let measured_names: Vec<&str> = joints::MEASURED
        .iter()
        .map(|j| skeleton.joints()[j.index()].name.as_str())
        .collect();
    let motion = Motion {
        fps: capture.source.fps,
        frame_indices,
        root_translation_m: root_translation,
        rotations,
        confidence: Some(confidence),
        events,
        extras: serde_json::json!({
            "generator": format!("gaitcap {}", env!("CARGO_PKG_VERSION")),
            "measured_joints": measured_names,
            "arms": match cfg.arms { Arms::Rest => "rest (not measured)", Arms::Swing => "synthesised (normative swing, not measured)" },
            "root_motion": if cfg.in_place { "removed (in place); see root curve" } else { "full" },
            "loop": cfg.loop_cycle,
            "height_m": s.height_m,
            "gait_period_frames": s.gait_period_frames,
        }),
    };
    motion.validate(n)?;
    let camera = camera(capture, mpp, dir, u0, ground_v);
    Ok(Rig {
        skeleton,
        motion,
        camera,
        root_curve_m: root_curve,
        measured_joints: joints::MEASURED.to_vec(),
    })
}

/// The orthographic side camera that maps world metres onto the source pixels.
fn camera(capture: &Capture, mpp: f64, dir: f64, u0: f64, ground_v: f64) -> Camera {
    let (w, h) = (
        f64::from(capture.source.width),
        f64::from(capture.source.height),
    );
    // Pixel (u, v) shows world X = dir (u - u0) mpp, Y = (ground_v - v) mpp; the image centre is the
    // camera's axis, 10 m from the walking plane (any distance works for an orthographic camera).
    let distance = 10.0f32;
    let centre_x = dir * (0.5 * w - u0) * mpp;
    let centre_y = (ground_v - 0.5 * h) * mpp;
    let (z, rotation) = if dir > 0.0 {
        (distance, Quat::IDENTITY)
    } else {
        (-distance, Quat::from_rotation_y(std::f32::consts::PI))
    };
    Camera {
        image_width: capture.source.width,
        image_height: capture.source.height,
        projection: Projection::Orthographic {
            metres_per_pixel: mpp,
        },
        world_from_camera: Pose {
            position: Vec3::new(centre_x as f32, centre_y as f32, z),
            rotation,
        },
        znear: 0.1,
        zfar: 100.0,
    }
}

/// The frames to animate: all captured ones, or one gait cycle for `--loop`.
fn select_frames(capture: &Capture, cfg: &RigConfig) -> Result<Vec<FrameRecord>, RigError> {
    if !cfg.loop_cycle {
        return Ok(capture.per_frame.clone());
    }
    loop_cycle(capture)
}

/// One gait cycle from a right heel strike, resampled to a whole number of frames and blended so that its
/// last frame flows into its first.
fn loop_cycle(capture: &Capture) -> Result<Vec<FrameRecord>, RigError> {
    let period = capture.subject.gait_period_frames;
    if period.is_nan() || period < 4.0 {
        return Err(RigError::Loop(format!(
            "gait period {period} frames is too short"
        )));
    }
    let strikes: Vec<f64> = events::detect(capture)
        .into_iter()
        .filter(|e| e.kind == EventKind::HeelStrike && e.side == Side::Right)
        .map(|e| e.frame)
        .collect();
    let covered = |a: f64, b: f64| {
        let (a, b) = (a.floor() as usize, b.ceil() as usize);
        (a..=b).all(|i| capture.frame(i).is_some())
    };
    let start = strikes
        .iter()
        .copied()
        .find(|&t| covered(t, t + period))
        .ok_or_else(|| {
            RigError::Loop(format!(
                "no right heel strike is followed by a whole captured cycle of {period:.1} frames"
            ))
        })?;
    let n = period.round() as usize;
    let sample = |t: f64| -> FrameRecord {
        let i = t.floor() as usize;
        let a = capture.frame(i).expect("covered");
        let b = capture.frame(i + 1).unwrap_or(a);
        lerp_frame(a, b, t - i as f64)
    };
    let first = sample(start);
    let last = sample(start + period);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let u = k as f64 / n as f64;
        let mut f = sample(start + u * period);
        // Remove the mismatch between the cycle's end and its start linearly over the cycle, so frame n (not
        // written) would equal frame 0: a seamless loop. The forward progression of the pelvis is kept.
        let mismatch = diff_frame(&last, &first);
        add_frame(&mut f, &mismatch, -u);
        f.index = first.index + k;
        out.push(f);
    }
    Ok(out)
}

fn map_leg(l: &LegRecord, m: &LegRecord, f: impl Fn(f64, f64) -> f64) -> LegRecord {
    let p = |a: [f64; 2], b: [f64; 2]| [f(a[0], b[0]), f(a[1], b[1])];
    let mut out = l.clone();
    out.hip_deg = f(l.hip_deg, m.hip_deg);
    out.knee_deg = f(l.knee_deg, m.knee_deg);
    out.ankle_deg = f(l.ankle_deg, m.ankle_deg);
    out.confidence = f(l.confidence, m.confidence);
    let (a, b) = (&l.joints_px, &m.joints_px);
    out.joints_px.hip = p(a.hip, b.hip);
    out.joints_px.knee = p(a.knee, b.knee);
    out.joints_px.ankle = p(a.ankle, b.ankle);
    out.joints_px.heel = p(a.heel, b.heel);
    out.joints_px.toe = p(a.toe, b.toe);
    out
}

fn combine(a: &FrameRecord, b: &FrameRecord, f: impl Fn(f64, f64) -> f64 + Copy) -> FrameRecord {
    let mut out = a.clone();
    out.pelvis_px = [
        f(a.pelvis_px[0], b.pelvis_px[0]),
        f(a.pelvis_px[1], b.pelvis_px[1]),
    ];
    out.pelvis_rotation_deg = f(a.pelvis_rotation_deg, b.pelvis_rotation_deg);
    out.legs.left = map_leg(&a.legs.left, &b.legs.left, f);
    out.legs.right = map_leg(&a.legs.right, &b.legs.right, f);
    out
}

fn lerp_frame(a: &FrameRecord, b: &FrameRecord, t: f64) -> FrameRecord {
    combine(a, b, |x, y| x + (y - x) * t)
}

fn diff_frame(a: &FrameRecord, b: &FrameRecord) -> FrameRecord {
    let mut d = combine(a, b, |x, y| x - y);
    // Keep the forward progression: remove the pelvis's horizontal travel from every x.
    let travel = d.pelvis_px[0];
    d.pelvis_px[0] = 0.0;
    for leg in [&mut d.legs.left, &mut d.legs.right] {
        for p in leg.joints_px.points_mut() {
            p[0] -= travel;
        }
    }
    d.legs.left.confidence = 0.0;
    d.legs.right.confidence = 0.0;
    d
}

fn add_frame(f: &mut FrameRecord, d: &FrameRecord, scale: f64) {
    *f = combine(f, d, |x, y| x + scale * y);
}

#[cfg(any(test, feature = "fixtures"))]
#[doc(hidden)]
pub mod fixture;
#[cfg(test)]
mod tests;
