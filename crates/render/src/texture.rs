//! Material textures: RGBA8 images uploaded with a full mip chain generated on the GPU
//! (`shaders/mipmap.wgsl`, one render pass per level, each sampling the level above with a
//! linear filter), and glTF samplers mapped to wgpu samplers.

use crate::shaders;
use puppetry_gltf::{Filter, Image, Sampler, Wrap};

/// Mip levels of a full chain for a `width × height` image.
#[must_use]
pub fn mip_level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Downsampling pipelines, one per colour format used by material textures, and one for
/// the half-float scene behind transmissive surfaces.
#[derive(Debug)]
pub(crate) struct MipmapGenerator {
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    srgb: wgpu::RenderPipeline,
    linear: wgpu::RenderPipeline,
    hdr: wgpu::RenderPipeline,
}

impl MipmapGenerator {
    pub fn new(device: &wgpu::Device, cache: Option<&wgpu::PipelineCache>) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mipmap bind group layout"),
            entries: &[
                crate::pass::texture_entry(0, wgpu::TextureSampleType::Float { filterable: true }),
                crate::pass::sampler_entry(1, wgpu::SamplerBindingType::Filtering),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mipmap pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = shaders::module(device, "mipmap");
        let make = |format: wgpu::TextureFormat, label: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pl),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_downsample"),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache,
            })
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("mipmap sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            srgb: make(
                wgpu::TextureFormat::Rgba8UnormSrgb,
                "mipmap pipeline (sRGB)",
            ),
            linear: make(wgpu::TextureFormat::Rgba8Unorm, "mipmap pipeline (linear)"),
            hdr: make(crate::pass::behind::FORMAT, "mipmap pipeline (half float)"),
            layout,
            sampler,
        }
    }

    /// Uploads `image` as a mipmapped texture and returns its view.
    pub fn upload(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &Image,
        srgb: bool,
    ) -> wgpu::TextureView {
        let format = if srgb {
            wgpu::TextureFormat::Rgba8UnormSrgb
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        };
        let levels = mip_level_count(image.width, image.height);
        let size = wgpu::Extent3d {
            width: image.width,
            height: image.height,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(&image.name),
            size,
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &image.rgba8,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(image.width * 4),
                rows_per_image: Some(image.height),
            },
            size,
        );
        if levels > 1 {
            let pipeline = if srgb { &self.srgb } else { &self.linear };
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mipmap generation"),
            });
            self.record(&mut enc, pipeline, &self.levels(device, &texture, levels));
            queue.submit([enc.finish()]);
        }
        texture.create_view(&wgpu::TextureViewDescriptor::default())
    }

    /// For each level of `texture` below the first (of `levels`): the bind group that
    /// samples the level above, and the level's view to draw into.
    pub fn levels(
        &self,
        device: &wgpu::Device,
        texture: &wgpu::Texture,
        levels: u32,
    ) -> Vec<(wgpu::BindGroup, wgpu::TextureView)> {
        let view_of = |level: u32| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("mip level"),
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        (1..levels)
            .map(|level| {
                let src = view_of(level - 1);
                let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("mipmap bind group"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&src),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                    ],
                });
                (bg, view_of(level))
            })
            .collect()
    }

    /// Records the downsampling of every level in `levels` (from [`Self::levels`]) of a
    /// half-float texture (the scene behind transmissive surfaces).
    pub fn record_hdr(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        levels: &[(wgpu::BindGroup, wgpu::TextureView)],
    ) {
        self.record(encoder, &self.hdr, levels);
    }

    fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &wgpu::RenderPipeline,
        levels: &[(wgpu::BindGroup, wgpu::TextureView)],
    ) {
        for (bg, dst) in levels {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mipmap level"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: dst,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

fn address(w: Wrap) -> wgpu::AddressMode {
    match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

fn filter(f: Filter) -> wgpu::FilterMode {
    match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

/// The wgpu sampler for a glTF sampler. Without a mipmap filter only level 0 is read.
pub(crate) fn sampler(device: &wgpu::Device, s: &Sampler) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: address(s.wrap_s),
        address_mode_v: address(s.wrap_t),
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: filter(s.mag),
        min_filter: filter(s.min),
        mipmap_filter: match s.mipmap {
            Some(Filter::Linear) => wgpu::MipmapFilterMode::Linear,
            _ => wgpu::MipmapFilterMode::Nearest,
        },
        lod_min_clamp: 0.0,
        lod_max_clamp: if s.mipmap.is_some() { 32.0 } else { 0.0 },
        compare: None,
        anisotropy_clamp: 1,
        border_color: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_chain_lengths() {
        assert_eq!(mip_level_count(1, 1), 1);
        assert_eq!(mip_level_count(2, 1), 2);
        assert_eq!(mip_level_count(256, 256), 9);
        assert_eq!(mip_level_count(300, 20), 9);
        assert_eq!(mip_level_count(1024, 2048), 12);
    }
}
