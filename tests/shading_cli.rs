//! `--tone-mapping`, `--exposure` and `--shading` through the command line (issue 14), on
//! flat models these tests build: a row of unit squares facing +Z, one material each, seen
//! head-on by an orthographic camera one metre high, so every square is a 16-pixel block of
//! one colour whose value follows from its material in closed form. These tests need a GPU
//! adapter and FAIL when there is none (install lavapipe: `apt-get install -y
//! mesa-vulkan-drivers`).
//!
//! The tone curves are checked twice: a CPU copy of three.js r187's formulas (below, used
//! only here) against a table computed independently from the same formulas
//! (`tools/tone-curves/reference.py`), and the shader against the CPU copy through renders of
//! known radiance (`KHR_materials_unlit` squares: radiance = base colour × exposure).

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Pixels per square side.
const BLOCK: u32 = 16;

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
    let d = std::env::temp_dir().join(format!("puppetry-shading-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// One square of the row: its material and per-vertex attributes (the same at all four
/// corners, so interpolation changes nothing).
#[derive(Clone)]
struct Square {
    base_color: [f32; 4],
    unlit: bool,
    normal: Option<[f32; 3]>,
    tangent: Option<[f32; 4]>,
    uv: [f32; 2],
    vertex_color: Option<[f32; 4]>,
    metallic: f32,
    roughness: f32,
    emissive: [f32; 3],
    /// `OPAQUE`, `MASK` (cutoff 0.5) or `BLEND`.
    alpha_mode: &'static str,
    /// Base colour texture (the 2×1 image [`TEXELS`]), with this KHR_texture_transform
    /// offset.
    texture: Option<[f32; 2]>,
}

impl Default for Square {
    fn default() -> Self {
        Self {
            base_color: [1.0; 4],
            unlit: false,
            normal: Some([0.0, 0.0, 1.0]),
            tangent: None,
            uv: [0.25, 0.5],
            vertex_color: None,
            metallic: 0.0,
            roughness: 0.5,
            emissive: [0.0; 3],
            alpha_mode: "OPAQUE",
            texture: None,
        }
    }
}

/// The base colour texture's two texels (sRGB bytes): u < 0.5 and u ≥ 0.5.
const TEXELS: [[u8; 4]; 2] = [[255, 128, 0, 255], [0, 64, 255, 255]];

/// Writes `squares.gltf` (+ `.bin`, + `texture.png`) into `dir`: square i spans
/// x ∈ [i − n/2, i + 1 − n/2], y ∈ [−0.5, 0.5] at z = 0.
fn write_squares(dir: &Path, squares: &[Square]) -> PathBuf {
    let n = squares.len() as f32;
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
    let mut primitives = Vec::new();
    let mut materials = Vec::new();
    let mut unlit_used = false;
    let mut transform_used = false;
    for (i, s) in squares.iter().enumerate() {
        let x0 = i as f32 - n / 2.0;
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
        if let Some(nrm) = s.normal {
            let a = add(&floats(&nrm.repeat(4)), 4, "VEC3", 5126, None);
            attributes.insert("NORMAL".into(), json!(a));
        }
        if let Some(t) = s.tangent {
            let a = add(&floats(&t.repeat(4)), 4, "VEC4", 5126, None);
            attributes.insert("TANGENT".into(), json!(a));
        }
        let a = add(&floats(&s.uv.repeat(4)), 4, "VEC2", 5126, None);
        attributes.insert("TEXCOORD_0".into(), json!(a));
        if let Some(c) = s.vertex_color {
            let a = add(&floats(&c.repeat(4)), 4, "VEC4", 5126, None);
            attributes.insert("COLOR_0".into(), json!(a));
        }
        let idx: Vec<u8> = [0u16, 1, 2, 0, 2, 3]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let indices = add(&idx, 6, "SCALAR", 5123, None);
        primitives.push(json!({"attributes": attributes, "indices": indices, "material": i}));
        let mut pbr = json!({"baseColorFactor": s.base_color, "metallicFactor": s.metallic,
                             "roughnessFactor": s.roughness});
        if let Some(offset) = s.texture {
            let mut t = json!({"index": 0});
            if offset != [0.0, 0.0] {
                t["extensions"] = json!({"KHR_texture_transform": {"offset": offset}});
                transform_used = true;
            }
            pbr["baseColorTexture"] = t;
        }
        let mut m = json!({"pbrMetallicRoughness": pbr, "emissiveFactor": s.emissive,
                           "alphaMode": s.alpha_mode});
        if s.unlit {
            m["extensions"] = json!({"KHR_materials_unlit": {}});
            unlit_used = true;
        }
        materials.push(m);
    }
    std::fs::write(dir.join("squares.bin"), &bin).expect("bin");
    let texels: Vec<u8> = TEXELS.concat();
    image::save_buffer(
        dir.join("texture.png"),
        &texels,
        2,
        1,
        image::ExtendedColorType::Rgba8,
    )
    .expect("png");
    let mut used = Vec::new();
    if unlit_used {
        used.push("KHR_materials_unlit");
    }
    if transform_used {
        used.push("KHR_texture_transform");
    }
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": used,
        "extensionsRequired": used,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": primitives}],
        "materials": materials,
        "images": [{"uri": "texture.png"}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}],
        "textures": [{"source": 0, "sampler": 0}],
        "buffers": [{"uri": "squares.bin", "byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors,
    });
    let path = dir.join("squares.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).expect("json")).expect("gltf");
    path
}

/// Renders the row head-on (black opaque background, no floor) with `extra` flags and
/// returns the centre pixel of each square.
fn render_squares(dir: &Path, model: &Path, count: usize, extra: &[&str]) -> Vec<[u8; 4]> {
    let out = dir.join(format!(
        "render-{}.png",
        extra.join("_").replace(['/', '='], "-")
    ));
    let size = format!("{}x{BLOCK}", BLOCK as usize * count);
    let mut args = vec![
        "render",
        model.to_str().expect("utf-8"),
        "--size",
        &size,
        "--eye",
        "0,0,5",
        "--look-at",
        "0,0,0",
        "--ortho",
        "1",
        "--floor",
        "off",
        "--background",
        "0,0,0",
        "-o",
        out.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    let o = puppetry(&args);
    assert!(
        o.status.success(),
        "puppetry {args:?} failed ({:?}):\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    let (img, _) = puppetry_regress::read_png(&out).expect("read render");
    (0..count)
        .map(|i| img.get_pixel(i as u32 * BLOCK + BLOCK / 2, BLOCK / 2).0)
        .collect()
}

fn srgb_encode(linear: f64) -> f64 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn srgb_decode(encoded: f64) -> f64 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// The byte an sRGB target stores for a linear value.
fn srgb_byte(linear: f64) -> u8 {
    (srgb_encode(linear) * 255.0).round() as u8
}

/// The byte a data view stores for a 0..=1 value.
fn data_byte(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[track_caller]
fn assert_rgb_near(got: [u8; 4], want: [u8; 3], tolerance: u8, what: &str) {
    let off = (0..3).any(|c| got[c].abs_diff(want[c]) > tolerance);
    assert!(
        !off,
        "{what}: got {:?}, expected {want:?} (± {tolerance})",
        &got[..3]
    );
}

// ---- CPU copy of the tone curves (three.js r187 tonemapping_pars_fragment) ----------------

/// A GLSL `mat3(a, b, c)` (columns) times `v`.
fn mat3(cols: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| cols[j][i] * v[j]).sum())
}

fn saturate(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| x.clamp(0.0, 1.0))
}

fn narkowicz(c: [f64; 3]) -> [f64; 3] {
    saturate(c.map(|x| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)))
}

fn aces(c: [f64; 3]) -> [f64; 3] {
    let input = [
        [0.59719, 0.07600, 0.02840],
        [0.35458, 0.90834, 0.13383],
        [0.04823, 0.01566, 0.83777],
    ];
    let output = [
        [1.60475, -0.10208, -0.00327],
        [-0.53108, 1.10813, -0.07276],
        [-0.07367, -0.00605, 1.07602],
    ];
    let v = mat3(input, c.map(|x| x / 0.6));
    let v = v
        .map(|x| (x * (x + 0.0245786) - 0.000090537) / (x * (0.983729 * x + 0.4329510) + 0.238081));
    saturate(mat3(output, v))
}

fn neutral(c: [f64; 3]) -> [f64; 3] {
    let (start, desaturation) = (0.8 - 0.04, 0.15);
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < start {
        return c;
    }
    let d = 1.0 - start;
    let new_peak = 1.0 - d * d / (peak + d - start);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    c.map(|v| {
        let v = v * new_peak / peak;
        v + (new_peak - v) * g
    })
}

fn agx(c: [f64; 3]) -> [f64; 3] {
    let to_rec2020 = [
        [0.6274, 0.0691, 0.0164],
        [0.3293, 0.9195, 0.0880],
        [0.0433, 0.0113, 0.8956],
    ];
    let to_srgb = [
        [1.6605, -0.1246, -0.0182],
        [-0.5876, 1.1329, -0.1006],
        [-0.0728, -0.0083, 1.1187],
    ];
    let inset = [
        [0.856627153315983, 0.137318972929847, 0.11189821299995],
        [0.0951212405381588, 0.761241990602591, 0.0767994186031903],
        [0.0482516061458583, 0.101439036467562, 0.811302368396859],
    ];
    let outset = [
        [
            1.1271005818144368,
            -0.1413297634984383,
            -0.14132976349843826,
        ],
        [
            -0.11060664309660323,
            1.157823702216272,
            -0.11060664309660294,
        ],
        [
            -0.016493938717834573,
            -0.016493938717834257,
            1.2519364065950405,
        ],
    ];
    let (lo, hi) = (-12.47393, 4.026069);
    let v = mat3(inset, mat3(to_rec2020, c));
    let v = v.map(|x| ((x.max(1e-10).log2() - lo) / (hi - lo)).clamp(0.0, 1.0));
    let v = v.map(|x| {
        15.5 * x.powi(6) - 40.14 * x.powi(5) + 31.96 * x.powi(4) - 6.868 * x.powi(3)
            + 0.4298 * x * x
            + 0.1191 * x
            - 0.00232
    });
    let v = mat3(outset, v).map(|x| x.max(0.0).powf(2.2));
    saturate(mat3(to_srgb, v))
}

/// The curve named as on the command line, applied after exposure was multiplied in.
fn curve(name: &str, c: [f64; 3]) -> [f64; 3] {
    match name {
        "narkowicz" => narkowicz(c),
        "aces" => aces(c),
        "neutral" => saturate(neutral(c)),
        "agx" => agx(c),
        "none" => saturate(c),
        other => panic!("no curve {other}"),
    }
}

/// `tools/tone-curves/reference.py`'s table: (curve, input, output), linear sRGB.
const REFERENCE: &[(&str, [f64; 3], [f64; 3])] = &[
    (
        "narkowicz",
        [0.18, 0.18, 0.18],
        [0.266898920, 0.266898920, 0.266898920],
    ),
    (
        "narkowicz",
        [1.0, 1.0, 1.0],
        [0.803797468, 0.803797468, 0.803797468],
    ),
    (
        "narkowicz",
        [1.0, 0.6, 0.25],
        [0.803797468, 0.673290473, 0.374110953],
    ),
    (
        "narkowicz",
        [0.3, 0.1, 0.02],
        [0.438491693, 0.125839678, 0.010499306],
    ),
    (
        "aces",
        [0.18, 0.18, 0.18],
        [0.213105446, 0.213105446, 0.213103315],
    ),
    (
        "aces",
        [1.0, 1.0, 1.0],
        [0.763397442, 0.763397442, 0.763389808],
    ),
    (
        "aces",
        [0.05, 0.05, 0.05],
        [0.031681093, 0.031681093, 0.031680776],
    ),
    (
        "aces",
        [1.0, 0.6, 0.25],
        [0.780123614, 0.625371072, 0.376871559],
    ),
    (
        "aces",
        [4.0, 2.4, 1.0],
        [0.960452221, 0.911368026, 0.807719305],
    ),
    (
        "aces",
        [0.3, 0.1, 0.02],
        [0.362643328, 0.099438221, 0.013311707],
    ),
    (
        "aces",
        [12.0, 12.0, 12.0],
        [0.995285107, 0.995285107, 0.995275154],
    ),
    (
        "neutral",
        [0.18, 0.18, 0.18],
        [0.140000000, 0.140000000, 0.140000000],
    ),
    (
        "neutral",
        [1.0, 1.0, 1.0],
        [0.869090909, 0.869090909, 0.869090909],
    ),
    (
        "neutral",
        [0.05, 0.05, 0.05],
        [0.015625000, 0.015625000, 0.015625000],
    ),
    (
        "neutral",
        [1.0, 0.6, 0.25],
        [0.869090909, 0.511841283, 0.199247860],
    ),
    (
        "neutral",
        [4.0, 2.4, 1.0],
        [0.983255814, 0.708612272, 0.468299174],
    ),
    (
        "neutral",
        [0.3, 0.1, 0.02],
        [0.282500000, 0.082500000, 0.002500000],
    ),
    (
        "neutral",
        [12.0, 12.0, 12.0],
        [0.994965035, 0.994965035, 0.994965035],
    ),
    (
        "agx",
        [0.18, 0.18, 0.18],
        [0.214548629, 0.214502356, 0.214499165],
    ),
    (
        "agx",
        [1.0, 1.0, 1.0],
        [0.590229442, 0.590136120, 0.590102344],
    ),
    (
        "agx",
        [0.05, 0.05, 0.05],
        [0.061382533, 0.061365965, 0.061367502],
    ),
    (
        "agx",
        [1.0, 0.6, 0.25],
        [0.602667237, 0.461666972, 0.311601103],
    ),
    (
        "agx",
        [4.0, 2.4, 1.0],
        [0.876746390, 0.774516358, 0.640653236],
    ),
    (
        "agx",
        [0.3, 0.1, 0.02],
        [0.326051664, 0.130223791, 0.040950231],
    ),
    (
        "agx",
        [12.0, 12.0, 12.0],
        [0.970006065, 0.969897268, 0.969808964],
    ),
    ("none", [0.3, 0.1, 0.02], [0.3, 0.1, 0.02]),
    ("none", [4.0, 2.4, 1.0], [1.0, 1.0, 1.0]),
];

#[test]
fn cpu_tone_curves_match_the_threejs_reference_table_and_closed_forms() {
    for &(name, input, want) in REFERENCE {
        let got = curve(name, input);
        for c in 0..3 {
            assert!(
                (got[c] - want[c]).abs() < 1e-8,
                "{name}({input:?}) = {got:?}, reference {want:?}"
            );
        }
    }
    // PBR Neutral in closed form: grey x < 0.08 maps to 6.25 x², grey below the knee
    // (0.8) loses the 0.04 offset and nothing else, and the curve never reaches 1.
    for i in 1..80 {
        let x = f64::from(i) * 0.001;
        assert!(
            (neutral([x; 3])[0] - 6.25 * x * x).abs() < 1e-12,
            "neutral({x})"
        );
    }
    for i in 8..80 {
        let x = f64::from(i) * 0.01;
        assert!(
            (neutral([x; 3])[0] - (x - 0.04)).abs() < 1e-12,
            "neutral({x})"
        );
    }
    for e in 0..20 {
        let x = 2f64.powi(e);
        for name in ["aces", "neutral", "agx", "narkowicz"] {
            let y = curve(name, [x; 3]);
            assert!(
                y.iter().all(|v| (0.0..=1.0).contains(v)),
                "{name}({x}) = {y:?}"
            );
        }
        assert!(neutral([x; 3])[0] < 1.0);
    }
}

/// Unlit squares of orange `(1, 0.6, 0.25)` at these brightnesses; times the exposure, a
/// radiance ramp from deep shadow to three times white.
const RAMP: [f64; 8] = [0.02, 0.06, 0.12, 0.25, 0.4, 0.6, 0.8, 1.0];
const HUE: [f64; 3] = [1.0, 0.6, 0.25];

fn ramp_squares() -> Vec<Square> {
    RAMP.iter()
        .map(|&b| Square {
            base_color: [
                (b * HUE[0]) as f32,
                (b * HUE[1]) as f32,
                (b * HUE[2]) as f32,
                1.0,
            ],
            unlit: true,
            ..Square::default()
        })
        .collect()
}

#[test]
fn tone_curves_on_the_gpu_match_threejs_on_an_unlit_radiance_ramp() {
    let d = temp("ramp");
    let model = write_squares(&d, &ramp_squares());
    let exposure = 3.0;
    let e = exposure.to_string();
    for name in ["narkowicz", "aces", "neutral", "agx", "none"] {
        let px = render_squares(
            &d,
            &model,
            RAMP.len(),
            &["--tone-mapping", name, "--exposure", &e],
        );
        for (i, &b) in RAMP.iter().enumerate() {
            // The factor as the shader gets it (f32), times the exposure.
            let radiance = HUE.map(|h| f64::from((b * h) as f32) * exposure);
            let want = curve(name, radiance).map(srgb_byte);
            assert_rgb_near(px[i], want, 1, &format!("{name} at radiance {radiance:?}"));
            assert_eq!(px[i][3], 255);
        }
    }
    // No flags: the default curve (narkowicz) at exposure 1.
    let px = render_squares(&d, &model, RAMP.len(), &[]);
    for (i, &b) in RAMP.iter().enumerate() {
        let radiance = HUE.map(|h| f64::from((b * h) as f32));
        assert_rgb_near(
            px[i],
            narkowicz(radiance).map(srgb_byte),
            1,
            "default curve",
        );
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn exposure_scales_lit_radiance_linearly() {
    let d = temp("exposure");
    let dim = |c: f32| Square {
        base_color: [c, c, c, 1.0],
        ..Square::default()
    };
    let model = write_squares(&d, &[dim(0.05), dim(0.1), dim(0.2)]);
    let at = |e: &str| render_squares(&d, &model, 3, &["--tone-mapping", "none", "--exposure", e]);
    let (one, two, half) = (at("1"), at("2"), at("0.5"));
    for i in 0..3 {
        for c in 0..3 {
            let lin = |px: &[[u8; 4]]| srgb_decode(f64::from(px[i][c]) / 255.0);
            let (l1, l2, lh) = (lin(&one), lin(&two), lin(&half));
            assert!(
                l1 > 0.01 && l2 < 0.99,
                "square {i}: {l1} {l2} out of the useful range"
            );
            // One byte of quantisation at the larger value, relative.
            let step = |l: f64| srgb_decode(srgb_encode(l) + 1.0 / 255.0) - l;
            assert!(
                (l2 - 2.0 * l1).abs() <= step(l2) + 2.0 * step(l1),
                "square {i}: exposure 2 gives {l2}, twice exposure 1 is {}",
                2.0 * l1
            );
            assert!(
                (lh - 0.5 * l1).abs() <= step(lh) + 0.5 * step(l1),
                "square {i}: exposure 0.5 gives {lh}, half of exposure 1 is {}",
                0.5 * l1
            );
        }
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn base_color_view_is_factor_times_texture_times_vertex_colour_in_srgb() {
    let d = temp("base-color");
    let factor = [0.8f32, 0.4, 0.2, 1.0];
    let squares = [
        Square {
            base_color: factor,
            metallic: 1.0,
            ..Square::default()
        },
        Square {
            base_color: factor,
            vertex_color: Some([0.5, 1.0, 0.25, 1.0]),
            ..Square::default()
        },
        Square {
            base_color: [1.0, 0.5, 1.0, 1.0],
            texture: Some([0.0, 0.0]),
            ..Square::default()
        },
        Square {
            base_color: [1.0, 0.5, 1.0, 1.0],
            texture: Some([0.5, 0.0]),
            ..Square::default()
        },
        Square {
            base_color: [1.0, 1.0, 1.0, 0.3],
            alpha_mode: "MASK",
            ..Square::default()
        },
        Square {
            base_color: [1.0, 0.0, 0.0, 0.5],
            alpha_mode: "BLEND",
            ..Square::default()
        },
        Square {
            base_color: [0.3, 0.6, 0.9, 1.0],
            unlit: true,
            ..Square::default()
        },
    ];
    let model = write_squares(&d, &squares);
    // Exposure and curve must not touch the base colour view.
    let px = render_squares(
        &d,
        &model,
        squares.len(),
        &[
            "--shading",
            "base-color",
            "--tone-mapping",
            "aces",
            "--exposure",
            "4",
        ],
    );
    let lin = |v: f32| f64::from(v);
    let texel = |t: usize, c: usize| srgb_decode(f64::from(TEXELS[t][c]) / 255.0);
    let want: [[f64; 3]; 7] = [
        [0.8, 0.4, 0.2],
        [0.8 * 0.5, 0.4, 0.2 * 0.25],
        [texel(0, 0), 0.5 * texel(0, 1), texel(0, 2)],
        [texel(1, 0), 0.5 * texel(1, 1), texel(1, 2)],
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [0.3, 0.6, 0.9],
    ];
    for (i, w) in want.iter().enumerate() {
        let w = w.map(|v| srgb_byte(lin(v as f32)));
        assert_rgb_near(px[i], w, 1, &format!("square {i}"));
        assert_eq!(px[i][3], 255, "square {i}: alpha over an opaque background");
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn data_views_write_normals_tangents_uvs_and_channels_as_bytes() {
    let d = temp("data-views");
    let squares = [
        Square::default(),
        Square {
            normal: Some([0.6, 0.0, 0.8]),
            tangent: Some([0.8, 0.0, -0.6, 1.0]),
            uv: [0.25, 0.75],
            metallic: 0.25,
            roughness: 0.75,
            emissive: [1.0, 0.5, 0.0],
            ..Square::default()
        },
        Square {
            normal: None,
            tangent: Some([1.0, 0.0, 0.0, 1.0]),
            uv: [1.5, -0.5],
            metallic: 1.0,
            roughness: 0.0,
            ..Square::default()
        },
    ];
    let model = write_squares(&d, &squares);
    let view = |name: &str| render_squares(&d, &model, squares.len(), &["--shading", name]);
    let bytes = |v: [f64; 3]| v.map(data_byte);
    let half = |v: [f64; 3]| bytes(v.map(|x| 0.5 + 0.5 * x));

    let normals = view("normals");
    assert_rgb_near(normals[0], half([0.0, 0.0, 1.0]), 1, "normal +Z");
    assert_rgb_near(normals[1], half([0.6, 0.0, 0.8]), 1, "normal (0.6, 0, 0.8)");
    assert_rgb_near(
        normals[2],
        half([0.0, 0.0, 1.0]),
        1,
        "flat normal of a mesh without",
    );

    let tangents = view("tangents");
    assert_rgb_near(
        tangents[1],
        half([0.8, 0.0, -0.6]),
        1,
        "tangent (0.8, 0, -0.6)",
    );
    assert_rgb_near(tangents[2], half([1.0, 0.0, 0.0]), 1, "tangent +X");

    let uv = view("uv0");
    assert_rgb_near(uv[0], bytes([0.25, 0.5, 0.0]), 1, "uv (0.25, 0.5)");
    assert_rgb_near(uv[1], bytes([0.25, 0.75, 0.0]), 1, "uv (0.25, 0.75)");
    assert_rgb_near(uv[2], bytes([1.0, 0.0, 0.0]), 1, "uv (1.5, -0.5) clamped");

    let metallic = view("metallic");
    let roughness = view("roughness");
    for (i, (m, r)) in [(0.0, 0.5), (0.25, 0.75), (1.0, 0.0)]
        .into_iter()
        .enumerate()
    {
        assert_rgb_near(metallic[i], bytes([m; 3]), 1, &format!("metallic {m}"));
        assert_rgb_near(roughness[i], bytes([r; 3]), 1, &format!("roughness {r}"));
    }

    let occlusion = view("occlusion");
    assert_rgb_near(occlusion[0], [255; 3], 0, "no occlusion texture");

    let emissive = view("emissive");
    assert_rgb_near(emissive[0], [0; 3], 0, "no emission");
    assert_rgb_near(
        emissive[1],
        [1.0, 0.5, 0.0].map(srgb_byte),
        1,
        "emissive (1, 0.5, 0), sRGB",
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn bad_picture_values_exit_2_with_the_rule() {
    let d = temp("bad");
    let model = write_squares(&d, &[Square::default()]);
    let m = model.to_str().expect("utf-8");
    let out = d.join("x.png");
    let o = out.to_str().expect("utf-8");
    for (flag, value, says) in [
        ("--exposure", "nan", "bad exposure"),
        ("--exposure", "inf", "bad exposure"),
        ("--exposure", "0", "> 0 and <= 1024"),
        ("--exposure", "-1", "> 0 and <= 1024"),
        ("--exposure", "1025", "> 0 and <= 1024"),
        ("--exposure", "bright", "not a number"),
        (
            "--tone-mapping",
            "filmic",
            "expected narkowicz, aces, neutral, agx, none",
        ),
        ("--shading", "normal", "expected lit, base-color, normals"),
        ("--shading", "normals=1", "takes no argument"),
    ] {
        let r = puppetry(&["render", m, "--size", "8x8", flag, value, "-o", o]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(says), "{flag} {value}: {err}");
        assert!(!err.contains("panicked"), "{flag} {value}: {err}");
    }
    std::fs::remove_dir_all(d).ok();
}
