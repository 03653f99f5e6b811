//! Detected gait events scored against the truth's (`tests/data/realistic`).
//!
//! **In:** the events [`detect`](super::events::detect)ed on a capture, and a truth file's events (its
//! `heel_strikes` and `toe_offs`, or `extras.events_whole_take` when present: the same definitions over the
//! whole motion-capture take, so an event just before the first frame still anchors the one after it).
//! **Out:** an [`EventScore`]: the timing error (detected minus truth, frames) of each kind of event, and the
//! truth events missed and the detections that match none.
//!
//! The truth's events come from the take's 120 Hz samples (`tests/data/realistic/README.md`): a heel strike is
//! where the heel first gets within 6 mm of its stance minimum, a toe-off where the toe is last within 6 mm of
//! it before swing. The toe hovers near that threshold as it rolls over, and dips towards the floor at
//! mid-swing, so the truth lists several toe-offs per stride. The toe-off scored is the one that ends double
//! support: **the foot's first truth toe-off after the other foot's heel strike** (and before this foot's next
//! heel strike). Only truth events inside a run of captured frames, at least [`EDGE_FRAMES`] from its ends (as
//! far in as [`detect`](super::events::detect) looks), are expected.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::eval::ErrorStats;
use super::events::{Event, EventKind, Side};
use crate::body::{Leg, PerLeg};
use crate::capture::Capture;

/// How far inside a run of captured frames a truth event must be to be expected, frames.
pub const EDGE_FRAMES: f64 = 2.0;
/// A detection further than this from every truth event of its kind and side matches none, as a fraction of
/// the gait period (a quarter cycle: events of one kind and side are a whole cycle apart).
pub const MATCH_WINDOW_PERIODS: f64 = 0.25;

/// Heel strikes and toe-offs per leg, fractional frames.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TruthEvents {
    /// Heel strikes.
    pub heel_strikes: PerLeg<Vec<f64>>,
    /// Toe-offs, one per stride as the module describes.
    pub toe_offs: PerLeg<Vec<f64>>,
}

fn times(v: Option<&Value>) -> PerLeg<Vec<f64>> {
    let side = |s: &str| -> Vec<f64> {
        let mut t: Vec<f64> = v
            .and_then(|v| v.get(s))
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default();
        t.sort_by(f64::total_cmp);
        t
    };
    PerLeg::new(side("left"), side("right"))
}

impl TruthEvents {
    /// The events of a truth file's JSON, `None` when it lists no heel strikes.
    pub fn from_json(truth: &Value) -> Option<Self> {
        let whole = truth.pointer("/extras/events_whole_take");
        let src = whole.unwrap_or(truth);
        let heel_strikes = times(src.get("heel_strikes"));
        let all_toe_offs = times(src.get("toe_offs"));
        if heel_strikes.left.is_empty() && heel_strikes.right.is_empty() {
            return None;
        }
        let pick = |leg: Leg| -> Vec<f64> {
            let other = &heel_strikes[leg.other()];
            let own = &heel_strikes[leg];
            other
                .iter()
                .filter_map(|&h| {
                    let next_own = own.iter().copied().find(|&t| t > h).unwrap_or(f64::MAX);
                    all_toe_offs[leg]
                        .iter()
                        .copied()
                        .find(|&t| t > h && t < next_own)
                })
                .collect()
        };
        let toe_offs = PerLeg::new(pick(Leg::Left), pick(Leg::Right));
        Some(Self {
            heel_strikes,
            toe_offs,
        })
    }

    /// Every event, sorted by time.
    pub fn events(&self) -> Vec<Event> {
        let mut out = Vec::new();
        for (kind, per_leg) in [
            (EventKind::HeelStrike, &self.heel_strikes),
            (EventKind::ToeOff, &self.toe_offs),
        ] {
            for side in [Side::Left, Side::Right] {
                out.extend(per_leg[Leg::from(side)].iter().map(|&frame| Event {
                    kind,
                    side,
                    frame,
                }));
            }
        }
        out.sort_by(|a, b| a.frame.total_cmp(&b.frame));
        out
    }
}

/// The score of a capture's events.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EventScore {
    /// Heel-strike timing error, frames (detected minus truth; RMS, bias, mean absolute, largest).
    pub heel_strike: ErrorStats,
    /// Toe-off timing error, frames.
    pub toe_off: ErrorStats,
    /// Truth events inside the captured runs with no detection of their kind and side within the match window.
    pub missed: usize,
    /// Detections matching no truth event.
    pub spurious: usize,
}

/// Runs of consecutive captured frames, as `(first, last)` source indices.
fn runs(capture: &Capture) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<usize> = None;
    for f in &capture.per_frame {
        match (prev, out.last_mut()) {
            (Some(p), Some(last)) if f.index == p + 1 => last.1 = f.index as f64,
            _ => out.push((f.index as f64, f.index as f64)),
        }
        prev = Some(f.index);
    }
    out
}

/// Scores `detected` (on `capture`) against `truth`, sides as labelled.
pub fn score(capture: &Capture, detected: &[Event], truth: &TruthEvents) -> EventScore {
    let window = MATCH_WINDOW_PERIODS * capture.subject.gait_period_frames.max(4.0);
    let spans = runs(capture);
    let inside = |t: f64| {
        spans
            .iter()
            .any(|&(a, b)| t >= a + EDGE_FRAMES && t <= b - EDGE_FRAMES)
    };
    let truth_events = truth.events();
    let nearest = |e: &Event, among: &[Event]| -> Option<f64> {
        among
            .iter()
            .filter(|t| t.kind == e.kind && t.side == e.side)
            .map(|t| t.frame - e.frame)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .filter(|d| d.abs() <= window)
    };
    let mut errors: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut spurious = 0;
    for d in detected {
        match nearest(d, &truth_events) {
            Some(dt) => errors[usize::from(d.kind == EventKind::ToeOff)].push(-dt),
            None => spurious += 1,
        }
    }
    let missed = truth_events
        .iter()
        .filter(|t| inside(t.frame) && nearest(t, detected).is_none())
        .count();
    EventScore {
        heel_strike: ErrorStats::from_errors(&errors[0]),
        toe_off: ErrorStats::from_errors(&errors[1]),
        missed,
        spurious,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_toe_off_that_ends_double_support() {
        let v = serde_json::json!({
            "heel_strikes": {"left": [9.0], "right": [24.0]},
            "toe_offs": {"left": [0.0], "right": [0.0]},
            "extras": {"events_whole_take": {
                "heel_strikes": {"left": [9.0, 38.0], "right": [-6.0, 24.0, 53.0]},
                "toe_offs": {"left": [-0.5, 4.7, 28.5, 58.3], "right": [13.9, 42.8, 47.9, 49.7]}
            }}
        });
        let t = TruthEvents::from_json(&v).unwrap();
        assert_eq!(t.toe_offs.left, vec![-0.5, 28.5, 58.3]);
        assert_eq!(t.toe_offs.right, vec![13.9, 42.8]);
        assert_eq!(t.heel_strikes.right, vec![-6.0, 24.0, 53.0]);
        assert!(TruthEvents::from_json(&serde_json::json!({})).is_none());
    }
}
