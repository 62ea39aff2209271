//! Denavit–Hartenberg chains: a serial chain of revolute and prismatic joints given by four
//! numbers per link, and its conversion to a [`Skeleton`] with joint kinds.
//!
//! **Convention: standard (distal) DH.** Frame `i` sits at the far end of link `i`; joint
//! `i` moves about (revolute) or along (prismatic) the `z` axis of frame `i - 1`, and
//!
//! ```text
//!  T_i = RotZ(θ_i) · TransZ(d_i) · TransX(a_i) · RotX(α_i)
//!
//!      ⎡ cθ  -sθ·cα   sθ·sα   a·cθ ⎤
//!    = ⎢ sθ   cθ·cα  -cθ·sα   a·sθ ⎥        frame_i = T_1 · T_2 · … · T_i,  frame_0 = I
//!      ⎢ 0     sα      cα      d   ⎥
//!      ⎣ 0     0       0       1   ⎦
//! ```
//!
//! with the joint variable `q_i` added to `θ_i` (revolute) or to `d_i` (prismatic); the
//! row's own `θ`/`d` is the offset at `q = 0`, the rest pose. Lengths are metres, angles
//! radians. (The modified/proximal convention of Craig puts `RotX(α_{i-1}) · TransX(a_{i-1})`
//! first; it is not what this module computes.)
//!
//! As a skeleton ([`DhChain::to_raw_skeleton`]) the chain is `base`, one joint per row and
//! `effector`, each the parent of the next:
//!
//! ```text
//!  base (frame 0, fixed) ─▶ row 1 ─▶ row 2 ─▶ … ─▶ row n ─▶ effector (frame n, fixed)
//! ```
//!
//! Joint `i`'s local `z` is frame `i - 1`'s `z`; its origin is frame `i - 1`'s origin for a
//! revolute row and that origin moved by `d_i + q_i` along `z` for a prismatic row (the
//! slider carries its joint). So a revolute row is a hinge about local `z` and a
//! prismatic row slides along local `z`. The part of `T_i` that does not move with `q_i` (`TransZ(d_i) · TransX(a_i) ·
//! RotX(α_i)` for a revolute row, `TransX(a_i) · RotX(α_i)` for a prismatic one — `RotZ`
//! and `TransZ` commute) is the offset of the next joint.

use crate::{JointKind, RawJoint, RawSkeleton, Skeleton, SkeletonError, Transform};
use glam::{Mat4, Quat, Vec3};

/// Most rows a DH chain read from a rig file may have: 256. Industrial arms have six or
/// seven; a snake robot a few dozen. What is built from a chain (a skeleton, a mesh of a
/// box per link, a clip) grows with it, so the limit keeps `puppetry rig` small.
pub const MAX_DH_ROWS: usize = 256;

/// Largest `|a|` and `|d|` of a DH row, and largest `|bound|` of a prismatic range, in
/// metres: 1,000. Far beyond any robot, small enough that a chain's reach
/// (`MAX_DH_ROWS · 2 · MAX_DH_LENGTH`) and everything computed from it stay finite in `f32`.
pub const MAX_DH_LENGTH: f32 = 1_000.0;

/// What the joint of a DH row does with its variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DhJoint {
    /// The variable is added to `θ` (radians).
    Revolute,
    /// The variable is added to `d` (metres).
    Prismatic,
}

/// One link of a DH chain (standard convention, see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct DhRow {
    /// The joint's name in the skeleton.
    pub name: String,
    /// Revolute or prismatic.
    pub joint: DhJoint,
    /// `θ`: rotation about `z_{i-1}` at rest, radians.
    pub theta: f32,
    /// `d`: offset along `z_{i-1}` at rest, metres.
    pub d: f32,
    /// `a`: link length along `x_i`, metres.
    pub a: f32,
    /// `α`: link twist about `x_i`, radians.
    pub alpha: f32,
    /// Limits on the joint variable `q` (radians or metres), if given.
    pub limits: Option<[f32; 2]>,
}

impl DhRow {
    /// `T_i` for joint variable `q`: the transform from frame `i` to frame `i - 1`.
    #[must_use]
    pub fn transform(&self, q: f32) -> Mat4 {
        let (theta, d) = match self.joint {
            DhJoint::Revolute => (self.theta + q, self.d),
            DhJoint::Prismatic => (self.theta, self.d + q),
        };
        Mat4::from_rotation_z(theta)
            * Mat4::from_translation(Vec3::new(self.a, 0.0, d))
            * Mat4::from_rotation_x(self.alpha)
    }

    /// The joint kind of this row's skeleton joint: a hinge about local `z` or a
    /// prismatic joint along local `z`, with the row's limits (unbounded when it has
    /// none: `±π` for a hinge, `f32::MIN..=f32::MAX` for a slide).
    #[must_use]
    pub fn joint_kind(&self) -> JointKind {
        match self.joint {
            DhJoint::Revolute => {
                let [min, max] = self
                    .limits
                    .unwrap_or([-std::f32::consts::PI, std::f32::consts::PI]);
                JointKind::Hinge {
                    axis: Vec3::Z,
                    min,
                    max,
                }
            }
            DhJoint::Prismatic => {
                let [min, max] = self.limits.unwrap_or([f32::MIN, f32::MAX]);
                JointKind::Prismatic {
                    axis: Vec3::Z,
                    min,
                    max,
                }
            }
        }
    }

    /// The part of `T_i` that moves with `q` (`RotZ(θ + q)` or `TransZ(d + q) ·
    /// RotZ(θ)`), as a transform in frame `i - 1`.
    fn moving(&self, q: f32) -> Transform {
        match self.joint {
            DhJoint::Revolute => Transform::from_rotation(Quat::from_rotation_z(self.theta + q)),
            DhJoint::Prismatic => Transform::from_trs(
                Vec3::new(0.0, 0.0, self.d + q),
                Quat::from_rotation_z(self.theta),
                Vec3::ONE,
            ),
        }
    }

    /// The fixed rest of `T_i` after [`DhRow::moving`]: the next joint's offset.
    fn offset(&self) -> Transform {
        let d = match self.joint {
            DhJoint::Revolute => self.d,
            DhJoint::Prismatic => 0.0,
        };
        Transform::from_trs(
            Vec3::new(self.a, 0.0, d),
            Quat::from_rotation_x(self.alpha),
            Vec3::ONE,
        )
    }
}

/// A serial chain of DH rows, base first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DhChain {
    /// The links, from the base outwards.
    pub rows: Vec<DhRow>,
}

/// Composes two unit-scale transforms (`a · b`).
fn compose(a: &Transform, b: &Transform) -> Transform {
    Transform::from_trs(
        a.translation + a.rotation * b.translation,
        (a.rotation * b.rotation).normalize(),
        Vec3::ONE,
    )
}

impl DhChain {
    /// Number of rows (joints).
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True for a chain without rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The frames `frame_0 … frame_n` for joint variables `q` (radians for revolute rows,
    /// metres for prismatic ones; missing values count as 0): `n + 1` matrices in base
    /// space, `frame_0 = I`, the last one the end effector's frame.
    #[must_use]
    pub fn forward(&self, q: &[f32]) -> Vec<Mat4> {
        let mut out = vec![Mat4::IDENTITY; self.rows.len() + 1];
        self.forward_into(q, &mut out);
        out
    }

    /// [`DhChain::forward`] into a caller's buffer, without allocating.
    ///
    /// # Panics
    /// When `out` holds fewer than `len() + 1` matrices.
    pub fn forward_into(&self, q: &[f32], out: &mut [Mat4]) {
        assert!(out.len() > self.rows.len(), "forward_into: out too short");
        out[0] = Mat4::IDENTITY;
        for (i, row) in self.rows.iter().enumerate() {
            let qi = q.get(i).copied().unwrap_or(0.0);
            out[i + 1] = out[i] * row.transform(qi);
        }
    }

    /// The end effector's frame `frame_n` in base space.
    #[must_use]
    pub fn end_effector(&self, q: &[f32]) -> Mat4 {
        self.rows
            .iter()
            .enumerate()
            .fold(Mat4::IDENTITY, |m, (i, row)| {
                m * row.transform(q.get(i).copied().unwrap_or(0.0))
            })
    }

    /// The joint kind of each row (see [`DhRow::joint_kind`]).
    #[must_use]
    pub fn joint_kinds(&self) -> Vec<JointKind> {
        self.rows.iter().map(DhRow::joint_kind).collect()
    }

    /// Joint-local transforms of the chain's skeleton (`base`, rows…, `effector`: `n + 2`
    /// transforms, parent space, metres) with the joint variables set to `q`.
    #[must_use]
    pub fn pose(&self, q: &[f32]) -> Vec<Transform> {
        let mut out = Vec::with_capacity(self.rows.len() + 2);
        out.push(Transform::IDENTITY);
        let mut offset = Transform::IDENTITY;
        for (i, row) in self.rows.iter().enumerate() {
            out.push(compose(
                &offset,
                &row.moving(q.get(i).copied().unwrap_or(0.0)),
            ));
            offset = row.offset();
        }
        out.push(offset);
        out
    }

    /// The chain as raw joints named `base`, the rows' names, `effector` (parent before
    /// child, rest pose at `q = 0`), and the kind of each: `base` and `effector` are
    /// [`JointKind::Fixed`], the rows as [`DhChain::joint_kinds`].
    #[must_use]
    pub fn to_raw_skeleton(&self) -> (RawSkeleton, Vec<JointKind>) {
        let rest = self.pose(&[]);
        let names = std::iter::once("base")
            .chain(self.rows.iter().map(|r| r.name.as_str()))
            .chain(std::iter::once("effector"));
        let joints = names
            .zip(rest)
            .enumerate()
            .map(|(i, (name, rest))| RawJoint {
                name: name.to_owned(),
                parent: i.checked_sub(1),
                rest,
            })
            .collect();
        let mut kinds = Vec::with_capacity(self.rows.len() + 2);
        kinds.push(JointKind::Fixed);
        kinds.extend(self.joint_kinds());
        kinds.push(JointKind::Fixed);
        (RawSkeleton { joints }, kinds)
    }

    /// [`DhChain::to_raw_skeleton`], built. A chain keeps its order, so joint `k` of the
    /// skeleton is raw joint `k`.
    ///
    /// # Errors
    /// Only for more joints than a skeleton can index.
    pub fn to_skeleton(&self) -> Result<(Skeleton, Vec<JointKind>), SkeletonError> {
        let (raw, kinds) = self.to_raw_skeleton();
        let (skeleton, _) = Skeleton::build(&raw)?;
        Ok((skeleton, kinds))
    }
}
