//! Materials, textures and samplers (metallic-roughness, `KHR_texture_transform`,
//! `KHR_materials_emissive_strength`, `KHR_materials_unlit`, and the layers of
//! `KHR_materials_ior`, `_specular`, `_clearcoat`, `_sheen`, `_transmission`, `_volume`,
//! `_iridescence` and `_anisotropy`).

use super::{R, check_index, finite, invalid};
use crate::asset::{
    AlphaMode, Anisotropy, Clearcoat, Filter, Iridescence, Material, Sampler, Sheen, Specular,
    Texture, TextureRef, TextureTransform, Transmission, Volume, Wrap,
};
use crate::json;
use crate::warning::{WarningCode as W, Warnings};
use glam::{Vec2, Vec3, Vec4};

pub(super) fn texture(doc: &json::Root, i: usize, t: &json::Texture, images: usize) -> R<Texture> {
    let ptr = format!("/textures/{i}");
    // KHR_texture_basisu's KTX2 image is preferred to the fallback `source`.
    let basisu = t.extensions.as_ref().and_then(|e| e.basisu.as_ref());
    let image = match (basisu, t.source) {
        (Some(b), _) => check_index(
            format!("{ptr}/extensions/KHR_texture_basisu/source"),
            "image",
            b.source,
            images,
        )?,
        (None, Some(s)) => check_index(format!("{ptr}/source"), "image", s, images)?,
        (None, None) => {
            return Err(invalid(
                ptr,
                "texture has no source (images given only by an extension other than KHR_texture_basisu are not supported)",
            ));
        }
    };
    let sampler = match t.sampler {
        Some(s) => {
            check_index(format!("{ptr}/sampler"), "sampler", s, doc.samplers.len())?;
            let sm = doc
                .samplers
                .get(s)
                .ok_or_else(|| invalid(&ptr, "sampler vanished"))?;
            sampler(s, sm)?
        }
        None => Sampler::default(),
    };
    Ok(Texture { image, sampler })
}

pub(super) fn sampler(s: usize, sm: &json::Sampler) -> R<Sampler> {
    let ptr = format!("/samplers/{s}");
    let mag = match sm.mag_filter {
        None | Some(9729) => Filter::Linear,
        Some(9728) => Filter::Nearest,
        Some(x) => {
            return Err(invalid(
                format!("{ptr}/magFilter"),
                format!("magFilter {x} is not 9728 or 9729"),
            ));
        }
    };
    let (min, mipmap) = match sm.min_filter {
        None => (Filter::Linear, Some(Filter::Linear)),
        Some(9728) => (Filter::Nearest, None),
        Some(9729) => (Filter::Linear, None),
        Some(9984) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(9985) => (Filter::Linear, Some(Filter::Nearest)),
        Some(9986) => (Filter::Nearest, Some(Filter::Linear)),
        Some(9987) => (Filter::Linear, Some(Filter::Linear)),
        Some(x) => {
            return Err(invalid(
                format!("{ptr}/minFilter"),
                format!("minFilter {x} is not one of 9728, 9729, 9984..=9987"),
            ));
        }
    };
    let wrap = |v: Option<u32>, name: &str| -> R<Wrap> {
        match v {
            None | Some(10497) => Ok(Wrap::Repeat),
            Some(33071) => Ok(Wrap::ClampToEdge),
            Some(33648) => Ok(Wrap::MirroredRepeat),
            Some(x) => Err(invalid(
                format!("{ptr}/{name}"),
                format!("{name} {x} is not 10497, 33071 or 33648"),
            )),
        }
    };
    Ok(Sampler {
        mag,
        min,
        mipmap,
        wrap_s: wrap(sm.wrap_s, "wrapS")?,
        wrap_t: wrap(sm.wrap_t, "wrapT")?,
    })
}

pub(super) fn texture_ref(
    ptr: String,
    info: Option<&json::TextureInfo>,
    textures: usize,
    kind: u8,
) -> R<Option<TextureRef>> {
    let Some(info) = info else { return Ok(None) };
    let texture = check_index(format!("{ptr}/index"), "texture", info.index, textures)?;
    let mut transform = TextureTransform::default();
    if let Some(tt) = info
        .extensions
        .as_ref()
        .and_then(|e| e.texture_transform.as_ref())
    {
        let tptr = format!("{ptr}/extensions/KHR_texture_transform");
        let offset = tt.offset.unwrap_or([0.0, 0.0]);
        let scale = tt.scale.unwrap_or([1.0, 1.0]);
        let rotation = tt.rotation.unwrap_or(0.0);
        finite(
            &tptr,
            "offset, rotation and scale",
            &[offset[0], offset[1], rotation, scale[0], scale[1]],
        )?;
        transform = TextureTransform {
            offset: Vec2::from_array(offset),
            rotation,
            scale: Vec2::from_array(scale),
            tex_coord: tt.tex_coord,
        };
    }
    let scale = match kind {
        1 => info.scale.unwrap_or(1.0),
        2 => info.strength.unwrap_or(1.0),
        _ => 1.0,
    };
    finite(&ptr, "scale/strength", &[scale])?;
    Ok(Some(TextureRef {
        texture,
        tex_coord: transform.tex_coord.unwrap_or(info.tex_coord),
        transform,
        scale,
    }))
}

/// Warns about factors outside 0..=1 (`pointer` names the property).
fn unit_range(warnings: &mut Warnings, pointer: String, what: &str, values: &[f32]) {
    if let Some(v) = values.iter().find(|v| !(0.0..=1.0).contains(*v)) {
        warnings.push(
            W::FactorOutOfRange,
            pointer,
            format!("{what} {values:?} has {v}, outside 0..=1; used as given"),
        );
    }
}

pub(super) fn material(
    i: usize,
    m: &json::Material,
    textures: usize,
    warnings: &mut Warnings,
) -> R<Material> {
    let ptr = format!("/materials/{i}");
    let pbr = m.pbr_metallic_roughness.as_ref();
    let pptr = format!("{ptr}/pbrMetallicRoughness");
    let base_color = pbr.and_then(|p| p.base_color_factor).unwrap_or([1.0; 4]);
    let metallic = pbr.and_then(|p| p.metallic_factor).unwrap_or(1.0);
    let roughness = pbr.and_then(|p| p.roughness_factor).unwrap_or(1.0);
    finite(
        &pptr,
        "factors",
        &[
            base_color[0],
            base_color[1],
            base_color[2],
            base_color[3],
            metallic,
            roughness,
        ],
    )?;
    let strength = m
        .extensions
        .as_ref()
        .and_then(|e| e.emissive_strength.as_ref())
        .and_then(|e| e.emissive_strength)
        .unwrap_or(1.0);
    let emissive = m.emissive_factor.unwrap_or([0.0; 3]);
    finite(
        &format!("{ptr}/emissiveFactor"),
        "emissive",
        &[emissive[0], emissive[1], emissive[2], strength],
    )?;
    if strength < 0.0 {
        return Err(invalid(
            format!("{ptr}/extensions/KHR_materials_emissive_strength/emissiveStrength"),
            format!("emissiveStrength {strength} is negative"),
        ));
    }
    if let Some(p) = pbr {
        if let Some(f) = p.base_color_factor {
            unit_range(
                warnings,
                format!("{pptr}/baseColorFactor"),
                "baseColorFactor",
                &f,
            );
        }
        if let Some(f) = p.metallic_factor {
            unit_range(
                warnings,
                format!("{pptr}/metallicFactor"),
                "metallicFactor",
                &[f],
            );
        }
        if let Some(f) = p.roughness_factor {
            unit_range(
                warnings,
                format!("{pptr}/roughnessFactor"),
                "roughnessFactor",
                &[f],
            );
        }
    }
    if let Some(f) = m.emissive_factor {
        unit_range(
            warnings,
            format!("{ptr}/emissiveFactor"),
            "emissiveFactor",
            &f,
        );
    }
    if let Some(f) = m.occlusion_texture.as_ref().and_then(|t| t.strength) {
        unit_range(
            warnings,
            format!("{ptr}/occlusionTexture/strength"),
            "occlusion strength",
            &[f],
        );
    }
    let alpha_mode = match m.alpha_mode.as_deref().unwrap_or("OPAQUE") {
        "OPAQUE" => AlphaMode::Opaque,
        "BLEND" => AlphaMode::Blend,
        "MASK" => {
            let c = m.alpha_cutoff.unwrap_or(0.5);
            if !(c.is_finite() && c >= 0.0) {
                return Err(invalid(
                    format!("{ptr}/alphaCutoff"),
                    format!("alphaCutoff {c} is not a finite value ≥ 0"),
                ));
            }
            if c > 1.0 {
                warnings.push(
                    W::FactorOutOfRange,
                    format!("{ptr}/alphaCutoff"),
                    format!("alphaCutoff {c} is above 1, so MASK discards every fragment"),
                );
            }
            AlphaMode::Mask(c)
        }
        other => {
            return Err(invalid(
                format!("{ptr}/alphaMode"),
                format!("alphaMode {other:?} is not OPAQUE, MASK or BLEND"),
            ));
        }
    };
    Ok(Material {
        name: m.name.clone(),
        base_color: Vec4::from_array(base_color),
        base_color_texture: texture_ref(
            format!("{pptr}/baseColorTexture"),
            pbr.and_then(|p| p.base_color_texture.as_ref()),
            textures,
            0,
        )?,
        metallic,
        roughness,
        metallic_roughness_texture: texture_ref(
            format!("{pptr}/metallicRoughnessTexture"),
            pbr.and_then(|p| p.metallic_roughness_texture.as_ref()),
            textures,
            0,
        )?,
        normal_texture: texture_ref(
            format!("{ptr}/normalTexture"),
            m.normal_texture.as_ref(),
            textures,
            1,
        )?,
        occlusion_texture: texture_ref(
            format!("{ptr}/occlusionTexture"),
            m.occlusion_texture.as_ref(),
            textures,
            2,
        )?,
        emissive: Vec3::from_array(emissive) * strength,
        emissive_texture: texture_ref(
            format!("{ptr}/emissiveTexture"),
            m.emissive_texture.as_ref(),
            textures,
            0,
        )?,
        alpha_mode,
        double_sided: m.double_sided,
        unlit: m.extensions.as_ref().is_some_and(|e| e.unlit.is_some()),
        ..layers(&ptr, m.extensions.as_ref(), textures, warnings)?
    })
}

/// A factor that must be finite: as given, with a warning when outside `0..=1`.
fn factor(warnings: &mut Warnings, ptr: &str, name: &str, v: Option<f32>, default: f32) -> R<f32> {
    let Some(v) = v else { return Ok(default) };
    finite(&format!("{ptr}/{name}"), name, &[v])?;
    unit_range(warnings, format!("{ptr}/{name}"), name, &[v]);
    Ok(v)
}

/// A linear RGB factor that must be finite, warned about outside `0..=1`.
fn color(
    warnings: &mut Warnings,
    ptr: &str,
    name: &str,
    v: Option<[f32; 3]>,
    default: Vec3,
) -> R<Vec3> {
    let Some(v) = v else { return Ok(default) };
    finite(&format!("{ptr}/{name}"), name, &v)?;
    unit_range(warnings, format!("{ptr}/{name}"), name, &v);
    Ok(Vec3::from_array(v))
}

/// A finite value `≥ min`; below it, a warning and `min`.
fn at_least(
    warnings: &mut Warnings,
    ptr: &str,
    name: &str,
    v: Option<f32>,
    default: f32,
    min: f32,
) -> R<f32> {
    let Some(v) = v else { return Ok(default) };
    finite(&format!("{ptr}/{name}"), name, &[v])?;
    if v < min {
        warnings.push(
            W::FactorOutOfRange,
            format!("{ptr}/{name}"),
            format!("{name} {v} is below {min}; {min} is used"),
        );
        return Ok(min);
    }
    Ok(v)
}

/// The material's layer extensions (the other fields of the result are defaults).
fn layers(
    ptr: &str,
    ext: Option<&json::MaterialExtensions>,
    textures: usize,
    warnings: &mut Warnings,
) -> R<Material> {
    let mut out = Material::default();
    let Some(ext) = ext else { return Ok(out) };
    let tex = |p: String, info: Option<&json::TextureInfo>, kind: u8| {
        texture_ref(p, info, textures, kind)
    };
    if let Some(e) = &ext.ior {
        let p = format!("{ptr}/extensions/KHR_materials_ior");
        out.ior = at_least(warnings, &p, "ior", e.ior, 1.5, 1.0)?;
    }
    if let Some(e) = &ext.specular {
        let p = format!("{ptr}/extensions/KHR_materials_specular");
        let color_factor = e.specular_color_factor;
        out.specular = Specular {
            factor: factor(warnings, &p, "specularFactor", e.specular_factor, 1.0)?,
            texture: tex(
                format!("{p}/specularTexture"),
                e.specular_texture.as_ref(),
                0,
            )?,
            // Colour factors above 1 are allowed by the extension (F0 is clamped to 1).
            color: match color_factor {
                None => Vec3::ONE,
                Some(c) => {
                    finite(
                        &format!("{p}/specularColorFactor"),
                        "specularColorFactor",
                        &c,
                    )?;
                    Vec3::from_array(c).max(Vec3::ZERO)
                }
            },
            color_texture: tex(
                format!("{p}/specularColorTexture"),
                e.specular_color_texture.as_ref(),
                0,
            )?,
        };
    }
    if let Some(e) = &ext.clearcoat {
        let p = format!("{ptr}/extensions/KHR_materials_clearcoat");
        out.clearcoat = Clearcoat {
            factor: factor(warnings, &p, "clearcoatFactor", e.clearcoat_factor, 0.0)?,
            texture: tex(
                format!("{p}/clearcoatTexture"),
                e.clearcoat_texture.as_ref(),
                0,
            )?,
            roughness: factor(
                warnings,
                &p,
                "clearcoatRoughnessFactor",
                e.clearcoat_roughness_factor,
                0.0,
            )?,
            roughness_texture: tex(
                format!("{p}/clearcoatRoughnessTexture"),
                e.clearcoat_roughness_texture.as_ref(),
                0,
            )?,
            normal_texture: tex(
                format!("{p}/clearcoatNormalTexture"),
                e.clearcoat_normal_texture.as_ref(),
                1,
            )?,
        };
    }
    if let Some(e) = &ext.sheen {
        let p = format!("{ptr}/extensions/KHR_materials_sheen");
        out.sheen = Sheen {
            color: color(
                warnings,
                &p,
                "sheenColorFactor",
                e.sheen_color_factor,
                Vec3::ZERO,
            )?,
            color_texture: tex(
                format!("{p}/sheenColorTexture"),
                e.sheen_color_texture.as_ref(),
                0,
            )?,
            roughness: factor(
                warnings,
                &p,
                "sheenRoughnessFactor",
                e.sheen_roughness_factor,
                0.0,
            )?,
            roughness_texture: tex(
                format!("{p}/sheenRoughnessTexture"),
                e.sheen_roughness_texture.as_ref(),
                0,
            )?,
        };
    }
    if let Some(e) = &ext.transmission {
        let p = format!("{ptr}/extensions/KHR_materials_transmission");
        out.transmission = Transmission {
            factor: factor(
                warnings,
                &p,
                "transmissionFactor",
                e.transmission_factor,
                0.0,
            )?,
            texture: tex(
                format!("{p}/transmissionTexture"),
                e.transmission_texture.as_ref(),
                0,
            )?,
        };
    }
    if let Some(e) = &ext.volume {
        let p = format!("{ptr}/extensions/KHR_materials_volume");
        let mut distance = f32::INFINITY;
        if let Some(d) = e.attenuation_distance {
            // JSON has no infinity: a huge number is as good as none.
            if d.is_nan() {
                finite(
                    &format!("{p}/attenuationDistance"),
                    "attenuationDistance",
                    &[d],
                )?;
            }
            if d > 0.0 {
                distance = d;
            } else {
                warnings.push(
                    W::FactorOutOfRange,
                    format!("{p}/attenuationDistance"),
                    format!("attenuationDistance {d} is not positive; no attenuation is used"),
                );
            }
        }
        out.volume = Volume {
            thickness: at_least(
                warnings,
                &p,
                "thicknessFactor",
                e.thickness_factor,
                0.0,
                0.0,
            )?,
            thickness_texture: tex(
                format!("{p}/thicknessTexture"),
                e.thickness_texture.as_ref(),
                0,
            )?,
            attenuation_distance: distance,
            attenuation_color: color(
                warnings,
                &p,
                "attenuationColor",
                e.attenuation_color,
                Vec3::ONE,
            )?,
        };
    }
    if let Some(e) = &ext.iridescence {
        let p = format!("{ptr}/extensions/KHR_materials_iridescence");
        let d = Iridescence::default();
        out.iridescence = Iridescence {
            factor: factor(warnings, &p, "iridescenceFactor", e.iridescence_factor, 0.0)?,
            texture: tex(
                format!("{p}/iridescenceTexture"),
                e.iridescence_texture.as_ref(),
                0,
            )?,
            ior: at_least(
                warnings,
                &p,
                "iridescenceIor",
                e.iridescence_ior,
                d.ior,
                1.0,
            )?,
            thickness_min: at_least(
                warnings,
                &p,
                "iridescenceThicknessMinimum",
                e.iridescence_thickness_minimum,
                d.thickness_min,
                0.0,
            )?,
            thickness_max: at_least(
                warnings,
                &p,
                "iridescenceThicknessMaximum",
                e.iridescence_thickness_maximum,
                d.thickness_max,
                0.0,
            )?,
            thickness_texture: tex(
                format!("{p}/iridescenceThicknessTexture"),
                e.iridescence_thickness_texture.as_ref(),
                0,
            )?,
        };
    }
    if let Some(e) = &ext.anisotropy {
        let p = format!("{ptr}/extensions/KHR_materials_anisotropy");
        let rotation = e.anisotropy_rotation.unwrap_or(0.0);
        finite(
            &format!("{p}/anisotropyRotation"),
            "anisotropyRotation",
            &[rotation],
        )?;
        out.anisotropy = Anisotropy {
            strength: factor(
                warnings,
                &p,
                "anisotropyStrength",
                e.anisotropy_strength,
                0.0,
            )?,
            rotation,
            texture: tex(
                format!("{p}/anisotropyTexture"),
                e.anisotropy_texture.as_ref(),
                0,
            )?,
        };
    }
    Ok(out)
}
