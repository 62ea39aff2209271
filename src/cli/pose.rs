//! `puppetry pose`: the posed model as data.

use anyhow::Result;
use clap::Args;
use puppetry::ik::Solver;
use puppetry::{ClipRef, IkSpec, Model};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct PoseArgs {
    /// The model (.glb or .gltf).
    pub model: PathBuf,
    /// Clip to sample, by name or index (default: none, the rest pose).
    #[arg(long)]
    pub clip: Option<ClipRef>,
    /// Clip time in seconds.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// Scene to pose (default: the file's default scene).
    #[arg(long)]
    pub scene: Option<usize>,
    /// Rig file giving joint kinds and limits (TOML).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// IK chain and world-space target: ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW] (repeatable).
    #[arg(
        long,
        value_name = "ROOT..EFFECTOR=X,Y,Z[@Q]",
        allow_hyphen_values = true
    )]
    pub ik: Vec<IkSpec>,
    /// IK solver: two-bone, ccd, fabrik, jt, pinv, dls, sdls.
    #[arg(long, default_value = "dls")]
    pub solver: Solver,
    /// Blend weight of the IK result against the keyframe pose, 0..1.
    #[arg(long, default_value_t = 1.0)]
    pub ik_weight: f32,
    /// Rhai script moving IK targets and clip layers (evaluated at --time; see
    /// docs/scripting.md). Its chains' reports go into `ik`.
    #[arg(long, conflicts_with_all = ["clip", "ik"])]
    pub script: Option<PathBuf>,
    /// Print JSON (the stable format documented in the README).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: PoseArgs) -> Result<ExitCode> {
    let model =
        Model::load(&args.model, args.scene, args.rig.as_deref()).map_err(super::bad_input)?;
    let clip = match &args.clip {
        Some(c) => Some(model.clip_index(c).map_err(super::bad_input)?),
        None => None,
    };
    let (frame, reports) = match &args.script {
        Some(path) => {
            let mut character = model.script_character(path).map_err(super::bad_input)?;
            let (frame, chains) = model
                .evaluate_script(&mut character, args.time)
                .map_err(super::bad_input)?;
            (frame, chains.into_iter().filter_map(|c| c.report).collect())
        }
        None => {
            let mut frame = model.evaluate(clip, args.time).map_err(super::bad_input)?;
            let problems = model
                .ik_problems(&args.ik, args.solver, args.ik_weight)
                .map_err(super::bad_input)?;
            let reports = if problems.is_empty() {
                Vec::new()
            } else {
                model
                    .solve_ik(&mut frame, &problems)
                    .map_err(super::bad_input)?
            };
            (frame, reports)
        }
    };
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
                .posed_positions(&frame, i, p)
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
