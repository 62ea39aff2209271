//! Tracks of animated values that are not joint transforms — a material's base colour, a
//! texture transform's offset, a light's intensity: `width` floats per key, keyed by an
//! index into a property table the importer owns (anim does not know what the numbers
//! mean), and how layers of them blend.
//!
//! ```text
//!  PropertyTrack { property, interpolation, times, width, values } ──validate (once)
//!  t ──PropertyTrack::sample──▶ out[0..width]   STEP: key k · LINEAR: lerp · CUBICSPLINE:
//!                                               Hermite per component (as morph weights)
//!  layers (clip, weight, time) ──blend_properties──▶ values by property (Σ w·v / Σ w over
//!                                                    the layers whose clip animates it)
//! ```
//!
//! Before the first key the first value holds, after the last key the last value holds.

use crate::Layer;
#[cfg(test)]
use crate::Wrap;
use crate::clip::Interpolation;
use crate::sampling::{locate, sample_floats};
use thiserror::Error;

/// Keys of one animated non-joint property: `width` floats per value.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyTrack {
    /// Index into the property table of whoever built the track (for glTF:
    /// `puppetry_gltf::PropertyAnimation::properties`).
    pub property: usize,
    /// Interpolation between keys (per component; no slerp).
    pub interpolation: Interpolation,
    /// Key times, seconds, finite, not decreasing.
    pub times: Vec<f32>,
    /// Floats per value (1 for a factor, 2 for a UV offset, 4 for an RGBA colour).
    pub width: usize,
    /// `times.len() · width` values (× 3 for cubic spline: in-tangent, value,
    /// out-tangent, each `width` long, per key), finite.
    pub values: Vec<f32>,
}

/// Why a [`PropertyTrack`] cannot be sampled.
#[derive(Debug, Error, PartialEq)]
pub enum PropertyTrackError {
    /// A track without keys.
    #[error("property {property}: the track has no keys")]
    NoKeys {
        /// The track's property index.
        property: usize,
    },
    /// A width of 0.
    #[error("property {property}: the track's width is 0")]
    ZeroWidth {
        /// The track's property index.
        property: usize,
    },
    /// A key time that is not finite, or that comes before the previous one.
    #[error(
        "property {property}: key {key} has time {time}, which is not finite or comes before the previous key"
    )]
    BadTime {
        /// The track's property index.
        property: usize,
        /// Index of the key.
        key: usize,
        /// The time found.
        time: f32,
    },
    /// The number of values does not match the keys × width (× 3 for CUBICSPLINE).
    #[error("property {property}: {keys} {interpolation} keys of width {width} need {expected} values, found {found}", interpolation = interpolation.as_str())]
    ValueCount {
        /// The track's property index.
        property: usize,
        /// Keys in the track.
        keys: usize,
        /// Its interpolation.
        interpolation: Interpolation,
        /// Its width.
        width: usize,
        /// Values needed.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// A value that is NaN or infinite.
    #[error("property {property}: value {value} is not finite")]
    NonFiniteValue {
        /// The track's property index.
        property: usize,
        /// Index into `values`.
        value: usize,
    },
}

impl PropertyTrack {
    /// Checks every rule of the fields' docs.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn validate(&self) -> Result<(), PropertyTrackError> {
        let property = self.property;
        if self.times.is_empty() {
            return Err(PropertyTrackError::NoKeys { property });
        }
        if self.width == 0 {
            return Err(PropertyTrackError::ZeroWidth { property });
        }
        for (key, &time) in self.times.iter().enumerate() {
            let before = key.checked_sub(1).and_then(|k| self.times.get(k));
            if !time.is_finite() || before.is_some_and(|&b| time < b) {
                return Err(PropertyTrackError::BadTime {
                    property,
                    key,
                    time,
                });
            }
        }
        let entries = if self.interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let expected = self
            .times
            .len()
            .saturating_mul(entries)
            .saturating_mul(self.width);
        if self.values.len() != expected {
            return Err(PropertyTrackError::ValueCount {
                property,
                keys: self.times.len(),
                interpolation: self.interpolation,
                width: self.width,
                expected,
                found: self.values.len(),
            });
        }
        if let Some(value) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(PropertyTrackError::NonFiniteValue { property, value });
        }
        Ok(())
    }

    /// The last key time, seconds (0 without keys).
    #[must_use]
    pub fn end(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The value at `t` seconds into `out[..width]`. A track that fails
    /// [`Self::validate`], or an `out` shorter than the width, leaves `out` as it was.
    pub fn sample(&self, t: f32, out: &mut [f32]) {
        if self.validate().is_err() || out.len() < self.width || !t.is_finite() {
            return;
        }
        let mut cursor = 0;
        let (k0, k1, alpha) = locate(&self.times, &mut cursor, t);
        sample_floats(
            self.interpolation,
            &self.times,
            self.width,
            &self.values,
            (k0, k1, alpha),
            &mut out[..self.width],
        );
    }
}

/// Samples and blends the property tracks of `layers` into `out` (values by property
/// index, as long as the property table), as morph weights blend in
/// [`crate::LayerStack::evaluate`]: for every property some normal layer with weight > 0
/// animates, `Σ w·value / Σ w` over those layers; additive layers, masks (which weigh
/// joints) and properties no layer animates leave `out` as it was (empty: the file's
/// value holds). `tracks[c]` are the property tracks of clip `c` and `durations[c]` its
/// duration (for [`Wrap::Loop`]); a layer whose clip has no entry there animates nothing.
/// Tracks that fail [`PropertyTrack::validate`] or name a property outside `out` are
/// skipped (the importer validated them).
pub fn blend_properties(
    layers: &[Layer<'_>],
    tracks: &[Vec<PropertyTrack>],
    durations: &[f32],
    out: &mut [Vec<f32>],
) {
    let normal = |l: &&Layer<'_>| !l.additive && l.weight > 0.0 && l.weight.is_finite();
    // Each animated property's weight sum, once over the layers.
    let mut totals: Vec<f32> = vec![0.0; out.len()];
    let mut scratch: Vec<f32> = Vec::new();
    for layer in layers.iter().filter(normal) {
        for track in tracks.get(layer.clip).map_or(&[][..], Vec::as_slice) {
            if let Some(total) = totals.get_mut(track.property) {
                *total += layer.weight;
            }
        }
    }
    for (p, &total) in totals.iter().enumerate() {
        if total > 0.0 {
            out[p].clear();
        }
    }
    for layer in layers.iter().filter(normal) {
        let duration = durations.get(layer.clip).copied().unwrap_or(0.0);
        let t = layer.wrap.apply(layer.time, duration);
        for track in tracks.get(layer.clip).map_or(&[][..], Vec::as_slice) {
            let (Some(&total), Some(target)) =
                (totals.get(track.property), out.get_mut(track.property))
            else {
                continue;
            };
            if track.validate().is_err() {
                continue;
            }
            scratch.clear();
            scratch.resize(track.width, 0.0);
            track.sample(t, &mut scratch);
            if target.len() < track.width {
                target.resize(track.width, 0.0);
            }
            let w = layer.weight / total;
            for (o, v) in target.iter_mut().zip(&scratch) {
                *o += w * v;
            }
        }
    }
}

/// [`locate`] for a caller without a cursor (tests).
#[cfg(test)]
fn keys_at(times: &[f32], t: f32) -> (usize, usize, f32) {
    let mut cursor = 0;
    locate(times, &mut cursor, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation, values: Vec<f32>) -> PropertyTrack {
        PropertyTrack {
            property: 0,
            interpolation,
            times: vec![0.0, 2.0],
            width: 2,
            values,
        }
    }

    #[test]
    fn linear_step_and_cubic_match_closed_forms() {
        let mut out = [0.0; 2];
        let lin = track(Interpolation::Linear, vec![1.0, 0.0, 0.0, 4.0]);
        lin.sample(0.5, &mut out);
        assert_eq!(out, [0.75, 1.0]);
        lin.sample(-1.0, &mut out);
        assert_eq!(out, [1.0, 0.0]);
        lin.sample(9.0, &mut out);
        assert_eq!(out, [0.0, 4.0]);
        let step = track(Interpolation::Step, vec![1.0, 0.0, 0.0, 4.0]);
        step.sample(1.999, &mut out);
        assert_eq!(out, [1.0, 0.0]);
        step.sample(2.0, &mut out);
        assert_eq!(out, [0.0, 4.0]);
        // Hermite with p0 = 0, p1 = 1, out-tangent m0 = 1/s, in-tangent m1 = 0, dt = 2:
        // at s = 0.5: h00·0 + h10·dt·m0 + h01·1 + h11·dt·m1 = 0.125·2·1 + 0.5 = 0.75.
        let cubic = track(
            Interpolation::CubicSpline,
            vec![0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
        );
        cubic.sample(1.0, &mut out);
        assert!((out[0] - 0.75).abs() < 1e-6, "{out:?}");
        assert!((out[1] - 1.0).abs() < 1e-6, "{out:?}");
        assert_eq!(keys_at(&[0.0, 2.0], 1.0), (0, 1, 0.5));
    }

    #[test]
    fn validate_lists_each_failure() {
        let good = track(Interpolation::Linear, vec![0.0; 4]);
        assert_eq!(good.validate(), Ok(()));
        let mut t = good.clone();
        t.times.clear();
        t.values.clear();
        assert_eq!(
            t.validate(),
            Err(PropertyTrackError::NoKeys { property: 0 })
        );
        let mut t = good.clone();
        t.width = 0;
        assert_eq!(
            t.validate(),
            Err(PropertyTrackError::ZeroWidth { property: 0 })
        );
        let mut t = good.clone();
        t.times = vec![1.0, 0.5];
        assert!(matches!(
            t.validate(),
            Err(PropertyTrackError::BadTime { key: 1, .. })
        ));
        let mut t = good.clone();
        t.times[0] = f32::NAN;
        assert!(matches!(
            t.validate(),
            Err(PropertyTrackError::BadTime { key: 0, .. })
        ));
        let mut t = good.clone();
        t.values.push(0.0);
        assert!(matches!(
            t.validate(),
            Err(PropertyTrackError::ValueCount {
                expected: 4,
                found: 5,
                ..
            })
        ));
        let mut t = good.clone();
        t.values[3] = f32::INFINITY;
        assert_eq!(
            t.validate(),
            Err(PropertyTrackError::NonFiniteValue {
                property: 0,
                value: 3
            })
        );
        // A bad track samples nothing.
        let mut out = [7.0; 2];
        t.sample(0.5, &mut out);
        assert_eq!(out, [7.0; 2]);
    }

    #[test]
    fn layers_blend_by_normalised_weight_and_leave_the_rest() {
        let red_to_blue = PropertyTrack {
            property: 1,
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            width: 1,
            values: vec![0.0, 1.0],
        };
        let constant = PropertyTrack {
            values: vec![3.0, 3.0],
            ..red_to_blue.clone()
        };
        let tracks = vec![vec![red_to_blue], vec![constant]];
        let durations = [1.0, 1.0];
        let mut out = vec![Vec::new(); 3];
        blend_properties(&[Layer::new(0, 1.0, 0.25)], &tracks, &durations, &mut out);
        assert_eq!(out, [vec![], vec![0.25], vec![]]);
        // 1/4 of clip 0 at 0.5 and 3/4 of clip 1 (3): 0.125 + 2.25.
        blend_properties(
            &[Layer::new(0, 1.0, 0.5), Layer::new(1, 3.0, 0.5)],
            &tracks,
            &durations,
            &mut out,
        );
        assert_eq!(out[1], [2.375]);
        // Looping wraps into the clip; additive and zero-weight layers change nothing.
        let mut looped = Layer::new(0, 1.0, 1.25);
        looped.wrap = Wrap::Loop;
        let mut additive = Layer::new(1, 1.0, 0.0);
        additive.additive = true;
        blend_properties(
            &[looped, additive, Layer::new(1, 0.0, 0.0)],
            &tracks,
            &durations,
            &mut out,
        );
        assert_eq!(out[1], [0.25]);
        let mut kept = vec![Vec::new(), vec![9.0], Vec::new()];
        blend_properties(&[additive], &tracks, &durations, &mut kept);
        assert_eq!(kept[1], [9.0]);
    }
}
