//! What a bad rig file reports: [`RigFileError`] (the file, the line and column) around a
//! [`RigFileProblem`] (what is wrong, with the values).

use super::{IK_SOLVERS, Location};
use glam::Vec3;
use std::path::PathBuf;
use thiserror::Error;

/// A rig file could not be read or does not fit the skeleton: the file, the place and
/// what is wrong.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{}:{location}: {problem}", path.display())]
pub struct RigFileError {
    /// The rig file.
    pub path: PathBuf,
    /// Where in it (1-based line and column).
    pub location: Location,
    /// What is wrong.
    pub problem: RigFileProblem,
}

/// What is wrong in a rig file.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum RigFileProblem {
    /// Not TOML, a wrong type, or an unknown key (the TOML parser's message).
    #[error("{message}")]
    Toml {
        /// The parser's message.
        message: String,
    },
    /// `kind` is not one of the six joint kinds.
    #[error(
        "unknown joint kind `{kind}`; expected hinge, ball, universal, prismatic, fixed or free"
    )]
    UnknownKind {
        /// The kind as written.
        kind: String,
    },
    /// A key this kind needs is missing.
    #[error("a {kind} joint needs `{key}`")]
    MissingKey {
        /// The joint (or DH row) kind.
        kind: &'static str,
        /// The missing key.
        key: &'static str,
    },
    /// A key that exists, but not for this kind.
    #[error("`{key}` does not apply to a {kind} joint (it takes {allowed})")]
    KeyNotForKind {
        /// The joint (or DH row) kind.
        kind: &'static str,
        /// The key that does not apply.
        key: &'static str,
        /// The keys this kind takes.
        allowed: &'static str,
    },
    /// NaN or infinity.
    #[error("`{key}` holds {value}, but every number must be finite")]
    NotFinite {
        /// The key.
        key: &'static str,
        /// The value.
        value: f32,
    },
    /// An axis of length zero.
    #[error("`{key}` is the zero vector; an axis needs a direction")]
    ZeroAxis {
        /// The key.
        key: &'static str,
    },
    /// The two axes of a universal joint are (nearly) parallel.
    #[error("the two `axes` {a} and {b} are parallel; a universal joint needs two different axes")]
    ParallelAxes {
        /// First axis, normalised.
        a: Vec3,
        /// Second axis, normalised.
        b: Vec3,
    },
    /// A `[min, max]` pair with `min > max`.
    #[error("`{key}` has min {min} greater than max {max}")]
    MinAboveMax {
        /// The key.
        key: &'static str,
        /// The minimum as written.
        min: f32,
        /// The maximum as written.
        max: f32,
    },
    /// A value outside what the key allows.
    #[error("`{key}` = {value} is outside {lo}..={hi}")]
    OutOfRange {
        /// The key.
        key: &'static str,
        /// The value as written.
        value: f32,
        /// Smallest allowed value.
        lo: f32,
        /// Largest allowed value.
        hi: f32,
    },
    /// A DH row's `joint` is neither `revolute` nor `prismatic`.
    #[error("unknown DH joint type `{joint}`; expected revolute or prismatic")]
    UnknownDhJoint {
        /// The type as written.
        joint: String,
    },
    /// Two DH rows share a name (or use `base`/`effector`, the names of the chain's ends).
    #[error(
        "DH row name `{name}` is used twice (`base` and `effector` are taken by the chain's ends)"
    )]
    DuplicateDhName {
        /// The name.
        name: String,
    },
    /// More entries of a section than [the limits](super#limits) allow: split the rig,
    /// or name only the joints that need a kind.
    #[error("{count} {what} are more than the limit of {max}")]
    TooMany {
        /// What is counted (`` `[[dh]]` rows ``, `` `[joints]` entries ``, `` `[chains]` entries ``).
        what: &'static str,
        /// How many the file has.
        count: usize,
        /// The limit ([`MAX_DH_ROWS`](super::MAX_DH_ROWS), [`MAX_JOINTS`](super::MAX_JOINTS)
        /// or [`MAX_CHAINS`](super::MAX_CHAINS)).
        max: usize,
    },
    /// A name longer than [`MAX_NAME_LEN`](super::MAX_NAME_LEN) bytes.
    #[error("{what} is {len} bytes long; names may have at most {max} bytes")]
    NameTooLong {
        /// What the name names (`a joint name`, `a chain name`, `` `root` ``, …).
        what: &'static str,
        /// Its length in bytes.
        len: usize,
        /// [`MAX_NAME_LEN`](super::MAX_NAME_LEN).
        max: usize,
    },
    /// A chain's `solver` that the IK crate does not know.
    #[error(
        "unknown IK solver `{solver}`; expected one of: {}", IK_SOLVERS.join(", ")
    )]
    UnknownSolver {
        /// The solver as written.
        solver: String,
    },
    /// A name that no joint of the skeleton has.
    #[error("unknown joint `{name}` (line {line}); the model's joints are: {known}{hint}")]
    UnknownJoint {
        /// The name as written.
        name: String,
        /// Its line.
        line: usize,
        /// The skeleton's joint names, comma separated.
        known: String,
        /// A "did you mean" suggestion, or empty.
        hint: String,
    },
    /// A chain whose root is not an ancestor of its effector.
    #[error(
        "chain `{chain}`: `{root}` is not an ancestor of `{effector}`, so they do not form a chain"
    )]
    NotAChain {
        /// The chain's name.
        chain: String,
        /// The root joint's name.
        root: String,
        /// The effector joint's name.
        effector: String,
    },
}
