//! The `procN` workloads of `../shared/BENCHMARKS.md`: N joints in a binary tree,
//! clip A (and B) sampled, optionally blended 50/50, then local→model, one frame per
//! iteration at 60 Hz looping over the 2 s clip. Reported in joints per second. The
//! `proc{N}-parts/sample2+blend fused/{family}` rows force each kernel family the CPU
//! has (see `KernelFamily`); the others run the family `PUPPETRY_SIMD` or the CPU picks.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use puppetry_anim::{
    Animation, BlendLayer, BlendingJob, Clip, DEFAULT_THRESHOLD, Interpolation, SampleBlendJob,
    SampledLayer, SamplingContext, Track, Wrap,
};
use puppetry_rig::glam::{Mat4, Quat, Vec3};
use puppetry_rig::skinning::KernelFamily;
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform, local_to_model};
use std::f32::consts::PI;
use std::hint::black_box;

/// The procN skeleton: parent(i) = (i − 1) / 2, rest translation (0, 1, 0).
fn skeleton(n: usize) -> (Skeleton, Vec<JointIndex>) {
    let raw = RawSkeleton {
        joints: (0..n)
            .map(|i| RawJoint {
                name: format!("j{i}"),
                parent: (i > 0).then(|| (i - 1) / 2),
                rest: Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
            })
            .collect(),
    };
    Skeleton::build(&raw).expect("the procN tree is a valid skeleton")
}

/// Clip A (`phase` 0, `amplitude` 0.5) or B (`phase` 1, `amplitude` 0.3).
fn clip(joints: &[JointIndex], phase: f32, amplitude: f32) -> Clip {
    let times: Vec<f32> = (0..61).map(|k| k as f32 / 30.0).collect();
    let mut clip = Clip {
        name: "proc".into(),
        duration: 2.0,
        ..Clip::default()
    };
    for (i, &joint) in joints.iter().enumerate() {
        let fi = i as f32;
        let axis = Vec3::new(fi.sin(), fi.cos(), 0.5).normalize();
        clip.rotations.push(Track {
            joint,
            interpolation: Interpolation::Linear,
            times: times.clone(),
            values: times
                .iter()
                .map(|&t| {
                    Quat::from_axis_angle(axis, amplitude * (PI * t + 0.1 * fi + phase).sin())
                })
                .collect(),
        });
        clip.translations.push(Track {
            joint,
            interpolation: Interpolation::Linear,
            times: vec![0.0, 2.0],
            values: vec![Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.1, 0.0)],
        });
        clip.scales.push(Track {
            joint,
            interpolation: Interpolation::Linear,
            times: vec![0.0],
            values: vec![Vec3::ONE],
        });
    }
    clip
}

/// One character's buffers and cursors.
struct Character {
    ctx_a: SamplingContext,
    ctx_b: SamplingContext,
    pose_a: Vec<Transform>,
    pose_b: Vec<Transform>,
    pose: Vec<Transform>,
    scratch: Vec<Transform>,
    model: Vec<Mat4>,
    time: f32,
}

impl Character {
    fn new(skeleton: &Skeleton, a: &Animation, b: &Animation) -> Self {
        let rest = skeleton.rest_pose().to_vec();
        Self {
            ctx_a: SamplingContext::for_animation(a),
            ctx_b: SamplingContext::for_animation(b),
            pose_a: rest.clone(),
            pose_b: rest.clone(),
            scratch: vec![Transform::IDENTITY; 2 * rest.len()],
            pose: rest,
            model: vec![Mat4::IDENTITY; skeleton.len()],
            time: 0.0,
        }
    }

    fn sample1(&mut self, skeleton: &Skeleton, a: &Animation) {
        self.time += 1.0 / 60.0;
        a.sample(&mut self.ctx_a, self.time, Wrap::Loop, &mut self.pose_a)
            .expect("valid sampling inputs");
        local_to_model(skeleton, &self.pose_a, &mut self.model);
    }

    fn sample2(&mut self, skeleton: &Skeleton, a: &Animation, b: &Animation) {
        self.time += 1.0 / 60.0;
        a.sample(&mut self.ctx_a, self.time, Wrap::Loop, &mut self.pose_a)
            .expect("valid sampling inputs");
        b.sample(&mut self.ctx_b, self.time, Wrap::Loop, &mut self.pose_b)
            .expect("valid sampling inputs");
        BlendingJob {
            rest: skeleton.rest_pose(),
            layers: &[
                BlendLayer {
                    pose: &self.pose_a,
                    weight: 0.5,
                    joint_weights: None,
                },
                BlendLayer {
                    pose: &self.pose_b,
                    weight: 0.5,
                    joint_weights: None,
                },
            ],
            additive: &[],
            threshold: DEFAULT_THRESHOLD,
            output: &mut self.pose,
        }
        .run()
        .expect("valid blending inputs");
        local_to_model(skeleton, &self.pose, &mut self.model);
    }

    /// `sample2` through the one-pass [`SampleBlendJob`].
    fn sample2_fused(&mut self, skeleton: &Skeleton, a: &Animation, b: &Animation) {
        self.time += 1.0 / 60.0;
        self.sample_blend(skeleton, a, b);
        local_to_model(skeleton, &self.pose, &mut self.model);
    }

    fn sample_blend(&mut self, skeleton: &Skeleton, a: &Animation, b: &Animation) {
        SampleBlendJob {
            layers: [
                SampledLayer {
                    animation: a,
                    context: &mut self.ctx_a,
                    time: self.time,
                    wrap: Wrap::Loop,
                    weight: 0.5,
                },
                SampledLayer {
                    animation: b,
                    context: &mut self.ctx_b,
                    time: self.time,
                    wrap: Wrap::Loop,
                    weight: 0.5,
                },
            ],
            rest: skeleton.rest_pose(),
            threshold: DEFAULT_THRESHOLD,
            scratch: &mut self.scratch,
            output: &mut self.pose,
        }
        .run()
        .expect("valid inputs");
    }
}

fn bench(c: &mut Criterion) {
    for n in [64usize, 256, 1024] {
        let (skeleton, raw_to_joint) = skeleton(n);
        let a = Animation::new(&clip(&raw_to_joint, 0.0, 0.5), n).expect("clip A builds");
        let b = Animation::new(&clip(&raw_to_joint, 1.0, 0.3), n).expect("clip B builds");

        let mut group = c.benchmark_group(format!("proc{n}"));
        group.throughput(Throughput::Elements(n as u64));
        let mut one = Character::new(&skeleton, &a, &b);
        group.bench_function("sample1+L2M", |bench| {
            bench.iter(|| {
                one.sample1(&skeleton, &a);
                black_box(&one.model);
            });
        });
        group.bench_function("sample2+blend+L2M", |bench| {
            bench.iter(|| {
                one.sample2(&skeleton, &a, &b);
                black_box(&one.model);
            });
        });
        group.bench_function("sample2+blend+L2M fused", |bench| {
            bench.iter(|| {
                one.sample2_fused(&skeleton, &a, &b);
                black_box(&one.model);
            });
        });
        group.throughput(Throughput::Elements(100 * n as u64));
        let mut crowd: Vec<Character> = (0..100)
            .map(|k| {
                let mut ch = Character::new(&skeleton, &a, &b);
                ch.time = k as f32 * 0.013;
                ch
            })
            .collect();
        group.bench_function("sample1+L2M x100", |bench| {
            bench.iter(|| {
                for ch in &mut crowd {
                    ch.sample1(&skeleton, &a);
                }
                black_box(&crowd[0].model);
            });
        });
        group.bench_function("sample2+blend+L2M x100", |bench| {
            bench.iter(|| {
                for ch in &mut crowd {
                    ch.sample2(&skeleton, &a, &b);
                }
                black_box(&crowd[0].model);
            });
        });
        group.bench_function("sample2+blend+L2M fused x100", |bench| {
            bench.iter(|| {
                for ch in &mut crowd {
                    ch.sample2_fused(&skeleton, &a, &b);
                }
                black_box(&crowd[0].model);
            });
        });
        group.finish();

        // The parts of one sample2+blend+L2M frame, for profiling.
        let mut group = c.benchmark_group(format!("proc{n}-parts"));
        group.throughput(Throughput::Elements(n as u64));
        let mut ch = Character::new(&skeleton, &a, &b);
        group.bench_function("sample", |bench| {
            bench.iter(|| {
                ch.time += 1.0 / 60.0;
                a.sample(&mut ch.ctx_a, ch.time, Wrap::Loop, &mut ch.pose_a)
                    .expect("valid sampling inputs");
                black_box(&ch.pose_a);
            });
        });
        group.bench_function("blend", |bench| {
            bench.iter(|| {
                BlendingJob {
                    rest: skeleton.rest_pose(),
                    layers: &[
                        BlendLayer {
                            pose: &ch.pose_a,
                            weight: 0.5,
                            joint_weights: None,
                        },
                        BlendLayer {
                            pose: &ch.pose_b,
                            weight: 0.5,
                            joint_weights: None,
                        },
                    ],
                    additive: &[],
                    threshold: DEFAULT_THRESHOLD,
                    output: &mut ch.pose,
                }
                .run()
                .expect("valid blending inputs");
                black_box(&ch.pose);
            });
        });
        // One row per kernel family of the fused kernel (`.../avx2`, `.../avx512`).
        for family in fused_families() {
            group.bench_function(format!("sample2+blend fused/{family}"), |bench| {
                bench.iter(|| {
                    ch.time += 1.0 / 60.0;
                    family
                        .force_on_this_thread(|| ch.sample_blend(&skeleton, &a, &b))
                        .expect("fused_families() lists supported families only");
                    black_box(&ch.pose);
                });
            });
        }
        group.bench_function("L2M", |bench| {
            bench.iter(|| {
                local_to_model(&skeleton, &ch.pose_a, &mut ch.model);
                black_box(&ch.model);
            });
        });
        group.finish();
    }
}

/// The kernel families of the fused sample + blend this CPU has, highest first; the ones
/// it lacks are named on stderr once (scalar never reaches that kernel: the jobs pick
/// their AVX2 builds by CPU detection).
fn fused_families() -> Vec<KernelFamily> {
    static NOTED: std::sync::Once = std::sync::Once::new();
    NOTED.call_once(|| {
        for f in [KernelFamily::Avx2, KernelFamily::Avx512] {
            if !f.is_supported() {
                eprintln!("proc: no {f} rows: this CPU lacks {}", f.features());
            }
        }
    });
    KernelFamily::supported()
        .rev()
        .filter(|&f| f >= KernelFamily::Avx2)
        .collect()
}

criterion_group!(benches, bench);
criterion_main!(benches);
