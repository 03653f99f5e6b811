//! Golden files for the exports of a small fixed capture, and the `gaitcap export` command end to end.
//!
//! The fixture is `gaitcap::rig::fixture::normative_capture` (normative mean gait, 60 frames, frame 20 left
//! out). Regenerate the golden files after an intended change of output with
//! `REGENERATE=1 cargo test --test export_golden`.

mod common;

use std::path::{Path, PathBuf};

use common::{files, gaitcap};
use gaitcap::body::Direction;
use gaitcap::capture::Capture;
use gaitcap::exporters::{bvh, gltf};
use gaitcap::output::export::{write_all, ExportConfig};
use gaitcap::output::Overwrite;
use gaitcap::rig::{self, fixture::normative_capture, RigConfig};

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative")
}

fn fixture() -> Capture {
    normative_capture(Direction::LeftToRight, 60, &[20])
}

#[test]
fn exports_match_the_golden_files() {
    let capture = fixture();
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
    std::fs::write(
        tmp.path().join("capture.json"),
        serde_json::to_string_pretty(&capture).unwrap(),
    )
    .unwrap();
    let golden = golden_dir();
    if std::env::var_os("REGENERATE").is_some() {
        let _ = std::fs::remove_dir_all(&golden);
        std::fs::create_dir_all(&golden).unwrap();
        for f in files(tmp.path()) {
            let dst = golden.join(&f);
            std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
            std::fs::copy(tmp.path().join(&f), dst).unwrap();
        }
    }
    let got = files(tmp.path());
    assert_eq!(
        got,
        files(&golden),
        "file list differs from {}",
        golden.display()
    );
    for f in &got {
        let a = std::fs::read(tmp.path().join(f)).unwrap();
        let b = std::fs::read(golden.join(f)).unwrap();
        assert!(a == b, "{} differs from the golden file; if intended, run REGENERATE=1 cargo test --test export_golden", f.display());
    }
    for name in [
        "walk.bvh",
        "walk.csv",
        "walk.gltf",
        "walk.bin",
        "walk.glb",
        "walk.usda",
        "camera.json",
        "walk_root_curve.csv",
    ] {
        assert!(got.iter().any(|p| p == Path::new(name)), "{name} missing");
    }
}

#[test]
fn exported_files_read_back_to_the_same_joint_positions() {
    let capture = fixture();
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

    // BVH: contiguous, so the gap at frame 20 is filled; compare the captured frames.
    let (skel, motion) =
        bvh::read(std::fs::File::open(tmp.path().join("walk.bvh")).unwrap()).unwrap();
    assert_eq!(motion.frame_indices.len(), 60);
    let mut worst = 0.0f32;
    for (k, &index) in rig.motion.frame_indices.iter().enumerate() {
        let b = motion
            .frame_indices
            .iter()
            .position(|&i| i == index)
            .unwrap();
        let want = rig.skeleton.world_positions(&rig.motion, k);
        let got = skel.world_positions(&motion, b);
        for (w, g) in want.iter().zip(&got) {
            worst = worst.max((*w - *g).length());
        }
    }
    assert!(worst < 1e-4, "BVH worst joint error {worst} m");

    for name in ["walk.gltf", "walk.glb"] {
        let import = gltf::read(tmp.path().join(name)).unwrap();
        assert_eq!(import.motion.frame_indices, rig.motion.frame_indices);
        assert!(import.camera.is_some());
        let mut worst = 0.0f32;
        for k in 0..rig.motion.frame_indices.len() {
            let want = rig.skeleton.world_positions(&rig.motion, k);
            let got = import.skeleton.world_positions(&import.motion, k);
            for (w, g) in want.iter().zip(&got) {
                worst = worst.max((*w - *g).length());
            }
        }
        assert!(worst < 1e-4, "{name} worst joint error {worst} m");
    }
    let csv = std::fs::read_to_string(tmp.path().join("walk.csv")).unwrap();
    let filled: Vec<&str> = csv
        .lines()
        .filter(|l| l.split(',').nth(3) == Some("1"))
        .collect();
    assert_eq!(filled.len(), 1, "one BVH frame fills the gap: {filled:?}");
    assert!(filled[0].starts_with("20,20,"), "{filled:?}");
    assert!(csv.contains("right_heel_strike") && csv.contains("left_toe_off"));
}

#[test]
fn export_command_refuses_to_overwrite_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let cap = tmp.path().join("capture.json");
    std::fs::write(&cap, serde_json::to_string(&fixture()).unwrap()).unwrap();
    let out = tmp.path().join("out dir");
    let run = |extra: &[&str]| {
        gaitcap()
            .arg("export")
            .arg(&cap)
            .arg("-o")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let first = run(&["--format", "bvh,glb"]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(
        out.join("walk.bvh").exists()
            && out.join("walk.glb").exists()
            && !out.join("walk.usda").exists()
    );
    let before = std::fs::read(out.join("walk.bvh")).unwrap();
    let second = run(&["--format", "bvh", "--in-place"]);
    assert_eq!(second.status.code(), Some(5), "exit code 5: output exists");
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains("already exists") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("walk.bvh")).unwrap(), before, "kept");
    let third = run(&[
        "--format",
        "bvh",
        "--in-place",
        "--force",
        "--loop",
        "--arms",
        "swing",
    ]);
    assert!(
        third.status.success(),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    assert_ne!(std::fs::read(out.join("walk.bvh")).unwrap(), before);
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "no staging left behind");
    // A capture from a newer gaitcap is refused with a clear message.
    let mut v: serde_json::Value = serde_json::to_value(fixture()).unwrap();
    v["version"] = 9.into();
    std::fs::write(&cap, v.to_string()).unwrap();
    let newer = run(&["--force"]);
    assert_eq!(newer.status.code(), Some(3), "exit code 3: bad input");
    assert!(String::from_utf8_lossy(&newer.stderr).contains("version 9"));
}
