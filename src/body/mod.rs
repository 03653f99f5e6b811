//! The walker's body: anthropometric proportions (fractions of stature H, here), the joint-angle definitions
//! ([`angles`]), the 2-D leg geometry shared by the model, contours, capture, rig and synth ([`body2d`]), and the
//! walking direction and legs ([`side`]).
//!
//!
//! Source: Winter DA, *Biomechanics and Motor Control of Human Movement* (4th ed., 2009), Fig. 4.1, after
//! Drillis & Contini (1966); copied in `src/model/data/anthropometry.csv` with provenance. The sagittal leg depths
//! (widths seen from the side) are not in Drillis & Contini: they are approximate adult values, which is why the
//! method re-estimates leg widths by Hough (Eq. 4 of the paper).

pub mod angles;
pub mod body2d;
pub mod side;

pub use side::{Direction, Leg, PerLeg};

use serde::{Deserialize, Serialize};

/// Heights above the floor and segment lengths, as fractions of stature.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Proportions {
    /// Hip joint (greater trochanter) height: 0.530 H.
    pub hip_height: f64,
    /// Knee height: 0.285 H.
    pub knee_height: f64,
    /// Ankle height: 0.039 H.
    pub ankle_height: f64,
    /// Shoulder height: 0.818 H.
    pub shoulder_height: f64,
    /// Chin height: 0.870 H.
    pub chin_height: f64,
    /// Head height, vertex to chin: 0.130 H.
    pub head_height: f64,
    /// Foot length: 0.152 H.
    pub foot_length: f64,
    /// Hip width (frontal): 0.191 H.
    pub hip_width: f64,
    /// Shoulder width (frontal): 0.259 H.
    pub shoulder_width: f64,
    /// Chest width (frontal): 0.174 H; used as the sagittal torso depth of the shape template.
    pub chest_width: f64,
    /// Upper arm: 0.186 H.
    pub upper_arm: f64,
    /// Forearm: 0.146 H.
    pub forearm: f64,
    /// Hand: 0.108 H.
    pub hand: f64,
    /// Sagittal thigh depth just below the buttocks, about 0.105 H (recalled adult value).
    pub thigh_depth: f64,
    /// Sagittal knee depth, about 0.060 H (recalled adult value).
    pub knee_depth: f64,
    /// Sagittal calf depth, about 0.068 H (recalled adult value).
    pub calf_depth: f64,
    /// Sagittal depth just above the ankle, about 0.040 H (recalled adult value).
    pub ankle_depth: f64,
    /// How far the hip joint centres lie behind the centre of the trunk's outline in a side view, in the
    /// walking direction: 0.015 H. A walker's trunk leans forward of the hips (some 5 deg, plus the head
    /// carried forward), so the trunk that global motion tracks is centred ahead of the hip joints. Measured
    /// on the tuning half of the realistic set (mocap joint centres against the tracked pelvis): 1.0-3.0 %
    /// H, median 1.8 % H; the synthetic walker's trunk is upright (0).
    pub hip_behind_trunk: f64,
}

impl Default for Proportions {
    fn default() -> Self {
        WINTER
    }
}

/// Winter's proportions (Fig. 4.1), the values in `src/model/data/anthropometry.csv`.
pub const WINTER: Proportions = Proportions {
    hip_height: 0.530,
    knee_height: 0.285,
    ankle_height: 0.039,
    shoulder_height: 0.818,
    chin_height: 0.870,
    head_height: 0.130,
    foot_length: 0.152,
    hip_width: 0.191,
    shoulder_width: 0.259,
    chest_width: 0.174,
    upper_arm: 0.186,
    forearm: 0.146,
    hand: 0.108,
    thigh_depth: 0.105,
    knee_depth: 0.060,
    calf_depth: 0.068,
    ankle_depth: 0.040,
    hip_behind_trunk: 0.015,
};

impl Proportions {
    /// Thigh length, hip to knee: 0.245 H.
    pub fn thigh(&self) -> f64 {
        self.hip_height - self.knee_height
    }

    /// Shank length, knee to ankle: 0.246 H.
    pub fn shank(&self) -> f64 {
        self.knee_height - self.ankle_height
    }

    /// Distance between the two hip joint centres: the hip breadth less one thigh depth, since each joint
    /// centre sits about half a thigh depth inside the skin (0.191 H - 0.105 H = 0.086 H, 15 cm at 1.75 m).
    pub fn hip_joint_separation(&self) -> f64 {
        self.hip_width - self.thigh_depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_lengths_match_winter() {
        assert!((WINTER.thigh() - 0.245).abs() < 1e-12);
        assert!((WINTER.shank() - 0.246).abs() < 1e-12);
    }
}
