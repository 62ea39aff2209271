//! Shared helpers of the GPU tests: the device (failing loudly without one), the shared
//! models, and a deterministic non-rest pose.
#![allow(dead_code)]

use glam::{Mat4, Quat, Vec3};
use puppetry_gltf::Asset;
use puppetry_render::{AdapterChoice, Gpu};
use puppetry_rig::{Transform, local_to_model};
use std::path::PathBuf;

/// The device. Panics (fails the test) when there is none: GPU tests never skip.
pub fn gpu() -> Gpu {
    Gpu::new(&AdapterChoice::Auto).unwrap_or_else(|e| panic!("{e}"))
}

/// `../shared/models` beside the checkout.
pub fn models_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/models"))
}

/// Every model file of the shared set, sorted.
pub fn model_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in std::fs::read_dir(models_dir()).expect("../shared/models exists") {
        let dir = dir.expect("dir entry").path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).expect("model dir") {
            let f = f.expect("file entry").path();
            if matches!(f.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")) {
                out.push(f);
            }
        }
    }
    out.sort();
    out
}

/// Imports a shared model by file path relative to `../shared/models`.
pub fn load(rel: &str) -> Asset {
    let path = models_dir().join(rel);
    puppetry_gltf::import(&path, &Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The rest pose with every joint turned by a joint-dependent rotation (up to 0.4 rad),
/// as world matrices.
pub fn bent_pose(asset: &Asset, amount: f32) -> Vec<Mat4> {
    let sk = &asset.skeleton;
    let local: Vec<Transform> = sk
        .rest_pose()
        .iter()
        .enumerate()
        .map(|(j, t)| {
            let axis = Vec3::new((j as f32 * 1.7).sin(), 1.0, (j as f32 * 0.9).cos()).normalize();
            let mut t = *t;
            t.rotation = (Quat::from_axis_angle(axis, amount * (0.2 + 0.2 * (j as f32 * 0.37).sin().abs()))
                * t.rotation)
                .normalize();
            t
        })
        .collect();
    let mut world = vec![Mat4::IDENTITY; sk.len()];
    local_to_model(sk, &local, &mut world);
    world
}

/// World matrices of the rest pose.
pub fn rest_pose(asset: &Asset) -> Vec<Mat4> {
    let mut world = vec![Mat4::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut world);
    world
}
