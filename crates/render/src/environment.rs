//! Image-based lighting (`--environment`): an equirectangular radiance map — a Radiance
//! `.hdr` file, the procedural `studio` room, or a uniform colour — turned once on the GPU
//! (`shaders/ibl.wgsl`) into the split-sum maps the PBR pass reads.
//!
//! ```text
//!  .hdr / .exr (image crate, limits) | studio() | uniform() ─▶ EquirectImage (linear RGB, ≤ 1024×512)
//!    ─▶ source texture + mip chain (downsample)
//!    ─▶ irradiance   32×16: E(n) = ∫ L max(0, n·ω) dω over the level ~64×32
//!    ─▶ specular    256×128, 5 levels: GGX prefiltered, roughness = level / 5 (0 … 0.8;
//!                   roughness 1 reads the irradiance over π, the same lobe for V = N)
//!    ─▶ BRDF table   64×64: F0 scale and bias over (n·v, roughness)
//!  PBR: diffuse · E(n)/π + prefiltered(r, roughness) · (F0·A + B), × intensity, rotated
//! ```

use crate::pass::{sampler_entry, texture_entry, uniform_entry};
use crate::shaders;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Largest `.hdr` file read, in bytes.
pub const MAX_ENVIRONMENT_FILE: u64 = 256 << 20;
/// Largest environment image side decoded, in pixels.
pub const MAX_ENVIRONMENT_SIDE: u32 = 16384;
/// Width of the source map the GPU filters (larger images are box-averaged down to it).
const SOURCE_WIDTH: u32 = 1024;
/// Largest radiance kept: the half-float maximum, as three.js's HDRLoader clamps (the
/// garden HDR's sun reaches 78 848; clamping it at 65 000, as before, left CesiumMan's and
/// RobotExpressive's environment light 0.003–0.011 FLIP further from three.js's).
const MAX_RADIANCE: f32 = 65504.0;
const IRRADIANCE_SIZE: (u32, u32) = (32, 16);
const SPECULAR_SIZE: (u32, u32) = (256, 128);
/// Prefiltered specular levels: roughness 0, 0.2, …, 0.8 (roughness 1: the irradiance map
/// over π, see `radiance_from` in shaders/pbr.wgsl).
pub const SPECULAR_LEVELS: u32 = 5;
const LUT_SIZE: u32 = 64;
const PREFILTER_SAMPLES: u32 = 256;
const LUT_SAMPLES: u32 = 512;
/// Width of the source level the irradiance sums over (every texel of it, per output texel).
const IRRADIANCE_SOURCE_WIDTH: u32 = 64;

/// Why an environment could not be loaded.
#[derive(Debug, Error)]
pub enum EnvironmentError {
    /// The file could not be read.
    #[error("{}: cannot read the environment: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: puppetry_io::ReadError,
    },
    /// The file is not a Radiance HDR or OpenEXR image, or is damaged.
    #[error("{}: not a usable .hdr or .exr environment: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The image is too large, too small or not 2:1.
    #[error("{}: {message}", path.display())]
    Size {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// An equirectangular radiance map: linear RGB, row 0 at the top (+Y), the centre column
/// towards +X (three.js's layout).
#[derive(Clone, Debug, PartialEq)]
pub struct EquirectImage {
    /// Width in pixels (twice the height).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major linear RGB, finite and `>= 0`.
    pub rgb: Vec<[f32; 3]>,
}

impl EquirectImage {
    /// Every direction the same radiance `rgb`.
    #[must_use]
    pub fn uniform(rgb: [f32; 3]) -> Self {
        let (width, height) = (64, 32);
        Self {
            width,
            height,
            rgb: vec![rgb.map(|c| c.clamp(0.0, MAX_RADIANCE)); (width * height) as usize],
        }
    }

    /// The built-in `studio` environment: a softly lit grey room — a bright ceiling panel,
    /// a large soft box to the front-left and a dimmer one to the right, walls fading to a
    /// darker floor — made here, without asset files.
    #[must_use]
    pub fn studio() -> Self {
        let (width, height) = (512u32, 256u32);
        let mut rgb = Vec::with_capacity((width * height) as usize);
        // Soft boxes: direction, angular radius (cosine of), radiance.
        let boxes = [
            (glam::Vec3::new(-0.5, 0.55, 0.65).normalize(), 0.93, 6.0),
            (glam::Vec3::new(0.8, 0.3, 0.45).normalize(), 0.95, 2.5),
            (glam::Vec3::Y, 0.9, 3.0),
        ];
        for y in 0..height {
            for x in 0..width {
                let u = (x as f32 + 0.5) / width as f32;
                let v = (y as f32 + 0.5) / height as f32;
                let phi = (u - 0.5) * std::f32::consts::TAU;
                let lat = (0.5 - v) * std::f32::consts::PI;
                let d = glam::Vec3::new(lat.cos() * phi.cos(), lat.sin(), lat.cos() * phi.sin());
                // Walls: 0.35 at the horizon, the floor 0.12, the ceiling 0.5.
                let up = d.y;
                let base = if up >= 0.0 {
                    0.35 + 0.15 * up
                } else {
                    0.35 - 0.23 * (-up).sqrt()
                };
                let mut c = glam::Vec3::splat(base) * glam::Vec3::new(1.0, 0.98, 0.95);
                for (dir, cos_r, radiance) in boxes {
                    let t = ((d.dot(dir) - cos_r) / (1.0 - cos_r)).clamp(0.0, 1.0);
                    // Smooth edge over the outer 40 % of the box.
                    let edge = (t / 0.4).min(1.0);
                    c += glam::Vec3::splat(radiance * edge * edge * (3.0 - 2.0 * edge));
                }
                rgb.push(c.to_array());
            }
        }
        Self { width, height, rgb }
    }

    /// Reads an equirectangular Radiance `.hdr` or OpenEXR `.exr` image (the format from
    /// its bytes; at most [`MAX_ENVIRONMENT_FILE`] bytes and [`MAX_ENVIRONMENT_SIDE`] pixels
    /// a side, about 2:1); non-finite or negative values are read as 0, values above the
    /// half-float range as its top.
    ///
    /// # Errors
    /// An unreadable, damaged, oversized or wrongly shaped file, or another format, naming
    /// the file.
    pub fn load(path: &Path) -> Result<Self, EnvironmentError> {
        let bytes = puppetry_io::read_limited(path, MAX_ENVIRONMENT_FILE).map_err(|source| {
            EnvironmentError::Read {
                path: path.to_owned(),
                source,
            }
        })?;
        let decode = |message: String| EnvironmentError::Decode {
            path: path.to_owned(),
            message,
        };
        let size = |message: String| EnvironmentError::Size {
            path: path.to_owned(),
            message,
        };
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| decode(e.to_string()))?;
        match reader.format() {
            Some(image::ImageFormat::Hdr | image::ImageFormat::OpenExr) => {}
            other => {
                return Err(decode(format!(
                    "the file is {}, not a Radiance .hdr or OpenEXR image",
                    other.map_or("of no known image format".to_owned(), |f| format!("{f:?}"))
                )));
            }
        }
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_ENVIRONMENT_SIDE);
        limits.max_image_height = Some(MAX_ENVIRONMENT_SIDE);
        // 16384 × 8192 RGBA f32, the largest image the side limit lets through as 2:1.
        limits.max_alloc = Some(2 << 30);
        reader.limits(limits.clone());
        let (width, height) = reader
            .into_dimensions()
            .map_err(|e| size(format!("cannot read its size: {e}")))?;
        if width < 8 || height < 4 || width.abs_diff(2 * height) > width / 16 {
            return Err(size(format!(
                "{width}×{height} pixels is not an equirectangular (2:1) environment"
            )));
        }
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
            .with_guessed_format()
            .map_err(|e| decode(e.to_string()))?;
        reader.limits(limits);
        let image = reader
            .decode()
            .map_err(|e| decode(e.to_string()))?
            .into_rgb32f();
        let rgb = image
            .pixels()
            .map(|p| {
                p.0.map(|c| {
                    if c.is_finite() {
                        c.clamp(0.0, MAX_RADIANCE)
                    } else {
                        0.0
                    }
                })
            })
            .collect();
        Ok(Self { width, height, rgb })
    }

    /// Box-averaged down by whole factors until it is at most [`SOURCE_WIDTH`] wide.
    fn reduced(&self) -> std::borrow::Cow<'_, Self> {
        let mut img = std::borrow::Cow::Borrowed(self);
        while img.width > SOURCE_WIDTH && img.height >= 2 {
            let (w, h) = (img.width / 2, img.height / 2);
            let mut rgb = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut c = [0.0f32; 3];
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let p = img.rgb[((2 * y + dy) * img.width + 2 * x + dx) as usize];
                        for k in 0..3 {
                            c[k] += p[k] * 0.25;
                        }
                    }
                    rgb.push(c);
                }
            }
            img = std::borrow::Cow::Owned(Self {
                width: w,
                height: h,
                rgb,
            });
        }
        img
    }
}

/// The split-sum maps of one environment on the GPU.
#[derive(Clone, Debug)]
pub(crate) struct IblMaps {
    /// The source map with its mips (the sky pass's background).
    pub source: wgpu::TextureView,
    pub irradiance: wgpu::TextureView,
    pub specular: wgpu::TextureView,
    pub lut: wgpu::TextureView,
}

fn half_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    mips: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage,
        view_formats: &[],
    })
}

fn level_view(texture: &wgpu::Texture, level: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        base_mip_level: level,
        mip_level_count: Some(1),
        ..wgpu::TextureViewDescriptor::default()
    })
}

/// The sampler every environment map is read with: linear, wrapping around the vertical
/// axis, clamped at the poles.
pub(crate) fn sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("environment sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    })
}

/// 1×1 black maps, bound where no environment is loaded.
pub(crate) fn empty_maps(device: &wgpu::Device) -> IblMaps {
    let usage = wgpu::TextureUsages::TEXTURE_BINDING;
    let view = |label| {
        half_texture(device, label, (1, 1), 1, usage)
            .create_view(&wgpu::TextureViewDescriptor::default())
    };
    IblMaps {
        source: view("no environment"),
        irradiance: view("no irradiance"),
        specular: view("no specular"),
        lut: view("no brdf table"),
    }
}

impl IblMaps {
    /// Filters `image` into the maps (one submission; the GPU runs it before the next
    /// frame's work).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, image: &EquirectImage) -> Self {
        let img = image.reduced();
        let (w, h) = (img.width.max(1), img.height.max(1));
        let mips = 32 - w.max(h).leading_zeros();
        let src = half_texture(
            device,
            "environment source",
            (w, h),
            mips,
            wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_DST,
        );
        let texels: Vec<[u16; 4]> = img
            .rgb
            .iter()
            .map(|c| {
                [
                    half::f16::from_f32(c[0]).to_bits(),
                    half::f16::from_f32(c[1]).to_bits(),
                    half::f16::from_f32(c[2]).to_bits(),
                    half::f16::ONE.to_bits(),
                ]
            })
            .collect();
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &src,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(&texels),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * 8),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        let storage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
        let irradiance = half_texture(
            device,
            "environment irradiance",
            IRRADIANCE_SIZE,
            1,
            storage,
        );
        let specular = half_texture(
            device,
            "environment specular",
            SPECULAR_SIZE,
            SPECULAR_LEVELS,
            storage,
        );
        let lut = half_texture(
            device,
            "environment brdf table",
            (LUT_SIZE, LUT_SIZE),
            1,
            storage,
        );

        let module = shaders::module(device, "ibl");
        let compute = wgpu::ShaderStages::COMPUTE;
        let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment filtering layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    visibility: compute,
                    ..texture_entry(0, wgpu::TextureSampleType::Float { filterable: true })
                },
                wgpu::BindGroupLayoutEntry {
                    visibility: compute,
                    ..sampler_entry(1, wgpu::SamplerBindingType::Filtering)
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: compute,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba16Float,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
                uniform_entry(3, compute),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("environment filtering"),
            bind_group_layouts: &[Some(&group_layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            })
        };
        let sampler = sampler(device);
        let src_all = src.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("environment filtering"),
        });
        // Each dispatch: (pipeline, source view, destination view, params, size).
        let run = |encoder: &mut wgpu::CommandEncoder,
                   pipe: &wgpu::ComputePipeline,
                   source: &wgpu::TextureView,
                   target: &wgpu::TextureView,
                   params: [f32; 4],
                   (dw, dh): (u32, u32)| {
            let buffer = wgpu::util::DeviceExt::create_buffer_init(
                device,
                &wgpu::util::BufferInitDescriptor {
                    label: Some("environment params"),
                    contents: bytemuck::cast_slice(&params),
                    usage: wgpu::BufferUsages::UNIFORM,
                },
            );
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("environment filtering"),
                layout: &group_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(source),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(target),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: buffer.as_entire_binding(),
                    },
                ],
            });
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("environment filtering"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipe);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(dw.div_ceil(8), dh.div_ceil(8), 1);
        };
        let down = pipeline("downsample");
        for level in 1..mips {
            let size = ((w >> level).max(1), (h >> level).max(1));
            // The level above alone is read: a dispatch may not sample the level it writes.
            run(
                &mut encoder,
                &down,
                &level_view(&src, level - 1),
                &level_view(&src, level),
                [0.0; 4],
                size,
            );
        }
        // The level about 64 texels wide (level 0 of a smaller source).
        let irr_level = (w / IRRADIANCE_SOURCE_WIDTH).max(1).ilog2().min(mips - 1);
        run(
            &mut encoder,
            &pipeline("irradiance"),
            &src_all,
            &level_view(&irradiance, 0),
            [0.0, irr_level as f32, 0.0, mips as f32],
            IRRADIANCE_SIZE,
        );
        let prefilter = pipeline("prefilter");
        let sharp_level = (w as f32 / SPECULAR_SIZE.0 as f32).log2().max(0.0);
        for level in 0..SPECULAR_LEVELS {
            let size = (SPECULAR_SIZE.0 >> level, SPECULAR_SIZE.1 >> level);
            let roughness = level as f32 / SPECULAR_LEVELS as f32;
            run(
                &mut encoder,
                &prefilter,
                &src_all,
                &level_view(&specular, level),
                [
                    roughness,
                    sharp_level,
                    PREFILTER_SAMPLES as f32,
                    mips as f32,
                ],
                size,
            );
        }
        run(
            &mut encoder,
            &pipeline("brdf_lut"),
            &src_all,
            &level_view(&lut, 0),
            [0.0, 0.0, LUT_SAMPLES as f32, 0.0],
            (LUT_SIZE, LUT_SIZE),
        );
        queue.submit([encoder.finish()]);
        Self {
            source: src_all,
            irradiance: irradiance.create_view(&wgpu::TextureViewDescriptor::default()),
            specular: specular.create_view(&wgpu::TextureViewDescriptor::default()),
            lut: lut.create_view(&wgpu::TextureViewDescriptor::default()),
        }
    }
}
