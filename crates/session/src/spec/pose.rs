//! What to pose: the model's scene and rig ([`ModelSpec`]), and the clip, IK requests and
//! script on top of it ([`PoseSpec`]). Shared by `info`, `pose`, `render`, `bake`, `view`
//! and suite cases.

use super::RetargetSpec;
use super::value::{Skinning, SolverName, from_text, parse_floats};
use glam::{Quat, Vec3};
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;
use thiserror::Error;

/// A clip chosen by name or index. On the command line and in TOML strings, text that is a
/// whole number is an index, anything else a name; a TOML integer is an index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClipRef {
    /// By index into the file's animations.
    Index(usize),
    /// By exact name.
    Name(String),
}

impl FromStr for ClipRef {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.parse::<usize>() {
            Ok(i) => Self::Index(i),
            Err(_) => Self::Name(s.to_owned()),
        })
    }
}

impl fmt::Display for ClipRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Index(i) => write!(f, "{i}"),
            Self::Name(n) => write!(f, "{n:?}"),
        }
    }
}

impl<'de> Deserialize<'de> for ClipRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{self, Visitor};
        struct V;
        impl Visitor<'_> for V {
            type Value = ClipRef;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a clip name or a clip index >= 0")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ClipRef, E> {
                Ok(v.parse().unwrap_or_else(|never| match never {}))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ClipRef, E> {
                usize::try_from(v)
                    .map(ClipRef::Index)
                    .map_err(|_| E::custom(format!("bad clip index {v}: must be >= 0")))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ClipRef, E> {
                usize::try_from(v)
                    .map(ClipRef::Index)
                    .map_err(|_| E::custom(format!("bad clip index {v}: too large")))
            }
        }
        d.deserialize_any(V)
    }
}

/// A joint chain, `ROOT..EFFECTOR` (joint names).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChainRef {
    /// Name of the chain's first joint.
    pub root: String,
    /// Name of the effector joint.
    pub effector: String,
}

impl fmt::Display for ChainRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.root, self.effector)
    }
}

impl FromStr for ChainRef {
    type Err = IkSpecError;
    fn from_str(s: &str) -> Result<Self, IkSpecError> {
        let (root, effector) = s
            .split_once("..")
            .map(|(r, e)| (r.trim(), e.trim()))
            .filter(|(r, e)| !r.is_empty() && !e.is_empty())
            .ok_or_else(|| IkSpecError::Chain(s.to_owned()))?;
        Ok(Self {
            root: root.to_owned(),
            effector: effector.to_owned(),
        })
    }
}

impl<'de> Deserialize<'de> for ChainRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// One IK request, unresolved (joint names only):
/// `ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW]` (world-space target position, optional world
/// orientation as a quaternion, normalised).
#[derive(Clone, Debug, PartialEq)]
pub struct IkSpec {
    /// The chain.
    pub chain: ChainRef,
    /// World-space target position, metres.
    pub position: Vec3,
    /// World-space target orientation, if given (normalised).
    pub orientation: Option<Quat>,
}

/// Why an IK request could not be read.
#[derive(Debug, Error, PartialEq)]
pub enum IkSpecError {
    /// No `=` between the chain and the target.
    #[error("bad ik target `{0}`: expected ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW]")]
    Shape(String),
    /// No `..` between the joint names.
    #[error("bad ik target `{0}`: the chain must be written ROOT..EFFECTOR")]
    Chain(String),
    /// A number that does not parse or is not finite, or the wrong count.
    #[error("bad ik target `{spec}`: the {what}: {message}")]
    Numbers {
        /// The whole request.
        spec: String,
        /// "position" or "orientation".
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A zero quaternion.
    #[error("bad ik target `{0}`: the orientation quaternion has zero length")]
    ZeroQuat(String),
}

impl FromStr for IkSpec {
    type Err = IkSpecError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let (chain, target) = spec
            .rsplit_once('=')
            .ok_or_else(|| IkSpecError::Shape(spec.to_owned()))?;
        let chain: ChainRef = chain
            .parse()
            .map_err(|_| IkSpecError::Chain(spec.to_owned()))?;
        let (pos, rot) = match target.split_once('@') {
            Some((p, r)) => (p, Some(r)),
            None => (target, None),
        };
        let numbers = |text: &str, what: &'static str, n: usize| {
            parse_floats(text, n).map_err(|message| IkSpecError::Numbers {
                spec: spec.to_owned(),
                what,
                message,
            })
        };
        let p = numbers(pos, "position", 3)?;
        let orientation = match rot {
            Some(r) => {
                let q = numbers(r, "orientation", 4)?;
                let q = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                if !(q.length_squared() >= 1e-12 && q.is_finite()) {
                    return Err(IkSpecError::ZeroQuat(spec.to_owned()));
                }
                Some(q.normalize())
            }
            None => None,
        };
        Ok(Self {
            chain,
            position: Vec3::new(p[0], p[1], p[2]),
            orientation,
        })
    }
}

impl fmt::Display for IkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.position;
        write!(f, "{}={},{},{}", self.chain, p.x, p.y, p.z)?;
        if let Some(q) = self.orientation {
            write!(f, "@{},{},{},{}", q.x, q.y, q.z, q.w)?;
        }
        Ok(())
    }
}

impl<'de> Deserialize<'de> for IkSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// Which scene of the file, the rig file with its joint kinds and limits, and the units of
/// a BVH file.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSpec {
    /// Scene to use (default: the file's default scene).
    #[arg(long)]
    pub scene: Option<usize>,
    /// Rig file giving joint kinds and limits (TOML).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Metres per file unit of a .bvh model (default 0.01: BVH files are usually in
    /// centimetres; 1 for metres, 0.0254 for inches).
    #[arg(long, value_name = "METRES", value_parser = parse_bvh_scale)]
    #[serde(deserialize_with = "de_bvh_scale")]
    pub bvh_scale: Option<f32>,
}

/// Metres per BVH unit in `puppetry_bvh`'s range: the one rule for `--bvh-scale` and
/// `bvh_scale`.
fn bvh_scale_value(v: f32) -> Result<f32, String> {
    use puppetry_bvh::{MAX_SCALE, MIN_SCALE};
    if (MIN_SCALE..=MAX_SCALE).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "bad bvh scale {v}: metres per file unit must be in {MIN_SCALE}..={MAX_SCALE}"
        ))
    }
}

fn parse_bvh_scale(s: &str) -> Result<f32, String> {
    bvh_scale_value(
        s.trim()
            .parse()
            .map_err(|_| format!("bad bvh scale {s:?}: not a number"))?,
    )
}

fn de_bvh_scale<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    bvh_scale_value(v)
        .map(Some)
        .map_err(serde::de::Error::custom)
}

/// Largest IK iteration budget (`--ik-iterations`, suite `ik_iterations`, and a script's
/// chains): one constant, the script crate's.
pub use puppetry_script::MAX_IK_ITERATIONS;

/// The keyframes and IK on top of the model: a clip (or a script), IK requests and how
/// they are solved.
#[derive(Clone, Debug, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSpec {
    /// Clip to play, by name or index (default: the rest pose); with --retarget-from, the
    /// source's clip.
    #[arg(long)]
    pub clip: Option<ClipRef>,
    /// IK chain and world-space target: ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW] (repeatable).
    #[arg(
        long,
        value_name = "ROOT..EFFECTOR=X,Y,Z[@Q]",
        allow_hyphen_values = true
    )]
    pub ik: Vec<IkSpec>,
    /// IK solver: two-bone, ccd, fabrik, jt, pinv, dls, sdls.
    #[arg(long, default_value_t = PoseSpec::default().solver)]
    pub solver: SolverName,
    /// Blend weight of the IK result against the keyframe pose, 0..1.
    #[arg(long, default_value_t = PoseSpec::default().ik_weight)]
    pub ik_weight: f32,
    /// IK position tolerance in metres: a chain is reached within it.
    #[arg(long, default_value_t = PoseSpec::default().ik_tolerance)]
    pub ik_tolerance: f32,
    /// IK iteration budget of the iterative solvers (1..=10000).
    #[arg(long, default_value_t = PoseSpec::default().ik_iterations)]
    pub ik_iterations: u32,
    /// Rhai script moving IK targets and clip layers over time (see docs/scripting.md);
    /// replaces --clip and --ik.
    #[arg(long, conflicts_with_all = ["clip", "ik"])]
    pub script: Option<PathBuf>,
    /// Skinning: linear (linear blend skinning) or dual-quaternion (keeps volume where
    /// joints twist; scale and shear are blended linearly first).
    #[arg(long, default_value_t = PoseSpec::default().skinning, value_name = "linear|dual-quaternion")]
    pub skinning: Skinning,
    /// `--clip` taken from another model and retargeted onto this one (`--retarget-from`,
    /// the joint maps, root motion, foot IK). Suite cases set the same keys flat; the case
    /// reader routes them here.
    #[command(flatten)]
    #[serde(skip)]
    pub retarget: RetargetSpec,
}

impl Default for PoseSpec {
    fn default() -> Self {
        Self {
            clip: None,
            ik: Vec::new(),
            solver: SolverName(puppetry_ik::Solver::DampedLeastSquares),
            ik_weight: 1.0,
            ik_tolerance: 1e-4,
            ik_iterations: 100,
            script: None,
            skinning: Skinning::default(),
            retarget: RetargetSpec::default(),
        }
    }
}

impl PoseSpec {
    /// The rules across fields, the same for every front end.
    ///
    /// # Errors
    /// What is wrong, naming the option.
    pub fn validate(&self) -> Result<(), String> {
        if self.script.is_some() && (self.clip.is_some() || !self.ik.is_empty()) {
            return Err("script replaces clip and ik: give one or the other".into());
        }
        let r = &self.retarget;
        if r.retarget_from.is_some() && self.clip.is_none() {
            return Err("retarget_from needs clip: the source's clip to play on this model".into());
        }
        if r.retarget_from.is_none() && (r.map.is_some() || r.source_map.is_some()) {
            return Err("map and source_map are joint maps for retarget_from: give it too".into());
        }
        if !(0.0..=1.0).contains(&self.ik_weight) {
            return Err(format!(
                "bad ik_weight {}: expected a number in 0..1",
                self.ik_weight
            ));
        }
        if !(self.ik_tolerance.is_finite() && self.ik_tolerance > 0.0 && self.ik_tolerance <= 1.0) {
            return Err(format!(
                "bad ik_tolerance {}: expected metres in (0, 1]",
                self.ik_tolerance
            ));
        }
        if !(1..=MAX_IK_ITERATIONS).contains(&self.ik_iterations) {
            return Err(format!(
                "bad ik_iterations {}: expected 1..={MAX_IK_ITERATIONS}",
                self.ik_iterations
            ));
        }
        Ok(())
    }
}
