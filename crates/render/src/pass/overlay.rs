//! The rig overlay pass (`shaders/overlay.wgsl`): the segments, dots and label rectangles
//! that [`build_segments`] makes from the pose, drawn as instanced quads over the model,
//! first where the model hides them (faded), then where they are visible.
//!
//! ```text
//!  Overlay + pose ─▶ build_segments (CPU) ─▶ segment buffer (grown as needed)
//!    ─▶ vs_overlay, depth Greater  (OCCLUDED = 1: faded)
//!    ─▶ vs_overlay, depth LessEqual (OCCLUDED = 0)
//!  a skin shading view ─▶ its legend (crate::legend), screen rectangles in front
//! ```
//!
//! The overlay's data types and the CPU step live in [`crate::overlay`].

use super::{BLEND, multisample};
use crate::model::{GpuModel, Pose};
use crate::overlay::{OverlaySegment, build_segments};
use crate::renderer::FrameSettings;
use crate::shaders;
use crate::target::DEPTH_FORMAT;
use glam::Mat4;

const SEGMENT_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: size_of::<OverlaySegment>() as u64,
    step_mode: wgpu::VertexStepMode::Instance,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2],
};

/// Segments a new renderer has room for before its buffer grows.
const INITIAL_SEGMENTS: u64 = 4096;

/// The two overlay pipelines (visible, hidden), the segment buffer, and the CPU scratch
/// the segments are built in.
#[derive(Debug)]
pub(crate) struct OverlayPass {
    /// `[visible, hidden]`.
    pipelines: [wgpu::RenderPipeline; 2],
    buffer: wgpu::Buffer,
    /// This frame's segments, as uploaded.
    segments: Vec<OverlaySegment>,
    /// Per skeleton joint: whether a skin uses it.
    skin_joints: Vec<bool>,
}

fn segment_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("overlay segments"),
        size,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl OverlayPass {
    /// The pipelines for `format` targets with `sample_count` samples; group 0 is
    /// `frame_layout`.
    pub fn new(
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay pipeline layout"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        let module = shaders::module(device, "overlay");
        let pipeline = |occluded: bool| {
            let constants = [("OCCLUDED", if occluded { 1.0 } else { 0.0 })];
            let options = wgpu::PipelineCompilationOptions {
                constants: &constants,
                zero_initialize_workgroup_memory: false,
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if occluded {
                    "overlay pipeline (hidden)"
                } else {
                    "overlay pipeline (visible)"
                }),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_overlay"),
                    compilation_options: options.clone(),
                    buffers: &[Some(SEGMENT_LAYOUT)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(if occluded {
                        wgpu::CompareFunction::Greater
                    } else {
                        wgpu::CompareFunction::LessEqual
                    }),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: multisample(sample_count),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_overlay"),
                    compilation_options: options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(BLEND),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache,
            })
        };
        Self {
            pipelines: [pipeline(false), pipeline(true)],
            buffer: segment_buffer(
                device,
                INITIAL_SEGMENTS * size_of::<OverlaySegment>() as u64,
            ),
            segments: Vec::new(),
            skin_joints: Vec::new(),
        }
    }

    /// Builds this frame's segments (none when no overlay layer is on) and uploads them,
    /// growing the buffer to the next power of two when they do not fit. `view_proj` and
    /// `size` (pixels) are the frame's.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        model: &GpuModel,
        pose: &Pose<'_>,
        settings: &FrameSettings<'_>,
        view_proj: Mat4,
        size: (u32, u32),
    ) {
        if settings.overlay.layers.is_none() {
            self.segments.clear();
        } else {
            self.skin_joints.clear();
            self.skin_joints.resize(model.skeleton.len(), false);
            for s in &model.skins {
                for j in &s.joints {
                    self.skin_joints[j.get()] = true;
                }
            }
            build_segments(
                &settings.overlay,
                &model.skeleton,
                pose.joint_world,
                &self.skin_joints,
                settings.bounds,
                settings.bounds.or_unit().radius() * 2.0,
                view_proj,
                size,
                &mut self.segments,
            );
        }
        let joint = settings
            .weight_joint
            .and_then(|j| model.skeleton.names().get(j.get()))
            .map(String::as_str);
        crate::legend::push_legend(
            settings.shading,
            joint,
            model.max_influences(),
            size,
            &mut self.segments,
        );
        let bytes = self.bytes();
        if bytes > self.buffer.size() {
            self.buffer = segment_buffer(device, bytes.next_power_of_two());
        }
        if bytes > 0 {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&self.segments));
        }
    }

    fn bytes(&self) -> u64 {
        (self.segments.len() * size_of::<OverlaySegment>()) as u64
    }

    /// Draws the segments [`Self::prepare`] uploaded, hidden parts first; group 0 must
    /// already be bound.
    pub fn record(&self, pass: &mut wgpu::RenderPass<'_>) {
        let count = self.segments.len() as u32;
        if count == 0 {
            return;
        }
        pass.set_vertex_buffer(0, self.buffer.slice(..self.bytes()));
        for pipeline in [&self.pipelines[1], &self.pipelines[0]] {
            pass.set_pipeline(pipeline);
            pass.draw(0..6, 0..count);
        }
    }
}
