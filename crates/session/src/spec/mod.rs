//! The specs every front end builds: the command line (clap `#[command(flatten)]`), suite
//! cases (TOML, through [`CaseSpec`]) and the viewer. One type per concept, one parser per
//! value, one set of defaults and rules.
//!
//! ```text
//!  ModelSpec  { scene, rig, bvh_scale }                           info pose render bake view suite
//!  PoseSpec   { clip, ik[], solver, ik_weight, ik_tolerance,      pose render bake view suite
//!               ik_iterations, script, skinning,
//!               retarget: RetargetSpec { retarget_from, map,      pose render view suite
//!                 source_map, root_motion, foot_ik, retarget_fps } (also `retarget`)
//!  RenderSpec { size, camera, eye, look_at, up, fov, ortho,       render view suite
//!               overlay, background, floor, msaa, tone_mapping,
//!               exposure, shading, adapter }
//! ```

mod case;
mod pose;
mod render;
mod retarget;
mod value;

pub use case::{CaseSpec, field_names};
pub use pose::{ChainRef, ClipRef, IkSpec, IkSpecError, MAX_IK_ITERATIONS, ModelSpec, PoseSpec};
pub use render::{MAX_VARIANT_NAME_LEN, RenderSpec};
pub use retarget::{RetargetSpec, RootMotionArg};
pub use value::{
    Adapter, BackgroundArg, Exposure, Grid, MAX_EXPOSURE, MAX_IMAGE_SIDE, MAX_SHADING_JOINT_LEN,
    Msaa, OnOff, Overlays, Preset, ShadingArg, Size, Skinning, SolverName, ToneMappingArg, Vec3Arg,
    from_text, numbers_or_text, parse_floats,
};
pub use value::{EnvironmentArg, LightsArg};
