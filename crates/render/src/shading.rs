//! How the shaded colour becomes the picture: the tone curve (after exposure) and the
//! shading view, a debug view that replaces lighting with one attribute or channel. Both
//! reach the shaders as codes in `Frame::modes` (`shaders/common.wgsl`).
//!
//! ```text
//!  lit:        radiance × exposure ─▶ tone curve ─▶ sRGB (target or shader)
//!  base-color: base factor × texture × vertex colour (alpha mode) ─▶ sRGB, no tone curve
//!  emissive:   emissive factor × texture × strength ─▶ sRGB (clipped), no tone curve
//!  data views: value in 0..=1 written as is (byte = round(255 · value)), no transfer curve
//! ```

/// The tone curve applied to lit colour after multiplying by the exposure. The formulas
/// are three.js r187's (`tonemapping_pars_fragment.glsl.js`), written in WGSL in
/// `shaders/common.wgsl`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ToneMapping {
    /// Krzysztof Narkowicz's fit of the ACES curve, `x(2.51x + 0.03) / (x(2.43x + 0.59) +
    /// 0.14)` per channel: puppetry's curve before the others existed, kept as the default
    /// so existing goldens stay valid.
    #[default]
    Narkowicz,
    /// three.js `ACESFilmicToneMapping`: Stephen Hill's RRT + ODT fit between the AP1
    /// matrices, exposure scaled by 1/0.6.
    Aces,
    /// three.js `NeutralToneMapping` (Khronos PBR Neutral).
    Neutral,
    /// three.js `AgXToneMapping` (Filament's AgX, Rec. 2020 primaries, no look).
    Agx,
    /// No curve: exposure × colour, clipped to 0..=1 (three.js `LinearToneMapping`, which
    /// is `NoToneMapping` at exposure 1).
    None,
}

impl ToneMapping {
    /// Every curve, in the order of their names.
    pub const ALL: [Self; 5] = [
        Self::Narkowicz,
        Self::Aces,
        Self::Neutral,
        Self::Agx,
        Self::None,
    ];

    /// The name on the command line and in suites.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Narkowicz => "narkowicz",
            Self::Aces => "aces",
            Self::Neutral => "neutral",
            Self::Agx => "agx",
            Self::None => "none",
        }
    }

    /// The code `tone_map` in `shaders/common.wgsl` switches on.
    #[must_use]
    pub fn shader_code(self) -> u32 {
        match self {
            Self::Narkowicz => 0,
            Self::Aces => 1,
            Self::Neutral => 2,
            Self::Agx => 3,
            Self::None => 4,
        }
    }
}

/// What the PBR pass draws for each fragment: the lit colour or one debug view.
///
/// Data views (normals, tangents, UVs, metallic, roughness, occlusion) write their value
/// into the image as is — a byte is `round(255 · value)` — so a PNG can be read back as
/// data; colour views (base colour, emissive) are sRGB-encoded like any colour, without
/// exposure or tone curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadingView {
    /// Lights, shadow, exposure and tone curve (materials with `KHR_materials_unlit` show
    /// their base colour, exposed and tone mapped, as three.js draws them).
    #[default]
    Lit,
    /// Base colour factor × base colour texture × vertex colour, with the alpha mode and
    /// texture transform, unlit and not tone mapped (three.js `MeshBasicMaterial`).
    BaseColor,
    /// The shading normal (after the normal map; facing the viewer on back faces) in world
    /// space, as `0.5 + 0.5 · n`.
    Normals,
    /// The shading frame's tangent in world space as `0.5 + 0.5 · t`; black where the mesh
    /// has no tangents and no normal map.
    Tangents,
    /// The first UV set as (u, v, 0), each clamped to 0..=1.
    Uv0,
    /// Metallic (factor × texture blue) as grey.
    Metallic,
    /// Roughness (factor × texture green, before the renderer's 0.03 floor) as grey.
    Roughness,
    /// Occlusion with its strength applied (`1 + strength · (texture red − 1)`) as grey;
    /// white without an occlusion texture.
    Occlusion,
    /// Emissive (factor × texture × `KHR_materials_emissive_strength`), clipped to 0..=1.
    Emissive,
}

impl ShadingView {
    /// Every view, in the order of their names.
    pub const ALL: [Self; 9] = [
        Self::Lit,
        Self::BaseColor,
        Self::Normals,
        Self::Tangents,
        Self::Uv0,
        Self::Metallic,
        Self::Roughness,
        Self::Occlusion,
        Self::Emissive,
    ];

    /// The name on the command line and in suites.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Lit => "lit",
            Self::BaseColor => "base-color",
            Self::Normals => "normals",
            Self::Tangents => "tangents",
            Self::Uv0 => "uv0",
            Self::Metallic => "metallic",
            Self::Roughness => "roughness",
            Self::Occlusion => "occlusion",
            Self::Emissive => "emissive",
        }
    }

    /// The code `fs_main` in `shaders/pbr.wgsl` switches on.
    #[must_use]
    pub fn shader_code(self) -> u32 {
        match self {
            Self::Lit => 0,
            Self::BaseColor => 1,
            Self::Normals => 2,
            Self::Tangents => 3,
            Self::Uv0 => 4,
            Self::Metallic => 5,
            Self::Roughness => 6,
            Self::Occlusion => 7,
            Self::Emissive => 8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_codes_are_distinct() {
        for (i, a) in ToneMapping::ALL.iter().enumerate() {
            assert_eq!(a.shader_code() as usize, i);
            for b in &ToneMapping::ALL[i + 1..] {
                assert_ne!(a.name(), b.name());
            }
        }
        for (i, a) in ShadingView::ALL.iter().enumerate() {
            assert_eq!(a.shader_code() as usize, i);
            for b in &ShadingView::ALL[i + 1..] {
                assert_ne!(a.name(), b.name());
            }
        }
    }
}
