//! One table of cases (`tests/frontends/cases.toml`, a suite file) rendered by every front
//! end — the suite runner, the command line and the viewer — must give the same bytes: the
//! three build the same `puppetry_session` specs, so a difference is a front end with its own
//! copy of something. All three render on this machine in this run (lavapipe's output
//! depends on the CPU, so nothing is compared with images made elsewhere): the suite runner
//! writes its images as goldens into a scratch copy (`--update`), and the command line and
//! the viewer must match those bytes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_puppetry");
const REPO: &str = env!("CARGO_MANIFEST_DIR");
const SUITE: &str = "tests/frontends/cases.toml";

fn temp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("frontends-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(argv: &[String], window: bool) -> Output {
    let mut cmd = if window {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", BIN]);
        c
    } else {
        Command::new(BIN)
    };
    let out = cmd.args(argv).current_dir(REPO).output().unwrap();
    assert!(
        out.status.success(),
        "puppetry {argv:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn pixels(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

struct Case {
    name: String,
    model: String,
    time: String,
    flags: Vec<String>,
}

/// Every case of the table as the command-line flags that mean the same: `k = v` becomes
/// `--k v` (`_` as `-`), lists of IK requests repeat `--ik`, other lists join with commas,
/// paths resolve against the suite file.
fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(Path::new(REPO).join(SUITE)).unwrap();
    let suite: toml::Table = toml::from_str(&text).unwrap();
    let defaults = suite["defaults"].as_table().unwrap().clone();
    let dir = Path::new(SUITE).parent().unwrap();
    let value = |key: &str, v: &toml::Value| -> Vec<String> {
        let flag = format!("--{}", key.replace('_', "-"));
        let path_key = matches!(key, "rig" | "script");
        match v {
            toml::Value::String(s) if path_key => {
                vec![flag, dir.join(s).display().to_string()]
            }
            toml::Value::String(s) => vec![flag, s.clone()],
            toml::Value::Integer(i) => vec![flag, i.to_string()],
            toml::Value::Float(f) => vec![flag, f.to_string()],
            toml::Value::Boolean(b) => vec![flag, if *b { "on" } else { "off" }.to_owned()],
            toml::Value::Array(a) if key == "ik" => a
                .iter()
                .flat_map(|x| [flag.clone(), x.as_str().unwrap().to_owned()])
                .collect(),
            toml::Value::Array(a) => vec![
                flag,
                a.iter()
                    .map(|x| x.as_str().map_or_else(|| x.to_string(), str::to_owned))
                    .collect::<Vec<_>>()
                    .join(","),
            ],
            other => panic!("{key}: no flag form for {other:?}"),
        }
    };
    suite["case"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let c = c.as_table().unwrap();
            let mut merged = defaults.clone();
            for (k, v) in c {
                merged.insert(k.clone(), v.clone());
            }
            let times = merged["times"].as_array().unwrap();
            assert_eq!(times.len(), 1, "one time per case here");
            let time = times[0].to_string();
            let mut flags = Vec::new();
            for (k, v) in &merged {
                if !matches!(k.as_str(), "name" | "model" | "times" | "threshold") {
                    flags.extend(value(k, v));
                }
            }
            Case {
                name: c["name"].as_str().unwrap().to_owned(),
                model: dir.join(c["model"].as_str().unwrap()).display().to_string(),
                time,
                flags,
            }
        })
        .collect()
}

/// The suite front end's images: the table copied to a scratch folder with its paths made
/// absolute, rendered by `puppetry test --update` into that folder's `golden/`. Made once.
fn suite_images() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = temp("suite");
        let src = Path::new(REPO).join(SUITE);
        let base = src.parent().unwrap().to_owned();
        let mut suite: toml::Table =
            toml::from_str(&std::fs::read_to_string(&src).unwrap()).unwrap();
        if let Some(cases) = suite.get_mut("case").and_then(|c| c.as_array_mut()) {
            for c in cases {
                let t = c.as_table_mut().unwrap();
                for key in ["model", "rig", "script"] {
                    if let Some(toml::Value::String(p)) = t.get_mut(key) {
                        *p = base.join(&*p).display().to_string();
                    }
                }
            }
        }
        let copy = dir.join("cases.toml");
        std::fs::write(&copy, toml::to_string(&suite).unwrap()).unwrap();
        let out = dir.join("out").display().to_string();
        let args: Vec<String> = vec![
            "test".into(),
            copy.display().to_string(),
            "--update".into(),
            "--out".into(),
            out,
        ];
        run(&args, false);
        dir
    })
}

/// The suite's golden of `case`, named as the suite runner names it (`format_time`: the
/// shortest form of the time, so `times = [0.0]` writes `@0`).
fn golden(case: &Case) -> PathBuf {
    let time: f32 = case.time.parse().expect("a case time is a number");
    suite_images().join("golden").join(format!(
        "{}@{}.png",
        case.name,
        puppetry_regress::format_time(time)
    ))
}

#[test]
fn suite_front_end_renders_every_case_and_passes_against_itself() {
    let dir = suite_images();
    for c in cases() {
        assert!(golden(&c).is_file(), "{}: no image from the suite", c.name);
    }
    // A second run against those images: thresholds of 0, so every shot must be identical.
    let out = dir.join("again");
    let args: Vec<String> = vec![
        "test".into(),
        dir.join("cases.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    run(&args, false);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let shots = summary["shots"].as_array().unwrap();
    assert_eq!(shots.len(), cases().len());
    for s in shots {
        assert_eq!(s["status"], "passed", "{s}");
        assert_eq!(s["comparison"]["identical"], true, "{s}");
    }
}

#[test]
fn command_line_front_end_matches_the_goldens_exactly() {
    let out = temp("cli");
    for c in cases() {
        let png = out.join(format!("{}.png", c.name));
        let mut argv = vec![
            "render".to_owned(),
            c.model.clone(),
            "--time".into(),
            c.time.clone(),
        ];
        argv.extend(c.flags.iter().cloned());
        argv.extend(["-o".to_owned(), png.display().to_string()]);
        run(&argv, false);
        assert!(
            pixels(&png) == pixels(&golden(&c)),
            "{}: `puppetry {}` differs from the suite's golden",
            c.name,
            argv.join(" ")
        );
    }
}

#[test]
fn viewer_front_end_matches_the_goldens_exactly() {
    let out = temp("viewer");
    for c in cases() {
        let png = out.join(format!("{}.png", c.name));
        let mut argv = vec![
            "view".to_owned(),
            c.model.clone(),
            "--time".into(),
            c.time.clone(),
        ];
        argv.extend(c.flags.iter().cloned());
        argv.extend([
            "--screenshot".to_owned(),
            png.display().to_string(),
            "--after-frames".into(),
            "2".into(),
        ]);
        run(&argv, true);
        assert!(
            pixels(&png) == pixels(&golden(&c)),
            "{}: `puppetry {}` differs from the suite's golden",
            c.name,
            argv.join(" ")
        );
    }
}
