//! import → export_glb → import gives the same skeleton, geometry, skins, materials,
//! images and clip keys, for every shared model and for a hand-built asset.

mod common;

use common::{load, models_dir};
use glam::{Mat4, Quat, Vec3};
use puppetry_anim::{Clip, Interpolation, Track, WeightsTrack};
use puppetry_gltf::{
    Asset, ExportError, ImportOptions, Mesh, MeshInstance, MorphTarget, Primitive, Skin, Topology,
    export_glb, import_slice,
};
use puppetry_rig::skinning::Influences;
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};
use std::path::Path;

const TOL: f32 = 1e-6;

#[track_caller]
fn same_f32(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= TOL * x.abs().max(1.0),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

fn flat3(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

fn reimport(a: &Asset) -> Asset {
    let bytes =
        export_glb(a, &a.clips).unwrap_or_else(|e| panic!("{}: export: {e}", a.source.display()));
    import_slice(
        &bytes,
        None,
        Path::new("roundtrip.glb"),
        &ImportOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{}: re-import: {e}", a.source.display()))
}

fn same_clips(a: &[Clip], b: &[Clip], file: &str) {
    assert_eq!(a.len(), b.len(), "{file}: clips");
    for (ca, cb) in a.iter().zip(b) {
        let w = format!("{file} clip {:?}", ca.name);
        assert_eq!(ca.name, cb.name);
        assert!((ca.duration - cb.duration).abs() <= TOL, "{w}: duration");
        assert_eq!(ca.channel_count(), cb.channel_count(), "{w}");
        for (x, y) in ca
            .translations
            .iter()
            .zip(&cb.translations)
            .chain(ca.scales.iter().zip(&cb.scales))
        {
            assert_eq!(
                (x.joint, x.interpolation),
                (y.joint, y.interpolation),
                "{w}"
            );
            same_f32(&x.times, &y.times, &w);
            same_f32(&flat3(&x.values), &flat3(&y.values), &w);
        }
        for (x, y) in ca.rotations.iter().zip(&cb.rotations) {
            assert_eq!(
                (x.joint, x.interpolation),
                (y.joint, y.interpolation),
                "{w}"
            );
            same_f32(&x.times, &y.times, &w);
            let fx: Vec<f32> = x.values.iter().flat_map(|q| q.to_array()).collect();
            let fy: Vec<f32> = y.values.iter().flat_map(|q| q.to_array()).collect();
            same_f32(&fx, &fy, &w);
        }
        for (x, y) in ca.weights.iter().zip(&cb.weights) {
            assert_eq!(
                (x.joint, x.interpolation, x.width),
                (y.joint, y.interpolation, y.width),
                "{w}"
            );
            same_f32(&x.times, &y.times, &w);
            same_f32(&x.values, &y.values, &w);
        }
    }
}

fn same_mesh(a: &Mesh, b: &Mesh, w: &str) {
    assert_eq!(a.name, b.name, "{w}");
    same_f32(&a.weights, &b.weights, w);
    assert_eq!(a.target_names, b.target_names, "{w}");
    assert_eq!(a.primitives.len(), b.primitives.len(), "{w}");
    for (k, (p, q)) in a.primitives.iter().zip(&b.primitives).enumerate() {
        let w = format!("{w} primitive {k}");
        assert_eq!(p.topology, q.topology, "{w}");
        assert_eq!(p.material, q.material, "{w}");
        assert_eq!(p.indices, q.indices, "{w}");
        same_f32(&flat3(&p.positions), &flat3(&q.positions), &w);
        let opt3 = |v: &Option<Vec<Vec3>>| v.as_ref().map(|v| flat3(v));
        assert_eq!(p.normals.is_some(), q.normals.is_some(), "{w}");
        same_f32(
            &opt3(&p.normals).unwrap_or_default(),
            &opt3(&q.normals).unwrap_or_default(),
            &w,
        );
        let t = |v: &Option<Vec<glam::Vec4>>| {
            v.as_ref()
                .map(|v| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>())
                .unwrap_or_default()
        };
        same_f32(&t(&p.tangents), &t(&q.tangents), &w);
        same_f32(&t(&p.colors), &t(&q.colors), &w);
        for s in 0..2 {
            let u = |v: &Option<Vec<glam::Vec2>>| {
                v.as_ref()
                    .map(|v| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>())
            };
            assert_eq!(u(&p.uvs[s]).is_some(), u(&q.uvs[s]).is_some(), "{w}");
            same_f32(
                &u(&p.uvs[s]).unwrap_or_default(),
                &u(&q.uvs[s]).unwrap_or_default(),
                &w,
            );
        }
        match (&p.influences, &q.influences) {
            (Some(x), Some(y)) => {
                assert_eq!(x.per_vertex, y.per_vertex, "{w}");
                assert_eq!(x.joints, y.joints, "{w}");
                same_f32(&x.weights, &y.weights, &w);
            }
            (None, None) => {}
            _ => panic!("{w}: influences present in one only"),
        }
        assert_eq!(p.targets.len(), q.targets.len(), "{w}");
        for (x, y) in p.targets.iter().zip(&q.targets) {
            for (u, v) in [
                (&x.positions, &y.positions),
                (&x.normals, &y.normals),
                (&x.tangents, &y.tangents),
            ] {
                assert_eq!(u.is_some(), v.is_some(), "{w}");
                same_f32(
                    &opt3(u).unwrap_or_default(),
                    &opt3(v).unwrap_or_default(),
                    &w,
                );
            }
        }
    }
}

fn same_asset(a: &Asset, b: &Asset) {
    let file = a.source.display().to_string();
    assert_eq!(a.skeleton.names(), b.skeleton.names(), "{file}");
    assert_eq!(a.skeleton.parents(), b.skeleton.parents(), "{file}");
    for (j, (x, y)) in a
        .skeleton
        .rest_pose()
        .iter()
        .zip(b.skeleton.rest_pose())
        .enumerate()
    {
        let fx = [
            x.translation.to_array().as_slice(),
            &x.rotation.to_array(),
            &x.scale.to_array(),
        ]
        .concat();
        let fy = [
            y.translation.to_array().as_slice(),
            &y.rotation.to_array(),
            &y.scale.to_array(),
        ]
        .concat();
        same_f32(&fx, &fy, &format!("{file} rest of joint {j}"));
    }
    assert_eq!(a.skins.len(), b.skins.len(), "{file}");
    for (s, t) in a.skins.iter().zip(&b.skins) {
        assert_eq!(
            (&s.name, &s.joints, s.skeleton_root),
            (&t.name, &t.joints, t.skeleton_root),
            "{file}"
        );
        let f = |m: &[Mat4]| {
            m.iter()
                .flat_map(|m| m.to_cols_array())
                .collect::<Vec<f32>>()
        };
        same_f32(&f(&s.inverse_bind), &f(&t.inverse_bind), &file);
    }
    assert_eq!(a.meshes.len(), b.meshes.len(), "{file}");
    for (i, (m, n)) in a.meshes.iter().zip(&b.meshes).enumerate() {
        same_mesh(m, n, &format!("{file} mesh {i}"));
    }
    assert_eq!(a.instances.len(), b.instances.len(), "{file}");
    for (x, y) in a.instances.iter().zip(&b.instances) {
        assert_eq!(
            (x.joint, x.mesh, x.skin, &x.weights),
            (y.joint, y.mesh, y.skin, &y.weights),
            "{file}"
        );
    }
    assert_eq!(a.materials.len(), b.materials.len(), "{file}");
    for (m, n) in a.materials.iter().zip(&b.materials) {
        assert_eq!(format!("{m:?}"), format!("{n:?}"), "{file}: material");
    }
    assert_eq!(a.textures, b.textures, "{file}");
    assert_eq!(a.images.len(), b.images.len(), "{file}");
    for (x, y) in a.images.iter().zip(&b.images) {
        assert_eq!((x.width, x.height), (y.width, y.height), "{file}");
        assert!(x.rgba8 == y.rgba8, "{file}: image {} pixels differ", x.name);
    }
    same_clips(&a.clips, &b.clips, &file);
}

#[test]
fn every_shared_model_round_trips() {
    let mut count = 0;
    for dir in std::fs::read_dir(models_dir()).expect("models") {
        let dir = dir.expect("entry").path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).expect("dir") {
            let p = f.expect("entry").path();
            if !matches!(p.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")) {
                continue;
            }
            let rel = p
                .strip_prefix(models_dir())
                .expect("prefix")
                .to_string_lossy()
                .into_owned();
            let a = load(&rel);
            let b = reimport(&a);
            same_asset(&a, &b);
            // Export → import is a fixed point: exporting the re-imported asset again gives
            // the same bytes.
            let once = export_glb(&b, &b.clips).expect("export");
            let twice = export_glb(&reimport(&b), &b.clips).expect("export");
            assert!(once == twice, "{rel}: export of the re-import differs");
            count += 1;
        }
    }
    assert_eq!(count, 23);
}

/// A two-joint arm with a skinned quad, a morph target, emissive > 1 and all
/// interpolation kinds: what `puppetry rig` and `bake` produce.
fn hand_built() -> Asset {
    let raw = RawSkeleton {
        joints: vec![
            RawJoint {
                name: "base".into(),
                parent: None,
                rest: Transform::IDENTITY,
            },
            RawJoint {
                name: "link1".into(),
                parent: Some(0),
                rest: Transform::from_translation(Vec3::new(0.0, 0.5, 0.0)),
            },
            RawJoint {
                name: "mesh".into(),
                parent: None,
                rest: Transform::IDENTITY,
            },
        ],
    };
    let (skeleton, _) = Skeleton::build(&raw).expect("skeleton");
    let positions = vec![
        Vec3::new(-0.1, 0.0, 0.0),
        Vec3::new(0.1, 0.0, 0.0),
        Vec3::new(0.1, 1.0, 0.0),
        Vec3::new(-0.1, 1.0, 0.0),
    ];
    let prim = Primitive {
        topology: Topology::Triangles,
        positions: positions.clone(),
        normals: Some(vec![Vec3::Z; 4]),
        tangents: None,
        uvs: [
            Some(vec![
                glam::Vec2::ZERO,
                glam::Vec2::X,
                glam::Vec2::ONE,
                glam::Vec2::Y,
            ]),
            None,
        ],
        colors: Some(vec![glam::Vec4::new(1.0, 0.0, 0.0, 1.0); 4]),
        // 6 slots per vertex: written as JOINTS_0/JOINTS_1, read back padded to 8.
        influences: Some(Influences {
            per_vertex: 8,
            joints: [[0u16, 1, 0, 0, 1, 0, 0, 0]; 4].concat(),
            weights: [[0.5f32, 0.25, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0]; 4].concat(),
        }),
        indices: Some(vec![0, 1, 2, 0, 2, 3]),
        material: Some(0),
        targets: vec![MorphTarget {
            positions: Some(vec![Vec3::new(0.0, 0.0, 0.1); 4]),
            normals: None,
            tangents: None,
        }],
    };
    let mat = puppetry_gltf::Material {
        name: "glow".into(),
        emissive: Vec3::new(4.0, 2.0, 0.0),
        ..Default::default()
    };
    let j1 = JointIndex(1);
    let clip = Clip {
        name: "wave".into(),
        duration: 2.0,
        translations: vec![Track {
            joint: j1,
            interpolation: Interpolation::Step,
            times: vec![0.0, 1.0],
            values: vec![Vec3::Y * 0.5, Vec3::Y],
        }],
        rotations: vec![Track {
            joint: j1,
            interpolation: Interpolation::CubicSpline,
            times: vec![0.0, 2.0],
            values: vec![
                Quat::from_xyzw(0.0, 0.0, 0.1, 0.0),
                Quat::IDENTITY,
                Quat::from_xyzw(0.0, 0.0, 0.1, 0.0),
                Quat::from_xyzw(0.0, 0.0, 0.2, 0.0),
                Quat::from_rotation_z(1.0),
                Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            ],
        }],
        scales: vec![Track {
            joint: JointIndex(0),
            interpolation: Interpolation::Linear,
            times: vec![0.5],
            values: vec![Vec3::splat(2.0)],
        }],
        weights: vec![WeightsTrack {
            joint: JointIndex(2),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            width: 1,
            values: vec![0.0, 1.0],
        }],
    };
    Asset {
        source: "hand-built".into(),
        skeleton,
        node_of_joint: vec![0, 1, 2],
        joint_of_node: vec![
            Some(JointIndex(0)),
            Some(JointIndex(1)),
            Some(JointIndex(2)),
        ],
        node_names: vec!["base".into(), "link1".into(), "mesh".into()],
        skins: vec![Skin {
            name: "arm".into(),
            joints: vec![JointIndex(0), j1],
            inverse_bind: vec![
                Mat4::IDENTITY,
                Mat4::from_translation(Vec3::new(0.0, -0.5, 0.0)),
            ],
            skeleton_root: Some(JointIndex(0)),
        }],
        meshes: vec![Mesh {
            name: "quad".into(),
            primitives: vec![prim],
            weights: vec![0.0],
            target_names: vec!["bulge".into()],
        }],
        instances: vec![MeshInstance {
            joint: JointIndex(2),
            mesh: 0,
            skin: Some(0),
            weights: Some(vec![0.5]),
        }],
        materials: vec![mat],
        clips: vec![clip],
        ..Asset::default()
    }
}

#[test]
fn hand_built_asset_round_trips() {
    let a = hand_built();
    let b = reimport(&a);
    same_asset(&a, &b);
    // Emissive above 1 travels through KHR_materials_emissive_strength.
    assert_eq!(b.materials[0].emissive, Vec3::new(4.0, 2.0, 0.0));
    assert!(
        b.extensions_used
            .contains(&"KHR_materials_emissive_strength".to_owned())
    );
    assert_eq!(
        b.clips[0].rotations[0].values.len(),
        6,
        "cubic spline keeps its tangents"
    );
}

#[test]
fn export_rejects_inconsistent_assets() {
    let mut a = hand_built();
    a.meshes[0].primitives[0].normals = Some(vec![Vec3::Z; 3]);
    assert!(matches!(
        export_glb(&a, &[]),
        Err(ExportError::AttributeLength {
            attribute: "NORMAL",
            found: 3,
            expected: 4,
            ..
        })
    ));
    let mut a = hand_built();
    a.instances.push(a.instances[0].clone());
    assert!(matches!(
        export_glb(&a, &[]),
        Err(ExportError::TwoMeshesOnJoint { joint: 2 })
    ));
    let mut a = hand_built();
    a.meshes[0].primitives[0].indices = Some(vec![0, 1, 9]);
    let e = export_glb(&a, &[]).expect_err("index");
    assert_eq!(e.to_string(), "vertex 9 does not exist (there are 4)");
    let a = hand_built();
    let mut clip = a.clips[0].clone();
    clip.translations[0].times = vec![1.0, 0.5];
    let e = export_glb(&a, &[clip]).expect_err("times");
    assert!(
        e.to_string()
            .contains("times are not finite and increasing"),
        "{e}"
    );
    let mut a = hand_built();
    a.skins[0].inverse_bind.pop();
    assert!(matches!(
        export_glb(&a, &[]),
        Err(ExportError::SkinLength {
            skin: 0,
            joints: 2,
            matrices: 1
        })
    ));
    let mut a = hand_built();
    a.images.push(puppetry_gltf::Image {
        name: "x".into(),
        width: 2,
        height: 2,
        rgba8: vec![0; 15],
        ..Default::default()
    });
    assert!(matches!(
        export_glb(&a, &[]),
        Err(ExportError::ImageSize {
            expected: 16,
            found: 15,
            ..
        })
    ));
}
