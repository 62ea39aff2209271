//! The PBR draws (`shaders/pbr.wgsl`): metallic-roughness shading of the skinned
//! primitives with the frame's lights and shadow map. One pipeline per variant a model
//! needs (culling, winding, blending, the material's layers and the frame's switches as
//! override constants), built on first use; the material bind group layout
//! and the default textures every upload binds in place of missing ones.
//!
//! ```text
//!  slot 0: skinned vertices (position, normal, tangent)   group 0: frame
//!  slot 1: static attributes (uv0, uv1, colour)           group 1: material
//!  slot 2: skin view data (weight, influence count, error flag)
//!  prepare: pipelines for every variant, blended draws sorted farthest first
//!  [record_behind: opaque + mask without transmission, into the scene behind]
//!  record_opaque (opaque + mask) ─▶ [floor] ─▶ record_blended (back to front)
//! ```

use super::frame::FrameFeatures;
use super::{BLEND, multisample, sampler_entry, texture_entry, uniform_entry};
use crate::camera::Camera;
use crate::model::{GpuModel, LayerFeatures, StaticAttributes};
use crate::shaders;
use crate::target::DEPTH_FORMAT;
use puppetry_gltf::AlphaMode;
use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// The skinning pass's `Vertex` (three vec4s): position, normal and tangent each start on
/// a 16-byte boundary (`vertex_attr_array!` would pack them at 0, 12 and 24, reading the
/// normal from position.w onwards).
const SKINNED_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 48,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset: 0,
            shader_location: 0,
        },
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset: 16,
            shader_location: 1,
        },
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x4,
            offset: 32,
            shader_location: 2,
        },
    ],
};

const STATIC_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: size_of::<StaticAttributes>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![3 => Float32x2, 4 => Float32x2, 5 => Float32x4],
};

/// The skin views' per-vertex `vec4` (see `crate::model` diagnostics).
const DIAGNOSTIC_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 16,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![6 => Float32x4],
};

/// What distinguishes one PBR pipeline from another.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PbrKey {
    /// Back faces culled (single-sided material).
    cull: bool,
    /// Clockwise front faces (a mirroring instance matrix).
    clockwise: bool,
    /// The layers compiled in (override constants); also whether the material is alpha
    /// blended (no depth writes, [`LayerFeatures::blended`]).
    features: LayerFeatures,
    /// The frame's switches compiled in (override constants).
    frame: FrameFeatures,
}

impl PbrKey {
    fn of(model: &GpuModel, prim: usize, frame: FrameFeatures) -> Self {
        let p = &model.primitives[prim];
        let m = &model.materials[p.material];
        Self {
            cull: !m.double_sided,
            clockwise: model.instances[p.instance].mirrored,
            features: m.features,
            frame,
        }
    }
}

/// The PBR pipelines, their layouts, the material defaults, and the frame's blend order.
#[derive(Debug)]
pub(crate) struct PbrPass {
    /// Group 1: material constants, five textures, five samplers.
    pub material_layout: wgpu::BindGroupLayout,
    /// Bound where a material has no base colour, metallic-roughness, occlusion or
    /// emissive texture.
    pub white: wgpu::TextureView,
    /// Bound where a material has no normal texture.
    pub flat_normal: wgpu::TextureView,
    /// The sampler of the default textures.
    pub default_sampler: wgpu::Sampler,
    layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    sample_count: u32,
    pipelines: HashMap<PbrKey, wgpu::RenderPipeline>,
    /// The frame switches of the frame being drawn (set by [`Self::prepare`]).
    frame: FrameFeatures,
    /// Those of its scene behind transmissive surfaces (set by [`Self::prepare_behind`]).
    behind: FrameFeatures,
    /// Blended primitives as (distance along the view direction, primitive), farthest first.
    blend_order: Vec<(f32, usize)>,
}

fn pixel(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    rgba: [u8; 4],
    label: &str,
) -> wgpu::TextureView {
    let tex = device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &rgba,
    );
    tex.create_view(&Default::default())
}

impl PbrPass {
    /// Layouts and defaults for `format` targets with `sample_count` samples; group 0 is
    /// `frame_layout`. Pipelines are built by [`Self::prepare`], for the frame's switches.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let mut material_entries = vec![uniform_entry(0, wgpu::ShaderStages::FRAGMENT)];
        let textures = crate::gpu_types::MATERIAL_TEXTURES as u32;
        material_entries.extend((1..=textures).map(|b| texture_entry(b, float)));
        // Five samplers of their own (base colour … emissive), one for the layer textures.
        material_entries.extend(
            (textures + 1..=textures + 6)
                .map(|b| sampler_entry(b, wgpu::SamplerBindingType::Filtering)),
        );
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material bind group layout"),
            entries: &material_entries,
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pbr pipeline layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let white = pixel(device, queue, [255; 4], "white texture");
        let flat_normal = pixel(device, queue, [128, 128, 255, 255], "flat normal texture");
        let default_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("default sampler"),
            ..Default::default()
        });
        Self {
            material_layout,
            white,
            flat_normal,
            default_sampler,
            layout,
            module: shaders::module(device, "pbr"),
            format,
            sample_count,
            pipelines: HashMap::new(),
            blend_order: Vec::new(),
            frame: FrameFeatures::default(),
            behind: FrameFeatures::default(),
        }
    }

    fn ensure(&mut self, device: &wgpu::Device, cache: Option<&wgpu::PipelineCache>, key: PbrKey) {
        if self.pipelines.contains_key(&key) {
            return;
        }
        let mut constants = key.features.constants();
        constants.extend(key.frame.constants(FrameFeatures::PBR));
        let (format, samples) = key.frame.target(self.format, self.sample_count);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pbr pipeline"),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[
                    Some(SKINNED_LAYOUT),
                    Some(STATIC_LAYOUT),
                    Some(DIAGNOSTIC_LAYOUT),
                ],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: if key.clockwise {
                    wgpu::FrontFace::Cw
                } else {
                    wgpu::FrontFace::Ccw
                },
                cull_mode: key.cull.then_some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(!key.features.blended()),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: multisample(samples),
            fragment: Some(wgpu::FragmentState {
                module: &self.module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: key.features.blended().then_some(BLEND),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache,
        });
        self.pipelines.insert(key, pipeline);
    }

    /// Builds the pipelines every primitive of `model` needs (with the instance winding
    /// of this frame's pose and its switches `frame`) and sorts its blended primitives
    /// farthest first from `camera`, ties in primitive order.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        model: &GpuModel,
        camera: &Camera,
        frame: FrameFeatures,
    ) {
        self.frame = frame;
        for i in 0..model.primitives.len() {
            self.ensure(device, cache, PbrKey::of(model, i, frame));
        }
        let fwd = (camera.target - camera.eye).normalize_or_zero();
        self.blend_order.clear();
        for (i, p) in model.primitives.iter().enumerate() {
            if model.materials[p.material].alpha == AlphaMode::Blend {
                let c = model.instances[p.instance].world_center;
                self.blend_order.push(((c - camera.eye).dot(fwd), i));
            }
        }
        self.blend_order
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    }

    /// Builds the pipelines of the primitives drawn into the scene behind transmissive
    /// surfaces (opaque and masked ones without transmission) for its switches `frame`
    /// ([`FrameFeatures::behind`]).
    pub fn prepare_behind(
        &mut self,
        device: &wgpu::Device,
        cache: Option<&wgpu::PipelineCache>,
        model: &GpuModel,
        frame: FrameFeatures,
    ) {
        self.behind = frame;
        for i in 0..model.primitives.len() {
            if in_behind(model, i) {
                self.ensure(device, cache, PbrKey::of(model, i, frame));
            }
        }
    }

    fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        model: &GpuModel,
        i: usize,
        frame: FrameFeatures,
    ) {
        let p = &model.primitives[i];
        pass.set_pipeline(&self.pipelines[&PbrKey::of(model, i, frame)]);
        pass.set_bind_group(1, &model.materials[p.material].bind_group, &[]);
        pass.set_vertex_buffer(0, p.skinned.slice(..));
        pass.set_vertex_buffer(1, p.attributes.slice(..));
        pass.set_vertex_buffer(2, p.diagnostic.slice(..));
        pass.set_index_buffer(p.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..p.index_count, 0, 0..1);
    }

    /// Draws the opaque and masked primitives in model order; group 0 must already be
    /// bound, and [`Self::prepare`] must have seen `model` this frame.
    pub fn record_opaque(&self, pass: &mut wgpu::RenderPass<'_>, model: &GpuModel) {
        for (i, p) in model.primitives.iter().enumerate() {
            if model.materials[p.material].alpha != AlphaMode::Blend {
                self.draw(pass, model, i, self.frame);
            }
        }
    }

    /// Draws the primitives of the scene behind transmissive surfaces in model order;
    /// group 0 must already be bound, and [`Self::prepare_behind`] must have seen `model`
    /// this frame.
    pub fn record_behind(&self, pass: &mut wgpu::RenderPass<'_>, model: &GpuModel) {
        for i in 0..model.primitives.len() {
            if in_behind(model, i) {
                self.draw(pass, model, i, self.behind);
            }
        }
    }

    /// Draws the blended primitives back to front, in the order [`Self::prepare`] found.
    pub fn record_blended(&self, pass: &mut wgpu::RenderPass<'_>, model: &GpuModel) {
        for &(_, i) in &self.blend_order {
            self.draw(pass, model, i, self.frame);
        }
    }
}

/// Whether primitive `i` is drawn into the scene behind transmissive surfaces: opaque or
/// masked, without transmission.
fn in_behind(model: &GpuModel, i: usize) -> bool {
    let m = &model.materials[model.primitives[i].material];
    m.alpha != AlphaMode::Blend && !m.features.transmissive()
}

/// Whether any primitive of `model` is transmissive (its frames draw the scene behind).
pub(crate) fn has_transmission(model: &GpuModel) -> bool {
    model
        .primitives
        .iter()
        .any(|p| model.materials[p.material].features.transmissive())
}

#[cfg(test)]
mod tests {
    use super::SKINNED_LAYOUT;
    use crate::gpu_types::GpuVertex;
    use std::mem::offset_of;

    #[test]
    fn skinned_layout_reads_the_skinning_pass_vertex() {
        assert_eq!(SKINNED_LAYOUT.array_stride, size_of::<GpuVertex>() as u64);
        let offsets: Vec<u64> = SKINNED_LAYOUT.attributes.iter().map(|a| a.offset).collect();
        assert_eq!(
            offsets,
            [
                offset_of!(GpuVertex, position) as u64,
                offset_of!(GpuVertex, normal) as u64,
                offset_of!(GpuVertex, tangent) as u64,
            ]
        );
    }
}
