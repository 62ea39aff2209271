//! Skins: joints (inside the imported scene) and inverse bind matrices.

use super::accessors::FLOAT;
use super::{Ctx, R, check_index, fail, invalid};
use crate::asset::Skin;
use crate::error::ImportErrorKind as K;
use glam::Mat4;
use puppetry_rig::JointIndex;

impl<'a> Ctx<'a> {
    pub(super) fn skin(
        &mut self,
        s: usize,
        used: bool,
        joint_of_node: &[Option<JointIndex>],
        scene: Option<usize>,
    ) -> R<Skin> {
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
                    log::warn!(
                        "skin {s} has joints outside {scene_name} and no node of it uses it; it is left empty"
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
                v.chunks_exact(16)
                    .take(joints.len())
                    .map(|c| {
                        let mut a = [0.0; 16];
                        a.copy_from_slice(c);
                        Mat4::from_cols_array(&a)
                    })
                    .collect()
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
        Ok(Skin {
            name: skin.name.clone(),
            joints,
            inverse_bind,
            skeleton_root,
        })
    }
}
