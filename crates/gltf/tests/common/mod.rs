//! Shared helpers of the glTF tests.
#![allow(dead_code)]

use puppetry_gltf::{Asset, ImportOptions, import};
use std::path::PathBuf;

/// `../shared/models` beside the checkout.
pub fn models_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models"
    ))
}

/// Imports `models/<rel>` with default options, panicking with the error text.
pub fn load(rel: &str) -> Asset {
    let path = models_dir().join(rel);
    import(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts two floats agree to `tol`, printing both.
#[track_caller]
pub fn close(a: f32, b: f32, tol: f32) {
    assert!(
        (a - b).abs() <= tol,
        "{a} vs {b} differ by {} > {tol}",
        (a - b).abs()
    );
}

use base64::Engine;
use serde_json::{Value, json};

/// A small valid skinned, morphed, animated glTF: JSON plus its binary buffer.
///
/// Nodes: 0 `root` (children [1]), 1 `tip`, 2 `body` (mesh 0, skin 0); scene 0 = [0, 2].
/// Buffer views, one per accessor, in this order: 0 POSITION (3 × VEC3 f32), 1 JOINTS_0
/// (u16), 2 WEIGHTS_0 (f32), 3 indices (u16), 4 morph POSITION deltas, 5 inverse bind
/// matrices (2 × MAT4), 6 key times [0, 1], 7 rotation keys (2 × VEC4).
pub struct Doc {
    /// The glTF JSON (its buffer 0 has no uri).
    pub json: Value,
    /// Buffer 0.
    pub bin: Vec<u8>,
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub fn base() -> Doc {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: Vec<u8>| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}));
        bin.extend(bytes);
    };
    push(f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
    push(
        [0u16, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect(),
    );
    push(f32s(&[
        0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
    ]));
    push([0u16, 1, 2].iter().flat_map(|x| x.to_le_bytes()).collect());
    push(f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]));
    let id = glam::Mat4::IDENTITY.to_cols_array();
    let ib1 = glam::Mat4::from_translation(glam::Vec3::new(0.0, -1.0, 0.0)).to_cols_array();
    push(f32s(&[id, ib1].concat()));
    push(f32s(&[0.0, 1.0]));
    push(f32s(&[
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.707_106_77,
        0.707_106_77,
    ]));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let json = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"name": "root", "children": [1], "translation": [0.0, 1.0, 0.0]},
            {"name": "tip", "translation": [0.0, 1.0, 0.0]},
            {"name": "body", "mesh": 0, "skin": 0}
        ],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2},
            "indices": 3, "material": 0,
            "targets": [{"POSITION": 4}]
        }], "weights": [0.25]}],
        "materials": [{"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 0.25, 1.0]}}],
        "skins": [{"joints": [0, 1], "inverseBindMatrices": 5}],
        "animations": [{"name": "bend", "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}],
                        "samplers": [{"input": 6, "output": 7}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 5, "componentType": 5126, "count": 2, "type": "MAT4"},
            {"bufferView": 6, "componentType": 5126, "count": 2, "type": "SCALAR"},
            {"bufferView": 7, "componentType": 5126, "count": 2, "type": "VEC4"}
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}]
    });
    Doc { json, bin }
}

/// Byte offset of buffer view `v` in [`Doc::bin`].
pub fn view_offset(doc: &Doc, v: usize) -> usize {
    doc.json["bufferViews"][v]["byteOffset"]
        .as_u64()
        .unwrap_or(0) as usize
}

/// The document as GLB.
pub fn to_glb(doc: &Doc) -> Vec<u8> {
    let json = serde_json::to_vec(&doc.json).expect("json");
    puppetry_gltf::glb_join(&json, Some(&doc.bin)).expect("GLB size")
}

/// The document as `.gltf` JSON with buffer 0 in a base64 `data:` URI (unless the JSON
/// already gives buffer 0 a uri).
pub fn to_gltf(doc: &Doc) -> Vec<u8> {
    let mut json = doc.json.clone();
    if json["buffers"][0].get("uri").is_none() {
        let b64 = base64::engine::general_purpose::STANDARD.encode(&doc.bin);
        json["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{b64}"));
    }
    serde_json::to_vec_pretty(&json).expect("json")
}

/// With `PUPPETRY_GLTF_CORPUS_OUT=DIR`, every case is also written there (fuzz seeds).
pub fn save(kind: &str, bytes: &[u8]) {
    if let Some(dir) = std::env::var_os("PUPPETRY_GLTF_CORPUS_OUT") {
        let dir = PathBuf::from(dir);
        let _ = std::fs::create_dir_all(&dir);
        let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        });
        let _ = std::fs::write(dir.join(format!("{kind}-{hash:016x}")), bytes);
    }
}

/// Overwrites a float in the buffer.
pub fn poke(d: &mut Doc, view: usize, index: usize, v: f32) {
    let at = view_offset(d, view) + 4 * index;
    d.bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// Appends `bytes` to the buffer as a new buffer view; returns its index.
pub fn push_view(d: &mut Doc, bytes: &[u8]) -> usize {
    while !d.bin.len().is_multiple_of(4) {
        d.bin.push(0);
    }
    let views = d.json["bufferViews"].as_array_mut().expect("bufferViews");
    views.push(json!({"buffer": 0, "byteOffset": d.bin.len(), "byteLength": bytes.len()}));
    let index = views.len() - 1;
    d.bin.extend_from_slice(bytes);
    while !d.bin.len().is_multiple_of(4) {
        d.bin.push(0);
    }
    d.json["buffers"][0]["byteLength"] = json!(d.bin.len());
    index
}

/// Appends an accessor; returns its index.
pub fn push_accessor(d: &mut Doc, accessor: Value) -> usize {
    let list = d.json["accessors"].as_array_mut().expect("accessors");
    list.push(accessor);
    list.len() - 1
}

/// A `width × height` image encoded as PNG or JPEG, pixels from `f(x, y)`.
pub fn encode_image(
    width: u32,
    height: u32,
    format: image::ImageFormat,
    f: impl Fn(u32, u32) -> [u8; 4],
) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(width, height, |x, y| image::Rgba(f(x, y)));
    let mut out = std::io::Cursor::new(Vec::new());
    if format == image::ImageFormat::Jpeg {
        image::DynamicImage::ImageRgba8(img)
            .to_rgb8()
            .write_to(&mut out, format)
            .expect("encode");
    } else {
        img.write_to(&mut out, format).expect("encode");
    }
    out.into_inner()
}
