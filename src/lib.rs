//! puppetry: animate, solve and render rigged glTF characters.
//!
//! This crate is the command-line program and a facade over the workspace crates:
//! [`rig`] (joint hierarchy, FK, joint kinds, CPU skinning), [`anim`] (clips, sampling,
//! blending), [`ik`] (solvers), [`gltf`] (import/export). [`Model`] ties them together
//! for one frame:
//!
//! ```text
//!  Model::load ─▶ Asset + joint kinds ─▶ Model::evaluate(clip, t) ─▶ Frame { local, world, weights }
//!                                                 │
//!                                  Model::posed_positions(frame, instance, primitive)
//! ```
#![warn(missing_docs)]

pub use puppetry_anim as anim;
pub use puppetry_assets as assets;
pub use puppetry_gltf as gltf;
pub use puppetry_ik as ik;
pub use puppetry_render as gpu;
pub use puppetry_rig as rig;

mod ikspec;
mod model;
pub mod render;

pub use ikspec::{IkSpec, IkSpecError};
pub use model::{ClipRef, Frame, Model, ModelError};
