//! `SampleBlendJob` against two `SamplingJob`s and a `BlendingJob`, on the fused path
//! (clips covering every joint's T, R, S) and the fallback, and its validation.

use glam::{Quat, Vec3};
use puppetry_anim::{
    Animation, BlendError, BlendLayer, BlendingJob, Clip, DEFAULT_THRESHOLD, Interpolation,
    SampleBlendError, SampleBlendJob, SampledLayer, SamplingContext, SamplingError, Track, Wrap,
};
use puppetry_rig::{JointIndex, Transform};

/// A clip animating translation, rotation and scale of each of `n` joints: rotations
/// swing by `amplitude` (wide enough, above ~1.6 rad between keys, to need the arc-halving
/// path), keys at `step` seconds, `mode` interpolation for all three properties.
fn clip(n: u32, phase: f32, amplitude: f32, step: f32, mode: Interpolation) -> Clip {
    let keys = 9;
    let times: Vec<f32> = (0..keys).map(|k| k as f32 * step).collect();
    let per_key = if mode == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    let mut clip = Clip {
        duration: times[keys - 1],
        ..Clip::default()
    };
    for j in 0..n {
        let f = j as f32;
        let axis = Vec3::new(f.sin(), f.cos(), 0.5).normalize();
        let value = |i: usize| {
            let k = (i / per_key) as f32;
            amplitude * (1.7 * k + 0.3 * f + phase).sin()
        };
        let count = keys * per_key;
        clip.rotations.push(Track {
            joint: JointIndex(j),
            interpolation: mode,
            times: times.clone(),
            values: (0..count)
                .map(|i| Quat::from_axis_angle(axis, value(i)))
                .collect(),
        });
        clip.translations.push(Track {
            joint: JointIndex(j),
            interpolation: mode,
            times: times.clone(),
            values: (0..count)
                .map(|i| Vec3::new(value(i), 1.0, 0.5 * value(i)))
                .collect(),
        });
        clip.scales.push(Track {
            joint: JointIndex(j),
            interpolation: mode,
            times: times.clone(),
            values: (0..count)
                .map(|i| Vec3::splat(1.0 + 0.2 * value(i)))
                .collect(),
        });
    }
    clip
}

fn rest(n: usize) -> Vec<Transform> {
    (0..n)
        .map(|j| Transform::from_translation(Vec3::new(0.0, 1.0 + j as f32, 0.0)))
        .collect()
}

/// Two sampling jobs into copies of `rest`, then the blend.
#[allow(clippy::too_many_arguments)]
fn reference(
    a: &Animation,
    ca: &mut SamplingContext,
    b: &Animation,
    cb: &mut SamplingContext,
    time: f32,
    weights: [f32; 2],
    rest: &[Transform],
) -> Vec<Transform> {
    let mut pa = rest.to_vec();
    let mut pb = rest.to_vec();
    a.sample(ca, time, Wrap::Loop, &mut pa).unwrap();
    b.sample(cb, time * 0.7, Wrap::Clamp, &mut pb).unwrap();
    let mut out = vec![Transform::IDENTITY; rest.len()];
    BlendingJob {
        rest,
        layers: &[
            BlendLayer {
                pose: &pa,
                weight: weights[0],
                joint_weights: None,
            },
            BlendLayer {
                pose: &pb,
                weight: weights[1],
                joint_weights: None,
            },
        ],
        additive: &[],
        threshold: DEFAULT_THRESHOLD,
        output: &mut out,
    }
    .run()
    .unwrap();
    out
}

/// Runs the job and the reference over a sweep of times and compares.
fn check(a: &Animation, b: &Animation, n: usize, weights: [f32; 2], tol: f32) {
    let rest = rest(n);
    let (mut ca, mut cb) = (
        SamplingContext::for_animation(a),
        SamplingContext::for_animation(b),
    );
    let (mut ra, mut rb) = (
        SamplingContext::for_animation(a),
        SamplingContext::for_animation(b),
    );
    let mut scratch = vec![Transform::IDENTITY; 2 * n];
    let mut out = vec![Transform::IDENTITY; n];
    for i in 0..300 {
        // Forward playback with a few jumps back (cursor searches).
        let time = if i % 97 == 50 {
            0.1
        } else {
            -0.3 + i as f32 * 0.013
        };
        SampleBlendJob {
            layers: [
                SampledLayer {
                    animation: a,
                    context: &mut ca,
                    time,
                    wrap: Wrap::Loop,
                    weight: weights[0],
                },
                SampledLayer {
                    animation: b,
                    context: &mut cb,
                    time: time * 0.7,
                    wrap: Wrap::Clamp,
                    weight: weights[1],
                },
            ],
            rest: &rest,
            threshold: DEFAULT_THRESHOLD,
            scratch: &mut scratch,
            output: &mut out,
        }
        .run()
        .unwrap();
        let want = reference(a, &mut ra, b, &mut rb, time, weights, &rest);
        for (j, (g, w)) in out.iter().zip(&want).enumerate() {
            let d = (g.translation - w.translation)
                .abs()
                .max_element()
                .max((g.scale - w.scale).abs().max_element())
                .max((g.rotation - w.rotation).length());
            assert!(d <= tol, "t = {time}, joint {j}: {g:?} vs {w:?}");
            assert!((g.rotation.length() - 1.0).abs() < 1e-5);
        }
    }
}

#[test]
fn fused_path_matches_sampling_then_blending() {
    // 21 joints: a block of 16 (AVX-512) or two chunks of 8, then a partial chunk; 28:
    // a partial block of 16; 40: two blocks of 16 and a full chunk of 8.
    for n in [21, 28, 40] {
        for (amplitude, mode) in [
            (0.5, Interpolation::Linear),
            (3.0, Interpolation::Linear),
            (0.8, Interpolation::Step),
        ] {
            let a = Animation::new(&clip(n, 0.0, amplitude, 0.25, mode), n as usize).unwrap();
            let b =
                Animation::new(&clip(n, 1.0, 0.3, 0.4, Interpolation::Linear), n as usize).unwrap();
            for weights in [[0.5, 0.5], [0.2, 1.3], [1.0, 0.05]] {
                // Same kernels, same sums: bit for bit with AVX2 or AVX-512, and the
                // fallback elsewhere.
                check(&a, &b, n as usize, weights, 0.0);
            }
        }
    }
}

#[test]
fn fallback_matches_sampling_then_blending() {
    // CUBICSPLINE keys, a clip that misses joints, a zero weight, weights below the
    // threshold (the rest pose fills in): none of these take the fused path.
    let cubic = Animation::new(&clip(13, 0.0, 0.5, 0.3, Interpolation::CubicSpline), 13).unwrap();
    let linear = Animation::new(&clip(13, 1.0, 0.6, 0.2, Interpolation::Linear), 13).unwrap();
    let partial = Animation::new(&clip(9, 0.5, 0.6, 0.2, Interpolation::Linear), 13).unwrap();
    check(&cubic, &linear, 13, [0.5, 0.5], 0.0);
    check(&linear, &partial, 13, [0.5, 0.5], 0.0);
    check(&linear, &linear, 13, [0.0, 1.0], 0.0);
    check(&linear, &partial, 13, [0.02, 0.03], 0.0);
}

#[test]
fn bad_inputs_are_errors() {
    let n = 4;
    let a = Animation::new(&clip(4, 0.0, 0.5, 0.25, Interpolation::Linear), n).unwrap();
    let rest = rest(n);
    let mut ca = SamplingContext::for_animation(&a);
    let mut cb = SamplingContext::for_animation(&a);
    let mut small = SamplingContext::new(0);
    let mut scratch = vec![Transform::IDENTITY; 2 * n];
    let mut out = vec![Transform::IDENTITY; n];
    let mut run = |weight: f32, time: f32, scratch_len: usize, too_small: bool| {
        SampleBlendJob {
            layers: [
                SampledLayer {
                    animation: &a,
                    context: &mut ca,
                    time,
                    wrap: Wrap::Loop,
                    weight: 0.5,
                },
                SampledLayer {
                    animation: &a,
                    context: if too_small { &mut small } else { &mut cb },
                    time: 0.0,
                    wrap: Wrap::Loop,
                    weight,
                },
            ],
            rest: &rest,
            threshold: DEFAULT_THRESHOLD,
            scratch: &mut scratch[..scratch_len],
            output: &mut out,
        }
        .run()
    };
    assert_eq!(run(0.5, 0.3, 2 * n, false), Ok(()));
    assert_eq!(
        run(0.5, 0.3, 2 * n, true),
        Err(SampleBlendError::Sampling {
            layer: 1,
            source: SamplingError::ContextTooSmall {
                needed: a.cursor_count(),
                capacity: 0
            }
        })
    );
    assert!(matches!(
        run(0.5, f32::NAN, 2 * n, false),
        Err(SampleBlendError::Sampling {
            layer: 0,
            source: SamplingError::NonFiniteTime { .. }
        })
    ));
    assert_eq!(
        run(-1.0, 0.3, 2 * n, false),
        Err(SampleBlendError::Blend(BlendError::BadWeight {
            kind: "blend",
            layer: 1,
            weight: -1.0
        }))
    );
    assert_eq!(
        run(0.5, 0.3, 2 * n - 1, false),
        Err(SampleBlendError::ScratchTooShort {
            needed: 2 * n,
            len: 2 * n - 1
        })
    );
}
