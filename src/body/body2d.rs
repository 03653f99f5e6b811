//! The rigid geometric leg model (Fig. 5a of the paper): 2-D forward kinematics from joint angles to hip,
//! knee, ankle, heel and toe positions, and leg outlines, for a body scaled to the walker's height.
//!
//! Segment lengths are Winter's proportions ([`crate::body::WINTER`]); leg widths start at the recalled adult
//! sagittal depths and are replaced by the Hough estimates of Eq. 4. Angles follow `docs/conventions.md`
//! ([`crate::body::angles`]), so forward kinematics here is the exact inverse of [`crate::body::angles::leg_angles`].

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::body::angles::{foot_direction, segment_direction};
use crate::body::Direction;
use crate::body::Proportions;
use crate::capture::LegJoints;

/// Sagittal leg widths in pixels at the four levels the paper estimates (Eq. 4): hip, knee from the thigh,
/// knee from the shank (a skirt or shorts may make them differ), ankle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegWidths {
    /// Width at the hip (top of the thigh).
    pub hip: f64,
    /// Width at the knee, bottom of the thigh.
    pub knee_upper: f64,
    /// Width at the knee, top of the shank.
    pub knee_lower: f64,
    /// Width just above the ankle.
    pub ankle: f64,
}

impl LegWidths {
    /// The anthropometric prior for a walker `height_px` tall (recalled adult depths, `body.rs`).
    pub fn prior(p: &Proportions, height_px: f64) -> Self {
        Self {
            hip: p.thigh_depth * height_px,
            knee_upper: p.knee_depth * height_px,
            knee_lower: p.calf_depth.max(p.knee_depth) * height_px,
            ankle: p.ankle_depth * height_px,
        }
    }

    /// Width at fraction `u` along the thigh (`upper`) or the shank.
    pub fn along(&self, upper: bool, u: f64) -> f64 {
        if upper {
            self.hip + (self.knee_upper - self.hip) * u
        } else {
            self.knee_lower + (self.ankle - self.knee_lower) * u
        }
    }

    /// Width at fraction `s` of the leg length from hip (0) to ankle (1), the thigh being the first half.
    pub fn at(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, 1.0);
        if s < 0.5 {
            self.hip + (self.knee_upper - self.hip) * (s / 0.5)
        } else {
            self.knee_lower + (self.ankle - self.knee_lower) * ((s - 0.5) / 0.5)
        }
    }
}

/// How much of the thigh's and the shank's back edges (fractions of each segment, from the knee) lies
/// inside the other segment at a knee bent by `knee_deg`: the two back edges meet at a corner
/// `r tan(knee/2)` from the knee along each axis, `r` the half width at the knee, and past it each edge
/// runs inside the other segment's body, where the image has no edge. The front edges meet at the mitre
/// point the outline reaches anyway. At most half of a segment; 0 for a straight or hyperextended knee.
pub fn inner_knee_cut(widths: &LegWidths, g: &LegGeometry, knee_deg: f64) -> [f64; 2] {
    let r = 0.25 * (widths.knee_upper + widths.knee_lower);
    let corner = r * (0.5 * knee_deg.max(0.0).to_radians()).tan();
    [(corner / g.thigh).min(0.5), (corner / g.shank).min(0.5)]
}

/// Segment lengths of one leg in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegGeometry {
    /// Hip to knee.
    pub thigh: f64,
    /// Knee to ankle.
    pub shank: f64,
    /// Ankle to toe tip.
    pub ankle_to_toe: f64,
    /// Ankle to back of the heel.
    pub ankle_to_heel: f64,
    /// Dorsiflexion (our ankle angle) of the ankle->toe line when the sole is square to the shank: the offset
    /// between the image-plane ankle angle and the clinical one (negative: the toe tip lies below the ankle).
    pub ankle_offset_deg: f64,
    /// Angle of ankle->heel below the backward horizontal, with the sole square to the shank.
    pub heel_drop_deg: f64,
}

/// Fraction of the foot length behind the ankle joint (the malleolus sits about a quarter of the way from
/// the heel; Winter's foot length 0.152 H, ankle height 0.039 H).
const HEEL_FRACTION: f64 = 0.25;

impl LegGeometry {
    /// Lengths for a walker `height_px` tall.
    pub fn new(p: &Proportions, height_px: f64) -> Self {
        let h = height_px;
        let fwd = p.foot_length * (1.0 - HEEL_FRACTION) * h;
        let back = p.foot_length * HEEL_FRACTION * h;
        let down = p.ankle_height * h;
        Self {
            thigh: p.thigh() * h,
            shank: p.shank() * h,
            ankle_to_toe: fwd.hypot(down),
            ankle_to_heel: back.hypot(down),
            ankle_offset_deg: -(down / fwd).atan().to_degrees(),
            heel_drop_deg: (down / back).atan().to_degrees(),
        }
    }
}

/// Joint positions of one leg from its hip position and angles (`docs/conventions.md`; `ankle_deg` is the
/// image-plane dorsiflexion of the ankle->toe line).
pub fn leg_joints(
    hip: DVec2,
    hip_deg: f64,
    knee_deg: f64,
    ankle_deg: f64,
    g: &LegGeometry,
    direction: Direction,
) -> LegJoints {
    let knee = hip + g.thigh * segment_direction(hip_deg, direction);
    let shank_deg = hip_deg - knee_deg;
    let ankle = knee + g.shank * segment_direction(shank_deg, direction);
    let toe_dir = foot_direction(shank_deg, ankle_deg, direction);
    let toe = ankle + g.ankle_to_toe * toe_dir;
    // The heel rotates with the foot: its direction is the toe direction turned by the fixed foot angle.
    let sole_deg = ankle_deg - g.ankle_offset_deg; // dorsiflexion of the sole itself
    let heel_elev = (shank_deg + sole_deg + 180.0 + g.heel_drop_deg).to_radians();
    let heel_dir = DVec2::new(direction.sign() * heel_elev.cos(), -heel_elev.sin());
    let heel = ankle + g.ankle_to_heel * heel_dir;
    let p = |v: DVec2| [v.x, v.y];
    LegJoints {
        hip: p(hip),
        knee: p(knee),
        ankle: p(ankle),
        heel: p(heel),
        toe: p(toe),
    }
}

/// Image positions of the (left, right) hip joints: the pelvis centre shifted by the pelvic axial rotation
/// (Eq. 2), which moves the right hip forward by `separation/2 * sin(rotation)` and the left hip back by as
/// much (the hips are `separation_px` apart across the body, seen edge-on).
pub fn hip_positions(
    pelvis: DVec2,
    pelvis_rotation_deg: f64,
    separation_px: f64,
    direction: Direction,
) -> (DVec2, DVec2) {
    let shift = 0.5 * separation_px * pelvis_rotation_deg.to_radians().sin();
    let forward = DVec2::new(direction.sign(), 0.0);
    (pelvis - forward * shift, pelvis + forward * shift)
}

/// Front and back outline of a leg, `n` points each from hip to ankle (`n/2` along the thigh, the rest along
/// the shank), offset from the bone axis by half the leg width. "Front" is the walking-direction side.
pub fn leg_outline(
    j: &LegJoints,
    widths: &LegWidths,
    n: usize,
    direction: Direction,
) -> (Vec<DVec2>, Vec<DVec2>) {
    let v = |p: [f64; 2]| DVec2::new(p[0], p[1]);
    let (hip, knee, ankle) = (v(j.hip), v(j.knee), v(j.ankle));
    let n = n.max(4);
    let mut front = Vec::with_capacity(n);
    let mut back = Vec::with_capacity(n);
    for k in 0..n {
        let (upper, u) = outline_level(k, n);
        let (a, b) = if upper { (hip, knee) } else { (knee, ankle) };
        let (f, bk) = outline_point(a, b, u, widths.along(upper, u), direction);
        front.push(f);
        back.push(bk);
    }
    (front, back)
}

/// Where outline point `k` of `n` (at least 4) sits: on the thigh (`true`) or the shank, and the fraction
/// `u` along that segment.
pub fn outline_level(k: usize, n: usize) -> (bool, f64) {
    let s = k as f64 / (n - 1) as f64;
    if s < 0.5 {
        (true, s / 0.5)
    } else {
        (false, (s - 0.5) / 0.5)
    }
}

/// Front and back outline points at fraction `u` along the segment `a -> b`, `w` wide.
pub fn outline_point(a: DVec2, b: DVec2, u: f64, w: f64, direction: Direction) -> (DVec2, DVec2) {
    SegmentOutline::new(a, b, direction).point(u, w)
}

/// A leg segment `a -> b` with its forward normal worked out once, for the many outline points the model
/// fit and the tracker take along one segment ([`outline_point`] point by point, the same arithmetic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentOutline {
    a: DVec2,
    d: DVec2,
    normal: DVec2,
}

impl SegmentOutline {
    /// The segment from `a` to `b` of a walker going in `direction` (+1 left to right).
    pub fn new(a: DVec2, b: DVec2, direction: Direction) -> Self {
        let d = b - a;
        let axis = d.normalize_or(DVec2::Y);
        // Perpendicular pointing forward: the axis turned towards the walking direction.
        let mut normal = DVec2::new(axis.y, -axis.x);
        if normal.x * direction.sign() < 0.0 {
            normal = -normal;
        }
        Self { a, d, normal }
    }

    /// Front and back outline points at fraction `u` along the segment, `w` wide.
    pub fn point(&self, u: f64, w: f64) -> (DVec2, DVec2) {
        let c = self.a + self.d * u;
        (c + self.normal * (0.5 * w), c - self.normal * (0.5 * w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::angles::leg_angles;
    use crate::body::WINTER;

    /// The back edges of a bent leg, trimmed by `inner_knee_cut`, meet at one corner.
    #[test]
    fn inner_knee_cut_ends_both_back_edges_at_their_corner() {
        let g = LegGeometry::new(&WINTER, 300.0);
        let widths = LegWidths {
            knee_upper: 30.0,
            knee_lower: 30.0,
            ..LegWidths::prior(&WINTER, 300.0)
        };
        assert_eq!(inner_knee_cut(&widths, &g, 0.0), [0.0, 0.0]);
        assert_eq!(inner_knee_cut(&widths, &g, -3.0), [0.0, 0.0]);
        for knee in [20.0, 45.0, 70.0] {
            let j = leg_joints(
                DVec2::new(100.0, 50.0),
                10.0,
                knee,
                0.0,
                &g,
                Direction::LeftToRight,
            );
            let v = |p: [f64; 2]| DVec2::new(p[0], p[1]);
            let (hip, kn, ankle) = (v(j.hip), v(j.knee), v(j.ankle));
            let [ct, cs] = inner_knee_cut(&widths, &g, knee);
            let thigh = SegmentOutline::new(hip, kn, Direction::LeftToRight)
                .point(1.0 - ct, 30.0)
                .1;
            let shank = SegmentOutline::new(kn, ankle, Direction::LeftToRight)
                .point(cs, 30.0)
                .1;
            assert!((thigh - shank).length() < 1e-9, "{knee}: {thigh} {shank}");
        }
    }

    #[test]
    fn forward_kinematics_inverts_the_angle_formulas() {
        let g = LegGeometry::new(&WINTER, 300.0);
        for dir in [Direction::LeftToRight, Direction::RightToLeft] {
            for &(h, k, a) in &[(20.0, 5.0, -20.0), (-15.0, 40.0, -5.0), (0.0, 0.0, 0.0)] {
                let j = leg_joints(DVec2::new(200.0, 150.0), h, k, a, &g, dir);
                let v = |p: [f64; 2]| DVec2::new(p[0], p[1]);
                let got = leg_angles(v(j.hip), v(j.knee), v(j.ankle), v(j.toe), dir);
                assert!((got.hip_deg - h).abs() < 1e-9);
                assert!((got.knee_deg - k).abs() < 1e-9);
                assert!((got.ankle_deg - a).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn standing_foot_is_flat_on_the_ground_with_the_documented_offset() {
        let h = 300.0;
        let g = LegGeometry::new(&WINTER, h);
        let hip = DVec2::new(100.0, 10.0);
        let j = leg_joints(
            hip,
            0.0,
            0.0,
            g.ankle_offset_deg,
            &g,
            Direction::LeftToRight,
        );
        // Heel and toe both at the floor: ankle height below the ankle.
        let floor = hip.y + (WINTER.hip_height - WINTER.ankle_height) * h + WINTER.ankle_height * h;
        assert!((j.toe[1] - floor).abs() < 1e-6, "{j:?}");
        assert!((j.heel[1] - floor).abs() < 1e-6, "{j:?}");
        assert!((j.toe[0] - j.heel[0] - WINTER.foot_length * h).abs() < 1e-6);
        assert!(g.ankle_offset_deg < -15.0 && g.ankle_offset_deg > -25.0);
    }

    #[test]
    fn outline_is_as_wide_as_the_leg_and_front_is_forward() {
        let g = LegGeometry::new(&WINTER, 300.0);
        let widths = LegWidths::prior(&WINTER, 300.0);
        for dir in [Direction::LeftToRight, Direction::RightToLeft] {
            let j = leg_joints(DVec2::new(100.0, 10.0), 0.0, 0.0, 0.0, &g, dir);
            let (f, b) = leg_outline(&j, &widths, 12, dir);
            assert_eq!(f.len(), 12);
            assert!(((f[0] - b[0]).length() - widths.hip).abs() < 1e-9);
            assert!(((f[11] - b[11]).length() - widths.ankle).abs() < 1e-9);
            assert!((f[3].x - b[3].x) * dir.sign() > 0.0, "front is forward");
        }
    }
}
