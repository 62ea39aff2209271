//! Blending sampled poses: weighted layers with per-joint masks, additive layers, and
//! cross-fades.
//!
//! ```text
//!  pose A ─┐ weight a, mask A
//!  pose B ─┼─ normalised weighted sum ──┬─▶ + additive layers (delta · weight) ──▶ output
//!  rest ───┘ (fills in below threshold)  │
//!                                        └─ per joint, per property
//! ```
//!
//! [`BlendingJob::run`] does, for every joint `j`:
//! 1. Each layer `i` contributes with `w = weight_i · mask_i[j]` (mask 1 when absent);
//!    layers with `w = 0` are skipped.
//! 2. Translations and scales are summed as `Σ w · t` and `Σ w · s`; rotations as
//!    `Σ w · ±q`, each quaternion negated first when its dot product with the sum so far
//!    is negative (hemisphere alignment, so `q` and `−q` blend as the same rotation).
//!    `W = Σ w`.
//! 3. When `W < threshold`, the rest pose is added the same way with weight
//!    `threshold − W` (so a joint no layer touches gets the rest pose, and the fade
//!    towards it is continuous).
//! 4. `t = Σ w·t / W`, `s = Σ w·s / W`, `q = Σ w·q / |Σ w·q|` (the rest rotation when
//!    the sum vanishes).
//! 5. Additive layers, in order, with `w = weight · mask[j]`: `t += w · Δt`,
//!    `q = q · nlerp(identity, Δq, |w|)` (`Δq` conjugated for `w < 0`),
//!    `s = s ⊙ (1 + w · (Δs − 1))`.
//!
//! Deltas come from [`additive_delta`]: `Δt = t − t_ref`, `Δq = q_ref⁻¹ · q`,
//! `Δs = s / s_ref`, per joint — the pose relative to a reference pose in the joint's own
//! frame, so `additive_delta(ref, ref)` is the identity and adding it changes nothing.

use crate::quat::{normalize_or, slerp};
use glam::{Quat, Vec3};
use puppetry_rig::{JointIndex, Skeleton, Transform};
use thiserror::Error;

/// A pose taking part in a normal blend.
#[derive(Clone, Copy, Debug)]
pub struct BlendLayer<'a> {
    /// Joint-local pose, at least as long as the rest pose.
    pub pose: &'a [Transform],
    /// Layer weight, finite and ≥ 0 (weights are normalised per joint).
    pub weight: f32,
    /// Optional per-joint weight in `[0, 1]` multiplying `weight` (e.g. 1 on the upper
    /// body, 0 elsewhere; see [`subtree_mask`]).
    pub joint_weights: Option<&'a [f32]>,
}

/// A delta pose (from [`additive_delta`]) added on top of the blend.
#[derive(Clone, Copy, Debug)]
pub struct AdditiveLayer<'a> {
    /// Joint-local deltas, at least as long as the rest pose.
    pub delta: &'a [Transform],
    /// Layer weight, finite, in `[−1, 1]` (negative subtracts the delta).
    pub weight: f32,
    /// Optional per-joint weight in `[0, 1]` multiplying `weight`.
    pub joint_weights: Option<&'a [f32]>,
}

/// Why a [`BlendingJob`] cannot run.
#[derive(Debug, Error, PartialEq)]
pub enum BlendError {
    /// The output is shorter than the rest pose.
    #[error("blend output holds {len} transforms, the rest pose has {needed}")]
    OutputTooShort {
        /// Joints in the rest pose.
        needed: usize,
        /// Transforms in the output.
        len: usize,
    },
    /// A layer's pose is shorter than the rest pose.
    #[error("{kind} layer {layer} holds {len} transforms, the rest pose has {needed}")]
    LayerTooShort {
        /// `"blend"` or `"additive"`.
        kind: &'static str,
        /// Index of the layer.
        layer: usize,
        /// Joints in the rest pose.
        needed: usize,
        /// Transforms in the layer.
        len: usize,
    },
    /// A layer's joint mask is shorter than the rest pose.
    #[error(
        "{kind} layer {layer} has a joint mask of {len} weights, the rest pose has {needed} joints"
    )]
    MaskTooShort {
        /// `"blend"` or `"additive"`.
        kind: &'static str,
        /// Index of the layer.
        layer: usize,
        /// Joints in the rest pose.
        needed: usize,
        /// Weights in the mask.
        len: usize,
    },
    /// A mask weight outside `[0, 1]` or not finite.
    #[error("{kind} layer {layer}: mask weight {weight} of joint {joint} is outside [0, 1]")]
    BadMaskWeight {
        /// `"blend"` or `"additive"`.
        kind: &'static str,
        /// Index of the layer.
        layer: usize,
        /// The joint.
        joint: usize,
        /// The weight found.
        weight: f32,
    },
    /// A layer weight that is not finite, negative (blend layers) or outside `[−1, 1]`
    /// (additive layers).
    #[error("{kind} layer {layer} has weight {weight}, which is out of range")]
    BadWeight {
        /// `"blend"` or `"additive"`.
        kind: &'static str,
        /// Index of the layer.
        layer: usize,
        /// The weight found.
        weight: f32,
    },
    /// The threshold is not finite or not positive.
    #[error("blend threshold {threshold} must be finite and > 0")]
    BadThreshold {
        /// The threshold found.
        threshold: f32,
    },
}

/// Blends poses, ozz-style: fill the fields, then [`run`](Self::run). The algorithm is
/// in the [module docs](self).
#[derive(Debug)]
pub struct BlendingJob<'a> {
    /// Joint-local rest pose; its length is the joint count.
    pub rest: &'a [Transform],
    /// Normal layers.
    pub layers: &'a [BlendLayer<'a>],
    /// Additive layers, applied after the normal blend, in order.
    pub additive: &'a [AdditiveLayer<'a>],
    /// Total weight below which the rest pose fills in; finite, > 0. Default 0.1.
    pub threshold: f32,
    /// Joint-local output, at least as long as the rest pose.
    pub output: &'a mut [Transform],
}

/// Default [`BlendingJob::threshold`].
pub const DEFAULT_THRESHOLD: f32 = 0.1;

fn check_mask(
    kind: &'static str,
    layer: usize,
    mask: Option<&[f32]>,
    needed: usize,
) -> Result<(), BlendError> {
    let Some(mask) = mask else { return Ok(()) };
    if mask.len() < needed {
        return Err(BlendError::MaskTooShort {
            kind,
            layer,
            needed,
            len: mask.len(),
        });
    }
    if let Some(joint) = mask[..needed].iter().position(|w| !(0.0..=1.0).contains(w)) {
        return Err(BlendError::BadMaskWeight {
            kind,
            layer,
            joint,
            weight: mask[joint],
        });
    }
    Ok(())
}

impl BlendingJob<'_> {
    /// Checks every input.
    ///
    /// # Errors
    /// An output, layer or mask shorter than the rest pose, a weight out of range, or
    /// a bad threshold.
    pub fn validate(&self) -> Result<(), BlendError> {
        let needed = self.rest.len();
        if self.output.len() < needed {
            return Err(BlendError::OutputTooShort {
                needed,
                len: self.output.len(),
            });
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(BlendError::BadThreshold {
                threshold: self.threshold,
            });
        }
        for (i, layer) in self.layers.iter().enumerate() {
            let kind = "blend";
            if layer.pose.len() < needed {
                return Err(BlendError::LayerTooShort {
                    kind,
                    layer: i,
                    needed,
                    len: layer.pose.len(),
                });
            }
            if !(layer.weight.is_finite() && layer.weight >= 0.0) {
                return Err(BlendError::BadWeight {
                    kind,
                    layer: i,
                    weight: layer.weight,
                });
            }
            check_mask(kind, i, layer.joint_weights, needed)?;
        }
        for (i, layer) in self.additive.iter().enumerate() {
            let kind = "additive";
            if layer.delta.len() < needed {
                return Err(BlendError::LayerTooShort {
                    kind,
                    layer: i,
                    needed,
                    len: layer.delta.len(),
                });
            }
            if !(-1.0..=1.0).contains(&layer.weight) {
                return Err(BlendError::BadWeight {
                    kind,
                    layer: i,
                    weight: layer.weight,
                });
            }
            check_mask(kind, i, layer.joint_weights, needed)?;
        }
        Ok(())
    }

    /// Validates, then blends into `output`. Never allocates.
    ///
    /// # Errors
    /// See [`validate`](Self::validate).
    pub fn run(self) -> Result<(), BlendError> {
        self.validate()?;
        let n = self.rest.len();
        let output = &mut self.output[..n];
        blend_layers(self.rest, self.layers, self.threshold, output);
        if !self.additive.is_empty() {
            for (j, out) in output.iter_mut().enumerate() {
                for layer in self.additive {
                    let w = layer.weight * layer.joint_weights.map_or(1.0, |m| m[j]);
                    if w != 0.0 {
                        add_delta(out, &layer.delta[j], w);
                    }
                }
            }
        }
        Ok(())
    }
}

/// Steps 1–4 for every joint; the AVX2 + FMA build when the CPU has it.
fn blend_layers(
    rest: &[Transform],
    layers: &[BlendLayer<'_>],
    threshold: f32,
    output: &mut [Transform],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if puppetry_rig::skinning::KernelFamily::active()
            >= puppetry_rig::skinning::KernelFamily::Avx2
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { crate::simd::blend_layers(rest, layers, threshold, output) };
            return;
        }
    }
    blend_layers_portable(rest, layers, threshold, output);
}

/// Steps 1–4 in plain Rust (any CPU).
fn blend_layers_portable(
    rest: &[Transform],
    layers: &[BlendLayer<'_>],
    threshold: f32,
    output: &mut [Transform],
) {
    for (j, (out, rest)) in output.iter_mut().zip(rest).enumerate() {
        let mut sum_t = Vec3::ZERO;
        let mut sum_s = Vec3::ZERO;
        let mut sum_q = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let mut total = 0.0f32;
        for layer in layers {
            let w = layer.weight * layer.joint_weights.map_or(1.0, |m| m[j]);
            if w > 0.0 {
                accumulate(&layer.pose[j], w, &mut sum_t, &mut sum_q, &mut sum_s);
                total += w;
            }
        }
        if total < threshold {
            accumulate(rest, threshold - total, &mut sum_t, &mut sum_q, &mut sum_s);
            total = threshold;
        }
        let inv = 1.0 / total;
        *out = Transform {
            translation: sum_t * inv,
            rotation: normalize_or(sum_q, rest.rotation),
            scale: sum_s * inv,
        };
    }
}

#[inline(always)]
fn accumulate(pose: &Transform, w: f32, t: &mut Vec3, q: &mut Quat, s: &mut Vec3) {
    *t += pose.translation * w;
    *s += pose.scale * w;
    let signed = if q.dot(pose.rotation) < 0.0 { -w } else { w };
    *q += pose.rotation * signed;
}

fn add_delta(pose: &mut Transform, delta: &Transform, w: f32) {
    pose.translation += delta.translation * w;
    let dq = if w < 0.0 {
        delta.rotation.conjugate()
    } else {
        delta.rotation
    };
    let a = w.abs();
    // nlerp(identity, dq, a) on the short arc.
    let dq = if dq.w < 0.0 { -dq } else { dq };
    let part = normalize_or(Quat::IDENTITY * (1.0 - a) + dq * a, Quat::IDENTITY);
    pose.rotation = normalize_or(pose.rotation * part, pose.rotation);
    pose.scale *= Vec3::ONE + (delta.scale - Vec3::ONE) * w;
}

/// Why [`additive_delta`] or [`lerp_poses`] cannot run.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum PoseLengthError {
    /// Inputs and output differ in length.
    #[error("pose lengths differ: {a} and {b} in, {out} out")]
    Mismatch {
        /// Length of the first input.
        a: usize,
        /// Length of the second input.
        b: usize,
        /// Length of the output.
        out: usize,
    },
}

fn check_lengths(a: usize, b: usize, out: usize) -> Result<(), PoseLengthError> {
    if a != b || out < a {
        return Err(PoseLengthError::Mismatch { a, b, out });
    }
    Ok(())
}

/// The delta of `pose` relative to `reference`, per joint, for an [`AdditiveLayer`]:
/// `Δt = t − t_ref`, `Δq = q_ref⁻¹ · q`, `Δs = s / s_ref` (components of `s_ref` that
/// are 0 give 1). All joint-local.
///
/// # Errors
/// When `reference` and `pose` differ in length or `out` is shorter.
pub fn additive_delta(
    reference: &[Transform],
    pose: &[Transform],
    out: &mut [Transform],
) -> Result<(), PoseLengthError> {
    check_lengths(reference.len(), pose.len(), out.len())?;
    for ((o, r), p) in out.iter_mut().zip(reference).zip(pose) {
        let inv = normalize_or(r.rotation, Quat::IDENTITY).conjugate();
        let ratio = |a: f32, b: f32| if b != 0.0 { a / b } else { 1.0 };
        *o = Transform {
            translation: p.translation - r.translation,
            rotation: normalize_or(inv * p.rotation, Quat::IDENTITY),
            scale: Vec3::new(
                ratio(p.scale.x, r.scale.x),
                ratio(p.scale.y, r.scale.y),
                ratio(p.scale.z, r.scale.z),
            ),
        };
    }
    Ok(())
}

/// Interpolates two poses: translations and scales linearly, rotations by accurate
/// shortest-path slerp. `alpha = 0` gives `a`, `1` gives `b`.
///
/// # Errors
/// When `a` and `b` differ in length or `out` is shorter.
pub fn lerp_poses(
    a: &[Transform],
    b: &[Transform],
    alpha: f32,
    out: &mut [Transform],
) -> Result<(), PoseLengthError> {
    check_lengths(a.len(), b.len(), out.len())?;
    for ((o, p), q) in out.iter_mut().zip(a).zip(b) {
        *o = Transform {
            translation: p.translation.lerp(q.translation, alpha),
            rotation: slerp(p.rotation, q.rotation, alpha),
            scale: p.scale.lerp(q.scale, alpha),
        };
    }
    Ok(())
}

/// A per-joint mask for `skeleton`: `weight` on `root` and every joint below it, 0
/// elsewhere. Combine masks with [`set_subtree_weight`].
///
/// # Panics
/// When `root` is not a joint of `skeleton`.
#[must_use]
pub fn subtree_mask(skeleton: &Skeleton, root: JointIndex, weight: f32) -> Vec<f32> {
    let mut mask = vec![0.0; skeleton.len()];
    set_subtree_weight(&mut mask, skeleton, root, weight);
    mask
}

/// Sets `weight` on `root`'s sub-tree in `mask` (e.g. after [`subtree_mask`] for the
/// upper body, give the head sub-tree 0.5).
///
/// # Panics
/// When `root` is not a joint of `skeleton` or `mask` is shorter than the skeleton.
pub fn set_subtree_weight(mask: &mut [f32], skeleton: &Skeleton, root: JointIndex, weight: f32) {
    mask[skeleton.subtree(root)].fill(weight);
}

/// A linear cross-fade from one clip to another: the outgoing clip's weight falls from 1
/// to 0 and the incoming one's rises from 0 to 1 over `duration` seconds from `start`.
/// Feed the two weights to two [`BlendLayer`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossFade {
    /// When the fade begins, seconds (same clock as the times passed in).
    pub start: f32,
    /// How long it lasts, seconds; 0 or less switches at `start`.
    pub duration: f32,
}

impl CrossFade {
    /// A fade starting at `start` lasting `duration` seconds.
    #[must_use]
    pub const fn new(start: f32, duration: f32) -> Self {
        Self { start, duration }
    }

    /// Progress in `[0, 1]` at `time` (0 before `start`, 1 from `start + duration`).
    #[must_use]
    pub fn progress(&self, time: f32) -> f32 {
        if self.duration > 0.0 {
            let p = (time - self.start) / self.duration;
            if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) }
        } else if time >= self.start {
            1.0
        } else {
            0.0
        }
    }

    /// `(outgoing, incoming)` weights at `time`; they sum to 1.
    #[must_use]
    pub fn weights(&self, time: f32) -> (f32, f32) {
        let p = self.progress(time);
        (1.0 - p, p)
    }

    /// True once the incoming clip has full weight.
    #[must_use]
    pub fn is_finished(&self, time: f32) -> bool {
        self.progress(time) >= 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn portable_path_matches_the_simd_path() {
        let pose = |k: f32| -> Vec<Transform> {
            (0..13)
                .map(|j| {
                    let f = j as f32 + k;
                    Transform::from_trs(
                        Vec3::new(f.sin(), f.cos(), f * 0.1),
                        Quat::from_rotation_y(f * 0.7) * Quat::from_rotation_x(f * 0.3),
                        Vec3::new(1.0 + 0.1 * f.sin(), 1.0, 2.0),
                    )
                })
                .collect()
        };
        let (a, b, rest) = (pose(0.0), pose(5.0), pose(9.0));
        let mask: Vec<f32> = (0..13).map(|j| (j as f32 / 12.0).min(1.0)).collect();
        let cases = [
            [0.3, 0.7],
            [0.02, 0.03], // below the threshold: the rest pose fills in
            [0.0, 1.0],
        ];
        for weights in cases {
            for masked in [false, true] {
                let layers = [
                    BlendLayer {
                        pose: &a,
                        weight: weights[0],
                        joint_weights: None,
                    },
                    BlendLayer {
                        pose: &b,
                        weight: weights[1],
                        joint_weights: masked.then_some(&mask[..]),
                    },
                ];
                let mut fast = vec![Transform::IDENTITY; 13];
                blend_layers(&rest, &layers, DEFAULT_THRESHOLD, &mut fast);
                let mut plain = vec![Transform::IDENTITY; 13];
                blend_layers_portable(&rest, &layers, DEFAULT_THRESHOLD, &mut plain);
                for (x, y) in fast.iter().zip(&plain) {
                    assert!((x.translation - y.translation).abs().max_element() < 1e-6);
                    assert!((x.scale - y.scale).abs().max_element() < 1e-6);
                    assert!((x.rotation - y.rotation).length() < 1e-6, "{x:?} vs {y:?}");
                }
            }
        }
    }
}
