//! The working state of one solve group: the union of the chains solved together, as a
//! small tree of joints (parents first), with a working copy of their local transforms and
//! their model-space positions and rotations.
//!
//! Model space inside a group is tracked as similarity transforms (position, rotation,
//! uniform scale), which is exact for rigs without non-uniform scale on the chains; the
//! reported errors are always measured on the real model matrices afterwards.

use crate::constraints::{self, positive_w, universal_angles};
use glam::{Mat4, Quat, Vec3};
use puppetry_rig::{JointKind, Skeleton, Transform};

pub(crate) const NONE: u32 = u32::MAX;
/// Most chains one group solves together (one bit each in a `u64`).
pub(crate) const MAX_EFFECTORS: usize = 64;

/// One effector of a group, with its target.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Effector {
    /// Group-local index of the effector joint.
    pub joint: u32,
    /// Effector point, effector-local.
    pub offset: Vec3,
    pub position: Option<Vec3>,
    pub orientation: Option<Quat>,
    pub position_weight: Vec3,
    pub orientation_weight: f32,
    pub weight: f32,
    pub pole: Option<Vec3>,
    pub tolerance: f32,
    pub orientation_tolerance: f32,
}

#[derive(Default)]
pub(crate) struct Group {
    /// Skeleton index per group joint, ascending.
    pub joints: Vec<u32>,
    /// Group-local parent, `NONE` for the group's root.
    pub parent: Vec<u32>,
    pub kinds: Vec<JointKind>,
    pub rest: Vec<Transform>,
    pub bone_axis: Vec<Vec3>,
    /// Working local transforms.
    pub local: Vec<Transform>,
    /// Model-space position, rotation, uniform scale.
    pub pos: Vec<Vec3>,
    pub rot: Vec<Quat>,
    pub scl: Vec<f32>,
    /// Bit `c` set when the joint moves effector `c` (it is the effector joint or above it).
    pub affects: Vec<u64>,
    pub base_pos: Vec3,
    pub base_rot: Quat,
    pub base_scl: f32,
    pub effs: Vec<Effector>,
    /// Characteristic length: the longest root-to-effector path length (metres, > 0).
    pub length: f32,
    /// Problem index per effector.
    pub problem: Vec<u32>,
}

#[inline]
pub(crate) fn uniform_scale(s: Vec3) -> f32 {
    if s.x == s.y && s.y == s.z {
        s.x
    } else {
        (s.x * s.y * s.z).abs().cbrt()
    }
}

/// Shortest rotation taking direction `from` to direction `to` (neither need be unit);
/// identity when either is zero.
#[inline]
pub(crate) fn arc(from: Vec3, to: Vec3) -> Quat {
    let (Some(a), Some(b)) = (from.try_normalize(), to.try_normalize()) else {
        return Quat::IDENTITY;
    };
    let d = a.dot(b);
    if d < -0.999_999 {
        // Opposite: a half turn about any axis perpendicular to `a`.
        let axis = a.any_orthonormal_vector();
        return Quat::from_axis_angle(axis, std::f32::consts::PI);
    }
    let c = a.cross(b);
    Quat::from_xyzw(c.x, c.y, c.z, 1.0 + d).normalize()
}

/// Rotation vector (axis · angle, radians) of a unit quaternion, shortest way round.
#[inline]
pub(crate) fn rotation_vector(q: Quat) -> Vec3 {
    let q = positive_w(q);
    let v = Vec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-12 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(q.w) / s)
}

/// Rotation from a rotation vector (axis · angle).
#[inline]
pub(crate) fn from_rotation_vector(v: Vec3) -> Quat {
    let angle = v.length();
    if angle < 1e-12 {
        return Quat::from_xyzw(0.5 * v.x, 0.5 * v.y, 0.5 * v.z, 1.0).normalize();
    }
    Quat::from_axis_angle(v / angle, angle)
}

impl Group {
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn clear(&mut self) {
        self.joints.clear();
        self.parent.clear();
        self.kinds.clear();
        self.rest.clear();
        self.bone_axis.clear();
        self.local.clear();
        self.pos.clear();
        self.rot.clear();
        self.scl.clear();
        self.affects.clear();
        self.effs.clear();
        self.problem.clear();
    }

    /// Fills the per-joint arrays from `joints` (skeleton indices, ascending, a connected
    /// tree) and the pose. `mark` maps skeleton index → group index and must be `NONE`
    /// for every joint on entry; it is restored on exit.
    #[allow(clippy::too_many_arguments)]
    pub fn load(
        &mut self,
        skeleton: &Skeleton,
        constraints: &[JointKind],
        bone_axes: Option<&[Vec3]>,
        local: &[Transform],
        model: &[Mat4],
        mark: &mut [u32],
    ) {
        let n = self.joints.len();
        for (g, &j) in self.joints.iter().enumerate() {
            mark[j as usize] = g as u32;
        }
        let rest_pose = skeleton.rest_pose();
        for g in 0..n {
            let j = self.joints[g] as usize;
            let parent = skeleton.parents()[j].map_or(NONE, |p| mark[p.get()]);
            self.parent.push(parent);
            self.kinds.push(constraints::kind_of(constraints, j));
            self.rest.push(rest_pose[j]);
            let axis = match bone_axes {
                Some(a) if j < a.len() => a[j],
                _ => constraints::bone_axis(skeleton, puppetry_rig::JointIndex(j as u32)),
            };
            self.bone_axis.push(axis);
            self.local.push(local[j]);
        }
        let root = self.joints[0] as usize;
        match skeleton.parents()[root] {
            Some(p) => {
                let (s, r, t) = model[p.get()].to_scale_rotation_translation();
                self.base_pos = t;
                self.base_rot = if r.is_finite() {
                    r.normalize()
                } else {
                    Quat::IDENTITY
                };
                self.base_scl = uniform_scale(s);
                if !self.base_scl.is_finite() {
                    self.base_scl = 1.0;
                }
            }
            None => {
                self.base_pos = Vec3::ZERO;
                self.base_rot = Quat::IDENTITY;
                self.base_scl = 1.0;
            }
        }
        for &j in &self.joints {
            mark[j as usize] = NONE;
        }
        self.pos.resize(n, Vec3::ZERO);
        self.rot.resize(n, Quat::IDENTITY);
        self.scl.resize(n, 1.0);
        self.affects.resize(n, 0);
        for (c, e) in self.effs.iter().enumerate() {
            let mut k = e.joint;
            while k != NONE {
                self.affects[k as usize] |= 1u64 << c;
                k = self.parent[k as usize];
            }
        }
        self.fk();
        let mut length: f32 = 0.0;
        for e in &self.effs {
            let mut l = (e.offset * self.scl[e.joint as usize]).length();
            let mut k = e.joint as usize;
            while self.parent[k] != NONE {
                let p = self.parent[k] as usize;
                l += (self.pos[k] - self.pos[p]).length();
                k = p;
            }
            length = length.max(l);
        }
        self.length = if length.is_finite() && length > 1e-6 {
            length
        } else {
            1.0
        };
    }

    #[inline]
    pub fn parent_frame(&self, k: usize) -> (Vec3, Quat, f32) {
        match self.parent[k] {
            NONE => (self.base_pos, self.base_rot, self.base_scl),
            p => {
                let p = p as usize;
                (self.pos[p], self.rot[p], self.scl[p])
            }
        }
    }

    /// Model-space FK of joint `k` from its parent.
    #[inline]
    pub fn fk_joint(&mut self, k: usize) {
        let (pp, pq, ps) = self.parent_frame(k);
        let l = &self.local[k];
        self.pos[k] = pp + pq * (l.translation * ps);
        self.rot[k] = pq * l.rotation;
        self.scl[k] = ps * uniform_scale(l.scale);
    }

    /// FK of every joint from `k` on (descendants have larger indices).
    #[inline]
    pub fn fk_from(&mut self, k: usize) {
        for g in k..self.joints.len() {
            self.fk_joint(g);
        }
    }

    pub fn fk(&mut self) {
        self.fk_from(0);
    }

    /// Model-space effector point of effector `c`.
    #[inline]
    pub fn effector_point(&self, c: usize) -> Vec3 {
        let e = &self.effs[c];
        let k = e.joint as usize;
        self.pos[k] + self.rot[k] * (e.offset * self.scl[k])
    }

    /// The point the geometric solvers aim effector `c` at: `E + w ⊙ (T − E)`.
    #[inline]
    pub fn aim_point(&self, c: usize) -> Option<Vec3> {
        let e = &self.effs[c];
        e.position.map(|t| {
            let p = self.effector_point(c);
            p + e.position_weight * (t - p)
        })
    }

    /// Weighted position error vector of effector `c` (zero without a position target).
    #[inline]
    pub fn position_error(&self, c: usize) -> Vec3 {
        let e = &self.effs[c];
        match e.position {
            Some(t) => e.position_weight * (t - self.effector_point(c)),
            None => Vec3::ZERO,
        }
    }

    /// Orientation error of effector `c` as a model-space rotation vector (radians).
    #[inline]
    pub fn orientation_error(&self, c: usize) -> Vec3 {
        let e = &self.effs[c];
        match e.orientation {
            Some(q) => rotation_vector(q * self.rot[e.joint as usize].inverse()),
            None => Vec3::ZERO,
        }
    }

    /// The weighted squared error over all effectors (orientation scaled by the chain
    /// length), and whether every effector is within its tolerances — checked against 0.9
    /// of each tolerance, so that the errors measured afterwards on the real model
    /// matrices (rounded differently) are within the full tolerance. One pass: each
    /// effector's errors are computed once.
    pub fn evaluate(&self) -> (f32, bool) {
        let l = self.length;
        let mut sum = 0.0;
        let mut reached = true;
        for c in 0..self.effs.len() {
            let e = &self.effs[c];
            let w2 = e.weight * e.weight;
            let p = self.position_error(c);
            sum += w2 * p.length_squared();
            reached &= p.length() <= 0.9 * e.tolerance;
            if e.orientation.is_some() {
                let o = self.orientation_error(c);
                sum += w2 * (e.orientation_weight * l).powi(2) * o.length_squared();
                reached &=
                    e.orientation_weight <= 0.0 || o.length() <= 0.9 * e.orientation_tolerance;
            }
        }
        (sum, reached)
    }

    /// True when every effector is within its tolerances (see [`Self::evaluate`]).
    pub fn all_reached(&self) -> bool {
        self.evaluate().1
    }

    /// Weighted squared error over all effectors (see [`Self::evaluate`]).
    pub fn cost(&self) -> f32 {
        self.evaluate().0
    }

    /// Clamps joint `k` into its limits.
    #[inline]
    pub fn clamp(&mut self, k: usize) {
        if !matches!(self.kinds[k], JointKind::Free) {
            constraints::clamp_local(
                &self.kinds[k],
                &self.rest[k],
                self.bone_axis[k],
                &mut self.local[k],
            );
        } else {
            self.local[k].rotation = self.local[k].rotation.normalize();
        }
    }

    /// Applies a model-space rotation `delta` about joint `k`'s origin to its local
    /// rotation (no clamping, no FK).
    #[inline]
    pub fn rotate_world(&mut self, k: usize, delta: Quat) {
        let (_, pq, _) = self.parent_frame(k);
        let l = &mut self.local[k];
        l.rotation = (pq.inverse() * delta * pq * l.rotation).normalize();
    }

    /// Rotates joint `k` about its model-space axis `axis` (unit) by the angle that best
    /// takes the model-space vectors `from[i]` to `to[i]` (weights `w[i]`), as a hinge.
    /// Returns the angle.
    #[inline]
    pub fn best_angle(axis: Vec3, pairs: &[(Vec3, Vec3, f32)]) -> f32 {
        let mut s = 0.0;
        let mut c = 0.0;
        for &(u, v, w) in pairs {
            let uu = u - axis * u.dot(axis);
            let vv = v - axis * v.dot(axis);
            s += w * axis.dot(uu.cross(vv));
            c += w * uu.dot(vv);
        }
        if s == 0.0 && c == 0.0 {
            0.0
        } else {
            s.atan2(c)
        }
    }

    /// Model-space hinge axis of hinge joint `k` (unit), from its current rotation.
    #[inline]
    pub fn hinge_axis_world(&self, k: usize, axis: Vec3) -> Vec3 {
        (self.rot[k] * axis).normalize_or(Vec3::X)
    }

    /// Model-space direction of prismatic joint `k`'s slide per metre of slide (not unit:
    /// includes the parent's scale).
    #[inline]
    pub fn prismatic_dir_world(&self, k: usize, axis: Vec3) -> Vec3 {
        let (_, pq, ps) = self.parent_frame(k);
        pq * (self.rest[k].rotation * axis.normalize_or(Vec3::X)) * ps
    }

    /// Universal joint `k`'s two model-space axes.
    #[inline]
    pub fn universal_axes_world(&self, k: usize, axes: [Vec3; 2]) -> [Vec3; 2] {
        let (_, pq, _) = self.parent_frame(k);
        let a0 = axes[0].normalize_or(Vec3::X);
        let a1 = axes[1].normalize_or(Vec3::Y);
        [
            (pq * (self.rest[k].rotation * a0)).normalize_or(Vec3::X),
            (self.rot[k] * a1).normalize_or(Vec3::Y),
        ]
    }

    /// Adds `d` to universal joint `k`'s two angles.
    #[inline]
    pub fn add_universal(&mut self, k: usize, axes: [Vec3; 2], d0: f32, d1: f32) {
        let a0 = axes[0].normalize_or(Vec3::X);
        let a1 = axes[1].normalize_or(Vec3::Y);
        let rest = self.rest[k].rotation;
        let delta = positive_w((rest.inverse() * self.local[k].rotation).normalize());
        let [t0, t1] = universal_angles(delta, a0, a1);
        self.local[k].rotation =
            (rest * Quat::from_axis_angle(a0, t0 + d0) * Quat::from_axis_angle(a1, t1 + d1))
                .normalize();
    }

    /// Number of Jacobian columns of joint `k`.
    #[inline]
    pub fn dof(&self, k: usize) -> usize {
        self.kinds[k].dof()
    }
}
