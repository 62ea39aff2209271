//! Files that break a rule of the glTF spec the importer tolerates: each imports, with an
//! [`ImportWarning`] of the expected code at the expected JSON pointer (and the clean base
//! model has none). Built from the same small model as `broken.rs`.

mod common;

use common::{Doc, base, encode_image, poke, push_accessor, push_view, save, to_glb, to_gltf};
use puppetry_gltf::{Asset, ImportOptions, ImportWarning, WarningCode, import_slice};
use serde_json::json;
use std::path::Path;

const NAME: &str = "warn/case.glb";

fn import(bytes: &[u8], options: &ImportOptions) -> Asset {
    import_slice(bytes, None, Path::new(NAME), options).unwrap_or_else(|e| panic!("{e}"))
}

/// The warning with `code` at `pointer`, failing the test (with all warnings) when absent.
#[track_caller]
fn expect_warning<'a>(a: &'a Asset, code: WarningCode, pointer: &str) -> &'a ImportWarning {
    a.warnings
        .iter()
        .find(|w| w.code == code && w.pointer == pointer)
        .unwrap_or_else(|| {
            let all: Vec<String> = a.warnings.iter().map(ToString::to_string).collect();
            panic!("no {code} at {pointer}; warnings: {all:#?}")
        })
}

#[test]
fn the_base_model_has_no_warnings() {
    for bytes in [to_glb(&base()), to_gltf(&base())] {
        let a = import(&bytes, &ImportOptions::default());
        assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    }
}

type Mutation = fn(&mut Doc);

/// A small PNG in a new buffer view; returns the view.
fn png_view(d: &mut Doc) -> usize {
    let png = encode_image(2, 2, image::ImageFormat::Png, |x, y| {
        [x as u8, y as u8, 0, 255]
    });
    push_view(d, &png)
}

/// (mutation, expected code, expected pointer, words the message must hold). Each runs as
/// GLB and as `.gltf` with a data URI.
const CASES: &[(Mutation, WarningCode, &str, &[&str])] = &[
    (
        |d| d.json["extensionsUsed"] = json!(["KHR_materials_dispersion"]),
        WarningCode::ExtensionNotSupported,
        "/extensionsUsed/0",
        &["optional extension KHR_materials_dispersion is not supported"],
    ),
    (
        |d| d.json["meshes"][0]["primitives"][0]["targets"][0]["NORMAL"] = json!(4),
        WarningCode::MorphNormalWithoutBase,
        "/meshes/0/primitives/0/targets/0/NORMAL",
        &["morph target 0 has NORMAL deltas but the primitive has no NORMAL"],
    ),
    (
        |d| d.json["meshes"][0]["primitives"][0]["targets"][0]["TANGENT"] = json!(4),
        WarningCode::MorphTangentWithoutBase,
        "/meshes/0/primitives/0/targets/0/TANGENT",
        &["has TANGENT deltas"],
    ),
    (
        |d| d.json["skins"][0]["skeleton"] = json!(1),
        WarningCode::SkinSkeletonNotCommonRoot,
        "/skins/0/skeleton",
        &["skeleton node 1 of skin 0 is not an ancestor of joint 0 (node 0)"],
    ),
    (
        // Matrix 1, row 3 of column 0.
        |d| poke(d, 5, 16 + 3, 0.5),
        WarningCode::InverseBindNotAffine,
        "/skins/0/inverseBindMatrices",
        &["inverse bind matrix 1", "1 of 2", "[0.5, 0.0, 0.0, 1.0]"],
    ),
    (
        |d| d.json["skins"][0] = json!({"joints": [0, 1, 1]}),
        WarningCode::SkinDuplicateJoint,
        "/skins/0/joints/2",
        &["node 1 is joint 1 and joint 2 of skin 0"],
    ),
    (
        // Vertex 1, slot 2.
        |d| poke(d, 2, 6, -0.25),
        WarningCode::NegativeWeight,
        "/meshes/0/primitives/0/attributes/WEIGHTS_0",
        &["vertex 1 has weight -0.25 in slot 2 (1 negative weights in WEIGHTS_0)"],
    ),
    (
        |d| d.json["nodes"][1]["skin"] = json!(0),
        WarningCode::NodeSkinWithoutMesh,
        "/nodes/1/skin",
        &["node 1 has skin 0 but no mesh"],
    ),
    (
        |d| d.json["nodes"][1]["weights"] = json!([0.5]),
        WarningCode::NodeWeightsWithoutMesh,
        "/nodes/1/weights",
        &["node 1 has 1 morph weights but no mesh"],
    ),
    (
        |d| d.json["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]),
        WarningCode::NodeMatrixAndTrs,
        "/nodes/0",
        &["node 0 has matrix and translation, rotation or scale"],
    ),
    (
        |d| {
            let n = d.json["nodes"][0].as_object_mut().expect("node");
            n.remove("translation");
            n.insert(
                "matrix".into(),
                json!([1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]),
            );
        },
        WarningCode::NodeMatrixShear,
        "/nodes/0/matrix",
        &["matrix has shear", "cosine 0.4472"],
    ),
    (
        |d| poke(d, 6, 0, -0.5),
        WarningCode::NegativeKeyTime,
        "/accessors/6",
        &["animation 0 (\"bend\") sampler 0: key 0 time -0.5 is negative"],
    ),
    (
        |d| {
            let input = push_accessor(
                d,
                json!({"bufferView": 6, "componentType": 5126, "count": 1, "type": "SCALAR"}),
            );
            // In-tangent, value and out-tangent: the first three columns of an identity.
            let output = push_accessor(
                d,
                json!({"bufferView": 5, "componentType": 5126, "count": 3, "type": "VEC4"}),
            );
            d.json["animations"][0]["samplers"][0] =
                json!({"input": input, "output": output, "interpolation": "CUBICSPLINE"});
        },
        WarningCode::CubicSplineOneKey,
        "/animations/0/samplers/0",
        &["CUBICSPLINE with 1 key"],
    ),
    (
        |d| {
            let n = d.json["nodes"][1].as_object_mut().expect("node");
            n.remove("translation");
            n.insert(
                "matrix".into(),
                json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]),
            );
        },
        WarningCode::AnimatedNodeHasMatrix,
        "/nodes/1/matrix",
        &["node 1 has a matrix but animation 0 (\"bend\") channel 0 animates its rotation"],
    ),
    (
        |d| {
            let list = d.json["animations"].as_array_mut().expect("animations");
            list.push(json!({"name": "empty", "channels": [], "samplers": []}));
        },
        WarningCode::AnimationWithoutChannels,
        "/animations/1/channels",
        &["animation 1 (\"empty\") has no channels"],
    ),
    (
        |d| {
            let list = d.json["animations"][0]["channels"]
                .as_array_mut()
                .expect("channels");
            list.push(json!({"sampler": 0, "target": {"node": 1, "path": "visibility"}}));
        },
        WarningCode::UnknownChannelPath,
        "/animations/0/channels/1/target/path",
        &[
            "animation 0 (\"bend\") channel 1",
            "target path \"visibility\"",
            "skipped",
        ],
    ),
    (
        |d| {
            // KHR_animation_pointer's channels name no node.
            let list = d.json["animations"][0]["channels"]
                .as_array_mut()
                .expect("channels");
            list.push(json!({"sampler": 0, "target": {"path": "pointer"}}));
        },
        WarningCode::UnknownChannelPath,
        "/animations/0/channels/1/target/path",
        &["target path \"pointer\""],
    ),
    (
        |d| {
            let v = png_view(d);
            d.json["images"] = json!([{"bufferView": v, "mimeType": "image/png",
                "uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg=="}]);
        },
        WarningCode::ImageUriAndBufferView,
        "/images/0",
        &["both uri and bufferView"],
    ),
    (
        |d| {
            let v = png_view(d);
            d.json["images"] = json!([{"bufferView": v}]);
        },
        WarningCode::ImageBufferViewWithoutMimeType,
        "/images/0",
        &["no mimeType"],
    ),
    (
        |d| d.json["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = json!(1.5),
        WarningCode::FactorOutOfRange,
        "/materials/0/pbrMetallicRoughness/metallicFactor",
        &["metallicFactor [1.5] has 1.5, outside 0..=1"],
    ),
    (
        |d| d.json["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = json!(-0.5),
        WarningCode::FactorOutOfRange,
        "/materials/0/pbrMetallicRoughness/roughnessFactor",
        &["-0.5"],
    ),
    (
        |d| {
            d.json["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] =
                json!([1.0, 2.0, 0.0, 1.0])
        },
        WarningCode::FactorOutOfRange,
        "/materials/0/pbrMetallicRoughness/baseColorFactor",
        &["has 2, outside 0..=1"],
    ),
    (
        |d| d.json["materials"][0]["emissiveFactor"] = json!([0.0, 3.0, 0.0]),
        WarningCode::FactorOutOfRange,
        "/materials/0/emissiveFactor",
        &["emissiveFactor [0.0, 3.0, 0.0]"],
    ),
    (
        |d| {
            let v = png_view(d);
            d.json["images"] = json!([{"bufferView": v, "mimeType": "image/png"}]);
            d.json["textures"] = json!([{"source": 0}]);
            d.json["materials"][0]["occlusionTexture"] = json!({"index": 0, "strength": 1.25});
        },
        WarningCode::FactorOutOfRange,
        "/materials/0/occlusionTexture/strength",
        &["occlusion strength [1.25]"],
    ),
    (
        |d| {
            d.json["materials"][0]["alphaMode"] = json!("MASK");
            d.json["materials"][0]["alphaCutoff"] = json!(1.5);
        },
        WarningCode::FactorOutOfRange,
        "/materials/0/alphaCutoff",
        &["alphaCutoff 1.5 is above 1"],
    ),
    (
        |d| d.json["accessors"][3]["count"] = json!(2),
        WarningCode::TriangleCountNotMultipleOf3,
        "/meshes/0/primitives/0/indices",
        &["TRIANGLES primitive has 2 indices, not a multiple of 3; the last 2 are not drawn"],
    ),
    (
        |d| {
            for a in [0, 1, 2, 4] {
                d.json["accessors"][a]["count"] = json!(2);
            }
            let p = d.json["meshes"][0]["primitives"][0]
                .as_object_mut()
                .expect("primitive");
            p.remove("indices");
        },
        WarningCode::TriangleCountNotMultipleOf3,
        "/meshes/0/primitives/0/attributes/POSITION",
        &["has 2 vertices"],
    ),
    (
        |d| {
            // Node 3 is in no scene; skin 1 uses it and no node uses skin 1.
            let nodes = d.json["nodes"].as_array_mut().expect("nodes");
            nodes.push(json!({"name": "loose"}));
            let skins = d.json["skins"].as_array_mut().expect("skins");
            skins.push(json!({"joints": [3]}));
        },
        WarningCode::SkinOutsideScene,
        "/skins/1/joints/0",
        &["skin 1 has joint node 3 outside scene 0", "left empty"],
    ),
];

#[test]
fn each_tolerated_violation_warns_with_its_code_and_pointer() {
    let mut failed = Vec::new();
    for (i, (mutate, code, pointer, needles)) in CASES.iter().enumerate() {
        for container in ["glb", "gltf"] {
            let mut d = base();
            mutate(&mut d);
            let bytes = if container == "glb" {
                to_glb(&d)
            } else {
                to_gltf(&d)
            };
            save("warn", &bytes);
            let ok = std::panic::catch_unwind(|| {
                let a = import(&bytes, &ImportOptions::default());
                let w = expect_warning(&a, *code, pointer);
                for n in *needles {
                    assert!(w.message.contains(n), "{w} does not say {n:?}");
                }
                let shown = w.to_string();
                assert!(
                    shown.starts_with(pointer) && shown.ends_with(&format!("[{code}]")),
                    "{shown}"
                );
            });
            if ok.is_err() {
                failed.push(format!("case {i} {code} ({container})"));
            }
        }
    }
    assert!(failed.is_empty(), "failed cases (see above): {failed:?}");
}

#[test]
fn codes_are_stable_kebab_case() {
    let codes: Vec<&str> = CASES.iter().map(|c| c.1.as_str()).collect();
    assert!(codes.contains(&"morph-normal-without-base"));
    assert!(codes.contains(&"unknown-channel-path"));
    for c in codes {
        assert!(
            c.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-'),
            "{c}"
        );
    }
}

#[test]
fn a_skipped_channel_leaves_the_others_and_a_shared_sampler_warns_once() {
    let mut d = base();
    let channels = d.json["animations"][0]["channels"]
        .as_array_mut()
        .expect("channels");
    channels.push(json!({"sampler": 0, "target": {"node": 1, "path": "visibility"}}));
    channels.push(json!({"sampler": 0, "target": {"node": 1, "path": "visibility"}}));
    poke(&mut d, 6, 0, -0.5);
    let a = import(&to_glb(&d), &ImportOptions::default());
    assert_eq!(a.clips[0].rotations.len(), 1);
    let codes: Vec<&str> = a.warnings.iter().map(|w| w.code.as_str()).collect();
    // Two unknown channels (two pointers), one negative time (one input accessor).
    assert_eq!(
        codes,
        [
            "negative-key-time",
            "unknown-channel-path",
            "unknown-channel-path"
        ],
        "{:?}",
        a.warnings
    );
}

#[test]
fn the_skeleton_given_as_a_common_root_does_not_warn() {
    let mut d = base();
    d.json["skins"][0]["skeleton"] = json!(0);
    let a = import(&to_glb(&d), &ImportOptions::default());
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
}
