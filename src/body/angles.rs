//! Sagittal joint angles from 2-D joint positions, exactly as `docs/conventions.md` defines them.
//!
//! Image coordinates have x to the right and y downwards. Angles are measured in the walker's own sagittal
//! frame, where "forward" is the walking direction: for a right-to-left walker (`direction = -1`) x is mirrored.
//! These formulas are the single definition used by the synthetic walker's truth, the gait model, the
//! contour re-estimation and the evaluation, so that every stage measures the same thing.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::body::Direction;

/// Hip, knee and ankle angles of one leg, in degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegAngles {
    /// Thigh angle from the downward vertical, flexion (knee forward of hip) positive.
    pub hip_deg: f64,
    /// Thigh angle minus shank angle: flexion positive, 0 = straight.
    pub knee_deg: f64,
    /// Dorsiflexion: angle between ankle->toe and the forward perpendicular to the shank, toes up positive.
    pub ankle_deg: f64,
}

/// Angle in degrees of the segment `from -> to` from the downward vertical, positive when `to` is forward of
/// `from` (`direction` = +1 when forward is +x, -1 when forward is -x).
pub fn segment_angle_deg(from: DVec2, to: DVec2, direction: Direction) -> f64 {
    let d = to - from;
    let forward = direction.sign() * d.x;
    forward.atan2(d.y).to_degrees()
}

/// Elevation in degrees of `from -> to` above the forward horizontal (image y points down, so up is -y).
fn elevation_deg(from: DVec2, to: DVec2, direction: Direction) -> f64 {
    let d = to - from;
    let forward = direction.sign() * d.x;
    (-d.y).atan2(forward).to_degrees()
}

/// Wraps an angle in degrees to [-180, 180).
pub fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// The three sagittal angles of a leg from its hip, knee, ankle and toe-tip image positions.
pub fn leg_angles(
    hip: DVec2,
    knee: DVec2,
    ankle: DVec2,
    toe: DVec2,
    direction: Direction,
) -> LegAngles {
    let thigh = segment_angle_deg(hip, knee, direction);
    let shank = segment_angle_deg(knee, ankle, direction);
    // The forward perpendicular to the shank is the shank's downward direction turned 90 degrees forward-up,
    // so its elevation equals the shank angle; dorsiflexion is the foot's elevation above it.
    let ankle_deg = wrap_deg(elevation_deg(ankle, toe, direction) - shank);
    LegAngles {
        hip_deg: thigh,
        knee_deg: wrap_deg(thigh - shank),
        ankle_deg,
    }
}

/// Unit vector (image coordinates) of a segment whose angle from the downward vertical is `angle_deg`,
/// positive forward: the inverse of [`segment_angle_deg`].
pub fn segment_direction(angle_deg: f64, direction: Direction) -> DVec2 {
    let a = angle_deg.to_radians();
    DVec2::new(direction.sign() * a.sin(), a.cos())
}

/// Unit vector (image coordinates) of the foot (ankle -> toe tip) for a shank angle and a dorsiflexion angle,
/// the inverse of the ankle formula in [`leg_angles`].
pub fn foot_direction(shank_deg: f64, ankle_deg: f64, direction: Direction) -> DVec2 {
    let elevation = (shank_deg + ankle_deg).to_radians();
    DVec2::new(direction.sign() * elevation.cos(), -elevation.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(thigh: f64, knee: f64, ankle: f64, dir: Direction) -> (DVec2, DVec2, DVec2, DVec2) {
        let hip = DVec2::new(100.0, 50.0);
        let k = hip + 40.0 * segment_direction(thigh, dir);
        let a = k + 40.0 * segment_direction(thigh - knee, dir);
        let t = a + 20.0 * foot_direction(thigh - knee, ankle, dir);
        (hip, k, a, t)
    }

    #[test]
    fn standing_straight_is_zero() {
        let (h, k, a, t) = build(0.0, 0.0, 0.0, Direction::LeftToRight);
        let g = leg_angles(h, k, a, t, Direction::LeftToRight);
        assert!(g.hip_deg.abs() < 1e-9 && g.knee_deg.abs() < 1e-9 && g.ankle_deg.abs() < 1e-9);
        // Foot points forward (+x) when the shank is vertical and the ankle is at 0.
        assert!(t.x > a.x && (t.y - a.y).abs() < 1e-9);
    }

    #[test]
    fn angles_invert_their_construction_both_directions() {
        for dir in [Direction::LeftToRight, Direction::RightToLeft] {
            for &(th, kn, an) in &[(20.0, 5.0, -3.0), (-15.0, 40.0, 12.0), (25.0, 60.0, -20.0)] {
                let (h, k, a, t) = build(th, kn, an, dir);
                let g = leg_angles(h, k, a, t, dir);
                assert!((g.hip_deg - th).abs() < 1e-9, "{dir} {g:?}");
                assert!((g.knee_deg - kn).abs() < 1e-9, "{dir} {g:?}");
                assert!((g.ankle_deg - an).abs() < 1e-9, "{dir} {g:?}");
            }
        }
    }

    #[test]
    fn flexion_sign_follows_the_walking_direction() {
        // Knee forward of the hip for a left-to-right walker means larger x.
        let hip = DVec2::new(0.0, 0.0);
        assert!(segment_angle_deg(hip, DVec2::new(10.0, 30.0), Direction::LeftToRight) > 0.0);
        assert!(segment_angle_deg(hip, DVec2::new(10.0, 30.0), Direction::RightToLeft) < 0.0);
    }
}
