//! Headless rendering through the command line on lavapipe (or any adapter): puppetry's own
//! regression suite, determinism, every output kind, and the comparison's sensitivity on
//! real renders. These tests need a GPU adapter and FAIL when there is none
//! (install lavapipe: `apt-get install -y mesa-vulkan-drivers`).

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

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("puppetry-render-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn model(rel: &str) -> String {
    root()
        .join("../shared/models")
        .join(rel)
        .to_str()
        .expect("utf-8")
        .to_owned()
}

#[test]
fn own_suite_passes_against_its_goldens() {
    let out_dir = temp("suite");
    let out = puppetry(&[
        "test",
        "tests/render/suite.toml",
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "suite failed:\n{err}");
    for f in ["summary.json", "junit.xml", "report.html"] {
        assert!(out_dir.join(f).is_file(), "{f} not written");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).expect("summary"))
            .expect("json");
    assert!(
        summary["passed"].as_u64().expect("passed") >= 30,
        "{summary}"
    );
    std::fs::remove_dir_all(out_dir).ok();
}

#[test]
fn same_command_writes_identical_bytes_and_records_the_adapter() {
    let d = temp("determinism");
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    let m = model("CesiumMan/CesiumMan.glb");
    for p in [&a, &b] {
        ok(&puppetry(&[
            "render",
            &m,
            "--clip",
            "0",
            "--time",
            "1.0",
            "--size",
            "96x96",
            "-o",
            p.to_str().expect("utf-8"),
        ]));
    }
    let (ba, bb) = (std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
    assert_eq!(ba, bb, "two runs of the same command differ");
    let chunks = puppetry_regress::read_png(&a).expect("read back").1;
    let meta = puppetry_regress::PngMetadata::from_chunks(&chunks);
    assert!(
        meta.adapter.as_deref().is_some_and(|s| !s.is_empty()),
        "no adapter chunk: {chunks:?}"
    );
    assert!(meta.driver.is_some(), "no driver chunk: {chunks:?}");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn the_demo_renders_without_a_model() {
    let d = temp("demo");
    let p = d.join("demo.png");
    let out = puppetry(&[
        "render",
        "--size",
        "64x64",
        "--json",
        "-o",
        p.to_str().expect("utf-8"),
    ]);
    ok(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json summary");
    assert_eq!(summary["clip"]["name"], "Walk");
    assert_eq!(summary["ik"][0]["ik"][0]["reached"], true, "{summary}");
    let (img, _) = puppetry_regress::read_png(&p).expect("demo png");
    assert_eq!((img.width(), img.height()), (64, 64));
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn sequences_gifs_apngs_and_contact_sheets() {
    let d = temp("sequences");
    let m = model("Fox/Fox.glb");
    let s = |p: &Path| p.to_str().expect("utf-8").to_owned();
    let common = [
        "render",
        m.as_str(),
        "--clip",
        "Walk",
        "--frames",
        "0..4",
        "--fps",
        "10",
        "--size",
        "48x48",
    ];
    let pattern = d.join("fox_####.png");
    ok(&puppetry(&[&common[..], &["-o", &s(&pattern)]].concat()));
    for i in 0..4 {
        assert!(
            d.join(format!("fox_{i:04}.png")).is_file(),
            "frame {i} missing"
        );
    }
    let folder = d.join("frames/");
    ok(&puppetry(&[&common[..], &["-o", &s(&folder)]].concat()));
    assert_eq!(std::fs::read_dir(&folder).expect("folder").count(), 4);
    let gif = d.join("fox.gif");
    ok(&puppetry(&[&common[..], &["-o", &s(&gif)]].concat()));
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).expect("gif"),
    ))
    .expect("gif decodes");
    use image::AnimationDecoder;
    assert_eq!(decoder.into_frames().count(), 4, "GIF frame count");
    let apng = d.join("fox.apng");
    ok(&puppetry(&[&common[..], &["-o", &s(&apng)]].concat()));
    let reader = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&apng).expect("apng"),
    ))
    .read_info()
    .expect("apng decodes");
    assert_eq!(
        reader.info().animation_control().map(|a| a.num_frames),
        Some(4)
    );
    let sheet = d.join("sheet.png");
    ok(&puppetry(
        &[&common[..], &["--contact-sheet", "2x2", "-o", &s(&sheet)]].concat(),
    ));
    let (img, _) = puppetry_regress::read_png(&sheet).expect("sheet");
    assert_eq!((img.width(), img.height()), (96, 96));
    // A single .png for several frames is refused with a hint.
    let out = puppetry(&[&common[..], &["-o", &s(&d.join("one.png"))]].concat());
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(d).ok();
}

/// The comparison on real renders: the lecture's planar arm with one joint turned 10°, a
/// colour shift, and a half-pixel camera move all fail the default thresholds; the same
/// render compared with itself passes.
#[test]
fn comparison_catches_one_joint_colour_and_camera_changes() {
    let d = temp("sensitivity");
    let s = |p: &Path| p.to_str().expect("utf-8").to_owned();
    let arm = |name: &str, theta: f32| {
        let rig = d.join(format!("{name}.toml"));
        std::fs::write(
            &rig,
            format!(
                "[[dh]]\nname = \"shoulder\"\njoint = \"revolute\"\ntheta_deg = {theta}\na = 0.6\n\
                 [[dh]]\nname = \"elbow\"\njoint = \"revolute\"\ntheta_deg = 30\na = 0.4\n"
            ),
        )
        .expect("rig");
        let glb = d.join(format!("{name}.glb"));
        ok(&puppetry(&["rig", &s(&rig), "-o", &s(&glb)]));
        glb
    };
    let (base, turned) = (arm("base", 20.0), arm("turned", 30.0));
    let render = |glb: &Path, out: &Path, extra: &[&str]| {
        let (g, o) = (s(glb), s(out));
        let shifted = extra == ["--pan-x", "0.0074"];
        let (eye, look) = if shifted {
            ("0.4074,0.6,2.2", "0.4074,0.4,0")
        } else {
            ("0.4,0.6,2.2", "0.4,0.4,0")
        };
        let mut args = vec![
            "render",
            &g,
            "--size",
            "128x128",
            "--eye",
            eye,
            "--look-at",
            look,
        ];
        args.extend_from_slice(&["-o", &o]);
        ok(&puppetry(&args));
    };
    let (a, b, c) = (d.join("a.png"), d.join("b.png"), d.join("c.png"));
    render(&base, &a, &[]);
    render(&turned, &b, &[]);
    let diff = |x: &Path, y: &Path| puppetry(&["diff", &s(x), &s(y)]).status.code();
    assert_eq!(diff(&a, &a), Some(0), "an image against itself");
    assert_eq!(diff(&a, &b), Some(1), "one joint turned by 10° must fail");
    // Half a pixel: the view is 128 px over roughly 1.9 m at the look-at distance.
    render(&base, &c, &["--pan-x", "0.0074"]);
    assert_eq!(diff(&a, &c), Some(1), "a half-pixel camera move must fail");
    // A colour shift of the drawn pixels.
    let (img, _) = puppetry_regress::read_png(&a).expect("a");
    let mut shifted = img.clone();
    let bg = *img.get_pixel(0, 0);
    for p in shifted.pixels_mut() {
        if *p != bg {
            p.0[0] = p.0[0].saturating_add(12);
        }
    }
    let e = d.join("e.png");
    shifted.save(&e).expect("save");
    assert_eq!(diff(&a, &e), Some(1), "a colour shift must fail");
    // Noise of ±1/255 on every channel passes.
    let mut noisy = img.clone();
    let mut seed = 12345u32;
    for p in noisy.pixels_mut() {
        for ch in 0..3 {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let delta = (seed >> 30) as i16 - 1; // -1, 0, 1 (and 2 → clamp to 1)
            p.0[ch] = (p.0[ch] as i16 + delta.min(1)).clamp(0, 255) as u8;
        }
    }
    let n = d.join("n.png");
    noisy.save(&n).expect("save");
    assert_eq!(diff(&a, &n), Some(0), "noise-level changes must pass");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn bad_render_requests_fail_cleanly() {
    let d = temp("bad");
    let o = d.join("x.png");
    let o = o.to_str().expect("utf-8");
    let m = model("Fox/Fox.glb");
    for (args, code) in [
        (vec!["render", m.as_str(), "--clip", "Moonwalk", "-o", o], 2),
        (vec!["render", m.as_str(), "--size", "0x10", "-o", o], 2),
        (
            vec!["render", m.as_str(), "--background", "1,2", "-o", o],
            2,
        ),
        (vec!["render", m.as_str(), "--msaa", "3", "-o", o], 2),
        (vec!["render", "/nonexistent.glb", "-o", o], 2),
        (
            vec![
                "render",
                m.as_str(),
                "--adapter",
                "no-such-adapter-xyz",
                "-o",
                o,
            ],
            1,
        ),
    ] {
        let out = puppetry(&args);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
    let out = puppetry(&[
        "render",
        m.as_str(),
        "--adapter",
        "no-such-adapter-xyz",
        "-o",
        o,
    ]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("mesa-vulkan-drivers"),
        "no lavapipe hint"
    );
    std::fs::remove_dir_all(d).ok();
}
