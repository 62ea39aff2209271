//! Inverse kinematics for puppetry: the closed-form two-bone solve, CCD, FABRIK (with its
//! multi-effector form) and the Jacobian family (transpose, pseudo-inverse, damped and
//! selectively damped least squares), with joint limits, several effectors and FK/IK
//! blending.
//!
//! # Data flow
//! ```text
//!  sampled local pose ─┐                                  ┌─▶ local pose (corrected, blended)
//!  model matrices ─────┼─▶ solve(problems, constraints) ──┼─▶ model matrices (chain sub-trees redone)
//!  IkProblem[] ────────┘   (validate → group → solve      └─▶ SolveReport[] (errors, iterations, reached)
//!                           → blend → local→model)
//! ```
//! IK runs after keyframe sampling, on the sampled pose: it writes joint-local corrections,
//! blends them against the keyframe values with each chain's weight, and redoes local→model
//! from each chain's root only. An [`IkProblem`] is a [`Chain`] (root joint .. effector joint,
//! with an optional effector offset), a [`Target`] (model-space position and/or orientation,
//! weights), a [`Solver`] and a weight. Limits come as one [`puppetry_rig::JointKind`] per
//! joint; [`constraints`] defines what each kind's angles mean and clamps poses into them.
//!
//! Every solver reports iterations, final errors and whether it reached the target; an
//! unreachable target leaves the chain stretched towards it; the output never contains NaN
//! and never leaves the limits (see [`solve()`] for the exact order of work).
//!
//! Entry points: [`solve()`] (allocating, returns [`SolveReport`]s), [`IkContext::solve_into`]
//! (reusable buffers), [`TwoBoneJob`] (the raw closed-form job, model space in, local
//! corrections out), [`constraints::clamp_local`].
#![warn(missing_docs)]

mod ccd;
pub mod constraints;
mod fabrik;
mod group;
mod jacobian;
mod problem;
mod solve;
mod two_bone;

pub use problem::{
    Chain, ChainError, ChainResult, IkError, IkProblem, SolveReport, SolveSettings, Solver, Target,
    UnknownSolver,
};
pub use solve::{IkContext, solve};
pub use two_bone::{TwoBoneJob, TwoBoneSolution};
