//! The real `gaitcap` binary on bad input, failing writes and interruptions: every case must end with a
//! clear message that names the offending file and the problem, the documented exit code, and no partial
//! output (a fresh output folder is not created; an existing one stays byte-identical, even with `--force`).
//!
//! `cargo test --test cli_bad_input -- --nocapture` prints the table of cases, codes and messages.

mod common;

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::{gaitcap, snapshot};

/// Exit codes of `src/cli/exit.rs`.
const BAD_INPUT: i32 = 3;
const NO_WALKER: i32 = 4;
const OUTPUT: i32 = 5;

/// Frame size and length of the synthetic walkers: small and short, so each case runs in a second or two,
/// yet long enough (two gait cycles) for a capture to succeed on a good input.
const SIZE: &str = "320x256";
const FRAMES: usize = 64;

fn run(args: &[&OsStr]) -> Output {
    gaitcap().args(args).output().expect("run gaitcap")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Renders a synthetic walker into `dir` (`frames/`, `masks/`, `truth.json`) and returns `dir/frames`.
fn synth(dir: &Path, seed: u32, extra: &[&str]) -> PathBuf {
    let seed = seed.to_string();
    let frames = FRAMES.to_string();
    let out = gaitcap()
        .args([
            "synth", "--size", SIZE, "--frames", &frames, "--seed", &seed,
        ])
        .args(extra)
        .arg("-o")
        .arg(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "synth: {}", stderr(&out));
    dir.join("frames")
}

fn gray(path: &Path) -> image::GrayImage {
    image::open(path).unwrap().to_luma8()
}

fn frame_paths(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// A `w` x `h` gradient PNG (decodes fine; too small and static to hold a walker).
fn write_png(path: &Path, w: u32, h: u32, k: u8) {
    image::GrayImage::from_fn(w, h, |x, y| image::Luma([k.wrapping_add((x + y) as u8)]))
        .save(path)
        .unwrap();
}

/// Three good 16x16 frames in `dir`, for the decoding cases to break one of.
fn small_frames(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    for k in 0..3u8 {
        write_png(&dir.join(format!("{k}.png")), 16, 16, k);
    }
    dir.to_path_buf()
}

/// Hidden staging or temporary entries left in `dir` (there must be none after any run).
fn leftovers(dir: &Path) -> Vec<OsString> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name())
                .filter(|n| n.to_string_lossy().starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

/// One row of the table: a named bad input, built on demand, and what gaitcap must say about it.
struct Case {
    name: &'static str,
    /// Builds the input inside the given folder and returns the path to pass to `gaitcap capture`.
    build: fn(&Path) -> PathBuf,
    /// The exit code.
    code: i32,
    /// Text the message must contain: the offending file's name and the problem.
    says: &'static [&'static str],
}

fn corrupt_jpeg(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    std::fs::write(
        dir.join("3.jpg"),
        b"\xFF\xD8\xFF\xE0\x00\x10JFIF garbage, no scan",
    )
    .unwrap();
    dir
}

fn truncated_png(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    let bytes = std::fs::read(dir.join("1.png")).unwrap();
    std::fs::write(dir.join("1.png"), &bytes[..bytes.len() / 2]).unwrap();
    dir
}

fn zero_bytes(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    std::fs::write(dir.join("2.png"), b"").unwrap();
    dir
}

fn not_an_image(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    std::fs::write(dir.join("1.png"), b"#!/bin/sh\necho this is a script\n").unwrap();
    dir
}

fn mixed_sizes(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    write_png(&dir.join("2.png"), 17, 16, 0);
    dir
}

fn one_frame(d: &Path) -> PathBuf {
    let frames = synth(&d.join("s"), 1, &[]);
    let dir = d.join("single");
    std::fs::create_dir(&dir).unwrap();
    std::fs::copy(frames.join("000030.png"), dir.join("000030.png")).unwrap();
    dir
}

fn all_black(d: &Path) -> PathBuf {
    let dir = d.join("black");
    std::fs::create_dir(&dir).unwrap();
    let black = image::GrayImage::new(320, 256);
    for k in 0..FRAMES {
        black.save(dir.join(format!("{k:03}.png"))).unwrap();
    }
    dir
}

fn all_identical(d: &Path) -> PathBuf {
    let frames = synth(&d.join("s"), 1, &[]);
    let dir = d.join("same");
    std::fs::create_dir(&dir).unwrap();
    for k in 0..FRAMES {
        std::fs::copy(frames.join("000030.png"), dir.join(format!("{k:03}.png"))).unwrap();
    }
    dir
}

/// A walker's empty scene with a dark box (a cart, not a person) sliding across it.
fn no_walker(d: &Path) -> PathBuf {
    let frames = synth(&d.join("s"), 1, &[]);
    let background = gray(&frames.join("000000.png"));
    let dir = d.join("box");
    std::fs::create_dir(&dir).unwrap();
    let (w, h) = background.dimensions();
    for k in 0..FRAMES as u32 {
        let x0 = 4 * k;
        let img = image::GrayImage::from_fn(w, h, |x, y| {
            let inside = (x0..x0 + 60).contains(&x) && (h - 90..h - 20).contains(&y);
            if inside {
                image::Luma([30])
            } else {
                *background.get_pixel(x, y)
            }
        });
        img.save(dir.join(format!("{k:03}.png"))).unwrap();
    }
    dir
}

/// Two walkers, crossing in opposite directions: the frames of one with the other pasted in by its mask.
fn two_walkers(d: &Path) -> PathBuf {
    let a = synth(&d.join("a"), 1, &[]);
    let b = synth(&d.join("b"), 3, &["--direction", "rtl"]);
    let dir = d.join("two");
    std::fs::create_dir(&dir).unwrap();
    for (k, (fa, fb)) in frame_paths(&a).iter().zip(frame_paths(&b)).enumerate() {
        let (ia, ib) = (gray(fa), gray(&fb));
        let mask = gray(&d.join("b/masks").join(fb.file_name().unwrap()));
        let img = image::GrayImage::from_fn(ia.width(), ia.height(), |x, y| {
            if mask.get_pixel(x, y)[0] > 127 {
                *ib.get_pixel(x, y)
            } else {
                *ia.get_pixel(x, y)
            }
        });
        img.save(dir.join(format!("{k:03}.png"))).unwrap();
    }
    dir
}

/// The per-pixel median of a folder's frames: the empty scene, as the walker crosses it.
fn median_background(frames: &[PathBuf]) -> image::GrayImage {
    let imgs: Vec<image::GrayImage> = frames.iter().map(|p| gray(p)).collect();
    let (w, h) = imgs[0].dimensions();
    image::GrayImage::from_fn(w, h, |x, y| {
        let mut v: Vec<u8> = imgs.iter().map(|i| i.get_pixel(x, y)[0]).collect();
        v.sort_unstable();
        image::Luma([v[v.len() / 2]])
    })
}

/// A walker coming towards the camera: the side-on walker cut out by its mask around its pelvis (so it
/// stays in place) and magnified from 0.6 to 1.2 times over the sequence, as an approaching person grows,
/// pasted on the empty scene.
fn towards_camera(d: &Path) -> PathBuf {
    let frames = synth(&d.join("s"), 1, &[]);
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("s/truth.json")).unwrap()).unwrap();
    let background = median_background(&frame_paths(&frames));
    let (w, h) = background.dimensions();
    let dir = d.join("towards");
    std::fs::create_dir(&dir).unwrap();
    let visible: Vec<&serde_json::Value> = truth["per_frame"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["visible"].as_bool() == Some(true))
        .collect();
    let n = visible.len() as f64;
    let half = 70.0;
    for (k, f) in visible.iter().enumerate() {
        let name = format!("{:06}.png", f["index"].as_u64().unwrap());
        let x0 = (f["pelvis_px"][0].as_f64().unwrap() - half).clamp(0.0, f64::from(w) - 2.0 * half);
        let s = 0.6 + 0.6 * k as f64 / n;
        let (cw, ch) = ((2.0 * half * s) as u32, (f64::from(h) * s) as u32);
        let cut = |img: &image::GrayImage| {
            let crop =
                image::imageops::crop_imm(img, x0 as u32, 0, (2.0 * half) as u32, h).to_image();
            image::imageops::resize(&crop, cw, ch, image::imageops::FilterType::Triangle)
        };
        let person = cut(&gray(&frames.join(&name)));
        let mask = cut(&gray(&d.join("s/masks").join(&name)));
        // Feet stay near the ground line as the person grows (the view is from about hip height).
        let (left, top) = ((w - cw) / 2, h.saturating_sub(ch));
        let img = image::GrayImage::from_fn(w, h, |x, y| {
            let inside = x >= left && x < left + cw && y >= top && y < top + ch;
            if inside && mask.get_pixel(x - left, y - top)[0] > 127 {
                *person.get_pixel(x - left, y - top)
            } else {
                *background.get_pixel(x, y)
            }
        });
        img.save(dir.join(format!("{k:03}.png"))).unwrap();
    }
    dir
}

fn undecodable_video(d: &Path) -> PathBuf {
    let p = d.join("holiday.mp4");
    let mut bytes = b"\x00\x00\x00\x18ftypmp42".to_vec();
    bytes.extend(std::iter::repeat_n(0xAB, 4096));
    std::fs::write(&p, bytes).unwrap();
    p
}

fn huge_dimensions(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join("frames"));
    // A real PNG whose IHDR claims 30000 x 30000 pixels, with a correct CRC: refused before decoding.
    let mut png = std::fs::read(dir.join("0.png")).unwrap();
    png[16..20].copy_from_slice(&30000u32.to_be_bytes());
    png[20..24].copy_from_slice(&30000u32.to_be_bytes());
    let crc = crc32fast::hash(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    std::fs::write(dir.join("0.png"), &png).unwrap();
    dir
}

#[cfg(unix)]
fn odd_name() -> OsString {
    use std::os::unix::ffi::OsStrExt;
    OsStr::from_bytes(b"my walk \xff\xfe frames").to_os_string()
}

#[cfg(not(unix))]
fn odd_name() -> OsString {
    OsString::from("my walk frames")
}

fn odd_path(d: &Path) -> PathBuf {
    let dir = small_frames(&d.join(odd_name()));
    std::fs::write(dir.join("1.png"), b"").unwrap();
    dir
}

const CASES: &[Case] = &[
    Case {
        name: "corrupt JPEG",
        build: corrupt_jpeg,
        code: BAD_INPUT,
        says: &["3.jpg", "cannot decode image"],
    },
    Case {
        name: "truncated PNG",
        build: truncated_png,
        code: BAD_INPUT,
        says: &["1.png", "cannot decode image"],
    },
    Case {
        name: "zero-byte file",
        build: zero_bytes,
        code: BAD_INPUT,
        says: &["2.png", "empty (0 bytes)"],
    },
    Case {
        name: "not an image, image extension",
        build: not_an_image,
        code: BAD_INPUT,
        says: &["1.png", "not a PNG or JPEG"],
    },
    Case {
        name: "mixed frame sizes",
        build: mixed_sizes,
        code: BAD_INPUT,
        says: &["2.png", "17x16", "same size"],
    },
    Case {
        name: "one frame",
        build: one_frame,
        code: BAD_INPUT,
        says: &["single", "1 frames is too short"],
    },
    Case {
        name: "all-black frames",
        build: all_black,
        code: NO_WALKER,
        says: &["black", "no moving walker"],
    },
    Case {
        name: "all-identical frames",
        build: all_identical,
        code: NO_WALKER,
        says: &["same", "no moving walker"],
    },
    Case {
        name: "no walker (a moving box)",
        build: no_walker,
        code: NO_WALKER,
        says: &["box", "no moving walker"],
    },
    Case {
        name: "walker towards the camera",
        build: towards_camera,
        code: NO_WALKER,
        says: &[
            "towards",
            "no moving walker",
            "towards or away from the camera",
        ],
    },
    Case {
        name: "video ffmpeg cannot decode",
        build: undecodable_video,
        code: BAD_INPUT,
        says: &["holiday.mp4", "ffmpeg cannot read this video"],
    },
    Case {
        name: "huge dimensions",
        build: huge_dimensions,
        code: BAD_INPUT,
        says: &["0.png", "30000x30000", "limit of 8192 px"],
    },
    Case {
        name: "path with spaces, non-UTF-8",
        build: odd_path,
        code: BAD_INPUT,
        says: &["my walk ", " frames", "1.png"],
    },
];

/// Runs one case twice: into a fresh output folder (which must not appear), and with `--force` over an
/// existing one (which must stay byte-identical). Returns the first line of the message.
fn check(case: &Case) -> String {
    let dir = tempfile::tempdir().unwrap();
    let input = (case.build)(dir.path());
    let fresh = dir.path().join("out fresh");
    let out = run(&[
        "capture".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        fresh.as_os_str(),
        "-q".as_ref(),
    ]);
    let err = stderr(&out);
    assert_eq!(
        out.status.code(),
        Some(case.code),
        "{}: exit code; stderr: {err}",
        case.name
    );
    assert!(err.starts_with("error: "), "{}: {err}", case.name);
    for s in case.says {
        assert!(err.contains(s), "{}: `{s}` not in: {err}", case.name);
    }
    assert!(!fresh.exists(), "{}: no output folder", case.name);
    assert_eq!(
        leftovers(dir.path()),
        Vec::<OsString>::new(),
        "{}",
        case.name
    );

    let kept = dir.path().join("out kept");
    std::fs::create_dir(&kept).unwrap();
    std::fs::write(kept.join("capture.json"), b"previous results").unwrap();
    let before = snapshot(&kept);
    let forced = run(&[
        "capture".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        kept.as_os_str(),
        "--force".as_ref(),
        "-q".as_ref(),
    ]);
    assert_eq!(forced.status.code(), Some(case.code), "{}", case.name);
    assert_eq!(
        snapshot(&kept),
        before,
        "{}: earlier results kept",
        case.name
    );
    assert_eq!(
        leftovers(dir.path()),
        Vec::<OsString>::new(),
        "{}",
        case.name
    );
    err.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with("Caused by"))
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" / ")
}

#[test]
fn bad_inputs_fail_clearly_with_their_exit_code_and_no_output() {
    let mut table = Vec::new();
    for case in CASES {
        let started = Instant::now();
        let message = check(case);
        table.push(format!(
            "| {} | {} | {:.1} | {} |",
            case.name,
            case.code,
            started.elapsed().as_secs_f64(),
            message.replace('|', "\\|")
        ));
    }
    println!("| bad input | exit | s | message |\n|---|---|---|---|");
    println!("{}", table.join("\n"));
}

/// Two walkers are not an error: the capture follows the one the shape template fits best (as with the
/// distractors of `tests/global_motion.rs`), and a warning names the other one.
#[test]
fn two_walkers_capture_one_and_warn_about_the_other() {
    let dir = tempfile::tempdir().unwrap();
    let input = two_walkers(dir.path());
    let out = dir.path().join("out");
    let r = run(&[
        "capture".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    let err = stderr(&r);
    assert!(r.status.success(), "{err}");
    assert!(
        err.contains("warning: a second walker-shaped motion at"),
        "{err}"
    );
    let capture: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("capture.json")).unwrap()).unwrap();
    let signed = |subject: &serde_json::Value| {
        subject["velocity_px_per_frame"].as_f64().unwrap().abs()
            * subject["direction"].as_f64().unwrap()
    };
    let v = signed(&capture["subject"]);
    let truth = |who: &str| {
        let t: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.path().join(who).join("truth.json")).unwrap(),
        )
        .unwrap();
        signed(&t["subject"])
    };
    let (va, vb) = (truth("a"), truth("b"));
    let (captured, other) = if (v - va).abs() < (v - vb).abs() {
        (va, vb)
    } else {
        (vb, va)
    };
    assert!(
        (v - captured).abs() < 0.1 * captured.abs(),
        "captured {v}, walkers {va} and {vb}"
    );
    let warned: f64 = err
        .split("motion at ")
        .nth(1)
        .and_then(|rest| rest.split(" px/frame").next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or(f64::NAN);
    assert!(
        (warned - other).abs() < 0.1 * other.abs(),
        "the warning names the other walker ({other:.2} px/frame): {err}"
    );
    println!(
        "two walkers at {va:.2} and {vb:.2} px/frame: captured {v:.2}; {}",
        err.trim()
    );
}

/// Captures a good synthetic walker into `out` and returns the input frames.
fn good_capture(dir: &Path, out: &Path) -> PathBuf {
    let frames = synth(&dir.join("good"), 2, &[]);
    let r = run(&[
        "capture".as_ref(),
        frames.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(r.status.success(), "good capture: {}", stderr(&r));
    assert!(out.join("capture.json").is_file() && out.join("walk.glb").is_file());
    frames
}

#[test]
fn a_good_capture_works_in_a_path_with_spaces_and_non_utf8_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let odd = dir.path().join(odd_name());
    let frames = synth(&odd, 2, &[]);
    let out = odd.join("results here");
    let r = run(&[
        "capture".as_ref(),
        frames.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(out.join("capture.json").is_file());
    // And again without --force: refused, with the output named (lossily) and the hint.
    let again = run(&[
        "capture".as_ref(),
        frames.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(again.status.code(), Some(OUTPUT));
    let err = stderr(&again);
    assert!(
        err.contains("results here") && err.contains("already exists") && err.contains("--force"),
        "{err}"
    );
}

#[test]
fn an_unwritable_output_folder_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let frames = small_frames(&dir.path().join("frames"));
    // A parent that is a regular file cannot hold a folder, for root too.
    let file = dir.path().join("not a folder");
    std::fs::write(&file, b"x").unwrap();
    let mut mechanisms = vec![("parent is a file", file.join("out"))];
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let locked = dir.path().join("locked");
        std::fs::create_dir(&locked).unwrap();
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        // Root ignores permission bits (CI runs as root): use the mode only where it bites.
        if std::fs::write(locked.join("probe"), b"").is_err() {
            mechanisms.push(("parent mode 0555", locked.join("out")));
        } else {
            std::fs::remove_file(locked.join("probe")).unwrap();
            println!("running as root: mode 0555 does not stop writes; checked the file-parent case only");
        }
    }
    for (what, out) in mechanisms {
        let r = run(&[
            "capture".as_ref(),
            frames.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(OUTPUT), "{what}: {err}");
        assert!(
            err.contains("cannot write")
                && err.contains(out.parent().unwrap().to_str().unwrap())
                && (err.contains("not a folder") || err.contains("not writable")),
            "{what}: {err}"
        );
        assert!(!out.exists(), "{what}");
        println!("{what}: {}", err.lines().next().unwrap_or_default());
    }
}

#[test]
fn synth_and_batch_write_failures_exit_with_the_output_code() {
    let dir = tempfile::tempdir().unwrap();
    let frames = small_frames(&dir.path().join("frames"));
    // A parent that is a regular file cannot hold a folder or a file, for root too.
    let file = dir.path().join("not a folder");
    std::fs::write(&file, b"x").unwrap();
    let synth_out = file.join("walker");
    let summary = file.join("summary.csv");
    let batch_out = dir.path().join("batch");
    let cases: [(&str, Vec<&OsStr>, &Path); 2] = [
        (
            "synth",
            vec![
                "synth".as_ref(),
                "--size".as_ref(),
                SIZE.as_ref(),
                "--frames".as_ref(),
                "8".as_ref(),
                "-o".as_ref(),
                synth_out.as_os_str(),
            ],
            &synth_out,
        ),
        (
            "batch summary",
            vec![
                "capture".as_ref(),
                frames.as_os_str(),
                "--batch".as_ref(),
                "-o".as_ref(),
                batch_out.as_os_str(),
                "--summary".as_ref(),
                summary.as_os_str(),
            ],
            &summary,
        ),
    ];
    for (what, args, target) in cases {
        let r = run(&args);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(OUTPUT), "{what}: {err}");
        assert!(err.contains(file.to_str().unwrap()), "{what}: {err}");
        assert!(!target.exists(), "{what}");
    }
    assert!(!batch_out.exists(), "the batch stopped before any work");
}

/// Runs `gaitcap args...` with the largest file it may write limited to `bytes` (RLIMIT_FSIZE, set by
/// util-linux `prlimit`) and SIGXFSZ ignored (by the shell's `trap`), so the write that crosses the limit
/// fails with EFBIG, as on a full disk. Both settings are inherited across `exec`.
fn run_with_file_size_limit(bytes: u64, args: &[&OsStr]) -> Output {
    let prlimit = Command::new("prlimit").arg("--version").output();
    assert!(
        prlimit.is_ok_and(|o| o.status.success()),
        "the disk-full test needs util-linux `prlimit` (Debian: essential package util-linux)"
    );
    Command::new("sh")
        .arg("-c")
        .arg(r#"trap '' XFSZ; exec prlimit --fsize="$0" -- "$@""#)
        .arg(bytes.to_string())
        .arg(env!("CARGO_BIN_EXE_gaitcap"))
        .args(args)
        .output()
        .unwrap()
}

/// Whether a write error `err` names a file under `dir/expected` (a path prefix inside the test's folder
/// `dir`), and not the staging folder or temporary file it was written through (the test's own temporary
/// folder aside, whose name may hold `.tmp`).
fn names_output_file(err: &str, dir: &Path, expected: &str) -> bool {
    let inside = err.replace(&dir.display().to_string(), "<dir>");
    inside.contains(&format!("<dir>/{expected}"))
        && !inside.contains(".partial")
        && !inside.contains(".tmp")
}

#[test]
fn a_full_disk_fails_cleanly_and_keeps_the_previous_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let frames = good_capture(dir.path(), &out);
    let before = snapshot(&out);
    let largest = before.values().map(Vec::len).max().unwrap() as u64;
    // Far too small for capture.json, and one byte short of the largest file.
    for limit in [4096, largest - 1] {
        let r = run_with_file_size_limit(
            limit,
            &[
                "capture".as_ref(),
                frames.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
                "--force".as_ref(),
                "-q".as_ref(),
            ],
        );
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(OUTPUT), "limit {limit}: {err}");
        assert!(
            err.contains("cannot write") && err.contains("disk is full"),
            "limit {limit}: {err}"
        );
        assert!(
            names_output_file(&err, dir.path(), "out/"),
            "limit {limit}: {err}"
        );
        assert_eq!(
            snapshot(&out),
            before,
            "limit {limit}: previous results intact"
        );
        assert_eq!(
            leftovers(dir.path()),
            Vec::<OsString>::new(),
            "limit {limit}"
        );
        println!(
            "capture, file size limit {limit} B: {}",
            err.lines().next().unwrap_or_default()
        );
    }
    // Re-exporting over the same folder: the failure comes part-way through the exports (the largest
    // export is written after smaller ones), and no file of the folder changes.
    let largest_export = before
        .iter()
        .filter(|(p, _)| p.to_string_lossy().starts_with("walk"))
        .map(|(_, b)| b.len())
        .max()
        .unwrap() as u64;
    let r = run_with_file_size_limit(
        largest_export - 1,
        &[
            "export".as_ref(),
            out.join("capture.json").as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
            "--force".as_ref(),
        ],
    );
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(OUTPUT), "export: {err}");
    assert!(
        err.contains("cannot write") && err.contains("disk is full"),
        "export: {err}"
    );
    assert!(
        names_output_file(&err, dir.path(), "out/walk"),
        "export: {err}"
    );
    assert_eq!(snapshot(&out), before, "export: previous results intact");
    assert_eq!(
        leftovers(&out),
        Vec::<OsString>::new(),
        "export: no staging left"
    );
    println!(
        "export, file size limit {} B: {}",
        largest_export - 1,
        err.lines().next().unwrap_or_default()
    );
}

#[test]
fn ctrl_c_keeps_the_previous_results_and_the_next_run_cleans_up() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let frames = good_capture(dir.path(), &out);
    let before = snapshot(&out);
    let mut child = gaitcap()
        .arg("capture")
        .arg(&frames)
        .arg("-o")
        .arg(&out)
        .args(["--force", "-q"])
        .spawn()
        .unwrap();
    let staging = dir.path().join(format!(".out.{}.partial", child.id()));
    let deadline = Instant::now() + Duration::from_secs(60);
    while !staging.exists() {
        assert!(Instant::now() < deadline, "no staging folder appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before SIGINT"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // Part-way: the staging folder exists, the extraction is running.
    std::thread::sleep(Duration::from_millis(200));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert!(!status.success(), "interrupted: {status:?}");
    assert_eq!(snapshot(&out), before, "previous results intact");
    // The killed process could not clean up; the next run does (here one refused for want of --force).
    let next = run(&[
        "capture".as_ref(),
        frames.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(next.status.code(), Some(OUTPUT), "{}", stderr(&next));
    assert!(!staging.exists(), "stale staging removed");
    assert_eq!(leftovers(dir.path()), Vec::<OsString>::new());
    assert_eq!(snapshot(&out), before);
}

#[test]
fn a_capture_from_a_newer_gaitcap_is_refused_by_export_and_retarget() {
    let dir = tempfile::tempdir().unwrap();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/normative/capture.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(golden).unwrap()).unwrap();
    v["version"] = 7.into();
    let newer = dir.path().join("from the future.json");
    std::fs::write(&newer, v.to_string()).unwrap();
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/rigs/mixamo.glb");
    let exported = dir.path().join("exported");
    let retargeted = dir.path().join("walk.glb");
    let export = run(&[
        "export".as_ref(),
        newer.as_os_str(),
        "-o".as_ref(),
        exported.as_os_str(),
    ]);
    let retarget = run(&[
        "retarget".as_ref(),
        newer.as_os_str(),
        "--rig".as_ref(),
        rig.as_os_str(),
        "-o".as_ref(),
        retargeted.as_os_str(),
    ]);
    for (what, r) in [("export", export), ("retarget", retarget)] {
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(BAD_INPUT), "{what}: {err}");
        assert!(
            err.contains("from the future.json")
                && err.contains("version 7")
                && err.contains("upgrade"),
            "{what}: {err}"
        );
    }
    assert!(!exported.exists() && !retargeted.exists());
    assert_eq!(leftovers(dir.path()), Vec::<OsString>::new());
}
