//! A fixed, fully known capture for tests and golden files.

use glam::DVec2;

use crate::body::angles::leg_angles;
use crate::body::body2d::{hip_positions, leg_joints, LegGeometry};
use crate::body::Direction;
use crate::body::WINTER;
use crate::capture::Extras;
use crate::capture::{Capture, FrameRecord, LegRecord, Source, Subject, CAPTURE_FORMAT};
use crate::model::normative::NormativeCurves;

/// A capture whose 2-D joints are the forward kinematics of the normative mean angles, made exactly as the
/// capture stage makes its joints: a walker 300 px tall in a 720 x 576 frame, moving at 6 px/frame with a
/// 27-frame gait period, frames `skip` left out. A fixture for tests and golden files, not a measurement.
pub fn normative_capture(direction: Direction, frames: usize, skip: &[usize]) -> Capture {
    let curves = NormativeCurves::embedded();
    let (height_px, period, v) = (300.0, 27.0, 6.0 * direction.sign());
    let g = LegGeometry::new(&WINTER, height_px);
    let sep = WINTER.hip_joint_separation() * height_px;
    let per_frame = (0..frames)
        .filter(|i| !skip.contains(i))
        .map(|i| {
            let t = i as f64;
            let phase = t / period + 0.1;
            let pelvis = DVec2::new(
                200.0 + v * t,
                250.0 + 3.0 * (2.0 * std::f64::consts::TAU * phase).sin(),
            );
            let rot = 5.0 * (std::f64::consts::TAU * phase).cos();
            let (hl, hr) = hip_positions(pelvis, rot, sep, direction);
            let mut f = FrameRecord {
                index: i,
                pelvis_px: [pelvis.x, pelvis.y],
                pelvis_rotation_deg: rot,
                ..Default::default()
            };
            for (leg, hip, ph) in [
                (&mut f.legs.right, hr, phase),
                (&mut f.legs.left, hl, phase + 0.5),
            ] {
                let j = leg_joints(
                    hip,
                    curves.hip.mean.sample(ph),
                    curves.knee.mean.sample(ph),
                    curves.ankle.mean.sample(ph) + g.ankle_offset_deg,
                    &g,
                    direction,
                );
                let d = |p: [f64; 2]| DVec2::new(p[0], p[1]);
                let a = leg_angles(d(j.hip), d(j.knee), d(j.ankle), d(j.toe), direction);
                *leg = LegRecord {
                    hip_deg: a.hip_deg,
                    knee_deg: a.knee_deg,
                    ankle_deg: a.ankle_deg,
                    confidence: 0.8,
                    joints_px: j,
                };
            }
            f
        })
        .collect();
    Capture {
        format: CAPTURE_FORMAT.into(),
        version: 1,
        source: Source {
            frames,
            fps: 25.0,
            width: 720,
            height: 576,
        },
        subject: Subject {
            direction,
            height_px,
            height_m: 1.75,
            velocity_px_per_frame: v,
            gait_period_frames: period,
        },
        per_frame,
        heel_strikes: None,
        extras: Extras::default(),
    }
}
