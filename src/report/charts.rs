//! The charts of `report.html`, drawn as inline SVG with `plotters`: the angles over time with the heel
//! strikes, the angles over the gait cycle against the normative mean ± 1 SD, and per-leg confidence.
//!
//! **In:** a [`Capture`], its events and cycles ([`super::metrics`]). **Out:** SVG text.

use plotters::prelude::*;

use super::html::ReportError;
use super::metrics::{leg, Angle, Cycle, CYCLE_SAMPLES};
use crate::analysis::events::{self, EventKind, Side};
use crate::capture::{Capture, FrameRecord};
use crate::model::normative::NormativeCurves;
use crate::report::overlay::{LEFT, RIGHT};

/// Chart size in SVG user units.
pub(super) const CHART: (u32, u32) = (640, 320);

pub(super) const LEFT_C: RGBColor = RGBColor(LEFT[0], LEFT[1], LEFT[2]);

pub(super) const RIGHT_C: RGBColor = RGBColor(RIGHT[0], RIGHT[1], RIGHT[2]);

pub(super) const PELVIS_C: RGBColor = RGBColor(120, 70, 170);

pub(super) const NORM_C: RGBColor = RGBColor(90, 90, 90);

pub(super) fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

pub(super) fn side_colour(side: Side) -> RGBColor {
    match side {
        Side::Left => LEFT_C,
        Side::Right => RIGHT_C,
    }
}

/// A line on a chart: one or more unconnected runs of points.
pub(super) struct Line {
    pub(super) label: String,
    pub(super) colour: RGBColor,
    pub(super) width: u32,
    pub(super) opacity: f64,
    pub(super) runs: Vec<Vec<(f64, f64)>>,
}

/// One leg's curve over time, in that leg's colour.
pub(super) fn leg_line(side: Side, runs: Vec<Vec<(f64, f64)>>) -> Line {
    Line {
        label: format!("{} leg", side_name(side)),
        colour: side_colour(side),
        width: 2,
        opacity: 1.0,
        runs,
    }
}

/// A vertical event marker.
pub(super) struct Marker {
    pub(super) x: f64,
    pub(super) colour: RGBColor,
}

/// A normative band: (x, mean, sd) points and its legend label.
pub(super) type BandPoints = (Vec<(f64, f64, f64)>, String);

pub(super) struct Chart<'a> {
    pub(super) title: &'a str,
    pub(super) x_desc: &'a str,
    pub(super) y_desc: &'a str,
    pub(super) x_range: (f64, f64),
    /// Fixed y range, or fitted to the data.
    pub(super) y_range: Option<(f64, f64)>,
    /// Decimals of the y tick labels.
    pub(super) y_prec: usize,
    /// (x, mean, sd) and legend label.
    pub(super) band: Option<BandPoints>,
    pub(super) lines: Vec<Line>,
    pub(super) markers: Vec<Marker>,
    /// Where the legend goes.
    pub(super) legend: SeriesLabelPosition,
}

pub(super) fn draw_err(e: impl std::fmt::Display) -> ReportError {
    ReportError::Draw(e.to_string())
}

impl Chart<'_> {
    pub(super) fn fitted_y(&self) -> (f64, f64) {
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

    pub(super) fn svg(&self) -> Result<String, ReportError> {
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
pub(super) fn time_runs(
    capture: &Capture,
    value: impl Fn(&FrameRecord) -> f64,
) -> Vec<Vec<(f64, f64)>> {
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

pub(super) fn time_range(capture: &Capture) -> (f64, f64) {
    let fps = capture.source.fps.max(1e-9);
    let a = capture.per_frame.first().map_or(0, |f| f.index) as f64 / fps;
    let b = capture.per_frame.last().map_or(1, |f| f.index) as f64 / fps;
    if b > a {
        (a, b)
    } else {
        (a, a + 1.0 / fps)
    }
}

pub(super) fn strike_markers(capture: &Capture, events: &[events::Event]) -> Vec<Marker> {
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

pub(super) fn time_chart(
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

pub(super) fn cycle_chart(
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

pub(super) fn confidence_chart(
    capture: &Capture,
    events: &[events::Event],
) -> Result<String, ReportError> {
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
