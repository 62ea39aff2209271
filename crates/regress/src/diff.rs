//! `puppetry diff A.png B.png`: the suite comparison on two files.

use std::path::{Path, PathBuf};

use crate::compare::{CompareError, Comparison, Thresholds, compare};
use crate::pngio::{PngError, read_png, write_png};

/// The result of [`diff`].
#[derive(Clone, Debug)]
pub struct DiffOutcome {
    /// The comparison of B (actual) against A (expected).
    pub comparison: Comparison,
    /// Where the heat map was written, if asked.
    pub heat_map: Option<PathBuf>,
}

impl DiffOutcome {
    /// 0 within thresholds, 1 not.
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        if self.comparison.passed { 0 } else { 1 }
    }

    /// The text `puppetry diff` prints: statistics, then `PASS` or `FAIL` with the reasons.
    #[must_use]
    pub fn report(&self) -> String {
        let mut s = self.comparison.summary();
        if self.comparison.passed {
            s.push_str("\nPASS");
        } else {
            s.push_str("\nFAIL: ");
            s.push_str(&self.comparison.failure_reasons().join("; "));
        }
        if let Some(p) = &self.heat_map {
            s.push_str(&format!("\nheat map: {}", p.display()));
        }
        s
    }
}

/// Why [`diff`] could not compare (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum DiffError {
    /// An input could not be read or decoded.
    #[error(transparent)]
    Read(PngError),
    /// Different sizes or bad thresholds.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// The heat map could not be written.
    #[error(transparent)]
    Write(PngError),
}

impl DiffError {
    /// The process exit code: 2.
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        2
    }
}

/// Compares `b` (actual) against `a` (expected/reference) exactly as `puppetry test` does;
/// with `out`, writes the FLIP heat map (magma) there.
pub fn diff(
    a: &Path,
    b: &Path,
    out: Option<&Path>,
    thresholds: Thresholds,
) -> Result<DiffOutcome, DiffError> {
    let (expected, _) = read_png(a).map_err(DiffError::Read)?;
    let (actual, _) = read_png(b).map_err(DiffError::Read)?;
    let comparison = compare(&actual, &expected, thresholds)?;
    if let Some(out) = out {
        write_png(out, &comparison.heat_map(), &[]).map_err(DiffError::Write)?;
    }
    Ok(DiffOutcome {
        comparison,
        heat_map: out.map(Path::to_owned),
    })
}
