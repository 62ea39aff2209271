//! Pose goldens in suites (`pose = true`, `pose_tolerance`): tests/pose/suite.toml run through
//! the built binary on a copy in a temporary folder (its goldens are made there with
//! `--update`, so no image golden of this suite is committed).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh folder holding tests/pose/suite.toml, with the shared models' path made absolute.
fn suite_copy(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("pose_suite")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shared = root().join("../shared");
    let text = std::fs::read_to_string(root().join("tests/pose/suite.toml"))
        .unwrap()
        .replace("../../../shared", &shared.display().to_string());
    std::fs::write(dir.join("suite.toml"), text).unwrap();
    dir
}

fn test(dir: &Path, extra: &[&str]) -> Output {
    let out = dir.join("out");
    let mut args = vec![
        "test".to_owned(),
        dir.join("suite.toml").display().to_string(),
        "--out".to_owned(),
        out.display().to_string(),
        "--jobs".to_owned(),
        "1".to_owned(),
    ];
    args.extend(extra.iter().map(|s| (*s).to_owned()));
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(&args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn updated(name: &str) -> PathBuf {
    let dir = suite_copy(name);
    let o = test(&dir, &["--update"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    dir
}

fn pose_golden(dir: &Path, shot: &str) -> PathBuf {
    dir.join("golden").join(format!("{shot}.pose.json"))
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn update_writes_pose_goldens_and_a_normal_run_passes() {
    let dir = updated("update");
    for shot in ["rigged-simple@0.5", "cesium-reach@1"] {
        let golden = read_json(&pose_golden(&dir, shot));
        assert!(golden["nodes"].as_array().is_some_and(|n| !n.is_empty()));
        assert!(
            golden["primitives"][0]["positions"]
                .as_array()
                .is_some_and(|p| !p.is_empty())
        );
        assert!(dir.join("golden").join(format!("{shot}.png")).is_file());
    }
    let o = test(&dir, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("2 passed"), "{}", stderr(&o));
    let summary = read_json(&dir.join("out/summary.json"));
    let shot = &summary["shots"][0];
    assert_eq!(shot["pose"]["passed"], true, "{shot}");
    assert_eq!(shot["pose"]["max_error"], 0.0, "{shot}");
}

#[test]
fn the_pose_golden_is_pose_json_s_document() {
    let dir = updated("same-as-pose-json");
    let model = root().join("../shared/models/RiggedSimple/RiggedSimple.glb");
    let o = Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args([
            "pose",
            &model.display().to_string(),
            "--clip",
            "0",
            "--time",
            "0.5",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let golden = std::fs::read(pose_golden(&dir, "rigged-simple@0.5")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&golden).trim(),
        String::from_utf8_lossy(&o.stdout).trim()
    );
}

#[test]
fn one_millimetre_on_one_joint_fails_naming_it_in_output_and_reports() {
    let dir = updated("millimetre");
    let path = pose_golden(&dir, "rigged-simple@0.5");
    let mut golden = read_json(&path);
    let node = golden["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["name"] == "Bone.001")
        .unwrap();
    let y = node["world"][13].as_f64().unwrap();
    node["world"][13] = serde_json::json!(y + 1e-3);
    std::fs::write(&path, serde_json::to_vec(&golden).unwrap()).unwrap();

    let o = test(&dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rigged-simple@0.5") && err.contains("Bone.001 (node 4) world[13]"),
        "{err}"
    );
    assert!(err.contains("1 node(s) and 0 vertex(es) off"), "{err}");
    assert!(err.contains("error 1.000e-3 m"), "{err}");
    assert!(err.contains("1 passed, 1 failed"), "{err}");
    let html = std::fs::read_to_string(dir.join("out/report.html")).unwrap();
    assert!(
        html.contains("Bone.001 world[13]") && html.contains("OFF"),
        "report lacks the joint"
    );
    let junit = std::fs::read_to_string(dir.join("out/junit.xml")).unwrap();
    assert!(junit.contains("<failure") && junit.contains("Bone.001 (node 4) world[13]"));
    assert!(
        dir.join("out/cases/rigged-simple@0.5/actual.pose.json")
            .is_file()
    );

    // --update puts the golden back (the image passed, so only the pose golden is written).
    let o = test(&dir, &["--update"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("wrote pose golden"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("and golden"), "{}", stderr(&o));
    assert_eq!(test(&dir, &[]).status.code(), Some(0));
}

#[test]
fn a_looser_tolerance_accepts_the_millimetre() {
    let dir = updated("loose");
    let path = pose_golden(&dir, "rigged-simple@0.5");
    let mut golden = read_json(&path);
    golden["nodes"][4]["world"][13] =
        serde_json::json!(golden["nodes"][4]["world"][13].as_f64().unwrap() + 1e-3);
    std::fs::write(&path, serde_json::to_vec(&golden).unwrap()).unwrap();
    let suite = dir.join("suite.toml");
    let text = std::fs::read_to_string(&suite).unwrap();
    // RiggedSimple's posed box is about 9.7 m across: 1e-3 m is 1e-4 of it.
    std::fs::write(
        &suite,
        text.replace("pose_tolerance = 1e-5", "pose_tolerance = 2e-4"),
    )
    .unwrap();
    let o = test(&dir, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_missing_pose_golden_is_reported_like_a_missing_image_golden() {
    let dir = updated("missing");
    std::fs::remove_file(pose_golden(&dir, "cesium-reach@1")).unwrap();
    let o = test(&dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("1 missing"), "{err}");
    assert!(
        err.contains("no pose golden") && err.contains("--update='cesium-reach'"),
        "{err}"
    );
}

#[test]
fn an_ik_case_stores_and_compares_the_ik_report() {
    let dir = updated("ik");
    let path = pose_golden(&dir, "cesium-reach@1");
    let mut golden = read_json(&path);
    let ik = &golden["ik"][0];
    assert_eq!(
        ik["chain"],
        "Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_"
    );
    assert_eq!(ik["reached"], true, "{ik}");
    assert!(ik["position_error"].as_f64().unwrap() < 1e-3, "{ik}");
    golden["ik"][0]["reached"] = serde_json::json!(false);
    std::fs::write(&path, serde_json::to_vec(&golden).unwrap()).unwrap();
    let o = test(&dir, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "IK Skeleton_arm_joint_L__4_..Skeleton_arm_joint_L__2_: reached true (golden false)"
        ),
        "{err}"
    );
}

#[test]
fn bad_pose_tolerances_are_suite_errors_with_line_and_column() {
    for (value, shown) in [("-1e-5", "-0.00001"), ("nan", "NaN"), ("inf", "inf")] {
        let dir = suite_copy(&format!("bad-{shown}"));
        let suite = dir.join("suite.toml");
        let text = std::fs::read_to_string(&suite).unwrap();
        let line = text
            .lines()
            .position(|l| l.starts_with("pose_tolerance"))
            .unwrap()
            + 1;
        std::fs::write(
            &suite,
            text.replace(
                "pose_tolerance = 1e-5",
                &format!("pose_tolerance = {value}"),
            ),
        )
        .unwrap();
        let o = test(&dir, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{value}: {err}");
        assert!(
            err.contains(&format!("suite.toml:{line}:18:")),
            "{value}: {err}"
        );
        assert!(err.contains("bad pose_tolerance"), "{value}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // In a case, and `pose` must be a boolean.
    let dir = suite_copy("bad-in-case");
    let suite = dir.join("suite.toml");
    let text = std::fs::read_to_string(&suite).unwrap();
    std::fs::write(
        &suite,
        text.replace(
            "clip = 0\ntimes = [0.5]",
            "clip = 0\ntimes = [0.5]\npose = \"yes\"",
        ),
    )
    .unwrap();
    let o = test(&dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("suite.toml:16:8:"), "{}", stderr(&o));
}
