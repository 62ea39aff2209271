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

use crate::controls::{ChainControl, Controls, Fade, Layer, LookAtControl};
use crate::fk::{FkEvaluator, Pose};
use crate::meter::Meter;
use crate::types::{NativeResult, finite_f32, number, runtime_error, vec3_arg};
use glam::{Quat, Vec3};
use puppetry_anim::{Clip, CrossFade};
use puppetry_rig::{JointIndex, JointKind, Skeleton};
use rhai::{Array, Dynamic, Engine, FLOAT, Map, NativeCallContext};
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
}

/// Shared handle to the host.
pub(crate) type SharedHost = Arc<Mutex<Host>>;

/// Locks the host; a poisoned lock (a panic elsewhere while it was held) still gives the
/// data, which the next evaluation overwrites anyway.
pub(crate) fn lock(host: &Mutex<Host>) -> MutexGuard<'_, Host> {
    host.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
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

/// A string argument, or an error naming `what`.
pub(crate) fn string_arg(value: &Dynamic, what: &str) -> NativeResult<String> {
    if value.is_string() {
        Ok(value.to_string())
    } else {
        Err(runtime_error(format!(
            "{what} must be a string, not {}",
            value.type_name()
        )))
    }
}

/// A quaternion argument, normalized, or an error naming `what`.
fn quat_arg(value: &Dynamic, what: &str) -> NativeResult<Quat> {
    match value.clone().try_cast::<Quat>() {
        Some(q) if q.is_finite() && q.length_squared() > 1e-12 => Ok(q.normalize()),
        Some(q) => Err(runtime_error(format!(
            "{what} is not a usable rotation: {q}"
        ))),
        None => Err(runtime_error(format!(
            "{what} must be a quat, not {}",
            value.type_name()
        ))),
    }
}

/// A weight in `[0, 1]`: finite, clamped.
fn unit_weight(value: &Dynamic, what: &str) -> NativeResult<f32> {
    Ok(finite_f32(value, what)?.clamp(0.0, 1.0))
}

/// Reads an options map, refusing keys it does not know.
struct Options<'a> {
    map: &'a Map,
    function: &'static str,
}

impl<'a> Options<'a> {
    fn new(map: &'a Map, function: &'static str, known: &[&str]) -> NativeResult<Self> {
        if let Some(bad) = map.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(runtime_error(format!(
                "{function}: unknown option {:?}; known options are {}",
                bad.as_str(),
                known.join(", ")
            )));
        }
        Ok(Self { map, function })
    }

    fn get(&self, key: &str) -> Option<&'a Dynamic> {
        self.map.get(key)
    }

    fn f32(&self, key: &str) -> NativeResult<Option<f32>> {
        self.get(key)
            .map(|v| finite_f32(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }

    fn vec3(&self, key: &str) -> NativeResult<Option<Vec3>> {
        self.get(key)
            .map(|v| vec3_arg(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }

    fn bool(&self, key: &str) -> NativeResult<Option<bool>> {
        self.get(key)
            .map(|v| {
                v.as_bool().map_err(|t| {
                    runtime_error(format!(
                        "{}: option {key} must be true or false, not {t}",
                        self.function
                    ))
                })
            })
            .transpose()
    }

    fn string(&self, key: &str) -> NativeResult<Option<String>> {
        self.get(key)
            .map(|v| string_arg(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }
}

/// A unit axis from an options map (`what` names it in messages).
fn unit_axis(v: Vec3, what: &str) -> NativeResult<Vec3> {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO {
        Err(runtime_error(format!("{what} has zero length")))
    } else {
        Ok(n)
    }
}

/// A `[min, max]` pair of numbers.
fn range_arg(value: &Dynamic, what: &str) -> NativeResult<[f32; 2]> {
    let items = value
        .clone()
        .into_array()
        .map_err(|t| runtime_error(format!("{what} must be an array [min, max], not {t}")))?;
    if items.len() != 2 {
        return Err(runtime_error(format!(
            "{what} must be an array [min, max], got {} values",
            items.len()
        )));
    }
    let r = [finite_f32(&items[0], what)?, finite_f32(&items[1], what)?];
    if r[0] > r[1] {
        return Err(runtime_error(format!(
            "{what}: min {} is above max {}",
            r[0], r[1]
        )));
    }
    Ok(r)
}

fn ordered(min: f32, max: f32, what: &str) -> NativeResult<()> {
    if min > max {
        Err(runtime_error(format!(
            "{what}: min {min} is above max {max}"
        )))
    } else {
        Ok(())
    }
}

/// Parses the map of `limit(joint, #{...})` into a joint kind. Angles in degrees,
/// prismatic ranges in metres.
pub(crate) fn parse_limit(map: &Map) -> NativeResult<JointKind> {
    let kind = match map.get("kind") {
        Some(k) => string_arg(k, "limit: kind")?,
        None => {
            return Err(runtime_error(
                "limit: the map needs a kind (hinge, ball, universal, prismatic, fixed or free)",
            ));
        }
    };
    let rad = |d: f32| d.to_radians();
    match kind.as_str() {
        "hinge" => {
            let o = Options::new(map, "limit", &["kind", "axis", "min", "max"])?;
            let axis = o
                .vec3("axis")?
                .ok_or_else(|| runtime_error("limit: a hinge needs an axis"))?;
            let axis = unit_axis(axis, "limit: the hinge axis")?;
            let min = o.f32("min")?.unwrap_or(-180.0);
            let max = o.f32("max")?.unwrap_or(180.0);
            ordered(min, max, "limit: hinge")?;
            Ok(JointKind::Hinge {
                axis,
                min: rad(min),
                max: rad(max),
            })
        }
        "universal" => {
            let o = Options::new(map, "limit", &["kind", "axes", "limits"])?;
            let axes = o
                .get("axes")
                .ok_or_else(|| runtime_error("limit: a universal joint needs axes: [vec3, vec3]"))?
                .clone()
                .into_array()
                .map_err(|t| {
                    runtime_error(format!("limit: axes must be an array of two vec3, not {t}"))
                })?;
            if axes.len() != 2 {
                return Err(runtime_error(format!(
                    "limit: a universal joint needs 2 axes, got {}",
                    axes.len()
                )));
            }
            let a0 = unit_axis(vec3_arg(&axes[0], "limit: axes[0]")?, "limit: axes[0]")?;
            let a1 = unit_axis(vec3_arg(&axes[1], "limit: axes[1]")?, "limit: axes[1]")?;
            let limits = match o.get("limits") {
                Some(l) => {
                    let l = l.clone().into_array().map_err(|t| {
                        runtime_error(format!(
                            "limit: limits must be [[min, max], [min, max]], not {t}"
                        ))
                    })?;
                    if l.len() != 2 {
                        return Err(runtime_error(format!(
                            "limit: a universal joint needs 2 ranges, got {}",
                            l.len()
                        )));
                    }
                    let r0 = range_arg(&l[0], "limit: limits[0]")?;
                    let r1 = range_arg(&l[1], "limit: limits[1]")?;
                    [[rad(r0[0]), rad(r0[1])], [rad(r1[0]), rad(r1[1])]]
                }
                None => [[-std::f32::consts::PI, std::f32::consts::PI]; 2],
            };
            Ok(JointKind::Universal {
                axes: [a0, a1],
                limits,
            })
        }
        "ball" => {
            let o = Options::new(map, "limit", &["kind", "swing", "twist_min", "twist_max"])?;
            let swing = o.f32("swing")?.unwrap_or(180.0);
            if !(0.0..=180.0).contains(&swing) {
                return Err(runtime_error(format!(
                    "limit: swing must be in [0, 180] degrees, got {swing}"
                )));
            }
            let twist_min = o.f32("twist_min")?.unwrap_or(-180.0);
            let twist_max = o.f32("twist_max")?.unwrap_or(180.0);
            ordered(twist_min, twist_max, "limit: ball twist")?;
            Ok(JointKind::Ball {
                swing: rad(swing),
                twist_min: rad(twist_min),
                twist_max: rad(twist_max),
            })
        }
        "prismatic" => {
            let o = Options::new(map, "limit", &["kind", "axis", "min", "max"])?;
            let axis = o
                .vec3("axis")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs an axis"))?;
            let axis = unit_axis(axis, "limit: the prismatic axis")?;
            let min = o
                .f32("min")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs min (metres)"))?;
            let max = o
                .f32("max")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs max (metres)"))?;
            ordered(min, max, "limit: prismatic")?;
            Ok(JointKind::Prismatic { axis, min, max })
        }
        "fixed" => {
            Options::new(map, "limit", &["kind"])?;
            Ok(JointKind::Fixed)
        }
        "free" => {
            Options::new(map, "limit", &["kind"])?;
            Ok(JointKind::Free)
        }
        other => Err(runtime_error(format!(
            "limit: unknown kind {other:?}; use hinge, ball, universal, prismatic, fixed or free"
        ))),
    }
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
    pub fn fk_pose(&mut self) -> NativeResult<&Pose> {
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

    fn layers_changed(&mut self) {
        self.charge(self.controls.layers.len() / 8);
        self.fk_valid = false;
    }

    fn play(
        &mut self,
        clip: &Dynamic,
        weight: &Dynamic,
        options: Option<&Map>,
        additive: bool,
    ) -> NativeResult<()> {
        let function = if additive { "play_additive" } else { "play" };
        let clip = self.clip(clip, function)?;
        let weight = finite_f32(weight, &format!("{function}: the weight"))?;
        if additive && !(-1.0..=1.0).contains(&weight) {
            return Err(runtime_error(format!(
                "play_additive: the weight must be in [-1, 1], got {weight}"
            )));
        }
        if !additive && weight < 0.0 {
            return Err(runtime_error(format!(
                "play: the weight must be ≥ 0, got {weight}"
            )));
        }
        let time = self.time;
        let mut layer = match self.controls.layer_mut(clip) {
            Some(l) => l.clone(),
            None => Layer::new(clip, weight, time),
        };
        layer.weight = weight;
        layer.fade = None;
        layer.additive = additive;
        if let Some(map) = options {
            let o = Options::new(
                map,
                function,
                &["start", "speed", "looping", "mask", "time"],
            )?;
            if let Some(start) = o.f32("start")? {
                layer.start = start;
            }
            if let Some(speed) = o.f32("speed")? {
                layer.speed = speed;
            }
            if let Some(looping) = o.bool("looping")? {
                layer.looping = looping;
            }
            if let Some(mask) = o.string("mask")? {
                layer.mask = Some(self.joint(&Dynamic::from(mask), function)?);
            }
            if let Some(t) = o.f32("time")? {
                layer.fixed_time = Some(t);
            }
        }
        match self.controls.layer_mut(clip) {
            Some(l) => *l = layer,
            None => self.controls.layers.push(layer),
        }
        self.layers_changed();
        Ok(())
    }

    fn layer(&mut self, clip: &Dynamic, function: &str) -> NativeResult<&mut Layer> {
        let index = self.clip(clip, function)?;
        let name = self.clip_names[index].clone();
        self.controls.layer_mut(index).ok_or_else(|| {
            runtime_error(format!(
                "{function}: clip {name:?} is not playing; call play({name:?}, weight) first"
            ))
        })
    }

    fn crossfade(
        &mut self,
        from: &Dynamic,
        to: &Dynamic,
        seconds: &Dynamic,
        start: Option<&Dynamic>,
    ) -> NativeResult<()> {
        let from = self.clip(from, "crossfade")?;
        let to = self.clip(to, "crossfade")?;
        let duration = finite_f32(seconds, "crossfade: the duration")?;
        if duration < 0.0 {
            return Err(runtime_error(format!(
                "crossfade: the duration must be ≥ 0 seconds, got {duration}"
            )));
        }
        if from == to {
            return Err(runtime_error("crossfade: from and to are the same clip"));
        }
        let start = match start {
            Some(s) => finite_f32(s, "crossfade: the start time")?,
            None => self.time,
        };
        let explicit_start = start != self.time;
        let Some(from_layer) = self.controls.layer_mut(from) else {
            let name = self.clip_names[from].clone();
            return Err(runtime_error(format!(
                "crossfade: clip {name:?} is not playing; call play({name:?}, weight) first"
            )));
        };
        // The same cross-fade again (e.g. from every frame after a time) changes nothing.
        if let Some(f) = &from_layer.fade
            && f.partner == to
            && f.to == 0.0
            && f.fade.duration == duration
            && (!explicit_start || f.fade.start == start)
        {
            return Ok(());
        }
        let full = from_layer.weight_at(start);
        from_layer.fade = Some(Fade {
            fade: CrossFade::new(start, duration),
            from: full,
            to: 0.0,
            partner: to,
        });
        let to_layer = match self.controls.layer_mut(to) {
            Some(l) => l,
            None => {
                self.controls.layers.push(Layer::new(to, 0.0, start));
                self.controls.layers.last_mut().expect("just pushed")
            }
        };
        let begin = to_layer.weight_at(start);
        to_layer.fade = Some(Fade {
            fade: CrossFade::new(start, duration),
            from: begin,
            to: full,
            partner: from,
        });
        self.layers_changed();
        Ok(())
    }

    fn declare_chain(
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

    fn look_at(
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

/// The argument of `ik_iterations`: a whole number in `1..=MAX_IK_ITERATIONS`.
fn iteration_count(count: &Dynamic) -> NativeResult<u32> {
    let n = number(count, "ik_iterations: the count")?;
    if n.fract() != 0.0 || !(1.0..=f64::from(MAX_IK_ITERATIONS)).contains(&n) {
        return Err(runtime_error(format!(
            "ik_iterations: the count must be a whole number in 1..={MAX_IK_ITERATIONS}, got {n}"
        )));
    }
    Ok(n as u32)
}

/// The argument of `ik_tolerance`: finite metres above 0.
fn tolerance_metres(metres: &Dynamic) -> NativeResult<f32> {
    let m = finite_f32(metres, "ik_tolerance: the tolerance")?;
    if m <= 0.0 {
        return Err(runtime_error(format!(
            "ik_tolerance: the tolerance must be > 0 metres, got {m}"
        )));
    }
    Ok(m)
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

/// The character API works inside script functions only: top-level statements run again
/// before every call of `setup` and `frame` (Rhai's way of making `const` values visible
/// to functions as `global::NAME`), so an API call there would repeat every frame.
fn in_function(ctx: &NativeCallContext, function: &str) -> NativeResult<()> {
    // Rhai's debugger (registered by the engine to track positions) keeps the stack of
    // calls; at the top level it holds only this native call itself.
    let depth = ctx.debugger().map_or(2, |d| d.call_stack().len());
    if depth <= 1 {
        Err(runtime_error(format!(
            "{function}() can only be called from inside a function (setup, frame or a \
             helper); top-level statements are for const values and fn definitions"
        )))
    } else {
        Ok(())
    }
}

/// Registers the character API on `engine`, bound to `host`.
pub(crate) fn register(engine: &mut Engine, host: &SharedHost) {
    macro_rules! api {
        ($name:literal, |$s:ident $(, $arg:ident)*| -> $ret:ty $body:block) => {{
            let h = host.clone();
            engine.register_fn($name, move |ctx: NativeCallContext, $($arg: Dynamic),*| -> $ret {
                in_function(&ctx, $name)?;
                let mut guard = lock(&h);
                let $s: &mut Host = &mut guard;
                $s.meter.charge(API_CALL_OPERATIONS);
                $body
            });
        }};
        ($name:literal, |$s:ident $(, $arg:ident)*| $body:expr) => {{
            let h = host.clone();
            engine.register_fn($name, move |ctx: NativeCallContext, $($arg: Dynamic),*| {
                in_function(&ctx, $name)?;
                let mut guard = lock(&h);
                let $s: &mut Host = &mut guard;
                $s.meter.charge(API_CALL_OPERATIONS);
                $body
            });
        }};
    }

    // Clip layers.
    api!("play", |s, clip, weight| s
        .play(&clip, &weight, None, false));
    {
        let h = host.clone();
        engine.register_fn(
            "play",
            move |ctx: NativeCallContext, clip: Dynamic, weight: Dynamic, opts: Map| {
                in_function(&ctx, "play")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.play(&clip, &weight, Some(&opts), false)
            },
        );
        let h = host.clone();
        engine.register_fn(
            "play_additive",
            move |ctx: NativeCallContext, clip: Dynamic, weight: Dynamic, opts: Map| {
                in_function(&ctx, "play_additive")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.play(&clip, &weight, Some(&opts), true)
            },
        );
    }
    api!("play_additive", |s, clip, weight| s
        .play(&clip, &weight, None, true));
    api!("stop", |s, clip| -> NativeResult<()> {
        let c = s.clip(&clip, "stop")?;
        s.controls.layers.retain(|l| l.clip != c);
        s.layers_changed();
        Ok(())
    });
    api!("set_weight", |s, clip, weight| -> NativeResult<()> {
        let w = finite_f32(&weight, "set_weight: the weight")?;
        let c = s.clip(&clip, "set_weight")?;
        let time = s.time;
        match s.controls.layer_mut(c) {
            Some(l) => {
                if l.additive && !(-1.0..=1.0).contains(&w) {
                    return Err(runtime_error(format!(
                        "set_weight: an additive layer's weight must be in [-1, 1], got {w}"
                    )));
                }
                if !l.additive && w < 0.0 {
                    return Err(runtime_error(format!(
                        "set_weight: the weight must be ≥ 0, got {w}"
                    )));
                }
                l.weight = w;
                l.fade = None;
            }
            None => {
                if w < 0.0 {
                    return Err(runtime_error(format!(
                        "set_weight: the weight must be ≥ 0, got {w}"
                    )));
                }
                s.controls.layers.push(Layer::new(c, w, time));
            }
        }
        s.layers_changed();
        Ok(())
    });
    api!("set_clip_time", |s, clip, time| -> NativeResult<()> {
        let t = finite_f32(&time, "set_clip_time: the time")?;
        s.layer(&clip, "set_clip_time")?.fixed_time = Some(t);
        s.layers_changed();
        Ok(())
    });
    api!("set_speed", |s, clip, speed| -> NativeResult<()> {
        let v = finite_f32(&speed, "set_speed: the speed")?;
        let now = s.time;
        let layer = s.layer(&clip, "set_speed")?;
        // Keep the clip time continuous at the moment of the change.
        let clip_now = (now - layer.start) * layer.speed;
        layer.speed = v;
        layer.start = if v != 0.0 { now - clip_now / v } else { now };
        if v == 0.0 {
            layer.fixed_time = Some(clip_now);
        }
        s.layers_changed();
        Ok(())
    });
    api!("crossfade", |s, from, to, seconds| s
        .crossfade(&from, &to, &seconds, None));
    api!("crossfade", |s, from, to, seconds, start| s.crossfade(
        &from,
        &to,
        &seconds,
        Some(&start)
    ));
    api!("clip_duration", |s, clip| -> NativeResult<FLOAT> {
        let c = s.clip(&clip, "clip_duration")?;
        Ok(FLOAT::from(s.clip_durations[c]))
    });
    api!("clip_weight", |s, clip| -> NativeResult<FLOAT> {
        let c = s.clip(&clip, "clip_weight")?;
        let t = s.time;
        Ok(s.controls
            .layers
            .iter()
            .find(|l| l.clip == c)
            .map_or(0.0, |l| FLOAT::from(l.weight_at(t))))
    });
    {
        let h = host.clone();
        engine.register_fn(
            "clip_names",
            move |ctx: NativeCallContext| -> NativeResult<Array> {
                in_function(&ctx, "clip_names")?;
                let s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.clip_names.len() / 4);
                Ok(s.clip_names
                    .iter()
                    .map(|n| Dynamic::from(n.clone()))
                    .collect())
            },
        );
        let h = host.clone();
        engine.register_fn(
            "joint_names",
            move |ctx: NativeCallContext| -> NativeResult<Array> {
                in_function(&ctx, "joint_names")?;
                let s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.skeleton.len() / 4);
                Ok(s.skeleton
                    .names()
                    .iter()
                    .map(|n| Dynamic::from(n.clone()))
                    .collect())
            },
        );
    }

    // IK chains.
    api!("chain", |s, name, root, effector| s
        .declare_chain(&name, &root, &effector));
    api!("solver", |s, chain, name| -> NativeResult<()> {
        let name = string_arg(&name, "solver: the solver name")?;
        let solver =
            crate::solve::parse_solver(&name).map_err(|e| runtime_error(format!("solver: {e}")))?;
        let skeleton = s.skeleton.clone();
        let c = s.chain(&chain, "solver")?;
        let joints = skeleton.path(c.root, c.effector).map_or(0, |p| p.len());
        if solver == puppetry_ik::Solver::TwoBone && joints != 3 {
            return Err(runtime_error(format!(
                "solver: two-bone needs a chain of 3 joints (root, middle, effector); chain {:?} has {joints}",
                c.name
            )));
        }
        c.solver = solver;
        Ok(())
    });
    api!("target", |s, chain, position| -> NativeResult<()> {
        let p = vec3_arg(&position, "target: the position")?;
        s.chain(&chain, "target")?.target = Some(p);
        Ok(())
    });
    api!("target_rotation", |s,
                             chain,
                             rotation|
     -> NativeResult<()> {
        let q = quat_arg(&rotation, "target_rotation: the rotation")?;
        s.chain(&chain, "target_rotation")?.target_rotation = Some(q);
        Ok(())
    });
    api!("clear_target", |s, chain| -> NativeResult<()> {
        let c = s.chain(&chain, "clear_target")?;
        c.target = None;
        c.target_rotation = None;
        Ok(())
    });
    api!("ik_weight", |s, chain, weight| -> NativeResult<()> {
        let w = unit_weight(&weight, "ik_weight: the weight")?;
        s.chain(&chain, "ik_weight")?.weight = w;
        Ok(())
    });
    api!("pole", |s, chain, position| -> NativeResult<()> {
        let p = vec3_arg(&position, "pole: the position")?;
        s.chain(&chain, "pole")?.pole = Some(p);
        Ok(())
    });
    api!("ik_iterations", |s, chain, count| -> NativeResult<()> {
        let n = iteration_count(&count)?;
        s.chain(&chain, "ik_iterations")?.iterations = Some(n);
        Ok(())
    });
    api!("ik_tolerance", |s, chain, metres| -> NativeResult<()> {
        let m = tolerance_metres(&metres)?;
        s.chain(&chain, "ik_tolerance")?.tolerance = Some(m);
        Ok(())
    });
    {
        let h = host.clone();
        engine.register_fn(
            "limit",
            move |ctx: NativeCallContext, joint: Dynamic, map: Map| -> NativeResult<()> {
                in_function(&ctx, "limit")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.charge(s.controls.limits.len() / 8);
                let j = s.joint(&joint, "limit")?;
                let kind = parse_limit(&map)?;
                match s.controls.limits.iter_mut().find(|(k, _)| *k == j) {
                    Some(l) => l.1 = kind,
                    None => s.controls.limits.push((j, kind)),
                }
                Ok(())
            },
        );
        let h = host.clone();
        engine.register_fn(
            "look_at",
            move |ctx: NativeCallContext, joint: Dynamic, target: Dynamic, opts: Map| {
                in_function(&ctx, "look_at")?;
                let mut s = lock(&h);
                s.meter.charge(API_CALL_OPERATIONS);
                s.look_at(&joint, &target, Some(&opts))
            },
        );
    }
    api!("look_at", |s, joint, target| s
        .look_at(&joint, &target, None));
    api!("clear_look_at", |s, joint| -> NativeResult<()> {
        let j = s.joint(&joint, "clear_look_at")?;
        s.controls.look_ats.retain(|l| l.joint != j);
        Ok(())
    });

    // Queries on the FK pose.
    api!("joint_position", |s, joint| -> NativeResult<glam::Vec3> {
        let j = s.joint(&joint, "joint_position")?;
        Ok(s.fk_pose()?.world[j.get()].w_axis.truncate())
    });
    api!("joint_rotation", |s, joint| -> NativeResult<Quat> {
        let j = s.joint(&joint, "joint_rotation")?;
        let (_, r, _) = s.fk_pose()?.world[j.get()].to_scale_rotation_translation();
        Ok(r.normalize())
    });
    api!("joint_local_rotation", |s, joint| -> NativeResult<Quat> {
        let j = s.joint(&joint, "joint_local_rotation")?;
        Ok(s.fk_pose()?.local[j.get()].rotation)
    });
    api!("rest_position", |s, joint| -> NativeResult<glam::Vec3> {
        let j = s.joint(&joint, "rest_position")?;
        // The whole rest pose is computed for one joint.
        s.charge(s.skeleton.len() / 2);
        let rest = crate::fk::Pose::rest(&s.skeleton);
        Ok(rest.world[j.get()].w_axis.truncate())
    });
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

    #[test]
    fn limit_maps_become_joint_kinds() {
        let engine = crate::engine::sandboxed_engine(&crate::Limits::default());
        let map: Map = engine
            .eval("#{ kind: \"hinge\", axis: vec3(0, 0, 2), min: -150.0, max: 0 }")
            .unwrap();
        let kind = parse_limit(&map).unwrap();
        let JointKind::Hinge { axis, min, max } = kind else {
            panic!("{kind:?}")
        };
        assert_eq!(axis, Vec3::Z);
        assert!((min + 150f32.to_radians()).abs() < 1e-6);
        assert_eq!(max, 0.0);

        let map: Map = engine
            .eval("#{ kind: \"ball\", swing: 45, twist_min: -10, twist_max: 20 }")
            .unwrap();
        assert_eq!(
            parse_limit(&map).unwrap(),
            JointKind::Ball {
                swing: 45f32.to_radians(),
                twist_min: (-10f32).to_radians(),
                twist_max: 20f32.to_radians()
            }
        );
        let map: Map = engine
            .eval("#{ kind: \"universal\", axes: [vec3(1, 0, 0), [0, 0, 1]], limits: [[-60, 60], [-30, 30]] }")
            .unwrap();
        let JointKind::Universal { axes, limits } = parse_limit(&map).unwrap() else {
            panic!()
        };
        assert_eq!(axes, [Vec3::X, Vec3::Z]);
        assert!((limits[1][0] + 30f32.to_radians()).abs() < 1e-6);
        let map: Map = engine
            .eval("#{ kind: \"prismatic\", axis: vec3(1, 0, 0), min: 0.0, max: 0.5 }")
            .unwrap();
        assert_eq!(
            parse_limit(&map).unwrap(),
            JointKind::Prismatic {
                axis: Vec3::X,
                min: 0.0,
                max: 0.5
            }
        );

        for (src, needle) in [
            ("#{ kind: \"hinge\" }", "needs an axis"),
            ("#{ kind: \"hinge\", axis: vec3(0, 0, 0) }", "zero length"),
            (
                "#{ kind: \"hinge\", axis: vec3(0, 0, 1), min: 10, max: -10 }",
                "above max",
            ),
            (
                "#{ kind: \"hinge\", axis: vec3(0, 0, 1), mni: 10 }",
                "unknown option \"mni\"",
            ),
            ("#{ kind: \"elbow\" }", "unknown kind"),
            ("#{ axis: vec3(0, 0, 1) }", "needs a kind"),
            ("#{ kind: \"ball\", swing: 200 }", "swing must be in"),
            (
                "#{ kind: \"prismatic\", axis: vec3(1, 0, 0), min: 0 }",
                "needs max",
            ),
        ] {
            let map: Map = engine.eval(src).unwrap();
            let err = parse_limit(&map).unwrap_err().to_string();
            assert!(err.contains(needle), "{src}: {err}");
        }
    }
}
