//! Gait cycles and spatio-temporal parameters, per leg and cycle, as gait laboratories tabulate them.
//!
//! **In:** a [`Capture`] and its gait events ([`events::detect`]). **Out:** [`Cycle`]s (one leg's heel strike
//! to its next, every angle resampled at 101 points, 0..100 % of the cycle), the [`Spatiotemporal`]
//! parameters of each cycle, their [`Summary`] (mean and SD per leg), and the sagittal deviation of a cycle
//! from the normative mean ([`sagittal_deviation`]). The files `cycles.csv`, `spatiotemporal.csv` and
//! `summary.csv` (`docs/capture-format.md`) are [`cycles_csv`], [`spatiotemporal_csv`] and [`summary_csv`].
//!
//! Definitions (Perry & Burnfield, *Gait Analysis*, 2nd ed., ch. 1; Winter 2009):
//! - stride time: the cycle's duration; cadence: steps per minute, `120 / stride time`;
//! - stride length: the pelvis's forward travel over the cycle, metres at the capture's scale
//!   (`height_m / height_px`); speed: stride length / stride time;
//! - step length: the forward distance between the two heels at the cycle's heel strike;
//! - stance %: heel strike to the same foot's toe-off, in % of the cycle; swing % = 100 - stance %;
//! - double support %: the two periods with both feet down, heel strike to the other foot's toe-off and the
//!   other foot's heel strike to this foot's toe-off, in % of the cycle.
//!
//! A parameter whose event is not found inside the cycle is `None` (an empty CSV cell).

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::events::{self, Event, EventKind, Side};
use crate::body::Leg;
use crate::capture::{Capture, FrameRecord};
use crate::model::normative::NormativeCurves;

/// Samples per normalised gait cycle (0..=100 %).
pub const CYCLE_SAMPLES: usize = 101;

/// A cycle must last this many gait periods at least (shorter: a missed or doubled heel strike).
pub const MIN_CYCLE_PERIODS: f64 = 0.6;
/// A cycle may last this many gait periods at most.
pub const MAX_CYCLE_PERIODS: f64 = 1.5;

/// A per-cycle angle, in the order of a [`Cycle`]'s values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Joint {
    /// Thigh to vertical, flexion positive.
    Hip,
    /// Knee flexion.
    Knee,
    /// Ankle dorsiflexion.
    Ankle,
    /// Pelvic axial rotation, this leg's side forward positive.
    Pelvis,
}

impl Joint {
    /// Every angle, in the order of [`Cycle::values`].
    pub const ALL: [Joint; 4] = [Joint::Hip, Joint::Knee, Joint::Ankle, Joint::Pelvis];

    /// The angle of `side` in frame `f` (pelvis: that side forward positive).
    pub fn value(self, f: &FrameRecord, side: Side) -> f64 {
        let l = &f.legs[Leg::from(side)];
        match self {
            Joint::Hip => l.hip_deg,
            Joint::Knee => l.knee_deg,
            Joint::Ankle => l.ankle_deg,
            Joint::Pelvis => match side {
                Side::Right => f.pelvis_rotation_deg,
                Side::Left => -f.pelvis_rotation_deg,
            },
        }
    }
}

/// One gait cycle of one leg, heel strike to heel strike.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    /// The leg.
    pub side: Side,
    /// Heel strike that starts it, fractional source frame.
    pub start: f64,
    /// Next heel strike of the same foot.
    pub end: f64,
    /// Per [`Joint::ALL`], [`CYCLE_SAMPLES`] values over 0..=100 %.
    pub values: [Vec<f64>; 4],
}

/// `value` at fractional frame `t`, linear between captured frames; `None` across a gap.
pub fn sample_at(capture: &Capture, t: f64, value: impl Fn(&FrameRecord) -> f64) -> Option<f64> {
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

fn times(events: &[Event], kind: EventKind, side: Side) -> Vec<f64> {
    events
        .iter()
        .filter(|e| e.kind == kind && e.side == side)
        .map(|e| e.frame)
        .collect()
}

/// Every whole cycle of both legs (left first), each captured throughout (no gap) and between
/// [`MIN_CYCLE_PERIODS`] and [`MAX_CYCLE_PERIODS`] gait periods long.
pub fn cycles(capture: &Capture, events: &[Event]) -> Vec<Cycle> {
    let period = capture.subject.gait_period_frames;
    let mut out = Vec::new();
    for side in [Side::Left, Side::Right] {
        for w in times(events, EventKind::HeelStrike, side).windows(2) {
            let (start, end) = (w[0], w[1]);
            let span = MIN_CYCLE_PERIODS * period..=MAX_CYCLE_PERIODS * period;
            if period > 0.0 && !span.contains(&(end - start)) {
                continue;
            }
            let mut values: [Vec<f64>; 4] = Default::default();
            let ok = Joint::ALL.iter().zip(values.iter_mut()).all(|(a, v)| {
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

/// The spatio-temporal parameters of one cycle (the module lists the definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spatiotemporal {
    /// Stride length, metres.
    pub stride_length_m: Option<f64>,
    /// Step length, metres.
    pub step_length_m: Option<f64>,
    /// Stride time, seconds.
    pub stride_time_s: f64,
    /// Cadence, steps per minute.
    pub cadence_steps_per_min: f64,
    /// Walking speed, metres per second.
    pub speed_m_per_s: Option<f64>,
    /// Stance, % of the cycle.
    pub stance_pct: Option<f64>,
    /// Swing, % of the cycle.
    pub swing_pct: Option<f64>,
    /// Double support, % of the cycle.
    pub double_support_pct: Option<f64>,
}

impl Spatiotemporal {
    /// Column names of `spatiotemporal.csv` after `leg,cycle,start_frame,end_frame`, in field order.
    pub const COLUMNS: [&'static str; 8] = [
        "stride_length_m",
        "step_length_m",
        "stride_time_s",
        "cadence_steps_per_min",
        "speed_m_per_s",
        "stance_pct",
        "swing_pct",
        "double_support_pct",
    ];

    /// The values in [`Self::COLUMNS`] order.
    pub fn values(&self) -> [Option<f64>; 8] {
        [
            self.stride_length_m,
            self.step_length_m,
            Some(self.stride_time_s),
            Some(self.cadence_steps_per_min),
            self.speed_m_per_s,
            self.stance_pct,
            self.swing_pct,
            self.double_support_pct,
        ]
    }
}

fn first_in(times: &[f64], lo: f64, hi: f64) -> Option<f64> {
    times.iter().copied().find(|&t| t > lo && t < hi)
}

/// The spatio-temporal parameters of `cycle`.
pub fn spatiotemporal(capture: &Capture, events: &[Event], cycle: &Cycle) -> Spatiotemporal {
    let fps = capture.source.fps.max(1e-9);
    let metres_per_px = capture.subject.height_m / capture.subject.height_px.max(1e-9);
    let (start, end, side) = (cycle.start, cycle.end, cycle.side);
    let other = match side {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
    };
    let duration = end - start;
    let pct = |t: f64| 100.0 * (t - start) / duration;
    let stride_time_s = duration / fps;
    let pelvis = |t| sample_at(capture, t, |f| f.pelvis_px[0]);
    let stride_length_m = pelvis(start)
        .zip(pelvis(end))
        .map(|(a, b)| (b - a).abs() * metres_per_px);
    let heel = |s: Side| move |f: &FrameRecord| f.legs[Leg::from(s)].joints_px.heel[0];
    let step_length_m = sample_at(capture, start, heel(side))
        .zip(sample_at(capture, start, heel(other)))
        .map(|(a, b)| (a - b).abs() * metres_per_px);
    let own_off = first_in(&times(events, EventKind::ToeOff, side), start, end);
    let other_off = first_in(&times(events, EventKind::ToeOff, other), start, end);
    let other_strike = first_in(&times(events, EventKind::HeelStrike, other), start, end);
    let double_support_pct = match (own_off, other_off, other_strike) {
        (Some(own), Some(off), Some(strike)) if off < strike && strike < own => {
            Some(pct(off) + pct(own) - pct(strike))
        }
        _ => None,
    };
    Spatiotemporal {
        stride_length_m,
        step_length_m,
        stride_time_s,
        cadence_steps_per_min: 120.0 / stride_time_s,
        speed_m_per_s: stride_length_m.map(|l| l / stride_time_s),
        stance_pct: own_off.map(pct),
        swing_pct: own_off.map(|t| 100.0 - pct(t)),
        double_support_pct,
    }
}

/// The normative mean of `joint` at `pct` % of the cycle (the pelvis's band is its own), degrees.
fn normative_mean(norm: &NormativeCurves, joint: Joint, pct: f64) -> f64 {
    let band = match joint {
        Joint::Hip => &norm.hip,
        Joint::Knee => &norm.knee,
        Joint::Ankle => &norm.ankle,
        Joint::Pelvis => &norm.pelvis_rotation,
    };
    band.mean.sample(pct / 100.0)
}

/// The sagittal deviation of one cycle per sagittal joint (hip, knee, ankle): the RMS difference, degrees,
/// between the cycle's curve and the normative mean over the 101 points, the ankle after `ankle_offset_deg`
/// (the image-plane ankle's constant offset to the clinical one) is taken off. It is sagittal only: the Gait
/// Profile Score (Baker et al. 2009) needs nine kinematic variables in three planes.
pub fn sagittal_deviation(
    cycle: &Cycle,
    norm: &NormativeCurves,
    ankle_offset_deg: f64,
) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, joint) in [Joint::Hip, Joint::Knee, Joint::Ankle]
        .into_iter()
        .enumerate()
    {
        let shift = if joint == Joint::Ankle {
            ankle_offset_deg
        } else {
            0.0
        };
        let sq: f64 = cycle.values[k]
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let pct = 100.0 * i as f64 / (CYCLE_SAMPLES - 1) as f64;
                (v - shift - normative_mean(norm, joint, pct)).powi(2)
            })
            .sum();
        out[k] = (sq / CYCLE_SAMPLES as f64).sqrt();
    }
    out
}

/// The constant the image-plane ankle angle is shifted by (degrees) to compare it with the clinical normative
/// ankle: its mean over the whole cycles (or all frames when there are none) minus the normative mean.
pub fn ankle_offset(capture: &Capture, cycles: &[Cycle], norm: &NormativeCurves) -> f64 {
    let idx = 2; // Joint::Ankle in Joint::ALL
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

fn side_label(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// The cycle number of each cycle within its leg, from 1.
fn numbered(cycles: &[Cycle]) -> Vec<(usize, &Cycle)> {
    let mut count = [0usize; 2];
    cycles
        .iter()
        .map(|c| {
            let k = &mut count[usize::from(c.side == Side::Right)];
            *k += 1;
            (*k, c)
        })
        .collect()
}

/// One row of `cycles.csv`: one sample of one cycle of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleRow {
    /// The leg whose heel strikes bound the cycle.
    pub leg: Leg,
    /// The leg's cycle number, from 1, in time order.
    pub cycle: usize,
    /// Percent of the cycle, 0 (heel strike) to 100 (the next heel strike of the same foot).
    pub percent: usize,
    /// Hip flexion, degrees.
    pub hip_deg: f64,
    /// Knee flexion, degrees.
    pub knee_deg: f64,
    /// Ankle dorsiflexion, degrees.
    pub ankle_deg: f64,
    /// Pelvic axial rotation, this leg's side forward positive, degrees.
    pub pelvis_rotation_deg: f64,
}

/// The rows of `cycles.csv` ([`cycles_csv`] writes exactly these), [`CYCLE_SAMPLES`] per cycle, in the
/// order of `cycles`.
pub fn cycle_rows(cycles: &[Cycle]) -> Vec<CycleRow> {
    numbered(cycles)
        .into_iter()
        .flat_map(|(n, c)| {
            (0..CYCLE_SAMPLES).map(move |i| CycleRow {
                leg: Leg::from(c.side),
                cycle: n,
                percent: i,
                hip_deg: c.values[0][i],
                knee_deg: c.values[1][i],
                ankle_deg: c.values[2][i],
                pelvis_rotation_deg: c.values[3][i],
            })
        })
        .collect()
}

/// The rows of `cycles.csv` for `capture`: its cycles between the events [`events::detect`] finds (what
/// `gaitcap capture` writes beside it, unrounded).
pub fn of_capture(capture: &Capture) -> Vec<CycleRow> {
    cycle_rows(&cycles(capture, &events::detect(capture)))
}

/// `cycles.csv`: `leg,cycle,percent,hip_deg,knee_deg,ankle_deg,pelvis_rotation_deg`, 101 rows per cycle.
pub fn cycles_csv(cycles: &[Cycle]) -> String {
    let mut s = String::from("leg,cycle,percent,hip_deg,knee_deg,ankle_deg,pelvis_rotation_deg\n");
    for r in cycle_rows(cycles) {
        let _ = writeln!(
            s,
            "{},{},{},{:.3},{:.3},{:.3},{:.3}",
            r.leg.name(),
            r.cycle,
            r.percent,
            r.hip_deg,
            r.knee_deg,
            r.ankle_deg,
            r.pelvis_rotation_deg
        );
    }
    s
}

fn cell(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.4}"))
}

/// `spatiotemporal.csv`: `leg,cycle,start_frame,end_frame` and [`Spatiotemporal::COLUMNS`], one row per cycle.
pub fn spatiotemporal_csv(cycles: &[Cycle], params: &[Spatiotemporal]) -> String {
    let mut s = format!(
        "leg,cycle,start_frame,end_frame,{}\n",
        Spatiotemporal::COLUMNS.join(",")
    );
    for ((n, c), p) in numbered(cycles).into_iter().zip(params) {
        let _ = write!(s, "{},{n},{:.3},{:.3}", side_label(c.side), c.start, c.end);
        for v in p.values() {
            s.push(',');
            s.push_str(&cell(v));
        }
        s.push('\n');
    }
    s
}

/// Mean and sample standard deviation of one quantity of one leg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// `left`, `right` or `both`.
    pub leg: String,
    /// The quantity: a [`Spatiotemporal::COLUMNS`] name, or `<joint>_deviation_deg`.
    pub quantity: String,
    /// Mean over the cycles that have it.
    pub mean: f64,
    /// Sample standard deviation (0 for one cycle).
    pub sd: f64,
    /// Number of cycles.
    pub n: usize,
}

/// The mean +- SD summary (`summary.csv`).
pub type Summary = Vec<SummaryRow>;

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Per leg and both legs together: every spatio-temporal parameter and the sagittal deviation of each joint.
pub fn summary(cycles: &[Cycle], params: &[Spatiotemporal], deviations: &[[f64; 3]]) -> Summary {
    let names: Vec<String> = Spatiotemporal::COLUMNS
        .iter()
        .map(|s| s.to_string())
        .chain(["hip", "knee", "ankle"].map(|j| format!("{j}_deviation_deg")))
        .collect();
    let rows: Vec<(Side, Vec<Option<f64>>)> = cycles
        .iter()
        .zip(params)
        .zip(deviations)
        .map(|((c, p), d)| {
            let mut v: Vec<Option<f64>> = p.values().to_vec();
            v.extend(d.iter().map(|x| Some(*x)));
            (c.side, v)
        })
        .collect();
    let mut out = Vec::new();
    for (label, pick) in [
        ("left", Some(Side::Left)),
        ("right", Some(Side::Right)),
        ("both", None),
    ] {
        for (k, name) in names.iter().enumerate() {
            let v: Vec<f64> = rows
                .iter()
                .filter(|(s, _)| pick.is_none_or(|p| p == *s))
                .filter_map(|(_, v)| v[k])
                .collect();
            if v.is_empty() {
                continue;
            }
            let (mean, sd) = mean_sd(&v);
            out.push(SummaryRow {
                leg: label.into(),
                quantity: name.clone(),
                mean,
                sd,
                n: v.len(),
            });
        }
    }
    out
}

/// `summary.csv`: `leg,quantity,mean,sd,n`.
pub fn summary_csv(summary: &Summary) -> String {
    let mut s = String::from("leg,quantity,mean,sd,n\n");
    for r in summary {
        let _ = writeln!(
            s,
            "{},{},{:.4},{:.4},{}",
            r.leg, r.quantity, r.mean, r.sd, r.n
        );
    }
    s
}

/// Everything the tables need, from a capture: its events, cycles, parameters, deviations and summary.
#[derive(Clone, Debug)]
pub struct Tables {
    /// The capture's gait events.
    pub events: Vec<Event>,
    /// Whole cycles of both legs.
    pub cycles: Vec<Cycle>,
    /// Per cycle, its spatio-temporal parameters.
    pub params: Vec<Spatiotemporal>,
    /// Per cycle, the sagittal deviation of hip, knee and ankle, degrees.
    pub deviations: Vec<[f64; 3]>,
    /// The ankle offset the deviations took off, degrees.
    pub ankle_offset_deg: f64,
    /// Mean +- SD.
    pub summary: Summary,
}

impl Tables {
    /// The tables of `capture`.
    pub fn of(capture: &Capture) -> Self {
        let norm = NormativeCurves::embedded();
        let events = events::detect(capture);
        let cycles = cycles(capture, &events);
        let params: Vec<Spatiotemporal> = cycles
            .iter()
            .map(|c| spatiotemporal(capture, &events, c))
            .collect();
        let ankle_offset_deg = ankle_offset(capture, &cycles, &norm);
        let deviations: Vec<[f64; 3]> = cycles
            .iter()
            .map(|c| sagittal_deviation(c, &norm, ankle_offset_deg))
            .collect();
        let summary = summary(&cycles, &params, &deviations);
        Self {
            events,
            cycles,
            params,
            deviations,
            ankle_offset_deg,
            summary,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::{Extras, Source, Subject, CAPTURE_FORMAT};

    /// A walker at 5 px/frame, 300 px tall (1.8 m), whose heels and toes swing sinusoidally with period 25.
    fn walker() -> Capture {
        let period = 25.0;
        let w = std::f64::consts::TAU / period;
        let per_frame = (0..120)
            .map(|i| {
                let t = i as f64;
                let mut f = FrameRecord {
                    index: i,
                    pelvis_px: [5.0 * t, 100.0],
                    ..Default::default()
                };
                for (leg, lag) in [(&mut f.legs.right, 0.0), (&mut f.legs.left, period / 2.0)] {
                    let ph = w * (t - 10.0 - lag);
                    leg.joints_px.heel = [5.0 * t + 30.0 * ph.cos(), 0.0];
                    // Toe furthest back 60 % of the cycle after heel strike.
                    leg.joints_px.toe = [
                        5.0 * t - 30.0 * (ph - 0.6 * std::f64::consts::TAU).cos(),
                        0.0,
                    ];
                    leg.knee_deg = 30.0 + 30.0 * ph.sin();
                }
                f
            })
            .collect();
        Capture {
            format: CAPTURE_FORMAT.into(),
            version: 1,
            source: Source {
                frames: 120,
                fps: 25.0,
                width: 640,
                height: 480,
            },
            subject: Subject {
                direction: crate::body::Direction::LeftToRight,
                height_px: 300.0,
                height_m: 1.8,
                velocity_px_per_frame: 5.0,
                gait_period_frames: period,
            },
            per_frame,
            heel_strikes: None,
            extras: Extras::default(),
        }
    }

    #[test]
    fn tabulates_cycles_and_spatiotemporal_parameters() {
        let c = walker();
        let t = Tables::of(&c);
        assert!(t.cycles.len() >= 6, "{}", t.cycles.len());
        let p = t.params[0];
        assert!((p.stride_time_s - 1.0).abs() < 0.01, "{p:?}");
        assert!((p.cadence_steps_per_min - 120.0).abs() < 1.0);
        // 125 px of pelvis travel at 1.8 m / 300 px.
        assert!((p.stride_length_m.unwrap() - 0.75).abs() < 0.01, "{p:?}");
        assert!((p.speed_m_per_s.unwrap() - 0.75).abs() < 0.01);
        assert!((p.stance_pct.unwrap() - 60.0).abs() < 1.0, "{p:?}");
        assert!((p.swing_pct.unwrap() - 40.0).abs() < 1.0);
        // Toe-off at 60 % and the other foot half a cycle out: 10 % + 10 % with both feet down.
        assert!((p.double_support_pct.unwrap() - 20.0).abs() < 1.5, "{p:?}");
        let csv = cycles_csv(&t.cycles);
        assert_eq!(csv.lines().count(), 1 + CYCLE_SAMPLES * t.cycles.len());
        assert!(
            csv.starts_with("leg,cycle,percent,hip_deg,knee_deg,ankle_deg,pelvis_rotation_deg\n")
        );
        let st = spatiotemporal_csv(&t.cycles, &t.params);
        assert_eq!(st.lines().count(), 1 + t.cycles.len());
        let both = t
            .summary
            .iter()
            .find(|r| r.leg == "both" && r.quantity == "stride_time_s")
            .unwrap();
        assert_eq!(both.n, t.cycles.len());
        assert!(both.sd < 0.01 && (both.mean - 1.0).abs() < 0.01);
        assert!(summary_csv(&t.summary).contains("\nright,stance_pct,"));
    }

    #[test]
    fn a_cycle_over_a_gap_is_left_out_and_the_rows_are_the_csv() {
        let mut c = walker();
        let full = Tables::of(&c);
        c.per_frame.retain(|f| !(60..62).contains(&f.index));
        let events = events::detect(&c);
        let kept = cycles(&c, &events);
        assert!(kept.iter().all(|k| k.end <= 59.0 + 1e-9 || k.start >= 62.0));
        assert!(!kept.is_empty() && kept.len() < full.cycles.len());
        let rows = cycle_rows(&kept);
        assert_eq!(rows.len(), CYCLE_SAMPLES * kept.len());
        let csv = cycles_csv(&kept);
        for (line, r) in csv.lines().skip(1).zip(&rows) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(
                cells[..3],
                [r.leg.name(), &r.cycle.to_string(), &r.percent.to_string()]
            );
            let v: f64 = cells[4].parse().unwrap();
            assert!((v - r.knee_deg).abs() <= 5e-4, "{line} {r:?}");
        }
        for leg in Leg::BOTH {
            let numbers: Vec<usize> = rows
                .iter()
                .filter(|r| r.leg == leg && r.percent == 0)
                .map(|r| r.cycle)
                .collect();
            assert_eq!(numbers, (1..=numbers.len()).collect::<Vec<_>>(), "{leg:?}");
        }
    }

    #[test]
    fn the_normative_mean_deviates_by_nothing() {
        let norm = NormativeCurves::embedded();
        let curve = |j: Joint| -> Vec<f64> {
            (0..CYCLE_SAMPLES)
                .map(|i| normative_mean(&norm, j, i as f64))
                .collect()
        };
        let mut c = Cycle {
            side: Side::Left,
            start: 0.0,
            end: 25.0,
            values: [
                curve(Joint::Hip),
                curve(Joint::Knee),
                curve(Joint::Ankle),
                curve(Joint::Pelvis),
            ],
        };
        let d = sagittal_deviation(&c, &norm, 0.0);
        assert!(d.iter().all(|v| *v < 1e-9), "{d:?}");
        for v in &mut c.values[1] {
            *v += 5.0;
        }
        let d = sagittal_deviation(&c, &norm, 0.0);
        assert!((d[1] - 5.0).abs() < 1e-9 && d[0] < 1e-9);
    }
}
