//! The numbers of `report.html`: the reprojection accuracy of the exports, the gait cycles cut at each leg's
//! heel strikes, the ankle's offset to the normative curve, and the key frames to show.
//!
//! **In:** a [`Capture`] and its gait events ([`events::detect`]). **Out:** [`JointError`]s, `Cycle`s,
//! the ankle offset in degrees and the `Key` frames.

use crate::analysis::events::{self, EventKind, Side};
use crate::body::Leg;
use crate::capture::{Capture, FrameRecord, LegRecord};
use crate::model::normative::{Band, NormativeCurves};
use crate::report::charts::side_name;
use crate::rig::{self, joints, RigConfig};

/// Largest number of key-frame overlays on the page.
pub(super) const MAX_KEY_FRAMES: usize = 8;

/// Samples per normalised gait cycle (0..=100 %).
pub(super) const CYCLE_SAMPLES: usize = 101;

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
        let l = leg(f, side);
        match self {
            Angle::Hip => l.hip_deg,
            Angle::Knee => l.knee_deg,
            Angle::Ankle => l.ankle_deg,
            Angle::Pelvis => match side {
                Side::Right => f.pelvis_rotation_deg,
                Side::Left => -f.pelvis_rotation_deg,
            },
        }
    }
}

pub(super) fn leg(f: &FrameRecord, side: Side) -> &LegRecord {
    &f.legs[Leg::from(side)]
}

/// One gait cycle of one leg, heel strike to heel strike, resampled over 0..=100 %.
pub(super) struct Cycle {
    pub(super) side: Side,
    pub(super) start: f64,
    pub(super) end: f64,
    /// Per [`Angle::ALL`], [`CYCLE_SAMPLES`] values.
    pub(super) values: [Vec<f64>; 4],
}

/// `value` at fractional frame `t`, linear between captured frames; `None` across a gap.
pub(super) fn sample_at(
    capture: &Capture,
    t: f64,
    value: impl Fn(&FrameRecord) -> f64,
) -> Option<f64> {
    if t < 0.0 {
        return None;
    }
    let i = t.floor() as usize;
    let u = t - i as f64;
    let a = capture.frame(i)?;
    if u < 1e-9 {
        return Some(value(a));
    }
    let b = capture.frame(i + 1)?;
    Some(value(a) + (value(b) - value(a)) * u)
}

pub(super) fn cycles(capture: &Capture, events: &[events::Event]) -> Vec<Cycle> {
    let period = capture.subject.gait_period_frames;
    let mut out = Vec::new();
    for side in [Side::Left, Side::Right] {
        let strikes: Vec<f64> = events
            .iter()
            .filter(|e| e.kind == EventKind::HeelStrike && e.side == side)
            .map(|e| e.frame)
            .collect();
        for w in strikes.windows(2) {
            let (start, end) = (w[0], w[1]);
            if period > 0.0 && !(0.6 * period..=1.5 * period).contains(&(end - start)) {
                continue;
            }
            let mut values: [Vec<f64>; 4] = Default::default();
            let ok = Angle::ALL.iter().zip(values.iter_mut()).all(|(a, v)| {
                (0..CYCLE_SAMPLES).all(|k| {
                    let t = start + (end - start) * k as f64 / (CYCLE_SAMPLES - 1) as f64;
                    sample_at(capture, t, |f| a.value(f, side)).map(|x| v.push(x)) == Some(())
                })
            });
            if ok {
                out.push(Cycle {
                    side,
                    start,
                    end,
                    values,
                });
            }
        }
    }
    out
}

/// The constant the image-plane ankle angle is shifted by (degrees) to compare it with the clinical normative
/// ankle: its mean over the whole cycles (or all frames when there are none) minus the normative mean.
pub(super) fn ankle_offset(capture: &Capture, cycles: &[Cycle], norm: &NormativeCurves) -> f64 {
    let idx = 2; // Angle::Ankle in Angle::ALL
    let (sum, n) = if cycles.is_empty() {
        capture.per_frame.iter().fold((0.0, 0usize), |(s, n), f| {
            (s + f.legs.left.ankle_deg + f.legs.right.ankle_deg, n + 2)
        })
    } else {
        cycles.iter().fold((0.0, 0usize), |(s, n), c| {
            let v = &c.values[idx][..CYCLE_SAMPLES - 1];
            (s + v.iter().sum::<f64>(), n + v.len())
        })
    };
    if n == 0 {
        return 0.0;
    }
    sum / n as f64 - norm.ankle.mean.mean()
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
