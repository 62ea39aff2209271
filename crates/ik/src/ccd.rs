//! Cyclic coordinate descent: one joint at a time, from the effector up to the chain's root,
//! each joint turned by the rotation its degrees of freedom allow that best brings the
//! effector to the target; the joint is clamped into its limits before the next one moves.
//!
//! Per kind: a free or ball joint takes the shortest arc from `E − p` to `T − p` (with an
//! orientation target, the best rotation for the position and the effector's axes
//! together, by Horn's quaternion method); a hinge the best angle about its axis (closed
//! form, `atan2` of the summed cross and dot products of the projected vectors); a universal
//! joint two such hinge steps; a prismatic joint the slide that projects `T − E` onto its
//! axis.

use crate::constraints::positive_w;
use crate::group::{Group, NONE, arc};
use glam::{Quat, Vec3};
use puppetry_rig::{JointKind, Transform};

/// Scratch buffers, kept in the context between solves.
#[derive(Default)]
pub(crate) struct Scratch {
    /// Local transforms after the previous sweep.
    previous: Vec<Transform>,
    /// Local transforms after this sweep, before the extrapolation.
    current: Vec<Transform>,
}

/// Extrapolation factor a sweep starts with, and its bounds.
pub(crate) const BETA_START: f32 = 2.0;
pub(crate) const BETA_MIN: f32 = 0.5;
pub(crate) const BETA_MAX: f32 = 8.0;

/// Runs CCD on a group; returns the iterations used.
///
/// Plain CCD creeps where the chain must straighten (targets near full reach): every sweep
/// removes only a fraction of the remaining bend. So after each sweep the change the sweep
/// made is extrapolated, each joint's local rotation taken `β` times further along the
/// step it just took (`q · (q_prev⁻¹ q)^β`, and the slide of a prismatic joint likewise);
/// the extrapolated pose, clamped into the limits, is kept only when it lowers the error,
/// and `β` doubles after a kept one and halves after a rejected one. The sweeps themselves
/// are unchanged CCD.
pub(crate) fn solve(g: &mut Group, s: &mut Scratch, max_iterations: u32) -> u32 {
    if g.all_reached() {
        return 0;
    }
    let mut prev = objective(g);
    let mut stalled = 0;
    let mut iterations = 0;
    let mut beta = BETA_START;
    s.previous.clear();
    s.previous.extend_from_slice(&g.local);
    for it in 0..max_iterations {
        iterations = it + 1;
        sweep(g);
        if g.all_reached() {
            break;
        }
        let mut cost = objective(g);
        if it > 0 {
            s.current.clear();
            s.current.extend_from_slice(&g.local);
            extrapolate(g, &s.previous, &s.current, beta);
            let extrapolated = objective(g);
            if extrapolated < cost {
                cost = extrapolated;
                beta = (beta * 2.0).min(BETA_MAX);
            } else {
                g.local.copy_from_slice(&s.current);
                g.fk();
                beta = (beta * 0.5).max(BETA_MIN);
            }
        }
        s.previous.clear();
        s.previous.extend_from_slice(&g.local);
        if g.all_reached() {
            break;
        }
        if prev - cost <= 1e-9 * prev.max(1e-12) + 1e-14 * g.length * g.length {
            stalled += 1;
            if stalled >= 3 {
                break;
            }
        } else {
            stalled = 0;
        }
        prev = cost;
    }
    iterations
}

/// Weight of the orientation pairs per effector weight, in units of `L²` (see [`pairs`]).
const ORIENTATION_LEVER: f32 = 0.1;

/// The error CCD descends: for each effector, `w · |weighted position error|²` plus, with
/// an orientation target, the weighted squared distances of the effector's axes from the
/// target's, `w_o · (8/3) sin²(θ/2)` (θ the orientation error), as [`pairs`] weighs them.
/// Every joint step lowers it (for one effector), unlike [`Group::cost`], whose balance of
/// metres and radians differs; so the extrapolation is judged, and a stall detected, on it.
fn objective(g: &Group) -> f32 {
    let mut sum = 0.0;
    for c in 0..g.effs.len() {
        let e = &g.effs[c];
        sum += e.weight * g.position_error(c).length_squared();
        if let Some(q) = e.orientation
            && e.orientation_weight > 0.0
        {
            let d = q * g.rot[e.joint as usize].inverse();
            let sin2 = (d.x * d.x + d.y * d.y + d.z * d.z) / d.length_squared().max(1e-30);
            let w = e.weight * e.orientation_weight * ORIENTATION_LEVER * g.length * g.length;
            sum += w * (8.0 / 3.0) * sin2;
        }
    }
    sum
}

/// Sets every movable joint `β` further along its last step, `previous` → `current`,
/// clamps it and redoes FK. The power of the step rotation is taken on its vector part
/// (`(β v, w)`, normalised: the same axis, an angle that grows with `β`, no trigonometry);
/// it need not be exact, since the caller keeps the result only when it helps.
pub(crate) fn extrapolate(g: &mut Group, previous: &[Transform], current: &[Transform], beta: f32) {
    for k in 0..g.len() {
        match g.kinds[k] {
            JointKind::Fixed => continue,
            JointKind::Prismatic { .. } => {
                let step = current[k].translation - previous[k].translation;
                g.local[k].translation = current[k].translation + step * beta;
            }
            _ => {
                let step = positive_w(previous[k].rotation.inverse() * current[k].rotation);
                let far = Quat::from_xyzw(step.x * beta, step.y * beta, step.z * beta, step.w);
                g.local[k].rotation = (current[k].rotation * far).normalize();
            }
        }
        g.clamp(k);
    }
    g.fk();
}

/// The vector pairs a joint at `p` tries to align for effector `c`: `(from, to, weight)`.
pub(crate) fn pairs(g: &Group, p: Vec3, c: usize, out: &mut [(Vec3, Vec3, f32); 4]) -> usize {
    let e = &g.effs[c];
    let mut n = 0;
    if let Some(t) = g.aim_point(c) {
        out[n] = (g.effector_point(c) - p, t - p, e.weight);
        n += 1;
    }
    if let Some(q) = e.orientation
        && e.orientation_weight > 0.0
    {
        let r = g.rot[e.joint as usize];
        // Orientation pairs weigh like a lever of 0.3 L (measured best on 6-joint arms:
        // heavier orientation terms slow the position down, lighter ones the orientation).
        let w = e.weight * e.orientation_weight * ORIENTATION_LEVER * g.length * g.length;
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            out[n] = (r * axis, q * axis, w / 3.0);
            n += 1;
            if n == 4 {
                break;
            }
        }
    }
    n
}

/// Horn's closed form: the rotation `R` maximising `Σ w · (R u) · v`.
pub(crate) fn best_rotation(pairs: &[(Vec3, Vec3, f32)]) -> Quat {
    if pairs.len() == 1 {
        return arc(pairs[0].0, pairs[0].1);
    }
    let mut s = [[0.0f64; 3]; 3];
    for &(u, v, w) in pairs {
        let (u, v, w) = (u.to_array(), v.to_array(), f64::from(w));
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] += w * f64::from(u[i]) * f64::from(v[j]);
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let n = nalgebra::Matrix4::new(
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    );
    let eig = nalgebra::SymmetricEigen::new(n);
    let mut best = 0;
    for i in 1..4 {
        if eig.eigenvalues[i] > eig.eigenvalues[best] {
            best = i;
        }
    }
    let q = eig.eigenvectors.column(best);
    let q = Quat::from_xyzw(q[1] as f32, q[2] as f32, q[3] as f32, q[0] as f32);
    if q.is_finite() && q.length_squared() > 1e-12 {
        q.normalize()
    } else {
        Quat::IDENTITY
    }
}

/// One CCD sweep: for each effector in turn, every joint from it to the root turned
/// towards its target ([`step_joint`]), FK redone below each joint as it goes.
pub(crate) fn sweep(g: &mut Group) {
    for c in 0..g.effs.len() {
        let mut k = g.effs[c].joint;
        while k != NONE {
            step_joint(g, k as usize, c);
            g.fk_from(k as usize);
            k = g.parent[k as usize];
        }
    }
}

/// One CCD step of joint `k` for effector `c` (clamped; FK not redone).
pub(crate) fn step_joint(g: &mut Group, k: usize, c: usize) {
    let p = g.pos[k];
    let mut buf = [(Vec3::ZERO, Vec3::ZERO, 0.0f32); 4];
    let n = pairs(g, p, c, &mut buf);
    if n == 0 {
        return;
    }
    let pairs = &mut buf[..n];
    match g.kinds[k] {
        JointKind::Fixed => {}
        JointKind::Prismatic { axis, .. } => {
            let Some(t) = g.aim_point(c) else { return };
            let dir = g.prismatic_dir_world(k, axis);
            let len2 = dir.length_squared();
            if len2 > 1e-12 {
                let slide = (t - g.effector_point(c)).dot(dir) / len2;
                let local_dir = g.rest[k].rotation * axis.normalize_or(Vec3::X);
                g.local[k].translation += local_dir * slide;
                g.clamp(k);
            }
        }
        JointKind::Hinge { axis, .. } => {
            let n = g.hinge_axis_world(k, axis);
            let angle = Group::best_angle(n, pairs);
            let axis = axis.normalize_or(Vec3::X);
            g.local[k].rotation =
                (g.local[k].rotation * Quat::from_axis_angle(axis, angle)).normalize();
            g.clamp(k);
        }
        JointKind::Universal { axes, .. } => {
            let [n0, n1] = g.universal_axes_world(k, axes);
            let t0 = Group::best_angle(n0, pairs);
            let r0 = Quat::from_axis_angle(n0, t0);
            for pair in pairs.iter_mut() {
                pair.0 = r0 * pair.0;
            }
            let t1 = Group::best_angle(r0 * n1, pairs);
            g.add_universal(k, axes, t0, t1);
            g.clamp(k);
        }
        JointKind::Free | JointKind::Ball { .. } => {
            let delta = best_rotation(pairs);
            g.rotate_world(k, delta);
            g.clamp(k);
        }
    }
}
