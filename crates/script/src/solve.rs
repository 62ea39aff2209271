//! IK on the script's chains (temporary until puppetry_ik lands).

use crate::controls::ChainControl;
use glam::Mat4;
use puppetry_rig::{JointKind, Skeleton, Transform};

/// Placeholder report.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveReport {
    /// Reached.
    pub reached: bool,
}

/// Solver names accepted.
pub(crate) fn parse_solver(name: &str) -> Result<String, String> {
    match name {
        "two-bone" | "ccd" | "fabrik" | "jt" | "pinv" | "dls" | "sdls" => Ok(name.to_owned()),
        _ => Err(format!("unknown IK solver {name:?}")),
    }
}

/// Solves chains.
#[derive(Debug)]
pub(crate) struct ChainSolver;

impl ChainSolver {
    pub fn new(_skeleton: &Skeleton) -> Self {
        Self
    }

    pub fn solve(
        &mut self,
        _skeleton: &Skeleton,
        _constraints: &[JointKind],
        chains: &[ChainControl],
        _local: &mut [Transform],
        _world: &mut [Mat4],
    ) -> Result<Vec<Option<SolveReport>>, String> {
        if chains.iter().any(ChainControl::is_active) {
            return Err("IK is not wired yet".into());
        }
        Ok(vec![None; chains.len()])
    }
}
