//! The keyframe (FK) part of a frame: the clip layers the script set, turned into plain
//! layers at the script time and evaluated by [`puppetry_anim::LayerStack`], then
//! local→model.
//!
//! ```text
//!  controls::Layer (clip, weight / fade, start, speed, fixed time, looping, mask, additive)
//!     │ at script time t: weight_at(t), clip_time(t) (the script's own wrap, so the stack
//!     │ clamps), mask joint → weight 1 on its sub-tree, additive weights clamped to [−1, 1]
//!     ▼
//!  puppetry_anim::Layer ──LayerStack::evaluate──▶ local + morph weights
//!  local ──local_to_model──▶ world (model space = world: the skeleton holds the scene)
//! ```

use crate::controls::Layer;
use puppetry_anim::{
    AnimationError, Clip, Frame, LayerStack, LayerStackError, SubtreeWeight, Wrap,
};
use puppetry_rig::{Skeleton, local_to_model};

/// The script's layers on the anim crate's layer stack; owns every buffer, so a frame
/// allocates only when the set of layers grows.
#[derive(Debug)]
pub(crate) struct FkEvaluator {
    stack: LayerStack,
    /// One mask per layer (used by the layers that have one).
    masks: Vec<[SubtreeWeight; 1]>,
    /// The allocation of the plain layer list, kept between frames.
    spare: Vec<puppetry_anim::Layer<'static>>,
    /// The pose of the last evaluation.
    pub pose: Frame,
}

impl FkEvaluator {
    /// Prepares every clip for sampling on `skeleton`.
    pub fn new(skeleton: &Skeleton, clips: &[Clip]) -> Result<Self, (usize, AnimationError)> {
        let stack = LayerStack::new(skeleton, clips)
            .map_err(|LayerStackError::Animation { clip, source }| (clip, source))?;
        Ok(Self {
            stack,
            masks: Vec::new(),
            spare: Vec::new(),
            pose: Frame::rest(skeleton),
        })
    }

    /// Prepares one more clip (see [`LayerStack::push_clip`]); returns its index.
    pub fn push_clip(&mut self, clip: &Clip) -> Result<usize, (usize, AnimationError)> {
        self.stack
            .push_clip(clip)
            .map_err(|LayerStackError::Animation { clip, source }| (clip, source))
    }

    /// Evaluates `layers` at script time `t` into [`Self::pose`].
    ///
    /// `t` must be finite (checked by the caller); layer clips index `clips` (checked when
    /// the layer was made, and again by the stack).
    pub fn evaluate(
        &mut self,
        skeleton: &Skeleton,
        layers: &[Layer],
        t: f32,
    ) -> Result<(), String> {
        self.masks.clear();
        // Weight 1 on the mask joint's sub-tree (a placeholder for layers without a mask).
        self.masks.extend(
            layers
                .iter()
                .map(|l| [SubtreeWeight::full(l.mask.unwrap_or_default())]),
        );
        let mut plain = recycle(std::mem::take(&mut self.spare));
        plain.extend(layers.iter().zip(&self.masks).map(|(layer, mask)| {
            let duration = self
                .stack
                .animation(layer.clip)
                .map_or(0.0, |a| a.duration());
            let weight = layer.weight_at(t);
            // Normal layers at or below 0 are off; NaN stays NaN, for the stack to refuse.
            let weight = if layer.additive {
                weight.clamp(-1.0, 1.0)
            } else if weight < 0.0 {
                0.0
            } else {
                weight
            };
            puppetry_anim::Layer {
                clip: layer.clip,
                weight,
                time: layer.clip_time(t, duration),
                wrap: Wrap::Clamp,
                additive: layer.additive,
                mask: layer.mask.map(|_| mask.as_slice()),
            }
        }));
        for w in &mut self.pose.weights {
            w.clear();
        }
        let evaluated = self
            .stack
            .evaluate(&plain, &mut self.pose.local, &mut self.pose.weights);
        self.spare = recycle(plain);
        evaluated.map_err(|e| e.to_string())?;
        local_to_model(skeleton, &self.pose.local, &mut self.pose.world);
        Ok(())
    }
}

/// An empty list with another lifetime, in the same allocation (nothing in it borrows).
fn recycle<'b>(mut layers: Vec<puppetry_anim::Layer<'_>>) -> Vec<puppetry_anim::Layer<'b>> {
    layers.clear();
    let unborrowed =
        |l: puppetry_anim::Layer<'_>| puppetry_anim::Layer::new(l.clip, l.weight, l.time);
    layers.into_iter().map(unborrowed).collect()
}
