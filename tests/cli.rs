//! End-to-end tests of the command line: every shared model through `info` and `pose`,
//! values known independently, and clean failures on bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models")
}

fn puppetry(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .output()
        .expect("run puppetry")
}

fn json_of(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "puppetry failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Every model file under ../shared/models.
fn all_models() -> Vec<PathBuf> {
    let mut found = Vec::new();
    for dir in std::fs::read_dir(models()).expect("../shared/models beside the checkout") {
        let dir = dir.expect("dir entry").path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).expect("model folder") {
            let f = f.expect("entry").path();
            if matches!(f.extension().and_then(|e| e.to_str()), Some("glb" | "gltf")) {
                found.push(f);
            }
        }
    }
    found.sort();
    assert!(
        found.len() >= 23,
        "expected the shared models, found {}",
        found.len()
    );
    found
}

#[test]
fn info_and_pose_run_on_every_shared_model() {
    for model in all_models() {
        let m = model.to_str().expect("utf-8 path");
        let info = json_of(&puppetry(&["info", m, "--json"]));
        assert!(
            info["nodes"].as_array().is_some_and(|n| !n.is_empty()),
            "{m}: no nodes"
        );
        let text = puppetry(&["info", m]);
        assert!(text.status.success(), "{m}: info text failed");
        let clips = info["clips"].as_array().map_or(0, Vec::len);
        let mut runs = vec![vec!["pose", m, "--json"]];
        if clips > 0 {
            runs.push(vec!["pose", m, "--json", "--clip", "0", "--time", "0.5"]);
        }
        for args in runs {
            let pose = json_of(&puppetry(&args));
            let nodes = pose["nodes"].as_array().expect("nodes");
            assert_eq!(
                nodes.len(),
                info["nodes"].as_array().map_or(0, Vec::len),
                "{m}"
            );
            for n in nodes {
                let w = n["world"].as_array().expect("world");
                assert_eq!(w.len(), 16);
                assert!(
                    w.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
                    "{m}: NaN in world"
                );
            }
            for p in pose["primitives"].as_array().expect("primitives") {
                for v in p["positions"].as_array().expect("positions") {
                    assert!(
                        v.as_array()
                            .expect("xyz")
                            .iter()
                            .all(|x| x.as_f64().is_some_and(f64::is_finite)),
                        "{m}: non-finite position"
                    );
                }
            }
        }
    }
}

fn position(pose: &Value, prim: usize, vertex: usize) -> [f64; 3] {
    let v = &pose["primitives"][prim]["positions"][vertex];
    [0, 1, 2].map(|i| v[i].as_f64().expect("number"))
}

fn assert_close(actual: [f64; 3], expected: [f64; 3], tol: f64, what: &str) {
    let d = (0..3)
        .map(|i| (actual[i] - expected[i]).abs())
        .fold(0.0, f64::max);
    assert!(
        d <= tol,
        "{what}: got {actual:?}, expected {expected:?} (off by {d:e})"
    );
}

/// SimpleSkin, as the glTF tutorial's skinning chapter works it out: joint 1 at the
/// origin, joint 2 one metre up, its inverse bind matrix a translation by -1 in y; the
/// animation turns joint 2 about z. A vertex with weights (w0, w1) lands at
/// w0·p + w1·(T(0,1,0)·Rz(θ)·T(0,-1,0)·p).
#[test]
fn simple_skin_matches_the_tutorial_math() {
    let model = models().join("SimpleSkin/SimpleSkin.gltf");
    let m = model.to_str().expect("utf-8");
    let rest: [[f64; 3]; 10] = [
        [-0.5, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [-0.5, 0.5, 0.0],
        [0.5, 0.5, 0.0],
        [-0.5, 1.0, 0.0],
        [0.5, 1.0, 0.0],
        [-0.5, 1.5, 0.0],
        [0.5, 1.5, 0.0],
        [-0.5, 2.0, 0.0],
        [0.5, 2.0, 0.0],
    ];
    let w1 = [0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0];
    // Key 1 at t = 0.5 is (0, 0, 0.383, 0.924): a turn of 2·atan2(0.383, 0.924) about z;
    // key 2 at t = 1.0 is (0, 0, 0.707, 0.707): exactly 90°. t = 0.25 is half way to key 1.
    let key1 = 2.0 * 0.383f64.atan2(0.924);
    for (time, theta) in [
        ("1.0", std::f64::consts::FRAC_PI_2),
        ("0.25", key1 / 2.0),
        ("0.5", key1),
    ] {
        let pose = json_of(&puppetry(&[
            "pose", m, "--clip", "0", "--time", time, "--json",
        ]));
        let (s, c) = theta.sin_cos();
        for (v, p) in rest.iter().enumerate() {
            let (x, y) = (p[0], p[1] - 1.0);
            let turned = [c * x - s * y, s * x + c * y + 1.0, 0.0];
            let expected = [0, 1, 2].map(|i| (1.0 - w1[v]) * p[i] + w1[v] * turned[i]);
            assert_close(
                position(&pose, 0, v),
                expected,
                1e-5,
                &format!("t={time} vertex {v}"),
            );
        }
    }
    // The rest pose is the bind pose.
    let pose = json_of(&puppetry(&["pose", m, "--json"]));
    for (v, p) in rest.iter().enumerate() {
        assert_close(position(&pose, 0, v), *p, 1e-6, &format!("rest vertex {v}"));
    }
}

#[test]
fn clip_by_name_and_unknown_clip() {
    let fox = models().join("Fox/Fox.glb");
    let f = fox.to_str().expect("utf-8");
    let by_name = json_of(&puppetry(&[
        "pose", f, "--clip", "Walk", "--time", "0.3", "--json",
    ]));
    assert_eq!(by_name["clip"]["name"], "Walk");
    let index = by_name["clip"]["index"].as_u64().expect("index") as usize;
    let by_index = json_of(&puppetry(&[
        "pose",
        f,
        "--clip",
        &index.to_string(),
        "--time",
        "0.3",
        "--json",
    ]));
    assert_eq!(by_name["nodes"], by_index["nodes"]);
    let bad = puppetry(&["pose", f, "--clip", "Moonwalk", "--json"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("Moonwalk") && err.contains("Survey"), "{err}");
}

#[test]
fn bad_files_exit_2_with_the_file_named() {
    let dir = std::env::temp_dir().join(format!("puppetry-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.glb", Vec::new()),
        ("notjson.gltf", b"{ this is not json".to_vec()),
        (
            "truncated.glb",
            b"glTF\x02\x00\x00\x00\xff\x00\x00\x00".to_vec(),
        ),
        (
            "escape.gltf",
            br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"../../etc/passwd","byteLength":4}]}"#
                .to_vec(),
        ),
    ];
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("write");
        for cmd in ["info", "pose"] {
            let out = puppetry(&[cmd, path.to_str().expect("utf-8")]);
            assert_eq!(out.status.code(), Some(2), "{cmd} {name}: {out:?}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains(name),
                "{cmd} {name}: error does not name the file: {err}"
            );
            assert!(!err.contains("panicked"), "{cmd} {name}: panic: {err}");
        }
    }
    let missing = puppetry(&["info", "/nonexistent/model.glb"]);
    assert_eq!(missing.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_has_an_example_on_every_command() {
    for cmd in ["info", "pose"] {
        let out = puppetry(&[cmd, "--help"]);
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Example"), "{cmd} --help has no example");
    }
}

/// World matrix of a glTF node in a pose.
fn world_of(pose: &Value, node: u64) -> [f64; 16] {
    let n = pose["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["node"] == node)
        .unwrap_or_else(|| panic!("node {node} not in pose"));
    let w = n["world"].as_array().expect("world");
    std::array::from_fn(|i| w[i].as_f64().expect("number"))
}

/// InterpolationTest: each animation drives one root node. Expected values worked out from
/// the keys in the file by the glTF formulas (STEP holds; LINEAR lerps / slerps; CUBICSPLINE
/// is Hermite with tangents scaled by the key interval), written out here as numbers.
#[test]
fn interpolation_test_step_linear_cubic() {
    let model = models().join("InterpolationTest/InterpolationTest.glb");
    let m = model.to_str().expect("utf-8");
    let info = json_of(&puppetry(&["info", m, "--json"]));
    let clip = |name: &str| {
        info["clips"]
            .as_array()
            .expect("clips")
            .iter()
            .position(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("no clip {name}"))
            .to_string()
    };
    let pose = |name: &str, t: &str| {
        json_of(&puppetry(&[
            "pose",
            m,
            "--clip",
            &clip(name),
            "--time",
            t,
            "--json",
        ]))
    };
    let scale_x = |w: [f64; 16]| (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let angle_z = |w: [f64; 16]| w[1].atan2(w[0]).to_degrees();
    let y = |w: [f64; 16]| w[13];
    let close = |a: f64, e: f64, tol: f64, what: &str| {
        assert!((a - e).abs() <= tol, "{what}: got {a}, expected {e}")
    };

    // t = 0.6 lies between keys 1 and 2 of every sampler.
    close(
        scale_x(world_of(&pose("Step Scale", "0.6"), 0)),
        0.5,
        1e-6,
        "STEP scale",
    );
    close(
        scale_x(world_of(&pose("Linear Scale", "0.6"), 3)),
        0.7,
        1e-5,
        "LINEAR scale",
    );
    close(
        scale_x(world_of(&pose("CubicSpline Scale", "0.6"), 4)),
        0.676,
        1e-5,
        "CUBICSPLINE scale",
    );
    close(
        angle_z(world_of(&pose("Step Rotation", "0.6"), 5)),
        -45.0,
        1e-4,
        "STEP rotation",
    );
    close(
        angle_z(world_of(&pose("Linear Rotation", "0.6"), 7)),
        -63.0,
        1e-3,
        "LINEAR rotation",
    );
    close(
        angle_z(world_of(&pose("CubicSpline Rotation", "0.6"), 6)),
        -59.649384,
        1e-3,
        "CUBICSPLINE rotation",
    );
    close(
        y(world_of(&pose("Step Translation", "0.6"), 8)),
        10.0,
        1e-6,
        "STEP translation",
    );
    close(
        y(world_of(&pose("Linear Translation", "0.6"), 10)),
        8.24,
        1e-4,
        "LINEAR translation",
    );
    close(
        y(world_of(&pose("CubicSpline Translation", "0.6"), 9)),
        8.358272,
        1e-4,
        "CUBICSPLINE translation",
    );
    // Before the first key (0.0417 s) the first value holds; after the last, the last.
    close(
        scale_x(world_of(&pose("Step Scale", "0.0"), 0)),
        1.0,
        1e-6,
        "before first key",
    );
    close(
        scale_x(world_of(&pose("Linear Scale", "5.0"), 3)),
        1.0,
        1e-6,
        "after last key",
    );
    close(
        y(world_of(&pose("Step Translation", "5.0"), 8)),
        6.0,
        1e-6,
        "after last key",
    );
    close(
        angle_z(world_of(&pose("Linear Rotation", "5.0"), 7)).abs(),
        180.0,
        1e-3,
        "after last key",
    );
}

fn node_translation(pose: &Value, name: &str) -> [f64; 3] {
    let w = world_of_name(pose, name);
    [w[12], w[13], w[14]]
}

#[test]
fn pose_ik_reaches_with_every_solver_and_reports() {
    let model = models().join("CesiumMan/CesiumMan.glb");
    let m = model.to_str().expect("utf-8");
    let chain = "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_";
    let target = [0.3, 0.8, 0.2];
    let ik = format!("{chain}=0.3,0.8,0.2");
    for solver in ["two-bone", "ccd", "fabrik", "jt", "pinv", "dls", "sdls"] {
        let pose = json_of(&puppetry(&[
            "pose", m, "--clip", "0", "--time", "1.0", "--ik", &ik, "--solver", solver, "--json",
        ]));
        let report = &pose["ik"][0];
        assert_eq!(report["chain"], chain);
        assert_eq!(report["solver"], solver);
        assert_eq!(report["reached"], true, "{solver}: {report}");
        let err = report["position_error"].as_f64().expect("error");
        let hand = node_translation(&pose, "Skeleton_arm_joint_L__2_");
        let d = (0..3)
            .map(|i| (hand[i] - target[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d <= 1e-4,
            "{solver}: hand at {hand:?}, {d:e} from the target"
        );
        assert!(
            (d - err).abs() < 1e-5,
            "{solver}: reported error {err} but measured {d}"
        );
    }
    // Unreachable: not reached, chain stretched toward the target, no NaN.
    let far = json_of(&puppetry(&[
        "pose",
        m,
        "--ik",
        &format!("{chain}=0.3,0.1,3.0"),
        "--json",
    ]));
    assert_eq!(far["ik"][0]["reached"], false);
    let root = node_translation(&far, "Skeleton_arm_joint_L__4_");
    let hand = node_translation(&far, "Skeleton_arm_joint_L__2_");
    let dir = |a: [f64; 3], b: [f64; 3]| {
        let v = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / l)
    };
    let (to_hand, to_target) = (dir(root, hand), dir(root, [0.3, 0.1, 3.0]));
    let cos = (0..3).map(|i| to_hand[i] * to_target[i]).sum::<f64>();
    assert!(
        cos > 0.99,
        "the arm does not point at the unreachable target (cos {cos})"
    );
}

#[test]
fn pose_ik_weight_blends_against_the_clip() {
    let model = models().join("CesiumMan/CesiumMan.glb");
    let m = model.to_str().expect("utf-8");
    let ik = "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_=0.3,0.8,0.2";
    let clip = json_of(&puppetry(&[
        "pose", m, "--clip", "0", "--time", "1.0", "--json",
    ]));
    let zero = json_of(&puppetry(&[
        "pose",
        m,
        "--clip",
        "0",
        "--time",
        "1.0",
        "--ik",
        ik,
        "--ik-weight",
        "0",
        "--json",
    ]));
    assert_eq!(
        clip["nodes"], zero["nodes"],
        "weight 0 must give the clip pose exactly"
    );
    let half = json_of(&puppetry(&[
        "pose",
        m,
        "--clip",
        "0",
        "--time",
        "1.0",
        "--ik",
        ik,
        "--ik-weight",
        "0.5",
        "--json",
    ]));
    let (a, b) = (
        node_translation(&clip, "Skeleton_arm_joint_L__2_"),
        node_translation(&half, "Skeleton_arm_joint_L__2_"),
    );
    assert!(
        (0..3).any(|i| (a[i] - b[i]).abs() > 1e-3),
        "weight 0.5 moved nothing"
    );
}

#[test]
fn pose_ik_bad_requests_exit_2() {
    let model = models().join("CesiumMan/CesiumMan.glb");
    let m = model.to_str().expect("utf-8");
    for (ik, needle) in [
        ("Nope..Skeleton_arm_joint_L__2_=0,1,0", "Nope"),
        ("leg_joint_L_1..Skeleton_arm_joint_L__2_=0,1,0", "ancestor"),
        (
            "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_=0,x,0",
            "x",
        ),
        (
            "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_=0,1",
            "expected 3 finite numbers",
        ),
        (
            "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_=0,nan,0",
            "finite",
        ),
    ] {
        let out = puppetry(&["pose", m, "--ik", ik, "--json"]);
        assert_eq!(out.status.code(), Some(2), "{ik}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{ik}: {err}");
    }
    let out = puppetry(&[
        "pose",
        m,
        "--ik",
        "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_=0,1,0",
        "--solver",
        "magic",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// `puppetry rig` on the lecture's planar arm: the exported model's effector sits where the
/// lecture's forward kinematics puts it, E = (l1 cos θ1 + l2 cos(θ1+θ2), l1 sin θ1 +
/// l2 sin(θ1+θ2)) in the DH base frame, with θ1, θ2 read off the joints' frames, at every
/// sampled time; and two-bone IK on it lands on the closed-form elbow angle.
#[test]
fn rig_builds_the_lecture_planar_arm() {
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/rigs/planar-arm.toml");
    let out = std::env::temp_dir().join(format!("puppetry-arm-{}.glb", std::process::id()));
    let o = out.to_str().expect("utf-8");
    let built = puppetry(&["rig", rig.to_str().expect("utf-8"), "-o", o]);
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    let (l1, l2) = (0.6, 0.4);
    // Everything is measured in the DH base frame (the model stands the base up on a
    // pedestal): p_base = R_base^T (p_world - t_base).
    let base_frame = |pose: &Value| {
        let w = world_of_name(pose, "base");
        let to_base = move |p: [f64; 3]| {
            let d = [p[0] - w[12], p[1] - w[13], p[2] - w[14]];
            [0, 1, 2].map(|c| (0..3).map(|r| w[4 * c + r] * d[r]).sum::<f64>())
        };
        let dir_to_base =
            move |v: [f64; 3]| [0, 1, 2].map(|c| (0..3).map(|r| w[4 * c + r] * v[r]).sum::<f64>());
        (to_base, dir_to_base)
    };
    let rest = json_of(&puppetry(&["pose", o, "--json"]));
    let (to_base, _) = base_frame(&rest);
    assert_close(
        to_base(node_translation(&rest, "effector")),
        [l1 + l2, 0.0, 0.0],
        1e-5,
        "rest effector",
    );
    for t in ["0.3", "1.1", "2.6", "3.9"] {
        let pose = json_of(&puppetry(&[
            "pose", o, "--clip", "0", "--time", t, "--json",
        ]));
        let (to_base, dir_to_base) = base_frame(&pose);
        let frame_angle = |name: &str| {
            let w = world_of_name(&pose, name);
            let x = dir_to_base([w[0], w[1], w[2]]);
            x[1].atan2(x[0])
        };
        let t1 = frame_angle("shoulder");
        let t2 = frame_angle("elbow") - t1;
        let e = [
            l1 * t1.cos() + l2 * (t1 + t2).cos(),
            l1 * t1.sin() + l2 * (t1 + t2).sin(),
            0.0,
        ];
        assert_close(
            to_base(node_translation(&pose, "effector")),
            e,
            1e-5,
            &format!("effector at t={t}"),
        );
    }
    // Closed-form IK: for a target (x, y) in the base frame, cos θ2 = (x² + y² − l1² −
    // l2²) / (2 l1 l2). The target is given in world space.
    let (x, y) = (0.5, 0.45);
    let w = world_of_name(&rest, "base");
    let world_target = [0, 1, 2].map(|r| w[r] * x + w[4 + r] * y + w[12 + r]);
    let ik = format!(
        "shoulder..effector={},{},{}",
        world_target[0], world_target[1], world_target[2]
    );
    let r = rig.to_str().expect("utf-8");
    let solved = json_of(&puppetry(&[
        "pose", o, "--rig", r, "--ik", &ik, "--solver", "two-bone", "--json",
    ]));
    assert_eq!(solved["ik"][0]["reached"], true, "{}", solved["ik"]);
    let (to_base, _) = base_frame(&solved);
    assert_close(
        to_base(node_translation(&solved, "effector")),
        [x, y, 0.0],
        1e-5,
        "IK effector",
    );
    let elbow = to_base(node_translation(&solved, "elbow"));
    assert!(
        elbow[2].abs() < 1e-5,
        "the hinges keep the arm in its plane: elbow at {elbow:?}"
    );
    let relative = ((y - elbow[1]).atan2(x - elbow[0]) - elbow[1].atan2(elbow[0])).abs();
    let relative = relative.min(2.0 * std::f64::consts::PI - relative);
    let closed = ((x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).acos();
    assert!(
        (relative - closed).abs() < 1e-4,
        "elbow angle {relative} vs closed form {closed}"
    );
    std::fs::remove_file(&out).ok();
}

fn world_of_name(pose: &Value, name: &str) -> [f64; 16] {
    let n = pose["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["name"] == name)
        .unwrap_or_else(|| panic!("no node {name}"));
    std::array::from_fn(|i| n["world"][i].as_f64().expect("number"))
}
