//! `puppetry retarget`: one model's clip played on another model's skeleton, written as a
//! glTF with the target's meshes, skins and materials and the new clip.

use anyhow::{Context, Result, anyhow};
use clap::Args;
use puppetry_session::retarget::retarget;
use puppetry_session::spec::RetargetSpec;
use puppetry_session::{ClipRef, Model, ModelSpec};
use std::path::PathBuf;
use std::process::ExitCode;

/// How many joint names the summary lists before it counts the rest.
const LISTED: usize = 12;

#[derive(Args, Debug)]
pub struct RetargetArgs {
    /// The model whose clip is played (.glb, .gltf or .bvh motion capture; the same as
    /// --retarget-from); without either, the built-in demo character.
    #[arg(conflicts_with = "retarget_from")]
    pub source: Option<PathBuf>,
    #[command(flatten)]
    pub source_spec: ModelSpec,
    /// The source's clip, by name or index.
    #[arg(long)]
    pub clip: ClipRef,
    /// The model that plays it (.glb or .gltf; its meshes and skins are written out);
    /// without it, the built-in demo character.
    #[arg(long, value_name = "TARGET")]
    pub onto: Option<PathBuf>,
    #[command(flatten)]
    pub retarget: RetargetSpec,
    /// Name of the new clip (default: the source clip's name).
    #[arg(long)]
    pub name: Option<String>,
    /// Output model (.glb): the target's meshes, skins and materials with the new clip.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print what was done as JSON.
    #[arg(long)]
    pub json: bool,
}

fn listed(names: &[String]) -> String {
    let mut s = names
        .iter()
        .take(LISTED)
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > LISTED {
        s.push_str(&format!(" and {} more", names.len() - LISTED));
    }
    s
}

pub fn run(args: RetargetArgs) -> Result<ExitCode> {
    let source_path = args
        .source
        .as_deref()
        .or(args.retarget.retarget_from.as_deref());
    let source = Model::open(source_path, &args.source_spec).map_err(super::bad_input)?;
    let target =
        Model::open(args.onto.as_deref(), &ModelSpec::default()).map_err(super::bad_input)?;
    if target.asset.skins.is_empty() && target.asset.meshes.is_empty() {
        return Err(super::bad_input(anyhow!(
            "{}: the target has no meshes or skins to write (a .bvh file is motion only; retarget onto a .glb or .gltf)",
            target.asset.source.display()
        )));
    }
    let result = retarget(
        &source,
        &args.clip,
        &target,
        &args.retarget,
        args.name.clone(),
    )
    .map_err(super::bad_input)?;
    let clip = &result.retargeted.clip;
    let mut asset = target.asset.clone();
    asset.clips = vec![clip.clone()];
    let bytes = puppetry_session::gltf::export_glb(&asset, &asset.clips).with_context(|| {
        format!(
            "cannot export the retargeted clip onto {}",
            asset.source.display()
        )
    })?;
    std::fs::write(&args.output, bytes)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    let ts = &target.asset.skeleton;
    let contacts = result
        .retargeted
        .contacts
        .clone()
        .map(|c| c.iter().filter(|&&x| x).count());
    if args.json {
        let pairs: Vec<serde_json::Value> = result
            .map
            .pairs()
            .iter()
            .map(|p| {
                serde_json::json!({
                    "bone": p.bone.map(|b| b.name()),
                    "source": source.asset.skeleton.name(p.source),
                    "target": ts.name(p.target),
                })
            })
            .collect();
        let unpaired: Vec<serde_json::Value> = result
            .map
            .unpaired_bones()
            .iter()
            .map(|(b, s, t)| serde_json::json!({"bone": b.name(), "source": s, "target": t}))
            .collect();
        super::emit_json(&serde_json::json!({
            "output": args.output.display().to_string(),
            "clip": clip.name,
            "frames": result.retargeted.frames,
            "duration": clip.duration,
            "scale": result.scale,
            "root_motion": args.retarget.root_motion.to_string(),
            "root_node": result.retargeted.root.map(|r| ts.name(r)),
            "contacts": {"left": contacts[0], "right": contacts[1]},
            "max_foot_error": result.retargeted.max_foot_error,
            "pairs": pairs,
            "unpaired_bones": unpaired,
            "target_at_rest": result.target_at_rest,
        }));
    } else {
        eprintln!(
            "wrote {}: clip {:?} on {}, {} frames at {} fps, {} joint pairs, leg scale {:.3}, foot contacts {} + {} frames",
            args.output.display(),
            clip.name,
            target.asset.source.display(),
            result.retargeted.frames,
            args.retarget.retarget_fps,
            result.map.pairs().len(),
            result.scale,
            contacts[0],
            contacts[1]
        );
        let note = result.unpaired_note();
        if !note.is_empty() {
            eprintln!("unpaired humanoid bones: {note}");
        }
        if !result.target_at_rest.is_empty() {
            eprintln!(
                "target joints left at rest ({}): {}",
                result.target_at_rest.len(),
                listed(&result.target_at_rest)
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
