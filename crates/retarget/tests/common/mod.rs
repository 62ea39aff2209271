//! Rigs and clips the retargeting tests generate: one humanoid in T-pose or A-pose, scaled,
//! with other leg proportions or other joint names, and clips with known motion.
#![allow(dead_code)]

use glam::{Mat4, Quat, Vec3};
use puppetry_anim::{Animation, Clip, Interpolation, SamplingContext, Track, Wrap};
use puppetry_ik::TwoBoneJob;
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform, local_to_model};

/// Joint names: the plain (VRM-like) set, or Unreal-style.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Names {
    Plain,
    Unreal,
}

#[derive(Clone, Copy)]
pub struct RigSpec {
    pub names: Names,
    /// Upper arms rotated 45° down at rest (their children follow).
    pub a_pose: bool,
    /// Every offset × this.
    pub scale: f32,
    /// Thigh and shin offsets × these (after `scale`).
    pub thigh: f32,
    pub shin: f32,
    /// A `Root` node above the hips.
    pub root: bool,
}

impl Default for RigSpec {
    fn default() -> Self {
        Self {
            names: Names::Plain,
            a_pose: false,
            scale: 1.0,
            thigh: 1.0,
            shin: 1.0,
            root: true,
        }
    }
}

/// Plain name → the Unreal-style one.
fn unreal(name: &str) -> String {
    let table = [
        ("Root", "root"),
        ("Hips", "pelvis"),
        ("Spine", "spine_01"),
        ("Chest", "spine_02"),
        ("Neck", "neck_01"),
        ("Head", "head"),
        ("Shoulder", "clavicle"),
        ("UpperArm", "upperarm"),
        ("LowerArm", "lowerarm"),
        ("Hand", "hand"),
        ("UpperLeg", "thigh"),
        ("LowerLeg", "calf"),
        ("Foot", "foot"),
        ("Toes", "ball"),
    ];
    for (side, suffix) in [("Left", "_l"), ("Right", "_r")] {
        if let Some(part) = name.strip_prefix(side) {
            let base = table.iter().find(|(p, _)| *p == part).map(|(_, u)| *u);
            return format!("{}{suffix}", base.unwrap_or(part));
        }
    }
    table
        .iter()
        .find(|(p, _)| *p == name)
        .map_or(name.to_owned(), |(_, u)| (*u).to_owned())
}

/// The plain names of the humanoid joints, in the order [`humanoid`] builds them.
pub const PLAIN: [&str; 22] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftUpperArm",
    "LeftLowerArm",
    "LeftHand",
    "RightShoulder",
    "RightUpperArm",
    "RightLowerArm",
    "RightHand",
    "LeftUpperLeg",
    "LeftLowerLeg",
    "LeftFoot",
    "LeftToes",
    "RightUpperLeg",
    "RightLowerLeg",
    "RightFoot",
    "RightToes",
    "Root",
];

/// A 1.72 m humanoid facing +Z (+X its left), feet (ankles) 8 cm above y = 0 at scale 1.
pub fn humanoid(spec: RigSpec) -> Skeleton {
    let mut joints: Vec<RawJoint> = Vec::new();
    let name = |n: &str| match spec.names {
        Names::Plain => n.to_owned(),
        Names::Unreal => unreal(n),
    };
    let mut add = |n: &str, parent: Option<usize>, t: Vec3, r: Quat| {
        joints.push(RawJoint {
            name: name(n),
            parent,
            rest: Transform::from_trs(t * spec.scale, r, Vec3::ONE),
        });
        joints.len() - 1
    };
    let root = spec
        .root
        .then(|| add("Root", None, Vec3::ZERO, Quat::IDENTITY));
    let hips = add("Hips", root, Vec3::new(0.0, 0.95, 0.0), Quat::IDENTITY);
    let spine = add("Spine", Some(hips), Vec3::Y * 0.1, Quat::IDENTITY);
    let chest = add("Chest", Some(spine), Vec3::Y * 0.17, Quat::IDENTITY);
    let neck = add("Neck", Some(chest), Vec3::Y * 0.22, Quat::IDENTITY);
    add("Head", Some(neck), Vec3::Y * 0.08, Quat::IDENTITY);
    for (side, x) in [("Left", 1.0f32), ("Right", -1.0)] {
        let down = if spec.a_pose {
            Quat::from_rotation_z(-x * std::f32::consts::FRAC_PI_4)
        } else {
            Quat::IDENTITY
        };
        let s = |p: &str| format!("{side}{p}");
        let sh = add(
            &s("Shoulder"),
            Some(chest),
            Vec3::new(x * 0.03, 0.18, 0.0),
            Quat::IDENTITY,
        );
        let ua = add(&s("UpperArm"), Some(sh), Vec3::X * x * 0.15, down);
        // Straight arms: the elbow on the upper arm's axis, so the rest-pose alignment (a
        // shortest arc between the bone directions) is exactly the A-pose's 45° turn.
        let la = add(&s("LowerArm"), Some(ua), Vec3::X * x * 0.28, Quat::IDENTITY);
        add(&s("Hand"), Some(la), Vec3::X * x * 0.25, Quat::IDENTITY);
    }
    for (side, x) in [("Left", 1.0f32), ("Right", -1.0)] {
        let s = |p: &str| format!("{side}{p}");
        let ul = add(
            &s("UpperLeg"),
            Some(hips),
            Vec3::new(x * 0.1, -0.03, 0.0),
            Quat::IDENTITY,
        );
        let ll = add(
            &s("LowerLeg"),
            Some(ul),
            Vec3::new(0.0, -0.42, 0.01) * spec.thigh,
            Quat::IDENTITY,
        );
        let ft = add(
            &s("Foot"),
            Some(ll),
            Vec3::new(0.0, -0.42, -0.01) * spec.shin,
            Quat::IDENTITY,
        );
        add(
            &s("Toes"),
            Some(ft),
            Vec3::new(0.0, -0.06, 0.12),
            Quat::IDENTITY,
        );
    }
    Skeleton::build(&RawSkeleton { joints }).expect("a tree").0
}

pub fn joint(skeleton: &Skeleton, plain: &str, names: Names) -> JointIndex {
    let n = match names {
        Names::Plain => plain.to_owned(),
        Names::Unreal => unreal(plain),
    };
    skeleton.find(&n).unwrap_or_else(|| panic!("no joint {n}"))
}

pub fn track<T>(joint: JointIndex, times: &[f32], values: Vec<T>) -> Track<T> {
    Track {
        joint,
        interpolation: Interpolation::Linear,
        times: times.to_vec(),
        values,
    }
}

/// Key times `i / fps`, computed as the retargeter computes its sample times.
pub fn times(duration: f32, fps: f32) -> Vec<f32> {
    let n = (f64::from(duration) * f64::from(fps) + 1e-3).floor() as usize;
    (0..=n)
        .map(|i| (i as f64 / f64::from(fps)) as f32)
        .collect()
}

/// A clip turning every joint of the plain humanoid (T-pose rest) through a few tenths of
/// a radian about all three axes, and moving the hips: known, arbitrary motion.
pub fn wiggle(skeleton: &Skeleton) -> Clip {
    let t = times(1.0, 30.0);
    let mut clip = Clip {
        name: "Wiggle".into(),
        duration: 1.0,
        ..Clip::default()
    };
    for (k, name) in PLAIN[..21].iter().enumerate() {
        let j = joint(skeleton, name, Names::Plain);
        let phase = k as f32 * 0.7;
        let values = t
            .iter()
            .map(|&s| {
                let a = std::f32::consts::TAU * s + phase;
                Quat::from_euler(
                    glam::EulerRot::YXZ,
                    0.3 * a.sin(),
                    0.4 * a.cos(),
                    0.25 * (2.0 * a).sin(),
                )
            })
            .collect();
        clip.rotations.push(track(j, &t, values));
    }
    let hips = joint(skeleton, "Hips", Names::Plain);
    let values = t
        .iter()
        .map(|&s| Vec3::new(0.05 * (3.0 * s).sin(), 0.95 - 0.03 * s, 0.8 * s))
        .collect();
    clip.translations.push(track(hips, &t, values));
    clip
}

pub const WALK_SPEED: f32 = 0.8;
pub const WALK_FPS: f32 = 60.0;
pub const STANCE: f32 = 0.6;

/// Which frames of [`walk`] have a foot planted (by construction), per leg.
pub fn stance(times: &[f32], side: usize) -> Vec<bool> {
    times
        .iter()
        .map(|&t| (t + 0.5 * side as f32).rem_euclid(1.0) < STANCE - 1e-4)
        .collect()
}

/// The foot's world position at `t` in [`walk`]: planted during the stance, eased forward
/// with a lift during the swing.
fn foot_path(t: f32, side: usize) -> Vec3 {
    let x = if side == 0 { 0.1 } else { -0.1 };
    let shifted = t + 0.5 * side as f32;
    let cycle = shifted.floor();
    let phase = shifted - cycle;
    let plant = |n: f32| WALK_SPEED * (n + 0.3) - 0.5 * side as f32 * WALK_SPEED;
    if phase < STANCE {
        Vec3::new(x, 0.08, plant(cycle))
    } else {
        let s = (phase - STANCE) / (1.0 - STANCE);
        let ease = 0.5 - 0.5 * (std::f32::consts::PI * s).cos();
        let lift = (std::f32::consts::PI * s).sin().powi(2);
        let z = plant(cycle) + (plant(cycle + 1.0) - plant(cycle)) * ease;
        Vec3::new(x, 0.08 + 0.08 * lift, z)
    }
}

/// A 2 s walk at 0.8 m/s along +Z on the plain humanoid at scale 1: the hips move forward
/// (and turn ±0.1 rad), each ankle is planted for 0.6 of every 1 s cycle; the leg rotations
/// come from the two-bone IK solve on the source rig, so the planted feet do not move.
pub fn walk(skeleton: &Skeleton) -> Clip {
    let t = times(2.0, WALK_FPS);
    let hips = joint(skeleton, "Hips", Names::Plain);
    let legs = [("Left", 0usize), ("Right", 1)].map(|(side, k)| {
        (
            k,
            joint(skeleton, &format!("{side}UpperLeg"), Names::Plain),
            joint(skeleton, &format!("{side}LowerLeg"), Names::Plain),
            joint(skeleton, &format!("{side}Foot"), Names::Plain),
        )
    });
    let mut hips_t = Vec::new();
    let mut hips_r = Vec::new();
    let mut leg_r: Vec<Vec<Quat>> = vec![Vec::new(); 4];
    for &s in &t {
        let mut local = skeleton.rest_pose().to_vec();
        let h = Vec3::new(
            0.0,
            0.88 + 0.01 * (std::f32::consts::TAU * 2.0 * s).cos(),
            WALK_SPEED * s,
        );
        let turn = Quat::from_rotation_y(0.1 * (std::f32::consts::TAU * s).sin());
        local[hips.get()] = Transform::from_trs(h, turn, Vec3::ONE);
        for &(k, upper, lower, foot) in &legs {
            let mut world = vec![Mat4::IDENTITY; skeleton.len()];
            local_to_model(skeleton, &local, &mut world);
            let rot = |j: JointIndex| world[j.get()].to_scale_rotation_translation().1;
            let pos = |j: JointIndex| world[j.get()].w_axis.truncate();
            let job = TwoBoneJob {
                start_position: pos(upper),
                start_rotation: rot(upper),
                mid_position: pos(lower),
                mid_rotation: rot(lower),
                end_position: pos(foot),
                target: foot_path(s, k),
                pole: None,
                mid_axis: None,
                start_axis: None,
                soft: None,
                weight: 1.0,
                flip: false,
            };
            let solution = job.run();
            assert!(
                solution.reached,
                "walk: the leg reaches its foot at t = {s}"
            );
            local[upper.get()].rotation =
                (local[upper.get()].rotation * solution.start_correction).normalize();
            local[lower.get()].rotation =
                (local[lower.get()].rotation * solution.mid_correction).normalize();
            leg_r[2 * k].push(local[upper.get()].rotation);
            leg_r[2 * k + 1].push(local[lower.get()].rotation);
        }
        hips_t.push(h);
        hips_r.push(turn);
    }
    let mut clip = Clip {
        name: "Walk".into(),
        duration: *t.last().expect("frames"),
        ..Clip::default()
    };
    clip.translations.push(track(hips, &t, hips_t));
    clip.rotations.push(track(hips, &t, hips_r));
    for &(k, upper, lower, _) in &legs {
        clip.rotations.push(track(upper, &t, leg_r[2 * k].clone()));
        clip.rotations
            .push(track(lower, &t, leg_r[2 * k + 1].clone()));
    }
    clip
}

/// World matrices of `skeleton` playing `clip` at each of `times`.
pub fn play(skeleton: &Skeleton, clip: &Clip, times: &[f32]) -> Vec<Vec<Mat4>> {
    let animation = Animation::new(clip, skeleton.len()).expect("clip fits the skeleton");
    let mut context = SamplingContext::for_animation(&animation);
    times
        .iter()
        .map(|&t| {
            let mut local = skeleton.rest_pose().to_vec();
            animation
                .sample(&mut context, t, Wrap::Clamp, &mut local)
                .expect("samples");
            let mut world = vec![Mat4::IDENTITY; skeleton.len()];
            local_to_model(skeleton, &local, &mut world);
            world
        })
        .collect()
}

pub fn rotation(m: &Mat4) -> Quat {
    m.to_scale_rotation_translation().1
}

pub fn position(m: &Mat4) -> Vec3 {
    m.w_axis.truncate()
}

/// The angle between two rotations, radians.
pub fn angle(a: Quat, b: Quat) -> f32 {
    // atan2 of the vector and scalar parts keeps small angles exact (acos of a dot near 1
    // would lose them below 1e-3 rad in f32).
    let d = a.inverse() * b;
    2.0 * d.xyz().length().atan2(d.w.abs())
}
