//! The keyframe (FK) part of a frame: sample every clip layer the script set at the
//! script time, blend them, and run local→model.
//!
//! ```text
//!  layers (clip, weight at t, clip time at t, mask, additive)
//!     │ sample each clip (puppetry_anim::SamplingJob, one key cursor per clip)
//!     ▼
//!  normal layers ──BlendingJob (normalised weights, rest pose below the threshold)──┐
//!  additive layers: delta of the clip at its time against the clip at time 0 ───────┴▶ local
//!  morph weights: weight-normalised sum over the normal layers that animate them
//!  local ──local_to_model──▶ world (model space = world: the skeleton holds the scene)
//! ```

use crate::controls::Layer;
use glam::Mat4;
use puppetry_anim::{
    AdditiveLayer, Animation, AnimationError, BlendLayer, BlendingJob, Clip, DEFAULT_THRESHOLD,
    SamplingContext, SamplingJob, Wrap, additive_delta, set_subtree_weight,
};
use puppetry_rig::{Skeleton, Transform, local_to_model};

/// A pose: joint-local transforms, world matrices and morph weights by joint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose {
    /// Joint-local transforms (parent space, metres), by skeleton joint.
    pub local: Vec<Transform>,
    /// World matrices (model space of the scene, metres), by skeleton joint.
    pub world: Vec<Mat4>,
    /// Morph weights by skeleton joint: empty unless a playing clip animates them.
    pub weights: Vec<Vec<f32>>,
}

impl Pose {
    /// The rest pose of `skeleton`.
    pub(crate) fn rest(skeleton: &Skeleton) -> Self {
        let local = skeleton.rest_pose().to_vec();
        let mut world = vec![Mat4::IDENTITY; skeleton.len()];
        local_to_model(skeleton, &local, &mut world);
        Self {
            local,
            world,
            weights: vec![Vec::new(); skeleton.len()],
        }
    }
}

/// Sampling state of one clip.
#[derive(Debug)]
struct ClipSampler {
    animation: Animation,
    context: SamplingContext,
    /// Scratch pose the clip is sampled into.
    pose: Vec<Transform>,
    /// Scratch morph weights, sized for the clip's weights tracks.
    weights: Vec<Vec<f32>>,
    /// The clip at time 0, the reference of an additive layer (computed on first use).
    reference: Option<Vec<Transform>>,
    /// Joints whose weights the clip animates.
    morphed: Vec<usize>,
}

/// Samples and blends the layers; owns every buffer so a frame allocates only when the
/// set of layers changes.
#[derive(Debug)]
pub(crate) struct FkEvaluator {
    clips: Vec<ClipSampler>,
    rest: Vec<Transform>,
    deltas: Vec<Vec<Transform>>,
    masks: Vec<Vec<f32>>,
    /// The pose of the last evaluation.
    pub pose: Pose,
}

impl FkEvaluator {
    /// Prepares every clip for sampling on `skeleton`.
    pub fn new(skeleton: &Skeleton, clips: &[Clip]) -> Result<Self, (usize, AnimationError)> {
        let n = skeleton.len();
        let clips = clips
            .iter()
            .enumerate()
            .map(|(i, clip)| {
                let animation = Animation::new(clip, n).map_err(|e| (i, e))?;
                let mut weights = vec![Vec::new(); n];
                let mut morphed = Vec::new();
                for (joint, width) in animation.weight_targets() {
                    weights[joint.get()] = vec![0.0; width];
                    morphed.push(joint.get());
                }
                Ok(ClipSampler {
                    context: SamplingContext::for_animation(&animation),
                    animation,
                    pose: skeleton.rest_pose().to_vec(),
                    weights,
                    reference: None,
                    morphed,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            clips,
            rest: skeleton.rest_pose().to_vec(),
            deltas: Vec::new(),
            masks: Vec::new(),
            pose: Pose::rest(skeleton),
        })
    }

    /// Evaluates `layers` at script time `t` into [`Self::pose`].
    ///
    /// `t` must be finite (checked by the caller); layer clips index `clips` (checked when
    /// the layer was made).
    pub fn evaluate(
        &mut self,
        skeleton: &Skeleton,
        layers: &[Layer],
        t: f32,
    ) -> Result<(), String> {
        let n = skeleton.len();
        // Sample every layer's clip into its scratch pose.
        for layer in layers {
            let Some(c) = self.clips.get_mut(layer.clip) else {
                return Err(format!("layer clip {} does not exist", layer.clip));
            };
            if layer.weight_at(t) == 0.0 {
                continue;
            }
            let time = layer.clip_time(t, c.animation.duration());
            c.pose.copy_from_slice(&self.rest);
            SamplingJob {
                animation: &c.animation,
                context: &mut c.context,
                time,
                wrap: Wrap::Clamp,
                local: &mut c.pose,
                weights: Some(&mut c.weights),
            }
            .run()
            .map_err(|e| e.to_string())?;
            if layer.additive && c.reference.is_none() {
                let mut reference = self.rest.clone();
                let mut ctx = SamplingContext::for_animation(&c.animation);
                c.animation
                    .sample(&mut ctx, 0.0, Wrap::Clamp, &mut reference)
                    .map_err(|e| e.to_string())?;
                c.reference = Some(reference);
            }
        }
        // Masks and deltas, one buffer per layer (grown only when layers are added).
        self.masks.resize_with(layers.len(), Vec::new);
        self.deltas.resize_with(layers.len(), Vec::new);
        for (i, layer) in layers.iter().enumerate() {
            match layer.mask {
                Some(root) => {
                    self.masks[i].clear();
                    self.masks[i].resize(n, 0.0);
                    set_subtree_weight(&mut self.masks[i], skeleton, root, 1.0);
                }
                None => self.masks[i].clear(),
            }
            if layer.additive && layer.weight_at(t) != 0.0 {
                let c = &self.clips[layer.clip];
                if let Some(reference) = &c.reference {
                    self.deltas[i].resize(n, Transform::IDENTITY);
                    additive_delta(reference, &c.pose, &mut self.deltas[i])
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        let normal: Vec<BlendLayer<'_>> = layers
            .iter()
            .enumerate()
            .filter(|(_, l)| !l.additive && l.weight_at(t) > 0.0)
            .map(|(i, l)| BlendLayer {
                pose: &self.clips[l.clip].pose,
                weight: l.weight_at(t),
                joint_weights: (!self.masks[i].is_empty()).then_some(self.masks[i].as_slice()),
            })
            .collect();
        let additive: Vec<AdditiveLayer<'_>> = layers
            .iter()
            .enumerate()
            .filter(|(i, l)| l.additive && l.weight_at(t) != 0.0 && !self.deltas[*i].is_empty())
            .map(|(i, l)| AdditiveLayer {
                delta: &self.deltas[i],
                weight: l.weight_at(t).clamp(-1.0, 1.0),
                joint_weights: (!self.masks[i].is_empty()).then_some(self.masks[i].as_slice()),
            })
            .collect();
        BlendingJob {
            rest: &self.rest,
            layers: &normal,
            additive: &additive,
            threshold: DEFAULT_THRESHOLD,
            output: &mut self.pose.local,
        }
        .run()
        .map_err(|e| e.to_string())?;
        self.blend_weights(layers, t);
        local_to_model(skeleton, &self.pose.local, &mut self.pose.world);
        Ok(())
    }

    /// Morph weights: for each joint some active normal layer animates, the
    /// weight-normalised sum of those layers' weights.
    fn blend_weights(&mut self, layers: &[Layer], t: f32) {
        for w in &mut self.pose.weights {
            w.clear();
        }
        let mut totals = vec![0.0f32; self.pose.weights.len()];
        for layer in layers.iter().filter(|l| !l.additive) {
            let lw = layer.weight_at(t);
            if lw <= 0.0 {
                continue;
            }
            let c = &self.clips[layer.clip];
            for &j in &c.morphed {
                let mask = match layer.mask {
                    Some(_) => self.masks_weight(layers, layer, j),
                    None => 1.0,
                };
                let w = lw * mask;
                if w <= 0.0 {
                    continue;
                }
                let src = &c.weights[j];
                let out = &mut self.pose.weights[j];
                if out.len() < src.len() {
                    out.resize(src.len(), 0.0);
                }
                for (o, s) in out.iter_mut().zip(src) {
                    *o += w * s;
                }
                totals[j] += w;
            }
        }
        for (out, total) in self.pose.weights.iter_mut().zip(totals) {
            if total > 0.0 {
                for o in out.iter_mut() {
                    *o /= total;
                }
            }
        }
    }

    fn masks_weight(&self, layers: &[Layer], layer: &Layer, joint: usize) -> f32 {
        layers
            .iter()
            .position(|l| std::ptr::eq(l, layer))
            .and_then(|i| self.masks.get(i))
            .and_then(|m| m.get(joint))
            .copied()
            .unwrap_or(1.0)
    }
}
