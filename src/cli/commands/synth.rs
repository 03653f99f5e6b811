//! `gaitcap synth -o DIR`: renders a synthetic side-on walker with ground truth.

use std::path::PathBuf;

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::exit::Lib;
use crate::output::Overwrite;
use crate::synth::{self, Background, FrameFormat, SynthConfig, Trousers, WalkDirection};

/// Backdrop choices.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum BackgroundArg {
    /// Studio: near-uniform with a slight gradient
    Plain,
    /// Street: textured scene, uneven light, sensor noise, flicker
    Clutter,
}

/// Direction choices.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DirectionArg {
    /// Left to right
    Ltr,
    /// Right to left
    Rtl,
}

/// Trouser choices.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum TrousersArg {
    /// Ordinary tapered trousers
    Normal,
    /// Wide, nearly straight trousers
    Wide,
}

/// Frame format choices.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FormatArg {
    /// Lossless PNG
    Png,
    /// JPEG, quality 90
    Jpg,
}

/// Arguments of `gaitcap synth`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder: gets `frames/`, `masks/` and `truth.json`
    #[arg(short, long)]
    pub output: PathBuf,
    /// Number of frames
    #[arg(long, default_value_t = 100)]
    pub frames: usize,
    /// Frame rate
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Frame size, `WIDTHxHEIGHT`
    #[arg(long, default_value = "720x576")]
    pub size: String,
    /// Backdrop
    #[arg(long, value_enum, default_value_t = BackgroundArg::Plain)]
    pub background: BackgroundArg,
    /// Walking direction
    #[arg(long, value_enum, default_value_t = DirectionArg::Ltr)]
    pub direction: DirectionArg,
    /// Add a brighter figure walking behind the walker at another velocity
    #[arg(long)]
    pub distractor: bool,
    /// Trousers
    #[arg(long, value_enum, default_value_t = TrousersArg::Normal)]
    pub trousers: TrousersArg,
    /// Seed: the same seed gives the same sequence on every run and machine
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Format of the frames (masks are always PNG)
    #[arg(long, value_enum, default_value_t = FormatArg::Png)]
    pub format: FormatArg,
    /// A BVH take (CMU skeleton, e.g. `samples/mocap/cmu_35_01.bvh`) that drives the walker: its sagittal
    /// angles, pelvic rotation, cadence and vertical oscillation instead of the normative curves
    #[arg(long, value_name = "FILE.bvh")]
    pub motion: Option<PathBuf>,
    /// Replace an output folder that already holds results
    #[arg(long)]
    pub force: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let parsed = s
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some(wh) => Ok(wh),
        None => bail!("`--size {s}` is not `WIDTHxHEIGHT`\n\nhint: for example `--size 720x576`"),
    }
}

/// The library configuration for these arguments.
///
/// # Errors
/// If `--size` is malformed.
pub fn config(args: &Args) -> Result<SynthConfig> {
    let (width, height) = parse_size(&args.size)?;
    Ok(SynthConfig {
        frames: args.frames,
        fps: args.fps,
        width,
        height,
        background: match args.background {
            BackgroundArg::Plain => Background::Plain,
            BackgroundArg::Clutter => Background::Clutter,
        },
        direction: match args.direction {
            DirectionArg::Ltr => WalkDirection::Ltr,
            DirectionArg::Rtl => WalkDirection::Rtl,
        },
        distractor: args.distractor,
        trousers: match args.trousers {
            TrousersArg::Normal => Trousers::Normal,
            TrousersArg::Wide => Trousers::Wide,
        },
        seed: args.seed,
        format: match args.format {
            FormatArg::Png => FrameFormat::Png,
            FormatArg::Jpg => FrameFormat::Jpg,
        },
        motion: args.motion.clone(),
    })
}

/// Runs `gaitcap synth`.
///
/// # Errors
/// If a setting is invalid, the output holds results and `--force` is not given, or writing fails.
pub fn run(args: &Args) -> Result<()> {
    let config = config(args)?;
    let overwrite = if args.force {
        Overwrite::Force
    } else {
        Overwrite::Refuse
    };
    // Refuse before rendering, so a forgotten `--force` costs nothing.
    if overwrite == Overwrite::Refuse
        && args.output.exists()
        && std::fs::read_dir(&args.output)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        return Err(crate::Error::from(crate::output::OutputError::Exists {
            path: args.output.display().to_string(),
        })
        .into());
    }
    let out = synth::render(&config).lib()?;
    let bar = ProgressBar::new(config.frames as u64);
    bar.set_style(
        ProgressStyle::with_template("writing {bar:30} {pos}/{len} frames")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let dir = synth::write(&out, &config, &args.output, overwrite, &|| bar.inc(1)).lib()?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {} frames, masks and truth.json to {}",
        config.frames,
        dir.display()
    );
    Ok(())
}
