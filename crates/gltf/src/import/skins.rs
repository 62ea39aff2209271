//! Skins: joints (inside the imported scene) and inverse bind matrices.

use super::accessors::FLOAT;
use super::scene::SceneGraph;
use super::{Ctx, R, bounded, check_index, fail, invalid};
use crate::asset::Skin;
use crate::error::ImportErrorKind as K;
use crate::warning::WarningCode as W;
use glam::Mat4;
use puppetry_rig::skinning::joint_matrices;
use puppetry_rig::{Skeleton, local_to_model};
use std::collections::HashMap;

impl Ctx<'_> {
    pub(super) fn skin(&mut self, s: usize, used: bool, graph: &SceneGraph) -> R<Skin> {
        let joint_of_node = &graph.joint_of_node;
        let scene = graph.index;
        let doc = self.doc;
        let skin = doc
            .skins
            .get(s)
            .ok_or_else(|| invalid("/skins", "skin vanished"))?;
        let ptr = format!("/skins/{s}");
        if skin.joints.is_empty() {
            return Err(invalid(format!("{ptr}/joints"), "skin has no joints"));
        }
        let scene_name = scene.map_or_else(
            || "the imported root nodes".to_owned(),
            |s| format!("scene {s}"),
        );
        let mut first_slot = HashMap::with_capacity(skin.joints.len());
        for (k, &n) in skin.joints.iter().enumerate() {
            if let Some(first) = first_slot.insert(n, k) {
                first_slot.insert(n, first);
                self.warnings.push(
                    W::SkinDuplicateJoint,
                    format!("{ptr}/joints/{k}"),
                    format!("node {n} is joint {first} and joint {k} of skin {s} (joints must be unique)"),
                );
            }
        }
        let mut joints = Vec::with_capacity(skin.joints.len());
        for (k, &n) in skin.joints.iter().enumerate() {
            let jptr = format!("{ptr}/joints/{k}");
            check_index(&jptr, "node", n, doc.nodes.len())?;
            match joint_of_node.get(n).copied().flatten() {
                Some(j) => joints.push(j),
                None if used => {
                    return Err(fail(
                        jptr,
                        K::Hierarchy(format!("joint node {n} of skin {s} is not in {scene_name}")),
                    ));
                }
                None => {
                    self.warnings.push(
                        W::SkinOutsideScene,
                        jptr,
                        format!(
                            "skin {s} has joint node {n} outside {scene_name} and no node of it uses the skin; it is left empty"
                        ),
                    );
                    return Ok(Skin {
                        name: skin.name.clone(),
                        ..Skin::default()
                    });
                }
            }
        }
        let inverse_bind = match skin.inverse_bind_matrices {
            Some(a) => {
                let from = format!("{ptr}/inverseBindMatrices");
                let (m, v) = self.floats(a, &from, "inverseBindMatrices", &["MAT4"], FLOAT)?;
                bounded(
                    &format!("/accessors/{a}"),
                    &format!("inverseBindMatrices of skin {s}"),
                    &v,
                )?;
                if m.count < joints.len() {
                    return Err(invalid(
                        from,
                        format!(
                            "accessor {a} has {} matrices but the skin has {} joints",
                            m.count,
                            joints.len()
                        ),
                    ));
                }
                let matrices: Vec<Mat4> = v
                    .chunks_exact(16)
                    .take(joints.len())
                    .map(|c| {
                        let mut a = [0.0; 16];
                        a.copy_from_slice(c);
                        Mat4::from_cols_array(&a)
                    })
                    .collect();
                let not_affine: Vec<usize> = matrices
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| !m.row(3).abs_diff_eq(glam::Vec4::W, 1e-5))
                    .map(|(k, _)| k)
                    .collect();
                if let Some(&k) = not_affine.first() {
                    let row = matrices.get(k).map_or(glam::Vec4::W, |m| m.row(3));
                    self.warnings.push(
                        W::InverseBindNotAffine,
                        &from,
                        format!(
                            "inverse bind matrix {k} (accessor {a}; {} of {} are so) has last row {:?}, not [0, 0, 0, 1]; used as given",
                            not_affine.len(),
                            matrices.len(),
                            row.to_array()
                        ),
                    );
                }
                matrices
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let skeleton_root = match skin.skeleton {
            Some(n) => {
                let sptr = format!("{ptr}/skeleton");
                check_index(&sptr, "node", n, doc.nodes.len())?;
                match joint_of_node.get(n).copied().flatten() {
                    Some(j) => Some(j),
                    None if used => {
                        return Err(fail(
                            sptr,
                            K::Hierarchy(format!(
                                "skeleton node {n} of skin {s} is not in {scene_name}"
                            )),
                        ));
                    }
                    None => None,
                }
            }
            None => None,
        };
        if let Some(root) = skeleton_root
            && let Some(k) = joints
                .iter()
                .position(|&j| !graph.skeleton.is_ancestor_or_self(root, j))
        {
            let root_node = skin.skeleton.unwrap_or_default();
            let node = skin.joints.get(k).copied().unwrap_or_default();
            self.warnings.push(
                W::SkinSkeletonNotCommonRoot,
                format!("{ptr}/skeleton"),
                format!(
                    "skeleton node {root_node} of skin {s} is not an ancestor of joint {k} (node {node}); kept as given"
                ),
            );
        }
        Ok(Skin {
            name: skin.name.clone(),
            joints,
            inverse_bind,
            skeleton_root,
        })
    }
}

/// Refuses a rest pose whose world matrices, or joint matrices (world × inverse bind), are
/// not finite: finite values within [`super::MAX_TRANSFORM_MAGNITUDE`] can still overflow
/// when a deep hierarchy multiplies them. Computed with the runtime's own
/// [`local_to_model`] and [`joint_matrices`], so what imports has a finite rest pose there.
pub(super) fn check_rest_pose(
    skeleton: &Skeleton,
    node_of_joint: &[usize],
    skins: &[Skin],
) -> R<()> {
    let mut world = vec![Mat4::IDENTITY; skeleton.len()];
    local_to_model(skeleton, skeleton.rest_pose(), &mut world);
    if let Some(j) = world.iter().position(|m| !m.is_finite()) {
        let node = node_of_joint.get(j).copied().unwrap_or_default();
        return Err(fail(
            format!("/nodes/{node}"),
            K::NotFinite(format!(
                "the rest-pose world matrix of node {node} (its transform times its ancestors')"
            )),
        ));
    }
    let mut joint = Vec::new();
    for (s, skin) in skins.iter().enumerate() {
        if skin.joints.len() != skin.inverse_bind.len()
            || skin.joints.iter().any(|j| j.get() >= world.len())
        {
            return Err(invalid(
                format!("/skins/{s}"),
                "joints and inverse bind matrices disagree",
            ));
        }
        joint.resize(skin.joints.len(), Mat4::IDENTITY);
        joint_matrices(&world, &skin.joints, &skin.inverse_bind, &mut joint);
        if let Some(k) = joint.iter().position(|m| !m.is_finite()) {
            let node = skin
                .joints
                .get(k)
                .and_then(|j| node_of_joint.get(j.get()))
                .copied()
                .unwrap_or_default();
            return Err(fail(
                format!("/skins/{s}/inverseBindMatrices"),
                K::NotFinite(format!(
                    "skin {s} joint {k} (node {node}): the rest-pose joint matrix (world × inverse bind matrix {k})"
                )),
            ));
        }
    }
    Ok(())
}
