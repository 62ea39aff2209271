//! The per-frame part of the mesh-line layers (wireframe, normals): their parameters and
//! their draws, over the pipelines and per-primitive bind groups of [`MeshLines`].
//!
//! ```text
//!  layers on? ─▶ adapter supports them? ─▶ parameters (colours, normal length, width)
//!    ─▶ pipelines (built on first use) ─▶ wireframe: 18 vertices × triangle
//!                                       ─▶ normals:    6 vertices × vertex
//! ```

use crate::mesh_lines::{GpuLineParams, MeshLines};
use crate::model::GpuModel;
use crate::overlay::OverlayLayers;
use crate::renderer::RenderError;

/// [`MeshLines`] when the adapter can draw them.
#[derive(Debug)]
pub(crate) struct LinesPass {
    lines: Option<MeshLines>,
}

impl LinesPass {
    /// The mesh-line resources when `adapter_flags` allow them (see
    /// [`MeshLines::supported`]); group 0 is `frame_layout`.
    pub fn new(
        device: &wgpu::Device,
        adapter_flags: wgpu::DownlevelFlags,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let lines = MeshLines::supported(adapter_flags).then(|| {
            MeshLines::new(
                device,
                frame_layout,
                format,
                super::multisample(sample_count),
                super::BLEND,
            )
        });
        Self { lines }
    }

    /// The resources uploads bind each primitive's skinned vertices and indices with;
    /// `None` on an adapter without them.
    pub fn mesh_lines(&self) -> Option<&MeshLines> {
        self.lines.as_ref()
    }

    /// Writes this frame's parameters and builds the pipelines, when `layers` shows
    /// wireframe or normals. `radius` is the bounds' (normal length is 2.5 % of it);
    /// `height` the target's in pixels (lines are 1 pixel wide per 384).
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] when those layers are on and the adapter cannot draw
    /// them.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        cache: Option<&wgpu::PipelineCache>,
        layers: OverlayLayers,
        radius: f32,
        height: u32,
    ) -> Result<(), RenderError> {
        if !(layers.wireframe || layers.normals) {
            return Ok(());
        }
        let lines = self.lines.as_mut().ok_or(RenderError::Unsupported(
            "the wireframe and normals layers need an adapter that reads storage buffers \
             in vertex shaders (any Vulkan adapter, lavapipe included; not wgpu's GL backend)",
        ))?;
        let params = GpuLineParams {
            wire_color: [0.0, 0.0, 0.0, 0.45],
            normal_color: [0.15, 0.85, 1.0, 1.0],
            sizes: [radius * 0.025, (height as f32 / 384.0).max(1.0), 0.0, 0.0],
        };
        queue.write_buffer(&lines.params, 0, bytemuck::bytes_of(&params));
        lines.ensure_pipelines(device, cache);
        Ok(())
    }

    /// Draws the layers of `layers` that are on, for every primitive of `model` that has
    /// lines; group 0 must already be bound. Uses groups 1 and 2.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>, layers: OverlayLayers, model: &GpuModel) {
        if !(layers.wireframe || layers.normals) {
            return;
        }
        let Some(lines) = &self.lines else {
            return;
        };
        let Some(pipelines) = lines.built() else {
            return;
        };
        pass.set_bind_group(1, &lines.params_bind_group, &[]);
        for (on, pipeline, normals) in [
            (layers.wireframe, &pipelines[0], false),
            (layers.normals, &pipelines[1], true),
        ] {
            if !on {
                continue;
            }
            pass.set_pipeline(pipeline);
            for p in &model.primitives {
                if let Some(group) = &p.lines {
                    pass.set_bind_group(2, group, &[]);
                    if normals {
                        pass.draw(0..6, 0..p.vertex_count);
                    } else {
                        pass.draw(0..18, 0..p.index_count / 3);
                    }
                }
            }
        }
    }
}
