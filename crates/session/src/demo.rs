//! What the built-in demo shows when nothing else is asked for: the walk, the left hand
//! reaching for a point in front of it, the target drawn, at 0.25 s. The one owner of these
//! defaults for `render` and `view`.

use crate::spec::{ClipRef, PoseSpec, RenderSpec};

/// The demo's clip.
pub const CLIP: &str = "Walk";
/// The demo's IK request.
pub const IK: &str = "LeftUpperArm..LeftHand=0.32,1.12,0.38";
/// The demo's time, seconds.
pub const TIME: f32 = 0.25;

/// Fills in the demo's clip, IK request and target overlay when `pose` asks for nothing
/// (no clip, no IK, no script). Returns true when it did.
pub fn apply_defaults(pose: &mut PoseSpec, render: &mut RenderSpec) -> bool {
    if pose.clip.is_some() || !pose.ik.is_empty() || pose.script.is_some() {
        return false;
    }
    pose.clip = Some(ClipRef::Name(CLIP.into()));
    match IK.parse() {
        Ok(ik) => pose.ik.push(ik),
        Err(e) => log::error!("built-in demo IK request: {e}"),
    }
    render.overlay.0.targets = true;
    true
}
