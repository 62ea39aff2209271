//! `puppetry`: animate, solve and render rigged glTF characters from the command line.

use clap::Parser;
use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    quiet_mesa_device_select();
    let args = cli::Cli::parse();
    cli::init_logging(args.verbose);
    match cli::run(args) {
        Ok(code) => code,
        Err(err) => {
            // Library errors put their cause's text in their own message; print each cause
            // only where it adds something.
            let mut shown = err.to_string();
            eprintln!("error: {shown}");
            for cause in err.chain().skip(1) {
                let text = cause.to_string();
                if !shown.contains(&text) {
                    eprintln!("  caused by: {text}");
                    shown = text;
                }
            }
            ExitCode::from(cli::exit_code_of(&err))
        }
    }
}

/// Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` asks Wayland for the default
/// GPU on every instance, and without `XDG_RUNTIME_DIR` (any headless machine) libwayland
/// prints "error: XDG_RUNTIME_DIR is invalid…" twice per run. puppetry ranks adapters
/// itself (`--adapter` to choose), so the layer adds nothing here: it is disabled, unless
/// the user steers it (`MESA_VK_DEVICE_SELECT`) or has decided already (`NODEVICE_SELECT`).
fn quiet_mesa_device_select() {
    if std::env::var_os("MESA_VK_DEVICE_SELECT").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: called first thing in `main`, before any thread exists, so nothing can
        // read the environment concurrently.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}
