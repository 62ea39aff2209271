//! Which lights a frame uses ([`LightRig`]) and the file's `KHR_lights_punctual` lights
//! placed in the world for one pose (the `Lights` uniform of `shaders/common.wgsl`).
//!
//! ```text
//!  Asset::light_instances (node + light) ──upload──▶ GpuModel::lights
//!  Pose::joint_world[node] ─▶ position = M·origin, direction = M·(-Z) ─▶ GpuLights
//!                             (LightRig::Scene only; empty for studio and none)
//! ```
//!
//! Units, as the extension defines them and as three.js and the Khronos glTF Sample
//! Viewer use them: a point or spot light of `I` candela gives `I / d²` lux at `d`
//! metres; a directional light's intensity is lux. The shader's radiance is
//! `BRDF · E · N·L` with the Lambert term `albedo / π`, so 1 lux on a white diffuse
//! surface facing the light is `1/π` before exposure — `--exposure` is the one knob for
//! files in other units (Blender's default "Standard" export is 683 lm/W: try
//! `--exposure 0.0015`).

use crate::gpu_types::{GpuLight, GpuLights};
use glam::{Mat4, Vec3};
use puppetry_gltf::{Light, LightKind};
use puppetry_rig::JointIndex;

/// The lights of a frame besides the ambient (hemisphere) term, which is always there.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightRig {
    /// puppetry's studio rig: a key light (with the shadow map) and a fill light that
    /// follow the camera around the vertical axis. The default.
    #[default]
    Studio,
    /// The file's `KHR_lights_punctual` lights, where its nodes put them (following the
    /// pose); no shadow map. A file without lights is lit by the ambient term only.
    Scene,
    /// No direct lights: the ambient term alone.
    None,
}

impl LightRig {
    /// Every rig, in the order the command line lists them.
    pub const ALL: [Self; 3] = [Self::Studio, Self::Scene, Self::None];

    /// The name front ends use: `studio`, `scene`, `none`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Studio => "studio",
            Self::Scene => "scene",
            Self::None => "none",
        }
    }

    /// Whether the studio key and fill lights (and the key's shadow map) are on.
    #[must_use]
    pub const fn studio(self) -> bool {
        matches!(self, Self::Studio)
    }
}

/// Most punctual lights one frame evaluates: [`puppetry_gltf::MAX_SCENE_LIGHTS`], the
/// most the importer keeps.
pub const MAX_LIGHTS: usize = puppetry_gltf::MAX_SCENE_LIGHTS;

/// `Light::position.w` codes of `shaders/common.wgsl`.
const KIND_DIRECTIONAL: f32 = 0.0;
const KIND_POINT: f32 = 1.0;
const KIND_SPOT: f32 = 2.0;

/// One light of the model: the node that carries it and its definition.
pub(crate) type PlacedLight = (JointIndex, Light);

/// The model's lights, in the importer's order (skeleton order), at most [`MAX_LIGHTS`],
/// each with its index into `Asset::lights`.
pub(crate) fn placed_lights(asset: &puppetry_gltf::Asset) -> Vec<(PlacedLight, usize)> {
    asset
        .light_instances
        .iter()
        .filter_map(|i| Some(((i.joint, asset.lights.get(i.light)?.clone()), i.light)))
        .take(MAX_LIGHTS)
        .collect()
}

/// The `Lights` uniform for `rig`: the placed lights at the pose's world matrices for
/// [`LightRig::Scene`], none otherwise. A light whose node is missing from the pose, or
/// whose world matrix is degenerate (no -Z direction) or not finite, is left out.
pub(crate) fn gpu_lights(rig: LightRig, placed: &[PlacedLight], joint_world: &[Mat4]) -> GpuLights {
    let mut out = GpuLights::default();
    if rig != LightRig::Scene {
        return out;
    }
    let mut count = 0;
    for (joint, light) in placed {
        let Some(world) = joint_world.get(joint.get()) else {
            continue;
        };
        let Some(gpu) = gpu_light(light, world) else {
            continue;
        };
        if let Some(slot) = out.lights.get_mut(count) {
            *slot = gpu;
            count += 1;
        }
    }
    out.count[0] = count as u32;
    out
}

/// One light at world matrix `world` (the node's): position its origin, direction its
/// -Z; colour × intensity; range (0: infinite) and the spot cone as the extension's sample
/// code wants it (`scale = 1 / max(0.001, cos inner - cos outer)`,
/// `offset = -cos outer · scale`).
fn gpu_light(light: &Light, world: &Mat4) -> Option<GpuLight> {
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world.transform_vector3(Vec3::NEG_Z).try_normalize()?;
    if !position.is_finite() {
        return None;
    }
    let (kind, cone) = match light.kind {
        LightKind::Directional => (KIND_DIRECTIONAL, [0.0; 4]),
        LightKind::Point => (KIND_POINT, [0.0; 4]),
        LightKind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let (ci, co) = (inner_cone_angle.cos(), outer_cone_angle.cos());
            let scale = 1.0 / (ci - co).max(0.001);
            (KIND_SPOT, [scale, -co * scale, 0.0, 0.0])
        }
    };
    let range = match light.kind {
        LightKind::Directional => 0.0,
        _ => light.range.unwrap_or(0.0),
    };
    Some(GpuLight {
        position: position.extend(kind).to_array(),
        direction: direction.extend(range).to_array(),
        color: (light.color * light.intensity).extend(0.0).to_array(),
        cone,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn light(kind: LightKind) -> Light {
        Light {
            name: String::new(),
            kind,
            color: Vec3::new(1.0, 0.5, 0.25),
            intensity: 8.0,
            range: Some(4.0),
        }
    }

    #[test]
    fn only_the_scene_rig_places_lights() {
        let placed = vec![(JointIndex(0), light(LightKind::Point))];
        let world = [Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0))];
        for rig in [LightRig::Studio, LightRig::None] {
            assert_eq!(gpu_lights(rig, &placed, &world).count[0], 0, "{rig:?}");
        }
        let g = gpu_lights(LightRig::Scene, &placed, &world);
        assert_eq!(g.count[0], 1);
        assert_eq!(g.lights[0].position, [1.0, 2.0, 3.0, KIND_POINT]);
        assert_eq!(g.lights[0].direction, [0.0, 0.0, -1.0, 4.0]);
        assert_eq!(g.lights[0].color, [8.0, 4.0, 2.0, 0.0]);
    }

    #[test]
    fn direction_is_the_nodes_minus_z_and_spot_cone_follows_the_spec() {
        let spot = light(LightKind::Spot {
            inner_cone_angle: 0.25,
            outer_cone_angle: 0.5,
        });
        // A quarter turn about +X takes -Z to -Y: pointing down.
        let world = Mat4::from_rotation_translation(
            Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            Vec3::Y * 3.0,
        );
        let g = gpu_light(&spot, &world).expect("light");
        let d = Vec3::from_slice(&g.direction[..3]);
        assert!((d - Vec3::NEG_Y).length() < 1e-6, "{d}");
        let scale = 1.0 / (0.25f32.cos() - 0.5f32.cos());
        assert!((g.cone[0] - scale).abs() < 1e-3 * scale);
        // At the outer angle the ramp is 0, at the inner angle 1.
        assert!((0.5f32.cos() * g.cone[0] + g.cone[1]).abs() < 1e-4);
        assert!((0.25f32.cos() * g.cone[0] + g.cone[1] - 1.0).abs() < 1e-4);
    }

    #[test]
    fn directional_lights_have_no_range_and_bad_matrices_are_skipped() {
        let mut sun = light(LightKind::Directional);
        sun.range = Some(3.0);
        let g = gpu_light(&sun, &Mat4::IDENTITY).expect("light");
        assert_eq!(g.direction[3], 0.0);
        assert!(gpu_light(&sun, &Mat4::from_scale(Vec3::ZERO)).is_none());
        let placed = vec![
            (JointIndex(5), sun.clone()),
            (JointIndex(0), sun.clone()),
            (JointIndex(1), sun),
        ];
        let world = [Mat4::IDENTITY, Mat4::from_scale(Vec3::ZERO)];
        assert_eq!(gpu_lights(LightRig::Scene, &placed, &world).count[0], 1);
    }
}
