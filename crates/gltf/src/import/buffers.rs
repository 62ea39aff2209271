//! Buffers (GLB BIN chunk, `data:` URIs, files in the model's folder) and buffer views.

use super::{Ctx, R, bounds, check_index, fail, invalid};
use crate::error::ImportErrorKind as K;
use crate::warning::WarningCode as W;
use crate::{json, uri};
use puppetry_io::ReadError;
use std::borrow::Cow;
use std::path::Path;

impl<'a> Ctx<'a> {
    pub(super) fn load_buffers(&mut self, bin: Option<&'a [u8]>) -> R<()> {
        let doc = self.doc;
        let mut out: Vec<Cow<'a, [u8]>> = Vec::with_capacity(doc.buffers.len());
        for (i, b) in doc.buffers.iter().enumerate() {
            let ptr = format!("/buffers/{i}");
            let len = b.byte_length;
            match &b.uri {
                None => {
                    let Some(bin) = bin.filter(|_| i == 0) else {
                        return Err(invalid(
                            ptr,
                            "buffer has no uri and is not the GLB BIN chunk (only buffer 0 of a GLB may omit it)",
                        ));
                    };
                    if len > bin.len() as u64 {
                        return Err(bounds(
                            format!("{ptr}/byteLength"),
                            format!(
                                "byteLength {len} but the GLB BIN chunk has {} bytes",
                                bin.len()
                            ),
                        ));
                    }
                    out.push(Cow::Borrowed(bin.get(..len as usize).unwrap_or(&[])));
                }
                Some(u) => {
                    self.budget.take(len, &format!("{ptr}/byteLength"))?;
                    let resolved = uri::resolve(
                        u,
                        self.base_dir,
                        self.budget.remaining().saturating_add(len),
                    )
                    .map_err(|(uri, reason)| fail(format!("{ptr}/uri"), K::Uri { uri, reason }))?;
                    let data = match resolved {
                        uri::Resolved::Data(d) => d,
                        uri::Resolved::File(path) => self.read_buffer_file(&path, len, &ptr)?,
                    };
                    if (data.len() as u64) < len {
                        return Err(bounds(
                            format!("{ptr}/byteLength"),
                            format!(
                                "byteLength {len} but the data has only {} bytes",
                                data.len()
                            ),
                        ));
                    }
                    let mut data = data;
                    data.truncate(len as usize);
                    out.push(Cow::Owned(data));
                }
            }
        }
        self.buffers = out;
        Ok(())
    }

    pub(super) fn check_views(&self) -> R<()> {
        for (i, v) in self.doc.buffer_views.iter().enumerate() {
            let ptr = format!("/bufferViews/{i}");
            check_index(
                format!("{ptr}/buffer"),
                "buffer",
                v.buffer,
                self.buffers.len(),
            )?;
            let blen = self.buffers.get(v.buffer).map_or(0, |b| b.len() as u64);
            let end = v.byte_offset.checked_add(v.byte_length);
            if end.is_none_or(|e| e > blen) {
                return Err(bounds(
                    ptr,
                    format!(
                        "byteOffset {} + byteLength {} is past the end of buffer {} ({blen} bytes)",
                        v.byte_offset, v.byte_length, v.buffer
                    ),
                ));
            }
            if let Some(s) = v.byte_stride
                && (!(4..=252).contains(&s) || !s.is_multiple_of(4))
            {
                return Err(invalid(
                    format!("{ptr}/byteStride"),
                    format!("byteStride {s} is not a multiple of 4 in 4..=252"),
                ));
            }
        }
        Ok(())
    }
}

/// The bytes of a buffer view (checked by `check_views`) and its stride.
pub(super) fn view_of<'b>(
    doc: &json::Root,
    buffers: &'b [Cow<'_, [u8]>],
    index: usize,
    pointer: &str,
) -> R<(&'b [u8], Option<usize>)> {
    let v = doc.buffer_views.get(index).ok_or_else(|| {
        fail(
            pointer,
            K::Index {
                what: "bufferView",
                index,
                count: doc.buffer_views.len(),
            },
        )
    })?;
    let buf = buffers.get(v.buffer).map_or(&[][..], |b| &b[..]);
    let start = usize::try_from(v.byte_offset).unwrap_or(usize::MAX);
    let end = start.saturating_add(usize::try_from(v.byte_length).unwrap_or(usize::MAX));
    let data = buf
        .get(start..end)
        .ok_or_else(|| bounds(format!("/bufferViews/{index}"), "outside its buffer"))?;
    Ok((data, v.byte_stride.map(|s| s as usize)))
}

/// The importer's error for a failed bounded read. `spent` is what the budget held before
/// this file, so a too-large file reports the total it would have made.
pub(super) fn read_error(e: ReadError, spent: u64) -> K {
    match e {
        ReadError::NotRegular { path, kind } => K::NotRegularFile { path, kind },
        ReadError::TooLarge { size, limit, .. } => K::TooLarge {
            requested: spent.saturating_add(size),
            limit: spent.saturating_add(limit),
        },
        ReadError::Io { path, source } => K::Io { path, source },
        e @ ReadError::NotUtf8 { .. } => K::Io {
            path: e.path().to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        },
    }
}

impl Ctx<'_> {
    /// The first `len` bytes of an external buffer file (`len` already taken from the
    /// budget). A pipe or device is refused before it is opened; a file shorter than `len`
    /// is an error, a longer one a warning (and no more than the budget is ever read).
    fn read_buffer_file(&mut self, path: &Path, len: u64, ptr: &str) -> R<Vec<u8>> {
        let uri_ptr = format!("{ptr}/uri");
        let spent = self.budget.used.saturating_sub(len);
        let have = puppetry_io::check_regular(path, u64::MAX)
            .map_err(|e| fail(&uri_ptr, read_error(e, spent)))?;
        if have < len {
            return Err(bounds(
                format!("{ptr}/byteLength"),
                format!(
                    "byteLength {len} but {} has only {have} bytes",
                    path.display()
                ),
            ));
        }
        let limit = self.budget.remaining().saturating_add(len);
        let mut data = puppetry_io::read_limited(path, limit)
            .map_err(|e| fail(&uri_ptr, read_error(e, spent)))?;
        if data.len() as u64 > len {
            self.warnings.push(
                W::BufferLongerThanByteLength,
                format!("{ptr}/byteLength"),
                format!(
                    "byteLength {len} but {} has {} bytes; the rest is ignored",
                    path.display(),
                    data.len()
                ),
            );
            data.truncate(usize::try_from(len).unwrap_or(usize::MAX));
            data.shrink_to_fit();
        }
        Ok(data)
    }
}
