//! Helpers shared by the picture tests that run the built binary on models and
//! environments they write themselves (tests/environment_cli.rs, tests/material_layers.rs):
//! running `puppetry`, temporary folders, Radiance HDR files, a 1 m quad with any material,
//! and reading back the centre pixel in linear light.
//!
//! Each test binary uses a subset of these.
#![allow(dead_code)]

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run puppetry")
}

/// A fresh folder under the system's temporary directory, per test process and `name`.
pub fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-pic-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[track_caller]
pub fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[track_caller]
pub fn bad_input(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{err}");
    assert!(
        err.contains(needle),
        "stderr does not say {needle:?}:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// A flat (uncompressed) Radiance HDR of `w`×`h` pixels, every one `rgbe`.
pub fn write_hdr(path: &Path, w: u32, h: u32, rgbe: [u8; 4]) {
    write_hdr_with(path, w, h, |_, _| rgbe);
}

/// A flat Radiance HDR whose pixel (x, y) is `rgbe(x, y)`.
pub fn write_hdr_with(path: &Path, w: u32, h: u32, rgbe: impl Fn(u32, u32) -> [u8; 4]) {
    let mut bytes = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            bytes.extend_from_slice(&rgbe(x, y));
        }
    }
    std::fs::write(path, bytes).expect("write hdr");
}

/// A 64×32 map of two halves: radiance 0.5 where u < 0.5 (the half towards -Z in three.js's
/// layout, behind a quad seen from the front), 0 where u ≥ 0.5 (towards +Z).
pub fn write_halves_hdr(path: &Path) {
    write_hdr_with(path, 64, 32, |x, _| {
        if x < 32 {
            [128, 128, 128, 128]
        } else {
            [0, 0, 0, 0]
        }
    });
}

/// The glTF document of a 1 m quad facing +Z (normals +Z, tangents +X, UVs with u along +X
/// and v down) drawn with `material`, its buffer at `uri`; the caller may add to it.
/// Returns the document and the buffer's bytes.
pub fn quad_doc(uri: &str, material: Value) -> (Value, Vec<u8>) {
    let f32s = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let mut bin = f32s(&[
        -0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.5, 0.5, 0.0, -0.5, 0.5, 0.0,
    ]);
    bin.extend(f32s(&[0.0, 0.0, 1.0].repeat(4)));
    bin.extend(f32s(&[1.0, 0.0, 0.0, 1.0].repeat(4)));
    bin.extend(f32s(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]));
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TANGENT": 2,
            "TEXCOORD_0": 3}, "indices": 4, "material": 0}]}],
        "materials": [material],
        "buffers": [{"byteLength": bin.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 64},
            {"buffer": 0, "byteOffset": 160, "byteLength": 32},
            {"buffer": 0, "byteOffset": 192, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}]
    });
    (doc, bin)
}

/// Writes `doc` to `path` (a .gltf) and `bin` beside it as `path` with `.bin`.
pub fn write_gltf(path: &Path, doc: &Value, bin: &[u8]) {
    std::fs::write(path.with_extension("bin"), bin).expect("write bin");
    std::fs::write(path, serde_json::to_vec(doc).expect("json")).expect("write gltf");
}

/// The buffer file name `quad_doc` should refer to for a model at `path`.
pub fn bin_name(path: &Path) -> String {
    path.with_extension("bin")
        .file_name()
        .and_then(|n| n.to_str())
        .expect("utf-8 name")
        .to_owned()
}

/// A 1 m quad facing +Z with the metallic-roughness `material` JSON, as a .gltf.
pub fn quad_with(path: &Path, material: Value) {
    let (doc, bin) = quad_doc(&bin_name(path), material);
    write_gltf(path, &doc, &bin);
}

/// A 1 m quad facing +Z with one plain material, as a .gltf with a buffer beside it.
pub fn quad(path: &Path, base: [f32; 4], metallic: f32, roughness: f32) {
    quad_with(
        path,
        json!({"pbrMetallicRoughness": {"baseColorFactor": base,
            "metallicFactor": metallic, "roughnessFactor": roughness}}),
    );
}

/// sRGB-encoded 8-bit value to linear.
pub fn linear(v: u8) -> f32 {
    let v = f32::from(v) / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Renders `model` at `size` from the front with no tone curve and no floor, plus
/// `extra` (which picks the lights), into `png`.
pub fn render_front(model: &Path, size: &str, extra: &[&str], png: &Path) {
    let mut args = vec![
        "render",
        model.to_str().expect("utf-8"),
        "--size",
        size,
        "--camera",
        "front",
        "--tone-mapping",
        "none",
        "--floor",
        "off",
        "-o",
        png.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    ok(&puppetry(&args));
}

/// Renders `model` 32×32 from the front with no direct lights, no tone curve and no
/// floor, plus `extra`, into `png`; returns the centre pixel in linear RGB.
pub fn centre(model: &Path, extra: &[&str], png: &Path) -> [f32; 3] {
    let mut args = vec!["--lights", "none"];
    args.extend_from_slice(extra);
    render_front(model, "32x32", &args, png);
    let img = image::open(png).expect("png").to_rgba8();
    let p = img.get_pixel(16, 16);
    [0, 1, 2].map(|c| linear(p[c]))
}
