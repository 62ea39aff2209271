//! Images: bytes from a URI or buffer view, decoded (PNG or JPEG) to RGBA8 within limits,
//! and downscaled when larger than [`ImportOptions::max_texture_dimension`].
//!
//! ```text
//!  uri / bufferView ─▶ bytes ─▶ header: format, size
//!     fits ──────────────────────────▶ image crate decode (Limits) ─▶ RGBA8
//!     too large, PNG (not interlaced) ▶ png rows, one at a time ─▶ AreaDownscaler ─▶ RGBA8
//!     too large, JPEG ───────────────▶ jpeg-decoder at 1/8, 1/4 or 1/2 scale (the DCT's own
//!                                       downscale, ≥ the fitted size) ─▶ AreaDownscaler ─▶ RGBA8
//!     too large, interlaced PNG, CMYK or 16-bit JPEG ─▶ image crate decode (Limits)
//!                                       ─▶ AreaDownscaler ─▶ RGBA8
//!  KTX2 (KHR_texture_basisu) ─▶ basisu transcoder: the first mip level that fits (the
//!                                       smallest when none does) ─▶ RGBA32 ─▶ AreaDownscaler
//!                                       when still too large ─▶ RGBA8
//! ```
//!
//! KTX2 images carry ETC1S (BasisLZ) or UASTC (optionally Zstandard) data; they are
//! transcoded on the CPU to RGBA8 by the pure-Rust `basisu` crate (a port of Binomial's
//! reference transcoder), so every adapter, lavapipe included, gets plain RGBA8 and the
//! renderer makes its own mipmaps; the file's mip chain is used only to skip levels larger
//! than the maximum texture dimension.
//!
//! Peak memory of decoding: an image that fits holds its decoded pixels once; an oversized
//! PNG a few rows of it plus the output; an oversized JPEG its pixels at the DCT scale (at
//! most 4× the output's per side, so a 16384² JPEG fitted to 2048² decodes at 2048², not
//! 16384²) plus the output; an interlaced PNG its decoded pixels (at most
//! [`MAX_DECODE_ALLOC`]) plus the output.

use super::buffers::{read_error, view_of};
use super::downscale::{AreaDownscaler, fitted_size};
use super::{Ctx, R, fail, invalid};
#[cfg(doc)]
use crate::ImportOptions;
use crate::asset::{Image, StoredImage};
use crate::error::ImportErrorKind as K;
use crate::uri;
use crate::warning::WarningCode as W;
use std::borrow::Cow;

/// Largest image side decoded at all, in pixels.
pub(super) const MAX_IMAGE_SIDE: u32 = 16384;

/// Most bytes one image decoder may allocate (1 GiB: a 16384² RGBA8 image).
pub(super) const MAX_DECODE_ALLOC: u64 = 1 << 30;

impl Ctx<'_> {
    pub(super) fn image(&mut self, i: usize) -> R<Image> {
        let doc = self.doc;
        let im = doc
            .images
            .get(i)
            .ok_or_else(|| invalid("/images", "image vanished"))?;
        let ptr = format!("/images/{i}");
        if im.uri.is_some() && im.buffer_view.is_some() {
            self.warnings.push(
                W::ImageUriAndBufferView,
                &ptr,
                "image has both uri and bufferView (only one is allowed); the uri is used",
            );
        }
        if im.uri.is_none() && im.buffer_view.is_some() && im.mime_type.is_none() {
            self.warnings.push(
                W::ImageBufferViewWithoutMimeType,
                &ptr,
                "image in a bufferView has no mimeType (required there); the format is guessed from its bytes",
            );
        }
        let (bytes, name): (Cow<'_, [u8]>, String) = match (&im.uri, im.buffer_view) {
            (Some(u), _) => {
                let uri_ptr = format!("{ptr}/uri");
                let resolved = uri::resolve(u, self.base_dir, self.budget.remaining())
                    .map_err(|(uri, reason)| fail(&uri_ptr, K::Uri { uri, reason }))?;
                let data = match resolved {
                    uri::Resolved::Data(d) => d,
                    uri::Resolved::File(path) => {
                        let spent = self.budget.used;
                        let data = puppetry_io::read_limited(&path, self.budget.remaining())
                            .map_err(|e| fail(&uri_ptr, read_error(e, spent)))?;
                        self.budget.take(data.len() as u64, &uri_ptr)?;
                        data
                    }
                };
                let name = if im.name.is_empty() && !u.starts_with("data:") {
                    u.clone()
                } else {
                    im.name.clone()
                };
                (Cow::Owned(data), name)
            }
            (None, Some(bv)) => {
                let (data, _) = view_of(doc, &self.buffers, bv, &format!("{ptr}/bufferView"))?;
                (Cow::Borrowed(data), im.name.clone())
            }
            (None, None) => return Err(invalid(ptr, "image has neither uri nor bufferView")),
        };
        let max = self.options.max_texture_dimension.max(1);
        let stored_bytes = bytes.len() as u64;
        if bytes.starts_with(&KTX2_IDENTIFIER) {
            return ktx2(&bytes, name, max, &ptr, self.budget, &mut self.warnings);
        }
        if im.mime_type.as_deref() == Some("image/ktx2") {
            return Err(fail(
                &ptr,
                K::Image("mimeType is image/ktx2 but the bytes are not a KTX2 file".into()),
            ));
        }
        let alloc = self.budget.remaining().clamp(1 << 20, MAX_DECODE_ALLOC);
        let (format, width, height) = header(&bytes, &ptr)?;
        let (fit_w, fit_h) = fitted_size(width, height, max);
        let rgba = if (fit_w, fit_h) == (width, height) {
            // Budget first: the decoder allocates this much.
            self.budget
                .take(u64::from(width) * u64::from(height) * 4, &ptr)?;
            decode_whole(&bytes, alloc, &ptr)?.into_rgba8()
        } else {
            self.budget
                .take(u64::from(fit_w) * u64::from(fit_h) * 4, &ptr)?;
            let down = AreaDownscaler::new((width, height), (fit_w, fit_h));
            let (w, h, rgba8) = match format {
                image::ImageFormat::Png => match png_rows(&bytes, alloc, down, &ptr)? {
                    Some(done) => done,
                    None => downscale_whole(&bytes, alloc, (fit_w, fit_h), &ptr)?,
                },
                image::ImageFormat::Jpeg => match jpeg_scaled(&bytes, alloc, (fit_w, fit_h), &ptr)?
                {
                    Some(done) => done,
                    None => downscale_whole(&bytes, alloc, (fit_w, fit_h), &ptr)?,
                },
                _ => downscale_whole(&bytes, alloc, (fit_w, fit_h), &ptr)?,
            };
            self.warnings.push(
                W::ImageDownscaled,
                &ptr,
                format!(
                    "image is {width}×{height}, larger than the maximum texture dimension {max}; downscaled to {w}×{h}"
                ),
            );
            image::RgbaImage::from_raw(w, h, rgba8)
                .ok_or_else(|| invalid(&ptr, "downscaled image has the wrong size"))?
        };
        Ok(Image {
            name,
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
            stored: StoredImage {
                format: if format == image::ImageFormat::Png {
                    "PNG"
                } else {
                    "JPEG"
                }
                .into(),
                bytes: stored_bytes,
                width,
                height,
                levels: 1,
            },
        })
    }
}

/// A KTX2 image (KHR_texture_basisu): transcoded to RGBA8 from the first mip level that
/// fits `max` (downscaled further when none does), within the budget.
fn ktx2(
    bytes: &[u8],
    name: String,
    max: u32,
    ptr: &str,
    budget: &mut super::Budget,
    warnings: &mut crate::warning::Warnings,
) -> R<Image> {
    use basisu::{DecodeFlags, SourceFormat, Supercompression, TargetFormat, Transcoder};
    let bad = |what: String| fail(ptr, K::Image(format!("KTX2: {what}")));
    // The container's structure first (every range checked), so the transcoder only sees a
    // header and level index that lie within the file.
    if let Some(at) = dfd_texel_dimension_255(bytes) {
        return Err(bad(format!(
            "the data format descriptor's texel block dimension at byte {at} is 256 (its byte is 255), larger than any block"
        )));
    }
    let reader =
        ktx2::Reader::new(bytes).map_err(|e| bad(format!("not a valid KTX2 container ({e})")))?;
    let depth = reader.header().pixel_depth;
    if depth > 1 {
        return Err(bad(format!(
            "a 3D texture ({depth} deep) is not a glTF texture"
        )));
    }
    let t = Transcoder::new(bytes)
        .map_err(|e| bad(format!("not a usable Basis Universal texture ({e:?})")))?;
    if t.is_video() {
        return Err(bad("an ETC1S video is not a texture".into()));
    }
    if t.layer_count() > 1 || t.face_count() > 1 {
        return Err(bad(format!(
            "{} layers and {} faces: a glTF texture is one 2D image",
            t.layer_count(),
            t.face_count()
        )));
    }
    let (width, height) = t.base_dimensions();
    if width == 0 || height == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(bad(format!(
            "{width}×{height} pixels is not within 1..={MAX_IMAGE_SIDE} on a side"
        )));
    }
    if !t.supports(TargetFormat::Rgba32) {
        return Err(bad(format!(
            "{:?} data does not transcode to 8-bit RGBA (an HDR texture?)",
            t.source_format()
        )));
    }
    let codec = match t.source_format() {
        SourceFormat::Etc1s => "ETC1S",
        SourceFormat::UastcLdr => "UASTC",
        _ => "ASTC",
    };
    let scheme = match t.supercompression() {
        Supercompression::None => "none",
        Supercompression::BasisLz => "BasisLZ",
        Supercompression::Zstandard => "Zstandard",
        _ => "other",
    };
    let fit = fitted_size(width, height, max);
    let levels = t.level_count().max(1);
    let dims = |level: u32| ((width >> level).max(1), (height >> level).max(1));
    // The smallest level still at least the fitted size (then area-downscaled to it).
    let level = (0..levels)
        .take_while(|&l| {
            let (w, h) = dims(l);
            w >= fit.0 && h >= fit.1
        })
        .last()
        .unwrap_or(0);
    let (lw, lh) = dims(level);
    // What the level inflates to must be what its blocks need: basisu allocates a
    // Zstandard level's `uncompressedByteLength` before inflating it (a fuzzed file asked
    // for exabytes).
    let info = t
        .image_level_info(level)
        .map_err(|e| bad(format!("level {level}: {e:?}")))?;
    let blocks_bytes = u64::from(info.num_blocks_x) * u64::from(info.num_blocks_y) * 16;
    let stored = reader
        .levels()
        .nth(level as usize)
        .ok_or_else(|| bad(format!("level {level} is not in the level index")))?;
    if stored.uncompressed_byte_length > blocks_bytes {
        return Err(bad(format!(
            "level {level} claims {} bytes uncompressed, but its {}×{} blocks are {blocks_bytes}",
            stored.uncompressed_byte_length, info.num_blocks_x, info.num_blocks_y
        )));
    }
    budget.take(u64::from(lw) * u64::from(lh) * 4, ptr)?;
    let rgba = t
        .transcode(level, TargetFormat::Rgba32, DecodeFlags::NONE)
        .map_err(|e| bad(format!("level {level} does not transcode ({e:?})")))?;
    if rgba.len() as u64 != u64::from(lw) * u64::from(lh) * 4 {
        return Err(bad(format!(
            "level {level} transcoded to {} bytes, not {lw}×{lh}×4",
            rgba.len()
        )));
    }
    let (w, h, rgba8) = if (lw, lh) == fit {
        (lw, lh, rgba)
    } else {
        let mut down = AreaDownscaler::new((lw, lh), fit);
        for row in rgba.chunks(lw as usize * 4) {
            down.push_row(row, 4);
        }
        down.finish()
    };
    if (w, h) != (width, height) {
        warnings.push(
                W::ImageDownscaled,
                ptr,
                format!(
                    "image is {width}×{height}, larger than the maximum texture dimension {max}; downscaled to {w}×{h} (from mip level {level})"
                ),
            );
    }
    Ok(Image {
        name,
        width: w,
        height: h,
        rgba8,
        stored: StoredImage {
            format: format!("KTX2 {codec} ({scheme})"),
            bytes: bytes.len() as u64,
            width,
            height,
            levels,
        },
    })
}

/// The offset of a texel block dimension byte of 255 in a basic block of the KTX2 file's
/// data format descriptor, if there is one. `ktx2` 0.5.0 adds 1 to that byte without a
/// check and panics (`Basic::parse`, found by fuzz/fuzz_targets/ktx2.rs), so such a file is
/// refused before it is parsed. Blocks are walked as the DFD lays them out (total size,
/// then blocks of `descriptorBlockSize` bytes); anything that does not fit is left to
/// `ktx2::Reader` to refuse.
fn dfd_texel_dimension_255(bytes: &[u8]) -> Option<usize> {
    let u32_at = |at: usize| -> Option<u32> {
        Some(u32::from_le_bytes(
            bytes.get(at..at.checked_add(4)?)?.try_into().ok()?,
        ))
    };
    let start = usize::try_from(u32_at(48)?).ok()?;
    let length = usize::try_from(u32_at(52)?).ok()?;
    let end = start.checked_add(length)?.min(bytes.len());
    // The DFD's own total size, then its blocks.
    let mut block = start.checked_add(4)?;
    while block.checked_add(8)? <= end {
        let word = u32_at(block)?;
        let size = usize::from(u16::from_le_bytes(
            bytes.get(block + 6..block + 8)?.try_into().ok()?,
        ));
        let (vendor, kind) = (word & 0x1_FFFF, word >> 17);
        if vendor == 0 && kind == 0 {
            let dims = block.checked_add(12)?;
            if let Some(i) = bytes
                .get(dims..dims.checked_add(4)?)?
                .iter()
                .position(|&b| b == 255)
            {
                return Some(dims + i);
            }
        }
        if size < 8 {
            return None;
        }
        block = block.checked_add(size)?;
    }
    None
}

/// The first 12 bytes of every KTX2 file.
const KTX2_IDENTIFIER: [u8; 12] = [
    0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n',
];

/// Format (PNG or JPEG, else an error) and size, from the header only.
fn header(bytes: &[u8], ptr: &str) -> R<(image::ImageFormat, u32, u32)> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(ptr, K::Image(e.to_string())))?;
    let format = match reader.format() {
        Some(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => f,
        other => {
            return Err(fail(
                ptr,
                K::Image(format!("format {other:?} is not PNG or JPEG")),
            ));
        }
    };
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| fail(ptr, K::Image(e.to_string())))?;
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(fail(
            ptr,
            K::Image(format!(
                "{w}×{h} pixels is over the limit of {MAX_IMAGE_SIDE} on a side"
            )),
        ));
    }
    Ok((format, w, h))
}

fn decode_whole(bytes: &[u8], alloc: u64, ptr: &str) -> R<image::DynamicImage> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(ptr, K::Image(e.to_string())))?;
    reader.limits(limits_for(alloc));
    reader
        .decode()
        .map_err(|e| fail(ptr, K::Image(e.to_string())))
}

/// Decodes the whole image, then downscales it row by row (no RGBA copy of 8-bit images).
fn downscale_whole(bytes: &[u8], alloc: u64, fit: (u32, u32), ptr: &str) -> R<(u32, u32, Vec<u8>)> {
    let decoded = decode_whole(bytes, alloc, ptr)?;
    let (w, h) = (decoded.width(), decoded.height());
    let channels = match &decoded {
        image::DynamicImage::ImageLuma8(_) => 1,
        image::DynamicImage::ImageLumaA8(_) => 2,
        image::DynamicImage::ImageRgb8(_) => 3,
        image::DynamicImage::ImageRgba8(_) => 4,
        _ => 0,
    };
    let mut down = AreaDownscaler::new((w, h), fit);
    let (pixels, channels) = if channels == 0 {
        (Cow::Owned(decoded.into_rgba8().into_raw()), 4)
    } else {
        (Cow::Borrowed(decoded.as_bytes()), channels)
    };
    let stride = (w as usize * channels).max(1);
    for row in pixels.chunks(stride) {
        down.push_row(row, channels);
    }
    Ok(down.finish())
}

/// Decodes an oversized JPEG at the smallest DCT scale (1/8, 1/4, 1/2, 1) that is at least
/// `fit` on both sides, so the full-size pixels are never held, then area-downscales the rest
/// of the way; `None` for a CMYK or 16-bit JPEG (decoded whole instead).
fn jpeg_scaled(
    bytes: &[u8],
    alloc: u64,
    fit: (u32, u32),
    ptr: &str,
) -> R<Option<(u32, u32, Vec<u8>)>> {
    let jpeg_err = |e: jpeg_decoder::Error| fail(ptr, K::Image(e.to_string()));
    let (Ok(fw), Ok(fh)) = (u16::try_from(fit.0), u16::try_from(fit.1)) else {
        return Ok(None);
    };
    let mut decoder = jpeg_decoder::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_max_decoding_buffer_size(usize::try_from(alloc).unwrap_or(usize::MAX));
    decoder.read_info().map_err(jpeg_err)?;
    let Some(info) = decoder.info() else {
        return Ok(None);
    };
    // The decoder picks a scale where either side reaches the request: ask for the
    // smallest scale where both do.
    let scaled = |len: u16, s: u32| ((u32::from(len) * s).div_ceil(8)) as u16;
    let Some((rw, rh)) = [1, 2, 4, 8]
        .into_iter()
        .map(|s| (scaled(info.width, s), scaled(info.height, s)))
        .find(|&(w, h)| w >= fw && h >= fh)
    else {
        return Ok(None);
    };
    let (w, h) = decoder.scale(rw, rh).map_err(jpeg_err)?;
    if w < fw || h < fh {
        return Ok(None);
    }
    let channels = match decoder.info().map(|i| i.pixel_format) {
        Some(jpeg_decoder::PixelFormat::L8) => 1,
        Some(jpeg_decoder::PixelFormat::RGB24) => 3,
        _ => return Ok(None),
    };
    let pixels = decoder.decode().map_err(jpeg_err)?;
    let (w, h) = (u32::from(w), u32::from(h));
    if pixels.len() != w as usize * h as usize * channels {
        return Err(invalid(ptr, "JPEG decoded to the wrong number of pixels"));
    }
    let mut down = AreaDownscaler::new((w, h), fit);
    for row in pixels.chunks(w as usize * channels) {
        down.push_row(row, channels);
    }
    Ok(Some(down.finish()))
}

/// Streams a non-interlaced PNG through the downscaler; `None` for an interlaced one (its
/// rows arrive in passes).
fn png_rows(
    bytes: &[u8],
    alloc: u64,
    mut down: AreaDownscaler,
    ptr: &str,
) -> R<Option<(u32, u32, Vec<u8>)>> {
    let png_err = |e: png::DecodingError| fail(ptr, K::Image(e.to_string()));
    let limits = png::Limits {
        bytes: usize::try_from(alloc).unwrap_or(usize::MAX),
    };
    let mut decoder = png::Decoder::new_with_limits(std::io::Cursor::new(bytes), limits);
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(png_err)?;
    if reader.info().interlaced {
        return Ok(None);
    }
    let channels = match reader.output_color_type().0 {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb | png::ColorType::Indexed => 3,
        png::ColorType::Rgba => 4,
    };
    while let Some(row) = reader.next_row().map_err(png_err)? {
        down.push_row(row.data(), channels);
    }
    Ok(Some(down.finish()))
}

pub(super) fn limits_for(alloc: u64) -> image::Limits {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(alloc);
    limits
}
