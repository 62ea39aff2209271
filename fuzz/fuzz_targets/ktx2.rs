//! KHR_texture_basisu through the importer: the input is a KTX2 file, placed as the image
//! of a texture with the extension in a GLB, imported with a 64-pixel texture limit and a
//! 4 MiB budget. Import must give an RGBA8 image of at most 64 pixels a side with
//! width × height × 4 bytes, or an error; never panic, never allocate past the budget.
#![no_main]

use libfuzzer_sys::fuzz_target;
use puppetry_gltf::{ImportOptions, import_slice};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_texture_basisu"],
        "extensionsRequired": ["KHR_texture_basisu"],
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "n"}],
        "buffers": [{"byteLength": data.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": data.len()}],
        "images": [{"bufferView": 0, "mimeType": "image/ktx2"}],
        "textures": [{"extensions": {"KHR_texture_basisu": {"source": 0}}}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    });
    let json = serde_json::to_vec(&doc).expect("json");
    let Ok(glb) = puppetry_gltf::glb_join(&json, Some(data)) else {
        return;
    };
    let options = ImportOptions {
        max_decoded_bytes: 4 << 20,
        max_texture_dimension: 64,
        ..ImportOptions::default()
    };
    if let Ok(asset) = import_slice(&glb, None, Path::new("fuzz.glb"), &options) {
        let im = &asset.images[0];
        assert!(im.width <= 64 && im.height <= 64);
        assert_eq!(im.rgba8.len() as u64, u64::from(im.width) * u64::from(im.height) * 4);
    }
});
