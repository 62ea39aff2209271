//! puppetry's session layer, between the core crates and the front ends (the command line,
//! suites, the viewer): one [`Model`] and [`Frame`], one [`spec`] type per concept
//! ([`ModelSpec`], [`PoseSpec`], [`IkSpec`], [`RenderSpec`], [`CaseSpec`]) with one parser,
//! one set of defaults and one set of rules, and [`RenderSession`].
//!
//! ```text
//!  ModelSpec ─▶ Model::open ─▶ Model { asset, rig, constraints, animations }
//!  PoseSpec  ─▶ Animator::new ─▶ frame_at(t) ─▶ Frame { local, world, weights } + IK reports
//!  RenderSpec ─▶ RenderSession::new(model, pose, render, times) ─▶ render(t) ─▶ RgbaImage
//! ```
#![warn(missing_docs)]

pub mod demo;
mod model;
pub mod pose_json;
pub mod retarget;
mod session;
pub mod spec;

pub use model::{DEMO_SOURCE, Frame, Model, ModelError, read_rig};
pub use pose_json::PoseJson;
pub use session::{Aabb, Animator, RenderSession, RenderSessionError, dof_axes, frame_bounds};
pub use spec::{CaseSpec, ChainRef, ClipRef, IkSpec, IkSpecError, ModelSpec, PoseSpec, RenderSpec};

pub use puppetry_anim as anim;
pub use puppetry_assets as assets;
pub use puppetry_gltf as gltf;
pub use puppetry_ik as ik;
pub use puppetry_render as gpu;
pub use puppetry_rig as rig;
pub use puppetry_script as script;

pub mod picture;
pub use picture::{bound_times, frame_settings, lights_note, morph_weights, renderer_options};
