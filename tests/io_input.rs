//! Frame input end to end through `gaitcap info`: good folders and videos, and every bad input the
//! foundation issue lists, each with a clear message that names the file and the problem.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::gaitcap;
use gaitcap::io::{self, InputConfig, IoError};

fn run(args: &[&std::ffi::OsStr]) -> Output {
    gaitcap().args(args).output().expect("run gaitcap")
}

fn info(path: &Path) -> Output {
    run(&["info".as_ref(), "--check".as_ref(), path.as_os_str()])
}

/// Writes a `w` x `h` gradient PNG whose pixels encode `k`, so frame order can be checked after decoding.
fn write_png(path: &Path, w: u32, h: u32, k: u8) {
    let img = image::GrayImage::from_fn(w, h, |x, _| image::Luma([k.wrapping_add(x as u8)]));
    img.save(path).unwrap();
}

fn assert_fails(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(3),
        "exit code 3 (bad input); stderr: {err}"
    );
    assert!(err.starts_with("error: "), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

fn have_ffmpeg() -> bool {
    let ok = Command::new("ffmpeg").arg("-version").output().is_ok();
    assert!(
        ok,
        "these tests need the ffmpeg executable: `apt-get install ffmpeg` (scripts/test installs it)"
    );
    ok
}

fn make_video(dir: &Path, name: &str, frames: usize) -> PathBuf {
    have_ffmpeg();
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    for k in 0..frames {
        write_png(&src.join(format!("{k:03}.png")), 64, 48, (k * 10) as u8);
    }
    let out = dir.join(name);
    let st = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-framerate", "30", "-i"])
        .arg(src.join("%03d.png"))
        .args(["-pix_fmt", "yuv420p"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    out
}

#[test]
fn folder_frames_are_read_in_natural_order() {
    let dir = tempfile::tempdir().unwrap();
    for k in [1u8, 2, 10, 11, 3] {
        write_png(&dir.path().join(format!("frame{k}.png")), 8, 4, k * 20);
    }
    std::fs::write(dir.path().join("notes.txt"), "not a frame").unwrap();
    let seq = io::open(dir.path(), &InputConfig::default()).unwrap();
    assert_eq!(
        (seq.info.width, seq.info.height, seq.info.frames),
        (8, 4, 5)
    );
    assert_eq!(seq.info.fps, 25.0);
    let first: Vec<u8> = seq.gray.iter().map(|f| f.as_slice()[0]).collect();
    assert_eq!(first, vec![20, 40, 60, 200, 220], "frame2 before frame10");
    assert!(seq.colour.is_none(), "gray only unless asked");
    let out = run(&[
        "info".as_ref(),
        "--fps".as_ref(),
        "50".as_ref(),
        dir.path().as_os_str(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("8x4") && text.contains("fps     50"),
        "{text}"
    );
}

#[test]
fn jpeg_frames_and_colour_on_request() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..3u8 {
        let img = image::RgbImage::from_fn(16, 8, |x, _| image::Rgb([200, x as u8 * 10, k]));
        img.save(dir.path().join(format!("{k}.jpg"))).unwrap();
    }
    let cfg = InputConfig {
        fps: None,
        keep_colour: true,
    };
    let seq = io::open(dir.path(), &cfg).unwrap();
    let colour = seq.colour.unwrap();
    assert_eq!(colour.len(), 3);
    assert!(colour[0].as_slice()[0][0] > 180, "red channel kept");
}

#[test]
fn synth_layout_folder_reads_its_frames_subfolder() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    write_png(&frames.join("000000.png"), 4, 4, 1);
    std::fs::write(dir.path().join("truth.json"), "{}").unwrap();
    let seq = io::open(dir.path(), &InputConfig::default()).unwrap();
    assert_eq!(seq.info.frames, 1);
}

#[test]
fn missing_path() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nope");
    assert_fails(&info(&p), &["nope", "no such file or folder"]);
}

#[test]
fn empty_folder() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(&info(dir.path()), &["the folder is empty"]);
}

#[test]
fn folder_without_images() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.bmp"), "x").unwrap();
    std::fs::write(dir.path().join("b.txt"), "x").unwrap();
    assert_fails(
        &info(dir.path()),
        &["no PNG or JPEG frames", "a.bmp", ".png"],
    );
}

#[test]
fn truncated_png_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("000.png"), 32, 32, 0);
    write_png(&dir.path().join("001.png"), 32, 32, 1);
    let bytes = std::fs::read(dir.path().join("001.png")).unwrap();
    std::fs::write(dir.path().join("001.png"), &bytes[..bytes.len() / 2]).unwrap();
    assert_fails(&info(dir.path()), &["001.png", "cannot decode image"]);
}

/// A JPEG cut short decodes "successfully" (the rest of the scan grey) in the decoders; gaitcap refuses it,
/// on the gray-only path and on the colour path alike.
#[test]
fn truncated_jpeg_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..3u8 {
        let img =
            image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([k, (x * 3) as u8, (y * 5) as u8]));
        img.save(dir.path().join(format!("{k}.jpg"))).unwrap();
    }
    // Complete files read.
    assert!(io::open(dir.path(), &InputConfig::default()).is_ok());
    let bytes = std::fs::read(dir.path().join("1.jpg")).unwrap();
    std::fs::write(dir.path().join("1.jpg"), &bytes[..bytes.len() * 2 / 3]).unwrap();
    for keep_colour in [false, true] {
        let cfg = InputConfig {
            fps: None,
            keep_colour,
        };
        let e = io::open(dir.path(), &cfg).unwrap_err().to_string();
        assert!(e.contains("1.jpg") && e.contains("truncated"), "{e}");
    }
    assert_fails(&info(dir.path()), &["1.jpg", "truncated"]);
}

#[test]
fn corrupt_jpeg_and_fake_image_and_zero_bytes() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("0.png"), 8, 8, 0);
    std::fs::write(
        dir.path().join("1.jpg"),
        b"\xFF\xD8\xFF\xE0garbage that is no jpeg",
    )
    .unwrap();
    assert_fails(&info(dir.path()), &["1.jpg", "cannot decode image"]);
    std::fs::write(dir.path().join("1.jpg"), b"hello, I am a text file").unwrap();
    assert_fails(&info(dir.path()), &["1.jpg", "not a PNG or JPEG"]);
    std::fs::write(dir.path().join("1.jpg"), b"").unwrap();
    assert_fails(&info(dir.path()), &["1.jpg", "empty (0 bytes)"]);
}

#[test]
fn mixed_frame_sizes() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("0.png"), 8, 8, 0);
    write_png(&dir.path().join("1.png"), 8, 8, 0);
    write_png(&dir.path().join("2.png"), 9, 8, 0);
    assert_fails(&info(dir.path()), &["2.png", "9x8", "8x8", "same size"]);
    let e = io::open(dir.path(), &InputConfig::default()).unwrap_err();
    assert!(matches!(e, IoError::SizeMismatch { found_w: 9, .. }), "{e}");
}

#[test]
fn unsupported_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("clip.gif");
    std::fs::write(&p, b"GIF89a").unwrap();
    assert_fails(&info(&p), &["clip.gif", "unsupported file type `.gif`"]);
}

#[test]
fn huge_dimensions_are_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    // A real 8x8 PNG whose IHDR is patched (with a correct CRC) to claim 20000 x 20000 pixels.
    write_png(&dir.path().join("0.png"), 8, 8, 0);
    let mut png = std::fs::read(dir.path().join("0.png")).unwrap();
    // Signature (8) + length (4) + "IHDR" (4), then width and height big-endian, then 5 bytes, then CRC.
    png[16..20].copy_from_slice(&20000u32.to_be_bytes());
    png[20..24].copy_from_slice(&20000u32.to_be_bytes());
    let crc = crc32fast::hash(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    std::fs::write(dir.path().join("0.png"), &png).unwrap();
    assert_fails(&info(dir.path()), &["0.png", "20000x20000", "limit"]);
}

#[test]
fn path_with_spaces_and_non_utf8_bytes() {
    let dir = tempfile::tempdir().unwrap();
    #[cfg(unix)]
    let name = {
        use std::os::unix::ffi::OsStrExt;
        std::ffi::OsStr::from_bytes(b"my frames \xff\xfe").to_os_string()
    };
    #[cfg(not(unix))]
    let name = std::ffi::OsString::from("my frames");
    let sub = dir.path().join(name);
    std::fs::create_dir(&sub).unwrap();
    write_png(&sub.join("0.png"), 8, 8, 0);
    let out = info(&sub);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A broken frame in it is still named, lossily, without a panic.
    std::fs::write(sub.join("1.png"), b"").unwrap();
    assert_fails(&info(&sub), &["my frames", "1.png"]);
}

#[test]
fn video_is_decoded_through_ffmpeg_with_its_fps() {
    let dir = tempfile::tempdir().unwrap();
    let video = make_video(dir.path(), "walk.mp4", 12);
    let seq = io::open(&video, &InputConfig::default()).unwrap();
    assert_eq!(
        (seq.info.width, seq.info.height, seq.info.frames),
        (64, 48, 12)
    );
    assert!((seq.info.fps - 30.0).abs() < 1e-9);
    // Frames keep their order: the brightness ramp rises by 10 per frame (lossy codec: loose tolerance).
    let mean = |k: usize| {
        seq.gray[k]
            .as_slice()
            .iter()
            .map(|&v| f64::from(v))
            .sum::<f64>()
            / 3072.0
    };
    assert!(mean(11) - mean(0) > 80.0, "{} {}", mean(0), mean(11));
    let over = io::open(
        &video,
        &InputConfig {
            fps: Some(25.0),
            keep_colour: true,
        },
    )
    .unwrap();
    assert_eq!(over.info.fps, 25.0);
    assert_eq!(over.colour.unwrap().len(), 12);
}

#[test]
fn video_ffmpeg_cannot_open() {
    have_ffmpeg();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken.mp4");
    std::fs::write(&p, b"this is not a video at all").unwrap();
    assert_fails(&info(&p), &["broken.mp4", "ffmpeg cannot read this video"]);
}

#[test]
fn missing_ffmpeg_says_how_to_install_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("clip.mp4");
    std::fs::write(&p, b"x").unwrap();
    let out = gaitcap()
        .args(["info".as_ref(), p.as_os_str()])
        .env("PATH", dir.path())
        .output()
        .unwrap();
    assert_fails(
        &out,
        &["clip.mp4", "ffprobe", "not found", "apt-get install ffmpeg"],
    );
}

#[test]
fn bad_fps_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("0.png"), 8, 8, 0);
    let out = run(&[
        "info".as_ref(),
        "--fps".as_ref(),
        "0".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_fails(&out, &["invalid frame rate 0"]);
}
