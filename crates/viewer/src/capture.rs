//! `--window-screenshot`: the whole window (UI included) read back. egui is drawn a second
//! time, into a texture of the window surface's format (egui's pipelines are made for that
//! format, and it is not sRGB, so the offscreen target's `Rgba8UnormSrgb` would encode the
//! colours twice), copied into a buffer with the renderer's row padding
//! ([`padded_bytes_per_row`]), unpadded and turned from BGRA into RGBA. The PNG is written
//! by the one writer, `puppetry_render::write_png`.

use crate::ViewerError;
use puppetry_render::target::padded_bytes_per_row;
use puppetry_render::{RgbaImage, wgpu};

/// An offscreen copy of the whole window (egui drawn a second time into a texture of the
/// surface's format), read back for `--window-screenshot`.
pub struct WindowCapture {
    texture: wgpu::Texture,
    /// The texture egui is drawn into.
    pub view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    padded: u32,
}

impl WindowCapture {
    /// A capture of a `width × height` window whose surface has `format`.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("window capture"),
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
        let padded = padded_bytes_per_row(width);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("window capture readback"),
            size: u64::from(padded) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            texture,
            view,
            buffer,
            format,
            width,
            height,
            padded,
        }
    }

    /// Records the copy of the drawn texture into the readback buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded),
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

    /// Maps the buffer (after the copy was submitted) and returns the window as RGBA.
    pub fn read(&self, device: &wgpu::Device) -> Result<RgbaImage, ViewerError> {
        let (tx, rx) = std::sync::mpsc::channel();
        self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e}")))?;
        rx.recv()
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e}")))?
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e}")))?;
        let data = self
            .buffer
            .get_mapped_range(..)
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e:?}")))?;
        let bgra = matches!(
            self.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        let row = (self.width * 4) as usize;
        let mut rgba8 = Vec::with_capacity(row * self.height as usize);
        for y in 0..self.height as usize {
            let start = y * self.padded as usize;
            for px in data[start..start + row].chunks_exact(4) {
                if bgra {
                    rgba8.extend_from_slice(&[px[2], px[1], px[0], 255]);
                } else {
                    rgba8.extend_from_slice(&[px[0], px[1], px[2], 255]);
                }
            }
        }
        drop(data);
        self.buffer.unmap();
        Ok(RgbaImage {
            width: self.width,
            height: self.height,
            rgba8,
        })
    }
}
