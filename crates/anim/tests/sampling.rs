//! Sampling against hand-computed values, a straightforward reference sampler, and the
//! validation of every bad input.

use glam::{DQuat, Quat, Vec3};
use puppetry_anim::{
    Animation, AnimationError, Clip, Interpolation, Property, SamplingContext, SamplingError,
    SamplingJob, Track, WeightsTrack, Wrap,
};
use puppetry_rig::{JointIndex, Transform};

macro_rules! assert_close {
    ($a:expr, $b:expr, $tol:expr) => {{
        let (a, b) = ($a, $b);
        let d = (a - b).abs().max_element();
        assert!(d <= $tol, "{a:?} vs {b:?} differ by {d:e} (tol {:e})", $tol);
    }};
}

fn quat_close(a: Quat, b: Quat, tol: f32) {
    let d = (a - b).length().min((a + b).length());
    assert!(d <= tol, "{a:?} vs {b:?} differ by {d:e}");
}

fn translation(
    joint: u32,
    interpolation: Interpolation,
    times: &[f32],
    values: &[Vec3],
) -> Track<Vec3> {
    Track {
        joint: JointIndex(joint),
        interpolation,
        times: times.to_vec(),
        values: values.to_vec(),
    }
}

fn rotation(
    joint: u32,
    interpolation: Interpolation,
    times: &[f32],
    values: &[Quat],
) -> Track<Quat> {
    Track {
        joint: JointIndex(joint),
        interpolation,
        times: times.to_vec(),
        values: values.to_vec(),
    }
}

fn clip_of(translations: Vec<Track<Vec3>>, rotations: Vec<Track<Quat>>) -> Clip {
    let duration = translations
        .iter()
        .flat_map(|t| t.times.last())
        .chain(rotations.iter().flat_map(|t| t.times.last()))
        .fold(0.0f32, |a, &b| a.max(b));
    Clip {
        name: "test".into(),
        duration,
        translations,
        rotations,
        ..Clip::default()
    }
}

/// Samples the pose of `joints` joints at `t`, from the rest (identity) pose.
fn pose_at(animation: &Animation, ctx: &mut SamplingContext, t: f32, wrap: Wrap) -> Vec<Transform> {
    let mut pose = vec![Transform::IDENTITY; animation.joint_count()];
    animation
        .sample(ctx, t, wrap, &mut pose)
        .expect("valid sampling inputs");
    pose
}

#[test]
fn step_holds_each_key_until_the_next() {
    let v = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
    ];
    let clip = clip_of(
        vec![translation(0, Interpolation::Step, &[0.0, 1.0, 2.0], &v)],
        vec![],
    );
    let anim = Animation::new(&clip, 1).unwrap();
    let mut ctx = SamplingContext::for_animation(&anim);
    for (t, want) in [
        (-1.0, 1.0),
        (0.0, 1.0),
        (0.5, 1.0),
        (0.999, 1.0),
        (1.0, 2.0),
        (1.99, 2.0),
        (2.0, 3.0),
        (7.0, 3.0),
    ] {
        let p = pose_at(&anim, &mut ctx, t, Wrap::Clamp);
        assert_eq!(p[0].translation, Vec3::new(want, 0.0, 0.0), "t = {t}");
    }
}

#[test]
fn linear_translation_and_holding_outside_a_clip_that_starts_late() {
    let clip = clip_of(
        vec![translation(
            0,
            Interpolation::Linear,
            &[1.0, 3.0],
            &[Vec3::ZERO, Vec3::new(2.0, 4.0, 6.0)],
        )],
        vec![],
    );
    let anim = Animation::new(&clip, 1).unwrap();
    let mut ctx = SamplingContext::for_animation(&anim);
    let at = |ctx: &mut SamplingContext, t| pose_at(&anim, ctx, t, Wrap::Clamp)[0].translation;
    assert_close!(at(&mut ctx, 2.0), Vec3::new(1.0, 2.0, 3.0), 1e-6);
    assert_close!(at(&mut ctx, 1.5), Vec3::new(0.5, 1.0, 1.5), 1e-6);
    assert_eq!(
        at(&mut ctx, 0.0),
        Vec3::ZERO,
        "before the first key (t = 1) the first value holds"
    );
    assert_eq!(at(&mut ctx, 0.0417), Vec3::ZERO);
    assert_eq!(
        at(&mut ctx, 4.0),
        Vec3::new(2.0, 4.0, 6.0),
        "after the last key the last value holds"
    );
}

#[test]
fn linear_rotation_is_shortest_path_slerp() {
    let q1 = Quat::from_rotation_z(1.0);
    for second in [q1, -q1] {
        let clip = clip_of(
            vec![],
            vec![rotation(
                0,
                Interpolation::Linear,
                &[0.0, 1.0],
                &[Quat::IDENTITY, second],
            )],
        );
        let anim = Animation::new(&clip, 1).unwrap();
        let mut ctx = SamplingContext::for_animation(&anim);
        for t in [0.0f32, 0.1, 0.25, 0.5, 0.9, 1.0] {
            let got = pose_at(&anim, &mut ctx, t, Wrap::Clamp)[0].rotation;
            quat_close(got, Quat::from_rotation_z(t), 1e-6);
        }
    }
}

#[test]
fn linear_rotation_across_wide_arcs() {
    // 170° and 300° between keys: the quaternions are 85° and 150° apart, beyond the
    // polynomial's direct range; the result must still be the true slerp.
    for degrees in [170.0f32, 300.0] {
        let end = Quat::from_rotation_x(degrees.to_radians());
        let clip = clip_of(
            vec![],
            vec![rotation(
                0,
                Interpolation::Linear,
                &[0.0, 1.0],
                &[Quat::IDENTITY, end],
            )],
        );
        let anim = Animation::new(&clip, 1).unwrap();
        let mut ctx = SamplingContext::for_animation(&anim);
        // Shortest path: 300° forward is 60° backward.
        let span = if degrees > 180.0 {
            degrees - 360.0
        } else {
            degrees
        };
        for t in [0.1f32, 0.3, 0.5, 0.7, 0.95] {
            let got = pose_at(&anim, &mut ctx, t, Wrap::Clamp)[0].rotation;
            quat_close(got, Quat::from_rotation_x((span * t).to_radians()), 1e-6);
        }
    }
}

#[test]
fn cubic_spline_with_tangents_scaled_by_the_key_interval() {
    // Keys at 0 and 2 s: v0 = 0, out0 = (1,0,0); in1 = (2,0,0), v1 = (4,0,0).
    // p = 0.5: s0 = 0.5, s1 = 0.125, s2 = 0.5, s3 = −0.125, dt = 2:
    // 0.125·2·1 + 0.5·4 − 0.125·2·2 = 1.75 (1.875 if the tangents were not scaled).
    // p = 0.25: 0.140625·2 + 0.15625·4 − 0.046875·2·2 = 0.71875.
    let x = |v: f32| Vec3::new(v, 0.0, 0.0);
    let values = [x(9.0), x(0.0), x(1.0), x(2.0), x(4.0), x(-9.0)];
    let clip = clip_of(
        vec![translation(
            0,
            Interpolation::CubicSpline,
            &[0.0, 2.0],
            &values,
        )],
        vec![],
    );
    let anim = Animation::new(&clip, 1).unwrap();
    let mut ctx = SamplingContext::for_animation(&anim);
    let at = |ctx: &mut SamplingContext, t| pose_at(&anim, ctx, t, Wrap::Clamp)[0].translation;
    assert_close!(at(&mut ctx, 1.0), x(1.75), 1e-6);
    assert_close!(at(&mut ctx, 0.5), x(0.71875), 1e-6);
    assert_eq!(
        at(&mut ctx, -1.0),
        x(0.0),
        "before the first key: its value, not a tangent"
    );
    assert_eq!(at(&mut ctx, 0.0), x(0.0));
    assert_eq!(at(&mut ctx, 2.0), x(4.0));
    assert_eq!(at(&mut ctx, 3.0), x(4.0));
}

#[test]
fn cubic_spline_rotation_is_renormalised() {
    // Zero tangents, p = 0.5: 0.5·(identity + rot_z(1)), renormalised = rot_z(0.5).
    let z = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let values = [z, Quat::IDENTITY, z, z, Quat::from_rotation_z(1.0), z];
    let clip = clip_of(
        vec![],
        vec![rotation(
            0,
            Interpolation::CubicSpline,
            &[0.0, 1.0],
            &values,
        )],
    );
    let anim = Animation::new(&clip, 1).unwrap();
    let mut ctx = SamplingContext::for_animation(&anim);
    let q = pose_at(&anim, &mut ctx, 0.5, Wrap::Clamp)[0].rotation;
    assert!((q.length() - 1.0).abs() < 1e-6);
    quat_close(q, Quat::from_rotation_z(0.5), 1e-6);
    // p = 0.25: s0 = 0.84375, s2 = 0.15625 on the two values.
    let q = pose_at(&anim, &mut ctx, 0.25, Wrap::Clamp)[0].rotation;
    let want = (Quat::IDENTITY * 0.84375 + Quat::from_rotation_z(1.0) * 0.15625).normalize();
    quat_close(q, want, 1e-6);
}

#[test]
fn looping_wraps_time_into_the_clip() {
    let clip = clip_of(
        vec![translation(
            0,
            Interpolation::Linear,
            &[0.0, 2.0],
            &[Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0)],
        )],
        vec![],
    );
    let anim = Animation::new(&clip, 1).unwrap();
    assert_eq!(anim.duration(), 2.0);
    let mut ctx = SamplingContext::for_animation(&anim);
    let at = |ctx: &mut SamplingContext, t, w| pose_at(&anim, ctx, t, w)[0].translation.x;
    assert!((at(&mut ctx, 2.5, Wrap::Loop) - 0.5).abs() < 1e-6);
    assert!((at(&mut ctx, 7.25, Wrap::Loop) - 1.25).abs() < 1e-5);
    assert!((at(&mut ctx, -0.5, Wrap::Loop) - 1.5).abs() < 1e-6);
    assert_eq!(at(&mut ctx, 2.5, Wrap::Clamp), 2.0);
    assert_eq!(Wrap::Loop.apply(4.0, 2.0), 0.0);
    assert_eq!(Wrap::Loop.apply(3.0, 0.0), 0.0);
    assert_eq!(Wrap::Clamp.apply(3.0, 2.0), 3.0);
    assert!(Wrap::Loop.apply(-1e-9, 2.0) < 2.0);
}

#[test]
fn joints_and_properties_not_animated_keep_the_output() {
    let clip = clip_of(
        vec![],
        vec![rotation(
            1,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[Quat::IDENTITY, Quat::from_rotation_y(1.0)],
        )],
    );
    let anim = Animation::new(&clip, 3).unwrap();
    assert!(anim.animates(JointIndex(1)) && !anim.animates(JointIndex(0)));
    let mut ctx = SamplingContext::for_animation(&anim);
    let marker = Transform::from_trs(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_x(0.3),
        Vec3::splat(2.0),
    );
    let mut pose = vec![marker; 3];
    anim.sample(&mut ctx, 0.5, Wrap::Clamp, &mut pose).unwrap();
    assert_eq!(pose[0], marker);
    assert_eq!(pose[2], marker);
    assert_eq!(pose[1].translation, marker.translation);
    assert_eq!(pose[1].scale, marker.scale);
    quat_close(pose[1].rotation, Quat::from_rotation_y(0.5), 1e-6);
}

#[test]
fn morph_weights_step_linear_cubic() {
    let weights = |interpolation, values: Vec<f32>| WeightsTrack {
        joint: JointIndex(1),
        interpolation,
        times: vec![0.0, 1.0],
        width: 2,
        values,
    };
    let cases = [
        (
            weights(Interpolation::Linear, vec![0.0, 1.0, 1.0, 0.0]),
            [0.25, 0.75],
        ),
        (
            weights(Interpolation::Step, vec![0.0, 1.0, 1.0, 0.0]),
            [0.0, 1.0],
        ),
        // Cubic, zero tangents, p = 0.25: s0 = 0.84375, s2 = 0.15625.
        (
            weights(
                Interpolation::CubicSpline,
                vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            ),
            [0.15625, 0.84375],
        ),
    ];
    for (track, want) in cases {
        let clip = Clip {
            duration: 1.0,
            weights: vec![track],
            ..Clip::default()
        };
        let anim = Animation::new(&clip, 2).unwrap();
        assert_eq!(
            anim.weight_targets().collect::<Vec<_>>(),
            vec![(JointIndex(1), 2)]
        );
        let mut ctx = SamplingContext::for_animation(&anim);
        let mut pose = vec![Transform::IDENTITY; 2];
        let mut w = vec![Vec::new(), vec![9.0, 9.0]];
        anim.sample_with_weights(&mut ctx, 0.25, Wrap::Clamp, &mut pose, &mut w)
            .unwrap();
        assert!(
            (w[1][0] - want[0]).abs() < 1e-6 && (w[1][1] - want[1]).abs() < 1e-6,
            "{w:?} vs {want:?}"
        );
        // Outside the keys the end values hold.
        anim.sample_with_weights(&mut ctx, 5.0, Wrap::Clamp, &mut pose, &mut w)
            .unwrap();
        let last = &clip.weights[0].values;
        let entries = if clip.weights[0].interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let end = if entries == 3 {
            &last[8..10]
        } else {
            &last[2..4]
        };
        assert_eq!(&w[1][..], end);
    }
}

// ---- cursor correctness against a plain binary-search reference ----

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / ((1u64 << 24) as f32)
    }
}

fn reference_segment(times: &[f32], t: f32) -> (usize, usize, f32) {
    let n = times.len();
    if t <= times[0] {
        return (0, 0, 0.0);
    }
    if t >= times[n - 1] {
        return (n - 1, n - 1, 0.0);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    (k, k + 1, (t - times[k]) / (times[k + 1] - times[k]))
}

fn reference_slerp(a: Quat, b: Quat, t: f32) -> Quat {
    let (a, mut b) = (a.as_dquat(), b.as_dquat());
    let mut d = a.dot(b);
    if d < 0.0 {
        d = -d;
        b = -b;
    }
    let th = d.min(1.0).acos();
    if th < 1e-9 {
        return a.as_quat();
    }
    let t = f64::from(t);
    let q: DQuat = a * (((1.0 - t) * th).sin() / th.sin()) + b * ((t * th).sin() / th.sin());
    q.as_quat()
}

/// A clip over 37 joints (not a multiple of the SIMD width, joints not consecutive),
/// with irregular key times in three groups.
fn random_clip(rng: &mut Rng) -> (Clip, Vec<f32>, Vec<f32>) {
    let mut times_a = vec![0.1f32];
    for _ in 0..60 {
        let last = *times_a.last().unwrap();
        times_a.push(last + 0.01 + rng.next() * 0.1);
    }
    let mut times_b = vec![0.0f32];
    for _ in 0..9 {
        let last = *times_b.last().unwrap();
        times_b.push(last + 0.2 + rng.next());
    }
    let mut clip = Clip::default();
    for j in 0..37u32 {
        let joint = j * 2;
        let q: Vec<Quat> = times_a
            .iter()
            .map(|_| {
                let axis =
                    Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize();
                let q = Quat::from_axis_angle(axis, rng.next() * 2.5);
                if rng.next() < 0.5 { -q } else { q }
            })
            .collect();
        clip.rotations
            .push(rotation(joint, Interpolation::Linear, &times_a, &q));
        let v: Vec<Vec3> = times_b
            .iter()
            .map(|_| Vec3::new(rng.next(), rng.next(), rng.next()))
            .collect();
        clip.translations
            .push(translation(joint, Interpolation::Linear, &times_b, &v));
    }
    clip.duration = times_a.last().unwrap().max(*times_b.last().unwrap());
    (clip, times_a, times_b)
}

fn check_against_reference(clip: &Clip, anim: &Animation, ctx: &mut SamplingContext, t: f32) {
    let pose = pose_at(anim, ctx, t, Wrap::Clamp);
    for track in &clip.rotations {
        let (k0, k1, a) = reference_segment(&track.times, t);
        let want = reference_slerp(track.values[k0], track.values[k1], a);
        let got = pose[track.joint.get()].rotation;
        let d = (got - want).length();
        assert!(
            d < 2e-6,
            "rotation of {} at t = {t}: {got:?} vs {want:?} ({d:e})",
            track.joint
        );
    }
    for track in &clip.translations {
        let (k0, k1, a) = reference_segment(&track.times, t);
        let want = track.values[k0] * (1.0 - a) + track.values[k1] * a;
        assert_close!(pose[track.joint.get()].translation, want, 1e-6);
    }
}

#[test]
fn cursor_forward_backward_and_random_seeks_match_binary_search() {
    let mut rng = Rng(42);
    let (clip, _, _) = random_clip(&mut rng);
    let anim = Animation::new(&clip, 80).unwrap();
    assert_eq!(
        anim.group_count(),
        2,
        "tracks sharing key times share a group"
    );
    let mut ctx = SamplingContext::for_animation(&anim);
    let end = anim.duration() + 0.5;
    // Forward playback at 60 Hz, from before the first key to after the last.
    let mut t = -0.3f32;
    while t < end {
        check_against_reference(&clip, &anim, &mut ctx, t);
        t += 1.0 / 60.0;
    }
    // Backward playback.
    while t > -0.3 {
        check_against_reference(&clip, &anim, &mut ctx, t);
        t -= 1.0 / 90.0;
    }
    // Random seeks, including exact key times.
    for i in 0..3000 {
        let t = if i % 10 == 0 {
            clip.rotations[0].times[i % clip.rotations[0].times.len()]
        } else {
            -0.5 + rng.next() * (end + 1.0)
        };
        check_against_reference(&clip, &anim, &mut ctx, t);
    }
}

#[test]
fn context_rebinds_to_another_animation() {
    let mut rng = Rng(7);
    let (clip_a, _, _) = random_clip(&mut rng);
    let (clip_b, _, _) = random_clip(&mut rng);
    let a = Animation::new(&clip_a, 80).unwrap();
    let b = Animation::new(&clip_b, 80).unwrap();
    let mut ctx = SamplingContext::new(a.cursor_count().max(b.cursor_count()));
    for i in 0..200 {
        let t = i as f32 * 0.037;
        check_against_reference(&clip_a, &a, &mut ctx, t);
        check_against_reference(&clip_b, &b, &mut ctx, 5.0 - t);
    }
    ctx.invalidate();
    check_against_reference(&clip_a, &a, &mut ctx, 1.0);
}

// ---- validation ----

fn simple() -> Clip {
    clip_of(
        vec![translation(
            0,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[Vec3::ZERO, Vec3::ONE],
        )],
        vec![],
    )
}

#[test]
fn sampling_rejects_each_bad_input() {
    let mut clip = simple();
    clip.weights.push(WeightsTrack {
        joint: JointIndex(1),
        interpolation: Interpolation::Linear,
        times: vec![0.0, 1.0],
        width: 3,
        values: vec![0.0; 6],
    });
    let anim = Animation::new(&clip, 2).unwrap();
    assert_eq!(anim.cursor_count(), 2);
    let mut pose = vec![Transform::IDENTITY; 2];

    let mut small = SamplingContext::new(1);
    assert_eq!(
        anim.sample(&mut small, 0.0, Wrap::Clamp, &mut pose),
        Err(SamplingError::ContextTooSmall {
            needed: 2,
            capacity: 1
        })
    );
    let mut ctx = SamplingContext::for_animation(&anim);
    assert_eq!(
        anim.sample(&mut ctx, 0.0, Wrap::Clamp, &mut pose[..1]),
        Err(SamplingError::OutputTooShort { needed: 2, len: 1 })
    );
    assert_eq!(
        anim.sample(&mut ctx, f32::NAN, Wrap::Clamp, &mut pose)
            .map_err(|e| matches!(e, SamplingError::NonFiniteTime { .. })),
        Err(true)
    );
    assert_eq!(
        anim.sample(&mut ctx, f32::INFINITY, Wrap::Loop, &mut pose),
        Err(SamplingError::NonFiniteTime {
            time: f32::INFINITY
        })
    );
    let mut w = vec![Vec::new()];
    assert_eq!(
        anim.sample_with_weights(&mut ctx, 0.0, Wrap::Clamp, &mut pose, &mut w),
        Err(SamplingError::WeightsOutputTooShort { joint: 1, len: 1 })
    );
    let mut w = vec![Vec::new(), vec![0.0; 2]];
    assert_eq!(
        anim.sample_with_weights(&mut ctx, 0.0, Wrap::Clamp, &mut pose, &mut w),
        Err(SamplingError::WeightsTooShort {
            joint: 1,
            width: 3,
            len: 2
        })
    );
    let job = SamplingJob {
        animation: &anim,
        context: &mut ctx,
        time: 0.5,
        wrap: Wrap::Clamp,
        local: &mut pose,
        weights: None,
    };
    assert_eq!(job.validate(), Ok(()));
    assert_eq!(job.run(), Ok(()));
    assert_close!(pose[0].translation, Vec3::splat(0.5), 1e-6);
    // The errors print their values.
    let msg = SamplingError::ContextTooSmall {
        needed: 2,
        capacity: 1,
    }
    .to_string();
    assert!(msg.contains('2') && msg.contains('1'), "{msg}");
}

#[test]
fn building_rejects_each_bad_clip() {
    let t = Property::Translation;
    let mut c = simple();
    c.translations[0].joint = JointIndex(5);
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::JointOutOfRange {
            property: t,
            track: 0,
            joint: 5,
            joint_count: 2
        }
    );

    let mut c = simple();
    c.translations[0].times.clear();
    c.translations[0].values.clear();
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::NoKeys {
            property: t,
            track: 0
        }
    );

    let mut c = simple();
    c.translations[0].times[1] = f32::NAN;
    assert!(matches!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::NonFiniteTime { key: 1, .. }
    ));

    let mut c = simple();
    c.translations[0].times = vec![1.0, 0.5];
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::TimesDecrease {
            property: t,
            track: 0,
            key: 1,
            time: 0.5,
            previous: 1.0
        }
    );

    let mut c = simple();
    c.translations[0].values.pop();
    assert!(matches!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::ValueCount {
            expected: 2,
            found: 1,
            ..
        }
    ));

    let mut c = simple();
    c.translations[0].interpolation = Interpolation::CubicSpline;
    assert!(matches!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::ValueCount {
            expected: 6,
            found: 2,
            ..
        }
    ));

    let mut c = simple();
    c.translations[0].values[1].y = f32::INFINITY;
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::NonFiniteValue {
            property: t,
            track: 0,
            value: 1
        }
    );

    let mut c = simple();
    c.rotations.push(rotation(
        0,
        Interpolation::Linear,
        &[0.0],
        &[Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)],
    ));
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::NonFiniteValue {
            property: Property::Rotation,
            track: 0,
            value: 0
        }
    );

    let mut c = simple();
    c.translations.push(c.translations[0].clone());
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::DuplicateTarget {
            property: t,
            joint: 0,
            first: 0,
            second: 1
        }
    );

    let mut c = simple();
    c.weights.push(WeightsTrack {
        joint: JointIndex(0),
        interpolation: Interpolation::Linear,
        times: vec![0.0],
        width: 0,
        values: vec![],
    });
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::ZeroWidth { track: 0 }
    );
    c.weights[0].width = 2;
    assert!(matches!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::ValueCount {
            property: Property::Weights,
            expected: 2,
            found: 0,
            ..
        }
    ));

    let mut c = simple();
    c.duration = -1.0;
    assert_eq!(
        Animation::new(&c, 2).unwrap_err(),
        AnimationError::BadDuration { duration: -1.0 }
    );

    // Equal key times are accepted (some exporters write them).
    let mut c = simple();
    c.translations[0].times = vec![0.5, 0.5];
    assert!(Animation::new(&c, 2).is_ok());
    let msg = AnimationError::JointOutOfRange {
        property: t,
        track: 3,
        joint: 9,
        joint_count: 4,
    }
    .to_string();
    assert!(
        msg.contains("translation track 3") && msg.contains('9') && msg.contains('4'),
        "{msg}"
    );
}

#[test]
fn duration_covers_the_last_key() {
    let mut c = simple();
    c.duration = 0.25;
    assert_eq!(Animation::new(&c, 2).unwrap().duration(), 1.0);
}
