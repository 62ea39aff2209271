//! Hostile input around the importer (issue 18): each command line here once panicked, hung,
//! read without bound or exited with the wrong code. Commands that need no GPU run under a
//! 3 GiB address-space cap (`ulimit -v`), so a regression fails instead of swapping; every
//! run has a deadline, so a hang fails too.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_puppetry");

fn temp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("hostile-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn model(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/models")
        .join(rel)
        .display()
        .to_string()
}

/// Runs puppetry with a deadline; `capped` adds a 3 GiB address-space limit.
fn run(args: &[&str], capped: bool, deadline: Duration) -> Output {
    let mut cmd = if capped {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg("ulimit -v 3145728 && exec \"$0\" \"$@\"")
            .arg(BIN)
            .args(args);
        c
    } else {
        let mut c = Command::new(BIN);
        c.args(args);
        c
    };
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain both pipes while waiting: a child whose output outgrows the pipe buffer would
    // otherwise block on its write and look like a hang.
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = r.read_to_end(&mut buf);
            buf
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > deadline {
            let _ = child.kill();
            panic!("puppetry {args:?} still running after {deadline:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

fn expect_exit(args: &[&str], capped: bool, code: i32, needle: &str) -> String {
    let out = run(args, capped, Duration::from_secs(120));
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "puppetry {args:?}:\n{err}");
    assert!(
        !err.contains("panicked"),
        "puppetry {args:?} panicked:\n{err}"
    );
    assert!(
        err.contains(needle),
        "puppetry {args:?}: no {needle:?} in:\n{err}"
    );
    err
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(ok.success(), "mkfifo is needed for this test");
}

#[test]
fn extreme_frame_ranges_and_rates_are_bad_input_not_panics() {
    let d = temp("frames");
    let out = format!("{}/seq/", d.display());
    let fox = model("Fox/Fox.glb");
    for frames in [
        "--frames=-9223372036854775807..9223372036854775807",
        "--frames=-9223372036854775808..100",
        "--frames=0..100001",
    ] {
        expect_exit(&["render", &fox, frames, "-o", &out], true, 2, "--frames");
    }
    expect_exit(
        &[
            "render", &fox, "--frames", "0..3", "--fps", "1e30", "-o", &out,
        ],
        true,
        2,
        "--fps",
    );
    expect_exit(
        &[
            "render", &fox, "--frames", "0..3", "--fps", "NaN", "-o", &out,
        ],
        true,
        2,
        "--fps",
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scripts/hand-circle.rhai");
    let baked = d.join("b.glb");
    expect_exit(
        &[
            "bake",
            "--script",
            &script.display().to_string(),
            "--fps",
            "1e30",
            "-o",
            &baked.display().to_string(),
        ],
        true,
        2,
        "--fps",
    );
}

#[test]
fn devices_and_pipes_are_refused_unread() {
    let d = temp("pipes");
    let fifo = d.join("pipe.toml");
    mkfifo(&fifo);
    let fifo = fifo.display().to_string();
    let fox = model("Fox/Fox.glb");
    let png = d.join("x.png").display().to_string();
    for source in ["/dev/zero", fifo.as_str()] {
        expect_exit(&["info", &fox, "--rig", source], true, 2, source);
        expect_exit(
            &["pose", &fox, "--script", source, "--json"],
            true,
            2,
            source,
        );
        expect_exit(&["test", source, "--list"], true, 2, source);
        expect_exit(&["rig", source, "-o", &png], true, 2, source);
        expect_exit(&["diff", source, source], true, 2, source);
        expect_exit(&["info", source], true, 2, source);
    }
}

#[test]
fn unwritable_outputs_and_oversized_sheets_exit_2() {
    let d = temp("outputs");
    let blocker = d.join("file");
    std::fs::write(&blocker, b"x").unwrap();
    // A folder cannot be created under a file.
    let under = blocker.join("sub/out.png").display().to_string();
    let fox = model("Fox/Fox.glb");
    expect_exit(
        &["render", &fox, "--size", "16x16", "-o", &under],
        false,
        2,
        "file",
    );
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/rigs/planar-arm.toml");
    expect_exit(
        &[
            "rig",
            &rig.display().to_string(),
            "-o",
            &blocker.join("a.glb").display().to_string(),
        ],
        true,
        2,
        "a.glb",
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scripts/hand-circle.rhai");
    expect_exit(
        &[
            "bake",
            "--script",
            &script.display().to_string(),
            "-o",
            &blocker.join("b.glb").display().to_string(),
        ],
        true,
        2,
        "b.glb",
    );
    let sheet = d.join("sheet.png").display().to_string();
    expect_exit(
        &[
            "render",
            &fox,
            "--frames",
            "0..4",
            "--size",
            "4096x4096",
            "--contact-sheet",
            "4x4",
            "-o",
            &sheet,
        ],
        false,
        2,
        "contact-sheet",
    );
}

#[test]
fn suite_golden_dir_outside_its_folder_needs_a_flag_to_update() {
    let d = temp("golden-outside");
    let suite = d.join("s.toml");
    std::fs::write(
        &suite,
        format!(
            "golden_dir = \"../elsewhere\"\n[[case]]\nname = \"a\"\nmodel = \"{}\"\ntimes = [0]\nsize = \"16x16\"\n",
            model("Fox/Fox.glb")
        ),
    )
    .unwrap();
    let s = suite.display().to_string();
    let out = d.join("out").display().to_string();
    expect_exit(
        &["test", &s, "--update", "--out", &out],
        true,
        2,
        "--allow-outside-golden-dir",
    );
    assert!(!d.join("../elsewhere").exists());
}

#[test]
fn a_50000_case_suite_lists_in_linear_time() {
    let d = temp("big-suite");
    std::fs::write(d.join("m.glb"), b"").unwrap();
    let mut text = String::with_capacity(50_000 * 60);
    for i in 0..50_000 {
        text.push_str(&format!(
            "[[case]]\nname = \"c{i}\"\nmodel = \"m.glb\"\ntimes = [0]\n"
        ));
    }
    let suite = d.join("s.toml");
    std::fs::write(&suite, text).unwrap();
    // Quadratic listing took 15 s for 20,000 cases; linear is well under a second. The
    // deadline only catches the quadratic class, not a speed target.
    let out = run(
        &["test", &suite.display().to_string(), "--list"],
        true,
        Duration::from_secs(60),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 50_000);
}

#[test]
fn info_on_a_200000_deep_chain_prints_linear_output() {
    let d = temp("deep");
    let n = 200_000;
    let mut nodes = String::with_capacity(n * 24);
    for i in 0..n {
        if i + 1 < n {
            nodes.push_str(&format!("{{\"children\":[{}]}},", i + 1));
        } else {
            nodes.push_str("{}");
        }
    }
    let gltf = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],\"nodes\":[{nodes}]}}"
    );
    let path = d.join("deep.gltf");
    std::fs::write(&path, gltf).unwrap();
    let out = run(
        &["info", &path.display().to_string()],
        true,
        Duration::from_secs(300),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 200,000 lines of at most ~100 bytes: linear. (Indented by depth it was ~40 GB.)
    assert!(out.stdout.len() < 40 << 20, "{} bytes", out.stdout.len());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("(depth 199999)"),
        "the deepest node names its depth"
    );
}

/// `pose --json` on a legal million-node file (9.9 MB) took 3.3 GB when the document was
/// built as a `serde_json::Value` tree before printing; streamed, it stays under a 1 GiB
/// address-space cap (563 MB peak RSS measured), every node printed.
#[test]
fn pose_json_on_a_million_nodes_streams_under_1_gib() {
    let d = temp("million");
    let n = 1_000_000;
    let list: Vec<String> = (0..n).map(|i| i.to_string()).collect();
    let gltf = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"scene\":0,\"scenes\":[{{\"nodes\":[{}]}}],\"nodes\":[{}]}}",
        list.join(","),
        vec!["{}"; n].join(",")
    );
    let path = d.join("flat.gltf");
    std::fs::write(&path, gltf).unwrap();
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(["pose", &path.display().to_string(), "--json"]);
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::str::from_utf8(&out.stdout).unwrap();
    assert_eq!(text.matches("\"world\":").count(), n);
    assert!(
        text.starts_with("{\"clip\":null,\"nodes\":[{\"name\":"),
        "{}",
        &text[..80]
    );
    assert!(text.ends_with("],\"primitives\":[],\"time\":0.0}\n"));
}
