//! PNG output and input for rendered images: RGBA8 with the adapter that drew them stored in
//! tEXt chunks (`puppetry:adapter`, `puppetry:backend`, `puppetry:driver`), so a golden image
//! says which machine it came from. The encoding and the bounded decoding are
//! `puppetry_io::png`'s (the one PNG writer and reader); this module adds the adapter.

use crate::device::AdapterInfo;
use crate::target::RgbaImage;
use std::io::{BufRead, Seek, Write};
use std::path::Path;

pub use puppetry_io::png::{KEY_ADAPTER, KEY_BACKEND, KEY_DRIVER, PngError};

/// The text chunks written for an adapter, in order.
#[must_use]
pub fn adapter_text(adapter: &AdapterInfo) -> [(&'static str, String); 3] {
    [
        (KEY_ADAPTER, adapter.name.clone()),
        (KEY_BACKEND, adapter.backend.clone()),
        (KEY_DRIVER, adapter.driver.clone()),
    ]
}

fn chunks<'a>(
    adapter: &'a [(&'static str, String); 3],
    extra: &[(&'a str, &'a str)],
) -> Vec<(&'a str, &'a str)> {
    let mut text: Vec<(&str, &str)> = adapter.iter().map(|(k, v)| (*k, v.as_str())).collect();
    text.extend_from_slice(extra);
    text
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
    let a = adapter_text(adapter);
    puppetry_io::png::encode_rgba8(
        w,
        image.width,
        image.height,
        &image.rgba8,
        &chunks(&a, extra),
    )
}

/// Writes `image` to `path` as PNG (see [`encode_png`]), creating its folder.
///
/// # Errors
/// File creation or encoding failures, naming the file.
pub fn write_png(
    path: &Path,
    image: &RgbaImage,
    adapter: &AdapterInfo,
    extra: &[(&str, &str)],
) -> Result<(), PngError> {
    let a = adapter_text(adapter);
    puppetry_io::png::write_rgba8(
        path,
        image.width,
        image.height,
        &image.rgba8,
        &chunks(&a, extra),
    )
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

fn image_of(p: puppetry_io::png::Rgba8Png) -> PngImage {
    PngImage {
        image: RgbaImage {
            width: p.width,
            height: p.height,
            rgba8: p.rgba,
        },
        text: p.text,
    }
}

/// Decodes a PNG of any colour type into RGBA8 plus its text chunks (bounded: see
/// `puppetry_io::png::decode_rgba8`).
///
/// # Errors
/// [`PngError::Decode`] for a broken file, [`PngError::TooLarge`] over the limits.
pub fn decode_png<R: BufRead + Seek>(r: R) -> Result<PngImage, PngError> {
    puppetry_io::png::decode_rgba8(r).map(image_of)
}

/// Reads a PNG file (see [`decode_png`]; a regular file of bounded size).
///
/// # Errors
/// File or decoding failures, naming the file.
pub fn read_png(path: &Path) -> Result<PngImage, PngError> {
    puppetry_io::png::read_rgba8(path).map(image_of)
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
