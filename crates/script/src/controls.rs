//! What a script has set: clip layers, IK chains with their targets and weights, joint
//! limits, and look-at constraints. Plain data, changed by the script API between frames
//! and read by the per-frame evaluation.
//!
//! Everything a script sets **persists** until the script changes it: a target set in
//! `setup` holds for every frame; one set in `frame(t)` holds until the next call sets it
//! again.

use glam::{Quat, Vec3};
use puppetry_anim::{CrossFade, Wrap};
use puppetry_rig::{JointIndex, JointKind};

/// One clip layer.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layer {
    /// Index into the character's clips.
    pub clip: usize,
    /// Weight when no fade runs, ≥ 0 (additive layers: in `[-1, 1]`).
    pub weight: f32,
    /// A cross-fade in progress (or finished) on this layer.
    pub fade: Option<Fade>,
    /// Script time (seconds) at which clip time 0 plays.
    pub start: f32,
    /// Playback rate (clip seconds per script second).
    pub speed: f32,
    /// A clip time fixed by `set_clip_time`, seconds; overrides `start` and `speed`.
    pub fixed_time: Option<f32>,
    /// Loop (true) or hold the end values (false).
    pub looping: bool,
    /// Added on top of the normal blend as a delta against the clip's pose at time 0.
    pub additive: bool,
    /// Only this joint's sub-tree is affected, when set.
    pub mask: Option<JointIndex>,
}

/// A weight ramp on one layer, from a `crossfade` call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fade {
    /// When and how long.
    pub fade: CrossFade,
    /// Weight before the fade.
    pub from: f32,
    /// Weight after the fade.
    pub to: f32,
    /// The clip on the other side of the cross-fade.
    pub partner: usize,
}

impl Layer {
    /// A layer playing `clip` from script time `start`, looping, at weight `weight`.
    pub fn new(clip: usize, weight: f32, start: f32) -> Self {
        Self {
            clip,
            weight,
            fade: None,
            start,
            speed: 1.0,
            fixed_time: None,
            looping: true,
            additive: false,
            mask: None,
        }
    }

    /// The layer's weight at script time `t`.
    pub fn weight_at(&self, t: f32) -> f32 {
        match &self.fade {
            Some(f) => f.from + (f.to - f.from) * f.fade.progress(t),
            None => self.weight,
        }
    }

    /// The clip time sampled at script time `t` in a clip of `duration` seconds.
    ///
    /// A following clip time `(t − start) · speed` wraps into `[0, duration)` when the
    /// layer loops; a fixed time (`set_clip_time`) inside `[0, duration]` is used as
    /// given (so the last key can be shown), outside it wraps the same way.
    pub fn clip_time(&self, t: f32, duration: f32) -> f32 {
        let wrap = if self.looping {
            Wrap::Loop
        } else {
            Wrap::Clamp
        };
        match self.fixed_time {
            Some(fixed) if (0.0..=duration).contains(&fixed) => fixed,
            Some(fixed) => wrap.apply(fixed, duration),
            None => wrap.apply((t - self.start) * self.speed, duration),
        }
    }
}

/// The IK solver a chain uses.
pub(crate) type SolverChoice = puppetry_ik::Solver;

/// One IK chain as the script declared it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ChainControl {
    /// The script's name for it.
    pub name: String,
    /// First joint moved by the solver.
    pub root: JointIndex,
    /// The joint that should reach the target.
    pub effector: JointIndex,
    /// The solver.
    pub solver: SolverChoice,
    /// World-space target position, metres.
    pub target: Option<Vec3>,
    /// World-space target orientation of the effector.
    pub target_rotation: Option<Quat>,
    /// FK/IK blend weight in `[0, 1]`.
    pub weight: f32,
    /// Pole (bend direction hint), world space, for solvers that use one.
    pub pole: Option<Vec3>,
    /// Iteration budget override, `1..=MAX_IK_ITERATIONS` (`ik_iterations`).
    pub iterations: Option<u32>,
    /// Position tolerance override, metres, finite and above 0 (`ik_tolerance`).
    pub tolerance: Option<f32>,
}

impl ChainControl {
    /// True when the chain has something to solve this frame.
    pub fn is_active(&self) -> bool {
        self.weight > 0.0 && (self.target.is_some() || self.target_rotation.is_some())
    }
}

/// An aim constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LookAtControl {
    /// The joint rotated.
    pub joint: JointIndex,
    /// World-space point to aim at, metres.
    pub target: Vec3,
    /// The joint-local axis that should point at the target (unit).
    pub axis: Vec3,
    /// Blend weight in `[0, 1]`.
    pub weight: f32,
}

/// Everything the script has set.
#[derive(Clone, Debug, Default)]
pub(crate) struct Controls {
    /// Clip layers in the order they were first played.
    pub layers: Vec<Layer>,
    /// IK chains in the order they were declared (the order they are solved in).
    pub chains: Vec<ChainControl>,
    /// Joint limits from `limit(...)`, overriding the rig file's.
    pub limits: Vec<(JointIndex, JointKind)>,
    /// Aim constraints in the order they were first set.
    pub look_ats: Vec<LookAtControl>,
}

impl Controls {
    /// The layer playing `clip`, if any.
    pub fn layer_mut(&mut self, clip: usize) -> Option<&mut Layer> {
        self.layers.iter_mut().find(|l| l.clip == clip)
    }

    /// The chain called `name`, if any.
    pub fn chain_mut(&mut self, name: &str) -> Option<&mut ChainControl> {
        self.chains.iter_mut().find(|c| c.name == name)
    }
}
