//! Images: bytes from a URI or buffer view, decoded (PNG or JPEG) to RGBA8 within limits.

use super::buffers::read_at_most;
use super::{Ctx, R, fail, invalid};
use crate::asset::Image;
use crate::error::ImportErrorKind as K;
use crate::uri;
use std::borrow::Cow;

impl<'a> Ctx<'a> {
    pub(super) fn image(&mut self, i: usize) -> R<Image> {
        let doc = self.doc;
        let im = doc
            .images
            .get(i)
            .ok_or_else(|| invalid("/images", "image vanished"))?;
        let ptr = format!("/images/{i}");
        let (bytes, name): (Cow<'_, [u8]>, String) = match (&im.uri, im.buffer_view) {
            (Some(u), _) => {
                let resolved = uri::resolve(u, self.base_dir, self.budget.remaining())
                    .map_err(|(uri, reason)| fail(format!("{ptr}/uri"), K::Uri { uri, reason }))?;
                let data = match resolved {
                    uri::Resolved::Data(d) => d,
                    uri::Resolved::File(path) => {
                        let len = std::fs::metadata(&path)
                            .map_err(|source| {
                                fail(
                                    format!("{ptr}/uri"),
                                    K::Io {
                                        path: path.clone(),
                                        source,
                                    },
                                )
                            })?
                            .len();
                        self.budget.take(len, &format!("{ptr}/uri"))?;
                        read_at_most(&path, len, &ptr)?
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
                let (data, _) = self.view(bv, &format!("{ptr}/bufferView"))?;
                (Cow::Owned(data.to_vec()), im.name.clone())
            }
            (None, None) => return Err(invalid(ptr, "image has neither uri nor bufferView")),
        };
        let _ = &im.mime_type;
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| fail(&ptr, K::Image(e.to_string())))?;
        let format = reader.format();
        if !matches!(
            format,
            Some(image::ImageFormat::Png | image::ImageFormat::Jpeg)
        ) {
            return Err(fail(
                &ptr,
                K::Image(format!("format {format:?} is not PNG or JPEG")),
            ));
        }
        reader.limits(limits_for(self.budget.remaining()));
        let decoded = reader
            .decode()
            .map_err(|e| fail(&ptr, K::Image(e.to_string())))?;
        let (w, h) = (decoded.width(), decoded.height());
        self.budget.take(u64::from(w) * u64::from(h) * 4, &ptr)?;
        let rgba = decoded.to_rgba8();
        Ok(Image {
            name,
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        })
    }
}

pub(super) fn limits_for(remaining: u64) -> image::Limits {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(16384);
    limits.max_image_height = Some(16384);
    limits.max_alloc = Some(remaining.clamp(1 << 20, 1 << 30));
    limits
}
