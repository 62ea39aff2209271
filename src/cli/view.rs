//! `puppetry view`: the interactive previewer (crates/viewer).

use anyhow::{Context, Result};
use clap::Args;
use puppetry_session::{ChainRef, ModelSpec, PoseSpec, RenderSpec};
use puppetry_viewer::ViewerOptions;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct ViewArgs {
    /// The model (.glb, .gltf or .bvh motion capture); without one, the built-in demo character.
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    #[command(flatten)]
    pub pose: PoseSpec,
    #[command(flatten)]
    pub render: RenderSpec,
    /// Start time in seconds; starts paused there.
    #[arg(long, allow_negative_numbers = true)]
    pub time: Option<f32>,
    /// Start paused.
    #[arg(long)]
    pub paused: bool,
    /// IK chain with a draggable target, ROOT..EFFECTOR (repeatable; the target starts at
    /// the effector). `--ik` adds a chain with its target given.
    #[arg(long, value_name = "ROOT..EFFECTOR")]
    pub chain: Vec<ChainRef>,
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
    if let Some(t) = args.time
        && !t.is_finite()
    {
        return Err(super::bad_input(anyhow::anyhow!(
            "--time must be a finite number of seconds"
        )));
    }
    let options = ViewerOptions {
        model: args.model,
        model_spec: args.model_spec,
        pose: args.pose,
        render: args.render,
        chains: args.chain,
        time: args.time.unwrap_or(0.0),
        paused,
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
