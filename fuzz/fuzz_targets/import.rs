//! Fuzz target: arbitrary bytes into the glTF importer, then the rest pose through
//! local→model, CPU skinning and morphing of every instanced primitive, and the result
//! through the GLB exporter and importer again. What import promises is asserted: finite
//! rest-pose world and joint matrices, images within `max_texture_dimension`, and warnings
//! with a JSON pointer and a message.
//!
//! Each input is tried twice: as given (GLB when it starts with the magic, else JSON), and
//! split at its first NUL byte into a JSON chunk and a BIN chunk of a well-formed GLB
//! container, so the fuzzer reaches the binary paths without having to get GLB framing right.
#![no_main]

use glam::{Mat4, Vec3, Vec4};
use libfuzzer_sys::fuzz_target;
use puppetry_gltf::{Asset, ImportOptions, export_glb, import_slice};
use puppetry_rig::local_to_model;
use puppetry_rig::skinning::{apply_morph, joint_matrices, skin};
use std::path::Path;

/// Images larger than this are downscaled at import (small, so that seeds reach it).
const MAX_TEXTURE: u32 = 64;

fn options() -> ImportOptions {
    ImportOptions {
        max_decoded_bytes: 32 << 20,
        // Small, so that the downscaling path runs on small seeds too.
        max_texture_dimension: MAX_TEXTURE,
        ..ImportOptions::default()
    }
}

fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |v: &[u8], with: u8| {
        let mut v = v.to_vec();
        while v.len() % 4 != 0 {
            v.push(with);
        }
        v
    };
    let (json, bin) = (pad(json, b' '), pad(bin, 0));
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Everything downstream of import must work on whatever import accepted.
fn exercise(asset: &Asset) {
    let n = asset.skeleton.len();
    let mut model = vec![Mat4::IDENTITY; n];
    local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut model);
    assert!(model.iter().all(|m| m.is_finite()), "import let a non-finite rest pose through");
    for w in &asset.warnings {
        assert!(w.pointer.starts_with('/') && !w.message.is_empty(), "malformed warning {w:?}");
    }
    for i in &asset.images {
        assert!(i.width <= MAX_TEXTURE && i.height <= MAX_TEXTURE, "image {}×{} kept", i.width, i.height);
        assert_eq!(i.rgba8.len(), i.width as usize * i.height as usize * 4);
    }
    for inst in &asset.instances {
        let mesh = &asset.meshes[inst.mesh];
        let weights = inst.weights.as_deref().unwrap_or(&mesh.weights);
        let matrices = inst.skin.map(|s| {
            let skin = &asset.skins[s];
            let mut m = vec![Mat4::IDENTITY; skin.joints.len()];
            joint_matrices(&model, &skin.joints, &skin.inverse_bind, &mut m);
            assert!(m.iter().all(|m| m.is_finite()), "import let a non-finite joint matrix through");
            m
        });
        for prim in &mesh.primitives {
            let count = prim.positions.len();
            let deltas: Vec<&[Vec3]> = prim.targets.iter().filter_map(|t| t.positions.as_deref()).collect();
            let mut morphed = vec![Vec3::ZERO; count];
            apply_morph(&prim.positions, &deltas, weights, &mut morphed);
            if let (Some(m), Some(inf)) = (&matrices, &prim.influences) {
                let mut out = vec![Vec3::ZERO; count];
                let mut out_n = prim.normals.as_ref().map(|v| vec![Vec3::ZERO; v.len()]);
                let mut out_t = prim.tangents.as_ref().map(|v| vec![Vec4::ZERO; v.len()]);
                skin(
                    m,
                    inf,
                    &morphed,
                    prim.normals.as_deref(),
                    prim.tangents.as_deref(),
                    &mut out,
                    out_n.as_deref_mut(),
                    out_t.as_deref_mut(),
                );
            }
            if let Some(ix) = &prim.indices {
                for &i in ix {
                    let _ = prim.positions[i as usize];
                }
            }
        }
    }
    if let Ok(bytes) = export_glb(asset, &asset.clips) {
        // What we write, we must read back.
        let again = import_slice(&bytes, None, Path::new("fuzz-export.glb"), &options());
        assert!(again.is_ok(), "exported GLB does not import: {}", again.err().map(|e| e.to_string()).unwrap_or_default());
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(asset) = import_slice(data, None, Path::new("fuzz.gltf"), &options()) {
        exercise(&asset);
    }
    if !data.starts_with(b"glTF") {
        let (json, bin) = match data.iter().position(|&b| b == 0) {
            Some(i) => (&data[..i], &data[i + 1..]),
            None => (data, &[][..]),
        };
        if let Ok(asset) = import_slice(&glb(json, bin), None, Path::new("fuzz.glb"), &options()) {
            exercise(&asset);
        }
    }
});
