//! Joint kinds from the lecture on articulated figures: revolute joints with 1–3 degrees of
//! freedom, prismatic joints, fixed and free joints; with their limits.
//!
//! Axes are unit vectors in **joint-local space** (the space the joint's local rotation
//! rotates from, i.e. the joint's rest frame); angles are radians; ranges are metres.

use crate::Transform;
use glam::{Quat, Vec3};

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
    /// rest translation; no rotation. In the parent's space the offset is
    /// `rest.rotation · axis · q` (the axis turns with the joint's rest rotation).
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

    /// The joint-local transform with the joint's degrees of freedom set to `q` on top of
    /// its rest transform `rest` (parent space, metres). Missing values count as 0, extra
    /// values are ignored; limits are **not** applied.
    ///
    /// - hinge: `rotation = rest.rotation · R(axis, q[0])` (radians);
    /// - universal: `rest.rotation · R(axes[0], q[0]) · R(axes[1], q[1])`;
    /// - ball and free: `rest.rotation · R(v)` with `v = (q[0], q[1], q[2])` a rotation
    ///   vector (axis × angle, radians) in joint-local space;
    /// - prismatic: `translation = rest.translation + rest.rotation · axis · q[0]`
    ///   (metres);
    /// - fixed: `rest`.
    #[must_use]
    pub fn local_at(&self, rest: &Transform, q: &[f32]) -> Transform {
        let at = |i: usize| q.get(i).copied().unwrap_or(0.0);
        let mut out = *rest;
        match *self {
            Self::Hinge { axis, .. } => {
                out.rotation = rest.rotation * Quat::from_axis_angle(axis, at(0));
            }
            Self::Universal { axes, .. } => {
                out.rotation = rest.rotation
                    * Quat::from_axis_angle(axes[0], at(0))
                    * Quat::from_axis_angle(axes[1], at(1));
            }
            Self::Ball { .. } | Self::Free => {
                let v = Vec3::new(at(0), at(1), at(2));
                out.rotation = rest.rotation * Quat::from_scaled_axis(v);
            }
            Self::Prismatic { axis, .. } => {
                out.translation = rest.translation + rest.rotation * (axis * at(0));
            }
            Self::Fixed => {}
        }
        out.rotation = out.rotation.normalize();
        out
    }
}
