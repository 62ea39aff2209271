//! Joint kinds from the lecture on articulated figures: revolute joints with 1–3 degrees of
//! freedom, prismatic joints, fixed and free joints; with their limits.
//!
//! Axes are unit vectors in **joint-local space** (the space the joint's local rotation
//! rotates from, i.e. the joint's rest frame); angles are radians; ranges are metres.

use glam::Vec3;

/// What a joint may do, with its limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Revolute, 1 DOF: rotation about `axis` (joint-local), angle in `[min, max]` radians,
    /// measured from the rest rotation.
    Hinge {
        /// Unit axis, joint-local.
        axis: Vec3,
        /// Lower limit, radians.
        min: f32,
        /// Upper limit, radians.
        max: f32,
    },
    /// Revolute, 2 DOF: rotation about `axes[0]` then `axes[1]` (both joint-local, applied
    /// as `R(axes[0], a0) · R(axes[1], a1)` on top of the rest rotation).
    Universal {
        /// Unit axes, joint-local.
        axes: [Vec3; 2],
        /// `[min, max]` radians per axis.
        limits: [[f32; 2]; 2],
    },
    /// Revolute, 3 DOF: swing of the bone axis inside a cone of half-angle `swing`
    /// radians around its rest direction, and twist about the bone axis in
    /// `[twist_min, twist_max]` radians.
    Ball {
        /// Swing cone half-angle, radians (π = unconstrained).
        swing: f32,
        /// Lower twist limit, radians.
        twist_min: f32,
        /// Upper twist limit, radians.
        twist_max: f32,
    },
    /// Prismatic: translation along `axis` (joint-local) by `[min, max]` metres from the
    /// rest translation; no rotation.
    Prismatic {
        /// Unit axis, joint-local.
        axis: Vec3,
        /// Lower limit, metres.
        min: f32,
        /// Upper limit, metres.
        max: f32,
    },
    /// No motion at all (IK leaves it at its keyframe value).
    Fixed,
    /// Unconstrained 3-DOF rotation (the default for joints a rig file does not name).
    Free,
}

impl JointKind {
    /// An unconstrained ball joint, the default for IK.
    pub const FREE: Self = Self::Free;

    /// Degrees of freedom (rotational + translational).
    #[must_use]
    pub const fn dof(&self) -> usize {
        match self {
            Self::Hinge { .. } | Self::Prismatic { .. } => 1,
            Self::Universal { .. } => 2,
            Self::Ball { .. } | Self::Free => 3,
            Self::Fixed => 0,
        }
    }

    /// Short name as written in rig files (`hinge`, `universal`, `ball`, `prismatic`,
    /// `fixed`, `free`).
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::Hinge { .. } => "hinge",
            Self::Universal { .. } => "universal",
            Self::Ball { .. } => "ball",
            Self::Prismatic { .. } => "prismatic",
            Self::Fixed => "fixed",
            Self::Free => "free",
        }
    }
}
