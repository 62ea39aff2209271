//! The passes drawn without vertex buffers ([`BufferlessPass`]): the floor
//! (`shaders/floor.wgsl`, a grid disc with a contact shadow at the bottom of the bounds,
//! blended over the opaque draws; `vs_floor` makes its two triangles from the vertex index
//! and the frame constants' `floor` and `footprint`) and the sky (`shaders/sky.wgsl`).

use super::frame::FrameFeatures;
use super::{BLEND, depth_tested, multisample};
use crate::shaders;
use std::collections::HashMap;

/// A pass of one `shaders/NAME.wgsl` file drawn without vertex buffers (its vertices
/// from the vertex index), group 0 `frame_layout`, depth tested but not written: the floor
/// and the sky. One pipeline per set of frame switches ([`FrameFeatures`]: the override
/// constants `constants` names), built on first use.
#[derive(Debug)]
pub(crate) struct BufferlessPass {
    name: &'static str,
    entry_points: (&'static str, &'static str),
    vertices: u32,
    constants: &'static [&'static str],
    blend: Option<wgpu::BlendState>,
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    sample_count: u32,
    pipelines: HashMap<FrameFeatures, wgpu::RenderPipeline>,
    frame: FrameFeatures,
    behind: FrameFeatures,
}

impl BufferlessPass {
    /// `(name, vertex entry, fragment entry, vertex count)` of `shaders/NAME.wgsl`.
    fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        (format, sample_count): (wgpu::TextureFormat, u32),
        (name, vs, fs, vertices): (&'static str, &'static str, &'static str, u32),
        constants: &'static [&'static str],
        blend: Option<wgpu::BlendState>,
    ) -> Self {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        Self {
            name,
            entry_points: (vs, fs),
            vertices,
            constants,
            blend,
            layout,
            module: shaders::module(device, name),
            format,
            sample_count,
            pipelines: HashMap::new(),
            frame: FrameFeatures::default(),
            behind: FrameFeatures::default(),
        }
    }

    /// Builds the pipeline for this frame's switches unless it exists; [`Self::record`]
    /// draws with it.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame: FrameFeatures,
    ) {
        self.frame = frame;
        self.ensure(device, cache, frame);
    }

    /// Builds the pipeline for the switches of the scene behind transmissive surfaces
    /// ([`FrameFeatures::behind`]) unless it exists; [`Self::record_behind`] draws with
    /// it.
    pub fn prepare_behind(
        &mut self,
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame: FrameFeatures,
    ) {
        self.behind = frame;
        self.ensure(device, cache, frame);
    }

    fn ensure(
        &mut self,
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame: FrameFeatures,
    ) {
        if self.pipelines.contains_key(&frame) {
            return;
        }
        let constants = frame.constants(self.constants);
        let (vs, fs) = self.entry_points;
        let (format, samples) = frame.target(self.format, self.sample_count);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(self.name),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(depth_tested()),
            multisample: multisample(samples),
            fragment: Some(wgpu::FragmentState {
                module: &self.module,
                entry_point: Some(fs),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: self.blend,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache,
        });
        self.pipelines.insert(frame, pipeline);
    }

    /// Draws with the pipeline [`Self::prepare`] built for this frame; group 0 must
    /// already be bound.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.record_with(pass, self.frame);
    }

    /// Draws into the scene behind transmissive surfaces with the pipeline
    /// [`Self::prepare_behind`] built; group 0 must already be bound.
    pub fn record_behind(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.record_with(pass, self.behind);
    }

    fn record_with(&self, pass: &mut wgpu::RenderPass<'_>, frame: FrameFeatures) {
        if let Some(pipeline) = self.pipelines.get(&frame) {
            pass.set_pipeline(pipeline);
            pass.draw(0..self.vertices, 0..1);
        }
    }
}

impl BufferlessPass {
    /// The floor (`shaders/floor.wgsl`): a grid disc with a contact shadow at the bottom
    /// of the bounds, blended over the opaque draws, for `format` targets with
    /// `sample_count` samples; group 0 is `frame_layout`.
    pub fn floor(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        Self::new(
            device,
            frame_layout,
            (format, sample_count),
            ("floor", "vs_floor", "fs_floor", 6),
            FrameFeatures::FLOOR,
            Some(BLEND),
        )
    }

    /// The sky (`shaders/sky.wgsl`, `--background environment`): the environment map
    /// behind everything, drawn first at the far plane.
    pub fn sky(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        Self::new(
            device,
            frame_layout,
            (format, sample_count),
            ("sky", "vs_sky", "fs_sky", 3),
            FrameFeatures::SKY,
            None,
        )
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
