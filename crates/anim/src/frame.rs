//! One evaluated pose of a skeleton — joint-local transforms, world matrices and morph
//! weights, by joint, and the values of animated non-joint properties — as the layer
//! stack, scripts and the session produce it: the one frame type every crate above `anim`
//! passes around.

use glam::Mat4;
use puppetry_rig::{Skeleton, Transform, local_to_model};

/// A pose of every joint of a skeleton.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Joint-local transforms (parent space, metres), by skeleton joint.
    pub local: Vec<Transform>,
    /// World matrices (the scene's model space, metres), by skeleton joint.
    pub world: Vec<Mat4>,
    /// Morph weights by skeleton joint: empty for a joint nothing gives weights to.
    pub weights: Vec<Vec<f32>>,
    /// Values of animated non-joint properties (material factors, texture transforms), by
    /// index into the model's property table (see [`crate::PropertyTrack`] and
    /// [`crate::blend_properties`]): empty where nothing animates the property (the file's
    /// value holds), and empty altogether for a model without such tracks.
    pub properties: Vec<Vec<f32>>,
}

impl Frame {
    /// The rest pose of `skeleton`, with world matrices and no morph weights.
    #[must_use]
    pub fn rest(skeleton: &Skeleton) -> Self {
        let local = skeleton.rest_pose().to_vec();
        let mut world = vec![Mat4::IDENTITY; skeleton.len()];
        local_to_model(skeleton, &local, &mut world);
        Self {
            local,
            world,
            weights: vec![Vec::new(); skeleton.len()],
            properties: Vec::new(),
        }
    }
}
