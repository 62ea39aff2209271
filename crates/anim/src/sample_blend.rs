//! Sampling two animations and blending them, as one job.
//!
//! ```text
//!  animation A, context A, time ─┐                       ┌─ fused (SIMD, both clips cover
//!  animation B, context B, time ─┼─ SampleBlendJob::run ─┤   every joint's T, R, S with
//!  weights, rest, threshold ─────┘                       │   LINEAR / STEP keys): 8 joints
//!                                                        │   sampled and blended in registers
//!                                                        └─ otherwise: two SamplingJobs into
//!                                                            scratch, then a BlendingJob
//! ```
//!
//! The result is the same either way (bit for bit on the SIMD path): each animation
//! sampled into a copy of the rest pose, then the two poses blended by weight as
//! [`BlendingJob`] does without masks or additive layers. The fused path skips the two
//! intermediate poses and the blend's second pass over memory.

use crate::Animation;
use crate::blend::{BlendError, BlendLayer, BlendingJob};
use crate::sampling::{SamplingContext, SamplingError, SamplingJob, Wrap};
use puppetry_rig::Transform;
use thiserror::Error;

/// One animation of a [`SampleBlendJob`].
#[derive(Debug)]
pub struct SampledLayer<'a> {
    /// The animation to sample.
    pub animation: &'a Animation,
    /// This character's cursors for `animation`.
    pub context: &'a mut SamplingContext,
    /// Playback time, seconds (clip time after `wrap`).
    pub time: f32,
    /// Clamp or loop.
    pub wrap: Wrap,
    /// Blend weight, finite and ≥ 0.
    pub weight: f32,
}

/// Why a [`SampleBlendJob`] cannot run.
#[derive(Debug, Error, PartialEq)]
pub enum SampleBlendError {
    /// Layer `layer`'s sampling inputs are bad.
    #[error("layer {layer}: {source}")]
    Sampling {
        /// Index of the layer (0 or 1).
        layer: usize,
        /// What is wrong.
        source: SamplingError,
    },
    /// The blending inputs are bad.
    #[error(transparent)]
    Blend(#[from] BlendError),
    /// The scratch buffer is shorter than two poses.
    #[error("scratch holds {len} transforms, the job needs {needed} (two poses)")]
    ScratchTooShort {
        /// Transforms needed: 2 × the rest pose's length.
        needed: usize,
        /// Transforms given.
        len: usize,
    },
}

/// Samples two animations and blends them by weight (a 50/50 mix, a cross-fade): the
/// same result as a [`SamplingJob`] for each into a copy of `rest`, then a
/// [`BlendingJob`] of the two poses without masks or additive layers. Fill the fields,
/// then [`run`](Self::run); it validates first and never allocates.
///
/// When both animations animate translation, rotation and scale of every joint with
/// LINEAR or STEP keys (what a baked clip looks like) and the CPU has AVX2 + FMA, the
/// two clips are sampled and blended in registers, 8 joints at a time, and `scratch`
/// is not touched. Otherwise the job samples into `scratch` and blends from there.
#[derive(Debug)]
pub struct SampleBlendJob<'a> {
    /// The two animations, their cursors, times and weights.
    pub layers: [SampledLayer<'a>; 2],
    /// Joint-local rest pose; its length is the joint count (and at least each
    /// animation's [`Animation::joint_count`]).
    pub rest: &'a [Transform],
    /// Total weight below which the rest pose fills in; finite, > 0 (see
    /// [`BlendingJob::threshold`]).
    pub threshold: f32,
    /// Room for two poses (`2 × rest.len()`), used when the fused path does not apply.
    pub scratch: &'a mut [Transform],
    /// Joint-local output, at least as long as the rest pose.
    pub output: &'a mut [Transform],
}

/// Binds `layer`'s context, moves its cursors to its time and returns where the keys
/// of its covering bundle are, and the bundle's lane count.
#[cfg(target_arch = "x86_64")]
fn spans<'a>(layer: SampledLayer<'a>) -> Option<(crate::simd::Spans<'a>, usize)> {
    let animation = layer.animation;
    let bundle = animation.covering?;
    let (tr, sc) = (bundle.translation?, bundle.scale?);
    let context = layer.context;
    context.bind(animation);
    let t = layer.wrap.apply(layer.time, animation.duration());
    let cursors = &mut context.cursors;
    let mut span = |g: usize| crate::sampling::span(&animation.groups[g], &mut cursors[g], t);
    let spans = crate::simd::Spans {
        t: span(tr),
        r: span(bundle.rotation),
        s: span(sc),
    };
    Some((spans, animation.groups[bundle.rotation].lanes))
}

impl SampleBlendJob<'_> {
    /// Checks every input.
    ///
    /// # Errors
    /// A layer's sampling inputs (context too small, non-finite time, rest pose shorter
    /// than the animation's joints), the blend's (weights, threshold, output length), or
    /// a scratch buffer shorter than two poses.
    pub fn validate(&self) -> Result<(), SampleBlendError> {
        let n = self.rest.len();
        for (i, layer) in self.layers.iter().enumerate() {
            let animation = layer.animation;
            let err = |source| SampleBlendError::Sampling { layer: i, source };
            let needed = animation.cursor_count();
            if layer.context.capacity() < needed {
                return Err(err(SamplingError::ContextTooSmall {
                    needed,
                    capacity: layer.context.capacity(),
                }));
            }
            if n < animation.joint_count() {
                return Err(err(SamplingError::OutputTooShort {
                    needed: animation.joint_count(),
                    len: n,
                }));
            }
            if !layer.time.is_finite() {
                return Err(err(SamplingError::NonFiniteTime { time: layer.time }));
            }
            if !(layer.weight.is_finite() && layer.weight >= 0.0) {
                return Err(BlendError::BadWeight {
                    kind: "blend",
                    layer: i,
                    weight: layer.weight,
                }
                .into());
            }
        }
        if self.output.len() < n {
            return Err(BlendError::OutputTooShort {
                needed: n,
                len: self.output.len(),
            }
            .into());
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(BlendError::BadThreshold {
                threshold: self.threshold,
            }
            .into());
        }
        if self.scratch.len() < 2 * n {
            return Err(SampleBlendError::ScratchTooShort {
                needed: 2 * n,
                len: self.scratch.len(),
            });
        }
        Ok(())
    }

    /// Validates, then samples and blends into `output`.
    ///
    /// # Errors
    /// See [`validate`](Self::validate).
    pub fn run(self) -> Result<(), SampleBlendError> {
        self.validate()?;
        let n = self.rest.len();
        let [a, b] = self.layers;
        #[cfg(target_arch = "x86_64")]
        {
            let total = a.weight + b.weight;
            let fused = a.weight > 0.0
                && b.weight > 0.0
                && total >= self.threshold
                && [a.animation, b.animation]
                    .iter()
                    .all(|x| x.covering.is_some() && x.joint_count() == n);
            if fused
                && puppetry_rig::skinning::KernelFamily::active()
                    >= puppetry_rig::skinning::KernelFamily::Avx2
            {
                let (wa, wb) = (a.weight, b.weight);
                if let (Some((sa, lanes)), Some((sb, _))) = (spans(a), spans(b)) {
                    // SAFETY: the CPU supports the features the function is compiled for.
                    unsafe {
                        crate::simd::sample_blend2(
                            sa,
                            sb,
                            wa,
                            wb,
                            total,
                            lanes,
                            self.rest,
                            self.output,
                        );
                    };
                    return Ok(());
                }
                unreachable!("both animations have a covering bundle");
            }
        }
        let weights = [a.weight, b.weight];
        let (pose_a, pose_b) = self.scratch[..2 * n].split_at_mut(n);
        for (i, (layer, pose)) in [(a, &mut *pose_a), (b, &mut *pose_b)]
            .into_iter()
            .enumerate()
        {
            pose.copy_from_slice(self.rest);
            SamplingJob {
                animation: layer.animation,
                context: layer.context,
                time: layer.time,
                wrap: layer.wrap,
                local: pose,
                weights: None,
            }
            .run()
            .map_err(|source| SampleBlendError::Sampling { layer: i, source })?;
        }
        BlendingJob {
            rest: self.rest,
            layers: &[
                BlendLayer {
                    pose: pose_a,
                    weight: weights[0],
                    joint_weights: None,
                },
                BlendLayer {
                    pose: pose_b,
                    weight: weights[1],
                    joint_weights: None,
                },
            ],
            additive: &[],
            threshold: self.threshold,
            output: self.output,
        }
        .run()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{Animation, Clip, Interpolation, Track};
    use glam::{Quat, Vec3};
    use puppetry_rig::JointIndex;

    fn clip(n: u32, mode: Interpolation, scales: bool) -> Clip {
        let per_key = if mode == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let times = vec![0.0, 0.5, 1.0];
        let mut clip = Clip {
            duration: 1.0,
            ..Clip::default()
        };
        for j in 0..n {
            let joint = JointIndex(j);
            let interpolation = mode;
            clip.rotations.push(Track {
                joint,
                interpolation,
                times: times.clone(),
                values: vec![Quat::from_rotation_x(0.1 * j as f32); 3 * per_key],
            });
            clip.translations.push(Track {
                joint,
                interpolation,
                times: times.clone(),
                values: vec![Vec3::Y; 3 * per_key],
            });
            if scales {
                clip.scales.push(Track {
                    joint,
                    interpolation,
                    times: times.clone(),
                    values: vec![Vec3::ONE; 3 * per_key],
                });
            }
        }
        clip
    }

    #[test]
    fn only_clips_covering_every_joint_take_the_fused_path() {
        let covers = |clip: &Clip, n: usize| Animation::new(clip, n).unwrap().covering.is_some();
        assert!(covers(&clip(21, Interpolation::Linear, true), 21));
        assert!(covers(&clip(21, Interpolation::Step, true), 21));
        assert!(!covers(&clip(21, Interpolation::CubicSpline, true), 21));
        assert!(!covers(&clip(21, Interpolation::Linear, false), 21));
        assert!(!covers(&clip(9, Interpolation::Linear, true), 13));
    }
}
