//! Determinism: the same input and options give byte-identical outputs, whatever the number of threads.
//!
//! The real `gaitcap capture` runs three times on one cluttered synthetic walker with a distractor (so
//! every stage has work to do), with `RAYON_NUM_THREADS` = 1, 2 and 3; every output file (capture.json,
//! the exports, the contours and the report) must be the same bytes in all three runs.

mod common;

use std::path::Path;

use common::{gaitcap, snapshot};

#[test]
fn capture_is_byte_identical_across_runs_and_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene");
    let synth = gaitcap()
        .args([
            "synth", "--size", "320x256", "--frames", "64", "--seed", "5",
        ])
        .args(["--background", "clutter", "--distractor", "--format", "jpg"])
        .arg("-o")
        .arg(&scene)
        .output()
        .unwrap();
    assert!(synth.status.success());
    let mut runs = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.path().join(format!("out{threads}"));
        let r = gaitcap()
            .arg("capture")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args(["-q", "--height-m", "1.8"])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        runs.push((threads, snapshot(&out)));
    }
    let (_, first) = &runs[0];
    assert!(first.contains_key(Path::new("capture.json")) && first.len() > 5);
    for (threads, files) in &runs[1..] {
        assert_eq!(
            files.keys().collect::<Vec<_>>(),
            first.keys().collect::<Vec<_>>(),
            "same files with {threads} threads"
        );
        for (name, bytes) in files {
            assert!(
                bytes == &first[name],
                "{} differs between 1 and {threads} threads",
                name.display()
            );
        }
    }
    println!(
        "{} files, {} bytes, identical with 1, 2 and 3 threads",
        first.len(),
        first.values().map(Vec::len).sum::<usize>()
    );
}
