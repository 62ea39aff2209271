//! `--environment studio|none|FILE.hdr` (image-based lighting, issue 14; studio is the
//! default) through the built
//! binary, against closed forms on a quad the test writes: the white furnace — a white
//! metal of any roughness under a uniform environment of radiance L reflects exactly L (the
//! split sum with multiple-scattering compensation conserves energy) — intensity scaling,
//! `--background environment`, and bad input. Needs a GPU adapter (lavapipe in CI) and FAILS without one.

use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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
    let d = std::env::temp_dir().join(format!("puppetry-env-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[track_caller]
fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[track_caller]
fn bad_input(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{err}");
    assert!(
        err.contains(needle),
        "stderr does not say {needle:?}:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// A flat (uncompressed) Radiance HDR of `w`×`h` pixels, every one `rgbe`.
fn write_hdr(path: &Path, w: u32, h: u32, rgbe: [u8; 4]) {
    write_hdr_with(path, w, h, |_, _| rgbe);
}

/// A flat Radiance HDR of `w`×`h` pixels, pixel (x, y) `rgbe(x, y)`.
fn write_hdr_with(path: &Path, w: u32, h: u32, rgbe: impl Fn(u32, u32) -> [u8; 4]) {
    let mut bytes = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
    for y in 0..h {
        for x in 0..w {
            bytes.extend_from_slice(&rgbe(x, y));
        }
    }
    std::fs::write(path, bytes).expect("write hdr");
}

/// A 1 m quad facing +Z with one material, as a .gltf with an embedded buffer.
fn quad(path: &Path, base: [f32; 4], metallic: f32, roughness: f32) {
    let f32s = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let mut bin = f32s(&[
        -0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.5, 0.5, 0.0, -0.5, 0.5, 0.0,
    ]);
    bin.extend(f32s(&[0.0, 0.0, 1.0].repeat(4)));
    bin.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let bin_path = path.with_extension("bin");
    std::fs::write(&bin_path, &bin).expect("write bin");
    let uri = bin_path
        .file_name()
        .and_then(|n| n.to_str())
        .expect("utf-8 name")
        .to_owned();
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": base,
            "metallicFactor": metallic, "roughnessFactor": roughness}}],
        "buffers": [{"byteLength": bin.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]
    });
    std::fs::write(path, serde_json::to_vec(&doc).expect("json")).expect("write gltf");
}

/// The centre pixel of `model` lit by `environment` alone (no direct lights, no tone
/// curve, no floor), linear RGB.
fn centre(model: &Path, extra: &[&str], png: &Path) -> [f32; 3] {
    let mut args = vec![
        "render",
        model.to_str().expect("utf-8"),
        "--size",
        "32x32",
        "--camera",
        "front",
        "--lights",
        "none",
        "--tone-mapping",
        "none",
        "--floor",
        "off",
        "-o",
        png.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    ok(&puppetry(&args));
    let img = image::open(png).expect("png").to_rgba8();
    let p = img.get_pixel(16, 16);
    [0, 1, 2].map(|c| {
        let v = f32::from(p[c]) / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    })
}

#[test]
fn white_furnace_metals_reflect_the_uniform_environment_at_every_roughness() {
    let dir = temp("furnace");
    let hdr = dir.join("half.hdr");
    // RGBE (128, 128, 128, 128): 128/256 · 2^0 = 0.5 in every direction.
    write_hdr(&hdr, 64, 32, [128, 128, 128, 128]);
    let env = hdr.to_str().expect("utf-8");
    for roughness in [0.0, 0.3, 0.7, 1.0] {
        let model = dir.join(format!("metal-{roughness}.gltf"));
        quad(&model, [1.0, 1.0, 1.0, 1.0], 1.0, roughness);
        let c = centre(&model, &["--environment", env], &dir.join("m.png"));
        for v in c {
            // 8-bit output (±0.003 at 0.5), half-float maps, the table's bilinear lookup.
            assert!(
                (v - 0.5).abs() < 0.01,
                "roughness {roughness}: {c:?}, want 0.5"
            );
        }
        // Twice the intensity, twice the light.
        let c2 = centre(
            &model,
            &["--environment", env, "--environment-intensity", "1.6"],
            &dir.join("m2.png"),
        );
        assert!((c2[0] - 0.8).abs() < 0.015, "intensity 1.6: {c2:?}");
    }
    // The same furnace from an OpenEXR file.
    let exr = dir.join("half.exr");
    image::DynamicImage::ImageRgb32F(image::Rgb32FImage::from_pixel(
        64,
        32,
        image::Rgb([0.5, 0.5, 0.5]),
    ))
    .save(&exr)
    .expect("write exr");
    let model = dir.join("metal-exr.gltf");
    quad(&model, [1.0, 1.0, 1.0, 1.0], 1.0, 0.5);
    let c = centre(
        &model,
        &["--environment", exr.to_str().expect("utf-8")],
        &dir.join("e.png"),
    );
    assert!(c.iter().all(|v| (v - 0.5).abs() < 0.01), "from .exr: {c:?}");
    // A white diffuse surface: Lambert gives L (E = π L, times albedo / π), plus the small
    // specular of a dielectric (F0 0.04) on top.
    let model = dir.join("plaster.gltf");
    quad(&model, [1.0, 1.0, 1.0, 1.0], 0.0, 1.0);
    let c = centre(&model, &["--environment", env], &dir.join("d.png"));
    assert!(
        c.iter().all(|v| (0.5..0.56).contains(v)),
        "white dielectric under L = 0.5: {c:?}"
    );
    // Without an environment the same quad is lit by the hemisphere ambient: another value.
    let none = centre(&model, &["--environment", "none"], &dir.join("n.png"));
    assert!((none[0] - c[0]).abs() > 0.05, "{none:?} vs {c:?}");
}

#[test]
fn studio_and_rotation_change_the_picture_and_bad_input_exits_2() {
    let dir = temp("studio");
    let model = dir.join("chrome.gltf");
    quad(&model, [1.0, 1.0, 1.0, 1.0], 1.0, 0.0);
    // Bright (0.5) where u < 0.5 (towards -Z), dark (0) where u > 0.5 (towards +Z): the
    // mirror facing +Z reflects +Z, u = 0.75: dark; turned by 180°, bright.
    let halves = dir.join("halves.hdr");
    write_hdr_with(&halves, 64, 32, |x, _| {
        if x < 32 {
            [128, 128, 128, 128]
        } else {
            [0, 0, 0, 0]
        }
    });
    let env = halves.to_str().expect("utf-8");
    let a = centre(&model, &["--environment", env], &dir.join("a.png"));
    let b = centre(
        &model,
        &["--environment", env, "--environment-rotation", "180"],
        &dir.join("b.png"),
    );
    assert!(a[0] < 0.02, "the mirror reflects the dark half: {a:?}");
    assert!((b[0] - 0.5).abs() < 0.02, "turned, the bright half: {b:?}");
    // `--background environment`: the map behind the model, as the camera sees it. A corner
    // ray looks mostly along -Z (u ≈ 0.25): the bright half; turned by 180°, the dark one.
    let corner = |extra: &[&str]| {
        let png = dir.join("bg.png");
        let mut args = vec!["--environment", env, "--background", "environment"];
        args.extend_from_slice(extra);
        centre(&model, &args, &png);
        let img = image::open(&png).expect("png").to_rgba8();
        let p = img.get_pixel(1, 1);
        (p[0], p[3])
    };
    let (lit, alpha) = corner(&[]);
    // 0.5 linear is 188 in sRGB.
    assert!(
        lit.abs_diff(188) <= 2 && alpha == 255,
        "bright half behind: {lit}, {alpha}"
    );
    let (dark, _) = corner(&["--environment-rotation", "180"]);
    assert!(dark <= 2, "turned: the dark half behind: {dark}");
    let studio = centre(&model, &["--environment", "studio"], &dir.join("s.png"));
    let none = centre(&model, &["--environment", "none"], &dir.join("n.png"));
    assert!(
        studio.iter().zip(&none).any(|(x, y)| (x - y).abs() > 0.02),
        "the studio lights the mirror differently from the hemisphere: {studio:?} vs {none:?}"
    );
    let png = dir.join("x.png");
    let m = model.to_str().expect("utf-8");
    let o = png.to_str().expect("utf-8");
    bad_input(
        &puppetry(&["render", m, "--environment", "no-such.hdr", "-o", o]),
        "no-such.hdr",
    );
    let square = dir.join("square.hdr");
    write_hdr(&square, 32, 32, [128, 128, 128, 128]);
    bad_input(
        &puppetry(&[
            "render",
            m,
            "--environment",
            square.to_str().expect("utf-8"),
            "-o",
            o,
        ]),
        "not an equirectangular (2:1) environment",
    );
    let png_as_hdr = dir.join("ldr.hdr");
    image::RgbImage::from_pixel(64, 32, image::Rgb([128, 128, 128]))
        .save_with_format(&png_as_hdr, image::ImageFormat::Png)
        .expect("write png");
    bad_input(
        &puppetry(&[
            "render",
            m,
            "--environment",
            png_as_hdr.to_str().expect("utf-8"),
            "-o",
            o,
        ]),
        "not a Radiance .hdr or OpenEXR image",
    );
    let junk = dir.join("junk.hdr");
    std::fs::write(&junk, b"not an image").expect("write");
    bad_input(
        &puppetry(&[
            "render",
            m,
            "--environment",
            junk.to_str().expect("utf-8"),
            "-o",
            o,
        ]),
        "not a usable .hdr or .exr environment",
    );
    bad_input(
        &puppetry(&[
            "render",
            m,
            "--environment",
            "studio",
            "--environment-intensity",
            "-1",
            "-o",
            o,
        ]),
        "environment_intensity",
    );
    bad_input(
        &puppetry(&[
            "render",
            m,
            "--environment",
            "none",
            "--background",
            "environment",
            "-o",
            o,
        ]),
        "background environment needs an environment",
    );
    // A suite case: `environment` relative to the suite file.
    let suite = dir.join("suite.toml");
    std::fs::write(
        &suite,
        format!(
            "[[case]]\nname = \"chrome\"\nmodel = {:?}\nenvironment = \"nowhere.hdr\"\ntimes = [0]\n",
            model.to_str().expect("utf-8")
        ),
    )
    .expect("suite");
    let out = puppetry(&[
        "test",
        suite.to_str().expect("utf-8"),
        "--out",
        dir.join("out").to_str().expect("utf-8"),
    ]);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_ne!(out.status.code(), Some(0), "{text}");
    let expected = dir.join("nowhere.hdr");
    assert!(
        text.contains(&expected.display().to_string()),
        "the missing file is named, resolved against the suite: {text}"
    );
}
