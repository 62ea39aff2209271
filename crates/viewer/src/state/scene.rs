//! What the viewer shows, on the CPU: the session's [`Model`], its clips with their blend
//! weights and the playhead, the viewer's own IK chains, an optional script, and the
//! evaluation of one frame.
//!
//! ```text
//!  Model::open(path, ModelSpec) ─▶ Scene { model, clip weights, playback, chains, script }
//!  Scene::evaluate_at(t):
//!     rest pose?  ── Model::rest_frame ──────────────────────────────────────┐
//!     script?     ── Model::evaluate_script(t) ───────────────────────────────┤
//!     else        ── Model::evaluate_layers(one layer per clip with a weight) ┤ Frame
//!                                                                             ▼
//!     viewer chains ── Model::ik_problem (the pose spec's solver settings) ─▶ Model::solve_ik
//!                   ─▶ Evaluated { frame, chains: the viewer's, then the script's }
//! ```
//! The clips blend in the model's one clip-layer stack (`anim::LayerStack`, as for `pose`,
//! `render` and scripts); one clip at weight 1 is sampled straight, and IK runs
//! through the session's `Model`, so a frame at the same clip, time and targets is the pose
//! `puppetry pose` and `puppetry render` compute.

use glam::{Mat4, Vec3};
use puppetry_anim::Layer;
use puppetry_ik::{SolveReport, Solver};
use puppetry_rig::JointIndex;
use puppetry_script::{ChainFrame, ScriptedCharacter};
use puppetry_session::spec::SolverName;
use puppetry_session::{ChainRef, ClipRef, Frame, IkSpec, Model, ModelError, ModelSpec, PoseSpec};
use std::path::{Path, PathBuf};
use std::time::SystemTime;
use thiserror::Error;

/// Why a model, script or chain could not be set up, or a frame not evaluated.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The model, rig, clip, chain or script is bad, or IK refused its input.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// The playhead.
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    /// Seconds.
    pub time: f32,
    /// Playing (else paused).
    pub playing: bool,
    /// Speed multiplier.
    pub speed: f32,
    /// Wrap at the end of the clip (else stop there).
    pub looping: bool,
}

/// An IK chain the viewer owns (`--ik`, `--chain`, added in the UI, or by replay), with a
/// target the user drags.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewerChain {
    /// The chain and its world-space target (position dragged; orientation, if given,
    /// kept).
    pub ik: IkSpec,
    /// The solver.
    pub solver: Solver,
    /// FK/IK weight, `[0, 1]`.
    pub weight: f32,
    /// Solved at all.
    pub enabled: bool,
}

/// The outcome of one chain in a frame: the viewer's chains and the script's.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ChainState {
    /// `ROOT..EFFECTOR` or the script's name.
    pub name: String,
    /// True for a chain the viewer owns; false for one the script declared. Both targets
    /// can be dragged: a script chain's drag pins its target (see `pinned`).
    pub draggable: bool,
    /// For a script chain: its target is pinned by a drag, not the script's.
    pub pinned: bool,
    /// Index into [`Scene::chains`] for a viewer chain.
    #[serde(skip)]
    pub viewer_index: Option<usize>,
    /// Joints from root to effector.
    #[serde(skip)]
    pub joints: Vec<JointIndex>,
    /// World-space target, metres.
    pub target: Option<[f32; 3]>,
    /// World-space effector position in the final pose, metres.
    pub effector: [f32; 3],
    /// Solver name.
    pub solver: String,
    /// FK/IK weight.
    pub weight: f32,
    /// Within tolerance.
    pub reached: Option<bool>,
    /// Position error of the solve, metres.
    pub position_error: Option<f32>,
    /// Iterations used.
    pub iterations: Option<u32>,
}

/// One evaluated frame and its chains.
#[derive(Clone, Debug, Default)]
pub struct Evaluated {
    /// The pose.
    pub frame: Frame,
    /// Every chain: the viewer's, then the script's.
    pub chains: Vec<ChainState>,
}

/// A loaded script and the character it drives.
#[derive(Debug)]
pub struct ScriptState {
    /// The script file.
    pub path: PathBuf,
    /// The bound character.
    pub character: ScriptedCharacter,
}

/// The model and everything the viewer does with it.
pub struct Scene {
    /// The model file; `None` for the built-in demo.
    pub model_path: Option<PathBuf>,
    /// Scene and rig file of the model.
    pub model_spec: ModelSpec,
    /// The loaded model.
    pub model: Model,
    /// Blend weight per clip, `[0, 1]`; clips at 0 are not sampled.
    pub clip_weights: Vec<f32>,
    /// The clip the timeline shows.
    pub current_clip: Option<usize>,
    /// The playhead.
    pub playback: Playback,
    /// Show the rest pose instead of the animation.
    pub rest_pose: bool,
    /// The viewer's chains.
    pub chains: Vec<ViewerChain>,
    /// Solver settings every chain shares (tolerance, iterations; the solver and weight of
    /// new chains). Its clip, IK list and script are unused.
    pub ik_settings: PoseSpec,
    /// The script, if any.
    pub script: Option<ScriptState>,
    /// `--retarget-from`: the source's clip, and the index of its retargeted copy among the
    /// model's clips (the source and options are `ik_settings.retarget`).
    pub retargeted: Option<(ClipRef, usize)>,
    /// Morph weights set in the morph panel, by the node that draws the mesh: they replace
    /// that node's weights from the clips (or the file's defaults) in every frame.
    pub morph_overrides: std::collections::BTreeMap<JointIndex, Vec<f32>>,
}

/// Modification time of a file, for reload polling (`None` when it cannot be read).
#[must_use]
pub fn mtime(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// A name for titles and errors: the file, or "built-in demo".
#[must_use]
pub fn display_name(model_path: Option<&Path>) -> String {
    model_path.map_or_else(|| "built-in demo".to_owned(), |p| p.display().to_string())
}

impl Scene {
    /// Loads a model (`None`: the built-in demo) with its scene and rig. Clip 0, if any,
    /// plays at weight 1; time 0, paused; chains use `ik_settings`' solver settings. With
    /// `ik_settings.retarget.retarget_from`, its `clip` of that source is retargeted onto
    /// the model and added to its clips ([`Scene::retargeted`]).
    ///
    /// # Errors
    /// A bad model or rig file; a source, clip or map that does not retarget.
    pub fn load(
        model_path: Option<PathBuf>,
        model_spec: ModelSpec,
        ik_settings: &PoseSpec,
    ) -> Result<Self, SceneError> {
        let mut model = Model::open(model_path.as_deref(), &model_spec)?;
        let retargeted = match (&ik_settings.retarget.retarget_from, &ik_settings.clip) {
            (Some(_), Some(c)) => model.pose_clip(ik_settings)?.map(|i| (c.clone(), i)),
            _ => None,
        };
        let clips = model.asset.clips.len();
        Ok(Self {
            model_path,
            model_spec,
            clip_weights: (0..clips).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect(),
            current_clip: (clips > 0).then_some(0),
            playback: Playback {
                time: 0.0,
                playing: false,
                speed: 1.0,
                looping: true,
            },
            rest_pose: false,
            chains: Vec::new(),
            ik_settings: PoseSpec {
                clip: None,
                ik: Vec::new(),
                script: None,
                ..ik_settings.clone()
            },
            script: None,
            retargeted,
            morph_overrides: std::collections::BTreeMap::new(),
            model,
        })
    }

    /// Keeps the playback state, clip (by name), chains (those that still fit) and solver
    /// settings of `old` after a reload of the model.
    pub fn take_state_from(&mut self, old: &Scene) {
        self.playback = old.playback.clone();
        self.rest_pose = old.rest_pose;
        // The solver settings carry over; retargeting stays as this model was loaded.
        self.ik_settings = PoseSpec {
            retarget: std::mem::take(&mut self.ik_settings.retarget),
            ..old.ik_settings.clone()
        };
        if let Some(c) = old.current_clip.and_then(|c| old.model.asset.clips.get(c))
            && let Some(i) = self.model.asset.clips.iter().position(|n| n.name == c.name)
        {
            self.select_clip(i);
        }
        self.chains.extend(
            old.chains
                .iter()
                .filter(|c| self.model.chain(&c.ik.chain).is_ok())
                .cloned(),
        );
    }

    /// The morph targets of mesh instance `instance` (index into `Asset::instances`): the
    /// most any of its primitives has, or its default weights' count.
    #[must_use]
    pub fn morph_target_count(&self, instance: usize) -> usize {
        let asset = &self.model.asset;
        asset
            .instances
            .get(instance)
            .and_then(|i| asset.meshes.get(i.mesh))
            .map_or(0, |m| {
                m.primitives
                    .iter()
                    .map(|p| p.targets.len())
                    .max()
                    .unwrap_or(0)
                    .max(m.weights.len())
            })
    }

    /// The mesh instance the morph panel shows: the one the selected node draws, else the
    /// first with morph targets.
    #[must_use]
    pub fn morph_instance(&self, selected: Option<JointIndex>) -> Option<usize> {
        let instances = &self.model.asset.instances;
        selected
            .and_then(|j| instances.iter().position(|i| i.joint == j))
            .filter(|&i| self.morph_target_count(i) > 0)
            .or_else(|| (0..instances.len()).find(|&i| self.morph_target_count(i) > 0))
    }

    /// Makes `clip` the only one playing (weight 1, the others 0) and the timeline's clip.
    pub fn select_clip(&mut self, clip: usize) {
        if clip >= self.clip_weights.len() {
            return;
        }
        for (i, w) in self.clip_weights.iter_mut().enumerate() {
            *w = if i == clip { 1.0 } else { 0.0 };
        }
        self.current_clip = Some(clip);
    }

    /// Duration of a clip, seconds.
    #[must_use]
    pub fn clip_duration(&self, clip: usize) -> f32 {
        self.model.asset.clips.get(clip).map_or(0.0, |c| c.duration)
    }

    /// Length of the timeline, seconds: the longest clip with a weight, else the current
    /// clip's.
    #[must_use]
    pub fn duration(&self) -> f32 {
        let weighted = self
            .clip_weights
            .iter()
            .enumerate()
            .filter(|(_, w)| **w > 0.0)
            .map(|(i, _)| self.clip_duration(i))
            .fold(0.0f32, f32::max);
        if weighted > 0.0 {
            weighted
        } else {
            self.current_clip.map_or(0.0, |c| self.clip_duration(c))
        }
    }

    /// Moves the playhead by `dt` seconds of wall time when playing (times the speed),
    /// wrapping or stopping at the end.
    pub fn advance(&mut self, dt: f32) {
        if !self.playback.playing || !dt.is_finite() {
            return;
        }
        let d = self.duration();
        let scripted = self.script.is_some();
        let p = &mut self.playback;
        let t = p.time + dt * p.speed;
        p.time = if scripted && d <= 0.0 {
            t.max(0.0)
        } else if d <= 0.0 {
            0.0
        } else if p.looping {
            t.rem_euclid(d)
        } else {
            t.clamp(0.0, d)
        };
    }

    /// Adds a viewer chain with its target as given, the solver and weight of
    /// [`Self::ik_settings`].
    ///
    /// # Errors
    /// Unknown joints, or a root that is not an ancestor of the effector.
    pub fn add_chain(&mut self, ik: IkSpec) -> Result<usize, SceneError> {
        self.model.chain(&ik.chain)?;
        self.chains.push(ViewerChain {
            ik,
            solver: self.ik_settings.solver.0,
            weight: self.ik_settings.ik_weight,
            enabled: true,
        });
        Ok(self.chains.len() - 1)
    }

    /// Adds a viewer chain whose target starts at the effector's position in `frame` (so
    /// nothing moves until the target does).
    ///
    /// # Errors
    /// As [`Self::add_chain`].
    pub fn add_chain_at_effector(
        &mut self,
        chain: ChainRef,
        frame: &Frame,
    ) -> Result<usize, SceneError> {
        let effector = self.model.chain(&chain)?.effector;
        let position = frame
            .world
            .get(effector.get())
            .map_or(Vec3::ZERO, |m| m.w_axis.truncate());
        self.add_chain(IkSpec {
            chain,
            position,
            orientation: None,
        })
    }

    /// Loads a script and binds it to this model (runs its `setup`).
    ///
    /// # Errors
    /// A bad script or one whose setup fails.
    pub fn load_script(&self, path: &Path) -> Result<ScriptState, SceneError> {
        Ok(ScriptState {
            path: path.to_owned(),
            character: self.model.script_character(path)?,
        })
    }

    /// The clips with a weight at `time`, blended (one at weight 1: sampled straight).
    fn sample_clips(&self, time: f32) -> Result<Frame, SceneError> {
        let layers: Vec<Layer<'_>> = self
            .clip_weights
            .iter()
            .enumerate()
            .filter(|(_, w)| **w > 0.0)
            .map(|(i, w)| Layer::new(i, w.clamp(0.0, 1.0), time))
            .collect();
        Ok(self.model.evaluate_layers(&layers)?)
    }

    /// Evaluates the frame at the playhead.
    ///
    /// # Errors
    /// See [`Self::evaluate_at`].
    pub fn evaluate(&mut self) -> Result<Evaluated, SceneError> {
        self.evaluate_at(self.playback.time)
    }

    /// Evaluates the frame at `time`: the script (or the clips), the morph panel's weights,
    /// then the viewer's chains.
    ///
    /// # Errors
    /// A failing script, sampling, or an IK solve that refuses its input.
    pub fn evaluate_at(&mut self, time: f32) -> Result<Evaluated, SceneError> {
        let mut script_chains: Vec<ChainFrame> = Vec::new();
        let mut frame = if self.rest_pose {
            self.model.rest_frame()
        } else if let Some(s) = &mut self.script {
            let (frame, chains) = self.model.evaluate_script(&mut s.character, time)?;
            script_chains = chains;
            frame
        } else {
            self.sample_clips(time)?
        };
        for (node, weights) in &self.morph_overrides {
            if let Some(w) = frame.weights.get_mut(node.get()) {
                w.clone_from(weights);
            }
        }
        let reports = self.solve_chains(&mut frame)?;
        let chains = self.chain_states(&frame, &reports, script_chains);
        Ok(Evaluated { frame, chains })
    }

    /// Solves the enabled viewer chains on `frame`; the report of each chain that was
    /// solved, by chain.
    fn solve_chains(&self, frame: &mut Frame) -> Result<Vec<Option<SolveReport>>, SceneError> {
        let mut reports = vec![None; self.chains.len()];
        if self.rest_pose {
            return Ok(reports);
        }
        let solved: Vec<usize> = (0..self.chains.len())
            .filter(|&i| {
                let c = &self.chains[i];
                c.enabled && c.weight > 0.0 && c.ik.position.is_finite()
            })
            .collect();
        if solved.is_empty() {
            return Ok(reports);
        }
        let problems = solved
            .iter()
            .map(|&i| {
                let c = &self.chains[i];
                let settings = PoseSpec {
                    solver: SolverName(c.solver),
                    ik_weight: c.weight.clamp(0.0, 1.0),
                    ..self.ik_settings.clone()
                };
                self.model.ik_problem(&c.ik, &settings)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let out = match &self.script {
            // A script's `limit` calls hold for the viewer's chains too.
            Some(s) => puppetry_ik::solve(
                &self.model.asset.skeleton,
                s.character.constraints(),
                &mut frame.local,
                &mut frame.world,
                &problems,
                &puppetry_ik::SolveSettings::default(),
            )
            .map_err(|source| ModelError::Ik {
                file: self.model.asset.source.clone(),
                source,
            })?,
            None => self.model.solve_ik(frame, &problems)?,
        };
        for (&i, r) in solved.iter().zip(out) {
            reports[i] = Some(r);
        }
        Ok(reports)
    }

    fn chain_states(
        &self,
        frame: &Frame,
        reports: &[Option<SolveReport>],
        script_chains: Vec<ChainFrame>,
    ) -> Vec<ChainState> {
        let skel = &self.model.asset.skeleton;
        let pos = |j: JointIndex| {
            frame
                .world
                .get(j.get())
                .map_or([0.0; 3], |m: &Mat4| m.w_axis.truncate().to_array())
        };
        let mut out = Vec::with_capacity(self.chains.len() + script_chains.len());
        for (i, c) in self.chains.iter().enumerate() {
            let r = reports[i].as_ref();
            let (root, effector) = (skel.find(&c.ik.chain.root), skel.find(&c.ik.chain.effector));
            out.push(ChainState {
                name: c.ik.chain.to_string(),
                draggable: true,
                pinned: false,
                viewer_index: Some(i),
                joints: root
                    .zip(effector)
                    .and_then(|(r, e)| skel.path(r, e))
                    .unwrap_or_default(),
                target: Some(c.ik.position.to_array()),
                effector: effector.map_or([0.0; 3], pos),
                solver: c.solver.name().to_owned(),
                weight: c.weight,
                reached: r.map(|r| r.reached),
                position_error: r.map(|r| r.position_error),
                iterations: r.map(|r| r.iterations),
            });
        }
        for c in script_chains {
            let pinned = self
                .script
                .as_ref()
                .and_then(|s| s.character.target_override(&c.name))
                .is_some();
            out.push(ChainState {
                pinned,
                joints: skel.path(c.root, c.effector).unwrap_or_default(),
                effector: pos(c.effector),
                name: c.name,
                draggable: false,
                viewer_index: None,
                target: c.target.map(|t| t.to_array()),
                solver: String::from("script"),
                weight: c.weight,
                reached: c.report.as_ref().map(|r| r.reached),
                position_error: c.report.as_ref().map(|r| r.position_error),
                iterations: c.report.as_ref().map(|r| r.iterations),
            });
        }
        out
    }

    /// Pins the target of the script chain `name` to `target` (a dragged gizmo) until
    /// [`Scene::release_script_targets`]; ignored without a script or for a non-finite
    /// point.
    pub fn pin_script_target(&mut self, name: &str, target: Vec3) {
        if let Some(s) = &mut self.script {
            s.character.set_target_override(name, Some(target));
        }
    }

    /// Hands every pinned script target back to the script.
    pub fn release_script_targets(&mut self) {
        if let Some(s) = &mut self.script {
            s.character.clear_target_overrides();
        }
    }

    /// Key times of a clip (every track's), sorted, deduplicated, seconds.
    #[must_use]
    pub fn key_times(&self, clip: usize) -> Vec<f32> {
        let Some(c) = self.model.asset.clips.get(clip) else {
            return Vec::new();
        };
        let mut t: Vec<f32> = c
            .translations
            .iter()
            .flat_map(|k| k.times.iter().copied())
            .chain(c.rotations.iter().flat_map(|k| k.times.iter().copied()))
            .chain(c.scales.iter().flat_map(|k| k.times.iter().copied()))
            .chain(c.weights.iter().flat_map(|k| k.times.iter().copied()))
            .filter(|t| t.is_finite())
            .collect();
        t.sort_by(f32::total_cmp);
        t.dedup_by(|a, b| (*a - *b).abs() < 1e-5);
        t
    }

    /// Vertex count over all drawn mesh instances.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        let asset = &self.model.asset;
        asset
            .instances
            .iter()
            .filter_map(|i| asset.meshes.get(i.mesh))
            .flat_map(|m| m.primitives.iter())
            .map(|p| p.positions.len())
            .sum()
    }

    /// Files to watch for reloads: model, rig, script.
    #[must_use]
    pub fn watched_files(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self.model_path.iter().cloned().collect();
        v.extend(self.model_spec.rig.clone());
        v.extend(self.script.as_ref().map(|s| s.path.clone()));
        if self.retargeted.is_some() {
            let r = &self.ik_settings.retarget;
            v.extend(
                r.retarget_from
                    .iter()
                    .chain(&r.map)
                    .chain(&r.source_map)
                    .cloned(),
            );
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MORPH_CUBE: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models/AnimatedMorphCube/AnimatedMorphCube.glb"
    );

    #[test]
    fn morph_panel_weights_replace_the_clips_until_removed() {
        let path = PathBuf::from(MORPH_CUBE);
        let mut scene =
            Scene::load(Some(path), ModelSpec::default(), &PoseSpec::default()).expect("load");
        let ii = scene.morph_instance(None).expect("a mesh with targets");
        assert_eq!(scene.morph_target_count(ii), 2);
        let node = scene.model.asset.instances[ii].joint;
        // Selecting the mesh's own node picks it too; a node without a mesh falls back to it.
        assert_eq!(scene.morph_instance(Some(node)), Some(ii));
        scene.playback.time = 0.5;
        let clip = scene.evaluate().expect("frame").frame.weights[node.get()].clone();
        scene.morph_overrides.insert(node, vec![0.25, 0.75]);
        let pinned = scene.evaluate().expect("frame").frame;
        assert_eq!(pinned.weights[node.get()], [0.25, 0.75]);
        // What the renderer gets for that instance.
        let morph = puppetry_session::morph_weights(&scene.model, &pinned);
        assert_eq!(morph[ii], [0.25, 0.75]);
        scene.morph_overrides.remove(&node);
        let back = scene.evaluate().expect("frame").frame;
        assert_eq!(back.weights[node.get()], clip);
        assert_ne!(clip, [0.25, 0.75]);
    }
}
