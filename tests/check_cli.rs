//! `puppetry check` through the built binary: one small model per rule that breaks only
//! that rule (written here as a .gltf with its .bin), exit codes, the JSON fields, the
//! SARIF structure, and the codes found on every shared model against the README's table.

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .output()
        .expect("run puppetry")
}

fn code_of(out: &Output) -> i32 {
    out.status.code().expect("exit code")
}

/// A two-joint skinned model: nodes 0 `root` (joint, children [1, 3]), 1 `tip` (joint,
/// +1 Y), 2 `body` (mesh 0, skin 0), 3 `prop` (not a joint, +1 X). Mesh 0 draws POINTS
/// with one morph target. Animation 0 rotates `tip`. Each field is one thing a case can
/// break; [`Rig::default`] breaks nothing.
#[derive(Clone)]
struct Rig {
    /// Per vertex: 4 joints and 4 weights (JOINTS_0 / WEIGHTS_0).
    influences: Vec<([u16; 4], [f32; 4])>,
    /// A second set (JOINTS_1 / WEIGHTS_1), per vertex.
    second_set: Option<Vec<([u16; 4], [f32; 4])>>,
    /// Skin joints (glTF nodes).
    joints: Vec<usize>,
    /// `skin.skeleton`.
    skeleton: Option<usize>,
    /// Rest scale of `tip`.
    tip_scale: Vec3,
    /// Inverse bind matrices; `None`: the inverse of each joint's rest world matrix.
    inverse_bind: Option<Vec<Mat4>>,
    /// Rotation channel on `tip`: key times and (x, y, z, w) values.
    times: Vec<f32>,
    rotations: Vec<[f32; 4]>,
    /// A translation channel on `prop` too.
    animate_prop: bool,
    /// `mesh.weights` of the one morph target.
    morph_weight: f32,
}

impl Default for Rig {
    fn default() -> Self {
        let small = Quat::from_rotation_z(5f32.to_radians());
        Self {
            influences: vec![
                ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]),
                ([1, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]),
                ([0, 1, 0, 0], [0.5, 0.5, 0.0, 0.0]),
            ],
            second_set: None,
            joints: vec![0, 1],
            skeleton: None,
            tip_scale: Vec3::ONE,
            inverse_bind: None,
            times: vec![0.0, 1.0],
            rotations: vec![[0.0, 0.0, 0.0, 1.0], small.to_array()],
            animate_prop: false,
            morph_weight: 0.5,
        }
    }
}

const TIP: Vec3 = Vec3::new(0.0, 1.0, 0.0);
const PROP: Vec3 = Vec3::new(1.0, 0.0, 0.0);

fn bytes_f32(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

impl Rig {
    /// Rest world matrix of a node.
    fn world(&self, node: usize) -> Mat4 {
        match node {
            1 => Mat4::from_scale_rotation_translation(self.tip_scale, Quat::IDENTITY, TIP),
            3 => Mat4::from_translation(PROP),
            _ => Mat4::IDENTITY,
        }
    }

    /// Writes `dir/NAME.gltf` and `dir/NAME.bin`; returns the .gltf path.
    fn write(&self, name: &str) -> PathBuf {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("check_cli");
        std::fs::create_dir_all(&dir).expect("mkdir");
        let mut bin: Vec<u8> = Vec::new();
        let mut views = Vec::new();
        let mut accessors = Vec::new();
        let mut push = |bytes: Vec<u8>, accessor: Value| -> usize {
            while !bin.len().is_multiple_of(4) {
                bin.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}));
            bin.extend(bytes);
            let mut a = accessor;
            a["bufferView"] = json!(views.len() - 1);
            accessors.push(a);
            accessors.len() - 1
        };
        let n = self.influences.len();
        let positions: Vec<f32> = (0..n).flat_map(|i| [i as f32, 0.5, 0.0]).collect();
        let position = push(
            bytes_f32(positions),
            json!({"componentType": 5126, "count": n, "type": "VEC3",
                   "min": [0.0, 0.5, 0.0], "max": [(n - 1) as f32, 0.5, 0.0]}),
        );
        let mut set = |inf: &[([u16; 4], [f32; 4])]| {
            let j: Vec<u8> = inf
                .iter()
                .flat_map(|(j, _)| j.iter().flat_map(|x| x.to_le_bytes()))
                .collect();
            let w = bytes_f32(inf.iter().flat_map(|(_, w)| *w));
            let ja = push(
                j,
                json!({"componentType": 5123, "count": n, "type": "VEC4"}),
            );
            let wa = push(
                w,
                json!({"componentType": 5126, "count": n, "type": "VEC4"}),
            );
            (ja, wa)
        };
        let (j0, w0) = set(&self.influences);
        let mut attributes = json!({"POSITION": position, "JOINTS_0": j0, "WEIGHTS_0": w0});
        if let Some(second) = &self.second_set {
            let (j1, w1) = set(second);
            attributes["JOINTS_1"] = json!(j1);
            attributes["WEIGHTS_1"] = json!(w1);
        }
        let delta = push(
            bytes_f32((0..n).flat_map(|_| [0.0, 0.1, 0.0])),
            json!({"componentType": 5126, "count": n, "type": "VEC3",
                   "min": [0.0, 0.1, 0.0], "max": [0.0, 0.1, 0.0]}),
        );
        let ibms = self.inverse_bind.clone().unwrap_or_else(|| {
            self.joints
                .iter()
                .map(|&j| self.world(j).inverse())
                .collect()
        });
        let ibm = push(
            bytes_f32(ibms.iter().flat_map(|m| m.to_cols_array())),
            json!({"componentType": 5126, "count": ibms.len(), "type": "MAT4"}),
        );
        let input = push(
            bytes_f32(self.times.iter().copied()),
            json!({"componentType": 5126, "count": self.times.len(), "type": "SCALAR",
                   "min": [self.times[0]], "max": [self.times[self.times.len() - 1]]}),
        );
        let output = push(
            bytes_f32(self.rotations.iter().flatten().copied()),
            json!({"componentType": 5126, "count": self.rotations.len(), "type": "VEC4"}),
        );
        let mut samplers = vec![json!({"input": input, "output": output})];
        let mut channels = vec![json!({"sampler": 0, "target": {"node": 1, "path": "rotation"}})];
        if self.animate_prop {
            let moves = push(
                bytes_f32(self.times.iter().flat_map(|&t| [1.0, t, 0.0])),
                json!({"componentType": 5126, "count": self.times.len(), "type": "VEC3"}),
            );
            samplers.push(json!({"input": input, "output": moves}));
            channels.push(json!({"sampler": 1, "target": {"node": 3, "path": "translation"}}));
        }
        let mut skin = json!({"joints": self.joints, "inverseBindMatrices": ibm});
        if let Some(s) = self.skeleton {
            skin["skeleton"] = json!(s);
        }
        let doc = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0, 2]}],
            "nodes": [
                {"name": "root", "children": [1, 3]},
                {"name": "tip", "translation": TIP.to_array(), "scale": self.tip_scale.to_array()},
                {"name": "body", "mesh": 0, "skin": 0},
                {"name": "prop", "translation": PROP.to_array()},
            ],
            "meshes": [{"name": "blob", "weights": [self.morph_weight], "primitives": [
                {"attributes": attributes, "mode": 0, "targets": [{"POSITION": delta}]}
            ]}],
            "skins": [skin],
            "animations": [{"name": "bend", "samplers": samplers, "channels": channels}],
            "accessors": accessors,
            "bufferViews": views,
            "buffers": [{"byteLength": bin.len(), "uri": format!("{name}.bin")}],
        });
        std::fs::write(dir.join(format!("{name}.bin")), &bin).expect("write bin");
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec_pretty(&doc).expect("json")).expect("write");
        path
    }
}

/// `check --json` of a model: exit code and the report.
fn check_json(path: &Path, extra: &[&str]) -> (i32, Value) {
    let p = path.to_str().expect("utf-8 path");
    let mut args = vec!["check", p, "--json"];
    args.extend_from_slice(extra);
    let out = puppetry(&args);
    let report: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{p}: stdout is not JSON ({e}); stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (code_of(&out), report)
}

fn codes(report: &Value) -> BTreeSet<String> {
    report["findings"]
        .as_array()
        .expect("findings")
        .iter()
        .map(|f| f["code"].as_str().expect("code").to_owned())
        .collect()
}

/// The one finding of `code` in `report`.
fn finding<'a>(report: &'a Value, code: &str) -> &'a Value {
    let all: Vec<&Value> = report["findings"]
        .as_array()
        .expect("findings")
        .iter()
        .filter(|f| f["code"] == code)
        .collect();
    assert_eq!(all.len(), 1, "one {code} finding in {report:#}");
    all[0]
}

/// Checks that `rig` gives exactly the finding `code` (with `severity`) and the exit code
/// that severity implies; returns the finding.
fn only(name: &str, rig: &Rig, code: &str, severity: &str, extra: &[&str]) -> Value {
    let path = rig.write(name);
    let (exit, report) = check_json(&path, extra);
    assert_eq!(
        codes(&report),
        BTreeSet::from([code.to_owned()]),
        "{name}: {report:#}"
    );
    let f = finding(&report, code).clone();
    assert_eq!(f["severity"], severity, "{f:#}");
    assert_eq!(exit, if severity == "error" { 1 } else { 0 }, "{name}");
    assert_eq!(report["summary"][severity], 1, "{report:#}");
    f
}

#[test]
fn the_clean_model_has_no_findings_and_exits_0_even_strict() {
    let path = Rig::default().write("clean");
    let (exit, report) = check_json(&path, &["--strict"]);
    assert_eq!(exit, 0, "{report:#}");
    assert_eq!(report["findings"], json!([]));
    assert_eq!(
        report["summary"],
        json!({"error": 0, "warning": 0, "info": 0})
    );
    assert_eq!(report["version"], 1);
    let text = puppetry(&["check", path.to_str().expect("utf-8")]);
    assert_eq!(code_of(&text), 0);
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(
        stdout
            .trim_end()
            .ends_with("clean.gltf: 0 errors, 0 warnings, 0 infos"),
        "{stdout}"
    );
}

#[test]
fn weights_not_normalized() {
    let mut rig = Rig::default();
    rig.influences[2].1 = [0.5, 0.4, 0.0, 0.0];
    let f = only("unnormalized", &rig, "weights-not-normalized", "error", &[]);
    assert_eq!(f["vertices"], json!([2, 2]));
    assert_eq!(f["count"], 1);
    assert_eq!(f["mesh"], 0);
    assert_eq!(f["primitive"], 0);
    assert_eq!(f["accessor"], 2, "WEIGHTS_0 is accessor 2");
    assert_eq!(f["pointer"], "/meshes/0/primitives/0/attributes/WEIGHTS_0");
    let msg = f["message"].as_str().expect("message");
    assert!(msg.contains("vertex 2 sums to 0.9"), "{msg}");
}

#[test]
fn negative_weight() {
    let mut rig = Rig::default();
    rig.influences[2].1 = [1.5, -0.5, 0.0, 0.0];
    let f = only("negative", &rig, "negative-weight", "error", &[]);
    assert_eq!(f["vertices"], json!([2, 2]));
    assert!(
        f["message"].as_str().expect("message").contains("-0.5"),
        "{f:#}"
    );
}

#[test]
fn joint_outside_skin() {
    let mut rig = Rig::default();
    rig.influences[2].0 = [0, 7, 0, 0];
    let f = only("outside", &rig, "joint-outside-skin", "error", &[]);
    assert_eq!(f["skin"], 0);
    assert_eq!(f["accessor"], 1, "JOINTS_0 is accessor 1");
    assert_eq!(f["vertices"], json!([2, 2]));
    assert!(
        f["message"]
            .as_str()
            .expect("message")
            .contains("names joint 7"),
        "{f:#}"
    );
}

#[test]
fn vertex_without_influence() {
    let mut rig = Rig::default();
    rig.influences.push(([0, 0, 0, 0], [0.0; 4]));
    rig.influences.push(([1, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]));
    rig.influences.push(([0, 0, 0, 0], [0.0; 4]));
    let f = only("empty", &rig, "vertex-without-influence", "error", &[]);
    assert_eq!(f["vertices"], json!([3, 5]));
    assert_eq!(f["count"], 2);
}

#[test]
fn more_than_four_influences() {
    let mut rig = Rig::default();
    rig.influences[2].1 = [0.4, 0.4, 0.0, 0.0];
    let mut second = vec![([0u16; 4], [0.0f32; 4]); 3];
    second[2] = ([1, 0, 0, 0], [0.2, 0.0, 0.0, 0.0]);
    rig.second_set = Some(second);
    let f = only("five", &rig, "more-than-four-influences", "warning", &[]);
    assert_eq!(f["vertices"], json!([2, 2]));
    assert_eq!(f["pointer"], "/meshes/0/primitives/0/attributes/WEIGHTS_1");
}

#[test]
fn joint_unused() {
    let mut rig = Rig::default();
    rig.influences[1] = ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]);
    rig.influences[2] = ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]);
    let f = only("unused", &rig, "joint-unused", "info", &[]);
    assert_eq!(f["items"], json!([1, 1]), "skin joint slot 1");
    assert!(
        f["message"].as_str().expect("message").ends_with(": tip"),
        "{f:#}"
    );
}

#[test]
fn inverse_bind_singular() {
    let rig = Rig {
        inverse_bind: Some(vec![
            Mat4::IDENTITY,
            Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0)) * Mat4::from_translation(-TIP),
        ]),
        ..Rig::default()
    };
    let f = only("singular", &rig, "inverse-bind-singular", "error", &[]);
    assert_eq!(f["items"], json!([1, 1]));
    assert_eq!(f["accessor"], 4, "the inverse bind matrices are accessor 4");
}

#[test]
fn inverse_bind_mismatch() {
    let rig = Rig {
        inverse_bind: Some(vec![Mat4::IDENTITY, Mat4::IDENTITY]),
        ..Rig::default()
    };
    let f = only("mismatch", &rig, "inverse-bind-mismatch", "warning", &[]);
    assert_eq!(f["skin"], 0);
    assert_eq!(f["count"], 1);
}

#[test]
fn joint_scale_non_uniform() {
    let rig = Rig {
        tip_scale: Vec3::new(1.0, 2.0, 1.0),
        ..Rig::default()
    };
    let f = only("stretched", &rig, "joint-scale-non-uniform", "warning", &[]);
    assert_eq!(f["node"], 1);
    assert_eq!(f["pointer"], "/nodes/1");
}

#[test]
fn joint_scale_negative() {
    let rig = Rig {
        tip_scale: Vec3::splat(-1.0),
        ..Rig::default()
    };
    let f = only("mirrored", &rig, "joint-scale-negative", "warning", &[]);
    assert_eq!(f["node"], 1);
}

#[test]
fn skin_no_common_root() {
    // `tip` and `prop` are siblings under `root`, which is not a joint of the skin.
    let rig = Rig {
        joints: vec![1, 3],
        ..Rig::default()
    };
    let f = only("siblings", &rig, "skin-no-common-root", "warning", &[]);
    assert_eq!(f["node"], 0, "their common ancestor, root");
    assert_eq!(f["count"], 2);
}

#[test]
fn skin_skeleton_not_root() {
    let rig = Rig {
        skeleton: Some(1),
        ..Rig::default()
    };
    let f = only("skeleton", &rig, "skin-skeleton-not-root", "warning", &[]);
    assert_eq!(f["node"], 1);
    assert_eq!(f["pointer"], "/skins/0/skeleton");
    // The root itself (or a node above it) is right.
    let fine = Rig {
        skeleton: Some(0),
        ..Rig::default()
    };
    let (exit, report) = check_json(&fine.write("skeleton-ok"), &["--strict"]);
    assert_eq!((exit, codes(&report)), (0, BTreeSet::new()));
}

#[test]
fn rotation_key_not_unit() {
    let mut rig = Rig::default();
    rig.rotations[1] = [0.0, 0.0, 0.0, 2.0];
    let f = only("long-quat", &rig, "rotation-key-not-unit", "warning", &[]);
    assert_eq!(f["items"], json!([1, 1]));
    assert_eq!(f["animation"], 0);
    assert_eq!(f["node"], 1);
    assert_eq!(f["accessor"], 6, "the rotation keys are accessor 6");
    assert!(
        f["message"].as_str().expect("message").contains("length 2"),
        "{f:#}"
    );
}

#[test]
fn key_times_not_increasing() {
    let mut rig = Rig {
        times: vec![0.0, 1.0, 1.0],
        ..Rig::default()
    };
    rig.rotations.push([0.0, 0.0, 0.0, 1.0]);
    let f = only("same-time", &rig, "key-times-not-increasing", "error", &[]);
    assert_eq!(f["items"], json!([2, 2]));
    assert_eq!(f["accessor"], 5, "the key times are accessor 5");
    assert_eq!(f["pointer"], "/accessors/5");
}

/// The importer's warnings are findings too (issue 18: "a warning on stderr, and a finding
/// of `puppetry check`"): a negative key time is accepted leniently, as three.js does.
#[test]
fn import_warnings_are_findings() {
    let mut rig = Rig {
        times: vec![-1.0, 0.0, 1.0],
        ..Rig::default()
    };
    rig.rotations.push([0.0, 0.0, 0.0, 1.0]);
    let f = only("negative-time", &rig, "import-warning", "warning", &[]);
    let message = f["message"].as_str().unwrap();
    assert!(message.starts_with("[negative-key-time]"), "{message}");
    assert!(
        f["pointer"].as_str().unwrap().starts_with("/accessors/"),
        "{f}"
    );
}

#[test]
fn clip_animates_non_joint() {
    let rig = Rig {
        animate_prop: true,
        ..Rig::default()
    };
    let f = only("prop", &rig, "clip-animates-non-joint", "warning", &[]);
    assert_eq!(f["node"], 3);
    assert_eq!(f["animation"], 0);
}

#[test]
fn morph_target_never_weighted() {
    let rig = Rig {
        morph_weight: 0.0,
        ..Rig::default()
    };
    let f = only(
        "dead-target",
        &rig,
        "morph-target-never-weighted",
        "info",
        &[],
    );
    assert_eq!(f["mesh"], 0);
    assert_eq!(f["items"], json!([0, 0]));
}

#[test]
fn rig_limit_violated_only_with_the_rig_file() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("check_cli");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let rig_file = dir.join("tip-hinge.toml");
    std::fs::write(
        &rig_file,
        "[joints.tip]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [-10, 10]\n",
    )
    .expect("write rig");
    let rig_arg = rig_file.to_str().expect("utf-8");
    // Within the limits: the default keys turn 5° about Z.
    let (exit, report) = check_json(&Rig::default().write("hinge-ok"), &["--rig", rig_arg]);
    assert_eq!((exit, codes(&report)), (0, BTreeSet::new()), "{report:#}");
    let mut rig = Rig::default();
    rig.rotations[1] = Quat::from_rotation_z(30f32.to_radians()).to_array();
    let f = only(
        "hinge",
        &rig,
        "rig-limit-violated",
        "warning",
        &["--rig", rig_arg],
    );
    assert_eq!(f["node"], 1);
    assert_eq!(f["items"], json!([1, 1]));
    let msg = f["message"].as_str().expect("message");
    assert!(msg.contains("by 20.00°"), "30° against a 10° limit: {msg}");
    // Without --rig the same file is clean.
    let (exit, report) = check_json(&rig.write("hinge"), &[]);
    assert_eq!((exit, codes(&report)), (0, BTreeSet::new()), "{report:#}");
}

#[test]
fn strict_fails_on_warnings_and_human_output_groups_by_severity() {
    let mut rig = Rig::default();
    rig.influences[2].1 = [0.5, 0.4, 0.0, 0.0];
    rig.animate_prop = true;
    rig.morph_weight = 0.0;
    let path = rig.write("three");
    let p = path.to_str().expect("utf-8");
    let text = puppetry(&["check", p]);
    assert_eq!(code_of(&text), 1);
    let stdout = String::from_utf8_lossy(&text.stdout);
    let at = |needle: &str| {
        stdout
            .find(needle)
            .unwrap_or_else(|| panic!("{needle:?} in {stdout}"))
    };
    assert!(
        stdout.starts_with(&format!("{p}: 1 error, 1 warning, 1 info")),
        "{stdout}"
    );
    assert!(at("\nerror weights-not-normalized (1)") < at("\nwarning clip-animates-non-joint (1)"));
    assert!(
        at("\nwarning clip-animates-non-joint (1)") < at("\ninfo morph-target-never-weighted (1)")
    );
    let warning_only = Rig {
        animate_prop: true,
        ..Rig::default()
    }
    .write("warning-only");
    let w = warning_only.to_str().expect("utf-8");
    assert_eq!(code_of(&puppetry(&["check", w])), 0);
    assert_eq!(code_of(&puppetry(&["check", w, "--strict"])), 1);
    assert_eq!(
        code_of(&puppetry(&["check", w, "--format", "json", "--strict"])),
        1
    );
}

#[test]
fn sarif_names_every_rule_and_locates_each_result() {
    let mut rig = Rig::default();
    rig.influences[2].1 = [0.5, 0.4, 0.0, 0.0];
    rig.morph_weight = 0.0;
    let path = rig.write("sarif");
    let out = puppetry(&["check", path.to_str().expect("utf-8"), "--format", "sarif"]);
    assert_eq!(code_of(&out), 1);
    let sarif: Value = serde_json::from_slice(&out.stdout).expect("SARIF is JSON");
    assert_eq!(sarif["version"], "2.1.0");
    assert!(
        sarif["$schema"]
            .as_str()
            .expect("$schema")
            .contains("sarif-2.1.0")
    );
    let run = &sarif["runs"][0];
    let rules = run["tool"]["driver"]["rules"].as_array().expect("rules");
    assert_eq!(rules.len(), 18, "one rule per code");
    let results = run["results"].as_array().expect("results");
    assert_eq!(results.len(), 2);
    for r in results {
        let index = r["ruleIndex"].as_u64().expect("ruleIndex") as usize;
        assert_eq!(rules[index]["id"], r["ruleId"]);
        let uri = &r["locations"][0]["physicalLocation"]["artifactLocation"]["uri"];
        assert!(uri.as_str().expect("uri").ends_with("sarif.gltf"), "{r:#}");
        assert!(r["message"]["text"].as_str().is_some_and(|t| !t.is_empty()));
    }
    assert_eq!(results[0]["ruleId"], "weights-not-normalized");
    assert_eq!(results[0]["level"], "error");
    assert_eq!(
        results[0]["locations"][0]["logicalLocations"][0]["fullyQualifiedName"],
        "/meshes/0/primitives/0/attributes/WEIGHTS_0"
    );
    assert_eq!(results[0]["properties"]["vertices"], json!([2, 2]));
    assert_eq!(results[1]["ruleId"], "morph-target-never-weighted");
    assert_eq!(results[1]["level"], "note");
}

#[test]
fn unreadable_input_exits_2_with_the_file_named() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("check_cli");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let missing = dir.join("missing.glb");
    let not_gltf = dir.join("not-gltf.gltf");
    std::fs::write(&not_gltf, "hello").expect("write");
    let bad_rig = dir.join("bad-rig.toml");
    std::fs::write(
        &bad_rig,
        "[joints.nobody]\nkind = \"hinge\"\naxis = [0, 0, 1]\n",
    )
    .expect("write");
    let model = Rig::default().write("for-bad-rig");
    let cases: [(Vec<&str>, &Path); 3] = [
        (vec![missing.to_str().expect("utf-8")], &missing),
        (vec![not_gltf.to_str().expect("utf-8")], &not_gltf),
        (
            vec![
                model.to_str().expect("utf-8"),
                "--rig",
                bad_rig.to_str().expect("utf-8"),
            ],
            &bad_rig,
        ),
    ];
    for (args, named) in cases {
        let mut argv = vec!["check"];
        argv.extend(args);
        let out = puppetry(&argv);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(code_of(&out), 2, "{argv:?}: {stderr}");
        assert!(
            stderr.contains(named.file_name().and_then(|n| n.to_str()).expect("name")),
            "{argv:?}: {stderr}"
        );
        assert!(out.stdout.is_empty(), "{argv:?}");
    }
}

/// The README's table of what `check` finds in the shared models: model path (relative to
/// `../shared/models`) → codes. Models without a row have no finding.
fn readme_table() -> Vec<(String, BTreeSet<String>)> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md");
    let begin = readme
        .find("<!-- check-table:begin -->")
        .expect("table start marker");
    let end = readme
        .find("<!-- check-table:end -->")
        .expect("table end marker");
    readme[begin..end]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            let model = cells[0].trim_matches('`').to_owned();
            let codes = cells[1].split(',').map(|c| c.trim().to_owned()).collect();
            (model, codes)
        })
        .collect()
}

#[test]
fn every_shared_model_finds_what_the_readme_table_says() {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    let table = readme_table();
    assert!(table.len() >= 5, "{table:?}");
    let mut checked = 0;
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&models)
        .expect("../shared/models beside the checkout")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let mut listed_and_found = BTreeSet::new();
    for dir in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .expect("model folder")
            .map(|e| e.expect("entry").path())
            .filter(|f| matches!(f.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")))
            .collect();
        files.sort();
        for file in files {
            let rel = file
                .strip_prefix(&models)
                .expect("under models")
                .to_str()
                .expect("utf-8")
                .to_owned();
            let (exit, report) = check_json(&file, &[]);
            let found = codes(&report);
            let expected = table
                .iter()
                .find(|(m, _)| *m == rel)
                .map(|(_, c)| c.clone())
                .unwrap_or_default();
            assert_eq!(found, expected, "{rel}: README table vs {report:#}");
            let errors = report["summary"]["error"].as_u64().expect("summary");
            assert_eq!(exit, i32::from(errors > 0), "{rel}");
            if !expected.is_empty() {
                listed_and_found.insert(rel);
            }
            checked += 1;
        }
    }
    assert!(checked >= 23, "only {checked} shared models");
    let listed: BTreeSet<String> = table.into_iter().map(|(m, _)| m).collect();
    assert_eq!(
        listed, listed_and_found,
        "every row of the table is a shared model"
    );
}
