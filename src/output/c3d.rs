//! A capture as a C3D trial (`walk.c3d`, `--format c3d`): the neutral [`C3dTrial`] the exporter writes.
//!
//! **In:** a [`Capture`]. **Out:** a [`C3dTrial`]: one track per 2-D joint and per angle, the gait events, the
//! frame rate and the subject's height. Coordinates (`docs/capture-format.md`, "walk.c3d"): millimetres in the
//! walker's sagittal plane at the capture's metre scale (`height_m / height_px`), **X forward** (the walking
//! direction) from the pelvis's position in the first captured frame, **Z up** from the lowest heel or toe of
//! the capture (the floor), **Y lateral**, 0 (a side view measures no depth). Angles follow Plug-in Gait's
//! naming and storage (`LHipAngles`, `LKneeAngles`, `LAnkleAngles`, `LPelvisAngles`, and `R...`): flexion
//! (dorsiflexion) in X, pelvic rotation in Z with the track's own side forward positive, the other
//! components 0. Frames that are not captured are missing (residual -1).

use crate::analysis::events;
use crate::body::{Leg, PerLeg};
use crate::capture::{Capture, FrameRecord, Px};
use crate::exporters::c3d::{C3dEvent, C3dTrial, PointTrack};

/// The joint tracks: label suffix, description and the point of a leg.
const JOINTS: [(&str, &str); 5] = [
    ("HJC", "hip joint centre"),
    ("KJC", "knee joint centre"),
    ("AJC", "ankle joint centre"),
    ("HEE", "back of the heel"),
    ("TOE", "tip of the toes"),
];

fn joint(f: &FrameRecord, leg: Leg, k: usize) -> Px {
    let j = &f.legs[leg].joints_px;
    [j.hip, j.knee, j.ankle, j.heel, j.toe][k]
}

fn prefix(leg: Leg) -> &'static str {
    match leg {
        Leg::Left => "L",
        Leg::Right => "R",
    }
}

/// The trial of `capture` (the module describes it); `None` when it has no frames.
pub fn trial(capture: &Capture) -> Option<C3dTrial> {
    let first = capture.per_frame.first()?;
    let last = capture.per_frame.last()?;
    let mm_per_px = 1000.0 * capture.subject.height_m / capture.subject.height_px.max(1e-9);
    let dir = capture.subject.direction.sign();
    let x0 = first.pelvis_px[0];
    let floor = capture
        .per_frame
        .iter()
        .flat_map(|f| [Leg::Left, Leg::Right].map(|l| (f, l)))
        .flat_map(|(f, l)| [joint(f, l, 3)[1], joint(f, l, 4)[1]])
        .fold(f64::MIN, f64::max);
    let to_mm = |p: Px| -> [f32; 3] {
        [
            (dir * (p[0] - x0) * mm_per_px) as f32,
            0.0,
            ((floor - p[1]) * mm_per_px) as f32,
        ]
    };
    let frames: Vec<Option<&FrameRecord>> = (first.index..=last.index)
        .map(|i| capture.frame(i))
        .collect();
    let track =
        |label: String, description: String, angle: bool, f: &dyn Fn(&FrameRecord) -> [f32; 3]| {
            PointTrack {
                label,
                description,
                angle,
                samples: frames.iter().map(|r| r.map(f)).collect(),
            }
        };
    let mut points = vec![track(
        "PELC".into(),
        "pelvis centre (mid-hip)".into(),
        false,
        &|f| to_mm(f.pelvis_px),
    )];
    for leg in [Leg::Left, Leg::Right] {
        for (k, (suffix, what)) in JOINTS.iter().enumerate() {
            points.push(track(
                format!("{}{suffix}", prefix(leg)),
                format!("{} {what}", leg.name()),
                false,
                &|f| to_mm(joint(f, leg, k)),
            ));
        }
    }
    let side_sign = PerLeg::new(-1.0, 1.0);
    for leg in [Leg::Left, Leg::Right] {
        let p = prefix(leg);
        points.push(track(
            format!("{p}HipAngles"),
            format!("{} hip flexion (thigh to vertical), X", leg.name()),
            true,
            &|f| [f.legs[leg].hip_deg as f32, 0.0, 0.0],
        ));
        points.push(track(
            format!("{p}KneeAngles"),
            format!("{} knee flexion, X", leg.name()),
            true,
            &|f| [f.legs[leg].knee_deg as f32, 0.0, 0.0],
        ));
        points.push(track(
            format!("{p}AnkleAngles"),
            format!("{} ankle dorsiflexion, X", leg.name()),
            true,
            &|f| [f.legs[leg].ankle_deg as f32, 0.0, 0.0],
        ));
        let s = side_sign[leg];
        points.push(track(
            format!("{p}PelvisAngles"),
            format!("pelvic rotation, {} side forward positive, Z", leg.name()),
            true,
            &|f| [0.0, 0.0, (s * f.pelvis_rotation_deg) as f32],
        ));
    }
    let fps = capture.source.fps.max(1e-9);
    let events = events::detect(capture)
        .into_iter()
        .map(|e| C3dEvent {
            side: e.side,
            kind: e.kind,
            time_s: e.frame / fps,
        })
        .collect();
    Some(C3dTrial {
        rate_hz: capture.source.fps,
        first_frame: first.index,
        points,
        events,
        subject: "walker".into(),
        height_mm: 1000.0 * capture.subject.height_m,
    })
}
