//! `gaitcap capture` on batches, end to end through the binary: several inputs, a folder of sequences with
//! bad ones in it, re-runs that skip finished sequences, `--force`, CSV and JSON-lines manifests split into
//! shards, and the errors for bad manifests and flags.
//!
//! Sequences are small synthetic walkers (320x256, 40 frames) so each capture takes about a second.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Output;

use common::gaitcap;
use gaitcap::body::Direction;
use gaitcap::capture::Capture;

/// Frames of each synthetic sequence: about 1.3 gait cycles, enough for the period search.
const FRAMES: &str = "40";

fn run_in(cwd: &Path, args: &[&str]) -> Output {
    gaitcap()
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("run gaitcap")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn assert_code(out: &Output, code: i32) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "stdout:\n{}\nstderr:\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// Renders a synthetic walker into `dir` (the `gaitcap synth` layout: frames/, masks/, truth.json).
fn synth(cwd: &Path, dir: &str, seed: u64, rtl: bool) {
    let seed = seed.to_string();
    let mut args = vec![
        "synth", "-o", dir, "--frames", FRAMES, "--size", "320x256", "--seed", &seed,
    ];
    if rtl {
        args.extend(["--direction", "rtl"]);
    }
    assert_code(&run_in(cwd, &args), 0);
}

/// A frame folder whose first frame is not a PNG at all: fails at once with a decode error.
fn bad_sequence(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("0000.png"), b"not a png").unwrap();
    std::fs::write(dir.join("0001.png"), b"not a png either").unwrap();
}

/// Rows of a CSV summary, keyed by sequence name.
fn csv_summary(path: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let row: BTreeMap<String, String> = header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect();
            (row["sequence"].clone(), row)
        })
        .collect()
}

/// Rows of a JSON-lines summary, keyed by sequence name.
fn jsonl_summary(path: &Path) -> BTreeMap<String, serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["sequence"].as_str().unwrap().to_string(), v)
        })
        .collect()
}

fn read_capture(dir: &Path) -> Capture {
    let c = Capture::read(&dir.join("capture.json")).unwrap();
    assert_eq!(c.format, "gaitcap.capture");
    assert!(
        !c.per_frame.is_empty(),
        "{} captured no frame",
        dir.display()
    );
    c
}

fn modified(path: &Path) -> std::time::SystemTime {
    std::fs::metadata(path).unwrap().modified().unwrap()
}

fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn a_folder_of_sequences_with_a_bad_one_then_reruns_skip_and_force_redoes() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    synth(cwd, "db/a", 1, false);
    synth(cwd, "db/b", 2, true);
    bad_sequence(&cwd.join("db/bad"));
    // A video entry is a sequence too; this one is not a video at all.
    std::fs::write(cwd.join("db/broken.mp4"), b"no moov atom here").unwrap();
    std::fs::write(cwd.join("db/notes.txt"), "not a sequence").unwrap();
    let batch = |summary: &str, extra: &[&str]| {
        let mut args = vec![
            "capture",
            "db",
            "-o",
            "out",
            "--format",
            "none",
            "--jobs",
            "2",
            "--summary",
            summary,
        ];
        args.extend(extra);
        run_in(cwd, &args)
    };

    let first = batch("out/run1.csv", &[]);
    assert_code(&first, 1);
    let (stdout, stderr) = (text(&first.stdout), text(&first.stderr));
    assert!(
        stderr.contains("error: bad: db/bad/0000.png: cannot decode image"),
        "{stderr}"
    );
    assert!(
        stderr.contains("error: broken: db/broken.mp4: "),
        "{stderr}"
    );
    assert!(stderr.contains("2 of 4 sequences failed"), "{stderr}");
    assert!(
        stderr.contains("passed over 1 file(s)") && stderr.contains("notes.txt"),
        "{stderr}"
    );
    let table: Vec<&str> = stdout.lines().collect();
    assert!(table[0].starts_with("sequence  status"), "{stdout}");
    for (k, (name, status)) in [
        ("a", "ok"),
        ("b", "ok"),
        ("bad", "failed"),
        ("broken", "failed"),
    ]
    .iter()
    .enumerate()
    {
        let cells: Vec<&str> = table[k + 1].split_whitespace().collect();
        assert_eq!((cells[0], cells[1]), (*name, *status), "{stdout}");
    }
    assert!(
        table[5].starts_with("4 sequences: 2 ok, 0 skipped, 2 failed"),
        "{stdout}"
    );
    let a = read_capture(&cwd.join("out/a"));
    let b = read_capture(&cwd.join("out/b"));
    assert_eq!(
        (a.subject.direction, b.subject.direction),
        (Direction::LeftToRight, Direction::RightToLeft)
    );
    // Nothing of the failed sequence, no staging folder left behind.
    assert_eq!(
        entries(&cwd.join("out")),
        ["a", "b", "run1.csv"].map(String::from).into()
    );
    let run1 = csv_summary(&cwd.join("out/run1.csv"));
    assert_eq!(run1["a"]["status"], "ok");
    assert_eq!(run1["a"]["frames"], FRAMES);
    assert_eq!(run1["a"]["captured"], a.per_frame.len().to_string());
    let period: f64 = run1["b"]["period_s"].parse().unwrap();
    assert!((period - b.extras.gait.unwrap().period_s).abs() < 1e-9);
    assert_eq!(run1["bad"]["status"], "failed");
    assert!(
        run1["bad"]["error"].contains("0000.png"),
        "{:?}",
        run1["bad"]
    );
    assert_eq!(run1["bad"]["period_s"], "");
    assert_eq!(run1["broken"]["status"], "failed");
    let stamp = modified(&cwd.join("out/a/capture.json"));

    // The summary file is never overwritten without --force, and that is checked before any work.
    // Exit 5, "cannot write", as for a capture over existing results.
    let again = batch("out/run1.csv", &[]);
    assert_code(&again, 5);
    assert!(
        text(&again.stderr).contains("out/run1.csv already exists"),
        "{}",
        text(&again.stderr)
    );
    assert!(text(&again.stdout).is_empty());

    // A re-run skips the finished sequences and tries the bad ones again.
    let rerun = batch("out/run2.jsonl", &[]);
    assert_code(&rerun, 1);
    assert!(
        text(&rerun.stderr).contains("2 already captured, skipped"),
        "{}",
        text(&rerun.stderr)
    );
    let run2 = jsonl_summary(&cwd.join("out/run2.jsonl"));
    assert_eq!(run2["a"]["status"], "skipped");
    assert_eq!(run2["b"]["status"], "skipped");
    // Read back from capture.json: the same number, up to the last bit of a decimal round trip.
    let reread = run2["b"]["period_s"].as_f64().unwrap();
    assert!(
        (reread - period).abs() <= 1e-12 * period.abs(),
        "read back from capture.json: {reread} vs {period}"
    );
    assert_eq!(run2["bad"]["status"], "failed");
    assert!(run2["bad"]["frames"].is_null());
    assert_eq!(modified(&cwd.join("out/a/capture.json")), stamp);

    // Without the bad sequence the batch succeeds.
    std::fs::remove_dir_all(cwd.join("db/bad")).unwrap();
    std::fs::remove_file(cwd.join("db/broken.mp4")).unwrap();
    let clean = batch("out/run3.csv", &[]);
    assert_code(&clean, 0);
    assert!(
        text(&clean.stdout).contains("2 sequences: 0 ok, 2 skipped, 0 failed"),
        "{}",
        text(&clean.stdout)
    );

    // --force redoes a finished sequence (here one input made a batch of one with --batch: out/a again).
    let forced = run_in(
        cwd,
        &[
            "capture",
            "db/a",
            "--batch",
            "-o",
            "out",
            "--format",
            "none",
            "--force",
            "-q",
            "--summary",
            "out/run4.csv",
        ],
    );
    assert_code(&forced, 0);
    assert!(text(&forced.stdout).is_empty(), "quiet prints no table");
    assert_eq!(csv_summary(&cwd.join("out/run4.csv"))["a"]["status"], "ok");
    assert!(modified(&cwd.join("out/a/capture.json")) > stamp);
    assert_eq!(
        read_capture(&cwd.join("out/a")).per_frame,
        a.per_frame,
        "deterministic"
    );
}

#[test]
fn several_inputs_get_one_folder_each_and_one_input_keeps_its_meaning() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    synth(cwd, "x/walk", 3, false);
    synth(cwd, "y/walk", 4, true);
    let out = run_in(
        cwd,
        &[
            "capture", "x/walk", "y/walk", "-o", "out", "--format", "none", "-q", "-j", "1",
        ],
    );
    assert_code(&out, 0);
    assert!(text(&out.stdout).is_empty() && text(&out.stderr).is_empty());
    assert_eq!(
        entries(&cwd.join("out")),
        ["walk", "walk-2"].map(String::from).into()
    );
    let first = read_capture(&cwd.join("out/walk"));
    let second = read_capture(&cwd.join("out/walk-2"));
    assert_eq!(first.extras.input.as_deref(), Some("x/walk/frames"));
    assert_eq!(second.extras.input.as_deref(), Some("y/walk/frames"));

    // One input: the output folder is the capture itself, and it is refused the second time.
    let one = run_in(
        cwd,
        &["capture", "x/walk", "-o", "one", "--format", "none", "-q"],
    );
    assert_code(&one, 0);
    assert_eq!(read_capture(&cwd.join("one")).per_frame, first.per_frame);
    let again = run_in(
        cwd,
        &["capture", "x/walk", "-o", "one", "--format", "none", "-q"],
    );
    // Exit 5: the results cannot be written (an existing output without --force).
    assert_code(&again, 5);
    assert!(
        text(&again.stderr).contains("one already exists"),
        "{}",
        text(&again.stderr)
    );
}

#[test]
fn manifest_shards_take_every_row_exactly_once() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    synth(cwd, "m/seq/a", 5, false);
    synth(cwd, "m/seq/b", 6, true);
    bad_sequence(&cwd.join("m/seq/bad"));
    // Paths relative to the manifest's folder (m/), the command runs from its parent.
    std::fs::write(
        cwd.join("m/db.csv"),
        "input,output,height_m,fps\n\
         seq/a,out/a,1.6,\n\
         seq/b,out/b,,30\n\
         seq/missing1,out/missing1,1.8,\n\
         seq/missing2,out/missing2,,\n\
         seq/bad,out/bad,1.7,25\n",
    )
    .unwrap();
    let mut seen = Vec::new();
    for shard in ["1/2", "2/2"] {
        let summary = format!("m/shard{}.csv", &shard[..1]);
        let out = run_in(
            cwd,
            &[
                "capture",
                "--manifest",
                "m/db.csv",
                "--shard",
                shard,
                "--format",
                "none",
                "--summary",
                &summary,
            ],
        );
        assert_code(&out, 1); // each shard holds a missing input
        let rows = csv_summary(&cwd.join(&summary));
        seen.extend(rows.keys().cloned());
        for (name, row) in &rows {
            let want = if name.contains("missing") || name.ends_with("bad") {
                "failed"
            } else {
                "ok"
            };
            assert_eq!(row["status"], want, "{shard}: {row:?}");
        }
        if shard == "1/2" {
            // Round robin over the rows: 1st, 3rd, 5th.
            assert_eq!(
                rows.keys().collect::<Vec<_>>(),
                ["seq/a", "seq/bad", "seq/missing1"]
            );
            assert!(rows["seq/missing1"]["error"].contains("seq/missing1: no such file or folder"));
        }
    }
    seen.sort();
    assert_eq!(
        seen,
        ["seq/a", "seq/b", "seq/bad", "seq/missing1", "seq/missing2"]
    );
    let a = read_capture(&cwd.join("m/out/a"));
    let b = read_capture(&cwd.join("m/out/b"));
    assert_eq!(a.subject.height_m, 1.6, "height from the manifest");
    assert_eq!(
        b.subject.height_m, 1.75,
        "empty cell: the --height-m default"
    );
    assert_eq!(
        (a.source.fps, b.source.fps),
        (25.0, 30.0),
        "fps from the manifest"
    );
    assert!(!cwd.join("m/out/bad").exists() && !cwd.join("m/out/missing1").exists());

    // The same rows as JSON lines, from another folder: three shards, every row once; a and b are done.
    std::fs::create_dir_all(cwd.join("m/sub")).unwrap();
    let rows = [
        r#"{"input": "../seq/a", "output": "../out/a", "height_m": 1.6}"#,
        r#"{"input": "../seq/b", "output": "../out/b", "fps": 30}"#,
        "",
        r#"{"input": "../seq/missing1", "output": "../out/missing1", "height_m": null}"#,
        r#"{"input": "../seq/missing2", "output": "../out/missing2"}"#,
        r#"{"input": "../seq/bad", "output": "../out/bad", "height_m": 1.7, "fps": 25}"#,
    ];
    std::fs::write(cwd.join("m/sub/db.jsonl"), rows.join("\n")).unwrap();
    let mut status = BTreeMap::new();
    for shard in ["1/3", "2/3", "3/3"] {
        let summary = format!("shard{}.jsonl", &shard[..1]);
        let out = run_in(
            cwd,
            &[
                "capture",
                "--manifest",
                "m/sub/db.jsonl",
                "--shard",
                shard,
                "--summary",
                &summary,
                "-q",
            ],
        );
        assert_code(&out, 1);
        for (name, row) in jsonl_summary(&cwd.join(&summary)) {
            assert!(
                status.insert(name.clone(), row["status"].clone()).is_none(),
                "{name} twice"
            );
        }
    }
    assert_eq!(status.len(), 5);
    assert_eq!(status["../seq/a"], "skipped");
    assert_eq!(status["../seq/b"], "skipped");
    assert_eq!(status["../seq/bad"], "failed");
}

#[test]
fn bad_manifests_and_flags_are_refused_before_any_work() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    let fails = |args: &[&str], code: i32, needles: &[&str]| {
        let out = run_in(cwd, args);
        assert_code(&out, code);
        let err = text(&out.stderr);
        for n in needles {
            assert!(err.contains(n), "`{n}` not in: {err}");
        }
    };
    std::fs::write(
        cwd.join("typo.csv"),
        "input,output,heigth\nseq/a,out/a,1.7\n",
    )
    .unwrap();
    fails(
        &["capture", "--manifest", "typo.csv"],
        1,
        &["error: typo.csv:1: unknown column `heigth`"],
    );
    std::fs::write(cwd.join("short.csv"), "input,output\nseq/a,out/a\nseq/b\n").unwrap();
    fails(
        &["capture", "--manifest", "short.csv"],
        1,
        &["short.csv:3: 1 fields"],
    );
    std::fs::write(
        cwd.join("dup.jsonl"),
        "{\"input\":\"a\",\"output\":\"o\"}\n{\"input\":\"b\",\"output\":\"o\"}\n",
    )
    .unwrap();
    fails(
        &["capture", "--manifest", "dup.jsonl"],
        1,
        &["dup.jsonl:2: output `o` is also the output of line 1"],
    );
    std::fs::write(
        cwd.join("broken.jsonl"),
        "{\"input\":\"a\",\"output\":\"o\"}\n{\"input\": \n",
    )
    .unwrap();
    fails(
        &["capture", "--manifest", "broken.jsonl"],
        1,
        &["broken.jsonl:2: "],
    );
    fails(
        &["capture", "--manifest", "none.csv"],
        1,
        &["cannot read none.csv"],
    );
    std::fs::write(cwd.join("ok.csv"), "input,output\nseq/a,out/a\n").unwrap();
    fails(
        &["capture", "--manifest", "ok.csv", "--shard", "0/2"],
        2,
        &["is not a shard"],
    );
    fails(
        &["capture", "--manifest", "ok.csv", "--shard", "3/2"],
        2,
        &["is not a shard"],
    );
    fails(
        &["capture", "--manifest", "ok.csv", "-o", "out"],
        2,
        &["cannot be used with"],
    );
    fails(
        &["capture", "--manifest", "ok.csv", "--jobs", "0"],
        2,
        &["--jobs"],
    );
    fails(
        &["capture", "--manifest", "ok.csv", "--summary", "s.txt"],
        1,
        &["s.txt: unknown summary type"],
    );
    fails(
        &["capture", "seq/a", "-o", "out", "--summary", "s.csv"],
        1,
        &["add --batch"],
    );
    // Nothing was created by any of them.
    assert!(
        !cwd.join("out").exists() && !cwd.join("s.txt").exists() && !cwd.join("s.csv").exists()
    );
}
