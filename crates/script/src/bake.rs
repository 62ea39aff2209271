//! Baking: sample FK + script + IK at fixed frame times and turn the result into one plain
//! keyframe [`Clip`] that any glTF player reproduces.
//!
//! 1. Frame times `start + k / fps`, `k = 0, 1, …`, up to `end` (and `end` itself).
//! 2. [`ScriptedCharacter::evaluate`] at each, in order; the joint-local poses are kept.
//! 3. A track for every joint property that differs from the rest pose in some frame:
//!    translation and rotation, scale only where it changes, morph weights where a clip
//!    animates them. LINEAR interpolation (rotations: shortest-path slerp, the importer's).
//! 4. Greedy key reduction per track: from each kept key, the next kept key is the farthest
//!    one such that interpolating between the two reproduces every frame in between within
//!    the tolerance (distance in metres for translations, angle in radians for rotations,
//!    absolute difference for scales and weights). A constant track keeps one key.
//! 5. Check: the reduced clip is sampled with `puppetry_anim` at every frame time and
//!    compared with the frames; when a world joint position is off by more than
//!    [`BakeOptions::max_pose_error`] (errors add up along the hierarchy) the tolerances are
//!    halved and the reduction redone, down to keeping every key.
//!
//! Key times start at 0: clip time 0 is script time `start`.

use crate::character::ScriptedCharacter;
use crate::error::ScriptError;
use glam::{Mat4, Quat, Vec3};
use puppetry_anim::{
    Animation, Clip, Interpolation, SamplingContext, Track, WeightsTrack, Wrap, slerp,
};
use puppetry_rig::{JointIndex, Skeleton, Transform, local_to_model};
use thiserror::Error;

/// What to bake and how closely.
#[derive(Clone, Debug, PartialEq)]
pub struct BakeOptions {
    /// Frames per second, finite and > 0. Default 30.
    pub fps: f32,
    /// First frame time, script seconds. Default 0.
    pub start: f32,
    /// Last frame time, script seconds, ≥ `start`. Default 1.
    pub end: f32,
    /// Name of the baked clip. Default `"baked"`.
    pub name: String,
    /// Key reduction tolerance for translations, metres. Default 1e-5.
    pub position_tolerance: f32,
    /// Key reduction tolerance for rotations, radians. Default 1e-5.
    pub angle_tolerance: f32,
    /// Key reduction tolerance for scales and morph weights (absolute). Default 1e-5.
    pub value_tolerance: f32,
    /// Largest allowed distance between a joint's world position in the re-sampled clip
    /// and in the scripted frame, metres. Default 1e-4.
    pub max_pose_error: f32,
}

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            start: 0.0,
            end: 1.0,
            name: "baked".into(),
            position_tolerance: 1e-5,
            angle_tolerance: 1e-5,
            value_tolerance: 1e-5,
            max_pose_error: 1e-4,
        }
    }
}

/// The most frames one bake makes (a guard against a typo like `--fps 30000`).
pub const MAX_BAKE_FRAMES: usize = 1_000_000;

/// What the bake did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BakeStats {
    /// Frames sampled.
    pub frames: usize,
    /// Script time of clip time 0, seconds.
    pub start: f32,
    /// Joints with at least one track.
    pub joints: usize,
    /// Tracks (glTF channels) in the clip.
    pub tracks: usize,
    /// Keys before reduction (frames × tracks).
    pub keys_before: usize,
    /// Keys kept.
    pub keys_after: usize,
    /// Largest world-space joint position error of the re-sampled clip, metres.
    pub max_position_error: f32,
    /// Largest joint-local rotation error of the re-sampled clip, radians.
    pub max_angle_error: f32,
    /// How often the tolerances were halved to meet [`BakeOptions::max_pose_error`].
    pub refinements: u32,
}

impl BakeStats {
    /// Keys kept as a share of keys before reduction, in `[0, 1]` (1 for an empty bake).
    #[must_use]
    pub fn kept_ratio(&self) -> f32 {
        if self.keys_before == 0 {
            1.0
        } else {
            self.keys_after as f32 / self.keys_before as f32
        }
    }
}

impl std::fmt::Display for BakeStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames, {} joints, {} tracks, {} keys → {} ({:.1} %), max error {:.2e} m / {:.2e} rad",
            self.frames,
            self.joints,
            self.tracks,
            self.keys_before,
            self.keys_after,
            100.0 * self.kept_ratio(),
            self.max_position_error,
            self.max_angle_error
        )
    }
}

/// Why a bake failed.
#[derive(Debug, Error)]
pub enum BakeError {
    /// Frames per second not finite or not above 0.
    #[error("frames per second must be a finite number above 0, got {0}")]
    BadFps(f32),
    /// The time range is empty, reversed or not finite.
    #[error("bake range {start}..{end} is not a finite range with start ≤ end")]
    BadRange {
        /// First frame, seconds.
        start: f32,
        /// Last frame, seconds.
        end: f32,
    },
    /// A tolerance not finite or negative.
    #[error("bake tolerance {what} = {value} must be finite and ≥ 0")]
    BadTolerance {
        /// Which.
        what: &'static str,
        /// Its value.
        value: f32,
    },
    /// Too many frames.
    #[error("{frames} frames to bake is more than {MAX_BAKE_FRAMES}; lower --fps or the range")]
    TooManyFrames {
        /// Frames asked for.
        frames: usize,
    },
    /// The script failed at a frame.
    #[error("at t = {time} s: {source}")]
    Script {
        /// Script time of the frame, seconds.
        time: f32,
        /// The error.
        source: ScriptError,
    },
    /// The baked clip could not be prepared for the check (a bug, not bad input).
    #[error("the baked clip is invalid: {0}")]
    Internal(String),
}

/// The frame times of a bake, script seconds.
///
/// # Errors
/// Bad fps, range, or too many frames.
pub fn frame_times(fps: f32, start: f32, end: f32) -> Result<Vec<f32>, BakeError> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(BakeError::BadFps(fps));
    }
    if !(start.is_finite() && end.is_finite() && start <= end) {
        return Err(BakeError::BadRange { start, end });
    }
    let span = f64::from(end) - f64::from(start);
    let steps = (span * f64::from(fps) + 1e-6).floor();
    if steps + 2.0 > MAX_BAKE_FRAMES as f64 {
        return Err(BakeError::TooManyFrames {
            frames: steps as usize + 1,
        });
    }
    let mut times: Vec<f32> = (0..=steps as usize)
        .map(|k| (f64::from(start) + k as f64 / f64::from(fps)) as f32)
        .collect();
    let last = *times.last().unwrap_or(&start);
    if f64::from(end) - f64::from(last) > 1e-6 / f64::from(fps) {
        times.push(end);
    }
    Ok(times)
}

/// Bakes `character` over `options.start ..= options.end` (see the module doc). The frames
/// are evaluated in time order on the character as it is (bake a freshly made character to
/// start from `setup`).
///
/// # Errors
/// Bad options, or the script failing at some frame.
pub fn bake(
    character: &mut ScriptedCharacter,
    options: &BakeOptions,
) -> Result<(Clip, BakeStats), BakeError> {
    for (what, value) in [
        ("position_tolerance", options.position_tolerance),
        ("angle_tolerance", options.angle_tolerance),
        ("value_tolerance", options.value_tolerance),
        ("max_pose_error", options.max_pose_error),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(BakeError::BadTolerance { what, value });
        }
    }
    let times = frame_times(options.fps, options.start, options.end)?;
    let mut poses = Vec::with_capacity(times.len());
    let mut weights = Vec::with_capacity(times.len());
    for &t in &times {
        let frame = character
            .evaluate(t)
            .map_err(|source| BakeError::Script { time: t, source })?;
        poses.push(frame.pose.local);
        weights.push(frame.pose.weights);
    }
    let key_times: Vec<f32> = times.iter().map(|t| t - options.start).collect();
    let frames = Frames {
        skeleton: character.skeleton(),
        times: &key_times,
        poses: &poses,
        weights: &weights,
    };
    let mut tolerances = [
        options.position_tolerance,
        options.angle_tolerance,
        options.value_tolerance,
    ];
    let mut refinements = 0;
    loop {
        let clip = frames.reduce(&options.name, tolerances);
        let check = frames.check(&clip)?;
        let exhausted = tolerances.iter().all(|&t| t == 0.0) || refinements >= 24;
        if check.position <= options.max_pose_error || exhausted {
            let tracks = clip.channel_count();
            let stats = BakeStats {
                frames: times.len(),
                start: options.start,
                joints: animated_joints(&clip),
                tracks,
                keys_before: tracks * times.len(),
                keys_after: key_count(&clip),
                max_position_error: check.position,
                max_angle_error: check.angle,
                refinements,
            };
            return Ok((clip, stats));
        }
        refinements += 1;
        for t in &mut tolerances {
            *t = if refinements >= 20 { 0.0 } else { *t * 0.5 };
        }
    }
}

fn animated_joints(clip: &Clip) -> usize {
    let mut joints: Vec<JointIndex> = clip
        .translations
        .iter()
        .map(|t| t.joint)
        .chain(clip.rotations.iter().map(|t| t.joint))
        .chain(clip.scales.iter().map(|t| t.joint))
        .chain(clip.weights.iter().map(|t| t.joint))
        .collect();
    joints.sort_unstable();
    joints.dedup();
    joints.len()
}

fn key_count(clip: &Clip) -> usize {
    clip.translations
        .iter()
        .map(|t| t.times.len())
        .sum::<usize>()
        + clip.rotations.iter().map(|t| t.times.len()).sum::<usize>()
        + clip.scales.iter().map(|t| t.times.len()).sum::<usize>()
        + clip.weights.iter().map(|t| t.times.len()).sum::<usize>()
}

/// Angle between two rotations, radians (sign-blind: `q` and `−q` are the same).
fn angle_between(a: Quat, b: Quat) -> f32 {
    let d = a.conjugate() * b;
    2.0 * Vec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

/// Keys `0 = k_0 < k_1 < … < k_m = n − 1` such that for each span, `fits(a, b)` holds;
/// greedy (each span as long as it goes). A constant track (`fits` of the whole range and
/// all values equal to the first within tolerance, as `constant` says) keeps one key.
fn greedy_keys(n: usize, constant: bool, fits: impl Fn(usize, usize) -> bool) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    if n == 1 || constant {
        return vec![0];
    }
    let mut keys = vec![0];
    let mut anchor = 0;
    while anchor < n - 1 {
        let mut end = anchor + 1;
        while end + 1 < n && fits(anchor, end + 1) {
            end += 1;
        }
        keys.push(end);
        anchor = end;
    }
    keys
}

/// Greedy reduction of a linearly interpolated track of `values` at `times`, with
/// `lerp(a, b, alpha)` the importer's interpolation and `error(a, b)` the distance.
fn reduce<T: Copy>(
    times: &[f32],
    values: &[T],
    tolerance: f32,
    lerp: impl Fn(T, T, f32) -> T,
    error: impl Fn(T, T) -> f32,
) -> (Vec<f32>, Vec<T>) {
    let n = values.len();
    let constant = values.iter().all(|&v| error(values[0], v) <= tolerance);
    let fits = |a: usize, b: usize| {
        let span = times[b] - times[a];
        (a + 1..b).all(|i| {
            let alpha = if span > 0.0 {
                (times[i] - times[a]) / span
            } else {
                0.0
            };
            error(lerp(values[a], values[b], alpha), values[i]) <= tolerance
        })
    };
    let keys = greedy_keys(n, constant, fits);
    (
        keys.iter().map(|&k| times[k]).collect(),
        keys.iter().map(|&k| values[k]).collect(),
    )
}

struct Frames<'a> {
    skeleton: &'a Skeleton,
    /// Clip times, seconds from 0.
    times: &'a [f32],
    /// Joint-local pose per frame.
    poses: &'a [Vec<Transform>],
    /// Morph weights per frame, by joint.
    weights: &'a [Vec<Vec<f32>>],
}

struct Check {
    position: f32,
    angle: f32,
}

impl Frames<'_> {
    fn reduce(&self, name: &str, [pos_tol, angle_tol, value_tol]: [f32; 3]) -> Clip {
        let rest = self.skeleton.rest_pose();
        let mut clip = Clip {
            name: name.to_owned(),
            duration: self.times.last().copied().unwrap_or(0.0),
            ..Clip::default()
        };
        // Below this a property counts as "at rest" and needs no track.
        let same = 1e-7;
        for (j, rest_j) in rest.iter().enumerate() {
            let joint = JointIndex(j as u32);
            let translations: Vec<Vec3> = self.poses.iter().map(|p| p[j].translation).collect();
            if translations
                .iter()
                .any(|t| t.distance(rest_j.translation) > same)
            {
                let (times, values) = reduce(
                    self.times,
                    &translations,
                    pos_tol,
                    Vec3::lerp,
                    Vec3::distance,
                );
                clip.translations.push(linear(joint, times, values));
            }
            // Consecutive rotations in one hemisphere, as slerp on the short arc expects.
            let mut rotations: Vec<Quat> = Vec::with_capacity(self.poses.len());
            for p in self.poses {
                let q = p[j].rotation.normalize();
                let q = match rotations.last() {
                    Some(prev) if prev.dot(q) < 0.0 => -q,
                    _ => q,
                };
                rotations.push(q);
            }
            if rotations
                .iter()
                .any(|&q| angle_between(q, rest_j.rotation) > same)
            {
                let (times, values) =
                    reduce(self.times, &rotations, angle_tol, slerp, angle_between);
                clip.rotations.push(linear(joint, times, values));
            }
            let scales: Vec<Vec3> = self.poses.iter().map(|p| p[j].scale).collect();
            if scales
                .iter()
                .any(|s| (*s - rest_j.scale).abs().max_element() > same)
            {
                let (times, values) = reduce(self.times, &scales, value_tol, Vec3::lerp, |a, b| {
                    (a - b).abs().max_element()
                });
                clip.scales.push(linear(joint, times, values));
            }
            let width = self
                .weights
                .iter()
                .map(|w| w.get(j).map_or(0, Vec::len))
                .max()
                .unwrap_or(0);
            if width > 0 {
                let rows: Vec<Vec<f32>> = self
                    .weights
                    .iter()
                    .map(|w| {
                        let mut row = w.get(j).cloned().unwrap_or_default();
                        row.resize(width, 0.0);
                        row
                    })
                    .collect();
                let (times, values) = reduce_rows(self.times, &rows, value_tol);
                clip.weights.push(WeightsTrack {
                    joint,
                    interpolation: Interpolation::Linear,
                    times,
                    width,
                    values,
                });
            }
        }
        clip
    }

    /// Samples `clip` at every frame time and measures the worst errors against the frames.
    fn check(&self, clip: &Clip) -> Result<Check, BakeError> {
        let n = self.skeleton.len();
        let animation = Animation::new(clip, n).map_err(|e| BakeError::Internal(e.to_string()))?;
        let mut context = SamplingContext::for_animation(&animation);
        let mut local = self.skeleton.rest_pose().to_vec();
        let mut world = vec![Mat4::IDENTITY; n];
        let mut expected = vec![Mat4::IDENTITY; n];
        let mut worst = Check {
            position: 0.0,
            angle: 0.0,
        };
        for (&t, pose) in self.times.iter().zip(self.poses) {
            local.copy_from_slice(self.skeleton.rest_pose());
            animation
                .sample(&mut context, t, Wrap::Clamp, &mut local)
                .map_err(|e| BakeError::Internal(e.to_string()))?;
            local_to_model(self.skeleton, &local, &mut world);
            local_to_model(self.skeleton, pose, &mut expected);
            for j in 0..n {
                let d = world[j].w_axis.distance(expected[j].w_axis);
                worst.position = worst.position.max(d);
                worst.angle = worst
                    .angle
                    .max(angle_between(local[j].rotation, pose[j].rotation));
            }
        }
        Ok(worst)
    }
}

/// Greedy reduction of morph weight rows (each `width` long), flattened for a
/// [`WeightsTrack`].
fn reduce_rows(times: &[f32], rows: &[Vec<f32>], tolerance: f32) -> (Vec<f32>, Vec<f32>) {
    let diff = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    let constant = rows.iter().all(|r| diff(&rows[0], r) <= tolerance);
    let fits = |a: usize, b: usize| {
        let span = times[b] - times[a];
        (a + 1..b).all(|i| {
            let alpha = if span > 0.0 {
                (times[i] - times[a]) / span
            } else {
                0.0
            };
            rows[i]
                .iter()
                .zip(rows[a].iter().zip(&rows[b]))
                .all(|(v, (x, y))| (x + (y - x) * alpha - v).abs() <= tolerance)
        })
    };
    let keys = greedy_keys(rows.len(), constant, fits);
    (
        keys.iter().map(|&k| times[k]).collect(),
        keys.iter().flat_map(|&k| rows[k].iter().copied()).collect(),
    )
}

fn linear<T>(joint: JointIndex, times: Vec<f32>, values: Vec<T>) -> Track<T> {
    Track {
        joint,
        interpolation: Interpolation::Linear,
        times,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_cover_the_range() {
        let t = frame_times(10.0, 0.0, 1.0).unwrap();
        assert_eq!(t.len(), 11);
        assert!((t[10] - 1.0).abs() < 1e-6);
        let t = frame_times(4.0, 0.5, 1.6).unwrap();
        assert_eq!(t, vec![0.5, 0.75, 1.0, 1.25, 1.5, 1.6]);
        assert_eq!(frame_times(30.0, 2.0, 2.0).unwrap(), vec![2.0]);
        assert!(matches!(
            frame_times(0.0, 0.0, 1.0),
            Err(BakeError::BadFps(_))
        ));
        assert!(matches!(
            frame_times(30.0, 1.0, 0.0),
            Err(BakeError::BadRange { .. })
        ));
        assert!(matches!(
            frame_times(1e9, 0.0, 10.0),
            Err(BakeError::TooManyFrames { .. })
        ));
    }

    #[test]
    fn reduction_keeps_corners_of_a_polyline() {
        // A piecewise linear curve with corners at frames 0, 4, 10: exactly 3 keys.
        let times: Vec<f32> = (0..=10).map(|k| k as f32 * 0.1).collect();
        let values: Vec<Vec3> = (0..=10)
            .map(|k| {
                let k = k as f32;
                if k <= 4.0 {
                    Vec3::new(k, 0.0, 0.0)
                } else {
                    Vec3::new(4.0, k - 4.0, 0.0)
                }
            })
            .collect();
        let (t, v) = reduce(&times, &values, 1e-5, Vec3::lerp, Vec3::distance);
        assert_eq!(t, vec![times[0], times[4], times[10]]);
        assert_eq!(v, vec![values[0], values[4], values[10]]);
        // A constant track keeps one key.
        let (t, _) = reduce(&times, &[Vec3::ONE; 11], 1e-5, Vec3::lerp, Vec3::distance);
        assert_eq!(t.len(), 1);
        // A curve keeps more keys the tighter the tolerance.
        let curve: Vec<Vec3> = (0..=10)
            .map(|k| Vec3::new(k as f32, (k as f32 * 0.3).sin(), 0.0))
            .collect();
        let (loose, _) = reduce(&times, &curve, 0.05, Vec3::lerp, Vec3::distance);
        let (tight, _) = reduce(&times, &curve, 1e-6, Vec3::lerp, Vec3::distance);
        assert!(loose.len() < tight.len(), "{} {}", loose.len(), tight.len());
        assert_eq!(tight.len(), 11);
    }

    #[test]
    fn rotation_reduction_uses_slerp() {
        // A constant-speed rotation about one axis is reproduced by its two end keys.
        let times: Vec<f32> = (0..=20).map(|k| k as f32 / 20.0).collect();
        let values: Vec<Quat> = times
            .iter()
            .map(|&t| Quat::from_rotation_y(2.0 * t))
            .collect();
        let (t, _) = reduce(&times, &values, 1e-5, slerp, angle_between);
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn weight_rows_reduce() {
        let times = [0.0, 0.5, 1.0, 1.5];
        let rows = vec![
            vec![0.0, 1.0],
            vec![0.5, 0.5],
            vec![1.0, 0.0],
            vec![0.0, 0.0],
        ];
        let (t, v) = reduce_rows(&times, &rows, 1e-6);
        assert_eq!(t, vec![0.0, 1.0, 1.5]);
        assert_eq!(v, vec![0.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    }
}
