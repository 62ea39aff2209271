//! What an IK solve is asked to do: chains, targets, solvers, settings, and what it reports.

use glam::{Quat, Vec3};
use puppetry_rig::{JointIndex, Skeleton};
use serde::Serialize;
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// A path in the skeleton from `root` down to `effector`, both included, with an optional
/// effector offset.
///
/// The root joint rotates (its position is set by its parent, which IK does not move); the
/// effector point is `effector_offset` in the effector joint's local space (metres), so an
/// offset of zero puts the effector at the effector joint's origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// Display name, by default `"ROOT..EFFECTOR"` with the joint names.
    pub name: String,
    /// First (top) joint of the chain.
    pub root: JointIndex,
    /// Last joint of the chain.
    pub effector: JointIndex,
    /// Effector point in the effector joint's local space, metres.
    pub effector_offset: Vec3,
}

impl Chain {
    /// A chain from `root` to `effector`, named `"ROOT..EFFECTOR"`.
    ///
    /// # Errors
    /// [`ChainError::JointOutOfRange`] for an index past the skeleton,
    /// [`ChainError::NotAnAncestor`] when `root` is not `effector` or one of its ancestors.
    pub fn new(
        skeleton: &Skeleton,
        root: JointIndex,
        effector: JointIndex,
    ) -> Result<Self, ChainError> {
        let count = skeleton.len();
        for joint in [root, effector] {
            if joint.get() >= count {
                return Err(ChainError::JointOutOfRange {
                    joint: joint.0,
                    count,
                });
            }
        }
        if !skeleton.is_ancestor_or_self(root, effector) {
            return Err(ChainError::NotAnAncestor {
                root: skeleton.name(root).to_owned(),
                effector: skeleton.name(effector).to_owned(),
            });
        }
        Ok(Self {
            name: format!("{}..{}", skeleton.name(root), skeleton.name(effector)),
            root,
            effector,
            effector_offset: Vec3::ZERO,
        })
    }

    /// A chain between two joints given by name (the first joint with each name), as the
    /// command line's `ROOT..EFFECTOR` spells it.
    ///
    /// # Errors
    /// [`ChainError::UnknownJoint`] for a name not in the skeleton, and the errors of
    /// [`Chain::new`].
    pub fn from_names(skeleton: &Skeleton, root: &str, effector: &str) -> Result<Self, ChainError> {
        let find = |name: &str| {
            skeleton
                .find(name)
                .ok_or_else(|| ChainError::UnknownJoint(name.to_owned()))
        };
        Self::new(skeleton, find(root)?, find(effector)?)
    }

    /// Parses `"ROOT..EFFECTOR"` (joint names) into a chain.
    ///
    /// # Errors
    /// [`ChainError::Malformed`] without a `..`, and the errors of [`Chain::from_names`].
    pub fn parse(skeleton: &Skeleton, spec: &str) -> Result<Self, ChainError> {
        let (root, effector) = spec
            .split_once("..")
            .ok_or_else(|| ChainError::Malformed(spec.to_owned()))?;
        Self::from_names(skeleton, root.trim(), effector.trim())
    }

    /// The same chain with an effector offset (effector-local, metres).
    #[must_use]
    pub fn with_offset(mut self, effector_offset: Vec3) -> Self {
        self.effector_offset = effector_offset;
        self
    }

    /// Number of joints on the path `root..=effector` in `skeleton`.
    #[must_use]
    pub fn joint_count(&self, skeleton: &Skeleton) -> usize {
        skeleton.depth(self.effector) + 1 - skeleton.depth(self.root)
    }
}

/// Why a [`Chain`] cannot be made.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum ChainError {
    /// No joint has this name.
    #[error("no joint named {0:?} in the skeleton")]
    UnknownJoint(String),
    /// The chain's root is not above its effector.
    #[error("joint {root:?} is not an ancestor of {effector:?}, so they do not make a chain")]
    NotAnAncestor {
        /// Name of the intended root.
        root: String,
        /// Name of the intended effector.
        effector: String,
    },
    /// A joint index past the end of the skeleton.
    #[error("joint index {joint} is out of range for a skeleton of {count} joints")]
    JointOutOfRange {
        /// The bad index.
        joint: u32,
        /// Number of joints.
        count: usize,
    },
    /// A chain spec without `..`.
    #[error("chain {0:?} is not of the form ROOT..EFFECTOR")]
    Malformed(String),
}

/// Where the effector should go: a position, an orientation, or both (the lecture's full
/// 6-D target), in **model space** (the space of the `model` matrices handed to the solver;
/// transform world targets into it first when the character has a world transform).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Target effector position, model space, metres.
    pub position: Option<Vec3>,
    /// Target effector orientation (the effector joint's model-space rotation), unit.
    pub orientation: Option<Quat>,
    /// Weight of this target against the other targets solved together, `≥ 0`
    /// (default 1). Scales the target's rows in stacked Jacobians and its pull on shared
    /// joints in multi-effector FABRIK.
    pub weight: f32,
    /// Per-axis weight of the position error, each in `[0, 1]` (default 1, 1, 1). An axis
    /// of weight 0 is free: e.g. `(0, 1, 0)` only pins the height. The geometric solvers
    /// (two-bone, CCD, FABRIK) aim at `E + w ⊙ (target − E)` each iteration.
    pub position_weight: Vec3,
    /// Weight of the orientation error, in `[0, 1]` (default 1).
    pub orientation_weight: f32,
    /// Two-bone only: a model-space point the middle joint (elbow, knee) bends towards.
    /// Without one the bend plane comes from the middle joint's hinge axis, else from the
    /// current pose.
    pub pole: Option<Vec3>,
}

impl Default for Target {
    fn default() -> Self {
        Self {
            position: None,
            orientation: None,
            weight: 1.0,
            position_weight: Vec3::ONE,
            orientation_weight: 1.0,
            pole: None,
        }
    }
}

impl Target {
    /// A position target (model space, metres), weight 1.
    #[must_use]
    pub fn position(position: Vec3) -> Self {
        Self {
            position: Some(position),
            ..Self::default()
        }
    }

    /// A full pose target: position (model space, metres) and orientation (model space).
    #[must_use]
    pub fn pose(position: Vec3, orientation: Quat) -> Self {
        Self {
            position: Some(position),
            orientation: Some(orientation),
            ..Self::default()
        }
    }

    /// The same target with a pole point (model space) for two-bone.
    #[must_use]
    pub fn with_pole(mut self, pole: Vec3) -> Self {
        self.pole = Some(pole);
        self
    }

    /// The same target with an orientation (model space).
    #[must_use]
    pub fn with_orientation(mut self, orientation: Quat) -> Self {
        self.orientation = Some(orientation);
        self
    }
}

/// The IK methods. Names as on the command line: `two-bone`, `ccd`, `fabrik`, `jt`, `pinv`,
/// `dls`, `sdls` (see [`Solver::ALL`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(into = "&'static str")]
pub enum Solver {
    /// Closed form for a three-joint chain (law of cosines, pole for the bend plane).
    TwoBone,
    /// Cyclic coordinate descent, effector to root, constraints per joint.
    Ccd,
    /// Forward and backward reaching (Aristidou & Lasenby 2011), multi-effector.
    Fabrik,
    /// Jacobian transpose with Buss's optimal step length.
    JacobianTranspose,
    /// SVD pseudo-inverse with a singular value cut-off and backtracking. Near a
    /// singularity a step that needs halving is also tried without the smallest singular
    /// values, and the best taken; at a singular pose where no step helps (a straight arm
    /// with its target along it) it tries bending the chain and turning its root.
    PseudoInverse,
    /// Damped least squares with adaptive (Levenberg–Marquardt) damping.
    DampedLeastSquares,
    /// Selectively damped least squares (Buss & Kim 2005).
    SelectivelyDamped,
}

impl Solver {
    /// Every solver, in the order of the command line's help.
    pub const ALL: [Self; 7] = [
        Self::TwoBone,
        Self::Ccd,
        Self::Fabrik,
        Self::JacobianTranspose,
        Self::PseudoInverse,
        Self::DampedLeastSquares,
        Self::SelectivelyDamped,
    ];

    /// The command-line name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::TwoBone => "two-bone",
            Self::Ccd => "ccd",
            Self::Fabrik => "fabrik",
            Self::JacobianTranspose => "jt",
            Self::PseudoInverse => "pinv",
            Self::DampedLeastSquares => "dls",
            Self::SelectivelyDamped => "sdls",
        }
    }

    /// True for the solvers that solve chains sharing joints together (FABRIK and the
    /// Jacobian family); the others solve chains one after another.
    #[must_use]
    pub const fn solves_shared_chains_together(self) -> bool {
        !matches!(self, Self::TwoBone | Self::Ccd)
    }

    /// True for the Jacobian family.
    #[must_use]
    pub const fn is_jacobian(self) -> bool {
        matches!(
            self,
            Self::JacobianTranspose
                | Self::PseudoInverse
                | Self::DampedLeastSquares
                | Self::SelectivelyDamped
        )
    }
}

impl From<Solver> for &'static str {
    fn from(s: Solver) -> Self {
        s.name()
    }
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A solver name that is not one of [`Solver::ALL`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown IK solver {given:?}; expected one of: two-bone, ccd, fabrik, jt, pinv, dls, sdls")]
pub struct UnknownSolver {
    /// What was given.
    pub given: String,
}

impl FromStr for Solver {
    type Err = UnknownSolver;

    /// Parses a command-line name (case-insensitive; `twobone`, `two_bone` and the long
    /// names `transpose`, `pseudoinverse`, `damped-least-squares` are accepted too).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        Ok(match key.as_str() {
            "two-bone" | "twobone" | "2-bone" => Self::TwoBone,
            "ccd" => Self::Ccd,
            "fabrik" => Self::Fabrik,
            "jt" | "transpose" | "jacobian-transpose" => Self::JacobianTranspose,
            "pinv" | "pseudoinverse" | "pseudo-inverse" => Self::PseudoInverse,
            "dls" | "damped-least-squares" => Self::DampedLeastSquares,
            "sdls" | "selectively-damped-least-squares" => Self::SelectivelyDamped,
            _ => {
                return Err(UnknownSolver {
                    given: s.to_owned(),
                });
            }
        })
    }
}

/// One chain to solve: the chain, its target, the solver, its FK/IK weight, budget and
/// tolerances.
#[derive(Clone, Debug, PartialEq)]
pub struct IkProblem {
    /// The chain.
    pub chain: Chain,
    /// Its target, model space.
    pub target: Target,
    /// The method.
    pub solver: Solver,
    /// FK/IK blend weight in `[0, 1]`: 0 keeps the keyframe pose exactly, 1 the solved
    /// pose; in between, joint-local rotations are slerped (prismatic translations lerped).
    pub weight: f32,
    /// Iteration budget (iterative solvers; default 100).
    pub max_iterations: u32,
    /// Position tolerance, metres (default 1e-4): reached when the (weighted) position
    /// error is at most this.
    pub tolerance: f32,
    /// Orientation tolerance, radians (default 1e-3), for targets with an orientation.
    pub orientation_tolerance: f32,
}

impl IkProblem {
    /// A problem with weight 1, 100 iterations, tolerances 1e-4 m and 1e-3 rad.
    #[must_use]
    pub fn new(chain: Chain, target: Target, solver: Solver) -> Self {
        Self {
            chain,
            target,
            solver,
            weight: 1.0,
            max_iterations: 100,
            tolerance: 1e-4,
            orientation_tolerance: 1e-3,
        }
    }

    /// The same problem with another FK/IK weight.
    #[must_use]
    pub fn with_weight(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }

    /// The same problem with another budget and position tolerance (metres).
    #[must_use]
    pub fn with_budget(mut self, max_iterations: u32, tolerance: f32) -> Self {
        self.max_iterations = max_iterations;
        self.tolerance = tolerance;
        self
    }
}

/// Tuning shared by all problems of one solve. The defaults suit chains of any scale (the
/// lengths are relative to each chain's length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveSettings {
    /// Two-bone soft reach: `Some(s)`, `s` in `(0, 1)`, starts easing the reach at `s` of
    /// full extension so the elbow approaches straight smoothly instead of snapping
    /// (the target then counts as not reached). `None` (default): off.
    pub soft_reach: Option<f32>,
    /// DLS: initial damping λ, relative to the chain length (default 0.05).
    pub dls_damping: f32,
    /// Pseudo-inverse: singular values below `pinv_cutoff · σ_max` are dropped
    /// (default 1e-3). Near a singularity a step may drop more of the smallest ones (see
    /// [`Solver::PseudoInverse`]).
    pub pinv_cutoff: f32,
    /// SDLS: the largest joint change per iteration, radians (γ_max, default 5π). It also
    /// scales each singular direction's own clamp, `γᵢ = γ_max · min(1, Nᵢ / Mᵢ)`. Buss and
    /// Kim's π/4 suits tracking a moving target; from a cold start those per-direction
    /// clamps creep (arm7-6d: 47 iterations on average, 97 % reached in 200). A sweep on
    /// the benchmark workloads (cold starts, 1000 targets each, defaults otherwise) chose
    /// 5π: arm7-6d 7.2 iterations, 100 % reached (2π: 10.5, 99.7 %; 4π: 7.4, 100 %; 8π:
    /// 7.0, 99.8 %); chain30 6.5 iterations (2π: 6.0; 8π: 7.2); chain7 and fullbody4
    /// 100 % at every value tried.
    pub sdls_gamma_max: f32,
    /// Jacobian family: the position error fed to one step is clamped to this share of the
    /// chain length (Buss's D_max, default 0.8; the orientation error, in radians times the
    /// chain length, too). From 0.4 to 0.8 every Jacobian solver needed fewer iterations
    /// on the benchmark workloads at the same reached share (arm7-6d SDLS 8.6 → 7.2, DLS
    /// 9.3 → 8.9, pinv 10.2 → 8.6; chain30 DLS 10.5 → 9.4).
    pub max_error_step: f32,
    /// Jacobian family: extra attempts from deterministic perturbed starts when a solve
    /// ends unreached with iterations left (default 0). Iterations of every attempt count
    /// against the budget.
    pub restarts: u32,
}

impl Default for SolveSettings {
    fn default() -> Self {
        Self {
            soft_reach: None,
            dls_damping: 0.05,
            pinv_cutoff: 1e-3,
            sdls_gamma_max: 5.0 * std::f32::consts::PI,
            max_error_step: 0.8,
            restarts: 0,
        }
    }
}

/// The outcome for one chain, as the command line prints it in `"ik": [...]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveReport {
    /// The chain's name (`"ROOT..EFFECTOR"`).
    pub chain: String,
    /// The method used.
    pub solver: Solver,
    /// The target position, model space, when there was one.
    pub target: Option<[f32; 3]>,
    /// True when the final errors are within the problem's tolerances.
    pub reached: bool,
    /// Final position error, metres (weighted per axis; the distance when the weights are
    /// 1); 0 for an orientation-only target.
    pub position_error: f32,
    /// Final orientation error, radians, for targets with an orientation.
    pub orientation_error: Option<f32>,
    /// Iterations used (1 for two-bone).
    pub iterations: u32,
}

/// The outcome for one chain without the strings, as [`crate::IkContext::solve_into`]
/// writes it (no allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChainResult {
    /// True when the final errors are within the problem's tolerances.
    pub reached: bool,
    /// Final position error, metres (see [`SolveReport::position_error`]).
    pub position_error: f32,
    /// Final orientation error, radians, for targets with an orientation.
    pub orientation_error: Option<f32>,
    /// Iterations used.
    pub iterations: u32,
}

/// Why a solve could not run. Nothing in the pose is changed when one is returned.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IkError {
    /// The pose buffers are shorter than the skeleton.
    #[error(
        "pose buffers too short: skeleton has {joints} joints, local has {local}, model has {model}"
    )]
    PoseTooShort {
        /// Joints in the skeleton.
        joints: usize,
        /// Length of the local pose.
        local: usize,
        /// Length of the model matrices.
        model: usize,
    },
    /// A chain names a joint outside the skeleton or a root that is not an ancestor.
    #[error("chain {chain:?}: {source}")]
    Chain {
        /// The chain's name.
        chain: String,
        /// What is wrong with it.
        source: ChainError,
    },
    /// A target coordinate is NaN or infinite.
    #[error(
        "chain {chain:?}: target is not finite (position {position:?}, orientation {orientation:?})"
    )]
    NonFiniteTarget {
        /// The chain's name.
        chain: String,
        /// The position given.
        position: Option<[f32; 3]>,
        /// The orientation given (x, y, z, w).
        orientation: Option<[f32; 4]>,
    },
    /// A weight, tolerance or offset is NaN, infinite or negative.
    #[error("chain {chain:?}: {what} = {value} is not a finite, non-negative number")]
    BadParameter {
        /// The chain's name.
        chain: String,
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f32,
    },
    /// A target with neither position nor orientation.
    #[error("chain {chain:?}: target has neither a position nor an orientation")]
    EmptyTarget {
        /// The chain's name.
        chain: String,
    },
    /// Two-bone asked for a chain that is not three joints long.
    #[error(
        "chain {chain:?}: two-bone needs exactly 3 joints (root, middle, effector), it has {joints}"
    )]
    NotTwoBone {
        /// The chain's name.
        chain: String,
        /// Joints on the chain.
        joints: usize,
    },
    /// The pose contains NaN or infinity on a chain.
    #[error("chain {chain:?}: the input pose of joint {joint} is not finite")]
    NonFinitePose {
        /// The chain's name.
        chain: String,
        /// The joint index.
        joint: u32,
    },
    /// More chains share joints than one group can hold.
    #[error("{count} chains share joints; at most {max} can be solved together")]
    TooManySharedChains {
        /// Chains in the group.
        count: usize,
        /// The limit.
        max: usize,
    },
}
