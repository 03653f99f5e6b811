//! `gaitcap capture`: the whole extraction on a frame folder or video, writing `capture.json` and the
//! exports (BVH, glTF, GLB, USD, camera, contours) and `report.html` into one output folder.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::export::{write_all, ExportConfig, Format};
use crate::io::{self, InputConfig};
use crate::output::{write_bytes_atomic, Overwrite, StagedDir};
use crate::pipeline::{self, PipelineConfig, Stage, DEFAULT_HEIGHT_M};
use crate::rig::{self, Arms, RigConfig};

/// Arguments of `gaitcap capture`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A folder of PNG/JPEG frames, or a video (mp4, avi, mov, mkv, webm)
    pub input: PathBuf,
    /// Output folder (must not exist or be empty, unless --force)
    #[arg(short, long)]
    pub output: PathBuf,
    /// The walker's height in metres: sets the pixel-to-metre scale of stride, speed and exports
    #[arg(long, default_value_t = DEFAULT_HEIGHT_M)]
    pub height_m: f64,
    /// Frame rate (default: the video's own, or 25 for a frame folder)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Export formats, comma separated (`none` for capture.json only)
    #[arg(long, value_delimiter = ',', default_values = ["bvh", "gltf", "glb", "usd"])]
    pub format: Vec<String>,
    /// Arm motion in the exports: at rest (not measured) or a normative swing marked as synthesised
    #[arg(long, value_enum, default_value_t = Arms::Rest)]
    pub arms: Arms,
    /// Replace an existing output folder
    #[arg(long)]
    pub force: bool,
    /// Print no progress
    #[arg(long, short)]
    pub quiet: bool,
}

fn formats(names: &[String]) -> Result<Vec<Format>> {
    if names.iter().any(|n| n == "none") {
        return Ok(Vec::new());
    }
    names
        .iter()
        .map(|n| {
            <Format as clap::ValueEnum>::from_str(n, true).map_err(|_| {
                anyhow::anyhow!("unknown export format `{n}`; use bvh, gltf, glb, usd or none")
            })
        })
        .collect()
}

/// Runs `gaitcap capture`.
///
/// # Errors
/// Bad input, no walker found, or an output that cannot be written.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let formats = formats(&args.format)?;
    let overwrite = if args.force {
        Overwrite::Force
    } else {
        Overwrite::Refuse
    };
    // Refuse an existing output before any work is done.
    let staged = StagedDir::new(&args.output, overwrite)?;
    let started = Instant::now();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                .expect("valid template"),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    };
    bar.set_message(format!("reading {}", args.input.display()));
    let seq = io::open(
        &args.input,
        &InputConfig {
            fps: args.fps,
            keep_colour: false,
        },
    )?;
    let cfg = PipelineConfig {
        height_m: args.height_m,
        ..PipelineConfig::default()
    };
    let mut last = Instant::now();
    let mut timings: Vec<(Stage, f64)> = Vec::new();
    let mut current: Option<Stage> = None;
    let out = pipeline::run(&seq, &cfg, &mut |stage| {
        if let Some(s) = current.replace(stage) {
            timings.push((s, last.elapsed().as_secs_f64()));
        }
        last = Instant::now();
        bar.set_message(format!("{} ({} frames)", stage.label(), seq.info.frames));
    })
    .with_context(|| format!("cannot capture {}", args.input.display()))?;
    if let Some(s) = current {
        timings.push((s, last.elapsed().as_secs_f64()));
    }
    bar.set_message("writing results");
    let capture = &out.capture;
    let json = serde_json::to_vec_pretty(capture)?;
    write_bytes_atomic(&staged.path().join("capture.json"), &json)?;
    if !formats.is_empty() {
        let rig = rig::build(
            capture,
            &RigConfig {
                arms: args.arms,
                ..RigConfig::default()
            },
        )?;
        let export = ExportConfig {
            formats,
            ..ExportConfig::default()
        };
        write_all(staged.path(), &rig, capture, &export, Overwrite::Refuse)?;
    }
    bar.set_message("writing report.html");
    crate::report::html::write(&staged.path().join("report.html"), capture, &args.input)
        .context("cannot write report.html")?;
    let dir = staged.commit()?;
    bar.finish_and_clear();
    let gait = &capture.extras["gait"];
    if !args.quiet {
        for w in capture.extras["warnings"].as_array().into_iter().flatten() {
            eprintln!("warning: {}", w.as_str().unwrap_or_default());
        }
        let total = started.elapsed().as_secs_f64();
        println!(
            "captured {} of {} frames in {:.1} s ({:.0} frames/s) -> {}",
            capture.per_frame.len(),
            seq.info.frames,
            total,
            seq.info.frames as f64 / total.max(1e-9),
            dir.display()
        );
        println!(
            "  walking {}, gait period {:.2} frames ({:.2} s), cadence {:.1} steps/min, stride {:.2} m, speed {:.2} m/s (height {} m)",
            gait["direction"].as_str().unwrap_or_default(),
            capture.subject.gait_period_frames,
            gait["period_s"].as_f64().unwrap_or_default(),
            gait["cadence_steps_per_min"].as_f64().unwrap_or_default(),
            gait["stride_m"].as_f64().unwrap_or_default(),
            gait["speed_m_per_s"].as_f64().unwrap_or_default(),
            args.height_m
        );
        let stages: Vec<String> = timings
            .iter()
            .map(|(s, t)| format!("{} {:.2} s", s.label(), t))
            .collect();
        println!("  stages: {}", stages.join(", "));
    }
    Ok(())
}
