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

use crate::dh::{DhChain, DhJoint, DhRow};
pub use crate::dh::{MAX_DH_LENGTH, MAX_DH_ROWS};
use crate::{JointIndex, JointKind, Skeleton};
use glam::Vec3;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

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

/// A place in a rig file, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl Location {
    /// The line and column of byte `offset` in `text` (clamped to the text).
    #[must_use]
    pub fn of_offset(text: &str, offset: usize) -> Self {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = text[line_start..offset].chars().count() + 1;
        Self { line, column }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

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
    /// More entries of a section than [the limits](self#limits) allow: split the rig,
    /// or name only the joints that need a kind.
    #[error("{count} {what} are more than the limit of {max}")]
    TooMany {
        /// What is counted (`` `[[dh]]` rows ``, `` `[joints]` entries ``, `` `[chains]` entries ``).
        what: &'static str,
        /// How many the file has.
        count: usize,
        /// The limit ([`MAX_DH_ROWS`], [`MAX_JOINTS`] or [`MAX_CHAINS`]).
        max: usize,
    },
    /// A name longer than [`MAX_NAME_LEN`] bytes.
    #[error("{what} is {len} bytes long; names may have at most {max} bytes")]
    NameTooLong {
        /// What the name names (`a joint name`, `a chain name`, `` `root` ``, …).
        what: &'static str,
        /// Its length in bytes.
        len: usize,
        /// [`MAX_NAME_LEN`].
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

// ---- the TOML shape -------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRigFile {
    #[serde(default)]
    joints: BTreeMap<Spanned<String>, Spanned<RawJoint>>,
    #[serde(default)]
    chains: BTreeMap<Spanned<String>, Spanned<RawChain>>,
    #[serde(default)]
    dh: Vec<Spanned<RawDhRow>>,
}

/// A TOML array of exactly `N` values. (serde's `[T; N]` reads the first `N` and, through
/// the TOML deserializer, ignores the rest: `axis = [1, 0, 0, 5]` would pass as `[1, 0, 0]`.)
struct Exact<T, const N: usize>([T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Elements<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> serde::de::Visitor<'de> for Elements<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "an array of {N} elements")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Self::Value, A::Error> {
                use serde::de::Error;
                let mut out = Vec::with_capacity(N);
                while out.len() < N {
                    match seq.next_element()? {
                        Some(x) => out.push(x),
                        None => return Err(A::Error::invalid_length(out.len(), &self)),
                    }
                }
                let mut len = N;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len > N {
                    return Err(A::Error::invalid_length(len, &self));
                }
                out.try_into()
                    .map(Exact)
                    .map_err(|_| A::Error::invalid_length(N, &self))
            }
        }
        deserializer.deserialize_seq(Elements(std::marker::PhantomData))
    }
}

impl<const N: usize> Exact<f32, N> {
    fn get(&self) -> [f32; N] {
        self.0
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    kind: Spanned<String>,
    axis: Option<Spanned<Exact<f32, 3>>>,
    axes: Option<Spanned<Exact<Exact<f32, 3>, 2>>>,
    limits_deg: Option<Spanned<toml::Value>>,
    swing_deg: Option<Spanned<f32>>,
    twist_deg: Option<Spanned<Exact<f32, 2>>>,
    range: Option<Spanned<Exact<f32, 2>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChain {
    root: Spanned<String>,
    effector: Spanned<String>,
    solver: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDhRow {
    name: Option<Spanned<String>>,
    joint: Spanned<String>,
    theta_deg: Option<Spanned<f32>>,
    d: Option<Spanned<f32>>,
    a: Option<Spanned<f32>>,
    alpha_deg: Option<Spanned<f32>>,
    limits_deg: Option<Spanned<Exact<f32, 2>>>,
    range: Option<Spanned<Exact<f32, 2>>>,
}

/// Line and column of byte offsets in one text in `O(log n + BLOCK)` each, where
/// [`Location::of_offset`] scans from the start: a file has one location per entry, and
/// 10,000 entries in a 4 MiB file would scan it 10,000 times.
struct LineIndex<'a> {
    text: &'a str,
    /// Newlines before each block's first byte.
    newlines: Vec<usize>,
    /// Characters (bytes that are not UTF-8 continuation bytes) before each block.
    chars: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    const BLOCK: usize = 1024;

    fn new(text: &'a str) -> Self {
        let blocks = text.len() / Self::BLOCK + 1;
        let (mut newlines, mut chars) = (Vec::with_capacity(blocks), Vec::with_capacity(blocks));
        let (mut n, mut c) = (0, 0);
        for block in text.as_bytes().chunks(Self::BLOCK) {
            newlines.push(n);
            chars.push(c);
            n += block.iter().filter(|&&b| b == b'\n').count();
            c += block.iter().filter(|&&b| !is_continuation(b)).count();
        }
        if newlines.len() < blocks {
            newlines.push(n);
            chars.push(c);
        }
        Self {
            text,
            newlines,
            chars,
        }
    }

    fn block(&self, k: usize) -> &'a [u8] {
        let start = k * Self::BLOCK;
        &self.text.as_bytes()[start..(start + Self::BLOCK).min(self.text.len())]
    }

    /// Characters before byte `x`.
    fn chars_before(&self, x: usize) -> usize {
        let k = x / Self::BLOCK;
        let head = &self.text.as_bytes()[k * Self::BLOCK..x];
        self.chars[k] + head.iter().filter(|&&b| !is_continuation(b)).count()
    }

    /// As [`Location::of_offset`].
    fn locate(&self, offset: usize) -> Location {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let k = offset / Self::BLOCK;
        let head = &self.text.as_bytes()[k * Self::BLOCK..offset];
        let before = self.newlines[k];
        let line = before + head.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = match head.iter().rposition(|&b| b == b'\n') {
            Some(i) => k * Self::BLOCK + i + 1,
            None if before == 0 => 0,
            None => {
                // The block holding newline number `before` (from 1): the last one with
                // fewer newlines before it.
                let j = self.newlines.partition_point(|&n| n < before) - 1;
                let i = self.block(j).iter().rposition(|&b| b == b'\n').unwrap_or(0);
                j * Self::BLOCK + i + 1
            }
        };
        Location {
            line,
            column: self.chars_before(offset) - self.chars_before(line_start) + 1,
        }
    }
}

fn is_continuation(b: u8) -> bool {
    b & 0xC0 == 0x80
}

/// Builds errors at spans of one file.
struct Ctx<'a> {
    lines: LineIndex<'a>,
    path: &'a Path,
}

impl Ctx<'_> {
    fn at(&self, span: Range<usize>, problem: RigFileProblem) -> RigFileError {
        RigFileError {
            path: self.path.to_path_buf(),
            location: self.loc(span),
            problem,
        }
    }

    /// At most `max` entries; the error points at the first one past the limit, in file
    /// order.
    fn count(
        &self,
        what: &'static str,
        spans: impl ExactSizeIterator<Item = Range<usize>>,
        max: usize,
    ) -> Result<(), RigFileError> {
        let count = spans.len();
        if count <= max {
            return Ok(());
        }
        let mut starts: Vec<usize> = spans.map(|s| s.start).collect();
        starts.sort_unstable();
        let start = starts.get(max).copied().unwrap_or(0);
        Err(self.at(start..start, RigFileProblem::TooMany { what, count, max }))
    }

    fn loc(&self, span: Range<usize>) -> Location {
        self.lines.locate(span.start)
    }

    fn finite(&self, key: &'static str, v: &Spanned<f32>) -> Result<f32, RigFileError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.at(v.span(), RigFileProblem::NotFinite { key, value: x }))
        }
    }

    /// A finite number inside `lo..=hi`.
    fn bounded(
        &self,
        key: &'static str,
        v: &Spanned<f32>,
        lo: f32,
        hi: f32,
    ) -> Result<f32, RigFileError> {
        let x = self.finite(key, v)?;
        if x < lo || x > hi {
            return Err(self.at(
                v.span(),
                RigFileProblem::OutOfRange {
                    key,
                    value: x,
                    lo,
                    hi,
                },
            ));
        }
        Ok(x)
    }

    /// A name of at most [`MAX_NAME_LEN`] bytes.
    fn name(&self, what: &'static str, name: &Spanned<String>) -> Result<String, RigFileError> {
        let len = name.get_ref().len();
        if len > MAX_NAME_LEN {
            return Err(self.at(
                name.span(),
                RigFileProblem::NameTooLong {
                    what,
                    len,
                    max: MAX_NAME_LEN,
                },
            ));
        }
        Ok(name.get_ref().clone())
    }

    fn axis(
        &self,
        key: &'static str,
        v: [f32; 3],
        span: Range<usize>,
    ) -> Result<Vec3, RigFileError> {
        if let Some(&bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.at(span, RigFileProblem::NotFinite { key, value: bad }));
        }
        let a = Vec3::from_array(v);
        let len = a.length();
        if len <= 1e-6 {
            return Err(self.at(span, RigFileProblem::ZeroAxis { key }));
        }
        Ok(a / len)
    }

    /// `[min, max]` in the key's units, finite, ordered, inside `lo..=hi`.
    fn pair(
        &self,
        key: &'static str,
        v: [f32; 2],
        span: Range<usize>,
        lo: f32,
        hi: f32,
    ) -> Result<[f32; 2], RigFileError> {
        for &x in &v {
            if !x.is_finite() {
                return Err(self.at(span, RigFileProblem::NotFinite { key, value: x }));
            }
            if x < lo || x > hi {
                return Err(self.at(
                    span,
                    RigFileProblem::OutOfRange {
                        key,
                        value: x,
                        lo,
                        hi,
                    },
                ));
            }
        }
        if v[0] > v[1] {
            return Err(self.at(
                span,
                RigFileProblem::MinAboveMax {
                    key,
                    min: v[0],
                    max: v[1],
                },
            ));
        }
        Ok(v)
    }

    /// A `[min, max]` pair from a TOML value (for `limits_deg`, whose shape depends on
    /// the kind).
    fn pair_value(
        &self,
        key: &'static str,
        v: &toml::Value,
        span: Range<usize>,
        lo: f32,
        hi: f32,
    ) -> Result<[f32; 2], RigFileError> {
        let shape = || {
            self.at(
                span.clone(),
                RigFileProblem::Toml {
                    message: format!("`{key}` must be a pair of numbers [min, max]"),
                },
            )
        };
        let arr = v.as_array().ok_or_else(shape)?;
        if arr.len() != 2 {
            return Err(shape());
        }
        let num = |x: &toml::Value| match x {
            toml::Value::Integer(i) => Some(*i as f32),
            toml::Value::Float(f) => Some(*f as f32),
            _ => None,
        };
        let a = num(&arr[0]).ok_or_else(shape)?;
        let b = num(&arr[1]).ok_or_else(shape)?;
        self.pair(key, [a, b], span, lo, hi)
    }

    fn deg_pair(
        &self,
        key: &'static str,
        v: [f32; 2],
        span: Range<usize>,
    ) -> Result<[f32; 2], RigFileError> {
        let [a, b] = self.pair(key, v, span, -MAX_ANGLE_DEG, MAX_ANGLE_DEG)?;
        Ok([a.to_radians(), b.to_radians()])
    }
}

const HINGE_KEYS: &str = "`axis` and `limits_deg`";
const UNIVERSAL_KEYS: &str = "`axes` and `limits_deg`";
const BALL_KEYS: &str = "`swing_deg` and `twist_deg`";
const PRISMATIC_KEYS: &str = "`axis` and `range`";
const NO_KEYS: &str = "no other keys";

impl RawJoint {
    /// The optional keys that are present, with their spans.
    fn present(&self) -> Vec<(&'static str, Range<usize>)> {
        let mut out = Vec::new();
        if let Some(v) = &self.axis {
            out.push(("axis", v.span()));
        }
        if let Some(v) = &self.axes {
            out.push(("axes", v.span()));
        }
        if let Some(v) = &self.limits_deg {
            out.push(("limits_deg", v.span()));
        }
        if let Some(v) = &self.swing_deg {
            out.push(("swing_deg", v.span()));
        }
        if let Some(v) = &self.twist_deg {
            out.push(("twist_deg", v.span()));
        }
        if let Some(v) = &self.range {
            out.push(("range", v.span()));
        }
        out
    }

    fn to_kind(&self, ctx: &Ctx<'_>) -> Result<JointKind, RigFileError> {
        let (kind, allowed_keys, allowed): (&'static str, &[&str], &'static str) =
            match self.kind.get_ref().as_str() {
                "hinge" => ("hinge", &["axis", "limits_deg"], HINGE_KEYS),
                "universal" => ("universal", &["axes", "limits_deg"], UNIVERSAL_KEYS),
                "ball" => ("ball", &["swing_deg", "twist_deg"], BALL_KEYS),
                "prismatic" => ("prismatic", &["axis", "range"], PRISMATIC_KEYS),
                "fixed" => ("fixed", &[], NO_KEYS),
                "free" => ("free", &[], NO_KEYS),
                other => {
                    return Err(ctx.at(
                        self.kind.span(),
                        RigFileProblem::UnknownKind {
                            kind: other.to_owned(),
                        },
                    ));
                }
            };
        for (key, span) in self.present() {
            if !allowed_keys.contains(&key) {
                return Err(ctx.at(span, RigFileProblem::KeyNotForKind { kind, key, allowed }));
            }
        }
        let missing = |key| ctx.at(self.kind.span(), RigFileProblem::MissingKey { kind, key });
        let full_turn = [-std::f32::consts::PI, std::f32::consts::PI];
        Ok(match kind {
            "hinge" => {
                let axis = self.axis.as_ref().ok_or_else(|| missing("axis"))?;
                let axis = ctx.axis("axis", axis.get_ref().get(), axis.span())?;
                let [min, max] = match &self.limits_deg {
                    Some(l) => {
                        let [a, b] = ctx.pair_value(
                            "limits_deg",
                            l.get_ref(),
                            l.span(),
                            -MAX_ANGLE_DEG,
                            MAX_ANGLE_DEG,
                        )?;
                        [a.to_radians(), b.to_radians()]
                    }
                    None => full_turn,
                };
                JointKind::Hinge { axis, min, max }
            }
            "universal" => {
                let axes = self.axes.as_ref().ok_or_else(|| missing("axes"))?;
                let [a0, a1] = &axes.get_ref().0;
                let (a0, a1) = (a0.get(), a1.get());
                let a = ctx.axis("axes", a0, axes.span())?;
                let b = ctx.axis("axes", a1, axes.span())?;
                if a.cross(b).length() < 1e-3 {
                    return Err(ctx.at(axes.span(), RigFileProblem::ParallelAxes { a, b }));
                }
                let limits = match &self.limits_deg {
                    Some(l) => {
                        let bad = || {
                            ctx.at(
                                l.span(),
                                RigFileProblem::Toml {
                                    message: "`limits_deg` of a universal joint must be two \
                                              pairs [[min, max], [min, max]], one per axis"
                                        .to_owned(),
                                },
                            )
                        };
                        let arr = l.get_ref().as_array().ok_or_else(bad)?;
                        if arr.len() != 2 {
                            return Err(bad());
                        }
                        let mut out = [[0.0; 2]; 2];
                        for (o, v) in out.iter_mut().zip(arr) {
                            if !v.is_array() {
                                return Err(bad());
                            }
                            let [lo, hi] = ctx.pair_value(
                                "limits_deg",
                                v,
                                l.span(),
                                -MAX_ANGLE_DEG,
                                MAX_ANGLE_DEG,
                            )?;
                            *o = [lo.to_radians(), hi.to_radians()];
                        }
                        out
                    }
                    None => [full_turn; 2],
                };
                JointKind::Universal {
                    axes: [a, b],
                    limits,
                }
            }
            "ball" => {
                let swing = match &self.swing_deg {
                    Some(s) => {
                        let v = ctx.finite("swing_deg", s)?;
                        if !(0.0..=180.0).contains(&v) {
                            return Err(ctx.at(
                                s.span(),
                                RigFileProblem::OutOfRange {
                                    key: "swing_deg",
                                    value: v,
                                    lo: 0.0,
                                    hi: 180.0,
                                },
                            ));
                        }
                        v.to_radians()
                    }
                    None => std::f32::consts::PI,
                };
                let [twist_min, twist_max] = match &self.twist_deg {
                    Some(t) => {
                        let [a, b] =
                            ctx.pair("twist_deg", t.get_ref().get(), t.span(), -180.0, 180.0)?;
                        [a.to_radians(), b.to_radians()]
                    }
                    None => full_turn,
                };
                JointKind::Ball {
                    swing,
                    twist_min,
                    twist_max,
                }
            }
            "prismatic" => {
                let axis = self.axis.as_ref().ok_or_else(|| missing("axis"))?;
                let axis = ctx.axis("axis", axis.get_ref().get(), axis.span())?;
                let range = self.range.as_ref().ok_or_else(|| missing("range"))?;
                let [min, max] = ctx.pair(
                    "range",
                    range.get_ref().get(),
                    range.span(),
                    -MAX_DH_LENGTH,
                    MAX_DH_LENGTH,
                )?;
                JointKind::Prismatic { axis, min, max }
            }
            "fixed" => JointKind::Fixed,
            _ => JointKind::Free,
        })
    }
}

impl RawDhRow {
    fn to_row(&self, index: usize, ctx: &Ctx<'_>) -> Result<DhRow, RigFileError> {
        let joint = match self.joint.get_ref().as_str() {
            "revolute" => DhJoint::Revolute,
            "prismatic" => DhJoint::Prismatic,
            other => {
                return Err(ctx.at(
                    self.joint.span(),
                    RigFileProblem::UnknownDhJoint {
                        joint: other.to_owned(),
                    },
                ));
            }
        };
        let num = |key: &'static str, v: &Option<Spanned<f32>>, max: f32| match v {
            Some(v) => ctx.bounded(key, v, -max, max),
            None => Ok(0.0),
        };
        let limits = match (joint, &self.limits_deg, &self.range) {
            (DhJoint::Revolute, Some(l), None) => {
                Some(ctx.deg_pair("limits_deg", l.get_ref().get(), l.span())?)
            }
            (DhJoint::Prismatic, None, Some(r)) => Some(ctx.pair(
                "range",
                r.get_ref().get(),
                r.span(),
                -MAX_DH_LENGTH,
                MAX_DH_LENGTH,
            )?),
            (_, None, None) => None,
            (DhJoint::Revolute, _, Some(r)) => {
                return Err(ctx.at(
                    r.span(),
                    RigFileProblem::KeyNotForKind {
                        kind: "revolute DH",
                        key: "range",
                        allowed: "`limits_deg` (degrees)",
                    },
                ));
            }
            (DhJoint::Prismatic, Some(l), _) => {
                return Err(ctx.at(
                    l.span(),
                    RigFileProblem::KeyNotForKind {
                        kind: "prismatic DH",
                        key: "limits_deg",
                        allowed: "`range` (metres)",
                    },
                ));
            }
        };
        let name = match &self.name {
            Some(n) => ctx.name("a DH row name", n)?,
            None => format!("joint{}", index + 1),
        };
        Ok(DhRow {
            name,
            joint,
            theta: num("theta_deg", &self.theta_deg, MAX_ANGLE_DEG)?.to_radians(),
            d: num("d", &self.d, MAX_DH_LENGTH)?,
            a: num("a", &self.a, MAX_DH_LENGTH)?,
            alpha: num("alpha_deg", &self.alpha_deg, MAX_ANGLE_DEG)?.to_radians(),
            limits,
        })
    }
}

impl RigFile {
    /// Parses and checks a rig file. `path` is only used in messages.
    ///
    /// # Errors
    /// Bad TOML, unknown keys, wrong types, non-finite numbers, zero or parallel axes,
    /// `min > max`, values out of range, an unknown `solver`, more entries or longer names
    /// than [the limits](self#limits); each with the line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RigFileError> {
        let ctx = Ctx {
            lines: LineIndex::new(text),
            path,
        };
        let raw: RawRigFile = toml::from_str(text).map_err(|e| RigFileError {
            path: path.to_path_buf(),
            location: Location::of_offset(text, e.span().map_or(0, |s| s.start)),
            problem: RigFileProblem::Toml {
                message: e.message().trim().to_owned(),
            },
        })?;

        // Counts first, so nothing below works on more than the limits.
        ctx.count(
            "`[joints]` entries",
            raw.joints.keys().map(Spanned::span),
            MAX_JOINTS,
        )?;
        ctx.count(
            "`[chains]` entries",
            raw.chains.keys().map(Spanned::span),
            MAX_CHAINS,
        )?;
        ctx.count(
            "`[[dh]]` rows",
            raw.dh.iter().map(Spanned::span),
            MAX_DH_ROWS,
        )?;

        // The maps are sorted by name; errors and entries go in file order.
        let mut raw_joints: Vec<_> = raw.joints.iter().collect();
        raw_joints.sort_by_key(|(name, _)| name.span().start);
        let mut joints = Vec::with_capacity(raw_joints.len());
        for (name, joint) in raw_joints {
            joints.push(RigJoint {
                name: ctx.name("a joint name", name)?,
                kind: joint.get_ref().to_kind(&ctx)?,
                location: ctx.loc(name.span()),
            });
        }

        let mut raw_chains: Vec<_> = raw.chains.iter().collect();
        raw_chains.sort_by_key(|(name, _)| name.span().start);
        let mut chains = Vec::with_capacity(raw_chains.len());
        for (name, chain) in raw_chains {
            let c = chain.get_ref();
            let solver = match &c.solver {
                Some(s) => {
                    let solver = ctx.name("`solver`", s)?;
                    if !is_known_solver(&solver) {
                        return Err(ctx.at(s.span(), RigFileProblem::UnknownSolver { solver }));
                    }
                    Some(solver)
                }
                None => None,
            };
            chains.push(RigChain {
                name: ctx.name("a chain name", name)?,
                root: ctx.name("`root`", &c.root)?,
                effector: ctx.name("`effector`", &c.effector)?,
                solver,
                location: ctx.loc(name.span()),
                root_location: ctx.loc(c.root.span()),
                effector_location: ctx.loc(c.effector.span()),
            });
        }

        let mut rows = Vec::with_capacity(raw.dh.len());
        let mut dh_locations = Vec::with_capacity(raw.dh.len());
        for (i, row) in raw.dh.iter().enumerate() {
            let r = row.get_ref().to_row(i, &ctx)?;
            let taken = r.name == "base"
                || r.name == "effector"
                || rows.iter().any(|o: &DhRow| o.name == r.name);
            if taken {
                let span = row
                    .get_ref()
                    .name
                    .as_ref()
                    .map_or(row.span(), Spanned::span);
                return Err(ctx.at(span, RigFileProblem::DuplicateDhName { name: r.name }));
            }
            rows.push(r);
            dh_locations.push(ctx.loc(row.span()));
        }
        let dh = (!rows.is_empty()).then_some(DhChain { rows });

        Ok(Self {
            path: path.to_path_buf(),
            joints,
            chains,
            dh,
            dh_locations,
        })
    }

    /// Reads and parses a rig file from disk: a regular file of at most
    /// [`puppetry_io::MAX_RIG_FILE`] bytes (a FIFO or `/dev/zero` is refused unread).
    ///
    /// # Errors
    /// The file cannot be read (reported at line 1), or any error of [`RigFile::parse`].
    pub fn load(path: &Path) -> Result<Self, RigFileError> {
        let text =
            puppetry_io::read_limited_string(path, puppetry_io::MAX_RIG_FILE).map_err(|e| {
                RigFileError {
                    path: path.to_path_buf(),
                    location: Location { line: 1, column: 1 },
                    problem: RigFileProblem::Toml {
                        message: format!("cannot read the file: {e}"),
                    },
                }
            })?;
        Self::parse(&text, path)
    }

    /// The DH chain of the file's `[[dh]]` rows, if it has any.
    #[must_use]
    pub fn dh_chain(&self) -> Option<&DhChain> {
        self.dh.as_ref()
    }

    /// One joint kind per skeleton joint: the kind the file gives for the joint's name,
    /// [`JointKind::Free`] for joints it does not name. Joints named like a `[[dh]]` row
    /// (as in a model built from the chain) get the row's kind unless `[joints]` names
    /// them too. When several joints share a name, all get the kind.
    ///
    /// # Errors
    /// A `[joints.NAME]` or a chain joint that the skeleton does not have, or a chain
    /// whose root is not an ancestor of its effector.
    pub fn resolve(&self, skeleton: &Skeleton) -> Result<Vec<JointKind>, RigFileError> {
        let mut kinds = vec![JointKind::Free; skeleton.len()];
        // One pass over the skeleton's names, not one per entry: a skeleton may have a
        // million joints.
        let mut by_name: HashMap<&str, Vec<usize>> = HashMap::new();
        for (j, name) in skeleton.names().iter().enumerate() {
            by_name.entry(name.as_str()).or_default().push(j);
        }
        let joints_named = |name: &str| by_name.get(name).map_or(&[][..], Vec::as_slice);
        if let Some(dh) = &self.dh {
            for (row, kind) in dh.rows.iter().zip(dh.joint_kinds()) {
                for &j in joints_named(&row.name) {
                    kinds[j] = kind;
                }
            }
        }
        for joint in &self.joints {
            let found = joints_named(&joint.name);
            if found.is_empty() {
                return Err(self.unknown_joint(&joint.name, joint.location, skeleton));
            }
            for &j in found {
                kinds[j] = joint.kind;
            }
        }
        self.chains_in(skeleton, |name| {
            joints_named(name).first().map(|&j| JointIndex(j as u32))
        })?;
        Ok(kinds)
    }

    /// The `[chains]` entries with their joints found in `skeleton`.
    ///
    /// # Errors
    /// A root or effector name the skeleton does not have, or a root that is not an
    /// ancestor of (or the same as) the effector.
    pub fn resolve_chains(&self, skeleton: &Skeleton) -> Result<Vec<ResolvedChain>, RigFileError> {
        if self.chains.len() <= 1 {
            return self.chains_in(skeleton, |name| skeleton.find(name));
        }
        let mut first: HashMap<&str, JointIndex> = HashMap::new();
        for (j, name) in skeleton.names().iter().enumerate() {
            first.entry(name.as_str()).or_insert(JointIndex(j as u32));
        }
        self.chains_in(skeleton, |name| first.get(name).copied())
    }

    /// [`RigFile::resolve_chains`] with `find` giving the first joint of a name.
    fn chains_in(
        &self,
        skeleton: &Skeleton,
        find: impl Fn(&str) -> Option<JointIndex>,
    ) -> Result<Vec<ResolvedChain>, RigFileError> {
        self.chains
            .iter()
            .map(|c| {
                let root = find(&c.root)
                    .ok_or_else(|| self.unknown_joint(&c.root, c.root_location, skeleton))?;
                let effector = find(&c.effector).ok_or_else(|| {
                    self.unknown_joint(&c.effector, c.effector_location, skeleton)
                })?;
                if !skeleton.is_ancestor_or_self(root, effector) {
                    return Err(RigFileError {
                        path: self.path.clone(),
                        location: c.location,
                        problem: RigFileProblem::NotAChain {
                            chain: c.name.clone(),
                            root: c.root.clone(),
                            effector: c.effector.clone(),
                        },
                    });
                }
                Ok(ResolvedChain {
                    name: c.name.clone(),
                    root,
                    effector,
                    solver: c.solver.clone(),
                })
            })
            .collect()
    }

    fn unknown_joint(&self, name: &str, location: Location, skeleton: &Skeleton) -> RigFileError {
        const SHOWN: usize = 64;
        let names = skeleton.names();
        let mut known = names
            .iter()
            .take(SHOWN)
            .map(|n| {
                if n.is_empty() {
                    "(unnamed)"
                } else {
                    n.as_str()
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        if names.len() > SHOWN {
            known.push_str(&format!(" … and {} more", names.len() - SHOWN));
        }
        if names.is_empty() {
            known = "(none)".to_owned();
        }
        let hint =
            did_you_mean(name, names).map_or(String::new(), |n| format!("; did you mean `{n}`?"));
        RigFileError {
            path: self.path.clone(),
            location,
            problem: RigFileProblem::UnknownJoint {
                name: name.to_owned(),
                line: location.line,
                known,
                hint,
            },
        }
    }
}

/// The closest name to `name` by edit distance, if one is close enough (at most
/// `max(2, len / 4)` edits). Best effort within a fixed amount of work, as the names can
/// be many (a skeleton of a million joints) and long: names over 64 characters, and those
/// whose length alone puts them too far, are skipped, and the search stops after about
/// 20 million character comparisons.
fn did_you_mean<'a>(name: &str, names: &'a [String]) -> Option<&'a String> {
    const LONGEST: usize = 64;
    const BUDGET: usize = 20_000_000;
    let want = name.to_lowercase();
    let want_len = want.chars().count();
    if want_len > LONGEST {
        return None;
    }
    let mut work = 0usize;
    let mut best: Option<(usize, &String)> = None;
    for n in names {
        let len = n.chars().count();
        if n.is_empty() || len > LONGEST {
            continue;
        }
        let allowed = 2.max(n.len() / 4);
        if len.abs_diff(want_len) > allowed {
            continue;
        }
        work += len * want_len;
        if work > BUDGET {
            break;
        }
        let d = edit_distance(&n.to_lowercase(), &want);
        if d <= allowed && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, n));
        }
    }
    best.map(|(_, n)| n)
}

/// Levenshtein distance over chars, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::{LineIndex, Location};

    #[test]
    fn line_index_agrees_with_of_offset_everywhere() {
        let long_line = "é".repeat(1500);
        let texts = [
            String::new(),
            "a".to_owned(),
            "\n\n\n".to_owned(),
            format!("{long_line}\nab\n{long_line}x"),
            format!("{}\n{long_line}", "x\n".repeat(700)),
            format!("# ü\n{}\n\n{}", "y".repeat(3000), "€\n".repeat(400)),
        ];
        for text in &texts {
            let index = LineIndex::new(text);
            for offset in 0..=text.len() + 2 {
                assert_eq!(
                    index.locate(offset),
                    Location::of_offset(text, offset),
                    "offset {offset} of a {}-byte text",
                    text.len()
                );
            }
        }
    }
}
