//! Shared builders for the IK tests and benches: skeletons built with
//! `puppetry_rig::Skeleton::build`, a deterministic random source, FK helpers.
#![allow(dead_code)]

use glam::{EulerRot, Mat4, Quat, Vec3};
use puppetry_ik::{Chain, IkProblem, Solver, Target};
use puppetry_rig::{
    JointIndex, JointKind, RawJoint, RawSkeleton, Skeleton, Transform, local_to_model,
};

/// splitmix64.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
}

/// A serial chain: joint 0 at `base`, joint i+1 at `links[i]` from joint i.
pub fn serial(names: &str, base: Vec3, links: &[Vec3]) -> Skeleton {
    let mut joints = vec![RawJoint {
        name: format!("{names}0"),
        parent: None,
        rest: Transform::from_translation(base),
    }];
    for (i, &l) in links.iter().enumerate() {
        joints.push(RawJoint {
            name: format!("{names}{}", i + 1),
            parent: Some(i),
            rest: Transform::from_translation(l),
        });
    }
    Skeleton::build(&RawSkeleton { joints })
        .expect("valid skeleton")
        .0
}

/// Model matrices of a local pose.
pub fn model_of(skeleton: &Skeleton, local: &[Transform]) -> Vec<Mat4> {
    let mut model = vec![Mat4::IDENTITY; skeleton.len()];
    local_to_model(skeleton, local, &mut model);
    model
}

/// Point `offset` of joint `j` in model space.
pub fn point(model: &[Mat4], j: usize, offset: Vec3) -> Vec3 {
    model[j].transform_point3(offset)
}

/// Model rotation of joint `j`.
pub fn rotation(model: &[Mat4], j: usize) -> Quat {
    model[j].to_scale_rotation_translation().1.normalize()
}

/// Euler angles uniform in ±`range` per joint on top of the rest pose.
pub fn random_euler_pose(
    skeleton: &Skeleton,
    joints: usize,
    range: f32,
    rng: &mut Rng,
) -> Vec<Transform> {
    let mut local = skeleton.rest_pose().to_vec();
    for t in local.iter_mut().take(joints) {
        let (a, b, c) = (
            rng.range(-range, range),
            rng.range(-range, range),
            rng.range(-range, range),
        );
        t.rotation *= Quat::from_euler(EulerRot::XYZ, a, b, c);
    }
    local
}

/// The chain7 / chain30 workload: `n` unit links along +Y, joints 0..n-1 rotate, the
/// effector is joint n-1 with offset (0, 1, 0).
pub fn unit_chain(n: usize) -> Skeleton {
    serial("j", Vec3::ZERO, &vec![Vec3::Y; n - 1])
}

/// Upper and lower arm lengths of the lecture's planar arm, metres.
pub const L1: f32 = 1.0;
pub const L2: f32 = 0.7;

/// The lecture's planar two-link arm in the XY plane: shoulder at the origin, hinges about
/// +Z (limits ±π), bones along +X (the rest pose is straight along +X); the hand joint is
/// fixed. The chain is `p0..p2`.
pub fn planar_arm() -> (Skeleton, Vec<JointKind>) {
    let skeleton = serial("p", Vec3::ZERO, &[Vec3::X * L1, Vec3::X * L2]);
    let hinge = JointKind::Hinge {
        axis: Vec3::Z,
        min: -std::f32::consts::PI,
        max: std::f32::consts::PI,
    };
    (skeleton, vec![hinge, hinge, JointKind::Fixed])
}

/// The arm7-6d workload: 7 hinges along +Y links of 0.3 m (first joint at the origin),
/// axes alternating Y (roll), Z (pitch), Y, Z, …; effector offset (0, 0.3, 0) on joint 6.
pub fn arm7() -> (Skeleton, Vec<JointKind>) {
    let skeleton = serial("a", Vec3::ZERO, &[Vec3::Y * 0.3; 6]);
    let kinds = (0..7)
        .map(|i| JointKind::Hinge {
            axis: if i % 2 == 0 { Vec3::Y } else { Vec3::Z },
            min: -std::f32::consts::PI,
            max: std::f32::consts::PI,
        })
        .collect();
    (skeleton, kinds)
}

/// Home pose of arm7-6d: every hinge at 0.2 rad.
pub fn arm7_home(skeleton: &Skeleton, kinds: &[JointKind]) -> Vec<Transform> {
    angles_pose(skeleton, kinds, &[0.2; 7])
}

/// Hinge angles on top of the rest pose.
pub fn angles_pose(skeleton: &Skeleton, kinds: &[JointKind], angles: &[f32]) -> Vec<Transform> {
    let mut local = skeleton.rest_pose().to_vec();
    for (i, &a) in angles.iter().enumerate() {
        if let JointKind::Hinge { axis, .. } = kinds[i] {
            local[i].rotation *= Quat::from_axis_angle(axis, a);
        }
    }
    local
}

/// A small humanoid (metres, +Y up, facing +Z): hips, spine, chest, neck, head, and
/// shoulder, elbow, hand / hip, knee, foot on each side.
pub fn humanoid() -> Skeleton {
    let j = |name: &str, parent: Option<usize>, t: [f32; 3]| RawJoint {
        name: name.to_owned(),
        parent,
        rest: Transform::from_translation(Vec3::from_array(t)),
    };
    let joints = vec![
        j("hips", None, [0.0, 1.0, 0.0]),             // 0
        j("spine", Some(0), [0.0, 0.12, 0.0]),        // 1
        j("chest", Some(1), [0.0, 0.2, 0.0]),         // 2
        j("neck", Some(2), [0.0, 0.2, 0.0]),          // 3
        j("head", Some(3), [0.0, 0.1, 0.0]),          // 4
        j("shoulder_l", Some(2), [0.18, 0.15, 0.0]),  // 5
        j("elbow_l", Some(5), [0.28, 0.0, 0.0]),      // 6
        j("hand_l", Some(6), [0.25, 0.0, 0.0]),       // 7
        j("shoulder_r", Some(2), [-0.18, 0.15, 0.0]), // 8
        j("elbow_r", Some(8), [-0.28, 0.0, 0.0]),     // 9
        j("hand_r", Some(9), [-0.25, 0.0, 0.0]),      // 10
        j("hip_l", Some(0), [0.1, -0.05, 0.0]),       // 11
        j("knee_l", Some(11), [0.0, -0.42, 0.0]),     // 12
        j("foot_l", Some(12), [0.0, -0.42, 0.0]),     // 13
        j("hip_r", Some(0), [-0.1, -0.05, 0.0]),      // 14
        j("knee_r", Some(14), [0.0, -0.42, 0.0]),     // 15
        j("foot_r", Some(15), [0.0, -0.42, 0.0]),     // 16
    ];
    Skeleton::build(&RawSkeleton { joints })
        .expect("valid humanoid")
        .0
}

pub fn idx(skeleton: &Skeleton, name: &str) -> JointIndex {
    skeleton.find(name).expect("joint exists")
}

pub fn problem(
    skeleton: &Skeleton,
    root: &str,
    eff: &str,
    target: Target,
    solver: Solver,
) -> IkProblem {
    IkProblem::new(
        Chain::from_names(skeleton, root, eff).expect("chain"),
        target,
        solver,
    )
}

/// One benchmark workload of `../shared/BENCHMARKS.md`: a skeleton, its limits, the cold
/// start pose, the chains and the targets (one per chain per case).
pub struct Workload {
    pub name: &'static str,
    pub skeleton: Skeleton,
    pub kinds: Vec<JointKind>,
    pub start: Vec<Transform>,
    pub start_model: Vec<Mat4>,
    pub chains: Vec<Chain>,
    pub targets: Vec<Vec<Target>>,
    pub tolerance: f32,
}

impl Workload {
    /// The problems of one case for one solver.
    pub fn problems(&self, case: usize, solver: Solver, budget: u32) -> Vec<IkProblem> {
        self.chains
            .iter()
            .zip(&self.targets[case])
            .map(|(c, t)| {
                let mut p =
                    IkProblem::new(c.clone(), *t, solver).with_budget(budget, self.tolerance);
                p.orientation_tolerance = 1e-3;
                p
            })
            .collect()
    }
}

/// chain7 / chain30: targets are the effector positions of random poses (Euler angles
/// uniform in ±0.6 rad per joint); cold start from the rest pose; tolerance 1e-3.
pub fn chain_workload(name: &'static str, n: usize, cases: usize, seed: u64) -> Workload {
    let skeleton = unit_chain(n);
    let mut rng = Rng(seed);
    let targets = (0..cases)
        .map(|_| {
            let pose = random_euler_pose(&skeleton, n, 0.6, &mut rng);
            vec![Target::position(point(
                &model_of(&skeleton, &pose),
                n - 1,
                Vec3::Y,
            ))]
        })
        .collect();
    let start = skeleton.rest_pose().to_vec();
    Workload {
        name,
        kinds: vec![JointKind::Free; n],
        start_model: model_of(&skeleton, &start),
        start,
        chains: vec![
            Chain::new(&skeleton, JointIndex(0), JointIndex(n as u32 - 1))
                .unwrap()
                .with_offset(Vec3::Y),
        ],
        skeleton,
        targets,
        tolerance: 1e-3,
    }
}

/// arm7-6d: full 6-D effector poses of random hinge angles in [−1, 1] rad; cold start from
/// the home pose (every hinge at 0.2 rad); tolerances 1e-3 m and 1e-3 rad.
pub fn arm7_workload(cases: usize, seed: u64) -> Workload {
    let (skeleton, kinds) = arm7();
    let mut rng = Rng(seed);
    let targets = (0..cases)
        .map(|_| {
            let angles: Vec<f32> = (0..7).map(|_| rng.range(-1.0, 1.0)).collect();
            let m = model_of(&skeleton, &angles_pose(&skeleton, &kinds, &angles));
            vec![Target::pose(point(&m, 6, Vec3::Y * 0.3), rotation(&m, 6))]
        })
        .collect();
    let start = arm7_home(&skeleton, &kinds);
    Workload {
        name: "arm7-6d",
        start_model: model_of(&skeleton, &start),
        start,
        chains: vec![
            Chain::new(&skeleton, JointIndex(0), JointIndex(6))
                .unwrap()
                .with_offset(Vec3::Y * 0.3),
        ],
        skeleton,
        kinds,
        targets,
        tolerance: 1e-3,
    }
}

/// fullbody4: the humanoid, four chains from the hips to both hands and both feet,
/// targets from random poses of hips, spine, chest and limbs (±0.4 rad Euler); cold start
/// from the rest pose; tolerance 1e-3 m. `limbs` uses the three-joint limb chains instead
/// (shoulder..hand, hip..foot), for two-bone, with targets from poses of the limbs alone.
pub fn fullbody_workload(cases: usize, seed: u64, limbs: bool) -> Workload {
    let skeleton = humanoid();
    let mut rng = Rng(seed);
    let all = [
        "hips",
        "spine",
        "chest",
        "shoulder_l",
        "elbow_l",
        "shoulder_r",
        "elbow_r",
        "hip_l",
        "knee_l",
        "hip_r",
        "knee_r",
    ];
    // The limb variant moves the limbs only, so that three-joint chains can reach.
    let moving = if limbs { &all[3..] } else { &all[..] };
    let effectors = ["hand_l", "hand_r", "foot_l", "foot_r"];
    let roots = if limbs {
        ["shoulder_l", "shoulder_r", "hip_l", "hip_r"]
    } else {
        ["hips"; 4]
    };
    let targets = (0..cases)
        .map(|_| {
            let mut pose = skeleton.rest_pose().to_vec();
            for &name in moving {
                let j = idx(&skeleton, name).get();
                let (a, b, c) = (
                    rng.range(-0.4, 0.4),
                    rng.range(-0.4, 0.4),
                    rng.range(-0.4, 0.4),
                );
                pose[j].rotation = Quat::from_euler(EulerRot::XYZ, a, b, c);
            }
            let m = model_of(&skeleton, &pose);
            effectors
                .iter()
                .map(|e| Target::position(point(&m, idx(&skeleton, e).get(), Vec3::ZERO)))
                .collect()
        })
        .collect();
    let start = skeleton.rest_pose().to_vec();
    Workload {
        name: if limbs {
            "fullbody4 (limbs)"
        } else {
            "fullbody4"
        },
        kinds: vec![JointKind::Free; skeleton.len()],
        start_model: model_of(&skeleton, &start),
        start,
        chains: roots
            .iter()
            .zip(effectors)
            .map(|(r, e)| Chain::from_names(&skeleton, r, e).unwrap())
            .collect(),
        skeleton,
        targets,
        tolerance: 1e-3,
    }
}

/// Solves every case from the cold start; returns (share of cases with every chain
/// reached, mean iterations, mean position error).
pub fn run_workload(
    w: &Workload,
    solver: Solver,
    budget: u32,
    settings: &puppetry_ik::SolveSettings,
) -> (f64, f64, f64) {
    let mut ctx = puppetry_ik::IkContext::new();
    let mut local = w.start.clone();
    let mut model = w.start_model.clone();
    let mut results = vec![puppetry_ik::ChainResult::default(); w.chains.len()];
    let (mut reached, mut iterations, mut error) = (0usize, 0u64, 0f64);
    for case in 0..w.targets.len() {
        let problems = w.problems(case, solver, budget);
        local.copy_from_slice(&w.start);
        model.copy_from_slice(&w.start_model);
        ctx.solve_into(
            &w.skeleton,
            &w.kinds,
            &mut local,
            &mut model,
            &problems,
            settings,
            &mut results,
        )
        .expect("workload solves");
        if results.iter().all(|r| r.reached) {
            reached += 1;
        }
        iterations += u64::from(results.iter().map(|r| r.iterations).max().unwrap_or(0));
        error += results
            .iter()
            .map(|r| f64::from(r.position_error))
            .sum::<f64>()
            / results.len() as f64;
    }
    let n = w.targets.len() as f64;
    (reached as f64 / n, iterations as f64 / n, error / n)
}
