//! Keyframe animation: clips, sampling, blending, additive layers, masks, cross-fades.
//!
//! ```text
//!  Clip (imported) ──Animation::new──▶ Animation (validated, SIMD layout, shared)
//!                                          │
//!  time, SamplingContext (per character) ──┴─SamplingJob──▶ local pose + morph weights
//!                                                              │
//!  several poses, masks, deltas ──BlendingJob──▶ local pose ──▶ puppetry_rig::local_to_model
//!
//!  two animations + weights ──SampleBlendJob──▶ local pose   (sample both, blend; one
//!                                                            SIMD pass for baked clips)
//! ```
//!
//! Every per-frame step validates its inputs up front, returns a `thiserror` error for
//! bad ones, and never allocates.
//!
//! From an imported clip to a pose, once per frame:
//!
//! ```
//! use puppetry_anim::{Animation, Clip, Interpolation, SamplingContext, Track, Wrap};
//! use puppetry_rig::{JointIndex, Transform, glam::Vec3};
//!
//! let clip = Clip {
//!     duration: 1.0,
//!     translations: vec![Track {
//!         joint: JointIndex(0),
//!         interpolation: Interpolation::Linear,
//!         times: vec![0.0, 1.0],
//!         values: vec![Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)],
//!     }],
//!     ..Clip::default()
//! };
//! let rest = vec![Transform::IDENTITY; 2]; // skeleton.rest_pose() in real use
//! let animation = Animation::new(&clip, rest.len())?; // once per clip
//! let mut context = SamplingContext::for_animation(&animation); // once per character
//! let mut pose = rest.clone(); // joints the clip does not animate keep the rest pose
//! animation.sample(&mut context, 0.25, Wrap::Clamp, &mut pose)?;
//! assert_eq!(pose[0].translation, Vec3::new(0.0, 0.5, 0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

mod animation;
mod blend;
mod clip;
mod frame;
mod layers;
mod property;
mod quat;
mod sample_blend;
mod sampling;
#[cfg(target_arch = "x86_64")]
mod simd;

pub use animation::{Animation, AnimationError, Property};
pub use blend::{
    AdditiveLayer, BlendError, BlendLayer, BlendingJob, CrossFade, DEFAULT_THRESHOLD,
    PoseLengthError, additive_delta, lerp_poses, set_subtree_weight, subtree_mask,
};
pub use clip::{Clip, Interpolation, Track, WeightsTrack};
pub use frame::Frame;
pub use layers::{Layer, LayerError, LayerStack, LayerStackError, SubtreeWeight};
pub use property::{PropertyTrack, PropertyTrackError, blend_properties};
pub use quat::{normalize_or, slerp};
pub use sample_blend::{SampleBlendError, SampleBlendJob, SampledLayer};
pub use sampling::{SamplingContext, SamplingError, SamplingJob, Wrap};
