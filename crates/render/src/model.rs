//! An [`Asset`] on the GPU: per drawn primitive its static vertex data, skinning inputs
//! and skinned output buffer; per material its constants and textures; and the per-frame
//! update that uploads joint matrices and morph weights.
//!
//! ```text
//!  Asset ──GpuModel::new──▶ validate (nothing allocated for a bad file)
//!        ─▶ materials (constants, textures, bind groups)
//!        ─▶ instances (joint and weight buffers)
//!        ─▶ primitives (triangulate, tangents, upload) ──▶ GpuModel
//!  Pose (world matrix per joint, morph weights per instance) ──write_pose──▶ joint/morph buffers
//!       (and, with set_skinning(DualQuaternion), the joints' dual quaternions)
//!  encode_skinning ──▶ one dispatch per primitive ──▶ skinned vertex buffers (world space)
//! ```
//!
//! The steps are the submodules: `validate`, `materials`, `primitives` (with `geometry`
//! for indices and tangents) and `pose`.

mod diagnostics;
mod geometry;
mod materials;
mod pose;
mod primitives;
mod validate;

pub use geometry::generate_tangents;
pub(crate) use materials::{GpuMaterialState, LayerFeatures};
pub use pose::{Pose, PoseError};
pub(crate) use primitives::{GpuInstance, GpuPrimitive, StaticAttributes};
pub use validate::UploadError;

use crate::gpu_types::GpuJointDq;
use crate::mesh_lines::MeshLines;
use crate::skinning::{self, SkinningPipeline};
use crate::texture::MipmapGenerator;
use glam::Mat4;
use puppetry_gltf::Asset;
use puppetry_rig::Skeleton;
use puppetry_rig::skinning::{JointDq, SkinningMethod};

/// An [`Asset`] uploaded to the GPU, ready to be posed and drawn by a
/// [`crate::Renderer`]. Immutable apart from the per-frame pose buffers.
#[derive(Debug)]
pub struct GpuModel {
    pub(crate) skeleton: Skeleton,
    pub(crate) skins: Vec<puppetry_gltf::Skin>,
    /// Morph weights per instance when the pose gives none (node weights, else mesh weights).
    pub(crate) default_weights: Vec<Vec<f32>>,
    pub(crate) instances: Vec<GpuInstance>,
    pub(crate) primitives: Vec<GpuPrimitive>,
    pub(crate) materials: Vec<GpuMaterialState>,
    /// The model's punctual lights and the joints that carry them
    /// (`crate::lights::placed_lights`), as the frame draws them ([`Self::set_lights`]).
    pub(crate) lights: Vec<crate::lights::PlacedLight>,
    /// Per placed light: its index into `Asset::lights`, and the file's definition.
    light_sources: Vec<(usize, puppetry_gltf::Light)>,
    scratch_joints: Vec<Mat4>,
    scratch_weights: Vec<f32>,
    scratch_dqs: Vec<JointDq>,
    scratch_gpu_dqs: Vec<GpuJointDq>,
    /// How the skinning pass blends joints ([`Self::set_skinning`]).
    skinning: SkinningMethod,
    /// The method the primitives' parameters hold now (written by `write_pose`).
    params_skinning: SkinningMethod,
    /// The joint the primitives' diagnostic buffers show (`None` until first written; see
    /// `diagnostics`).
    diagnostic_joint: Option<Option<puppetry_rig::JointIndex>>,
    /// The most non-zero weights on any vertex.
    max_influences: u32,
}

/// The shared GPU objects an upload needs from the renderer.
pub(crate) struct UploadContext<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub skinning: &'a SkinningPipeline,
    pub mipmaps: &'a MipmapGenerator,
    pub material_layout: &'a wgpu::BindGroupLayout,
    pub white: &'a wgpu::TextureView,
    pub flat_normal: &'a wgpu::TextureView,
    pub default_sampler: &'a wgpu::Sampler,
    pub mesh_lines: Option<&'a MeshLines>,
}

impl GpuModel {
    /// Draws the punctual lights with `lights` (the asset's lights with a frame's animated
    /// `KHR_animation_pointer` values, by `Asset::lights` index) from the next frame on;
    /// an empty slice, or a light it lacks: the file's own definition.
    pub fn set_lights(&mut self, lights: &[puppetry_gltf::Light]) {
        for (placed, (source, file)) in self.lights.iter_mut().zip(&self.light_sources) {
            placed.1 = lights.get(*source).unwrap_or(file).clone();
        }
    }

    pub(crate) fn new(cx: &UploadContext<'_>, asset: &Asset) -> Result<Self, UploadError> {
        validate::validate(asset)?;

        let materials = materials::upload_materials(cx, asset);
        let default_material = materials.len() - 1;

        let instances: Vec<GpuInstance> = asset
            .instances
            .iter()
            .map(|inst| primitives::upload_instance(cx.device, asset, inst))
            .collect();

        let mut primitives = Vec::new();
        for (ii, inst) in asset.instances.iter().enumerate() {
            let instance = primitives::InstanceRef {
                index: ii,
                asset: inst,
                gpu: &instances[ii],
            };
            for (pi, p) in asset.meshes[inst.mesh].primitives.iter().enumerate() {
                primitives.extend(primitives::upload_primitive(
                    cx,
                    asset,
                    &instance,
                    pi,
                    p,
                    default_material,
                )?);
            }
        }
        let max_joints = asset
            .skins
            .iter()
            .map(|s| s.joints.len())
            .max()
            .unwrap_or(0);
        let max_targets = instances.iter().map(|i| i.target_count).max().unwrap_or(0);
        let max_influences = primitives
            .iter()
            .map(|p| p.max_influences())
            .max()
            .unwrap_or(0);
        let placed = crate::lights::placed_lights(asset);
        Ok(Self {
            skeleton: asset.skeleton.clone(),
            skins: asset.skins.clone(),
            default_weights: asset
                .instances
                .iter()
                .map(|i| {
                    i.weights
                        .clone()
                        .unwrap_or_else(|| asset.meshes[i.mesh].weights.clone())
                })
                .collect(),
            instances,
            primitives,
            materials,
            lights: placed.iter().map(|(p, _)| p.clone()).collect(),
            light_sources: placed.into_iter().map(|((_, l), i)| (i, l)).collect(),
            scratch_joints: Vec::with_capacity(max_joints),
            scratch_weights: Vec::with_capacity(max_targets),
            scratch_dqs: Vec::with_capacity(max_joints),
            scratch_gpu_dqs: Vec::with_capacity(max_joints),
            skinning: SkinningMethod::Linear,
            params_skinning: SkinningMethod::Linear,
            diagnostic_joint: None,
            max_influences,
        })
    }

    /// Number of drawn primitives (instance × triangle primitive).
    #[must_use]
    pub fn primitive_count(&self) -> usize {
        self.primitives.len()
    }

    /// Number of mesh instances.
    #[must_use]
    pub fn instance_count(&self) -> usize {
        self.instances.len()
    }

    /// The skeleton the model was uploaded with.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Chooses how the skinning pass blends each vertex's joints from the next frame on:
    /// linear blend skinning (the default) or dual quaternions (as
    /// `puppetry_rig::skinning::skin_dual_quaternion`, scale and shear blended linearly
    /// first).
    pub fn set_skinning(&mut self, method: SkinningMethod) {
        self.skinning = method;
    }

    /// How the skinning pass blends joints.
    #[must_use]
    pub fn skinning(&self) -> SkinningMethod {
        self.skinning
    }

    /// Records the skinning compute pass for every primitive.
    pub(crate) fn encode_skinning(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &SkinningPipeline,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("skinning"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline.pipeline);
        for p in &self.primitives {
            pass.set_bind_group(0, &p.bind_group, &[]);
            pass.dispatch_workgroups(skinning::workgroups(p.vertex_count), 1, 1);
        }
    }

    /// The skinned vertex buffer of each drawn primitive, with its vertex count (world
    /// space, [`crate::gpu_types::GpuVertex`] layout), for readback in tests and tools.
    pub fn skinned_buffers(&self) -> impl Iterator<Item = (&wgpu::Buffer, u32)> {
        self.primitives.iter().map(|p| (&p.skinned, p.vertex_count))
    }
}
