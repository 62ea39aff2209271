//! The top-level solve: validate, group the chains, solve each group, blend against the
//! keyframe pose, redo local→model from each group's root, and measure what was reached.
//!
//! # Order and grouping
//! Problems whose solver [solves shared chains together](Solver::solves_shared_chains_together)
//! (FABRIK and the Jacobian family) and that share a joint with another problem of the same
//! solver, directly or through others, form one **group**, solved as one system (stacked
//! Jacobian, multi-effector FABRIK) at the place of its first problem. Every other problem
//! (two-bone, CCD, or a chain sharing joints only with chains of other solvers) is its own
//! group. Groups are solved one after another in the order of the problems, each on the pose
//! the previous ones left, so a later chain wins where chains of different groups share a
//! joint. Inside a group a joint above one chain's root still moves that chain's effector,
//! and the solver knows it.
//!
//! # Steps per group
//! 1. Copy the chain joints' local transforms (the keyframe pose) and clamp them into their
//!    limits (the solve starts inside the limits).
//! 2. Solve (the working pose stays inside the limits after every step).
//! 3. Blend: a joint's weight is the largest weight of the group's chains that contain it;
//!    `local = slerp(keyframe, solved, w)` for rotations, lerp for translations; weight 0
//!    copies the keyframe exactly, weight 1 the solved pose exactly.
//!    The solved pose is inside the limits; a blend in between is the slerp of the keyframe
//!    and the solved rotations, inside hinge and prismatic limits whenever the keyframe is,
//!    but not clamped again (clamping would break continuity in the weight).
//! 4. Write back and redo local→model for the group root's sub-tree only
//!    ([`puppetry_rig::local_to_model_subtree`]).
//! 5. Measure each chain's errors on the new model matrices.

use crate::group::{Effector, Group, MAX_EFFECTORS, NONE};
use crate::problem::{
    ChainError, ChainResult, IkError, IkProblem, SolveReport, SolveSettings, Solver,
};
use crate::{ccd, fabrik, jacobian, two_bone};
use glam::{Mat4, Vec3};
use puppetry_rig::{JointKind, Skeleton, Transform, local_to_model_subtree};

/// Reusable buffers for [`IkContext::solve_into`]: after the first solve of a given shape, a
/// solve with FABRIK, CCD, two-bone or DLS allocates nothing (`pinv` and `sdls` allocate
/// inside the SVD). It caches each joint's bone axis per skeleton (recognised by the address
/// of its rest pose and its joint count), so one context can serve several skeletons.
#[derive(Default)]
pub struct IkContext {
    group: Group,
    mark: Vec<u32>,
    keyframe: Vec<Transform>,
    joint_weight: Vec<f32>,
    group_of: Vec<u32>,
    done: Vec<bool>,
    ccd: ccd::Scratch,
    fabrik: fabrik::Scratch,
    jacobian: jacobian::Scratch,
    bone_axes: Vec<Vec3>,
    /// Which skeleton `bone_axes` belongs to: (rest pose address, joint count).
    bone_axes_of: (usize, usize),
}

impl IkContext {
    /// An empty context.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves `problems` on the pose and writes one [`ChainResult`] per problem into
    /// `results` (which must be at least as long as `problems`).
    ///
    /// `local` is the sampled joint-local pose and `model` its model-space matrices (both
    /// by joint index, both up to date with each other); on success both hold the solved
    /// pose. `constraints` gives each joint's kind and limits by joint index (a shorter slice
    /// leaves the remaining joints `Free`).
    ///
    /// # Errors
    /// Any [`IkError`]; then neither `local` nor `model` has been changed.
    ///
    /// # Panics
    /// When `results` is shorter than `problems`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_into(
        &mut self,
        skeleton: &Skeleton,
        constraints: &[JointKind],
        local: &mut [Transform],
        model: &mut [Mat4],
        problems: &[IkProblem],
        settings: &SolveSettings,
        results: &mut [ChainResult],
    ) -> Result<(), IkError> {
        assert!(
            results.len() >= problems.len(),
            "results shorter than problems"
        );
        validate(skeleton, local, model, problems)?;
        let n = skeleton.len();
        if self.mark.len() != n {
            self.mark.clear();
            self.mark.resize(n, NONE);
        }
        let fingerprint = (skeleton.rest_pose().as_ptr() as usize, n);
        if self.bone_axes.len() != n || self.bone_axes_of != fingerprint {
            self.bone_axes = crate::constraints::bone_axes(skeleton);
            self.bone_axes_of = fingerprint;
        }
        self.group_problems(skeleton, problems)?;
        self.done.clear();
        self.done.resize(problems.len(), false);
        for first in 0..problems.len() {
            if self.done[first] {
                continue;
            }
            let id = self.group_of[first];
            self.solve_group(
                skeleton,
                constraints,
                local,
                model,
                problems,
                settings,
                id,
                results,
            );
            for (i, &gid) in self.group_of.iter().enumerate() {
                if gid == id {
                    self.done[i] = true;
                }
            }
        }
        Ok(())
    }

    /// Union of problems into groups: `group_of[i]` = smallest problem index of its group.
    fn group_problems(
        &mut self,
        skeleton: &Skeleton,
        problems: &[IkProblem],
    ) -> Result<(), IkError> {
        let count = problems.len();
        self.group_of.clear();
        self.group_of.extend(0..count as u32);
        let on_path = |p: &IkProblem, j| {
            skeleton.is_ancestor_or_self(p.chain.root, j)
                && skeleton.is_ancestor_or_self(j, p.chain.effector)
        };
        for i in 0..count {
            for j in 0..i {
                let (a, b) = (&problems[i], &problems[j]);
                if a.solver != b.solver || !a.solver.solves_shared_chains_together() {
                    continue;
                }
                if on_path(a, b.chain.root) || on_path(b, a.chain.root) {
                    let (gi, gj) = (self.group_of[i], self.group_of[j]);
                    let (keep, drop) = (gi.min(gj), gi.max(gj));
                    for g in &mut self.group_of {
                        if *g == drop {
                            *g = keep;
                        }
                    }
                }
            }
        }
        for i in 0..count {
            let members = self.group_of.iter().filter(|&&g| g == i as u32).count();
            if members > MAX_EFFECTORS {
                return Err(IkError::TooManySharedChains {
                    count: members,
                    max: MAX_EFFECTORS,
                });
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn solve_group(
        &mut self,
        skeleton: &Skeleton,
        constraints: &[JointKind],
        local: &mut [Transform],
        model: &mut [Mat4],
        problems: &[IkProblem],
        settings: &SolveSettings,
        id: u32,
        results: &mut [ChainResult],
    ) {
        let g = &mut self.group;
        g.clear();
        // Joints: the union of the chains' paths, ascending.
        let mut max_iterations = 0;
        let mut solver = Solver::DampedLeastSquares;
        for (i, p) in problems.iter().enumerate() {
            if self.group_of[i] != id {
                continue;
            }
            solver = p.solver;
            max_iterations = max_iterations.max(p.max_iterations);
            let mut j = p.chain.effector;
            loop {
                if self.mark[j.get()] == NONE {
                    self.mark[j.get()] = 0;
                    g.joints.push(j.0);
                }
                if j == p.chain.root {
                    break;
                }
                match skeleton.parent(j) {
                    Some(parent) => j = parent,
                    None => break,
                }
            }
        }
        g.joints.sort_unstable();
        for &j in &g.joints {
            self.mark[j as usize] = NONE;
        }
        for (g_index, &j) in g.joints.iter().enumerate() {
            self.mark[j as usize] = g_index as u32;
        }
        for (i, p) in problems.iter().enumerate() {
            if self.group_of[i] != id {
                continue;
            }
            let t = &p.target;
            g.effs.push(Effector {
                joint: self.mark[p.chain.effector.get()],
                offset: p.chain.effector_offset,
                position: t.position,
                orientation: t.orientation.map(|q| q.normalize()),
                position_weight: t.position_weight.clamp(Vec3::ZERO, Vec3::ONE),
                orientation_weight: t.orientation_weight.clamp(0.0, 1.0),
                weight: t.weight,
                pole: t.pole,
                tolerance: p.tolerance,
                orientation_tolerance: p.orientation_tolerance,
            });
            g.problem.push(i as u32);
        }
        for &j in &g.joints {
            self.mark[j as usize] = NONE;
        }
        g.load(
            skeleton,
            constraints,
            Some(&self.bone_axes),
            local,
            model,
            &mut self.mark,
        );

        // Keyframe copy and per-joint blend weights.
        self.keyframe.clear();
        self.keyframe.extend_from_slice(&g.local);
        self.joint_weight.clear();
        self.joint_weight.resize(g.len(), 0.0);
        for (c, e) in g.effs.iter().enumerate() {
            let p = &problems[g.problem[c] as usize];
            let w = if p.weight.is_finite() {
                p.weight.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let root = p.chain.root.0;
            let mut k = e.joint;
            while k != NONE {
                let kw = &mut self.joint_weight[k as usize];
                *kw = kw.max(w);
                if g.joints[k as usize] == root {
                    break;
                }
                k = g.parent[k as usize];
            }
        }

        // Start inside the limits.
        for k in 0..g.len() {
            if !matches!(g.kinds[k], JointKind::Fixed) {
                g.clamp(k);
            }
        }
        g.fk();

        let iterations = match solver {
            Solver::TwoBone => two_bone::solve(g, settings.soft_reach),
            Solver::Ccd => ccd::solve(g, &mut self.ccd, max_iterations),
            Solver::Fabrik => fabrik::solve(g, &mut self.fabrik, max_iterations),
            _ => jacobian::solve(g, &mut self.jacobian, solver, settings, max_iterations),
        };

        // Never NaN: a non-finite working pose falls back to the clamped keyframe.
        if g.local.iter().any(|t| !t.is_finite()) {
            g.local.copy_from_slice(&self.keyframe);
            for k in 0..g.len() {
                if !matches!(g.kinds[k], JointKind::Fixed) {
                    g.clamp(k);
                }
            }
        }

        // Blend and write back.
        for k in 0..g.len() {
            let w = self.joint_weight[k];
            let key = self.keyframe[k];
            let out = &mut local[g.joints[k] as usize];
            if w <= 0.0 {
                *out = key;
            } else if w >= 1.0 {
                *out = g.local[k];
            } else {
                let solved = g.local[k];
                out.rotation = key.rotation.slerp(solved.rotation, w).normalize();
                out.translation = key.translation.lerp(solved.translation, w);
                out.scale = key.scale;
            }
        }
        local_to_model_subtree(
            skeleton,
            puppetry_rig::JointIndex(g.joints[0]),
            local,
            model,
        );

        for (c, e) in g.effs.iter().enumerate() {
            let p = &problems[g.problem[c] as usize];
            let m = model[p.chain.effector.get()];
            let point = m.transform_point3(e.offset);
            let position_error = match e.position {
                Some(t) => (e.position_weight * (t - point)).length(),
                None => 0.0,
            };
            let orientation_error = e.orientation.map(|q| {
                let (_, r, _) = m.to_scale_rotation_translation();
                let d = crate::constraints::positive_w(q * r.normalize().inverse());
                2.0 * Vec3::new(d.x, d.y, d.z).length().atan2(d.w)
            });
            let reached = position_error <= e.tolerance
                && orientation_error
                    .is_none_or(|o| e.orientation_weight <= 0.0 || o <= e.orientation_tolerance);
            results[g.problem[c] as usize] = ChainResult {
                reached,
                position_error,
                orientation_error,
                iterations,
            };
        }
    }
}

fn validate(
    skeleton: &Skeleton,
    local: &[Transform],
    model: &[Mat4],
    problems: &[IkProblem],
) -> Result<(), IkError> {
    let n = skeleton.len();
    if local.len() < n || model.len() < n {
        return Err(IkError::PoseTooShort {
            joints: n,
            local: local.len(),
            model: model.len(),
        });
    }
    for p in problems {
        let name = || p.chain.name.clone();
        let chain = &p.chain;
        for joint in [chain.root, chain.effector] {
            if joint.get() >= n {
                return Err(IkError::Chain {
                    chain: name(),
                    source: ChainError::JointOutOfRange {
                        joint: joint.0,
                        count: n,
                    },
                });
            }
        }
        if !skeleton.is_ancestor_or_self(chain.root, chain.effector) {
            return Err(IkError::Chain {
                chain: name(),
                source: ChainError::NotAnAncestor {
                    root: skeleton.name(chain.root).to_owned(),
                    effector: skeleton.name(chain.effector).to_owned(),
                },
            });
        }
        let t = &p.target;
        let pos_ok = t.position.is_none_or(|v| v.is_finite());
        let ori_ok = t
            .orientation
            .is_none_or(|q| q.is_finite() && q.length_squared() > 1e-12);
        let pole_ok = t.pole.is_none_or(|v| v.is_finite());
        if !(pos_ok && ori_ok && pole_ok) {
            return Err(IkError::NonFiniteTarget {
                chain: name(),
                position: t.position.map(|v| v.to_array()),
                orientation: t.orientation.map(|q| q.to_array()),
            });
        }
        if t.position.is_none() && t.orientation.is_none() {
            return Err(IkError::EmptyTarget { chain: name() });
        }
        let checks: [(&'static str, f32); 9] = [
            ("weight", p.weight),
            ("tolerance", p.tolerance),
            ("orientation_tolerance", p.orientation_tolerance),
            ("target.weight", t.weight),
            ("target.orientation_weight", t.orientation_weight),
            ("target.position_weight.x", t.position_weight.x),
            ("target.position_weight.y", t.position_weight.y),
            ("target.position_weight.z", t.position_weight.z),
            ("effector_offset length", chain.effector_offset.length()),
        ];
        for (what, value) in checks {
            if !value.is_finite() || value < 0.0 {
                return Err(IkError::BadParameter {
                    chain: name(),
                    what,
                    value,
                });
            }
        }
        if p.solver == Solver::TwoBone {
            let joints = chain.joint_count(skeleton);
            if joints != 3 {
                return Err(IkError::NotTwoBone {
                    chain: name(),
                    joints,
                });
            }
        }
        let mut j = chain.effector;
        loop {
            let finite_model = model[j.get()].is_finite();
            if !local[j.get()].is_finite() || !finite_model {
                return Err(IkError::NonFinitePose {
                    chain: name(),
                    joint: j.0,
                });
            }
            if j == chain.root {
                break;
            }
            match skeleton.parent(j) {
                Some(parent) => j = parent,
                None => break,
            }
        }
        if let Some(parent) = skeleton.parent(chain.root)
            && !model[parent.get()].is_finite()
        {
            return Err(IkError::NonFinitePose {
                chain: name(),
                joint: parent.0,
            });
        }
    }
    Ok(())
}

/// Solves `problems` on a sampled pose, in place, and reports per chain (see the module doc
/// for the order, the grouping and the blending). Allocates a fresh [`IkContext`]; keep one
/// and call [`IkContext::solve_into`] per frame to avoid that.
///
/// `local`: joint-local transforms by joint index (the keyframe pose in, the blended solved
/// pose out). `model`: the matching model-space matrices (kept up to date: the solved
/// groups' sub-trees are recomputed). `constraints`: kind and limits per joint index
/// (missing entries and `Free` are unconstrained 3-DOF balls).
///
/// # Errors
/// Any [`IkError`]; then the pose is unchanged.
pub fn solve(
    skeleton: &Skeleton,
    constraints: &[JointKind],
    local: &mut [Transform],
    model: &mut [Mat4],
    problems: &[IkProblem],
    settings: &SolveSettings,
) -> Result<Vec<SolveReport>, IkError> {
    let mut ctx = IkContext::new();
    let mut results = vec![ChainResult::default(); problems.len()];
    ctx.solve_into(
        skeleton,
        constraints,
        local,
        model,
        problems,
        settings,
        &mut results,
    )?;
    Ok(problems
        .iter()
        .zip(&results)
        .map(|(p, r)| SolveReport {
            chain: p.chain.name.clone(),
            solver: p.solver,
            target: p.target.position.map(|v| v.to_array()),
            reached: r.reached,
            position_error: r.position_error,
            orientation_error: r.orientation_error,
            iterations: r.iterations,
        })
        .collect())
}
