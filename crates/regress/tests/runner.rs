//! The runner end to end with a fake renderer drawing synthetic figures: missing goldens,
//! updates, regressions, artefacts, reports, shards, filters and exit codes.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use common::{Figure, draw};
use puppetry_regress::{
    CaseRenderer, PngMetadata, ProgressMode, RenderError, Rendered, RunError, RunOptions, Shard,
    Status, SuiteResult, Update, read_png, run_suite, select_shots,
};

/// The runner does not interpret options: a plain table, `size = "WxH"` read here.
type Case = puppetry_regress::Case<toml::Table>;
type Suite = puppetry_regress::Suite<toml::Table>;

/// Draws the figure with the limb at `60° + 20°·time`; `changes` perturbs chosen cases.
struct FakeRenderer {
    changes: Mutex<HashMap<String, Figure>>,
    adapter: String,
}

impl FakeRenderer {
    fn new() -> Self {
        Self {
            changes: Mutex::new(HashMap::new()),
            adapter: "llvmpipe (LLVM 19.1.7, 256 bits)".to_owned(),
        }
    }

    fn change(&self, case: &str, f: Figure) {
        self.changes.lock().unwrap().insert(case.to_owned(), f);
    }
}

fn figure_for(case: &Case, time: f32) -> Figure {
    let size = case
        .options
        .get("size")
        .and_then(|v| v.as_str())
        .and_then(|s| s.split_once('x'))
        .and_then(|(w, _)| w.parse().ok())
        .unwrap_or(64);
    Figure {
        size,
        limb_degrees: 60.0 + 20.0 * time,
        ..Figure::default()
    }
}

impl CaseRenderer<toml::Table> for FakeRenderer {
    fn render(&self, case: &Case, time: f32) -> Result<Rendered, RenderError> {
        if case.name == "broken-model" {
            return Err(RenderError::Input(format!(
                "{}: not a glTF file",
                case.model.display()
            )));
        }
        if case.name == "no-adapter" {
            return Err("no adapter found; apt-get install mesa-vulkan-drivers"
                .to_owned()
                .into());
        }
        let mut f = figure_for(case, time);
        if let Some(c) = self.changes.lock().unwrap().get(&case.name) {
            f = Figure {
                size: f.size,
                limb_degrees: f.limb_degrees + c.limb_degrees,
                ..*c
            };
        }
        Ok(Rendered {
            image: draw(&f),
            adapter: self.adapter.clone(),
            driver: "Mesa 25.0.7".to_owned(),
        })
    }
}

/// A figure change that only rotates the limb by `degrees`.
fn rotate(degrees: f32) -> Figure {
    Figure {
        limb_degrees: degrees,
        ..Figure::default()
    }
}

fn scratch(name: &str, suite_text: &str) -> (PathBuf, Suite) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("runner-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::write(dir.join("models/fig.glb"), b"").unwrap();
    let path = dir.join("suite.toml");
    std::fs::write(&path, suite_text).unwrap();
    (dir.clone(), Suite::load(&path).unwrap())
}

const SUITE: &str = r#"
name = "figures <&> 'quoted'"
[defaults]
size = "64x64"
threshold = { mean = 0.02, p99 = 0.05 }

[[case]]
name = "arm"
model = "models/fig.glb"
times = [0, 0.5]

[[case]]
name = "leg"
model = "models/fig.glb"
times = [1]

[[case]]
name = "head"
model = "models/fig.glb"
times = [0.25]
"#;

fn options(dir: &Path) -> RunOptions {
    RunOptions {
        jobs: 2,
        out_dir: dir.join("out"),
        progress: ProgressMode::Quiet,
        ..RunOptions::default()
    }
}

fn status_of(r: &SuiteResult, id: &str) -> Status {
    r.shots
        .iter()
        .find(|s| s.id == id)
        .unwrap_or_else(|| panic!("no {id}"))
        .status
}

#[test]
fn missing_then_update_then_pass_then_regress() {
    let (dir, suite) = scratch("lifecycle", SUITE);
    let renderer = FakeRenderer::new();
    let opts = options(&dir);

    // 1. No goldens: every shot is missing, with the command that creates it.
    let r = run_suite(&suite, &renderer, &opts).unwrap();
    assert_eq!(r.shots.len(), 4);
    assert_eq!(r.count(Status::Missing), 4);
    assert_eq!(r.exit_code(), 1);
    let arm = r.shots.iter().find(|s| s.id == "arm@0.5").unwrap();
    assert!(arm.message.contains("--update='arm'"), "{}", arm.message);
    assert!(arm.message.contains("puppetry test"), "{}", arm.message);
    assert!(dir.join("out/cases/arm@0.5/actual.png").is_file());
    assert!(
        !dir.join("golden/arm@0.5.png").exists(),
        "never written without --update"
    );

    // 2. --update=arm writes only arm's goldens, and says so.
    let r = run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Matching("arm".into()),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(status_of(&r, "arm@0"), Status::Updated);
    assert_eq!(status_of(&r, "arm@0.5"), Status::Updated);
    assert_eq!(status_of(&r, "leg@1"), Status::Missing);
    assert_eq!(r.exit_code(), 1);
    let arm = r.shots.iter().find(|s| s.id == "arm@0").unwrap();
    assert!(
        arm.message.contains("wrote golden") && arm.message.contains("was missing"),
        "{}",
        arm.message
    );
    let (golden, chunks) = read_png(&dir.join("golden/arm@0.png")).unwrap();
    assert_eq!(golden.dimensions(), (64, 64));
    assert_eq!(
        PngMetadata::from_chunks(&chunks),
        PngMetadata {
            adapter: Some(renderer.adapter.clone()),
            driver: Some("Mesa 25.0.7".into())
        }
    );
    assert!(!dir.join("golden/leg@1.png").exists());

    // 3. --update (all failing or missing) writes the rest; the run then exits 0.
    let r = run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Failing,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(r.count(Status::Updated), 2, "{}", r.summary_line());
    assert_eq!(r.count(Status::Passed), 2);
    assert_eq!(r.exit_code(), 0);

    // 4. A plain run: everything byte-identical.
    let r = run_suite(&suite, &renderer, &opts).unwrap();
    assert_eq!(r.count(Status::Passed), 4);
    assert!(
        r.shots
            .iter()
            .all(|s| s.comparison.as_ref().unwrap().identical)
    );
    assert!(r.shots.iter().all(|s| !s.adapter_mismatch));
    assert_eq!(r.exit_code(), 0);
    assert!(
        !dir.join("out/cases").join("arm@0.5").exists(),
        "stale artefacts are cleared"
    );

    // 5. Regressions: leg's limb by 10°, head's by 3°. Both fail, leg (worse) first.
    renderer.change("leg", rotate(10.0));
    renderer.change("head", rotate(3.0));
    let before = std::fs::read(dir.join("golden/leg@1.png")).unwrap();
    let r = run_suite(&suite, &renderer, &opts).unwrap();
    assert_eq!(r.exit_code(), 1);
    let ids: Vec<&str> = r.shots.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(&ids[..2], &["leg@1", "head@0.25"], "worst first");
    assert_eq!(r.shots[0].status, Status::Failed);
    assert!(
        r.shots[0].message.contains("foreground"),
        "{}",
        r.shots[0].message
    );
    for name in ["actual.png", "expected.png", "flip.png", "side_by_side.png"] {
        assert!(dir.join("out/cases/leg@1").join(name).is_file(), "{name}");
    }
    let (sbs, _) = read_png(&dir.join("out/cases/leg@1/side_by_side.png")).unwrap();
    assert_eq!(sbs.dimensions(), (3 * 64 + 8, 64));
    assert!(
        !dir.join("out/cases/arm@0").exists(),
        "no artefacts for passing shots"
    );
    assert_eq!(
        std::fs::read(dir.join("golden/leg@1.png")).unwrap(),
        before,
        "golden untouched"
    );

    // The HTML report: self-contained, failing shots first, images inlined.
    let html = std::fs::read_to_string(dir.join("out/report.html")).unwrap();
    let pos = |s: &str| {
        html.find(&format!("id=\"{s}\""))
            .unwrap_or_else(|| panic!("{s} not in report"))
    };
    assert!(pos("leg@1") < pos("head@0.25"));
    assert!(pos("head@0.25") < pos("arm@0"));
    assert!(pos("head@0.25") < pos("arm@0.5"));
    assert_eq!(
        html.matches("data:image/png;base64,").count(),
        3 + 3 + 1 + 1
    );
    assert!(
        !html.contains("src=\"cases/"),
        "no links to files: {}",
        &html[..200]
    );
    assert!(html.contains("llvmpipe (LLVM 19.1.7, 256 bits)"));
    assert!(html.contains("figures &lt;&amp;&gt; &apos;quoted&apos;"));

    // 6. --update=leg fixes leg only.
    let r = run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Matching("l*".into()),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(status_of(&r, "leg@1"), Status::Updated);
    assert_eq!(status_of(&r, "head@0.25"), Status::Failed);
    let leg = r.shots.iter().find(|s| s.id == "leg@1").unwrap();
    assert!(leg.message.contains("was failing"), "{}", leg.message);
    assert_ne!(std::fs::read(dir.join("golden/leg@1.png")).unwrap(), before);
}

#[test]
fn reports_are_well_formed() {
    let (dir, suite) = scratch("reports", SUITE);
    let renderer = FakeRenderer::new();
    let opts = options(&dir);
    run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Failing,
            ..opts.clone()
        },
    )
    .unwrap();
    renderer.change("leg", rotate(10.0));
    let r = run_suite(
        &suite,
        &renderer,
        &RunOptions {
            filter: Some("{arm@0,leg}".into()),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(r.shots.len(), 2);
    assert_eq!(
        r.count(Status::Failed),
        1,
        "leg moved 10°: {}",
        r.summary_line()
    );

    // summary.json
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(json["suite"], "figures <&> 'quoted'");
    assert_eq!(json["total"], 2);
    assert_eq!(json["failed"], 1);
    assert_eq!(json["exit_code"], 1);
    let shots = json["shots"].as_array().unwrap();
    assert_eq!(shots[0]["status"], "failed");
    assert_eq!(shots[0]["id"], "leg@1");
    assert_eq!(shots[0]["artefacts"]["flip"], "cases/leg@1/flip.png");
    assert!(
        shots[0]["comparison"]["foreground"]["percentile"]
            .as_f64()
            .unwrap()
            > 0.05
    );
    assert_eq!(shots[1]["status"], "passed");
    assert_eq!(shots[1]["adapter"], "llvmpipe (LLVM 19.1.7, 256 bits)");

    // junit.xml: parse every event; check counts, names and escaping.
    let xml = std::fs::read_to_string(dir.join("out/junit.xml")).unwrap();
    let mut reader = quick_xml::Reader::from_str(&xml);
    let mut testcases = Vec::new();
    let mut failures = 0;
    let mut suite_name = String::new();
    loop {
        match reader.read_event().unwrap() {
            quick_xml::events::Event::Eof => break,
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k.as_bytes())
                        .map(|a| {
                            a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                                .unwrap()
                                .into_owned()
                        })
                };
                match e.name().as_ref() {
                    b"testsuite" => {
                        suite_name = attr("name").unwrap();
                        assert_eq!(attr("tests").as_deref(), Some("2"));
                        assert_eq!(attr("failures").as_deref(), Some("1"));
                        assert_eq!(attr("errors").as_deref(), Some("0"));
                    }
                    b"testcase" => testcases.push(attr("name").unwrap()),
                    b"failure" => {
                        failures += 1;
                        assert!(attr("message").unwrap().contains("foreground p99"));
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    assert_eq!(suite_name, "figures <&> 'quoted'");
    assert_eq!(testcases, vec!["leg@1", "arm@0"]);
    assert_eq!(failures, 1);
}

#[test]
fn adapter_mismatch_is_flagged() {
    let (dir, suite) = scratch("adapter", SUITE);
    let mut renderer = FakeRenderer::new();
    let opts = RunOptions {
        filter: Some("head".into()),
        ..options(&dir)
    };
    run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Failing,
            ..opts.clone()
        },
    )
    .unwrap();
    renderer.adapter = "NVIDIA GeForce RTX 4090".to_owned();
    let r = run_suite(&suite, &renderer, &opts).unwrap();
    assert_eq!(r.exit_code(), 0);
    assert!(r.shots[0].adapter_mismatch);
    assert_eq!(
        r.shots[0].golden_meta.adapter.as_deref(),
        Some("llvmpipe (LLVM 19.1.7, 256 bits)")
    );
    let html = std::fs::read_to_string(dir.join("out/report.html")).unwrap();
    assert!(html.contains("different adapter"), "summary warning");
    assert!(
        html.contains("adapter/driver differs from the golden"),
        "per-shot warning"
    );
}

#[test]
fn exit_codes_for_render_and_input_errors() {
    let text = format!(
        "{SUITE}\n[[case]]\nname = \"no-adapter\"\nmodel = \"models/fig.glb\"\ntimes = [0]\n"
    );
    let (dir, suite) = scratch("errors", &text);
    let renderer = FakeRenderer::new();
    let opts = options(&dir);
    run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Failing,
            ..opts.clone()
        },
    )
    .unwrap();
    let r = run_suite(&suite, &renderer, &opts).unwrap();
    assert_eq!(status_of(&r, "no-adapter@0"), Status::RenderFailed);
    assert_eq!(r.shots[0].id, "no-adapter@0", "errors sort first");
    assert!(r.shots[0].message.contains("mesa-vulkan-drivers"));
    assert_eq!(r.exit_code(), 1);

    let text = format!(
        "{text}\n[[case]]\nname = \"broken-model\"\nmodel = \"models/fig.glb\"\ntimes = [0]\n"
    );
    let (dir, suite) = scratch("errors2", &text);
    let r = run_suite(&suite, &renderer, &options(&dir)).unwrap();
    assert_eq!(status_of(&r, "broken-model@0"), Status::InputError);
    assert_eq!(r.exit_code(), 2);
    let xml = std::fs::read_to_string(dir.join("out/junit.xml")).unwrap();
    assert!(xml.contains("errors=\"2\""), "{xml}");
}

#[test]
fn list_selects_without_rendering_or_writing() {
    struct Panics;
    impl CaseRenderer<toml::Table> for Panics {
        fn render(&self, _: &Case, _: f32) -> Result<Rendered, RenderError> {
            panic!("--list must not render");
        }
    }
    let (dir, suite) = scratch("list", SUITE);
    let r = run_suite(
        &suite,
        &Panics,
        &RunOptions {
            list: true,
            ..options(&dir)
        },
    )
    .unwrap();
    assert_eq!(r.listed, vec!["arm@0", "arm@0.5", "head@0.25", "leg@1"]);
    assert!(r.shots.is_empty());
    assert_eq!(r.exit_code(), 0);
    assert!(!dir.join("out").exists());
}

#[test]
fn filter_globs_match_names_and_ids() {
    let (dir, suite) = scratch("filter", SUITE);
    let sel = |f: &str| {
        select_shots(
            &suite,
            &RunOptions {
                filter: Some(f.into()),
                ..options(&dir)
            },
        )
        .unwrap()
    };
    assert_eq!(sel("arm"), vec!["arm@0", "arm@0.5"]);
    assert_eq!(sel("*e*"), vec!["head@0.25", "leg@1"]);
    assert_eq!(sel("*@0.5"), vec!["arm@0.5"]);
    assert_eq!(sel("{leg,head}"), vec!["head@0.25", "leg@1"]);
    assert_eq!(sel("ar?@0"), vec!["arm@0"]);
    assert!(sel("nothing*").is_empty());
    let err = select_shots(
        &suite,
        &RunOptions {
            filter: Some("arm[".into()),
            ..options(&dir)
        },
    )
    .unwrap_err();
    assert!(matches!(err, RunError::BadGlob { .. }));
    assert_eq!(err.exit_code(), 2);
}

#[test]
fn shards_split_stably() {
    let mut text = String::from("[defaults]\ntimes = [0, 1, 2]\n");
    let names: Vec<String> = (0..11)
        .map(|i| format!("case-{:02}", (i * 7) % 11))
        .collect();
    for n in &names {
        text.push_str(&format!(
            "[[case]]\nname = \"{n}\"\nmodel = \"models/fig.glb\"\n"
        ));
    }
    let (dir, suite) = scratch("shard", &text);
    // The same cases in the reverse file order.
    let mut reversed = suite.clone();
    reversed.cases.reverse();
    let all = select_shots(&suite, &options(&dir)).unwrap();
    assert_eq!(all.len(), 33);
    for count in 1..=6 {
        let mut union = Vec::new();
        let mut sizes = Vec::new();
        for index in 1..=count {
            let opts = RunOptions {
                shard: Some(Shard { index, count }),
                ..options(&dir)
            };
            let part = select_shots(&suite, &opts).unwrap();
            assert_eq!(
                part,
                select_shots(&reversed, &opts).unwrap(),
                "independent of file order"
            );
            sizes.push(part.len());
            union.extend(part);
        }
        union.sort();
        assert_eq!(
            union, all,
            "{count} shards are disjoint and cover everything"
        );
        let (min, max) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
        assert!(max - min <= 1, "{count} shards balanced: {sizes:?}");
    }
    // The documented rule: k-th id in sorted order goes to shard k % N + 1.
    let second = select_shots(
        &suite,
        &RunOptions {
            shard: Some("2/4".parse().unwrap()),
            ..options(&dir)
        },
    )
    .unwrap();
    let expected: Vec<String> = all.iter().skip(1).step_by(4).cloned().collect();
    assert_eq!(second, expected);
    for bad in ["0/3", "4/3", "1/0", "3", "a/b", "1/2/3"] {
        assert!(
            matches!(bad.parse::<Shard>(), Err(RunError::BadShard(_))),
            "{bad}"
        );
    }
}

#[test]
fn parallel_and_serial_runs_agree() {
    let (dir, suite) = scratch("jobs", SUITE);
    let renderer = FakeRenderer::new();
    run_suite(
        &suite,
        &renderer,
        &RunOptions {
            update: Update::Failing,
            ..options(&dir)
        },
    )
    .unwrap();
    renderer.change("arm", rotate(8.0));
    let summarize = |r: SuiteResult| -> Vec<(String, Status)> {
        r.shots.into_iter().map(|s| (s.id, s.status)).collect()
    };
    let serial = summarize(
        run_suite(
            &suite,
            &renderer,
            &RunOptions {
                jobs: 1,
                ..options(&dir)
            },
        )
        .unwrap(),
    );
    let parallel = summarize(
        run_suite(
            &suite,
            &renderer,
            &RunOptions {
                jobs: 8,
                ..options(&dir)
            },
        )
        .unwrap(),
    );
    let default_jobs = summarize(
        run_suite(
            &suite,
            &renderer,
            &RunOptions {
                jobs: 0,
                progress: ProgressMode::Plain,
                ..options(&dir)
            },
        )
        .unwrap(),
    );
    assert_eq!(serial, parallel);
    assert_eq!(serial, default_jobs);
    assert_eq!(
        serial.iter().filter(|(_, s)| *s == Status::Failed).count(),
        2
    );
}
