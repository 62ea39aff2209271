//! `ImportOptions::keep_raw`: what import refuses or repairs is kept as the file has it, in
//! `Asset::raw`, and the default import is unchanged.

mod common;

use common::{Doc, base, poke, to_gltf};
use glam::Quat;
use puppetry_gltf::{ImportOptions, RawPrimitive, import_slice};
use std::path::Path;

fn import(doc: &Doc, keep_raw: bool) -> Result<puppetry_gltf::Asset, puppetry_gltf::ImportError> {
    let options = ImportOptions {
        keep_raw,
        ..ImportOptions::default()
    };
    import_slice(&to_gltf(doc), None, Path::new("keep_raw.gltf"), &options)
}

#[test]
fn a_clean_file_keeps_its_accessors_and_channels_only_when_asked() {
    let d = base();
    assert!(import(&d, false).expect("imports").raw.is_none());
    let raw = import(&d, true).expect("imports").raw.expect("raw kept");
    assert_eq!(
        raw.primitives,
        vec![vec![RawPrimitive {
            joints: vec![1],
            weights: vec![2]
        }]]
    );
    assert_eq!(raw.inverse_bind_accessors, vec![Some(5)]);
    assert_eq!(raw.channels.len(), 1);
    let ch = &raw.channels[0];
    assert_eq!((ch.animation, ch.channel, ch.node), (0, 0, 1));
    assert_eq!((ch.path.as_str(), ch.input, ch.output), ("rotation", 6, 7));
    assert_eq!(ch.times, vec![0.0, 1.0]);
    assert!(ch.imported);
}

#[test]
fn rotation_keys_are_kept_before_normalisation() {
    let mut d = base();
    poke(&mut d, 7, 3, 2.0); // key 0: (0, 0, 0, 2)
    let asset = import(&d, true).expect("imports");
    let raw = asset.raw.expect("raw");
    assert_eq!(
        raw.channels[0].rotations[0],
        Quat::from_xyzw(0.0, 0.0, 0.0, 2.0)
    );
    // The clip has the repaired key.
    assert_eq!(asset.clips[0].rotations[0].values[0], Quat::IDENTITY);
}

#[test]
fn what_import_refuses_is_kept_with_keep_raw_only() {
    // Key times 0, 0: not increasing.
    let mut times = base();
    poke(&mut times, 6, 1, 0.0);
    assert!(import(&times, false).is_err());
    let asset = import(&times, true).expect("kept");
    let raw = asset.raw.expect("raw");
    assert_eq!(raw.channels[0].times, vec![0.0, 0.0]);
    assert!(!raw.channels[0].imported);
    assert!(asset.clips[0].rotations.is_empty(), "not a clip track");

    // A zero rotation key.
    let mut zero = base();
    poke(&mut zero, 7, 3, 0.0);
    assert!(import(&zero, false).is_err());
    let raw = import(&zero, true).expect("kept").raw.expect("raw");
    assert!(!raw.channels[0].imported);

    // A weight on joint 5 of a two-joint skin (JOINTS_0 is view 1, u16).
    let mut outside = base();
    let at = common::view_offset(&outside, 1) + 2; // vertex 0, slot 1 (weight 0.5)
    outside.bin[at..at + 2].copy_from_slice(&5u16.to_le_bytes());
    assert!(import(&outside, false).is_err());
    let asset = import(&outside, true).expect("kept");
    let inf = asset.meshes[0].primitives[0]
        .influences
        .as_ref()
        .expect("influences");
    assert_eq!(inf.joints[1], 5);
}
