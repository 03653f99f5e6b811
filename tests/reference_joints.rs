//! Reference world joint positions of the golden export (`tests/golden/normative`), for the scripts that
//! check the exported files in the tools users open them in (Blender, three.js, usd-core).
//!
//! `tests/golden/reference/joints.json` holds, for the same fixture and rig as `tests/export_golden.rs`:
//! - `frames`: one entry per motion frame (the captured frames, frame 20 missing): its source frame index,
//!   time in seconds, and the world position (metres, Y up) of every joint from
//!   `Skeleton::world_positions`, plus its pixel position through the rig's orthographic side camera;
//! - `bvh_frames`: the same for the contiguous motion the BVH is written from (60 frames, the gap filled
//!   by interpolation, `filled = true`).
//!
//! It lives beside, not inside, `tests/golden/normative`, whose file list `export_golden` compares with a
//! fresh export. `tests/golden/reference/rtl/` holds a second case, a right-to-left walker with two frames
//! left out: its exports (`walk.*`, `camera.json`) and its `joints.json`. Regenerate them after an intended
//! change with `REGENERATE=1 cargo test --test reference_joints`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gaitcap::body::Direction;
use gaitcap::capture::Capture;
use gaitcap::exporters::{Camera, Motion, Skeleton};
use gaitcap::output::export::{write_all, ExportConfig};
use gaitcap::output::Overwrite;
use gaitcap::rig::{self, fixture::normative_capture, RigConfig};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/reference")
}

fn regenerate() -> bool {
    std::env::var_os("REGENERATE").is_some()
}

/// Checks the shape of a reference file (21 joints, `frames` captured and `bvh_frames` contiguous).
fn check_shape(json: &str, captured: usize, contiguous: usize) {
    let v: serde_json::Value = serde_json::from_str(json).expect("valid JSON");
    assert_eq!(v["frames"].as_array().unwrap().len(), captured);
    assert_eq!(v["bvh_frames"].as_array().unwrap().len(), contiguous);
    assert_eq!(v["joints"].as_array().unwrap().len(), 21);
}

/// Compares `want` with the stored file `path`, after writing it there first under `REGENERATE=1`.
fn assert_stored(path: &Path, want: &[u8]) {
    if regenerate() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, want).unwrap();
    }
    let stored = std::fs::read(path).unwrap_or_default();
    assert!(
        stored == want,
        "{} differs from what the code writes now; if intended, run REGENERATE=1 cargo test --test reference_joints",
        path.display()
    );
}

/// The frames of `motion` as JSON objects, one per line block; `captured` lists the source frames that
/// were in the capture (others are marked filled).
fn frames_json(
    skeleton: &Skeleton,
    motion: &Motion,
    camera: &Camera,
    captured: &[u32],
    out: &mut String,
) {
    out.push_str("[\n");
    for k in 0..motion.frame_count() {
        let index = motion.frame_indices[k];
        let world = skeleton.world_positions(motion, k);
        let _ = write!(
            out,
            "    {{\"index\": {index}, \"time_s\": {:.9}, \"filled\": {},\n     \"world_m\": [",
            motion.time_s(k),
            !captured.contains(&index)
        );
        for (j, p) in world.iter().enumerate() {
            let sep = if j == 0 { "" } else { ", " };
            let _ = write!(out, "{sep}[{:.7}, {:.7}, {:.7}]", p.x, p.y, p.z);
        }
        out.push_str("],\n     \"pixel\": [");
        for (j, p) in world.iter().enumerate() {
            let px = camera.project(*p);
            let sep = if j == 0 { "" } else { ", " };
            let _ = write!(out, "{sep}[{:.4}, {:.4}]", px.x, px.y);
        }
        let comma = if k + 1 < motion.frame_count() {
            ","
        } else {
            ""
        };
        let _ = writeln!(out, "]}}{comma}");
    }
    out.push_str("  ]");
}

/// Largest distance (pixels), over the captured frames, between each measured joint of the rig projected through
/// its camera and the capture's 2-D joint it was made from.
fn worst_reprojection(capture: &Capture) -> Vec<(String, f32)> {
    let rig = rig::build(capture, &RigConfig::default()).unwrap();
    let s = &rig.skeleton;
    let pairs = [
        ("pelvis", None, None),
        ("thigh_l", Some("left"), Some("hip")),
        ("shin_l", Some("left"), Some("knee")),
        ("foot_l", Some("left"), Some("ankle")),
        ("thigh_r", Some("right"), Some("hip")),
        ("shin_r", Some("right"), Some("knee")),
        ("foot_r", Some("right"), Some("ankle")),
    ];
    let mut out = Vec::new();
    for (joint, side, point) in pairs {
        let j = s.find(joint).unwrap();
        let mut worst = 0.0f32;
        for (k, f) in capture.per_frame.iter().enumerate() {
            let px = rig.camera.project(s.world_positions(&rig.motion, k)[j]);
            let want = match (side, point) {
                (Some(side), Some(point)) => {
                    let leg = if side == "left" {
                        &f.legs.left
                    } else {
                        &f.legs.right
                    };
                    let jp = &leg.joints_px;
                    match point {
                        "hip" => jp.hip,
                        "knee" => jp.knee,
                        _ => jp.ankle,
                    }
                }
                _ => f.pelvis_px,
            };
            worst = worst
                .max(((px.x - want[0] as f32).powi(2) + (px.y - want[1] as f32).powi(2)).sqrt());
        }
        out.push((joint.to_string(), worst));
    }
    out
}

/// The reference pixels are anchored to the capture, not to the exporters: the rig's camera puts the pelvis,
/// hips, knees and ankles of the reference skeleton on the capture's 2-D joints.
fn assert_reprojects_onto_capture(capture: &Capture) {
    for (joint, worst) in worst_reprojection(capture) {
        assert!(
            worst < 0.01,
            "{joint} projects {worst} px away from the capture's 2-D joint"
        );
    }
}

fn reference_json(capture: &Capture, source: &str) -> String {
    let rig = rig::build(capture, &RigConfig::default()).unwrap();
    let names: Vec<String> = rig
        .skeleton
        .joints()
        .iter()
        .map(|j| format!("\"{}\"", j.name))
        .collect();
    let parents: Vec<String> = rig
        .skeleton
        .joints()
        .iter()
        .map(|j| j.parent.map_or("null".to_string(), |p| p.to_string()))
        .collect();
    let captured = rig.motion.frame_indices.clone();
    let mut s = String::from("{\n");
    s += "  \"format\": \"gaitcap.reference_joints\",\n  \"version\": 1,\n";
    let _ = writeln!(s, "  \"source\": \"{source}\",");
    s += "  \"units\": \"metres, Y up; pixels x right, y down\",\n";
    let _ = writeln!(s, "  \"fps\": {:.6},", rig.motion.fps);
    let _ = writeln!(s, "  \"joints\": [{}],", names.join(", "));
    let _ = writeln!(s, "  \"parents\": [{}],", parents.join(", "));
    s += "  \"frames\": ";
    frames_json(&rig.skeleton, &rig.motion, &rig.camera, &captured, &mut s);
    s += ",\n  \"bvh_frames\": ";
    frames_json(
        &rig.skeleton,
        &rig.motion.to_contiguous(),
        &rig.camera,
        &captured,
        &mut s,
    );
    s += "\n}\n";
    s
}

#[test]
fn reference_joints_match_the_stored_file() {
    let capture = normative_capture(Direction::LeftToRight, 60, &[20]);
    let json = reference_json(
        &capture,
        "tests/golden/normative (normative_capture(1, 60, &[20]), RigConfig::default())",
    );
    check_shape(&json, 59, 60);
    assert_reprojects_onto_capture(&capture);
    assert_stored(&reference_dir().join("joints.json"), json.as_bytes());
}

/// A right-to-left walker (direction -1, camera on -Z turned half a turn about Y) with two frames left out,
/// exported with the default configuration into `tests/golden/reference/rtl`, with its reference joints: a
/// second case for the tool checks, on the code paths a left-to-right walk does not take.
#[test]
fn right_to_left_exports_and_reference_match_the_stored_files() {
    let capture = normative_capture(Direction::RightToLeft, 40, &[7, 30]);
    let rig = rig::build(&capture, &RigConfig::default()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    write_all(
        tmp.path(),
        &rig,
        &capture,
        &ExportConfig::default(),
        Overwrite::Refuse,
    )
    .unwrap();
    let dir = reference_dir().join("rtl");
    let mut names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for name in &names {
        assert_stored(
            &dir.join(name),
            &std::fs::read(tmp.path().join(name)).unwrap(),
        );
    }
    let json = reference_json(
        &capture,
        "tests/reference_joints.rs (normative_capture(-1, 40, &[7, 30]), RigConfig::default())",
    );
    check_shape(&json, 38, 40);
    assert_reprojects_onto_capture(&capture);
    assert_stored(&dir.join("joints.json"), json.as_bytes());
    let mut stored: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "joints.json")
        .collect();
    stored.sort();
    assert_eq!(stored, names, "file list of {}", dir.display());
}
