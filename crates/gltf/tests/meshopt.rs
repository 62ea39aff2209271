//! EXT_meshopt_compression / KHR_meshopt_compression: the base model with every view
//! compressed by meshoptimizer's own encoders imports exactly like the original; every
//! broken extension object, stream and fallback reference is a clean error naming the
//! file and the buffer view; the filters decode as the spec's Appendix B says.

mod common;

use common::{Doc, base, save, to_glb, to_gltf};
use puppetry_gltf::meshopt::{
    MeshoptError, MeshoptExtension, MeshoptFilter, MeshoptLayout, MeshoptMode, decode,
};
use puppetry_gltf::{Asset, ImportOptions, WarningCode, import_slice};
use serde_json::{Value, json};
use std::path::Path;

const NAME: &str = "meshopt/case.glb";

fn options() -> ImportOptions {
    ImportOptions {
        max_decoded_bytes: 64 << 20,
        ..ImportOptions::default()
    }
}

/// Encodes `bytes` (elements of `N` bytes) with meshoptimizer's attribute encoder.
fn encode_attributes<const N: usize>(bytes: &[u8], version: Option<i32>) -> Vec<u8> {
    let elems: Vec<[u8; N]> = bytes
        .chunks_exact(N)
        .map(|c| c.try_into().expect("chunk"))
        .collect();
    ::meshopt::encode_vertex_buffer_level(&elems, 2, version).expect("encode")
}

/// Compresses every view of `doc` the way gltfpack lays a file out: the compressed bytes
/// become buffer 0 (the GLB chunk), the original bytes a fallback buffer 1 without uri.
/// Attribute streams use `version` (0 or 1).
fn compress(doc: &Doc, ext: &str, version: i32) -> Doc {
    let mut json = doc.json.clone();
    let mut bin: Vec<u8> = Vec::new();
    let views = json["bufferViews"].as_array_mut().expect("views");
    // (view, stride, mode) of the base model's views, in order.
    let layout: [(usize, &str); 8] = [
        (12, "ATTRIBUTES"),
        (8, "ATTRIBUTES"),
        (16, "ATTRIBUTES"),
        (2, "TRIANGLES"),
        (12, "ATTRIBUTES"),
        (64, "ATTRIBUTES"),
        (4, "ATTRIBUTES"),
        (16, "ATTRIBUTES"),
    ];
    for (i, v) in views.iter_mut().enumerate() {
        let (stride, mode) = layout[i];
        let off = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = v["byteLength"].as_u64().expect("len") as usize;
        let raw = &doc.bin[off..off + len];
        let encoded = match (mode, stride) {
            ("TRIANGLES", _) => {
                let idx: Vec<u32> = raw
                    .chunks_exact(2)
                    .map(|c| u32::from(u16::from_le_bytes([c[0], c[1]])))
                    .collect();
                ::meshopt::encode_index_buffer(&idx, 3).expect("encode")
            }
            (_, 4) => encode_attributes::<4>(raw, Some(version)),
            (_, 8) => encode_attributes::<8>(raw, Some(version)),
            (_, 12) => encode_attributes::<12>(raw, Some(version)),
            (_, 16) => encode_attributes::<16>(raw, Some(version)),
            (_, 64) => encode_attributes::<64>(raw, Some(version)),
            _ => unreachable!(),
        };
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        v["buffer"] = json!(1);
        v["extensions"] = json!({ ext: {
            "buffer": 0, "byteOffset": bin.len(), "byteLength": encoded.len(),
            "byteStride": stride, "count": len / stride, "mode": mode
        }});
        bin.extend_from_slice(&encoded);
    }
    json["buffers"] = json!([
        {"byteLength": bin.len()},
        {"byteLength": doc.bin.len(), "extensions": {ext: {"fallback": true}}}
    ]);
    json["extensionsUsed"] = json!([ext]);
    json["extensionsRequired"] = json!([ext]);
    Doc { json, bin }
}

fn import(bytes: &[u8]) -> Asset {
    import_slice(bytes, None, Path::new(NAME), &options()).unwrap_or_else(|e| panic!("{e}"))
}

/// Everything import decodes from buffers, for comparing two imports.
fn decoded_data(a: &Asset) -> String {
    format!(
        "{:?}\n{:?}\n{:?}",
        a.meshes,
        a.skins,
        a.clips.iter().map(|c| &c.rotations).collect::<Vec<_>>()
    )
}

#[test]
fn compressed_base_imports_exactly_like_the_original() {
    let original = import(&to_glb(&base()));
    for (ext, version) in [
        ("EXT_meshopt_compression", 0),
        ("KHR_meshopt_compression", 0),
        ("KHR_meshopt_compression", 1),
    ] {
        let doc = compress(&base(), ext, version);
        for bytes in [to_glb(&doc), to_gltf(&doc)] {
            save("ok", &bytes);
            let a = import(&bytes);
            assert_eq!(
                decoded_data(&a),
                decoded_data(&original),
                "{ext} v{version}"
            );
            assert!(a.warnings.is_empty(), "{:?}", a.warnings);
            assert_eq!(a.compressed_views.len(), 8);
            let c = &a.compressed_views[0];
            assert_eq!(c.view, 0);
            assert_eq!(c.decoded_bytes, 36);
            assert_eq!(c.layout.mode, MeshoptMode::Attributes);
            assert_eq!(c.layout.byte_stride, 12);
            assert_eq!(
                c.stored_bytes,
                doc.json["bufferViews"][0]["extensions"][ext]["byteLength"]
                    .as_u64()
                    .unwrap()
            );
            assert_eq!(c.used_by, vec!["mesh 0 \"\" primitive 0 POSITION"]);
            assert_eq!(a.compressed_views[3].layout.mode, MeshoptMode::Triangles);
            assert_eq!(
                a.compressed_views[3].used_by,
                vec!["mesh 0 \"\" primitive 0 indices"]
            );
            assert_eq!(
                a.compressed_views[5].used_by,
                vec!["skin 0 inverseBindMatrices"]
            );
            assert_eq!(
                a.compressed_views[7].used_by,
                vec!["animation 0 sampler 0 output"]
            );
        }
    }
}

#[test]
fn a_fallback_buffer_is_never_read() {
    // The fallback buffer names a file that does not exist: it must not be opened.
    let mut doc = compress(&base(), "EXT_meshopt_compression", 0);
    doc.json["buffers"][1]["uri"] = json!("missing-fallback.bin");
    let dir = std::env::temp_dir();
    let a = import_slice(&to_glb(&doc), Some(&dir), Path::new(NAME), &options())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.meshes[0].primitives[0].positions.len(), 3);
}

#[test]
fn a_version_1_stream_in_ext_is_decoded_with_a_warning() {
    let doc = compress(&base(), "EXT_meshopt_compression", 1);
    let a = import(&to_glb(&doc));
    assert_eq!(decoded_data(&a), decoded_data(&import(&to_glb(&base()))));
    let w: Vec<_> = a
        .warnings
        .iter()
        .filter(|w| w.code == WarningCode::MeshoptVersion1InExt)
        .collect();
    // Seven attribute views (the indices are not an attribute stream).
    assert_eq!(w.len(), 7, "{:?}", a.warnings);
    assert_eq!(
        w[0].pointer,
        "/bufferViews/0/extensions/EXT_meshopt_compression"
    );
}

fn ext_of(d: &mut Doc, view: usize) -> &mut Value {
    &mut d.json["bufferViews"][view]["extensions"]["EXT_meshopt_compression"]
}

#[track_caller]
fn expect_err(doc: &Doc, pointer: &str, needles: &[&str]) {
    let bytes = to_glb(doc);
    save("err", &bytes);
    let e = match import_slice(&bytes, None, Path::new(NAME), &options()) {
        Ok(_) => panic!("a broken file imported (expected {needles:?})"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{NAME}: ")),
        "file not named: {msg}"
    );
    assert_eq!(e.pointer, pointer, "pointer of: {msg}");
    for n in needles {
        assert!(msg.contains(n), "{msg:?} does not say {n:?}");
    }
}

const EXT_PTR: &str = "/bufferViews/0/extensions/EXT_meshopt_compression";

type Mutation = fn(&mut Doc);

/// (name, mutation of the EXT-compressed base, pointer, words the message must hold).
const CASES: &[(&str, Mutation, &str, &[&str])] = &[
    (
        "parent byteLength is not count × byteStride",
        |d| ext_of(d, 0)["count"] = json!(4),
        EXT_PTR,
        &["count 4 × byteStride 12 = 48 bytes, but the bufferView's byteLength is 36"],
    ),
    (
        "attribute stride not a multiple of 4",
        |d| {
            ext_of(d, 0)["byteStride"] = json!(6);
            ext_of(d, 0)["count"] = json!(6);
        },
        EXT_PTR,
        &[
            "bufferView 0 (EXT_meshopt_compression)",
            "byteStride 6 is not allowed for ATTRIBUTES (must be a multiple of 4 in 4..=256)",
        ],
    ),
    (
        "attribute stride above 256",
        |d| {
            ext_of(d, 5)["byteStride"] = json!(260);
        },
        "/bufferViews/5/extensions/EXT_meshopt_compression",
        &["byteStride 260 is not allowed for ATTRIBUTES"],
    ),
    (
        "triangle count not a multiple of 3",
        |d| {
            ext_of(d, 3)["byteStride"] = json!(4);
            ext_of(d, 3)["count"] = json!(1);
            d.json["bufferViews"][3]["byteLength"] = json!(4);
        },
        "/bufferViews/3/extensions/EXT_meshopt_compression",
        &["TRIANGLES count 1 is not a multiple of 3"],
    ),
    (
        "index stride 1",
        |d| {
            ext_of(d, 3)["byteStride"] = json!(1);
            ext_of(d, 3)["mode"] = json!("INDICES");
        },
        "/bufferViews/3/extensions/EXT_meshopt_compression",
        &["byteStride 1 is not allowed for INDICES (must be 2 or 4)"],
    ),
    (
        "a filter on indices",
        |d| ext_of(d, 3)["filter"] = json!("OCTAHEDRAL"),
        "/bufferViews/3/extensions/EXT_meshopt_compression",
        &["filter OCTAHEDRAL is not allowed with mode TRIANGLES"],
    ),
    (
        "quaternion filter on a 16-byte stride",
        |d| ext_of(d, 7)["filter"] = json!("QUATERNION"),
        "/bufferViews/7/extensions/EXT_meshopt_compression",
        &["byteStride 16 is not allowed for QUATERNION (must be 8)"],
    ),
    (
        "octahedral filter on a 12-byte stride",
        |d| ext_of(d, 0)["filter"] = json!("OCTAHEDRAL"),
        EXT_PTR,
        &["byteStride 12 is not allowed for OCTAHEDRAL (must be 4 or 8)"],
    ),
    (
        "COLOR is KHR only",
        |d| {
            ext_of(d, 1)["filter"] = json!("COLOR");
        },
        "/bufferViews/1/extensions/EXT_meshopt_compression",
        &["filter COLOR is not defined by EXT_meshopt_compression"],
    ),
    (
        "unknown mode",
        |d| ext_of(d, 0)["mode"] = json!("VERTICES"),
        "/bufferViews/0/extensions/EXT_meshopt_compression/mode",
        &["mode \"VERTICES\" is not ATTRIBUTES, TRIANGLES or INDICES"],
    ),
    (
        "unknown filter",
        |d| ext_of(d, 0)["filter"] = json!("ZSTD"),
        "/bufferViews/0/extensions/EXT_meshopt_compression/filter",
        &["filter \"ZSTD\" is not NONE"],
    ),
    (
        "count 0",
        |d| {
            ext_of(d, 0)["count"] = json!(0);
            d.json["bufferViews"][0]["byteLength"] = json!(0);
        },
        EXT_PTR,
        &["count 0 (must be at least 1)"],
    ),
    (
        "truncated attribute stream",
        |d| {
            let n = ext_of(d, 0)["byteLength"].as_u64().unwrap();
            ext_of(d, 0)["byteLength"] = json!(n - 8);
        },
        EXT_PTR,
        &[
            "bufferView 0 (EXT_meshopt_compression): ATTRIBUTES data cannot be decoded",
            "meshoptimizer code",
        ],
    ),
    (
        "attribute stream with a bad header",
        |d| {
            let at = ext_of(d, 0)["byteOffset"].as_u64().unwrap() as usize;
            d.bin[at] = 0x55;
        },
        EXT_PTR,
        &["ATTRIBUTES data cannot be decoded: unknown header or version (meshoptimizer code -1)"],
    ),
    (
        "index stream with a bad header",
        |d| {
            let at = ext_of(d, 3)["byteOffset"].as_u64().unwrap() as usize;
            d.bin[at] = 0x00;
        },
        "/bufferViews/3/extensions/EXT_meshopt_compression",
        &["TRIANGLES data cannot be decoded: unknown header or version"],
    ),
    (
        "a billion elements from a few bytes: refused before allocating",
        |d| {
            ext_of(d, 0)["count"] = json!(1_000_000_000u64);
            ext_of(d, 0)["byteStride"] = json!(12);
            d.json["bufferViews"][0]["byteLength"] = json!(12_000_000_000u64);
            d.json["buffers"][1]["byteLength"] = json!(12_000_000_000u64);
        },
        "/bufferViews/0/extensions/EXT_meshopt_compression/count",
        &["decoding needs", "more than the limit of 67108864 bytes"],
    ),
    (
        "a million indices from a few bytes: refused before allocating",
        |d| {
            ext_of(d, 3)["count"] = json!(3_000_000u64);
            ext_of(d, 3)["byteStride"] = json!(4);
            d.json["bufferViews"][3]["byteLength"] = json!(12_000_000u64);
            d.json["buffers"][1]["byteLength"] = json!(13_000_000u64);
        },
        "/bufferViews/3/extensions/EXT_meshopt_compression",
        &[
            "TRIANGLES data has",
            "fewer than the 1000017 that 3000000 elements need at least",
        ],
    ),
    (
        "compressed range past its buffer",
        |d| ext_of(d, 0)["byteOffset"] = json!(1_000_000),
        EXT_PTR,
        &[
            "byteOffset 1000000 + byteLength",
            "is past the end of buffer 0",
        ],
    ),
    (
        "parent range past the fallback's byteLength",
        |d| d.json["buffers"][1]["byteLength"] = json!(8),
        "/bufferViews/0",
        &["byteOffset 0 + byteLength 36 is past the end of buffer 1 (8 bytes)"],
    ),
    (
        "compressed data in the fallback buffer",
        |d| ext_of(d, 0)["buffer"] = json!(1),
        "/bufferViews/0/extensions/EXT_meshopt_compression/buffer",
        &["compressed data in buffer 1, which is a fallback or placeholder buffer with no data"],
    ),
    (
        "compressed data in a buffer that does not exist",
        |d| ext_of(d, 0)["buffer"] = json!(7),
        "/bufferViews/0/extensions/EXT_meshopt_compression/buffer",
        &["buffer 7 does not exist (the file has 2)"],
    ),
    (
        "a plain view reading the fallback buffer",
        |d| {
            d.json["bufferViews"][0]
                .as_object_mut()
                .unwrap()
                .remove("extensions");
        },
        "/bufferViews/0/buffer",
        &["buffer 1 is a meshopt fallback or placeholder buffer with no data to read"],
    ),
    (
        "parent byteStride differs (EXT)",
        |d| d.json["bufferViews"][0]["byteStride"] = json!(16),
        "/bufferViews/0/extensions/EXT_meshopt_compression/byteStride",
        &["byteStride 12 differs from the bufferView's byteStride 16"],
    ),
    (
        "both extensions on one view",
        |d| {
            let e = ext_of(d, 0).clone();
            d.json["bufferViews"][0]["extensions"]["KHR_meshopt_compression"] = e;
        },
        "/bufferViews/0/extensions",
        &["both EXT_meshopt_compression and KHR_meshopt_compression"],
    ),
];

#[test]
fn broken_compressed_views_are_clean_errors() {
    for (name, mutate, pointer, needles) in CASES {
        let mut doc = compress(&base(), "EXT_meshopt_compression", 0);
        mutate(&mut doc);
        eprintln!("case: {name}");
        expect_err(&doc, pointer, needles);
    }
}

#[test]
fn a_buffer_without_uri_past_buffer_0_is_still_an_error_without_meshopt() {
    let mut doc = base();
    doc.json["buffers"] = json!([{"byteLength": doc.bin.len()}, {"byteLength": 4}]);
    let Err(e) = import_slice(&to_glb(&doc), None, Path::new(NAME), &options()) else {
        panic!("a buffer without uri past buffer 0 imported");
    };
    assert_eq!(e.pointer, "/buffers/1");
    assert!(e.to_string().contains("buffer has no uri"), "{e}");
}

// ---- filters against the spec (Appendix B), through `meshopt::decode` ----

fn layout(filter: MeshoptFilter, stride: u64, count: u64) -> MeshoptLayout {
    MeshoptLayout {
        extension: MeshoptExtension::Khr,
        mode: MeshoptMode::Attributes,
        filter,
        count,
        byte_stride: stride,
    }
}

/// `raw` (the filter's input) through the attribute codec and the filter.
fn filtered(filter: MeshoptFilter, stride: usize, raw: &[u8]) -> Vec<u8> {
    let encoded = match stride {
        4 => encode_attributes::<4>(raw, Some(1)),
        8 => encode_attributes::<8>(raw, Some(1)),
        _ => unreachable!(),
    };
    let l = layout(filter, stride as u64, (raw.len() / stride) as u64);
    decode(&l, &encoded, 1 << 20)
        .unwrap_or_else(|e| panic!("{e}"))
        .as_bytes()
        .to_vec()
}

fn round(x: f32) -> i32 {
    x.round() as i32 // halfway away from zero, as the spec's round()
}

/// Appendix B, filter 1, for N-bit components (`max` = INTN_MAX).
fn spec_oct(input: [i32; 4], max: f32) -> [i32; 4] {
    let one = input[2] as f32;
    let mut x = input[0] as f32 / one;
    let mut y = input[1] as f32 / one;
    let z = 1.0 - x.abs() - y.abs();
    let t = z.min(0.0);
    x -= t.copysign(x);
    y -= t.copysign(y);
    let len = (x * x + y * y + z * z).sqrt();
    [
        round(x / len * max),
        round(y / len * max),
        round(z / len * max),
        input[3],
    ]
}

#[track_caller]
fn within_one(got: &[i32], want: &[i32], what: &str) {
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= 1, "{what}: got {got:?}, spec {want:?}");
    }
}

#[test]
fn octahedral_matches_the_spec_for_8_and_16_bit_components_and_every_k() {
    // 8-bit: K from 2 to 8, a sweep of x, y in -max..=max.
    let mut raw8 = Vec::new();
    let mut inputs8 = Vec::new();
    for k in 2..=8 {
        let max = (1i32 << (k - 1)) - 1;
        for x in -max..=max {
            for y in [-max, -max / 2, 0, max / 3, max] {
                let input = [x, y, max, (x * 7 + y) & 0x7f];
                inputs8.push(input);
                raw8.extend(input.iter().map(|&c| c as i8 as u8));
            }
        }
    }
    let out = filtered(MeshoptFilter::Octahedral, 4, &raw8);
    for (i, input) in inputs8.iter().enumerate() {
        let got: Vec<i32> = out[i * 4..i * 4 + 4]
            .iter()
            .map(|&b| b as i8 as i32)
            .collect();
        within_one(&got, &spec_oct(*input, 127.0), &format!("8-bit {input:?}"));
        assert_eq!(got[3], input[3], "w passes through");
    }
    let mut raw16 = Vec::new();
    let mut inputs16 = Vec::new();
    for k in [9, 12, 16] {
        let max = (1i32 << (k - 1)) - 1;
        for s in 0..=40 {
            let x = -max + s * (2 * max) / 40;
            for y in [-max, 0, max / 5, max] {
                let input = [x, y, max, -1234];
                inputs16.push(input);
                raw16.extend(input.iter().flat_map(|&c| (c as i16).to_le_bytes()));
            }
        }
    }
    let out = filtered(MeshoptFilter::Octahedral, 8, &raw16);
    for (i, input) in inputs16.iter().enumerate() {
        let got: Vec<i32> = out[i * 8..i * 8 + 8]
            .chunks_exact(2)
            .map(|c| i16::from_le_bytes([c[0], c[1]]) as i32)
            .collect();
        within_one(
            &got,
            &spec_oct(*input, 32767.0),
            &format!("16-bit {input:?}"),
        );
    }
}

/// Appendix B, filter 2.
fn spec_quat(input: [i32; 4]) -> [i32; 4] {
    let range = 1.0 / 2f32.sqrt();
    let one = (input[3] | 3) as f32;
    let x = input[0] as f32 / one * range;
    let y = input[1] as f32 / one * range;
    let z = input[2] as f32 / one * range;
    let w = (1.0 - x * x - y * y - z * z).max(0.0).sqrt();
    let maxcomp = (input[3] & 3) as usize;
    let mut out = [0; 4];
    out[(maxcomp + 1) % 4] = round(x * 32767.0);
    out[(maxcomp + 2) % 4] = round(y * 32767.0);
    out[(maxcomp + 3) % 4] = round(z * 32767.0);
    out[maxcomp] = round(w * 32767.0);
    out
}

#[test]
fn quaternion_matches_the_spec_for_every_k_and_largest_component() {
    let mut raw = Vec::new();
    let mut inputs = Vec::new();
    for k in [4, 8, 12, 16] {
        let max = (1i32 << (k - 1)) - 1;
        for maxcomp in 0..4 {
            for s in 0..=20 {
                // Components of a unit quaternion's smaller three, scaled by sqrt(2):
                // within -max..=max and with x² + y² + z² <= 1 after scaling back.
                let x = -max + s * (2 * max) / 20;
                let y = max / 3 - s * max / 40;
                let z = -max / 4;
                let input = [x / 2, y / 2, z / 2, (max & !3) | maxcomp];
                inputs.push(input);
                raw.extend(input.iter().flat_map(|&c| (c as i16).to_le_bytes()));
            }
        }
    }
    let out = filtered(MeshoptFilter::Quaternion, 8, &raw);
    for (i, input) in inputs.iter().enumerate() {
        let got: Vec<i32> = out[i * 8..i * 8 + 8]
            .chunks_exact(2)
            .map(|c| i16::from_le_bytes([c[0], c[1]]) as i32)
            .collect();
        within_one(&got, &spec_quat(*input), &format!("{input:?}"));
    }
}

#[test]
fn exponential_decodes_exactly_as_the_spec() {
    let mut raw = Vec::new();
    let mut want = Vec::new();
    for e in [-100i32, -24, -10, -1, 0, 1, 7, 23, 100] {
        for m in [-(1i32 << 23), -12345, -1, 0, 1, 3, 4095, (1 << 23) - 1] {
            let input = (e << 24) | (m & 0x00ff_ffff);
            raw.extend(input.to_le_bytes());
            want.push(2f64.powi(e) as f32 * m as f32);
        }
    }
    // Two components per element (stride 8): the filter works per 32-bit value.
    let out = filtered(MeshoptFilter::Exponential, 8, &raw);
    for (i, w) in want.iter().enumerate() {
        let got = f32::from_le_bytes(out[i * 4..i * 4 + 4].try_into().unwrap());
        assert_eq!(
            got.to_bits(),
            w.to_bits(),
            "value {i}: got {got:e}, spec {w:e}"
        );
    }
}

/// Appendix B, filter 4 (`max` = INTN_MAX of the unsigned output).
fn spec_color(input: [i32; 4], max: f32) -> [i32; 4] {
    let msb = 31 - (input[3] as u32).leading_zeros() as i32;
    let scale = (1 << (msb + 1)) - 1;
    let (y, co, cg) = (input[0], input[1], input[2]);
    let r = y + co - cg;
    let g = y + cg;
    let b = y - co - cg;
    let mut a = input[3] & (scale >> 1);
    a = (a << 1) | (a & 1);
    let ss = max / scale as f32;
    [
        round(r as f32 * ss),
        round(g as f32 * ss),
        round(b as f32 * ss),
        round(a as f32 * ss),
    ]
}

#[test]
fn color_matches_the_spec_for_8_bit_components() {
    // K = 8: a sweep of Y, Co, Cg whose RGB stays in 0..=255 (the encoder's guarantee),
    // alpha as 7 bits with bit 7 set.
    let mut raw = Vec::new();
    let mut inputs = Vec::new();
    for y in (0i32..=255).step_by(15) {
        for co in (-128..=127).step_by(17) {
            for cg in (-128..=127).step_by(13) {
                let (r, g, b) = (y + co - cg, y + cg, y - co - cg);
                if [r, g, b].iter().any(|c| !(0..=255).contains(c)) {
                    continue;
                }
                let a = (y + co).rem_euclid(128);
                let input = [y, co, cg, 0x80 | a];
                inputs.push(input);
                raw.extend([y as u8, co as i8 as u8, cg as i8 as u8, (0x80 | a) as u8]);
            }
        }
    }
    assert!(inputs.len() > 200, "{} colours", inputs.len());
    let out = filtered(MeshoptFilter::Color, 4, &raw);
    for (i, input) in inputs.iter().enumerate() {
        let got: Vec<i32> = out[i * 4..i * 4 + 4]
            .iter()
            .map(|&b| i32::from(b))
            .collect();
        within_one(&got, &spec_color(*input, 255.0), &format!("{input:?}"));
    }
}

#[test]
fn decode_checks_layout_and_size_before_allocating() {
    let l = layout(MeshoptFilter::None, 4, u64::MAX / 2);
    assert!(matches!(
        decode(&l, &[0xa0; 64], 1 << 20),
        Err(MeshoptError::TooLarge { .. })
    ));
    let l = layout(MeshoptFilter::None, 4, 1 << 40);
    assert_eq!(
        decode(&l, &[0xa0; 64], 1 << 20)
            .err()
            .map(|e| e.to_string()),
        Some(
            "count 1099511627776 × byteStride 4 = 4398046511104 decoded bytes, more than the 1048576 allowed"
                .to_owned()
        )
    );
    let mut l = layout(MeshoptFilter::None, 2, 3);
    l.mode = MeshoptMode::Triangles;
    assert!(matches!(
        decode(&l, &[0xe1], 1 << 20),
        Err(MeshoptError::TooShort { needed: 18, .. })
    ));
    // Every byte value as a one-byte to 64-byte stream: errors, never a panic.
    for len in [1usize, 2, 17, 33, 64] {
        for first in 0..=255u8 {
            let mut data = vec![0u8; len];
            data[0] = first;
            for mode in [
                MeshoptMode::Attributes,
                MeshoptMode::Triangles,
                MeshoptMode::Indices,
            ] {
                let stride = if mode == MeshoptMode::Attributes {
                    8
                } else {
                    4
                };
                let l = MeshoptLayout {
                    mode,
                    ..layout(MeshoptFilter::None, stride, 3)
                };
                let _ = decode(&l, &data, 1 << 20);
            }
        }
    }
}
