//! Buffers (GLB BIN chunk, `data:` URIs, files in the model's folder) and buffer views,
//! with `EXT_meshopt_compression` / `KHR_meshopt_compression` views decoded up front.
//!
//! ```text
//!  buffers ─▶ loaded bytes, or a placeholder: a meshopt fallback buffer (never read) or a
//!             buffer without uri in a file that uses meshopt
//!  views   ─▶ plain: a range of loaded bytes
//!             compressed: the parent range only sized against the placeholder's byteLength;
//!                         the extension's range of loaded bytes ─▶ crate::meshopt::decode
//!                         (count × byteStride taken from the budget first) ─▶ decoded bytes
//!  view_of ─▶ the decoded bytes where there are some, else the range: accessors and images
//!             read both alike
//! ```

use super::{Ctx, R, bounds, check_index, fail, invalid};
use crate::error::ImportErrorKind as K;
use crate::meshopt::{
    self, CompressedView, DecodedView, MeshoptExtension, MeshoptFilter, MeshoptLayout, MeshoptMode,
};
use crate::warning::WarningCode as W;
use crate::{json, uri};
use puppetry_io::ReadError;
use std::borrow::Cow;
use std::path::Path;

/// The file's buffers and decoded views, as accessors and images read them.
#[derive(Default)]
pub(super) struct BufferData<'a> {
    /// Bytes of each buffer; empty for a placeholder.
    bytes: Vec<Cow<'a, [u8]>>,
    /// Per buffer: `false` for a placeholder (a meshopt fallback buffer, which is not read,
    /// or a buffer without uri in a file that uses meshopt).
    loaded: Vec<bool>,
    /// Per buffer view: its decoded bytes, for compressed views.
    decoded: Vec<Option<DecodedView>>,
    /// The compressed views, for [`crate::Asset::compressed_views`].
    pub(super) compressed: Vec<CompressedView>,
}

/// The meshopt extension object of a view, if any, with the extension it came from.
fn meshopt_of(v: &json::BufferView) -> Option<(MeshoptExtension, &json::MeshoptView)> {
    let e = v.extensions.as_ref()?;
    e.ext_meshopt
        .as_ref()
        .map(|m| (MeshoptExtension::Ext, m))
        .or_else(|| e.khr_meshopt.as_ref().map(|m| (MeshoptExtension::Khr, m)))
}

/// Whether a buffer is marked as a meshopt fallback buffer.
fn is_fallback(b: &json::Buffer) -> bool {
    b.extensions.as_ref().is_some_and(|e| {
        e.ext_meshopt.as_ref().is_some_and(|m| m.fallback)
            || e.khr_meshopt.as_ref().is_some_and(|m| m.fallback)
    })
}

/// Whether the file uses either meshopt extension.
fn uses_meshopt(doc: &json::Root) -> bool {
    doc.extensions_used
        .iter()
        .any(|e| e == "EXT_meshopt_compression" || e == "KHR_meshopt_compression")
}

impl<'a> Ctx<'a> {
    pub(super) fn load_buffers(&mut self, bin: Option<&'a [u8]>) -> R<()> {
        let doc = self.doc;
        let mut out: Vec<Cow<'a, [u8]>> = Vec::with_capacity(doc.buffers.len());
        let mut loaded = Vec::with_capacity(doc.buffers.len());
        let meshopt_file = uses_meshopt(doc);
        for (i, b) in doc.buffers.iter().enumerate() {
            let ptr = format!("/buffers/{i}");
            let len = b.byte_length;
            let glb_chunk = i == 0 && bin.is_some();
            // A fallback buffer holds what compressed views decode to (or nothing): it is
            // never read. Without uri outside the GLB chunk it is a placeholder.
            if is_fallback(b) || (b.uri.is_none() && !glb_chunk && meshopt_file) {
                out.push(Cow::Borrowed(&[][..]));
                loaded.push(false);
                continue;
            }
            loaded.push(true);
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
        self.buffers = BufferData {
            bytes: out,
            loaded,
            decoded: Vec::new(),
            compressed: Vec::new(),
        };
        Ok(())
    }

    /// Checks every view's range and stride, and decodes the compressed ones.
    pub(super) fn check_views(&mut self) -> R<()> {
        let doc = self.doc;
        let buffer_count = self.buffers.bytes.len();
        for (i, v) in doc.buffer_views.iter().enumerate() {
            let ptr = format!("/bufferViews/{i}");
            check_index(format!("{ptr}/buffer"), "buffer", v.buffer, buffer_count)?;
            let compressed = meshopt_of(v);
            let loaded = self.buffers.loaded.get(v.buffer).copied().unwrap_or(false);
            if compressed.is_none() && !loaded {
                return Err(invalid(
                    format!("{ptr}/buffer"),
                    format!(
                        "buffer {} is a meshopt fallback or placeholder buffer with no data to read; only views with EXT_meshopt_compression or KHR_meshopt_compression may reference it",
                        v.buffer
                    ),
                ));
            }
            // A compressed view's own range lies in its (fallback) buffer's declared
            // length; the bytes it decodes to are checked against it below.
            let blen = if compressed.is_some() {
                doc.buffers.get(v.buffer).map_or(0, |b| b.byte_length)
            } else {
                self.buffers
                    .bytes
                    .get(v.buffer)
                    .map_or(0, |b| b.len() as u64)
            };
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
            if let Some((extension, m)) = compressed {
                if v.extensions
                    .as_ref()
                    .is_some_and(|e| e.ext_meshopt.is_some() && e.khr_meshopt.is_some())
                {
                    return Err(invalid(
                        format!("{ptr}/extensions"),
                        "bufferView has both EXT_meshopt_compression and KHR_meshopt_compression (at most one is allowed)",
                    ));
                }
                self.decode_view(i, v, extension, m)?;
            }
        }
        Ok(())
    }

    /// Decodes compressed view `index` (range and stride of the parent already checked).
    fn decode_view(
        &mut self,
        index: usize,
        v: &json::BufferView,
        extension: MeshoptExtension,
        m: &json::MeshoptView,
    ) -> R<()> {
        let ptr = format!("/bufferViews/{index}/extensions/{}", extension.name());
        let problem = |problem| {
            fail(
                &ptr,
                K::Compression {
                    view: index,
                    extension: extension.name(),
                    problem,
                },
            )
        };
        let mode = MeshoptMode::parse(&m.mode).ok_or_else(|| {
            invalid(
                format!("{ptr}/mode"),
                format!("mode {:?} is not ATTRIBUTES, TRIANGLES or INDICES", m.mode),
            )
        })?;
        let filter = match &m.filter {
            None => MeshoptFilter::None,
            Some(f) => MeshoptFilter::parse(f).ok_or_else(|| {
                invalid(
                    format!("{ptr}/filter"),
                    format!(
                        "filter {f:?} is not NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL or COLOR"
                    ),
                )
            })?,
        };
        let layout = MeshoptLayout {
            extension,
            mode,
            filter,
            count: m.count,
            byte_stride: m.byte_stride,
        };
        layout.check().map_err(problem)?;
        // The parent view is the decoded data's layout: it must hold exactly what decodes.
        let decoded_len = layout.decoded_len().unwrap_or(u64::MAX);
        if decoded_len != v.byte_length {
            return Err(bounds(
                &ptr,
                format!(
                    "count {} × byteStride {} = {decoded_len} bytes, but the bufferView's byteLength is {}",
                    m.count, m.byte_stride, v.byte_length
                ),
            ));
        }
        if extension == MeshoptExtension::Ext
            && let Some(s) = v.byte_stride
            && s != m.byte_stride
        {
            return Err(invalid(
                format!("{ptr}/byteStride"),
                format!(
                    "byteStride {} differs from the bufferView's byteStride {s}",
                    m.byte_stride
                ),
            ));
        }
        let src_ptr = format!("{ptr}/buffer");
        check_index(&src_ptr, "buffer", m.buffer, self.buffers.bytes.len())?;
        if !self.buffers.loaded.get(m.buffer).copied().unwrap_or(false) {
            return Err(invalid(
                src_ptr,
                format!(
                    "compressed data in buffer {}, which is a fallback or placeholder buffer with no data",
                    m.buffer
                ),
            ));
        }
        let src = self.buffers.bytes.get(m.buffer).map_or(&[][..], |b| &b[..]);
        let start = usize::try_from(m.byte_offset).unwrap_or(usize::MAX);
        let end = start.saturating_add(usize::try_from(m.byte_length).unwrap_or(usize::MAX));
        let encoded = src.get(start..end).ok_or_else(|| {
            bounds(
                &ptr,
                format!(
                    "byteOffset {} + byteLength {} is past the end of buffer {} ({} bytes)",
                    m.byte_offset,
                    m.byte_length,
                    m.buffer,
                    src.len()
                ),
            )
        })?;
        if extension == MeshoptExtension::Ext
            && mode == MeshoptMode::Attributes
            && encoded.first() == Some(&0xa1)
        {
            self.warnings.push(
                W::MeshoptVersion1InExt,
                &ptr,
                "version-1 attribute stream (header 0xa1) in an EXT_meshopt_compression view; EXT defines only version 0 (0xa0). Decoded anyway",
            );
        }
        self.budget.take(decoded_len, &format!("{ptr}/count"))?;
        let decoded = meshopt::decode(&layout, encoded, decoded_len).map_err(problem)?;
        if self.buffers.decoded.len() <= index {
            self.buffers.decoded.resize_with(index + 1, || None);
        }
        self.buffers.decoded[index] = Some(decoded);
        self.buffers.compressed.push(CompressedView {
            view: index,
            layout,
            stored_bytes: m.byte_length,
            decoded_bytes: decoded_len,
            used_by: users_of(self.doc, index),
            meshes: meshes_of(self.doc, index),
        });
        Ok(())
    }
}

/// Whether accessor `a` reads buffer view `view` (directly or as sparse data).
fn reads_view(doc: &json::Root, a: usize, view: usize) -> bool {
    doc.accessors.get(a).is_some_and(|acc| {
        acc.buffer_view == Some(view)
            || acc
                .sparse
                .as_ref()
                .is_some_and(|s| s.indices.buffer_view == view || s.values.buffer_view == view)
    })
}

/// The meshes with a primitive that reads buffer view `view`.
fn meshes_of(doc: &json::Root, view: usize) -> Vec<usize> {
    let reads = |a: usize| reads_view(doc, a, view);
    (0..doc.meshes.len())
        .filter(|&m| {
            doc.meshes[m].primitives.iter().any(|p| {
                p.attributes.values().any(|&a| reads(a))
                    || p.indices.is_some_and(reads)
                    || p.targets.iter().any(|t| t.values().any(|&a| reads(a)))
            })
        })
        .collect()
}

/// What reads buffer view `view`, in file order (for `info`).
fn users_of(doc: &json::Root, view: usize) -> Vec<String> {
    let reads = |a: usize| reads_view(doc, a, view);
    let mut out = Vec::new();
    for (mi, mesh) in doc.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let at = format!("mesh {mi} {:?} primitive {pi}", mesh.name);
            for (name, &a) in &p.attributes {
                if reads(a) {
                    out.push(format!("{at} {name}"));
                }
            }
            if p.indices.is_some_and(reads) {
                out.push(format!("{at} indices"));
            }
            for (ti, t) in p.targets.iter().enumerate() {
                for (name, &a) in t {
                    if reads(a) {
                        out.push(format!("{at} target {ti} {name}"));
                    }
                }
            }
        }
    }
    for (si, s) in doc.skins.iter().enumerate() {
        if s.inverse_bind_matrices.is_some_and(reads) {
            out.push(format!("skin {si} inverseBindMatrices"));
        }
    }
    for (ai, a) in doc.animations.iter().enumerate() {
        for (si, s) in a.samplers.iter().enumerate() {
            if reads(s.input) {
                out.push(format!("animation {ai} sampler {si} input"));
            }
            if reads(s.output) {
                out.push(format!("animation {ai} sampler {si} output"));
            }
        }
    }
    for (ii, img) in doc.images.iter().enumerate() {
        if img.buffer_view == Some(view) {
            out.push(format!("image {ii}"));
        }
    }
    out
}

/// The bytes of a buffer view (checked by `check_views`; decoded for a compressed view)
/// and its stride.
pub(super) fn view_of<'b>(
    doc: &json::Root,
    buffers: &'b BufferData<'_>,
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
    if let Some(Some(d)) = buffers.decoded.get(index) {
        return Ok((d.as_bytes(), v.byte_stride.map(|s| s as usize)));
    }
    let buf = buffers.bytes.get(v.buffer).map_or(&[][..], |b| &b[..]);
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
