//! The key-light shadow pass (`shaders/shadow.wgsl`): the skinned positions of every
//! primitive, depth only, into a square map the main pass samples through group 0.
//!
//! ```text
//!  skinned vertices ─▶ vs_shadow (light_view_proj from the frame constants) ─▶ shadow map
//! ```
//!
//! The map is cleared every frame, so with shadows off it reads as fully lit.

use super::uniform_entry;
use crate::model::GpuModel;
use crate::shaders;
use crate::target::DEPTH_FORMAT;

/// The shadow map, its comparison sampler, and the depth-only pipeline.
#[derive(Debug)]
pub(crate) struct ShadowPass {
    /// The depth map (group 0, binding 1 of the main pass).
    pub map: wgpu::TextureView,
    size: u32,
    /// Its comparison sampler (group 0, binding 2).
    pub sampler: wgpu::Sampler,
    bind_group: wgpu::BindGroup,
    pipeline: wgpu::RenderPipeline,
}

impl ShadowPass {
    /// A `size × size` map (`size` within 1 and the device's largest 2D texture) and the
    /// pipeline, reading the light matrix from `frame_constants`.
    pub fn new(
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        size: u32,
        frame_constants: &wgpu::Buffer,
    ) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow bind group layout"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::VERTEX)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = shaders::module(device, "shadow");
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow pipeline"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 48,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 2.0,
                    clamp: 0.0,
                },
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: None,
            multiview_mask: None,
            cache,
        });
        let size = side(device, size);
        let map = map_view(device, size);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow pass bind group"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_constants.as_entire_binding(),
            }],
        });
        Self {
            map,
            size,
            sampler,
            bind_group,
            pipeline,
        }
    }

    /// Replaces the map by a `size × size` one (clamped as in [`Self::new`]) unless it has
    /// that size; whether it did (group 0 must then bind the new map:
    /// `FrameBindings::bind_shadow`).
    pub fn resize(&mut self, device: &wgpu::Device, size: u32) -> bool {
        let size = side(device, size);
        if size == self.size {
            return false;
        }
        self.map = map_view(device, size);
        self.size = size;
        true
    }

    /// Clears the map and, when `enabled`, draws every primitive of `model` into it.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, enabled: bool, model: &GpuModel) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow map"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.map,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if enabled {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            for p in &model.primitives {
                pass.set_vertex_buffer(0, p.skinned.slice(..));
                pass.set_index_buffer(p.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..p.index_count, 0, 0..1);
            }
        }
    }
}

/// `size` within 1 and the device's largest 2D texture (a fixed
/// `RendererOptions::shadow_map_size` comes from the caller).
fn side(device: &wgpu::Device, size: u32) -> u32 {
    size.clamp(1, device.limits().max_texture_dimension_2d.max(1))
}

/// A `size × size` depth map (at least 1) the shadow pass renders and group 0 samples.
fn map_view(device: &wgpu::Device, size: u32) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: size.max(1),
                height: size.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}
