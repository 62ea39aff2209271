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

/// Writes one JSON document and a newline to stdout, serialised straight into the stream
/// (nothing the size of the document is built in memory); a closed pipe ends the program
/// quietly, as for [`emit_line`].
pub fn emit_json<T: serde::Serialize>(value: &T) {
    use std::io::Write;
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    let written = serde_json::to_writer(&mut out, value)
        .map_err(std::io::Error::from)
        .and_then(|()| writeln!(out))
        .and_then(|()| out.flush());
    if let Err(e) = written {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

mod bake;
mod check;
mod info;
mod pose;
mod render;
mod retarget;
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
        after_help = "Examples:\n  puppetry info ../shared/models/Fox/Fox.glb\n  puppetry info assets/demo.glb --rig assets/demo.rig.toml --json"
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
        after_help = "Examples:\n  puppetry render -o demo.png\n  puppetry render ../shared/models/Fox/Fox.glb --clip Walk --time 0.3 --size 128x128 -o fox.png\n  puppetry render ../shared/models/CesiumMan/CesiumMan.glb --clip 0 --frames 0..24 --fps 24 --size 256x256 -o walk.gif\n  puppetry render ../shared/models/Fox/Fox.glb --overlay skeleton,joints --camera front --background transparent --floor off -o out.png\n  puppetry render --script assets/scripts/hand-circle.rhai --overlay targets --size 256x256 -o hand.png"
    )]
    Render(render::RenderArgs),
    /// Run a render regression suite: render every case, compare with its golden (exact,
    /// then FLIP), write diff images and HTML/JUnit/JSON reports. Exit 0 all pass, 1 some
    /// failed, 2 the suite or a model could not be read.
    #[command(
        after_help = "Examples:\n  puppetry test tests/render/suite.toml\n  puppetry test tests/render/suite.toml --filter 'fox-*' --jobs 2\n  puppetry test tests/render/suite.toml --update=fox-walk   # write goldens for failing/missing shots\n  puppetry test tests/render/suite.toml --shard 1/4 --out artefacts/\n  puppetry test tests/render/suite.toml --list"
    )]
    Test(test::TestArgs),
    /// Compare two PNGs as `puppetry test` does (FLIP); exit 0 within thresholds, 1 not, 2
    /// unreadable or different sizes.
    #[command(
        after_help = "Example (fox.png from `puppetry render`'s second example):\n  puppetry diff tests/render/golden/fox-walk@0.3.png fox.png --out heat.png --mean 0.01 --p99 0.05"
    )]
    Diff(test::DiffArgs),
    /// Bake FK + script + IK into a plain glTF animation (same meshes, skins, materials).
    #[command(
        after_help = "Example:\n  puppetry bake --script assets/scripts/hand-circle.rhai --fps 30 --range 0..2 -o baked.glb\n  puppetry pose baked.glb --clip baked --time 0.5 --json"
    )]
    Bake(bake::BakeArgs),
    /// Play one model's clip on another's skeleton (humanoid bones matched by name or a
    /// map file, rest poses compensated, root scaled by leg length, feet kept planted) and
    /// write the target's meshes and skins with the new clip.
    #[command(
        after_help = "Examples:\n  puppetry retarget --clip Walk --onto ../shared/models/RobotExpressive/RobotExpressive.glb -o robot-walk.glb\n  puppetry retarget --clip Walk --onto ../shared/models/CesiumMan/CesiumMan.glb --map assets/retarget/cesiumman.toml --root-motion in-place -o cesium-walk.glb"
    )]
    Retarget(retarget::RetargetArgs),
    /// Open the interactive previewer: play and scrub clips, inspect the joint hierarchy,
    /// drag IK targets, reload models and scripts live.
    #[command(
        after_help = "Examples:\n  puppetry view ../shared/models/Fox/Fox.glb --clip Walk\n  puppetry view --script assets/scripts/hand-circle.rhai\n  puppetry view ../shared/models/Fox/Fox.glb --clip 0 --time 1 --size 256x256 --floor off --screenshot out.png --after-frames 3"
    )]
    View(view::ViewArgs),
    /// Lint a rig: weights, inverse bind matrices, joint scale, skin roots, keys, morph
    /// targets and (with --rig) joint limits. Exit 0 clean, 1 errors (with --strict: any
    /// finding), 2 unreadable.
    #[command(
        after_help = "Examples:\n  puppetry check ../shared/models/Fox/Fox.glb\n  puppetry check ../shared/models/greenman/greenman.glb --format sarif\n  puppetry check ../shared/models/SimpleSkin/SimpleSkin.gltf --json --strict"
    )]
    Check(check::CheckArgs),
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
        Command::Retarget(args) => retarget::run(args),
        Command::View(args) => view::run(args),
        Command::Check(args) => check::run(args),
    }
}

#[cfg(test)]
mod tests {
    //! Every value of every enumerated option, through the real command-line parser (the
    //! `--floor on|off` class of bug: documented, tested below the parser, never parsed).
    use super::{Cli, Command};
    use clap::Parser;
    use puppetry_session::gpu::{Background, CameraPreset};
    use puppetry_session::ik::Solver;

    fn parse(args: &[&str]) -> Cli {
        let mut argv = vec!["puppetry"];
        argv.extend_from_slice(args);
        Cli::try_parse_from(&argv).unwrap_or_else(|e| panic!("{args:?}: {e}"))
    }

    fn render(extra: &[&str]) -> super::render::RenderArgs {
        let mut a = vec!["render", "-o", "x.png"];
        a.extend_from_slice(extra);
        match parse(&a).command {
            Command::Render(r) => r,
            other => panic!("{other:?}"),
        }
    }

    fn view(extra: &[&str]) -> super::view::ViewArgs {
        let mut a = vec!["view"];
        a.extend_from_slice(extra);
        match parse(&a).command {
            Command::View(v) => v,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn floor_on_and_off_parse_in_render_and_view() {
        assert!(render(&[]).render.floor.0, "default on");
        assert!(render(&["--floor", "on"]).render.floor.0);
        assert!(!render(&["--floor", "off"]).render.floor.0);
        assert!(!render(&["--floor=off"]).render.floor.0);
        assert!(!view(&["--floor", "off"]).render.floor.0);
        assert!(view(&["--floor", "on"]).render.floor.0);
        assert!(
            Cli::try_parse_from(["puppetry", "render", "-o", "x.png", "--floor", "maybe"]).is_err()
        );
    }

    #[test]
    fn every_overlay_item_parses() {
        for item in [
            "skeleton",
            "joints",
            "axes",
            "names",
            "targets",
            "bounds",
            "wireframe",
            "normals",
        ] {
            let l = render(&["--overlay", item]).render.overlay.0;
            let on = [
                l.skeleton,
                l.joints,
                l.axes,
                l.names,
                l.targets,
                l.bounds,
                l.wireframe,
                l.normals,
            ];
            assert_eq!(on.iter().filter(|b| **b).count(), 1, "{item}");
            assert_eq!(
                render(&["--overlay", item]).render.overlay.to_string(),
                item
            );
            assert_eq!(view(&["--overlay", item]).render.overlay.0, l);
        }
        let all = render(&["--overlay", "all"]).render.overlay.0;
        assert!(all.skeleton && all.normals && all.wireframe && all.names);
        assert!(render(&["--overlay", "none"]).render.overlay.0.is_none());
        assert!(
            render(&["--overlay", "skeleton,joints"])
                .render
                .overlay
                .0
                .joints
        );
        assert!(
            Cli::try_parse_from(["puppetry", "render", "-o", "x", "--overlay", "bones"]).is_err()
        );
    }

    #[test]
    fn every_check_format_parses_and_json_is_format_json() {
        use super::check::Format;
        let check = |extra: &[&str]| {
            let mut a = vec!["check", "m.glb"];
            a.extend_from_slice(extra);
            match parse(&a).command {
                Command::Check(c) => c,
                other => panic!("{other:?}"),
            }
        };
        assert_eq!(check(&[]).format, Format::Human, "default");
        for (name, format) in [
            ("human", Format::Human),
            ("json", Format::Json),
            ("sarif", Format::Sarif),
        ] {
            assert_eq!(check(&["--format", name]).format, format);
        }
        assert!(check(&["--json"]).json);
        assert!(check(&["--strict", "--rig", "r.toml"]).strict);
        assert!(Cli::try_parse_from(["puppetry", "check", "m.glb", "--format", "xml"]).is_err());
        assert!(
            Cli::try_parse_from(["puppetry", "check", "m.glb", "--json", "--format", "sarif"])
                .is_err()
        );
    }

    #[test]
    fn every_camera_preset_msaa_solver_and_adapter_parses() {
        for (name, preset) in [
            ("front", CameraPreset::Front),
            ("back", CameraPreset::Back),
            ("left", CameraPreset::Left),
            ("right", CameraPreset::Right),
            ("top", CameraPreset::Top),
            ("three-quarter", CameraPreset::ThreeQuarter),
        ] {
            assert_eq!(render(&["--camera", name]).render.camera.0, preset);
            assert_eq!(view(&["--camera", name]).render.camera.0, preset);
        }
        assert_eq!(render(&["--msaa", "1"]).render.msaa.samples(), 1);
        assert_eq!(render(&["--msaa", "4"]).render.msaa.samples(), 4);
        assert!(Cli::try_parse_from(["puppetry", "render", "-o", "x", "--msaa", "2"]).is_err());
        for (name, solver) in [
            ("two-bone", Solver::TwoBone),
            ("ccd", Solver::Ccd),
            ("fabrik", Solver::Fabrik),
            ("jt", Solver::JacobianTranspose),
            ("pinv", Solver::PseudoInverse),
            ("dls", Solver::DampedLeastSquares),
            ("sdls", Solver::SelectivelyDamped),
        ] {
            assert_eq!(render(&["--solver", name]).pose.solver.0, solver);
            assert_eq!(view(&["--solver", name]).pose.solver.0, solver);
            match parse(&["pose", "m.glb", "--solver", name]).command {
                Command::Pose(p) => assert_eq!(p.pose.solver.0, solver),
                other => panic!("{other:?}"),
            }
        }
        for a in ["auto", "vulkan", "gl", "llvmpipe"] {
            assert_eq!(render(&["--adapter", a]).render.adapter.to_string(), a);
        }
    }

    #[test]
    fn every_skinning_method_parses_in_pose_render_and_view() {
        use puppetry_session::rig::skinning::SkinningMethod;
        for (name, method) in [
            ("linear", SkinningMethod::Linear),
            ("dual-quaternion", SkinningMethod::DualQuaternion),
        ] {
            assert_eq!(render(&["--skinning", name]).pose.skinning.0, method);
            assert_eq!(view(&["--skinning", name]).pose.skinning.0, method);
            match parse(&["pose", "m.glb", "--skinning", name]).command {
                Command::Pose(p) => assert_eq!(p.pose.skinning.0, method),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(
            render(&[]).pose.skinning.0,
            SkinningMethod::Linear,
            "default"
        );
        for bad in ["dq", "Linear", "dual_quaternion", ""] {
            assert!(
                Cli::try_parse_from(["puppetry", "render", "-o", "x", "--skinning", bad]).is_err(),
                "{bad:?} accepted"
            );
        }
    }

    #[test]
    fn every_lights_rig_and_a_variant_parse_in_render_and_view() {
        use puppetry_session::gpu::LightRig;
        for (name, rig) in [
            ("studio", LightRig::Studio),
            ("scene", LightRig::Scene),
            ("none", LightRig::None),
        ] {
            assert_eq!(render(&["--lights", name]).render.lights.0, rig);
            assert_eq!(view(&["--lights", name]).render.lights.0, rig);
        }
        assert_eq!(render(&[]).render.lights.0, LightRig::Studio, "default");
        for bad in ["sun", "", "scene,none", "all"] {
            assert!(
                Cli::try_parse_from(["puppetry", "render", "-o", "x", "--lights", bad]).is_err(),
                "{bad:?} accepted"
            );
        }
        assert_eq!(
            render(&["--variant", "blue"]).render.variant.as_deref(),
            Some("blue")
        );
        assert_eq!(
            view(&["--variant", "red"]).render.variant.as_deref(),
            Some("red")
        );
        assert_eq!(render(&[]).render.variant, None);
        let long = "x".repeat(puppetry_session::spec::MAX_VARIANT_NAME_LEN + 1);
        for bad in ["", long.as_str()] {
            assert!(
                Cli::try_parse_from(["puppetry", "render", "-o", "x", "--variant", bad]).is_err(),
                "{} bytes accepted",
                bad.len()
            );
        }
    }

    #[test]
    fn every_tone_curve_shading_view_and_exposure_parses() {
        use puppetry_session::gpu::{ShadingView, ToneMapping};
        for (name, curve) in [
            ("narkowicz", ToneMapping::Narkowicz),
            ("aces", ToneMapping::Aces),
            ("neutral", ToneMapping::Neutral),
            ("agx", ToneMapping::Agx),
            ("none", ToneMapping::None),
        ] {
            assert_eq!(
                render(&["--tone-mapping", name]).render.tone_mapping.0,
                curve
            );
            assert_eq!(view(&["--tone-mapping", name]).render.tone_mapping.0, curve);
        }
        assert_eq!(render(&[]).render.tone_mapping.0, ToneMapping::Narkowicz);
        for (name, shading) in [
            ("lit", ShadingView::Lit),
            ("base-color", ShadingView::BaseColor),
            ("normals", ShadingView::Normals),
            ("tangents", ShadingView::Tangents),
            ("uv0", ShadingView::Uv0),
            ("metallic", ShadingView::Metallic),
            ("roughness", ShadingView::Roughness),
            ("occlusion", ShadingView::Occlusion),
            ("emissive", ShadingView::Emissive),
            ("influences", ShadingView::Influences),
            ("weight-errors", ShadingView::WeightErrors),
        ] {
            assert_eq!(render(&["--shading", name]).render.shading.view, shading);
            assert_eq!(view(&["--shading", name]).render.shading.view, shading);
        }
        for shading in [
            render(&["--shading", "weights=Bone.001"]).render.shading,
            view(&["--shading", "weights=Bone.001"]).render.shading,
        ] {
            assert_eq!(shading.view, ShadingView::Weights);
            assert_eq!(shading.joint.as_deref(), Some("Bone.001"));
        }
        for bad in ["weights", "weights=", "influences=3", "weight-errors=x"] {
            assert!(
                Cli::try_parse_from(["puppetry", "render", "-o", "x", "--shading", bad]).is_err(),
                "{bad}"
            );
        }
        assert_eq!(render(&[]).render.shading.view, ShadingView::Lit);
        assert_eq!(render(&[]).render.exposure.0, 1.0);
        assert_eq!(render(&["--exposure", "0.25"]).render.exposure.0, 0.25);
        assert_eq!(view(&["--exposure", "1024"]).render.exposure.0, 1024.0);
        for bad in ["0", "-2", "nan", "1024.5"] {
            assert!(
                Cli::try_parse_from(["puppetry", "render", "-o", "x", "--exposure", bad]).is_err(),
                "{bad}"
            );
        }
    }

    #[test]
    fn backgrounds_sizes_and_ik_settings_parse() {
        assert_eq!(
            render(&["--background", "transparent"]).render.background.0,
            Background::Transparent
        );
        assert_eq!(
            render(&["--background", "0.5,0.25,0,1"])
                .render
                .background
                .0,
            Background::Color([0.5, 0.25, 0.0, 1.0])
        );
        assert_eq!(
            render(&["--background", "#ff0000"]).render.background.0,
            Background::Color([1.0, 0.0, 0.0, 1.0])
        );
        let r = render(&["--size", "64x32"]).render.size;
        assert_eq!((r.width, r.height), (64, 32));
        assert_eq!(render(&[]).render.size.to_string(), "512x512");
        assert_eq!(view(&[]).render.size.to_string(), "512x512", "one default");
        assert!(
            Cli::try_parse_from(["puppetry", "render", "-o", "x", "--size", "9000x9000"]).is_err()
        );
        let p = render(&[
            "--ik",
            "A..B=1,2,3@0,0,0,1",
            "--ik-tolerance",
            "0.001",
            "--ik-iterations",
            "7",
            "--ik-weight",
            "0.5",
        ])
        .pose;
        assert_eq!(
            (p.ik_tolerance, p.ik_iterations, p.ik_weight),
            (0.001, 7, 0.5)
        );
        assert_eq!(p.ik[0].chain.to_string(), "A..B");
        let r = render(&[
            "--eye",
            "1,2,3",
            "--look-at",
            "0,1,0",
            "--up",
            "0,0,1",
            "--fov",
            "30",
        ]);
        assert_eq!(r.render.fov, Some(30.0));
        let r = render(&["--ortho", "2"]);
        assert_eq!(r.render.ortho, Some(2.0));
        assert!(
            Cli::try_parse_from([
                "puppetry", "render", "-o", "x", "--ortho", "2", "--fov", "3"
            ])
            .is_err()
        );
    }
}
