//! Lossless PNG reading and writing with the adapter/driver text chunks that goldens carry.
//!
//! Goldens are RGBA8, non-interlaced PNGs with no time chunk, so the same pixels and the same
//! metadata always give the same bytes. The adapter and driver that rendered an image are stored
//! as `tEXt` chunks under [`ADAPTER_KEY`] and [`DRIVER_KEY`]. Reading is lenient about keywords
//! (see [`PngMetadata::from_chunks`]) so images written by `puppetry-render` with its own keyword
//! spelling are understood too.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

use image::RgbaImage;

/// `tEXt` keyword under which the adapter name (e.g. `llvmpipe (LLVM 19.1.7, 256 bits)`) is stored.
pub const ADAPTER_KEY: &str = "puppetry:adapter";
/// `tEXt` keyword under which the driver name and version are stored.
pub const DRIVER_KEY: &str = "puppetry:driver";

/// Largest width or height accepted when reading a PNG, in pixels (guards allocations).
pub const MAX_DIMENSION: u32 = 16_384;

/// Adapter and driver recorded in a PNG's text chunks.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PngMetadata {
    /// The adapter that rendered the image, if the file records one.
    pub adapter: Option<String>,
    /// The driver (name and version) that rendered the image, if the file records one.
    pub driver: Option<String>,
}

impl PngMetadata {
    /// Picks adapter and driver out of `(keyword, text)` pairs.
    ///
    /// An exact [`ADAPTER_KEY`] / [`DRIVER_KEY`] wins; otherwise the first keyword that
    /// contains `adapter` (resp. `driver`), compared case-insensitively, is used.
    #[must_use]
    pub fn from_chunks(chunks: &[(String, String)]) -> Self {
        let pick = |exact: &str, word: &str| {
            chunks
                .iter()
                .find(|(k, _)| k == exact)
                .or_else(|| {
                    chunks
                        .iter()
                        .find(|(k, _)| k.to_ascii_lowercase().contains(word))
                })
                .map(|(_, v)| v.clone())
        };
        Self {
            adapter: pick(ADAPTER_KEY, "adapter"),
            driver: pick(DRIVER_KEY, "driver"),
        }
    }
}

/// Why a PNG could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadPngError {
    /// The file could not be opened.
    #[error("cannot open {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The bytes are not a PNG this reader understands.
    #[error("cannot decode PNG {path}: {source}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        source: png::DecodingError,
    },
    /// The decoder produced a colour layout this reader does not convert.
    #[error("{path}: unsupported colour type {colour}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The colour type after expansion.
        colour: String,
    },
    /// The image is larger than [`MAX_DIMENSION`] on a side, or empty.
    #[error("{path}: size {width}x{height} is outside 1..={MAX_DIMENSION} on a side")]
    BadSize {
        /// The file.
        path: PathBuf,
        /// Width in pixels from the header.
        width: u32,
        /// Height in pixels from the header.
        height: u32,
    },
}

/// Why a PNG could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WritePngError {
    /// Creating the file or its folder failed.
    #[error("cannot create {path}: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The encoder failed (also: a keyword or text that is not Latin-1).
    #[error("cannot encode PNG {path}: {source}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: png::EncodingError,
    },
}

/// Reads a PNG of any colour type and bit depth as RGBA8 (sRGB values as stored), with its text
/// chunks (`tEXt`, `zTXt`, `iTXt`, before or after the image data) as `(keyword, text)` pairs.
pub fn read_png(path: &Path) -> Result<(RgbaImage, Vec<(String, String)>), ReadPngError> {
    let file = File::open(path).map_err(|source| ReadPngError::Open {
        path: path.to_owned(),
        source,
    })?;
    let decode = |source| ReadPngError::Decode {
        path: path.to_owned(),
        source,
    };
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    decoder.set_ignore_text_chunk(false);
    let mut reader = decoder.read_info().map_err(decode)?;
    let (width, height) = (reader.info().width, reader.info().height);
    if width == 0 || height == 0 || width > MAX_DIMENSION || height > MAX_DIMENSION {
        return Err(ReadPngError::BadSize {
            path: path.to_owned(),
            width,
            height,
        });
    }
    let size = reader.output_buffer_size().ok_or(ReadPngError::BadSize {
        path: path.to_owned(),
        width,
        height,
    })?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(decode)?;
    reader.finish().map_err(decode)?;
    let pixels = (width * height) as usize;
    let samples = &buf[..frame.buffer_size()];
    let mut rgba = Vec::with_capacity(pixels * 4);
    // After normalize_to_color8 every sample is one byte; rows are tightly packed.
    match frame.color_type {
        png::ColorType::Rgba => rgba.extend_from_slice(&samples[..pixels * 4]),
        png::ColorType::Rgb => {
            for p in samples.chunks_exact(3).take(pixels) {
                rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
            }
        }
        png::ColorType::GrayscaleAlpha => {
            for p in samples.chunks_exact(2).take(pixels) {
                rgba.extend_from_slice(&[p[0], p[0], p[0], p[1]]);
            }
        }
        png::ColorType::Grayscale => {
            for &g in samples.iter().take(pixels) {
                rgba.extend_from_slice(&[g, g, g, 255]);
            }
        }
        png::ColorType::Indexed => {
            // EXPAND turns palettes into RGB(A); an indexed frame here means a broken file.
            return Err(ReadPngError::Unsupported {
                path: path.to_owned(),
                colour: format!("{:?}", frame.color_type),
            });
        }
    }
    let image = RgbaImage::from_raw(width, height, rgba).ok_or(ReadPngError::BadSize {
        path: path.to_owned(),
        width,
        height,
    })?;
    let info = reader.info();
    let mut chunks = Vec::new();
    for c in &info.uncompressed_latin1_text {
        chunks.push((c.keyword.clone(), c.text.clone()));
    }
    for c in &info.compressed_latin1_text {
        if let Ok(text) = c.get_text() {
            chunks.push((c.keyword.clone(), text));
        }
    }
    for c in &info.utf8_text {
        if let Ok(text) = c.get_text() {
            chunks.push((c.keyword.clone(), text));
        }
    }
    Ok((image, chunks))
}

/// Writes `image` as an RGBA8 PNG with one `tEXt` chunk per `(keyword, text)` pair (both
/// Latin-1; keywords 1–79 bytes), creating the parent folder if needed.
pub fn write_png(
    path: &Path,
    image: &RgbaImage,
    text: &[(&str, &str)],
) -> Result<(), WritePngError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| WritePngError::Create {
            path: path.to_owned(),
            source,
        })?;
    }
    let file = File::create(path).map_err(|source| WritePngError::Create {
        path: path.to_owned(),
        source,
    })?;
    let encode = |source| WritePngError::Encode {
        path: path.to_owned(),
        source,
    };
    let mut encoder = png::Encoder::new(BufWriter::new(file), image.width(), image.height());
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    for (k, v) in text {
        encoder
            .add_text_chunk((*k).to_owned(), (*v).to_owned())
            .map_err(encode)?;
    }
    let mut writer = encoder.write_header().map_err(encode)?;
    writer.write_image_data(image.as_raw()).map_err(encode)?;
    writer.finish().map_err(encode)
}

/// Encodes `image` as RGBA8 PNG bytes in memory (for data URIs in the HTML report).
#[must_use]
pub fn encode_png(image: &RgbaImage) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, image.width(), image.height());
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    // Writing RGBA8 of the right length into a Vec cannot fail.
    if let Ok(mut writer) = encoder.write_header() {
        let _ = writer.write_image_data(image.as_raw());
        let _ = writer.finish();
    }
    out
}
