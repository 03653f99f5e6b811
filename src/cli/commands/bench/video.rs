//! `gaitcap bench --video`: a video measured as a user runs it, as ratios to ffmpeg decoding it alone.
//!
//! The whole `gaitcap capture` command (exports and report included) runs in a fresh process, as does ffmpeg's
//! decode (`-f null`, every frame decoded and dropped) and the peak-memory capture; the stages are timed in
//! this process from the progress callback of the library's entry point.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use super::peak_of;
use crate::cli::exit::Lib;
use crate::pipeline::{PipelineConfig, Stage};

/// The measurements of one video.
#[derive(Debug, Serialize)]
pub(super) struct VideoRow {
    input: String,
    width: usize,
    height: usize,
    frames: usize,
    /// Best wall time of ffmpeg decoding the video alone, seconds.
    decode_s: f64,
    /// Best wall time of the whole `gaitcap capture` command, seconds.
    command_s: f64,
    /// `command_s / decode_s`.
    command_over_decode: f64,
    /// Each stage's wall time, seconds, and its time over the decode's.
    stages: Vec<StageTime>,
    /// Peak resident memory of the capture in a fresh process, MB.
    peak_memory_mb: Option<f64>,
}

/// One stage's time.
#[derive(Debug, Serialize)]
struct StageTime {
    stage: String,
    seconds: f64,
    over_decode: f64,
}

/// Best of `runs` wall times of `command`, which must succeed.
fn best_time(runs: usize, what: &str, mut command: impl FnMut() -> Command) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let out = command()
            .stdin(Stdio::null())
            .output()
            .with_context(|| format!("cannot run {what}"))?;
        if !out.status.success() {
            anyhow::bail!("{what} failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// Measures `video`: ffmpeg's decode, the whole command, the stages and the peak memory.
pub(super) fn measure(
    video: &Path,
    runs: usize,
    pipe: &PipelineConfig,
    config: Option<&Path>,
    tmp: &Path,
) -> Result<VideoRow> {
    let info = crate::io::probe(video, &crate::io::InputConfig::default()).lib()?;
    let decode_s = best_time(runs, "ffmpeg", || {
        let mut c = Command::new("ffmpeg");
        c.args(["-nostdin", "-v", "error", "-i"])
            .arg(video)
            .args(["-map", "0:v:0", "-f", "null", "-"]);
        c
    })?;
    let exe = std::env::current_exe()?;
    let out = tmp.join("capture");
    let command_s = best_time(runs, "gaitcap capture", || {
        let mut c = Command::new(&exe);
        c.arg("capture")
            .arg(video)
            .arg("--output")
            .arg(&out)
            .arg("--force");
        if let Some(file) = config {
            c.arg("--config").arg(file);
        }
        c
    })?;
    let mut stages: Vec<(Stage, f64)> = Vec::new();
    let mut current: Option<(Stage, Instant)> = None;
    let options = crate::CaptureOptions {
        settings: pipe.clone(),
        fps: None,
    };
    let captured = crate::capture_with(video, &options, &mut |stage| {
        if let Some((s, started)) = current.replace((stage, Instant::now())) {
            stages.push((s, started.elapsed().as_secs_f64()));
        }
    })
    .with_context(|| format!("cannot capture {}", video.display()))?;
    if let Some((s, started)) = current {
        stages.push((s, started.elapsed().as_secs_f64()));
    }
    Ok(VideoRow {
        input: video.display().to_string(),
        width: info.width,
        height: info.height,
        frames: captured.capture.source.frames,
        decode_s,
        command_s,
        command_over_decode: command_s / decode_s.max(1e-9),
        stages: stages
            .into_iter()
            .map(|(s, t)| StageTime {
                stage: s.label().to_string(),
                seconds: t,
                over_decode: t / decode_s.max(1e-9),
            })
            .collect(),
        peak_memory_mb: peak_of(video, config)?,
    })
}

/// Prints a [`VideoRow`] as a table.
#[allow(clippy::print_stdout)]
pub(super) fn print(r: &VideoRow) {
    println!(
        "{} ({}x{}, {} frames)",
        r.input, r.width, r.height, r.frames
    );
    println!(
        "  {:<26} {:>8.2} s  1.00x",
        "ffmpeg decode alone", r.decode_s
    );
    println!(
        "  {:<26} {:>8.2} s  {:.2}x",
        "gaitcap capture (whole)", r.command_s, r.command_over_decode
    );
    for s in &r.stages {
        println!(
            "    {:<24} {:>8.2} s  {:.2}x",
            s.stage, s.seconds, s.over_decode
        );
    }
    if let Some(p) = r.peak_memory_mb {
        println!("  peak memory of the capture {p:.0} MB");
    }
}
