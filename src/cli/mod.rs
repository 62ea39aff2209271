//! Command-line front end: argument parsing and one module per command.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod info;
mod pose;

/// Exit code for input that could not be read or understood (bad file, bad arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

/// Input that could not be used (a bad model, rig, script or argument): exit code 2.
/// Displays as the error it wraps, so the chain of causes reads the same.
#[derive(Debug)]
pub struct BadInput(pub anyhow::Error);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl std::error::Error for BadInput {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// Tags an error as bad input, so the process exits with code 2.
pub fn bad_input<E: Into<anyhow::Error>>(err: E) -> anyhow::Error {
    anyhow::Error::new(BadInput(err.into()))
}

/// Exit code for an error: 2 for bad input, 1 otherwise.
pub fn exit_code_of(err: &anyhow::Error) -> u8 {
    if err.downcast_ref::<BadInput>().is_some() {
        EXIT_BAD_INPUT
    } else {
        1
    }
}

/// Animate, solve and render rigged glTF characters.
#[derive(Parser, Debug)]
#[command(name = "puppetry", version, about, long_about = None)]
pub struct Cli {
    /// Log more (repeat for more detail): -v info, -vv debug.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Print a model's scenes, node hierarchy, skins, meshes, clips and materials.
    #[command(
        after_help = "Example:\n  puppetry info ../shared/models/Fox/Fox.glb\n  puppetry info model.glb --rig model.rig.toml --json"
    )]
    Info(info::InfoArgs),
    /// Print the posed model (world matrices of every node, skinned positions) as JSON.
    #[command(
        after_help = "Example:\n  puppetry pose ../shared/models/Fox/Fox.glb --clip Walk --time 0.3 --json"
    )]
    Pose(pose::PoseArgs),
}

/// Sets up logging to stderr from `-v` flags (and `RUST_LOG`).
pub fn init_logging(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let env = env_logger::Env::default().default_filter_or(level);
    env_logger::Builder::from_env(env)
        .format_timestamp(None)
        .target(env_logger::Target::Stderr)
        .init();
}

/// Runs one command.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Info(args) => info::run(args),
        Command::Pose(args) => pose::run(args),
    }
}
