//! The Jacobian family: transpose, pseudo-inverse, damped least squares and selectively
//! damped least squares, on a stacked Jacobian of every effector solved together.
//!
//! # The Jacobian
//! Columns, one per degree of freedom, as the lecture derives them: a revolute degree of
//! freedom about the unit model-space axis `n` through the joint's position `p` moves effector
//! point `E` by `n × (E − p)` and turns the effector by `n` per radian; a prismatic one with
//! model-space direction `n` moves it by `n` and does not turn it. A free or ball joint has
//! three revolute columns about the model axes X, Y, Z (its step is applied as one
//! model-space rotation vector); a hinge one about its axis; a universal joint two. A column
//! is zero in an effector's rows when the joint is not above that effector.
//!
//! Rows come in blocks of three: for each effector with a position target its (per-axis
//! weighted) position, for each with an orientation target its orientation, scaled by the
//! chain length `L` so metres and radians weigh alike; each block is multiplied by the
//! target's weight. The error vector `e` stacks the same blocks, each clamped to
//! `max_error_step · L` (Buss's D_max) so one linearised step never aims too far.
//!
//! # Steps
//! - `jt`: `Δθ = α Jᵀe` with Buss's optimal `α = ⟨e, JJᵀe⟩ / ⟨JJᵀe, JJᵀe⟩`; backtracking.
//! - `pinv`: `Δθ = Σ_{σᵢ > c·σ_max} vᵢ (uᵢ·e) / σᵢ` from the SVD, backtracking, with two
//!   ways out of singular poses. When the step needs halving, the steps truncated further
//!   (without the smallest singular value, then the next, …) are tried too, and the best
//!   taken: near a singularity the small singular value's direction asks for a huge step
//!   that the arm cannot follow (a stretched arm lengthening), and clamping it shrinks the
//!   useful directions with it, so the truncated step wins. At a stationary point that is
//!   not the target (a straight arm whose target lies along it, one folded or pointing
//!   away from it) the first order sees no way on: after the transpose direction, joint
//!   directions that leave the effector still to first order are tried, then turns of the
//!   root, and the curvature decides.
//! - `dls`: `Δθ = Jᵀ (JJᵀ + λ²I)⁻¹ e` (or `(JᵀJ + λ²I)⁻¹ Jᵀe` when there are fewer
//!   columns than rows), by Cholesky; the damping adapts Levenberg–Marquardt style: a step
//!   that lowers the error is kept and λ halves; one that does not is undone and λ grows
//!   fourfold. Near a singularity or out of reach the undamped step fails, so λ grows exactly
//!   there; far from one it shrinks towards plain Gauss–Newton.
//! - `sdls`: Buss & Kim 2005: each singular direction `i` gets its own clamp
//!   `γᵢ = γ_max · min(1, Nᵢ / Mᵢ)`, `Nᵢ = Σ_l ‖uᵢ,l‖`, `Mᵢ = σᵢ⁻¹ Σⱼ |vⱼᵢ| Σ_l ‖J_lj‖`
//!   (`l` over the 3-row blocks), and the sum is clamped to `γ_max` again
//!   (`SolveSettings::sdls_gamma_max`, default 5π: see there why not Buss and Kim's π/4).
//!   Unlike Buss and Kim, a step that does not lower the error is halved (backtracking),
//!   and the solve ends when none helps, so an unreachable target leaves the chain
//!   stretched and still instead of oscillating.
//!
//! `pinv` and `sdls` take the thin SVD from the eigen-decomposition of the smaller Gram
//! matrix (nalgebra's `SymmetricEigen`, on the stack up to 6 × 6), which for the usual
//! 6 × n or 3 × n Jacobian costs a fraction of a full SVD of the dynamic matrix; `dls`
//! solves with nalgebra's Cholesky, also on the stack up to 6 × 6. That decomposition is
//! most of an SDLS iteration on a 6-D target (about 55 % of arm7-6d's time).
//!
//! Every step is clamped into the joint limits before the next Jacobian; the best pose seen
//! is the one kept, so an unreachable target never ends on an oscillation. A hinge is
//! stepped as its one parameter: its angle (measured once per solve, then carried) moves by
//! the step and is clamped as a number, and its rotation is set from it, so no rotation is
//! composed and projected back onto the axis.
//!
//! # Layout
//! `build` fills the Jacobian and the error vector and applies a step to the pose; `svd`
//! holds the Gram matrices and the thin SVD taken from them; `transpose`, `dls`, `pinv`
//! and `sdls` each compute their step; `control` runs the iterations: line searches,
//! the adaptive damping, restarts and the best pose kept.

mod build;
mod control;
mod dls;
mod pinv;
mod sdls;
mod svd;
mod transpose;

pub(crate) use control::solve;

use glam::{Quat, Vec3};
use nalgebra::{DMatrix, DVector};
use puppetry_rig::Transform;

/// Scratch buffers, kept in the context between solves.
#[derive(Default)]
pub(crate) struct Scratch {
    jac: DMatrix<f64>,
    err: DVector<f64>,
    step: DVector<f64>,
    tmp: DVector<f64>,
    normal: DMatrix<f64>,
    /// Thin SVD of `jac`: `u` (m × k), `sigma` (k), `v` (n × k).
    u: DMatrix<f64>,
    sigma: DVector<f64>,
    v: DMatrix<f64>,
    /// The pose each step starts from (restored when a step is rejected), and the
    /// angles of its hinges (0 for other joints): the Jacobian solvers step a hinge's
    /// angle and set its rotation from it, instead of composing rotations and
    /// projecting the result back onto the axis and into the limits.
    saved: Vec<Transform>,
    saved_angles: Vec<f32>,
    /// The model-space positions, rotations and scales of `saved`: a free or ball joint's
    /// step is a model-space rotation turned into a local one through its parent's model
    /// rotation, which must be the saved pose's, not that of the last step tried.
    saved_pos: Vec<Vec3>,
    saved_rot: Vec<Quat>,
    saved_scl: Vec<f32>,
    /// The hinge angles of the pose the last `apply` made.
    angles: Vec<f32>,
    best: Vec<Transform>,
    start: Vec<Transform>,
    rows: usize,
    cols: usize,
    /// Whether the last thin SVD's condition allows the next one in `f32` (see
    /// [`SINGLE_PRECISION_CONDITION`](svd::SINGLE_PRECISION_CONDITION)).
    well_conditioned: bool,
}
