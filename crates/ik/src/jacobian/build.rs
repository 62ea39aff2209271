//! The Jacobian and the error vector of a group's current pose ([`build`]), and a step
//! applied to the pose a step starts from ([`apply`], [`save`], [`restore`]).

use super::Scratch;
use crate::constraints;
use crate::group::{Group, from_rotation_vector};
use glam::{Vec3, Vec3A};
use puppetry_rig::JointKind;

fn clamp_mag(v: Vec3, max: f32) -> Vec3 {
    let l = v.length();
    if l > max && l > 0.0 { v * (max / l) } else { v }
}

/// Fills `s.jac` and `s.err` for the group's current pose.
pub(super) fn build(g: &Group, s: &mut Scratch, dmax: f32) {
    let l = g.length;
    let mut rows = 0;
    for e in &g.effs {
        if e.position.is_some() {
            rows += 3;
        }
        if e.orientation.is_some() && e.orientation_weight > 0.0 {
            rows += 3;
        }
    }
    let cols: usize = (0..g.len()).map(|k| g.dof(k)).sum();
    if s.jac.nrows() != rows || s.jac.ncols() != cols {
        s.jac.resize_mut(rows, cols, 0.0);
        s.err.resize_vertically_mut(rows, 0.0);
        s.step.resize_vertically_mut(cols, 0.0);
    }
    s.rows = rows;
    s.cols = cols;
    s.jac.fill(0.0);
    // Error vector.
    let mut r = 0;
    for c in 0..g.effs.len() {
        let e = &g.effs[c];
        if e.position.is_some() {
            let v = clamp_mag(g.position_error(c), dmax) * e.weight;
            s.err[r] = f64::from(v.x);
            s.err[r + 1] = f64::from(v.y);
            s.err[r + 2] = f64::from(v.z);
            r += 3;
        }
        if e.orientation.is_some() && e.orientation_weight > 0.0 {
            let v = clamp_mag(g.orientation_error(c) * (l * e.orientation_weight), dmax) * e.weight;
            s.err[r] = f64::from(v.x);
            s.err[r + 1] = f64::from(v.y);
            s.err[r + 2] = f64::from(v.z);
            r += 3;
        }
    }
    // Columns.
    let mut col = 0;
    for k in 0..g.len() {
        // 16-byte vectors: stored and reloaded whole (a Vec3 is written as 8 + 4 bytes
        // and read back by loads that straddle the two, which defeats store forwarding).
        let mut axes = [Vec3A::ZERO; 3];
        let (count, slide) = match g.kinds[k] {
            JointKind::Fixed => (0, false),
            JointKind::Free | JointKind::Ball { .. } => {
                axes = [Vec3A::X, Vec3A::Y, Vec3A::Z];
                (3, false)
            }
            JointKind::Hinge { axis, .. } => {
                axes[0] = g.hinge_axis_world(k, axis).into();
                (1, false)
            }
            JointKind::Universal { axes: a, .. } => {
                let [n0, n1] = g.universal_axes_world(k, a);
                axes[0] = n0.into();
                axes[1] = n1.into();
                (2, false)
            }
            JointKind::Prismatic { axis, .. } => {
                axes[0] = g.prismatic_dir_world(k, axis).into();
                (1, true)
            }
        };
        let p = g.pos[k];
        for n in axes[..count].iter().map(|&n| Vec3::from(n)) {
            let mut r = 0;
            for c in 0..g.effs.len() {
                let e = &g.effs[c];
                let moves = g.affects[k] & (1u64 << c) != 0;
                if e.position.is_some() {
                    if moves {
                        let v = if slide {
                            n
                        } else {
                            n.cross(g.effector_point(c) - p)
                        } * e.position_weight
                            * e.weight;
                        s.jac[(r, col)] = f64::from(v.x);
                        s.jac[(r + 1, col)] = f64::from(v.y);
                        s.jac[(r + 2, col)] = f64::from(v.z);
                    }
                    r += 3;
                }
                if e.orientation.is_some() && e.orientation_weight > 0.0 {
                    if moves && !slide {
                        let v = n * (l * e.orientation_weight * e.weight);
                        s.jac[(r, col)] = f64::from(v.x);
                        s.jac[(r + 1, col)] = f64::from(v.y);
                        s.jac[(r + 2, col)] = f64::from(v.z);
                    }
                    r += 3;
                }
            }
            col += 1;
        }
    }
}

/// Applies `scale · s.step` to the pose `s.saved` (which `g.local` holds on entry),
/// clamped into the limits, and redoes FK.
pub(super) fn apply(g: &mut Group, s: &mut Scratch, scale: f64) {
    let mut i = 0;
    let step = &s.step;
    let d = |i: usize| (step[i] * scale) as f32;
    for k in 0..g.len() {
        match g.kinds[k] {
            JointKind::Fixed => continue,
            JointKind::Free | JointKind::Ball { .. } => {
                let v = Vec3::new(d(i), d(i + 1), d(i + 2));
                i += 3;
                g.rotate_world(k, from_rotation_vector(v));
            }
            JointKind::Hinge { axis, min, max } => {
                // Within the limits by construction: no clamp to run.
                let angle = constraints::step_hinge_angle(s.saved_angles[k], d(i), min, max);
                s.angles[k] = angle;
                g.local[k].rotation = constraints::hinge_rotation(&g.rest[k], axis, angle);
                i += 1;
                continue;
            }
            JointKind::Universal { axes, .. } => {
                g.add_universal(k, axes, d(i), d(i + 1));
                i += 2;
            }
            JointKind::Prismatic { axis, .. } => {
                let dir = g.rest[k].rotation * axis.normalize_or(Vec3::X);
                g.local[k].translation += dir * d(i);
                i += 1;
            }
        }
        g.clamp(k);
    }
    g.fk();
}

/// Remembers the group's pose, hinge angles and FK as the one each step starts from.
pub(super) fn save(g: &Group, s: &mut Scratch) {
    s.saved.clone_from(&g.local);
    s.saved_angles.clone_from(&s.angles);
    s.saved_pos.clone_from(&g.pos);
    s.saved_rot.clone_from(&g.rot);
    s.saved_scl.clone_from(&g.scl);
}

/// Puts the group back at `s.saved`, FK included.
pub(super) fn restore(g: &mut Group, s: &mut Scratch) {
    g.local.copy_from_slice(&s.saved);
    s.angles.copy_from_slice(&s.saved_angles);
    g.pos.copy_from_slice(&s.saved_pos);
    g.rot.copy_from_slice(&s.saved_rot);
    g.scl.copy_from_slice(&s.saved_scl);
}
