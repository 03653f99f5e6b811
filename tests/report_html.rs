//! `report.html`: `gaitcap capture` writes a self-contained report beside the exports, and `gaitcap report`
//! rebuilds it for an existing capture (refusing to overwrite without `--force`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::gaitcap;

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/synth-plain")
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("gaitcap runs");
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Every `http://` or `https://` reference in `page` other than the SVG namespace.
fn external_refs(page: &str) -> Vec<String> {
    let mut found = Vec::new();
    for scheme in ["http://", "https://"] {
        for (i, _) in page.match_indices(scheme) {
            let rest = &page[i..];
            let end = rest
                .find(|c: char| c == '"' || c == '\'' || c == ')' || c.is_whitespace())
                .unwrap_or(rest.len());
            let url = &rest[..end];
            let before = &page[i.saturating_sub(7)..i];
            if !(url == "http://www.w3.org/2000/svg" && before.contains("xmlns")) {
                found.push(url.to_string());
            }
        }
    }
    found
}

#[test]
fn capture_writes_a_self_contained_report_and_report_rebuilds_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    run_ok(
        gaitcap()
            .args(["capture", "-q", "-o"])
            .arg(&out)
            .arg(sample()),
    );
    let path = out.join("report.html");
    let page = std::fs::read_to_string(&path).expect("report.html written by capture");

    assert!(page.starts_with("<!DOCTYPE html>"), "{}", &page[..100]);
    assert_eq!(
        external_refs(&page),
        Vec::<String>::new(),
        "external references"
    );
    assert!(!page.contains("<script"), "no scripts");
    assert!(!page.contains("<link"), "no linked resources");

    // Nine plots: four angles over time, four over the cycle, confidence; the cycle plots carry the band.
    assert_eq!(page.matches("<svg").count(), 9);
    for title in [
        "Hip (thigh to vertical) over time",
        "Knee flexion over the gait cycle",
        "Ankle dorsiflexion over the gait cycle",
        "Pelvic rotation over the gait cycle",
        "Confidence per leg",
        "normative ±1 SD",
    ] {
        assert!(page.contains(title), "missing {title}");
    }
    assert!(page.matches("<polygon").count() >= 4, "normative bands");
    assert!(
        page.contains("mean offset to the normative mean"),
        "the ankle offset is explained"
    );

    // Key frames at the heel strikes (synth-plain: two left and two right in view), as JPEG data URIs.
    let imgs = page.matches("<img").count();
    let data = page.matches("src=\"data:image/jpeg;base64,").count();
    assert!(imgs >= 3, "{imgs} images");
    assert_eq!(imgs, data, "every image is a data URI");
    assert!(page.contains("heel strike"));

    // The gait parameters of the capture are on the page.
    let capture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("capture.json")).unwrap()).unwrap();
    let gait = &capture["extras"]["gait"];
    for (key, unit, prec) in [
        ("cadence_steps_per_min", "steps/min", 1),
        ("stride_m", "m", 3),
        ("speed_m_per_s", "m/s", 3),
        ("period_s", "s", 3),
    ] {
        let v = gait[key].as_f64().unwrap();
        let shown = format!("{v:.prec$} {unit}");
        assert!(page.contains(&shown), "missing {key} = {shown}");
    }
    assert!(page.contains("left to right"));

    // Reprojection: the rig through its camera lands on the capture's joints.
    assert!(page.contains("Reprojection accuracy"));
    assert!(page.contains("badge ok\">pass"), "reprojection passes");
    for joint in ["pelvis", "left knee", "right toe"] {
        assert!(page.contains(&format!("<td>{joint}</td>")), "{joint} row");
    }

    // `gaitcap report` refuses to overwrite, then rebuilds the same page with --force.
    let refused = gaitcap()
        .args(["report"])
        .arg(out.join("capture.json"))
        .arg("--frames")
        .arg(sample())
        .arg("-o")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(5), "exit code 5: output exists");
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("--force"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
    run_ok(
        gaitcap()
            .args(["report", "--force"])
            .arg(out.join("capture.json"))
            .arg("--frames")
            .arg(sample())
            .arg("-o")
            .arg(&path),
    );
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        page,
        "deterministic"
    );
    let other = tmp.path().join("again.html");
    run_ok(
        gaitcap()
            .arg("report")
            .arg(out.join("capture.json"))
            .arg("--frames")
            .arg(sample().join("frames"))
            .arg("-o")
            .arg(&other),
    );
    assert!(other.is_file());
}

#[test]
fn report_refuses_frames_of_another_size() {
    let tmp = tempfile::tempdir().unwrap();
    let capture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative/capture.json");
    let out = gaitcap()
        .arg("report")
        .arg(&capture)
        .arg("--frames")
        .arg(sample())
        .arg("-o")
        .arg(tmp.path().join("r.html"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "exit code 3 (bad input): {err}");
    assert!(err.contains("frames are 480x384"), "{err}");
    assert!(!tmp.path().join("r.html").exists());
}
