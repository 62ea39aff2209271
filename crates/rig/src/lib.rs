//! The joint hierarchy of puppetry: transforms, skeletons, local→model, joint kinds and
//! limits, Denavit–Hartenberg chains, and CPU reference skinning.
//!
//! Data flows one way: a [`RawSkeleton`] (any order) is built once into an immutable
//! [`Skeleton`] (parents before children); a pose is a slice of joint-local
//! [`Transform`]s; [`local_to_model`] turns it into model-space matrices; [`skinning`]
//! deforms vertices with them.
#![warn(missing_docs)]

pub mod dh;
mod joint;
pub mod rigfile;
mod skeleton;
pub mod skinning;
mod transform;

pub use dh::{DhChain, DhJoint, DhRow};
pub use glam;
pub use joint::JointKind;
pub use rigfile::{RigFile, RigFileError, RigFileProblem};
pub use skeleton::{
    JointIndex, RawJoint, RawSkeleton, Skeleton, SkeletonError, local_to_model,
    local_to_model_subtree,
};
pub use transform::Transform;
