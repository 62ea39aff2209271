//! The fused sample + blend (`SampleBlendJob` on clips that cover every joint) in each
//! kernel family that reaches it, forced one by one: every family against sampling then
//! blending (the same sums, so bit for bit), and against the other families (the AVX-512
//! blocks do the AVX2 chunks' operations lane for lane). Prints which families it
//! checked and fails where the CPU has AVX2 or AVX-512 and that family was not checked.
//!
//! The scalar family does not reach these kernels: the sampling and blending jobs pick
//! their AVX2 builds by CPU detection, so forcing `scalar` still runs AVX2 here (the
//! portable paths run on CPUs without AVX2).

use glam::{Quat, Vec3};
use puppetry_anim::{
    Animation, BlendLayer, BlendingJob, Clip, DEFAULT_THRESHOLD, Interpolation, SampleBlendJob,
    SampledLayer, SamplingContext, Track, Wrap,
};
use puppetry_rig::skinning::KernelFamily;
use puppetry_rig::{JointIndex, Transform};

/// `n` joints with LINEAR translation, rotation and scale keys every `step` seconds; the
/// rotations swing by `amplitude` (3.0 needs the wide-arc path).
fn clip(n: u32, phase: f32, amplitude: f32, step: f32) -> Clip {
    let times: Vec<f32> = (0..9).map(|k| k as f32 * step).collect();
    let mut clip = Clip {
        duration: times[8],
        ..Clip::default()
    };
    for j in 0..n {
        let f = j as f32;
        let axis = Vec3::new(f.sin(), f.cos(), 0.5).normalize();
        let value = |k: usize| amplitude * (1.7 * k as f32 + 0.3 * f + phase).sin();
        clip.rotations.push(track(
            j,
            &times,
            (0..9)
                .map(|k| Quat::from_axis_angle(axis, value(k)))
                .collect(),
        ));
        clip.translations.push(track(
            j,
            &times,
            (0..9)
                .map(|k| Vec3::new(value(k), 1.0, 0.5 * value(k)))
                .collect(),
        ));
        clip.scales.push(track(
            j,
            &times,
            (0..9).map(|k| Vec3::splat(1.0 + 0.2 * value(k))).collect(),
        ));
    }
    clip
}

/// A LINEAR track of joint `j`.
fn track<T>(j: u32, times: &[f32], values: Vec<T>) -> Track<T> {
    Track {
        joint: JointIndex(j),
        interpolation: Interpolation::Linear,
        times: times.to_vec(),
        values,
    }
}

/// Poses of the fused job and of sampling then blending, at 120 times.
fn run(
    a: &Animation,
    b: &Animation,
    n: usize,
    weights: [f32; 2],
) -> Vec<(Vec<Transform>, Vec<Transform>)> {
    let rest: Vec<Transform> = (0..n)
        .map(|j| Transform::from_translation(Vec3::new(0.0, 1.0 + j as f32, 0.0)))
        .collect();
    let (mut ca, mut cb) = (
        SamplingContext::for_animation(a),
        SamplingContext::for_animation(b),
    );
    let (mut ra, mut rb) = (
        SamplingContext::for_animation(a),
        SamplingContext::for_animation(b),
    );
    let mut scratch = vec![Transform::IDENTITY; 2 * n];
    (0..120)
        .map(|i| {
            let time = -0.3 + i as f32 * 0.029;
            let mut fused = vec![Transform::IDENTITY; n];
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
                output: &mut fused,
            }
            .run()
            .expect("valid inputs");
            let (mut pa, mut pb) = (rest.clone(), rest.clone());
            a.sample(&mut ra, time, Wrap::Loop, &mut pa)
                .expect("valid inputs");
            b.sample(&mut rb, time * 0.7, Wrap::Clamp, &mut pb)
                .expect("valid inputs");
            let mut separate = vec![Transform::IDENTITY; n];
            let layer = |pose, weight| BlendLayer {
                pose,
                weight,
                joint_weights: None,
            };
            BlendingJob {
                rest: &rest,
                layers: &[layer(&pa, weights[0]), layer(&pb, weights[1])],
                additive: &[],
                threshold: DEFAULT_THRESHOLD,
                output: &mut separate,
            }
            .run()
            .expect("valid inputs");
            (fused, separate)
        })
        .collect()
}

/// The families whose kernels the fused job can run on this CPU, found independently of
/// `KernelFamily`.
fn families_the_cpu_has() -> Vec<KernelFamily> {
    let mut expected = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        if avx2 {
            expected.push(KernelFamily::Avx2);
        }
        if avx2
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512bw")
            && std::is_x86_feature_detected!("avx512dq")
        {
            expected.push(KernelFamily::Avx512);
        }
    }
    expected
}

#[test]
fn every_family_of_the_fused_sample_blend_gives_the_same_bits() {
    let mut checked = Vec::new();
    // 21 joints: a block of 16 and a partial chunk; 40: two blocks of 16 and a chunk.
    for n in [21u32, 40] {
        for amplitude in [0.5, 3.0] {
            let a = Animation::new(&clip(n, 0.0, amplitude, 0.25), n as usize).expect("builds");
            let b = Animation::new(&clip(n, 1.0, 0.3, 0.4), n as usize).expect("builds");
            for weights in [[0.5, 0.5], [0.2, 1.3]] {
                let mut first: Option<(KernelFamily, Vec<_>)> = None;
                for family in KernelFamily::supported().filter(|&f| f >= KernelFamily::Avx2) {
                    let poses = family
                        .force_on_this_thread(|| run(&a, &b, n as usize, weights))
                        .expect("a supported family");
                    for (i, (fused, separate)) in poses.iter().enumerate() {
                        assert_eq!(
                            fused, separate,
                            "{family} n={n} amplitude {amplitude} frame {i}"
                        );
                    }
                    match &first {
                        Some((other, theirs)) => assert!(
                            &poses == theirs,
                            "{family} and {other} differ (n={n}, amplitude {amplitude})"
                        ),
                        None => first = Some((family, poses)),
                    }
                    if !checked.contains(&family) {
                        checked.push(family);
                    }
                }
            }
        }
    }
    println!(
        "fused sample+blend families checked: {}; scalar: not selectable in puppetry-anim \
         (its jobs pick AVX2 by CPU detection)",
        if checked.is_empty() {
            "none (no AVX2 on this CPU)".to_owned()
        } else {
            checked
                .iter()
                .map(|f| f.name())
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    assert_eq!(
        checked,
        families_the_cpu_has(),
        "families checked vs the CPU's"
    );
}
