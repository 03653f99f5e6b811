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
//! fresh export. Regenerate it after an intended change with `REGENERATE=1 cargo test --test
//! reference_joints`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gaitcap::exporters::{Camera, Motion, Skeleton};
use gaitcap::rig::{self, fixture::normative_capture, RigConfig};

fn reference_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/reference/joints.json")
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

fn reference_json() -> String {
    let capture = normative_capture(1, 60, &[20]);
    let rig = rig::build(&capture, &RigConfig::default()).unwrap();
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
    s += "  \"source\": \"tests/golden/normative (normative_capture(1, 60, &[20]), RigConfig::default())\",\n";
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
    let json = reference_json();
    // It must be valid JSON with the expected shape.
    let v: serde_json::Value = serde_json::from_str(&json).expect("valid JSON");
    assert_eq!(v["frames"].as_array().unwrap().len(), 59);
    assert_eq!(v["bvh_frames"].as_array().unwrap().len(), 60);
    assert_eq!(v["joints"].as_array().unwrap().len(), 21);
    let path = reference_path();
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &json).unwrap();
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        stored == json,
        "{} differs from the reference computed now; if intended, run REGENERATE=1 cargo test --test reference_joints",
        path.display()
    );
}
