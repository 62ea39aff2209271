//! The renderer: the passes for one colour format and sample count, and the frame.
//!
//! ```text
//!  write_pose ─▶ skinning (compute) ─▶ shadow map (key light, depth only)
//!    ─▶ main pass: opaque + mask ─▶ floor (blended) ─▶ blend, back to front
//!                  ─▶ wireframe, normals ─▶ overlay where hidden (faded)
//!                  ─▶ overlay where visible
//!    ─▶ [MSAA resolve] ─▶ target view (offscreen texture or window surface)
//! ```
//! [`Renderer::encode`] records all of it into a caller's encoder for any `TextureView`
//! of the renderer's format (the viewer's surface); [`Renderer::render`] does it for an
//! [`OffscreenTarget`] and reads the pixels back.
//!
//! Each pass is a module of `crate::pass` that owns its pipelines, layouts and per-frame
//! buffers. This module only orchestrates: it sets the frame up (attachments, pose,
//! constants), lets the passes upload what they need, then records them in the order
//! above into one encoder.

use crate::camera::{Aabb, Camera};
use crate::device::{AdapterInfo, Gpu};
use crate::model::{GpuModel, Pose, PoseError, UploadContext, UploadError};
use crate::overlay::Overlay;
use crate::pass::behind::Behind;
use crate::pass::floor::BufferlessPass;
use crate::pass::frame::FrameFeatures;
use crate::pass::frame::{self, FrameBindings};
use crate::pass::lines::LinesPass;
use crate::pass::overlay::OverlayPass;
use crate::pass::pbr::PbrPass;
use crate::pass::shadow::ShadowPass;
use crate::shading::{ShadingView, ToneMapping};
use crate::skinning::SkinningPipeline;
use crate::target::{Attachments, OFFSCREEN_FORMAT, OffscreenTarget, RgbaImage, TargetError};
use crate::texture::MipmapGenerator;
use glam::Mat4;
use std::path::PathBuf;
use thiserror::Error;

/// How a renderer is set up; fixed for its lifetime.
#[derive(Clone, Debug, PartialEq)]
pub struct RendererOptions {
    /// Colour format of the targets it draws into (offscreen: `Rgba8UnormSrgb`; a window
    /// surface: whatever the surface prefers). Non-sRGB formats get the encoding in the
    /// shader.
    pub format: wgpu::TextureFormat,
    /// MSAA samples: 1 or 4.
    pub sample_count: u32,
    /// Side of the square shadow map in texels (at most the device's largest 2D texture);
    /// `None` (the default) follows the target: [`auto_shadow_map_size`].
    pub shadow_map_size: Option<u32>,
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
            shadow_map_size: None,
            pipeline_cache_dir: None,
        }
    }
}

/// The shadow map side for a `width × height` target: twice its longer side as a power of
/// two, from 512 to 1024 texels (256² renders get 512², 512² and larger 1024²). The map
/// is cleared and drawn every frame, and on lavapipe a 1024² map for a 256² render cost
/// about a fifth of CesiumMan's default frame for texels finer than its pixels.
#[must_use]
pub fn auto_shadow_map_size(width: u32, height: u32) -> u32 {
    width
        .max(height)
        .saturating_mul(2)
        .checked_next_power_of_two()
        .unwrap_or(u32::MAX)
        .clamp(512, 1024)
}

/// What is behind the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// An sRGB colour with alpha, each 0–1 (as written in the PNG: 0.5 grey → 128).
    Color([f32; 4]),
    /// Alpha 0 wherever nothing is drawn.
    Transparent,
    /// The environment map (`Renderer::set_environment`) behind the model, exposed and
    /// tone mapped like it; black without one.
    Environment,
}

impl Default for Background {
    fn default() -> Self {
        Self::Color([0.16, 0.17, 0.19, 1.0])
    }
}

/// A background that could not be parsed.
#[derive(Debug, Error, PartialEq, Eq)]
#[error(
    "bad background {0:?}: expected \"transparent\", \"environment\", \"R,G,B[,A]\" with 0-1 values, or \"#rrggbb[aa]\""
)]
pub struct BackgroundParseError(pub String);

impl std::str::FromStr for Background {
    type Err = BackgroundParseError;

    /// `transparent`, `environment`, `R,G,B` / `R,G,B,A` with 0–1 sRGB values, or
    /// `#rrggbb` / `#rrggbbaa` (alpha defaults to 1). The one parser of a background: the
    /// session's `BackgroundArg` (command line, suites, viewer) delegates here.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || BackgroundParseError(s.to_string());
        let t = s.trim();
        if t.eq_ignore_ascii_case("transparent") {
            return Ok(Self::Transparent);
        }
        if t.eq_ignore_ascii_case("environment") {
            return Ok(Self::Environment);
        }
        let v: Vec<f32> = if let Some(hex) = t.strip_prefix('#') {
            if !(hex.len() == 6 || hex.len() == 8) || !hex.is_ascii() {
                return Err(err());
            }
            (0..hex.len() / 2)
                .map(|i| {
                    u8::from_str_radix(&hex[2 * i..2 * i + 2], 16)
                        .map(|b| f32::from(b) / 255.0)
                        .map_err(|_| err())
                })
                .collect::<Result<_, _>>()?
        } else {
            t.split(',')
                .map(|p| p.trim().parse::<f32>().map_err(|_| err()))
                .collect::<Result<_, _>>()?
        };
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
    /// Key-light shadows (the studio rig's key light only).
    pub shadows: bool,
    /// The direct lights: the studio key and fill, the file's punctual lights, or none.
    pub lights: crate::LightRig,
    /// Exposure multiplier before tone mapping (1 = neutral).
    pub exposure: f32,
    /// The tone curve after exposure.
    pub tone_mapping: ToneMapping,
    /// Lit colour or a debug view.
    pub shading: ShadingView,
    /// The joint [`ShadingView::Weights`] shows (a skeleton index; `None`: weight 0
    /// everywhere). Ignored by the other views.
    pub weight_joint: Option<puppetry_rig::JointIndex>,
    /// The rig overlay.
    pub overlay: Overlay<'a>,
    /// Multiplier of the environment's light ([`Renderer::set_environment`]; ignored
    /// without one).
    pub environment_intensity: f32,
    /// The environment's turn about +Y, radians.
    pub environment_rotation: f32,
}

impl<'a> FrameSettings<'a> {
    /// Defaults for a camera and bounds: default background, floor and shadows on, the
    /// studio lights, exposure 1, the default tone curve, lit, no overlay.
    #[must_use]
    pub fn new(camera: Camera, bounds: Aabb) -> Self {
        Self {
            camera,
            bounds,
            background: Background::default(),
            floor: true,
            shadows: true,
            lights: crate::LightRig::Studio,
            exposure: 1.0,
            tone_mapping: ToneMapping::default(),
            shading: ShadingView::default(),
            weight_joint: None,
            overlay: Overlay::default(),
            environment_intensity: 1.0,
            environment_rotation: 0.0,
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
    /// The scene behind transmissive surfaces, while the model drawn has one.
    behind: Option<Behind>,
    frame: FrameBindings,
    shadow: ShadowPass,
    pbr: PbrPass,
    floor: BufferlessPass,
    sky: BufferlessPass,
    lines: LinesPass,
    overlay: OverlayPass,
    /// Depth (and MSAA colour) of the last target size.
    attachments: Option<Attachments>,
    /// The image-based lighting maps, when an environment is set.
    environment: Option<crate::environment::IblMaps>,
}

/// The pipeline cache stored in `file`, or an empty one when the file is missing or was
/// written by another driver; `None` where the device cannot cache pipelines.
fn open_pipeline_cache(
    device: &wgpu::Device,
    file: Option<&PathBuf>,
) -> Option<wgpu::PipelineCache> {
    let file = file.filter(|_| device.features().contains(wgpu::Features::PIPELINE_CACHE))?;
    let data = std::fs::read(file).ok();
    // SAFETY: the data can only come from `save_pipeline_cache`, i.e. from
    // `PipelineCache::get_data` of an adapter with the same cache key; wgpu checks its
    // header against this device and, with `fallback`, starts an empty cache when it does
    // not match.
    Some(unsafe {
        device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
            label: Some("puppetry pipeline cache"),
            data: data.as_deref(),
            fallback: true,
        })
    })
}

/// sRGB-encoded 0–1 value to linear.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The main pass's clear colour (linear; the target's sRGB encoding or the shader's
/// brings it back to the bytes asked for).
pub(crate) fn clear_color(background: Background) -> wgpu::Color {
    match background {
        Background::Color(c) => wgpu::Color {
            r: f64::from(srgb_to_linear(c[0])),
            g: f64::from(srgb_to_linear(c[1])),
            b: f64::from(srgb_to_linear(c[2])),
            a: f64::from(c[3]),
        },
        Background::Transparent => wgpu::Color::TRANSPARENT,
        Background::Environment => wgpu::Color::BLACK,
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
        let cache_obj = open_pipeline_cache(&device, cache_file.as_ref());
        let cache = cache_obj.as_ref();
        let (format, samples) = (options.format, options.sample_count);
        let constants = frame::constants_buffer(&device);
        let shadow = ShadowPass::new(
            &device,
            cache,
            options.shadow_map_size.unwrap_or(1024),
            &constants,
        );
        let frame = FrameBindings::new(&device, constants, &shadow);
        let adapter_flags = gpu.adapter.get_downlevel_capabilities().flags;
        Ok(Self {
            skinning: SkinningPipeline::new(&device, cache),
            mipmaps: MipmapGenerator::new(&device, cache),
            behind: None,
            pbr: PbrPass::new(&device, &queue, &frame.layout, format, samples),
            floor: BufferlessPass::floor(&device, &frame.layout, format, samples),
            sky: BufferlessPass::sky(&device, &frame.layout, format, samples),
            lines: LinesPass::new(&device, adapter_flags, &frame.layout, format, samples),
            overlay: OverlayPass::new(&device, cache, &frame.layout, format, samples),
            frame,
            shadow,
            attachments: None,
            environment: None,
            info: gpu.info.clone(),
            options: options.clone(),
            device,
            queue,
            cache: cache_obj,
            cache_file,
        })
    }

    /// Lights every following frame with `image` (image-based lighting, filtered once on
    /// the GPU here), or, with `None`, with the hemisphere ambient again.
    pub fn set_environment(&mut self, image: Option<&crate::EquirectImage>) {
        let maps = image.map(|i| crate::environment::IblMaps::new(&self.device, &self.queue, i));
        let empty;
        let bound = match &maps {
            Some(m) => m,
            None => {
                empty = crate::environment::empty_maps(&self.device);
                &empty
            }
        };
        self.frame
            .bind_environment(&self.device, &self.shadow, bound);
        self.environment = maps;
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
                material_layout: &self.pbr.material_layout,
                white: &self.pbr.white,
                flat_normal: &self.pbr.flat_normal,
                default_sampler: &self.pbr.default_sampler,
                mesh_lines: self.lines.mesh_lines(),
            },
            asset,
        )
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
        let (device, queue, cache) = (&self.device, &self.queue, self.cache.as_ref());
        let samples = self.options.sample_count;
        if !self
            .attachments
            .as_ref()
            .is_some_and(|a| a.fits(width, height, self.options.format, samples))
        {
            self.attachments = Some(Attachments::new(
                device,
                width,
                height,
                self.options.format,
                samples,
            )?);
        }

        let shadow_size = self
            .options
            .shadow_map_size
            .unwrap_or_else(|| auto_shadow_map_size(width, height));
        if self.shadow.resize(device, shadow_size) {
            self.frame.bind_shadow(device, &self.shadow);
        }

        // Uploads, before any pass borrows the encoder.
        model.write_pose(queue, pose)?;
        if settings.shading.is_skin_view() {
            model.write_diagnostics(queue, settings.weight_joint);
        }
        let mut constants = frame::constants(settings, self.options.format, width, height);
        if self.environment.is_some() {
            let intensity = settings.environment_intensity;
            let r = settings.environment_rotation;
            constants.env = [
                if intensity.is_finite() {
                    intensity.max(0.0)
                } else {
                    0.0
                },
                r.cos(),
                r.sin(),
                crate::environment::SPECULAR_LEVELS as f32,
            ];
        }
        self.frame.write(queue, &constants);
        let lights = crate::lights::gpu_lights(settings.lights, &model.lights, pose.joint_world);
        self.frame.write_lights(queue, &lights);
        let view_proj = Mat4::from_cols_array_2d(&constants.view_proj);
        self.overlay.prepare(
            device,
            queue,
            model,
            pose,
            settings,
            view_proj,
            (width, height),
        );
        let features = FrameFeatures::of(&constants, &lights);
        self.pbr
            .prepare(device, cache, model, &settings.camera, features);
        let sky = settings.background == Background::Environment && self.environment.is_some();
        if sky {
            self.sky.prepare(device, cache, features);
        }
        if settings.floor {
            self.floor.prepare(device, cache, features);
        }
        // The scene behind transmissive surfaces: drawn only for a lit model that has one.
        if settings.shading == ShadingView::Lit && crate::pass::pbr::has_transmission(model) {
            if !self.behind.as_ref().is_some_and(|b| b.fits(width, height)) {
                let behind = Behind::new(device, &self.mipmaps, width, height);
                self.frame
                    .bind_behind(device, &self.shadow, Some(&behind.view));
                self.behind = Some(behind);
            }
            let behind = features.behind();
            self.pbr.prepare_behind(device, cache, model, behind);
            if sky {
                self.sky.prepare_behind(device, cache, behind);
            }
            if settings.floor {
                self.floor.prepare_behind(device, cache, behind);
            }
        } else if self.behind.take().is_some() {
            self.frame.bind_behind(device, &self.shadow, None);
        }
        let layers = settings.overlay.layers;
        let radius = settings.bounds.or_unit().radius();
        self.lines
            .prepare(device, queue, cache, layers, radius, height)?;

        model.encode_skinning(encoder, &self.skinning);
        let key_shadows = settings.shadows && settings.lights.studio();
        self.shadow.record(encoder, key_shadows, model);
        if let Some(behind) = &self.behind {
            let mut pass = behind.begin(encoder, crate::pass::behind::clear(settings.background));
            pass.set_bind_group(0, &self.frame.behind_pass_group, &[]);
            if sky {
                self.sky.record_behind(&mut pass);
            }
            self.pbr.record_behind(&mut pass, model);
            if settings.floor {
                self.floor.record_behind(&mut pass);
            }
            drop(pass);
            behind.record_mips(encoder, &self.mipmaps);
        }

        let att = self
            .attachments
            .as_ref()
            .ok_or(TargetError::BadSampleCount(samples))?;
        // With MSAA the samples are resolved into `target` at the end of the pass and
        // never stored.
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
                    load: wgpu::LoadOp::Clear(clear_color(settings.background)),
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
        pass.set_bind_group(0, &self.frame.bind_group, &[]);
        if sky {
            self.sky.record(&mut pass);
        }
        self.pbr.record_opaque(&mut pass, model);
        if settings.floor {
            self.floor.record(&mut pass);
        }
        self.pbr.record_blended(&mut pass, model);
        self.lines.record(&mut pass, layers, model);
        self.overlay.record(&mut pass);
        Ok(())
    }

    /// Renders one frame into `target`, waits for it and reads it back into `out`.
    /// With a transparent background, colours are un-premultiplied so `out` holds
    /// straight alpha.
    ///
    /// # Errors
    /// See [`Self::encode`]; [`RenderError::Format`] unless the renderer was made for
    /// the target's format; a failed readback.
    pub fn render_into(
        &mut self,
        model: &mut GpuModel,
        pose: &Pose<'_>,
        settings: &FrameSettings<'_>,
        target: &OffscreenTarget,
        out: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        if self.options.format != target.format {
            return Err(RenderError::Format {
                target: target.format,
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
        assert_eq!(
            "#ff000080".parse::<Background>(),
            Ok(Background::Color([1.0, 0.0, 0.0, 128.0 / 255.0]))
        );
        assert!("#ff00".parse::<Background>().is_err());
    }

    #[test]
    fn shadow_maps_follow_the_target() {
        assert_eq!(auto_shadow_map_size(256, 256), 512);
        assert_eq!(auto_shadow_map_size(64, 32), 512);
        assert_eq!(auto_shadow_map_size(300, 200), 1024);
        assert_eq!(auto_shadow_map_size(512, 512), 1024);
        assert_eq!(auto_shadow_map_size(4096, 100), 1024);
        assert_eq!(auto_shadow_map_size(u32::MAX, 1), 1024);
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
