//! Render targets: the offscreen colour texture with its readback buffer, and the depth and
//! multisample attachments every target needs (offscreen or a window surface alike).
//!
//! ```text
//!  draw ──▶ [MSAA colour] ──resolve──▶ colour view (offscreen texture | surface texture)
//!            depth (Depth32Float, same sample count)
//!  offscreen only: colour ──copy (rows padded to 256 B)──▶ readback buffer ──unpad──▶ RgbaImage
//! ```
//!
//! This is the one readback: the viewer's whole-window capture is an [`OffscreenTarget`] in
//! the window surface's format ([`OffscreenTarget::with_format`]; BGRA is swizzled to RGBA
//! on read).

use thiserror::Error;

/// Colour format of offscreen targets: 8-bit RGBA, sRGB-encoded by the hardware on write.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format of every target.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// An 8-bit RGBA image, rows top to bottom, straight (not premultiplied) alpha, sRGB colour.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
}

impl RgbaImage {
    /// The pixel at column `x`, row `y` (row 0 at the top).
    ///
    /// # Panics
    /// When `x` or `y` is outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside image"
        );
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.rgba8[i],
            self.rgba8[i + 1],
            self.rgba8[i + 2],
            self.rgba8[i + 3],
        ]
    }
}

/// Why a target could not be made or read.
#[derive(Debug, Error)]
pub enum TargetError {
    /// A zero or too large size.
    #[error("target size {width}x{height} is not allowed (1..={max} per side)")]
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The device's largest 2D texture side.
        max: u32,
    },
    /// A colour format an offscreen target cannot be read back in.
    #[error("an offscreen target cannot be {0:?} (use an 8-bit RGBA or BGRA format)")]
    BadFormat(wgpu::TextureFormat),
    /// MSAA sample count other than 1 or 4.
    #[error("MSAA sample count {0} is not supported (use 1 or 4)")]
    BadSampleCount(u32),
    /// Mapping the readback buffer failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
}

/// Bytes per row of a readback copy: `width * 4` rounded up to wgpu's 256-byte alignment.
#[must_use]
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// An offscreen colour texture ([`OFFSCREEN_FORMAT`] unless made
/// [`with_format`](Self::with_format)) and the buffer it is read back through.
#[derive(Debug)]
pub struct OffscreenTarget {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The colour texture's format: an 8-bit RGBA or BGRA one.
    pub format: wgpu::TextureFormat,
    /// The single-sampled colour texture the frame ends up in.
    pub texture: wgpu::Texture,
    /// A view of [`Self::texture`].
    pub view: wgpu::TextureView,
    readback: wgpu::Buffer,
}

pub(crate) fn check_size(
    device: &wgpu::Device,
    width: u32,
    height: u32,
) -> Result<(), TargetError> {
    let max = device.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(TargetError::BadSize { width, height, max });
    }
    Ok(())
}

impl OffscreenTarget {
    /// Creates a target of `width × height` pixels.
    ///
    /// # Errors
    /// [`TargetError::BadSize`] for a zero size or one past the device's limit.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Result<Self, TargetError> {
        Self::with_format(device, width, height, OFFSCREEN_FORMAT)
    }

    /// Creates a target of `width × height` pixels in `format`, one of the 8-bit RGBA and
    /// BGRA formats (read back as RGBA either way): a window surface's format, so that what
    /// was made for the surface (egui's pipelines) can draw into it.
    ///
    /// # Errors
    /// [`TargetError::BadSize`] for a zero size or one past the device's limit;
    /// [`TargetError::BadFormat`] for any other format.
    pub fn with_format(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
    ) -> Result<Self, TargetError> {
        use wgpu::TextureFormat as F;
        if !matches!(
            format,
            F::Rgba8Unorm | F::Rgba8UnormSrgb | F::Bgra8Unorm | F::Bgra8UnormSrgb
        ) {
            return Err(TargetError::BadFormat(format));
        }
        check_size(device, width, height)?;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen readback"),
            size: u64::from(padded_bytes_per_row(width)) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            width,
            height,
            format,
            texture,
            view,
            readback,
        })
    }

    /// Records the copy of the colour texture into the readback buffer.
    pub fn encode_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_bytes_per_row(self.width)),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Maps the readback buffer (after [`Self::encode_readback`] was submitted), strips
    /// the row padding and writes the pixels into `out` (resized to fit).
    ///
    /// # Errors
    /// [`TargetError::Readback`] when mapping fails (device lost).
    pub fn read_into(&self, device: &wgpu::Device, out: &mut RgbaImage) -> Result<(), TargetError> {
        let data = map_read(device, &self.readback)?;
        let row = (self.width * 4) as usize;
        let padded = padded_bytes_per_row(self.width) as usize;
        out.width = self.width;
        out.height = self.height;
        out.rgba8.clear();
        out.rgba8.reserve(row * self.height as usize);
        let bgra = matches!(
            self.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        for y in 0..self.height as usize {
            let line = &data[y * padded..y * padded + row];
            if bgra {
                out.rgba8.extend(
                    line.chunks_exact(4)
                        .flat_map(|px| [px[2], px[1], px[0], px[3]]),
                );
            } else {
                out.rgba8.extend_from_slice(line);
            }
        }
        drop(data);
        self.readback.unmap();
        Ok(())
    }
}

/// Maps a whole `MAP_READ` buffer and waits for it.
pub(crate) fn map_read(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
) -> Result<wgpu::BufferView, TargetError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| TargetError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| TargetError::Readback(e.to_string()))?
        .map_err(|e| TargetError::Readback(e.to_string()))?;
    buffer
        .get_mapped_range(..)
        .map_err(|e| TargetError::Readback(format!("{e:?}")))
}

/// Depth and (for MSAA) multisampled colour attachments of one size, format and sample
/// count; shared by offscreen and surface targets.
#[derive(Debug)]
pub struct Attachments {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour format the frame resolves into.
    pub format: wgpu::TextureFormat,
    /// 1 or 4.
    pub sample_count: u32,
    /// Depth view.
    pub depth: wgpu::TextureView,
    /// Multisampled colour view (`sample_count > 1` only).
    pub msaa: Option<wgpu::TextureView>,
}

impl Attachments {
    /// Creates attachments for a `width × height` target.
    ///
    /// # Errors
    /// A bad size or sample count.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Result<Self, TargetError> {
        check_size(device, width, height)?;
        if sample_count != 1 && sample_count != 4 {
            return Err(TargetError::BadSampleCount(sample_count));
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let depth = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("depth attachment"),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default());
        let msaa = (sample_count > 1).then(|| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some("msaa colour attachment"),
                    size,
                    mip_level_count: 1,
                    sample_count,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        });
        Ok(Self {
            width,
            height,
            format,
            sample_count,
            depth,
            msaa,
        })
    }

    /// True when these attachments fit a target of this size, format and sample count.
    #[must_use]
    pub fn fits(&self, width: u32, height: u32, format: wgpu::TextureFormat, samples: u32) -> bool {
        self.width == width
            && self.height == height
            && self.format == format
            && self.sample_count == samples
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_bytes_per_row(1), 256);
        assert_eq!(padded_bytes_per_row(64), 256);
        assert_eq!(padded_bytes_per_row(65), 512);
        assert_eq!(padded_bytes_per_row(100), 512);
        assert_eq!(padded_bytes_per_row(256), 1024);
    }
}
