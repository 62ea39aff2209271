//! KHR_draco_mesh_compression through the importer: the input's first 6 bytes give the
//! POSITION accessor's count (u16), the triangle count (u16), whether the primitive has
//! indices (bit 0) and NORMAL (bit 1), and the Draco unique ids of POSITION (low nibble)
//! and NORMAL (high nibble); the rest is the Draco stream, placed in a GLB whose one
//! primitive points at it. Import must succeed with exactly
//! that many finite positions, or fail with an error; never panic, never allocate past the
//! 1 MiB budget.
#![no_main]

use libfuzzer_sys::fuzz_target;
use puppetry_gltf::{ImportOptions, import_slice};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((head, stream)) = data.split_first_chunk::<6>() else {
        return;
    };
    let count = u16::from_le_bytes([head[0], head[1]]).max(1);
    let triangles = u32::from(u16::from_le_bytes([head[2], head[3]]));
    let indexed = head[4] & 1 == 1;
    let normals = head[4] & 2 == 2;
    let mut attributes = serde_json::json!({"POSITION": 0});
    let mut draco_attributes = serde_json::json!({"POSITION": head[5] & 15});
    let mut accessors = vec![serde_json::json!({"componentType": 5126, "count": count, "type": "VEC3"})];
    if normals {
        attributes["NORMAL"] = serde_json::json!(accessors.len());
        draco_attributes["NORMAL"] = serde_json::json!(head[5] >> 4);
        accessors.push(serde_json::json!({"componentType": 5126, "count": count, "type": "VEC3"}));
    }
    let mut primitive = serde_json::json!({"attributes": attributes,
        "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": draco_attributes}}});
    if indexed {
        primitive["indices"] = serde_json::json!(accessors.len());
        accessors.push(serde_json::json!({"componentType": 5125, "count": triangles * 3, "type": "SCALAR"}));
    }
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_draco_mesh_compression"],
        "extensionsRequired": ["KHR_draco_mesh_compression"],
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [primitive]}],
        "buffers": [{"byteLength": stream.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": stream.len()}],
        "accessors": accessors
    });
    let json = serde_json::to_vec(&doc).expect("json");
    let Ok(glb) = puppetry_gltf::glb_join(&json, Some(data)) else {
        return;
    };
    let options = ImportOptions { max_decoded_bytes: 1 << 20, ..ImportOptions::default() };
    if let Ok(asset) = import_slice(&glb, None, Path::new("fuzz.glb"), &options) {
        let p = &asset.meshes[0].primitives[0];
        assert_eq!(p.positions.len(), usize::from(count));
        assert!(p.positions.iter().all(|v| v.is_finite()));
        if let Some(indices) = &p.indices {
            assert!(indices.iter().all(|&i| (i as usize) < p.positions.len()));
        }
    }
});
