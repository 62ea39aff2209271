//! The built-in demo character: determinism of the committed files, proportions, skinning
//! weights, clips, and clips against the rig file's limits.

use glam::{Mat4, Quat, Vec3};
use puppetry_anim::{Clip, Interpolation};
use puppetry_assets::{DEMO_GLB, DEMO_JOINTS, DEMO_RIG, demo_character, demo_clips, demo_rig_text};
use puppetry_gltf::{Asset, ImportOptions, export_glb, import_slice};
use puppetry_rig::skinning::{joint_matrices, skin};
use puppetry_rig::{JointKind, RigFile, Transform, local_to_model};
use std::path::Path;

const NAMES: [&str; 19] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftUpperArm",
    "LeftForeArm",
    "LeftHand",
    "RightShoulder",
    "RightUpperArm",
    "RightForeArm",
    "RightHand",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
];

#[test]
fn committed_files_equal_a_fresh_generation() {
    let asset = demo_character();
    let glb = export_glb(&asset, &asset.clips).unwrap();
    assert!(
        glb == DEMO_GLB,
        "assets/demo.glb is stale ({} bytes committed, {} generated): run \
         `cargo run -p puppetry-assets --bin gen-assets`",
        DEMO_GLB.len(),
        glb.len()
    );
    assert_eq!(DEMO_RIG, demo_rig_text(), "assets/demo.rig.toml is stale");
    // And generation itself is deterministic.
    let again = demo_character();
    assert!(export_glb(&again, &again.clips).unwrap() == glb);
}

#[test]
fn joints_are_named_and_ordered() {
    let asset = demo_character();
    let names: Vec<&str> = asset.skeleton.names().iter().map(String::as_str).collect();
    assert_eq!(&names[..19], NAMES);
    assert_eq!(names[19], "Body", "the mesh node comes last");
    assert_eq!(asset.skeleton.len(), 20);
    let parent = |n: &str| {
        let j = asset.skeleton.find(n).unwrap();
        asset
            .skeleton
            .parent(j)
            .map(|p| asset.skeleton.name(p).to_owned())
    };
    assert_eq!(parent("Hips"), None);
    assert_eq!(parent("Body"), None);
    assert_eq!(parent("LeftHand").as_deref(), Some("LeftForeArm"));
    assert_eq!(parent("RightUpLeg").as_deref(), Some("Hips"));
    assert_eq!(parent("LeftShoulder").as_deref(), Some("Chest"));
    assert_eq!(asset.skins.len(), 1);
    assert_eq!(asset.skins[0].joints.len(), 19);
    assert_eq!(asset.instances.len(), 1);
    assert_eq!(asset.instances[0].skin, Some(0));
    assert_eq!(asset.materials.len(), 4);
    for (d, n) in DEMO_JOINTS.iter().zip(NAMES) {
        assert_eq!(d.name, n);
    }
}

fn all_positions(asset: &Asset) -> Vec<Vec3> {
    asset.meshes[0]
        .primitives
        .iter()
        .flat_map(|p| p.positions.iter().copied())
        .collect()
}

#[test]
fn proportions_units_and_facing() {
    let asset = demo_character();
    let p = all_positions(&asset);
    let min = p.iter().fold(Vec3::INFINITY, |a, b| a.min(*b));
    let max = p.iter().fold(Vec3::NEG_INFINITY, |a, b| a.max(*b));
    assert!(min.y.abs() < 1e-6, "feet on y = 0: {min}");
    assert!((max.y - 1.72).abs() < 1e-5, "1.72 m tall: {max}");
    assert!(
        (max.x - 0.87).abs() < 1e-5 && (min.x + 0.87).abs() < 1e-5,
        "T-pose span {min} {max}"
    );
    // Faces +Z: toes and nose reach further forward than anything reaches back.
    assert!(max.z > 0.18 && min.z > -0.11, "{min} {max}");
    // Left is +X.
    let hand = asset.skeleton.find("LeftHand").unwrap();
    let mut model = vec![Mat4::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut model);
    assert!(model[hand.get()].w_axis.x > 0.5);
    // Inverse binds undo the rest pose.
    for (j, ib) in asset.skins[0]
        .joints
        .iter()
        .zip(&asset.skins[0].inverse_bind)
    {
        let m = model[j.get()] * *ib;
        assert!(
            m.abs_diff_eq(Mat4::IDENTITY, 1e-6),
            "{}",
            asset.skeleton.name(*j)
        );
    }
}

#[test]
fn weights_sum_to_one_with_two_blended_influences_at_joints() {
    let asset = demo_character();
    let mut blended_joints = std::collections::BTreeSet::new();
    for prim in &asset.meshes[0].primitives {
        let inf = prim.influences.as_ref().unwrap();
        assert_eq!(inf.per_vertex, 4);
        assert_eq!(inf.vertex_count(), prim.positions.len());
        assert!(inf.max_used() <= 2);
        for v in 0..inf.vertex_count() {
            let w = &inf.weights[v * 4..v * 4 + 4];
            let sum: f32 = w.iter().sum();
            assert!((sum - 1.0).abs() < 1e-6, "vertex {v}: {w:?}");
            if w[1] > 0.0 {
                blended_joints.insert(inf.joints[v * 4]);
                blended_joints.insert(inf.joints[v * 4 + 1]);
            }
        }
        let normals = prim.normals.as_ref().unwrap();
        assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
        let idx = prim.indices.as_ref().unwrap();
        assert_eq!(idx.len() % 3, 0);
        assert!(idx.iter().all(|&i| (i as usize) < prim.positions.len()));
    }
    // Every joint blends with a neighbour somewhere.
    for (i, n) in NAMES.iter().enumerate() {
        assert!(blended_joints.contains(&(i as u16)), "{n} never blended");
    }
}

/// Outward-facing triangles: each triangle's normal agrees with its vertices' normals.
#[test]
fn triangles_wind_counter_clockwise_outwards() {
    let asset = demo_character();
    for prim in &asset.meshes[0].primitives {
        let p = &prim.positions;
        let n = prim.normals.as_ref().unwrap();
        for t in prim.indices.as_ref().unwrap().chunks(3) {
            let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
            let face = (p[b] - p[a]).cross(p[c] - p[a]);
            if face.length() < 1e-9 {
                continue;
            }
            let avg = n[a] + n[b] + n[c];
            assert!(face.dot(avg) > 0.0, "inward triangle {t:?}");
        }
    }
}

fn clip<'a>(clips: &'a [Clip], name: &str) -> &'a Clip {
    clips.iter().find(|c| c.name == name).unwrap()
}

#[test]
fn clips_walk_and_wave_loop_with_linear_keys() {
    let clips = demo_clips();
    assert_eq!(clips.len(), 2);
    let walk = clip(&clips, "Walk");
    let wave = clip(&clips, "Wave");
    assert_eq!(walk.duration, 1.0);
    assert_eq!(wave.duration, 2.0);
    for c in [walk, wave] {
        assert_eq!(c.interpolations(), [Interpolation::Linear]);
        for t in &c.rotations {
            assert_eq!(t.times.len(), t.values.len());
            assert!(t.times.windows(2).all(|w| w[1] > w[0]));
            assert_eq!(t.times[0], 0.0);
            assert_eq!(*t.times.last().unwrap(), c.duration);
            let (a, b) = (t.values[0], *t.values.last().unwrap());
            assert!(
                a.dot(b).abs() > 1.0 - 1e-6,
                "{} track of joint {} does not loop",
                c.name,
                t.joint.0
            );
            assert!(t.values.iter().all(|q| q.is_normalized()));
        }
        for t in &c.translations {
            assert!((t.values[0] - *t.values.last().unwrap()).length() < 1e-6);
        }
    }
    let animated = |c: &Clip, n: &str| {
        let j = NAMES.iter().position(|x| *x == n).unwrap() as u32;
        c.rotations.iter().any(|t| t.joint.0 == j)
    };
    for n in [
        "LeftUpLeg",
        "RightLeg",
        "LeftForeArm",
        "RightUpperArm",
        "Spine",
    ] {
        assert!(animated(walk, n), "Walk moves {n}");
    }
    for n in ["RightUpperArm", "RightForeArm", "RightHand"] {
        assert!(animated(wave, n), "Wave moves {n}");
    }
    assert!(!animated(wave, "LeftUpLeg"));
}

/// Swing angle of `q` for a bone along `axis`, and its twist about `axis`, radians.
fn swing_twist(q: Quat, axis: Vec3) -> (f32, f32) {
    let swing = axis.angle_between(q * axis);
    let v = Vec3::new(q.x, q.y, q.z);
    let p = axis * v.dot(axis);
    let twist = Quat::from_xyzw(p.x, p.y, p.z, q.w).normalize();
    let (tw_axis, angle) = twist.to_axis_angle();
    let signed = if tw_axis.dot(axis) < 0.0 {
        -angle
    } else {
        angle
    };
    let signed =
        (signed + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    (swing, signed)
}

#[test]
fn clips_stay_inside_the_rig_limits() {
    let asset = demo_character();
    let rig = RigFile::parse(DEMO_RIG, Path::new("assets/demo.rig.toml")).unwrap();
    let kinds = rig.resolve(&asset.skeleton).unwrap();
    assert_eq!(rig.resolve_chains(&asset.skeleton).unwrap().len(), 5);
    let eps = 1e-4;
    let mut checked = 0;
    for c in &asset.clips {
        for track in &c.rotations {
            let j = track.joint.get();
            for q in &track.values {
                match kinds[j] {
                    JointKind::Hinge { axis, min, max } => {
                        let (a, angle) = q.to_axis_angle();
                        let angle = if a.dot(axis) < 0.0 { -angle } else { angle };
                        assert!(
                            angle.abs() < eps || a.cross(axis).length() < eps,
                            "{} off-axis",
                            NAMES[j]
                        );
                        assert!(
                            angle >= min - eps && angle <= max + eps,
                            "{} {angle} outside [{min}, {max}]",
                            NAMES[j]
                        );
                    }
                    JointKind::Ball {
                        swing,
                        twist_min,
                        twist_max,
                    } => {
                        // The bone runs to the first child (or on from the parent, at a tip).
                        let at = |i: usize| Vec3::from_array(DEMO_JOINTS[i].position);
                        let bone = match DEMO_JOINTS.iter().position(|d| d.parent == Some(j)) {
                            Some(child) => at(child) - at(j),
                            None => at(j) - at(DEMO_JOINTS[j].parent.unwrap()),
                        }
                        .normalize();
                        let (s, t) = swing_twist(*q, bone);
                        assert!(s <= swing + eps, "{} swing {s} > {swing}", NAMES[j]);
                        assert!(
                            t >= twist_min - eps && t <= twist_max + eps,
                            "{} twist {t}",
                            NAMES[j]
                        );
                    }
                    JointKind::Universal { axes, limits } => {
                        // The demo turns universal joints about one axis at a time.
                        let (a, angle) = q.to_axis_angle();
                        let k =
                            (0..2).find(|&k| a.cross(axes[k]).length() < eps || angle.abs() < eps);
                        let k = k.unwrap_or_else(|| panic!("{} turns about {a}", NAMES[j]));
                        let angle = if a.dot(axes[k]) < 0.0 { -angle } else { angle };
                        assert!(angle >= limits[k][0] - eps && angle <= limits[k][1] + eps);
                    }
                    JointKind::Free => {}
                    k => panic!("{} has kind {k:?}", NAMES[j]),
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 300, "{checked}");
}

/// The pose of a clip at key `k` (all demo tracks share their key times).
fn pose_at_key(asset: &Asset, clip: &Clip, k: usize) -> Vec<Transform> {
    let mut pose = asset.skeleton.rest_pose().to_vec();
    for t in &clip.rotations {
        pose[t.joint.get()].rotation = t.values[k];
    }
    for t in &clip.translations {
        pose[t.joint.get()].translation = t.values[k];
    }
    pose
}

/// Skins every vertex of the mesh for a pose; returns (positions, rigid positions), the
/// latter moving each vertex with its heaviest joint only.
fn skin_pose(asset: &Asset, pose: &[Transform]) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut model = vec![Mat4::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, pose, &mut model);
    let skin_def = &asset.skins[0];
    let mut matrices = vec![Mat4::IDENTITY; skin_def.joints.len()];
    joint_matrices(
        &model,
        &skin_def.joints,
        &skin_def.inverse_bind,
        &mut matrices,
    );
    let (mut out, mut rigid) = (Vec::new(), Vec::new());
    for prim in &asset.meshes[0].primitives {
        let inf = prim.influences.as_ref().unwrap();
        let mut o = vec![Vec3::ZERO; prim.positions.len()];
        skin(
            &matrices,
            inf,
            &prim.positions,
            None,
            None,
            &mut o,
            None,
            None,
        );
        out.extend(o);
        for (v, p) in prim.positions.iter().enumerate() {
            rigid.push(matrices[inf.joints[v * 4] as usize].transform_point3(*p));
        }
    }
    (out, rigid)
}

#[test]
fn walking_keeps_feet_near_the_ground_and_bends_smoothly() {
    let asset = demo_character();
    let walk = clip(&asset.clips, "Walk");
    let mut lowest = f32::INFINITY;
    let mut max_blend_shift = 0.0f32;
    for k in 0..walk.rotations[0].times.len() {
        let (p, rigid) = skin_pose(&asset, &pose_at_key(&asset, walk, k));
        let min_y = p.iter().map(|v| v.y).fold(f32::INFINITY, f32::min);
        lowest = lowest.min(min_y);
        // In the walk the lowest point (a shoe) stays within 6 cm of the floor.
        assert!(
            min_y > -0.06 && min_y < 0.06,
            "key {k}: lowest point at {min_y}"
        );
        let shift = p
            .iter()
            .zip(&rigid)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f32::max);
        max_blend_shift = max_blend_shift.max(shift);
    }
    // Blended vertices really move differently from rigid ones (visible deformation).
    assert!(max_blend_shift > 0.01, "{max_blend_shift}");
    assert!(lowest < 0.02);
}

#[test]
fn waving_raises_the_right_hand_above_the_head() {
    let asset = demo_character();
    let wave = clip(&asset.clips, "Wave");
    let hand = asset.skeleton.find("RightHand").unwrap().get();
    let head = asset.skeleton.find("Head").unwrap().get();
    let mut model = vec![Mat4::IDENTITY; asset.skeleton.len()];
    let mut xs = Vec::new();
    for k in 0..wave.rotations[0].times.len() {
        local_to_model(&asset.skeleton, &pose_at_key(&asset, wave, k), &mut model);
        let h = model[hand].w_axis;
        assert!(h.y > model[head].w_axis.y, "key {k}: hand at {h}");
        assert!(
            h.x < -0.2,
            "the right hand is on the character's right (−X)"
        );
        xs.push(h.x);
    }
    let span = xs.iter().fold(f32::NEG_INFINITY, |a, b| a.max(*b))
        - xs.iter().fold(f32::INFINITY, |a, b| a.min(*b));
    assert!(span > 0.1, "the hand waves side to side: {span}");
}

#[test]
fn the_embedded_glb_imports_with_the_same_rig() {
    let asset = import_slice(
        DEMO_GLB,
        None,
        Path::new("demo.glb"),
        &ImportOptions::default(),
    )
    .unwrap();
    let names: Vec<&str> = asset.skeleton.names().iter().map(String::as_str).collect();
    assert_eq!(&names[..19], NAMES);
    assert_eq!(asset.clips.len(), 2);
    assert_eq!(asset.clips[0].name, "Walk");
    assert_eq!(asset.clips[1].name, "Wave");
    assert_eq!(asset.skins[0].joints.len(), 19);
    let made = demo_character();
    assert_eq!(
        asset.meshes[0].primitives.len(),
        made.meshes[0].primitives.len()
    );
    for (a, b) in asset.meshes[0]
        .primitives
        .iter()
        .zip(&made.meshes[0].primitives)
    {
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.influences, b.influences);
    }
    let kinds = RigFile::parse(DEMO_RIG, Path::new("demo.rig.toml"))
        .unwrap()
        .resolve(&asset.skeleton)
        .unwrap();
    assert_eq!(
        kinds[asset.skeleton.find("LeftLeg").unwrap().get()].name(),
        "hinge"
    );
    assert_eq!(
        kinds[asset.skeleton.find("LeftUpperArm").unwrap().get()].name(),
        "ball"
    );
    assert_eq!(
        kinds[asset.skeleton.find("Hips").unwrap().get()],
        JointKind::Free
    );
}
