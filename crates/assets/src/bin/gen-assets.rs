//! Writes the built-in demo character (`assets/demo.glb`, `assets/demo.rig.toml`) and the
//! lights-and-variants stage (`assets/stage.glb`) and the material-layers board
//! (`assets/materials.glb`).
//!
//! Usage: `cargo run -p puppetry-assets --bin gen-assets [OUT_DIR]` (default: the
//! workspace's `assets/`). The output is deterministic; a test checks that the committed
//! files equal a fresh generation.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let dir = std::env::args_os().nth(1).map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")),
        PathBuf::from,
    );
    let asset = puppetry_assets::demo_character();
    let glb = match puppetry_gltf::export_glb(&asset, &asset.clips) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gen-assets: cannot export the demo character: {e}");
            return ExitCode::FAILURE;
        }
    };
    let stage = puppetry_assets::lights_stage();
    let stage_glb = match puppetry_gltf::export_glb(&stage, &stage.clips) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gen-assets: cannot export the stage: {e}");
            return ExitCode::FAILURE;
        }
    };
    let board = puppetry_assets::material_board();
    let board_glb = match puppetry_gltf::export_glb(&board, &board.clips) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gen-assets: cannot export the material board: {e}");
            return ExitCode::FAILURE;
        }
    };
    let rig = puppetry_assets::demo_rig_text();
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("gen-assets: cannot create {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    for (name, bytes) in [
        ("demo.glb", glb.as_slice()),
        ("demo.rig.toml", rig.as_bytes()),
        ("stage.glb", stage_glb.as_slice()),
        ("materials.glb", board_glb.as_slice()),
    ] {
        let path = dir.join(name);
        if let Err(e) = std::fs::write(&path, bytes) {
            eprintln!("gen-assets: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("wrote {} ({} bytes)", path.display(), bytes.len());
    }
    ExitCode::SUCCESS
}
