//! `gaitcap bench` measures real work: every stage reports a positive rate, the end-to-end rate includes
//! decoding, and peak memory is reported.

mod common;

use common::gaitcap;

/// Runs `gaitcap bench ARGS --json` and parses its output.
fn bench_json(args: &[&str]) -> serde_json::Value {
    let out = gaitcap()
        .arg("bench")
        .args(args)
        .arg("--json")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn bench_reports_every_stage_as_json() {
    let v = bench_json(&["--runs", "1"]);
    let inputs = v["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 2, "synthetic sequence and the bundled sample");
    for i in inputs {
        let stages = i["stages_fps"].as_array().unwrap();
        assert!(stages.len() >= 5, "{i}");
        for s in stages {
            assert!(s[1].as_f64().unwrap() > 0.0, "{s}");
        }
        let (e2e, extraction) = (
            i["end_to_end_fps"].as_f64().unwrap(),
            i["extraction_fps"].as_f64().unwrap(),
        );
        assert!(
            e2e > 0.0 && e2e < extraction,
            "end to end includes decoding: {i}"
        );
    }
    assert_eq!(inputs[0]["width"], 720);
    assert!(v["peak_memory_mb"].as_f64().unwrap() > 10.0);
}

/// The memory scan runs each length in a fresh process: the peaks grow with the frames, and by less
/// than the frames' own size per extra frame would suggest if whole copies were kept per stage.
#[test]
fn memory_scan_grows_with_the_frames() {
    let v = bench_json(&["--runs", "1", "--memory", "--frames", "60"]);
    let m = v["memory"].as_array().unwrap();
    let peak = |i: usize| m[i]["peak_memory_mb"].as_f64().unwrap();
    assert_eq!(m.len(), 3, "{v}");
    assert!(
        peak(0) > 20.0 && peak(0) < peak(1) && peak(1) < peak(2),
        "{v}"
    );
    // 720x576: a gray frame and its edges are 0.8 MB; the stages keep a few more per-frame planes.
    let per_frame = (peak(2) - peak(0)) / 200.0;
    assert!(per_frame < 2.5, "{per_frame} MB per frame: {v}");
}
