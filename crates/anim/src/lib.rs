//! Keyframe animation: clips, sampling, blending, additive layers, masks, cross-fades.
//!
//! ```text
//!  Clip (imported) ──Animation::new──▶ Animation (validated, SIMD layout, shared)
//!                                          │
//!  time, SamplingContext (per character) ──┴─SamplingJob──▶ local pose + morph weights
//!                                                              │
//!  several poses, masks, deltas ──BlendingJob──▶ local pose ──▶ puppetry_rig::local_to_model
//! ```
//!
//! Every per-frame step validates its inputs up front, returns a `thiserror` error for
//! bad ones, and never allocates.
#![warn(missing_docs)]

mod animation;
mod blend;
mod clip;
mod quat;
mod sampling;
#[cfg(target_arch = "x86_64")]
mod simd;

pub use animation::{Animation, AnimationError, Property};
pub use blend::{
    AdditiveLayer, BlendError, BlendLayer, BlendingJob, CrossFade, DEFAULT_THRESHOLD,
    PoseLengthError, additive_delta, lerp_poses, set_subtree_weight, subtree_mask,
};
pub use clip::{Clip, Interpolation, Track, WeightsTrack};
pub use quat::{normalize_or, slerp};
pub use sampling::{SamplingContext, SamplingError, SamplingJob, Wrap};
