//! One frame's pose of a model and its upload: skin joint matrices
//! (`world[joint] · inverse_bind`), morph weights, rigid instances' model matrices, and the
//! per-instance state the draws read back (mirroring, world centre).
//!
//! ```text
//!  Pose { joint_world, morph_weights } ──write_pose──▶ joint buffers, weight buffers,
//!                                                      skin params (rigid primitives)
//!  + GpuModel::set_skinning(DualQuaternion) ──────────▶ joint dual-quaternion buffers,
//!                                                      the skinning flag of skin params
//!  + GpuModel::set_materials(frame's materials) ──────▶ material constants that changed
//! ```

use super::GpuModel;
use crate::gpu_types::{GpuJointDq, GpuSkinParams, SKINNING_DUAL_QUATERNION};
use glam::{Mat4, Vec3};
use puppetry_rig::skinning::{JointDq, SkinningMethod, joint_dual_quaternions};
use thiserror::Error;

/// Why a frame's pose does not fit the model.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum PoseError {
    /// Fewer world matrices than skeleton joints.
    #[error("pose has {got} joint matrices, the skeleton has {want} joints")]
    JointCount {
        /// Matrices given.
        got: usize,
        /// Skeleton joints.
        want: usize,
    },
    /// Morph weights given for a different number of instances.
    #[error(
        "pose has morph weights for {got} instances, the model has {want} (pass none for defaults)"
    )]
    InstanceCount {
        /// Weight lists given.
        got: usize,
        /// Instances in the model.
        want: usize,
    },
    /// Materials given for a different number of materials (`GpuModel::set_materials`).
    #[error("{got} materials given, the model has {want} (pass none for the model's own)")]
    MaterialCount {
        /// Materials given.
        got: usize,
        /// Materials of the uploaded asset.
        want: usize,
    },
}

/// One frame's pose of a model.
#[derive(Clone, Copy, Debug)]
pub struct Pose<'a> {
    /// World (model) matrix of every skeleton joint, by joint index (from
    /// `puppetry_rig::local_to_model`); metres.
    pub joint_world: &'a [Mat4],
    /// Morph weights per mesh instance (index into `Asset::instances`). Empty: the mesh's
    /// default weights for every instance; an empty list for one instance: its defaults.
    pub morph_weights: &'a [Vec<f32>],
}

impl GpuModel {
    /// Uploads one frame's joint matrices, morph weights and rigid instance matrices.
    ///
    /// # Errors
    /// A pose that does not fit the model.
    pub(crate) fn write_pose(
        &mut self,
        queue: &wgpu::Queue,
        pose: &Pose<'_>,
    ) -> Result<(), PoseError> {
        if pose.joint_world.len() < self.skeleton.len() {
            return Err(PoseError::JointCount {
                got: pose.joint_world.len(),
                want: self.skeleton.len(),
            });
        }
        if !pose.morph_weights.is_empty() && pose.morph_weights.len() != self.instances.len() {
            return Err(PoseError::InstanceCount {
                got: pose.morph_weights.len(),
                want: self.instances.len(),
            });
        }
        for (ii, inst) in self.instances.iter_mut().enumerate() {
            let world = pose.joint_world[inst.joint];
            if let Some(s) = inst.skin {
                let skin = &self.skins[s];
                self.scratch_joints.clear();
                self.scratch_joints.extend(
                    skin.joints
                        .iter()
                        .zip(&skin.inverse_bind)
                        .map(|(j, ib)| pose.joint_world[j.get()] * *ib),
                );
                queue.write_buffer(
                    &inst.joint_buffer,
                    0,
                    bytemuck::cast_slice(&self.scratch_joints),
                );
                if self.skinning == SkinningMethod::DualQuaternion {
                    self.scratch_dqs
                        .resize(self.scratch_joints.len(), JointDq::IDENTITY);
                    joint_dual_quaternions(&self.scratch_joints, &mut self.scratch_dqs);
                    self.scratch_gpu_dqs.clear();
                    self.scratch_gpu_dqs
                        .extend(self.scratch_dqs.iter().map(GpuJointDq::from));
                    queue.write_buffer(
                        &inst.joint_dq_buffer,
                        0,
                        bytemuck::cast_slice(&self.scratch_gpu_dqs),
                    );
                }
                let n = skin.joints.len().max(1) as f32;
                inst.world_center = skin
                    .joints
                    .iter()
                    .map(|j| pose.joint_world[j.get()].w_axis.truncate())
                    .sum::<Vec3>()
                    / n;
                inst.mirrored = false;
            } else {
                inst.world_center = world.transform_point3(inst.local_center);
                inst.mirrored = world.determinant() < 0.0;
            }
            if inst.target_count > 0 {
                let given = pose.morph_weights.get(ii).filter(|w| !w.is_empty());
                let defaults = &self.default_weights[ii];
                let src = given.unwrap_or(defaults);
                self.scratch_weights.clear();
                self.scratch_weights
                    .extend((0..inst.target_count).map(|t| src.get(t).copied().unwrap_or(0.0)));
                queue.write_buffer(
                    &inst.weight_buffer,
                    0,
                    bytemuck::cast_slice(&self.scratch_weights),
                );
            }
        }
        if self.params_skinning != self.skinning {
            let flag = match self.skinning {
                SkinningMethod::Linear => 0,
                SkinningMethod::DualQuaternion => SKINNING_DUAL_QUATERNION,
            };
            for p in self.primitives.iter().filter(|p| p.skinned_by_joints) {
                queue.write_buffer(
                    &p.params,
                    std::mem::offset_of!(GpuSkinParams, skinning) as u64,
                    bytemuck::bytes_of(&flag),
                );
            }
            self.params_skinning = self.skinning;
        }
        for p in &self.primitives {
            if !p.skinned_by_joints {
                let world = pose.joint_world[self.instances[p.instance].joint];
                queue.write_buffer(&p.params, 0, bytemuck::cast_slice(&world.to_cols_array()));
            }
        }
        self.write_materials(queue);
        Ok(())
    }
}
