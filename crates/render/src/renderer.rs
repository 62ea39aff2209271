//! The renderer: pipelines for one colour format and sample count, and the frame.
//!
//! ```text
//!  write_pose ─▶ skinning (compute) ─▶ shadow map (key light, depth only)
//!    ─▶ main pass: opaque + mask ─▶ floor (blended) ─▶ blend, back to front
//!                  ─▶ overlay where hidden (faded) ─▶ overlay where visible
//!    ─▶ [MSAA resolve] ─▶ target view (offscreen texture or window surface)
//! ```
//! [`Renderer::encode`] records all of it into a caller's encoder for any `TextureView`
//! of the renderer's format (the viewer's surface); [`Renderer::render`] does it for an
//! [`OffscreenTarget`] and reads the pixels back.

use crate::camera::{Aabb, Camera};
use crate::device::{AdapterInfo, Gpu};
use crate::gpu_types::{GpuFrame, GpuMaterial};
use crate::mesh_lines::{GpuLineParams, MeshLines};
use crate::model::{GpuModel, Pose, PoseError, StaticAttributes, UploadContext, UploadError};
use crate::overlay::{Overlay, OverlaySegment, build_segments};
use crate::shaders;
use crate::skinning::SkinningPipeline;
use crate::target::{
    Attachments, DEPTH_FORMAT, OFFSCREEN_FORMAT, OffscreenTarget, RgbaImage, TargetError,
};
use crate::texture::MipmapGenerator;
use glam::{Mat4, Vec3};
use puppetry_gltf::AlphaMode;
use std::collections::HashMap;
use std::path::PathBuf;
use thiserror::Error;
use wgpu::util::DeviceExt;

/// How a renderer is set up; fixed for its lifetime.
#[derive(Clone, Debug, PartialEq)]
pub struct RendererOptions {
    /// Colour format of the targets it draws into (offscreen: `Rgba8UnormSrgb`; a window
    /// surface: whatever the surface prefers). Non-sRGB formats get the encoding in the
    /// shader.
    pub format: wgpu::TextureFormat,
    /// MSAA samples: 1 or 4.
    pub sample_count: u32,
    /// Side of the square shadow map in texels.
    pub shadow_map_size: u32,
    /// Folder of the on-disk pipeline cache (Vulkan only; see
    /// [`Renderer::save_pipeline_cache`]); `None` for none. [`default_pipeline_cache_dir`]
    /// is the usual choice for a command-line program.
    pub pipeline_cache_dir: Option<PathBuf>,
}

/// `$XDG_CACHE_HOME/puppetry`, else `$HOME/.cache/puppetry`.
#[must_use]
pub fn default_pipeline_cache_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("puppetry"))
}

impl Default for RendererOptions {
    fn default() -> Self {
        Self {
            format: OFFSCREEN_FORMAT,
            sample_count: 1,
            shadow_map_size: 1024,
            pipeline_cache_dir: None,
        }
    }
}

/// What is behind the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// An sRGB colour with alpha, each 0–1 (as written in the PNG: 0.5 grey → 128).
    Color([f32; 4]),
    /// Alpha 0 wherever nothing is drawn.
    Transparent,
}

impl Default for Background {
    fn default() -> Self {
        Self::Color([0.16, 0.17, 0.19, 1.0])
    }
}

/// A background that could not be parsed.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("bad background {0:?}: use R,G,B[,A] with 0-1 sRGB values, or `transparent`")]
pub struct BackgroundParseError(pub String);

impl std::str::FromStr for Background {
    type Err = BackgroundParseError;

    /// `transparent`, or `R,G,B` / `R,G,B,A` with 0–1 sRGB values (alpha defaults to 1).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || BackgroundParseError(s.to_string());
        if s.trim().eq_ignore_ascii_case("transparent") {
            return Ok(Self::Transparent);
        }
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>().map_err(|_| err()))
            .collect::<Result<_, _>>()?;
        if !(3..=4).contains(&v.len()) || v.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(err());
        }
        Ok(Self::Color([
            v[0],
            v[1],
            v[2],
            v.get(3).copied().unwrap_or(1.0),
        ]))
    }
}

/// Everything about one frame except the pose: camera, bounds, background, floor, overlay.
#[derive(Clone, Copy, Debug)]
pub struct FrameSettings<'a> {
    /// The camera.
    pub camera: Camera,
    /// World-space bounds of the posed model (for a clip: over all its frames, so the floor
    /// and shadow do not move). Places the floor, fits the shadow map, sets near/far.
    pub bounds: Aabb,
    /// Background.
    pub background: Background,
    /// Draw the floor (grid and contact shadow) at the bottom of `bounds`.
    pub floor: bool,
    /// Key-light shadows.
    pub shadows: bool,
    /// Exposure multiplier before tone mapping (1 = neutral).
    pub exposure: f32,
    /// The rig overlay.
    pub overlay: Overlay<'a>,
}

impl<'a> FrameSettings<'a> {
    /// Defaults for a camera and bounds: default background, floor and shadows on,
    /// exposure 1, no overlay.
    #[must_use]
    pub fn new(camera: Camera, bounds: Aabb) -> Self {
        Self {
            camera,
            bounds,
            background: Background::default(),
            floor: true,
            shadows: true,
            exposure: 1.0,
            overlay: Overlay::default(),
        }
    }
}

/// Why a frame could not be rendered.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The pose does not fit the model.
    #[error(transparent)]
    Pose(#[from] PoseError),
    /// The target is unusable or could not be read.
    #[error(transparent)]
    Target(#[from] TargetError),
    /// The frame asks for something this adapter cannot draw.
    #[error("{0}")]
    Unsupported(&'static str),
    /// The target's format is not the renderer's.
    #[error("target format {target:?} differs from the renderer's {renderer:?}")]
    Format {
        /// The target's format.
        target: wgpu::TextureFormat,
        /// The renderer's.
        renderer: wgpu::TextureFormat,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PbrKey {
    cull: bool,
    clockwise: bool,
    blend: bool,
}

/// Draws [`GpuModel`]s into targets of one format and sample count.
#[derive(Debug)]
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: AdapterInfo,
    options: RendererOptions,
    cache: Option<wgpu::PipelineCache>,
    cache_file: Option<PathBuf>,
    skinning: SkinningPipeline,
    mipmaps: MipmapGenerator,
    material_layout: wgpu::BindGroupLayout,
    pbr_layout: wgpu::PipelineLayout,
    pbr_module: wgpu::ShaderModule,
    pbr: HashMap<PbrKey, wgpu::RenderPipeline>,
    shadow_pipeline: wgpu::RenderPipeline,
    floor_pipeline: wgpu::RenderPipeline,
    overlay_pipelines: [wgpu::RenderPipeline; 2],
    mesh_lines: Option<MeshLines>,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    shadow_bind_group: wgpu::BindGroup,
    shadow_view: wgpu::TextureView,
    white: wgpu::TextureView,
    flat_normal: wgpu::TextureView,
    default_sampler: wgpu::Sampler,
    attachments: Option<Attachments>,
    overlay_buffer: wgpu::Buffer,
    overlay_scratch: Vec<OverlaySegment>,
    skin_joint_scratch: Vec<bool>,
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

const SKINNED_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 48,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
};

const STATIC_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: size_of::<StaticAttributes>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![3 => Float32x2, 4 => Float32x2, 5 => Float32x4],
};

const OVERLAY_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: size_of::<OverlaySegment>() as u64,
    step_mode: wgpu::VertexStepMode::Instance,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2],
};

fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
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

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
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

fn sampler_entry(binding: u32, ty: wgpu::SamplerBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(ty),
        count: None,
    }
}

/// Straight alpha over: colour weighted by source alpha, alpha accumulated.
const BLEND: wgpu::BlendState = wgpu::BlendState {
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

/// sRGB-encoded 0–1 value to linear.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl Renderer {
    /// Creates the pipelines on `gpu`'s device.
    ///
    /// # Errors
    /// [`TargetError::BadSampleCount`] for a sample count other than 1 or 4.
    pub fn new(gpu: &Gpu, options: &RendererOptions) -> Result<Self, TargetError> {
        if options.sample_count != 1 && options.sample_count != 4 {
            return Err(TargetError::BadSampleCount(options.sample_count));
        }
        let device = gpu.device.clone();
        let queue = gpu.queue.clone();
        let cache_file = options
            .pipeline_cache_dir
            .as_ref()
            .zip(wgpu::util::pipeline_cache_key(&gpu.adapter.get_info()))
            .map(|(dir, key)| dir.join(key));
        let cache_obj = match &cache_file {
            Some(file) if device.features().contains(wgpu::Features::PIPELINE_CACHE) => {
                let data = std::fs::read(file).ok();
                // SAFETY: the data can only come from `save_pipeline_cache`, i.e. from
                // `PipelineCache::get_data` of an adapter with the same cache key; wgpu
                // checks its header against this device and, with `fallback`, starts an
                // empty cache when it does not match.
                Some(unsafe {
                    device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                        label: Some("puppetry pipeline cache"),
                        data: data.as_deref(),
                        fallback: true,
                    })
                })
            }
            _ => None,
        };
        let cache = cache_obj.as_ref();
        let skinning = SkinningPipeline::new(&device, cache);
        let mipmaps = MipmapGenerator::new(&device, cache);
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let mut material_entries = vec![uniform_entry(0, wgpu::ShaderStages::FRAGMENT)];
        material_entries.extend((1..=5).map(|b| texture_entry(b, float)));
        material_entries
            .extend((6..=10).map(|b| sampler_entry(b, wgpu::SamplerBindingType::Filtering)));
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material bind group layout"),
            entries: &material_entries,
        });
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame bind group layout"),
            entries: &[
                uniform_entry(0, vf),
                texture_entry(1, wgpu::TextureSampleType::Depth),
                sampler_entry(2, wgpu::SamplerBindingType::Comparison),
            ],
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow bind group layout"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::VERTEX)],
        });
        let pbr_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pbr pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let frame_only_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("frame-only pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout)],
            immediate_size: 0,
        });
        let shadow_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow pipeline layout"),
            bind_group_layouts: &[Some(&shadow_layout)],
            immediate_size: 0,
        });
        let multisample = wgpu::MultisampleState {
            count: options.sample_count,
            mask: !0,
            alpha_to_coverage_enabled: false,
        };

        let shadow_module = shaders::module(&device, "shadow");
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow pipeline"),
            layout: Some(&shadow_pl),
            vertex: wgpu::VertexState {
                module: &shadow_module,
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

        let floor_module = shaders::module(&device, "floor");
        let floor_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("floor pipeline"),
            layout: Some(&frame_only_layout),
            vertex: wgpu::VertexState {
                module: &floor_module,
                entry_point: Some("vs_floor"),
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
            multisample,
            fragment: Some(wgpu::FragmentState {
                module: &floor_module,
                entry_point: Some("fs_floor"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: options.format,
                    blend: Some(BLEND),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache,
        });

        let overlay_module = shaders::module(&device, "overlay");
        let overlay_pipeline = |occluded: bool| {
            let constants = [("OCCLUDED", if occluded { 1.0 } else { 0.0 })];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if occluded {
                    "overlay pipeline (hidden)"
                } else {
                    "overlay pipeline (visible)"
                }),
                layout: Some(&frame_only_layout),
                vertex: wgpu::VertexState {
                    module: &overlay_module,
                    entry_point: Some("vs_overlay"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    buffers: &[Some(OVERLAY_LAYOUT)],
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
                multisample,
                fragment: Some(wgpu::FragmentState {
                    module: &overlay_module,
                    entry_point: Some("fs_overlay"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: options.format,
                        blend: Some(BLEND),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache,
            })
        };
        let overlay_pipelines = [overlay_pipeline(false), overlay_pipeline(true)];

        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame constants"),
            size: size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shadow_view = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: options.shadow_map_size.max(1),
                    height: options.shadow_map_size.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame bind group"),
            layout: &frame_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow pass bind group"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let white = pixel(&device, &queue, [255; 4], "white texture");
        let flat_normal = pixel(&device, &queue, [128, 128, 255, 255], "flat normal texture");
        let default_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("default sampler"),
            ..Default::default()
        });
        let overlay_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("overlay segments"),
            size: 4096 * size_of::<OverlaySegment>() as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mesh_lines = MeshLines::supported(gpu.adapter.get_downlevel_capabilities().flags)
            .then(|| MeshLines::new(&device, &frame_layout, options.format, multisample, BLEND));
        let pbr_module = shaders::module(&device, "pbr");
        let mut r = Self {
            device,
            queue,
            info: gpu.info.clone(),
            options: options.clone(),
            cache: cache_obj,
            cache_file,
            skinning,
            mipmaps,
            material_layout,
            pbr_layout,
            pbr_module,
            pbr: HashMap::new(),
            shadow_pipeline,
            floor_pipeline,
            overlay_pipelines,
            mesh_lines,
            frame_buffer,
            frame_bind_group,
            shadow_bind_group,
            shadow_view,
            white,
            flat_normal,
            default_sampler,
            attachments: None,
            overlay_buffer,
            overlay_scratch: Vec::new(),
            skin_joint_scratch: Vec::new(),
            blend_order: Vec::new(),
        };
        // The common case up front: single-sided opaque.
        r.ensure_pbr(PbrKey {
            cull: true,
            clockwise: false,
            blend: false,
        });
        Ok(r)
    }

    /// Writes the pipeline cache to its file (atomically, via a temporary file), when
    /// [`RendererOptions::pipeline_cache_dir`] is set and the backend supports caching.
    /// Returns whether a file was written.
    ///
    /// # Errors
    /// File system errors.
    pub fn save_pipeline_cache(&self) -> std::io::Result<bool> {
        let (Some(cache), Some(file)) = (&self.cache, &self.cache_file) else {
            return Ok(false);
        };
        let Some(data) = cache.get_data() else {
            return Ok(false);
        };
        if let Some(dir) = file.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = file.with_extension("tmp");
        std::fs::write(&tmp, &data)?;
        std::fs::rename(&tmp, file)?;
        Ok(true)
    }

    /// The adapter the renderer draws with.
    #[must_use]
    pub fn adapter_info(&self) -> &AdapterInfo {
        &self.info
    }

    /// The options it was created with.
    #[must_use]
    pub fn options(&self) -> &RendererOptions {
        &self.options
    }

    /// The device.
    #[must_use]
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    #[must_use]
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Uploads an asset: validates it, then creates its buffers, textures (with mipmaps)
    /// and bind groups.
    ///
    /// # Errors
    /// [`UploadError`] naming the first bad mesh, primitive, reference or image.
    pub fn upload(&self, asset: &puppetry_gltf::Asset) -> Result<GpuModel, UploadError> {
        GpuModel::new(
            &UploadContext {
                device: &self.device,
                queue: &self.queue,
                skinning: &self.skinning,
                mipmaps: &self.mipmaps,
                material_layout: &self.material_layout,
                white: &self.white,
                flat_normal: &self.flat_normal,
                default_sampler: &self.default_sampler,
                mesh_lines: self.mesh_lines.as_ref(),
            },
            asset,
        )
    }

    fn ensure_pbr(&mut self, key: PbrKey) {
        if self.pbr.contains_key(&key) {
            return;
        }
        let pipeline = self
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("pbr pipeline"),
                layout: Some(&self.pbr_layout),
                vertex: wgpu::VertexState {
                    module: &self.pbr_module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(SKINNED_LAYOUT), Some(STATIC_LAYOUT)],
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
                    depth_write_enabled: Some(!key.blend),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: self.options.sample_count,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.pbr_module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.options.format,
                        blend: key.blend.then_some(BLEND),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: self.cache.as_ref(),
            });
        self.pbr.insert(key, pipeline);
    }

    fn key_of(model: &GpuModel, prim: usize) -> PbrKey {
        let p = &model.primitives[prim];
        let m = &model.materials[p.material];
        PbrKey {
            cull: !m.double_sided,
            clockwise: model.instances[p.instance].mirrored,
            blend: m.alpha == AlphaMode::Blend,
        }
    }

    fn frame_constants(&self, settings: &FrameSettings<'_>, width: u32, height: u32) -> GpuFrame {
        let aspect = width as f32 / height as f32;
        let bounds = settings.bounds.or_unit();
        let radius = bounds.radius();
        let center = bounds.center();
        let floor_radius = radius * 2.5;
        let mut visible = bounds;
        if settings.floor {
            let c = Vec3::new(center.x, bounds.min.y, center.z);
            visible.add_point(c - Vec3::new(floor_radius, 0.0, floor_radius));
            visible.add_point(c + Vec3::new(floor_radius, 0.0, floor_radius));
        }
        let cam = &settings.camera;
        let view_proj = cam.view_proj(aspect, visible);
        let fwd = (cam.target - cam.eye).normalize_or_zero();
        // Lights follow the camera around the vertical axis so any preset reads well:
        // key from above, front-left; fill from the right, lower.
        let flat_fwd = Vec3::new(fwd.x, 0.0, fwd.z)
            .try_normalize()
            .unwrap_or(Vec3::NEG_Z);
        let right = flat_fwd.cross(Vec3::Y);
        let key_dir = (Vec3::Y * 1.6 - flat_fwd * 0.9 - right * 0.7).normalize();
        let fill_dir = (Vec3::Y * 0.3 - flat_fwd * 0.6 + right * 1.0).normalize();
        let light_eye = center + key_dir * radius * 2.0;
        let up = if key_dir.cross(Vec3::Y).length_squared() < 1e-6 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        let light_view = Mat4::look_at_rh(light_eye, center, up);
        let r = radius * 1.05;
        let light_proj = Mat4::orthographic_rh(-r, r, -r, r, 0.0, radius * 4.0);
        let exposure = if settings.exposure.is_finite() && settings.exposure > 0.0 {
            settings.exposure
        } else {
            1.0
        };
        let (ext, foot) = (bounds.max - bounds.min, center);
        GpuFrame {
            view_proj: view_proj.to_cols_array_2d(),
            light_view_proj: (light_proj * light_view).to_cols_array_2d(),
            eye: cam
                .eye
                .extend(match cam.projection {
                    crate::camera::Projection::Perspective { .. } => 1.0,
                    crate::camera::Projection::Orthographic { .. } => 0.0,
                })
                .to_array(),
            view_dir: fwd.extend(0.0).to_array(),
            key_dir: key_dir.extend(2.8).to_array(),
            key_color: [1.0, 0.96, 0.9, 1.0],
            fill_dir: fill_dir.extend(0.8).to_array(),
            fill_color: [0.8, 0.88, 1.0, 1.0],
            sky_color: [0.32, 0.35, 0.4, 1.0],
            ground_color: [0.16, 0.14, 0.12, 1.0],
            floor: [bounds.min.y, grid_cell(radius), floor_radius, exposure],
            footprint: [foot.x, foot.z, ext.x * 0.5, ext.z * 0.5],
            viewport: [
                width as f32,
                height as f32,
                1.0 / width as f32,
                1.0 / height as f32,
            ],
            flags: [
                u32::from(!self.options.format.is_srgb()),
                u32::from(settings.shadows),
                0,
                0,
            ],
        }
    }

    /// Records one frame of `model` in `pose` into `encoder`, drawing into `target` (a
    /// view of the renderer's format, `width × height` pixels: an offscreen texture or a
    /// window's surface texture). Depth and MSAA attachments are kept and reused while
    /// the size stays the same.
    ///
    /// # Errors
    /// A pose that does not fit, or a bad size.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        model: &mut GpuModel,
        pose: &Pose<'_>,
        settings: &FrameSettings<'_>,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> Result<(), RenderError> {
        let samples = self.options.sample_count;
        if !self
            .attachments
            .as_ref()
            .is_some_and(|a| a.fits(width, height, self.options.format, samples))
        {
            self.attachments = Some(Attachments::new(
                &self.device,
                width,
                height,
                self.options.format,
                samples,
            )?);
        }
        model.write_pose(&self.queue, pose)?;
        let constants = self.frame_constants(settings, width, height);
        self.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&constants));

        // Overlay geometry.
        let bounds = settings.bounds.or_unit();
        if !settings.overlay.layers.is_none() {
            self.skin_joint_scratch.clear();
            self.skin_joint_scratch.resize(model.skeleton.len(), false);
            for s in &model.skins {
                for j in &s.joints {
                    self.skin_joint_scratch[j.get()] = true;
                }
            }
            build_segments(
                &settings.overlay,
                &model.skeleton,
                pose.joint_world,
                &self.skin_joint_scratch,
                settings.bounds,
                bounds.radius() * 2.0,
                Mat4::from_cols_array_2d(&constants.view_proj),
                (width, height),
                &mut self.overlay_scratch,
            );
        } else {
            self.overlay_scratch.clear();
        }
        let overlay_bytes = (self.overlay_scratch.len() * size_of::<OverlaySegment>()) as u64;
        if overlay_bytes > self.overlay_buffer.size() {
            self.overlay_buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("overlay segments"),
                size: overlay_bytes.next_power_of_two(),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if overlay_bytes > 0 {
            self.queue.write_buffer(
                &self.overlay_buffer,
                0,
                bytemuck::cast_slice(&self.overlay_scratch),
            );
        }

        // Pipelines for every variant this model needs, before any pass borrows them.
        for i in 0..model.primitives.len() {
            self.ensure_pbr(Self::key_of(model, i));
        }
        let layers = settings.overlay.layers;
        let mesh_lines = if layers.wireframe || layers.normals {
            let lines = self.mesh_lines.as_mut().ok_or(RenderError::Unsupported(
                "the wireframe and normals layers need an adapter that reads storage buffers \
                 in vertex shaders (any Vulkan adapter, lavapipe included; not wgpu's GL backend)",
            ))?;
            let params = GpuLineParams {
                wire_color: [0.0, 0.0, 0.0, 0.45],
                normal_color: [0.15, 0.85, 1.0, 1.0],
                sizes: [
                    bounds.radius() * 0.025,
                    (height as f32 / 384.0).max(1.0),
                    0.0,
                    0.0,
                ],
            };
            self.queue
                .write_buffer(&lines.params, 0, bytemuck::bytes_of(&params));
            lines.ensure_pipelines(&self.device, self.cache.as_ref());
            self.mesh_lines.as_ref()
        } else {
            None
        };
        // Blended primitives, farthest first along the view direction.
        let fwd = (settings.camera.target - settings.camera.eye).normalize_or_zero();
        self.blend_order.clear();
        for (i, p) in model.primitives.iter().enumerate() {
            if model.materials[p.material].alpha == AlphaMode::Blend {
                let c = model.instances[p.instance].world_center;
                self.blend_order
                    .push(((c - settings.camera.eye).dot(fwd), i));
            }
        }
        self.blend_order
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));

        model.encode_skinning(encoder, &self.skinning);

        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow map"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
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
            if settings.shadows {
                pass.set_pipeline(&self.shadow_pipeline);
                pass.set_bind_group(0, &self.shadow_bind_group, &[]);
                for p in &model.primitives {
                    pass.set_vertex_buffer(0, p.skinned.slice(..));
                    pass.set_index_buffer(p.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..p.index_count, 0, 0..1);
                }
            }
        }

        let att = self
            .attachments
            .as_ref()
            .ok_or(TargetError::BadSampleCount(samples))?;
        let clear = match settings.background {
            Background::Color(c) => wgpu::Color {
                r: f64::from(srgb_to_linear(c[0])),
                g: f64::from(srgb_to_linear(c[1])),
                b: f64::from(srgb_to_linear(c[2])),
                a: f64::from(c[3]),
            },
            Background::Transparent => wgpu::Color::TRANSPARENT,
        };
        let (view, resolve) = match &att.msaa {
            Some(msaa) => (msaa, Some(target)),
            None => (target, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("main pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &att.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.frame_bind_group, &[]);
        let draw = |pass: &mut wgpu::RenderPass<'_>, i: usize| {
            let p = &model.primitives[i];
            pass.set_pipeline(&self.pbr[&Self::key_of(model, i)]);
            pass.set_bind_group(1, &model.materials[p.material].bind_group, &[]);
            pass.set_vertex_buffer(0, p.skinned.slice(..));
            pass.set_vertex_buffer(1, p.attributes.slice(..));
            pass.set_index_buffer(p.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..p.index_count, 0, 0..1);
        };
        for (i, p) in model.primitives.iter().enumerate() {
            if model.materials[p.material].alpha != AlphaMode::Blend {
                draw(&mut pass, i);
            }
        }
        if settings.floor {
            pass.set_pipeline(&self.floor_pipeline);
            pass.draw(0..6, 0..1);
        }
        for &(_, i) in &self.blend_order {
            draw(&mut pass, i);
        }
        if let Some(lines) = mesh_lines
            && let Some(pipelines) = lines.built()
        {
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
        let segments = self.overlay_scratch.len() as u32;
        if segments > 0 {
            pass.set_vertex_buffer(0, self.overlay_buffer.slice(..overlay_bytes));
            for pipeline in [&self.overlay_pipelines[1], &self.overlay_pipelines[0]] {
                pass.set_pipeline(pipeline);
                pass.draw(0..6, 0..segments);
            }
        }
        Ok(())
    }

    /// Renders one frame into `target`, waits for it and reads it back into `out`.
    /// With a transparent background, colours are un-premultiplied so `out` holds
    /// straight alpha.
    ///
    /// # Errors
    /// See [`Self::encode`]; [`RenderError::Format`] unless the renderer was made for
    /// the offscreen format; a failed readback.
    pub fn render_into(
        &mut self,
        model: &mut GpuModel,
        pose: &Pose<'_>,
        settings: &FrameSettings<'_>,
        target: &OffscreenTarget,
        out: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        if self.options.format != OFFSCREEN_FORMAT {
            return Err(RenderError::Format {
                target: OFFSCREEN_FORMAT,
                renderer: self.options.format,
            });
        }
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        self.encode(
            &mut encoder,
            model,
            pose,
            settings,
            &target.view,
            target.width,
            target.height,
        )?;
        target.encode_readback(&mut encoder);
        self.queue.submit([encoder.finish()]);
        target.read_into(&self.device, out)?;
        if settings.background == Background::Transparent {
            unpremultiply(&mut out.rgba8);
        }
        Ok(())
    }

    /// [`Self::render_into`] into a new image.
    ///
    /// # Errors
    /// See [`Self::render_into`].
    pub fn render(
        &mut self,
        model: &mut GpuModel,
        pose: &Pose<'_>,
        settings: &FrameSettings<'_>,
        target: &OffscreenTarget,
    ) -> Result<RgbaImage, RenderError> {
        let mut out = RgbaImage::default();
        self.render_into(model, pose, settings, target, &mut out)?;
        Ok(out)
    }

    /// Runs only the skinning pass for `pose` and returns every primitive's skinned
    /// vertices (world space), in [`GpuModel`] primitive order. For tests and tools.
    ///
    /// # Errors
    /// A pose that does not fit; a failed readback.
    pub fn skin_to_cpu(
        &mut self,
        model: &mut GpuModel,
        pose: &Pose<'_>,
    ) -> Result<Vec<Vec<crate::gpu_types::GpuVertex>>, RenderError> {
        model.write_pose(&self.queue, pose)?;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        model.encode_skinning(&mut encoder, &self.skinning);
        let mut staging = Vec::new();
        for (buf, n) in model.skinned_buffers() {
            let size = u64::from(n) * 48;
            let s = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skinned readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(buf, 0, &s, 0, size);
            staging.push(s);
        }
        self.queue.submit([encoder.finish()]);
        let mut out = Vec::with_capacity(staging.len());
        for s in &staging {
            let data = crate::target::map_read(&self.device, s)?;
            out.push(bytemuck::cast_slice(&data).to_vec());
            drop(data);
            s.unmap();
        }
        Ok(out)
    }
}

/// Grid cell size for a model of this radius: a power of ten metres, a few cells across.
fn grid_cell(radius: f32) -> f32 {
    let r = radius.max(1e-3);
    10f32.powf((r * 0.5).log10().floor())
}

/// Straight alpha from premultiplied (the blend equations premultiply over a transparent
/// clear). Approximate: done on the sRGB-encoded bytes.
fn unpremultiply(rgba: &mut [u8]) {
    for px in rgba.chunks_exact_mut(4) {
        let a = u32::from(px[3]);
        if a > 0 && a < 255 {
            for c in &mut px[..3] {
                *c = ((u32::from(*c) * 255 + a / 2) / a).min(255) as u8;
            }
        }
    }
}

// Sizes the GPU structs must keep for the material uniform (checked in gpu_types too).
const _: () = assert!(size_of::<GpuMaterial>() == 224);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backgrounds_parse() {
        assert_eq!(
            "transparent".parse::<Background>(),
            Ok(Background::Transparent)
        );
        assert_eq!(
            "0.5,0.25,1".parse::<Background>(),
            Ok(Background::Color([0.5, 0.25, 1.0, 1.0]))
        );
        assert_eq!(
            "0,0,0,0.5".parse::<Background>(),
            Ok(Background::Color([0.0, 0.0, 0.0, 0.5]))
        );
        assert!("1,2,3".parse::<Background>().is_err());
        assert!("red".parse::<Background>().is_err());
    }

    #[test]
    fn grid_cells_are_powers_of_ten() {
        assert_eq!(grid_cell(1.0), 0.1);
        assert_eq!(grid_cell(2.0), 1.0);
        assert_eq!(grid_cell(30.0), 10.0);
    }

    #[test]
    fn unpremultiply_restores_straight_alpha() {
        let mut px = [64, 32, 0, 128, 10, 20, 30, 255, 5, 5, 5, 0];
        unpremultiply(&mut px);
        assert_eq!(px, [128, 64, 0, 128, 10, 20, 30, 255, 5, 5, 5, 0]);
    }

    #[test]
    fn srgb_background_round_trips() {
        assert!((srgb_to_linear(0.5) - 0.214).abs() < 1e-3);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
    }
}
