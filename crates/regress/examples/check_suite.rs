//! Loads a suite file and prints its shots, or the error with its line:
//! `cargo run -p puppetry-regress --example check_suite -- SUITE.toml`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(path) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: check_suite SUITE.toml");
        return ExitCode::from(2);
    };
    match puppetry_regress::Suite::<toml::Table>::load(&path) {
        Ok(suite) => {
            for case in &suite.cases {
                for &t in &case.times {
                    println!(
                        "{} -> {}",
                        case.shot_id(t),
                        suite.golden_path(case, t).display()
                    );
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
