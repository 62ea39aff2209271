//! The interactive previewer of puppetry: a winit window with an egui UI around a 3-D view
//! that the puppetry renderer draws.
//!
//! ```text
//!  winit events ─▶ egui-winit ─▶ egui RawInput ◀─ replay file (same events, injected)
//!                                      │
//!                 egui UI (panels::*, view::View3d: camera, gizmos, keys)
//!                                      │ edits, state::Command
//!  state::Scene (session Model, clip layers, chains, script) ─evaluate─▶ session Frame
//!        ─▶ Renderer::encode with session::frame_settings(RenderSpec, camera, …)
//!           into the view texture (Rgba8UnormSrgb)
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
//!
//! Modules: [`state`] (what is shown: the scene, playback, chains, selection, the picture
//! settings), [`panels`] (the egui panels, one module each), [`view`] (the 3-D view:
//! camera input, gizmo picking and dragging, what egui paints over it), [`camera`] (the
//! orbit controller), [`replay`] (scripted input), and the window and frame loop (`app`,
//! with the window capture in `capture`).
#![warn(missing_docs)]

mod app;
pub mod camera;
mod capture;
pub mod panels;
pub mod replay;
pub mod state;
pub mod view;

pub use puppetry_render::{AdapterChoice, CameraPreset, OverlayLayers};
pub use replay::{ReplayError, ReplayEvent, ReplayInput};
pub use state::{ChainState, Evaluated, Scene, SceneError};

use puppetry_session::spec::{MAX_IMAGE_SIDE, Size};
use puppetry_session::{ChainRef, ModelSpec, PoseSpec, RenderSpec};
use std::path::PathBuf;
use thiserror::Error;

/// Sizes of the panels around the 3-D view, in points: the window's inner size is the
/// view size plus `LEFT + RIGHT` across and `TOP + BOTTOM` down.
pub mod window_layout {
    /// Left panel (hierarchy, joint details) width.
    pub const LEFT: u32 = crate::panels::LEFT_PANEL;
    /// Right panel (clips, IK, overlay, camera, statistics) width.
    pub const RIGHT: u32 = crate::panels::RIGHT_PANEL;
    /// Top bar height.
    pub const TOP: u32 = crate::panels::TOP_PANEL;
    /// Timeline height.
    pub const BOTTOM: u32 = crate::panels::BOTTOM_PANEL;
}

/// Everything `puppetry view` can be told on the command line: the same specs as
/// `puppetry render`, plus the viewer's own chains, start state and test hooks.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    /// The model; `None` opens the built-in demo (`puppetry_assets::DEMO_GLB`).
    pub model: Option<PathBuf>,
    /// Scene and rig file of the model.
    pub model_spec: ModelSpec,
    /// Clip (`None`: clip 0, if any), script (reloaded when it changes), IK requests
    /// (each a draggable chain starting at its given target) and the solver settings of
    /// every chain.
    pub pose: PoseSpec,
    /// The picture: `size` is the 3-D view's (the window adds the panels around it);
    /// camera (the first frame's; orbit from there), overlay, background, floor,
    /// multisampling and adapter as in `puppetry render`, so a screenshot of the view is
    /// what `puppetry render` makes with the same flags.
    pub render: RenderSpec,
    /// IK chains the viewer owns, each with a draggable target that starts at the
    /// effector.
    pub chains: Vec<ChainRef>,
    /// Start time, seconds.
    pub time: f32,
    /// Start paused (else playing).
    pub paused: bool,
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
            model_spec: ModelSpec::default(),
            pose: PoseSpec::default(),
            render: RenderSpec::default(),
            chains: Vec::new(),
            time: 0.0,
            paused: false,
            screenshot: None,
            after_frames: 3,
            replay: None,
            report: None,
            window_screenshot: None,
        }
    }
}

impl ViewerOptions {
    /// The rules across fields: the pose's and the picture's (as every front end checks
    /// them) and a view size of 1..=[`MAX_IMAGE_SIDE`] a side.
    ///
    /// # Errors
    /// What is wrong, naming the option.
    pub fn validate(&self) -> Result<(), String> {
        self.pose.validate()?;
        self.render.validate()?;
        let Size { width, height } = self.render.size;
        if Size::new(width, height).is_none() {
            return Err(format!(
                "view size {width}x{height}: both sides must be 1..={MAX_IMAGE_SIDE} pixels"
            ));
        }
        Ok(())
    }
}

/// Why the viewer could not start or stopped with an error.
#[derive(Debug, Error)]
pub enum ViewerError {
    /// The model, rig, clip, chain or script given at start is bad.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Options that break a rule (see [`ViewerOptions::validate`]).
    #[error("{0}")]
    Options(String),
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
        matches!(self, Self::Scene(_) | Self::Options(_) | Self::Replay(_))
    }
}

/// Opens the viewer window and runs until it is closed (or, with a screenshot or a
/// replay that quits, until that is done).
///
/// # Errors
/// A bad model, rig, clip, chain, script, option or replay file given at start; no
/// display; no GPU; a failed screenshot or report.
pub fn run(options: ViewerOptions) -> Result<(), ViewerError> {
    app::run(options)
}
