//! `gaitcap report`: (re)builds the self-contained HTML report of an existing capture.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::capture::Capture;
use crate::cli::exit::Lib;
use crate::output::OutputError;
use crate::report::html;
use crate::rig::RigConfig;

/// Arguments of `gaitcap report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The capture (`capture.json`)
    pub capture: PathBuf,
    /// The source frames or video the capture was made from (key frames are drawn from it)
    #[arg(long)]
    pub frames: PathBuf,
    /// The page to write
    #[arg(short, long, default_value = "report.html")]
    pub output: PathBuf,
    /// Overwrite an existing page
    #[arg(long)]
    pub force: bool,
}

/// Runs `gaitcap report`.
///
/// # Errors
/// If the capture or frames cannot be read, they do not match, or the page exists (without `--force`) or
/// cannot be written.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    if args.output.exists() && !args.force {
        return Err(crate::Error::from(OutputError::Exists {
            path: args.output.display().to_string(),
        })
        .into());
    }
    let capture = Capture::read(&args.capture).lib()?;
    // The default rig, the one `gaitcap export` builds without options.
    html::write(&args.output, &capture, &args.frames, &RigConfig::default())
        .lib()
        .with_context(|| format!("cannot write the report {}", args.output.display()))?;
    println!("wrote {}", args.output.display());
    Ok(())
}
