//! The material extensions (issue 14): `KHR_materials_unlit` and the layers (`_ior`,
//! `_specular`, `_clearcoat`, `_sheen`, `_transmission`, `_volume`, `_iridescence`,
//! `_anisotropy`) are accepted when required, read into `Material`, checked (non-finite is
//! an error naming the property, out of range a warning), written back by the exporter;
//! other unknown required extensions stay an error.

use glam::Vec3;
use puppetry_gltf::{ImportOptions, WarningCode, export_glb, import_slice};
use serde_json::{Value, json};
use std::path::Path;

/// A document with one node, no meshes, and two materials: one unlit, one not.
fn doc(required: &[&str]) -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_unlit"],
        "extensionsRequired": required,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "root"}],
        "materials": [
            {"name": "flat", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0]},
             "extensions": {"KHR_materials_unlit": {}}},
            {"name": "shaded"}
        ]
    }))
    .expect("json")
}

fn import(bytes: &[u8]) -> Result<puppetry_gltf::Asset, puppetry_gltf::ImportError> {
    import_slice(
        bytes,
        None,
        Path::new("unlit.gltf"),
        &ImportOptions::default(),
    )
}

#[test]
fn unlit_is_read_when_required_and_when_only_used() {
    for required in [&["KHR_materials_unlit"][..], &[]] {
        let asset = import(&doc(required)).expect("import");
        assert!(asset.materials[0].unlit, "{required:?}");
        assert!(!asset.materials[1].unlit, "{required:?}");
        assert_eq!(
            asset.materials[0].base_color.to_array(),
            [0.2, 0.4, 0.6, 1.0]
        );
    }
}

#[test]
fn unlit_survives_export_and_reimport() {
    let asset = import(&doc(&["KHR_materials_unlit"])).expect("import");
    let glb = export_glb(&asset, &asset.clips).expect("export");
    let back = import_slice(&glb, None, Path::new("back.glb"), &ImportOptions::default())
        .expect("reimport");
    assert!(back.materials[0].unlit);
    assert!(!back.materials[1].unlit);
}

#[test]
fn an_unknown_required_extension_is_still_refused() {
    let err = import(&doc(&["KHR_materials_unlit", "KHR_materials_dispersion"]))
        .expect_err("dispersion is not supported");
    let text = err.to_string();
    assert!(text.contains("KHR_materials_dispersion"), "{text}");
    assert!(text.contains("KHR_materials_sheen"), "{text}");
    assert!(
        text.contains("KHR_materials_unlit"),
        "lists the supported ones: {text}"
    );
}

const LAYERS: [&str; 8] = [
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
];

/// One material with `extensions`, two textures (of one 1×1 PNG) to point at.
fn layered(extensions: Value) -> Vec<u8> {
    // A 1×1 white PNG.
    let png = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8/5+hHgAHggJ/PchI7wAAAABJRU5ErkJggg==";
    serde_json::to_vec(&json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": LAYERS,
        "extensionsRequired": LAYERS,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "root"}],
        "images": [{"uri": format!("data:image/png;base64,{png}")}],
        "samplers": [{"magFilter": 9728}],
        "textures": [{"source": 0}, {"source": 0, "sampler": 0}],
        "materials": [{"name": "layered", "extensions": extensions}]
    }))
    .expect("json")
}

fn all_layers() -> Value {
    json!({
        "KHR_materials_ior": {"ior": 1.7},
        "KHR_materials_specular": {"specularFactor": 0.6, "specularTexture": {"index": 0},
            "specularColorFactor": [1.0, 0.5, 2.0], "specularColorTexture": {"index": 1}},
        "KHR_materials_clearcoat": {"clearcoatFactor": 0.8, "clearcoatTexture": {"index": 0},
            "clearcoatRoughnessFactor": 0.2, "clearcoatRoughnessTexture": {"index": 0},
            "clearcoatNormalTexture": {"index": 1, "scale": 0.5}},
        "KHR_materials_sheen": {"sheenColorFactor": [0.9, 0.1, 0.2], "sheenRoughnessFactor": 0.4,
            "sheenColorTexture": {"index": 0}, "sheenRoughnessTexture": {"index": 1}},
        "KHR_materials_transmission": {"transmissionFactor": 0.9, "transmissionTexture": {"index": 0}},
        "KHR_materials_volume": {"thicknessFactor": 0.3, "thicknessTexture": {"index": 1},
            "attenuationDistance": 0.25, "attenuationColor": [1.0, 0.5, 0.25]},
        "KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceIor": 1.8,
            "iridescenceThicknessMinimum": 200.0, "iridescenceThicknessMaximum": 800.0,
            "iridescenceTexture": {"index": 0}, "iridescenceThicknessTexture": {"index": 1}},
        "KHR_materials_anisotropy": {"anisotropyStrength": 0.7, "anisotropyRotation": 1.25,
            "anisotropyTexture": {"index": 1, "texCoord": 1}}
    })
}

#[test]
fn every_layer_is_read_with_its_textures() {
    let asset = import(&layered(all_layers())).expect("import");
    let m = &asset.materials[0];
    assert_eq!(m.ior, 1.7);
    assert_eq!(m.specular.factor, 0.6);
    assert_eq!(m.specular.color, Vec3::new(1.0, 0.5, 2.0));
    assert_eq!(m.specular.texture.map(|t| t.texture), Some(0));
    assert_eq!(m.specular.color_texture.map(|t| t.texture), Some(1));
    assert_eq!((m.clearcoat.factor, m.clearcoat.roughness), (0.8, 0.2));
    assert_eq!(
        m.clearcoat.normal_texture.map(|t| (t.texture, t.scale)),
        Some((1, 0.5))
    );
    assert!(m.clearcoat.texture.is_some() && m.clearcoat.roughness_texture.is_some());
    assert_eq!(m.sheen.color, Vec3::new(0.9, 0.1, 0.2));
    assert_eq!(m.sheen.roughness, 0.4);
    assert!(m.sheen.color_texture.is_some() && m.sheen.roughness_texture.is_some());
    assert_eq!(m.transmission.factor, 0.9);
    assert!(m.transmission.texture.is_some());
    assert_eq!(m.volume.thickness, 0.3);
    assert_eq!(m.volume.attenuation_distance, 0.25);
    assert_eq!(m.volume.attenuation_color, Vec3::new(1.0, 0.5, 0.25));
    assert!(m.volume.thickness_texture.is_some());
    let ir = &m.iridescence;
    assert_eq!(
        (ir.factor, ir.ior, ir.thickness_min, ir.thickness_max),
        (1.0, 1.8, 200.0, 800.0)
    );
    assert!(ir.texture.is_some() && ir.thickness_texture.is_some());
    assert_eq!((m.anisotropy.strength, m.anisotropy.rotation), (0.7, 1.25));
    assert_eq!(m.anisotropy.texture.map(|t| t.tex_coord), Some(1));
    // The specular colour above 1 is allowed by the extension; nothing else is out of range.
    assert!(asset.warnings.is_empty(), "{:?}", asset.warnings);
}

#[test]
fn absent_layers_are_the_extensions_defaults() {
    let asset = import(&layered(json!({}))).expect("import");
    let m = &asset.materials[0];
    assert_eq!(m.ior, 1.5);
    assert_eq!((m.specular.factor, m.specular.color), (1.0, Vec3::ONE));
    assert_eq!(m.clearcoat.factor, 0.0);
    assert_eq!(m.sheen.color, Vec3::ZERO);
    assert_eq!(m.transmission.factor, 0.0);
    assert_eq!(m.volume.thickness, 0.0);
    assert!(m.volume.attenuation_distance.is_infinite());
    assert_eq!(m.iridescence.factor, 0.0);
    assert_eq!(
        (
            m.iridescence.ior,
            m.iridescence.thickness_min,
            m.iridescence.thickness_max
        ),
        (1.3, 100.0, 400.0)
    );
    assert_eq!(m.anisotropy.strength, 0.0);
    // Present but empty: the same defaults.
    let empty: serde_json::Map<String, Value> = LAYERS
        .iter()
        .map(|l| ((*l).to_owned(), json!({})))
        .collect();
    let asset = import(&layered(Value::Object(empty))).expect("import");
    let e = &asset.materials[0];
    assert_eq!(e.ior, m.ior);
    assert_eq!(e.specular, m.specular);
    assert_eq!(e.clearcoat, m.clearcoat);
    assert_eq!(e.sheen, m.sheen);
    assert_eq!(e.volume, m.volume);
    assert_eq!(e.iridescence, m.iridescence);
    assert_eq!(e.anisotropy, m.anisotropy);
}

#[test]
fn layers_survive_export_and_reimport() {
    let asset = import(&layered(all_layers())).expect("import");
    let glb = export_glb(&asset, &asset.clips).expect("export");
    let back = import_slice(&glb, None, Path::new("back.glb"), &ImportOptions::default())
        .expect("reimport");
    let (a, b) = (&asset.materials[0], &back.materials[0]);
    assert_eq!(a.ior, b.ior);
    assert_eq!(a.specular.factor, b.specular.factor);
    assert_eq!(a.specular.color, b.specular.color);
    assert_eq!(a.clearcoat.factor, b.clearcoat.factor);
    assert_eq!(
        a.clearcoat.normal_texture.map(|t| t.scale),
        b.clearcoat.normal_texture.map(|t| t.scale)
    );
    assert_eq!(a.sheen.color, b.sheen.color);
    assert_eq!(a.transmission.factor, b.transmission.factor);
    assert_eq!(a.volume.attenuation_distance, b.volume.attenuation_distance);
    assert_eq!(a.volume.attenuation_color, b.volume.attenuation_color);
    assert_eq!(a.iridescence.thickness_max, b.iridescence.thickness_max);
    assert_eq!(a.anisotropy.rotation, b.anisotropy.rotation);
    assert_eq!(
        a.anisotropy.texture.map(|t| t.tex_coord),
        b.anisotropy.texture.map(|t| t.tex_coord)
    );
    // Defaults are not written: a plain material exports without layer extensions.
    let plain = import(&layered(json!({}))).expect("import");
    let glb = export_glb(&plain, &plain.clips).expect("export");
    let text = String::from_utf8_lossy(&glb);
    assert!(
        !text.contains("KHR_materials_"),
        "no layer extension written"
    );
}

#[test]
fn bad_layer_values_are_errors_or_warnings_naming_the_property() {
    // Non-finite (1e39 is infinite as an f32): an error with the pointer.
    let err = import(&layered(
        json!({"KHR_materials_clearcoat": {"clearcoatFactor": 1e39}}),
    ))
    .expect_err("infinite factor");
    let text = err.to_string();
    assert!(
        text.contains("/materials/0/extensions/KHR_materials_clearcoat/clearcoatFactor"),
        "{text}"
    );
    // A texture that does not exist: an error with the pointer.
    let err = import(&layered(
        json!({"KHR_materials_sheen": {"sheenColorTexture": {"index": 7}}}),
    ))
    .expect_err("texture 7");
    let text = err.to_string();
    assert!(
        text.contains("KHR_materials_sheen/sheenColorTexture"),
        "{text}"
    );
    // Out of range: warnings naming each property, the values used as the extension says.
    let asset = import(&layered(json!({
        "KHR_materials_ior": {"ior": 0.5},
        "KHR_materials_transmission": {"transmissionFactor": 1.5},
        "KHR_materials_volume": {"thicknessFactor": -1.0, "attenuationDistance": 0.0},
        "KHR_materials_anisotropy": {"anisotropyStrength": -0.2}
    })))
    .expect("import");
    let said: Vec<String> = asset
        .warnings
        .iter()
        .map(|w| format!("{} {}", w.pointer, w.message))
        .collect();
    for property in [
        "KHR_materials_ior/ior",
        "transmissionFactor",
        "thicknessFactor",
        "attenuationDistance",
        "anisotropyStrength",
    ] {
        assert!(
            said.iter().any(|w| w.contains(property)),
            "no warning for {property}: {said:#?}"
        );
    }
    assert!(
        asset
            .warnings
            .iter()
            .all(|w| w.code == WarningCode::FactorOutOfRange)
    );
    let m = &asset.materials[0];
    assert_eq!(m.ior, 1.0);
    assert_eq!(m.volume.thickness, 0.0);
    assert!(m.volume.attenuation_distance.is_infinite());
}
