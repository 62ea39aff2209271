//! The interactive previewer of puppetry: a winit window with an egui UI around a 3-D view
//! that the puppetry renderer draws.
//!
//! ```text
//!  winit events ─▶ egui-winit ─▶ egui RawInput ◀─ replay file (same events, injected)
//!                                      │
//!                 egui UI (panels, 3-D view input: camera, gizmos, keys)
//!                                      │ edits
//!  Scene (clips, chains, script) ─evaluate─▶ Frame ─▶ puppetry Renderer::encode
//!                                              into the view texture (Rgba8UnormSrgb)
//!                                      │ registered with egui-wgpu, drawn in the
//!                                      ▼ central panel
//!                                window surface
//!  screenshot (P, button, --screenshot): Renderer::render into an OffscreenTarget of the
//!  view's size with the same pose, camera and settings ─▶ PNG (what `puppetry render` writes)
//! ```
//!
//! The 3-D view is rendered offscreen at its own size, so a screenshot of it is exactly
//! the renderer's image; the UI never draws into it (IK target gizmos, the selected joint
//! and joint names are painted by egui on top).
#![warn(missing_docs)]

mod app;
pub mod camera;
pub mod replay;
pub mod scene;
mod ui;

pub use puppetry_render::{AdapterChoice, CameraPreset, OverlayLayers};
pub use replay::{ReplayError, ReplayEvent, ReplayInput};
pub use scene::{ChainState, Frame, ModelSource, Scene, SceneError};

use std::path::PathBuf;
use thiserror::Error;

/// Sizes of the panels around the 3-D view, in points: the window's inner size is the
/// view size plus `LEFT + RIGHT` across and `TOP + BOTTOM` down.
pub mod window_layout {
    /// Left panel (hierarchy, joint details) width.
    pub const LEFT: u32 = crate::ui::LEFT_PANEL;
    /// Right panel (clips, IK, overlay, camera, statistics) width.
    pub const RIGHT: u32 = crate::ui::RIGHT_PANEL;
    /// Top bar height.
    pub const TOP: u32 = crate::ui::TOP_PANEL;
    /// Timeline height.
    pub const BOTTOM: u32 = crate::ui::BOTTOM_PANEL;
}

/// Everything `puppetry view` can be told on the command line.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    /// The model; `None` opens the built-in demo (`puppetry_assets::DEMO_GLB`).
    pub model: Option<PathBuf>,
    /// Clip by index or name; `None`: the first clip, if any.
    pub clip: Option<String>,
    /// Start time, seconds.
    pub time: f32,
    /// Start paused (else playing).
    pub paused: bool,
    /// Size of the 3-D view, pixels (width, height); the window adds the panels around it.
    pub size: (u32, u32),
    /// A rig file (joint kinds and limits) for the model.
    pub rig: Option<PathBuf>,
    /// A Rhai script that drives the character (reloaded when it changes).
    pub script: Option<PathBuf>,
    /// IK chains the viewer owns, `ROOT..EFFECTOR`, each with a draggable target that
    /// starts at the effector.
    pub chains: Vec<String>,
    /// Solver for those chains.
    pub solver: puppetry_ik::Solver,
    /// Camera preset of the first frame (as `puppetry render --camera`).
    pub camera: CameraPreset,
    /// Overlay layers (as `puppetry render --overlay`); none by default, as in render.
    pub overlay: OverlayLayers,
    /// Draw the floor (as `puppetry render --floor`).
    pub floor: bool,
    /// Which GPU adapter.
    pub adapter: AdapterChoice,
    /// Render `after_frames` frames, save the 3-D view (no UI) as PNG here, and exit.
    pub screenshot: Option<PathBuf>,
    /// Frames before the screenshot (at least 1).
    pub after_frames: u32,
    /// Replay file of input events (see [`replay`]).
    pub replay: Option<PathBuf>,
    /// Write the final state (chains, effectors, IK reports, camera) as JSON here on exit.
    pub report: Option<PathBuf>,
    /// Save a PNG of the whole window (UI included) after `after_frames` frames and exit
    /// (for documentation; X11 only — read back from the window surface).
    pub window_screenshot: Option<PathBuf>,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        Self {
            model: None,
            clip: None,
            time: 0.0,
            paused: false,
            size: (960, 640),
            rig: None,
            script: None,
            chains: Vec::new(),
            solver: puppetry_ik::Solver::Fabrik,
            camera: CameraPreset::ThreeQuarter,
            overlay: OverlayLayers::NONE,
            floor: true,
            adapter: AdapterChoice::Auto,
            screenshot: None,
            after_frames: 3,
            replay: None,
            report: None,
            window_screenshot: None,
        }
    }
}

/// Why the viewer could not start or stopped with an error.
#[derive(Debug, Error)]
pub enum ViewerError {
    /// The model, rig, clip, chain or script given at start is bad.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The replay file is bad.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// No GPU adapter.
    #[error(transparent)]
    Device(#[from] puppetry_render::DeviceError),
    /// The window system is unavailable (no display).
    #[error("cannot open a window: {0} (is DISPLAY set? run under xvfb-run on a headless machine)")]
    Window(String),
    /// The surface or renderer could not be set up.
    #[error("GPU setup failed: {0}")]
    Gpu(String),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] puppetry_render::RenderError),
    /// A model that cannot be uploaded.
    #[error(transparent)]
    Upload(#[from] puppetry_render::UploadError),
    /// A PNG could not be written.
    #[error(transparent)]
    Png(#[from] puppetry_render::PngError),
    /// A bad size.
    #[error("view size {0}x{1}: both sides must be 1..=8192 pixels")]
    Size(u32, u32),
    /// The report could not be written.
    #[error("{path}: cannot write report: {source}")]
    Report {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl ViewerError {
    /// True when the error is about the user's input (files, arguments), not the machine.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::Scene(_) | Self::Replay(_) | Self::Size(..))
    }
}

/// Opens the viewer window and runs until it is closed (or, with a screenshot or a
/// replay that quits, until that is done).
///
/// # Errors
/// A bad model, rig, clip, chain, script or replay file given at start; no display; no
/// GPU; a failed screenshot or report.
pub fn run(options: ViewerOptions) -> Result<(), ViewerError> {
    app::run(options)
}
