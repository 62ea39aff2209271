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

#![warn(missing_docs)]

pub mod compare;
pub mod diff;
pub mod pngio;
pub mod report;
pub mod runner;
pub mod suite;

pub use compare::{
    CompareError, Comparison, FlipStats, OFF_TOLERANCE, Thresholds, compare, foreground_mask,
    side_by_side,
};
pub use diff::{DiffError, DiffOutcome, diff};
pub use pngio::{
    ADAPTER_KEY, DRIVER_KEY, PngMetadata, ReadPngError, WritePngError, read_png, write_png,
};
pub use runner::{
    Artefacts, CaseRenderer, ProgressMode, RenderError, Rendered, RunError, RunOptions, Shard,
    ShotResult, Status, SuiteResult, Update, run_suite, select_shots,
};
pub use suite::{
    Background, CameraPreset, Case, ClipRef, IkTarget, OverlayItem, Overlays, RenderOptions, Size,
    Suite, SuiteError, format_time,
};
