//! Every shared sample model imports, with the counts of `../shared/models/README.md`, and
//! specific values decoded from the files.

mod common;

use common::{close, load, models_dir};
use glam::{Mat4, Vec3};
use puppetry_gltf::{AlphaMode, Asset, ImportOptions, import};
use puppetry_rig::{JointIndex, Transform, local_to_model};

/// Expected counts per model: (file, unique skin joints, nodes, skins, clips, channels in
/// all clips, primitives over all meshes).
const EXPECTED: &[(&str, usize, usize, usize, usize, usize, usize)] = &[
    ("RiggedSimple/RiggedSimple.glb", 2, 5, 1, 1, 3, 1),
    ("RiggedFigure/RiggedFigure.glb", 19, 22, 1, 1, 57, 1),
    ("CesiumMan/CesiumMan.glb", 19, 22, 1, 1, 57, 1),
    ("Fox/Fox.glb", 24, 26, 1, 3, 63, 1),
    ("BrainStem/BrainStem.glb", 18, 22, 1, 1, 57, 59),
    ("SimpleSkin/SimpleSkin.gltf", 2, 3, 1, 1, 1, 1),
    (
        "RecursiveSkeletons/RecursiveSkeletons.glb",
        840,
        924,
        84,
        1,
        840,
        1,
    ),
    (
        "InterpolationTest/InterpolationTest.glb",
        0,
        12,
        0,
        9,
        9,
        10,
    ),
    ("AnimatedMorphCube/AnimatedMorphCube.glb", 0, 1, 0, 1, 1, 1),
    ("SimpleMorph/SimpleMorph.gltf", 0, 1, 0, 1, 1, 1),
    ("MorphStressTest/MorphStressTest.glb", 0, 1, 0, 3, 3, 2),
    (
        "RobotExpressive/RobotExpressive.glb",
        43,
        74,
        2,
        14,
        193,
        19,
    ),
    ("raylib_robot/robot.glb", 43, 58, 1, 14, 1806, 19),
    ("Wizard/Wizard.glb", 32, 40, 1, 11, 1056, 6),
    ("greenman/greenman.glb", 12, 14, 1, 4, 144, 1),
    ("AnimatedTriangle/AnimatedTriangle.gltf", 0, 1, 0, 1, 1, 1),
    ("BoxAnimated/BoxAnimated.glb", 0, 4, 0, 1, 2, 2),
    (
        "SimpleSparseAccessor/SimpleSparseAccessor.gltf",
        0,
        1,
        0,
        0,
        0,
        1,
    ),
    (
        "AnimatedMorphCubeQuantized/AnimatedMorphCube.gltf",
        0,
        2,
        0,
        1,
        1,
        1,
    ),
    (
        "TextureTransformTest/TextureTransformTest.gltf",
        0,
        12,
        0,
        0,
        0,
        9,
    ),
    ("NegativeScaleTest/NegativeScaleTest.glb", 0, 14, 0, 0, 0, 8),
    ("OrientationTest/OrientationTest.glb", 0, 13, 0, 0, 0, 13),
    ("DamagedHelmet/DamagedHelmet.glb", 0, 1, 0, 0, 0, 1),
];

fn unique_joints(a: &Asset) -> usize {
    let mut all: Vec<JointIndex> = a
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().copied())
        .collect();
    all.sort_unstable();
    all.dedup();
    all.len()
}

#[test]
fn every_shared_model_imports_with_the_documented_counts() {
    // Every model file in the folder is listed above.
    let mut files = Vec::new();
    for dir in std::fs::read_dir(models_dir()).expect("models folder") {
        let dir = dir.expect("entry").path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).expect("model folder") {
            let p = f.expect("entry").path();
            if matches!(p.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")) {
                let rel = p
                    .strip_prefix(models_dir())
                    .expect("prefix")
                    .to_string_lossy()
                    .into_owned();
                files.push(rel);
            }
        }
    }
    files.sort();
    let mut listed: Vec<String> = EXPECTED.iter().map(|e| e.0.to_owned()).collect();
    listed.sort();
    assert_eq!(
        files, listed,
        "model files on disk vs the expectations table"
    );

    for &(file, joints, nodes, skins, clips, channels, prims) in EXPECTED {
        let a = load(file);
        assert_eq!(unique_joints(&a), joints, "{file}: joints");
        assert_eq!(a.node_names.len(), nodes, "{file}: nodes");
        assert_eq!(
            a.skeleton.len(),
            nodes,
            "{file}: every node is in the scene skeleton"
        );
        assert_eq!(a.skins.len(), skins, "{file}: skins");
        assert_eq!(a.clips.len(), clips, "{file}: clips");
        assert_eq!(
            a.clips.iter().map(|c| c.channel_count()).sum::<usize>(),
            channels,
            "{file}: channels"
        );
        assert_eq!(
            a.meshes.iter().map(|m| m.primitives.len()).sum::<usize>(),
            prims,
            "{file}: primitives"
        );
        // The node↔joint maps are inverse to each other.
        for (j, &n) in a.node_of_joint.iter().enumerate() {
            assert_eq!(
                a.joint_of_node[n],
                Some(JointIndex(j as u32)),
                "{file}: node {n}"
            );
        }
        // Every primitive's attributes agree in length, and skinned ones have influences.
        for inst in &a.instances {
            for p in &a.meshes[inst.mesh].primitives {
                let n = p.positions.len();
                if let Some(v) = &p.normals {
                    assert_eq!(v.len(), n);
                }
                if inst.skin.is_some() {
                    assert_eq!(p.influences.as_ref().expect("influences").vertex_count(), n);
                }
            }
        }
    }
}

#[test]
fn clip_durations_match_the_readme() {
    let fox = load("Fox/Fox.glb");
    let d: Vec<(&str, f32)> = fox
        .clips
        .iter()
        .map(|c| (c.name.as_str(), c.duration))
        .collect();
    assert_eq!(d.len(), 3);
    for ((name, dur), (en, ed)) in
        d.iter()
            .zip([("Survey", 3.417), ("Walk", 0.708), ("Run", 1.158)])
    {
        assert_eq!(*name, en);
        close(*dur, ed, 1e-3);
    }
    let fox_r: usize = fox.clips.iter().map(|c| c.rotations.len()).sum();
    let fox_t: usize = fox.clips.iter().map(|c| c.translations.len()).sum();
    assert_eq!((fox_r, fox_t), (60, 3));
    close(
        load("BrainStem/BrainStem.glb").clips[0].duration,
        34.88,
        1e-3,
    );
    close(
        load("RiggedFigure/RiggedFigure.glb").clips[0].duration,
        1.25,
        1e-4,
    );
    let rs = load("RiggedSimple/RiggedSimple.glb");
    assert_eq!(rs.clips[0].rotations[0].times.len(), 50);
    close(rs.clips[0].rotations[0].times[0], 0.0417, 1e-4);
    let morph = load("AnimatedMorphCube/AnimatedMorphCube.glb");
    assert_eq!(morph.clips[0].name, "Square");
    assert_eq!(morph.clips[0].weights[0].times.len(), 127);
    assert_eq!(morph.clips[0].weights[0].width, 2);
    close(morph.clips[0].duration, 4.2, 1e-4);
    let stress = load("MorphStressTest/MorphStressTest.glb");
    let names: Vec<&str> = stress.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Individuals", "TheWave", "Pulse"]);
    for (c, d) in stress.clips.iter().zip([9.37, 1.97, 6.37]) {
        close(c.duration, d, 0.01);
    }
    assert_eq!(stress.meshes[0].target_names.len(), 8);
    assert_eq!(stress.images.len(), 3);
    let green = load("greenman/greenman.glb");
    for (c, d) in green.clips.iter().zip([0.167, 2.5, 1.25, 0.833]) {
        close(c.duration, d, 1e-3);
    }
    let robot = load("RobotExpressive/RobotExpressive.glb");
    let (r, t, w) = robot.clips.iter().fold((0, 0, 0), |(r, t, w), c| {
        (
            r + c.rotations.len(),
            t + c.translations.len(),
            w + c.weights.len(),
        )
    });
    assert_eq!((r, t, w), (147, 32, 14));
    let interp = load("InterpolationTest/InterpolationTest.glb");
    for c in &interp.clips {
        let keys = c
            .translations
            .iter()
            .map(|t| t.times.len())
            .chain(c.rotations.iter().map(|t| t.times.len()))
            .chain(c.scales.iter().map(|t| t.times.len()));
        for k in keys {
            assert_eq!(k, 5, "{}", c.name);
        }
        if c.name.starts_with("CubicSpline") {
            let n = c
                .translations
                .iter()
                .map(|t| t.values.len())
                .chain(c.rotations.iter().map(|t| t.values.len()))
                .chain(c.scales.iter().map(|t| t.values.len()));
            for v in n {
                assert_eq!(v, 15, "{}: three values per key", c.name);
            }
        }
    }
}

#[test]
fn simple_skin_values() {
    let a = load("SimpleSkin/SimpleSkin.gltf");
    // Scene roots 0 and 1; node 2 under node 1: depth-first order keeps node order.
    assert_eq!(a.node_of_joint, vec![0, 1, 2]);
    assert_eq!(a.skeleton.parents(), &[None, None, Some(JointIndex(1))]);
    let skin = &a.skins[0];
    assert_eq!(skin.joints, vec![JointIndex(1), JointIndex(2)]);
    assert_eq!(skin.skeleton_root, None);
    assert_eq!(skin.inverse_bind[0], Mat4::IDENTITY);
    assert_eq!(
        skin.inverse_bind[1],
        Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0))
    );
    assert_eq!(
        a.skeleton.rest_pose()[2].translation,
        Vec3::new(0.0, 1.0, 0.0)
    );
    let prim = &a.meshes[0].primitives[0];
    assert_eq!(prim.positions.len(), 10);
    assert_eq!(prim.positions[9], Vec3::new(0.5, 2.0, 0.0));
    assert_eq!(prim.indices.as_ref().map(Vec::len), Some(24));
    let inf = prim.influences.as_ref().expect("influences");
    assert_eq!(inf.per_vertex, 4);
    assert_eq!(&inf.joints[8..12], &[0, 1, 0, 0]);
    assert_eq!(&inf.weights[8..12], &[0.75, 0.25, 0.0, 0.0]);
    assert_eq!(a.instances.len(), 1);
    assert_eq!(
        (a.instances[0].joint, a.instances[0].skin),
        (JointIndex(0), Some(0))
    );
    let track = &a.clips[0].rotations[0];
    assert_eq!(track.joint, JointIndex(2));
    assert_eq!(
        track.times,
        (0..12).map(|i| i as f32 * 0.5).collect::<Vec<_>>()
    );
    // Keys are renormalised: (0, 0, 0.707, 0.707) becomes exactly unit length.
    let q = track.values[2];
    close(q.z, std::f32::consts::FRAC_1_SQRT_2, 1e-6);
    close(q.length(), 1.0, 1e-6);
    close(track.values[8].z, -std::f32::consts::FRAC_1_SQRT_2, 1e-6);
    close(a.clips[0].duration, 5.5, 0.0);
    assert!(a.materials.is_empty());
}

#[test]
fn rigged_simple_decomposes_matrices_and_keeps_skin_skeleton() {
    let a = load("RiggedSimple/RiggedSimple.glb");
    let skin = &a.skins[0];
    assert!(skin.skeleton_root.is_some());
    assert_eq!(skin.joints.len(), 2);
    for t in a.skeleton.rest_pose() {
        assert!(t.is_finite());
        close(t.rotation.length(), 1.0, 1e-5);
    }
    // The rest pose is the bind pose: every joint matrix model × IBM is the same rigid
    // transform (here the Z_UP root's), so the mesh is undeformed at rest.
    let model = world_matrices(&a);
    let z_up = model[a.skeleton.find("Z_UP").expect("Z_UP").get()];
    for (j, ib) in skin.joints.iter().zip(&skin.inverse_bind) {
        let m = model[j.get()] * *ib;
        assert!(m.abs_diff_eq(z_up, 1e-4), "joint {j}: {m} vs {z_up}");
    }
}

#[test]
fn recursive_skeletons_84_skins_share_one_mesh() {
    let a = load("RecursiveSkeletons/RecursiveSkeletons.glb");
    assert_eq!(a.skins.len(), 84);
    assert!(
        a.skins
            .iter()
            .all(|s| s.joints.len() == 10 && s.skeleton_root.is_none())
    );
    assert_eq!(a.instances.len(), 84);
    assert!(a.instances.iter().all(|i| i.mesh == 0 && i.skin.is_some()));
    let mut skins: Vec<usize> = a.instances.iter().filter_map(|i| i.skin).collect();
    skins.sort_unstable();
    skins.dedup();
    assert_eq!(skins.len(), 84, "each instance has its own skin");
    let depth = (0..a.skeleton.len())
        .map(|j| a.skeleton.depth(JointIndex(j as u32)))
        .max();
    assert_eq!(depth, Some(29), "30 levels");
    assert_eq!(a.clips[0].rotations.len(), 840);
    assert!(a.clips[0].rotations.iter().all(|t| t.times.len() == 3));
}

#[test]
fn robot_expressive_two_skins_share_joints() {
    let a = load("RobotExpressive/RobotExpressive.glb");
    assert_eq!(a.skins.len(), 2);
    assert_eq!(a.skins[0].joints.len(), 43);
    assert_eq!(a.skins[0].joints, a.skins[1].joints);
    let rigid = a.instances.iter().filter(|i| i.skin.is_none()).count();
    assert_eq!(rigid, 12);
    assert_eq!(a.materials.len(), 3);
    let morphs: Vec<&puppetry_gltf::Mesh> =
        a.meshes.iter().filter(|m| !m.weights.is_empty()).collect();
    let prims_with_targets: usize = morphs
        .iter()
        .map(|m| m.primitives.iter().filter(|p| p.targets.len() == 3).count())
        .sum();
    assert_eq!(prims_with_targets, 3);
    assert!(morphs.iter().all(|m| m.target_names.len() == 3));
    // The weights channels have the target mesh's width.
    assert!(
        a.clips
            .iter()
            .flat_map(|c| &c.weights)
            .all(|w| w.width == 3)
    );
}

#[test]
fn greenman_has_three_top_level_joints() {
    let a = load("greenman/greenman.glb");
    let skin = &a.skins[0];
    let top: Vec<&str> = skin
        .joints
        .iter()
        .filter(|j| {
            a.skeleton
                .parent(**j)
                .is_none_or(|p| !skin.joints.contains(&p))
        })
        .map(|j| a.skeleton.name(*j))
        .collect();
    assert_eq!(top, ["root", "socket_hand_L", "socket_hand_R"]);
    let parent = a
        .skeleton
        .parent(a.skeleton.find("root").expect("root"))
        .expect("parent");
    assert_eq!(a.skeleton.name(parent), "Armature");
}

#[test]
fn sparse_accessor_displaces_three_vertices() {
    let a = load("SimpleSparseAccessor/SimpleSparseAccessor.gltf");
    let p = &a.meshes[0].primitives[0].positions;
    assert_eq!(p.len(), 14);
    for (i, v) in p.iter().enumerate() {
        let expected = match i {
            8 => Vec3::new(1.0, 2.0, 0.0),
            10 => Vec3::new(3.0, 3.0, 0.0),
            12 => Vec3::new(5.0, 4.0, 0.0),
            _ => Vec3::new((i % 7) as f32, (i / 7) as f32, 0.0),
        };
        assert_eq!(*v, expected, "vertex {i}");
    }
}

fn world_matrices(a: &Asset) -> Vec<Mat4> {
    let mut model = vec![Mat4::IDENTITY; a.skeleton.len()];
    local_to_model(&a.skeleton, a.skeleton.rest_pose(), &mut model);
    model
}

#[test]
fn quantized_morph_cube_matches_the_float_one() {
    let f = load("AnimatedMorphCube/AnimatedMorphCube.glb");
    let q = load("AnimatedMorphCubeQuantized/AnimatedMorphCube.gltf");
    assert_eq!(q.extensions_required, ["KHR_mesh_quantization"]);
    let (fw, qw) = (world_matrices(&f), world_matrices(&q));
    let fi = &f.instances[0];
    let qi = &q.instances[0];
    let fm = fw[fi.joint.get()];
    let qm = qw[qi.joint.get()];
    let fp = &f.meshes[fi.mesh].primitives[0];
    let qp = &q.meshes[qi.mesh].primitives[0];
    assert_eq!(fp.positions.len(), qp.positions.len());
    assert_eq!(qp.targets.len(), 2);
    // World-space base positions and morph deltas: vertex order differs, so match each
    // quantized vertex (and its deltas) to the nearest float one. One quantization step
    // is 3.65e-6 × 100 = 3.6e-4 world units.
    let tol = 1e-3;
    for (v, qpos) in qp.positions.iter().enumerate() {
        let qworld = qm.transform_point3(*qpos);
        let qn = qm
            .transform_vector3(qp.normals.as_ref().expect("n")[v])
            .normalize();
        let best = fp
            .positions
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                let fnorm = fm
                    .transform_vector3(fp.normals.as_ref().expect("n")[*i])
                    .normalize();
                fm.transform_point3(**p).distance(qworld) < tol && fnorm.dot(qn) > 0.99
            })
            .map(|(i, _)| i)
            .next();
        let Some(i) = best else {
            panic!("quantized vertex {v} at {qworld} has no float twin")
        };
        for t in 0..2 {
            let qd = qm.transform_vector3(qp.targets[t].positions.as_ref().expect("dp")[v]);
            let fd = fm.transform_vector3(fp.targets[t].positions.as_ref().expect("dp")[i]);
            assert!(qd.distance(fd) < tol, "vertex {v} target {t}: {qd} vs {fd}");
        }
    }
    // The normalized u8 weight keys decode to [0, 1] as the float file's do.
    let (fk, qk) = (&f.clips[0].weights[0], &q.clips[0].weights[0]);
    assert_eq!(fk.values.len(), qk.values.len());
    for (a, b) in fk.values.iter().zip(&qk.values) {
        close(*a, *b, 1.0 / 255.0 + 1e-6);
    }
}

#[test]
fn texture_transforms_are_parsed() {
    let a = load("TextureTransformTest/TextureTransformTest.gltf");
    let tr = |name: &str| {
        let m = a
            .materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("{name}"));
        m.base_color_texture.expect("texture").transform
    };
    assert_eq!(tr("Offset U").offset, glam::Vec2::new(0.5, 0.0));
    assert_eq!(tr("Offset V").offset, glam::Vec2::new(0.0, 0.5));
    assert_eq!(tr("Offset UV").offset, glam::Vec2::new(0.5, 0.5));
    close(tr("Rotation").rotation, std::f32::consts::FRAC_PI_8, 1e-7);
    assert_eq!(tr("Scale").scale, glam::Vec2::new(1.5, 1.5));
    let all = tr("All");
    assert_eq!(
        (all.offset, all.rotation, all.scale),
        (glam::Vec2::new(-0.2, -0.1), 0.3, glam::Vec2::new(1.5, 1.5))
    );
    assert_eq!(tr("Correct"), puppetry_gltf::TextureTransform::default());
    // The matrix maps uv (1, 0) through scale, rotation, then offset.
    let m = all.matrix();
    let uv = m.transform_point2(glam::Vec2::new(1.0, 0.0));
    let (s, c) = 0.3f32.sin_cos();
    close(uv.x, -0.2 + 1.5 * c, 1e-6);
    close(uv.y, -0.1 - 1.5 * s, 1e-6);
    assert_eq!(a.images.len(), 5);
    assert!(
        a.images
            .iter()
            .all(|i| i.rgba8.len() == (i.width * i.height * 4) as usize && i.width > 0)
    );
}

#[test]
fn damaged_helmet_has_all_five_textures() {
    let a = load("DamagedHelmet/DamagedHelmet.glb");
    let m = &a.materials[0];
    assert!(m.base_color_texture.is_some());
    assert!(m.metallic_roughness_texture.is_some());
    assert!(m.normal_texture.is_some());
    assert!(m.occlusion_texture.is_some());
    assert!(m.emissive_texture.is_some());
    assert_eq!(m.emissive, Vec3::ONE);
    assert_eq!(m.alpha_mode, AlphaMode::Opaque);
    assert_eq!(a.images.len(), 5);
    assert_eq!((a.images[0].width, a.images[0].height), (2048, 2048));
    let p = &a.meshes[0].primitives[0];
    assert!(p.normals.is_some() && p.uvs[0].is_some());
}

#[test]
fn cesium_man_texture_and_skinned_node_transform() {
    let a = load("CesiumMan/CesiumMan.glb");
    assert_eq!(a.images.len(), 1);
    assert!(a.materials[0].base_color_texture.is_some());
    let robot = load("RobotExpressive/RobotExpressive.glb");
    // Two skinned mesh nodes carry their own transform (to be ignored by skinning).
    let with_own = robot
        .instances
        .iter()
        .filter(|i| {
            i.skin.is_some() && robot.skeleton.rest_pose()[i.joint.get()] != Transform::IDENTITY
        })
        .count();
    assert_eq!(with_own, 2);
}

#[test]
fn scene_option_selects_and_rejects() {
    let path = models_dir().join("Fox/Fox.glb");
    let a = import(
        &path,
        &ImportOptions {
            scene: Some(0),
            ..ImportOptions::default()
        },
    )
    .expect("scene 0");
    assert_eq!(a.scene, 0);
    let e = import(
        &path,
        &ImportOptions {
            scene: Some(3),
            ..ImportOptions::default()
        },
    )
    .expect_err("scene 3");
    let msg = e.to_string();
    assert!(
        msg.contains("Fox.glb")
            && msg.contains("/scenes")
            && msg.contains("scene 3 does not exist"),
        "{msg}"
    );
}

#[test]
fn morph_defaults_and_target_names() {
    let a = load("SimpleMorph/SimpleMorph.gltf");
    let m = &a.meshes[0];
    assert_eq!(m.weights, vec![0.5, 0.5]);
    assert_eq!(m.primitives[0].targets.len(), 2);
    assert!(
        m.primitives[0]
            .targets
            .iter()
            .all(|t| t.positions.is_some() && t.normals.is_none())
    );
    let cube = load("AnimatedMorphCube/AnimatedMorphCube.glb");
    let t = &cube.meshes[0].primitives[0].targets[0];
    assert!(t.positions.is_some() && t.normals.is_some() && t.tangents.is_some());
}

/// The sample models are clean files: none breaks a rule the importer only warns about
/// (a warning here means a check has false positives).
#[test]
fn shared_models_import_without_warnings() {
    for (file, ..) in EXPECTED {
        let a = load(file);
        assert!(a.warnings.is_empty(), "{file}: {:#?}", a.warnings);
    }
}
