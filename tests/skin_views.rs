//! The skin shading views (issue 15, "Seeing the skin"): `--shading weights=JOINT`,
//! `influences` and `weight-errors` through the command line and suites, on a skinned row of
//! unit squares these tests build with known JOINTS_n/WEIGHTS_n (every corner of a square
//! the same, so a square is one flat colour, or a known ramp), seen head-on by an
//! orthographic camera, 16 pixels per metre, below the legend in the top-left corner; and
//! lavapipe goldens of each view on a shared model (CesiumMan) through a suite. These tests
//! need a GPU adapter and FAIL when there is none (install lavapipe: `apt-get install -y
//! mesa-vulkan-drivers`).

use puppetry_session::gpu::{WEIGHT_ERROR_COLOR, WEIGHT_OK_COLOR, influence_color, weight_color};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Pixels per metre (and per square side).
const BLOCK: u32 = 16;
/// Image size: 8 × 4 metres.
const W: u32 = 128;
const H: u32 = 64;
/// The squares' centre row: the camera looks at y = 0.75, so y = 0 is 12 px below the
/// middle, clear of the legend (which ends 34 px down).
const ROW: u32 = H / 2 + 12;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run puppetry")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-skinviews-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Skin joint slots of the test model: 0 "Root", 1 "Arm", 2 "Hand" (nodes 0, 1, 2); node 3
/// "Extra" is in no skin, node 4 draws the mesh.
const ROOT: u16 = 0;
const ARM: u16 = 1;
const HAND: u16 = 2;

/// One square: its influences, as (skin joint, weight) slots, at its left and right corners
/// (4 per JOINTS_n set; more than 4 adds JOINTS_1/WEIGHTS_1).
#[derive(Clone)]
struct Square {
    left: Vec<(u16, f32)>,
    right: Vec<(u16, f32)>,
}

fn flat(slots: &[(u16, f32)]) -> Square {
    Square {
        left: slots.to_vec(),
        right: slots.to_vec(),
    }
}

/// Writes `skinned.gltf` + `.bin` into `dir`: square i spans x ∈ [i − 3, i − 2],
/// y ∈ [−0.5, 0.5] at z = 0, one primitive each, skinned by joints at the origin with
/// identity inverse binds (the rest pose leaves every vertex where it is).
fn write_model(dir: &Path, squares: &[Square]) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors) = (Vec::<Value>::new(), Vec::<Value>::new());
    let mut add =
        |bytes: &[u8], count: usize, kind: &str, component: u32, minmax: Option<Value>| {
            let offset = bin.len();
            bin.extend_from_slice(bytes);
            while !bin.len().is_multiple_of(4) {
                bin.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
            let mut a = json!({"bufferView": views.len() - 1, "componentType": component,
                           "count": count, "type": kind});
            if let Some(Value::Array(mm)) = minmax {
                a["min"] = mm[0].clone();
                a["max"] = mm[1].clone();
            }
            accessors.push(a);
            accessors.len() - 1
        };
    let floats = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|f| f.to_le_bytes()).collect() };
    let identity: Vec<f32> = (0..3)
        .flat_map(|_| {
            [
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ]
        })
        .collect();
    let ibm = add(&floats(&identity), 3, "MAT4", 5126, None);
    let mut primitives = Vec::new();
    for (i, s) in squares.iter().enumerate() {
        let x0 = i as f32 - 3.0;
        let x1 = x0 + 1.0;
        let pos = [x0, -0.5, 0.0, x1, -0.5, 0.0, x1, 0.5, 0.0, x0, 0.5, 0.0];
        let mut attributes = serde_json::Map::new();
        let p = add(
            &floats(&pos),
            4,
            "VEC3",
            5126,
            Some(json!([[x0, -0.5, 0.0], [x1, 0.5, 0.0]])),
        );
        attributes.insert("POSITION".into(), json!(p));
        let sets = s.left.len().max(s.right.len()).div_ceil(4).max(1);
        for set in 0..sets {
            let (mut joints, mut weights) = (Vec::new(), Vec::new());
            // Corners 0 and 3 are on the left (x0), 1 and 2 on the right.
            for corner in [&s.left, &s.right, &s.right, &s.left] {
                for k in 0..4 {
                    let (j, w) = corner.get(set * 4 + k).copied().unwrap_or((0, 0.0));
                    joints.extend_from_slice(&j.to_le_bytes());
                    weights.push(w);
                }
            }
            let ja = add(&joints, 4, "VEC4", 5123, None);
            let wa = add(&floats(&weights), 4, "VEC4", 5126, None);
            attributes.insert(format!("JOINTS_{set}"), json!(ja));
            attributes.insert(format!("WEIGHTS_{set}"), json!(wa));
        }
        let idx: Vec<u8> = [0u16, 1, 2, 0, 2, 3]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let indices = add(&idx, 6, "SCALAR", 5123, None);
        primitives.push(json!({"attributes": attributes, "indices": indices}));
    }
    std::fs::write(dir.join("skinned.bin"), &bin).expect("bin");
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 3, 4]}],
        "nodes": [
            {"name": "Root", "children": [1]},
            {"name": "Arm", "children": [2]},
            {"name": "Hand"},
            {"name": "Extra"},
            {"name": "Body", "mesh": 0, "skin": 0},
        ],
        "skins": [{"joints": [0, 1, 2], "inverseBindMatrices": ibm}],
        "meshes": [{"primitives": primitives}],
        "buffers": [{"uri": "skinned.bin", "byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors,
    });
    let path = dir.join("skinned.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).expect("json")).expect("gltf");
    path
}

/// Renders the model with `--shading VIEW` (black background, no floor) into `dir`.
fn render(dir: &Path, model: &Path, shading: &str) -> image::RgbaImage {
    let out = dir.join(format!("{}.png", shading.replace(['/', '='], "-")));
    let size = format!("{W}x{H}");
    let args = [
        "render",
        model.to_str().expect("utf-8"),
        "--size",
        &size,
        "--eye",
        "0,0.75,5",
        "--look-at",
        "0,0.75,0",
        "--ortho",
        "4",
        "--floor",
        "off",
        "--background",
        "0,0,0",
        "--shading",
        shading,
        "-o",
        out.to_str().expect("utf-8"),
    ];
    let o = puppetry(&args);
    assert!(
        o.status.success(),
        "puppetry {args:?} failed ({:?}):\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    puppetry_regress::read_png(&out).expect("read render").0
}

/// The pixel at column `x` of square `i` (0..16 from its left edge), on the squares' row.
fn at(img: &image::RgbaImage, i: u32, x: u32) -> [u8; 4] {
    img.get_pixel(BLOCK + i * BLOCK + x, ROW).0
}

fn bytes(c: [f32; 3]) -> [u8; 3] {
    c.map(|v| (v * 255.0).round() as u8)
}

fn assert_near(got: [u8; 4], want: [u8; 3], tolerance: u8, what: &str) {
    let ok = (0..3).all(|c| got[c].abs_diff(want[c]) <= tolerance) && got[3] == 255;
    assert!(ok, "{what}: got {got:?}, want {want:?} ± {tolerance}");
}

#[test]
fn weights_view_shows_the_joints_weight_per_vertex_on_the_scale_with_a_legend() {
    let d = temp("weights");
    let model = write_model(
        &d,
        &[
            flat(&[(ARM, 1.0)]),
            flat(&[(ROOT, 1.0)]),
            flat(&[(ROOT, 0.5), (ARM, 0.5)]),
            flat(&[(ARM, 0.25), (HAND, 0.75)]),
            // A ramp: weight 0 on the left corners, 1 on the right ones.
            Square {
                left: vec![(ROOT, 1.0)],
                right: vec![(ARM, 1.0)],
            },
            // The same joint in two slots counts twice.
            flat(&[(ARM, 0.375), (ARM, 0.375), (HAND, 0.25)]),
        ],
    );
    let img = render(&d, &model, "weights=Arm");
    for (i, w) in [(0, 1.0), (1, 0.0), (2, 0.5), (3, 0.25), (5, 0.75)] {
        assert_near(
            at(&img, i, 8),
            bytes(weight_color(w)),
            1,
            &format!("square {i} (weight {w})"),
        );
    }
    // Interpolated across the face: pixel j's centre is (j + 0.5) / 16 of the way across.
    for j in [1, 4, 7, 10, 14] {
        let w = (j as f32 + 0.5) / 16.0;
        assert_near(
            at(&img, 4, j),
            bytes(weight_color(w)),
            3,
            &format!("ramp pixel {j} (weight {w})"),
        );
    }
    // The legend: the bar's ends are the scale's ends (bottom 0, top 1), over the
    // background; the joint's name in white above it.
    let start = img.get_pixel(5, 16).0;
    assert_near(start, bytes(weight_color(0.0)), 1, "bar start");
    let end = img.get_pixel(98, 16).0;
    assert_near(end, bytes(weight_color(1.0)), 1, "bar end");
    let white = (4..30)
        .flat_map(|x| (4..12).map(move |y| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0 == [255, 255, 255, 255])
        .count();
    assert!(
        white > 10,
        "no joint name in the legend ({white} white pixels)"
    );

    // The same joint by node index, and case-insensitive view names, give the same bytes.
    assert_eq!(
        render(&d, &model, "weights=1"),
        img,
        "weights=1 differs from weights=Arm"
    );
    // Another joint: the first square is 0 now, the second 1.
    let root = render(&d, &model, "weights=Root");
    assert_near(
        at(&root, 0, 8),
        bytes(weight_color(0.0)),
        1,
        "Root on square 0",
    );
    assert_near(
        at(&root, 1, 8),
        bytes(weight_color(1.0)),
        1,
        "Root on square 1",
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn influences_view_counts_non_zero_weights_over_both_sets() {
    let d = temp("influences");
    let model = write_model(
        &d,
        &[
            flat(&[(ARM, 1.0)]),
            flat(&[(ROOT, 0.5), (ARM, 0.0), (HAND, 0.5)]),
            flat(&[(ROOT, 0.25), (ARM, 0.25), (HAND, 0.5)]),
            flat(&[(ROOT, 0.25), (ARM, 0.25), (HAND, 0.25), (ARM, 0.25)]),
            // JOINTS_1/WEIGHTS_1: six influences.
            flat(&[
                (ROOT, 0.125),
                (ARM, 0.125),
                (HAND, 0.125),
                (ROOT, 0.125),
                (ARM, 0.25),
                (HAND, 0.25),
            ]),
        ],
    );
    let img = render(&d, &model, "influences");
    for (i, n) in [(0, 1), (1, 2), (2, 3), (3, 4), (4, 6)] {
        assert_near(
            at(&img, i, 8),
            bytes(influence_color(n)),
            1,
            &format!("square {i} ({n} influences)"),
        );
    }
    // The legend's swatches run 0..=6 (the model's most), 9 px apart from x = 4.
    for n in 0..=6u32 {
        let px = img.get_pixel(4 + n * 9 + 4, 16).0;
        assert_near(px, bytes(influence_color(n)), 1, &format!("swatch {n}"));
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn weight_errors_view_marks_bad_vertices_red_and_nothing_else() {
    let d = temp("errors");
    let squares = [
        flat(&[(ARM, 1.0)]),                 // good
        flat(&[(ARM, 0.5)]),                 // sums to 0.5
        flat(&[(ROOT, 1.5), (ARM, -0.5)]),   // negative weight
        flat(&[(ROOT, 0.9995)]),             // within 1e-3
        flat(&[(ROOT, 0.0)]),                // no influence at all
        flat(&[(ROOT, 0.25), (HAND, 0.75)]), // good
    ];
    let bad = [false, true, true, false, true, false];
    let model = write_model(&d, &squares);
    let img = render(&d, &model, "weight-errors");
    let red = bytes(WEIGHT_ERROR_COLOR);
    let grey = bytes(WEIGHT_OK_COLOR);
    for (i, &b) in bad.iter().enumerate() {
        // Every pixel of the square, not only its centre.
        for x in 0..BLOCK {
            for y in ROW - 7..=ROW + 7 {
                let px = img.get_pixel(BLOCK + i as u32 * BLOCK + x, y).0;
                assert_near(
                    px,
                    if b { red } else { grey },
                    0,
                    &format!("square {i} at {x},{y}"),
                );
            }
        }
    }
    // Red nowhere else: outside the squares only the background, and the legend's box in
    // the top-left corner (ending 36 px down).
    for y in 0..H {
        for x in 0..W {
            let px = img.get_pixel(x, y).0;
            let in_squares = (BLOCK..BLOCK * 7).contains(&x) && (ROW - 8..ROW + 8).contains(&y);
            let in_legend = x < 112 && y < 38;
            if !in_squares && !in_legend {
                assert_eq!(px, [0, 0, 0, 255], "pixel {x},{y} outside the model");
            }
        }
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn bad_weight_requests_exit_2_naming_the_model_and_close_names() {
    let d = temp("bad");
    let model = write_model(&d, &[flat(&[(ARM, 1.0)])]);
    let m = model.to_str().expect("utf-8");
    let out = d.join("x.png");
    let o = out.to_str().expect("utf-8");
    for (value, says) in [
        ("weights=Amr", "did you mean \"Arm\"?"),
        ("weights=Amr", "skinned.gltf"),
        ("weights=Amr", "\"Root\", \"Arm\", \"Hand\""),
        ("weights=Extra", "in no skin"),
        ("weights=99", "no joint \"99\""),
        ("weights", "needs a joint"),
        ("weights=", "needs a joint"),
        ("influences=Arm", "takes no argument"),
        ("weight-error", "weights=JOINT, influences, weight-errors"),
    ] {
        let r = puppetry(&["render", m, "--size", "8x8", "--shading", value, "-o", o]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{value}: {err}");
        assert!(err.contains(says), "{value}: want {says:?} in:\n{err}");
        assert!(!err.contains("panicked"), "{value}: {err}");
        assert!(!out.exists(), "{value}: wrote an image");
    }
    let long = format!("weights={}", "x".repeat(2000));
    let r = puppetry(&["render", m, "--size", "8x8", "--shading", &long, "-o", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("at most 1024"));
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn suite_shading_key_matches_the_lavapipe_goldens_on_cesiumman() {
    let out_dir = temp("suite");
    let out = puppetry(&[
        "test",
        "tests/skin-views/suite.toml",
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "suite failed:\n{err}");
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["passed"].as_u64(), Some(4), "{summary}");
    // The goldens are what the views say: the weight-errors golden of a clean model has no
    // red outside its legend, the influences golden shows CesiumMan's 1 to 4 influences.
    let golden = |name: &str| {
        puppetry_regress::read_png(&root().join(format!("tests/skin-views/golden/{name}@0.5.png")))
            .expect("golden")
            .0
    };
    let errors = golden("cesiumman-weight-errors");
    let red = bytes(WEIGHT_ERROR_COLOR);
    let grey = bytes(WEIGHT_OK_COLOR);
    let (mut reds, mut greys) = (0, 0);
    for (x, y, px) in errors.enumerate_pixels() {
        if x < 112 && y < 38 {
            continue; // the legend
        }
        reds += usize::from(px.0[..3] == red);
        greys += usize::from(px.0[..3] == grey);
    }
    assert_eq!(reds, 0, "CesiumMan's weights are normalised");
    assert!(greys > 1000, "{greys} grey pixels");
    let influences = golden("cesiumman-influences");
    let counts: Vec<usize> = (0..=4u32)
        .map(|n| {
            let c = bytes(influence_color(n));
            influences
                .enumerate_pixels()
                .filter(|(x, y, px)| !(*x < 112 && *y < 38) && px.0[..3] == c)
                .count()
        })
        .collect();
    // CesiumMan's vertices have 1 to 4 influences (lavapipe, front view at 0.5 s: 32, 183,
    // 452 and 837 pixels), none has none.
    assert_eq!(counts[0], 0, "{counts:?}");
    assert!(counts[1..].iter().all(|&c| c > 20), "{counts:?}");
    std::fs::remove_dir_all(out_dir).ok();
}

/// Renders with `extra` arguments (the test view: black, no floor, head-on) to `name`.
fn render_args(dir: &Path, model: &Path, name: &str, extra: &[&str]) -> (Output, PathBuf) {
    let out = dir.join(name);
    let size = format!("{W}x{H}");
    let mut args = vec![
        "render",
        model.to_str().expect("utf-8"),
        "--size",
        &size,
        "--eye",
        "0,0.75,5",
        "--look-at",
        "0,0.75,0",
        "--ortho",
        "4",
        "--floor",
        "off",
        "--background",
        "0,0,0",
        "-o",
        out.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    (puppetry(&args), out)
}

#[test]
fn compare_puts_both_values_side_by_side_labelled() {
    let d = temp("compare");
    let model = write_model(
        &d,
        &[
            flat(&[(ARM, 1.0)]),
            flat(&[(ARM, 0.5)]),
            flat(&[(ROOT, 0.5), (HAND, 0.5)]),
        ],
    );
    let (o, sheet) = render_args(
        &d,
        &model,
        "sheet.png",
        &["--compare", "shading=weight-errors,weights=Arm"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sheet = puppetry_regress::read_png(&sheet).expect("sheet").0;
    assert_eq!(sheet.dimensions(), (2 * W, H));
    let errors = render(&d, &model, "weight-errors");
    let weights = render(&d, &model, "weights=Arm");
    // Each panel is the single render, but for its label in the bottom-left corner.
    let label_top = H - 12;
    for (panel, want) in [(0, &errors), (1, &weights)] {
        for y in 0..label_top {
            for x in 0..W {
                assert_eq!(
                    sheet.get_pixel(panel * W + x, y),
                    want.get_pixel(x, y),
                    "panel {panel} pixel {x},{y}"
                );
            }
        }
        let white = (label_top..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .filter(|&(x, y)| sheet.get_pixel(panel * W + x, y).0 == [255, 255, 255, 255])
            .count();
        assert!(white > 30, "panel {panel}: no label ({white} white pixels)");
    }
    // The labels say which value each panel shows: they differ.
    let label_differs = (label_top..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .any(|(x, y)| sheet.get_pixel(x, y) != sheet.get_pixel(W + x, y));
    assert!(label_differs, "both panels carry the same label");

    // Skinning on CesiumMan: two panels, one framing, different pictures.
    let cesium = "../shared/models/CesiumMan/CesiumMan.glb";
    let out = d.join("skinning.png");
    let o = puppetry(&[
        "render",
        cesium,
        "--clip",
        "0",
        "--time",
        "0.5",
        "--size",
        "96x96",
        "--compare",
        "skinning=linear,dual-quaternion",
        "-o",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = puppetry_regress::read_png(&out).expect("sheet").0;
    assert_eq!(img.dimensions(), (192, 96));
    let differing = (0..84)
        .flat_map(|y| (0..96).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y) != img.get_pixel(96 + x, y))
        .count();
    assert!(
        differing > 0,
        "linear and dual-quaternion panels are identical"
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn bad_compare_requests_exit_2_with_the_rule() {
    let d = temp("compare-bad");
    let model = write_model(&d, &[flat(&[(ARM, 1.0)])]);
    for (extra, says) in [
        (
            vec!["--compare", "size=8x8,16x16"],
            "not an option --compare takes",
        ),
        (
            vec!["--compare", "wobble=1,2"],
            "not an option --compare takes",
        ),
        (vec!["--compare", "skinning=linear"], "expected two values"),
        (vec!["--compare", "skinning=a,b,c"], "expected two values"),
        (vec!["--compare", "skinning"], "expected OPTION=A,B"),
        (vec!["--compare", "skinning=linear,wobbly"], "bad skinning"),
        (
            vec!["--compare", "shading=lit,weights=Nope"],
            "no joint \"Nope\"",
        ),
        (
            vec![
                "--compare",
                "skinning=linear,dual-quaternion",
                "--skinning",
                "linear",
            ],
            "both given",
        ),
        (
            vec!["--compare", "exposure=1,2", "--frames", "0..2"],
            "cannot be used with",
        ),
    ] {
        let (o, out) = render_args(&d, &model, "bad.png", &extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: want {says:?} in:\n{err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}: wrote an image");
    }
    let (o, _) = render_args(&d, &model, "x.gif", &["--compare", "exposure=1,2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("writes one PNG"));
    std::fs::remove_dir_all(d).ok();
}

/// A rigid (unskinned) mesh moves with its node alone: `weights=NODE` shows it at weight 1
/// (and another node's view at 0), `influences` one influence. BoxAnimated: node 3 draws the
/// outer box, node 2 the inner one (hidden inside it).
#[test]
fn rigid_meshes_weigh_1_on_their_own_node() {
    let model = root().join("../shared/models/BoxAnimated/BoxAnimated.glb");
    let d = temp("rigid");
    let centre = |shading: &str| {
        let img = render(&d, &model, shading);
        img.get_pixel(W / 2, H / 2 + 8).0
    };
    assert_near(
        centre("weights=3"),
        bytes(weight_color(1.0)),
        2,
        "its own node",
    );
    assert_near(
        centre("weights=2"),
        bytes(weight_color(0.0)),
        2,
        "another node",
    );
    assert_near(
        centre("influences"),
        bytes(influence_color(1)),
        2,
        "one influence",
    );
}
