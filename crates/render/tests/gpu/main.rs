//! GPU tests, declared as data and run one after another on the main thread with one
//! shared device (`harness = false`). lavapipe 22.3 corrupts its heap when its device is
//! used from the short-lived threads the default test harness spawns per test.
//!
//! They need an adapter (lavapipe counts) and FAIL, never skip, without one. Arguments
//! that do not start with `-` filter cases by substring, as with the default harness.

mod common;
mod device;
mod images;
mod lights;
mod skinning;

use puppetry_render::{AdapterChoice, Gpu};
use std::panic::{AssertUnwindSafe, catch_unwind};

type Case = (&'static str, fn(&Gpu));

const CASES: &[Case] = &[
    (
        "device::adapter_info_is_filled",
        device::adapter_info_is_filled,
    ),
    (
        "device::clear_reads_back_unpadded",
        device::clear_reads_back_unpadded,
    ),
    (
        "skinning::gpu_skinning_matches_cpu_reference_on_every_shared_model",
        skinning::gpu_skinning_matches_cpu_reference_on_every_shared_model,
    ),
    (
        "skinning::gpu_dual_quaternion_skinning_matches_cpu_reference_on_every_shared_model",
        skinning::gpu_dual_quaternion_skinning_matches_cpu_reference_on_every_shared_model,
    ),
    ("images::cesium_man_walking", images::cesium_man_walking),
    ("images::cesium_man_overlay", images::cesium_man_overlay),
    ("images::fox_survey", images::fox_survey),
    (
        "images::brain_stem_left_ortho",
        images::brain_stem_left_ortho,
    ),
    (
        "images::damaged_helmet_textures",
        images::damaged_helmet_textures,
    ),
    ("images::morph_cube", images::morph_cube),
    ("images::negative_scale", images::negative_scale),
    ("images::texture_transform", images::texture_transform),
    (
        "images::transparent_background_without_floor",
        images::transparent_background_without_floor,
    ),
    (
        "images::msaa_4x_smooths_edges",
        images::msaa_4x_smooths_edges,
    ),
    (
        "images::same_render_twice_is_byte_identical",
        images::same_render_twice_is_byte_identical,
    ),
    (
        "images::shadow_map_follows_the_target",
        images::shadow_map_follows_the_target,
    ),
    (
        "images::alpha_modes_and_double_sided",
        images::alpha_modes_and_double_sided,
    ),
    (
        "images::mirrored_node_flips_winding",
        images::mirrored_node_flips_winding,
    ),
    (
        "lights::point_light_falls_off_with_inverse_square_and_range",
        lights::point_light_falls_off_with_inverse_square_and_range,
    ),
    (
        "lights::spot_cone_edge_lands_where_the_angle_says",
        lights::spot_cone_edge_lands_where_the_angle_says,
    ),
    (
        "lights::directional_light_follows_n_dot_l_on_a_tilted_quad",
        lights::directional_light_follows_n_dot_l_on_a_tilted_quad,
    ),
    (
        "lights::studio_ignores_file_lights_and_none_is_ambient_only",
        lights::studio_ignores_file_lights_and_none_is_ambient_only,
    ),
    ("lights::scene_lights_golden", lights::scene_lights_golden),
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--list") {
        for (name, _) in CASES {
            println!("{name}: test");
        }
        return;
    }
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let selected: Vec<&Case> = CASES
        .iter()
        .filter(|(name, _)| filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str())))
        .collect();
    println!("\nrunning {} GPU tests", selected.len());
    let gpu = match Gpu::new(&AdapterChoice::Auto) {
        Ok(gpu) => gpu,
        Err(e) => {
            eprintln!("GPU tests FAILED: {e}");
            std::process::exit(1);
        }
    };
    println!("adapter: {}", gpu.info);
    let mut failed = Vec::new();
    for (name, case) in selected.iter().copied() {
        let start = std::time::Instant::now();
        match catch_unwind(AssertUnwindSafe(|| case(&gpu))) {
            Ok(()) => println!("test {name} ... ok ({:.2?})", start.elapsed()),
            Err(_) => {
                println!("test {name} ... FAILED");
                failed.push(*name);
            }
        }
    }
    let passed = selected.len() - failed.len();
    if failed.is_empty() {
        println!("\ntest result: ok. {passed} passed; 0 failed");
    } else {
        println!(
            "\nfailures:\n    {}\n\ntest result: FAILED. {passed} passed; {} failed",
            failed.join("\n    "),
            failed.len()
        );
        std::process::exit(101);
    }
}
