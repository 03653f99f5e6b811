//! Writing a rigged capture in the formats animators and engines take: BVH (with a CSV of confidence and
//! gait events beside it), glTF 2.0 (`.gltf` + `.bin` and `.glb`), USD (`.usda`), the camera (`camera.json`),
//! FBX (Blender's own exporter run on the GLB, [`crate::output::fbx`]), the root curve of an in-place export,
//! and the leg contours as an SVG sequence.
//!
//! Every file is staged and renamed into the output folder only when all are complete
//! ([`crate::output::StagedFiles`]); files of the same names are not overwritten without `--force`.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::capture::{Capture, Px};
use crate::exporters::bvh::{self, BvhOptions, BvhUnits};
use crate::exporters::gltf::{self, GltfOptions};
use crate::exporters::usd::{self, UsdOptions};
use crate::exporters::{CameraFile, GaitEventKind, Side};
use crate::output::fbx::{Facing, FbxConverter, FbxError, FbxSettings};
use crate::output::{OutputError, Overwrite, StagedFiles};
use crate::rig::Rig;

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// Biovision hierarchy `.bvh`, with `NAME.csv` of per-frame confidence and gait events beside it.
    Bvh,
    /// glTF 2.0 JSON `.gltf` with a `.bin` buffer beside it.
    Gltf,
    /// glTF 2.0 binary `.glb` (one file).
    Glb,
    /// USD text `.usda` (UsdSkel).
    Usd,
    /// C3D `.c3d` for gait laboratories: joints in mm, angles as Plug-in Gait points, gait events
    /// (`crate::output::c3d`); not among the defaults.
    C3d,
    /// FBX `.fbx` for Unity, Unreal and Mixamo, written by Blender's FBX exporter from the GLB (needs Blender
    /// or a Python with `bpy`; not in the default set).
    Fbx,
}

impl Format {
    /// The animation formats, the default of `gaitcap export` and `gaitcap capture` (C3D is asked for by name).
    pub const ALL: [Format; 4] = [Format::Bvh, Format::Gltf, Format::Glb, Format::Usd];

    /// The FBX converter `formats` need: found when they hold FBX, `None` otherwise. Look it up before a long
    /// capture, so that a missing Blender is reported at once.
    ///
    /// # Errors
    /// As [`FbxConverter::find`].
    pub fn converter(
        formats: &[Format],
        settings: &FbxSettings,
    ) -> Result<Option<FbxConverter>, FbxError> {
        if formats.contains(&Format::Fbx) {
            FbxConverter::find(settings.converter.as_deref()).map(Some)
        } else {
            Ok(None)
        }
    }
}

/// Length unit of BVH files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Units {
    /// Metres.
    M,
    /// Centimetres (Mixamo, MotionBuilder and most tools).
    #[default]
    Cm,
}

/// What to write.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportConfig {
    /// Formats to write.
    pub formats: Vec<Format>,
    /// File stem (`walk` gives `walk.bvh`, `walk.glb`, ...).
    pub name: String,
    /// BVH length unit.
    pub bvh_units: Units,
    /// Also write the leg contours as `contours/NNNNNN.svg`.
    pub contours_svg: bool,
    /// Where the FBX converter is.
    pub fbx: FbxSettings,
}

impl Default for ExportConfig {
    fn default() -> Self {
        Self {
            formats: Format::ALL.to_vec(),
            name: "walk".into(),
            bvh_units: Units::Cm,
            contours_svg: true,
            fbx: FbxSettings::default(),
        }
    }
}

/// A failed export.
#[derive(Debug, Error)]
pub enum ExportError {
    /// BVH writer.
    #[error("cannot export BVH")]
    Bvh(#[from] bvh::BvhError),
    /// glTF writer.
    #[error("cannot export glTF")]
    Gltf(#[from] gltf::GltfError),
    /// USD writer.
    #[error("cannot export USD")]
    Usd(#[from] usd::UsdError),
    /// Camera file.
    #[error("cannot export the camera")]
    Camera(#[from] crate::exporters::CameraError),
    /// FBX conversion.
    #[error(transparent)]
    Fbx(#[from] FbxError),
    /// Writing files.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plain I/O error while writing a staged file.
    #[error("cannot write {path}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ExportError + '_ {
    move |source| ExportError::Io {
        path: path.display().to_string(),
        source: crate::output::explain_write_error(source),
    }
}

fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>, ExportError> {
    Ok(std::io::BufWriter::new(
        std::fs::File::create(path).map_err(io_err(path))?,
    ))
}

/// Writes the exports of `rig` (made from `capture`) into `dir`. Returns the files written.
///
/// # Errors
/// A writer's error, or an output error (existing files without `overwrite`, an unwritable folder).
pub fn write_all(
    dir: &Path,
    rig: &Rig,
    capture: &Capture,
    cfg: &ExportConfig,
    overwrite: Overwrite,
) -> Result<Vec<PathBuf>, ExportError> {
    let converter = Format::converter(&cfg.formats, &cfg.fbx)?;
    let staged = StagedFiles::new(dir, overwrite)?;
    let out = staged.path();
    let name = &cfg.name;
    let contiguous = rig.motion.to_contiguous();
    for format in &cfg.formats {
        match format {
            Format::Fbx => {
                let converter = converter.as_ref().ok_or_else(|| FbxError::NotFound {
                    tried: "nothing".into(),
                })?;
                write_fbx(converter, out, name, rig)?;
            }
            Format::Bvh => {
                let units = match cfg.bvh_units {
                    Units::M => BvhUnits::Metres,
                    Units::Cm => BvhUnits::Centimetres,
                };
                let path = out.join(format!("{name}.bvh"));
                let mut w = create(&path)?;
                bvh::write(&mut w, &rig.skeleton, &contiguous, &BvhOptions { units })?;
                w.flush().map_err(io_err(&path))?;
                let csv = out.join(format!("{name}.csv"));
                std::fs::write(&csv, bvh_csv(rig, &contiguous)).map_err(io_err(&csv))?;
            }
            Format::Gltf | Format::Glb => {
                let ext = if *format == Format::Glb {
                    "glb"
                } else {
                    "gltf"
                };
                let path = out.join(format!("{name}.{ext}"));
                let opts = GltfOptions {
                    binary: *format == Format::Glb,
                    ..GltfOptions::default()
                };
                gltf::write(&path, &rig.skeleton, &rig.motion, Some(&rig.camera), &opts)?;
            }
            Format::C3d => {
                if let Some(trial) = crate::output::c3d::trial(capture) {
                    let path = out.join(format!("{name}.c3d"));
                    let mut w = create(&path)?;
                    crate::exporters::c3d::write(&mut w, &trial).map_err(io_err(&path))?;
                    w.flush().map_err(io_err(&path))?;
                }
            }
            Format::Usd => {
                let path = out.join(format!("{name}.usda"));
                let mut w = create(&path)?;
                usd::write(
                    &mut w,
                    &rig.skeleton,
                    &rig.motion,
                    Some(&rig.camera),
                    &UsdOptions::default(),
                )?;
                w.flush().map_err(io_err(&path))?;
                if has_contours(capture) {
                    let path = out.join(format!("{name}_contours.usda"));
                    std::fs::write(&path, contours_usda(rig, capture)).map_err(io_err(&path))?;
                }
            }
        }
    }
    let first = rig.motion.frame_indices.first().copied().unwrap_or(0);
    let camera = out.join("camera.json");
    let mut w = create(&camera)?;
    CameraFile::new(rig.camera, first, rig.motion.fps).write(&mut w)?;
    w.flush().map_err(io_err(&camera))?;
    let root = out.join(format!("{name}_root_curve.csv"));
    std::fs::write(&root, root_curve_csv(rig)).map_err(io_err(&root))?;
    if cfg.contours_svg
        && capture
            .per_frame
            .iter()
            .any(|f| !f.contours.body.is_empty() || !f.contours.left_leg.front.is_empty())
    {
        let dir = out.join("contours");
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        for f in &capture.per_frame {
            let p = dir.join(format!("{:06}.svg", f.index));
            std::fs::write(&p, contour_svg(capture, f)).map_err(io_err(&p))?;
        }
    }
    Ok(staged.commit()?)
}

/// Writes `NAME.fbx` into `out` (staging) from a GLB made in a work folder that is removed before the staged
/// files are committed.
fn write_fbx(
    converter: &FbxConverter,
    out: &Path,
    name: &str,
    rig: &Rig,
) -> Result<(), ExportError> {
    let work = out.join(".fbx-work");
    std::fs::create_dir_all(&work).map_err(io_err(&work))?;
    let glb = work.join(format!("{name}.glb"));
    let opts = GltfOptions {
        binary: true,
        ..GltfOptions::default()
    };
    gltf::write(&glb, &rig.skeleton, &rig.motion, Some(&rig.camera), &opts)?;
    converter.convert(&glb, &out.join(format!("{name}.fbx")), Facing::PlusX, &work)?;
    std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
    Ok(())
}

fn has_contours(capture: &Capture) -> bool {
    capture
        .per_frame
        .iter()
        .any(|f| !f.contours.body.is_empty() || !f.contours.left_leg.front.is_empty())
}

/// The point of the plane `z = z_plane` (world metres) that the rig's orthographic camera shows at pixel `px`.
fn unproject(camera: &crate::exporters::Camera, px: Px, z_plane: f64) -> glam::DVec3 {
    let mpp = match camera.projection {
        crate::exporters::Projection::Orthographic { metres_per_pixel } => metres_per_pixel,
        crate::exporters::Projection::Pinhole { .. } => {
            unreachable!("the rig's camera is orthographic")
        }
    };
    let (w, h) = (
        f64::from(camera.image_width),
        f64::from(camera.image_height),
    );
    let pose = camera.world_from_camera;
    let rot = pose.rotation.as_dquat();
    let origin = pose.position.as_dvec3();
    let on_axis = glam::DVec3::new((px[0] - 0.5 * w) * mpp, -(px[1] - 0.5 * h) * mpp, 0.0);
    let p = origin + rot * on_axis;
    let view = rot * glam::DVec3::NEG_Z;
    // Slide along the viewing direction to the plane.
    p + view * ((z_plane - p.z) / view.z)
}

fn usd_points(points: &[glam::DVec3]) -> String {
    let v: Vec<String> = points
        .iter()
        .map(|p| format!("({:.6}, {:.6}, {:.6})", p.x, p.y, p.z))
        .collect();
    format!("[{}]", v.join(", "))
}

/// The contours as animated USD `BasisCurves` (linear, one prim per leg with its front and back curves, and
/// the body outline), in world metres on the plane of each leg, keyed at the capture's frame indices.
fn contours_usda(rig: &Rig, capture: &Capture) -> String {
    let half_hips = 0.5
        * f64::from(
            rig.skeleton.joints()[crate::rig::joints::LEG_R.index()]
                .offset_m
                .z
                - rig.skeleton.joints()[crate::rig::joints::LEG_L.index()]
                    .offset_m
                    .z,
        );
    let fps = capture.source.fps;
    let (first, last) = (
        capture.per_frame.first().map_or(0, |f| f.index),
        capture.per_frame.last().map_or(0, |f| f.index),
    );
    let mut s = format!(
        "#usda 1.0\n(\n    defaultPrim = \"Contours\"\n    doc = \"gaitcap leg and body contours, world metres\"\n    endTimeCode = {last}\n    framesPerSecond = {fps}\n    metersPerUnit = 1\n    startTimeCode = {first}\n    timeCodesPerSecond = {fps}\n    upAxis = \"Y\"\n)\n\ndef Xform \"Contours\"\n{{\n"
    );
    type Pick = fn(&crate::capture::Contours) -> Vec<&Vec<Px>>;
    let prims: [(&str, f64, bool, Pick); 3] = [
        ("left_leg", -half_hips, false, |c| {
            vec![&c.left_leg.front, &c.left_leg.back]
        }),
        ("right_leg", half_hips, false, |c| {
            vec![&c.right_leg.front, &c.right_leg.back]
        }),
        ("body", 0.0, true, |c| vec![&c.body]),
    ];
    for (name, z, closed, pick) in prims {
        let mut counts = String::new();
        let mut points = String::new();
        for f in &capture.per_frame {
            let curves = pick(&f.contours);
            let c: Vec<String> = curves.iter().map(|c| c.len().to_string()).collect();
            let pts: Vec<glam::DVec3> = curves
                .iter()
                .flat_map(|c| c.iter().map(|p| unproject(&rig.camera, *p, z)))
                .collect();
            let _ = writeln!(counts, "            {}: [{}],", f.index, c.join(", "));
            let _ = writeln!(points, "            {}: {},", f.index, usd_points(&pts));
        }
        let _ = write!(
            s,
            "    def BasisCurves \"{name}\"\n    {{\n        uniform token type = \"linear\"\n        uniform token wrap = \"{}\"\n        float[] widths = [0.004] (\n            interpolation = \"constant\"\n        )\n        int[] curveVertexCounts.timeSamples = {{\n{counts}        }}\n        point3f[] points.timeSamples = {{\n{points}        }}\n    }}\n",
            if closed { "periodic" } else { "nonperiodic" }
        );
    }
    s.push_str("}\n");
    s
}

/// The CSV beside the BVH: one row per BVH frame with its source frame, time, whether it was filled in a
/// gap, per-joint confidence of the measured joints, and the gait events at that frame.
fn bvh_csv(rig: &Rig, contiguous: &crate::exporters::Motion) -> String {
    let joints = rig.skeleton.joints();
    let measured: Vec<usize> = rig.measured_joints.iter().map(|j| j.index()).collect();
    let mut s = String::from("bvh_frame,source_frame,time_s,filled");
    for &j in &measured {
        let _ = write!(s, ",confidence_{}", joints[j].name);
    }
    s.push_str(",events\n");
    for (k, &index) in contiguous.frame_indices.iter().enumerate() {
        let filled = !rig.motion.frame_indices.contains(&index);
        let _ = write!(
            s,
            "{k},{index},{:.6},{}",
            contiguous.time_s(k),
            u8::from(filled)
        );
        let conf = contiguous.frame_confidence(k);
        for &j in &measured {
            let c = conf.map_or(0.0, |c| c[j]);
            let _ = write!(s, ",{c:.3}");
        }
        let events: Vec<String> = rig
            .motion
            .events
            .iter()
            .filter(|e| e.frame_index == index)
            .map(|e| {
                format!(
                    "{}_{}",
                    match e.side {
                        Side::Left => "left",
                        Side::Right => "right",
                    },
                    match e.kind {
                        GaitEventKind::HeelStrike => "heel_strike",
                        GaitEventKind::ToeOff => "toe_off",
                    }
                )
            })
            .collect();
        let _ = writeln!(s, ",{}", events.join(" "));
    }
    s
}

fn root_curve_csv(rig: &Rig) -> String {
    let mut s = String::from("source_frame,time_s,x_m,y_m,z_m\n");
    for (k, p) in rig.root_curve_m.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{:.6},{:.6},{:.6},{:.6}",
            rig.motion.frame_indices[k],
            rig.motion.time_s(k),
            p.x,
            p.y,
            p.z
        );
    }
    s
}

fn polyline(points: &[Px], colour: &str, closed: bool) -> String {
    if points.is_empty() {
        return String::new();
    }
    let pts: Vec<String> = points
        .iter()
        .map(|p| format!("{:.2},{:.2}", p[0], p[1]))
        .collect();
    format!(
        "  <{} points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\"/>\n",
        if closed { "polygon" } else { "polyline" },
        pts.join(" ")
    )
}

/// One frame's contours as SVG in source pixel coordinates (left leg blue, right leg red, body green).
fn contour_svg(capture: &Capture, f: &crate::capture::FrameRecord) -> String {
    let (w, h) = (capture.source.width, capture.source.height);
    let c = &f.contours;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n  <title>gaitcap contours, frame {}</title>\n",
        f.index
    );
    s += &polyline(&c.left_leg.front, "#1f6feb", false);
    s += &polyline(&c.left_leg.back, "#1f6feb", false);
    s += &polyline(&c.right_leg.front, "#d1242f", false);
    s += &polyline(&c.right_leg.back, "#d1242f", false);
    s += &polyline(&c.body, "#1a7f37", true);
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Direction;
    use crate::rig::{build, fixture::normative_capture, RigConfig};

    #[test]
    fn contour_points_reproject_onto_the_capture_contours() {
        for dir in [Direction::LeftToRight, Direction::RightToLeft] {
            let mut cap = normative_capture(dir, 5, &[]);
            for f in &mut cap.per_frame {
                let j = f.legs.left.joints_px;
                f.contours.left_leg.front = vec![j.hip, j.knee, j.ankle];
                f.contours.body = vec![[10.0, 20.0], [30.0, 20.0], [20.0, 5.0]];
            }
            let rig = build(&cap, &RigConfig::default()).unwrap();
            for f in &cap.per_frame {
                for p in &f.contours.left_leg.front {
                    let w = unproject(&rig.camera, *p, -0.07);
                    assert!((w.z + 0.07).abs() < 1e-9);
                    let back = rig.camera.project(w.as_vec3());
                    assert!(
                        (f64::from(back.x) - p[0]).abs() < 1e-2
                            && (f64::from(back.y) - p[1]).abs() < 1e-2
                    );
                }
            }
            let usda = contours_usda(&rig, &cap);
            assert!(
                usda.contains("def BasisCurves \"left_leg\"")
                    && usda.contains("wrap = \"periodic\"")
            );
            assert!(
                usda.contains("4: [3, 0]"),
                "left leg: 3 front points, no back points at frame 4"
            );
        }
    }
}
