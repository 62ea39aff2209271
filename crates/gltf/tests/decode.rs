//! Accessor decoding the sample models do not reach: normalized integers by the spec's
//! formulas, two JOINTS/WEIGHTS sets merged, strided views, quantized animation outputs,
//! missing inverse bind matrices, default-less samplers and scenes.

mod common;

use common::{Doc, to_glb, to_gltf};
use glam::{Mat4, Quat, Vec3};
use puppetry_anim::Interpolation;
use puppetry_gltf::{Filter, ImportOptions, Wrap, import_slice};
use puppetry_rig::JointIndex;
use serde_json::{Value, json};
use std::path::Path;

/// Builds buffer views and accessors one at a time.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn accessor(
        &mut self,
        bytes: &[u8],
        component: u32,
        kind: &str,
        count: usize,
        normalized: bool,
        stride: Option<usize>,
    ) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(s) = stride {
            view["byteStride"] = json!(s);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(view);
        self.accessors.push(json!({
            "bufferView": self.views.len() - 1, "componentType": component, "type": kind,
            "count": count, "normalized": normalized
        }));
        self.accessors.len() - 1
    }

    fn finish(mut self, mut json: Value) -> Doc {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        json["bufferViews"] = Value::Array(self.views);
        json["accessors"] = Value::Array(self.accessors);
        json["buffers"] = json!([{"byteLength": self.bin.len()}]);
        json["asset"] = json!({"version": "2.0"});
        Doc {
            json,
            bin: self.bin,
        }
    }
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn import(doc: &Doc) -> puppetry_gltf::Asset {
    let bytes = to_glb(doc);
    let a = import_slice(
        &bytes,
        None,
        Path::new("decode.glb"),
        &ImportOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // The .gltf form with a data URI decodes identically.
    let b = import_slice(
        &to_gltf(doc),
        None,
        Path::new("decode.gltf"),
        &ImportOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(format!("{:?}", a.meshes), format!("{:?}", b.meshes));
    a
}

#[test]
fn normalized_integers_follow_the_spec_formulas() {
    let mut b = Builder::default();
    // Two vertices. Positions as unnormalized u16 (KHR_mesh_quantization), padded to 8
    // bytes per element by a stride.
    let pos: Vec<u8> = [1u16, 2, 3, 0, 65535, 0, 7, 0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let p = b.accessor(&pos, 5123, "VEC3", 2, false, Some(8));
    // NORMAL as normalized i8: -128 clamps to -1, 127 is 1; stride 4.
    let n = b.accessor(
        &[0x80, 0, 127, 0, 0, 64, 0xC0, 0],
        5120,
        "VEC3",
        2,
        true,
        Some(4),
    );
    // TEXCOORD_0 as normalized u8 and TEXCOORD_1 as normalized u16.
    let uv0 = b.accessor(
        &[0, 255, 9, 9, 51, 102, 9, 9],
        5121,
        "VEC2",
        2,
        true,
        Some(4),
    );
    let uv1: Vec<u8> = [0u16, 65535, 13107, 32768]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let uv1 = b.accessor(&uv1, 5123, "VEC2", 2, true, None);
    // COLOR_0 as normalized u8 RGB (alpha becomes 1).
    let col = b.accessor(
        &[255, 0, 51, 0, 0, 255, 102, 0],
        5121,
        "VEC3",
        2,
        true,
        Some(4),
    );
    let mut doc = b.finish(json!({
        "extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1, "COLOR_0": col}}]}]
    }));
    doc.json["scenes"] = json!([{"nodes": [0]}]);
    let a = import(&doc);
    let prim = &a.meshes[0].primitives[0];
    assert_eq!(
        prim.positions,
        vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(65535.0, 0.0, 7.0)]
    );
    let nrm = prim.normals.as_ref().expect("normals");
    assert_eq!(nrm[0], Vec3::new(-1.0, 0.0, 1.0));
    assert_eq!(nrm[1], Vec3::new(0.0, 64.0 / 127.0, -64.0 / 127.0));
    let uv0 = prim.uvs[0].as_ref().expect("uv0");
    assert_eq!(uv0[0], glam::Vec2::new(0.0, 1.0));
    assert_eq!(uv0[1], glam::Vec2::new(0.2, 0.4));
    let uv1 = prim.uvs[1].as_ref().expect("uv1");
    assert_eq!(uv1[0], glam::Vec2::new(0.0, 1.0));
    assert_eq!(uv1[1], glam::Vec2::new(0.2, 32768.0 / 65535.0));
    let c = prim.colors.as_ref().expect("colors");
    assert_eq!(c[0], glam::Vec4::new(1.0, 0.0, 0.2, 1.0));
    assert_eq!(c[1], glam::Vec4::new(0.0, 1.0, 0.4, 1.0));
    assert_eq!(a.scene, 0);
}

#[test]
fn two_influence_sets_merge_into_eight_slots() {
    let mut b = Builder::default();
    let p = b.accessor(&f32s(&[0.0; 6]), 5126, "VEC3", 2, false, None);
    // JOINTS_0 as u8, JOINTS_1 as u16; WEIGHTS_0 normalized u8, WEIGHTS_1 float.
    let j0 = b.accessor(&[0, 1, 2, 3, 4, 5, 6, 7], 5121, "VEC4", 2, false, None);
    let j1: Vec<u8> = [8u16, 9, 10, 11, 300, 13, 14, 15]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let j1 = b.accessor(&j1, 5123, "VEC4", 2, false, None);
    let w0 = b.accessor(&[51, 51, 51, 51, 255, 0, 0, 0], 5121, "VEC4", 2, true, None);
    let w1 = b.accessor(
        &f32s(&[0.1, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        5126,
        "VEC4",
        2,
        false,
        None,
    );
    let doc = b.finish(json!({
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "JOINTS_0": j0, "JOINTS_1": j1, "WEIGHTS_0": w0, "WEIGHTS_1": w1}}]}]
    }));
    let a = import(&doc);
    // No scenes: every parentless node is a root.
    assert_eq!(a.skeleton.len(), 1);
    assert!(a.scenes.is_empty());
    let inf = a.meshes[0].primitives[0]
        .influences
        .as_ref()
        .expect("influences");
    assert_eq!(inf.per_vertex, 8);
    assert_eq!(inf.vertex_count(), 2);
    assert_eq!(
        inf.joints,
        vec![0, 1, 2, 3, 8, 9, 10, 11, 4, 5, 6, 7, 300, 13, 14, 15]
    );
    assert_eq!(&inf.weights[..8], &[0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0.0, 0.0]);
    assert_eq!(&inf.weights[8..], &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(inf.max_used(), 6);
}

#[test]
fn quantized_rotation_keys_and_missing_inverse_binds() {
    let mut b = Builder::default();
    let p = b.accessor(&f32s(&[0.0; 3]), 5126, "VEC3", 1, false, None);
    let j = b.accessor(&[0, 1, 0, 0], 5121, "VEC4", 1, false, None);
    let w = b.accessor(&f32s(&[0.5, 0.5, 0.0, 0.0]), 5126, "VEC4", 1, false, None);
    let t = b.accessor(&f32s(&[0.0, 0.5, 1.0]), 5126, "SCALAR", 3, false, None);
    // Rotation keys as normalized i16: identity, 90° about z (0, 0, 23170, 23170), and a
    // non-unit key (0, 0, 0, 16384) that renormalizes to identity.
    let r: Vec<u8> = [0i16, 0, 0, 32767, 0, 0, 23170, 23170, 0, 0, 0, 16384]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let r = b.accessor(&r, 5122, "VEC4", 3, true, None);
    // Translation keys as unnormalized i8 (KHR_mesh_quantization allows it), STEP.
    let tr = b.accessor(
        &[1, 2, 3, 0xFF, 0, 0, 0, 0, 4],
        5120,
        "VEC3",
        3,
        false,
        None,
    );
    let doc = b.finish(json!({
        "scene": 0,
        "scenes": [{"name": "only", "nodes": [0, 2]}],
        "nodes": [{"name": "a", "children": [1]}, {"name": "b", "matrix": [2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 2.0, 3.0, 1.0]},
                  {"mesh": 0, "skin": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "JOINTS_0": j, "WEIGHTS_0": w}}]}],
        "skins": [{"joints": [0, 1]}],
        "samplers": [{"magFilter": 9728, "minFilter": 9986, "wrapS": 33071, "wrapT": 33648}],
        "animations": [{"channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                                     {"sampler": 1, "target": {"node": 0, "path": "translation"}},
                                     {"sampler": 1, "target": {"path": "translation"}},
                                     {"sampler": 1, "target": {"node": 0, "path": "pointer"}}],
                        "samplers": [{"input": t, "output": r}, {"input": t, "output": tr, "interpolation": "STEP"}]}]
    }));
    let a = import(&doc);
    assert_eq!(a.scenes[0].name, "only");
    let skin = &a.skins[0];
    assert_eq!(skin.inverse_bind, vec![Mat4::IDENTITY; 2]);
    let rest = a.skeleton.rest_pose()[1];
    assert_eq!(
        (rest.translation, rest.scale),
        (Vec3::new(1.0, 2.0, 3.0), Vec3::splat(2.0))
    );
    let clip = &a.clips[0];
    // Channels without a node or with an unknown path are dropped.
    assert_eq!(clip.channel_count(), 2);
    let rot = &clip.rotations[0];
    assert_eq!(rot.joint, JointIndex(1));
    assert_eq!(rot.values[0], Quat::IDENTITY);
    let q90 = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    assert!(rot.values[1].abs_diff_eq(q90, 1e-6), "{}", rot.values[1]);
    assert_eq!(rot.values[2], Quat::IDENTITY);
    let tr = &clip.translations[0];
    assert_eq!(tr.interpolation, Interpolation::Step);
    assert_eq!(
        tr.values,
        vec![
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 4.0)
        ]
    );
    assert_eq!(clip.duration, 1.0);
}

#[test]
fn samplers_map_filters_and_wraps() {
    // Uses the base model plus a PNG made here, referenced from a bufferView.
    let mut doc = common::base();
    let mut png = Vec::new();
    let img = image::RgbaImage::from_fn(3, 2, |x, y| {
        image::Rgba([x as u8 * 80, y as u8 * 200, 7, 255])
    });
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png");
    while !doc.bin.len().is_multiple_of(4) {
        doc.bin.push(0);
    }
    let at = doc.bin.len();
    doc.bin.extend_from_slice(&png);
    doc.json["buffers"][0]["byteLength"] = json!(doc.bin.len());
    let views = doc.json["bufferViews"].as_array_mut().expect("views");
    views.push(json!({"buffer": 0, "byteOffset": at, "byteLength": png.len()}));
    let view = views.len() - 1;
    doc.json["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    doc.json["samplers"] =
        json!([{"magFilter": 9728, "minFilter": 9986, "wrapS": 33071, "wrapT": 33648}]);
    doc.json["textures"] = json!([{"source": 0, "sampler": 0}, {"source": 0}]);
    doc.json["materials"][0]["normalTexture"] = json!({"index": 1, "scale": 0.5, "texCoord": 1});
    doc.json["materials"][0]["occlusionTexture"] = json!({"index": 0, "strength": 0.25});
    doc.json["materials"][0]["emissiveFactor"] = json!([0.5, 0.25, 1.0]);
    doc.json["materials"][0]["extensions"] =
        json!({"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}});
    doc.json["materials"][0]["alphaMode"] = json!("MASK");
    doc.json["materials"][0]["doubleSided"] = json!(true);
    let a = import(&doc);
    let t = &a.textures[0];
    assert_eq!(
        (t.sampler.mag, t.sampler.min, t.sampler.mipmap),
        (Filter::Nearest, Filter::Nearest, Some(Filter::Linear))
    );
    assert_eq!(
        (t.sampler.wrap_s, t.sampler.wrap_t),
        (Wrap::ClampToEdge, Wrap::MirroredRepeat)
    );
    assert_eq!(a.textures[1].sampler, puppetry_gltf::Sampler::default());
    let im = &a.images[0];
    assert_eq!((im.width, im.height), (3, 2));
    assert_eq!(&im.rgba8[4 * 4..4 * 5], &[80, 200, 7, 255], "pixel (1, 1)");
    let m = &a.materials[0];
    assert_eq!(m.emissive, Vec3::new(2.0, 1.0, 4.0));
    assert_eq!(m.alpha_mode, puppetry_gltf::AlphaMode::Mask(0.5));
    assert!(m.double_sided);
    let n = m.normal_texture.expect("normal");
    assert_eq!((n.texture, n.tex_coord, n.scale), (1, 1, 0.5));
    assert_eq!(m.occlusion_texture.expect("occlusion").scale, 0.25);
    assert_eq!(m.base_color, glam::Vec4::new(1.0, 0.5, 0.25, 1.0));
}
