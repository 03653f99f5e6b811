//! `report.html`: one self-contained page for checking a capture at a glance.
//!
//! In: a [`Capture`] and its source frames. Out: an HTML page with no external references (inline CSS, inline
//! SVG plots drawn with `plotters`, key-frame overlays as base64 JPEG data URIs), holding
//!
//! - the gait parameters (`extras.gait`) and warnings (`extras.warnings`),
//! - hip, knee, ankle (per leg) and pelvic rotation over time, with the detected heel strikes,
//! - the same angles over the normalised gait cycle (cut at each leg's heel strikes, [`crate::analysis::events::detect`])
//!   against the normative mean ± 1 SD ([`NormativeCurves::embedded`]); the capture's image-plane ankle angle is
//!   shown with its mean offset to the normative (clinical) ankle removed, which the page says,
//! - per-leg confidence over time,
//! - overlays ([`draw_frame`]) of the heel-strike frames, decoded one by one from the source,
//! - the reprojection accuracy of the exports: the rig ([`crate::rig::build`]) seen through its camera
//!   ([`crate::exporters::Camera::project`]) against the capture's 2-D joints, per joint max and mean in pixels.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use thiserror::Error;

use crate::analysis::events::{self, EventKind, Side};
use crate::body::Leg;
use crate::capture::GaitSummary;
use crate::capture::{Capture, FrameRecord, LegRecord};
use crate::io::plane::Plane;
use crate::io::{FrameStream, InputConfig, IoError};
use crate::model::normative::{Band, NormativeCurves};
use crate::output::{write_bytes_atomic, OutputError};
use crate::report::draw::Rgb;
use crate::report::overlay::{draw_frame, LEFT, RIGHT};
use crate::rig::{self, joints, RigConfig};

/// Largest number of key-frame overlays on the page.
const MAX_KEY_FRAMES: usize = 8;
/// Thumbnails wider than this are scaled down (pixels).
const THUMB_MAX_WIDTH: u32 = 480;
/// Samples per normalised gait cycle (0..=100 %).
const CYCLE_SAMPLES: usize = 101;
/// Chart size in SVG user units.
const CHART: (u32, u32) = (640, 320);
/// A reprojection error below this (pixels) is shown as a pass.
const REPROJECTION_OK_PX: f64 = 1.0;

const LEFT_C: RGBColor = RGBColor(LEFT[0], LEFT[1], LEFT[2]);
const RIGHT_C: RGBColor = RGBColor(RIGHT[0], RIGHT[1], RIGHT[2]);
const PELVIS_C: RGBColor = RGBColor(120, 70, 170);
const NORM_C: RGBColor = RGBColor(90, 90, 90);

/// A report that cannot be made.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The source frames cannot be read.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The frames are not the ones the capture was made from.
    #[error("{path}: frames are {found_w}x{found_h} but the capture was made from {width}x{height} frames")]
    SizeMismatch {
        /// The frames.
        path: String,
        /// Their width.
        found_w: usize,
        /// Their height.
        found_h: usize,
        /// The capture's width.
        width: u32,
        /// The capture's height.
        height: u32,
    },
    /// A plot or an image could not be encoded.
    #[error("cannot draw the report: {0}")]
    Draw(String),
    /// The page cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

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
/// then hip, knee, ankle and toe tip of the left and right leg) the max and mean distance in pixels.
///
/// # Errors
/// If the capture cannot be rigged (no frames, no scale).
pub fn reprojection(capture: &Capture) -> Result<Vec<JointError>, rig::RigError> {
    let rig = rig::build(capture, &RigConfig::default())?;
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
        let mut pairs = vec![(world[joints::PELVIS], rec.pelvis_px)];
        for (base, leg) in [
            (joints::LEG_L, &rec.legs.left),
            (joints::LEG_R, &rec.legs.right),
        ] {
            let j = &leg.joints_px;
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
enum Angle {
    Hip,
    Knee,
    Ankle,
    Pelvis,
}

impl Angle {
    const ALL: [Angle; 4] = [Angle::Hip, Angle::Knee, Angle::Ankle, Angle::Pelvis];

    fn title(self) -> &'static str {
        match self {
            Angle::Hip => "Hip (thigh to vertical)",
            Angle::Knee => "Knee flexion",
            Angle::Ankle => "Ankle dorsiflexion",
            Angle::Pelvis => "Pelvic rotation",
        }
    }

    fn band(self, n: &NormativeCurves) -> &Band {
        match self {
            Angle::Hip => &n.hip,
            Angle::Knee => &n.knee,
            Angle::Ankle => &n.ankle,
            Angle::Pelvis => &n.pelvis_rotation,
        }
    }

    /// The value for `side` in frame `f` (pelvis: ipsilateral side forward positive).
    fn value(self, f: &FrameRecord, side: Side) -> f64 {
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

fn leg(f: &FrameRecord, side: Side) -> &LegRecord {
    &f.legs[Leg::from(side)]
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

fn side_colour(side: Side) -> RGBColor {
    match side {
        Side::Left => LEFT_C,
        Side::Right => RIGHT_C,
    }
}

/// One gait cycle of one leg, heel strike to heel strike, resampled over 0..=100 %.
struct Cycle {
    side: Side,
    start: f64,
    end: f64,
    /// Per [`Angle::ALL`], [`CYCLE_SAMPLES`] values.
    values: [Vec<f64>; 4],
}

/// `value` at fractional frame `t`, linear between captured frames; `None` across a gap.
fn sample_at(capture: &Capture, t: f64, value: impl Fn(&FrameRecord) -> f64) -> Option<f64> {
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

fn cycles(capture: &Capture, events: &[events::Event]) -> Vec<Cycle> {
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
fn ankle_offset(capture: &Capture, cycles: &[Cycle], norm: &NormativeCurves) -> f64 {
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

/// A line on a chart: one or more unconnected runs of points.
struct Line {
    label: String,
    colour: RGBColor,
    width: u32,
    opacity: f64,
    runs: Vec<Vec<(f64, f64)>>,
}

/// One leg's curve over time, in that leg's colour.
fn leg_line(side: Side, runs: Vec<Vec<(f64, f64)>>) -> Line {
    Line {
        label: format!("{} leg", side_name(side)),
        colour: side_colour(side),
        width: 2,
        opacity: 1.0,
        runs,
    }
}

/// A vertical event marker.
struct Marker {
    x: f64,
    colour: RGBColor,
}

/// A normative band: (x, mean, sd) points and its legend label.
type BandPoints = (Vec<(f64, f64, f64)>, String);

struct Chart<'a> {
    title: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    x_range: (f64, f64),
    /// Fixed y range, or fitted to the data.
    y_range: Option<(f64, f64)>,
    /// Decimals of the y tick labels.
    y_prec: usize,
    /// (x, mean, sd) and legend label.
    band: Option<BandPoints>,
    lines: Vec<Line>,
    markers: Vec<Marker>,
    /// Where the legend goes.
    legend: SeriesLabelPosition,
}

fn draw_err(e: impl std::fmt::Display) -> ReportError {
    ReportError::Draw(e.to_string())
}

impl Chart<'_> {
    fn fitted_y(&self) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for l in &self.lines {
            for &(_, y) in l.runs.iter().flatten() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        if let Some((b, _)) = &self.band {
            for &(_, m, s) in b {
                lo = lo.min(m - s);
                hi = hi.max(m + s);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1.0);
        // Headroom above the data for the legend box (about 16 px per entry of a 230 px plot).
        let entries = self.lines.iter().filter(|l| !l.label.is_empty()).count()
            + if self.band.is_some() { 2 } else { 0 };
        let room = (hi - lo + 2.0 * pad) * (0.08 * entries as f64 + 0.06);
        (lo - pad, hi + pad + room)
    }

    fn svg(&self) -> Result<String, ReportError> {
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, CHART).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            let (y0, y1) = self.fitted_y();
            let mut chart = ChartBuilder::on(&root)
                .caption(self.title, ("sans-serif", 20).into_font().color(&BLACK))
                .margin(12)
                .margin_right(22)
                .x_label_area_size(42)
                .y_label_area_size(56)
                .build_cartesian_2d(self.x_range.0..self.x_range.1, y0..y1)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc(self.x_desc)
                .y_desc(self.y_desc)
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .max_light_lines(1)
                .light_line_style(RGBColor(245, 245, 245))
                .bold_line_style(RGBColor(222, 222, 222))
                .x_label_formatter(&|x| {
                    if x.fract().abs() < 1e-9 {
                        format!("{x:.0}")
                    } else {
                        format!("{x:.1}")
                    }
                })
                .y_label_formatter(&|y| format!("{y:.prec$}", prec = self.y_prec))
                .draw()
                .map_err(draw_err)?;
            if let Some((band, label)) = &self.band {
                let mut poly: Vec<(f64, f64)> = band.iter().map(|&(x, m, s)| (x, m + s)).collect();
                poly.extend(band.iter().rev().map(|&(x, m, s)| (x, m - s)));
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        NORM_C.mix(0.18).filled(),
                    )))
                    .map_err(draw_err)?
                    .label(format!("{label} ±1 SD"))
                    .legend(|(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 22, y + 6)], NORM_C.mix(0.25).filled())
                    });
                chart
                    .draw_series(DashedLineSeries::new(
                        band.iter().map(|&(x, m, _)| (x, m)),
                        6,
                        4,
                        NORM_C.stroke_width(2),
                    ))
                    .map_err(draw_err)?
                    .label(format!("{label} mean"))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], NORM_C.stroke_width(2))
                    });
            }
            for m in &self.markers {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(m.x, y0), (m.x, y1)],
                        3,
                        3,
                        m.colour.mix(0.55).stroke_width(1),
                    ))
                    .map_err(draw_err)?;
            }
            for line in &self.lines {
                let style = line.colour.mix(line.opacity).stroke_width(line.width);
                let mut labelled = false;
                for run in &line.runs {
                    let series = chart
                        .draw_series(LineSeries::new(run.iter().copied(), style))
                        .map_err(draw_err)?;
                    if !labelled && !line.label.is_empty() {
                        series.label(line.label.clone()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 22, y)], style)
                        });
                        labelled = true;
                    }
                }
            }
            chart
                .configure_series_labels()
                .position(self.legend.clone())
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(draw_err)?;
            root.present().map_err(draw_err)?;
        }
        Ok(out)
    }
}

/// Runs of consecutive captured frames as (time s, value) points.
fn time_runs(capture: &Capture, value: impl Fn(&FrameRecord) -> f64) -> Vec<Vec<(f64, f64)>> {
    let fps = capture.source.fps.max(1e-9);
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut last: Option<usize> = None;
    for f in &capture.per_frame {
        if last.is_none_or(|l| f.index != l + 1) {
            runs.push(Vec::new());
        }
        if let Some(r) = runs.last_mut() {
            r.push((f.index as f64 / fps, value(f)));
        }
        last = Some(f.index);
    }
    runs
}

fn time_range(capture: &Capture) -> (f64, f64) {
    let fps = capture.source.fps.max(1e-9);
    let a = capture.per_frame.first().map_or(0, |f| f.index) as f64 / fps;
    let b = capture.per_frame.last().map_or(1, |f| f.index) as f64 / fps;
    if b > a {
        (a, b)
    } else {
        (a, a + 1.0 / fps)
    }
}

fn strike_markers(capture: &Capture, events: &[events::Event]) -> Vec<Marker> {
    let fps = capture.source.fps.max(1e-9);
    events
        .iter()
        .filter(|e| e.kind == EventKind::HeelStrike)
        .map(|e| Marker {
            x: e.frame / fps,
            colour: side_colour(e.side),
        })
        .collect()
}

fn time_chart(
    capture: &Capture,
    events: &[events::Event],
    angle: Angle,
    ankle_offset: f64,
) -> Result<String, ReportError> {
    let lines = if angle == Angle::Pelvis {
        vec![Line {
            label: "pelvis (right hip forward +)".into(),
            colour: PELVIS_C,
            width: 2,
            opacity: 1.0,
            runs: time_runs(capture, |f| f.pelvis_rotation_deg),
        }]
    } else {
        [Side::Left, Side::Right]
            .into_iter()
            .map(|side| {
                let runs = time_runs(capture, |f| {
                    let v = angle.value(f, side);
                    if angle == Angle::Ankle {
                        v - ankle_offset
                    } else {
                        v
                    }
                });
                leg_line(side, runs)
            })
            .collect()
    };
    let title = format!("{} over time", angle.title());
    Chart {
        title: &title,
        x_desc: "time (s); dashed: heel strikes",
        y_desc: "angle (deg)",
        x_range: time_range(capture),
        y_range: None,
        y_prec: 0,
        band: None,
        lines,
        markers: strike_markers(capture, events),
        legend: SeriesLabelPosition::UpperRight,
    }
    .svg()
}

fn cycle_chart(
    cycles: &[Cycle],
    norm: &NormativeCurves,
    angle: Angle,
    ankle_offset: f64,
) -> Result<String, ReportError> {
    let k = Angle::ALL.iter().position(|a| *a == angle).expect("in ALL");
    let band = angle.band(norm);
    let band_pts: Vec<(f64, f64, f64)> = (0..CYCLE_SAMPLES)
        .map(|i| {
            let p = i as f64 / (CYCLE_SAMPLES - 1) as f64;
            let ph = p.min(1.0 - 1e-12);
            (100.0 * p, band.mean.sample(ph), band.sd.sample(ph))
        })
        .collect();
    let shift = if angle == Angle::Ankle {
        ankle_offset
    } else {
        0.0
    };
    let pct = |i: usize| 100.0 * i as f64 / (CYCLE_SAMPLES - 1) as f64;
    let mut lines = Vec::new();
    for side in [Side::Left, Side::Right] {
        let mine: Vec<&Cycle> = cycles.iter().filter(|c| c.side == side).collect();
        if mine.is_empty() {
            continue;
        }
        let runs: Vec<Vec<(f64, f64)>> = mine
            .iter()
            .map(|c| {
                c.values[k]
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (pct(i), v - shift))
                    .collect()
            })
            .collect();
        let mean: Vec<(f64, f64)> = (0..CYCLE_SAMPLES)
            .map(|i| {
                let s: f64 = mine.iter().map(|c| c.values[k][i] - shift).sum();
                (pct(i), s / mine.len() as f64)
            })
            .collect();
        if mine.len() > 1 {
            lines.push(Line {
                label: String::new(),
                colour: side_colour(side),
                width: 1,
                opacity: 0.35,
                runs,
            });
        }
        lines.push(Line {
            label: format!(
                "{} leg, mean of {} cycle{}",
                side_name(side),
                mine.len(),
                if mine.len() == 1 { "" } else { "s" }
            ),
            colour: side_colour(side),
            width: 3,
            opacity: 1.0,
            runs: vec![mean],
        });
    }
    let title = format!("{} over the gait cycle", angle.title());
    Chart {
        title: &title,
        x_desc: "gait cycle (% from heel strike)",
        y_desc: "angle (deg)",
        x_range: (0.0, 100.0),
        y_range: None,
        y_prec: 0,
        band: Some((band_pts, "normative".into())),
        lines,
        markers: Vec::new(),
        legend: SeriesLabelPosition::UpperRight,
    }
    .svg()
}

fn confidence_chart(capture: &Capture, events: &[events::Event]) -> Result<String, ReportError> {
    let lines = [Side::Left, Side::Right]
        .into_iter()
        .map(|side| leg_line(side, time_runs(capture, |f| leg(f, side).confidence)))
        .collect();
    Chart {
        title: "Confidence per leg",
        x_desc: "time (s); dashed: heel strikes",
        y_desc: "confidence (0..1)",
        x_range: time_range(capture),
        y_range: Some((0.0, 1.05)),
        y_prec: 1,
        band: None,
        lines,
        markers: strike_markers(capture, events),
        legend: SeriesLabelPosition::LowerRight,
    }
    .svg()
}

/// A key frame to show: source index and caption.
struct Key {
    index: usize,
    caption: String,
}

fn key_frames(capture: &Capture, events: &[events::Event]) -> Vec<Key> {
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

/// Decodes only the frames in `wanted` (colour), from a frame folder or a video.
fn read_frames(
    frames: &Path,
    capture: &Capture,
    wanted: &[usize],
) -> Result<Vec<(usize, Plane<Rgb>)>, ReportError> {
    let config = InputConfig {
        fps: Some(capture.source.fps),
        keep_colour: true,
    };
    let stream = FrameStream::open(frames, &config)?;
    let info = stream.info().clone();
    if (info.width, info.height)
        != (
            capture.source.width as usize,
            capture.source.height as usize,
        )
    {
        return Err(ReportError::SizeMismatch {
            path: frames.display().to_string(),
            found_w: info.width,
            found_h: info.height,
            width: capture.source.width,
            height: capture.source.height,
        });
    }
    let mut out = Vec::with_capacity(wanted.len());
    match stream {
        FrameStream::Images(s) => {
            for &i in wanted {
                let Some(path) = s.paths().get(i) else {
                    continue;
                };
                let img = image::ImageReader::open(path)
                    .and_then(image::ImageReader::with_guessed_format)
                    .map_err(|e| ReportError::Draw(format!("{}: {e}", path.display())))?
                    .decode()
                    .map_err(|e| ReportError::Draw(format!("{}: {e}", path.display())))?
                    .to_rgb8();
                let (w, h) = (img.width() as usize, img.height() as usize);
                let px = img
                    .into_raw()
                    .chunks_exact(3)
                    .map(|p| [p[0], p[1], p[2]])
                    .collect();
                out.push((i, Plane::from_vec(w, h, px)));
            }
        }
        FrameStream::Video(mut stream) => {
            // Frames not wanted are passed over unconverted (the video is decoded in order anyway).
            let Some(last) = wanted.iter().copied().max() else {
                return Ok(out);
            };
            for index in 0..=last {
                if wanted.contains(&index) {
                    let Some(frame) = stream.next() else {
                        break;
                    };
                    if let Some(c) = frame?.colour {
                        out.push((index, c));
                    }
                } else if stream.skip_frame().transpose()?.is_none() {
                    break;
                }
            }
        }
    }
    Ok(out)
}

/// The overlay of one frame as a JPEG, scaled down to [`THUMB_MAX_WIDTH`].
fn thumbnail(
    mut rgb: Plane<Rgb>,
    capture: &Capture,
    rec: &FrameRecord,
) -> Result<(Vec<u8>, u32, u32), ReportError> {
    draw_frame(&mut rgb, capture, rec);
    let (w, h) = (rgb.width() as u32, rgb.height() as u32);
    let raw: Vec<u8> = rgb.as_slice().iter().flatten().copied().collect();
    let full = image::RgbImage::from_raw(w, h, raw).ok_or_else(|| draw_err("bad frame size"))?;
    let (x0, y0, cw, ch) = walker_box(capture, rec, w, h);
    let mut img = image::imageops::crop_imm(&full, x0, y0, cw, ch).to_image();
    let (w, h) = (cw, ch);
    if w > THUMB_MAX_WIDTH {
        let nh = ((f64::from(h) * f64::from(THUMB_MAX_WIDTH) / f64::from(w)).round() as u32).max(1);
        img = image::imageops::resize(
            &img,
            THUMB_MAX_WIDTH,
            nh,
            image::imageops::FilterType::Triangle,
        );
    }
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 88)
        .encode_image(&img)
        .map_err(draw_err)?;
    Ok((bytes, img.width(), img.height()))
}

/// A 3:4 (portrait) box around the walker in frame `rec` with a margin, clamped to the `w` x `h` image:
/// (x, y, width, height) in pixels.
fn walker_box(capture: &Capture, rec: &FrameRecord, w: u32, h: u32) -> (u32, u32, u32, u32) {
    let c = &rec.contours;
    let mut pts: Vec<[f64; 2]> = c.body.clone();
    for l in [&c.left_leg, &c.right_leg] {
        pts.extend(l.front.iter().chain(&l.back));
    }
    for l in [&rec.legs.left, &rec.legs.right] {
        let j = &l.joints_px;
        pts.extend([j.hip, j.knee, j.ankle, j.heel, j.toe]);
    }
    let (fw, fh) = (f64::from(w), f64::from(h));
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if !(lo[0] < hi[0] && lo[1] < hi[1]) {
        return (0, 0, w, h);
    }
    let margin = 0.12 * capture.subject.height_px.max(hi[1] - lo[1]);
    let mut bh = (hi[1] - lo[1] + 2.0 * margin).min(fh);
    let mut bw = (hi[0] - lo[0] + 2.0 * margin).max(0.75 * bh).min(fw);
    bh = bh.max(bw / 0.75).min(fh);
    bw = bw.max(0.75 * bh).min(fw);
    let cx = 0.5 * (lo[0] + hi[0]);
    let cy = 0.5 * (lo[1] + hi[1]);
    let x0 = (cx - 0.5 * bw).clamp(0.0, fw - bw);
    let y0 = (cy - 0.5 * bh).clamp(0.0, fh - bh);
    let (bw, bh) = (bw.round().max(1.0) as u32, bh.round().max(1.0) as u32);
    let (x0, y0) = (x0.round() as u32, y0.round() as u32);
    (
        x0.min(w - 1),
        y0.min(h - 1),
        bw.min(w - x0.min(w - 1)),
        bh.min(h - y0.min(h - 1)),
    )
}

/// Standard base64 (RFC 4648) with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        s.push(A[(n >> 18) as usize & 63] as char);
        s.push(A[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 {
            A[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        s.push(if c.len() > 2 {
            A[n as usize & 63] as char
        } else {
            '='
        });
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const CSS: &str = r#"
:root{--ink:#1d2330;--muted:#5b6475;--line:#e3e6ec;--card:#fff;--bg:#f3f5f8;--left:#2878ff;--right:#eb323c;--ok:#1a8f4a;--bad:#c62828}
*{box-sizing:border-box}
body{margin:0;background:var(--bg);color:var(--ink);font:15px/1.5 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif}
header{background:#1d2330;color:#fff;padding:22px 32px}
header h1{margin:0 0 4px;font-size:24px;font-weight:600}
header p{margin:0;color:#c5cbd8;font-size:14px}
main{max-width:1360px;margin:0 auto;padding:20px 24px 40px}
section{background:var(--card);border:1px solid var(--line);border-radius:10px;padding:18px 22px;margin:0 0 20px}
h2{margin:0 0 12px;font-size:19px;font-weight:600}
p.note{color:var(--muted);margin:6px 0 12px;font-size:14px}
.stats{display:grid;grid-template-columns:repeat(auto-fill,minmax(170px,1fr));gap:12px}
.stat{border:1px solid var(--line);border-radius:8px;padding:10px 14px;background:#fafbfc}
.stat .v{font-size:19px;font-weight:600;white-space:nowrap}
.stat .k{color:var(--muted);font-size:13px}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(560px,1fr));gap:14px}
.grid svg{width:100%;height:auto;display:block;border:1px solid var(--line);border-radius:6px}
.thumbs{display:grid;grid-template-columns:repeat(auto-fill,minmax(250px,1fr));gap:14px}
figure{margin:0;border:1px solid var(--line);border-radius:8px;overflow:hidden;background:#fafbfc}
figure img{width:100%;height:auto;display:block}
figcaption{padding:6px 10px;font-size:12px;line-height:1.45;color:var(--muted)}
table{border-collapse:collapse;width:100%;max-width:820px;font-size:14px}
th,td{text-align:right;padding:6px 10px;border-bottom:1px solid var(--line)}
th:first-child,td:first-child{text-align:left}
th{color:var(--muted);font-weight:600}
.badge{display:inline-block;padding:2px 10px;border-radius:12px;font-size:13px;font-weight:600;color:#fff}
.ok{background:var(--ok)}.bad{background:var(--bad)}
ul.warn{margin:0;padding-left:20px;color:#8a4b00}
.key{display:inline-block;width:12px;height:12px;border-radius:2px;vertical-align:-1px;margin-right:4px}
footer{color:var(--muted);font-size:12px;text-align:center;padding:8px}
"#;

fn stat(out: &mut String, value: &str, key: &str) {
    let _ = write!(
        out,
        r#"<div class="stat"><div class="v">{}</div><div class="k">{}</div></div>"#,
        esc(value),
        esc(key)
    );
}

/// Builds the page for `capture` with key-frame overlays from `frames` (the source frame folder or video).
///
/// # Errors
/// If the frames cannot be read or do not match the capture, or a plot or image cannot be encoded.
pub fn render(capture: &Capture, frames: &Path) -> Result<String, ReportError> {
    let norm = NormativeCurves::embedded();
    let events = events::detect(capture);
    let cycles = cycles(capture, &events);
    let offset = ankle_offset(capture, &cycles, &norm);
    let gait = capture.extras.gait.as_ref();
    let num = |f: fn(&GaitSummary) -> f64| gait.map(f);
    let fps = capture.source.fps;

    let mut h = String::with_capacity(1 << 20);
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    h.push_str("<title>gaitcap report</title>\n<style>");
    h.push_str(CSS);
    h.push_str("</style>\n</head>\n<body>\n");
    let input = capture
        .extras
        .input
        .as_deref()
        .map_or_else(|| frames.display().to_string(), str::to_string);
    let _ = write!(
        h,
        "<header><h1>gaitcap capture report</h1><p>{} · {} of {} frames captured · {}×{} px at {:.3} fps · {}</p></header>\n<main>\n",
        esc(&input),
        capture.per_frame.len(),
        capture.source.frames,
        capture.source.width,
        capture.source.height,
        fps,
        esc(capture.extras.generator.as_deref().unwrap_or("gaitcap")),
    );

    // Gait parameters.
    h.push_str("<section id=\"gait\"><h2>Gait parameters</h2><div class=\"stats\">");
    let s = &capture.subject;
    let dir = gait.map_or(s.direction, |g| g.direction);
    stat(&mut h, dir.label(), "walking direction");
    let period_s = num(|g| g.period_s).unwrap_or(s.gait_period_frames / fps.max(1e-9));
    stat(
        &mut h,
        &format!("{period_s:.3} s"),
        &format!("gait period ({:.2} frames)", s.gait_period_frames),
    );
    let fmt = |v: Option<f64>, unit: &str, prec: usize| {
        v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.prec$} {unit}"))
    };
    stat(
        &mut h,
        &fmt(num(|g| g.cadence_steps_per_min), "steps/min", 1),
        "cadence",
    );
    stat(&mut h, &fmt(num(|g| g.stride_m), "m", 3), "stride length");
    stat(&mut h, &fmt(num(|g| g.step_m), "m", 3), "step length");
    stat(
        &mut h,
        &fmt(num(|g| g.speed_m_per_s), "m/s", 3),
        "walking speed",
    );
    stat(
        &mut h,
        &format!("{:.2} m", s.height_m),
        "walker height (sets the scale)",
    );
    stat(
        &mut h,
        &format!("{:.1} px", s.height_px),
        "walker height in the image",
    );
    if let Some(near) = capture.extras.near_leg {
        stat(&mut h, near.name(), "leg nearer the camera");
    }
    let strikes = |side: Side| {
        events
            .iter()
            .filter(|e| e.kind == EventKind::HeelStrike && e.side == side)
            .map(|e| format!("{:.1}", e.frame))
            .collect::<Vec<_>>()
    };
    h.push_str("</div>");
    let _ = write!(
        h,
        "<p class=\"note\">Metric values (stride, step, speed) scale with the walker height given to <code>gaitcap capture --height-m</code>. Heel strikes (frames): <span class=\"key\" style=\"background:var(--left)\"></span>left {} · <span class=\"key\" style=\"background:var(--right)\"></span>right {}.</p>",
        esc(&strikes(Side::Left).join(", ")),
        esc(&strikes(Side::Right).join(", ")),
    );
    h.push_str("</section>\n");

    // Warnings.
    h.push_str("<section id=\"warnings\"><h2>Warnings</h2>");
    let warnings = capture.extras.warnings();
    if warnings.is_empty() {
        h.push_str("<p><span class=\"badge ok\">none</span> The capture raised no warnings.</p>");
    } else {
        h.push_str("<ul class=\"warn\">");
        for w in warnings {
            let _ = write!(h, "<li>{}</li>", esc(w));
        }
        h.push_str("</ul>");
    }
    h.push_str("</section>\n");

    // Reprojection.
    h.push_str("<section id=\"reprojection\"><h2>Reprojection accuracy of the exports</h2>");
    match reprojection(capture) {
        Ok(errs) => {
            let worst = errs.iter().map(|e| e.max_px).fold(0.0, f64::max);
            let (cls, word) = if worst <= REPROJECTION_OK_PX {
                ("ok", "pass")
            } else {
                ("bad", "above 1 px")
            };
            let _ = write!(
                h,
                "<p><span class=\"badge {cls}\">{word}</span> The exported skeleton (BVH, glTF, USD), projected through the exported camera (<code>camera.json</code>), lands within <b>{worst:.4} px</b> of the capture's 2-D joints over all {} captured frames.</p>",
                capture.per_frame.len()
            );
            h.push_str("<table><thead><tr><th>joint</th><th>max (px)</th><th>mean (px)</th><th>worst frame</th></tr></thead><tbody>");
            for e in &errs {
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{}</td></tr>",
                    esc(&e.joint),
                    e.max_px,
                    e.mean_px,
                    e.worst_frame
                );
            }
            h.push_str("</tbody></table>");
        }
        Err(e) => {
            let _ = write!(
                h,
                "<p><span class=\"badge bad\">not available</span> {}</p>",
                esc(&e.to_string())
            );
        }
    }
    h.push_str("</section>\n");

    // Curves over time.
    h.push_str("<section id=\"time\"><h2>Joint angles over time</h2>");
    let _ = write!(
        h,
        "<p class=\"note\">Sagittal angles in degrees as defined in docs/conventions.md (flexion positive). <span class=\"key\" style=\"background:var(--left)\"></span>left leg, <span class=\"key\" style=\"background:var(--right)\"></span>right leg; dashed verticals mark heel strikes. The ankle is shown with a constant {offset:+.1}° removed (see below).</p><div class=\"grid\">"
    );
    for a in Angle::ALL {
        h.push_str(&time_chart(capture, &events, a, offset)?);
    }
    h.push_str("</div></section>\n");

    // Curves over the cycle.
    h.push_str("<section id=\"cycle\"><h2>Joint angles over the gait cycle</h2>");
    let n_left = cycles.iter().filter(|c| c.side == Side::Left).count();
    let n_right = cycles.len() - n_left;
    let spans: Vec<String> = cycles
        .iter()
        .map(|c| format!("{} {:.1}–{:.1}", side_name(c.side), c.start, c.end))
        .collect();
    let _ = write!(
        h,
        "<p class=\"note\">Each leg's cycles run from one of its heel strikes to the next ({n_left} left, {n_right} right whole cycles found{}{}), against the normative mean ±1 SD (Schwartz, Rozumalski &amp; Trost 2008, free speed). Pelvic rotation is shown for each leg with its own side forward positive. <b>Ankle:</b> the capture measures dorsiflexion in the image plane (ankle to toe tip), which differs from the clinical ankle angle of the normative curves by a constant that depends on foot and shoe shape; the plots show the capture ankle with its mean offset to the normative mean, <b>{offset:+.1}°</b>, removed.</p><div class=\"grid\">",
        if cycles.is_empty() { "; the capture is too short for a whole cycle, so only the normative curves are drawn" } else { "" },
        if spans.is_empty() { String::new() } else { format!(": frames {}", esc(&spans.join(", "))) }
    );
    for a in Angle::ALL {
        h.push_str(&cycle_chart(&cycles, &norm, a, offset)?);
    }
    h.push_str("</div></section>\n");

    // Confidence.
    h.push_str("<section id=\"confidence\"><h2>Confidence</h2><p class=\"note\">Per-leg confidence in [0, 1]: low where the leg is occluded or its edge evidence is weak.</p><div class=\"grid\">");
    h.push_str(&confidence_chart(capture, &events)?);
    h.push_str("</div></section>\n");

    // Key frames.
    let keys = key_frames(capture, &events);
    let wanted: Vec<usize> = keys.iter().map(|k| k.index).collect();
    let decoded = read_frames(frames, capture, &wanted)?;
    h.push_str("<section id=\"frames\"><h2>Key frames</h2><p class=\"note\">The capture drawn over the source frames at the heel strikes: leg contours (<span class=\"key\" style=\"background:var(--left)\"></span>left, <span class=\"key\" style=\"background:var(--right)\"></span>right), body outline (green), skeleton (yellow), cropped around the walker.</p><div class=\"thumbs\">");
    for (index, rgb) in decoded {
        let (Some(key), Some(rec)) = (keys.iter().find(|k| k.index == index), capture.frame(index))
        else {
            continue;
        };
        let (jpeg, w, hh) = thumbnail(rgb, capture, rec)?;
        let angles = |l: &LegRecord| {
            format!(
                "hip {:+.1}° knee {:.1}° ankle {:+.1}°",
                l.hip_deg, l.knee_deg, l.ankle_deg
            )
        };
        let _ = write!(
            h,
            "<figure><img width=\"{w}\" height=\"{hh}\" alt=\"{}\" src=\"data:image/jpeg;base64,{}\"><figcaption><b>{}</b><br><span style=\"color:var(--left)\">L</span> {}<br><span style=\"color:var(--right)\">R</span> {}<br>pelvis rotation {:+.1}° (ankle: image plane)</figcaption></figure>",
            esc(&key.caption),
            base64(&jpeg),
            esc(&key.caption),
            angles(&rec.legs.left),
            angles(&rec.legs.right),
            rec.pelvis_rotation_deg
        );
    }
    h.push_str("</div></section>\n");
    let _ = write!(
        h,
        "</main>\n<footer>Generated by {} from capture format {} v{}. Self-contained: no external resources.</footer>\n</body>\n</html>\n",
        esc(capture.extras.generator.as_deref().unwrap_or("gaitcap")),
        esc(&capture.format),
        capture.version
    );
    Ok(h)
}

/// Writes the report of `capture` to `path` atomically (see [`render`]).
///
/// # Errors
/// As [`render`], or if the file cannot be written.
pub fn write(path: &Path, capture: &Capture, frames: &Path) -> Result<(), ReportError> {
    let page = render(capture, frames)?;
    write_bytes_atomic(path, page.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Direction;
    use crate::rig::fixture::normative_capture;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn forward_kinematic_capture_reprojects_exactly_and_has_cycles() {
        let cap = normative_capture(Direction::LeftToRight, 80, &[]);
        let errs = reprojection(&cap).unwrap();
        assert_eq!(errs.len(), 9);
        assert!(errs.iter().all(|e| e.max_px < 0.02), "{errs:?}");
        let ev = events::detect(&cap);
        let c = cycles(&cap, &ev);
        assert!(!c.is_empty(), "{ev:?}");
        assert!(c
            .iter()
            .all(|c| c.values.iter().all(|v| v.len() == CYCLE_SAMPLES)));
        let svg = cycle_chart(&c, &NormativeCurves::embedded(), Angle::Knee, 0.0).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polygon"),
            "{}",
            &svg[..200]
        );
    }
}
