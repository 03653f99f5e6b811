//! Gait events (heel strikes and toe-offs) from 2-D joint trajectories.
//!
//! Method of Zeni, Richards & Higginson (2008), "Two simple methods for determining gait events during
//! treadmill and overground walking using kinematic data", *Gait & Posture* 27:710-714: heel strike is a
//! maximum of the heel's forward position relative to the pelvis, toe-off a minimum of the toe's. It needs
//! only what a side view gives, works for captures and ground truth alike, and is refined here to sub-frame
//! timing by parabolic interpolation of the extremum.

use serde::{Deserialize, Serialize};

use crate::body::Leg;
use crate::capture::{Capture, FrameRecord, LegRecord};

/// The walker's side and the kind of event: the exporters' types, so events pass to the files unchanged.
pub use crate::exporters::{GaitEventKind as EventKind, Side};

/// One gait event at a (sub-frame) time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Which foot.
    pub side: Side,
    /// Source frame index, fractional.
    pub frame: f64,
}

fn leg(f: &FrameRecord, side: Side) -> &LegRecord {
    &f.legs[Leg::from(side)]
}

/// Extrema of `signal` sampled at consecutive frames `first..`, at least `min_gap` frames apart.
fn extrema(first: usize, signal: &[f64], maxima: bool, min_gap: f64) -> Vec<f64> {
    let s: Vec<f64> = signal
        .iter()
        .map(|v| if maxima { *v } else { -*v })
        .collect();
    // `min_gap` comes from the capture file (its gait period), so it may be hostile: a huge or non-finite
    // value saturates the window to the whole run instead of overflowing (found by tests/fuzz_readers.rs).
    let half = (min_gap / 2.0).floor().max(1.0) as usize;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for i in 1..s.len().saturating_sub(1) {
        let lo = i.saturating_sub(half);
        let hi = i.saturating_add(half).min(s.len() - 1);
        let window_max = s[lo..=hi].iter().copied().fold(f64::MIN, f64::max);
        // A strict local maximum, the largest in its window (clipped to the run), at least two frames from
        // either end of the run so that a run cut on a slope does not make an extremum.
        if s[i] < window_max || s[i] <= s[i - 1] || s[i] < s[i + 1] || i < 2 || i + 2 >= s.len() {
            continue;
        }
        let (a, b, c) = (s[i - 1], s[i], s[i + 1]);
        let denom = a - 2.0 * b + c;
        let offset = if denom.abs() > 1e-12 {
            (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let t = (first + i) as f64 + offset;
        if out.last().is_none_or(|&(lt, _)| t - lt >= min_gap) {
            out.push((t, b));
        }
    }
    out.into_iter().map(|(t, _)| t).collect()
}

/// Heel strikes and toe-offs of both legs, sorted by time. Only runs of consecutive captured frames are
/// searched, and an event must be the extremum within 0.3 gait periods on either side (as far as the run
/// goes) and at least two frames inside the run.
pub fn detect(capture: &Capture) -> Vec<Event> {
    let dir = capture.subject.direction.sign();
    let period = capture.subject.gait_period_frames.max(4.0);
    let mut events = Vec::new();
    let frames = &capture.per_frame;
    let mut start = 0;
    while start < frames.len() {
        let mut end = start + 1;
        while end < frames.len() && frames[end].index == frames[end - 1].index + 1 {
            end += 1;
        }
        let run = &frames[start..end];
        for side in [Side::Left, Side::Right] {
            let heel: Vec<f64> = run
                .iter()
                .map(|f| dir * (leg(f, side).joints_px.heel[0] - f.pelvis_px[0]))
                .collect();
            let toe: Vec<f64> = run
                .iter()
                .map(|f| dir * (leg(f, side).joints_px.toe[0] - f.pelvis_px[0]))
                .collect();
            for frame in extrema(run[0].index, &heel, true, 0.6 * period) {
                events.push(Event {
                    kind: EventKind::HeelStrike,
                    side,
                    frame,
                });
            }
            for frame in extrema(run[0].index, &toe, false, 0.6 * period) {
                events.push(Event {
                    kind: EventKind::ToeOff,
                    side,
                    frame,
                });
            }
        }
        start = end;
    }
    events.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    events
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Direction;
    use crate::capture::Extras;
    use crate::capture::{Source, Subject, CAPTURE_FORMAT};

    #[test]
    fn finds_extrema_of_a_sinusoidal_heel_with_sub_frame_timing() {
        let period = 25.3;
        let per_frame = (0..100)
            .map(|i| {
                let t = i as f64;
                let mut f = FrameRecord {
                    index: i,
                    pelvis_px: [5.0 * t, 100.0],
                    ..Default::default()
                };
                let w = std::f64::consts::TAU / period;
                // Right heel furthest forward at t = 10 + k * period; left half a cycle later.
                f.legs.right.joints_px.heel = [5.0 * t + 30.0 * (w * (t - 10.0)).cos(), 0.0];
                f.legs.left.joints_px.heel =
                    [5.0 * t + 30.0 * (w * (t - 10.0 - period / 2.0)).cos(), 0.0];
                f.legs.right.joints_px.toe = [5.0 * t - 30.0 * (w * (t - 20.0)).cos(), 0.0];
                f.legs.left.joints_px.toe = f.legs.right.joints_px.toe;
                f
            })
            .collect();
        let c = Capture {
            format: CAPTURE_FORMAT.into(),
            version: 1,
            source: Source {
                frames: 100,
                fps: 25.0,
                width: 640,
                height: 480,
            },
            subject: Subject {
                direction: Direction::LeftToRight,
                height_px: 300.0,
                height_m: 1.75,
                velocity_px_per_frame: 5.0,
                gait_period_frames: period,
            },
            per_frame,
            heel_strikes: None,
            extras: Extras::default(),
        };
        let ev = detect(&c);
        let rhs: Vec<f64> = ev
            .iter()
            .filter(|e| e.kind == EventKind::HeelStrike && e.side == Side::Right)
            .map(|e| e.frame)
            .collect();
        // Heel strikes at 10, 35.3, 60.6 and 85.9.
        assert_eq!(rhs.len(), 4, "{rhs:?}");
        for (k, t) in rhs.iter().enumerate() {
            let want = 10.0 + period * k as f64;
            assert!((t - want).abs() < 0.1, "{t} vs {want}");
        }
        let lhs = ev
            .iter()
            .filter(|e| e.kind == EventKind::HeelStrike && e.side == Side::Left)
            .count();
        assert!(lhs >= 3);
        assert!(ev.iter().any(|e| e.kind == EventKind::ToeOff));
    }
}
