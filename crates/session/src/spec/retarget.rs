//! How a clip is carried from one model onto another ([`RetargetSpec`]): the source model,
//! the joint map files, root motion, foot IK and the sampling rate. `puppetry retarget`
//! flattens it (its positional SOURCE is `--retarget-from`).

use super::value::OnOff;
use puppetry_retarget::RootMotion;
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// `keep`, `in-place` or `extract` (see [`RootMotion`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RootMotionArg(pub RootMotion);

impl FromStr for RootMotionArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.trim().parse().map(Self)
    }
}

impl fmt::Display for RootMotionArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<'de> Deserialize<'de> for RootMotionArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// Where a clip comes from when it is another model's (`--retarget-from`), and how it is
/// carried over: the joint map files, root motion, foot IK and the sampling rate.
#[derive(Clone, Debug, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RetargetSpec {
    /// Play `--clip` of this model (.glb, .gltf or .bvh), retargeted onto the model.
    #[arg(long, value_name = "SOURCE")]
    pub retarget_from: Option<PathBuf>,
    /// Joint map file (TOML, `[map] BONE = "joint"`) for the target model's humanoid bones,
    /// over the ones recognised from its joint names.
    #[arg(long, value_name = "MAP.toml")]
    pub map: Option<PathBuf>,
    /// Joint map file for the source model.
    #[arg(long, value_name = "MAP.toml")]
    pub source_map: Option<PathBuf>,
    /// Root motion: keep (the hips travel), in-place (horizontal travel removed) or extract
    /// (travel and yaw moved to the node above the hips, as its own tracks).
    #[arg(long, default_value_t = RootMotionArg::default(), value_name = "keep|in-place|extract")]
    pub root_motion: RootMotionArg,
    /// Two-bone leg IK keeping the feet on the source's contact points (on/off).
    #[arg(long, default_value_t = OnOff(true), value_name = "on|off")]
    pub foot_ik: OnOff,
    /// Frames per second the source clip is sampled at (0 < fps <= 1000).
    #[arg(long, default_value_t = RetargetSpec::default().retarget_fps, value_name = "FPS")]
    pub retarget_fps: f32,
}

impl Default for RetargetSpec {
    fn default() -> Self {
        Self {
            retarget_from: None,
            map: None,
            source_map: None,
            root_motion: RootMotionArg::default(),
            foot_ik: OnOff(true),
            retarget_fps: 30.0,
        }
    }
}

impl RetargetSpec {
    /// The options of [`puppetry_retarget::Retargeter::retarget_clip`].
    #[must_use]
    pub fn options(&self, name: Option<String>) -> puppetry_retarget::RetargetOptions {
        puppetry_retarget::RetargetOptions {
            root_motion: self.root_motion.0,
            foot_ik: self.foot_ik.0,
            fps: self.retarget_fps,
            name,
            ..puppetry_retarget::RetargetOptions::default()
        }
    }
}
