//! `puppetry pose`: the posed model as data.

use anyhow::Result;
use clap::Args;
use puppetry_session::{Animator, Model, ModelSpec, PoseSpec};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct PoseArgs {
    /// The model (.glb, .gltf or .bvh motion capture).
    pub model: PathBuf,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    #[command(flatten)]
    pub pose: PoseSpec,
    /// Clip (or script) time in seconds.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Print JSON (the stable format documented in the README).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: PoseArgs) -> Result<ExitCode> {
    let model = Model::load(&args.model, &args.model_spec).map_err(super::bad_input)?;
    let mut animator = Animator::new(model, &args.pose).map_err(super::bad_input)?;
    let (frame, reports) = animator.frame_at(args.time).map_err(super::bad_input)?;
    let clip = animator.clip();
    let model = &animator.model;
    let a = &model.asset;
    let clip_json = clip.map(|c| json!({"index": c, "name": a.clips[c].name}));
    let nodes: Vec<Value> = (0..a.skeleton.len())
        .map(|j| {
            json!({"node": a.node_of_joint[j], "name": a.skeleton.names()[j],
            "world": frame.world[j].to_cols_array()})
        })
        .collect();
    let mut primitives = Vec::new();
    for (i, inst) in a.instances.iter().enumerate() {
        for p in 0..a.meshes[inst.mesh].primitives.len() {
            let positions: Vec<[f32; 3]> = model
                .posed_positions_with(&frame, i, p, args.pose.skinning.0)
                .map_err(super::bad_input)?
                .iter()
                .map(|v| v.to_array())
                .collect();
            primitives.push(
                json!({"node": a.node_of_joint[inst.joint.get()], "mesh": inst.mesh,
                "primitive": p, "positions": positions}),
            );
        }
    }
    let mut out =
        json!({"clip": clip_json, "time": args.time, "nodes": nodes, "primitives": primitives});
    if !reports.is_empty() {
        out["ik"] = serde_json::to_value(&reports)?;
    }
    if args.json {
        outln!("{}", serde_json::to_string(&out)?);
    } else {
        outln!("{} at t = {} s", a.source.display(), args.time);
        for r in &reports {
            outln!(
                "  IK {} ({}): {} after {} iterations, position error {:.3e} m",
                r.chain,
                r.solver,
                if r.reached { "reached" } else { "NOT reached" },
                r.iterations,
                r.position_error
            );
        }
        for (j, name) in a.skeleton.names().iter().enumerate() {
            let t = frame.world[j].w_axis.truncate();
            outln!(
                "  [node {}] {name}: world position ({:.4}, {:.4}, {:.4})",
                a.node_of_joint[j],
                t.x,
                t.y,
                t.z
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
