//! The frame's shared inputs: the constants uniform (`Frame` in `shaders/common.wgsl`:
//! camera, studio lights, floor, viewport, flags), the punctual lights uniform (`Lights`:
//! the file's lights for `LightRig::Scene`, see `crate::lights`) and bind group 0 of
//! every main-pass pipeline, which adds the shadow map and its comparison sampler.
//!
//! ```text
//!  FrameSettings + target size ─▶ constants() ─▶ GpuFrame ─▶ write() ─▶ uniform
//!  LightRig + placed lights + pose ─▶ lights::gpu_lights ─▶ GpuLights ─▶ write_lights()
//!  group 0 = { uniform, shadow map (depth), comparison sampler, lights uniform,
//!              environment irradiance, specular, BRDF table, their sampler, source,
//!              the scene behind transmissive surfaces (super::behind), its sampler }
//! ```

use super::floor::grid_cell;
use super::shadow::ShadowPass;
use super::{sampler_entry, texture_entry, uniform_entry};
use crate::camera::Projection;
use crate::gpu_types::{GpuFrame, GpuLights};
use crate::renderer::FrameSettings;
use glam::{Mat4, Vec3};

/// The constants uniform and group 0.
#[derive(Debug)]
pub(crate) struct FrameBindings {
    /// Group 0's layout, shared by the PBR, floor, mesh-line and overlay pipelines.
    pub layout: wgpu::BindGroupLayout,
    pub bind_group: wgpu::BindGroup,
    /// Group 0 for the pass drawing the scene behind transmissive surfaces
    /// ([`super::behind`]): its target cannot be sampled while drawn into, so the empty
    /// texture is bound in its place.
    pub behind_pass_group: wgpu::BindGroup,
    buffer: wgpu::Buffer,
    lights: wgpu::Buffer,
    env_sampler: wgpu::Sampler,
    /// The environment maps bound (empty ones without an environment).
    env: crate::environment::IblMaps,
    /// The scene behind transmissive surfaces as bound (`empty_behind` when none).
    behind: wgpu::TextureView,
    /// 1×1 transparent.
    empty_behind: wgpu::TextureView,
    behind_sampler: wgpu::Sampler,
}

pub(crate) fn constants_buffer(device: &wgpu::Device) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("frame constants"),
        size: size_of::<GpuFrame>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl FrameBindings {
    /// Group 0 over `buffer` (from [`constants_buffer`]) and `shadow`'s map, with empty
    /// environment maps and no scene behind.
    pub fn new(device: &wgpu::Device, buffer: wgpu::Buffer, shadow: &ShadowPass) -> Self {
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame bind group layout"),
            entries: &[
                uniform_entry(0, vf),
                texture_entry(1, wgpu::TextureSampleType::Depth),
                sampler_entry(2, wgpu::SamplerBindingType::Comparison),
                uniform_entry(3, wgpu::ShaderStages::FRAGMENT),
                texture_entry(4, float),
                texture_entry(5, float),
                texture_entry(6, float),
                sampler_entry(7, wgpu::SamplerBindingType::Filtering),
                texture_entry(8, float),
                texture_entry(9, float),
                sampler_entry(10, wgpu::SamplerBindingType::Filtering),
            ],
        });
        let lights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("punctual lights"),
            size: size_of::<GpuLights>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let env = crate::environment::empty_maps(device);
        let empty_behind = super::behind::empty(device);
        let behind_sampler = super::behind::sampler(device);
        let env_sampler = crate::environment::sampler(device);
        let group = |behind: &wgpu::TextureView| {
            Self::group(
                device,
                &layout,
                (&buffer, &lights),
                shadow,
                (&env, &env_sampler),
                (behind, &behind_sampler),
            )
        };
        let (bind_group, behind_pass_group) = (group(&empty_behind), group(&empty_behind));
        Self {
            bind_group,
            behind_pass_group,
            layout,
            buffer,
            lights,
            env_sampler,
            env,
            behind: empty_behind.clone(),
            empty_behind,
            behind_sampler,
        }
    }

    fn group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (buffer, lights): (&wgpu::Buffer, &wgpu::Buffer),
        shadow: &ShadowPass,
        (env, env_sampler): (&crate::environment::IblMaps, &wgpu::Sampler),
        (behind, behind_sampler): (&wgpu::TextureView, &wgpu::Sampler),
    ) -> wgpu::BindGroup {
        let view = |binding, v| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(v),
        };
        let sampler = |binding, s| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Sampler(s),
        };
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame bind group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                },
                view(1, &shadow.map),
                sampler(2, &shadow.sampler),
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: lights.as_entire_binding(),
                },
                view(4, &env.irradiance),
                view(5, &env.specular),
                view(6, &env.lut),
                sampler(7, env_sampler),
                view(8, &env.source),
                view(9, behind),
                sampler(10, behind_sampler),
            ],
        })
    }

    /// Binds `env`'s maps from the next frame on.
    pub fn bind_environment(
        &mut self,
        device: &wgpu::Device,
        shadow: &ShadowPass,
        env: &crate::environment::IblMaps,
    ) {
        self.env = env.clone();
        self.bind_shadow(device, shadow);
    }

    /// Binds the scene behind transmissive surfaces (`None`: the empty texture) from the
    /// next frame on.
    pub fn bind_behind(
        &mut self,
        device: &wgpu::Device,
        shadow: &ShadowPass,
        behind: Option<&wgpu::TextureView>,
    ) {
        self.behind = behind.unwrap_or(&self.empty_behind).clone();
        self.bind_shadow(device, shadow);
    }

    /// Binds `shadow`'s map (after [`ShadowPass::resize`]) from the next frame on.
    pub fn bind_shadow(&mut self, device: &wgpu::Device, shadow: &ShadowPass) {
        let group = |behind: &wgpu::TextureView| {
            Self::group(
                device,
                &self.layout,
                (&self.buffer, &self.lights),
                shadow,
                (&self.env, &self.env_sampler),
                (behind, &self.behind_sampler),
            )
        };
        self.bind_group = group(&self.behind);
        self.behind_pass_group = group(&self.empty_behind);
    }

    /// Uploads one frame's punctual lights.
    pub fn write_lights(&self, queue: &wgpu::Queue, lights: &GpuLights) {
        queue.write_buffer(&self.lights, 0, bytemuck::bytes_of(lights));
    }

    /// Uploads one frame's constants.
    pub fn write(&self, queue: &wgpu::Queue, constants: &GpuFrame) {
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(constants));
    }
}

/// The constants of one frame drawn into a `format` target of `width × height` pixels.
///
/// Near and far planes fit the bounds (and the floor disc when it is drawn); the studio
/// lights follow the camera around the vertical axis; the key light's orthographic
/// frustum fits the bounds' sphere. Without the studio rig (`LightRig::Scene`, `None`)
/// the key and fill intensities are 0 and the shadow map is off.
pub(crate) fn constants(
    settings: &FrameSettings<'_>,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
) -> GpuFrame {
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
    let studio = settings.lights.studio();
    let (key, fill) = if studio { (2.8, 0.8) } else { (0.0, 0.0) };
    GpuFrame {
        view_proj: view_proj.to_cols_array_2d(),
        light_view_proj: (light_proj * light_view).to_cols_array_2d(),
        eye: cam
            .eye
            .extend(match cam.projection {
                Projection::Perspective { .. } => 1.0,
                Projection::Orthographic { .. } => 0.0,
            })
            .to_array(),
        view_dir: fwd.extend(0.0).to_array(),
        key_dir: key_dir.extend(key).to_array(),
        key_color: [1.0, 0.96, 0.9, 1.0],
        fill_dir: fill_dir.extend(fill).to_array(),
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
            u32::from(!format.is_srgb()),
            u32::from(settings.shadows && studio),
            0,
            0,
        ],
        modes: [
            settings.tone_mapping.shader_code(),
            settings.shading.shader_code(),
            0,
            0,
        ],
        // Filled by the renderer, which knows whether an environment is loaded.
        env: [0.0; 4],
        inv_view_proj: view_proj.inverse().to_cols_array_2d(),
    }
}

/// The frame's switches that the lit passes compile in rather than branch on: WGSL override
/// constants of `shaders/pbr.wgsl`, `floor.wgsl`, `sky.wgsl` and the output functions of
/// `common.wgsl`, taken from the same [`GpuFrame`] and [`GpuLights`] the uniforms hold so
/// the two cannot disagree. lavapipe executes both sides of a branch on a uniform (and
/// every case of a switch), and respecialises a shader whose branches read a uniform
/// each time it is bound; a pipeline per set of switches (one set per run, in practice)
/// avoids both. Measured on CesiumMan's default frame: README, "Performance".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct FrameFeatures {
    /// `TONE_CURVE`: `Frame::modes.x`.
    tone_curve: u32,
    /// `SHADING_VIEW`: `Frame::modes.y`.
    view: u32,
    /// `ENCODE_SRGB`: `Frame::flags.x`.
    encode_srgb: bool,
    /// `KEY_SHADOW`: `Frame::flags.y`.
    key_shadow: bool,
    /// `ENVIRONMENT`: `Frame::env.x > 0`.
    environment: bool,
    /// `SCENE_LIGHTS`: `Lights::count.x > 0`.
    scene_lights: bool,
    /// `PERSPECTIVE`: `Frame::eye.w`.
    perspective: bool,
    /// `HDR_OUTPUT`: the pass draws the scene behind transmissive surfaces
    /// ([`super::behind`]) into its half-float target.
    hdr: bool,
}

impl FrameFeatures {
    /// The override constants the PBR fragment stage reads.
    pub const PBR: &'static [&'static str] = &[
        "TONE_CURVE",
        "ENCODE_SRGB",
        "SHADING_VIEW",
        "KEY_SHADOW",
        "ENVIRONMENT",
        "SCENE_LIGHTS",
        "PERSPECTIVE",
        "HDR_OUTPUT",
    ];
    /// The floor's.
    pub const FLOOR: &'static [&'static str] = &[
        "TONE_CURVE",
        "ENCODE_SRGB",
        "KEY_SHADOW",
        "SCENE_LIGHTS",
        "HDR_OUTPUT",
    ];
    /// The sky's.
    pub const SKY: &'static [&'static str] =
        &["TONE_CURVE", "ENCODE_SRGB", "PERSPECTIVE", "HDR_OUTPUT"];

    /// The switches of a frame drawn with these uniforms.
    pub fn of(frame: &GpuFrame, lights: &GpuLights) -> Self {
        Self {
            tone_curve: frame.modes[0],
            view: frame.modes[1],
            encode_srgb: frame.flags[0] == 1,
            key_shadow: frame.flags[1] == 1,
            environment: frame.env[0] > 0.0,
            scene_lights: lights.count[0] > 0,
            perspective: frame.eye[3] > 0.5,
            hdr: false,
        }
    }

    /// The same frame drawn into the half-float target of the scene behind transmissive
    /// surfaces: linear radiance, no tone curve, no encoding.
    pub fn behind(self) -> Self {
        Self {
            hdr: true,
            tone_curve: 0,
            encode_srgb: false,
            ..self
        }
    }

    /// The colour format and sample count a pipeline with these switches draws into: the
    /// main pass's (`format`, `samples`), or the half-float single-sampled target of the
    /// scene behind transmissive surfaces.
    pub fn target(self, format: wgpu::TextureFormat, samples: u32) -> (wgpu::TextureFormat, u32) {
        if self.hdr {
            (super::behind::FORMAT, 1)
        } else {
            (format, samples)
        }
    }

    /// The values of the override constants `names` (some of [`Self::PBR`]).
    pub fn constants(self, names: &[&str]) -> Vec<(&'static str, f64)> {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("TONE_CURVE", f64::from(self.tone_curve)),
            ("ENCODE_SRGB", flag(self.encode_srgb)),
            ("SHADING_VIEW", f64::from(self.view)),
            ("KEY_SHADOW", flag(self.key_shadow)),
            ("ENVIRONMENT", flag(self.environment)),
            ("SCENE_LIGHTS", flag(self.scene_lights)),
            ("PERSPECTIVE", flag(self.perspective)),
            ("HDR_OUTPUT", flag(self.hdr)),
        ]
        .into_iter()
        .filter(|(name, _)| names.contains(name))
        .collect()
    }
}
