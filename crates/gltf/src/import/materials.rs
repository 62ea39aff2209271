//! Materials, textures and samplers (metallic-roughness, `KHR_texture_transform`,
//! `KHR_materials_emissive_strength`, `KHR_materials_unlit`).

use super::{R, check_index, finite, invalid};
use crate::asset::{
    AlphaMode, Filter, Material, Sampler, Texture, TextureRef, TextureTransform, Wrap,
};
use crate::json;
use crate::warning::{WarningCode as W, Warnings};
use glam::{Vec2, Vec3, Vec4};

pub(super) fn texture(doc: &json::Root, i: usize, t: &json::Texture, images: usize) -> R<Texture> {
    let ptr = format!("/textures/{i}");
    let image = match t.source {
        Some(s) => check_index(format!("{ptr}/source"), "image", s, images)?,
        None => {
            return Err(invalid(
                ptr,
                "texture has no source (images given only by an extension are not supported)",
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
    })
}
