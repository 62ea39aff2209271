//! What the viewer shows, on the CPU: the loaded model, its clips with their weights and
//! the playhead, the viewer's own IK chains, an optional script, and the evaluation of one
//! frame.
//!
//! ```text
//!  ModelSource ──load──▶ Scene { asset, animations, joint kinds, clip layers, chains, script }
//!  Scene::evaluate():
//!     script?  ── ScriptedCharacter::evaluate(t) ─────────────────┐
//!     else     ── sample each clip with weight > 0 at t ─▶ blend ─┤ local pose
//!                                                                 ▼
//!              local→model ─▶ viewer IK chains (ik::solve) ─▶ Frame { local, world, … }
//! ```
//! The frame order is the lead's `src/model.rs` (sample → local→model → IK) so a frame at
//! the same clip and time is the pose `puppetry pose` and `puppetry render` compute.

use glam::{Mat4, Vec3};
use puppetry_anim::{Animation, BlendLayer, BlendingJob, DEFAULT_THRESHOLD, SamplingContext, Wrap};
use puppetry_gltf::{Asset, ImportOptions};
use puppetry_ik::{Chain, IkProblem, SolveSettings, Solver, Target};
use puppetry_rig::{JointIndex, JointKind, RigFile, Transform, local_to_model};
use puppetry_script::{ChainFrame, Script, ScriptedCharacter};
use std::path::{Path, PathBuf};
use std::time::SystemTime;
use thiserror::Error;

/// Why a model, rig or script could not be loaded, or a frame not evaluated.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The glTF file is bad.
    #[error(transparent)]
    Import(#[from] puppetry_gltf::ImportError),
    /// The rig file is bad or names joints the model lacks.
    #[error(transparent)]
    Rig(#[from] puppetry_rig::RigFileError),
    /// A clip that cannot be prepared for sampling.
    #[error("{file}: clip {clip}: {source}")]
    Animation {
        /// The model file.
        file: PathBuf,
        /// Clip index.
        clip: usize,
        /// What is wrong.
        source: puppetry_anim::AnimationError,
    },
    /// A clip name or index the model does not have.
    #[error("{file}: no clip {wanted}; the model has {available}")]
    NoSuchClip {
        /// The model file.
        file: PathBuf,
        /// What was asked for.
        wanted: String,
        /// The clips there are.
        available: String,
    },
    /// An IK chain that does not fit the skeleton.
    #[error("IK chain {spec}: {source}")]
    Chain {
        /// The chain as written (`ROOT..EFFECTOR`).
        spec: String,
        /// What is wrong.
        source: puppetry_ik::ChainError,
    },
    /// A chain spec that is not `ROOT..EFFECTOR`.
    #[error("IK chain {0:?}: expected ROOT..EFFECTOR (two joint names)")]
    ChainSpec(String),
    /// The script is bad or failed.
    #[error(transparent)]
    Script(#[from] puppetry_script::ScriptError),
    /// Sampling or blending failed.
    #[error("{file}: {message}")]
    Evaluate {
        /// The model file.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Where the model comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelSource {
    /// A `.glb` / `.gltf` file.
    File(PathBuf),
    /// The built-in demo character (`puppetry_assets::DEMO_GLB`, with its rig file).
    Demo,
}

impl ModelSource {
    /// The file, if any.
    #[must_use]
    pub fn path(&self) -> Option<&Path> {
        match self {
            Self::File(p) => Some(p),
            Self::Demo => None,
        }
    }

    /// A name for titles and errors.
    #[must_use]
    pub fn display_name(&self) -> String {
        match self {
            Self::File(p) => p.display().to_string(),
            Self::Demo => "built-in demo".to_owned(),
        }
    }
}

/// One clip's blend layer in the viewer.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipLayer {
    /// Blend weight, `[0, 1]`; clips at 0 are not sampled.
    pub weight: f32,
}

/// An IK chain the viewer owns (added in the UI, from `--chain`, or by replay), with a
/// target the user drags.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewerChain {
    /// The chain (name `ROOT..EFFECTOR`).
    pub chain: Chain,
    /// World-space target, metres.
    pub target: Vec3,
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

/// One evaluated frame.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// Joint-local transforms (parent space, metres), by skeleton joint.
    pub local: Vec<Transform>,
    /// World (model-space) matrices, by skeleton joint, metres.
    pub world: Vec<Mat4>,
    /// Morph weights per mesh instance (index into `Asset::instances`); an empty list
    /// means the mesh's defaults.
    pub morph: Vec<Vec<f32>>,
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
#[derive(Debug)]
pub struct Scene {
    /// Where the model came from.
    pub source: ModelSource,
    /// The rig file, if one was given (the demo uses its built-in one).
    pub rig_path: Option<PathBuf>,
    /// The imported model.
    pub asset: Asset,
    /// Runtime form of each clip.
    pub animations: Vec<Animation>,
    /// Joint kind per skeleton joint (rig file, else `Free`).
    pub constraints: Vec<JointKind>,
    /// One layer per clip.
    pub layers: Vec<ClipLayer>,
    /// The clip the timeline shows.
    pub current_clip: Option<usize>,
    /// Playhead, seconds.
    pub time: f32,
    /// Playing (else paused).
    pub playing: bool,
    /// Playback speed multiplier.
    pub speed: f32,
    /// Wrap at the end of the clip (else stop there).
    pub looping: bool,
    /// Show the rest pose instead of the animation.
    pub rest_pose: bool,
    /// The viewer's chains.
    pub chains: Vec<ViewerChain>,
    /// The script, if any.
    pub script: Option<ScriptState>,
    contexts: Vec<SamplingContext>,
    scratch: Vec<Vec<Transform>>,
}

/// Modification time of a file, for reload polling (`None` when it cannot be read).
#[must_use]
pub fn mtime(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

fn import(source: &ModelSource) -> Result<Asset, SceneError> {
    Ok(match source {
        ModelSource::File(p) => puppetry_gltf::import(p, &ImportOptions::default())?,
        ModelSource::Demo => puppetry_gltf::import_slice(
            puppetry_assets::DEMO_GLB,
            None,
            Path::new("demo.glb"),
            &ImportOptions::default(),
        )?,
    })
}

impl Scene {
    /// Loads a model and optionally a rig file (the demo gets its own rig file when none is
    /// given). Clip 0, if any, plays at weight 1; time 0, paused.
    ///
    /// # Errors
    /// A bad model or rig file.
    pub fn load(source: ModelSource, rig_path: Option<PathBuf>) -> Result<Self, SceneError> {
        let asset = import(&source)?;
        let constraints = match (&rig_path, &source) {
            (Some(p), _) => RigFile::load(p)?.resolve(&asset.skeleton)?,
            (None, ModelSource::Demo) => {
                RigFile::parse(puppetry_assets::DEMO_RIG, Path::new("demo.rig.toml"))?
                    .resolve(&asset.skeleton)?
            }
            (None, ModelSource::File(_)) => vec![JointKind::Free; asset.skeleton.len()],
        };
        let animations = asset
            .clips
            .iter()
            .enumerate()
            .map(|(i, c)| {
                Animation::new(c, asset.skeleton.len()).map_err(|source| SceneError::Animation {
                    file: asset.source.clone(),
                    clip: i,
                    source,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let contexts = animations
            .iter()
            .map(SamplingContext::for_animation)
            .collect();
        let layers = (0..animations.len())
            .map(|i| ClipLayer {
                weight: if i == 0 { 1.0 } else { 0.0 },
            })
            .collect();
        Ok(Self {
            source,
            rig_path,
            current_clip: if animations.is_empty() { None } else { Some(0) },
            animations,
            constraints,
            layers,
            time: 0.0,
            playing: false,
            speed: 1.0,
            looping: true,
            rest_pose: false,
            chains: Vec::new(),
            script: None,
            contexts,
            scratch: Vec::new(),
            asset,
        })
    }

    /// Keeps the playback state, chains (those that still fit) and script path of `old`
    /// after a reload of the model.
    pub fn take_state_from(&mut self, old: &Scene) {
        self.time = old.time;
        self.playing = old.playing;
        self.speed = old.speed;
        self.looping = old.looping;
        self.rest_pose = old.rest_pose;
        if let Some(c) = old.current_clip.and_then(|c| old.asset.clips.get(c))
            && let Some(i) = self.asset.clips.iter().position(|n| n.name == c.name)
        {
            self.select_clip(i);
        }
        for ch in &old.chains {
            let root = old.asset.skeleton.name(ch.chain.root);
            let eff = old.asset.skeleton.name(ch.chain.effector);
            if let Ok(chain) = Chain::from_names(&self.asset.skeleton, root, eff) {
                self.chains.push(ViewerChain {
                    chain,
                    ..ch.clone()
                });
            }
        }
    }

    /// Finds a clip by index or exact name.
    ///
    /// # Errors
    /// No such clip.
    pub fn clip_index(&self, clip: &str) -> Result<usize, SceneError> {
        let clips = &self.asset.clips;
        let found = match clip.parse::<usize>() {
            Ok(i) if i < clips.len() => Some(i),
            Ok(_) => None,
            Err(_) => clips.iter().position(|c| c.name == clip),
        };
        found.ok_or_else(|| SceneError::NoSuchClip {
            file: self.asset.source.clone(),
            wanted: clip.to_owned(),
            available: if clips.is_empty() {
                "no clips".into()
            } else {
                clips
                    .iter()
                    .enumerate()
                    .map(|(i, c)| format!("{i} {:?}", c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
    }

    /// Makes `clip` the only one playing (weight 1, the others 0) and the timeline's clip.
    pub fn select_clip(&mut self, clip: usize) {
        if clip >= self.layers.len() {
            return;
        }
        for (i, l) in self.layers.iter_mut().enumerate() {
            l.weight = if i == clip { 1.0 } else { 0.0 };
        }
        self.current_clip = Some(clip);
    }

    /// Length of the timeline, seconds: the longest clip with a weight, else the current
    /// clip's.
    #[must_use]
    pub fn duration(&self) -> f32 {
        let weighted = self
            .layers
            .iter()
            .zip(&self.animations)
            .filter(|(l, _)| l.weight > 0.0)
            .map(|(_, a)| a.duration())
            .fold(0.0f32, f32::max);
        if weighted > 0.0 {
            weighted
        } else {
            self.current_clip
                .map_or(0.0, |c| self.animations[c].duration())
        }
    }

    /// Moves the playhead by `dt` seconds of wall time when playing (times the speed),
    /// wrapping or stopping at the end.
    pub fn advance(&mut self, dt: f32) {
        if !self.playing || !dt.is_finite() {
            return;
        }
        let d = self.duration();
        let t = self.time + dt * self.speed;
        self.time = if self.script.is_some() && d <= 0.0 {
            t.max(0.0)
        } else if d <= 0.0 {
            0.0
        } else if self.looping {
            t.rem_euclid(d)
        } else {
            t.clamp(0.0, d)
        };
    }

    /// Adds a viewer chain from `root` to `effector`, its target at the effector's current
    /// position in `frame` (so nothing moves until the target does).
    ///
    /// # Errors
    /// Unknown joints, or a root that is not an ancestor of the effector.
    pub fn add_chain(
        &mut self,
        root: &str,
        effector: &str,
        solver: Solver,
        frame: &Frame,
    ) -> Result<usize, SceneError> {
        let chain = Chain::from_names(&self.asset.skeleton, root, effector).map_err(|source| {
            SceneError::Chain {
                spec: format!("{root}..{effector}"),
                source,
            }
        })?;
        let target = frame
            .world
            .get(chain.effector.get())
            .map_or(Vec3::ZERO, |m| m.w_axis.truncate());
        self.chains.push(ViewerChain {
            chain,
            target,
            solver,
            weight: 1.0,
            enabled: true,
        });
        Ok(self.chains.len() - 1)
    }

    /// [`Self::add_chain`] from `ROOT..EFFECTOR`.
    ///
    /// # Errors
    /// A malformed spec or the errors of [`Self::add_chain`].
    pub fn add_chain_spec(
        &mut self,
        spec: &str,
        solver: Solver,
        frame: &Frame,
    ) -> Result<usize, SceneError> {
        let (root, effector) = spec
            .split_once("..")
            .filter(|(a, b)| !a.is_empty() && !b.is_empty())
            .ok_or_else(|| SceneError::ChainSpec(spec.to_owned()))?;
        self.add_chain(root, effector, solver, frame)
    }

    /// Loads a script and binds it to this model (runs its `setup`).
    ///
    /// # Errors
    /// A bad script or one whose setup fails.
    pub fn load_script(&self, path: &Path) -> Result<ScriptState, SceneError> {
        let script = Script::from_file(path)?;
        let character = ScriptedCharacter::new(
            &self.asset.skeleton,
            &self.asset.clips,
            &self.constraints,
            script,
        )?;
        Ok(ScriptState {
            path: path.to_owned(),
            character,
        })
    }

    /// Morph weights per instance from weights per joint.
    fn morph_of(&self, per_joint: &[Vec<f32>]) -> Vec<Vec<f32>> {
        self.asset
            .instances
            .iter()
            .map(|i| per_joint.get(i.joint.get()).cloned().unwrap_or_default())
            .collect()
    }

    /// The rest pose (local, world, default morph weights), without chains.
    #[must_use]
    pub fn rest_frame(&self) -> Frame {
        let skel = &self.asset.skeleton;
        let local = skel.rest_pose().to_vec();
        let mut world = vec![Mat4::IDENTITY; skel.len()];
        local_to_model(skel, &local, &mut world);
        Frame {
            local,
            world,
            morph: vec![Vec::new(); self.asset.instances.len()],
            chains: Vec::new(),
        }
    }

    /// Samples the clips at `time` (no looping), blending when more than one has a
    /// weight, into a frame without IK.
    ///
    /// # Errors
    /// Sampling or blending failed.
    pub fn sample_clips(&mut self, time: f32) -> Result<Frame, SceneError> {
        let mut frame = self.rest_frame();
        let skel = &self.asset.skeleton;
        let n = skel.len();
        let err = |message: String| SceneError::Evaluate {
            file: self.asset.source.clone(),
            message,
        };
        let active: Vec<usize> = (0..self.layers.len())
            .filter(|&i| self.layers[i].weight > 0.0)
            .collect();
        let mut per_joint = vec![Vec::new(); n];
        if active.len() == 1 && (self.layers[active[0]].weight - 1.0).abs() < 1e-6 {
            // One clip at full weight: sampled straight into the rest pose, exactly as
            // `puppetry pose` / `render` do.
            let c = active[0];
            self.animations[c]
                .sample_with_weights(
                    &mut self.contexts[c],
                    time,
                    Wrap::Clamp,
                    &mut frame.local,
                    &mut per_joint,
                )
                .map_err(|e| err(format!("sampling clip {c}: {e}")))?;
        } else if !active.is_empty() {
            self.scratch.resize(active.len(), Vec::new());
            let mut best = (0.0f32, 0usize);
            for (k, &c) in active.iter().enumerate() {
                let pose = &mut self.scratch[k];
                pose.clear();
                pose.extend_from_slice(skel.rest_pose());
                let mut w = vec![Vec::new(); n];
                self.animations[c]
                    .sample_with_weights(&mut self.contexts[c], time, Wrap::Clamp, pose, &mut w)
                    .map_err(|e| err(format!("sampling clip {c}: {e}")))?;
                if self.layers[c].weight > best.0 {
                    best = (self.layers[c].weight, c);
                    per_joint = w;
                }
            }
            let layers: Vec<BlendLayer<'_>> = active
                .iter()
                .enumerate()
                .map(|(k, &c)| BlendLayer {
                    pose: &self.scratch[k],
                    weight: self.layers[c].weight.clamp(0.0, 1.0),
                    joint_weights: None,
                })
                .collect();
            BlendingJob {
                rest: skel.rest_pose(),
                layers: &layers,
                additive: &[],
                threshold: DEFAULT_THRESHOLD,
                output: &mut frame.local,
            }
            .run()
            .map_err(|e| err(format!("blending: {e}")))?;
        }
        local_to_model(skel, &frame.local, &mut frame.world);
        frame.morph = self.morph_of(&per_joint);
        Ok(frame)
    }

    /// Evaluates the frame at the playhead: the script (or the clips), then the viewer's
    /// chains.
    ///
    /// # Errors
    /// A failing script, sampling, or an IK solve that refuses its input.
    pub fn evaluate(&mut self) -> Result<Frame, SceneError> {
        let time = self.time;
        let mut frame;
        let mut script_chains: Vec<ChainFrame> = Vec::new();
        if self.rest_pose {
            frame = self.rest_frame();
        } else if let Some(s) = &mut self.script {
            let ev = s.character.evaluate(time)?;
            frame = Frame {
                local: ev.local,
                world: ev.world,
                morph: Vec::new(),
                chains: Vec::new(),
            };
            frame.morph = self.morph_of(&ev.weights);
            script_chains = ev.chains;
        } else {
            frame = self.sample_clips(time)?;
        }
        let problems: Vec<(usize, IkProblem)> = self
            .chains
            .iter()
            .enumerate()
            .filter(|(_, c)| c.enabled && c.weight > 0.0 && c.target.is_finite())
            .map(|(i, c)| {
                (
                    i,
                    IkProblem::new(c.chain.clone(), Target::position(c.target), c.solver)
                        .with_weight(c.weight.clamp(0.0, 1.0)),
                )
            })
            .collect();
        let mut reports = vec![None; self.chains.len()];
        if !problems.is_empty() && !self.rest_pose {
            let list: Vec<IkProblem> = problems.iter().map(|(_, p)| p.clone()).collect();
            let constraints = match &self.script {
                Some(s) => s.character.constraints(),
                None => &self.constraints,
            };
            let out = puppetry_ik::solve(
                &self.asset.skeleton,
                constraints,
                &mut frame.local,
                &mut frame.world,
                &list,
                &SolveSettings::default(),
            )
            .map_err(|e| SceneError::Evaluate {
                file: self.asset.source.clone(),
                message: format!("IK: {e}"),
            })?;
            for ((i, _), r) in problems.iter().zip(out) {
                reports[*i] = Some(r);
            }
        }
        let skel = &self.asset.skeleton;
        let pos = |world: &[Mat4], j: JointIndex| {
            world
                .get(j.get())
                .map_or([0.0; 3], |m| m.w_axis.truncate().to_array())
        };
        for (i, c) in self.chains.iter().enumerate() {
            let r = reports[i].as_ref();
            frame.chains.push(ChainState {
                name: c.chain.name.clone(),
                draggable: true,
                pinned: false,
                viewer_index: Some(i),
                joints: skel
                    .path(c.chain.root, c.chain.effector)
                    .unwrap_or_default(),
                target: Some(c.target.to_array()),
                effector: pos(&frame.world, c.chain.effector),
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
            frame.chains.push(ChainState {
                pinned,
                joints: skel.path(c.root, c.effector).unwrap_or_default(),
                effector: pos(&frame.world, c.effector),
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
        Ok(frame)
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
        let Some(c) = self.asset.clips.get(clip) else {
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
        self.asset
            .instances
            .iter()
            .filter_map(|i| self.asset.meshes.get(i.mesh))
            .flat_map(|m| m.primitives.iter())
            .map(|p| p.positions.len())
            .sum()
    }

    /// Files to watch for reloads: model, rig, script.
    #[must_use]
    pub fn watched_files(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self
            .source
            .path()
            .map(Path::to_path_buf)
            .into_iter()
            .collect();
        v.extend(self.rig_path.clone());
        v.extend(self.script.as_ref().map(|s| s.path.clone()));
        v
    }
}
