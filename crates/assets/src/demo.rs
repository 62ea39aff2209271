//! The built-in demo character: a 1.72 m humanoid of chamfered boxes, one or more per bone,
//! smoothly skinned (two influences blended over a few centimetres at each joint), in
//! four materials, with two clips made in code.
//!
//! ```text
//!                 Head
//!                 Neck
//!  LeftHand ─ LeftForeArm ─ LeftUpperArm ─ LeftShoulder ─ Chest ─ RightShoulder ─ …
//!                           Spine
//!                 LeftUpLeg ─ Hips ─ RightUpLeg
//!                 LeftLeg          RightLeg
//!                 LeftFoot         RightFoot
//! ```
//!
//! Rest pose: a T-pose, every joint's rest rotation the identity, so joint-local axes are
//! the model axes at rest (+X the character's left, +Y up, +Z forward). Feet on y = 0.
//! Knees sit 1 cm forward and elbows 1 cm back of the straight line, so IK chains have a
//! bend direction.
//!
//! Clips (LINEAR keys, looping, first key = last key):
//! - "Walk": 1 s, a walk cycle in place — legs ±20°, knee up to 56° in swing, hips bob
//!   5 cm and turn ±3.4°, the spine counter-turns, arms down at the sides swinging
//!   against the legs.
//! - "Wave": 2 s, the right arm raised with the forearm up, waving 1.5 times a second;
//!   the left arm down, the head turned towards the hand.

use crate::mesh::{MeshBuilder, Segment};
use crate::skinned_asset;
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_gltf::{Asset, Material};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Transform};
use std::f32::consts::{FRAC_PI_2, TAU};

/// One joint of the demo character.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemoJoint {
    /// Name (as in `assets/demo.glb` and `assets/demo.rig.toml`).
    pub name: &'static str,
    /// Index of the parent in [`DEMO_JOINTS`].
    pub parent: Option<usize>,
    /// Rest position of the joint in model space, metres.
    pub position: [f32; 3],
}

const fn joint(name: &'static str, parent: Option<usize>, position: [f32; 3]) -> DemoJoint {
    DemoJoint {
        name,
        parent,
        position,
    }
}

/// The demo's joints, parents first, depth-first: index `i` is skeleton joint `i` (and
/// skin joint `i`) of [`demo_character`]; the mesh node `Body` comes after them.
pub const DEMO_JOINTS: [DemoJoint; 19] = [
    joint("Hips", None, [0.0, 0.95, 0.0]),
    joint("Spine", Some(0), [0.0, 1.05, 0.0]),
    joint("Chest", Some(1), [0.0, 1.22, 0.0]),
    joint("Neck", Some(2), [0.0, 1.44, 0.0]),
    joint("Head", Some(3), [0.0, 1.52, 0.0]),
    joint("LeftShoulder", Some(2), [0.03, 1.40, 0.0]),
    joint("LeftUpperArm", Some(5), [0.18, 1.40, 0.0]),
    joint("LeftForeArm", Some(6), [0.46, 1.40, -0.01]),
    joint("LeftHand", Some(7), [0.71, 1.40, 0.0]),
    joint("RightShoulder", Some(2), [-0.03, 1.40, 0.0]),
    joint("RightUpperArm", Some(9), [-0.18, 1.40, 0.0]),
    joint("RightForeArm", Some(10), [-0.46, 1.40, -0.01]),
    joint("RightHand", Some(11), [-0.71, 1.40, 0.0]),
    joint("LeftUpLeg", Some(0), [0.10, 0.92, 0.0]),
    joint("LeftLeg", Some(13), [0.10, 0.50, 0.01]),
    joint("LeftFoot", Some(14), [0.10, 0.08, 0.0]),
    joint("RightUpLeg", Some(0), [-0.10, 0.92, 0.0]),
    joint("RightLeg", Some(16), [-0.10, 0.50, 0.01]),
    joint("RightFoot", Some(17), [-0.10, 0.08, 0.0]),
];

/// Index of a demo joint by name (a compile-time table, so unknown names are bugs).
fn j(name: &str) -> usize {
    DEMO_JOINTS
        .iter()
        .position(|d| d.name == name)
        .unwrap_or_else(|| panic!("no demo joint {name}"))
}

/// The demo's armature as raw joints (rest rotations identity, translations from the
/// parent's rest position, metres).
#[must_use]
pub fn demo_skeleton() -> RawSkeleton {
    let joints = DEMO_JOINTS
        .iter()
        .map(|d| {
            let p = Vec3::from_array(d.position);
            let parent = d
                .parent
                .map_or(Vec3::ZERO, |i| Vec3::from_array(DEMO_JOINTS[i].position));
            RawJoint {
                name: d.name.to_owned(),
                parent: d.parent,
                rest: Transform::from_translation(p - parent),
            }
        })
        .collect();
    RawSkeleton { joints }
}

const SKIN: usize = 0;
const SHIRT: usize = 1;
const PANTS: usize = 2;
const DARK: usize = 3;

fn materials() -> Vec<Material> {
    let m = |name: &str, rgb: [f32; 3], roughness: f32| Material {
        name: name.to_owned(),
        base_color: Vec4::new(rgb[0], rgb[1], rgb[2], 1.0),
        metallic: 0.0,
        roughness,
        ..Material::default()
    };
    vec![
        m("Skin", [0.80, 0.52, 0.38], 0.6),
        m("Shirt", [0.10, 0.30, 0.72], 0.8),
        m("Pants", [0.16, 0.16, 0.20], 0.9),
        m("Shoes", [0.05, 0.04, 0.035], 0.5),
    ]
}

/// A box on `bone` from `a` to `b` (model space) blending into `start`/`end` joints.
#[allow(clippy::too_many_arguments)]
fn limb(
    bone: &str,
    a: [f32; 3],
    b: [f32; 3],
    half: [f32; 2],
    side: Vec3,
    start: Option<&str>,
    end: Option<&str>,
    blend: f32,
) -> Segment {
    Segment {
        bone: j(bone) as u16,
        start: Vec3::from_array(a),
        end: Vec3::from_array(b),
        half: Vec2::from_array(half),
        side,
        start_blend: start.map(|n| j(n) as u16),
        end_blend: end.map(|n| j(n) as u16),
        blend,
    }
}

/// The segments of the body, with their material.
fn body_segments() -> Vec<(usize, Segment)> {
    let pos = |n: &str| DEMO_JOINTS[j(n)].position;
    let mut out = vec![
        (
            PANTS,
            limb(
                "Hips",
                [0.0, 0.84, 0.0],
                pos("Spine"),
                [0.16, 0.10],
                Vec3::X,
                None,
                Some("Spine"),
                0.05,
            ),
        ),
        (
            SHIRT,
            limb(
                "Spine",
                pos("Spine"),
                pos("Chest"),
                [0.145, 0.09],
                Vec3::X,
                Some("Hips"),
                Some("Chest"),
                0.05,
            ),
        ),
        (
            SHIRT,
            limb(
                "Chest",
                pos("Chest"),
                pos("Neck"),
                [0.17, 0.105],
                Vec3::X,
                Some("Spine"),
                Some("Neck"),
                0.05,
            ),
        ),
        (
            SKIN,
            limb(
                "Neck",
                pos("Neck"),
                pos("Head"),
                [0.05, 0.05],
                Vec3::X,
                Some("Chest"),
                Some("Head"),
                0.03,
            ),
        ),
        (
            SKIN,
            limb(
                "Head",
                pos("Head"),
                [0.0, 1.72, 0.0],
                [0.09, 0.105],
                Vec3::X,
                Some("Neck"),
                None,
                0.03,
            ),
        ),
        (
            SKIN,
            Segment::rigid(
                j("Head") as u16,
                Vec3::new(0.0, 1.61, 0.09),
                Vec3::new(0.0, 1.61, 0.13),
                Vec2::new(0.015, 0.02),
                Vec3::X,
            ),
        ),
    ];
    for x in [-0.035, 0.035] {
        out.push((
            DARK,
            Segment::rigid(
                j("Head") as u16,
                Vec3::new(x, 1.65, 0.1),
                Vec3::new(x, 1.65, 0.11),
                Vec2::new(0.012, 0.012),
                Vec3::X,
            ),
        ));
    }
    for side in ["Left", "Right"] {
        let n = |part: &str| format!("{side}{part}");
        let p = |part: &str| pos(&n(part));
        let sx = if side == "Left" { 1.0 } else { -1.0 };
        let shoulder = n("Shoulder");
        let upper = n("UpperArm");
        let fore = n("ForeArm");
        let hand = n("Hand");
        let up_leg = n("UpLeg");
        let leg = n("Leg");
        let foot = n("Foot");
        let hand_end = [sx * 0.87, 1.40, 0.0];
        let foot_x = p("Foot")[0];
        out.extend([
            (
                SHIRT,
                limb(
                    &shoulder,
                    p("Shoulder"),
                    p("UpperArm"),
                    [0.06, 0.06],
                    Vec3::Z,
                    Some("Chest"),
                    Some(&upper),
                    0.04,
                ),
            ),
            (
                SHIRT,
                limb(
                    &upper,
                    p("UpperArm"),
                    p("ForeArm"),
                    [0.05, 0.05],
                    Vec3::Z,
                    Some(&shoulder),
                    Some(&fore),
                    0.05,
                ),
            ),
            (
                SKIN,
                limb(
                    &fore,
                    p("ForeArm"),
                    p("Hand"),
                    [0.04, 0.04],
                    Vec3::Z,
                    Some(&upper),
                    Some(&hand),
                    0.05,
                ),
            ),
            (
                SKIN,
                limb(
                    &hand,
                    p("Hand"),
                    hand_end,
                    [0.045, 0.02],
                    Vec3::Z,
                    Some(&fore),
                    None,
                    0.03,
                ),
            ),
            (
                PANTS,
                limb(
                    &up_leg,
                    p("UpLeg"),
                    p("Leg"),
                    [0.075, 0.075],
                    Vec3::X,
                    Some("Hips"),
                    Some(&leg),
                    0.06,
                ),
            ),
            (
                PANTS,
                limb(
                    &leg,
                    p("Leg"),
                    p("Foot"),
                    [0.055, 0.055],
                    Vec3::X,
                    Some(&up_leg),
                    Some(&foot),
                    0.05,
                ),
            ),
            (
                DARK,
                Segment::rigid(
                    j(&foot) as u16,
                    Vec3::new(foot_x, 0.04, -0.06),
                    Vec3::new(foot_x, 0.04, 0.19),
                    Vec2::new(0.05, 0.04),
                    Vec3::X,
                ),
            ),
        ]);
    }
    out
}

/// The demo character: the armature of [`DEMO_JOINTS`], a mesh node `Body` with one
/// primitive per material (Skin, Shirt, Pants, Shoes), a skin over all 19 joints, and
/// the clips of [`demo_clips`] in `clips`. Write it with
/// `export_glb(&asset, &asset.clips)` — `gen-assets` does, into `assets/demo.glb`.
#[must_use]
pub fn demo_character() -> Asset {
    let mut builders: Vec<MeshBuilder> = (0..4).map(|_| MeshBuilder::new()).collect();
    for (material, seg) in body_segments() {
        builders[material].add(&seg, Mat4::IDENTITY);
    }
    let primitives = builders
        .into_iter()
        .enumerate()
        .map(|(m, b)| b.build(m))
        .collect();
    // The armature is a fixed tree written above, so building it cannot fail.
    skinned_asset(
        "demo.glb",
        &demo_skeleton(),
        "Body",
        primitives,
        materials(),
        demo_clips(),
    )
    .expect("the demo armature is a tree")
}

/// Samples `f(t)` at `keys` evenly spaced times over `[0, duration]` as a LINEAR track.
fn track<T>(joint: &str, duration: f32, keys: usize, f: impl Fn(f32) -> T) -> Track<T> {
    let times: Vec<f32> = (0..keys)
        .map(|k| duration * k as f32 / (keys - 1) as f32)
        .collect();
    Track {
        joint: JointIndex(j(joint) as u32),
        interpolation: Interpolation::Linear,
        values: times.iter().map(|&t| f(t)).collect(),
        times,
    }
}

/// Angles of the walk at time `t` (seconds, 1 s cycle), radians. `side` is +1 for the
/// left leg, −1 for the right. Positive hip and knee angles (about +X) move the foot
/// backwards.
fn walk_leg(t: f32, side: f32) -> (f32, f32, f32) {
    let phase = TAU * t
        + if side > 0.0 {
            0.0
        } else {
            std::f32::consts::PI
        };
    let hip = 0.35 * phase.sin();
    // The knee bends most in mid-swing (phase π), when the leg passes under the body.
    let swing = (0.5 - 0.5 * phase.cos()).powi(3);
    let knee = 0.08 + 0.9 * swing;
    let ankle = -0.7 * (hip + knee);
    (hip, knee, ankle)
}

/// Arms hang 72° below the T-pose.
const ARM_DOWN: f32 = 1.25;

fn walk() -> Clip {
    const KEYS: usize = 25;
    const D: f32 = 1.0;
    let hips_y = DEMO_JOINTS[0].position[1];
    let mut clip = Clip {
        name: "Walk".to_owned(),
        duration: D,
        ..Clip::default()
    };
    clip.translations.push(track("Hips", D, KEYS, |t| {
        Vec3::new(0.0, hips_y - 0.025 + 0.025 * (2.0 * TAU * t).cos(), 0.0)
    }));
    clip.rotations.push(track("Hips", D, KEYS, |t| {
        Quat::from_rotation_y(0.06 * (TAU * t).sin())
    }));
    clip.rotations.push(track("Spine", D, KEYS, |t| {
        Quat::from_rotation_y(-0.08 * (TAU * t).sin())
    }));
    for (side, name) in [(1.0f32, "Left"), (-1.0, "Right")] {
        let n = |part: &str| format!("{name}{part}");
        clip.rotations.push(track(&n("UpLeg"), D, KEYS, |t| {
            Quat::from_rotation_x(walk_leg(t, side).0)
        }));
        clip.rotations.push(track(&n("Leg"), D, KEYS, |t| {
            Quat::from_rotation_x(walk_leg(t, side).1)
        }));
        clip.rotations.push(track(&n("Foot"), D, KEYS, |t| {
            Quat::from_rotation_x(walk_leg(t, side).2)
        }));
        // Each arm swings forward (−X rotation) while its own leg is back.
        clip.rotations.push(track(&n("UpperArm"), D, KEYS, |t| {
            let hip = walk_leg(t, side).0;
            Quat::from_rotation_x(-0.6 * hip) * Quat::from_rotation_z(-side * ARM_DOWN)
        }));
        // Elbow flexion is about local Y: negative for the left arm, positive for the right.
        clip.rotations.push(track(&n("ForeArm"), D, KEYS, |t| {
            let forward = 0.5 + 0.5 * (walk_leg(t, side).0 / 0.35);
            Quat::from_rotation_y(-side * (0.3 + 0.25 * forward))
        }));
    }
    clip
}

fn wave() -> Clip {
    const KEYS: usize = 49;
    const D: f32 = 2.0;
    let mut clip = Clip {
        name: "Wave".to_owned(),
        duration: D,
        ..Clip::default()
    };
    let wave = |t: f32| (TAU * 1.5 * t).sin();
    // Upper arm turned 90° about its own axis so the elbow bends upwards, then raised.
    clip.rotations.push(track("RightUpperArm", D, KEYS, |_| {
        Quat::from_rotation_z(-0.3) * Quat::from_rotation_x(-FRAC_PI_2)
    }));
    clip.rotations.push(track("RightForeArm", D, KEYS, |t| {
        Quat::from_rotation_y(1.45 + 0.35 * wave(t))
    }));
    clip.rotations.push(track("RightHand", D, KEYS, |t| {
        Quat::from_rotation_y(0.25 * (TAU * 1.5 * t + 0.6).sin())
    }));
    clip.rotations.push(track("LeftUpperArm", D, KEYS, |_| {
        Quat::from_rotation_z(-ARM_DOWN)
    }));
    clip.rotations.push(track("LeftForeArm", D, KEYS, |_| {
        Quat::from_rotation_y(-0.2)
    }));
    clip.rotations.push(track("Head", D, KEYS, |t| {
        Quat::from_rotation_y(-0.15)
            * Quat::from_rotation_z(0.05 * (std::f32::consts::PI * t).sin())
    }));
    clip.rotations.push(track("Spine", D, KEYS, |t| {
        Quat::from_rotation_z(0.03 * (std::f32::consts::PI * t).sin())
    }));
    clip
}

/// The demo's clips: "Walk" (1 s) and "Wave" (2 s), LINEAR keys, joint-local rotations
/// (and the Hips translation, metres) of the skeleton of [`demo_character`].
#[must_use]
pub fn demo_clips() -> Vec<Clip> {
    vec![walk(), wave()]
}

/// The text of `assets/demo.rig.toml`: hinge elbows and knees, ball shoulders and hips
/// with limits, and IK chains for the limbs. Axes are joint-local, which for the demo is
/// the model's axes at rest.
#[must_use]
pub fn demo_rig_text() -> String {
    let mut s = String::from(
        "# Rig file of the built-in demo character (generated by\n\
         # `cargo run -p puppetry-assets --bin gen-assets`; do not edit by hand).\n\
         # Axes are joint-local; every demo joint has the identity rest rotation, so they are\n\
         # the model's axes at rest: +X the character's left, +Y up, +Z forward.\n\n",
    );
    let mut add = |name: &str, body: &str| {
        s.push_str(&format!("[joints.{name}]\n{body}\n"));
    };
    add(
        "Spine",
        "kind = \"ball\"\nswing_deg = 30\ntwist_deg = [-40, 40]\n",
    );
    add(
        "Chest",
        "kind = \"ball\"\nswing_deg = 25\ntwist_deg = [-30, 30]\n",
    );
    add(
        "Neck",
        "kind = \"ball\"\nswing_deg = 40\ntwist_deg = [-60, 60]\n",
    );
    add(
        "Head",
        "kind = \"ball\"\nswing_deg = 40\ntwist_deg = [-70, 70]\n",
    );
    for (side, flex) in [("Left", "[-150, 0]"), ("Right", "[0, 150]")] {
        add(
            &format!("{side}Shoulder"),
            "kind = \"universal\"\naxes = [[0, 0, 1], [0, 1, 0]]\nlimits_deg = [[-25, 25], [-25, 25]]\n",
        );
        add(
            &format!("{side}UpperArm"),
            "kind = \"ball\"\nswing_deg = 110\ntwist_deg = [-100, 100]\n",
        );
        add(
            &format!("{side}ForeArm"),
            &format!(
                "kind = \"hinge\"            # elbow: flexes the forearm forwards\naxis = [0, 1, 0]\nlimits_deg = {flex}\n"
            ),
        );
        add(
            &format!("{side}Hand"),
            "kind = \"universal\"\naxes = [[0, 1, 0], [0, 0, 1]]\nlimits_deg = [[-60, 60], [-40, 40]]\n",
        );
        add(
            &format!("{side}UpLeg"),
            "kind = \"ball\"\nswing_deg = 100\ntwist_deg = [-45, 45]\n",
        );
        add(
            &format!("{side}Leg"),
            "kind = \"hinge\"            # knee: flexes the shin backwards\naxis = [1, 0, 0]\nlimits_deg = [0, 150]\n",
        );
        add(
            &format!("{side}Foot"),
            "kind = \"hinge\"            # ankle\naxis = [1, 0, 0]\nlimits_deg = [-45, 45]\n",
        );
    }
    for (chain, root, effector, solver) in [
        ("left_arm", "LeftUpperArm", "LeftHand", "two-bone"),
        ("right_arm", "RightUpperArm", "RightHand", "two-bone"),
        ("left_leg", "LeftUpLeg", "LeftFoot", "two-bone"),
        ("right_leg", "RightUpLeg", "RightFoot", "two-bone"),
        ("spine", "Spine", "Head", "fabrik"),
    ] {
        s.push_str(&format!(
            "[chains.{chain}]\nroot = \"{root}\"\neffector = \"{effector}\"\nsolver = \"{solver}\"\n\n"
        ));
    }
    s.pop();
    s
}
