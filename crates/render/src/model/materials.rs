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
use crate::gpu_types::{GpuMaterial, GpuTextureSlot, MATERIAL_TEXTURES};
use crate::texture;
use glam::Vec3;
use puppetry_gltf::{AlphaMode, Asset, Material, TextureRef};
use wgpu::util::DeviceExt;

/// Material state on the GPU.
#[derive(Debug)]
pub(crate) struct GpuMaterialState {
    pub bind_group: wgpu::BindGroup,
    pub alpha: AlphaMode,
    pub double_sided: bool,
    /// The layers the PBR pipeline compiles in for this material ([`LayerFeatures`]).
    pub features: LayerFeatures,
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
        ior: [ior_f0(m.ior), m.ior.max(1.0), 0.0, 0.0],
        specular: m
            .specular
            .color
            .max(Vec3::ZERO)
            .extend(m.specular.factor.clamp(0.0, 1.0))
            .to_array(),
        clearcoat: [
            m.clearcoat.factor.clamp(0.0, 1.0),
            m.clearcoat.roughness.clamp(0.0, 1.0),
            m.clearcoat.normal_texture.map_or(1.0, |t| t.scale),
            0.0,
        ],
        sheen: m
            .sheen
            .color
            .clamp(Vec3::ZERO, Vec3::ONE)
            .extend(m.sheen.roughness.clamp(0.0, 1.0))
            .to_array(),
        transmission: [
            m.transmission.factor.clamp(0.0, 1.0),
            m.volume.thickness.max(0.0),
            if m.volume.attenuation_distance.is_finite() && m.volume.attenuation_distance > 0.0 {
                m.volume.attenuation_distance
            } else {
                0.0
            },
            0.0,
        ],
        attenuation: m
            .volume
            .attenuation_color
            .clamp(Vec3::ZERO, Vec3::ONE)
            .extend(0.0)
            .to_array(),
        iridescence: [
            m.iridescence.factor.clamp(0.0, 1.0),
            m.iridescence.ior.max(1.0),
            m.iridescence.thickness_min.max(0.0),
            m.iridescence.thickness_max.max(0.0),
        ],
        anisotropy: [
            m.anisotropy.strength.clamp(0.0, 1.0),
            m.anisotropy.rotation.cos(),
            m.anisotropy.rotation.sin(),
            0.0,
        ],
        slots: texture_refs(m).map(|(r, _)| slot(r.as_ref())),
    }
}

/// F0 of a dielectric of index `ior` seen from air: ((ior − 1) / (ior + 1))².
fn ior_f0(ior: f32) -> f32 {
    let ior = ior.max(1.0);
    ((ior - 1.0) / (ior + 1.0)).powi(2)
}

/// A material's textures in slot order ([`MATERIAL_TEXTURES`]), each with whether it is
/// sRGB-encoded colour.
fn texture_refs(m: &Material) -> [(Option<TextureRef>, bool); MATERIAL_TEXTURES] {
    [
        (m.base_color_texture, true),
        (m.metallic_roughness_texture, false),
        (m.normal_texture, false),
        (m.occlusion_texture, false),
        (m.emissive_texture, true),
        (m.specular.texture, false),
        (m.specular.color_texture, true),
        (m.clearcoat.texture, false),
        (m.clearcoat.roughness_texture, false),
        (m.clearcoat.normal_texture, false),
        (m.sheen.color_texture, true),
        (m.sheen.roughness_texture, false),
        (m.transmission.texture, false),
        (m.volume.thickness_texture, false),
        (m.iridescence.texture, false),
        (m.iridescence.thickness_texture, false),
        (m.anisotropy.texture, false),
    ]
}

/// The optional parts of the PBR fragment shader a material needs, as a bit set: the PBR
/// pass compiles a pipeline per set (override constants in shaders/pbr.wgsl), so a
/// material without a layer or a texture does not run its code (lavapipe executes both
/// sides of a branch on a uniform: compiling the unused layers out made CesiumMan's frame
/// 13–18 % faster, the unused core texture fetches another 7–8 %).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct LayerFeatures(pub u16);

impl LayerFeatures {
    /// Any layer texture is bound (`LAYER_TEXTURES`).
    pub const TEXTURES: u16 = 1;
    /// `CLEARCOAT`.
    pub const CLEARCOAT: u16 = 2;
    /// `SHEEN`.
    pub const SHEEN: u16 = 4;
    /// `IRIDESCENCE`.
    pub const IRIDESCENCE: u16 = 8;
    /// `ANISOTROPY`.
    pub const ANISOTROPY: u16 = 16;
    /// `TRANSMISSION` (with the volume).
    pub const TRANSMISSION: u16 = 32;
    /// The core textures: base colour, metallic-roughness, normal, occlusion, emissive
    /// (`BASE_TEXTURE` … `EMISSIVE_TEXTURE`), bits 6..=10 in slot order.
    pub const CORE_TEXTURES: [u16; 5] = [64, 128, 256, 512, 1024];
    /// `ALPHA_MODE` 1: alpha mask (the only pipelines with a `discard`).
    pub const ALPHA_MASK: u16 = 2048;
    /// `ALPHA_MODE` 2: alpha blend.
    pub const ALPHA_BLEND: u16 = 4096;
    /// `UNLIT`: KHR_materials_unlit.
    pub const UNLIT: u16 = 8192;
    /// The boolean override constants' names, by bit.
    pub const NAMES: [(u16, &'static str); 12] = [
        (Self::TEXTURES, "LAYER_TEXTURES"),
        (Self::CLEARCOAT, "CLEARCOAT"),
        (Self::SHEEN, "SHEEN"),
        (Self::IRIDESCENCE, "IRIDESCENCE"),
        (Self::ANISOTROPY, "ANISOTROPY"),
        (Self::TRANSMISSION, "TRANSMISSION"),
        (Self::CORE_TEXTURES[0], "BASE_TEXTURE"),
        (Self::CORE_TEXTURES[1], "MR_TEXTURE"),
        (Self::CORE_TEXTURES[2], "NORMAL_TEXTURE"),
        (Self::CORE_TEXTURES[3], "OCCLUSION_TEXTURE"),
        (Self::CORE_TEXTURES[4], "EMISSIVE_TEXTURE"),
        (Self::UNLIT, "UNLIT"),
    ];

    /// What material `index` of `asset` needs: each layer it has (values other than the
    /// extension's defaults) or that a KHR_animation_pointer clip animates, and layer
    /// textures when it binds any.
    fn of(asset: &Asset, index: usize, m: &Material) -> Self {
        use puppetry_gltf::{LayerField as L, MaterialField, PropertyTarget};
        let d = Material::default();
        let mut bits = 0;
        let animated = |fields: &[L]| {
            asset.property_animation.properties.iter().any(|p| {
                matches!(p.target, PropertyTarget::Material { material, field: MaterialField::Layer(f) }
                    if material == index && fields.contains(&f))
            })
        };
        let refs = texture_refs(m);
        if refs[5..].iter().any(|(r, _)| r.is_some()) {
            bits |= Self::TEXTURES;
        }
        for (bit, (r, _)) in Self::CORE_TEXTURES.iter().zip(&refs) {
            if r.is_some() {
                bits |= bit;
            }
        }
        bits |= match m.alpha_mode {
            AlphaMode::Opaque => 0,
            AlphaMode::Mask(_) => Self::ALPHA_MASK,
            AlphaMode::Blend => Self::ALPHA_BLEND,
        };
        if m.unlit {
            bits |= Self::UNLIT;
        }
        if m.clearcoat != d.clearcoat || animated(&[L::ClearcoatFactor, L::ClearcoatRoughness]) {
            bits |= Self::CLEARCOAT;
        }
        if m.sheen != d.sheen || animated(&[L::SheenColor, L::SheenRoughness]) {
            bits |= Self::SHEEN;
        }
        if m.iridescence != d.iridescence
            || animated(&[
                L::IridescenceFactor,
                L::IridescenceIor,
                L::IridescenceThicknessMinimum,
                L::IridescenceThicknessMaximum,
            ])
        {
            bits |= Self::IRIDESCENCE;
        }
        if m.anisotropy != d.anisotropy || animated(&[L::AnisotropyStrength, L::AnisotropyRotation])
        {
            bits |= Self::ANISOTROPY;
        }
        if m.transmission != d.transmission
            || animated(&[
                L::Transmission,
                L::Thickness,
                L::AttenuationDistance,
                L::AttenuationColor,
            ])
        {
            bits |= Self::TRANSMISSION;
        }
        Self(bits)
    }

    /// Alpha blended (`ALPHA_MODE` 2): drawn after the opaque primitives, without depth
    /// writes.
    pub fn blended(self) -> bool {
        self.0 & Self::ALPHA_BLEND != 0
    }

    /// Has a transmission layer: drawn over the scene behind (`crate::pass::behind`), and
    /// not into it.
    pub fn transmissive(self) -> bool {
        self.0 & Self::TRANSMISSION != 0
    }

    /// The override constants for the PBR fragment stage.
    pub fn constants(self) -> Vec<(&'static str, f64)> {
        let alpha_mode = if self.0 & Self::ALPHA_MASK != 0 {
            1.0
        } else if self.0 & Self::ALPHA_BLEND != 0 {
            2.0
        } else {
            0.0
        };
        Self::NAMES
            .iter()
            .map(|&(bit, name)| (name, if self.0 & bit != 0 { 1.0 } else { 0.0 }))
            .chain([("ALPHA_MODE", alpha_mode)])
            .collect()
    }
}

/// The slots whose empty binding is a flat normal rather than white.
const NORMAL_SLOTS: [usize; 2] = [2, 9];
/// Slots with a sampler of their own (the glTF sampler of their texture); the layer
/// textures after them share one.
const OWN_SAMPLERS: usize = 5;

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
        let refs = texture_refs(m);
        let mut tex_views = Vec::with_capacity(MATERIAL_TEXTURES);
        let mut tex_samplers = Vec::with_capacity(OWN_SAMPLERS + 1);
        // The layer textures share one sampler: the first one's.
        let mut layer_sampler: Option<puppetry_gltf::Sampler> = None;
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
                    if i < OWN_SAMPLERS {
                        tex_samplers.push(sampler_for(device, &mut samplers, tex.sampler));
                    } else {
                        match layer_sampler {
                            None => layer_sampler = Some(tex.sampler),
                            Some(first) if first != tex.sampler => log::warn!(
                                "puppetry-render: material {:?}: its layer textures use different samplers; all are sampled with the first one's ({first:?})",
                                m.name
                            ),
                            Some(_) => {}
                        }
                    }
                }
                None => {
                    tex_views.push(if NORMAL_SLOTS.contains(&i) {
                        cx.flat_normal.clone()
                    } else {
                        cx.white.clone()
                    });
                    if i < OWN_SAMPLERS {
                        tex_samplers.push(cx.default_sampler.clone());
                    }
                }
            }
        }
        tex_samplers.push(match layer_sampler {
            Some(s) => sampler_for(device, &mut samplers, s),
            None => cx.default_sampler.clone(),
        });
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
                binding: 1 + MATERIAL_TEXTURES as u32 + i as u32,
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
            features: asset
                .materials
                .get(out.len())
                .map_or(LayerFeatures::default(), |am| {
                    LayerFeatures::of(asset, out.len(), am)
                }),
            uniform,
            base: constants,
            wanted: constants,
            written: constants,
        });
    }
    out
}

/// The sampler for `key`, made once per distinct glTF sampler.
fn sampler_for(
    device: &wgpu::Device,
    made: &mut Vec<(puppetry_gltf::Sampler, wgpu::Sampler)>,
    key: puppetry_gltf::Sampler,
) -> wgpu::Sampler {
    if let Some((_, s)) = made.iter().find(|(k, _)| *k == key) {
        return s.clone();
    }
    let s = texture::sampler(device, &key);
    made.push((key, s.clone()));
    s
}

// The size the material uniform must keep (checked in gpu_types too).
const _: () = assert!(size_of::<GpuMaterial>() == 736);

#[cfg(test)]
mod tests {
    use super::*;
    use puppetry_gltf::{
        AnimatedProperty, Clearcoat, LayerField, MaterialField, PropertyTarget, TextureRef,
        TextureTransform, Transmission,
    };

    #[test]
    fn a_pipeline_compiles_in_the_layers_a_material_has_or_animates() {
        let with = |f: fn(&mut Material)| {
            let mut m = Material::default();
            f(&mut m);
            m
        };
        let mut asset = Asset {
            materials: vec![
                Material::default(),
                with(|m| {
                    m.clearcoat = Clearcoat {
                        factor: 1.0,
                        ..Clearcoat::default()
                    };
                }),
                with(|m| {
                    m.transmission = Transmission {
                        factor: 0.5,
                        texture: Some(TextureRef {
                            texture: 0,
                            tex_coord: 0,
                            transform: TextureTransform::default(),
                            scale: 1.0,
                        }),
                    };
                }),
                // IOR and specular need no code of their own (constants only).
                with(|m| m.ior = 2.0),
            ],
            ..Asset::default()
        };
        let of = |a: &Asset, i: usize| LayerFeatures::of(a, i, &a.materials[i]).0;
        assert_eq!(of(&asset, 0), 0);
        assert_eq!(of(&asset, 1), LayerFeatures::CLEARCOAT);
        assert_eq!(
            of(&asset, 2),
            LayerFeatures::TRANSMISSION | LayerFeatures::TEXTURES
        );
        assert_eq!(of(&asset, 3), 0);
        // A clip animating material 0's sheen colour: its pipeline needs the sheen code
        // although the file's value is the default.
        asset.property_animation.properties.push(AnimatedProperty {
            pointer: "/materials/0/extensions/KHR_materials_sheen/sheenColorFactor".into(),
            target: PropertyTarget::Material {
                material: 0,
                field: MaterialField::Layer(LayerField::SheenColor),
            },
        });
        assert_eq!(of(&asset, 0), LayerFeatures::SHEEN);
        assert_eq!(of(&asset, 3), 0, "another material's animation");
        // The core textures a material binds get their fetch, the others none.
        asset.materials[3].base_color_texture = asset.materials[2].transmission.texture;
        assert_eq!(of(&asset, 3), LayerFeatures::CORE_TEXTURES[0]);
        let constants = LayerFeatures(LayerFeatures::SHEEN).constants();
        assert!(constants.contains(&("SHEEN", 1.0)) && constants.contains(&("CLEARCOAT", 0.0)));
        assert_eq!(constants.len(), LayerFeatures::NAMES.len() + 1);
        assert!(constants.contains(&("ALPHA_MODE", 0.0)) && constants.contains(&("UNLIT", 0.0)));
        // The alpha mode and KHR_materials_unlit are compiled in too.
        asset.materials[0].alpha_mode = AlphaMode::Mask(0.5);
        asset.materials[0].unlit = true;
        let bits = of(&asset, 0);
        assert_eq!(
            bits,
            LayerFeatures::SHEEN | LayerFeatures::ALPHA_MASK | LayerFeatures::UNLIT
        );
        let constants = LayerFeatures(bits).constants();
        assert!(constants.contains(&("ALPHA_MODE", 1.0)) && constants.contains(&("UNLIT", 1.0)));
        assert!(!LayerFeatures(bits).blended());
        asset.materials[0].alpha_mode = AlphaMode::Blend;
        let constants = LayerFeatures(of(&asset, 0)).constants();
        assert!(constants.contains(&("ALPHA_MODE", 2.0)));
        assert!(LayerFeatures(of(&asset, 0)).blended());
    }
}
