//! Step control: the iterations of one attempt ([`run`]: the step of each solver, the
//! line searches, the adaptive DLS damping, the stall test), and [`solve`]'s restarts from
//! perturbed poses, keeping the best pose seen.

use super::Scratch;
use super::build::{apply, build, restore, save};
use super::dls::dls_step;
use super::pinv::pinv_iteration;
use super::sdls::sdls_step;
use super::transpose::jt_step;
use crate::constraints;
use crate::group::{Group, from_rotation_vector};
use crate::problem::{SolveSettings, Solver};
use glam::{Quat, Vec3};
use nalgebra::DVector;
use puppetry_rig::{JointKind, Transform};

/// `jt` and `pinv`: the largest joint change one step may try, radians (before the line
/// search halves it).
pub(super) const LINE_SEARCH_MAX_STEP: f64 = std::f32::consts::FRAC_PI_4 as f64;

/// Lengths a line search tries: the step, then halved, at most this many in all.
pub(super) const LINE_SEARCH_TRIES: u32 = 10;

pub(super) fn clamp_max_abs(v: &mut DVector<f64>, max: f64) {
    let m = v.amax();
    if m > max && m > 0.0 {
        *v *= max / m;
    }
}

/// Tries `s.step` from the pose `s.saved`, halving it until the cost drops below `cost`
/// (`tries` lengths at most). Returns the new cost, whether it is reached and the scale
/// of the step, leaving that pose in the group; `None`, with the group back at `s.saved`,
/// when no length helps.
pub(super) fn first_lower(
    g: &mut Group,
    s: &mut Scratch,
    cost: f32,
    tries: u32,
) -> Option<(f32, bool, f64)> {
    let mut scale = 1.0;
    for _ in 0..tries {
        apply(g, s, scale);
        let (new, new_reached) = g.evaluate();
        if new < cost {
            return Some((new, new_reached, scale));
        }
        restore(g, s);
        scale *= 0.5;
    }
    None
}

/// [`first_lower`], updating `(cost, reached)` to the new pose's; false when nothing helps.
pub(super) fn line_search(
    g: &mut Group,
    s: &mut Scratch,
    tries: u32,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    match first_lower(g, s, *cost, tries) {
        Some((new, new_reached, _)) => {
            (*cost, *reached) = (new, new_reached);
            true
        }
        None => false,
    }
}

/// splitmix64, for deterministic restarts.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

pub(super) fn unit_random(seed: u64) -> f32 {
    (mix(seed) >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
}

/// Moves every joint of the group by a deterministic pseudo-random rotation of up to
/// `spread` radians from `start` (clamped).
fn perturb(g: &mut Group, start: &[Transform], attempt: u64, spread: f32) {
    g.local.copy_from_slice(start);
    for k in 0..g.len() {
        let seed = attempt.wrapping_mul(0x1000_0000_01B3) ^ (k as u64).wrapping_mul(0x9E37);
        let r = |i: u64| unit_random(seed.wrapping_add(i)) * spread;
        match g.kinds[k] {
            JointKind::Fixed | JointKind::Prismatic { .. } => {}
            JointKind::Hinge { axis, .. } => {
                let a = axis.normalize_or(Vec3::X);
                g.local[k].rotation *= Quat::from_axis_angle(a, r(0));
            }
            JointKind::Universal { axes, .. } => {
                g.add_universal(k, axes, r(0), r(1));
            }
            JointKind::Free | JointKind::Ball { .. } => {
                g.local[k].rotation *= from_rotation_vector(Vec3::new(r(0), r(1), r(2)));
            }
        }
        g.clamp(k);
    }
    g.fk();
}

/// Runs one of the Jacobian solvers on a group; returns the iterations used.
pub(crate) fn solve(
    g: &mut Group,
    s: &mut Scratch,
    solver: Solver,
    settings: &SolveSettings,
    max_iterations: u32,
) -> u32 {
    if g.all_reached() {
        return 0;
    }
    s.start.clear();
    s.start.extend_from_slice(&g.local);
    s.best.clear();
    s.best.extend_from_slice(&g.local);
    let mut best_cost = g.cost();
    let mut used = 0;
    let mut attempt = 0u64;
    loop {
        let (iters, cost) = run(g, s, solver, settings, max_iterations - used);
        used += iters;
        if cost < best_cost {
            best_cost = cost;
            s.best.copy_from_slice(&g.local);
        }
        if g.all_reached() || attempt >= u64::from(settings.restarts) || used >= max_iterations {
            break;
        }
        attempt += 1;
        let start = std::mem::take(&mut s.start);
        perturb(g, &start, attempt, 1.0);
        s.start = start;
    }
    if g.cost() > best_cost {
        g.local.copy_from_slice(&s.best);
        g.fk();
    }
    used
}

/// One attempt; returns (iterations, final cost). Leaves the best pose of the attempt in
/// the group.
fn run(
    g: &mut Group,
    s: &mut Scratch,
    solver: Solver,
    settings: &SolveSettings,
    budget: u32,
) -> (u32, f32) {
    let dmax = settings.max_error_step.max(1e-3) * g.length;
    let (mut cost, mut reached) = g.evaluate();
    let mut lambda = f64::from(settings.dls_damping.max(1e-6) * g.length);
    let lambda_min = 1e-7 * f64::from(g.length);
    let lambda_max = 1e4 * f64::from(g.length);
    let mut stalled = 0;
    let mut iterations = 0;
    s.angles.clear();
    s.angles.extend((0..g.len()).map(|k| match g.kinds[k] {
        JointKind::Hinge { axis, .. } => constraints::hinge_angle(&g.rest[k], &g.local[k], axis),
        _ => 0.0,
    }));
    s.well_conditioned = false;
    while iterations < budget {
        if reached {
            break;
        }
        iterations += 1;
        build(g, s, dmax);
        save(g, s);
        let before = cost;
        match solver {
            Solver::TwoBone | Solver::Ccd | Solver::Fabrik | Solver::DampedLeastSquares => {
                dls_step(s, lambda);
                apply(g, s, 1.0);
                let (new, new_reached) = g.evaluate();
                if new < cost {
                    cost = new;
                    reached = new_reached;
                    lambda = (lambda * 0.5).max(lambda_min);
                } else {
                    restore(g, s);
                    lambda *= 4.0;
                    if lambda > lambda_max {
                        break;
                    }
                    continue;
                }
            }
            Solver::SelectivelyDamped => {
                sdls_step(s, f64::from(settings.sdls_gamma_max));
                // Buss and Kim take every SDLS step; a step that does not lower the cost
                // is halved here instead (at most 10 times), and none helping ends the
                // solve: on a reachable target the full step nearly always helps, and an
                // unreachable one no longer makes the stretched chain oscillate.
                if !line_search(g, s, LINE_SEARCH_TRIES, (&mut cost, &mut reached)) {
                    break;
                }
            }
            Solver::PseudoInverse => {
                let cutoff = f64::from(settings.pinv_cutoff);
                if !pinv_iteration(g, s, cutoff, (&mut cost, &mut reached)) {
                    break;
                }
            }
            Solver::JacobianTranspose => {
                jt_step(s);
                clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
                if !line_search(g, s, LINE_SEARCH_TRIES, (&mut cost, &mut reached)) {
                    break;
                }
            }
        }
        if before - cost <= 1e-7 * before {
            stalled += 1;
            if stalled >= 4 {
                break;
            }
        } else {
            stalled = 0;
        }
    }
    (iterations, cost)
}
