//! `puppetry test` and `puppetry diff`: render regression suites and image comparison.

use anyhow::Result;
use clap::Args;
use puppetry_regress as regress;
use puppetry_session::{CaseSpec, Model, PoseJson, RenderSession};
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};

#[derive(Args, Debug)]
pub struct TestArgs {
    /// The suite file (TOML).
    pub suite: PathBuf,
    /// Parallel renders (default: the number of cores).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Only cases (or `case@time` shots) matching this glob.
    #[arg(long)]
    pub filter: Option<String>,
    /// Only shard I of N (stable split, for CI jobs sharing a suite).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<regress::Shard>,
    /// List the shots and exit.
    #[arg(long)]
    pub list: bool,
    /// Write goldens for failing and missing shots (`--update=GLOB` for some).
    #[arg(long, num_args = 0..=1, default_missing_value = "*", require_equals = true, value_name = "GLOB")]
    pub update: Option<String>,
    /// Folder for artefacts and reports.
    #[arg(long, default_value = "target/puppetry-test")]
    pub out: PathBuf,
    /// Let --update write goldens into a golden_dir that is absolute or outside the suite's
    /// folder (refused otherwise).
    #[arg(long)]
    pub allow_outside_golden_dir: bool,
}

#[derive(Args, Debug)]
pub struct DiffArgs {
    /// The expected (reference) image.
    pub a: PathBuf,
    /// The actual image.
    pub b: PathBuf,
    /// Write the FLIP heat map here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Largest accepted mean FLIP error.
    #[arg(long)]
    pub mean: Option<f32>,
    /// Largest accepted 99th-percentile FLIP error.
    #[arg(long)]
    pub p99: Option<f32>,
}

pub fn run_diff(args: DiffArgs) -> Result<ExitCode> {
    let mut thresholds = regress::Thresholds::default();
    if let Some(m) = args.mean {
        thresholds.mean = m;
    }
    if let Some(p) = args.p99 {
        thresholds.p99 = p;
    }
    match regress::diff(&args.a, &args.b, args.out.as_deref(), thresholds) {
        Ok(outcome) => {
            outln!("{}", outcome.report());
            Ok(ExitCode::from(outcome.exit_code() as u8))
        }
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(e.exit_code() as u8))
        }
    }
}

pub fn run_test(args: TestArgs) -> Result<ExitCode> {
    let suite = match regress::Suite::<CaseSpec>::load(&args.suite) {
        Ok(s) => s,
        Err(e) => return Err(super::bad_input(e)),
    };
    let options = regress::RunOptions {
        jobs: if args.jobs == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            args.jobs
        },
        filter: args.filter.clone(),
        shard: args.shard,
        list: args.list,
        update: match args.update.as_deref() {
            None => regress::Update::Off,
            Some("*") => regress::Update::Failing,
            Some(glob) => regress::Update::Matching(glob.to_owned()),
        },
        out_dir: args.out.clone(),
        progress: regress::ProgressMode::Auto,
        allow_outside_golden_dir: args.allow_outside_golden_dir,
    };
    let renderer = SuiteRenderer::default();
    let result = regress::run_suite(&suite, &renderer, &options).map_err(super::bad_input)?;
    if args.list {
        for id in &result.listed {
            outln!("{id}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    for shot in &result.shots {
        if shot.status != regress::Status::Passed {
            eprintln!("{} {:?}: {}", shot.id, shot.status, shot.message);
        }
    }
    eprintln!("{}", result.summary_line());
    eprintln!("report: {}", result.out_dir.join("report.html").display());
    Ok(ExitCode::from(result.exit_code() as u8))
}

/// Renders suite cases: one render session per case (model, options), reused across its
/// times; cases render in parallel on their own devices.
#[derive(Default)]
struct SuiteRenderer {
    sessions: Mutex<HashMap<String, Arc<Mutex<RenderSession>>>>,
}

type Case = regress::Case<CaseSpec>;

impl SuiteRenderer {
    fn session(&self, case: &Case) -> Result<Arc<Mutex<RenderSession>>, regress::RenderError> {
        if let Some(s) = self
            .sessions
            .lock()
            .map_err(|_| failed("lock"))?
            .get(&case.name)
        {
            return Ok(Arc::clone(s));
        }
        let o = &case.options;
        let model = Model::load(&case.model, &o.model)
            .map_err(|e| regress::RenderError::Input(format!("{e:#}")))?;
        let session = RenderSession::new(model, &o.pose, &o.render, &case.times).map_err(|e| {
            if e.is_bad_input() {
                regress::RenderError::Input(e.to_string())
            } else {
                regress::RenderError::Failed(e.to_string())
            }
        })?;
        let session = Arc::new(Mutex::new(session));
        self.sessions
            .lock()
            .map_err(|_| failed("lock"))?
            .insert(case.name.clone(), Arc::clone(&session));
        Ok(session)
    }
}

fn failed(what: &str) -> regress::RenderError {
    regress::RenderError::Failed(format!("internal: {what} poisoned"))
}

impl regress::CaseRenderer<CaseSpec> for SuiteRenderer {
    fn render(&self, case: &Case, time: f32) -> Result<regress::Rendered, regress::RenderError> {
        let session = self.session(case)?;
        let mut session = session.lock().map_err(|_| failed("session"))?;
        let (image, _) = session
            .render(time)
            .map_err(|e| regress::RenderError::Failed(e.to_string()))?;
        let info = session.adapter_info();
        regress::Rendered::from_raw(
            image.width,
            image.height,
            image.rgba8,
            info.name.clone(),
            info.driver.clone(),
        )
    }

    /// `pose --json`'s document of the case's animator at `time` (the same frame the image
    /// shows: the animator evaluates clip, script and IK again).
    fn pose(&self, case: &Case, time: f32) -> Result<Vec<u8>, regress::RenderError> {
        let session = self.session(case)?;
        let mut session = session.lock().map_err(|_| failed("session"))?;
        let bad = |e: puppetry_session::ModelError| regress::RenderError::Failed(format!("{e:#}"));
        let (frame, reports) = session.animator.frame_at(time).map_err(bad)?;
        let doc = PoseJson::new(
            &session.animator,
            &frame,
            &reports,
            time,
            case.options.pose.skinning.0,
        )
        .map_err(bad)?;
        serde_json::to_vec(&doc).map_err(|e| regress::RenderError::Failed(e.to_string()))
    }
}
