//! Per-cycle tables: every gait cycle of each leg, heel strike to the next heel strike of the same foot,
//! normalised to 0..100 % of the cycle in 101 samples, the way gait labs compare cycles with each other and
//! with normative bands.
//!
//! In: a [`Capture`] and its heel strikes ([`events::detect`](super::events::detect)). Out: [`CycleRow`]s,
//! one per leg, cycle and percent, in the layout of `cycles.csv` (leg, cycle, percent, hip_deg, knee_deg,
//! ankle_deg, pelvis_rotation_deg). Angles follow `docs/conventions.md`; values between frames are linear
//! interpolations of the captured frames. A cycle is kept only when every frame it spans was captured (no gap
//! of the walker leaving the view), so no sample is made up.

use serde::{Deserialize, Serialize};

use super::events::{self, Event, EventKind};
use crate::body::Leg;
use crate::capture::{Capture, FrameRecord};

/// Samples per normalised cycle: 0, 1, ..., 100 %.
pub const SAMPLES_PER_CYCLE: usize = 101;

/// One sample of one cycle of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleRow {
    /// The leg whose heel strikes bound the cycle.
    pub leg: Leg,
    /// The cycle's number for this leg, 1 for its first complete cycle, in time order.
    pub cycle: usize,
    /// Percent of the cycle, 0 (heel strike) to 100 (the next heel strike of the same foot).
    pub percent: usize,
    /// The source frame (fractional) this sample was taken at.
    pub frame: f64,
    /// Hip flexion of `leg`, degrees.
    pub hip_deg: f64,
    /// Knee flexion of `leg`, degrees.
    pub knee_deg: f64,
    /// Ankle dorsiflexion of `leg`, degrees.
    pub ankle_deg: f64,
    /// Pelvic axial rotation (right hip forward positive), degrees.
    pub pelvis_rotation_deg: f64,
}

/// The values of `f` that a cycle row carries, for `leg`.
fn values(f: &FrameRecord, leg: Leg) -> [f64; 4] {
    let l = &f.legs[leg];
    [l.hip_deg, l.knee_deg, l.ankle_deg, f.pelvis_rotation_deg]
}

/// Linear interpolation of the rows' values at fractional source frame `t`, when the frames around `t` were
/// captured back to back.
fn sample(frames: &[FrameRecord], leg: Leg, t: f64) -> Option<[f64; 4]> {
    let at = frames.partition_point(|f| (f.index as f64) <= t);
    let below = frames.get(at.checked_sub(1)?)?;
    if (below.index as f64 - t).abs() < 1e-9 {
        return Some(values(below, leg));
    }
    let above = frames.get(at)?;
    if above.index != below.index + 1 {
        return None;
    }
    let w = t - below.index as f64;
    let (a, b) = (values(below, leg), values(above, leg));
    Some(std::array::from_fn(|k| a[k] + w * (b[k] - a[k])))
}

/// The heel strikes of `leg`, in time order.
fn strikes(events: &[Event], leg: Leg) -> Vec<f64> {
    let mut t: Vec<f64> = events
        .iter()
        .filter(|e| e.kind == EventKind::HeelStrike && Leg::from(e.side) == leg)
        .map(|e| e.frame)
        .collect();
    t.sort_by(f64::total_cmp);
    t
}

/// The normalised cycles of `capture` between the heel strikes in `events`: left leg first, then right, each
/// in time order, 101 rows per cycle. A cycle over a gap in the capture is left out.
pub fn normalise(capture: &Capture, events: &[Event]) -> Vec<CycleRow> {
    let frames = &capture.per_frame;
    let mut rows = Vec::new();
    for leg in Leg::BOTH {
        let mut cycle = 0;
        for pair in strikes(events, leg).windows(2) {
            let (start, end) = (pair[0], pair[1]);
            let span = end - start;
            let samples: Option<Vec<(f64, [f64; 4])>> = (0..SAMPLES_PER_CYCLE)
                .map(|p| {
                    let t = start + span * p as f64 / (SAMPLES_PER_CYCLE - 1) as f64;
                    sample(frames, leg, t).map(|v| (t, v))
                })
                .collect();
            let Some(samples) = samples else { continue };
            cycle += 1;
            rows.extend(
                samples
                    .into_iter()
                    .enumerate()
                    .map(|(percent, (frame, v))| CycleRow {
                        leg,
                        cycle,
                        percent,
                        frame,
                        hip_deg: v[0],
                        knee_deg: v[1],
                        ankle_deg: v[2],
                        pelvis_rotation_deg: v[3],
                    }),
            );
        }
    }
    rows
}

/// The normalised cycles of `capture` between the heel strikes that [`events::detect`] finds in it.
pub fn of_capture(capture: &Capture) -> Vec<CycleRow> {
    normalise(capture, &events::detect(capture))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::events::Side;

    fn capture(indices: impl Iterator<Item = usize>) -> Capture {
        let mut c = Capture::read(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("samples/synth-plain/truth.json"),
        )
        .expect("the bundled truth reads");
        c.per_frame = indices
            .map(|i| {
                let mut f = FrameRecord {
                    index: i,
                    pelvis_rotation_deg: -(i as f64),
                    ..Default::default()
                };
                f.legs.left.knee_deg = i as f64;
                f.legs.right.knee_deg = 2.0 * i as f64;
                f
            })
            .collect();
        c
    }

    fn strike(side: Side, frame: f64) -> Event {
        Event {
            kind: EventKind::HeelStrike,
            side,
            frame,
        }
    }

    #[test]
    fn cycles_run_strike_to_strike_in_101_interpolated_samples() {
        let c = capture(0..60);
        let ev = [
            strike(Side::Left, 10.0),
            strike(Side::Right, 15.5),
            strike(Side::Left, 30.0),
            strike(Side::Right, 35.5),
            strike(Side::Left, 50.0),
        ];
        let rows = normalise(&c, &ev);
        assert_eq!(rows.len(), 3 * SAMPLES_PER_CYCLE);
        let left: Vec<_> = rows.iter().filter(|r| r.leg == Leg::Left).collect();
        assert_eq!(left.len(), 2 * SAMPLES_PER_CYCLE);
        assert_eq!((left[0].cycle, left[0].percent), (1, 0));
        assert!((left[0].knee_deg - 10.0).abs() < 1e-9);
        assert!((left[100].knee_deg - 30.0).abs() < 1e-9);
        assert!((left[101].frame - 30.0).abs() < 1e-9);
        assert_eq!((left[101].cycle, left[201].percent), (2, 100));
        // 50 % of the right cycle 15.5..35.5 is frame 25.5: between frames 25 and 26.
        let right_mid = rows
            .iter()
            .find(|r| r.leg == Leg::Right && r.percent == 50)
            .expect("a right cycle");
        assert!((right_mid.knee_deg - 51.0).abs() < 1e-9);
        assert!((right_mid.pelvis_rotation_deg + 25.5).abs() < 1e-9);
    }

    #[test]
    fn a_cycle_over_a_gap_is_left_out() {
        let c = capture((0..25).chain(27..60));
        let ev = [
            strike(Side::Left, 10.0),
            strike(Side::Left, 30.0),
            strike(Side::Left, 50.0),
        ];
        let rows = normalise(&c, &ev);
        assert_eq!(rows.len(), SAMPLES_PER_CYCLE);
        assert!(rows.iter().all(|r| r.cycle == 1 && r.frame >= 30.0));
    }

    #[test]
    fn the_bundled_walk_has_cycles_of_both_legs() {
        let c = Capture::read(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("samples/synth-plain/truth.json"),
        )
        .expect("the bundled truth reads");
        let rows = of_capture(&c);
        for leg in Leg::BOTH {
            let n = rows.iter().filter(|r| r.leg == leg).count();
            assert!(
                n >= SAMPLES_PER_CYCLE && n % SAMPLES_PER_CYCLE == 0,
                "{leg:?}: {n}"
            );
        }
    }
}
