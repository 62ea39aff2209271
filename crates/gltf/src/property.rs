//! `KHR_animation_pointer`: what an imported file animates besides node transforms and
//! morph weights, and how a frame's sampled values become the materials it is drawn with.
//!
//! ```text
//!  channel { path: "pointer", extensions.KHR_animation_pointer.pointer: "/materials/0/…" }
//!    ──import (parse, check the index, the accessor's type and count)──▶
//!       PropertyAnimation { properties (one per pointer), tracks (per clip), channels }
//!  frame: anim::blend_properties(layers, tracks) ──▶ values by property
//!    ──PropertyAnimation::apply──▶ the asset's materials with those values ──▶ renderer
//! ```
//!
//! Node pointers (`/nodes/N/translation|rotation|scale|weights`) become ordinary clip
//! tracks at import; they are listed in [`PropertyAnimation::channels`] only. A pointer the
//! importer cannot represent is listed there with the reason, and warned about
//! ([`crate::WarningCode::AnimationPointerNotSupported`]), never dropped silently.

use crate::asset::{AlphaMode, Light, LightKind, Material, TextureRef};
use glam::{Vec2, Vec3, Vec4};
use puppetry_anim::PropertyTrack;

/// Longest JSON pointer import reads, in bytes; a longer one is refused.
pub const MAX_POINTER_LEN: usize = 512;

/// One of a material's five texture references.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureSlot {
    /// `pbrMetallicRoughness/baseColorTexture`.
    BaseColor,
    /// `pbrMetallicRoughness/metallicRoughnessTexture`.
    MetallicRoughness,
    /// `normalTexture`.
    Normal,
    /// `occlusionTexture`.
    Occlusion,
    /// `emissiveTexture`.
    Emissive,
}

impl TextureSlot {
    /// Every slot.
    pub const ALL: [Self; 5] = [
        Self::BaseColor,
        Self::MetallicRoughness,
        Self::Normal,
        Self::Occlusion,
        Self::Emissive,
    ];

    /// The JSON path of the texture info inside a material (`pbrMetallicRoughness/…`).
    #[must_use]
    pub const fn json_path(self) -> &'static str {
        match self {
            Self::BaseColor => "pbrMetallicRoughness/baseColorTexture",
            Self::MetallicRoughness => "pbrMetallicRoughness/metallicRoughnessTexture",
            Self::Normal => "normalTexture",
            Self::Occlusion => "occlusionTexture",
            Self::Emissive => "emissiveTexture",
        }
    }

    /// The slot's reference in `m`.
    #[must_use]
    pub fn of(self, m: &Material) -> Option<&TextureRef> {
        match self {
            Self::BaseColor => m.base_color_texture.as_ref(),
            Self::MetallicRoughness => m.metallic_roughness_texture.as_ref(),
            Self::Normal => m.normal_texture.as_ref(),
            Self::Occlusion => m.occlusion_texture.as_ref(),
            Self::Emissive => m.emissive_texture.as_ref(),
        }
    }

    fn of_mut(self, m: &mut Material) -> Option<&mut TextureRef> {
        match self {
            Self::BaseColor => m.base_color_texture.as_mut(),
            Self::MetallicRoughness => m.metallic_roughness_texture.as_mut(),
            Self::Normal => m.normal_texture.as_mut(),
            Self::Occlusion => m.occlusion_texture.as_mut(),
            Self::Emissive => m.emissive_texture.as_mut(),
        }
    }
}

/// An animatable field of a material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MaterialField {
    /// `pbrMetallicRoughness/baseColorFactor`: linear RGBA (4 floats).
    BaseColor,
    /// `pbrMetallicRoughness/metallicFactor`.
    Metallic,
    /// `pbrMetallicRoughness/roughnessFactor`.
    Roughness,
    /// `emissiveFactor`: linear RGB (3 floats), multiplied by the emissive strength.
    EmissiveFactor,
    /// `extensions/KHR_materials_emissive_strength/emissiveStrength`.
    EmissiveStrength,
    /// `alphaCutoff` (used by `MASK` materials only).
    AlphaCutoff,
    /// `normalTexture/scale`.
    NormalScale,
    /// `occlusionTexture/strength`.
    OcclusionStrength,
    /// `…Texture/extensions/KHR_texture_transform/offset` (2 floats, UV units).
    TextureOffset(TextureSlot),
    /// `…Texture/extensions/KHR_texture_transform/rotation` (radians).
    TextureRotation(TextureSlot),
    /// `…Texture/extensions/KHR_texture_transform/scale` (2 floats).
    TextureScale(TextureSlot),
    /// A factor of a `KHR_materials_*` layer extension
    /// (`extensions/KHR_materials_clearcoat/clearcoatFactor`, …).
    Layer(LayerField),
}

/// An animatable factor of the `KHR_materials_*` layer extensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LayerField {
    /// `KHR_materials_ior/ior`.
    Ior,
    /// `KHR_materials_specular/specularFactor`.
    SpecularFactor,
    /// `KHR_materials_specular/specularColorFactor` (3 floats).
    SpecularColor,
    /// `KHR_materials_clearcoat/clearcoatFactor`.
    ClearcoatFactor,
    /// `KHR_materials_clearcoat/clearcoatRoughnessFactor`.
    ClearcoatRoughness,
    /// `KHR_materials_sheen/sheenColorFactor` (3 floats).
    SheenColor,
    /// `KHR_materials_sheen/sheenRoughnessFactor`.
    SheenRoughness,
    /// `KHR_materials_transmission/transmissionFactor`.
    Transmission,
    /// `KHR_materials_volume/thicknessFactor`.
    Thickness,
    /// `KHR_materials_volume/attenuationDistance`.
    AttenuationDistance,
    /// `KHR_materials_volume/attenuationColor` (3 floats).
    AttenuationColor,
    /// `KHR_materials_iridescence/iridescenceFactor`.
    IridescenceFactor,
    /// `KHR_materials_iridescence/iridescenceIor`.
    IridescenceIor,
    /// `KHR_materials_iridescence/iridescenceThicknessMinimum`.
    IridescenceThicknessMinimum,
    /// `KHR_materials_iridescence/iridescenceThicknessMaximum`.
    IridescenceThicknessMaximum,
    /// `KHR_materials_anisotropy/anisotropyStrength`.
    AnisotropyStrength,
    /// `KHR_materials_anisotropy/anisotropyRotation`.
    AnisotropyRotation,
}

/// Each layer field with its extension, property name and width.
const LAYER_FIELDS: [(LayerField, &str, &str, usize); 17] = [
    (LayerField::Ior, "KHR_materials_ior", "ior", 1),
    (
        LayerField::SpecularFactor,
        "KHR_materials_specular",
        "specularFactor",
        1,
    ),
    (
        LayerField::SpecularColor,
        "KHR_materials_specular",
        "specularColorFactor",
        3,
    ),
    (
        LayerField::ClearcoatFactor,
        "KHR_materials_clearcoat",
        "clearcoatFactor",
        1,
    ),
    (
        LayerField::ClearcoatRoughness,
        "KHR_materials_clearcoat",
        "clearcoatRoughnessFactor",
        1,
    ),
    (
        LayerField::SheenColor,
        "KHR_materials_sheen",
        "sheenColorFactor",
        3,
    ),
    (
        LayerField::SheenRoughness,
        "KHR_materials_sheen",
        "sheenRoughnessFactor",
        1,
    ),
    (
        LayerField::Transmission,
        "KHR_materials_transmission",
        "transmissionFactor",
        1,
    ),
    (
        LayerField::Thickness,
        "KHR_materials_volume",
        "thicknessFactor",
        1,
    ),
    (
        LayerField::AttenuationDistance,
        "KHR_materials_volume",
        "attenuationDistance",
        1,
    ),
    (
        LayerField::AttenuationColor,
        "KHR_materials_volume",
        "attenuationColor",
        3,
    ),
    (
        LayerField::IridescenceFactor,
        "KHR_materials_iridescence",
        "iridescenceFactor",
        1,
    ),
    (
        LayerField::IridescenceIor,
        "KHR_materials_iridescence",
        "iridescenceIor",
        1,
    ),
    (
        LayerField::IridescenceThicknessMinimum,
        "KHR_materials_iridescence",
        "iridescenceThicknessMinimum",
        1,
    ),
    (
        LayerField::IridescenceThicknessMaximum,
        "KHR_materials_iridescence",
        "iridescenceThicknessMaximum",
        1,
    ),
    (
        LayerField::AnisotropyStrength,
        "KHR_materials_anisotropy",
        "anisotropyStrength",
        1,
    ),
    (
        LayerField::AnisotropyRotation,
        "KHR_materials_anisotropy",
        "anisotropyRotation",
        1,
    ),
];

impl LayerField {
    /// The field `extensions/EXTENSION/PROPERTY` names, if it is one.
    #[must_use]
    pub fn from_pointer(extension: &str, property: &str) -> Option<Self> {
        LAYER_FIELDS
            .iter()
            .find(|(_, e, p, _)| *e == extension && *p == property)
            .map(|(f, ..)| *f)
    }

    fn entry(self) -> (LayerField, &'static str, &'static str, usize) {
        LAYER_FIELDS
            .iter()
            .copied()
            .find(|(f, ..)| *f == self)
            .unwrap_or((self, "", "", 1))
    }

    /// The extension (`KHR_materials_clearcoat`).
    #[must_use]
    pub fn extension(self) -> &'static str {
        self.entry().1
    }

    /// The property (`clearcoatFactor`).
    #[must_use]
    pub fn property(self) -> &'static str {
        self.entry().2
    }

    /// Floats per value.
    #[must_use]
    pub fn width(self) -> usize {
        self.entry().3
    }

    /// Writes `v` (at least [`Self::width`] floats) into `m`, kept within the extension's
    /// range (factors 0..=1, IOR ≥ 1, thickness and distances ≥ 0 — a distance ≤ 0 is none).
    pub fn apply(self, v: &[f32], m: &mut Material) {
        let unit = |x: f32| x.clamp(0.0, 1.0);
        let rgb = |v: &[f32]| Vec3::new(unit(v[0]), unit(v[1]), unit(v[2]));
        match self {
            Self::Ior => m.ior = v[0].max(1.0),
            Self::SpecularFactor => m.specular.factor = unit(v[0]),
            Self::SpecularColor => m.specular.color = Vec3::new(v[0], v[1], v[2]).max(Vec3::ZERO),
            Self::ClearcoatFactor => m.clearcoat.factor = unit(v[0]),
            Self::ClearcoatRoughness => m.clearcoat.roughness = unit(v[0]),
            Self::SheenColor => m.sheen.color = rgb(v),
            Self::SheenRoughness => m.sheen.roughness = unit(v[0]),
            Self::Transmission => m.transmission.factor = unit(v[0]),
            Self::Thickness => m.volume.thickness = v[0].max(0.0),
            Self::AttenuationDistance => {
                m.volume.attenuation_distance = if v[0] > 0.0 { v[0] } else { f32::INFINITY };
            }
            Self::AttenuationColor => m.volume.attenuation_color = rgb(v),
            Self::IridescenceFactor => m.iridescence.factor = unit(v[0]),
            Self::IridescenceIor => m.iridescence.ior = v[0].max(1.0),
            Self::IridescenceThicknessMinimum => m.iridescence.thickness_min = v[0].max(0.0),
            Self::IridescenceThicknessMaximum => m.iridescence.thickness_max = v[0].max(0.0),
            Self::AnisotropyStrength => m.anisotropy.strength = unit(v[0]),
            Self::AnisotropyRotation => m.anisotropy.rotation = v[0],
        }
    }
}

impl MaterialField {
    /// The property's glTF name, with the texture for texture transforms
    /// (`baseColorFactor`, `normalTexture/scale`, `baseColorTexture offset`).
    #[must_use]
    pub fn name(self) -> String {
        let texture = |slot: TextureSlot| {
            let path = slot.json_path();
            path.rsplit('/').next().unwrap_or(path)
        };
        match self {
            Self::BaseColor => "baseColorFactor".into(),
            Self::Metallic => "metallicFactor".into(),
            Self::Roughness => "roughnessFactor".into(),
            Self::EmissiveFactor => "emissiveFactor".into(),
            Self::EmissiveStrength => "emissiveStrength".into(),
            Self::AlphaCutoff => "alphaCutoff".into(),
            Self::NormalScale => "normalTexture/scale".into(),
            Self::OcclusionStrength => "occlusionTexture/strength".into(),
            Self::TextureOffset(s) => format!("{} offset", texture(s)),
            Self::TextureRotation(s) => format!("{} rotation", texture(s)),
            Self::TextureScale(s) => format!("{} scale", texture(s)),
            Self::Layer(f) => format!("{}/{}", f.extension(), f.property()),
        }
    }

    /// Floats per value: the accessor type is `SCALAR`, `VEC2`, `VEC3` or `VEC4` to match.
    #[must_use]
    pub fn width(self) -> usize {
        match self {
            Self::BaseColor => 4,
            Self::EmissiveFactor => 3,
            Self::TextureOffset(_) | Self::TextureScale(_) => 2,
            Self::Layer(f) => f.width(),
            _ => 1,
        }
    }
}

/// An animatable field of a `KHR_lights_punctual` light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightField {
    /// `color`: linear RGB (3 floats).
    Color,
    /// `intensity` (candela, or lux for directional lights).
    Intensity,
    /// `range` (metres; point and spot lights).
    Range,
    /// `spot/innerConeAngle` (radians).
    InnerConeAngle,
    /// `spot/outerConeAngle` (radians).
    OuterConeAngle,
}

impl LightField {
    /// The property's glTF name (`color`, `spot/outerConeAngle`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Color => "color",
            Self::Intensity => "intensity",
            Self::Range => "range",
            Self::InnerConeAngle => "spot/innerConeAngle",
            Self::OuterConeAngle => "spot/outerConeAngle",
        }
    }

    /// Floats per value.
    #[must_use]
    pub const fn width(self) -> usize {
        match self {
            Self::Color => 3,
            _ => 1,
        }
    }
}

/// What an animated property is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PropertyTarget {
    /// A field of `Asset::materials[material]`.
    Material {
        /// Index into `Asset::materials`.
        material: usize,
        /// The field.
        field: MaterialField,
    },
    /// A field of `Asset::lights[light]` (`/extensions/KHR_lights_punctual/lights/N/…`).
    Light {
        /// Index into `Asset::lights`.
        light: usize,
        /// The field.
        field: LightField,
    },
}

impl PropertyTarget {
    /// Floats per value.
    #[must_use]
    pub fn width(self) -> usize {
        match self {
            Self::Material { field, .. } => field.width(),
            Self::Light { field, .. } => field.width(),
        }
    }
}

/// One animated property of the file: one pointer, whatever number of animations
/// animate it.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimatedProperty {
    /// The JSON pointer, as the file spells it.
    pub pointer: String,
    /// What it animates.
    pub target: PropertyTarget,
}

/// What import made of one `KHR_animation_pointer` channel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PointerUse {
    /// A node's `translation`, `rotation`, `scale` or `weights`: an ordinary clip track.
    Node {
        /// glTF node index.
        node: usize,
        /// `translation`, `rotation`, `scale` or `weights`.
        path: &'static str,
    },
    /// Index into [`PropertyAnimation::properties`]; its track is in
    /// [`PropertyAnimation::tracks`].
    Property(usize),
    /// Not imported, and why (also an import warning).
    Skipped(String),
}

/// One `KHR_animation_pointer` channel of the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PointerChannel {
    /// Animation (clip) index.
    pub animation: usize,
    /// Channel index in the animation.
    pub channel: usize,
    /// The pointer, as the file spells it.
    pub pointer: String,
    /// What import made of it.
    pub used: PointerUse,
}

/// Everything `KHR_animation_pointer` animates beyond node tracks; empty for other files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropertyAnimation {
    /// The animated properties, each pointer once; [`PropertyTrack::property`] and
    /// `anim::Frame::properties` index this.
    pub properties: Vec<AnimatedProperty>,
    /// Property tracks per clip (`tracks[c]` belong to `Asset::clips[c]`); as long as the
    /// clips when any property is animated, else empty.
    pub tracks: Vec<Vec<PropertyTrack>>,
    /// Every pointer channel of the file in file order, with what import made of it.
    pub channels: Vec<PointerChannel>,
    /// For each material whose emissive factor or strength is animated: the material, the
    /// file's emissive factor and its strength (`Material::emissive` holds their product).
    pub emissive_parts: Vec<(usize, Vec3, f32)>,
}

impl PropertyAnimation {
    /// No animated properties.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.properties.is_empty()
    }

    /// True when some light property is animated.
    #[must_use]
    pub fn animates_lights(&self) -> bool {
        self.properties
            .iter()
            .any(|p| matches!(p.target, PropertyTarget::Light { .. }))
    }

    /// Writes a frame's light property `values` (as [`Self::apply`]) into `lights`, kept
    /// inside what a light may be: colour and intensity `>= 0`, range `> 0`, cone angles
    /// `0 <= inner < outer <= π/2` (an inner angle at or past the outer one sits just
    /// inside it). A non-finite value keeps the file's.
    pub fn apply_lights(&self, values: &[Vec<f32>], lights: &mut [Light]) {
        const HALF_PI: f32 = std::f32::consts::FRAC_PI_2;
        for (p, prop) in self.properties.iter().enumerate() {
            let PropertyTarget::Light { light, field } = prop.target else {
                continue;
            };
            let (Some(v), Some(l)) = (
                values.get(p).filter(|v| v.len() >= field.width()),
                lights.get_mut(light),
            ) else {
                continue;
            };
            if !v[..field.width()].iter().all(|x| x.is_finite()) {
                continue;
            }
            match (field, &mut l.kind) {
                (LightField::Color, _) => l.color = Vec3::new(v[0], v[1], v[2]).max(Vec3::ZERO),
                (LightField::Intensity, _) => l.intensity = v[0].max(0.0),
                (LightField::Range, LightKind::Point | LightKind::Spot { .. }) => {
                    l.range = Some(v[0].max(f32::MIN_POSITIVE));
                }
                (
                    LightField::OuterConeAngle,
                    LightKind::Spot {
                        outer_cone_angle, ..
                    },
                ) => *outer_cone_angle = v[0].clamp(1e-4, HALF_PI),
                (
                    LightField::InnerConeAngle,
                    LightKind::Spot {
                        inner_cone_angle, ..
                    },
                ) => *inner_cone_angle = v[0].max(0.0),
                _ => {}
            }
            if let LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } = &mut l.kind
            {
                *inner_cone_angle = inner_cone_angle.min(*outer_cone_angle * 0.999);
            }
        }
    }

    /// Writes a frame's property `values` (by property index; an empty entry, or one
    /// shorter than the property's width, keeps the material's value) into `materials`
    /// (the asset's materials, or a copy of them). Emissive factor and strength multiply,
    /// each the animated value or the file's. Properties naming a material or texture
    /// `materials` lacks are skipped.
    pub fn apply(&self, values: &[Vec<f32>], materials: &mut [Material]) {
        let value = |p: usize, width: usize| values.get(p).filter(|v| v.len() >= width);
        for (p, prop) in self.properties.iter().enumerate() {
            let PropertyTarget::Material { material, field } = prop.target else {
                continue;
            };
            let (Some(v), Some(m)) = (value(p, field.width()), materials.get_mut(material)) else {
                continue;
            };
            match field {
                MaterialField::BaseColor => m.base_color = Vec4::new(v[0], v[1], v[2], v[3]),
                MaterialField::Metallic => m.metallic = v[0],
                MaterialField::Roughness => m.roughness = v[0],
                // Multiplied below, with the strength.
                MaterialField::EmissiveFactor | MaterialField::EmissiveStrength => {}
                MaterialField::AlphaCutoff => {
                    if let AlphaMode::Mask(c) = &mut m.alpha_mode {
                        *c = v[0];
                    }
                }
                MaterialField::NormalScale => {
                    if let Some(t) = m.normal_texture.as_mut() {
                        t.scale = v[0];
                    }
                }
                MaterialField::OcclusionStrength => {
                    if let Some(t) = m.occlusion_texture.as_mut() {
                        t.scale = v[0];
                    }
                }
                MaterialField::TextureOffset(slot) => {
                    if let Some(t) = slot.of_mut(m) {
                        t.transform.offset = Vec2::new(v[0], v[1]);
                    }
                }
                MaterialField::TextureRotation(slot) => {
                    if let Some(t) = slot.of_mut(m) {
                        t.transform.rotation = v[0];
                    }
                }
                MaterialField::TextureScale(slot) => {
                    if let Some(t) = slot.of_mut(m) {
                        t.transform.scale = Vec2::new(v[0], v[1]);
                    }
                }
                MaterialField::Layer(f) => f.apply(v, m),
            }
        }
        for &(material, factor, strength) in &self.emissive_parts {
            let mut factor = factor;
            let mut strength = strength;
            for (p, prop) in self.properties.iter().enumerate() {
                match prop.target {
                    PropertyTarget::Material {
                        material: m,
                        field: MaterialField::EmissiveFactor,
                    } if m == material => {
                        if let Some(v) = value(p, 3) {
                            factor = Vec3::new(v[0], v[1], v[2]);
                        }
                    }
                    PropertyTarget::Material {
                        material: m,
                        field: MaterialField::EmissiveStrength,
                    } if m == material => {
                        if let Some(v) = value(p, 1) {
                            strength = v[0];
                        }
                    }
                    PropertyTarget::Material { .. } | PropertyTarget::Light { .. } => {}
                }
            }
            if let Some(m) = materials.get_mut(material) {
                m.emissive = factor * strength;
            }
        }
    }
}
