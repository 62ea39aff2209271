//! The scene behind transmissive surfaces (KHR_materials_transmission), as three.js r187's
//! transmission pass draws it: before the main pass of a frame whose model has a
//! transmissive material, the background (clear colour or sky), the opaque and masked
//! primitives without transmission and the floor are drawn once more into a half-float
//! target of the frame's size — linear radiance, no exposure or tone curve
//! ([`super::frame::FrameFeatures::behind`]) — whose mip chain is then downsampled.
//! Transmissive fragments read it (group 0 binding 9) where their refracted ray leaves
//! the volume, at the level their roughness blurs to (`shaders/pbr.wgsl`).
//!
//! ```text
//!  clear ─▶ [sky] ─▶ opaque without transmission ─▶ [floor] ─▶ mips ─▶ main pass
//! ```
//!
//! Blended primitives and the line and overlay passes are not in it (three.js renders its
//! opaque list only); with a transparent background it is cleared to half-transparent
//! white, as three.js does ([`clear`]).

use crate::target::DEPTH_FORMAT;
use crate::texture::{MipmapGenerator, mip_level_count};

/// The clear colour of the scene behind for a frame on `background`: the main pass's,
/// except that a transparent background is half-transparent white (premultiplied, as the
/// target holds colour), as three.js r187 clears its transmission target when the clear
/// alpha is below 1 — so that a glass surface over nothing keeps its tint and stays
/// visible in a transparent image: the less light it lets through, the more it covers,
/// and clear glass is a faint white.
pub(crate) fn clear(background: crate::Background) -> wgpu::Color {
    match background {
        crate::Background::Transparent => wgpu::Color {
            r: 0.5,
            g: 0.5,
            b: 0.5,
            a: 0.5,
        },
        other => crate::renderer::clear_color(other),
    }
}

/// The target's format: linear radiance above 1 survives.
pub(crate) const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// 1×1 transparent black, bound where no scene behind is drawn.
pub(crate) fn empty(device: &wgpu::Device) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("no scene behind"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// Trilinear and clamped to the edges (a ray leaving the target reads its border).
pub(crate) fn sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("scene behind sampler"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    })
}

/// The target (kept while the frame size stays) and its depth buffer.
#[derive(Debug)]
pub(crate) struct Behind {
    width: u32,
    height: u32,
    /// Every level, for the main pass to sample.
    pub view: wgpu::TextureView,
    /// Level 0, drawn into.
    level0: wgpu::TextureView,
    depth: wgpu::TextureView,
    /// Per level below the first: the bind group reading the one above, the level.
    levels: Vec<(wgpu::BindGroup, wgpu::TextureView)>,
}

impl Behind {
    /// A target of `width × height` with its full mip chain.
    pub fn new(device: &wgpu::Device, mipmaps: &MipmapGenerator, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let count = mip_level_count(width, height);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("scene behind"),
            size,
            mip_level_count: count,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let depth = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("scene behind depth"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default());
        Self {
            width,
            height,
            view: texture.create_view(&wgpu::TextureViewDescriptor::default()),
            level0: texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("scene behind, level 0"),
                base_mip_level: 0,
                mip_level_count: Some(1),
                ..Default::default()
            }),
            depth,
            levels: mipmaps.levels(device, &texture, count),
        }
    }

    /// Whether it is the target for a `width × height` frame.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        (self.width, self.height) == (width, height)
    }

    /// Begins the pass drawing into level 0, cleared to `clear` (linear).
    pub fn begin<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        clear: wgpu::Color,
    ) -> wgpu::RenderPass<'e> {
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene behind"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.level0,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }

    /// Records the downsampling of the levels below the first (after the pass).
    pub fn record_mips(&self, encoder: &mut wgpu::CommandEncoder, mipmaps: &MipmapGenerator) {
        mipmaps.record_hdr(encoder, &self.levels);
    }
}
