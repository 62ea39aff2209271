//! World-space bounds of a posed model, computed on the CPU with the reference skinning
//! (morphs, then linear blend skinning), for auto-framing. Union the bounds of a clip's
//! sampled frames to frame the whole animation.

use crate::camera::Aabb;
use glam::{Mat4, Vec3};
use puppetry_gltf::Asset;
use puppetry_rig::skinning::{apply_morph, joint_matrices, skin};

/// Bounds of every vertex of `asset` in the pose given by `joint_world` (world matrix per
/// skeleton joint) and `morph_weights` (per instance, as in [`crate::Pose`]; empty for
/// defaults). Joints outside the slice and non-finite points are skipped; a model without
/// vertices gives the bounds of its joints, and no joints [`Aabb::EMPTY`].
#[must_use]
pub fn pose_bounds(asset: &Asset, joint_world: &[Mat4], morph_weights: &[Vec<f32>]) -> Aabb {
    let mut b = Aabb::EMPTY;
    let mut morphed = Vec::new();
    let mut skinned = Vec::new();
    let mut mats = Vec::new();
    for (ii, inst) in asset.instances.iter().enumerate() {
        let Some(mesh) = asset.meshes.get(inst.mesh) else {
            continue;
        };
        let weights: &[f32] = morph_weights
            .get(ii)
            .filter(|w| !w.is_empty())
            .map(Vec::as_slice)
            .or(inst.weights.as_deref())
            .unwrap_or(&mesh.weights);
        for p in &mesh.primitives {
            let n = p.positions.len();
            let deltas: Vec<&[Vec3]> = p
                .targets
                .iter()
                .filter_map(|t| t.positions.as_deref())
                .filter(|d| d.len() == n)
                .collect();
            morphed.resize(n, Vec3::ZERO);
            if deltas.len() == p.targets.len() {
                apply_morph(&p.positions, &deltas, weights, &mut morphed);
            } else {
                morphed.copy_from_slice(&p.positions);
            }
            skinned.resize(n, Vec3::ZERO);
            let skin_data = inst
                .skin
                .and_then(|s| asset.skins.get(s))
                .zip(p.influences.as_ref())
                .filter(|(s, inf)| {
                    inf.per_vertex > 0
                        && inf.vertex_count() >= n
                        && s.joints.iter().all(|j| j.get() < joint_world.len())
                });
            match skin_data {
                Some((s, inf)) => {
                    mats.resize(s.joints.len(), Mat4::IDENTITY);
                    joint_matrices(joint_world, &s.joints, &s.inverse_bind, &mut mats);
                    skin(&mats, inf, &morphed, None, None, &mut skinned, None, None);
                }
                None => {
                    let m = joint_world
                        .get(inst.joint.get())
                        .copied()
                        .unwrap_or(Mat4::IDENTITY);
                    for (o, p) in skinned.iter_mut().zip(&morphed) {
                        *o = m.transform_point3(*p);
                    }
                }
            }
            for p in &skinned {
                b.add_point(*p);
            }
        }
    }
    if b.is_empty() {
        for m in joint_world.iter().take(asset.skeleton.len()) {
            b.add_point(m.w_axis.truncate());
        }
    }
    b
}
