//! Shared helpers of the GPU tests: the shared models, deterministic poses.

use glam::{Mat4, Quat, Vec3};
use puppetry_gltf::Asset;
use puppetry_rig::{Transform, local_to_model};
use std::path::PathBuf;

/// `../shared/models` beside the checkout.
pub fn models_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models"
    ))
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
            t.rotation =
                (Quat::from_axis_angle(axis, amount * (0.2 + 0.2 * (j as f32 * 0.37).sin().abs()))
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

/// World matrices and per-instance morph weights of clip `clip` at `time` seconds.
pub fn clip_pose(asset: &Asset, clip: usize, time: f32) -> (Vec<Mat4>, Vec<Vec<f32>>) {
    use puppetry_anim::{Animation, SamplingContext, SamplingJob, Wrap};
    let sk = &asset.skeleton;
    let mut local = sk.rest_pose().to_vec();
    let mut weights: Vec<Vec<f32>> = vec![Vec::new(); sk.len()];
    for inst in &asset.instances {
        let mesh = &asset.meshes[inst.mesh];
        weights[inst.joint.get()] = inst.weights.clone().unwrap_or_else(|| mesh.weights.clone());
    }
    if let Some(c) = asset.clips.get(clip) {
        let animation = Animation::new(c, sk.len()).unwrap_or_else(|e| panic!("{e}"));
        let mut context = SamplingContext::new(animation.cursor_count());
        SamplingJob {
            animation: &animation,
            context: &mut context,
            time,
            wrap: Wrap::Clamp,
            local: &mut local,
            weights: Some(&mut weights),
        }
        .run()
        .unwrap_or_else(|e| panic!("{e}"));
    }
    let mut world = vec![Mat4::IDENTITY; sk.len()];
    local_to_model(sk, &local, &mut world);
    let per_instance = asset
        .instances
        .iter()
        .map(|i| weights[i.joint.get()].clone())
        .collect();
    (world, per_instance)
}
