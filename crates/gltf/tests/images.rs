//! Images larger than `ImportOptions::max_texture_dimension` are downscaled at import
//! (area-averaged, aspect kept) with an `image-downscaled` warning; smaller ones are kept
//! bit for bit.

mod common;

use common::{base, encode_image, push_view, save, to_glb};
use puppetry_gltf::{Asset, ImportError, ImportOptions, WarningCode, import_slice};
use serde_json::json;
use std::path::Path;

fn import_image(encoded: &[u8], options: &ImportOptions) -> Result<Asset, ImportError> {
    let mut d = base();
    let v = push_view(&mut d, encoded);
    d.json["images"] = json!([{"bufferView": v, "mimeType": "image/png"}]);
    let bytes = to_glb(&d);
    save("image", &bytes);
    import_slice(&bytes, None, Path::new("image.glb"), options)
}

fn with_max(max: u32) -> ImportOptions {
    ImportOptions {
        max_texture_dimension: max,
        ..ImportOptions::default()
    }
}

/// The colour of 4×4 block `(bx, by)`.
fn block(bx: u32, by: u32) -> [u8; 4] {
    [
        (bx * 37 % 256) as u8,
        (by * 53 % 256) as u8,
        ((bx + by) * 11 % 256) as u8,
        (255 - bx) as u8,
    ]
}

#[track_caller]
fn downscale_warning(a: &Asset, from: &str, to: &str) {
    let w = a
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::ImageDownscaled)
        .unwrap_or_else(|| panic!("no image-downscaled warning: {:?}", a.warnings));
    assert_eq!(w.pointer, "/images/0");
    assert!(
        w.message.contains(&format!("image is {from}")) && w.message.contains(to),
        "{w}"
    );
}

#[test]
fn a_whole_ratio_averages_blocks_exactly() {
    let png = encode_image(256, 128, image::ImageFormat::Png, |x, y| {
        block(x / 4, y / 4)
    });
    let a = import_image(&png, &with_max(64)).unwrap_or_else(|e| panic!("{e}"));
    let img = &a.images[0];
    assert_eq!((img.width, img.height), (64, 32));
    for (i, px) in img.rgba8.chunks_exact(4).enumerate() {
        let (x, y) = (i as u32 % 64, i as u32 / 64);
        assert_eq!(px, block(x, y), "pixel {x},{y}");
    }
    downscale_warning(&a, "256×128", "downscaled to 64×32");
}

#[test]
fn a_fractional_ratio_keeps_the_aspect_and_a_constant_colour() {
    for (format, tolerance) in [(image::ImageFormat::Png, 0), (image::ImageFormat::Jpeg, 3)] {
        let encoded = encode_image(300, 200, format, |_, _| [200, 100, 50, 255]);
        let a = import_image(&encoded, &with_max(64)).unwrap_or_else(|e| panic!("{e}"));
        let img = &a.images[0];
        assert_eq!((img.width, img.height), (64, 43), "{format:?}");
        assert_eq!(img.rgba8.len(), 64 * 43 * 4);
        for px in img.rgba8.chunks_exact(4) {
            for (c, want) in px.iter().zip([200u8, 100, 50, 255]) {
                assert!(c.abs_diff(want) <= tolerance, "{format:?}: {px:?}");
            }
        }
        downscale_warning(&a, "300×200", "64×43");
    }
}

#[test]
fn sixteen_bit_and_grey_pngs_stream_through_the_downscaler() {
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(40, 80, |x, _| {
        image::Luma([if x < 20 { 0x4000 } else { 0xC000 }])
    });
    let mut png = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageLuma16(img)
        .write_to(&mut png, image::ImageFormat::Png)
        .expect("encode");
    let a = import_image(png.get_ref(), &with_max(8)).unwrap_or_else(|e| panic!("{e}"));
    let img = &a.images[0];
    assert_eq!((img.width, img.height), (4, 8));
    for row in img.rgba8.chunks_exact(16) {
        assert_eq!(&row[..8], &[0x40, 0x40, 0x40, 255, 0x40, 0x40, 0x40, 255]);
        assert_eq!(&row[8..], &[0xC0, 0xC0, 0xC0, 255, 0xC0, 0xC0, 0xC0, 255]);
    }
}

#[test]
fn images_within_the_limit_are_kept_bit_for_bit() {
    let png = encode_image(300, 200, image::ImageFormat::Png, |x, y| {
        [x as u8, y as u8, (x ^ y) as u8, 255]
    });
    for options in [ImportOptions::default(), with_max(300)] {
        let a = import_image(&png, &options).unwrap_or_else(|e| panic!("{e}"));
        assert!(a.warnings.is_empty(), "{:?}", a.warnings);
        let img = &a.images[0];
        assert_eq!((img.width, img.height), (300, 200));
        let want = image::load_from_memory(&png).expect("decode").into_rgba8();
        assert_eq!(img.rgba8, want.into_raw());
    }
}

#[test]
fn a_downscaled_image_counts_against_the_budget_at_its_kept_size() {
    // 2048² RGBA is 16 MiB decoded; 64² is 16 KiB. The budget allows 4 MiB.
    let png = encode_image(2048, 2048, image::ImageFormat::Png, |x, _| {
        [(x / 32) as u8, 0, 0, 255]
    });
    let options = ImportOptions {
        max_decoded_bytes: 4 << 20,
        max_texture_dimension: 64,
        ..ImportOptions::default()
    };
    let a = import_image(&png, &options).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((a.images[0].width, a.images[0].height), (64, 64));
    assert_eq!(&a.images[0].rgba8[..8], &[0, 0, 0, 255, 1, 0, 0, 255]);
    // Kept whole it is over the budget.
    let whole = ImportOptions {
        max_texture_dimension: u32::MAX,
        ..options
    };
    let e = import_image(&png, &whole).expect_err("over budget");
    assert!(
        e.to_string()
            .contains("more than the limit of 4194304 bytes"),
        "{e}"
    );
}

#[test]
fn images_over_16384_pixels_on_a_side_are_refused() {
    let png = encode_image(16385, 1, image::ImageFormat::Png, |_, _| [0, 0, 0, 255]);
    let e = import_image(&png, &ImportOptions::default()).expect_err("too wide");
    let msg = e.to_string();
    assert_eq!(e.pointer, "/images/0", "{msg}");
    assert!(
        msg.contains("16385×1 pixels is over the limit of 16384 on a side"),
        "{msg}"
    );
}

/// An oversized JPEG decodes at the DCT's own 1/8 scale: a 2048² JPEG fitted to 256² goes
/// through under a 4 MiB decode budget (its full-size pixels would need 12 MiB, which the
/// whole-image decode refuses), with the colours of each quarter kept.
#[test]
fn an_oversized_jpeg_decodes_at_a_dct_scale_within_a_small_budget() {
    let quarter = |x: u32, y: u32| match (x < 1024, y < 1024) {
        (true, true) => [200u8, 40, 40, 255],
        (false, true) => [40, 200, 40, 255],
        (true, false) => [40, 40, 200, 255],
        (false, false) => [220, 220, 220, 255],
    };
    let jpeg = encode_image(2048, 2048, image::ImageFormat::Jpeg, quarter);
    let options = ImportOptions {
        max_decoded_bytes: 4 << 20,
        ..with_max(256)
    };
    let a = import_image(&jpeg, &options).unwrap_or_else(|e| panic!("{e}"));
    let img = &a.images[0];
    assert_eq!((img.width, img.height), (256, 256));
    for (x, y) in [(60, 60), (200, 60), (60, 200), (200, 200)] {
        let i = ((y * 256 + x) * 4) as usize;
        let want = quarter(x * 8, y * 8);
        for c in 0..3 {
            assert!(
                img.rgba8[i + c].abs_diff(want[c]) <= 6,
                "pixel {x},{y}: {:?} vs {want:?}",
                &img.rgba8[i..i + 4]
            );
        }
    }
    downscale_warning(&a, "2048×2048", "downscaled to 256×256");
}
