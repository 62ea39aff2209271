//! KHR_animation_pointer import: pointers parsed and checked against the file, node
//! pointers as ordinary tracks, material pointers as property tracks whose samples match
//! hand-computed LINEAR / STEP / CUBICSPLINE values and reach the materials through
//! `PropertyAnimation::apply`, unsupported pointers listed and warned about.

mod common;

use common::{Doc, base, push_accessor, push_view, to_gltf};
use glam::{Vec2, Vec3, Vec4};
use puppetry_gltf::{
    ImportOptions, MaterialField, PointerUse, PropertyTarget, TextureSlot, WarningCode,
    import_slice,
};
use serde_json::{Value, json};
use std::path::Path;

/// One pointer channel: `(pointer, interpolation, times, accessor type, values)`.
type Channel<'a> = (&'a str, &'a str, &'a [f32], &'a str, &'a [f32]);

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Adds a float accessor of `kind` over `values` and returns its index.
fn floats(d: &mut Doc, kind: &str, values: &[f32]) -> usize {
    let comps = match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let view = push_view(d, &f32s(values));
    push_accessor(
        d,
        json!({"bufferView": view, "componentType": 5126, "count": values.len() / comps, "type": kind}),
    )
}

/// Adds an animation of pointer channels `(pointer, interpolation, times, kind, values)`.
fn animate(d: &mut Doc, name: &str, channels: &[Channel<'_>]) {
    let mut chans = Vec::new();
    let mut samplers = Vec::new();
    for (i, (pointer, interpolation, times, kind, values)) in channels.iter().enumerate() {
        let input = floats(d, "SCALAR", times);
        let output = floats(d, kind, values);
        samplers.push(json!({"input": input, "output": output, "interpolation": interpolation}));
        chans.push(json!({"sampler": i, "target": {"path": "pointer",
            "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}}));
    }
    d.json["animations"]
        .as_array_mut()
        .expect("animations")
        .push(json!({"name": name, "channels": chans, "samplers": samplers}));
    d.json["extensionsUsed"] = json!(["KHR_animation_pointer"]);
}

/// The base document with a textured, emissive material 0 (a 1×1 PNG).
fn textured() -> Doc {
    let mut d = base();
    let png = common::encode_image(1, 1, image::ImageFormat::Png, |_, _| [255; 4]);
    let view = push_view(&mut d, &png);
    d.json["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    d.json["textures"] = json!([{"source": 0}]);
    d.json["materials"][0] = json!({"name": "m", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 0.0, 0.0, 1.0],
            "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2.0, 2.0]}}}},
        "emissiveFactor": [0.5, 0.25, 0.0],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}}});
    d
}

/// Imports the document (and, with `PUPPETRY_GLTF_CORPUS_OUT`, saves it as a fuzz seed).
fn load(d: &Doc) -> Result<puppetry_gltf::Asset, String> {
    let bytes = to_gltf(d);
    common::save("pointer", &bytes);
    import_slice(
        &bytes,
        None,
        Path::new("pointer.gltf"),
        &ImportOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// Samples property `p` of clip `clip` at `t`.
fn sample(a: &puppetry_gltf::Asset, clip: usize, p: usize, t: f32) -> Vec<f32> {
    let track = a.property_animation.tracks[clip]
        .iter()
        .find(|tr| tr.property == p)
        .expect("track");
    let mut out = vec![0.0; track.width];
    track.sample(t, &mut out);
    out
}

#[track_caller]
fn close(a: &[f32], b: &[f32]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
    }
}

#[test]
fn base_colour_red_to_blue_linear_step_and_cubic() {
    let mut d = textured();
    let red_blue = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0];
    animate(
        &mut d,
        "linear",
        &[(
            "/materials/0/pbrMetallicRoughness/baseColorFactor",
            "LINEAR",
            &[0.0, 2.0],
            "VEC4",
            &red_blue,
        )],
    );
    animate(
        &mut d,
        "step",
        &[(
            "/materials/0/pbrMetallicRoughness/baseColorFactor",
            "STEP",
            &[0.0, 2.0],
            "VEC4",
            &red_blue,
        )],
    );
    // Roughness 0 → 1 over 1 s, out-tangent 2 at key 0, in-tangent 0 at key 1.
    animate(
        &mut d,
        "cubic",
        &[(
            "/materials/0/pbrMetallicRoughness/roughnessFactor",
            "CUBICSPLINE",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 0.0, 2.0, 0.0, 1.0, 0.0],
        )],
    );
    let a = load(&d).expect("imports");
    let pa = &a.property_animation;
    assert_eq!(pa.properties.len(), 2, "{:?}", pa.properties);
    assert_eq!(
        pa.properties[0].target,
        PropertyTarget::Material {
            material: 0,
            field: MaterialField::BaseColor
        }
    );
    assert_eq!(pa.tracks.len(), a.clips.len());
    // The clip that animates only a material still lasts as long as its keys.
    assert_eq!(a.clips[1].duration, 2.0);
    // LINEAR at 0.5 s of 2: a quarter of the way, (0.75, 0, 0.25, 1).
    close(&sample(&a, 1, 0, 0.5), &[0.75, 0.0, 0.25, 1.0]);
    close(&sample(&a, 1, 0, 3.0), &[0.0, 0.0, 1.0, 1.0]);
    // STEP holds red until the second key.
    close(&sample(&a, 2, 0, 1.99), &[1.0, 0.0, 0.0, 1.0]);
    close(&sample(&a, 2, 0, 2.0), &[0.0, 0.0, 1.0, 1.0]);
    // Hermite at s = 0.25, dt = 1: h10·m0 + h01·1 = (s³ − 2s² + s)·2 + (3s² − 2s³)
    let s = 0.25f32;
    let want = (s.powi(3) - 2.0 * s * s + s) * 2.0 + (3.0 * s * s - 2.0 * s.powi(3));
    close(&sample(&a, 3, 1, 0.25), &[want]);

    // The values reach the materials; the file's material is untouched elsewhere.
    let mut mats = a.materials.clone();
    let mut values = vec![Vec::new(); pa.properties.len()];
    values[0] = sample(&a, 1, 0, 1.0);
    pa.apply(&values, &mut mats);
    assert_eq!(mats[0].base_color, Vec4::new(0.5, 0.0, 0.5, 1.0));
    assert_eq!(mats[0].roughness, a.materials[0].roughness);
}

#[test]
fn texture_transform_emissive_and_node_pointers() {
    let mut d = textured();
    animate(
        &mut d,
        "mixed",
        &[
            (
                "/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset",
                "LINEAR",
                &[0.0, 1.0],
                "VEC2",
                &[0.0, 0.0, 0.5, 0.25],
            ),
            (
                "/materials/0/extensions/KHR_materials_emissive_strength/emissiveStrength",
                "LINEAR",
                &[0.0, 1.0],
                "SCALAR",
                &[2.0, 4.0],
            ),
            (
                "/nodes/1/translation",
                "LINEAR",
                &[0.0, 1.0],
                "VEC3",
                &[0.0, 1.0, 0.0, 0.0, 3.0, 0.0],
            ),
        ],
    );
    let a = load(&d).expect("imports");
    let pa = &a.property_animation;
    assert_eq!(pa.properties.len(), 2);
    let clip = &a.clips[1];
    // The node pointer is an ordinary translation track of node 1.
    assert_eq!(clip.translations.len(), 1);
    assert_eq!(
        clip.translations[0].joint,
        a.joint_of_node[1].expect("in scene")
    );
    assert_eq!(clip.translations[0].values[1], Vec3::new(0.0, 3.0, 0.0));
    assert_eq!(
        pa.channels
            .iter()
            .map(|c| c.used.clone())
            .collect::<Vec<_>>(),
        [
            PointerUse::Property(0),
            PointerUse::Property(1),
            PointerUse::Node {
                node: 1,
                path: "translation"
            }
        ]
    );
    let values = vec![sample(&a, 1, 0, 0.5), sample(&a, 1, 1, 0.5)];
    close(&values[0], &[0.25, 0.125]);
    close(&values[1], &[3.0]);
    let mut mats = a.materials.clone();
    pa.apply(&values, &mut mats);
    let t = mats[0].base_color_texture.expect("texture").transform;
    assert_eq!(t.offset, Vec2::new(0.25, 0.125));
    // The file's scale stays.
    assert_eq!(t.scale, Vec2::new(2.0, 2.0));
    // Emissive = the file's factor × the animated strength.
    assert_eq!(a.materials[0].emissive, Vec3::new(1.0, 0.5, 0.0));
    assert_eq!(mats[0].emissive, Vec3::new(1.5, 0.75, 0.0));
    assert_eq!(
        pa.properties[0].target,
        PropertyTarget::Material {
            material: 0,
            field: MaterialField::TextureOffset(TextureSlot::BaseColor)
        }
    );
}

#[test]
fn unsupported_pointers_are_listed_and_warned_about() {
    let mut d = textured();
    let one: &[f32] = &[0.0, 1.0];
    animate(
        &mut d,
        "others",
        &[
            ("/cameras/0/perspective/yfov", "LINEAR", one, "SCALAR", one),
            (
                "/materials/0/normalTexture/scale",
                "LINEAR",
                one,
                "SCALAR",
                one,
            ),
            (
                "/materials/0/extensions/KHR_materials_dispersion/dispersion",
                "LINEAR",
                one,
                "SCALAR",
                one,
            ),
            (
                "/materials/0/pbrMetallicRoughness/metallicFactor",
                "LINEAR",
                one,
                "SCALAR",
                one,
            ),
            (
                "/materials/0/pbrMetallicRoughness/metallicFactor",
                "LINEAR",
                one,
                "SCALAR",
                one,
            ),
        ],
    );
    let a = load(&d).expect("imports");
    let skipped: Vec<(usize, &str)> = a
        .property_animation
        .channels
        .iter()
        .filter_map(|c| match &c.used {
            PointerUse::Skipped(why) => Some((c.channel, why.as_str())),
            _ => None,
        })
        .collect();
    assert_eq!(skipped.len(), 4, "{skipped:?}");
    assert!(skipped[0].1.contains("cameras"), "{skipped:?}");
    assert!(skipped[1].1.contains("no normalTexture"), "{skipped:?}");
    assert!(
        skipped[2].1.contains("not one puppetry animates"),
        "{skipped:?}"
    );
    assert_eq!(
        skipped[3].0, 4,
        "the second metallic channel is the duplicate"
    );
    let warned: Vec<&str> = a
        .warnings
        .iter()
        .filter(|w| w.code == WarningCode::AnimationPointerNotSupported)
        .map(|w| w.pointer.as_str())
        .collect();
    assert_eq!(
        warned,
        [0, 1, 2, 4].map(|c| format!(
            "/animations/1/channels/{c}/target/extensions/KHR_animation_pointer/pointer"
        ))
    );
    assert_eq!(a.property_animation.properties.len(), 1);
    // No "extension not supported" warning: the extension is read.
    assert!(
        !a.warnings
            .iter()
            .any(|w| w.code == WarningCode::ExtensionNotSupported)
    );
}

#[test]
fn bad_pointers_and_accessors_are_errors_naming_the_place() {
    let cases: [(&str, &str, &str, &[f32], &str); 6] = [
        // (pointer, kind, values, expected text)
        (
            "/materials/7/alphaCutoff",
            "SCALAR",
            "LINEAR",
            &[0.0, 1.0],
            "material",
        ),
        ("/nodes/9/rotation", "VEC4", "LINEAR", &[0.0; 8], "node"),
        (
            "/materials/0/pbrMetallicRoughness/baseColorFactor",
            "VEC3",
            "LINEAR",
            &[0.0; 6],
            "VEC3",
        ),
        (
            "/materials/0/pbrMetallicRoughness/baseColorFactor",
            "VEC4",
            "LINEAR",
            &[0.0; 12],
            "need 2",
        ),
        (
            "/materials/0/pbrMetallicRoughness/metallicFactor",
            "SCALAR",
            "CUBICSPLINE",
            &[0.0; 2],
            "need 6",
        ),
        (
            "materials/0/alphaCutoff",
            "SCALAR",
            "LINEAR",
            &[0.0; 2],
            "does not start with '/'",
        ),
    ];
    for (pointer, kind, interpolation, values, text) in cases {
        let mut d = textured();
        animate(
            &mut d,
            "bad",
            &[(pointer, interpolation, &[0.0, 1.0], kind, values)],
        );
        let e = load(&d).expect_err(pointer);
        assert!(e.contains("pointer.gltf"), "{e}");
        assert!(e.contains(text), "{pointer}: {e}");
        assert!(e.contains("/animations/1/"), "{pointer}: {e}");
    }
    // A huge value would overflow once interpolated.
    let mut d = textured();
    animate(
        &mut d,
        "huge",
        &[(
            "/materials/0/alphaCutoff",
            "LINEAR",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 3e38],
        )],
    );
    assert!(load(&d).is_err());
    // path "pointer" without the extension object.
    let mut d = textured();
    animate(
        &mut d,
        "no-ext",
        &[(
            "/materials/0/alphaCutoff",
            "LINEAR",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 1.0],
        )],
    );
    d.json["animations"][1]["channels"][0]["target"] = json!({"path": "pointer"});
    // Tolerated like any other unknown path: skipped with a warning at the path.
    let a = load(&d).expect("path pointer without the extension is skipped");
    assert!(
        a.warnings
            .iter()
            .any(|w| w.code == puppetry_gltf::WarningCode::UnknownChannelPath
                && w.pointer == "/animations/1/channels/0/target/path"
                && w.message.contains("without a KHR_animation_pointer")),
        "{:?}",
        a.warnings
    );
    let _: Value = d.json;
}

/// `/extensions/KHR_lights_punctual/lights/N/…`: colour, intensity, range and spot cone
/// angles become light properties, sampled like material ones and written into a copy of
/// the lights within what a light may be; a field the light's kind lacks is skipped with
/// the reason, a light index out of range is an error.
#[test]
fn light_pointers_animate_colour_intensity_range_and_cone() {
    use puppetry_gltf::{LightField, LightKind};
    let mut d = base();
    d.json["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_animation_pointer"]);
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "intensity": 5.0, "range": 4.0,
         "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
        {"type": "directional"}]}});
    d.json["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    let t: &[f32] = &[0.0, 1.0];
    let l = "/extensions/KHR_lights_punctual/lights";
    let (i, c, r, o, n, dr) = (
        format!("{l}/0/intensity"),
        format!("{l}/0/color"),
        format!("{l}/0/range"),
        format!("{l}/0/spot/outerConeAngle"),
        format!("{l}/0/spot/innerConeAngle"),
        format!("{l}/1/range"),
    );
    animate(
        &mut d,
        "lights",
        &[
            (&i, "LINEAR", t, "SCALAR", &[0.0, 10.0]),
            (&c, "STEP", t, "VEC3", &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            (&r, "LINEAR", t, "SCALAR", &[2.0, 6.0]),
            (&o, "LINEAR", t, "SCALAR", &[0.4, 2.0]),
            (&n, "LINEAR", t, "SCALAR", &[0.1, 1.0]),
            (&dr, "LINEAR", t, "SCALAR", &[1.0, 2.0]),
        ],
    );
    let a = load(&d).expect("imports");
    let pa = &a.property_animation;
    assert!(pa.animates_lights());
    let fields: Vec<(usize, LightField)> = pa
        .properties
        .iter()
        .map(|p| match p.target {
            PropertyTarget::Light { light, field } => (light, field),
            other => panic!("{other:?}"),
        })
        .collect();
    use LightField as F;
    assert_eq!(
        fields,
        [
            (0, F::Intensity),
            (0, F::Color),
            (0, F::Range),
            (0, F::OuterConeAngle),
            (0, F::InnerConeAngle)
        ]
    );
    let why = pa
        .channels
        .iter()
        .find_map(|ch| match &ch.used {
            PointerUse::Skipped(why) => Some(why.clone()),
            _ => None,
        })
        .expect("the directional range is skipped");
    assert!(why.contains("directional light: it has no range"), "{why}");

    let clip = a.clips.len() - 1;
    let values = |t: f32| -> Vec<Vec<f32>> {
        (0..pa.properties.len())
            .map(|p| sample(&a, clip, p, t))
            .collect()
    };
    let mut lights = a.lights.clone();
    pa.apply_lights(&values(0.5), &mut lights);
    assert_eq!(lights[0].intensity, 5.0);
    assert_eq!(lights[0].color, glam::Vec3::X, "STEP holds the first key");
    assert_eq!(lights[0].range, Some(4.0));
    let LightKind::Spot {
        inner_cone_angle,
        outer_cone_angle,
    } = lights[0].kind
    else {
        panic!("spot")
    };
    close(&[inner_cone_angle, outer_cone_angle], &[0.55, 1.2]);
    // At 1 s the outer angle (2 rad) is held at π/2 and the inner (1 rad) stays inside it.
    let mut lights = a.lights.clone();
    pa.apply_lights(&values(1.0), &mut lights);
    let LightKind::Spot {
        inner_cone_angle,
        outer_cone_angle,
    } = lights[0].kind
    else {
        panic!("spot")
    };
    assert_eq!(outer_cone_angle, std::f32::consts::FRAC_PI_2);
    assert!(inner_cone_angle < outer_cone_angle && inner_cone_angle == 1.0);
    assert_eq!(lights[0].color, glam::Vec3::Z);
    assert_eq!(
        lights[1], a.lights[1],
        "the directional light is not animated"
    );

    let mut bad = d;
    animate(
        &mut bad,
        "bad",
        &[(&format!("{l}/2/intensity"), "LINEAR", t, "SCALAR", t)],
    );
    let e = load(&bad).expect_err("light 2 does not exist");
    assert!(e.contains("light"), "{e}");
}

#[test]
fn layer_pointers_animate_the_khr_materials_factors() {
    use puppetry_gltf::LayerField;
    let mut d = textured();
    d.json["materials"][0]["extensions"]["KHR_materials_clearcoat"] =
        json!({"clearcoatFactor": 0.0});
    d.json["materials"][0]["extensions"]["KHR_materials_sheen"] = json!({});
    let base = "/materials/0/extensions";
    let clearcoat = format!("{base}/KHR_materials_clearcoat/clearcoatFactor");
    let sheen = format!("{base}/KHR_materials_sheen/sheenColorFactor");
    let ior = format!("{base}/KHR_materials_ior/ior");
    let distance = format!("{base}/KHR_materials_volume/attenuationDistance");
    let rotation = format!("{base}/KHR_materials_anisotropy/anisotropyRotation");
    animate(
        &mut d,
        "layers",
        &[
            (&clearcoat, "LINEAR", &[0.0, 1.0], "SCALAR", &[0.0, 1.0]),
            (
                &sheen,
                "LINEAR",
                &[0.0, 1.0],
                "VEC3",
                &[0.0, 0.0, 0.0, 1.0, 0.5, 0.25],
            ),
            (&ior, "LINEAR", &[0.0, 1.0], "SCALAR", &[1.5, 2.5]),
            (&distance, "STEP", &[0.0, 1.0], "SCALAR", &[2.0, 0.0]),
            (&rotation, "LINEAR", &[0.0, 1.0], "SCALAR", &[0.0, 1.0]),
        ],
    );
    let a = load(&d).expect("imports");
    let pa = &a.property_animation;
    let fields: Vec<MaterialField> = pa
        .properties
        .iter()
        .map(|p| match p.target {
            PropertyTarget::Material { field, .. } => field,
            PropertyTarget::Light { .. } => panic!("a light"),
        })
        .collect();
    assert_eq!(
        fields,
        [
            MaterialField::Layer(LayerField::ClearcoatFactor),
            MaterialField::Layer(LayerField::SheenColor),
            MaterialField::Layer(LayerField::Ior),
            MaterialField::Layer(LayerField::AttenuationDistance),
            MaterialField::Layer(LayerField::AnisotropyRotation),
        ]
    );
    assert_eq!(
        MaterialField::Layer(LayerField::SheenColor).name(),
        "KHR_materials_sheen/sheenColorFactor"
    );
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let mut mats = a.materials.clone();
    let values: Vec<Vec<f32>> = (0..5).map(|p| sample(&a, 1, p, 0.5)).collect();
    pa.apply(&values, &mut mats);
    let m = &mats[0];
    assert_eq!(m.clearcoat.factor, 0.5);
    assert_eq!(m.sheen.color, Vec3::new(0.5, 0.25, 0.125));
    assert_eq!(m.ior, 2.0);
    assert_eq!(m.volume.attenuation_distance, 2.0);
    assert_eq!(m.anisotropy.rotation, 0.5);
    // At the end: a distance of 0 is no attenuation; values stay within the extension.
    let values: Vec<Vec<f32>> = (0..5).map(|p| sample(&a, 1, p, 1.0)).collect();
    pa.apply(&values, &mut mats);
    assert!(mats[0].volume.attenuation_distance.is_infinite());
    assert_eq!(mats[0].clearcoat.factor, 1.0);
    // An unknown property of a layer extension is skipped with a warning, not dropped.
    let mut d = textured();
    animate(
        &mut d,
        "bad",
        &[(
            "/materials/0/extensions/KHR_materials_clearcoat/clearcoatGlow",
            "LINEAR",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 1.0],
        )],
    );
    let a = load(&d).expect("imports");
    assert!(a.property_animation.properties.is_empty());
    assert!(
        a.warnings
            .iter()
            .any(|w| w.message.contains("clearcoatGlow")),
        "{:?}",
        a.warnings
    );
}
