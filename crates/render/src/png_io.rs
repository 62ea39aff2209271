//! PNG output and input: RGBA8 images with the adapter that drew them stored in tEXt
//! chunks (`puppetry:adapter`, `puppetry:backend`, `puppetry:driver`), so a golden image
//! says which machine it came from.

use crate::device::AdapterInfo;
use crate::target::RgbaImage;
use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// tEXt keyword of the adapter name.
pub const KEY_ADAPTER: &str = "puppetry:adapter";
/// tEXt keyword of the backend.
pub const KEY_BACKEND: &str = "puppetry:backend";
/// tEXt keyword of the driver.
pub const KEY_DRIVER: &str = "puppetry:driver";

/// Why a PNG could not be written or read.
#[derive(Debug, Error)]
pub enum PngError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Encoder error.
    #[error("encoding PNG {path}: {source}")]
    Encode {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// The cause.
        source: png::EncodingError,
    },
    /// Decoder error.
    #[error("decoding PNG {path}: {source}")]
    Decode {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// The cause.
        source: png::DecodingError,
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

/// The text chunks written for an adapter, in order.
#[must_use]
pub fn adapter_text(adapter: &AdapterInfo) -> [(&'static str, String); 3] {
    [
        (KEY_ADAPTER, adapter.name.clone()),
        (KEY_BACKEND, adapter.backend.clone()),
        (KEY_DRIVER, adapter.driver.clone()),
    ]
}

/// Encodes `image` as an 8-bit RGBA PNG into `w`, with the adapter's tEXt chunks and any
/// `extra` (keyword, text) pairs (keywords 1–79 Latin-1 characters). Same input, same bytes.
///
/// # Errors
/// [`PngError::BadImage`] for a size mismatch, [`PngError::Encode`] from the encoder.
pub fn encode_png<W: Write>(
    w: W,
    image: &RgbaImage,
    adapter: &AdapterInfo,
    extra: &[(&str, &str)],
) -> Result<(), PngError> {
    let path = || PathBuf::from("<memory>");
    if image.rgba8.len() as u64 != u64::from(image.width) * u64::from(image.height) * 4 {
        return Err(PngError::BadImage {
            width: image.width,
            height: image.height,
            len: image.rgba8.len(),
        });
    }
    let enc_err = |source| PngError::Encode {
        path: path(),
        source,
    };
    let mut enc = png::Encoder::new(w, image.width, image.height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    for (k, v) in adapter_text(adapter) {
        enc.add_text_chunk(k.to_string(), latin1(&v))
            .map_err(enc_err)?;
    }
    for (k, v) in extra {
        enc.add_text_chunk(latin1(k), latin1(v)).map_err(enc_err)?;
    }
    let mut writer = enc.write_header().map_err(enc_err)?;
    writer.write_image_data(&image.rgba8).map_err(enc_err)?;
    writer.finish().map_err(enc_err)
}

/// Writes `image` to `path` as PNG (see [`encode_png`]).
///
/// # Errors
/// File creation or encoding failures, naming the file.
pub fn write_png(
    path: &Path,
    image: &RgbaImage,
    adapter: &AdapterInfo,
    extra: &[(&str, &str)],
) -> Result<(), PngError> {
    let file = std::fs::File::create(path).map_err(|source| PngError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut w = std::io::BufWriter::new(file);
    encode_png(&mut w, image, adapter, extra).map_err(|e| match e {
        PngError::Encode { source, .. } => PngError::Encode {
            path: path.to_path_buf(),
            source,
        },
        other => other,
    })?;
    w.flush().map_err(|source| PngError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A decoded PNG: pixels as RGBA8 and its text chunks (tEXt, zTXt and iTXt), in file order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PngImage {
    /// The pixels, converted to 8-bit RGBA.
    pub image: RgbaImage,
    /// (keyword, text) pairs.
    pub text: Vec<(String, String)>,
}

impl PngImage {
    /// The text of the first chunk with this keyword.
    #[must_use]
    pub fn text(&self, keyword: &str) -> Option<&str> {
        self.text
            .iter()
            .find(|(k, _)| k == keyword)
            .map(|(_, v)| v.as_str())
    }

    /// The adapter recorded by [`write_png`], when all three chunks are present.
    #[must_use]
    pub fn adapter(&self) -> Option<AdapterInfo> {
        Some(AdapterInfo {
            name: self.text(KEY_ADAPTER)?.to_string(),
            backend: self.text(KEY_BACKEND)?.to_string(),
            driver: self.text(KEY_DRIVER)?.to_string(),
            device_type: String::new(),
        })
    }
}

/// Decodes a PNG of any colour type into RGBA8 plus its text chunks.
///
/// # Errors
/// [`PngError::Decode`] for a broken file.
pub fn decode_png<R: BufRead + Seek>(r: R) -> Result<PngImage, PngError> {
    let dec_err = |source| PngError::Decode {
        path: PathBuf::from("<memory>"),
        source,
    };
    let mut dec = png::Decoder::new(r);
    dec.set_transformations(
        png::Transformations::EXPAND | png::Transformations::STRIP_16 | png::Transformations::ALPHA,
    );
    let mut reader = dec.read_info().map_err(dec_err)?;
    let size = reader.output_buffer_size().ok_or(PngError::BadImage {
        width: reader.info().width,
        height: reader.info().height,
        len: 0,
    })?;
    let mut buf = vec![0; size];
    let frame = reader.next_frame(&mut buf).map_err(dec_err)?;
    buf.truncate(frame.buffer_size());
    let rgba8 = match frame.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::GrayscaleAlpha => buf
            .chunks_exact(2)
            .flat_map(|p| [p[0], p[0], p[0], p[1]])
            .collect(),
        png::ColorType::Rgb => buf
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g, 255]).collect(),
        png::ColorType::Indexed => buf,
    };
    // Chunks after the image data are only known once the whole file was read.
    let _ = reader.finish();
    let info = reader.info();
    let mut text: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    text.extend(
        info.compressed_latin1_text
            .iter()
            .filter_map(|t| t.get_text().ok().map(|s| (t.keyword.clone(), s))),
    );
    text.extend(
        info.utf8_text
            .iter()
            .filter_map(|t| t.get_text().ok().map(|s| (t.keyword.clone(), s))),
    );
    Ok(PngImage {
        image: RgbaImage {
            width: frame.width,
            height: frame.height,
            rgba8,
        },
        text,
    })
}

/// Reads a PNG file (see [`decode_png`]).
///
/// # Errors
/// File or decoding failures, naming the file.
pub fn read_png(path: &Path) -> Result<PngImage, PngError> {
    let file = std::fs::File::open(path).map_err(|source| PngError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_png(std::io::BufReader::new(file)).map_err(|e| match e {
        PngError::Decode { source, .. } => PngError::Decode {
            path: path.to_path_buf(),
            source,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_pixels_and_adapter() {
        let image = RgbaImage {
            width: 3,
            height: 2,
            rgba8: (0..24).map(|i| (i * 10) as u8).collect(),
        };
        let adapter = AdapterInfo {
            name: "llvmpipe (LLVM 15.0.7, 256 bits)".into(),
            backend: "vulkan".into(),
            driver: "llvmpipe / Mesa 23.2.1".into(),
            device_type: "cpu".into(),
        };
        let mut bytes = Vec::new();
        encode_png(&mut bytes, &image, &adapter, &[("puppetry:time", "0.5")]).unwrap();
        let mut again = Vec::new();
        encode_png(&mut again, &image, &adapter, &[("puppetry:time", "0.5")]).unwrap();
        assert_eq!(bytes, again, "encoding is deterministic");
        let back = decode_png(std::io::Cursor::new(&bytes)).unwrap();
        assert_eq!(back.image, image);
        assert_eq!(back.text("puppetry:time"), Some("0.5"));
        let a = back.adapter().unwrap();
        assert_eq!(
            (a.name.as_str(), a.backend.as_str(), a.driver.as_str()),
            (
                "llvmpipe (LLVM 15.0.7, 256 bits)",
                "vulkan",
                "llvmpipe / Mesa 23.2.1"
            )
        );
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let image = RgbaImage {
            width: 2,
            height: 2,
            rgba8: vec![0; 15],
        };
        let adapter = AdapterInfo {
            name: String::new(),
            backend: String::new(),
            driver: String::new(),
            device_type: String::new(),
        };
        let e = encode_png(Vec::new(), &image, &adapter, &[]).unwrap_err();
        assert!(e.to_string().contains("2x2"), "{e}");
    }
}
