//! The numbers of `report.html`: the reprojection accuracy of the exports, the gait cycles cut at each leg's
//! heel strikes, the ankle's offset to the normative curve, and the key frames to show.
//!
//! **In:** a [`Capture`] and its gait events ([`events::detect`]). **Out:** [`JointError`]s, `Cycle`s,
//! the ankle offset in degrees and the `Key` frames.

use crate::analysis::cycles::Joint;
use crate::analysis::events::{self, EventKind, Side};
use crate::body::Leg;
use crate::capture::{Capture, FrameRecord, LegRecord};
use crate::model::normative::{Band, NormativeCurves};
use crate::report::charts::side_name;
use crate::rig::{self, joints, RigConfig};

/// Largest number of key-frame overlays on the page.
pub(super) const MAX_KEY_FRAMES: usize = 8;

pub(super) use crate::analysis::cycles::{Cycle, CYCLE_SAMPLES};

/// Reprojection error of one joint over all frames.
#[derive(Clone, Debug, PartialEq)]
pub struct JointError {
    /// Joint name (`pelvis`, `left hip`, ...).
    pub joint: String,
    /// Largest distance, pixels.
    pub max_px: f64,
    /// Mean distance, pixels.
    pub mean_px: f64,
    /// Source frame of the largest distance.
    pub worst_frame: usize,
}

/// The exported rig projected through the exported camera, against the capture's 2-D joints: per joint (pelvis,
/// then hip, knee, ankle and toe tip of the left and right leg) the max and mean distance in pixels. The
/// rig is built with `rig_cfg`, the settings the exports were made with.
///
/// # Errors
/// If the capture cannot be rigged (no frames, no scale).
pub fn reprojection(
    capture: &Capture,
    rig_cfg: &RigConfig,
) -> Result<Vec<JointError>, rig::RigError> {
    let rig = rig::build(capture, rig_cfg)?;
    let names = ["hip", "knee", "ankle", "toe"];
    let mut acc: Vec<(String, f64, f64, usize)> = std::iter::once("pelvis".to_string())
        .chain(
            ["left", "right"]
                .iter()
                .flat_map(|s| names.iter().map(move |j| format!("{s} {j}"))),
        )
        .map(|n| (n, 0.0, 0.0, 0))
        .collect();
    let mut n = 0usize;
    for (k, &index) in rig.motion.frame_indices.iter().enumerate() {
        let Some(rec) = capture.frame(index as usize) else {
            continue;
        };
        let world = rig.skeleton.world_positions(&rig.motion, k);
        let transforms = rig.skeleton.world_transforms(&rig.motion, k);
        let toe_tip = |j: usize| transforms[j].transform_point3(rig.skeleton.tip(j));
        let mut pairs = vec![(world[joints::PELVIS.index()], rec.pelvis_px)];
        for (base, leg) in [
            (joints::LEG_L, &rec.legs.left),
            (joints::LEG_R, &rec.legs.right),
        ] {
            let j = &leg.joints_px;
            let base = base.index();
            pairs.extend([
                (world[base], j.hip),
                (world[base + 1], j.knee),
                (world[base + 2], j.ankle),
                (toe_tip(base + 3), j.toe),
            ]);
        }
        for (a, (w, want)) in acc.iter_mut().zip(pairs) {
            let p = rig.camera.project(w);
            let d = (f64::from(p.x) - want[0]).hypot(f64::from(p.y) - want[1]);
            a.2 += d;
            if d > a.1 {
                a.1 = d;
                a.3 = index as usize;
            }
        }
        n += 1;
    }
    Ok(acc
        .into_iter()
        .map(|(joint, max_px, sum, worst_frame)| JointError {
            joint,
            max_px,
            mean_px: sum / n.max(1) as f64,
            worst_frame,
        })
        .collect())
}

/// One leg's (or the pelvis's) angle series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Angle {
    Hip,
    Knee,
    Ankle,
    Pelvis,
}

impl Angle {
    pub(super) const ALL: [Angle; 4] = [Angle::Hip, Angle::Knee, Angle::Ankle, Angle::Pelvis];

    pub(super) fn title(self) -> &'static str {
        match self {
            Angle::Hip => "Hip (thigh to vertical)",
            Angle::Knee => "Knee flexion",
            Angle::Ankle => "Ankle dorsiflexion",
            Angle::Pelvis => "Pelvic rotation",
        }
    }

    pub(super) fn band(self, n: &NormativeCurves) -> &Band {
        match self {
            Angle::Hip => &n.hip,
            Angle::Knee => &n.knee,
            Angle::Ankle => &n.ankle,
            Angle::Pelvis => &n.pelvis_rotation,
        }
    }

    /// The value for `side` in frame `f` (pelvis: ipsilateral side forward positive).
    pub(super) fn value(self, f: &FrameRecord, side: Side) -> f64 {
        let joint = match self {
            Angle::Hip => Joint::Hip,
            Angle::Knee => Joint::Knee,
            Angle::Ankle => Joint::Ankle,
            Angle::Pelvis => Joint::Pelvis,
        };
        joint.value(f, side)
    }
}

pub(super) fn leg(f: &FrameRecord, side: Side) -> &LegRecord {
    &f.legs[Leg::from(side)]
}

/// A key frame to show: source index and caption.
pub(super) struct Key {
    pub(super) index: usize,
    pub(super) caption: String,
}

pub(super) fn key_frames(capture: &Capture, events: &[events::Event]) -> Vec<Key> {
    let fps = capture.source.fps.max(1e-9);
    let mut keys: Vec<Key> = Vec::new();
    for e in events.iter().filter(|e| e.kind == EventKind::HeelStrike) {
        let index = e.frame.round().max(0.0) as usize;
        if capture.frame(index).is_none() || keys.iter().any(|k| k.index == index) {
            continue;
        }
        keys.push(Key {
            index,
            caption: format!(
                "frame {index} · {} heel strike · {:.2} s",
                side_name(e.side),
                e.frame / fps
            ),
        });
    }
    if keys.is_empty() {
        // No heel strike found (a short clip): first, middle and last captured frames.
        let n = capture.per_frame.len();
        let mut picks: Vec<usize> = [0, n / 2, n.saturating_sub(1)]
            .into_iter()
            .filter(|&i| i < n)
            .map(|i| capture.per_frame[i].index)
            .collect();
        picks.dedup();
        keys = picks
            .into_iter()
            .map(|index| Key {
                index,
                caption: format!("frame {index} (no heel strike detected)"),
            })
            .collect();
    }
    keys.sort_by_key(|k| k.index);
    keys.truncate(MAX_KEY_FRAMES);
    keys
}
