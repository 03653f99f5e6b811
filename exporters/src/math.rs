//! Small numeric helpers shared by the writers: Euler angles for BVH, bone alignment for glTF
//! and USD, and deterministic number formatting.

use glam::{DMat3, DQuat, DVec3, Quat, Vec3};

use crate::skeleton::Skeleton;

/// Euler angles in radians for the BVH channel order `Zrotation Xrotation Yrotation`, meaning
/// `R = Rz(z) · Rx(x) · Ry(y)` with column vectors (intrinsic Z, then X, then Y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EulerZxy {
    pub z: f64,
    pub x: f64,
    pub y: f64,
}

impl EulerZxy {
    /// Decomposes a rotation into `Rz · Rx · Ry`, with `x` in [-π/2, π/2].
    ///
    /// With `m = Rz·Rx·Ry`: `m21 = sin x`, `m01 = -sin z cos x`, `m11 = cos z cos x`,
    /// `m20 = -cos x sin y`, `m22 = cos x cos y`. At gimbal lock (`cos x ≈ 0`) `y` is set to 0
    /// and `z` is read from the first column.
    pub(crate) fn from_quat(q: DQuat) -> Self {
        let m = DMat3::from_quat(q.normalize());
        // glam matrices are column-major: m.col(c)[r] is row r, column c.
        let e = |r: usize, c: usize| m.col(c)[r];
        let cos_x = e(0, 1).hypot(e(1, 1));
        let x = e(2, 1).atan2(cos_x);
        if cos_x > 1e-9 {
            EulerZxy {
                z: (-e(0, 1)).atan2(e(1, 1)),
                x,
                y: (-e(2, 0)).atan2(e(2, 2)),
            }
        } else {
            EulerZxy {
                z: e(1, 0).atan2(e(0, 0)),
                x,
                y: 0.0,
            }
        }
    }

    /// The rotation `Rz(z) · Rx(x) · Ry(y)`.
    #[cfg(test)]
    pub(crate) fn to_quat(self) -> DQuat {
        DQuat::from_rotation_z(self.z)
            * DQuat::from_rotation_x(self.x)
            * DQuat::from_rotation_y(self.y)
    }

    /// Of the two equivalent decompositions, each shifted by whole turns, the one nearest to
    /// `previous`, so that angle curves stay continuous across frames (no ±360° jumps).
    #[cfg(test)]
    pub(crate) fn nearest_to(self, previous: EulerZxy) -> EulerZxy {
        let [z, x, y] = nearest_angles(
            [self.z, self.x, self.y],
            [previous.z, previous.x, previous.y],
        );
        EulerZxy { z, x, y }
    }
}

/// Of the two equivalent Tait–Bryan decompositions `[a, b, c]` and `[a + π, π − b, c + π]`, each
/// shifted by whole turns, the one nearest to `previous` (continuous angle curves).
pub(crate) fn nearest_angles(angles: [f64; 3], previous: [f64; 3]) -> [f64; 3] {
    use std::f64::consts::PI;
    let alternative = [angles[0] + PI, PI - angles[1], angles[2] + PI];
    let unwrap = |a: f64, prev: f64| a - (2.0 * PI) * ((a - prev) / (2.0 * PI)).round();
    let fit = |e: [f64; 3]| {
        [
            unwrap(e[0], previous[0]),
            unwrap(e[1], previous[1]),
            unwrap(e[2], previous[2]),
        ]
    };
    let distance = |e: [f64; 3]| {
        (e[0] - previous[0]).powi(2) + (e[1] - previous[1]).powi(2) + (e[2] - previous[2]).powi(2)
    };
    let (a, b) = (fit(angles), fit(alternative));
    if distance(b) < distance(a) {
        b
    } else {
        a
    }
}

/// Euler angles in radians for three rotation channels about `axes` (0 = X, 1 = Y, 2 = Z) in file
/// order, meaning `R = R_axes[0](a₀) · R_axes[1](a₁) · R_axes[2](a₂)`; `None` unless the three axes
/// differ. `Z X Y` is [`EulerZxy`]'s decomposition.
pub(crate) fn euler_angles(q: DQuat, axes: [usize; 3]) -> Option<[f64; 3]> {
    use glam::EulerRot;
    let order = match axes {
        [2, 0, 1] => {
            let e = EulerZxy::from_quat(q);
            return Some([e.z, e.x, e.y]);
        }
        [0, 1, 2] => EulerRot::XYZ,
        [0, 2, 1] => EulerRot::XZY,
        [1, 0, 2] => EulerRot::YXZ,
        [1, 2, 0] => EulerRot::YZX,
        [2, 1, 0] => EulerRot::ZYX,
        _ => return None,
    };
    let (a, b, c) = q.normalize().to_euler(order);
    Some([a, b, c])
}

/// The `f64` nearest to the shortest decimal form of `v`, so that `0.3f32` becomes `0.3`
/// rather than `0.30000001192…` and written files carry no `f32` noise.
pub(crate) fn decimal(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(f64::from(v))
}

/// `q` in double precision (see [`decimal`]).
pub(crate) fn dquat(q: Quat) -> DQuat {
    DQuat::from_xyzw(decimal(q.x), decimal(q.y), decimal(q.z), decimal(q.w))
}

/// `v` in double precision (see [`decimal`]).
pub(crate) fn dvec3(v: Vec3) -> DVec3 {
    DVec3::new(decimal(v.x), decimal(v.y), decimal(v.z))
}

/// The world rest rotation of every joint (product of the rest rotations from the root down).
pub(crate) fn rest_world_rotations(skeleton: &Skeleton) -> Vec<DQuat> {
    let mut world: Vec<DQuat> = Vec::with_capacity(skeleton.len());
    for joint in skeleton.joints() {
        let local = dquat(joint.rest_rotation);
        let w = match joint.parent {
            Some(p) => world[p] * local,
            None => local,
        };
        world.push(w.normalize());
    }
    world
}

/// Per joint, a constant rotation `A_i` (in the joint's own frame) whose +Y axis points at the
/// joint's child at rest: at the average of the children's offsets, or along the tip of a leaf
/// (see [`Skeleton::tip`]). Writers that re-orient joints for Blender use the frame `W_i · A_i`
/// instead of `W_i`, which leaves every joint position unchanged.
pub(crate) fn bone_alignment(skeleton: &Skeleton) -> Vec<Quat> {
    (0..skeleton.len())
        .map(|i| {
            let children = skeleton.children(i);
            let direction = if children.is_empty() {
                skeleton.tip(i)
            } else {
                let sum: Vec3 = children
                    .iter()
                    .map(|&c| skeleton.joints()[c].offset_m)
                    .sum();
                if sum.length() > 1e-6 {
                    sum
                } else {
                    // Children cancel out (or sit on the joint): use the first one that does not.
                    children
                        .iter()
                        .map(|&c| skeleton.joints()[c].offset_m)
                        .find(|o| o.length() > 1e-6)
                        .unwrap_or(Vec3::Y)
                }
            };
            if direction.length() <= 1e-6 {
                Quat::IDENTITY
            } else {
                Quat::from_rotation_arc(Vec3::Y, direction.normalize()).normalize()
            }
        })
        .collect()
}

/// Formats `v` with exactly `decimals` decimals, never as `-0.000…`.
pub(crate) fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The shortest text that reads back as the same `f32` (Rust's `Display`), never `-0`.
pub(crate) fn short_f32(v: f32) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v}")
    }
}

/// The shortest text that reads back as the same `f64`, never `-0`.
pub(crate) fn short_f64(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same_rotation(a: DQuat, b: DQuat) -> bool {
        a.dot(b).abs() > 1.0 - 1e-12
    }

    #[test]
    fn zxy_matches_channel_product() {
        let e = EulerZxy {
            z: 0.3,
            x: -0.7,
            y: 1.1,
        };
        let q = e.to_quat();
        let back = EulerZxy::from_quat(q);
        assert!((back.z - e.z).abs() < 1e-12);
        assert!((back.x - e.x).abs() < 1e-12);
        assert!((back.y - e.y).abs() < 1e-12);
        // Column vectors, applied right to left: Y first, then X, then Z.
        let v = DVec3::new(0.2, -0.5, 0.9);
        let by_hand = DQuat::from_rotation_z(0.3)
            * (DQuat::from_rotation_x(-0.7) * (DQuat::from_rotation_y(1.1) * v));
        assert!((q * v - by_hand).length() < 1e-12);
    }

    #[test]
    fn zxy_gimbal_lock() {
        for x in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
            let q = EulerZxy { z: 0.4, x, y: -0.9 }.to_quat();
            let back = EulerZxy::from_quat(q);
            assert!(same_rotation(back.to_quat(), q), "{back:?}");
        }
    }

    #[test]
    fn nearest_keeps_curves_continuous() {
        let prev = EulerZxy {
            z: 3.1,
            x: 0.2,
            y: -3.1,
        };
        let e = EulerZxy {
            z: -3.1,
            x: 0.2,
            y: 3.1,
        };
        let n = e.nearest_to(prev);
        assert!(
            (n.z - prev.z).abs() < 0.1 && (n.y - prev.y).abs() < 0.1,
            "{n:?}"
        );
        assert!(same_rotation(n.to_quat(), e.to_quat()));
        // The alternative solution (x beyond ±90°) is chosen when it is the nearer one.
        let q = EulerZxy {
            z: 0.1,
            x: 1.9,
            y: 0.1,
        }
        .to_quat();
        let n = EulerZxy::from_quat(q).nearest_to(EulerZxy {
            z: 0.1,
            x: 1.85,
            y: 0.1,
        });
        assert!(
            (n.x - 1.9).abs() < 1e-9 && (n.z - 0.1).abs() < 1e-9,
            "{n:?}"
        );
    }

    #[test]
    fn every_order_matches_its_channel_product() {
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let axis = |a: usize, angle: f64| match a {
            0 => DQuat::from_rotation_x(angle),
            1 => DQuat::from_rotation_y(angle),
            _ => DQuat::from_rotation_z(angle),
        };
        for axes in [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ] {
            let e = euler_angles(q, axes).unwrap();
            let back = axis(axes[0], e[0]) * axis(axes[1], e[1]) * axis(axes[2], e[2]);
            assert!(same_rotation(back, q), "{axes:?}: {e:?}");
            // The other decomposition is the same rotation too.
            let alt = nearest_angles(e, [e[0] + 3.0, 3.0 - e[1], e[2] + 3.0]);
            let back = axis(axes[0], alt[0]) * axis(axes[1], alt[1]) * axis(axes[2], alt[2]);
            assert!(
                same_rotation(back, q) && (alt[1] - e[1]).abs() > 0.1,
                "{axes:?}: {alt:?}"
            );
        }
        assert_eq!(euler_angles(q, [0, 0, 1]), None);
    }

    #[test]
    fn number_formatting() {
        assert_eq!(fixed(-0.0000001, 6), "0.000000");
        assert_eq!(fixed(-1.5, 6), "-1.500000");
        assert_eq!(short_f32(-0.0), "0");
        assert_eq!(short_f32(1.0), "1");
        assert_eq!(short_f32(0.1), "0.1");
        assert_eq!(short_f64(0.25), "0.25");
        assert_eq!(decimal(0.3), 0.3);
        assert_eq!(
            dvec3(Vec3::new(0.1, -2.0, 1e-7)),
            DVec3::new(0.1, -2.0, 1e-7)
        );
    }

    mod proptests {
        use super::super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn zxy_roundtrip(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, w in -1.0f64..1.0) {
                let q = DQuat::from_xyzw(x, y, z, w);
                prop_assume!(q.length() > 1e-3);
                let q = q.normalize();
                let back = EulerZxy::from_quat(q).to_quat();
                // Equal up to sign (q and -q are the same rotation).
                prop_assert!(back.dot(q).abs() > 1.0 - 1e-10, "{q:?} -> {back:?}");
            }

            #[test]
            fn zxy_roundtrip_from_angles(z in -3.0f64..3.0, x in -1.5f64..1.5, y in -3.0f64..3.0) {
                let e = EulerZxy { z, x, y };
                let back = EulerZxy::from_quat(e.to_quat());
                prop_assert!((back.z - z).abs() < 1e-7 && (back.x - x).abs() < 1e-7 && (back.y - y).abs() < 1e-7);
            }
        }
    }
}
