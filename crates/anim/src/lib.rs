//! Keyframe animation: clips, sampling, blending, additive layers, masks, cross-fades.
#![warn(missing_docs)]

mod clip;

pub use clip::{Clip, Interpolation, Track, WeightsTrack};
