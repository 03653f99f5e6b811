//! An NTSC capture (30000/1001 fps, "29.97") keeps its exact rate in every file the binary writes: BVH
//! `Frame Time`, glTF key times and `extras.gaitcap.fps`, USD `timeCodesPerSecond`, `camera.json`, for
//! `gaitcap export` and `gaitcap retarget`. FBX (its NTSC time mode, Blender's re-import) and the add-on's
//! `fps_base` are checked in Blender by `scripts/fbx_check.py` and `scripts/blender_addon_check.py`.

mod common;

use std::path::{Path, PathBuf};

use common::gaitcap;
use serde_json::Value;

const NTSC: f64 = 30000.0 / 1001.0;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The golden capture at 30000/1001 fps, written into `dir`.
fn ntsc_capture(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("tests/golden/normative/capture.json")).unwrap();
    let mut capture: Value = serde_json::from_str(&text).unwrap();
    capture["source"]["fps"] = Value::from(NTSC);
    let path = dir.join("capture.json");
    std::fs::write(&path, serde_json::to_string(&capture).unwrap()).unwrap();
    path
}

fn frame_indices(capture: &Path) -> Vec<u32> {
    let c: Value = serde_json::from_str(&std::fs::read_to_string(capture).unwrap()).unwrap();
    c["per_frame"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| u32::try_from(f["index"].as_u64().unwrap()).unwrap())
        .collect()
}

fn bvh_frame_time(path: &Path) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("Frame Time:"))
        .unwrap_or_else(|| panic!("{}: no Frame Time", path.display()));
    line["Frame Time:".len()..].trim().parse().unwrap()
}

fn usd_rate(path: &Path, key: &str) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("{}: no {key}", path.display()));
    line.split('=').nth(1).unwrap().trim().parse().unwrap()
}

/// The first animation's key times of a `.gltf` (with its `.bin`) and its `extras.gaitcap.fps`.
fn gltf_times(path: &Path) -> (Vec<f32>, f64) {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let anim = &doc["animations"][0];
    let input = anim["samplers"][0]["input"].as_u64().unwrap() as usize;
    let acc = &doc["accessors"][input];
    let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let uri = doc["buffers"][view["buffer"].as_u64().unwrap() as usize]["uri"]
        .as_str()
        .unwrap();
    let bin = std::fs::read(path.with_file_name(uri)).unwrap();
    let start = (view["byteOffset"].as_u64().unwrap_or(0) + acc["byteOffset"].as_u64().unwrap_or(0))
        as usize;
    let count = acc["count"].as_u64().unwrap() as usize;
    let times = bin[start..start + 4 * count]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    (times, anim["extras"]["gaitcap"]["fps"].as_f64().unwrap())
}

fn assert_times(path: &Path, indices: &[u32]) {
    let (times, fps) = gltf_times(path);
    assert_eq!(fps, NTSC, "{}: extras.gaitcap.fps", path.display());
    assert_eq!(
        times.len(),
        indices.len(),
        "{}: one key per frame",
        path.display()
    );
    for (t, &i) in times.iter().zip(indices) {
        // Key times are f32: exact to its rounding of frame / fps.
        assert_eq!(
            *t,
            (f64::from(i) / NTSC) as f32,
            "{}: key of frame {i}",
            path.display()
        );
    }
}

fn assert_bvh_and_usd(bvh: &Path, usd: &Path) {
    // BVH writes 10 decimals: 1001/30000 to 5e-11 s, 1.5e-9 relative.
    let ft = bvh_frame_time(bvh);
    assert!(
        (ft - 1.0 / NTSC).abs() < 1e-10,
        "{}: Frame Time {ft}",
        bvh.display()
    );
    for key in ["timeCodesPerSecond", "framesPerSecond"] {
        assert_eq!(usd_rate(usd, key), NTSC, "{}: {key}", usd.display());
    }
}

#[test]
fn export_keeps_29_97_exactly_in_every_format() {
    let tmp = tempfile::tempdir().unwrap();
    let capture = ntsc_capture(tmp.path());
    let out = tmp.path().join("out");
    let run = gaitcap()
        .arg("export")
        .arg(&capture)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_bvh_and_usd(&out.join("walk.bvh"), &out.join("walk.usda"));
    assert_times(&out.join("walk.gltf"), &frame_indices(&capture));
    let camera: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("camera.json")).unwrap()).unwrap();
    assert_eq!(camera["fps"].as_f64(), Some(NTSC), "camera.json: {camera}");
    // The CSV beside the BVH times its frames at k / fps.
    let csv = std::fs::read_to_string(out.join("walk.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    let cols: Vec<&str> = last.split(',').collect();
    let k: f64 = cols[0].parse().unwrap();
    let t: f64 = cols[2].parse().unwrap();
    assert!((t - k / NTSC).abs() < 1e-6, "walk.csv: {last}");
}

#[test]
fn retarget_keeps_29_97_exactly_in_every_format() {
    let tmp = tempfile::tempdir().unwrap();
    let capture = ntsc_capture(tmp.path());
    for ext in ["bvh", "gltf", "usda"] {
        let out = tmp.path().join(format!("r.{ext}"));
        let run = gaitcap()
            .arg("retarget")
            .arg(&capture)
            .arg("--rig")
            .arg(root().join("samples/rigs/rigify.gltf"))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{ext}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    assert_bvh_and_usd(&tmp.path().join("r.bvh"), &tmp.path().join("r.usda"));
    assert_times(&tmp.path().join("r.gltf"), &frame_indices(&capture));
}
