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
    Skeleton::build(&RawSkeleton { joints }).expect("valid skeleton").0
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
pub fn random_euler_pose(skeleton: &Skeleton, joints: usize, range: f32, rng: &mut Rng) -> Vec<Transform> {
    let mut local = skeleton.rest_pose().to_vec();
    for t in local.iter_mut().take(joints) {
        let (a, b, c) = (rng.range(-range, range), rng.range(-range, range), rng.range(-range, range));
        t.rotation = t.rotation * Quat::from_euler(EulerRot::XYZ, a, b, c);
    }
    local
}

/// The chain7 / chain30 workload: `n` unit links along +Y, joints 0..n-1 rotate, the
/// effector is joint n-1 with offset (0, 1, 0).
pub fn unit_chain(n: usize) -> Skeleton {
    serial("j", Vec3::ZERO, &vec![Vec3::Y; n - 1])
}

/// The arm7-6d workload: 7 hinges along +Y links of 0.3 m (first joint at the origin),
/// axes alternating Y (roll), Z (pitch), Y, Z, …; effector offset (0, 0.3, 0) on joint 6.
pub fn arm7() -> (Skeleton, Vec<JointKind>) {
    let skeleton = serial("a", Vec3::ZERO, &vec![Vec3::Y * 0.3; 6]);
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
            local[i].rotation = local[i].rotation * Quat::from_axis_angle(axis, a);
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
    Skeleton::build(&RawSkeleton { joints }).expect("valid humanoid").0
}

pub fn idx(skeleton: &Skeleton, name: &str) -> JointIndex {
    skeleton.find(name).expect("joint exists")
}

pub fn problem(skeleton: &Skeleton, root: &str, eff: &str, target: Target, solver: Solver) -> IkProblem {
    IkProblem::new(
        Chain::from_names(skeleton, root, eff).expect("chain"),
        target,
        solver,
    )
}
