//! `--environment studio|none|FILE.hdr` (image-based lighting, issue 14; studio is the
//! default) through the built
//! binary, against closed forms on a quad the test writes: the white furnace — a white
//! metal of any roughness under a uniform environment of radiance L reflects exactly L (the
//! split sum with multiple-scattering compensation conserves energy) — intensity scaling,
//! `--background environment`, and bad input. Needs a GPU adapter (lavapipe in CI) and FAILS without one.

mod common;

use common::{bad_input, centre, puppetry, quad, temp, write_halves_hdr, write_hdr};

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
    write_halves_hdr(&halves);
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
    let square = dir.join("square.hdr");
    write_hdr(&square, 32, 32, [128, 128, 128, 128]);
    let png_as_hdr = dir.join("ldr.hdr");
    image::RgbImage::from_pixel(64, 32, image::Rgb([128, 128, 128]))
        .save_with_format(&png_as_hdr, image::ImageFormat::Png)
        .expect("write png");
    let junk = dir.join("junk.hdr");
    std::fs::write(&junk, b"not an image").expect("write");
    let path = |p: &std::path::Path| p.to_str().expect("utf-8").to_owned();
    let cases: [(Vec<String>, &str); 6] = [
        (
            vec!["--environment".into(), "no-such.hdr".into()],
            "no-such.hdr",
        ),
        (
            vec!["--environment".into(), path(&square)],
            "not an equirectangular (2:1) environment",
        ),
        (
            vec!["--environment".into(), path(&png_as_hdr)],
            "not a Radiance .hdr or OpenEXR image",
        ),
        (
            vec!["--environment".into(), path(&junk)],
            "not a usable .hdr or .exr environment",
        ),
        (
            ["--environment", "studio", "--environment-intensity", "-1"]
                .map(String::from)
                .to_vec(),
            "environment_intensity",
        ),
        (
            ["--environment", "none", "--background", "environment"]
                .map(String::from)
                .to_vec(),
            "background environment needs an environment",
        ),
    ];
    for (flags, needle) in &cases {
        let mut args = vec!["render", m, "-o", o];
        args.extend(flags.iter().map(String::as_str));
        bad_input(&puppetry(&args), needle);
    }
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
