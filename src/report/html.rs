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

use thiserror::Error;

use super::charts::{confidence_chart, cycle_chart, draw_err, side_name, time_chart};
use super::metrics::{self, key_frames, Angle};
pub use super::metrics::{reprojection, JointError};
use crate::analysis::cycles::Tables;
use crate::analysis::events::{self, EventKind, Side};
use crate::capture::GaitSummary;
use crate::capture::{Capture, FrameRecord, LegRecord};
use crate::io::plane::Plane;
use crate::io::{FrameStream, InputConfig, IoError};
use crate::model::normative::NormativeCurves;
use crate::output::{write_bytes_atomic, OutputError};
use crate::report::draw::Rgb;
use crate::report::overlay::draw_frame;
use crate::rig::RigConfig;

/// Thumbnails wider than this are scaled down (pixels).
const THUMB_MAX_WIDTH: u32 = 480;
/// A reprojection error below this (pixels) is shown as a pass.
const REPROJECTION_OK_PX: f64 = 1.0;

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

/// Builds the page for `capture` with key-frame overlays from `frames` (the source frame folder or video);
/// the exports' reprojection is measured on the rig `rig_cfg` builds.
///
/// # Errors
/// If the frames cannot be read or do not match the capture, or a plot or image cannot be encoded.
pub fn render(
    capture: &Capture,
    frames: &Path,
    rig_cfg: &RigConfig,
) -> Result<String, ReportError> {
    let norm = NormativeCurves::embedded();
    let tables = Tables::of(capture);
    let (events, cycles, offset) = (&tables.events, &tables.cycles, tables.ankle_offset_deg);
    let mut h = String::with_capacity(1 << 20);
    head(&mut h, capture, frames);
    gait_section(&mut h, capture, events);
    warnings_section(&mut h, capture);
    reprojection_section(&mut h, capture, rig_cfg);
    chart_sections(&mut h, capture, events, (cycles, &norm, offset))?;
    h.push_str(&super::tables::section(&tables));
    frames_section(&mut h, capture, events, frames)?;
    let _ = write!(
        h,
        "</main>\n<footer>Generated by {} from capture format {} v{}. Self-contained: no external resources.</footer>\n</body>\n</html>\n",
        esc(capture.extras.generator.as_deref().unwrap_or("gaitcap")),
        esc(&capture.format),
        capture.version
    );
    Ok(h)
}

/// The page's head, style and header line.
fn head(h: &mut String, capture: &Capture, frames: &Path) {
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
        capture.source.fps,
        esc(capture.extras.generator.as_deref().unwrap_or("gaitcap")),
    );
}

/// Gait parameters, the near leg and the heel strikes.
fn gait_section(h: &mut String, capture: &Capture, events: &[events::Event]) {
    let gait = capture.extras.gait.as_ref();
    let num = |f: fn(&GaitSummary) -> f64| gait.map(f);
    let fps = capture.source.fps;
    // Gait parameters.
    h.push_str("<section id=\"gait\"><h2>Gait parameters</h2><div class=\"stats\">");
    let s = &capture.subject;
    let dir = gait.map_or(s.direction, |g| g.direction);
    stat(h, dir.label(), "walking direction");
    let period_s = num(|g| g.period_s).unwrap_or(s.gait_period_frames / fps.max(1e-9));
    stat(
        h,
        &format!("{period_s:.3} s"),
        &format!("gait period ({:.2} frames)", s.gait_period_frames),
    );
    let fmt = |v: Option<f64>, unit: &str, prec: usize| {
        v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.prec$} {unit}"))
    };
    stat(
        h,
        &fmt(num(|g| g.cadence_steps_per_min), "steps/min", 1),
        "cadence",
    );
    stat(h, &fmt(num(|g| g.stride_m), "m", 3), "stride length");
    stat(h, &fmt(num(|g| g.step_m), "m", 3), "step length");
    stat(h, &fmt(num(|g| g.speed_m_per_s), "m/s", 3), "walking speed");
    stat(
        h,
        &format!("{:.2} m", s.height_m),
        "walker height (sets the scale)",
    );
    stat(
        h,
        &format!("{:.1} px", s.height_px),
        "walker height in the image",
    );
    if let Some(near) = capture.extras.near_leg {
        stat(h, near.name(), "leg nearer the camera");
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
}

/// The capture's warnings.
fn warnings_section(h: &mut String, capture: &Capture) {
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
}

/// The exports' reprojection accuracy.
fn reprojection_section(h: &mut String, capture: &Capture, rig_cfg: &RigConfig) {
    // Reprojection.
    h.push_str("<section id=\"reprojection\"><h2>Reprojection accuracy of the exports</h2>");
    match reprojection(capture, rig_cfg) {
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
}

/// Angles over time and over the gait cycle, and confidence.
fn chart_sections(
    h: &mut String,
    capture: &Capture,
    events: &[events::Event],
    (cycles, norm, offset): (&[metrics::Cycle], &NormativeCurves, f64),
) -> Result<(), ReportError> {
    // Curves over time.
    h.push_str("<section id=\"time\"><h2>Joint angles over time</h2>");
    let _ = write!(
        h,
        "<p class=\"note\">Sagittal angles in degrees as defined in docs/conventions.md (flexion positive). <span class=\"key\" style=\"background:var(--left)\"></span>left leg, <span class=\"key\" style=\"background:var(--right)\"></span>right leg; dashed verticals mark heel strikes. The ankle is shown with a constant {offset:+.1}° removed (see below).</p><div class=\"grid\">"
    );
    for a in Angle::ALL {
        h.push_str(&time_chart(capture, events, a, offset)?);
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
        h.push_str(&cycle_chart(cycles, norm, a, offset)?);
    }
    h.push_str("</div></section>\n");

    // Confidence.
    h.push_str("<section id=\"confidence\"><h2>Confidence</h2><p class=\"note\">Per-leg confidence in [0, 1]: low where the leg is occluded or its edge evidence is weak.</p><div class=\"grid\">");
    h.push_str(&confidence_chart(capture, events)?);
    h.push_str("</div></section>\n");

    Ok(())
}

/// The key frames drawn over their source frames.
fn frames_section(
    h: &mut String,
    capture: &Capture,
    events: &[events::Event],
    frames: &Path,
) -> Result<(), ReportError> {
    // Key frames.
    let keys = key_frames(capture, events);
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
    Ok(())
}

/// Writes the report of `capture` to `path` atomically (see [`render`]).
///
/// # Errors
/// As [`render`], or if the file cannot be written.
pub fn write(
    path: &Path,
    capture: &Capture,
    frames: &Path,
    rig_cfg: &RigConfig,
) -> Result<(), ReportError> {
    let page = render(capture, frames, rig_cfg)?;
    write_bytes_atomic(path, page.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::cycles::cycles;
    use crate::body::Direction;
    use crate::report::metrics::CYCLE_SAMPLES;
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
        let errs = reprojection(&cap, &RigConfig::default()).unwrap();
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
