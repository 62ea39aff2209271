//! The pseudo-inverse iteration: the truncated SVD step and its ladder of further
//! truncations, then the transpose direction, then the escapes from a stationary point at a
//! singular pose.

use super::Scratch;
use super::build::{apply, restore};
use super::control::{
    LINE_SEARCH_MAX_STEP, LINE_SEARCH_TRIES, clamp_max_abs, first_lower, line_search, unit_random,
};
use super::svd::thin_svd;
use super::transpose::jt_step;
use crate::group::Group;

/// `pinv`: pseudo-random escape directions tried (each both ways, see [`escape_step`])
/// when no step lowers the cost at a singular pose.
const PINV_ESCAPES: u64 = 2;

/// `pinv`: lengths an escape direction is tried at (π/4, π/8, π/16). The derivative is
/// zero along it, so what decides is the curvature, the same at every small length.
const PINV_ESCAPE_TRIES: u32 = 3;

/// The pseudo-inverse step truncated to the singular directions with `σᵢ > floor`,
/// `Δθ = β Σᵢ vᵢ (uᵢ·e) / σᵢ`, from the last [`thin_svd`] into `s.step`, with `β ≤ 1` so
/// that no entry exceeds [`LINE_SEARCH_MAX_STEP`]. False when the step is zero (the error
/// has no component along the kept directions).
fn pinv_step(s: &mut Scratch, floor: f64) -> bool {
    let (m, n) = (s.rows, s.cols);
    s.step.fill(0.0);
    for i in 0..m.min(n) {
        let sigma = s.sigma[i];
        if sigma <= floor || sigma == 0.0 {
            continue;
        }
        let alpha = s.u.column(i).dot(&s.err);
        s.step.axpy(alpha / sigma, &s.v.column(i), 1.0);
    }
    clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
    s.step.amax() > 0.0
}

/// A way out of a stationary point at a singular pose (a straight arm whose target lies
/// along it): a deterministic pseudo-random joint direction with the singular directions
/// of `σᵢ > floor` projected out, so that the effector does not move to first order and
/// the second order (the arm bending or unfolding) decides, scaled so that its largest
/// entry is [`LINE_SEARCH_MAX_STEP`], into `s.step`. False when nothing is left after the
/// projection (a Jacobian of full column rank has no such direction).
fn escape_step(s: &mut Scratch, floor: f64, seed: u64) -> bool {
    let (m, n) = (s.rows, s.cols);
    for (c, x) in s.step.iter_mut().enumerate() {
        *x = f64::from(unit_random(
            seed.wrapping_mul(0x9E37).wrapping_add(c as u64),
        ));
    }
    for i in 0..m.min(n) {
        if s.sigma[i] > floor {
            let along = s.v.column(i).dot(&s.step);
            s.step.axpy(-along, &s.v.column(i), 1.0);
        }
    }
    // The random entries are up to 1 in size: a remainder this small is rounding.
    let amax = s.step.amax();
    if amax.is_nan() || amax <= 1e-6 {
        return false;
    }
    s.step *= LINE_SEARCH_MAX_STEP / amax;
    true
}

/// One `pinv` iteration, from `s.jac` and `s.err`; updates `(cost, reached)` and returns
/// false when no step lowers the cost (the group is then back at `s.saved`):
/// [`truncation_ladder`], else the transpose direction halved until it lowers the cost,
/// else [`escape`].
pub(super) fn pinv_iteration(
    g: &mut Group,
    s: &mut Scratch,
    cutoff: f64,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    if s.rows == 0 || s.cols == 0 {
        return false;
    }
    let smax = thin_svd(s);
    let floor = cutoff * smax;
    if smax > 0.0 && truncation_ladder(g, s, floor, (&mut *cost, &mut *reached)) {
        return true;
    }
    jt_step(s);
    clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
    if s.step.amax() > 0.0 && line_search(g, s, LINE_SEARCH_TRIES, (&mut *cost, &mut *reached)) {
        return true;
    }
    escape(g, s, (smax > 0.0).then_some(floor), (cost, reached))
}

/// The pseudo-inverse step over the singular values above `floor`, then without the
/// smallest of them, and so on down to `σ_max`'s direction alone, each halved until it
/// lowers the cost (see [`first_lower`]), from the last [`thin_svd`]. It stops at the
/// first rung whose full step lowers the cost and takes the rung of lowest cost so far;
/// false, with the group back at `s.saved`, when none lowers it.
///
/// Far from a singularity that is the first rung at full length, as in a plain line
/// search. Near one the step along the small singular value is huge and aims at a
/// first-order motion the arm cannot make (a stretched arm lengthening): clamping it
/// shrinks the useful directions with it and only a sliver of it lowers the cost, so the
/// rung without it wins.
fn truncation_ladder(
    g: &mut Group,
    s: &mut Scratch,
    mut floor: f64,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    // The rung of lowest cost that needed halving: (cost, reached, floor, scale).
    let mut best: Option<(f32, bool, f64, f64)> = None;
    // The smallest kept singular value, dropped by the next rung.
    while let Some(smallest) = s
        .sigma
        .iter()
        .copied()
        .filter(|&x| x > floor)
        .min_by(f64::total_cmp)
    {
        if pinv_step(s, floor)
            && let Some((new, new_reached, scale)) = first_lower(g, s, *cost, LINE_SEARCH_TRIES)
        {
            let better = best.is_none_or(|b| new < b.0);
            if scale == 1.0 && better {
                (*cost, *reached) = (new, new_reached);
                return true;
            }
            restore(g, s);
            if better {
                best = Some((new, new_reached, floor, scale));
            }
            if scale == 1.0 {
                break;
            }
        }
        floor = smallest;
    }
    let Some((new, new_reached, floor, scale)) = best else {
        return false;
    };
    // From the saved pose and FK, so the same pose as evaluated.
    pinv_step(s, floor);
    apply(g, s, scale);
    (*cost, *reached) = (new, new_reached);
    true
}

/// The way out of a stationary point that is not the target, where the first order sees
/// none: [`escape_step`]s that leave the effector still to first order (a straight arm
/// with its target along it bends; `floor` is the thin SVD's cut-off, `None` without
/// one), then turns of the root joint about each of its axes (an arm folded or pointing
/// away from its target), each both ways at [`PINV_ESCAPE_TRIES`] lengths; the
/// curvature decides. False, with the group back at `s.saved`, when none lowers the cost.
fn escape(
    g: &mut Group,
    s: &mut Scratch,
    floor: Option<f64>,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    let mut both_ways = |g: &mut Group, s: &mut Scratch| {
        for _ in 0..2 {
            if line_search(g, s, PINV_ESCAPE_TRIES, (&mut *cost, &mut *reached)) {
                return true;
            }
            s.step.neg_mut();
        }
        false
    };
    if let Some(floor) = floor {
        for seed in 0..PINV_ESCAPES {
            if escape_step(s, floor, seed) && both_ways(g, s) {
                return true;
            }
        }
    }
    // The root's columns come first (the joints before it, if any, are fixed).
    let root_columns = (0..g.len()).map(|k| g.dof(k)).find(|&d| d > 0);
    for c in 0..root_columns.unwrap_or(0) {
        s.step.fill(0.0);
        s.step[c] = LINE_SEARCH_MAX_STEP;
        if both_ways(g, s) {
            return true;
        }
    }
    false
}
