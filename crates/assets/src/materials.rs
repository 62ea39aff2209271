//! The material-layers board (`assets/materials.glb`): nine spheres in a 3 × 3 grid facing
//! +Z, one `KHR_materials_*` layer each, for `--environment` examples, a render golden and
//! the three.js comparison (issue 14).
//!
//! ```text
//!   row y = +1:  plain (red, rough)   clearcoat (the same + coat)   sheen (velvet)
//!   row y =  0:  specular (tinted)    ior 2.4 (dark, "diamond")     iridescence (film)
//!   row y = -1:  anisotropy (metal)   transmission (thin glass)     volume (green glass)
//!   columns x = -1, 0, +1; radius 0.42 m; node i draws sphere i with material i
//! ```

use glam::{Vec2, Vec3, Vec4};
use puppetry_gltf::{
    Anisotropy, Asset, Clearcoat, Iridescence, Material, Mesh, MeshInstance, Primitive, SceneInfo,
    Sheen, Specular, Topology, Transmission, Volume,
};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};

/// Sphere radius (m).
const RADIUS: f32 = 0.42;
/// Segments around (longitude) and rings (latitude) of each sphere.
const SEGMENTS: u32 = 32;
const RINGS: u32 = 16;

/// A UV sphere of `RADIUS` at the origin: normals, tangents along +longitude (east), UVs
/// with u around from -Z and v from the north pole.
fn sphere(material: usize) -> Primitive {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut tangents = Vec::new();
    let mut uvs = Vec::new();
    for r in 0..=RINGS {
        let v = r as f32 / RINGS as f32;
        let theta = v * std::f32::consts::PI;
        for s in 0..=SEGMENTS {
            let u = s as f32 / SEGMENTS as f32;
            let phi = u * std::f32::consts::TAU;
            let n = Vec3::new(
                -theta.sin() * phi.sin(),
                theta.cos(),
                -theta.sin() * phi.cos(),
            );
            positions.push(n * RADIUS);
            normals.push(n);
            // d(position)/dφ, normalised; at the poles the limit of the ring's.
            let t = Vec3::new(-phi.cos(), 0.0, phi.sin());
            tangents.push(t.extend(1.0));
            uvs.push(Vec2::new(u, v));
        }
    }
    let row = SEGMENTS + 1;
    let mut indices = Vec::new();
    for r in 0..RINGS {
        for s in 0..SEGMENTS {
            let a = r * row + s;
            let b = a + row;
            indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    Primitive {
        topology: Topology::Triangles,
        positions,
        normals: Some(normals),
        tangents: Some(tangents),
        uvs: [Some(uvs), None],
        colors: None,
        influences: None,
        indices: Some(indices),
        material: Some(material),
        targets: vec![],
    }
}

fn base(name: &str, color: [f32; 3], metallic: f32, roughness: f32) -> Material {
    Material {
        name: name.to_owned(),
        base_color: Vec4::new(color[0], color[1], color[2], 1.0),
        metallic,
        roughness,
        ..Material::default()
    }
}

/// The nine materials, in grid order (see the module doc).
#[must_use]
pub fn layer_materials() -> Vec<Material> {
    let red = [0.6, 0.05, 0.04];
    let glass = |name: &str| Material {
        transmission: Transmission {
            factor: 1.0,
            texture: None,
        },
        ..base(name, [1.0, 1.0, 1.0], 0.0, 0.05)
    };
    vec![
        base("plain", red, 0.0, 0.6),
        Material {
            clearcoat: Clearcoat {
                factor: 1.0,
                roughness: 0.05,
                ..Clearcoat::default()
            },
            ..base("clearcoat", red, 0.0, 0.6)
        },
        Material {
            sheen: Sheen {
                color: Vec3::new(0.9, 0.55, 0.75),
                roughness: 0.4,
                ..Sheen::default()
            },
            ..base("sheen", [0.05, 0.05, 0.25], 0.0, 0.9)
        },
        Material {
            specular: Specular {
                factor: 1.0,
                color: Vec3::new(1.0, 0.6, 0.2),
                ..Specular::default()
            },
            ..base("specular", [0.1, 0.1, 0.1], 0.0, 0.25)
        },
        Material {
            ior: 2.4,
            ..base("ior", [0.02, 0.02, 0.02], 0.0, 0.05)
        },
        Material {
            iridescence: Iridescence {
                factor: 1.0,
                thickness_max: 420.0,
                ..Iridescence::default()
            },
            ..base("iridescence", [0.02, 0.02, 0.02], 0.0, 0.15)
        },
        Material {
            anisotropy: Anisotropy {
                strength: 0.8,
                rotation: std::f32::consts::FRAC_PI_2,
                texture: None,
            },
            ..base("anisotropy", [0.9, 0.9, 0.92], 1.0, 0.35)
        },
        glass("transmission"),
        Material {
            volume: Volume {
                thickness: 0.8,
                thickness_texture: None,
                attenuation_distance: 0.4,
                attenuation_color: Vec3::new(0.25, 0.85, 0.45),
            },
            ..glass("volume")
        },
    ]
}

/// The board (see the module doc).
///
/// # Panics
/// Never: the skeleton is nine roots.
#[must_use]
pub fn material_board() -> Asset {
    let materials = layer_materials();
    let n = materials.len();
    let (skeleton, _) = Skeleton::build(&RawSkeleton {
        joints: materials
            .iter()
            .enumerate()
            .map(|(i, m)| RawJoint {
                name: m.name.clone(),
                parent: None,
                rest: Transform::from_translation(Vec3::new(
                    (i % 3) as f32 - 1.0,
                    1.0 - (i / 3) as f32,
                    0.0,
                )),
            })
            .collect(),
    })
    .expect("nine roots form a skeleton");
    Asset {
        source: "materials.glb".into(),
        scene: 0,
        scenes: vec![SceneInfo {
            name: "materials".to_owned(),
            roots: (0..n).collect(),
        }],
        node_of_joint: (0..n).collect(),
        joint_of_node: (0..n).map(|j| Some(JointIndex(j as u32))).collect(),
        node_names: skeleton.names().to_vec(),
        skeleton,
        meshes: materials
            .iter()
            .enumerate()
            .map(|(i, m)| Mesh {
                name: m.name.clone(),
                primitives: vec![sphere(i)],
                weights: vec![],
                target_names: vec![],
            })
            .collect(),
        instances: (0..n)
            .map(|i| MeshInstance {
                joint: JointIndex(i as u32),
                mesh: i,
                skin: None,
                weights: None,
            })
            .collect(),
        materials,
        ..Asset::default()
    }
}
