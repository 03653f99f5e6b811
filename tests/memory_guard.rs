//! Memory guard: a fixed small 4K clip of the synthetic walker, made at test time, is captured (working
//! resolution and all, as `gaitcap capture` does) in a fresh process by `gaitcap bench --peak-of`, and its peak
//! resident memory must stay under the peak measured when this guard was written plus 20 %. Held at full
//! resolution the clip's gray frames alone would be 500 MB.

mod common;

use std::process::Command;

use common::gaitcap;

/// Peak memory of the clip's capture when the guard was written (2026-12-25, 98.2-98.8 MB over two runs).
const MEASURED_PEAK_MB: f64 = 99.0;

#[test]
fn a_4k_clip_captures_under_its_measured_peak() {
    let tmp = std::env::temp_dir().join(format!("gaitcap-memory-guard-{}", std::process::id()));
    let synth = tmp.join("synth");
    // The synthetic walker at 960x540, enlarged 4x by ffmpeg to 3840x2160 (a 1200 px walker): rendering
    // at 4K directly costs 16 times the time for the same clip.
    let st = gaitcap()
        .args([
            "synth", "--size", "960x540", "--frames", "60", "--fps", "30",
        ])
        .arg("--output")
        .arg(&synth)
        .arg("--force")
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let clip = tmp.join("clip4k.mp4");
    let st = Command::new("ffmpeg")
        .args(["-nostdin", "-v", "error", "-y", "-framerate", "30", "-i"])
        .arg(synth.join("frames/%06d.png"))
        .args(["-vf", "scale=3840:2160:flags=lanczos", "-c:v", "libx264"])
        .args(["-preset", "ultrafast", "-crf", "20", "-pix_fmt", "yuv420p"])
        .arg(&clip)
        .output()
        .expect("this test needs the ffmpeg executable: `apt-get install ffmpeg`");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let out = gaitcap()
        .arg("bench")
        .arg("--peak-of")
        .arg(&clip)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&tmp);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let peak: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
    let limit = MEASURED_PEAK_MB * 1.2;
    assert!(
        peak > 10.0 && peak < limit,
        "peak memory {peak:.1} MB, limit {limit:.1} MB"
    );
}
