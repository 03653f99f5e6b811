//! The joint hierarchy: names, parents and rest transforms, plus forward kinematics.
//!
//! # Forward kinematics convention
//!
//! Every writer and reader of this crate uses exactly this convention:
//!
//! ```text
//! local_i(f) = T(offset_i + [i is the root] · root_translation(f)) · R(rotation_i(f))
//! world_i(f) = world_parent(i)(f) · local_i(f)          (world_root = local_root)
//! ```
//!
//! `rotation_i(f)` is the joint's **full local rotation** from [`Motion::rotations`]: the rest
//! rotation is already folded in, so a motion frame at rest has `rotation_i = rest_rotation_i`
//! and a zero root translation. The root's translation is *added* to its offset: either put the
//! rest position of the root in `offset_m` and the displacement in the motion, or set the root
//! offset to zero and store absolute positions in the motion; both give the same world positions.
//! Column vectors, so `T · R` rotates first and then translates.

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::motion::Motion;

/// Distance below which an offset counts as zero (metres).
const ZERO_LENGTH_M: f32 = 1e-6;

/// Largest accepted deviation of a rotation quaternion's length from 1.
pub(crate) const UNIT_TOLERANCE: f32 = 1e-3;

/// One joint of a [`Skeleton`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique, non-empty name. Writers sanitise it where a format restricts names (BVH: no
    /// whitespace; USD: identifiers) and keep the original where the format allows.
    pub name: String,
    /// Index of the parent joint, `None` for the root (which must be joint 0). Parents come
    /// before their children.
    pub parent: Option<usize>,
    /// Rest translation from the parent joint, in the parent's frame, in metres. For the root,
    /// its rest position in the world.
    pub offset_m: Vec3,
    /// Local rest rotation relative to the parent (identity allowed).
    pub rest_rotation: Quat,
    /// End point of the bone that starts at this joint, in this joint's own frame, in metres.
    /// Only used for display (BVH `End Site`, the stick-figure mesh, bone direction of a leaf);
    /// `None` lets the writers pick a default (see [`Skeleton::tip`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_m: Option<Vec3>,
}

impl Joint {
    /// A joint with an identity rest rotation and no tip.
    pub fn new(name: impl Into<String>, parent: Option<usize>, offset_m: Vec3) -> Self {
        Joint {
            name: name.into(),
            parent,
            offset_m,
            rest_rotation: Quat::IDENTITY,
            tip_m: None,
        }
    }

    /// Sets the rest rotation.
    #[must_use]
    pub fn with_rest_rotation(mut self, rest_rotation: Quat) -> Self {
        self.rest_rotation = rest_rotation;
        self
    }

    /// Sets the tip (end of the bone, in this joint's frame, metres).
    #[must_use]
    pub fn with_tip(mut self, tip_m: Vec3) -> Self {
        self.tip_m = Some(tip_m);
        self
    }
}

/// Why a list of joints is not a valid [`Skeleton`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SkeletonError {
    /// No joints at all.
    #[error("a skeleton needs at least one joint")]
    Empty,
    /// Joint 0 has a parent.
    #[error("joint 0 (`{name}`) must be the root, but it has parent {parent}")]
    RootHasParent {
        /// Name of joint 0.
        name: String,
        /// The parent it was given.
        parent: usize,
    },
    /// A joint other than 0 has no parent.
    #[error("joint {index} (`{name}`) has no parent, but only joint 0 may be a root; a skeleton has a single root")]
    SecondRoot {
        /// Index of the joint.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A parent index that does not come before its child.
    #[error("joint {index} (`{name}`) has parent {parent}, which does not come before it; order joints parents first")]
    ParentNotBefore {
        /// Index of the joint.
        index: usize,
        /// Its name.
        name: String,
        /// The parent index.
        parent: usize,
    },
    /// An empty name.
    #[error("joint {index} has an empty name")]
    EmptyName {
        /// Index of the joint.
        index: usize,
    },
    /// Two joints share a name.
    #[error("joints {first} and {second} are both named `{name}`; joint names must be unique")]
    DuplicateName {
        /// The shared name.
        name: String,
        /// Index of the first joint with it.
        first: usize,
        /// Index of the second joint with it.
        second: usize,
    },
    /// A NaN or infinite value.
    #[error("joint `{name}` has a non-finite {field}")]
    NonFinite {
        /// Joint name.
        name: String,
        /// Which field (`offset_m`, `rest_rotation`, `tip_m`).
        field: &'static str,
    },
    /// A rest rotation that is not a unit quaternion.
    #[error("joint `{name}` has a rest rotation of length {length}, expected a unit quaternion")]
    NotNormalised {
        /// Joint name.
        name: String,
        /// Length of the quaternion.
        length: f32,
    },
}

/// A validated joint hierarchy with a single root at index 0 and parents before children.
///
/// Construct it with [`Skeleton::new`]; deserialising runs the same checks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SkeletonData", into = "SkeletonData")]
pub struct Skeleton {
    joints: Vec<Joint>,
}

/// The serialised form of a [`Skeleton`] (checked on the way in).
#[derive(Serialize, Deserialize)]
struct SkeletonData {
    joints: Vec<Joint>,
}

impl TryFrom<SkeletonData> for Skeleton {
    type Error = SkeletonError;
    fn try_from(data: SkeletonData) -> Result<Self, SkeletonError> {
        Skeleton::new(data.joints)
    }
}

impl From<Skeleton> for SkeletonData {
    fn from(s: Skeleton) -> Self {
        SkeletonData { joints: s.joints }
    }
}

impl Skeleton {
    /// Checks and wraps `joints`: non-empty, joint 0 the only root, every parent before its
    /// child, unique non-empty names, finite values and unit rest rotations (which are then
    /// renormalised).
    ///
    /// # Errors
    /// A [`SkeletonError`] naming the first offending joint.
    pub fn new(mut joints: Vec<Joint>) -> Result<Self, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        let mut seen = std::collections::HashMap::new();
        for (index, joint) in joints.iter_mut().enumerate() {
            match (index, joint.parent) {
                (0, Some(parent)) => {
                    return Err(SkeletonError::RootHasParent {
                        name: joint.name.clone(),
                        parent,
                    })
                }
                (0, None) => {}
                (_, None) => {
                    return Err(SkeletonError::SecondRoot {
                        index,
                        name: joint.name.clone(),
                    })
                }
                (_, Some(parent)) if parent >= index => {
                    return Err(SkeletonError::ParentNotBefore {
                        index,
                        name: joint.name.clone(),
                        parent,
                    })
                }
                _ => {}
            }
            if joint.name.is_empty() {
                return Err(SkeletonError::EmptyName { index });
            }
            if let Some(first) = seen.insert(joint.name.clone(), index) {
                return Err(SkeletonError::DuplicateName {
                    name: joint.name.clone(),
                    first,
                    second: index,
                });
            }
            let non_finite = |field| SkeletonError::NonFinite {
                name: joint.name.clone(),
                field,
            };
            if !joint.offset_m.is_finite() {
                return Err(non_finite("offset_m"));
            }
            if !joint.rest_rotation.is_finite() {
                return Err(non_finite("rest_rotation"));
            }
            if joint.tip_m.is_some_and(|t| !t.is_finite()) {
                return Err(non_finite("tip_m"));
            }
            let length = joint.rest_rotation.length();
            if (length - 1.0).abs() > UNIT_TOLERANCE {
                return Err(SkeletonError::NotNormalised {
                    name: joint.name.clone(),
                    length,
                });
            }
            joint.rest_rotation = joint.rest_rotation.normalize();
        }
        Ok(Skeleton { joints })
    }

    /// The joints, parents before children, root first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of joints (at least 1).
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always `false`: a skeleton has at least its root. Present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Indices of the direct children of joint `i`, in joint order.
    pub fn children(&self, i: usize) -> Vec<usize> {
        self.joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.parent == Some(i))
            .map(|(c, _)| c)
            .collect()
    }

    /// Index of the joint called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// End of the bone that starts at leaf-or-not joint `i`, in the joint's own frame (metres):
    /// [`Joint::tip_m`] if set; otherwise a quarter of the incoming bone, continued in the same
    /// direction; for a lone root, 0.1 m along +Y.
    pub fn tip(&self, i: usize) -> Vec3 {
        let joint = &self.joints[i];
        if let Some(tip) = joint.tip_m {
            return tip;
        }
        if joint.parent.is_some() && joint.offset_m.length() > ZERO_LENGTH_M {
            joint.rest_rotation.inverse() * joint.offset_m * 0.25
        } else {
            Vec3::new(0.0, 0.1, 0.0)
        }
    }

    /// World transforms of every joint at rest (`T(offset) · R(rest_rotation)` down the chain).
    pub fn rest_world(&self) -> Vec<Affine3A> {
        self.chain(|_, j| Affine3A::from_rotation_translation(j.rest_rotation, j.offset_m))
    }

    /// World transform of every joint at motion frame `frame` (a position in the motion, not a
    /// source frame index), following the convention in the [module docs](self).
    ///
    /// # Panics
    /// If `frame >= motion.frame_count()` or the motion has fewer rotations per frame than the
    /// skeleton has joints (run [`Motion::validate`] first).
    pub fn world_transforms(&self, motion: &Motion, frame: usize) -> Vec<Affine3A> {
        let rotations = motion.frame_rotations(frame);
        let root_translation = motion.root_translation_m[frame];
        assert!(
            rotations.len() >= self.len(),
            "motion has {} rotations per frame, skeleton has {} joints",
            rotations.len(),
            self.len()
        );
        self.chain(|i, j| {
            let translation = if i == 0 {
                j.offset_m + root_translation
            } else {
                j.offset_m
            };
            Affine3A::from_rotation_translation(rotations[i], translation)
        })
    }

    /// World position of every joint at motion frame `frame` (see [`Skeleton::world_transforms`]).
    ///
    /// # Panics
    /// As [`Skeleton::world_transforms`].
    pub fn world_positions(&self, motion: &Motion, frame: usize) -> Vec<Vec3> {
        self.world_transforms(motion, frame)
            .iter()
            .map(|t| Vec3::from(t.translation))
            .collect()
    }

    /// World rest position of every joint.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        self.rest_world()
            .iter()
            .map(|t| Vec3::from(t.translation))
            .collect()
    }

    fn chain(&self, local: impl Fn(usize, &Joint) -> Affine3A) -> Vec<Affine3A> {
        let mut world: Vec<Affine3A> = Vec::with_capacity(self.len());
        for (i, joint) in self.joints.iter().enumerate() {
            let l = local(i, joint);
            let w = match joint.parent {
                Some(p) => world[p] * l,
                None => l,
            };
            world.push(w);
        }
        world
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> Vec<Joint> {
        vec![
            Joint::new("hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("knee", Some(0), Vec3::new(0.0, -0.45, 0.0)),
            Joint::new("ankle", Some(1), Vec3::new(0.0, -0.45, 0.0)),
        ]
    }

    #[test]
    fn validation_errors() {
        assert_eq!(Skeleton::new(vec![]), Err(SkeletonError::Empty));
        let mut j = leg();
        j[0].parent = Some(0);
        assert!(matches!(
            Skeleton::new(j),
            Err(SkeletonError::RootHasParent { .. })
        ));
        let mut j = leg();
        j[2].parent = None;
        assert!(matches!(
            Skeleton::new(j),
            Err(SkeletonError::SecondRoot { index: 2, .. })
        ));
        let mut j = leg();
        j[1].parent = Some(2);
        assert!(matches!(
            Skeleton::new(j),
            Err(SkeletonError::ParentNotBefore {
                index: 1,
                parent: 2,
                ..
            })
        ));
        let mut j = leg();
        j[2].name = "knee".into();
        let err = Skeleton::new(j).unwrap_err();
        assert_eq!(
            err,
            SkeletonError::DuplicateName {
                name: "knee".into(),
                first: 1,
                second: 2
            }
        );
        assert!(err.to_string().contains("unique"));
        let mut j = leg();
        j[1].name.clear();
        assert_eq!(Skeleton::new(j), Err(SkeletonError::EmptyName { index: 1 }));
        let mut j = leg();
        j[1].offset_m.x = f32::NAN;
        assert!(matches!(
            Skeleton::new(j),
            Err(SkeletonError::NonFinite {
                field: "offset_m",
                ..
            })
        ));
        let mut j = leg();
        j[1].rest_rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
        assert!(matches!(
            Skeleton::new(j),
            Err(SkeletonError::NotNormalised { .. })
        ));
    }

    #[test]
    fn helpers_and_rest_fk() {
        let mut joints = leg();
        joints.push(Joint::new("toe", Some(2), Vec3::new(0.0, 0.0, 0.2)));
        joints[1].rest_rotation = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let s = Skeleton::new(joints).unwrap();
        assert_eq!(s.children(0), vec![1]);
        assert_eq!(s.children(3), Vec::<usize>::new());
        assert_eq!(s.find("ankle"), Some(2));
        assert_eq!(s.find("nope"), None);
        let p = s.rest_positions();
        // The knee's rest rotation (90° about X) swings the shank offset (0,-0.45,0) to (0,0,-0.45).
        assert!(
            (p[2] - Vec3::new(0.0, 0.55, -0.45)).length() < 1e-6,
            "{:?}",
            p[2]
        );
        assert!(
            (p[3] - Vec3::new(0.0, 0.55 - 0.2, -0.45)).length() < 1e-6,
            "{:?}",
            p[3]
        );
        // Default tip continues the incoming bone by a quarter, in the joint's own frame.
        assert!((s.tip(3) - Vec3::new(0.0, 0.0, 0.05)).length() < 1e-6);
    }

    #[test]
    fn animated_fk() {
        let s = Skeleton::new(leg()).unwrap();
        let q = Quat::from_rotation_x(std::f32::consts::FRAC_PI_4);
        let m = Motion {
            fps: 24.0,
            frame_indices: vec![0],
            root_translation_m: vec![Vec3::new(0.0, 0.0, 0.5)],
            rotations: vec![Quat::IDENTITY, q, Quat::IDENTITY],
            ..Motion::default()
        };
        let p = s.world_positions(&m, 0);
        assert!((p[0] - Vec3::new(0.0, 1.0, 0.5)).length() < 1e-6);
        // docs/formats.md 3.3: knee +45° about X puts the ankle at (0, 0.2318, 0.1818).
        let d = 0.45 * std::f32::consts::FRAC_1_SQRT_2;
        assert!(
            (p[2] - Vec3::new(0.0, 0.55 - d, 0.5 - d)).length() < 1e-6,
            "{:?}",
            p[2]
        );
        assert!((p[2] - Vec3::new(0.0, 0.2318, 0.1818)).length() < 1e-4);
    }

    #[test]
    fn serde_runs_validation() {
        let s = Skeleton::new(leg()).unwrap();
        let json = serde_json::to_string(&s).unwrap();
        let back: Skeleton = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        let bad = json.replace("\"knee\"", "\"hips\"");
        assert!(serde_json::from_str::<Skeleton>(&bad).is_err());
    }
}
