//! `gaitcap bench` measures real work: every stage reports a positive rate, the end-to-end rate includes
//! decoding, and peak memory is reported.

use std::process::Command;

#[test]
fn bench_reports_every_stage_as_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitcap"))
        .args(["bench", "--runs", "1", "--json"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
