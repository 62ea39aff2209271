//! The egui panels around the 3-D view, one module each: the top bar ([`top`]: open,
//! reload, screenshot, messages), the hierarchy with the joint details ([`hierarchy`]),
//! the inspector ([`inspector`]: clips, IK chains, overlay, camera, statistics) and the
//! timeline ([`timeline`]). Each edits the state it is given and pushes a
//! [`Command`](crate::state::Command) for what needs the whole viewer (loading, framing,
//! screenshots).
//!
//! Layout (sizes in points; the window is created so the central panel is the 3-D view
//! size asked for):
//! ```text
//!  ┌──────────────── top: open / reload / screenshot / messages ─────────────────┐
//!  │ left: hierarchy │            central: 3-D view             │ right: clips,   │
//!  │ + joint details │  (renderer image + egui gizmos on top)   │ IK, overlay,    │
//!  │                 │                                          │ camera, stats   │
//!  ├──────────────── bottom: timeline (play, scrubber with key ticks) ───────────┤
//! ```

pub mod hierarchy;
pub mod inspector;
pub mod timeline;
pub mod top;

use crate::state::{Command, Viewer};
use glam::Vec3;
use puppetry_ik::Solver;
use puppetry_rig::JointIndex;
use std::collections::VecDeque;
use std::path::Path;

/// Width of the left panel, points.
pub const LEFT_PANEL: u32 = 260;
/// Width of the right panel, points.
pub const RIGHT_PANEL: u32 = 300;
/// Height of the top bar, points.
pub const TOP_PANEL: u32 = 34;
/// Height of the timeline, points.
pub const BOTTOM_PANEL: u32 = 70;

/// What the panels keep of their own: the path field, the chain being put together, the
/// frame times for the statistics.
pub struct PanelState {
    /// The top bar's path field.
    pub path_text: String,
    /// Root joint of the chain to add.
    pub pick_root: Option<JointIndex>,
    /// Effector joint of the chain to add.
    pub pick_effector: Option<JointIndex>,
    /// Solver of the chain to add.
    pub new_solver: Solver,
    /// The environments the picture panel offers: `studio`, `none` and the
    /// `--environment` file the viewer was started with, if any.
    pub environments: Vec<puppetry_session::spec::EnvironmentArg>,
    frame_ms: VecDeque<f32>,
}

impl PanelState {
    /// The path field showing `model` (empty for the demo); new chains with `solver`.
    #[must_use]
    pub fn new(model: Option<&Path>, solver: Solver) -> Self {
        Self {
            path_text: model.map(|p| p.display().to_string()).unwrap_or_default(),
            pick_root: None,
            pick_effector: None,
            new_solver: solver,
            environments: vec![
                puppetry_session::spec::EnvironmentArg::Studio,
                puppetry_session::spec::EnvironmentArg::None,
            ],
            frame_ms: VecDeque::new(),
        }
    }

    /// Records one frame's duration (the last 60 are averaged).
    pub fn frame_time(&mut self, dt: f32) {
        self.frame_ms.push_back(dt * 1000.0);
        while self.frame_ms.len() > 60 {
            self.frame_ms.pop_front();
        }
    }

    /// Mean frame time of the last frames, milliseconds.
    #[must_use]
    pub fn mean_frame_ms(&self) -> f32 {
        self.frame_ms.iter().sum::<f32>() / self.frame_ms.len().max(1) as f32
    }
}

/// The four panels, in the order egui lays them out (the central panel comes last).
pub fn show(v: &mut Viewer, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    egui::Panel::top("top")
        .exact_size(TOP_PANEL as f32)
        .resizable(false)
        .show(ui, |ui| top::show(ui, &mut v.panels, &v.log, commands));
    egui::Panel::bottom("timeline")
        .exact_size(BOTTOM_PANEL as f32)
        .resizable(false)
        .show(ui, |ui| timeline::show(ui, &mut v.scene));
    egui::Panel::left("hierarchy")
        .exact_size(LEFT_PANEL as f32)
        .resizable(false)
        .show(ui, |ui| {
            hierarchy::show(ui, &v.scene, &mut v.shown, &mut v.panels)
        });
    egui::Panel::right("inspector")
        .exact_size(RIGHT_PANEL as f32)
        .resizable(false)
        .show(ui, |ui| inspector::show(ui, v, commands));
}

/// `x, y, z` with three decimals.
fn v3(v: Vec3) -> String {
    format!("{:.3}, {:.3}, {:.3}", v.x, v.y, v.z)
}
