//! BVH models through the command line, as users type it: `info`, `pose` (world positions
//! against closed forms), `render` with the skeleton overlay (bone pixels counted), a suite
//! case with a `.bvh` model, `bake` into a GLB that poses the same, and bad files failing with exit code 2 and `file:line`.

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

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-bvh-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A two-bone arm: the shoulder at (0, 100, 0) cm with 6 channels, the elbow 30 cm along
/// +X, the hand (End Site) 20 cm further. Frame 0 is the rest pose, frame 1 (t = 0.5 s)
/// turns shoulder and elbow 90° about Z each.
const ARM: &str = "HIERARCHY
ROOT Shoulder
{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Elbow
  {
    OFFSET 30 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 20 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 100 0 0 0 0 0 0 0
0 100 0 90 0 0 90 0 0
";

fn arm_file(dir: &Path) -> String {
    let path = dir.join("arm.bvh");
    std::fs::write(&path, ARM).expect("write arm.bvh");
    path.to_str().expect("utf-8 path").to_owned()
}

fn positions(json: &Value) -> Vec<[f64; 3]> {
    json["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(|n| {
            let w = n["world"].as_array().expect("world");
            [12, 13, 14].map(|i| w[i].as_f64().expect("number"))
        })
        .collect()
}

fn assert_near(got: [f64; 3], want: [f64; 3], what: &str) {
    let d = (0..3).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max);
    assert!(d < 1e-5, "{what}: {got:?} vs {want:?} (difference {d})");
}

#[test]
fn info_lists_the_joints_and_the_clip() {
    let dir = temp("info");
    let arm = arm_file(&dir);
    let out = ok(&puppetry(&["info", &arm, "--json"]));
    let v: Value = serde_json::from_str(&out).expect("JSON");
    let names: Vec<&str> = v["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(|n| n["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["Shoulder", "Elbow", "Elbow_end"]);
    assert_eq!(v["nodes"][2]["parent"], 1);
    assert_eq!(v["nodes"][2]["depth"], 2);
    assert_eq!(v["clips"][0]["name"], "arm");
    assert_eq!(v["clips"][0]["duration"], 0.5);
    // A translation track for the shoulder, rotation tracks for shoulder and elbow.
    assert_eq!(v["clips"][0]["channels"], 3);
    assert_eq!(v["meshes"].as_array().map(Vec::len), Some(0));
    let text = ok(&puppetry(&["info", &arm]));
    assert!(text.contains("Elbow_end"), "{text}");
}

#[test]
fn pose_gives_forward_kinematics_in_metres() {
    let dir = temp("pose");
    let arm = arm_file(&dir);
    let at = |t: &str, extra: &[&str]| -> Vec<[f64; 3]> {
        let mut args = vec!["pose", arm.as_str(), "--clip", "arm", "--time", t, "--json"];
        args.extend_from_slice(extra);
        positions(&serde_json::from_str(&ok(&puppetry(&args))).expect("JSON"))
    };
    // t = 0.5: shoulder 90°, elbow 90° more: the elbow straight above the shoulder, the
    // hand pointing along -X.
    let p = at("0.5", &[]);
    assert_near(p[0], [0.0, 1.0, 0.0], "shoulder");
    assert_near(p[1], [0.0, 1.3, 0.0], "elbow");
    assert_near(p[2], [-0.2, 1.3, 0.0], "hand");
    // t = 0.25: halfway, 45° each: the elbow at 0.3·(cos 45°, sin 45°), the hand 0.2 along
    // 90°.
    let h = 0.3 * std::f64::consts::FRAC_1_SQRT_2;
    let p = at("0.25", &[]);
    assert_near(p[1], [h, 1.0 + h, 0.0], "elbow at 45°");
    assert_near(p[2], [h, 1.2 + h, 0.0], "hand at 45°");
    // --bvh-scale 1 reads the file as metres; without --clip, the rest pose (OFFSETs).
    let p = at("0.5", &["--bvh-scale", "1"]);
    assert_near(p[2], [-20.0, 130.0, 0.0], "hand in file units");
    let rest =
        positions(&serde_json::from_str(&ok(&puppetry(&["pose", &arm, "--json"]))).expect("JSON"));
    assert_near(rest[2], [0.5, 1.0, 0.0], "hand at rest");
}

#[test]
fn the_committed_wave_poses() {
    // assets/bvh/wave.bvh: shoulder raised 60° about Z throughout, the elbow waving
    // 45° ± 35° (45° at t = 0), the wrist 20°·sin(-0.6) ≈ -11.293° at t = 0.
    let v: Value = serde_json::from_str(&ok(&puppetry(&[
        "pose",
        "assets/bvh/wave.bvh",
        "--clip",
        "wave",
        "--time",
        "0",
        "--json",
    ])))
    .expect("JSON");
    let p = positions(&v);
    let deg = |d: f64| d.to_radians();
    let elbow = [0.3 * deg(60.0).cos(), 1.4 + 0.3 * deg(60.0).sin(), 0.0];
    assert_near(p[1], elbow, "elbow");
    let wrist = [
        elbow[0] + 0.25 * deg(105.0).cos(),
        elbow[1] + 0.25 * deg(105.0).sin(),
        0.0,
    ];
    assert_near(p[2], wrist, "wrist");
    let a = deg(105.0 - 11.293);
    assert_near(
        p[3],
        [wrist[0] + 0.08 * a.cos(), wrist[1] + 0.08 * a.sin(), 0.0],
        "hand",
    );
}

#[test]
fn render_draws_the_bones() {
    let dir = temp("render");
    let arm = arm_file(&dir);
    let png = dir.join("arm.png");
    let png_s = png.to_str().expect("utf-8");
    ok(&puppetry(&[
        "render",
        &arm,
        "--clip",
        "arm",
        "--time",
        "0.5",
        "--overlay",
        "skeleton",
        "--floor",
        "off",
        "--background",
        "0,0,0",
        "--camera",
        "front",
        "--size",
        "96x96",
        "-o",
        png_s,
    ]));
    let img = image::open(&png).expect("PNG").to_rgba8();
    assert_eq!(img.dimensions(), (96, 96));
    // The bone colour is orange (1, 0.72, 0.1): red high, blue low.
    let bone: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p[0] > 150 && p[1] > 80 && p[2] < 90)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(bone.len() > 40, "only {} bone pixels", bone.len());
    // Two bones in an inverted L, framed: pixels span both across and down the image.
    let (xs, ys): (Vec<u32>, Vec<u32>) = bone.iter().copied().unzip();
    let span = |v: &[u32]| v.iter().max().unwrap_or(&0) - v.iter().min().unwrap_or(&0);
    assert!(
        span(&xs) > 20 && span(&ys) > 20,
        "x span {} y span {}",
        span(&xs),
        span(&ys)
    );
}

#[test]
fn a_suite_case_renders_a_bvh_model() {
    let dir = temp("suite");
    arm_file(&dir);
    let suite = dir.join("suite.toml");
    std::fs::write(
        &suite,
        "name = \"bvh\"\n[defaults]\nsize = \"64x64\"\nfloor = \"off\"\n\n[[case]]\nname = \"arm\"\nmodel = \"arm.bvh\"\nclip = \"arm\"\ntimes = [0.5]\noverlay = [\"skeleton\", \"joints\"]\nbvh_scale = 0.02\n",
    )
    .expect("write suite");
    let s = suite.to_str().expect("utf-8");
    let out = dir.join("out");
    let o = out.to_str().expect("utf-8");
    ok(&puppetry(&["test", s, "--update", "--out", o]));
    let goldens = std::fs::read_dir(dir.join("golden"))
        .expect("a golden folder beside the suite")
        .flatten()
        .count();
    assert_eq!(goldens, 1, "one shot, one golden");
    ok(&puppetry(&["test", s, "--out", o]));
}

#[test]
fn bake_turns_the_motion_into_a_glb_that_poses_the_same() {
    let dir = temp("bake");
    let glb = dir.join("wave.glb");
    let g = glb.to_str().expect("utf-8");
    ok(&puppetry(&[
        "bake",
        "assets/bvh/wave.bvh",
        "--script",
        "assets/bvh/play-wave.rhai",
        "--fps",
        "24",
        "--range",
        "0..1",
        "-o",
        g,
    ]));
    for t in ["0", "0.3", "0.5", "0.77", "1"] {
        let pose = |args: &[&str]| -> Vec<[f64; 3]> {
            positions(&serde_json::from_str(&ok(&puppetry(args))).expect("JSON"))
        };
        let baked = pose(&["pose", g, "--clip", "baked", "--time", t, "--json"]);
        let bvh = pose(&[
            "pose",
            "assets/bvh/wave.bvh",
            "--clip",
            "wave",
            "--time",
            t,
            "--json",
        ]);
        assert_eq!(baked.len(), 4);
        for (j, (b, w)) in baked.iter().zip(&bvh).enumerate() {
            assert_near(*b, *w, &format!("joint {j} at t = {t}"));
        }
    }
}

#[test]
fn bad_bvh_input_fails_with_exit_code_2_and_the_line() {
    let dir = temp("bad");
    let bad = dir.join("bad.bvh");
    std::fs::write(
        &bad,
        ARM.replace("0 100 0 90 0 0 90 0 0", "0 100 0 90 NaN 0 90 0 0"),
    )
    .expect("write");
    let b = bad.to_str().expect("utf-8");
    for args in [
        vec!["info", b],
        vec!["pose", b, "--json"],
        vec!["render", b, "-o", "unused.png"],
    ] {
        let out = puppetry(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("bad.bvh:20:") && err.contains("NaN"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let arm = arm_file(&dir);
    for (args, needle) in [
        (vec!["info", arm.as_str(), "--bvh-scale", "0"], "bvh scale"),
        (
            vec!["info", arm.as_str(), "--bvh-scale", "many"],
            "not a number",
        ),
        (vec!["info", arm.as_str(), "--scene", "1"], "one scene"),
        (
            vec!["info", "assets/demo.glb", "--bvh-scale", "1"],
            ".bvh models only",
        ),
    ] {
        let out = puppetry(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
