//! `puppetry check`: a linter for rigs. It reads an imported [`Asset`] — imported with
//! [`puppetry_gltf::ImportOptions::keep_raw`], so the file's own weights, key times and
//! rotation keys are what it sees — and reports what makes a character deform or animate
//! badly, as [`Finding`]s with a stable [`Code`] and fixed [`Severity`].
//!
//! ```text
//!  Asset (keep_raw) ─▶ rules::skin  (influences per primitive drawn with a skin, inverse
//!  [JointKind] (rig) ─▶             bind matrices, joint scale, common roots)
//!                     rules::anim  (raw keys: unit rotations, increasing times; tracks on
//!                                   non-joints; morph weights; rig-file limits)
//!                   ─▶ Report (sorted: severity, code, subject) ─▶ text | JSON | SARIF 2.1.0
//! ```
//!
//! Every tolerance is a named constant below; `docs/check.md` documents each code and the
//! JSON schema. The rules never panic on file data: the asset is already validated by the
//! importer, and indices are read with `get`.
#![warn(missing_docs)]

mod finding;
mod output;
mod rules;

pub use finding::{Code, Finding, Severity, Subject};
pub use output::JSON_FORMAT_VERSION;

use puppetry_gltf::Asset;
use puppetry_rig::JointKind;
use std::path::{Path, PathBuf};

/// Largest `|Σ weights − 1|` of a vertex that counts as normalised (the glTF spec's
/// "sum to one", as the glTF Validator and `--shading weight-errors` read it).
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-3;
/// Largest `| |q| − 1 |` of a rotation key that counts as a unit quaternion.
pub const UNIT_QUATERNION_TOLERANCE: f32 = 1e-3;
/// Largest `max|s| / min|s| − 1` of a scale that counts as uniform.
pub const UNIFORM_SCALE_TOLERANCE: f32 = 1e-3;
/// Smallest `|det| / (|c0| |c1| |c2|)` (the volume of the matrix's axes, scale removed) of
/// an inverse bind matrix that counts as invertible.
pub const SINGULAR_TOLERANCE: f32 = 1e-6;
/// Largest difference between a rest-pose joint matrix (world × inverse bind) and the
/// identity that counts as agreeing: in its 3×3 part as is, in its translation relative to
/// the size of the skinned meshes.
pub const BIND_TOLERANCE: f32 = 1e-3;
/// Largest excess over a rig file's limit that a key may have: radians for angles, metres
/// for slides.
pub const LIMIT_TOLERANCE: f32 = 1e-3;
/// Most names (joints, targets) a message lists before "and N more".
pub const MAX_NAMES_LISTED: usize = 6;

/// The findings for one file.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The model file.
    pub file: PathBuf,
    /// Sorted by severity (errors first), code, then subject.
    pub findings: Vec<Finding>,
}

impl Report {
    /// How many findings have `severity`.
    #[must_use]
    pub fn count(&self, severity: Severity) -> usize {
        self.findings
            .iter()
            .filter(|f| f.severity() == severity)
            .count()
    }

    /// The distinct codes found, in [`Code`] order.
    #[must_use]
    pub fn codes(&self) -> Vec<Code> {
        let mut codes: Vec<Code> = self.findings.iter().map(|f| f.code).collect();
        codes.sort_unstable();
        codes.dedup();
        codes
    }
}

/// Runs every rule on `asset`. `constraints` is the rig file's joint kind per skeleton
/// joint (`RigFile::resolve`), when one was given; without it `rig-limit-violated` is not
/// checked. Rules that need the file's raw values (rotation keys, key times, accessors)
/// use [`Asset::raw`] and are skipped without it.
#[must_use]
pub fn check(asset: &Asset, constraints: Option<&[JointKind]>) -> Report {
    let mut ctx = rules::Ctx::new(asset);
    rules::skin::run(&mut ctx);
    rules::anim::run(&mut ctx, constraints);
    for w in asset.warnings.iter().filter(|w| !covered_by_a_rule(w.code)) {
        ctx.push(
            Code::ImportWarning,
            w.pointer.clone(),
            Subject::default(),
            1,
            format!("[{}] {}", w.code, w.message),
        );
    }
    let mut findings = ctx.findings;
    findings.sort_by(|a, b| {
        (a.severity(), a.code, &a.subject, &a.pointer).cmp(&(
            b.severity(),
            b.code,
            &b.subject,
            &b.pointer,
        ))
    });
    Report {
        file: asset.source.clone(),
        findings,
    }
}

/// Importer warnings that a rule of its own reports in more detail (so they are not found
/// twice).
fn covered_by_a_rule(code: puppetry_gltf::WarningCode) -> bool {
    use puppetry_gltf::WarningCode as W;
    matches!(code, W::NegativeWeight | W::SkinSkeletonNotCommonRoot)
}

/// `path` as written in reports: forward slashes, as given (not made absolute).
pub(crate) fn display_path(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}
