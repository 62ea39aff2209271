//! `KHR_lights_punctual` in the PBR pass (issue 14), on scenes built here: a white floor
//! seen straight from above (orthographic, so every pixel is a known floor point), lit by
//! one light at a time. Each light's contribution is the `lights scene` render minus the
//! `lights none` render (the ambient term alone), in linear light, and is compared with the
//! closed form: the shader's BRDF (restated below) × the extension's falloff —
//! `I / d²` (windowed by `range`), the spot's smooth cone, a directional light's lux ×
//! N·L on a tilted quad. Plus a lavapipe golden of a mixed scene.

use glam::{Quat, Vec3, Vec4};
use puppetry_gltf::{
    AlphaMode, Asset, Light, LightInstance, LightKind, Material, Mesh, MeshInstance, Primitive,
    Topology,
};
use puppetry_render::{
    Aabb, Background, Camera, FrameSettings, Gpu, LightRig, OffscreenTarget, Pose, Projection,
    Renderer, RendererOptions, RgbaImage, ToneMapping,
};
use puppetry_rig::{RawJoint, RawSkeleton, Skeleton, Transform};

const SIZE: u32 = 128;
/// Floor side seen edge to edge, metres (16 pixels a metre).
const VIEW: f32 = 8.0;
/// Exposure of the measured renders: keeps the brightest pixel below 1 with tone mapping
/// `none` (exposure × colour, clipped).
const EXPOSURE: f32 = 0.15;

/// A quad through `corners` (counter-clockwise seen from its front), normal `n`.
fn quad(corners: [Vec3; 4], n: Vec3) -> Primitive {
    Primitive {
        topology: Topology::Triangles,
        positions: corners.to_vec(),
        normals: Some(vec![n; 4]),
        tangents: None,
        uvs: [None, None],
        colors: None,
        influences: None,
        indices: Some(vec![0, 1, 2, 0, 2, 3]),
        material: Some(0),
        targets: vec![],
    }
}

/// The floor: y = 0, `half` metres each way, facing +Y.
fn floor(half: f32) -> Primitive {
    let h = half;
    quad(
        [
            Vec3::new(-h, 0.0, -h),
            Vec3::new(-h, 0.0, h),
            Vec3::new(h, 0.0, h),
            Vec3::new(h, 0.0, -h),
        ],
        Vec3::Y,
    )
}

/// White, dielectric, fully rough: diffuse 1, F0 0.04, α = 1.
fn white() -> Material {
    Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        roughness: 1.0,
        alpha_mode: AlphaMode::Opaque,
        ..Default::default()
    }
}

/// Node 0 draws `primitives`; nodes 1.. carry `lights`, each at its transform.
fn scene(
    primitives: Vec<Primitive>,
    materials: Vec<Material>,
    lights: Vec<(Light, Transform)>,
) -> Asset {
    let mut joints = vec![RawJoint {
        name: "mesh".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }];
    for (i, (_, t)) in lights.iter().enumerate() {
        joints.push(RawJoint {
            name: format!("light{i}"),
            parent: None,
            rest: *t,
        });
    }
    let n = joints.len();
    let (skeleton, raw_to_joint) = Skeleton::build(&RawSkeleton { joints }).unwrap();
    Asset {
        skeleton,
        node_of_joint: (0..n).collect(),
        joint_of_node: raw_to_joint.iter().map(|j| Some(*j)).collect(),
        node_names: (0..n).map(|i| format!("n{i}")).collect(),
        meshes: vec![Mesh {
            name: "geometry".into(),
            primitives,
            weights: vec![],
            target_names: vec![],
        }],
        instances: vec![MeshInstance {
            joint: raw_to_joint[0],
            mesh: 0,
            skin: None,
            weights: None,
        }],
        materials,
        light_instances: (0..lights.len())
            .map(|i| LightInstance {
                joint: raw_to_joint[i + 1],
                light: i,
            })
            .collect(),
        lights: lights.into_iter().map(|(l, _)| l).collect(),
        ..Default::default()
    }
}

fn light(kind: LightKind, intensity: f32, range: Option<f32>) -> Light {
    Light {
        name: String::new(),
        kind,
        color: Vec3::ONE,
        intensity,
        range,
    }
}

/// Straight down: the node's -Z turned onto -Y.
fn pointing_down(at: Vec3) -> Transform {
    Transform::from_trs(
        at,
        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        Vec3::ONE,
    )
}

/// Renders `asset` from straight above (orthographic, `VIEW` metres across, +X to the
/// right, +Z down the image), no floor pass, tone mapping none at [`EXPOSURE`].
fn top_render(gpu: &Gpu, asset: &Asset, rig: LightRig) -> RgbaImage {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let world = crate::common::rest_pose(asset);
    let bounds = Aabb {
        min: Vec3::new(-4.0, -0.5, -4.0),
        max: Vec3::new(4.0, 3.0, 4.0),
    };
    let camera = Camera {
        eye: Vec3::new(0.0, 10.0, 0.0),
        target: Vec3::ZERO,
        up: Vec3::NEG_Z,
        projection: Projection::Orthographic { height: VIEW },
    };
    let mut settings = FrameSettings::new(camera, bounds);
    settings.background = Background::Color([0.0, 0.0, 0.0, 1.0]);
    settings.floor = false;
    settings.lights = rig;
    settings.tone_mapping = ToneMapping::None;
    settings.exposure = EXPOSURE;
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

fn srgb_to_linear(byte: u8) -> f32 {
    let c = f32::from(byte) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The pixel whose centre is nearest world (x, z) on the floor, and that centre.
fn pixel_at(x: f32, z: f32) -> ((u32, u32), (f32, f32)) {
    let s = SIZE as f32;
    let px = (((x / VIEW) + 0.5) * s).floor().clamp(0.0, s - 1.0);
    let py = (((z / VIEW) + 0.5) * s).floor().clamp(0.0, s - 1.0);
    let centre = |p: f32| ((p + 0.5) / s - 0.5) * VIEW;
    ((px as u32, py as u32), (centre(px), centre(py)))
}

/// The light's contribution (red channel, linear, exposed) at pixel `p`: `lit - ambient`.
fn contribution(lit: &RgbaImage, ambient: &RgbaImage, p: (u32, u32)) -> f32 {
    srgb_to_linear(lit.pixel(p.0, p.1)[0]) - srgb_to_linear(ambient.pixel(p.0, p.1)[0])
}

/// The shader's BRDF × N·L (`brdf` in shaders/pbr.wgsl) for a grey value: GGX,
/// height-correlated Smith visibility, Schlick Fresnel, Lambert diffuse × (1 - F).
fn brdf(n: Vec3, v: Vec3, l: Vec3, diffuse: f32, f0: f32, alpha: f32) -> f32 {
    let h = (l + v).normalize();
    let n_l = n.dot(l).max(0.0);
    let n_v = n.dot(v).max(1e-4);
    let n_h = n.dot(h).max(0.0);
    let v_h = v.dot(h).max(0.0);
    let a2 = alpha * alpha;
    let dd = n_h * n_h * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f32::consts::PI * dd * dd);
    let vis = 0.5
        / (n_l * (n_v * n_v * (1.0 - a2) + a2).sqrt() + n_v * (n_l * n_l * (1.0 - a2) + a2).sqrt())
            .max(1e-6);
    let f = f0 + (1.0 - f0) * (1.0 - v_h).powi(5);
    ((1.0 - f) * diffuse / std::f32::consts::PI + f * d * vis) * n_l
}

/// The white material's BRDF × N·L seen from above.
fn white_brdf(n: Vec3, l: Vec3) -> f32 {
    brdf(n, Vec3::Y, l, 1.0, 0.04, 1.0)
}

/// Expected contribution at floor point `p` of a light at `at` of `intensity` candela:
/// BRDF × I/d² × range window × cone, exposed.
fn expected_point(p: Vec3, at: Vec3, intensity: f32, range: Option<f32>, cone: f32) -> f32 {
    let to = at - p;
    let d2 = to.length_squared();
    let window = range.map_or(1.0, |r| (1.0 - (d2 / (r * r)).powi(2)).clamp(0.0, 1.0));
    white_brdf(Vec3::Y, to.normalize()) * intensity / d2 * window * cone * EXPOSURE
}

#[track_caller]
fn assert_close(what: &str, got: f32, want: f32, rel: f32, abs: f32) {
    assert!(
        (got - want).abs() <= rel * want.abs() + abs,
        "{what}: got {got:.5}, want {want:.5} (difference {:.5}, tolerance {rel} relative + {abs})",
        got - want
    );
}

/// The ambient-only render of the floor (the same for every light of these tests).
fn ambient(gpu: &Gpu) -> RgbaImage {
    top_render(
        gpu,
        &scene(vec![floor(4.0)], vec![white()], vec![]),
        LightRig::None,
    )
}

pub fn point_light_falls_off_with_inverse_square_and_range(gpu: &Gpu) {
    let none = ambient(gpu);
    let intensity = 20.0;
    let mut below = Vec::new();
    for (height, range) in [(1.0, None), (2.0, None), (1.0, Some(1.5))] {
        let at = Vec3::new(0.0, height, 0.0);
        let asset = scene(
            vec![floor(4.0)],
            vec![white()],
            vec![(
                light(LightKind::Point, intensity, range),
                Transform::from_translation(at),
            )],
        );
        let lit = top_render(gpu, &asset, LightRig::Scene);
        // Straight below, and 1 m and 1.5 m off to the side (+X, +Z).
        for (x, z) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.5)] {
            let (p, (cx, cz)) = pixel_at(x, z);
            let got = contribution(&lit, &none, p);
            let want = expected_point(Vec3::new(cx, 0.0, cz), at, intensity, range, 1.0);
            assert_close(
                &format!("point light at {height} m (range {range:?}), floor ({cx:.3}, {cz:.3})"),
                got,
                want,
                0.04,
                0.004,
            );
            if (x, z) == (0.0, 0.0) {
                below.push(got);
            }
        }
        assert!(
            none.pixel(64, 64)[0] < lit.pixel(64, 64)[0],
            "the light adds to the ambient"
        );
    }
    // Twice as high, a quarter of the light; the range window at d/range = 2/3 keeps
    // 1 - (2/3)^4.
    assert_close(
        "1/d² between 1 m and 2 m",
        below[1] / below[0],
        0.25,
        0.04,
        0.0,
    );
    assert_close(
        "range 1.5 m window at 1 m",
        below[2] / below[0],
        1.0 - (1.0f32 / 1.5).powi(4),
        0.03,
        0.0,
    );
}

pub fn spot_cone_edge_lands_where_the_angle_says(gpu: &Gpu) {
    let none = ambient(gpu);
    let (inner, outer, height, intensity) = (0.3f32, 0.6f32, 2.0f32, 40.0f32);
    let at = Vec3::new(0.0, height, 0.0);
    let asset = scene(
        vec![floor(4.0)],
        vec![white()],
        vec![(
            light(
                LightKind::Spot {
                    inner_cone_angle: inner,
                    outer_cone_angle: outer,
                },
                intensity,
                None,
            ),
            pointing_down(at),
        )],
    );
    let lit = top_render(gpu, &asset, LightRig::Scene);
    let scale = 1.0 / (inner.cos() - outer.cos());
    let cone = |p: Vec3| {
        let cos = (p - at).normalize().dot(Vec3::NEG_Y);
        ((cos * scale - outer.cos() * scale).clamp(0.0, 1.0)).powi(2)
    };
    let edge = height * outer.tan();
    let px = VIEW / SIZE as f32;
    // Inside the inner cone, on the ramp, just inside the outer edge, just outside it,
    // far outside; along +X and along -Z.
    for r in [0.3, 1.0, edge - 4.0 * px, edge + 2.0 * px, 2.5] {
        for (dx, dz) in [(1.0, 0.0), (0.0, -1.0)] {
            let (p, (cx, cz)) = pixel_at(r * dx, r * dz);
            let floor_point = Vec3::new(cx, 0.0, cz);
            let want = expected_point(floor_point, at, intensity, None, cone(floor_point));
            assert_close(
                &format!("spot at radius {r:.3} m (edge {edge:.3} m), floor ({cx:.3}, {cz:.3})"),
                contribution(&lit, &none, p),
                want,
                0.05,
                0.004,
            );
        }
    }
    // The lit disc ends at the outer cone: the last clearly lit pixel along +X lies within
    // two pixels inside the edge.
    let last_lit = (64..SIZE)
        .filter(|&x| contribution(&lit, &none, (x, 64)) > 0.004)
        .max()
        .expect("the spot lights the floor");
    let r_last = ((last_lit as f32 + 0.5) / SIZE as f32 - 0.5) * VIEW;
    assert!(
        r_last <= edge && r_last > edge - 3.0 * px,
        "last lit pixel at {r_last:.3} m, outer cone edge at {edge:.3} m"
    );
}

pub fn directional_light_follows_n_dot_l_on_a_tilted_quad(gpu: &Gpu) {
    let tilt = 50f32.to_radians();
    // A flat quad on the left, one turned by `tilt` about +Z through (2, 0.5, 0) on the
    // right; a sun straight down.
    let flat = quad(
        [
            Vec3::new(-3.5, 0.2, -1.5),
            Vec3::new(-3.5, 0.2, 1.5),
            Vec3::new(-0.5, 0.2, 1.5),
            Vec3::new(-0.5, 0.2, -1.5),
        ],
        Vec3::Y,
    );
    let turn = Quat::from_rotation_z(tilt);
    let centre = Vec3::new(2.0, 0.5, 0.0);
    let corner = |x: f32, z: f32| centre + turn * Vec3::new(x, 0.0, z);
    let tilted = quad(
        [
            corner(-1.5, -1.5),
            corner(-1.5, 1.5),
            corner(1.5, 1.5),
            corner(1.5, -1.5),
        ],
        turn * Vec3::Y,
    );
    let lux = 3.0;
    let geometry = || vec![flat.clone(), tilted.clone()];
    let lit = top_render(
        gpu,
        &scene(
            geometry(),
            vec![white()],
            vec![(
                light(LightKind::Directional, lux, None),
                pointing_down(Vec3::Y * 5.0),
            )],
        ),
        LightRig::Scene,
    );
    let none = top_render(
        gpu,
        &scene(geometry(), vec![white()], vec![]),
        LightRig::None,
    );
    let flat_got = contribution(&lit, &none, pixel_at(-2.0, 0.0).0);
    let tilted_got = contribution(&lit, &none, pixel_at(2.0, 0.0).0);
    let flat_want = white_brdf(Vec3::Y, Vec3::Y) * lux * EXPOSURE;
    let tilted_want = white_brdf(turn * Vec3::Y, Vec3::Y) * lux * EXPOSURE;
    assert_close("sun on the flat quad", flat_got, flat_want, 0.03, 0.004);
    assert_close(
        "sun on the tilted quad",
        tilted_got,
        tilted_want,
        0.03,
        0.004,
    );
    // The Lambert part: N·L = cos 50° ≈ 0.643 (the specular lobe moves it by under 2 %).
    assert_close(
        "tilted / flat",
        tilted_got / flat_got,
        tilt.cos(),
        0.04,
        0.0,
    );
}

/// The studio rig ignores the file's lights; `none` leaves the ambient term alone, darker
/// than studio everywhere on the floor.
pub fn studio_ignores_file_lights_and_none_is_ambient_only(gpu: &Gpu) {
    let with_light = scene(
        vec![floor(4.0)],
        vec![white()],
        vec![(
            light(LightKind::Point, 20.0, None),
            Transform::from_translation(Vec3::Y),
        )],
    );
    let without = scene(vec![floor(4.0)], vec![white()], vec![]);
    let studio = top_render(gpu, &with_light, LightRig::Studio);
    assert_eq!(
        studio.rgba8,
        top_render(gpu, &without, LightRig::Studio).rgba8,
        "studio: the file's lights change nothing"
    );
    let none = top_render(gpu, &with_light, LightRig::None);
    assert_eq!(
        none.rgba8,
        ambient(gpu).rgba8,
        "none: the file's lights change nothing"
    );
    let (s, n) = (studio.pixel(64, 64), none.pixel(64, 64));
    assert!(
        s[0] > n[0] + 20,
        "studio {s:?} is brighter than ambient only {n:?}"
    );
}

/// A mixed scene in the default look (perspective, Narkowicz curve, floor pass): a warm
/// point light, a blue spot and a dim sun over the floor and a tilted quad.
pub fn scene_lights_golden(gpu: &Gpu) {
    let mut warm = light(LightKind::Point, 6.0, Some(6.0));
    warm.color = Vec3::new(1.0, 0.6, 0.3);
    let mut blue = light(
        LightKind::Spot {
            inner_cone_angle: 0.2,
            outer_cone_angle: 0.45,
        },
        30.0,
        None,
    );
    blue.color = Vec3::new(0.3, 0.5, 1.0);
    let turn = Quat::from_rotation_x(0.6);
    let centre = Vec3::new(0.0, 0.6, -0.5);
    let corner = |x: f32, z: f32| centre + turn * Vec3::new(x, 0.0, z);
    let asset = scene(
        vec![
            floor(2.5),
            quad(
                [
                    corner(-0.6, -0.4),
                    corner(-0.6, 0.4),
                    corner(0.6, 0.4),
                    corner(0.6, -0.4),
                ],
                turn * Vec3::Y,
            ),
        ],
        vec![white()],
        vec![
            (warm, Transform::from_translation(Vec3::new(-1.0, 0.8, 0.8))),
            (blue, pointing_down(Vec3::new(1.0, 2.0, 0.5))),
            (
                light(LightKind::Directional, 0.5, None),
                Transform::from_rotation(Quat::from_rotation_x(-1.0)),
            ),
        ],
    );
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let world = crate::common::rest_pose(&asset);
    let bounds = Aabb {
        min: Vec3::new(-2.5, 0.0, -2.5),
        max: Vec3::new(2.5, 1.0, 2.5),
    };
    let camera = Camera {
        eye: Vec3::new(3.0, 4.0, 5.0),
        target: Vec3::new(0.0, 0.3, 0.0),
        up: Vec3::Y,
        projection: Projection::default(),
    };
    let mut settings = FrameSettings::new(camera, bounds);
    settings.lights = LightRig::Scene;
    let mut model = renderer.upload(&asset).unwrap();
    let target = OffscreenTarget::new(&gpu.device, SIZE, SIZE).unwrap();
    let image = renderer
        .render(
            &mut model,
            &Pose {
                joint_world: &world,
                morph_weights: &[],
            },
            &settings,
            &target,
        )
        .unwrap();
    crate::images::check_golden("lights-scene", &image, gpu);
}
