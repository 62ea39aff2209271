//! Imports one glTF/GLB file and prints what it holds, how long it took and (on Linux) the
//! process's resident memory after the import and at its peak, for measuring the importer
//! alone (or run it under `/usr/bin/time -v`):
//!
//! ```sh
//! cargo run --release -p puppetry-gltf --example import_stats -- model.glb
//! ```

use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let Some(path) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: import_stats FILE");
        std::process::exit(2);
    };
    let start = Instant::now();
    match puppetry_gltf::import(&path, &puppetry_gltf::ImportOptions::default()) {
        Ok(a) => {
            let pixels: u64 = a
                .images
                .iter()
                .map(|i| u64::from(i.width) * u64::from(i.height))
                .sum();
            println!(
                "{}: {:.3} s; {} nodes in the scene, {} meshes, {} skins, {} clips, {} images ({pixels} pixels)",
                path.display(),
                start.elapsed().as_secs_f64(),
                a.skeleton.len(),
                a.meshes.len(),
                a.skins.len(),
                a.clips.len(),
                a.images.len(),
            );
            if let Ok(status) = std::fs::read_to_string("/proc/self/status") {
                let field = |name: &str| {
                    status
                        .lines()
                        .find(|l| l.starts_with(name))
                        .and_then(|l| l.split_whitespace().nth(1))
                        .and_then(|kb| kb.parse::<u64>().ok())
                        .map_or_else(|| "?".to_owned(), |kb| format!("{} MiB", kb / 1024))
                };
                println!(
                    "  resident after the import {} (the Asset and heap the allocator kept), at the peak {}",
                    field("VmRSS:"),
                    field("VmHWM:")
                );
            }
            for i in &a.images {
                println!("  image {:?}: {}×{}", i.name, i.width, i.height);
            }
            for w in &a.warnings {
                println!("  warning: {w}");
            }
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
