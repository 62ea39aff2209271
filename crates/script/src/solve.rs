//! IK on the script's chains: each active chain becomes a `puppetry_ik::IkProblem` (world
//! targets are model-space targets: the skeleton holds the whole scene), solved together
//! by `puppetry_ik` with the joint limits, blended by the chain weights.

use crate::controls::ChainControl;
use glam::Mat4;
use puppetry_ik::{Chain, ChainResult, IkContext, IkProblem, SolveSettings, Solver, Target};
use puppetry_rig::{JointKind, Skeleton, Transform};

pub use puppetry_ik::SolveReport;

/// Parses a solver name as `puppetry_ik` spells them (`two-bone`, `ccd`, `fabrik`, `jt`,
/// `pinv`, `dls`, `sdls`).
pub(crate) fn parse_solver(name: &str) -> Result<Solver, puppetry_ik::UnknownSolver> {
    name.parse()
}

/// Reusable IK state of one character.
#[derive(Default)]
pub(crate) struct ChainSolver {
    context: IkContext,
    problems: Vec<IkProblem>,
    /// Index into the script's chains of each problem.
    chain_of: Vec<usize>,
    results: Vec<ChainResult>,
    settings: SolveSettings,
    /// Tolerance (metres) for chains the script gives none; `None`: the IK default.
    pub default_tolerance: Option<f32>,
    /// Iteration budget for chains the script gives none; `None`: the IK default.
    pub default_iterations: Option<u32>,
}

impl std::fmt::Debug for ChainSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChainSolver")
            .field("problems", &self.problems.len())
            .finish_non_exhaustive()
    }
}

impl ChainSolver {
    /// Solves every active chain (a target and a weight above 0) on `local` / `world`, in
    /// place, and returns one report per chain (`None` for inactive ones).
    pub fn solve(
        &mut self,
        skeleton: &Skeleton,
        constraints: &[JointKind],
        chains: &[ChainControl],
        local: &mut [Transform],
        world: &mut [Mat4],
    ) -> Result<Vec<Option<SolveReport>>, String> {
        self.problems.clear();
        self.chain_of.clear();
        for (i, c) in chains.iter().enumerate().filter(|(_, c)| c.is_active()) {
            let mut chain = Chain::new(skeleton, c.root, c.effector)
                .map_err(|e| format!("chain {:?}: {e}", c.name))?;
            chain.name.clone_from(&c.name);
            let target = Target {
                position: c.target,
                orientation: c.target_rotation,
                pole: c.pole,
                ..Target::default()
            };
            let mut problem = IkProblem::new(chain, target, c.solver).with_weight(c.weight);
            if let Some(n) = c.iterations.or(self.default_iterations) {
                problem.max_iterations = n;
            }
            if let Some(tol) = c.tolerance.or(self.default_tolerance) {
                problem.tolerance = tol;
            }
            self.problems.push(problem);
            self.chain_of.push(i);
        }
        let mut reports = vec![None; chains.len()];
        if self.problems.is_empty() {
            return Ok(reports);
        }
        self.results.clear();
        self.results
            .resize(self.problems.len(), ChainResult::default());
        self.context
            .solve_into(
                skeleton,
                constraints,
                local,
                world,
                &self.problems,
                &self.settings,
                &mut self.results,
            )
            .map_err(|e| e.to_string())?;
        for ((p, r), &i) in self.problems.iter().zip(&self.results).zip(&self.chain_of) {
            reports[i] = Some(SolveReport {
                chain: p.chain.name.clone(),
                solver: p.solver,
                target: p.target.position.map(|v| v.to_array()),
                reached: r.reached,
                position_error: r.position_error,
                orientation_error: r.orientation_error,
                iterations: r.iterations,
            });
        }
        Ok(reports)
    }
}
