//! Blending, additive layers, masks and cross-fades against hand-computed values, and the
//! validation of every bad input.

use glam::{Quat, Vec3};
use puppetry_anim::{
    AdditiveLayer, BlendError, BlendLayer, BlendingJob, CrossFade, DEFAULT_THRESHOLD,
    PoseLengthError, additive_delta, lerp_poses, set_subtree_weight, subtree_mask,
};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};

fn quat_close(a: Quat, b: Quat, tol: f32) {
    let d = (a - b).length().min((a + b).length());
    assert!(d <= tol, "{a:?} vs {b:?} differ by {d:e}");
}

fn vec_close(a: Vec3, b: Vec3, tol: f32) {
    let d = (a - b).abs().max_element();
    assert!(d <= tol, "{a:?} vs {b:?} differ by {d:e}");
}

fn tr(t: Vec3, angle_z: f32, s: Vec3) -> Transform {
    Transform::from_trs(t, Quat::from_rotation_z(angle_z), s)
}

fn blend(
    rest: &[Transform],
    layers: &[BlendLayer<'_>],
    additive: &[AdditiveLayer<'_>],
) -> Vec<Transform> {
    let mut out = vec![Transform::IDENTITY; rest.len()];
    BlendingJob {
        rest,
        layers,
        additive,
        threshold: DEFAULT_THRESHOLD,
        output: &mut out,
    }
    .run()
    .expect("valid blending inputs");
    out
}

fn layer(pose: &[Transform], weight: f32) -> BlendLayer<'_> {
    BlendLayer {
        pose,
        weight,
        joint_weights: None,
    }
}

#[test]
fn weighted_blend_normalises_the_weights() {
    let rest = vec![Transform::IDENTITY; 2];
    let a = vec![tr(Vec3::new(0.0, 0.0, 0.0), 0.0, Vec3::ONE); 2];
    let b = vec![tr(Vec3::new(4.0, 8.0, 0.0), 1.0, Vec3::splat(3.0)); 2];
    // 50/50: the midpoint; nlerp of two rotations at equal weight is the slerp midpoint.
    let out = blend(&rest, &[layer(&a, 0.5), layer(&b, 0.5)], &[]);
    vec_close(out[0].translation, Vec3::new(2.0, 4.0, 0.0), 1e-6);
    vec_close(out[0].scale, Vec3::splat(2.0), 1e-6);
    quat_close(out[0].rotation, Quat::from_rotation_z(0.5), 1e-6);
    // Weights 1 and 3 act as 0.25 / 0.75.
    let out = blend(&rest, &[layer(&a, 1.0), layer(&b, 3.0)], &[]);
    vec_close(out[1].translation, Vec3::new(3.0, 6.0, 0.0), 1e-6);
    vec_close(out[1].scale, Vec3::splat(2.5), 1e-6);
    let want = (Quat::IDENTITY * 0.25 + Quat::from_rotation_z(1.0) * 0.75).normalize();
    quat_close(out[1].rotation, want, 1e-6);
    // Three layers.
    let c = vec![tr(Vec3::new(0.0, 0.0, 9.0), -1.0, Vec3::ONE); 2];
    let out = blend(
        &rest,
        &[layer(&a, 1.0), layer(&b, 1.0), layer(&c, 1.0)],
        &[],
    );
    vec_close(
        out[0].translation,
        Vec3::new(4.0 / 3.0, 8.0 / 3.0, 3.0),
        1e-6,
    );
    quat_close(out[0].rotation, Quat::IDENTITY, 1e-6);
}

#[test]
fn hemisphere_alignment_blends_q_and_minus_q_alike() {
    let rest = vec![Transform::IDENTITY];
    let a = vec![tr(Vec3::ZERO, 0.2, Vec3::ONE)];
    let b = vec![tr(Vec3::ZERO, 0.8, Vec3::ONE)];
    let mut b_neg = b.clone();
    b_neg[0].rotation = -b_neg[0].rotation;
    for (wa, wb) in [(0.5, 0.5), (0.2, 0.8), (0.9, 0.1)] {
        let p = blend(&rest, &[layer(&a, wa), layer(&b, wb)], &[]);
        let n = blend(&rest, &[layer(&a, wa), layer(&b_neg, wb)], &[]);
        quat_close(p[0].rotation, n[0].rotation, 1e-6);
    }
    let n = blend(&rest, &[layer(&a, 0.5), layer(&b_neg, 0.5)], &[]);
    quat_close(n[0].rotation, Quat::from_rotation_z(0.5), 1e-6);
}

#[test]
fn zero_total_weight_gives_the_rest_pose_and_low_weight_fades_to_it() {
    let rest = vec![tr(Vec3::new(1.0, 2.0, 3.0), 0.4, Vec3::splat(2.0))];
    let a = vec![tr(Vec3::new(-1.0, 0.0, 0.0), -0.4, Vec3::ONE)];
    let out = blend(&rest, &[layer(&a, 0.0)], &[]);
    vec_close(out[0].translation, rest[0].translation, 1e-6);
    vec_close(out[0].scale, rest[0].scale, 1e-6);
    quat_close(out[0].rotation, rest[0].rotation, 1e-6);
    let out = blend(&rest, &[], &[]);
    vec_close(out[0].translation, rest[0].translation, 1e-6);
    // Weight 0.05 below the threshold 0.1: the rest pose fills in the other 0.05.
    let out = blend(&rest, &[layer(&a, 0.05)], &[]);
    vec_close(out[0].translation, Vec3::new(0.0, 1.0, 1.5), 1e-6);
    quat_close(out[0].rotation, Quat::IDENTITY, 1e-6);
}

#[test]
fn masks_weight_layers_per_joint() {
    let rest = vec![Transform::IDENTITY; 3];
    let a = vec![Transform::from_translation(Vec3::new(0.0, 0.0, 0.0)); 3];
    let b = vec![Transform::from_translation(Vec3::new(2.0, 0.0, 0.0)); 3];
    let mask = [0.0, 1.0, 0.5];
    let out = blend(
        &rest,
        &[
            layer(&a, 1.0),
            BlendLayer {
                pose: &b,
                weight: 1.0,
                joint_weights: Some(&mask),
            },
        ],
        &[],
    );
    vec_close(out[0].translation, Vec3::ZERO, 1e-6);
    vec_close(out[1].translation, Vec3::new(1.0, 0.0, 0.0), 1e-6);
    vec_close(out[2].translation, Vec3::new(2.0 / 3.0, 0.0, 0.0), 1e-6);
}

fn small_skeleton() -> Skeleton {
    // 0 root ─┬─ 1 spine ── 2 head
    //         └─ 3 leg
    let j = |name: &str, parent| RawJoint {
        name: name.into(),
        parent,
        rest: Transform::IDENTITY,
    };
    let raw = RawSkeleton {
        joints: vec![
            j("root", None),
            j("spine", Some(0)),
            j("head", Some(1)),
            j("leg", Some(0)),
        ],
    };
    Skeleton::build(&raw).unwrap().0
}

#[test]
fn subtree_masks() {
    let skeleton = small_skeleton();
    let spine = skeleton.find("spine").unwrap();
    let head = skeleton.find("head").unwrap();
    let mut mask = subtree_mask(&skeleton, spine, 1.0);
    let by_name = |mask: &[f32], name: &str| mask[skeleton.find(name).unwrap().get()];
    assert_eq!(
        ["root", "spine", "head", "leg"].map(|n| by_name(&mask, n)),
        [0.0, 1.0, 1.0, 0.0]
    );
    set_subtree_weight(&mut mask, &skeleton, head, 0.5);
    assert_eq!(
        ["root", "spine", "head", "leg"].map(|n| by_name(&mask, n)),
        [0.0, 1.0, 0.5, 0.0]
    );
    assert_eq!(subtree_mask(&skeleton, JointIndex(0), 0.25), vec![0.25; 4]);
}

#[test]
fn additive_layers_apply_the_delta_from_a_reference() {
    let reference = vec![tr(Vec3::new(1.0, 0.0, 0.0), 0.3, Vec3::splat(2.0))];
    let pose = vec![tr(Vec3::new(1.5, 1.0, 0.0), 1.3, Vec3::new(4.0, 2.0, 1.0))];
    let mut delta = vec![Transform::IDENTITY];
    additive_delta(&reference, &pose, &mut delta).unwrap();
    vec_close(delta[0].translation, Vec3::new(0.5, 1.0, 0.0), 1e-6);
    quat_close(delta[0].rotation, Quat::from_rotation_z(1.0), 1e-6);
    vec_close(delta[0].scale, Vec3::new(2.0, 1.0, 0.5), 1e-6);

    let base = vec![tr(Vec3::new(0.0, 0.0, 5.0), -0.2, Vec3::ONE)];
    let add = |w: f32| {
        blend(
            &base,
            &[layer(&base, 1.0)],
            &[AdditiveLayer {
                delta: &delta,
                weight: w,
                joint_weights: None,
            }],
        )[0]
    };
    let full = add(1.0);
    vec_close(full.translation, Vec3::new(0.5, 1.0, 5.0), 1e-6);
    quat_close(full.rotation, Quat::from_rotation_z(0.8), 1e-6);
    vec_close(full.scale, Vec3::new(2.0, 1.0, 0.5), 1e-6);
    // Half weight: half the translation, half the angle (nlerp(I, rot_z(1), ½) = rot_z(½)).
    let half = add(0.5);
    vec_close(half.translation, Vec3::new(0.25, 0.5, 5.0), 1e-6);
    quat_close(half.rotation, Quat::from_rotation_z(0.3), 1e-6);
    vec_close(half.scale, Vec3::new(1.5, 1.0, 0.75), 1e-6);
    // Negative weight subtracts.
    let neg = add(-1.0);
    vec_close(neg.translation, Vec3::new(-0.5, -1.0, 5.0), 1e-6);
    quat_close(neg.rotation, Quat::from_rotation_z(-1.2), 1e-6);
    // A delta of a pose with itself is the identity and changes nothing.
    let mut same = vec![Transform::IDENTITY];
    additive_delta(&pose, &pose, &mut same).unwrap();
    quat_close(same[0].rotation, Quat::IDENTITY, 1e-6);
    assert_eq!(same[0].translation, Vec3::ZERO);
    assert_eq!(same[0].scale, Vec3::ONE);
    // Masked additive layer: joint weight 0 leaves the joint alone.
    let out = blend(
        &base,
        &[layer(&base, 1.0)],
        &[AdditiveLayer {
            delta: &delta,
            weight: 1.0,
            joint_weights: Some(&[0.0]),
        }],
    );
    vec_close(out[0].translation, base[0].translation, 1e-6);
}

#[test]
fn lerp_poses_slerps_rotations() {
    let a = vec![tr(Vec3::ZERO, 0.0, Vec3::ONE)];
    let b = vec![tr(Vec3::new(2.0, 0.0, 0.0), 2.0, Vec3::splat(3.0))];
    let mut out = vec![Transform::IDENTITY];
    lerp_poses(&a, &b, 0.25, &mut out).unwrap();
    vec_close(out[0].translation, Vec3::new(0.5, 0.0, 0.0), 1e-6);
    vec_close(out[0].scale, Vec3::splat(1.5), 1e-6);
    quat_close(out[0].rotation, Quat::from_rotation_z(0.5), 1e-6);
    assert_eq!(
        lerp_poses(&a, &[], 0.5, &mut out),
        Err(PoseLengthError::Mismatch { a: 1, b: 0, out: 1 })
    );
    assert!(additive_delta(&a, &b, &mut []).is_err());
}

#[test]
fn cross_fade_weights() {
    let fade = CrossFade::new(1.0, 2.0);
    assert_eq!(fade.weights(0.0), (1.0, 0.0));
    assert_eq!(fade.weights(1.0), (1.0, 0.0));
    assert_eq!(fade.weights(2.0), (0.5, 0.5));
    assert_eq!(fade.weights(2.5), (0.25, 0.75));
    assert_eq!(fade.weights(3.0), (0.0, 1.0));
    assert_eq!(fade.weights(10.0), (0.0, 1.0));
    assert!(!fade.is_finished(2.9) && fade.is_finished(3.0));
    let cut = CrossFade::new(1.0, 0.0);
    assert_eq!(cut.weights(0.5), (1.0, 0.0));
    assert_eq!(cut.weights(1.0), (0.0, 1.0));
    assert_eq!(fade.weights(f32::NAN), (1.0, 0.0));
    // Driving a blend: halfway through, the pose is the midpoint.
    let rest = vec![Transform::IDENTITY];
    let a = vec![Transform::from_translation(Vec3::ZERO)];
    let b = vec![Transform::from_translation(Vec3::new(0.0, 2.0, 0.0))];
    let (wa, wb) = fade.weights(2.0);
    let out = blend(&rest, &[layer(&a, wa), layer(&b, wb)], &[]);
    vec_close(out[0].translation, Vec3::new(0.0, 1.0, 0.0), 1e-6);
}

#[test]
fn blending_rejects_each_bad_input() {
    let rest = vec![Transform::IDENTITY; 2];
    let ok = vec![Transform::IDENTITY; 2];
    let short = vec![Transform::IDENTITY; 1];
    let run = |layers: &[BlendLayer<'_>],
               additive: &[AdditiveLayer<'_>],
               threshold: f32,
               out_len: usize| {
        let mut out = vec![Transform::IDENTITY; out_len];
        BlendingJob {
            rest: &rest,
            layers,
            additive,
            threshold,
            output: &mut out,
        }
        .run()
    };
    assert_eq!(
        run(&[], &[], 0.1, 1),
        Err(BlendError::OutputTooShort { needed: 2, len: 1 })
    );
    assert_eq!(
        run(&[], &[], 0.0, 2),
        Err(BlendError::BadThreshold { threshold: 0.0 })
    );
    assert!(matches!(
        run(&[], &[], f32::NAN, 2),
        Err(BlendError::BadThreshold { .. })
    ));
    assert_eq!(
        run(&[layer(&short, 1.0)], &[], 0.1, 2),
        Err(BlendError::LayerTooShort {
            kind: "blend",
            layer: 0,
            needed: 2,
            len: 1
        })
    );
    assert_eq!(
        run(&[layer(&ok, 1.0), layer(&ok, -1.0)], &[], 0.1, 2),
        Err(BlendError::BadWeight {
            kind: "blend",
            layer: 1,
            weight: -1.0
        })
    );
    assert!(matches!(
        run(&[layer(&ok, f32::NAN)], &[], 0.1, 2),
        Err(BlendError::BadWeight { layer: 0, .. })
    ));
    let mask1 = [1.0];
    assert_eq!(
        run(
            &[BlendLayer {
                pose: &ok,
                weight: 1.0,
                joint_weights: Some(&mask1)
            }],
            &[],
            0.1,
            2
        ),
        Err(BlendError::MaskTooShort {
            kind: "blend",
            layer: 0,
            needed: 2,
            len: 1
        })
    );
    let bad_mask = [1.0, 1.5];
    assert_eq!(
        run(
            &[BlendLayer {
                pose: &ok,
                weight: 1.0,
                joint_weights: Some(&bad_mask)
            }],
            &[],
            0.1,
            2
        ),
        Err(BlendError::BadMaskWeight {
            kind: "blend",
            layer: 0,
            joint: 1,
            weight: 1.5
        })
    );
    let additive = |delta, weight, joint_weights| AdditiveLayer {
        delta,
        weight,
        joint_weights,
    };
    assert_eq!(
        run(&[], &[additive(&short, 1.0, None)], 0.1, 2),
        Err(BlendError::LayerTooShort {
            kind: "additive",
            layer: 0,
            needed: 2,
            len: 1
        })
    );
    assert_eq!(
        run(&[], &[additive(&ok, 2.0, None)], 0.1, 2),
        Err(BlendError::BadWeight {
            kind: "additive",
            layer: 0,
            weight: 2.0
        })
    );
    let nan_mask = [0.0, f32::NAN];
    assert!(matches!(
        run(&[], &[additive(&ok, 1.0, Some(&nan_mask))], 0.1, 2),
        Err(BlendError::BadMaskWeight {
            kind: "additive",
            joint: 1,
            ..
        })
    ));
    assert_eq!(
        run(&[layer(&ok, 1.0)], &[additive(&ok, -1.0, None)], 0.1, 2),
        Ok(())
    );
    let msg = BlendError::LayerTooShort {
        kind: "blend",
        layer: 3,
        needed: 20,
        len: 7,
    }
    .to_string();
    assert!(
        msg.contains('3') && msg.contains("20") && msg.contains('7'),
        "{msg}"
    );
}
