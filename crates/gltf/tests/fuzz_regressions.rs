//! Inputs the `import` fuzz target (fuzz/fuzz_targets/import.rs) found, rebuilt by hand as
//! the smallest model that shows each problem.

mod common;

use common::{base, to_glb, view_offset};
use glam::Quat;
use puppetry_gltf::{ImportOptions, export_glb, import_slice};
use serde_json::json;
use std::path::Path;

fn import(bytes: &[u8]) -> puppetry_gltf::Asset {
    import_slice(
        bytes,
        None,
        Path::new("regression.glb"),
        &ImportOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Crash 03b35d48 (from a Fox.glb seed): a rotation key whose components square past
/// f32::MAX had an infinite f32 length, so `q / len` stored a zero quaternion; the
/// exported GLB then failed to import ("rotation key 30 is a zero quaternion").
/// Normalizing in f64 gives the unit quaternion for huge and for tiny keys.
#[test]
fn huge_and_tiny_rotation_keys_normalize() {
    let mut d = base();
    let at = view_offset(&d, 7);
    for (i, v) in [0.0f32, 0.0, 1e30, 1e30, 1e-25, 0.0, 0.0, 1e-25]
        .iter()
        .enumerate()
    {
        d.bin[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
    }
    d.json["nodes"][1]["rotation"] = json!([0.0, 3e38, 0.0, 3e38]);
    let a = import(&to_glb(&d));
    let keys = &a.clips[0].rotations[0].values;
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!(
        keys[0].abs_diff_eq(Quat::from_xyzw(0.0, 0.0, h, h), 1e-6),
        "{}",
        keys[0]
    );
    assert!(
        keys[1].abs_diff_eq(Quat::from_xyzw(h, 0.0, 0.0, h), 1e-6),
        "{}",
        keys[1]
    );
    let rest = a.skeleton.rest_pose()[1].rotation;
    assert!(
        rest.abs_diff_eq(Quat::from_xyzw(0.0, h, 0.0, h), 1e-6),
        "{rest}"
    );
    // What was imported exports and imports again.
    let again = import(&export_glb(&a, &a.clips).expect("export"));
    assert_eq!(again.clips[0].rotations[0].values.len(), 2);
}
