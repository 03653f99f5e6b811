//! The rig files of a retarget: the target rig read from BVH or glTF ([`load_rig`]), and the retargeted
//! motion written on the rig's own hierarchy in BVH, glTF/GLB, USD or FBX ([`write_output`]; FBX is the GLB
//! converted by Blender's exporter, [`crate::output::fbx`]).
//!
//! **In:** a rig file and its length unit ([`RigUnits`]); a [`Retargeted`] result and an output path.
//! **Out:** a [`TargetRig`]; the written files.

use std::path::{Path, PathBuf};

use super::{RetargetError, Retargeted};
use crate::exporters::bvh::{self, BvhOptions, BvhUnits};
use crate::exporters::gltf::{self, GltfOptions, MeshInfo};
use crate::exporters::usd::{self, UsdOptions};
use crate::exporters::{Joint, Skeleton};
use crate::output::fbx::{Facing, FbxConverter, FbxSettings};
use crate::output::{Overwrite, StagedFiles};

/// Length unit of a BVH rig (BVH does not declare one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum RigUnits {
    /// Pick metres, centimetres or CMU units, whichever makes the rig's rest height nearest 1.7 m.
    #[default]
    Auto,
    /// Metres.
    M,
    /// Centimetres (Mixamo, MotionBuilder).
    Cm,
    /// Inches.
    Inch,
    /// CMU ASF units (1/0.45 inch = 5.644 cm).
    Cmu,
}

impl RigUnits {
    fn metres_per_unit(self) -> Option<f64> {
        match self {
            RigUnits::Auto => None,
            RigUnits::M => Some(1.0),
            RigUnits::Cm => Some(0.01),
            RigUnits::Inch => Some(0.0254),
            RigUnits::Cmu => Some(0.0254 / 0.45),
        }
    }
}

/// Where a target rig came from.
#[derive(Clone, Debug, PartialEq)]
pub enum RigSource {
    /// A BVH file, whose lengths are `metres_per_unit` metres.
    Bvh {
        /// Metres per file unit.
        metres_per_unit: f64,
        /// Its channels per joint (in skeleton order), which BVH output keeps (CMU's `Zrotation
        /// Yrotation Xrotation` ...).
        channels: Vec<Vec<bvh::Channel>>,
    },
    /// A glTF file (`.gltf` or `.glb`), with its skinned mesh if any.
    Gltf {
        /// The mesh bound to the skin.
        mesh: Option<MeshInfo>,
    },
}

/// A user's rig: hierarchy, names and rest pose, in metres in the file's own axes.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetRig {
    /// The file it was read from.
    pub path: PathBuf,
    /// Its skeleton (BVH: offsets define the rest pose; glTF: node TRS of the skin joints).
    pub skeleton: Skeleton,
    /// Its format.
    pub source: RigSource,
}

/// Rig file formats by extension.
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn scaled(skeleton: &Skeleton, k: f32) -> Result<Skeleton, RetargetError> {
    let joints: Vec<Joint> = skeleton
        .joints()
        .iter()
        .map(|j| Joint {
            offset_m: j.offset_m * k,
            tip_m: j.tip_m.map(|t| t * k),
            ..j.clone()
        })
        .collect();
    Ok(Skeleton::new(joints)?)
}

/// Reads a target rig from `.bvh`, `.gltf` or `.glb`. BVH lengths are converted with `units`.
///
/// # Errors
/// [`RetargetError::Extension`] for other files, [`RetargetError::Rig`] when the file cannot be read.
pub fn load_rig(path: &Path, units: RigUnits) -> Result<TargetRig, RetargetError> {
    let fail = |message: String| RetargetError::Rig {
        path: path.to_path_buf(),
        message,
    };
    match extension(path).as_str() {
        "bvh" => {
            let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
            let (raw, _) = bvh::read_with(
                bytes.as_slice(),
                &BvhOptions {
                    units: BvhUnits::Metres,
                },
            )
            .map_err(|e| fail(e.to_string()))?;
            let channels = bvh::read_layout(bytes.as_slice()).map_err(|e| fail(e.to_string()))?;
            let metres_per_unit = units.metres_per_unit().unwrap_or_else(|| {
                let ys: Vec<f32> = raw.rest_positions().iter().map(|p| p.y).collect();
                let (lo, hi) = ys
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(l, h), &y| (l.min(y), h.max(y)));
                let height = f64::from((hi - lo).max(1e-6));
                [1.0, 0.01, 0.0254 / 0.45]
                    .into_iter()
                    .min_by(|a, b| {
                        let d = |u: f64| (height * u / 1.7).ln().abs();
                        d(*a).total_cmp(&d(*b))
                    })
                    .expect("candidates")
            });
            Ok(TargetRig {
                path: path.to_path_buf(),
                skeleton: scaled(&raw, metres_per_unit as f32)?,
                source: RigSource::Bvh {
                    metres_per_unit,
                    channels,
                },
            })
        }
        "gltf" | "glb" => {
            let import = gltf::read(path).map_err(|e| fail(e.to_string()))?;
            Ok(TargetRig {
                path: path.to_path_buf(),
                skeleton: import.skeleton,
                source: RigSource::Gltf { mesh: import.mesh },
            })
        }
        _ => Err(RetargetError::Extension {
            path: path.to_path_buf(),
            expected: "a rig must be .bvh, .gltf or .glb",
        }),
    }
}

/// What an output file is, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// `.bvh`
    Bvh,
    /// `.gltf` (+ `.bin`)
    Gltf,
    /// `.glb`
    Glb,
    /// `.usda`
    Usda,
    /// `.fbx` (the `.glb` converted by Blender's FBX exporter)
    Fbx,
}

impl OutputFormat {
    /// The format of `path` by its extension.
    ///
    /// # Errors
    /// [`RetargetError::Extension`] for anything else.
    pub fn of(path: &Path) -> Result<OutputFormat, RetargetError> {
        match extension(path).as_str() {
            "bvh" => Ok(OutputFormat::Bvh),
            "gltf" => Ok(OutputFormat::Gltf),
            "glb" => Ok(OutputFormat::Glb),
            "usda" => Ok(OutputFormat::Usda),
            "fbx" => Ok(OutputFormat::Fbx),
            _ => Err(RetargetError::Extension {
                path: path.to_path_buf(),
                expected: "the output must be .bvh, .gltf, .glb, .usda or .fbx",
            }),
        }
    }
}

/// Writes `result` (made for `rig`) to `output`: BVH in the rig's own units and channel layout (order
/// per joint) when the rig is a BVH (else centimetres and `Zrotation Xrotation Yrotation`), glTF as the rig's own document with the new animation when the rig is glTF (its mesh,
/// skin and materials kept) or as our skinned stick figure on the rig's hierarchy otherwise, USD with our
/// stick figure. BVH needs contiguous frames: frames missing from the motion are interpolated here, so
/// retarget a [`Motion::to_contiguous`](crate::exporters::Motion::to_contiguous) source for BVH (the command line does) to have the foot pass see
/// them too. Files are staged and moved into place only when complete; existing files are refused
/// unless `overwrite` is [`Overwrite::Force`]. Returns the files written. FBX is the GLB converted by the
/// converter found with default [`FbxSettings`] (see [`write_output_with`]).
///
/// # Errors
/// An unsupported extension, a writer's error, or an output error.
pub fn write_output(
    output: &Path,
    rig: &TargetRig,
    result: &Retargeted,
    overwrite: Overwrite,
) -> Result<Vec<PathBuf>, RetargetError> {
    write_output_with(output, rig, result, overwrite, &FbxSettings::default())
}

/// [`write_output`] with the FBX converter given by `fbx`.
///
/// # Errors
/// As [`write_output`]; for FBX also no converter found, or a failed conversion.
pub fn write_output_with(
    output: &Path,
    rig: &TargetRig,
    result: &Retargeted,
    overwrite: Overwrite,
    fbx: &FbxSettings,
) -> Result<Vec<PathBuf>, RetargetError> {
    let format = OutputFormat::of(output)?;
    let converter = match format {
        OutputFormat::Fbx => Some(FbxConverter::find(fbx.converter.as_deref())?),
        _ => None,
    };
    let dir = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = output
        .file_name()
        .ok_or_else(|| RetargetError::Extension {
            path: output.to_path_buf(),
            expected: "the output must be a file name",
        })?
        .to_owned();
    let staged = StagedFiles::new(&dir, overwrite)?;
    let path = staged.path().join(&name);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RetargetError::Io {
            path: path.clone(),
            source: crate::output::explain_write_error(source),
        }
    };
    match format {
        OutputFormat::Bvh => {
            let per_metre = match &rig.source {
                RigSource::Bvh {
                    metres_per_unit, ..
                } => (1.0 / metres_per_unit) as f32,
                RigSource::Gltf { .. } => 100.0,
            };
            let skeleton = scaled(&result.skeleton, per_metre)?;
            let mut motion = result.motion.to_contiguous();
            for t in &mut motion.root_translation_m {
                *t *= per_metre;
            }
            let file = std::fs::File::create(&path).map_err(io(&path))?;
            let mut w = std::io::BufWriter::new(file);
            let options = BvhOptions {
                units: BvhUnits::Metres,
            };
            match &rig.source {
                // The rig's own channel layout (order per joint) and units.
                RigSource::Bvh { channels, .. } => {
                    bvh::write_with_channels(&mut w, &skeleton, &motion, &options, channels)?
                }
                RigSource::Gltf { .. } => bvh::write(&mut w, &skeleton, &motion, &options)?,
            }
            std::io::Write::flush(&mut w).map_err(io(&path))?;
        }
        OutputFormat::Gltf | OutputFormat::Glb => {
            write_gltf(&path, rig, result, format == OutputFormat::Glb)?;
        }
        OutputFormat::Fbx => {
            let work = staged.path().join(".fbx-work");
            std::fs::create_dir_all(&work).map_err(io(&work))?;
            let glb = work.join(Path::new(&name).with_extension("glb"));
            write_gltf(&glb, rig, result, true)?;
            if let Some(c) = &converter {
                c.convert(&glb, &path, Facing::FromFeet, &work)?;
            }
            std::fs::remove_dir_all(&work).map_err(io(&work))?;
        }
        OutputFormat::Usda => {
            let file = std::fs::File::create(&path).map_err(io(&path))?;
            let mut w = std::io::BufWriter::new(file);
            usd::write(
                &mut w,
                &result.skeleton,
                &result.motion,
                None,
                &UsdOptions::default(),
            )?;
            std::io::Write::flush(&mut w).map_err(io(&path))?;
        }
    }
    Ok(staged.commit()?)
}

/// The retargeted glTF: the rig's own document with the new animation for a glTF rig, our skinned stick figure
/// on the rig's hierarchy for a BVH rig.
fn write_gltf(
    path: &Path,
    rig: &TargetRig,
    result: &Retargeted,
    binary: bool,
) -> Result<(), RetargetError> {
    let options = GltfOptions {
        binary,
        animation_name: "retargeted".into(),
        ..GltfOptions::default()
    };
    match rig.source {
        RigSource::Gltf { .. } => {
            gltf::rewrite_animation(&rig.path, path, &result.skeleton, &result.motion, &options)?
        }
        RigSource::Bvh { .. } => {
            gltf::write(path, &result.skeleton, &result.motion, None, &options)?
        }
    }
    Ok(())
}
