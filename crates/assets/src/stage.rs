//! The lights-and-variants stage (`assets/stage.glb`): a floor, a tilted panel and a
//! pedestal block, lit by three `KHR_lights_punctual` lights, with `KHR_materials_variants`
//! on the panel. For `--lights scene` and `--variant NAME` examples and tests.
//!
//! ```text
//!  node 0 "stage"  the meshes: floor 4 × 4 m at y = 0 (grey), panel 1.2 × 0.8 m tilted
//!                  towards +Z (material "panel", variants "red" and "blue"), block
//!  node 1 "bulb"   point light, warm, 6 cd, range 6 m; clip "sweep" moves it from
//!                  x = -1 to x = 1 m over 2 s (the light follows its node)
//!  node 2 "spot"   spot light pointing down from 2 m, 30 cd, cone 0.25..0.5 rad
//!  node 3 "sun"    directional light, 0.6 lx, from above and behind
//! ```

use glam::{Quat, Vec3, Vec4};
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_gltf::{
    Asset, Light, LightInstance, LightKind, Material, Mesh, MeshInstance, Primitive,
    PrimitiveVariants, SceneInfo, Topology,
};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};

/// Base colour of the panel's own material (linear).
pub const STAGE_PANEL_COLOR: Vec4 = Vec4::new(0.8, 0.8, 0.8, 1.0);

/// The stage's variants and the panel's base colour (linear) under each.
pub const STAGE_VARIANTS: [(&str, Vec4); 2] = [
    ("red", Vec4::new(0.9, 0.05, 0.05, 1.0)),
    ("blue", Vec4::new(0.05, 0.1, 0.9, 1.0)),
];

/// A quad through `corners` (counter-clockwise seen from the front), one normal.
fn quad(corners: [Vec3; 4], material: usize) -> Primitive {
    let n = (corners[1] - corners[0])
        .cross(corners[2] - corners[0])
        .normalize();
    Primitive {
        topology: Topology::Triangles,
        positions: corners.to_vec(),
        normals: Some(vec![n; 4]),
        tangents: None,
        uvs: [None, None],
        colors: None,
        influences: None,
        indices: Some(vec![0, 1, 2, 0, 2, 3]),
        material: Some(material),
        targets: vec![],
    }
}

/// An axis-aligned box from `min` to `max`, one quad a face.
fn block(min: Vec3, max: Vec3, material: usize) -> Vec<Primitive> {
    let c = |x: bool, y: bool, z: bool| {
        Vec3::new(
            if x { max.x } else { min.x },
            if y { max.y } else { min.y },
            if z { max.z } else { min.z },
        )
    };
    let (f, t) = (false, true);
    [
        [c(f, f, t), c(t, f, t), c(t, t, t), c(f, t, t)], // +Z
        [c(t, f, f), c(f, f, f), c(f, t, f), c(t, t, f)], // -Z
        [c(t, f, t), c(t, f, f), c(t, t, f), c(t, t, t)], // +X
        [c(f, f, f), c(f, f, t), c(f, t, t), c(f, t, f)], // -X
        [c(f, t, t), c(t, t, t), c(t, t, f), c(f, t, f)], // +Y
    ]
    .into_iter()
    .map(|corners| quad(corners, material))
    .collect()
}

fn material(name: &str, base_color: Vec4, roughness: f32) -> Material {
    Material {
        name: name.to_owned(),
        base_color,
        metallic: 0.0,
        roughness,
        ..Material::default()
    }
}

/// The stage (see the module doc), with its lights, variants and the "sweep" clip.
///
/// # Panics
/// Never: the skeleton is four roots.
#[must_use]
pub fn lights_stage() -> Asset {
    let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let joints = vec![
        ("stage", Transform::IDENTITY),
        (
            "bulb",
            Transform::from_translation(Vec3::new(-1.0, 0.9, 0.7)),
        ),
        (
            "spot",
            Transform::from_trs(Vec3::new(0.9, 2.0, 0.4), down, Vec3::ONE),
        ),
        ("sun", Transform::from_rotation(Quat::from_rotation_x(-1.1))),
    ];
    let n = joints.len();
    let (skeleton, _) = Skeleton::build(&RawSkeleton {
        joints: joints
            .into_iter()
            .map(|(name, rest)| RawJoint {
                name: name.to_owned(),
                parent: None,
                rest,
            })
            .collect(),
    })
    .expect("four roots form a skeleton");
    let turn = Quat::from_rotation_x(0.5);
    let centre = Vec3::new(-0.4, 0.7, -0.6);
    let panel = |x: f32, z: f32| centre + turn * Vec3::new(x, 0.0, z);
    // Materials: 0 floor, 1 panel (its own), 2 block, 3.. one per variant.
    let mut materials = vec![
        material("floor", Vec4::new(0.5, 0.5, 0.5, 1.0), 0.9),
        material("panel", STAGE_PANEL_COLOR, 0.5),
        material("block", Vec4::new(0.7, 0.65, 0.55, 1.0), 0.7),
    ];
    materials.extend(
        STAGE_VARIANTS
            .iter()
            .map(|(name, color)| material(name, *color, 0.5)),
    );
    let mut primitives = vec![
        quad(
            [
                Vec3::new(-2.0, 0.0, -2.0),
                Vec3::new(-2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, -2.0),
            ],
            0,
        ),
        quad(
            [
                panel(-0.6, -0.4),
                panel(-0.6, 0.4),
                panel(0.6, 0.4),
                panel(0.6, -0.4),
            ],
            1,
        ),
    ];
    primitives.extend(block(
        Vec3::new(0.5, 0.0, -0.3),
        Vec3::new(1.1, 0.5, 0.3),
        2,
    ));
    let bulb = Light {
        name: "bulb".to_owned(),
        kind: LightKind::Point,
        color: Vec3::new(1.0, 0.75, 0.5),
        intensity: 6.0,
        range: Some(6.0),
    };
    let spot = Light {
        name: "spot".to_owned(),
        kind: LightKind::Spot {
            inner_cone_angle: 0.25,
            outer_cone_angle: 0.5,
        },
        color: Vec3::new(0.7, 0.85, 1.0),
        intensity: 30.0,
        range: None,
    };
    let sun = Light {
        name: "sun".to_owned(),
        kind: LightKind::Directional,
        color: Vec3::ONE,
        intensity: 0.6,
        range: None,
    };
    let sweep = Clip {
        name: "sweep".to_owned(),
        duration: 2.0,
        translations: vec![Track {
            joint: JointIndex(1),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 2.0],
            values: vec![Vec3::new(-1.0, 0.9, 0.7), Vec3::new(1.0, 0.9, 0.7)],
        }],
        ..Clip::default()
    };
    Asset {
        source: "stage.glb".into(),
        scene: 0,
        scenes: vec![SceneInfo {
            name: "stage".to_owned(),
            roots: (0..n).collect(),
        }],
        node_of_joint: (0..n).collect(),
        joint_of_node: (0..n).map(|j| Some(JointIndex(j as u32))).collect(),
        node_names: skeleton.names().to_vec(),
        skeleton,
        meshes: vec![Mesh {
            name: "stage".to_owned(),
            primitives,
            weights: vec![],
            target_names: vec![],
        }],
        instances: vec![MeshInstance {
            joint: JointIndex(0),
            mesh: 0,
            skin: None,
            weights: None,
        }],
        materials,
        lights: vec![bulb, spot, sun],
        light_instances: (1..n)
            .map(|j| LightInstance {
                joint: JointIndex(j as u32),
                light: j - 1,
            })
            .collect(),
        variants: STAGE_VARIANTS
            .iter()
            .map(|(name, _)| (*name).to_owned())
            .collect(),
        variant_mappings: vec![PrimitiveVariants {
            mesh: 0,
            primitive: 1,
            default_material: Some(1),
            materials: (0..STAGE_VARIANTS.len()).map(|v| (v, 3 + v)).collect(),
        }],
        clips: vec![sweep],
        ..Asset::default()
    }
}
