//! Retargeting between rigs with known relations, all generated here: the same humanoid in
//! T-pose and A-pose, scaled ×1.3, with longer thighs and shorter shins, and with
//! Unreal-style joint names.

mod common;

use common::{
    Names, PLAIN, RigSpec, angle, humanoid, joint, play, position, rotation, walk, wiggle,
};
use glam::Vec3;
use puppetry_retarget::{
    Bone, HumanoidMap, JointMap, RetargetContext, RetargetError, RetargetOptions, Retargeter,
    RootMotion,
};
use puppetry_rig::Skeleton;

fn retargeter(source: &Skeleton, target: &Skeleton) -> Retargeter {
    let map = JointMap::new(
        source,
        &HumanoidMap::auto(source),
        target,
        &HumanoidMap::auto(target),
        true,
    );
    Retargeter::new(source, target, &map).expect("both are humanoids")
}

fn options(root_motion: RootMotion, foot_ik: bool) -> RetargetOptions {
    RetargetOptions {
        root_motion,
        foot_ik,
        ..RetargetOptions::default()
    }
}

/// Worst angle between the source's and the target's world rotations of every humanoid
/// joint, and worst distance between `scale` × the source's positions and the target's,
/// over the clip's frames.
fn compare(
    source: &Skeleton,
    target: &Skeleton,
    target_names: Names,
    clip_s: &puppetry_anim::Clip,
    clip_t: &puppetry_anim::Clip,
    times: &[f32],
    scale: f32,
) -> (f32, f32) {
    let ws = play(source, clip_s, times);
    let wt = play(target, clip_t, times);
    let (mut worst_angle, mut worst_distance) = (0.0f32, 0.0f32);
    for (fs, ft) in ws.iter().zip(&wt) {
        for name in &PLAIN[..21] {
            let s = joint(source, name, Names::Plain).get();
            let t = joint(target, name, target_names).get();
            worst_angle = worst_angle.max(angle(rotation(&fs[s]), rotation(&ft[t])));
            worst_distance =
                worst_distance.max((position(&fs[s]) * scale - position(&ft[t])).length());
        }
    }
    (worst_angle, worst_distance)
}

#[test]
fn t_pose_clip_on_an_a_pose_rig_keeps_world_rotations() {
    let source = humanoid(RigSpec::default());
    let target = humanoid(RigSpec {
        a_pose: true,
        ..RigSpec::default()
    });
    let clip = wiggle(&source);
    let out = retargeter(&source, &target)
        .retarget_clip(&clip, &options(RootMotion::Keep, false))
        .expect("retargets");
    assert_eq!(out.frames, 31);
    let (a, d) = compare(
        &source,
        &target,
        Names::Plain,
        &clip,
        &out.clip,
        &out.times,
        1.0,
    );
    assert!(a < 1e-5, "world rotations differ by {a} rad");
    assert!(d < 1e-5, "world positions differ by {d} m");

    // Without the rest-pose compensation the arms would be 45° off: the A-pose rig's rest
    // is not the T-pose rig's.
    let rest = play(&target, &puppetry_anim::Clip::default(), &[0.0]);
    let arm = joint(&target, "LeftUpperArm", Names::Plain).get();
    let off = angle(rotation(&rest[0][arm]), glam::Quat::IDENTITY);
    assert!((off - std::f32::consts::FRAC_PI_4).abs() < 1e-5, "{off}");
}

#[test]
fn scaled_rig_keeps_rotations_and_scales_the_root() {
    let source = humanoid(RigSpec::default());
    let target = humanoid(RigSpec {
        scale: 1.3,
        ..RigSpec::default()
    });
    let clip = wiggle(&source);
    let r = retargeter(&source, &target);
    assert!((r.scale() - 1.3).abs() < 1e-5, "leg ratio {}", r.scale());
    let out = r
        .retarget_clip(&clip, &options(RootMotion::Keep, false))
        .expect("retargets");
    let (a, d) = compare(
        &source,
        &target,
        Names::Plain,
        &clip,
        &out.clip,
        &out.times,
        1.3,
    );
    assert!(a < 1e-5, "world rotations differ by {a} rad");
    assert!(
        d < 1e-5,
        "positions differ from 1.3 × the source's by {d} m"
    );

    // The hips' translation track is the source's × 1.3 (both rigs' hips hang from a Root
    // at the origin), key by key.
    let hips_s = joint(&source, "Hips", Names::Plain);
    let hips_t = joint(&target, "Hips", Names::Plain);
    let src = clip
        .translations
        .iter()
        .find(|t| t.joint == hips_s)
        .expect("source hips track");
    let dst = out
        .clip
        .translations
        .iter()
        .find(|t| t.joint == hips_t)
        .expect("target hips track");
    assert_eq!(dst.times, src.times);
    for (k, (s, t)) in src.values.iter().zip(&dst.values).enumerate() {
        assert!((*s * 1.3 - *t).length() < 1e-5, "key {k}: {t} vs 1.3 × {s}");
    }
}

#[test]
fn renamed_joints_map_by_convention() {
    let source = humanoid(RigSpec::default());
    let target = humanoid(RigSpec {
        names: Names::Unreal,
        a_pose: true,
        scale: 0.8,
        ..RigSpec::default()
    });
    let bones = HumanoidMap::auto(&target);
    for (bone, name) in [
        (Bone::Hips, "pelvis"),
        (Bone::Spine, "spine_01"),
        (Bone::Chest, "spine_02"),
        (Bone::LeftShoulder, "clavicle_l"),
        (Bone::LeftUpperArm, "upperarm_l"),
        (Bone::RightLowerLeg, "calf_r"),
        (Bone::RightToes, "ball_r"),
    ] {
        assert_eq!(
            bones.get(bone).map(|j| target.name(j)),
            Some(name),
            "{bone}"
        );
    }
    assert_eq!(bones.unmapped(), vec![Bone::UpperChest]);
    let clip = wiggle(&source);
    let out = retargeter(&source, &target)
        .retarget_clip(&clip, &options(RootMotion::Keep, false))
        .expect("retargets");
    let (a, d) = compare(
        &source,
        &target,
        Names::Unreal,
        &clip,
        &out.clip,
        &out.times,
        0.8,
    );
    assert!(a < 1e-5, "world rotations differ by {a} rad");
    assert!(
        d < 1e-5,
        "positions differ from 0.8 × the source's by {d} m"
    );
}

#[test]
fn facing_difference_is_turned() {
    // The target faces −X: the same rig under a root turned −90° about +Y.
    let source = humanoid(RigSpec::default());
    let mut raw = puppetry_rig::RawSkeleton::default();
    let turned = humanoid(RigSpec::default());
    for (j, name) in turned.names().iter().enumerate() {
        let mut rest = turned.rest_pose()[j];
        if turned.parent(puppetry_rig::JointIndex(j as u32)).is_none() {
            rest.rotation = glam::Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
        }
        raw.joints.push(puppetry_rig::RawJoint {
            name: name.clone(),
            parent: turned.parents()[j].map(|p| p.get()),
            rest,
        });
    }
    let target = Skeleton::build(&raw).expect("a tree").0;
    let r = retargeter(&source, &target);
    let clip = wiggle(&source);
    let out = r
        .retarget_clip(&clip, &options(RootMotion::Keep, false))
        .expect("retargets");
    let yaw = glam::Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
    assert!(angle(r.yaw(), yaw) < 1e-5, "{:?}", r.yaw());
    let ws = play(&source, &clip, &out.times);
    let wt = play(&target, &out.clip, &out.times);
    for (fs, ft) in ws.iter().zip(&wt) {
        for name in &PLAIN[..21] {
            let j = joint(&source, name, Names::Plain).get();
            let want = yaw * position(&fs[j]);
            assert!((want - position(&ft[j])).length() < 1e-5, "{name}");
        }
    }
}

/// Foot speed (m/frame) between consecutive frames both planted by construction, worst over
/// both feet.
fn worst_sliding(target: &Skeleton, clip: &puppetry_anim::Clip, times: &[f32]) -> f32 {
    let world = play(target, clip, times);
    let mut worst = 0.0f32;
    for (side, name) in [(0usize, "LeftFoot"), (1, "RightFoot")] {
        let planted = common::stance(times, side);
        let foot = joint(target, name, Names::Plain).get();
        for i in 1..times.len() {
            if planted[i] && planted[i - 1] {
                let v = (position(&world[i][foot]) - position(&world[i - 1][foot])).length();
                worst = worst.max(v);
            }
        }
    }
    worst
}

#[test]
fn foot_ik_stops_the_retargeted_walk_sliding() {
    let source = humanoid(RigSpec::default());
    let clip = walk(&source);
    let fps = common::WALK_FPS;
    // The source itself does not slide: its feet were placed with IK.
    let times = common::times(2.0, fps);
    let source_sliding = worst_sliding(&source, &clip, &times);
    assert!(
        source_sliding < 1e-4,
        "source slides {source_sliding} m/frame"
    );

    let target = humanoid(RigSpec {
        thigh: 1.3,
        shin: 0.8,
        ..RigSpec::default()
    });
    let r = retargeter(&source, &target);
    let opts = |foot_ik| RetargetOptions {
        fps,
        ..options(RootMotion::Keep, foot_ik)
    };
    let plain = r.retarget_clip(&clip, &opts(false)).expect("retargets");
    let fk_sliding = worst_sliding(&target, &plain.clip, &plain.times);
    let fixed = r.retarget_clip(&clip, &opts(true)).expect("retargets");
    let ik_sliding = worst_sliding(&target, &fixed.clip, &fixed.times);
    // Every planted frame was detected as a contact.
    for side in 0..2 {
        let planted = common::stance(&fixed.times, side);
        for (i, (&p, &c)) in planted.iter().zip(&fixed.contacts[side]).enumerate() {
            assert!(
                !p || c,
                "leg {side} frame {i}: planted but no contact found"
            );
        }
    }
    eprintln!(
        "worst foot sliding in contact: FK {fk_sliding} m/frame, foot IK {ik_sliding} m/frame"
    );
    assert!(
        fk_sliding > 2e-3,
        "without foot IK the proportions should make the feet slide (got {fk_sliding} m/frame)"
    );
    assert!(
        ik_sliding < 1e-3,
        "with foot IK the feet slide {ik_sliding} m/frame (FK: {fk_sliding})"
    );
    assert!(fixed.max_foot_error < 1e-4, "{}", fixed.max_foot_error);
}

#[test]
fn in_place_and_extract_root_motion() {
    let source = humanoid(RigSpec::default());
    let clip = walk(&source);
    let target = humanoid(RigSpec {
        scale: 1.3,
        ..RigSpec::default()
    });
    let r = retargeter(&source, &target);
    let run = |m| {
        r.retarget_clip(
            &clip,
            &RetargetOptions {
                fps: 30.0,
                ..options(m, true)
            },
        )
        .expect("retargets")
    };
    let keep = run(RootMotion::Keep);
    let in_place = run(RootMotion::InPlace);
    let extract = run(RootMotion::Extract);
    let hips = joint(&target, "Hips", Names::Plain).get();
    let root = joint(&target, "Root", Names::Plain);
    assert_eq!(extract.root, Some(root));
    let wk = play(&target, &keep.clip, &keep.times);
    let wi = play(&target, &in_place.clip, &in_place.times);
    let we = play(&target, &extract.clip, &extract.times);
    let first = position(&wk[0][hips]);
    for (i, &t) in keep.times.iter().enumerate() {
        // keep: the hips travel 1.3 × 0.8 m/s along +Z.
        let h = position(&wk[i][hips]);
        assert!(
            (h.z - first.z - 1.3 * common::WALK_SPEED * t).abs() < 1e-4,
            "t={t}: {h}"
        );
        // in-place: no horizontal travel, the height still bobs as in keep.
        let p = position(&wi[i][hips]);
        assert!(
            (p.x - first.x).abs() < 1e-5 && (p.z - first.z).abs() < 1e-5,
            "t={t}: {p}"
        );
        assert!((p.y - h.y).abs() < 1e-5);
        // extract: every joint where keep puts it; the root carries the travel and the yaw.
        for j in (0..target.len()).filter(|&j| j != root.get()) {
            let d = (position(&we[i][j]) - position(&wk[i][j])).length();
            assert!(
                d < 1e-4,
                "t={t} joint {}: {d} m from keep",
                target.names()[j]
            );
        }
        let rt = position(&we[i][root.get()]);
        let travel = Vec3::new(h.x - first.x, 0.0, h.z - first.z);
        assert!(
            (rt - travel).length() < 1e-4,
            "t={t}: root at {rt}, hips moved {travel}"
        );
        let yaw = 0.1 * (std::f32::consts::TAU * t).sin();
        let root_yaw = angle(
            rotation(&we[i][root.get()]),
            glam::Quat::from_rotation_y(yaw),
        );
        assert!(root_yaw < 1e-4, "t={t}: root yaw off by {root_yaw}");
    }
}

#[test]
fn bad_requests_are_errors() {
    let source = humanoid(RigSpec::default());
    let nameless = humanoid(RigSpec {
        names: Names::Plain,
        ..RigSpec::default()
    });
    let mut no_hips = HumanoidMap::auto(&nameless);
    no_hips.set(Bone::Hips, None);
    let map = JointMap::new(
        &source,
        &HumanoidMap::auto(&source),
        &nameless,
        &no_hips,
        true,
    );
    assert!(matches!(
        Retargeter::new(&source, &nameless, &map),
        Err(RetargetError::NoHips { side: "target" })
    ));

    let rootless = humanoid(RigSpec {
        root: false,
        ..RigSpec::default()
    });
    let r = retargeter(&source, &rootless);
    let clip = wiggle(&source);
    let e = r
        .retarget_clip(&clip, &options(RootMotion::Extract, false))
        .expect_err("no node above the hips");
    assert_eq!(
        e.to_string(),
        "root motion extract needs a node above the target's hips to carry it, but \"Hips\" is a root; use keep or in-place"
    );
    for fps in [0.0, -1.0, f32::NAN, 5000.0] {
        let e = r
            .retarget_clip(
                &clip,
                &RetargetOptions {
                    fps,
                    ..RetargetOptions::default()
                },
            )
            .expect_err("bad fps");
        assert!(matches!(e, RetargetError::BadFps(_)), "{e}");
    }
    let mut context = RetargetContext::new(&r);
    let mut out = rootless.rest_pose().to_vec();
    let short = vec![puppetry_rig::Transform::IDENTITY; 3];
    assert!(matches!(
        r.retarget_pose(&short, &mut context, &mut out),
        Err(RetargetError::PoseLength { got: 3, .. })
    ));
    let mut nan = source.rest_pose().to_vec();
    nan[2].rotation.x = f32::NAN;
    assert!(matches!(
        r.retarget_pose(&nan, &mut context, &mut out),
        Err(RetargetError::NonFinite { .. })
    ));
}
