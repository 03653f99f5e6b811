//! Working resolution: a large input is captured cropped and reduced to its walker's working height, and the
//! capture comes back in source pixels. A 3x nearest-neighbour enlargement of a sample reduces back to exactly
//! the sample's pixels (cropped), so its capture must be the sample's capture mapped 3x up.

use std::path::Path;

use gaitcap::capture::Capture;
use gaitcap::{capture, CaptureOptions};

const FACTOR: u32 = 3;

/// Writes every frame of `src` enlarged `FACTOR` times, each pixel a `FACTOR` x `FACTOR` block, as PNG.
fn enlarge(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for entry in gaitcap::io::list_frames(src).unwrap() {
        let img = image::open(&entry).unwrap().to_luma8();
        let big = image::imageops::resize(
            &img,
            img.width() * FACTOR,
            img.height() * FACTOR,
            image::imageops::FilterType::Nearest,
        );
        let name = entry.file_stem().unwrap().to_string_lossy().to_string();
        big.save(dst.join(format!("{name}.png"))).unwrap();
    }
}

fn options(target_height_px: f64) -> CaptureOptions {
    let mut o = CaptureOptions::default();
    o.settings.height_m = 1.8;
    o.settings.working.target_height_px = target_height_px;
    o
}

#[test]
fn an_enlarged_sample_captures_as_the_sample_in_source_pixels() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("samples/synth-plain/frames");
    let tmp = std::env::temp_dir().join(format!("gaitcap-working-{}", std::process::id()));
    let big = tmp.join("frames");
    enlarge(&src, &big);
    // The sample's walker is about 210 px, 630 px enlarged: a 180 px target reduces it by exactly 3.
    let native: Capture = capture(&src, &options(180.0)).unwrap();
    let large: Capture = capture(&big, &options(180.0)).unwrap();
    let _ = std::fs::remove_dir_all(&tmp);
    assert_eq!(
        (large.source.width, large.source.height),
        (native.source.width * FACTOR, native.source.height * FACTOR)
    );
    let k = f64::from(FACTOR);
    let ratio = large.subject.height_px / native.subject.height_px;
    assert!((ratio - k).abs() < 0.03 * k, "height ratio {ratio}");
    let mut angle_err = Vec::new();
    let mut joint_err = Vec::new();
    for a in &native.per_frame {
        let Some(b) = large.per_frame.iter().find(|b| b.index == a.index) else {
            continue;
        };
        for (la, lb) in [(&a.legs.left, &b.legs.left), (&a.legs.right, &b.legs.right)] {
            angle_err.extend([
                la.hip_deg - lb.hip_deg,
                la.knee_deg - lb.knee_deg,
                la.ankle_deg - lb.ankle_deg,
            ]);
            for (pa, pb) in [
                (la.joints_px.hip, lb.joints_px.hip),
                (la.joints_px.knee, lb.joints_px.knee),
                (la.joints_px.ankle, lb.joints_px.ankle),
            ] {
                // A native pixel centre x is the enlarged block centre k x + (k - 1) / 2.
                let want = [k * pa[0] + (k - 1.0) / 2.0, k * pa[1] + (k - 1.0) / 2.0];
                joint_err.push(((pb[0] - want[0]).powi(2) + (pb[1] - want[1]).powi(2)).sqrt() / k);
            }
        }
    }
    assert!(
        angle_err.len() > 6 * 40,
        "frames in common: {}",
        angle_err.len() / 6
    );
    let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt();
    let (angles, joints) = (rms(&angle_err), rms(&joint_err));
    eprintln!("angle rms {angles:.3} deg, joint rms {joints:.3} native px");
    assert!(angles < 1.0, "angles differ by {angles:.2} deg rms");
    assert!(joints < 1.0, "joints differ by {joints:.2} native px rms");
}
