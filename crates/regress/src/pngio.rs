//! PNG reading and writing for goldens and artefacts: thin adapters from `image::RgbaImage`
//! to the one PNG reader/writer (`puppetry_io::png`), which also limits what a file may make
//! it allocate.
//!
//! Goldens are RGBA8, non-interlaced PNGs with no time chunk, so the same pixels and the same
//! metadata always give the same bytes. The adapter and driver that rendered an image are stored
//! as `tEXt` chunks under [`ADAPTER_KEY`] and [`DRIVER_KEY`]. Reading is lenient about keywords
//! (see [`PngMetadata::from_chunks`]).

use std::path::Path;

use image::RgbaImage;
pub use puppetry_io::png::PngError;
use puppetry_io::png::{
    KEY_ADAPTER, KEY_DRIVER, MAX_PNG_SIDE, encode_rgba8, read_rgba8, write_rgba8,
};

/// `tEXt` keyword under which the adapter name (e.g. `llvmpipe (LLVM 19.1.7, 256 bits)`) is stored.
pub const ADAPTER_KEY: &str = KEY_ADAPTER;
/// `tEXt` keyword under which the driver name and version are stored.
pub const DRIVER_KEY: &str = KEY_DRIVER;
/// Largest width or height accepted when reading a PNG, in pixels (see
/// `puppetry_io::png::MAX_PNG_PIXELS` for the area).
pub const MAX_DIMENSION: u32 = MAX_PNG_SIDE;

/// Why a PNG could not be read.
pub type ReadPngError = PngError;
/// Why a PNG could not be written.
pub type WritePngError = PngError;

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

/// Reads a PNG of any colour type and bit depth as RGBA8 (sRGB values as stored), with its text
/// chunks (`tEXt`, `zTXt`, `iTXt`, before or after the image data) as `(keyword, text)` pairs.
///
/// # Errors
/// A missing, oversized or broken file, naming it.
pub fn read_png(path: &Path) -> Result<(RgbaImage, Vec<(String, String)>), PngError> {
    let png = read_rgba8(path)?;
    let (w, h) = (png.width, png.height);
    let image = RgbaImage::from_raw(w, h, png.rgba).ok_or(PngError::BadImage {
        width: w,
        height: h,
        len: 0,
    })?;
    Ok((image, png.text))
}

/// Writes `image` as an RGBA8 PNG with one `tEXt` chunk per `(keyword, text)` pair, creating
/// the parent folder if needed.
///
/// # Errors
/// The file cannot be created or encoded, naming it.
pub fn write_png(path: &Path, image: &RgbaImage, text: &[(&str, &str)]) -> Result<(), PngError> {
    write_rgba8(path, image.width(), image.height(), image.as_raw(), text)
}

/// Encodes `image` as RGBA8 PNG bytes in memory (for data URIs in the HTML report).
#[must_use]
pub fn encode_png(image: &RgbaImage) -> Vec<u8> {
    let mut out = Vec::new();
    // Encoding RGBA8 of the right length into a Vec cannot fail.
    let _ = encode_rgba8(&mut out, image.width(), image.height(), image.as_raw(), &[]);
    out
}
