//! The clip-layer stack: every clip of a character prepared once, then, per frame, a list
//! of plain layers (clip, weight, clip time, wrap, additive, mask) sampled and blended into
//! one local pose and the morph weights.
//!
//! ```text
//!  Skeleton + &[Clip] ──LayerStack::new──▶ per clip: Animation + SamplingContext
//!                                                     (+ its pose at time 0, on first
//!                                                        additive use)
//!  &[Layer] ──LayerStack::evaluate──▶ sample each layer's clip at its time (own scratch)
//!     normal layers ──BlendingJob (normalised weights, rest pose below the threshold)──┐
//!     additive layers: the clip at its time against the clip at time 0 ───────────────┴▶ local
//!     morph weights: weight-normalised sum over the normal layers that animate them ───▶ weights
//!  local ──puppetry_rig::local_to_model (the caller)──▶ model space
//! ```
//!
//! The steps of a frame are listed on [`LayerStack::evaluate`].
//!
//! ```
//! use puppetry_anim::{Clip, Interpolation, Layer, LayerStack, Track};
//! use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform, glam::Vec3};
//!
//! let raw = RawSkeleton {
//!     joints: vec![RawJoint { name: "root".into(), parent: None, rest: Transform::IDENTITY }],
//! };
//! let skeleton = Skeleton::build(&raw)?.0;
//! let lift = Clip {
//!     duration: 1.0,
//!     translations: vec![Track {
//!         joint: JointIndex(0),
//!         interpolation: Interpolation::Linear,
//!         times: vec![0.0, 1.0],
//!         values: vec![Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)],
//!     }],
//!     ..Clip::default()
//! };
//! let mut stack = LayerStack::new(&skeleton, &[lift])?; // once per character
//! let mut local = vec![Transform::IDENTITY; skeleton.len()]; // outputs, kept between frames
//! let mut weights = vec![Vec::new(); skeleton.len()];
//! stack.evaluate(&[Layer::new(0, 1.0, 0.25)], &mut local, &mut weights)?; // every frame
//! assert_eq!(local[0].translation, Vec3::new(0.0, 0.5, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::{
    AdditiveLayer, Animation, AnimationError, BlendError, BlendLayer, BlendingJob, Clip,
    DEFAULT_THRESHOLD, PoseLengthError, SamplingContext, SamplingError, SamplingJob, Wrap,
    additive_delta,
};
use puppetry_rig::{JointIndex, Skeleton, Transform};
use thiserror::Error;

/// One entry of a layer mask: `weight` on `root` and every joint below it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubtreeWeight {
    /// The sub-tree's first joint.
    pub root: JointIndex,
    /// Mask weight in `[0, 1]` for the sub-tree's joints.
    pub weight: f32,
}

impl SubtreeWeight {
    /// Weight 1 on `root`'s sub-tree: `&[SubtreeWeight::full(upper_body)]` limits a layer
    /// to the upper body.
    #[must_use]
    pub const fn full(root: JointIndex) -> Self {
        Self { root, weight: 1.0 }
    }
}

/// One clip layer of a frame: plain data, made fresh every frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer<'a> {
    /// Index into the clips the stack was built from.
    pub clip: usize,
    /// Layer weight, finite. Normal layers: ≥ 0, normalised per joint against the other
    /// normal layers. Additive layers: in `[−1, 1]`, negative subtracts the delta. 0 turns
    /// the layer off (its clip is not sampled).
    pub weight: f32,
    /// Playback time in the clip, seconds, finite (before `wrap`).
    pub time: f32,
    /// Clamp (hold the end values) or loop the time into the clip's duration.
    pub wrap: Wrap,
    /// Added on top of the normal blend as the delta of the clip at `time` against the
    /// clip at time 0, instead of taking part in the normal blend.
    pub additive: bool,
    /// Per-joint weights: `None` for 1 on every joint; otherwise 0 on every joint, then
    /// each entry, in order, sets its weight on its sub-tree (so a later entry for a
    /// sub-tree inside an earlier one refines it).
    pub mask: Option<&'a [SubtreeWeight]>,
}

impl Layer<'_> {
    /// A normal layer playing `clip` at `weight` at clip time `time`, clamped, unmasked.
    #[must_use]
    pub const fn new(clip: usize, weight: f32, time: f32) -> Self {
        Self {
            clip,
            weight,
            time,
            wrap: Wrap::Clamp,
            additive: false,
            mask: None,
        }
    }

    /// `"normal"` or `"additive"`, for messages.
    const fn kind(&self) -> &'static str {
        if self.additive { "additive" } else { "normal" }
    }
}

/// Why a [`LayerStack`] cannot be built.
#[derive(Debug, Error, PartialEq)]
pub enum LayerStackError {
    /// A clip cannot be prepared for sampling on the skeleton. Import the clip against the
    /// same skeleton, or fix the track the cause names.
    #[error("clip {clip} cannot be sampled: {source}")]
    Animation {
        /// Index of the clip.
        clip: usize,
        /// What is wrong with it.
        #[source]
        source: AnimationError,
    },
}

/// Why [`LayerStack::evaluate`] cannot run, or gave up.
#[derive(Debug, Error, PartialEq)]
pub enum LayerError {
    /// A layer names a clip the stack does not have.
    #[error("layer {layer} plays clip {clip}, but the stack holds {clips} clips")]
    ClipOutOfRange {
        /// Index of the layer.
        layer: usize,
        /// The clip index found.
        clip: usize,
        /// Clips in the stack.
        clips: usize,
    },
    /// A layer's clip time is NaN or infinite.
    #[error("layer {layer} has clip time {time}, which is not finite")]
    NonFiniteTime {
        /// Index of the layer.
        layer: usize,
        /// The time found, seconds.
        time: f32,
    },
    /// A weight that is not finite, negative (normal layers) or outside `[−1, 1]`
    /// (additive layers).
    #[error("{kind} layer {layer} has weight {weight}, which is out of range")]
    BadWeight {
        /// `"normal"` or `"additive"`.
        kind: &'static str,
        /// Index of the layer.
        layer: usize,
        /// The weight found.
        weight: f32,
    },
    /// A mask entry's root is not a joint of the skeleton.
    #[error(
        "layer {layer}: mask entry {entry} starts at joint {joint}, but the skeleton has {joints} joints"
    )]
    MaskJointOutOfRange {
        /// Index of the layer.
        layer: usize,
        /// Index of the entry in the mask.
        entry: usize,
        /// The joint found.
        joint: u32,
        /// Joints in the skeleton.
        joints: usize,
    },
    /// A mask entry's weight is outside `[0, 1]` or not finite.
    #[error("layer {layer}: mask entry {entry} has weight {weight}, which is outside [0, 1]")]
    BadMaskWeight {
        /// Index of the layer.
        layer: usize,
        /// Index of the entry in the mask.
        entry: usize,
        /// The weight found.
        weight: f32,
    },
    /// The local pose output is shorter than the skeleton.
    #[error("local pose output holds {len} transforms, the skeleton has {needed} joints")]
    LocalTooShort {
        /// Joints in the skeleton.
        needed: usize,
        /// Transforms given.
        len: usize,
    },
    /// The morph weights output has fewer entries than the skeleton has joints.
    #[error("morph weights output holds {len} joints, the skeleton has {needed}")]
    WeightsTooShort {
        /// Joints in the skeleton.
        needed: usize,
        /// Entries given.
        len: usize,
    },
    /// The result overflowed: finite but huge layer weights or key values. The outputs
    /// hold partial results.
    #[error("the {what} of joint {joint} came out non-finite (weights or key values too large)")]
    NonFiniteResult {
        /// `"pose"` or `"morph weights"`.
        what: &'static str,
        /// The joint.
        joint: usize,
    },
    /// Sampling a clip failed (the stack sizes every buffer itself, so this is a bug).
    #[error("sampling clip {clip}: {source}")]
    Sampling {
        /// Index of the clip.
        clip: usize,
        /// The sampling error.
        #[source]
        source: SamplingError,
    },
    /// Taking an additive delta failed (every pose is rest-pose long, so this is a bug).
    #[error("additive delta: {0}")]
    Delta(#[from] PoseLengthError),
    /// Blending failed (validated up front, so this is a bug).
    #[error("blending the layers: {0}")]
    Blend(#[from] BlendError),
}

/// One clip, ready to sample.
#[derive(Debug)]
struct ClipState {
    animation: Animation,
    context: SamplingContext,
    /// The clip at time 0 over the rest pose: the reference of an additive layer
    /// (sampled on first use).
    reference: Option<Vec<Transform>>,
    /// `(joint, width)` of each weights track, in track order.
    morph_targets: Vec<(usize, usize)>,
}

/// Scratch buffers of one layer position in the list given to `evaluate`.
#[derive(Debug, Default)]
struct Slot {
    /// The layer's clip sampled over the rest pose.
    pose: Vec<Transform>,
    /// Its morph weights by joint (allocated when a clip with weights tracks is sampled).
    weights: Vec<Vec<f32>>,
    /// Per-joint mask weights; empty for no mask.
    mask: Vec<f32>,
    /// Additive layers: `pose` against the clip's reference.
    delta: Vec<Transform>,
}

/// Every clip of one character, prepared for sampling, and the buffers to blend layers of
/// them. Build once per character; evaluate every frame. After the first frames (buffers
/// grow to the most layers given, and to the widest morph tracks), evaluating allocates
/// nothing.
#[derive(Debug)]
pub struct LayerStack {
    skeleton: Skeleton,
    clips: Vec<ClipState>,
    slots: Vec<Slot>,
    morph_sums: Vec<Vec<f32>>,
    morph_totals: Vec<f32>,
    /// Allocations kept between calls for the blending job's layer lists.
    spare_layers: Vec<BlendLayer<'static>>,
    spare_additive: Vec<AdditiveLayer<'static>>,
}

impl LayerStack {
    /// Prepares every clip for sampling on `skeleton` (which it keeps a copy of): clip
    /// `i` of `clips` is [`Layer::clip`] `i`.
    ///
    /// # Errors
    /// A clip that does not fit the skeleton or is malformed, with its index.
    pub fn new(skeleton: &Skeleton, clips: &[Clip]) -> Result<Self, LayerStackError> {
        let n = skeleton.len();
        let clips = clips
            .iter()
            .enumerate()
            .map(|(clip, c)| {
                let animation = Animation::new(c, n)
                    .map_err(|source| LayerStackError::Animation { clip, source })?;
                Ok(ClipState {
                    context: SamplingContext::for_animation(&animation),
                    morph_targets: animation
                        .weight_targets()
                        .map(|(joint, width)| (joint.get(), width))
                        .collect(),
                    animation,
                    reference: None,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            skeleton: skeleton.clone(),
            clips,
            slots: Vec::new(),
            morph_sums: vec![Vec::new(); n],
            morph_totals: vec![0.0; n],
            spare_layers: Vec::new(),
            spare_additive: Vec::new(),
        })
    }

    /// Prepares one more clip for sampling; it is [`Layer::clip`] [`Self::clip_count`]
    /// (before the call). The stack is unchanged on error.
    ///
    /// # Errors
    /// A clip that does not fit the skeleton or is malformed, with the index it would have.
    pub fn push_clip(&mut self, clip: &Clip) -> Result<usize, LayerStackError> {
        let index = self.clips.len();
        let animation = Animation::new(clip, self.skeleton.len()).map_err(|source| {
            LayerStackError::Animation {
                clip: index,
                source,
            }
        })?;
        self.clips.push(ClipState {
            context: SamplingContext::for_animation(&animation),
            morph_targets: animation
                .weight_targets()
                .map(|(joint, width)| (joint.get(), width))
                .collect(),
            animation,
            reference: None,
        });
        Ok(index)
    }

    /// The skeleton the stack was built for.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Number of clips; layer clip indices are below it.
    #[must_use]
    pub fn clip_count(&self) -> usize {
        self.clips.len()
    }

    /// The runtime form of clip `clip` (its duration, name, morph targets), if there is
    /// one.
    #[must_use]
    pub fn animation(&self, clip: usize) -> Option<&Animation> {
        self.clips.get(clip).map(|c| &c.animation)
    }

    /// Samples and blends `layers` (in order; the order matters for additive layers only)
    /// into `local` (joint-local transforms, the first [`Skeleton::len`] entries, all
    /// written) and `weights` (morph weights by joint), in these steps:
    /// 1. Validates every layer (clip index, finite time, weight range, mask joints and
    ///    weights) and the output lengths; nothing is written when this fails.
    /// 2. Where the blend is a copy, it is done as one, so it is exact to the bit: with no
    ///    layer of weight ≠ 0 the output is the rest pose; **a lone layer** — exactly one
    ///    normal layer with weight > 0, unmasked, its weight at least [`DEFAULT_THRESHOLD`],
    ///    and no additive layer with weight ≠ 0 — is sampled straight into the outputs (rest
    ///    pose first), since normalised weights make that blend the sample itself. So one
    ///    clip at weight 1 gives exactly what [`Animation::sample_with_weights`] gives.
    /// 3. Otherwise every layer with weight ≠ 0 is sampled at its time into a scratch pose of
    ///    its own (rest pose first), and each mask is expanded into per-joint weights.
    /// 4. Each additive layer's delta is taken against its clip at time 0
    ///    ([`additive_delta`]; the reference pose is sampled once, on first use).
    /// 5. [`BlendingJob`] blends the normal layers with weight > 0 (weights normalised per
    ///    joint, the rest pose filling in below [`DEFAULT_THRESHOLD`]) and adds the additive
    ///    layers in order.
    /// 6. Morph weights: for every joint some normal layer with weight > 0 animates,
    ///    `Σ w·weights / Σ w` over those layers, `w` = layer weight × mask weight of the joint
    ///    (layers with `w = 0` left out); the sum is as wide as the widest track. Additive
    ///    layers do not change morph weights.
    /// 7. Checks that the outputs are finite (finite but huge weights or key values can
    ///    overflow); an error otherwise, so a caller never sees NaN.
    ///
    /// Only the morph weights of joints some normal layer with weight > 0 animates are
    /// written: the first `width` values, `width` the widest track of those layers, the
    /// buffer grown (with zeros) when shorter. Every other joint's buffer keeps what it
    /// held, so fill the buffers with the meshes' default weights, or clear them, first.
    ///
    /// # Errors
    /// Before anything is written: a clip index out of range, a non-finite time, a
    /// weight out of range, a mask entry with a joint out of range or a weight outside
    /// `[0, 1]`, `local` or `weights` shorter than the skeleton. After: a non-finite
    /// result.
    pub fn evaluate(
        &mut self,
        layers: &[Layer<'_>],
        local: &mut [Transform],
        weights: &mut [Vec<f32>],
    ) -> Result<(), LayerError> {
        self.validate(layers, local.len(), weights.len())?;
        let n = self.skeleton.len();
        let local = &mut local[..n];
        match copy_of(layers) {
            Some(Shortcut::Rest) => {
                local.copy_from_slice(self.skeleton.rest_pose());
                return Ok(());
            }
            Some(Shortcut::Lone(lone)) => return self.sample_lone(&layers[lone], local, weights),
            None => {}
        }
        self.sample_layers(layers)?;
        self.blend(layers, local)?;
        self.blend_morph_weights(layers, weights);
        let (sums, totals) = (&self.morph_sums, &self.morph_totals);
        check_finite(local, weights, |j| {
            if totals[j] > 0.0 { sums[j].len() } else { 0 }
        })
    }

    /// Step 1.
    fn validate(
        &self,
        layers: &[Layer<'_>],
        local: usize,
        weights: usize,
    ) -> Result<(), LayerError> {
        let joints = self.skeleton.len();
        if local < joints {
            return Err(LayerError::LocalTooShort {
                needed: joints,
                len: local,
            });
        }
        if weights < joints {
            return Err(LayerError::WeightsTooShort {
                needed: joints,
                len: weights,
            });
        }
        for (i, layer) in layers.iter().enumerate() {
            if layer.clip >= self.clips.len() {
                return Err(LayerError::ClipOutOfRange {
                    layer: i,
                    clip: layer.clip,
                    clips: self.clips.len(),
                });
            }
            if !layer.time.is_finite() {
                return Err(LayerError::NonFiniteTime {
                    layer: i,
                    time: layer.time,
                });
            }
            let range = if layer.additive {
                -1.0..=1.0
            } else {
                0.0..=f32::MAX
            };
            if !range.contains(&layer.weight) {
                return Err(LayerError::BadWeight {
                    kind: layer.kind(),
                    layer: i,
                    weight: layer.weight,
                });
            }
            for (entry, subtree) in layer.mask.unwrap_or_default().iter().enumerate() {
                if subtree.root.get() >= joints {
                    return Err(LayerError::MaskJointOutOfRange {
                        layer: i,
                        entry,
                        joint: subtree.root.0,
                        joints,
                    });
                }
                if !(0.0..=1.0).contains(&subtree.weight) {
                    return Err(LayerError::BadMaskWeight {
                        layer: i,
                        entry,
                        weight: subtree.weight,
                    });
                }
            }
        }
        Ok(())
    }

    /// Step 2 for a lone layer: its clip sampled straight into the outputs.
    fn sample_lone(
        &mut self,
        layer: &Layer<'_>,
        local: &mut [Transform],
        weights: &mut [Vec<f32>],
    ) -> Result<(), LayerError> {
        let clip = &mut self.clips[layer.clip];
        local.copy_from_slice(self.skeleton.rest_pose());
        for &(joint, width) in &clip.morph_targets {
            if weights[joint].len() < width {
                weights[joint].resize(width, 0.0);
            }
        }
        SamplingJob {
            animation: &clip.animation,
            context: &mut clip.context,
            time: layer.time,
            wrap: layer.wrap,
            local,
            weights: Some(weights),
        }
        .run()
        .map_err(|source| LayerError::Sampling {
            clip: layer.clip,
            source,
        })?;
        let targets = &clip.morph_targets;
        check_finite(local, weights, |j| {
            targets
                .iter()
                .find(|&&(t, _)| t == j)
                .map_or(0, |&(_, width)| width)
        })
    }

    /// Steps 3 and 4: masks expanded, clips sampled, additive deltas taken.
    fn sample_layers(&mut self, layers: &[Layer<'_>]) -> Result<(), LayerError> {
        let rest = self.skeleton.rest_pose();
        let n = rest.len();
        if self.slots.len() < layers.len() {
            self.slots.resize_with(layers.len(), Slot::default);
        }
        for (layer, slot) in layers.iter().zip(&mut self.slots) {
            slot.mask.clear();
            if let Some(mask) = layer.mask {
                slot.mask.resize(n, 0.0);
                for subtree in mask {
                    slot.mask[self.skeleton.subtree(subtree.root)].fill(subtree.weight);
                }
            }
            if layer.weight == 0.0 {
                continue;
            }
            let clip = &mut self.clips[layer.clip];
            slot.pose.clear();
            slot.pose.extend_from_slice(rest);
            let sampled_weights = if layer.additive {
                None
            } else {
                if !clip.morph_targets.is_empty() {
                    slot.weights.resize_with(n, Vec::new);
                }
                for &(joint, width) in &clip.morph_targets {
                    if slot.weights[joint].len() < width {
                        slot.weights[joint].resize(width, 0.0);
                    }
                }
                Some(slot.weights.as_mut_slice())
            };
            let sampling = |source| LayerError::Sampling {
                clip: layer.clip,
                source,
            };
            SamplingJob {
                animation: &clip.animation,
                context: &mut clip.context,
                time: layer.time,
                wrap: layer.wrap,
                local: &mut slot.pose,
                weights: sampled_weights,
            }
            .run()
            .map_err(sampling)?;
            if layer.additive {
                let reference = match &mut clip.reference {
                    Some(reference) => reference,
                    None => {
                        let mut reference = rest.to_vec();
                        clip.animation
                            .sample(&mut clip.context, 0.0, Wrap::Clamp, &mut reference)
                            .map_err(sampling)?;
                        clip.reference.insert(reference)
                    }
                };
                slot.delta.resize(n, Transform::IDENTITY);
                additive_delta(reference, &slot.pose, &mut slot.delta)?;
            }
        }
        Ok(())
    }

    /// Step 5.
    fn blend(&mut self, layers: &[Layer<'_>], local: &mut [Transform]) -> Result<(), LayerError> {
        let mut normal = recycle_layers(std::mem::take(&mut self.spare_layers));
        let mut additive = recycle_additive(std::mem::take(&mut self.spare_additive));
        for (layer, slot) in layers.iter().zip(&self.slots) {
            let joint_weights = (!slot.mask.is_empty()).then_some(slot.mask.as_slice());
            if !layer.additive && layer.weight > 0.0 {
                normal.push(BlendLayer {
                    pose: &slot.pose,
                    weight: layer.weight,
                    joint_weights,
                });
            } else if layer.additive && layer.weight != 0.0 && !slot.delta.is_empty() {
                additive.push(AdditiveLayer {
                    delta: &slot.delta,
                    weight: layer.weight,
                    joint_weights,
                });
            }
        }
        let blended = BlendingJob {
            rest: self.skeleton.rest_pose(),
            layers: &normal,
            additive: &additive,
            threshold: DEFAULT_THRESHOLD,
            output: local,
        }
        .run();
        self.spare_layers = recycle_layers(normal);
        self.spare_additive = recycle_additive(additive);
        Ok(blended?)
    }

    /// Step 6, into `weights` for the joints with `morph_totals > 0`.
    fn blend_morph_weights(&mut self, layers: &[Layer<'_>], weights: &mut [Vec<f32>]) {
        for sum in &mut self.morph_sums {
            sum.clear();
        }
        self.morph_totals.fill(0.0);
        for (layer, slot) in layers.iter().zip(&self.slots) {
            if layer.additive || layer.weight <= 0.0 {
                continue;
            }
            for &(joint, width) in &self.clips[layer.clip].morph_targets {
                let mask = slot.mask.get(joint).copied().unwrap_or(1.0);
                let w = layer.weight * mask;
                if w <= 0.0 {
                    continue;
                }
                let source = &slot.weights[joint][..width];
                let sum = &mut self.morph_sums[joint];
                if sum.len() < source.len() {
                    sum.resize(source.len(), 0.0);
                }
                for (s, v) in sum.iter_mut().zip(source) {
                    *s += w * v;
                }
                self.morph_totals[joint] += w;
            }
        }
        for ((out, sum), &total) in weights
            .iter_mut()
            .zip(&self.morph_sums)
            .zip(&self.morph_totals)
        {
            if total > 0.0 {
                if out.len() < sum.len() {
                    out.resize(sum.len(), 0.0);
                }
                for (o, s) in out.iter_mut().zip(sum) {
                    *o = s / total;
                }
            }
        }
    }
}

/// The blends that step 2 does as a copy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shortcut {
    /// No layer has weight ≠ 0.
    Rest,
    /// The layer at this index, alone.
    Lone(usize),
}

/// Whether step 2 applies, and how.
fn copy_of(layers: &[Layer<'_>]) -> Option<Shortcut> {
    let no_additive = layers.iter().all(|l| !l.additive || l.weight == 0.0);
    let mut normal = layers
        .iter()
        .enumerate()
        .filter(|(_, l)| !l.additive && l.weight > 0.0);
    let Some((index, lone)) = normal.next() else {
        return no_additive.then_some(Shortcut::Rest);
    };
    let alone = normal.next().is_none()
        && no_additive
        && lone.mask.is_none()
        && lone.weight >= DEFAULT_THRESHOLD;
    alone.then_some(Shortcut::Lone(index))
}

/// Step 7: every written value finite; `written(joint)` is how many of the joint's morph
/// weights were written.
fn check_finite(
    local: &[Transform],
    weights: &[Vec<f32>],
    written: impl Fn(usize) -> usize,
) -> Result<(), LayerError> {
    if let Some(joint) = local.iter().position(|t| !t.is_finite()) {
        return Err(LayerError::NonFiniteResult {
            what: "pose",
            joint,
        });
    }
    let bad = |(j, w): &(usize, &Vec<f32>)| {
        let n = written(*j).min(w.len());
        w[..n].iter().any(|x| !x.is_finite())
    };
    if let Some((joint, _)) = weights.iter().enumerate().find(bad) {
        return Err(LayerError::NonFiniteResult {
            what: "morph weights",
            joint,
        });
    }
    Ok(())
}

// The blending job borrows the scratch poses for one call; these keep the lists'
// allocations across calls. The vectors are emptied first (the maps never run), and
// collecting a vector's own iterator into a vector of a same-sized type reuses its
// allocation (the no-allocation test checks that).
fn recycle_layers<'b>(mut layers: Vec<BlendLayer<'_>>) -> Vec<BlendLayer<'b>> {
    layers.clear();
    let unborrowed = |l: BlendLayer<'_>| BlendLayer {
        pose: &[],
        weight: l.weight,
        joint_weights: None,
    };
    layers.into_iter().map(unborrowed).collect()
}

fn recycle_additive<'b>(mut layers: Vec<AdditiveLayer<'_>>) -> Vec<AdditiveLayer<'b>> {
    layers.clear();
    let unborrowed = |l: AdditiveLayer<'_>| AdditiveLayer {
        delta: &[],
        weight: l.weight,
        joint_weights: None,
    };
    layers.into_iter().map(unborrowed).collect()
}
