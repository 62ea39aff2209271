//! Running a suite: select shots, render them in parallel, compare with goldens, update
//! goldens on request, write artefacts and reports.
//!
//! ```text
//! Suite ─▶ shots (case × time) ─▶ --filter ─▶ --shard ─▶ (--list stops here)
//!        ─▶ worker threads: render ─▶ read golden ─▶ compare ─▶ update? ─▶ artefacts
//!        ─▶ SuiteResult ─▶ summary.json, junit.xml, report.html
//! ```

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use globset::{Glob, GlobMatcher};
use image::RgbaImage;
use serde::Serialize;

use crate::compare::{Comparison, compare, side_by_side};
use crate::pngio::{ADAPTER_KEY, DRIVER_KEY, PngMetadata, encode_png, read_png, write_png};
use crate::pose::{PoseComparison, PoseDocument, compare_poses, read_pose_golden};
use crate::report;
use crate::suite::{Case, Suite};

/// One rendered image and what rendered it.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image: straight-alpha RGBA8, sRGB-encoded, rows top to bottom.
    pub image: RgbaImage,
    /// The adapter's name as wgpu reports it (e.g. `llvmpipe (LLVM 19.1.7, 256 bits)`).
    pub adapter: String,
    /// The driver's name and version as wgpu reports them (e.g. `Mesa 25.0.7`).
    pub driver: String,
}

impl Rendered {
    /// Wraps tightly packed RGBA8 rows (top to bottom) of `width` × `height` pixels.
    ///
    /// Fails with [`RenderError::Failed`] when `rgba8.len() != width * height * 4`.
    pub fn from_raw(
        width: u32,
        height: u32,
        rgba8: Vec<u8>,
        adapter: impl Into<String>,
        driver: impl Into<String>,
    ) -> Result<Self, RenderError> {
        let len = rgba8.len();
        let image = RgbaImage::from_raw(width, height, rgba8).ok_or_else(|| {
            RenderError::Failed(format!(
                "renderer returned {len} bytes for a {width}x{height} RGBA8 image"
            ))
        })?;
        Ok(Self {
            image,
            adapter: adapter.into(),
            driver: driver.into(),
        })
    }
}

/// Why a case could not be rendered.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RenderError {
    /// A file the case needs (model, rig, script) could not be read or is invalid: the run
    /// exits with code 2.
    #[error("cannot read input: {0}")]
    Input(String),
    /// Rendering failed (no adapter, device lost, a bad clip name …): the case fails (exit 1).
    #[error("render failed: {0}")]
    Failed(String),
}

impl From<String> for RenderError {
    fn from(s: String) -> Self {
        RenderError::Failed(s)
    }
}

/// Renders the cases of a suite; implemented by the caller on top of `puppetry-render`.
///
/// Called from several threads at once (up to [`RunOptions::jobs`]).
pub trait CaseRenderer<O>: Sync {
    /// Renders `case` at clip time `time` (seconds) with `case.options`.
    fn render(&self, case: &Case<O>, time: f32) -> Result<Rendered, RenderError>;

    /// The pose of `case` at `time` as a pose document's JSON bytes (see [`crate::pose`]),
    /// for cases with `pose = true`; written verbatim as the pose golden on `--update`.
    ///
    /// The default has no poses: such cases fail with a render error.
    fn pose(&self, case: &Case<O>, time: f32) -> Result<Vec<u8>, RenderError> {
        let _ = (case, time);
        Err(RenderError::Failed(
            "this renderer gives no pose documents (pose = true)".to_owned(),
        ))
    }
}

/// Run only shard `index` of `count` (1-based, written `"I/N"`).
///
/// The selected shots (after `--filter`) are sorted by their `case@time` id; shot number `k`
/// (0-based) of the sorted list belongs to shard `k % count + 1`. Shards are disjoint, cover
/// every shot, differ in size by at most one, and do not depend on the order of cases in the
/// file, the machine or the number of jobs — so N CI jobs given the same suite and filter
/// split it exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, 1..=count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = RunError;
    fn from_str(s: &str) -> Result<Self, RunError> {
        let bad = || RunError::BadShard(s.to_owned());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// Which goldens `--update` may write.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Update {
    /// Never write goldens.
    #[default]
    Off,
    /// Write the golden of every failing or missing shot (`--update`).
    Failing,
    /// Write goldens of failing or missing shots whose case name or id matches this glob
    /// (`--update=GLOB`).
    Matching(String),
}

/// How progress is shown on standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar when standard error is a terminal, plain lines otherwise.
    #[default]
    Auto,
    /// Plain lines, one per shot.
    Plain,
    /// Nothing.
    Quiet,
}

/// Options of one run (the flags of `puppetry test`).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Parallel renders; 0 means the number of cores.
    pub jobs: usize,
    /// Only shots whose case name or `case@time` id matches this glob.
    pub filter: Option<String>,
    /// Only this shard (applied after the filter).
    pub shard: Option<Shard>,
    /// Only select and list the shots ([`SuiteResult::listed`]); render nothing, write nothing.
    pub list: bool,
    /// Which goldens to write.
    pub update: Update,
    /// Folder for artefacts and reports.
    pub out_dir: PathBuf,
    /// Progress display.
    pub progress: ProgressMode,
    /// Let `update` write goldens into a `golden_dir` that is absolute or climbs out of the
    /// suite's folder (`puppetry test --allow-outside-golden-dir`); refused otherwise.
    pub allow_outside_golden_dir: bool,
}

impl Default for RunOptions {
    /// All cores, no filter or shard, no update, `target/puppetry-test`, automatic progress.
    fn default() -> Self {
        Self {
            jobs: 0,
            filter: None,
            shard: None,
            list: false,
            update: Update::Off,
            out_dir: PathBuf::from("target/puppetry-test"),
            progress: ProgressMode::Auto,
            allow_outside_golden_dir: false,
        }
    }
}

/// Why a run could not start or finish writing its reports (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// `--filter` or `--update` is not a valid glob.
    #[error("bad glob {pattern:?}: {source}")]
    BadGlob {
        /// The pattern.
        pattern: String,
        /// The parser's error.
        source: globset::Error,
    },
    /// `--update` would write goldens outside the suite's folder.
    #[error(
        "{}: golden_dir {} is outside the suite's folder; --update writes there only with --allow-outside-golden-dir",
        suite.display(),
        dir.display()
    )]
    GoldenDirOutside {
        /// The suite file.
        suite: PathBuf,
        /// The resolved golden folder.
        dir: PathBuf,
    },
    /// `--shard` is not `I/N` with 1 <= I <= N.
    #[error("bad shard {0:?}: expected I/N with 1 <= I <= N, e.g. 2/4")]
    BadShard(String),
    /// An artefact or report could not be written.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl RunError {
    /// The process exit code for this error: 2.
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        2
    }
}

/// The outcome of one shot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Within thresholds (or byte-identical).
    Passed,
    /// Over a threshold, a different size, or an unreadable golden.
    Failed,
    /// No golden yet.
    Missing,
    /// Was failing or missing; the golden was written from this run's render.
    Updated,
    /// The renderer failed.
    RenderFailed,
    /// An input (model, rig, script) could not be read: exit code 2.
    InputError,
}

impl Status {
    /// Whether this status makes the run fail.
    #[must_use]
    pub fn is_failure(self) -> bool {
        !matches!(self, Status::Passed | Status::Updated)
    }

    /// Upper-case label for logs and reports.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Status::Passed => "PASS",
            Status::Failed => "FAIL",
            Status::Missing => "MISSING",
            Status::Updated => "UPDATED",
            Status::RenderFailed => "RENDER-FAILED",
            Status::InputError => "INPUT-ERROR",
        }
    }

    /// Sort rank, worst first.
    fn rank(self) -> u8 {
        match self {
            Status::InputError => 0,
            Status::RenderFailed => 1,
            Status::Failed => 2,
            Status::Missing => 3,
            Status::Updated => 4,
            Status::Passed => 5,
        }
    }
}

/// Artefact files of a shot, relative to [`RunOptions::out_dir`].
#[derive(Clone, Debug, Default, Serialize)]
pub struct Artefacts {
    /// This run's render.
    pub actual: Option<PathBuf>,
    /// The golden's pixels.
    pub expected: Option<PathBuf>,
    /// FLIP heat map (magma).
    pub flip: Option<PathBuf>,
    /// Expected | actual | heat map.
    pub side_by_side: Option<PathBuf>,
    /// This run's pose document (`pose = true` shots that failed or are missing).
    pub pose: Option<PathBuf>,
}

/// An image kept for the HTML report, PNG-encoded.
#[derive(Clone, Debug)]
pub struct ReportImage {
    /// Caption (`expected`, `actual`, `flip`).
    pub label: &'static str,
    /// Width in pixels (small images are shown scaled up by a whole factor).
    pub width: u32,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// The result of one shot (one case at one time).
#[derive(Clone, Debug, Serialize)]
pub struct ShotResult {
    /// `case@time`.
    pub id: String,
    /// The case's name.
    pub case: String,
    /// Clip time in seconds.
    pub time: f32,
    /// What happened.
    pub status: Status,
    /// One line on why (failure reasons, the command that creates a missing golden, the
    /// update done, the render error); empty for a plain pass.
    pub message: String,
    /// The comparison with the golden, when both images were there.
    pub comparison: Option<Comparison>,
    /// The pose comparison, for `pose = true` cases whose pose golden was there.
    pub pose: Option<PoseComparison>,
    /// The pose golden's path, for `pose = true` cases.
    pub pose_golden: Option<PathBuf>,
    /// The golden's path.
    pub golden: PathBuf,
    /// Adapter and driver recorded in the golden.
    pub golden_meta: PngMetadata,
    /// Adapter that rendered this run's image.
    pub adapter: Option<String>,
    /// Driver that rendered this run's image.
    pub driver: Option<String>,
    /// The golden records an adapter or driver other than this run's.
    pub adapter_mismatch: bool,
    /// Artefacts written for this shot.
    pub artefacts: Artefacts,
    /// Seconds spent rendering and comparing (wall clock; informative only).
    pub seconds: f64,
    /// Images for the HTML report.
    #[serde(skip)]
    pub images: Vec<ReportImage>,
}

impl ShotResult {
    /// Sort key, worst first: status, then how far past the thresholds, then id.
    fn worst_first(a: &ShotResult, b: &ShotResult) -> std::cmp::Ordering {
        let badness = |s: &ShotResult| s.comparison.as_ref().map_or(0.0, Comparison::badness);
        a.status
            .rank()
            .cmp(&b.status.rank())
            .then(badness(b).total_cmp(&badness(a)))
            .then_with(|| a.id.cmp(&b.id))
    }
}

/// The result of a run.
#[derive(Clone, Debug, Serialize)]
pub struct SuiteResult {
    /// The suite's name.
    pub suite: String,
    /// The suite file.
    pub suite_path: PathBuf,
    /// Shots that ran, worst first.
    pub shots: Vec<ShotResult>,
    /// With [`RunOptions::list`]: the selected shot ids, sorted; otherwise empty.
    pub listed: Vec<String>,
    /// Where artefacts and reports were written.
    pub out_dir: PathBuf,
    /// Wall-clock seconds of the whole run (informative only).
    pub seconds: f64,
}

impl SuiteResult {
    /// 0 all passed (or were updated), 1 some failed or are missing, 2 an input could not be read.
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        if self.shots.iter().any(|s| s.status == Status::InputError) {
            2
        } else if self.shots.iter().any(|s| s.status.is_failure()) {
            1
        } else {
            0
        }
    }

    /// Number of shots with `status`.
    #[must_use]
    pub fn count(&self, status: Status) -> usize {
        self.shots.iter().filter(|s| s.status == status).count()
    }

    /// One line: `12 passed, 1 failed, 2 missing, 0 updated, 0 errors in 3.2 s`.
    #[must_use]
    pub fn summary_line(&self) -> String {
        format!(
            "{}: {} passed, {} failed, {} missing, {} updated, {} errors in {:.1} s",
            self.suite,
            self.count(Status::Passed),
            self.count(Status::Failed),
            self.count(Status::Missing),
            self.count(Status::Updated),
            self.count(Status::RenderFailed) + self.count(Status::InputError),
            self.seconds
        )
    }
}

/// One image to produce: a case at one clip time.
#[derive(Clone, Debug)]
struct Shot<'a, O> {
    case: &'a Case<O>,
    time: f32,
    id: String,
}

fn matcher(pattern: &str) -> Result<GlobMatcher, RunError> {
    Glob::new(pattern)
        .map(|g| g.compile_matcher())
        .map_err(|source| RunError::BadGlob {
            pattern: pattern.to_owned(),
            source,
        })
}

fn matches<O>(m: &GlobMatcher, case: &Case<O>, id: &str) -> bool {
    m.is_match(&case.name) || m.is_match(id)
}

/// The shot ids that `options` selects (filter, then shard), sorted.
pub fn select_shots<O>(suite: &Suite<O>, options: &RunOptions) -> Result<Vec<String>, RunError> {
    Ok(select(suite, options)?.into_iter().map(|s| s.id).collect())
}

fn select<'a, O>(suite: &'a Suite<O>, options: &RunOptions) -> Result<Vec<Shot<'a, O>>, RunError> {
    let filter = options.filter.as_deref().map(matcher).transpose()?;
    let mut shots: Vec<Shot<'a, O>> = suite
        .cases
        .iter()
        .flat_map(|case| {
            case.times.iter().map(move |&time| Shot {
                case,
                time,
                id: case.shot_id(time),
            })
        })
        .collect();
    shots.sort_by(|a, b| a.id.cmp(&b.id));
    if let Some(f) = &filter {
        shots.retain(|s| matches(f, s.case, &s.id));
    }
    if let Some(shard) = options.shard {
        shots = shots
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % shard.count + 1 == shard.index)
            .map(|(_, s)| s)
            .collect();
    }
    Ok(shots)
}

/// Progress on standard error: an indicatif bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    done: AtomicUsize,
    total: usize,
    lock: Mutex<()>,
}

impl Progress {
    fn new(mode: ProgressMode, total: usize) -> Self {
        let bar = (mode == ProgressMode::Auto && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")
            {
                bar.set_style(style);
            }
            bar
        });
        Self {
            bar,
            quiet: mode == ProgressMode::Quiet,
            done: AtomicUsize::new(0),
            total,
            lock: Mutex::new(()),
        }
    }

    /// A shot finished.
    fn shot(&self, r: &ShotResult) {
        let n = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.quiet {
            return;
        }
        let detail = if r.message.is_empty() {
            r.comparison.as_ref().map_or_else(String::new, |c| {
                if c.identical {
                    "identical".to_owned()
                } else {
                    format!("fg mean {:.5}", c.foreground.mean)
                }
            })
        } else {
            r.message.clone()
        };
        let line = format!(
            "[{n}/{}] {} {} {detail}",
            self.total,
            r.status.label(),
            r.id
        );
        match &self.bar {
            Some(bar) => {
                if r.status != Status::Passed {
                    bar.println(line);
                }
                bar.set_message(r.id.clone());
                bar.inc(1);
            }
            None => {
                let _guard = self.lock.lock();
                eprintln!("{line}");
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Runs `suite` with `renderer` (see the module docs). Shots run on up to `options.jobs`
/// threads. Returns the results worst first; the reports are already written unless
/// `options.list` is set.
pub fn run_suite<O: Sync>(
    suite: &Suite<O>,
    renderer: &dyn CaseRenderer<O>,
    options: &RunOptions,
) -> Result<SuiteResult, RunError> {
    let start = Instant::now();
    let shots = select(suite, options)?;
    let update = match &options.update {
        Update::Off => None,
        Update::Failing => Some(None),
        Update::Matching(p) => Some(Some(matcher(p)?)),
    };
    if update.is_some() && suite.golden_dir_outside && !options.allow_outside_golden_dir {
        return Err(RunError::GoldenDirOutside {
            suite: suite.path.clone(),
            dir: suite.golden_dir.clone(),
        });
    }
    if options.list {
        return Ok(SuiteResult {
            suite: suite.name.clone(),
            suite_path: suite.path.clone(),
            shots: Vec::new(),
            listed: shots.into_iter().map(|s| s.id).collect(),
            out_dir: options.out_dir.clone(),
            seconds: start.elapsed().as_secs_f64(),
        });
    }

    let cases_dir = options.out_dir.join("cases");
    // `cases/` belongs to this tool: clear stale artefacts of earlier runs.
    if cases_dir.exists() {
        std::fs::remove_dir_all(&cases_dir).map_err(|e| RunError::Write {
            path: cases_dir.clone(),
            message: e.to_string(),
        })?;
    }
    std::fs::create_dir_all(&options.out_dir).map_err(|e| RunError::Write {
        path: options.out_dir.clone(),
        message: e.to_string(),
    })?;

    let jobs = if options.jobs == 0 {
        std::thread::available_parallelism().map_or(1, usize::from)
    } else {
        options.jobs
    }
    .clamp(1, shots.len().max(1));
    let progress = Progress::new(options.progress, shots.len());
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<ShotResult, RunError>>>> =
        Mutex::new((0..shots.len()).map(|_| None).collect());
    let ctx = ShotContext {
        suite,
        renderer,
        update: update.as_ref(),
        out_dir: &options.out_dir,
    };
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(shot) = shots.get(i) else { break };
                    let r = ctx.run(shot);
                    if let Ok(r) = &r {
                        progress.shot(r);
                    }
                    if let Ok(mut all) = results.lock() {
                        all[i] = Some(r);
                    }
                }
            });
        }
    });
    progress.finish();

    let mut done = Vec::with_capacity(shots.len());
    let collected = results.into_inner().unwrap_or_else(|e| e.into_inner());
    for r in collected.into_iter().flatten() {
        done.push(r?);
    }
    done.sort_by(ShotResult::worst_first);
    let result = SuiteResult {
        suite: suite.name.clone(),
        suite_path: suite.path.clone(),
        shots: done,
        listed: Vec::new(),
        out_dir: options.out_dir.clone(),
        seconds: start.elapsed().as_secs_f64(),
    };
    report::write_reports(&result)?;
    Ok(result)
}

/// What every shot needs, shared by the worker threads.
struct ShotContext<'a, O> {
    suite: &'a Suite<O>,
    renderer: &'a dyn CaseRenderer<O>,
    /// `None`: no update; `Some(None)`: update all failing; `Some(Some(glob))`: those matching.
    update: Option<&'a Option<GlobMatcher>>,
    out_dir: &'a Path,
}

impl<O> ShotContext<'_, O> {
    fn run(&self, shot: &Shot<'_, O>) -> Result<ShotResult, RunError> {
        let start = Instant::now();
        let golden = self.suite.golden_path(shot.case, shot.time);
        let mut r = ShotResult {
            id: shot.id.clone(),
            case: shot.case.name.clone(),
            time: shot.time,
            status: Status::Passed,
            message: String::new(),
            comparison: None,
            pose: None,
            pose_golden: None,
            golden: golden.clone(),
            golden_meta: PngMetadata::default(),
            adapter: None,
            driver: None,
            adapter_mismatch: false,
            artefacts: Artefacts::default(),
            seconds: 0.0,
            images: Vec::new(),
        };
        let rendered = match self.renderer.render(shot.case, shot.time) {
            Ok(x) => x,
            Err(e) => {
                r.status = match e {
                    RenderError::Input(_) => Status::InputError,
                    RenderError::Failed(_) => Status::RenderFailed,
                };
                r.message = e.to_string();
                r.seconds = start.elapsed().as_secs_f64();
                return Ok(r);
            }
        };
        r.adapter = Some(rendered.adapter.clone());
        r.driver = Some(rendered.driver.clone());

        let mut expected: Option<RgbaImage> = None;
        if !golden.exists() {
            r.status = Status::Missing;
            r.message = format!(
                "no golden {}; create it with: puppetry test {} --update='{}'",
                golden.display(),
                self.suite.path.display(),
                shot.case.name
            );
        } else {
            match read_png(&golden) {
                Err(e) => {
                    r.status = Status::Failed;
                    r.message = format!("cannot read golden: {e}");
                }
                Ok((img, chunks)) => {
                    r.golden_meta = PngMetadata::from_chunks(&chunks);
                    let differs = |recorded: &Option<String>, now: &str| {
                        recorded.as_deref().is_some_and(|g| g != now)
                    };
                    r.adapter_mismatch = differs(&r.golden_meta.adapter, &rendered.adapter)
                        || differs(&r.golden_meta.driver, &rendered.driver);
                    match compare(&rendered.image, &img, shot.case.thresholds) {
                        Err(e) => {
                            r.status = Status::Failed;
                            r.message = e.to_string();
                        }
                        Ok(c) => {
                            if !c.passed {
                                r.status = Status::Failed;
                                r.message = c.failure_reasons().join("; ");
                            }
                            r.comparison = Some(c);
                        }
                    }
                    expected = Some(img);
                }
            }
        }

        let image_failed = r.status.is_failure();
        let pose_bytes = if shot.case.pose {
            match self.pose_check(shot, &mut r) {
                Ok(bytes) => Some(bytes),
                Err(e) => {
                    r.status = match e {
                        RenderError::Input(_) => Status::InputError,
                        RenderError::Failed(_) => Status::RenderFailed,
                    };
                    r.message = e.to_string();
                    r.seconds = start.elapsed().as_secs_f64();
                    return Ok(r);
                }
            }
        } else {
            None
        };
        let pose_failed = r.pose_golden.is_some() && r.pose.as_ref().is_none_or(|c| !c.passed);

        let may_update = match self.update {
            None => false,
            Some(None) => true,
            Some(Some(m)) => matches(m, shot.case, &shot.id),
        };
        if r.status.is_failure() && may_update {
            let was = if r.status == Status::Missing {
                "was missing".to_owned()
            } else {
                format!("was failing: {}", r.message)
            };
            let mut wrote = Vec::new();
            if let (true, Some(bytes), Some(path)) = (pose_failed, &pose_bytes, &r.pose_golden) {
                write_file(path, bytes)?;
                wrote.push(format!("pose golden {}", path.display()));
            }
            if image_failed {
                write_golden_png(&golden, &rendered)?;
                wrote.push(format!("golden {}", golden.display()));
                r.golden_meta = PngMetadata {
                    adapter: Some(rendered.adapter.clone()),
                    driver: Some(rendered.driver.clone()),
                };
                r.adapter_mismatch = false;
            }
            r.message = format!("wrote {} ({was})", wrote.join(" and "));
            r.status = Status::Updated;
        }
        if r.status.is_failure() {
            self.write_artefacts(&mut r, &rendered.image, expected.as_ref())?;
            if let Some(bytes) = &pose_bytes {
                let rel = PathBuf::from("cases").join(&r.id).join("actual.pose.json");
                write_file(&self.out_dir.join(&rel), bytes)?;
                r.artefacts.pose = Some(rel);
            }
        } else {
            r.images.push(ReportImage {
                label: "actual",
                width: rendered.image.width(),
                png: encode_png(&rendered.image),
            });
        }
        r.seconds = start.elapsed().as_secs_f64();
        Ok(r)
    }

    /// Gets the shot's pose, reads its pose golden and compares them; records the
    /// outcome in `r` (status, message, comparison) and returns the pose's bytes.
    fn pose_check(&self, shot: &Shot<'_, O>, r: &mut ShotResult) -> Result<Vec<u8>, RenderError> {
        let bytes = self.renderer.pose(shot.case, shot.time)?;
        let actual = PoseDocument::from_json(&bytes, "the renderer's pose")
            .map_err(|e| RenderError::Failed(e.to_string()))?;
        let path = self.suite.pose_golden_path(shot.case, shot.time);
        r.pose_golden = Some(path.clone());
        let mut add = |status: Status, message: String| {
            if status.rank() < r.status.rank() {
                r.status = status;
            }
            if r.message.is_empty() {
                r.message = message;
            } else {
                r.message = format!("{}; {message}", r.message);
            }
        };
        if !path.exists() {
            add(
                Status::Missing,
                format!(
                    "no pose golden {}; create it with: puppetry test {} --update='{}'",
                    path.display(),
                    self.suite.path.display(),
                    shot.case.name
                ),
            );
            return Ok(bytes);
        }
        match read_pose_golden(&path) {
            Err(e) => add(Status::Failed, format!("cannot read pose golden: {e}")),
            Ok(expected) => {
                let c = compare_poses(&expected, &actual, shot.case.pose_tolerance);
                if !c.passed {
                    add(Status::Failed, c.failure_reasons().join("; "));
                }
                r.pose = Some(c);
            }
        }
        Ok(bytes)
    }

    fn write_artefacts(
        &self,
        r: &mut ShotResult,
        actual: &RgbaImage,
        expected: Option<&RgbaImage>,
    ) -> Result<(), RunError> {
        let rel = PathBuf::from("cases").join(&r.id);
        let write = |name: &str, img: &RgbaImage| -> Result<PathBuf, RunError> {
            let path = rel.join(name);
            let full = self.out_dir.join(&path);
            write_png(&full, img, &[]).map_err(|e| RunError::Write {
                path: full.clone(),
                message: e.to_string(),
            })?;
            Ok(path)
        };
        let meta = |s: &Option<String>| s.clone().unwrap_or_default();
        let actual_path = rel.join("actual.png");
        let full = self.out_dir.join(&actual_path);
        write_png(
            &full,
            actual,
            &[
                (ADAPTER_KEY, &meta(&r.adapter)),
                (DRIVER_KEY, &meta(&r.driver)),
            ],
        )
        .map_err(|e| RunError::Write {
            path: full.clone(),
            message: e.to_string(),
        })?;
        r.artefacts.actual = Some(actual_path);
        if let Some(expected) = expected {
            r.artefacts.expected = Some(write("expected.png", expected)?);
            r.images.push(ReportImage {
                label: "expected",
                width: expected.width(),
                png: encode_png(expected),
            });
        }
        r.images.push(ReportImage {
            label: "actual",
            width: actual.width(),
            png: encode_png(actual),
        });
        if let (Some(expected), Some(c)) = (expected, &r.comparison) {
            let heat = c.heat_map();
            r.artefacts.flip = Some(write("flip.png", &heat)?);
            r.artefacts.side_by_side = Some(write(
                "side_by_side.png",
                &side_by_side(expected, actual, &heat),
            )?);
            r.images.push(ReportImage {
                label: "flip",
                width: heat.width(),
                png: encode_png(&heat),
            });
        }
        Ok(())
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let err = |e: std::io::Error| RunError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    std::fs::write(path, bytes).map_err(err)
}

fn write_golden_png(golden: &Path, rendered: &Rendered) -> Result<(), RunError> {
    write_png(
        golden,
        &rendered.image,
        &[
            (ADAPTER_KEY, &rendered.adapter),
            (DRIVER_KEY, &rendered.driver),
        ],
    )
    .map_err(|e| RunError::Write {
        path: golden.to_owned(),
        message: e.to_string(),
    })
}
