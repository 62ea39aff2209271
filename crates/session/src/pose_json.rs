//! The posed model as data: the JSON document `puppetry pose --json` prints and suites store
//! as pose goldens (`pose = true`; read back and compared by `puppetry_regress::pose`).
//!
//! ```text
//! Animator::frame_at(t) ─▶ (Frame, IK reports) ─▶ PoseJson::new ─▶ serde_json ─▶ bytes
//! ```
//!
//! `{ clip: {index, name} | null, ik?: [report], nodes: [{name, node, world[16]}],
//!    primitives: [{mesh, node, positions: [[x, y, z]], primitive}], time }`: fields in
//! alphabetical order, numbers as f64, world matrices column-major, positions in metres.
//! The nodes are serialised one at a time (a million-node model's tree is never built in
//! memory); the skinned positions are computed up front, so one that overflows is an error
//! before anything is written.

use crate::{Animator, Frame, Model, ModelError};
use puppetry_rig::skinning::SkinningMethod;
use serde::Serialize;
use serde::ser::{SerializeSeq, SerializeStruct, Serializer};

/// One pose document, ready to serialise.
#[derive(Serialize)]
pub struct PoseJson<'a> {
    clip: Option<ClipJson<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ik: Option<serde_json::Value>,
    nodes: NodesJson<'a>,
    primitives: Vec<PrimitiveJson>,
    time: f64,
}

impl<'a> PoseJson<'a> {
    /// The document of `frame` (evaluated by `animator` at `time`, with its IK `reports`),
    /// positions skinned with `skinning`.
    ///
    /// # Errors
    /// A skinned position that is not finite, naming the skin.
    pub fn new(
        animator: &'a Animator,
        frame: &'a Frame,
        reports: &[puppetry_ik::SolveReport],
        time: f32,
        skinning: SkinningMethod,
    ) -> Result<Self, ModelError> {
        let model = &animator.model;
        let a = &model.asset;
        let mut primitives = Vec::new();
        for (i, inst) in a.instances.iter().enumerate() {
            for p in 0..a.meshes[inst.mesh].primitives.len() {
                primitives.push(PrimitiveJson {
                    mesh: inst.mesh,
                    node: a.node_of_joint[inst.joint.get()],
                    positions: model.posed_positions_with(frame, i, p, skinning)?,
                    primitive: p,
                });
            }
        }
        Ok(Self {
            clip: animator.clip().map(|c| ClipJson {
                index: c,
                name: &a.clips[c].name,
            }),
            // Plain data (strings, numbers, options) always converts.
            ik: (!reports.is_empty())
                .then(|| serde_json::to_value(reports).ok())
                .flatten(),
            nodes: NodesJson { model, frame },
            primitives,
            time: f64::from(time),
        })
    }
}

#[derive(Serialize)]
struct ClipJson<'a> {
    index: usize,
    name: &'a str,
}

/// Every node's name, glTF index and world matrix (column-major), one at a time.
struct NodesJson<'a> {
    model: &'a Model,
    frame: &'a Frame,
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
