//! Overlays: a capture drawn on its source frames (leg contours, skeleton, joint angles, a legend), as PNG
//! frames or an mp4 through ffmpeg, so a user can see whether the capture follows the walker.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use glam::DVec2;
use thiserror::Error;

use super::draw::{disc, line, polyline, text, Rgb};
use crate::body::Direction;
use crate::capture::{Capture, FrameRecord, LegRecord, Px};
use crate::io::plane::Plane;

/// Left leg colour (blue).
pub const LEFT: Rgb = [40, 120, 255];
/// Right leg colour (red).
pub const RIGHT: Rgb = [235, 50, 60];
/// Body outline colour (green).
pub const BODY: Rgb = [40, 200, 90];
/// Skeleton colour (yellow).
pub const BONES: Rgb = [255, 220, 40];

fn v(p: Px) -> DVec2 {
    DVec2::new(p[0], p[1])
}

fn draw_leg(img: &mut Plane<Rgb>, leg: &LegRecord, colour: Rgb, scale: f64) {
    let j = &leg.joints_px;
    let w = (2.0 * scale).max(1.5);
    for (a, b) in [
        (j.hip, j.knee),
        (j.knee, j.ankle),
        (j.ankle, j.toe),
        (j.ankle, j.heel),
        (j.heel, j.toe),
    ] {
        line(img, v(a), v(b), w, BONES);
    }
    for p in [j.hip, j.knee, j.ankle, j.heel, j.toe] {
        disc(img, v(p), 2.2 * scale, colour);
    }
}

/// Draws frame `rec` of `capture` over `frame` (RGB, modified in place).
pub fn draw_frame(frame: &mut Plane<Rgb>, capture: &Capture, rec: &FrameRecord) {
    // Line widths and text grow with the walker: 1 unit per 300 px of height.
    let scale = (capture.subject.height_px / 300.0).clamp(0.6, 4.0);
    let tscale = (scale * 1.5).round().max(1.0) as usize;
    let c = &rec.contours;
    let to = |pts: &[Px]| pts.iter().map(|p| v(*p)).collect::<Vec<_>>();
    polyline(frame, &to(&c.body), true, 1.5 * scale, BODY);
    for (leg, colour) in [(&c.left_leg, LEFT), (&c.right_leg, RIGHT)] {
        polyline(frame, &to(&leg.front), false, 1.5 * scale, colour);
        polyline(frame, &to(&leg.back), false, 1.5 * scale, colour);
    }
    // Far leg first, so the near leg's skeleton is drawn on top, as in the image.
    let near_right = capture.subject.direction == Direction::LeftToRight;
    let (far, near) = if near_right {
        ((&rec.legs.left, LEFT), (&rec.legs.right, RIGHT))
    } else {
        ((&rec.legs.right, RIGHT), (&rec.legs.left, LEFT))
    };
    draw_leg(frame, far.0, far.1, scale);
    draw_leg(frame, near.0, near.1, scale);
    disc(frame, v(rec.pelvis_px), 3.0 * scale, BONES);
    let lh = 10.0 * tscale as f64;
    let mut y = 6.0;
    text(
        frame,
        DVec2::new(6.0, y),
        &format!("frame {}", rec.index),
        tscale,
        [255, 255, 255],
    );
    for (name, leg, colour) in [("L", &rec.legs.left, LEFT), ("R", &rec.legs.right, RIGHT)] {
        y += lh;
        let s = format!(
            "{name} hip {:+5.1} knee {:5.1} ankle {:+5.1} conf {:.2}",
            leg.hip_deg, leg.knee_deg, leg.ankle_deg, leg.confidence
        );
        text(frame, DVec2::new(6.0, y), &s, tscale, colour);
    }
    y += lh;
    text(
        frame,
        DVec2::new(6.0, y),
        &format!("pelvis rot {:+4.1}  (deg)", rec.pelvis_rotation_deg),
        tscale,
        BONES,
    );
}

/// Marks a frame the capture left out (walker not fully in view).
pub fn draw_missing(frame: &mut Plane<Rgb>, index: usize, height_px: f64) {
    let tscale = ((height_px / 300.0) * 1.5).round().clamp(1.0, 6.0) as usize;
    text(
        frame,
        DVec2::new(6.0, 6.0),
        &format!("frame {index}: walker not fully in view, not captured"),
        tscale,
        [255, 255, 255],
    );
}

/// A failed video encode.
#[derive(Debug, Error)]
pub enum VideoError {
    /// ffmpeg is not installed.
    #[error("writing {path} needs the `ffmpeg` executable, which was not found\n\nhint: install it with `sudo apt-get install ffmpeg`, or write PNG frames only (leave out --video)")]
    Missing {
        /// The video.
        path: String,
    },
    /// ffmpeg failed.
    #[error("ffmpeg could not write {path}: {reason}")]
    Encode {
        /// The video.
        path: String,
        /// What happened.
        reason: String,
    },
}

/// Encodes RGB frames to an H.264 mp4 through ffmpeg (`yuv420p`, so any player shows it).
pub struct VideoWriter {
    child: std::process::Child,
    path: String,
}

impl VideoWriter {
    /// Starts ffmpeg writing `path` at `fps` for `width` x `height` frames.
    ///
    /// # Errors
    /// If ffmpeg is missing or cannot start.
    pub fn start(path: &Path, width: usize, height: usize, fps: f64) -> Result<Self, VideoError> {
        let shown = path.display().to_string();
        let child = Command::new("ffmpeg")
            .args([
                "-nostdin", "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s",
            ])
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args([
                "-i",
                "-",
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                "-f",
                "mp4",
            ])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    VideoError::Missing {
                        path: shown.clone(),
                    }
                } else {
                    VideoError::Encode {
                        path: shown.clone(),
                        reason: e.to_string(),
                    }
                }
            })?;
        Ok(Self { child, path: shown })
    }

    /// Sends one frame.
    ///
    /// # Errors
    /// If ffmpeg has stopped.
    pub fn push(&mut self, frame: &Plane<Rgb>) -> Result<(), VideoError> {
        let bytes: Vec<u8> = frame.as_slice().iter().flatten().copied().collect();
        let stdin = self
            .child
            .stdin
            .as_mut()
            .ok_or_else(|| VideoError::Encode {
                path: self.path.clone(),
                reason: "ffmpeg closed its input".into(),
            })?;
        stdin.write_all(&bytes).map_err(|e| VideoError::Encode {
            path: self.path.clone(),
            reason: e.to_string(),
        })
    }

    /// Closes the stream and waits for ffmpeg.
    ///
    /// # Errors
    /// If ffmpeg reports an error.
    pub fn finish(mut self) -> Result<(), VideoError> {
        drop(self.child.stdin.take());
        let out = self
            .child
            .wait_with_output()
            .map_err(|e| VideoError::Encode {
                path: self.path.clone(),
                reason: e.to_string(),
            })?;
        if !out.status.success() {
            return Err(VideoError::Encode {
                path: self.path,
                reason: String::from_utf8_lossy(&out.stderr).trim().to_string(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::fixture::normative_capture;

    #[test]
    fn overlay_draws_the_skeleton_where_the_joints_are() {
        let cap = normative_capture(Direction::LeftToRight, 3, &[]);
        let rec = &cap.per_frame[1];
        let mut img = Plane::filled(720, 576, [0u8; 3]);
        draw_frame(&mut img, &cap, rec);
        let k = rec.legs.right.joints_px.knee;
        let px = img.row(k[1].round() as usize)[k[0].round() as usize];
        assert_eq!(px, RIGHT, "near (right) knee marked");
        let lit = img.as_slice().iter().filter(|p| **p != [0, 0, 0]).count();
        assert!(lit > 2000, "{lit}");
    }
}
