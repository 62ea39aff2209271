//! Sampling: an [`Animation`] at a time into a joint-local pose and morph weights.
//!
//! ```text
//!  time ──wrap (Clamp | Loop)──▶ clip time t
//!    for each key group:  cursor (SamplingContext) ──▶ keys k, k+1 and alpha
//!                         STEP: key k · LINEAR: lerp / slerp · CUBICSPLINE: Hermite
//!                         ──▶ local[joint].translation | rotation | scale
//!    for each weights track: the same, ──▶ weights[joint][0..width]
//! ```
//!
//! Before the first key the first value holds, after the last key the last value holds.
//! Joints (and properties) the animation does not touch keep what the output held, so
//! callers fill it with the rest pose first. The cursor makes forward playback O(1) per
//! group; any other time falls back to a binary search, so seeks are always correct.

use crate::animation::{Animation, KeyGroup, LANES, WeightsChannel};
use crate::clip::Interpolation;
use crate::quat::{COS_FRAC_PI_4, TERMS, normalize_or, series_b, slerp};
use glam::{Quat, Vec3};
use puppetry_rig::Transform;
use thiserror::Error;

/// What happens to times outside the clip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// Use the time as given: before the first key the first value holds, after the
    /// last key the last value holds.
    #[default]
    Clamp,
    /// Wrap the time into `[0, duration)` first (`t mod duration`, always ≥ 0), so
    /// playback repeats. A clip of zero duration samples at 0.
    Loop,
}

impl Wrap {
    /// The clip time sampled for `time` seconds of playback in a clip of `duration`.
    #[must_use]
    pub fn apply(self, time: f32, duration: f32) -> f32 {
        match self {
            Self::Clamp => time,
            Self::Loop => {
                if duration > 0.0 {
                    let r = time.rem_euclid(duration);
                    // rem_euclid rounds up to `duration` for tiny negative inputs.
                    if r >= duration { 0.0 } else { r }
                } else {
                    0.0
                }
            }
        }
    }
}

/// Per-character sampling cache: one key cursor per key group / weights track of the
/// animation being played. Allocate it once (outside the frame loop); it is rebound
/// automatically (cursors reset) when used with a different [`Animation`].
#[derive(Clone, Debug, Default)]
pub struct SamplingContext {
    pub(crate) cursors: Vec<u32>,
    pub(crate) bound: u64,
}

impl SamplingContext {
    /// A context with room for `capacity` cursors (see [`Animation::cursor_count`]).
    #[must_use]
    pub fn new(capacity: usize) -> Self {
        Self {
            cursors: vec![0; capacity],
            bound: 0,
        }
    }

    /// A context sized for `animation`.
    #[must_use]
    pub fn for_animation(animation: &Animation) -> Self {
        Self::new(animation.cursor_count())
    }

    /// Number of cursors it holds.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.cursors.len()
    }

    /// Forgets the cursors; the next sample searches from the start.
    pub fn invalidate(&mut self) {
        self.bound = 0;
    }

    /// Resets the cursors when they belong to another animation.
    pub(crate) fn bind(&mut self, animation: &Animation) {
        if self.bound != animation.id {
            self.cursors.fill(0);
            self.bound = animation.id;
        }
    }
}

/// Why a [`SamplingJob`] cannot run.
#[derive(Debug, Error, PartialEq)]
pub enum SamplingError {
    /// The context has fewer cursors than the animation needs. Build it with
    /// [`SamplingContext::for_animation`] or a capacity of at least `needed`.
    #[error("sampling context holds {capacity} cursors, the animation needs {needed}")]
    ContextTooSmall {
        /// Cursors needed ([`Animation::cursor_count`]).
        needed: usize,
        /// Cursors in the context.
        capacity: usize,
    },
    /// The local pose output is shorter than the animation's skeleton.
    #[error("local pose output holds {len} transforms, the animation needs {needed}")]
    OutputTooShort {
        /// Transforms needed ([`Animation::joint_count`]).
        needed: usize,
        /// Transforms given.
        len: usize,
    },
    /// The weights output has no entry for a joint that has a weights track.
    #[error("weights output holds {len} joints, but joint {joint} has a weights track")]
    WeightsOutputTooShort {
        /// The morphed joint.
        joint: u32,
        /// Entries given.
        len: usize,
    },
    /// A joint's weights buffer is shorter than its track's width. Fill it with the
    /// mesh's default weights (one per morph target) before sampling.
    #[error(
        "joint {joint} has a weights track of width {width}, but its weights buffer holds {len}"
    )]
    WeightsTooShort {
        /// The morphed joint.
        joint: u32,
        /// Weights per key in the track.
        width: usize,
        /// Weights in the buffer.
        len: usize,
    },
    /// The time is NaN or infinite.
    #[error("sampling time {time} is not finite")]
    NonFiniteTime {
        /// The time given, seconds.
        time: f32,
    },
}

/// Samples one animation at one time, ozz-style: fill the fields, then
/// [`run`](Self::run) (which validates first and never allocates).
#[derive(Debug)]
pub struct SamplingJob<'a> {
    /// The animation to sample.
    pub animation: &'a Animation,
    /// This character's cursors for `animation`.
    pub context: &'a mut SamplingContext,
    /// Playback time, seconds (clip time after `wrap`).
    pub time: f32,
    /// Clamp (hold the end values) or loop.
    pub wrap: Wrap,
    /// Joint-local output pose, at least [`Animation::joint_count`] long. Joints and
    /// properties not animated keep their values (fill it with the rest pose first).
    pub local: &'a mut [Transform],
    /// Morph weights output indexed by joint (each joint's current weights, e.g. the
    /// mesh defaults; empty for joints without morph targets), or `None` to skip
    /// weights tracks.
    pub weights: Option<&'a mut [Vec<f32>]>,
}

impl SamplingJob<'_> {
    /// Checks every input.
    ///
    /// # Errors
    /// A context too small for the animation, an output too short, weights buffers
    /// missing or too short for a weights track, or a non-finite time.
    pub fn validate(&self) -> Result<(), SamplingError> {
        let needed = self.animation.cursor_count();
        if self.context.capacity() < needed {
            return Err(SamplingError::ContextTooSmall {
                needed,
                capacity: self.context.capacity(),
            });
        }
        if self.local.len() < self.animation.joint_count() {
            return Err(SamplingError::OutputTooShort {
                needed: self.animation.joint_count(),
                len: self.local.len(),
            });
        }
        if !self.time.is_finite() {
            return Err(SamplingError::NonFiniteTime { time: self.time });
        }
        if let Some(weights) = self.weights.as_deref() {
            for channel in &self.animation.weights {
                let Some(buffer) = weights.get(channel.joint as usize) else {
                    return Err(SamplingError::WeightsOutputTooShort {
                        joint: channel.joint,
                        len: weights.len(),
                    });
                };
                if buffer.len() < channel.width {
                    return Err(SamplingError::WeightsTooShort {
                        joint: channel.joint,
                        width: channel.width,
                        len: buffer.len(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Validates, then samples.
    ///
    /// # Errors
    /// See [`validate`](Self::validate).
    pub fn run(self) -> Result<(), SamplingError> {
        self.validate()?;
        let animation = self.animation;
        let context = self.context;
        context.bind(animation);
        let t = self.wrap.apply(self.time, animation.duration());
        let (group_cursors, weight_cursors) = context.cursors.split_at_mut(animation.groups.len());
        sample_groups(animation, group_cursors, t, self.local);
        if let Some(weights) = self.weights {
            for (channel, cursor) in animation.weights.iter().zip(weight_cursors.iter_mut()) {
                sample_weights(channel, cursor, t, weights);
            }
        }
        Ok(())
    }
}

impl Animation {
    /// Samples the translations, rotations and scales at `time` into `local` (see
    /// [`SamplingJob`]; weights tracks are skipped).
    ///
    /// # Errors
    /// See [`SamplingJob::validate`].
    pub fn sample(
        &self,
        context: &mut SamplingContext,
        time: f32,
        wrap: Wrap,
        local: &mut [Transform],
    ) -> Result<(), SamplingError> {
        SamplingJob {
            animation: self,
            context,
            time,
            wrap,
            local,
            weights: None,
        }
        .run()
    }

    /// Samples everything at `time`: the pose into `local`, morph weights into
    /// `weights` (indexed by joint).
    ///
    /// # Errors
    /// See [`SamplingJob::validate`].
    pub fn sample_with_weights(
        &self,
        context: &mut SamplingContext,
        time: f32,
        wrap: Wrap,
        local: &mut [Transform],
        weights: &mut [Vec<f32>],
    ) -> Result<(), SamplingError> {
        SamplingJob {
            animation: self,
            context,
            time,
            wrap,
            local,
            weights: Some(weights),
        }
        .run()
    }
}

/// The keys around `t` and the blend factor between them: `(k0, k1, alpha)` with
/// `times[k0] ≤ t < times[k1]`, `k1 = k0 + 1`, or `k0 = k1` (alpha 0) before the first
/// and from the last key on. `cursor` holds the last `k0` and is updated.
#[inline]
pub(crate) fn locate(times: &[f32], cursor: &mut u32, t: f32) -> (usize, usize, f32) {
    let n = times.len();
    if n < 2 || t <= times[0] {
        *cursor = 0;
        return (0, 0, 0.0);
    }
    if t >= times[n - 1] {
        *cursor = (n - 1) as u32;
        return (n - 1, n - 1, 0.0);
    }
    // Now times[0] < t < times[n-1], so 0 ≤ k ≤ n-2.
    let c = (*cursor as usize).min(n - 2);
    let k = if times[c] <= t {
        if t < times[c + 1] {
            c
        } else if t < times[c + 2] {
            // c + 2 ≤ n - 1 holds here: t < times[n-1] and t ≥ times[c+1].
            c + 1
        } else {
            c + 1 + times[c + 1..].partition_point(|&x| x <= t) - 1
        }
    } else if c > 0 && times[c - 1] <= t {
        c - 1
    } else {
        times[..c].partition_point(|&x| x <= t) - 1
    };
    *cursor = k as u32;
    let (t0, t1) = (times[k], times[k + 1]);
    let alpha = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    (k, k + 1, alpha)
}

/// Samples every key group; picks the AVX2 + FMA build when the CPU has it.
fn sample_groups(animation: &Animation, cursors: &mut [u32], t: f32, out: &mut [Transform]) {
    #[cfg(target_arch = "x86_64")]
    {
        if puppetry_rig::skinning::KernelFamily::active()
            >= puppetry_rig::skinning::KernelFamily::Avx2
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { sample_groups_avx2(animation, cursors, t, out) };
            return;
        }
    }
    sample_groups_with::<false>(&animation.groups, cursors, t, out);
}

/// Where a LINEAR or STEP group is at `t`: the keys to interpolate, or one key twice
/// (alpha 0) to hold it.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn span<'a>(group: &'a KeyGroup, cursor: &mut u32, t: f32) -> crate::simd::Span<'a> {
    let (k0, k1, alpha) = locate(&group.times, cursor, t);
    if k0 == k1 || group.interpolation == Interpolation::Step || alpha == 0.0 {
        let a = group.block(k0, 0);
        crate::simd::Span {
            a,
            b: a,
            alpha: 0.0,
        }
    } else {
        crate::simd::Span {
            a: group.block(k0, 0),
            b: group.block(k1, 0),
            alpha,
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sample_groups_avx2(animation: &Animation, cursors: &mut [u32], t: f32, out: &mut [Transform]) {
    use crate::animation::Property;
    use crate::simd;
    let groups = &animation.groups;
    for b in &animation.bundles {
        let rotation = &groups[b.rotation];
        let r = span(rotation, &mut cursors[b.rotation], t);
        let tr = b.translation.map(|g| span(&groups[g], &mut cursors[g], t));
        let sc = b.scale.map(|g| span(&groups[g], &mut cursors[g], t));
        let targets = simd::Targets {
            joints: &rotation.joints,
            dense: rotation.dense,
        };
        simd::sample_bundle(tr, r, sc, rotation.lanes, targets, out);
    }
    for (group, cursor) in groups.iter().zip(cursors.iter_mut()) {
        if group.bundled {
            continue;
        }
        let (k0, k1, alpha) = locate(&group.times, cursor, t);
        let lanes = group.lanes;
        let targets = simd::Targets {
            joints: &group.joints,
            dense: group.dense,
        };
        let hold = k0 == k1 || group.interpolation == Interpolation::Step || alpha == 0.0;
        let cubic = group.interpolation == Interpolation::CubicSpline;
        match (group.property, hold, cubic) {
            (Property::Translation, true, _) => {
                simd::copy::<TRANSLATION>(group.block(k0, usize::from(cubic)), lanes, targets, out);
            }
            (Property::Rotation, true, _) => {
                simd::copy::<ROTATION>(group.block(k0, usize::from(cubic)), lanes, targets, out);
            }
            (Property::Scale, true, _) => {
                simd::copy::<SCALE>(group.block(k0, usize::from(cubic)), lanes, targets, out);
            }
            (Property::Translation, false, false) => {
                let (a, b) = (group.block(k0, 0), group.block(k1, 0));
                simd::lerp3::<TRANSLATION>(a, b, lanes, alpha, targets, out);
            }
            (Property::Scale, false, false) => {
                let (a, b) = (group.block(k0, 0), group.block(k1, 0));
                simd::lerp3::<SCALE>(a, b, lanes, alpha, targets, out);
            }
            (Property::Rotation, false, false) => {
                simd::slerp4(
                    group.block(k0, 0),
                    group.block(k1, 0),
                    lanes,
                    alpha,
                    targets,
                    out,
                );
            }
            (Property::Translation, false, true) => {
                hermite_group::<true, TRANSLATION>(group, k0, k1, alpha, out);
            }
            (Property::Rotation, false, true) => {
                hermite_group::<true, ROTATION>(group, k0, k1, alpha, out);
            }
            _ => hermite_group::<true, SCALE>(group, k0, k1, alpha, out),
        }
    }
}

#[inline(always)]
fn sample_groups_with<const FMA: bool>(
    groups: &[KeyGroup],
    cursors: &mut [u32],
    t: f32,
    out: &mut [Transform],
) {
    use crate::animation::Property;
    for (group, cursor) in groups.iter().zip(cursors.iter_mut()) {
        match group.property {
            Property::Translation => sample_group::<FMA, TRANSLATION>(group, cursor, t, out),
            Property::Rotation => sample_group::<FMA, ROTATION>(group, cursor, t, out),
            _ => sample_group::<FMA, SCALE>(group, cursor, t, out),
        }
    }
}

const TRANSLATION: u8 = 0;
const ROTATION: u8 = 1;
const SCALE: u8 = 2;
#[cfg(target_arch = "x86_64")]
const _: () = assert!(
    TRANSLATION == crate::simd::TRANSLATION
        && ROTATION == crate::simd::ROTATION
        && SCALE == crate::simd::SCALE
);

/// Stores one sampled value (`C` components) into its property of `o`.
#[inline(always)]
fn write<const P: u8>(o: &mut Transform, v: [f32; 4]) {
    match P {
        TRANSLATION => o.translation = Vec3::new(v[0], v[1], v[2]),
        SCALE => o.scale = Vec3::new(v[0], v[1], v[2]),
        _ => o.rotation = Quat::from_xyzw(v[0], v[1], v[2], v[3]),
    }
}

#[inline(always)]
fn sample_group<const FMA: bool, const P: u8>(
    group: &KeyGroup,
    cursor: &mut u32,
    t: f32,
    out: &mut [Transform],
) {
    let (k0, k1, alpha) = locate(&group.times, cursor, t);
    let cubic = group.interpolation == Interpolation::CubicSpline;
    if k0 == k1 || group.interpolation == Interpolation::Step || alpha == 0.0 {
        copy_block::<P>(group, group.block(k0, usize::from(cubic)), out);
    } else if cubic {
        hermite_group::<FMA, P>(group, k0, k1, alpha, out);
    } else if P == ROTATION {
        slerp_group::<FMA>(group, k0, k1, alpha, out);
    } else {
        lerp_group::<FMA, P>(group, k0, k1, alpha, out);
    }
}

#[inline(always)]
fn fmadd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
fn load(s: &[f32], o: usize) -> [f32; LANES] {
    let mut r = [0.0; LANES];
    r.copy_from_slice(&s[o..o + LANES]);
    r
}

/// Writes `LANES` results of components `v[c][lane]` to their joints.
#[inline(always)]
fn scatter<const P: u8>(
    joints: &[u32],
    first: usize,
    v: &[[f32; LANES]; 4],
    out: &mut [Transform],
) {
    let count = LANES.min(joints.len() - first);
    for (l, &joint) in joints[first..first + count].iter().enumerate() {
        write::<P>(
            &mut out[joint as usize],
            [v[0][l], v[1][l], v[2][l], v[3][l]],
        );
    }
}

#[inline(always)]
fn copy_block<const P: u8>(group: &KeyGroup, block: &[f32], out: &mut [Transform]) {
    let lanes = group.lanes;
    for first in (0..lanes).step_by(LANES) {
        let mut r = [[0.0; LANES]; 4];
        for (c, rc) in r.iter_mut().enumerate().take(group.components()) {
            *rc = load(block, c * lanes + first);
        }
        scatter::<P>(&group.joints, first, &r, out);
    }
}

#[inline(always)]
fn lerp_group<const FMA: bool, const P: u8>(
    group: &KeyGroup,
    k0: usize,
    k1: usize,
    alpha: f32,
    out: &mut [Transform],
) {
    let (a, b, lanes) = (group.block(k0, 0), group.block(k1, 0), group.lanes);
    let w0 = 1.0 - alpha;
    for first in (0..lanes).step_by(LANES) {
        let mut r = [[0.0; LANES]; 4];
        for (c, rc) in r.iter_mut().enumerate().take(3) {
            let (va, vb) = (load(a, c * lanes + first), load(b, c * lanes + first));
            for l in 0..LANES {
                rc[l] = fmadd::<FMA>(vb[l], alpha, va[l] * w0);
            }
        }
        scatter::<P>(&group.joints, first, &r, out);
    }
}

#[inline(always)]
fn slerp_group<const FMA: bool>(
    group: &KeyGroup,
    k0: usize,
    k1: usize,
    alpha: f32,
    out: &mut [Transform],
) {
    let (a, b, lanes) = (group.block(k0, 0), group.block(k1, 0), group.lanes);
    let bt = series_b(alpha);
    let bd = series_b(1.0 - alpha);
    let d = 1.0 - alpha;
    for first in (0..lanes).step_by(LANES) {
        let qa: [[f32; LANES]; 4] = std::array::from_fn(|c| load(a, c * lanes + first));
        let qb: [[f32; LANES]; 4] = std::array::from_fn(|c| load(b, c * lanes + first));
        let mut x = [0.0f32; LANES];
        for l in 0..LANES {
            x[l] = qa[0][l] * qb[0][l];
        }
        for c in 1..4 {
            for l in 0..LANES {
                x[l] = fmadd::<FMA>(qa[c][l], qb[c][l], x[l]);
            }
        }
        let mut wide = false;
        for &xl in &x {
            wide |= xl.abs() < COS_FRAC_PI_4;
        }
        let mut r = [[0.0f32; LANES]; 4];
        if wide {
            // Rare: keys more than 90° apart; halve the arc lane by lane.
            for l in 0..LANES {
                let q0 = Quat::from_xyzw(qa[0][l], qa[1][l], qa[2][l], qa[3][l]);
                let q1 = Quat::from_xyzw(qb[0][l], qb[1][l], qb[2][l], qb[3][l]);
                let q = slerp(q0, q1, alpha);
                r[0][l] = q.x;
                r[1][l] = q.y;
                r[2][l] = q.z;
                r[3][l] = q.w;
            }
        } else {
            let mut xm1 = [0.0f32; LANES];
            let mut c1 = [1.0f32; LANES];
            let mut c0 = [1.0f32; LANES];
            for l in 0..LANES {
                xm1[l] = x[l].abs().min(1.0) - 1.0;
            }
            for i in (0..TERMS).rev() {
                for l in 0..LANES {
                    c1[l] = fmadd::<FMA>(bt[i] * xm1[l], c1[l], 1.0);
                    c0[l] = fmadd::<FMA>(bd[i] * xm1[l], c0[l], 1.0);
                }
            }
            for l in 0..LANES {
                let sign = if x[l] < 0.0 { -alpha } else { alpha };
                c1[l] *= sign;
                c0[l] *= d;
            }
            for c in 0..4 {
                for l in 0..LANES {
                    r[c][l] = fmadd::<FMA>(qb[c][l], c1[l], qa[c][l] * c0[l]);
                }
            }
        }
        scatter::<ROTATION>(&group.joints, first, &r, out);
    }
}

/// glTF cubic Hermite weights for the value/tangent terms at `p` in a key interval of
/// `dt` seconds: `(s0, s1·dt, s2, s3·dt)` applied to `(v_k, out_k, v_k+1, in_k+1)`.
#[inline]
pub(crate) fn hermite_weights(p: f32, dt: f32) -> [f32; 4] {
    let p2 = p * p;
    let p3 = p2 * p;
    let s2 = -2.0 * p3 + 3.0 * p2;
    let s3 = p3 - p2;
    let s0 = 1.0 - s2;
    let s1 = s3 - p2 + p;
    [s0, s1 * dt, s2, s3 * dt]
}

#[inline(always)]
fn hermite_group<const FMA: bool, const P: u8>(
    group: &KeyGroup,
    k0: usize,
    k1: usize,
    alpha: f32,
    out: &mut [Transform],
) {
    let lanes = group.lanes;
    let dt = group.times[k1] - group.times[k0];
    let [s0, s1, s2, s3] = hermite_weights(alpha, dt);
    let (v0, m0) = (group.block(k0, 1), group.block(k0, 2));
    let (v1, m1) = (group.block(k1, 1), group.block(k1, 0));
    let comps = group.components();
    for first in (0..lanes).step_by(LANES) {
        let mut r = [[0.0f32; LANES]; 4];
        for (c, rc) in r.iter_mut().enumerate().take(comps) {
            let o = c * lanes + first;
            let (a, ta, b, tb) = (load(v0, o), load(m0, o), load(v1, o), load(m1, o));
            for l in 0..LANES {
                rc[l] = fmadd::<FMA>(
                    tb[l],
                    s3,
                    fmadd::<FMA>(b[l], s2, fmadd::<FMA>(ta[l], s1, a[l] * s0)),
                );
            }
        }
        if P == ROTATION {
            for l in 0..LANES {
                let q = Quat::from_xyzw(r[0][l], r[1][l], r[2][l], r[3][l]);
                let hold = Quat::from_xyzw(
                    v0[first + l],
                    v0[lanes + first + l],
                    v0[2 * lanes + first + l],
                    v0[3 * lanes + first + l],
                );
                let q = normalize_or(q, normalize_or(hold, Quat::IDENTITY));
                r[0][l] = q.x;
                r[1][l] = q.y;
                r[2][l] = q.z;
                r[3][l] = q.w;
            }
        }
        scatter::<P>(&group.joints, first, &r, out);
    }
}

fn sample_weights(channel: &WeightsChannel, cursor: &mut u32, t: f32, out: &mut [Vec<f32>]) {
    let keys = locate(&channel.times, cursor, t);
    let w = channel.width;
    let Some(target) = out.get_mut(channel.joint as usize) else {
        return;
    };
    sample_floats(
        channel.interpolation,
        &channel.times,
        w,
        &channel.values,
        keys,
        &mut target[..w],
    );
}

/// Interpolates `width`-float values between the keys [`locate`] found, per component
/// (morph weights and [`crate::PropertyTrack`]s): `values` holds `width` floats per key
/// entry, three entries per key for CUBICSPLINE (in-tangent, value, out-tangent).
/// `target` is `width` long.
pub(crate) fn sample_floats(
    interpolation: Interpolation,
    times: &[f32],
    width: usize,
    values: &[f32],
    (k0, k1, alpha): (usize, usize, f32),
    target: &mut [f32],
) {
    let w = width;
    let cubic = interpolation == Interpolation::CubicSpline;
    let entries = if cubic { 3 } else { 1 };
    let entry = |key: usize, e: usize| {
        let start = (key * entries + e) * w;
        &values[start..start + w]
    };
    if k0 == k1 || interpolation == Interpolation::Step || alpha == 0.0 {
        target.copy_from_slice(entry(k0, usize::from(cubic)));
    } else if cubic {
        let dt = times[k1] - times[k0];
        let [s0, s1, s2, s3] = hermite_weights(alpha, dt);
        let (v0, m0, v1, m1) = (entry(k0, 1), entry(k0, 2), entry(k1, 1), entry(k1, 0));
        for i in 0..w {
            target[i] = s0 * v0[i] + s1 * m0[i] + s2 * v1[i] + s3 * m1[i];
        }
    } else {
        let (a, b) = (entry(k0, 0), entry(k1, 0));
        for i in 0..w {
            target[i] = a[i] * (1.0 - alpha) + b[i] * alpha;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::{Clip, Track};
    use puppetry_rig::JointIndex;

    /// A clip with every interpolation on every property, 19 joints (not a multiple of
    /// the SIMD width).
    fn mixed_clip() -> Clip {
        let mut clip = Clip::default();
        let times = [0.0f32, 0.3, 0.7, 1.0, 1.6];
        let modes = [
            Interpolation::Step,
            Interpolation::Linear,
            Interpolation::CubicSpline,
        ];
        for j in 0..19u32 {
            let mode = modes[j as usize % 3];
            let n = times.len()
                * if mode == Interpolation::CubicSpline {
                    3
                } else {
                    1
                };
            let f = |i: usize, k: f32| ((i as f32 + 1.0) * (k + j as f32 * 0.37)).sin();
            clip.translations.push(Track {
                joint: JointIndex(j),
                interpolation: mode,
                times: times.to_vec(),
                values: (0..n)
                    .map(|i| Vec3::new(f(i, 0.1), f(i, 0.2), f(i, 0.3)))
                    .collect(),
            });
            clip.rotations.push(Track {
                joint: JointIndex(j),
                interpolation: mode,
                times: times.to_vec(),
                values: (0..n)
                    .map(|i| {
                        Quat::from_xyzw(f(i, 0.4), f(i, 0.5), f(i, 0.6), f(i, 0.7)).normalize()
                    })
                    .collect(),
            });
            clip.scales.push(Track {
                joint: JointIndex(j),
                interpolation: mode,
                times: times.to_vec(),
                values: (0..n).map(|i| Vec3::splat(1.0 + 0.5 * f(i, 0.8))).collect(),
            });
        }
        clip.duration = 1.6;
        clip
    }

    /// The dispatched sampler (SIMD and bundles where the CPU has them) against the
    /// portable one, over the clip and beyond both ends.
    fn check_kernels_agree(anim: &Animation, joints: usize) {
        let mut c1 = vec![0u32; anim.groups.len()];
        let mut c2 = c1.clone();
        for i in 0..400 {
            let t = -0.2 + i as f32 * 0.005;
            let mut a = vec![Transform::IDENTITY; joints];
            let mut b = a.clone();
            sample_groups(anim, &mut c1, t, &mut a);
            sample_groups_with::<false>(&anim.groups, &mut c2, t, &mut b);
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x.translation - y.translation).abs().max_element() < 1e-5,
                    "t = {t}"
                );
                assert!((x.scale - y.scale).abs().max_element() < 1e-5, "t = {t}");
                assert!(
                    (x.rotation - y.rotation).length() < 1e-5,
                    "t = {t}: {x:?} vs {y:?}"
                );
                assert!((x.rotation.length() - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn portable_and_dispatched_kernels_agree() {
        let anim = Animation::new(&mixed_clip(), 19).unwrap();
        // STEP and LINEAR: rotation, translation and scale over the same joints.
        assert_eq!(anim.bundles.len(), 2);
        assert!(
            anim.bundles
                .iter()
                .all(|b| b.translation.is_some() && b.scale.is_some())
        );
        check_kernels_agree(&anim, 19);
    }

    #[test]
    fn partial_bundles_agree() {
        // LINEAR scales on some joints only, translations on none of the STEP joints:
        // bundles of rotation + scale (STEP), rotation + translation (LINEAR), and
        // groups left on their own.
        let mut clip = mixed_clip();
        clip.scales
            .retain(|t| t.interpolation != Interpolation::Linear || t.joint.0 < 10);
        clip.translations
            .retain(|t| t.interpolation != Interpolation::Step);
        let anim = Animation::new(&clip, 19).unwrap();
        let kinds: Vec<(bool, bool)> = anim
            .bundles
            .iter()
            .map(|b| (b.translation.is_some(), b.scale.is_some()))
            .collect();
        assert_eq!(
            kinds,
            vec![(false, true), (true, false)],
            "{:?}",
            anim.bundles
        );
        let unbundled = anim.groups.iter().filter(|g| !g.bundled).count();
        assert_eq!(unbundled, anim.groups.len() - 4);
        check_kernels_agree(&anim, 19);
        // Everything but the rotation of a bundle: the pose outside the clip's tracks
        // is left as it was.
        let mut pose = vec![Transform::from_translation(Vec3::splat(7.0)); 19];
        let mut cursors = vec![0u32; anim.groups.len()];
        sample_groups(&anim, &mut cursors, 0.5, &mut pose);
        for (j, p) in pose.iter().enumerate() {
            if j % 3 == 0 {
                assert_eq!(p.translation, Vec3::splat(7.0), "joint {j}");
            }
            if j >= 10 && j % 3 == 1 {
                assert_eq!(p.scale, Vec3::ONE, "joint {j}");
            }
        }
    }

    #[test]
    fn locate_handles_every_cursor_position() {
        let times = [0.0f32, 1.0, 2.0, 3.0, 4.0];
        for start in 0..6u32 {
            for &t in &[-1.0f32, 0.0, 0.5, 1.0, 1.5, 2.5, 3.999, 4.0, 9.0] {
                let mut cursor = start;
                let (k0, k1, alpha) = locate(&times, &mut cursor, t);
                let want_k = if t <= 0.0 {
                    0
                } else if t >= 4.0 {
                    4
                } else {
                    t.floor() as usize
                };
                assert_eq!(k0, want_k, "t = {t}, cursor {start}");
                assert_eq!(k1, if t <= 0.0 || t >= 4.0 { k0 } else { k0 + 1 });
                let want_alpha = if t <= 0.0 || t >= 4.0 {
                    0.0
                } else {
                    t - t.floor()
                };
                assert!((alpha - want_alpha).abs() < 1e-6);
                assert_eq!(cursor as usize, k0);
            }
        }
        // One key: always that key.
        let mut c = 0;
        assert_eq!(locate(&[2.0], &mut c, 5.0), (0, 0, 0.0));
    }
}
