//! Real-window tests of the viewer: X11 (Xvfb when `DISPLAY` is unset) and lavapipe.
//!
//! `harness = false`: winit allows one event loop per process, on the main thread, so
//! each scenario runs the viewer in a child process (this binary with `--child NAME
//! ARGS…`), under `xvfb-run` when there is no display. No display and no `xvfb-run`
//! is a failure, not a skip.

use puppetry_session::spec::Size;
use puppetry_session::{Model, ModelSpec, PoseSpec, RenderSession, RenderSpec};
use puppetry_viewer::ViewerOptions;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/models");

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer-window-tests");
    std::fs::create_dir_all(&d).expect("create test output folder");
    d
}

/// Runs this binary as `--child args…`, under xvfb-run when there is no display.
fn child(args: &[&str]) -> std::process::Output {
    let exe = std::env::current_exe().expect("test executable path");
    let has_display = std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty());
    let mut cmd = if has_display {
        let mut c = Command::new(&exe);
        c.arg("--child");
        c
    } else {
        let found = Command::new("sh")
            .args(["-c", "command -v xvfb-run"])
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            found,
            "no DISPLAY and no xvfb-run: install xvfb (apt-get install xvfb xauth) to run the window tests"
        );
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24"])
            .arg(&exe)
            .arg("--child");
        c
    };
    cmd.args(args);
    // Mesa 22.3's lavapipe corrupts its heap intermittently with LP_NATIVE_VECTOR_WIDTH=128
    // (set by .cargo/config.toml for goldens); these tests compare renders made on the same
    // machine with each other, so they run at lavapipe's native width.
    cmd.env_remove("LP_NATIVE_VECTOR_WIDTH");
    let out = cmd.output().expect("spawn child viewer");
    eprintln!(
        "--- child {args:?} exit {:?}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn run_child(args: &[String]) -> std::process::ExitCode {
    let get = |i: usize| args.get(i).cloned().unwrap_or_default();
    let mut o = ViewerOptions {
        paused: true,
        ..ViewerOptions::default()
    };
    let size = |w: String, h: String| Size {
        width: w.parse().unwrap_or(256),
        height: h.parse().unwrap_or(256),
    };
    match get(0).as_str() {
        // screenshot MODEL CLIP TIME W H OUT [WINDOW_OUT]
        "screenshot" => {
            o.model = Some(PathBuf::from(get(1)));
            o.pose.clip = Some(get(2).parse().unwrap_or_else(|never| match never {}));
            o.time = get(3).parse().unwrap_or(0.0);
            o.render.size = size(get(4), get(5));
            o.screenshot = Some(PathBuf::from(get(6)));
            o.after_frames = 3;
        }
        // window W H OUT  (demo model, skeleton overlay, a chain)
        "window" => {
            o.render.size = size(get(1), get(2));
            o.window_screenshot = Some(PathBuf::from(get(3)));
            o.screenshot = Some(PathBuf::from(get(4)));
            o.after_frames = 3;
        }
        // replay REPLAY REPORT CHAIN  (demo model)
        "replay" => {
            o.render.size = size("320".into(), "320".into());
            o.replay = Some(PathBuf::from(get(1)));
            o.report = Some(PathBuf::from(get(2)));
            o.chains = vec![get(3).parse().expect("ROOT..EFFECTOR")];
            o.pose.solver = get(4).parse().unwrap_or(o.pose.solver);
        }
        // replay-script REPLAY REPORT  (demo model, hand-circle.rhai, paused at 1.5 s)
        "replay-script" => {
            o.render.size = size("320".into(), "320".into());
            o.replay = Some(PathBuf::from(get(1)));
            o.report = Some(PathBuf::from(get(2)));
            o.pose.script = Some(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scripts/hand-circle.rhai"),
            );
            o.time = 1.5;
        }
        // offscreen MODEL CLIP TIME OUT: the reference render alone (no window), for debugging
        "offscreen" => {
            let img = reference(
                Path::new(&get(1)),
                &get(2),
                get(3).parse().unwrap_or(0.0),
                256,
                192,
            );
            let info = puppetry_render::AdapterInfo {
                name: String::new(),
                backend: String::new(),
                driver: String::new(),
                device_type: String::new(),
            };
            puppetry_render::write_png(Path::new(&get(4)), &img, &info, &[]).expect("write");
            return std::process::ExitCode::SUCCESS;
        }
        other => {
            eprintln!("unknown child scenario {other:?}");
            return std::process::ExitCode::from(3);
        }
    }
    match puppetry_viewer::run(o) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("viewer error: {e}");
            std::process::ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

fn read_rgba(path: &Path) -> puppetry_render::RgbaImage {
    puppetry_render::read_png(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .image
}

/// The reference: what `puppetry render MODEL --clip CLIP --time TIME --size WxH` makes
/// (the session's `RenderSession`: clip sampled at `time`, camera framed on the clip's
/// animated bounds).
fn reference(model: &Path, clip: &str, time: f32, w: u32, h: u32) -> puppetry_render::RgbaImage {
    let model = Model::load(model, &ModelSpec::default()).expect("load model");
    let pose = PoseSpec {
        clip: Some(clip.parse().unwrap_or_else(|never| match never {})),
        ..PoseSpec::default()
    };
    let render = RenderSpec {
        size: Size {
            width: w,
            height: h,
        },
        ..RenderSpec::default()
    };
    let mut session = RenderSession::new(model, &pose, &render, &[time])
        .expect("render session (GPU adapter: install mesa-vulkan-drivers)");
    session.render(time).expect("render").0
}

/// Largest per-channel difference and the share of pixels differing by more than 2.
fn diff(a: &puppetry_render::RgbaImage, b: &puppetry_render::RgbaImage) -> (u8, f64) {
    assert_eq!((a.width, a.height), (b.width, b.height), "sizes differ");
    let mut max = 0u8;
    let mut off = 0usize;
    for (p, q) in a.rgba8.chunks_exact(4).zip(b.rgba8.chunks_exact(4)) {
        let d = p
            .iter()
            .zip(q)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        max = max.max(d);
        if d > 2 {
            off += 1;
        }
    }
    (max, off as f64 / (a.width * a.height) as f64)
}

fn screenshot_matches_the_renderer() {
    let model = format!("{MODELS}/CesiumMan/CesiumMan.glb");
    let out = out_dir().join("cesium-view.png");
    let _ = std::fs::remove_file(&out);
    let o = child(&[
        "screenshot",
        &model,
        "0",
        "0.5",
        "256",
        "192",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "viewer failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let shot = read_rgba(&out);
    assert_eq!((shot.width, shot.height), (256, 192));
    let ref_png = out_dir().join("cesium-reference.png");
    let o = child(&["offscreen", &model, "0", "0.5", ref_png.to_str().unwrap()]);
    assert!(o.status.success(), "reference render failed");
    let want = read_rgba(&ref_png);
    let (max, share) = diff(&shot, &want);
    assert!(
        share < 0.001 && max < 40,
        "screenshot differs from the renderer: max {max}, {:.3} % of pixels",
        share * 100.0
    );
    // Not a blank frame: the model covers a good part of the view.
    let bg = shot.pixel(0, 0);
    let covered = shot
        .rgba8
        .chunks_exact(4)
        .filter(|p| p.iter().zip(bg).any(|(a, b)| a.abs_diff(b) > 20))
        .count();
    assert!(
        covered > 256 * 192 / 20,
        "only {covered} pixels differ from the background"
    );
}

fn window_shows_the_3d_view() {
    let out = out_dir().join("window.png");
    let view = out_dir().join("window-view.png");
    let _ = std::fs::remove_file(&out);
    let o = child(&[
        "window",
        "320",
        "240",
        out.to_str().unwrap(),
        view.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "viewer failed");
    let win = read_rgba(&out);
    let (l, t) = (
        puppetry_viewer::window_layout::LEFT,
        puppetry_viewer::window_layout::TOP,
    );
    let w = 320 + l + puppetry_viewer::window_layout::RIGHT;
    let h = 240 + t + puppetry_viewer::window_layout::BOTTOM;
    assert_eq!((win.width, win.height), (w, h), "window size");
    // The central panel shows the renderer's image of the 3-D view pixel for pixel (egui
    // dithers by at most one 8-bit step).
    let shot = read_rgba(&view);
    assert_eq!((shot.width, shot.height), (320, 240));
    let mut worst = 0u8;
    for y in 0..240 {
        for x in 0..320 {
            let a = win.pixel(l + x, t + y);
            let b = shot.pixel(x, y);
            worst = worst.max(
                a.iter()
                    .zip(b)
                    .take(3)
                    .map(|(p, q)| p.abs_diff(q))
                    .max()
                    .unwrap_or(0),
            );
        }
    }
    assert!(
        worst <= 3,
        "window's 3-D view differs from the view screenshot by {worst} levels"
    );
}

/// Writes a replay to `path` that grabs the gizmo of `chain`'s target (pointer there at
/// frame 2, press at 3), moves it `(dx, dy)` pixels a frame for 10 frames, releases at
/// 15 and quits at 20.
fn write_drag_replay(path: &Path, chain: &str, dx: i32, dy: i32) {
    let mut lines = vec![
        format!(r#"{{"frame": 2, "event": "move", "at": "target:{chain}"}}"#),
        r#"{"frame": 3, "event": "press", "button": "left"}"#.to_owned(),
    ];
    for k in 1..=10 {
        lines.push(format!(
            r#"{{"frame": {}, "event": "move", "dx": {dx}, "dy": {dy}}}"#,
            3 + k
        ));
    }
    lines.push(r#"{"frame": 15, "event": "release", "button": "left"}"#.to_owned());
    lines.push(r#"{"frame": 20, "event": "quit"}"#.to_owned());
    std::fs::write(path, lines.join("\n")).unwrap();
}

/// A report's `[x, y, z]`.
fn vec3(x: &Value) -> glam::Vec3 {
    glam::Vec3::new(
        x[0].as_f64().unwrap() as f32,
        x[1].as_f64().unwrap() as f32,
        x[2].as_f64().unwrap() as f32,
    )
}

fn replay_drags_an_ik_target() {
    let dir = out_dir();
    let replay = dir.join("drag.jsonl");
    let report = dir.join("drag-report.json");
    let _ = std::fs::remove_file(&report);
    let chain = "LeftUpperArm..LeftHand";
    // 30 px up over 10 frames, 3 px a frame from the press point.
    write_drag_replay(&replay, chain, 0, -3);
    let o = child(&[
        "replay",
        replay.to_str().unwrap(),
        report.to_str().unwrap(),
        chain,
        "dls",
    ]);
    assert!(o.status.success(), "viewer failed");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&report).expect("report written"))
        .expect("report JSON");
    let first = &r["initial_chains"][0];
    let last = &r["chains"][0];
    assert_eq!(last["name"], chain);
    let (t0, t1) = (vec3(&first["target"]), vec3(&last["target"]));
    let (e0, e1) = (vec3(&first["effector"]), vec3(&last["effector"]));
    // The target starts on the effector, moves with the drag (up on screen: +Y here)…
    assert!(
        (t0 - e0).length() < 1e-4,
        "target {t0} starts off the effector {e0}"
    );
    assert!(
        (t1 - t0).length() > 0.08,
        "target moved only {} m",
        (t1 - t0).length()
    );
    assert!(
        t1.y > t0.y + 0.03,
        "dragging up moved the target to {t1} from {t0}"
    );
    // …and the chain follows it.
    assert!(
        (e1 - e0).length() > 0.08,
        "effector moved only {} m",
        (e1 - e0).length()
    );
    let err = last["position_error"].as_f64().unwrap();
    assert!(
        (e1 - t1).length() < 0.01 && err < 0.01,
        "effector {e1} far from target {t1} (solver error {err})"
    );
    assert_eq!(last["reached"], true);
    assert_eq!(r["frames"].as_u64(), Some(21));
}

fn replay_drags_a_script_target() {
    // The script's left_arm chain follows a circle; dragging its gizmo pins the target.
    let dir = out_dir();
    let replay = dir.join("drag-script.jsonl");
    let report = dir.join("drag-script-report.json");
    let _ = std::fs::remove_file(&report);
    write_drag_replay(&replay, "left_arm", 2, -2);
    let o = child(&[
        "replay-script",
        replay.to_str().unwrap(),
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "viewer failed");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&report).expect("report written"))
        .expect("report JSON");
    let find = |list: &Value| -> Value {
        list.as_array()
            .and_then(|a| a.iter().find(|c| c["name"] == "left_arm"))
            .cloned()
            .expect("left_arm chain in the report")
    };
    let (first, last) = (find(&r["initial_chains"]), find(&r["chains"]));
    assert_eq!(first["pinned"], false);
    assert_eq!(last["pinned"], true);
    let (t0, t1) = (vec3(&first["target"]), vec3(&last["target"]));
    let (e0, e1) = (vec3(&first["effector"]), vec3(&last["effector"]));
    assert!(
        (t1 - t0).length() > 0.05,
        "pinned target moved only {} m",
        (t1 - t0).length()
    );
    assert!(
        (e1 - e0).length() > 0.05,
        "hand moved only {} m",
        (e1 - e0).length()
    );
    assert!(
        (e1 - t1).length() < 0.01,
        "hand {e1} far from the pinned target {t1}"
    );
}

fn bad_model_is_bad_input() {
    let o = child(&[
        "screenshot",
        "/nonexistent/model.glb",
        "0",
        "0",
        "64",
        "64",
        "/tmp/never.png",
    ]);
    assert_eq!(o.status.code(), Some(2), "exit code");
    assert!(String::from_utf8_lossy(&o.stderr).contains("nonexistent/model.glb"));
}

/// The picture panel's environment choice (`--environment`'s field of the viewer's
/// RenderSpec) relights the view: in-process, no window — the viewer state, a renderer on
/// the adapter and its screenshot path. Studio, then none, each matching what `puppetry
/// render` makes with that `--environment`; a file that cannot be read is an error message
/// and the view keeps what it had.
fn environment_picker_relights_the_view() {
    use puppetry_session::spec::EnvironmentArg;
    let model = PathBuf::from(format!("{MODELS}/CesiumMan/CesiumMan.glb"));
    let size = Size {
        width: 128,
        height: 96,
    };
    let render = RenderSpec {
        size,
        environment: EnvironmentArg::Studio,
        ..RenderSpec::default()
    };
    let options = ViewerOptions {
        model: Some(model.clone()),
        pose: PoseSpec {
            clip: Some("0".parse().unwrap_or_else(|never| match never {})),
            ..PoseSpec::default()
        },
        time: 0.5,
        paused: true,
        render: render.clone(),
        ..ViewerOptions::default()
    };
    let mut viewer = puppetry_viewer::state::Viewer::new(&options).expect("viewer");
    let gpu = puppetry_render::Gpu::new(&puppetry_render::AdapterChoice::Auto)
        .expect("GPU adapter (install mesa-vulkan-drivers)");
    let mut renderer =
        puppetry_render::Renderer::new(&gpu, &puppetry_session::renderer_options(&render))
            .expect("renderer");
    let mut gpu_model = renderer.upload(&viewer.scene.model.asset).expect("upload");
    let reference = |environment: EnvironmentArg| {
        let model = Model::load(&model, &ModelSpec::default()).expect("load model");
        let spec = RenderSpec {
            environment,
            ..render.clone()
        };
        let mut session = RenderSession::new(model, &options.pose, &spec, &[0.5]).expect("session");
        session.render(0.5).expect("render").0
    };
    let mut shot = |viewer: &mut puppetry_viewer::state::Viewer, name: &str| {
        let path = out_dir().join(name);
        viewer
            .screenshot(&mut renderer, &mut gpu_model, &gpu, &path, size)
            .expect("screenshot");
        read_rgba(&path)
    };
    let studio = shot(&mut viewer, "env-studio.png");
    let (max, share) = diff(&studio, &reference(EnvironmentArg::Studio));
    assert!(share < 0.001 && max < 40, "studio: max {max}, {share}");
    viewer.shown.settings.environment = EnvironmentArg::None;
    let none = shot(&mut viewer, "env-none.png");
    let (max, share) = diff(&none, &reference(EnvironmentArg::None));
    assert!(share < 0.001 && max < 40, "none: max {max}, {share}");
    let (_, changed) = diff(&studio, &none);
    assert!(
        changed > 0.05,
        "the environment changed {changed} of the pixels"
    );
    assert!(
        viewer
            .log
            .last()
            .is_some_and(|(error, m)| !error && m.contains("environment: none")),
        "{:?}",
        viewer.log.last()
    );
    viewer.shown.settings.environment = EnvironmentArg::File("nowhere/garden.hdr".into());
    let kept = shot(&mut viewer, "env-bad.png");
    assert_eq!(viewer.shown.settings.environment, EnvironmentArg::None);
    assert!(
        viewer
            .log
            .last()
            .is_some_and(|(error, m)| *error && m.contains("nowhere/garden.hdr")),
        "{:?}",
        viewer.log.last()
    );
    assert_eq!(diff(&kept, &none).0, 0, "the view keeps its environment");
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        return run_child(&args[2..]);
    }
    let filter: Vec<&String> = args
        .iter()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let tests: [(&str, fn()); 6] = [
        (
            "screenshot_matches_the_renderer",
            screenshot_matches_the_renderer,
        ),
        ("window_shows_the_3d_view", window_shows_the_3d_view),
        ("replay_drags_an_ik_target", replay_drags_an_ik_target),
        ("replay_drags_a_script_target", replay_drags_a_script_target),
        ("bad_model_is_bad_input", bad_model_is_bad_input),
        (
            "environment_picker_relights_the_view",
            environment_picker_relights_the_view,
        ),
    ];
    let mut failed = Vec::new();
    for (name, f) in tests {
        if !filter.is_empty() && !filter.iter().any(|x| name.contains(x.as_str())) {
            continue;
        }
        println!("test {name} ...");
        match std::panic::catch_unwind(f) {
            Ok(()) => println!("test {name} ... ok"),
            Err(_) => {
                println!("test {name} ... FAILED");
                failed.push(name);
            }
        }
    }
    if failed.is_empty() {
        println!("test result: ok");
        std::process::ExitCode::SUCCESS
    } else {
        println!("test result: FAILED: {failed:?}");
        std::process::ExitCode::FAILURE
    }
}
