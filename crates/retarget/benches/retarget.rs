//! Retargeting one 1024-joint pose per iteration: a humanoid plus 1002 same-named extra
//! joints (chains of 6 under the chest), source in T-pose, target in A-pose with longer
//! bones. Reported as joints per second (criterion's element throughput).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use puppetry_retarget::{HumanoidMap, JointMap, RetargetContext, Retargeter};
use puppetry_rig::{RawJoint, RawSkeleton, Skeleton, Transform};
use std::hint::black_box;

const JOINTS: usize = 1024;

fn skeleton(a_pose: bool, stretch: f32) -> Skeleton {
    let mut joints = Vec::new();
    let mut add = |name: String, parent: Option<usize>, t: Vec3, r: Quat| {
        joints.push(RawJoint {
            name,
            parent,
            rest: Transform::from_trs(t * stretch, r, Vec3::ONE),
        });
        joints.len() - 1
    };
    let hips = add(
        "Hips".into(),
        None,
        Vec3::new(0.0, 1.0, 0.0),
        Quat::IDENTITY,
    );
    let spine = add("Spine".into(), Some(hips), Vec3::Y * 0.1, Quat::IDENTITY);
    let chest = add("Chest".into(), Some(spine), Vec3::Y * 0.2, Quat::IDENTITY);
    let neck = add("Neck".into(), Some(chest), Vec3::Y * 0.2, Quat::IDENTITY);
    add("Head".into(), Some(neck), Vec3::Y * 0.1, Quat::IDENTITY);
    for (side, x) in [("Left", 1.0f32), ("Right", -1.0)] {
        let down = if a_pose {
            Quat::from_rotation_z(-x * 0.7)
        } else {
            Quat::IDENTITY
        };
        let sh = add(
            format!("{side}Shoulder"),
            Some(chest),
            Vec3::new(x * 0.05, 0.18, 0.0),
            Quat::IDENTITY,
        );
        let ua = add(
            format!("{side}UpperArm"),
            Some(sh),
            Vec3::X * x * 0.12,
            down,
        );
        let la = add(
            format!("{side}LowerArm"),
            Some(ua),
            Vec3::X * x * 0.28,
            Quat::IDENTITY,
        );
        add(
            format!("{side}Hand"),
            Some(la),
            Vec3::X * x * 0.25,
            Quat::IDENTITY,
        );
        let ul = add(
            format!("{side}UpperLeg"),
            Some(hips),
            Vec3::new(x * 0.1, -0.05, 0.0),
            Quat::IDENTITY,
        );
        let ll = add(
            format!("{side}LowerLeg"),
            Some(ul),
            Vec3::Y * -0.45,
            Quat::IDENTITY,
        );
        let ft = add(
            format!("{side}Foot"),
            Some(ll),
            Vec3::Y * -0.42,
            Quat::IDENTITY,
        );
        add(
            format!("{side}Toes"),
            Some(ft),
            Vec3::Z * 0.12,
            Quat::IDENTITY,
        );
    }
    // Chains of 6 extra joints under the chest until there are JOINTS in all.
    let mut count = add("extra".into(), Some(chest), Vec3::X * 0.01, Quat::IDENTITY) + 1;
    let mut parent = chest;
    while count < JOINTS {
        if count % 6 == 0 {
            parent = chest;
        }
        parent = add(
            format!("extra{count}"),
            Some(parent),
            Vec3::new(0.01, 0.02, 0.0),
            Quat::IDENTITY,
        );
        count = parent + 1;
    }
    Skeleton::build(&RawSkeleton { joints }).expect("a tree").0
}

fn bench(c: &mut Criterion) {
    let source = skeleton(false, 1.0);
    let target = skeleton(true, 1.3);
    let map = JointMap::new(
        &source,
        &HumanoidMap::auto(&source),
        &target,
        &HumanoidMap::auto(&target),
        true,
    );
    assert_eq!(map.pairs().len(), JOINTS, "every joint is paired");
    let retargeter = Retargeter::new(&source, &target, &map).expect("humanoids");
    let pose: Vec<Transform> = source
        .rest_pose()
        .iter()
        .enumerate()
        .map(|(j, t)| Transform {
            rotation: Quat::from_euler(glam::EulerRot::XYZ, 0.01 * j as f32, 0.3, -0.2),
            ..*t
        })
        .collect();
    let mut context = RetargetContext::new(&retargeter);
    let mut out = target.rest_pose().to_vec();
    let mut group = c.benchmark_group("retarget");
    group.throughput(Throughput::Elements(JOINTS as u64));
    group.bench_function("pose_1024_joints", |b| {
        b.iter(|| {
            retargeter
                .retarget_pose(black_box(&pose), &mut context, &mut out)
                .expect("valid pose");
            black_box(&out);
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
