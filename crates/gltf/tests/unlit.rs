//! `KHR_materials_unlit` (issue 14): accepted when required, read into `Material::unlit`,
//! written back by the exporter; other unknown required extensions stay an error.

use puppetry_gltf::{ImportOptions, export_glb, import_slice};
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
    let err = import(&doc(&["KHR_materials_unlit", "KHR_materials_sheen"]))
        .expect_err("sheen is not supported");
    let text = err.to_string();
    assert!(text.contains("KHR_materials_sheen"), "{text}");
    assert!(
        text.contains("KHR_materials_unlit"),
        "lists the supported ones: {text}"
    );
}
