//! `puppetry view`: the interactive previewer (crates/viewer).

use anyhow::{Context, Result};
use clap::Args;
use puppetry_viewer::{AdapterChoice, CameraPreset, OverlayLayers, ViewerOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// A size `WxH` in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size(pub u32, pub u32);

impl std::str::FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (w, h) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("size {s:?}: expected WxH, e.g. 640x480"))?;
        let parse = |v: &str| {
            v.trim()
                .parse::<u32>()
                .ok()
                .filter(|n| (1..=8192).contains(n))
                .ok_or_else(|| {
                    format!("size {s:?}: {v:?} is not a whole number of pixels in 1..=8192")
                })
        };
        Ok(Self(parse(w)?, parse(h)?))
    }
}

#[derive(Args, Debug)]
pub struct ViewArgs {
    /// The model (.glb or .gltf); without one, the built-in demo character.
    pub model: Option<PathBuf>,
    /// Clip to show first, by name or index (default: the first clip).
    #[arg(long)]
    pub clip: Option<String>,
    /// Start time in seconds; starts paused there.
    #[arg(long)]
    pub time: Option<f32>,
    /// Start paused.
    #[arg(long)]
    pub paused: bool,
    /// Size of the 3-D view, WxH pixels (the window adds the panels).
    #[arg(long, default_value = "960x640")]
    pub size: Size,
    /// Rig file giving joint kinds and limits (TOML).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Rhai script driving the character (reloaded when the file changes).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// IK chain with a draggable target, ROOT..EFFECTOR (repeatable).
    #[arg(long, value_name = "ROOT..EFFECTOR")]
    pub chain: Vec<String>,
    /// Solver for --chain: two-bone, ccd, fabrik, jt, pinv, dls, sdls.
    #[arg(long, default_value = "fabrik")]
    pub solver: puppetry::ik::Solver,
    /// First camera: front, back, left, right, top, three-quarter (as `render --camera`).
    #[arg(long, default_value = "three-quarter")]
    pub camera: CameraPreset,
    /// Overlay layers: skeleton,joints,axes,names,targets,bounds,wireframe,normals, all or none (as `render`).
    #[arg(long, default_value = "none")]
    pub overlay: OverlayLayers,
    /// Floor: on or off.
    #[arg(long, default_value = "on", value_parser = ["on", "off"])]
    pub floor: String,
    /// GPU adapter: auto, vulkan, gl, or part of an adapter name (e.g. llvmpipe).
    #[arg(long, default_value = "auto")]
    pub adapter: AdapterChoice,
    /// Save the 3-D view (without the UI) as PNG after --after-frames frames, and exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Frames rendered before --screenshot / --window-screenshot.
    #[arg(long, default_value_t = 3)]
    pub after_frames: u32,
    /// Save the whole window (UI included) as PNG after --after-frames frames, and exit.
    #[arg(long)]
    pub window_screenshot: Option<PathBuf>,
    /// Replay of input events (JSON Lines; see the README).
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Write the final state (chains, effectors, IK reports, camera) as JSON on exit.
    #[arg(long)]
    pub report: Option<PathBuf>,
}

pub fn run(args: ViewArgs) -> Result<ExitCode> {
    let paused = args.paused
        || args.time.is_some()
        || args.screenshot.is_some()
        || args.window_screenshot.is_some();
    let options = ViewerOptions {
        model: args.model,
        clip: args.clip,
        time: args.time.unwrap_or(0.0),
        paused,
        size: (args.size.0, args.size.1),
        rig: args.rig,
        script: args.script,
        chains: args.chain,
        solver: args.solver,
        camera: args.camera,
        overlay: args.overlay,
        floor: args.floor == "on",
        adapter: args.adapter,
        screenshot: args.screenshot,
        after_frames: args.after_frames.max(1),
        replay: args.replay,
        report: args.report,
        window_screenshot: args.window_screenshot,
    };
    match puppetry_viewer::run(options) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.is_bad_input() => Err(super::bad_input(e)),
        Err(e) => Err(anyhow::Error::new(e)).context("puppetry view failed"),
    }
}
