//! `KHR_lights_punctual` and `KHR_materials_variants` (issue 14): lights read with their
//! defaults and nodes, bad values refused naming the file, the light and the property,
//! tolerated ones warned about; variants listed and applied per primitive, bad mappings
//! refused.

mod common;

use common::{base, to_glb, to_gltf};
use puppetry_gltf::{Asset, ImportOptions, LightKind, MAX_SCENE_LIGHTS, WarningCode, import_slice};
use puppetry_rig::JointIndex;
use serde_json::{Value, json};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};
use std::path::Path;

const NAME: &str = "lights/case.gltf";

fn import(bytes: &[u8]) -> Result<Asset, puppetry_gltf::ImportError> {
    import_slice(bytes, None, Path::new(NAME), &ImportOptions::default())
}

/// Three nodes: 0 `lamp` (light 0) with child 1 `spot` (light 1, turned), 2 `sun`
/// (light 2); scene 0 holds 0 and 2; node 3 `outside` (light 0) is in no scene.
fn light_doc(lights: Value) -> Vec<u8> {
    serde_json::to_vec(&json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": lights}},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"name": "lamp", "translation": [0.0, 2.0, 0.0], "children": [1],
             "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "spot", "rotation": [-0.70710677, 0.0, 0.0, 0.70710677],
             "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"name": "sun", "extensions": {"KHR_lights_punctual": {"light": 2}}},
            {"name": "outside", "extensions": {"KHR_lights_punctual": {"light": 0}}}
        ]
    }))
    .expect("json")
}

fn three_lights() -> Value {
    json!([
        {"name": "bulb", "type": "point", "intensity": 40.0, "range": 5.0,
         "color": [1.0, 0.5, 0.25]},
        {"type": "spot", "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
        {"type": "directional", "intensity": 3.0}
    ])
}

#[test]
fn lights_are_read_with_their_defaults_and_nodes() {
    let a = import(&light_doc(three_lights())).expect("import");
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.lights.len(), 3);
    let bulb = &a.lights[0];
    assert_eq!(bulb.name, "bulb");
    assert_eq!(bulb.kind, LightKind::Point);
    assert_eq!(bulb.intensity, 40.0);
    assert_eq!(bulb.range, Some(5.0));
    assert_eq!(bulb.color.to_array(), [1.0, 0.5, 0.25]);
    let spot = &a.lights[1];
    assert_eq!(
        spot.kind,
        LightKind::Spot {
            inner_cone_angle: 0.2,
            outer_cone_angle: 0.5
        }
    );
    // Spec defaults: white, intensity 1, infinite range.
    assert_eq!(
        (spot.color.to_array(), spot.intensity, spot.range),
        ([1.0; 3], 1.0, None)
    );
    assert_eq!(a.lights[2].kind, LightKind::Directional);
    // Scene nodes only, parents first: lamp, spot (its child), sun; not `outside`.
    let placed: Vec<(u32, usize)> = a
        .light_instances
        .iter()
        .map(|l| (l.joint.0, l.light))
        .collect();
    let joint = |name: &str| {
        (0..a.skeleton.len())
            .find(|&j| a.skeleton.name(JointIndex(j as u32)) == name)
            .expect("joint") as u32
    };
    assert_eq!(
        placed,
        vec![(joint("lamp"), 0), (joint("spot"), 1), (joint("sun"), 2)]
    );
}

#[test]
fn spot_defaults_are_the_specs() {
    let a = import(&light_doc(json!([
        {"type": "point"}, {"type": "spot"}, {"type": "spot", "spot": {}}
    ])))
    .expect("import");
    for l in &a.lights[1..] {
        assert_eq!(
            l.kind,
            LightKind::Spot {
                inner_cone_angle: 0.0,
                outer_cone_angle: FRAC_PI_4
            }
        );
    }
}

/// (lights, pointer, words the message must hold).
fn bad_light_cases() -> Vec<(Value, &'static str, Vec<&'static str>)> {
    let with = |second: Value| json!([{"type": "point"}, second, {"type": "directional"}]);
    vec![
        (
            with(json!({"type": "point", "intensity": -1.0})),
            "/extensions/KHR_lights_punctual/lights/1/intensity",
            vec!["light 1", "intensity -1 is negative"],
        ),
        (
            with(json!({"type": "point", "intensity": 1e39})),
            "/extensions/KHR_lights_punctual/lights/1/intensity",
            vec!["light 1 intensity", "not finite"],
        ),
        (
            with(json!({"type": "point", "color": [1.0, -0.5, 0.0]})),
            "/extensions/KHR_lights_punctual/lights/1/color",
            vec!["light 1", "color component -0.5 is negative"],
        ),
        (
            with(json!({"type": "point", "range": 0.0})),
            "/extensions/KHR_lights_punctual/lights/1/range",
            vec!["light 1", "range 0 must be greater than 0"],
        ),
        (
            with(json!({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.5}})),
            "/extensions/KHR_lights_punctual/lights/1/spot",
            vec!["light 1", "0 <= inner < outer <= pi/2"],
        ),
        (
            with(json!({"type": "spot", "spot": {"innerConeAngle": -0.1}})),
            "/extensions/KHR_lights_punctual/lights/1/spot",
            vec!["innerConeAngle -0.1"],
        ),
        (
            with(json!({"type": "spot", "spot": {"outerConeAngle": FRAC_PI_2 + 0.01}})),
            "/extensions/KHR_lights_punctual/lights/1/spot",
            vec!["outerConeAngle 1.58"],
        ),
        (
            with(json!({"type": "area"})),
            "/extensions/KHR_lights_punctual/lights/1/type",
            vec!["light 1", "\"area\" is not directional, point or spot"],
        ),
    ]
}

#[test]
fn bad_light_values_are_errors_naming_file_light_and_property() {
    for (lights, pointer, needles) in bad_light_cases() {
        let e = import(&light_doc(lights.clone())).expect_err(&lights.to_string());
        let msg = e.to_string();
        assert!(msg.starts_with(&format!("{NAME}: {pointer}: ")), "{msg}");
        for n in needles {
            assert!(msg.contains(n), "{msg:?} does not say {n:?}");
        }
    }
}

#[test]
fn a_node_with_a_missing_light_is_an_error() {
    let e = import(&light_doc(json!([{"type": "point"}, {"type": "spot"}]))).expect_err("3 of 2");
    let msg = e.to_string();
    assert!(
        msg.contains("/nodes/2/extensions/KHR_lights_punctual/light: light 2 does not exist"),
        "{msg}"
    );
}

#[test]
fn too_many_light_definitions_are_refused() {
    let many: Vec<Value> = (0..=puppetry_gltf::MAX_LIGHTS)
        .map(|_| json!({"type": "point"}))
        .collect();
    let msg = import(&light_doc(Value::Array(many)))
        .expect_err("over the limit")
        .to_string();
    assert!(
        msg.contains("1025 lights, more than the limit of 1024"),
        "{msg}"
    );
}

#[test]
fn tolerated_light_values_are_warnings() {
    let a = import(&light_doc(json!([
        {"type": "point", "color": [2.0, 1.0, 1.0]},
        {"type": "spot"},
        {"type": "directional", "range": 3.0}
    ])))
    .expect("import");
    let find = |pointer: &str| {
        a.warnings
            .iter()
            .find(|w| w.code == WarningCode::LightValueOutOfRange && w.pointer == pointer)
            .unwrap_or_else(|| panic!("no warning at {pointer}: {:?}", a.warnings))
    };
    assert!(
        find("/extensions/KHR_lights_punctual/lights/0/color")
            .message
            .contains("light 0: color [2.0, 1.0, 1.0] is outside 0..=1")
    );
    assert!(
        find("/extensions/KHR_lights_punctual/lights/2/range")
            .message
            .contains("directional light has no range")
    );
    assert_eq!(a.lights[0].color.x, 2.0, "used as given");
    assert_eq!(a.lights[2].range, None, "ignored");
}

#[test]
fn scene_lights_over_the_limit_are_dropped_with_a_warning() {
    let n = MAX_SCENE_LIGHTS + 4;
    let nodes: Vec<Value> = (0..n)
        .map(|i| json!({"name": format!("l{i}"), "extensions": {"KHR_lights_punctual": {"light": 0}}}))
        .collect();
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point"}]}},
        "scenes": [{"nodes": (0..n).collect::<Vec<_>>()}],
        "nodes": nodes
    });
    let a = import(&serde_json::to_vec(&doc).expect("json")).expect("import");
    assert_eq!(a.light_instances.len(), MAX_SCENE_LIGHTS);
    let w = a
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::LightsOverLimit)
        .expect("warning");
    assert!(
        w.message.contains("places 20 lights; only the first 16"),
        "{}",
        w.message
    );
}

#[test]
fn lights_punctual_may_be_required() {
    let mut v: Value = serde_json::from_slice(&light_doc(three_lights())).expect("json");
    v["extensionsRequired"] = json!(["KHR_lights_punctual"]);
    let a = import(&serde_json::to_vec(&v).expect("json")).expect("import");
    assert_eq!(a.lights.len(), 3);
}

// ---- KHR_materials_variants ------------------------------------------------------

/// The base model with three materials and variants `red`, `blue`, `plain`: `red` maps
/// the primitive to material 1, `blue` to material 2, `plain` has no mapping.
fn variant_doc(mappings: Value) -> common::Doc {
    let mut d = base();
    d.json["extensionsUsed"] = json!(["KHR_materials_variants"]);
    d.json["extensions"] = json!({"KHR_materials_variants": {"variants": [
        {"name": "red"}, {"name": "blue"}, {"name": "plain"}
    ]}});
    d.json["materials"] = json!([
        {"name": "own"},
        {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]}},
        {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 1.0, 1.0]}}
    ]);
    d.json["meshes"][0]["primitives"][0]["extensions"] =
        json!({"KHR_materials_variants": {"mappings": mappings}});
    d
}

fn good_mappings() -> Value {
    json!([{"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}])
}

#[test]
fn variants_are_listed_and_applied() {
    let d = variant_doc(good_mappings());
    for bytes in [to_glb(&d), to_gltf(&d)] {
        let mut a = import(&bytes).expect("import");
        assert_eq!(a.variants, ["red", "blue", "plain"]);
        assert_eq!(a.variant_index("blue"), Some(1));
        assert_eq!(a.variant_index("Blue"), None);
        let material = |a: &Asset| a.meshes[0].primitives[0].material;
        assert_eq!(material(&a), Some(0), "the file's own material by default");
        a.apply_variant(Some(0));
        assert_eq!(material(&a), Some(1));
        a.apply_variant(Some(1));
        assert_eq!(material(&a), Some(2));
        a.apply_variant(Some(2));
        assert_eq!(material(&a), Some(0), "no mapping: the primitive's own");
        a.apply_variant(Some(1));
        a.apply_variant(None);
        assert_eq!(material(&a), Some(0));
    }
}

#[test]
fn bad_variant_mappings_are_errors() {
    let base_ptr = "/meshes/0/primitives/0/extensions/KHR_materials_variants/mappings";
    let cases = [
        (
            json!([{"material": 7, "variants": [0]}]),
            format!("{base_ptr}/0/material"),
            "material 7 does not exist",
        ),
        (
            json!([{"material": 1, "variants": [3]}]),
            format!("{base_ptr}/0/variants/0"),
            "variant 3 does not exist",
        ),
        (
            json!([{"material": 1, "variants": [0]}, {"material": 2, "variants": [1, 0]}]),
            format!("{base_ptr}/1/variants/1"),
            "variant 0 is mapped twice",
        ),
    ];
    for (mappings, pointer, needle) in cases {
        let msg = import(&to_gltf(&variant_doc(mappings)))
            .expect_err(needle)
            .to_string();
        assert!(msg.starts_with(&format!("{NAME}: {pointer}: ")), "{msg}");
        assert!(msg.contains(needle), "{msg}");
    }
}
