//! Renderer benchmarks on the real adapter (lavapipe here): CesiumMan at 256² and 1024²,
//! render + readback per frame (frames/s = 1 / time), without an environment
//! (`render_cesiumman`) and as `puppetry render` draws it by default, lit by the studio
//! environment (`render_cesiumman_default`, the environment filtered once before the
//! timing); the machine's ceiling in the same run (`bare_pipeline`: a 20,000-triangle
//! sphere, one Lambert pass with depth into the same offscreen target and the same
//! readback, no skinning, no shadow, no floor, no textures), so the report can give the
//! default render as a fraction of it; GPU skinning (dispatch + readback of every skinned
//! vertex) vs the CPU reference skinning of the same vertices.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Mat4;
use puppetry_render::{
    Aabb, AdapterChoice, Camera, CameraPreset, EquirectImage, FrameSettings, Gpu, OffscreenTarget,
    Pose, Projection, Renderer, RendererOptions, RgbaImage, pose_bounds,
};
use puppetry_rig::local_to_model;
use puppetry_rig::skinning::{joint_matrices, skin};
use std::hint::black_box;
use wgpu::util::DeviceExt;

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

    bare_pipeline(c, &gpu, bounds);
    bare_cesiumman(c, &gpu, &asset);
    // Each frame at 256² and 1024², render + readback: first without an environment, then
    // as `puppetry render` draws it by default — the studio environment (filtered once,
    // here, not per frame), floor, shadowed key light, ACES.
    for (name, environment) in [
        ("render_cesiumman", None),
        ("render_cesiumman_default", Some(EquirectImage::studio())),
    ] {
        renderer.set_environment(environment.as_ref());
        let mut group = c.benchmark_group(name);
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
    }
    renderer.set_environment(None);

    // Where the time goes at 256² (no environment): without the floor, without the shadow
    // map, without either, then unskinned, then an empty frame.
    let mut group = c.benchmark_group("render_cesiumman_parts");
    let target = OffscreenTarget::new(&gpu.device, 256, 256).unwrap();
    let camera = Camera::framing(
        bounds,
        CameraPreset::ThreeQuarter,
        Projection::default(),
        1.0,
    );
    let mut image = RgbaImage::default();
    for (name, floor, shadows) in [
        ("no_floor", false, true),
        ("no_shadow", true, false),
        ("bare_model", false, false),
    ] {
        let settings = FrameSettings {
            floor,
            shadows,
            ..FrameSettings::new(camera, bounds)
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer
                    .render_into(&mut model, &pose, &settings, &target, &mut image)
                    .unwrap();
                black_box(&image);
            });
        });
    }
    // The same without skinning (the mesh drawn rigidly at its bind pose): the compute
    // dispatch's share.
    let mut rigid = asset.clone();
    for i in &mut rigid.instances {
        i.skin = None;
    }
    let mut rigid_model = renderer.upload(&rigid).unwrap();
    let settings = FrameSettings {
        floor: false,
        shadows: false,
        ..FrameSettings::new(camera, bounds)
    };
    // Nothing to draw: the frame's fixed cost (uploads, passes, clears, readback).
    let mut empty = rigid.clone();
    empty.instances.clear();
    let mut empty_model = renderer.upload(&empty).unwrap();
    group.bench_function("empty_frame", |b| {
        b.iter(|| {
            renderer
                .render_into(&mut empty_model, &pose, &settings, &target, &mut image)
                .unwrap();
            black_box(&image);
        });
    });
    group.bench_function("bare_model_unskinned", |b| {
        b.iter(|| {
            renderer
                .render_into(&mut rigid_model, &pose, &settings, &target, &mut image)
                .unwrap();
            black_box(&image);
        });
    });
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

/// The ceiling: a UV sphere of 100 × 100 quads (20,000 triangles) at the centre of
/// `bounds`, framed by the same camera as CesiumMan, drawn by one Lambert pass (position
/// and normal per vertex, one directional light, depth test) into the same offscreen target
/// and read back the same way, at 256² and 1024².
fn bare_pipeline(c: &mut Criterion, gpu: &Gpu, bounds: Aabb) {
    let (vertices, indices) = sphere(bounds);
    bare_pass(c, gpu, bounds, "bare_pipeline", &vertices, &indices);
}

/// CesiumMan's own triangles (bind pose, as stored, 4,672 of them) through the same bare
/// pass: the ceiling for exactly the geometry the renderer draws.
fn bare_cesiumman(c: &mut Criterion, gpu: &Gpu, asset: &puppetry_gltf::Asset) {
    let mut vertices: Vec<[f32; 6]> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut bounds = Aabb::EMPTY;
    for p in asset.meshes.iter().flat_map(|m| &m.primitives) {
        let base = vertices.len() as u32;
        for (i, v) in p.positions.iter().enumerate() {
            let n = p.normals.as_ref().map_or(glam::Vec3::Y, |n| n[i]);
            vertices.push([v.x, v.y, v.z, n.x, n.y, n.z]);
            bounds.add_point(*v);
        }
        match &p.indices {
            Some(ix) => indices.extend(ix.iter().map(|i| base + i)),
            None => indices.extend(base..vertices.len() as u32),
        }
    }
    bare_pass(
        c,
        gpu,
        bounds,
        "bare_pipeline_cesiumman_mesh",
        &vertices,
        &indices,
    );
}

/// A UV sphere of 100 × 100 quads at the centre of `bounds`.
fn sphere(bounds: Aabb) -> (Vec<[f32; 6]>, Vec<u32>) {
    const N: u32 = 100;
    let centre = (bounds.min + bounds.max) * 0.5;
    let radius = (bounds.max - bounds.min).length() * 0.3;
    let mut vertices: Vec<[f32; 6]> = Vec::new();
    for r in 0..=N {
        let theta = std::f32::consts::PI * r as f32 / N as f32;
        for s in 0..=N {
            let phi = std::f32::consts::TAU * s as f32 / N as f32;
            let n = glam::Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let p = centre + n * radius;
            vertices.push([p.x, p.y, p.z, n.x, n.y, n.z]);
        }
    }
    let mut indices: Vec<u32> = Vec::new();
    for r in 0..N {
        for s in 0..N {
            let a = r * (N + 1) + s;
            let b = a + N + 1;
            indices.extend([a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    (vertices, indices)
}

/// One Lambert pass with depth over `vertices` (position, normal) and `indices`, framed on
/// `bounds`, into an offscreen target and read back, at 256² and 1024².
fn bare_pass(
    c: &mut Criterion,
    gpu: &Gpu,
    bounds: Aabb,
    name: &str,
    vertices: &[[f32; 6]],
    indices: &[u32],
) {
    let device = &gpu.device;
    let vbuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("bare vertices"),
        contents: bytemuck::cast_slice(vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let ibuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("bare indices"),
        contents: bytemuck::cast_slice(indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bare lambert"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var<uniform> view_proj: mat4x4<f32>;
             struct V { @builtin(position) clip: vec4<f32>, @location(0) n: vec3<f32> }
             @vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> V {
                 return V(view_proj * vec4<f32>(p, 1.0), n);
             }
             @fragment fn fs(v: V) -> @location(0) vec4<f32> {
                 let l = normalize(vec3<f32>(0.4, 0.8, 0.5));
                 return vec4<f32>(vec3<f32>(0.8) * max(dot(normalize(v.n), l), 0.0) + 0.1, 1.0);
             }"
            .into(),
        ),
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("bare"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("bare"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("bare"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            })],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &shader,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(puppetry_render::OFFSCREEN_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let mut group = c.benchmark_group(name);
    for size in [256u32, 1024] {
        let target = OffscreenTarget::new(device, size, size).unwrap();
        let camera = Camera::framing(
            bounds,
            CameraPreset::ThreeQuarter,
            Projection::default(),
            1.0,
        );
        let view_proj = camera.view_proj(1.0, bounds);
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bare view_proj"),
            contents: bytemuck::bytes_of(&view_proj.to_cols_array()),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bare"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let depth = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("bare depth"),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Depth32Float,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let mut image = RgbaImage::default();
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("{size}x{size}"), |b| {
            b.iter(|| {
                let mut encoder = device.create_command_encoder(&Default::default());
                {
                    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some("bare"),
                        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                            view: &target.view,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations {
                                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                                store: wgpu::StoreOp::Store,
                            },
                        })],
                        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                            view: &depth,
                            depth_ops: Some(wgpu::Operations {
                                load: wgpu::LoadOp::Clear(1.0),
                                store: wgpu::StoreOp::Discard,
                            }),
                            stencil_ops: None,
                        }),
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                    pass.set_pipeline(&pipeline);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.set_vertex_buffer(0, vbuf.slice(..));
                    pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..indices.len() as u32, 0, 0..1);
                }
                target.encode_readback(&mut encoder);
                gpu.queue.submit([encoder.finish()]);
                target.read_into(device, &mut image).unwrap();
                black_box(&image);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
