//! KHR_animation_pointer through the command line, on glTF files this test builds: a quad
//! whose base colour animates red → blue (LINEAR), a quad whose base colour texture's
//! offset steps by half a texture (STEP), a node moved through a pointer, and a camera
//! pointer puppetry does not represent. `render` (128×128, base-colour view, lavapipe)
//! shows the sampled colour at each time, `pose --json` the moved node, `info` lists every
//! pointer, `check` warns about the skipped one. Needs a GPU adapter (lavapipe here).
//!
//! three.js r187's GLTFLoader has no KHR_animation_pointer support of its own (it points
//! to the separately registered `@needle-tools/three-animation-pointer` plugin), so the
//! expected values are hand-computed: linear RGB interpolated per component, then the
//! sRGB transfer function the base-colour view applies.

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// One pointer channel: `(pointer, interpolation, times, accessor type, values)`.
type Channel<'a> = (&'a str, &'a str, &'a [f32], &'a str, &'a [f32]);

fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run puppetry")
}

#[track_caller]
fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("utf-8")
}

fn temp() -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-pointer-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glTF document being built: its JSON and its one buffer.
struct Gltf {
    json: Value,
    bin: Vec<u8>,
}

impl Gltf {
    /// A 1 m quad facing +Z (UV (0,0) at its top left) on node 0, a mesh-less node 1
    /// "marker", and `material` (double-sided).
    fn quad(material: Value) -> Self {
        let mut g = Self {
            json: json!({
                "asset": {"version": "2.0"},
                "extensionsUsed": ["KHR_animation_pointer", "KHR_texture_transform"],
                "scene": 0,
                "scenes": [{"nodes": [0, 1]}],
                "nodes": [{"name": "quad", "mesh": 0}, {"name": "marker"}],
                "materials": [material],
                "accessors": [], "bufferViews": [], "animations": []
            }),
            bin: Vec::new(),
        };
        let pos = g.accessor(
            "VEC3",
            &[
                -0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.5, 0.5, 0.0, -0.5, 0.5, 0.0,
            ],
        );
        let nrm = g.accessor("VEC3", &[0.0, 0.0, 1.0].repeat(4));
        let uv = g.accessor("VEC2", &[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        let idx_view = g.view(
            &[0u16, 1, 2, 0, 2, 3]
                .iter()
                .flat_map(|i| i.to_le_bytes())
                .collect::<Vec<_>>(),
        );
        let idx = g.push(
            "accessors",
            json!({"bufferView": idx_view, "componentType": 5123, "count": 6, "type": "SCALAR"}),
        );
        g.json["meshes"] = json!([{"primitives": [{
            "attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv},
            "indices": idx, "material": 0}]}]);
        g.json["accessors"][pos]["min"] = json!([-0.5, -0.5, 0.0]);
        g.json["accessors"][pos]["max"] = json!([0.5, 0.5, 0.0]);
        g
    }

    fn push(&mut self, list: &str, v: Value) -> usize {
        let a = self.json[list].as_array_mut().expect("list");
        a.push(v);
        a.len() - 1
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let v = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", v)
    }

    fn accessor(&mut self, kind: &str, values: &[f32]) -> usize {
        let comps = [("SCALAR", 1), ("VEC2", 2), ("VEC3", 3), ("VEC4", 4)]
            .iter()
            .find(|k| k.0 == kind)
            .expect("kind")
            .1;
        let view = self.view(&f32s(values));
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5126, "count": values.len() / comps, "type": kind}),
        )
    }

    /// An animation of `(pointer, interpolation, times, kind, values)` channels.
    fn animate(&mut self, name: &str, channels: &[Channel<'_>]) {
        let mut chans = Vec::new();
        let mut samplers = Vec::new();
        for (i, (pointer, interpolation, times, kind, values)) in channels.iter().enumerate() {
            let input = self.accessor("SCALAR", times);
            let output = self.accessor(kind, values);
            samplers
                .push(json!({"input": input, "output": output, "interpolation": interpolation}));
            chans.push(json!({"sampler": i, "target": {"path": "pointer",
                "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}}));
        }
        self.push(
            "animations",
            json!({"name": name, "channels": chans, "samplers": samplers}),
        );
    }

    /// Writes `path` and its buffer beside it (`path` with `.bin`).
    fn save(mut self, path: &Path) {
        let bin = path.with_extension("bin");
        let name = bin.file_name().and_then(|n| n.to_str()).expect("name");
        self.json["buffers"] = json!([{"byteLength": self.bin.len(), "uri": name}]);
        std::fs::write(&bin, &self.bin).expect("write bin");
        std::fs::write(path, serde_json::to_vec_pretty(&self.json).expect("json")).expect("write");
    }
}

/// The quad whose colour goes red → blue over a second, with a node and a camera pointer.
fn colour_model(dir: &Path) -> PathBuf {
    let mut g = Gltf::quad(json!({"name": "paint", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]}}));
    g.animate(
        "paint",
        &[
            (
                "/materials/0/pbrMetallicRoughness/baseColorFactor",
                "LINEAR",
                &[0.0, 1.0],
                "VEC4",
                &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0],
            ),
            (
                "/nodes/1/translation",
                "LINEAR",
                &[0.0, 1.0],
                "VEC3",
                &[0.0, 0.0, 0.0, 2.0, 0.0, 0.0],
            ),
            (
                "/cameras/0/perspective/yfov",
                "LINEAR",
                &[0.0, 1.0],
                "SCALAR",
                &[0.5, 1.0],
            ),
        ],
    );
    let path = dir.join("paint.gltf");
    g.save(&path);
    path
}

/// The quad with a 2×1 texture (left texel red, right green, nearest, repeating) whose
/// offset steps from 0 to half a texture at 1 s.
fn offset_model(dir: &Path) -> PathBuf {
    let png = {
        let img = image::RgbaImage::from_fn(2, 1, |x, _| {
            image::Rgba(if x == 0 {
                [255, 0, 0, 255]
            } else {
                [0, 255, 0, 255]
            })
        });
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png)
            .expect("png");
        out.into_inner()
    };
    let mut g = Gltf::quad(json!({"name": "slide", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
            "extensions": {"KHR_texture_transform": {}}}}}));
    let view = g.view(&png);
    g.json["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    g.json["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
    g.json["textures"] = json!([{"source": 0, "sampler": 0}]);
    g.animate(
        "slide",
        &[(
            "/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset",
            "STEP",
            &[0.0, 1.0],
            "VEC2",
            &[0.0, 0.0, 0.5, 0.0],
        )],
    );
    let path = dir.join("slide.gltf");
    g.save(&path);
    path
}

/// Renders `model` at `time` in the base-colour view on a transparent background.
fn render(model: &Path, time: f32, png: &Path) -> image::RgbaImage {
    let t = time.to_string();
    ok(&puppetry(&[
        "render",
        model.to_str().expect("utf-8"),
        "--clip",
        "0",
        "--time",
        &t,
        "--size",
        "128x128",
        "--camera",
        "front",
        "--shading",
        "base-color",
        "--floor",
        "off",
        "--background",
        "transparent",
        "--output",
        png.to_str().expect("utf-8"),
    ]));
    image::open(png).expect("png").to_rgba8()
}

/// The quad's pixel bounds (alpha > 0): x0, x1, y0, y1.
fn quad_box(img: &image::RgbaImage) -> (u32, u32, u32, u32) {
    let drawn: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p[3] > 0)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(drawn.len() > 1000, "the quad covers {} pixels", drawn.len());
    let xs = drawn.iter().map(|p| p.0);
    let ys = drawn.iter().map(|p| p.1);
    (
        xs.clone().min().unwrap_or(0),
        xs.max().unwrap_or(0),
        ys.clone().min().unwrap_or(0),
        ys.max().unwrap_or(0),
    )
}

/// The sRGB encoding of a linear value, as a byte.
fn srgb(linear: f32) -> u8 {
    let s = if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

#[track_caller]
fn near(got: [u8; 4], want: [u8; 4]) {
    let far = got.iter().zip(&want).any(|(a, b)| a.abs_diff(*b) > 1);
    assert!(!far, "pixel {got:?}, expected {want:?} (±1)");
}

#[test]
fn animated_base_colour_reaches_the_render_at_each_time() {
    let dir = temp();
    let model = colour_model(&dir);
    for (time, linear) in [
        (0.0f32, [1.0f32, 0.0, 0.0]),
        (0.25, [0.75, 0.0, 0.25]),
        (0.5, [0.5, 0.0, 0.5]),
        (2.0, [0.0, 0.0, 1.0]),
    ] {
        let img = render(&model, time, &dir.join(format!("paint-{time}.png")));
        let (x0, x1, y0, y1) = quad_box(&img);
        let centre = img.get_pixel((x0 + x1) / 2, (y0 + y1) / 2).0;
        near(
            centre,
            [srgb(linear[0]), srgb(linear[1]), srgb(linear[2]), 255],
        );
    }
}

#[test]
fn animated_texture_offset_slides_the_texture() {
    let dir = temp();
    let model = offset_model(&dir);
    let before = render(&model, 0.5, &dir.join("slide-0.5.png"));
    let after = render(&model, 1.0, &dir.join("slide-1.png"));
    let (x0, x1, y0, y1) = quad_box(&before);
    let (y, w) = ((y0 + y1) / 2, x1 - x0);
    // u = 0.25 and 0.75 across the quad: the red and the green texel, then (offset 0.5)
    // the other way round.
    let (left, right) = (x0 + w / 4, x0 + 3 * w / 4);
    near(before.get_pixel(left, y).0, [255, 0, 0, 255]);
    near(before.get_pixel(right, y).0, [0, 255, 0, 255]);
    near(after.get_pixel(left, y).0, [0, 255, 0, 255]);
    near(after.get_pixel(right, y).0, [255, 0, 0, 255]);
}

#[test]
fn node_pointers_pose_and_every_pointer_is_listed() {
    let dir = temp();
    let model = colour_model(&dir);
    let m = model.to_str().expect("utf-8");
    let pose: Value = serde_json::from_str(&ok(&puppetry(&[
        "pose", m, "--clip", "0", "--time", "0.25", "--json",
    ])))
    .expect("pose json");
    let marker = pose["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["name"] == "marker")
        .expect("marker");
    // Translation (0,0,0) → (2,0,0): x = 0.5 at a quarter.
    assert_eq!(marker["world"][12], 0.5);

    let info = ok(&puppetry(&["info", m]));
    for line in [
        "animation pointers (3):",
        "clip 0 channel 0: /materials/0/pbrMetallicRoughness/baseColorFactor -> material 0 baseColorFactor (LINEAR)",
        "clip 0 channel 1: /nodes/1/translation -> node 1 translation",
        "clip 0 channel 2: /cameras/0/perspective/yfov -> skipped: cameras are not imported",
    ] {
        assert!(info.contains(line), "{line:?} missing from:\n{info}");
    }
    let json: Value = serde_json::from_str(&ok(&puppetry(&["info", m, "--json"]))).expect("json");
    let pointers = json["animation_pointers"].as_array().expect("list");
    assert_eq!(pointers.len(), 3);
    assert_eq!(pointers[2]["skipped"], "cameras are not imported");
    assert_eq!(pointers[0]["material"], 0);

    let check = puppetry(&["check", m]);
    let text = String::from_utf8_lossy(&check.stdout);
    assert!(
        text.contains("animation-pointer-not-supported"),
        "check output:\n{text}"
    );
    assert!(
        text.contains("/animations/0/channels/2/target/extensions/KHR_animation_pointer/pointer"),
        "{text}"
    );
}

#[test]
fn a_pointer_past_the_materials_is_an_error_naming_the_file() {
    let dir = temp();
    let mut g = Gltf::quad(json!({"name": "paint"}));
    g.animate(
        "bad",
        &[(
            "/materials/3/alphaCutoff",
            "LINEAR",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 1.0],
        )],
    );
    let path = dir.join("bad.gltf");
    g.save(&path);
    let out = puppetry(&["info", path.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.gltf"), "{err}");
    assert!(
        err.contains("/animations/0/channels/0/target/extensions/KHR_animation_pointer/pointer"),
        "{err}"
    );
    assert!(err.contains("material 3"), "{err}");
}

/// `tests/fixtures/pointer/paint.gltf` (+ `.bin`, written by its `make.py`), which
/// README's example commands open, reads as the colour model this test builds: the same
/// `info --json` apart from the file name.
#[test]
fn the_committed_fixture_is_the_colour_model() {
    let dir = temp().join("fixture");
    std::fs::create_dir_all(&dir).expect("dir");
    let built = colour_model(&dir);
    let info = |path: &str| -> Value {
        let mut v: Value =
            serde_json::from_str(&ok(&puppetry(&["info", path, "--json"]))).expect("json");
        v["file"] = Value::Null;
        v
    };
    assert_eq!(
        info("tests/fixtures/pointer/paint.gltf"),
        info(built.to_str().expect("utf-8"))
    );
}

/// The same colour through a suite case (`puppetry test --update` writes the golden).
#[test]
fn a_suite_case_renders_the_animated_colour() {
    let dir = temp().join("suite");
    std::fs::create_dir_all(&dir).expect("dir");
    colour_model(&dir);
    std::fs::write(
        dir.join("suite.toml"),
        r#"[[case]]
name = "paint"
model = "paint.gltf"
clip = 0
times = [0.5]
size = "128x128"
camera = "front"
shading = "base-color"
floor = "off"
background = "transparent"
"#,
    )
    .expect("suite");
    let out = Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(["test", "suite.toml", "--update"])
        .current_dir(&dir)
        .output()
        .expect("run puppetry");
    ok(&out);
    let img = image::open(dir.join("golden/paint@0.5.png"))
        .expect("golden")
        .to_rgba8();
    let (x0, x1, y0, y1) = quad_box(&img);
    near(
        img.get_pixel((x0 + x1) / 2, (y0 + y1) / 2).0,
        [srgb(0.5), 0, srgb(0.5), 255],
    );
}

/// The quad lit head-on by a directional light (node 1 shines along -Z) whose intensity
/// goes 0 → 1 lux over a second; grey, rough, non-metallic.
fn light_model(dir: &Path) -> PathBuf {
    let mut g = Gltf::quad(json!({"name": "grey", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    g.json["extensionsUsed"] = json!(["KHR_animation_pointer", "KHR_lights_punctual"]);
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "directional", "intensity": 0.3}]}});
    g.json["nodes"][1]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    g.animate(
        "dawn",
        &[(
            "/extensions/KHR_lights_punctual/lights/0/intensity",
            "LINEAR",
            &[0.0, 1.0],
            "SCALAR",
            &[0.0, 1.0],
        )],
    );
    let path = dir.join("dawn.gltf");
    g.save(&path);
    path
}

/// The centre pixel's red channel, linear, of the light model lit at `time`.
fn lit_centre(model: &Path, time: f32, png: &Path) -> f32 {
    let t = time.to_string();
    ok(&puppetry(&[
        "render",
        model.to_str().expect("utf-8"),
        "--clip",
        "0",
        "--time",
        &t,
        "--size",
        "64x64",
        "--camera",
        "front",
        "--lights",
        "scene",
        "--tone-mapping",
        "none",
        "--floor",
        "off",
        "--output",
        png.to_str().expect("utf-8"),
    ]));
    let img = image::open(png).expect("png").to_rgba8();
    let v = f32::from(img.get_pixel(32, 32)[0]) / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// An animated light intensity reaches every frame: the light's share of the centre pixel
/// (over the ambient at intensity 0) grows linearly with the intensity, as the BRDF says —
/// 0.5 of the way at 0.5 s, within 8-bit rounding; 0 s is the light switched off, so the
/// file's static 0.3 lux is not drawn either.
#[test]
fn animated_light_intensity_reaches_the_render_at_each_time() {
    let dir = temp();
    let model = light_model(&dir);
    let png = dir.join("lit.png");
    let (off, half, full) = (
        lit_centre(&model, 0.0, &png),
        lit_centre(&model, 0.5, &png),
        lit_centre(&model, 1.0, &png),
    );
    // Lambert: 0.5 albedo / π × 1 lux (the specular of a rough dielectric adds a little).
    let share = full - off;
    assert!(
        (0.145..0.175).contains(&share),
        "1 lux adds {share} (off {off}, full {full})"
    );
    let ratio = (half - off) / share;
    eprintln!("light share: off {off} half {half} full {full} share {share} ratio {ratio}");
    assert!(
        (ratio - 0.5).abs() < 0.05,
        "half the intensity gives {ratio} of the light's share (off {off}, half {half}, full {full})"
    );
}
