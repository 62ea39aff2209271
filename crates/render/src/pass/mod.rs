//! The draw passes of a frame, one module each. A pass owns its pipelines, bind group
//! layouts and per-frame buffers; `new` builds them for one colour format and sample
//! count, `prepare` (where a pass has one) uploads what the frame needs before any render
//! pass borrows the encoder, and `record` adds its commands.
//!
//! ```text
//!  frame     constants uniform + group 0 (constants, shadow map, comparison sampler)
//!  shadow    key-light depth map            (own render pass)
//!  behind    [sky], opaque without transmission, [floor] into a half-float target, its
//!            mips (own render passes; only for a model with a transmissive material)
//!  pbr       opaque + mask draws ─┐
//!  floor     grid + contact shadow├─ one main render pass, in this order
//!  pbr       blended, back to front
//!  lines     wireframe, normals   │
//!  overlay   hidden (faded), visible
//! ```
//!
//! The skinning compute pass is `crate::skinning` (recorded by `GpuModel::encode_skinning`,
//! which holds the per-primitive bind groups); the mesh-line pipelines are
//! `crate::mesh_lines`, and [`lines`] is their per-frame part.

pub(crate) mod behind;
pub(crate) mod floor;
pub(crate) mod frame;
pub(crate) mod lines;
pub(crate) mod overlay;
pub(crate) mod pbr;
pub(crate) mod shadow;

/// Straight alpha over: colour weighted by source alpha, alpha accumulated.
pub(crate) const BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::SrcAlpha,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

/// MSAA state for `count` samples (1 or 4), all samples on, no alpha to coverage.
pub(crate) fn multisample(count: u32) -> wgpu::MultisampleState {
    wgpu::MultisampleState {
        count,
        mask: !0,
        alpha_to_coverage_enabled: false,
    }
}

/// Depth tested (less or equal), not written: the passes drawn over the opaque geometry
/// (floor, sky, mesh lines).
pub(crate) fn depth_tested() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: crate::target::DEPTH_FORMAT,
        depth_write_enabled: Some(false),
        depth_compare: Some(wgpu::CompareFunction::LessEqual),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

/// A uniform buffer binding.
pub(crate) fn uniform_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A 2D texture binding, fragment stage.
pub(crate) fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A sampler binding, fragment stage.
pub(crate) fn sampler_entry(
    binding: u32,
    ty: wgpu::SamplerBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(ty),
        count: None,
    }
}
