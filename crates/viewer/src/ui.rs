//! The viewer's state and its egui UI: panels around the 3-D view, the 3-D view's input
//! (camera, IK target gizmos, joint picking, keys), reloads, screenshots and the report.
//!
//! Layout (sizes in points; the window is created so the central panel is the 3-D view
//! size asked for):
//! ```text
//!  ┌──────────────── top: open / reload / screenshot / messages ─────────────────┐
//!  │ left: hierarchy │            central: 3-D view             │ right: clips,   │
//!  │ + joint details │  (renderer image + egui gizmos on top)   │ IK, overlays,   │
//!  │                 │                                          │ camera, stats   │
//!  ├──────────────── bottom: timeline (play, scrubber with key ticks) ───────────┤
//! ```

use crate::ViewerOptions;
use crate::camera::{self, preset_for_key};
use crate::scene::{ChainState, Frame, ModelSource, Scene, SceneError, mtime};
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::{Mat4, Vec3};
use puppetry_ik::Solver;
use puppetry_render::{
    Aabb, Camera, CameraPreset, FrameSettings, Gpu, GpuModel, IkChainOverlay, OffscreenTarget,
    Overlay, OverlayLayers, Pose, Projection, RenderError, Renderer, pose_bounds,
};
use puppetry_rig::{JointIndex, JointKind};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use puppetry_render::wgpu;

/// Width of the left panel, points.
pub const LEFT_PANEL: u32 = 260;
/// Width of the right panel, points.
pub const RIGHT_PANEL: u32 = 300;
/// Height of the top bar, points.
pub const TOP_PANEL: u32 = 34;
/// Height of the timeline, points.
pub const BOTTOM_PANEL: u32 = 70;

/// Gizmo pick radius, points.
const PICK_RADIUS: f32 = 12.0;

/// Something the frame loop does after the UI ran.
pub enum Action {
    /// Save a screenshot of the 3-D view here.
    Screenshot(PathBuf),
}

enum Drag {
    Orbit,
    Pan,
    Target {
        chain: DragChain,
        grab_offset: Vec2,
        anchor: Vec3,
    },
}

/// Whose target a drag moves.
enum DragChain {
    /// A chain the viewer owns, by index into `Scene::chains`.
    Viewer(usize),
    /// A chain the script declared, by name: the drag pins its target (see
    /// `ScriptedCharacter::set_target_override`) until released from the IK panel.
    Script(String),
}

pub struct Viewer {
    pub scene: Scene,
    frame: Frame,
    first_chains: Option<Vec<ChainState>>,
    camera: Camera,
    camera_auto: bool,
    preset: CameraPreset,
    bounds: Aabb,
    layers: OverlayLayers,
    floor: bool,
    show_gizmos: bool,
    selected: Option<JointIndex>,
    view_rect: Rect,
    drag: Option<Drag>,
    messages: VecDeque<(bool, String)>,
    last_error: Option<String>,
    path_text: String,
    pick_root: Option<JointIndex>,
    pick_effector: Option<JointIndex>,
    new_solver: Solver,
    frame_ms: VecDeque<f32>,
    watched: Vec<(PathBuf, Option<SystemTime>)>,
    actions: Vec<Action>,
    reupload: bool,
    shots: u32,
    screenshots: Vec<PathBuf>,
    chain_overlays: Vec<IkChainOverlay>,
    dof_axes: Vec<(JointIndex, Vec3)>,
    view_size: (u32, u32),
}

fn dof_axes(constraints: &[JointKind]) -> Vec<(JointIndex, Vec3)> {
    let mut v = Vec::new();
    for (j, k) in constraints.iter().enumerate() {
        let j = JointIndex(j as u32);
        match k {
            JointKind::Hinge { axis, .. } | JointKind::Prismatic { axis, .. } => v.push((j, *axis)),
            JointKind::Universal { axes, .. } => v.extend(axes.iter().map(|a| (j, *a))),
            _ => {}
        }
    }
    v
}

/// World-space bounds of the model as `puppetry render` computes them (src/render.rs):
/// the frame at the playhead, 16 samples over the current clip (`d·i/15`), padded by
/// [`Aabb::or_unit`]. With a script: 16 samples over `[0, max(t, 1)]` seconds.
fn animated_bounds(scene: &mut Scene, frame: &Frame) -> Aabb {
    let mut b = pose_bounds(&scene.asset, &frame.world, &frame.morph);
    let times: Vec<f32> = if scene.script.is_some() {
        let end = scene.time.max(1.0);
        (0..16).map(|i| end * i as f32 / 15.0).collect()
    } else if let Some(c) = scene.current_clip {
        let d = scene.asset.clips[c].duration;
        (0..16).map(|i| d * i as f32 / 15.0).collect()
    } else {
        Vec::new()
    };
    let saved = scene.time;
    for t in times {
        scene.time = t;
        if let Ok(f) = scene.evaluate() {
            b = b.union(pose_bounds(&scene.asset, &f.world, &f.morph));
        }
    }
    scene.time = saved;
    b.or_unit()
}

fn v3(v: Vec3) -> String {
    format!("{:.3}, {:.3}, {:.3}", v.x, v.y, v.z)
}

impl Viewer {
    pub fn new(options: &ViewerOptions, source: ModelSource) -> Result<Self, SceneError> {
        let mut scene = Scene::load(source, options.rig.clone())?;
        if let Some(c) = &options.clip {
            let i = scene.clip_index(c)?;
            scene.select_clip(i);
        }
        scene.time = if options.time.is_finite() {
            options.time.max(0.0)
        } else {
            0.0
        };
        scene.playing = !options.paused;
        if let Some(p) = &options.script {
            scene.script = Some(scene.load_script(p)?);
        }
        let first = scene.evaluate()?;
        for spec in &options.chains {
            scene.add_chain_spec(spec, options.solver, &first)?;
        }
        let frame = scene.evaluate()?;
        let bounds = animated_bounds(&mut scene, &frame);
        let (w, h) = options.size;
        let camera = Camera::framing(
            bounds,
            options.camera,
            Projection::default(),
            w as f32 / h.max(1) as f32,
        );
        let watched = scene
            .watched_files()
            .into_iter()
            .map(|p| (p.clone(), mtime(&p)))
            .collect();
        let dof = dof_axes(&scene.constraints);
        let mut v = Self {
            path_text: scene
                .source
                .path()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            scene,
            frame,
            first_chains: None,
            camera,
            camera_auto: true,
            preset: options.camera,
            bounds,
            layers: options.overlay,
            floor: options.floor,
            show_gizmos: true,
            selected: None,
            view_rect: Rect::from_min_size(Pos2::ZERO, Vec2::new(w as f32, h as f32)),
            drag: None,
            messages: VecDeque::new(),
            last_error: None,
            pick_root: None,
            pick_effector: None,
            new_solver: options.solver,
            frame_ms: VecDeque::new(),
            watched,
            actions: Vec::new(),
            reupload: false,
            shots: 0,
            screenshots: Vec::new(),
            chain_overlays: Vec::new(),
            dof_axes: dof,
            view_size: (w, h),
        };
        v.first_chains = Some(v.frame.chains.clone());
        v.rebuild_chain_overlays();
        Ok(v)
    }

    pub fn message(&mut self, m: String) {
        log::info!("{m}");
        self.messages.push_back((false, m));
        while self.messages.len() > 6 {
            self.messages.pop_front();
        }
    }

    pub fn error(&mut self, m: String) {
        log::warn!("{m}");
        self.messages.push_back((true, m));
        while self.messages.len() > 6 {
            self.messages.pop_front();
        }
    }

    /// Something is animating or being dragged: keep drawing.
    pub fn busy(&self) -> bool {
        self.scene.playing || self.drag.is_some()
    }

    pub fn take_actions(&mut self) -> Vec<Action> {
        std::mem::take(&mut self.actions)
    }

    pub fn take_reupload(&mut self) -> bool {
        std::mem::take(&mut self.reupload)
    }

    /// The 3-D view's size in pixels at this scale.
    pub fn view_pixels(&mut self, pixels_per_point: f32) -> (u32, u32) {
        let s = self.view_rect.size() * pixels_per_point;
        let size = (
            (s.x.round() as u32).clamp(1, 8192),
            (s.y.round() as u32).clamp(1, 8192),
        );
        self.view_size = size;
        size
    }

    fn view_vec(&self) -> Vec2 {
        self.view_rect.size()
    }

    fn aspect(&self) -> f32 {
        let s = self.view_vec();
        s.x.max(1.0) / s.y.max(1.0)
    }

    fn project(&self, p: Vec3) -> Option<Pos2> {
        let s = self.view_vec();
        camera::project(&self.camera, glam::Vec2::new(s.x, s.y), p)
            .map(|q| self.view_rect.min + Vec2::new(q.x, q.y))
    }

    /// Where a replay `move` goes, in window points.
    pub fn replay_point(&self, xy: Option<(f32, f32)>, at: Option<&str>) -> Option<Pos2> {
        if let Some(at) = at {
            if let Some(name) = at.strip_prefix("target:") {
                let c = self.frame.chains.iter().find(|c| c.name == name)?;
                return self.project(Vec3::from_array(c.target?));
            }
            if let Some(name) = at.strip_prefix("joint:") {
                let j = self.scene.asset.skeleton.find(name)?;
                return self.project(self.frame.world.get(j.get())?.w_axis.truncate());
            }
            return None;
        }
        xy.map(|(x, y)| self.view_rect.min + Vec2::new(x, y))
    }

    fn rebuild_chain_overlays(&mut self) {
        self.chain_overlays = self
            .frame
            .chains
            .iter()
            .filter_map(|c| {
                Some(IkChainOverlay {
                    joints: c.joints.clone(),
                    target: Vec3::from_array(c.target?),
                })
            })
            .collect();
    }

    /// Advances the playhead and evaluates the frame; errors are shown and the last good
    /// frame kept.
    pub fn step(&mut self, dt: f32) {
        self.scene.advance(dt);
        match self.scene.evaluate() {
            Ok(f) => {
                self.frame = f;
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
        self.rebuild_chain_overlays();
        self.frame_ms.push_back(dt * 1000.0);
        while self.frame_ms.len() > 60 {
            self.frame_ms.pop_front();
        }
    }

    fn settings(&self, camera: Camera) -> FrameSettings<'_> {
        let mut s = FrameSettings::new(camera, self.bounds);
        s.floor = self.floor;
        s.overlay = Overlay {
            layers: self.layers,
            chains: &self.chain_overlays,
            targets: &[],
            dof_axes: &self.dof_axes,
            joints: &[],
        };
        s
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
        if self.camera_auto {
            self.camera = Camera::framing(
                self.bounds,
                self.preset,
                self.camera.projection,
                width as f32 / height.max(1) as f32,
            );
        }
        let pose = Pose {
            joint_world: &self.frame.world,
            morph_weights: &self.frame.morph,
        };
        let settings = self.settings(self.camera);
        renderer.encode(encoder, model, &pose, &settings, target, width, height)
    }

    /// Renders the 3-D view at `size` with the current pose, camera and settings into a
    /// PNG (the same call `puppetry render` makes).
    pub fn screenshot(
        &mut self,
        renderer: &mut Renderer,
        model: &mut GpuModel,
        gpu: &Gpu,
        path: &Path,
        size: (u32, u32),
    ) -> Result<(), crate::ViewerError> {
        let (w, h) = size;
        let cam = if self.camera_auto {
            Camera::framing(
                self.bounds,
                self.preset,
                self.camera.projection,
                w as f32 / h.max(1) as f32,
            )
        } else {
            self.camera
        };
        let target = OffscreenTarget::new(&gpu.device, w, h).map_err(RenderError::from)?;
        let pose = Pose {
            joint_world: &self.frame.world,
            morph_weights: &self.frame.morph,
        };
        let settings = self.settings(cam);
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
            Some(p.as_path()) == self.scene.source.path() || Some(p) == self.scene.rig_path.as_ref()
        });
        if model_changed {
            return self.open_model(self.scene.source.clone(), self.scene.rig_path.clone());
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

    /// Loads a model (and rig), keeping the playback state; on failure shows the error
    /// and keeps the current model. Returns true on success.
    pub fn open_model(&mut self, source: ModelSource, rig: Option<PathBuf>) -> bool {
        let name = source.display_name();
        let loaded = Scene::load(source, rig).and_then(|mut s| {
            s.take_state_from(&self.scene);
            if let Some(old) = &self.scene.script {
                s.script = Some(s.load_script(&old.path)?);
            }
            let f = s.evaluate()?;
            Ok((s, f))
        });
        match loaded {
            Ok((s, f)) => {
                self.scene = s;
                self.frame = f;
                self.selected = None;
                self.dof_axes = dof_axes(&self.scene.constraints);
                self.bounds = animated_bounds(&mut self.scene, &self.frame);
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

    /// Asks for a file with the desktop's file dialog and opens it as if dropped. Blocks
    /// the UI while the dialog is up, as native dialogs do.
    fn browse(&mut self) {
        let mut dialog = rfd::FileDialog::new()
            .set_title("Open a model, rig file or script")
            .add_filter("puppetry files", &["glb", "gltf", "toml", "rhai"])
            .add_filter("glTF models", &["glb", "gltf"])
            .add_filter("rig files", &["toml"])
            .add_filter("scripts", &["rhai"]);
        if let ModelSource::File(current) = &self.scene.source
            && let Some(dir) = current.parent()
        {
            dialog = dialog.set_directory(dir);
        }
        match dialog.pick_file() {
            Some(path) => {
                self.path_text = path.display().to_string();
                self.open_dropped(&path);
            }
            None => self.message("no file chosen".to_string()),
        }
    }

    /// A file dropped on the window (or typed in the path field): script, rig or model.
    pub fn open_dropped(&mut self, path: &Path) {
        match crate::app::dropped_kind(path) {
            "script" => self.open_script(path),
            "rig" => {
                if self.open_model(self.scene.source.clone(), Some(path.to_owned())) {
                    self.reupload = true;
                }
            }
            _ => {
                if self.open_model(ModelSource::File(path.to_owned()), None) {
                    self.path_text = path.display().to_string();
                    self.camera_auto = true;
                }
            }
        }
    }

    pub fn write_report(&self, path: &Path, frames: u64) -> Result<(), crate::ViewerError> {
        let skel = &self.scene.asset.skeleton;
        let report = serde_json::json!({
            "frames": frames,
            "model": self.scene.source.display_name(),
            "time": self.scene.time,
            "clip": self.scene.current_clip.map(|c| self.scene.asset.clips[c].name.clone()),
            "view_size": [self.view_size.0, self.view_size.1],
            "camera": {
                "eye": self.camera.eye.to_array(),
                "target": self.camera.target.to_array(),
                "up": self.camera.up.to_array(),
            },
            "selected_joint": self.selected.map(|j| skel.name(j).to_owned()),
            "initial_chains": self.first_chains,
            "chains": self.frame.chains,
            "messages": self.messages.iter().map(|(e, m)| serde_json::json!({"error": e, "text": m})).collect::<Vec<_>>(),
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
            .source
            .path()
            .and_then(|p| p.file_stem())
            .map_or_else(|| "demo".to_owned(), |s| s.to_string_lossy().into_owned());
        let path = PathBuf::from(format!("{stem}-view-{:03}.png", self.shots));
        self.actions.push(Action::Screenshot(path));
    }

    // ---------------------------------------------------------------- the UI

    pub fn ui(&mut self, ui: &mut egui::Ui, view_texture: egui::TextureId) {
        egui::Panel::top("top")
            .exact_size(TOP_PANEL as f32)
            .resizable(false)
            .show(ui, |ui| self.top_bar(ui));
        egui::Panel::bottom("timeline")
            .exact_size(BOTTOM_PANEL as f32)
            .resizable(false)
            .show(ui, |ui| self.timeline(ui));
        egui::Panel::left("hierarchy")
            .exact_size(LEFT_PANEL as f32)
            .resizable(false)
            .show(ui, |ui| self.left_panel(ui));
        egui::Panel::right("inspector")
            .exact_size(RIGHT_PANEL as f32)
            .resizable(false)
            .show(ui, |ui| self.right_panel(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| self.view(ui, view_texture));
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_centered(|ui| {
            ui.label("File:");
            let r = ui.add(
                egui::TextEdit::singleline(&mut self.path_text)
                    .desired_width(300.0)
                    .hint_text("model .glb/.gltf, rig .toml or script .rhai"),
            );
            let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui.button("Open").clicked() || enter {
                let p = PathBuf::from(self.path_text.trim());
                self.open_dropped(&p);
            }
            if ui
                .button("Browse…")
                .on_hover_text("a native file dialog (XDG portal, else zenity)")
                .clicked()
            {
                self.browse();
            }
            if ui.button("Demo").clicked() && self.open_model(ModelSource::Demo, None) {
                self.camera_auto = true;
            }
            if ui.button("Reload").clicked() {
                self.open_model(self.scene.source.clone(), self.scene.rig_path.clone());
            }
            if ui.button("Screenshot (P)").clicked() {
                self.request_screenshot();
            }
            if let Some((err, m)) = self.messages.back() {
                let color = if *err {
                    Color32::from_rgb(255, 110, 90)
                } else {
                    Color32::from_rgb(140, 200, 140)
                };
                ui.colored_label(color, m).on_hover_text(
                    self.messages
                        .iter()
                        .map(|(_, m)| m.as_str())
                        .collect::<Vec<_>>()
                        .join("\n"),
                );
            }
        });
    }

    fn left_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Hierarchy");
        let details_h = 230.0;
        egui::ScrollArea::vertical()
            .id_salt("tree")
            .max_height((ui.available_height() - details_h).max(ui.available_height() * 0.5))
            .show(ui, |ui| {
                let skel = &self.scene.asset.skeleton;
                let roots: Vec<JointIndex> = (0..skel.len())
                    .map(|j| JointIndex(j as u32))
                    .filter(|&j| skel.parent(j).is_none())
                    .collect();
                for r in roots {
                    self.tree_node(ui, r);
                }
            });
        ui.separator();
        self.joint_details(ui);
    }

    fn tree_node(&mut self, ui: &mut egui::Ui, j: JointIndex) {
        let skel = &self.scene.asset.skeleton;
        let children: Vec<JointIndex> = skel.children(j).collect();
        let name = format!("{} {}", j.get(), skel.name(j));
        let selected = self.selected == Some(j);
        if children.is_empty() {
            if ui.selectable_label(selected, name).clicked() {
                self.selected = Some(j);
            }
            return;
        }
        let id = ui.make_persistent_id(("joint", j.get()));
        egui::collapsing_header::CollapsingState::load_with_default_open(
            ui.ctx(),
            id,
            skel.depth(j) < 6,
        )
        .show_header(ui, |ui| {
            if ui.selectable_label(selected, name).clicked() {
                self.selected = Some(j);
            }
        })
        .body(|ui| {
            for c in children {
                self.tree_node(ui, c);
            }
        });
    }

    fn joint_details(&mut self, ui: &mut egui::Ui) {
        let Some(j) = self
            .selected
            .filter(|j| j.get() < self.scene.asset.skeleton.len())
        else {
            ui.label("Click a joint in the tree or the view.");
            return;
        };
        let skel = &self.scene.asset.skeleton;
        ui.strong(skel.name(j));
        ui.label(format!(
            "joint {}  parent {}",
            j.get(),
            skel.parent(j)
                .map_or("none".to_owned(), |p| skel.name(p).to_owned())
        ));
        if let Some(l) = self.frame.local.get(j.get()) {
            let (x, y, z) = l.rotation.to_euler(glam::EulerRot::XYZ);
            ui.label("local (parent space):");
            ui.monospace(format!(" T {}", v3(l.translation)));
            ui.monospace(format!(
                " R {:.1}, {:.1}, {:.1}°",
                x.to_degrees(),
                y.to_degrees(),
                z.to_degrees()
            ));
            ui.monospace(format!(" S {}", v3(l.scale)));
        }
        if let Some(m) = self.frame.world.get(j.get()) {
            let (s, r, t) = m.to_scale_rotation_translation();
            let (x, y, z) = r.to_euler(glam::EulerRot::XYZ);
            ui.label("world:");
            ui.monospace(format!(" T {}", v3(t)));
            ui.monospace(format!(
                " R {:.1}, {:.1}, {:.1}°",
                x.to_degrees(),
                y.to_degrees(),
                z.to_degrees()
            ));
            ui.monospace(format!(" S {}", v3(s)));
        }
        let kind = self
            .scene
            .constraints
            .get(j.get())
            .copied()
            .unwrap_or(JointKind::Free);
        ui.label(format!("{} — {} DOF", kind.name(), kind.dof()));
        ui.monospace(limits_text(&kind));
        ui.horizontal(|ui| {
            if ui.button("Chain root").clicked() {
                self.pick_root = Some(j);
            }
            if ui.button("Chain effector").clicked() {
                self.pick_effector = Some(j);
            }
        });
    }

    fn right_panel(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical()
            .id_salt("inspector")
            .show(ui, |ui| {
                egui::CollapsingHeader::new("Clips")
                    .default_open(true)
                    .show(ui, |ui| self.clips_ui(ui));
                egui::CollapsingHeader::new("IK chains")
                    .default_open(true)
                    .show(ui, |ui| self.chains_ui(ui));
                egui::CollapsingHeader::new("Overlay")
                    .default_open(true)
                    .show(ui, |ui| self.overlay_ui(ui));
                egui::CollapsingHeader::new("Camera")
                    .default_open(false)
                    .show(ui, |ui| self.camera_ui(ui));
                egui::CollapsingHeader::new("Statistics")
                    .default_open(true)
                    .show(ui, |ui| self.stats_ui(ui));
            });
    }

    fn clips_ui(&mut self, ui: &mut egui::Ui) {
        let s = &mut self.scene;
        if let Some(sc) = &s.script {
            ui.colored_label(
                Color32::LIGHT_BLUE,
                format!("script {} drives the clips", sc.path.display()),
            );
        }
        ui.horizontal(|ui| {
            if ui
                .button(if s.playing { "Pause" } else { "Play" })
                .clicked()
            {
                s.playing = !s.playing;
            }
            ui.checkbox(&mut s.looping, "Loop");
            ui.checkbox(&mut s.rest_pose, "Bind pose");
        });
        ui.add(egui::Slider::new(&mut s.speed, -2.0..=4.0).text("speed"));
        if s.asset.clips.is_empty() {
            ui.label("The model has no clips.");
        }
        let mut solo = None;
        for i in 0..s.asset.clips.len() {
            ui.horizontal(|ui| {
                let name = if s.asset.clips[i].name.is_empty() {
                    format!("clip {i}")
                } else {
                    s.asset.clips[i].name.clone()
                };
                if ui
                    .selectable_label(
                        s.current_clip == Some(i),
                        format!("{name} ({:.2} s)", s.animations[i].duration()),
                    )
                    .clicked()
                {
                    solo = Some(i);
                }
            });
            ui.add(egui::Slider::new(&mut s.layers[i].weight, 0.0..=1.0).text("weight"));
        }
        if let Some(i) = solo {
            s.select_clip(i);
            self.bounds = animated_bounds(&mut self.scene, &self.frame);
        }
    }

    fn chains_ui(&mut self, ui: &mut egui::Ui) {
        let skel = &self.scene.asset.skeleton;
        let name = |j: Option<JointIndex>| j.map(|j| skel.name(j).to_owned());
        let (root, effector) = (name(self.pick_root), name(self.pick_effector));
        ui.label(format!(
            "root: {}",
            root.as_deref().unwrap_or("(pick a joint)")
        ));
        ui.label(format!(
            "effector: {}",
            effector.as_deref().unwrap_or("(pick a joint)")
        ));
        ui.horizontal(|ui| {
            solver_combo(ui, "new solver", &mut self.new_solver);
            if ui.button("Add chain").clicked() {
                match (root, effector) {
                    (Some(rn), Some(en)) => {
                        match self.scene.add_chain(&rn, &en, self.new_solver, &self.frame) {
                            Ok(_) => self.message(format!("added chain {rn}..{en}")),
                            Err(err) => self.error(err.to_string()),
                        }
                    }
                    _ => self.error(
                        "pick a root and an effector joint first (joint details, left)".into(),
                    ),
                }
            }
        });
        let mut remove = None;
        for (i, c) in self.scene.chains.iter_mut().enumerate() {
            ui.separator();
            ui.horizontal(|ui| {
                ui.checkbox(&mut c.enabled, &c.chain.name);
                if ui.small_button("remove").clicked() {
                    remove = Some(i);
                }
            });
            solver_combo(ui, &format!("solver {i}"), &mut c.solver);
            ui.add(egui::Slider::new(&mut c.weight, 0.0..=1.0).text("weight"));
            ui.monospace(format!("target {}", v3(c.target)));
        }
        if let Some(i) = remove {
            self.scene.chains.remove(i);
        }
        let mut release = false;
        for c in &self.frame.chains {
            ui.separator();
            ui.label(format!(
                "{}{}",
                c.name,
                match (c.viewer_index, c.pinned) {
                    (Some(_), _) => "",
                    (None, false) => " (script; drag its target to pin it)",
                    (None, true) => " (script, target pinned by a drag)",
                }
            ));
            if c.pinned && ui.button("Give the target back to the script").clicked() {
                release = true;
            }
            match (c.reached, c.position_error, c.iterations) {
                (Some(r), Some(e), Some(it)) => {
                    ui.monospace(format!(
                        "{} error {:.2} mm, {} it",
                        if r { "reached" } else { "NOT reached" },
                        e * 1000.0,
                        it
                    ));
                }
                _ => {
                    ui.label("not solved this frame");
                }
            }
        }
        if release {
            self.scene.release_script_targets();
        }
    }

    fn overlay_ui(&mut self, ui: &mut egui::Ui) {
        let l = &mut self.layers;
        ui.checkbox(&mut l.skeleton, "Skeleton (bones)");
        ui.checkbox(&mut l.joints, "Joints");
        ui.checkbox(&mut l.axes, "Joint axes (+ rig DOF axes)");
        ui.checkbox(&mut l.names, "Joint names");
        ui.checkbox(&mut l.targets, "IK chains and targets");
        ui.checkbox(&mut l.bounds, "Bounds");
        ui.checkbox(&mut l.wireframe, "Wireframe");
        ui.checkbox(&mut l.normals, "Normals");
        ui.checkbox(&mut self.floor, "Floor");
        ui.checkbox(&mut self.show_gizmos, "Target gizmos (UI only)");
        ui.checkbox(&mut self.scene.rest_pose, "Bind (rest) pose");
    }

    fn camera_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(
            "Orbit: left drag · Pan: middle or shift drag · Zoom: wheel · F: frame · 1–6: presets",
        );
        ui.horizontal_wrapped(|ui| {
            for n in 1..=6u8 {
                if let Some(p) = preset_for_key(n)
                    && ui.button(format!("{n} {p:?}")).clicked()
                {
                    self.set_preset(p);
                }
            }
            if ui.button("F frame").clicked() {
                self.frame_model();
            }
        });
        ui.monospace(format!(
            "eye {}\ntarget {}",
            v3(self.camera.eye),
            v3(self.camera.target)
        ));
    }

    fn stats_ui(&mut self, ui: &mut egui::Ui) {
        let n = self.frame_ms.len().max(1) as f32;
        let avg = self.frame_ms.iter().sum::<f32>() / n;
        ui.monospace(format!(
            "frame {avg:.1} ms ({:.0} fps)",
            if avg > 0.0 { 1000.0 / avg } else { 0.0 }
        ));
        ui.monospace(format!("vertices {}", self.scene.vertex_count()));
        ui.monospace(format!(
            "joints {}  skins {}",
            self.scene.asset.skeleton.len(),
            self.scene.asset.skins.len()
        ));
        ui.monospace(format!(
            "clips {}  chains {}",
            self.scene.asset.clips.len(),
            self.frame.chains.len()
        ));
        ui.monospace(format!("view {}x{}", self.view_size.0, self.view_size.1));
    }

    fn timeline(&mut self, ui: &mut egui::Ui) {
        let d = self.scene.duration();
        ui.horizontal(|ui| {
            if ui
                .button(if self.scene.playing { "Pause" } else { "Play" })
                .clicked()
            {
                self.scene.playing = !self.scene.playing;
            }
            if self.scene.script.is_some() {
                // A script's time runs on past its clips' ends (it loops them itself).
                ui.monospace(format!("{:7.3} s script time", self.scene.time));
            } else {
                ui.monospace(format!("{:7.3} / {:.3} s", self.scene.time, d));
                if let Some(c) = self.scene.current_clip {
                    ui.label(&self.scene.asset.clips[c].name);
                }
            }
        });
        let width = ui.available_width();
        let (rect, resp) = ui.allocate_exact_size(Vec2::new(width, 28.0), Sense::click_and_drag());
        let p = ui.painter_at(rect);
        p.rect_filled(rect, 3.0, Color32::from_gray(40));
        if d > 0.0 {
            let x_of = |t: f32| rect.left() + (t / d).clamp(0.0, 1.0) * rect.width();
            if let Some(c) = self.scene.current_clip {
                for t in self.scene.key_times(c) {
                    let x = x_of(t);
                    p.line_segment(
                        [
                            Pos2::new(x, rect.bottom() - 8.0),
                            Pos2::new(x, rect.bottom()),
                        ],
                        Stroke::new(1.0, Color32::from_gray(150)),
                    );
                }
            }
            if let Some(pos) = resp.interact_pointer_pos()
                && (resp.dragged() || resp.clicked())
            {
                self.scene.time = ((pos.x - rect.left()) / rect.width()).clamp(0.0, 1.0) * d;
            }
            let x = x_of(self.scene.time);
            p.line_segment(
                [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
                Stroke::new(2.0, Color32::from_rgb(255, 180, 40)),
            );
        }
    }

    fn set_preset(&mut self, p: CameraPreset) {
        self.preset = p;
        self.camera = Camera::framing(self.bounds, p, self.camera.projection, self.aspect());
        self.camera_auto = false;
    }

    fn frame_model(&mut self) {
        let b = pose_bounds(&self.scene.asset, &self.frame.world, &self.frame.morph);
        let b = if b.is_empty() { self.bounds } else { b };
        self.camera = camera::frame_along(&self.camera, b, self.aspect());
        self.camera_auto = false;
    }

    fn view(&mut self, ui: &mut egui::Ui, tex: egui::TextureId) {
        let size = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.view_rect = rect;
        ui.painter().image(
            tex,
            rect,
            Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
            Color32::WHITE,
        );

        // Keys (unless a text field has them).
        if !ui.ctx().egui_wants_keyboard_input() {
            let keys = [
                egui::Key::Num1,
                egui::Key::Num2,
                egui::Key::Num3,
                egui::Key::Num4,
                egui::Key::Num5,
                egui::Key::Num6,
            ];
            for (n, k) in keys.into_iter().enumerate() {
                if ui.input(|i| i.key_pressed(k))
                    && let Some(p) = preset_for_key(n as u8 + 1)
                {
                    self.set_preset(p);
                }
            }
            if ui.input(|i| i.key_pressed(egui::Key::F)) {
                self.frame_model();
            }
            if ui.input(|i| i.key_pressed(egui::Key::P)) {
                self.request_screenshot();
            }
            if ui.input(|i| i.key_pressed(egui::Key::Space)) {
                self.scene.playing = !self.scene.playing;
            }
        }

        // Wheel zoom over the view.
        if resp.hovered() {
            let steps: f32 = ui.input(|i| {
                i.events
                    .iter()
                    .map(|e| match e {
                        egui::Event::MouseWheel { unit, delta, .. } => match unit {
                            egui::MouseWheelUnit::Line => delta.y,
                            egui::MouseWheelUnit::Point => delta.y / 40.0,
                            egui::MouseWheelUnit::Page => delta.y * 10.0,
                        },
                        _ => 0.0,
                    })
                    .sum()
            });
            if steps != 0.0 {
                camera::zoom(&mut self.camera, steps);
                self.camera_auto = false;
            }
        }

        // Drags: a gizmo under the press, else orbit (left) / pan (middle, shift+left).
        let shift = ui.input(|i| i.modifiers.shift);
        if resp.drag_started() {
            let origin = ui
                .input(|i| i.pointer.press_origin())
                .or(resp.interact_pointer_pos());
            self.drag = if resp.dragged_by(egui::PointerButton::Middle)
                || (shift && resp.dragged_by(egui::PointerButton::Primary))
            {
                Some(Drag::Pan)
            } else if resp.dragged_by(egui::PointerButton::Primary) {
                origin
                    .and_then(|o| self.pick_target(o))
                    .or(Some(Drag::Orbit))
            } else {
                None
            };
        }
        if resp.dragged() {
            let delta = resp.drag_delta();
            match &self.drag {
                Some(Drag::Orbit) => {
                    camera::orbit(
                        &mut self.camera,
                        -delta.x * camera::ORBIT_RADIANS_PER_PIXEL,
                        delta.y * camera::ORBIT_RADIANS_PER_PIXEL,
                    );
                    self.camera_auto = false;
                }
                Some(Drag::Pan) => {
                    camera::pan(
                        &mut self.camera,
                        glam::Vec2::new(delta.x, delta.y),
                        rect.height(),
                    );
                    self.camera_auto = false;
                }
                Some(Drag::Target {
                    chain,
                    grab_offset,
                    anchor,
                }) => {
                    if let Some(p) = resp.interact_pointer_pos() {
                        let px = p - rect.min + *grab_offset;
                        let s = glam::Vec2::new(rect.width(), rect.height());
                        if let Some(t) = camera::unproject_on_plane(
                            &self.camera,
                            s,
                            glam::Vec2::new(px.x, px.y),
                            *anchor,
                        ) {
                            match chain {
                                DragChain::Viewer(i) => {
                                    if let Some(c) = self.scene.chains.get_mut(*i) {
                                        c.target = t;
                                    }
                                }
                                DragChain::Script(name) => self.scene.pin_script_target(name, t),
                            }
                        }
                    }
                }
                None => {}
            }
        }
        if resp.drag_stopped() {
            self.drag = None;
        }
        if resp.clicked()
            && let Some(p) = resp.interact_pointer_pos()
        {
            self.pick_joint(p);
        }

        self.paint_view_overlay(ui, rect);
    }

    fn pick_target(&self, at: Pos2) -> Option<Drag> {
        if !self.show_gizmos {
            return None;
        }
        let mut best: Option<(f32, Drag)> = None;
        for c in &self.frame.chains {
            let Some(t) = c.target else { continue };
            let chain = match c.viewer_index {
                Some(i) => DragChain::Viewer(i),
                None => DragChain::Script(c.name.clone()),
            };
            let t = Vec3::from_array(t);
            let Some(p) = self.project(t) else { continue };
            let d = p.distance(at);
            if d <= PICK_RADIUS && best.as_ref().is_none_or(|(b, _)| d < *b) {
                best = Some((
                    d,
                    Drag::Target {
                        chain,
                        grab_offset: p - at,
                        anchor: t,
                    },
                ));
            }
        }
        best.map(|(_, d)| d)
    }

    fn pick_joint(&mut self, at: Pos2) {
        let mut best: Option<(f32, JointIndex)> = None;
        for (j, m) in self.frame.world.iter().enumerate() {
            if let Some(p) = self.project(m.w_axis.truncate()) {
                let d = p.distance(at);
                if d <= PICK_RADIUS && best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, JointIndex(j as u32)));
                }
            }
        }
        if let Some((_, j)) = best {
            self.selected = Some(j);
        }
    }

    fn paint_view_overlay(&self, ui: &egui::Ui, rect: Rect) {
        let p = ui.painter_at(rect);
        let pos = |m: &Mat4| self.project(m.w_axis.truncate());
        if let Some(j) = self.selected
            && let Some(q) = self.frame.world.get(j.get()).and_then(pos)
        {
            p.circle_stroke(q, 7.0, Stroke::new(2.0, Color32::from_rgb(80, 255, 120)));
            p.text(
                q + Vec2::new(9.0, 0.0),
                egui::Align2::LEFT_CENTER,
                self.scene.asset.skeleton.name(j),
                egui::FontId::proportional(12.0),
                Color32::from_rgb(80, 255, 120),
            );
        }
        if self.show_gizmos {
            for c in &self.frame.chains {
                let Some(t) = c.target else { continue };
                let Some(q) = self.project(Vec3::from_array(t)) else {
                    continue;
                };
                let color = if c.draggable {
                    Color32::from_rgb(255, 60, 170)
                } else {
                    Color32::from_rgb(120, 160, 255)
                };
                p.circle_stroke(q, 8.0, Stroke::new(2.0, color));
                p.line_segment(
                    [q - Vec2::new(5.0, 0.0), q + Vec2::new(5.0, 0.0)],
                    Stroke::new(1.5, color),
                );
                p.line_segment(
                    [q - Vec2::new(0.0, 5.0), q + Vec2::new(0.0, 5.0)],
                    Stroke::new(1.5, color),
                );
                if let Some(e) = self.project(Vec3::from_array(c.effector)) {
                    p.line_segment([q, e], Stroke::new(1.0, color.gamma_multiply(0.6)));
                }
            }
        }
    }
}

fn solver_combo(ui: &mut egui::Ui, id: &str, solver: &mut Solver) {
    egui::ComboBox::from_id_salt(id)
        .selected_text(solver.name())
        .show_ui(ui, |ui| {
            for s in Solver::ALL {
                ui.selectable_value(solver, s, s.name());
            }
        });
}

fn limits_text(kind: &JointKind) -> String {
    let deg = |r: f32| r.to_degrees();
    match kind {
        JointKind::Hinge { axis, min, max } => format!(
            "axis {}\nangle {:.1}..{:.1}°",
            v3(*axis),
            deg(*min),
            deg(*max)
        ),
        JointKind::Universal { axes, limits } => format!(
            "axis0 {} {:.1}..{:.1}°\naxis1 {} {:.1}..{:.1}°",
            v3(axes[0]),
            deg(limits[0][0]),
            deg(limits[0][1]),
            v3(axes[1]),
            deg(limits[1][0]),
            deg(limits[1][1])
        ),
        JointKind::Ball {
            swing,
            twist_min,
            twist_max,
        } => {
            format!(
                "swing ≤ {:.1}°\ntwist {:.1}..{:.1}°",
                deg(*swing),
                deg(*twist_min),
                deg(*twist_max)
            )
        }
        other => format!("{other:?}"),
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
        let mut v = Viewer::new(&options, ModelSource::File(model.clone())).unwrap();
        let joints = v.scene.asset.skeleton.len();
        assert!(!v.poll_files(), "nothing changed yet");
        touch(&model, b"glTF broken", 2);
        assert!(!v.poll_files(), "a bad file is not loaded");
        assert_eq!(v.scene.asset.skeleton.len(), joints);
        let (is_error, text) = v.messages.back().unwrap();
        assert!(
            *is_error && text.contains("m.glb") && text.contains("keeping the last good model"),
            "{text}"
        );
        touch(&model, puppetry_assets::DEMO_GLB, 3);
        assert!(v.poll_files(), "the fixed file is reloaded");
        assert!(!v.messages.back().unwrap().0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bad_script_reload_keeps_the_last_good_script() {
        let dir =
            std::env::temp_dir().join(format!("puppetry-viewer-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let script = dir.join("s.rhai");
        touch(&script, b"fn setup() { play(\"Wave\", 1.0); }\n", 1);
        let options = ViewerOptions {
            script: Some(script.clone()),
            paused: true,
            ..ViewerOptions::default()
        };
        let mut v = Viewer::new(&options, ModelSource::Demo).unwrap();
        assert!(v.scene.script.is_some());
        touch(&script, b"fn setup( {\n", 2);
        v.poll_files();
        let (is_error, text) = v.messages.back().unwrap();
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
