//! The runtime form of a [`Clip`]: built once, immutable while frames run, laid out so
//! that sampling streams through memory.
//!
//! ```text
//!  Clip (one Track per property per joint)
//!    │  Animation::new: validate, then group tracks that share
//!    │  (property, interpolation, key times)
//!    ▼
//!  KeyGroup { times[K], joints[M], values[key][entry][component][lane] }
//!    one cursor per group; at time t the group's keys k and k+1 for all M joints
//!    are two contiguous blocks, interpolated LANES joints at a time
//! ```
//!
//! glTF exporters usually share one key-time accessor between all channels of an
//! animation, so a clip of hundreds of tracks typically becomes three groups: the key
//! search runs once per group per frame, not once per track.

use crate::clip::{Clip, Interpolation, Track, WeightsTrack};
use glam::{Quat, Vec3};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// Joints interpolated together in one SIMD chunk; groups are padded to a multiple.
pub(crate) const LANES: usize = 8;

/// Which part of a joint's [`puppetry_rig::Transform`] a track animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Property {
    /// Translation (metres, parent space).
    Translation,
    /// Rotation (unit quaternion).
    Rotation,
    /// Scale (unitless).
    Scale,
    /// Morph target weights.
    Weights,
}

impl Property {
    /// The glTF `channel.target.path` spelling.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Translation => "translation",
            Self::Rotation => "rotation",
            Self::Scale => "scale",
            Self::Weights => "weights",
        }
    }
}

impl std::fmt::Display for Property {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a [`Clip`] cannot become an [`Animation`]. Each variant names the track as
/// `property` + index into the clip's list of that property's tracks.
#[derive(Debug, Error, PartialEq)]
pub enum AnimationError {
    /// The track targets a joint the skeleton does not have. Build the animation with
    /// the joint count of the skeleton the clip was imported against.
    #[error(
        "{property} track {track} animates joint {joint}, but the skeleton has {joint_count} joints"
    )]
    JointOutOfRange {
        /// The animated property.
        property: Property,
        /// Index of the track in the clip's list for that property.
        track: usize,
        /// The joint index found.
        joint: u32,
        /// Joints in the skeleton.
        joint_count: usize,
    },
    /// A track without keys.
    #[error("{property} track {track} has no keys")]
    NoKeys {
        /// The animated property.
        property: Property,
        /// Index of the track.
        track: usize,
    },
    /// A key time that is NaN or infinite.
    #[error("{property} track {track}: key {key} has time {time}, which is not finite")]
    NonFiniteTime {
        /// The animated property.
        property: Property,
        /// Index of the track.
        track: usize,
        /// Index of the key.
        key: usize,
        /// The time found.
        time: f32,
    },
    /// Key times that go backwards.
    #[error(
        "{property} track {track}: key {key} at {time} s comes before the previous key at {previous} s"
    )]
    TimesDecrease {
        /// The animated property.
        property: Property,
        /// Index of the track.
        track: usize,
        /// Index of the key.
        key: usize,
        /// Its time, seconds.
        time: f32,
        /// The previous key's time, seconds.
        previous: f32,
    },
    /// The number of values does not match the keys (× 3 for CUBICSPLINE, × width for
    /// weights).
    #[error(
        "{property} track {track}: {keys} {interpolation} keys need {expected} values, found {found}"
    )]
    ValueCount {
        /// The animated property.
        property: Property,
        /// Index of the track.
        track: usize,
        /// Interpolation (sets values per key).
        interpolation: &'static str,
        /// Number of keys.
        keys: usize,
        /// Values needed.
        expected: usize,
        /// Values present.
        found: usize,
    },
    /// A key value with a NaN or infinite component.
    #[error("{property} track {track}: value {value} is not finite")]
    NonFiniteValue {
        /// The animated property.
        property: Property,
        /// Index of the track.
        track: usize,
        /// Index of the value.
        value: usize,
    },
    /// A weights track with zero weights per key.
    #[error("weights track {track} has width 0")]
    ZeroWidth {
        /// Index of the track.
        track: usize,
    },
    /// Two tracks animate the same property of the same joint (glTF forbids this).
    #[error("{property} tracks {first} and {second} both animate joint {joint}")]
    DuplicateTarget {
        /// The animated property.
        property: Property,
        /// The joint.
        joint: u32,
        /// Index of the first track.
        first: usize,
        /// Index of the second track.
        second: usize,
    },
    /// The clip's duration is negative or not finite.
    #[error("clip duration {duration} s is negative or not finite")]
    BadDuration {
        /// The duration found, seconds.
        duration: f32,
    },
}

/// Tracks of one property that share interpolation and key times, stored structure-of-
/// arrays: `values[((key · entries + entry) · components + component) · lanes + slot]`
/// where `entries` is 3 for CUBICSPLINE (in-tangent, value, out-tangent) and 1
/// otherwise, and slot `s < joints.len()` belongs to joint `joints[s]`. Padding slots
/// repeat the last real one.
#[derive(Clone, Debug)]
pub(crate) struct KeyGroup {
    pub property: Property,
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    pub joints: Vec<u32>,
    /// `joints[s] == joints[0] + s` for every slot.
    pub dense: bool,
    pub lanes: usize,
    pub values: Vec<f32>,
    /// Sampled as part of a [`Bundle`] (by the SIMD path).
    pub bundled: bool,
}

/// A rotation group with the translation and scale groups over exactly the same joints
/// (none CUBICSPLINE): the SIMD path samples all three in one pass, writing each
/// joint's transform once instead of once per property.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Bundle {
    pub translation: Option<usize>,
    pub rotation: usize,
    pub scale: Option<usize>,
}

impl KeyGroup {
    pub fn components(&self) -> usize {
        if self.property == Property::Rotation {
            4
        } else {
            3
        }
    }

    pub fn entries(&self) -> usize {
        if self.interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        }
    }

    /// Values of one entry of one key: `components × lanes` floats.
    #[inline]
    pub fn block(&self, key: usize, entry: usize) -> &[f32] {
        let size = self.components() * self.lanes;
        let start = (key * self.entries() + entry) * size;
        &self.values[start..start + size]
    }
}

/// One morph-weights track, keys stored per key: `values[(key · entries + entry) · width
/// + i]`.
#[derive(Clone, Debug)]
pub(crate) struct WeightsChannel {
    pub joint: u32,
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    pub width: usize,
    pub values: Vec<f32>,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// A clip ready to sample: validated, with tracks grouped and laid out for SIMD.
/// Immutable; share it between any number of characters, each with its own
/// [`crate::SamplingContext`].
#[derive(Clone, Debug)]
pub struct Animation {
    pub(crate) id: u64,
    name: String,
    duration: f32,
    joint_count: usize,
    pub(crate) groups: Vec<KeyGroup>,
    pub(crate) bundles: Vec<Bundle>,
    /// The bundle that animates translation, rotation and scale of every joint (then
    /// the only key groups), if there is one: the fused [`crate::SampleBlendJob`] path.
    pub(crate) covering: Option<Bundle>,
    pub(crate) weights: Vec<WeightsChannel>,
    animated: Vec<bool>,
}

fn check_times(property: Property, track: usize, times: &[f32]) -> Result<(), AnimationError> {
    if times.is_empty() {
        return Err(AnimationError::NoKeys { property, track });
    }
    for (key, &time) in times.iter().enumerate() {
        if !time.is_finite() {
            return Err(AnimationError::NonFiniteTime {
                property,
                track,
                key,
                time,
            });
        }
        if key > 0 && time < times[key - 1] {
            return Err(AnimationError::TimesDecrease {
                property,
                track,
                key,
                time,
                previous: times[key - 1],
            });
        }
    }
    Ok(())
}

fn entries_of(interpolation: Interpolation) -> usize {
    if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    }
}

fn check_count(
    property: Property,
    track: usize,
    interpolation: Interpolation,
    keys: usize,
    per_key: usize,
    found: usize,
) -> Result<(), AnimationError> {
    let expected = keys * entries_of(interpolation) * per_key;
    if found != expected {
        return Err(AnimationError::ValueCount {
            property,
            track,
            interpolation: interpolation.as_str(),
            keys,
            expected,
            found,
        });
    }
    Ok(())
}

/// A track of any TRS property seen as flat components.
trait Components: Copy {
    const N: usize;
    fn component(&self, c: usize) -> f32;
}

impl Components for Vec3 {
    const N: usize = 3;
    fn component(&self, c: usize) -> f32 {
        self[c]
    }
}

impl Components for Quat {
    const N: usize = 4;
    fn component(&self, c: usize) -> f32 {
        [self.x, self.y, self.z, self.w][c]
    }
}

/// Key-time bits, so identical time arrays group together.
type GroupKey = (Property, Interpolation, Vec<u32>);

/// Tracks sorted into groups while an [`Animation`] is built.
struct Planner {
    joint_count: usize,
    duration: f32,
    animated: Vec<bool>,
    index: HashMap<GroupKey, usize>,
    groups: Vec<KeyGroup>,
    members: Vec<Vec<usize>>,
}

impl Planner {
    fn plan<T: Components>(
        &mut self,
        property: Property,
        tracks: &[Track<T>],
    ) -> Result<(), AnimationError> {
        let joint_count = self.joint_count;
        let mut owner: HashMap<u32, usize> = HashMap::new();
        for (i, track) in tracks.iter().enumerate() {
            let joint = track.joint.0;
            if track.joint.get() >= joint_count {
                return Err(AnimationError::JointOutOfRange {
                    property,
                    track: i,
                    joint,
                    joint_count,
                });
            }
            if let Some(&first) = owner.get(&joint) {
                return Err(AnimationError::DuplicateTarget {
                    property,
                    joint,
                    first,
                    second: i,
                });
            }
            owner.insert(joint, i);
            check_times(property, i, &track.times)?;
            check_count(
                property,
                i,
                track.interpolation,
                track.times.len(),
                1,
                track.values.len(),
            )?;
            for (v, value) in track.values.iter().enumerate() {
                if (0..T::N).any(|c| !value.component(c).is_finite()) {
                    return Err(AnimationError::NonFiniteValue {
                        property,
                        track: i,
                        value: v,
                    });
                }
            }
            self.duration = self.duration.max(*track.times.last().unwrap_or(&0.0));
            self.animated[track.joint.get()] = true;
            let key = (
                property,
                track.interpolation,
                track.times.iter().map(|t| t.to_bits()).collect(),
            );
            let (groups, members) = (&mut self.groups, &mut self.members);
            let g = *self.index.entry(key).or_insert_with(|| {
                groups.push(KeyGroup {
                    property,
                    interpolation: track.interpolation,
                    times: track.times.clone(),
                    joints: Vec::new(),
                    dense: false,
                    lanes: 0,
                    values: Vec::new(),
                    bundled: false,
                });
                members.push(Vec::new());
                groups.len() - 1
            });
            members[g].push(i);
        }
        Ok(())
    }
}

/// Pairs every rotation group with the translation and scale groups (if any) that
/// animate exactly its joints, when none of them is CUBICSPLINE, and marks them
/// bundled. Rotation groups without a partner stay on their own.
fn bundle(groups: &mut [KeyGroup]) -> Vec<Bundle> {
    let mut bundles = Vec::new();
    for r in 0..groups.len() {
        let candidate = |g: &KeyGroup| {
            !g.bundled && g.interpolation != Interpolation::CubicSpline && !g.joints.is_empty()
        };
        if groups[r].property != Property::Rotation || !candidate(&groups[r]) {
            continue;
        }
        let partner = |groups: &[KeyGroup], property: Property| {
            groups.iter().position(|g| {
                g.property == property && candidate(g) && g.joints == groups[r].joints
            })
        };
        let translation = partner(groups, Property::Translation);
        let scale = partner(groups, Property::Scale);
        if translation.is_none() && scale.is_none() {
            continue;
        }
        for g in [Some(r), translation, scale].into_iter().flatten() {
            groups[g].bundled = true;
        }
        bundles.push(Bundle {
            translation,
            rotation: r,
            scale,
        });
    }
    bundles
}

impl Animation {
    /// Validates `clip` against a skeleton of `joint_count` joints and builds the
    /// runtime form.
    ///
    /// # Errors
    /// An out-of-range joint, a track without keys, non-finite or decreasing times,
    /// a value count that does not match the keys, non-finite values, a zero-width
    /// weights track, two tracks on one target, or a bad duration.
    pub fn new(clip: &Clip, joint_count: usize) -> Result<Self, AnimationError> {
        if !clip.duration.is_finite() || clip.duration < 0.0 {
            return Err(AnimationError::BadDuration {
                duration: clip.duration,
            });
        }
        let mut planner = Planner {
            joint_count,
            duration: clip.duration,
            animated: vec![false; joint_count],
            index: HashMap::new(),
            groups: Vec::new(),
            members: Vec::new(),
        };

        fn fill<T: Components>(group: &mut KeyGroup, tracks: &[Track<T>], members: &[usize]) {
            let mut order: Vec<usize> = members.to_vec();
            order.sort_by_key(|&i| tracks[i].joint.0);
            let m = order.len();
            let lanes = m.div_ceil(LANES) * LANES;
            let keys = group.times.len();
            let entries = entries_of(group.interpolation);
            let mut values = vec![0.0f32; keys * entries * T::N * lanes];
            for key in 0..keys {
                for entry in 0..entries {
                    for c in 0..T::N {
                        let base = ((key * entries + entry) * T::N + c) * lanes;
                        for slot in 0..lanes {
                            let track = &tracks[order[slot.min(m - 1)]];
                            values[base + slot] = track.values[key * entries + entry].component(c);
                        }
                    }
                }
            }
            group.joints = order.iter().map(|&i| tracks[i].joint.0).collect();
            group.dense = group
                .joints
                .iter()
                .enumerate()
                .all(|(s, &j)| j as usize == group.joints[0] as usize + s);
            group.lanes = lanes;
            group.values = values;
        }

        planner.plan(Property::Translation, &clip.translations)?;
        let first_rotation = planner.groups.len();
        planner.plan(Property::Rotation, &clip.rotations)?;
        let first_scale = planner.groups.len();
        planner.plan(Property::Scale, &clip.scales)?;
        let Planner {
            mut duration,
            animated,
            mut groups,
            members,
            ..
        } = planner;
        for g in 0..groups.len() {
            let group = &mut groups[g];
            if g >= first_scale {
                fill(group, &clip.scales, &members[g]);
            } else if g >= first_rotation {
                fill(group, &clip.rotations, &members[g]);
            } else {
                fill(group, &clip.translations, &members[g]);
            }
        }

        let bundles = bundle(&mut groups);
        let covering = bundles.first().copied().filter(|b| {
            let r = &groups[b.rotation];
            groups.len() == 3
                && b.translation.is_some()
                && b.scale.is_some()
                && r.dense
                && r.joints.first() == Some(&0)
                && r.joints.len() == joint_count
        });
        let weights = Self::weights_channels(&clip.weights, joint_count, &mut duration)?;
        Ok(Self {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            name: clip.name.clone(),
            duration,
            joint_count,
            groups,
            bundles,
            covering,
            weights,
            animated,
        })
    }

    fn weights_channels(
        tracks: &[WeightsTrack],
        joint_count: usize,
        duration: &mut f32,
    ) -> Result<Vec<WeightsChannel>, AnimationError> {
        let property = Property::Weights;
        let mut owner: HashMap<u32, usize> = HashMap::new();
        let mut out = Vec::with_capacity(tracks.len());
        for (i, track) in tracks.iter().enumerate() {
            let joint = track.joint.0;
            if track.joint.get() >= joint_count {
                return Err(AnimationError::JointOutOfRange {
                    property,
                    track: i,
                    joint,
                    joint_count,
                });
            }
            if let Some(&first) = owner.get(&joint) {
                return Err(AnimationError::DuplicateTarget {
                    property,
                    joint,
                    first,
                    second: i,
                });
            }
            owner.insert(joint, i);
            if track.width == 0 {
                return Err(AnimationError::ZeroWidth { track: i });
            }
            check_times(property, i, &track.times)?;
            check_count(
                property,
                i,
                track.interpolation,
                track.times.len(),
                track.width,
                track.values.len(),
            )?;
            if let Some(v) = track.values.iter().position(|x| !x.is_finite()) {
                return Err(AnimationError::NonFiniteValue {
                    property,
                    track: i,
                    value: v,
                });
            }
            *duration = duration.max(*track.times.last().unwrap_or(&0.0));
            out.push(WeightsChannel {
                joint,
                interpolation: track.interpolation,
                times: track.times.clone(),
                width: track.width,
                values: track.values.clone(),
            });
        }
        Ok(out)
    }

    /// The clip's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Duration in seconds: the clip's duration, or its last key time if later. Looping
    /// wraps time into `[0, duration)`.
    #[must_use]
    pub fn duration(&self) -> f32 {
        self.duration
    }

    /// Joint count of the skeleton this animation was built for; sampling outputs must
    /// be at least this long.
    #[must_use]
    pub fn joint_count(&self) -> usize {
        self.joint_count
    }

    /// Key cursors a [`crate::SamplingContext`] needs for this animation (one per key
    /// group and one per weights track).
    #[must_use]
    pub fn cursor_count(&self) -> usize {
        self.groups.len() + self.weights.len()
    }

    /// Number of key groups (tracks sharing property, interpolation and key times).
    #[must_use]
    pub fn group_count(&self) -> usize {
        self.groups.len()
    }

    /// True when some track animates a translation, rotation or scale of `joint`.
    #[must_use]
    pub fn animates(&self, joint: puppetry_rig::JointIndex) -> bool {
        self.animated.get(joint.get()).copied().unwrap_or(false)
    }

    /// The joints with morph-weight tracks, with the number of weights each track
    /// writes, in track order.
    pub fn weight_targets(&self) -> impl Iterator<Item = (puppetry_rig::JointIndex, usize)> + '_ {
        self.weights
            .iter()
            .map(|w| (puppetry_rig::JointIndex(w.joint), w.width))
    }
}
