//! `--window-screenshot`: the whole window (UI included) read back. egui is drawn a second
//! time, into an offscreen target of the window surface's format (egui's pipelines are made
//! for that format, and it is not sRGB, so the renderer's `Rgba8UnormSrgb` would encode the
//! colours twice), read back by the renderer's one readback
//! ([`OffscreenTarget::with_format`], which also turns BGRA into RGBA). The PNG is written
//! by the one writer, `puppetry_render::write_png`.

use crate::ViewerError;
use puppetry_render::{OffscreenTarget, RgbaImage, wgpu};

/// An offscreen copy of the whole window (egui drawn a second time into a target of the
/// surface's format), read back for `--window-screenshot`.
pub struct WindowCapture {
    target: OffscreenTarget,
}

impl WindowCapture {
    /// A capture of a `width × height` window whose surface has `format`.
    ///
    /// # Errors
    /// A size past the device's limit, or a surface format that cannot be read back.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Result<Self, ViewerError> {
        let target = OffscreenTarget::with_format(device, width, height, format)
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e}")))?;
        Ok(Self { target })
    }

    /// The texture egui is drawn into.
    #[must_use]
    pub fn view(&self) -> &wgpu::TextureView {
        &self.target.view
    }

    /// Records the copy of the drawn texture into the readback buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        self.target.encode_readback(encoder);
    }

    /// Maps the buffer (after the copy was submitted) and returns the window as RGBA, opaque
    /// (a window has no transparency; the surface's alpha is whatever egui left).
    ///
    /// # Errors
    /// A failed readback.
    pub fn read(&self, device: &wgpu::Device) -> Result<RgbaImage, ViewerError> {
        let mut image = RgbaImage::default();
        self.target
            .read_into(device, &mut image)
            .map_err(|e| ViewerError::Gpu(format!("window capture: {e}")))?;
        for px in image.rgba8.chunks_exact_mut(4) {
            px[3] = 255;
        }
        Ok(image)
    }
}
