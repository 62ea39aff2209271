//! Retargeting: playing one humanoid's clip on another.
//!
//! ```text
//!  source Skeleton ─┐  HumanoidMap::auto (+ map file)   ┌─ Retargeter::new (rest poses,
//!  target Skeleton ─┴──────────▶ JointMap (pairs) ──────┘   facing, alignments, leg scale)
//!                                                              │
//!  source Clip ──Retargeter::retarget_clip (root motion, foot IK)──▶ Clip on the target
//!  source pose ──Retargeter::retarget_pose (per frame, no allocation)──▶ target pose
//! ```
//!
//! - [`Bone`]: the canonical humanoid bone set (Unity / VRM names).
//! - [`HumanoidMap`]: which joint of one skeleton is which bone — recognised from Mixamo,
//!   VRM, Unreal/Unity, Biped, Blender and BVH/CMU names, corrected by a TOML map file.
//! - [`JointMap`]: the (source joint, target joint) pairs: shared bones, then same names.
//! - [`Retargeter`]: rotations transferred relative to each rest pose in world space, the
//!   root scaled by the ratio of leg lengths, optional two-bone foot IK while the source
//!   foot is in contact, and [`RootMotion`] `keep | in-place | extract`.
#![warn(missing_docs)]

mod bone;
mod map;
mod retarget;

pub use bone::Bone;
pub use map::{HumanoidMap, JointMap, MAX_MAP_FILE, MapError, MapProblem, Pair};
pub use retarget::{
    MAX_FPS, MAX_FRAMES, MAX_KEYS, RetargetContext, RetargetError, RetargetOptions, Retargeted,
    Retargeter, RootMotion,
};
