//! Playing one skeleton's motion on another: [`Retargeter`] (built once per pair of
//! skeletons), its per-frame job [`Retargeter::retarget_pose`], and the whole-clip driver
//! [`Retargeter::retarget_clip`] with root motion and foot IK.
//!
//! Per paired joint, in world space (the model space of each skeleton):
//!
//! 1. `Y` turns the source's facing into the target's (a rotation about +Y, from the
//!    left-right axis through the upper legs or arms at rest).
//! 2. `A` aligns the target's rest bone direction (towards the next paired bone down the
//!    humanoid chain) with the source's: the rest-pose difference, so a T-pose clip plays as
//!    a T-pose clip on an A-pose rig. Bones with nothing to aim at take their parent's `A`.
//! 3. The source's change from its rest pose, `Rs(t) · Rs_rest⁻¹`, is applied on top:
//!    `Rt(t) = Y · Rs(t) · Rs_rest⁻¹ · Y⁻¹ · A · Rt_rest`, and the local rotation is
//!    `Rt(parent)⁻¹ · Rt(t)`. Unpaired target joints keep their rest local transform.
//! 4. The hips' world position: `hips_t + Y · k · (hips_s(t) − hips_s,rest)`, with `k` the
//!    ratio of leg lengths (hips height above the feet at rest, target over source). Other
//!    translations stay the target's own (its bone lengths).
//! 5. Foot IK (optional): while a source foot is in contact (low and slow), the target
//!    leg is solved with the two-bone job so its foot reaches the source foot's position
//!    mapped as in step 4, the foot keeping its world rotation from step 3; the weight
//!    ramps over a few frames at either end of each contact.

use crate::bone::Bone;
use crate::map::JointMap;
use glam::{Mat4, Quat, Vec3};
use puppetry_anim::{
    Animation, AnimationError, Clip, Interpolation, SamplingContext, SamplingError, Track, Wrap,
};
use puppetry_ik::TwoBoneJob;
use puppetry_rig::{JointIndex, Skeleton, Transform, local_to_model, local_to_model_subtree};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Most frames one retargeted clip may have.
pub const MAX_FRAMES: usize = 100_000;
/// Most keys (frames × animated joints) one retargeted clip may have.
pub const MAX_KEYS: usize = 20_000_000;
/// Largest sampling rate, frames per second.
pub const MAX_FPS: f32 = 1000.0;

/// What happens to the root's horizontal motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootMotion {
    /// The hips carry it, scaled with the leg lengths (`keep`).
    #[default]
    Keep,
    /// Removed: the hips' horizontal displacement since the first frame is taken away, so
    /// the character plays in place (`in-place`).
    InPlace,
    /// Moved to the hips' parent: its own translation track (horizontal displacement since
    /// the first frame) and rotation track (yaw since the first frame, about the hips' rest
    /// position), so an engine can read it; the posed joints are the same as with `Keep`
    /// (`extract`).
    Extract,
}

impl RootMotion {
    /// The spelling on the command line.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Keep => "keep",
            Self::InPlace => "in-place",
            Self::Extract => "extract",
        }
    }
}

impl fmt::Display for RootMotion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for RootMotion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "keep" => Ok(Self::Keep),
            "in-place" => Ok(Self::InPlace),
            "extract" => Ok(Self::Extract),
            _ => Err(format!(
                "bad root motion {s:?}: expected keep, in-place or extract"
            )),
        }
    }
}

/// How [`Retargeter::retarget_clip`] samples and corrects a clip.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetOptions {
    /// Root motion handling; default [`RootMotion::Keep`].
    pub root_motion: RootMotion,
    /// Two-bone leg IK to the mapped source foot positions during contacts; default on.
    pub foot_ik: bool,
    /// Frames per second sampled, in `(0, MAX_FPS]`; default 30. The last frame is the
    /// clip's end.
    pub fps: f32,
    /// A source foot is in contact while its height is within this fraction of the source
    /// leg length above its lowest height in the clip (default 0.05) …
    pub contact_height: f32,
    /// … and its speed is below this many source leg lengths per second (default 0.3).
    pub contact_speed: f32,
    /// Name of the output clip (default: the source clip's).
    pub name: Option<String>,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        Self {
            root_motion: RootMotion::Keep,
            foot_ik: true,
            fps: 30.0,
            contact_height: 0.05,
            contact_speed: 0.3,
            name: None,
        }
    }
}

/// Why retargeting could not run.
#[derive(Debug, Error, PartialEq)]
pub enum RetargetError {
    /// A skeleton without a hips joint: nothing to carry the root translation.
    #[error(
        "the {side} skeleton has no Hips joint (no joint name was recognised as the hips); name it in a map file: [map] Hips = \"JOINT\""
    )]
    NoHips {
        /// `"source"` or `"target"`.
        side: &'static str,
    },
    /// The hips are at (or below) the feet at rest, so the leg lengths give no scale.
    #[error(
        "the {side} skeleton's hips ({hips:?}) are {height} m above its feet at rest; the leg length must be positive to scale the root"
    )]
    NoLegLength {
        /// `"source"` or `"target"`.
        side: &'static str,
        /// The hips joint's name.
        hips: String,
        /// Hips height above the feet, metres.
        height: f32,
    },
    /// A pose slice of the wrong length.
    #[error("{what} has {got} transforms; the skeleton has {expected} joints")]
    PoseLength {
        /// Which slice.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The joint count.
        expected: usize,
    },
    /// A source pose that is not finite.
    #[error("the source pose is not finite at joint {joint:?}")]
    NonFinite {
        /// The joint's name.
        joint: String,
    },
    /// The source clip cannot be sampled.
    #[error("source clip {clip:?}: {source}")]
    Animation {
        /// The clip name.
        clip: String,
        /// What is wrong.
        source: AnimationError,
    },
    /// Sampling the source clip failed.
    #[error("source clip {clip:?}: {source}")]
    Sampling {
        /// The clip name.
        clip: String,
        /// What is wrong.
        source: SamplingError,
    },
    /// A sampling rate out of range.
    #[error("bad fps {0}: expected frames per second in (0, {MAX_FPS}]")]
    BadFps(f32),
    /// Contact thresholds out of range.
    #[error(
        "bad contact thresholds (height {height}, speed {speed}): expected finite numbers >= 0"
    )]
    BadContact {
        /// [`RetargetOptions::contact_height`].
        height: f32,
        /// [`RetargetOptions::contact_speed`].
        speed: f32,
    },
    /// Too many frames or keys.
    #[error(
        "{frames} frames × {joints} joints is over the limits ({MAX_FRAMES} frames, {MAX_KEYS} keys); lower the sampling rate (--retarget-fps)"
    )]
    TooLarge {
        /// Frames asked for.
        frames: usize,
        /// Animated joints.
        joints: usize,
    },
    /// `extract` needs a node above the target's hips to carry the root motion.
    #[error(
        "root motion extract needs a node above the target's hips to carry it, but {hips:?} is a root; use keep or in-place"
    )]
    NoRootNode {
        /// The hips joint's name.
        hips: String,
    },
}

struct Prepared {
    source: usize,
    target: usize,
    /// `Rs_rest⁻¹ · Y⁻¹ · A · Rt_rest`.
    post: Quat,
}

#[derive(Clone, Copy)]
struct Leg {
    source_foot: usize,
    upper: usize,
    lower: usize,
    foot: usize,
}

/// Retargeting from one skeleton to another, prepared once (rest poses, alignments,
/// scale); immutable while frames run.
pub struct Retargeter {
    source: Skeleton,
    target: Skeleton,
    pairs: Vec<Prepared>,
    /// Index into `pairs` per target joint.
    pair_of_target: Vec<Option<u32>>,
    yaw: Quat,
    scale: f32,
    source_hips: usize,
    target_hips: usize,
    source_hips_rest: Vec3,
    target_hips_rest: Vec3,
    source_leg_length: f32,
    /// The source's forward direction at rest (horizontal, unit), model space.
    source_forward: Vec3,
    legs: [Option<Leg>; 2],
    target_rest_rot: Vec<Quat>,
    target_rest_world: Vec<Mat4>,
}

/// Per-character scratch buffers of [`Retargeter::retarget_pose`] (allocated once).
pub struct RetargetContext {
    source_world: Vec<Mat4>,
    source_rot: Vec<Quat>,
    target_world: Vec<Mat4>,
    target_rot: Vec<Quat>,
}

impl RetargetContext {
    /// Buffers sized for `retargeter`'s skeletons.
    #[must_use]
    pub fn new(retargeter: &Retargeter) -> Self {
        Self {
            source_world: vec![Mat4::IDENTITY; retargeter.source.len()],
            source_rot: vec![Quat::IDENTITY; retargeter.source.len()],
            target_world: vec![Mat4::IDENTITY; retargeter.target.len()],
            target_rot: vec![Quat::IDENTITY; retargeter.target.len()],
        }
    }

    /// World matrices of the target after the last frame (model space, metres).
    #[must_use]
    pub fn target_world(&self) -> &[Mat4] {
        &self.target_world
    }
}

/// A retargeted clip and what was done to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Retargeted {
    /// The clip on the target skeleton: a LINEAR rotation track per paired joint, the
    /// hips' translation, and with [`RootMotion::Extract`] the root node's tracks.
    pub clip: Clip,
    /// Frames sampled.
    pub frames: usize,
    /// The sampled times, seconds.
    pub times: Vec<f32>,
    /// Per leg (left, right): whether the source foot was in contact, per frame; empty for a
    /// leg without the three bones in both skeletons.
    pub contacts: [Vec<bool>; 2],
    /// Largest distance between a target foot and its goal in a contact frame after foot IK,
    /// metres (0 without foot IK or contacts).
    pub max_foot_error: f32,
    /// The node that carries extracted root motion.
    pub root: Option<JointIndex>,
}

fn world_rotations(skeleton: &Skeleton, local: &[Transform], out: &mut [Quat]) {
    for (j, parent) in skeleton.parents().iter().enumerate() {
        let r = local[j].rotation;
        out[j] = match parent {
            Some(p) => out[p.get()] * r,
            None => r,
        };
    }
}

fn rotations_subtree(skeleton: &Skeleton, root: usize, local: &[Transform], out: &mut [Quat]) {
    for j in skeleton.subtree(JointIndex(root as u32)) {
        let r = local[j].rotation;
        out[j] = match skeleton.parents()[j] {
            Some(p) => out[p.get()] * r,
            None => r,
        };
    }
}

fn rest_world(skeleton: &Skeleton) -> (Vec<Mat4>, Vec<Quat>) {
    let mut world = vec![Mat4::IDENTITY; skeleton.len()];
    let mut rot = vec![Quat::IDENTITY; skeleton.len()];
    local_to_model(skeleton, skeleton.rest_pose(), &mut world);
    world_rotations(skeleton, skeleton.rest_pose(), &mut rot);
    (world, rot)
}

fn position(m: &Mat4) -> Vec3 {
    m.w_axis.truncate()
}

fn horizontal(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// The left-pointing horizontal axis of a humanoid at rest: left minus right upper leg
/// (or upper arm, or shoulder); +X when none is mapped.
fn left_axis(map: &crate::HumanoidMap, world: &[Mat4]) -> Vec3 {
    let pairs = [
        (Bone::LeftUpperLeg, Bone::RightUpperLeg),
        (Bone::LeftUpperArm, Bone::RightUpperArm),
        (Bone::LeftShoulder, Bone::RightShoulder),
    ];
    pairs
        .into_iter()
        .find_map(|(l, r)| {
            let d = horizontal(
                position(&world[map.get(l)?.get()]) - position(&world[map.get(r)?.get()]),
            );
            (d.length() > 1e-6).then(|| d.normalize())
        })
        .unwrap_or(Vec3::X)
}

fn leg_length(
    side: &'static str,
    skeleton: &Skeleton,
    map: &crate::HumanoidMap,
    hips: usize,
    world: &[Mat4],
) -> Result<f32, RetargetError> {
    let feet: Vec<f32> = [Bone::LeftFoot, Bone::RightFoot]
        .into_iter()
        .filter_map(|b| map.get(b))
        .map(|j| position(&world[j.get()]).y)
        .collect();
    let hips_y = position(&world[hips]).y;
    let height = if feet.is_empty() {
        hips_y
    } else {
        hips_y - feet.iter().sum::<f32>() / feet.len() as f32
    };
    if height.is_finite() && height > 1e-6 {
        Ok(height)
    } else {
        Err(RetargetError::NoLegLength {
            side,
            hips: skeleton.names()[hips].clone(),
            height,
        })
    }
}

impl Retargeter {
    /// Prepares retargeting along `map`'s pairs.
    ///
    /// # Errors
    /// Either skeleton without paired hips, or without a positive leg length.
    pub fn new(
        source: &Skeleton,
        target: &Skeleton,
        map: &JointMap,
    ) -> Result<Self, RetargetError> {
        let (sb, tb) = (map.source_bones(), map.target_bones());
        let source_hips = sb
            .get(Bone::Hips)
            .ok_or(RetargetError::NoHips { side: "source" })?
            .get();
        let target_hips = tb
            .get(Bone::Hips)
            .ok_or(RetargetError::NoHips { side: "target" })?
            .get();
        let (sw, srot) = rest_world(source);
        let (tw, trot) = rest_world(target);
        let (left_s, left_t) = (left_axis(sb, &sw), left_axis(tb, &tw));
        let yaw = Quat::from_rotation_y(left_s.cross(left_t).y.atan2(left_s.dot(left_t)));
        let source_leg_length = leg_length("source", source, sb, source_hips, &sw)?;
        let scale = leg_length("target", target, tb, target_hips, &tw)? / source_leg_length;

        let ps = |j: usize| position(&sw[j]);
        let pt = |j: usize| position(&tw[j]);
        let mut pairs: Vec<Prepared> = Vec::with_capacity(map.pairs().len());
        let mut pair_of_target = vec![None; target.len()];
        let mut align: Vec<Quat> = Vec::with_capacity(map.pairs().len());
        for pair in map.pairs() {
            let (s, t) = (pair.source.get(), pair.target.get());
            let aim = match pair.bone {
                Some(bone) => bone
                    .aim()
                    .iter()
                    .find_map(|&a| Some((sb.get(a)?.get(), tb.get(a)?.get()))),
                None => map
                    .pairs()
                    .iter()
                    .find(|q| {
                        q.target != pair.target
                            && target.is_ancestor_or_self(pair.target, q.target)
                            && source.is_ancestor_or_self(pair.source, q.source)
                    })
                    .map(|q| (q.source.get(), q.target.get())),
            };
            let direction = aim.and_then(|(sa, ta)| {
                let ds = yaw * (ps(sa) - ps(s));
                let dt = pt(ta) - pt(t);
                (ds.length() > 1e-6 && dt.length() > 1e-6)
                    .then(|| Quat::from_rotation_arc(dt.normalize(), ds.normalize()))
            });
            let a = direction.unwrap_or_else(|| {
                // Inherit the nearest paired ancestor's alignment.
                std::iter::successors(target.parent(pair.target), |&p| target.parent(p))
                    .find_map(|p| pair_of_target[p.get()].map(|i: u32| align[i as usize]))
                    .unwrap_or(Quat::IDENTITY)
            });
            pair_of_target[t] = Some(pairs.len() as u32);
            align.push(a);
            pairs.push(Prepared {
                source: s,
                target: t,
                post: (srot[s].inverse() * yaw.inverse() * a * trot[t]).normalize(),
            });
        }
        let legs = [
            (Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot),
            (Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot),
        ]
        .map(|(u, l, f)| {
            let (upper, lower, foot) = (tb.get(u)?, tb.get(l)?, tb.get(f)?);
            let source_foot = sb.get(f)?;
            (sb.get(u).is_some()
                && sb.get(l).is_some()
                && target.is_ancestor_or_self(upper, lower)
                && target.is_ancestor_or_self(lower, foot)
                && upper != lower
                && lower != foot)
                .then_some(Leg {
                    source_foot: source_foot.get(),
                    upper: upper.get(),
                    lower: lower.get(),
                    foot: foot.get(),
                })
        });
        Ok(Self {
            source: source.clone(),
            target: target.clone(),
            pairs,
            pair_of_target,
            yaw,
            scale,
            source_hips,
            target_hips,
            source_hips_rest: ps(source_hips),
            target_hips_rest: pt(target_hips),
            source_leg_length,
            source_forward: left_s.cross(Vec3::Y).normalize_or(Vec3::Z),
            legs,
            target_rest_rot: trot,
            target_rest_world: tw,
        })
    }

    /// Target leg length over source leg length: the factor on the root translation.
    #[must_use]
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The rotation about +Y from the source's facing to the target's.
    #[must_use]
    pub fn yaw(&self) -> Quat {
        self.yaw
    }

    /// Maps a source model-space point (a hips or foot position) into the target's.
    #[must_use]
    pub fn map_point(&self, source_point: Vec3) -> Vec3 {
        self.target_hips_rest + self.yaw * (self.scale * (source_point - self.source_hips_rest))
    }

    /// Retargets one source pose (joint-local, parent space) onto the target
    /// (`target_local`, joint-local), root motion kept, no foot IK. No allocation.
    ///
    /// # Errors
    /// Slices of the wrong length, or a non-finite source pose.
    pub fn retarget_pose(
        &self,
        source_local: &[Transform],
        context: &mut RetargetContext,
        target_local: &mut [Transform],
    ) -> Result<(), RetargetError> {
        self.check(source_local, context, target_local)?;
        self.solve_frame(source_local, context, target_local, Vec3::ZERO, None);
        Ok(())
    }

    fn check(
        &self,
        source_local: &[Transform],
        context: &RetargetContext,
        target_local: &[Transform],
    ) -> Result<(), RetargetError> {
        let (ns, nt) = (self.source.len(), self.target.len());
        for (what, got, expected) in [
            ("the source pose", source_local.len(), ns),
            ("the target pose", target_local.len(), nt),
            (
                "the context's source buffers",
                context.source_world.len(),
                ns,
            ),
            (
                "the context's target buffers",
                context.target_world.len(),
                nt,
            ),
        ] {
            if got != expected {
                return Err(RetargetError::PoseLength {
                    what,
                    got,
                    expected,
                });
            }
        }
        if let Some(j) = source_local.iter().position(|t| !t.is_finite()) {
            return Err(RetargetError::NonFinite {
                joint: self.source.names()[j].clone(),
            });
        }
        Ok(())
    }

    /// Steps 1–4 for one frame. `remove` is taken off the hips' world position (target
    /// space); `carry` is the root node's world motion (horizontal displacement, yaw).
    fn solve_frame(
        &self,
        source_local: &[Transform],
        ctx: &mut RetargetContext,
        target_local: &mut [Transform],
        remove: Vec3,
        carry: Option<(usize, Vec3, f32)>,
    ) {
        local_to_model(&self.source, source_local, &mut ctx.source_world);
        world_rotations(&self.source, source_local, &mut ctx.source_rot);
        target_local.copy_from_slice(self.target.rest_pose());
        let hips_goal = self.map_point(position(&ctx.source_world[self.source_hips])) - remove;
        for (j, parent) in self.target.parents().iter().enumerate() {
            let (prot, pworld) = match parent {
                Some(p) => (ctx.target_rot[p.get()], ctx.target_world[p.get()]),
                None => (Quat::IDENTITY, Mat4::IDENTITY),
            };
            let local = &mut target_local[j];
            if let Some((root, shift, yaw)) = carry
                && root == j
            {
                let pivot = horizontal(self.target_hips_rest);
                let turn = Quat::from_rotation_y(yaw);
                let motion = Mat4::from_translation(pivot + shift)
                    * Mat4::from_quat(turn)
                    * Mat4::from_translation(-pivot);
                let world = motion * self.target_rest_world[j];
                local.translation = pworld.inverse().transform_point3(position(&world));
                local.rotation = (prot.inverse() * turn * self.target_rest_rot[j]).normalize();
            }
            ctx.target_rot[j] = match self.pair_of_target[j] {
                Some(i) => {
                    let pair = &self.pairs[i as usize];
                    let w = (self.yaw * ctx.source_rot[pair.source] * pair.post).normalize();
                    local.rotation = (prot.inverse() * w).normalize();
                    w
                }
                None => prot * local.rotation,
            };
            if j == self.target_hips {
                local.translation = pworld.inverse().transform_point3(hips_goal);
            }
            ctx.target_world[j] = pworld * local.to_mat4();
        }
    }

    /// Step 5 for one leg: solves it towards `goal` (target model space) with `weight`,
    /// keeping the foot's world rotation; returns the foot's distance to the goal.
    fn foot_ik(
        &self,
        leg: Leg,
        goal: Vec3,
        weight: f32,
        ctx: &mut RetargetContext,
        target_local: &mut [Transform],
    ) -> f32 {
        let foot_rot = ctx.target_rot[leg.foot];
        let job = TwoBoneJob {
            start_position: position(&ctx.target_world[leg.upper]),
            start_rotation: ctx.target_rot[leg.upper],
            mid_position: position(&ctx.target_world[leg.lower]),
            mid_rotation: ctx.target_rot[leg.lower],
            end_position: position(&ctx.target_world[leg.foot]),
            target: goal,
            pole: None,
            mid_axis: None,
            start_axis: None,
            soft: None,
            weight,
            flip: false,
        };
        let solution = job.run();
        let upper = &mut target_local[leg.upper];
        upper.rotation = (upper.rotation * solution.start_correction).normalize();
        let lower = &mut target_local[leg.lower];
        lower.rotation = (lower.rotation * solution.mid_correction).normalize();
        rotations_subtree(&self.target, leg.upper, target_local, &mut ctx.target_rot);
        if let Some(p) = self.target.parents()[leg.foot] {
            target_local[leg.foot].rotation =
                (ctx.target_rot[p.get()].inverse() * foot_rot).normalize();
        }
        rotations_subtree(&self.target, leg.upper, target_local, &mut ctx.target_rot);
        let upper_joint = JointIndex(leg.upper as u32);
        local_to_model_subtree(
            &self.target,
            upper_joint,
            target_local,
            &mut ctx.target_world,
        );
        (position(&ctx.target_world[leg.foot]) - goal).length()
    }

    /// Retargets a whole source clip, sampled at `options.fps` from 0 to its duration, into
    /// a clip on the target skeleton.
    ///
    /// # Errors
    /// Bad options, a clip that cannot be sampled on the source skeleton, too many frames,
    /// or `extract` without a node above the target's hips.
    pub fn retarget_clip(
        &self,
        clip: &Clip,
        options: &RetargetOptions,
    ) -> Result<Retargeted, RetargetError> {
        if !(options.fps.is_finite() && options.fps > 0.0 && options.fps <= MAX_FPS) {
            return Err(RetargetError::BadFps(options.fps));
        }
        let (ch, cs) = (options.contact_height, options.contact_speed);
        if !(ch.is_finite() && ch >= 0.0 && cs.is_finite() && cs >= 0.0) {
            return Err(RetargetError::BadContact {
                height: ch,
                speed: cs,
            });
        }
        let root = match options.root_motion {
            RootMotion::Extract => Some(
                self.target
                    .parent(JointIndex(self.target_hips as u32))
                    .ok_or_else(|| RetargetError::NoRootNode {
                        hips: self.target.names()[self.target_hips].clone(),
                    })?
                    .get(),
            ),
            _ => None,
        };
        let animation =
            Animation::new(clip, self.source.len()).map_err(|source| RetargetError::Animation {
                clip: clip.name.clone(),
                source,
            })?;
        let times = sample_times(clip.duration, options.fps);
        let animated = self.pairs.len() + 2;
        if times.len() > MAX_FRAMES || times.len().saturating_mul(animated) > MAX_KEYS {
            return Err(RetargetError::TooLarge {
                frames: times.len(),
                joints: animated,
            });
        }
        let frames = times.len();
        let mut sampling = SamplingContext::for_animation(&animation);
        let mut source_local = self.source.rest_pose().to_vec();
        let mut ctx = RetargetContext::new(self);
        let sample = |sampling: &mut SamplingContext, local: &mut [Transform], t: f32| {
            local.copy_from_slice(self.source.rest_pose());
            animation
                .sample(sampling, t, Wrap::Clamp, local)
                .map_err(|source| RetargetError::Sampling {
                    clip: clip.name.clone(),
                    source,
                })?;
            match local.iter().position(|t| !t.is_finite()) {
                Some(j) => Err(RetargetError::NonFinite {
                    joint: self.source.names()[j].clone(),
                }),
                None => Ok(()),
            }
        };

        // Pass 1: the source hips and feet over the clip.
        let mut hips = Vec::with_capacity(frames);
        let mut hips_rot = Vec::with_capacity(frames);
        let mut feet: [Vec<Vec3>; 2] = [Vec::new(), Vec::new()];
        for &t in &times {
            sample(&mut sampling, &mut source_local, t)?;
            local_to_model(&self.source, &source_local, &mut ctx.source_world);
            world_rotations(&self.source, &source_local, &mut ctx.source_rot);
            hips.push(position(&ctx.source_world[self.source_hips]));
            hips_rot.push(ctx.source_rot[self.source_hips]);
            for (side, leg) in self.legs.iter().enumerate() {
                if let Some(leg) = leg {
                    feet[side].push(position(&ctx.source_world[leg.source_foot]));
                }
            }
        }
        let dt = if frames > 1 { times[1] - times[0] } else { 1.0 };
        let contacts = feet.clone().map(|f| {
            contact_frames(
                &f,
                dt,
                ch * self.source_leg_length,
                cs * self.source_leg_length,
            )
        });
        let ramp = ((0.1 * options.fps).round() as usize).max(1);
        let weights = contacts.clone().map(|c| contact_weights(&c, ramp));

        // Root motion, target space.
        let shift: Vec<Vec3> = hips
            .iter()
            .map(|&h| self.yaw * (self.scale * horizontal(h - hips[0])))
            .collect();
        let forward = self.yaw * self.source_forward;
        let mut yaws = Vec::with_capacity(frames);
        let mut previous = 0.0f32;
        for r in &hips_rot {
            let turned =
                horizontal(self.yaw * (*r * hips_rot[0].inverse()) * self.yaw.inverse() * forward);
            let mut a = forward.cross(turned).y.atan2(forward.dot(turned));
            while a - previous > std::f32::consts::PI {
                a -= std::f32::consts::TAU;
            }
            while a - previous < -std::f32::consts::PI {
                a += std::f32::consts::TAU;
            }
            previous = a;
            yaws.push(a);
        }

        // Pass 2: the target pose per frame.
        let mut rotations: Vec<Vec<Quat>> = vec![Vec::with_capacity(frames); self.pairs.len()];
        let mut hips_t = Vec::with_capacity(frames);
        let (mut root_t, mut root_r) = (Vec::new(), Vec::new());
        let mut target_local = self.target.rest_pose().to_vec();
        let mut max_foot_error = 0.0f32;
        sampling.invalidate();
        for (i, &t) in times.iter().enumerate() {
            sample(&mut sampling, &mut source_local, t)?;
            let remove = if options.root_motion == RootMotion::InPlace {
                shift[i]
            } else {
                Vec3::ZERO
            };
            let carry = root.map(|r| (r, shift[i], yaws[i]));
            self.solve_frame(&source_local, &mut ctx, &mut target_local, remove, carry);
            if options.foot_ik {
                for (side, leg) in self.legs.iter().enumerate() {
                    let (Some(leg), w) = (leg, weights[side].get(i).copied().unwrap_or(0.0)) else {
                        continue;
                    };
                    if w > 0.0 {
                        let goal = self.map_point(feet[side][i]) - remove;
                        let e = self.foot_ik(*leg, goal, w, &mut ctx, &mut target_local);
                        if contacts[side][i] {
                            max_foot_error = max_foot_error.max(e);
                        }
                    }
                }
            }
            for (k, pair) in self.pairs.iter().enumerate() {
                rotations[k].push(target_local[pair.target].rotation);
            }
            hips_t.push(target_local[self.target_hips].translation);
            if let Some(r) = root {
                root_t.push(target_local[r].translation);
                root_r.push(target_local[r].rotation);
            }
        }
        let mut out = Clip {
            name: options.name.clone().unwrap_or_else(|| clip.name.clone()),
            duration: times[frames - 1],
            ..Clip::default()
        };
        for (pair, values) in self.pairs.iter().zip(rotations) {
            out.rotations.push(Track {
                values: continuous(values),
                ..keyed(pair.target, &times)
            });
        }
        out.translations.push(Track {
            values: hips_t,
            ..keyed(self.target_hips, &times)
        });
        if let Some(r) = root {
            out.translations.push(Track {
                values: root_t,
                ..keyed(r, &times)
            });
            out.rotations.push(Track {
                values: continuous(root_r),
                ..keyed(r, &times)
            });
            out.rotations.sort_by_key(|t| t.joint);
        }
        Ok(Retargeted {
            clip: out,
            frames,
            times,
            contacts,
            max_foot_error,
            root: root.map(|r| JointIndex(r as u32)),
        })
    }
}

/// An empty LINEAR track of `joint` at `times`.
fn keyed<T>(joint: usize, times: &[f32]) -> Track<T> {
    Track {
        joint: JointIndex(joint as u32),
        interpolation: Interpolation::Linear,
        times: times.to_vec(),
        values: Vec::new(),
    }
}

/// Flips quaternion signs so neighbours are in the same hemisphere (LINEAR keys then
/// interpolate the short way, and compare cleanly).
fn continuous(mut values: Vec<Quat>) -> Vec<Quat> {
    for i in 1..values.len() {
        if values[i].dot(values[i - 1]) < 0.0 {
            values[i] = -values[i];
        }
    }
    values
}

fn sample_times(duration: f32, fps: f32) -> Vec<f32> {
    let duration = if duration.is_finite() {
        duration.max(0.0)
    } else {
        0.0
    };
    let whole = (f64::from(duration) * f64::from(fps) + 1e-3).floor();
    let count = (whole as usize).min(MAX_FRAMES + 1);
    let mut times: Vec<f32> = (0..=count)
        .map(|i| (i as f64 / f64::from(fps)) as f32)
        .collect();
    if let Some(&last) = times.last()
        && last < duration - 1e-6
    {
        times.push(duration);
    }
    times.retain(|&t| t <= duration + 1e-6);
    if times.is_empty() {
        times.push(0.0);
    }
    times
}

/// Frames where a foot is within `height` of its lowest height and slower than `speed`
/// (central differences; one-sided at the ends).
fn contact_frames(foot: &[Vec3], dt: f32, height: f32, speed: f32) -> Vec<bool> {
    let Some(lowest) = foot.iter().map(|p| p.y).reduce(f32::min) else {
        return Vec::new();
    };
    let n = foot.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let v = if b > a {
                (foot[b] - foot[a]).length() / (dt * (b - a) as f32)
            } else {
                0.0
            };
            foot[i].y <= lowest + height && v <= speed
        })
        .collect()
}

/// IK weight per frame: 1 in contact, falling linearly to 0 over `ramp` frames either side.
fn contact_weights(contact: &[bool], ramp: usize) -> Vec<f32> {
    let n = contact.len();
    let mut dist = vec![usize::MAX; n];
    let mut last = None;
    for i in 0..n {
        if contact[i] {
            last = Some(i);
        }
        if let Some(l) = last {
            dist[i] = i - l;
        }
    }
    last = None;
    for i in (0..n).rev() {
        if contact[i] {
            last = Some(i);
        }
        if let Some(l) = last {
            dist[i] = dist[i].min(l - i);
        }
    }
    dist.iter()
        .map(|&d| {
            if d == usize::MAX {
                0.0
            } else {
                (1.0 - d as f32 / (ramp + 1) as f32).max(0.0)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_cover_the_clip() {
        assert_eq!(sample_times(1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(sample_times(0.9, 2.0), vec![0.0, 0.5, 0.9]);
        assert_eq!(sample_times(0.0, 30.0), vec![0.0]);
    }

    #[test]
    fn weights_ramp_around_contacts() {
        let c = [false, false, false, true, true, false, false, false];
        let w = contact_weights(&c, 2);
        let third = 1.0 / 3.0;
        let want = [0.0, third, 2.0 * third, 1.0, 1.0, 2.0 * third, third, 0.0];
        for (a, b) in w.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{w:?}");
        }
        assert_eq!(contact_weights(&[false; 3], 2), vec![0.0; 3]);
    }

    #[test]
    fn contacts_need_low_and_slow() {
        let foot = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.3, 0.5),
            Vec3::new(0.0, 0.3, 1.0),
        ];
        assert_eq!(
            contact_frames(&foot, 0.1, 0.05, 0.5),
            vec![true, true, false, false, false]
        );
    }

    #[test]
    fn root_motion_spellings() {
        for m in [RootMotion::Keep, RootMotion::InPlace, RootMotion::Extract] {
            assert_eq!(m.as_str().parse::<RootMotion>(), Ok(m));
        }
        assert!("inplace".parse::<RootMotion>().is_err());
    }
}
