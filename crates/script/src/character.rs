//! A character driven by a script: the per-frame evaluation FK → script → IK → look-at.
//!
//! # The order of one frame, `evaluate(t)`
//! 1. **Time.** The script time becomes `t` (seconds; `setup` ran at `t = 0`).
//! 2. **Script.** `frame(t)` runs. Clip changes it makes (`play`, `set_weight`,
//!    `set_clip_time`, `crossfade`, …) apply to this frame. Queries (`joint_position`,
//!    `joint_rotation`) see the **keyframe (FK) pose** of the clip layers *as they are at
//!    the moment of the query*, sampled at `t`: query after changing the layers and you get
//!    the new pose. IK and look-at results are never visible to queries, so targets derived
//!    from FK positions do not feed back on themselves.
//! 3. **FK.** The layers, as `frame(t)` left them, are sampled at `t` and blended (normal
//!    layers by normalised weight, then additive layers), then local→model.
//! 4. **IK.** Every chain with a target and a weight above 0 is solved, in the order the
//!    chains were declared (chains sharing joints with a joint-sharing solver are solved
//!    together), on the FK pose, with the joint limits (rig file, overridden per joint by
//!    the script's `limit`), and blended against the FK pose by its weight. local→model is
//!    redone below each chain.
//! 5. **Look-at**, in the order the constraints were first set: each joint is turned by the
//!    shortest rotation that points its aim axis at the target, slerped by its weight,
//!    clamped to its limit; local→model is redone below it.
//! 6. The result: joint-local pose, world matrices, morph weights, IK reports.
//!
//! The same script, character and time give the same frame, whatever frames were
//! evaluated before — except for state the script itself keeps across frames through the
//! API (a cross-fade started at the first frame after some time, a clip `play`ed from a
//! frame, which starts at that frame's time).

use crate::controls::{ChainControl, LookAtControl};
use crate::error::ScriptError;
use crate::host::lock;
use crate::script::Script;
use crate::solve::{ChainSolver, SolveReport};
use glam::{Mat4, Quat, Vec3};
use puppetry_anim::Clip;
use puppetry_anim::Frame;
use puppetry_rig::{JointIndex, JointKind, Skeleton, local_to_model, local_to_model_subtree};

/// One IK chain in an evaluated frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainFrame {
    /// The script's name for the chain.
    pub name: String,
    /// First joint the solver moves.
    pub root: JointIndex,
    /// The joint that should reach the target.
    pub effector: JointIndex,
    /// World-space target position, metres, when set.
    pub target: Option<Vec3>,
    /// World-space target orientation of the effector, when set.
    pub target_rotation: Option<Quat>,
    /// FK/IK weight used, in `[0, 1]`.
    pub weight: f32,
    /// The solver's report, when the chain was solved this frame (it has a target and a
    /// weight above 0). Errors are measured on the solved pose before the FK/IK blend.
    pub report: Option<SolveReport>,
    /// Distance from the effector (in the final pose, after the blend and the look-at
    /// constraints) to the target, metres, when there is a target position.
    pub effector_error: Option<f32>,
}

/// One aim constraint in an evaluated frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAtFrame {
    /// The joint turned.
    pub joint: JointIndex,
    /// World-space point aimed at, metres.
    pub target: Vec3,
    /// The joint-local aim axis (unit).
    pub axis: Vec3,
    /// Weight used.
    pub weight: f32,
    /// Angle between the aim axis (world) and the direction to the target in the final
    /// pose, degrees (0 when the target is at the joint).
    pub error_degrees: f32,
}

/// The result of one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EvaluatedFrame {
    /// Script time, seconds.
    pub time: f32,
    /// The final pose (after IK and look-at): joint-local transforms, world matrices and the
    /// morph weights a playing clip gives (empty elsewhere), by skeleton joint.
    pub pose: Frame,
    /// World matrices of the keyframe (FK) pose, before IK and look-at.
    pub fk_world: Vec<Mat4>,
    /// Every declared chain, in declaration order.
    pub chains: Vec<ChainFrame>,
    /// Every aim constraint, in the order they were set.
    pub look_ats: Vec<LookAtFrame>,
}

impl EvaluatedFrame {
    /// The world position of a joint, metres.
    #[must_use]
    pub fn joint_position(&self, joint: JointIndex) -> Vec3 {
        self.pose.world[joint.get()].w_axis.truncate()
    }

    /// The chain called `name`.
    #[must_use]
    pub fn chain(&self, name: &str) -> Option<&ChainFrame> {
        self.chains.iter().find(|c| c.name == name)
    }
}

/// A skeleton with clips, joint limits and a script that moves it.
#[derive(Debug)]
pub struct ScriptedCharacter {
    script: Script,
    skeleton: Skeleton,
    rig_constraints: Vec<JointKind>,
    constraints: Vec<JointKind>,
    solver: ChainSolver,
    pose: Frame,
    /// Targets the host has pinned by chain name (a viewer's dragged gizmo), replacing the
    /// script's own target for that chain.
    target_overrides: Vec<(String, Vec3)>,
}

impl ScriptedCharacter {
    /// Binds `script` to a character — its skeleton (every node of the scene, as in
    /// `puppetry_gltf::Asset::skeleton`), its clips and the joint kinds by joint (from the
    /// rig file; `Free` where none; shorter slices count as `Free`) — and runs the script's
    /// top-level statements and `setup()` at time 0.
    ///
    /// # Errors
    /// A clip that cannot be prepared for sampling, or any error the script raises in its
    /// top level or `setup`.
    pub fn new(
        skeleton: &Skeleton,
        clips: &[Clip],
        constraints: &[JointKind],
        script: Script,
    ) -> Result<Self, ScriptError> {
        Self::bind(skeleton, clips, constraints, script, None)
    }

    /// [`ScriptedCharacter::new`] with `retargeter` carrying out the script's `retarget`
    /// calls in `setup` (without one, `retarget` is an error).
    ///
    /// # Errors
    /// As [`ScriptedCharacter::new`], and whatever `retargeter` refuses.
    pub fn with_retargeter(
        skeleton: &Skeleton,
        clips: &[Clip],
        constraints: &[JointKind],
        script: Script,
        retargeter: std::sync::Arc<dyn crate::ClipRetargeter>,
    ) -> Result<Self, ScriptError> {
        Self::bind(skeleton, clips, constraints, script, Some(retargeter))
    }

    fn bind(
        skeleton: &Skeleton,
        clips: &[Clip],
        constraints: &[JointKind],
        script: Script,
        retargeter: Option<std::sync::Arc<dyn crate::ClipRetargeter>>,
    ) -> Result<Self, ScriptError> {
        let file = script.file().to_owned();
        {
            let mut host = lock(&script.host);
            host.bind(skeleton, clips)
                .map_err(|(clip, e)| ScriptError::Invalid {
                    file: file.clone(),
                    message: format!("clip {clip} ({:?}): {e}", clips[clip].name),
                })?;
            host.retargeter = retargeter;
            host.script_dir = std::path::Path::new(&file)
                .parent()
                .map(std::path::Path::to_path_buf)
                .unwrap_or_default();
        }
        let mut rig_constraints = vec![JointKind::Free; skeleton.len()];
        for (c, k) in rig_constraints.iter_mut().zip(constraints) {
            *c = *k;
        }
        let mut character = Self {
            constraints: rig_constraints.clone(),
            rig_constraints,
            solver: ChainSolver::default(),
            pose: Frame::rest(skeleton),
            skeleton: skeleton.clone(),
            script,
            target_overrides: Vec::new(),
        };
        lock(&character.script.host).in_setup = true;
        let setup = character.script.run_setup();
        {
            // `retarget` loads files in setup only; the host keeps no file access after.
            let mut host = lock(&character.script.host);
            host.in_setup = false;
            host.retargeter = None;
        }
        setup?;
        Ok(character)
    }

    /// [`ScriptedCharacter::new`] with the skeleton and clips of an imported asset and its
    /// joint kinds (e.g. `puppetry::Model::constraints`, or `RigFile::resolve`).
    ///
    /// # Errors
    /// As [`ScriptedCharacter::new`].
    pub fn from_asset(
        asset: &puppetry_gltf::Asset,
        constraints: &[JointKind],
        script: Script,
    ) -> Result<Self, ScriptError> {
        Self::new(&asset.skeleton, &asset.clips, constraints, script)
    }

    /// Pins the position target of the chain called `chain` to `target` (world space,
    /// metres) from the next evaluation on, whatever the script sets — or, with `None`,
    /// hands it back to the script. The chain's weight and orientation target stay the
    /// script's. Returns false, changing nothing, when `target` is not finite.
    pub fn set_target_override(&mut self, chain: &str, target: Option<Vec3>) -> bool {
        if target.is_some_and(|t| !t.is_finite()) {
            return false;
        }
        self.target_overrides.retain(|(name, _)| name != chain);
        if let Some(t) = target {
            self.target_overrides.push((chain.to_owned(), t));
        }
        true
    }

    /// The pinned target of `chain`, if the host pinned one.
    #[must_use]
    pub fn target_override(&self, chain: &str) -> Option<Vec3> {
        self.target_overrides
            .iter()
            .find(|(name, _)| name == chain)
            .map(|&(_, t)| t)
    }

    /// Hands every pinned target back to the script.
    pub fn clear_target_overrides(&mut self) {
        self.target_overrides.clear();
    }

    /// Plays clip `clip` (an index into the clips given to [`ScriptedCharacter::new`]) at
    /// `weight` from time 0, looping, as if `setup` had called `play` — for a command
    /// line's `--clip` beside `--script`. A clip the script already plays gets the weight.
    ///
    /// # Errors
    /// No such clip, or a weight that is negative or not finite.
    pub fn play(&mut self, clip: usize, weight: f32) -> Result<(), ScriptError> {
        let file = self.script.file().to_owned();
        let mut host = lock(&self.script.host);
        if clip >= host.clip_names.len() || !(weight.is_finite() && weight >= 0.0) {
            return Err(ScriptError::Invalid {
                file,
                message: format!(
                    "cannot play clip {clip} at weight {weight}: the model has {} clips and weights must be ≥ 0",
                    host.clip_names.len()
                ),
            });
        }
        match host.controls.layer_mut(clip) {
            Some(layer) => {
                layer.weight = weight;
                layer.fade = None;
            }
            None => host
                .controls
                .layers
                .push(crate::controls::Layer::new(clip, weight, 0.0)),
        }
        host.fk_valid = false;
        Ok(())
    }

    /// Sets the IK position tolerance (metres) and iteration budget of every chain whose
    /// script sets none with `ik_tolerance` / `ik_iterations` — for a command line's
    /// `--ik-tolerance` and `--ik-iterations` beside `--script`. Without this call the
    /// IK crate's defaults hold (1e-4 m, 100 iterations).
    ///
    /// # Errors
    /// A tolerance that is not finite and above 0, or an iteration budget outside
    /// `1..=MAX_IK_ITERATIONS`; nothing changes then.
    pub fn set_ik_defaults(&mut self, tolerance: f32, iterations: u32) -> Result<(), ScriptError> {
        let valid = tolerance.is_finite()
            && tolerance > 0.0
            && (1..=crate::MAX_IK_ITERATIONS).contains(&iterations);
        if !valid {
            return Err(ScriptError::Invalid {
                file: self.script.file().to_owned(),
                message: format!(
                    "IK tolerance {tolerance} m and {iterations} iterations: the tolerance \
                     must be finite and above 0, the iterations in 1..={}",
                    crate::MAX_IK_ITERATIONS
                ),
            });
        }
        self.solver.default_tolerance = Some(tolerance);
        self.solver.default_iterations = Some(iterations);
        Ok(())
    }

    /// The skeleton.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The script.
    #[must_use]
    pub fn script(&self) -> &Script {
        &self.script
    }

    /// The joint kinds in force, by joint: the rig file's, overridden by the script's
    /// `limit` calls so far.
    #[must_use]
    pub fn constraints(&self) -> &[JointKind] {
        &self.constraints
    }

    /// Evaluates the frame at script time `t` seconds (see the module doc for the order).
    ///
    /// # Errors
    /// A non-finite time, an error the script raises in `frame(t)`, or a chain the IK
    /// solver refuses (e.g. `two-bone` on a chain that is not two bones).
    pub fn evaluate(&mut self, t: f32) -> Result<EvaluatedFrame, ScriptError> {
        let mut frame = EvaluatedFrame::default();
        self.evaluate_into(t, &mut frame)?;
        Ok(frame)
    }

    /// As [`ScriptedCharacter::evaluate`], reusing the buffers of `frame`.
    ///
    /// # Errors
    /// As [`ScriptedCharacter::evaluate`].
    pub fn evaluate_into(&mut self, t: f32, frame: &mut EvaluatedFrame) -> Result<(), ScriptError> {
        let file = self.script.file().to_owned();
        if !t.is_finite() {
            return Err(ScriptError::Invalid {
                file,
                message: format!("time {t} is not a finite number of seconds"),
            });
        }
        {
            let mut host = lock(&self.script.host);
            host.time = t;
            host.fk_valid = false;
        }
        self.script.run_frame(t)?;

        let (mut chains, look_ats) = {
            let mut host = lock(&self.script.host);
            let pose = host
                .fk_pose()
                .map_err(|e| ScriptError::from_eval(&file, &e, None, rhai::Position::NONE))?;
            self.pose.clone_from(pose);
            self.constraints.clone_from(&self.rig_constraints);
            for &(j, kind) in &host.controls.limits {
                self.constraints[j.get()] = kind;
            }
            (host.controls.chains.clone(), host.controls.look_ats.clone())
        };
        for c in &mut chains {
            if let Some(t) = self.target_override(&c.name) {
                c.target = Some(t);
            }
        }
        frame.time = t;
        frame.fk_world.clone_from(&self.pose.world);

        let reports = self
            .solver
            .solve(
                &self.skeleton,
                &self.constraints,
                &chains,
                &mut self.pose.local,
                &mut self.pose.world,
            )
            .map_err(|message| ScriptError::Invalid {
                file: file.clone(),
                message,
            })?;

        for look in &look_ats {
            apply_look_at(&self.skeleton, &self.constraints, look, &mut self.pose);
        }
        // One final full pass, so every matrix reflects every correction.
        local_to_model(&self.skeleton, &self.pose.local, &mut self.pose.world);

        frame.pose.clone_from(&self.pose);
        frame.chains = chains
            .iter()
            .zip(reports)
            .map(|(c, report)| chain_frame(c, report, &self.pose.world))
            .collect();
        frame.look_ats = look_ats
            .iter()
            .map(|l| look_at_frame(l, &self.pose.world))
            .collect();
        Ok(())
    }
}

fn chain_frame(c: &ChainControl, report: Option<SolveReport>, world: &[Mat4]) -> ChainFrame {
    let effector = world[c.effector.get()].w_axis.truncate();
    ChainFrame {
        name: c.name.clone(),
        root: c.root,
        effector: c.effector,
        target: c.target,
        target_rotation: c.target_rotation,
        weight: c.weight,
        report,
        effector_error: c.target.map(|t| t.distance(effector)),
    }
}

/// The world direction of a joint-local axis.
fn world_axis(world: &Mat4, axis: Vec3) -> Vec3 {
    world.transform_vector3(axis).normalize_or_zero()
}

fn look_at_frame(l: &LookAtControl, world: &[Mat4]) -> LookAtFrame {
    let m = &world[l.joint.get()];
    let to = (l.target - m.w_axis.truncate()).normalize_or_zero();
    let aim = world_axis(m, l.axis);
    let error_degrees = if to == Vec3::ZERO || aim == Vec3::ZERO {
        0.0
    } else {
        // atan2 keeps small angles exact where acos of a dot product near 1 cannot.
        aim.cross(to).length().atan2(aim.dot(to)).to_degrees()
    };
    LookAtFrame {
        joint: l.joint,
        target: l.target,
        axis: l.axis,
        weight: l.weight,
        error_degrees,
    }
}

/// Turns `look.joint` so its aim axis points at the target (see the module doc, step 5).
fn apply_look_at(
    skeleton: &Skeleton,
    constraints: &[JointKind],
    look: &LookAtControl,
    pose: &mut Frame,
) {
    let j = look.joint.get();
    let m = pose.world[j];
    let to = (look.target - m.w_axis.truncate()).normalize_or_zero();
    let aim = world_axis(&m, look.axis);
    if to == Vec3::ZERO || aim == Vec3::ZERO || look.weight <= 0.0 {
        return;
    }
    // World-space correction, carried into the parent's frame: the joint's new local
    // rotation is P⁻¹ · Δ · P · local, with P the parent's world rotation.
    let delta = Quat::from_rotation_arc(aim, to);
    let parent_rotation = match skeleton.parent(look.joint) {
        Some(p) => {
            let (_, r, _) = pose.world[p.get()].to_scale_rotation_translation();
            r.normalize()
        }
        None => Quat::IDENTITY,
    };
    let local_delta = parent_rotation.inverse() * delta * parent_rotation;
    let current = pose.local[j].rotation;
    let aimed = (local_delta * current).normalize();
    let mut out = pose.local[j];
    out.rotation = current.slerp(aimed, look.weight.min(1.0)).normalize();
    let kind = constraints.get(j).copied().unwrap_or(JointKind::Free);
    if kind != JointKind::Free {
        let bone = puppetry_ik::constraints::bone_axis(skeleton, look.joint);
        puppetry_ik::constraints::clamp_local(&kind, &skeleton.rest_pose()[j], bone, &mut out);
    }
    if out.is_finite() {
        pose.local[j] = out;
        local_to_model_subtree(skeleton, look.joint, &pose.local, &mut pose.world);
    }
}
