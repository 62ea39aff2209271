//! How the shaded colour becomes the picture: the tone curve (after exposure) and the
//! shading view, a debug view that replaces lighting with one attribute or channel. Both
//! reach the shaders as codes in `Frame::modes` (`shaders/common.wgsl`).
//!
//! ```text
//!  lit:        radiance × exposure ─▶ tone curve ─▶ sRGB (target or shader)
//!  base-color: base factor × texture × vertex colour (alpha mode) ─▶ sRGB, no tone curve
//!  emissive:   emissive factor × texture × strength ─▶ sRGB (clipped), no tone curve
//!  data views: value in 0..=1 written as is (byte = round(255 · value)), no transfer curve
//!  skin views: per-vertex weight / influence count / error flag (the skinning pass's own
//!              JOINTS_n/WEIGHTS_n) ─▶ interpolated ─▶ colour scale below, written as is
//! ```
//!
//! The skin views' colours ([`weight_color`], [`influence_color`], [`WEIGHT_ERROR_COLOR`],
//! [`WEIGHT_OK_COLOR`]) are the bytes written (as `output_data` in `shaders/common.wgsl`);
//! `shaders/pbr.wgsl` holds the same constants, and the legend
//! (`crate::legend`) draws the same scale.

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
    /// One joint's skin weight per vertex (the file's weight as stored, clipped to 0..=1,
    /// summed over the skin's slots naming that joint), interpolated across faces and shown
    /// on [`weight_color`]'s scale; the joint is [`crate::FrameSettings::weight_joint`].
    /// Rigid (unskinned) meshes show weight 0.
    Weights,
    /// The number of non-zero weights per vertex as [`influence_color`]'s discrete colours
    /// (interpolated counts rounded to the nearest).
    Influences,
    /// [`WEIGHT_ERROR_COLOR`] where a vertex's weights do not sum to 1 within
    /// [`WEIGHT_SUM_TOLERANCE`], one is negative or not finite, or a non-zero one names a
    /// joint past the skin's joint list; [`WEIGHT_OK_COLOR`] elsewhere (rigid meshes
    /// included). The colour changes halfway between a bad vertex and a good one.
    WeightErrors,
}

impl ShadingView {
    /// Every view, in the order of their names.
    pub const ALL: [Self; 12] = [
        Self::Lit,
        Self::BaseColor,
        Self::Normals,
        Self::Tangents,
        Self::Uv0,
        Self::Metallic,
        Self::Roughness,
        Self::Occlusion,
        Self::Emissive,
        Self::Weights,
        Self::Influences,
        Self::WeightErrors,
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
            Self::Weights => "weights",
            Self::Influences => "influences",
            Self::WeightErrors => "weight-errors",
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
            Self::Weights => 9,
            Self::Influences => 10,
            Self::WeightErrors => 11,
        }
    }

    /// True for the view that shows one joint (`weights=JOINT`).
    #[must_use]
    pub fn takes_joint(self) -> bool {
        self == Self::Weights
    }

    /// True for the views over the skin's influences (weights, influences, weight errors),
    /// which draw a legend.
    #[must_use]
    pub fn is_skin_view(self) -> bool {
        matches!(self, Self::Weights | Self::Influences | Self::WeightErrors)
    }
}

/// How far a vertex's weights may sum from 1 before [`ShadingView::WeightErrors`] marks it
/// (the same tolerance as `puppetry check`'s weights-not-normalised rule).
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-3;

/// The weight scale's stops, bottom (weight 0) to top (weight 1), evenly spaced: dark
/// blue, blue, green, yellow, red. As written into the image (sRGB-encoded 0..=1 values).
/// `WEIGHT_STOPS` in `shaders/pbr.wgsl` is the same table.
pub const WEIGHT_STOPS: [[f32; 3]; 5] = [
    [0.05, 0.05, 0.45],
    [0.0, 0.45, 1.0],
    [0.1, 0.8, 0.25],
    [1.0, 0.85, 0.0],
    [0.9, 0.05, 0.05],
];

/// The colour of weight `w` (clipped to 0..=1) on the weight scale: linear between the
/// two nearest of [`WEIGHT_STOPS`], as the shader computes it.
#[must_use]
pub fn weight_color(w: f32) -> [f32; 3] {
    let x = if w.is_nan() { 0.0 } else { w.clamp(0.0, 1.0) } * 4.0;
    let i = (x.floor() as usize).min(3);
    let t = x - i as f32;
    let (a, b) = (WEIGHT_STOPS[i], WEIGHT_STOPS[i + 1]);
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * t)
}

/// The influence counts' colours: 0, 1, … 7, and the last for 8 or more. As written into
/// the image. `INFLUENCE_COLORS` in `shaders/pbr.wgsl` is the same table.
pub const INFLUENCE_COLORS: [[f32; 3]; 9] = [
    [0.2, 0.2, 0.2],
    [0.0, 0.35, 1.0],
    [0.0, 0.75, 0.75],
    [0.15, 0.8, 0.15],
    [1.0, 0.85, 0.0],
    [1.0, 0.5, 0.0],
    [0.9, 0.05, 0.05],
    [0.85, 0.0, 0.85],
    [1.0, 1.0, 1.0],
];

/// The colour of `n` influences (the last of [`INFLUENCE_COLORS`] for 8 or more).
#[must_use]
pub fn influence_color(n: u32) -> [f32; 3] {
    INFLUENCE_COLORS[(n as usize).min(INFLUENCE_COLORS.len() - 1)]
}

/// [`ShadingView::WeightErrors`]'s colour for a bad vertex, as written into the image.
pub const WEIGHT_ERROR_COLOR: [f32; 3] = [1.0, 0.0, 0.0];

/// [`ShadingView::WeightErrors`]'s colour elsewhere: neutral grey (byte 128).
pub const WEIGHT_OK_COLOR: [f32; 3] = [128.0 / 255.0, 128.0 / 255.0, 128.0 / 255.0];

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

    #[test]
    fn weight_scale_runs_through_its_stops() {
        // Interpolated in f32: a stop is hit to within rounding, not always bit for bit.
        let near = |w: f32, want: [f32; 3]| {
            let got = weight_color(w);
            assert!(
                got.iter().zip(want).all(|(g, x)| (g - x).abs() < 1e-6),
                "weight {w}: {got:?} vs {want:?}"
            );
        };
        near(0.0, WEIGHT_STOPS[0]);
        near(1.0, WEIGHT_STOPS[4]);
        near(0.5, WEIGHT_STOPS[2]);
        near(-3.0, WEIGHT_STOPS[0]);
        near(7.0, WEIGHT_STOPS[4]);
        near(f32::NAN, WEIGHT_STOPS[0]);
        let mid = weight_color(0.125);
        for c in 0..3 {
            let want = 0.5 * (WEIGHT_STOPS[0][c] + WEIGHT_STOPS[1][c]);
            assert!((mid[c] - want).abs() < 1e-6, "{mid:?}");
        }
        assert_eq!(influence_color(0), INFLUENCE_COLORS[0]);
        assert_eq!(influence_color(4), INFLUENCE_COLORS[4]);
        assert_eq!(influence_color(80), INFLUENCE_COLORS[8]);
    }
}
