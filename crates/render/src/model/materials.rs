//! Materials on the GPU: per glTF material (and one default for primitives without one)
//! a uniform of constants (`Material` in `shaders/common.wgsl`) and bind group 1 of the
//! PBR pass, with each texture uploaded once per (image, colour space) and mipmapped.
//!
//! ```text
//!  Material ─▶ material_constants ─▶ uniform ─┐
//!  TextureRef ─▶ image (sRGB or linear view, mipmapped) + sampler ──┼─▶ bind group
//!  none ─▶ white (flat normal for the normal slot) + default sampler ┘
//!  a frame's materials (KHR_animation_pointer) ─▶ GpuModel::set_materials ─▶ constants
//!     written to the uniform by the next write_pose, where they changed
//! ```

use super::{GpuModel, PoseError, UploadContext};
use crate::gpu_types::{GpuMaterial, GpuTextureSlot};
use crate::texture;
use puppetry_gltf::{AlphaMode, Asset, Material};
use wgpu::util::DeviceExt;

/// Material state on the GPU.
#[derive(Debug)]
pub(crate) struct GpuMaterialState {
    pub bind_group: wgpu::BindGroup,
    pub alpha: AlphaMode,
    pub double_sided: bool,
    /// The constants' uniform buffer.
    uniform: wgpu::Buffer,
    /// The constants of the uploaded material.
    base: GpuMaterial,
    /// The constants the next frame wants ([`GpuModel::set_materials`]).
    wanted: GpuMaterial,
    /// The constants in `uniform` now.
    written: GpuMaterial,
}

impl GpuModel {
    /// Draws the following frames with `materials` (the asset's materials with a frame's
    /// animated values, `KHR_animation_pointer`), uploaded by the next frame's pose write;
    /// empty: the uploaded materials again. Only factors, texture transforms, normal scale,
    /// occlusion strength and the alpha cutoff change on the GPU: alpha mode, double-sided
    /// and textures stay those of the upload.
    ///
    /// # Errors
    /// `materials` neither empty nor one per material of the uploaded asset; nothing
    /// changes then.
    pub fn set_materials(&mut self, materials: &[Material]) -> Result<(), PoseError> {
        // The last state is the default material, which no file material overrides.
        let file_materials = self.materials.len().saturating_sub(1);
        if materials.is_empty() {
            for m in &mut self.materials {
                m.wanted = m.base;
            }
            return Ok(());
        }
        if materials.len() != file_materials {
            return Err(PoseError::MaterialCount {
                got: materials.len(),
                want: file_materials,
            });
        }
        for (state, m) in self.materials.iter_mut().zip(materials) {
            state.wanted = material_constants(m);
        }
        Ok(())
    }

    /// Writes the constants of every material whose wanted constants differ from the
    /// uniform's (part of the pose write).
    pub(super) fn write_materials(&mut self, queue: &wgpu::Queue) {
        for m in &mut self.materials {
            if bytemuck::bytes_of(&m.wanted) != bytemuck::bytes_of(&m.written) {
                queue.write_buffer(&m.uniform, 0, bytemuck::bytes_of(&m.wanted));
                m.written = m.wanted;
            }
        }
    }
}

fn slot(r: Option<&puppetry_gltf::TextureRef>) -> GpuTextureSlot {
    match r {
        None => GpuTextureSlot {
            row0: [1.0, 0.0, 0.0, 0.0],
            row1: [0.0, 1.0, 0.0, 0.0],
        },
        Some(t) => {
            let m = t.transform.matrix();
            GpuTextureSlot {
                row0: [
                    m.x_axis.x,
                    m.y_axis.x,
                    m.z_axis.x,
                    t.tex_coord.min(1) as f32,
                ],
                row1: [m.x_axis.y, m.y_axis.y, m.z_axis.y, 1.0],
            }
        }
    }
}

/// The uniform block of a material.
#[must_use]
pub(crate) fn material_constants(m: &Material) -> GpuMaterial {
    let (mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0.0, 0.5),
        AlphaMode::Mask(c) => (1.0, c),
        AlphaMode::Blend => (2.0, 0.0),
    };
    GpuMaterial {
        base_color: m.base_color.to_array(),
        emissive: m.emissive.extend(0.0).to_array(),
        params: [
            m.metallic.clamp(0.0, 1.0),
            m.roughness.clamp(0.0, 1.0),
            m.normal_texture.map_or(1.0, |t| t.scale),
            m.occlusion_texture.map_or(1.0, |t| t.scale),
        ],
        alpha: [
            mode,
            cutoff,
            if m.double_sided { 1.0 } else { 0.0 },
            if m.unlit { 1.0 } else { 0.0 },
        ],
        slots: [
            slot(m.base_color_texture.as_ref()),
            slot(m.metallic_roughness_texture.as_ref()),
            slot(m.normal_texture.as_ref()),
            slot(m.occlusion_texture.as_ref()),
            slot(m.emissive_texture.as_ref()),
        ],
    }
}

/// One [`GpuMaterialState`] per material of `asset`, then the default material's last.
pub(super) fn upload_materials(cx: &UploadContext<'_>, asset: &Asset) -> Vec<GpuMaterialState> {
    let device = cx.device;
    // One texture per (image, colour space) actually used.
    let mut views: Vec<[Option<wgpu::TextureView>; 2]> = vec![[None, None]; asset.images.len()];
    let mut samplers: Vec<(puppetry_gltf::Sampler, wgpu::Sampler)> = Vec::new();
    let mut out = Vec::with_capacity(asset.materials.len() + 1);
    let default = Material::default();
    for m in asset.materials.iter().chain(std::iter::once(&default)) {
        let constants = material_constants(m);
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("material constants"),
            contents: bytemuck::bytes_of(&constants),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let refs = [
            (m.base_color_texture, true),
            (m.metallic_roughness_texture, false),
            (m.normal_texture, false),
            (m.occlusion_texture, false),
            (m.emissive_texture, true),
        ];
        let mut tex_views = Vec::with_capacity(5);
        let mut tex_samplers = Vec::with_capacity(5);
        for (i, (r, srgb)) in refs.iter().enumerate() {
            match r {
                Some(r) => {
                    let tex = asset.textures[r.texture];
                    let slot = &mut views[tex.image][usize::from(*srgb)];
                    let view = slot
                        .get_or_insert_with(|| {
                            cx.mipmaps
                                .upload(device, cx.queue, &asset.images[tex.image], *srgb)
                        })
                        .clone();
                    tex_views.push(view);
                    let s = match samplers.iter().find(|(k, _)| *k == tex.sampler) {
                        Some((_, s)) => s.clone(),
                        None => {
                            let s = texture::sampler(device, &tex.sampler);
                            samplers.push((tex.sampler, s.clone()));
                            s
                        }
                    };
                    tex_samplers.push(s);
                }
                None => {
                    tex_views.push(if i == 2 {
                        cx.flat_normal.clone()
                    } else {
                        cx.white.clone()
                    });
                    tex_samplers.push(cx.default_sampler.clone());
                }
            }
        }
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }];
        for (i, v) in tex_views.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 1 + i as u32,
                resource: wgpu::BindingResource::TextureView(v),
            });
        }
        for (i, s) in tex_samplers.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 6 + i as u32,
                resource: wgpu::BindingResource::Sampler(s),
            });
        }
        out.push(GpuMaterialState {
            bind_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("material bind group"),
                layout: cx.material_layout,
                entries: &entries,
            }),
            alpha: m.alpha_mode,
            double_sided: m.double_sided,
            uniform,
            base: constants,
            wanted: constants,
            written: constants,
        });
    }
    out
}

// The size the material uniform must keep (checked in gpu_types too).
const _: () = assert!(size_of::<GpuMaterial>() == 224);
