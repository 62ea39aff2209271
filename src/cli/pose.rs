//! `puppetry pose`: the posed model as data.

use anyhow::Result;
use clap::Args;
use puppetry_session::{Animator, Model, ModelSpec, PoseJson, PoseSpec};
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
    let model = &animator.model;
    let a = &model.asset;
    // Skinned positions in both modes: one that overflows is an error even when only the
    // node positions are printed.
    let doc = PoseJson::new(&animator, &frame, &reports, args.time, args.pose.skinning.0)
        .map_err(super::bad_input)?;
    if args.json {
        super::emit_json(&doc);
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
