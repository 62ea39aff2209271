//! The lights-and-variants stage: `assets/stage.glb` is a fresh generation, and it reads
//! back with its lights on their nodes, its variants and their materials.

use puppetry_assets::{STAGE_PANEL_COLOR, STAGE_VARIANTS, lights_stage};
use puppetry_gltf::{ImportOptions, LightKind, export_glb, import_slice};
use std::path::Path;

const COMMITTED: &[u8] = include_bytes!("../../../assets/stage.glb");

#[test]
fn committed_stage_equals_a_fresh_generation() {
    let stage = lights_stage();
    let glb = export_glb(&stage, &stage.clips).expect("export");
    assert!(
        glb == COMMITTED,
        "assets/stage.glb is stale ({} bytes committed, {} generated): run \
         `cargo run -p puppetry-assets --bin gen-assets`",
        COMMITTED.len(),
        glb.len()
    );
}

#[test]
fn stage_reads_back_with_lights_and_variants() {
    let mut a = import_slice(
        COMMITTED,
        None,
        Path::new("stage.glb"),
        &ImportOptions::default(),
    )
    .expect("import");
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let kinds: Vec<&str> = a.lights.iter().map(|l| l.kind.name()).collect();
    assert_eq!(kinds, ["point", "spot", "directional"]);
    assert_eq!(a.lights[0].range, Some(6.0));
    assert_eq!(
        a.lights[1].kind,
        LightKind::Spot {
            inner_cone_angle: 0.25,
            outer_cone_angle: 0.5
        }
    );
    let placed: Vec<(&str, usize)> = a
        .light_instances
        .iter()
        .map(|l| (a.skeleton.name(l.joint), l.light))
        .collect();
    assert_eq!(placed, [("bulb", 0), ("spot", 1), ("sun", 2)]);
    assert_eq!(a.variants, ["red", "blue"]);
    let panel = |a: &puppetry_gltf::Asset| {
        let m = a.meshes[0].primitives[1].material.expect("material");
        a.materials[m].base_color
    };
    assert_eq!(panel(&a), STAGE_PANEL_COLOR);
    for (v, (name, color)) in STAGE_VARIANTS.iter().enumerate() {
        assert_eq!(a.variant_index(name), Some(v));
        a.apply_variant(Some(v));
        assert_eq!(panel(&a), *color, "{name}");
    }
    assert_eq!(a.clips[0].name, "sweep");
}

const BOARD: &[u8] = include_bytes!("../../../assets/materials.glb");

#[test]
fn committed_material_board_equals_a_fresh_generation_and_keeps_its_layers() {
    let board = puppetry_assets::material_board();
    let glb = export_glb(&board, &board.clips).expect("export");
    assert!(
        glb == BOARD,
        "assets/materials.glb is stale ({} bytes committed, {} generated): run \
         `cargo run -p puppetry-assets --bin gen-assets`",
        BOARD.len(),
        glb.len()
    );
    let a = import_slice(
        BOARD,
        None,
        Path::new("materials.glb"),
        &ImportOptions::default(),
    )
    .expect("import");
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let want = puppetry_assets::layer_materials();
    let names: Vec<&str> = a.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "plain",
            "clearcoat",
            "sheen",
            "specular",
            "ior",
            "iridescence",
            "anisotropy",
            "transmission",
            "volume"
        ]
    );
    for (got, want) in a.materials.iter().zip(&want) {
        assert_eq!(got.ior, want.ior, "{}", want.name);
        assert_eq!(got.specular, want.specular, "{}", want.name);
        assert_eq!(got.clearcoat, want.clearcoat, "{}", want.name);
        assert_eq!(got.sheen, want.sheen, "{}", want.name);
        assert_eq!(got.transmission, want.transmission, "{}", want.name);
        assert_eq!(got.volume, want.volume, "{}", want.name);
        assert_eq!(got.iridescence, want.iridescence, "{}", want.name);
        assert_eq!(got.anisotropy, want.anisotropy, "{}", want.name);
    }
}
