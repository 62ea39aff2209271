//! `puppetry bake`: FK + script + IK sampled per frame into a plain glTF animation.

use super::render::{MAX_FPS, MAX_FRAMES};
use anyhow::{Context, Result, anyhow};
use clap::Args;
use puppetry_session::script::BakeOptions;
use puppetry_session::{Model, ModelSpec};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct BakeArgs {
    /// The model (.glb, .gltf or .bvh motion capture); without it, the built-in demo character.
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    /// The Rhai script to bake (see docs/scripting.md): the same script `--script` takes in
    /// `pose`, `render` and `view`.
    #[arg(long)]
    pub script: PathBuf,
    /// Frames per second sampled (0 < fps <= 1000).
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// Script time range A..B in seconds (default 0..1).
    #[arg(long, value_name = "A..B", default_value = "0..1")]
    pub range: String,
    /// Name of the baked animation.
    #[arg(long, default_value = "baked")]
    pub name: String,
    /// Output model (.glb): the same meshes, skins and materials, plus the baked clip.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the bake statistics as JSON.
    #[arg(long)]
    pub json: bool,
}

fn parse_range(s: &str) -> Result<(f32, f32)> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| anyhow!("--range `{s}`: expected A..B in seconds, e.g. 0..2"))?;
    let a: f32 = a
        .trim()
        .parse()
        .with_context(|| format!("--range `{s}`: bad start"))?;
    let b: f32 = b
        .trim()
        .parse()
        .with_context(|| format!("--range `{s}`: bad end"))?;
    if !(a.is_finite() && b.is_finite() && b >= a) {
        return Err(anyhow!("--range `{s}`: needs finite A ≤ B"));
    }
    Ok((a, b))
}

pub fn run(args: BakeArgs) -> Result<ExitCode> {
    let (start, end) = parse_range(&args.range).map_err(super::bad_input)?;
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= MAX_FPS) {
        return Err(super::bad_input(anyhow!(
            "--fps {}: expected a number of frames per second in (0, {MAX_FPS}]",
            args.fps
        )));
    }
    let frames = (f64::from(end) - f64::from(start)) * f64::from(args.fps);
    if frames > MAX_FRAMES as f64 {
        return Err(super::bad_input(anyhow!(
            "--range {} at --fps {}: {frames:.0} frames is more than the {MAX_FRAMES} one bake samples",
            args.range,
            args.fps
        )));
    }
    let model = Model::open(args.model.as_deref(), &args.model_spec).map_err(super::bad_input)?;
    let mut character = model
        .script_character(&args.script)
        .map_err(super::bad_input)?;
    let options = BakeOptions {
        fps: args.fps,
        start,
        end,
        name: args.name.clone(),
        ..BakeOptions::default()
    };
    let (clip, stats) =
        puppetry_session::script::bake(&mut character, &options).map_err(super::bad_input)?;
    let mut asset = model.asset.clone();
    asset.clips = vec![clip];
    let bytes = puppetry_session::gltf::export_glb(&asset, &asset.clips)?;
    std::fs::write(&args.output, bytes)
        .with_context(|| format!("cannot write {}", args.output.display()))
        .map_err(super::bad_input)?;
    let reduction = if stats.keys_before == 0 {
        0.0
    } else {
        100.0 * (1.0 - stats.keys_after as f64 / stats.keys_before as f64)
    };
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "output": args.output.display().to_string(),
                "frames": stats.frames, "joints": stats.joints, "tracks": stats.tracks,
                "keys_before": stats.keys_before, "keys_after": stats.keys_after,
                "reduction_percent": reduction,
                "max_position_error": stats.max_position_error,
                "max_angle_error": stats.max_angle_error,
            }))?
        );
    } else {
        eprintln!(
            "wrote {}: {} frames, {} joints, {} tracks; keys {} -> {} ({reduction:.1} % dropped); \
             re-sampled pose within {:.2e} m",
            args.output.display(),
            stats.frames,
            stats.joints,
            stats.tracks,
            stats.keys_before,
            stats.keys_after,
            stats.max_position_error
        );
    }
    Ok(ExitCode::SUCCESS)
}
