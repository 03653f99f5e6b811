//! The stick-figure mesh that makes a skeleton visible in any viewer: one thin box per bone, in
//! world rest coordinates, each vertex bound with weight 1 to the joint that moves the bone.

use glam::{Vec3, Vec3A};

use crate::skeleton::Skeleton;

/// Bones shorter than this (metres) get no box.
const MIN_BONE_M: f32 = 1e-4;

/// A skinned box mesh.
pub(crate) struct StickMesh {
    /// Vertex positions, world rest pose, metres.
    pub positions: Vec<Vec3>,
    /// The single joint that drives each vertex.
    pub joints: Vec<u16>,
    /// Quads (4 vertex indices each, counter-clockwise seen from outside).
    pub quads: Vec<[u32; 4]>,
}

impl StickMesh {
    /// Builds a box of half-width `radius_m` from every joint to each child (bound to the
    /// joint), and from every leaf to its tip (bound to the leaf).
    pub(crate) fn build(skeleton: &Skeleton, radius_m: f32) -> StickMesh {
        let rest = skeleton.rest_world();
        let mut mesh = StickMesh {
            positions: Vec::new(),
            joints: Vec::new(),
            quads: Vec::new(),
        };
        for (i, joint) in skeleton.joints().iter().enumerate() {
            let here = Vec3::from(rest[i].translation);
            if let Some(p) = joint.parent {
                mesh.add_box(Vec3::from(rest[p].translation), here, p, radius_m);
            }
            if skeleton.children(i).is_empty() {
                let tip = rest[i].transform_point3a(Vec3A::from(skeleton.tip(i)));
                mesh.add_box(here, Vec3::from(tip), i, radius_m);
            }
        }
        mesh
    }

    /// Triangles (two per quad), counter-clockwise.
    pub(crate) fn triangles(&self) -> Vec<u32> {
        self.quads
            .iter()
            .flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]])
            .collect()
    }

    /// Component-wise minimum and maximum of the positions.
    pub(crate) fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }

    fn add_box(&mut self, from: Vec3, to: Vec3, joint: usize, radius: f32) {
        let axis = to - from;
        if axis.length() < MIN_BONE_M {
            return;
        }
        let w = axis.normalize();
        let helper = if w.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
        let u = helper.cross(w).normalize() * radius;
        let v = w.cross(u);
        let base = self.positions.len() as u32;
        // Square corners counter-clockwise seen from +w; u × v points along w.
        let square = [-u - v, u - v, u + v, -u + v];
        for end in [from, to] {
            for corner in square {
                self.positions.push(end + corner);
                // Skeletons have far fewer than 65 536 joints (checked by the writers).
                self.joints.push(joint as u16);
            }
        }
        let b = |k: u32| base + k;
        let t = |k: u32| base + 4 + k;
        self.quads.push([t(0), t(1), t(2), t(3)]);
        self.quads.push([b(3), b(2), b(1), b(0)]);
        for k in 0..4 {
            let n = (k + 1) % 4;
            self.quads.push([b(k), b(n), t(n), t(k)]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    #[test]
    fn boxes_face_outwards_and_bind_to_the_moving_joint() {
        let s = Skeleton::new(vec![
            Joint::new("hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("knee", Some(0), Vec3::new(0.0, -0.5, 0.0)),
        ])
        .unwrap();
        let m = StickMesh::build(&s, 0.02);
        // hips→knee (bound to hips) and knee→tip (bound to knee).
        assert_eq!(m.positions.len(), 16);
        assert_eq!(m.quads.len(), 12);
        assert!(m.joints[..8].iter().all(|&j| j == 0) && m.joints[8..].iter().all(|&j| j == 1));
        let (lo, hi) = m.bounds();
        assert!((lo.y - (0.5 - 0.125)).abs() < 1e-6 && (hi.y - 1.0).abs() < 1e-6);
        // Every face normal points away from the box's centre.
        for (k, q) in m.quads.iter().enumerate() {
            let p: Vec<Vec3> = q.iter().map(|&i| m.positions[i as usize]).collect();
            let normal = (p[1] - p[0]).cross(p[2] - p[0]);
            let first = if k < 6 { 0 } else { 8 };
            let centre: Vec3 = m.positions[first..first + 8].iter().sum::<Vec3>() / 8.0;
            let face_centre = (p[0] + p[1] + p[2] + p[3]) / 4.0;
            assert!(normal.dot(face_centre - centre) > 0.0, "quad {k}");
        }
        assert_eq!(m.triangles().len(), 12 * 6);
    }
}
