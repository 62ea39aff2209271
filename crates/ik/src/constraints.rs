//! Joint limits: what an "angle" is for each [`JointKind`], and the clamping functions every
//! solver (and the overlay and script crates) use to keep a joint-local pose inside them.
//!
//! # Angles, per kind
//! Every angle is measured on the joint's **rest offset**, the rotation `Δ` that takes the
//! rest local rotation to the current one:
//!
//! ```text
//!   local.rotation = rest.rotation · Δ        (Δ = rest.rotation⁻¹ · local.rotation)
//! ```
//!
//! so `Δ` acts in the joint's rest frame, the frame the kinds' joint-local axes live in.
//! `Δ` is taken with `w ≥ 0`, so every angle below lies in `(−π, π]` before it is moved into
//! a limit range (a range may be shifted by whole turns, e.g. `[2, 4]`).
//!
//! | kind | angles | how they are read from `Δ` |
//! | --- | --- | --- |
//! | `Hinge { axis, min, max }` | `θ`, with `Δ = R(axis, θ)` | the twist of `Δ` about `axis` (swing–twist split); any swing is a violation and is dropped by the clamp |
//! | `Universal { axes: [a0, a1], limits }` | `θ0, θ1`, with `Δ = R(a0, θ0) · R(a1, θ1)` | `θ0` from where `Δ` carries `a1` (signed angle about `a0`), `θ1` the twist about `a1` of what is left |
//! | `Ball { swing, twist_min, twist_max }` | swing `s`, twist `τ`, with `Δ = S · R(b, τ)` | `b` is the joint's bone axis ([`bone_axis`]); `S` the shortest rotation carrying `b` to `Δ·b`; `s` = its angle (`0 ≤ s ≤ π`) |
//! | `Prismatic { axis, min, max }` | slide `d`, metres | `local.translation = rest.translation + d · (rest.rotation · axis)`; `Δ` must be the identity |
//! | `Fixed` | none | the joint must be at its rest local transform (solvers never write a fixed joint: they leave its keyframe value) |
//! | `Free` | none | any rotation; never clamped |
//!
//! The clamp projects onto the allowed set: a hinge keeps its twist (clamped) and loses its
//! swing; a ball's swing is shortened along its own direction and its twist clamped; a
//! prismatic joint's translation is projected onto its line and clamped, its rotation reset to
//! rest. Translations of revolute joints and scales of every joint are never touched.
//! Out-of-range angles go to the nearer end of the range **on the circle**, so a hinge
//! limited to `[0.5, 1.0]` at `θ = −3.0` goes to `1.0` (2.28 rad away), not `0.5`.
//!
//! A range whose width is `2π` or more does not constrain.

use glam::{Quat, Vec3};
use puppetry_rig::{JointIndex, JointKind, Skeleton, Transform};
use std::f32::consts::{PI, TAU};

/// Angles of one joint relative to its rest rotation, per its kind (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointAngles {
    /// Hinge angle `θ`, radians.
    Hinge(f32),
    /// Universal angles `[θ0, θ1]`, radians.
    Universal([f32; 2]),
    /// Ball: swing angle (radians, `0..=π`) and twist angle (radians, `(−π, π]`).
    Ball {
        /// Angle between the rest bone axis and the current one, radians.
        swing: f32,
        /// Twist about the bone axis, radians.
        twist: f32,
    },
    /// Prismatic slide along the axis, metres from the rest translation.
    Prismatic(f32),
    /// A fixed or free joint has no measured angles.
    None,
}

/// The joint-local bone axis of `joint` that a ball joint's swing and twist are measured
/// about: the direction of its first child's rest translation (joint-local), or, for a leaf
/// or a zero-length child, the direction of its own rest translation rotated into the
/// joint's frame, or `+Y` when that is zero too. Unit length.
#[must_use]
pub fn bone_axis(skeleton: &Skeleton, joint: JointIndex) -> Vec3 {
    let rest = skeleton.rest_pose();
    for child in skeleton.children(joint) {
        if let Some(dir) = rest[child.get()].translation.try_normalize() {
            return dir;
        }
    }
    let own = rest[joint.get()];
    own.rotation
        .inverse()
        .mul_vec3(own.translation)
        .try_normalize()
        .unwrap_or(Vec3::Y)
}

/// [`bone_axis`] for every joint, by joint index.
#[must_use]
pub fn bone_axes(skeleton: &Skeleton) -> Vec<Vec3> {
    (0..skeleton.len())
        .map(|j| bone_axis(skeleton, JointIndex(j as u32)))
        .collect()
}

/// `Δ = rest⁻¹ · local`, with `w ≥ 0`.
#[inline]
fn rest_offset(rest: &Transform, local: &Transform) -> Quat {
    positive_w((rest.rotation.inverse() * local.rotation).normalize())
}

#[inline]
pub(crate) fn positive_w(q: Quat) -> Quat {
    if q.w < 0.0 { -q } else { q }
}

/// Signed twist angle of `q` (unit, any sign) about the unit `axis`, in `(−π, π]`.
#[inline]
pub(crate) fn twist_angle(q: Quat, axis: Vec3) -> f32 {
    let q = positive_w(q);
    let s = Vec3::new(q.x, q.y, q.z).dot(axis);
    if s == 0.0 && q.w == 0.0 {
        // A half turn about an axis perpendicular to `axis`: no twist.
        return 0.0;
    }
    wrap_angle(2.0 * s.atan2(q.w))
}

/// Wraps an angle into `(−π, π]`.
#[inline]
#[must_use]
pub fn wrap_angle(a: f32) -> f32 {
    let mut a = a % TAU;
    if a > PI {
        a -= TAU;
    } else if a <= -PI {
        a += TAU;
    }
    a
}

/// Moves `angle` into `[min, max]`: by whole turns when that lands inside, else to the end
/// nearer on the circle. Ranges `2π` wide or more, and non-finite or inverted ranges
/// (`min > max` is treated as the single value `(min + max) / 2`), are handled without NaN.
#[must_use]
pub fn clamp_angle(angle: f32, min: f32, max: f32) -> f32 {
    if !(min.is_finite() && max.is_finite()) {
        return if angle.is_finite() { angle } else { 0.0 };
    }
    if min > max {
        return 0.5 * (min + max);
    }
    if max - min >= TAU {
        return angle;
    }
    // Shift into [min, min + 2π).
    let shifted = min + (angle - min).rem_euclid(TAU);
    if shifted <= max {
        return shifted;
    }
    // Outside: distance past max vs distance (the other way round) to min.
    let past_max = shifted - max;
    let before_min = min + TAU - shifted;
    if past_max <= before_min { max } else { min }
}

/// A hinge's angle: the twist of `rest⁻¹ · local` about its axis, in `(−π, π]`, not yet
/// clamped (a non-finite or zero rotation counts as the rest rotation). With
/// [`step_hinge_angle`] and [`hinge_rotation`] this is the hinge as one parameter, as the
/// Jacobian solvers step it: `hinge_rotation(step_hinge_angle(hinge_angle(l), δ))` is what
/// composing `l · R(axis, δ)` and [`clamp_local`] give.
pub(crate) fn hinge_angle(rest: &Transform, local: &Transform, axis: Vec3) -> f32 {
    let q = local.rotation;
    if q.is_finite() && q.length_squared() >= 1e-12 {
        twist_angle(rest.rotation.inverse() * q, unit(axis))
    } else {
        0.0
    }
}

/// `angle` moved by `delta` and kept in `[min, max]` as [`clamp_angle`] does (and within
/// a turn of zero for ranges of a whole turn or more); the sum itself when it is inside.
#[inline]
pub(crate) fn step_hinge_angle(angle: f32, delta: f32, min: f32, max: f32) -> f32 {
    let t = angle + delta;
    if t >= min && t <= max && t.abs() <= TAU {
        t
    } else {
        let t = clamp_angle(t, min, max);
        if t.abs() > TAU { wrap_angle(t) } else { t }
    }
}

/// The local rotation of a hinge at `angle`: `rest · R(axis, angle)`.
#[inline]
pub(crate) fn hinge_rotation(rest: &Transform, axis: Vec3, angle: f32) -> Quat {
    (rest.rotation * Quat::from_axis_angle(unit(axis), angle)).normalize()
}

/// Measures a joint's angles (see the module doc), given its rest local transform and its
/// joint-local bone axis (used by `Ball` only; see [`bone_axis`]).
#[must_use]
pub fn joint_angles(
    kind: &JointKind,
    rest: &Transform,
    bone_axis: Vec3,
    local: &Transform,
) -> JointAngles {
    let delta = rest_offset(rest, local);
    match *kind {
        JointKind::Hinge { axis, .. } => JointAngles::Hinge(twist_angle(delta, unit(axis))),
        JointKind::Universal { axes, .. } => {
            JointAngles::Universal(universal_angles(delta, unit(axes[0]), unit(axes[1])))
        }
        JointKind::Ball { .. } => {
            let (swing, twist) = swing_twist_angles(delta, unit(bone_axis));
            JointAngles::Ball { swing, twist }
        }
        JointKind::Prismatic { axis, .. } => {
            let dir = rest.rotation * unit(axis);
            JointAngles::Prismatic((local.translation - rest.translation).dot(dir))
        }
        JointKind::Fixed | JointKind::Free => JointAngles::None,
    }
}

#[inline]
fn unit(v: Vec3) -> Vec3 {
    v.try_normalize().unwrap_or(Vec3::X)
}

/// `(θ0, θ1)` with `Δ ≈ R(a0, θ0) · R(a1, θ1)`.
pub(crate) fn universal_angles(delta: Quat, a0: Vec3, a1: Vec3) -> [f32; 2] {
    let carried = delta * a1;
    let from = a1 - a0 * a1.dot(a0);
    let to = carried - a0 * carried.dot(a0);
    let t0 = if from.length_squared() < 1e-12 || to.length_squared() < 1e-12 {
        0.0
    } else {
        a0.dot(from.cross(to)).atan2(from.dot(to))
    };
    let rest = Quat::from_axis_angle(a0, -t0) * delta;
    [t0, twist_angle(rest, a1)]
}

/// `(swing, twist)` of `Δ` about the unit bone axis `b`.
fn swing_twist_angles(delta: Quat, b: Vec3) -> (f32, f32) {
    let twist = twist_angle(delta, b);
    let carried = delta * b;
    let swing = b.dot(carried).clamp(-1.0, 1.0).acos();
    (swing, twist)
}

/// How far `local` is outside its limits: the largest excess over any range, in radians for
/// angles (and for a hinge's or prismatic joint's unwanted swing), metres for slides; `0`
/// inside. Used by tests and by the overlay to colour violating joints.
#[must_use]
pub fn limit_violation(
    kind: &JointKind,
    rest: &Transform,
    bone_axis: Vec3,
    local: &Transform,
) -> f32 {
    let mut clamped = *local;
    clamp_local(kind, rest, bone_axis, &mut clamped);
    let d = clamped.rotation.inverse() * local.rotation.normalize();
    let angle = 2.0 * Vec3::new(d.x, d.y, d.z).length().atan2(d.w.abs());
    let slide = (local.translation - clamped.translation).length();
    let v = angle.max(slide);
    if v.is_finite() { v } else { f32::INFINITY }
}

/// Clamps a joint-local transform into the limits of `kind` (see the module doc for what is
/// measured and how the projection works). `rest` is the joint's rest local transform
/// (`skeleton.rest_pose()[j]`), `bone_axis` its joint-local bone axis (only `Ball` reads it;
/// see [`bone_axis`]). Returns `true` when `local` changed. A non-finite or zero rotation
/// becomes the rest rotation (clamped); the result is always finite when `rest` is.
pub fn clamp_local(
    kind: &JointKind,
    rest: &Transform,
    bone_axis: Vec3,
    local: &mut Transform,
) -> bool {
    let before = *local;
    if !local.rotation.is_finite() || local.rotation.length_squared() < 1e-12 {
        local.rotation = rest.rotation;
    }
    if !local.translation.is_finite() {
        local.translation = rest.translation;
    }
    match *kind {
        JointKind::Free => {
            local.rotation = local.rotation.normalize();
        }
        JointKind::Fixed => {
            local.rotation = rest.rotation;
            local.translation = rest.translation;
        }
        JointKind::Hinge { axis, min, max } => {
            let axis = unit(axis);
            // `rest⁻¹ · local`, not normalised: the twist angle and the twist's direction
            // do not depend on its length, and the result is normalised once at the end
            // (this runs for every joint of every iteration of every solver).
            let delta = positive_w(rest.rotation.inverse() * local.rotation);
            // The twist part of Δ about the axis, found without trigonometry; only an angle
            // outside the range needs the angle itself.
            let s = Vec3::new(delta.x, delta.y, delta.z).dot(axis);
            let twist = Quat::from_xyzw(axis.x * s, axis.y * s, axis.z * s, delta.w);
            let inside = if max - min >= TAU {
                true
            } else {
                let theta = twist_angle(delta, axis);
                let clamped = clamp_angle(theta, min, max);
                if wrap_angle(clamped - theta).abs() > 0.0 {
                    local.rotation =
                        (rest.rotation * Quat::from_axis_angle(axis, clamped)).normalize();
                    false
                } else {
                    true
                }
            };
            if inside {
                local.rotation = if twist.length_squared() > 1e-24 {
                    (rest.rotation * twist).normalize()
                } else {
                    // A half turn about a perpendicular axis: no twist at all.
                    rest.rotation
                };
            }
        }
        JointKind::Universal { axes, limits } => {
            let (a0, a1) = (unit(axes[0]), unit(axes[1]));
            let delta = rest_offset(rest, local);
            let [t0, t1] = universal_angles(delta, a0, a1);
            let t0 = clamp_angle(t0, limits[0][0], limits[0][1]);
            let t1 = clamp_angle(t1, limits[1][0], limits[1][1]);
            local.rotation =
                (rest.rotation * Quat::from_axis_angle(a0, t0) * Quat::from_axis_angle(a1, t1))
                    .normalize();
        }
        JointKind::Ball {
            swing,
            twist_min,
            twist_max,
        } => {
            let b = unit(bone_axis);
            let delta = rest_offset(rest, local);
            let twist_now = twist_angle(delta, b);
            let twist_q = Quat::from_axis_angle(b, twist_now);
            let swing_q = positive_w(delta * twist_q.inverse());
            let swing_now = 2.0 * swing_q.w.clamp(-1.0, 1.0).acos();
            let max_swing = if swing.is_finite() {
                swing.clamp(0.0, PI)
            } else {
                PI
            };
            let swing_q = if swing_now > max_swing {
                let v = Vec3::new(swing_q.x, swing_q.y, swing_q.z);
                match v.try_normalize() {
                    Some(sa) => Quat::from_axis_angle(sa, max_swing),
                    None => Quat::IDENTITY,
                }
            } else {
                swing_q
            };
            let twist = clamp_angle(twist_now, twist_min, twist_max);
            let new_delta = swing_q * Quat::from_axis_angle(b, twist);
            local.rotation = (rest.rotation * new_delta).normalize();
        }
        JointKind::Prismatic { axis, min, max } => {
            let dir = rest.rotation * unit(axis);
            let d = (local.translation - rest.translation).dot(dir);
            let d = if min <= max && min.is_finite() && max.is_finite() {
                d.clamp(min, max)
            } else if min.is_finite() && max.is_finite() {
                0.5 * (min + max)
            } else {
                d
            };
            local.translation = rest.translation + dir * d;
            local.rotation = rest.rotation;
        }
    }
    if !local.rotation.is_finite() {
        local.rotation = rest.rotation;
    }
    *local != before
}

/// The constraint of joint `j` from a per-joint slice: `Free` when the slice is shorter.
#[inline]
#[must_use]
pub fn kind_of(constraints: &[JointKind], joint: usize) -> JointKind {
    constraints.get(joint).copied().unwrap_or(JointKind::Free)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rest() -> Transform {
        Transform::from_trs(
            Vec3::new(0.0, 1.0, 0.0),
            Quat::from_rotation_x(0.3),
            Vec3::ONE,
        )
    }

    #[test]
    fn stepping_a_hinge_angle_matches_composing_and_clamping() {
        let r = rest();
        let axis = Vec3::new(0.2, 1.0, -0.3);
        let limits = [(-1.0, 0.5), (0.2, 2.9), (-2.5, 3.6), (-4.0, 4.0), (-PI, PI)];
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let mut checked = 0;
        for &(min, max) in &limits {
            let kind = JointKind::Hinge { axis, min, max };
            for _ in 0..200 {
                // Any start, swing and out-of-range twists included, and any step.
                let start = r.rotation
                    * Quat::from_axis_angle(
                        Vec3::new(next(), next(), next()).normalize(),
                        0.3 * next(),
                    )
                    * Quat::from_axis_angle(axis.normalize(), 4.0 * next());
                let local = Transform {
                    rotation: start,
                    ..r
                };
                let delta = 2.5 * next();
                let mut composed = Transform {
                    rotation: (start * Quat::from_axis_angle(axis.normalize(), delta)).normalize(),
                    ..r
                };
                clamp_local(&kind, &r, Vec3::Y, &mut composed);
                let angle = step_hinge_angle(hinge_angle(&r, &local, axis), delta, min, max);
                let stepped = hinge_rotation(&r, axis, angle);
                assert!(
                    stepped.dot(composed.rotation).abs() > 1.0 - 1e-5,
                    "limits {min}..{max}, delta {delta}: {stepped} vs {}",
                    composed.rotation
                );
                assert!(max - min >= TAU || (min - 1e-6..=max + 1e-6).contains(&angle));
                checked += 1;
            }
        }
        assert_eq!(checked, 1000);
    }

    #[test]
    fn clamp_angle_takes_the_nearer_end_on_the_circle() {
        assert_eq!(clamp_angle(0.7, 0.5, 1.0), 0.7);
        assert_eq!(clamp_angle(-3.0, 0.5, 1.0), 1.0);
        assert_eq!(clamp_angle(0.0, 0.5, 1.0), 0.5);
        assert!((clamp_angle(-3.0, 2.0, 4.0) - (-3.0 + TAU)).abs() < 1e-6);
        assert_eq!(clamp_angle(3.0, -1.0, 1.0), 1.0);
        assert_eq!(clamp_angle(-2.9, -1.0, 1.0), -1.0);
        assert_eq!(clamp_angle(5.0, -4.0, 4.0), 5.0);
    }

    #[test]
    fn hinge_angle_round_trips_and_clamps() {
        let r = rest();
        let kind = JointKind::Hinge {
            axis: Vec3::Z,
            min: -0.5,
            max: 1.0,
        };
        for i in -30..=30 {
            let theta = i as f32 * 0.1;
            let mut local = r;
            local.rotation = r.rotation * Quat::from_rotation_z(theta);
            let JointAngles::Hinge(measured) = joint_angles(&kind, &r, Vec3::Y, &local) else {
                panic!("hinge angles expected");
            };
            assert!((measured - theta).abs() < 1e-5, "{measured} vs {theta}");
            clamp_local(&kind, &r, Vec3::Y, &mut local);
            let JointAngles::Hinge(after) = joint_angles(&kind, &r, Vec3::Y, &local) else {
                panic!("hinge angles expected");
            };
            let expected = clamp_angle(theta, -0.5, 1.0);
            assert!((after - expected).abs() < 1e-5, "{after} vs {expected}");
            assert!(limit_violation(&kind, &r, Vec3::Y, &local) < 1e-3);
        }
    }

    #[test]
    fn hinge_clamp_drops_swing() {
        let r = Transform::IDENTITY;
        let kind = JointKind::Hinge {
            axis: Vec3::Z,
            min: -PI,
            max: PI,
        };
        let mut local =
            Transform::from_rotation(Quat::from_rotation_z(0.4) * Quat::from_rotation_x(0.2));
        assert!(limit_violation(&kind, &r, Vec3::Y, &local) > 0.1);
        clamp_local(&kind, &r, Vec3::Y, &mut local);
        let carried = local.rotation * Vec3::Z;
        assert!((carried - Vec3::Z).length() < 1e-5);
    }

    #[test]
    fn universal_angles_round_trip() {
        let r = rest();
        let kind = JointKind::Universal {
            axes: [Vec3::X, Vec3::Z],
            limits: [[-0.4, 0.4], [-1.0, 0.2]],
        };
        for (t0, t1) in [(0.3, -0.8), (-0.2, 0.1), (0.39, -0.99)] {
            let mut local = r;
            local.rotation = r.rotation * Quat::from_rotation_x(t0) * Quat::from_rotation_z(t1);
            let JointAngles::Universal([m0, m1]) = joint_angles(&kind, &r, Vec3::Y, &local) else {
                panic!("universal angles expected");
            };
            assert!(
                (m0 - t0).abs() < 1e-5 && (m1 - t1).abs() < 1e-5,
                "{m0} {m1}"
            );
            assert!(
                !clamp_local(&kind, &r, Vec3::Y, &mut local)
                    || limit_violation(&kind, &r, Vec3::Y, &local) < 1e-5
            );
        }
        let mut local = r;
        local.rotation = r.rotation * Quat::from_rotation_x(0.9) * Quat::from_rotation_z(0.5);
        clamp_local(&kind, &r, Vec3::Y, &mut local);
        let JointAngles::Universal([m0, m1]) = joint_angles(&kind, &r, Vec3::Y, &local) else {
            panic!("universal angles expected");
        };
        assert!(
            (m0 - 0.4).abs() < 1e-5 && (m1 - 0.2).abs() < 1e-5,
            "{m0} {m1}"
        );
    }

    #[test]
    fn ball_clamps_swing_and_twist() {
        let r = Transform::IDENTITY;
        let kind = JointKind::Ball {
            swing: 0.5,
            twist_min: -0.2,
            twist_max: 0.3,
        };
        let mut local =
            Transform::from_rotation(Quat::from_rotation_x(1.2) * Quat::from_rotation_y(0.6));
        clamp_local(&kind, &r, Vec3::Y, &mut local);
        let JointAngles::Ball { swing, twist } = joint_angles(&kind, &r, Vec3::Y, &local) else {
            panic!("ball angles expected");
        };
        assert!((swing - 0.5).abs() < 1e-5, "{swing}");
        assert!((twist - 0.3).abs() < 1e-5, "{twist}");
        // The swing direction is kept: the bone still leans towards +Z (rotation about +X).
        let bone = local.rotation * Vec3::Y;
        assert!(bone.z > 0.0 && bone.x.abs() < 1e-5, "{bone}");
        assert!(limit_violation(&kind, &r, Vec3::Y, &local) < 1e-4);
    }

    #[test]
    fn prismatic_projects_onto_its_line() {
        let r = rest();
        let kind = JointKind::Prismatic {
            axis: Vec3::X,
            min: 0.0,
            max: 0.5,
        };
        let mut local = r;
        local.translation += Vec3::new(0.9, 0.2, 0.0);
        local.rotation = Quat::from_rotation_y(1.0);
        clamp_local(&kind, &r, Vec3::Y, &mut local);
        assert!((local.translation - (r.translation + Vec3::X * 0.5)).length() < 1e-6);
        assert_eq!(local.rotation, r.rotation);
    }

    #[test]
    fn fixed_returns_to_rest_and_nan_is_repaired() {
        let r = rest();
        let mut local = Transform::from_trs(
            Vec3::splat(f32::NAN),
            Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
            Vec3::ONE,
        );
        clamp_local(&JointKind::Free, &r, Vec3::Y, &mut local);
        assert!(local.is_finite());
        assert_eq!(local.rotation, r.rotation);
        let mut local = Transform::from_rotation(Quat::from_rotation_z(1.0));
        clamp_local(&JointKind::Fixed, &r, Vec3::Y, &mut local);
        assert_eq!(local, r);
    }
}
