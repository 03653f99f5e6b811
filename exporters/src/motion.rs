//! Animation samples over a [`Skeleton`](crate::Skeleton): root translation and local joint
//! rotations per frame, with the source video frame index of each, plus confidence and gait
//! events.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::skeleton::UNIT_TOLERANCE;

/// The kind of a [`GaitEvent`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaitEventKind {
    /// Initial contact of the heel with the ground.
    HeelStrike,
    /// The toe leaves the ground.
    ToeOff,
}

/// The walker's side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The walker's left.
    Left,
    /// The walker's right.
    Right,
}

/// A gait event at a source video frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct GaitEvent {
    /// What happened.
    pub kind: GaitEventKind,
    /// Which foot.
    pub side: Side,
    /// Source video frame index (same numbering as [`Motion::frame_indices`]).
    pub frame_index: u32,
}

/// Per-frame animation of a skeleton.
///
/// Frame-major arrays: `rotations[f * joints + j]` is joint `j` at motion frame `f`. Motion
/// frame `f` shows source video frame `frame_indices[f]`, at time `frame_indices[f] / fps`
/// seconds. Rotations are **full local rotations** (rest rotation folded in); see the
/// forward-kinematics convention in [`crate::skeleton`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// Frames per second of the source video (> 0).
    pub fps: f64,
    /// Source video frame index of each motion frame, strictly increasing. Gaps are allowed
    /// (frames left out of the capture); see [`Motion::is_contiguous`].
    pub frame_indices: Vec<u32>,
    /// Translation added to the root joint's offset, per frame, in metres.
    pub root_translation_m: Vec<Vec3>,
    /// Local rotation of every joint, frames × joints, frame-major, unit quaternions.
    pub rotations: Vec<Quat>,
    /// Optional confidence in [0, 1], frames × joints, frame-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<Vec<f32>>,
    /// Gait events, in any order.
    #[serde(default)]
    pub events: Vec<GaitEvent>,
    /// Free metadata written into every format's metadata (e.g. `{"arms": "synthesised"}`).
    #[serde(default)]
    pub extras: serde_json::Value,
}

impl Default for Motion {
    /// An empty motion at 25 fps.
    fn default() -> Self {
        Motion {
            fps: 25.0,
            frame_indices: Vec::new(),
            root_translation_m: Vec::new(),
            rotations: Vec::new(),
            confidence: None,
            events: Vec::new(),
            extras: serde_json::Value::Null,
        }
    }
}

/// Why a [`Motion`] is inconsistent.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MotionError {
    /// `fps` is not a positive finite number.
    #[error("fps must be a positive finite number, got {0}")]
    BadFps(f64),
    /// An array has the wrong length.
    #[error("`{field}` has {actual} values, expected {expected} ({frames} frames × {per_frame} per frame)")]
    Length {
        /// The field.
        field: &'static str,
        /// Expected number of values.
        expected: usize,
        /// Actual number of values.
        actual: usize,
        /// Number of frames (from `frame_indices`).
        frames: usize,
        /// Values per frame.
        per_frame: usize,
    },
    /// Frame indices are not strictly increasing.
    #[error("frame indices must be strictly increasing, but motion frame {position} has index {index} after {previous}")]
    NotIncreasing {
        /// Position in `frame_indices`.
        position: usize,
        /// The index there.
        index: u32,
        /// The index before it.
        previous: u32,
    },
    /// A NaN or infinite value.
    #[error("`{field}` has a non-finite value at motion frame {frame}{}", joint.map(|j| format!(", joint {j}")).unwrap_or_default())]
    NonFinite {
        /// The field.
        field: &'static str,
        /// Motion frame.
        frame: usize,
        /// Joint, where the field is per joint.
        joint: Option<usize>,
    },
    /// A rotation that is not a unit quaternion.
    #[error("rotation of joint {joint} at motion frame {frame} has length {length}, expected a unit quaternion")]
    NotNormalised {
        /// Motion frame.
        frame: usize,
        /// Joint.
        joint: usize,
        /// Its length.
        length: f32,
    },
    /// A confidence outside [0, 1].
    #[error("confidence of joint {joint} at motion frame {frame} is {value}, expected a value in [0, 1]")]
    Confidence {
        /// Motion frame.
        frame: usize,
        /// Joint.
        joint: usize,
        /// The value.
        value: f32,
    },
}

impl Motion {
    /// A single frame at rest (`rotations = rest rotations`, zero root translation) at source
    /// frame `frame_index`.
    pub fn rest(skeleton: &crate::Skeleton, fps: f64, frame_index: u32) -> Self {
        Motion {
            fps,
            frame_indices: vec![frame_index],
            root_translation_m: vec![Vec3::ZERO],
            rotations: skeleton.joints().iter().map(|j| j.rest_rotation).collect(),
            ..Motion::default()
        }
    }

    /// Number of motion frames.
    pub fn frame_count(&self) -> usize {
        self.frame_indices.len()
    }

    /// Joints per frame implied by the rotations (0 for an empty motion).
    pub fn joint_count(&self) -> usize {
        self.rotations
            .len()
            .checked_div(self.frame_count())
            .unwrap_or(0)
    }

    /// The local rotations of every joint at motion frame `frame`.
    ///
    /// # Panics
    /// If `frame >= self.frame_count()`.
    pub fn frame_rotations(&self, frame: usize) -> &[Quat] {
        let n = self.joint_count();
        &self.rotations[frame * n..(frame + 1) * n]
    }

    /// The confidences of every joint at motion frame `frame`, if any.
    ///
    /// # Panics
    /// If `frame >= self.frame_count()`.
    pub fn frame_confidence(&self, frame: usize) -> Option<&[f32]> {
        let n = self.joint_count();
        self.confidence
            .as_deref()
            .map(|c| &c[frame * n..(frame + 1) * n])
    }

    /// Time of motion frame `frame` in seconds: `frame_indices[frame] / fps`.
    ///
    /// # Panics
    /// If `frame >= self.frame_count()`.
    pub fn time_s(&self, frame: usize) -> f64 {
        f64::from(self.frame_indices[frame]) / self.fps
    }

    /// Checks the motion against a skeleton of `joints` joints: fps, array lengths, strictly
    /// increasing frame indices, finite values, unit quaternions (within 1e-3) and
    /// confidences in [0, 1]. An empty motion (no frames) is valid.
    ///
    /// # Errors
    /// The first [`MotionError`] found.
    pub fn validate(&self, joints: usize) -> Result<(), MotionError> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(MotionError::BadFps(self.fps));
        }
        let frames = self.frame_count();
        let check_len = |field, actual: usize, per_frame: usize| {
            if actual == frames * per_frame {
                Ok(())
            } else {
                Err(MotionError::Length {
                    field,
                    expected: frames * per_frame,
                    actual,
                    frames,
                    per_frame,
                })
            }
        };
        check_len("root_translation_m", self.root_translation_m.len(), 1)?;
        check_len("rotations", self.rotations.len(), joints)?;
        if let Some(c) = &self.confidence {
            check_len("confidence", c.len(), joints)?;
        }
        for (position, pair) in self.frame_indices.windows(2).enumerate() {
            if pair[1] <= pair[0] {
                return Err(MotionError::NotIncreasing {
                    position: position + 1,
                    index: pair[1],
                    previous: pair[0],
                });
            }
        }
        for (frame, t) in self.root_translation_m.iter().enumerate() {
            if !t.is_finite() {
                return Err(MotionError::NonFinite {
                    field: "root_translation_m",
                    frame,
                    joint: None,
                });
            }
        }
        for (k, q) in self.rotations.iter().enumerate() {
            let (frame, joint) = (k / joints, k % joints);
            if !q.is_finite() {
                return Err(MotionError::NonFinite {
                    field: "rotations",
                    frame,
                    joint: Some(joint),
                });
            }
            let length = q.length();
            if (length - 1.0).abs() > UNIT_TOLERANCE {
                return Err(MotionError::NotNormalised {
                    frame,
                    joint,
                    length,
                });
            }
        }
        if let Some(c) = &self.confidence {
            for (k, &value) in c.iter().enumerate() {
                if !(0.0..=1.0).contains(&value) {
                    return Err(MotionError::Confidence {
                        frame: k / joints,
                        joint: k % joints,
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// `true` when consecutive frame indices differ by exactly 1 (always for 0 or 1 frames).
    pub fn is_contiguous(&self) -> bool {
        self.first_gap().is_none()
    }

    /// The first gap as `(motion frame before it, its index, the next index)`.
    pub(crate) fn first_gap(&self) -> Option<(usize, u32, u32)> {
        self.frame_indices
            .windows(2)
            .position(|p| p[1] != p[0] + 1)
            .map(|k| (k, self.frame_indices[k], self.frame_indices[k + 1]))
    }

    /// The same motion on every source frame from the first to the last: frames missing inside
    /// gaps are filled by linear interpolation of the root translation and slerp of the
    /// rotations, and get confidence 0 (original frames keep theirs, or 1 where the motion had
    /// no confidence). Events and extras are kept.
    ///
    /// Expects a motion that passes [`Motion::validate`].
    pub fn to_contiguous(&self) -> Motion {
        if self.is_contiguous() {
            return self.clone();
        }
        let n = self.joint_count();
        let mut out = Motion {
            fps: self.fps,
            events: self.events.clone(),
            extras: self.extras.clone(),
            ..Motion::default()
        };
        let mut confidence = Vec::new();
        for f in 0..self.frame_count() {
            let index = self.frame_indices[f];
            out.frame_indices.push(index);
            out.root_translation_m.push(self.root_translation_m[f]);
            out.rotations.extend_from_slice(self.frame_rotations(f));
            match self.frame_confidence(f) {
                Some(c) => confidence.extend_from_slice(c),
                None => confidence.extend(std::iter::repeat_n(1.0, n)),
            }
            let Some(&next) = self.frame_indices.get(f + 1) else {
                break;
            };
            let span = (next - index) as f32;
            for missing in index + 1..next {
                let t = (missing - index) as f32 / span;
                out.frame_indices.push(missing);
                out.root_translation_m
                    .push(self.root_translation_m[f].lerp(self.root_translation_m[f + 1], t));
                let (a, b) = (self.frame_rotations(f), self.frame_rotations(f + 1));
                out.rotations
                    .extend(a.iter().zip(b).map(|(qa, qb)| qa.slerp(*qb, t).normalize()));
                confidence.extend(std::iter::repeat_n(0.0, n));
            }
        }
        out.confidence = Some(confidence);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_joint(indices: Vec<u32>) -> Motion {
        let frames = indices.len();
        Motion {
            fps: 25.0,
            root_translation_m: (0..frames).map(|f| Vec3::new(f as f32, 0.0, 0.0)).collect(),
            rotations: (0..frames)
                .flat_map(|f| [Quat::IDENTITY, Quat::from_rotation_z(0.5 * f as f32)])
                .collect(),
            frame_indices: indices,
            ..Motion::default()
        }
    }

    #[test]
    fn validate_catches_errors() {
        assert_eq!(two_joint(vec![3, 4, 9]).validate(2), Ok(()));
        assert!(matches!(
            two_joint(vec![3, 4]).validate(3),
            Err(MotionError::Length {
                field: "rotations",
                ..
            })
        ));
        let err = two_joint(vec![3, 3]).validate(2).unwrap_err();
        assert_eq!(
            err,
            MotionError::NotIncreasing {
                position: 1,
                index: 3,
                previous: 3
            }
        );
        let mut m = two_joint(vec![0, 1]);
        m.fps = 0.0;
        assert_eq!(m.validate(2), Err(MotionError::BadFps(0.0)));
        let mut m = two_joint(vec![0, 1]);
        m.rotations[3] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.5);
        assert!(matches!(
            m.validate(2),
            Err(MotionError::NotNormalised {
                frame: 1,
                joint: 1,
                ..
            })
        ));
        let mut m = two_joint(vec![0, 1]);
        m.root_translation_m[1].y = f32::INFINITY;
        assert!(m
            .validate(2)
            .unwrap_err()
            .to_string()
            .contains("non-finite"));
        let mut m = two_joint(vec![0, 1]);
        m.confidence = Some(vec![0.5, 1.0, 0.0, 1.5]);
        assert!(matches!(
            m.validate(2),
            Err(MotionError::Confidence {
                frame: 1,
                joint: 1,
                ..
            })
        ));
        assert_eq!(Motion::default().validate(5), Ok(()));
    }

    #[test]
    fn contiguous_fill() {
        let m = two_joint(vec![10, 11, 14]);
        assert!(!m.is_contiguous());
        assert_eq!(m.first_gap(), Some((1, 11, 14)));
        let c = m.to_contiguous();
        assert!(c.is_contiguous());
        c.validate(2).unwrap();
        assert_eq!(c.frame_indices, vec![10, 11, 12, 13, 14]);
        assert_eq!(
            c.confidence.as_deref().unwrap(),
            &[1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
        );
        // Frame 12 is a third of the way from frame 11 (x = 1, 0.5 rad) to frame 14 (x = 2, 1 rad).
        assert!((c.root_translation_m[2].x - (1.0 + 1.0 / 3.0)).abs() < 1e-6);
        let expected = Quat::from_rotation_z(0.5 + 0.5 / 3.0);
        assert!(c.frame_rotations(2)[1].dot(expected).abs() > 1.0 - 1e-6);
        assert_eq!(c.frame_rotations(4), m.frame_rotations(2));
        assert_eq!(two_joint(vec![4, 5]).to_contiguous(), two_joint(vec![4, 5]));
    }

    #[test]
    fn times_and_serde() {
        let mut m = two_joint(vec![5, 7]);
        m.events.push(GaitEvent {
            kind: GaitEventKind::HeelStrike,
            side: Side::Left,
            frame_index: 7,
        });
        m.extras = serde_json::json!({"arms": "synthesised"});
        assert_eq!(m.time_s(1), 7.0 / 25.0);
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"heel_strike\""));
        let back: Motion = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
    }
}
