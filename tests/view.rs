//! `puppetry view` in a real window (X11; `xvfb-run` is spawned when `DISPLAY` is unset)
//! on lavapipe: its 3-D view screenshot matches `puppetry render` with the same settings
//! (FLIP within the regression defaults), and a replayed drag of an IK target moves the
//! chain. No display and no `xvfb-run` is a failure, not a skip.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn model(rel: &str) -> String {
    root()
        .join("../shared/models")
        .join(rel)
        .to_str()
        .expect("utf-8 path")
        .to_owned()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-view-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `puppetry ARGS`; with `window`, under xvfb-run when there is no display.
///
/// Mesa 22.3's lavapipe corrupts its heap intermittently with `LP_NATIVE_VECTOR_WIDTH=128`
/// (which `.cargo/config.toml` sets for goldens); both images here are made on this
/// machine in this test, so they run at lavapipe's native width.
fn puppetry(args: &[&str], window: bool) -> Output {
    let exe = env!("CARGO_BIN_EXE_puppetry");
    let has_display = std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty());
    let mut cmd = if window && !has_display {
        let found = Command::new("sh")
            .args(["-c", "command -v xvfb-run"])
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            found,
            "no DISPLAY and no xvfb-run: apt-get install xvfb xauth to run the viewer tests"
        );
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24", exe]);
        c
    } else {
        Command::new(exe)
    };
    cmd.args(args)
        .current_dir(root())
        .env_remove("LP_NATIVE_VECTOR_WIDTH");
    cmd.output().expect("run puppetry")
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> image::RgbaImage {
    puppetry_regress::read_png(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .0
}

fn assert_matches_render(model_path: &str, clip: &str, time: &str, size: &str) {
    assert_matches_render_with(model_path, clip, time, size, &[]);
}

/// As [`assert_matches_render`], with `extra` options given to both commands.
fn assert_matches_render_with(
    model_path: &str,
    clip: &str,
    time: &str,
    size: &str,
    extra: &[&str],
) {
    let d = temp(&format!("{clip}-{time}-{}", extra.len()));
    let view = d.join("view.png");
    let render = d.join("render.png");
    let mut base = vec![model_path, "--clip", clip, "--time", time, "--size", size];
    base.extend_from_slice(extra);
    let mut args = base.clone();
    args.extend([
        "--screenshot",
        view.to_str().unwrap(),
        "--after-frames",
        "3",
    ]);
    ok(&puppetry(&[&["view"], args.as_slice()].concat(), true));
    let mut args = base.clone();
    args.extend(["-o", render.to_str().unwrap()]);
    ok(&puppetry(&[&["render"], args.as_slice()].concat(), false));
    let (a, b) = (read(&view), read(&render));
    let c = puppetry_regress::compare(&a, &b, puppetry_regress::Thresholds::default())
        .expect("compare");
    assert!(
        c.identical || (c.whole.mean <= 0.02 && c.foreground.mean <= 0.02),
        "view screenshot differs from render: {c:?}"
    );
}

#[test]
fn screenshot_matches_render_cesium_man() {
    assert_matches_render(&model("CesiumMan/CesiumMan.glb"), "0", "0.5", "256x256");
}

#[test]
fn screenshot_matches_render_fox_wide() {
    assert_matches_render(&model("Fox/Fox.glb"), "Walk", "0.3", "320x200");
}

/// `--retarget-from`: the demo's walk played on CesiumMan in the viewer, as `render` draws it.
#[test]
fn screenshot_matches_render_retargeted_walk() {
    assert_matches_render_with(
        &model("CesiumMan/CesiumMan.glb"),
        "Walk",
        "0.25",
        "160x160",
        &[
            "--retarget-from",
            "assets/demo.glb",
            "--map",
            "assets/retarget/cesiumman.toml",
        ],
    );
}

#[test]
fn replayed_drag_moves_the_ik_chain() {
    let d = temp("drag");
    let replay = d.join("drag.jsonl");
    let report = d.join("report.json");
    let chain = "LeftUpperArm..LeftHand";
    let mut lines = vec![
        format!(r#"{{"frame": 2, "event": "move", "at": "target:{chain}"}}"#),
        r#"{"frame": 3, "event": "press", "button": "left"}"#.to_owned(),
    ];
    for k in 1..=10 {
        lines.push(format!(
            r#"{{"frame": {}, "event": "move", "dy": -3}}"#,
            3 + k
        ));
    }
    lines.push(r#"{"frame": 15, "event": "release", "button": "left"}"#.to_owned());
    lines.push(r#"{"frame": 18, "event": "quit"}"#.to_owned());
    std::fs::write(&replay, lines.join("\n")).unwrap();
    ok(&puppetry(
        &[
            "view",
            "--paused",
            "--size",
            "320x320",
            "--chain",
            chain,
            "--solver",
            "dls",
            "--replay",
            replay.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
        ],
        true,
    ));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    let v = |x: &serde_json::Value| {
        glam::Vec3::from_array([0, 1, 2].map(|i| x[i].as_f64().unwrap() as f32))
    };
    let (first, last) = (&r["initial_chains"][0], &r["chains"][0]);
    let (t0, t1, e0, e1) = (
        v(&first["target"]),
        v(&last["target"]),
        v(&first["effector"]),
        v(&last["effector"]),
    );
    assert!((t0 - e0).length() < 1e-4, "target starts on the effector");
    assert!(
        t1.y - t0.y > 0.08,
        "dragging up raised the target only from {t0} to {t1}"
    );
    assert!(
        (e1 - e0).length() > 0.08,
        "the effector moved only {} m",
        (e1 - e0).length()
    );
    assert!(
        (e1 - t1).length() < 0.01,
        "effector {e1} did not follow the target {t1}"
    );
    assert_eq!(last["reached"], true);
}

#[test]
fn bad_model_exits_2_without_a_window() {
    let out = puppetry(
        &["view", "/nonexistent/x.glb", "--screenshot", "/tmp/x.png"],
        false,
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/x.glb"));
}

/// `puppetry view --shading weights=JOINT`: the screenshot is `puppetry render`'s picture
/// with the same shading; clicking another joint in the 3-D view (a replayed click on its
/// dot: the same selection the joint tree sets) switches the heat map and the legend to it.
#[test]
fn weights_view_follows_the_picked_joint() {
    let d = temp("weights-pick");
    let m = model("CesiumMan/CesiumMan.glb");
    let base = [
        m.as_str(),
        "--clip",
        "0",
        "--time",
        "0.5",
        "--size",
        "192x192",
    ];
    let render = |joint: &str| {
        let out = d.join(format!("render-{joint}.png"));
        let shading = format!("weights={joint}");
        let mut args = vec!["render"];
        args.extend(base);
        args.extend(["--shading", &shading, "-o", out.to_str().unwrap()]);
        ok(&puppetry(&args, false));
        read(&out)
    };
    let same = |a: &image::RgbaImage, b: &image::RgbaImage| {
        let c = puppetry_regress::compare(a, b, puppetry_regress::Thresholds::default())
            .expect("compare");
        c.identical || (c.whole.mean <= 0.02 && c.foreground.mean <= 0.02)
    };
    let (first, picked) = ("Skeleton_torso_joint_2", "leg_joint_L_5");

    // As started: the joint from --shading.
    let view = d.join("view.png");
    let mut args = vec!["view", "--paused"];
    args.extend(base);
    args.extend([
        "--shading",
        "weights=Skeleton_torso_joint_2",
        "--screenshot",
        view.to_str().unwrap(),
        "--after-frames",
        "3",
    ]);
    ok(&puppetry(&args, true));
    let want_first = render(first);
    assert!(same(&read(&view), &want_first), "view differs from render");

    // A click on another joint's dot.
    let replay = d.join("pick.jsonl");
    let report = d.join("report.json");
    std::fs::write(
        &replay,
        [
            format!(r#"{{"frame": 2, "event": "move", "at": "joint:{picked}"}}"#),
            r#"{"frame": 3, "event": "press", "button": "left"}"#.to_owned(),
            r#"{"frame": 4, "event": "release", "button": "left"}"#.to_owned(),
        ]
        .join("\n"),
    )
    .unwrap();
    let picked_png = d.join("picked.png");
    let mut args = vec!["view", "--paused"];
    args.extend(base);
    args.extend([
        "--shading",
        "weights=Skeleton_torso_joint_2",
        "--replay",
        replay.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--screenshot",
        picked_png.to_str().unwrap(),
        "--after-frames",
        "8",
    ]);
    ok(&puppetry(&args, true));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    assert_eq!(r["selected_joint"], picked, "{r}");
    let shot = read(&picked_png);
    assert!(
        same(&shot, &render(picked)),
        "the heat map did not follow the pick"
    );
    assert!(
        !same(&shot, &want_first),
        "the heat map still shows {first}"
    );
}

#[test]
fn unknown_weights_joint_exits_2_without_a_window() {
    let m = model("CesiumMan/CesiumMan.glb");
    let o = puppetry(&["view", &m, "--shading", "weights=leg_joint_L_9"], false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("CesiumMan.glb") && err.contains("did you mean"),
        "{err}"
    );
}
