//! The command line: parses arguments, wires the stages together, shows progress and writes files.
//!
//! Exit codes: 0 success, 1 other failures, 2 bad usage, 3 bad input, 4 no walker, 5 output cannot be written
//! (see [`exit`]).

pub mod batch;

mod commands;
pub mod exit;

use std::ffi::OsString;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Markerless capture of walking people from side-on video.
///
/// gaitcap finds a walker in ordinary side-on video, without markers, and measures the motion of their legs
/// (hip, knee, ankle and pelvis angles, 2-D joints and leg contours), following Wagg & Nixon (2004).
#[derive(Debug, Parser)]
#[command(
    name = "gaitcap",
    version,
    about,
    long_about = None,
    propagate_version = true,
    after_help = "Exit codes: 0 success, 1 other failure, 2 bad usage, 3 bad input, 4 no walker found, 5 results cannot be written"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Capture a walker from a frame folder or video: capture.json plus BVH, glTF, GLB and USD exports
    Capture(commands::capture::Args),
    /// Time every stage and the whole capture (frames/s, with and without JPEG decoding, peak memory)
    Bench(commands::bench::Args),
    /// Show the size, frame rate and length of a frame folder or video
    Info(commands::info::Args),
    /// Score captures against ground truth (per-joint angle RMS, 2-D joint error, coverage, period)
    Eval(commands::eval::Args),
    /// Export a capture as BVH, glTF/GLB and USD skeletons, with the camera and contours
    Export(commands::export::Args),
    /// Draw a capture's contours, skeleton and angles over its source frames (PNGs, optional mp4)
    Overlay(commands::overlay::Args),
    /// (Re)build the self-contained HTML report of a capture (angle curves, gait parameters, key frames)
    Report(commands::report::Args),
    /// Put a capture's motion on your rig (Mixamo, Rigify, UE5, SMPL, CMU or any BVH/glTF with a bone map)
    Retarget(commands::retarget::Args),
    /// Render a synthetic side-on walker with ground truth (frames, masks, truth.json)
    Synth(commands::synth::Args),
}

/// Runs the command line with `args` (program name first) and returns the process exit code.
pub fn main<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                exit::Failure::Usage.into()
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Command::Capture(a) => commands::capture::run(&a),
        Command::Bench(a) => commands::bench::run(&a),
        Command::Info(a) => commands::info::run(&a),
        Command::Eval(a) => commands::eval::run(&a),
        Command::Export(a) => commands::export::run(&a),
        Command::Overlay(a) => commands::overlay::run(&a),
        Command::Report(a) => commands::report::run(&a),
        Command::Retarget(a) => commands::retarget::run(&a),
        Command::Synth(a) => commands::synth::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", render_error(&e));
            exit::classify(&e).into()
        }
    }
}

/// Renders an error chain as `error: ...` with `Caused by:` lines (hints stay inside the messages).
fn render_error(e: &anyhow::Error) -> String {
    let mut out = format!("error: {e}");
    let causes: Vec<String> = e.chain().skip(1).map(ToString::to_string).collect();
    if !causes.is_empty() {
        out.push_str("\n\nCaused by:");
        for c in causes {
            out.push_str(&format!("\n  {c}"));
        }
    }
    crate::output::without_staging_names(&out)
}
