//! The capture file, `capture.json` (format `gaitcap.capture`, version 1): the contract between the extraction
//! stages, the rig and exporters, the scripts and the users. Field for field as `docs/conventions.md` specifies it.
//!
//! The same per-frame records are used by the synthetic walker's ground truth (`truth.json`), which adds
//! `visible` per frame and `heel_strikes` per leg. Readers ignore fields they do not know; a file of a newer
//! major version is refused with a clear error instead of being misread.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::Extras;
use crate::body::Direction;
use crate::body::PerLeg;

/// The `format` string of a capture file.
pub const CAPTURE_FORMAT: &str = "gaitcap.capture";
/// The `format` string of a ground-truth file.
pub const TRUTH_FORMAT: &str = "gaitcap.truth";
/// The version this build writes and the newest it reads.
pub const CAPTURE_VERSION: u32 = 1;

/// A 2-D image point `[x, y]` in pixels (x right, y down, origin top-left).
pub type Px = [f64; 2];

/// The source video or frame folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Source {
    /// Number of frames in the input.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
}

/// The walker as a whole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Subject {
    /// +1 when walking towards +x (left to right on screen), -1 otherwise.
    pub direction: Direction,
    /// Standing height in pixels.
    pub height_px: f64,
    /// Standing height in metres (given by the user, default 1.75 m, or known for synthetic data).
    pub height_m: f64,
    /// Image velocity along x in pixels per frame (signed: its sign is the direction).
    pub velocity_px_per_frame: f64,
    /// Gait period (one stride, heel strike to heel strike of the same foot) in frames.
    pub gait_period_frames: f64,
}

/// The named 2-D joints of one leg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegJoints {
    /// Hip joint centre.
    pub hip: Px,
    /// Knee joint centre.
    pub knee: Px,
    /// Ankle joint centre (malleolus).
    pub ankle: Px,
    /// Back of the heel.
    pub heel: Px,
    /// Tip of the toes (front of the shoe).
    pub toe: Px,
}

impl LegJoints {
    /// The five points for writing, hip to toe (the order of the fields).
    pub fn points_mut(&mut self) -> [&mut Px; 5] {
        [
            &mut self.hip,
            &mut self.knee,
            &mut self.ankle,
            &mut self.heel,
            &mut self.toe,
        ]
    }
}

/// One leg in one frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegRecord {
    /// Thigh angle from the vertical, flexion positive.
    pub hip_deg: f64,
    /// Knee flexion.
    pub knee_deg: f64,
    /// Ankle dorsiflexion (see `docs/conventions.md`).
    pub ankle_deg: f64,
    /// Confidence in [0, 1]: low where the leg is occluded or edge evidence is weak.
    pub confidence: f64,
    /// Joint positions in pixels.
    pub joints_px: LegJoints,
}

/// Both legs. Left and right are the walker's own (see `docs/conventions.md`, "Walking direction and sides").
pub type Legs = PerLeg<LegRecord>;

/// Front and back outline of a leg, hip to ankle.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegContour {
    /// Points along the front of the leg, hip to ankle.
    pub front: Vec<Px>,
    /// Points along the back of the leg, hip to ankle.
    pub back: Vec<Px>,
}

/// The contours of one frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Contours {
    /// Left leg outline.
    pub left_leg: LegContour,
    /// Right leg outline.
    pub right_leg: LegContour,
    /// Upper-body outline (closed polygon).
    pub body: Vec<Px>,
}

/// One frame in which the walker is fully in view.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame index in the input, 0-based.
    pub index: usize,
    /// Pelvis centre (mid-hip) in pixels.
    pub pelvis_px: Px,
    /// Pelvic axial rotation, right hip forward positive.
    pub pelvis_rotation_deg: f64,
    /// Both legs.
    pub legs: Legs,
    /// Leg and body contours.
    pub contours: Contours,
    /// Ground truth only: whether the walker is fully inside the frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible: Option<bool>,
    /// The angles and joints before the low-pass filter (`capture::filter`); absent when unfiltered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw: Option<RawFrame>,
}

/// One leg's angles and joints before the low-pass filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RawLeg {
    /// Thigh angle, degrees.
    pub hip_deg: f64,
    /// Knee flexion, degrees.
    pub knee_deg: f64,
    /// Ankle dorsiflexion, degrees.
    pub ankle_deg: f64,
    /// Joint positions in pixels.
    pub joints_px: LegJoints,
}

/// A frame's filtered quantities as they were before the filter (`per_frame[].raw`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RawFrame {
    /// Pelvis centre, pixels.
    pub pelvis_px: Px,
    /// Pelvic axial rotation, degrees.
    pub pelvis_rotation_deg: f64,
    /// Both legs.
    pub legs: PerLeg<RawLeg>,
}

impl RawFrame {
    /// The current values of `f`.
    pub fn of(f: &FrameRecord) -> Self {
        let leg = |l: &LegRecord| RawLeg {
            hip_deg: l.hip_deg,
            knee_deg: l.knee_deg,
            ankle_deg: l.ankle_deg,
            joints_px: l.joints_px,
        };
        Self {
            pelvis_px: f.pelvis_px,
            pelvis_rotation_deg: f.pelvis_rotation_deg,
            legs: PerLeg {
                left: leg(&f.legs.left),
                right: leg(&f.legs.right),
            },
        }
    }
}

/// Heel-strike frames (real-valued, sub-frame) per leg.
pub type HeelStrikes = PerLeg<Vec<f64>>;

/// A whole capture (or ground truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Capture {
    /// `gaitcap.capture` (or `gaitcap.truth` for ground truth).
    pub format: String,
    /// File version, 1.
    pub version: u32,
    /// The input.
    pub source: Source,
    /// The walker.
    pub subject: Subject,
    /// Per-frame records, ascending `index`; frames not fully in view are absent (truth holds every frame).
    pub per_frame: Vec<FrameRecord>,
    /// Ground truth only: heel strikes per leg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heel_strikes: Option<HeelStrikes>,
    /// What the capture says about itself: gait parameters, warnings, input, generator and more.
    #[serde(default, skip_serializing_if = "Extras::is_empty")]
    pub extras: Extras,
}

/// A capture or truth file that cannot be read.
#[derive(Debug, Error)]
pub enum CaptureFileError {
    /// The file cannot be opened or read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid JSON of the expected shape.
    #[error("{path} is not a valid gaitcap capture file")]
    Json {
        /// The file.
        path: String,
        /// The cause.
        source: serde_json::Error,
    },
    /// The `format` field names another kind of file.
    #[error("{path} has format `{found}`, expected `{CAPTURE_FORMAT}` or `{TRUTH_FORMAT}`")]
    Format {
        /// The file.
        path: String,
        /// What the file says it is.
        found: String,
    },
    /// The file was written by a newer gaitcap.
    #[error("{path} is version {found} of the capture format; this gaitcap reads up to version {CAPTURE_VERSION}\n\nhint: upgrade gaitcap to read it")]
    Version {
        /// The file.
        path: String,
        /// The version in the file.
        found: u32,
    },
}

impl Capture {
    /// Reads and checks a capture or truth file.
    ///
    /// # Errors
    /// If the file cannot be read, is not JSON of this shape, names another format or a newer version.
    pub fn read(path: &Path) -> Result<Self, CaptureFileError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CaptureFileError::Io {
            path: shown.clone(),
            source,
        })?;
        Self::from_json(&text, &shown)
    }

    /// Parses and checks capture JSON; `path` is only used in messages.
    ///
    /// # Errors
    /// As [`Capture::read`].
    pub fn from_json(text: &str, path: &str) -> Result<Self, CaptureFileError> {
        // Check format and version first, so a newer file gets the version message, not a shape error.
        #[derive(Deserialize)]
        struct Head {
            format: Option<String>,
            version: Option<u32>,
        }
        let head: Head = serde_json::from_str(text).map_err(|source| CaptureFileError::Json {
            path: path.to_string(),
            source,
        })?;
        let format = head.format.unwrap_or_default();
        if format != CAPTURE_FORMAT && format != TRUTH_FORMAT {
            return Err(CaptureFileError::Format {
                path: path.to_string(),
                found: format,
            });
        }
        if let Some(v) = head.version.filter(|&v| v > CAPTURE_VERSION) {
            return Err(CaptureFileError::Version {
                path: path.to_string(),
                found: v,
            });
        }
        serde_json::from_str(text).map_err(|source| CaptureFileError::Json {
            path: path.to_string(),
            source,
        })
    }

    /// The record of frame `index`, if present.
    pub fn frame(&self, index: usize) -> Option<&FrameRecord> {
        self.per_frame
            .binary_search_by_key(&index, |f| f.index)
            .ok()
            .map(|i| &self.per_frame[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Capture {
        Capture {
            format: CAPTURE_FORMAT.into(),
            version: 1,
            source: Source {
                frames: 3,
                fps: 25.0,
                width: 64,
                height: 48,
            },
            subject: Subject {
                direction: Direction::LeftToRight,
                height_px: 40.0,
                height_m: 1.75,
                velocity_px_per_frame: 1.5,
                gait_period_frames: 26.0,
            },
            per_frame: vec![FrameRecord {
                index: 1,
                ..Default::default()
            }],
            heel_strikes: None,
            extras: Extras::default(),
        }
    }

    #[test]
    fn round_trips_and_has_the_documented_fields() {
        let c = sample();
        let text = serde_json::to_string(&c).unwrap();
        for key in [
            "\"format\"",
            "\"per_frame\"",
            "\"pelvis_px\"",
            "\"joints_px\"",
            "\"left_leg\"",
            "\"gait_period_frames\"",
        ] {
            assert!(text.contains(key), "{key} missing in {text}");
        }
        assert!(
            !text.contains("visible"),
            "capture frames carry no `visible`"
        );
        assert_eq!(Capture::from_json(&text, "x").unwrap(), c);
        assert!(c.frame(1).is_some() && c.frame(0).is_none());
    }

    #[test]
    fn newer_versions_and_other_formats_are_refused() {
        let mut v: serde_json::Value = serde_json::to_value(sample()).unwrap();
        v["version"] = 2.into();
        let e = Capture::from_json(&v.to_string(), "new.json").unwrap_err();
        assert!(
            matches!(e, CaptureFileError::Version { found: 2, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("new.json"));
        v["format"] = "something.else".into();
        let e = Capture::from_json(&v.to_string(), "x.json").unwrap_err();
        assert!(matches!(e, CaptureFileError::Format { .. }), "{e}");
        let e = Capture::from_json("{not json", "bad.json").unwrap_err();
        assert!(e.to_string().starts_with("bad.json is not a valid"), "{e}");
    }
}
