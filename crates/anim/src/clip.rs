//! Keyframe clips as imported: one track per animated property of a joint.

use glam::{Quat, Vec3};
use puppetry_rig::JointIndex;

/// How a track interpolates between keys (glTF `sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Hold the previous key's value until the next key.
    Step,
    /// Linear (rotations: shortest-path slerp).
    Linear,
    /// Cubic Hermite; each key stores in-tangent, value, out-tangent (in that order).
    CubicSpline,
}

impl Interpolation {
    /// The glTF spelling.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Step => "STEP",
            Self::Linear => "LINEAR",
            Self::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// Keys of one property of one joint. For [`Interpolation::CubicSpline`], `values` holds
/// three entries per key (in-tangent, value, out-tangent); otherwise one. `times` are in
/// seconds, strictly increasing, finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Track<T> {
    /// The animated joint.
    pub joint: JointIndex,
    /// Interpolation between keys.
    pub interpolation: Interpolation,
    /// Key times, seconds, increasing.
    pub times: Vec<f32>,
    /// Key values (joint-local: translation in metres in parent space, rotation as unit
    /// quaternion, scale unitless).
    pub values: Vec<T>,
}

/// Keys of the morph-target weights of one node: `width` weights per value.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightsTrack {
    /// The node (as a joint of the scene skeleton) whose mesh is morphed.
    pub joint: JointIndex,
    /// Interpolation between keys.
    pub interpolation: Interpolation,
    /// Key times, seconds, increasing.
    pub times: Vec<f32>,
    /// Number of morph targets (weights per value).
    pub width: usize,
    /// `times.len() * width` values (× 3 for cubic spline: in-tangents, values,
    /// out-tangents, each `width` long, per key).
    pub values: Vec<f32>,
}

/// One animation clip.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clip {
    /// Name from the file (may be empty).
    pub name: String,
    /// Last key time over all tracks, seconds.
    pub duration: f32,
    /// Translation tracks.
    pub translations: Vec<Track<Vec3>>,
    /// Rotation tracks.
    pub rotations: Vec<Track<Quat>>,
    /// Scale tracks.
    pub scales: Vec<Track<Vec3>>,
    /// Morph weight tracks.
    pub weights: Vec<WeightsTrack>,
}

impl Clip {
    /// Number of tracks of all kinds (glTF channels).
    #[must_use]
    pub fn channel_count(&self) -> usize {
        self.translations.len() + self.rotations.len() + self.scales.len() + self.weights.len()
    }

    /// The interpolation modes used, each once, in STEP, LINEAR, CUBICSPLINE order.
    #[must_use]
    pub fn interpolations(&self) -> Vec<Interpolation> {
        let used: Vec<Interpolation> = self
            .translations
            .iter()
            .map(|t| t.interpolation)
            .chain(self.rotations.iter().map(|t| t.interpolation))
            .chain(self.scales.iter().map(|t| t.interpolation))
            .chain(self.weights.iter().map(|t| t.interpolation))
            .collect();
        [
            Interpolation::Step,
            Interpolation::Linear,
            Interpolation::CubicSpline,
        ]
        .into_iter()
        .filter(|i| used.contains(i))
        .collect()
    }
}
