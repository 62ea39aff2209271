//! `puppetry test` and `puppetry diff`: render regression suites and image comparison.

use super::render::load_model;
use anyhow::{Result, anyhow};
use clap::Args;
use glam::Vec3;
use puppetry::gpu::{AdapterChoice, Background, CameraPreset, OverlayLayers, Projection};
use puppetry::render::{CameraSpec, RenderSession, RenderSpec};
use puppetry::{ClipRef, IkSpec};
use puppetry_regress as regress;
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
    let suite = match regress::Suite::load(&args.suite) {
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

impl SuiteRenderer {
    fn session(
        &self,
        case: &regress::Case,
    ) -> Result<Arc<Mutex<RenderSession>>, regress::RenderError> {
        if let Some(s) = self
            .sessions
            .lock()
            .map_err(|_| failed("lock"))?
            .get(&case.name)
        {
            return Ok(Arc::clone(s));
        }
        let o = &case.options;
        let input = |e: anyhow::Error| regress::RenderError::Input(format!("{e:#}"));
        let (model, _) =
            load_model(Some(case.model.as_path()), None, o.rig.as_deref()).map_err(input)?;
        let spec = spec_of(case).map_err(input)?;
        let session = RenderSession::new(model, spec).map_err(|e| {
            use puppetry::render::RenderSessionError as E;
            match e {
                E::Model(_) | E::Settings(_) | E::Upload { .. } => {
                    regress::RenderError::Input(e.to_string())
                }
                other => regress::RenderError::Failed(other.to_string()),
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

impl regress::CaseRenderer for SuiteRenderer {
    fn render(
        &self,
        case: &regress::Case,
        time: f32,
    ) -> Result<regress::Rendered, regress::RenderError> {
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
}

/// A suite case's options as render settings (the same defaults as `puppetry render`).
fn spec_of(case: &regress::Case) -> Result<RenderSpec> {
    let o = &case.options;
    let mut spec = RenderSpec {
        size: o.size.map_or((256, 256), |s| (s.width, s.height)),
        extra_bound_times: case.times.clone(),
        ..RenderSpec::default()
    };
    spec.clip = o.clip.as_ref().map(|c| match c {
        regress::ClipRef::Name(n) => ClipRef::Name(n.clone()),
        regress::ClipRef::Index(i) => ClipRef::Index(*i),
    });
    let preset = o.camera.map_or(CameraPreset::ThreeQuarter, |p| match p {
        regress::CameraPreset::Front => CameraPreset::Front,
        regress::CameraPreset::Back => CameraPreset::Back,
        regress::CameraPreset::Left => CameraPreset::Left,
        regress::CameraPreset::Right => CameraPreset::Right,
        regress::CameraPreset::Top => CameraPreset::Top,
        regress::CameraPreset::ThreeQuarter => CameraPreset::ThreeQuarter,
    });
    spec.camera = match o.eye {
        Some(eye) => CameraSpec::LookAt {
            eye: Vec3::from(eye),
            look_at: o.look_at.map(Vec3::from),
            up: o.up.map_or(Vec3::Y, Vec3::from),
        },
        None => CameraSpec::Preset(preset),
    };
    spec.projection = match (o.ortho, o.fov) {
        (Some(h), _) => Projection::Orthographic { height: h },
        (None, Some(f)) => Projection::Perspective { fov_y_degrees: f },
        (None, None) => Projection::default(),
    };
    if let Some(items) = &o.overlay {
        let mut l = OverlayLayers::NONE;
        for item in &items.0 {
            match item {
                regress::OverlayItem::Skeleton => l.skeleton = true,
                regress::OverlayItem::Joints => l.joints = true,
                regress::OverlayItem::Axes => l.axes = true,
                regress::OverlayItem::Names => l.names = true,
                regress::OverlayItem::Targets => l.targets = true,
                regress::OverlayItem::Bounds => l.bounds = true,
                regress::OverlayItem::Wireframe => l.wireframe = true,
                regress::OverlayItem::Normals => l.normals = true,
            }
        }
        spec.overlay = l;
    }
    if let Some(b) = o.background {
        spec.background = match b {
            regress::Background::Transparent => Background::Transparent,
            regress::Background::Colour(c) => Background::Color(c),
        };
    }
    spec.msaa = o.msaa.unwrap_or(1);
    spec.floor = o.floor.unwrap_or(true);
    if let Some(targets) = &o.ik {
        spec.ik = targets
            .iter()
            .map(|t| IkSpec {
                root: t.root.clone(),
                effector: t.tip.clone(),
                position: Vec3::from(t.target),
                orientation: None,
            })
            .collect();
    }
    spec.script = o.script.clone();
    if let Some(a) = &o.adapter {
        spec.adapter = a
            .parse::<AdapterChoice>()
            .map_err(|e| anyhow!("adapter: {e:?}"))?;
    }
    Ok(spec)
}
