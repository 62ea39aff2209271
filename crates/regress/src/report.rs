//! Run reports: `summary.json` (machine-readable), `junit.xml` (for CI test tabs) and
//! `report.html` (a self-contained page for people: images inlined as data URIs, worst first).

use std::fmt::Write as _;

use base64::Engine as _;

use crate::compare::{OFF_TOLERANCE, percent_label};
use crate::runner::{RunError, ShotResult, Status, SuiteResult};

/// Writes `summary.json`, `junit.xml` and `report.html` into `result.out_dir`.
pub fn write_reports(result: &SuiteResult) -> Result<(), RunError> {
    for (name, text) in [
        ("summary.json", summary_json(result)),
        ("junit.xml", junit_xml(result)),
        ("report.html", html_report(result)),
    ] {
        let path = result.out_dir.join(name);
        std::fs::write(&path, text).map_err(|e| RunError::Write {
            path: path.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(())
}

/// The run as pretty-printed JSON: counts, exit code and every shot (worst first) with its
/// statistics, golden and current adapter/driver, and artefact paths.
#[must_use]
pub fn summary_json(result: &SuiteResult) -> String {
    let value = serde_json::json!({
        "suite": result.suite,
        "suite_path": result.suite_path,
        "exit_code": result.exit_code(),
        "total": result.shots.len(),
        "passed": result.count(Status::Passed),
        "failed": result.count(Status::Failed),
        "missing": result.count(Status::Missing),
        "updated": result.count(Status::Updated),
        "render_failed": result.count(Status::RenderFailed),
        "input_errors": result.count(Status::InputError),
        "seconds": result.seconds,
        "shots": result.shots,
    });
    // Serialising plain data (non-finite floats become null) cannot fail.
    serde_json::to_string_pretty(&value).unwrap_or_default()
}

/// Escapes text for XML 1.0 content and attribute values; drops characters XML 1.0 forbids.
#[must_use]
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => out.push(c),
        }
    }
    out
}

fn stats_text(s: &ShotResult) -> String {
    let mut t = String::new();
    if let Some(c) = &s.comparison {
        t.push_str(&c.summary());
        t.push('\n');
    }
    if let Some(p) = &s.pose {
        let _ = writeln!(
            t,
            "pose: max error {:.3e} m, tolerance {:.3e} m ({:e} x size {:.4} m), {} node(s) and {} vertex(es) off",
            p.max_error, p.tolerance, p.relative_tolerance, p.size, p.nodes_off, p.vertices_off
        );
        for (off, line) in p.worst_lines() {
            let _ = writeln!(t, "  {} {line}", if off { "OFF" } else { "ok " });
        }
    }
    let _ = writeln!(
        t,
        "adapter: {} / driver: {}",
        s.adapter.as_deref().unwrap_or("-"),
        s.driver.as_deref().unwrap_or("-")
    );
    let _ = writeln!(
        t,
        "golden adapter: {} / driver: {}{}",
        s.golden_meta.adapter.as_deref().unwrap_or("-"),
        s.golden_meta.driver.as_deref().unwrap_or("-"),
        if s.adapter_mismatch {
            " (DIFFERENT from this run)"
        } else {
            ""
        }
    );
    t
}

/// The run as JUnit XML: one `<testsuite>` named after the suite, one `<testcase>` per shot
/// (`classname` = suite.case, `name` = `case@time`). Failed and missing shots carry
/// `<failure>`, render and input errors `<error>`; statistics go to `<system-out>`.
#[must_use]
pub fn junit_xml(result: &SuiteResult) -> String {
    let failures = result
        .shots
        .iter()
        .filter(|s| matches!(s.status, Status::Failed | Status::Missing))
        .count();
    let errors = result
        .shots
        .iter()
        .filter(|s| matches!(s.status, Status::RenderFailed | Status::InputError))
        .count();
    let suite = xml_escape(&result.suite);
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"puppetry\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{:.3}\">",
        result.shots.len(),
        result.seconds
    );
    let _ = writeln!(
        x,
        "  <testsuite name=\"{suite}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"0\" time=\"{:.3}\">",
        result.shots.len(),
        result.seconds
    );
    for s in &result.shots {
        let _ = writeln!(
            x,
            "    <testcase classname=\"{suite}.{}\" name=\"{}\" time=\"{:.3}\">",
            xml_escape(&s.case),
            xml_escape(&s.id),
            s.seconds
        );
        let tag = match s.status {
            Status::Failed | Status::Missing => Some("failure"),
            Status::RenderFailed | Status::InputError => Some("error"),
            Status::Passed | Status::Updated => None,
        };
        if let Some(tag) = tag {
            let _ = writeln!(
                x,
                "      <{tag} type=\"{}\" message=\"{}\">{}</{tag}>",
                s.status.label().to_ascii_lowercase(),
                xml_escape(&s.message),
                xml_escape(&stats_text(s))
            );
        }
        let mut out = stats_text(s);
        if s.status == Status::Updated {
            out = format!("{}\n{out}", s.message);
        }
        let _ = writeln!(x, "      <system-out>{}</system-out>", xml_escape(&out));
        x.push_str("    </testcase>\n");
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

fn html_escape(s: &str) -> String {
    xml_escape(s)
}

const STYLE: &str = "
body{font:14px/1.4 system-ui,sans-serif;margin:2em;color:#222}
h1{font-size:1.4em} table{border-collapse:collapse} td,th{padding:2px 8px;text-align:left}
.shot{border:1px solid #ccc;border-radius:6px;margin:1em 0;padding:0.5em 1em}
.status{font-weight:bold;padding:1px 6px;border-radius:4px;color:#fff}
.PASS{background:#2a7}.UPDATED{background:#27a}.FAIL,.MISSING{background:#c33}
.RENDER-FAILED,.INPUT-ERROR{background:#808}
.warn{color:#b60;font-weight:bold}
figure{display:inline-block;margin:0.5em 1em 0 0} figcaption{text-align:center;color:#555}
img{image-rendering:pixelated;border:1px solid #aaa;
background:repeating-conic-gradient(#ddd 0 25%,#fff 0 50%) 0 0/16px 16px}
";

/// The run as one self-contained HTML page: totals, then every shot worst first with its
/// status, message, statistics, the adapter/driver of this run and of the golden (a
/// difference is flagged), and its images inlined as `data:image/png;base64` URIs.
#[must_use]
pub fn html_report(result: &SuiteResult) -> String {
    let mut h = String::new();
    let title = format!("puppetry test: {}", html_escape(&result.suite));
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style></head><body>\n<h1>{title}</h1>\n"
    );
    let _ = writeln!(
        h,
        "<p>{} &mdash; suite file <code>{}</code>, exit code {}</p>",
        html_escape(&result.summary_line()),
        html_escape(&result.suite_path.display().to_string()),
        result.exit_code()
    );
    let mismatches = result.shots.iter().filter(|s| s.adapter_mismatch).count();
    if mismatches > 0 {
        let _ = writeln!(
            h,
            "<p class=\"warn\">{mismatches} golden(s) were rendered on a different adapter or driver than this run; differences may come from the driver, not the code.</p>"
        );
    }
    h.push_str("<table><tr><th>shot</th><th>status</th><th>fg mean</th><th>fg pct</th><th>whole mean</th><th>whole pct</th></tr>\n");
    for s in &result.shots {
        let stat = |f: &dyn Fn(&crate::Comparison) -> f32| {
            s.comparison
                .as_ref()
                .map_or_else(|| "-".to_owned(), |c| format!("{:.5}", f(c)))
        };
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{0}\">{0}</a></td><td><span class=\"status {1}\">{1}</span></td><td>{2}</td><td>{3}</td><td>{4}</td><td>{5}</td></tr>",
            html_escape(&s.id),
            s.status.label(),
            stat(&|c| c.foreground.mean),
            stat(&|c| c.foreground.percentile),
            stat(&|c| c.whole.mean),
            stat(&|c| c.whole.percentile),
        );
    }
    h.push_str("</table>\n");
    for s in &result.shots {
        shot_html(&mut h, s);
    }
    h.push_str("</body></html>\n");
    h
}

fn shot_html(h: &mut String, s: &ShotResult) {
    let id = html_escape(&s.id);
    let _ = writeln!(
        h,
        "<div class=\"shot\" id=\"{id}\"><h2><span class=\"status {0}\">{0}</span> {id}</h2>",
        s.status.label()
    );
    if !s.message.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", html_escape(&s.message));
    }
    if let Some(c) = &s.comparison {
        let pct = percent_label(c.thresholds.percentile);
        if c.identical {
            h.push_str("<p>byte-identical to the golden</p>\n");
        } else {
            let _ = writeln!(
                h,
                "<table><tr><th></th><th>mean</th><th>{pct}</th><th>max</th><th>pixels</th></tr>\
                 <tr><td>whole image</td><td>{:.5}</td><td>{:.5}</td><td>{:.5}</td><td>{}</td></tr>\
                 <tr><td>foreground</td><td>{:.5}</td><td>{:.5}</td><td>{:.5}</td><td>{}</td></tr>\
                 <tr><td>limits</td><td>{:.5}</td><td>{:.5}</td><td></td><td></td></tr></table>\
                 <p>{} pixels off by more than {OFF_TOLERANCE}/255 (largest channel difference {}/255)</p>",
                c.whole.mean,
                c.whole.percentile,
                c.whole.max,
                c.whole.pixels,
                c.foreground.mean,
                c.foreground.percentile,
                c.foreground.max,
                c.foreground.pixels,
                c.thresholds.mean,
                c.thresholds.p99,
                c.pixels_off,
                c.max_channel_diff,
            );
        }
    }
    if let Some(p) = &s.pose {
        pose_html(h, p);
    }
    let _ = writeln!(
        h,
        "<p>rendered by <b>{}</b> / {}; golden by <b>{}</b> / {}{}</p>",
        html_escape(s.adapter.as_deref().unwrap_or("-")),
        html_escape(s.driver.as_deref().unwrap_or("-")),
        html_escape(s.golden_meta.adapter.as_deref().unwrap_or("-")),
        html_escape(s.golden_meta.driver.as_deref().unwrap_or("-")),
        if s.adapter_mismatch {
            " <span class=\"warn\">&#9888; adapter/driver differs from the golden's</span>"
        } else {
            ""
        }
    );
    for img in &s.images {
        let b64 = base64::engine::general_purpose::STANDARD.encode(&img.png);
        // Show small renders at least 192 px wide, scaled by a whole factor (pixelated).
        let width = img.width.max(1) * 192u32.div_ceil(img.width.max(1));
        let _ = writeln!(
            h,
            "<figure><img alt=\"{id} {0}\" width=\"{width}\" src=\"data:image/png;base64,{b64}\"><figcaption>{0}</figcaption></figure>",
            img.label
        );
    }
    h.push_str("</div>\n");
}

/// The pose comparison: the tolerance, then the worst nodes and vertices with the expected
/// and actual values (rows over the tolerance marked).
fn pose_html(h: &mut String, p: &crate::PoseComparison) {
    let _ = writeln!(
        h,
        "<p>pose: max error {:.3e} m, tolerance {:.3e} m ({:e} &times; size {:.4} m); {} node(s) and {} vertex(es) off</p>",
        p.max_error, p.tolerance, p.relative_tolerance, p.size, p.nodes_off, p.vertices_off
    );
    for problem in &p.problems {
        let _ = writeln!(h, "<p class=\"warn\">{}</p>", html_escape(problem));
    }
    h.push_str("<table class=\"pose\"><tr><th></th><th>node / vertex</th><th>index</th><th>expected</th><th>got</th><th>error (m)</th></tr>\n");
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for e in p.worst_nodes.iter().chain(&p.worst_vertices) {
        let off = e.error > p.tolerance;
        let name = match e.element {
            Some(el) => format!("{} world[{el}]", e.name),
            None => e.name.clone(),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3e}</td></tr>",
            if off {
                "<span class=\"warn\">OFF</span>"
            } else {
                ""
            },
            html_escape(&name),
            e.index,
            fmt(&e.expected),
            fmt(&e.actual),
            e.error
        );
    }
    h.push_str("</table>\n");
}
