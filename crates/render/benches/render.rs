//! Renderer benchmarks on the real adapter (lavapipe here): CesiumMan at 256² and 1024²,
//! render + readback per frame (frames/s = 1 / time); GPU skinning (dispatch + readback of
//! every skinned vertex) vs the CPU reference skinning of the same vertices.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Mat4;
use puppetry_render::{
    AdapterChoice, Camera, CameraPreset, FrameSettings, Gpu, OffscreenTarget, Pose, Projection,
    Renderer, RendererOptions, RgbaImage, pose_bounds,
};
use puppetry_rig::local_to_model;
use puppetry_rig::skinning::{joint_matrices, skin};
use std::hint::black_box;

fn cesium_man() -> puppetry_gltf::Asset {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models/CesiumMan/CesiumMan.glb"
    );
    puppetry_gltf::import(path.as_ref(), &Default::default()).expect("CesiumMan imports")
}

fn bench(c: &mut Criterion) {
    let gpu = Gpu::new(&AdapterChoice::Auto).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("adapter: {}", gpu.info);
    let asset = cesium_man();
    let mut world = vec![Mat4::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut world);
    let bounds = pose_bounds(&asset, &world, &[]);
    let mut renderer = Renderer::new(&gpu, &RendererOptions::default()).unwrap();
    let mut model = renderer.upload(&asset).unwrap();
    let pose = Pose {
        joint_world: &world,
        morph_weights: &[],
    };

    let mut group = c.benchmark_group("render_cesiumman");
    for size in [256u32, 1024] {
        let target = OffscreenTarget::new(&gpu.device, size, size).unwrap();
        let camera = Camera::framing(
            bounds,
            CameraPreset::ThreeQuarter,
            Projection::default(),
            1.0,
        );
        let settings = FrameSettings::new(camera, bounds);
        let mut image = RgbaImage::default();
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("{size}x{size}"), |b| {
            b.iter(|| {
                renderer
                    .render_into(&mut model, &pose, &settings, &target, &mut image)
                    .unwrap();
                black_box(&image);
            });
        });
    }
    group.finish();

    let vertices: usize = asset
        .meshes
        .iter()
        .flat_map(|m| &m.primitives)
        .map(|p| p.positions.len())
        .sum();
    let mut group = c.benchmark_group("skinning_cesiumman");
    group.throughput(Throughput::Elements(vertices as u64));
    group.bench_function("gpu_dispatch_readback", |b| {
        b.iter(|| black_box(renderer.skin_to_cpu(&mut model, &pose).unwrap()));
    });
    let inst = asset
        .instances
        .iter()
        .find(|i| i.skin.is_some())
        .expect("skinned instance");
    let s = &asset.skins[inst.skin.unwrap()];
    let mut mats = vec![Mat4::IDENTITY; s.joints.len()];
    let prims = &asset.meshes[inst.mesh].primitives;
    let mut out_p: Vec<Vec<glam::Vec3>> = prims
        .iter()
        .map(|p| vec![glam::Vec3::ZERO; p.positions.len()])
        .collect();
    let mut out_n = out_p.clone();
    group.bench_function("cpu_reference", |b| {
        b.iter(|| {
            joint_matrices(&world, &s.joints, &s.inverse_bind, &mut mats);
            for ((p, op), on) in prims.iter().zip(&mut out_p).zip(&mut out_n) {
                let inf = p.influences.as_ref().unwrap();
                skin(
                    &mats,
                    inf,
                    &p.positions,
                    p.normals.as_deref(),
                    None,
                    op,
                    Some(on),
                    None,
                );
            }
            black_box(&out_p);
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
