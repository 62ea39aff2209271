//! `puppetry render` against three.js r187's pictures (issue 14, "How it is measured"). Every
//! PNG in `tests/reference/threejs/images/` was rendered by `tools/threejs-reference/images.mjs`
//! (three.js in headless Chromium, WebGL2 on SwiftShader; see that folder's README), and
//! `manifest.json` beside them holds each case's exact camera, pose and settings. For each
//! case this test runs the real binary as a user types it:
//!
//! ```text
//! puppetry render MODEL -o OUT.png --size 256x256 --eye X,Y,Z --look-at X,Y,Z --up X,Y,Z
//!     --fov 30 --floor off --background transparent [--clip I --time T]
//!     basic:    --shading base-color
//!     standard: --tone-mapping aces --exposure 1
//!               --environment ../shared/environments/chinese_garden_1k.hdr --lights none
//! ```
//!
//! and measures, with `puppetry_regress::compare` (the suites' FLIP), the mean FLIP over the
//! foreground (pixels either image covers: alpha > 0) and the silhouette IoU of the two alpha
//! masks. Each case's mean FLIP must stay within its bound in [`BOUNDS`] and its IoU at or
//! above [`MIN_IOU`]. The `basic` bounds hold puppetry's base-colour view to three.js's
//! MeshBasicMaterial, never looser than the issue's 0.03; the `standard` bounds (image-based
//! lighting from the same HDR as three.js's PMREM) are **regression bounds** at the measured
//! value + 0.02, three of them within the issue's target of 0.10 — `docs/threejs-comparison.md`
//! has the table.
//!
//! Each case's contact sheet (puppetry | three.js | FLIP heat map, over grey) is written to
//! `$CARGO_TARGET_TMPDIR/threejs_images/`. Run with `-- --nocapture` for the table.
//! Needs a GPU adapter (lavapipe in CI) and FAILS without one.

use image::{Rgba, RgbaImage};
use puppetry_regress::{Thresholds, compare, read_png, side_by_side, write_png};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Per case: (name, largest accepted mean FLIP over the foreground). Measured on lavapipe
/// (Mesa llvmpipe, AMD EPYC Zen 3, AVX2): docs/threejs-comparison.md has the table. `basic`:
/// the measured value + 0.005, capped at [`BASIC_TARGET`]. `standard`: the measured value +
/// 0.02 (with `--environment`), a regression bound; the issue's target is 0.10.
const BOUNDS: &[(&str, f32)] = &[
    ("CesiumMan__basic", 0.025),
    ("CesiumMan__standard", 0.101),
    ("Fox__basic", 0.017),
    ("Fox__standard", 0.14),
    ("DamagedHelmet__basic", 0.03),
    ("DamagedHelmet__standard", 0.142),
    ("TextureTransformTest__basic", 0.010),
    ("TextureTransformTest__standard", 0.096),
    ("RecursiveSkeletons__basic", 0.016),
    ("RecursiveSkeletons__standard", 0.096),
    ("BrainStem__basic", 0.025),
    ("BrainStem__standard", 0.108),
    ("RobotExpressive__basic", 0.023),
    ("RobotExpressive__standard", 0.12),
    ("MorphStressTest__basic", 0.013),
    ("MorphStressTest__standard", 0.087),
    ("greenman__basic", 0.03),
    ("greenman__standard", 0.117),
    ("NegativeScaleTest__basic", 0.012),
    ("NegativeScaleTest__standard", 0.087),
    ("MaterialLayers__basic", 0.007),
    ("MaterialLayers__standard", 0.107),
];

/// The issue's target for `--shading base-color` against three.js `basic`: mean FLIP ≤ 0.03.
const BASIC_TARGET: f32 = 0.03;

/// Smallest accepted silhouette IoU, every case (measured: 0.993 and up).
const MIN_IOU: f32 = 0.99;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn images_dir() -> PathBuf {
    root().join("tests/reference/threejs/images")
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("threejs_images");
    std::fs::create_dir_all(&d).expect("create the output folder");
    d
}

fn vec3(v: &Value, what: &str) -> Result<String, String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what}: not 3 numbers: {v}"))?;
    let n: Vec<String> = a
        .iter()
        .map(|x| {
            x.as_f64()
                .map(|f| f.to_string())
                .ok_or_else(|| format!("{what}: not a number: {x}"))
        })
        .collect::<Result<_, _>>()?;
    Ok(n.join(","))
}

/// puppetry's command line for a manifest case, writing `out`.
fn arguments(case: &Value, out: &Path) -> Result<Vec<String>, String> {
    let model = case["model"].as_str().ok_or("case without \"model\"")?;
    let path = match case["model_root"].as_str() {
        Some("assets") => root().join("assets").join(model),
        _ => root().join("../shared/models").join(model),
    };
    let cam = &case["camera"];
    let size = format!(
        "{}x{}",
        case["width"].as_u64().ok_or("case without width")?,
        case["height"].as_u64().ok_or("case without height")?
    );
    let mut args: Vec<String> = vec![
        "render".into(),
        path.to_str().ok_or("model path is not UTF-8")?.into(),
        "-o".into(),
        out.to_str().ok_or("output path is not UTF-8")?.into(),
        "--size".into(),
        size,
        "--eye".into(),
        vec3(&cam["eye"], "camera.eye")?,
        "--look-at".into(),
        vec3(&cam["look_at"], "camera.look_at")?,
        "--up".into(),
        vec3(&cam["up"], "camera.up")?,
        "--fov".into(),
        cam["fov"].as_f64().ok_or("camera without fov")?.to_string(),
        "--floor".into(),
        "off".into(),
        "--background".into(),
        case["background"]
            .as_str()
            .ok_or("case without background")?
            .into(),
    ];
    if !case["clip"].is_null() {
        let index = case["clip"]["index"].as_u64().ok_or("clip without index")?;
        let time = case["time"].as_f64().ok_or("clip without time")?;
        args.extend([
            "--clip".into(),
            index.to_string(),
            "--time".into(),
            time.to_string(),
        ]);
    }
    match case["variant"].as_str() {
        Some("basic") => args.extend(["--shading".into(), "base-color".into()]),
        Some("standard") => {
            let tone = case["tone_mapping"].as_str().ok_or("no tone_mapping")?;
            let exposure = case["exposure"].as_f64().ok_or("no exposure")?;
            let environment = case["environment"].as_str().ok_or("no environment")?;
            let lights = case["lights"].as_str().ok_or("no lights")?;
            args.extend([
                "--tone-mapping".into(),
                tone.into(),
                "--exposure".into(),
                exposure.to_string(),
                "--environment".into(),
                format!("../shared/{environment}"),
                "--lights".into(),
                lights.into(),
            ]);
        }
        other => return Err(format!("unknown variant {other:?}")),
    }
    Ok(args)
}

/// Intersection over union of the two alpha > 0 masks (1 when both are empty).
fn silhouette_iou(a: &RgbaImage, b: &RgbaImage) -> f32 {
    let (mut inter, mut union) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p[3] > 0, q[3] > 0);
        inter += u64::from(x && y);
        union += u64::from(x || y);
    }
    if union == 0 {
        1.0
    } else {
        inter as f32 / union as f32
    }
}

/// `image` composited over mid grey, opaque (for looking at, not for measuring).
fn over_grey(image: &RgbaImage) -> RgbaImage {
    let mut out = image.clone();
    for p in out.pixels_mut() {
        let a = u32::from(p[3]);
        let mix = |c: u8| ((u32::from(c) * a + 128 * (255 - a) + 127) / 255) as u8;
        *p = Rgba([mix(p[0]), mix(p[1]), mix(p[2]), 255]);
    }
    out
}

struct Measured {
    name: String,
    flip: f32,
    iou: f32,
    pixels: u64,
}

fn run_case(case: &Value) -> Result<Measured, String> {
    let name = case["name"]
        .as_str()
        .ok_or("case without name")?
        .to_string();
    let image = case["image"].as_str().ok_or("case without image")?;
    let (reference, _) = read_png(&images_dir().join(image)).map_err(|e| e.to_string())?;
    let out = out_dir().join(format!("{name}__puppetry.png"));
    let args = arguments(case, &out)?;
    let run = Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(&args)
        .current_dir(root())
        .output()
        .map_err(|e| format!("run puppetry: {e}"))?;
    if !run.status.success() {
        return Err(format!(
            "puppetry {} failed ({}): {}",
            args.join(" "),
            run.status,
            String::from_utf8_lossy(&run.stderr)
        ));
    }
    let (ours, _) = read_png(&out).map_err(|e| e.to_string())?;
    let cmp = compare(&ours, &reference, Thresholds::default()).map_err(|e| e.to_string())?;
    let sheet = side_by_side(&over_grey(&ours), &over_grey(&reference), &cmp.heat_map());
    write_png(&out_dir().join(format!("{name}__sheet.png")), &sheet, &[])
        .map_err(|e| e.to_string())?;
    Ok(Measured {
        name,
        flip: cmp.foreground.mean,
        iou: silhouette_iou(&ours, &reference),
        pixels: cmp.foreground.pixels,
    })
}

#[test]
fn puppetry_matches_threejs_images_within_bounds() {
    let manifest: Value = serde_json::from_slice(
        &std::fs::read(images_dir().join("manifest.json")).expect("read manifest.json"),
    )
    .expect("manifest.json is JSON");
    assert!(
        manifest["three"].as_str() == Some("0.187.0"),
        "fixtures from three {} (expected 0.187.0)",
        manifest["three"]
    );
    for &(name, bound) in BOUNDS {
        assert!(
            !name.ends_with("__basic") || bound <= BASIC_TARGET,
            "{name}: bound {bound} is looser than the issue's {BASIC_TARGET}"
        );
    }
    let cases = manifest["cases"].as_array().expect("manifest cases");
    assert_eq!(
        cases.len(),
        BOUNDS.len(),
        "manifest and BOUNDS list different cases"
    );

    let results: Vec<Result<Measured, String>> = std::thread::scope(|s| {
        let half = cases.len().div_ceil(2);
        let handles: Vec<_> = cases
            .chunks(half)
            .map(|chunk| s.spawn(move || chunk.iter().map(run_case).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker thread"))
            .collect()
    });

    let mut table =
        String::from("| case | mean FLIP | IoU | pixels |\n| --- | --- | --- | --- |\n");
    let mut failures = Vec::new();
    for r in results {
        match r {
            Err(e) => failures.push(e),
            Ok(m) => {
                let _ = writeln!(
                    table,
                    "| {} | {:.4} | {:.4} | {} |",
                    m.name, m.flip, m.iou, m.pixels
                );
                match BOUNDS.iter().find(|(n, _)| *n == m.name) {
                    None => failures.push(format!("{}: no bound in BOUNDS", m.name)),
                    Some(&(_, max_flip)) if m.flip > max_flip => failures.push(format!(
                        "{}: mean FLIP {:.4} > bound {max_flip}",
                        m.name, m.flip
                    )),
                    Some(_) => {}
                }
                if m.iou < MIN_IOU {
                    failures.push(format!(
                        "{}: silhouette IoU {:.4} < {MIN_IOU}",
                        m.name, m.iou
                    ));
                }
            }
        }
    }
    println!("{table}");
    println!("contact sheets in {}", out_dir().display());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
