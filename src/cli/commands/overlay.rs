//! `gaitcap overlay`: a capture drawn over its source frames, as PNGs and optionally an mp4.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use crate::capture::Capture;
use crate::cli::exit::Lib;
use crate::io::{FrameStream, InputConfig};
use crate::output::{OutputError, Overwrite, StagedDir};
use crate::report::overlay::{draw_frame, draw_missing, VideoWriter};

/// Arguments of `gaitcap overlay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The capture (`capture.json`)
    pub capture: PathBuf,
    /// The source frames or video the capture was made from
    #[arg(long)]
    pub frames: PathBuf,
    /// Output folder for the overlay PNGs
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also encode the overlays as an mp4 (H.264) at the capture's frame rate
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Overwrite existing outputs
    #[arg(long)]
    pub force: bool,
}

/// Runs `gaitcap overlay`.
///
/// # Errors
/// If the capture or frames cannot be read, they do not match, or an output cannot be written.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let capture = Capture::read(&args.capture).lib()?;
    let overwrite = if args.force {
        Overwrite::Force
    } else {
        Overwrite::Refuse
    };
    let config = InputConfig {
        fps: Some(capture.source.fps),
        keep_colour: true,
    };
    let stream = FrameStream::open(&args.frames, &config).lib()?;
    let info = stream.info().clone();
    if (info.width, info.height)
        != (
            capture.source.width as usize,
            capture.source.height as usize,
        )
    {
        bail!(
            "{}: frames are {}x{} but {} was captured from {}x{} frames",
            args.frames.display(),
            info.width,
            info.height,
            args.capture.display(),
            capture.source.width,
            capture.source.height
        );
    }
    if let Some(v) = &args.video {
        if v.exists() && overwrite == Overwrite::Refuse {
            return Err(crate::Error::from(OutputError::Exists {
                path: v.display().to_string(),
            })
            .into());
        }
    }
    let staged = StagedDir::new(&args.output, overwrite).lib()?;
    let video_tmp = args.video.as_ref().map(|v| {
        let name = v
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        v.with_file_name(format!(".{name}.{}.tmp.mp4", std::process::id()))
    });
    let mut video = match &video_tmp {
        Some(t) => Some(VideoWriter::start(
            t,
            info.width,
            info.height,
            capture.source.fps,
        )?),
        None => None,
    };
    let mut n = 0;
    let result = (|| -> Result<()> {
        for frame in stream {
            let frame = frame.lib()?;
            let mut rgb = frame.colour.context("colour frames were asked for")?;
            match capture.frame(frame.index) {
                Some(rec) => draw_frame(&mut rgb, &capture, rec),
                None => draw_missing(&mut rgb, frame.index, capture.subject.height_px),
            }
            let path = staged.path().join(format!("{:06}.png", frame.index));
            let bytes: Vec<u8> = rgb.as_slice().iter().flatten().copied().collect();
            image::save_buffer(
                &path,
                &bytes,
                info.width as u32,
                info.height as u32,
                image::ExtendedColorType::Rgb8,
            )
            .with_context(|| format!("cannot write {}", path.display()))?;
            if let Some(v) = video.as_mut() {
                v.push(&rgb)?;
            }
            n += 1;
        }
        Ok(())
    })();
    if let Err(e) = result {
        if let Some(t) = &video_tmp {
            drop(video.take());
            let _ = std::fs::remove_file(t);
        }
        return Err(e);
    }
    if n != capture.source.frames {
        bail!(
            "{}: has {n} frames but {} was captured from {} frames",
            args.frames.display(),
            args.capture.display(),
            capture.source.frames
        );
    }
    // Finish the video before anything is moved into place, so a failed encode leaves no partial results.
    if let (Some(t), Some(w)) = (&video_tmp, video) {
        if let Err(e) = w.finish() {
            let _ = std::fs::remove_file(t);
            return Err(e.into());
        }
    }
    let out = staged.commit().lib()?;
    if let (Some(v), Some(t)) = (&args.video, &video_tmp) {
        std::fs::rename(t, v).with_context(|| format!("cannot write {}", v.display()))?;
        println!(
            "wrote {n} overlay frames to {} and {}",
            out.display(),
            v.display()
        );
    } else {
        println!("wrote {n} overlay frames to {}", out.display());
    }
    Ok(())
}
