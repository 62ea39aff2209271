//! The one PNG reader and writer: 8-bit RGBA with text chunks (the adapter and driver that
//! drew an image, in `tEXt`), and bounded reading — file size, pixel count and decompressed
//! text are all limited before anything large is allocated.

use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};

/// `tEXt` keyword of the adapter name.
pub const KEY_ADAPTER: &str = "puppetry:adapter";
/// `tEXt` keyword of the backend.
pub const KEY_BACKEND: &str = "puppetry:backend";
/// `tEXt` keyword of the driver.
pub const KEY_DRIVER: &str = "puppetry:driver";

/// Largest image side read, pixels (puppetry renders at most 8192; goldens are smaller).
pub const MAX_PNG_SIDE: u32 = 16_384;
/// Most pixels one PNG may decode to: 8192 × 8192 (256 MiB of RGBA), whatever its sides.
pub const MAX_PNG_PIXELS: u64 = 8192 * 8192;
/// Most bytes one compressed text chunk (zTXt / iTXt) may inflate to: 1 MiB.
pub const MAX_PNG_TEXT: usize = 1 << 20;

/// A decoded PNG: RGBA8 pixels, rows top to bottom, and its text chunks in file order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgba8Png {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
    /// `(keyword, text)` pairs of tEXt, zTXt and iTXt chunks (compressed ones over
    /// [`MAX_PNG_TEXT`] are skipped).
    pub text: Vec<(String, String)>,
}

impl Rgba8Png {
    /// The text of the first chunk with this keyword.
    #[must_use]
    pub fn text(&self, keyword: &str) -> Option<&str> {
        self.text
            .iter()
            .find(|(k, _)| k == keyword)
            .map(|(_, v)| v.as_str())
    }
}

/// Why a PNG could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The file could not be read (missing, not regular, too large).
    #[error(transparent)]
    Read(#[from] crate::ReadError),
    /// The file or its folder could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The encoder failed.
    #[error("cannot encode PNG {}: {source}", path.display())]
    Encode {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// The cause.
        source: ::png::EncodingError,
    },
    /// The bytes are not a PNG this reader understands.
    #[error("cannot decode PNG {}: {source}", path.display())]
    Decode {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// The cause.
        source: ::png::DecodingError,
    },
    /// Pixel data that does not match the size.
    #[error("image is {width}x{height} but has {len} bytes (want width*height*4)")]
    BadImage {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Bytes present.
        len: usize,
    },
    /// A size outside the limits ([`MAX_PNG_SIDE`], [`MAX_PNG_PIXELS`]) or empty.
    #[error(
        "{}: size {width}x{height} is outside the limits (1..={MAX_PNG_SIDE} on a side, at most {MAX_PNG_PIXELS} pixels)",
        path.display()
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
    },
}

impl PngError {
    fn at(self, path: &Path) -> Self {
        match self {
            Self::Encode { source, .. } => Self::Encode {
                path: path.to_path_buf(),
                source,
            },
            Self::Decode { source, .. } => Self::Decode {
                path: path.to_path_buf(),
                source,
            },
            Self::TooLarge { width, height, .. } => Self::TooLarge {
                path: path.to_path_buf(),
                width,
                height,
            },
            other => other,
        }
    }
}

/// tEXt needs Latin-1: other characters become `?`.
fn latin1(s: &str) -> String {
    s.chars()
        .map(|c| {
            if (c as u32) < 256 && c != '\0' {
                c
            } else {
                '?'
            }
        })
        .collect()
}

/// Encodes 8-bit RGBA pixels as a PNG into `w`, with an sRGB chunk and one `tEXt` chunk per
/// `(keyword, text)` pair (made Latin-1). Same input, same bytes.
///
/// # Errors
/// [`PngError::BadImage`] for a size mismatch, [`PngError::Encode`] from the encoder.
pub fn encode_rgba8<W: Write>(
    w: W,
    width: u32,
    height: u32,
    rgba: &[u8],
    text: &[(&str, &str)],
) -> Result<(), PngError> {
    if rgba.len() as u64 != u64::from(width) * u64::from(height) * 4 {
        return Err(PngError::BadImage {
            width,
            height,
            len: rgba.len(),
        });
    }
    let enc_err = |source| PngError::Encode {
        path: PathBuf::from("<memory>"),
        source,
    };
    let mut enc = ::png::Encoder::new(w, width, height);
    enc.set_color(::png::ColorType::Rgba);
    enc.set_depth(::png::BitDepth::Eight);
    enc.set_source_srgb(::png::SrgbRenderingIntent::Perceptual);
    for (k, v) in text {
        enc.add_text_chunk(latin1(k), latin1(v)).map_err(enc_err)?;
    }
    let mut writer = enc.write_header().map_err(enc_err)?;
    writer.write_image_data(rgba).map_err(enc_err)?;
    writer.finish().map_err(enc_err)
}

/// Writes a PNG file (see [`encode_rgba8`]), creating its folder.
///
/// # Errors
/// The folder or file cannot be created, or encoding fails, naming the file.
pub fn write_rgba8(
    path: &Path,
    width: u32,
    height: u32,
    rgba: &[u8],
    text: &[(&str, &str)],
) -> Result<(), PngError> {
    let write = |source| PngError::Write {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(write)?;
    }
    let file = std::fs::File::create(path).map_err(write)?;
    let mut w = std::io::BufWriter::new(file);
    encode_rgba8(&mut w, width, height, rgba, text).map_err(|e| e.at(path))?;
    w.flush().map_err(write)
}

/// Decodes a PNG of any colour type and bit depth into RGBA8 plus its text chunks, within the
/// limits: the header's size is checked before the pixels are allocated, compressed text
/// inflates to at most [`MAX_PNG_TEXT`] bytes a chunk.
///
/// # Errors
/// [`PngError::Decode`] for a broken file, [`PngError::TooLarge`] over the limits.
pub fn decode_rgba8<R: BufRead + Seek>(r: R) -> Result<Rgba8Png, PngError> {
    let memory = || PathBuf::from("<memory>");
    let dec_err = |source| PngError::Decode {
        path: memory(),
        source,
    };
    let limits = ::png::Limits {
        bytes: usize::try_from(MAX_PNG_PIXELS * 8).unwrap_or(usize::MAX),
    };
    let mut dec = ::png::Decoder::new_with_limits(r, limits);
    dec.set_transformations(::png::Transformations::normalize_to_color8());
    dec.set_ignore_text_chunk(false);
    let mut reader = dec.read_info().map_err(dec_err)?;
    let (width, height) = (reader.info().width, reader.info().height);
    if width == 0
        || height == 0
        || width > MAX_PNG_SIDE
        || height > MAX_PNG_SIDE
        || u64::from(width) * u64::from(height) > MAX_PNG_PIXELS
    {
        return Err(PngError::TooLarge {
            path: memory(),
            width,
            height,
        });
    }
    let size = reader.output_buffer_size().ok_or(PngError::TooLarge {
        path: memory(),
        width,
        height,
    })?;
    let mut buf = vec![0; size];
    let frame = reader.next_frame(&mut buf).map_err(dec_err)?;
    buf.truncate(frame.buffer_size());
    let pixels = (width as usize) * (height as usize);
    let rgba: Vec<u8> = match frame.color_type {
        ::png::ColorType::Rgba => buf,
        ::png::ColorType::GrayscaleAlpha => buf
            .chunks_exact(2)
            .take(pixels)
            .flat_map(|p| [p[0], p[0], p[0], p[1]])
            .collect(),
        ::png::ColorType::Rgb => buf
            .chunks_exact(3)
            .take(pixels)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        ::png::ColorType::Grayscale => buf
            .iter()
            .take(pixels)
            .flat_map(|&g| [g, g, g, 255])
            .collect(),
        ::png::ColorType::Indexed => {
            // normalize_to_color8 expands palettes; an indexed frame here is a broken file.
            return Err(PngError::BadImage {
                width,
                height,
                len: buf.len(),
            });
        }
    };
    if rgba.len() != pixels * 4 {
        return Err(PngError::BadImage {
            width,
            height,
            len: rgba.len(),
        });
    }
    // Chunks after the image data are only known once the whole file was read.
    reader.finish().map_err(dec_err)?;
    let info = reader.info();
    let mut text: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    for t in &info.compressed_latin1_text {
        let mut t = t.clone();
        if t.decompress_text_with_limit(MAX_PNG_TEXT).is_ok()
            && let Ok(s) = t.get_text()
        {
            text.push((t.keyword.clone(), s));
        }
    }
    for t in &info.utf8_text {
        let mut t = t.clone();
        if t.decompress_text_with_limit(MAX_PNG_TEXT).is_ok()
            && let Ok(s) = t.get_text()
        {
            text.push((t.keyword.clone(), s));
        }
    }
    Ok(Rgba8Png {
        width,
        height,
        rgba,
        text,
    })
}

/// Reads a PNG file: a regular file of at most [`crate::MAX_PNG_FILE`] bytes, decoded within
/// the limits of [`decode_rgba8`].
///
/// # Errors
/// File or decoding failures, naming the file.
pub fn read_rgba8(path: &Path) -> Result<Rgba8Png, PngError> {
    let bytes = crate::read_limited(path, crate::MAX_PNG_FILE)?;
    decode_rgba8(std::io::Cursor::new(bytes)).map_err(|e| e.at(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_pixels_and_text_and_is_deterministic() {
        let rgba: Vec<u8> = (0..24).map(|i| (i * 10) as u8).collect();
        let text = [
            (KEY_ADAPTER, "llvmpipe (LLVM 15.0.7, 256 bits)"),
            ("puppetry:time", "0.5"),
        ];
        let mut a = Vec::new();
        encode_rgba8(&mut a, 3, 2, &rgba, &text).unwrap();
        let mut b = Vec::new();
        encode_rgba8(&mut b, 3, 2, &rgba, &text).unwrap();
        assert_eq!(a, b);
        let back = decode_rgba8(std::io::Cursor::new(&a)).unwrap();
        assert_eq!((back.width, back.height, &back.rgba), (3, 2, &rgba));
        assert_eq!(back.text("puppetry:time"), Some("0.5"));
        assert_eq!(
            back.text(KEY_ADAPTER),
            Some("llvmpipe (LLVM 15.0.7, 256 bits)")
        );
    }

    #[test]
    fn size_mismatch_and_oversized_headers_are_errors() {
        let e = encode_rgba8(Vec::new(), 2, 2, &[0; 15], &[]).unwrap_err();
        assert!(e.to_string().contains("2x2"), "{e}");
        // A legal 16384x16384 header (all-zero rows compress to almost nothing) is refused
        // before its 1 GiB of pixels is allocated.
        let mut png = Vec::new();
        {
            let mut enc = ::png::Encoder::new(&mut png, 16_384, 16_384);
            enc.set_color(::png::ColorType::Grayscale);
            enc.set_depth(::png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            let mut s = w.stream_writer().unwrap();
            let row = vec![0u8; 16_384];
            for _ in 0..16_384 {
                s.write_all(&row).unwrap();
            }
            s.finish().unwrap();
        }
        let e = decode_rgba8(std::io::Cursor::new(&png)).unwrap_err();
        assert!(matches!(e, PngError::TooLarge { width: 16_384, .. }), "{e}");
    }

    #[test]
    fn a_text_bomb_is_not_inflated() {
        // A zTXt chunk that inflates to 64 MiB.
        let mut png = Vec::new();
        {
            let mut enc = ::png::Encoder::new(&mut png, 1, 1);
            enc.set_color(::png::ColorType::Rgba);
            enc.set_depth(::png::BitDepth::Eight);
            enc.add_ztxt_chunk("bomb".into(), "a".repeat(64 << 20))
                .unwrap();
            enc.add_text_chunk("ok".into(), "fine".into()).unwrap();
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[1, 2, 3, 4]).unwrap();
            w.finish().unwrap();
        }
        assert!(png.len() < 1 << 20, "the bomb compresses");
        let back = decode_rgba8(std::io::Cursor::new(&png)).unwrap();
        assert_eq!(back.text("bomb"), None);
        assert_eq!(back.text("ok"), Some("fine"));
        assert_eq!(back.rgba, vec![1, 2, 3, 4]);
    }
}
