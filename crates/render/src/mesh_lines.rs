//! Mesh-line layers: the wireframe and the vertex normals of the skinned mesh
//! (`shaders/mesh_lines.wgsl`). Both read the skinning pass's output and the index buffer
//! as storage buffers in the vertex stage, so they need an adapter that allows that
//! (`DownlevelFlags::VERTEX_STORAGE`: every Vulkan adapter, lavapipe included).
//!
//! ```text
//!  skinned vertices ─┐
//!  indices ──────────┴─▶ vs_lines (instance = triangle | vertex) ─▶ quads over the model
//! ```

use crate::gpu_types::GpuVertex;
use crate::shaders;
use bytemuck::{Pod, Zeroable};

/// `LineParams` in mesh_lines.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub(crate) struct GpuLineParams {
    pub wire_color: [f32; 4],
    pub normal_color: [f32; 4],
    /// x: normal length (metres); y: line width (pixels).
    pub sizes: [f32; 4],
}

/// The per-primitive bind group layout, the shared parameters, and the two pipelines
/// (wireframe, normals), compiled on first use so renders without them start no slower.
#[derive(Debug)]
pub(crate) struct MeshLines {
    /// Group 2: a primitive's skinned vertices and indices.
    pub primitive_layout: wgpu::BindGroupLayout,
    pub params: wgpu::Buffer,
    pub params_bind_group: wgpu::BindGroup,
    layout: wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    multisample: wgpu::MultisampleState,
    blend: wgpu::BlendState,
    pipelines: Option<[wgpu::RenderPipeline; 2]>,
}

fn storage(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl MeshLines {
    /// Whether the adapter can run these pipelines.
    pub fn supported(adapter_flags: wgpu::DownlevelFlags) -> bool {
        adapter_flags.contains(wgpu::DownlevelFlags::VERTEX_STORAGE)
    }

    pub fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        multisample: wgpu::MultisampleState,
        blend: wgpu::BlendState,
    ) -> Self {
        let params_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mesh lines parameters layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let primitive_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mesh lines primitive layout"),
            entries: &[storage(0), storage(1)],
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh lines parameters"),
            size: size_of::<GpuLineParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let params_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh lines parameters"),
            layout: &params_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: params.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh lines pipeline layout"),
            bind_group_layouts: &[
                Some(frame_layout),
                Some(&params_layout),
                Some(&primitive_layout),
            ],
            immediate_size: 0,
        });
        Self {
            primitive_layout,
            params,
            params_bind_group,
            layout,
            format,
            multisample,
            blend,
            pipelines: None,
        }
    }

    /// Compiles the wireframe and normals pipelines, the first time it is called; after it
    /// [`Self::built`] has them.
    pub fn ensure_pipelines(&mut self, device: &wgpu::Device, cache: Option<&wgpu::PipelineCache>) {
        let Self {
            layout,
            format,
            multisample,
            blend,
            pipelines,
            ..
        } = self;
        if pipelines.is_some() {
            return;
        }
        *pipelines = Some({
            let module = shaders::module(device, "mesh_lines");
            let pipeline = |normals: bool| {
                let constants = [("NORMALS", if normals { 1.0 } else { 0.0 })];
                let options = wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: false,
                };
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(if normals {
                        "normals pipeline"
                    } else {
                        "wireframe pipeline"
                    }),
                    layout: Some(layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_lines"),
                        compilation_options: options.clone(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: Some(crate::pass::depth_tested()),
                    multisample: *multisample,
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_lines"),
                        compilation_options: options,
                        targets: &[Some(wgpu::ColorTargetState {
                            format: *format,
                            blend: Some(*blend),
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache,
                })
            };
            [pipeline(false), pipeline(true)]
        });
    }

    /// The pipelines (wireframe, normals) once [`Self::ensure_pipelines`] has built them.
    pub fn built(&self) -> Option<&[wgpu::RenderPipeline; 2]> {
        self.pipelines.as_ref()
    }

    /// The group-2 bind group of one primitive, or `None` when it has nothing to draw
    /// (storage bindings may not be empty).
    pub fn primitive_bind_group(
        &self,
        device: &wgpu::Device,
        skinned: &wgpu::Buffer,
        vertex_count: u32,
        indices: &wgpu::Buffer,
        index_count: u32,
    ) -> Option<wgpu::BindGroup> {
        if vertex_count == 0 || index_count == 0 {
            return None;
        }
        debug_assert!(skinned.size() >= u64::from(vertex_count) * size_of::<GpuVertex>() as u64);
        Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh lines primitive"),
            layout: &self.primitive_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: skinned.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: indices.as_entire_binding(),
                },
            ],
        }))
    }
}
