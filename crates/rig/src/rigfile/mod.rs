//! Rig files: the joint kinds and limits glTF cannot carry, given by joint name in TOML.
//!
//! ```text
//!  FILE.toml ──RigFile::parse──▶ RigFile { joints, chains, dh } ──resolve(&Skeleton)──▶ [JointKind]
//!                                (values checked, each with its line)      (names checked)
//! ```
//!
//! The format (axes in **joint-local space**, angles in degrees, ranges in metres):
//!
//! ```toml
//! [joints.elbow]
//! kind = "hinge"            # revolute, 1 DOF: axis, limits_deg = [min, max] (default ±180)
//! axis = [0, 0, 1]
//! limits_deg = [-150, 0]
//! [joints.shoulder]
//! kind = "ball"             # revolute, 3 DOF: swing_deg (cone half-angle, 0..=180, default 180),
//! swing_deg = 80            #   twist_deg = [min, max] (default ±180)
//! twist_deg = [-45, 45]
//! [joints.wrist]
//! kind = "universal"        # revolute, 2 DOF: two axes, limits_deg per axis (default ±180)
//! axes = [[1, 0, 0], [0, 0, 1]]
//! limits_deg = [[-60, 60], [-30, 30]]
//! [joints.slide]
//! kind = "prismatic"        # axis, range = [min, max] metres (required)
//! axis = [1, 0, 0]
//! range = [0.0, 0.5]
//! [joints.jaw]
//! kind = "fixed"            # or "free"; no other keys
//!
//! [chains.left_arm]         # an IK chain, for the IK solver and the viewer
//! root = "shoulder"
//! effector = "wrist"
//! solver = "fabrik"         # optional; one of IK_SOLVERS (or a long name the IK crate takes)
//!
//! [[dh]]                    # a Denavit–Hartenberg row (see `crate::dh`), one per link
//! name = "joint1"           # optional, default "jointN" (N from 1)
//! joint = "revolute"        # or "prismatic"
//! theta_deg = 0             # θ, degrees (default 0)
//! d = 0.0                   # metres (default 0)
//! a = 0.5                   # metres (default 0)
//! alpha_deg = 0             # α, degrees (default 0)
//! limits_deg = [-90, 90]    # optional, revolute rows; prismatic rows use range = [min, max]
//! ```
//!
//! Axes are normalised; a zero axis, a non-finite number, `min > max`, a key the kind does
//! not use, an unknown key, an unknown `solver` and a value past the limits below are
//! errors that name the file, the line and the column.
//! Joint names are checked against a skeleton in [`RigFile::resolve`].
//!
//! # Limits
//!
//! A rig file describes a rig, so its sizes are bounded well above any real one and far
//! below what would exhaust memory in what is built from it (a `[[dh]]` chain becomes a
//! mesh, a skeleton and a clip):
//!
//! | what                                   | limit                                  |
//! |----------------------------------------|----------------------------------------|
//! | the file                               | [`puppetry_io::MAX_RIG_FILE`] (4 MiB)  |
//! | `[[dh]]` rows                          | [`MAX_DH_ROWS`] (256)                  |
//! | `[joints]` entries                     | [`MAX_JOINTS`] (10,000)                |
//! | `[chains]` entries                     | [`MAX_CHAINS`] (1,000)                 |
//! | a joint, chain or row name, a solver   | [`MAX_NAME_LEN`] (1,024 bytes)         |
//! | DH `a`, `d`; every `range` bound       | ±[`MAX_DH_LENGTH`] (1,000 m)           |
//! | DH `theta_deg`, `alpha_deg`; `limits_deg` | ±[`MAX_ANGLE_DEG`] (360°)           |
//! | `twist_deg`                            | ±180°                                  |
//! | `swing_deg`                            | 0..=180°                               |
//!
//! Every number must also be finite. Nesting needs no limit of its own: every key has a
//! fixed type, and the TOML parser refuses arrays and inline tables nested deeper than
//! its own recursion limit.

//!
//! # Layout
//!
//! - `error`: [`RigFileError`] and [`RigFileProblem`], what a bad file reports.
//! - `location`: [`Location`] and the line index that finds one per entry quickly.
//! - `raw`: the TOML shape, as serde reads it, with every span kept.
//! - `check`: one value at a time against the limits, each failure an error at its span.
//! - `joints`, `dh_rows`: a `[joints.NAME]` entry into a [`JointKind`], a `[[dh]]` row
//!   into a [`DhRow`](crate::DhRow).
//! - `parse`: [`RigFile::parse`] and [`RigFile::load`], the file in order.
//! - `resolve`: [`RigFile::resolve`] and [`RigFile::resolve_chains`], the names against a
//!   skeleton ("did you mean" included).

mod check;
mod dh_rows;
mod error;
mod joints;
mod location;
mod parse;
mod raw;
mod resolve;

use crate::dh::DhChain;
pub use crate::dh::{MAX_DH_LENGTH, MAX_DH_ROWS};
use crate::{JointIndex, JointKind};
pub use error::{RigFileError, RigFileProblem};
pub use location::Location;
pub use resolve::did_you_mean;
use std::path::PathBuf;

/// Most `[joints.NAME]` entries a rig file may have: 10,000 (a large character has a
/// few hundred joints; a glTF file may have more nodes, but a rig names the moving ones).
pub const MAX_JOINTS: usize = 10_000;

/// Most `[chains.NAME]` entries a rig file may have: 1,000.
pub const MAX_CHAINS: usize = 1_000;

/// Longest joint, chain, DH row or solver name, in bytes: 1,024.
pub const MAX_NAME_LEN: usize = 1_024;

/// Largest angle, in degrees, that a DH `theta_deg`/`alpha_deg` and a bound of
/// `limits_deg` may have (either sign): 360.
pub const MAX_ANGLE_DEG: f32 = 360.0;

/// The IK solvers a chain's `solver` may name, by their command-line names (the list
/// `puppetry_ik::Solver::ALL` gives; this crate does not depend on the IK crate, so the
/// test `solver_names_match_the_ik_crate` compares the two).
pub const IK_SOLVERS: [&str; 7] = ["two-bone", "ccd", "fabrik", "jt", "pinv", "dls", "sdls"];

/// Every spelling of a solver that `puppetry_ik::Solver::from_str` accepts after it has
/// trimmed the name, lower-cased it and turned `_` into `-`: the [`IK_SOLVERS`] and their
/// long names.
pub const IK_SOLVER_SPELLINGS: [&str; 15] = [
    "two-bone",
    "twobone",
    "2-bone",
    "ccd",
    "fabrik",
    "jt",
    "transpose",
    "jacobian-transpose",
    "pinv",
    "pseudoinverse",
    "pseudo-inverse",
    "dls",
    "damped-least-squares",
    "sdls",
    "selectively-damped-least-squares",
];

/// True when `puppetry_ik::Solver::from_str` accepts `name` (same normalisation: trimmed,
/// case-insensitive, `_` as `-`).
#[must_use]
pub fn is_known_solver(name: &str) -> bool {
    let key = name.trim().to_ascii_lowercase().replace('_', "-");
    IK_SOLVER_SPELLINGS.contains(&key.as_str())
}

/// One `[joints.NAME]` entry, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RigJoint {
    /// The joint's name, as in the model.
    pub name: String,
    /// Kind and limits (axes normalised, joint-local; radians; metres).
    pub kind: JointKind,
    /// Where the name is written.
    pub location: Location,
}

/// One `[chains.NAME]` entry: an IK chain by joint names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RigChain {
    /// The chain's name.
    pub name: String,
    /// The first joint of the chain (nearest the root of the skeleton).
    pub root: String,
    /// The last joint, the one the IK target pulls.
    pub effector: String,
    /// The solver, as written, if given: one of [`IK_SOLVER_SPELLINGS`] (any case, `_`
    /// for `-`), so `puppetry_ik::Solver::from_str` accepts it.
    pub solver: Option<String>,
    /// Where the chain's name is written.
    pub location: Location,
    /// Where `root` is written.
    pub root_location: Location,
    /// Where `effector` is written.
    pub effector_location: Location,
}

/// A [`RigChain`] with its joints found in a skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResolvedChain {
    /// The chain's name.
    pub name: String,
    /// The first joint of the chain.
    pub root: JointIndex,
    /// The effector joint (`root` is an ancestor of it, or it is `root`).
    pub effector: JointIndex,
    /// The solver, as written, if given.
    pub solver: Option<String>,
}

/// A parsed, checked rig file.
#[derive(Clone, Debug, PartialEq)]
pub struct RigFile {
    /// The file it came from (for messages).
    pub path: PathBuf,
    /// `[joints.NAME]` entries, in file order.
    pub joints: Vec<RigJoint>,
    /// `[chains.NAME]` entries, in file order.
    pub chains: Vec<RigChain>,
    /// The `[[dh]]` rows as a chain, when the file has any.
    pub dh: Option<DhChain>,
    /// Where each DH row starts, by row.
    pub dh_locations: Vec<Location>,
}

impl RigFile {
    /// The DH chain of the file's `[[dh]]` rows, if it has any.
    #[must_use]
    pub fn dh_chain(&self) -> Option<&DhChain> {
        self.dh.as_ref()
    }
}
