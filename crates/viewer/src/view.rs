//! The 3-D view in the central panel: the renderer's image, the camera controller's input
//! (orbit, pan, zoom, keys), IK target gizmos (picking and dragging) and joint picking,
//! and what egui paints on top (gizmos, the selected joint). The renderer never draws the
//! gizmos, so a screenshot of the view is the renderer's image alone.
//!
//! ```text
//!  pointer / wheel / keys ─▶ View3d::ui ─┬▶ camera::{orbit, pan, zoom}     (the camera)
//!                                        ├▶ a gizmo under the press: drag its target
//!                                        │   (viewer chain: its target; script chain: pin)
//!                                        ├▶ a click: select the joint under it
//!                                        └▶ Command::{Preset, FrameModel, Screenshot}
//! ```

use crate::camera::{self, preset_for_key};
use crate::state::{Command, Scene, Shown};
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::{Mat4, Vec3};
use puppetry_render::Camera;
use puppetry_rig::JointIndex;
use puppetry_session::spec::{MAX_IMAGE_SIDE, Size};

/// Gizmo pick radius, points.
const PICK_RADIUS: f32 = 12.0;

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

/// The 3-D view's camera, where it is on screen, and the drag in progress.
pub struct View3d {
    /// The camera.
    pub camera: Camera,
    /// Re-framed from the picture settings every frame until the user moves the camera.
    pub auto: bool,
    /// Draw the target gizmos (and let them be dragged).
    pub show_gizmos: bool,
    rect: Rect,
    drag: Option<Drag>,
}

impl View3d {
    /// A view of `size` points (the first frame's layout), camera placed later.
    #[must_use]
    pub fn new(size: Size) -> Self {
        Self {
            camera: Camera {
                eye: Vec3::Z,
                target: Vec3::ZERO,
                up: Vec3::Y,
                projection: puppetry_render::Projection::default(),
            },
            auto: true,
            show_gizmos: true,
            rect: Rect::from_min_size(Pos2::ZERO, Vec2::new(size.width as f32, size.height as f32)),
            drag: None,
        }
    }

    /// A drag is in progress.
    #[must_use]
    pub fn dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// The view's size in pixels at this scale.
    #[must_use]
    pub fn pixels(&self, pixels_per_point: f32) -> (u32, u32) {
        let s = self.rect.size() * pixels_per_point;
        (
            (s.x.round() as u32).clamp(1, MAX_IMAGE_SIDE),
            (s.y.round() as u32).clamp(1, MAX_IMAGE_SIDE),
        )
    }

    fn aspect(&self) -> f32 {
        let s = self.rect.size();
        s.x.max(1.0) / s.y.max(1.0)
    }

    fn project(&self, p: Vec3) -> Option<Pos2> {
        let s = self.rect.size();
        camera::project(&self.camera, glam::Vec2::new(s.x, s.y), p)
            .map(|q| self.rect.min + Vec2::new(q.x, q.y))
    }

    /// Frames `bounds` along the current view direction (the F key); the user's camera
    /// from then on.
    pub fn frame(&mut self, bounds: puppetry_render::Aabb) {
        self.camera = camera::frame_along(&self.camera, bounds, self.aspect());
        self.auto = false;
    }

    /// Where a replay `move` goes, in window points: `target:NAME` the projected target of
    /// that chain, `joint:NAME` the projected joint, else view pixels `xy`.
    #[must_use]
    pub fn replay_point(
        &self,
        scene: &Scene,
        shown: &Shown,
        xy: Option<(f32, f32)>,
        at: Option<&str>,
    ) -> Option<Pos2> {
        if let Some(at) = at {
            if let Some(name) = at.strip_prefix("target:") {
                let c = shown.eval.chains.iter().find(|c| c.name == name)?;
                return self.project(Vec3::from_array(c.target?));
            }
            if let Some(name) = at.strip_prefix("joint:") {
                let j = scene.model.asset.skeleton.find(name)?;
                return self.project(shown.eval.frame.world.get(j.get())?.w_axis.truncate());
            }
            return None;
        }
        xy.map(|(x, y)| self.rect.min + Vec2::new(x, y))
    }

    /// Shows the view texture in the rest of `ui` and handles its input.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        texture: egui::TextureId,
        scene: &mut Scene,
        shown: &mut Shown,
        commands: &mut Vec<Command>,
    ) {
        let size = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.rect = rect;
        ui.painter().image(
            texture,
            rect,
            Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
            Color32::WHITE,
        );
        if !ui.ctx().egui_wants_keyboard_input() {
            keys(ui, scene, commands);
        }
        if resp.hovered() {
            self.wheel(ui);
        }
        self.drags(ui, &resp, scene, shown);
        if resp.clicked()
            && let Some(p) = resp.interact_pointer_pos()
            && let Some(j) = self.pick_joint(shown, p)
        {
            shown.selected = Some(j);
        }
        self.paint_overlay(ui, scene, shown);
    }

    /// Wheel zoom over the view.
    fn wheel(&mut self, ui: &egui::Ui) {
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
            self.auto = false;
        }
    }

    /// Drags: a gizmo under the press, else orbit (left) / pan (middle, shift+left).
    fn drags(&mut self, ui: &egui::Ui, resp: &egui::Response, scene: &mut Scene, shown: &Shown) {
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
                    .and_then(|o| self.pick_target(shown, o))
                    .or(Some(Drag::Orbit))
            } else {
                None
            };
        }
        if resp.dragged() {
            let rect = self.rect;
            let delta = resp.drag_delta();
            match &self.drag {
                Some(Drag::Orbit) => {
                    camera::orbit(
                        &mut self.camera,
                        -delta.x * camera::ORBIT_RADIANS_PER_PIXEL,
                        delta.y * camera::ORBIT_RADIANS_PER_PIXEL,
                    );
                    self.auto = false;
                }
                Some(Drag::Pan) => {
                    camera::pan(
                        &mut self.camera,
                        glam::Vec2::new(delta.x, delta.y),
                        rect.height(),
                    );
                    self.auto = false;
                }
                Some(Drag::Target {
                    chain,
                    grab_offset,
                    anchor,
                }) => {
                    let px = resp
                        .interact_pointer_pos()
                        .map(|p| p - rect.min + *grab_offset);
                    let s = glam::Vec2::new(rect.width(), rect.height());
                    if let Some(t) = px.and_then(|px| {
                        camera::unproject_on_plane(
                            &self.camera,
                            s,
                            glam::Vec2::new(px.x, px.y),
                            *anchor,
                        )
                    }) {
                        match chain {
                            DragChain::Viewer(i) => {
                                if let Some(c) = scene.chains.get_mut(*i) {
                                    c.ik.position = t;
                                }
                            }
                            DragChain::Script(name) => scene.pin_script_target(name, t),
                        }
                    }
                }
                None => {}
            }
        }
        if resp.drag_stopped() {
            self.drag = None;
        }
    }

    fn pick_target(&self, shown: &Shown, at: Pos2) -> Option<Drag> {
        if !self.show_gizmos {
            return None;
        }
        let mut best: Option<(f32, Drag)> = None;
        for c in &shown.eval.chains {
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

    fn pick_joint(&self, shown: &Shown, at: Pos2) -> Option<JointIndex> {
        let mut best: Option<(f32, JointIndex)> = None;
        for (j, m) in shown.eval.frame.world.iter().enumerate() {
            if let Some(p) = self.project(m.w_axis.truncate()) {
                let d = p.distance(at);
                if d <= PICK_RADIUS && best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, JointIndex(j as u32)));
                }
            }
        }
        best.map(|(_, j)| j)
    }

    /// The selected joint and the target gizmos, painted by egui over the image.
    fn paint_overlay(&self, ui: &egui::Ui, scene: &Scene, shown: &Shown) {
        let p = ui.painter_at(self.rect);
        let pos = |m: &Mat4| self.project(m.w_axis.truncate());
        if let Some(j) = shown.selected
            && let Some(q) = shown.eval.frame.world.get(j.get()).and_then(pos)
        {
            p.circle_stroke(q, 7.0, Stroke::new(2.0, Color32::from_rgb(80, 255, 120)));
            p.text(
                q + Vec2::new(9.0, 0.0),
                egui::Align2::LEFT_CENTER,
                scene.model.asset.skeleton.name(j),
                egui::FontId::proportional(12.0),
                Color32::from_rgb(80, 255, 120),
            );
        }
        if !self.show_gizmos {
            return;
        }
        for c in &shown.eval.chains {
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

/// Keys over the view (unless a text field has them): 1–6 presets, F frame, P
/// screenshot, Space play/pause.
fn keys(ui: &egui::Ui, scene: &mut Scene, commands: &mut Vec<Command>) {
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
            commands.push(Command::Preset(p));
        }
    }
    if ui.input(|i| i.key_pressed(egui::Key::F)) {
        commands.push(Command::FrameModel);
    }
    if ui.input(|i| i.key_pressed(egui::Key::P)) {
        commands.push(Command::Screenshot);
    }
    if ui.input(|i| i.key_pressed(egui::Key::Space)) {
        scene.playback.playing = !scene.playback.playing;
    }
}
