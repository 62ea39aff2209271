//! Every command line the README, `docs/*.md` and every `--help` example show runs here, as
//! written, and must succeed: test what users type. (`cargo run --release --` is the built
//! binary; `xvfb-run -a` gives the viewer a display; interactive `view` commands must still
//! be running after a few seconds — the window opened and nothing failed — and are then
//! stopped.)
//!
//! The commands run in a scratch checkout (`target/doc-commands/root/main`) holding copies of
//! `assets/`, `tests/render/`, `tests/fixtures/`, `tests/pose/`, `tests/reference/` and `../shared` beside it, so
//! nothing they write lands in the repository. They run in document order, so a command may use a file an earlier one
//! wrote (`puppetry rig … -o arm.glb`, then `puppetry info arm.glb`).

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_puppetry");
const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// Commands that are not run here, each with the reason (they are run elsewhere).
const NOT_RUN: &[(&str, &str)] = &[
    ("cargo test", "this is the test command itself (CI runs it)"),
    (
        "cargo bench",
        "benchmarks: run by hand, figures in the README",
    ),
    (
        "cargo run -p puppetry-ik --example convergence",
        "regenerates docs/ik-convergence.png from a long benchmark sweep",
    ),
    ("apt-get", "system packages: .ci/run installs them"),
    (".ci/run", "the CI entry point"),
];

#[derive(Debug)]
struct DocCommand {
    source: String,
    line: String,
}

/// Fenced shell blocks of a Markdown file: one command per line (`\` continues, `$ `
/// prompts and trailing `# comments` are dropped).
fn fenced_commands(path: &Path) -> Vec<DocCommand> {
    let text = std::fs::read_to_string(path).unwrap();
    let name = path
        .strip_prefix(REPO)
        .unwrap_or(path)
        .display()
        .to_string();
    let mut out = Vec::new();
    let mut in_block = false;
    let mut shell = false;
    let mut pending = String::new();
    for (n, raw) in text.lines().enumerate() {
        let t = raw.trim();
        if let Some(lang) = t.strip_prefix("```") {
            if in_block {
                in_block = false;
            } else {
                in_block = true;
                shell = matches!(lang.trim(), "" | "sh" | "bash" | "console" | "shell");
            }
            continue;
        }
        if !in_block || !shell {
            continue;
        }
        let t = t.strip_prefix("$ ").unwrap_or(t);
        let t = strip_comment(t);
        if let Some(cont) = t.strip_suffix('\\') {
            pending.push_str(cont);
            pending.push(' ');
            continue;
        }
        pending.push_str(t);
        let line = std::mem::take(&mut pending).trim().to_owned();
        if is_command(&line) {
            out.push(DocCommand {
                source: format!("{name}:{}", n + 1),
                line,
            });
        }
    }
    out
}

fn is_command(line: &str) -> bool {
    ["puppetry ", "cargo ", "xvfb-run "]
        .iter()
        .any(|p| line.starts_with(p))
}

/// Drops a trailing `  # comment` outside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    let bytes = line.as_bytes();
    for (i, &c) in bytes.iter().enumerate() {
        match (quote, c) {
            (None, b'\'' | b'"') => quote = Some(c),
            (Some(q), _) if q == c => quote = None,
            (None, b'#') if i > 0 && bytes[i - 1] == b' ' => return line[..i].trim_end(),
            _ => {}
        }
    }
    line
}

/// The `Example:` / `Examples:` lines of every subcommand's `--help`.
fn help_examples() -> Vec<DocCommand> {
    let run = |args: &[&str]| {
        let out = Command::new(BIN).args(args).output().unwrap();
        assert!(out.status.success(), "puppetry {args:?} failed");
        String::from_utf8(out.stdout).unwrap()
    };
    let top = run(&["--help"]);
    let subcommands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect();
    assert!(subcommands.len() >= 8, "{subcommands:?}");
    let mut out = Vec::new();
    for sub in subcommands {
        let help = run(&[&sub, "--help"]);
        let mut examples = false;
        let mut count = 0;
        for l in help.lines() {
            if l.starts_with("Example") {
                examples = true;
                continue;
            }
            if examples {
                let t = strip_comment(l.trim());
                if t.starts_with("puppetry ") {
                    out.push(DocCommand {
                        source: format!("puppetry {sub} --help"),
                        line: t.to_owned(),
                    });
                    count += 1;
                }
            }
        }
        assert!(count > 0, "`puppetry {sub} --help` has no example");
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

/// The scratch checkout the commands run in.
fn scratch() -> PathBuf {
    let root = Path::new(REPO).join("target/doc-commands/root");
    let _ = std::fs::remove_dir_all(&root);
    let main = root.join("main");
    copy_dir(&Path::new(REPO).join("assets"), &main.join("assets"));
    for dir in [
        "tests/render",
        "tests/fixtures",
        "tests/pose",
        "tests/reference",
    ] {
        copy_dir(&Path::new(REPO).join(dir), &main.join(dir));
    }
    std::fs::create_dir_all(main.join("docs")).unwrap();
    let shared = Path::new(REPO).join("../shared").canonicalize().unwrap();
    std::os::unix::fs::symlink(shared, root.join("shared")).unwrap();
    main
}

/// The program and arguments a documented line runs.
fn argv(line: &str) -> Vec<String> {
    let words = shlex::split(line).unwrap_or_else(|| panic!("cannot split `{line}`"));
    let mut words: Vec<String> = words.into_iter().collect();
    if words.len() >= 4 && words[0] == "cargo" && words[1] == "run" {
        let dashes = words
            .iter()
            .position(|w| w == "--")
            .unwrap_or_else(|| panic!("`{line}`: cargo run without --"));
        let mut v = vec![BIN.to_owned()];
        v.extend(words.drain(dashes + 1..));
        return v;
    }
    let mut v: Vec<String> = Vec::new();
    let mut rest = words.as_slice();
    if rest.first().map(String::as_str) == Some("xvfb-run") {
        v.extend(["xvfb-run".to_owned(), "-a".to_owned()]);
        rest = &rest[1..];
        while rest.first().is_some_and(|w| w.starts_with('-')) {
            rest = &rest[1..];
        }
    }
    assert_eq!(
        rest.first().map(String::as_str),
        Some("puppetry"),
        "`{line}`"
    );
    if v.is_empty() && rest.get(1).map(String::as_str) == Some("view") {
        v.extend(["xvfb-run".to_owned(), "-a".to_owned()]);
    }
    v.push(BIN.to_owned());
    v.extend(rest[1..].iter().cloned());
    v
}

fn interactive(argv: &[String]) -> bool {
    argv.iter().any(|a| a == "view")
        && !argv
            .iter()
            .any(|a| a == "--screenshot" || a == "--window-screenshot" || a == "--replay")
}

#[test]
fn every_documented_command_runs() {
    let mut commands = Vec::new();
    commands.extend(fenced_commands(&Path::new(REPO).join("README.md")));
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(REPO).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    for d in docs {
        commands.extend(fenced_commands(&d));
    }
    commands.extend(help_examples());
    assert!(
        commands.len() > 30,
        "only {} commands found",
        commands.len()
    );

    let dir = scratch();
    let mut ran = 0;
    let mut failures = Vec::new();
    for c in &commands {
        if let Some((_, why)) = NOT_RUN.iter().find(|(p, _)| c.line.starts_with(p)) {
            eprintln!("not run here ({why}): {}", c.line);
            continue;
        }
        let argv = argv(&c.line);
        let started = Instant::now();
        // Its own process group, so stopping an interactive viewer stops `xvfb-run`'s
        // children too (an orphaned viewer would hold stderr open for ever).
        let mut child = Command::new(&argv[0])
            .process_group(0)
            .args(&argv[1..])
            .current_dir(&dir)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{}: cannot start `{}`: {e}", c.source, c.line));
        let limit = if interactive(&argv) {
            Duration::from_secs(8)
        } else {
            Duration::from_secs(600)
        };
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if started.elapsed() > limit {
                break None;
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        let ok = match status {
            Some(s) => s.success(),
            // Still running: right for an interactive viewer, a hang for anything else.
            None => {
                let _ = Command::new("kill")
                    .args(["-KILL", "--", &format!("-{}", child.id())])
                    .status();
                let _ = child.kill();
                interactive(&argv)
            }
        };
        let _ = child.wait();
        let mut err = String::new();
        if let Some(mut e) = child.stderr.take() {
            use std::io::Read;
            let _ = e.read_to_string(&mut err);
        }
        eprintln!(
            "{} {:.1} s  {}",
            if ok { "ok  " } else { "FAIL" },
            started.elapsed().as_secs_f64(),
            c.line
        );
        if ok {
            ran += 1;
        } else {
            failures.push(format!("{}: `{}`\n{err}", c.source, c.line));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(ran > 25, "only {ran} commands ran");
}
