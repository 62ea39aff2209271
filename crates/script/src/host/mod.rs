//! The character a script talks to, and the script API functions bound to it.
//!
//! The host state lives behind an `Arc<Mutex<_>>` shared by the registered functions and
//! [`crate::ScriptedCharacter`]; the lock is held only inside one API call or one frame
//! evaluation, never while script code runs.
//!
//! Every API call costs [`API_CALL_OPERATIONS`] operations of the script's budget, plus
//! what it does beyond that in proportion to its size (searching the chains or clips,
//! evaluating the FK pose, listing names), charged through the [`Meter`]; so a loop of
//! API calls stops at the operation limit in about as much time as a loop of arithmetic.
//!
//! # Layout
//! This module holds the [`Host`] state and its lookups (joints, clips, chains, the FK
//! pose); `args` reads and checks call arguments; `limit` turns a `limit(joint, #{...})`
//! map into a joint kind; `layers` and `chains` are the character controls (clip layers
//! and cross-fades; IK chains and look-ats); `api` registers every script function.

mod api;
mod args;
mod chains;
mod layers;
mod limit;
mod retarget;

pub(crate) use api::register;
pub use retarget::{ClipRetargeter, MAX_RETARGETED_CLIPS, RetargetClip, RetargetRequest};

use crate::controls::{ChainControl, Controls};
use crate::fk::FkEvaluator;
use crate::meter::Meter;
use crate::types::{NativeResult, runtime_error};
use args::string_arg;
use puppetry_anim::Clip;
use puppetry_anim::Frame;
use puppetry_rig::{JointIndex, Skeleton};
use rhai::Dynamic;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

/// Operations every API call costs, on top of Rhai's one for the call: about the time of
/// a name lookup, a string copy and the call's checks.
pub(crate) const API_CALL_OPERATIONS: u64 = 10;
/// Most IK chains a script may declare. Each is searched by name on every call that
/// names it and solved every frame.
pub const MAX_CHAINS: usize = 256;
/// Longest name "did you mean" hints are computed for (the edit distance is quadratic).
const MAX_SUGGESTED_NAME: usize = 64;
/// Most IK iterations a chain may ask for (`ik_iterations`), as on the command line.
pub const MAX_IK_ITERATIONS: u32 = 10_000;

/// The character as the script API sees it.
#[derive(Debug, Default)]
pub(crate) struct Host {
    /// The skeleton (every node of the scene).
    pub skeleton: Skeleton,
    joint_by_name: HashMap<String, JointIndex>,
    /// Clip names, by clip index.
    pub clip_names: Vec<String>,
    /// Clip durations, seconds, by clip index.
    pub clip_durations: Vec<f32>,
    /// What the script has set.
    pub controls: Controls,
    /// Script time of the call in progress, seconds (0 during `setup`).
    pub time: f32,
    /// The keyframe evaluator; `None` until bound to a character.
    pub fk: Option<FkEvaluator>,
    /// True while `fk.pose` is the FK pose of `controls.layers` at `time`.
    pub fk_valid: bool,
    /// The script's operation budget, charged for the work of each call.
    meter: Meter,
    /// Carries out `retarget` calls; `None`: the host program offers none.
    pub retargeter: Option<std::sync::Arc<dyn ClipRetargeter>>,
    /// True while `setup` runs (the one place `retarget` may load files).
    pub in_setup: bool,
    /// The script file's folder, which `retarget` paths are relative to.
    pub script_dir: std::path::PathBuf,
    /// Clips `retarget` has added.
    retargeted: usize,
}

/// Shared handle to the host.
pub(crate) type SharedHost = Arc<Mutex<Host>>;

/// Locks the host; a poisoned lock (a panic elsewhere while it was held) still gives the
/// data, which the next evaluation overwrites anyway.
pub(crate) fn lock(host: &Mutex<Host>) -> MutexGuard<'_, Host> {
    host.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Host {
    /// An unbound host charging its work to `meter`.
    pub fn new(meter: Meter) -> Self {
        Self {
            meter,
            ..Self::default()
        }
    }

    /// Charges `operations` beyond the call's own cost.
    fn charge(&self, operations: usize) {
        self.meter.charge(operations as u64);
    }

    /// Binds the host to a character: its skeleton and clips.
    pub fn bind(
        &mut self,
        skeleton: &Skeleton,
        clips: &[Clip],
    ) -> Result<(), (usize, puppetry_anim::AnimationError)> {
        self.fk = Some(FkEvaluator::new(skeleton, clips)?);
        self.skeleton = skeleton.clone();
        self.joint_by_name.clear();
        for (i, name) in skeleton.names().iter().enumerate() {
            self.joint_by_name
                .entry(name.clone())
                .or_insert(JointIndex(i as u32));
        }
        self.clip_names = clips.iter().map(|c| c.name.clone()).collect();
        self.clip_durations = clips.iter().map(|c| c.duration).collect();
        self.controls = Controls::default();
        self.time = 0.0;
        self.fk_valid = false;
        self.retargeted = 0;
        Ok(())
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &Dynamic, function: &str) -> NativeResult<JointIndex> {
        let name = string_arg(name, &format!("{function}: the joint name"))?;
        self.joint_by_name.get(&name).copied().ok_or_else(|| {
            self.charge(self.skeleton.len());
            runtime_error(format!(
                "{function}: no joint {name:?} in the model{}",
                suggestion(&name, self.skeleton.names().iter().map(String::as_str))
            ))
        })
    }

    /// The clip named by a string or indexed by an integer.
    pub fn clip(&self, clip: &Dynamic, function: &str) -> NativeResult<usize> {
        let available = || {
            self.charge(self.clip_names.len());
            if self.clip_names.is_empty() {
                "the model has no clips".to_owned()
            } else {
                let list: Vec<String> = self
                    .clip_names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| format!("{i} {n:?}"))
                    .collect();
                format!("the model has {}", list.join(", "))
            }
        };
        if let Ok(i) = clip.as_int() {
            return usize::try_from(i)
                .ok()
                .filter(|&i| i < self.clip_names.len())
                .ok_or_else(|| runtime_error(format!("{function}: no clip {i}; {}", available())));
        }
        if clip.is_string() {
            let name = clip.to_string();
            self.charge(self.clip_names.len() / 8);
            return self
                .clip_names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    runtime_error(format!("{function}: no clip {name:?}; {}", available()))
                });
        }
        Err(runtime_error(format!(
            "{function}: a clip is a name or an index, not {}",
            clip.type_name()
        )))
    }

    /// The chain called `name`.
    fn chain(&mut self, name: &Dynamic, function: &str) -> NativeResult<&mut ChainControl> {
        let name = string_arg(name, &format!("{function}: the chain name"))?;
        self.charge(self.controls.chains.len() / 8);
        if let Some(i) = self.controls.chains.iter().position(|c| c.name == name) {
            return Ok(&mut self.controls.chains[i]);
        }
        self.charge(self.controls.chains.len());
        let hint = if self.controls.chains.is_empty() {
            "; no chains are declared (call chain(name, root, effector) first)".to_owned()
        } else {
            format!(
                "; the chains are {}",
                self.controls
                    .chains
                    .iter()
                    .map(|c| format!("{:?}", c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        Err(runtime_error(format!(
            "{function}: no chain {name:?}{hint}"
        )))
    }

    /// The FK pose for the current layers at the current time, computed on demand.
    pub fn fk_pose(&mut self) -> NativeResult<&Frame> {
        let Some(fk) = self.fk.as_mut() else {
            return Err(runtime_error("the script is not bound to a character"));
        };
        if !self.fk_valid {
            // Sampling every layer's tracks, blending and local→model, per joint.
            self.meter
                .charge((self.skeleton.len() * (1 + self.controls.layers.len()) / 2) as u64);
            fk.evaluate(&self.skeleton, &self.controls.layers, self.time)
                .map_err(runtime_error)?;
            self.fk_valid = true;
        }
        Ok(&fk.pose)
    }
}

/// Edit distance, for "did you mean" hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == cb {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// `; did you mean "X"?` for the closest of `names`, when one is close (and the name is
/// short enough to compare).
fn suggestion<'a>(wanted: &str, names: impl Iterator<Item = &'a str>) -> String {
    if wanted.len() > MAX_SUGGESTED_NAME {
        return String::new();
    }
    let best = names
        .filter(|n| n.len() <= MAX_SUGGESTED_NAME)
        .map(|n| (edit_distance(&wanted.to_lowercase(), &n.to_lowercase()), n))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, n)) if d <= wanted.len().max(3) / 2 => format!("; did you mean {n:?}?"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_find_near_names() {
        let names = ["LeftHand", "RightHand", "Head"];
        assert_eq!(
            suggestion("LeftHnd", names.iter().copied()),
            "; did you mean \"LeftHand\"?"
        );
        assert_eq!(suggestion("Tail", names.iter().copied()), "");
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
