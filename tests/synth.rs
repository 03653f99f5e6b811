//! `gaitcap synth` end to end: files written, truth readable, overwriting refused without `--force`.

mod common;

use common::gaitcap;
use gaitcap::capture::{Capture, TRUTH_FORMAT};

fn synth(args: &[&str]) -> std::process::Output {
    gaitcap()
        .arg("synth")
        .args(args)
        .output()
        .expect("gaitcap runs")
}

#[test]
fn writes_frames_masks_and_truth_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk");
    let o = out.to_str().unwrap();
    let common = ["--frames", "6", "--size", "160x128", "--seed", "3"];
    let r = synth(&[&["-o", o][..], &common[..]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for i in 0..6 {
        assert!(out.join(format!("frames/{i:06}.png")).is_file());
        assert!(out.join(format!("masks/{i:06}.png")).is_file());
    }
    let truth = Capture::read(&out.join("truth.json")).unwrap();
    assert_eq!(truth.format, TRUTH_FORMAT);
    assert_eq!(truth.per_frame.len(), 6);
    assert!(truth.per_frame.iter().all(|f| f.visible.is_some()));
    assert!(truth.heel_strikes.is_some());
    // The written frames are the rendered frames.
    let cfg = gaitcap::synth::SynthConfig {
        frames: 6,
        width: 160,
        height: 128,
        seed: 3,
        ..Default::default()
    };
    let lib = gaitcap::synth::render(&cfg).unwrap();
    let png = image::open(out.join("frames/000003.png"))
        .unwrap()
        .to_rgb8();
    let flat: Vec<u8> = lib.frames[3].as_slice().iter().flatten().copied().collect();
    assert_eq!(png.into_raw(), flat);
    let gray = image::open(out.join("frames/000003.png"))
        .unwrap()
        .to_luma8();
    assert_eq!(gray.into_raw(), lib.gray[3].as_slice());

    let again = synth(&[&["-o", o][..], &common[..]].concat());
    assert_eq!(again.status.code(), Some(5), "exit code 5: output exists");
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let forced = synth(&[&["-o", o, "--force", "--format", "jpg"][..], &common[..]].concat());
    assert!(forced.status.success());
    assert!(out.join("frames/000000.jpg").is_file() && !out.join("frames/000000.png").exists());
}

#[test]
fn bad_size_is_a_usage_error_with_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("x");
    let r = synth(&["-o", o.to_str().unwrap(), "--size", "big"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("WIDTHxHEIGHT"));
}
