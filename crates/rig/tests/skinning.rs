//! CPU reference skinning against hand-computed results.

use puppetry_rig::glam::{Mat4, Quat, Vec3, Vec4};
use puppetry_rig::skinning::{Influences, joint_matrices, skin, skin_positions_fixed};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform, local_to_model};
use std::f32::consts::FRAC_PI_2;

fn near(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

macro_rules! assert_near {
    ($a:expr, $b:expr) => {
        assert_near!($a, $b, 1e-6)
    };
    ($a:expr, $b:expr, $tol:expr) => {{
        let (a, b) = ($a, $b);
        assert!(near(a, b, $tol), "{a} vs {b} (diff {})", a - b);
    }};
}

/// Skins positions and normals with every argument given.
fn skin_all(
    matrices: &[Mat4],
    influences: &Influences,
    positions: &[Vec3],
    normals: &[Vec3],
) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut p = vec![Vec3::NAN; positions.len()];
    let mut n = vec![Vec3::NAN; positions.len()];
    skin(
        matrices,
        influences,
        positions,
        Some(normals),
        None,
        &mut p,
        Some(&mut n),
        None,
    );
    (p, n)
}

/// Two joints along +X: `root` at the origin, `tip` at x = 1. Bend `tip` 90° about +Z.
/// A vertex rigid to `tip` at x = 2 swings to (1, 1, 0); one at x = 1.5 with half of each
/// weight lands halfway between (1.5, 0, 0) and (1, 0.5, 0).
#[test]
fn two_joint_bend_moves_vertices_to_known_points() {
    let raw = RawSkeleton {
        joints: vec![
            RawJoint {
                name: "root".into(),
                parent: None,
                rest: Transform::IDENTITY,
            },
            RawJoint {
                name: "tip".into(),
                parent: Some(0),
                rest: Transform::from_translation(Vec3::X),
            },
        ],
    };
    let (skeleton, _) = Skeleton::build(&raw).unwrap();
    let mut rest_model = vec![Mat4::IDENTITY; 2];
    local_to_model(&skeleton, skeleton.rest_pose(), &mut rest_model);
    let inverse_bind: Vec<Mat4> = rest_model.iter().map(|m| m.inverse()).collect();

    let mut pose = skeleton.rest_pose().to_vec();
    pose[1].rotation = Quat::from_rotation_z(FRAC_PI_2);
    let mut model = vec![Mat4::IDENTITY; 2];
    local_to_model(&skeleton, &pose, &mut model);
    let mut matrices = vec![Mat4::IDENTITY; 2];
    joint_matrices(
        &model,
        &[JointIndex(0), JointIndex(1)],
        &inverse_bind,
        &mut matrices,
    );

    let positions = [
        Vec3::new(0.5, 0.0, 0.0),
        Vec3::new(1.5, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(2.0, 0.1, 0.0),
    ];
    let normals = [Vec3::Y, Vec3::Y, Vec3::Y, Vec3::X];
    let influences = Influences {
        per_vertex: 2,
        joints: vec![0, 1, 0, 1, 1, 0, 1, 0],
        weights: vec![1.0, 0.0, 0.5, 0.5, 1.0, 0.0, 1.0, 0.0],
    };
    let (p, n) = skin_all(&matrices, &influences, &positions, &normals);
    assert_near!(p[0], Vec3::new(0.5, 0.0, 0.0));
    assert_near!(p[1], Vec3::new(1.25, 0.25, 0.0));
    assert_near!(p[2], Vec3::new(1.0, 1.0, 0.0));
    assert_near!(p[3], Vec3::new(0.9, 1.0, 0.0));
    assert_near!(n[0], Vec3::Y);
    // Half of Y and half of -X (Y turned 90°), renormalised.
    assert_near!(n[1], Vec3::new(-1.0, 1.0, 0.0).normalize());
    assert_near!(n[2], Vec3::NEG_X);
    assert_near!(n[3], Vec3::Y);
}

/// Translation-only joint matrices make the blend easy to write out: the skinned point
/// is `p + Σ w_k t_k / Σ w_k`.
fn translations(offsets: &[Vec3]) -> Vec<Mat4> {
    offsets.iter().map(|&t| Mat4::from_translation(t)).collect()
}

#[test]
fn weights_that_do_not_sum_to_one_are_renormalised() {
    let matrices = translations(&[Vec3::X, Vec3::Y * 2.0]);
    let positions = [Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0)];
    let normals = [Vec3::Z; 4];
    let influences = Influences {
        per_vertex: 2,
        joints: vec![0, 1, 0, 1, 0, 1, 0, 1],
        // Sums 0.4, 8, 1 and 0.001.
        weights: vec![0.2, 0.2, 2.0, 6.0, 0.25, 0.75, 0.0005, 0.0005],
    };
    let (p, n) = skin_all(&matrices, &influences, &positions, &normals);
    assert_near!(p[0], Vec3::new(0.5, 1.0, 0.0));
    assert_near!(p[1], Vec3::new(0.25, 1.5, 0.0));
    assert_near!(p[2], p[1]);
    assert_near!(p[3], Vec3::new(1.5, 2.0, 1.0), 1e-5);
    for n in n {
        assert_near!(n, Vec3::Z);
    }
}

#[test]
fn eight_influences_all_count() {
    let offsets: Vec<Vec3> = (0..8)
        .map(|k| Vec3::new(k as f32, (k * k) as f32 * 0.1, -(k as f32) * 0.5))
        .collect();
    let matrices = translations(&offsets);
    let weights = [0.05, 0.1, 0.15, 0.2, 0.1, 0.15, 0.05, 0.2];
    // Two vertices: slots in order, and the same slots reversed.
    let influences = Influences {
        per_vertex: 8,
        joints: (0..8).chain((0..8).rev()).collect(),
        weights: weights
            .iter()
            .chain(weights.iter().rev())
            .copied()
            .collect(),
    };
    assert_eq!(influences.vertex_count(), 2);
    assert_eq!(influences.max_used(), 8);
    let base = Vec3::new(0.3, -0.2, 0.1);
    let want = base
        + offsets
            .iter()
            .zip(weights)
            .fold(Vec3::ZERO, |s, (t, w)| s + *t * w);
    // By hand: Σ w·k = 0.1 + 0.3 + 0.6 + 0.4 + 0.75 + 0.3 + 1.4 = 3.85.
    assert!((want.x - base.x - 3.85).abs() < 1e-5, "{want}");
    let (p, _) = skin_all(&matrices, &influences, &[base, base], &[Vec3::Y, Vec3::Y]);
    assert_near!(p[0], want, 1e-5);
    assert_near!(p[1], want, 1e-5);
    // Dropping the last influence changes the result, so the eighth slot is really read.
    let mut seven = influences.clone();
    seven.weights[7] = 0.0;
    let (p7, _) = skin_all(&matrices, &seven, &[base], &[Vec3::Y]);
    assert!(!near(p7[0], want, 1e-3), "slot 8 ignored: {}", p7[0]);
}

#[test]
fn normals_use_the_inverse_transpose_under_non_uniform_scale() {
    // Stretch x by 2 (and move): a 45° normal must lean towards y, not x.
    let m = Mat4::from_scale_rotation_translation(
        Vec3::new(2.0, 1.0, 1.0),
        Quat::IDENTITY,
        Vec3::new(0.0, 0.0, 3.0),
    );
    let influences = Influences {
        per_vertex: 4,
        joints: vec![0, 0, 0, 0],
        weights: vec![1.0, 0.0, 0.0, 0.0],
    };
    let positions = [Vec3::new(1.0, 1.0, 0.0)];
    let normals = [Vec3::new(1.0, 1.0, 0.0).normalize()];
    let tangents = [Vec4::new(1.0, -1.0, 0.0, -1.0)];
    let mut p = [Vec3::ZERO];
    let mut n = [Vec3::ZERO];
    let mut t = [Vec4::ZERO];
    skin(
        &[m],
        &influences,
        &positions,
        Some(&normals),
        Some(&tangents),
        &mut p,
        Some(&mut n),
        Some(&mut t),
    );
    assert_near!(p[0], Vec3::new(2.0, 1.0, 3.0));
    // (S⁻¹)ᵀ = diag(0.5, 1, 1): (0.5, 1, 0) normalised = (1, 2, 0)/√5.
    assert_near!(n[0], Vec3::new(1.0, 2.0, 0.0) / 5f32.sqrt());
    // The surface's tangent (1, -1, 0) on the stretched surface is (2, -1, 0); still
    // perpendicular to the normal.
    assert_near!(t[0].truncate(), Vec3::new(2.0, -1.0, 0.0) / 5f32.sqrt());
    assert_eq!(t[0].w, -1.0, "handedness kept");
    assert!(n[0].dot(t[0].truncate()).abs() < 1e-6);
    // Plain transform of the normal would have been wrong:
    assert!(!near(
        (m.transform_vector3(normals[0])).normalize(),
        n[0],
        1e-2
    ));
}

#[test]
fn unweighted_or_out_of_range_vertices_keep_their_input() {
    let matrices = translations(&[Vec3::X]);
    let influences = Influences {
        per_vertex: 2,
        joints: vec![0, 0, 5, 0],
        weights: vec![0.0, 0.0, 1.0, 0.0],
    };
    let positions = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.0, 0.5)];
    let normals = [Vec3::Y, Vec3::Z];
    let (p, n) = skin_all(&matrices, &influences, &positions, &normals);
    assert_eq!(p, positions);
    assert_eq!(n, normals);
}

#[test]
fn fixed_width_fast_path_matches_the_reference() {
    let offsets: Vec<Vec3> = (0..6)
        .map(|k| Vec3::new(0.1 * k as f32, -0.2, 0.05 * k as f32))
        .collect();
    let mut matrices = translations(&offsets);
    matrices[3] = Mat4::from_rotation_y(0.7) * matrices[3];
    let joints: Vec<[u16; 4]> = (0..50u16)
        .map(|v| [v % 6, (v + 1) % 6, (v + 3) % 6, (v + 5) % 6])
        .collect();
    let weights: Vec<[f32; 4]> = (0..50)
        .map(|v| {
            let a = 0.1 + 0.01 * v as f32;
            [a, 0.3, 0.6 - a, 0.1]
        })
        .collect();
    let positions: Vec<Vec3> = (0..50)
        .map(|v| Vec3::new(v as f32 * 0.1, 1.0, -0.5))
        .collect();
    let mut fast = vec![Vec3::ZERO; 50];
    skin_positions_fixed::<4>(&matrices, &joints, &weights, &positions, &mut fast);
    let influences = Influences {
        per_vertex: 4,
        joints: joints.iter().flatten().copied().collect(),
        weights: weights.iter().flatten().copied().collect(),
    };
    let mut reference = vec![Vec3::ZERO; 50];
    skin(
        &matrices,
        &influences,
        &positions,
        None,
        None,
        &mut reference,
        None,
        None,
    );
    for (a, b) in fast.iter().zip(&reference) {
        assert_near!(*a, *b, 1e-5);
    }
}
