//! Scoring a capture against ground truth (`gaitcap eval`).
//!
//! In: a [`Capture`] and a truth file (the synthetic walker's `truth.json`, same per-frame fields). Out: an
//! [`Evaluation`]: per-joint RMS and mean absolute angle error in degrees, coverage of the frames where the
//! walker is fully in view, 2-D joint error as a percentage of the walker's height, and the errors of the
//! gait period, velocity, height and direction. One global swap of left and right for the whole sequence is
//! allowed, never per frame (`docs/conventions.md`), because a side view cannot always tell the legs apart.

use serde::{Deserialize, Serialize};

use crate::body::angles::wrap_deg;
use crate::body::Leg;
use crate::body::PerLeg;
use crate::capture::{Capture, FrameRecord, LegJoints, LegRecord, Px};

/// RMS, mean (signed: the bias) and mean absolute error of one quantity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Root mean square error.
    pub rms: f64,
    /// Mean signed error, capture minus truth (the bias).
    #[serde(default)]
    pub bias: f64,
    /// Mean absolute error.
    pub mae: f64,
    /// Largest absolute error.
    pub max: f64,
    /// Number of samples.
    pub n: usize,
}

impl ErrorStats {
    /// The statistics of `errors`; all zero when there are none.
    pub fn from_errors(errors: &[f64]) -> Self {
        if errors.is_empty() {
            return Self::default();
        }
        let n = errors.len() as f64;
        Self {
            rms: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            bias: errors.iter().sum::<f64>() / n,
            mae: errors.iter().map(|e| e.abs()).sum::<f64>() / n,
            max: errors.iter().fold(0.0, |m, e| m.max(e.abs())),
            n: errors.len(),
        }
    }
}

/// Angle errors per joint, both legs pooled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AngleErrors {
    /// Hip (thigh) angle.
    pub hip: ErrorStats,
    /// Knee flexion.
    pub knee: ErrorStats,
    /// Ankle dorsiflexion.
    pub ankle: ErrorStats,
    /// Pelvic axial rotation.
    pub pelvis_rotation: ErrorStats,
}

/// Distribution of 2-D joint errors, as a percentage of the walker's height in pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointErrors {
    /// Median.
    pub median_pct: f64,
    /// Mean.
    pub mean_pct: f64,
    /// 90th percentile.
    pub p90_pct: f64,
    /// Number of joint samples.
    pub n: usize,
}

/// How the capture's leg labels are matched to the truth's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LegLabels {
    /// One global swap of left and right is allowed when it scores better (`CONVENTIONS.md`); the synthetic
    /// tests score this way.
    #[default]
    BestGlobalSwap,
    /// The labels count: the legs are scored as the capture labels them, and a capture whose labels fit the
    /// truth better swapped is reported as swapped (a failure). The realistic set scores this way.
    AsLabelled,
}

/// The score of one capture.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// With [`LegLabels::BestGlobalSwap`]: whether left and right were swapped globally to score best. With
    /// [`LegLabels::AsLabelled`]: whether the capture's labels fit the truth better swapped (the capture got
    /// the near and far legs the wrong way round); the errors are then those of the labels as captured.
    pub legs_swapped: bool,
    /// Angle errors, degrees.
    pub angles: AngleErrors,
    /// 2-D joint position errors (hip, knee, ankle, heel, toe of both legs).
    pub joints: JointErrors,
    /// Captured fraction of the truth frames where the walker is fully in view.
    pub coverage: f64,
    /// Frames scored (in the capture and visible in the truth).
    pub frames_scored: usize,
    /// Captured frames where the truth says the walker is not fully in view.
    pub frames_outside_view: usize,
    /// Gait period error, frames (capture minus truth).
    pub period_error_frames: f64,
    /// Velocity error, percent of the true speed.
    pub velocity_error_pct: f64,
    /// Height error, percent of the true height in pixels.
    pub height_error_pct: f64,
    /// Whether the walking direction is right.
    pub direction_correct: bool,
}

fn dist(a: Px, b: Px) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn joint_list(j: &LegJoints) -> [Px; 5] {
    [j.hip, j.knee, j.ankle, j.heel, j.toe]
}

fn leg_pair(f: &FrameRecord, swap: bool) -> PerLeg<&LegRecord> {
    if swap {
        f.legs.as_ref().swapped()
    } else {
        f.legs.as_ref()
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Scores `capture` against `truth`, allowing one global left/right swap ([`LegLabels::BestGlobalSwap`]).
pub fn evaluate(capture: &Capture, truth: &Capture) -> Evaluation {
    evaluate_with(capture, truth, LegLabels::BestGlobalSwap)
}

/// Scores `capture` against `truth`, matching the leg labels as `labels` says.
pub fn evaluate_with(capture: &Capture, truth: &Capture, labels: LegLabels) -> Evaluation {
    let pairs: Vec<(&FrameRecord, &FrameRecord)> = capture
        .per_frame
        .iter()
        .filter_map(|c| truth.frame(c.index).map(|t| (c, t)))
        .collect();
    let in_view = |t: &FrameRecord| t.visible.unwrap_or(true);
    let scored: Vec<_> = pairs.iter().filter(|(_, t)| in_view(t)).copied().collect();
    let outside = pairs.len() - scored.len();

    // Choose the global leg assignment with the smaller total angle error.
    let total = |swap: bool| -> f64 {
        scored
            .iter()
            .map(|(c, t)| {
                let cl = leg_pair(c, swap);
                let tl = leg_pair(t, false);
                Leg::BOTH
                    .into_iter()
                    .map(|k| {
                        wrap_deg(cl[k].hip_deg - tl[k].hip_deg).powi(2)
                            + wrap_deg(cl[k].knee_deg - tl[k].knee_deg).powi(2)
                    })
                    .sum::<f64>()
            })
            .sum()
    };
    let fits_swapped = total(true) < total(false);
    let swap = fits_swapped && labels == LegLabels::BestGlobalSwap;

    let (mut hip, mut knee, mut ankle, mut pelvis, mut joints) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let h = truth.subject.height_px.max(1e-9);
    for (c, t) in &scored {
        let cl = leg_pair(c, swap);
        let tl = leg_pair(t, false);
        for k in Leg::BOTH {
            hip.push(wrap_deg(cl[k].hip_deg - tl[k].hip_deg));
            knee.push(wrap_deg(cl[k].knee_deg - tl[k].knee_deg));
            ankle.push(wrap_deg(cl[k].ankle_deg - tl[k].ankle_deg));
            for (a, b) in joint_list(&cl[k].joints_px)
                .iter()
                .zip(joint_list(&tl[k].joints_px).iter())
            {
                joints.push(100.0 * dist(*a, *b) / h);
            }
        }
        // A leg swap mirrors which hip is forward, so the pelvis rotation changes sign with it.
        let sign = if swap { -1.0 } else { 1.0 };
        pelvis.push(sign * c.pelvis_rotation_deg - t.pelvis_rotation_deg);
    }
    joints.sort_by(f64::total_cmp);
    let visible_truth = truth.per_frame.iter().filter(|t| in_view(t)).count();
    let ts = &truth.subject;
    let cs = &capture.subject;
    Evaluation {
        legs_swapped: fits_swapped,
        angles: AngleErrors {
            hip: ErrorStats::from_errors(&hip),
            knee: ErrorStats::from_errors(&knee),
            ankle: ErrorStats::from_errors(&ankle),
            pelvis_rotation: ErrorStats::from_errors(&pelvis),
        },
        joints: JointErrors {
            median_pct: percentile(&joints, 0.5),
            mean_pct: if joints.is_empty() {
                0.0
            } else {
                joints.iter().sum::<f64>() / joints.len() as f64
            },
            p90_pct: percentile(&joints, 0.9),
            n: joints.len(),
        },
        coverage: if visible_truth == 0 {
            0.0
        } else {
            scored.len() as f64 / visible_truth as f64
        },
        frames_scored: scored.len(),
        frames_outside_view: outside,
        period_error_frames: cs.gait_period_frames - ts.gait_period_frames,
        velocity_error_pct: 100.0 * (cs.velocity_px_per_frame - ts.velocity_px_per_frame).abs()
            / ts.velocity_px_per_frame.abs().max(1e-9),
        height_error_pct: 100.0 * (cs.height_px - ts.height_px) / ts.height_px.max(1e-9),
        direction_correct: cs.direction == ts.direction,
    }
}

/// A readable multi-line table of an evaluation.
pub fn table(name: &str, e: &Evaluation) -> String {
    let a = &e.angles;
    let row = |label: &str, s: &ErrorStats| {
        format!(
            "  {label:<16} {:>8.2} {:>8.2} {:>8.2}\n",
            s.rms, s.mae, s.max
        )
    };
    let mut out = format!(
        "{name}\n  {:<16} {:>8} {:>8} {:>8}\n",
        "angle (deg)", "RMS", "MAE", "max"
    );
    out += &row("hip", &a.hip);
    out += &row("knee", &a.knee);
    out += &row("ankle", &a.ankle);
    out += &row("pelvis rotation", &a.pelvis_rotation);
    out += &format!(
        "  2-D joints       median {:.2} %H, mean {:.2} %H, p90 {:.2} %H\n",
        e.joints.median_pct, e.joints.mean_pct, e.joints.p90_pct
    );
    out += &format!(
        "  coverage         {:.1} % ({} frames scored, {} captured outside the view)\n",
        100.0 * e.coverage,
        e.frames_scored,
        e.frames_outside_view
    );
    out += &format!(
        "  gait period      {:+.2} frames; velocity {:.2} %; height {:+.2} %; direction {}; legs {}\n",
        e.period_error_frames,
        e.velocity_error_pct,
        e.height_error_pct,
        if e.direction_correct { "right" } else { "WRONG" },
        if e.legs_swapped { "swapped" } else { "as labelled" }
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Direction;
    use crate::capture::Extras;
    use crate::capture::{Source, Subject, CAPTURE_FORMAT, TRUTH_FORMAT};

    fn capture(format: &str, n: usize) -> Capture {
        let per_frame = (0..n)
            .map(|i| {
                let mut f = FrameRecord {
                    index: i,
                    visible: (format == TRUTH_FORMAT).then_some(i > 0),
                    ..Default::default()
                };
                f.legs.left.hip_deg = 20.0 * (i as f64 * 0.3).sin();
                f.legs.right.hip_deg = -f.legs.left.hip_deg;
                f.legs.left.knee_deg = 30.0 + 5.0 * i as f64;
                f.legs.right.knee_deg = 10.0;
                f.legs.left.joints_px.knee = [100.0, 50.0];
                f
            })
            .collect();
        Capture {
            format: format.into(),
            version: 1,
            source: Source {
                frames: n,
                fps: 25.0,
                width: 200,
                height: 100,
            },
            subject: Subject {
                direction: Direction::LeftToRight,
                height_px: 80.0,
                height_m: 1.75,
                velocity_px_per_frame: 4.0,
                gait_period_frames: 25.0,
            },
            per_frame,
            heel_strikes: None,
            extras: Extras::default(),
        }
    }

    #[test]
    fn perfect_capture_scores_zero_and_counts_coverage() {
        let truth = capture(TRUTH_FORMAT, 10);
        let mut cap = capture(CAPTURE_FORMAT, 10);
        cap.per_frame.retain(|f| f.index != 5);
        let e = evaluate(&cap, &truth);
        assert_eq!(e.angles.hip.rms, 0.0);
        assert_eq!(e.joints.median_pct, 0.0);
        assert_eq!(e.frames_scored, 8);
        assert_eq!(
            e.frames_outside_view, 1,
            "frame 0 is not in view in the truth"
        );
        assert!((e.coverage - 8.0 / 9.0).abs() < 1e-12);
        assert!(!e.legs_swapped && e.direction_correct);
    }

    #[test]
    fn a_global_swap_is_allowed_and_errors_are_measured() {
        let truth = capture(TRUTH_FORMAT, 10);
        let mut cap = capture(CAPTURE_FORMAT, 10);
        for f in &mut cap.per_frame {
            std::mem::swap(&mut f.legs.left, &mut f.legs.right);
            f.legs.right.knee_deg += 3.0;
            f.legs.right.joints_px.knee[0] += 8.0; // 10 % of the height
        }
        cap.subject.gait_period_frames = 25.5;
        cap.subject.velocity_px_per_frame = 4.04;
        let e = evaluate(&cap, &truth);
        assert!(e.legs_swapped);
        assert!(e.angles.hip.rms < 1e-12);
        // Half of the knee samples are off by 3 degrees.
        assert!((e.angles.knee.rms - (4.5f64).sqrt()).abs() < 1e-9);
        assert!((e.angles.knee.mae - 1.5).abs() < 1e-9);
        // One joint in ten is off by 10 % of the height.
        assert!(e.joints.median_pct.abs() < 1e-9 && (e.joints.mean_pct - 1.0).abs() < 1e-9);
        assert!((e.period_error_frames - 0.5).abs() < 1e-12);
        assert!((e.velocity_error_pct - 1.0).abs() < 1e-9);
        assert!(table("x", &e).contains("swapped"));
    }

    #[test]
    fn labels_count_when_scored_as_labelled() {
        let truth = capture(TRUTH_FORMAT, 10);
        let mut cap = capture(CAPTURE_FORMAT, 10);
        for f in &mut cap.per_frame {
            std::mem::swap(&mut f.legs.left, &mut f.legs.right);
        }
        let e = evaluate_with(&cap, &truth, LegLabels::AsLabelled);
        assert!(e.legs_swapped, "the swap is reported");
        // Scored as labelled: the hip errors are those of the other leg's angles.
        assert!(e.angles.hip.rms > 10.0, "{}", e.angles.hip.rms);
        let ok = evaluate_with(&capture(CAPTURE_FORMAT, 10), &truth, LegLabels::AsLabelled);
        assert!(!ok.legs_swapped && ok.angles.hip.rms < 1e-12);
    }

    #[test]
    fn bias_is_the_signed_mean_error() {
        let s = ErrorStats::from_errors(&[1.0, 3.0, -1.0]);
        assert!((s.bias - 1.0).abs() < 1e-12 && (s.mae - 5.0 / 3.0).abs() < 1e-12);
    }
}
