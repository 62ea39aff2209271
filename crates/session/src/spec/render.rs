//! How the picture is made: image size, camera, overlay, background, floor, multisampling,
//! tone curve, exposure, shading view and the adapter. Shared by `render`, `view` and
//! suite cases; the one camera framing.

use super::value::LightsArg;
use super::value::{
    Adapter, BackgroundArg, EnvironmentArg, Exposure, Msaa, OnOff, Overlays, Preset, ShadingArg,
    Size, ToneMappingArg, Vec3Arg,
};
use glam::Vec3;
use puppetry_render::{Aabb, Background, Camera, CameraPreset, OverlayLayers, Projection};
use serde::Deserialize;

/// Everything that decides a rendered image besides the model, the pose and the time.
#[derive(Clone, Debug, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSpec {
    /// Image size, WxH (each side 1..=8192).
    #[arg(long, default_value_t = RenderSpec::default().size)]
    pub size: Size,
    /// Camera preset: front, back, left, right, top, three-quarter (auto-framed on the
    /// animated bounds; ignored with --eye).
    #[arg(long, default_value_t = RenderSpec::default().camera)]
    pub camera: Preset,
    /// Explicit camera position X,Y,Z (world space, metres).
    #[arg(long, allow_hyphen_values = true)]
    pub eye: Option<Vec3Arg>,
    /// Point the explicit camera looks at (default: the centre of the animated bounds).
    #[arg(long, allow_hyphen_values = true, requires = "eye")]
    pub look_at: Option<Vec3Arg>,
    /// Up direction of the explicit camera (default +Y).
    #[arg(long, allow_hyphen_values = true, requires = "eye")]
    pub up: Option<Vec3Arg>,
    /// Vertical field of view in degrees, in (0, 180) (default 45).
    #[arg(long, value_parser = parse_fov)]
    #[serde(deserialize_with = "de_fov")]
    pub fov: Option<f32>,
    /// Orthographic projection showing HEIGHT metres top to bottom.
    #[arg(long, value_name = "HEIGHT", conflicts_with = "fov", value_parser = parse_ortho)]
    #[serde(deserialize_with = "de_ortho")]
    pub ortho: Option<f32>,
    /// Overlay layers: skeleton,joints,axes,names,targets,bounds,wireframe,normals, all or none.
    #[arg(long, default_value_t = RenderSpec::default().overlay)]
    pub overlay: Overlays,
    /// Background R,G,B[,A] (0–1, sRGB), #rrggbb[aa], `transparent`, or `environment` (the
    /// --environment map, exposed and tone mapped with the model).
    #[arg(long, default_value_t = RenderSpec::default().background)]
    pub background: BackgroundArg,
    /// Floor (grid and contact shadow): on or off.
    #[arg(long, default_value_t = RenderSpec::default().floor, value_name = "on|off")]
    pub floor: OnOff,
    /// Multisampling: 1 or 4.
    #[arg(long, default_value_t = RenderSpec::default().msaa, value_name = "1|4")]
    pub msaa: Msaa,
    /// Tone curve after exposure: narkowicz (puppetry's ACES fit), or three.js r187's aces
    /// (ACESFilmic), neutral (Khronos PBR Neutral), agx; none clips.
    #[arg(long, default_value_t = RenderSpec::default().tone_mapping, value_name = "CURVE")]
    pub tone_mapping: ToneMappingArg,
    /// Exposure: linear multiplier of lit colour before the tone curve, in (0, 1024]
    /// (three.js's toneMappingExposure).
    #[arg(
        long,
        default_value_t = RenderSpec::default().exposure,
        value_name = "E",
        allow_hyphen_values = true
    )]
    pub exposure: Exposure,
    /// Direct lights: studio (key with shadow map + fill), scene (the file's
    /// KHR_lights_punctual lights, spec units: candela, lux), none (ambient only).
    #[arg(long, default_value_t = RenderSpec::default().lights, value_name = "RIG")]
    pub lights: LightsArg,
    /// Image-based lighting: studio (a built-in lit room), none (the hemisphere ambient)
    /// or an equirectangular Radiance .hdr or OpenEXR .exr file: diffuse irradiance and GGX-prefiltered
    /// specular (split-sum), filtered once on the GPU.
    #[arg(long, default_value_t = RenderSpec::default().environment, value_name = "studio|none|FILE.hdr|FILE.exr")]
    pub environment: EnvironmentArg,
    /// Multiplier of the environment's light, in [0, 1000].
    #[arg(
        long,
        default_value_t = RenderSpec::default().environment_intensity,
        value_name = "I",
        allow_hyphen_values = true
    )]
    pub environment_intensity: f32,
    /// Turn of the environment about +Y, degrees (three.js's environmentRotation.y).
    #[arg(
        long,
        default_value_t = RenderSpec::default().environment_rotation,
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub environment_rotation: f32,
    /// Material variant (KHR_materials_variants) by name, as `info` lists them (default:
    /// the file's own materials).
    #[arg(long, value_name = "NAME", value_parser = parse_variant)]
    #[serde(deserialize_with = "de_variant")]
    pub variant: Option<String>,
    /// Shading: lit, or a debug view: base-color (unlit, not tone mapped), normals,
    /// tangents, uv0, metallic, roughness, occlusion, emissive; or a skin view with a
    /// legend: weights=JOINT (that joint's weights, 0..1 heat map; a node name or index),
    /// influences (non-zero weights per vertex), weight-errors (red where weights do not sum
    /// to 1, are negative, or name a joint outside the skin).
    #[arg(long, default_value_t = RenderSpec::default().shading, value_name = "VIEW")]
    pub shading: ShadingArg,
    /// Adapter: auto, vulkan, gl, or part of an adapter name (e.g. llvmpipe).
    #[arg(long, default_value_t = RenderSpec::default().adapter)]
    pub adapter: Adapter,
}

/// A field of view in (0, 180) degrees: the one rule for `--fov` and `fov`.
fn fov_value(v: f32) -> Result<f32, String> {
    if v > 0.0 && v < 180.0 {
        Ok(v)
    } else {
        Err(format!(
            "bad fov {v}: the vertical field of view in degrees must be in (0, 180)"
        ))
    }
}

/// An orthographic view height > 0 metres: the one rule for `--ortho` and `ortho`.
fn ortho_value(v: f32) -> Result<f32, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "bad ortho {v}: the orthographic view height in metres must be > 0"
        ))
    }
}

fn parse_fov(s: &str) -> Result<f32, String> {
    fov_value(
        s.trim()
            .parse()
            .map_err(|_| format!("bad fov {s:?}: not a number"))?,
    )
}

fn parse_ortho(s: &str) -> Result<f32, String> {
    ortho_value(
        s.trim()
            .parse()
            .map_err(|_| format!("bad ortho {s:?}: not a number"))?,
    )
}

fn de_fov<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    fov_value(v).map(Some).map_err(serde::de::Error::custom)
}

fn de_ortho<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    ortho_value(v).map(Some).map_err(serde::de::Error::custom)
}

/// Longest variant name `--variant` takes, in bytes.
pub const MAX_VARIANT_NAME_LEN: usize = 1024;

/// A variant name: not empty, at most [`MAX_VARIANT_NAME_LEN`] bytes. The one rule for
/// `--variant` and `variant`; whether the model has it is checked once it is loaded
/// ([`crate::Model::variant_index`]).
fn variant_value(s: &str) -> Result<String, String> {
    if s.is_empty() {
        Err("bad variant \"\": give a variant name (`puppetry info` lists them)".into())
    } else if s.len() > MAX_VARIANT_NAME_LEN {
        Err(format!(
            "bad variant: {} bytes, longer than the limit of {MAX_VARIANT_NAME_LEN}",
            s.len()
        ))
    } else {
        Ok(s.to_owned())
    }
}

fn parse_variant(s: &str) -> Result<String, String> {
    variant_value(s)
}

fn de_variant<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    let v = String::deserialize(d)?;
    variant_value(&v)
        .map(Some)
        .map_err(serde::de::Error::custom)
}

impl Default for RenderSpec {
    fn default() -> Self {
        Self {
            size: Size {
                width: 512,
                height: 512,
            },
            camera: Preset(CameraPreset::ThreeQuarter),
            eye: None,
            look_at: None,
            up: None,
            fov: None,
            ortho: None,
            overlay: Overlays(OverlayLayers::NONE),
            background: BackgroundArg(Background::default()),
            floor: OnOff(true),
            msaa: Msaa::X1,
            tone_mapping: ToneMappingArg::default(),
            exposure: Exposure::default(),
            lights: LightsArg::default(),
            environment: EnvironmentArg::Studio,
            environment_intensity: 1.0,
            environment_rotation: 0.0,
            variant: None,
            shading: ShadingArg::default(),
            adapter: Adapter(puppetry_render::AdapterChoice::Auto),
        }
    }
}

impl RenderSpec {
    /// The rules across fields, the same for every front end.
    ///
    /// # Errors
    /// What is wrong, naming the option.
    pub fn validate(&self) -> Result<(), String> {
        self.projection().map(|_| ())?;
        if self.eye.is_none() && (self.look_at.is_some() || self.up.is_some()) {
            return Err("look_at and up need eye".into());
        }
        if let (Some(eye), Some(at)) = (self.eye, self.look_at)
            && (eye.0 - at.0).length_squared() < 1e-12
        {
            return Err("eye and look_at are the same point".into());
        }
        if let Some(up) = self.up
            && up.0.length_squared() < 1e-12
        {
            return Err("up must not be the zero vector".into());
        }
        if self.background.0 == puppetry_render::Background::Environment
            && self.environment == EnvironmentArg::None
        {
            return Err(
                "background environment needs an environment: give environment studio (the default) or a .hdr file, not none"
                    .into(),
            );
        }
        if !(0.0..=1000.0).contains(&self.environment_intensity) {
            return Err(format!(
                "bad environment_intensity {}: expected a multiplier in [0, 1000]",
                self.environment_intensity
            ));
        }
        if !(self.environment_rotation.is_finite() && self.environment_rotation.abs() <= 3600.0) {
            return Err(format!(
                "bad environment_rotation {}: expected degrees in [-3600, 3600]",
                self.environment_rotation
            ));
        }
        Ok(())
    }

    /// The projection: `ortho` if set, else perspective with `fov` (default 45°).
    ///
    /// # Errors
    /// A field of view outside (0, 180), a non-positive orthographic height, or both given.
    pub fn projection(&self) -> Result<Projection, String> {
        match (self.ortho, self.fov) {
            (Some(_), Some(_)) => Err("give fov or ortho, not both".into()),
            (Some(h), None) => ortho_value(h).map(|height| Projection::Orthographic { height }),
            (None, Some(f)) => {
                fov_value(f).map(|fov_y_degrees| Projection::Perspective { fov_y_degrees })
            }
            (None, None) => Ok(Projection::default()),
        }
    }

    /// The background.
    #[must_use]
    pub fn background(&self) -> Background {
        self.background.0
    }

    /// The camera for these settings over `bounds` (the animated bounds): the preset
    /// auto-framed, or the explicit eye looking at `look_at` (default: the bounds' centre).
    /// The one camera framing of the command line, suites and the viewer.
    #[must_use]
    pub fn camera_for(&self, bounds: Aabb) -> Camera {
        let projection = self.projection().unwrap_or_default();
        match self.eye {
            Some(eye) => Camera {
                eye: eye.0,
                target: self.look_at.map_or_else(|| bounds.center(), |v| v.0),
                up: self.up.map_or(Vec3::Y, |v| v.0),
                projection,
            },
            None => Camera::framing(bounds, self.camera.0, projection, self.size.aspect()),
        }
    }
}
