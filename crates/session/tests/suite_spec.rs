//! Suite files read into the session's specs: a good one, and each kind of mistake with its
//! line. (The suite keys — name, model, times, threshold — belong to `puppetry-regress`; every
//! other key to `CaseSpec`, the same types the command line parses.)

use std::path::{Path, PathBuf};

use glam::Vec3;
use puppetry_regress::{SuiteError, Thresholds, format_time};
use puppetry_session::gpu::{Background, CameraPreset, OverlayLayers};
use puppetry_session::spec::Size;
use puppetry_session::{CaseSpec, ClipRef, IkSpec};

type Suite = puppetry_regress::Suite<CaseSpec>;

/// A scratch folder with `models/Fox.glb` and `rigs/fox.rig.toml` (empty files: the suite only
/// checks that they exist).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("suite-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::create_dir_all(dir.join("rigs")).unwrap();
    std::fs::write(dir.join("models/Fox.glb"), b"").unwrap();
    std::fs::write(dir.join("rigs/fox.rig.toml"), b"").unwrap();
    dir
}

fn load(name: &str, text: &str) -> Result<Suite, SuiteError> {
    let dir = scratch(name);
    let path = dir.join("suite.toml");
    std::fs::write(&path, text).unwrap();
    Suite::load(&path)
}

const GOOD: &str = r#"
[defaults]
size = "256x256"
camera = "three-quarter"
overlay = "none"
threshold = { mean = 0.005, p99 = 0.05 }
msaa = 4

[[case]]
name = "fox-walk"
model = "models/Fox.glb"
clip = "Walk"
times = [0.0, 0.3, 1]

[[case]]
name = "fox-reach"
model = "models/Fox.glb"
clip = 2
times = [1.5]
size = "64x32"
overlay = "skeleton,joints"
ik = ["LeftArm..LeftHand=0.3,1.2,0.4", "Hips .. RightFoot = 0, 0, -0.5"]
eye = [0, 1.5, 3]
look_at = "0,1,0"
fov = 30
background = "0.1,0.2,0.3,1"
floor = "off"
rig = "rigs/fox.rig.toml"
threshold = { p99 = 0.1, percentile = 0.95 }

[[case]]
name = "fox-ortho"
model = "models/Fox.glb"
times = [0.25]
ortho = 2.5
background = "transparent"
overlay = ["axes", "targets"]
adapter = "llvmpipe"
"#;

#[test]
fn good_suite_loads_with_defaults_merged() {
    let suite = load("good", GOOD).unwrap();
    let dir = suite.path.parent().unwrap().to_owned();
    assert_eq!(suite.name, "suite");
    assert_eq!(suite.golden_dir, dir.join("golden"));
    assert_eq!(suite.cases.len(), 3);

    let walk = &suite.cases[0];
    assert_eq!(walk.name, "fox-walk");
    assert_eq!(walk.line, 10);
    assert_eq!(walk.model, dir.join("models/Fox.glb"));
    assert_eq!(walk.times, vec![0.0, 0.3, 1.0]);
    assert_eq!(walk.options.pose.clip, Some(ClipRef::Name("Walk".into())));
    assert_eq!(
        walk.options.render.size,
        Size {
            width: 256,
            height: 256
        }
    );
    assert_eq!(walk.options.render.camera.0, CameraPreset::ThreeQuarter);
    assert_eq!(walk.options.render.overlay.0, OverlayLayers::NONE);
    assert_eq!(walk.options.render.msaa.samples(), 4);
    assert_eq!(walk.options.pose.ik, Vec::<IkSpec>::new());
    assert_eq!(
        walk.thresholds,
        Thresholds {
            mean: 0.005,
            p99: 0.05,
            percentile: 0.99
        }
    );
    assert_eq!(
        suite.golden_path(walk, 0.3),
        dir.join("golden/fox-walk@0.3.png")
    );
    assert_eq!(
        suite.golden_path(walk, 1.0),
        dir.join("golden/fox-walk@1.png")
    );
    assert_eq!(
        suite.golden_path(walk, 0.0),
        dir.join("golden/fox-walk@0.png")
    );

    let reach = &suite.cases[1];
    assert_eq!(reach.options.pose.clip, Some(ClipRef::Index(2)));
    assert_eq!(
        reach.options.render.size,
        Size {
            width: 64,
            height: 32
        }
    );
    assert_eq!(
        reach.options.render.camera.0,
        CameraPreset::ThreeQuarter,
        "from defaults"
    );
    assert_eq!(
        reach.options.render.overlay.0,
        OverlayLayers {
            skeleton: true,
            joints: true,
            ..OverlayLayers::NONE
        }
    );
    let ik = &reach.options.pose.ik;
    assert_eq!(ik.len(), 2);
    assert_eq!(
        (ik[0].chain.root.as_str(), ik[0].chain.effector.as_str()),
        ("LeftArm", "LeftHand")
    );
    assert_eq!(ik[0].position, Vec3::new(0.3, 1.2, 0.4));
    assert_eq!(
        (ik[1].chain.root.as_str(), ik[1].chain.effector.as_str()),
        ("Hips", "RightFoot")
    );
    assert_eq!(ik[1].position, Vec3::new(0.0, 0.0, -0.5));
    assert_eq!(ik[0].to_string(), "LeftArm..LeftHand=0.3,1.2,0.4");
    assert_eq!(
        reach.options.render.eye.map(|v| v.0),
        Some(Vec3::new(0.0, 1.5, 3.0))
    );
    assert_eq!(
        reach.options.render.look_at.map(|v| v.0),
        Some(Vec3::new(0.0, 1.0, 0.0))
    );
    assert_eq!(reach.options.render.fov, Some(30.0));
    assert_eq!(
        reach.options.render.background.0,
        Background::Color([0.1, 0.2, 0.3, 1.0])
    );
    assert!(!reach.options.render.floor.0);
    assert_eq!(reach.options.model.rig, Some(dir.join("rigs/fox.rig.toml")));
    assert_eq!(
        reach.thresholds,
        Thresholds {
            mean: 0.005,
            p99: 0.1,
            percentile: 0.95
        }
    );

    let ortho = &suite.cases[2];
    assert_eq!(ortho.options.pose.clip, None);
    assert_eq!(ortho.options.render.ortho, Some(2.5));
    assert_eq!(ortho.options.render.background.0, Background::Transparent);
    assert_eq!(
        ortho.options.render.overlay.0,
        OverlayLayers {
            axes: true,
            targets: true,
            ..OverlayLayers::NONE
        }
    );
    assert_eq!(ortho.options.render.adapter.to_string(), "llvmpipe");
}

#[test]
fn golden_dir_and_name_are_configurable() {
    let text = "name = \"smoke\"\ngolden_dir = \"img/goldens\"\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [2]\n";
    let suite = load("golden-dir", text).unwrap();
    assert_eq!(suite.name, "smoke");
    let dir = suite.path.parent().unwrap();
    assert_eq!(
        suite.golden_path(&suite.cases[0], 2.0),
        dir.join("img/goldens/a@2.png")
    );
    assert_eq!(suite.cases[0].thresholds, Thresholds::default());
}

fn parse_error(name: &str, text: &str) -> (usize, usize, String) {
    match load(name, text) {
        Err(e @ SuiteError::Parse { .. }) => {
            assert_eq!(e.exit_code(), 2);
            let SuiteError::Parse {
                line,
                column,
                message,
                ..
            } = e
            else {
                unreachable!()
            };
            (line, column, message)
        }
        other => panic!("{name}: expected a parse error, got {other:?}"),
    }
}

#[test]
fn unknown_key_is_an_error_with_its_line() {
    let text = "[defaults]\nsize = \"8x8\"\n\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\ncamra = \"front\"\n";
    let (line, column, message) = parse_error("unknown-key", text);
    assert_eq!((line, column), (8, 1), "{message}");
    assert!(message.contains("camra"), "{message}");

    let text = "[defaults]\nsize = \"8x8\"\nthreshold = { mean = 0.1, p95 = 0.2 }\n";
    let (line, _, message) = parse_error("unknown-threshold-key", text);
    assert_eq!(line, 3, "{message}");
    assert!(message.contains("p95"), "{message}");

    let (line, _, message) = parse_error("unknown-top", "\n\ngoldens = \"x\"\n");
    assert_eq!(line, 3, "{message}");
    // `name` and `model` belong to cases, not defaults.
    let (line, _, message) = parse_error("model-in-defaults", "[defaults]\n\nmodel = \"m.glb\"\n");
    assert_eq!(line, 3, "{message}");
}

#[test]
fn bad_values_are_errors_with_their_line() {
    let case = "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\n";
    for (key_value, needle) in [
        ("camera = \"sideways\"", "sideways"),
        ("overlay = \"bones\"", "bones"),
        ("fov = 190", "fov"),
        ("msaa = 2", "msaa"),
        ("ortho = -1", "ortho"),
        ("background = \"#12345\"", "background"),
        ("background = [0.5, 2.0, 0.0]", "background"),
        ("ik = [\"LeftArm=1,2,3\"]", "ik target"),
        ("ik = [\"A..B=1,2\"]", "ik target"),
        ("eye = [1, 2]", "3 finite numbers"),
        ("floor = \"maybe\"", "floor"),
        ("clip = -1", "clip index"),
        ("threshold = { mean = -0.5 }", "threshold"),
        ("threshold = { percentile = 99 }", "percentile"),
        ("msaa = \"four\"", ""),
    ] {
        let text = format!("{case}\n\n{key_value}\n");
        let (line, _, message) = parse_error("bad-value", &text);
        assert_eq!(line, 7, "{key_value}: {message}");
        assert!(message.contains(needle), "{key_value}: {message}");
    }
    let (line, _, message) = parse_error(
        "bad-time",
        "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0, -1]\n",
    );
    assert_eq!(line, 4);
    assert!(message.contains("-1"), "{message}");
    let (line, _, message) = parse_error(
        "dup-time",
        "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0.5, 0.5]\n",
    );
    assert_eq!(line, 4);
    assert!(message.contains("twice"), "{message}");
}

#[test]
fn bad_size_strings_are_errors_with_their_line() {
    for bad in [
        "256",
        "256x",
        "x256",
        "0x10",
        "10x0",
        "wide",
        "256x256x3",
        "99999x10",
        "-5x5",
    ] {
        let text = format!("[defaults]\n# size below\nsize = \"{bad}\"\n");
        let (line, column, message) = parse_error("bad-size", &text);
        assert_eq!((line, column), (3, 8), "{bad}: {message}");
        assert!(
            message.contains("bad size") && message.contains(bad),
            "{bad}: {message}"
        );
    }
    assert_eq!(
        "17X9".parse::<Size>().unwrap(),
        Size {
            width: 17,
            height: 9
        }
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    let (line, column, _) = parse_error("unicode", "# ünïcödé\n[defaults]\nfov = \"wide\" # ✓\n");
    assert_eq!((line, column), (3, 7));
    let (line, column, message) = parse_error("unicode2", "[defaults]\ncamera = \"fröñt\"\n");
    assert_eq!((line, column), (2, 10), "{message}");
}

#[test]
fn toml_syntax_error_has_a_line() {
    let (line, _, _) = parse_error("syntax", "[defaults]\nsize = \"8x8\n");
    assert_eq!(line, 2);
}

#[test]
fn missing_model_rig_and_script_are_reported() {
    let text = "[[case]]\nname = \"a\"\nmodel = \"models/Wolf.glb\"\ntimes = [0]\n";
    match load("missing-model", text) {
        Err(e @ SuiteError::MissingFile { .. }) => {
            assert_eq!(e.exit_code(), 2);
            let msg = e.to_string();
            assert!(msg.contains(":3:") && msg.contains("Wolf.glb"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    let text = "[defaults]\nscript = \"nope.rhai\"\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\n";
    assert!(matches!(
        load("missing-script", text),
        Err(SuiteError::MissingFile { what: "script", .. })
    ));
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-suite.toml");
    let err = Suite::load(&missing).unwrap_err();
    assert!(matches!(err, SuiteError::Read { .. }));
    assert_eq!(err.exit_code(), 2);
}

#[test]
fn case_rules_are_checked() {
    let dup = "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\n\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [1]\n";
    match load("dup", dup) {
        Err(SuiteError::Invalid { line, message, .. }) => {
            assert_eq!(line, 7);
            assert!(message.contains("line 2"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let no_times = "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\n";
    assert!(matches!(
        load("no-times", no_times),
        Err(SuiteError::Invalid { line: 2, .. })
    ));
    let slash = "[[case]]\nname = \"a/b\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\n";
    assert!(matches!(
        load("slash", slash),
        Err(SuiteError::Invalid { .. })
    ));
    // Times may come from [defaults].
    let from_defaults =
        "[defaults]\ntimes = [0.5, 2]\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\n";
    assert_eq!(
        load("times-defaults", from_defaults).unwrap().cases[0].times,
        vec![0.5, 2.0]
    );
}

#[test]
fn real_shared_model_paths_resolve() {
    let models = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/models"
    ));
    // A suite that would live in ../shared/models, naming models in their folders.
    let suite_path = models.join("virtual-suite.toml");
    let text = "[[case]]\nname = \"fox\"\nmodel = \"Fox/Fox.glb\"\nclip = \"Walk\"\ntimes = [0.3]\n\n\
                [[case]]\nname = \"cesium-man\"\nmodel = \"CesiumMan/CesiumMan.glb\"\ntimes = [1]\n";
    let suite = Suite::parse(text, &suite_path).unwrap();
    assert_eq!(suite.cases[0].model, models.join("Fox/Fox.glb"));
    assert!(suite.cases[1].model.is_file());
    assert_eq!(
        suite.golden_path(&suite.cases[0], 0.3),
        models.join("golden/fox@0.3.png")
    );
}

#[test]
fn render_options_deserialize_on_their_own() {
    let o: puppetry_session::RenderSpec =
        toml::from_str("size = \"32x16\"\noverlay = \"all\"\nmsaa = 1\nfloor = true\n").unwrap();
    assert_eq!(
        o.size,
        Size {
            width: 32,
            height: 16
        }
    );
    // "all": the six rig layers and the two mesh-line layers.
    let l = o.overlay.0;
    let on = [
        l.skeleton,
        l.joints,
        l.axes,
        l.names,
        l.targets,
        l.bounds,
        l.wireframe,
        l.normals,
    ];
    assert_eq!(on.iter().filter(|b| **b).count(), 8);
    assert_eq!(
        (o.msaa.samples(), o.floor.0, o.camera.0),
        (1, true, CameraPreset::ThreeQuarter)
    );
    let err = toml::from_str::<puppetry_session::RenderSpec>("\nsize = \"1x1\"\nname = \"x\"\n")
        .unwrap_err();
    assert!(err.message().contains("name"), "{err}");
    // A case's keys over [defaults], key by key.
    let text = "[defaults]\nmsaa = 1\nfov = 40\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\nmsaa = 4\n";
    let suite = load("merge", text).unwrap();
    let r = &suite.cases[0].options.render;
    assert_eq!((r.msaa.samples(), r.fov), (4, Some(40.0)));
}

#[test]
fn golden_dir_outside_the_suite_folder_is_flagged() {
    for (dir, outside) in [
        ("golden", false),
        ("img/goldens", false),
        ("../../x", true),
        ("/tmp/goldens", true),
    ] {
        let text = format!(
            "golden_dir = \"{dir}\"\n[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\n"
        );
        let suite = load("golden-outside", &text).unwrap();
        assert_eq!(suite.golden_dir_outside, outside, "{dir}");
    }
}

#[test]
fn every_option_key_is_known_and_ik_takes_an_orientation() {
    let keys = CaseSpec::keys();
    for k in [
        "scene",
        "rig",
        "clip",
        "ik",
        "solver",
        "ik_weight",
        "ik_tolerance",
        "ik_iterations",
        "script",
        "size",
        "camera",
        "eye",
        "look_at",
        "up",
        "fov",
        "ortho",
        "overlay",
        "background",
        "floor",
        "msaa",
        "adapter",
    ] {
        assert!(keys.contains(&k), "{k} missing from {keys:?}");
    }
    let text = "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\nik = [\"A..B=1,2,3@0,0,2,0\"]\nsolver = \"fabrik\"\nik_tolerance = 0.001\nik_iterations = 20\n";
    let suite = load("ik-quat", text).unwrap();
    let pose = &suite.cases[0].options.pose;
    assert_eq!(
        pose.ik[0].orientation,
        Some(glam::Quat::from_xyzw(0.0, 0.0, 1.0, 0.0))
    );
    assert_eq!(pose.solver.0, puppetry_session::ik::Solver::Fabrik);
    assert_eq!((pose.ik_tolerance, pose.ik_iterations), (0.001, 20));
    let bad =
        "[[case]]\nname = \"a\"\nmodel = \"models/Fox.glb\"\ntimes = [0]\nik_iterations = 0\n";
    assert!(matches!(
        load("ik-iter", bad),
        Err(SuiteError::Invalid { line: 2, .. })
    ));
}

#[test]
fn times_format_minimally() {
    assert_eq!(format_time(0.3), "0.3");
    assert_eq!(format_time(1.0), "1");
    assert_eq!(format_time(0.0), "0");
    assert_eq!(format_time(-0.0), "0");
    assert_eq!(format_time(2.25), "2.25");
    assert_eq!(format_time(0.1 + 0.2), "0.3");
}
