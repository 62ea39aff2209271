//! Dual-quaternion skinning against closed forms: the twisted cylinder (the candy-wrapper
//! case), antipodal quaternions, the scale/shear split, and agreement with linear blending
//! where a vertex has one influence.

use puppetry_rig::glam::{Mat3, Mat4, Quat, Vec3, Vec4};
use puppetry_rig::skinning::{
    Influences, JointDq, joint_dual_quaternions, skin, skin_dual_quaternion,
    skin_dual_quaternion_fixed,
};
use std::f32::consts::{FRAC_PI_2, PI, TAU};

macro_rules! assert_close {
    ($a:expr, $b:expr, $tol:expr, $($what:tt)+) => {{
        let (a, b, tol) = ($a, $b, $tol);
        let diff = (a - b).abs().max_element();
        assert!(diff <= tol, "{}: {a} vs {b} (diff {diff} > {tol})", format!($($what)+));
    }};
}

/// A cylinder along +Y from y = 0 to y = 2, radius `RADIUS`, `RINGS` rings of `SIDES`
/// vertices: rings below y = 1 follow joint 0, above it joint 1, and the ring at y = 1
/// is weighted 0.5 / 0.5. Returns positions, normals (radial) and influences.
const RADIUS: f32 = 0.5;
const SIDES: usize = 16;
const RINGS: usize = 5; // y = 0, 0.5, 1, 1.5, 2
const MID_RING: usize = 2;

fn cylinder() -> (Vec<Vec3>, Vec<Vec3>, Influences) {
    let (mut p, mut n) = (Vec::new(), Vec::new());
    let mut inf = Influences {
        per_vertex: 4,
        ..Influences::default()
    };
    for ring in 0..RINGS {
        let y = ring as f32 * 0.5;
        let w1 = match ring.cmp(&MID_RING) {
            std::cmp::Ordering::Less => 0.0,
            std::cmp::Ordering::Equal => 0.5,
            std::cmp::Ordering::Greater => 1.0,
        };
        for side in 0..SIDES {
            let a = TAU * side as f32 / SIDES as f32;
            let radial = Vec3::new(a.cos(), 0.0, a.sin());
            p.push(radial * RADIUS + Vec3::Y * y);
            n.push(radial);
            // Unused slots point at joint 0 with weight 0.
            inf.joints.extend([0, 1, 0, 0]);
            inf.weights.extend([1.0 - w1, w1, 0.0, 0.0]);
        }
    }
    (p, n, inf)
}

/// Joint 1 of the cylinder at y = 1, rotated `theta` about +Y: its skinning matrix is
/// `T(0,1,0) · R_y(θ) · T(0,-1,0)`; joint 0 stays put.
fn twist(theta: f32) -> [Mat4; 2] {
    let j1 = Mat4::from_translation(Vec3::Y)
        * Mat4::from_rotation_y(theta)
        * Mat4::from_translation(-Vec3::Y);
    [Mat4::IDENTITY, j1]
}

fn dqs(matrices: &[Mat4]) -> Vec<JointDq> {
    let mut out = vec![JointDq::IDENTITY; matrices.len()];
    joint_dual_quaternions(matrices, &mut out);
    out
}

fn linear(m: &[Mat4], inf: &Influences, p: &[Vec3], n: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut op, mut on) = (vec![Vec3::NAN; p.len()], vec![Vec3::NAN; p.len()]);
    skin(m, inf, p, Some(n), None, &mut op, Some(&mut on), None);
    (op, on)
}

fn dual(m: &[Mat4], inf: &Influences, p: &[Vec3], n: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut op, mut on) = (vec![Vec3::NAN; p.len()], vec![Vec3::NAN; p.len()]);
    skin_dual_quaternion(&dqs(m), inf, p, Some(n), None, &mut op, Some(&mut on), None);
    (op, on)
}

/// Distance from the cylinder's axis (the Y axis).
fn radius(p: Vec3) -> f32 {
    Vec3::new(p.x, 0.0, p.z).length()
}

#[test]
fn twisted_cylinder_linear_collapses_to_r_cos_half_theta_dual_quaternions_keep_r() {
    let (p, n, inf) = cylinder();
    for deg in [10.0f32, 45.0, 90.0, 120.0, 150.0, 170.0, 180.0] {
        let theta = deg.to_radians();
        let m = twist(theta);
        let (lp, _) = linear(&m, &inf, &p, &n);
        let (dp, dn) = dual(&m, &inf, &p, &n);
        for v in MID_RING * SIDES..(MID_RING + 1) * SIDES {
            let want = RADIUS * (theta / 2.0).cos().abs();
            let r = radius(lp[v]);
            assert!(
                (r - want).abs() <= 1e-5,
                "{deg}°: linear mid radius {r}, want {want}"
            );
            let r = radius(dp[v]);
            assert!(
                (r - RADIUS).abs() <= 1e-5,
                "{deg}°: dq mid radius {r}, want {RADIUS}"
            );
            // The mid ring turns by θ/2 and stays at y = 1; its normals turn with it. (At
            // 180° either way round is the short way: the joint's quaternion has w = 0.)
            if deg == 180.0 {
                continue;
            }
            let half = Quat::from_rotation_y(theta / 2.0);
            assert_close!(
                dp[v],
                half * (p[v] - Vec3::Y) + Vec3::Y,
                1e-5,
                "{deg}° vertex {v}"
            );
            assert_close!(dn[v], half * n[v], 1e-5, "{deg}° normal {v}");
        }
        // Rings on one joint: exactly that joint's motion, as with linear blending.
        for v in (0..RINGS * SIDES).filter(|v| v / SIDES != MID_RING) {
            assert_close!(dp[v], lp[v], 1e-5, "{deg}° single-influence vertex {v}");
        }
    }
}

#[test]
fn at_180_degrees_linear_blending_collapses_the_mid_ring_onto_the_axis() {
    let (p, n, inf) = cylinder();
    let (lp, _) = linear(&twist(PI), &inf, &p, &n);
    let (dp, _) = dual(&twist(PI), &inf, &p, &n);
    for v in MID_RING * SIDES..(MID_RING + 1) * SIDES {
        assert!(radius(lp[v]) <= 1e-6, "linear radius {}", radius(lp[v]));
        assert!((radius(dp[v]) - RADIUS).abs() <= 1e-5);
    }
}

/// Matrices with rotation, translation, uniform and non-uniform scale, shear and a
/// mirror: a vertex with one influence moves exactly as with linear blending.
fn awkward_matrices() -> Vec<Mat4> {
    let shear = Mat4::from_cols(
        Vec4::new(1.0, 0.3, 0.0, 0.0),
        Vec4::new(0.0, 1.0, -0.2, 0.0),
        Vec4::new(0.1, 0.0, 1.0, 0.0),
        Vec4::W,
    );
    vec![
        Mat4::IDENTITY,
        Mat4::from_rotation_translation(
            Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 2.5),
            Vec3::new(0.5, -1.0, 2.0),
        ),
        Mat4::from_scale_rotation_translation(
            Vec3::splat(2.5),
            Quat::from_rotation_x(-1.0),
            Vec3::new(0.0, 3.0, 0.0),
        ),
        Mat4::from_scale_rotation_translation(
            Vec3::new(0.5, 1.5, 3.0),
            Quat::from_rotation_z(3.0),
            Vec3::new(-2.0, 0.0, 1.0),
        ),
        Mat4::from_rotation_y(0.7) * shear * Mat4::from_translation(Vec3::X),
        Mat4::from_scale_rotation_translation(
            Vec3::new(-1.0, 1.0, 1.0),
            Quat::from_rotation_y(1.2),
            Vec3::Z,
        ),
    ]
}

#[test]
fn single_influence_vertices_match_linear_blending_with_scale_shear_and_mirrors() {
    let m = awkward_matrices();
    let mut p = Vec::new();
    let mut n = Vec::new();
    let mut inf = Influences {
        per_vertex: 4,
        ..Influences::default()
    };
    for j in 0..m.len() as u16 {
        for i in 0..8 {
            let a = i as f32 * 0.8;
            p.push(Vec3::new(a.cos(), a.sin() - 0.5, 0.3 * a - 1.0));
            n.push(Vec3::new(a.sin(), 0.5, a.cos()).normalize());
            // The one influence in a different slot each time.
            let mut joints = [0u16; 4];
            let mut weights = [0.0f32; 4];
            joints[i % 4] = j;
            weights[i % 4] = 1.0;
            inf.joints.extend(joints);
            inf.weights.extend(weights);
        }
    }
    let (lp, ln) = linear(&m, &inf, &p, &n);
    let (dp, dn) = dual(&m, &inf, &p, &n);
    for v in 0..p.len() {
        assert_close!(
            dp[v],
            lp[v],
            1e-5 * lp[v].abs().max_element().max(1.0),
            "vertex {v}"
        );
        assert_close!(dn[v], ln[v], 1e-5, "normal {v}");
    }
}

#[test]
fn the_split_is_a_rotation_times_the_scale_and_exact() {
    for (j, m) in awkward_matrices().iter().enumerate() {
        let dq = JointDq::from_matrix(m);
        assert!(
            (dq.real.length() - 1.0).abs() <= 1e-6,
            "joint {j}: |real| {}",
            dq.real.length()
        );
        let a = Mat3::from_quat(dq.real) * dq.scale;
        for (c, (got, want)) in [a.x_axis, a.y_axis, a.z_axis]
            .into_iter()
            .zip([m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate()))
            .enumerate()
        {
            assert_close!(
                got,
                want,
                1e-5 * want.abs().max_element().max(1.0),
                "joint {j} col {c}"
            );
        }
        assert_close!(
            dq.translation(),
            m.w_axis.truncate(),
            1e-5,
            "joint {j} translation"
        );
    }
    // Scale then rotation (glTF's TRS): the scale part is the joint's own scale.
    let q = Quat::from_rotation_z(0.9);
    let dq = JointDq::from_matrix(&Mat4::from_scale_rotation_translation(
        Vec3::new(0.5, 2.0, 3.0),
        q,
        Vec3::X,
    ));
    assert!(dq.real.dot(q).abs() >= 1.0 - 1e-6, "{} vs {q}", dq.real);
    let diag = Mat3::from_diagonal(Vec3::new(0.5, 2.0, 3.0));
    for (got, want) in [dq.scale.x_axis, dq.scale.y_axis, dq.scale.z_axis]
        .into_iter()
        .zip([diag.x_axis, diag.y_axis, diag.z_axis])
    {
        assert_close!(got, want, 1e-5, "scale of TRS");
    }
}

#[test]
fn scale_is_blended_linearly_before_the_rigid_part() {
    // Joint 1: scale s about the origin, then a rotation θ about +Y. Half of each:
    // p' = R_y(θ/2) · ((1 + s) / 2 · p).
    let (s, theta) = (3.0f32, 1.2f32);
    let m = [
        Mat4::IDENTITY,
        Mat4::from_rotation_y(theta) * Mat4::from_scale(Vec3::splat(s)),
    ];
    let inf = Influences {
        per_vertex: 2,
        joints: vec![0, 1, 0, 1],
        weights: vec![0.5, 0.5, 0.5, 0.5],
    };
    let p = [Vec3::new(1.0, 0.5, 0.0), Vec3::new(-0.3, 0.0, 2.0)];
    let n = [Vec3::X, Vec3::Z];
    let (dp, dn) = dual(&m, &inf, &p, &n);
    let half = Quat::from_rotation_y(theta / 2.0);
    for v in 0..2 {
        assert_close!(dp[v], half * (p[v] * (1.0 + s) / 2.0), 1e-5, "vertex {v}");
        assert_close!(dn[v], half * n[v], 1e-5, "normal {v}");
    }
}

#[test]
fn antipodal_quaternions_are_flipped_to_the_first_influences_hemisphere() {
    // The same motion twice, once with the negated (equivalent) dual quaternion: blended
    // without the flip the sum would be zero; with it the vertex moves by that motion.
    let m = Mat4::from_rotation_translation(Quat::from_rotation_x(1.0), Vec3::new(0.0, 1.0, 2.0));
    let a = JointDq::from_matrix(&m);
    let b = JointDq {
        real: -a.real,
        dual: -a.dual,
        scale: a.scale,
    };
    let inf = Influences {
        per_vertex: 2,
        joints: vec![0, 1],
        weights: vec![0.5, 0.5],
    };
    let p = [Vec3::new(1.0, 2.0, 3.0)];
    let mut out = [Vec3::NAN];
    skin_dual_quaternion(&[a, b], &inf, &p, None, None, &mut out, None, None);
    assert_close!(out[0], m.transform_point3(p[0]), 1e-5, "flipped blend");

    // 270° about +Y is -90°: the mid ring of the cylinder turns the short way, by -45°.
    let (p, n, inf) = cylinder();
    let (dp, _) = dual(&twist(3.0 * FRAC_PI_2), &inf, &p, &n);
    let half = Quat::from_rotation_y(-FRAC_PI_2 / 2.0);
    for v in MID_RING * SIDES..(MID_RING + 1) * SIDES {
        assert_close!(
            dp[v],
            half * (p[v] - Vec3::Y) + Vec3::Y,
            1e-5,
            "270° vertex {v}"
        );
    }
}

#[test]
fn weights_are_renormalised_and_unusable_vertices_keep_their_input() {
    let m = twist(1.0);
    let d = dqs(&m);
    let inf = Influences {
        per_vertex: 2,
        // halves; quarters (renormalised to halves); all zero; a joint outside the skin
        joints: vec![0, 1, 0, 1, 0, 1, 0, 7],
        weights: vec![0.5, 0.5, 0.25, 0.25, 0.0, 0.0, 0.5, 0.5],
    };
    let p = [Vec3::new(0.5, 1.0, 0.0); 4];
    let n = [Vec3::X; 4];
    let t = [Vec4::new(0.0, 0.0, 1.0, -1.0); 4];
    let (mut op, mut on, mut ot) = ([Vec3::NAN; 4], [Vec3::NAN; 4], [Vec4::NAN; 4]);
    skin_dual_quaternion(
        &d,
        &inf,
        &p,
        Some(&n),
        Some(&t),
        &mut op,
        Some(&mut on),
        Some(&mut ot),
    );
    assert_close!(op[1], op[0], 1e-6, "renormalised");
    assert_close!(
        ot[0].truncate(),
        Quat::from_rotation_y(0.5) * Vec3::Z,
        1e-5,
        "tangent"
    );
    assert_eq!(ot[0].w, -1.0);
    for v in [2, 3] {
        assert_eq!((op[v], on[v], ot[v]), (p[v], n[v], t[v]), "vertex {v} kept");
    }
}

#[test]
fn the_fixed_width_kernel_is_the_general_one() {
    let (p, n, inf) = cylinder();
    let m = twist(2.0);
    let d = dqs(&m);
    let joints: Vec<[u16; 4]> = inf
        .joints
        .chunks(4)
        .map(|c| c.try_into().unwrap())
        .collect();
    let weights: Vec<[f32; 4]> = inf
        .weights
        .chunks(4)
        .map(|c| c.try_into().unwrap())
        .collect();
    let tangents: Vec<Vec4> = n.iter().map(|n| n.cross(Vec3::Y).extend(1.0)).collect();
    let count = p.len();
    let (mut ap, mut an, mut at) = (
        vec![Vec3::NAN; count],
        vec![Vec3::NAN; count],
        vec![Vec4::NAN; count],
    );
    let (mut bp, mut bn, mut bt) = (ap.clone(), an.clone(), at.clone());
    skin_dual_quaternion(
        &d,
        &inf,
        &p,
        Some(&n),
        Some(&tangents),
        &mut ap,
        Some(&mut an),
        Some(&mut at),
    );
    skin_dual_quaternion_fixed::<4>(
        &d,
        &joints,
        &weights,
        &p,
        Some(&n),
        Some(&tangents),
        &mut bp,
        Some(&mut bn),
        Some(&mut bt),
    );
    assert_eq!((ap, an, at), (bp, bn, bt));
}

#[test]
fn a_singular_joint_matrix_keeps_a_finite_split() {
    // Zero scale on one axis: R = I, K = the matrix's 3×3 part, no NaN.
    let m =
        Mat4::from_scale_rotation_translation(Vec3::new(1.0, 0.0, 1.0), Quat::IDENTITY, Vec3::X);
    let dq = JointDq::from_matrix(&m);
    assert!(dq.is_finite());
    assert_eq!(dq.real, Quat::IDENTITY);
    assert_eq!(dq.scale, Mat3::from_mat4(m));
    let inf = Influences {
        per_vertex: 1,
        joints: vec![0],
        weights: vec![1.0],
    };
    let mut out = [Vec3::NAN];
    skin_dual_quaternion(&[dq], &inf, &[Vec3::ONE], None, None, &mut out, None, None);
    assert_close!(out[0], Vec3::new(2.0, 0.0, 1.0), 1e-6, "flattened");
}
