//! Property tests: on random chains (random kinds, limits, bone lengths including zero) and
//! random targets (reachable or not, at the root, far away), every solver returns a finite
//! pose inside the limits, with finite reported errors.

mod common;

use common::serial;
use glam::{Quat, Vec3};
use proptest::prelude::*;
use puppetry_ik::constraints::{bone_axes, limit_violation};
use puppetry_ik::{Chain, IkProblem, SolveSettings, Solver, Target, solve};
use puppetry_rig::{JointKind, Transform, local_to_model};

fn axis() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).try_normalize().unwrap_or(Vec3::Z))
}

fn range() -> impl Strategy<Value = (f32, f32)> {
    (-3.0f32..3.0, 0.0f32..3.0).prop_map(|(lo, w)| (lo, lo + w))
}

fn kind() -> impl Strategy<Value = JointKind> {
    prop_oneof![
        Just(JointKind::Free),
        Just(JointKind::Fixed),
        (axis(), range()).prop_map(|(axis, (min, max))| JointKind::Hinge { axis, min, max }),
        (axis(), range(), range()).prop_map(|(a, r0, r1)| JointKind::Universal {
            axes: [a, a.any_orthonormal_vector()],
            limits: [[r0.0, r0.1], [r1.0, r1.1]],
        }),
        (0.0f32..3.2, range()).prop_map(|(swing, (lo, hi))| JointKind::Ball {
            swing,
            twist_min: lo,
            twist_max: hi,
        }),
        (axis(), -0.5f32..0.0, 0.0f32..0.5).prop_map(|(axis, min, max)| JointKind::Prismatic {
            axis,
            min,
            max,
        }),
    ]
}

fn link() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        1 => Just(Vec3::ZERO),
        6 => (-1.0f32..1.0, 0.0f32..1.0, -1.0f32..1.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
    ]
}

fn target() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        Just(Vec3::ZERO),
        (-3.0f32..3.0, -3.0f32..3.0, -3.0f32..3.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        (-1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
    ]
}

fn solver() -> impl Strategy<Value = Solver> {
    prop_oneof![
        Just(Solver::Ccd),
        Just(Solver::Fabrik),
        Just(Solver::JacobianTranspose),
        Just(Solver::PseudoInverse),
        Just(Solver::DampedLeastSquares),
        Just(Solver::SelectivelyDamped),
        Just(Solver::TwoBone),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn solvers_stay_finite_and_inside_limits(
        links in proptest::collection::vec(link(), 1..7),
        kinds in proptest::collection::vec(kind(), 8),
        start in proptest::collection::vec((-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0), 8),
        goal in target(),
        orientation in proptest::option::of((axis(), -3.0f32..3.0)),
        solver in solver(),
        offset in link(),
    ) {
        let skeleton = serial("r", Vec3::ZERO, &links);
        let n = skeleton.len();
        let kinds = &kinds[..n];
        let axes = bone_axes(&skeleton);
        let mut local: Vec<Transform> = skeleton.rest_pose().to_vec();
        for (j, t) in local.iter_mut().enumerate() {
            let (x, y, z) = start[j];
            t.rotation *= Quat::from_scaled_axis(Vec3::new(x, y, z));
        }
        let input = local.clone();
        let mut model = vec![glam::Mat4::IDENTITY; n];
        local_to_model(&skeleton, &local, &mut model);
        // Two-bone needs exactly three joints; use the first three when there are.
        let solver = if solver == Solver::TwoBone && n < 3 { Solver::DampedLeastSquares } else { solver };
        let effector = if solver == Solver::TwoBone { 2 } else { n - 1 };
        let chain = Chain::new(&skeleton, puppetry_rig::JointIndex(0), puppetry_rig::JointIndex(effector as u32))
            .unwrap()
            .with_offset(offset);
        let mut target = Target::position(goal);
        target.orientation = orientation.map(|(a, angle)| Quat::from_axis_angle(a, angle));
        let problem = IkProblem::new(chain, target, solver).with_budget(50, 1e-4);
        let reports = solve(&skeleton, kinds, &mut local, &mut model, &[problem], &SolveSettings::default())
            .expect("valid input solves");
        let r = &reports[0];
        prop_assert!(r.position_error.is_finite(), "{:?}", r);
        prop_assert!(r.orientation_error.is_none_or(f32::is_finite), "{:?}", r);
        for j in 0..n {
            prop_assert!(local[j].is_finite(), "joint {} not finite: {:?}", j, local[j]);
            prop_assert!(model[j].is_finite());
            if matches!(kinds[j], JointKind::Fixed) {
                // Solvers never write a fixed joint: it keeps its keyframe value.
                prop_assert_eq!(local[j], input[j]);
            } else if j <= effector {
                let v = limit_violation(&kinds[j], &skeleton.rest_pose()[j], axes[j], &local[j]);
                prop_assert!(v < 2e-3, "{}: joint {} ({:?}) violates by {}", solver, j, kinds[j], v);
            }
        }
    }
}
