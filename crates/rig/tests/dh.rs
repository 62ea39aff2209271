//! Denavit–Hartenberg chains against closed forms and hand-multiplied DH products, and the
//! chain's skeleton against the chain.

use puppetry_rig::glam::{Mat4, Vec3, Vec4};
use puppetry_rig::{DhChain, DhJoint, DhRow, JointKind, Transform, local_to_model};
use std::f32::consts::{FRAC_PI_2, PI};

fn row(joint: DhJoint, theta: f32, d: f32, a: f32, alpha: f32) -> DhRow {
    DhRow {
        name: String::new(),
        joint,
        theta,
        d,
        a,
        alpha,
        limits: None,
    }
}

fn chain(rows: Vec<DhRow>) -> DhChain {
    let rows = rows
        .into_iter()
        .enumerate()
        .map(|(i, mut r)| {
            r.name = format!("j{}", i + 1);
            r
        })
        .collect();
    DhChain { rows }
}

/// Row-major 3×4 (the bottom row is 0 0 0 1) as a glam matrix.
fn rows_to_mat(r: [[f32; 4]; 3]) -> Mat4 {
    Mat4::from_cols(
        Vec4::new(r[0][0], r[1][0], r[2][0], 0.0),
        Vec4::new(r[0][1], r[1][1], r[2][1], 0.0),
        Vec4::new(r[0][2], r[1][2], r[2][2], 0.0),
        Vec4::new(r[0][3], r[1][3], r[2][3], 1.0),
    )
}

fn assert_mat_near(got: Mat4, want: Mat4, tol: f32, what: &str) {
    let diff = (got - want)
        .to_cols_array()
        .iter()
        .fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(
        diff <= tol,
        "{what}: max |diff| {diff}\n got  {got}\n want {want}"
    );
}

fn grid(n: usize, lo: f32, hi: f32) -> impl Iterator<Item = f32> + Clone {
    (0..n).map(move |i| lo + (hi - lo) * i as f32 / (n - 1) as f32)
}

/// The lecture's two-link planar arm: E = (l1 cos θ1 + l2 cos(θ1+θ2), l1 sin θ1 + l2 sin(θ1+θ2)).
#[test]
fn two_link_planar_arm_matches_the_closed_form() {
    let (l1, l2) = (0.7f32, 0.45f32);
    let arm = chain(vec![
        row(DhJoint::Revolute, 0.0, 0.0, l1, 0.0),
        row(DhJoint::Revolute, 0.0, 0.0, l2, 0.0),
    ]);
    let mut count = 0;
    for t1 in grid(37, -PI, PI) {
        for t2 in grid(37, -PI, PI) {
            let frames = arm.forward(&[t1, t2]);
            assert_eq!(frames.len(), 3);
            assert_eq!(frames[0], Mat4::IDENTITY);
            let e = frames[2].w_axis.truncate();
            let want = Vec3::new(
                l1 * t1.cos() + l2 * (t1 + t2).cos(),
                l1 * t1.sin() + l2 * (t1 + t2).sin(),
                0.0,
            );
            assert!(
                (e - want).abs().max_element() < 1e-5,
                "θ = ({t1}, {t2}): {e} vs {want}"
            );
            let elbow = frames[1].w_axis.truncate();
            let want_elbow = Vec3::new(l1 * t1.cos(), l1 * t1.sin(), 0.0);
            assert!((elbow - want_elbow).abs().max_element() < 1e-5);
            // The effector's x axis points along the second link.
            let x = frames[2].x_axis.truncate();
            assert!((x - Vec3::new((t1 + t2).cos(), (t1 + t2).sin(), 0.0)).length() < 1e-5);
            assert_mat_near(arm.end_effector(&[t1, t2]), frames[2], 1e-6, "end_effector");
            count += 1;
        }
    }
    assert_eq!(count, 37 * 37);
}

/// One DH row's matrix, written out entry by entry.
#[test]
fn one_row_is_the_textbook_matrix() {
    for theta in grid(9, -PI, PI) {
        for alpha in grid(9, -PI, PI) {
            let (d, a) = (0.3, -0.2);
            let (st, ct) = theta.sin_cos();
            let (sa, ca) = alpha.sin_cos();
            let want = rows_to_mat([
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
            ]);
            let r = row(DhJoint::Revolute, theta, d, a, alpha);
            assert_mat_near(r.transform(0.0), want, 1e-6, "revolute, q = 0");
            let r = row(DhJoint::Revolute, theta - 0.25, d, a, alpha);
            assert_mat_near(r.transform(0.25), want, 1e-6, "revolute offset + q");
            let r = row(DhJoint::Prismatic, theta, d - 0.1, a, alpha);
            assert_mat_near(r.transform(0.1), want, 1e-6, "prismatic offset + q");
        }
    }
}

/// An anthropomorphic 3-link arm (the first three joints of a PUMA-like robot):
/// rows (θ1, d1, 0, 90°), (θ2, 0, a2, 0), (θ3, 0, a3, 0). Multiplying the three DH
/// matrices by hand:
///
/// ```text
///        ⎡ c1·c23  -c1·s23   s1   c1·(a2·c2 + a3·c23)  ⎤
///  T03 = ⎢ s1·c23  -s1·s23  -c1   s1·(a2·c2 + a3·c23)  ⎥
///        ⎣ s23      c23      0    d1 + a2·s2 + a3·s23  ⎦
/// ```
#[test]
fn spatial_three_link_arm_matches_the_hand_product() {
    let (d1, a2, a3) = (0.5f32, 0.4f32, 0.3f32);
    let arm = chain(vec![
        row(DhJoint::Revolute, 0.0, d1, 0.0, FRAC_PI_2),
        row(DhJoint::Revolute, 0.0, 0.0, a2, 0.0),
        row(DhJoint::Revolute, 0.0, 0.0, a3, 0.0),
    ]);
    // One pose worked fully by hand: θ = (90°, 0°, 90°) → c1 = 0, s1 = 1, c23 = 0, s23 = 1.
    let frames = arm.forward(&[FRAC_PI_2, 0.0, FRAC_PI_2]);
    let want = rows_to_mat([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0, 0.4],
        [1.0, 0.0, 0.0, 0.8],
    ]);
    assert_mat_near(frames[3], want, 1e-6, "T03 at (90°, 0°, 90°)");
    // Frame 1 at θ1 = 90°: [c1 0 s1 0; s1 0 -c1 0; 0 1 0 d1].
    let want1 = rows_to_mat([
        [0.0, 0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.5],
    ]);
    assert_mat_near(frames[1], want1, 1e-6, "T01 at 90°");
    // And the symbolic product over a grid.
    for t1 in grid(9, -PI, PI) {
        for t2 in grid(9, -PI, PI) {
            for t3 in grid(9, -PI, PI) {
                let (s1, c1) = t1.sin_cos();
                let c2 = t2.cos();
                let s2 = t2.sin();
                let (s23, c23) = (t2 + t3).sin_cos();
                let reach = a2 * c2 + a3 * c23;
                let want = rows_to_mat([
                    [c1 * c23, -c1 * s23, s1, c1 * reach],
                    [s1 * c23, -s1 * s23, -c1, s1 * reach],
                    [s23, c23, 0.0, d1 + a2 * s2 + a3 * s23],
                ]);
                let got = arm.forward(&[t1, t2, t3])[3];
                assert_mat_near(got, want, 2e-6, "T03");
            }
        }
    }
}

/// A SCARA arm (revolute, revolute, prismatic): rows (θ1, d1, a1, 0), (θ2, 0, a2, 180°),
/// (0, d3, 0, 0). By hand: T03 = [c12 s12 0 a1c1 + a2c12; s12 -c12 0 a1s1 + a2s12;
/// 0 0 -1 d1 - d3].
#[test]
fn scara_with_a_prismatic_joint_matches_the_hand_product() {
    let (d1, a1, a2) = (0.4f32, 0.35f32, 0.25f32);
    let arm = chain(vec![
        row(DhJoint::Revolute, 0.0, d1, a1, 0.0),
        row(DhJoint::Revolute, 0.0, 0.0, a2, PI),
        row(DhJoint::Prismatic, 0.0, 0.0, 0.0, 0.0),
    ]);
    for t1 in grid(11, -PI, PI) {
        for t2 in grid(11, -2.5, 2.5) {
            for d3 in grid(5, 0.0, 0.3) {
                let (s1, c1) = t1.sin_cos();
                let (s12, c12) = (t1 + t2).sin_cos();
                let want = rows_to_mat([
                    [c12, s12, 0.0, a1 * c1 + a2 * c12],
                    [s12, -c12, 0.0, a1 * s1 + a2 * s12],
                    [0.0, 0.0, -1.0, d1 - d3],
                ]);
                assert_mat_near(arm.forward(&[t1, t2, d3])[3], want, 2e-6, "SCARA T03");
            }
        }
    }
}

/// The chain's skeleton, posed through its joint kinds, puts every joint at its DH frame.
#[test]
fn skeleton_of_a_chain_reproduces_the_dh_frames() {
    let arm = chain(vec![
        row(DhJoint::Revolute, 0.3, 0.5, 0.1, FRAC_PI_2),
        row(DhJoint::Prismatic, -0.4, 0.2, 0.3, -0.7),
        row(DhJoint::Revolute, 1.1, 0.05, 0.3, 0.0),
        row(DhJoint::Revolute, 0.0, 0.0, 0.0, -FRAC_PI_2),
        row(DhJoint::Prismatic, 0.2, 0.1, -0.2, 0.4),
    ]);
    let (skeleton, kinds) = arm.to_skeleton().unwrap();
    let n = arm.len();
    assert_eq!(skeleton.len(), n + 2);
    let names: Vec<&str> = skeleton.names().iter().map(String::as_str).collect();
    assert_eq!(names, ["base", "j1", "j2", "j3", "j4", "j5", "effector"]);
    assert_eq!(kinds[0], JointKind::Fixed);
    assert_eq!(kinds[n + 1], JointKind::Fixed);
    assert!(matches!(kinds[1], JointKind::Hinge { axis, .. } if axis == Vec3::Z));
    assert!(matches!(kinds[2], JointKind::Prismatic { axis, .. } if axis == Vec3::Z));

    let mut model = vec![Mat4::IDENTITY; skeleton.len()];
    for q in [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [0.5, 0.1, -1.0, 2.0, -0.05],
        [-2.0, -0.2, 0.7, -0.3, 0.3],
    ] {
        // Pose each joint through its kind from the rest pose, as an IK solver would.
        let local: Vec<Transform> = skeleton
            .rest_pose()
            .iter()
            .zip(&kinds)
            .enumerate()
            .map(|(j, (rest, kind))| {
                let qj = if (1..=n).contains(&j) { q[j - 1] } else { 0.0 };
                kind.local_at(rest, &[qj])
            })
            .collect();
        local_to_model(&skeleton, &local, &mut model);
        let frames = arm.forward(&q);
        // Joint i+1 has frame i's z axis; it sits at frame i's origin (revolute) or
        // slid along that z by d + q (prismatic).
        for i in 0..n {
            let joint = model[i + 1];
            let slide = match arm.rows[i].joint {
                DhJoint::Revolute => 0.0,
                DhJoint::Prismatic => arm.rows[i].d + q[i],
            };
            let origin = frames[i].w_axis + frames[i].z_axis * slide;
            assert!(
                (joint.w_axis - origin).abs().max_element() < 1e-5,
                "joint {} origin, q = {q:?}",
                i + 1
            );
            assert!(
                (joint.z_axis - frames[i].z_axis).abs().max_element() < 1e-5,
                "joint {} z axis",
                i + 1
            );
        }
        assert_mat_near(model[n + 1], frames[n], 1e-5, "effector frame");
        // And the chain's own pose agrees with the kinds.
        for (a, b) in arm.pose(&q).iter().zip(&local) {
            assert_mat_near(a.to_mat4(), b.to_mat4(), 1e-5, "pose vs local_at");
        }
    }
}

#[test]
fn row_limits_become_joint_limits() {
    let mut r = row(DhJoint::Revolute, 0.0, 0.0, 1.0, 0.0);
    assert_eq!(
        r.joint_kind(),
        JointKind::Hinge {
            axis: Vec3::Z,
            min: -PI,
            max: PI
        }
    );
    r.limits = Some([-0.5, 1.0]);
    assert_eq!(
        r.joint_kind(),
        JointKind::Hinge {
            axis: Vec3::Z,
            min: -0.5,
            max: 1.0
        }
    );
    let mut p = row(DhJoint::Prismatic, 0.0, 0.0, 0.0, 0.0);
    p.limits = Some([0.0, 0.2]);
    assert_eq!(
        p.joint_kind(),
        JointKind::Prismatic {
            axis: Vec3::Z,
            min: 0.0,
            max: 0.2
        }
    );
}

#[test]
fn missing_variables_count_as_zero() {
    let arm = chain(vec![
        row(DhJoint::Revolute, 0.2, 0.0, 1.0, 0.0),
        row(DhJoint::Revolute, 0.0, 0.0, 1.0, 0.0),
    ]);
    assert_eq!(arm.forward(&[]), arm.forward(&[0.0, 0.0]));
    assert_eq!(DhChain::default().forward(&[]), vec![Mat4::IDENTITY]);
}

#[test]
fn the_largest_allowed_chain_stays_finite() {
    use puppetry_rig::dh::{MAX_DH_LENGTH, MAX_DH_ROWS};
    // Every row at the length limit, all in a line: the reach is as long as it gets.
    let rows = (0..MAX_DH_ROWS)
        .map(|i| {
            let joint = if i % 2 == 0 {
                DhJoint::Revolute
            } else {
                DhJoint::Prismatic
            };
            row(joint, 0.0, MAX_DH_LENGTH, MAX_DH_LENGTH, 0.0)
        })
        .collect();
    let c = chain(rows);
    let q: Vec<f32> = (0..MAX_DH_ROWS)
        .map(|i| if i % 2 == 0 { 0.0 } else { MAX_DH_LENGTH })
        .collect();
    let frames = c.forward(&q);
    assert!(frames.iter().all(|m| m.is_finite()));
    let end = frames[MAX_DH_ROWS].w_axis;
    let want = MAX_DH_ROWS as f32 * MAX_DH_LENGTH;
    assert!((end.x - want).abs() < 1.0 && end.z > want, "{end}");
    let (skeleton, _) = c.to_skeleton().unwrap();
    let mut model = vec![Mat4::IDENTITY; skeleton.len()];
    local_to_model(&skeleton, &c.pose(&q), &mut model);
    assert!(model.iter().all(|m| m.is_finite()));
    assert!((model[MAX_DH_ROWS + 1].w_axis - end).length() < 1.0);
}
