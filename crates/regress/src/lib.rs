//! Headless render regression testing for puppetry: suites of cases (model, clip times, render
//! options), golden images, FLIP comparison, artefacts and HTML/JUnit/JSON reports.
//!
//! ```text
//!  suite.toml ─▶ Suite::load ─▶ run_suite(&Suite, &dyn CaseRenderer, &RunOptions)
//!                                  │  per shot (case × time), in parallel:
//!                                  │  CaseRenderer::render ─▶ Rendered { RGBA8, adapter, driver }
//!                                  │  golden PNG ─▶ compare() ─▶ Comparison ─▶ Status
//!                                  ▼
//!                     SuiteResult ─▶ exit_code(), summary.json, junit.xml, report.html
//! ```
//!
//! This crate does not render: the caller implements [`CaseRenderer`] (the `puppetry` binary
//! does, on `puppetry-render`), which keeps the comparison and reports testable without a GPU.
//!
//! ```no_run
//! use puppetry_regress::{Case, CaseRenderer, RenderError, Rendered, RunOptions, Suite, run_suite};
//!
//! // Options are the caller's type; a plain TOML table takes any keys.
//! struct Flat;
//! impl CaseRenderer<toml::Table> for Flat {
//!     fn render(&self, case: &Case<toml::Table>, _time: f32) -> Result<Rendered, RenderError> {
//!         let side = case.options.get("side").and_then(|v| v.as_integer()).unwrap_or(64) as u32;
//!         let rgba = vec![128; (side * side * 4) as usize];
//!         Rendered::from_raw(side, side, rgba, "llvmpipe", "Mesa")
//!     }
//! }
//!
//! let suite = match Suite::<toml::Table>::load("tests/render/suite.toml".as_ref()) {
//!     Ok(s) => s,
//!     Err(e) => {
//!         eprintln!("error: {e}");
//!         std::process::exit(e.exit_code());
//!     }
//! };
//! let result = run_suite(&suite, &Flat, &RunOptions::default()).unwrap_or_else(|e| {
//!     eprintln!("error: {e}");
//!     std::process::exit(e.exit_code())
//! });
//! eprintln!("{}", result.summary_line());
//! std::process::exit(result.exit_code());
//! ```

#![warn(missing_docs)]

pub mod compare;
pub mod diff;
pub mod pngio;
pub mod pose;
pub mod report;
pub mod runner;
pub mod suite;

pub use compare::{
    CompareError, Comparison, FlipStats, OFF_TOLERANCE, Thresholds, compare, foreground_mask,
    side_by_side,
};
pub use diff::{DiffError, DiffOutcome, diff};
pub use pngio::{
    ADAPTER_KEY, DRIVER_KEY, PngError, PngMetadata, ReadPngError, WritePngError, read_png,
    write_png,
};
pub use pose::{
    DEFAULT_POSE_TOLERANCE, MAX_POSE_GOLDEN, PoseComparison, PoseDocument, PoseError,
    PoseReadError, compare_poses, read_pose_golden,
};
pub use runner::{
    Artefacts, CaseRenderer, ProgressMode, RenderError, Rendered, RunError, RunOptions, Shard,
    ShotResult, Status, SuiteResult, Update, run_suite, select_shots,
};
pub use suite::{
    Case, CaseOptions, CaseTable, MAX_CASES, MAX_TIMES, OptionsError, Suite, SuiteError,
    format_time,
};
