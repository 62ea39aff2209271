//! A corpus of broken files, built here from a small valid model: each must give a clean
//! `Err` whose message names the file, the JSON pointer and the problem. Never a panic.

mod common;

use common::{Doc, base, poke, push_accessor, save, to_glb, to_gltf};
use puppetry_gltf::{ImportOptions, import_slice};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

const NAME: &str = "broken/case.glb";

fn options() -> ImportOptions {
    ImportOptions {
        max_decoded_bytes: 64 << 20,
        ..ImportOptions::default()
    }
}

/// Imports and returns the error, failing the test when the import succeeds.
#[track_caller]
fn error_of(bytes: &[u8], base_dir: Option<&Path>) -> puppetry_gltf::ImportError {
    match import_slice(bytes, base_dir, Path::new(NAME), &options()) {
        Ok(_) => panic!("a broken file imported"),
        Err(e) => e,
    }
}

#[track_caller]
fn expect_err(bytes: &[u8], base_dir: Option<&Path>, pointer: &str, needles: &[&str]) {
    let e = error_of(bytes, base_dir);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{NAME}: ")),
        "file not named: {msg}"
    );
    assert_eq!(e.pointer, pointer, "pointer of: {msg}");
    if !pointer.is_empty() {
        assert!(
            msg.contains(&format!(": {pointer}: ")),
            "pointer not in message: {msg}"
        );
    }
    for n in needles {
        assert!(msg.contains(n), "{msg:?} does not say {n:?}");
    }
    save("err", bytes);
}

#[test]
fn the_base_model_is_valid_in_both_containers() {
    for bytes in [to_glb(&base()), to_gltf(&base())] {
        save("ok", &bytes);
        let a = import_slice(&bytes, None, Path::new(NAME), &options())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.skeleton.len(), 3);
        assert_eq!(a.skins[0].joints.len(), 2);
        assert_eq!(a.meshes[0].primitives[0].positions.len(), 3);
        assert_eq!(a.meshes[0].weights, vec![0.25]);
        assert_eq!(a.clips[0].rotations[0].times, vec![0.0, 1.0]);
    }
}

type Mutation = fn(&mut Doc);

/// JSON-level breakages: (name, mutation, expected pointer, words the message must hold).
/// Each runs as GLB and as `.gltf` with a data URI.
const JSON_CASES: &[(&str, Mutation, &str, &[&str])] = &[
    (
        "lying accessor count",
        |d| d.json["accessors"][0]["count"] = json!(1_000_000),
        "/accessors/0",
        &["count 1000000 × stride 12 needs 12000000 bytes but bufferView 0 has 36"],
    ),
    (
        "accessor offset past the view",
        |d| d.json["accessors"][6]["byteOffset"] = json!(8),
        "/accessors/6",
        &["byteOffset 8 + count 2 × stride 4 needs 16 bytes but bufferView 6 has 8"],
    ),
    (
        "accessor offset overflows",
        |d| d.json["accessors"][0]["byteOffset"] = json!(u64::MAX - 3),
        "/accessors/0",
        &["more than 2^64"],
    ),
    (
        "stride overflow",
        |d| {
            d.json["bufferViews"][0]["byteStride"] = json!(252);
            d.json["accessors"][0]["count"] = json!(4_000_000_000u64)
        },
        "/accessors/0",
        &["count 4000000000 × stride 252", "bufferView 0 has 36"],
    ),
    (
        "stride too small",
        |d| d.json["bufferViews"][2]["byteStride"] = json!(8),
        "/bufferViews/2/byteStride",
        &["byteStride 8 is smaller than the 16-byte elements of accessor 2"],
    ),
    (
        "stride not a multiple of 4",
        |d| d.json["bufferViews"][0]["byteStride"] = json!(6),
        "/bufferViews/0/byteStride",
        &["byteStride 6"],
    ),
    (
        "view offset past the buffer",
        |d| d.json["bufferViews"][3]["byteOffset"] = json!(100_000),
        "/bufferViews/3",
        &["byteOffset 100000 + byteLength 6 is past the end of buffer 0"],
    ),
    (
        "view length past the buffer",
        |d| d.json["bufferViews"][7]["byteLength"] = json!(1u64 << 40),
        "/bufferViews/7",
        &["byteLength 1099511627776 is past the end of buffer 0"],
    ),
    (
        "buffer byteLength larger than the data",
        |d| d.json["buffers"][0]["byteLength"] = json!(1u64 << 33),
        "/buffers/0/byteLength",
        &["8589934592"],
    ),
    (
        "huge count without data",
        |d| {
            d.json["accessors"][0] = json!({"componentType": 5126, "count": 1_000_000_000u64, "type": "VEC3",
        "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5123}, "values": {"bufferView": 0}}})
        },
        "/accessors/0/count",
        &["more than the limit of 67108864 bytes"],
    ),
    (
        "count beyond 32 bits",
        |d| d.json["accessors"][4]["count"] = json!(1u64 << 40),
        "/accessors/4/count",
        &["count 1099511627776 is too large"],
    ),
    (
        "count zero",
        |d| d.json["accessors"][4]["count"] = json!(0),
        "/accessors/4/count",
        &["count 0"],
    ),
    (
        "wrong JSON type",
        |d| d.json["accessors"][3]["count"] = json!("three"),
        "/accessors/3/count",
        &["invalid JSON", "invalid type: string \"three\""],
    ),
    (
        "missing required field",
        |d| {
            if let Some(o) = d.json["skins"][0].as_object_mut() {
                o.remove("joints");
            }
        },
        "/skins/0",
        &["missing field `joints`"],
    ),
    (
        "bad componentType",
        |d| d.json["accessors"][1]["componentType"] = json!(5124),
        "/accessors/1/componentType",
        &["componentType 5124"],
    ),
    (
        "bad accessor type",
        |d| d.json["accessors"][0]["type"] = json!("VEC7"),
        "/accessors/0/type",
        &["\"VEC7\""],
    ),
    (
        "POSITION of the wrong type",
        |d| d.json["accessors"][0]["type"] = json!("VEC2"),
        "/meshes/0/primitives/0/attributes/POSITION",
        &["POSITION must be VEC3 but accessor 0 is VEC2"],
    ),
    (
        "normalized float",
        |d| d.json["accessors"][0]["normalized"] = json!(true),
        "/accessors/0/normalized",
        &["normalized is not allowed for FLOAT"],
    ),
    (
        "float joints",
        |d| d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(2),
        "/meshes/0/primitives/0/attributes/JOINTS_0",
        &[
            "JOINTS_0 must be unnormalized UNSIGNED_BYTE, unnormalized UNSIGNED_SHORT but accessor 2 is FLOAT",
        ],
    ),
    (
        "attribute count mismatch",
        |d| {
            d.json["accessors"][4]["count"] = json!(2);
            d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(4)
        },
        "/meshes/0/primitives/0/attributes/NORMAL",
        &["NORMAL has count 2 but POSITION has 3"],
    ),
    (
        "JOINTS without WEIGHTS",
        |d| {
            if let Some(o) = d.json["meshes"][0]["primitives"][0]["attributes"].as_object_mut() {
                o.remove("WEIGHTS_0");
            }
        },
        "/meshes/0/primitives/0/attributes",
        &["JOINTS sets [0] and WEIGHTS sets []"],
    ),
    (
        "cycle",
        |d| {
            d.json["nodes"][1]["children"] = json!([0]);
        },
        "/nodes/0/children",
        &["cycle through node 0"],
    ),
    (
        "own child",
        |d| {
            d.json["nodes"][2]["children"] = json!([2]);
        },
        "/nodes/2/children/0",
        &["node 2 is its own child"],
    ),
    (
        "two parents",
        |d| {
            d.json["nodes"][2]["children"] = json!([1]);
        },
        "/nodes/2/children/0",
        &["node 1 has two parents: node 0 and node 2"],
    ),
    (
        "scene root that is a child",
        |d| d.json["scenes"][0]["nodes"] = json!([0, 1, 2]),
        "/scenes/0/nodes/1",
        &["scene root node 1 is a child of node 0"],
    ),
    (
        "scene root listed twice",
        |d| d.json["scenes"][0]["nodes"] = json!([0, 2, 0]),
        "/scenes/0/nodes/2",
        &["node 0 is listed twice"],
    ),
    (
        "scene node out of range",
        |d| d.json["scenes"][0]["nodes"] = json!([0, 99]),
        "/scenes/0/nodes/1",
        &["node 99 does not exist (the file has 3)"],
    ),
    (
        "default scene out of range",
        |d| d.json["scene"] = json!(4),
        "/scene",
        &["scene 4 does not exist (the file has 1)"],
    ),
    (
        "child out of range",
        |d| d.json["nodes"][1]["children"] = json!([7]),
        "/nodes/1/children/0",
        &["node 7 does not exist"],
    ),
    (
        "mesh out of range",
        |d| d.json["nodes"][2]["mesh"] = json!(5),
        "/nodes/2/mesh",
        &["mesh 5 does not exist (the file has 1)"],
    ),
    (
        "skin out of range",
        |d| d.json["nodes"][2]["skin"] = json!(1),
        "/nodes/2/skin",
        &["skin 1 does not exist (the file has 1)"],
    ),
    (
        "accessor out of range",
        |d| d.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99),
        "/meshes/0/primitives/0/attributes/POSITION",
        &["accessor 99 does not exist (the file has 8)"],
    ),
    (
        "bufferView out of range",
        |d| d.json["accessors"][5]["bufferView"] = json!(42),
        "/accessors/5/bufferView",
        &["bufferView 42 does not exist"],
    ),
    (
        "buffer out of range",
        |d| d.json["bufferViews"][1]["buffer"] = json!(3),
        "/bufferViews/1/buffer",
        &["buffer 3 does not exist"],
    ),
    (
        "material out of range",
        |d| d.json["meshes"][0]["primitives"][0]["material"] = json!(2),
        "/meshes/0/primitives/0/material",
        &["material 2 does not exist (the file has 1)"],
    ),
    (
        "texture out of range",
        |d| d.json["materials"][0]["normalTexture"] = json!({"index": 0}),
        "/materials/0/normalTexture/index",
        &["texture 0 does not exist (the file has 0)"],
    ),
    (
        "skin joint out of range",
        |d| d.json["skins"][0]["joints"] = json!([0, 9]),
        "/skins/0/joints/1",
        &["node 9 does not exist"],
    ),
    (
        "skin joint outside the scene",
        |d| {
            d.json["scenes"][0]["nodes"] = json!([2]);
        },
        "/skins/0/joints/0",
        &["joint node 0 of skin 0 is not in scene 0"],
    ),
    (
        "vertex uses a joint the skin lacks",
        |d| d.json["skins"][0]["joints"] = json!([0]),
        "/meshes/0/primitives/0/attributes/JOINTS_0",
        &["skin joint 1 does not exist (the file has 1)"],
    ),
    (
        "too few inverse bind matrices",
        |d| d.json["accessors"][5]["count"] = json!(1),
        "/skins/0/inverseBindMatrices",
        &["accessor 5 has 1 matrices but the skin has 2 joints"],
    ),
    (
        "skinned mesh without influences",
        |d| {
            let a = &mut d.json["meshes"][0]["primitives"][0]["attributes"];
            if let Some(o) = a.as_object_mut() {
                o.remove("JOINTS_0");
                o.remove("WEIGHTS_0");
            }
        },
        "/meshes/0/primitives/0/attributes",
        &["is drawn with skin 0 but has no JOINTS_0/WEIGHTS_0"],
    ),
    (
        "index past the vertices",
        |d| {
            d.json["accessors"][3]["bufferView"] = json!(6);
            d.json["accessors"][3]["byteOffset"] = json!(2)
        },
        "/meshes/0/primitives/0/indices",
        &["index 2 is 16256, past the 3 vertices"],
    ),
    (
        "bad mode",
        |d| d.json["meshes"][0]["primitives"][0]["mode"] = json!(9),
        "/meshes/0/primitives/0/mode",
        &["mode 9"],
    ),
    (
        "mesh weights of the wrong length",
        |d| d.json["meshes"][0]["weights"] = json!([0.1, 0.2]),
        "/meshes/0/weights",
        &["2 weights but the primitives have 1 morph targets"],
    ),
    (
        "morph target count mismatch",
        |d| {
            if let Some(a) = d.json["accessors"].as_array_mut() {
                a.push(json!({"bufferView": 4, "componentType": 5126, "count": 2, "type": "VEC3"}));
            }
            d.json["meshes"][0]["primitives"][0]["targets"][0]["POSITION"] = json!(8)
        },
        "/meshes/0/primitives/0/targets/0/POSITION",
        &["POSITION has count 2 but POSITION has 3"],
    ),
    (
        "infinite translation",
        |d| d.json["nodes"][0]["translation"] = json!([0.0, 1e39, 0.0]),
        "/nodes/0/translation",
        &["not finite"],
    ),
    (
        "NaN matrix",
        |d| {
            d.json["nodes"][1]["matrix"] = json!([
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1e39, 0.0, 0.0, 0.0, 0.0, 1.0
            ])
        },
        "/nodes/1/matrix",
        &["matrix: value 10 (inf) is not finite"],
    ),
    (
        "projective matrix",
        |d| {
            d.json["nodes"][1]["matrix"] = json!([
                1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0
            ])
        },
        "/nodes/1/matrix",
        &["not affine"],
    ),
    (
        "zero rotation",
        |d| d.json["nodes"][1]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]),
        "/nodes/1/rotation",
        &["has length 0"],
    ),
    (
        "unsupported required extension",
        |d| {
            d.json["extensionsRequired"] =
                json!(["KHR_mesh_quantization", "KHR_materials_dispersion"]);
        },
        "/extensionsRequired/1",
        &["required extension KHR_materials_dispersion is not supported"],
    ),
    (
        "glTF 1.0",
        |d| d.json["asset"]["version"] = json!("1.0"),
        "/asset/version",
        &["\"1.0\" is not supported"],
    ),
    (
        "bad interpolation",
        |d| d.json["animations"][0]["samplers"][0]["interpolation"] = json!("SMOOTH"),
        "/animations/0/samplers/0/interpolation",
        &["\"SMOOTH\""],
    ),
    (
        "cubic spline without tangents",
        |d| d.json["animations"][0]["samplers"][0]["interpolation"] = json!("CUBICSPLINE"),
        "/animations/0/samplers/0/output",
        &["has 2 elements but 2 keys × 3 × width 1 need 6"],
    ),
    (
        "channel node out of range",
        |d| d.json["animations"][0]["channels"][0]["target"]["node"] = json!(30),
        "/animations/0/channels/0/target/node",
        &["node 30 does not exist"],
    ),
    (
        "channel sampler out of range",
        |d| d.json["animations"][0]["channels"][0]["sampler"] = json!(1),
        "/animations/0/channels/0/sampler",
        &["sampler 1 does not exist (the file has 1)"],
    ),
    (
        "weights channel without morph targets",
        |d| {
            d.json["animations"][0]["channels"][0]["target"] = json!({"node": 0, "path": "weights"})
        },
        "/animations/0/channels/0/target",
        &["has no mesh with morph targets"],
    ),
    (
        "rotation output of the wrong type",
        |d| d.json["animations"][0]["samplers"][0]["output"] = json!(6),
        "/animations/0/samplers/0/output",
        &["rotation must be VEC4 but accessor 6 is SCALAR"],
    ),
    (
        "sparse index out of range",
        |d| d.json["accessors"][4]["sparse"] = json!({"count": 1, "indices": {"bufferView": 6, "byteOffset": 4, "componentType": 5125}, "values": {"bufferView": 0}}),
        "/accessors/4/sparse/indices",
        &["sparse index 0 (1065353216) is past the accessor's count 3"],
    ),
    (
        "sparse count past the accessor",
        |d| d.json["accessors"][4]["sparse"] = json!({"count": 4, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 0}}),
        "/accessors/4/sparse/count",
        &["sparse count 4 is not in 1..=3"],
    ),
    (
        "sparse values past the view",
        |d| d.json["accessors"][4]["sparse"] = json!({"count": 3, "indices": {"bufferView": 3, "componentType": 5123}, "values": {"bufferView": 6}}),
        "/accessors/4/sparse/values",
        &["count 3 × 12 bytes is past the 8 bytes of bufferView 6"],
    ),
    (
        "sparse indices not increasing",
        |d| d.json["accessors"][4]["sparse"] = json!({"count": 3, "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 0}}),
        "/accessors/4/sparse/indices",
        &["sparse index 2 (0) is not greater than the one before"],
    ),
    (
        "image without data",
        |d| d.json["images"] = json!([{"name": "x"}]),
        "/images/0",
        &["neither uri nor bufferView"],
    ),
    (
        "image that is not an image",
        |d| d.json["images"] = json!([{"bufferView": 7, "mimeType": "image/png"}]),
        "/images/0",
        &["image cannot be decoded"],
    ),
    (
        "texture source out of range",
        |d| d.json["textures"] = json!([{"source": 3}]),
        "/textures/0/source",
        &["image 3 does not exist"],
    ),
    (
        "bad wrap mode",
        |d| {
            d.json["images"] = json!([]);
            d.json["samplers"] = json!([{"wrapS": 1}]);
            d.json["textures"] = json!([{"sampler": 0}]);
        },
        "/textures/0",
        &["texture has no source"],
    ),
    (
        "bad alpha mode",
        |d| d.json["materials"][0]["alphaMode"] = json!("CUTOUT"),
        "/materials/0/alphaMode",
        &["\"CUTOUT\""],
    ),
];

#[test]
fn json_level_breakage_is_reported_with_its_pointer() {
    let mut failed = Vec::new();
    for (name, mutate, pointer, needles) in JSON_CASES {
        for container in ["glb", "gltf"] {
            let mut d = base();
            mutate(&mut d);
            let bytes = if container == "glb" {
                to_glb(&d)
            } else {
                to_gltf(&d)
            };
            if std::panic::catch_unwind(|| expect_err(&bytes, None, pointer, needles)).is_err() {
                failed.push(format!("{name} ({container})"));
            }
        }
    }
    assert!(failed.is_empty(), "failed cases (see above): {failed:?}");
}

#[test]
fn non_finite_binary_values_are_rejected() {
    let cases: [(usize, usize, f32, &str, &str); 6] = [
        (
            0,
            4,
            f32::NAN,
            "/accessors/0",
            "POSITION: value 4 (NaN) is not finite",
        ),
        (
            6,
            1,
            f32::NAN,
            "/accessors/6",
            "animation input: value 1 (NaN) is not finite",
        ),
        (
            6,
            0,
            f32::INFINITY,
            "/accessors/6",
            "animation input: value 0 (inf) is not finite",
        ),
        (
            7,
            5,
            f32::NAN,
            "/accessors/7",
            "rotation: value 5 (NaN) is not finite",
        ),
        (
            5,
            17,
            f32::NEG_INFINITY,
            "/accessors/5",
            "inverseBindMatrices: value 17 (-inf) is not finite",
        ),
        (
            2,
            0,
            f32::NAN,
            "/accessors/2",
            "WEIGHTS_0: value 0 (NaN) is not finite",
        ),
    ];
    for (view, index, value, pointer, needle) in cases {
        let mut d = base();
        poke(&mut d, view, index, value);
        expect_err(&to_glb(&d), None, pointer, &[needle]);
    }
}

/// Finite values so large that the matrices composed from them overflow f32: an inverse
/// bind matrix scaled by 3e38 gave infinite joint matrices and NaN vertices.
#[test]
fn values_whose_composed_matrices_overflow_are_rejected() {
    let limit = "is larger in magnitude than 1e12; matrices composed from it would overflow";
    let mut d = base();
    poke(&mut d, 5, 0, 3e38);
    expect_err(
        &to_glb(&d),
        None,
        "/accessors/5",
        &["inverseBindMatrices of skin 0: value 0 (3e38)", limit],
    );
    let mut d = base();
    d.json["nodes"][0]["translation"] = json!([0.0, 1e13, 0.0]);
    expect_err(
        &to_glb(&d),
        None,
        "/nodes/0/translation",
        &["translation: value 1 (1e13)", limit],
    );
    let mut d = base();
    d.json["nodes"][1]["scale"] = json!([1.0, 1.0, -2e12]);
    expect_err(
        &to_glb(&d),
        None,
        "/nodes/1/scale",
        &["scale: value 2 (-2e12)"],
    );
    let mut d = base();
    d.json["nodes"][2]["matrix"] = json!([3e38, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    expect_err(
        &to_glb(&d),
        None,
        "/nodes/2/matrix",
        &["matrix: value 0 (3e38)"],
    );
    // A translation track: [1e20, 0, 0] at t = 0 (the morph deltas' view, read as keys).
    let mut d = base();
    poke(&mut d, 4, 0, 1e20);
    let keys = push_accessor(
        &mut d,
        json!({"bufferView": 4, "componentType": 5126, "count": 2, "type": "VEC3"}),
    );
    let anim = &mut d.json["animations"][0];
    anim["samplers"]
        .as_array_mut()
        .expect("samplers")
        .push(json!({"input": 6, "output": keys}));
    anim["channels"]
        .as_array_mut()
        .expect("channels")
        .push(json!({"sampler": 1, "target": {"node": 0, "path": "translation"}}));
    expect_err(
        &to_glb(&d),
        None,
        &format!("/accessors/{keys}"),
        &["translation: value 0 (1e20)", limit],
    );
}

/// Every value within the limit, but a hierarchy multiplies them past f32.
#[test]
fn rest_poses_whose_world_or_joint_matrices_overflow_are_rejected() {
    // Scales of 1e12 on four nested nodes: 1e48 at the fourth.
    let mut d = base();
    let nodes = d.json["nodes"].as_array_mut().expect("nodes");
    nodes[0]["scale"] = json!([1e12, 1e12, 1e12]);
    nodes[1]["scale"] = json!([1e12, 1e12, 1e12]);
    nodes[1]["children"] = json!([3]);
    nodes.push(json!({"name": "deep", "scale": [1e12, 1e12, 1e12], "children": [4]}));
    nodes.push(json!({"name": "deeper", "scale": [1e12, 1e12, 1e12]}));
    expect_err(
        &to_glb(&d),
        None,
        "/nodes/4",
        &["the rest-pose world matrix of node 4", "is not finite"],
    );
    // World 1e36 at joint node 3, times an inverse bind matrix scaled by 1e12.
    let mut d = base();
    let nodes = d.json["nodes"].as_array_mut().expect("nodes");
    nodes[0]["scale"] = json!([1e12, 1e12, 1e12]);
    nodes[1]["scale"] = json!([1e12, 1e12, 1e12]);
    nodes[1]["children"] = json!([3]);
    nodes.push(json!({"name": "deep", "scale": [1e12, 1e12, 1e12]}));
    d.json["skins"][0]["joints"] = json!([0, 3]);
    for diagonal in [16, 21, 26] {
        poke(&mut d, 5, diagonal, 1e12);
    }
    expect_err(
        &to_glb(&d),
        None,
        "/skins/0/inverseBindMatrices",
        &[
            "skin 0 joint 1 (node 3): the rest-pose joint matrix (world × inverse bind matrix 1)",
            "is not finite",
        ],
    );
}

#[test]
fn key_times_must_increase() {
    let mut d = base();
    poke(&mut d, 6, 1, 0.0);
    expect_err(
        &to_glb(&d),
        None,
        "/accessors/6",
        &["key 1 time 0 is not after key 0 time 0"],
    );
}

#[test]
fn glb_container_breakage() {
    let good = to_glb(&base());
    // Every truncation is an error, never a panic.
    for len in 0..good.len() {
        let e = error_of(&good[..len], None);
        assert!(e.to_string().starts_with(NAME), "{e}");
    }
    expect_err(&good[..7], None, "GLB header", &["file is 7 bytes"]);
    expect_err(&good[..3], None, "", &["not a glTF file"]);
    expect_err(
        &good[..11],
        None,
        "GLB header",
        &["file is 11 bytes, shorter than the 12-byte GLB header"],
    );
    expect_err(
        &good[..100],
        None,
        "GLB header",
        &[&format!(
            "header declares length {} but the file has 100 bytes",
            good.len()
        )],
    );

    let mut bad = good.clone();
    bad[3] = b'X';
    expect_err(&bad, None, "", &["neither GLB magic"]);
    let mut bad = good.clone();
    bad[4] = 1;
    expect_err(
        &bad,
        None,
        "GLB header",
        &["GLB version 1 is not supported"],
    );
    let mut bad = good.clone();
    bad[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    expect_err(
        &bad,
        None,
        "GLB header",
        &["header declares length 4294967295"],
    );
    // JSON chunk length past the end.
    let mut bad = good.clone();
    bad[12..16].copy_from_slice(&0x7fff_0000u32.to_le_bytes());
    expect_err(
        &bad,
        None,
        "GLB chunk 0 at byte 12",
        &["chunk declares 2147418112 bytes but only"],
    );
    // First chunk not JSON.
    let mut bad = good.clone();
    bad[16..20].copy_from_slice(b"BIN\0");
    expect_err(&bad, None, "GLB chunk 0 at byte 12", &["expected JSON"]);
    // BIN chunk shorter than buffer 0 says.
    let mut d = base();
    d.bin.truncate(40);
    expect_err(
        &to_glb(&d),
        None,
        "/buffers/0/byteLength",
        &["but the GLB BIN chunk has 40 bytes"],
    );
    // Garbage JSON inside a GLB.
    let mut bad = good.clone();
    bad[20] = b'[';
    expect_err(
        &bad,
        None,
        "/0",
        &["invalid JSON", "expected struct AssetInfo"],
    );
    // A GLB without the BIN chunk whose buffer has no uri.
    let json_len = u32::from_le_bytes([good[12], good[13], good[14], good[15]]) as usize;
    let mut only_json = good[..20 + json_len].to_vec();
    let total = only_json.len() as u32;
    only_json[8..12].copy_from_slice(&total.to_le_bytes());
    expect_err(
        &only_json,
        None,
        "/buffers/0",
        &["is not the GLB BIN chunk"],
    );
}

#[test]
fn bad_json_text() {
    expect_err(b"{ \"asset\": ", None, "/asset", &["invalid JSON", "EOF"]);
    expect_err(b"{}", None, "", &["missing field `asset`"]);
    expect_err(
        b"{\"asset\": {\"version\": \"2.0\"}} trailing",
        None,
        "",
        &["trailing"],
    );
    expect_err(
        b"\x00\x01\x02\x03",
        None,
        "",
        &["not a glTF file", "[00, 01, 02, 03]"],
    );
    expect_err(b"", None, "", &["not a glTF file"]);
}

/// A folder with a model beside a secret one level up.
fn sandbox(tag: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("puppetry-gltf-{}-{tag}", std::process::id()));
    let model = root.join("model");
    std::fs::create_dir_all(model.join("sub")).expect("mkdir");
    std::fs::write(root.join("secret.bin"), base().bin).expect("write");
    std::fs::write(model.join("ok.bin"), base().bin).expect("write");
    model
}

#[test]
fn uris_stay_inside_the_model_folder() {
    let dir = sandbox("uri");
    let with_uri = |uri: &str| {
        let mut d = base();
        d.json["buffers"][0]["uri"] = json!(uri);
        to_gltf(&d)
    };
    // The control: a relative file inside the folder works, also through `sub/..`.
    for ok in ["ok.bin", "sub/../ok.bin", "./ok.bin", "%6Fk.bin"] {
        let r = import_slice(&with_uri(ok), Some(&dir), Path::new(NAME), &options());
        assert!(r.is_ok(), "{ok}: {:?}", r.err().map(|e| e.to_string()));
    }
    let cases: &[(&str, &str)] = &[
        ("../secret.bin", "'..' leads out of the model's folder"),
        (
            "sub/../../secret.bin",
            "'..' leads out of the model's folder",
        ),
        ("%2e%2e/secret.bin", "'..' leads out of the model's folder"),
        ("..%2Fsecret.bin", "'..' leads out of the model's folder"),
        ("..\\secret.bin", "'..' leads out of the model's folder"),
        ("/etc/passwd", "absolute paths are not allowed"),
        ("%2Fetc%2Fpasswd", "absolute paths are not allowed"),
        ("\\\\server\\share\\x.bin", "absolute paths are not allowed"),
        ("file:///etc/passwd", "scheme 'file:' is not allowed"),
        ("http://example.com/x.bin", "scheme 'http:' is not allowed"),
        (
            "https://example.com/x.bin",
            "scheme 'https:' is not allowed",
        ),
        ("C:\\Windows\\x.bin", "scheme 'C:' is not allowed"),
        ("missing.bin", "No such file"),
        // Multi-byte UTF-8 right at byte 5, where the `data:` prefix check looks.
        ("abcd\u{e9}.bin", "No such file"),
        ("ok%zz.bin", "bad percent escape"),
        ("ok%00.bin", "NUL"),
        ("", "empty path"),
        ("sub/..", "names the model's folder itself"),
        ("data:application/octet-stream,abc", "not base64"),
        ("data:application/octet-stream;base64,@@@@", "bad base64"),
    ];
    let failed: Vec<&str> = cases
        .iter()
        .filter(|(uri, needle)| {
            std::panic::catch_unwind(|| {
                expect_err(&with_uri(uri), Some(&dir), "/buffers/0/uri", &[needle])
            })
            .is_err()
        })
        .map(|c| c.0)
        .collect();
    assert!(failed.is_empty(), "failed URIs (see above): {failed:?}");
    // Without a folder (in-memory import) no external file is read at all.
    expect_err(
        &with_uri("ok.bin"),
        None,
        "/buffers/0/uri",
        &["cannot be read when importing from memory"],
    );
    // Image URIs follow the same rules.
    let mut d = base();
    d.json["images"] = json!([{"uri": "../secret.png"}]);
    expect_err(
        &to_gltf(&d),
        Some(&dir),
        "/images/0/uri",
        &["'..' leads out"],
    );
}

#[cfg(unix)]
#[test]
fn symlinks_out_of_the_folder_are_rejected() {
    let dir = sandbox("link");
    let link = dir.join("link.bin");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(dir.join("../secret.bin"), &link).expect("symlink");
    let mut d = base();
    d.json["buffers"][0]["uri"] = json!("link.bin");
    expect_err(
        &to_gltf(&d),
        Some(&dir),
        "/buffers/0/uri",
        &["outside the model's folder"],
    );
}

#[test]
fn external_buffer_shorter_than_declared() {
    let dir = sandbox("short");
    let mut d = base();
    d.json["buffers"][0]["uri"] = json!("ok.bin");
    d.json["buffers"][0]["byteLength"] = json!(d.bin.len() + 4);
    let n = d.bin.len();
    expect_err(
        &to_gltf(&d),
        Some(&dir),
        "/buffers/0/byteLength",
        &[
            &format!("byteLength {} but", n + 4),
            &format!("has only {n} bytes"),
        ],
    );
}

#[test]
fn import_from_disk_names_the_file() {
    let dir = sandbox("disk");
    let path = dir.join("model.gltf");
    let mut d = base();
    d.json["accessors"][0]["count"] = json!(1000);
    std::fs::write(&path, to_gltf(&d)).expect("write");
    let e = puppetry_gltf::import(&path, &ImportOptions::default()).expect_err("broken");
    let msg = e.to_string();
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.contains("/accessors/0: byteOffset 0 + count 1000 × stride 12 needs 12000 bytes but bufferView 0 has 36"), "{msg}");
    let missing = puppetry_gltf::import(&dir.join("nope.glb"), &ImportOptions::default())
        .expect_err("missing");
    assert!(missing.to_string().contains("cannot read"), "{missing}");
}

#[test]
fn unused_json_values_do_not_matter_but_types_do() {
    // Unknown properties and extensions in extensionsUsed only are fine.
    let mut d = base();
    d.json["extensionsUsed"] = json!(["EXT_whatever"]);
    d.json["nodes"][0]["extras"] = json!({"anything": [1, 2]});
    d.json["cameras"] = json!([{"type": "perspective"}]);
    let r = import_slice(&to_glb(&d), None, Path::new(NAME), &options());
    assert!(r.is_ok(), "{:?}", r.err().map(|e| e.to_string()));
    // A float where an index belongs.
    let mut d = base();
    d.json["nodes"][2]["mesh"] = Value::from(0.5);
    expect_err(
        &to_glb(&d),
        None,
        "/nodes/2/mesh",
        &["invalid type: floating point `0.5`"],
    );
}
