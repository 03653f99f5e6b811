//! The walker's walking direction and legs: [`Direction`], [`Leg`] and [`PerLeg`].
//!
//! `docs/conventions.md`: the direction is +1 towards +x (left to right on screen), -1 otherwise; left and right
//! are the walker's own, and the leg nearer a side-on camera is the right leg for a left-to-right walker.

use std::ops::{Index, IndexMut};

use serde::{Deserialize, Serialize};

/// Which way the walker moves across the image. Written in files as `1` (left to right) or `-1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "i8", into = "i8")]
pub enum Direction {
    /// Towards +x, left to right on screen (`1`).
    #[default]
    LeftToRight,
    /// Towards -x, right to left on screen (`-1`).
    RightToLeft,
}

impl Direction {
    /// The direction of an image velocity along x (px/frame): left to right unless it is negative.
    pub fn of_velocity(u: f64) -> Self {
        if u >= 0.0 {
            Self::LeftToRight
        } else {
            Self::RightToLeft
        }
    }

    /// `1.0` left to right, `-1.0` right to left: multiplies an image x offset into a forward offset.
    pub fn sign(self) -> f64 {
        match self {
            Self::LeftToRight => 1.0,
            Self::RightToLeft => -1.0,
        }
    }

    /// The leg nearer a side-on camera: the right leg when walking left to right.
    pub fn near_leg(self) -> Leg {
        match self {
            Self::LeftToRight => Leg::Right,
            Self::RightToLeft => Leg::Left,
        }
    }

    /// `"left to right"` or `"right to left"`.
    pub fn label(self) -> &'static str {
        match self {
            Self::LeftToRight => "left to right",
            Self::RightToLeft => "right to left",
        }
    }
}

impl std::ops::Neg for Direction {
    type Output = Self;

    /// The opposite direction.
    fn neg(self) -> Self {
        match self {
            Self::LeftToRight => Self::RightToLeft,
            Self::RightToLeft => Self::LeftToRight,
        }
    }
}

impl From<Direction> for i8 {
    fn from(d: Direction) -> i8 {
        match d {
            Direction::LeftToRight => 1,
            Direction::RightToLeft => -1,
        }
    }
}

/// A direction that is neither `1` nor `-1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("direction must be 1 (left to right) or -1 (right to left), not {0}")]
pub struct BadDirection(pub i8);

impl TryFrom<i8> for Direction {
    type Error = BadDirection;

    fn try_from(v: i8) -> Result<Self, BadDirection> {
        match v {
            1 => Ok(Self::LeftToRight),
            -1 => Ok(Self::RightToLeft),
            other => Err(BadDirection(other)),
        }
    }
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", i8::from(*self))
    }
}

/// One of the walker's legs, the walker's own left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Leg {
    /// The walker's left leg.
    Left,
    /// The walker's right leg.
    Right,
}

impl Leg {
    /// Both legs, left first.
    pub const BOTH: [Leg; 2] = [Leg::Left, Leg::Right];

    /// The other leg.
    pub fn other(self) -> Self {
        match self {
            Self::Left => Self::Right,
            Self::Right => Self::Left,
        }
    }

    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::Right => "right",
        }
    }
}

impl From<crate::exporters::Side> for Leg {
    fn from(side: crate::exporters::Side) -> Self {
        match side {
            crate::exporters::Side::Left => Self::Left,
            crate::exporters::Side::Right => Self::Right,
        }
    }
}

impl From<Leg> for crate::exporters::Side {
    fn from(leg: Leg) -> Self {
        match leg {
            Leg::Left => Self::Left,
            Leg::Right => Self::Right,
        }
    }
}

/// One value per leg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PerLeg<T> {
    /// The walker's left leg.
    pub left: T,
    /// The walker's right leg.
    pub right: T,
}

impl<T> PerLeg<T> {
    /// The pair `left`, `right`.
    pub fn new(left: T, right: T) -> Self {
        Self { left, right }
    }

    /// The value of each leg from `f(leg)`, left first.
    pub fn from_fn(mut f: impl FnMut(Leg) -> T) -> Self {
        let left = f(Leg::Left);
        Self {
            left,
            right: f(Leg::Right),
        }
    }

    /// Each leg's value mapped by `f`, left first.
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> PerLeg<U> {
        let left = f(self.left);
        PerLeg {
            left,
            right: f(self.right),
        }
    }

    /// References to both values.
    pub fn as_ref(&self) -> PerLeg<&T> {
        PerLeg {
            left: &self.left,
            right: &self.right,
        }
    }

    /// The legs with their values, left first.
    pub fn iter(&self) -> impl Iterator<Item = (Leg, &T)> {
        [(Leg::Left, &self.left), (Leg::Right, &self.right)].into_iter()
    }

    /// Left and right exchanged.
    pub fn swapped(self) -> Self {
        Self {
            left: self.right,
            right: self.left,
        }
    }
}

impl<T> Index<Leg> for PerLeg<T> {
    type Output = T;

    fn index(&self, leg: Leg) -> &T {
        match leg {
            Leg::Left => &self.left,
            Leg::Right => &self.right,
        }
    }
}

impl<T> IndexMut<Leg> for PerLeg<T> {
    fn index_mut(&mut self, leg: Leg) -> &mut T {
        match leg {
            Leg::Left => &mut self.left,
            Leg::Right => &mut self.right,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_is_written_as_plus_or_minus_one() {
        for (d, s) in [
            (Direction::LeftToRight, "1"),
            (Direction::RightToLeft, "-1"),
        ] {
            assert_eq!(serde_json::to_string(&d).unwrap(), s);
            assert_eq!(serde_json::from_str::<Direction>(s).unwrap(), d);
        }
        let err = serde_json::from_str::<Direction>("0").unwrap_err();
        assert!(err.to_string().contains("must be 1"), "{err}");
        assert_eq!(Direction::of_velocity(-0.5), Direction::RightToLeft);
        assert_eq!(Direction::of_velocity(0.0), Direction::LeftToRight);
        assert_eq!(Direction::RightToLeft.near_leg(), Leg::Left);
    }

    #[test]
    fn per_leg_indexes_by_leg() {
        let mut p = PerLeg::new(1, 2);
        p[Leg::Right] += 10;
        assert_eq!((p[Leg::Left], p[Leg::Right]), (1, 12));
        assert_eq!(p.swapped(), PerLeg::new(12, 1));
        assert_eq!(PerLeg::from_fn(Leg::name), PerLeg::new("left", "right"));
        assert_eq!(Leg::Left.other(), Leg::Right);
    }
}
