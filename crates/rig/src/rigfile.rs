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
//! solver = "fabrik"         # optional; the IK crate decides what names it accepts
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
//! not use and an unknown key are errors that name the file, the line and the column.
//! Joint names are checked against a skeleton in [`RigFile::resolve`].

use crate::dh::{DhChain, DhJoint, DhRow};
use crate::{JointIndex, JointKind, Skeleton};
use glam::Vec3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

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
    /// The solver, as written (the IK crate checks it), if given.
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    kind: Spanned<String>,
    axis: Option<Spanned<[f32; 3]>>,
    axes: Option<Spanned<[[f32; 3]; 2]>>,
    limits_deg: Option<Spanned<toml::Value>>,
    swing_deg: Option<Spanned<f32>>,
    twist_deg: Option<Spanned<[f32; 2]>>,
    range: Option<Spanned<[f32; 2]>>,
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
    limits_deg: Option<Spanned<[f32; 2]>>,
    range: Option<Spanned<[f32; 2]>>,
}

/// Builds errors at spans of one file.
struct Ctx<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Ctx<'_> {
    fn at(&self, span: Range<usize>, problem: RigFileProblem) -> RigFileError {
        RigFileError {
            path: self.path.to_path_buf(),
            location: Location::of_offset(self.text, span.start),
            problem,
        }
    }

    fn loc(&self, span: Range<usize>) -> Location {
        Location::of_offset(self.text, span.start)
    }

    fn finite(&self, key: &'static str, v: &Spanned<f32>) -> Result<f32, RigFileError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.at(v.span(), RigFileProblem::NotFinite { key, value: x }))
        }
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
        let [a, b] = self.pair(key, v, span, -360.0, 360.0)?;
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
                let axis = ctx.axis("axis", *axis.get_ref(), axis.span())?;
                let [min, max] = match &self.limits_deg {
                    Some(l) => {
                        let [a, b] =
                            ctx.pair_value("limits_deg", l.get_ref(), l.span(), -360.0, 360.0)?;
                        [a.to_radians(), b.to_radians()]
                    }
                    None => full_turn,
                };
                JointKind::Hinge { axis, min, max }
            }
            "universal" => {
                let axes = self.axes.as_ref().ok_or_else(|| missing("axes"))?;
                let [a0, a1] = *axes.get_ref();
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
                            let [lo, hi] =
                                ctx.pair_value("limits_deg", v, l.span(), -360.0, 360.0)?;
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
                            ctx.pair("twist_deg", *t.get_ref(), t.span(), -180.0, 180.0)?;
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
                let axis = ctx.axis("axis", *axis.get_ref(), axis.span())?;
                let range = self.range.as_ref().ok_or_else(|| missing("range"))?;
                let [min, max] =
                    ctx.pair("range", *range.get_ref(), range.span(), f32::MIN, f32::MAX)?;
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
        let num = |key: &'static str, v: &Option<Spanned<f32>>| match v {
            Some(v) => ctx.finite(key, v),
            None => Ok(0.0),
        };
        let limits = match (joint, &self.limits_deg, &self.range) {
            (DhJoint::Revolute, Some(l), None) => {
                Some(ctx.deg_pair("limits_deg", *l.get_ref(), l.span())?)
            }
            (DhJoint::Prismatic, None, Some(r)) => {
                Some(ctx.pair("range", *r.get_ref(), r.span(), f32::MIN, f32::MAX)?)
            }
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
        Ok(DhRow {
            name: self
                .name
                .as_ref()
                .map_or_else(|| format!("joint{}", index + 1), |n| n.get_ref().clone()),
            joint,
            theta: num("theta_deg", &self.theta_deg)?.to_radians(),
            d: num("d", &self.d)?,
            a: num("a", &self.a)?,
            alpha: num("alpha_deg", &self.alpha_deg)?.to_radians(),
            limits,
        })
    }
}

impl RigFile {
    /// Parses and checks a rig file. `path` is only used in messages.
    ///
    /// # Errors
    /// Bad TOML, unknown keys, wrong types, non-finite numbers, zero or parallel axes,
    /// `min > max`, values out of range; each with the line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RigFileError> {
        let ctx = Ctx { text, path };
        let raw: RawRigFile = toml::from_str(text).map_err(|e| RigFileError {
            path: path.to_path_buf(),
            location: Location::of_offset(text, e.span().map_or(0, |s| s.start)),
            problem: RigFileProblem::Toml {
                message: e.message().trim().to_owned(),
            },
        })?;

        let mut joints = Vec::with_capacity(raw.joints.len());
        for (name, joint) in &raw.joints {
            joints.push(RigJoint {
                name: name.get_ref().clone(),
                kind: joint.get_ref().to_kind(&ctx)?,
                location: ctx.loc(name.span()),
            });
        }
        joints.sort_by_key(|j| (j.location.line, j.location.column));

        let mut chains: Vec<RigChain> = raw
            .chains
            .iter()
            .map(|(name, chain)| {
                let c = chain.get_ref();
                RigChain {
                    name: name.get_ref().clone(),
                    root: c.root.get_ref().clone(),
                    effector: c.effector.get_ref().clone(),
                    solver: c.solver.as_ref().map(|s| s.get_ref().clone()),
                    location: ctx.loc(name.span()),
                    root_location: ctx.loc(c.root.span()),
                    effector_location: ctx.loc(c.effector.span()),
                }
            })
            .collect();
        chains.sort_by_key(|c| (c.location.line, c.location.column));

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

    /// Reads and parses a rig file from disk.
    ///
    /// # Errors
    /// The file cannot be read (reported at line 1), or any error of [`RigFile::parse`].
    pub fn load(path: &Path) -> Result<Self, RigFileError> {
        let text = std::fs::read_to_string(path).map_err(|e| RigFileError {
            path: path.to_path_buf(),
            location: Location { line: 1, column: 1 },
            problem: RigFileProblem::Toml {
                message: format!("cannot read the file: {e}"),
            },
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
        if let Some(dh) = &self.dh {
            for (row, kind) in dh.rows.iter().zip(dh.joint_kinds()) {
                for (j, name) in skeleton.names().iter().enumerate() {
                    if *name == row.name {
                        kinds[j] = kind;
                    }
                }
            }
        }
        for joint in &self.joints {
            let mut found = false;
            for (j, name) in skeleton.names().iter().enumerate() {
                if *name == joint.name {
                    kinds[j] = joint.kind;
                    found = true;
                }
            }
            if !found {
                return Err(self.unknown_joint(&joint.name, joint.location, skeleton));
            }
        }
        self.resolve_chains(skeleton)?;
        Ok(kinds)
    }

    /// The `[chains]` entries with their joints found in `skeleton`.
    ///
    /// # Errors
    /// A root or effector name the skeleton does not have, or a root that is not an
    /// ancestor of (or the same as) the effector.
    pub fn resolve_chains(&self, skeleton: &Skeleton) -> Result<Vec<ResolvedChain>, RigFileError> {
        self.chains
            .iter()
            .map(|c| {
                let root = skeleton
                    .find(&c.root)
                    .ok_or_else(|| self.unknown_joint(&c.root, c.root_location, skeleton))?;
                let effector = skeleton.find(&c.effector).ok_or_else(|| {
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
        let hint = names
            .iter()
            .filter(|n| !n.is_empty())
            .map(|n| (edit_distance(&n.to_lowercase(), &name.to_lowercase()), n))
            .filter(|(d, n)| *d <= 2.max(n.len() / 4))
            .min_by_key(|(d, _)| *d)
            .map_or(String::new(), |(_, n)| format!("; did you mean `{n}`?"));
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
