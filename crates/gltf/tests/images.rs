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

/// The Fox compressed to KTX2 UASTC + Zstandard by basisu 1.16.4 (tests/fixtures/compressed).
const FOX_UASTC: &[u8] = include_bytes!("../../../tests/fixtures/compressed/Fox.uastc.glb");
/// CesiumMan's texture as KTX2 ETC1S (BasisLZ), 1024² with 11 mip levels.
const CESIUM_ETC1S: &[u8] =
    include_bytes!("../../../tests/fixtures/compressed/CesiumMan.etc1s.glb");

#[test]
fn ktx2_images_transcode_to_rgba8_and_large_ones_start_from_a_smaller_mip() {
    for (name, file, format) in [
        ("Fox.uastc.glb", FOX_UASTC, "KTX2 UASTC (Zstandard)"),
        ("CesiumMan.etc1s.glb", CESIUM_ETC1S, "KTX2 ETC1S (BasisLZ)"),
    ] {
        let a = import_slice(file, None, Path::new(name), &ImportOptions::default()).expect(name);
        assert!(a.warnings.is_empty(), "{name}: {:?}", a.warnings);
        let im = &a.images[0];
        assert_eq!(
            (im.width, im.height, im.rgba8.len()),
            (1024, 1024, 1024 * 1024 * 4)
        );
        assert_eq!(im.stored.format, format);
        assert_eq!((im.stored.width, im.stored.levels), (1024, 11));
        // Not a flat image: the transcoder produced the texture's content.
        let first = &im.rgba8[..4];
        assert!(im.rgba8.chunks(4).any(|p| p != first), "{name}: one colour");
        // Fitted to 256: mip level 2 is transcoded, not the 1024² base.
        let small = import_slice(file, None, Path::new(name), &with_max(256)).expect(name);
        assert_eq!((small.images[0].width, small.images[0].height), (256, 256));
        downscale_warning(
            &small,
            "1024×1024",
            "downscaled to 256×256 (from mip level 2)",
        );
        // 300 is between levels 1 (512) and 2 (256): level 1, area-downscaled to 300.
        let odd = import_slice(file, None, Path::new(name), &with_max(300)).expect(name);
        assert_eq!(odd.images[0].width, 300);
        downscale_warning(&odd, "1024×1024", "(from mip level 1)");
        // The budget is charged for the level transcoded: 256² × 4 fits 1 MiB, 1024² does not.
        let tight = ImportOptions {
            max_texture_dimension: 256,
            max_decoded_bytes: 1 << 21,
            ..ImportOptions::default()
        };
        import_slice(file, None, Path::new(name), &tight).expect("fits at level 2");
        let tight_full = ImportOptions {
            max_decoded_bytes: 1 << 21,
            ..ImportOptions::default()
        };
        let err = import_slice(file, None, Path::new(name), &tight_full).expect_err("too big");
        assert!(err.to_string().contains("/images/0"), "{err}");
    }
}

#[test]
fn broken_ktx2_images_are_errors_naming_the_image() {
    // The fixture's JSON and BIN, with the image's bytes changed in place.
    let json_len = u32::from_le_bytes(FOX_UASTC[12..16].try_into().expect("len")) as usize;
    let doc: serde_json::Value =
        serde_json::from_slice(&FOX_UASTC[20..20 + json_len]).expect("json");
    let bin_at = 20 + json_len + 8;
    let view = doc["images"][0]["bufferView"].as_u64().expect("view") as usize;
    let start = bin_at + doc["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0) as usize;
    let patched = |at: usize, bytes: &[u8]| {
        let mut f = FOX_UASTC.to_vec();
        f[start + at..start + at + bytes.len()].copy_from_slice(bytes);
        f
    };
    // Level 0's data: the first entry of the level index, at byte 80 of the KTX2 file.
    let level0 =
        u64::from_le_bytes(FOX_UASTC[start + 80..start + 88].try_into().expect("u64")) as usize;
    // The data format descriptor: its offset at byte 48; total size, block header, then
    // colour model, primaries, transfer, flags and the four texel block dimensions.
    let dfd =
        u32::from_le_bytes(FOX_UASTC[start + 48..start + 52].try_into().expect("u32")) as usize;
    let cases: [(&str, Vec<u8>, &str); 6] = [
        // Fuzz crash: level 0's uncompressedByteLength (byte 96) of 2^60 made basisu
        // allocate it before inflating the Zstandard frame, and abort.
        (
            "uncompressed length",
            patched(96, &(1u64 << 60).to_le_bytes()),
            "bytes uncompressed, but its 256×256 blocks",
        ),
        // Fuzz crash (fuzz/fuzz_targets/ktx2.rs): a texel block dimension byte of 255 made
        // ktx2 0.5.0's DFD parser overflow (`dim + 1`) and panic.
        (
            "dfd 255",
            patched(dfd + 4 + 8 + 4, &[255]),
            "texel block dimension",
        ),
        // Width (offset 20 of the KTX2 header) of 70000.
        ("huge", patched(20, &70000u32.to_le_bytes()), "KTX2"),
        // A broken identifier: neither KTX2 nor PNG/JPEG, though the mimeType says KTX2.
        (
            "identifier",
            patched(0, b"XXXX"),
            "mimeType is image/ktx2 but the bytes are not a KTX2 file",
        ),
        // The level index pointing past the file.
        ("level index", patched(80, &u64::MAX.to_le_bytes()), "KTX2"),
        // Level 0's Zstandard frame overwritten.
        (
            "payload",
            patched(level0, &[0xFF; 64]),
            "level 0 does not transcode",
        ),
    ];
    for (what, file, needle) in cases {
        let err = import_slice(&file, None, Path::new("fox.glb"), &ImportOptions::default())
            .expect_err(what)
            .to_string();
        assert!(
            err.contains("fox.glb") && err.contains("/images/0"),
            "{what}: {err}"
        );
        assert!(err.contains(needle), "{what}: {needle:?} not in {err}");
    }
}
