//! The floor (`shaders/floor.wgsl`): a grid disc with a contact shadow at the bottom of
//! the bounds, blended over the opaque draws. No vertex buffers: `vs_floor` makes its two
//! triangles from the vertex index and the frame constants' `floor` and `footprint`.

use super::{BLEND, multisample};
use crate::shaders;
use crate::target::DEPTH_FORMAT;

/// The floor pipeline.
#[derive(Debug)]
pub(crate) struct FloorPass {
    pipeline: wgpu::RenderPipeline,
}

/// A pipeline of one `shaders/NAME.wgsl` pass drawn without vertex buffers (its vertices
/// from the vertex index), group 0 `frame_layout`, depth tested but not written: the floor
/// and the sky.
#[allow(clippy::too_many_arguments)]
fn bufferless_pipeline(
    device: &wgpu::Device,
    cache: Option<&wgpu::PipelineCache>,
    frame_layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    sample_count: u32,
    name: &str,
    (vs, fs): (&str, &str),
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(name),
        bind_group_layouts: &[Some(frame_layout)],
        immediate_size: 0,
    });
    let module = shaders::module(device, name);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(name),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: multisample(sample_count),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache,
    })
}

impl FloorPass {
    /// The pipeline for `format` targets with `sample_count` samples; group 0 is
    /// `frame_layout`.
    pub fn new(
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let pipeline = bufferless_pipeline(
            device,
            cache,
            frame_layout,
            format,
            sample_count,
            "floor",
            ("vs_floor", "fs_floor"),
            Some(BLEND),
        );
        Self { pipeline }
    }

    /// Draws the floor; group 0 must already be bound.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..6, 0..1);
    }
}

/// The sky (`shaders/sky.wgsl`, `--background environment`): the environment map behind
/// everything, drawn first at the far plane, no depth writes.
#[derive(Debug)]
pub(crate) struct SkyPass {
    pipeline: wgpu::RenderPipeline,
}

impl SkyPass {
    /// The pipeline for `format` targets with `sample_count` samples; group 0 is
    /// `frame_layout`.
    pub fn new(
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let pipeline = bufferless_pipeline(
            device,
            cache,
            frame_layout,
            format,
            sample_count,
            "sky",
            ("vs_sky", "fs_sky"),
            None,
        );
        Self { pipeline }
    }

    /// Draws the sky; group 0 must already be bound.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..3, 0..1);
    }
}

/// Grid cell size for a model of this radius: a power of ten metres, a few cells across.
pub(crate) fn grid_cell(radius: f32) -> f32 {
    let r = radius.max(1e-3);
    10f32.powf((r * 0.5).log10().floor())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_cells_are_powers_of_ten() {
        assert_eq!(grid_cell(1.0), 0.1);
        assert_eq!(grid_cell(2.0), 1.0);
        assert_eq!(grid_cell(30.0), 10.0);
    }
}
