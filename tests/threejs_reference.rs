//! `puppetry pose --json` against three.js: every fixture in `tests/reference/threejs/` was
//! written by `tools/threejs-reference/reference.mjs` (three.js GLTFLoader + AnimationMixer,
//! see that folder's README). For each one we run the real binary with the fixture's model,
//! clip index and time, and require
//!
//! - the same scene nodes and the same (node, mesh, primitive) entries, with the same vertex
//!   counts;
//! - every node's world matrix to agree within 1e-4: the 3×3 part per element, relative to the
//!   length of the column when that is over 1 (scaled nodes); the translation column within
//!   1e-4 · max(1, bbox diagonal, |translation|);
//! - every kept vertex (all of them, or the fixture's `indices`) within
//!   |Δ| ≤ 1e-4 · max(1, bbox diagonal), the diagonal of the posed model in world space.
//!
//! The worst difference of each fixture is printed (`cargo test --test threejs_reference --
//! --nocapture`); all failures are listed together at the end.

use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

const TOLERANCE: f64 = 1e-4;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/threejs")
}

fn models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models")
}

/// Outcome of one fixture: a summary line, and failure messages (empty when it passed).
struct Outcome {
    name: String,
    summary: String,
    failures: Vec<String>,
}

fn numbers(v: &Value, what: &str) -> Result<Vec<f64>, String> {
    let arr = v
        .as_array()
        .ok_or_else(|| format!("{what}: not an array: {v}"))?;
    arr.iter()
        .map(|x| {
            x.as_f64()
                .ok_or_else(|| format!("{what}: not a number: {x}"))
        })
        .collect()
}

fn int(v: &Value, what: &str) -> Result<u64, String> {
    v.as_u64()
        .ok_or_else(|| format!("{what}: not an index: {v}"))
}

/// puppetry's arguments for a fixture.
fn arguments(fixture: &Value) -> Result<Vec<String>, String> {
    let model = fixture["model"]
        .as_str()
        .ok_or("fixture without \"model\"")?;
    let path = models_dir().join(model);
    let mut args = vec![
        "pose".to_string(),
        path.to_str().ok_or("model path is not UTF-8")?.to_string(),
        "--json".to_string(),
    ];
    if !fixture["clip"].is_null() {
        let index = int(&fixture["clip"]["index"], "fixture clip.index")?;
        let time = fixture["time"]
            .as_f64()
            .ok_or("fixture with a clip but no time")?;
        args.extend([
            "--clip".into(),
            index.to_string(),
            "--time".into(),
            time.to_string(),
        ]);
    }
    Ok(args)
}

/// Largest normalised error seen so far, and where.
#[derive(Default)]
struct Worst {
    ratio: f64,
    abs: f64,
    at: String,
}

impl Worst {
    fn see(&mut self, abs: f64, scale: f64, at: impl FnOnce() -> String) {
        let ratio = abs / (TOLERANCE * scale);
        if ratio > self.ratio || self.at.is_empty() {
            self.ratio = ratio;
            self.abs = abs;
            self.at = at();
        }
    }
}

fn compare(name: &str, fixture: &Value, got: &Value) -> Result<Outcome, String> {
    let mut failures = Vec::new();
    let diag = fixture["bbox_diagonal"]
        .as_f64()
        .ok_or("fixture without bbox_diagonal")?;
    let size = diag.max(1.0);

    // clip
    if !fixture["clip"].is_null() {
        let want = int(&fixture["clip"]["index"], "fixture clip.index")?;
        match got["clip"]["index"].as_u64() {
            Some(i) if i == want => {}
            _ => failures.push(format!("clip: want index {want}, got {}", got["clip"])),
        }
        if let Some(want_name) = fixture["clip"]["name"].as_str()
            && got["clip"]["name"].as_str() != Some(want_name)
        {
            failures.push(format!(
                "clip: want name {want_name:?}, got {}",
                got["clip"]["name"]
            ));
        }
    } else if !got["clip"].is_null() {
        failures.push(format!("clip: want null (rest pose), got {}", got["clip"]));
    }

    // nodes
    let want_nodes = fixture["nodes"].as_array().ok_or("fixture without nodes")?;
    let got_nodes = got["nodes"]
        .as_array()
        .ok_or("puppetry output without \"nodes\" array")?;
    let mut by_index = std::collections::BTreeMap::new();
    for n in got_nodes {
        let i = int(&n["node"], "puppetry nodes[].node")?;
        if by_index.insert(i, n).is_some() {
            failures.push(format!("node {i} appears twice in puppetry's output"));
        }
    }
    if got_nodes.len() != want_nodes.len() {
        let want_set: std::collections::BTreeSet<u64> = want_nodes
            .iter()
            .filter_map(|n| n["node"].as_u64())
            .collect();
        let extra: Vec<u64> = by_index
            .keys()
            .filter(|i| !want_set.contains(i))
            .copied()
            .collect();
        failures.push(format!(
            "nodes: want {} scene nodes, got {} (extra: {extra:?})",
            want_nodes.len(),
            got_nodes.len()
        ));
    }
    let mut worst_node = Worst::default();
    let mut bad_nodes = 0usize;
    let mut first_bad_node = None;
    for w in want_nodes {
        let i = int(&w["node"], "fixture nodes[].node")?;
        let label = format!("node {i} {:?}", w["name"].as_str().unwrap_or(""));
        let Some(g) = by_index.get(&i) else {
            failures.push(format!("{label}: missing from puppetry's output"));
            continue;
        };
        let wm = numbers(&w["world"], "fixture world")?;
        let gm = match numbers(&g["world"], "puppetry world") {
            Ok(m) if m.len() == 16 => m,
            Ok(m) => {
                failures.push(format!("{label}: world has {} numbers", m.len()));
                continue;
            }
            Err(e) => {
                failures.push(format!("{label}: {e}"));
                continue;
            }
        };
        let mut node_bad = false;
        for col in 0..4 {
            let c = &wm[4 * col..4 * col + 3];
            let len = c.iter().map(|x| x * x).sum::<f64>().sqrt();
            let scale = if col < 3 { len.max(1.0) } else { len.max(size) };
            for row in 0..4 {
                let e = 4 * col + row;
                let d = (gm[e] - wm[e]).abs();
                worst_node.see(d, scale, || {
                    format!(
                        "{label} world[{e}] (col {col}, row {row}): puppetry {} three {}",
                        gm[e], wm[e]
                    )
                });
                if d.is_nan() || d > TOLERANCE * scale {
                    node_bad = true;
                }
            }
        }
        if node_bad {
            bad_nodes += 1;
            if first_bad_node.is_none() {
                first_bad_node = Some(format!(
                    "{label}\n        three    {wm:?}\n        puppetry {gm:?}"
                ));
            }
        }
    }
    if bad_nodes > 0 {
        failures.push(format!(
            "{bad_nodes} of {} world matrices differ; worst: {} (Δ {:.3e}, {:.1}× tolerance); first: {}",
            want_nodes.len(),
            worst_node.at,
            worst_node.abs,
            worst_node.ratio,
            first_bad_node.unwrap_or_default()
        ));
    }

    // primitives
    let want_prims = fixture["primitives"]
        .as_array()
        .ok_or("fixture without primitives")?;
    let got_prims = got["primitives"]
        .as_array()
        .ok_or("puppetry output without \"primitives\" array")?;
    let mut prim_map = std::collections::BTreeMap::new();
    for p in got_prims {
        let key = (
            int(&p["node"], "puppetry primitives[].node")?,
            int(&p["mesh"], "puppetry primitives[].mesh")?,
            int(&p["primitive"], "puppetry primitives[].primitive")?,
        );
        if prim_map.insert(key, p).is_some() {
            failures.push(format!(
                "primitive {key:?} (node, mesh, primitive) appears twice"
            ));
        }
    }
    if got_prims.len() != want_prims.len() {
        failures.push(format!(
            "primitives: want {} (node, mesh, primitive) entries, got {}",
            want_prims.len(),
            got_prims.len()
        ));
    }
    let mut worst_pos = Worst::default();
    let mut bad_vertices = 0usize;
    let mut kept_vertices = 0usize;
    for w in want_prims {
        let key = (
            int(&w["node"], "fixture node")?,
            int(&w["mesh"], "fixture mesh")?,
            int(&w["primitive"], "fixture primitive")?,
        );
        let node_name = by_index
            .get(&key.0)
            .and_then(|n| n["name"].as_str())
            .unwrap_or("")
            .to_string();
        let label = format!(
            "node {} {node_name:?} mesh {} primitive {}",
            key.0, key.1, key.2
        );
        let Some(g) = prim_map.get(&key) else {
            failures.push(format!("{label}: missing from puppetry's output"));
            continue;
        };
        let count = int(&w["count"], "fixture count")? as usize;
        let Some(gpos) = g["positions"].as_array() else {
            failures.push(format!("{label}: no positions array"));
            continue;
        };
        if gpos.len() != count {
            failures.push(format!(
                "{label}: want {count} positions, got {}",
                gpos.len()
            ));
            continue;
        }
        let wpos = w["positions"].as_array().ok_or("fixture positions")?;
        let indices: Vec<usize> = match w.get("indices") {
            Some(ix) => numbers(ix, "fixture indices")?
                .into_iter()
                .map(|x| x as usize)
                .collect(),
            None => (0..count).collect(),
        };
        if indices.len() != wpos.len() {
            return Err(format!(
                "{label}: fixture has {} indices but {} positions",
                indices.len(),
                wpos.len()
            ));
        }
        for (wp, &vi) in wpos.iter().zip(&indices) {
            kept_vertices += 1;
            let want = numbers(wp, "fixture position")?;
            let have = match numbers(&gpos[vi], "puppetry position") {
                Ok(p) if p.len() == 3 => p,
                _ => {
                    bad_vertices += 1;
                    worst_pos.see(f64::INFINITY, size, || {
                        format!("{label} vertex {vi}: {}", gpos[vi])
                    });
                    continue;
                }
            };
            let d = ((have[0] - want[0]).powi(2)
                + (have[1] - want[1]).powi(2)
                + (have[2] - want[2]).powi(2))
            .sqrt();
            worst_pos.see(d, size, || {
                format!("{label} vertex {vi}: puppetry {have:?} three {want:?}")
            });
            if d.is_nan() || d > TOLERANCE * size {
                bad_vertices += 1;
            }
        }
    }
    if bad_vertices > 0 {
        failures.push(format!(
            "{bad_vertices} of {kept_vertices} checked vertices off by more than {:.1e}; worst: {} (|Δ| {:.3e}, {:.1}× tolerance)",
            TOLERANCE * size,
            worst_pos.at,
            worst_pos.abs,
            worst_pos.ratio
        ));
    }

    let summary = format!(
        "{name:<58} matrix Δ {:.2e} ({:>6.3}× tol)   vertex |Δ| {:.2e} ({:>6.3}× tol, {kept_vertices} checked, diag {diag:.3})",
        worst_node.abs, worst_node.ratio, worst_pos.abs, worst_pos.ratio
    );
    Ok(Outcome {
        name: name.to_string(),
        summary,
        failures,
    })
}

fn run_fixture(path: &Path) -> Outcome {
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("?")
        .to_string();
    let fail = |msg: String| Outcome {
        name: name.clone(),
        summary: format!("{name:<58} FAILED"),
        failures: vec![msg],
    };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => return fail(format!("cannot read {}: {e}", path.display())),
    };
    let fixture: Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return fail(format!("fixture {} is not JSON: {e}", path.display())),
    };
    let args = match arguments(&fixture) {
        Ok(a) => a,
        Err(e) => return fail(e),
    };
    let out = match Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(&args)
        .output()
    {
        Ok(o) => o,
        Err(e) => return fail(format!("cannot run puppetry: {e}")),
    };
    let cmdline = format!("puppetry {}", args.join(" "));
    if !out.status.success() {
        return fail(format!(
            "`{cmdline}` exited with {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let got: Value = match serde_json::from_slice(&out.stdout) {
        Ok(v) => v,
        Err(e) => return fail(format!("`{cmdline}`: stdout is not JSON: {e}")),
    };
    match compare(&name, &fixture, &got) {
        Ok(mut o) => {
            if !o.failures.is_empty() {
                o.failures.insert(0, format!("`{cmdline}`"));
            }
            o
        }
        Err(e) => fail(format!("`{cmdline}`: {e}")),
    }
}

fn fixtures() -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(fixtures_dir())
        .expect("tests/reference/threejs exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    found.sort();
    found
}

#[test]
fn pose_agrees_with_threejs() {
    let files = fixtures();
    // tools/threejs-reference/reference.mjs writes 52; fewer means fixtures went missing.
    assert!(
        files.len() >= 52,
        "expected at least 52 three.js fixtures, found {}",
        files.len()
    );

    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(8);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(path) = files.get(i) else { break };
                    let outcome = run_fixture(path);
                    results.lock().expect("no worker panicked").push(outcome);
                }
            });
        }
    });
    let mut results = results.into_inner().expect("no worker panicked");
    results.sort_by(|a, b| a.name.cmp(&b.name));

    let mut report = String::new();
    let mut failed = 0;
    for r in &results {
        println!("{}", r.summary);
        if !r.failures.is_empty() {
            failed += 1;
            let _ = writeln!(report, "\n{}:", r.name);
            for f in &r.failures {
                let _ = writeln!(report, "    {f}");
            }
        }
    }
    assert!(
        failed == 0,
        "{failed} of {} fixtures disagree with three.js:\n{report}",
        results.len()
    );
}

/// The comparison itself: a fixture matches itself, and a vertex or matrix element moved by
/// twice the tolerance is reported, with its node.
#[test]
fn comparison_catches_differences_over_the_tolerance() {
    let path = fixtures_dir().join("SimpleSkin__0_clip0__t1.json");
    let text = std::fs::read_to_string(&path).expect("SimpleSkin fixture");
    let fixture: Value = serde_json::from_str(&text).expect("fixture is JSON");
    // The fixture is not subsampled, so it is a valid `pose --json` output as it stands.
    let same = compare("self", &fixture, &fixture).expect("well-formed");
    assert!(same.failures.is_empty(), "{:?}", same.failures);

    let size = fixture["bbox_diagonal"]
        .as_f64()
        .expect("diagonal")
        .max(1.0);
    let nudge = |v: &mut Value, by: f64| {
        let x = v.as_f64().expect("number");
        *v = serde_json::json!(x + by);
    };

    let mut moved = fixture.clone();
    nudge(
        &mut moved["primitives"][0]["positions"][5][1],
        0.5 * TOLERANCE * size,
    );
    let small = compare("small", &fixture, &moved).expect("well-formed");
    assert!(small.failures.is_empty(), "{:?}", small.failures);
    nudge(
        &mut moved["primitives"][0]["positions"][5][1],
        1.5 * TOLERANCE * size,
    );
    let big = compare("big", &fixture, &moved).expect("well-formed");
    assert_eq!(big.failures.len(), 1, "{:?}", big.failures);
    assert!(
        big.failures[0].contains("1 of 10 checked vertices")
            && big.failures[0].contains("vertex 5")
    );

    let mut turned = fixture.clone();
    nudge(&mut turned["nodes"][2]["world"][1], 2.0 * TOLERANCE);
    let bad = compare("turned", &fixture, &turned).expect("well-formed");
    assert_eq!(bad.failures.len(), 1, "{:?}", bad.failures);
    assert!(
        bad.failures[0].contains("1 of 3 world matrices") && bad.failures[0].contains("world[1]")
    );

    let mut missing = fixture.clone();
    missing["nodes"].as_array_mut().expect("nodes").pop();
    let gone = compare("missing", &fixture, &missing).expect("well-formed");
    assert!(
        gone.failures
            .iter()
            .any(|f| f.contains("node 2") && f.contains("missing"))
    );
}
