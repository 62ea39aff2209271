//! The skinning pass: a compute pipeline (`shaders/skinning.wgsl`) that applies morph
//! targets and then linear blend skinning or dual-quaternion skinning (chosen per model by
//! [`crate::GpuModel::set_skinning`], a flag in each primitive's parameters) to each
//! primitive, writing world-space vertices into a buffer the draw passes bind as a vertex
//! buffer.
//!
//! ```text
//!  base vertices ─┐
//!  morph deltas ──┼─▶ skin_main (64 vertices / workgroup) ─▶ skinned vertices (VERTEX|STORAGE)
//!  influences ────┤
//!  joint matrices ┤  (world[joint] · inverse_bind, uploaded per frame)
//!  joint dual quaternions ┘  (the same split by puppetry_rig's JointDq; dual-quaternion only)
//! ```

use crate::shaders;

/// Workgroup size of `skin_main`.
pub const WORKGROUP_SIZE: u32 = 64;

/// The compute pipeline and its bind group layout.
#[derive(Debug)]
pub(crate) struct SkinningPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl SkinningPipeline {
    pub fn new(device: &wgpu::Device, cache: Option<&wgpu::PipelineCache>) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skinning bind group layout"),
            entries: &[
                storage(0, true),
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, true),
                storage(6, false),
                storage(7, true),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skinning pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = shaders::module(device, "skinning");
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("skinning pipeline"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("skin_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache,
        });
        Self { layout, pipeline }
    }
}

/// Number of workgroups for `vertex_count` vertices.
#[must_use]
pub(crate) fn workgroups(vertex_count: u32) -> u32 {
    vertex_count.div_ceil(WORKGROUP_SIZE)
}
