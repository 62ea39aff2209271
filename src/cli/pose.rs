//! `puppetry pose`: the posed model as data.

use anyhow::Result;
use clap::Args;
use puppetry_session::{Animator, Model, ModelSpec, PoseSpec};
use serde::Serialize;
use serde::ser::{SerializeSeq, Serializer};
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
    // Skinned positions in both modes: one that overflows is an error even when only the
    // node positions are printed.
    let mut primitives = Vec::new();
    for (i, inst) in a.instances.iter().enumerate() {
        for p in 0..a.meshes[inst.mesh].primitives.len() {
            primitives.push(PrimitiveJson {
                mesh: inst.mesh,
                node: a.node_of_joint[inst.joint.get()],
                positions: model
                    .posed_positions_with(&frame, i, p, args.pose.skinning.0)
                    .map_err(super::bad_input)?,
                primitive: p,
            });
        }
    }
    if args.json {
        let out = PoseJson {
            clip: clip.map(|c| ClipJson {
                index: c,
                name: &a.clips[c].name,
            }),
            ik: if reports.is_empty() {
                None
            } else {
                Some(serde_json::to_value(&reports)?)
            },
            nodes: NodesJson {
                model,
                frame: &frame,
            },
            primitives,
            time: f64::from(args.time),
        };
        super::emit_json(&out);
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

// The JSON document, serialised straight to stdout (a million-node model's tree is never
// built in memory). Fields are in alphabetical order and numbers go out as f64, so the bytes
// are those of the `serde_json::Value` this replaced.

#[derive(Serialize)]
struct PoseJson<'a> {
    clip: Option<ClipJson<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ik: Option<serde_json::Value>,
    nodes: NodesJson<'a>,
    primitives: Vec<PrimitiveJson>,
    time: f64,
}

#[derive(Serialize)]
struct ClipJson<'a> {
    index: usize,
    name: &'a str,
}

/// Every node's name, glTF index and world matrix (column-major), one at a time.
struct NodesJson<'a> {
    model: &'a Model,
    frame: &'a puppetry_session::Frame,
}

#[derive(Serialize)]
struct NodeJson<'a> {
    name: &'a str,
    node: usize,
    world: [f64; 16],
}

impl Serialize for NodesJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let a = &self.model.asset;
        let mut seq = s.serialize_seq(Some(a.skeleton.len()))?;
        for (j, name) in a.skeleton.names().iter().enumerate() {
            seq.serialize_element(&NodeJson {
                name,
                node: a.node_of_joint[j],
                world: self.frame.world[j].to_cols_array().map(f64::from),
            })?;
        }
        seq.end()
    }
}

struct PrimitiveJson {
    mesh: usize,
    node: usize,
    positions: Vec<glam::Vec3>,
    primitive: usize,
}

impl Serialize for PrimitiveJson {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("PrimitiveJson", 4)?;
        st.serialize_field("mesh", &self.mesh)?;
        st.serialize_field("node", &self.node)?;
        st.serialize_field("positions", &Positions(&self.positions))?;
        st.serialize_field("primitive", &self.primitive)?;
        st.end()
    }
}

struct Positions<'a>(&'a [glam::Vec3]);

impl Serialize for Positions<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for v in self.0 {
            seq.serialize_element(&v.to_array().map(f64::from))?;
        }
        seq.end()
    }
}
