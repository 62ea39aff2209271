//! `puppetry retarget` through the built binary: the demo's walk onto CesiumMan (a map file
//! names its joints) and CesiumMan's walk back onto the demo, each checked against a pose
//! golden (`pose --json` of the written GLB) and a 128x128 lavapipe image golden (FAILS
//! without an adapter); RobotExpressive mapped from its own joint names; bad input exits 2
//! naming the file. `PUPPETRY_UPDATE_GOLDENS=1` rewrites the goldens in `tests/retarget/`.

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

fn ok(out: &Output) -> &Output {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn fails(out: &Output, code: i32, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {stderr}");
    assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

fn temp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("retarget-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

const CESIUM: &str = "../shared/models/CesiumMan/CesiumMan.glb";
const ROBOT: &str = "../shared/models/RobotExpressive/RobotExpressive.glb";
const CESIUM_MAP: &str = "assets/retarget/cesiumman.toml";

fn update() -> bool {
    std::env::var_os("PUPPETRY_UPDATE_GOLDENS").is_some()
}

/// The numbers of a `pose --json` document: every node's world matrix and every skinned
/// position, flattened.
fn numbers(doc: &Value) -> Vec<f64> {
    let mut out = Vec::new();
    for n in doc["nodes"].as_array().expect("nodes") {
        out.extend(
            n["world"]
                .as_array()
                .expect("world")
                .iter()
                .map(|v| v.as_f64().expect("number")),
        );
    }
    for p in doc["primitives"].as_array().expect("primitives") {
        for v in p["positions"].as_array().expect("positions") {
            out.extend(
                v.as_array()
                    .expect("xyz")
                    .iter()
                    .map(|c| c.as_f64().expect("number")),
            );
        }
    }
    out
}

/// `pose --json` of `model` at `time` against `tests/retarget/<name>.pose.json`, every number
/// within 1e-5.
fn check_pose(model: &Path, clip: &str, time: &str, name: &str) -> Value {
    let out = puppetry(&["pose", s(model), "--clip", clip, "--time", time, "--json"]);
    let got: Value = serde_json::from_slice(&ok(&out).stdout).expect("pose json");
    let golden = root().join(format!("tests/retarget/{name}.pose.json"));
    if update() {
        std::fs::write(&golden, serde_json::to_vec_pretty(&got).expect("json"))
            .expect("write golden");
    }
    same_pose(&got, name);
    got
}

/// A 128x128 render of `model` at `time` against `tests/retarget/<name>.png` through
/// `puppetry diff` (FLIP thresholds).
fn check_image(model: &Path, clip: &str, time: &str, name: &str, dir: &Path) {
    let png = dir.join(format!("{name}.png"));
    ok(&puppetry(&[
        "render",
        s(model),
        "--clip",
        clip,
        "--time",
        time,
        "--size",
        "128x128",
        "--camera",
        "front",
        "-o",
        s(&png),
    ]));
    let golden = root().join(format!("tests/retarget/{name}.png"));
    if update() {
        std::fs::copy(&png, &golden).expect("write golden");
    }
    let out = puppetry(&[
        "diff",
        s(&golden),
        s(&png),
        "--mean",
        "0.005",
        "--p99",
        "0.05",
    ]);
    assert!(
        out.status.success(),
        "{name}: the render differs from {} ({:?}): {}{}",
        golden.display(),
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn pair<'a>(json: &'a Value, bone: &str) -> (&'a str, &'a str) {
    let p = json["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .find(|p| p["bone"] == bone)
        .unwrap_or_else(|| panic!("no pair for {bone}: {json}"));
    (
        p["source"].as_str().expect("name"),
        p["target"].as_str().expect("name"),
    )
}

#[test]
fn demo_walk_onto_cesiumman_and_back() {
    let dir = temp("cesium");
    let onto = dir.join("walk-on-cesium.glb");
    let out = puppetry(&[
        "retarget",
        "--clip",
        "Walk",
        "--onto",
        CESIUM,
        "--map",
        CESIUM_MAP,
        "-o",
        s(&onto),
        "--json",
    ]);
    let json: Value = serde_json::from_slice(&ok(&out).stdout).expect("json");
    assert_eq!(json["clip"], "Walk");
    assert_eq!(json["frames"], 31, "1 s at 30 fps, both ends");
    assert_eq!(pair(&json, "Hips"), ("Hips", "Skeleton_torso_joint_1"));
    assert_eq!(pair(&json, "LeftLowerLeg"), ("LeftLeg", "leg_joint_L_2"));
    assert_eq!(
        pair(&json, "RightLowerArm"),
        ("RightForeArm", "Skeleton_arm_joint_R__2_")
    );
    // Leg lengths (hips above the mean ankle height at rest): CesiumMan 0.679 − 0.086 m,
    // the demo 0.95 − 0.08 m.
    let scale = json["scale"].as_f64().expect("scale");
    assert!((scale - 0.593 / 0.87).abs() < 2e-3, "leg scale {scale}");
    let unpaired: Vec<&str> = json["unpaired_bones"]
        .as_array()
        .expect("list")
        .iter()
        .map(|b| b["bone"].as_str().expect("name"))
        .collect();
    assert_eq!(
        unpaired,
        [
            "UpperChest",
            "LeftShoulder",
            "RightShoulder",
            "LeftToes",
            "RightToes"
        ]
    );
    check_pose(&onto, "Walk", "0.25", "demo-walk-on-cesiumman@0.25");
    check_image(&onto, "Walk", "0.25", "demo-walk-on-cesiumman@0.25", &dir);

    // And back: CesiumMan's walk on the demo character (`--retarget-from` is SOURCE).
    let back = dir.join("cesium-walk-on-demo.glb");
    let out = puppetry(&[
        "retarget",
        "--retarget-from",
        CESIUM,
        "--clip",
        "0",
        "--source-map",
        CESIUM_MAP,
        "--name",
        "CesiumWalk",
        "-o",
        s(&back),
        "--json",
    ]);
    let json: Value = serde_json::from_slice(&ok(&out).stdout).expect("json");
    assert_eq!(json["clip"], "CesiumWalk");
    let back_scale = json["scale"].as_f64().expect("scale");
    assert!(
        (back_scale * scale - 1.0).abs() < 1e-5,
        "{back_scale} × {scale}"
    );
    check_pose(&back, "CesiumWalk", "1", "cesiumman-walk-on-demo@1");
    check_image(&back, "CesiumWalk", "1", "cesiumman-walk-on-demo@1", &dir);
}

#[test]
fn robot_bones_come_from_its_names() {
    let dir = temp("robot");
    let onto = dir.join("walk-on-robot.glb");
    let out = puppetry(&[
        "retarget",
        "--clip",
        "Walk",
        "--onto",
        ROBOT,
        "--root-motion",
        "in-place",
        "-o",
        s(&onto),
        "--json",
    ]);
    let json: Value = serde_json::from_slice(&ok(&out).stdout).expect("json");
    assert_eq!(pair(&json, "Hips"), ("Hips", "Hips"));
    assert_eq!(pair(&json, "Spine"), ("Spine", "Abdomen"));
    assert_eq!(pair(&json, "LeftUpperArm"), ("LeftUpperArm", "UpperArm.L"));
    assert_eq!(pair(&json, "RightUpperLeg"), ("RightUpLeg", "UpperLeg.R"));
    let info = puppetry(&["info", s(&onto)]);
    assert!(String::from_utf8_lossy(&ok(&info).stdout).contains("Walk"));
}

#[test]
fn extract_moves_root_motion_to_the_node_above_the_hips() {
    let dir = temp("extract");
    let onto = dir.join("walk-extract.glb");
    let out = puppetry(&[
        "retarget",
        "--clip",
        "Walk",
        "--onto",
        CESIUM,
        "--map",
        CESIUM_MAP,
        "--root-motion",
        "extract",
        "-o",
        s(&onto),
        "--json",
    ]);
    let json: Value = serde_json::from_slice(&ok(&out).stdout).expect("json");
    assert_eq!(json["root_node"], "Armature");
    assert_eq!(json["root_motion"], "extract");
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let dir = temp("bad");
    let o = dir.join("x.glb");
    let out = s(&o);
    fails(
        &puppetry(&["retarget", "--clip", "Walk", "--onto", CESIUM, "-o", out]),
        2,
        "the target skeleton has no Hips joint",
    );
    fails(
        &puppetry(&["retarget", "--clip", "Run", "--onto", ROBOT, "-o", out]),
        2,
        "no clip \"Run\"",
    );
    let map = dir.join("bad.toml");
    std::fs::write(
        &map,
        "[map]\nHips = \"Skeleton_torso_joint_1\"\nLeftArm = \"x\"\n",
    )
    .expect("write");
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            CESIUM,
            "--map",
            s(&map),
            "-o",
            out,
        ]),
        2,
        "bad.toml:3:1: `LeftArm` is not a humanoid bone",
    );
    std::fs::write(&map, "[map]\nHips = \"Pelvis\"\n").expect("write");
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            CESIUM,
            "--map",
            s(&map),
            "-o",
            out,
        ]),
        2,
        "bad.toml:2:8: Hips = \"Pelvis\": the skeleton has no joint named \"Pelvis\"",
    );
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            ROBOT,
            "--map",
            "nope.toml",
            "-o",
            out,
        ]),
        2,
        "nope.toml",
    );
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            ROBOT,
            "--root-motion",
            "sideways",
            "-o",
            out,
        ]),
        2,
        "expected keep, in-place or extract",
    );
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            ROBOT,
            "--retarget-fps",
            "0",
            "-o",
            out,
        ]),
        2,
        "bad fps 0",
    );
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--root-motion",
            "extract",
            "-o",
            out,
        ]),
        2,
        "is a root; use keep or in-place",
    );
    fails(
        &puppetry(&[
            "retarget",
            "--clip",
            "Walk",
            "--onto",
            "assets/bvh/wave.bvh",
            "-o",
            out,
        ]),
        2,
        "a .bvh file is motion only",
    );
    fails(
        &puppetry(&["retarget", "--onto", ROBOT, "-o", out]),
        2,
        "--clip",
    );
    assert!(!o.exists(), "nothing written on failure");
}

/// Compares a `pose --json` document's numbers with golden `name` (1e-5).
fn same_pose(got: &Value, name: &str) {
    let golden = root().join(format!("tests/retarget/{name}.pose.json"));
    let want: Value = serde_json::from_slice(&std::fs::read(&golden).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (PUPPETRY_UPDATE_GOLDENS=1 writes it)",
            golden.display()
        )
    }))
    .expect("golden json");
    let (a, b) = (numbers(got), numbers(&want));
    assert_eq!(a.len(), b.len(), "{name}: a different pose document shape");
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-5,
        "{name}: pose differs from its golden by {worst}"
    );
}

/// `--retarget-from` on `pose`, `render` and a suite case plays the same clip that
/// `puppetry retarget` writes: the pose and image goldens of
/// [`demo_walk_onto_cesiumman_and_back`] hold for the demo's walk retargeted on the fly onto
/// CesiumMan, and CesiumMan's walk onto the demo.
#[test]
fn retarget_from_in_pose_render_and_suites_matches_the_retarget_command() {
    let dir = temp("from");
    let walk_on_cesium = [
        CESIUM,
        "--retarget-from",
        "assets/demo.glb",
        "--map",
        CESIUM_MAP,
        "--clip",
        "Walk",
        "--time",
        "0.25",
    ];
    let out = puppetry(&[&["pose"][..], &walk_on_cesium, &["--json"]].concat());
    let got: Value = serde_json::from_slice(&ok(&out).stdout).expect("pose json");
    assert_eq!(got["clip"]["name"], "Walk (retargeted from demo.glb)");
    assert_eq!(got["clip"]["index"], 1, "after CesiumMan's own clip");
    same_pose(&got, "demo-walk-on-cesiumman@0.25");

    // Onto the demo character: CesiumMan's walk.
    let out = puppetry(&[
        "pose",
        "assets/demo.glb",
        "--retarget-from",
        CESIUM,
        "--source-map",
        CESIUM_MAP,
        "--clip",
        "0",
        "--time",
        "1",
        "--json",
    ]);
    let got: Value = serde_json::from_slice(&ok(&out).stdout).expect("pose json");
    same_pose(&got, "cesiumman-walk-on-demo@1");

    let png = dir.join("render.png");
    let size = ["--size", "128x128", "--camera", "front", "-o", s(&png)];
    ok(&puppetry(
        &[&["render"][..], &walk_on_cesium, &size].concat(),
    ));
    let golden = root().join("tests/retarget/demo-walk-on-cesiumman@0.25.png");
    let diff =
        |a: &Path, b: &Path| puppetry(&["diff", s(a), s(b), "--mean", "0.005", "--p99", "0.05"]);
    ok(&diff(&golden, &png));

    // A suite case: `retarget_from` and `map` relative to the suite file.
    let suite_dir = dir.join("suite");
    std::fs::create_dir_all(suite_dir.join("golden")).expect("dir");
    std::fs::copy(root().join(CESIUM_MAP), suite_dir.join("cesium.toml")).expect("copy");
    std::fs::copy(root().join("assets/demo.glb"), suite_dir.join("demo.glb")).expect("copy");
    std::fs::copy(&golden, suite_dir.join("golden/walk-on-cesium@0.25.png")).expect("copy");
    let cesium = root().join(CESIUM);
    let suite = suite_dir.join("suite.toml");
    std::fs::write(
        &suite,
        format!(
            "[[case]]\nname = \"walk-on-cesium\"\nmodel = {:?}\nretarget_from = \"demo.glb\"\n\
             map = \"cesium.toml\"\nclip = \"Walk\"\ntimes = [0.25]\nsize = \"128x128\"\n\
             camera = \"front\"\nthreshold = {{ mean = 0.005, p99 = 0.05 }}\n",
            s(&cesium)
        ),
    )
    .expect("suite");
    let out = puppetry(&["test", s(&suite), "--out", s(&dir.join("out"))]);
    assert!(
        out.status.success(),
        "suite failed ({:?}): {}{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );

    // Bad input names the option and exits 2.
    fails(
        &puppetry(&[
            "render",
            CESIUM,
            "--retarget-from",
            "assets/demo.glb",
            "-o",
            s(&png),
        ]),
        2,
        "retarget_from needs clip",
    );
    fails(
        &puppetry(&[
            "render",
            CESIUM,
            "--map",
            CESIUM_MAP,
            "--clip",
            "0",
            "-o",
            s(&png),
        ]),
        2,
        "map and source_map are joint maps for retarget_from",
    );
    fails(
        &puppetry(&[
            "render",
            CESIUM,
            "--retarget-from",
            "no-such.bvh",
            "--clip",
            "0",
            "-o",
            s(&png),
        ]),
        2,
        "no-such.bvh",
    );
    // CesiumMan has no Hips without its map file.
    fails(
        &puppetry(&[
            "render",
            CESIUM,
            "--retarget-from",
            "assets/demo.glb",
            "--clip",
            "Walk",
            "-o",
            s(&png),
        ]),
        2,
        "the target skeleton has no Hips joint",
    );
    std::fs::write(
        &suite,
        format!(
            "[[case]]\nname = \"x\"\nmodel = {:?}\nretarget_from = \"demo.glb\"\ntimes = [0]\n",
            s(&cesium)
        ),
    )
    .expect("suite");
    fails(
        &puppetry(&["test", s(&suite), "--out", s(&dir.join("out2"))]),
        2,
        "retarget_from needs clip",
    );
}

/// A script's `retarget(...)` (assets/scripts/retarget-walk.rhai) plays the demo's walk on
/// CesiumMan as `puppetry retarget` writes it: the same pose golden.
#[test]
fn script_retarget_plays_the_retargeted_walk() {
    let out = puppetry(&[
        "pose",
        CESIUM,
        "--script",
        "assets/scripts/retarget-walk.rhai",
        "--time",
        "0.25",
        "--json",
    ]);
    let got: Value = serde_json::from_slice(&ok(&out).stdout).expect("pose json");
    same_pose(&got, "demo-walk-on-cesiumman@0.25");
    let dir = temp("script");
    let script = dir.join("bad.rhai");
    std::fs::write(&script, "fn setup() { retarget(\"nowhere.glb\", 0); }\n").expect("write");
    fails(
        &puppetry(&["pose", CESIUM, "--script", s(&script), "--json"]),
        2,
        "nowhere.glb",
    );
}
