//! Command-line front end: argument parsing and one module per command.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod info;
mod pose;

/// Exit code for input that could not be read or understood (bad file, bad arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

/// An error that maps to a specific exit code.
#[derive(Debug)]
pub struct ExitWith(pub u8);

impl std::fmt::Display for ExitWith {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "exit code {}", self.0)
    }
}

impl std::error::Error for ExitWith {}

/// Bad input: tags an error so the process exits with code 2.
pub fn bad_input(err: anyhow::Error) -> anyhow::Error {
    err.context(ExitWith(EXIT_BAD_INPUT))
}

/// Exit code for an error: 2 for bad input, 1 otherwise.
pub fn exit_code_of(err: &anyhow::Error) -> u8 {
    err.chain()
        .find_map(|e| e.downcast_ref::<ExitWith>())
        .map(|e| e.0)
        .unwrap_or(1)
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
    #[command(after_help = "Example:\n  puppetry info ../shared/models/Fox/Fox.glb\n  puppetry info model.glb --rig model.rig.toml --json")]
    Info(info::InfoArgs),
    /// Print the posed model (world matrices of every node, skinned positions) as JSON.
    #[command(after_help = "Example:\n  puppetry pose ../shared/models/Fox/Fox.glb --clip Walk --time 0.3 --json")]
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
