//! `gaitcap export`: a capture as BVH, glTF, GLB, USD and FBX, with the camera and contours.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::capture::Capture;
use crate::cli::exit::Lib;
use crate::output::export::{write_all, ExportConfig, Format, Units};
use crate::output::fbx::FbxSettings;
use crate::output::Overwrite;
use crate::rig::{self, Arms, RigConfig};

/// Arguments of `gaitcap export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The capture to export (`capture.json` written by `gaitcap capture`)
    pub capture: PathBuf,
    /// Output folder (created if missing; other files in it are left alone)
    #[arg(short, long)]
    pub output: PathBuf,
    /// Formats to write, comma separated
    #[arg(long, value_delimiter = ',', default_values = ["bvh", "gltf", "glb", "usd"])]
    pub format: Vec<Format>,
    /// For --format fbx: a Blender executable or a Python with bpy (default: $GAITCAP_BLENDER, a
    /// .venv/bin/python with bpy in or above the current folder or gaitcap's, `blender` on PATH)
    #[arg(long, value_name = "PATH")]
    pub blender: Option<PathBuf>,
    /// Remove the root's horizontal motion (for game engines); the root curve is written beside
    #[arg(long)]
    pub in_place: bool,
    /// Cut one clean gait cycle and make it loop seamlessly
    #[arg(long = "loop")]
    pub loop_cycle: bool,
    /// Arms at rest (not measured), or a normative swing marked as synthesised
    #[arg(long, value_enum, default_value_t = Arms::Rest)]
    pub arms: Arms,
    /// Length unit of the BVH file
    #[arg(long, value_enum, default_value_t = Units::Cm)]
    pub bvh_units: Units,
    /// File name stem of the exports
    #[arg(long, default_value = "walk")]
    pub name: String,
    /// Overwrite exports of the same names
    #[arg(long)]
    pub force: bool,
}

/// Runs `gaitcap export`.
///
/// # Errors
/// If the capture cannot be read or rigged, or a file cannot be written.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let capture = Capture::read(&args.capture).lib()?;
    let cfg = RigConfig {
        arms: args.arms,
        in_place: args.in_place,
        loop_cycle: args.loop_cycle,
        ..RigConfig::default()
    };
    let rig = rig::build(&capture, &cfg)
        .lib()
        .with_context(|| format!("cannot rig {}", args.capture.display()))?;
    let export = ExportConfig {
        formats: args.format.clone(),
        name: args.name.clone(),
        bvh_units: args.bvh_units,
        fbx: FbxSettings {
            converter: args.blender.clone(),
        },
        ..ExportConfig::default()
    };
    let overwrite = if args.force {
        Overwrite::Force
    } else {
        Overwrite::Refuse
    };
    let written = write_all(&args.output, &rig, &capture, &export, overwrite).lib()?;
    let shown: Vec<String> = written
        .iter()
        .filter(|p| p.parent() == Some(args.output.as_path()))
        .map(|p| p.display().to_string())
        .collect();
    println!(
        "exported {} frames ({} joints) to {}",
        rig.motion.frame_indices.len(),
        rig.skeleton.len(),
        shown.join(", ")
    );
    Ok(())
}
