//! The clip-layer stack: a lone clip is the sample to the bit, blends match the blending
//! job by hand, masks, additive layers, morph weights, the validation of every bad input,
//! and no allocation once warm.

use glam::{Quat, Vec3};
use puppetry_anim::{
    AdditiveLayer, Animation, BlendLayer, BlendingJob, Clip, DEFAULT_THRESHOLD, Interpolation,
    Layer, LayerError, LayerStack, LayerStackError, SamplingContext, SubtreeWeight, Track,
    WeightsTrack, Wrap, additive_delta,
};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations per thread, so a test can check a call allocates nothing.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: defers to the system allocator; the counter is a const-initialised thread local
// without a destructor, so touching it never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn vec_close(a: Vec3, b: Vec3, tol: f32) {
    let d = (a - b).abs().max_element();
    assert!(d <= tol, "{a:?} vs {b:?} differ by {d:e}");
}

fn quat_close(a: Quat, b: Quat, tol: f32) {
    let d = (a - b).length().min((a + b).length());
    assert!(d <= tol, "{a:?} vs {b:?} differ by {d:e}");
}

fn pose_close(a: &[Transform], b: &[Transform], tol: f32) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        vec_close(x.translation, y.translation, tol);
        quat_close(x.rotation, y.rotation, tol);
        vec_close(x.scale, y.scale, tol);
    }
}

/// Every component's bits, so `-0.0` and `0.0` differ.
fn bits(pose: &[Transform]) -> Vec<u32> {
    pose.iter()
        .flat_map(|t| {
            t.translation
                .to_array()
                .into_iter()
                .chain(t.rotation.to_array())
                .chain(t.scale.to_array())
        })
        .map(f32::to_bits)
        .collect()
}

fn weight_bits(weights: &[Vec<f32>]) -> Vec<Vec<u32>> {
    weights
        .iter()
        .map(|w| w.iter().map(|x| x.to_bits()).collect())
        .collect()
}

/// 19 joints (not a multiple of the SIMD width): a chain 0..10, joint 10 a child of 4
/// with its own chain to 18; rest poses with rotations and scales.
fn skeleton() -> Skeleton {
    let joints = (0..19)
        .map(|j| {
            let f = j as f32;
            RawJoint {
                name: format!("j{j}"),
                parent: match j {
                    0 => None,
                    10 => Some(4),
                    _ => Some(j - 1),
                },
                rest: Transform::from_trs(
                    Vec3::new(0.1 * f, 1.0, -0.05 * f),
                    Quat::from_rotation_x(0.1 * f) * Quat::from_rotation_z(-0.03 * f),
                    Vec3::new(1.0, 1.0 + 0.01 * f, 1.0),
                ),
            }
        })
        .collect();
    Skeleton::build(&RawSkeleton { joints })
        .expect("valid skeleton")
        .0
}

/// Every interpolation on every property, several key-time groups, two weights tracks.
fn mixed_clip() -> Clip {
    let times = [0.0f32, 0.3, 0.7, 1.0, 1.6];
    let interpolation = |j: u32| match j % 3 {
        0 => Interpolation::Step,
        1 => Interpolation::Linear,
        _ => Interpolation::CubicSpline,
    };
    let mut clip = Clip {
        name: "mixed".into(),
        duration: 1.6,
        ..Clip::default()
    };
    for j in 0..19u32 {
        let f = j as f32;
        let interp = interpolation(j);
        let per_key = if interp == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let keys: &[f32] = if j % 2 == 0 { &times } else { &times[..3] };
        let n = keys.len() * per_key;
        clip.rotations.push(Track {
            joint: JointIndex(j),
            interpolation: interp,
            times: keys.to_vec(),
            values: (0..n)
                .map(|k| {
                    let a = 0.4 * k as f32 + 0.1 * f;
                    if per_key == 3 && k % 3 != 1 {
                        Quat::from_xyzw(0.05 * a.sin(), 0.0, 0.02, 0.01 * a.cos())
                    } else {
                        Quat::from_rotation_y(a) * Quat::from_rotation_x(0.5 * a)
                    }
                })
                .collect(),
        });
        if j % 4 != 3 {
            clip.translations.push(Track {
                joint: JointIndex(j),
                interpolation: interp,
                times: keys.to_vec(),
                values: (0..n)
                    .map(|k| Vec3::new(k as f32 * 0.3, f.sin(), -0.2 * k as f32))
                    .collect(),
            });
        }
        if j % 5 == 1 {
            clip.scales.push(Track {
                joint: JointIndex(j),
                interpolation: interp,
                times: keys.to_vec(),
                values: (0..n)
                    .map(|k| Vec3::new(1.0 + 0.1 * k as f32, 1.0, 0.8))
                    .collect(),
            });
        }
    }
    clip.weights = vec![
        WeightsTrack {
            joint: JointIndex(7),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 0.5, 1.5],
            width: 3,
            values: vec![0.0, 0.5, 1.0, 1.0, 0.25, 0.0, 0.3, 0.3, 0.9],
        },
        WeightsTrack {
            joint: JointIndex(12),
            interpolation: Interpolation::CubicSpline,
            times: vec![0.0, 1.2],
            width: 2,
            values: vec![0.0, 0.1, 0.2, 0.8, 0.3, 0.0, 0.0, -0.4, 0.9, 0.1, 0.0, 0.0],
        },
    ];
    clip
}

/// Joint 3 moves along +y (0 → 2 over 2 s); joint 12 turns about +z (0 → 90° over 1 s);
/// weights on joint 7 (width 2) rise from 0 to 1 over 1 s.
fn simple_clip() -> Clip {
    Clip {
        name: "simple".into(),
        duration: 2.0,
        translations: vec![Track {
            joint: JointIndex(3),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 2.0],
            values: vec![Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)],
        }],
        rotations: vec![Track {
            joint: JointIndex(12),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            values: vec![
                Quat::IDENTITY,
                Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            ],
        }],
        weights: vec![WeightsTrack {
            joint: JointIndex(7),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            width: 2,
            values: vec![0.0, 0.0, 1.0, 1.0],
        }],
        ..Clip::default()
    }
}

fn clips() -> Vec<Clip> {
    vec![mixed_clip(), simple_clip()]
}

/// Morph weight buffers as a model's rest frame holds them: the mesh defaults, here wider
/// than the tracks on joints 7 and 12, and one more mesh on joint 2.
fn default_weights(n: usize) -> Vec<Vec<f32>> {
    let mut weights = vec![Vec::new(); n];
    weights[2] = vec![0.5];
    weights[7] = vec![0.1, 0.2, 0.3, 0.4];
    weights[12] = vec![0.7, 0.6];
    weights
}

/// What a model's frame evaluation does for one clip: the rest frame, then the clip
/// sampled into it with a fresh context, clamped.
fn sampled_directly(
    skeleton: &Skeleton,
    animation: &Animation,
    time: f32,
) -> (Vec<Transform>, Vec<Vec<f32>>) {
    let mut local = skeleton.rest_pose().to_vec();
    let mut weights = default_weights(skeleton.len());
    let mut context = SamplingContext::for_animation(animation);
    animation
        .sample_with_weights(&mut context, time, Wrap::Clamp, &mut local, &mut weights)
        .expect("valid sampling inputs");
    (local, weights)
}

struct Outputs {
    local: Vec<Transform>,
    weights: Vec<Vec<f32>>,
}

impl Outputs {
    fn new(n: usize) -> Self {
        Self {
            local: vec![Transform::IDENTITY; n],
            weights: default_weights(n),
        }
    }

    fn evaluate(&mut self, stack: &mut LayerStack, layers: &[Layer<'_>]) {
        self.weights = default_weights(self.local.len());
        stack
            .evaluate(layers, &mut self.local, &mut self.weights)
            .expect("valid layers");
    }
}

fn sweep() -> impl Iterator<Item = f32> {
    // Before the first key, every key time, between keys, after the last key.
    (-4..=44)
        .map(|k| k as f32 * 0.05)
        .chain([0.3, 0.7, 1.0, 1.2, 1.5, 1.6])
}

#[test]
fn a_lone_clip_at_weight_one_is_the_sample_to_the_bit() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    for (clip, source) in clips.iter().enumerate() {
        let animation = Animation::new(source, skeleton.len()).expect("valid clip");
        // Forward, then backward (the stack's cursors move both ways).
        let times: Vec<f32> = sweep()
            .chain(sweep().collect::<Vec<_>>().into_iter().rev())
            .collect();
        for time in times {
            let (local, weights) = sampled_directly(&skeleton, &animation, time);
            out.evaluate(&mut stack, &[Layer::new(clip, 1.0, time)]);
            assert_eq!(bits(&out.local), bits(&local), "clip {clip} at {time}");
            assert_eq!(
                weight_bits(&out.weights),
                weight_bits(&weights),
                "clip {clip} at {time}"
            );
            // Layers at weight 0 change nothing.
            let other = 1 - clip;
            let mut additive = Layer::new(other, 0.0, time);
            additive.additive = true;
            let layers = [
                Layer::new(other, 0.0, 0.5),
                Layer::new(clip, 1.0, time),
                additive,
            ];
            out.evaluate(&mut stack, &layers);
            assert_eq!(bits(&out.local), bits(&local), "clip {clip} at {time}");
            assert_eq!(
                weight_bits(&out.weights),
                weight_bits(&weights),
                "clip {clip} at {time}"
            );
        }
    }
}

#[test]
fn a_lone_clip_at_any_weight_over_the_threshold_is_the_sample() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let animation = Animation::new(&clips[0], skeleton.len()).expect("valid clip");
    let mut out = Outputs::new(skeleton.len());
    for weight in [DEFAULT_THRESHOLD, 0.3, 0.5, 0.999, 2.0, 1e6] {
        for time in sweep() {
            let (local, weights) = sampled_directly(&skeleton, &animation, time);
            out.evaluate(&mut stack, &[Layer::new(0, weight, time)]);
            assert_eq!(bits(&out.local), bits(&local), "weight {weight} at {time}");
            assert_eq!(weight_bits(&out.weights), weight_bits(&weights));
        }
    }
}

#[test]
fn looping_wraps_the_time_into_the_clip() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    let mut expected = Outputs::new(skeleton.len());
    for (time, wrapped) in [(2.5, 0.5), (-0.5, 1.5), (4.0, 0.0), (1.25, 1.25)] {
        let mut looping = Layer::new(1, 1.0, time);
        looping.wrap = Wrap::Loop;
        out.evaluate(&mut stack, &[looping]);
        expected.evaluate(&mut stack, &[Layer::new(1, 1.0, wrapped)]);
        assert_eq!(bits(&out.local), bits(&expected.local), "{time}");
        assert_eq!(out.weights, expected.weights, "{time}");
    }
}

/// Two layers, one masked, and an additive layer: the stack against the sampling and
/// blending jobs called by hand, over a sweep of weights and times.
#[test]
fn blends_match_the_blending_job() {
    let skeleton = skeleton();
    let clips = clips();
    let n = skeleton.len();
    let animations: Vec<Animation> = clips
        .iter()
        .map(|c| Animation::new(c, n).expect("valid clip"))
        .collect();
    let sample = |clip: usize, time: f32| {
        let mut pose = skeleton.rest_pose().to_vec();
        let mut weights = vec![Vec::new(); n];
        for (joint, width) in animations[clip].weight_targets() {
            weights[joint.get()] = vec![0.0; width];
        }
        let mut context = SamplingContext::for_animation(&animations[clip]);
        animations[clip]
            .sample_with_weights(&mut context, time, Wrap::Clamp, &mut pose, &mut weights)
            .expect("valid sampling inputs");
        (pose, weights)
    };
    let mask_entries = [
        SubtreeWeight::full(JointIndex(4)),
        SubtreeWeight {
            root: JointIndex(10),
            weight: 0.5,
        },
    ];
    let mut mask = vec![0.0; n];
    mask[4..19].fill(1.0);
    mask[10..19].fill(0.5);
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(n);
    for (wa, wb, wd) in [
        (1.0, 1.0, 0.0),
        (0.3, 0.7, 0.5),
        (0.02, 0.03, -1.0),
        (0.0, 0.4, 1.0),
    ] {
        for time in [0.0, 0.45, 1.1, 1.9] {
            let (a, a_weights) = sample(0, time);
            let (b, b_weights) = sample(1, 0.5 * time);
            let (d, _) = sample(1, 1.5 - time);
            let (reference, _) = sample(1, 0.0);
            let mut delta = vec![Transform::IDENTITY; n];
            additive_delta(&reference, &d, &mut delta).expect("equal lengths");
            let mut expected = vec![Transform::IDENTITY; n];
            let normal = [
                BlendLayer {
                    pose: &a,
                    weight: wa,
                    joint_weights: None,
                },
                BlendLayer {
                    pose: &b,
                    weight: wb,
                    joint_weights: Some(&mask),
                },
            ];
            let normal: Vec<_> = normal.into_iter().filter(|l| l.weight > 0.0).collect();
            let additive = [AdditiveLayer {
                delta: &delta,
                weight: wd,
                joint_weights: None,
            }];
            BlendingJob {
                rest: skeleton.rest_pose(),
                layers: &normal,
                additive: if wd != 0.0 { &additive } else { &[] },
                threshold: DEFAULT_THRESHOLD,
                output: &mut expected,
            }
            .run()
            .expect("valid blend");
            let mut masked = Layer::new(1, wb, 0.5 * time);
            masked.mask = Some(&mask_entries);
            let mut added = Layer::new(1, wd, 1.5 - time);
            added.additive = true;
            out.evaluate(&mut stack, &[Layer::new(0, wa, time), masked, added]);
            assert_eq!(
                bits(&out.local),
                bits(&expected),
                "{wa} {wb} {wd} at {time}"
            );
            // Morph weights: joint 7 is animated by both clips (widths 3 and 2; the
            // masked layer has mask 1 there), joint 12 by clip 0 only and masked to 0.5
            // in clip 1, which does not animate it; joint 2 keeps its default.
            let mut want = default_weights(n);
            let (w7a, w7b) = (wa, wb * mask[7]);
            if w7a + w7b > 0.0 {
                // As wide as the widest contributing track.
                let width = if w7a > 0.0 { 3 } else { 2 };
                let total = w7a + w7b;
                for k in 0..width {
                    let mut s = 0.0;
                    if w7a > 0.0 {
                        s += w7a * a_weights[7][k];
                    }
                    if w7b > 0.0 && k < 2 {
                        s += w7b * b_weights[7][k];
                    }
                    want[7][k] = s / total;
                }
            }
            if wa > 0.0 {
                want[12][..2].copy_from_slice(&a_weights[12]);
                for w in &mut want[12] {
                    *w = (wa * *w) / wa;
                }
            }
            for (j, (got, wanted)) in out.weights.iter().zip(&want).enumerate() {
                assert_eq!(got.len(), wanted.len(), "joint {j}");
                for (k, (g, w)) in got.iter().zip(wanted).enumerate() {
                    assert!(
                        (g - w).abs() <= 1e-6,
                        "{wa} {wb} at {time}: joint {j} weight {k}: {g} vs {w}"
                    );
                }
            }
        }
    }
}

#[test]
fn masks_limit_a_layer_to_sub_trees() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    // Clip 1 on joint 12's side only (10..19), over nothing else: joints 0..10 at rest
    // weight 0 fall to the rest pose; joint 12 turns by the clip.
    let only = [SubtreeWeight::full(JointIndex(10))];
    let mut layer = Layer::new(1, 1.0, 0.5);
    layer.mask = Some(&only);
    out.evaluate(&mut stack, &[layer]);
    let rest = skeleton.rest_pose();
    pose_close(&out.local[..10], &rest[..10], 1e-6);
    quat_close(
        out.local[12].rotation,
        Quat::from_rotation_z(std::f32::consts::FRAC_PI_4),
        1e-6,
    );
    // Joint 3's translation (not in the mask) is the rest one, not the clip's.
    vec_close(out.local[3].translation, rest[3].translation, 1e-6);
    // An empty mask is weight 0 everywhere: the rest pose.
    layer.mask = Some(&[]);
    out.evaluate(&mut stack, &[layer]);
    pose_close(&out.local, rest, 1e-6);
    assert_eq!(out.weights, default_weights(skeleton.len()));
}

#[test]
fn additive_layers_add_the_clip_against_its_first_frame() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    let rest = skeleton.rest_pose();
    // Alone, clip 1 at time 1 adds +1 y on joint 3 and 90° about z on joint 12.
    let mut added = Layer::new(1, 1.0, 1.0);
    added.additive = true;
    out.evaluate(&mut stack, &[added]);
    vec_close(
        out.local[3].translation,
        rest[3].translation + Vec3::new(0.0, 1.0, 0.0),
        1e-6,
    );
    quat_close(
        out.local[12].rotation,
        rest[12].rotation * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        1e-6,
    );
    // Half weight, half the translation; negative weight, the other way.
    added.weight = -0.5;
    out.evaluate(&mut stack, &[added]);
    vec_close(
        out.local[3].translation,
        rest[3].translation - Vec3::new(0.0, 0.5, 0.0),
        1e-6,
    );
    // At its first frame it adds nothing.
    added.weight = 1.0;
    added.time = 0.0;
    out.evaluate(&mut stack, &[added]);
    pose_close(&out.local, rest, 1e-6);
    // Additive layers leave morph weights alone.
    added.time = 1.0;
    out.evaluate(&mut stack, &[added]);
    assert_eq!(out.weights, default_weights(skeleton.len()));
}

#[test]
fn a_weight_below_the_threshold_fades_to_the_rest_pose() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    let rest = skeleton.rest_pose();
    out.evaluate(&mut stack, &[Layer::new(1, 0.25 * DEFAULT_THRESHOLD, 2.0)]);
    // A quarter of the way from the rest translation to the clip's (0, 2, 0).
    vec_close(
        out.local[3].translation,
        rest[3].translation * 0.75 + Vec3::new(0.0, 0.5, 0.0),
        1e-5,
    );
    // Morph weights are not faded: the layer's own.
    assert_eq!(out.weights[7], vec![1.0, 1.0, 0.3, 0.4]);
}

#[test]
fn the_same_clip_on_two_layers_blends_two_times() {
    let skeleton = skeleton();
    let clips = clips();
    let mut stack = LayerStack::new(&skeleton, &clips).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    let rest = skeleton.rest_pose();
    out.evaluate(
        &mut stack,
        &[Layer::new(1, 1.0, 0.0), Layer::new(1, 1.0, 2.0)],
    );
    // Halfway between the clip's (0, 0, 0) and (0, 2, 0); untouched joints at rest.
    vec_close(out.local[3].translation, Vec3::new(0.0, 1.0, 0.0), 1e-6);
    vec_close(out.local[4].translation, rest[4].translation, 1e-6);
    assert_eq!(out.weights[7][..2], [0.5, 0.5]);
}

#[test]
fn no_layers_give_the_rest_pose() {
    let skeleton = skeleton();
    let mut stack = LayerStack::new(&skeleton, &clips()).expect("clips fit");
    let mut out = Outputs::new(skeleton.len());
    for layers in [&[][..], &[Layer::new(0, 0.0, 0.3)][..]] {
        out.evaluate(&mut stack, layers);
        assert_eq!(bits(&out.local), bits(skeleton.rest_pose()));
        assert_eq!(out.weights, default_weights(skeleton.len()));
    }
}

#[test]
fn bad_clips_are_refused_with_their_index() {
    let skeleton = skeleton();
    let mut bad = simple_clip();
    bad.translations[0].joint = JointIndex(19);
    let e = LayerStack::new(&skeleton, &[simple_clip(), bad]).expect_err("joint 19 is out");
    assert!(
        matches!(e, LayerStackError::Animation { clip: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().starts_with("clip 1 cannot be sampled"), "{e}");
}

/// A bad layer and a test of the error it gets.
type Case<'a> = (Layer<'a>, fn(&LayerError) -> bool);

#[test]
fn every_bad_input_is_refused_before_anything_is_written() {
    let skeleton = skeleton();
    let n = skeleton.len();
    let mut stack = LayerStack::new(&skeleton, &clips()).expect("clips fit");
    let good = Layer::new(0, 1.0, 0.5);
    let additive = Layer {
        additive: true,
        ..good
    };
    let far = [SubtreeWeight::full(JointIndex(19))];
    let heavy = [SubtreeWeight {
        root: JointIndex(2),
        weight: 1.5,
    }];
    let nan_mask = [
        SubtreeWeight::full(JointIndex(0)),
        SubtreeWeight {
            root: JointIndex(2),
            weight: f32::NAN,
        },
    ];
    let cases: Vec<Case<'_>> = vec![
        (Layer { clip: 2, ..good }, |e| {
            matches!(
                e,
                LayerError::ClipOutOfRange {
                    layer: 1,
                    clip: 2,
                    clips: 2
                }
            )
        }),
        (
            Layer {
                time: f32::NAN,
                ..good
            },
            |e| matches!(e, LayerError::NonFiniteTime { layer: 1, .. }),
        ),
        (
            Layer {
                time: f32::INFINITY,
                ..good
            },
            |e| matches!(e, LayerError::NonFiniteTime { layer: 1, .. }),
        ),
        (
            Layer {
                weight: f32::NAN,
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadWeight {
                        kind: "normal",
                        layer: 1,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                weight: f32::INFINITY,
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadWeight {
                        kind: "normal",
                        layer: 1,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                weight: -0.5,
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadWeight {
                        kind: "normal",
                        layer: 1,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                weight: 1.5,
                ..additive
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadWeight {
                        kind: "additive",
                        layer: 1,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                weight: f32::NAN,
                ..additive
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadWeight {
                        kind: "additive",
                        layer: 1,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                mask: Some(&far),
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::MaskJointOutOfRange {
                        layer: 1,
                        entry: 0,
                        joint: 19,
                        joints: 19
                    }
                )
            },
        ),
        (
            Layer {
                mask: Some(&heavy),
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadMaskWeight {
                        layer: 1,
                        entry: 0,
                        ..
                    }
                )
            },
        ),
        (
            Layer {
                mask: Some(&nan_mask),
                ..additive
            },
            |e| {
                matches!(
                    e,
                    LayerError::BadMaskWeight {
                        layer: 1,
                        entry: 1,
                        ..
                    }
                )
            },
        ),
        // Refused even at weight 0, when it would not be sampled.
        (
            Layer {
                clip: 9,
                weight: 0.0,
                ..good
            },
            |e| {
                matches!(
                    e,
                    LayerError::ClipOutOfRange {
                        layer: 1,
                        clip: 9,
                        ..
                    }
                )
            },
        ),
    ];
    let marker = Transform::from_translation(Vec3::splat(42.0));
    for (bad, is_expected) in cases {
        let mut local = vec![marker; n];
        let mut weights = vec![vec![42.0]; n];
        let e = stack
            .evaluate(&[good, bad], &mut local, &mut weights)
            .expect_err("a bad layer");
        assert!(is_expected(&e), "{bad:?}: {e}");
        assert!(
            local.iter().all(|t| *t == marker),
            "{bad:?}: output written"
        );
        assert!(
            weights.iter().all(|w| *w == [42.0]),
            "{bad:?}: weights written"
        );
    }
    let mut local = vec![marker; n - 1];
    let mut weights = vec![Vec::new(); n];
    assert_eq!(
        stack.evaluate(&[good], &mut local, &mut weights),
        Err(LayerError::LocalTooShort {
            needed: n,
            len: n - 1
        })
    );
    let mut local = vec![marker; n];
    let mut weights = vec![Vec::new(); n - 2];
    assert_eq!(
        stack.evaluate(&[good], &mut local, &mut weights),
        Err(LayerError::WeightsTooShort {
            needed: n,
            len: n - 2
        })
    );
}

#[test]
fn an_overflowing_blend_is_an_error_not_nan() {
    let skeleton = skeleton();
    let mut stack = LayerStack::new(&skeleton, &clips()).expect("clips fit");
    let mut local = vec![Transform::IDENTITY; skeleton.len()];
    let mut weights = vec![Vec::new(); skeleton.len()];
    let layers = [Layer::new(0, f32::MAX, 0.5), Layer::new(1, f32::MAX, 0.5)];
    let e = stack
        .evaluate(&layers, &mut local, &mut weights)
        .expect_err("the weight sum overflows");
    assert!(matches!(e, LayerError::NonFiniteResult { .. }), "{e}");
}

#[test]
fn evaluating_allocates_nothing_once_warm() {
    let skeleton = skeleton();
    let mut stack = LayerStack::new(&skeleton, &clips()).expect("clips fit");
    let mut local = vec![Transform::IDENTITY; skeleton.len()];
    let mut weights = default_weights(skeleton.len());
    let mask = [SubtreeWeight::full(JointIndex(4))];
    let frame = |time: f32| {
        [
            Layer::new(0, 0.6, time),
            Layer {
                mask: Some(&mask),
                ..Layer::new(1, 0.4, 0.5 * time)
            },
            Layer {
                additive: true,
                ..Layer::new(1, -0.3, 1.0 - time)
            },
        ]
    };
    let lone = |time: f32| [Layer::new(0, 1.0, time)];
    stack
        .evaluate(&frame(0.0), &mut local, &mut weights)
        .expect("valid layers");
    // The counter sees this thread's allocations.
    let before = allocations();
    drop(std::hint::black_box(vec![0u8; 16]));
    assert_eq!(allocations() - before, 1);
    let before = allocations();
    for k in 0..50 {
        let time = k as f32 * 0.04;
        stack
            .evaluate(&frame(time), &mut local, &mut weights)
            .expect("valid layers");
        stack
            .evaluate(&lone(time), &mut local, &mut weights)
            .expect("valid layers");
    }
    assert_eq!(allocations() - before, 0, "allocations in the frame loop");
}
