//! `diff` on files, and the PNG helpers (text chunks, colour types).

mod common;

use std::path::{Path, PathBuf};

use common::{Figure, add_noise, draw};
use image::{Rgba, RgbaImage};
use puppetry_regress::{
    ADAPTER_KEY, DRIVER_KEY, DiffError, PngMetadata, ReadPngError, Thresholds, diff, read_png,
    write_png,
};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("diff-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn diff_passes_noise_and_fails_a_moved_limb() {
    let d = dir("basic");
    let base = draw(&Figure::default());
    write_png(&d.join("a.png"), &base, &[]).unwrap();
    write_png(&d.join("noisy.png"), &add_noise(&base, 3), &[]).unwrap();
    write_png(
        &d.join("moved.png"),
        &draw(&Figure {
            limb_degrees: 70.0,
            ..Figure::default()
        }),
        &[],
    )
    .unwrap();

    let same = diff(
        &d.join("a.png"),
        &d.join("a.png"),
        None,
        Thresholds::default(),
    )
    .unwrap();
    assert!(same.comparison.identical);
    assert_eq!(same.exit_code(), 0);
    assert!(same.report().ends_with("PASS"), "{}", same.report());

    let noisy = diff(
        &d.join("a.png"),
        &d.join("noisy.png"),
        None,
        Thresholds::default(),
    )
    .unwrap();
    assert_eq!(noisy.exit_code(), 0, "{}", noisy.report());

    let out = d.join("sub/heat.png");
    let moved = diff(
        &d.join("a.png"),
        &d.join("moved.png"),
        Some(&out),
        Thresholds::default(),
    )
    .unwrap();
    assert_eq!(moved.exit_code(), 1);
    assert!(moved.report().contains("FAIL: "), "{}", moved.report());
    assert!(moved.report().contains("foreground"), "{}", moved.report());
    let (heat, _) = read_png(&out).unwrap();
    assert_eq!(heat, moved.comparison.heat_map());

    // Looser limits from the command line let the same pair pass.
    let loose = Thresholds {
        mean: 0.5,
        p99: 1.0,
        percentile: 0.99,
    };
    assert_eq!(
        diff(&d.join("a.png"), &d.join("moved.png"), None, loose)
            .unwrap()
            .exit_code(),
        0
    );
}

#[test]
fn diff_errors_exit_two() {
    let d = dir("errors");
    write_png(&d.join("small.png"), &RgbaImage::new(4, 4), &[]).unwrap();
    write_png(&d.join("big.png"), &RgbaImage::new(5, 4), &[]).unwrap();
    std::fs::write(d.join("junk.png"), b"not a png").unwrap();
    let t = Thresholds::default();
    let e = diff(&d.join("small.png"), &d.join("big.png"), None, t).unwrap_err();
    assert!(matches!(e, DiffError::Compare(_)));
    assert!(
        e.to_string().contains("5x4") && e.to_string().contains("4x4"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
    let e = diff(&d.join("small.png"), &d.join("junk.png"), None, t).unwrap_err();
    assert!(
        matches!(e, DiffError::Read(ReadPngError::Decode { .. })),
        "{e:?}"
    );
    assert_eq!(e.exit_code(), 2);
    let e = diff(&d.join("nope.png"), &d.join("small.png"), None, t).unwrap_err();
    assert!(matches!(e, DiffError::Read(ReadPngError::Read(_))), "{e:?}");
}

#[test]
fn text_chunks_round_trip_and_writes_are_deterministic() {
    let d = dir("text");
    let img = draw(&Figure {
        background: [0, 0, 0, 0],
        ..Figure::default()
    });
    let text = [
        (ADAPTER_KEY, "llvmpipe (LLVM 19.1.7, 256 bits)"),
        (DRIVER_KEY, "Mesa 25.0.7"),
    ];
    write_png(&d.join("a.png"), &img, &text).unwrap();
    write_png(&d.join("b.png"), &img, &text).unwrap();
    assert_eq!(
        std::fs::read(d.join("a.png")).unwrap(),
        std::fs::read(d.join("b.png")).unwrap()
    );
    let (back, chunks) = read_png(&d.join("a.png")).unwrap();
    assert_eq!(back, img);
    assert_eq!(
        PngMetadata::from_chunks(&chunks),
        PngMetadata {
            adapter: Some(text[0].1.into()),
            driver: Some(text[1].1.into())
        }
    );
}

#[test]
fn metadata_reads_other_keyword_spellings() {
    let chunks = vec![
        ("Software".to_owned(), "puppetry".to_owned()),
        ("wgpu-adapter".to_owned(), "llvmpipe".to_owned()),
        ("Driver Info".to_owned(), "Mesa".to_owned()),
    ];
    let m = PngMetadata::from_chunks(&chunks);
    assert_eq!(m.adapter.as_deref(), Some("llvmpipe"));
    assert_eq!(m.driver.as_deref(), Some("Mesa"));
    assert_eq!(PngMetadata::from_chunks(&[]), PngMetadata::default());
}

#[test]
fn reads_grey_rgb_and_sixteen_bit_pngs_as_rgba8() {
    let d = dir("colour-types");
    let write = |name: &str, colour: png::ColorType, depth: png::BitDepth, data: &[u8]| {
        let path = d.join(name);
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut e = png::Encoder::new(file, 2, 1);
        e.set_color(colour);
        e.set_depth(depth);
        let mut w = e.write_header().unwrap();
        w.write_image_data(data).unwrap();
        w.finish().unwrap();
        read_png(&path).unwrap().0
    };
    let grey = write(
        "grey.png",
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &[10, 200],
    );
    assert_eq!(grey.get_pixel(1, 0), &Rgba([200, 200, 200, 255]));
    let ga = write(
        "ga.png",
        png::ColorType::GrayscaleAlpha,
        png::BitDepth::Eight,
        &[10, 20, 30, 40],
    );
    assert_eq!(ga.get_pixel(1, 0), &Rgba([30, 30, 30, 40]));
    let rgb = write(
        "rgb.png",
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &[1, 2, 3, 4, 5, 6],
    );
    assert_eq!(rgb.get_pixel(0, 0), &Rgba([1, 2, 3, 255]));
    let rgba16 = write(
        "rgba16.png",
        png::ColorType::Rgba,
        png::BitDepth::Sixteen,
        &[
            0xAB, 0xCD, 0x12, 0x34, 0, 0, 0xFF, 0xFF, 1, 0, 2, 0, 3, 0, 4, 0,
        ],
    );
    assert_eq!(rgba16.get_pixel(0, 0), &Rgba([0xAB, 0x12, 0, 0xFF]));
    assert_eq!(rgba16.get_pixel(1, 0), &Rgba([1, 2, 3, 4]));
}
