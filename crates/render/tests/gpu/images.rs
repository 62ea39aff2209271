//! Image tests on the real adapter (lavapipe in CI): shared models at fixed clip times,
//! overlays, alpha modes, texture transform, negative scale, MSAA, transparency; and
//! determinism. Goldens live in `tests/golden/` at the workspace root (`render-*.png`);
//! set `PUPPETRY_UPDATE_GOLDENS=1` to (re)write them. Comparison: a pixel differs when a
//! channel is off by more than 8/255; at most 0.5 % of pixels may differ.
//!
//! Goldens come from lavapipe at its default vector width. `LP_NATIVE_VECTOR_WIDTH=128`
//! would make them independent of the machine's SIMD width, but on Mesa 22.3.6 (this
//! machine's) it corrupts the heap in most runs, so it is not forced here; the tolerance
//! absorbs small rasterisation differences.

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use puppetry_gltf::{AlphaMode, Asset, Material, Mesh, MeshInstance, Primitive, Topology};
use puppetry_render::{
    Aabb, Background, Camera, CameraPreset, FrameSettings, Gpu, OffscreenTarget, Overlay, Pose,
    Projection, Renderer, RendererOptions, RgbaImage, pose_bounds, read_png, write_png,
};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};
use std::path::PathBuf;

const SIZE: u32 = 128;

fn golden_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/golden"))
}

/// Compares with the golden (or writes it when updating); panics with the numbers.
pub fn check_golden(name: &str, image: &RgbaImage, gpu: &Gpu) {
    let path = golden_dir().join(format!("render-{name}.png"));
    if std::env::var_os("PUPPETRY_UPDATE_GOLDENS").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        write_png(&path, image, &gpu.info, &[("puppetry:test", name)]).unwrap();
        return;
    }
    let golden = read_png(&path)
        .unwrap_or_else(|e| panic!("{e}; run with PUPPETRY_UPDATE_GOLDENS=1 to create the golden"))
        .image;
    assert_eq!(
        (golden.width, golden.height),
        (image.width, image.height),
        "{name}: size"
    );
    let differing = golden
        .rgba8
        .chunks_exact(4)
        .zip(image.rgba8.chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count();
    let total = (image.width * image.height) as usize;
    if differing * 200 > total {
        let actual = std::env::temp_dir().join(format!("render-{name}.actual.png"));
        let _ = write_png(&actual, image, &gpu.info, &[]);
        panic!(
            "{name}: {differing} of {total} pixels differ from {} (actual written to {})",
            path.display(),
            actual.display()
        );
    }
}

fn render_model(
    renderer: &mut Renderer,
    gpu: &Gpu,
    asset: &Asset,
    world: &[Mat4],
    weights: &[Vec<f32>],
    configure: impl FnOnce(&mut FrameSettings<'_>),
) -> RgbaImage {
    let mut model = renderer.upload(asset).unwrap();
    let bounds = pose_bounds(asset, world, weights);
    let camera = Camera::framing(
        bounds,
        CameraPreset::ThreeQuarter,
        Projection::default(),
        1.0,
    );
    let mut settings = FrameSettings::new(camera, bounds);
    configure(&mut settings);
    let target = OffscreenTarget::new(&gpu.device, SIZE, SIZE).unwrap();
    renderer
        .render(
            &mut model,
            &Pose {
                joint_world: world,
                morph_weights: weights,
            },
            &settings,
            &target,
        )
        .unwrap()
}

fn shared_case(
    gpu: &Gpu,
    name: &str,
    file: &str,
    clip: usize,
    time: f32,
    configure: impl FnOnce(&mut FrameSettings<'_>),
) {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let asset = crate::common::load(file);
    let (world, weights) = crate::common::clip_pose(&asset, clip, time);
    let image = render_model(&mut renderer, gpu, &asset, &world, &weights, configure);
    check_golden(name, &image, gpu);
}

pub fn cesium_man_walking(gpu: &Gpu) {
    shared_case(
        gpu,
        "cesiumman-t0.5",
        "CesiumMan/CesiumMan.glb",
        0,
        0.5,
        |_| {},
    );
}

pub fn cesium_man_overlay(gpu: &Gpu) {
    shared_case(
        gpu,
        "cesiumman-overlay",
        "CesiumMan/CesiumMan.glb",
        0,
        0.5,
        |s| {
            s.overlay = Overlay {
                layers: "skeleton,joints,axes,bounds".parse().unwrap(),
                ..Default::default()
            };
            s.camera = Camera::framing(s.bounds, CameraPreset::Front, Projection::default(), 1.0);
        },
    );
}

pub fn fox_survey(gpu: &Gpu) {
    shared_case(gpu, "fox-t1", "Fox/Fox.glb", 0, 1.0, |_| {});
}

pub fn brain_stem_left_ortho(gpu: &Gpu) {
    shared_case(
        gpu,
        "brainstem-left-ortho",
        "BrainStem/BrainStem.glb",
        0,
        1.0,
        |s| {
            s.camera = Camera::framing(
                s.bounds,
                CameraPreset::Left,
                Projection::Orthographic { height: 1.0 },
                1.0,
            );
        },
    );
}

pub fn damaged_helmet_textures(gpu: &Gpu) {
    shared_case(
        gpu,
        "damagedhelmet",
        "DamagedHelmet/DamagedHelmet.glb",
        0,
        0.0,
        |s| {
            s.camera = Camera::framing(s.bounds, CameraPreset::Front, Projection::default(), 1.0);
            s.floor = false;
        },
    );
}

pub fn morph_cube(gpu: &Gpu) {
    shared_case(
        gpu,
        "animatedmorphcube-t1",
        "AnimatedMorphCube/AnimatedMorphCube.glb",
        0,
        1.0,
        |_| {},
    );
}

pub fn negative_scale(gpu: &Gpu) {
    shared_case(
        gpu,
        "negativescale",
        "NegativeScaleTest/NegativeScaleTest.glb",
        0,
        0.0,
        |s| {
            s.camera = Camera::framing(s.bounds, CameraPreset::Front, Projection::default(), 1.0);
        },
    );
}

pub fn texture_transform(gpu: &Gpu) {
    shared_case(
        gpu,
        "texturetransform",
        "TextureTransformTest/TextureTransformTest.gltf",
        0,
        0.0,
        |s| {
            s.camera = Camera::framing(s.bounds, CameraPreset::Front, Projection::default(), 1.0);
            s.floor = false;
        },
    );
}

pub fn transparent_background_without_floor(gpu: &Gpu) {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let asset = crate::common::load("CesiumMan/CesiumMan.glb");
    let world = crate::common::rest_pose(&asset);
    let image = render_model(&mut renderer, gpu, &asset, &world, &[], |s| {
        s.background = Background::Transparent;
        s.floor = false;
    });
    // Corners show nothing: alpha 0. The middle is the opaque body.
    for (x, y) in [(0, 0), (SIZE - 1, 0), (0, SIZE - 1), (SIZE - 1, SIZE - 1)] {
        assert_eq!(image.pixel(x, y)[3], 0, "corner {x},{y}");
    }
    let opaque = image.rgba8.chunks_exact(4).filter(|p| p[3] == 255).count();
    assert!(opaque > 500, "only {opaque} opaque pixels");
    check_golden("cesiumman-transparent", &image, gpu);
}

pub fn msaa_4x_smooths_edges(gpu: &Gpu) {
    let asset = crate::common::load("CesiumMan/CesiumMan.glb");
    let world = crate::common::rest_pose(&asset);
    let mut r1 = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let mut r4 = Renderer::new(
        gpu,
        &RendererOptions {
            sample_count: 4,
            ..Default::default()
        },
    )
    .unwrap();
    let settings = |s: &mut FrameSettings<'_>| {
        s.background = Background::Transparent;
        s.floor = false;
    };
    let one = render_model(&mut r1, gpu, &asset, &world, &[], settings);
    let four = render_model(&mut r4, gpu, &asset, &world, &[], settings);
    // Partial coverage (0 < alpha < 255) exists only with MSAA.
    let partial = |img: &RgbaImage| {
        img.rgba8
            .chunks_exact(4)
            .filter(|p| p[3] > 0 && p[3] < 255)
            .count()
    };
    assert_eq!(partial(&one), 0);
    assert!(
        partial(&four) > 50,
        "{} partially covered pixels",
        partial(&four)
    );
    check_golden("cesiumman-msaa4", &four, gpu);
}

pub fn same_render_twice_is_byte_identical(gpu: &Gpu) {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let asset = crate::common::load("CesiumMan/CesiumMan.glb");
    let (world, weights) = crate::common::clip_pose(&asset, 0, 0.7);
    let a = render_model(&mut renderer, gpu, &asset, &world, &weights, |s| {
        s.overlay.layers = "skeleton,joints".parse().unwrap();
    });
    let b = render_model(&mut renderer, gpu, &asset, &world, &weights, |s| {
        s.overlay.layers = "skeleton,joints".parse().unwrap();
    });
    assert!(a == b, "two renders of the same frame differ");
    let mut pa = Vec::new();
    let mut pb = Vec::new();
    puppetry_render::encode_png(&mut pa, &a, &gpu.info, &[]).unwrap();
    puppetry_render::encode_png(&mut pb, &b, &gpu.info, &[]).unwrap();
    assert_eq!(pa, pb);
}

/// The shadow map follows the target (`auto_shadow_map_size`): one renderer drawing a
/// small, a wide and the small frame again gives what fresh renderers give, so the map it
/// replaces is rebound; a fixed size is honoured, and shadows at 512² and 1024² differ
/// only in their edges.
pub fn shadow_map_follows_the_target(gpu: &Gpu) {
    let asset = crate::common::load("CesiumMan/CesiumMan.glb");
    let (world, weights) = crate::common::clip_pose(&asset, 0, 0.7);
    let bounds = pose_bounds(&asset, &world, &weights);
    let pose = Pose {
        joint_world: &world,
        morph_weights: &weights,
    };
    let frame = |renderer: &mut Renderer, (w, h): (u32, u32)| {
        let mut model = renderer.upload(&asset).unwrap();
        let camera = Camera::framing(
            bounds,
            CameraPreset::ThreeQuarter,
            Projection::default(),
            w as f32 / h as f32,
        );
        let target = OffscreenTarget::new(&gpu.device, w, h).unwrap();
        renderer
            .render(
                &mut model,
                &pose,
                &FrameSettings::new(camera, bounds),
                &target,
            )
            .unwrap()
    };
    let fresh =
        |options: &RendererOptions, size| frame(&mut Renderer::new(gpu, options).unwrap(), size);
    let (small, wide) = ((SIZE, SIZE), (400, 100));
    assert_eq!(puppetry_render::auto_shadow_map_size(SIZE, SIZE), 512);
    assert_eq!(puppetry_render::auto_shadow_map_size(400, 100), 1024);
    let auto = RendererOptions::default();
    let mut one = Renderer::new(gpu, &auto).unwrap();
    let first = frame(&mut one, small);
    let second = frame(&mut one, wide);
    let third = frame(&mut one, small);
    assert!(first == third, "the small frame changed after a wide one");
    assert!(
        second == fresh(&auto, wide),
        "the wide frame differs from a fresh renderer's"
    );
    let fixed = fresh(
        &RendererOptions {
            shadow_map_size: Some(1024),
            ..RendererOptions::default()
        },
        small,
    );
    let differing = first
        .rgba8
        .chunks_exact(4)
        .zip(fixed.rgba8.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    let total = (SIZE * SIZE) as usize;
    assert!(
        differing > 0 && differing * 20 < total,
        "512² and 1024² shadow maps: {differing} of {total} pixels differ"
    );
}

// ---- built-in scenes with known pixels ----------------------------------------------

fn quad(
    min: Vec2,
    max: Vec2,
    z: f32,
    facing_camera: bool,
    alpha: [f32; 2],
    material: usize,
) -> Primitive {
    let positions = vec![
        Vec3::new(min.x, min.y, z),
        Vec3::new(max.x, min.y, z),
        Vec3::new(max.x, max.y, z),
        Vec3::new(min.x, max.y, z),
    ];
    let n = if facing_camera { Vec3::Z } else { Vec3::NEG_Z };
    let indices = if facing_camera {
        vec![0, 1, 2, 0, 2, 3]
    } else {
        vec![0, 2, 1, 0, 3, 2]
    };
    Primitive {
        topology: Topology::Triangles,
        positions,
        normals: Some(vec![n; 4]),
        tangents: None,
        uvs: [None, None],
        colors: Some(vec![
            Vec4::new(1.0, 1.0, 1.0, alpha[0]),
            Vec4::new(1.0, 1.0, 1.0, alpha[1]),
            Vec4::new(1.0, 1.0, 1.0, alpha[1]),
            Vec4::new(1.0, 1.0, 1.0, alpha[0]),
        ]),
        influences: None,
        indices: Some(indices),
        material: Some(material),
        targets: vec![],
    }
}

fn material(color: Vec4, alpha_mode: AlphaMode, double_sided: bool) -> Material {
    Material {
        base_color: color,
        metallic: 0.0,
        roughness: 0.6,
        alpha_mode,
        double_sided,
        ..Default::default()
    }
}

/// One node (optionally scaled) drawing `primitives`.
fn scene(primitives: Vec<Primitive>, materials: Vec<Material>, node: Transform) -> Asset {
    let (skeleton, _) = Skeleton::build(&RawSkeleton {
        joints: vec![RawJoint {
            name: "root".into(),
            parent: None,
            rest: node,
        }],
    })
    .unwrap();
    Asset {
        skeleton,
        node_of_joint: vec![0],
        joint_of_node: vec![Some(JointIndex(0))],
        node_names: vec!["root".into()],
        meshes: vec![Mesh {
            name: "quads".into(),
            primitives,
            weights: vec![],
            target_names: vec![],
        }],
        instances: vec![MeshInstance {
            joint: JointIndex(0),
            mesh: 0,
            skin: None,
            weights: None,
        }],
        materials,
        ..Default::default()
    }
}

/// Front orthographic camera over [-2, 2]², black background, no floor or shadows.
fn flat_render(gpu: &Gpu, asset: &Asset) -> RgbaImage {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let world = crate::common::rest_pose(asset);
    let bounds = Aabb {
        min: Vec3::new(-2.0, -2.0, -0.5),
        max: Vec3::new(2.0, 2.0, 0.5),
    };
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 4.0 },
    };
    let mut settings = FrameSettings::new(camera, bounds);
    settings.background = Background::Color([0.0, 0.0, 0.0, 1.0]);
    settings.floor = false;
    settings.shadows = false;
    let mut model = renderer.upload(asset).unwrap();
    let target = OffscreenTarget::new(&gpu.device, SIZE, SIZE).unwrap();
    renderer
        .render(
            &mut model,
            &Pose {
                joint_world: &world,
                morph_weights: &[],
            },
            &settings,
            &target,
        )
        .unwrap()
}

/// Pixel of world point (x, y) for [`flat_render`].
fn px(img: &RgbaImage, x: f32, y: f32) -> [u8; 4] {
    let s = SIZE as f32;
    img.pixel(((x / 4.0 + 0.5) * s) as u32, ((0.5 - y / 4.0) * s) as u32)
}

pub fn alpha_modes_and_double_sided(gpu: &Gpu) {
    let v = Vec2::new;
    let asset = scene(
        vec![
            // opaque red, top left
            quad(v(-1.8, 0.2), v(-0.2, 1.8), 0.0, true, [1.0, 1.0], 0),
            // blended blue at 50 %, in front, straddling the red quad and the background
            quad(v(-1.0, 0.6), v(0.6, 1.4), 0.1, true, [1.0, 1.0], 1),
            // masked green, top right: vertex alpha 0 on the left edge, 1 on the right
            quad(v(0.2, 0.2), v(1.8, 1.8), 0.0, true, [0.0, 1.0], 2),
            // single-sided yellow facing away, bottom left: culled
            quad(v(-1.8, -1.8), v(-0.2, -0.2), 0.0, false, [1.0, 1.0], 3),
            // double-sided white facing away, bottom right: drawn
            quad(v(0.2, -1.8), v(1.8, -0.2), 0.0, false, [1.0, 1.0], 4),
        ],
        vec![
            material(Vec4::new(1.0, 0.0, 0.0, 1.0), AlphaMode::Opaque, false),
            material(Vec4::new(0.0, 0.0, 1.0, 0.5), AlphaMode::Blend, false),
            material(Vec4::new(0.0, 1.0, 0.0, 1.0), AlphaMode::Mask(0.5), false),
            material(Vec4::new(1.0, 1.0, 0.0, 1.0), AlphaMode::Opaque, false),
            material(Vec4::new(1.0, 1.0, 1.0, 1.0), AlphaMode::Opaque, true),
        ],
        Transform::IDENTITY,
    );
    let img = flat_render(gpu, &asset);
    let red = px(&img, -1.5, 0.4);
    assert!(
        red[0] > 150 && red[0] > 2 * red[1] && red[0] > 2 * red[2],
        "opaque red {red:?}"
    );
    let over_red = px(&img, -0.5, 1.0);
    assert!(
        over_red[0] > 60 && over_red[2] > 60,
        "blue over red {over_red:?}"
    );
    let over_bg = px(&img, 0.4, 1.0);
    assert!(
        over_bg[2] > 80 && over_bg[2] > 2 * over_bg[0] && over_bg[2] < 230,
        "blue over black {over_bg:?}"
    );
    assert_eq!(
        px(&img, 0.6, 0.4),
        [0, 0, 0, 255],
        "masked-out half shows the background"
    );
    let green = px(&img, 1.5, 0.4);
    assert!(
        green[1] > 150 && green[1] > 2 * green[0] && green[1] > 2 * green[2],
        "masked-in half {green:?}"
    );
    assert_eq!(
        px(&img, -1.0, -1.0),
        [0, 0, 0, 255],
        "single-sided back face is culled"
    );
    let white = px(&img, 1.0, -1.0);
    assert!(
        white[0] > 60 && white[1] > 60 && white[2] > 60,
        "double-sided back face {white:?}"
    );
    check_golden("alpha-modes", &img, gpu);
}

pub fn mirrored_node_flips_winding(gpu: &Gpu) {
    let asset = scene(
        vec![quad(
            Vec2::new(-1.0, -1.0),
            Vec2::new(1.0, 1.0),
            0.0,
            true,
            [1.0, 1.0],
            0,
        )],
        vec![material(
            Vec4::new(1.0, 0.5, 0.0, 1.0),
            AlphaMode::Opaque,
            false,
        )],
        Transform::from_trs(Vec3::ZERO, Quat::IDENTITY, Vec3::new(-1.0, 1.0, 1.0)),
    );
    let img = flat_render(gpu, &asset);
    let c = px(&img, 0.0, 0.0);
    assert!(
        c[0] > 100 && c[1] > 30,
        "mirrored single-sided quad must stay visible, got {c:?}"
    );
}
