//! Models from DH chains: the skeleton, the boxes, the skinning at a pose against the
//! chain's forward kinematics, errors, the sweep clip, and a round trip through GLB.

use glam::{Mat4, Vec3};
use puppetry_assets::{DhModelError, dh_base_transform, dh_model, dh_sweep_clip};
use puppetry_gltf::{Asset, ImportOptions, export_glb, import_slice};
use puppetry_rig::dh::{MAX_DH_LENGTH, MAX_DH_ROWS};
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

// ---- size limits (issue 18) ----------------------------------------------------------

/// Most rings of vertices per box (`MAX_BOX_RINGS` in `dh_model.rs`, private).
const MAX_BOX_RINGS: usize = 40;

/// The largest chain a rig file may give: [`MAX_DH_ROWS`] rows, every length at
/// ±[`MAX_DH_LENGTH`], revolute and prismatic rows (with and without limits) mixed.
fn largest_chain() -> DhChain {
    let l = MAX_DH_LENGTH;
    DhChain {
        rows: (0..MAX_DH_ROWS)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                let joint = if i % 3 == 0 {
                    DhJoint::Prismatic
                } else {
                    DhJoint::Revolute
                };
                let mut r = row(
                    &format!("j{i}"),
                    joint,
                    0.3 * i as f32,
                    sign * l,
                    -sign * l,
                    FRAC_PI_2,
                );
                if i % 5 == 0 {
                    r.limits = Some(match joint {
                        DhJoint::Prismatic => [-l, l],
                        DhJoint::Revolute => [-2.0 * PI, 2.0 * PI],
                    });
                }
                r
            })
            .collect(),
    }
}

/// Bytes the model's mesh takes (positions, normals, joints and weights as stored, and
/// indices), the vertex count, and the GLB size.
fn model_size(chain: &DhChain) -> (usize, usize, usize) {
    let asset = dh_model(chain).unwrap();
    let mut bytes = 0;
    let mut vertices = 0;
    for prim in &asset.meshes[0].primitives {
        vertices += prim.positions.len();
        let inf = prim.influences.as_ref().unwrap();
        bytes += prim.positions.len() * 12
            + prim.normals.as_ref().map_or(0, Vec::len) * 12
            + inf.joints.len() * 2
            + inf.weights.len() * 4
            + prim.indices.as_ref().map_or(0, Vec::len) * 4;
    }
    let glb = export_glb(&asset, &asset.clips).unwrap().len();
    (vertices, bytes, glb)
}

#[test]
fn the_largest_allowed_chain_builds_a_small_model() {
    let chain = largest_chain();
    let (vertices, bytes, glb) = model_size(&chain);
    // A box per link part: the pedestal, three per row, the effector block; each at most
    // MAX_BOX_RINGS + 1 rings of 8 vertices and two caps of 9.
    let boxes = 3 * MAX_DH_ROWS + 2;
    let per_box = 8 * (MAX_BOX_RINGS + 1) + 18;

    assert!(vertices <= boxes * per_box, "{vertices} vertices");
    assert!(bytes < 24 << 20, "{bytes} bytes of mesh");
    assert!(glb < 32 << 20, "{glb} bytes of GLB");
    let asset = dh_model(&chain).unwrap();
    let prim = &asset.meshes[0].primitives[0];
    assert!(prim.positions.iter().all(|p| p.is_finite()));
}

#[test]
fn mesh_resolution_does_not_grow_with_link_length() {
    let with_length = |a: f32| {
        let mut chain = planar();
        chain.rows[0].a = a;
        model_size(&chain).0
    };
    // Up to MAX_BOX_RINGS · 5 cm a box has a ring every 5 cm; beyond, the count is fixed.
    // (From 100 m on, every box of this chain is longer than that, the joint blocks
    // included: they are 12 % of the reach.)
    let short = with_length(0.7);
    let long = with_length(100.0);
    assert!(long > short);
    assert_eq!(
        long,
        with_length(MAX_DH_LENGTH),
        "1 km link, same vertex count"
    );
    // Sparser rings, the same box: the shoulder's link still ends at the elbow, 1 km out.
    let mut chain = planar();
    chain.rows[0].a = MAX_DH_LENGTH;
    let asset = dh_model(&chain).unwrap();
    let prim = &asset.meshes[0].primitives[0];
    let inf = prim.influences.as_ref().unwrap();
    let to_dh = dh_base_transform(&chain).inverse();
    let max_x = (0..prim.positions.len())
        .filter(|&v| inf.joints[v * 4] == 1)
        .map(|v| to_dh.transform_point3(prim.positions[v]).x)
        .fold(f32::NEG_INFINITY, f32::max);
    assert!((max_x - MAX_DH_LENGTH).abs() < 0.01, "{max_x}");
}

#[test]
fn hostile_chains_are_errors() {
    // The issue's case: two rows of a = 3e38 (finite in f32).
    let mut chain = planar();
    chain.rows[0].a = 3e38;
    chain.rows[1].a = 3e38;
    assert_eq!(
        dh_model(&chain).unwrap_err(),
        DhModelError::TooLong {
            row: 0,
            field: "a",
            value: 3e38,
            max: MAX_DH_LENGTH
        }
    );
    let mut chain = planar();
    chain.rows[1].d = -1001.0;
    assert_eq!(
        dh_model(&chain).unwrap_err().to_string(),
        "DH row 2 has `d` = -1001 m, beyond ±1000 m"
    );
    let mut chain = spatial();
    chain.rows[1].limits = Some([0.0, 1e30]);
    assert!(matches!(
        dh_model(&chain),
        Err(DhModelError::TooLong {
            row: 1,
            field: "limits",
            ..
        })
    ));
    // The issue's other case: 10,000 rows.
    let mut chain = largest_chain();
    chain.rows.extend(
        planar()
            .rows
            .iter()
            .cycle()
            .take(10_000 - MAX_DH_ROWS)
            .enumerate()
            .map(|(i, r)| DhRow {
                name: format!("extra{i}"),
                ..r.clone()
            }),
    );
    assert_eq!(
        dh_model(&chain).unwrap_err(),
        DhModelError::TooManyRows {
            rows: 10_000,
            max: MAX_DH_ROWS
        }
    );
    // And through a rig file, refused before a chain exists.
    let e = RigFile::parse(
        "[[dh]]\njoint = \"revolute\"\na = 3e38\n[[dh]]\njoint = \"revolute\"\na = 3e38\n",
        Path::new("huge.rig.toml"),
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with("huge.rig.toml:3:5: `a` = "),
        "{e}"
    );
}

/// The child half of [`largest_chain_under_a_memory_cap`]: run there with `--ignored`.
#[test]
#[ignore = "run by largest_chain_under_a_memory_cap in a child process with a memory cap"]
fn largest_chain_in_a_child() {
    let (vertices, ..) = model_size(&largest_chain());
    assert!(vertices > 0);
    let mut chain = planar();
    chain.rows[0].a = 3e38;
    assert!(dh_model(&chain).is_err());
}

/// Builds and exports the largest allowed model in a child process limited to 1 GiB of
/// address space, so a regression fails with an allocation error instead of swapping.
#[cfg(unix)]
#[test]
fn largest_chain_under_a_memory_cap() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(&exe)
        .args([
            "--exact",
            "largest_chain_in_a_child",
            "--ignored",
            "--test-threads=1",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "child: {}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}
