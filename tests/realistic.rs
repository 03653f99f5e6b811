//! The realistic set (`tests/data/realistic`, issue 16): Blender renders of real CMU walks with their truth.
//! Every sequence is captured and scored (leg labels as captured), and the test fails when a figure gets
//! worse than the committed table `tests/data/realistic/scores.json` (the README's table is made from it):
//! an angle's RMS or the size of its mean bias by more than 0.5 deg, the coverage drops, the gait period or
//! velocity error grows by more than 0.5 frame / 0.5 %, the legs come out swapped, or a walker is lost. A
//! sequence that gets better passes and is printed, so the table can be brought up to date
//! (`scripts/realistic_scores.py`). Every sequence of the set must be in the table and the other way round.
//! The gait events of every capture whose legs are not swapped are checked against the truth's
//! (`gaitcap::analysis::event_truth`): all found, heel strikes within 2 frames, toe-offs within 2 frames on
//! average and 3 at most.

use std::path::PathBuf;

use gaitcap::analysis::eval::{ErrorStats, Evaluation};
use gaitcap::analysis::eval_set::{score_set, table, SequenceScore, SetReport, Source};

/// How much worse than the committed figure an angle's RMS or absolute bias may get, degrees.
const ANGLE_TOLERANCE_DEG: f64 = 0.5;
/// How much larger the gait period error may get, frames.
const PERIOD_TOLERANCE_FRAMES: f64 = 0.5;
/// How much larger the velocity error may get, percent.
const VELOCITY_TOLERANCE_PCT: f64 = 0.5;
/// Every heel strike, and the toe-offs on average, must be within this of the truth's, frames (issue 22).
const EVENT_TOLERANCE_FRAMES: f64 = 2.0;
/// No single toe-off may be further than this from the truth's, frames: the truth's toe-off is the first lift
/// of a toe that hovers near the floor for a frame or two as it rolls off, so single toe-offs scatter more.
const TOE_OFF_MAX_FRAMES: f64 = 3.0;

/// The gait events of a sequence whose legs are labelled right (a swapped capture's events are all on the
/// wrong foot, which the swap check reports): every truth event found, none extra, each within tolerance.
fn check_events(s: &SequenceScore, out: &mut Vec<String>) {
    let (Some(e), Some(ev)) = (&s.evaluation, &s.events) else {
        return;
    };
    if e.legs_swapped {
        return;
    }
    let name = &s.name;
    if ev.missed > 0 || ev.spurious > 0 {
        out.push(format!(
            "{name}: {} truth events missed, {} detections match none",
            ev.missed, ev.spurious
        ));
    }
    if ev.heel_strike.n == 0 || ev.toe_off.n == 0 {
        out.push(format!("{name}: no heel strike or no toe-off matched"));
    }
    if ev.heel_strike.max > EVENT_TOLERANCE_FRAMES {
        out.push(format!(
            "{name}: a heel strike {:.2} frames from the truth's",
            ev.heel_strike.max
        ));
    }
    if ev.toe_off.mae > EVENT_TOLERANCE_FRAMES || ev.toe_off.max > TOE_OFF_MAX_FRAMES {
        out.push(format!(
            "{name}: toe-offs {:.2} frames from the truth's on average, {:.2} at most",
            ev.toe_off.mae, ev.toe_off.max
        ));
    }
}

fn set_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/realistic")
}

fn committed() -> SetReport {
    let path = set_dir().join("scores.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::from_value(v["gaitcap"].clone()).unwrap()
}

fn worse_angles(
    name: &str,
    joint: &str,
    now: &ErrorStats,
    then: &ErrorStats,
    out: &mut Vec<String>,
) {
    if now.rms > then.rms + ANGLE_TOLERANCE_DEG {
        out.push(format!(
            "{name}: {joint} RMS {:.2} deg, committed {:.2}",
            now.rms, then.rms
        ));
    }
    if now.bias.abs() > then.bias.abs() + ANGLE_TOLERANCE_DEG {
        out.push(format!(
            "{name}: {joint} bias {:+.2} deg, committed {:+.2}",
            now.bias, then.bias
        ));
    }
}

fn compare(now: &SequenceScore, then: &SequenceScore, out: &mut Vec<String>) {
    let name = &now.name;
    match (&now.evaluation, &then.evaluation) {
        (None, Some(_)) => out.push(format!(
            "{name}: walker lost: {}",
            now.error.as_deref().unwrap_or("")
        )),
        (Some(n), Some(t)) => compare_found(name, n, t, out),
        _ => {}
    }
}

fn compare_found(name: &str, n: &Evaluation, t: &Evaluation, out: &mut Vec<String>) {
    worse_angles(name, "hip", &n.angles.hip, &t.angles.hip, out);
    worse_angles(name, "knee", &n.angles.knee, &t.angles.knee, out);
    worse_angles(name, "ankle", &n.angles.ankle, &t.angles.ankle, out);
    if n.coverage + 1e-9 < t.coverage {
        out.push(format!(
            "{name}: coverage {:.3}, committed {:.3}",
            n.coverage, t.coverage
        ));
    }
    if n.legs_swapped && !t.legs_swapped {
        out.push(format!("{name}: the legs are now swapped"));
    }
    if n.period_error_frames.abs() > t.period_error_frames.abs() + PERIOD_TOLERANCE_FRAMES {
        out.push(format!(
            "{name}: period error {:+.2} frames, committed {:+.2}",
            n.period_error_frames, t.period_error_frames
        ));
    }
    if n.velocity_error_pct > t.velocity_error_pct + VELOCITY_TOLERANCE_PCT {
        out.push(format!(
            "{name}: velocity error {:.2} %, committed {:.2}",
            n.velocity_error_pct, t.velocity_error_pct
        ));
    }
}

#[test]
fn the_capture_scores_no_worse_than_the_committed_table() {
    let then = committed();
    let now = score_set(&set_dir(), &Source::Capture(Box::default()), &mut |_| {}).unwrap();
    println!("{}", table(&now));
    let mut failures = Vec::new();
    for s in &now.sequences {
        match then.sequences.iter().find(|c| c.name == s.name) {
            Some(c) => {
                compare(s, c, &mut failures);
                check_events(s, &mut failures);
            }
            None => failures.push(format!(
                "{}: not in scores.json (run scripts/realistic_scores.py)",
                s.name
            )),
        }
        if let (Some(n), Some(c)) = (
            &s.evaluation,
            then.sequences
                .iter()
                .find(|c| c.name == s.name)
                .and_then(|c| c.evaluation.as_ref()),
        ) {
            if n.angles.knee.rms + ANGLE_TOLERANCE_DEG < c.angles.knee.rms
                || n.angles.hip.rms + ANGLE_TOLERANCE_DEG < c.angles.hip.rms
                || n.angles.ankle.rms + ANGLE_TOLERANCE_DEG < c.angles.ankle.rms
            {
                println!("{}: better than the committed table; update it", s.name);
            }
        }
    }
    for c in &then.sequences {
        if !now.sequences.iter().any(|s| s.name == c.name) {
            failures.push(format!("{}: in scores.json but not in the set", c.name));
        }
    }
    assert!(
        failures.is_empty(),
        "worse than tests/data/realistic/scores.json:\n{}",
        failures.join("\n")
    );
}
