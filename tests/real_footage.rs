//! The real side-view walk in `samples/real/sports2d_outdoor_park/demo.mp4` (Sports2D demo clip,
//! BSD-3-Clause; 1768x994, 30 fps, outdoor, backlit, a second person jumping on a box nearby, the walker
//! entering from behind a tree). There is no ground truth: the test checks that the capture stays on the
//! walker and not on the jumping man, covers the frames where she is clear of the tree, walks right to left,
//! and gives a human gait period. The clip's licence and source are beside it in the samples folder.

mod common;

use std::path::PathBuf;

use common::gaitcap;
use gaitcap::body::Direction;
use gaitcap::capture::Capture;

fn clip() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples/real/sports2d_outdoor_park/demo.mp4")
}

#[test]
fn stays_on_the_walker_in_real_outdoor_footage() {
    let video = clip();
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("real");
    let run = gaitcap()
        .args([
            "capture",
            "--quiet",
            "--format",
            "none",
            "--height-m",
            "1.65",
        ])
        .arg(&video)
        .arg("-o")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let c = Capture::read(&dir.join("capture.json")).unwrap();
    assert_eq!(
        c.subject.direction,
        Direction::RightToLeft,
        "she walks right to left"
    );
    let first = c.per_frame.first().unwrap().index;
    let last = c.per_frame.last().unwrap().index;
    // SOURCE.md: full body clear of the tree from about frame 60 to 195.
    assert!(first <= 65 && last >= 180, "captured {first}..={last}");
    let period_s = c.subject.gait_period_frames / c.source.fps;
    assert!(
        (0.9..=1.6).contains(&period_s),
        "gait period {period_s:.2} s"
    );
    // The walker is on the grass in the lower half of the frame; the jumping man stands on the box above.
    for f in &c.per_frame {
        assert!(
            f.pelvis_px[1] > 0.5 * f64::from(c.source.height),
            "frame {}: pelvis {:?}",
            f.index,
            f.pelvis_px
        );
    }
    // She moves steadily leftwards.
    let xs: Vec<f64> = c.per_frame.iter().map(|f| f.pelvis_px[0]).collect();
    assert!(
        xs.windows(10).all(|w| w[9] < w[0]),
        "pelvis x does not decrease steadily"
    );
}
