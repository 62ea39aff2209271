//! FABRIK, forward and backward reaching (Aristidou & Lasenby 2011), in its multi-end-effector
//! form, on any tree of joints solved together.
//!
//! One iteration:
//! 1. **Forward** (effectors to root, children before parents): each effector joint is put
//!    at its target (for an effector offset, the joint is placed so its offset bone reaches
//!    back from the target; with an orientation target, exactly `T − R_T · offset`); every
//!    other joint at the weighted centroid of the positions its children propose, each child
//!    proposing the point at its bone length from its new position towards the joint's old
//!    one. A sub-base shared by several chains (the spine under both arms) thus averages its
//!    branches, weighted by the targets' weights.
//! 2. **Backward** (root to effectors): the root stays; each joint in turn is turned, from
//!    its parent's new frame, so that its children's bones point at their forward positions:
//!    by the shortest arc for one child (which keeps the joint's twist, so twist is restored
//!    after the positional solve), by Horn's best rotation for several. The constraints are
//!    applied here, joint by joint: a hinge turns only about its axis (its bones stay in the
//!    hinge plane), a ball's swing stays in its cone, a universal joint within its two
//!    ranges. The next joints are then placed from the constrained frame, so the output
//!    never leaves the limits. An effector joint with an orientation target is turned to it.
//!
//! After each iteration the change it made to the joints is extrapolated, kept only when
//! it lowers the error (the accelerator `ccd` also uses): with several effectors on a shared
//! sub-base the centroid averaging otherwise creeps (fullbody4: 36 iterations on average,
//! 98 % reached in 100, against 12 and 99.8 %).
//!
//! With limits the two passes can pin the chain at a pose that is not a minimum of the
//! error (the forward pass proposes positions the limited joints cannot take; the backward
//! pass clamps back to the same pose). When an iteration gains less than 1 % on a group
//! with constrained joints, one CCD sweep follows (each joint turned within its limits
//! towards its effector's target), kept when it helps: chain7 with limits on every joint
//! goes from 79 % to 99.7 % reached in 100 iterations.
//!
//! Prismatic joints keep their length (FABRIK moves bones of fixed length); fixed joints are
//! not turned.

use crate::ccd::{self, best_rotation};
use crate::group::{Group, NONE, arc};
use glam::{Quat, Vec3};
use puppetry_rig::{JointKind, Transform};

/// Scratch buffers, kept in the context between solves.
#[derive(Default)]
pub(crate) struct Scratch {
    forward: Vec<Vec3>,
    sum: Vec<Vec3>,
    wsum: Vec<f32>,
    length: Vec<f32>,
    child_start: Vec<u32>,
    children: Vec<u32>,
    cursor: Vec<u32>,
    pairs: Vec<(Vec3, Vec3, f32)>,
    /// Local transforms after the previous iteration, and after this one before the
    /// extrapolation.
    previous: Vec<Transform>,
    current: Vec<Transform>,
}

/// Runs FABRIK on a group; returns the iterations used.
pub(crate) fn solve(g: &mut Group, s: &mut Scratch, max_iterations: u32) -> u32 {
    let n = g.len();
    if g.all_reached() {
        return 0;
    }
    if is_plain_serial(g) {
        return solve_serial(g, s, max_iterations);
    }
    s.forward.clear();
    s.forward.resize(n, Vec3::ZERO);
    s.sum.clear();
    s.sum.resize(n, Vec3::ZERO);
    s.wsum.clear();
    s.wsum.resize(n, 0.0);
    s.length.clear();
    s.length.extend((0..n).map(|k| match g.parent[k] {
        NONE => 0.0,
        p => (g.pos[k] - g.pos[p as usize]).length(),
    }));
    // Children lists (CSR).
    s.child_start.clear();
    s.child_start.resize(n + 1, 0);
    for k in 0..n {
        if g.parent[k] != NONE {
            s.child_start[g.parent[k] as usize + 1] += 1;
        }
    }
    for k in 0..n {
        s.child_start[k + 1] += s.child_start[k];
    }
    s.children.clear();
    s.children.resize(s.child_start[n] as usize, 0);
    s.cursor.clear();
    s.cursor.extend_from_slice(&s.child_start);
    for k in 0..n {
        if g.parent[k] != NONE {
            let p = g.parent[k] as usize;
            s.children[s.cursor[p] as usize] = k as u32;
            s.cursor[p] += 1;
        }
    }

    let constrained = g.kinds.iter().any(|k| !matches!(k, JointKind::Free));
    let mut prev = g.cost();
    let mut stalled = 0;
    let mut iterations = 0;
    let mut beta = ccd::BETA_START;
    s.previous.clear();
    s.previous.extend_from_slice(&g.local);
    for it in 0..max_iterations {
        iterations = it + 1;
        forward(g, s);
        backward(g, s);
        if g.all_reached() {
            break;
        }
        let mut cost = g.cost();
        // Several effectors pulling on a shared sub-base (the spine under both arms) make
        // the centroid averaging creep; the same accepted-only extrapolation as CCD's.
        if it > 0 {
            s.current.clear();
            s.current.extend_from_slice(&g.local);
            ccd::extrapolate(g, &s.previous, &s.current, beta);
            let extrapolated = g.cost();
            if extrapolated < cost {
                cost = extrapolated;
                beta = (beta * 2.0).min(ccd::BETA_MAX);
            } else {
                g.local.copy_from_slice(&s.current);
                g.fk();
                beta = (beta * 0.5).max(ccd::BETA_MIN);
            }
        }
        s.previous.clear();
        s.previous.extend_from_slice(&g.local);
        if g.all_reached() {
            break;
        }
        let stall = prev - cost <= 1e-9 * prev.max(1e-12) + 1e-14 * g.length * g.length;
        // Limits can pin the passes at, or crawl near, a pose that is not a minimum of the
        // error: the forward pass proposes positions the limited joints cannot take, and
        // the backward pass clamps back to (nearly) the same pose. When the passes gain
        // less than 1 %, one CCD sweep (each joint turned within its limits towards the
        // effector's target, effector to root) moves the chain on; the passes go on from
        // there. chain7 with limits on every joint: 79 % reached in 100 iterations without
        // the sweep, 99.7 % with it.
        if constrained && prev - cost <= 1e-2 * prev {
            ccd::sweep(g);
            if g.all_reached() {
                break;
            }
            let swept = g.cost();
            if swept < cost - 1e-9 * cost.max(1e-12) {
                s.previous.clear();
                s.previous.extend_from_slice(&g.local);
                prev = swept;
                stalled = 0;
                continue;
            }
            // No gain (several effectors pulling apart): back to the passes' pose.
            g.local.copy_from_slice(&s.previous);
            g.fk();
        }
        if stall {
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

fn forward(g: &Group, s: &mut Scratch) {
    let n = g.len();
    for k in 0..n {
        s.sum[k] = Vec3::ZERO;
        s.wsum[k] = 0.0;
    }
    for (c, e) in g.effs.iter().enumerate() {
        let Some(t) = g.aim_point(c) else { continue };
        let k = e.joint as usize;
        let offset = e.offset * g.scl[k];
        let desired = match e.orientation {
            Some(q) if e.orientation_weight > 0.0 && !fixed_rotation(&g.kinds[k]) => {
                t - g.rot[k].slerp(q, e.orientation_weight.min(1.0)) * offset
            }
            _ => {
                let len = offset.length();
                if len > 0.0 {
                    t + (g.pos[k] - t).normalize_or(g.rot[k] * -offset / len) * len
                } else {
                    t
                }
            }
        };
        let w = e.weight.max(1e-6);
        s.sum[k] += desired * w;
        s.wsum[k] += w;
    }
    for k in (0..n).rev() {
        let w = s.wsum[k];
        s.forward[k] = if w > 0.0 { s.sum[k] / w } else { g.pos[k] };
        let p = g.parent[k];
        if p == NONE || w <= 0.0 {
            continue;
        }
        let p = p as usize;
        let here = s.forward[k];
        let dir = (g.pos[p] - here).normalize_or((g.pos[p] - g.pos[k]).normalize_or(Vec3::ZERO));
        s.sum[p] += (here + dir * s.length[k]) * w;
        s.wsum[p] += w;
    }
}

#[inline]
fn fixed_rotation(kind: &JointKind) -> bool {
    matches!(kind, JointKind::Fixed | JointKind::Prismatic { .. })
}

fn backward(g: &mut Group, s: &mut Scratch) {
    let n = g.len();
    for k in 0..n {
        g.fk_joint(k);
        if fixed_rotation(&g.kinds[k]) {
            continue;
        }
        let p = g.pos[k];
        s.pairs.clear();
        for i in s.child_start[k]..s.child_start[k + 1] {
            let c = s.children[i as usize] as usize;
            if s.wsum[c] > 0.0 {
                let from = g.rot[k] * (g.local[c].translation * g.scl[k]);
                s.pairs.push((from, s.forward[c] - p, s.wsum[c]));
            }
        }
        let mut oriented = false;
        for (c, e) in g.effs.iter().enumerate() {
            if e.joint as usize != k {
                continue;
            }
            if let Some(q) = e.orientation
                && e.orientation_weight > 0.0
            {
                let want = g.rot[k].slerp(q, e.orientation_weight.min(1.0));
                let delta = want * g.rot[k].inverse();
                let (_, pq, _) = g.parent_frame(k);
                g.local[k].rotation = (pq.inverse() * delta * pq * g.local[k].rotation).normalize();
                oriented = true;
                break;
            }
            let offset = e.offset * g.scl[k];
            if offset != Vec3::ZERO
                && let Some(t) = g.aim_point(c)
            {
                s.pairs.push((g.rot[k] * offset, t - p, e.weight.max(1e-6)));
            }
        }
        if !oriented {
            if s.pairs.is_empty() {
                continue;
            }
            match g.kinds[k] {
                JointKind::Hinge { axis, .. } => {
                    let n = g.hinge_axis_world(k, axis);
                    let angle = Group::best_angle(n, &s.pairs);
                    let axis = axis.normalize_or(Vec3::X);
                    g.local[k].rotation =
                        (g.local[k].rotation * Quat::from_axis_angle(axis, angle)).normalize();
                }
                JointKind::Universal { axes, .. } => {
                    let [n0, n1] = g.universal_axes_world(k, axes);
                    let t0 = Group::best_angle(n0, &s.pairs);
                    let r0 = Quat::from_axis_angle(n0, t0);
                    for pair in s.pairs.iter_mut() {
                        pair.0 = r0 * pair.0;
                    }
                    let t1 = Group::best_angle(r0 * n1, &s.pairs);
                    g.add_universal(k, axes, t0, t1);
                }
                _ => {
                    let delta = if s.pairs.len() == 1 {
                        arc(s.pairs[0].0, s.pairs[0].1)
                    } else {
                        best_rotation(&s.pairs)
                    };
                    g.rotate_world(k, delta);
                }
            }
        }
        g.clamp(k);
        g.fk_joint(k);
    }
}

/// A single unconstrained chain with a plain position target: FABRIK on points alone, the
/// joints turned once at the end (the paper's original form, and much cheaper).
fn is_plain_serial(g: &Group) -> bool {
    if g.effs.len() != 1 {
        return false;
    }
    let e = &g.effs[0];
    e.position.is_some()
        && (e.orientation.is_none() || e.orientation_weight <= 0.0)
        && e.position_weight == Vec3::ONE
        && e.joint as usize == g.len() - 1
        && g.kinds.iter().all(|k| matches!(k, JointKind::Free))
        && (1..g.len()).all(|k| g.parent[k] as usize == k - 1)
}

fn solve_serial(g: &mut Group, s: &mut Scratch, max_iterations: u32) -> u32 {
    let n = g.len();
    let e = g.effs[0];
    let Some(target) = e.position else { return 0 };
    let offset = e.offset * g.scl[n - 1];
    let tip = offset != Vec3::ZERO;
    let m = n + usize::from(tip);
    let pts = &mut s.forward;
    pts.clear();
    pts.extend_from_slice(&g.pos);
    if tip {
        pts.push(g.effector_point(0));
    }
    let len = &mut s.length;
    len.clear();
    len.push(0.0);
    for k in 1..m {
        len.push((pts[k] - pts[k - 1]).length());
    }
    let root = pts[0];
    let total: f32 = len.iter().sum();
    let tol2 = (0.9 * e.tolerance).powi(2);
    let mut iterations = 0;
    let to_target = target - root;
    if to_target.length() >= total {
        // Out of reach: straighten towards the target (Aristidou & Lasenby, step 1).
        let dir = to_target.normalize_or((pts[m - 1] - root).normalize_or(Vec3::Y));
        for k in 1..m {
            pts[k] = pts[k - 1] + dir * len[k];
        }
        iterations = 1;
    } else {
        let mut prev = (pts[m - 1] - target).length_squared();
        let mut stalled = 0;
        while iterations < max_iterations && prev > tol2 {
            iterations += 1;
            pts[m - 1] = target;
            for k in (0..m - 1).rev() {
                let d = pts[k] - pts[k + 1];
                let l2 = d.length_squared();
                pts[k] = if l2 > 0.0 {
                    pts[k + 1] + d * (len[k + 1] / l2.sqrt())
                } else {
                    pts[k + 1]
                };
            }
            pts[0] = root;
            for k in 1..m {
                let d = pts[k] - pts[k - 1];
                let l2 = d.length_squared();
                pts[k] = if l2 > 0.0 {
                    pts[k - 1] + d * (len[k] / l2.sqrt())
                } else {
                    pts[k - 1]
                };
            }
            let err = (pts[m - 1] - target).length_squared();
            if prev - err <= 1e-9 * prev {
                stalled += 1;
                if stalled >= 3 {
                    break;
                }
            } else {
                stalled = 0;
            }
            prev = err;
        }
    }
    // Turn each joint so that its bone points at the next point (shortest arc: keeps twist).
    for k in 0..n {
        g.fk_joint(k);
        let from = if k + 1 < n {
            g.rot[k] * (g.local[k + 1].translation * g.scl[k])
        } else if tip {
            g.rot[k] * offset
        } else {
            continue;
        };
        let to = pts[k + 1] - g.pos[k];
        g.rotate_world(k, arc(from, to));
        g.fk_joint(k);
    }
    iterations
}
