//! Snapshots of what the command line prints: every command's help, and the errors of bad input, bad
//! settings and outputs that cannot be written (each cause printed once, with its exit code). The expected
//! texts are plain files in `tests/snapshots/`; after an intended change, regenerate them with
//! `GAITCAP_REGENERATE=1 cargo test --test cli_snapshots` and review the diff.

mod common;

use std::path::Path;

use common::gaitcap;

const COMMANDS: [&str; 9] = [
    "capture", "bench", "info", "eval", "export", "overlay", "report", "retarget", "synth",
];

/// Runs gaitcap in `cwd` and returns what it printed (stdout, then stderr) and its exit code, with `cwd`
/// written as `<dir>` and the repository as `<repo>`, so that the text does not depend on where it ran.
fn run(cwd: &Path, args: &[&str]) -> String {
    let out = gaitcap()
        .current_dir(cwd)
        .env("COLUMNS", "100")
        .args(args)
        .output()
        .expect("run gaitcap");
    let text = |b: &[u8]| {
        String::from_utf8_lossy(b)
            .replace(&cwd.display().to_string(), "<dir>")
            .replace(env!("CARGO_MANIFEST_DIR"), "<repo>")
    };
    format!(
        "$ gaitcap {}\n{}{}[exit {}]\n",
        args.join(" ").replace(env!("CARGO_MANIFEST_DIR"), "<repo>"),
        text(&out.stdout),
        text(&out.stderr),
        out.status.code().unwrap_or(-1)
    )
}

/// Compares `text` with `tests/snapshots/NAME.txt`, or writes it there under `GAITCAP_REGENERATE`.
fn check(name: &str, text: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.txt"));
    if std::env::var_os("GAITCAP_REGENERATE").is_some() {
        std::fs::write(&path, text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; create it with GAITCAP_REGENERATE=1 cargo test --test cli_snapshots",
            path.display()
        )
    });
    assert!(
        want == text,
        "{name}: the output differs from {}\n--- expected\n{want}\n--- got\n{text}\nif intended, run GAITCAP_REGENERATE=1 cargo test --test cli_snapshots",
        path.display()
    );
}

#[test]
fn help_texts() {
    let dir = tempfile::tempdir().unwrap();
    check("help", &run(dir.path(), &["--help"]));
    for c in COMMANDS {
        check(&format!("help-{c}"), &run(dir.path(), &[c, "--help"]));
    }
}

#[test]
fn error_texts() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("not-a-capture.json"), "{\"format\": 3}").unwrap();
    std::fs::write(d.join("rig.bvh"), "HIERARCHY\nROOT").unwrap();
    std::fs::write(d.join("typo.toml"), "[global]\nlag_seconds = 0.2\n").unwrap();
    std::fs::write(
        d.join("range.toml"),
        "[preprocess]\nbackground_step_s = -1.0\n",
    )
    .unwrap();
    std::fs::create_dir(d.join("taken")).unwrap();
    std::fs::write(d.join("taken/capture.json"), "{}").unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/synth-plain");
    let sample = sample.to_str().unwrap();
    let capture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative/capture.json");
    let capture = capture.to_str().unwrap();
    let cases: [(&str, Vec<&str>); 11] = [
        (
            "error-config-unknown-key",
            vec!["capture", sample, "-o", "out", "--config", "typo.toml"],
        ),
        (
            "error-config-range",
            vec!["capture", sample, "-o", "out", "--config", "range.toml"],
        ),
        ("error-unknown-option", vec!["capture", "--nope"]),
        (
            "error-missing-input",
            vec!["capture", "missing.mp4", "-o", "out"],
        ),
        (
            "error-bad-height",
            vec!["capture", sample, "-o", "out", "--height-m", "9"],
        ),
        (
            "error-output-exists",
            vec!["capture", sample, "-o", "taken", "--format", "none"],
        ),
        (
            "error-missing-capture",
            vec!["export", "missing.json", "-o", "out"],
        ),
        (
            "error-not-a-capture",
            vec!["export", "not-a-capture.json", "-o", "out"],
        ),
        (
            "error-bad-rig",
            vec!["retarget", capture, "--rig", "rig.bvh", "-o", "x.bvh"],
        ),
        (
            "error-output-type",
            vec!["retarget", capture, "--rig", "rig.bvh", "-o", "x.txt"],
        ),
        ("error-bad-size", vec!["synth", "-o", "s", "--size", "big"]),
    ];
    for (name, args) in cases {
        check(name, &run(d, &args));
    }
}

#[test]
fn printed_settings_reproduce_the_capture() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/synth-plain");
    let capture = |args: &[&str]| {
        let out = gaitcap()
            .current_dir(d)
            .arg("capture")
            .arg(&sample)
            .args(["--format", "none", "-q"])
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let printed = capture(&["--print-config", "--height-m", "1.62"]);
    let text = String::from_utf8(printed).unwrap();
    assert!(text.contains("height_m = 1.62"), "{text}");
    assert!(
        text.contains("[global]") && text.contains("[contour.refit]"),
        "{text}"
    );
    std::fs::write(d.join("settings.toml"), &text).unwrap();
    capture(&["-o", "a", "--height-m", "1.62"]);
    capture(&["-o", "b", "--config", "settings.toml"]);
    let read = |f: &str| std::fs::read(d.join(f).join("capture.json")).unwrap();
    assert_eq!(
        read("a"),
        read("b"),
        "the printed settings give the same capture"
    );
}
