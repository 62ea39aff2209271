//! The viewer without its window: the [`Scene`] (model, clips, playback, chains, script),
//! what was last [`Shown`] (the evaluated frame, its bounds, the picture settings, the
//! selection), the 3-D view ([`View3d`]), the panels' own inputs, messages, watched files,
//! and the [`Command`]s the panels and the view ask for.
//!
//! ```text
//!  ViewerOptions ─▶ Viewer::new ─▶ Scene::load + chains + script ─▶ evaluate ─▶ Shown
//!  each frame: Viewer::ui (panels::*, View3d::ui: edits + Commands) ─▶ Viewer::apply
//!              Viewer::step(dt): advance, evaluate ─▶ Shown
//!              Viewer::encode_view ─▶ Renderer::encode (settings: session::frame_settings)
//! ```

pub mod scene;

pub use scene::{ChainState, Evaluated, Playback, Scene, SceneError, ViewerChain};

use crate::ViewerOptions;
use crate::panels::{self, PanelState};
use crate::view::View3d;
use glam::Vec3;
use puppetry_render::{
    Aabb, Camera, CameraPreset, Gpu, GpuModel, IkChainOverlay, OffscreenTarget, Pose, RenderError,
    Renderer, wgpu,
};
use puppetry_rig::JointIndex;
use puppetry_session::spec::{Preset, Size};
use puppetry_session::{ChainRef, ModelSpec, RenderSpec, bound_times, frame_bounds};
use scene::{display_name, mtime};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// What the panels and the 3-D view ask the viewer to do (after the UI ran).
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// A file typed, dropped or chosen: a script, a rig file or a model.
    Open(PathBuf),
    /// Ask for a file with the desktop's file dialog.
    Browse,
    /// Open the built-in demo.
    OpenDemo,
    /// Load the model (and rig) again.
    Reload,
    /// Save a screenshot of the 3-D view.
    Screenshot,
    /// Make a clip the only one playing.
    SelectClip(usize),
    /// Add a viewer chain, its target at the effector.
    AddChain(ChainRef),
    /// Hand every pinned script target back to the script.
    ReleaseScriptTargets,
    /// Frame the animated bounds from a preset.
    Preset(CameraPreset),
    /// Frame the current pose along the current view direction.
    FrameModel,
    /// Show an error.
    Error(String),
}

/// Something the frame loop does after the UI ran (it holds the GPU).
pub enum Action {
    /// Save a screenshot of the 3-D view here.
    Screenshot(PathBuf),
}

/// What the viewer last showed.
pub struct Shown {
    /// The frame at the playhead and its chains.
    pub eval: Evaluated,
    /// The chains of the first frame (for the report).
    pub first_chains: Vec<ChainState>,
    /// Animated bounds (camera framing, floor, shadow).
    pub bounds: Aabb,
    /// Size (the 3-D view's, pixels), camera preset, overlay, background, floor,
    /// multisampling: as `puppetry render` takes them. The overlay and floor are edited in
    /// the panels; the size follows the view.
    pub settings: RenderSpec,
    /// Rig DOF axes (session's `dof_axes`).
    pub dof_axes: Vec<(JointIndex, Vec3)>,
    /// The chains as the renderer's overlay draws them.
    pub chain_overlays: Vec<IkChainOverlay>,
    /// The selected joint (also the joint the weights shading view shows).
    pub selected: Option<JointIndex>,
}

impl Shown {
    fn set_eval(&mut self, eval: Evaluated) {
        self.chain_overlays = eval
            .chains
            .iter()
            .filter_map(|c| {
                Some(IkChainOverlay {
                    joints: c.joints.clone(),
                    target: Vec3::from_array(c.target?),
                })
            })
            .collect();
        self.eval = eval;
    }
}

/// The last few messages, newest last; `true` marks an error.
#[derive(Default)]
pub struct Messages(VecDeque<(bool, String)>);

impl Messages {
    fn push(&mut self, error: bool, m: String) {
        if error {
            log::warn!("{m}");
        } else {
            log::info!("{m}");
        }
        self.0.push_back((error, m));
        while self.0.len() > 6 {
            self.0.pop_front();
        }
    }

    /// The newest.
    #[must_use]
    pub fn last(&self) -> Option<&(bool, String)> {
        self.0.back()
    }

    /// Oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &(bool, String)> {
        self.0.iter()
    }
}

/// The viewer's state and its UI.
pub struct Viewer {
    /// The model and what is done with it.
    pub scene: Scene,
    /// What was last shown.
    pub shown: Shown,
    /// The 3-D view: camera controller and gizmo drags.
    pub view: View3d,
    /// The panels' own inputs.
    pub panels: PanelState,
    /// Messages for the top bar and the report.
    pub log: Messages,
    pub(crate) last_error: Option<String>,
    watched: Vec<(PathBuf, Option<SystemTime>)>,
    actions: Vec<Action>,
    reupload: bool,
    /// The material variant the model's asset holds now (`shown.settings.variant` once
    /// [`Viewer::take_reupload`] has applied it).
    applied_variant: Option<String>,
    /// The environment the renderer lights with (`shown.settings.environment` once
    /// [`Viewer::encode_view`] has filtered it); `None` until the renderer has one.
    applied_environment: Option<puppetry_session::spec::EnvironmentArg>,
    shots: u32,
    screenshots: Vec<PathBuf>,
}

impl Viewer {
    /// Loads what `options` ask for: the model, its clip, script and chains (`--ik` with
    /// their targets, `--chain` with a target at the effector), and frames the camera as
    /// `puppetry render` does.
    ///
    /// # Errors
    /// A bad model, rig, clip, chain or script.
    pub fn new(options: &ViewerOptions) -> Result<Self, SceneError> {
        let pose = &options.pose;
        let mut scene = Scene::load(options.model.clone(), options.model_spec.clone(), pose)?;
        if let Some(c) = &pose.clip {
            let i = match &scene.retargeted {
                Some((_, i)) => *i,
                None => scene.model.clip_index(c)?,
            };
            scene.select_clip(i);
        }
        scene.playback.time = if options.time.is_finite() {
            options.time.max(0.0)
        } else {
            0.0
        };
        scene.playback.playing = !options.paused;
        if let Some(p) = &pose.script {
            scene.script = Some(scene.load_script(p)?);
        }
        for ik in &pose.ik {
            scene.add_chain(ik.clone())?;
        }
        let first = scene.evaluate()?;
        for chain in &options.chains {
            scene.add_chain_at_effector(chain.clone(), &first.frame)?;
        }
        let eval = scene.evaluate()?;
        // `--shading weights=JOINT` selects that joint: the weights view shows the
        // selection, so picking another joint (tree or view) switches the heat map.
        let weight_joint = scene.model.shading_joint(&options.render.shading)?;
        let settings = options.render.clone();
        // `--variant`: an unknown name is an error here, as in `puppetry render`.
        scene.model.apply_variant(settings.variant.as_deref())?;
        let size = settings.size;
        let mut v = Self {
            panels: PanelState::new(options.model.as_deref(), pose.solver.0),
            shown: Shown {
                first_chains: eval.chains.clone(),
                eval: Evaluated::default(),
                bounds: Aabb::EMPTY.or_unit(),
                settings,
                dof_axes: puppetry_session::dof_axes(&scene.model.constraints),
                chain_overlays: Vec::new(),
                selected: weight_joint,
            },
            scene,
            view: View3d::new(size),
            log: Messages::default(),
            last_error: None,
            watched: Vec::new(),
            actions: Vec::new(),
            reupload: false,
            applied_variant: None,
            applied_environment: None,
            shots: 0,
            screenshots: Vec::new(),
        };
        v.applied_variant = v.shown.settings.variant.clone();
        if let puppetry_session::spec::EnvironmentArg::File(_) = &options.render.environment {
            v.panels
                .environments
                .push(options.render.environment.clone());
        }
        v.shown.set_eval(eval);
        v.update_bounds();
        v.view.camera = v.shown.settings.camera_for(v.shown.bounds);
        v.rewatch();
        Ok(v)
    }

    /// Shows a message.
    pub fn message(&mut self, m: String) {
        self.log.push(false, m);
    }

    /// Shows an error.
    pub fn error(&mut self, m: String) {
        self.log.push(true, m);
    }

    /// Something is animating or being dragged: keep drawing.
    pub fn busy(&self) -> bool {
        self.scene.playback.playing || self.view.dragging()
    }

    /// The frame loop's work from this frame's UI.
    pub fn take_actions(&mut self) -> Vec<Action> {
        std::mem::take(&mut self.actions)
    }

    /// True once after the model changed (the GPU model must be uploaded again): a reload,
    /// or another material variant chosen in the panel (applied here).
    pub fn take_reupload(&mut self) -> bool {
        let variant_changed = self.sync_variant();
        std::mem::take(&mut self.reupload) || variant_changed
    }

    /// Applies `shown.settings.variant` to the model when it changed; an unknown name
    /// (a reloaded model without it) is shown as an error and the file's materials stay.
    fn sync_variant(&mut self) -> bool {
        if self.applied_variant == self.shown.settings.variant {
            return false;
        }
        let wanted = self.shown.settings.variant.clone();
        match self.scene.model.apply_variant(wanted.as_deref()) {
            Ok(()) => {
                self.applied_variant = wanted;
                true
            }
            Err(e) => {
                self.error(e.to_string());
                self.shown.settings.variant = None;
                self.scene.model.asset.apply_variant(None);
                self.applied_variant = None;
                true
            }
        }
    }

    /// The 3-D view's size in pixels at this scale (the picture settings follow it).
    pub fn view_pixels(&mut self, pixels_per_point: f32) -> (u32, u32) {
        let (w, h) = self.view.pixels(pixels_per_point);
        if let Some(size) = Size::new(w, h) {
            self.shown.settings.size = size;
        }
        (w, h)
    }

    /// Where a replay `move` goes, in window points.
    pub fn replay_point(&self, xy: Option<(f32, f32)>, at: Option<&str>) -> Option<egui::Pos2> {
        self.view.replay_point(&self.scene, &self.shown, xy, at)
    }

    /// The animated bounds as `puppetry render` takes them (session's `bound_times`
    /// around the playhead: the current clip, or the script), of the frames the viewer
    /// evaluates; frames that fail are left out.
    fn update_bounds(&mut self) {
        let s = &mut self.scene;
        let clip = s.current_clip.filter(|_| !s.rest_pose);
        let times = bound_times(
            &[s.playback.time],
            s.script.is_some() && !s.rest_pose,
            clip.map(|c| s.clip_duration(c)),
        );
        let mut b = Aabb::EMPTY;
        for t in times {
            if let Ok(e) = s.evaluate_at(t)
                && let Ok(fb) = frame_bounds(&s.model, &e.frame, s.ik_settings.skinning.0)
            {
                b = b.union(fb);
            }
        }
        self.shown.bounds = b.or_unit();
    }

    /// Advances the playhead and evaluates the frame; errors are shown and the last good
    /// frame kept.
    pub fn step(&mut self, dt: f32) {
        self.scene.advance(dt);
        match self.scene.evaluate() {
            Ok(e) => {
                self.shown.set_eval(e);
                self.last_error = None;
            }
            Err(e) => {
                let m = e.to_string();
                if self.last_error.as_deref() != Some(m.as_str()) {
                    self.error(m.clone());
                    self.last_error = Some(m);
                }
            }
        }
        self.panels.frame_time(dt);
    }

    /// The camera for a picture of `size`: re-framed from the settings while the user has
    /// not moved it, else as the user left it.
    fn camera_for(&self, size: Size) -> Camera {
        if !self.view.auto {
            return self.view.camera;
        }
        RenderSpec {
            size,
            ..self.shown.settings.clone()
        }
        .camera_for(self.shown.bounds)
    }

    /// Records the 3-D view into `target` (`width × height`).
    pub fn encode_view(
        &mut self,
        renderer: &mut Renderer,
        model: &mut GpuModel,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> Result<(), RenderError> {
        if self.view.auto {
            self.view.camera = self.shown.settings.camera_for(self.shown.bounds);
        }
        self.apply_environment(renderer);
        let shown = &self.shown;
        let morph = puppetry_session::morph_weights(&self.scene.model, &shown.eval.frame);
        let pose = Pose {
            joint_world: &shown.eval.frame.world,
            morph_weights: &morph,
        };
        model.set_skinning(self.scene.ik_settings.skinning.0);
        puppetry_session::picture::set_frame_properties(
            model,
            &self.scene.model,
            &shown.eval.frame,
        )
        .map_err(RenderError::from)?;
        let mut settings = puppetry_session::frame_settings(
            &shown.settings,
            self.view.camera,
            shown.bounds,
            &shown.chain_overlays,
            &shown.dof_axes,
        );
        settings.weight_joint = shown.selected;
        renderer.encode(encoder, model, &pose, &settings, target, width, height)
    }

    /// Records that the renderer lights with `environment` already (the app filters
    /// `--environment`'s map, read before the window opened, when it makes the renderer).
    pub fn environment_applied(&mut self, environment: puppetry_session::spec::EnvironmentArg) {
        self.applied_environment = Some(environment);
    }

    /// Gives the renderer the environment the picture panel asks for when it is not the one
    /// it has (the first frame: the one `--environment` named). A file that cannot be read
    /// any more is an error message, and the choice goes back to what is lit.
    pub fn apply_environment(&mut self, renderer: &mut Renderer) {
        let wanted = self.shown.settings.environment.clone();
        if self.applied_environment.as_ref() == Some(&wanted) {
            return;
        }
        match wanted.image() {
            Ok(image) => {
                renderer.set_environment(image.as_ref());
                if self.applied_environment.is_some() {
                    self.message(format!("environment: {wanted}"));
                }
                self.applied_environment = Some(wanted);
            }
            Err(e) => {
                self.error(format!("environment {wanted}: {e}"));
                match self.applied_environment.clone() {
                    Some(back) => self.shown.settings.environment = back,
                    None => {
                        renderer.set_environment(None);
                        self.shown.settings.environment =
                            puppetry_session::spec::EnvironmentArg::None;
                        self.applied_environment = Some(self.shown.settings.environment.clone());
                    }
                }
            }
        }
    }

    /// Renders the 3-D view at `size` with the current pose, camera and settings into a
    /// PNG: the renderer's offscreen target and readback, and the one PNG writer, as
    /// `puppetry render`.
    pub fn screenshot(
        &mut self,
        renderer: &mut Renderer,
        model: &mut GpuModel,
        gpu: &Gpu,
        path: &Path,
        size: Size,
    ) -> Result<(), crate::ViewerError> {
        let camera = self.camera_for(size);
        self.apply_environment(renderer);
        let target = OffscreenTarget::new(&gpu.device, size.width, size.height)
            .map_err(RenderError::from)?;
        let shown = &self.shown;
        let morph = puppetry_session::morph_weights(&self.scene.model, &shown.eval.frame);
        let pose = Pose {
            joint_world: &shown.eval.frame.world,
            morph_weights: &morph,
        };
        model.set_skinning(self.scene.ik_settings.skinning.0);
        puppetry_session::picture::set_frame_properties(
            model,
            &self.scene.model,
            &shown.eval.frame,
        )
        .map_err(RenderError::from)?;
        let mut settings = puppetry_session::frame_settings(
            &shown.settings,
            camera,
            shown.bounds,
            &shown.chain_overlays,
            &shown.dof_axes,
        );
        settings.weight_joint = shown.selected;
        let image = renderer.render(model, &pose, &settings, &target)?;
        puppetry_render::write_png(path, &image, &gpu.info, &[])?;
        self.screenshots.push(path.to_owned());
        Ok(())
    }

    /// Polls the watched files; reloads what changed. Returns true when the model was
    /// reloaded (the GPU model must be uploaded again).
    pub fn poll_files(&mut self) -> bool {
        let mut changed = Vec::new();
        for (p, t) in &mut self.watched {
            let now = mtime(p);
            if now != *t {
                *t = now;
                changed.push(p.clone());
            }
        }
        if changed.is_empty() {
            return false;
        }
        let script_path = self.scene.script.as_ref().map(|s| s.path.clone());
        let model_changed = changed.iter().any(|p| {
            Some(p) == self.scene.model_path.as_ref()
                || Some(p) == self.scene.model_spec.rig.as_ref()
        });
        if model_changed {
            return self.open_model(self.scene.model_path.clone(), self.scene.model_spec.clone());
        }
        if let Some(sp) = script_path
            && changed.contains(&sp)
        {
            self.open_script(&sp);
        }
        false
    }

    fn rewatch(&mut self) {
        self.watched = self
            .scene
            .watched_files()
            .into_iter()
            .map(|p| (p.clone(), mtime(&p)))
            .collect();
    }

    /// Loads a model (`None`: the demo) with its scene and rig, keeping the playback
    /// state, chains and script; on failure shows the error and keeps the current model.
    /// A reload of the same model retargets `--retarget-from`'s clip again; another model
    /// plays its own clips. Returns true on success.
    pub fn open_model(&mut self, path: Option<PathBuf>, spec: ModelSpec) -> bool {
        let name = display_name(path.as_deref());
        let mut settings = self.scene.ik_settings.clone();
        if path == self.scene.model_path {
            settings.clip = self.scene.retargeted.as_ref().map(|(c, _)| c.clone());
        } else if settings.retarget.retarget_from.take().is_some() {
            settings.retarget = puppetry_session::spec::RetargetSpec::default();
            self.message(format!(
                "{name}: plays its own clips (--retarget-from applied to the first model only)"
            ));
        }
        let loaded = Scene::load(path, spec, &settings).and_then(|mut s| {
            s.take_state_from(&self.scene);
            if let Some(old) = &self.scene.script {
                s.script = Some(s.load_script(&old.path)?);
            }
            let e = s.evaluate()?;
            Ok((s, e))
        });
        match loaded {
            Ok((s, e)) => {
                self.scene = s;
                // The new model has the file's own materials: apply the variant again.
                self.applied_variant = None;
                self.shown.set_eval(e);
                self.shown.selected = None;
                self.shown.dof_axes = puppetry_session::dof_axes(&self.scene.model.constraints);
                self.update_bounds();
                self.rewatch();
                self.message(format!("loaded {name}"));
                self.reupload = true;
                true
            }
            Err(e) => {
                self.error(format!("{name}: {e} (keeping the last good model)"));
                self.rewatch();
                false
            }
        }
    }

    fn open_script(&mut self, path: &Path) {
        match self.scene.load_script(path) {
            Ok(s) => {
                self.scene.script = Some(s);
                self.message(format!("loaded script {}", path.display()));
            }
            Err(e) => self.error(format!("{e} (keeping the last good script)")),
        }
        self.rewatch();
    }

    /// A file dropped on the window (or typed in the path field): script, rig or model.
    pub fn open_dropped(&mut self, path: &Path) {
        match crate::app::dropped_kind(path) {
            "script" => self.open_script(path),
            "rig" => {
                let spec = ModelSpec {
                    rig: Some(path.to_owned()),
                    ..self.scene.model_spec.clone()
                };
                self.open_model(self.scene.model_path.clone(), spec);
            }
            _ => {
                if self.open_model(Some(path.to_owned()), ModelSpec::default()) {
                    self.panels.path_text = path.display().to_string();
                    self.view.auto = true;
                }
            }
        }
    }

    /// Carries out what the panels and the view asked for.
    pub fn apply(&mut self, command: Command) {
        match command {
            Command::Open(path) => self.open_dropped(&path),
            Command::Browse => match panels::top::browse(self.scene.model_path.as_deref()) {
                Some(path) => {
                    self.panels.path_text = path.display().to_string();
                    self.open_dropped(&path);
                }
                None => self.message("no file chosen".to_string()),
            },
            Command::OpenDemo => {
                if self.open_model(None, ModelSpec::default()) {
                    self.view.auto = true;
                }
            }
            Command::Reload => {
                self.open_model(self.scene.model_path.clone(), self.scene.model_spec.clone());
            }
            Command::Screenshot => self.request_screenshot(),
            Command::SelectClip(i) => {
                self.scene.select_clip(i);
                self.update_bounds();
            }
            Command::AddChain(chain) => {
                let name = chain.to_string();
                let solver = self.panels.new_solver;
                match self
                    .scene
                    .add_chain_at_effector(chain, &self.shown.eval.frame)
                {
                    Ok(i) => {
                        self.scene.chains[i].solver = solver;
                        self.message(format!("added chain {name}"));
                    }
                    Err(err) => self.error(err.to_string()),
                }
            }
            Command::ReleaseScriptTargets => self.scene.release_script_targets(),
            Command::Error(m) => self.error(m),
            Command::Preset(p) => {
                let s = &mut self.shown.settings;
                s.camera = Preset(p);
                (s.eye, s.look_at, s.up) = (None, None, None);
                self.view.camera = s.camera_for(self.shown.bounds);
                self.view.auto = false;
            }
            Command::FrameModel => {
                let skinning = self.scene.ik_settings.skinning.0;
                let b = frame_bounds(&self.scene.model, &self.shown.eval.frame, skinning)
                    .ok()
                    .filter(|b| !b.is_empty())
                    .unwrap_or(self.shown.bounds);
                self.view.frame(b);
            }
        }
    }

    /// Writes the final state (chains, effectors, IK reports, camera) as JSON.
    pub fn write_report(&self, path: &Path, frames: u64) -> Result<(), crate::ViewerError> {
        let scene = &self.scene;
        let skel = &scene.model.asset.skeleton;
        let size = self.shown.settings.size;
        let camera = self.view.camera;
        let report = serde_json::json!({
            "frames": frames,
            "model": display_name(scene.model_path.as_deref()),
            "time": scene.playback.time,
            "clip": scene.current_clip.map(|c| scene.model.asset.clips[c].name.clone()),
            "view_size": [size.width, size.height],
            "camera": {
                "eye": camera.eye.to_array(),
                "target": camera.target.to_array(),
                "up": camera.up.to_array(),
            },
            "selected_joint": self.shown.selected.map(|j| skel.name(j).to_owned()),
            "initial_chains": self.shown.first_chains,
            "chains": self.shown.eval.chains,
            "messages": self.log.iter().map(|(e, m)| serde_json::json!({"error": e, "text": m})).collect::<Vec<_>>(),
            "screenshots": self.screenshots,
        });
        let text = serde_json::to_string_pretty(&report).unwrap_or_default();
        std::fs::write(path, text).map_err(|source| crate::ViewerError::Report {
            path: path.to_owned(),
            source,
        })
    }

    fn request_screenshot(&mut self) {
        self.shots += 1;
        let stem = self
            .scene
            .model_path
            .as_deref()
            .and_then(Path::file_stem)
            .map_or_else(|| "demo".to_owned(), |s| s.to_string_lossy().into_owned());
        let path = PathBuf::from(format!("{stem}-view-{:03}.png", self.shots));
        self.actions.push(Action::Screenshot(path));
    }

    /// Runs the UI: the panels around the 3-D view, then what they asked for.
    pub fn ui(&mut self, ui: &mut egui::Ui, view_texture: egui::TextureId) {
        let mut commands = Vec::new();
        panels::show(self, ui, &mut commands);
        egui::CentralPanel::no_frame().show(ui, |ui| {
            self.view.ui(
                ui,
                view_texture,
                &mut self.scene,
                &mut self.shown,
                &mut commands,
            );
        });
        for c in commands {
            self.apply(c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    fn touch(path: &Path, bytes: &[u8], secs: u64) {
        std::fs::write(path, bytes).unwrap();
        let f = std::fs::File::options().write(true).open(path).unwrap();
        f.set_modified(SystemTime::UNIX_EPOCH + Duration::from_secs(1_700_000_000 + secs))
            .unwrap();
    }

    #[test]
    fn a_bad_reload_keeps_the_last_good_model_and_shows_the_error() {
        let dir =
            std::env::temp_dir().join(format!("puppetry-viewer-reload-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = dir.join("m.glb");
        touch(&model, puppetry_assets::DEMO_GLB, 1);
        let options = ViewerOptions {
            model: Some(model.clone()),
            paused: true,
            ..ViewerOptions::default()
        };
        let mut v = Viewer::new(&options).unwrap();
        let joints = v.scene.model.asset.skeleton.len();
        assert!(!v.poll_files(), "nothing changed yet");
        touch(&model, b"glTF broken", 2);
        assert!(!v.poll_files(), "a bad file is not loaded");
        assert_eq!(v.scene.model.asset.skeleton.len(), joints);
        let (is_error, text) = v.log.last().unwrap();
        assert!(
            *is_error && text.contains("m.glb") && text.contains("keeping the last good model"),
            "{text}"
        );
        touch(&model, puppetry_assets::DEMO_GLB, 3);
        assert!(v.poll_files(), "the fixed file is reloaded");
        assert!(!v.log.last().unwrap().0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bad_script_reload_keeps_the_last_good_script() {
        let dir =
            std::env::temp_dir().join(format!("puppetry-viewer-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let script = dir.join("s.rhai");
        touch(&script, b"fn setup() { play(\"Wave\", 1.0); }\n", 1);
        let mut options = ViewerOptions {
            paused: true,
            ..ViewerOptions::default()
        };
        options.pose.script = Some(script.clone());
        let mut v = Viewer::new(&options).unwrap();
        assert!(v.scene.script.is_some());
        touch(&script, b"fn setup( {\n", 2);
        v.poll_files();
        let (is_error, text) = v.log.last().unwrap();
        assert!(
            *is_error && text.contains("s.rhai") && text.contains("keeping the last good script"),
            "{text}"
        );
        assert!(
            v.scene.script.is_some(),
            "the old script still drives the character"
        );
        v.step(0.0);
        assert!(v.last_error.is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
