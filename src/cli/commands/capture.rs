//! `gaitcap capture`: the whole extraction on a frame folder or video, writing `capture.json` and the
//! exports (BVH, glTF, GLB, USD, camera, contours) and `report.html` into one output folder.
//!
//! One input is captured into the output folder itself. Several inputs, a folder of sequences or a
//! `--manifest` make a batch (`super::batch`): one output folder per sequence, run in parallel.

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use super::batch;
use crate::capture::Capture;
use crate::cli::batch::{is_collection, Shard, CAPTURE_FILE};
use crate::cli::exit::Lib;
use crate::config;
use crate::output::export::{write_all, ExportConfig, Format};
use crate::output::fbx::FbxSettings;
use crate::output::{write_bytes_atomic, Overwrite, StagedDir};
use crate::pipeline::{CaptureOptions, PipelineConfig, Stage};
use crate::rig::{self, Arms, RigConfig};

/// Arguments of `gaitcap capture`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = AFTER_HELP)]
pub struct Args {
    /// Sequences: frame folders (PNG/JPEG) or videos (mp4, avi, mov, mkv, webm), or folders of sequences
    #[arg(
        value_name = "INPUT",
        required_unless_present_any = ["manifest", "print_config"],
        conflicts_with = "manifest"
    )]
    pub inputs: Vec<PathBuf>,
    /// Output folder (must not exist or be empty, unless --force); for a batch, the parent of one folder per
    /// sequence
    #[arg(
        short,
        long,
        required_unless_present_any = ["manifest", "print_config"],
        conflicts_with = "manifest"
    )]
    pub output: Option<PathBuf>,
    /// Batch from a manifest: `.csv` with header input,output[,height_m][,fps] or `.jsonl` with those keys;
    /// relative paths are taken from the manifest's folder
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// Take only share I of N of the batch (every N-th sequence from the I-th, 1-based), for job arrays
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Sequences captured at once in a batch (default: the number of cores, at most 4)
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<NonZeroUsize>,
    /// Treat even a single input as a batch (OUTPUT becomes the parent of its folder)
    #[arg(long)]
    pub batch: bool,
    /// Write a batch summary, one row per sequence: `.csv` or `.jsonl`
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// The walker's height in metres: sets the pixel-to-metre scale of stride, speed and exports (default:
    /// `height_m` of the --config file, else 1.75)
    #[arg(long)]
    pub height_m: Option<f64>,
    /// Frame rate (default: the video's own, or 25 for a frame folder)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Export formats, comma separated: bvh, gltf, glb, usd, fbx, c3d (`none` for capture.json and the tables only)
    #[arg(long, value_delimiter = ',', default_values = ["bvh", "gltf", "glb", "usd"])]
    pub format: Vec<String>,
    /// For --format fbx: a Blender executable or a Python with bpy (default: $GAITCAP_BLENDER, a
    /// .venv/bin/python with bpy in or above the current folder or gaitcap's, `blender` on PATH)
    #[arg(long, value_name = "PATH")]
    pub blender: Option<PathBuf>,
    /// Arm motion in the exports: at rest (not measured) or a normative swing marked as synthesised
    #[arg(long, value_enum, default_value_t = Arms::Rest)]
    pub arms: Arms,
    /// Replace an existing output folder; in a batch, also redo sequences already captured
    #[arg(long)]
    pub force: bool,
    /// Print no progress (and, for a batch, no summary table; failures are still reported)
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub settings: SettingsArgs,
}

/// The pipeline's settings, from a file, shown or applied (shared by the commands that run the pipeline).
#[derive(Debug, clap::Args)]
pub struct SettingsArgs {
    /// Settings of every stage from a TOML file (keys it does not hold keep their defaults; see
    /// --print-config)
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print the full effective settings as TOML (readable by --config) and exit
    #[arg(long)]
    pub print_config: bool,
    /// Cutoff of the zero-lag Butterworth low-pass on the angles and joints, Hz (default: `filter.cutoff_hz`
    /// of the --config file, else 6)
    #[arg(long, value_name = "HZ", conflicts_with = "no_filter")]
    pub filter_hz: Option<f64>,
    /// Keep the angles and joints unfiltered
    #[arg(long)]
    pub no_filter: bool,
}

impl SettingsArgs {
    /// The effective settings: the --config file's, or the defaults, with the walker's height from
    /// `height_m` when given; checked.
    ///
    /// # Errors
    /// A settings file that cannot be read, has unknown keys or values out of range.
    pub fn pipeline(&self, height_m: Option<f64>) -> Result<PipelineConfig> {
        let mut cfg = match &self.config {
            Some(path) => config::read(path).lib()?,
            None => PipelineConfig::default(),
        };
        if let Some(h) = height_m {
            cfg.height_m = h;
        }
        if let Some(hz) = self.filter_hz {
            cfg.filter.cutoff_hz = hz;
            cfg.filter.enabled = true;
        }
        if self.no_filter {
            cfg.filter.enabled = false;
        }
        cfg.validate().lib()?;
        Ok(cfg)
    }

    /// Prints `cfg` as TOML when --print-config is given; returns whether it did.
    ///
    /// # Errors
    /// The TOML encoder's.
    #[allow(clippy::print_stdout)]
    pub fn print(&self, cfg: &PipelineConfig) -> Result<bool> {
        if self.print_config {
            print!("{}", config::to_toml(cfg)?);
        }
        Ok(self.print_config)
    }
}

const AFTER_HELP: &str = "\
Batch: several INPUTs, a folder whose entries are sequences (sub-folders of frames and/or videos), or \
--manifest make OUTPUT a parent folder with one folder per sequence, named after the input (`-2`, `-3` \
added on collisions). Sequences run in parallel (--jobs) with one progress bar; a sequence that fails is \
reported and skipped, and a table sums up at the end. A sequence whose output folder already holds a \
readable capture.json is skipped unless --force. Exit code: 0 when every sequence is ok or skipped, 1 when \
any failed (or the batch could not start), 2 for bad usage.

Examples:
  gaitcap capture walk.mp4 -o out/walk --height-m 1.7
  gaitcap capture database/ -o out --jobs 2 --summary out/summary.csv
  gaitcap capture --manifest db.csv --shard 3/8";

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
        .map_err(|e: crate::cli::batch::BatchError| e.to_string())
}

fn formats(names: &[String]) -> Result<Vec<Format>> {
    if names.iter().any(|n| n == "none") {
        return Ok(Vec::new());
    }
    names
        .iter()
        .map(|n| {
            <Format as clap::ValueEnum>::from_str(n, true).map_err(|_| {
                anyhow::anyhow!(
                    "unknown export format `{n}`; use bvh, gltf, glb, usd, fbx, c3d or none"
                )
            })
        })
        .collect()
}

/// What every capture of one command shares.
#[derive(Debug)]
pub(crate) struct Settings {
    /// Every stage's settings (the walker's height the default for sequences that give none).
    pub pipeline: PipelineConfig,
    /// Export formats.
    pub formats: Vec<Format>,
    /// The FBX converter (found before any capture starts).
    pub fbx: FbxSettings,
    /// Arm motion in the exports.
    pub arms: Arms,
    /// Whether an output folder holding results may be replaced.
    pub overwrite: Overwrite,
}

/// One sequence to capture.
#[derive(Debug)]
pub(crate) struct Target<'a> {
    /// Frame folder or video.
    pub input: &'a Path,
    /// Output folder.
    pub output: &'a Path,
    /// The walker's height, metres.
    pub height_m: f64,
    /// Frame rate, `None` for the input's own.
    pub fps: Option<f64>,
}

/// What one capture produced.
#[derive(Debug)]
pub(crate) struct Captured {
    /// The capture (as written to `capture.json`).
    pub capture: Capture,
    /// The output folder, now in place.
    pub dir: PathBuf,
    /// Wall time of each pipeline stage, seconds.
    pub timings: Vec<(Stage, f64)>,
}

/// Captures one sequence into its own output folder, staged and renamed into place when complete.
/// `progress` gets a short message as each step starts.
///
/// # Errors
/// An output that holds results (unless forced), bad input, no walker found, or a write error.
pub(crate) fn capture_one(
    target: &Target<'_>,
    settings: &Settings,
    progress: &mut dyn FnMut(String),
) -> Result<Captured> {
    // Refuse an existing output before any work is done.
    let staged = StagedDir::new(target.output, settings.overwrite).lib()?;
    progress(format!("reading {}", target.input.display()));
    let options = CaptureOptions {
        settings: PipelineConfig {
            height_m: target.height_m,
            ..settings.pipeline.clone()
        },
        fps: target.fps,
    };
    let mut last = Instant::now();
    let mut timings: Vec<(Stage, f64)> = Vec::new();
    let mut current: Option<Stage> = None;
    let out = crate::capture_with(target.input, &options, &mut |stage| {
        if let Some(s) = current.replace(stage) {
            timings.push((s, last.elapsed().as_secs_f64()));
        }
        last = Instant::now();
        progress(stage.label().to_string());
    })
    .map_err(|e| {
        // The stages' failures say which input they are about; reading one names it already.
        let about_input = matches!(e, crate::Error::Pipeline(_) | crate::Error::Config(_));
        let e = anyhow::Error::new(e);
        if about_input {
            e.context(format!("cannot capture {}", target.input.display()))
        } else {
            e
        }
    })?;
    if let Some(s) = current {
        timings.push((s, last.elapsed().as_secs_f64()));
    }
    progress("writing results".into());
    let capture = out.capture;
    let json = serde_json::to_vec_pretty(&capture)?;
    write_bytes_atomic(&staged.path().join(CAPTURE_FILE), &json).lib()?;
    crate::output::tables::write_tables(staged.path(), &capture).lib()?;
    // One rig's settings for the exports and the report's measure of them.
    let rig_cfg = RigConfig {
        arms: settings.arms,
        ..RigConfig::default()
    };
    if !settings.formats.is_empty() {
        let rig = rig::build(&capture, &rig_cfg).lib()?;
        let export = ExportConfig {
            formats: settings.formats.clone(),
            fbx: settings.fbx.clone(),
            ..ExportConfig::default()
        };
        write_all(staged.path(), &rig, &capture, &export, Overwrite::Refuse).lib()?;
    }
    progress("writing report.html".into());
    crate::report::html::write(
        &staged.path().join("report.html"),
        &capture,
        target.input,
        &rig_cfg,
    )
    .lib()
    .context("cannot write report.html")?;
    let dir = staged.commit().lib()?;
    Ok(Captured {
        capture,
        dir,
        timings,
    })
}

/// Runs `gaitcap capture`.
///
/// # Errors
/// Bad input, no walker found, or an output that cannot be written; for a batch, any sequence failed.
pub fn run(args: &Args) -> Result<()> {
    let pipeline = args.settings.pipeline(args.height_m)?;
    if args.settings.print(&pipeline)? {
        return Ok(());
    }
    let formats = formats(&args.format)?;
    // A missing Blender is reported before minutes of capture, not after.
    let converter = Format::converter(
        &formats,
        &FbxSettings {
            converter: args.blender.clone(),
        },
    )
    .lib()?;
    let settings = Settings {
        pipeline,
        formats,
        fbx: FbxSettings {
            converter: converter.map(|c| c.program().to_path_buf()),
        },
        arms: args.arms,
        overwrite: if args.force {
            Overwrite::Force
        } else {
            Overwrite::Refuse
        },
    };
    let single = args.manifest.is_none()
        && !args.batch
        && args.inputs.len() == 1
        && !is_collection(&args.inputs[0]);
    if !single {
        return batch::run(args, &settings);
    }
    if args.shard.is_some() || args.summary.is_some() {
        bail!("--shard and --summary apply to a batch (several inputs, a folder of sequences or --manifest)\n\nhint: add --batch to treat one input as a batch of one (OUTPUT then becomes its parent folder)");
    }
    let (input, output) = match (args.inputs.first(), &args.output) {
        (Some(i), Some(o)) => (i, o),
        _ => bail!("capture needs an input and --output"),
    };
    run_single(
        &Target {
            input,
            output,
            height_m: settings.pipeline.height_m,
            fps: args.fps,
        },
        &settings,
        args.quiet,
    )
}

#[allow(clippy::print_stdout)]
fn run_single(target: &Target<'_>, settings: &Settings, quiet: bool) -> Result<()> {
    let started = Instant::now();
    let bar = if quiet {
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
    let done = capture_one(target, settings, &mut |m| bar.set_message(m));
    bar.finish_and_clear();
    let Captured {
        capture,
        dir,
        timings,
    } = done?;
    if quiet {
        return Ok(());
    }
    let gait = capture.extras.gait.as_ref();
    for w in capture.extras.warnings() {
        eprintln!("warning: {w}");
    }
    let total = started.elapsed().as_secs_f64();
    let frames = capture.source.frames;
    println!(
        "captured {} of {} frames in {:.1} s ({:.0} frames/s) -> {}",
        capture.per_frame.len(),
        frames,
        total,
        frames as f64 / total.max(1e-9),
        dir.display()
    );
    println!(
        "  walking {}, gait period {:.2} frames ({:.2} s), cadence {:.1} steps/min, stride {:.2} m, speed {:.2} m/s (height {} m)",
        gait.map_or("", |g| g.direction.label()),
        capture.subject.gait_period_frames,
        gait.map_or(0.0, |g| g.period_s),
        gait.map_or(0.0, |g| g.cadence_steps_per_min),
        gait.map_or(0.0, |g| g.stride_m),
        gait.map_or(0.0, |g| g.speed_m_per_s),
        target.height_m
    );
    let stages: Vec<String> = timings
        .iter()
        .map(|(s, t)| format!("{} {:.2} s", s.label(), t))
        .collect();
    println!("  stages: {}", stages.join(", "));
    Ok(())
}
