//! The IK controls: declaring a chain (with its default solver) and a look-at on a joint.

use super::args::{Options, string_arg, unit_axis, unit_weight};
use super::{Host, MAX_CHAINS};
use crate::controls::{ChainControl, LookAtControl};
use crate::types::{NativeResult, runtime_error, vec3_arg};
use glam::Vec3;
use puppetry_rig::{JointIndex, Skeleton};
use rhai::{Dynamic, Map};

impl Host {
    pub(super) fn declare_chain(
        &mut self,
        name: &Dynamic,
        root: &Dynamic,
        effector: &Dynamic,
    ) -> NativeResult<()> {
        let name = string_arg(name, "chain: the chain name")?;
        let root = self.joint(root, "chain")?;
        let effector = self.joint(effector, "chain")?;
        self.charge(self.controls.chains.len() / 8 + self.skeleton.len() / 16);
        let redeclared = self.controls.chains.iter().any(|c| c.name == name);
        if !redeclared && self.controls.chains.len() >= MAX_CHAINS {
            return Err(runtime_error(format!(
                "chain {name:?}: a script may declare at most {MAX_CHAINS} chains"
            )));
        }
        if !self.skeleton.is_ancestor_or_self(root, effector) {
            return Err(runtime_error(format!(
                "chain {name:?}: {:?} is not an ancestor of {:?}",
                self.skeleton.name(root),
                self.skeleton.name(effector)
            )));
        }
        let chain = ChainControl {
            name: name.clone(),
            root,
            effector,
            solver: default_solver(&self.skeleton, root, effector),
            target: None,
            target_rotation: None,
            weight: 1.0,
            pole: None,
            iterations: None,
            tolerance: None,
        };
        match self.controls.chain_mut(&name) {
            Some(c) => *c = chain,
            None => self.controls.chains.push(chain),
        }
        Ok(())
    }

    pub(super) fn look_at(
        &mut self,
        joint: &Dynamic,
        target: &Dynamic,
        options: Option<&Map>,
    ) -> NativeResult<()> {
        let joint = self.joint(joint, "look_at")?;
        let target = vec3_arg(target, "look_at: the target")?;
        let mut control = LookAtControl {
            joint,
            target,
            axis: Vec3::Z,
            weight: 1.0,
        };
        self.charge(self.controls.look_ats.len() / 8);
        if let Some(existing) = self.controls.look_ats.iter().find(|l| l.joint == joint) {
            control.axis = existing.axis;
            control.weight = existing.weight;
        }
        if let Some(map) = options {
            let o = Options::new(map, "look_at", &["axis", "weight"])?;
            if let Some(axis) = o.vec3("axis")? {
                control.axis = unit_axis(axis, "look_at: the axis")?;
            }
            if let Some(w) = o.get("weight") {
                control.weight = unit_weight(w, "look_at: the weight")?;
            }
        }
        match self.controls.look_ats.iter_mut().find(|l| l.joint == joint) {
            Some(l) => *l = control,
            None => self.controls.look_ats.push(control),
        }
        Ok(())
    }
}

/// The solver a new chain starts with: two-bone for a chain of exactly two bones, FABRIK
/// otherwise.
fn default_solver(
    skeleton: &Skeleton,
    root: JointIndex,
    effector: JointIndex,
) -> crate::controls::SolverChoice {
    let joints = skeleton.path(root, effector).map_or(0, |p| p.len());
    if joints == 3 {
        puppetry_ik::Solver::TwoBone
    } else {
        puppetry_ik::Solver::Fabrik
    }
}
