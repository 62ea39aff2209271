//! Models from DH chains: the skeleton, the boxes, the skinning at a pose against the
//! chain's forward kinematics, errors, the sweep clip, and a round trip through GLB.

use glam::{Mat4, Vec3};
use puppetry_assets::{DhModelError, dh_base_transform, dh_model, dh_sweep_clip};
use puppetry_gltf::{Asset, ImportOptions, export_glb, import_slice};
use puppetry_rig::skinning::{joint_matrices, skin};
use puppetry_rig::{DhChain, DhJoint, DhRow, JointKind, RigFile, Transform, local_to_model};
use std::f32::consts::{FRAC_PI_2, PI};
use std::path::Path;

fn row(name: &str, joint: DhJoint, theta: f32, d: f32, a: f32, alpha: f32) -> DhRow {
    DhRow {
        name: name.to_owned(),
        joint,
        theta,
        d,
        a,
        alpha,
        limits: None,
    }
}

fn planar() -> DhChain {
    DhChain {
        rows: vec![
            row("shoulder", DhJoint::Revolute, 0.0, 0.0, 0.7, 0.0),
            row("elbow", DhJoint::Revolute, 0.0, 0.0, 0.45, 0.0),
        ],
    }
}

/// A spatial arm with a prismatic joint in the middle.
fn spatial() -> DhChain {
    let mut lift = row("lift", DhJoint::Prismatic, 0.3, 0.2, 0.25, -FRAC_PI_2);
    lift.limits = Some([0.0, 0.3]);
    let mut wrist = row("wrist", DhJoint::Revolute, 0.0, 0.1, 0.2, 0.0);
    wrist.limits = Some([-1.0, 1.0]);
    DhChain {
        rows: vec![
            row("base_yaw", DhJoint::Revolute, 0.0, 0.5, 0.0, FRAC_PI_2),
            lift,
            row("elbow", DhJoint::Revolute, 0.0, 0.0, 0.4, 0.0),
            wrist,
        ],
    }
}

#[test]
fn planar_arm_model_has_the_chain_skeleton_and_rigid_boxes() {
    let asset = dh_model(&planar()).unwrap();
    let names: Vec<&str> = asset.skeleton.names().iter().map(String::as_str).collect();
    assert_eq!(names, ["base", "shoulder", "elbow", "effector", "links"]);
    assert_eq!(asset.skins[0].joints.len(), 4);
    assert_eq!(asset.materials.len(), 1);
    let prim = &asset.meshes[0].primitives[0];
    let inf = prim.influences.as_ref().unwrap();
    assert_eq!(inf.max_used(), 1, "rigid: one joint per vertex");
    // The shoulder's link box runs along +X from the shoulder to the elbow (0.7 m).
    let w = 0.04 * (0.7 + 0.45);
    let mut max_x = f32::NEG_INFINITY;
    // Back in the chain's own frame (the model stands the base up).
    let to_dh = dh_base_transform(&planar()).inverse();
    for (v, p) in prim.positions.iter().enumerate() {
        let p = &to_dh.transform_point3(*p);
        if inf.joints[v * 4] == 1 {
            assert!(p.x >= -1.6 * w - 1e-5 && p.x <= 0.7 + w + 1e-5, "{p}");
            assert!(
                p.y.abs() <= 1.6 * w + 1e-5 && p.z.abs() <= 1.5 * w + 1e-5,
                "{p}"
            );
            max_x = max_x.max(p.x);
        }
    }
    assert!(
        (max_x - 0.7).abs() < 1e-6,
        "link ends at the elbow: {max_x}"
    );
}

/// The joint-local pose of the model for joint variables `q`, through the chain's kinds.
fn pose(asset: &Asset, chain: &DhChain, q: &[f32]) -> Vec<Transform> {
    let kinds = chain.joint_kinds();
    asset
        .skeleton
        .rest_pose()
        .iter()
        .enumerate()
        .map(
            |(j, rest)| match j.checked_sub(1).filter(|&i| i < chain.len()) {
                Some(i) => kinds[i].local_at(rest, &[q[i]]),
                None => *rest,
            },
        )
        .collect()
}

#[test]
fn skinned_effector_block_follows_the_dh_end_effector() {
    let chain = spatial();
    let asset = dh_model(&chain).unwrap();
    let effector = asset.skeleton.find("effector").unwrap();
    let prim = &asset.meshes[0].primitives[0];
    let inf = prim.influences.as_ref().unwrap();
    let on_effector: Vec<usize> = (0..prim.positions.len())
        .filter(|&v| inf.joints[v * 4] as usize == effector.get())
        .collect();
    assert!(!on_effector.is_empty());
    let mut model = vec![Mat4::IDENTITY; asset.skeleton.len()];
    let mut matrices = vec![Mat4::IDENTITY; asset.skins[0].joints.len()];
    let mut out = vec![Vec3::ZERO; prim.positions.len()];
    for q in [
        [0.0, 0.0, 0.0, 0.0],
        [0.7, 0.1, -1.2, 0.5],
        [-2.5, 0.3, 2.0, -1.0],
        [PI, 0.05, 0.3, 0.9],
    ] {
        local_to_model(&asset.skeleton, &pose(&asset, &chain, &q), &mut model);
        joint_matrices(
            &model,
            &asset.skins[0].joints,
            &asset.skins[0].inverse_bind,
            &mut matrices,
        );
        skin(
            &matrices,
            inf,
            &prim.positions,
            None,
            None,
            &mut out,
            None,
            None,
        );
        let centre = on_effector.iter().map(|&v| out[v]).sum::<Vec3>() / on_effector.len() as f32;
        let want = dh_base_transform(&chain)
            .transform_point3(chain.forward(&q)[chain.len()].w_axis.truncate());
        assert!(
            (centre - want).length() < 1e-5,
            "q = {q:?}: {centre} vs {want}"
        );
    }
}

#[test]
fn bad_chains_are_errors() {
    assert_eq!(
        dh_model(&DhChain::default()).unwrap_err(),
        DhModelError::Empty
    );
    let mut chain = planar();
    chain.rows[1].a = f32::NAN;
    assert_eq!(
        dh_model(&chain).unwrap_err(),
        DhModelError::NotFinite { row: 1, field: "a" }
    );
    assert_eq!(
        dh_model(&chain).unwrap_err().to_string(),
        "DH row 2 has a non-finite `a`"
    );
    let mut chain = planar();
    chain.rows[0].limits = Some([0.0, f32::INFINITY]);
    assert!(matches!(
        dh_model(&chain),
        Err(DhModelError::NotFinite {
            row: 0,
            field: "limits"
        })
    ));
}

#[test]
fn sweep_moves_each_joint_about_its_axis_within_its_limits() {
    let chain = spatial();
    let clip = dh_sweep_clip(&chain);
    let (skeleton, kinds) = chain.to_skeleton().unwrap();
    assert_eq!(clip.name, "Sweep");
    assert_eq!(clip.duration, 4.0);
    assert_eq!(clip.rotations.len(), 3);
    assert_eq!(clip.translations.len(), 1);
    for t in &clip.rotations {
        let j = t.joint.get();
        let rest = skeleton.rest_pose()[j].rotation;
        let JointKind::Hinge { min, max, .. } = kinds[j] else {
            panic!("joint {j} is {:?}", kinds[j]);
        };
        let (lo, hi) = if chain.rows[j - 1].limits.is_some() {
            (min, max)
        } else {
            (-PI / 4.0, PI / 4.0)
        };
        let mut seen = (f32::INFINITY, f32::NEG_INFINITY);
        for q in &t.values {
            let delta = rest.inverse() * *q;
            let (axis, angle) = delta.to_axis_angle();
            let angle = if axis.z < 0.0 { -angle } else { angle };
            assert!(
                angle.abs() < 1e-4 || axis.cross(Vec3::Z).length() < 1e-3,
                "{axis}"
            );
            assert!(
                angle >= lo - 1e-4 && angle <= hi + 1e-4,
                "{angle} outside [{lo}, {hi}]"
            );
            seen = (seen.0.min(angle), seen.1.max(angle));
        }
        assert!(
            seen.1 - seen.0 > 0.8 * (hi - lo),
            "joint {j} sweeps its range: {seen:?}"
        );
    }
    let slide = &clip.translations[0];
    let j = slide.joint.get();
    let rest = skeleton.rest_pose()[j];
    let axis = rest.rotation * Vec3::Z;
    for p in &slide.values {
        let d = *p - rest.translation;
        assert!(d.cross(axis).length() < 1e-5, "slides along its z");
        let s = d.dot(axis);
        assert!((-1e-5..=0.3 + 1e-5).contains(&s), "{s}");
    }
}

#[test]
fn rig_file_to_glb_and_back() {
    let text = r#"
[[dh]]
name = "yaw"
joint = "revolute"
d = 0.4
alpha_deg = 90
limits_deg = [-170, 170]

[[dh]]
name = "pitch"
joint = "revolute"
a = 0.5

[[dh]]
name = "slide"
joint = "prismatic"
range = [0.0, 0.2]
"#;
    let rig = RigFile::parse(text, Path::new("robot.rig.toml")).unwrap();
    let chain = rig.dh_chain().unwrap();
    let asset = dh_model(chain).unwrap();
    let glb = export_glb(&asset, &asset.clips).unwrap();
    let back = import_slice(
        &glb,
        None,
        Path::new("robot.glb"),
        &ImportOptions::default(),
    )
    .unwrap();
    let names: Vec<&str> = back.skeleton.names().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        ["base", "yaw", "pitch", "slide", "effector", "links"]
    );
    assert_eq!(back.clips.len(), 1);
    assert_eq!(back.clips[0].name, "Sweep");
    // Rest pose survives: the effector sits at the chain's frame 3.
    let mut model = vec![Mat4::IDENTITY; back.skeleton.len()];
    local_to_model(&back.skeleton, back.skeleton.rest_pose(), &mut model);
    let want = dh_base_transform(chain) * chain.forward(&[0.0; 3])[3];
    assert!(model[4].abs_diff_eq(want, 1e-5), "{} vs {want}", model[4]);
    // The same rig file gives the imported joints their DH kinds.
    let kinds = rig.resolve(&back.skeleton).unwrap();
    assert!(matches!(kinds[1], JointKind::Hinge { axis, .. } if axis == Vec3::Z));
    assert!(matches!(kinds[3], JointKind::Prismatic { max, .. } if max == 0.2));
    assert_eq!(kinds[0], JointKind::Free, "base is not a row");
}
