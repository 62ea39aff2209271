//! Meshopt-compressed models (EXT_meshopt_compression, KHR_meshopt_compression with
//! KHR_mesh_quantization, made by gltfpack: `tests/fixtures/compressed/README.md`) through
//! the command line: each poses within its quantization's error of the original, renders
//! within a mean FLIP error of 0.02 of it, `info` lists its compressed views, and a corrupt stream is an
//! error naming the file and the buffer view (exit 2). The render test needs a GPU adapter
//! (lavapipe here).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run puppetry")
}

#[track_caller]
fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("utf-8")
}

fn original(rel: &str) -> String {
    format!("../shared/models/{rel}")
}

fn fixture(name: &str) -> String {
    format!("tests/fixtures/compressed/{name}")
}

/// (original under shared/models, compressed fixture).
const CASES: &[(&str, &str)] = &[
    ("CesiumMan/CesiumMan.glb", "CesiumMan.khr.glb"),
    ("Fox/Fox.glb", "Fox.khr.glb"),
    ("RiggedFigure/RiggedFigure.glb", "RiggedFigure.ext.glb"),
    ("RiggedSimple/RiggedSimple.glb", "RiggedSimple.ext.glb"),
    ("RiggedSimple/RiggedSimple.glb", "RiggedSimple.fallback.glb"),
    (
        "AnimatedMorphCube/AnimatedMorphCube.glb",
        "AnimatedMorphCube.khr.glb",
    ),
    ("CesiumMan/CesiumMan.glb", "CesiumMan.draco.glb"),
    ("Fox/Fox.glb", "Fox.draco.glb"),
    (
        "RiggedSimple/RiggedSimple.glb",
        "RiggedSimple.draco-sequential.glb",
    ),
    ("CesiumMan/CesiumMan.glb", "CesiumMan.etc1s.glb"),
    ("Fox/Fox.glb", "Fox.uastc.glb"),
];

/// Largest pose difference accepted, as a fraction of the posed model's bounding-box
/// diagonal. gltfpack's defaults quantize positions to 14 bits of the mesh's extent
/// (≤ 3e-5 of the diagonal), normals to 8 bits, rotations to 12 bits per component (about
/// 2.4e-4 rad, moving a point a diagonal away by as much) and morph deltas to 8..16 bits;
/// errors add up along a joint chain. Measured worst: 8.4e-4 (AnimatedMorphCube's 8-bit
/// deltas), 4.3e-4 (CesiumMan). A joint rotated by 0.2° more than the original fails.
const POSE_TOLERANCE: f64 = 2e-3;

fn pose(model: &str, time: f32) -> Value {
    let t = time.to_string();
    let out = puppetry(&["pose", model, "--clip", "0", "--time", &t, "--json"]);
    serde_json::from_str(&ok(&out)).expect("pose json")
}

fn positions(p: &Value) -> Vec<[f64; 3]> {
    p["primitives"]
        .as_array()
        .expect("primitives")
        .iter()
        .flat_map(|prim| prim["positions"].as_array().expect("positions").iter())
        .map(|v| {
            let c = v.as_array().expect("xyz");
            [0, 1, 2].map(|i| c[i].as_f64().expect("number"))
        })
        .collect()
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The farthest any point of `a` is from its nearest point of `b`. gltfpack reorders and
/// deduplicates vertices, so positions are compared as point sets, both ways.
fn one_way(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .map(|p| b.iter().map(|q| dist(p, q)).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max)
}

fn diagonal(points: &[[f64; 3]]) -> f64 {
    let lo = [0, 1, 2].map(|i| points.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1, 2].map(|i| {
        points
            .iter()
            .map(|p| p[i])
            .fold(f64::NEG_INFINITY, f64::max)
    });
    dist(&lo, &hi)
}

/// Named nodes' world translations (gltfpack keeps the names with `-kn`).
fn named_translations(p: &Value) -> Vec<(String, [f64; 3])> {
    p["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .filter_map(|n| {
            let name = n["name"].as_str()?;
            let w = n["world"].as_array()?;
            (!name.is_empty()).then(|| {
                (
                    name.to_owned(),
                    [12, 13, 14].map(|i| w[i].as_f64().expect("number")),
                )
            })
        })
        .collect()
}

#[test]
fn compressed_models_pose_within_their_quantization_error() {
    for (orig, comp) in CASES {
        for time in [0.0, 0.5, 1.0] {
            let a = pose(&original(orig), time);
            let b = pose(&fixture(comp), time);
            let (pa, pb) = (positions(&a), positions(&b));
            let diag = diagonal(&pa);
            assert!(diag > 0.0 && !pb.is_empty(), "{comp}: no geometry");
            let err = one_way(&pa, &pb).max(one_way(&pb, &pa)) / diag;
            assert!(
                err <= POSE_TOLERANCE,
                "{comp} at {time} s: skinned positions differ by {err:.2e} of the diagonal"
            );
            let ja = named_translations(&a);
            let jb = named_translations(&b);
            let mut matched = 0;
            for (name, pos) in &ja {
                if let Some((_, q)) = jb.iter().find(|(n, _)| n == name) {
                    matched += 1;
                    let e = dist(pos, q) / diag;
                    assert!(
                        e <= POSE_TOLERANCE,
                        "{comp} at {time} s: node {name:?} moved by {e:.2e} of the diagonal"
                    );
                }
            }
            assert_eq!(matched, ja.len(), "{comp}: a named node is missing");
        }
    }
}

#[test]
fn a_clip_that_differs_is_caught_by_the_pose_comparison() {
    // The same comparison between two times of one clip fails: the tolerance is tight
    // enough to see motion.
    let a = positions(&pose(&original("CesiumMan/CesiumMan.glb"), 0.5));
    let b = positions(&pose(&fixture("CesiumMan.khr.glb"), 0.55));
    let err = one_way(&a, &b).max(one_way(&b, &a)) / diagonal(&a);
    assert!(err > POSE_TOLERANCE, "{err:.2e}");
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-compressed-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn render(model: &str, png: &Path) -> image::RgbaImage {
    let out = puppetry(&[
        "render",
        model,
        "--clip",
        "0",
        "--time",
        "0.5",
        "--size",
        "160x160",
        "--floor",
        "off",
        "--output",
        png.to_str().expect("utf-8"),
    ]);
    ok(&out);
    image::open(png).expect("png").to_rgba8()
}

#[test]
fn compressed_models_render_within_mean_flip_0_02_of_the_original() {
    let dir = temp("render");
    for (orig, comp) in [
        CASES[0], CASES[1], CASES[2], CASES[5], CASES[6], CASES[7], CASES[9], CASES[10],
    ] {
        let a = render(&original(orig), &dir.join(format!("{comp}.original.png")));
        let b = render(&fixture(comp), &dir.join(format!("{comp}.png")));
        let c = puppetry_regress::compare(&b, &a, puppetry_regress::Thresholds::default())
            .expect("compare");
        eprintln!("{comp}: {}", c.summary());
        // The mean FLIP error over the picture is the criterion. The character's own
        // pixels are held to 0.03: quantization (14-bit positions, 12-bit UVs) moves
        // silhouette and texture-seam pixels by a fraction of a pixel, which FLIP sees
        // as a few bright spots (CesiumMan: foreground mean 0.020..0.023, whole 0.0026).
        assert!(
            c.whole.mean <= 0.02 && c.foreground.mean <= 0.03,
            "{comp}: {}",
            c.summary()
        );
        assert!(c.foreground.pixels > 500, "{comp}: nothing drawn");
    }
}

#[test]
fn info_lists_compressed_views_with_stored_and_decoded_sizes() {
    let out = puppetry(&["info", &fixture("RiggedSimple.ext.glb"), "--json"]);
    let v: Value = serde_json::from_str(&ok(&out)).expect("json");
    let c = &v["compression"];
    let views = c["views"].as_array().expect("views");
    assert_eq!(views.len(), 8);
    assert_eq!(c["stored_bytes"], 2122);
    assert_eq!(c["decoded_bytes"], 5056);
    let idx = &views[4];
    assert_eq!(idx["extension"], "EXT_meshopt_compression");
    assert_eq!(idx["mode"], "TRIANGLES");
    assert_eq!(idx["count"], 564);
    assert_eq!(idx["byte_stride"], 2);
    assert_eq!(idx["stored_bytes"], 221);
    assert_eq!(idx["decoded_bytes"], 1128);
    assert_eq!(idx["meshes"], serde_json::json!([0]));
    assert_eq!(idx["used_by"][0], "mesh 0 \"\" primitive 0 indices");

    let text = ok(&puppetry(&["info", &fixture("RiggedSimple.ext.glb")]));
    assert!(
        text.contains(
            "compressed (EXT_meshopt_compression): 5 buffer views, 1489 bytes stored, 4328 decoded"
        ),
        "{text}"
    );
    assert!(
        text.contains("compressed buffer views (8): 2122 bytes stored, 5056 decoded (2.38x)"),
        "{text}"
    );
    assert!(
        text.contains("view 4: EXT_meshopt_compression TRIANGLES NONE, 564 x 2 B, 221 -> 1128 bytes: mesh 0 \"\" primitive 0 indices"),
        "{text}"
    );
    // Filters and KHR's version-1 streams show up as such.
    let text = ok(&puppetry(&["info", &fixture("CesiumMan.khr.glb")]));
    for needle in [
        "KHR_meshopt_compression ATTRIBUTES OCTAHEDRAL",
        "QUATERNION",
        "EXPONENTIAL",
    ] {
        assert!(text.contains(needle), "{needle} not in:\n{text}");
    }
    // An uncompressed file has no compression section.
    let text = ok(&puppetry(&[
        "info",
        &original("RiggedSimple/RiggedSimple.glb"),
    ]));
    assert!(!text.contains("compressed"), "{text}");
}

#[test]
fn a_corrupt_stream_exits_2_naming_the_file_and_the_buffer_view() {
    let bytes = std::fs::read(root().join(fixture("RiggedSimple.ext.glb"))).expect("fixture");
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().expect("len")) as usize;
    let doc: Value = serde_json::from_slice(&bytes[20..20 + json_len]).expect("json");
    let bin = 20 + json_len + 8;
    let ext = &doc["bufferViews"][2]["extensions"]["EXT_meshopt_compression"];
    let at = bin + ext["byteOffset"].as_u64().expect("offset") as usize;
    let mut broken = bytes.clone();
    broken[at] = 0x55; // not an attribute header
    let dir = temp("corrupt");
    let path = dir.join("corrupt.glb");
    std::fs::write(&path, &broken).expect("write");
    for cmd in ["info", "pose"] {
        let out = puppetry(&[cmd, path.to_str().expect("utf-8")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert!(err.contains("corrupt.glb"), "{err}");
        assert!(
            err.contains("/bufferViews/2/extensions/EXT_meshopt_compression: bufferView 2 (EXT_meshopt_compression): ATTRIBUTES data cannot be decoded: unknown header or version"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// The GLB's JSON chunk and the offset of its BIN chunk's data.
fn glb_parts(bytes: &[u8]) -> (Value, usize) {
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().expect("len")) as usize;
    let doc: Value = serde_json::from_slice(&bytes[20..20 + json_len]).expect("json");
    (doc, 20 + json_len + 8)
}

/// `doc` and `bin` (the BIN chunk's data) as a GLB.
fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    puppetry_session::gltf::glb_join(&serde_json::to_vec(doc).expect("json"), Some(bin))
        .expect("size")
}

#[test]
fn info_lists_draco_primitives_with_stored_and_decoded_sizes() {
    let out = puppetry(&["info", &fixture("CesiumMan.draco.glb"), "--json"]);
    let v: Value = serde_json::from_str(&ok(&out)).expect("json");
    let d = &v["compression"]["draco"];
    assert_eq!(d.as_array().map(Vec::len), Some(1), "{d}");
    let p = &d[0];
    assert_eq!(p["extension"], "KHR_draco_mesh_compression");
    assert_eq!(
        (p["mesh"].as_u64(), p["primitive"].as_u64()),
        (Some(0), Some(0))
    );
    assert_eq!(p["points"], 3572);
    assert_eq!(p["faces"], 14016 / 3);
    assert_eq!(
        p["attributes"],
        serde_json::json!(["JOINTS_0", "NORMAL", "POSITION", "TEXCOORD_0", "WEIGHTS_0"])
    );
    // 3572 × (8 joints + 12 normal + 12 position + 8 uv + 16 weights) + 14016 × 2 indices.
    assert_eq!(p["decoded_bytes"], 3572 * 56 + 14016 * 2);
    let stored = p["stored_bytes"].as_u64().expect("stored");
    assert!(stored > 1000 && stored < 3572 * 56 / 4, "{stored}");
    let text = ok(&puppetry(&["info", &fixture("CesiumMan.draco.glb")]));
    assert!(
        text.contains(&format!(
            "primitive 0 compressed (KHR_draco_mesh_compression): bufferView 3, {stored} bytes stored, 228064 decoded"
        )),
        "{text}"
    );
    assert!(
        text.contains("mesh 0 primitive 0: bufferView 3, 3572 points, 4672 triangles"),
        "{text}"
    );
}

#[test]
fn a_hostile_draco_primitive_exits_2_naming_the_file_and_what_is_wrong() {
    let bytes =
        std::fs::read(root().join(fixture("RiggedSimple.draco-sequential.glb"))).expect("fixture");
    let (doc, bin_at) = glb_parts(&bytes);
    let bin = &bytes[bin_at..];
    let ext = &doc["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
    let view = ext["bufferView"].as_u64().expect("view") as usize;
    let offset = doc["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0) as usize;
    let length = doc["bufferViews"][view]["byteLength"]
        .as_u64()
        .expect("len") as usize;
    let position = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("position") as usize;
    let dir = temp("hostile-draco");
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        {
            // The stream's body overwritten: it does not decode.
            let mut b = bin.to_vec();
            for x in &mut b[offset + 8..offset + length] {
                *x = 0xA5;
            }
            (
                "garbage",
                glb(&doc, &b),
                format!("Draco stream in bufferView {view}"),
            )
        },
        {
            // The stream cut to its first 12 bytes.
            let mut d = doc.clone();
            d["bufferViews"][view]["byteLength"] = serde_json::json!(12);
            (
                "truncated",
                glb(&d, bin),
                format!("Draco stream in bufferView {view}"),
            )
        },
        {
            // POSITION claims fewer points than the stream holds: refused before decoding more.
            let mut d = doc.clone();
            d["accessors"][position]["count"] = serde_json::json!(5);
            ("few points", glb(&d, bin), "Draco stream".to_owned())
        },
        {
            // An attribute id the stream does not have.
            let mut d = doc.clone();
            d["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]
                ["POSITION"] = serde_json::json!(77);
            (
                "unknown id",
                glb(&d, bin),
                "has no attribute with unique id 77 (for POSITION)".to_owned(),
            )
        },
        {
            // A POSITION accessor of the wrong type.
            let mut d = doc.clone();
            d["accessors"][position]["type"] = serde_json::json!("VEC2");
            ("wrong type", glb(&d, bin), "POSITION".to_owned())
        },
    ];
    for (what, file, needle) in cases {
        let path = dir.join(format!("{}.glb", what.replace(' ', "-")));
        std::fs::write(&path, &file).expect("write");
        for cmd in ["info", "pose"] {
            let out = puppetry(&[cmd, path.to_str().expect("utf-8")]);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{what}, {cmd}: {err}");
            assert!(
                err.contains(path.file_name().and_then(|n| n.to_str()).expect("name")),
                "{what}: {err}"
            );
            assert!(err.contains(&needle), "{what}: {needle:?} not in {err}");
            assert!(!err.contains("panicked"), "{what}: {err}");
        }
    }
}

#[test]
fn info_lists_ktx2_images_with_codec_levels_and_sizes() {
    let out = puppetry(&["info", &fixture("CesiumMan.etc1s.glb"), "--json"]);
    let v: Value = serde_json::from_str(&ok(&out)).expect("json");
    let im = &v["images"][0];
    assert_eq!(im["stored_format"], "KTX2 ETC1S (BasisLZ)");
    assert_eq!(
        (im["stored_width"].as_u64(), im["stored_levels"].as_u64()),
        (Some(1024), Some(11))
    );
    assert_eq!(
        (im["width"].as_u64(), im["decoded_bytes"].as_u64()),
        (Some(1024), Some(1024 * 1024 * 4))
    );
    let stored = im["stored_bytes"].as_u64().expect("stored");
    assert!(
        stored < 1024 * 1024 / 4,
        "ETC1S is under 2 bits a pixel: {stored}"
    );
    assert!(
        v["extensions_required"]
            .as_array()
            .expect("list")
            .iter()
            .any(|e| e == "KHR_texture_basisu"),
        "{v}"
    );
    let text = ok(&puppetry(&["info", &fixture("Fox.uastc.glb")]));
    assert!(
        text.contains("KTX2 UASTC (Zstandard) 1024×1024, 11 mip levels,"),
        "{text}"
    );
    assert!(text.contains("-> 1024×1024 RGBA8, 4194304 bytes"), "{text}");
    // The uncompressed original says PNG.
    let text = ok(&puppetry(&["info", &original("Fox/Fox.glb")]));
    assert!(text.contains("PNG 1024×1024"), "{text}");
}
