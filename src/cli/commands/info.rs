//! `gaitcap info INPUT`: what gaitcap sees in an input, without processing it.

use std::path::PathBuf;

use anyhow::Result;

use crate::cli::exit::Lib;
use crate::io::{FrameStream, InputConfig};

/// Arguments of `gaitcap info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A folder of PNG/JPEG frames, or a video (mp4, avi, mov, mkv, webm)
    pub input: PathBuf,
    /// Frame rate to assume (default: the video's own, or 25 for a frame folder)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Decode every frame to check that all of them are readable and of one size
    #[arg(long)]
    pub check: bool,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

/// Runs `gaitcap info`.
///
/// # Errors
/// If the input cannot be opened, or (with `--check`) a frame cannot be decoded.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let config = InputConfig {
        fps: args.fps,
        keep_colour: false,
    };
    let mut stream = FrameStream::open(&args.input, &config).lib()?;
    let mut info = stream.info().clone();
    if args.check {
        let mut n = 0;
        for frame in stream.by_ref() {
            frame.lib()?;
            n += 1;
        }
        info.frames = n;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        println!("source  {}", info.source.display());
        println!("size    {}x{}", info.width, info.height);
        println!("fps     {}", info.fps);
        println!(
            "frames  {}{}",
            info.frames,
            if args.check { " (all decoded)" } else { "" }
        );
    }
    Ok(())
}
