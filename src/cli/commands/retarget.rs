//! `gaitcap retarget`: a capture's motion on a user's rig (BVH or glTF), written on the rig's own bones.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::capture::Capture;
use crate::cli::exit::Lib;
use crate::output::fbx::{FbxConverter, FbxSettings};
use crate::output::Overwrite;
use crate::retarget::{self, MapFile, Preset, RetargetOptions, RigUnits};
use crate::rig::{self, Arms, RigConfig};

/// Arguments of `gaitcap retarget`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The capture to retarget (`capture.json` written by `gaitcap capture`)
    pub capture: PathBuf,
    /// The target rig: .bvh (offsets are the rest pose), .gltf or .glb (node TRS of the skin joints)
    #[arg(long)]
    pub rig: PathBuf,
    /// Output file: .bvh, .gltf (+ .bin), .glb, .usda or .fbx (Blender's FBX exporter on the .glb)
    #[arg(short, long)]
    pub output: PathBuf,
    /// For .fbx: a Blender executable or a Python with bpy (default: $GAITCAP_BLENDER, a .venv/bin/python
    /// with bpy in or above the current folder or gaitcap's, `blender` on PATH)
    #[arg(long, value_name = "PATH")]
    pub blender: Option<PathBuf>,
    /// Bone map file (TOML, `[bones]` with gaitcap joint names as keys, e.g. `thigh_l = "LeftUpLeg"`)
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Bone-name preset; without --map and --preset, auto
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Length unit of a BVH rig
    #[arg(long, value_enum, default_value_t = RigUnits::Auto)]
    pub rig_units: RigUnits,
    /// Arms at rest (not measured), or a normative swing marked as synthesised
    #[arg(long, value_enum, default_value_t = Arms::Rest)]
    pub arms: Arms,
    /// Skip the foot-contact pass (stance IK and ground clamp)
    #[arg(long)]
    pub no_foot_ik: bool,
    /// Scale the captured pelvis track as it is, without correcting it for the capture's own foot slip
    #[arg(long)]
    pub keep_source_root: bool,
    /// Overwrite an existing output
    #[arg(long)]
    pub force: bool,
}

/// Runs `gaitcap retarget`.
///
/// # Errors
/// If the capture, rig or map cannot be read, the map misses required bones, or the output cannot be written.
#[allow(clippy::print_stdout)]
pub fn run(args: &Args) -> Result<()> {
    let format = retarget::OutputFormat::of(&args.output).lib()?;
    let mut fbx = FbxSettings {
        converter: args.blender.clone(),
    };
    if format == retarget::OutputFormat::Fbx {
        let found = FbxConverter::find(fbx.converter.as_deref()).lib()?;
        fbx.converter = Some(found.program().to_path_buf());
    }
    let capture = Capture::read(&args.capture).lib()?;
    let source = rig::build(
        &capture,
        &RigConfig {
            arms: args.arms,
            ..RigConfig::default()
        },
    )
    .lib()
    .with_context(|| format!("cannot rig {}", args.capture.display()))?;
    let mut source = source;
    if matches!(
        format,
        retarget::OutputFormat::Bvh | retarget::OutputFormat::Fbx
    ) {
        // BVH frames must follow each other, and the FBX take is baked on every frame: retarget the filled
        // frames too, so that the foot pass sees them (interpolating after the foot pass could put a foot
        // through the floor).
        source.motion = source.motion.to_contiguous();
    }
    let target = retarget::load_rig(&args.rig, args.rig_units).lib()?;
    let file = args.map.as_deref().map(MapFile::read).transpose().lib()?;
    let map = retarget::bone_map::resolve(&target.skeleton, args.preset, file.as_ref())
        .lib()
        .with_context(|| format!("cannot map the bones of {}", args.rig.display()))?;
    let options = RetargetOptions {
        foot_ik: !args.no_foot_ik,
        root_from_feet: !args.keep_source_root,
    };
    let result = retarget::retarget(&source, &target.skeleton, &map, &options).lib()?;
    let overwrite = if args.force {
        Overwrite::Force
    } else {
        Overwrite::Refuse
    };
    let written =
        retarget::write_output_with(&args.output, &target, &result, overwrite, &fbx).lib()?;
    let r = &result.report;
    println!(
        "retargeted {} frames onto {} ({} bones, {} mapped by {}); root scale {:.3}",
        result.motion.frame_count(),
        args.rig.display(),
        result.skeleton.len(),
        result.map.pairs.len(),
        result.map.origin,
        result.scale
    );
    println!(
        "bone directions vs capture: max {:.2} deg before the foot pass, {:.2} deg after (feet, toes, trunk, arms {:.2} deg); stance slide max {:.2} cm; lowest foot point {:+.2} cm",
        r.fk_direction_error_deg,
        r.direction_error_deg,
        r.non_ik_direction_error_deg,
        100.0 * r.stance_slide_m,
        100.0 * r.min_foot_height_m
    );
    if options.root_from_feet && r.source_slip_m > 0.01 {
        println!(
            "note: the capture's own stance feet slip by up to {:.1} cm; the root progression was corrected to follow them ({:+.1} %)",
            100.0 * r.source_slip_m,
            100.0 * (r.root_progression_ratio - 1.0)
        );
    }
    let shown: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {}", shown.join(", "));
    Ok(())
}
