//! Command-line front end: argument parsing and one module per command.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// `println!` for command output: a closed pipe (`puppetry info x.glb | head`) ends the
/// process quietly instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::emit_line(&format!($($arg)*))
    };
}

/// Writes one line of command output to stdout; see [`outln!`].
pub fn emit_line(line: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

mod bake;
mod info;
mod pose;
mod render;
mod rig;
mod test;
mod view;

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
    /// Build a glTF robot arm (a box per link, skinned, with a sweep clip) from a
    /// Denavit–Hartenberg rig file.
    #[command(
        after_help = "Example:\n  puppetry rig assets/rigs/planar-arm.toml -o arm.glb\n  puppetry info arm.glb"
    )]
    Rig(rig::RigArgs),
    /// Render a model headless to PNG, a PNG sequence, GIF, APNG or a contact sheet
    /// (without MODEL: the built-in demo).
    #[command(
        after_help = "Examples:\n  puppetry render -o demo.png\n  puppetry render ../shared/models/Fox/Fox.glb --clip Walk --time 0.3 --size 256x256 -o fox.png\n  puppetry render ../shared/models/CesiumMan/CesiumMan.glb --frames 0..48 --fps 24 -o walk.gif\n  puppetry render model.glb --overlay skeleton,joints --camera front --background transparent -o out.png"
    )]
    Render(render::RenderArgs),
    /// Run a render regression suite: render every case, compare with its golden (exact,
    /// then FLIP), write diff images and HTML/JUnit/JSON reports. Exit 0 all pass, 1 some
    /// failed, 2 the suite or a model could not be read.
    #[command(
        after_help = "Examples:\n  puppetry test tests/render/suite.toml\n  puppetry test tests/render/suite.toml --filter 'fox-*' --jobs 2\n  puppetry test tests/render/suite.toml --update=fox-walk   # write goldens for failing/missing shots\n  puppetry test suite.toml --shard 1/4 --out artefacts/"
    )]
    Test(test::TestArgs),
    /// Compare two PNGs as `puppetry test` does (FLIP); exit 0 within thresholds, 1 not, 2
    /// unreadable or different sizes.
    #[command(
        after_help = "Example:\n  puppetry diff golden.png actual.png --out heat.png --mean 0.01 --p99 0.05"
    )]
    Diff(test::DiffArgs),
    /// Bake FK + script + IK into a plain glTF animation (same meshes, skins, materials).
    #[command(
        after_help = "Example:\n  puppetry bake --script assets/scripts/hand-circle.rhai --fps 30 --range 0..2 -o baked.glb\n  puppetry pose baked.glb --clip baked --time 0.5 --json"
    )]
    Bake(bake::BakeArgs),
    /// Open the interactive previewer: play and scrub clips, inspect the joint hierarchy,
    /// drag IK targets, reload models and scripts live.
    #[command(
        after_help = "Examples:\n  puppetry view ../shared/models/Fox/Fox.glb --clip Walk\n  puppetry view --script assets/scripts/hand-circle.rhai\n  puppetry view model.glb --clip 0 --time 1 --size 256x256 --screenshot out.png --after-frames 3"
    )]
    View(view::ViewArgs),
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
        Command::Rig(args) => rig::run(args),
        Command::Render(args) => render::run(args),
        Command::Test(args) => test::run_test(args),
        Command::Diff(args) => test::run_diff(args),
        Command::Bake(args) => bake::run(args),
        Command::View(args) => view::run(args),
    }
}
