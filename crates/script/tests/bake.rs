//! Baking a scripted animation into a clip, exporting it as GLB, importing it again and
//! checking the re-sampled pose against the scripted frames.

mod common;

use glam::{Mat4, Vec3};
use puppetry_anim::{Animation, SamplingContext, Wrap};
use puppetry_gltf::{ImportOptions, export_glb, import_slice};
use puppetry_rig::{RigFile, local_to_model};
use puppetry_script::{BakeOptions, Script, ScriptedCharacter, bake};
use std::path::Path;

fn demo_character(script: &str) -> (puppetry_gltf::Asset, ScriptedCharacter) {
    let asset = puppetry_assets::demo_character();
    let rig = RigFile::parse(puppetry_assets::DEMO_RIG, Path::new("demo.rig.toml")).unwrap();
    let kinds = rig.resolve(&asset.skeleton).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scripts")
        .join(script);
    let script = Script::from_file(&path).unwrap();
    let c = ScriptedCharacter::from_asset(&asset, &kinds, script).unwrap();
    (asset, c)
}

/// Bakes `script` on the demo over `start..=end`, round-trips through GLB, and compares.
fn round_trip(script: &str, start: f32, end: f32) -> puppetry_script::BakeStats {
    let (asset, mut c) = demo_character(script);
    let options = BakeOptions {
        fps: 30.0,
        start,
        end,
        name: "scripted".into(),
        ..BakeOptions::default()
    };
    let (clip, stats) = bake(&mut c, &options).unwrap();
    assert_eq!(stats.frames, ((end - start) * 30.0).round() as usize + 1);
    assert!(stats.keys_after < stats.keys_before, "{stats}");
    assert!(stats.max_position_error <= 1e-4, "{stats}");

    let bytes = export_glb(&asset, std::slice::from_ref(&clip)).unwrap();
    let back = import_slice(
        &bytes,
        None,
        Path::new("baked.glb"),
        &ImportOptions::default(),
    )
    .unwrap();
    let baked = back
        .clips
        .iter()
        .find(|c| c.name == "scripted")
        .expect("baked clip");
    let skeleton = &back.skeleton;
    let n = skeleton.len();
    let animation = Animation::new(baked, n).unwrap();
    let mut ctx = SamplingContext::for_animation(&animation);
    // Joints matched by name (node order may differ between the two files).
    let map: Vec<usize> = c
        .skeleton()
        .names()
        .iter()
        .map(|name| skeleton.find(name).expect("same joints").get())
        .collect();

    let (_, mut fresh) = demo_character(script);
    let mut local = skeleton.rest_pose().to_vec();
    let mut world = vec![Mat4::IDENTITY; n];
    let (mut worst_t, mut worst_q, mut worst_p) = (0.0f32, 0.0f32, 0.0f32);
    for k in 0..stats.frames {
        let t = start + k as f32 / 30.0;
        let f = fresh.evaluate(t).unwrap();
        local.copy_from_slice(skeleton.rest_pose());
        animation
            .sample(&mut ctx, t - start, Wrap::Clamp, &mut local)
            .unwrap();
        local_to_model(skeleton, &local, &mut world);
        for (j, &b) in map.iter().enumerate() {
            let (want, got) = (f.pose.local[j], local[b]);
            worst_t = worst_t.max(want.translation.distance(got.translation));
            let q = if want.rotation.dot(got.rotation) < 0.0 {
                -got.rotation
            } else {
                got.rotation
            };
            worst_q = worst_q.max(
                (want.rotation.xyz() - q.xyz())
                    .abs()
                    .max_element()
                    .max((want.rotation.w - q.w).abs()),
            );
            worst_p = worst_p.max(f.pose.world[j].w_axis.distance(world[b].w_axis));
        }
    }
    assert!(worst_t <= 1e-4, "translation off by {worst_t}");
    assert!(worst_q <= 1e-4, "rotation component off by {worst_q}");
    assert!(worst_p <= 1e-4, "world position off by {worst_p}");
    stats
}

#[test]
fn baked_hand_circle_reimports_within_tolerance() {
    let stats = round_trip("hand-circle.rhai", 0.0, 2.0);
    eprintln!("hand-circle: {stats}");
    // The walk's linear keys (25 a second) come through nearly one for one; the IK'd arm
    // needs more, the untouched joints one each.
    assert!(stats.joints >= 10, "{stats}");
}

#[test]
fn baked_feet_on_ground_from_a_later_start() {
    let stats = round_trip("feet-on-ground.rhai", 0.5, 1.5);
    eprintln!("feet-on-ground: {stats}");
}

#[test]
fn bad_bake_options_are_errors() {
    let (_, mut c) = demo_character("head-look-at.rhai");
    for options in [
        BakeOptions {
            fps: 0.0,
            ..BakeOptions::default()
        },
        BakeOptions {
            start: 2.0,
            end: 1.0,
            ..BakeOptions::default()
        },
        BakeOptions {
            end: f32::NAN,
            ..BakeOptions::default()
        },
        BakeOptions {
            angle_tolerance: -1.0,
            ..BakeOptions::default()
        },
    ] {
        assert!(bake(&mut c, &options).is_err(), "{options:?}");
    }
}

#[test]
fn linear_motion_bakes_to_its_end_keys() {
    let mut c =
        common::character(r#"fn setup() { play("Lift", 1.0, #{ looping: false }); }"#).unwrap();
    let options = BakeOptions {
        end: 2.0,
        ..BakeOptions::default()
    };
    let (clip, stats) = bake(&mut c, &options).unwrap();
    assert_eq!(clip.translations.len(), 1);
    assert!(clip.rotations.is_empty() && clip.scales.is_empty());
    let track = &clip.translations[0];
    assert_eq!(track.times.len(), 2);
    assert!((track.times[1] - 2.0).abs() < 1e-6);
    assert!((track.values[1] - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6);
    assert_eq!(
        (stats.frames, stats.keys_before, stats.keys_after),
        (61, 61, 2)
    );
    assert_eq!(stats.joints, 1);
}
