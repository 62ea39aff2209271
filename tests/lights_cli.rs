//! `--lights studio|scene|none` and `--variant NAME` through the command line and suite
//! files (issue 14), on the project's stage (`assets/stage.glb`, written by
//! `cargo run -p puppetry-assets --bin gen-assets`: a floor, a panel with the variants
//! `red` and `blue`, a block; a point light swept by the clip `sweep`, a spot and a sun).
//! The light falloffs themselves are checked against closed forms in the render crate's
//! GPU tests (`lights::*`). These tests need a GPU adapter and FAIL when there is none.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const STAGE: &str = "assets/stage.glb";
const CESIUM: &str = "../shared/models/CesiumMan/CesiumMan.glb";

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

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-lights-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[track_caller]
fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[track_caller]
fn bad_input(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{err}");
    for n in needles {
        assert!(err.contains(n), "stderr does not say {n:?}:\n{err}");
    }
}

/// Renders `model` at 128x128 with `extra` flags; returns the image.
fn render(name: &str, model: &str, extra: &[&str]) -> (image::RgbaImage, Output) {
    let out_path = temp(name).join("out.png");
    let mut args = vec!["render", model, "--size", "128x128"];
    args.extend_from_slice(extra);
    args.extend(["-o", out_path.to_str().expect("utf-8")]);
    let out = puppetry(&args);
    ok(&out);
    let img = image::open(&out_path)
        .unwrap_or_else(|e| panic!("{}: {e}", out_path.display()))
        .to_rgba8();
    (img, out)
}

fn mean_luma(img: &image::RgbaImage, xs: std::ops::Range<u32>) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in 0..img.height() {
        for x in xs.clone() {
            let p = img.get_pixel(x, y).0;
            sum += 0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2]);
            n += 1.0;
        }
    }
    sum / n
}

#[test]
fn info_lists_lights_and_variants() {
    let text = ok(&puppetry(&["info", STAGE]));
    for needle in [
        "lights (3):",
        "0 \"bulb\": point 6 cd, colour 1,0.75,0.5, range 6 m, nodes [1]",
        "1 \"spot\": spot 30 cd",
        "cone 0.25..0.5 rad",
        "2 \"sun\": directional 0.6 lx",
        "material variants (2):",
        "0 \"red\"",
        "1 \"blue\"",
    ] {
        assert!(
            text.contains(needle),
            "info does not say {needle:?}:\n{text}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&ok(&puppetry(&["info", STAGE, "--json"]))).expect("json");
    let spot = &json["lights"][1];
    assert_eq!(spot["type"], "spot");
    assert_eq!(spot["unit"], "cd");
    assert_eq!(spot["inner_cone_angle"], 0.25);
    assert_eq!(spot["outer_cone_angle"], 0.5);
    assert_eq!(spot["nodes"], serde_json::json!([2]));
    assert_eq!(json["lights"][2]["unit"], "lx");
    assert_eq!(json["lights"][2]["range"], serde_json::Value::Null);
    assert_eq!(json["variants"], serde_json::json!(["red", "blue"]));
    // A file without either lists none.
    let cesium: serde_json::Value =
        serde_json::from_str(&ok(&puppetry(&["info", CESIUM, "--json"]))).expect("json");
    assert_eq!(cesium["lights"], serde_json::json!([]));
    assert_eq!(cesium["variants"], serde_json::json!([]));
}

#[test]
fn studio_is_the_default_and_ignores_the_files_lights() {
    let (default, _) = render("default", STAGE, &[]);
    let (studio, _) = render("studio", STAGE, &["--lights", "studio"]);
    assert!(default == studio, "--lights studio is the default");
    let (scene, _) = render("scene", STAGE, &["--lights", "scene"]);
    let (none, _) = render("none", STAGE, &["--lights", "none"]);
    assert!(scene != studio, "the file's lights are not the studio's");
    let (s, n, st) = (
        mean_luma(&scene, 0..128),
        mean_luma(&none, 0..128),
        mean_luma(&studio, 0..128),
    );
    assert!(
        n < s && n < st,
        "ambient only ({n:.1}) is the darkest: scene {s:.1}, studio {st:.1}"
    );
}

#[test]
fn scene_lights_follow_their_animated_node() {
    // The bulb sweeps from x = -1 (t = 0) to x = +1 (t = 2); seen from the front, the
    // floor's bright side moves from left to right.
    let flags = |t: &'static str| {
        [
            "--clip",
            "sweep",
            "--time",
            t,
            "--lights",
            "scene",
            "--camera",
            "front",
            // The bulb alone: the studio environment would light both sides.
            "--environment",
            "none",
        ]
    };
    let (start, _) = render("sweep0", STAGE, &flags("0"));
    let (end, _) = render("sweep2", STAGE, &flags("2"));
    let side = |img: &image::RgbaImage| mean_luma(img, 0..64) - mean_luma(img, 64..128);
    let (a, b) = (side(&start), side(&end));
    assert!(
        a > 1.0 && b < -1.0,
        "left minus right: {a:.2} at t = 0, {b:.2} at t = 2"
    );
}

#[test]
fn scene_on_a_file_without_lights_warns_and_renders_the_ambient_term() {
    let (scene, out) = render("cesium-scene", CESIUM, &["--lights", "scene"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("CesiumMan.glb: lights scene: the file places no KHR_lights_punctual lights"),
        "{err}"
    );
    let (none, _) = render("cesium-none", CESIUM, &["--lights", "none"]);
    assert!(
        scene == none,
        "lights scene without lights renders as lights none"
    );
}

#[test]
fn bad_lights_values_exit_2() {
    bad_input(
        &puppetry(&["render", STAGE, "--lights", "sun", "-o", "x.png"]),
        &["bad lights \"sun\": expected studio, scene, none"],
    );
}

/// The panel's centre seen along its normal (it fills the middle of the image).
const PANEL_VIEW: [&str; 6] = [
    "--eye",
    "-0.4,2.46,0.36",
    "--look-at",
    "-0.4,0.7,-0.6",
    "--floor",
    "off",
];

fn panel_pixel(name: &str, extra: &[&str]) -> [u8; 4] {
    let mut args = PANEL_VIEW.to_vec();
    args.extend_from_slice(extra);
    let (img, _) = render(name, STAGE, &args);
    img.get_pixel(64, 64).0
}

#[test]
fn variants_change_the_panels_base_colour() {
    // base-color shows the material's factor unlit: the sRGB bytes of the linear factors
    // 0.8 → 231, 0.9 → 243, 0.05 → 63, 0.1 → 89.
    let cases: [(&[&str], [u8; 3]); 3] = [
        (&[], [231, 231, 231]),
        (&["--variant", "red"], [243, 63, 63]),
        (&["--variant", "blue"], [63, 89, 243]),
    ];
    for (flags, want) in cases {
        let mut args = vec!["--shading", "base-color"];
        args.extend_from_slice(flags);
        let got = panel_pixel(&format!("base-{}", flags.len()), &args);
        for c in 0..3 {
            assert!(
                got[c].abs_diff(want[c]) <= 2,
                "{flags:?}: panel {got:?}, want {want:?}"
            );
        }
    }
    // Lit (studio key and fill, and a white specular highlight on top: red measures
    // [235, 118, 117]), the hue stays the variant's.
    let red = panel_pixel("lit-red", &["--variant", "red"]);
    assert!(
        red[0] > red[1] + 80 && red[0] > red[2] + 80,
        "lit red {red:?}"
    );
    let blue = panel_pixel("lit-blue", &["--variant", "blue"]);
    assert!(
        blue[2] > blue[0] + 60 && blue[2] > blue[1] + 30,
        "lit blue {blue:?}"
    );
}

#[test]
fn unknown_variants_exit_2_listing_the_known_ones() {
    bad_input(
        &puppetry(&["render", STAGE, "--variant", "green", "-o", "x.png"]),
        &[
            "stage.glb: no material variant \"green\"",
            "the file has \"red\", \"blue\"",
        ],
    );
    bad_input(
        &puppetry(&["render", CESIUM, "--variant", "red", "-o", "x.png"]),
        &["the file has no KHR_materials_variants variants"],
    );
    bad_input(
        &puppetry(&["render", STAGE, "--variant", "", "-o", "x.png"]),
        &["bad variant \"\""],
    );
}

/// A suite of the stage with `lights` and `variant` keys: `--update` writes its goldens,
/// a second run passes, and a bad value is an error at its line.
#[test]
fn suite_keys_lights_and_variant() {
    let d = temp("suite");
    let stage = root().join(STAGE);
    let suite = d.join("suite.toml");
    let write = |extra: &str| {
        std::fs::write(
            &suite,
            format!(
                "name = \"lights\"\n[defaults]\nsize = \"64x64\"\n\n[[case]]\nname = \"blue-scene\"\n\
                 model = {:?}\nclip = \"sweep\"\ntimes = [1.0]\nlights = \"scene\"\nvariant = \"blue\"\n{extra}",
                stage.to_str().expect("utf-8")
            ),
        )
        .expect("suite");
    };
    write("");
    let s = suite.to_str().expect("utf-8");
    let out_dir = d.join("out");
    let o = out_dir.to_str().expect("utf-8");
    ok(&puppetry(&["test", s, "--update", "--out", o]));
    ok(&puppetry(&["test", s, "--out", o]));
    // The suite's image is the command line's.
    let golden = std::fs::read_dir(d.join("golden"))
        .expect("golden dir")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "png"))
        .expect("a golden");
    let (cli, _) = {
        let out_path = d.join("cli.png");
        let out = puppetry(&[
            "render",
            STAGE,
            "--size",
            "64x64",
            "--clip",
            "sweep",
            "--time",
            "1",
            "--lights",
            "scene",
            "--variant",
            "blue",
            "-o",
            out_path.to_str().expect("utf-8"),
        ]);
        ok(&out);
        (image::open(&out_path).expect("png").to_rgba8(), out)
    };
    let suite_img = image::open(&golden).expect("png").to_rgba8();
    assert!(cli == suite_img, "suite and command line differ");
    // Bad values: exit 2 naming the key's line.
    std::fs::write(
        &suite,
        std::fs::read_to_string(&suite)
            .expect("suite")
            .replace("lights = \"scene\"", "lights = \"bright\""),
    )
    .expect("suite");
    bad_input(
        &puppetry(&["test", s, "--out", o]),
        &["bad lights \"bright\""],
    );
    write("");
    std::fs::write(
        &suite,
        std::fs::read_to_string(&suite)
            .expect("suite")
            .replace("variant = \"blue\"", "variant = \"green\""),
    )
    .expect("suite");
    let out = puppetry(&["test", s, "--out", o]);
    assert!(!out.status.success(), "an unknown variant fails the suite");
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(all.contains("no material variant \"green\""), "{all}");
}
