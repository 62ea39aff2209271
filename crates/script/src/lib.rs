//! Rhai scripts that drive a puppetry character over time: clip layers and cross-fades,
//! IK chains with moving targets, FK/IK blending, joint limits and look-at constraints;
//! and baking the result into a plain keyframe clip.
//!
//! ```text
//!  Script::from_file ──▶ Script (sandboxed Rhai engine + AST)
//!                           │ ScriptedCharacter::new(skeleton, clips, joint kinds, script)
//!                           ▼ runs top level + setup() at t = 0
//!  t ──▶ ScriptedCharacter::evaluate(t):
//!         frame(t) ─ queries see the FK pose ─▶ FK (sample + blend layers) ─▶ IK chains
//!         ─▶ look-at ─▶ EvaluatedFrame { pose: anim::Frame, chains (reports), … }
//!  bake(&mut character, &BakeOptions) ──▶ (Clip, BakeStats)
//! ```
//!
//! The script API is documented in `docs/scripting.md`; the frame order in
//! [`character`].
#![warn(missing_docs)]

pub mod bake;
pub mod character;
mod controls;
mod engine;
mod error;
mod fk;
mod host;
mod meter;
mod script;
mod solve;
mod types;

pub use bake::{BakeError, BakeOptions, BakeStats, bake};
pub use character::{ChainFrame, EvaluatedFrame, LookAtFrame, ScriptedCharacter};
pub use engine::{Limits, sandboxed_engine};
pub use error::{Limit, Location, ScriptError};
pub use host::{
    ClipRetargeter, MAX_CHAINS, MAX_IK_ITERATIONS, MAX_RETARGETED_CLIPS, RetargetClip,
    RetargetRequest,
};
pub use meter::MAX_NESTING;
pub use puppetry_anim::Frame;
pub use script::Script;
pub use solve::SolveReport;
