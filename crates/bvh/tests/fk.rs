//! BVH files written here, imported, sampled through anim and posed through rig's FK, with
//! world positions checked against FK computed by hand (elementary rotation matrices built
//! from cos/sin, multiplied in the channel order) and against worked closed forms.

use glam::{Mat3, Mat4, Vec3};
use puppetry_anim::{Animation, SamplingContext, Wrap};
use puppetry_bvh::{BvhOptions, Channel, Motion, parse};
use puppetry_rig::{JointIndex, local_to_model};
use std::path::Path;

macro_rules! assert_near {
    ($a:expr, $b:expr, $tol:expr) => {{
        let (a, b): (Vec3, Vec3) = ($a, $b);
        assert!(
            (a - b).abs().max_element() <= $tol,
            "{a} vs {b}: difference {} > {}",
            (a - b).abs().max_element(),
            $tol
        );
    }};
}

fn motion(text: &str) -> Motion {
    parse(text, Path::new("test.bvh"), &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// World positions of every joint at `time`, through the project's sampler and FK.
fn world_positions(m: &Motion, time: f32) -> Vec<Vec3> {
    let mut local = m.skeleton.rest_pose().to_vec();
    if let Some(clip) = &m.clip {
        let a = Animation::new(clip, m.skeleton.len()).expect("clip fits");
        let mut ctx = SamplingContext::for_animation(&a);
        a.sample(&mut ctx, time, Wrap::Clamp, &mut local)
            .expect("samples");
    }
    let mut world = vec![Mat4::IDENTITY; m.skeleton.len()];
    local_to_model(&m.skeleton, &local, &mut world);
    world.iter().map(|w| w.w_axis.truncate()).collect()
}

/// The elementary rotation about axis 0/1/2 by `deg` degrees, written out.
fn elementary(axis: usize, deg: f32) -> Mat3 {
    let (s, c) = deg.to_radians().sin_cos();
    match axis {
        0 => Mat3::from_cols(
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, c, s),
            Vec3::new(0.0, -s, c),
        ),
        1 => Mat3::from_cols(
            Vec3::new(c, 0.0, -s),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(s, 0.0, c),
        ),
        _ => Mat3::from_cols(
            Vec3::new(c, s, 0.0),
            Vec3::new(-s, c, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ),
    }
}

const ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

fn order_name(order: [usize; 3]) -> String {
    order.map(|a| ["X", "Y", "Z"][a]).concat()
}

fn rotation_channels(order: [usize; 3]) -> String {
    order
        .map(|a| format!("{}rotation", ["X", "Y", "Z"][a]))
        .join(" ")
}

/// A root with 6 channels (positions, then rotations in `order`), one 3-channel joint in
/// the same order, optionally an End Site; two frames.
fn chain(order: [usize; 3], end_site: bool, frames: &[[f32; 9]]) -> String {
    let r = rotation_channels(order);
    let end = if end_site {
        "    End Site\n    {\n      OFFSET 0 0 5\n    }\n"
    } else {
        ""
    };
    let mut s = format!(
        "HIERARCHY\nROOT Hips\n{{\n  OFFSET 1 2 3\n  CHANNELS 6 Xposition Yposition Zposition {r}\n  JOINT Arm\n  {{\n    OFFSET 0 10 0\n    CHANNELS 3 {r}\n{end}  }}\n}}\nMOTION\nFrames: {}\nFrame Time: 0.5\n",
        frames.len()
    );
    for f in frames {
        let line: Vec<String> = f.iter().map(|v| v.to_string()).collect();
        s.push_str(&line.join(" "));
        s.push('\n');
    }
    s
}

#[test]
fn every_rotation_order_matches_hand_fk() {
    // Root at (10, 20, 30) cm rotated (a1, a2, a3) about the listed axes, the arm by
    // (b1, b2, b3); arm offset (0, 10, 0) cm, End Site (0, 0, 5) cm.
    let angles = [[30.0, 45.0, 60.0], [-20.0, 75.0, 110.0]];
    for order in ORDERS {
        for end_site in [false, true] {
            let frame1 = [
                10.0,
                20.0,
                30.0,
                angles[0][0],
                angles[0][1],
                angles[0][2],
                angles[1][0],
                angles[1][1],
                angles[1][2],
            ];
            let m = motion(&chain(order, end_site, &[[0.0; 9], frame1]));
            assert_eq!(m.skeleton.len(), 2 + usize::from(end_site));
            assert_eq!(m.frames, 2);
            let got = world_positions(&m, 0.5);
            let rot = |a: [f32; 3]| {
                elementary(order[0], a[0]) * elementary(order[1], a[1]) * elementary(order[2], a[2])
            };
            let root_rot = rot(angles[0]);
            let arm_rot = root_rot * rot(angles[1]);
            let root = Vec3::new(0.1, 0.2, 0.3);
            let arm = root + root_rot * Vec3::new(0.0, 0.1, 0.0);
            let name = order_name(order);
            assert_near!(got[0], root, 1e-6);
            assert_near!(got[1], arm, 1e-5);
            if end_site {
                assert_eq!(m.skeleton.names()[2], "Arm_end", "{name}");
                assert_near!(got[2], arm + arm_rot * Vec3::new(0.0, 0.0, 0.05), 1e-5);
            }
            // Frame 0: no rotation, the root's positions (0, 0, 0) replace its OFFSET.
            let rest = world_positions(&m, 0.0);
            assert_near!(rest[0], Vec3::ZERO, 0.0);
            assert_near!(rest[1], Vec3::new(0.0, 0.1, 0.0), 1e-7);
        }
    }
}

#[test]
fn worked_closed_forms_tell_the_orders_apart() {
    // Z = 90°, X = 90° on the root; arm offset (0, 10, 0) cm = (0, 0.1, 0) m.
    // ZXY: Rz(90)·Rx(90)·(0, 1, 0) = Rz(90)·(0, 0, 1) = (0, 0, 1).
    // XZY: Rx(90)·Rz(90)·(0, 1, 0) = Rx(90)·(-1, 0, 0) = (-1, 0, 0).
    // YXZ, all 90°: Ry(90)·Rx(90)·Rz(90)·(0, 1, 0) = Ry(90)·Rx(90)·(-1, 0, 0)
    //      = Ry(90)·(-1, 0, 0) = (0, 0, 1).
    let cases: [([usize; 3], [f32; 3], Vec3); 3] = [
        ([2, 0, 1], [90.0, 90.0, 0.0], Vec3::new(0.0, 0.0, 0.1)),
        ([0, 2, 1], [90.0, 90.0, 0.0], Vec3::new(-0.1, 0.0, 0.0)),
        ([1, 0, 2], [90.0, 90.0, 90.0], Vec3::new(0.0, 0.0, 0.1)),
    ];
    for (order, a, arm) in cases {
        let f = [0.0, 0.0, 0.0, a[0], a[1], a[2], 0.0, 0.0, 0.0];
        let m = motion(&chain(order, false, &[f]));
        let got = world_positions(&m, 0.0);
        assert_near!(got[1], arm, 1e-6);
    }
}

#[test]
fn frames_interpolate_linearly_and_clamp() {
    // Root X position 0 → 100 cm over one frame of 0.5 s: 0.25 s is 0.5 m; after the end
    // the last frame holds.
    let m = motion(&chain(
        [2, 0, 1],
        true,
        &[[0.0; 9], [100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
    ));
    let clip = m.clip.as_ref().expect("clip");
    assert_eq!(clip.name, "test");
    assert!((clip.duration - 0.5).abs() < 1e-7);
    assert_eq!(clip.translations.len(), 1);
    assert_eq!(clip.rotations.len(), 2);
    assert_eq!(clip.translations[0].times, [0.0, 0.5]);
    assert_near!(world_positions(&m, 0.25)[0], Vec3::new(0.5, 0.0, 0.0), 1e-6);
    assert_near!(world_positions(&m, 9.0)[0], Vec3::new(1.0, 0.0, 0.0), 1e-6);
    // A 90° turn about Z over the frame: halfway is 45° (slerp), the arm tip at
    // (-sin 45°, cos 45°) · 0.1.
    let m = motion(&chain(
        [2, 0, 1],
        false,
        &[[0.0; 9], [0.0, 0.0, 0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
    ));
    let h = std::f32::consts::FRAC_1_SQRT_2 * 0.1;
    assert_near!(world_positions(&m, 0.25)[1], Vec3::new(-h, h, 0.0), 1e-6);
}

#[test]
fn a_joint_with_position_channels_and_offsets_in_any_order() {
    // The elbow lists CHANNELS before OFFSET and has position channels; the hand's OFFSET
    // comes after its End Site; the root has rotations only (its OFFSET translates it).
    // Positions on a joint replace its OFFSET axis by axis: the elbow has no Zposition, so
    // its z stays at the OFFSET's 7 cm.
    let text = "HIERARCHY\nROOT Root\n{\n  OFFSET 0 100 0\n  CHANNELS 3 Yrotation Xrotation Zrotation\n  JOINT Elbow\n  {\n    CHANNELS 5 Zrotation Xposition Xrotation Yposition Yrotation\n    OFFSET 0 50 7\n    JOINT Hand\n    {\n      End Site\n      {\n        OFFSET 20 0 0\n      }\n      OFFSET 0 30 0\n    }\n  }\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n90 0 0   0 4 0 60 0\n";
    let m = motion(text);
    assert_eq!(m.skeleton.names(), ["Root", "Elbow", "Hand", "Hand_end"]);
    assert_eq!(
        m.channels[1],
        [
            Channel::Zrotation,
            Channel::Xposition,
            Channel::Xrotation,
            Channel::Yposition,
            Channel::Yrotation
        ]
    );
    let got = world_positions(&m, 0.0);
    // Root: (0, 1, 0), turned 90° about Y: x → -z, z → x.
    let ry = elementary(1, 90.0);
    assert_near!(got[0], Vec3::new(0.0, 1.0, 0.0), 1e-6);
    // Elbow local translation (0.04, 0.60, 0.07) m, rotated by the root.
    let elbow = Vec3::new(0.0, 1.0, 0.0) + ry * Vec3::new(0.04, 0.6, 0.07);
    assert_near!(got[1], elbow, 1e-6);
    assert_near!(got[1], Vec3::new(0.07, 1.6, -0.04), 1e-6);
    // Hand: (0, 0.3, 0) in the elbow (no elbow rotation), end site (0.2, 0, 0) below it.
    assert_near!(got[2], elbow + ry * Vec3::new(0.0, 0.3, 0.0), 1e-6);
    assert_near!(got[3], got[2] + ry * Vec3::new(0.2, 0.0, 0.0), 1e-6);
    assert_near!(got[3], Vec3::new(0.07, 1.9, -0.24), 1e-6);
}

#[test]
fn scale_and_units() {
    let text = chain(
        [0, 1, 2],
        false,
        &[[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
    );
    let metres = parse(&text, Path::new("m.bvh"), &BvhOptions { scale: 1.0 }).expect("parses");
    let got = world_positions(&metres, 0.0);
    assert_near!(got[0], Vec3::new(1.0, 2.0, 3.0), 0.0);
    assert_near!(got[1], Vec3::new(1.0, 12.0, 3.0), 0.0);
    let rest = metres.skeleton.rest_pose();
    assert_eq!(rest[0].translation, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(rest[1].translation, Vec3::new(0.0, 10.0, 0.0));
}

#[test]
fn zero_frames_give_no_clip_and_several_roots_one_scene() {
    let text = "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n}\nROOT B\n{\n  OFFSET 100 0 0\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 0\nFrame Time: 0.04\n";
    let m = motion(text);
    assert!(m.clip.is_none());
    assert_eq!(m.frames, 0);
    assert!((m.frame_time - 0.04).abs() < 1e-9);
    assert_eq!(m.skeleton.parents()[2], Some(JointIndex(1)));
    let asset = m.into_asset(Path::new("two.bvh"));
    assert_eq!(asset.scenes[0].roots, [0, 1]);
    assert_eq!(asset.node_names, ["A", "B", "B_end"]);
    assert!(asset.meshes.is_empty() && asset.skins.is_empty() && asset.clips.is_empty());
}

#[test]
fn the_committed_wave_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/bvh/wave.bvh");
    let asset =
        puppetry_bvh::import(&path, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(asset.clips.len(), 1);
    assert_eq!(asset.clips[0].name, "wave");
    assert!(asset.clips[0].duration > 0.9);
}
