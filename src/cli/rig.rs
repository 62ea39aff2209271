//! `puppetry rig`: a glTF robot arm from a Denavit–Hartenberg rig file.

use anyhow::{Context, Result, anyhow};
use clap::Args;
use puppetry_session::rig::RigFile;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct RigArgs {
    /// Rig file with `[[dh]]` rows (θ, d, a, α per link, revolute or prismatic).
    pub rig: PathBuf,
    /// Output model (.glb).
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: RigArgs) -> Result<ExitCode> {
    let rig = RigFile::load(&args.rig).map_err(super::bad_input)?;
    let chain = rig.dh_chain().ok_or_else(|| {
        super::bad_input(anyhow!(
            "{}: no [[dh]] rows: `puppetry rig` builds a model from a Denavit–Hartenberg chain",
            args.rig.display()
        ))
    })?;
    let asset = puppetry_session::assets::dh_model(chain)
        .with_context(|| format!("{}: cannot build a model", args.rig.display()))
        .map_err(super::bad_input)?;
    let bytes = puppetry_session::gltf::export_glb(&asset, &asset.clips)?;
    std::fs::write(&args.output, bytes)
        .with_context(|| format!("cannot write {}", args.output.display()))
        .map_err(super::bad_input)?;
    eprintln!(
        "wrote {}: {} DH links, {} joints, clip \"{}\"",
        args.output.display(),
        chain.len(),
        asset.skeleton.len(),
        asset.clips.first().map_or("", |c| c.name.as_str())
    );
    Ok(ExitCode::SUCCESS)
}
