//! The KHR_materials_* layers (issue 14) through the built binary, on quads the test writes,
//! against closed forms and an independent reference: under a uniform environment of
//! radiance L the centre of a quad seen head-on reflects F0 · L, so IOR, specular and
//! clearcoat give known numbers; transmission shows the half of a two-tone sky that lies
//! behind the quad, tinted by the volume's Beer-Lambert attenuation, and an opaque quad
//! behind it; iridescence
//! matches thin-film interference (the Airy sum integrated over the CIE 1931 observer,
//! computed here independently of the shader's Fourier-space model); anisotropy stretches a
//! point light's highlight along its direction. Needs a GPU adapter (lavapipe in CI) and
//! FAILS without one.

mod common;

use common::{
    bin_name, centre, linear, ok, puppetry, quad_doc, quad_with, render_front, temp, write_gltf,
    write_halves_hdr, write_hdr,
};
use serde_json::{Value, json};
use std::path::Path;

/// A black dielectric (roughness 0) with `extensions`: only the reflection is seen.
fn black(extensions: Value) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0],
        "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": extensions})
}

#[track_caller]
fn near(got: [f32; 3], want: [f32; 3], tol: f32, what: &str) {
    assert!(
        got.iter().zip(&want).all(|(g, w)| (g - w).abs() <= tol),
        "{what}: got {got:?}, want {want:?} ± {tol}"
    );
}

#[test]
fn ior_specular_clearcoat_and_sheen_reflect_their_closed_forms() {
    let dir = temp("layers");
    let hdr = dir.join("half.hdr");
    // RGBE (128, 128, 128, 128): L = 0.5 in every direction.
    write_hdr(&hdr, 64, 32, [128, 128, 128, 128]);
    let env = ["--environment", hdr.to_str().expect("utf-8")];
    let l = 0.5;
    let f0 = |ior: f32| ((ior - 1.0) / (ior + 1.0)).powi(2);
    let sheen_albedo = {
        // three.js r187's fit of the Charlie sheen's directional albedo at n·v = 1,
        // roughness 0.5 (IBLSheenBRDF in lights_physical_pars_fragment): exp(a + b).
        let r: f32 = 0.5;
        let r_inv = 1.0 / (r + 0.1);
        let a = -1.9362 + 1.0678 * r + 0.4573 * r * r - 0.8469 * r_inv;
        let b = -0.6014 + 0.5538 * r - 0.4670 * r * r - 0.1255 * r_inv;
        (a + b).exp()
    };
    let cases: [(&str, Value, [f32; 3]); 7] = [
        ("plain", json!({}), [l * f0(1.5); 3]),
        (
            "ior 2",
            json!({"KHR_materials_ior": {"ior": 2.0}}),
            [l * f0(2.0); 3],
        ),
        (
            "ior 1",
            json!({"KHR_materials_ior": {"ior": 1.0}}),
            [0.0; 3],
        ),
        (
            "specular 0",
            json!({"KHR_materials_specular": {"specularFactor": 0.0}}),
            [0.0; 3],
        ),
        (
            "specular red",
            json!({"KHR_materials_specular": {"specularColorFactor": [1.0, 0.0, 0.0]}}),
            [l * f0(1.5), 0.0, 0.0],
        ),
        (
            // The base's F0 · L, dimmed by the coat's Fresnel (0.04), plus the coat's own.
            "clearcoat",
            json!({"KHR_materials_clearcoat": {"clearcoatFactor": 1.0}}),
            [l * 0.04 * (1.0 - 0.04) + l * 0.04; 3],
        ),
        (
            // The base less what the sheen reflects (1 - max(sheen colour) · albedo), plus
            // L times the albedo.
            "sheen",
            json!({"KHR_materials_sheen": {"sheenColorFactor": [1.0, 1.0, 1.0],
                "sheenRoughnessFactor": 0.5}}),
            [l * 0.04 * (1.0 - sheen_albedo) + l * sheen_albedo; 3],
        ),
    ];
    for (i, (what, ext, want)) in cases.into_iter().enumerate() {
        let model = dir.join(format!("case{i}.gltf"));
        quad_with(&model, black(ext));
        let got = centre(&model, &env, &dir.join(format!("case{i}.png")));
        // 8-bit output: about ±0.0005 at 0.02 linear; half-float maps and the table's
        // bilinear lookup take the rest.
        near(got, want, 0.003, what);
    }
}

#[test]
fn transmission_shows_the_sky_behind_attenuated_by_the_volume() {
    let dir = temp("transmission");
    // Bright (0.5) where u < 0.5, towards -Z, behind the quad; dark towards the camera.
    // Shown as the background, so that the scene behind the quad is that sky.
    let halves = dir.join("halves.hdr");
    write_halves_hdr(&halves);
    let env = [
        "--environment",
        halves.to_str().expect("utf-8"),
        "--background",
        "environment",
    ];
    let white = |extensions: Value| {
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": extensions})
    };
    // Seen through: L (1 - F0) at normal incidence; the reflection is of the dark half.
    let through = 0.5 * (1.0 - 0.04);
    let cases: [(&str, Value, [f32; 3]); 4] = [
        ("opaque", json!({}), [0.0; 3]),
        (
            "transmission 1",
            json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}}),
            [through; 3],
        ),
        (
            "transmission 0.5",
            json!({"KHR_materials_transmission": {"transmissionFactor": 0.5}}),
            [through * 0.5; 3],
        ),
        (
            // Beer-Lambert: colour^(thickness / distance) = 0.5^2 in red after 1 m at 0.5 m.
            "volume",
            json!({"KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_volume": {"thicknessFactor": 1.0, "attenuationDistance": 0.5,
                    "attenuationColor": [0.5, 1.0, 1.0]}}),
            [through * 0.25, through, through],
        ),
    ];
    for (i, (what, ext, want)) in cases.into_iter().enumerate() {
        let model = dir.join(format!("t{i}.gltf"));
        quad_with(&model, white(ext));
        let got = centre(&model, &env, &dir.join(format!("t{i}.png")));
        near(got, want, 0.01, what);
    }
    // A transmission texture (R): black on the left half, white on the right (nearest
    // filtering), so only the right half is seen through.
    let model = dir.join("textured.gltf");
    image::RgbaImage::from_fn(2, 1, |x, _| {
        if x == 0 {
            image::Rgba([0, 0, 0, 255])
        } else {
            image::Rgba([255, 255, 255, 255])
        }
    })
    .save(dir.join("halves.png"))
    .expect("write png");
    let (mut doc, bin) = quad_doc(
        &bin_name(&model),
        white(
            json!({"KHR_materials_transmission": {"transmissionFactor": 1.0,
            "transmissionTexture": {"index": 0}}}),
        ),
    );
    doc["images"] = json!([{"uri": "halves.png"}]);
    doc["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
    doc["textures"] = json!([{"source": 0, "sampler": 0}]);
    write_gltf(&model, &doc, &bin);
    let png = dir.join("textured.png");
    centre(&model, &env, &png);
    let img = image::open(&png).expect("png").to_rgba8();
    let left = linear(img.get_pixel(12, 16)[0]);
    let right = linear(img.get_pixel(20, 16)[0]);
    assert!(left < 0.01, "opaque half: {left}");
    assert!((right - through).abs() < 0.01, "transmitting half: {right}");
}

/// Two quads facing +Z: `front` (1 m, at z = 0) before an opaque red one twice its size
/// half a metre behind it.
fn glass_before_red(path: &Path, front: Value) {
    let (mut doc, bin) = quad_doc(&bin_name(path), front);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    doc["nodes"] = json!([{"mesh": 0},
        {"mesh": 1, "translation": [0.0, 0.0, -0.5], "scale": [2.0, 2.0, 1.0]}]);
    let primitive = doc["meshes"][0]["primitives"][0].clone();
    let mut red = primitive;
    red["material"] = json!(1);
    doc["meshes"] = json!([doc["meshes"][0].clone(), {"primitives": [red]}]);
    doc["materials"] = json!([doc["materials"][0].clone(),
        {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}]);
    write_gltf(path, &doc, &bin);
}

#[test]
fn transmission_shows_the_objects_behind() {
    let dir = temp("transmission_objects");
    let grey = dir.join("grey.hdr");
    write_hdr(&grey, 8, 4, [128, 128, 128, 128]); // uniform radiance 0.5
    let env = ["--environment", grey.to_str().expect("utf-8")];
    let glass = |extensions: Value| {
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": extensions})
    };
    // The red quad seen directly (a corner the glass does not cover) and through the glass
    // (the centre): the same red, less the glass's reflectance (F0 0.04 at normal incidence),
    // plus the grey environment that reflectance mirrors.
    let render = |name: &str, front: Value| -> image::RgbaImage {
        let model = dir.join(format!("{name}.gltf"));
        glass_before_red(&model, front);
        let png = dir.join(format!("{name}.png"));
        centre(&model, &env, &png);
        image::open(&png).expect("png").to_rgba8()
    };
    let lin = |p: &image::Rgba<u8>| [0, 1, 2].map(|c| linear(p[c]));
    let img = render(
        "clear",
        glass(json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}})),
    );
    let direct = lin(img.get_pixel(6, 16));
    assert!(
        direct[0] > 0.3 && direct[1] < 0.05,
        "the red quad seen directly: {direct:?}"
    );
    let through = lin(img.get_pixel(16, 16));
    near(
        through,
        [
            direct[0] * 0.96 + 0.02,
            direct[1] * 0.96 + 0.02,
            direct[2] * 0.96 + 0.02,
        ],
        0.02,
        "red through clear glass",
    );
    // An opaque quad in its place hides the red: white under the grey environment.
    let img = render("opaque", glass(json!({})));
    let hidden = lin(img.get_pixel(16, 16));
    assert!(
        hidden[1] > 0.3 && (hidden[0] - hidden[1]).abs() < 0.05,
        "an opaque white quad in front: {hidden:?}"
    );
    // A volume whose attenuation keeps red (Beer-Lambert: 0.5^(1 / 0.5) = 0.25 in green
    // and blue, which there is none of behind): the red comes through unchanged.
    let img = render(
        "volume",
        glass(
            json!({"KHR_materials_transmission": {"transmissionFactor": 1.0},
            "KHR_materials_volume": {"thicknessFactor": 0.1, "attenuationDistance": 0.05,
                "attenuationColor": [1.0, 0.5, 0.5]}}),
        ),
    );
    near(
        lin(img.get_pixel(16, 16)),
        through,
        0.02,
        "red through a red-keeping volume",
    );
    // One that takes red out: the quad behind goes dark.
    let img = render(
        "green volume",
        glass(
            json!({"KHR_materials_transmission": {"transmissionFactor": 1.0},
            "KHR_materials_volume": {"thicknessFactor": 0.1, "attenuationDistance": 0.05,
                "attenuationColor": [0.2, 1.0, 1.0]}}),
        ),
    );
    let dark = lin(img.get_pixel(16, 16));
    assert!(
        dark[0] < through[0] * 0.1 + 0.03,
        "red through a volume that absorbs it (0.2^2 = 0.04): {dark:?} vs {through:?}"
    );
}

#[test]
fn clear_glass_over_a_transparent_background_is_half_transparent_white() {
    // As three.js r187 clears its transmission target: white at half coverage.
    let dir = temp("transmission_transparent");
    let grey = dir.join("grey.hdr");
    write_hdr(&grey, 8, 4, [128, 128, 128, 128]);
    let model = dir.join("glass.gltf");
    quad_with(
        &model,
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.0},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}}),
    );
    let png = dir.join("glass.png");
    let env = grey.to_str().expect("utf-8");
    centre(
        &model,
        &["--environment", env, "--background", "transparent"],
        &png,
    );
    let p = *image::open(&png).expect("png").to_rgba8().get_pixel(16, 16);
    assert!((120..=136).contains(&p[3]), "alpha {p:?}");
    // (1 - F0) · 0.5 premultiplied white plus the mirrored grey (0.04 · 0.5) is 0.5 linear,
    // sRGB 188, over alpha one half: white once unpremultiplied (from the 8-bit sRGB bytes,
    // as a browser reads three.js's canvas: its fixture has (255, 255, 255, 128) there).
    assert_eq!(&p.0[..3], &[255, 255, 255], "colour {p:?}");
}

/// CIE 1931 colour matching functions (x̄, ȳ, z̄) at `nm`: the multi-lobe Gaussian fit of
/// Wyman, Sloan and Shirley 2013 (JCGT 2(2)).
fn cie(nm: f64) -> [f64; 3] {
    let g = |mu: f64, s1: f64, s2: f64| {
        let s = if nm < mu { s1 } else { s2 };
        (-0.5 * ((nm - mu) / s).powi(2)).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// Linear Rec. 709 reflectance of a film of index `n1` and `d` nm on a base of index `n2`,
/// at normal incidence from air: the Airy sum r = (r₁₂ + r₂₃ e^{iδ}) / (1 + r₁₂ r₂₃ e^{iδ}),
/// δ = 4π n₁ d / λ, |r|² integrated over 380..780 nm against the CIE observer, relative to
/// a perfect reflector per channel.
fn thin_film_rgb(n1: f64, n2: f64, d: f64) -> [f32; 3] {
    let r12 = (1.0 - n1) / (1.0 + n1);
    let r23 = (n1 - n2) / (n1 + n2);
    let to_rgb = [
        [3.2404542, -1.5371385, -0.4985314],
        [-0.9692660, 1.8760108, 0.0415560],
        [0.0556434, -0.2040259, 1.0572252],
    ];
    let (mut xyz, mut white) = ([0.0f64; 3], [0.0f64; 3]);
    for step in 0..=400 {
        let nm = 380.0 + f64::from(step);
        let delta = 4.0 * std::f64::consts::PI * n1 * d / nm;
        let (c, s) = (delta.cos(), delta.sin());
        // numerator r12 + r23 e^{iδ}, denominator 1 + r12 r23 e^{iδ}
        let (nr, ni) = (r12 + r23 * c, r23 * s);
        let (dr, di) = (1.0 + r12 * r23 * c, r12 * r23 * s);
        let reflectance = (nr * nr + ni * ni) / (dr * dr + di * di);
        let cmf = cie(nm);
        for k in 0..3 {
            xyz[k] += reflectance * cmf[k];
            white[k] += cmf[k];
        }
    }
    let rgb = |v: [f64; 3]| to_rgb.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2]);
    let (a, w) = (rgb(xyz), rgb(white));
    [0, 1, 2].map(|k| (a[k] / w[k]) as f32)
}

#[test]
fn iridescence_matches_thin_film_interference() {
    let dir = temp("iridescence");
    let hdr = dir.join("half.hdr");
    write_hdr(&hdr, 64, 32, [128, 128, 128, 128]);
    let env = ["--environment", hdr.to_str().expect("utf-8")];
    let film = |nm: f32| {
        black(
            json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0,
            "iridescenceIor": 1.3, "iridescenceThicknessMaximum": nm}}),
        )
    };
    for nm in [250.0f32, 400.0, 550.0] {
        let model = dir.join(format!("film{nm}.gltf"));
        quad_with(&model, film(nm));
        let got = centre(&model, &env, &dir.join(format!("film{nm}.png")));
        let want = thin_film_rgb(1.3, 1.5, f64::from(nm)).map(|r| 0.5 * r);
        println!("{nm} nm: puppetry {got:?}, Airy/CIE {want:?}");
        near(got, want, 0.006, &format!("film of {nm} nm"));
    }
    // Without a film (thickness 0) the plain dielectric's grey F0 · L.
    let model = dir.join("film0.gltf");
    quad_with(&model, film(0.0));
    let got = centre(&model, &env, &dir.join("film0.png"));
    near(got, [0.02; 3], 0.003, "no film");
}

/// The brightness-weighted spread (σx, σy) in pixels of the pixels brighter than half the
/// brightest red value of `png`.
fn highlight_spread(png: &Path) -> (f32, f32) {
    let img = image::open(png).expect("png").to_rgba8();
    let max = img.pixels().map(|p| p[0]).max().unwrap_or(0);
    let (mut w, mut sx, mut sy, mut sxx, mut syy) = (0.0f32, 0.0, 0.0, 0.0, 0.0);
    for (x, y, p) in img.enumerate_pixels() {
        if p[0] > max / 2 {
            let v = f32::from(p[0]);
            let (x, y) = (x as f32, y as f32);
            w += v;
            sx += v * x;
            sy += v * y;
            sxx += v * x * x;
            syy += v * y * y;
        }
    }
    let (mx, my) = (sx / w, sy / w);
    ((sxx / w - mx * mx).sqrt(), (syy / w - my * my).sqrt())
}

#[test]
fn anisotropy_stretches_a_highlight_along_its_direction() {
    let dir = temp("anisotropy");
    let black_env = dir.join("black.hdr");
    write_hdr(&black_env, 64, 32, [0, 0, 0, 0]);
    let spread = |name: &str, anisotropy: Value| {
        let model = dir.join(format!("{name}.gltf"));
        let material = json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 1.0, "roughnessFactor": 0.35},
            "extensions": {"KHR_materials_anisotropy": anisotropy}});
        let (mut doc, bin) = quad_doc(&bin_name(&model), material);
        // A point light 0.6 m in front of the quad's centre.
        doc["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_anisotropy"]);
        doc["extensions"] =
            json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 1.0}]}});
        doc["nodes"] = json!([{"mesh": 0}, {"translation": [0.0, 0.0, 0.6],
            "extensions": {"KHR_lights_punctual": {"light": 0}}}]);
        doc["scenes"] = json!([{"nodes": [0, 1]}]);
        write_gltf(&model, &doc, &bin);
        let png = dir.join(format!("{name}.png"));
        render_front(
            &model,
            "96x96",
            &[
                "--lights",
                "scene",
                "--environment",
                black_env.to_str().expect("utf-8"),
            ],
            &png,
        );
        highlight_spread(&png)
    };
    let (ix, iy) = spread("isotropic", json!({}));
    let (ax, ay) = spread("along-x", json!({"anisotropyStrength": 0.8}));
    let (bx, by) = spread(
        "along-y",
        json!({"anisotropyStrength": 0.8, "anisotropyRotation": std::f32::consts::FRAC_PI_2}),
    );
    println!("σ isotropic ({ix}, {iy}), along x ({ax}, {ay}), along y ({bx}, {by})");
    assert!(
        (ix / iy - 1.0).abs() < 0.1,
        "round without anisotropy: {ix} × {iy}"
    );
    assert!(
        ax / ay > 1.5,
        "stretched along the tangent (+X): {ax} × {ay}"
    );
    assert!(
        by / bx > 1.5,
        "turned by 90°, along the bitangent: {bx} × {by}"
    );
}

#[test]
fn info_lists_the_layers_each_material_uses() {
    let out = puppetry(&["info", "assets/materials.glb", "--json"]);
    ok(&out);
    let v: Value = serde_json::from_slice(&out.stdout).expect("json");
    let ext = |i: usize| v["materials"][i]["extensions"].clone();
    assert_eq!(ext(0), json!([]));
    assert_eq!(ext(1), json!(["KHR_materials_clearcoat"]));
    assert_eq!(
        ext(8),
        json!(["KHR_materials_transmission", "KHR_materials_volume"])
    );
    let out = puppetry(&["info", "assets/materials.glb"]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("  5 \"iridescence\": KHR_materials_iridescence"),
        "{text}"
    );
    assert!(text.contains("  0 \"plain\"\n"), "{text}");
}
