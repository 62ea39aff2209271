//! `puppetry check`: the rig linter's front end (rules and formats: `puppetry-check`).

use anyhow::Result;
use clap::{Args, ValueEnum};
use puppetry_check::Severity;
use puppetry_session::{ModelSpec, gltf, read_rig};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// The model (.glb or .gltf).
    pub model: PathBuf,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    /// Print the JSON report (the same as --format json; schema in docs/check.md).
    #[arg(long, conflicts_with = "format")]
    pub json: bool,
    /// Output format: human (grouped by severity and code), json, or sarif (SARIF 2.1.0).
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Exit 1 on any finding (warnings and infos too), not only on errors.
    #[arg(long)]
    pub strict: bool,
}

/// Output format of `check`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Text grouped by severity and code.
    Human,
    /// The JSON report of docs/check.md.
    Json,
    /// SARIF 2.1.0, for CI annotations.
    Sarif,
}

pub fn run(args: CheckArgs) -> Result<ExitCode> {
    // The file's own weights, key times and rotation keys, not the importer's repairs.
    let options = gltf::ImportOptions {
        scene: args.model_spec.scene,
        keep_raw: true,
        ..gltf::ImportOptions::default()
    };
    let asset = gltf::import(&args.model, &options).map_err(super::bad_input)?;
    let constraints = match &args.model_spec.rig {
        Some(path) => {
            let rig = read_rig(path).map_err(super::bad_input)?;
            Some(rig.resolve(&asset.skeleton).map_err(super::bad_input)?)
        }
        None => None,
    };
    let report = puppetry_check::check(&asset, constraints.as_deref());
    let format = if args.json { Format::Json } else { args.format };
    match format {
        Format::Human => {
            let text = report.to_text();
            outln!("{}", text.trim_end());
        }
        Format::Json => outln!("{}", serde_json::to_string_pretty(&report.to_json())?),
        Format::Sarif => outln!("{}", serde_json::to_string_pretty(&report.to_sarif())?),
    }
    let failing = if args.strict {
        report.findings.len()
    } else {
        report.count(Severity::Error)
    };
    Ok(if failing > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
