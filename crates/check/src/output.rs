//! The three forms of a [`Report`]: text grouped by severity and code, JSON (schema
//! [`JSON_FORMAT_VERSION`], documented in `docs/check.md`) and SARIF 2.1.0.

use crate::finding::{Code, Finding, Severity};
use crate::{Report, display_path};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// `version` of the JSON report; raised when a field changes meaning or goes away (new
/// fields and new codes do not raise it).
pub const JSON_FORMAT_VERSION: u32 = 1;

const SEVERITIES: [Severity; 3] = [Severity::Error, Severity::Warning, Severity::Info];

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl Report {
    /// The one-line summary: `3 errors, 1 warning, 0 infos`.
    #[must_use]
    pub fn summary(&self) -> String {
        format!(
            "{}, {}, {}",
            plural(self.count(Severity::Error), "error", "errors"),
            plural(self.count(Severity::Warning), "warning", "warnings"),
            plural(self.count(Severity::Info), "info", "infos"),
        )
    }

    /// Text for people: a summary line, then one block per severity and code (errors
    /// first), one line per finding with its JSON pointer.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut out = format!("{}: {}\n", display_path(&self.file), self.summary());
        for severity in SEVERITIES {
            for &code in Code::ALL.iter().filter(|c| c.severity() == severity) {
                let found: Vec<&Finding> =
                    self.findings.iter().filter(|f| f.code == code).collect();
                if found.is_empty() {
                    continue;
                }
                let _ = writeln!(
                    out,
                    "\n{severity} {code} ({}): {}",
                    found.len(),
                    code.description()
                );
                for f in found {
                    let _ = writeln!(out, "  {}: {}", f.pointer, f.message);
                }
            }
        }
        out
    }

    /// The JSON report (see `docs/check.md`): every finding with every field, `null` where
    /// a field does not apply.
    #[must_use]
    pub fn to_json(&self) -> Value {
        let findings: Vec<Value> = self
            .findings
            .iter()
            .map(|f| {
                let s = &f.subject;
                json!({
                    "code": f.code.as_str(),
                    "severity": f.severity().as_str(),
                    "message": f.message,
                    "pointer": f.pointer,
                    "count": f.count,
                    "node": s.node,
                    "mesh": s.mesh,
                    "primitive": s.primitive,
                    "skin": s.skin,
                    "animation": s.animation,
                    "accessor": s.accessor,
                    "vertices": s.vertices,
                    "items": s.items,
                })
            })
            .collect();
        json!({
            "tool": "puppetry check",
            "version": JSON_FORMAT_VERSION,
            "file": display_path(&self.file),
            "summary": {
                "error": self.count(Severity::Error),
                "warning": self.count(Severity::Warning),
                "info": self.count(Severity::Info),
            },
            "findings": findings,
        })
    }

    /// SARIF 2.1.0: one run, every code as a rule (with its default level), one result per
    /// finding located in the model file, with the JSON pointer as a logical location and
    /// the subject's indices in `properties`.
    #[must_use]
    pub fn to_sarif(&self) -> Value {
        let uri = display_path(&self.file);
        let rules: Vec<Value> = Code::ALL
            .iter()
            .map(|c| {
                json!({
                    "id": c.as_str(),
                    "shortDescription": {"text": c.description()},
                    "defaultConfiguration": {"level": c.severity().sarif_level()},
                })
            })
            .collect();
        let json = self.to_json();
        let results: Vec<Value> = self
            .findings
            .iter()
            .zip(json["findings"].as_array().into_iter().flatten())
            .map(|(f, fj)| {
                let mut properties = fj.clone();
                if let Some(map) = properties.as_object_mut() {
                    for key in ["code", "severity", "message", "pointer"] {
                        map.remove(key);
                    }
                }
                json!({
                    "ruleId": f.code.as_str(),
                    "ruleIndex": Code::ALL.iter().position(|c| *c == f.code),
                    "level": f.severity().sarif_level(),
                    "message": {"text": f.message},
                    "locations": [{
                        "physicalLocation": {"artifactLocation": {"uri": uri, "index": 0}},
                        "logicalLocations": [{"fullyQualifiedName": f.pointer, "kind": "element"}],
                    }],
                    "properties": properties,
                })
            })
            .collect();
        json!({
            "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
            "version": "2.1.0",
            "runs": [{
                "tool": {"driver": {
                    "name": "puppetry check",
                    "version": env!("CARGO_PKG_VERSION"),
                    "rules": rules,
                }},
                "artifacts": [{"location": {"uri": uri}}],
                "results": results,
            }],
        })
    }
}
