//! `gaitcap bench`: frames per second of every stage and of the whole capture, with and without JPEG
//! decoding, and peak memory, on a 720x576 synthetic sequence and on a bundled sample.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;

use super::capture::SettingsArgs;
use crate::cli::exit::Lib;
use crate::io::{self, InputConfig, Sequence};
use crate::output::Overwrite;
use crate::pipeline::{self, PipelineConfig, Stage};
use crate::synth::{self, FrameFormat, SynthConfig};

mod video;

/// Arguments of `gaitcap bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Runs of each measurement; the fastest is reported
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Frames of the synthetic 720x576 sequence
    #[arg(long, default_value_t = 100)]
    pub frames: usize,
    /// A frame folder or video to time besides the synthetic sequence (default: samples/synth-plain when
    /// present)
    #[arg(long)]
    pub sample: Option<PathBuf>,
    /// Print JSON instead of a table
    #[arg(long)]
    pub json: bool,
    /// Also measure peak memory of decoding + extraction on 100-, 200- and 300-frame 720x576 sequences
    /// (does memory grow linearly with the frames?)
    #[arg(long)]
    pub memory: bool,
    /// A video (e.g. a 4K phone clip) to measure as a user runs it: the whole `gaitcap capture` command
    /// (exports and report included) against ffmpeg decoding it alone, the time of each stage, and the peak
    /// memory of the capture in a fresh process
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Internal: capture this frame folder or video as `gaitcap capture` does (working resolution included)
    /// and print the process's peak memory in MB (the memory scan runs each size in a fresh process, so
    /// earlier allocations do not count)
    #[arg(long, hide = true)]
    pub peak_of: Option<PathBuf>,
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// One input's timings.
#[derive(Debug, Serialize)]
struct Row {
    input: String,
    width: usize,
    height: usize,
    frames: usize,
    decode_fps: f64,
    stages_fps: Vec<(String, f64)>,
    extraction_fps: f64,
    end_to_end_fps: f64,
}

/// Peak memory of one sequence length.
#[derive(Debug, Serialize)]
struct MemoryRow {
    frames: usize,
    peak_memory_mb: Option<f64>,
}

/// Peak resident memory of this process so far, MB (Linux `VmHWM`), if known.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn time_input(name: &str, path: &Path, runs: usize, pipe: &PipelineConfig) -> Result<Row> {
    let mut best_decode = f64::MAX;
    let mut best_total = f64::MAX;
    let mut best_stages: Vec<(Stage, f64)> = Vec::new();
    let mut seq: Option<Sequence> = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let s = io::open(path, &InputConfig::default()).lib()?;
        let decode = t.elapsed().as_secs_f64();
        best_decode = best_decode.min(decode);
        let mut stages: Vec<(Stage, f64)> = Vec::new();
        let mut current: Option<(Stage, Instant)> = None;
        let t = Instant::now();
        pipeline::run(&s, pipe, &mut |stage| {
            if let Some((st, started)) = current.replace((stage, Instant::now())) {
                stages.push((st, started.elapsed().as_secs_f64()));
            }
        })
        .lib()
        .with_context(|| format!("cannot capture {}", path.display()))?;
        if let Some((st, started)) = current {
            stages.push((st, started.elapsed().as_secs_f64()));
        }
        let total = t.elapsed().as_secs_f64();
        if total < best_total {
            best_total = total;
            best_stages = stages;
        }
        seq = Some(s);
    }
    let seq = seq.context("no run")?;
    let n = seq.info.frames as f64;
    Ok(Row {
        input: name.to_string(),
        width: seq.info.width,
        height: seq.info.height,
        frames: seq.info.frames,
        decode_fps: n / best_decode,
        stages_fps: best_stages
            .iter()
            .map(|(s, t)| (s.label().to_string(), n / t.max(1e-9)))
            .collect(),
        extraction_fps: n / best_total,
        end_to_end_fps: n / (best_total + best_decode),
    })
}

/// Runs `gaitcap bench`.
///
/// # Errors
/// If the synthetic sequence cannot be written or an input cannot be captured.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let pipe = args.settings.pipeline(None)?;
    if args.settings.print(&pipe)? {
        return Ok(());
    }
    if let Some(dir) = &args.peak_of {
        let options = crate::CaptureOptions {
            settings: pipe.clone(),
            fps: None,
        };
        crate::capture(dir, &options)
            .with_context(|| format!("cannot capture {}", dir.display()))?;
        println!(
            "{}",
            peak_memory_mb().context("peak memory is not known here")?
        );
        return Ok(());
    }
    let tmp = tempfile_dir()?;
    if let Some(video) = &args.video {
        let row = video::measure(
            video,
            args.runs,
            &pipe,
            args.settings.config.as_deref(),
            &tmp,
        );
        let _ = std::fs::remove_dir_all(&tmp);
        let row = row?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&row)?);
        } else {
            video::print(&row);
        }
        return Ok(());
    }
    let cfg = SynthConfig {
        frames: args.frames,
        seed: 3,
        format: FrameFormat::Jpg,
        ..SynthConfig::default()
    };
    let out = synth::render(&cfg).lib()?;
    let dir = tmp.join("synth-720x576");
    synth::write(&out, &cfg, &dir, Overwrite::Force, &|| {}).lib()?;
    let mut rows = vec![time_input(
        "synthetic 720x576 JPEG",
        &dir,
        args.runs,
        &pipe,
    )?];
    let sample = args
        .sample
        .clone()
        .or_else(|| Some(PathBuf::from("samples/synth-plain")).filter(|p| p.exists()));
    if let Some(s) = &sample {
        rows.push(time_input(&s.display().to_string(), s, args.runs, &pipe)?);
    }
    let mut memory = Vec::new();
    if args.memory {
        for frames in [100, 200, 300] {
            let cfg = SynthConfig {
                frames,
                ..cfg.clone()
            };
            let dir = tmp.join(format!("synth-{frames}"));
            // Render and write, then free the renderer's frames before measuring.
            synth::write(
                &synth::render(&cfg).lib()?,
                &cfg,
                &dir,
                Overwrite::Force,
                &|| {},
            )
            .lib()?;
            memory.push(MemoryRow {
                frames,
                peak_memory_mb: peak_of(&dir, args.settings.config.as_deref())?,
            });
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    let peak = peak_memory_mb();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"inputs": rows, "peak_memory_mb": peak, "memory": memory})
            )?
        );
        return Ok(());
    }
    for r in &rows {
        println!(
            "{} ({}x{}, {} frames)",
            r.input, r.width, r.height, r.frames
        );
        println!("  {:<22} {:>10.1} frames/s", "JPEG decoding", r.decode_fps);
        for (s, fps) in &r.stages_fps {
            println!("  {s:<22} {fps:>10.1} frames/s");
        }
        println!(
            "  {:<22} {:>10.1} frames/s",
            "extraction (decoded)", r.extraction_fps
        );
        println!(
            "  {:<22} {:>10.1} frames/s",
            "end to end (+ decode)", r.end_to_end_fps
        );
    }
    if !memory.is_empty() {
        println!("peak memory of decoding + extraction, 720x576 JPEG:");
        for m in &memory {
            if let Some(p) = m.peak_memory_mb {
                println!(
                    "  {:>4} frames {p:>8.0} MB ({:.2} MB/frame)",
                    m.frames,
                    p / m.frames as f64
                );
            }
        }
    }
    if let Some(p) = peak {
        println!("peak memory of the whole bench process (renderer included) {p:.0} MB");
    }
    Ok(())
}

/// Peak memory, MB, of capturing `input` in a fresh `gaitcap bench --peak-of` process.
fn peak_of(input: &Path, config: Option<&Path>) -> Result<Option<f64>> {
    let mut measure = std::process::Command::new(std::env::current_exe()?);
    measure.arg("bench").arg("--peak-of").arg(input);
    if let Some(file) = config {
        measure.arg("--config").arg(file);
    }
    let out = measure
        .output()
        .context("cannot run the memory measurement")?;
    if !out.status.success() {
        anyhow::bail!(
            "memory measurement of {} failed: {}",
            input.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().parse().ok())
}

fn tempfile_dir() -> Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("gaitcap-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}
