//! The rules, one module per part of the rig: `skin` (influences, inverse bind matrices,
//! joint scale, roots) and `anim` (keys, animated nodes, morph weights, rig limits).

pub(crate) mod anim;
pub(crate) mod skin;

use crate::MAX_NAMES_LISTED;
use crate::finding::{Code, Finding, Subject};
use glam::Mat4;
use puppetry_gltf::{Asset, RawChannel};
use puppetry_rig::{JointIndex, local_to_model};
use std::collections::HashMap;

/// What every rule reads, and where findings go.
pub(crate) struct Ctx<'a> {
    pub(crate) asset: &'a Asset,
    /// Rest-pose world matrix per skeleton joint.
    pub(crate) world: Vec<Mat4>,
    pub(crate) findings: Vec<Finding>,
    /// Imported channels by (animation, node, path): one look-up per finding, not a scan.
    channels: HashMap<(usize, usize, &'a str), &'a RawChannel>,
}

impl<'a> Ctx<'a> {
    pub(crate) fn new(asset: &'a Asset) -> Self {
        let mut world = vec![Mat4::IDENTITY; asset.skeleton.len()];
        local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut world);
        let mut channels = HashMap::new();
        for c in asset.raw.iter().flat_map(|r| &r.channels) {
            if c.imported {
                channels
                    .entry((c.animation, c.node, c.path.as_str()))
                    .or_insert(c);
            }
        }
        Self {
            asset,
            world,
            findings: Vec::new(),
            channels,
        }
    }

    pub(crate) fn push(
        &mut self,
        code: Code,
        pointer: impl Into<String>,
        subject: Subject,
        count: usize,
        message: String,
    ) {
        self.findings.push(Finding {
            code,
            pointer: pointer.into(),
            subject,
            count,
            message,
        });
    }

    /// The skin influences of primitive `p` of mesh `m`, if it has any.
    pub(crate) fn influences(
        &self,
        m: usize,
        p: usize,
    ) -> Option<&'a puppetry_rig::skinning::Influences> {
        self.asset
            .meshes
            .get(m)
            .and_then(|mesh| mesh.primitives.get(p))
            .and_then(|prim| prim.influences.as_ref())
    }

    /// glTF node index of a skeleton joint.
    pub(crate) fn node(&self, joint: JointIndex) -> usize {
        self.asset
            .node_of_joint
            .get(joint.get())
            .copied()
            .unwrap_or_default()
    }

    /// `node 3 ("Hips")`, or `node 3` for an unnamed node.
    pub(crate) fn node_label(&self, node: usize) -> String {
        match self.asset.node_names.get(node).filter(|n| !n.is_empty()) {
            Some(name) => format!("node {node} ({name:?})"),
            None => format!("node {node}"),
        }
    }

    /// `mesh 0 ("Body") primitive 2`.
    pub(crate) fn primitive_label(&self, mesh: usize, primitive: usize) -> String {
        match self
            .asset
            .meshes
            .get(mesh)
            .map(|m| m.name.as_str())
            .filter(|n| !n.is_empty())
        {
            Some(name) => format!("mesh {mesh} ({name:?}) primitive {primitive}"),
            None => format!("mesh {mesh} primitive {primitive}"),
        }
    }

    /// `animation 1 ("Walk")`.
    pub(crate) fn animation_label(&self, animation: usize) -> String {
        match self
            .asset
            .clips
            .get(animation)
            .map(|c| c.name.as_str())
            .filter(|n| !n.is_empty())
        {
            Some(name) => format!("animation {animation} ({name:?})"),
            None => format!("animation {animation}"),
        }
    }

    /// The file's channels, when imported with `keep_raw`.
    pub(crate) fn raw_channels(&self) -> &'a [RawChannel] {
        self.asset
            .raw
            .as_ref()
            .map_or(&[], |r| r.channels.as_slice())
    }

    /// The imported channel of `animation` on `node` with `path`, if known.
    pub(crate) fn channel(
        &self,
        animation: usize,
        node: usize,
        path: &str,
    ) -> Option<&'a RawChannel> {
        self.channels.get(&(animation, node, path)).copied()
    }
}

/// `a, b, c and 4 more` (at most [`MAX_NAMES_LISTED`] names).
pub(crate) fn list(names: &[String]) -> String {
    let shown: Vec<&str> = names
        .iter()
        .take(MAX_NAMES_LISTED)
        .map(String::as_str)
        .collect();
    let mut s = shown.join(", ");
    if names.len() > MAX_NAMES_LISTED {
        s.push_str(&format!(" and {} more", names.len() - MAX_NAMES_LISTED));
    }
    s
}
